//! `vkdefer demo`: the windowed demo (winit 0.30 + swapchain), fly camera, screenshots.
//!
//! Two frames in flight: each slot has its own command buffer, fence, acquire semaphore and
//! frame uniforms; the semaphore signalled for present belongs to the swapchain image.
//! Resizes, `ERROR_OUT_OF_DATE_KHR` and `SUBOPTIMAL_KHR` recreate the swapchain and every
//! size-dependent target after the GPU is idle; a zero-sized (minimized) window waits for
//! events instead of rendering.

mod camera;
mod dynres;
mod input;
mod overlay;
mod present;
mod screenshot;
mod script;

pub use input::KEYS;
pub use screenshot::view_name;
pub use script::parse_click_script;
use script::{script_click, script_key, script_step};

use anyhow::{anyhow, bail, Context as _, Result};
use ash::vk;
use camera::FlyCamera;
use overlay::Overlay;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use vkdefer::render::{DebugView, FrameStats, Output, Renderer, Settings, ShadowSize};
use vkdefer::scene::Scene;
use vkdefer::vk::{CommandContext, Device, DeviceChoice, Instance, InstanceDesc, Semaphore, Surface, Swapchain};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{DeviceEvent, ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

const FRAMES_IN_FLIGHT: usize = 2;

/// `demo --target-fps`: dynamic resolution's goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetFps {
    /// [`AUTO_CPU_FPS`] on a CPU device, off on a GPU.
    Auto,
    Off,
    Fps(f32),
}

/// `--target-fps auto` on a CPU device: what makes the fly camera usable.
pub const AUTO_CPU_FPS: f32 = 12.0;

impl TargetFps {
    /// The frames per second to hold on a device that is (`cpu`) or is not a CPU, if any.
    pub fn resolve(self, cpu: bool) -> Option<f32> {
        match self {
            TargetFps::Auto => cpu.then_some(AUTO_CPU_FPS),
            TargetFps::Off => None,
            TargetFps::Fps(f) => Some(f),
        }
    }
}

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
    /// A model file to load at a frame as if dropped on the window (for tests).
    pub drop_script: Option<(PathBuf, u64)>,
    /// Dynamic resolution towards this many frames per second.
    pub target_fps: TargetFps,
}

/// The views `--view-screenshots` captures: every one, but the complex-pixel view only when
/// MSAA is on and the motion view only with TAA (each would switch its effect on for the
/// views captured after it).
fn views_to_capture(s: &Settings) -> Vec<DebugView> {
    let taa = s.aa == vkdefer::render::Antialias::Taa;
    DebugView::ALL
        .into_iter()
        .filter(|&v| v != DebugView::Complex || s.msaa > 1)
        .filter(|&v| v != DebugView::Motion || taa)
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
    /// Nothing submitted since the device was last waited idle (a settings change then
    /// recreates the swapchain without a second wait).
    idle: bool,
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
    /// `--target-fps`: the render scale's controller.
    dynres: Option<dynres::DynamicResolution>,
    started: Option<Instant>,
    /// The last completed frame's stats (the overlay shows them).
    last_stats: Option<FrameStats>,
    /// Screenshots include the overlay.
    screenshot_overlay: bool,
    /// Scene lights without the random ones, and the random lights' count and seed.
    fixed_lights: Vec<vkdefer::scene::Light>,
    random_lights: (usize, u64),
    /// The shadow map size as chosen (`auto` is resolved for each window size in
    /// `recreate`; choosing a size in the overlay replaces it).
    shadow_size: ShadowSize,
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
        let mut settings = o.settings.clone();
        let target_fps = o.target_fps.resolve(device.info.kind == vk::PhysicalDeviceType::CPU);
        // Dynamic resolution needs a frame that can change its scale: TAA, or the upscale. It
        // starts at `dynres::START_SCALE` (a full-size first window would take seconds on a CPU).
        if target_fps.is_some() && settings.render_scale >= 1.0 {
            settings.aa = vkdefer::render::Antialias::Taa;
            settings.render_scale = dynres::START_SCALE;
        }
        if let Some(fps) = target_fps {
            eprintln!(
                "demo: dynamic resolution towards {fps} fps (--target-fps), from render scale {}",
                settings.render_scale
            );
        }
        settings.shadows.size = o.settings.shadows.size.for_frame(probe.extent.width, probe.extent.height);
        let renderer = Renderer::with_output(
            &device,
            &settings,
            &o.scene,
            Output::Swapchain { format: probe.format },
            FRAMES_IN_FLIGHT,
        )?;
        let renderer_scale = settings.render_scale;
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
            idle: false,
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
            dynres: target_fps.map(|fps| dynres::DynamicResolution::new(fps, renderer_scale)),
            started: None,
            last_stats: None,
            screenshot_overlay: o.screenshot_overlay,
            fixed_lights,
            random_lights: o.random_lights,
            shadow_size: o.settings.shadows.size,
            view_queue: if o.view_screenshots.is_some() { views_to_capture(&o.settings) } else { Vec::new() },
        });
        if let Some(s) = &mut self.state {
            s.paused = self.opts.paused;
        }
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
                WindowEvent::DroppedFile(path) => s.load_dropped(&path)?,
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
                    if let Some((path, at)) = &self.opts.drop_script {
                        if s.frame == *at {
                            s.load_dropped(path)?;
                        }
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
