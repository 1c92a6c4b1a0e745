//! Full-screen post passes (SSAO, its blur, the bloom chain, the tonemap with bloom, FXAA):
//! one render pass of one subpass each, writing one image from images earlier passes stored.
//! Set 0 is the frame set, set 1 the sampled images in [`SubpassPlan::samples`] order; the
//! push constants say what each effect needs.
//!
//! [`SubpassPlan::samples`]: crate::render::plan::SubpassPlan::samples

use super::{desc, BuildCtx, FrameCtx, Pass, SizeCtx};
use crate::render::plan::{self, PostKind};
use crate::render::{BloomSettings, SsaoSettings};
use crate::vk::{self as gpu, DescriptorPool, DescriptorSetLayout, Encoder, Pipeline, PipelineLayout, ShaderModule};
use ash::vk;

/// Push constants of every post pipeline fit in this many bytes.
const PUSH_BYTES: u32 = 32;

pub struct Post {
    kind: PostKind,
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
    /// Plan attachments sampled (binding order).
    samples: Vec<u32>,
    /// Frame-size shifts of those attachments, for texel sizes.
    shifts: Vec<u32>,
    target_shift: u32,
    ssao: SsaoSettings,
    bloom: BloomSettings,
    bloom_levels: u32,
    /// Size-dependent: (pool, set) with the sampled images' views.
    sampled: Option<(DescriptorPool, vk::DescriptorSet)>,
}

fn shader(kind: PostKind, preset: crate::render::Preset) -> String {
    match kind {
        PostKind::Ssao => preset.shader("post/ssao.frag"),
        PostKind::SsaoBlur => "post/ssao_blur.frag".into(),
        PostKind::BloomDown(_) => "post/bloom_down.frag".into(),
        PostKind::BloomUp(_) => "post/bloom_up.frag".into(),
        PostKind::Tonemap => "post/composite.frag".into(),
        PostKind::Fxaa => "post/fxaa.frag".into(),
        PostKind::Taa => "post/taa.frag".into(),
        PostKind::Upscale => "post/upscale.frag".into(),
    }
}

impl Post {
    pub fn new(ctx: &mut BuildCtx, kind: PostKind) -> gpu::Result<Post> {
        let device = ctx.device;
        let sp = &ctx.plan.subpasses[ctx.subpass];
        let set_layout = DescriptorSetLayout::fragment_samplers(
            device,
            sp.samples.len() as u32,
            &format!("{} set layout", sp.name),
        )?;
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(PUSH_BYTES)];
        let layout = PipelineLayout::new(
            device,
            &[ctx.frame_layout.raw, set_layout.raw],
            &push,
            &format!("{} pipeline layout", sp.name),
        )?;
        let vs = ShaderModule::new(device, "lighting/fullscreen.vert")?;
        // Multisampled inputs (MSAA: depth, normals, the accumulation) are read per sample
        // with texelFetch by the shader's `#msaa` variant.
        let multisampled = sp.samples.iter().any(|&a| ctx.plan.attachments[a as usize].samples > 1);
        let mut key = shader(kind, ctx.plan.settings.gbuffer);
        if multisampled {
            key.push_str("#msaa");
        }
        let fs = ShaderModule::new(device, &key)?;
        let pipeline = Pipeline::graphics(device, &desc(ctx, &sp.name, layout.raw, vs.raw, Some(fs.raw)))?;
        let shift = |a: u32| ctx.plan.attachments[a as usize].shift;
        let target = sp.colors[0].0;
        Ok(Post {
            kind,
            set_layout,
            layout,
            pipeline,
            shifts: sp.samples.iter().map(|&a| shift(a)).collect(),
            samples: sp.samples.clone(),
            target_shift: shift(target),
            ssao: ctx.settings.ssao,
            bloom: ctx.settings.bloom,
            bloom_levels: ctx.plan.settings.bloom_levels,
            sampled: None,
        })
    }

    /// The effect's push constants for a frame.
    fn push(&self, frame: &FrameCtx) -> [u32; 8] {
        let p = frame.params;
        // Texel sizes of the images (the output's size, shifted), which with a render scale
        // below 1 are larger than the part the scene fills.
        let image = frame.targets.extent;
        let texel = |shift: u32| {
            let w = (image.width >> shift).max(1);
            let h = (image.height >> shift).max(1);
            [1.0 / w as f32, 1.0 / h as f32]
        };
        // The part of an image at `shift` the scene fills (all of it at render scale 1).
        let region = |shift: u32| {
            let w = (p.extent.width >> shift).max(1);
            let h = (p.extent.height >> shift).max(1);
            [w as f32, h as f32]
        };
        let f = |v: f32| v.to_bits();
        let mut push = [0u32; 8];
        match self.kind {
            PostKind::Ssao => {
                let s = self.ssao;
                push[..4].copy_from_slice(&[f(s.radius), f(s.bias), f(s.power), s.samples.clamp(1, 64)]);
            }
            PostKind::SsaoBlur => {}
            PostKind::BloomDown(k) => {
                let (t, r) = (texel(self.shifts[0]), region(self.shifts[0]));
                push[..6].copy_from_slice(&[
                    f(t[0]),
                    f(t[1]),
                    f(self.bloom.threshold),
                    u32::from(k == 1),
                    f(r[0]),
                    f(r[1]),
                ]);
            }
            PostKind::BloomUp(_) => {
                let (b, t, r) = (texel(self.shifts[1]), texel(self.target_shift), region(self.shifts[1]));
                push[..6].copy_from_slice(&[f(b[0]), f(b[1]), f(t[0]), f(t[1]), f(r[0]), f(r[1])]);
            }
            PostKind::Tonemap => {
                let scale = self.bloom.intensity / self.bloom_levels.max(1) as f32;
                let t = texel(self.target_shift);
                // The bloom's top level: the second image sampled.
                let r = region(self.shifts.get(1).copied().unwrap_or(1));
                push[..8].copy_from_slice(&[
                    f(p.exposure),
                    p.display_op,
                    p.meter_stride,
                    f(scale),
                    f(t[0]),
                    f(t[1]),
                    f(r[0]),
                    f(r[1]),
                ]);
            }
            PostKind::Fxaa => {
                let t = texel(self.target_shift);
                push[..2].copy_from_slice(&[f(t[0]), f(t[1])]);
            }
            // Built by `passes::taa`, never here.
            PostKind::Taa => {}
            PostKind::Upscale => {
                let t = texel(0);
                let scale = [p.extent.width as f32 * t[0], p.extent.height as f32 * t[1]];
                push[..4].copy_from_slice(&[f(t[0]), f(t[1]), f(scale[0]), f(scale[1])]);
            }
        }
        push
    }
}

impl Pass for Post {
    /// Meters the exposure into the meter (`frame_data::reset_meter`).
    fn prepare(&mut self, ctx: &mut super::PrepareCtx) {
        crate::render::passes::frame_data::reset_meter(ctx);
    }

    fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        let n = self.samples.len() as u32;
        let pool = DescriptorPool::new(
            ctx.device,
            1,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: n.max(1) }],
            "post descriptor pool",
        )?;
        let set = pool.allocate(&[self.set_layout.raw])?[0];
        let images: Vec<_> = self
            .samples
            .iter()
            .map(|&a| {
                let depth = a == plan::DEPTH;
                let at = &ctx.plan.attachments[a as usize];
                let nearest = depth || at.slot == plan::Slot::AoRaw || at.samples > 1;
                let layout = if depth {
                    vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL
                } else {
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
                };
                let view = ctx.targets.sampled_view(a).expect("sampled attachments are owned");
                let sampler = if nearest { ctx.samplers.nearest.raw } else { ctx.samplers.linear.raw };
                (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, view, layout, sampler)
            })
            .collect();
        ctx.device.write_image_set(set, &images);
        if let Some(old) = self.sampled.replace((pool, set)) {
            ctx.retired.retire(old);
        }
        Ok(())
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let (_, set) = self.sampled.as_ref().expect("resized before the first frame");
        enc.bind(&self.pipeline, &self.layout, &[frame.frame_set(), *set]);
        enc.push_bytes(&self.layout, vk::ShaderStageFlags::FRAGMENT, bytemuck::cast_slice(&self.push(frame)));
        enc.draw(3, 1, 0, 0);
    }
}
