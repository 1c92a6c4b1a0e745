//! The `vkdefer` command line: one file per subcommand ([`render`], [`demo`], [`bench`],
//! [`profile`], [`devices`]) and the arguments they share ([`args`]). The settings flags are
//! not declared here: [`vkdefer::settings::SettingsPatch`] derives them (help, parsers and
//! limits beside its fields), flattened into `render`, `demo`, `bench` and `profile`. Errors
//! become `anyhow` here, at the binary's edge.

pub(crate) mod args;
pub(crate) mod bench;
pub(crate) mod demo;
pub(crate) mod devices;
pub(crate) mod gallery;
pub(crate) mod profile;
pub(crate) mod render;

use clap::{Parser, Subcommand};

pub(crate) use anyhow::Result;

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
    #[command(after_help = crate::app::KEYS)]
    Demo(demo::DemoArgs),
    /// Render the scene offscreen (no display needed) and write a PNG.
    Render(render::RenderArgs),
    /// Measure frame times: median/min/max GPU and CPU time and per-pass GPU time;
    /// `--sweep lights=1,64,256` compares every light-volume method and the forward renderer.
    Bench(bench::BenchArgs),
    /// Memory traffic per G-buffer format: the same scene with each preset; bytes moved per
    /// frame per attachment (immediate and tiled models), GPU time per pass, PSNR against
    /// `report`; writes profile.csv, profile.json and profile.svg.
    ///
    /// The immediate model (desktop GPUs, lavapipe) charges every access to memory: each
    /// attachment's clear, load and store over its whole size, and per fragment counted by
    /// GPU queries its writes, input-attachment reads, blends, depth tests and samples. The
    /// tiled model (tile-based GPUs with subpass merging) charges only the loads and stores
    /// of non-transient attachments and the sampled reads while a pass's colour bits per
    /// pixel fit the tile budget (--tile-bits); a pass over it is charged as immediate.
    /// In both, what the frame skips moves nothing: a shadow tile kept from an earlier frame
    /// is not charged, one rendered is charged its rectangle (clear, store) and its counted
    /// caster samples. The table shows the steady frame (maps kept) and, where it differs,
    /// the first frame (every map rendered); the G-buffer attachments' bytes are shown
    /// apart, with their share of the frame. The rules: src/profile/traffic.rs.
    Profile(profile::ProfileArgs),
    /// List the Vulkan devices vkdefer can use (indices and names for --device).
    Devices(args::GpuArgs),
    /// Render every glTF model of a folder in the Khronos sample layout on the default stage,
    /// each beside its reference screenshot, into one labelled contact sheet (PNG).
    Gallery(gallery::GalleryArgs),
}

/// The command tree: every subcommand with its flags, as `--help` shows them.
#[cfg(test)]
pub(crate) fn command() -> clap::Command {
    <Cli as clap::CommandFactory>::command()
}

/// Parses the command line, runs the subcommand and exits with 1 (after printing the error
/// chain) when it fails; clap exits with 2 on a usage error.
pub fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).format_timestamp(None).init();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Demo(a) => demo::demo(a),
        Command::Render(a) => render::render(a),
        Command::Bench(a) => bench::bench_cmd(a),
        Command::Profile(a) => profile::profile(a),
        Command::Devices(a) => devices::devices(a),
        Command::Gallery(a) => gallery::gallery(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
