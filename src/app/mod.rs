//! `vkdefer demo`: the windowed demo (winit 0.30 + swapchain), fly camera, screenshots.
//!
//! Two frames in flight: each slot has its own command buffer, fence, acquire semaphore and
//! frame uniforms; the semaphore signalled for present belongs to the swapchain image.
//! Resizes, `ERROR_OUT_OF_DATE_KHR` and `SUBOPTIMAL_KHR` recreate the swapchain and every
//! size-dependent target after the GPU is idle; a zero-sized (minimized) window waits for
//! events instead of rendering.

mod camera;
mod overlay;

use anyhow::{anyhow, bail, Context as _, Result};
use ash::vk;
use camera::{FlyCamera, Moves};
use gpu_allocator::MemoryLocation;
use overlay::{Action, Overlay, Snapshot};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use vkdefer::render::{Antialias, DebugView, FrameStats, LightVolumes, Output, Preset, Renderer, Settings};
use vkdefer::scene::{LightKind, Scene};
use vkdefer::vk::{
    image_barrier, Acquired, Buffer, CommandContext, Device, DeviceChoice, Encoder, Instance, InstanceDesc, Semaphore,
    Surface, Swapchain,
};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{DeviceEvent, ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

const FRAMES_IN_FLIGHT: usize = 2;

pub const KEYS: &str =
    "keys: WASD move, Q/E down/up, right mouse drag look, scroll speed, Shift faster, R reset camera,
  1 final image, 2 albedo, 3 normal, 4 specular, 5 depth (linear), 6 position, 7 light accumulation (before tonemap),
  8 light volumes (wireframe), 9 light heat map (lights per pixel), 0 ambient occlusion (SSAO term),
  - bloom buffer, Tab next view (then MSAA complex pixels, shadow cascades, shadow atlas; the AO, bloom, complex-pixel and shadow views switch their effect on),
  O toggles SSAO, B toggles bloom, L toggles light bulbs, H toggles shadows, X toggles auto exposure, T next tonemap operator, [ and ] exposure down/up (compensation with auto),
  G next G-buffer preset, V next light-volume method, F toggles FXAA, M next MSAA sample count, Space pause lights, F1 shows/hides the overlay,
  F12 screenshot, Esc quit";

pub struct DemoOptions {
    pub validation: bool,
    pub device: DeviceChoice,
    pub width: u32,
    pub height: u32,
    pub settings: Settings,
    pub scene: Scene,
    pub vsync: bool,
    /// Exit after this many frames.
    pub frames: Option<u64>,
    /// Write this PNG after the last frame (with `frames`).
    pub screenshot: Option<PathBuf>,
    /// Scripted resizes and a minimize/restore (for tests).
    pub resize_script: bool,
    /// Keys pressed one every 4 frames (for tests; `!` is F1).
    pub key_script: String,
    /// Start with the light animation paused.
    pub paused: bool,
    /// After the last frame, show every debug view once and write each to DIR/<view>.png.
    pub view_screenshots: Option<PathBuf>,
    /// Show the control and profiling overlay.
    pub overlay: bool,
    /// Screenshots include the overlay.
    pub screenshot_overlay: bool,
    /// Scripted clicks: (widget label, frame).
    pub click_script: Vec<(String, u64)>,
    /// The random lights of `--lights` (count, seed): the overlay's light slider starts there.
    pub random_lights: (usize, u64),
}

/// Parses `--click-script`: `LABEL@FRAME` items separated by commas.
pub fn parse_click_script(text: &str) -> Result<Vec<(String, u64)>> {
    text.split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            let (label, frame) = t.rsplit_once('@').with_context(|| format!("click {t:?}: use LABEL@FRAME"))?;
            Ok((label.trim().to_string(), frame.trim().parse().with_context(|| format!("click {t:?}: frame"))?))
        })
        .collect()
}

/// Runs the demo until the window closes (or `frames` have been drawn).
pub fn run(opts: DemoOptions) -> Result<()> {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        bail!("no display: neither DISPLAY nor WAYLAND_DISPLAY is set; render headless instead with `vkdefer render --out frame.png`");
    }
    let event_loop = EventLoop::new().map_err(|e| {
        anyhow!("cannot open the display ({e}); render headless instead with `vkdefer render --out frame.png`")
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App { opts, state: None, error: None };
    event_loop.run_app(&mut app).map_err(|e| anyhow!("event loop: {e}"))?;
    if let Some(s) = &app.state {
        s.print_summary();
    }
    let validation_messages = app.state.as_ref().map(|s| s.device.instance().messages().clone());
    drop(app.state.take());
    if let Some(e) = app.error {
        return Err(e);
    }
    if let Some(log) = validation_messages {
        let msgs = log.messages();
        if !msgs.is_empty() {
            for m in &msgs {
                eprintln!("validation: {m}");
            }
            bail!("validation reported {} message(s)", msgs.len());
        }
    }
    Ok(())
}

struct App {
    opts: DemoOptions,
    state: Option<State>,
    error: Option<anyhow::Error>,
}

struct FrameSync {
    ctx: CommandContext,
    image_available: Semaphore,
}

/// Field order is drop order: GPU users first, then the swapchain, surface, device, window.
struct State {
    /// The overlay's egui renderer allocates from the device's allocator: dropped first.
    overlay: Option<Overlay>,
    frames: Vec<FrameSync>,
    renderer: Renderer,
    swapchain: Option<Swapchain>,
    surface: Arc<Surface>,
    device: Arc<Device>,
    window: Arc<Window>,
    camera: FlyCamera,
    keys: HashSet<KeyCode>,
    looking: bool,
    shift: bool,
    paused: bool,
    needs_recreate: bool,
    frame: u64,
    last: Instant,
    title_at: Instant,
    title_frames: u32,
    light_time: f32,
    base_lights: Vec<vkdefer::scene::Light>,
    /// The whole scene (meshes and textures), for rebuilding the renderer with new settings;
    /// the renderer keeps only its camera and lights.
    scene: Scene,
    /// Set by the resize script while the window is minimized.
    minimized_at: Option<Instant>,
    /// Copy the next presented image to this PNG.
    pending_shot: Option<PathBuf>,
    /// Debug views still to capture (with `view_screenshots`).
    view_queue: Vec<DebugView>,
    /// Whether each frame slot has a submitted frame whose timestamps can be read.
    slot_written: [bool; FRAMES_IN_FLIGHT],
    /// GPU milliseconds summed since the title was last updated, and their frame count.
    gpu_ms: (f64, u32),
    /// Every frame's GPU milliseconds and when the first frame started, for the exit summary.
    gpu_all: Vec<f64>,
    started: Option<Instant>,
    /// The last completed frame's stats (the overlay shows them).
    last_stats: Option<FrameStats>,
    /// Screenshots include the overlay.
    screenshot_overlay: bool,
    /// Scene lights without the random ones, and the random lights' count and seed.
    fixed_lights: Vec<vkdefer::scene::Light>,
    random_lights: (usize, u64),
}

impl App {
    fn init(&mut self, el: &ActiveEventLoop) -> Result<()> {
        let o = &self.opts;
        let attrs =
            Window::default_attributes().with_title("vkdefer").with_inner_size(PhysicalSize::new(o.width, o.height));
        let window = Arc::new(
            el.create_window(attrs)
                .map_err(|e| anyhow!("cannot create a window ({e}); render headless instead with `vkdefer render`"))?,
        );
        let display = el.display_handle().map_err(|e| anyhow!("display handle: {e}"))?.as_raw();
        let exts = ash_window::enumerate_required_extensions(display).context("surface extensions")?;
        // SAFETY: ash-window returns pointers to static NUL-terminated extension names.
        let exts: Vec<&'static std::ffi::CStr> = exts.iter().map(|&p| unsafe { std::ffi::CStr::from_ptr(p) }).collect();
        let instance = Instance::new(&InstanceDesc {
            validation: InstanceDesc::validation_from_env(o.validation),
            extensions: exts,
        })?;
        let wh = window.window_handle().map_err(|e| anyhow!("window handle: {e}"))?.as_raw();
        // SAFETY: the window outlives the surface (State drops the surface before the window).
        let surface = Arc::new(unsafe { Surface::new(&instance, display, wh) }?);
        let device = Device::new(instance, &o.device, &[ash::khr::swapchain::NAME])?;
        if !surface.supports(&device) {
            bail!("{} cannot present to this window", device.info.name);
        }
        let probe =
            Swapchain::new(&device, &surface, vk::Extent2D { width: o.width, height: o.height }, o.vsync, None)?;
        let renderer = Renderer::with_output(
            &device,
            &o.settings,
            &o.scene,
            Output::Swapchain { format: probe.format },
            FRAMES_IN_FLIGHT,
        )?;
        let probe_format = probe.format;
        drop(probe);
        let mut frames = Vec::new();
        for i in 0..FRAMES_IN_FLIGHT {
            frames.push(FrameSync {
                ctx: CommandContext::new(&device, &format!("frame {i}"))?,
                image_available: Semaphore::new(&device, &format!("image available {i}"))?,
            });
        }
        let overlay = if o.overlay {
            Some(Overlay::new(&device, &window, probe_format, FRAMES_IN_FLIGHT, o.random_lights.0, true)?)
        } else {
            None
        };
        eprintln!("demo: {} on {}; {KEYS}", window.inner_size().width, device.info.name);
        let mut fixed_lights = o.scene.lights.clone();
        fixed_lights.truncate(fixed_lights.len().saturating_sub(o.random_lights.0));
        let camera = FlyCamera::from_camera(&o.scene.camera);
        self.state = Some(State {
            overlay,
            frames,
            renderer,
            swapchain: None,
            surface,
            device,
            window,
            camera,
            keys: HashSet::new(),
            looking: false,
            shift: false,
            paused: false,
            needs_recreate: true,
            frame: 0,
            last: Instant::now(),
            title_at: Instant::now(),
            title_frames: 0,
            light_time: 0.0,
            base_lights: o.scene.lights.clone(),
            scene: o.scene.clone(),
            minimized_at: None,
            pending_shot: None,
            slot_written: [false; FRAMES_IN_FLIGHT],
            gpu_ms: (0.0, 0),
            gpu_all: Vec::new(),
            started: None,
            last_stats: None,
            screenshot_overlay: o.screenshot_overlay,
            fixed_lights,
            random_lights: o.random_lights,
            // Every view (the complex-pixel view only when MSAA is on: it would switch MSAA on
            // for the views captured after it).
            view_queue: if o.view_screenshots.is_some() {
                DebugView::ALL.into_iter().filter(|&v| v != DebugView::Complex || o.settings.msaa > 1).collect()
            } else {
                Vec::new()
            },
        });
        if let Some(s) = &mut self.state {
            s.paused = self.opts.paused;
        }
        Ok(())
    }
}

impl State {
    fn recreate(&mut self, vsync: bool) -> Result<bool> {
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false);
        }
        self.device.wait_idle()?;
        let old = self.swapchain.take();
        let sc = Swapchain::new(
            &self.device,
            &self.surface,
            vk::Extent2D { width: size.width, height: size.height },
            vsync,
            old.as_ref(),
        )?;
        drop(old);
        if sc.extent.width == 0 || sc.extent.height == 0 {
            return Ok(false);
        }
        let views: Vec<vk::ImageView> = sc.views.iter().map(|v| v.raw).collect();
        self.renderer.attach_swapchain(sc.extent, &views)?;
        if let Some(o) = &mut self.overlay {
            o.attach(sc.extent, &views)?;
        }
        self.swapchain = Some(sc);
        self.needs_recreate = false;
        Ok(true)
    }

    fn animate(&mut self, dt: f32) {
        if !self.paused {
            self.light_time += dt;
        }
        let t = self.light_time;
        let scene = self.renderer.scene_mut();
        for (i, (l, base)) in scene.lights.iter_mut().zip(&self.base_lights).enumerate() {
            let phase = i as f32 * 0.7;
            // Zero at t = 0: a paused demo shows the scene exactly as given.
            let offset =
                glam::Vec3::new((t * 0.6 + phase).sin() - phase.sin(), 0.0, (t * 0.5 + phase).cos() - phase.cos())
                    * 0.6;
            match (&mut l.kind, &base.kind) {
                (LightKind::Point { position, .. }, LightKind::Point { position: p0, .. }) => *position = *p0 + offset,
                (LightKind::Spot { position, .. }, LightKind::Spot { position: p0, .. }) => *position = *p0 + offset,
                _ => {}
            }
        }
    }

    /// Draws one frame; returns false when nothing was drawn (minimized or outdated).
    fn draw(&mut self, vsync: bool) -> Result<bool> {
        let slot = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        self.frames[slot].ctx.wait()?;
        if self.slot_written[slot] {
            // The slot's previous frame is complete: its timestamps and meter are ready.
            self.renderer.meter_exposure(slot, Some((Instant::now() - self.last).as_secs_f32().min(0.1)));
            if let Some(st) = self.renderer.slot_stats(slot)? {
                self.gpu_ms.0 += st.gpu_total_ms;
                self.gpu_ms.1 += 1;
                self.gpu_all.push(st.gpu_total_ms);
                self.last_stats = Some(st);
            }
        }
        if let Some(o) = &mut self.overlay {
            o.after_fence(slot);
        }
        if self.needs_recreate && !self.recreate(vsync)? {
            return Ok(false);
        }
        let now = Instant::now();
        let dt = (now - self.last).as_secs_f32().min(0.1);
        self.last = now;
        let m = Moves {
            forward: self.key(KeyCode::KeyW) - self.key(KeyCode::KeyS),
            right: self.key(KeyCode::KeyD) - self.key(KeyCode::KeyA),
            up: self.key(KeyCode::KeyE) - self.key(KeyCode::KeyQ),
            fast: self.shift,
        };
        self.camera.update(m, dt);
        self.animate(dt);
        self.renderer.scene_mut().camera = self.camera.camera();
        if self.overlay.as_ref().is_some_and(|o| o.visible) {
            let gpu = self.last_stats.as_ref().map_or(0.0, |s| s.gpu_total_ms as f32);
            let snap = self.snapshot();
            let o = self.overlay.as_mut().expect("visible");
            o.push_frame_time(dt * 1000.0, gpu);
            let actions = o.build(&self.window, &snap, slot)?;
            for a in actions {
                self.apply(a)?;
            }
            if self.needs_recreate && !self.recreate(vsync)? {
                return Ok(false);
            }
        }

        let sc = self.swapchain.as_ref().expect("recreated");
        let index = match sc.acquire(self.frames[slot].image_available.raw)? {
            Acquired::Outdated => {
                self.needs_recreate = true;
                return Ok(false);
            }
            Acquired::Image { index, suboptimal } => {
                self.needs_recreate |= suboptimal;
                index
            }
        };
        self.renderer.prepare_frame(slot)?;
        let f = &mut self.frames[slot];
        let enc = f.ctx.begin()?;
        self.renderer.record_frame(&enc, slot, index as usize);
        let sc = self.swapchain.as_ref().expect("recreated");
        let overlay = self.overlay.as_mut().filter(|o| o.visible);
        let with_overlay = self.screenshot_overlay && overlay.is_some();
        let mut shot = None;
        if !with_overlay {
            if let Some(path) = self.pending_shot.take() {
                shot = Some((path, record_image_copy(&self.device, &enc, sc, index)?));
            }
        }
        if let Some(o) = overlay {
            o.record(&enc, slot, index as usize)?;
            if with_overlay {
                if let Some(path) = self.pending_shot.take() {
                    shot = Some((path, record_image_copy(&self.device, &enc, sc, index)?));
                }
            }
            if shot.is_some() {
                if let Some([x0, y0, x1, y1]) = o.panel {
                    eprintln!("demo: overlay panel {x0} {y0} {x1} {y1}");
                }
            }
        }
        self.slot_written[slot] = true;
        self.started.get_or_insert_with(Instant::now);
        f.ctx.submit(
            &[(f.image_available.raw, vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)],
            &[sc.render_finished[index as usize]],
        )?;
        self.needs_recreate |= sc.present(index)?;
        if let Some((path, buffer)) = shot {
            f.ctx.wait()?;
            save_bgra_or_rgba(&buffer, sc.format, sc.extent, &path)?;
            eprintln!("demo: wrote {}", path.display());
        }
        self.frame += 1;
        self.title_frames += 1;
        let elapsed = self.title_at.elapsed().as_secs_f32();
        if elapsed >= 0.5 {
            let s = self.renderer.settings();
            let on = |b: bool| if b { "on" } else { "off" };
            self.window.set_title(&format!(
                "vkdefer | {:.1} fps | GPU {:.1} ms | view {:?} | {} | {:?} | {} lights | SSAO {} | bloom {} | \
                 exposure {:.2}{} | {:?} | {:?} | MSAA {}x | {}x{}",
                self.title_frames as f32 / elapsed,
                self.gpu_ms.0 / self.gpu_ms.1.max(1) as f64,
                s.debug_view,
                s.gbuffer.name(),
                s.light_volumes,
                self.renderer.scene().lights.len(),
                on(s.ssao.enabled),
                on(s.bloom.enabled),
                self.renderer.exposure(),
                if s.auto_exposure { " (auto)" } else { "" },
                s.tonemap,
                s.aa,
                s.msaa,
                sc.extent.width,
                sc.extent.height
            ));
            self.title_at = Instant::now();
            self.title_frames = 0;
            self.gpu_ms = (0.0, 0);
        }
        Ok(true)
    }

    /// What the overlay shows this frame.
    fn snapshot(&self) -> Snapshot {
        let st = self.last_stats.clone().unwrap_or_default();
        let extent = self.swapchain.as_ref().map_or(vk::Extent2D::default(), |s| s.extent);
        let s = self.renderer.settings();
        let traffic = self.last_stats.as_ref().filter(|_| s.counters).map(|st| {
            use vkdefer::profile::{estimate, Model};
            let counts = vkdefer::profile::FrameCounts::measured(st, extent.width, extent.height, s.renderer);
            let plan = self.renderer.plan();
            let imm = estimate(plan, extent.width, extent.height, &counts, Model::Immediate, false);
            let tiled = estimate(plan, extent.width, extent.height, &counts, Model::TILED, false);
            (imm.total_bytes, tiled.total_bytes, tiled.fits_tile)
        });
        Snapshot {
            settings: s.clone(),
            pass_ms: st.gpu_ms.clone(),
            gpu_total_ms: st.gpu_total_ms,
            lights: self.renderer.scene().lights.len(),
            shaded_fragments: st.shaded_fragments,
            traffic,
            camera: self.renderer.scene().camera,
            fly_speed: self.camera.speed,
            exposure: self.renderer.exposure(),
            extent,
            auto_exposure_supported: self.device.caps.fragment_stores,
            msaa_counts: self.msaa_counts(),
            overlay_ms: self.overlay.as_ref().and_then(Overlay::median_ms),
        }
    }

    /// Applies a change asked for in the overlay.
    fn apply(&mut self, a: Action) -> Result<()> {
        match a {
            Action::Settings(settings, what) => self.rebuild(settings, &what)?,
            Action::View(v) => self.set_view(v)?,
            Action::Tonemap(t) => {
                self.renderer.set_tonemap(t);
                eprintln!("demo: tonemap {t:?}");
            }
            Action::Exposure(e) => self.renderer.set_exposure(e),
            Action::LightVolumes(m) => {
                self.renderer.set_light_volumes(m);
                eprintln!("demo: light volumes {m:?}");
            }
            Action::RandomLights(n) => {
                let mut lights = self.fixed_lights.clone();
                lights.extend(vkdefer::scene::builtin::random_lights(n, self.random_lights.1));
                self.random_lights.0 = n;
                self.base_lights = lights.clone();
                self.renderer.scene_mut().lights = lights;
                self.animate(0.0);
                eprintln!("demo: {n} random lights");
            }
            Action::CopyCamera => {
                let c = self.renderer.scene().camera;
                let v = |p: glam::Vec3| format!("[{:.3}, {:.3}, {:.3}]", p.x, p.y, p.z);
                println!(
                    "[camera]\nposition = {}\ntarget = {}\nfov = {:.1}\nnear = {:.3}",
                    v(c.position),
                    v(c.target),
                    c.fov_y_deg,
                    c.near
                );
                eprintln!("demo: camera printed to stdout");
            }
        }
        Ok(())
    }

    /// One line on exit: frames, frames per second, median GPU frame time.
    fn print_summary(&self) {
        let Some(t0) = self.started else { return };
        let secs = t0.elapsed().as_secs_f64();
        let mut g = self.gpu_all.clone();
        g.sort_by(|a, b| a.total_cmp(b));
        let median = g.get(g.len() / 2).copied().unwrap_or(0.0);
        eprintln!(
            "demo: {} frames in {secs:.1} s: {:.2} fps, median GPU frame {median:.1} ms",
            self.frame,
            self.frame as f64 / secs.max(1e-9)
        );
        if let Some(ms) = self.overlay.as_ref().and_then(Overlay::median_ms) {
            eprintln!("demo: overlay pass median GPU {ms:.3} ms");
        }
        let s = self.renderer.settings();
        eprintln!(
            "demo: final settings: preset {} ssao {} bloom {} fxaa {} bulbs {} lights {} shadows {} msaa {}",
            s.gbuffer.name(),
            s.ssao.enabled,
            s.bloom.enabled,
            s.aa == Antialias::Fxaa,
            s.bulbs,
            self.renderer.scene().lights.len(),
            s.shadows.enabled,
            s.msaa
        );
    }

    /// What a pressed key does (`repeat`: held down); Escape is handled by the event loop.
    fn press(&mut self, code: KeyCode, repeat: bool) -> Result<()> {
        match code {
            KeyCode::KeyR => self.camera.reset(),
            KeyCode::F1 if !repeat => {
                if let Some(o) = &mut self.overlay {
                    o.visible = !o.visible;
                    eprintln!("demo: overlay {}", if o.visible { "shown" } else { "hidden" });
                } else {
                    eprintln!("demo: the overlay is off (--overlay on)");
                }
            }
            KeyCode::Space => self.paused = !self.paused,
            KeyCode::F12 if !repeat => {
                let secs = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_secs())
                    .unwrap_or(0);
                self.pending_shot = Some(PathBuf::from(format!("vkdefer-{secs}.png")));
            }
            KeyCode::Tab => {
                let v = self.renderer.settings().debug_view.next();
                self.set_view(v)?;
            }
            KeyCode::KeyO if !repeat => {
                if self.renderer.settings().renderer == vkdefer::render::RendererKind::Forward {
                    eprintln!("demo: SSAO needs the deferred renderer");
                } else {
                    self.toggle("SSAO", |st| &mut st.ssao.enabled)?;
                }
            }
            KeyCode::KeyB if !repeat => self.toggle("bloom", |st| &mut st.bloom.enabled)?,
            KeyCode::KeyL if !repeat => self.toggle("light bulbs", |st| &mut st.bulbs)?,
            KeyCode::KeyH if !repeat => self.toggle("shadows", |st| &mut st.shadows.enabled)?,
            KeyCode::KeyX if !repeat => {
                if self.device.caps.fragment_stores {
                    self.toggle("auto exposure", |st| &mut st.auto_exposure)?;
                } else {
                    eprintln!("demo: auto exposure needs fragmentStoresAndAtomics");
                }
            }
            KeyCode::KeyT if !repeat => {
                use vkdefer::render::Tonemap;
                let t = match self.renderer.settings().tonemap {
                    Tonemap::Aces => Tonemap::Reinhard,
                    Tonemap::Reinhard => Tonemap::None,
                    Tonemap::None => Tonemap::Aces,
                };
                self.renderer.set_tonemap(t);
                eprintln!("demo: tonemap {t:?}");
            }
            KeyCode::BracketLeft | KeyCode::BracketRight => {
                let f = if code == KeyCode::BracketLeft { 0.8 } else { 1.25 };
                let e = (self.renderer.settings().exposure * f).clamp(1.0 / 64.0, 64.0);
                self.renderer.set_exposure(e);
            }
            KeyCode::KeyV => {
                let m = match self.renderer.settings().light_volumes {
                    LightVolumes::Stencil => LightVolumes::Backface,
                    LightVolumes::Backface => LightVolumes::Fullscreen,
                    LightVolumes::Fullscreen => LightVolumes::Clustered,
                    LightVolumes::Clustered => LightVolumes::Stencil,
                };
                self.renderer.set_light_volumes(m);
                eprintln!("demo: light volumes {m:?}");
            }
            KeyCode::KeyG if !repeat => {
                let all = Preset::ALL;
                let i = all.iter().position(|p| *p == self.renderer.settings().gbuffer).unwrap_or(0);
                let preset = all[(i + 1) % all.len()];
                let settings = Settings { gbuffer: preset, ..self.renderer.settings().clone() };
                self.rebuild(settings, &format!("G-buffer preset {}", preset.name()))?;
            }
            KeyCode::KeyM if !repeat => {
                let mut settings = self.renderer.settings().clone();
                settings.msaa = self.next_msaa(settings.msaa);
                if settings.debug_view.requirement(&settings).is_some() {
                    settings.debug_view = DebugView::Final;
                }
                let what = format!("MSAA {}x", settings.msaa);
                self.rebuild(settings, &what)?;
            }
            KeyCode::KeyF if !repeat => {
                let aa = match self.renderer.settings().aa {
                    Antialias::None => Antialias::Fxaa,
                    Antialias::Fxaa => Antialias::None,
                };
                let settings = Settings { aa, ..self.renderer.settings().clone() };
                self.rebuild(settings, &format!("anti-aliasing {aa:?}"))?;
            }
            code => {
                if let Some(v) = digit_view(code) {
                    self.set_view(v)?;
                }
            }
        }
        Ok(())
    }

    /// Shows debug view `v`, first switching on the effect it shows (SSAO, bloom).
    fn set_view(&mut self, v: DebugView) -> Result<()> {
        let mut settings = self.renderer.settings().clone();
        if v.requirement(&settings).is_some() {
            match v {
                DebugView::Ao if settings.renderer == vkdefer::render::RendererKind::Deferred => {
                    settings.ssao.enabled = true
                }
                DebugView::Bloom => settings.bloom.enabled = true,
                DebugView::Complex if settings.renderer == vkdefer::render::RendererKind::Deferred => {
                    settings.msaa = self.next_msaa(1)
                }
                DebugView::ShadowCascades | DebugView::ShadowAtlas
                    if settings.renderer == vkdefer::render::RendererKind::Deferred =>
                {
                    settings.shadows.enabled = true
                }
                _ => {
                    eprintln!("demo: {}", v.requirement(&settings).unwrap_or_default());
                    return Ok(());
                }
            }
            settings.debug_view = v;
            return self.rebuild(settings, &format!("view {v:?} (its effect switched on)"));
        }
        self.renderer.set_debug_view(v);
        Ok(())
    }

    /// Rebuilds with the on/off setting `flag` (called `name`) flipped; a debug view that
    /// needs what was switched off falls back to the final image.
    fn toggle(&mut self, name: &str, flag: fn(&mut Settings) -> &mut bool) -> Result<()> {
        let mut settings = self.renderer.settings().clone();
        let on = flag(&mut settings);
        *on = !*on;
        let what = format!("{name} {}", if *on { "on" } else { "off" });
        if settings.debug_view.requirement(&settings).is_some() {
            settings.debug_view = DebugView::Final;
        }
        self.rebuild(settings, &what)
    }

    /// The MSAA sample counts the device allows for the multisampled attachments (the
    /// accumulation's and depth's formats; lavapipe: 1 and 4), 1 always.
    fn msaa_counts(&self) -> Vec<u32> {
        use vk::ImageUsageFlags as U;
        let colour =
            self.device.sample_counts(vk::Format::R16G16B16A16_SFLOAT, U::COLOR_ATTACHMENT | U::INPUT_ATTACHMENT);
        let depth =
            self.device.sample_counts(self.device.depth_format, U::DEPTH_STENCIL_ATTACHMENT | U::INPUT_ATTACHMENT);
        vkdefer::settings::MSAA_COUNTS
            .into_iter()
            .filter(|&n| {
                let f = vk::SampleCountFlags::from_raw(n);
                n == 1 || (colour.contains(f) && depth.contains(f) && self.device.caps.sample_rate_shading)
            })
            .collect()
    }

    /// The allowed sample count after `current`, cycling.
    fn next_msaa(&self, current: u32) -> u32 {
        let counts = self.msaa_counts();
        counts.iter().copied().find(|&n| n > current).unwrap_or(1)
    }

    fn key(&self, k: KeyCode) -> f32 {
        self.keys.contains(&k) as u8 as f32
    }

    /// Rebuilds the renderer with another G-buffer preset, keeping scene, camera and view.
    /// Rebuilds the renderer with new settings (preset, anti-aliasing), keeping scene, camera
    /// and view; `what` says what changed.
    fn rebuild(&mut self, settings: Settings, what: &str) -> Result<()> {
        self.device.wait_idle()?;
        let format = self.swapchain.as_ref().map(|s| s.format).unwrap_or(vk::Format::B8G8R8A8_SRGB);
        let mut scene = self.scene.clone();
        scene.camera = self.renderer.scene().camera;
        scene.lights = self.renderer.scene().lights.clone();
        self.renderer =
            Renderer::with_output(&self.device, &settings, &scene, Output::Swapchain { format }, FRAMES_IN_FLIGHT)?;
        self.slot_written = [false; FRAMES_IN_FLIGHT];
        self.needs_recreate = true;
        eprintln!("demo: {what}");
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.state.is_none() {
            if let Err(e) = self.init(el) {
                self.error = Some(e);
                el.exit();
            }
        }
    }

    fn device_event(&mut self, _el: &ActiveEventLoop, _id: winit::event::DeviceId, event: DeviceEvent) {
        if let (Some(s), DeviceEvent::MouseMotion { delta }) = (self.state.as_mut(), event) {
            if s.looking {
                s.camera.look(delta.0 as f32, delta.1 as f32);
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(s) = self.state.as_mut() else { return };
        // egui sees every event; the demo skips the ones it wants (pointer over the panel,
        // a focused text field). F1 always reaches the demo.
        let f1 = matches!(&event, WindowEvent::KeyboardInput { event: k, .. } if k.physical_key == PhysicalKey::Code(KeyCode::F1));
        let released = matches!(&event, WindowEvent::KeyboardInput { event: k, .. } if k.state == ElementState::Released)
            || matches!(&event, WindowEvent::MouseInput { state: ElementState::Released, .. });
        if let Some(o) = &mut s.overlay {
            if o.on_event(&s.window, &event) && !f1 && !released {
                return;
            }
        }
        let result: Result<()> = (|| {
            match event {
                WindowEvent::CloseRequested => el.exit(),
                WindowEvent::Resized(_) | WindowEvent::ScaleFactorChanged { .. } => s.needs_recreate = true,
                WindowEvent::ModifiersChanged(m) => s.shift = m.state().shift_key(),
                WindowEvent::MouseInput { state, button: MouseButton::Right, .. } => {
                    s.looking = state == ElementState::Pressed
                }
                WindowEvent::MouseWheel { delta, .. } => s.camera.scroll(match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                }),
                WindowEvent::KeyboardInput { event, .. } => {
                    if let PhysicalKey::Code(code) = event.physical_key {
                        if event.state == ElementState::Pressed {
                            s.keys.insert(code);
                            match code {
                                KeyCode::Escape => el.exit(),
                                code => s.press(code, event.repeat)?,
                            }
                        } else {
                            s.keys.remove(&code);
                        }
                    }
                }
                WindowEvent::RedrawRequested => {
                    let size = s.window.inner_size();
                    if size.width == 0 || size.height == 0 {
                        // Minimized: wait for the next event instead of spinning.
                        el.set_control_flow(ControlFlow::WaitUntil(
                            Instant::now() + std::time::Duration::from_millis(100),
                        ));
                        return Ok(());
                    }
                    el.set_control_flow(ControlFlow::Poll);
                    s.draw(self.opts.vsync)?;
                    if self.opts.resize_script {
                        script_step(s);
                    }
                    if s.frame % 4 == 0 {
                        let i = (s.frame / 4) as usize;
                        if let Some(code) = self.opts.key_script.chars().nth(i.wrapping_sub(1)).and_then(script_key) {
                            s.press(code, false)?;
                        }
                    }
                    for (label, at) in &self.opts.click_script {
                        script_click(s, label, *at)?;
                    }
                    if let Some(n) = self.opts.frames {
                        if s.frame + 1 == n {
                            // The next frame is the last one: capture what it presents.
                            s.pending_shot = self.opts.screenshot.clone();
                        } else if s.frame >= n {
                            match (s.view_queue.pop(), &self.opts.view_screenshots) {
                                (Some(v), Some(dir)) => {
                                    s.set_view(v)?;
                                    s.pending_shot = Some(dir.join(format!("{}.png", view_name(v))));
                                }
                                _ => el.exit(),
                            }
                        }
                    }
                }
                _ => {}
            }
            Ok(())
        })();
        if let Err(e) = result {
            self.error = Some(e);
            el.exit();
        }
    }

    fn about_to_wait(&mut self, _el: &ActiveEventLoop) {
        if let Some(s) = &mut self.state {
            if s.minimized_at.is_some_and(|t| t.elapsed().as_millis() > 300) {
                s.window.set_minimized(false);
                s.minimized_at = None;
            }
            s.window.request_redraw();
        }
    }
}

/// Scripted window changes for the demo test: small, tiny, back, minimize, restore.
fn script_step(s: &mut State) {
    let sizes = [(6, (320, 200)), (12, (64, 48)), (18, (1, 1)), (24, (640, 400))];
    for (at, (w, h)) in sizes {
        if s.frame == at {
            let _ = s.window.request_inner_size(PhysicalSize::new(w, h));
        }
    }
    if s.frame == 30 && s.minimized_at.is_none() {
        s.window.set_minimized(true);
        s.minimized_at = Some(Instant::now());
    }
}

/// A scripted click on the overlay widget `label` at frame `at`: the pointer moves there
/// and presses, the next frame it releases; egui reads these as it reads winit's events.
fn script_click(s: &mut State, label: &str, at: u64) -> Result<()> {
    let Some(o) = s.overlay.as_mut() else { bail!("--click-script needs the overlay") };
    if s.frame != at && s.frame != at + 1 {
        return Ok(());
    }
    let pressed = s.frame == at;
    let pos = match o.pressed_at.take() {
        Some(pos) if !pressed => pos,
        _ => {
            let Some(rect) = o.widgets.iter().find(|(l, _)| l == label).map(|(_, r)| *r) else {
                bail!("no overlay widget {label:?} (have: {:?})", o.widgets.iter().map(|(l, _)| l).collect::<Vec<_>>())
            };
            rect.left_center() + egui::vec2(8.0, 0.0)
        }
    };
    if pressed {
        o.pressed_at = Some(pos);
        o.injected.push(egui::Event::PointerMoved(pos));
        eprintln!("demo: click {label} at {:.0},{:.0}", pos.x, pos.y);
    }
    o.injected.push(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    });
    Ok(())
}

/// The key a `--key-script` character stands for.
fn script_key(c: char) -> Option<KeyCode> {
    use KeyCode as K;
    const LETTERS: [KeyCode; 26] = [
        K::KeyA,
        K::KeyB,
        K::KeyC,
        K::KeyD,
        K::KeyE,
        K::KeyF,
        K::KeyG,
        K::KeyH,
        K::KeyI,
        K::KeyJ,
        K::KeyK,
        K::KeyL,
        K::KeyM,
        K::KeyN,
        K::KeyO,
        K::KeyP,
        K::KeyQ,
        K::KeyR,
        K::KeyS,
        K::KeyT,
        K::KeyU,
        K::KeyV,
        K::KeyW,
        K::KeyX,
        K::KeyY,
        K::KeyZ,
    ];
    const DIGITS: [KeyCode; 10] =
        [K::Digit0, K::Digit1, K::Digit2, K::Digit3, K::Digit4, K::Digit5, K::Digit6, K::Digit7, K::Digit8, K::Digit9];
    match c {
        'A'..='Z' => Some(LETTERS[c as usize - 'A' as usize]),
        '0'..='9' => Some(DIGITS[c as usize - '0' as usize]),
        '-' => Some(K::Minus),
        '!' => Some(K::F1),
        '[' => Some(K::BracketLeft),
        ']' => Some(K::BracketRight),
        _ => None,
    }
}

fn digit_view(code: KeyCode) -> Option<DebugView> {
    let digits = [
        KeyCode::Digit1,
        KeyCode::Digit2,
        KeyCode::Digit3,
        KeyCode::Digit4,
        KeyCode::Digit5,
        KeyCode::Digit6,
        KeyCode::Digit7,
        KeyCode::Digit8,
        KeyCode::Digit9,
        KeyCode::Digit0,
        KeyCode::Minus,
    ];
    digits.iter().position(|d| *d == code).map(|i| DebugView::ALL[i])
}

/// The view's command-line name (`light-volumes`), used for file names.
pub fn view_name(v: DebugView) -> String {
    vkdefer::settings::Choice::name(v).to_owned()
}

/// Records a copy of swapchain image `index` (which the scene render pass left in
/// PRESENT_SRC_KHR) into a new host-visible buffer, and puts the image back for present.
fn record_image_copy(device: &Arc<Device>, enc: &Encoder, sc: &Swapchain, index: u32) -> Result<Buffer> {
    let (w, h) = (sc.extent.width, sc.extent.height);
    let size = w as u64 * h as u64 * 4;
    let buffer = Buffer::new(device, size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, "screenshot")?;
    use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
    let image = sc.images[index as usize];
    let range = vkdefer::vk::color_levels(0, 1);
    let to_src = image_barrier(
        image,
        range,
        (L::PRESENT_SRC_KHR, L::TRANSFER_SRC_OPTIMAL),
        (A::COLOR_ATTACHMENT_WRITE, A::TRANSFER_READ),
    );
    // Back for present, or for the overlay pass, which loads the image at COLOR_ATTACHMENT_OUTPUT.
    let back = image_barrier(
        image,
        range,
        (L::TRANSFER_SRC_OPTIMAL, L::PRESENT_SRC_KHR),
        (A::TRANSFER_READ, A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE),
    );
    let host = vk::MemoryBarrier::default().src_access_mask(A::TRANSFER_WRITE).dst_access_mask(A::HOST_READ);
    // The image was rendered by this command buffer and is presented only after it completes;
    // the swapchain has TRANSFER_SRC usage.
    enc.barrier(S::COLOR_ATTACHMENT_OUTPUT | S::TRANSFER, S::TRANSFER, &[], &[to_src]);
    enc.copy_image_to_buffer(image, vk::ImageAspectFlags::COLOR, sc.extent, &buffer);
    enc.barrier(S::TRANSFER, S::COLOR_ATTACHMENT_OUTPUT | S::HOST, &[host], &[back]);
    Ok(buffer)
}

/// Writes a copied swapchain image as an RGBA PNG.
fn save_bgra_or_rgba(buffer: &Buffer, format: vk::Format, extent: vk::Extent2D, path: &std::path::Path) -> Result<()> {
    let bytes = buffer.mapped().context("screenshot memory is not host-visible")?;
    let mut rgba = bytes[..(extent.width * extent.height * 4) as usize].to_vec();
    if matches!(format, vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM) {
        for px in rgba.chunks_exact_mut(4) {
            px.swap(0, 2);
        }
    }
    let img = image::RgbaImage::from_raw(extent.width, extent.height, rgba).context("screenshot size")?;
    img.save(path).with_context(|| format!("cannot write {}", path.display()))
}
