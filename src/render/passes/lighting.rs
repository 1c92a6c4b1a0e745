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
//!      length.
//! 3. Directional lights beyond the first: full-screen, instanced.
//!
//! Debug views replace step 1 by a decoded G-buffer target, or steps 2–3 by the stencil
//! coverage heat map; the light-volume view adds the volumes as wireframes.

use super::{desc, lit_shader, BuildCtx, FrameCtx, Pass, SizeCtx};
use crate::render::frame::FrameSlot;
use crate::render::plan::{self, Slot};
use crate::render::queries::{Counter, QueryResults};
use crate::render::scene_gpu::volume_vertex;
use crate::render::{DebugView, FrameStats, LightVolumes};
use crate::vk::{
    self as gpu, BlendMode, DepthMode, DescriptorPool, DescriptorSetLayout, Encoder, Pipeline, PipelineLayout,
    ShaderModule, StencilMode,
};
use ash::vk;

/// Depth LESS against the reverse-Z far clear value 0: passes on geometry pixels only.
const GEOMETRY_PIXELS: DepthMode = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS };

/// Lights marked per stencil batch: one stencil bit each.
const STENCIL_BATCH: u32 = 8;

/// The three ways of shading point and spot lights, sharing one fragment shader.
struct LightPipelines {
    /// Shade where the stencil mark is set (then zero it); front faces culled, no depth test.
    stencil: Pipeline,
    /// Back faces behind the surface; front faces culled; no stencil.
    backface: Pipeline,
    /// A full-screen triangle per light (also used for extra directional lights).
    fullscreen: Pipeline,
}

/// Size-dependent: the input attachments of the current targets.
struct Inputs {
    _pool: DescriptorPool,
    set: vk::DescriptorSet,
}

pub struct Lighting {
    set_layout: DescriptorSetLayout,
    layout: PipelineLayout,
    ambient: Pipeline,
    /// Decoded G-buffer targets (debug views).
    debug_view: Pipeline,
    /// The debug view shader without the depth test (the shadow atlas view).
    atlas_view: Pipeline,
    /// Two-sided stencil marking of a light volume: no colour, depth test without writes.
    mark: Pipeline,
    shade: LightPipelines,
    /// Every point and spot light in one full-screen draw over the cluster lists (the heat
    /// map too: the push-constant view selects it).
    clustered: Pipeline,
    /// The same draws writing one count per light: the stencil-coverage heat map.
    heat: LightPipelines,
    /// Light volumes as lines (needs fillModeNonSolid).
    wireframe: Option<Pipeline>,
    inputs: Option<Inputs>,
    /// G-buffer targets read as input attachments (depth follows them).
    targets: u32,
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

        let preset = ctx.settings.gbuffer;
        let fullscreen = ShaderModule::new(device, "lighting/fullscreen.vert")?;
        let light_fullscreen = ShaderModule::new(device, "lighting/light_fullscreen.vert")?;
        let volume = ShaderModule::new(device, "lighting/volume.vert")?;
        let full = |name: &'static str, fs: &ShaderModule| {
            let mut d = desc(ctx, name, layout.raw, fullscreen.raw, Some(fs.raw));
            d.depth = GEOMETRY_PIXELS;
            Pipeline::graphics(device, &d)
        };
        let ambient = full(
            "ambient+directional",
            &ShaderModule::new(device, &preset.shader("lighting/ambient_directional.frag"))?,
        )?;
        let debug_fs = ShaderModule::new(device, &preset.shader("lighting/debug_view.frag"))?;
        let debug_view = full("debug view", &debug_fs)?;
        // The shadow atlas view covers the window, sky included: no depth test.
        let mut d = desc(ctx, "shadow atlas view", layout.raw, fullscreen.raw, Some(debug_fs.raw));
        d.depth = DepthMode::OFF;
        let atlas_view = Pipeline::graphics(device, &d)?;

        let mut d = desc(ctx, "light volume mark", layout.raw, volume.raw, None);
        d.vertex = Some(volume_vertex());
        d.depth = DepthMode::REVERSE_Z_READ;
        d.stencil = StencilMode::MarkVolume;
        d.blend = BlendMode::NoColor;
        let mark = Pipeline::graphics(device, &d)?;

        let lights = |names: [&'static str; 3], fs: &ShaderModule| -> gpu::Result<LightPipelines> {
            let shaded = |name: &'static str, vs: &ShaderModule, volume: bool| {
                let mut d = desc(ctx, name, layout.raw, vs.raw, Some(fs.raw));
                d.blend = BlendMode::Additive;
                if volume {
                    d.vertex = Some(volume_vertex());
                }
                d
            };
            let mut stencil = shaded(names[0], &volume, true);
            stencil.cull = vk::CullModeFlags::FRONT;
            stencil.stencil = StencilMode::ShadeMarked;
            let mut backface = shaded(names[1], &volume, true);
            backface.cull = vk::CullModeFlags::FRONT;
            backface.depth = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS_OR_EQUAL };
            let mut fullscreen = shaded(names[2], &light_fullscreen, false);
            fullscreen.depth = GEOMETRY_PIXELS;
            Ok(LightPipelines {
                stencil: Pipeline::graphics(device, &stencil)?,
                backface: Pipeline::graphics(device, &backface)?,
                fullscreen: Pipeline::graphics(device, &fullscreen)?,
            })
        };
        let light_fs = ShaderModule::new(device, &lit_shader(ctx, &preset.shader("lighting/light.frag")))?;
        let flat_fs = ShaderModule::new(device, "lighting/volume_flat.frag")?;
        let clustered_fs = ShaderModule::new(device, &lit_shader(ctx, &preset.shader("lighting/clustered.frag")))?;
        let mut clustered = desc(ctx, "clustered lights", layout.raw, fullscreen.raw, Some(clustered_fs.raw));
        clustered.depth = GEOMETRY_PIXELS;
        clustered.blend = BlendMode::Additive;
        let clustered = Pipeline::graphics(device, &clustered)?;
        let shade =
            lights(["light shade (stencil)", "light shade (backface)", "light shade (full screen)"], &light_fs)?;
        let heat = lights(["light heat (stencil)", "light heat (backface)", "light heat (full screen)"], &flat_fs)?;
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
        Ok(Lighting {
            set_layout,
            layout,
            ambient,
            debug_view,
            atlas_view,
            mark,
            shade,
            clustered,
            heat,
            wireframe,
            inputs: None,
            targets,
            ambient_counter: ctx.queries.counter("ambient_directional", true, true),
            lights_counter: ctx.queries.counter("point_spot_lights", true, false),
            directional_counter: ctx.queries.counter("extra_directional", true, false),
        })
    }

    /// Point and spot lights with the frame's method, each draw in its per-light query.
    fn volume_lights(&self, enc: &Encoder, frame: &FrameCtx, shading: &LightPipelines) {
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
                for batch in (0..volumes).step_by(STENCIL_BATCH as usize) {
                    let lights = batch..(batch + STENCIL_BATCH).min(volumes);
                    enc.bind_pipeline(&self.mark);
                    enc.stencil_compare_mask(0xff);
                    for i in lights.clone() {
                        enc.stencil_write_mask(1 << (i - batch));
                        counted(2 * i, &|| draw(i));
                    }
                    enc.bind_pipeline(&shading.stencil);
                    for i in lights {
                        let bit = 1 << (i - batch);
                        enc.stencil_masks(bit, bit);
                        counted(2 * i + 1, &|| draw(i));
                    }
                }
            }
            LightVolumes::Backface => {
                enc.bind_pipeline(&shading.backface);
                counted(0, &|| draw_volumes_instanced(enc, frame));
            }
            LightVolumes::Fullscreen => {
                enc.bind_pipeline(&shading.fullscreen);
                counted(0, &|| enc.draw(3, volumes, 0, 0));
            }
            LightVolumes::Clustered => {
                enc.bind_pipeline(&self.clustered);
                counted(0, &|| enc.draw(3, 1, 0, 0));
            }
        }
    }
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
        enc.push(&self.layout, vk::ShaderStageFlags::FRAGMENT, &[view as u32, count_lists as u32]);
        enc.bind_sets(&self.layout, 0, &[frame.frame_set(), inputs.set]);
        let only_gbuffer = view.replaces_lighting();
        frame.counted(enc, self.ambient_counter, || {
            // G-buffer views, or a zero base for the heat map (view 8 decodes to black).
            let base = if view == DebugView::ShadowAtlas {
                &self.atlas_view
            } else if only_gbuffer || view == DebugView::LightHeat {
                &self.debug_view
            } else {
                &self.ambient
            };
            enc.bind_pipeline(base);
            enc.draw(3, 1, 0, 0);
        });
        let shading = if view == DebugView::LightHeat { &self.heat } else { &self.shade };
        // The counters are recorded even when a view skips the lights, so every declared
        // query of the frame has a result.
        frame.counted(enc, self.lights_counter, || {
            if !only_gbuffer {
                self.volume_lights(enc, frame, shading)
            }
        });
        let c = frame.slot.counts;
        frame.counted(enc, self.directional_counter, || {
            if !only_gbuffer && c.directional > 0 {
                enc.bind_pipeline(&shading.fullscreen);
                enc.draw(3, c.directional, 0, c.volumes());
            }
        });
        if let (DebugView::LightVolumes, Some(wire)) = (view, &self.wireframe) {
            let _l = enc.label("light volume wireframes");
            enc.bind_pipeline(wire);
            draw_volumes_instanced(enc, frame);
        }
    }

    fn light_queries(&self, slot: &FrameSlot) -> u32 {
        let volumes = slot.counts.volumes();
        match slot.params {
            Some(p) if volumes > 0 && !p.debug_view.replaces_lighting() => match p.light_volumes {
                LightVolumes::Stencil => 2 * volumes,
                LightVolumes::Backface | LightVolumes::Fullscreen | LightVolumes::Clustered => 1,
            },
            _ => 0,
        }
    }

    fn stats(&self, results: &QueryResults, slot: &FrameSlot, stats: &mut FrameStats) {
        stats.geometry_pixels = results.samples(self.ambient_counter).unwrap_or(0);
        let v = &results.lights;
        match slot.params.map(|p| p.light_volumes) {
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
