//! The forward reference renderer's subpass: every opaque mesh shaded by looping over every
//! light per fragment (the oracle the deferred image is tested against), then the light
//! bulbs and translucent surfaces as the deferred FORWARD subpass draws them, lit by every
//! light (the deferred subpass uses the cluster lists).

use super::translucent::Translucent;
use super::{desc, lit_shader, BuildCtx, FrameCtx, Pass};
use crate::render::frame::FrameSlot;
use crate::render::queries::{Counter, QueryResults};
use crate::render::scene_gpu::scene_vertex;
use crate::render::FrameStats;
use crate::vk::{self as gpu, DepthMode, Encoder, Pipeline, ShaderModule};
use ash::vk;

pub struct ForwardReference {
    pipeline: Pipeline,
    extras: Translucent,
    counter: Counter,
}

impl ForwardReference {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<ForwardReference> {
        let vs = ShaderModule::new(ctx.device, "forward/scene.vert")?;
        let fs = ShaderModule::new(ctx.device, &lit_shader(ctx, "forward/forward.frag"))?;
        let mut d = desc(ctx, "forward", ctx.scene.layout.raw, vs.raw, Some(fs.raw));
        d.vertex = Some(scene_vertex());
        d.cull = vk::CullModeFlags::BACK;
        d.depth = DepthMode::REVERSE_Z_WRITE;
        let pipeline = Pipeline::graphics(ctx.device, &d)?;
        let counter = ctx.queries.counter("forward", true, true);
        Ok(ForwardReference { pipeline, extras: Translucent::build(ctx, None, false)?, counter })
    }
}

impl Pass for ForwardReference {
    /// Reads the lights (the first such pass packs them) and counts light-list reads into
    /// the meter (`frame_data::prepare_lights`, `frame_data::reset_meter`).
    fn prepare(&mut self, ctx: &mut super::PrepareCtx) {
        crate::render::passes::frame_data::prepare_lights(ctx);
        crate::render::passes::frame_data::reset_meter(ctx);
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        frame.counted(enc, self.counter, || {
            frame.scene.draw_list(enc, &self.pipeline, frame.frame_set(), &frame.scene.opaque)
        });
        self.extras.draw(enc, frame);
    }

    fn stats(&self, results: &QueryResults, _slot: &FrameSlot, stats: &mut FrameStats) {
        stats.geometry_samples = results.samples(self.counter).unwrap_or(0);
    }
}
