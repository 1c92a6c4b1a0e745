//! `vkdefer demo`: the windowed demo (winit 0.30 + swapchain), fly camera, screenshots.
//!
//! Two frames in flight: each slot has its own command buffer, fence, acquire semaphore and
//! frame uniforms; the semaphore signalled for present belongs to the swapchain image.
//! Resizes, `ERROR_OUT_OF_DATE_KHR` and `SUBOPTIMAL_KHR` recreate the swapchain and every
//! size-dependent target after the GPU is idle; a zero-sized (minimized) window waits for
//! events instead of rendering.

mod camera;

use anyhow::{anyhow, bail, Context as _, Result};
use ash::vk;
use camera::{FlyCamera, Moves};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use vkdefer::render::{Output, Renderer, Settings};
use vkdefer::scene::{LightKind, Scene};
use vkdefer::vk::{
    Acquired, CommandContext, Device, DeviceChoice, Instance, InstanceDesc, Semaphore, Surface, Swapchain,
};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{DeviceEvent, ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

const FRAMES_IN_FLIGHT: usize = 2;

pub const KEYS: &str =
    "keys: WASD move, Q/E down/up, right mouse drag look, scroll speed, Shift faster, R reset camera, \
Space pause lights, F12 screenshot, Esc quit";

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
    /// Set by the resize script while the window is minimized.
    minimized_at: Option<Instant>,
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
        drop(probe);
        let mut frames = Vec::new();
        for i in 0..FRAMES_IN_FLIGHT {
            frames.push(FrameSync {
                ctx: CommandContext::new(&device, &format!("frame {i}"))?,
                image_available: Semaphore::new(&device, &format!("image available {i}"))?,
            });
        }
        eprintln!("demo: {} on {}; {KEYS}", window.inner_size().width, device.info.name);
        let camera = FlyCamera::from_camera(&o.scene.camera);
        self.state = Some(State {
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
            minimized_at: None,
        });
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
            let offset = glam::Vec3::new((t * 0.6 + phase).sin(), 0.0, (t * 0.5 + phase).cos()) * 0.6;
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
        let cmd = f.ctx.begin()?;
        self.renderer.record_frame(cmd, slot, index as usize);
        let sc = self.swapchain.as_ref().expect("recreated");
        f.ctx.submit(
            &[(f.image_available.raw, vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)],
            &[sc.render_finished[index as usize]],
        )?;
        self.needs_recreate |= sc.present(index)?;
        self.frame += 1;
        self.title_frames += 1;
        let elapsed = self.title_at.elapsed().as_secs_f32();
        if elapsed >= 0.5 {
            let s = self.renderer.settings();
            self.window.set_title(&format!(
                "vkdefer | {:.1} fps, {:.1} ms | {} | {:?} | {} lights | {}x{}",
                self.title_frames as f32 / elapsed,
                elapsed * 1e3 / self.title_frames as f32,
                s.gbuffer.name(),
                s.light_volumes,
                self.renderer.scene().lights.len(),
                sc.extent.width,
                sc.extent.height
            ));
            self.title_at = Instant::now();
            self.title_frames = 0;
        }
        Ok(true)
    }

    fn key(&self, k: KeyCode) -> f32 {
        self.keys.contains(&k) as u8 as f32
    }

    /// Renders the current view offscreen at the window size and writes a PNG.
    fn screenshot(&mut self, path: &std::path::Path) -> Result<()> {
        self.device.wait_idle()?;
        let size = self.swapchain.as_ref().map(|s| s.extent).unwrap_or(vk::Extent2D { width: 1, height: 1 });
        let mut r = Renderer::new(&self.device, self.renderer.settings(), self.renderer.scene())?;
        let frame = r.render(size.width, size.height)?;
        frame.image.save(path).with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("demo: wrote {}", path.display());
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
                                KeyCode::KeyR => s.camera.reset(),
                                KeyCode::Space => s.paused = !s.paused,
                                KeyCode::F12 if !event.repeat => {
                                    let name = format!(
                                        "vkdefer-{}.png",
                                        std::time::SystemTime::now()
                                            .duration_since(std::time::UNIX_EPOCH)
                                            .map(|d| d.as_secs())
                                            .unwrap_or(0)
                                    );
                                    s.screenshot(std::path::Path::new(&name))?;
                                }
                                _ => {}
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
                    if let Some(n) = self.opts.frames {
                        if s.frame >= n {
                            if let Some(p) = &self.opts.screenshot {
                                s.screenshot(p)?;
                            }
                            el.exit();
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
