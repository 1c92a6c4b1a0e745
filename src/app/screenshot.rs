//! Screenshots: a copy of the presented swapchain image, written as a PNG.

use anyhow::{Context as _, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;
use vkdefer::render::DebugView;
use vkdefer::vk::{image_barrier, Buffer, Device, Encoder, Swapchain};

/// The view's command-line name (`light-volumes`), used for file names.
pub fn view_name(v: DebugView) -> String {
    vkdefer::settings::Choice::name(v).to_owned()
}

/// Records a copy of swapchain image `index` (which the scene render pass left in
/// PRESENT_SRC_KHR) into a new host-visible buffer, and puts the image back for present.
pub(super) fn record_image_copy(device: &Arc<Device>, enc: &Encoder, sc: &Swapchain, index: u32) -> Result<Buffer> {
    let (w, h) = (sc.extent.width, sc.extent.height);
    let size = w as u64 * h as u64 * 4;
    let buffer = Buffer::new(device, size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, "screenshot")?;
    use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
    let image = sc.images[index as usize];
    let range = vkdefer::vk::color_levels(0, 1);
    let to_src = image_barrier(
        image,
        range,
        (L::PRESENT_SRC_KHR, L::TRANSFER_SRC_OPTIMAL),
        (A::COLOR_ATTACHMENT_WRITE, A::TRANSFER_READ),
    );
    // Back for present, or for the overlay pass, which loads the image at COLOR_ATTACHMENT_OUTPUT.
    let back = image_barrier(
        image,
        range,
        (L::TRANSFER_SRC_OPTIMAL, L::PRESENT_SRC_KHR),
        (A::TRANSFER_READ, A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE),
    );
    let host = vk::MemoryBarrier::default().src_access_mask(A::TRANSFER_WRITE).dst_access_mask(A::HOST_READ);
    // The image was rendered by this command buffer and is presented only after it completes;
    // the swapchain has TRANSFER_SRC usage.
    enc.barrier(S::COLOR_ATTACHMENT_OUTPUT | S::TRANSFER, S::TRANSFER, &[], &[to_src]);
    enc.copy_image_to_buffer(image, vk::ImageAspectFlags::COLOR, sc.extent, &buffer);
    enc.barrier(S::TRANSFER, S::COLOR_ATTACHMENT_OUTPUT | S::HOST, &[host], &[back]);
    Ok(buffer)
}

/// Writes a copied swapchain image as an RGBA PNG.
pub(super) fn save_bgra_or_rgba(
    buffer: &Buffer,
    format: vk::Format,
    extent: vk::Extent2D,
    path: &std::path::Path,
) -> Result<()> {
    let bytes = buffer.mapped().context("screenshot memory is not host-visible")?;
    let mut rgba = bytes[..(extent.width * extent.height * 4) as usize].to_vec();
    if matches!(format, vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM) {
        for px in rgba.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    let img = image::RgbaImage::from_raw(extent.width, extent.height, rgba).context("screenshot size")?;
    img.save(path).with_context(|| format!("cannot write {}", path.display()))
}
