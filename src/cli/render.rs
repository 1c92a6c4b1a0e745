//! `vkdefer render`: one frame offscreen, written as a PNG (and optionally the decoded
//! G-buffer and the frame's statistics).

use super::args::{check_validation, FrameArgs};
use crate::cli::Result;
use anyhow::{bail, Context as _};
use clap::Args;
use std::path::PathBuf;
use vkdefer::render::Renderer;
use vkdefer::settings::{choice, Antialias, DebugView, RendererKind, Settings};

#[derive(Args, Clone)]
pub(crate) struct RenderArgs {
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
    /// Output PNG file.
    #[arg(long, short, default_value = "frame.png")]
    pub(crate) out: PathBuf,
    /// What to show: the final image, a decoded G-buffer target or a light debug view.
    #[arg(long, value_parser = choice::<DebugView>(), default_value_t = DebugView::Final)]
    pub(crate) view: DebugView,
    /// Also write every G-buffer attribute decoded to a viewable PNG in DIR (albedo, normal,
    /// specular, depth linearized, position), decoded on the CPU from the stored targets.
    #[arg(long, value_name = "DIR")]
    pub(crate) dump_gbuffer: Option<PathBuf>,
    /// Write per-pass GPU times and pipeline statistics of the frame to this JSON file.
    #[arg(long, value_name = "FILE.json")]
    pub(crate) stats: Option<PathBuf>,
    /// Print each G-buffer preset's targets, formats and bits per pixel, and exit.
    #[arg(long)]
    pub(crate) list_gbuffers: bool,
    /// Print progress and timings to stderr.
    #[arg(long, short)]
    pub(crate) verbose: bool,
}

pub(crate) fn render(args: &RenderArgs) -> Result<()> {
    if args.list_gbuffers {
        print!("{}", vkdefer::render::gbuffer::describe_presets());
        return Ok(());
    }
    let f = &args.frame;
    f.check()?;
    // Fail on an unwritable output before spending time on the GPU; a failure after this
    // leaves no empty file behind (one that was there already is kept as it was).
    let existed = args.out.exists();
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(&args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let rendered = render_to_out(args);
    if rendered.is_err() && !existed {
        let _ = std::fs::remove_file(&args.out);
    }
    rendered
}

/// Loads, renders and writes `args.out` (checked writable).
fn render_to_out(args: &RenderArgs) -> Result<()> {
    let f = &args.frame;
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
    if settings.capture && settings.msaa > 1 {
        bail!(
            "--dump-gbuffer reads the G-buffer back, and multisampled images cannot be copied to a buffer: use --msaa 1 \
             (this run has --msaa {})",
            settings.msaa
        );
    }
    let mut exposure = settings.exposure;
    let result = (|| -> Result<()> {
        let mut renderer = Renderer::new(&device, &settings, scene)?;
        let t1 = std::time::Instant::now();
        // TAA resolves each frame against the ones before it: a still camera converges over
        // one jitter cycle (longer at a lower render scale), so a headless TAA render draws the
        // cycle and writes its last frame.
        if settings.aa == Antialias::Taa {
            if !f.src.quiet {
                let (n, scale) = (renderer.jitter_phases(), settings.render_scale);
                eprintln!("render: TAA converges over {n} frames (one jitter cycle at render scale {scale})");
            }
            for _ in 1..renderer.jitter_phases() {
                renderer.render(f.size.width, f.size.height)?;
            }
        }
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
                let path = dir.join(format!("{}.png", crate::app::view_name(view)));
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
        (settings.shadows.enabled, "shadows"),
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
