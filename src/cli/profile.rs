//! `vkdefer profile`: the same scene rendered with each G-buffer preset; bytes moved per
//! frame per attachment under the immediate and tiled models, GPU time per pass, PSNR
//! against the `report` preset; a table, CSV, JSON and an SVG chart.

use super::args::{check_validation, flag_error, open_device, GpuArgs, SceneArgs, SizeArgs};
use super::bench::median;
use anyhow::{bail, Context as _, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use vkdefer::profile::{self, FrameCounts, FrameTraffic, Model, PresetProfile};
use vkdefer::render::{psnr, Preset, Renderer, RendererKind, Settings};
use vkdefer::scene::Scene;
use vkdefer::settings::SettingsPatch;
use vkdefer::vk::Device;

pub struct ProfileConfig {
    pub width: u32,
    pub height: u32,
    pub frames: usize,
    pub tile_bits: u32,
    /// SSAO off and/or on for every preset (rows `<preset>` and `<preset>+ssao`).
    pub ssao: Vec<bool>,
    /// Sample counts for every preset (rows `<preset>+msaa4` beyond 1).
    pub msaa: Vec<u32>,
}

/// `all` or a comma-separated list of preset names.
pub fn parse_presets(s: &str) -> Result<Vec<Preset>> {
    if s == "all" {
        return Ok(Preset::ALL.to_vec());
    }
    s.split(',')
        .map(|n| {
            Preset::ALL
                .into_iter()
                .find(|p| p.name() == n.trim())
                .with_context(|| format!("unknown G-buffer preset {n:?}; use all or a list of compact, wide, report"))
        })
        .collect()
}

/// Profiles one preset: timed frames, then one counted frame for the traffic model.
fn profile_preset(
    device: &Arc<Device>,
    base: &Settings,
    scene: &Scene,
    cfg: &ProfileConfig,
    tick: &dyn Fn(),
) -> Result<(PresetProfile, image::RgbaImage)> {
    let mut timed = Renderer::new(device, &Settings { stats: true, ..base.clone() }, scene)?;
    timed.render(cfg.width, cfg.height)?; // warm-up
    let mut per_pass: Vec<(String, Vec<f64>)> = Vec::new();
    for _ in 0..cfg.frames.max(1) {
        let stats = timed.render(cfg.width, cfg.height)?.stats.context("no timestamps")?;
        for (i, (name, ms)) in stats.gpu_ms.into_iter().enumerate() {
            if per_pass.len() <= i {
                per_pass.push((name, Vec::new()));
            }
            per_pass[i].1.push(ms);
        }
        tick();
    }
    drop(timed);
    // Two counted frames: the first renders every shadow map, the second (the steady frame,
    // what every later frame of a still scene costs) keeps those of lights that did not move.
    let mut counted = Renderer::new(device, &Settings { stats: true, counters: true, ..base.clone() }, scene)?;
    let first = counted.render(cfg.width, cfg.height)?;
    let first_counts =
        FrameCounts::measured(first.stats.as_ref().context("no counters")?, cfg.width, cfg.height, base.renderer);
    let frame = counted.render(cfg.width, cfg.height)?;
    let stats = frame.stats.as_ref().context("no counters")?;
    let counts = FrameCounts::measured(stats, cfg.width, cfg.height, base.renderer);
    let plan = counted.plan();
    let lazy = device.caps.lazily_allocated_memory;
    let est = |m| profile::estimate(plan, cfg.width, cfg.height, &counts, m, lazy);
    let first_frame = (first_counts != counts).then(|| {
        let est = |m| profile::estimate(plan, cfg.width, cfg.height, &first_counts, m, lazy);
        FrameTraffic {
            traffic_immediate: est(Model::Immediate),
            traffic_tiled: est(Model::Tiled { tile_bits: cfg.tile_bits }),
        }
    });
    let mut name = match base.renderer {
        RendererKind::Forward => "forward".to_string(),
        RendererKind::Deferred if base.ssao.enabled => format!("{}+ssao", base.gbuffer.name()),
        RendererKind::Deferred => base.gbuffer.name().to_string(),
    };
    if base.msaa > 1 {
        name.push_str(&format!("+msaa{}", base.msaa));
    }
    let p = PresetProfile {
        preset: name,
        traffic_immediate: est(Model::Immediate),
        traffic_tiled: est(Model::Tiled { tile_bits: cfg.tile_bits }),
        gpu_ms: per_pass.into_iter().map(|(n, mut v)| (n, median(&mut v))).collect(),
        psnr_vs_report: None,
        first_frame,
    };
    Ok((p, frame.image))
}

pub fn run(
    device: &Arc<Device>,
    base: &Settings,
    scene: &Scene,
    presets: &[Preset],
    cfg: &ProfileConfig,
    out_dir: &Path,
) -> Result<Vec<PresetProfile>> {
    if presets.is_empty() {
        bail!("no G-buffer preset to profile");
    }
    std::fs::create_dir_all(out_dir).with_context(|| format!("cannot create {}", out_dir.display()))?;
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new((presets.len() * cfg.ssao.len() * cfg.msaa.len() * cfg.frames.max(1)) as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>10} [{bar:30}] {pos}/{len} frames")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut results = Vec::new();
    let mut images = Vec::new();
    for &preset in presets {
        for &ssao in &cfg.ssao {
            for &msaa in &cfg.msaa {
                bar.set_message(preset.name());
                let mut settings = Settings {
                    renderer: RendererKind::Deferred,
                    gbuffer: preset,
                    gbuffer_formats: Vec::new(),
                    msaa,
                    ..base.clone()
                };
                settings.ssao.enabled = ssao;
                let (p, img) = profile_preset(device, &settings, scene, cfg, &|| bar.inc(1))?;
                results.push(p);
                images.push((preset, (ssao, msaa), img));
            }
        }
    }
    bar.finish_and_clear();
    // PSNR against the report preset with the same SSAO and MSAA settings (rendered for
    // reference if it was not in the list).
    let mut references = Vec::new();
    for key in cfg.ssao.iter().flat_map(|&ssao| cfg.msaa.iter().map(move |&m| (ssao, m))) {
        let img = match images.iter().find(|(p, s, _)| *p == Preset::Report && *s == key) {
            Some((_, _, img)) => img.clone(),
            None => {
                let mut s =
                    Settings { renderer: RendererKind::Deferred, gbuffer: Preset::Report, msaa: key.1, ..base.clone() };
                s.ssao.enabled = key.0;
                Renderer::new(device, &s, scene)?.render(cfg.width, cfg.height)?.image
            }
        };
        references.push((key, img));
    }
    for (p, (_, ssao, img)) in results.iter_mut().zip(&images) {
        let reference = &references.iter().find(|(s, _)| s == ssao).expect("one per setting").1;
        p.psnr_vs_report = Some(psnr(img, reference));
    }
    let write = |name: &str, text: String| -> Result<()> {
        let path = out_dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write("profile.csv", profile::csv(&results))?;
    write("profile.json", serde_json::to_string_pretty(&profile::json(&results))?)?;
    let svg = out_dir.join("profile.svg");
    profile::svg_chart(&results, &svg).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", svg.display()))?;
    if results.iter().filter(|p| p.psnr_vs_report.is_some_and(f64::is_finite)).count() > 0 {
        write(
            "profile-tradeoff.svg",
            profile::tradeoff_svg("G-buffer presets: bytes per frame against image quality", &results),
        )?;
    }
    Ok(results)
}

#[derive(Args, Clone)]
pub(crate) struct ProfileArgs {
    #[command(flatten)]
    pub(crate) gpu: GpuArgs,
    #[command(flatten)]
    pub(crate) size: SizeArgs,
    /// Presets to profile: `all` or a list such as `compact,wide`.
    #[arg(long, default_value = "all")]
    pub(crate) gbuffer: String,
    /// Timed frames per preset (GPU times are medians).
    #[arg(long, default_value_t = 5)]
    pub(crate) frames: usize,
    /// On-chip tile budget of the tiled model, in colour bits per pixel.
    #[arg(long, default_value_t = vkdefer::profile::DEFAULT_TILE_BITS)]
    pub(crate) tile_bits: u32,
    /// Folder for profile.csv, profile.json, profile.svg and profile-tradeoff.svg (each
    /// preset's bytes per frame against its PSNR to `report`).
    #[arg(long, default_value = ".")]
    pub(crate) out_dir: PathBuf,
    /// Profile each preset without SSAO, with it (`<preset>+ssao` rows), or both, to show what
    /// SSAO's split of the frame costs.
    #[arg(long, value_enum, default_value_t = SsaoProfile::Both)]
    pub(crate) ssao: SsaoProfile,
    /// Sample counts to profile every preset at, e.g. `1,4` (rows `<preset>+msaa4`): the
    /// multisampled G-buffer, depth and accumulation cost N times the bytes per pixel in the
    /// immediate model; the tiled model keeps them on chip while bits × samples fit the tile.
    #[arg(long, value_delimiter = ',', value_parser = vkdefer::settings::parse_msaa, default_value = "1")]
    pub(crate) msaa: Vec<u32>,
    #[command(flatten)]
    pub(crate) src: SceneArgs,
    #[command(flatten)]
    pub(crate) settings: ProfileSettings,
}

/// The settings flags of `render` (described by [`SettingsPatch`]) but those `profile`
/// takes lists of: `--gbuffer`, `--ssao` and `--msaa` above.
#[derive(Clone, Debug, Default)]
pub(crate) struct ProfileSettings(pub(crate) SettingsPatch);

impl ProfileSettings {
    /// The [`SettingsPatch`] fields (flag ids) that `profile` sweeps.
    const SWEPT: [&'static str; 3] = ["gbuffer", "ssao", "msaa"];

    /// The patch's own flags.
    fn patch_command() -> clap::Command {
        SettingsPatch::augment_args(clap::Command::new("settings"))
    }

    /// The patch's flags that `profile` has.
    fn kept() -> impl Iterator<Item = clap::Arg> {
        let cmd = Self::patch_command();
        let args: Vec<clap::Arg> = cmd.get_arguments().cloned().collect();
        args.into_iter().filter(|a| !Self::SWEPT.contains(&a.get_id().as_str()))
    }
}

impl Args for ProfileSettings {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        Self::kept().fold(cmd, |cmd, a| cmd.arg(a.display_order(None)))
    }
    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

impl clap::FromArgMatches for ProfileSettings {
    /// The values given, parsed again by the patch's own derived parser (which reads every
    /// field's flag, the swept ones absent).
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let mut argv = vec![std::ffi::OsString::from("settings")];
        for a in Self::kept() {
            let (Some(long), Some(values)) = (a.get_long(), m.get_raw(a.get_id().as_str())) else { continue };
            for v in values {
                argv.extend([format!("--{long}").into(), v.to_owned()]);
            }
        }
        let matches = Self::patch_command().try_get_matches_from(argv)?;
        Ok(ProfileSettings(SettingsPatch::from_arg_matches(&matches)?))
    }
    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum SsaoProfile {
    Off,
    On,
    Both,
}

pub(crate) fn profile(args: &ProfileArgs) -> Result<()> {
    args.size.check()?;
    if args.tile_bits == 0 {
        bail!("--tile-bits must be at least 1");
    }
    args.settings.0.validate().map_err(flag_error)?;
    let presets = parse_presets(&args.gbuffer)?;
    let loaded = args.src.load()?;
    let device = open_device(&args.gpu)?;
    let scene = loaded.scene;
    let mut base = loaded.settings;
    args.settings.0.apply(&mut base);
    base.shadows.size = base.shadows.size.for_frame(args.size.width, args.size.height);
    let ssao = match args.ssao {
        SsaoProfile::Off => vec![false],
        SsaoProfile::On => vec![true],
        SsaoProfile::Both => vec![false, true],
    };
    let cfg = ProfileConfig {
        width: args.size.width,
        height: args.size.height,
        frames: args.frames,
        tile_bits: args.tile_bits,
        ssao,
        msaa: args.msaa.clone(),
    };
    let results = run(&device, &base, &scene, &presets, &cfg, &args.out_dir)?;
    check_validation(&device)?;
    print!("{}", vkdefer::profile::table(&results));
    eprintln!(
        "profile: wrote profile.csv, profile.json, profile.svg and profile-tradeoff.svg in {}",
        args.out_dir.display()
    );
    Ok(())
}
