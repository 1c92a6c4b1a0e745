//! GEOMETRY subpass: the opaque meshes into the G-buffer targets and reverse-Z depth (with
//! TAA, also their screen-space motion into the motion target).

use super::{desc, BuildCtx, FrameCtx, Pass};
use crate::render::queries::{Counter, QueryResults};
use crate::render::scene_gpu::scene_vertex;
use crate::render::{frame::FrameSlot, FrameStats};
use crate::vk::{self as gpu, DepthMode, Encoder, Pipeline, ShaderModule};
use ash::vk;

/// Bits of `GEOMETRY_VARIANT` (`shaders/common/geometry_variant.glsl`).
const WRITE_MOTION: u32 = 1;
const LOD_BIAS: u32 = 2;

pub struct Geometry {
    /// By `GEOMETRY_VARIANT`: one (0) without TAA; with it, with and without the motion
    /// (a frame where nothing moved leaves the motion target as cleared, 0: on a CPU device
    /// computing and writing it costs about a fifth of the subpass) and the mip bias.
    pipelines: Vec<(u32, Pipeline)>,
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
        let list = ctx.plan.find(crate::render::plan::Slot::SampleDepth).is_some();
        let colors = ctx.plan.subpasses[ctx.subpass].colors.len() as u32;
        // With the MSAA list, the variant that also writes each sample's depth as a colour.
        // `GEOMETRY_VARIANT` of the `+motion` shaders (geometry_variant.glsl).
        let build = |ctx: &BuildCtx, variant: u32| -> gpu::Result<Pipeline> {
            let suffix = if motion { "+motion" } else { "" };
            let vs = ShaderModule::new(ctx.device, &(preset.shader("gbuffer/geometry.vert") + suffix))?;
            let key = preset.shader("gbuffer/geometry.frag") + suffix + if list { "#msaa" } else { "" };
            let fs = ShaderModule::new(ctx.device, &key)?;
            let mut d = desc(ctx, "geometry", ctx.scene.layout.raw, vs.raw, Some(fs.raw));
            d.vertex = Some(scene_vertex());
            d.cull = vk::CullModeFlags::BACK;
            d.depth = DepthMode::REVERSE_Z_WRITE;
            d.color_attachments = colors;
            let words = ctx.config.with_pass_word(variant);
            d.specialization = &words;
            // The motion target is the last colour attachment.
            d.unwritten_attachments = u32::from(motion && variant & WRITE_MOTION == 0);
            Pipeline::graphics(ctx.device, &d)
        };
        // Without TAA one pipeline; with it one per variant (masking the motion target needs
        // independent blend states: without them every frame writes it).
        let variants: Vec<u32> = match (motion, ctx.device.caps.independent_blend) {
            (false, _) => vec![0],
            (true, true) => (0..4).collect(),
            (true, false) => vec![WRITE_MOTION, WRITE_MOTION | LOD_BIAS],
        };
        let pipelines = variants.iter().map(|&v| Ok((v, build(ctx, v)?))).collect::<gpu::Result<Vec<_>>>()?;
        Ok(Geometry { pipelines, motion, counter: ctx.queries.counter("geometry", true, true) })
    }
}

impl Pass for Geometry {
    /// With TAA: the draws' last model matrices (the motion variant reads them).
    fn prepare(&mut self, ctx: &mut super::PrepareCtx) {
        if self.motion {
            ctx.writes.put(crate::render::frame::FrameBinding::PrevModels, &ctx.scene.prev_models());
        }
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let (scene, set) = (frame.scene, frame.frame_set());
        let want =
            frame.params.temporal.as_ref().map_or(0, |t| {
                (if t.still { 0 } else { WRITE_MOTION }) | (if t.lod_bias < 0.0 { LOD_BIAS } else { 0 })
            });
        // The wanted variant, else one that writes the motion too.
        let pipeline = self
            .pipelines
            .iter()
            .find(|(v, _)| *v == want)
            .or_else(|| self.pipelines.iter().find(|(v, _)| *v == want | WRITE_MOTION))
            .map(|(_, p)| p)
            .expect("a pipeline for every variant");
        frame.counted(enc, self.counter, || scene.draw_list_numbered(enc, pipeline, set, &scene.opaque, self.motion));
    }

    fn stats(&self, results: &QueryResults, _slot: &FrameSlot, stats: &mut FrameStats) {
        stats.geometry_samples = results.samples(self.counter).unwrap_or(0);
    }
}
