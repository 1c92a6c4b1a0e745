//! G-buffer presets: which colour targets the geometry pass writes, in which formats, and
//! per-target format overrides (`--gbuffer-format normal=R16G16B16A16_SFLOAT`).
//! The encode/decode of each preset lives in `shaders/common/gbuffer.glsl` (same order).

use ash::vk;

pub use crate::settings::{FormatOverride, Preset};
pub use crate::vk::format_bytes;

/// The values a target holds, which decides the formats that can store it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueRange {
    /// 0..1 (UNORM, sRGB, float).
    Unit,
    /// −1..1 (SNORM or float).
    Signed,
    /// Any value (float only).
    Unbounded,
}

/// One colour target of a G-buffer layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub name: &'static str,
    pub format: vk::Format,
    /// Components the encoder writes (a format needs at least this many).
    pub channels: u32,
    pub range: ValueRange,
}

const fn t(name: &'static str, format: vk::Format, channels: u32, range: ValueRange) -> Target {
    Target { name, format, channels, range }
}

use ValueRange::{Signed, Unbounded, Unit};
const COMPACT: &[Target] = &[
    t("base_metallic", vk::Format::R8G8B8A8_SRGB, 4, Unit),
    t("normal_roughness", vk::Format::A2B10G10R10_UNORM_PACK32, 4, Unit),
];
const STANDARD: &[Target] = &[
    t("base_metallic", vk::Format::R8G8B8A8_SRGB, 4, Unit),
    t("normal_roughness", vk::Format::A2B10G10R10_UNORM_PACK32, 3, Unit),
    t("occlusion_specular", vk::Format::R8G8_UNORM, 2, Unit),
];
const WIDE: &[Target] = &[
    t("position_occlusion", vk::Format::R16G16B16A16_SFLOAT, 4, Unbounded),
    t("normal_roughness", vk::Format::R16G16B16A16_SFLOAT, 4, Unit),
    t("base_metallic", vk::Format::R8G8B8A8_SRGB, 4, Unit),
];
const REPORT: &[Target] = &[
    t("position", vk::Format::R32G32B32A32_SFLOAT, 3, Unbounded),
    t("colour", vk::Format::R32G32B32A32_SFLOAT, 3, Unit),
    t("normal", vk::Format::R32G32B32A32_SFLOAT, 3, Signed),
    t("material", vk::Format::R32G32B32A32_SFLOAT, 4, Unit),
    t("tangent", vk::Format::R32G32B32A32_SFLOAT, 3, Signed),
    t("binormal", vk::Format::R32G32B32A32_SFLOAT, 3, Signed),
    t("normal_map", vk::Format::R32G32B32A32_SFLOAT, 3, Signed),
];

impl Preset {
    /// The preset's default targets.
    pub fn targets(self) -> &'static [Target] {
        match self {
            Preset::Compact => COMPACT,
            Preset::Standard => STANDARD,
            Preset::Wide => WIDE,
            Preset::Report => REPORT,
        }
    }

    /// Colour bits per pixel of the default targets.
    pub fn bits_per_pixel(self) -> u32 {
        self.targets().iter().map(|t| format_bytes(t.format) * 8).sum()
    }

    /// The target holding the normal (the geometric one for `report`).
    pub fn normal_target(self) -> usize {
        match self {
            Preset::Compact | Preset::Standard | Preset::Wide => 1,
            Preset::Report => 2,
        }
    }

    /// The targets SSAO samples to rebuild the shading normal: the normal target, and for
    /// `report` (normal mapping in the lighting pass) also tangent, binormal and normal map.
    pub fn normal_targets(self) -> &'static [usize] {
        match self {
            Preset::Compact | Preset::Standard | Preset::Wide => &[1],
            Preset::Report => &[2, 4, 5, 6],
        }
    }

    /// Shader key of a per-preset shader.
    pub fn shader(self, path: &str) -> String {
        format!("{path}#{}", self.name())
    }
}

/// What each format of [`crate::settings::OVERRIDE_FORMATS`] stores: (format, channels, range).
const OVERRIDE_STORES: &[(vk::Format, u32, ValueRange)] = &[
    (vk::Format::R8G8B8A8_UNORM, 4, Unit),
    (vk::Format::R8G8B8A8_SRGB, 4, Unit),
    (vk::Format::R8G8B8A8_SNORM, 4, Signed),
    (vk::Format::A2B10G10R10_UNORM_PACK32, 4, Unit),
    (vk::Format::B10G11R11_UFLOAT_PACK32, 3, Unit),
    (vk::Format::R16G16_UNORM, 2, Unit),
    (vk::Format::R16G16_SNORM, 2, Signed),
    (vk::Format::R16G16_SFLOAT, 2, Unbounded),
    (vk::Format::R16G16B16A16_UNORM, 4, Unit),
    (vk::Format::R16G16B16A16_SNORM, 4, Signed),
    (vk::Format::R16G16B16A16_SFLOAT, 4, Unbounded),
    (vk::Format::R32G32_SFLOAT, 2, Unbounded),
    (vk::Format::R32G32B32A32_SFLOAT, 4, Unbounded),
];

fn can_store(format_range: ValueRange, needed: ValueRange) -> bool {
    match needed {
        Unit => true,
        Signed => format_range != Unit,
        Unbounded => format_range == Unbounded,
    }
}

/// The targets of a preset after overrides.
pub fn layout(preset: Preset, overrides: &[FormatOverride]) -> Result<Vec<Target>, String> {
    let mut targets = preset.targets().to_vec();
    for o in overrides {
        // Exact name first, then the name before the first '_' (normal → normal_shininess).
        let i = targets
            .iter()
            .position(|t| t.name == o.target)
            .or_else(|| targets.iter().position(|t| t.name.split('_').next() == Some(o.target.as_str())))
            .ok_or_else(|| {
                let names: Vec<&str> = targets.iter().map(|t| t.name).collect();
                format!("preset {} has no target {:?}; its targets are {}", preset.name(), o.target, names.join(", "))
            })?;
        let t = &mut targets[i];
        let fname = format_name(o.format);
        let &(_, channels, range) = OVERRIDE_STORES
            .iter()
            .find(|f| f.0 == o.format)
            .ok_or_else(|| format!("{fname} cannot be a G-buffer target format"))?;
        if channels < t.channels {
            return Err(format!(
                "target {} of {} needs {} channels; {fname} has {channels}",
                t.name,
                preset.name(),
                t.channels
            ));
        }
        if !can_store(range, t.range) {
            return Err(format!(
                "target {} of {} holds {:?} values; {fname} cannot store them",
                t.name,
                preset.name(),
                t.range
            ));
        }
        t.format = o.format;
    }
    Ok(targets)
}

/// The format's name as Vulkan spells it (without `VK_FORMAT_`).
pub fn format_name(format: vk::Format) -> String {
    crate::settings::OVERRIDE_FORMATS
        .iter()
        .find(|f| f.1 == format)
        .map(|f| f.0.to_owned())
        .unwrap_or_else(|| format!("{format:?}"))
}

/// `render --list-gbuffers`: each preset's targets, formats and bits per pixel.
pub fn describe_presets() -> String {
    let mut out = String::new();
    for p in Preset::ALL {
        out += &format!("{} ({} colour bits per pixel, plus depth/stencil)\n", p.name(), p.bits_per_pixel());
        for t in p.targets() {
            out += &format!("  {:<18} {:<26} {:>3} bits\n", t.name, format_name(t.format), format_bytes(t.format) * 8);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_have_the_documented_sizes() {
        assert_eq!(Preset::Compact.bits_per_pixel(), 64);
        assert_eq!(Preset::Standard.bits_per_pixel(), 80);
        assert_eq!(Preset::Wide.bits_per_pixel(), 160);
        assert_eq!(Preset::Report.bits_per_pixel(), 896);
    }

    #[test]
    fn overrides_are_validated() {
        let o = |s: &str| s.parse::<FormatOverride>().unwrap();
        let wide = layout(Preset::Wide, &[o("position_occlusion=R32G32B32A32_SFLOAT")]).unwrap();
        assert_eq!(wide[0].format, vk::Format::R32G32B32A32_SFLOAT);
        // Prefix match: normal → normal_roughness.
        let compact = layout(Preset::Compact, &[o("normal=R16G16B16A16_UNORM")]).unwrap();
        assert_eq!(compact[1].format, vk::Format::R16G16B16A16_UNORM);
        let e = layout(Preset::Compact, &[o("normal=R16G16_SNORM")]).unwrap_err();
        assert!(e.contains("needs 4 channels"), "{e}");
        let e = layout(Preset::Wide, &[o("position=R8G8B8A8_UNORM")]).unwrap_err();
        assert!(e.contains("cannot store"), "{e}");
        let e = layout(Preset::Compact, &[o("depth=R8G8B8A8_UNORM")]).unwrap_err();
        assert!(e.contains("no target \"depth\""), "{e}");
        assert!("normal=R5G6B5".parse::<FormatOverride>().unwrap_err().contains("unknown format"));
        assert!("normal".parse::<FormatOverride>().is_err());
    }

    #[test]
    fn every_override_format_says_what_it_stores() {
        for (name, format) in crate::settings::OVERRIDE_FORMATS {
            assert!(OVERRIDE_STORES.iter().any(|f| f.0 == *format), "{name}");
        }
        assert_eq!(OVERRIDE_STORES.len(), crate::settings::OVERRIDE_FORMATS.len());
    }
}
