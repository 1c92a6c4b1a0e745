//! The renderer: owns the render pass, pipelines, scene buffers and per-frame data,
//! records a frame of the deferred or forward plan, and reads frames back.

use super::frame::{frame_uniforms, pack_light, GpuLight};
use super::materials::Materials;
use super::pipelines::{build_pipelines, DeferredPipelines, LightPipelines, Pipelines};
use super::plan::{self, Plan, PlanSettings, PostKind, RendererKind};
use super::post::{build_sets, build_stages, PostSamplers, PostSets, PostStage};
use super::readback::{Capture, RenderedFrame};
use super::targets::Targets;
use super::{DebugView, LightVolumes, Settings};
use crate::scene::{LightKind, Scene, Vertex, VolumeMesh};
use crate::vk::{
    self as gpu, Buffer, CommandContext, DescriptorPool, DescriptorSetLayout, Device, Framebuffer, Pipeline,
    PipelineLayout, QueryPool, RenderPass,
};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Per-draw push constants; mirrors `shaders/common/draw.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawPush {
    model: [[f32; 4]; 4],
    albedo: [f32; 4],
    specular: [f32; 4],
    params: [f32; 4],
}

/// Push constants of the resolve subpass; mirrors `shaders/post/tonemap.frag`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct ResolvePush {
    exposure: f32,
    op: u32,
    meter_stride: u32,
    _pad: u32,
}

#[derive(Clone)]
struct Draw {
    /// Index into `Materials::sets`; draws are sorted by it, then by mesh.
    material: usize,
    /// World-space centre of the mesh bounds (translucent draws are sorted by distance).
    centre: glam::Vec3,
    /// World-space radius of a sphere around the bounds (translucent draws' light lists).
    radius: f32,
    first_index: u32,
    index_count: u32,
    vertex_offset: i32,
    push: DrawPush,
}

#[derive(Clone, Copy, Debug, Default)]
struct Range {
    first_index: u32,
    index_count: u32,
    vertex_offset: i32,
}

/// Where [`Renderer::new`] spent its time, in milliseconds.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BuildTimings {
    /// Texture upload and mipmap generation (decoding happens while loading the scene).
    pub textures_ms: f64,
    /// Shader modules and graphics pipelines.
    pub pipelines_ms: f64,
    /// Vertex and index buffers.
    pub buffers_ms: f64,
}

/// GPU time and counters of one frame (`--stats`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct FrameStats {
    /// (pass or subpass name, GPU milliseconds)
    pub gpu_ms: Vec<(String, f64)>,
    pub gpu_total_ms: f64,
    /// Fragment-shader invocations per pass: geometry, ambient+directional, point/spot lights, extra directional lights (forward: the one pass).
    pub fragment_invocations: Vec<(String, u64)>,
    /// Samples that passed the depth test while marking light volumes (stencil method; occlusion queries).
    pub mark_samples_passed: u64,
    /// Fragments that passed every test in the point/spot shading draws (occlusion queries):
    /// the pixels actually shaded, summed over lights.
    pub shaded_fragments: u64,
    /// Shaded fragments per point/spot light, in the GPU order (points, then spots); stencil method only.
    pub shaded_per_light: Vec<u64>,
    /// Fragments that passed the depth test in the geometry subpass (or the forward pass).
    pub geometry_samples: u64,
    /// Pixels covered by geometry (the ambient pass's depth test against the far clear).
    pub geometry_pixels: u64,
    /// Fragments that passed the depth test in the deferred FORWARD subpass (light bulbs and
    /// translucent surfaces).
    pub forward_samples: u64,
    /// Directional lights beyond the first (each shades every geometry pixel).
    pub extra_directional: u32,
    pub lights: usize,
}

/// Where frames go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Output {
    /// An image the renderer owns, read back after each frame.
    Offscreen,
    /// Swapchain images of this format, left in PRESENT_SRC_KHR.
    Swapchain { format: vk::Format },
}

/// Per-frame-in-flight data the CPU writes while the GPU may read another slot's.
struct FrameSlot {
    ubo: Buffer,
    lights: Buffer,
    /// Indices into `lights` per translucent draw, concatenated (`Renderer::light_lists`).
    light_lists: Buffer,
    list_capacity: usize,
    /// Auto-exposure meter: (log2 luminance sum in 1/64 stops, samples).
    meter: Buffer,
    capacity: usize,
    set: vk::DescriptorSet,
}

struct Sized {
    /// Per plan pass: one framebuffer, or one per swapchain view for the pass writing the output.
    framebuffers: Vec<Vec<Framebuffer>>,
    post_sets: Option<PostSets>,
    _pool: DescriptorPool,
    inputs_set: vk::DescriptorSet,
    resolve_set: vk::DescriptorSet,
    readback: Option<Buffer>,
    captures: Vec<(u32, Buffer)>,
    targets: Targets,
}

struct Queries {
    timestamps: QueryPool,
    /// Pipeline statistics and per-light occlusion queries (`Settings::counters`).
    fragments: Option<QueryPool>,
    occlusion: Option<QueryPool>,
    /// Occlusion queries of the geometry (or forward) subpass and of the ambient pass.
    passes: Option<QueryPool>,
}

/// Resolve ops beyond the tonemaps; mirror `shaders/common/tonemap.glsl`.
const DISPLAY_RAW: u32 = 10;
const DISPLAY_HEAT: u32 = 11;
const DISPLAY_BLOOM: u32 = 12;
const FRAG_QUERIES: u32 = 4;

/// Order of lights in the GPU array: points, spots, then extra directional lights.
#[derive(Clone, Copy, Debug, Default)]
struct LightCounts {
    points: u32,
    spots: u32,
    directional: u32,
}

pub struct Renderer {
    sized: Option<Sized>,
    /// One set of queries per frame slot (empty without stats/counters).
    queries: Vec<Queries>,
    /// The frame slot being recorded (selects the queries).
    recording: std::cell::Cell<usize>,
    ctx: CommandContext,
    pipelines: Pipelines,
    slots: Vec<FrameSlot>,
    _static_pool: DescriptorPool,
    counts: LightCounts,
    output: Output,
    vertices: Buffer,
    indices: Buffer,
    /// Opaque and alpha-tested draws (deferred), state-sorted.
    draws: Vec<Draw>,
    /// Pipelines of the full-screen post subpasses (SSAO, bloom, tonemap, FXAA).
    post_stages: Vec<PostStage>,
    post_samplers: PostSamplers,
    /// The exposure of the next frame with auto exposure (metered, adapted).
    auto_exposure: Option<f32>,
    /// Translucent draws, drawn back to front after lighting.
    translucent: Vec<Draw>,
    /// (first, count) of each translucent draw's light list in the frame slot's buffer,
    /// written with the frame data just before the frame is recorded.
    light_lists: Vec<(u32, u32)>,
    materials: Materials,
    build_timings: BuildTimings,
    volume_vertices: Buffer,
    volume_indices: Buffer,
    sphere: Range,
    cone: Range,
    scene_layout: PipelineLayout,
    lighting_layout: PipelineLayout,
    resolve_layout: PipelineLayout,
    _frame_set_layout: DescriptorSetLayout,
    inputs_set_layout: DescriptorSetLayout,
    resolve_set_layout: DescriptorSetLayout,
    /// One per plan pass.
    render_passes: Vec<RenderPass>,
    plan: Plan,
    settings: Settings,
    scene: Scene,
    device: Arc<Device>,
}

const LIGHT_HEADER: usize = 16;
/// Radius of the light bulbs in world units.
const BULB_RADIUS: f32 = 0.08;

fn stage_all() -> vk::ShaderStageFlags {
    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT
}

impl Renderer {
    /// An offscreen renderer (one frame in flight, read back with [`Renderer::render`]).
    pub fn new(device: &Arc<Device>, settings: &Settings, scene: &Scene) -> gpu::Result<Renderer> {
        Renderer::with_output(device, settings, scene, Output::Offscreen, 1)
    }

    /// A renderer for `output` with `frames_in_flight` sets of per-frame buffers.
    pub fn with_output(
        device: &Arc<Device>,
        settings: &Settings,
        scene: &Scene,
        output: Output,
        frames_in_flight: usize,
    ) -> gpu::Result<Renderer> {
        let (output_format, output_final_layout) = match output {
            Output::Offscreen => (vk::Format::R8G8B8A8_SRGB, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            Output::Swapchain { format } => (format, vk::ImageLayout::PRESENT_SRC_KHR),
        };
        let gbuffer_targets =
            super::gbuffer::layout(settings.gbuffer, &settings.gbuffer_formats).map_err(gpu::Error::Unsupported)?;
        let plan = Plan::new(&PlanSettings {
            renderer: settings.renderer,
            gbuffer: settings.gbuffer,
            gbuffer_targets: gbuffer_targets.clone(),
            fxaa: settings.aa == super::Antialias::Fxaa,
            forward_subpass: settings.bulbs || scene.objects.iter().any(|o| o.material.opacity < 1.0),
            ssao: settings.ssao.enabled,
            bloom_levels: if settings.bloom.enabled { settings.bloom.levels.clamp(1, 8) } else { 0 },
            output_format,
            output_final_layout,
            depth_format: device.depth_format,
            accum_format: vk::Format::R16G16B16A16_SFLOAT,
            capture: settings.capture,
        });
        let targets = gbuffer_targets.len() as u32;
        if let Some(why) = settings.debug_view.requirement(settings) {
            return Err(gpu::Error::Unsupported(why.into()));
        }
        // Every attachment a post pass samples must be sampleable in its format.
        for (i, a) in plan.attachments.iter().enumerate() {
            let sampled = plan.subpasses.iter().any(|s| s.samples.contains(&(i as u32)));
            if sampled && !device.format_features(a.format).contains(vk::FormatFeatureFlags::SAMPLED_IMAGE) {
                return Err(gpu::Error::Unsupported(format!(
                    "{} ({}) is sampled by a post pass, but {} cannot sample that format; turn SSAO, bloom or FXAA off",
                    a.name,
                    super::gbuffer::format_name(a.format),
                    device.info.name
                )));
            }
        }
        if settings.auto_exposure && !device.caps.fragment_stores {
            return Err(gpu::Error::Unsupported(format!(
                "auto exposure meters in the fragment shader; {} lacks fragmentStoresAndAtomics",
                device.info.name
            )));
        }
        if settings.renderer == RendererKind::Deferred {
            if targets + 1 > device.caps.max_color_attachments.min(device.caps.max_input_attachments) {
                return Err(gpu::Error::Unsupported(format!(
                    "G-buffer preset {} needs {} colour and {} input attachments; {} allows {} and {}",
                    settings.gbuffer.name(),
                    targets,
                    targets + 1,
                    device.info.name,
                    device.caps.max_color_attachments,
                    device.caps.max_input_attachments
                )));
            }
            for t in &gbuffer_targets {
                let need = vk::FormatFeatureFlags::COLOR_ATTACHMENT;
                if !device.format_features(t.format).contains(need) {
                    return Err(gpu::Error::Unsupported(format!(
                        "G-buffer target {} format {} is not a colour attachment format on {}",
                        t.name,
                        super::gbuffer::format_name(t.format),
                        device.info.name
                    )));
                }
            }
        }
        let render_passes =
            (0..plan.passes.len()).map(|i| plan.create_render_pass(device, i)).collect::<gpu::Result<Vec<_>>>()?;

        // Descriptor set layouts: each holds exactly the bindings its passes use.
        let frame_set_layout = DescriptorSetLayout::new(
            device,
            &[
                vk::DescriptorSetLayoutBinding::default()
                    .binding(0)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(stage_all()),
                vk::DescriptorSetLayoutBinding::default()
                    .binding(1)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(stage_all()),
                vk::DescriptorSetLayoutBinding::default()
                    .binding(2)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT),
                vk::DescriptorSetLayoutBinding::default()
                    .binding(3)
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            ],
            "frame set layout",
        )?;
        // The G-buffer targets and depth as input attachments, then the AO texture.
        let input_bindings: Vec<_> = (0..=targets + 1)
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
        let inputs_set_layout = DescriptorSetLayout::new(device, &input_bindings, "G-buffer inputs set layout")?;
        let resolve_set_layout = DescriptorSetLayout::new(
            device,
            &[vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::INPUT_ATTACHMENT)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)],
            "resolve set layout",
        )?;
        let draw_push =
            [vk::PushConstantRange::default().stage_flags(stage_all()).size(std::mem::size_of::<DrawPush>() as u32)];
        let t0 = std::time::Instant::now();
        let materials = Materials::new(device, scene)?;
        let textures_ms = t0.elapsed().as_secs_f64() * 1e3;
        let scene_layout = PipelineLayout::new(
            device,
            &[frame_set_layout.raw, materials.layout.raw],
            &draw_push,
            "scene pipeline layout",
        )?;
        let view_push = [vk::PushConstantRange::default().stage_flags(vk::ShaderStageFlags::FRAGMENT).size(4)];
        let lighting_layout = PipelineLayout::new(
            device,
            &[frame_set_layout.raw, inputs_set_layout.raw],
            &view_push,
            "lighting pipeline layout",
        )?;
        let resolve_push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            .size(std::mem::size_of::<ResolvePush>() as u32)];
        let resolve_layout = PipelineLayout::new(
            device,
            &[frame_set_layout.raw, resolve_set_layout.raw],
            &resolve_push,
            "resolve pipeline layout",
        )?;

        let t0 = std::time::Instant::now();
        let raw_passes: Vec<vk::RenderPass> = render_passes.iter().map(|r| r.raw).collect();
        let pipelines =
            build_pipelines(device, &plan, settings, &raw_passes, &scene_layout, &lighting_layout, &resolve_layout)?;
        let post_stages = build_stages(device, &plan, &raw_passes, frame_set_layout.raw)?;
        let post_samplers = super::post::samplers(device)?;

        // Scene geometry in one vertex and one index buffer.
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut ranges = Vec::new();
        for m in &scene.meshes {
            ranges.push(Range {
                first_index: indices.len() as u32,
                index_count: m.indices.len() as u32,
                vertex_offset: vertices.len() as i32,
            });
            vertices.extend_from_slice(&m.vertices);
            indices.extend_from_slice(&m.indices);
        }
        if vertices.is_empty() {
            vertices.push(Vertex::default());
            indices.extend_from_slice(&[0, 0, 0]);
        }
        let (mut draws, mut translucent): (Vec<Draw>, Vec<Draw>) = scene
            .objects
            .iter()
            .filter(|o| o.mesh < ranges.len() && ranges[o.mesh].index_count > 0)
            .map(|o| {
                let r = ranges[o.mesh];
                let m = &o.material;
                // Which maps to sample; mirrors MAP_* in shaders/common/material.glsl.
                let maps = [m.alpha_map, m.albedo_map, m.specular_map, m.normal_map]
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| t.is_some())
                    .fold(0u32, |bits, (i, _)| bits | (1 << i));
                let (lo, hi) = scene.meshes[o.mesh].bounds();
                Draw {
                    material: materials.index_of(&o.material),
                    centre: o.transform.transform_point3((lo + hi) * 0.5),
                    radius: {
                        // The Frobenius norm of the linear part bounds how far it stretches.
                        let m = glam::Mat3::from_mat4(o.transform);
                        let stretch =
                            (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt();
                        (hi - lo).length() * 0.5 * stretch
                    },
                    first_index: r.first_index,
                    index_count: r.index_count,
                    vertex_offset: r.vertex_offset,
                    push: DrawPush {
                        model: o.transform.to_cols_array_2d(),
                        albedo: o.material.albedo.extend(maps as f32).into(),
                        specular: o.material.specular.extend(o.material.shininess).into(),
                        params: [o.material.opacity.clamp(0.0, 1.0), 0.0, 0.0, 0.0],
                    },
                }
            })
            .partition(|d| d.push.params[0] >= 1.0);
        // State-sorted submission: one pipeline per pass, then material, then mesh.
        draws.sort_by_key(|d| (d.material, d.first_index));
        translucent.sort_by_key(|d| (d.material, d.first_index));
        let pipelines_ms = t0.elapsed().as_secs_f64() * 1e3;
        let t0 = std::time::Instant::now();
        let vbuf = Buffer::with_data(
            device,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&vertices),
            "scene vertices",
        )?;
        let ibuf = Buffer::with_data(
            device,
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&indices),
            "scene indices",
        )?;

        // Light volumes: icosphere then cone, one buffer pair.
        let sphere_mesh = VolumeMesh::enclosing_icosphere(2);
        let cone_mesh = VolumeMesh::enclosing_cone(32);
        let sphere = Range { first_index: 0, index_count: sphere_mesh.indices.len() as u32, vertex_offset: 0 };
        let cone = Range {
            first_index: sphere.index_count,
            index_count: cone_mesh.indices.len() as u32,
            vertex_offset: sphere_mesh.positions.len() as i32,
        };
        let vol_pos: Vec<[f32; 3]> = sphere_mesh.positions.iter().chain(&cone_mesh.positions).copied().collect();
        let vol_idx: Vec<u32> = sphere_mesh.indices.iter().chain(&cone_mesh.indices).copied().collect();
        let volume_vertices = Buffer::with_data(
            device,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&vol_pos),
            "light volume vertices",
        )?;
        let volume_indices = Buffer::with_data(
            device,
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&vol_idx),
            "light volume indices",
        )?;

        let buffers_ms = t0.elapsed().as_secs_f64() * 1e3;
        let n_slots = frames_in_flight.max(1) as u32;
        let static_pool = DescriptorPool::new(
            device,
            n_slots,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: n_slots },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 3 * n_slots },
            ],
            "frame descriptor pool",
        )?;
        let mut slots = Vec::new();
        for i in 0..n_slots {
            let ubo = Buffer::new(
                device,
                std::mem::size_of::<super::frame::FrameUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
                &format!("frame uniforms {i}"),
            )?;
            let capacity = scene.lights.len().max(16);
            let lights = lights_buffer(device, capacity, i)?;
            let meter = Buffer::new(
                device,
                8,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuToCpu,
                &format!("exposure meter {i}"),
            )?;
            let list_capacity = 64;
            let light_lists = list_buffer(device, list_capacity, i)?;
            let set = static_pool.allocate(&[frame_set_layout.raw])?[0];
            let slot = FrameSlot { ubo, lights, light_lists, list_capacity, meter, capacity, set };
            write_frame_set(device, &slot);
            slots.push(slot);
        }
        let ctx = CommandContext::new(device, "frame")?;
        let make_queries = || -> gpu::Result<Queries> {
            let fragments = if device.caps.pipeline_statistics && settings.counters {
                Some(QueryPool::new(
                    device,
                    vk::QueryType::PIPELINE_STATISTICS,
                    FRAG_QUERIES,
                    vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS,
                    "fragment invocations",
                )?)
            } else {
                None
            };
            Ok(Queries {
                timestamps: QueryPool::new(
                    device,
                    vk::QueryType::TIMESTAMP,
                    plan.subpasses.len() as u32 + 1,
                    vk::QueryPipelineStatisticFlags::empty(),
                    "pass timestamps",
                )?,
                fragments,
                occlusion: if settings.counters { Some(occlusion_pool(device, scene.lights.len())?) } else { None },
                passes: if settings.counters {
                    Some(QueryPool::new(
                        device,
                        vk::QueryType::OCCLUSION,
                        3,
                        vk::QueryPipelineStatisticFlags::empty(),
                        "pass occlusion queries",
                    )?)
                } else {
                    None
                },
            })
        };
        let queries = if settings.stats || settings.counters {
            (0..n_slots).map(|_| make_queries()).collect::<gpu::Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        Ok(Renderer {
            sized: None,
            queries,
            recording: std::cell::Cell::new(0),
            ctx,
            pipelines,
            slots,
            _static_pool: static_pool,
            counts: LightCounts::default(),
            output,
            vertices: vbuf,
            indices: ibuf,
            draws,
            post_stages,
            post_samplers,
            auto_exposure: None,
            translucent,
            light_lists: Vec::new(),
            materials,
            build_timings: BuildTimings { textures_ms, pipelines_ms, buffers_ms },
            volume_vertices,
            volume_indices,
            sphere,
            cone,
            scene_layout,
            lighting_layout,
            resolve_layout,
            _frame_set_layout: frame_set_layout,
            inputs_set_layout,
            resolve_set_layout,
            render_passes,
            plan,
            settings: settings.clone(),
            scene: scene.clone(),
            device: device.clone(),
        })
    }

    pub fn build_timings(&self) -> BuildTimings {
        self.build_timings
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Changes what the next frames show (no pipelines are rebuilt).
    pub fn set_debug_view(&mut self, view: DebugView) {
        self.settings.debug_view = view;
    }

    /// Changes the tonemapping operator of the next frames (a push constant).
    pub fn set_tonemap(&mut self, tonemap: super::Tonemap) {
        self.settings.tonemap = tonemap;
    }

    /// Changes the exposure (with auto exposure: the compensation factor) of the next frames.
    pub fn set_exposure(&mut self, exposure: f32) {
        self.settings.exposure = exposure;
    }

    /// Changes the light-volume method of the next frames (every method's pipelines exist).
    pub fn set_light_volumes(&mut self, method: LightVolumes) {
        self.settings.light_volumes = method;
    }
    pub fn plan(&self) -> &Plan {
        &self.plan
    }
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The scene's camera and lights may change between frames (meshes may not).
    pub fn scene_mut(&mut self) -> &mut Scene {
        &mut self.scene
    }
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// Creates (or re-creates) the size-dependent attachments and sets for an offscreen frame.
    fn ensure_size(&mut self, extent: vk::Extent2D) -> gpu::Result<()> {
        if self.sized.as_ref().is_some_and(|s| s.targets.extent == extent) {
            return Ok(());
        }
        self.build_sized(extent, &[])
    }

    /// Rebuilds the size-dependent resources for swapchain images `views` of size `extent`.
    /// The caller makes sure the GPU no longer uses the old ones (it waits for idle).
    pub fn attach_swapchain(&mut self, extent: vk::Extent2D, views: &[vk::ImageView]) -> gpu::Result<()> {
        self.device.wait_idle()?;
        self.build_sized(extent, views)
    }

    fn build_sized(&mut self, extent: vk::Extent2D, views: &[vk::ImageView]) -> gpu::Result<()> {
        self.sized = None;
        let device = &self.device;
        let offscreen = self.output == Output::Offscreen;
        let plan = &self.plan;
        let targets = Targets::new(device, plan, extent, offscreen)?;
        let mut framebuffers = Vec::with_capacity(plan.passes.len());
        for (i, pass) in plan.passes.iter().enumerate() {
            let rp = self.render_passes[i].raw;
            let writes_output = pass.local(plan::OUTPUT).is_some();
            framebuffers.push(if offscreen || !writes_output {
                vec![targets.framebuffer(device, plan, i, rp, vk::ImageView::null())?]
            } else {
                views.iter().map(|&v| targets.framebuffer(device, plan, i, rp, v)).collect::<gpu::Result<Vec<_>>>()?
            });
        }
        let n_inputs = plan.settings.gbuffer_targets.len() as u32 + 1;
        let pool = DescriptorPool::new(
            device,
            2,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::INPUT_ATTACHMENT, descriptor_count: n_inputs + 1 },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 1 },
            ],
            "attachment descriptor pool",
        )?;
        let sets = pool.allocate(&[self.inputs_set_layout.raw, self.resolve_set_layout.raw])?;
        let (inputs_set, resolve_set) = (sets[0], sets[1]);
        // Every binding of every set that is bound is written (lavapipe requires it even for
        // unused bindings); the forward plan never binds the G-buffer inputs set.
        let deferred = self.settings.renderer == RendererKind::Deferred;
        let mut infos: Vec<[vk::DescriptorImageInfo; 1]> = Vec::new();
        for i in 0..n_inputs - 1 {
            if let Some(img) = targets.image(plan::FIRST_GBUFFER + i).filter(|_| deferred) {
                infos.push([vk::DescriptorImageInfo::default()
                    .image_view(img.view.raw)
                    .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)]);
            }
        }
        infos.push([vk::DescriptorImageInfo::default()
            .image_view(targets.depth_input.raw)
            .image_layout(vk::ImageLayout::DEPTH_READ_ONLY_STENCIL_ATTACHMENT_OPTIMAL)]);
        // The blurred AO, or a 1x1 white texture with SSAO off.
        let ao_info = [match plan.find(plan::Slot::Ao).and_then(|a| targets.image(a)) {
            Some(ao) => vk::DescriptorImageInfo::default()
                .sampler(self.post_samplers.nearest.raw)
                .image_view(ao.view.raw)
                .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            None => vk::DescriptorImageInfo::default()
                .sampler(self.post_samplers.nearest.raw)
                .image_view(self.materials.textures.white.view.raw)
                .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
        }];
        let accum_info = [vk::DescriptorImageInfo::default()
            .image_view(targets.image(plan::ACCUM).expect("owned").view.raw)
            .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)];
        let mut writes: Vec<_> = infos
            .iter()
            .enumerate()
            .filter(|_| deferred)
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(inputs_set)
                    .dst_binding(i as u32)
                    .descriptor_type(vk::DescriptorType::INPUT_ATTACHMENT)
                    .image_info(info)
            })
            .collect();
        if deferred {
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(inputs_set)
                    .dst_binding(n_inputs)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&ao_info),
            );
        }
        if plan.subpass_index("resolve").is_some() {
            // Bound only by the resolve subpass (with bloom a post stage tonemaps instead).
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(resolve_set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::INPUT_ATTACHMENT)
                    .image_info(&accum_info),
            );
        }
        // SAFETY: fresh sets, valid views.
        unsafe { device.raw().update_descriptor_sets(&writes, &[]) };
        let post_sets = build_sets(device, plan, &self.post_stages, &targets, &self.post_samplers)?;

        let readback = if offscreen {
            Some(Buffer::new(
                device,
                extent.width as u64 * extent.height as u64 * 4,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
                "output readback",
            )?)
        } else {
            None
        };
        let mut captures = Vec::new();
        if self.settings.capture && offscreen {
            for (i, a) in plan.attachments.iter().enumerate() {
                if a.slot != plan::Slot::Output && a.usage.contains(vk::ImageUsageFlags::TRANSFER_SRC) {
                    let e = a.extent(extent);
                    let bpp =
                        if a.slot == plan::Slot::Depth { 4 } else { super::gbuffer::format_bytes(a.format) as u64 };
                    let b = Buffer::new(
                        device,
                        e.width as u64 * e.height as u64 * bpp,
                        vk::BufferUsageFlags::TRANSFER_DST,
                        MemoryLocation::GpuToCpu,
                        &format!("{} readback", a.name),
                    )?;
                    captures.push((i as u32, b));
                }
            }
        }
        self.sized =
            Some(Sized { framebuffers, post_sets, _pool: pool, inputs_set, resolve_set, readback, captures, targets });
        Ok(())
    }

    /// Writes the frame uniforms and the light array of frame slot `slot`.
    fn update_frame_data(&mut self, slot: usize, extent: vk::Extent2D) -> gpu::Result<()> {
        let u = frame_uniforms(&self.scene, &self.scene.camera, extent.width, extent.height);
        self.slots[slot].ubo.write(0, &[u])?;
        let view = self.scene.camera.view();
        let first_dir = self.scene.lights.iter().position(|l| matches!(l.kind, LightKind::Directional { .. }));
        // (packed light, world-space bounding sphere; directional lights: none)
        let mut points = Vec::new();
        let mut spots = Vec::new();
        let mut dirs = Vec::new();
        for (i, l) in self.scene.lights.iter().enumerate() {
            match l.kind {
                LightKind::Point { position, .. } => points.push((pack_light(l, &view), Some((position, l.range())))),
                LightKind::Spot { position, .. } => spots.push((pack_light(l, &view), Some((position, l.range())))),
                LightKind::Directional { .. } if Some(i) != first_dir => dirs.push((pack_light(l, &view), None)),
                LightKind::Directional { .. } => {}
            }
        }
        self.counts =
            LightCounts { points: points.len() as u32, spots: spots.len() as u32, directional: dirs.len() as u32 };
        let (all, spheres): (Vec<GpuLight>, Vec<_>) = points.into_iter().chain(spots).chain(dirs).unzip();
        // Per translucent draw, the lights whose range reaches its bounding sphere (spot
        // lights by their range sphere; extra directional lights always).
        let mut lists: Vec<u32> = Vec::new();
        let mut ranges = Vec::with_capacity(self.translucent.len());
        for d in &self.translucent {
            let first = lists.len() as u32;
            lists.extend(spheres.iter().enumerate().filter_map(|(i, s)| match s {
                Some((p, range)) if p.distance(d.centre) > range + d.radius => None,
                _ => Some(i as u32),
            }));
            ranges.push((first, lists.len() as u32 - first));
        }
        self.light_lists = ranges;
        if lists.len() > self.slots[slot].list_capacity {
            self.device.wait_idle()?;
            let capacity = lists.len().next_power_of_two();
            let s = &mut self.slots[slot];
            s.light_lists = list_buffer(&self.device, capacity, slot as u32)?;
            s.list_capacity = capacity;
            write_frame_set(&self.device, s);
        }
        if !lists.is_empty() {
            self.slots[slot].light_lists.write(0, &lists)?;
        }
        if all.len() > self.slots[slot].capacity {
            self.device.wait_idle()?;
            let capacity = all.len().next_power_of_two();
            let s = &mut self.slots[slot];
            s.lights = lights_buffer(&self.device, capacity, slot as u32)?;
            s.capacity = capacity;
            write_frame_set(&self.device, s);
        }
        let needed = 2 * all.len().max(1) as u32;
        if self.queries.iter().any(|q| q.occlusion.as_ref().is_some_and(|o| o.count < needed)) {
            self.device.wait_idle()?;
            for q in &mut self.queries {
                q.occlusion = Some(occlusion_pool(&self.device, all.len())?);
            }
        }
        let lights = &mut self.slots[slot].lights;
        lights.write(0, &[all.len() as u32, 0, 0, 0])?;
        lights.write(LIGHT_HEADER, &all)?;
        self.slots[slot].meter.write(0, &[0u32, 0u32])?;
        Ok(())
    }

    /// Renders one frame offscreen at `width × height` and reads it back.
    pub fn render(&mut self, width: u32, height: u32) -> gpu::Result<RenderedFrame> {
        let max = self.device.caps.max_image_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(gpu::Error::Unsupported(format!(
                "image size {width}x{height} is outside 1..={max} (the device's maximum image dimension)"
            )));
        }
        if self.output != Output::Offscreen {
            return Err(gpu::Error::Unsupported("render() needs an offscreen renderer".into()));
        }
        let extent = vk::Extent2D { width, height };
        self.ensure_size(extent)?;
        if self.settings.auto_exposure && self.auto_exposure.is_none() {
            // A metering frame first: a single image has no previous frame to adapt from.
            self.update_frame_data(0, extent)?;
            let cmd = self.ctx.begin()?;
            self.record_frame(cmd, 0, 0);
            self.ctx.submit_and_wait()?;
            self.meter_exposure(0, None);
        }
        self.update_frame_data(0, extent)?;
        let cmd = self.ctx.begin()?;
        self.record_frame(cmd, 0, 0);
        let sized = self.sized.as_ref().expect("ensure_size");
        self.record_readback(cmd, sized);
        self.ctx.submit_and_wait()?;
        if self.settings.auto_exposure {
            self.meter_exposure(0, None);
        }

        let sized = self.sized.as_ref().expect("ensure_size");
        let bytes = sized
            .readback
            .as_ref()
            .and_then(|b| b.mapped())
            .ok_or_else(|| gpu::Error::Unsupported("readback memory is not host-visible".into()))?;
        let image = image::RgbaImage::from_raw(width, height, bytes[..(width * height * 4) as usize].to_vec())
            .ok_or_else(|| gpu::Error::Unsupported("readback size mismatch".into()))?;
        let mut captures = Vec::new();
        for (i, b) in &sized.captures {
            let a = &self.plan.attachments[*i as usize];
            let e = a.extent(extent);
            captures.push(Capture {
                name: a.name.clone(),
                format: a.format,
                width: e.width,
                height: e.height,
                bytes: b.mapped().map(|m| m.to_vec()).unwrap_or_default(),
            });
        }
        let stats = self.read_stats()?;
        Ok(RenderedFrame { image, captures, stats })
    }

    /// Prepares frame slot `slot` for a swapchain frame: writes its uniforms and lights.
    /// The caller has waited for the slot's previous frame.
    pub fn prepare_frame(&mut self, slot: usize) -> gpu::Result<()> {
        let extent = self
            .sized
            .as_ref()
            .map(|s| s.targets.extent)
            .ok_or_else(|| gpu::Error::Unsupported("attach_swapchain first".into()))?;
        self.update_frame_data(slot, extent)
    }

    /// The exposure frames use now: the metered (and adapted) one with auto exposure, times
    /// the exposure setting.
    pub fn exposure(&self) -> f32 {
        self.settings.exposure * self.auto_exposure.unwrap_or(1.0)
    }

    /// With auto exposure: reads frame slot `slot`'s meter (its frame has completed) and
    /// moves the exposure towards the metered one, over `dt` seconds (`None`: at once).
    pub fn meter_exposure(&mut self, slot: usize, dt: Option<f32>) {
        if !self.settings.auto_exposure {
            return;
        }
        let Some(m) = self.slots[slot].meter.mapped() else { return };
        let log_sum = i32::from_le_bytes([m[0], m[1], m[2], m[3]]);
        let samples = u32::from_le_bytes([m[4], m[5], m[6], m[7]]);
        if let Some(target) = super::exposure::from_meter(log_sum, samples) {
            self.auto_exposure = Some(match (self.auto_exposure, dt) {
                (Some(current), Some(dt)) => super::exposure::adapt(current, target, dt),
                _ => target,
            });
        }
    }

    /// Records one frame into `cmd` (recording): queries reset, the plan's render passes with
    /// frame slot `slot`'s data, into framebuffer `image` (0 offscreen, else the swapchain image).
    pub fn record_frame(&self, cmd: vk::CommandBuffer, slot: usize, image: usize) {
        self.recording.set(slot);
        if let Some(q) = self.q() {
            q.timestamps.cmd_reset(cmd);
            if let Some(o) = &q.occlusion {
                o.cmd_reset(cmd);
            }
            if let Some(o) = &q.passes {
                o.cmd_reset(cmd);
            }
            if let Some(f) = &q.fragments {
                f.cmd_reset(cmd);
            }
        }
        let sized = self.sized.as_ref().expect("attach_swapchain / ensure_size first");
        self.record(cmd, sized, image, self.slots[slot].set);
        if self.settings.auto_exposure {
            // The meter's atomics before the CPU reads it (after the slot's fence).
            let barrier = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ);
            // SAFETY: cmd is recording outside a render pass.
            unsafe {
                self.device.raw().cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::FRAGMENT_SHADER,
                    vk::PipelineStageFlags::HOST,
                    vk::DependencyFlags::empty(),
                    &[barrier],
                    &[],
                    &[],
                )
            };
        }
    }

    /// GPU times and counts of the last frame recorded with slot `slot`, which must have
    /// completed (the caller waited for its fence). `None` without stats.
    pub fn slot_stats(&self, slot: usize) -> gpu::Result<Option<FrameStats>> {
        self.recording.set(slot);
        self.read_stats()
    }

    /// The queries of the slot being recorded or read.
    fn q(&self) -> Option<&Queries> {
        self.queries.get(self.recording.get())
    }

    fn read_stats(&self) -> gpu::Result<Option<FrameStats>> {
        let Some(q) = self.q() else {
            return Ok(None);
        };
        // Subpass i runs between timestamps i and i + 1.
        let n = self.plan.subpasses.len();
        let ts = q.timestamps.results(n as u32 + 1)?;
        let period = self.device.caps.timestamp_period_ns as f64 * 1e-6;
        let mut stats = FrameStats::default();
        // Subpasses summed by group (the bloom chain is one entry).
        for (i, sp) in self.plan.subpasses.iter().enumerate() {
            let ms = ts[i + 1].saturating_sub(ts[i]) as f64 * period;
            match stats.gpu_ms.iter_mut().find(|(n, _)| n == sp.group) {
                Some((_, t)) => *t += ms,
                None => stats.gpu_ms.push((sp.group.to_string(), ms)),
            }
        }
        stats.gpu_total_ms = ts[n].saturating_sub(ts[0]) as f64 * period;
        if let Some(f) = &q.fragments {
            let used = if self.settings.renderer == RendererKind::Deferred { FRAG_QUERIES } else { 1 };
            let v = f.results(used)?;
            let names: &[&str] = match self.settings.renderer {
                RendererKind::Deferred => {
                    &["geometry", "ambient_directional", "point_spot_lights", "extra_directional"]
                }
                RendererKind::Forward => &["forward", "-", "-", "-"],
            };
            for (n, v) in names.iter().zip(v) {
                if *n != "-" {
                    stats.fragment_invocations.push((n.to_string(), v));
                }
            }
        }
        let volumes = self.counts.points + self.counts.spots;
        if let (Some(occlusion), true) = (&q.occlusion, self.settings.renderer == RendererKind::Deferred && volumes > 0)
        {
            if self.settings.light_volumes == LightVolumes::Stencil {
                let v = occlusion.results(2 * volumes)?;
                stats.mark_samples_passed = v.iter().step_by(2).sum();
                stats.shaded_per_light = v.iter().skip(1).step_by(2).copied().collect();
                stats.shaded_fragments = stats.shaded_per_light.iter().sum();
            } else {
                stats.shaded_fragments = occlusion.results(1)?[0];
            }
        }
        if let Some(p) = &q.passes {
            let deferred = self.settings.renderer == RendererKind::Deferred;
            let used = match (deferred, self.plan.subpass_index("forward").is_some()) {
                (true, true) => 3,
                (true, false) => 2,
                (false, _) => 1,
            };
            let v = p.results(used)?;
            stats.geometry_samples = v[0];
            stats.geometry_pixels = v.get(1).copied().unwrap_or(0);
            stats.forward_samples = v.get(2).copied().unwrap_or(0);
        }
        stats.extra_directional = self.counts.directional;
        stats.lights = self.scene.lights.len();
        Ok(Some(stats))
    }

    fn precise_flag(&self) -> vk::QueryControlFlags {
        if self.device.caps.occlusion_precise {
            vk::QueryControlFlags::PRECISE
        } else {
            vk::QueryControlFlags::empty()
        }
    }

    fn timestamp(&self, cmd: vk::CommandBuffer, index: u32) {
        if let Some(q) = self.q() {
            // SAFETY: cmd is recording; the query was reset in this command buffer.
            unsafe {
                self.device.raw().cmd_write_timestamp(
                    cmd,
                    vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                    q.timestamps.raw,
                    index,
                )
            };
        }
    }

    /// Occlusion query `index` of the pass queries only (2: the deferred FORWARD subpass).
    fn pass_query(&self, cmd: vk::CommandBuffer, index: u32, begin: bool) {
        if let Some(p) = self.q().and_then(|q| q.passes.as_ref()) {
            // SAFETY: cmd is recording; the query was reset in this command buffer, and begin
            // and end are recorded in the same subpass.
            unsafe {
                if begin {
                    self.device.raw().cmd_begin_query(cmd, p.raw, index, self.precise_flag())
                } else {
                    self.device.raw().cmd_end_query(cmd, p.raw, index)
                }
            };
        }
    }

    fn begin_fragments(&self, cmd: vk::CommandBuffer, index: u32) {
        if let Some(p) = self.q().and_then(|q| q.passes.as_ref()).filter(|_| index < 2) {
            // SAFETY: cmd is recording; the query was reset in this command buffer.
            unsafe { self.device.raw().cmd_begin_query(cmd, p.raw, index, self.precise_flag()) };
        }
        if let Some(f) = self.q().and_then(|q| q.fragments.as_ref()) {
            // SAFETY: cmd is recording; the query was reset in this command buffer.
            unsafe { self.device.raw().cmd_begin_query(cmd, f.raw, index, vk::QueryControlFlags::empty()) };
        }
    }

    fn end_fragments(&self, cmd: vk::CommandBuffer, index: u32) {
        if let Some(p) = self.q().and_then(|q| q.passes.as_ref()).filter(|_| index < 2) {
            // SAFETY: matches the begin in begin_fragments.
            unsafe { self.device.raw().cmd_end_query(cmd, p.raw, index) };
        }
        if let Some(f) = self.q().and_then(|q| q.fragments.as_ref()) {
            // SAFETY: matches begin_fragments in the same subpass.
            unsafe { self.device.raw().cmd_end_query(cmd, f.raw, index) };
        }
    }

    /// Records every render pass of the plan into `cmd` (which must be recording).
    fn record(&self, cmd: vk::CommandBuffer, sized: &Sized, image_index: usize, frame_set: vk::DescriptorSet) {
        let d = self.device.raw();
        let bg = match self.settings.debug_view {
            DebugView::Final | DebugView::LightVolumes | DebugView::Accumulation => self.scene.background,
            _ => glam::Vec3::ZERO,
        };
        let extent = sized.targets.extent;
        let _frame_label = self.device.label(cmd, "frame");
        self.timestamp(cmd, 0);
        for (pi, pass) in self.plan.passes.iter().enumerate() {
            let clears: Vec<vk::ClearValue> = pass
                .attachments
                .iter()
                .map(|a| match self.plan.attachments[a.attachment as usize].slot {
                    plan::Slot::Accum => {
                        vk::ClearValue { color: vk::ClearColorValue { float32: [bg.x, bg.y, bg.z, 1.0] } }
                    }
                    plan::Slot::Depth => {
                        vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } }
                    }
                    _ => vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } },
                })
                .collect();
            let pass_extent = pass.extent(extent);
            let area = vk::Rect2D { offset: vk::Offset2D::default(), extent: pass_extent };
            let fbs = &sized.framebuffers[pi];
            let begin = vk::RenderPassBeginInfo::default()
                .render_pass(self.render_passes[pi].raw)
                .framebuffer(fbs[image_index.min(fbs.len() - 1)].raw)
                .render_area(area)
                .clear_values(&clears);
            let viewport = vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: pass_extent.width as f32,
                height: pass_extent.height as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            };
            let _pass_label = self.device.label(cmd, &format!("{} render pass", pass.name));
            // SAFETY (whole loop): cmd is recording; every bound object is alive and owned by self.
            unsafe {
                d.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
                d.cmd_set_viewport(cmd, 0, &[viewport]);
                d.cmd_set_scissor(cmd, 0, &[area]);
            }
            for si in pass.subpasses() {
                if si > pass.first_subpass {
                    // SAFETY: see above.
                    unsafe { d.cmd_next_subpass(cmd, vk::SubpassContents::INLINE) };
                }
                let sp = &self.plan.subpasses[si];
                let _l = self.device.label(cmd, &format!("{} subpass", sp.name));
                match (sp.post, sp.name.as_str()) {
                    (Some(kind), _) => self.record_post(cmd, sized, si, kind, frame_set),
                    (None, "geometry") => {
                        self.begin_fragments(cmd, 0);
                        let geometry = &self.pipelines.deferred.as_ref().expect("deferred plan").geometry;
                        self.draw_scene(cmd, geometry, frame_set);
                        self.end_fragments(cmd, 0);
                    }
                    (None, "lighting") => self.record_lighting(cmd, frame_set, sized.inputs_set),
                    (None, "forward") if self.settings.renderer == RendererKind::Forward => {
                        self.begin_fragments(cmd, 0);
                        self.draw_scene(cmd, self.pipelines.forward.as_ref().expect("forward"), frame_set);
                        self.end_fragments(cmd, 0);
                        self.draw_bulbs(cmd, frame_set);
                        self.draw_translucent(cmd, frame_set);
                    }
                    (None, "forward") => {
                        // G-buffer views and the heat map show what the G-buffer and lights hold.
                        let view = self.settings.debug_view;
                        self.pass_query(cmd, 2, true);
                        if !view.replaces_lighting() && view != DebugView::LightHeat {
                            self.draw_bulbs(cmd, frame_set);
                            self.draw_translucent(cmd, frame_set);
                        }
                        self.pass_query(cmd, 2, false);
                    }
                    (None, _) => self.record_resolve(cmd, sized, frame_set),
                }
                self.timestamp(cmd, si as u32 + 1);
            }
            // SAFETY: see above.
            unsafe { d.cmd_end_render_pass(cmd) };
        }
    }

    /// Binds a graphics `pipeline` and `sets` (from set 0) of its `layout`.
    fn bind(&self, cmd: vk::CommandBuffer, pipeline: &Pipeline, layout: &PipelineLayout, sets: &[vk::DescriptorSet]) {
        let d = self.device.raw();
        // SAFETY: cmd is recording; the pipeline, layout and sets are alive and owned by self.
        unsafe {
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
            d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout.raw, 0, sets, &[]);
        }
    }

    /// The tonemap operator (or debug display) and the meter stride of this frame.
    fn display_op(&self) -> (u32, u32) {
        let op = match self.settings.debug_view {
            DebugView::Final | DebugView::LightVolumes => self.settings.tonemap as u32,
            DebugView::LightHeat => DISPLAY_HEAT,
            DebugView::Bloom => DISPLAY_BLOOM,
            _ => DISPLAY_RAW,
        };
        let e = self.sized.as_ref().map(|s| s.targets.extent).unwrap_or_default();
        let meter = if self.settings.auto_exposure && op < DISPLAY_RAW {
            super::exposure::meter_stride(e.width, e.height)
        } else {
            0
        };
        (op, meter)
    }

    /// The resolve subpass: the accumulation tonemapped into the LDR target.
    fn record_resolve(&self, cmd: vk::CommandBuffer, sized: &Sized, frame_set: vk::DescriptorSet) {
        let d = self.device.raw();
        let (op, meter_stride) = self.display_op();
        let push = ResolvePush { exposure: self.exposure(), op, meter_stride, _pad: 0 };
        let Some(resolve) = &self.pipelines.resolve else { return };
        self.bind(cmd, resolve, &self.resolve_layout, &[frame_set, sized.resolve_set]);
        // SAFETY: cmd is recording in the resolve subpass; all objects alive.
        unsafe {
            d.cmd_push_constants(
                cmd,
                self.resolve_layout.raw,
                vk::ShaderStageFlags::FRAGMENT,
                0,
                bytemuck::bytes_of(&push),
            );
            d.cmd_draw(cmd, 3, 1, 0, 0);
        }
    }

    /// A full-screen post subpass (global subpass `si`).
    fn record_post(
        &self,
        cmd: vk::CommandBuffer,
        sized: &Sized,
        si: usize,
        kind: PostKind,
        frame_set: vk::DescriptorSet,
    ) {
        let d = self.device.raw();
        let Some((i, stage)) = self.post_stages.iter().enumerate().find(|(_, s)| s.subpass == si) else { return };
        let sets = sized.post_sets.as_ref().expect("post sets exist with post stages");
        let extent = sized.targets.extent;
        let size_of = |a: u32| self.plan.attachments[a as usize].extent(extent);
        let texel = |a: u32| {
            let e = size_of(a);
            [1.0 / e.width as f32, 1.0 / e.height as f32]
        };
        let samples = &self.plan.subpasses[si].samples;
        let target = self.plan.subpasses[si].colors[0].0;
        let mut push = [0u32; 8];
        let f = |v: f32| v.to_bits();
        match kind {
            PostKind::Ssao => {
                let s = self.settings.ssao;
                push[..4].copy_from_slice(&[f(s.radius), f(s.bias), f(s.power), s.samples.clamp(1, 64)]);
            }
            PostKind::SsaoBlur => {}
            PostKind::BloomDown(k) => {
                let t = texel(samples[0]);
                push[..4].copy_from_slice(&[f(t[0]), f(t[1]), f(self.settings.bloom.threshold), u32::from(k == 1)]);
            }
            PostKind::BloomUp(_) => {
                let (b, t) = (texel(samples[1]), texel(target));
                push[..4].copy_from_slice(&[f(b[0]), f(b[1]), f(t[0]), f(t[1])]);
            }
            PostKind::Tonemap => {
                let (op, meter) = self.display_op();
                let b = &self.settings.bloom;
                let scale = b.intensity / self.plan.settings.bloom_levels.max(1) as f32;
                let t = texel(target);
                push[..6].copy_from_slice(&[f(self.exposure()), op, meter, f(scale), f(t[0]), f(t[1])]);
            }
            PostKind::Fxaa => {
                let t = texel(target);
                push[..2].copy_from_slice(&[f(t[0]), f(t[1])]);
            }
        }
        self.bind(cmd, &stage.pipeline, &stage.layout, &[frame_set, sets.sets[i]]);
        // SAFETY: cmd is recording in the post subpass; all objects alive.
        unsafe {
            d.cmd_push_constants(cmd, stage.layout.raw, vk::ShaderStageFlags::FRAGMENT, 0, bytemuck::cast_slice(&push));
            d.cmd_draw(cmd, 3, 1, 0, 0);
        }
    }

    fn draw_scene(&self, cmd: vk::CommandBuffer, pipeline: &Pipeline, frame_set: vk::DescriptorSet) {
        self.draw_list(cmd, pipeline, frame_set, &mut self.draws.iter());
    }

    /// A small emissive sphere at every point and spot light (`Settings::bulbs`).
    fn draw_bulbs(&self, cmd: vk::CommandBuffer, frame_set: vk::DescriptorSet) {
        let (Some(pipeline), true) = (&self.pipelines.bulbs, self.settings.bulbs) else { return };
        let c = self.counts;
        if c.points + c.spots == 0 {
            return;
        }
        let d = self.device.raw();
        let m = self.sphere;
        self.bind(cmd, pipeline, &self.scene_layout, &[frame_set]);
        // SAFETY: cmd is recording in the forward subpass; all objects alive. The scene layout's
        // push range starts with the bulb radius for this pipeline.
        unsafe {
            d.cmd_push_constants(cmd, self.scene_layout.raw, stage_all(), 0, &BULB_RADIUS.to_le_bytes());
            d.cmd_bind_vertex_buffers(cmd, 0, &[self.volume_vertices.raw], &[0]);
            d.cmd_bind_index_buffer(cmd, self.volume_indices.raw, 0, vk::IndexType::UINT32);
            d.cmd_draw_indexed(cmd, m.index_count, c.points + c.spots, m.first_index, m.vertex_offset, 0);
        }
    }

    /// Translucent draws, farthest first (sorted per frame by the distance of their centres),
    /// each as its back faces then its front faces.
    fn draw_translucent(&self, cmd: vk::CommandBuffer, frame_set: vk::DescriptorSet) {
        let Some([back, front]) = &self.pipelines.translucent else { return };
        if self.translucent.is_empty() {
            return;
        }
        let eye = self.scene.camera.position;
        // Each draw with its light list (params.y, params.z: first index and count, as bits).
        let mut order: Vec<Draw> = self
            .translucent
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let (first, count) = self.light_lists.get(i).copied().unwrap_or_default();
                let mut d = d.clone();
                d.push.params[1] = f32::from_bits(first);
                d.push.params[2] = f32::from_bits(count);
                d
            })
            .collect();
        order.sort_by(|a, b| (b.centre - eye).length_squared().total_cmp(&(a.centre - eye).length_squared()));
        for d in &order {
            self.draw_list(cmd, back, frame_set, &mut std::iter::once(d));
            self.draw_list(cmd, front, frame_set, &mut std::iter::once(d));
        }
    }

    fn draw_list<'a>(
        &self,
        cmd: vk::CommandBuffer,
        pipeline: &Pipeline,
        frame_set: vk::DescriptorSet,
        draws: &mut dyn Iterator<Item = &'a Draw>,
    ) {
        let d = self.device.raw();
        self.bind(cmd, pipeline, &self.scene_layout, &[frame_set]);
        // SAFETY: cmd is recording inside the scene render pass; all objects alive.
        unsafe {
            d.cmd_bind_vertex_buffers(cmd, 0, &[self.vertices.raw], &[0]);
            d.cmd_bind_index_buffer(cmd, self.indices.raw, 0, vk::IndexType::UINT32);
            let mut bound = usize::MAX;
            for draw in draws {
                if draw.material != bound {
                    let set = [self.materials.sets[draw.material]];
                    d.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        self.scene_layout.raw,
                        1,
                        &set,
                        &[],
                    );
                    bound = draw.material;
                }
                d.cmd_push_constants(cmd, self.scene_layout.raw, stage_all(), 0, bytemuck::bytes_of(&draw.push));
                d.cmd_draw_indexed(cmd, draw.index_count, 1, draw.first_index, draw.vertex_offset, 0);
            }
        }
    }

    fn record_lighting(&self, cmd: vk::CommandBuffer, frame_set: vk::DescriptorSet, inputs_set: vk::DescriptorSet) {
        let d = self.device.raw();
        let p = self.pipelines.deferred.as_ref().expect("deferred plan has deferred pipelines");
        let c = self.counts;
        let view = self.settings.debug_view;
        let push = |v: DebugView| {
            // SAFETY: cmd is recording; the lighting layout has a 4-byte fragment push range.
            unsafe {
                d.cmd_push_constants(
                    cmd,
                    self.lighting_layout.raw,
                    vk::ShaderStageFlags::FRAGMENT,
                    0,
                    &(v as u32).to_le_bytes(),
                )
            }
        };
        push(view);
        // SAFETY (whole function): cmd is recording in the lighting subpass; all objects alive.
        unsafe {
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.lighting_layout.raw,
                0,
                &[frame_set, inputs_set],
                &[],
            );
            self.begin_fragments(cmd, 1);
            if view.replaces_lighting() || view == DebugView::LightHeat {
                // G-buffer views, or a zero base for the heat map (view 8 decodes to black).
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.debug_view.raw);
            } else {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.ambient.raw);
            }
            d.cmd_draw(cmd, 3, 1, 0, 0);
            self.end_fragments(cmd, 1);
            if view.replaces_lighting() {
                return;
            }
            let shading = if view == DebugView::LightHeat { &p.heat } else { &p.shade };
            self.begin_fragments(cmd, 2);
            self.record_volume_lights(cmd, p, shading);
            self.end_fragments(cmd, 2);
            self.begin_fragments(cmd, 3);
            if c.directional > 0 {
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, shading.fullscreen.raw);
                d.cmd_draw(cmd, 3, c.directional, 0, c.points + c.spots);
            }
            self.end_fragments(cmd, 3);
            if let (DebugView::LightVolumes, Some(wire)) = (view, &p.wireframe) {
                let _l = self.device.label(cmd, "light volume wireframes");
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, wire.raw);
                self.draw_volumes_instanced(cmd);
            }
        }
    }

    /// Point and spot lights with the configured method, counted by occlusion queries when asked.
    fn record_volume_lights(&self, cmd: vk::CommandBuffer, p: &DeferredPipelines, shading: &LightPipelines) {
        let d = self.device.raw();
        let c = self.counts;
        let volumes = c.points + c.spots;
        if volumes == 0 {
            return;
        }
        let _l = self.device.label(cmd, "point and spot lights");
        let occlusion = self.q().and_then(|q| q.occlusion.as_ref()).map(|o| o.raw);
        let precise = self.precise_flag();
        let counted = |q: u32, draw: &dyn Fn()| match occlusion {
            // SAFETY: cmd is recording; queries were reset in this command buffer.
            Some(o) => unsafe {
                d.cmd_begin_query(cmd, o, q, precise);
                draw();
                d.cmd_end_query(cmd, o, q);
            },
            None => draw(),
        };
        // SAFETY (whole function): cmd is recording in the lighting subpass; all objects alive.
        unsafe {
            d.cmd_bind_vertex_buffers(cmd, 0, &[self.volume_vertices.raw], &[0]);
            d.cmd_bind_index_buffer(cmd, self.volume_indices.raw, 0, vk::IndexType::UINT32);
            match self.settings.light_volumes {
                LightVolumes::Stencil => {
                    // Batches of 8 lights, one stencil bit each: mark all 8, then shade all 8
                    // (two pipeline binds per batch instead of two per light).
                    let both = vk::StencilFaceFlags::FRONT_AND_BACK;
                    for batch in (0..volumes).step_by(8) {
                        let lights = batch..(batch + 8).min(volumes);
                        let draw = |i: u32| {
                            let m = if i < c.points { self.sphere } else { self.cone };
                            d.cmd_draw_indexed(cmd, m.index_count, 1, m.first_index, m.vertex_offset, i)
                        };
                        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, p.mark.raw);
                        d.cmd_set_stencil_compare_mask(cmd, both, 0xff);
                        for i in lights.clone() {
                            d.cmd_set_stencil_write_mask(cmd, both, 1 << (i - batch));
                            counted(2 * i, &|| draw(i));
                        }
                        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, shading.stencil.raw);
                        for i in lights {
                            let bit = 1 << (i - batch);
                            d.cmd_set_stencil_compare_mask(cmd, both, bit);
                            d.cmd_set_stencil_write_mask(cmd, both, bit);
                            counted(2 * i + 1, &|| draw(i));
                        }
                    }
                }
                LightVolumes::Backface => {
                    d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, shading.backface.raw);
                    counted(0, &|| self.draw_volumes_instanced(cmd));
                }
                LightVolumes::Fullscreen => {
                    d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, shading.fullscreen.raw);
                    counted(0, &|| d.cmd_draw(cmd, 3, volumes, 0, 0));
                }
            }
        }
    }

    /// Every point light's sphere and every spot light's cone, one instanced draw each.
    fn draw_volumes_instanced(&self, cmd: vk::CommandBuffer) {
        let d = self.device.raw();
        let c = self.counts;
        // SAFETY: cmd is recording with a volume pipeline bound; buffers alive.
        unsafe {
            d.cmd_bind_vertex_buffers(cmd, 0, &[self.volume_vertices.raw], &[0]);
            d.cmd_bind_index_buffer(cmd, self.volume_indices.raw, 0, vk::IndexType::UINT32);
            if c.points > 0 {
                let m = self.sphere;
                d.cmd_draw_indexed(cmd, m.index_count, c.points, m.first_index, m.vertex_offset, 0);
            }
            if c.spots > 0 {
                let m = self.cone;
                d.cmd_draw_indexed(cmd, m.index_count, c.spots, m.first_index, m.vertex_offset, c.points);
            }
        }
    }

    fn record_readback(&self, cmd: vk::CommandBuffer, sized: &Sized) {
        let d = self.device.raw();
        let extent = sized.targets.extent;
        let _l = self.device.label(cmd, "readback");
        let (Some(out), Some(readback)) = (sized.targets.image(plan::OUTPUT), sized.readback.as_ref()) else {
            return;
        };
        // Captured images that later passes sampled end the frame in a read-only layout.
        let to_transfer: Vec<vk::ImageMemoryBarrier> = sized
            .captures
            .iter()
            .filter_map(|(i, _)| {
                let old = self.plan.frame_final_layout(*i);
                let img = sized.targets.image(*i)?;
                (old != vk::ImageLayout::TRANSFER_SRC_OPTIMAL).then(|| {
                    vk::ImageMemoryBarrier::default()
                        .src_access_mask(vk::AccessFlags::empty())
                        .dst_access_mask(vk::AccessFlags::TRANSFER_READ)
                        .old_layout(old)
                        .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .image(img.raw)
                        .subresource_range(img.full_range())
                })
            })
            .collect();
        if !to_transfer.is_empty() {
            // SAFETY: cmd is recording outside a render pass; the images are owned. The render
            // passes' dependencies to EXTERNAL made their writes available to FRAGMENT_SHADER
            // and TRANSFER; this waits for the last sampling reads before the transition.
            unsafe {
                d.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::FRAGMENT_SHADER
                        | vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
                        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &to_transfer,
                )
            };
        }
        let copy = |image: vk::Image, aspect: vk::ImageAspectFlags, e: vk::Extent2D, buffer: vk::Buffer| {
            let region = vk::BufferImageCopy::default()
                .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(aspect).layer_count(1))
                .image_extent(vk::Extent3D { width: e.width, height: e.height, depth: 1 });
            // SAFETY: the image is in TRANSFER_SRC_OPTIMAL (final layout or the barrier above);
            // the buffer is large enough.
            unsafe { d.cmd_copy_image_to_buffer(cmd, image, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer, &[region]) };
        };
        copy(out.raw, vk::ImageAspectFlags::COLOR, extent, readback.raw);
        for (i, b) in &sized.captures {
            let img = sized.targets.image(*i).expect("owned");
            let aspect = if img.aspect.contains(vk::ImageAspectFlags::DEPTH) {
                vk::ImageAspectFlags::DEPTH
            } else {
                vk::ImageAspectFlags::COLOR
            };
            copy(img.raw, aspect, self.plan.attachments[*i as usize].extent(extent), b.raw);
        }
        let barrier = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ);
        // SAFETY: cmd is recording outside a render pass.
        unsafe {
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            )
        };
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // Nothing may be destroyed while the GPU still uses it.
        let _ = self.device.wait_idle();
    }
}

fn list_buffer(device: &Arc<Device>, capacity: usize, slot: u32) -> gpu::Result<Buffer> {
    let size = (capacity.max(1) * 4) as u64;
    Buffer::new(
        device,
        size,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::CpuToGpu,
        &format!("light lists {slot}"),
    )
}

fn lights_buffer(device: &Arc<Device>, capacity: usize, slot: u32) -> gpu::Result<Buffer> {
    let size = (LIGHT_HEADER + capacity * std::mem::size_of::<GpuLight>()) as u64;
    Buffer::new(device, size, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::CpuToGpu, &format!("lights {slot}"))
}

/// Points a frame slot's descriptor set at its buffers (every binding, always).
fn write_frame_set(device: &Device, slot: &FrameSlot) {
    let ubo = [vk::DescriptorBufferInfo::default().buffer(slot.ubo.raw).range(vk::WHOLE_SIZE)];
    let ssbo = [vk::DescriptorBufferInfo::default().buffer(slot.lights.raw).range(vk::WHOLE_SIZE)];
    let meter = [vk::DescriptorBufferInfo::default().buffer(slot.meter.raw).range(vk::WHOLE_SIZE)];
    let lists = [vk::DescriptorBufferInfo::default().buffer(slot.light_lists.raw).range(vk::WHOLE_SIZE)];
    let writes = [
        vk::WriteDescriptorSet::default()
            .dst_set(slot.set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&ubo),
        vk::WriteDescriptorSet::default()
            .dst_set(slot.set)
            .dst_binding(1)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .buffer_info(&ssbo),
        vk::WriteDescriptorSet::default()
            .dst_set(slot.set)
            .dst_binding(2)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .buffer_info(&meter),
        vk::WriteDescriptorSet::default()
            .dst_set(slot.set)
            .dst_binding(3)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .buffer_info(&lists),
    ];
    // SAFETY: the set is not in use by a pending command buffer (callers wait first).
    unsafe { device.raw().update_descriptor_sets(&writes, &[]) };
}

fn occlusion_pool(device: &Arc<Device>, lights: usize) -> gpu::Result<QueryPool> {
    QueryPool::new(
        device,
        vk::QueryType::OCCLUSION,
        2 * lights.max(1) as u32,
        vk::QueryPipelineStatisticFlags::empty(),
        "light occlusion queries",
    )
}
