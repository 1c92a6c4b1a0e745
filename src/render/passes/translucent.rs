//! The deferred FORWARD subpass: the emission of emissive opaque surfaces (drawn again over
//! the G-buffer pass's depth, additive), light bulbs (small emissive spheres at the point and
//! spot lights) and translucent surfaces, forward-lit, over the accumulation with depth
//! read-only. The forward reference draws bulbs and translucent surfaces after its opaque
//! pass (which shades emission itself).

use super::{desc, lit_shader, BuildCtx, FrameCtx, Pass};
use crate::render::frame::FrameSlot;
use crate::render::queries::{Counter, QueryResults};
use crate::render::scene_gpu::{scene_vertex, volume_vertex, Draw, SCENE_STAGES};
use crate::render::{DebugView, FrameStats};
use crate::vk::{self as gpu, BlendMode, DepthMode, Encoder, Pipeline, ShaderModule};
use ash::vk;

/// Radius of the light bulbs in world units.
const BULB_RADIUS: f32 = 0.08;

pub struct Translucent {
    /// `None` with bulbs off.
    bulbs: Option<Pipeline>,
    /// Back faces (front culled), then front faces (back culled), so a closed surface
    /// composites its far side under its near side whatever the triangle order.
    faces: [Pipeline; 2],
    /// Samples that passed the depth test (the deferred subpass only).
    counter: Option<Counter>,
    /// Translucent surfaces to draw, looping over their cluster lists (forward+).
    reads_lists: bool,
    /// The deferred subpass with emissive opaque draws: their emission, additive.
    emissive: Option<Pipeline>,
}

impl Translucent {
    /// The deferred subpass (counted).
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Translucent> {
        let counter = ctx.queries.counter("forward", false, true);
        Translucent::build(ctx, Some(counter), true)
    }

    /// Pipelines for the subpass of `ctx`; `counter` counts its samples. With `cluster_lists`
    /// translucent surfaces loop over their fragment's cluster list (forward+), else over
    /// every light (the forward reference).
    pub fn build(ctx: &BuildCtx, counter: Option<Counter>, cluster_lists: bool) -> gpu::Result<Translucent> {
        let layout = ctx.scene.layout.raw;
        let bulbs = if ctx.settings.bulbs {
            let vs = ShaderModule::new(ctx.device, "forward/bulb.vert")?;
            let fs = ShaderModule::new(ctx.device, "forward/bulb.frag")?;
            let mut d = desc(ctx, "light bulbs", layout, vs.raw, Some(fs.raw));
            d.vertex = Some(volume_vertex());
            d.cull = vk::CullModeFlags::BACK;
            d.depth = DepthMode::REVERSE_Z_READ;
            Some(Pipeline::graphics(ctx.device, &d)?)
        } else {
            None
        };
        let vs = ShaderModule::new(ctx.device, "forward/scene.vert")?;
        let fs = ShaderModule::new(
            ctx.device,
            &lit_shader(ctx, if cluster_lists { "forward/translucent.frag" } else { "forward/translucent_all.frag" }),
        )?;
        let faces = |name: &'static str, cull: vk::CullModeFlags| {
            let mut d = desc(ctx, name, layout, vs.raw, Some(fs.raw));
            d.vertex = Some(scene_vertex());
            d.depth = DepthMode::REVERSE_Z_READ;
            d.blend = BlendMode::Alpha;
            d.cull = cull;
            Pipeline::graphics(ctx.device, &d)
        };
        let faces = [
            faces("translucent back faces", vk::CullModeFlags::FRONT)?,
            faces("translucent front faces", vk::CullModeFlags::BACK)?,
        ];
        let reads_lists = cluster_lists && !ctx.scene.translucent.is_empty();
        // The deferred subpass only (cluster_lists): the forward reference's opaque pass
        // shades emission with the rest.
        let emissive = if cluster_lists && !ctx.scene.emissive.is_empty() {
            let vs = ShaderModule::new(ctx.device, "forward/emission.vert")?;
            let fs = ShaderModule::new(ctx.device, "forward/emissive.frag")?;
            let mut d = desc(ctx, "emission", layout, vs.raw, Some(fs.raw));
            d.vertex = Some(crate::render::scene_gpu::position_uv_vertex());
            d.depth = DepthMode::REVERSE_Z_READ;
            d.blend = BlendMode::Additive;
            d.cull = vk::CullModeFlags::BACK;
            Some(Pipeline::graphics(ctx.device, &d)?)
        } else {
            None
        };
        Ok(Translucent { bulbs, faces, counter, reads_lists, emissive })
    }

    /// A small emissive sphere at every point and spot light.
    fn draw_bulbs(&self, enc: &Encoder, frame: &FrameCtx) {
        let (Some(pipeline), volumes) = (&self.bulbs, frame.slot.counts.volumes()) else { return };
        if volumes == 0 {
            return;
        }
        let s = frame.scene;
        enc.bind(pipeline, &s.layout, &[frame.frame_set()]);
        // The scene layout's push range starts with the bulb radius for this pipeline.
        enc.push(&s.layout, SCENE_STAGES, &BULB_RADIUS);
        s.volumes.bind(enc);
        s.volumes.draw(enc, s.volumes.sphere, volumes, 0);
    }

    /// Translucent draws, farthest first (sorted per frame by the distance of their
    /// centres), each as its back faces then its front faces.
    fn draw_translucent(&self, enc: &Encoder, frame: &FrameCtx) {
        let eye = frame.params.eye;
        let mut order: Vec<&Draw> = frame.scene.translucent.iter().collect();
        order.sort_by(|a, b| (b.centre - eye).length_squared().total_cmp(&(a.centre - eye).length_squared()));
        for d in &order {
            for faces in &self.faces {
                frame.scene.draw_list(enc, faces, frame.frame_set(), std::iter::once(*d));
            }
        }
    }

    /// Emission, bulbs and translucent surfaces (the forward reference: the last two).
    pub fn draw(&self, enc: &Encoder, frame: &FrameCtx) {
        if let Some(pipeline) = &self.emissive {
            let _l = enc.label("emission");
            frame.scene.draw_list(enc, pipeline, frame.frame_set(), frame.scene.emissive.iter());
        }
        self.draw_bulbs(enc, frame);
        self.draw_translucent(enc, frame);
    }
}

impl Pass for Translucent {
    /// Reads the lights (the first such pass packs them) and counts light-list reads into
    /// the meter (`frame_data::prepare_lights`, `frame_data::reset_meter`).
    fn prepare(&mut self, ctx: &mut super::PrepareCtx) {
        crate::render::passes::frame_data::prepare_lights(ctx);
        crate::render::passes::frame_data::reset_meter(ctx);
    }

    /// Forward+: every translucent draw loops over its pixel's cluster list.
    fn reads_cluster_lists(&self, _params: &super::super::frame::FrameParams) -> bool {
        self.reads_lists
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        // G-buffer views and the heat map show what the G-buffer and lights hold.
        let view = frame.params.debug_view;
        let shows_lighting = !view.replaces_lighting() && view != DebugView::LightHeat;
        let draw = || {
            if shows_lighting {
                self.draw(enc, frame);
            }
        };
        match self.counter {
            Some(c) => frame.counted(enc, c, draw),
            None => draw(),
        }
    }

    fn stats(&self, results: &QueryResults, _slot: &FrameSlot, stats: &mut FrameStats) {
        if let Some(c) = self.counter {
            stats.forward_samples = results.samples(c).unwrap_or(0);
        }
    }
}
