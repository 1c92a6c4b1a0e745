//! The renderer: settings, the scene on the GPU, and frame recording for the
//! deferred plan (G-buffer → stencil-marked lights → tonemap) and the forward reference.

pub mod frame;
pub mod gbuffer;
pub mod plan;
pub mod readback;
mod renderer;
pub mod targets;

pub use gbuffer::Preset;
pub use plan::{Plan, PlanSettings, RendererKind};
pub use readback::{Capture, RenderedFrame};
pub use renderer::{FrameStats, Output, Renderer};

/// How point and spot lights find their pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightVolumes {
    /// Two-sided stencil marking of the volume, then shade marked pixels once.
    Stencil,
    /// Front-face-culled volume with a depth test; no stencil.
    Backface,
    /// Every light shades every pixel.
    Fullscreen,
}

/// Tonemapping operator of the resolve subpass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Tonemap {
    None = 0,
    Reinhard = 1,
    Aces = 2,
}

impl Tonemap {
    /// The CPU twin of `shaders/common/tonemap.glsl`.
    pub fn apply(self, c: f32) -> f32 {
        let c = c.max(0.0);
        match self {
            Tonemap::None => c.min(1.0),
            Tonemap::Reinhard => c / (1.0 + c),
            Tonemap::Aces => ((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)).clamp(0.0, 1.0),
        }
    }
}

/// Everything that selects how a frame is rendered.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub renderer: RendererKind,
    pub gbuffer: Preset,
    pub light_volumes: LightVolumes,
    pub tonemap: Tonemap,
    pub exposure: f32,
    /// Keep G-buffer and depth for readback.
    pub capture: bool,
    /// Collect GPU timestamps per subpass.
    pub stats: bool,
    /// Also count fragments: pipeline statistics and one occlusion query per light draw
    /// (these cost time, so benchmarks time frames without them).
    pub counters: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            renderer: RendererKind::Deferred,
            gbuffer: Preset::Compact,
            light_volumes: LightVolumes::Stencil,
            tonemap: Tonemap::Aces,
            exposure: 1.0,
            capture: false,
            stats: false,
            counters: false,
        }
    }
}

/// Linear → sRGB transfer function (what an `_SRGB` format does on store).
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB → linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
