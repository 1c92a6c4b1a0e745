//! LIGHTING subpass: reads the G-buffer and depth as input attachments and adds every
//! light into the HDR accumulation.
//!
//! 1. Ambient + sun: one full-screen triangle over geometry pixels (depth LESS against the
//!    reverse-Z far clear), with the SSAO term when on.
//! 2. Point and spot lights, by the light-volume method:
//!    * `stencil`: batches of 8 lights, one stencil bit each. Mark all 8 (colour off, both
//!      faces, depth-fail inverts the light's bit), then shade all 8 (the bit set, front faces
//!      culled, pass op zero so the next batch starts clear): two pipeline binds per batch.
//!    * `backface`: back faces behind the surface (reverse-Z LESS_OR_EQUAL), one instanced
//!      draw per volume mesh.
//!    * `fullscreen`: every light shades every geometry pixel.
//!    * `clustered`: one full-screen draw; each pixel loops over its cluster's light list
//!      (`render::clusters`, binned before the render pass). Its heat map shows the list's
//!      length. Outside the debug views this draw also writes step 1's base (ambient + sun),
//!      replacing that draw: one G-buffer read and one blend per pixel instead of two.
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
//! `--msaa-shading all` (what `auto` picks on a CPU device) there is one rate, per sample everywhere.

use super::{desc, lit_shader, BuildCtx, FrameCtx, Pass, SizeCtx};
use crate::render::frame::FrameSlot;
use crate::render::plan::{self, Slot};
use crate::render::queries::{Counter, QueryResults};
use crate::render::scene_gpu::volume_vertex;
use crate::render::{DebugView, FrameStats, LightVolumes, MsaaShading};
use crate::vk::{
    self as gpu, BlendMode, DepthMode, DescriptorPool, DescriptorSetLayout, Encoder, Pipeline, PipelineLayout,
    ShaderModule, StencilMode,
};
use ash::vk;

/// Depth LESS against the reverse-Z far clear value 0: passes on geometry pixels only.
const GEOMETRY_PIXELS: DepthMode = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS };

/// The stencil bit the MSAA edge mark sets on complex pixels. The light-volume marks share
/// the stencil: with the edge mark a batch has 7 lights, without it 8.
const EDGE_BIT: u32 = 0x80;

/// The three ways of shading point and spot lights, sharing one fragment shader.
struct LightPipelines {
    /// Shade where the stencil mark is set (then zero it); front faces culled, no depth test.
    stencil: Pipeline,
    /// Back faces behind the surface; front faces culled; no stencil.
    backface: Pipeline,
    /// A full-screen triangle per light (also used for extra directional lights).
    fullscreen: Pipeline,
}

/// Every shading pipeline of one rate: once per pixel, or (MSAA complex pixels, or
/// `--msaa-shading all`) once per sample. With edge detection the replacing draws of the
/// per-pixel rate ([`Which::replaces`]) run over complex pixels too, without a stencil test:
/// the per-sample rate overwrites them right after.
struct Rate {
    ambient: Pipeline,
    /// Decoded G-buffer targets (debug views).
    debug_view: Pipeline,
    shade: LightPipelines,
    /// Every point and spot light in one full-screen draw over the cluster lists (the heat
    /// map too: the push-constant view selects it).
    clustered: Pipeline,
    /// The same draw writing the base (ambient + sun) as well, blend replace: the clustered
    /// method's only lighting draw ([`merged_base`]).
    clustered_base: Pipeline,
    /// The same draws writing one count per light: the stencil-coverage heat map.
    heat: LightPipelines,
    /// The stencil value of the edge bit this rate's draws pass on (with `edge_mask`).
    edge_ref: u32,
}

/// Size-dependent: the input attachments of the current targets.
struct Inputs {
    _pool: DescriptorPool,
    set: vk::DescriptorSet,
}

pub struct Lighting {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    /// One rate without MSAA (or with every sample shaded); with edge detection the simple
    /// (per-pixel) rate, then the complex (per-sample) one.
    rates: Vec<Rate>,
    /// MSAA with edge detection: marks complex pixels in [`EDGE_BIT`].
    edge: Option<Pipeline>,
    /// The stencil bits every shading draw tests: [`EDGE_BIT`] with edge detection, else 0.
    edge_mask: u32,
    /// Lights marked per stencil batch: one stencil bit each.
    batch: u32,
    /// The debug view shader without the depth test, once per pixel (the shadow atlas view).
    atlas_view: Pipeline,
    /// Two-sided stencil marking of a light volume: no colour, depth test without writes.
    mark: Pipeline,
    /// `Settings::lighting_floor`: the floor draw that replaces the whole subpass.
    floor: Option<Pipeline>,
    /// Light volumes as lines (needs fillModeNonSolid).
    wireframe: Option<Pipeline>,
    inputs: Option<Inputs>,
    /// G-buffer targets read as input attachments (depth follows them).
    targets: u32,
    samples: u32,
    edge_counter: Option<Counter>,
    ambient_counter: Counter,
    lights_counter: Counter,
    directional_counter: Counter,
}

impl Lighting {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Lighting> {
        let device = ctx.device;
        let sp = &ctx.plan.subpasses[ctx.subpass];
        // Input attachments in plan order (the G-buffer targets, then depth), then the AO texture.
        let targets = sp.inputs.len() as u32 - 1;
        let bindings: Vec<_> = (0..=targets + 1)
            .map(|i| {
                let ty = if i == targets + 1 {
                    vk::DescriptorType::COMBINED_IMAGE_SAMPLER
                } else {
                    vk::DescriptorType::INPUT_ATTACHMENT
                };
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i)
                    .descriptor_type(ty)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        let set_layout = DescriptorSetLayout::new(device, &bindings, "G-buffer inputs set layout")?;
        // The debug view to show, and whether the clustered pass counts its list reads.
        let push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(8)];
        let layout =
            PipelineLayout::new(device, &[ctx.frame_layout.raw, set_layout.raw], &push, "lighting pipeline layout")?;

        let samples = ctx.plan.raster_samples(ctx.subpass);
        let msaa = samples > 1;
        let edges = msaa && ctx.settings.msaa_shading == MsaaShading::Edges;
        let preset = ctx.settings.gbuffer;
        let fullscreen = ShaderModule::new(device, "lighting/fullscreen.vert")?;
        let light_fullscreen = ShaderModule::new(device, "lighting/light_fullscreen.vert")?;
        let volume = ShaderModule::new(device, "lighting/volume.vert")?;
        let flat_fs = ShaderModule::new(device, "lighting/volume_flat.frag")?;

        let mut d = desc(ctx, "light volume mark", layout.raw, volume.raw, None);
        d.vertex = Some(volume_vertex());
        d.depth = DepthMode::REVERSE_Z_READ;
        d.stencil = StencilMode::MarkVolume;
        d.blend = BlendMode::NoColor;
        let mark = Pipeline::graphics(device, &d)?;

        let edge = if edges {
            let fs = ShaderModule::new(device, &(preset.shader("lighting/edge.frag") + "#msaa"))?;
            let mut d = desc(ctx, "MSAA edge mark", layout.raw, fullscreen.raw, Some(fs.raw));
            d.stencil = StencilMode::Mark;
            d.blend = BlendMode::NoColor;
            Some(Pipeline::graphics(device, &d)?)
        } else {
            None
        };

        // (shader variant, per sample, edge bit value) of each rate.
        let rate_list: &[(&str, bool, u32)] = match (msaa, edges) {
            (false, _) => &[("", false, 0)],
            (true, false) => &[("#msaa-sample", true, 0)],
            (true, true) => &[("#msaa", false, 0), ("#msaa-sample", true, EDGE_BIT)],
        };
        // With edge detection every shading draw tests the edge bit. (Not with one rate: on
        // lavapipe a stencil test costs a multisampled full-screen draw more than its shading.)
        let test = if edges { StencilMode::Test } else { StencilMode::Off };
        let mut rates = Vec::new();
        for &(variant, per_sample, edge_ref) in rate_list {
            let rate = if per_sample { " per sample" } else { "" };
            let label = |what: &str| format!("{what}{rate}");
            let module = |path: &str| ShaderModule::new(device, &(preset.shader(path) + variant));
            // Shaders that shade with the light function: their cookie variant when the scene
            // has cookies.
            let lit_module = |path: &str| ShaderModule::new(device, &(lit_shader(ctx, &preset.shader(path)) + variant));
            let full = |name: String, fs: &ShaderModule, blend: BlendMode| {
                let mut d = desc(ctx, &name, layout.raw, fullscreen.raw, Some(fs.raw));
                d.depth = GEOMETRY_PIXELS;
                // A draw that replaces (the base, the debug views) runs at the per-pixel rate
                // everywhere, complex pixels too: the per-sample rate overwrites those next.
                // It saves a stencil test per sample, which lavapipe pays dearly for.
                let overwritten = blend == BlendMode::Replace && edge_ref == 0;
                d.stencil = if overwritten { StencilMode::Off } else { test };
                d.blend = blend;
                d.sample_shading = per_sample;
                Pipeline::graphics(device, &d)
            };
            let lights = |what: &str, fs: &ShaderModule| -> gpu::Result<LightPipelines> {
                let names = ["stencil", "backface", "full screen"].map(|m| format!("light {what} ({m}){rate}"));
                let shaded = |k: usize, vs: &ShaderModule, volume: bool| {
                    let mut d = desc(ctx, &names[k], layout.raw, vs.raw, Some(fs.raw));
                    d.blend = BlendMode::Additive;
                    d.stencil = test;
                    d.sample_shading = per_sample;
                    if volume {
                        d.vertex = Some(volume_vertex());
                    }
                    d
                };
                let mut stencil = shaded(0, &volume, true);
                stencil.cull = vk::CullModeFlags::FRONT;
                stencil.stencil = StencilMode::ShadeMarked;
                let mut backface = shaded(1, &volume, true);
                backface.cull = vk::CullModeFlags::FRONT;
                backface.depth = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS_OR_EQUAL };
                let mut fullscreen = shaded(2, &light_fullscreen, false);
                fullscreen.depth = GEOMETRY_PIXELS;
                Ok(LightPipelines {
                    stencil: Pipeline::graphics(device, &stencil)?,
                    backface: Pipeline::graphics(device, &backface)?,
                    fullscreen: Pipeline::graphics(device, &fullscreen)?,
                })
            };
            let clustered_fs = lit_module("lighting/clustered.frag")?;
            rates.push(Rate {
                ambient: full(
                    label("ambient+directional"),
                    &module("lighting/ambient_directional.frag")?,
                    BlendMode::Replace,
                )?,
                debug_view: full(label("debug view"), &module("lighting/debug_view.frag")?, BlendMode::Replace)?,
                shade: lights("shade", &lit_module("lighting/light.frag")?)?,
                clustered: full(label("clustered lights"), &clustered_fs, BlendMode::Additive)?,
                clustered_base: full(label("clustered lights + base"), &clustered_fs, BlendMode::Replace)?,
                heat: lights("heat", &flat_fs)?,
                edge_ref,
            });
        }
        // The shadow atlas view covers the window, sky included: no depth test, once per pixel.
        let per_pixel = rate_list[0].0;
        let debug_fs = ShaderModule::new(device, &(preset.shader("lighting/debug_view.frag") + per_pixel))?;
        let mut d = desc(ctx, "shadow atlas view", layout.raw, fullscreen.raw, Some(debug_fs.raw));
        d.depth = DepthMode::OFF;
        d.sample_shading = per_pixel == "#msaa-sample";
        let atlas_view = Pipeline::graphics(device, &d)?;
        let wireframe = if device.caps.fill_mode_non_solid {
            let mut d = desc(ctx, "light volume wireframe", layout.raw, volume.raw, Some(flat_fs.raw));
            d.vertex = Some(volume_vertex());
            d.polygon_mode = vk::PolygonMode::LINE;
            d.depth = DepthMode::REVERSE_Z_READ; // lines hidden behind surfaces
            d.blend = BlendMode::Additive;
            Some(Pipeline::graphics(device, &d)?)
        } else {
            None
        };
        let floor = if ctx.settings.lighting_floor {
            let variant = if msaa { "#msaa" } else { "" };
            let fs = ShaderModule::new(device, &(preset.shader("lighting/floor.frag") + variant))?;
            let mut d = desc(ctx, "lighting floor", layout.raw, fullscreen.raw, Some(fs.raw));
            d.depth = GEOMETRY_PIXELS;
            Some(Pipeline::graphics(device, &d)?)
        } else {
            None
        };
        let edge_mask = if edges { EDGE_BIT } else { 0 };
        Ok(Lighting {
            floor,
            set_layout,
            layout,
            rates,
            edge,
            edge_mask,
            batch: if edges { 7 } else { 8 },
            atlas_view,
            mark,
            wireframe,
            inputs: None,
            targets,
            samples,
            edge_counter: edges.then(|| ctx.queries.counter("msaa_edge_mark", false, true)),
            ambient_counter: ctx.queries.counter("ambient_directional", true, true),
            lights_counter: ctx.queries.counter("point_spot_lights", true, false),
            directional_counter: ctx.queries.counter("extra_directional", true, false),
        })
    }

    /// Sets the stencil test of `rate`'s draws (with edge detection: its edge-bit value).
    fn rate_stencil(&self, enc: &Encoder, rate: &Rate) {
        if self.edge_mask != 0 {
            enc.stencil(self.edge_mask, 0, rate.edge_ref);
        }
    }

    /// Binds pipeline `which` of every rate with its stencil test and records `draw`.
    fn each_rate(&self, enc: &Encoder, which: Which, draw: impl Fn()) {
        for rate in &self.rates {
            enc.bind_pipeline(rate.pipeline(which));
            // The per-pixel rate of a replacing draw tests no stencil (see `Rate`).
            if !(which.replaces() && rate.edge_ref == 0) {
                self.rate_stencil(enc, rate);
            }
            draw();
        }
    }

    /// Point and spot lights with the frame's method, each draw in its per-light query.
    fn volume_lights(&self, enc: &Encoder, frame: &FrameCtx, heat: bool) {
        let c = frame.slot.counts;
        let volumes = c.volumes();
        if volumes == 0 {
            return;
        }
        let _l = enc.label("point and spot lights");
        let v = &frame.scene.volumes;
        let counted = |q: u32, draw: &dyn Fn()| match &frame.slot.queries {
            Some(queries) => queries.light(enc, q, draw),
            None => draw(),
        };
        v.bind(enc);
        match frame.params.light_volumes {
            LightVolumes::Stencil => {
                let draw = |i: u32| v.draw(enc, if i < c.points { v.sphere } else { v.cone }, 1, i);
                for batch in (0..volumes).step_by(self.batch as usize) {
                    let lights = batch..(batch + self.batch).min(volumes);
                    enc.bind_pipeline(&self.mark);
                    for i in lights.clone() {
                        enc.stencil(0xff, 1 << (i - batch), 0);
                        counted(2 * i, &|| draw(i));
                    }
                    let single = self.rates.len() == 1;
                    if single {
                        enc.bind_pipeline(self.rates[0].pipeline(Which::Stencil(heat)));
                    }
                    for i in lights {
                        let bit = 1 << (i - batch);
                        // Both rates inside the light's one query (its shaded samples).
                        counted(2 * i + 1, &|| {
                            for rate in &self.rates {
                                if !single {
                                    enc.bind_pipeline(rate.pipeline(Which::Stencil(heat)));
                                }
                                enc.stencil(bit | self.edge_mask, bit, bit | rate.edge_ref);
                                draw(i);
                            }
                        });
                    }
                }
            }
            LightVolumes::Backface => {
                counted(0, &|| self.each_rate(enc, Which::Backface(heat), || draw_volumes_instanced(enc, frame)));
            }
            LightVolumes::Fullscreen => {
                counted(0, &|| self.each_rate(enc, Which::Fullscreen(heat), || enc.draw(3, volumes, 0, 0)));
            }
            // With the base merged in, the one draw was recorded as the base.
            LightVolumes::Clustered if merged_base(frame.params.light_volumes, frame.params.debug_view, c) => {}
            LightVolumes::Clustered => {
                counted(0, &|| self.each_rate(enc, Which::Clustered, || enc.draw(3, 1, 0, 0)));
            }
        }
    }
}

/// One pipeline of a [`Rate`]; the light pipelines of the heat map with `true`.
#[derive(Clone, Copy)]
enum Which {
    Ambient,
    DebugView,
    Clustered,
    ClusteredBase,
    Stencil(bool),
    Backface(bool),
    Fullscreen(bool),
}

impl Which {
    /// Draws with blend replace: the base (ambient + sun, or merged with the clustered lights)
    /// and the debug views.
    fn replaces(self) -> bool {
        matches!(self, Which::Ambient | Which::DebugView | Which::ClusteredBase)
    }
}

impl Rate {
    fn pipeline(&self, which: Which) -> &Pipeline {
        let lights = |heat: bool| if heat { &self.heat } else { &self.shade };
        match which {
            Which::Ambient => &self.ambient,
            Which::DebugView => &self.debug_view,
            Which::Clustered => &self.clustered,
            Which::ClusteredBase => &self.clustered_base,
            Which::Stencil(h) => &lights(h).stencil,
            Which::Backface(h) => &lights(h).backface,
            Which::Fullscreen(h) => &lights(h).fullscreen,
        }
    }
}

/// Whether the clustered draw also writes the base (ambient + sun) in place of the base draw:
/// the clustered method with lights to shade, outside the debug views. Its shaded fragments
/// are then the base draw's (every geometry pixel), and it has no light query of its own.
fn merged_base(method: LightVolumes, view: DebugView, counts: crate::render::lights::LightCounts) -> bool {
    method == LightVolumes::Clustered && view == DebugView::Final && counts.volumes() > 0
}

/// Every point light's sphere and every spot light's cone, one instanced draw each.
fn draw_volumes_instanced(enc: &Encoder, frame: &FrameCtx) {
    let (c, v) = (frame.slot.counts, &frame.scene.volumes);
    v.bind(enc);
    v.draw(enc, v.sphere, c.points, 0);
    v.draw(enc, v.cone, c.spots, c.points);
}

impl Pass for Lighting {
    fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        let (device, targets) = (ctx.device, ctx.targets);
        let n = self.targets;
        let pool = DescriptorPool::new(
            device,
            1,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::INPUT_ATTACHMENT, descriptor_count: n + 1 },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 1 },
            ],
            "G-buffer inputs descriptor pool",
        )?;
        let set = pool.allocate(&[self.set_layout.raw])?[0];
        let input = vk::DescriptorType::INPUT_ATTACHMENT;
        let none = vk::Sampler::null();
        let mut images: Vec<_> = (0..n)
            .map(|i| {
                let view = targets.image(plan::FIRST_GBUFFER + i).expect("G-buffer targets are owned").view.raw;
                (input, view, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL, none)
            })
            .collect();
        let depth_layout = vk::ImageLayout::DEPTH_READ_ONLY_STENCIL_ATTACHMENT_OPTIMAL;
        images.push((input, targets.depth_input.raw, depth_layout, none));
        // The blurred AO, or a 1x1 white texture with SSAO off (every binding is written).
        let ao_view = match ctx.plan.find(Slot::Ao).and_then(|a| targets.image(a)) {
            Some(ao) => ao.view.raw,
            None => ctx.scene.materials.textures.white.view.raw,
        };
        let sampled = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        images.push((sampled.0, ao_view, sampled.1, ctx.samplers.nearest.raw));
        device.write_image_set(set, &images);
        if let Some(old) = self.inputs.replace(Inputs { _pool: pool, set }) {
            ctx.retired.retire(old);
        }
        Ok(())
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let inputs = self.inputs.as_ref().expect("resized before the first frame");
        let view = frame.params.debug_view;
        let count_lists = frame.slot.queries.as_ref().is_some_and(|q| q.counts_lights());
        let merged = merged_base(frame.params.light_volumes, view, frame.slot.counts);
        let flags = count_lists as u32 | (merged as u32) << 1;
        enc.push(&self.layout, vk::ShaderStageFlags::FRAGMENT, &[view as u32, flags]);
        enc.bind_sets(&self.layout, 0, &[frame.frame_set(), inputs.set]);
        if let Some(edge) = &self.edge {
            // Complex pixels get the edge bit on every sample (depth test off).
            let _l = enc.label("MSAA edge mark");
            let mark = || {
                enc.bind_pipeline(edge);
                enc.stencil(0, EDGE_BIT, EDGE_BIT);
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
            let base = if only_gbuffer || view == DebugView::LightHeat {
                Which::DebugView
            } else if merged {
                Which::ClusteredBase
            } else {
                Which::Ambient
            };
            self.each_rate(enc, base, || enc.draw(3, 1, 0, 0));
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
                self.each_rate(enc, Which::Fullscreen(heat), || enc.draw(3, c.directional, 0, c.volumes()));
            }
        });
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
            Some(p) if volumes > 0 && !p.debug_view.replaces_lighting() => match p.light_volumes {
                LightVolumes::Stencil => 2 * volumes,
                LightVolumes::Backface | LightVolumes::Fullscreen | LightVolumes::Clustered => 1,
            },
            _ => 0,
        }
    }

    fn stats(&self, results: &QueryResults, slot: &FrameSlot, stats: &mut FrameStats) {
        // Occlusion queries count samples: the ambient pass covers every sample of a geometry
        // pixel (at edges, those the geometry covers).
        let n = u64::from(self.samples);
        stats.msaa_samples = self.samples;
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
            Some(LightVolumes::Stencil) => {
                stats.mark_samples_passed = v.iter().step_by(2).sum();
                stats.shaded_per_light = v.iter().skip(1).step_by(2).copied().collect();
                stats.shaded_fragments = stats.shaded_per_light.iter().sum();
            }
            _ => stats.shaded_fragments = v[0],
        }
    }
}
