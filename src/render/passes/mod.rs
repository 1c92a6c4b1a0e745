//! The frame's techniques, one type per file, each behind the same small interface
//! ([`Pass`]): built from the plan and the device ([`build`]), told when the frame size
//! changes ([`Pass::resize`]), and asked to record its subpass ([`Pass::record`]) and to read
//! its counters back ([`Pass::stats`]). A pass owns its pipelines, descriptor set layouts
//! and sets. Recording goes through [`Encoder`]; nothing here is `unsafe`.
//!
//! A new technique is a new file here, a new [`SubpassKind`] where the plan lists it, and one
//! line in [`build`].

mod compose;
mod forward_reference;
pub(super) mod frame_data;
mod geometry;
mod inputs;
mod lighting;
mod post;
mod resolve;
mod shadow;
pub mod taa;
mod translucent;

use super::frame::{FrameSlot, FrameWrites};
use super::lights::FrameScene;
use super::plan::{Plan, SubpassKind};
use super::queries::{QueryDecl, QueryResults};
use super::scene_gpu::SceneGpu;
use super::shadows::AtlasLayout;
use super::targets::Targets;
use super::{FrameStats, Settings, ShaderConfig};
use crate::vk::{self as gpu, DescriptorSetLayout, Device, Encoder, RetireQueue, Sampler};
use ash::vk;
use std::sync::Arc;

/// Samplers shared by the passes: bilinear for filtered taps, nearest for depth and texel reads.
pub struct Samplers {
    pub linear: Sampler,
    pub nearest: Sampler,
}

impl Samplers {
    pub fn new(device: &Arc<Device>) -> gpu::Result<Samplers> {
        let info = |f: vk::Filter| {
            vk::SamplerCreateInfo::default()
                .mag_filter(f)
                .min_filter(f)
                .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        };
        Ok(Samplers {
            linear: Sampler::new(device, &info(vk::Filter::LINEAR), "post sampler (linear)")?,
            nearest: Sampler::new(device, &info(vk::Filter::NEAREST), "post sampler (nearest)")?,
        })
    }
}

/// What a pass is built from.
pub struct BuildCtx<'a> {
    pub device: &'a Arc<Device>,
    pub plan: &'a Plan,
    pub settings: &'a Settings,
    /// What every pipeline is specialised by ([`desc`] hands it on).
    pub config: &'a ShaderConfig,
    /// Global index of the subpass in `plan.subpasses`.
    pub subpass: usize,
    /// Its render pass and its index within it.
    pub render_pass: vk::RenderPass,
    pub index_in_pass: u32,
    /// Set 0 of every pipeline: the frame slot's uniforms and light buffers.
    pub frame_layout: &'a DescriptorSetLayout,
    pub scene: &'a SceneGpu,
    /// Counters the pass records (declared here, pools per frame slot).
    pub queries: &'a mut QueryDecl,
    /// Where the shadow maps lie in the atlas (shadows on and some light casting one).
    pub atlas: Option<&'a AtlasLayout>,
}

/// What a pass prepares a frame from on the CPU ([`Pass::prepare`]) before its frame slot
/// is written, and what it hands the slot.
pub struct PrepareCtx<'a> {
    /// The camera and the lights of the frame.
    pub view: &'a FrameScene,
    pub scene: &'a SceneGpu,
    /// The scene's size (the render scale times the output's).
    pub extent: vk::Extent2D,
    /// The render scale of this frame (`Settings::render_scale`).
    pub render_scale: f32,
    /// The set-0 data the passes put for this frame (each the bindings it owns: the shadow
    /// block, the lights and cluster lists, the meter's reset, the last model matrices).
    pub writes: &'a mut FrameWrites,
    /// Each scene light's cookie in the strip (-1: none), for the light array.
    pub cookie_of: &'a [i32],
    /// Bin the lights into this cluster grid (some pass reads the lists this frame).
    pub clusters: Option<super::ClusterGrid>,
    /// The frame must not use what earlier frames left (TAA's history): a camera cut or a
    /// settings change.
    pub history_reset: bool,
}

/// What a pass is resized with: the new size-dependent attachments.
pub struct SizeCtx<'a> {
    pub device: &'a Arc<Device>,
    pub plan: &'a Plan,
    pub targets: &'a Targets,
    pub samplers: &'a Samplers,
    pub scene: &'a SceneGpu,
    /// Where the pass puts the size-dependent objects it replaces (a frame in flight may
    /// still use them).
    pub retired: &'a mut RetireQueue,
}

/// What a pass records a frame with.
pub struct FrameCtx<'a> {
    pub slot: &'a FrameSlot,
    pub params: &'a super::frame::FrameParams,
    pub scene: &'a SceneGpu,
    /// The size-dependent attachments and buffers.
    pub targets: &'a Targets,
}

impl FrameCtx<'_> {
    /// Set 0 of every pipeline.
    pub fn frame_set(&self) -> vk::DescriptorSet {
        self.slot.set
    }

    /// Runs `record` inside the counter `c` (when the frame counts).
    pub fn counted(&self, enc: &Encoder, c: super::queries::Counter, record: impl FnOnce()) {
        match &self.slot.queries {
            Some(q) => {
                q.begin(enc, c);
                record();
                q.end(enc, c);
            }
            None => record(),
        }
    }
}

/// One subpass's technique.
pub trait Pass {
    /// The CPU work of a frame before its slot is written (the shadow pass picks and places
    /// the frame's maps).
    fn prepare(&mut self, _ctx: &mut PrepareCtx) {}

    /// Whether a frame recorded with `params` reads the cluster light lists (set 0's
    /// [`ClusterLists`](super::frame::FrameBinding::ClusterLists)): the frame bins its lights
    /// only when some pass does.
    fn reads_cluster_lists(&self, _params: &super::frame::FrameParams) -> bool {
        false
    }

    /// The settings now pick pipelines of this pass that it may not have built (another
    /// light-volume method): build those. What exists stays, so nothing in flight is
    /// destroyed and no wait is needed.
    fn configure(&mut self, _ctx: &mut BuildCtx) -> gpu::Result<()> {
        Ok(())
    }

    /// The frame size changed: rebuild what depends on the attachments (descriptor sets).
    fn resize(&mut self, _ctx: &mut SizeCtx) -> gpu::Result<()> {
        Ok(())
    }

    /// Records what the frame needs before its first render pass (barriers on the pass's own
    /// images); called once per recorded frame, for every pass.
    fn begin_frame(&self, _enc: &Encoder, _frame: &FrameCtx) {}

    /// Records the subpass (the render pass and subpass are current).
    fn record(&self, enc: &Encoder, frame: &FrameCtx);

    /// Records what the frame needs after its last render pass (TAA copies its history
    /// out); called once per recorded frame, for every pass.
    fn end_frame(&self, _enc: &Encoder, _frame: &FrameCtx) {}

    /// Per-light occlusion queries the last frame recorded (read back with the counters).
    fn light_queries(&self, _slot: &FrameSlot) -> u32 {
        0
    }

    /// What the pass did in slot `slot`'s completed frame, without queries (the shadow pass's
    /// tiles), into `stats`; called whenever the frame has stats.
    fn frame_stats(&self, _slot: &FrameSlot, _stats: &mut FrameStats) {}

    /// Moves the pass's counters of a completed frame into `stats`.
    fn stats(&self, _results: &QueryResults, _slot: &FrameSlot, _stats: &mut FrameStats) {}
}

/// The pass object of subpass `ctx.subpass`, chosen by its kind.
pub fn build(ctx: &mut BuildCtx) -> gpu::Result<Box<dyn Pass>> {
    let kind = ctx.plan.subpasses[ctx.subpass].kind;
    Ok(match kind {
        SubpassKind::Shadow => Box::new(shadow::Shadow::new(ctx)?),
        SubpassKind::Geometry => Box::new(geometry::Geometry::new(ctx)?),
        SubpassKind::Lighting => Box::new(lighting::Lighting::new(ctx)?),
        SubpassKind::Compose => Box::new(compose::Compose::new(ctx)?),
        SubpassKind::Translucent => Box::new(translucent::Translucent::new(ctx)?),
        SubpassKind::ForwardReference => Box::new(forward_reference::ForwardReference::new(ctx)?),
        SubpassKind::Resolve => Box::new(resolve::Resolve::new(ctx)?),
        SubpassKind::Post(super::plan::PostKind::Taa) => Box::new(taa::Taa::new(ctx)?),
        SubpassKind::Post(post) => Box::new(post::Post::new(ctx, post)?),
    })
}

/// A pipeline description for this subpass (its render pass and index), specialised by the
/// frame's shader configuration.
pub(super) fn desc<'a>(
    ctx: &BuildCtx<'a>,
    name: &'a str,
    layout: vk::PipelineLayout,
    vs: vk::ShaderModule,
    fs: Option<vk::ShaderModule>,
) -> gpu::GraphicsPipelineDesc<'a> {
    let mut d = gpu::GraphicsPipelineDesc::new(name, layout, ctx.render_pass, ctx.index_in_pass, vs, fs);
    d.samples = ctx.plan.raster_samples(ctx.subpass);
    d.specialization = ctx.config.words();
    d
}

/// The shader key of a fragment shader that shades with the light function: its
/// `+cookies` variant (`SPOT_COOKIES` defined: spot lights apply their cookies) when the
/// scene has cookies, so scenes without any run exactly the code they ran before cookies.
pub(super) fn lit_shader(ctx: &BuildCtx, key: &str) -> String {
    if ctx.scene.cookies {
        format!("{key}+cookies")
    } else {
        key.to_string()
    }
}
