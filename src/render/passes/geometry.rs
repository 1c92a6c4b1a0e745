//! GEOMETRY subpass: the opaque meshes into the G-buffer targets and reverse-Z depth (with
//! TAA, also their screen-space motion into the motion target).

use super::{desc, BuildCtx, FrameCtx, Pass};
use crate::render::queries::{Counter, QueryResults};
use crate::render::scene_gpu::scene_vertex;
use crate::render::{frame::FrameSlot, FrameStats};
use crate::vk::{self as gpu, DepthMode, Encoder, Pipeline, ShaderModule};
use ash::vk;

pub struct Geometry {
    pipeline: Pipeline,
    /// The `+motion` shaders: draws numbered by their first instance (`SceneGpu::prev_models`).
    motion: bool,
    /// Fragment invocations and samples that passed the depth test.
    counter: Counter,
}

impl Geometry {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Geometry> {
        let preset = ctx.settings.gbuffer;
        // With TAA, the variants that also write the motion (nothing of it otherwise).
        let motion = ctx.plan.find(crate::render::plan::Slot::Motion).is_some();
        let suffix = if motion { "+motion" } else { "" };
        let vs = ShaderModule::new(ctx.device, &(preset.shader("gbuffer/geometry.vert") + suffix))?;
        // With the MSAA list, the variant that also writes each sample's depth as a colour.
        let list = ctx.plan.find(crate::render::plan::Slot::SampleDepth).is_some();
        let key = preset.shader("gbuffer/geometry.frag") + suffix + if list { "#msaa" } else { "" };
        let fs = ShaderModule::new(ctx.device, &key)?;
        let mut d = desc(ctx, "geometry", ctx.scene.layout.raw, vs.raw, Some(fs.raw));
        d.vertex = Some(scene_vertex());
        d.cull = vk::CullModeFlags::BACK;
        d.depth = DepthMode::REVERSE_Z_WRITE;
        d.color_attachments = ctx.plan.subpasses[ctx.subpass].colors.len() as u32;
        Ok(Geometry {
            pipeline: Pipeline::graphics(ctx.device, &d)?,
            motion,
            counter: ctx.queries.counter("geometry", true, true),
        })
    }
}

impl Pass for Geometry {
    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let (scene, set) = (frame.scene, frame.frame_set());
        frame.counted(enc, self.counter, || {
            scene.draw_list_numbered(enc, &self.pipeline, set, &scene.opaque, self.motion)
        });
    }

    fn stats(&self, results: &QueryResults, _slot: &FrameSlot, stats: &mut FrameStats) {
        stats.geometry_samples = results.samples(self.counter).unwrap_or(0);
    }
}
