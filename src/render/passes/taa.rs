//! TAA resolve (`--aa taa`, `shaders/post/taa.frag`): a full-screen post pass after the
//! tonemap that blends the jittered, tonemapped frame with the history reprojected by the
//! motion target, and writes the output and the next history.
//!
//! The history is two images in turn: the plan's [`Slot::History`], which the subpass writes
//! as a second colour attachment (colour; alpha: frames of history plus the depth each texel
//! was resolved at), and this pass's own copy of it, which the subpass samples. After the
//! frame's render passes the written image is copied over the sampled one
//! ([`Pass::end_frame`]), so the framebuffers need no second set for a swap.
//! The copies are made at each resize (the history starts empty, [`Pass::begin_frame`]
//! moves them out of UNDEFINED), and a history reset (camera cut, settings change:
//! [`PrepareCtx::history_reset`]) makes the next frame ignore them.
//!
//! The jitter is Halton(2, 3) over [`JITTER_PHASES`] frames ([`jitter`]).
//!
//! [`Slot::History`]: crate::render::plan::Slot::History

use super::{desc, BuildCtx, FrameCtx, Pass, PrepareCtx, SizeCtx};
use crate::render::plan::{self, Slot};
use crate::render::DebugView;
use crate::vk::{
    self as gpu, image_barrier, DescriptorPool, DescriptorSetLayout, Encoder, Image, ImageDesc, Pipeline,
    PipelineLayout, ShaderModule,
};
use ash::vk;
use std::cell::Cell;

/// Frames of the jitter sequence before it repeats at render scale 1.
pub const JITTER_PHASES: u64 = 16;

/// Frames of the jitter sequence at render `scale`: [`JITTER_PHASES`] per output pixel, so
/// 16 / scale² (a scene texel covers 1 / scale² output pixels, and each of them should see
/// as many samples as natively), at most 256 (scale 0.25).
pub fn jitter_phases(scale: f32) -> u64 {
    let s = scale.clamp(0.25, 1.0);
    ((JITTER_PHASES as f32 / (s * s)).round() as u64).clamp(JITTER_PHASES, 16 * JITTER_PHASES)
}

/// The radical inverse of `i` in base `b` (the Halton sequence's `i`-th value, in [0, 1)).
pub fn halton(mut i: u64, b: u64) -> f32 {
    let (mut f, mut r) = (1.0f64, 0.0f64);
    while i > 0 {
        f /= b as f64;
        r += f * (i % b) as f64;
        i /= b;
    }
    r as f32
}

/// The sub-pixel offset of frame `n`, in pixels within (-0.5, 0.5): Halton(2, 3) from index 1
/// (index 0 is the pixel corner), repeating every `phases` frames ([`jitter_phases`]).
pub fn jitter(n: u64, phases: u64) -> glam::Vec2 {
    let i = n % phases.max(1) + 1;
    glam::Vec2::new(halton(i, 2), halton(i, 3)) - 0.5
}

/// The size-dependent part: the sampled copy of the history and the set that reads it.
struct History {
    copy: Image,
    set: vk::DescriptorSet,
    _pool: DescriptorPool,
}

pub struct Taa {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    /// Reprojecting by the motion target (something moved since the last frame).
    moving: Pipeline,
    /// With nothing moved: no motion read, no Catmull-Rom (`TAA_MOVING` false compiles them
    /// out; on a CPU device a branch no pixel takes still costs).
    still: Pipeline,
    /// Plan attachments sampled: the tonemapped frame, depth, motion.
    samples: Vec<u32>,
    /// The plan's history attachment the subpass writes.
    written: u32,
    history: Option<History>,
    /// The copies were just made (UNDEFINED until the next frame's barrier).
    fresh: Cell<bool>,
    /// A reset was asked for since the last recorded frame.
    reset: Cell<bool>,
    /// Whether the frame being recorded may read the history.
    valid: Cell<bool>,
}

impl Taa {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Taa> {
        let device = ctx.device;
        let sp = &ctx.plan.subpasses[ctx.subpass];
        let written =
            ctx.plan.find(Slot::History).ok_or_else(|| gpu::Error::Misuse("TAA without its history".into()))?;
        // The sampled attachments, then the history copy.
        let set_layout = DescriptorSetLayout::fragment_samplers(device, sp.samples.len() as u32 + 1, "taa set layout")?;
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(16)];
        let layout =
            PipelineLayout::new(device, &[ctx.frame_layout.raw, set_layout.raw], &push, "taa pipeline layout")?;
        let vs = ShaderModule::new(device, "lighting/fullscreen.vert")?;
        let fs = ShaderModule::new(device, "post/taa.frag")?;
        let variant = |moving: bool| {
            let mut d = desc(ctx, &sp.name, layout.raw, vs.raw, Some(fs.raw));
            d.color_attachments = sp.colors.len() as u32;
            let words = ctx.config.with_pass_word(u32::from(moving));
            d.specialization = &words;
            Pipeline::graphics(device, &d)
        };
        let (moving, still) = (variant(true)?, variant(false)?);
        Ok(Taa {
            set_layout,
            layout,
            moving,
            still,
            samples: sp.samples.clone(),
            written,
            history: None,
            fresh: Cell::new(false),
            reset: Cell::new(true),
            valid: Cell::new(false),
        })
    }
}

impl Pass for Taa {
    fn prepare(&mut self, ctx: &mut PrepareCtx) {
        if ctx.history_reset {
            self.reset.set(true);
        }
    }

    fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        let device = ctx.device;
        let extent = ctx.targets.extent;
        let usage = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED;
        let format = ctx.plan.attachments[self.written as usize].format;
        let name = "taa.history.copy";
        let copy = Image::new(
            device,
            &ImageDesc { name, extent, format, usage, mip_levels: 1, samples: 1, lazy: false, cube: false },
        )?;
        let n = self.samples.len() as u32 + 1;
        let pool = DescriptorPool::new(
            device,
            1,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: n }],
            "taa descriptor pool",
        )?;
        let set = pool.allocate(&[self.set_layout.raw])?[0];
        let sampler = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let read = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        let mut images: Vec<_> = self
            .samples
            .iter()
            .map(|&a| {
                let view = ctx.targets.sampled_view(a).expect("sampled attachments are owned");
                let layout = if a == plan::DEPTH { vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL } else { read };
                (sampler, view, layout, ctx.samplers.nearest.raw)
            })
            .collect();
        // Bilinear: the taps of the Catmull-Rom filter.
        images.push((sampler, copy.view.raw, read, ctx.samplers.linear.raw));
        device.write_image_set(set, &images);
        if let Some(old) = self.history.replace(History { copy, set, _pool: pool }) {
            ctx.retired.retire(old);
        }
        self.fresh.set(true);
        Ok(())
    }

    fn begin_frame(&self, enc: &Encoder, _frame: &FrameCtx) {
        let Some(h) = &self.history else { return };
        let fresh = self.fresh.replace(false);
        let reset = self.reset.replace(false);
        self.valid.set(!fresh && !reset);
        if fresh {
            // A new copy: into the layout the subpass samples it in (its contents unused).
            use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
            let range = gpu::color_levels(0, 1);
            let to_read = |i: &Image| {
                image_barrier(i.raw, range, (L::UNDEFINED, L::SHADER_READ_ONLY_OPTIMAL), (A::empty(), A::SHADER_READ))
            };
            enc.barrier(S::TOP_OF_PIPE, S::FRAGMENT_SHADER, &[], &[to_read(&h.copy)]);
        }
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let h = self.history.as_ref().expect("resized before the first frame");
        // The output's texel (the scene's size is the frame's viewport).
        let e = frame.targets.extent;
        let view = u32::from(frame.params.debug_view == DebugView::Motion);
        let push =
            [(1.0 / e.width as f32).to_bits(), (1.0 / e.height as f32).to_bits(), u32::from(self.valid.get()), view];
        let still = frame.params.temporal.as_ref().is_some_and(|t| t.still);
        enc.bind(if still { &self.still } else { &self.moving }, &self.layout, &[frame.frame_set(), h.set]);
        enc.push_bytes(&self.layout, vk::ShaderStageFlags::FRAGMENT, bytemuck::cast_slice(&push));
        enc.draw(3, 1, 0, 0);
    }

    /// The written history over the copy: after this frame's subpass sampled it (and the
    /// render pass left the written image in TRANSFER_SRC), before the next frame samples it.
    fn end_frame(&self, enc: &Encoder, frame: &FrameCtx) {
        let Some(h) = &self.history else { return };
        use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
        let range = gpu::color_levels(0, 1);
        let (read, dst) = (L::SHADER_READ_ONLY_OPTIMAL, L::TRANSFER_DST_OPTIMAL);
        let before = image_barrier(h.copy.raw, range, (read, dst), (A::empty(), A::TRANSFER_WRITE));
        enc.barrier(S::FRAGMENT_SHADER, S::TRANSFER, &[], &[before]);
        let src = frame.targets.image(self.written).expect("the history attachment is owned");
        enc.copy_color_image(src.raw, h.copy.raw, frame.targets.extent);
        let after = image_barrier(h.copy.raw, range, (dst, read), (A::TRANSFER_WRITE, A::SHADER_READ));
        enc.barrier(S::TRANSFER, S::FRAGMENT_SHADER, &[], &[after]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Halton by hand: base 2 is 1/2, 1/4, 3/4, 1/8, 5/8; base 3 is 1/3, 2/3, 1/9, 4/9, 7/9.
    #[test]
    fn halton_by_hand() {
        let b2: Vec<f32> = (1..=5).map(|i| halton(i, 2)).collect();
        let b3: Vec<f32> = (1..=5).map(|i| halton(i, 3)).collect();
        assert_eq!(b2, [0.5, 0.25, 0.75, 0.125, 0.625]);
        for (got, want) in b3.iter().zip([1.0 / 3.0, 2.0 / 3.0, 1.0 / 9.0, 4.0 / 9.0, 7.0 / 9.0]) {
            assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        }
    }

    /// The jitter stays inside the pixel, averages near its centre over a cycle, and repeats.
    #[test]
    fn jitter_covers_the_pixel_and_repeats() {
        let all: Vec<glam::Vec2> = (0..JITTER_PHASES).map(|n| jitter(n, JITTER_PHASES)).collect();
        assert!(all.iter().all(|j| j.abs().max_element() < 0.5), "{all:?}");
        let mean = all.iter().copied().sum::<glam::Vec2>() / all.len() as f32;
        assert!(mean.abs().max_element() < 0.05, "mean {mean}");
        assert_eq!(jitter(0, JITTER_PHASES), glam::Vec2::new(0.0, 1.0 / 3.0 - 0.5));
        assert_eq!(jitter(JITTER_PHASES + 3, JITTER_PHASES), jitter(3, JITTER_PHASES));
        assert_ne!(jitter(JITTER_PHASES + 3, 64), jitter(3, 64));
    }

    /// 16 / scale², rounded: 16 at 1 (and above 0.9), 64 at 0.5, 131 at 0.35, 256 at 0.25.
    #[test]
    fn phases_grow_as_the_scale_shrinks() {
        let got: Vec<u64> = [1.0, 0.9, 0.5, 0.35, 0.25, 0.1].iter().map(|&s| jitter_phases(s)).collect();
        assert_eq!(got, [16, 20, 64, 131, 256, 256]);
    }
}
