//! COMPOSE subpass (`--msaa-shading list`): the multisampled accumulation from the
//! single-sampled LIGHTING subpass, then the complex pixels per sample.
//!
//! 1. One full-screen draw at the per-pixel rate copies each pixel's light (an input
//!    attachment of the single-sampled accumulation) into every sample: one invocation per
//!    pixel, even on lavapipe, because it reads no multisampled input.
//! 2. Over the complex pixels the lighting subpass listed, one point each (a one-pixel
//!    square, drawn indirectly from the list's header): the background on every sample,
//!    then, per geometry sample (depth LESS against the reverse-Z far clear), the full light
//!    of that sample (`lighting/complex.frag`: ambient, the sun, the sample's cluster list,
//!    the extra directional lights) or the debug view's decode of it.
//!
//! So a pixel whose samples see one surface is shaded once and a complex pixel once per
//! sample, without any sample-rate draw over the whole frame.

use super::inputs::InputSet;
use super::{desc, BuildCtx, FrameCtx, Pass, SizeCtx};
use crate::render::frame::FrameParams;
use crate::render::queries::{Counter, QueryResults};
use crate::render::{DebugView, FrameStats};
use crate::vk::{
    self as gpu, DepthMode, DescriptorPool, DescriptorSetLayout, Device, Encoder, Pipeline, PipelineLayout,
    ShaderModule,
};
use ash::vk;
use std::sync::Arc;

/// Set 2 of the lighting classification and of this subpass: the complex-pixel list
/// ([`crate::render::targets::Targets::complex_list`]), re-pointed when the frame size changes.
pub(super) struct ComplexListSet {
    pub layout: DescriptorSetLayout,
    set: Option<(DescriptorPool, vk::DescriptorSet)>,
}

impl ComplexListSet {
    pub fn new(device: &Arc<Device>) -> gpu::Result<ComplexListSet> {
        let binding = vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT);
        let layout = DescriptorSetLayout::new(device, &[binding], "complex-pixel list set layout")?;
        Ok(ComplexListSet { layout, set: None })
    }

    pub fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        let ty = vk::DescriptorType::STORAGE_BUFFER;
        let pool = DescriptorPool::new(
            ctx.device,
            1,
            &[vk::DescriptorPoolSize { ty, descriptor_count: 1 }],
            "complex-pixel list descriptor pool",
        )?;
        let set = pool.allocate(&[self.layout.raw])?[0];
        let list = ctx.targets.complex_list.as_ref().expect("the plan has a compose subpass");
        let info = [vk::DescriptorBufferInfo::default().buffer(list.raw).range(vk::WHOLE_SIZE)];
        let write =
            vk::WriteDescriptorSet::default().dst_set(set).dst_binding(0).descriptor_type(ty).buffer_info(&info);
        ctx.device.update_descriptor_sets(&[write]);
        if let Some(old) = self.set.replace((pool, set)) {
            ctx.retired.retire(old);
        }
        Ok(())
    }

    pub fn set(&self) -> vk::DescriptorSet {
        self.set.as_ref().expect("resized before the first frame").1
    }
}

/// Push constants; mirrors `shaders/lighting/background.frag` (the debug view first, as
/// `debug_view.frag` reads it).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct ComposePush {
    view: u32,
    flags: u32,
    _pad: [u32; 2],
    background: [f32; 4],
}

/// What the complex pixels get per sample with a debug view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PerSample {
    /// The full light (the final image and the accumulation view).
    Lit,
    /// The view's decode of the G-buffer sample (complex pixels in red with that view).
    Decoded,
    /// Nothing: the view draws over the lit image (light volumes), counts lights (heat) or
    /// shows the shadow atlas; each pixel keeps its single-sampled value.
    Kept,
}

fn per_sample(view: DebugView) -> PerSample {
    match view {
        DebugView::ShadowAtlas | DebugView::LightHeat | DebugView::LightVolumes => PerSample::Kept,
        v if v.replaces_lighting() => PerSample::Decoded,
        _ => PerSample::Lit,
    }
}

pub struct Compose {
    /// Set 1: the multisampled G-buffer and depth, the AO texture, then the single-sampled
    /// accumulation (`passes/inputs.rs`).
    inputs: InputSet,
    list: ComplexListSet,
    layout: PipelineLayout,
    copy: Pipeline,
    background: Pipeline,
    lit: Pipeline,
    decoded: Pipeline,
    samples: u32,
    /// Samples of the complex pixels' background draw: every sample of every listed pixel.
    complex_counter: Counter,
    /// Their per-sample shading: invocations, and the geometry samples shaded.
    shaded_counter: Counter,
}

impl Compose {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Compose> {
        let device = ctx.device;
        let inputs = InputSet::new(ctx, "compose")?;
        let list = ComplexListSet::new(device)?;
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            .size(std::mem::size_of::<ComposePush>() as u32)];
        let sets = [ctx.frame_layout.raw, inputs.layout.raw, list.layout.raw];
        let layout = PipelineLayout::new(device, &sets, &push, "compose pipeline layout")?;
        let g = ctx.settings.gbuffer;
        let fullscreen = ShaderModule::new(device, "lighting/fullscreen.vert")?;
        let points = ShaderModule::new(device, "lighting/complex.vert")?;
        let copy_fs = ShaderModule::new(device, &g.shader("lighting/compose.frag"))?;
        let background_fs = ShaderModule::new(device, "lighting/background.frag")?;
        let lit_fs =
            ShaderModule::new(device, &(super::lit_shader(ctx, &g.shader("lighting/complex.frag")) + "#msaa-sample"))?;
        let decoded_fs = ShaderModule::new(device, &(g.shader("lighting/debug_view.frag") + "#msaa-sample"))?;

        let mut d = desc(ctx, "compose (copy per pixel)", layout.raw, fullscreen.raw, Some(copy_fs.raw));
        d.depth = DepthMode::OFF;
        let copy = Pipeline::graphics(device, &d)?;
        let point = |name, fs: &ShaderModule, depth: DepthMode, per_sample: bool| {
            let mut d = desc(ctx, name, layout.raw, points.raw, Some(fs.raw));
            d.topology = vk::PrimitiveTopology::POINT_LIST;
            d.depth = depth;
            d.sample_shading = per_sample;
            Pipeline::graphics(device, &d)
        };
        let geometry_samples = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS };
        let background = point("complex pixels: background", &background_fs, DepthMode::OFF, false)?;
        let lit = point("complex pixels: light per sample", &lit_fs, geometry_samples, true)?;
        let decoded = point("complex pixels: debug view per sample", &decoded_fs, geometry_samples, true)?;
        Ok(Compose {
            inputs,
            list,
            layout,
            copy,
            background,
            lit,
            decoded,
            samples: ctx.plan.raster_samples(ctx.subpass),
            complex_counter: ctx.queries.counter("msaa_complex_pixels", false, true),
            shaded_counter: ctx.queries.counter("msaa_complex_samples", true, true),
        })
    }
}

impl Pass for Compose {
    /// Reads the lights (the first such pass packs them) and counts light-list reads into
    /// the meter (`frame_data::prepare_lights`, `frame_data::reset_meter`).
    fn prepare(&mut self, ctx: &mut super::PrepareCtx) {
        crate::render::passes::frame_data::prepare_lights(ctx);
        crate::render::passes::frame_data::reset_meter(ctx);
    }

    /// The complex samples light from their own clusters' lists, whatever the method.
    fn reads_cluster_lists(&self, _params: &FrameParams) -> bool {
        true
    }

    fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        self.inputs.resize(ctx)?;
        self.list.resize(ctx)
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        let p = frame.params;
        let bg = p.background;
        let push =
            ComposePush { view: p.debug_view as u32, flags: 0, _pad: [0; 2], background: [bg.x, bg.y, bg.z, 1.0] };
        enc.bind_sets(&self.layout, 0, &[frame.frame_set(), self.inputs.set(), self.list.set()]);
        enc.push(&self.layout, vk::ShaderStageFlags::FRAGMENT, &push);
        {
            let _l = enc.label("compose: each pixel into its samples");
            enc.bind_pipeline(&self.copy);
            enc.draw(3, 1, 0, 0);
        }
        let list = frame.targets.complex_list.as_ref().expect("the plan has a compose subpass");
        let shade = per_sample(p.debug_view);
        let _l = enc.label("compose: complex pixels per sample");
        frame.counted(enc, self.complex_counter, || {
            if shade != PerSample::Kept {
                enc.bind_pipeline(&self.background);
                enc.draw_indirect(list);
            }
        });
        frame.counted(enc, self.shaded_counter, || match shade {
            PerSample::Lit => {
                enc.bind_pipeline(&self.lit);
                enc.draw_indirect(list);
            }
            PerSample::Decoded => {
                enc.bind_pipeline(&self.decoded);
                enc.draw_indirect(list);
            }
            PerSample::Kept => {}
        });
    }

    fn stats(&self, results: &QueryResults, _slot: &crate::render::frame::FrameSlot, stats: &mut FrameStats) {
        stats.msaa_samples = self.samples;
        stats.complex_pixels = results.samples(self.complex_counter).unwrap_or(0) / u64::from(self.samples.max(1));
        stats.complex_samples_shaded = results.samples(self.shaded_counter).unwrap_or(0);
    }
}
