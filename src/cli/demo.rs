//! `vkdefer demo`: the windowed demo (the window and event loop are in `crate::app`).

use super::args::{FrameArgs, OnOff};
use crate::app::TargetFps;
use crate::cli::Result;
use anyhow::Context as _;
use clap::Args;
use std::path::PathBuf;
use vkdefer::settings::Settings;

#[derive(Args, Clone)]
pub(crate) struct DemoArgs {
    #[command(flatten)]
    pub(crate) frame: FrameArgs,
    /// on: FIFO (capped to the display); off: MAILBOX or IMMEDIATE where available.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub(crate) vsync: OnOff,
    /// Exit after N frames.
    #[arg(long)]
    pub(crate) frames: Option<u64>,
    /// With --frames: write a PNG of the presented image of the last frame.
    #[arg(long, requires = "frames")]
    pub(crate) screenshot: Option<PathBuf>,
    /// Scripted resizes (down to 1x1) and a minimize/restore, for tests.
    #[arg(long, hide = true)]
    pub(crate) resize_script: bool,
    /// Keys pressed one every 4 frames, e.g. `OBXLTF0-` (letters, digits, `-`, `[`, `]`, `!` for F1), for tests.
    #[arg(long, hide = true, default_value = "")]
    pub(crate) key_script: String,
    /// Start with the light animation paused (Space toggles it).
    #[arg(long)]
    pub(crate) paused: bool,
    /// The control and profiling overlay (F1 shows/hides it).
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub(crate) overlay: OnOff,
    /// Whether screenshots (F12, --screenshot) include the overlay.
    #[arg(long, value_enum, default_value_t = OnOff::Off)]
    pub(crate) screenshot_overlay: OnOff,
    /// Scripted clicks on overlay widgets, e.g. `SSAO@8,FXAA@16` (widget label @ frame), for tests.
    #[arg(long, hide = true, default_value = "")]
    pub(crate) click_script: String,
    /// Load a model file at a frame as if dropped on the window, e.g. `model.gltf@8`, for tests.
    #[arg(long, hide = true, value_name = "FILE@FRAME")]
    pub(crate) drop_script: Option<String>,
    /// With --frames: afterwards show every debug view once and write DIR/<view>.png of each.
    #[arg(long, value_name = "DIR", requires = "frames")]
    pub(crate) view_screenshots: Option<PathBuf>,
    /// Dynamic resolution: every 8 frames the render scale (0.25..=1) follows the measured
    /// frame time towards this many frames per second, with hysteresis; switches TAA on unless
    /// --render-scale is below 1. `auto`: 12 on a CPU device (lavapipe, SwiftShader), off on a
    /// GPU; `off`: the scale stays.
    #[arg(long, value_name = "auto|off|FPS", value_parser = parse_fps, default_value = "auto")]
    pub(crate) target_fps: TargetFps,
}

/// `--target-fps`: auto, off, or a positive number of frames per second, at most 1000.
fn parse_fps(s: &str) -> std::result::Result<TargetFps, String> {
    match s {
        "auto" => Ok(TargetFps::Auto),
        "off" => Ok(TargetFps::Off),
        _ => match s.parse::<f32>() {
            Ok(v) if v > 0.0 && v <= 1000.0 => Ok(TargetFps::Fps(v)),
            _ => Err(format!("expected auto, off or frames per second in (0, 1000], got {s:?}")),
        },
    }
}

pub(crate) fn demo(args: &DemoArgs) -> Result<()> {
    let f = &args.frame;
    f.check()?;
    let loaded = f.load()?;
    crate::app::run(crate::app::DemoOptions {
        validation: f.gpu.validation,
        device: f.gpu.device.clone(),
        width: f.size.width,
        height: f.size.height,
        // Counters (occlusion and pipeline-statistics queries) feed the overlay's shaded
        // fragments and traffic numbers.
        // The shadow size as chosen: the demo resolves `auto` for each window size.
        settings: {
            let mut s = Settings { stats: true, counters: args.overlay == OnOff::On, ..loaded.settings };
            s.shadows.size = loaded.shadow_size;
            s
        },
        target_fps: args.target_fps,
        scene: loaded.scene,
        vsync: args.vsync == OnOff::On,
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        resize_script: args.resize_script,
        key_script: args.key_script.clone(),
        paused: args.paused,
        view_screenshots: args.view_screenshots.clone(),
        overlay: args.overlay == OnOff::On,
        screenshot_overlay: args.screenshot_overlay == OnOff::On,
        click_script: crate::app::parse_click_script(&args.click_script)?,
        random_lights: (f.src.lights, f.src.seed),
        drop_script: match &args.drop_script {
            Some(text) => {
                let (file, frame) = text.rsplit_once('@').context("--drop-script: use FILE@FRAME")?;
                Some((PathBuf::from(file), frame.parse().context("--drop-script: the frame")?))
            }
            None => None,
        },
    })
}
