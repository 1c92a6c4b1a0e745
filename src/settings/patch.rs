//! [`SettingsPatch`]: the settings a scene file, the command line or the demo overlay
//! chooses, each `None` where it chooses nothing, described once: the scene file reads it
//! from its `[settings]` table (the field names are the keys), the command line builds one
//! from its flags, [`SettingsPatch::apply`] writes one over [`Settings`], and
//! [`SettingsPatch::validate`] checks one against the limits in [`limits`], which the command
//! line's parsers and the overlay's sliders use as well. The flags are clap's `Args` derive
//! on [`SettingsPatch`] itself: help text, parser and limits beside each field.

use super::{choice, Antialias, LightVolumes, MsaaShading, Preset, Settings, ShadowSize, Tonemap, MSAA_COUNTS};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;
use std::ops::RangeInclusive;

/// The ranges of the numeric settings.
pub mod limits {
    use std::ops::RangeInclusive;

    /// Pixels per side of a cluster tile (`cluster_tile`).
    pub const CLUSTER_TILE: RangeInclusive<u32> = 1..=256;
    /// Depth slices of the cluster grid (`cluster_slices`).
    pub const CLUSTER_SLICES: RangeInclusive<u32> = 1..=256;
    /// SSAO hemisphere samples per pixel (`ssao_samples`).
    pub const SSAO_SAMPLES: RangeInclusive<u32> = 1..=64;
    /// Cascades of the sun's shadow (`shadow_cascades`).
    pub const SHADOW_CASCADES: RangeInclusive<u32> = 1..=super::super::MAX_CASCADES;
    /// Texels per side of a cascade and of a full-size spot map (`shadow_size`).
    pub const SHADOW_SIZE: RangeInclusive<u32> = 16..=16384;
    /// Point and spot lights with a shadow map per frame (`shadow_budget`).
    pub const SHADOW_BUDGET: RangeInclusive<u32> = 0..=super::super::MAX_BUDGET;

    // The settings below have open limits (`validate` takes any positive `ssao_radius`,
    // `bloom_intensity` and `exposure`, any `bloom_threshold` >= 0); these are the spans the
    // overlay's sliders offer, each end within those limits.
    /// The overlay's span of `ssao_radius` (world units).
    pub const SSAO_RADIUS: RangeInclusive<f32> = 0.05..=3.0;
    /// The overlay's span of `bloom_threshold` (luminance).
    pub const BLOOM_THRESHOLD: RangeInclusive<f32> = 0.0..=8.0;
    /// The overlay's span of `bloom_intensity` (a fraction of the bright energy; 0 is
    /// outside the limits: bloom off is `bloom = false`).
    pub const BLOOM_INTENSITY: RangeInclusive<f32> = 0.01..=2.0;
    /// The overlay's span of a fixed `exposure` (a factor).
    pub const EXPOSURE: RangeInclusive<f32> = 1.0 / 64.0..=64.0;
    /// The scene's size per side as a fraction of the output's (`render_scale`).
    pub const RENDER_SCALE: RangeInclusive<f32> = 0.25..=1.0;
}

/// A fixed exposure, or metered from the frame (`"auto"`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    Auto,
    Fixed(f32),
}

/// What `exposure` must be (any other value: this message).
const EXPOSURE_MUST: &str = "exposure must be a positive number or \"auto\"";

/// `shadow_size`: texels per side, or `"auto"` (follow the frame: [`ShadowSize::Auto`]).
/// A count is `i64` so that a negative one is a range error of [`SettingsPatch::validate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SizeChoice {
    Auto,
    Texels(i64),
}

/// What `shadow_size` must be.
fn shadow_size_must() -> String {
    let r = limits::SHADOW_SIZE;
    format!("shadow_size must be \"auto\" or between {} and {}", r.start(), r.end())
}

/// A setting written as a number or `"auto"`: what each of them makes, and the message for
/// anything else.
trait NumberOrAuto: Sized {
    const EXPECTING: &'static str;
    fn auto() -> Self;
    fn integer(v: i64) -> Option<Self>;
    fn float(v: f64) -> Option<Self>;
    fn must() -> String;
}

impl NumberOrAuto for Exposure {
    const EXPECTING: &'static str = "a positive number or \"auto\"";
    fn auto() -> Self {
        Exposure::Auto
    }
    fn integer(v: i64) -> Option<Self> {
        Some(Exposure::Fixed(v as f32))
    }
    fn float(v: f64) -> Option<Self> {
        Some(Exposure::Fixed(v as f32))
    }
    fn must() -> String {
        EXPOSURE_MUST.into()
    }
}

impl NumberOrAuto for SizeChoice {
    const EXPECTING: &'static str = "a whole number of texels or \"auto\"";
    fn auto() -> Self {
        SizeChoice::Auto
    }
    fn integer(v: i64) -> Option<Self> {
        Some(SizeChoice::Texels(v))
    }
    fn float(_: f64) -> Option<Self> {
        None
    }
    fn must() -> String {
        shadow_size_must()
    }
}

/// Deserializes a [`NumberOrAuto`] from whatever the format holds.
fn number_or_auto<'de, T: NumberOrAuto, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
    struct V<T>(std::marker::PhantomData<T>);
    impl<'de, T: NumberOrAuto> Visitor<'de> for V<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(T::EXPECTING)
        }
        fn visit_str<E: de::Error>(self, s: &str) -> Result<T, E> {
            (s == "auto").then(T::auto).ok_or_else(|| E::custom(T::must()))
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<T, E> {
            T::float(v).ok_or_else(|| E::custom(T::must()))
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<T, E> {
            T::integer(v).ok_or_else(|| E::custom(T::must()))
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<T, E> {
            T::integer(i64::try_from(v).unwrap_or(i64::MAX)).ok_or_else(|| E::custom(T::must()))
        }
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<T, E> {
            Err(E::custom(T::must()))
        }
        fn visit_seq<A: de::SeqAccess<'de>>(self, _: A) -> Result<T, A::Error> {
            Err(de::Error::custom(T::must()))
        }
        fn visit_map<A: de::MapAccess<'de>>(self, _: A) -> Result<T, A::Error> {
            Err(de::Error::custom(T::must()))
        }
    }
    d.deserialize_any(V(std::marker::PhantomData))
}

impl<'de> Deserialize<'de> for Exposure {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        number_or_auto(d)
    }
}

impl<'de> Deserialize<'de> for SizeChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        number_or_auto(d)
    }
}

/// Settings chosen by a scene file, the command line or the overlay; `None` keeps what is
/// below. Counts are `i64` so that a negative one is a range error of [`validate`], not a
/// type error.
///
/// Each field is described here once: its name is the scene file's `[settings]` key, its
/// doc comment the `--help` line of its flag (the key with `-` for `_`; clap's `Args`
/// derive, flattened into `render`, `demo`, `bench` and `profile`), its parser the
/// command line's, with the ranges of [`limits`]. `background` is the one field without
/// a flag (`#[arg(skip)]`). A new setting is: its field in [`Settings`] (`src/settings.rs`),
/// its field here (help, parser, limits), its line in [`validate`] and [`apply`], its overlay
/// control (`src/app/overlay/ui.rs`) and row in `src/app/overlay/surfaces.rs` (the test that
/// every field has a flag, a key and a control, or a reason), its README flags-table row,
/// and its use.
///
/// [`validate`]: SettingsPatch::validate
/// [`apply`]: SettingsPatch::apply
#[derive(Clone, Debug, Default, PartialEq, Deserialize, clap::Args)]
#[serde(deny_unknown_fields)]
pub struct SettingsPatch {
    /// G-buffer layout (see --list-gbuffers of `render`) [default: compact, or the scene file's].
    #[arg(long, value_parser = choice::<Preset>())]
    pub gbuffer: Option<Preset>,
    /// How point and spot lights find their pixels [default: clustered, or the scene file's].
    #[arg(long, value_parser = choice::<LightVolumes>())]
    pub light_volumes: Option<LightVolumes>,
    /// Cluster tile size in pixels, 1..=256 (clustered lights; translucent surfaces' light
    /// lists) [default: 32, or the scene file's].
    #[arg(long, value_parser = count_in(limits::CLUSTER_TILE))]
    pub cluster_tile: Option<i64>,
    /// Exponential view-depth slices of the cluster grid, 1..=256 [default: 128, or the scene
    /// file's].
    #[arg(long, value_parser = count_in(limits::CLUSTER_SLICES))]
    pub cluster_slices: Option<i64>,
    /// Anti-aliasing of the tonemapped image: FXAA in a post pass, TAA (jittered frames
    /// resolved against a reprojected history; deferred renderer, not with --msaa), or none
    /// [default: none, or the scene file's].
    #[arg(long, value_parser = choice::<Antialias>())]
    pub aa: Option<Antialias>,
    /// Samples per pixel of the G-buffer, depth/stencil and HDR accumulation: 1 (off), 2, 4
    /// or 8, checked against every attachment format (lavapipe: 1 and 4). Complex pixels
    /// (samples differ) are lit per sample, the rest once; the resolve tonemaps each sample
    /// before averaging. Combines with --aa fxaa [default: 1, or the scene file's].
    #[arg(long, value_parser = msaa_count, value_name = "1|2|4|8")]
    pub msaa: Option<i64>,
    /// With MSAA on: which pixels are lit per sample (each choice below); `auto` picks by
    /// device: `list` on a CPU device, `edges` on a GPU [default: auto].
    #[arg(long, value_parser = choice::<MsaaShading>())]
    pub msaa_shading: Option<MsaaShading>,
    /// Render the scene at this fraction of the output size per side, 0.25..=1.0, into the
    /// top-left of full-size images (a new scale reallocates nothing); TAA upsamples to the
    /// output, else a bilinear upscale [default: 1].
    #[arg(long, value_parser = parse_render_scale)]
    pub render_scale: Option<f32>,
    /// Tonemapping operator [default: aces, or the scene file's].
    #[arg(long, value_parser = choice::<Tonemap>())]
    pub tonemap: Option<Tonemap>,
    /// Exposure before tonemapping: a multiplier, or `auto` (the frame's geometric-mean
    /// luminance mapped to 0.18; headless renders meter a first frame) [default: 1; auto for
    /// a --model lit by an environment; or the scene file's].
    #[arg(long, value_parser = parse_exposure, value_name = "auto|FACTOR")]
    pub exposure: Option<Exposure>,
    /// The scene's background radiance (scene files; not a render setting: the scene keeps it).
    #[arg(skip)]
    pub background: Option<[f32; 3]>,
    /// Screen-space ambient occlusion on the ambient and directional light (deferred
    /// renderer) [default: on in the built-in scene, else the scene file's, else off].
    #[arg(long, value_parser = on_off())]
    pub ssao: Option<bool>,
    /// SSAO hemisphere samples per pixel, 1..=64 [default: 16].
    #[arg(long, value_parser = count_in(limits::SSAO_SAMPLES))]
    pub ssao_samples: Option<i64>,
    /// SSAO hemisphere radius in world units [default: 0.6].
    #[arg(long)]
    pub ssao_radius: Option<f32>,
    /// HDR bloom of what is brighter than the threshold [default: on in the built-in scene,
    /// else the scene file's, else off].
    #[arg(long, value_parser = on_off())]
    pub bloom: Option<bool>,
    /// Bloom luminance threshold [default: 1].
    #[arg(long)]
    pub bloom_threshold: Option<f32>,
    /// Fraction of the bright energy the bloom spreads into the halo [default: 0.2; 0.4 in the
    /// built-in scene, or the scene file's].
    #[arg(long)]
    pub bloom_intensity: Option<f32>,
    /// Draw each point and spot light as a small sphere emitting its radiance [default: on in
    /// the built-in scene, else the scene file's, else off].
    #[arg(long, value_parser = on_off())]
    pub bulbs: Option<bool>,
    /// Shadow maps: cascaded for the sun, perspective for spot lights, six cube faces for
    /// point lights (lights with `shadows = false` in a scene file cast none; see
    /// --shadow-budget) [default: on in the built-in scene, else the scene file's, else off].
    #[arg(long, value_parser = on_off())]
    pub shadows: Option<bool>,
    /// Cascades of the sun's shadow map, 1..=4 (practical split over the view range that has
    /// geometry) [default: 4].
    #[arg(long, value_parser = count_in(limits::SHADOW_CASCADES))]
    pub shadow_cascades: Option<i64>,
    /// Texels per side of a cascade, and of a spot light's map at full size (point and spot
    /// maps are sized by the light's size on screen, and the least important shrink to fit
    /// the atlas), 16..=16384, or `auto`: the frame's longer side rounded up to a power of
    /// two, 512..=2048 (1280x720: 2048, 640x360: 1024, 320x180: 512); the atlas must fit the
    /// device's maximum image dimension [default: auto].
    #[arg(long, value_parser = parse_shadow_size)]
    pub shadow_size: Option<SizeChoice>,
    /// Point and spot lights with a shadow map per frame, 0..=8 (at most 4 spot and 4 point
    /// lights): those with the largest estimated screen contribution, intensity times the
    /// screen area of the light's range sphere; the sun's cascades do not count [default: 4].
    #[arg(long, value_parser = count_in(limits::SHADOW_BUDGET))]
    pub shadow_budget: Option<i64>,
    /// Keep the shadow map of a light (or cascade) that did not move since the last frame
    /// instead of rendering it again (the casters never move); off renders every map every
    /// frame [default: on].
    #[arg(long, value_parser = on_off())]
    pub shadow_cache: Option<bool>,
}

/// The parser of a count flag: an integer within `limits` (clap's error names the range).
fn count_in(limits: RangeInclusive<u32>) -> clap::builder::RangedI64ValueParser<i64> {
    clap::value_parser!(i64).range(i64::from(*limits.start())..=i64::from(*limits.end()))
}

/// The parser of an on/off flag.
fn on_off() -> impl TypedValueParser<Value = bool> {
    PossibleValuesParser::new(["on", "off"]).map(|v| v == "on")
}

/// A sample count: one of [`MSAA_COUNTS`] (`--msaa`, and the lists of `bench --msaa-sweep`
/// and `profile --msaa`).
pub fn parse_msaa(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if MSAA_COUNTS.contains(&n) => Ok(n),
        _ => Err(format!("{s:?} is not a sample count; one of 1, 2, 4, 8")),
    }
}

/// `--msaa`: [`parse_msaa`] as the patch's count.
fn msaa_count(s: &str) -> Result<i64, String> {
    parse_msaa(s).map(i64::from)
}

/// `--shadow-size`: `auto` or a count within [`limits::SHADOW_SIZE`].
fn parse_shadow_size(s: &str) -> Result<SizeChoice, String> {
    let range = limits::SHADOW_SIZE;
    match s.parse::<u32>() {
        _ if s == "auto" => Ok(SizeChoice::Auto),
        Ok(n) if range.contains(&n) => Ok(SizeChoice::Texels(n.into())),
        _ => Err(format!("expected `auto` or a count of texels in {}..={}, got {s:?}", range.start(), range.end())),
    }
}

/// `--render-scale`: a number within [`limits::RENDER_SCALE`].
fn parse_render_scale(s: &str) -> Result<f32, String> {
    let r = limits::RENDER_SCALE;
    match s.parse::<f32>() {
        Ok(v) if r.contains(&v) => Ok(v),
        _ => Err(format!("expected a scale in {}..={}, got {s:?}", r.start(), r.end())),
    }
}

/// `--exposure`: `auto` or a positive number.
fn parse_exposure(s: &str) -> Result<Exposure, String> {
    if s == "auto" {
        return Ok(Exposure::Auto);
    }
    match s.parse::<f32>() {
        Ok(e) if e.is_finite() && e > 0.0 => Ok(Exposure::Fixed(e)),
        _ => Err(format!("expected `auto` or a positive number, got {s:?}")),
    }
}

/// A setting of a [`SettingsPatch`] outside its limits: its key and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Invalid {
    pub key: &'static str,
    pub message: String,
}

impl SettingsPatch {
    /// Checks every setting the patch chooses against its limits; the first one outside
    /// them is the error.
    pub fn validate(&self) -> Result<(), Invalid> {
        let fail = |key: &'static str, message: String| Err(Invalid { key, message });
        if let Some(n) = self.msaa {
            if n < 1 || !MSAA_COUNTS.contains(&(n as u32)) {
                return fail("msaa", "msaa must be 1, 2, 4 or 8 (samples per pixel)".into());
            }
        }
        if let Some(Exposure::Fixed(v)) = self.exposure {
            if !v.is_finite() || v <= 0.0 {
                return fail("exposure", EXPOSURE_MUST.into());
            }
        }
        let counts = [
            ("shadow_cascades", self.shadow_cascades, limits::SHADOW_CASCADES),
            ("shadow_budget", self.shadow_budget, limits::SHADOW_BUDGET),
            ("ssao_samples", self.ssao_samples, limits::SSAO_SAMPLES),
            ("cluster_tile", self.cluster_tile, limits::CLUSTER_TILE),
            ("cluster_slices", self.cluster_slices, limits::CLUSTER_SLICES),
        ];
        for (key, value, range) in counts {
            if value.is_some_and(|n| !(i64::from(*range.start())..=i64::from(*range.end())).contains(&n)) {
                return fail(key, format!("{key} must be between {} and {}", range.start(), range.end()));
            }
        }
        if let Some(SizeChoice::Texels(n)) = self.shadow_size {
            if !(i64::from(*limits::SHADOW_SIZE.start())..=i64::from(*limits::SHADOW_SIZE.end())).contains(&n) {
                return fail("shadow_size", shadow_size_must());
            }
        }
        for (key, value) in [("ssao_radius", self.ssao_radius), ("bloom_intensity", self.bloom_intensity)] {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return fail(key, format!("{key} must be a positive number (got {v})"));
            }
        }
        if let Some(v) = self.render_scale.filter(|v| !limits::RENDER_SCALE.contains(v)) {
            let r = limits::RENDER_SCALE;
            return fail(
                "render_scale",
                format!("render_scale must be between {} and {} (got {v})", r.start(), r.end()),
            );
        }
        if let Some(v) = self.bloom_threshold.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            return fail("bloom_threshold", format!("bloom_threshold must be a number >= 0 (got {v})"));
        }
        match self.background {
            Some(v) if !v.iter().all(|c| c.is_finite()) => {
                return fail("background", "background must be 3 finite numbers".into())
            }
            Some(v) if v.iter().any(|&c| c < 0.0) => {
                return fail("background", "background must not be negative".into())
            }
            _ => {}
        }
        Ok(())
    }

    /// Writes what the patch chooses over `s` (a validated patch: counts are cast).
    pub fn apply(&self, s: &mut Settings) {
        fn set<T: Copy>(to: &mut T, from: Option<T>) {
            if let Some(v) = from {
                *to = v;
            }
        }
        let count = |n: Option<i64>| n.map(|n| n as u32);
        set(&mut s.gbuffer, self.gbuffer);
        set(&mut s.light_volumes, self.light_volumes);
        set(&mut s.clusters.tile_px, count(self.cluster_tile));
        set(&mut s.clusters.slices, count(self.cluster_slices));
        set(&mut s.tonemap, self.tonemap);
        set(&mut s.aa, self.aa);
        set(&mut s.msaa, count(self.msaa));
        set(&mut s.msaa_shading, self.msaa_shading);
        set(&mut s.render_scale, self.render_scale);
        match self.exposure {
            Some(Exposure::Auto) => s.auto_exposure = true,
            Some(Exposure::Fixed(e)) => (s.exposure, s.auto_exposure) = (e, false),
            None => {}
        }
        set(&mut s.ssao.enabled, self.ssao);
        set(&mut s.ssao.samples, count(self.ssao_samples));
        set(&mut s.ssao.radius, self.ssao_radius);
        set(&mut s.bloom.enabled, self.bloom);
        set(&mut s.bloom.threshold, self.bloom_threshold);
        set(&mut s.bloom.intensity, self.bloom_intensity);
        set(&mut s.bulbs, self.bulbs);
        set(&mut s.shadows.enabled, self.shadows);
        set(&mut s.shadows.cascades, count(self.shadow_cascades));
        match self.shadow_size {
            Some(SizeChoice::Auto) => s.shadows.size = ShadowSize::Auto,
            Some(SizeChoice::Texels(n)) => s.shadows.size = ShadowSize::Texels(n as u32),
            None => {}
        }
        set(&mut s.shadows.budget, count(self.shadow_budget));
        set(&mut s.shadows.cache, self.shadow_cache);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_patch_changes_only_what_it_chooses() {
        let base = Settings::default();
        let mut s = base.clone();
        SettingsPatch::default().apply(&mut s);
        assert_eq!(s, base);
        let p = SettingsPatch {
            msaa: Some(4),
            shadow_budget: Some(2),
            exposure: Some(Exposure::Fixed(2.0)),
            bloom: Some(false),
            ..Default::default()
        };
        p.apply(&mut s);
        assert_eq!((s.msaa, s.shadows.budget, s.exposure, s.auto_exposure), (4, 2, 2.0, false));
        assert!(!s.bloom.enabled);
        assert_eq!(Settings { msaa: 1, shadows: base.shadows, exposure: 1.0, bloom: base.bloom, ..s.clone() }, base);
        SettingsPatch { exposure: Some(Exposure::Auto), ..Default::default() }.apply(&mut s);
        assert!(s.auto_exposure && s.exposure == 2.0);
    }

    #[test]
    fn shadow_size_is_a_count_or_auto() {
        let parse = |v: &str| toml::from_str::<SettingsPatch>(&format!("shadow_size = {v}")).map(|p| p.shadow_size);
        assert_eq!(parse("\"auto\"").unwrap(), Some(SizeChoice::Auto));
        assert_eq!(parse("1024").unwrap(), Some(SizeChoice::Texels(1024)));
        assert_eq!(parse("-3").unwrap(), Some(SizeChoice::Texels(-3)), "a range error of validate, not a type error");
        for bad in ["\"big\"", "10.5", "true", "[1]"] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.contains("shadow_size must be \"auto\" or between 16 and 16384"), "{bad}: {e}");
        }
        let mut s = Settings::default();
        SettingsPatch { shadow_size: Some(SizeChoice::Texels(256)), ..Default::default() }.apply(&mut s);
        assert_eq!(s.shadows.size, ShadowSize::Texels(256));
        SettingsPatch { shadow_size: Some(SizeChoice::Auto), ..Default::default() }.apply(&mut s);
        assert_eq!(s.shadows.size, ShadowSize::Auto);
    }

    #[test]
    fn exposure_is_a_number_or_auto() {
        let parse = |v: &str| toml::from_str::<SettingsPatch>(&format!("exposure = {v}")).map(|p| p.exposure);
        assert_eq!(parse("2").unwrap(), Some(Exposure::Fixed(2.0)), "a whole number is a fixed exposure");
        assert_eq!(parse("0.5").unwrap(), Some(Exposure::Fixed(0.5)));
        assert_eq!(parse("\"auto\"").unwrap(), Some(Exposure::Auto));
        for bad in ["\"bright\"", "true", "[1]", "{ a = 1 }"] {
            assert!(parse(bad).unwrap_err().to_string().contains(EXPOSURE_MUST), "{bad}");
        }
        // A value of a kind the visitor has no case for falls back to serde's message, which
        // says what was expected.
        let e = serde_json::from_str::<Exposure>("null").unwrap_err().to_string();
        assert!(e.contains("a positive number or \"auto\""), "{e}");
        let e = serde_json::from_str::<SizeChoice>("null").unwrap_err().to_string();
        assert!(e.contains("a whole number of texels or \"auto\""), "{e}");
    }

    /// Both ends of every range the overlay's sliders offer pass `validate` (a bloom
    /// intensity of 0 did not).
    #[test]
    fn every_overlay_span_is_within_the_limits() {
        let ok = |p: SettingsPatch| assert_eq!(p.validate(), Ok(()), "{p:?}");
        let ends = |r: &RangeInclusive<f32>| [*r.start(), *r.end()];
        for v in ends(&limits::SSAO_RADIUS) {
            ok(SettingsPatch { ssao_radius: Some(v), ..Default::default() });
        }
        for v in ends(&limits::BLOOM_THRESHOLD) {
            ok(SettingsPatch { bloom_threshold: Some(v), ..Default::default() });
        }
        for v in ends(&limits::BLOOM_INTENSITY) {
            ok(SettingsPatch { bloom_intensity: Some(v), ..Default::default() });
        }
        for v in ends(&limits::EXPOSURE) {
            ok(SettingsPatch { exposure: Some(Exposure::Fixed(v)), ..Default::default() });
        }
        for v in ends(&limits::RENDER_SCALE) {
            ok(SettingsPatch { render_scale: Some(v), ..Default::default() });
        }
        for v in [0.2, 1.01, 2.0, f32::NAN] {
            assert!(SettingsPatch { render_scale: Some(v), ..Default::default() }.validate().is_err(), "{v}");
        }
        assert!(SettingsPatch { bloom_intensity: Some(0.0), ..Default::default() }.validate().is_err());
    }

    #[test]
    fn every_limit_is_checked_at_both_ends() {
        let key = |p: SettingsPatch| p.validate().err().map(|e| (e.key, e.message));
        let count = |set: fn(&mut SettingsPatch, i64), range: &std::ops::RangeInclusive<u32>| {
            for (n, ok) in [
                (*range.start() as i64, true),
                (*range.end() as i64, true),
                (*range.start() as i64 - 1, false),
                (*range.end() as i64 + 1, false),
            ] {
                let mut p = SettingsPatch::default();
                set(&mut p, n);
                assert_eq!(p.validate().is_ok(), ok, "{p:?}");
            }
        };
        count(|p, n| p.cluster_tile = Some(n), &limits::CLUSTER_TILE);
        count(|p, n| p.cluster_slices = Some(n), &limits::CLUSTER_SLICES);
        count(|p, n| p.ssao_samples = Some(n), &limits::SSAO_SAMPLES);
        count(|p, n| p.shadow_cascades = Some(n), &limits::SHADOW_CASCADES);
        count(|p, n| p.shadow_size = Some(SizeChoice::Texels(n)), &limits::SHADOW_SIZE);
        assert!(SettingsPatch { shadow_size: Some(SizeChoice::Auto), ..Default::default() }.validate().is_ok());
        assert_eq!(
            key(SettingsPatch { shadow_size: Some(SizeChoice::Texels(8)), ..Default::default() }),
            Some(("shadow_size", "shadow_size must be \"auto\" or between 16 and 16384".into()))
        );
        count(|p, n| p.shadow_budget = Some(n), &limits::SHADOW_BUDGET);
        assert_eq!(
            key(SettingsPatch { shadow_budget: Some(9), ..Default::default() }),
            Some(("shadow_budget", "shadow_budget must be between 0 and 8".into()))
        );
        for n in [0, 3, 16, -4] {
            assert_eq!(key(SettingsPatch { msaa: Some(n), ..Default::default() }).map(|k| k.0), Some("msaa"));
        }
        for n in [1, 2, 4, 8] {
            assert_eq!(key(SettingsPatch { msaa: Some(n), ..Default::default() }), None, "msaa {n}");
        }
        for v in [f32::NAN, f32::INFINITY] {
            for (p, k) in [
                (SettingsPatch { ssao_radius: Some(v), ..Default::default() }, "ssao_radius"),
                (SettingsPatch { bloom_intensity: Some(v), ..Default::default() }, "bloom_intensity"),
            ] {
                assert_eq!(key(p), Some((k, format!("{k} must be a positive number (got {v})"))), "{v}");
            }
            assert_eq!(
                key(SettingsPatch { bloom_threshold: Some(v), ..Default::default() }),
                Some(("bloom_threshold", format!("bloom_threshold must be a number >= 0 (got {v})")))
            );
        }
        for v in [f32::NAN, f32::NEG_INFINITY] {
            assert_eq!(
                key(SettingsPatch { background: Some([0.1, v, 0.0]), ..Default::default() }),
                Some(("background", "background must be 3 finite numbers".into()))
            );
        }
        assert_eq!(key(SettingsPatch { background: Some([0.0, 0.0, 0.0]), ..Default::default() }), None, "black");
        assert_eq!(
            key(SettingsPatch { exposure: Some(Exposure::Fixed(0.0)), ..Default::default() }).map(|k| k.0),
            Some("exposure")
        );
        assert_eq!(
            key(SettingsPatch { bloom_threshold: Some(-0.5), ..Default::default() }),
            Some(("bloom_threshold", "bloom_threshold must be a number >= 0 (got -0.5)".into()))
        );
        assert!(SettingsPatch { bloom_threshold: Some(0.0), ..Default::default() }.validate().is_ok());
        assert_eq!(
            key(SettingsPatch { ssao_radius: Some(0.0), ..Default::default() }),
            Some(("ssao_radius", "ssao_radius must be a positive number (got 0)".into()))
        );
        assert_eq!(
            key(SettingsPatch { background: Some([0.1, -0.1, 0.0]), ..Default::default() }),
            Some(("background", "background must not be negative".into()))
        );
    }
}
