//! TAA resolve (`--aa taa`, `shaders/post/taa.frag`): a full-screen post pass after the
//! tonemap that blends the jittered, tonemapped frame with the history reprojected by the
//! motion target, and writes the output and the next history.
//!
//! The pass owns its history: two colour images (RGBA16F: colour, frames of history) and two
//! depth images (R32F: the depth each history texel was resolved at), used in turn; frame
//! `n` samples pair `(n + 1) % 2` and stores into pair `n % 2` (storage images, GENERAL
//! layout). They are made at each resize (the history starts empty), and a barrier before
//! each frame orders the last frame's stores before this frame's reads and the frame
//! before's reads before this frame's stores ([`Pass::begin_frame`]). A history reset (camera
//! cut, settings change: [`PrepareCtx::history_reset`]) makes the next frame ignore it.
//!
//! The jitter is Halton(2, 3) over [`JITTER_PHASES`] frames ([`jitter`]).

use super::{desc, BuildCtx, FrameCtx, Pass, PrepareCtx, SizeCtx};
use crate::render::DebugView;
use crate::vk::{
    self as gpu, image_barrier, DescriptorPool, DescriptorSetLayout, Encoder, Image, ImageDesc, Pipeline,
    PipelineLayout, ShaderModule,
};
use ash::vk;
use std::cell::Cell;

/// Frames of the jitter sequence before it repeats.
pub const JITTER_PHASES: u64 = 16;

/// The history's colour format (colour, frames of history in alpha).
pub const HISTORY_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// The history's depth format.
pub const HISTORY_DEPTH_FORMAT: vk::Format = vk::Format::R32_SFLOAT;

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
/// (index 0 is the pixel corner), repeating every [`JITTER_PHASES`] frames.
pub fn jitter(n: u64) -> glam::Vec2 {
    let i = n % JITTER_PHASES + 1;
    glam::Vec2::new(halton(i, 2), halton(i, 3)) - 0.5
}

/// The set-1 bindings, as `taa.frag` numbers them.
const BINDINGS: [vk::DescriptorType; 7] = [
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER, // ldr
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER, // depth
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER, // motion
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER, // history (last frame's)
    vk::DescriptorType::COMBINED_IMAGE_SAMPLER, // history depth (last frame's)
    vk::DescriptorType::STORAGE_IMAGE,          // history out
    vk::DescriptorType::STORAGE_IMAGE,          // history depth out
];

/// The size-dependent history: images and the two sets that read one pair and write the other.
struct History {
    colour: [Image; 2],
    depth: [Image; 2],
    /// `sets[i]` writes pair `i` and reads the other.
    sets: [vk::DescriptorSet; 2],
    _pool: DescriptorPool,
}

pub struct Taa {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    pipeline: Pipeline,
    /// Plan attachments sampled: the tonemapped frame, depth, motion.
    samples: Vec<u32>,
    history: Option<History>,
    /// The history images were just made (UNDEFINED until the next frame's barrier).
    fresh: Cell<bool>,
    /// A reset was asked for since the last recorded frame.
    reset: Cell<bool>,
    /// The pair the frame being recorded writes, and whether it may read the other.
    current: Cell<usize>,
    valid: Cell<bool>,
}

impl Taa {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Taa> {
        let device = ctx.device;
        let sp = &ctx.plan.subpasses[ctx.subpass];
        let bindings: Vec<_> = BINDINGS
            .iter()
            .enumerate()
            .map(|(i, &ty)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(ty)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        let set_layout = DescriptorSetLayout::new(device, &bindings, "taa set layout")?;
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(16)];
        let layout =
            PipelineLayout::new(device, &[ctx.frame_layout.raw, set_layout.raw], &push, "taa pipeline layout")?;
        let vs = ShaderModule::new(device, "lighting/fullscreen.vert")?;
        let fs = ShaderModule::new(device, "post/taa.frag")?;
        let pipeline = Pipeline::graphics(device, &desc(ctx, &sp.name, layout.raw, vs.raw, Some(fs.raw)))?;
        Ok(Taa {
            set_layout,
            layout,
            pipeline,
            samples: sp.samples.clone(),
            history: None,
            fresh: Cell::new(false),
            reset: Cell::new(true),
            current: Cell::new(0),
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
        let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
        let image = |format, name: &str| {
            Image::new(device, &ImageDesc { name, extent, format, usage, mip_levels: 1, samples: 1, lazy: false })
        };
        let colour = [image(HISTORY_FORMAT, "taa.history.0")?, image(HISTORY_FORMAT, "taa.history.1")?];
        let depth =
            [image(HISTORY_DEPTH_FORMAT, "taa.history_depth.0")?, image(HISTORY_DEPTH_FORMAT, "taa.history_depth.1")?];
        let pool = DescriptorPool::new(
            device,
            2,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 10 },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_IMAGE, descriptor_count: 4 },
            ],
            "taa descriptor pool",
        )?;
        let sets = pool.allocate(&[self.set_layout.raw, self.set_layout.raw])?;
        let sampled = |a: u32| {
            let view = ctx.targets.sampled_view(a).expect("sampled attachments are owned");
            let layout = if a == crate::render::plan::DEPTH {
                vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL
            } else {
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
            };
            (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, view, layout, ctx.samplers.nearest.raw)
        };
        let general = vk::ImageLayout::GENERAL;
        for (i, &set) in sets.iter().enumerate() {
            let (read, write) = (1 - i, i);
            let mut images: Vec<_> = self.samples.iter().map(|&a| sampled(a)).collect();
            images.extend([
                (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, colour[read].view.raw, general, ctx.samplers.linear.raw),
                (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, depth[read].view.raw, general, ctx.samplers.nearest.raw),
                (vk::DescriptorType::STORAGE_IMAGE, colour[write].view.raw, general, vk::Sampler::null()),
                (vk::DescriptorType::STORAGE_IMAGE, depth[write].view.raw, general, vk::Sampler::null()),
            ]);
            debug_assert_eq!(images.len(), BINDINGS.len());
            device.write_image_set(set, &images);
        }
        let history = History { colour, depth, sets: [sets[0], sets[1]], _pool: pool };
        if let Some(old) = self.history.replace(history) {
            ctx.retired.retire(old);
        }
        self.fresh.set(true);
        Ok(())
    }

    fn begin_frame(&self, enc: &Encoder, _frame: &FrameCtx) {
        let Some(h) = &self.history else { return };
        let fresh = self.fresh.replace(false);
        let reset = self.reset.replace(false);
        self.current.set(1 - self.current.get());
        self.valid.set(!fresh && !reset);
        use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
        let old = if fresh { L::UNDEFINED } else { L::GENERAL };
        let range = gpu::color_levels(0, 1);
        let barriers: Vec<_> = h
            .colour
            .iter()
            .chain(&h.depth)
            .map(|i| image_barrier(i.raw, range, (old, L::GENERAL), (A::SHADER_WRITE, A::SHADER_READ | A::SHADER_WRITE)))
            .collect();
        enc.barrier(S::FRAGMENT_SHADER, S::FRAGMENT_SHADER, &[], &barriers);
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let h = self.history.as_ref().expect("resized before the first frame");
        let e = frame.params.extent;
        let view = u32::from(frame.params.debug_view == DebugView::Motion);
        let push = [
            (1.0 / e.width as f32).to_bits(),
            (1.0 / e.height as f32).to_bits(),
            u32::from(self.valid.get()),
            view,
        ];
        enc.bind(&self.pipeline, &self.layout, &[frame.frame_set(), h.sets[self.current.get()]]);
        enc.push_bytes(&self.layout, vk::ShaderStageFlags::FRAGMENT, bytemuck::cast_slice(&push));
        enc.draw(3, 1, 0, 0);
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
        let all: Vec<glam::Vec2> = (0..JITTER_PHASES).map(jitter).collect();
        assert!(all.iter().all(|j| j.abs().max_element() < 0.5), "{all:?}");
        let mean = all.iter().copied().sum::<glam::Vec2>() / all.len() as f32;
        assert!(mean.abs().max_element() < 0.05, "mean {mean}");
        assert_eq!(jitter(0), glam::Vec2::new(0.0, 1.0 / 3.0 - 0.5));
        assert_eq!(jitter(JITTER_PHASES + 3), jitter(3));
    }
}
