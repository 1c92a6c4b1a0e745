//! The render pass plan: settings in, the frame's passes, attachments, subpasses and
//! dependencies out, as data.
//!
//! A frame is a list of render passes ([`PassPlan`]). Without SSAO or bloom it is one pass
//! (geometry → lighting → [forward] → resolve), every attachment but the output transient.
//! Features that read neighbouring pixels split it: SSAO ends a G-buffer pass after the
//! geometry subpass (G-buffer and depth stored, normal and depth sampled) and runs its own
//! full-screen passes before the lighting pass loads them; bloom stores the HDR accumulation
//! and runs a downsample/upsample chain and a tonemap pass; FXAA runs after the tonemap on a
//! stored LDR image. Load and store ops, layouts and usages are derived from which pass
//! uses which attachment, so the renderer ([`Plan::create_render_pass`]) and the traffic
//! profiler always agree.

use super::gbuffer::{Preset, Target};
use crate::vk::{self as gpu, Device, RenderPass};
use ash::vk;
use std::sync::Arc;

pub use crate::settings::RendererKind;

/// What the plan depends on.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanSettings {
    pub renderer: RendererKind,
    pub gbuffer: Preset,
    /// The preset's targets after format overrides (`gbuffer::layout`).
    pub gbuffer_targets: Vec<Target>,
    /// FXAA after the tonemap: the tonemap writes a stored, sampled LDR image and an FXAA
    /// pass writes the output from it.
    pub fxaa: bool,
    /// TAA after the tonemap (deferred, single-sampled): the geometry subpass also writes
    /// screen-space motion ([`Slot::Motion`]), the tonemap writes a stored, sampled LDR image,
    /// and a TAA pass writes the output from it, depth, motion and its own history.
    pub taa: bool,
    /// A render scale below 1 without TAA: the tonemap writes the LDR image and a bilinear
    /// upscale pass writes the output from its scaled top-left corner.
    pub upscale: bool,
    /// The scene has translucent surfaces or light bulbs: the deferred plan gets a FORWARD
    /// subpass after lighting that draws them over the accumulation (depth read-only).
    pub forward_subpass: bool,
    /// Screen-space ambient occlusion (deferred only): splits the frame after the geometry
    /// subpass.
    pub ssao: bool,
    /// Bloom levels (0: off): the accumulation is stored and a chain of half-size images
    /// blurs its bright part before a tonemap pass.
    pub bloom_levels: u32,
    pub output_format: vk::Format,
    pub output_final_layout: vk::ImageLayout,
    pub depth_format: vk::Format,
    pub accum_format: vk::Format,
    /// Keep the G-buffer targets, the HDR accumulation, depth, AO and bloom images after the
    /// frame (STORE, TRANSFER_SRC) for readback.
    pub capture: bool,
    /// Shadows on (some light casts them): a depth-only pass renders every shadow map into
    /// this fixed-size atlas ([`SHADOW_FORMAT`]) before the scene pass, and the lighting,
    /// forward and forward-reference subpasses sample it.
    pub shadow_atlas: Option<vk::Extent2D>,
    /// Samples per pixel of the G-buffer, depth/stencil and accumulation (1: no MSAA). The
    /// resolve subpass (or the tonemap pass with bloom) reads every sample and writes the
    /// single-sampled LDR image; passes that sample the multisampled images read them with
    /// `texelFetch` per sample.
    pub samples: u32,
    /// With `samples > 1`, and (deferred) the LIGHTING subpass runs single-sampled, once per
    /// pixel, into [`Slot::PixelAccum`], from the geometry subpass's resolves: the mean of
    /// each G-buffer target's samples ([`Slot::PixelGBuffer`]) and sample 0 of depth/stencil
    /// ([`Slot::PixelDepth`]); it lists the complex pixels from the multisampled targets; a multisampled
    /// COMPOSE subpass copies each pixel into its samples and shades the listed pixels per
    /// sample (`--msaa-shading list`).
    pub msaa_list: bool,
}

/// The shadow atlas format: depth only, so it can be sampled with a LINEAR compare filter
/// (LINEAR filtering of D32_SFLOAT_S8_UINT is not supported everywhere, lavapipe included).
pub const SHADOW_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// The format of [`Slot::Motion`]: UV units, half floats (exact to 1/2048 of the image for
/// motion below a quarter of it).
pub const MOTION_FORMAT: vk::Format = vk::Format::R16G16_SFLOAT;

/// The format of [`Slot::History`]: colour, and in alpha the history's weight (in current
/// samples, to 1/64, at most 16) as the whole part and a log2 code of the depth below 1 as the
/// fraction (`pack_history` in `shaders/post/taa.frag`; 32-bit floats keep the depth to 0.2%
/// beside the weight; one attachment costs a CPU device much less than two).
pub const HISTORY_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The format of [`Slot::SampleDepth`] and [`Slot::MeanDepth`]: the depth buffer's 32-bit
/// float depth, as a colour that resolves to the mean of its samples.
pub const MEAN_DEPTH_FORMAT: vk::Format = vk::Format::R32_SFLOAT;

/// The role of an attachment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    Output,
    Accum,
    Depth,
    GBuffer(usize),
    /// Raw SSAO term at half resolution, before the depth-aware blur and upsample.
    AoRaw,
    /// Blurred ambient occlusion and view z at half resolution, upsampled by the lighting pass.
    Ao,
    /// Bloom downsample level `n` (size / 2^n).
    BloomDown(u32),
    /// Bloom upsample level `n` (size / 2^n): its own level plus the blurred levels below.
    BloomUp(u32),
    /// The tonemapped image FXAA or TAA reads.
    Ldr,
    /// `PlanSettings::taa`: each pixel's screen-space motion since the last frame (current
    /// minus previous UV, unjittered), written by the geometry subpass.
    Motion,
    /// `PlanSettings::taa`: the resolved frame the TAA subpass writes beside the output
    /// (colour; alpha: the history's weight and the depth the texel was resolved at:
    /// [`HISTORY_FORMAT`]), copied into the TAA pass's own image after the frame (stored,
    /// left in TRANSFER_SRC), which the next frame samples.
    History,
    /// Every shadow map of the frame, one tile each (fixed size, owned by the renderer).
    ShadowAtlas,
    /// `PlanSettings::msaa_list`: the single-sampled accumulation the lighting writes.
    PixelAccum,
    /// `PlanSettings::msaa_list`: sample 0 of depth/stencil (the geometry subpass's depth
    /// resolve), the lighting subpass's depth test and stencil.
    PixelDepth,
    /// `PlanSettings::msaa_list`: the mean of G-buffer target `n`'s samples (the geometry
    /// subpass's colour resolve), what the lighting subpass reads.
    PixelGBuffer(usize),
    /// `PlanSettings::msaa_list`: each sample's depth as a colour (R32F, multisampled), which
    /// the geometry subpass writes beside the G-buffer to resolve into [`Slot::MeanDepth`].
    SampleDepth,
    /// `PlanSettings::msaa_list`: the mean of the samples' depths, the lighting's depth input
    /// (for a plane with the standard sample pattern, exactly the depth at the pixel centre,
    /// so simple pixels light as without MSAA).
    MeanDepth,
}

#[derive(Clone, Debug)]
pub struct AttachmentPlan {
    pub slot: Slot,
    pub name: String,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    /// The image is the frame size divided by 2^shift (at least 1 texel)...
    pub shift: u32,
    /// ... unless it has a size of its own, whatever the frame size (the shadow atlas).
    pub fixed: Option<vk::Extent2D>,
    /// Samples per texel.
    pub samples: u32,
}

impl AttachmentPlan {
    /// Transient: never leaves the render pass (lazily-allocated memory where available).
    pub fn transient(&self) -> bool {
        self.usage.contains(vk::ImageUsageFlags::TRANSIENT_ATTACHMENT)
    }
    /// Its size for a frame of `extent`.
    pub fn extent(&self, extent: vk::Extent2D) -> vk::Extent2D {
        self.fixed.unwrap_or_else(|| shifted(extent, self.shift))
    }
}

/// `extent` divided by 2^shift, at least 1 texel each way.
fn shifted(extent: vk::Extent2D, shift: u32) -> vk::Extent2D {
    vk::Extent2D { width: (extent.width >> shift).max(1), height: (extent.height >> shift).max(1) }
}

/// A full-screen subpass of a post pass: what its fragment shader does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PostKind {
    /// Hemisphere occlusion from depth and normals, at half resolution.
    Ssao,
    /// Depth-aware 4×4 blur of the raw term.
    SsaoBlur,
    /// Bright-pass (level 1) or 13-tap downsample of the level above.
    BloomDown(u32),
    /// Tent upsample of the level below plus this level.
    BloomUp(u32),
    /// Accumulation plus bloom, exposure, tonemap.
    Tonemap,
    Fxaa,
    /// The tonemapped frame resolved against the reprojected history.
    Taa,
    /// The tonemapped frame's scaled corner, bilinearly upscaled to the output.
    Upscale,
}

/// What a subpass does: the renderer builds its pass object, and the traffic profiler
/// charges its fragments, by this kind (exhaustively; names are labels only).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SubpassKind {
    /// Depth-only shadow maps into the shadow atlas, one viewport per tile (before the scene).
    Shadow,
    /// Meshes into the G-buffer targets and depth/stencil.
    Geometry,
    /// Ambient + sun, then point/spot lights in their volumes; reads the G-buffer and depth as
    /// input attachments, blends into the accumulation.
    Lighting,
    /// The deferred FORWARD subpass: light bulbs and translucent surfaces over the
    /// accumulation, depth read-only.
    Translucent,
    /// The forward reference renderer: every light per fragment (plus bulbs and translucency).
    ForwardReference,
    /// `PlanSettings::msaa_list`: the single-sampled lighting into the multisampled
    /// accumulation, then the listed complex pixels per sample.
    Compose,
    /// Tonemap of the accumulation (an input attachment) into the LDR target.
    Resolve,
    /// A full-screen post pass sampling earlier passes' images.
    Post(PostKind),
}

impl SubpassKind {
    /// Timing group (`--stats`, bench): shadow, geometry, lighting, compose, forward, resolve,
    /// ssao, bloom, tonemap, fxaa, taa.
    pub fn group(self) -> &'static str {
        match self {
            SubpassKind::Shadow => "shadow",
            SubpassKind::Geometry => "geometry",
            SubpassKind::Lighting => "lighting",
            SubpassKind::Compose => "compose",
            SubpassKind::Translucent | SubpassKind::ForwardReference => "forward",
            SubpassKind::Resolve => "resolve",
            SubpassKind::Post(PostKind::Ssao | PostKind::SsaoBlur) => "ssao",
            SubpassKind::Post(PostKind::BloomDown(_) | PostKind::BloomUp(_)) => "bloom",
            SubpassKind::Post(PostKind::Tonemap) => "tonemap",
            SubpassKind::Post(PostKind::Fxaa) => "fxaa",
            SubpassKind::Post(PostKind::Taa) => "taa",
            SubpassKind::Post(PostKind::Upscale) => "upscale",
        }
    }
}

#[derive(Clone, Debug)]
pub struct SubpassPlan {
    /// Label for debug markers and reports (never used for dispatch).
    pub name: String,
    pub kind: SubpassKind,
    /// Index into [`Plan::passes`].
    pub pass: usize,
    /// (attachment index, layout)
    pub colors: Vec<(u32, vk::ImageLayout)>,
    /// (attachment index, layout, aspect)
    pub inputs: Vec<(u32, vk::ImageLayout, vk::ImageAspectFlags)>,
    pub depth: Option<(u32, vk::ImageLayout)>,
    /// A single-sampled attachment the multisampled depth/stencil resolves into (sample 0 of
    /// depth and stencil) at the end of the subpass.
    pub depth_resolve: Option<u32>,
    /// Single-sampled attachments the colour attachments resolve into (the mean of their
    /// samples), one per colour attachment; empty: none.
    pub resolves: Vec<u32>,
    /// Attachments of earlier passes this subpass samples (combined image samplers).
    pub samples: Vec<u32>,
}

impl SubpassPlan {
    /// Whether it uses attachment `a` as a colour, input or depth attachment.
    pub fn references(&self, a: u32) -> bool {
        self.layout_of(a).is_some()
    }

    /// The layout it uses attachment `a` in (colour, else input, else depth reference).
    pub fn layout_of(&self, a: u32) -> Option<vk::ImageLayout> {
        self.colors
            .iter()
            .find(|c| c.0 == a)
            .map(|c| c.1)
            .or(self.inputs.iter().find(|i| i.0 == a).map(|i| i.1))
            .or(self.depth.filter(|d| d.0 == a).map(|d| d.1))
            .or((self.depth_resolve == Some(a)).then_some(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL))
            .or(self.resolves.contains(&a).then_some(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL))
    }

    /// The post effect of a full-screen post subpass.
    pub fn post(&self) -> Option<PostKind> {
        match self.kind {
            SubpassKind::Post(k) => Some(k),
            _ => None,
        }
    }
}

/// How one render pass uses one attachment.
#[derive(Clone, Copy, Debug)]
pub struct PassAttachment {
    pub attachment: u32,
    pub load: vk::AttachmentLoadOp,
    pub store: vk::AttachmentStoreOp,
    pub stencil_load: vk::AttachmentLoadOp,
    pub stencil_store: vk::AttachmentStoreOp,
    pub initial_layout: vk::ImageLayout,
    pub final_layout: vk::ImageLayout,
}

#[derive(Clone, Debug)]
pub struct PassPlan {
    pub name: String,
    /// Framebuffer order.
    pub attachments: Vec<PassAttachment>,
    /// Its subpasses: `Plan::subpasses[first_subpass..first_subpass + subpass_count]`.
    pub first_subpass: usize,
    pub subpass_count: usize,
    pub dependencies: Vec<vk::SubpassDependency2<'static>>,
    /// Size shift of its attachments.
    pub shift: u32,
    /// Their own size (the shadow pass), whatever the frame size.
    pub fixed: Option<vk::Extent2D>,
    /// It renders at the output size (TAA, the upscale), not the scene's render size.
    pub output_size: bool,
}

impl PassPlan {
    pub fn subpasses(&self) -> std::ops::Range<usize> {
        self.first_subpass..self.first_subpass + self.subpass_count
    }
    /// Its render area (and framebuffer size) for a frame of `extent`.
    pub fn extent(&self, extent: vk::Extent2D) -> vk::Extent2D {
        self.fixed.unwrap_or_else(|| shifted(extent, self.shift))
    }

    /// This pass's framebuffer position of plan attachment `index`.
    pub fn local(&self, index: u32) -> Option<u32> {
        self.attachments.iter().position(|a| a.attachment == index).map(|i| i as u32)
    }
}

#[derive(Clone, Debug)]
pub struct Plan {
    pub settings: PlanSettings,
    pub attachments: Vec<AttachmentPlan>,
    pub subpasses: Vec<SubpassPlan>,
    pub passes: Vec<PassPlan>,
}

pub const OUTPUT: u32 = 0;
pub const ACCUM: u32 = 1;
pub const DEPTH: u32 = 2;
pub const FIRST_GBUFFER: u32 = 3;

pub use crate::settings::BLOOM_LEVELS;

const COLOR_OUT: vk::PipelineStageFlags = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT;
const TESTS: vk::PipelineStageFlags = vk::PipelineStageFlags::from_raw(
    vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS.as_raw() | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS.as_raw(),
);
const FRAG: vk::PipelineStageFlags = vk::PipelineStageFlags::FRAGMENT_SHADER;

fn dep(
    src: u32,
    dst: u32,
    src_stage: vk::PipelineStageFlags,
    src_access: vk::AccessFlags,
    dst_stage: vk::PipelineStageFlags,
    dst_access: vk::AccessFlags,
) -> vk::SubpassDependency2<'static> {
    let by_region = if src != vk::SUBPASS_EXTERNAL && dst != vk::SUBPASS_EXTERNAL {
        vk::DependencyFlags::BY_REGION
    } else {
        vk::DependencyFlags::empty()
    };
    vk::SubpassDependency2::default()
        .src_subpass(src)
        .dst_subpass(dst)
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .dependency_flags(by_region)
}

/// Dependencies of a render pass of `n` subpasses, each reading (as input attachments,
/// depth or stencil) what the one before wrote:
/// * EXTERNAL → 0: attachment writes, sampled and input reads and readback copies of earlier
///   passes and of the previous frame (read-after-write on loaded or sampled images,
///   write-after-write and write-after-read on reused ones);
/// * EXTERNAL → last: the output, first used there (a swapchain image after its acquire
///   semaphore, which waits at COLOR_ATTACHMENT_OUTPUT);
/// * i → i+1: colour and depth/stencil writes (tests included) before input-attachment reads,
///   depth tests and stencil writes of the next subpass, by region;
/// * every subpass → EXTERNAL: its writes before later passes load or sample them, and before
///   the readback copies of captured targets;
/// * EXTERNAL → each later subpass in `sampling` (that samples an earlier pass's image, e.g.
///   the shadow atlas in the lighting subpass): as EXTERNAL → 0, the earlier passes' writes
///   before its fragment shader reads (and before its attachments' first loads).
/// * i → `composing` (the compose subpass, `PlanSettings::msaa_list`): the complex-pixel
///   list the lighting subpass's fragment shaders append to, before the compose subpass
///   reads its count (indirect draw) and its pixels (vertex shader); not by region.
fn chain_dependencies(n: u32, sampling: &[u32], composing: Option<u32>) -> Vec<vk::SubpassDependency2<'static>> {
    use vk::AccessFlags as A;
    let ext = vk::SUBPASS_EXTERNAL;
    let last = n - 1;
    let all_writes = A::COLOR_ATTACHMENT_WRITE | A::DEPTH_STENCIL_ATTACHMENT_WRITE;
    let all_att = all_writes | A::COLOR_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_READ | A::INPUT_ATTACHMENT_READ;
    let transfer = vk::PipelineStageFlags::TRANSFER;
    let mut deps = vec![
        dep(
            ext,
            0,
            COLOR_OUT | TESTS | FRAG | transfer,
            all_writes,
            COLOR_OUT | TESTS | FRAG,
            all_att | A::SHADER_READ,
        ),
        dep(ext, last, COLOR_OUT, A::empty(), COLOR_OUT, A::COLOR_ATTACHMENT_WRITE),
    ];
    for i in 0..last {
        deps.push(dep(i, i + 1, COLOR_OUT | TESTS, all_writes, FRAG | TESTS | COLOR_OUT, all_att));
    }
    for &i in sampling.iter().filter(|&&i| i > 0) {
        // As EXTERNAL → 0: this dependency also orders the loads and layout transitions of
        // the attachments first used in subpass i.
        deps.push(dep(
            ext,
            i,
            COLOR_OUT | TESTS | FRAG | transfer,
            all_writes,
            COLOR_OUT | TESTS | FRAG,
            all_att | A::SHADER_READ,
        ));
    }
    if let Some(c) = composing.filter(|&c| c > 0) {
        let stages = vk::PipelineStageFlags::DRAW_INDIRECT | vk::PipelineStageFlags::VERTEX_SHADER;
        deps.push(
            dep(c - 1, c, FRAG, A::SHADER_WRITE, stages, A::INDIRECT_COMMAND_READ | A::SHADER_READ)
                .dependency_flags(vk::DependencyFlags::empty()),
        );
    }
    for i in 0..n {
        let (dst, access) = (transfer | FRAG | TESTS | COLOR_OUT, A::TRANSFER_READ | A::SHADER_READ | all_att);
        deps.push(dep(i, ext, COLOR_OUT | TESTS, all_writes, dst, access));
    }
    deps
}

/// Collects attachments and subpasses, then derives each pass's ops and layouts.
struct Builder {
    attachments: Vec<AttachmentPlan>,
    subpasses: Vec<SubpassPlan>,
    /// (name, first subpass) of every pass.
    passes: Vec<(String, usize)>,
}

impl Builder {
    fn att(&mut self, slot: Slot, name: impl Into<String>, format: vk::Format, shift: u32) -> u32 {
        let usage = vk::ImageUsageFlags::empty();
        self.attachments.push(AttachmentPlan {
            slot,
            name: name.into(),
            format,
            usage,
            shift,
            fixed: None,
            samples: 1,
        });
        self.attachments.len() as u32 - 1
    }

    /// Starts a new render pass at the next subpass.
    fn pass(&mut self, name: &str) {
        self.passes.push((name.to_string(), self.subpasses.len()));
    }

    fn subpass(&mut self, name: &str, kind: SubpassKind) -> &mut SubpassPlan {
        self.subpasses.push(SubpassPlan {
            name: name.to_string(),
            kind,
            pass: self.passes.len() - 1,
            colors: vec![],
            inputs: vec![],
            depth: None,
            depth_resolve: None,
            resolves: vec![],
            samples: vec![],
        });
        self.subpasses.last_mut().expect("just pushed")
    }

    /// A render pass of one full-screen subpass writing `target` from `samples`.
    fn post(&mut self, name: &str, kind: PostKind, target: u32, samples: &[u32]) {
        self.pass(name);
        let s = self.subpass(name, SubpassKind::Post(kind));
        s.colors = vec![(target, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)];
        s.samples = samples.to_vec();
    }

    /// Per attachment: the passes that use it as an attachment (in order, once each), and
    /// the passes that sample it.
    fn uses(&self) -> (Vec<Vec<usize>>, Vec<Vec<usize>>) {
        let n_att = self.attachments.len();
        let mut attached: Vec<Vec<usize>> = vec![vec![]; n_att];
        let mut sampled: Vec<Vec<usize>> = vec![vec![]; n_att];
        for sp in &self.subpasses {
            for a in 0..n_att as u32 {
                if sp.references(a) && attached[a as usize].last() != Some(&sp.pass) {
                    attached[a as usize].push(sp.pass);
                }
                if sp.samples.contains(&a) {
                    sampled[a as usize].push(sp.pass);
                }
            }
        }
        (attached, sampled)
    }

    /// Load/store ops and layouts of attachment `a` in pass `p`, its `pos`-th pass among
    /// `attached` (the passes using it); `initial` is its layout when the pass begins.
    #[allow(clippy::too_many_arguments)]
    fn pass_attachment(
        &self,
        s: &PlanSettings,
        a: u32,
        p: usize,
        subs: &[SubpassPlan],
        attached: &[usize],
        sampled: &[usize],
        pos: usize,
        initial: vk::ImageLayout,
    ) -> PassAttachment {
        use vk::ImageLayout as L;
        let slot = self.attachments[a as usize].slot;
        let is_depth = matches!(slot, Slot::Depth | Slot::PixelDepth);
        let written_before = pos > 0;
        let used_after = attached.get(pos + 1).is_some() || sampled.iter().any(|&q| q > p);
        let captured = self.captured(s, a) && attached.len() == pos + 1;
        // The shadow atlas persists across frames (maps of lights that did not move are kept;
        // the shadow pass clears the tiles it renders): loaded from the layout the frames
        // leave it in.
        let persistent = slot == Slot::ShadowAtlas;
        // The compose subpass writes every sample of the accumulation it starts.
        let composed = subs.iter().find(|sp| sp.references(a)).is_some_and(|sp| sp.kind == SubpassKind::Compose);
        let load = if written_before || persistent {
            vk::AttachmentLoadOp::LOAD
        } else if matches!(
            slot,
            Slot::Accum | Slot::PixelAccum | Slot::Depth | Slot::ShadowAtlas | Slot::SampleDepth | Slot::Motion
        ) && !composed
        {
            // (SampleDepth: the sky's samples keep the far plane, 0, in the mean; Motion: the
            // sky does not move.)
            vk::AttachmentLoadOp::CLEAR
        } else {
            vk::AttachmentLoadOp::DONT_CARE
        };
        // The TAA history is copied out after the frame.
        let history = matches!(slot, Slot::History);
        let keep = used_after || slot == Slot::Output || captured || history;
        // The layout of its last reference in this pass.
        let in_pass = subs.iter().rev().find_map(|sp| sp.layout_of(a)).expect("used in this pass");
        let final_layout = if slot == Slot::Output {
            s.output_final_layout
        } else if used_after && is_depth {
            L::DEPTH_STENCIL_READ_ONLY_OPTIMAL
        } else if used_after {
            L::SHADER_READ_ONLY_OPTIMAL
        } else if captured || history {
            L::TRANSFER_SRC_OPTIMAL
        } else {
            in_pass
        };
        // The stencil is the lighting subpass's scratch: cleared where it runs, never kept.
        let lighting = subs.iter().any(|sp| sp.kind == SubpassKind::Lighting);
        PassAttachment {
            attachment: a,
            load,
            store: if keep { vk::AttachmentStoreOp::STORE } else { vk::AttachmentStoreOp::DONT_CARE },
            stencil_load: if is_depth && lighting {
                vk::AttachmentLoadOp::CLEAR
            } else {
                vk::AttachmentLoadOp::DONT_CARE
            },
            stencil_store: vk::AttachmentStoreOp::DONT_CARE,
            initial_layout: if written_before {
                initial
            } else if persistent {
                L::SHADER_READ_ONLY_OPTIMAL
            } else {
                L::UNDEFINED
            },
            final_layout,
        }
    }

    /// Whether attachment `a` is kept for readback: with `capture`, every image but the output,
    /// the LDR image and the shadow atlas, when single-sampled (a multisampled image cannot be
    /// copied to a buffer).
    fn captured(&self, s: &PlanSettings, a: u32) -> bool {
        let at = &self.attachments[a as usize];
        s.capture
            && at.samples == 1
            && !matches!(
                at.slot,
                Slot::Output
                    | Slot::Ldr
                    | Slot::ShadowAtlas
                    | Slot::PixelAccum
                    | Slot::PixelDepth
                    | Slot::PixelGBuffer(_)
                    | Slot::SampleDepth
                    | Slot::MeanDepth
                    | Slot::History
            )
    }

    /// Image usages follow from the references, captures and stores.
    fn usage(&self, s: &PlanSettings, a: u32, stored: bool) -> vk::ImageUsageFlags {
        use vk::ImageUsageFlags as U;
        let mut usage = U::empty();
        for sp in &self.subpasses {
            if sp.colors.iter().any(|c| c.0 == a) || sp.resolves.contains(&a) {
                usage |= U::COLOR_ATTACHMENT;
            }
            if sp.depth.is_some_and(|d| d.0 == a) || sp.depth_resolve == Some(a) {
                usage |= U::DEPTH_STENCIL_ATTACHMENT;
            }
            if sp.inputs.iter().any(|x| x.0 == a) {
                usage |= U::INPUT_ATTACHMENT;
            }
            if sp.samples.contains(&a) {
                usage |= U::SAMPLED;
            }
        }
        let slot = self.attachments[a as usize].slot;
        if self.captured(s, a)
            || matches!(slot, Slot::History)
            || (slot == Slot::Output && s.output_final_layout == vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        {
            usage |= U::TRANSFER_SRC;
        }
        if !stored && !usage.contains(U::SAMPLED) {
            usage |= U::TRANSIENT_ATTACHMENT;
        }
        usage
    }

    /// Derives every pass's attachment ops and layouts, and every attachment's usage.
    fn finish(mut self, s: &PlanSettings) -> Plan {
        let (attached, sampled) = self.uses();
        let n_att = self.attachments.len();
        let mut stored = vec![false; n_att];
        let mut last_layout = vec![vk::ImageLayout::UNDEFINED; n_att];
        let mut passes = Vec::with_capacity(self.passes.len());
        for p in 0..self.passes.len() {
            let end = self.passes.get(p + 1).map_or(self.subpasses.len(), |n| n.1);
            let range = self.passes[p].1..end;
            let subs = &self.subpasses[range.clone()];
            let sampling: Vec<u32> =
                subs.iter().enumerate().filter(|(_, sp)| !sp.samples.is_empty()).map(|(i, _)| i as u32).collect();
            let composing = subs.iter().position(|sp| sp.kind == SubpassKind::Compose).map(|i| i as u32);
            let mut list = Vec::new();
            for a in 0..n_att {
                let Some(pos) = attached[a].iter().position(|&q| q == p) else { continue };
                let pa = self.pass_attachment(s, a as u32, p, subs, &attached[a], &sampled[a], pos, last_layout[a]);
                stored[a] |= pa.store == vk::AttachmentStoreOp::STORE;
                last_layout[a] = pa.final_layout;
                list.push(pa);
            }
            let first = list.first().map(|pa| &self.attachments[pa.attachment as usize]);
            let (shift, fixed) = first.map_or((0, None), |a| (a.shift, a.fixed));
            passes.push(PassPlan {
                name: self.passes[p].0.clone(),
                attachments: list,
                first_subpass: range.start,
                subpass_count: range.len(),
                dependencies: chain_dependencies(range.len() as u32, &sampling, composing),
                shift,
                fixed,
                output_size: subs
                    .iter()
                    .any(|sp| matches!(sp.kind, SubpassKind::Post(PostKind::Taa | PostKind::Upscale))),
            });
        }
        for a in 0..n_att {
            self.attachments[a].usage = self.usage(s, a as u32, stored[a]);
        }
        Plan { settings: s.clone(), attachments: self.attachments, subpasses: self.subpasses, passes }
    }
}

impl Plan {
    pub fn new(s: &PlanSettings) -> Plan {
        let mut b = Builder { attachments: vec![], subpasses: vec![], passes: vec![] };
        let a = Attachments::declare(&mut b, s);
        if a.deferred {
            deferred_subpasses(&mut b, s, &a);
        } else {
            use vk::ImageLayout as L;
            b.pass("scene");
            let f = b.subpass("forward", SubpassKind::ForwardReference);
            f.colors = vec![(ACCUM, L::COLOR_ATTACHMENT_OPTIMAL)];
            f.depth = Some((DEPTH, L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL));
            f.samples = a.shadow.clone();
        }
        resolve(&mut b, s.bloom_levels, &a.down, &a.up, a.ldr.unwrap_or(OUTPUT));
        match (a.ldr, a.motion) {
            (Some(ldr), Some(motion)) => {
                b.post("taa", PostKind::Taa, OUTPUT, &[ldr, DEPTH, motion]);
                let t = b.subpasses.last_mut().expect("just added");
                let history = a.history.expect("with the motion target");
                t.colors.push((history, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL));
            }
            (Some(ldr), None) if s.upscale => b.post("upscale", PostKind::Upscale, OUTPUT, &[ldr]),
            (Some(ldr), None) => b.post("fxaa", PostKind::Fxaa, OUTPUT, &[ldr]),
            _ => {}
        }
        b.finish(s)
    }

    /// Samples per pixel the pipelines of subpass `subpass` rasterize with (those of its
    /// colour and depth attachments; 1 without any).
    pub fn raster_samples(&self, subpass: usize) -> u32 {
        let sp = &self.subpasses[subpass];
        sp.colors.first().map(|c| c.0).or(sp.depth.map(|d| d.0)).map_or(1, |a| self.attachments[a as usize].samples)
    }

    /// Global index of the (first) subpass of kind `kind`.
    pub fn subpass_of(&self, kind: SubpassKind) -> Option<usize> {
        self.subpasses.iter().position(|s| s.kind == kind)
    }

    /// (pass index, subpass index within the pass) of global subpass `subpass`.
    pub fn locate(&self, subpass: usize) -> (usize, u32) {
        let pass = self.subpasses[subpass].pass;
        (pass, (subpass - self.passes[pass].first_subpass) as u32)
    }

    /// Index of the attachment with role `slot`.
    pub fn find(&self, slot: Slot) -> Option<u32> {
        self.attachments.iter().position(|a| a.slot == slot).map(|i| i as u32)
    }

    /// True when some pass stores attachment `index`.
    pub fn stored(&self, index: u32) -> bool {
        self.passes
            .iter()
            .flat_map(|p| &p.attachments)
            .any(|a| a.attachment == index && a.store == vk::AttachmentStoreOp::STORE)
    }

    /// The layout attachment `index` is in after the frame (the final layout of the last
    /// pass that uses it as an attachment).
    pub fn frame_final_layout(&self, index: u32) -> vk::ImageLayout {
        self.passes
            .iter()
            .flat_map(|p| &p.attachments)
            .filter(|a| a.attachment == index)
            .last()
            .map_or(vk::ImageLayout::UNDEFINED, |a| a.final_layout)
    }

    /// Builds render pass `pass` with `vkCreateRenderPass2`.
    pub fn create_render_pass(&self, device: &Arc<Device>, pass: usize) -> gpu::Result<RenderPass> {
        let p = &self.passes[pass];
        let attachments: Vec<_> = p
            .attachments
            .iter()
            .map(|a| {
                vk::AttachmentDescription2::default()
                    .format(self.attachments[a.attachment as usize].format)
                    .samples(vk::SampleCountFlags::from_raw(self.attachments[a.attachment as usize].samples))
                    .load_op(a.load)
                    .store_op(a.store)
                    .stencil_load_op(a.stencil_load)
                    .stencil_store_op(a.stencil_store)
                    .initial_layout(a.initial_layout)
                    .final_layout(a.final_layout)
            })
            .collect();
        let local = |a: u32| p.local(a).expect("a subpass references an attachment of its pass");
        let refs: Vec<SubpassRefs> = self.subpasses[p.subpasses()].iter().map(|s| SubpassRefs::new(s, local)).collect();
        // Sample 0 of depth and stencil (the one resolve mode every device has for both).
        let mut resolves: Vec<Option<vk::SubpassDescriptionDepthStencilResolve>> = refs
            .iter()
            .map(|r| {
                r.depth_resolve.as_ref().map(|r| {
                    vk::SubpassDescriptionDepthStencilResolve::default()
                        .depth_resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
                        .stencil_resolve_mode(vk::ResolveModeFlags::SAMPLE_ZERO)
                        .depth_stencil_resolve_attachment(r)
                })
            })
            .collect();
        let subpasses: Vec<_> = refs
            .iter()
            .zip(resolves.iter_mut())
            .map(|(r, resolve)| {
                let mut d = vk::SubpassDescription2::default()
                    .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
                    .color_attachments(&r.colors)
                    .input_attachments(&r.inputs);
                if !r.color_resolves.is_empty() {
                    d = d.resolve_attachments(&r.color_resolves);
                }
                if let Some(depth) = &r.depth {
                    d = d.depth_stencil_attachment(depth);
                }
                if let Some(resolve) = resolve {
                    d = d.push_next(resolve);
                }
                d
            })
            .collect();
        let info = vk::RenderPassCreateInfo2::default()
            .attachments(&attachments)
            .subpasses(&subpasses)
            .dependencies(&p.dependencies);
        let gbuffer =
            p.attachments.iter().any(|a| matches!(self.attachments[a.attachment as usize].slot, Slot::GBuffer(_)));
        let name = if gbuffer {
            format!("deferred {} render pass ({})", p.name, self.settings.gbuffer.name())
        } else {
            format!("{} render pass", p.name)
        };
        RenderPass::new(device, &info, &name)
    }
}

/// The attachment references of one subpass, by pass-local index.
struct SubpassRefs {
    colors: Vec<vk::AttachmentReference2<'static>>,
    inputs: Vec<vk::AttachmentReference2<'static>>,
    depth: Option<vk::AttachmentReference2<'static>>,
    depth_resolve: Option<vk::AttachmentReference2<'static>>,
    color_resolves: Vec<vk::AttachmentReference2<'static>>,
}

impl SubpassRefs {
    fn new(s: &SubpassPlan, local: impl Fn(u32) -> u32) -> SubpassRefs {
        let r = |a: u32, layout: vk::ImageLayout, aspect: vk::ImageAspectFlags| {
            vk::AttachmentReference2::default().attachment(local(a)).layout(layout).aspect_mask(aspect)
        };
        let depth_stencil = vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL;
        SubpassRefs {
            colors: s.colors.iter().map(|&(a, l)| r(a, l, vk::ImageAspectFlags::COLOR)).collect(),
            inputs: s.inputs.iter().map(|&(a, l, aspect)| r(a, l, aspect)).collect(),
            depth: s.depth.map(|(a, l)| r(a, l, depth_stencil)),
            depth_resolve: s
                .depth_resolve
                .map(|a| r(a, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL, depth_stencil)),
            color_resolves: s
                .resolves
                .iter()
                .map(|&a| r(a, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, vk::ImageAspectFlags::COLOR))
                .collect(),
        }
    }
}
/// The attachments of a plan beside the output, accumulation and depth (indices into the
/// plan's attachments), declared in the order the plan lists them.
struct Attachments {
    deferred: bool,
    /// The G-buffer targets (deferred only).
    gb: Vec<u32>,
    /// SSAO: the raw and the blurred term.
    ao: Option<(u32, u32)>,
    /// Bloom's downsample levels 1..=levels and upsample levels 1..levels.
    down: Vec<u32>,
    up: Vec<u32>,
    /// FXAA's or TAA's input: the tonemapped image.
    ldr: Option<u32>,
    /// TAA: the motion target the geometry subpass writes.
    motion: Option<u32>,
    /// TAA: the history its subpass writes.
    history: Option<u32>,
    /// `--msaa-shading list`: the single-sampled accumulation and depth/stencil.
    pixel: Option<(u32, u32)>,
    /// With it: (multisampled, resolved) per target, then (sample depths, mean depth).
    resolved: Vec<(u32, u32)>,
    /// The shadow atlas (its pass declared too), sampled by every subpass that shades.
    shadow: Vec<u32>,
}

impl Attachments {
    fn declare(b: &mut Builder, s: &PlanSettings) -> Attachments {
        use vk::ImageLayout as L;
        let deferred = s.renderer == RendererKind::Deferred;
        b.att(Slot::Output, "output", s.output_format, 0);
        b.att(Slot::Accum, "accum", s.accum_format, 0);
        b.att(Slot::Depth, "depth", s.depth_format, 0);
        let gb: Vec<u32> = if deferred {
            s.gbuffer_targets
                .iter()
                .enumerate()
                .map(|(i, t)| b.att(Slot::GBuffer(i), format!("gbuffer.{}", t.name), t.format, 0))
                .collect()
        } else {
            vec![]
        };
        // The multisampled set: everything the scene subpasses rasterize into.
        for a in [ACCUM, DEPTH].into_iter().chain(gb.iter().copied()) {
            b.attachments[a as usize].samples = s.samples.max(1);
        }
        let ao = (s.ssao && deferred).then(|| {
            // Both at half resolution; the blurred AO keeps each texel's view z for the
            // lighting pass's depth-aware upsample.
            let raw = b.att(Slot::AoRaw, "ao.raw", vk::Format::R8_UNORM, 1);
            (raw, b.att(Slot::Ao, "ao", vk::Format::R16G16_SFLOAT, 1))
        });
        let levels = s.bloom_levels;
        let down: Vec<u32> =
            (1..=levels).map(|k| b.att(Slot::BloomDown(k), format!("bloom.down.{k}"), s.accum_format, k)).collect();
        // up[k - 1] is level k; the deepest level has no upsample image (its downsample is used).
        let up: Vec<u32> =
            (1..levels).map(|k| b.att(Slot::BloomUp(k), format!("bloom.up.{k}"), s.accum_format, k)).collect();
        let taa = s.taa && deferred && s.samples <= 1;
        let ldr = (s.fxaa || taa || s.upscale).then(|| b.att(Slot::Ldr, "ldr", vk::Format::R8G8B8A8_SRGB, 0));
        let motion = taa.then(|| b.att(Slot::Motion, "motion", MOTION_FORMAT, 0));
        let history = taa.then(|| b.att(Slot::History, "taa.history", HISTORY_FORMAT, 0));
        // --msaa-shading list: the single-sampled accumulation and depth/stencil of the lighting.
        let pixel = (deferred && s.msaa_list).then(|| {
            (
                b.att(Slot::PixelAccum, "accum.pixel", s.accum_format, 0),
                b.att(Slot::PixelDepth, "depth.pixel", s.depth_format, 0),
            )
        });
        // With it, what the geometry subpass resolves for the lighting: each target, and the
        // depths (written as a colour) with the mean depth last.
        let resolved: Vec<(u32, u32)> = match pixel {
            Some(_) => {
                let targets = gb.iter().zip(&s.gbuffer_targets).enumerate().map(|(i, (&a, t))| {
                    (a, b.att(Slot::PixelGBuffer(i), format!("gbuffer.{}.pixel", t.name), t.format, 0))
                });
                let mut resolved: Vec<(u32, u32)> = targets.collect();
                let depths = b.att(Slot::SampleDepth, "depth.samples", MEAN_DEPTH_FORMAT, 0);
                b.attachments[depths as usize].samples = s.samples;
                let mean = b.att(Slot::MeanDepth, "depth.mean", MEAN_DEPTH_FORMAT, 0);
                resolved.push((depths, mean));
                resolved
            }
            None => vec![],
        };
        let shadow: Vec<u32> = s
            .shadow_atlas
            .map(|extent| {
                let a = b.att(Slot::ShadowAtlas, "shadow.atlas", SHADOW_FORMAT, 0);
                b.attachments[a as usize].fixed = Some(extent);
                b.pass("shadow");
                let sh = b.subpass("shadow", SubpassKind::Shadow);
                sh.depth = Some((a, L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL));
                a
            })
            .into_iter()
            .collect();
        Attachments { deferred, gb, ao, down, up, ldr, motion, history, pixel, resolved, shadow }
    }
}

/// The deferred frame's scene subpasses: geometry (then SSAO in passes of its own), lighting,
/// compose with the complex-pixel list, forward.
fn deferred_subpasses(b: &mut Builder, s: &PlanSettings, a: &Attachments) {
    use vk::ImageLayout as L;
    let (gb, resolved, pixel) = (&a.gb, &a.resolved, a.pixel);
    let ds_read = L::DEPTH_READ_ONLY_STENCIL_ATTACHMENT_OPTIMAL;
    b.pass(if a.ao.is_some() { "gbuffer" } else { "scene" });
    let g = b.subpass("geometry", SubpassKind::Geometry);
    g.colors = gb.iter().map(|&a| (a, L::COLOR_ATTACHMENT_OPTIMAL)).collect();
    g.depth = Some((DEPTH, L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL));
    // TAA: the motion target after the G-buffer's (location GBUFFER_TARGETS).
    g.colors.extend(a.motion.map(|m| (m, L::COLOR_ATTACHMENT_OPTIMAL)));
    g.depth_resolve = pixel.map(|p| p.1);
    if !resolved.is_empty() {
        g.colors = resolved.iter().map(|&(a, _)| (a, L::COLOR_ATTACHMENT_OPTIMAL)).collect();
        g.resolves = resolved.iter().map(|&(_, r)| r).collect();
    }
    if let Some((raw, ao)) = a.ao {
        let normals = s.gbuffer.normal_targets().iter().map(|&i| gb[i]);
        let samples: Vec<u32> = std::iter::once(DEPTH).chain(normals).collect();
        b.post("ssao", PostKind::Ssao, raw, &samples);
        b.post("ssao_blur", PostKind::SsaoBlur, ao, &[raw, DEPTH]);
        b.pass("lighting");
    }
    let gb_inputs: Vec<_> = gb
        .iter()
        .map(|&a| (a, L::SHADER_READ_ONLY_OPTIMAL, vk::ImageAspectFlags::COLOR))
        .chain(std::iter::once((DEPTH, ds_read, vk::ImageAspectFlags::DEPTH)))
        .collect();
    let (lit, lit_depth) = pixel.unwrap_or((ACCUM, DEPTH));
    let lit_samples: Vec<u32> = a.ao.map(|(_, ao)| ao).into_iter().chain(a.shadow.iter().copied()).collect();
    let l = b.subpass("lighting", SubpassKind::Lighting);
    l.colors = vec![(lit, L::COLOR_ATTACHMENT_OPTIMAL)];
    if pixel.is_some() {
        // The single-sampled targets and mean depth the lights read, then what the
        // complex-pixel classification reads beside them: the multisampled normal
        // target (for sample 0's normal) and sample 0's depth.
        let normal = gb[s.gbuffer.normal_targets()[0]];
        l.inputs = resolved
            .iter()
            .map(|&(_, a)| (a, L::SHADER_READ_ONLY_OPTIMAL, vk::ImageAspectFlags::COLOR))
            .chain([
                (normal, L::SHADER_READ_ONLY_OPTIMAL, vk::ImageAspectFlags::COLOR),
                (lit_depth, ds_read, vk::ImageAspectFlags::DEPTH),
            ])
            .collect();
    } else {
        l.inputs = gb_inputs.clone();
    }
    l.depth = Some((lit_depth, ds_read));
    l.samples = lit_samples.clone();
    if let Some((pixel_accum, _)) = pixel {
        let c = b.subpass("compose", SubpassKind::Compose);
        c.colors = vec![(ACCUM, L::COLOR_ATTACHMENT_OPTIMAL)];
        c.inputs = gb_inputs;
        c.inputs.push((pixel_accum, L::SHADER_READ_ONLY_OPTIMAL, vk::ImageAspectFlags::COLOR));
        c.depth = Some((DEPTH, ds_read));
        c.samples = lit_samples;
    }
    if s.forward_subpass {
        let f = b.subpass("forward", SubpassKind::Translucent);
        f.colors = vec![(ACCUM, L::COLOR_ATTACHMENT_OPTIMAL)];
        f.depth = Some((DEPTH, ds_read));
        f.samples = a.shadow.clone();
    }
}

/// The HDR accumulation into `tonemapped`: one resolve subpass without bloom, else the bloom
/// chain (`levels` downsamples into `down`, upsamples back into `up`) and the tonemap pass.
fn resolve(b: &mut Builder, levels: u32, down: &[u32], up: &[u32], tonemapped: u32) {
    use vk::ImageLayout as L;
    if levels == 0 {
        let r = b.subpass("resolve", SubpassKind::Resolve);
        r.colors = vec![(tonemapped, L::COLOR_ATTACHMENT_OPTIMAL)];
        r.inputs = vec![(ACCUM, L::SHADER_READ_ONLY_OPTIMAL, vk::ImageAspectFlags::COLOR)];
    } else {
        for k in 1..=levels {
            let src = if k == 1 { ACCUM } else { down[k as usize - 2] };
            b.post(&format!("bloom_down_{k}"), PostKind::BloomDown(k), down[k as usize - 1], &[src]);
        }
        for k in (1..levels).rev() {
            let below = if k + 1 == levels { down[k as usize] } else { up[k as usize] };
            let here = [down[k as usize - 1], below];
            b.post(&format!("bloom_up_{k}"), PostKind::BloomUp(k), up[k as usize - 1], &here);
        }
        let top = if levels > 1 { up[0] } else { down[0] };
        b.post("tonemap", PostKind::Tonemap, tonemapped, &[ACCUM, top]);
    }
}
