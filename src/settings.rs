//! Everything that selects how a frame is rendered: [`Settings`] and the enums it is made of.
//!
//! This module sits below both [`crate::scene`] (scene files choose settings) and
//! the renderer (`render`, which re-exports everything here), and imports neither. The enums
//! derive serde with the names the command line and scene files use; their command-line
//! parsers are built from [`Choice`] ([`choice`]). [`SettingsPatch`] derives clap's `Args`:
//! it is the one description of each setting's flag, scene-file key and limits.

use ash::vk;
use serde::{Deserialize, Serialize};

pub mod patch;
pub use patch::{limits, parse_msaa, Exposure, Invalid, SettingsPatch, SizeChoice};

/// A setting chosen by name on the command line or in a scene file: its variants, and the
/// name and `--help` line of each. `name` is also the serde name.
pub trait Choice: Copy + PartialEq + 'static {
    /// Every variant, in the order `--help` lists them.
    const VARIANTS: &'static [Self];
    /// What the command line and scene files call the variant.
    fn name(self) -> &'static str;
    /// The variant's line in `--help` (empty: none).
    fn help(self) -> &'static str {
        ""
    }
    /// The variant called `name`.
    fn from_name(name: &str) -> Option<Self> {
        Self::VARIANTS.iter().copied().find(|v| v.name() == name)
    }
    /// The variant after this one in [`Choice::VARIANTS`], the first after the last.
    fn next(self) -> Self {
        let i = Self::VARIANTS.iter().position(|v| *v == self).map_or(0, |i| i + 1);
        Self::VARIANTS[i % Self::VARIANTS.len()]
    }
}

/// The command-line parser of a [`Choice`]: its names are the possible values (listed with
/// their help by `--help`, and by clap's error for a wrong value).
pub fn choice<T: Choice + Send + Sync>() -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    let values = T::VARIANTS.iter().map(|v| match v.help() {
        "" => PossibleValue::new(v.name()),
        help => PossibleValue::new(v.name()).help(help),
    });
    PossibleValuesParser::new(values).map(|name| T::from_name(&name).expect("clap checked the name"))
}

/// `Display` and `FromStr` through [`Choice`]'s names.
macro_rules! choice_str {
    ($t:ty) => {
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(Choice::name(*self))
            }
        }
        impl std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                <$t as Choice>::from_name(s).ok_or_else(|| {
                    let names: Vec<&str> = <$t as Choice>::VARIANTS.iter().map(|v| v.name()).collect();
                    format!("unknown value {s:?}; one of {}", names.join(", "))
                })
            }
        }
    };
}

/// Which renderer a frame uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RendererKind {
    /// G-buffer, stencil-marked light volumes, tonemap: one render pass, three subpasses.
    Deferred,
    /// One pass that loops over every light per fragment: the reference (oracle).
    Forward,
}

impl Choice for RendererKind {
    const VARIANTS: &'static [Self] = &[RendererKind::Deferred, RendererKind::Forward];
    fn name(self) -> &'static str {
        match self {
            RendererKind::Deferred => "deferred",
            RendererKind::Forward => "forward",
        }
    }
    fn help(self) -> &'static str {
        match self {
            RendererKind::Deferred => {
                "G-buffer, stencil-marked light volumes, tonemap: one render pass, three subpasses"
            }
            RendererKind::Forward => "One pass that loops over every light per fragment: the reference (oracle)",
        }
    }
}
choice_str!(RendererKind);

/// A G-buffer layout. Its targets, formats and sizes are in `render::gbuffer`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Base colour × occlusion + metallic RGBA8 sRGB, octahedral normal + roughness + specular
    /// A2B10G10R10; position from depth (64 bits).
    Compact,
    /// Base colour + metallic RGBA8 sRGB, octahedral normal + roughness A2B10G10R10, occlusion +
    /// specular RG8; position from depth (80 bits).
    Standard,
    /// Position + occlusion RGBA16F, octahedral normal + roughness + specular RGBA16F, base
    /// colour + metallic RGBA8 sRGB (160 bits).
    Wide,
    /// The original report's layout: position, base colour, normal, metallic/roughness/occlusion/
    /// specular, tangent, binormal, normal map, all RGBA32F (896 bits).
    Report,
}

impl Preset {
    pub const ALL: [Preset; 4] = [Preset::Compact, Preset::Standard, Preset::Wide, Preset::Report];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Compact => "compact",
            Preset::Standard => "standard",
            Preset::Wide => "wide",
            Preset::Report => "report",
        }
    }
}

impl Choice for Preset {
    const VARIANTS: &'static [Self] = &Preset::ALL;
    fn name(self) -> &'static str {
        Preset::name(self)
    }
    fn help(self) -> &'static str {
        match self {
            Preset::Compact => {
                "base colour x occlusion + metallic RGBA8 sRGB, octahedral normal + roughness + specular A2B10G10R10; position from depth (64 bits)"
            }
            Preset::Standard => {
                "base colour + metallic RGBA8 sRGB, octahedral normal + roughness A2B10G10R10, occlusion + specular RG8; position from depth (80 bits)"
            }
            Preset::Wide => {
                "position + occlusion RGBA16F, octahedral normal + roughness + specular RGBA16F, base colour + metallic RGBA8 sRGB (160 bits)"
            }
            Preset::Report => {
                "The original report's layout: position, base colour, normal, metallic/roughness/occlusion/specular, tangent, binormal, normal map, all RGBA32F (896 bits)"
            }
        }
    }
}
choice_str!(Preset);

/// How point and spot lights find their pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightVolumes {
    /// Two-sided stencil marking of the volume, then shade marked pixels once.
    Stencil,
    /// Front-face-culled volume with a depth test; no stencil.
    Backface,
    /// Every light shades every pixel.
    Fullscreen,
    /// Each light's bounding rectangle on the screen at the depth of its sphere's front.
    Quad,
    /// Lights binned into screen tiles x depth slices on the CPU; one full-screen draw loops
    /// over the pixel's cluster list.
    Clustered,
}

impl Choice for LightVolumes {
    const VARIANTS: &'static [Self] = &[
        LightVolumes::Stencil,
        LightVolumes::Backface,
        LightVolumes::Fullscreen,
        LightVolumes::Quad,
        LightVolumes::Clustered,
    ];
    fn name(self) -> &'static str {
        match self {
            LightVolumes::Stencil => "stencil",
            LightVolumes::Backface => "backface",
            LightVolumes::Fullscreen => "fullscreen",
            LightVolumes::Quad => "quad",
            LightVolumes::Clustered => "clustered",
        }
    }
    fn help(self) -> &'static str {
        match self {
            LightVolumes::Stencil => "Two-sided stencil marking of the volume, then shade marked pixels once",
            LightVolumes::Backface => "Front-face-culled volume with a depth test; no stencil",
            LightVolumes::Fullscreen => "Every light shades every pixel",
            LightVolumes::Quad => "Each light's bounding rectangle on the screen, depth-tested at its sphere's front",
            LightVolumes::Clustered => {
                "Lights binned per screen tile x depth slice; one full-screen draw loops over the list"
            }
        }
    }
}
choice_str!(LightVolumes);

/// What the frame shows: the image, a decoded G-buffer target, or a light debug view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DebugView {
    /// The lit, tonemapped image.
    #[default]
    Final = 0,
    /// Base colour.
    Albedo = 1,
    /// View-space normal × 0.5 + 0.5.
    Normal = 2,
    /// Metallic (red), roughness (green) and occlusion (blue) of the material.
    Material = 3,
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
    /// MSAA complex pixels (samples differ: shaded per sample) red over the dimmed image;
    /// needs `--msaa` above 1.
    #[serde(rename = "complex-pixels")]
    Complex = 11,
    /// The sun's shadow cascade of each pixel tinted (1 red, 2 green, 3 blue, 4 yellow; grey:
    /// none) over its grey-scale albedo; needs shadows on and the deferred renderer.
    ShadowCascades = 12,
    /// The shadow atlas, fitted to the window: each map's depth (white: the far plane,
    /// darker: nearer casters); needs shadows on and the deferred renderer.
    ShadowAtlas = 13,
    /// Screen-space motion of each pixel since the last frame (red: right, green: down, grey:
    /// still); needs `--aa taa`.
    Motion = 14,
}

impl DebugView {
    pub const ALL: [DebugView; 15] = [
        DebugView::Final,
        DebugView::Albedo,
        DebugView::Normal,
        DebugView::Material,
        DebugView::Depth,
        DebugView::Position,
        DebugView::Accumulation,
        DebugView::LightVolumes,
        DebugView::LightHeat,
        DebugView::Ao,
        DebugView::Bloom,
        DebugView::Complex,
        DebugView::ShadowCascades,
        DebugView::ShadowAtlas,
        DebugView::Motion,
    ];

    /// Views that replace lighting by a decoded G-buffer target.
    pub fn shows_gbuffer(self) -> bool {
        matches!(
            self,
            DebugView::Albedo | DebugView::Normal | DebugView::Material | DebugView::Depth | DebugView::Position
        )
    }

    /// Views drawn by the lighting subpass's debug pipeline instead of the lights.
    pub fn replaces_lighting(self) -> bool {
        self.shows_gbuffer()
            || matches!(self, DebugView::Ao | DebugView::Complex | DebugView::ShadowCascades | DebugView::ShadowAtlas)
    }

    /// The views of the shadow maps.
    pub fn shows_shadows(self) -> bool {
        matches!(self, DebugView::ShadowCascades | DebugView::ShadowAtlas)
    }

    /// The setting a view needs, when it is off: a message for the user.
    pub fn requirement(self, s: &Settings) -> Option<&'static str> {
        match self {
            DebugView::Ao if !s.ssao.enabled || s.renderer != RendererKind::Deferred => {
                Some("the AO view needs SSAO on (--ssao on) and the deferred renderer")
            }
            DebugView::Bloom if !s.bloom.enabled => Some("the bloom view needs bloom on (--bloom on)"),
            DebugView::Complex if s.msaa < 2 || s.renderer != RendererKind::Deferred => {
                Some("the complex-pixel view needs MSAA on (--msaa 4) and the deferred renderer")
            }
            DebugView::ShadowCascades | DebugView::ShadowAtlas
                if !s.shadows.enabled || s.renderer != RendererKind::Deferred =>
            {
                Some("the shadow views need shadows on (--shadows on) and the deferred renderer")
            }
            DebugView::Motion if s.aa != Antialias::Taa || s.renderer != RendererKind::Deferred => {
                Some("the motion view needs TAA on (--aa taa) and the deferred renderer")
            }
            _ => None,
        }
    }

    pub fn next(self) -> DebugView {
        let i = DebugView::ALL.iter().position(|&v| v == self).unwrap_or(0);
        DebugView::ALL[(i + 1) % DebugView::ALL.len()]
    }
}

impl Choice for DebugView {
    const VARIANTS: &'static [Self] = &DebugView::ALL;
    /// The command-line name (`light-volumes`), also used for screenshot file names.
    fn name(self) -> &'static str {
        match self {
            DebugView::Final => "final",
            DebugView::Albedo => "albedo",
            DebugView::Normal => "normal",
            DebugView::Material => "material",
            DebugView::Depth => "depth",
            DebugView::Position => "position",
            DebugView::Accumulation => "accumulation",
            DebugView::LightVolumes => "light-volumes",
            DebugView::LightHeat => "light-heat",
            DebugView::Ao => "ao",
            DebugView::Bloom => "bloom",
            DebugView::Complex => "complex-pixels",
            DebugView::ShadowCascades => "shadow-cascades",
            DebugView::ShadowAtlas => "shadow-atlas",
            DebugView::Motion => "motion",
        }
    }
    fn help(self) -> &'static str {
        match self {
            DebugView::Final => "The lit, tonemapped image",
            DebugView::Albedo => "Base colour",
            DebugView::Material => "Metallic (red), roughness (green) and occlusion (blue)",
            DebugView::Normal => "View-space normal × 0.5 + 0.5",
            DebugView::Depth => "Linear view distance: white at the eye, black at 30 units",
            DebugView::Position => "View-space position reconstructed from the G-buffer: 0.05 per unit around 0.5",
            DebugView::Accumulation => "The HDR light accumulation before tonemapping (clamped to 1)",
            DebugView::LightVolumes => "The final image with every light volume drawn as a wireframe",
            DebugView::LightHeat => "How many lights shade each pixel (0 black, 64 white)",
            DebugView::Ao => "The blurred SSAO term (white: unoccluded); needs SSAO on",
            DebugView::Bloom => "The bloom term added to the image, before exposure; needs bloom on",
            DebugView::Complex => "MSAA complex pixels (shaded per sample) in red; needs --msaa 2, 4 or 8",
            DebugView::ShadowCascades => {
                "The sun's shadow cascade per pixel tinted (1 red, 2 green, 3 blue, 4 yellow); needs shadows on"
            }
            DebugView::ShadowAtlas => {
                "The shadow atlas fitted to the window, depth per map (white: far plane); needs shadows on"
            }
            DebugView::Motion => "Screen-space motion since the last frame (red: right, green: down); needs --aa taa",
        }
    }
}
choice_str!(DebugView);

/// Anti-aliasing of the LDR image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Antialias {
    #[default]
    None,
    /// FXAA in a post pass over the tonemapped image.
    Fxaa,
    /// Temporal anti-aliasing: jittered frames, motion vectors, a resolve against the history.
    Taa,
}

impl Choice for Antialias {
    const VARIANTS: &'static [Self] = &[Antialias::None, Antialias::Fxaa, Antialias::Taa];
    fn name(self) -> &'static str {
        match self {
            Antialias::None => "none",
            Antialias::Fxaa => "fxaa",
            Antialias::Taa => "taa",
        }
    }
    fn help(self) -> &'static str {
        match self {
            Antialias::None => "",
            Antialias::Fxaa => "FXAA in a post pass over the tonemapped image",
            Antialias::Taa => {
                "Temporal: Halton-jittered frames resolved against a reprojected history (deferred, no MSAA)"
            }
        }
    }
}
choice_str!(Antialias);

/// Which pixels of a multisampled frame the lighting shades once per sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MsaaShading {
    /// The faster choice for the device ([`MsaaShading::resolve`]): `list` on a CPU device
    /// (lavapipe), `edges` on a GPU.
    #[default]
    Auto,
    /// Complex pixels only (their samples differ in depth or normal: marked in a stencil
    /// bit); every other pixel is shaded once from its first sample.
    Edges,
    /// Every sample of every pixel (the comparison baseline).
    All,
    /// The lighting runs single-sampled, once per pixel, and lists the complex pixels; a
    /// multisampled compose subpass copies each pixel's light into its samples and shades
    /// the listed pixels per sample (one point each, drawn indirectly).
    List,
}

impl MsaaShading {
    /// `Auto` made concrete for a device. A CPU rasterizer gets `list`: lavapipe runs a
    /// fragment shader that reads multisampled input attachments once per sample even at
    /// the per-pixel rate of a multisampled subpass (measured: the lighting floor with 400
    /// extra ALU steps costs 5.7x its single-sampled time when it reads them, 1.5x when it
    /// does not), so only a single-sampled lighting subpass shades a pixel once there; at
    /// 1280x720 the list's frame measured 0.5x the `all` frame and 0.3x the `edges` one. A
    /// GPU gets `edges`, the classic design for hardware whose per-pixel rate is one
    /// invocation (not measured: no GPU was available).
    pub fn resolve(self, cpu: bool) -> MsaaShading {
        match self {
            MsaaShading::Auto if cpu => MsaaShading::List,
            MsaaShading::Auto => MsaaShading::Edges,
            other => other,
        }
    }
}

impl Choice for MsaaShading {
    const VARIANTS: &'static [Self] = &[MsaaShading::Auto, MsaaShading::Edges, MsaaShading::All, MsaaShading::List];
    fn name(self) -> &'static str {
        match self {
            MsaaShading::Auto => "auto",
            MsaaShading::Edges => "edges",
            MsaaShading::All => "all",
            MsaaShading::List => "list",
        }
    }
    fn help(self) -> &'static str {
        match self {
            MsaaShading::Auto => {
                "The default: list on a CPU device such as lavapipe (which runs a shader reading the multisampled G-buffer per sample in a multisampled subpass), edges on a GPU"
            }
            MsaaShading::Edges => {
                "Per sample only where the samples differ (edge pixels, marked in a stencil bit); once elsewhere"
            }
            MsaaShading::All => "Every sample of every pixel (the baseline edge detection is compared with)",
            MsaaShading::List => {
                "Lighting once per pixel in a single-sampled subpass that lists the edge pixels; those are then shaded per sample"
            }
        }
    }
}
choice_str!(MsaaShading);

/// Sample counts `--msaa` accepts (the device may allow fewer: checked per format).
pub const MSAA_COUNTS: [u32; 4] = [1, 2, 4, 8];

/// Tonemapping operator of the resolve subpass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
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

impl Choice for Tonemap {
    const VARIANTS: &'static [Self] = &[Tonemap::None, Tonemap::Reinhard, Tonemap::Aces];
    fn name(self) -> &'static str {
        match self {
            Tonemap::None => "none",
            Tonemap::Reinhard => "reinhard",
            Tonemap::Aces => "aces",
        }
    }
}
choice_str!(Tonemap);

/// Screen-space ambient occlusion (deferred renderer).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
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

/// Shadow maps (`render::shadows`): cascaded for the first directional light, perspective for
/// spot lights; every light whose `shadows` flag is set casts them while this is on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ShadowSettings {
    pub enabled: bool,
    /// Cascades of the directional light's map (1..=4).
    pub cascades: u32,
    /// Width and height of one cascade and of a spot light's map at full size.
    pub size: ShadowSize,
    /// Point and spot lights with a shadow map per frame, chosen by estimated screen
    /// contribution (`render::shadows::select`); the sun's cascades do not count.
    pub budget: u32,
    /// Keep the map of a light that did not move (and of a cascade whose box did not move)
    /// instead of rendering it again (`render::shadows::TileCache`); off: every map renders
    /// every frame.
    pub cache: bool,
}

impl Default for ShadowSettings {
    fn default() -> Self {
        ShadowSettings { enabled: false, cascades: 4, size: ShadowSize::Auto, budget: 4, cache: true }
    }
}

/// Texels per side of one cascade (and of a spot light's map at full size): chosen, or
/// following the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadowSize {
    /// The frame's longer side rounded up to a power of two, within [`ShadowSize::AUTO`]:
    /// more texels than that add no detail a frame of that size shows, and the atlas of
    /// a small frame stays small. Resolved by whoever knows the frame size
    /// ([`ShadowSize::for_frame`]); a renderer given `Auto` uses [`ShadowSize::AUTO`]'s end.
    Auto,
    Texels(u32),
}

impl ShadowSize {
    /// The sizes `Auto` chooses from.
    pub const AUTO: std::ops::RangeInclusive<u32> = 512..=2048;

    /// `Auto` resolved for a `width` x `height` frame; a chosen size stays.
    pub fn for_frame(self, width: u32, height: u32) -> ShadowSize {
        match self {
            ShadowSize::Auto => ShadowSize::Texels(
                width
                    .max(height)
                    .max(1)
                    .checked_next_power_of_two()
                    .unwrap_or(u32::MAX)
                    .clamp(*Self::AUTO.start(), *Self::AUTO.end()),
            ),
            chosen => chosen,
        }
    }

    /// Texels per side (`Auto` not resolved for a frame: the largest it chooses).
    pub fn texels(self) -> u32 {
        match self {
            ShadowSize::Auto => *Self::AUTO.end(),
            ShadowSize::Texels(n) => n,
        }
    }
}

/// Most cascades of the directional light's shadow (`--shadow-cascades`).
pub const MAX_CASCADES: u32 = 4;
/// Spot lights with a shadow map per frame.
pub const MAX_SPOT_SHADOWS: usize = 4;
/// Point lights with a (six-face) shadow map per frame.
pub const MAX_POINT_SHADOWS: usize = 4;
/// Shadowed point and spot lights at most (`--shadow-budget`).
pub const MAX_BUDGET: u32 = (MAX_SPOT_SHADOWS + MAX_POINT_SHADOWS) as u32;

/// The cluster grid of `--light-volumes clustered` (and of the translucent surfaces' light
/// lists): square screen tiles of `tile_px` pixels times `slices` exponential view-depth
/// slices between the near plane and the farthest light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct ClusterGrid {
    pub tile_px: u32,
    pub slices: u32,
}

impl Default for ClusterGrid {
    fn default() -> Self {
        ClusterGrid { tile_px: 32, slices: 128 }
    }
}

/// Bloom levels with `--bloom on` (the same number as `render::plan::BLOOM_LEVELS`).
pub const BLOOM_LEVELS: u32 = 5;

/// HDR bloom: the luminance above `threshold`, blurred by a chain of `levels` half-size
/// images, added with `intensity` times its energy.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BloomSettings {
    pub enabled: bool,
    pub threshold: f32,
    pub intensity: f32,
    pub levels: u32,
}

impl Default for BloomSettings {
    fn default() -> Self {
        BloomSettings { enabled: false, threshold: 1.0, intensity: 0.2, levels: BLOOM_LEVELS }
    }
}

/// Formats a G-buffer target may be overridden to, by the name Vulkan gives them (without
/// `VK_FORMAT_`). `render::gbuffer` knows what each can store.
pub const OVERRIDE_FORMATS: &[(&str, vk::Format)] = &[
    ("R8G8B8A8_UNORM", vk::Format::R8G8B8A8_UNORM),
    ("R8G8B8A8_SRGB", vk::Format::R8G8B8A8_SRGB),
    ("R8G8B8A8_SNORM", vk::Format::R8G8B8A8_SNORM),
    ("A2B10G10R10_UNORM_PACK32", vk::Format::A2B10G10R10_UNORM_PACK32),
    ("B10G11R11_UFLOAT_PACK32", vk::Format::B10G11R11_UFLOAT_PACK32),
    ("R16G16_UNORM", vk::Format::R16G16_UNORM),
    ("R16G16_SNORM", vk::Format::R16G16_SNORM),
    ("R16G16_SFLOAT", vk::Format::R16G16_SFLOAT),
    ("R16G16B16A16_UNORM", vk::Format::R16G16B16A16_UNORM),
    ("R16G16B16A16_SNORM", vk::Format::R16G16B16A16_SNORM),
    ("R16G16B16A16_SFLOAT", vk::Format::R16G16B16A16_SFLOAT),
    ("R32G32_SFLOAT", vk::Format::R32G32_SFLOAT),
    ("R32G32B32A32_SFLOAT", vk::Format::R32G32B32A32_SFLOAT),
];

/// `TARGET=FORMAT`, e.g. `normal=R16G16B16A16_SFLOAT` (serde: that string). Checked against
/// the preset's targets by `render::gbuffer::layout`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct FormatOverride {
    pub target: String,
    pub format: vk::Format,
}

impl std::str::FromStr for FormatOverride {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (target, name) = s.split_once('=').ok_or_else(|| format!("expected TARGET=FORMAT, got {s:?}"))?;
        let name = name.trim().to_uppercase();
        let format = OVERRIDE_FORMATS.iter().find(|f| f.0 == name).map(|f| f.1).ok_or_else(|| {
            let names: Vec<&str> = OVERRIDE_FORMATS.iter().map(|f| f.0).collect();
            format!("unknown format {name:?}; one of {}", names.join(", "))
        })?;
        Ok(FormatOverride { target: target.trim().to_lowercase(), format })
    }
}

impl TryFrom<String> for FormatOverride {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<FormatOverride> for String {
    fn from(o: FormatOverride) -> String {
        let name = OVERRIDE_FORMATS.iter().find(|f| f.1 == o.format).map(|f| f.0.to_owned());
        format!("{}={}", o.target, name.unwrap_or_else(|| format!("{:?}", o.format)))
    }
}

/// Everything that selects how a frame is rendered.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    pub renderer: RendererKind,
    pub gbuffer: Preset,
    /// Per-target format overrides of the preset.
    pub gbuffer_formats: Vec<FormatOverride>,
    pub light_volumes: LightVolumes,
    /// The cluster grid (clustered lights and translucent surfaces' light lists).
    pub clusters: ClusterGrid,
    pub tonemap: Tonemap,
    /// Exposure; with `auto_exposure`, a compensation factor on the metered exposure.
    pub exposure: f32,
    /// Exposure from the average log luminance of the previous frame (`render::exposure`).
    pub auto_exposure: bool,
    pub ssao: SsaoSettings,
    pub bloom: BloomSettings,
    pub shadows: ShadowSettings,
    pub aa: Antialias,
    /// Samples per pixel of the G-buffer, depth/stencil and accumulation (1: no MSAA; one of
    /// [`MSAA_COUNTS`]). The resolve tonemaps each sample before averaging.
    pub msaa: u32,
    pub msaa_shading: MsaaShading,
    /// The scene renders at this fraction of the output size per side (in the top-left of
    /// images allocated at the output size), then TAA or a bilinear upscale fills the output.
    pub render_scale: f32,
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
    /// `bench`'s floor column: the lighting subpass draws only `shaders/lighting/floor.frag`
    /// (every G-buffer input read, the accumulation written, no lighting maths) in place of
    /// its lights. The image is not a lit one.
    pub lighting_floor: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            renderer: RendererKind::Deferred,
            gbuffer: Preset::Compact,
            gbuffer_formats: Vec::new(),
            light_volumes: LightVolumes::Clustered,
            clusters: ClusterGrid::default(),
            tonemap: Tonemap::Aces,
            exposure: 1.0,
            auto_exposure: false,
            ssao: SsaoSettings::default(),
            bloom: BloomSettings::default(),
            shadows: ShadowSettings::default(),
            aa: Antialias::None,
            msaa: 1,
            msaa_shading: MsaaShading::Auto,
            render_scale: 1.0,
            bulbs: false,
            capture: false,
            debug_view: DebugView::Final,
            stats: false,
            counters: false,
            lighting_floor: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Choice::name` is the serde name, so the command line and scene files agree.
    fn names_are_serde_names<T: Choice + Serialize + std::fmt::Debug>() {
        for &v in T::VARIANTS {
            assert_eq!(serde_json::to_value(v).unwrap(), serde_json::Value::from(v.name()), "{v:?}");
            assert_eq!(T::from_name(v.name()), Some(v));
        }
    }

    #[test]
    fn choice_names_match_serde() {
        names_are_serde_names::<RendererKind>();
        names_are_serde_names::<Preset>();
        names_are_serde_names::<LightVolumes>();
        names_are_serde_names::<MsaaShading>();
        names_are_serde_names::<DebugView>();
        names_are_serde_names::<Antialias>();
        names_are_serde_names::<Tonemap>();
        assert_eq!(DebugView::VARIANTS.len(), DebugView::ALL.len());
    }

    /// Which views decode the G-buffer, which replace the lights, which show shadows, and
    /// what each needs switched on: the table the renderer and the demo rely on.
    #[test]
    fn debug_views_say_what_they_draw_and_need() {
        use DebugView as V;
        let g = [V::Albedo, V::Normal, V::Material, V::Depth, V::Position];
        let replaces = [V::Ao, V::Complex, V::ShadowCascades, V::ShadowAtlas];
        for v in DebugView::ALL {
            assert_eq!(v.shows_gbuffer(), g.contains(&v), "{v:?}");
            assert_eq!(v.replaces_lighting(), g.contains(&v) || replaces.contains(&v), "{v:?}");
            assert_eq!(v.shows_shadows(), matches!(v, V::ShadowCascades | V::ShadowAtlas), "{v:?}");
        }
        let plain = Settings::default();
        let mut on = Settings { msaa: 4, ..Settings::default() };
        let taa = Settings { aa: Antialias::Taa, ..Settings::default() };
        (on.ssao.enabled, on.bloom.enabled, on.shadows.enabled) = (true, true, true);
        let forward = Settings { renderer: RendererKind::Forward, ..on.clone() };
        for v in DebugView::ALL {
            let needs = matches!(v, V::Ao | V::Bloom | V::Complex | V::ShadowCascades | V::ShadowAtlas | V::Motion);
            assert_eq!(v.requirement(&plain).is_some(), needs, "{v:?} with everything off");
            // The motion view needs TAA, which excludes MSAA: it is checked on its own.
            assert_eq!(v.requirement(&on).is_some(), v == V::Motion, "{v:?} with everything on");
            assert_eq!(v.requirement(&taa).is_some(), needs && v != V::Motion, "{v:?} with TAA on");
            let deferred_only = needs && v != V::Bloom;
            assert_eq!(v.requirement(&forward).is_some(), deferred_only, "{v:?} with the forward renderer");
            if let Some(m) = v.requirement(&plain) {
                assert!(m.contains("need") && m.contains("--"), "{v:?}: {m}");
            }
        }
        assert_eq!(V::ALL.map(|v| v.next()).map(|v| v as usize), std::array::from_fn(|i| (i + 1) % V::ALL.len()));
    }

    #[test]
    fn auto_msaa_shading_is_the_list_on_a_cpu_and_edges_on_a_gpu() {
        assert_eq!(MsaaShading::Auto.resolve(true), MsaaShading::List);
        assert_eq!(MsaaShading::Auto.resolve(false), MsaaShading::Edges);
        for chosen in [MsaaShading::Edges, MsaaShading::All, MsaaShading::List] {
            assert_eq!((chosen.resolve(true), chosen.resolve(false)), (chosen, chosen));
        }
        assert_eq!(Settings::default().msaa_shading, MsaaShading::Auto);
    }

    #[test]
    fn auto_shadow_size_follows_the_frame_s_longer_side() {
        let auto = |w, h| ShadowSize::Auto.for_frame(w, h).texels();
        assert_eq!([auto(320, 180), auto(180, 320), auto(640, 360), auto(1024, 768)], [512, 512, 1024, 1024]);
        assert_eq!([auto(1025, 10), auto(1280, 720), auto(3840, 2160), auto(1, 1)], [2048, 2048, 2048, 512]);
        assert_eq!(auto(u32::MAX, 1), 2048);
        assert_eq!(ShadowSize::Texels(64).for_frame(4000, 4000), ShadowSize::Texels(64));
        assert_eq!(ShadowSize::Auto.texels(), 2048);
        assert_eq!(Settings::default().shadows.size, ShadowSize::Auto);
    }

    #[test]
    fn settings_round_trip_through_serde() {
        let s = Settings {
            gbuffer: Preset::Wide,
            gbuffer_formats: vec!["normal=r16g16b16a16_sfloat".parse().unwrap()],
            debug_view: DebugView::LightHeat,
            ..Settings::default()
        };
        let json = serde_json::to_string(&s).unwrap();
        assert!(json.contains("\"normal=R16G16B16A16_SFLOAT\""), "{json}");
        assert!(json.contains("\"light-heat\""), "{json}");
        assert_eq!(serde_json::from_str::<Settings>(&json).unwrap(), s);
        assert_eq!(serde_json::from_str::<Settings>("{}").unwrap(), Settings::default());
    }

    #[test]
    fn format_overrides_parse() {
        assert!("normal=R5G6B5".parse::<FormatOverride>().unwrap_err().contains("unknown format"));
        assert!("normal".parse::<FormatOverride>().is_err());
        assert_eq!("light-volumes".parse::<DebugView>(), Ok(DebugView::LightVolumes));
        assert!("stencils"
            .parse::<LightVolumes>()
            .unwrap_err()
            .contains("one of stencil, backface, fullscreen, quad, clustered"));
    }

    /// The `--help` line of each variant (empty: clap lists the bare name). Every listed
    /// enum but `Tonemap` describes each of its variants with a line of its own (distinct
    /// lines), saying what sets it apart; `Tonemap` keeps `Choice`'s default, no lines.
    #[test]
    fn help_lines_describe_each_variant() {
        fn distinct<T: Choice + std::fmt::Debug>(blank: &[T]) -> Vec<&'static str> {
            let described: Vec<T> = T::VARIANTS.iter().copied().filter(|v| !blank.contains(v)).collect();
            let lines: Vec<&str> = described.iter().map(|v| v.help()).collect();
            for (i, (v, a)) in described.iter().zip(&lines).enumerate() {
                assert!(!a.is_empty(), "{v:?} has no help line");
                assert!(lines[i + 1..].iter().all(|b| b != a), "{v:?}: {a:?} repeated");
            }
            for v in blank {
                assert_eq!(v.help(), "", "{v:?}");
            }
            lines
        }
        let r = distinct::<RendererKind>(&[]);
        assert!(r[0].contains("G-buffer") && r[1].contains("reference"), "{r:?}");
        // The G-buffer bits per pixel of each preset, as in its documentation.
        let p = distinct::<Preset>(&[]);
        let bits = ["(64 bits)", "(80 bits)", "(160 bits)", "(896 bits)"];
        assert!(p.iter().zip(bits).all(|(h, b)| h.ends_with(b)), "{p:?}");
        let l = distinct::<LightVolumes>(&[]);
        assert!(l[0].contains("stencil") && l[1].contains("Front-face") && l[3].contains("rectangle"), "{l:?}");
        assert!(l[4].contains("list"), "{l:?}");
        let d = distinct::<DebugView>(&[]);
        assert!(d[0].contains("tonemapped") && d.iter().any(|h| h.contains("needs shadows on")), "{d:?}");
        let aa = distinct::<Antialias>(&[Antialias::None]);
        assert!(aa[0] == "FXAA in a post pass over the tonemapped image" && aa[1].starts_with("Temporal"), "{aa:?}");
        let m = distinct::<MsaaShading>(&[]);
        assert!(m[0].starts_with("The default") && m[2].starts_with("Every sample"), "{m:?}");
        distinct::<Tonemap>(&[Tonemap::None, Tonemap::Reinhard, Tonemap::Aces]);
    }

    /// The complex-pixel view needs MSAA: 2 samples are enough, 1 is not.
    #[test]
    fn the_complex_pixel_view_takes_any_msaa_count_above_one() {
        let with = |msaa| DebugView::Complex.requirement(&Settings { msaa, ..Settings::default() });
        assert_eq!(with(2), None);
        assert!(with(1).is_some());
    }

    /// The CPU twin of the shaders' tonemap, by hand:
    /// none clamps to [0, 1]; Reinhard is c / (1 + c): 3 → 0.75, 1 → 0.5;
    /// ACES (Narkowicz) is c(2.51c + 0.03) / (c(2.43c + 0.59) + 0.14), clamped:
    /// 0.5 → 0.6425 / 1.0425 = 0.616307, 2 → 10.1 / 11.04 = 0.914855, 10 → 251.3 / 249.04 > 1
    /// → 1; 0 → 0 / 0.14 = 0. Negative radiance is black in all three.
    #[test]
    fn tonemap_operators_by_hand() {
        let close = |a: f32, b: f32| (a - b).abs() < 1e-5;
        for (t, c, want) in [
            (Tonemap::None, 0.5, 0.5),
            (Tonemap::None, 3.0, 1.0),
            (Tonemap::None, -1.0, 0.0),
            (Tonemap::Reinhard, 3.0, 0.75),
            (Tonemap::Reinhard, 1.0, 0.5),
            (Tonemap::Reinhard, -2.0, 0.0),
            (Tonemap::Aces, 0.5, 0.616_307),
            (Tonemap::Aces, 2.0, 0.914_855),
            (Tonemap::Aces, 10.0, 1.0),
            (Tonemap::Aces, 0.0, 0.0),
            (Tonemap::Aces, -1.0, 0.0),
        ] {
            let got = t.apply(c);
            assert!(close(got, want), "{t:?}({c}) = {got}, want {want}");
        }
    }
}
