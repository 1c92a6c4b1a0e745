//! `vkdefer demo`: the windowed demo (the window and event loop are in `crate::app`).

use super::args::{FrameArgs, OnOff};
use crate::cli::Result;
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
    /// Keys pressed one every 4 frames, e.g. `OBXLTF0-` (letters, digits, `-`, `[`, `]`), for tests.
    #[arg(long, hide = true, default_value = "")]
    pub(crate) key_script: String,
    /// Start with the light animation paused (Space toggles it).
    #[arg(long)]
    pub(crate) paused: bool,
    /// With --frames: afterwards show every debug view once and write DIR/<view>.png of each.
    #[arg(long, value_name = "DIR", requires = "frames")]
    pub(crate) view_screenshots: Option<PathBuf>,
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
