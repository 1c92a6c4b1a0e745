//! Size-dependent attachments of a plan: images, views and one framebuffer per pass.

use super::plan::{Plan, Slot};
use crate::vk::{self as gpu, Device, Framebuffer, Image, ImageDesc, ImageView};
use ash::vk;
use std::sync::Arc;

/// The attachments of one plan at one size. The output image is owned here when
/// rendering offscreen; a swapchain supplies its own views instead.
pub struct Targets {
    pub extent: vk::Extent2D,
    /// One image per plan attachment, `None` for an external output.
    pub images: Vec<Option<Image>>,
    /// Depth-only view of the depth/stencil image, for input attachments and sampling.
    pub depth_input: ImageView,
    /// The shadow atlas's view (the renderer owns the fixed-size atlas; null without one).
    shadow_atlas: vk::ImageView,
}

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
                },
            )?));
        }
        let depth = images[super::plan::DEPTH as usize].as_ref().expect("depth is always owned");
        let depth_input = depth.aspect_view(vk::ImageAspectFlags::DEPTH, "depth input view")?;
        Ok(Targets { extent, images, depth_input, shadow_atlas })
    }

    pub fn image(&self, index: u32) -> Option<&Image> {
        self.images.get(index as usize).and_then(|i| i.as_ref())
    }

    /// The view a descriptor uses for attachment `index` (depth: its depth aspect).
    pub fn sampled_view(&self, index: u32) -> Option<vk::ImageView> {
        if index == super::plan::DEPTH {
            return Some(self.depth_input.raw);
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
