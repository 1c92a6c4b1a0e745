//! TOML scene files: a camera, OBJ models placed in the world, lights and render settings.
//!
//! ```toml
//! [camera]                    # optional; without it the camera frames all models
//! position = [0, 2, 6]
//! target = [0, 0.5, 0]        # or yaw/pitch in degrees (yaw 0, pitch 0 looks down −Z;
//! # yaw = 30                  #   yaw 90 looks down +X; pitch 90 looks up)
//! # pitch = -15
//! fov = 60                    # vertical, degrees
//! near = 0.05
//!
//! [[model]]
//! path = "../shared/assets/spot/spot_textured.obj"   # relative to the scene file
//! translation = [0, 0, 0]
//! rotation = [0, 90, 0]       # Euler degrees about the world X, then Y, then Z axes
//! scale = 1.0                 # or [x, y, z]; must be positive
//! up = "y"                    # "z" converts a Z-up asset (its +Z becomes +Y)
//!
//! [[light]]
//! type = "point"              # directional | point | spot | ambient
//! position = [1, 2, 3]
//! color = [1, 0.8, 0.6]       # linear; default [1, 1, 1]
//! intensity = 3               # default 1
//! attenuation = [1, 0.35, 0.44]  # constant, linear, quadratic; default [1, 0, 1]
//! radius = 5                  # optional range; default from the attenuation
//!
//! [[light]]
//! type = "spot"
//! position = [0, 3, 0]
//! direction = [0, -1, 0]
//! inner = 20                  # full intensity inside (half angle, degrees; default 0.8 × outer)
//! outer = 30                  # zero outside; or instead:
//! # cutoff = 30               #   the report's model: cos(angle)^exponent inside the cutoff
//! # exponent = 8              #   (default 0)
//! cookie = "window.png"       # optional projected texture (relative to this file), over the
//!                             #   outer cone; unreadable: a warning naming it (--strict: an error)
//!
//! [[light]]
//! type = "directional"
//! direction = [-0.4, -1, -0.3]   # the direction the light travels
//! intensity = 0.8
//!
//! [[light]]
//! type = "ambient"            # adds color × intensity to the ambient radiance
//! intensity = 0.05
//!
//! [settings]
//! gbuffer = "compact"         # compact | wide | report
//! light_volumes = "stencil"   # stencil | backface | fullscreen | quad | clustered
//! cluster_tile = 32           # clustered lists: tile size in pixels (1..=256)
//! cluster_slices = 128        # clustered lists: exponential depth slices (1..=256)
//! tonemap = "aces"            # none | reinhard | aces
//! aa = "fxaa"                 # none | fxaa
//! msaa = 4                    # samples per pixel: 1 | 2 | 4 | 8 (what the device allows)
//! msaa_shading = "edges"      # auto | edges (per sample only at complex pixels) | all | list
//! background = [0.02, 0.02, 0.04]
//! exposure = 1.0              # or "auto": from the average log luminance
//! ssao = true                 # screen-space ambient occlusion (deferred renderer)
//! ssao_samples = 16           # hemisphere samples per pixel (1..=64)
//! ssao_radius = 0.6           # world units
//! bloom = true                # HDR bloom of what is brighter than the threshold
//! bloom_threshold = 1.0       # luminance
//! bloom_intensity = 0.2       # fraction of the bright energy spread into the halo
//! bulbs = true                # each point and spot light drawn as a small emissive sphere
//! shadows = true              # shadow maps (sun: cascades; spot lights); per light `shadows = false` opts out
//! shadow_cascades = 4         # cascades of the directional light's shadow (1..=4)
//! shadow_size = "auto"        # texels per side of one shadow map (16..=16384), or "auto": from the frame size
//! shadow_budget = 4           # point/spot lights with a map per frame (0..=8), by screen contribution
//! shadow_cache = true         # keep the maps of lights (and cascades) that did not move
//! ```
//!
//! Unknown keys are errors. Every error names the file, line and column (1-based, the column
//! counting characters) of the value or table at fault. A model that is used several times
//! is loaded once; its meshes are shared.

use super::error::SceneError;
use super::load_model;
use super::obj::LoadOptions;
use super::{Attenuation, Camera, Light, LightKind, Material, Scene};
use crate::settings::SettingsPatch;
use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// What a scene file chooses of the render settings (its `[settings]` table: a
/// [`SettingsPatch`], which it derefs to), and the warnings of loading it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneSettings {
    pub patch: SettingsPatch,
    /// The models' loader warnings (missing textures ...), each prefixed with the model file.
    pub warnings: Vec<String>,
}

impl std::ops::Deref for SceneSettings {
    type Target = SettingsPatch;
    fn deref(&self) -> &SettingsPatch {
        &self.patch
    }
}

/// Background of a scene file that sets none (that of the built-in scene).
pub const DEFAULT_BACKGROUND: Vec3 = Vec3::new(0.02, 0.025, 0.04);

/// Loads a scene file and every model it names (see the module docs for the format).
pub fn load_scene_file(path: &Path, opts: &LoadOptions) -> Result<(Scene, SceneSettings), SceneError> {
    let bytes = std::fs::read(path).map_err(|error| SceneError::Io { path: path.into(), error })?;
    let text = match std::str::from_utf8(&bytes) {
        Ok(t) => t,
        Err(e) => {
            let valid = std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or("");
            let (line, column) = line_column(valid, valid.len());
            return Err(SceneError::SceneFile { path: path.into(), line, column, message: "not UTF-8 text".into() });
        }
    };
    let src = Source { path, text };
    let def: SceneDef = toml::from_str(text).map_err(|e| src.toml_error(&e))?;
    build(&src, def, opts)
}

// ---------------------------------------------------------------------------------------
// The file's shape

type V3 = Spanned<[f32; 3]>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneDef {
    camera: Option<CameraDef>,
    #[serde(default)]
    model: Vec<ModelDef>,
    #[serde(default)]
    light: Vec<LightDef>,
    /// An equirectangular HDR that lights the scene and shows behind it (relative to the
    /// scene file), or "none".
    environment: Option<Spanned<String>>,
    settings: Option<SettingsPatch>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    position: Option<V3>,
    target: Option<V3>,
    yaw: Option<Spanned<f32>>,
    pitch: Option<Spanned<f32>>,
    fov: Option<Spanned<f32>>,
    near: Option<Spanned<f32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelDef {
    path: Spanned<String>,
    translation: Option<V3>,
    rotation: Option<V3>,
    scale: Option<Spanned<Scale>>,
    up: Option<Up>,
}

#[derive(Clone, Copy, Deserialize)]
#[serde(untagged, expecting = "expected a positive number or an array of 3 positive numbers")]
enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
enum Up {
    Y,
    Z,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    #[serde(rename = "type")]
    kind: Spanned<String>,
    position: Option<V3>,
    direction: Option<V3>,
    color: Option<V3>,
    intensity: Option<Spanned<f32>>,
    /// Casts shadows while shadows are on (default true).
    shadows: Option<bool>,
    attenuation: Option<V3>,
    radius: Option<Spanned<f32>>,
    inner: Option<Spanned<f32>>,
    outer: Option<Spanned<f32>>,
    cutoff: Option<Spanned<f32>>,
    exponent: Option<Spanned<f32>>,
    /// A spot light's projected texture, relative to the scene file.
    cookie: Option<Spanned<String>>,
}

// ---------------------------------------------------------------------------------------
// Positions in the file

/// 1-based (line, column in characters) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (before.matches('\n').count() + 1, before[line_start..].chars().count() + 1)
}

/// The scene file being read, for errors that point into it.
struct Source<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Source<'_> {
    fn err(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        let (line, column) = line_column(self.text, span.start);
        SceneError::SceneFile { path: self.path.into(), line, column, message: message.into() }
    }

    fn toml_error(&self, e: &toml::de::Error) -> SceneError {
        let message =
            e.message().trim().replace('`', "\"").replace('\n', "; ").replace("expected f32", "expected a number");
        self.err(e.span().unwrap_or(0..0), message)
    }

    fn finite(&self, v: &Spanned<f32>, what: &str) -> Result<f32, SceneError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(v.span(), format!("{what} must be a finite number")))
        }
    }

    fn vec3(&self, v: &V3, what: &str) -> Result<Vec3, SceneError> {
        let x = Vec3::from(*v.get_ref());
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(v.span(), format!("{what} must be 3 finite numbers")))
        }
    }

    /// A non-zero vector, normalised.
    fn direction(&self, v: &V3) -> Result<Vec3, SceneError> {
        let d = self.vec3(v, "direction")?;
        d.try_normalize().ok_or_else(|| self.err(v.span(), "direction must not be zero"))
    }

    fn angle(&self, v: &Spanned<f32>, what: &str) -> Result<f32, SceneError> {
        let a = self.finite(v, what)?;
        if a > 0.0 && a < 90.0 {
            Ok(a)
        } else {
            Err(self.err(v.span(), format!("{what} must be between 0 and 90 degrees (a half angle), got {a}")))
        }
    }
}

// ---------------------------------------------------------------------------------------
// Building the scene

fn build(src: &Source, def: SceneDef, opts: &LoadOptions) -> Result<(Scene, SceneSettings), SceneError> {
    let mut scene = Scene::default();
    let mut settings = SceneSettings::default();
    let dir = src.path.parent().unwrap_or(Path::new(""));
    let mut loaded: HashMap<PathBuf, (Vec<(usize, Material, Mat4)>, Vec<Light>)> = HashMap::new();
    let mut bounds: Option<(Vec3, Vec3)> = None;
    for m in &def.model {
        let transform = model_transform(src, m)?;
        let file = dir.join(m.path.get_ref());
        let key = std::fs::canonicalize(&file).unwrap_or_else(|_| file.clone());
        if !loaded.contains_key(&key) {
            let model = load_model(&file, opts)
                .map_err(|e| src.err(m.path.span(), format!("cannot load model \"{}\": {e}", m.path.get_ref())))?;
            settings.warnings.extend(model.warnings.iter().map(|w| format!("{}: {w}", file.display())));
            let lights = model.lights.clone();
            loaded.insert(key.clone(), (model.append_to(&mut scene), lights));
        }
        let (parts, lights) = &loaded[&key];
        for &(mesh, material, local) in parts {
            scene.add_object(mesh, material, transform * local);
            let (lo, hi) = world_bounds(&scene, mesh, transform * local);
            bounds = Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
        // The model's own lights (glTF KHR_lights_punctual) move with it.
        let scale = transform.to_scale_rotation_translation().0.max_element();
        scene.lights.extend(lights.iter().map(|l| super::builtin::place_light(l, transform, scale)));
    }
    for l in &def.light {
        add_light(src, l, &mut scene, opts, &mut settings.warnings)?;
    }
    if scene.lights.is_empty() {
        settings.warnings.push(format!("{}: no lights: the scene will be dark", src.path.display()));
    }
    if let Some(patch) = def.settings {
        check_settings(src, &patch)?;
        settings.patch = patch;
    }
    scene.background = settings.background.map_or(DEFAULT_BACKGROUND, Vec3::from);
    if let Some(env) = def.environment.as_ref().filter(|e| e.get_ref() != "none") {
        let file = src.path.parent().unwrap_or(Path::new("")).join(env.get_ref());
        let loaded = super::environment::Equirect::load(&file)
            .map_err(|e| src.err(env.span(), format!("cannot load environment {}: {e}", file.display())))?;
        scene.environment = Some(std::sync::Arc::new(loaded));
    }
    scene.camera = camera(src, def.camera.as_ref(), bounds)?;
    Ok((scene, settings))
}

/// World-space bounds of a mesh under `transform` (the transformed corners of its box).
fn world_bounds(scene: &Scene, mesh: usize, transform: Mat4) -> (Vec3, Vec3) {
    let (lo, hi) = scene.meshes[mesh].bounds();
    let corners = (0..8).map(|i| {
        let pick = |bit: usize, a: f32, b: f32| if i & bit == 0 { a } else { b };
        transform.transform_point3(Vec3::new(pick(1, lo.x, hi.x), pick(2, lo.y, hi.y), pick(4, lo.z, hi.z)))
    });
    corners.fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(a, b), p| (a.min(p), b.max(p)))
}

/// translation · rotation · scale · up-axis conversion.
fn model_transform(src: &Source, m: &ModelDef) -> Result<Mat4, SceneError> {
    let t = m.translation.as_ref().map(|v| src.vec3(v, "translation")).transpose()?.unwrap_or(Vec3::ZERO);
    let r = m.rotation.as_ref().map(|v| src.vec3(v, "rotation")).transpose()?.unwrap_or(Vec3::ZERO);
    let rotation = Quat::from_euler(EulerRot::XYZEx, r.x.to_radians(), r.y.to_radians(), r.z.to_radians());
    let scale = match &m.scale {
        None => Vec3::ONE,
        Some(s) => {
            let v = match *s.get_ref() {
                Scale::Uniform(x) => Vec3::splat(x),
                Scale::Axes(a) => Vec3::from(a),
            };
            if !(v.is_finite() && v.min_element() > 0.0) {
                return Err(src.err(s.span(), "scale must be positive (mirroring would turn the faces inside out)"));
            }
            v
        }
    };
    let up = if m.up == Some(Up::Z) { Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2) } else { Mat4::IDENTITY };
    Ok(Mat4::from_scale_rotation_translation(scale, rotation, t) * up)
}

const LIGHT_TYPES: &str = "directional, point, spot, ambient";

/// Adds light `l`; a spot light's cookie that cannot be read is a warning naming the file
/// (the light then projects none), or the error in strict mode.
fn add_light(
    src: &Source,
    l: &LightDef,
    scene: &mut Scene,
    opts: &LoadOptions,
    warnings: &mut Vec<String>,
) -> Result<(), SceneError> {
    let kind = l.kind.get_ref().as_str();
    let allowed: &[&str] = match kind {
        "directional" => &["direction"],
        "point" => &["position", "attenuation", "radius"],
        "spot" => &["position", "direction", "attenuation", "radius", "inner", "outer", "cutoff", "exponent", "cookie"],
        "ambient" => &[],
        other => {
            let message = format!("unknown light type \"{other}\", expected one of {LIGHT_TYPES}");
            return Err(src.err(l.kind.span(), message));
        }
    };
    reject_fields(src, l, kind, allowed)?;
    let color = l.color.as_ref().map(|c| src.vec3(c, "color")).transpose()?.unwrap_or(Vec3::ONE);
    let intensity = l.intensity.as_ref().map(|i| src.finite(i, "intensity")).transpose()?.unwrap_or(1.0);
    let kind = match kind {
        "ambient" => {
            scene.ambient += color * intensity;
            return Ok(());
        }
        "directional" => {
            LightKind::Directional { direction: src.direction(required(src, l, &l.direction, "direction")?)? }
        }
        "point" => LightKind::Point {
            position: src.vec3(required(src, l, &l.position, "position")?, "position")?,
            attenuation: attenuation(src, l)?,
            radius: radius(src, l)?,
        },
        _ => spot(src, l)?,
    };
    scene.lights.push(Light { kind, color, intensity, shadows: l.shadows.unwrap_or(true) });
    if let Some(cookie) = &l.cookie {
        let dir = src.path.parent().unwrap_or(Path::new(""));
        let file = dir.join(cookie.get_ref());
        match super::texture::decode(&file, true) {
            Ok(image) => scene.cookies.push(super::Cookie { light: scene.lights.len() - 1, image }),
            Err(e) if opts.strict => {
                return Err(src.err(cookie.span(), format!("cannot load cookie {}: {e}", file.display())));
            }
            Err(e) => warnings.push(format!(
                "{}: cannot load cookie {}: {e}; the spot light projects none",
                src.path.display(),
                file.display()
            )),
        }
    }
    Ok(())
}

/// Fields given that a light of this type does not take.
fn reject_fields(src: &Source, l: &LightDef, kind: &str, allowed: &[&str]) -> Result<(), SceneError> {
    let f = |v: &Option<V3>| v.as_ref().map(|s| s.span());
    let g = |v: &Option<Spanned<f32>>| v.as_ref().map(|s| s.span());
    let given = [
        ("position", f(&l.position)),
        ("direction", f(&l.direction)),
        ("attenuation", f(&l.attenuation)),
        ("radius", g(&l.radius)),
        ("inner", g(&l.inner)),
        ("outer", g(&l.outer)),
        ("cutoff", g(&l.cutoff)),
        ("exponent", g(&l.exponent)),
        ("cookie", l.cookie.as_ref().map(|c| c.span())),
    ];
    for (name, span) in given {
        if let Some(span) = span.filter(|_| !allowed.contains(&name)) {
            return Err(src.err(span, format!("\"{name}\" does not apply to {kind} lights")));
        }
    }
    Ok(())
}

fn required<'a, T>(src: &Source, l: &LightDef, v: &'a Option<T>, name: &str) -> Result<&'a T, SceneError> {
    v.as_ref().ok_or_else(|| src.err(l.kind.span(), format!("a {} light needs \"{name}\"", l.kind.get_ref())))
}

fn attenuation(src: &Source, l: &LightDef) -> Result<Attenuation, SceneError> {
    let Some(a) = &l.attenuation else { return Ok(Attenuation::default()) };
    let v = src.vec3(a, "attenuation")?;
    if v.min_element() < 0.0 || v == Vec3::ZERO {
        return Err(src.err(a.span(), "attenuation terms must be non-negative and not all zero"));
    }
    Ok(Attenuation { constant: v.x, linear: v.y, quadratic: v.z })
}

fn radius(src: &Source, l: &LightDef) -> Result<Option<f32>, SceneError> {
    let Some(r) = &l.radius else { return Ok(None) };
    let v = src.finite(r, "radius")?;
    if v <= 0.0 {
        return Err(src.err(r.span(), "radius must be positive"));
    }
    Ok(Some(v))
}

/// A spot light: `inner`/`outer` (smooth edge), or `cutoff` with an optional `exponent`.
fn spot(src: &Source, l: &LightDef) -> Result<LightKind, SceneError> {
    let position = src.vec3(required(src, l, &l.position, "position")?, "position")?;
    let direction = src.direction(required(src, l, &l.direction, "direction")?)?;
    let (inner_deg, outer_deg, exponent) = match (&l.cutoff, &l.outer) {
        (Some(_), Some(o)) => return Err(src.err(o.span(), "give either inner/outer or cutoff/exponent, not both")),
        (Some(c), None) => {
            if let Some(i) = &l.inner {
                return Err(src.err(i.span(), "\"inner\" does not apply with \"cutoff\" (use \"exponent\")"));
            }
            let e = l.exponent.as_ref().map(|e| src.finite(e, "exponent")).transpose()?.unwrap_or(0.0);
            (0.0, src.angle(c, "cutoff")?, Some(e.max(0.0)))
        }
        (None, Some(o)) => {
            if let Some(e) = &l.exponent {
                return Err(src.err(e.span(), "\"exponent\" needs \"cutoff\" instead of \"outer\""));
            }
            let outer = src.angle(o, "outer")?;
            let inner = l.inner.as_ref().map(|i| src.finite(i, "inner")).transpose()?.unwrap_or(outer * 0.8);
            if let Some(i) = l.inner.as_ref().filter(|_| !(0.0..=outer).contains(&inner)) {
                return Err(src.err(i.span(), format!("inner must be between 0 and outer ({outer})")));
            }
            (inner, outer, None)
        }
        (None, None) => return Err(src.err(l.kind.span(), "a spot light needs \"outer\" (or \"cutoff\")")),
    };
    let (attenuation, radius) = (attenuation(src, l)?, radius(src, l)?);
    Ok(LightKind::Spot { position, direction, attenuation, radius, inner_deg, outer_deg, exponent })
}

/// Checks the `[settings]` table against the limits; an error points at the value at fault.
fn check_settings(src: &Source, patch: &SettingsPatch) -> Result<(), SceneError> {
    let Err(invalid) = patch.validate() else { return Ok(()) };
    /// The file again, with the span of each `[settings]` value.
    #[derive(Deserialize)]
    struct Spans {
        settings: Option<HashMap<String, Spanned<toml::Value>>>,
    }
    let span = toml::from_str::<Spans>(src.text)
        .ok()
        .and_then(|s| s.settings?.get(invalid.key).map(|v| v.span()))
        .unwrap_or(0..0);
    Err(src.err(span, invalid.message))
}

/// The camera: as given, with the target defaulting to the centre of the models and the
/// position to a view of all of them.
fn camera(src: &Source, def: Option<&CameraDef>, bounds: Option<(Vec3, Vec3)>) -> Result<Camera, SceneError> {
    let (lo, hi) = bounds.unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
    let centre = (lo + hi) * 0.5;
    let mut cam = Camera { target: centre, ..Default::default() };
    let Some(def) = def else {
        cam.position = framing_position(centre, (hi - lo).length() * 0.5, cam.fov_y_deg);
        return Ok(cam);
    };
    if let Some(f) = &def.fov {
        let fov = src.finite(f, "fov")?;
        if !(fov > 1.0 && fov < 179.0) {
            return Err(src.err(f.span(), "fov must be between 1 and 179 degrees"));
        }
        cam.fov_y_deg = fov;
    }
    if let Some(n) = &def.near {
        cam.near = src.finite(n, "near")?;
        if cam.near <= 0.0 {
            return Err(src.err(n.span(), "near must be positive"));
        }
    }
    cam.position = match &def.position {
        Some(p) => src.vec3(p, "position")?,
        None => framing_position(centre, (hi - lo).length() * 0.5, cam.fov_y_deg),
    };
    cam.target = look_target(src, def, cam.position, centre)?;
    Ok(cam)
}

/// `target`, or the point one unit along yaw/pitch, or `centre`.
fn look_target(src: &Source, def: &CameraDef, position: Vec3, centre: Vec3) -> Result<Vec3, SceneError> {
    let angles = def.yaw.as_ref().or(def.pitch.as_ref());
    if let (Some(_), Some(a)) = (&def.target, angles) {
        return Err(src.err(a.span(), "give either target or yaw/pitch, not both"));
    }
    if let Some(t) = &def.target {
        let target = src.vec3(t, "target")?;
        if target.distance(position) < 1e-6 {
            return Err(src.err(t.span(), "target must differ from the camera position"));
        }
        return Ok(target);
    }
    if angles.is_none() {
        return Ok(if centre.distance(position) < 1e-6 { position + Vec3::NEG_Z } else { centre });
    }
    let yaw = def.yaw.as_ref().map(|y| src.finite(y, "yaw")).transpose()?.unwrap_or(0.0).to_radians();
    let pitch = def.pitch.as_ref().map(|p| src.finite(p, "pitch")).transpose()?.unwrap_or(0.0);
    let pitch = pitch.clamp(-89.0, 89.0).to_radians();
    Ok(position + Vec3::new(yaw.sin() * pitch.cos(), pitch.sin(), -yaw.cos() * pitch.cos()))
}

/// A point from which a sphere (centre, radius) fills the vertical field of view, slightly
/// above and in front (+Z) of it.
fn framing_position(centre: Vec3, radius: f32, fov_y_deg: f32) -> Vec3 {
    let distance = radius.max(1e-3) / (fov_y_deg.to_radians() * 0.5).sin() * 1.1;
    centre + Vec3::new(0.0, 0.35, 1.0).normalize() * distance
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::{Antialias, LightVolumes, MsaaShading, Preset, Settings, SizeChoice, Tonemap};

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vkdefer-scene-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("models")).unwrap();
        std::fs::write(d.join("models/tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        d
    }

    fn load(d: &Path, text: &str) -> Result<(Scene, SceneSettings), SceneError> {
        let p = d.join("scene.toml");
        std::fs::write(&p, text).unwrap();
        load_scene_file(&p, &LoadOptions::default())
    }

    /// (line, column, message) of a scene-file error.
    fn error_at(d: &Path, text: &str) -> (usize, usize, String) {
        match load(d, text) {
            Err(SceneError::SceneFile { line, column, message, path }) => {
                assert!(path.ends_with("scene.toml"));
                (line, column, message)
            }
            other => panic!("expected a scene-file error, got {other:?}"),
        }
    }

    #[test]
    fn environment_loads_relative_to_the_file_or_names_what_failed() {
        let d = dir("environment");
        let model = "[[model]]\npath = \"models/tri.obj\"\n";
        let (s, _) = load(&d, &format!("environment = \"none\"\n{model}")).unwrap();
        assert!(s.environment.is_none());
        // A 4x2 Radiance file of radiance 0.5 beside the scene file.
        let img = image::Rgb32FImage::from_pixel(4, 2, image::Rgb([0.5, 0.5, 0.5]));
        img.save(d.join("sky.hdr")).unwrap();
        let (s, _) = load(&d, &format!("environment = \"sky.hdr\"\n{model}")).unwrap();
        let e = s.environment.expect("loaded");
        assert_eq!((e.width, e.height), (4, 2));
        assert!(e.texels.iter().all(|t| (t.x - 0.5).abs() < 0.01), "{:?}", e.texels[0]);
        let (line, column, message) = error_at(&d, &format!("environment = \"gone.hdr\"\n{model}"));
        assert_eq!((line, column), (1, 15));
        assert!(message.contains("cannot load environment") && message.contains("gone.hdr"), "{message}");
    }

    #[test]
    fn line_and_column_count_characters() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("é = 1\nx", 3), (1, 3));
        assert_eq!(line_column("ab", 99), (1, 3));
    }

    #[test]
    fn errors_point_at_the_offending_value() {
        let d = dir("errors");
        let cases = [
            // Missing field: the [[model]] table that lacks `path`.
            ("[camera]\nfov = 50\n\n[[model]]\ntranslation = [0, 1, 0]\n", (4, 1), "missing field \"path\""),
            // Wrong type: the value.
            (
                "[camera]\nposition = [0, 2, 6]\nfov = \"wide\"\n",
                (3, 7),
                "invalid type: string \"wide\", expected a number",
            ),
            // Unknown light type: the value of `type`.
            (
                "[[light]]\nposition = [1, 2, 3]\n    type = \"laser\"\n",
                (3, 12),
                "unknown light type \"laser\", expected one of directional, point, spot, ambient",
            ),
            // Bad model path: the path string.
            (
                "[[model]]\npath = \"models/tri.obj\"\n[[model]]\npath   =  \"nope.obj\"\n",
                (4, 11),
                "cannot load model \"nope.obj\"",
            ),
            // Unknown key.
            ("[settings]\nexposure = 1.0\nglow = true\n", (3, 1), "unknown field \"glow\""),
            ("[settings]\nexposure = \"bright\"\n", (2, 12), "positive number or \"auto\""),
            ("[settings]\nssao_samples = 0\n", (2, 16), "between 1 and 64"),
            ("[settings]\nmsaa = 3\n", (2, 8), "msaa must be 1, 2, 4 or 8"),
            // A limit broken after other keys: its own value, wherever it is.
            ("[settings]\nmsaa = 4\nshadow_budget = -1\n", (3, 17), "shadow_budget must be between 0 and 8"),
            ("[settings]\nbloom = true\n\nbackground = [0, -1, 0]\n", (4, 14), "background must not be negative"),
            ("[settings]\ngbuffer = \"huge\"\n", (2, 11), "unknown variant \"huge\""),
            ("[[light]]\ntype = \"point\"\ncolor = [1, 1, 1]\n", (2, 8), "a point light needs \"position\""),
            (
                "[[light]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nradius = 4\n",
                (4, 10),
                "\"radius\" does not apply to directional lights",
            ),
            (
                "[[light]]\ntype = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\nouter = 120\n",
                (5, 9),
                "outer must be between 0 and 90",
            ),
            ("[[model]]\npath = \"models/tri.obj\"\nscale = 0\n", (3, 9), "scale must be positive"),
            (
                "[[model]]\npath = \"models/tri.obj\"\nscale = \"big\"\n",
                (3, 9),
                "expected a positive number or an array of 3",
            ),
            ("[camera]\ntarget = [0, 0, 0]\nyaw = 10\n", (3, 7), "either target or yaw/pitch"),
            ("[camera\n", (1, 8), "invalid table header; expected"),
        ];
        for (text, (line, column), needle) in cases {
            let (l, c, m) = error_at(&d, text);
            assert_eq!((l, c), (line, column), "{text:?}: {m}");
            assert!(m.contains(needle), "{text:?}: {m:?} does not contain {needle:?}");
        }
        let e = load(&d, "[[model]]\npath   =  \"nope.obj\"\n").unwrap_err().to_string();
        assert!(e.contains("scene.toml:2:11: cannot load model \"nope.obj\": ") && e.contains("nope.obj: "), "{e}");
    }

    #[test]
    fn the_documented_example_loads() {
        let d = dir("example");
        let text = r#"
[camera]
position = [0, 2, 6]
target = [0, 0.5, 0]
fov = 50

[[model]]
path = "models/tri.obj"
translation = [1, 0, 0]
rotation = [0, 90, 0]
scale = 2.0

[[model]]
path = "models/../models/tri.obj"
scale = [1, 2, 3]
up = "z"

[[light]]
type = "point"
position = [1, 2, 3]
color = [1, 0.8, 0.6]
intensity = 3
attenuation = [1, 0.35, 0.44]
radius = 5

[[light]]
type = "spot"
position = [0, 3, 0]
direction = [0, -2, 0]
inner = 20
outer = 30

[[light]]
type = "spot"
position = [0, 3, 0]
direction = [0, -1, 0]
cutoff = 25
exponent = 8
shadows = false

[[light]]
type = "directional"
direction = [0, -1, 0]

[[light]]
type = "ambient"
color = [1, 0.5, 0.5]
intensity = 0.1

[settings]
gbuffer = "wide"
light_volumes = "backface"
tonemap = "reinhard"
aa = "fxaa"
msaa = 4
msaa_shading = "all"
background = [0.1, 0.2, 0.3]
exposure = 1.5
ssao = true
ssao_samples = 8
ssao_radius = 0.25
bloom = true
bloom_threshold = 2.0
bloom_intensity = 0.5
bulbs = true
shadows = true
shadow_cascades = 2
shadow_size = 512
shadow_budget = 2
"#;
        let (scene, settings) = load(&d, text).unwrap();
        assert_eq!(scene.camera.position, Vec3::new(0.0, 2.0, 6.0));
        assert_eq!((scene.camera.target, scene.camera.fov_y_deg), (Vec3::new(0.0, 0.5, 0.0), 50.0));
        // The same file twice: one mesh, two objects.
        assert_eq!((scene.meshes.len(), scene.objects.len()), (1, 2));
        let t0 = scene.objects[0].transform;
        assert!(t0.transform_point3(Vec3::X).abs_diff_eq(Vec3::new(1.0, 0.0, -2.0), 1e-5));
        // Z-up: the model's +Z becomes +Y (then scaled by y = 2).
        assert!(scene.objects[1].transform.transform_vector3(Vec3::Z).abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-5));
        assert_eq!(scene.lights.len(), 4);
        let LightKind::Point { radius, attenuation, .. } = scene.lights[0].kind else { panic!() };
        assert_eq!((radius, attenuation.linear, scene.lights[0].intensity), (Some(5.0), 0.35, 3.0));
        let LightKind::Spot { direction, inner_deg, outer_deg, exponent, .. } = scene.lights[1].kind else { panic!() };
        assert_eq!((direction, inner_deg, outer_deg, exponent), (Vec3::NEG_Y, 20.0, 30.0, None));
        let LightKind::Spot { outer_deg, exponent, .. } = scene.lights[2].kind else { panic!() };
        assert_eq!((outer_deg, exponent), (25.0, Some(8.0)));
        assert_eq!(scene.lights.iter().map(|l| l.shadows).collect::<Vec<_>>(), [true, true, false, true]);
        assert_eq!(
            (settings.shadows, settings.shadow_cascades, settings.shadow_size, settings.shadow_budget),
            (Some(true), Some(2), Some(SizeChoice::Texels(512)), Some(2))
        );
        assert!(matches!(scene.lights[3].kind, LightKind::Directional { .. }));
        assert_eq!(scene.ambient, Vec3::new(0.1, 0.05, 0.05));
        assert_eq!(scene.background, Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(settings.gbuffer, Some(Preset::Wide));
        assert_eq!((settings.light_volumes, settings.tonemap), (Some(LightVolumes::Backface), Some(Tonemap::Reinhard)));
        assert_eq!(settings.aa, Some(Antialias::Fxaa));
        assert_eq!((settings.msaa, settings.msaa_shading), (Some(4), Some(MsaaShading::All)));
        let mut s = Settings::default();
        settings.apply(&mut s);
        assert_eq!((s.gbuffer, s.exposure, s.light_volumes), (Preset::Wide, 1.5, LightVolumes::Backface));
        assert!(!s.auto_exposure);
        assert_eq!((s.ssao.enabled, s.ssao.samples, s.ssao.radius), (true, 8, 0.25));
        assert_eq!((s.bloom.enabled, s.bloom.threshold, s.bloom.intensity), (true, 2.0, 0.5));
        assert!(s.bulbs);
        let (_, auto) = load(&d, "[settings]\nexposure = \"auto\"\nssao = false\n").unwrap();
        let mut s = Settings {
            ssao: crate::settings::SsaoSettings { enabled: true, ..Default::default() },
            ..Default::default()
        };
        auto.apply(&mut s);
        assert!(s.auto_exposure && !s.ssao.enabled);
        assert_eq!(s.exposure, 1.0);
    }

    #[test]
    fn without_a_camera_the_models_are_framed() {
        let d = dir("framing");
        let (scene, settings) = load(&d, "[[model]]\npath = \"models/tri.obj\"\ntranslation = [10, 0, 0]\n").unwrap();
        let c = scene.camera;
        assert!(c.target.abs_diff_eq(Vec3::new(10.5, 0.5, 0.0), 1e-5));
        assert!(c.position.z > c.target.z && c.position.distance(c.target) > 0.5);
        assert!(settings.warnings.iter().any(|w| w.contains("no lights")));
        assert_eq!(scene.background, DEFAULT_BACKGROUND);
        // yaw/pitch: yaw 90 looks down +X.
        let (scene, _) = load(&d, "[camera]\nposition = [0, 1, 0]\nyaw = 90\n").unwrap();
        assert!((scene.camera.target - scene.camera.position).abs_diff_eq(Vec3::X, 1e-5));
    }

    /// A spot light's cookie loads relative to the scene file; a missing or unreadable one
    /// is a warning naming the file, or an error at the key in strict mode; other light
    /// types reject the key.
    #[test]
    fn cookies_load_warn_or_fail_in_strict_mode() {
        let d = dir("cookies");
        image::RgbaImage::from_pixel(4, 4, image::Rgba([255, 0, 0, 255])).save(d.join("red.png")).unwrap();
        std::fs::write(d.join("broken.png"), b"not a png").unwrap();
        let spot = |cookie: &str| {
            format!(
                "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\n\n[[light]]\ntype = \"spot\"\n\
                 position = [0, 3, 0]\ndirection = [0, -1, 0]\nouter = 30\ncookie = \"{cookie}\"\n"
            )
        };
        let (scene, settings) = load(&d, &spot("red.png")).unwrap();
        assert_eq!(scene.cookies.len(), 1);
        assert_eq!((scene.cookies[0].light, scene.cookies[0].image.width), (1, 4));
        assert!(settings.warnings.is_empty(), "{:?}", settings.warnings);
        for bad in ["missing.png", "broken.png"] {
            let (scene, settings) = load(&d, &spot(bad)).unwrap();
            assert!(scene.cookies.is_empty());
            assert!(
                settings.warnings.iter().any(|w| w.contains(bad) && w.contains("cookie")),
                "{bad}: {:?}",
                settings.warnings
            );
            let p = d.join("scene.toml");
            match load_scene_file(&p, &LoadOptions { strict: true }) {
                Err(SceneError::SceneFile { line, message, .. }) => {
                    assert_eq!(line, 10, "{message}");
                    assert!(message.contains(bad) && message.contains("cookie"), "{message}");
                }
                other => panic!("{bad} in strict mode: {other:?}"),
            }
        }
        let (_, _, message) = error_at(&d, "[[light]]\ntype = \"point\"\nposition = [0, 1, 0]\ncookie = \"red.png\"\n");
        assert!(message.contains("cookie"), "{message}");
    }
}
