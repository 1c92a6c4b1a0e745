//! Arguments shared by the subcommands: size, device, scene source and frame settings,
//! and how they turn into a loaded scene, [`Settings`] and an open device.

use crate::cli::Result;
use anyhow::bail;
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;
use std::path::PathBuf;
use vkdefer::render::Renderer;
use vkdefer::scene::file::load_scene_file;
use vkdefer::scene::load_model;
use vkdefer::scene::obj::LoadOptions;
use vkdefer::scene::{builtin, Scene};
use vkdefer::settings::{
    limits, Antialias, Choice, Exposure, FormatOverride, LightVolumes, MsaaShading, Preset, RendererKind, Settings,
    SettingsPatch, ShadowSize, SizeChoice, Tonemap, MSAA_COUNTS,
};
use vkdefer::vk::{Device, DeviceChoice, Instance, InstanceDesc};

/// The parser of a settings enum: its names are the possible values (listed with their help
/// by `--help`, and by clap's error for a wrong value).
pub(crate) fn choice<T: Choice + Send + Sync>() -> impl TypedValueParser<Value = T> {
    let values = T::VARIANTS.iter().map(|v| match v.help() {
        "" => PossibleValue::new(v.name()),
        help => PossibleValue::new(v.name()).help(help),
    });
    PossibleValuesParser::new(values).map(|name| T::from_name(&name).expect("clap checked the name"))
}

/// The parser of a count setting: a `u32` within its limits (`vkdefer::settings::limits`).
fn count_in(limits: std::ops::RangeInclusive<u32>) -> clap::builder::RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(i64::from(*limits.start())..=i64::from(*limits.end()))
}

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
    /// G-buffer layout (see --list-gbuffers of `render`) [default: compact, or the scene file's].
    #[arg(long, value_parser = choice::<Preset>())]
    pub(crate) gbuffer: Option<Preset>,
    /// Override one G-buffer target's format, e.g. `normal=R16G16B16A16_UNORM` (repeatable);
    /// checked against what the target stores and what the device supports.
    #[arg(long = "gbuffer-format", value_name = "TARGET=FORMAT")]
    pub(crate) gbuffer_formats: Vec<FormatOverride>,
    /// How point and spot lights find their pixels [default: clustered, or the scene file's].
    #[arg(long, value_parser = choice::<LightVolumes>())]
    pub(crate) light_volumes: Option<LightVolumes>,
    /// Cluster tile size in pixels, 1..=256 (clustered lights; translucent surfaces' light
    /// lists) [default: 32, or the scene file's].
    #[arg(long, value_parser = count_in(limits::CLUSTER_TILE))]
    pub(crate) cluster_tile: Option<u32>,
    /// Exponential view-depth slices of the cluster grid, 1..=256 [default: 128, or the scene
    /// file's].
    #[arg(long, value_parser = count_in(limits::CLUSTER_SLICES))]
    pub(crate) cluster_slices: Option<u32>,
    /// Anti-aliasing of the tonemapped image: FXAA in a post pass, or none [default: none,
    /// or the scene file's].
    #[arg(long, value_parser = choice::<Antialias>())]
    pub(crate) aa: Option<Antialias>,
    /// Samples per pixel of the G-buffer, depth/stencil and HDR accumulation: 1 (off), 2, 4
    /// or 8, checked against every attachment format (lavapipe: 1 and 4). Complex pixels
    /// (samples differ) are lit per sample, the rest once; the resolve tonemaps each sample
    /// before averaging. Combines with --aa fxaa [default: 1, or the scene file's].
    #[arg(long, value_parser = parse_msaa, value_name = "1|2|4|8")]
    pub(crate) msaa: Option<u32>,
    /// With MSAA on: light per sample only at complex pixels (`edges`), or every sample of
    /// every pixel (`all`); `auto` picks by device: `all` on a CPU device, `edges` on a GPU
    /// [default: auto].
    #[arg(long, value_parser = choice::<MsaaShading>())]
    pub(crate) msaa_shading: Option<MsaaShading>,
    /// Tonemapping operator [default: aces, or the scene file's].
    #[arg(long, value_parser = choice::<Tonemap>())]
    pub(crate) tonemap: Option<Tonemap>,
    /// Exposure before tonemapping: a multiplier, or `auto` (the frame's geometric-mean
    /// luminance mapped to 0.18; headless renders meter a first frame) [default: 1, or the
    /// scene file's].
    #[arg(long, value_parser = parse_exposure, value_name = "auto|FACTOR")]
    pub(crate) exposure: Option<Exposure>,
    /// Screen-space ambient occlusion on the ambient and directional light (deferred
    /// renderer) [default: on in the built-in scene, else the scene file's, else off].
    #[arg(long, value_enum)]
    pub(crate) ssao: Option<OnOff>,
    /// SSAO hemisphere samples per pixel, 1..=64 [default: 16].
    #[arg(long, value_parser = count_in(limits::SSAO_SAMPLES))]
    pub(crate) ssao_samples: Option<u32>,
    /// SSAO hemisphere radius in world units [default: 0.6].
    #[arg(long)]
    pub(crate) ssao_radius: Option<f32>,
    /// HDR bloom of what is brighter than the threshold [default: on in the built-in scene,
    /// else the scene file's, else off].
    #[arg(long, value_enum)]
    pub(crate) bloom: Option<OnOff>,
    /// Bloom luminance threshold [default: 1].
    #[arg(long)]
    pub(crate) bloom_threshold: Option<f32>,
    /// Fraction of the bright energy the bloom spreads into the halo [default: 0.2; 0.4 in the
    /// built-in scene, or the scene file's].
    #[arg(long)]
    pub(crate) bloom_intensity: Option<f32>,
    /// Draw each point and spot light as a small sphere emitting its radiance [default: on in
    /// the built-in scene, else the scene file's, else off].
    #[arg(long, value_enum)]
    pub(crate) bulbs: Option<OnOff>,
    /// Shadow maps: cascaded for the sun, perspective for spot lights, six cube faces for
    /// point lights (lights with `shadows = false` in a scene file cast none; see
    /// --shadow-budget) [default: on in the built-in scene, else the scene file's, else off].
    #[arg(long, value_enum)]
    pub(crate) shadows: Option<OnOff>,
    /// Cascades of the sun's shadow map, 1..=4 (practical split over the view range that has
    /// geometry) [default: 4].
    #[arg(long, value_parser = count_in(limits::SHADOW_CASCADES))]
    pub(crate) shadow_cascades: Option<u32>,
    /// Texels per side of a cascade, and of a spot light's map at full size (point and spot
    /// maps are sized by the light's size on screen, and the least important shrink to fit
    /// the atlas), 16..=16384, or `auto`: the frame's longer side rounded up to a power of
    /// two, 512..=2048 (1280x720: 2048, 640x360: 1024, 320x180: 512); the atlas must fit the
    /// device's maximum image dimension [default: auto].
    #[arg(long, value_parser = parse_shadow_size)]
    pub(crate) shadow_size: Option<SizeChoice>,
    /// Point and spot lights with a shadow map per frame, 0..=8 (at most 4 spot and 4 point
    /// lights): those with the largest estimated screen contribution, intensity times the
    /// screen area of the light's range sphere; the sun's cascades do not count [default: 4].
    #[arg(long, value_parser = count_in(limits::SHADOW_BUDGET))]
    pub(crate) shadow_budget: Option<u32>,
    /// Keep the shadow map of a light (or cascade) that did not move since the last frame
    /// instead of rendering it again (the casters never move); off renders every map every
    /// frame [default: on].
    #[arg(long, value_enum)]
    pub(crate) shadow_cache: Option<OnOff>,
}

/// `--msaa`: one of [`MSAA_COUNTS`].
pub(crate) fn parse_msaa(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if MSAA_COUNTS.contains(&n) => Ok(n),
        _ => Err(format!("{s:?} is not a sample count; one of 1, 2, 4, 8")),
    }
}

/// `--shadow-size`: `auto` or a count within [`limits::SHADOW_SIZE`].
pub(crate) fn parse_shadow_size(s: &str) -> Result<SizeChoice, String> {
    let range = limits::SHADOW_SIZE;
    match s.parse::<u32>() {
        _ if s == "auto" => Ok(SizeChoice::Auto),
        Ok(n) if range.contains(&n) => Ok(SizeChoice::Texels(n.into())),
        _ => Err(format!("expected `auto` or a count of texels in {}..={}, got {s:?}", range.start(), range.end())),
    }
}

/// `on` or `off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum OnOff {
    On,
    Off,
}

pub(crate) fn parse_exposure(s: &str) -> std::result::Result<Exposure, String> {
    if s == "auto" {
        return Ok(Exposure::Auto);
    }
    match s.parse::<f32>() {
        Ok(e) if e.is_finite() && e > 0.0 => Ok(Exposure::Fixed(e)),
        _ => Err(format!("expected `auto` or a positive number, got {s:?}")),
    }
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
        for (name, v) in [("--ssao-radius", self.ssao_radius), ("--bloom-intensity", self.bloom_intensity)] {
            if v.is_some_and(|v| !v.is_finite() || v <= 0.0) {
                bail!("{name} must be a positive number (got {})", v.unwrap_or_default());
            }
        }
        if self.bloom_threshold.is_some_and(|v| !v.is_finite() || v < 0.0) {
            bail!("--bloom-threshold must be a number >= 0 (got {})", self.bloom_threshold.unwrap_or_default());
        }
        if self.ssao == Some(OnOff::On) && self.renderer == RendererKind::Forward {
            bail!("--ssao on needs the deferred renderer (the forward reference has no G-buffer to sample)");
        }
        Ok(())
    }

    /// What the flags choose of the settings (clap checked their limits).
    pub(crate) fn patch(&self) -> SettingsPatch {
        let on = |flag: Option<OnOff>| flag.map(|f| f == OnOff::On);
        let count = |n: Option<u32>| n.map(i64::from);
        SettingsPatch {
            gbuffer: self.gbuffer,
            light_volumes: self.light_volumes,
            cluster_tile: count(self.cluster_tile),
            cluster_slices: count(self.cluster_slices),
            tonemap: self.tonemap,
            aa: self.aa,
            msaa: count(self.msaa),
            msaa_shading: self.msaa_shading,
            exposure: self.exposure,
            background: None,
            ssao: on(self.ssao),
            ssao_samples: count(self.ssao_samples),
            ssao_radius: self.ssao_radius,
            bloom: on(self.bloom),
            bloom_threshold: self.bloom_threshold,
            bloom_intensity: self.bloom_intensity,
            bulbs: on(self.bulbs),
            shadows: on(self.shadows),
            shadow_cascades: count(self.shadow_cascades),
            shadow_size: self.shadow_size,
            shadow_budget: count(self.shadow_budget),
            shadow_cache: on(self.shadow_cache),
        }
    }

    /// Loads the scene and the settings: defaults, then the scene file's, then the command line's.
    pub(crate) fn load(&self) -> Result<LoadedScene> {
        let mut loaded = self.src.load()?;
        let settings = &mut loaded.settings;
        settings.renderer = self.renderer;
        settings.gbuffer_formats = self.gbuffer_formats.clone();
        self.patch().apply(settings);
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
                "timings: load+decode {:.0} ms, texture upload {:.0} ms, buffers {:.0} ms, pipelines {:.0} ms, first frame {:.0} ms; start to first frame {:.0} ms ({} triangles, {} textures)",
                loaded.load_ms,
                b.textures_ms,
                b.buffers_ms,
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
