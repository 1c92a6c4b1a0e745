//! Arguments shared by the subcommands: size, device, scene source and frame settings,
//! and how they turn into a loaded scene, [`Settings`] and an open device.

use crate::cli::Result;
use anyhow::bail;
use clap::Args;
use std::path::PathBuf;
use vkdefer::render::Renderer;
use vkdefer::scene::environment::Equirect;
use vkdefer::scene::file::load_scene_file;
use vkdefer::scene::load_model;
use vkdefer::scene::obj::LoadOptions;
use vkdefer::scene::{builtin, Scene};
use vkdefer::settings::{choice, FormatOverride, Invalid, RendererKind, Settings, SettingsPatch, ShadowSize};
use vkdefer::vk::{Device, DeviceChoice, Instance, InstanceDesc};

/// Image or window size.
#[derive(Args, Clone, Copy)]
pub(crate) struct SizeArgs {
    /// Width in pixels.
    #[arg(long, default_value_t = 1280)]
    pub(crate) width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 720)]
    pub(crate) height: u32,
}

impl SizeArgs {
    pub(crate) fn check(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 {
            bail!("--width and --height must be at least 1 (got {}x{})", self.width, self.height);
        }
        Ok(())
    }
}

#[derive(Args, Clone)]
pub(crate) struct GpuArgs {
    /// Enable VK_LAYER_KHRONOS_validation with synchronization validation (also VKDEFER_VALIDATION=1);
    /// any message makes the command fail.
    #[arg(long)]
    pub(crate) validation: bool,
    /// Physical device: index or part of the name, as `vkdefer devices` lists them
    /// (default: discrete > integrated > virtual > CPU).
    #[arg(long, value_name = "NAME-or-INDEX", default_value = "auto")]
    pub(crate) device: DeviceChoice,
}

/// Where the scene comes from, and the extra random lights.
#[derive(Args, Clone)]
pub(crate) struct SceneArgs {
    /// A TOML scene file (format in README.md); default: the built-in scene.
    #[arg(long, value_name = "FILE.toml", conflicts_with = "model")]
    pub(crate) scene: Option<PathBuf>,
    /// Show one model on the default stage: Wavefront OBJ (with its MTL) or glTF 2.0
    /// (.gltf or .glb), scaled to 2 units and framed by its bounds (a glTF file's camera
    /// and lights replace the stage's where it has them).
    #[arg(long, value_name = "FILE.obj|FILE.gltf|FILE.glb")]
    pub(crate) model: Option<PathBuf>,
    /// With --model: the model is Z-up (converted to Y-up).
    #[arg(long, requires = "model")]
    pub(crate) z_up: bool,
    /// Missing or unreadable textures and MTL files are errors instead of warnings.
    #[arg(long)]
    pub(crate) strict: bool,
    /// No progress or warnings on stderr.
    #[arg(long, short)]
    pub(crate) quiet: bool,
    /// Print where start-up time goes: loading/decoding, texture upload, buffers, pipelines,
    /// first frame.
    #[arg(long)]
    pub(crate) timings: bool,
    /// Add N seeded random point and spot lights to the scene.
    #[arg(long, default_value_t = 0)]
    pub(crate) lights: usize,
    /// Seed of --lights.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Image-based lighting: an equirectangular Radiance HDR that lights the scene (diffuse
    /// irradiance, GGX-prefiltered reflections) and shows behind it, or `none` for the flat
    /// ambient light. Default: a scene file's `environment`; with --model the staged
    /// ../shared/assets/gltf/environment/royal_esplanade_1k.hdr where it exists; else none.
    #[arg(long, value_name = "FILE.hdr|none")]
    pub(crate) environment: Option<PathBuf>,
}

/// Loads an environment map, the error naming the file.
pub(crate) fn load_environment(path: &std::path::Path) -> Result<std::sync::Arc<Equirect>> {
    Equirect::load(path).map(std::sync::Arc::new).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// What every rendering subcommand accepts: size, scene lights and renderer settings.
#[derive(Args, Clone)]
pub(crate) struct FrameArgs {
    #[command(flatten)]
    pub(crate) gpu: GpuArgs,
    #[command(flatten)]
    pub(crate) size: SizeArgs,
    #[command(flatten)]
    pub(crate) src: SceneArgs,
    /// Renderer: deferred (G-buffer + light volumes) or forward (reference, all lights per fragment).
    #[arg(long, value_parser = choice::<RendererKind>(), default_value_t = RendererKind::Deferred)]
    pub(crate) renderer: RendererKind,
    /// Override one G-buffer target's format, e.g. `normal=R16G16B16A16_UNORM` (repeatable);
    /// checked against what the target stores and what the device supports.
    #[arg(long = "gbuffer-format", value_name = "TARGET=FORMAT")]
    pub(crate) gbuffer_formats: Vec<FormatOverride>,
    // The settings flags: one per field of `SettingsPatch`, described there.
    #[command(flatten)]
    pub(crate) settings: SettingsPatch,
}

/// `on` or `off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum OnOff {
    On,
    Off,
}

/// A settings error in the command line's words: the key written as its flag
/// (`bloom_intensity must be ...` is `--bloom-intensity must be ...`).
pub(crate) fn flag_error(e: Invalid) -> anyhow::Error {
    let flag = format!("--{}", e.key.replace('_', "-"));
    anyhow::anyhow!("{}", e.message.replacen(e.key, &flag, 1))
}

/// A scene ready to render, and what loading it cost.
pub(crate) struct LoadedScene {
    pub(crate) scene: Scene,
    pub(crate) settings: Settings,
    /// The shadow map size chosen (`auto` not yet resolved: [`FrameArgs::load`] resolves
    /// `settings` for `--width`/`--height`; the demo resolves it again for each window size).
    pub(crate) shadow_size: ShadowSize,
    pub(crate) load_ms: f64,
}

impl FrameArgs {
    pub(crate) fn check(&self) -> Result<()> {
        self.size.check()?;
        self.settings.validate().map_err(flag_error)?;
        if self.settings.ssao == Some(true) && self.renderer == RendererKind::Forward {
            bail!("--ssao on needs the deferred renderer (the forward reference has no G-buffer to sample)");
        }
        Ok(())
    }

    /// Loads the scene and the settings: defaults, then the scene file's, then the command line's.
    pub(crate) fn load(&self) -> Result<LoadedScene> {
        let mut loaded = self.src.load()?;
        let settings = &mut loaded.settings;
        settings.renderer = self.renderer;
        settings.gbuffer_formats = self.gbuffer_formats.clone();
        self.settings.apply(settings);
        loaded.shadow_size = settings.shadows.size;
        settings.shadows.size = settings.shadows.size.for_frame(self.size.width, self.size.height);
        if settings.renderer == RendererKind::Forward {
            settings.ssao.enabled = false; // the forward reference has no G-buffer
        }
        Ok(loaded)
    }
}

impl FrameArgs {
    /// Opens the device and checks the size against it.
    pub(crate) fn device(&self) -> Result<std::sync::Arc<Device>> {
        let device = open_device(&self.gpu)?;
        let max = device.caps.max_image_dimension_2d;
        let SizeArgs { width, height } = self.size;
        if width > max || height > max {
            bail!("{width}x{height} exceeds the maximum image dimension {max} of {}", device.info.name);
        }
        Ok(device)
    }
}

impl SceneArgs {
    /// Loads the scene (file, model or built-in, plus --lights) and the scene file's settings
    /// over the defaults.
    pub(crate) fn load(&self) -> Result<LoadedScene> {
        let t0 = std::time::Instant::now();
        let opts = LoadOptions { strict: self.strict };
        let spinner = self.spinner();
        let mut settings = Settings::default();
        let mut scene = if let Some(path) = &self.scene {
            spinner.set_message(format!("loading {}", path.display()));
            let (scene, file_settings) = load_scene_file(path, &opts)?;
            file_settings.apply(&mut settings);
            self.warn(&file_settings.warnings);
            scene
        } else if let Some(path) = &self.model {
            spinner.set_message(format!("loading {}", path.display()));
            let model = load_model(path, &opts)?;
            let warnings: Vec<String> = model.warnings.iter().map(|w| format!("{}: {w}", path.display())).collect();
            self.warn(&warnings);
            builtin::stage_with_model(model, self.z_up)
        } else {
            builtin::default_settings().apply(&mut settings);
            builtin::default_scene()
        };
        match self.environment.as_deref() {
            Some(p) if p.as_os_str() == "none" => scene.environment = None,
            Some(p) => {
                spinner.set_message(format!("loading {}", p.display()));
                scene.environment = Some(load_environment(p)?);
            }
            None if self.model.is_some() => {
                scene.environment = vkdefer::scene::environment::staged().map_err(anyhow::Error::msg)?;
            }
            None => {}
        }
        // A model lit by an outdoor environment is far brighter than the stage's lights alone:
        // meter it (a scene file or the command line may still fix the exposure).
        if self.model.is_some() && scene.environment.is_some() {
            settings.auto_exposure = true;
        }
        spinner.finish_and_clear();
        scene.lights.extend(builtin::random_lights(self.lights, self.seed));
        let shadow_size = settings.shadows.size;
        Ok(LoadedScene { scene, settings, shadow_size, load_ms: t0.elapsed().as_secs_f64() * 1e3 })
    }

    pub(crate) fn spinner(&self) -> indicatif::ProgressBar {
        if self.quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            return indicatif::ProgressBar::hidden();
        }
        let p = indicatif::ProgressBar::new_spinner();
        p.enable_steady_tick(std::time::Duration::from_millis(100));
        p
    }

    pub(crate) fn warn(&self, warnings: &[String]) {
        if !self.quiet {
            for w in warnings {
                eprintln!("warning: {w}");
            }
        }
    }

    pub(crate) fn print_timings(&self, loaded: &LoadedScene, r: &Renderer, first_frame_ms: f64, total_ms: f64) {
        if self.timings {
            let b = r.build_timings();
            eprintln!(
                "timings: load+decode {:.0} ms, texture upload {:.0} ms, buffers {:.0} ms, environment {:.0} ms, pipelines {:.0} ms, first frame {:.0} ms; start to first frame {:.0} ms ({} triangles, {} textures)",
                loaded.load_ms,
                b.textures_ms,
                b.buffers_ms,
                b.environment_ms,
                b.pipelines_ms,
                first_frame_ms,
                total_ms,
                loaded.scene.meshes.iter().map(|m| m.indices.len() / 3).sum::<usize>(),
                loaded.scene.textures.len()
            );
        }
    }
}

pub(crate) fn open_device(gpu: &GpuArgs) -> Result<std::sync::Arc<Device>> {
    let validation = InstanceDesc::validation_from_env(gpu.validation);
    let instance = Instance::new(&InstanceDesc { validation, extensions: vec![] })?;
    Ok(Device::new(instance, &gpu.device, &[])?)
}

/// Fails when validation recorded anything.
pub(crate) fn check_validation(device: &Device) -> Result<()> {
    let msgs = device.instance().messages().messages();
    if !msgs.is_empty() {
        for m in &msgs {
            eprintln!("validation: {m}");
        }
        bail!("validation reported {} message(s)", msgs.len());
    }
    Ok(())
}
