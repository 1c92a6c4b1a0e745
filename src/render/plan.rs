//! The render pass plan: settings in, attachments/subpasses/dependencies out, as data.
//!
//! Rendering builds its `VkRenderPass` from a [`Plan`] (see [`Plan::create_render_pass`]);
//! the traffic profiler reads the same plan, so both always agree.

use super::gbuffer::{Preset, Target};
use crate::vk::{self as gpu, Device, RenderPass};
use ash::vk;
use std::sync::Arc;

/// Which renderer a frame uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RendererKind {
    /// G-buffer, stencil-marked light volumes, tonemap: one render pass, three subpasses.
    Deferred,
    /// One pass that loops over every light per fragment: the reference (oracle).
    Forward,
}

/// What the plan depends on.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanSettings {
    pub renderer: RendererKind,
    pub gbuffer: Preset,
    /// The preset's targets after format overrides (`gbuffer::layout`).
    pub gbuffer_targets: Vec<Target>,
    /// FXAA after the scene pass: the resolve subpass writes a stored, sampled LDR image
    /// and a post render pass (see [`Plan::post`]) writes the output from it.
    pub fxaa: bool,
    /// The scene has translucent surfaces: the deferred plan gets a FORWARD subpass after
    /// lighting that blends them over the accumulation (depth read-only).
    pub translucency: bool,
    pub output_format: vk::Format,
    pub output_final_layout: vk::ImageLayout,
    pub depth_format: vk::Format,
    pub accum_format: vk::Format,
    /// Keep the G-buffer targets, the HDR accumulation and depth after the pass (STORE,
    /// TRANSFER_SRC) for readback.
    pub capture: bool,
}

/// The role of an attachment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    Output,
    Accum,
    Depth,
    GBuffer(usize),
}

#[derive(Clone, Debug)]
pub struct AttachmentPlan {
    pub slot: Slot,
    pub name: String,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub load: vk::AttachmentLoadOp,
    pub store: vk::AttachmentStoreOp,
    pub stencil_load: vk::AttachmentLoadOp,
    pub stencil_store: vk::AttachmentStoreOp,
    pub final_layout: vk::ImageLayout,
}

impl AttachmentPlan {
    /// Transient: never leaves the render pass (lazily-allocated memory where available).
    pub fn transient(&self) -> bool {
        self.usage.contains(vk::ImageUsageFlags::TRANSIENT_ATTACHMENT)
    }
}

#[derive(Clone, Debug)]
pub struct SubpassPlan {
    pub name: &'static str,
    /// (attachment index, layout)
    pub colors: Vec<(u32, vk::ImageLayout)>,
    /// (attachment index, layout, aspect)
    pub inputs: Vec<(u32, vk::ImageLayout, vk::ImageAspectFlags)>,
    pub depth: Option<(u32, vk::ImageLayout)>,
}

#[derive(Clone, Debug)]
pub struct Plan {
    pub settings: PlanSettings,
    /// The post pass after the scene pass (FXAA): its output format and final layout.
    pub post: Option<(vk::Format, vk::ImageLayout)>,
    pub attachments: Vec<AttachmentPlan>,
    pub subpasses: Vec<SubpassPlan>,
    pub dependencies: Vec<vk::SubpassDependency2<'static>>,
}

pub const OUTPUT: u32 = 0;
pub const ACCUM: u32 = 1;
pub const DEPTH: u32 = 2;
pub const FIRST_GBUFFER: u32 = 3;

/// Subpass indices of the deferred plan.
pub mod deferred {
    pub const GEOMETRY: u32 = 0;
    pub const LIGHTING: u32 = 1;
    pub const RESOLVE: u32 = 2;
}
/// Subpass indices of the forward plan.
pub mod forward {
    pub const SHADE: u32 = 0;
    pub const RESOLVE: u32 = 1;
}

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

/// Dependencies of a chain of `n` subpasses, each reading (as input attachments, depth or
/// stencil) what the one before wrote, the last one writing the output:
/// * EXTERNAL → 0: the previous frame's attachment writes, input reads and readback copies
///   (write-after-write and write-after-read on the reused attachments);
/// * EXTERNAL → last: the output, first used there (a swapchain image after its acquire
///   semaphore, which waits at COLOR_ATTACHMENT_OUTPUT);
/// * i → i+1: colour and depth/stencil writes (tests included) before input-attachment reads,
///   depth tests and stencil writes of the next subpass, by region;
/// * every subpass → EXTERNAL: its writes before the readback copies of captured targets.
fn chain_dependencies(n: u32) -> Vec<vk::SubpassDependency2<'static>> {
    use vk::AccessFlags as A;
    let ext = vk::SUBPASS_EXTERNAL;
    let last = n - 1;
    let all_writes = A::COLOR_ATTACHMENT_WRITE | A::DEPTH_STENCIL_ATTACHMENT_WRITE;
    let all_att = all_writes | A::COLOR_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_READ | A::INPUT_ATTACHMENT_READ;
    let transfer = vk::PipelineStageFlags::TRANSFER;
    let mut deps = vec![
        dep(ext, 0, COLOR_OUT | TESTS | FRAG | transfer, all_writes, COLOR_OUT | TESTS | FRAG, all_att),
        dep(ext, last, COLOR_OUT, A::empty(), COLOR_OUT, A::COLOR_ATTACHMENT_WRITE),
    ];
    for i in 0..last {
        deps.push(dep(i, i + 1, COLOR_OUT | TESTS, all_writes, FRAG | TESTS | COLOR_OUT, all_att));
    }
    for i in 0..n {
        // Readback copies, or a post pass that samples the output.
        let (dst, access) = (transfer | FRAG, A::TRANSFER_READ | A::SHADER_READ);
        deps.push(dep(i, ext, COLOR_OUT | TESTS, all_writes, dst, access));
    }
    deps
}

/// The post render pass: one full-screen subpass writing the output (FXAA).
pub fn create_post_render_pass(
    device: &Arc<Device>,
    format: vk::Format,
    final_layout: vk::ImageLayout,
) -> gpu::Result<RenderPass> {
    use vk::AccessFlags as A;
    let attachments = [vk::AttachmentDescription2::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::DONT_CARE)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(final_layout)];
    let color = [vk::AttachmentReference2::default()
        .attachment(0)
        .layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .aspect_mask(vk::ImageAspectFlags::COLOR)];
    let subpasses = [vk::SubpassDescription2::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color)];
    let ext = vk::SUBPASS_EXTERNAL;
    let transfer = vk::PipelineStageFlags::TRANSFER;
    let deps = [
        // The previous frame's readback of the output, and this frame's acquire semaphore.
        dep(ext, 0, COLOR_OUT | transfer, A::empty(), COLOR_OUT, A::COLOR_ATTACHMENT_WRITE),
        dep(0, ext, COLOR_OUT, A::COLOR_ATTACHMENT_WRITE, transfer, A::TRANSFER_READ),
    ];
    let info = vk::RenderPassCreateInfo2::default().attachments(&attachments).subpasses(&subpasses).dependencies(&deps);
    RenderPass::new(device, &info, "post render pass (FXAA)")
}

impl Plan {
    pub fn new(s: &PlanSettings) -> Plan {
        use vk::ImageLayout as L;
        let capture_usage =
            if s.capture { vk::ImageUsageFlags::TRANSFER_SRC } else { vk::ImageUsageFlags::TRANSIENT_ATTACHMENT };
        let keep = if s.capture { vk::AttachmentStoreOp::STORE } else { vk::AttachmentStoreOp::DONT_CARE };
        let kept_layout = |l: L| {
            if s.capture {
                L::TRANSFER_SRC_OPTIMAL
            } else {
                l
            }
        };
        let mut attachments = vec![
            // With FXAA the scene pass ends in a stored LDR image that the post pass samples.
            AttachmentPlan {
                slot: Slot::Output,
                name: if s.fxaa { "ldr".into() } else { "output".into() },
                format: if s.fxaa { vk::Format::R8G8B8A8_SRGB } else { s.output_format },
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT
                    | if s.fxaa { vk::ImageUsageFlags::SAMPLED } else { vk::ImageUsageFlags::TRANSFER_SRC },
                load: vk::AttachmentLoadOp::DONT_CARE,
                store: vk::AttachmentStoreOp::STORE,
                stencil_load: vk::AttachmentLoadOp::DONT_CARE,
                stencil_store: vk::AttachmentStoreOp::DONT_CARE,
                final_layout: if s.fxaa { L::SHADER_READ_ONLY_OPTIMAL } else { s.output_final_layout },
            },
            AttachmentPlan {
                slot: Slot::Accum,
                name: "accum".into(),
                format: s.accum_format,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::INPUT_ATTACHMENT | capture_usage,
                load: vk::AttachmentLoadOp::CLEAR,
                store: keep,
                stencil_load: vk::AttachmentLoadOp::DONT_CARE,
                stencil_store: vk::AttachmentStoreOp::DONT_CARE,
                final_layout: kept_layout(L::SHADER_READ_ONLY_OPTIMAL),
            },
            AttachmentPlan {
                slot: Slot::Depth,
                name: "depth".into(),
                format: s.depth_format,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::INPUT_ATTACHMENT
                    | capture_usage,
                load: vk::AttachmentLoadOp::CLEAR,
                store: keep,
                stencil_load: vk::AttachmentLoadOp::CLEAR,
                stencil_store: vk::AttachmentStoreOp::DONT_CARE,
                final_layout: kept_layout(L::DEPTH_STENCIL_READ_ONLY_OPTIMAL),
            },
        ];
        let ds_read = L::DEPTH_READ_ONLY_STENCIL_ATTACHMENT_OPTIMAL;
        let mut subpasses = match s.renderer {
            RendererKind::Deferred => {
                let targets = &s.gbuffer_targets;
                for (i, t) in targets.iter().enumerate() {
                    attachments.push(AttachmentPlan {
                        slot: Slot::GBuffer(i),
                        name: format!("gbuffer.{}", t.name),
                        format: t.format,
                        usage: vk::ImageUsageFlags::COLOR_ATTACHMENT
                            | vk::ImageUsageFlags::INPUT_ATTACHMENT
                            | capture_usage,
                        load: vk::AttachmentLoadOp::DONT_CARE,
                        store: keep,
                        stencil_load: vk::AttachmentLoadOp::DONT_CARE,
                        stencil_store: vk::AttachmentStoreOp::DONT_CARE,
                        final_layout: kept_layout(L::SHADER_READ_ONLY_OPTIMAL),
                    });
                }
                let gb: Vec<u32> = (0..targets.len() as u32).map(|i| FIRST_GBUFFER + i).collect();
                let mut lighting_inputs: Vec<_> =
                    gb.iter().map(|&a| (a, L::SHADER_READ_ONLY_OPTIMAL, vk::ImageAspectFlags::COLOR)).collect();
                lighting_inputs.push((DEPTH, ds_read, vk::ImageAspectFlags::DEPTH));
                vec![
                    SubpassPlan {
                        name: "geometry",
                        colors: gb.iter().map(|&a| (a, L::COLOR_ATTACHMENT_OPTIMAL)).collect(),
                        inputs: vec![],
                        depth: Some((DEPTH, L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)),
                    },
                    SubpassPlan {
                        name: "lighting",
                        colors: vec![(ACCUM, L::COLOR_ATTACHMENT_OPTIMAL)],
                        inputs: lighting_inputs,
                        depth: Some((DEPTH, ds_read)),
                    },
                ]
                .into_iter()
                .chain(s.translucency.then(|| SubpassPlan {
                    name: "forward",
                    colors: vec![(ACCUM, L::COLOR_ATTACHMENT_OPTIMAL)],
                    inputs: vec![],
                    depth: Some((DEPTH, ds_read)),
                }))
                .collect()
            }
            RendererKind::Forward => vec![SubpassPlan {
                name: "forward",
                colors: vec![(ACCUM, L::COLOR_ATTACHMENT_OPTIMAL)],
                inputs: vec![],
                depth: Some((DEPTH, L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)),
            }],
        };
        subpasses.push(SubpassPlan {
            name: "resolve",
            colors: vec![(OUTPUT, L::COLOR_ATTACHMENT_OPTIMAL)],
            inputs: vec![(ACCUM, L::SHADER_READ_ONLY_OPTIMAL, vk::ImageAspectFlags::COLOR)],
            depth: None,
        });
        let dependencies = chain_dependencies(subpasses.len() as u32);
        let post = s.fxaa.then_some((s.output_format, s.output_final_layout));
        Plan { settings: s.clone(), post, attachments, subpasses, dependencies }
    }

    pub fn subpass_index(&self, name: &str) -> Option<u32> {
        self.subpasses.iter().position(|s| s.name == name).map(|i| i as u32)
    }

    /// Builds the `VkRenderPass` with `vkCreateRenderPass2`.
    pub fn create_render_pass(&self, device: &Arc<Device>) -> gpu::Result<RenderPass> {
        let attachments: Vec<_> = self
            .attachments
            .iter()
            .map(|a| {
                vk::AttachmentDescription2::default()
                    .format(a.format)
                    .samples(vk::SampleCountFlags::TYPE_1)
                    .load_op(a.load)
                    .store_op(a.store)
                    .stencil_load_op(a.stencil_load)
                    .stencil_store_op(a.stencil_store)
                    .initial_layout(vk::ImageLayout::UNDEFINED)
                    .final_layout(a.final_layout)
            })
            .collect();
        let refs: Vec<(
            Vec<vk::AttachmentReference2>,
            Vec<vk::AttachmentReference2>,
            Option<vk::AttachmentReference2>,
        )> = self
            .subpasses
            .iter()
            .map(|s| {
                let colors = s
                    .colors
                    .iter()
                    .map(|&(a, l)| {
                        vk::AttachmentReference2::default()
                            .attachment(a)
                            .layout(l)
                            .aspect_mask(vk::ImageAspectFlags::COLOR)
                    })
                    .collect();
                let inputs = s
                    .inputs
                    .iter()
                    .map(|&(a, l, asp)| vk::AttachmentReference2::default().attachment(a).layout(l).aspect_mask(asp))
                    .collect();
                let depth = s.depth.map(|(a, l)| {
                    vk::AttachmentReference2::default()
                        .attachment(a)
                        .layout(l)
                        .aspect_mask(vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL)
                });
                (colors, inputs, depth)
            })
            .collect();
        let subpasses: Vec<_> = refs
            .iter()
            .map(|(colors, inputs, depth)| {
                let mut d = vk::SubpassDescription2::default()
                    .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
                    .color_attachments(colors)
                    .input_attachments(inputs);
                if let Some(depth) = depth {
                    d = d.depth_stencil_attachment(depth);
                }
                d
            })
            .collect();
        let info = vk::RenderPassCreateInfo2::default()
            .attachments(&attachments)
            .subpasses(&subpasses)
            .dependencies(&self.dependencies);
        let name = match self.settings.renderer {
            RendererKind::Deferred => {
                format!("deferred render pass ({})", self.settings.gbuffer.name())
            }
            RendererKind::Forward => "forward render pass".to_string(),
        };
        RenderPass::new(device, &info, &name)
    }
}
