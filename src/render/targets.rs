//! Size-dependent attachments of a plan: images, views and one framebuffer per pass.

use super::plan::{Plan, Slot};
use crate::vk::{self as gpu, Buffer, Device, Framebuffer, Image, ImageDesc, ImageView};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The attachments of one plan at one size. The output image is owned here when
/// rendering offscreen; a swapchain supplies its own views instead.
pub struct Targets {
    pub extent: vk::Extent2D,
    /// One image per plan attachment, `None` for an external output.
    pub images: Vec<Option<Image>>,
    /// Depth-only view of the depth/stencil image, for input attachments and sampling.
    pub depth_input: ImageView,
    /// The same of the single-sampled depth/stencil (`--msaa-shading list`): its index and view.
    pixel_depth_input: Option<(u32, ImageView)>,
    /// The shadow atlas's view (the renderer owns the fixed-size atlas; null without one).
    shadow_atlas: vk::ImageView,
    /// `--msaa-shading list`: the complex pixels the lighting subpass lists (a
    /// `VkDrawIndirectCommand` of points, then one packed pixel per point, room for every
    /// pixel), drawn per sample by the compose subpass. Reset before each frame
    /// ([`Targets::reset_complex_list`]).
    pub complex_list: Option<Buffer>,
}

/// Bytes before the pixels of [`Targets::complex_list`]: the indirect draw's parameters.
pub const COMPLEX_LIST_HEADER: u64 = 16;

impl Targets {
    pub fn new(
        device: &Arc<Device>,
        plan: &Plan,
        extent: vk::Extent2D,
        own_output: bool,
        shadow_atlas: vk::ImageView,
    ) -> gpu::Result<Targets> {
        let mut images = Vec::with_capacity(plan.attachments.len());
        for a in &plan.attachments {
            if (a.slot == Slot::Output && !own_output) || a.slot == Slot::ShadowAtlas {
                images.push(None);
                continue;
            }
            images.push(Some(Image::new(
                device,
                &ImageDesc {
                    name: &a.name,
                    extent: a.extent(extent),
                    format: a.format,
                    usage: a.usage,
                    mip_levels: 1,
                    samples: a.samples,
                    lazy: a.transient(),
                    cube: false,
                },
            )?));
        }
        let depth = images[super::plan::DEPTH as usize].as_ref().expect("depth is always owned");
        let depth_input = depth.aspect_view(vk::ImageAspectFlags::DEPTH, "depth input view")?;
        let pixel_depth_input = match plan.find(Slot::PixelDepth) {
            Some(a) => {
                let image = images[a as usize].as_ref().expect("the single-sampled depth is owned");
                Some((a, image.aspect_view(vk::ImageAspectFlags::DEPTH, "single-sampled depth input view")?))
            }
            None => None,
        };
        let complex_list = match plan.find(Slot::PixelAccum) {
            Some(_) => Some(Buffer::new(
                device,
                COMPLEX_LIST_HEADER + 4 * u64::from(extent.width) * u64::from(extent.height),
                vk::BufferUsageFlags::STORAGE_BUFFER
                    | vk::BufferUsageFlags::INDIRECT_BUFFER
                    | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
                "MSAA complex-pixel list",
            )?),
            None => None,
        };
        Ok(Targets { extent, images, depth_input, pixel_depth_input, shadow_atlas, complex_list })
    }

    /// Empties the complex-pixel list before a frame: after the previous frame's indirect
    /// draw and vertex reads, before this frame's fragment shaders append to it.
    pub fn reset_complex_list(&self, enc: &gpu::Encoder) {
        let Some(list) = &self.complex_list else { return };
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        let before = vk::MemoryBarrier::default()
            .src_access_mask(A::INDIRECT_COMMAND_READ | A::SHADER_READ)
            .dst_access_mask(A::TRANSFER_WRITE);
        enc.barrier(S::DRAW_INDIRECT | S::VERTEX_SHADER, S::TRANSFER, &[before], &[]);
        // No points yet, one instance.
        enc.update_buffer(list, &[0, 1, 0, 0]);
        let after = vk::MemoryBarrier::default()
            .src_access_mask(A::TRANSFER_WRITE)
            .dst_access_mask(A::SHADER_READ | A::SHADER_WRITE);
        enc.barrier(S::TRANSFER, S::FRAGMENT_SHADER, &[after], &[]);
    }

    pub fn image(&self, index: u32) -> Option<&Image> {
        self.images.get(index as usize).and_then(|i| i.as_ref())
    }

    /// The view a descriptor uses for attachment `index` (depth: its depth aspect).
    pub fn sampled_view(&self, index: u32) -> Option<vk::ImageView> {
        if index == super::plan::DEPTH {
            return Some(self.depth_input.raw);
        }
        if let Some((_, view)) = self.pixel_depth_input.as_ref().filter(|(a, _)| *a == index) {
            return Some(view.raw);
        }
        self.image(index).map(|i| i.view.raw)
    }

    /// Framebuffer of render pass `pass` of `plan`, with `output` as the output attachment
    /// (a swapchain view; null: the owned output image).
    pub fn framebuffer(
        &self,
        device: &Arc<Device>,
        plan: &Plan,
        pass: usize,
        render_pass: vk::RenderPass,
        output: vk::ImageView,
    ) -> gpu::Result<Framebuffer> {
        let p = &plan.passes[pass];
        let views: Vec<vk::ImageView> = p
            .attachments
            .iter()
            .map(|pa| {
                let i = pa.attachment;
                if plan.attachments[i as usize].slot == Slot::ShadowAtlas {
                    return self.shadow_atlas;
                }
                match self.image(i) {
                    Some(img) if i != super::plan::OUTPUT || output == vk::ImageView::null() => img.view.raw,
                    _ => output,
                }
            })
            .collect();
        Framebuffer::new(device, render_pass, &views, p.extent(self.extent), &format!("{} framebuffer", p.name))
    }
}
