//! LIGHTING subpass: reads the G-buffer and depth as input attachments and adds every
//! light into the HDR accumulation.
//!
//! 1. Ambient + sun: one full-screen triangle over geometry pixels (depth LESS against the
//!    reverse-Z far clear), with the SSAO term when on.
//! 2. Point and spot lights, by the light-volume method, one file each: [`stencil`]
//!    (batches of 8 lights, one stencil bit each), [`backface`] (back faces behind the
//!    surface), [`fullscreen`] (every light over every geometry pixel), [`quad`] (each
//!    light's bounding rectangle on the screen) and [`clustered`] (one
//!    full-screen draw over the cluster light lists, which also writes step 1's base).
//! 3. Directional lights beyond the first: full-screen, instanced.
//!
//! Debug views replace step 1 by a decoded G-buffer target, or steps 2–3 by the stencil
//! coverage heat map; the light-volume view adds the volumes as wireframes.
//!
//! With MSAA (`--msaa N`) the inputs are multisampled. Edge detection (`--msaa-shading
//! edges`, what `auto` picks on a GPU) first marks *complex* pixels, whose samples see different
//! surfaces, in the stencil's top bit (`shaders/lighting/edge.frag`); every draw above then
//! runs at two rates: once per pixel where the bit is clear (sample 0's attributes, the mean
//! depth) and once per sample where it is set (`gl_SampleID`, sample-rate shading). The
//! light-volume batches shrink to 7 lights, one stencil bit each beside the edge bit. With
//! `--msaa-shading all` there is one rate, per sample everywhere. With `--msaa-shading list`
//! the subpass is single-sampled: one rate, once per pixel, over the geometry subpass's
//! resolves (each target's mean, the mean depth; volumes tested against sample 0's depth and
//! stencil), and a full-screen draw lists the complex pixels for the compose subpass
//! (`passes/compose.rs`), which shades them per sample.

//!
//! [`rates`] holds the rates and builds a pipeline per rate; this file holds the pass: the
//! G-buffer input set, the base draws, the debug views and the order of the draws.

mod backface;
mod clustered;
mod fullscreen;
mod quad;
mod rates;
mod stencil;

use super::compose::ComplexListSet;
use super::inputs::InputSet;
use super::{BuildCtx, FrameCtx, Pass, SizeCtx};
use crate::render::frame::FrameSlot;
use crate::render::plan::Slot;
use crate::render::queries::{Counter, QueryResults};
use crate::render::{DebugView, FrameStats, LightVolumes};
use crate::vk::{self as gpu, BlendMode, DepthMode, Encoder, Pipeline, PipelineLayout, StencilMode};
use ash::vk;
use clustered::{merged_base, Clustered};
use rates::{Kit, PerRate, Rates, Vertex, EDGE_BIT, GEOMETRY_PIXELS};

/// One way of shading the point and spot lights (`--light-volumes`): its pipelines at every
/// rate, how it records, and what its per-light queries count.
trait Method {
    /// Records the frame's point and spot lights (`heat`: the stencil-coverage heat map),
    /// each light query's draws inside `counted(query, draws)`.
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, heat: bool, counted: &dyn Fn(u32, &dyn Fn()));

    /// Per-light queries of a frame with `volumes` point and spot lights (some).
    fn light_queries(&self, _volumes: u32) -> u32 {
        1
    }

    /// Moves the per-light query results into `stats`.
    fn stats(&self, lights: &[u64], stats: &mut FrameStats) {
        stats.shaded_fragments = lights[0];
    }

    /// Records the lights together with the base (ambient + sun), in place of the base draw,
    /// where [`merged_base`] says so (the clustered method only).
    fn record_with_base(&self, _enc: &Encoder, _rates: &Rates) {}
}

/// The light-volume method `method`'s pipelines, built from `kit`.
fn build_method(kit: &Kit, method: LightVolumes) -> gpu::Result<Box<dyn Method>> {
    Ok(match method {
        LightVolumes::Stencil => Box::new(stencil::Stencil::new(kit)?),
        LightVolumes::Backface => Box::new(backface::Backface::new(kit)?),
        LightVolumes::Fullscreen => Box::new(fullscreen::Fullscreen::new(kit)?),
        LightVolumes::Quad => Box::new(quad::Quad::new(kit)?),
        LightVolumes::Clustered => Box::new(Clustered::new(kit)?),
    })
}

pub struct Lighting {
    /// Set 1: the G-buffer targets and depth (`passes/inputs.rs`).
    inputs: InputSet,
    layout: PipelineLayout,
    rates: Rates,
    /// The base: ambient + sun (blend replace).
    ambient: PerRate,
    /// Decoded G-buffer targets (debug views; a zero base for the heat map).
    debug_view: PerRate,
    /// The light-volume methods built so far: the one of the settings the pass was built
    /// with, and any a later [`Pass::configure`] switched to. Only those cost pipelines.
    methods: Vec<(LightVolumes, Box<dyn Method>)>,
    /// The directional lights beyond the first, whatever the method.
    directional: fullscreen::Directional,
    /// MSAA with edge detection: marks complex pixels in [`EDGE_BIT`]; with the list: lists them.
    edge: Option<Pipeline>,
    /// `--msaa-shading list`: the complex-pixel list (set 2) the edge draw appends to.
    list: Option<ComplexListSet>,
    /// The debug view shader without the depth test, once per pixel (the shadow atlas view).
    atlas_view: Pipeline,
    /// `Settings::lighting_floor`: the floor draw that replaces the whole subpass.
    floor: Option<Pipeline>,
    /// Light volumes as lines (needs fillModeNonSolid).
    wireframe: Option<Pipeline>,
    /// The environment over the sky (image-based lighting on).
    sky: Option<Pipeline>,
    samples: u32,
    edge_counter: Option<Counter>,
    ambient_counter: Counter,
    lights_counter: Counter,
    directional_counter: Counter,
}

impl Lighting {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Lighting> {
        let device = ctx.device;
        let inputs = InputSet::new(ctx, "lighting")?;
        let list = match ctx.plan.find(Slot::PixelAccum) {
            Some(_) => Some(ComplexListSet::new(device)?),
            None => None,
        };
        // The debug view to show, and whether the clustered pass counts its list reads.
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(8)];
        let mut sets = vec![ctx.frame_layout.raw, inputs.layout.raw];
        sets.extend(list.as_ref().map(|l| l.layout.raw));
        let layout = PipelineLayout::new(device, &sets, &push, "lighting pipeline layout")?;
        let samples = ctx.plan.raster_samples(ctx.subpass);
        let rates = Rates::new(samples, ctx.settings.msaa_shading);
        let kit = Kit::new(ctx, layout.raw, &rates)?;
        let (ambient, debug_view) = (
            kit.full("ambient+directional", "lighting/ambient_directional.frag", false, BlendMode::Replace)?,
            kit.full("debug view", "lighting/debug_view.frag", false, BlendMode::Replace)?,
        );
        let method = ctx.settings.light_volumes;
        let methods = vec![(method, build_method(&kit, method)?)];
        let directional = fullscreen::Directional::new(&kit)?;
        let edge = if rates.edges() {
            Some(edge_mark(&kit)?)
        } else if list.is_some() {
            Some(classify(&kit)?)
        } else {
            None
        };
        let atlas_view = atlas_view(&kit)?;
        let wireframe = if device.caps.fill_mode_non_solid { Some(wireframe(&kit)?) } else { None };
        let floor = if ctx.settings.lighting_floor { Some(floor(&kit, samples)?) } else { None };
        // Only with an environment: without one the sky is the accumulation's clear colour.
        let sky = if ctx.config.ibl { Some(sky(&kit)?) } else { None };
        drop(kit);
        Ok(Lighting {
            edge_counter: rates.edges().then(|| ctx.queries.counter("msaa_edge_mark", false, true)),
            list,
            ambient_counter: ctx.queries.counter("ambient_directional", true, true),
            lights_counter: ctx.queries.counter("point_spot_lights", true, false),
            directional_counter: ctx.queries.counter("extra_directional", true, false),
            inputs,
            layout,
            rates,
            ambient,
            debug_view,
            methods,
            directional,
            edge,
            atlas_view,
            floor,
            wireframe,
            sky,
            samples,
        })
    }

    /// The pipelines of `method` ([`Pass::configure`] builds them before a frame uses them).
    fn method(&self, method: LightVolumes) -> Option<&dyn Method> {
        self.methods.iter().find(|(m, _)| *m == method).map(|(_, m)| m.as_ref())
    }

    /// Point and spot lights with the frame's method, each draw in its per-light query.
    fn volume_lights(&self, enc: &Encoder, frame: &FrameCtx, heat: bool) {
        if frame.slot.counts.volumes() == 0 {
            return;
        }
        let _l = enc.label("point and spot lights");
        let counted = |q: u32, draw: &dyn Fn()| match &frame.slot.queries {
            Some(queries) => queries.light(enc, q, draw),
            None => draw(),
        };
        frame.scene.volumes.bind(enc);
        if let Some(method) = self.method(frame.params.light_volumes) {
            method.record(enc, frame, &self.rates, heat, &counted);
        }
    }
}

/// Complex pixels get the edge bit on every sample (full screen, depth test off).
fn edge_mark(kit: &Kit) -> gpu::Result<Pipeline> {
    let key = kit.ctx.settings.gbuffer.shader("lighting/edge.frag") + "#msaa";
    let fs = gpu::ShaderModule::new(kit.ctx.device, &key)?;
    let mut d = kit.desc("MSAA edge mark", Vertex::Fullscreen, Some(&fs));
    d.stencil = StencilMode::Mark;
    d.blend = BlendMode::NoColor;
    Pipeline::graphics(kit.ctx.device, &d)
}

/// `--msaa-shading list`: every pixel, sky included, lists itself when complex (full
/// screen, depth test off, no colour).
fn classify(kit: &Kit) -> gpu::Result<Pipeline> {
    let key = kit.ctx.settings.gbuffer.shader("lighting/classify.frag");
    let fs = gpu::ShaderModule::new(kit.ctx.device, &key)?;
    let mut d = kit.desc("MSAA complex-pixel list", Vertex::Fullscreen, Some(&fs));
    d.blend = BlendMode::NoColor;
    Pipeline::graphics(kit.ctx.device, &d)
}

/// The shadow atlas view covers the window, sky included: no depth test, once per pixel.
fn atlas_view(kit: &Kit) -> gpu::Result<Pipeline> {
    let per_pixel = kit.rates.iter().next().expect("one rate at least");
    let fs = kit.module(per_pixel, "lighting/debug_view.frag", false)?;
    let mut d = kit.desc("shadow atlas view", Vertex::Fullscreen, Some(&fs));
    d.depth = DepthMode::OFF;
    d.sample_shading = per_pixel.per_sample;
    Pipeline::graphics(kit.ctx.device, &d)
}

/// The environment over the sky pixels (image-based lighting on): a full-screen triangle at
/// the far plane, depth EQUAL, once per pixel (every sky sample of the pixel takes it).
fn sky(kit: &Kit) -> gpu::Result<Pipeline> {
    let fs = gpu::ShaderModule::new(kit.ctx.device, "lighting/sky.frag")?;
    let mut d = kit.desc("sky", Vertex::Fullscreen, Some(&fs));
    d.depth = DepthMode { test: true, write: false, compare: vk::CompareOp::EQUAL };
    d.stencil = StencilMode::Off;
    d.blend = BlendMode::Replace;
    Pipeline::graphics(kit.ctx.device, &d)
}

fn wireframe(kit: &Kit) -> gpu::Result<Pipeline> {
    let mut d = kit.desc("light volume wireframe", Vertex::Volume, Some(&kit.flat_fs));
    d.polygon_mode = vk::PolygonMode::LINE;
    d.depth = DepthMode::REVERSE_Z_READ; // lines hidden behind surfaces
    d.blend = BlendMode::Additive;
    Pipeline::graphics(kit.ctx.device, &d)
}

/// Reads every input once per pixel and writes the accumulation, no lighting maths.
fn floor(kit: &Kit, samples: u32) -> gpu::Result<Pipeline> {
    let key = kit.ctx.settings.gbuffer.shader("lighting/floor.frag") + if samples > 1 { "#msaa" } else { "" };
    let fs = gpu::ShaderModule::new(kit.ctx.device, &key)?;
    let mut d = kit.desc("lighting floor", Vertex::Fullscreen, Some(&fs));
    d.depth = GEOMETRY_PIXELS;
    Pipeline::graphics(kit.ctx.device, &d)
}

/// Every point light's sphere and every spot light's cone, one instanced draw each.
fn draw_volumes_instanced(enc: &Encoder, frame: &FrameCtx) {
    let (c, v) = (frame.slot.counts, &frame.scene.volumes);
    v.bind(enc);
    v.draw(enc, v.sphere, c.points, 0);
    v.draw(enc, v.cone, c.spots, c.points);
}

impl Pass for Lighting {
    /// Reads the lights (the first such pass packs them) and counts light-list reads into
    /// the meter (`frame_data::prepare_lights`, `frame_data::reset_meter`).
    fn prepare(&mut self, ctx: &mut super::PrepareCtx) {
        crate::render::passes::frame_data::prepare_lights(ctx);
        crate::render::passes::frame_data::reset_meter(ctx);
    }

    /// Builds the pipelines of the settings' light-volume method when it is not built yet.
    fn configure(&mut self, ctx: &mut BuildCtx) -> gpu::Result<()> {
        let method = ctx.settings.light_volumes;
        if self.method(method).is_none() {
            let kit = Kit::new(ctx, self.layout.raw, &self.rates)?;
            self.methods.push((method, build_method(&kit, method)?));
        }
        Ok(())
    }

    fn reads_cluster_lists(&self, params: &super::super::frame::FrameParams) -> bool {
        params.light_volumes == crate::settings::LightVolumes::Clustered
    }

    fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        self.inputs.resize(ctx)?;
        if let Some(list) = &mut self.list {
            list.resize(ctx)?;
        }
        Ok(())
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let view = frame.params.debug_view;
        let count_lists = frame.slot.queries.as_ref().is_some_and(|q| q.counts_lights());
        let merged = merged_base(frame.params.light_volumes, view, frame.slot.counts);
        let flags = count_lists as u32 | (merged as u32) << 1;
        enc.push(&self.layout, vk::ShaderStageFlags::FRAGMENT, &[view as u32, flags]);
        enc.bind_sets(&self.layout, 0, &[frame.frame_set(), self.inputs.set()]);
        if let Some(list) = &self.list {
            enc.bind_sets(&self.layout, 2, &[list.set()]);
        }
        if let Some(edge) = &self.edge {
            let _l = enc.label(if self.list.is_some() { "MSAA complex-pixel list" } else { "MSAA edge mark" });
            let mark = || {
                enc.bind_pipeline(edge);
                if self.list.is_none() {
                    enc.stencil(0, EDGE_BIT, EDGE_BIT);
                }
                enc.draw(3, 1, 0, 0);
            };
            match self.edge_counter {
                Some(c) => frame.counted(enc, c, mark),
                None => mark(),
            }
        }
        let only_gbuffer = view.replaces_lighting();
        if let Some(floor) = &self.floor {
            // Every declared counter still gets a result.
            frame.counted(enc, self.ambient_counter, || {
                enc.bind_pipeline(floor);
                enc.draw(3, 1, 0, 0);
            });
            frame.counted(enc, self.lights_counter, || {});
            frame.counted(enc, self.directional_counter, || {});
            return;
        }
        frame.counted(enc, self.ambient_counter, || {
            // G-buffer views, or a zero base for the heat map (view 8 decodes to black).
            if view == DebugView::ShadowAtlas {
                enc.bind_pipeline(&self.atlas_view);
                enc.draw(3, 1, 0, 0);
                return;
            }
            if let (true, Some(method)) = (merged, self.method(frame.params.light_volumes)) {
                method.record_with_base(enc, &self.rates);
            } else {
                let base = if only_gbuffer || view == DebugView::LightHeat { &self.debug_view } else { &self.ambient };
                self.rates.each(enc, base, true, || enc.draw(3, 1, 0, 0));
            }
        });
        let heat = view == DebugView::LightHeat;
        // The counters are recorded even when a view skips the lights, so every declared
        // query of the frame has a result.
        frame.counted(enc, self.lights_counter, || {
            if !only_gbuffer {
                self.volume_lights(enc, frame, heat)
            }
        });
        let c = frame.slot.counts;
        frame.counted(enc, self.directional_counter, || {
            if !only_gbuffer && c.directional > 0 {
                self.directional.draw(enc, &self.rates, heat, c.volumes(), c.directional);
            }
        });
        if let (Some(sky), DebugView::Final | DebugView::Accumulation | DebugView::LightVolumes) = (&self.sky, view) {
            let _l = enc.label("sky");
            enc.bind_pipeline(sky);
            enc.draw(3, 1, 0, 0);
        }
        if let (DebugView::LightVolumes, Some(wire)) = (view, &self.wireframe) {
            let _l = enc.label("light volume wireframes");
            enc.bind_pipeline(wire);
            draw_volumes_instanced(enc, frame);
        }
    }

    fn light_queries(&self, slot: &FrameSlot) -> u32 {
        if self.floor.is_some() {
            return 0;
        }
        let volumes = slot.counts.volumes();
        match slot.params {
            Some(p) if merged_base(p.light_volumes, p.debug_view, slot.counts) => 0,
            Some(p) if volumes > 0 && !p.debug_view.replaces_lighting() => {
                self.method(p.light_volumes).map_or(0, |m| m.light_queries(volumes))
            }
            _ => 0,
        }
    }

    fn stats(&self, results: &QueryResults, slot: &FrameSlot, stats: &mut FrameStats) {
        // Occlusion queries count samples: the ambient pass covers every sample of a geometry
        // pixel (at edges, those the geometry covers).
        let n = u64::from(self.samples);
        stats.msaa_samples = stats.msaa_samples.max(self.samples);
        stats.geometry_pixels = results.samples(self.ambient_counter).unwrap_or(0) / n;
        if let Some(c) = self.edge_counter {
            stats.complex_pixels = results.samples(c).unwrap_or(0) / n;
        }
        let v = &results.lights;
        match slot.params.map(|p| p.light_volumes) {
            _ if slot.params.is_some_and(|p| merged_base(p.light_volumes, p.debug_view, slot.counts)) => {
                stats.shaded_fragments = results.samples(self.ambient_counter).unwrap_or(0)
            }
            _ if v.is_empty() => {}
            Some(method) => {
                if let Some(m) = self.method(method) {
                    m.stats(v, stats)
                }
            }
            None => {}
        }
    }
}
