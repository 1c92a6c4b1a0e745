//! The `vkdefer` command line: demo, render, bench, devices.

use anyhow::{bail, Context as _, Result};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use vkdefer::render::gbuffer::FormatOverride;
use vkdefer::render::{Antialias, DebugView, LightVolumes, Preset, Renderer, RendererKind, Settings, Tonemap};
use vkdefer::scene::file::load_scene_file;
use vkdefer::scene::obj::{load_obj, LoadOptions};
use vkdefer::scene::{builtin, Scene};
use vkdefer::vk::{Device, DeviceChoice, Instance, InstanceDesc};

mod app;
mod bench;
mod profile_cmd;

#[derive(Parser)]
#[command(
    name = "vkdefer",
    version,
    about = "Deferred shading renderer on raw Vulkan: G-buffer subpasses, stencil-marked light volumes, input attachments."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Open the windowed demo: fly camera, animated lights, debug views, screenshots.
    #[command(after_help = app::KEYS)]
    Demo(DemoArgs),
    /// Render the scene offscreen (no display needed) and write a PNG.
    Render(RenderArgs),
    /// Measure frame times: median/min/max GPU and CPU time and per-pass GPU time;
    /// `--sweep lights=1,64,256` compares every light-volume method and the forward renderer.
    Bench(BenchArgs),
    /// Memory traffic per G-buffer format: the same scene with each preset; bytes moved per
    /// frame per attachment (immediate and tiled models), GPU time per pass, PSNR against
    /// `report`; writes profile.csv, profile.json and profile.svg.
    Profile(ProfileArgs),
    /// List the Vulkan devices vkdefer can use (indices and names for --device).
    Devices(GpuArgs),
}

/// Image or window size.
#[derive(Args, Clone, Copy)]
struct SizeArgs {
    /// Width in pixels.
    #[arg(long, default_value_t = 1280)]
    width: u32,
    /// Height in pixels.
    #[arg(long, default_value_t = 720)]
    height: u32,
}

impl SizeArgs {
    fn check(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 {
            bail!("--width and --height must be at least 1 (got {}x{})", self.width, self.height);
        }
        Ok(())
    }
}

#[derive(Args, Clone)]
struct ProfileArgs {
    #[command(flatten)]
    gpu: GpuArgs,
    #[command(flatten)]
    size: SizeArgs,
    /// Presets to profile: `all` or a list such as `compact,wide`.
    #[arg(long, default_value = "all")]
    gbuffer: String,
    /// Timed frames per preset (GPU times are medians).
    #[arg(long, default_value_t = 5)]
    frames: usize,
    /// On-chip tile budget of the tiled model, in colour bits per pixel.
    #[arg(long, default_value_t = vkdefer::profile::DEFAULT_TILE_BITS)]
    tile_bits: u32,
    /// Folder for profile.csv, profile.json and profile.svg.
    #[arg(long, default_value = ".")]
    out_dir: PathBuf,
    /// How point and spot lights find their pixels [default: stencil, or the scene file's].
    #[arg(long, value_enum)]
    light_volumes: Option<LightVolumes>,
    /// Profile each preset without SSAO, with it (`<preset>+ssao` rows), or both, to show what
    /// SSAO's split of the frame costs.
    #[arg(long, value_enum, default_value_t = SsaoProfile::Both)]
    ssao: SsaoProfile,
    /// Bloom in the profiled frames [default: the scene's: on in the built-in scene].
    #[arg(long, value_enum)]
    bloom: Option<OnOff>,
    #[command(flatten)]
    src: SceneArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum SsaoProfile {
    Off,
    On,
    Both,
}

#[derive(Args, Clone)]
struct GpuArgs {
    /// Enable VK_LAYER_KHRONOS_validation with synchronization validation (also VKDEFER_VALIDATION=1);
    /// any message makes the command fail.
    #[arg(long)]
    validation: bool,
    /// Physical device: index or part of the name, as `vkdefer devices` lists them
    /// (default: discrete > integrated > virtual > CPU).
    #[arg(long, value_name = "NAME-or-INDEX", default_value = "auto")]
    device: DeviceChoice,
}

/// Where the scene comes from, and the extra random lights.
#[derive(Args, Clone)]
struct SceneArgs {
    /// A TOML scene file (format in README.md); default: the built-in scene.
    #[arg(long, value_name = "FILE.toml", conflicts_with = "model")]
    scene: Option<PathBuf>,
    /// Show one OBJ model on the default stage, framed by its bounds.
    #[arg(long, value_name = "FILE.obj")]
    model: Option<PathBuf>,
    /// With --model: the model is Z-up (converted to Y-up).
    #[arg(long, requires = "model")]
    z_up: bool,
    /// Missing textures and MTL files are errors instead of warnings.
    #[arg(long)]
    strict: bool,
    /// No progress or warnings on stderr.
    #[arg(long, short)]
    quiet: bool,
    /// Print where start-up time goes: loading/decoding, texture upload, buffers, pipelines,
    /// first frame.
    #[arg(long)]
    timings: bool,
    /// Add N seeded random point and spot lights to the scene.
    #[arg(long, default_value_t = 0)]
    lights: usize,
    /// Seed of --lights.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// What every rendering subcommand accepts: size, scene lights and renderer settings.
#[derive(Args, Clone)]
struct FrameArgs {
    #[command(flatten)]
    gpu: GpuArgs,
    #[command(flatten)]
    size: SizeArgs,
    #[command(flatten)]
    src: SceneArgs,
    /// Renderer: deferred (G-buffer + light volumes) or forward (reference, all lights per fragment).
    #[arg(long, value_enum, default_value_t = RendererKind::Deferred)]
    renderer: RendererKind,
    /// G-buffer layout (see --list-gbuffers of `render`) [default: compact, or the scene file's].
    #[arg(long, value_enum)]
    gbuffer: Option<Preset>,
    /// Override one G-buffer target's format, e.g. `normal=R16G16B16A16_UNORM` (repeatable);
    /// checked against what the target stores and what the device supports.
    #[arg(long = "gbuffer-format", value_name = "TARGET=FORMAT")]
    gbuffer_formats: Vec<FormatOverride>,
    /// How point and spot lights find their pixels [default: stencil, or the scene file's].
    #[arg(long, value_enum)]
    light_volumes: Option<LightVolumes>,
    /// Anti-aliasing of the tonemapped image: FXAA in a post pass, or none [default: none,
    /// or the scene file's].
    #[arg(long, value_enum)]
    aa: Option<Antialias>,
    /// Tonemapping operator [default: aces, or the scene file's].
    #[arg(long, value_enum)]
    tonemap: Option<Tonemap>,
    /// Exposure before tonemapping: a multiplier, or `auto` (the frame's geometric-mean
    /// luminance mapped to 0.18; headless renders meter a first frame) [default: 1, or the
    /// scene file's].
    #[arg(long, value_parser = parse_exposure, value_name = "auto|FACTOR")]
    exposure: Option<ExposureArg>,
    /// Screen-space ambient occlusion on the ambient and directional light (deferred
    /// renderer) [default: on in the built-in scene, else the scene file's, else off].
    #[arg(long, value_enum)]
    ssao: Option<OnOff>,
    /// SSAO hemisphere samples per pixel, 1..=64 [default: 16].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
    ssao_samples: Option<u32>,
    /// SSAO hemisphere radius in world units [default: 0.6].
    #[arg(long)]
    ssao_radius: Option<f32>,
    /// HDR bloom of what is brighter than the threshold [default: on in the built-in scene,
    /// else the scene file's, else off].
    #[arg(long, value_enum)]
    bloom: Option<OnOff>,
    /// Bloom luminance threshold [default: 1].
    #[arg(long)]
    bloom_threshold: Option<f32>,
    /// Fraction of the bright energy the bloom spreads into the halo [default: 0.2; 0.4 in the
    /// built-in scene, or the scene file's].
    #[arg(long)]
    bloom_intensity: Option<f32>,
    /// Draw each point and spot light as a small sphere emitting its radiance [default: on in
    /// the built-in scene, else the scene file's, else off].
    #[arg(long, value_enum)]
    bulbs: Option<OnOff>,
}

/// `on` or `off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum OnOff {
    On,
    Off,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum ExposureArg {
    Auto,
    Fixed(f32),
}

fn parse_exposure(s: &str) -> std::result::Result<ExposureArg, String> {
    if s == "auto" {
        return Ok(ExposureArg::Auto);
    }
    match s.parse::<f32>() {
        Ok(e) if e.is_finite() && e > 0.0 => Ok(ExposureArg::Fixed(e)),
        _ => Err(format!("expected `auto` or a positive number, got {s:?}")),
    }
}

/// A scene ready to render, and what loading it cost.
struct LoadedScene {
    scene: Scene,
    settings: Settings,
    load_ms: f64,
}

impl FrameArgs {
    fn check(&self) -> Result<()> {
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

    /// Loads the scene and the settings: defaults, then the scene file's, then the command line's.
    fn load(&self) -> Result<LoadedScene> {
        let mut loaded = self.src.load()?;
        let settings = &mut loaded.settings;
        settings.renderer = self.renderer;
        settings.gbuffer = self.gbuffer.unwrap_or(settings.gbuffer);
        settings.gbuffer_formats = self.gbuffer_formats.clone();
        settings.light_volumes = self.light_volumes.unwrap_or(settings.light_volumes);
        settings.tonemap = self.tonemap.unwrap_or(settings.tonemap);
        match self.exposure {
            Some(ExposureArg::Auto) => settings.auto_exposure = true,
            Some(ExposureArg::Fixed(e)) => (settings.exposure, settings.auto_exposure) = (e, false),
            None => {}
        }
        settings.aa = self.aa.unwrap_or(settings.aa);
        if let Some(t) = self.ssao {
            settings.ssao.enabled = t == OnOff::On;
        }
        if settings.renderer == RendererKind::Forward {
            settings.ssao.enabled = false; // the forward reference has no G-buffer
        }
        settings.ssao.samples = self.ssao_samples.unwrap_or(settings.ssao.samples);
        settings.ssao.radius = self.ssao_radius.unwrap_or(settings.ssao.radius);
        if let Some(t) = self.bloom {
            settings.bloom.enabled = t == OnOff::On;
        }
        settings.bloom.threshold = self.bloom_threshold.unwrap_or(settings.bloom.threshold);
        settings.bloom.intensity = self.bloom_intensity.unwrap_or(settings.bloom.intensity);
        if let Some(t) = self.bulbs {
            settings.bulbs = t == OnOff::On;
        }
        Ok(loaded)
    }
}

impl FrameArgs {
    /// Opens the device and checks the size against it.
    fn device(&self) -> Result<std::sync::Arc<Device>> {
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
    fn load(&self) -> Result<LoadedScene> {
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
            let model = load_obj(path, &opts)?;
            let warnings: Vec<String> = model.warnings.iter().map(|w| format!("{}: {w}", path.display())).collect();
            self.warn(&warnings);
            builtin::stage_with_model(model, self.z_up)
        } else {
            builtin::default_settings().apply(&mut settings);
            builtin::default_scene()
        };
        spinner.finish_and_clear();
        scene.lights.extend(builtin::random_lights(self.lights, self.seed));
        Ok(LoadedScene { scene, settings, load_ms: t0.elapsed().as_secs_f64() * 1e3 })
    }

    fn spinner(&self) -> indicatif::ProgressBar {
        if self.quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            return indicatif::ProgressBar::hidden();
        }
        let p = indicatif::ProgressBar::new_spinner();
        p.enable_steady_tick(std::time::Duration::from_millis(100));
        p
    }

    fn warn(&self, warnings: &[String]) {
        if !self.quiet {
            for w in warnings {
                eprintln!("warning: {w}");
            }
        }
    }

    fn print_timings(&self, loaded: &LoadedScene, r: &Renderer, first_frame_ms: f64, total_ms: f64) {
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

#[derive(Args, Clone)]
struct RenderArgs {
    #[command(flatten)]
    frame: FrameArgs,
    /// Output PNG file.
    #[arg(long, short, default_value = "frame.png")]
    out: PathBuf,
    /// What to show: the final image, a decoded G-buffer target or a light debug view.
    #[arg(long, value_enum, default_value_t = DebugView::Final)]
    view: DebugView,
    /// Also write every G-buffer attribute decoded to a viewable PNG in DIR (albedo, normal,
    /// specular, depth linearized, position), decoded on the CPU from the stored targets.
    #[arg(long, value_name = "DIR")]
    dump_gbuffer: Option<PathBuf>,
    /// Write per-pass GPU times and pipeline statistics of the frame to this JSON file.
    #[arg(long, value_name = "FILE.json")]
    stats: Option<PathBuf>,
    /// Print each G-buffer preset's targets, formats and bits per pixel, and exit.
    #[arg(long)]
    list_gbuffers: bool,
    /// Print progress and timings to stderr.
    #[arg(long, short)]
    verbose: bool,
}

#[derive(Args, Clone)]
struct DemoArgs {
    #[command(flatten)]
    frame: FrameArgs,
    /// on: FIFO (capped to the display); off: MAILBOX or IMMEDIATE where available.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    vsync: OnOff,
    /// Exit after N frames.
    #[arg(long)]
    frames: Option<u64>,
    /// With --frames: write a PNG of the presented image of the last frame.
    #[arg(long, requires = "frames")]
    screenshot: Option<PathBuf>,
    /// Scripted resizes (down to 1x1) and a minimize/restore, for tests.
    #[arg(long, hide = true)]
    resize_script: bool,
    /// Keys pressed one every 4 frames, e.g. `OBXLTF0-` (letters, digits, `-`, `[`, `]`), for tests.
    #[arg(long, hide = true, default_value = "")]
    key_script: String,
    /// Start with the light animation paused (Space toggles it).
    #[arg(long)]
    paused: bool,
    /// With --frames: afterwards show every debug view once and write DIR/<view>.png of each.
    #[arg(long, value_name = "DIR", requires = "frames")]
    view_screenshots: Option<PathBuf>,
}

#[derive(Args, Clone)]
struct BenchArgs {
    #[command(flatten)]
    frame: FrameArgs,
    /// Timed frames per configuration (the median is reported).
    #[arg(long, default_value_t = 10)]
    frames: usize,
    /// Untimed frames first.
    #[arg(long, default_value_t = 2)]
    warmup: usize,
    /// Series over light counts, every method: `lights=1,64,256,1024`.
    #[arg(long, value_name = "lights=N,N,...")]
    sweep: Option<String>,
    /// Also write the rows as CSV.
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// With --sweep: the chart of frame time against light count.
    #[arg(long, value_name = "FILE.svg", default_value = "bench-sweep.svg")]
    chart: PathBuf,
}

fn open_device(gpu: &GpuArgs) -> Result<std::sync::Arc<Device>> {
    let validation = InstanceDesc::validation_from_env(gpu.validation);
    let instance = Instance::new(&InstanceDesc { validation, extensions: vec![] })?;
    Ok(Device::new(instance, &gpu.device, &[])?)
}

/// Fails when validation recorded anything.
fn check_validation(device: &Device) -> Result<()> {
    let msgs = device.instance().messages().messages();
    if !msgs.is_empty() {
        for m in &msgs {
            eprintln!("validation: {m}");
        }
        bail!("validation reported {} message(s)", msgs.len());
    }
    Ok(())
}

fn render(args: &RenderArgs) -> Result<()> {
    if args.list_gbuffers {
        print!("{}", vkdefer::render::gbuffer::describe_presets());
        return Ok(());
    }
    let f = &args.frame;
    f.check()?;
    // Fail on an unwritable output before spending time on the GPU.
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(&args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let t0 = std::time::Instant::now();
    let loaded = f.load()?;
    let device = f.device()?;
    let scene = &loaded.scene;
    let settings = Settings {
        capture: args.dump_gbuffer.is_some(),
        debug_view: args.view,
        stats: args.stats.is_some(),
        counters: args.stats.is_some(),
        ..loaded.settings.clone()
    };
    let mut exposure = settings.exposure;
    let result = (|| -> Result<()> {
        let mut renderer = Renderer::new(&device, &settings, scene)?;
        let t1 = std::time::Instant::now();
        let frame = renderer.render(f.size.width, f.size.height)?;
        exposure = renderer.exposure();
        f.src.print_timings(&loaded, &renderer, t1.elapsed().as_secs_f64() * 1e3, t0.elapsed().as_secs_f64() * 1e3);
        frame.image.save(&args.out).with_context(|| format!("cannot write {}", args.out.display()))?;
        if let Some(dir) = &args.dump_gbuffer {
            if f.renderer != RendererKind::Deferred {
                bail!("--dump-gbuffer needs --renderer deferred");
            }
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
            for view in vkdefer::render::decode::gbuffer_views() {
                let img = vkdefer::render::decode::decode_view(&frame, settings.gbuffer, &scene.camera, view)
                    .context("the frame has no captured G-buffer")?;
                let path = dir.join(format!("{}.png", app::view_name(view)));
                img.save(&path).with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
        if let (Some(path), Some(stats)) = (&args.stats, &frame.stats) {
            let json = serde_json::to_string_pretty(stats)?;
            std::fs::write(path, json).with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    })();
    if args.verbose {
        eprintln!("rendered on {} in {:.0} ms", device.info.name, t0.elapsed().as_secs_f64() * 1e3);
    }
    check_validation(&device)?;
    result?;
    let effects: Vec<&str> = [
        (settings.ssao.enabled && f.renderer == RendererKind::Deferred, "SSAO"),
        (settings.bloom.enabled, "bloom"),
        (settings.bulbs, "bulbs"),
        (settings.aa == Antialias::Fxaa, "FXAA"),
    ]
    .iter()
    .filter_map(|&(on, name)| on.then_some(name))
    .collect();
    println!(
        "wrote {} ({}x{}, {} lights, {:?}, {}, exposure {:.3}{}{}{})",
        args.out.display(),
        f.size.width,
        f.size.height,
        scene.lights.len(),
        f.renderer,
        settings.gbuffer.name(),
        exposure,
        if settings.auto_exposure { " metered" } else { "" },
        if effects.is_empty() { "" } else { ", " },
        effects.join(" + ")
    );
    Ok(())
}

fn bench_cmd(args: &BenchArgs) -> Result<()> {
    let f = &args.frame;
    f.check()?;
    let loaded = f.load()?;
    let device = f.device()?;
    // --lights is swept or added per run below, not to the base scene.
    let mut base_scene = loaded.scene.clone();
    base_scene.lights.truncate(base_scene.lights.len() - f.src.lights);
    let base = loaded.settings.clone();
    let cfg =
        bench::BenchConfig { width: f.size.width, height: f.size.height, frames: args.frames, warmup: args.warmup };
    let runs: Vec<(Settings, usize)> = match &args.sweep {
        Some(s) => bench::parse_sweep(s)?
            .into_iter()
            .flat_map(|n| bench::sweep_methods(&base).into_iter().map(move |m| (m, n)))
            .collect(),
        None => vec![(base.clone(), f.src.lights)],
    };
    eprintln!(
        "bench: {} configuration(s) on {}, {}x{}, {} frames each",
        runs.len(),
        device.info.name,
        f.size.width,
        f.size.height,
        args.frames
    );
    let mut rows = Vec::new();
    for (i, (settings, n)) in runs.iter().enumerate() {
        let scene = bench::scene_with_lights(&base_scene, *n, f.src.seed);
        let row = bench::measure(&device, settings, &scene, &cfg)?;
        eprintln!("[{}/{}] {} with {} lights: {:.1} ms", i + 1, runs.len(), row.method, row.lights, row.gpu_median_ms);
        rows.push(row);
    }
    print!("{}", bench::table(&rows));
    if let Some(path) = &args.csv {
        std::fs::write(path, bench::csv(&rows)).with_context(|| format!("cannot write {}", path.display()))?;
    }
    if args.sweep.is_some() {
        bench::sweep_chart(&rows, &args.chart)?;
        eprintln!("bench: wrote {}", args.chart.display());
    }
    check_validation(&device)
}

fn demo(args: &DemoArgs) -> Result<()> {
    let f = &args.frame;
    f.check()?;
    let loaded = f.load()?;
    app::run(app::DemoOptions {
        validation: f.gpu.validation,
        device: f.gpu.device.clone(),
        width: f.size.width,
        height: f.size.height,
        settings: Settings { stats: true, ..loaded.settings },
        scene: loaded.scene,
        vsync: args.vsync == OnOff::On,
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        resize_script: args.resize_script,
        key_script: args.key_script.clone(),
        paused: args.paused,
        view_screenshots: args.view_screenshots.clone(),
    })
}

fn profile(args: &ProfileArgs) -> Result<()> {
    args.size.check()?;
    if args.tile_bits == 0 {
        bail!("--tile-bits must be at least 1");
    }
    let presets = profile_cmd::parse_presets(&args.gbuffer)?;
    let loaded = args.src.load()?;
    let device = open_device(&args.gpu)?;
    let scene = loaded.scene;
    let mut base = loaded.settings;
    base.light_volumes = args.light_volumes.unwrap_or(base.light_volumes);
    if let Some(t) = args.bloom {
        base.bloom.enabled = t == OnOff::On;
    }
    let ssao = match args.ssao {
        SsaoProfile::Off => vec![false],
        SsaoProfile::On => vec![true],
        SsaoProfile::Both => vec![false, true],
    };
    let cfg = profile_cmd::ProfileConfig {
        width: args.size.width,
        height: args.size.height,
        frames: args.frames,
        tile_bits: args.tile_bits,
        ssao,
    };
    let results = profile_cmd::run(&device, &base, &scene, &presets, &cfg, &args.out_dir)?;
    check_validation(&device)?;
    print!("{}", vkdefer::profile::table(&results));
    eprintln!("profile: wrote profile.csv, profile.json and profile.svg in {}", args.out_dir.display());
    Ok(())
}

fn devices(args: &GpuArgs) -> Result<()> {
    let instance = Instance::new(&InstanceDesc {
        validation: InstanceDesc::validation_from_env(args.validation),
        extensions: vec![],
    })?;
    let list = Device::enumerate(&instance)?;
    if list.is_empty() {
        bail!("the Vulkan loader reports no physical device");
    }
    for d in list {
        println!("{d}");
    }
    Ok(())
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).format_timestamp(None).init();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Demo(a) => demo(a),
        Command::Render(a) => render(a),
        Command::Bench(a) => bench_cmd(a),
        Command::Profile(a) => profile(a),
        Command::Devices(a) => devices(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
