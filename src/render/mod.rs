//! The renderer: settings, the scene on the GPU, and frame recording for the
//! deferred plan (G-buffer → stencil-marked lights → tonemap) and the forward reference.

pub mod decode;
pub mod exposure;
pub mod frame;
pub mod gbuffer;
pub mod materials;
mod passes;
pub mod plan;
mod queries;
pub mod readback;
mod renderer;
pub mod scene_gpu;
pub mod targets;
pub mod textures;

pub use frame::FrameScene;
pub use gbuffer::Preset;
pub use plan::{Plan, PlanSettings, RendererKind};
pub use readback::{psnr, Capture, RenderedFrame};
pub use renderer::{BuildTimings, FrameStats, Output, Renderer};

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

/// What the frame shows: the image, a decoded G-buffer target, or a light debug view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DebugView {
    /// The lit, tonemapped image.
    #[default]
    Final = 0,
    Albedo = 1,
    /// View-space normal × 0.5 + 0.5.
    Normal = 2,
    Specular = 3,
    /// Linear view distance: white at the eye, black at 30 units.
    Depth = 4,
    /// View-space position reconstructed from the G-buffer: 0.05 per unit around 0.5.
    Position = 5,
    /// The HDR light accumulation before tonemapping (clamped to 1).
    Accumulation = 6,
    /// The final image with every light volume drawn as a wireframe.
    LightVolumes = 7,
    /// How many lights shade each pixel (0 black, 64 white).
    LightHeat = 8,
    /// The blurred SSAO term (white: unoccluded); needs SSAO on.
    Ao = 9,
    /// The bloom term added to the image, before exposure; needs bloom on.
    Bloom = 10,
}

impl DebugView {
    pub const ALL: [DebugView; 11] = [
        DebugView::Final,
        DebugView::Albedo,
        DebugView::Normal,
        DebugView::Specular,
        DebugView::Depth,
        DebugView::Position,
        DebugView::Accumulation,
        DebugView::LightVolumes,
        DebugView::LightHeat,
        DebugView::Ao,
        DebugView::Bloom,
    ];

    /// Views that replace lighting by a decoded G-buffer target.
    pub fn shows_gbuffer(self) -> bool {
        matches!(
            self,
            DebugView::Albedo | DebugView::Normal | DebugView::Specular | DebugView::Depth | DebugView::Position
        )
    }

    /// Views drawn by the lighting subpass's debug pipeline instead of the lights.
    pub fn replaces_lighting(self) -> bool {
        self.shows_gbuffer() || self == DebugView::Ao
    }

    /// The setting a view needs, when it is off: a message for the user.
    pub fn requirement(self, s: &Settings) -> Option<&'static str> {
        match self {
            DebugView::Ao if !s.ssao.enabled || s.renderer != RendererKind::Deferred => {
                Some("the AO view needs SSAO on (--ssao on) and the deferred renderer")
            }
            DebugView::Bloom if !s.bloom.enabled => Some("the bloom view needs bloom on (--bloom on)"),
            _ => None,
        }
    }

    pub fn next(self) -> DebugView {
        DebugView::ALL[(self as usize + 1) % DebugView::ALL.len()]
    }
}

/// Anti-aliasing of the LDR image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Antialias {
    #[default]
    None,
    /// FXAA in a post pass over the tonemapped image.
    Fxaa,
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

/// Screen-space ambient occlusion (deferred renderer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SsaoSettings {
    pub enabled: bool,
    /// Hemisphere samples per pixel.
    pub samples: u32,
    /// Hemisphere radius in world units.
    pub radius: f32,
    /// Depth bias in world units (against self-occlusion).
    pub bias: f32,
    /// Contrast: the occlusion term is raised to this power.
    pub power: f32,
}

impl Default for SsaoSettings {
    fn default() -> Self {
        SsaoSettings { enabled: false, samples: 16, radius: 0.6, bias: 0.02, power: 1.5 }
    }
}

/// HDR bloom: the luminance above `threshold`, blurred by a chain of `levels` half-size
/// images, added with `intensity` times its energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BloomSettings {
    pub enabled: bool,
    pub threshold: f32,
    pub intensity: f32,
    pub levels: u32,
}

impl Default for BloomSettings {
    fn default() -> Self {
        BloomSettings { enabled: false, threshold: 1.0, intensity: 0.2, levels: plan::BLOOM_LEVELS }
    }
}

/// Everything that selects how a frame is rendered.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    pub renderer: RendererKind,
    pub gbuffer: Preset,
    /// Per-target format overrides of the preset.
    pub gbuffer_formats: Vec<gbuffer::FormatOverride>,
    pub light_volumes: LightVolumes,
    pub tonemap: Tonemap,
    /// Exposure; with `auto_exposure`, a compensation factor on the metered exposure.
    pub exposure: f32,
    /// Exposure from the average log luminance of the previous frame (`render::exposure`).
    pub auto_exposure: bool,
    pub ssao: SsaoSettings,
    pub bloom: BloomSettings,
    pub aa: Antialias,
    /// Draw every point and spot light as a small emissive sphere (its radiance).
    pub bulbs: bool,
    /// Keep G-buffer and depth for readback.
    pub capture: bool,
    /// What the frame shows (deferred renderer only).
    pub debug_view: DebugView,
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
            gbuffer_formats: Vec::new(),
            light_volumes: LightVolumes::Stencil,
            tonemap: Tonemap::Aces,
            exposure: 1.0,
            auto_exposure: false,
            ssao: SsaoSettings::default(),
            bloom: BloomSettings::default(),
            aa: Antialias::None,
            bulbs: false,
            capture: false,
            debug_view: DebugView::Final,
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
