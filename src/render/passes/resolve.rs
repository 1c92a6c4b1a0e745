//! RESOLVE subpass: the HDR accumulation (an input attachment) exposed, tonemapped (or shown
//! raw / as a heat map by the debug views) into the LDR target, optionally metering the
//! frame's luminance for auto exposure. With bloom a post pass tonemaps instead.

use super::{desc, BuildCtx, FrameCtx, Pass, SizeCtx};
use crate::render::plan;
use crate::vk::{self as gpu, DescriptorPool, DescriptorSetLayout, Encoder, Pipeline, PipelineLayout, ShaderModule};
use ash::vk;

/// Push constants; mirrors `shaders/post/tonemap.frag`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct ResolvePush {
    exposure: f32,
    op: u32,
    meter_stride: u32,
    _pad: u32,
}

pub struct Resolve {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
    /// Size-dependent: (pool, set) with the accumulation's view.
    input: Option<(DescriptorPool, vk::DescriptorSet)>,
}

impl Resolve {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Resolve> {
        let device = ctx.device;
        let set_layout = DescriptorSetLayout::new(
            device,
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::INPUT_ATTACHMENT)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)],
            "resolve set layout",
        )?;
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            .size(std::mem::size_of::<ResolvePush>() as u32)];
        let layout =
            PipelineLayout::new(device, &[ctx.frame_layout.raw, set_layout.raw], &push, "resolve pipeline layout")?;
        let vs = ShaderModule::new(device, "lighting/fullscreen.vert")?;
        // With MSAA: the variant that tonemaps each sample of the accumulation, then averages.
        let multisampled = ctx.plan.attachments[plan::ACCUM as usize].samples > 1;
        let fs = ShaderModule::new(device, if multisampled { "post/tonemap.frag#msaa" } else { "post/tonemap.frag" })?;
        let pipeline = Pipeline::graphics(device, &desc(ctx, "resolve (tonemap)", layout.raw, vs.raw, Some(fs.raw)))?;
        Ok(Resolve { set_layout, layout, pipeline, input: None })
    }
}

impl Pass for Resolve {
    /// Meters the exposure into the meter (`frame_data::reset_meter`).
    fn prepare(&mut self, ctx: &mut super::PrepareCtx) {
        crate::render::passes::frame_data::reset_meter(ctx);
    }

    fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        let pool = DescriptorPool::new(
            ctx.device,
            1,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::INPUT_ATTACHMENT, descriptor_count: 1 }],
            "resolve descriptor pool",
        )?;
        let set = pool.allocate(&[self.set_layout.raw])?[0];
        let accum = ctx.targets.image(plan::ACCUM).expect("the accumulation is owned");
        let layout = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        ctx.device.write_image_set(
            set,
            &[(vk::DescriptorType::INPUT_ATTACHMENT, accum.view.raw, layout, vk::Sampler::null())],
        );
        if let Some(old) = self.input.replace((pool, set)) {
            ctx.retired.retire(old);
        }
        Ok(())
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let (_, set) = self.input.as_ref().expect("resized before the first frame");
        let p = frame.params;
        let push = ResolvePush { exposure: p.exposure, op: p.display_op, meter_stride: p.meter_stride, _pad: 0 };
        enc.bind(&self.pipeline, &self.layout, &[frame.frame_set(), *set]);
        enc.push(&self.layout, vk::ShaderStageFlags::FRAGMENT, &push);
        enc.draw(3, 1, 0, 0);
    }
}
