//! The post pass after the scene render pass: FXAA over the stored LDR image, written into
//! the output (offscreen image or swapchain image).

use super::plan;
use super::targets::Targets;
use crate::vk::{
    self as gpu, DescriptorPool, DescriptorSetLayout, Device, Framebuffer, Image, ImageDesc, Pipeline, PipelineLayout,
    RenderPass, Sampler,
};
use ash::vk;
use std::sync::Arc;

/// The FXAA post pass.
pub(super) struct Post {
    pub render_pass: RenderPass,
    pub layout: PipelineLayout,
    pub set_layout: DescriptorSetLayout,
    pub pipeline: Pipeline,
    pub sampler: Sampler,
}

/// Size-dependent resources of the post pass.
pub(super) struct PostSized {
    /// One per output view.
    pub framebuffers: Vec<Framebuffer>,
    pub _pool: DescriptorPool,
    pub set: vk::DescriptorSet,
    /// The offscreen output image (the scene pass writes the LDR image instead).
    pub output: Option<Image>,
}

pub(super) fn build_post(device: &Arc<Device>, format: vk::Format, final_layout: vk::ImageLayout) -> gpu::Result<Post> {
    let render_pass = plan::create_post_render_pass(device, format, final_layout)?;
    let binding = [vk::DescriptorSetLayoutBinding::default()
        .binding(0)
        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
        .descriptor_count(1)
        .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
    let set_layout = DescriptorSetLayout::new(device, &binding, "post set layout")?;
    let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(8)];
    let layout = PipelineLayout::new(device, &[set_layout.raw], &push, "post pipeline layout")?;
    let vs = crate::vk::ShaderModule::new(device, "lighting/fullscreen.vert")?;
    let fs = crate::vk::ShaderModule::new(device, "post/fxaa.frag")?;
    let desc = crate::vk::GraphicsPipelineDesc::new("fxaa", layout.raw, render_pass.raw, 0, vs.raw, Some(fs.raw));
    let pipeline = Pipeline::graphics(device, &desc)?;
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::LINEAR)
        .min_filter(vk::Filter::LINEAR)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE);
    let sampler = Sampler::new(device, &info, "post sampler")?;
    Ok(Post { render_pass, layout, set_layout, pipeline, sampler })
}

pub(super) fn build_post_sized(
    device: &Arc<Device>,
    p: &Post,
    targets: &Targets,
    extent: vk::Extent2D,
    views: &[vk::ImageView],
    offscreen: bool,
) -> gpu::Result<PostSized> {
    let output = if offscreen {
        Some(Image::new(
            device,
            &ImageDesc {
                name: "output",
                extent,
                format: vk::Format::R8G8B8A8_SRGB,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                mip_levels: 1,
                lazy: false,
            },
        )?)
    } else {
        None
    };
    let out_views: Vec<vk::ImageView> = match &output {
        Some(img) => vec![img.view.raw],
        None => views.to_vec(),
    };
    let framebuffers = out_views
        .iter()
        .map(|&v| Framebuffer::new(device, p.render_pass.raw, &[v], extent, "post framebuffer"))
        .collect::<gpu::Result<Vec<_>>>()?;
    let pool = DescriptorPool::new(
        device,
        1,
        &[vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 1 }],
        "post descriptor pool",
    )?;
    let set = pool.allocate(&[p.set_layout.raw])?[0];
    let ldr = targets.image(plan::OUTPUT).expect("the LDR image is owned with FXAA");
    let info = [vk::DescriptorImageInfo::default()
        .sampler(p.sampler.raw)
        .image_view(ldr.view.raw)
        .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)];
    let write = vk::WriteDescriptorSet::default()
        .dst_set(set)
        .dst_binding(0)
        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
        .image_info(&info);
    // SAFETY: a fresh set; the view and sampler outlive it.
    unsafe { device.raw().update_descriptor_sets(&[write], &[]) };
    Ok(PostSized { framebuffers, _pool: pool, set, output })
}
