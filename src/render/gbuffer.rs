//! G-buffer presets: which colour targets the geometry pass writes, in which formats.
//! The encode/decode of each lives in `shaders/common/gbuffer.glsl` (same order).

use ash::vk;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// albedo+spec RGBA8 sRGB, octahedral normal + shininess A2B10G10R10; position from depth (64 bits).
    Compact,
    /// position RGBA16F, normal+shininess RGBA16F, albedo+spec RGBA8 sRGB (160 bits).
    Wide,
    /// The original report: position, colour, normal, specular, tangent, binormal, normal map, all RGBA32F (896 bits).
    Report,
}

/// One colour target of a preset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub name: &'static str,
    pub format: vk::Format,
}

const fn t(name: &'static str, format: vk::Format) -> Target {
    Target { name, format }
}

const COMPACT: &[Target] =
    &[t("albedo_spec", vk::Format::R8G8B8A8_SRGB), t("normal_shininess", vk::Format::A2B10G10R10_UNORM_PACK32)];
const WIDE: &[Target] = &[
    t("position", vk::Format::R16G16B16A16_SFLOAT),
    t("normal_shininess", vk::Format::R16G16B16A16_SFLOAT),
    t("albedo_spec", vk::Format::R8G8B8A8_SRGB),
];
const REPORT: &[Target] = &[
    t("position", vk::Format::R32G32B32A32_SFLOAT),
    t("colour", vk::Format::R32G32B32A32_SFLOAT),
    t("normal", vk::Format::R32G32B32A32_SFLOAT),
    t("specular", vk::Format::R32G32B32A32_SFLOAT),
    t("tangent", vk::Format::R32G32B32A32_SFLOAT),
    t("binormal", vk::Format::R32G32B32A32_SFLOAT),
    t("normal_map", vk::Format::R32G32B32A32_SFLOAT),
];

impl Preset {
    pub const ALL: [Preset; 3] = [Preset::Compact, Preset::Wide, Preset::Report];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Compact => "compact",
            Preset::Wide => "wide",
            Preset::Report => "report",
        }
    }

    pub fn targets(self) -> &'static [Target] {
        match self {
            Preset::Compact => COMPACT,
            Preset::Wide => WIDE,
            Preset::Report => REPORT,
        }
    }

    /// Colour bits per pixel of the G-buffer targets.
    pub fn bits_per_pixel(self) -> u32 {
        self.targets().iter().map(|t| format_bytes(t.format) * 8).sum()
    }

    /// Shader key of a per-preset shader.
    pub fn shader(self, path: &str) -> String {
        format!("{path}#{}", self.name())
    }
}

/// Bytes per texel of the formats the renderer uses.
pub fn format_bytes(format: vk::Format) -> u32 {
    match format {
        vk::Format::R8G8B8A8_SRGB
        | vk::Format::R8G8B8A8_UNORM
        | vk::Format::B8G8R8A8_SRGB
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::A2B10G10R10_UNORM_PACK32
        | vk::Format::B10G11R11_UFLOAT_PACK32
        | vk::Format::R16G16_SNORM
        | vk::Format::R16G16_SFLOAT
        | vk::Format::R32_SFLOAT => 4,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::D32_SFLOAT_S8_UINT => 5,
        vk::Format::D24_UNORM_S8_UINT => 4,
        _ => 4,
    }
}
