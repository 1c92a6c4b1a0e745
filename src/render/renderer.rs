//! The renderer: the conductor of a frame. It checks what the device can do, builds the
//! plan's render passes, uploads the scene, builds one pass object per subpass
//! ([`super::passes`]) and the frame slots; per frame it writes the slot's data, walks the
//! plan's render passes and subpasses (a debug label and a timestamp each) and lets each
//! pass record, then reads the frame back or leaves it for presentation.

use super::caps::check_device;
use super::cookies::Cookies;
use super::environment::Environment;
use super::frame::{FrameParams, FrameSlot};
use super::lights::FrameScene;
use super::passes::{self, BuildCtx, FrameCtx, Pass, PrepareCtx, Samplers, SizeCtx};
use super::plan::{self, Plan, PlanSettings};
use super::queries::QueryDecl;
use super::readback::{Readback, RenderedFrame};
use super::scene_gpu::SceneGpu;
use super::shadows::{AtlasLayout, ShadowAtlas, ShadowFrame};
use super::targets::Targets;
use super::{BuildTimings, DebugView, FrameStats, LightVolumes, Settings, ShaderConfig};
use crate::scene::Scene;
use crate::vk::{
    self as gpu, retire_into_all, CommandContext, DescriptorSetLayout, Device, Encoder, Framebuffer, RenderPass,
    RetireQueue,
};
use ash::vk;
use std::sync::Arc;

/// Where frames go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Output {
    /// An image the renderer owns, read back after each frame.
    Offscreen,
    /// Swapchain images of this format, left in PRESENT_SRC_KHR.
    Swapchain { format: vk::Format },
}

/// Resolve ops beyond the tonemaps; mirror `shaders/common/tonemap.glsl`.
const DISPLAY_RAW: u32 = 10;
const DISPLAY_HEAT: u32 = 11;
const DISPLAY_BLOOM: u32 = 12;

/// Everything that depends on the frame size. Frames in flight may use it, so a rebuild
/// retires it into every frame slot instead of dropping it.
struct Sized {
    targets: Targets,
    /// Per plan pass: one framebuffer, or one per swapchain view for the pass writing the output.
    framebuffers: Vec<Vec<Framebuffer>>,
    readback: Option<Readback>,
}

/// Teardown: `Drop` waits for the device to go idle, then the fields drop in declaration
/// order: size-dependent targets, frame slots (with what they retired and their queries),
/// the pass objects (pipelines, layouts, descriptor sets), the scene's buffers and
/// textures, the shadow atlas and its sampler, the cookie strip and its sampler, samplers,
/// the frame set layout, render passes, the command context, and last this renderer's
/// reference to the device.
pub struct Renderer {
    sized: Option<Sized>,
    slots: Vec<FrameSlot>,
    /// One per plan subpass, in plan order.
    passes: Vec<Box<dyn Pass>>,
    scene: SceneGpu,
    /// The shadow maps (or a 1×1 stand-in with shadows off): the shadow pass renders into
    /// it and the frame set samples it; where the maps go is the shadow pass's.
    shadow_atlas: ShadowAtlas,
    /// The spot lights' cookies (a 1×1 stand-in without any).
    cookies: Cookies,
    /// Image-based lighting's BRDF table and prefiltered cube (stand-ins without one).
    _environment: Environment,
    samplers: Samplers,
    /// Set 0 of every pipeline layout (the frame slots' sets).
    frame_layout: DescriptorSetLayout,
    /// One per plan pass.
    render_passes: Vec<RenderPass>,
    ctx: CommandContext,
    queries: QueryDecl,
    plan: Plan,
    settings: Settings,
    /// What the pipelines are specialised by, and the atlas layout they were built for
    /// (kept to build more of them: [`Renderer::set_light_volumes`]).
    config: ShaderConfig,
    atlas_layout: Option<AtlasLayout>,
    /// Camera, lights, ambient and background: what changes between frames.
    view: FrameScene,
    output: Output,
    /// The exposure of the next frame with auto exposure (metered, adapted).
    auto_exposure: Option<f32>,
    /// TAA on: the jitter sequence and the last frame's camera.
    temporal: Option<Temporal>,
    /// The next frame starts a new history (TAA): set by [`Renderer::reset_history`].
    history_reset: bool,
    build_timings: BuildTimings,
    device: Arc<Device>,
}

/// TAA's state between frames.
#[derive(Clone, Copy, Debug, Default)]
struct Temporal {
    /// Frames prepared (the jitter phase).
    frame: u64,
    /// The unjittered projection times view of the last prepared frame.
    shown: Option<glam::Mat4>,
}

/// `settings` with what depends on the device made concrete: `--msaa-shading auto`
/// ([`crate::settings::MsaaShading::resolve`]). The renderer keeps (and reports) the
/// concrete choice.
fn resolve_for_device(device: &Device, settings: &Settings) -> Settings {
    let cpu = device.info.kind == vk::PhysicalDeviceType::CPU;
    let mut shading = settings.msaa_shading.resolve(cpu);
    // The list's lighting subpass reads the resolved targets and depth, then the
    // multisampled normals and depth: where that is more input attachments than the device
    // allows (the report preset's 7 targets), `auto` shades every sample instead.
    let inputs = settings.gbuffer.targets().len() as u32 + 3;
    if settings.msaa_shading == super::MsaaShading::Auto
        && shading == super::MsaaShading::List
        && inputs > device.caps.max_input_attachments
    {
        shading = super::MsaaShading::All;
    }
    Settings { msaa_shading: shading, ..settings.clone() }
}

impl Renderer {
    /// An offscreen renderer (one frame in flight, read back with [`Renderer::render`]).
    pub fn new(device: &Arc<Device>, settings: &Settings, scene: &Scene) -> gpu::Result<Renderer> {
        Renderer::with_output(device, settings, scene, Output::Offscreen, 1)
    }

    /// The plan of `settings` for `scene` rendering into `output`, with the shadow atlas of
    /// `atlas` (none: no shadow pass).
    fn plan_for(
        device: &Device,
        settings: &Settings,
        scene: &Scene,
        output: Output,
        atlas: Option<&AtlasLayout>,
    ) -> gpu::Result<Plan> {
        let (output_format, output_final_layout) = match output {
            Output::Offscreen => (vk::Format::R8G8B8A8_SRGB, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            Output::Swapchain { format } => (format, vk::ImageLayout::PRESENT_SRC_KHR),
        };
        let gbuffer_targets =
            super::gbuffer::layout(settings.gbuffer, &settings.gbuffer_formats).map_err(gpu::Error::Misuse)?;
        Ok(Plan::new(&PlanSettings {
            renderer: settings.renderer,
            gbuffer: settings.gbuffer,
            gbuffer_targets,
            fxaa: settings.aa == super::Antialias::Fxaa,
            taa: settings.aa == super::Antialias::Taa,
            upscale: settings.render_scale < 1.0 && settings.aa != super::Antialias::Taa,
            forward_subpass: settings.bulbs
                || scene
                    .objects
                    .iter()
                    .any(|o| Scene::is_translucent(&o.material) || o.material.emissive != glam::Vec3::ZERO),
            ssao: settings.ssao.enabled,
            bloom_levels: if settings.bloom.enabled { settings.bloom.levels.clamp(1, 8) } else { 0 },
            output_format,
            output_final_layout,
            depth_format: device.depth_format,
            accum_format: vk::Format::R16G16B16A16_SFLOAT,
            capture: settings.capture,
            shadow_atlas: atlas.map(|l| l.extent()),
            samples: settings.msaa,
            msaa_list: settings.msaa > 1 && settings.msaa_shading == super::MsaaShading::List,
        }))
    }

    /// A renderer for `output` with `frames_in_flight` frame slots.
    pub fn with_output(
        device: &Arc<Device>,
        settings: &Settings,
        scene: &Scene,
        output: Output,
        frames_in_flight: usize,
    ) -> gpu::Result<Renderer> {
        let settings = &resolve_for_device(device, settings);
        super::caps::check_taa(device, settings)?;
        let taa = settings.aa == super::Antialias::Taa;
        let atlas_layout = AtlasLayout::for_scene(&settings.shadows, &scene.lights);
        let plan = Renderer::plan_for(device, settings, scene, output, atlas_layout.as_ref())?;
        check_device(device, settings, &plan)?;
        let render_passes =
            (0..plan.passes.len()).map(|i| plan.create_render_pass(device, i)).collect::<gpu::Result<Vec<_>>>()?;
        let frame_layout = FrameSlot::set_layout(device)?;
        let scene_gpu = SceneGpu::new(device, scene, &frame_layout)?;

        let atlas_usage = plan
            .find(plan::Slot::ShadowAtlas)
            .map_or(vk::ImageUsageFlags::empty(), |a| plan.attachments[a as usize].usage);
        let shadow_atlas = ShadowAtlas::new(device, atlas_layout, atlas_usage)?;
        let config =
            ShaderConfig::new(settings, &plan, atlas_layout.as_ref(), shadow_atlas.linear, scene.environment.is_some());
        let t0 = std::time::Instant::now();
        let mut queries = QueryDecl::default();
        let mut passes = Vec::with_capacity(plan.subpasses.len());
        for (si, sp) in plan.subpasses.iter().enumerate() {
            let (pass, index_in_pass) = plan.locate(si);
            debug_assert_eq!(sp.pass, pass);
            passes.push(passes::build(&mut BuildCtx {
                device,
                plan: &plan,
                settings,
                config: &config,
                subpass: si,
                render_pass: render_passes[pass].raw,
                index_in_pass,
                frame_layout: &frame_layout,
                scene: &scene_gpu,
                queries: &mut queries,
                atlas: atlas_layout.as_ref(),
            })?);
        }
        let pipelines_ms = t0.elapsed().as_secs_f64() * 1e3;

        let mut ctx = CommandContext::new(device, "frame")?;
        let barrier = [shadow_atlas.initial_barrier()];
        ctx.begin()?.barrier(
            vk::PipelineStageFlags::TOP_OF_PIPE,
            vk::PipelineStageFlags::FRAGMENT_SHADER,
            &[],
            &barrier,
        );
        ctx.submit_and_wait()?;

        let cookies = Cookies::new(device, &scene.cookies, scene.lights.len())?;
        let t_env = std::time::Instant::now();
        let environment = Environment::new(device, scene.environment.as_deref())?;
        let environment_ms = t_env.elapsed().as_secs_f64() * 1e3;
        let counting = settings.stats || settings.counters;
        let slots = (0..frames_in_flight.max(1) as u32)
            .map(|i| {
                let q = counting.then_some((&queries, plan.subpasses.len(), settings.counters));
                FrameSlot::new(device, i, &frame_layout, scene.lights.len(), q, &shadow_atlas, &cookies, &environment)
            })
            .collect::<gpu::Result<Vec<_>>>()?;
        let t = scene_gpu.timings;
        Ok(Renderer {
            sized: None,
            slots,
            passes,
            scene: scene_gpu,
            shadow_atlas,
            cookies,
            _environment: environment,
            samplers: Samplers::new(device)?,
            frame_layout,
            render_passes,
            ctx,
            queries,
            plan,
            settings: settings.clone(),
            config,
            atlas_layout,
            view: FrameScene::of(scene),
            output,
            auto_exposure: None,
            temporal: taa.then(Temporal::default),
            history_reset: true,
            build_timings: BuildTimings {
                textures_ms: t.textures_ms,
                pipelines_ms,
                buffers_ms: t.buffers_ms,
                environment_ms,
            },
            device: device.clone(),
        })
    }

    pub fn build_timings(&self) -> BuildTimings {
        self.build_timings
    }
    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    /// Changes what the next frames show (no pipelines are rebuilt; the TAA history restarts).
    pub fn set_debug_view(&mut self, view: DebugView) {
        self.settings.debug_view = view;
        self.reset_history();
    }
    /// Changes the tonemapping operator of the next frames (a push constant; the TAA history
    /// restarts).
    pub fn set_tonemap(&mut self, tonemap: super::Tonemap) {
        self.settings.tonemap = tonemap;
        self.reset_history();
    }
    /// Changes the exposure (with auto exposure: the compensation factor) of the next frames
    /// (the TAA history restarts).
    pub fn set_exposure(&mut self, exposure: f32) {
        self.settings.exposure = exposure;
        self.reset_history();
    }
    /// Renders the next frames' scene at `scale` of the output size per side (TAA or the
    /// upscale fill the output): no image is made or freed, nothing waits. The renderer must
    /// have been built with TAA or a scale below 1 (else the frame has no upscale pass).
    pub fn set_render_scale(&mut self, scale: f32) -> gpu::Result<()> {
        let r = crate::settings::limits::RENDER_SCALE;
        if !r.contains(&scale) {
            return Err(gpu::Error::Misuse(format!("render scale {scale} is outside {}..={}", r.start(), r.end())));
        }
        if !self.plan.passes.iter().any(|p| p.output_size) {
            return Err(gpu::Error::Misuse(
                "a render scale needs TAA (--aa taa) or a renderer built with --render-scale below 1".into(),
            ));
        }
        self.settings.render_scale = scale;
        Ok(())
    }

    /// Frames of TAA's jitter cycle at the current render scale: a still camera converges over
    /// one ([`passes::taa::jitter_phases`]).
    pub fn jitter_phases(&self) -> u64 {
        passes::taa::jitter_phases(self.settings.render_scale)
    }

    /// The scene's size for an output of `extent`: the render scale of each side, at least 1.
    pub fn render_extent(&self, extent: vk::Extent2D) -> vk::Extent2D {
        let scaled = |n: u32| ((n as f32 * self.settings.render_scale).round() as u32).clamp(1, n.max(1));
        vk::Extent2D { width: scaled(extent.width), height: scaled(extent.height) }
    }

    /// The next frame keeps nothing of earlier ones (TAA's history, the last camera for motion
    /// vectors): a camera cut. Resizes and settings changes do this themselves.
    pub fn reset_history(&mut self) {
        self.history_reset = true;
    }
    /// Moves scene object `object` (an index into the scene's objects) to `transform` from
    /// the next frame on; its motion vectors see the move. False when no draw shows it.
    pub fn set_object_transform(&mut self, object: usize, transform: glam::Mat4) -> bool {
        self.scene.set_transform(object, transform)
    }
    /// Changes the light-volume method of the next frames, first building its pipelines if
    /// no frame used it yet (the renderer builds only its settings' method). Nothing is
    /// destroyed, so frames in flight need no wait.
    pub fn set_light_volumes(&mut self, method: LightVolumes) -> gpu::Result<()> {
        let settings = Settings { light_volumes: method, ..self.settings.clone() };
        // Configuring builds pipelines only; it declares no counters.
        let mut queries = QueryDecl::default();
        for (si, pass) in self.passes.iter_mut().enumerate() {
            let (rp, index_in_pass) = self.plan.locate(si);
            pass.configure(&mut BuildCtx {
                device: &self.device,
                plan: &self.plan,
                settings: &settings,
                config: &self.config,
                subpass: si,
                render_pass: self.render_passes[rp].raw,
                index_in_pass,
                frame_layout: &self.frame_layout,
                scene: &self.scene,
                queries: &mut queries,
                atlas: self.atlas_layout.as_ref(),
            })?;
        }
        self.settings = settings;
        self.reset_history();
        Ok(())
    }
    pub fn plan(&self) -> &Plan {
        &self.plan
    }
    /// The camera, lights, ambient and background the next frames use.
    pub fn scene(&self) -> &FrameScene {
        &self.view
    }
    /// The camera and lights may change between frames (meshes may not).
    pub fn scene_mut(&mut self) -> &mut FrameScene {
        &mut self.view
    }
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// Rebuilds the size-dependent resources for swapchain images `views` of size `extent`.
    /// The old ones are retired into every frame slot (frames in flight may use them).
    pub fn attach_swapchain(&mut self, extent: vk::Extent2D, views: &[vk::ImageView]) -> gpu::Result<()> {
        self.build_sized(extent, views)
    }

    fn build_sized(&mut self, extent: vk::Extent2D, views: &[vk::ImageView]) -> gpu::Result<()> {
        let device = &self.device;
        let offscreen = self.output == Output::Offscreen;
        let plan = &self.plan;
        let targets = Targets::new(device, plan, extent, offscreen, self.shadow_atlas.image.view.raw)?;
        let mut framebuffers = Vec::with_capacity(plan.passes.len());
        for (i, pass) in plan.passes.iter().enumerate() {
            let rp = self.render_passes[i].raw;
            framebuffers.push(if offscreen || pass.local(plan::OUTPUT).is_none() {
                vec![targets.framebuffer(device, plan, i, rp, vk::ImageView::null())?]
            } else {
                views.iter().map(|&v| targets.framebuffer(device, plan, i, rp, v)).collect::<gpu::Result<Vec<_>>>()?
            });
        }
        let mut retired = RetireQueue::default();
        for pass in &mut self.passes {
            let mut ctx = SizeCtx {
                device,
                plan,
                targets: &targets,
                samplers: &self.samplers,
                scene: &self.scene,
                retired: &mut retired,
            };
            pass.resize(&mut ctx)?;
        }
        let readback = if offscreen { Some(Readback::new(device, plan, extent, self.settings.capture)?) } else { None };
        let old = self.sized.replace(Sized { targets, framebuffers, readback });
        self.reset_history();
        retire_into_all(self.slots.iter_mut().map(|s| &mut s.retired), (old, retired));
        Ok(())
    }

    /// The settings of the next frame in slot `slot`.
    fn frame_params(&self, extent: vk::Extent2D) -> FrameParams {
        let s = &self.settings;
        let display_op = match s.debug_view {
            DebugView::Final | DebugView::LightVolumes => s.tonemap as u32,
            DebugView::LightHeat => DISPLAY_HEAT,
            DebugView::Bloom => DISPLAY_BLOOM,
            _ => DISPLAY_RAW,
        };
        let meter_stride = if s.auto_exposure && display_op < DISPLAY_RAW {
            super::exposure::meter_stride(extent.width, extent.height)
        } else {
            0
        };
        let background = match s.debug_view {
            DebugView::Final | DebugView::LightVolumes | DebugView::Accumulation => self.view.background,
            _ => glam::Vec3::ZERO,
        };
        FrameParams {
            debug_view: s.debug_view,
            light_volumes: s.light_volumes,
            display_op,
            meter_stride,
            exposure: self.exposure(),
            background,
            eye: self.view.camera.position,
            extent,
            scene_lights: self.view.lights.len(),
            clusters: None,
            samples: s.msaa,
            msaa_shading: s.msaa_shading,
            temporal: None,
        }
    }

    /// Writes frame slot `slot`'s uniforms, lights and parameters.
    fn update_frame_data(&mut self, slot: usize, output: vk::Extent2D) -> gpu::Result<()> {
        // Everything before the output-size passes renders at the scaled size.
        let extent = self.render_extent(output);
        let mut params = self.frame_params(extent);
        if self.passes.iter().any(|p| p.reads_cluster_lists(&params)) {
            params.clusters = Some(self.settings.clusters);
        }
        let reset = std::mem::take(&mut self.history_reset);
        let phases = self.jitter_phases();
        if let Some(t) = &mut self.temporal {
            let camera = &self.view.camera;
            let view_proj = camera.projection(extent.width as f32 / extent.height as f32) * camera.view();
            let prev_view_proj = if reset { view_proj } else { t.shown.unwrap_or(view_proj) };
            t.shown = Some(view_proj);
            // Pixels to NDC: 2 / size per pixel.
            let size = glam::Vec2::new(extent.width as f32, extent.height as f32);
            let jitter = passes::taa::jitter(t.frame, phases) * 2.0 / size;
            t.frame += 1;
            let moved = self.scene.advance_motion(reset);
            let still = !moved && prev_view_proj == view_proj;
            let lod_bias = self.settings.render_scale.min(1.0).log2();
            params.temporal = Some(super::frame::TemporalFrame { jitter, prev_view_proj, lod_bias, still });
        }
        let mut writes = super::frame::FrameWrites::default();
        let mut prep = PrepareCtx {
            view: &self.view,
            scene: &self.scene,
            extent,
            render_scale: self.settings.render_scale,
            writes: &mut writes,
            cookie_of: &self.cookies.of_light,
            clusters: params.clusters,
            history_reset: reset,
        };
        for pass in &mut self.passes {
            pass.prepare(&mut prep);
        }
        let lights = self.view.lights.len();
        self.slots[slot].update(&self.device, &self.view, params, writes, lights)
    }

    /// The shadows (tiles, matrices, cascade splits and texel sizes) of the last frame
    /// prepared in slot 0 (an offscreen renderer's only slot): tests check them.
    pub fn shadow_frame(&self) -> Option<&ShadowFrame> {
        self.slots.first().map(|s| &s.shadow)
    }

    /// The cluster light lists the last frame of slot 0 read (an offscreen renderer's only
    /// slot), decoded from the GPU buffer: tests check them against the lights.
    pub fn cluster_lists(&self) -> Option<super::clusters::ClusterLists> {
        self.slots.first()?.cluster_lists()
    }

    /// Renders one frame offscreen at `width × height` and reads it back.
    pub fn render(&mut self, width: u32, height: u32) -> gpu::Result<RenderedFrame> {
        let max = self.device.caps.max_image_dimension_2d;
        if width == 0 || height == 0 {
            return Err(gpu::Error::Misuse(format!("image size {width}x{height} is empty")));
        }
        if width > max || height > max {
            return Err(gpu::Error::Unsupported(format!(
                "image size {width}x{height} is outside 1..={max} (the device's maximum image dimension)"
            )));
        }
        if self.output != Output::Offscreen {
            return Err(gpu::Error::Misuse("render() needs an offscreen renderer".into()));
        }
        let extent = vk::Extent2D { width, height };
        if self.sized.as_ref().map(|s| s.targets.extent) != Some(extent) {
            self.build_sized(extent, &[])?;
        }
        if self.settings.auto_exposure && self.auto_exposure.is_none() {
            // A metering frame first: a single image has no previous frame to adapt from.
            self.update_frame_data(0, extent)?;
            self.record_frame(&self.ctx.begin()?, 0, 0);
            self.ctx.submit_and_wait()?;
            self.meter_exposure(0, None);
        }
        self.update_frame_data(0, extent)?;
        let enc = self.ctx.begin()?;
        self.record_frame(&enc, 0, 0);
        fn readback(s: &Sized) -> &Readback {
            s.readback.as_ref().expect("offscreen renderers read back")
        }
        let sized = self.sized.as_ref().expect("built above");
        readback(sized).record(&enc, &self.plan, &sized.targets);
        self.ctx.submit_and_wait()?;
        if self.settings.auto_exposure {
            self.meter_exposure(0, None);
        }
        let (image, captures) = readback(self.sized.as_ref().expect("built above")).read(&self.plan, extent)?;
        let stats = self.slot_stats(0)?;
        Ok(RenderedFrame { image, captures, stats })
    }

    /// Prepares frame slot `slot` for a swapchain frame: writes its uniforms and lights.
    /// The caller has waited for the slot's previous frame.
    pub fn prepare_frame(&mut self, slot: usize) -> gpu::Result<()> {
        let extent = self
            .sized
            .as_ref()
            .map(|s| s.targets.extent)
            .ok_or_else(|| gpu::Error::Misuse("prepare_frame before attach_swapchain".into()))?;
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
        let Some(m) = self.slots[slot].meter() else { return };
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
    /// frame slot `slot`'s data (prepared), into framebuffer `image` (0 offscreen, else the
    /// swapchain image).
    pub fn record_frame(&self, enc: &Encoder, slot: usize, image: usize) {
        let slot = &self.slots[slot];
        let params = slot.params.as_ref().expect("prepare_frame before record_frame");
        let sized = self.sized.as_ref().expect("attach_swapchain / render first");
        let frame = FrameCtx { slot, params, scene: &self.scene, targets: &sized.targets };
        let queries = slot.queries.as_ref();
        if let Some(q) = queries {
            q.reset(enc);
        }
        let _frame_label = enc.label("frame");
        if let Some(q) = queries {
            q.timestamp(enc, 0);
        }
        sized.targets.reset_complex_list(enc);
        for pass in &self.passes {
            pass.begin_frame(enc, &frame);
        }
        let bg = params.background;
        for (pi, pass) in self.plan.passes.iter().enumerate() {
            let clears: Vec<vk::ClearValue> = pass
                .attachments
                .iter()
                .map(|a| match self.plan.attachments[a.attachment as usize].slot {
                    plan::Slot::Accum | plan::Slot::PixelAccum => {
                        vk::ClearValue { color: vk::ClearColorValue { float32: [bg.x, bg.y, bg.z, 1.0] } }
                    }
                    plan::Slot::Depth | plan::Slot::PixelDepth => {
                        vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } }
                    }
                    _ => vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } },
                })
                .collect();
            let fbs = &sized.framebuffers[pi];
            let _pass_label = enc.label(&format!("{} render pass", pass.name));
            let framebuffer = fbs[image.min(fbs.len() - 1)].raw;
            let area = if pass.output_size { sized.targets.extent } else { pass.extent(params.extent) };
            enc.begin_render_pass(self.render_passes[pi].raw, framebuffer, area, &clears);
            for si in pass.subpasses() {
                if si > pass.first_subpass {
                    enc.next_subpass();
                }
                let _l = enc.label(&format!("{} subpass", self.plan.subpasses[si].name));
                self.passes[si].record(enc, &frame);
                if let Some(q) = queries {
                    q.timestamp(enc, si as u32 + 1);
                }
            }
            enc.end_render_pass();
        }
        for pass in &self.passes {
            pass.end_frame(enc, &frame);
        }
        if self.settings.auto_exposure {
            // The meter's atomics before the CPU reads it (after the slot's fence).
            let barrier = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::SHADER_WRITE)
                .dst_access_mask(vk::AccessFlags::HOST_READ);
            enc.barrier(vk::PipelineStageFlags::FRAGMENT_SHADER, vk::PipelineStageFlags::HOST, &[barrier], &[]);
        }
    }

    /// GPU times and counts of the last frame recorded with slot `slot`, which must have
    /// completed (the caller waited for its fence). `None` without stats.
    pub fn slot_stats(&self, slot: usize) -> gpu::Result<Option<FrameStats>> {
        let slot = &self.slots[slot];
        let (Some(q), Some(params)) = (&slot.queries, &slot.params) else {
            return Ok(None);
        };
        let light_queries = if q.counts_lights() { self.passes.iter().map(|p| p.light_queries(slot)).sum() } else { 0 };
        let results = q.results(light_queries)?;
        let ts = &results.timestamps;
        let period = self.device.caps.timestamp_period_ns as f64 * 1e-6;
        let mut stats = FrameStats::default();
        // Subpass i runs between timestamps i and i + 1; subpasses are summed by group (the
        // bloom chain is one entry).
        for (i, sp) in self.plan.subpasses.iter().enumerate() {
            let ms = ts[i + 1].saturating_sub(ts[i]) as f64 * period;
            let group = sp.kind.group();
            match stats.gpu_ms.iter_mut().find(|(n, _)| n == group) {
                Some((_, t)) => *t += ms,
                None => stats.gpu_ms.push((group.to_string(), ms)),
            }
        }
        let n = self.plan.subpasses.len();
        stats.gpu_total_ms = ts[n].saturating_sub(ts[0]) as f64 * period;
        if self.settings.counters {
            stats.fragment_invocations = results.named_invocations(&self.queries);
            for pass in &self.passes {
                pass.stats(&results, slot, &mut stats);
            }
        }
        if self.settings.counters {
            stats.light_list_entries = slot.light_list_entries();
            stats.forward_list_entries = slot.forward_list_entries();
        }
        stats.extra_directional = slot.counts.directional;
        for pass in &self.passes {
            pass.frame_stats(slot, &mut stats);
        }
        stats.cluster_bin_ms = slot.cluster_bin_ms;
        stats.lights = params.scene_lights;
        stats.scene_size = [params.extent.width, params.extent.height];
        Ok(Some(stats))
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // Nothing may be destroyed while the GPU still uses it.
        let _ = self.device.wait_idle();
    }
}
