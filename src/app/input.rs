//! What the keys and the overlay's actions do: camera, debug views, and the settings
//! changes that rebuild the renderer.

use super::overlay::Action;
use super::{State, FRAMES_IN_FLIGHT};
use anyhow::Result;
use ash::vk;
use std::path::PathBuf;
use vkdefer::render::{Antialias, DebugView, MsaaShading, Output, Preset, Renderer, Settings};
use vkdefer::settings::Choice as _;
use winit::keyboard::KeyCode;

pub const KEYS: &str =
    "keys: WASD move, Q/E down/up, right mouse drag look, scroll speed, Shift faster, R reset camera (and the TAA history),
  1 final image, 2 albedo, 3 normal, 4 material, 5 depth (linear), 6 position, 7 light accumulation (before tonemap),
  8 light volumes (wireframe), 9 light heat map (lights per pixel), 0 ambient occlusion (SSAO term),
  - bloom buffer, Tab next view (then MSAA complex pixels, shadow cascades, shadow atlas, motion; the AO, bloom, complex-pixel, shadow and motion views switch their effect on),
  O toggles SSAO, B toggles bloom, L toggles light bulbs, H toggles shadows, X toggles auto exposure, T next tonemap operator, [ and ] exposure down/up (compensation with auto),
  G next G-buffer preset, V next light-volume method, F next anti-aliasing (none, FXAA, TAA), M next MSAA sample count, N next MSAA shading (edges, all, list), Space pause lights, F1 shows/hides the overlay,
  F12 screenshot, Esc quit";

impl State {
    /// Applies a change asked for in the overlay.
    pub(super) fn apply(&mut self, a: Action) -> Result<()> {
        match a {
            Action::Settings(settings, what) => {
                if settings.shadows.size != self.renderer.settings().shadows.size {
                    self.shadow_size = settings.shadows.size; // chosen: no longer follows the window
                }
                self.rebuild(settings, &what)?
            }
            Action::View(v) => self.set_view(v)?,
            Action::Tonemap(t) => {
                self.renderer.set_tonemap(t);
                eprintln!("demo: tonemap {t:?}");
            }
            Action::Exposure(e) => self.renderer.set_exposure(e),
            Action::LightVolumes(m) => {
                self.renderer.set_light_volumes(m)?;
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

    /// What a pressed key does (`repeat`: held down); Escape is handled by the event loop.
    pub(super) fn press(&mut self, code: KeyCode, repeat: bool) -> Result<()> {
        match code {
            KeyCode::KeyR => {
                self.camera.reset();
                // A camera cut: the TAA history shows another view.
                self.renderer.reset_history();
            }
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
            code => match digit_view(code) {
                Some(v) => self.set_view(v)?,
                None => self.press_setting(code, repeat)?,
            },
        }
        Ok(())
    }

    /// The keys that switch or cycle a setting: the effects, tonemap, exposure, light
    /// volumes, G-buffer preset and anti-aliasing.
    fn press_setting(&mut self, code: KeyCode, repeat: bool) -> Result<()> {
        match code {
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
                let m = self.renderer.settings().light_volumes.next();
                self.renderer.set_light_volumes(m)?;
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
                if settings.msaa > 1 && settings.aa == Antialias::Taa {
                    settings.aa = Antialias::None; // TAA does not combine with MSAA
                }
                if settings.debug_view.requirement(&settings).is_some() {
                    settings.debug_view = DebugView::Final;
                }
                let what = format!("MSAA {}x", settings.msaa);
                self.rebuild(settings, &what)?;
            }
            KeyCode::KeyN if !repeat => {
                let settings = self.renderer.settings().clone();
                let order = [MsaaShading::Edges, MsaaShading::All, MsaaShading::List];
                let i = order.iter().position(|m| *m == settings.msaa_shading).unwrap_or(0);
                let msaa_shading = order[(i + 1) % order.len()];
                let what = format!("MSAA shading {}", msaa_shading);
                self.rebuild(Settings { msaa_shading, ..settings }, &what)?;
            }
            KeyCode::KeyF if !repeat => {
                let settings = next_aa(self.renderer.settings().clone());
                let aa = settings.aa;
                self.rebuild(settings, &format!("anti-aliasing {aa:?}"))?;
            }
            _ => {}
        }
        Ok(())
    }

    /// Shows debug view `v`, first switching on the effect it shows (SSAO, bloom).
    pub(super) fn set_view(&mut self, v: DebugView) -> Result<()> {
        let mut settings = self.renderer.settings().clone();
        if v.requirement(&settings).is_some() {
            match v {
                DebugView::Ao if settings.renderer == vkdefer::render::RendererKind::Deferred => {
                    settings.ssao.enabled = true
                }
                DebugView::Bloom => settings.bloom.enabled = true,
                DebugView::Complex if settings.renderer == vkdefer::render::RendererKind::Deferred => {
                    settings.msaa = self.next_msaa(1);
                    if settings.aa == Antialias::Taa {
                        settings.aa = Antialias::None; // TAA does not combine with MSAA
                    }
                }
                DebugView::ShadowCascades | DebugView::ShadowAtlas
                    if settings.renderer == vkdefer::render::RendererKind::Deferred =>
                {
                    settings.shadows.enabled = true
                }
                DebugView::Motion if settings.renderer == vkdefer::render::RendererKind::Deferred => {
                    (settings.aa, settings.msaa) = (Antialias::Taa, 1)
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
    pub(super) fn toggle(&mut self, name: &str, flag: fn(&mut Settings) -> &mut bool) -> Result<()> {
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
    pub(super) fn msaa_counts(&self) -> Vec<u32> {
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
    pub(super) fn next_msaa(&self, current: u32) -> u32 {
        let counts = self.msaa_counts();
        counts.iter().copied().find(|&n| n > current).unwrap_or(1)
    }

    pub(super) fn key(&self, k: KeyCode) -> f32 {
        self.keys.contains(&k) as u8 as f32
    }

    /// Rebuilds the renderer with another G-buffer preset, keeping scene, camera and view.
    /// Rebuilds the renderer with new settings (preset, anti-aliasing), keeping scene, camera
    /// and view; `what` says what changed.
    /// A model file dropped on the window (OBJ or glTF): shown on the default stage in place
    /// of the scene, seen from its framing camera, with the current settings and random
    /// lights. A file that cannot be loaded is reported and the scene is kept.
    pub(super) fn load_dropped(&mut self, path: &std::path::Path) -> Result<()> {
        let opts = vkdefer::scene::LoadOptions::default();
        let model = match vkdefer::scene::load_model(path, &opts) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("demo: cannot load the dropped file: {e}");
                return Ok(());
            }
        };
        for w in &model.warnings {
            eprintln!("warning: {}: {w}", path.display());
        }
        let mut scene = vkdefer::scene::builtin::stage_with_model(model, false);
        // As `--model` has it: the environment the scene had, else the staged one.
        scene.environment = match self.scene.environment.clone() {
            Some(e) => Some(e),
            None => vkdefer::scene::environment::staged().unwrap_or_else(|e| {
                eprintln!("warning: {e}; the dropped model is lit by the flat ambient light");
                None
            }),
        };
        self.fixed_lights = scene.lights.clone();
        scene.lights.extend(vkdefer::scene::builtin::random_lights(self.random_lights.0, self.random_lights.1));
        self.base_lights = scene.lights.clone();
        self.camera = super::FlyCamera::from_camera(&scene.camera);
        self.scene = scene;
        self.device.wait_idle()?;
        self.idle = true;
        let format = self.swapchain.as_ref().map(|s| s.format).unwrap_or(vk::Format::B8G8R8A8_SRGB);
        let settings = self.renderer.settings().clone();
        self.renderer = Renderer::with_output(
            &self.device,
            &settings,
            &self.scene,
            Output::Swapchain { format },
            FRAMES_IN_FLIGHT,
        )?;
        self.slot_written = [false; FRAMES_IN_FLIGHT];
        self.needs_recreate = true;
        eprintln!("demo: loaded {} ({} objects)", path.display(), self.scene.objects.len());
        Ok(())
    }

    pub(super) fn rebuild(&mut self, settings: Settings, what: &str) -> Result<()> {
        self.device.wait_idle()?;
        self.idle = true;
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

/// `settings` with the next anti-aliasing (none, FXAA, TAA; TAA only where it runs: the
/// deferred renderer without MSAA); a debug view that needs what was switched off falls back
/// to the final image.
fn next_aa(mut settings: Settings) -> Settings {
    let taa_ok = settings.msaa == 1 && settings.renderer == vkdefer::render::RendererKind::Deferred;
    settings.aa = match settings.aa {
        Antialias::None => Antialias::Fxaa,
        Antialias::Fxaa if taa_ok => Antialias::Taa,
        Antialias::Fxaa | Antialias::Taa => Antialias::None,
    };
    if settings.debug_view.requirement(&settings).is_some() {
        settings.debug_view = DebugView::Final;
    }
    settings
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
