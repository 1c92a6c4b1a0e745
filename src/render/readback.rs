//! Frames read back from the GPU: the output image and, with capture on, the raw G-buffer.

use super::plan::{Plan, Slot};
use super::targets::Targets;
use crate::vk::{self as gpu, Buffer, Device, Encoder};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The raw bytes of one captured attachment.
#[derive(Clone, Debug)]
pub struct Capture {
    pub name: String,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    /// Tightly packed texels (depth: f32 per texel).
    pub bytes: Vec<u8>,
}

impl Capture {
    /// Texel (x, y) as bytes.
    pub fn texel(&self, x: u32, y: u32) -> &[u8] {
        let bpp = self.bytes.len() / (self.width * self.height) as usize;
        let i = (y * self.width + x) as usize * bpp;
        &self.bytes[i..i + bpp]
    }
    /// Depth value at (x, y) of a depth capture.
    pub fn depth(&self, x: u32, y: u32) -> f32 {
        let t = self.texel(x, y);
        f32::from_le_bytes([t[0], t[1], t[2], t[3]])
    }
}

/// One rendered frame.
#[derive(Clone, Debug)]
pub struct RenderedFrame {
    pub image: image::RgbaImage,
    /// G-buffer targets then depth, when the renderer was built with capture on.
    pub captures: Vec<Capture>,
    pub stats: Option<super::FrameStats>,
}

impl RenderedFrame {
    pub fn capture(&self, name: &str) -> Option<&Capture> {
        self.captures.iter().find(|c| c.name == name)
    }
}

/// PSNR in dB of two same-sized RGBA images over the RGB channels (infinity when identical).
pub fn psnr(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let mut se = 0f64;
    let mut n = 0u64;
    for (pa, pb) in a.pixels().zip(b.pixels()) {
        for c in 0..3 {
            se += (pa[c] as f64 - pb[c] as f64).powi(2);
            n += 1;
        }
    }
    if se == 0.0 || n == 0 {
        return f64::INFINITY;
    }
    10.0 * (255.0f64 * 255.0 / (se / n as f64)).log10()
}

/// Host-visible copies of the output and of every captured attachment, for one frame size.
pub(super) struct Readback {
    output: Buffer,
    /// (plan attachment, buffer)
    captures: Vec<(u32, Buffer)>,
}

impl Readback {
    /// Buffers for `plan`'s output and, with `capture`, every attachment it keeps for readback.
    pub fn new(device: &Arc<Device>, plan: &Plan, extent: vk::Extent2D, capture: bool) -> gpu::Result<Readback> {
        let buffer = |e: vk::Extent2D, bpp: u64, name: &str| {
            let size = e.width as u64 * e.height as u64 * bpp;
            Buffer::new(device, size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, name)
        };
        let output = buffer(extent, 4, "output readback")?;
        let mut captures = Vec::new();
        for (i, a) in plan.attachments.iter().enumerate().filter(|_| capture) {
            if a.slot != Slot::Output && a.usage.contains(vk::ImageUsageFlags::TRANSFER_SRC) {
                let bpp = if a.slot == Slot::Depth { 4 } else { super::gbuffer::format_bytes(a.format) as u64 };
                captures.push((i as u32, buffer(a.extent(extent), bpp, &format!("{} readback", a.name))?));
            }
        }
        Ok(Readback { output, captures })
    }

    /// Copies the output and the captures into the buffers (after the frame's render passes).
    pub fn record(&self, enc: &Encoder, plan: &Plan, targets: &Targets) {
        let _l = enc.label("readback");
        let Some(out) = targets.image(super::plan::OUTPUT) else { return };
        // Captured images that later passes sampled end the frame in a read-only layout.
        let to_transfer: Vec<vk::ImageMemoryBarrier> = self
            .captures
            .iter()
            .filter_map(|(i, _)| {
                let old = plan.frame_final_layout(*i);
                let img = targets.image(*i)?;
                (old != vk::ImageLayout::TRANSFER_SRC_OPTIMAL).then(|| {
                    vk::ImageMemoryBarrier::default()
                        .src_access_mask(vk::AccessFlags::empty())
                        .dst_access_mask(vk::AccessFlags::TRANSFER_READ)
                        .old_layout(old)
                        .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .image(img.raw)
                        .subresource_range(img.full_range())
                })
            })
            .collect();
        if !to_transfer.is_empty() {
            // The render passes' dependencies to EXTERNAL made their writes available to
            // FRAGMENT_SHADER and TRANSFER; this waits for the last sampling reads.
            let src = vk::PipelineStageFlags::FRAGMENT_SHADER
                | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
            enc.barrier(src, vk::PipelineStageFlags::TRANSFER, &[], &to_transfer);
        }
        enc.copy_image_to_buffer(out.raw, vk::ImageAspectFlags::COLOR, targets.extent, &self.output);
        for (i, b) in &self.captures {
            let img = targets.image(*i).expect("captured attachments are owned");
            let aspect = if img.aspect.contains(vk::ImageAspectFlags::DEPTH) {
                vk::ImageAspectFlags::DEPTH
            } else {
                vk::ImageAspectFlags::COLOR
            };
            enc.copy_image_to_buffer(img.raw, aspect, plan.attachments[*i as usize].extent(targets.extent), b);
        }
        let host = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ);
        enc.barrier(vk::PipelineStageFlags::TRANSFER, vk::PipelineStageFlags::HOST, &[host], &[]);
    }

    /// The output image and the captures of the completed frame.
    pub fn read(&self, plan: &Plan, extent: vk::Extent2D) -> gpu::Result<(image::RgbaImage, Vec<Capture>)> {
        let bytes = self
            .output
            .mapped()
            .ok_or_else(|| gpu::Error::Unsupported("readback memory is not host-visible".into()))?;
        let (w, h) = (extent.width, extent.height);
        let image = image::RgbaImage::from_raw(w, h, bytes[..(w * h * 4) as usize].to_vec())
            .ok_or_else(|| gpu::Error::Misuse("readback size mismatch".into()))?;
        let captures = self
            .captures
            .iter()
            .map(|(i, b)| {
                let a = &plan.attachments[*i as usize];
                let e = a.extent(extent);
                Capture {
                    name: a.name.clone(),
                    format: a.format,
                    width: e.width,
                    height: e.height,
                    bytes: b.mapped().map(|m| m.to_vec()).unwrap_or_default(),
                }
            })
            .collect();
        Ok((image, captures))
    }
}
