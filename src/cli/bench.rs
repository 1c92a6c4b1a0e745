//! `vkdefer bench`: GPU and CPU frame times, per-pass GPU time, and light-count sweeps.

use super::args::{check_validation, FrameArgs};
use anyhow::{bail, Context as _, Result};
use clap::Args;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use vkdefer::render::{LightVolumes, MsaaShading, Renderer, RendererKind, Settings};
use vkdefer::scene::{builtin, Scene};
use vkdefer::settings::Choice as _;
use vkdefer::vk::Device;

/// One measured configuration.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub method: String,
    pub lights: usize,
    pub width: u32,
    pub height: u32,
    pub frames: usize,
    pub gpu_median_ms: f64,
    pub gpu_min_ms: f64,
    pub gpu_max_ms: f64,
    pub cpu_median_ms: f64,
    /// Median CPU ms of binning the lights into cluster lists (part of the CPU time; 0
    /// without lists).
    pub bin_median_ms: f64,
    /// (pass, median GPU ms)
    pub passes: Vec<(String, f64)>,
    /// Median GPU ms of the lighting floor: the lighting subpass as one full-screen draw
    /// that reads the G-buffer and writes the accumulation, no lighting maths
    /// (`Settings::lighting_floor`; 0 for the forward renderer).
    pub floor_ms: f64,
    /// Pixels shaded by point/spot lights (occlusion queries, one extra frame).
    pub shaded_fragments: u64,
    /// Fragment-shader invocations of the point/spot light draws (pipeline statistics; the
    /// clustered method shades its lists in the base draw, which is counted instead).
    pub light_fs_invocations: u64,
    /// MSAA complex pixels (lit per sample; the edge mark's count).
    pub complex_pixels: u64,
    /// Samples per pixel, and which pixels are lit per sample (`auto` resolved).
    pub samples: u32,
    pub shading: MsaaShading,
}

pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        0.0
    } else if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        (v[v.len() / 2 - 1] + v[v.len() / 2]) / 2.0
    }
}

pub struct BenchConfig {
    pub width: u32,
    pub height: u32,
    pub frames: usize,
    pub warmup: usize,
}

/// The method name of a settings combination, as tables print it.
pub fn method_name(s: &Settings) -> String {
    let mut name: String = match s.renderer {
        RendererKind::Forward => "forward".into(),
        RendererKind::Deferred => format!("{:?}", s.light_volumes).to_lowercase(),
    };
    if s.msaa > 1 {
        name.push_str(&format!(" msaa{}", s.msaa));
        if s.renderer == RendererKind::Deferred {
            name.push_str(&format!(" {}", s.msaa_shading));
        }
    }
    name
}

pub fn measure(device: &Arc<Device>, base: &Settings, scene: &Scene, cfg: &BenchConfig) -> Result<Row> {
    let timed = Settings { stats: true, counters: false, capture: false, ..base.clone() };
    let mut r = Renderer::new(device, &timed, scene)?;
    let shading = r.settings().msaa_shading;
    for _ in 0..cfg.warmup {
        r.render(cfg.width, cfg.height)?;
    }
    let mut gpu = Vec::new();
    let mut cpu = Vec::new();
    let mut bin = Vec::new();
    let mut passes: Vec<(String, Vec<f64>)> = Vec::new();
    for _ in 0..cfg.frames.max(1) {
        let t = std::time::Instant::now();
        let f = r.render(cfg.width, cfg.height)?;
        cpu.push(t.elapsed().as_secs_f64() * 1e3);
        let s = f.stats.context("no stats")?;
        gpu.push(s.gpu_total_ms);
        bin.push(s.cluster_bin_ms);
        for (i, (name, ms)) in s.gpu_ms.into_iter().enumerate() {
            if passes.len() <= i {
                passes.push((name, Vec::new()));
            }
            passes[i].1.push(ms);
        }
    }
    drop(r);
    let floor_ms =
        if base.renderer == RendererKind::Deferred { lighting_floor(device, &timed, scene, cfg)? } else { 0.0 };
    // One more frame with the counters on, for the fragment counts behind the times.
    let mut counted = Renderer::new(device, &Settings { counters: true, ..timed.clone() }, scene)?;
    let stats = counted.render(cfg.width, cfg.height)?.stats.context("no stats")?;
    let clustered = base.light_volumes == LightVolumes::Clustered && base.renderer == RendererKind::Deferred;
    let light_fs = stats
        .fragment_invocations
        .iter()
        .filter(|(n, _)| n == "point_spot_lights" || n == "forward" || (clustered && n == "ambient_directional"))
        .map(|(_, v)| *v)
        .sum();
    let (lo, hi) = gpu.iter().fold((f64::MAX, 0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    Ok(Row {
        method: method_name(base),
        lights: scene.lights.len(),
        width: cfg.width,
        height: cfg.height,
        frames: gpu.len(),
        gpu_median_ms: median(&mut gpu),
        gpu_min_ms: lo,
        gpu_max_ms: hi,
        cpu_median_ms: median(&mut cpu),
        bin_median_ms: median(&mut bin),
        passes: passes.into_iter().map(|(n, mut v)| (n, median(&mut v))).collect(),
        floor_ms,
        shaded_fragments: stats.shaded_fragments,
        light_fs_invocations: light_fs,
        complex_pixels: stats.complex_pixels,
        samples: base.msaa,
        shading,
    })
}

/// With `--msaa-sweep`: what each multisampled deferred row's lighting pass costs beyond the
/// same method's single-sampled row, and that per pixel it lights per sample (the complex
/// pixels with `edges` and `list`, every pixel with `all`). Empty without such pairs.
pub fn msaa_summary(rows: &[Row]) -> String {
    // The lighting and, with the list, the compose subpass that completes it.
    let lighting = |r: &Row| {
        let of = |name: &str| r.passes.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
        of("lighting").map(|l| l + of("compose").unwrap_or(0.0))
    };
    let base = |r: &Row| r.method.split(" msaa").next().unwrap_or_default().to_string();
    let mut out = String::new();
    for r in rows.iter().filter(|r| r.samples > 1) {
        let single = rows.iter().find(|o| o.samples == 1 && o.lights == r.lights && base(o) == base(r));
        let (Some(l), Some(l1)) = (lighting(r), single.and_then(lighting)) else { continue };
        let per_sample = match r.shading {
            MsaaShading::All => u64::from(r.width) * u64::from(r.height),
            _ => r.complex_pixels,
        };
        if out.is_empty() {
            let _ = writeln!(
                out,
                "\nlighting beyond --msaa 1, per pixel lit per sample (edges, list: the complex pixels; all: every pixel)"
            );
            let _ = writeln!(
                out,
                "{:<28} {:>6} {:>9} {:>13} {:>11} {:>10} {:>14} {:>13}",
                "method", "lights", "complex %", "px per sample", "lighting ms", "msaa 1 ms", "extra ms", "extra us/px"
            );
        }
        let extra = l - l1;
        let per_px = if per_sample > 0 { format!("{:.3}", extra * 1e3 / per_sample as f64) } else { "-".into() };
        let _ = writeln!(
            out,
            "{:<28} {:>6} {:>9} {:>13} {:>11.1} {:>10.1} {:>14.1} {:>13}",
            r.method,
            r.lights,
            complex_share(r),
            per_sample,
            l,
            l1,
            extra,
            per_px
        );
    }
    out
}

/// The median GPU ms of the lighting subpass drawing only the floor (see [`Row::floor_ms`]):
/// the same renderer and frames otherwise, at most 5 timed frames.
fn lighting_floor(device: &Arc<Device>, timed: &Settings, scene: &Scene, cfg: &BenchConfig) -> Result<f64> {
    let mut r = Renderer::new(device, &Settings { lighting_floor: true, ..timed.clone() }, scene)?;
    for _ in 0..cfg.warmup.min(1) {
        r.render(cfg.width, cfg.height)?;
    }
    let mut ms = Vec::new();
    for _ in 0..cfg.frames.clamp(1, 5) {
        let s = r.render(cfg.width, cfg.height)?.stats.context("no stats")?;
        ms.extend(s.gpu_ms.iter().filter(|(n, _)| n == "lighting").map(|(_, v)| *v));
    }
    Ok(median(&mut ms))
}

/// Parses `lights=1,64,256`.
pub fn parse_sweep(s: &str) -> Result<Vec<usize>> {
    let Some(list) = s.strip_prefix("lights=") else { bail!("--sweep expects lights=N,N,... (got {s:?})") };
    list.split(',')
        .map(|n| n.trim().parse::<usize>().with_context(|| format!("--sweep: {n:?} is not a light count")))
        .collect()
}

/// The scene of a benchmark: the default scene with `extra` random lights.
pub fn scene_with_lights(base: &Scene, extra: usize, seed: u64) -> Scene {
    let mut s = base.clone();
    s.lights.extend(builtin::random_lights(extra, seed));
    s
}

pub fn table(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<20} {:>6} {:>10} {:>9} {:>9} {:>10} {:>7}  {:<40} {:>9} {:>13} {:>13} {:>9}",
        "method",
        "lights",
        "gpu med ms",
        "min",
        "max",
        "cpu med ms",
        "bin ms",
        "per pass (median ms)",
        "floor ms",
        "shaded frags",
        "light FS inv",
        "complex %"
    );
    for r in rows {
        let passes = r.passes.iter().map(|(n, v)| format!("{n} {v:.1}")).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            out,
            "{:<20} {:>6} {:>10.2} {:>9.2} {:>9.2} {:>10.2} {:>7.2}  {:<40} {:>9} {:>13} {:>13} {:>9}",
            r.method,
            r.lights,
            r.gpu_median_ms,
            r.gpu_min_ms,
            r.gpu_max_ms,
            r.cpu_median_ms,
            r.bin_median_ms,
            passes,
            floor_cell(r),
            r.shaded_fragments,
            r.light_fs_invocations,
            complex_share(r)
        );
    }
    out
}

/// The lighting floor and the lighting pass as a multiple of it, for the table.
fn floor_cell(r: &Row) -> String {
    let lighting = r.passes.iter().find(|(n, _)| n == "lighting").map(|(_, v)| *v);
    match lighting {
        Some(l) if r.floor_ms > 0.0 => format!("{:.1} {:.1}x", r.floor_ms, l / r.floor_ms),
        _ => "-".into(),
    }
}

/// The complex pixels' share of the frame, for the table (`-` without edge detection).
fn complex_share(r: &Row) -> String {
    if r.complex_pixels == 0 {
        return "-".into();
    }
    format!("{:.1}", 100.0 * r.complex_pixels as f64 / (r.width as f64 * r.height as f64))
}

pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from("method,lights,width,height,frames,gpu_median_ms,gpu_min_ms,gpu_max_ms,cpu_median_ms,bin_median_ms,passes,floor_ms,shaded_fragments,light_fs_invocations,complex_pixels\n");
    for r in rows {
        let passes = r.passes.iter().map(|(n, v)| format!("{n}={v:.3}")).collect::<Vec<_>>().join(";");
        let _ = writeln!(
            out,
            "{},{},{},{},{},{:.3},{:.3},{:.3},{:.3},{:.3},{},{:.3},{},{},{}",
            r.method,
            r.lights,
            r.width,
            r.height,
            r.frames,
            r.gpu_median_ms,
            r.gpu_min_ms,
            r.gpu_max_ms,
            r.cpu_median_ms,
            r.bin_median_ms,
            passes,
            r.floor_ms,
            r.shaded_fragments,
            r.light_fs_invocations,
            r.complex_pixels
        );
    }
    out
}

/// All methods of a sweep: every light-volume method and the forward renderer.
pub fn sweep_methods(base: &Settings) -> Vec<Settings> {
    let mut v: Vec<Settings> = LightVolumes::VARIANTS
        .iter()
        .map(|&m| Settings { renderer: RendererKind::Deferred, light_volumes: m, ..base.clone() })
        .collect();
    v.push(Settings { renderer: RendererKind::Forward, ..base.clone() });
    v
}

/// Line chart of median GPU frame time against light count, one line per method
/// ([`vkdefer::profile::sweep_svg`]).
pub fn sweep_chart(rows: &[Row], path: &std::path::Path) -> Result<()> {
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in rows {
        let point = (r.lights.max(1) as f64, r.gpu_median_ms.max(1e-3));
        match series.iter_mut().find(|(m, _)| *m == r.method) {
            Some((_, pts)) => pts.push(point),
            None => series.push((r.method.clone(), vec![point])),
        }
    }
    let (w, h) = rows.first().map(|r| (r.width, r.height)).unwrap_or((0, 0));
    let svg = vkdefer::profile::sweep_svg(&format!("GPU frame time against light count ({w}x{h}, median)"), &series);
    std::fs::write(path, svg).map_err(|e| anyhow::anyhow!("chart {}: {e}", path.display()))
}

#[derive(Args, Clone)]
pub(crate) struct BenchArgs {
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
    /// Timed frames per configuration (the median is reported).
    #[arg(long, default_value_t = 10)]
    pub(crate) frames: usize,
    /// Untimed frames first.
    #[arg(long, default_value_t = 2)]
    pub(crate) warmup: usize,
    /// Series over light counts, every method: `lights=1,64,256,1024`.
    #[arg(long, value_name = "lights=N,N,...")]
    pub(crate) sweep: Option<String>,
    /// With --sweep: a method whose median GPU frame exceeded this many milliseconds is not
    /// run at the higher light counts (each frame would only be slower).
    #[arg(long, value_name = "MS", default_value_t = 15_000.0)]
    pub(crate) sweep_budget_ms: f64,
    /// Each of these sample counts in turn, e.g. `1,4` (overrides --msaa); every count above
    /// 1 also runs with --msaa-shading all, so edge-only and every-sample shading compare in
    /// one sitting. The table's `complex %` is the share of pixels lit per sample.
    #[arg(long, value_delimiter = ',', value_parser = vkdefer::settings::parse_msaa, value_name = "N,N,...")]
    pub(crate) msaa_sweep: Vec<u32>,
    /// Also write the rows as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) csv: Option<PathBuf>,
    /// With --sweep: the chart of frame time against light count.
    #[arg(long, value_name = "FILE.svg", default_value = "bench-sweep.svg")]
    pub(crate) chart: PathBuf,
}

pub(crate) fn bench_cmd(args: &BenchArgs) -> Result<()> {
    let f = &args.frame;
    f.check()?;
    let loaded = f.load()?;
    let device = f.device()?;
    // --lights is swept or added per run below, not to the base scene.
    let mut base_scene = loaded.scene.clone();
    base_scene.lights.truncate(base_scene.lights.len() - f.src.lights);
    let base = loaded.settings.clone();
    let cfg = BenchConfig { width: f.size.width, height: f.size.height, frames: args.frames, warmup: args.warmup };
    let runs: Vec<(Settings, usize)> = match &args.sweep {
        Some(s) => {
            parse_sweep(s)?.into_iter().flat_map(|n| sweep_methods(&base).into_iter().map(move |m| (m, n))).collect()
        }
        None => vec![(base.clone(), f.src.lights)],
    };
    // --msaa-sweep: every run at each sample count (and every-sample and list shading beside edges).
    let runs: Vec<(Settings, usize)> = if args.msaa_sweep.is_empty() {
        runs
    } else {
        let shadings = |m: u32, s: &Settings| {
            if m > 1 && s.renderer == RendererKind::Deferred {
                vec![MsaaShading::Edges, MsaaShading::All, MsaaShading::List]
            } else {
                vec![MsaaShading::Edges]
            }
        };
        runs.iter()
            .flat_map(|(s, n)| {
                args.msaa_sweep.iter().flat_map(move |&m| {
                    shadings(m, s).into_iter().map(move |sh| (Settings { msaa: m, msaa_shading: sh, ..s.clone() }, *n))
                })
            })
            .collect()
    };
    // With a render scale below 1 the scene's size beside the output's.
    let scaled = match base.render_scale {
        r if r < 1.0 => {
            let side = |n: u32| ((n as f32 * r).round() as u32).clamp(1, n.max(1));
            format!(" (render scale {r:.2}: the scene at {}x{})", side(f.size.width), side(f.size.height))
        }
        _ => String::new(),
    };
    eprintln!(
        "bench: {} configuration(s) on {}, {}x{}{scaled}, {} frames each",
        runs.len(),
        device.info.name,
        f.size.width,
        f.size.height,
        args.frames
    );
    let mut rows = Vec::new();
    let mut over_budget: Vec<String> = Vec::new();
    for (i, (settings, n)) in runs.iter().enumerate() {
        let method = method_name(settings);
        if over_budget.contains(&method) {
            eprintln!("[{}/{}] {method} with {n} extra lights: skipped (over --sweep-budget-ms)", i + 1, runs.len());
            continue;
        }
        let scene = scene_with_lights(&base_scene, *n, f.src.seed);
        let row = measure(&device, settings, &scene, &cfg)?;
        eprintln!("[{}/{}] {} with {} lights: {:.1} ms", i + 1, runs.len(), row.method, row.lights, row.gpu_median_ms);
        if args.sweep.is_some() && row.gpu_median_ms > args.sweep_budget_ms {
            over_budget.push(method);
        }
        rows.push(row);
    }
    print!("{}", table(&rows));
    print!("{}", msaa_summary(&rows));
    if let Some(path) = &args.csv {
        std::fs::write(path, csv(&rows)).with_context(|| format!("cannot write {}", path.display()))?;
    }
    if args.sweep.is_some() {
        sweep_chart(&rows, &args.chart)?;
        eprintln!("bench: wrote {}", args.chart.display());
    }
    check_validation(&device)
}
