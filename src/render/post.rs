//! Full-screen post passes of the plan (SSAO, its blur, the bloom chain, the tonemap with
//! bloom, FXAA): one pipeline per post subpass, set 0 the frame set, set 1 the images the
//! subpass samples (in [`SubpassPlan::samples`] order).

use super::plan::{self, Plan, PostKind};
use super::targets::Targets;
use super::Preset;
use crate::vk::{self as gpu, DescriptorPool, DescriptorSetLayout, Device, Pipeline, PipelineLayout, Sampler};
use ash::vk;
use std::sync::Arc;

/// Push constants of every post pipeline fit in this many bytes.
pub(super) const PUSH_BYTES: u32 = 32;

/// One post subpass's pipeline.
pub(super) struct PostStage {
    /// Global subpass index in the plan.
    pub subpass: usize,
    pub layout: PipelineLayout,
    pub set_layout: DescriptorSetLayout,
    pub pipeline: Pipeline,
}

/// Samplers of the post passes: bilinear for filtered taps, nearest for depth and texel reads.
pub(super) struct PostSamplers {
    pub linear: Sampler,
    pub nearest: Sampler,
}

pub(super) fn samplers(device: &Arc<Device>) -> gpu::Result<PostSamplers> {
    let info = |f: vk::Filter| {
        vk::SamplerCreateInfo::default()
            .mag_filter(f)
            .min_filter(f)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
    };
    Ok(PostSamplers {
        linear: Sampler::new(device, &info(vk::Filter::LINEAR), "post sampler (linear)")?,
        nearest: Sampler::new(device, &info(vk::Filter::NEAREST), "post sampler (nearest)")?,
    })
}

fn shader(kind: PostKind, preset: Preset) -> String {
    match kind {
        PostKind::Ssao => preset.shader("post/ssao.frag"),
        PostKind::SsaoBlur => "post/ssao_blur.frag".into(),
        PostKind::BloomDown(_) => "post/bloom_down.frag".into(),
        PostKind::BloomUp(_) => "post/bloom_up.frag".into(),
        PostKind::Tonemap => "post/composite.frag".into(),
        PostKind::Fxaa => "post/fxaa.frag".into(),
    }
}

/// Pipelines of every post subpass of `plan`; `render_passes[i]` is plan pass `i`.
pub(super) fn build_stages(
    device: &Arc<Device>,
    plan: &Plan,
    render_passes: &[vk::RenderPass],
    frame_set_layout: vk::DescriptorSetLayout,
) -> gpu::Result<Vec<PostStage>> {
    let vs = gpu::ShaderModule::new(device, "lighting/fullscreen.vert")?;
    let mut stages = Vec::new();
    for (i, sp) in plan.subpasses.iter().enumerate() {
        let Some(kind) = sp.post else { continue };
        let set_layout = DescriptorSetLayout::fragment_samplers(
            device,
            sp.samples.len() as u32,
            &format!("{} set layout", sp.name),
        )?;
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(PUSH_BYTES)];
        let layout = PipelineLayout::new(
            device,
            &[frame_set_layout, set_layout.raw],
            &push,
            &format!("{} pipeline layout", sp.name),
        )?;
        let fs = gpu::ShaderModule::new(device, &shader(kind, plan.settings.gbuffer))?;
        let desc =
            gpu::GraphicsPipelineDesc::new(&sp.name, layout.raw, render_passes[sp.pass], 0, vs.raw, Some(fs.raw));
        let pipeline = Pipeline::graphics(device, &desc)?;
        stages.push(PostStage { subpass: i, layout, set_layout, pipeline });
    }
    Ok(stages)
}

/// Descriptor sets of the post stages for one set of targets (one set per stage).
pub(super) struct PostSets {
    _pool: DescriptorPool,
    pub sets: Vec<vk::DescriptorSet>,
}

pub(super) fn build_sets(
    device: &Arc<Device>,
    plan: &Plan,
    stages: &[PostStage],
    targets: &Targets,
    samplers: &PostSamplers,
) -> gpu::Result<Option<PostSets>> {
    if stages.is_empty() {
        return Ok(None);
    }
    let total: u32 = stages.iter().map(|s| plan.subpasses[s.subpass].samples.len() as u32).sum();
    let pool = DescriptorPool::new(
        device,
        stages.len() as u32,
        &[vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: total.max(1) }],
        "post descriptor pool",
    )?;
    let layouts: Vec<_> = stages.iter().map(|s| s.set_layout.raw).collect();
    let sets = pool.allocate(&layouts)?;
    let mut infos = Vec::new();
    for (stage, &set) in stages.iter().zip(&sets) {
        for (b, &a) in plan.subpasses[stage.subpass].samples.iter().enumerate() {
            let depth = a == plan::DEPTH;
            let nearest = depth || plan.attachments[a as usize].slot == plan::Slot::AoRaw;
            let layout = if depth {
                vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL
            } else {
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
            };
            let view = targets.sampled_view(a).expect("sampled attachments are owned");
            let sampler = if nearest { samplers.nearest.raw } else { samplers.linear.raw };
            infos.push((
                set,
                b as u32,
                [vk::DescriptorImageInfo::default().sampler(sampler).image_view(view).image_layout(layout)],
            ));
        }
    }
    let writes: Vec<_> = infos
        .iter()
        .map(|(set, b, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(*set)
                .dst_binding(*b)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(info)
        })
        .collect();
    // SAFETY: fresh sets; every binding of every set is written; views and samplers outlive them.
    unsafe { device.raw().update_descriptor_sets(&writes, &[]) };
    Ok(Some(PostSets { _pool: pool, sets }))
}
