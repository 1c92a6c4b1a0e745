//! Wavefront OBJ + MTL loading (through `tobj`) into meshes, Blinn-Phong materials and
//! decoded textures, ready for upload.
//!
//! What the loader adds on top of `tobj`:
//! * one [`MeshData`] per (OBJ object/group, material), so every draw range has one material;
//! * smooth normals where the file has none, texture coordinates flipped to top-down
//!   (OBJ `v` runs bottom-up, Vulkan samples top-down), tangents with handedness from the UVs
//!   (see [`compute_tangents`]);
//! * MTL texture options (`-bm 0.5`, `-s 1 1 1`, ...) stripped, Windows `\` separators
//!   accepted, paths resolved relative to the MTL file; every texture file decoded once,
//!   all of them in parallel;
//! * robustness: face indices are checked before `tobj` sees them (with line numbers, and
//!   because `tobj` overflows on relative indices that reach before the first element),
//!   short colour statements such as `Kd 0.5` are expanded (MTL allows them; `tobj` panics
//!   on them), polylines (`l`) and point/line faces are dropped (they are not surfaces), and
//!   missing MTL or texture files become warnings unless [`LoadOptions::strict`] is set.
//!
//! Texture coordinates and the tangent frame: `uv` is top-down, the tangent points along
//! +u and the bitangent `cross(normal, tangent) · w` along +v (down the image), as in the
//! built-in meshes. See [`super::texture`] for how normal maps are decoded against it.

use super::error::SceneError;
use super::{texture, Camera, Light, Material, MeshData, Scene, TextureData, Vertex};
use glam::{Mat4, Vec2, Vec3};
use rayon::prelude::*;
use std::cell::RefCell;
use std::collections::{HashMap, HashSet};
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

/// How forgiving the loaders are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Fail on a missing or broken MTL or texture file instead of warning and falling back to
    /// the material constants.
    pub strict: bool,
}

/// A loaded OBJ: meshes, materials and textures, and which material each mesh is drawn with.
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// Non-empty triangle meshes (indices always in range).
    pub meshes: Vec<MeshData>,
    /// Materials; their map indices refer to [`Model::textures`].
    pub materials: Vec<Material>,
    /// Material names (from the MTL, or `"default"`), parallel to `materials`.
    pub material_names: Vec<String>,
    /// Decoded textures, each file once per colour space it is used in.
    pub textures: Vec<TextureData>,
    /// (mesh index, material index) per draw.
    pub parts: Vec<(usize, usize)>,
    /// Model-space placement of each part, parallel to `parts` (identity for OBJ; a glTF
    /// node's world transform). One mesh may be placed by several parts.
    pub transforms: Vec<Mat4>,
    /// Lights the file brings (glTF KHR_lights_punctual), in model space.
    pub lights: Vec<Light>,
    /// The file's camera (glTF: the first perspective camera), in model space.
    pub camera: Option<Camera>,
    /// Things that were skipped or replaced by defaults, one readable sentence each.
    pub warnings: Vec<String>,
    /// Bounds (min, max) over all placed parts.
    pub bounds: (Vec3, Vec3),
    /// Triangles drawn (a mesh placed twice counts twice; glTF back faces added for
    /// doubleSided do not count).
    pub triangles: usize,
}

impl Model {
    /// Moves the meshes and textures into `scene` and returns one (scene mesh index,
    /// material with scene texture indices, model-space transform) per part, for
    /// [`Scene::add_object`] (several times to place the model more than once).
    pub fn append_to(self, scene: &mut Scene) -> Vec<(usize, Material, Mat4)> {
        let (mesh_base, texture_base) = (scene.meshes.len(), scene.textures.len());
        scene.meshes.extend(self.meshes);
        scene.textures.extend(self.textures);
        let shift = |m: &mut Option<usize>| *m = m.map(|i| i + texture_base);
        self.parts
            .iter()
            .enumerate()
            .map(|(i, &(mesh, material))| {
                let mut m = self.materials.get(material).copied().unwrap_or_default();
                for map in m.maps_mut() {
                    shift(map);
                }
                (mesh_base + mesh, m, self.transforms.get(i).copied().unwrap_or(Mat4::IDENTITY))
            })
            .collect()
    }
}

/// Loads an OBJ file, its MTL libraries and the textures they name.
///
/// Errors name the file (and the line where one is known); a model without a single triangle
/// is an error too. Missing MTL/texture files are warnings in [`Model::warnings`] unless
/// `opts.strict`.
pub fn load_obj(path: &Path, opts: &LoadOptions) -> Result<Model, SceneError> {
    let bytes = std::fs::read(path).map_err(|error| SceneError::Io { path: path.into(), error })?;
    let err = |line, message| SceneError::Obj { path: path.into(), line, message };
    if bytes.starts_with(&[0xfe, 0xff]) || bytes.starts_with(&[0xff, 0xfe]) {
        return Err(err(Some(1), "the file is UTF-16 text; OBJ files must be UTF-8 or ASCII".into()));
    }
    let prepared = prepare_obj(&bytes);
    check_face_indices(&prepared.text).map_err(|(line, m)| err(Some(line), m))?;
    let libs = MtlLibs::new(path.parent().unwrap_or(Path::new("")));
    let models = run_tobj(&prepared.text, &libs).map_err(|(line, m)| err(line, m))?;
    let mut warnings = Vec::new();
    if let Some((first, count)) = prepared.latin1 {
        warnings.push(format!("{count} line(s) are not UTF-8 (the first is line {first}); read as Latin-1"));
    }
    if prepared.polylines > 0 {
        warnings.push(format!("{} polyline statement(s) (`l`) ignored: lines are not rendered", prepared.polylines));
    }
    let libs = libs.finish(opts.strict, &mut warnings)?;
    warn_unknown_usemtl(&prepared.text, &libs, &mut warnings);
    let (mut model, requests) = assemble(&models, &libs, &mut warnings);
    if model.triangles == 0 {
        return Err(err(None, "no triangles: the file holds only points, lines or nothing at all".into()));
    }
    model.textures = load_textures(&mut model, &requests, opts.strict, &mut warnings)?;
    model.warnings = warnings;
    Ok(model)
}

// ---------------------------------------------------------------------------------------
// Source preparation and checks (before tobj)

/// The OBJ text handed to `tobj`.
struct Prepared {
    text: Vec<u8>,
    /// Number of `l` statements blanked out.
    polylines: usize,
    /// Lines that were not UTF-8 (read as Latin-1): the first one and how many.
    latin1: Option<(usize, usize)>,
}

/// Removes a UTF-8 byte order mark, reads lines that are not UTF-8 as Latin-1 (old exporters
/// write material names that way), blanks polyline (`l`) statements, drops vertex colours
/// (`v x y z r g b` → `v x y z`: unused here, and `tobj` rejects files that colour only some
/// vertices) and completes one-value texture coordinates (`vt u` → `vt u 0`, as OBJ defines
/// them; `tobj` rejects them). Line breaks are kept, so line numbers stay those of the file.
fn prepare_obj(bytes: &[u8]) -> Prepared {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let mut p = Prepared { text: Vec::with_capacity(bytes.len()), polylines: 0, latin1: None };
    for (i, line) in bytes.split_inclusive(|&b| b == b'\n').enumerate() {
        let line = utf8_line(line, i + 1, &mut p.latin1);
        let eol: &[u8] = if line.ends_with(b"\n") { b"\n" } else { b"" };
        let words: Vec<&[u8]> = words(&line).collect();
        match words.first().copied() {
            Some(b"l") => {
                p.polylines += 1;
                p.text.extend_from_slice(eol);
            }
            Some(b"v") if words.len() == 7 => {
                p.text.extend_from_slice(&words[..4].join(&b' '));
                p.text.extend_from_slice(eol);
            }
            Some(b"vt") if words.len() == 2 => {
                p.text.extend_from_slice(&[words[0], words[1], b"0"].join(&b' '));
                p.text.extend_from_slice(eol);
            }
            _ => p.text.extend_from_slice(&line),
        }
    }
    p
}

/// The line as UTF-8; a line that is not is decoded as Latin-1 and noted in `latin1`.
fn utf8_line<'a>(line: &'a [u8], number: usize, latin1: &mut Option<(usize, usize)>) -> std::borrow::Cow<'a, [u8]> {
    if std::str::from_utf8(line).is_ok() {
        return line.into();
    }
    latin1.get_or_insert((number, 0)).1 += 1;
    line.iter().map(|&b| b as char).collect::<String>().into_bytes().into()
}

/// Whitespace-separated words of a line.
fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty())
}

/// (1-based line number, line) of every line of prepared (UTF-8) text.
fn text_lines(text: &[u8]) -> impl Iterator<Item = (usize, &str)> {
    text.split(|&b| b == b'\n').enumerate().filter_map(|(i, l)| Some((i + 1, std::str::from_utf8(l).ok()?)))
}

#[derive(Clone, Copy, Default)]
struct Counts {
    v: usize,
    vt: usize,
    vn: usize,
}

impl Counts {
    fn add(&mut self, keyword: &str) {
        match keyword {
            "v" => self.v += 1,
            "vt" => self.vt += 1,
            "vn" => self.vn += 1,
            _ => {}
        }
    }
}

/// Checks every face index against the vertex data: 0 is invalid, relative (negative) indices
/// must not reach before the first element, absolute ones must exist somewhere in the file.
/// Texture/normal indices are only checked where the file has any (as `tobj` does).
/// Returns the first bad line and what is wrong with it.
fn check_face_indices(text: &[u8]) -> Result<(), (usize, String)> {
    let mut total = Counts::default();
    for (_, line) in text_lines(text) {
        total.add(line.split_whitespace().next().unwrap_or(""));
    }
    let mut so_far = Counts::default();
    for (n, line) in text_lines(text) {
        let mut w = line.split_whitespace();
        let keyword = w.next().unwrap_or("");
        so_far.add(keyword);
        if keyword == "f" {
            for vertex in w {
                check_face_vertex(vertex, so_far, total).map_err(|m| (n, m))?;
            }
        }
    }
    Ok(())
}

fn check_face_vertex(vertex: &str, so_far: Counts, total: Counts) -> Result<(), String> {
    let parts: Vec<&str> = vertex.split('/').collect();
    if parts.len() > 3 {
        return Ok(()); // tobj reports the syntax error
    }
    let kinds = [("position", so_far.v, total.v), ("texture", so_far.vt, total.vt), ("normal", so_far.vn, total.vn)];
    for (i, (part, (what, before, count))) in parts.iter().zip(kinds).enumerate() {
        let Ok(x) = part.parse::<i64>() else { continue };
        if i > 0 && count == 0 {
            continue;
        }
        let bad = match x {
            0 => Some("0 is not an index (OBJ indices start at 1)".to_string()),
            x if x < 0 && x.unsigned_abs() as usize > before => {
                Some(format!("relative index {x} reaches before the first {what} ({before} defined so far)"))
            }
            x if x > 0 && x as u64 > count as u64 => Some(format!("index {x} is out of range ({count} in the file)")),
            _ => None,
        };
        if let Some(b) = bad {
            return Err(format!("face vertex \"{vertex}\": {what} {b}"));
        }
    }
    Ok(())
}

/// Expands single-value colours (`Kd 0.5` means `Kd 0.5 0.5 0.5`) and rejects colours with 0
/// or 2 numbers, which `tobj` would panic on; reads non-UTF-8 lines as Latin-1, as for the OBJ
/// (so material names written that way still match). Other lines are left alone.
fn prepare_mtl(bytes: &[u8]) -> Result<Vec<u8>, (usize, String)> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let mut out = Vec::with_capacity(bytes.len() + 64);
    let mut latin1 = None;
    for (i, line) in bytes.split_inclusive(|&b| b == b'\n').enumerate() {
        let line = utf8_line(line, i + 1, &mut latin1);
        let w: Vec<&[u8]> = words(&line).collect();
        let colour = matches!(w.first().copied(), Some(b"Ka" | b"Kd" | b"Ks" | b"Ke"));
        let numeric = w.iter().skip(1).all(|x| std::str::from_utf8(x).is_ok_and(|s| s.parse::<f32>().is_ok()));
        match w.len() {
            2 if colour && numeric => {
                out.extend_from_slice(&[w[0], w[1], w[1], w[1]].join(&b' '));
                out.push(b'\n');
            }
            1 | 3 if colour && numeric => {
                let k = String::from_utf8_lossy(w[0]);
                return Err((i + 1, format!("{k} needs 1 or 3 numbers, got {}", w.len() - 1)));
            }
            _ => out.extend_from_slice(&line),
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Running tobj

/// An in-memory reader that remembers how far `tobj` has read, to name the failing line.
struct Tracked<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Tracked<'_> {
    /// The line containing the last byte consumed (the line being parsed).
    fn line(&self) -> usize {
        let read = &self.data[..self.pos];
        let full = read.iter().filter(|&&b| b == b'\n').count();
        full + usize::from(!read.is_empty() && !read.ends_with(b"\n"))
    }
}

impl Read for Tracked<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.data.len() - self.pos);
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

impl BufRead for Tracked<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }
    fn consume(&mut self, amt: usize) {
        self.pos = (self.pos + amt).min(self.data.len());
    }
}

fn tobj_options() -> tobj::LoadOptions {
    tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() }
}

/// Parses the prepared OBJ text; errors carry the line `tobj` was reading where it means one.
fn run_tobj(text: &[u8], libs: &MtlLibs) -> Result<Vec<tobj::Model>, (Option<usize>, String)> {
    let mut reader = Tracked { data: text, pos: 0 };
    match tobj::load_obj_buf(&mut reader, &tobj_options(), |p| libs.load(p)) {
        Ok((models, _)) => Ok(models),
        Err(e) => Err((line_of_error(e, &reader), describe_obj_error(e))),
    }
}

/// Errors raised while `tobj` exports a finished object are not about the line it is reading.
fn line_of_error(e: tobj::LoadError, reader: &Tracked) -> Option<usize> {
    use tobj::LoadError::*;
    match e {
        FaceVertexOutOfBounds
        | FaceTexCoordOutOfBounds
        | FaceNormalOutOfBounds
        | FaceColorOutOfBounds
        | InvalidPolygon => None,
        _ => Some(reader.line()),
    }
}

fn describe_obj_error(e: tobj::LoadError) -> String {
    match e {
        tobj::LoadError::ReadError => "not valid UTF-8 text (read error)".into(),
        tobj::LoadError::MaterialParseError => "material parse error (`usemtl` without a material name?)".into(),
        e => e.to_string(),
    }
}

/// The MTL libraries an OBJ names, loaded through `tobj`'s callback: it records which file
/// each material came from (texture paths are relative to it) and what failed.
struct MtlLibs<'a> {
    obj_dir: &'a Path,
    loaded: RefCell<Vec<MtlFile>>,
    failed: RefCell<Vec<(PathBuf, Option<usize>, String)>>,
}

/// A loaded MTL file and its materials (in `tobj`'s merged order).
struct MtlFile {
    path: PathBuf,
    materials: Vec<tobj::Material>,
}

impl<'a> MtlLibs<'a> {
    fn new(obj_dir: &'a Path) -> Self {
        MtlLibs { obj_dir, loaded: RefCell::default(), failed: RefCell::default() }
    }

    /// `tobj`'s material loader. `name` is the `mtllib` argument; several names separated by
    /// spaces are accepted when no file has the whole string as its name.
    fn load(&self, name: &Path) -> tobj::MTLLoadResult {
        let name = name.to_string_lossy().replace('\\', "/");
        let full = self.obj_dir.join(&name);
        if full.is_file() || !name.trim().contains(char::is_whitespace) {
            return self.load_one(full);
        }
        let mut all: Option<(Vec<tobj::Material>, _)> = None;
        for part in name.split_whitespace() {
            let Ok((mats, map)) = self.load_one(self.obj_dir.join(part)) else { continue };
            match &mut all {
                None => all = Some((mats, map)),
                Some((all_mats, all_map)) => {
                    let offset = all_mats.len();
                    all_map.extend(map.into_iter().map(|(k, i)| (k, i + offset)));
                    all_mats.extend(mats);
                }
            }
        }
        all.ok_or(tobj::LoadError::OpenFileFailed)
    }

    fn load_one(&self, path: PathBuf) -> tobj::MTLLoadResult {
        let fail = |line, message: String| {
            self.failed.borrow_mut().push((path.clone(), line, message));
            tobj::LoadError::OpenFileFailed
        };
        let bytes = std::fs::read(&path).map_err(|e| fail(None, e.to_string()))?;
        let text = prepare_mtl(&bytes).map_err(|(line, m)| fail(Some(line), m))?;
        let mut reader = Tracked { data: &text, pos: 0 };
        let (mats, map) = tobj::load_mtl_buf(&mut reader).map_err(|e| fail(Some(reader.line()), e.to_string()))?;
        self.loaded.borrow_mut().push(MtlFile { path: path.clone(), materials: mats.clone() });
        Ok((mats, map))
    }

    /// Failures become warnings, or the error in strict mode.
    fn finish(self, strict: bool, warnings: &mut Vec<String>) -> Result<Vec<MtlFile>, SceneError> {
        for (path, line, message) in self.failed.into_inner() {
            if strict {
                return Err(SceneError::Obj { path, line, message: format!("material library: {message}") });
            }
            let at = line.map(|l| format!(":{l}")).unwrap_or_default();
            warnings.push(format!("material library {}{at}: {message}; its materials are not used", path.display()));
        }
        Ok(self.loaded.into_inner())
    }
}

/// Warns about `usemtl` names that no MTL file defines (`tobj` silently uses no material).
/// Nothing is said when no library loaded (that already gave a warning, or there is none).
fn warn_unknown_usemtl(text: &[u8], libs: &[MtlFile], warnings: &mut Vec<String>) {
    if libs.is_empty() {
        return;
    }
    let known: HashSet<&str> = libs.iter().flat_map(|l| l.materials.iter().map(|m| m.name.as_str())).collect();
    let mut seen = HashSet::new();
    for (n, line) in text_lines(text) {
        if line.split_whitespace().next() != Some("usemtl") {
            continue;
        }
        let name = line.split_once(' ').map_or("", |(_, rest)| rest.trim());
        if !name.is_empty() && !known.contains(name) && seen.insert(name.to_string()) {
            warnings.push(format!("line {n}: usemtl \"{name}\": no such material; the default material is used"));
        }
    }
}

// ---------------------------------------------------------------------------------------
// Meshes

/// Builds meshes and materials from `tobj`'s models; textures are only requested here.
fn assemble(models: &[tobj::Model], libs: &[MtlFile], warnings: &mut Vec<String>) -> (Model, Vec<TexRequest>) {
    let mut out = Model { bounds: (Vec3::ZERO, Vec3::ZERO), ..Default::default() };
    let mut materials = Materials::new(libs);
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for m in models {
        let Some(mesh) = build_mesh(m, warnings) else { continue };
        let (a, b) = mesh.bounds();
        (lo, hi) = (lo.min(a), hi.max(b));
        out.triangles += mesh.indices.len() / 3;
        let material = materials.index_of(m.mesh.material_id, warnings);
        out.parts.push((out.meshes.len(), material));
        out.transforms.push(Mat4::IDENTITY);
        out.meshes.push(mesh);
    }
    if out.triangles > 0 {
        out.bounds = (lo, hi);
    }
    out.materials = materials.list;
    out.material_names = materials.names;
    (out, materials.requests)
}

/// One mesh from a `tobj` model, or `None` (with a warning where there was something) when it
/// has no real triangle.
fn build_mesh(m: &tobj::Model, warnings: &mut Vec<String>) -> Option<MeshData> {
    let src = &m.mesh;
    let positions: Vec<Vec3> = src.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])).collect();
    let (tris, dropped_points, dropped_nan) = triangles(&src.indices, &positions);
    if dropped_nan > 0 {
        warnings.push(format!("object \"{}\": {dropped_nan} triangle(s) with non-finite positions dropped", m.name));
    }
    if tris.is_empty() {
        if dropped_points > 0 {
            warnings.push(format!("object \"{}\": no triangles (points/lines only), skipped", m.name));
        }
        return None;
    }
    let n = positions.len();
    let normals = (src.normals.len() == 3 * n).then_some(&src.normals);
    let uvs = (src.texcoords.len() == 2 * n).then_some(&src.texcoords);
    if uvs.is_none() && !src.texcoords.is_empty() {
        warnings.push(format!("object \"{}\": only some vertices have texture coordinates; UVs ignored", m.name));
    }
    let mut mesh = compact(&m.name, &tris, &positions, normals.map(|v| &v[..]), uvs.map(|v| &v[..]));
    fix_normals(&mut mesh, normals.is_some());
    compute_tangents(&mut mesh);
    Some(mesh)
}

/// Triangles with three distinct, in-range vertices at finite positions; also counts the
/// dropped point/line "triangles" (repeated vertices) and the non-finite ones.
fn triangles(indices: &[u32], positions: &[Vec3]) -> (Vec<[u32; 3]>, usize, usize) {
    let (mut points, mut nan) = (0, 0);
    let ok = |i: u32| positions.get(i as usize).is_some_and(|p| p.is_finite());
    let tris = indices
        .chunks_exact(3)
        .filter_map(|t| {
            let t = [t[0], t[1], t[2]];
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                points += 1;
                None
            } else if !t.iter().all(|&i| ok(i)) {
                nan += 1;
                None
            } else {
                Some(t)
            }
        })
        .collect();
    (tris, points, nan)
}

/// Vertices used by `tris`, renumbered in order of first use. UVs are flipped to top-down.
fn compact(name: &str, tris: &[[u32; 3]], pos: &[Vec3], normals: Option<&[f32]>, uvs: Option<&[f32]>) -> MeshData {
    let mut remap = vec![u32::MAX; pos.len()];
    let mut mesh = MeshData { name: name.to_string(), ..Default::default() };
    for &i in tris.iter().flatten() {
        let i = i as usize;
        if remap[i] == u32::MAX {
            remap[i] = mesh.vertices.len() as u32;
            let normal = normals.map_or([0.0; 3], |n| [n[3 * i], n[3 * i + 1], n[3 * i + 2]]);
            let uv = uvs.map_or(Vec2::ZERO, |t| Vec2::new(t[2 * i], 1.0 - t[2 * i + 1]));
            let uv = if uv.is_finite() { uv } else { Vec2::ZERO };
            mesh.vertices.push(Vertex { position: pos[i].into(), normal, uv: uv.into(), tangent: [0.0; 4] });
        }
        mesh.indices.push(remap[i]);
    }
    mesh
}

/// Normalises file normals; where there are none, or one is zero or not finite, uses the
/// smooth area-weighted normal instead.
fn fix_normals(mesh: &mut MeshData, from_file: bool) {
    if !from_file {
        mesh.compute_normals();
        return;
    }
    let mut bad = false;
    for v in &mut mesh.vertices {
        let n = Vec3::from(v.normal);
        let len = n.length();
        bad |= !(len.is_finite() && len > 1e-12);
        v.normal = (n / len).into();
    }
    if bad {
        let mut smooth = mesh.clone();
        smooth.compute_normals();
        for (v, s) in mesh.vertices.iter_mut().zip(&smooth.vertices) {
            if !Vec3::from(v.normal).is_finite() {
                v.normal = s.normal;
            }
        }
    }
}

/// Per-vertex tangents from the UVs: per-triangle ∂p/∂u and ∂p/∂v directions, area weighted
/// and accumulated, then made orthogonal to the vertex normal (Gram-Schmidt). `w` is the sign
/// of `dot(cross(normal, tangent), ∂p/∂v)`: +1 where counter-clockwise (front-facing)
/// triangles also run counter-clockwise in (u, v), i.e. have a positive signed UV area, −1
/// where the UVs are mirrored. The bitangent `cross(normal, tangent) · w` thus points along
/// +v, down the image. (An OBJ's usual layout is mirrored by the top-down flip, so its
/// tangents get `w` = −1.) Where the UVs give no direction (absent or degenerate) the tangent
/// is any unit vector perpendicular to the normal, with `w` = +1. Normals must be unit
/// length; triangles with out-of-range indices are ignored.
pub fn compute_tangents(mesh: &mut MeshData) {
    let count = mesh.vertices.len();
    let mut acc = vec![(Vec3::ZERO, Vec3::ZERO); count];
    for t in mesh.indices.chunks_exact(3) {
        if t.iter().any(|&i| i as usize >= count) {
            continue;
        }
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.vertices[i as usize]);
        if let Some((dpdu, dpdv)) = uv_directions(&a, &b, &c) {
            for &i in t {
                acc[i as usize].0 += dpdu;
                acc[i as usize].1 += dpdv;
            }
        }
    }
    for (v, (t, b)) in mesh.vertices.iter_mut().zip(acc) {
        let n = Vec3::from(v.normal);
        let t = t - n * n.dot(t);
        v.tangent = if t.length_squared() > 1e-20 && t.is_finite() {
            let t = t.normalize();
            let w = if n.cross(t).dot(b) < 0.0 { -1.0 } else { 1.0 };
            t.extend(w).into()
        } else {
            n.any_orthonormal_vector().extend(1.0).into()
        };
    }
}

/// Unit ∂p/∂u and ∂p/∂v of a triangle, scaled by its area; `None` for degenerate UVs.
fn uv_directions(a: &Vertex, b: &Vertex, c: &Vertex) -> Option<(Vec3, Vec3)> {
    let p = [a, b, c].map(|v| Vec3::from(v.position));
    let uv = [a, b, c].map(|v| Vec2::from(v.uv));
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.perp_dot(d2);
    if det.abs() < 1e-12 || !det.is_finite() {
        return None;
    }
    let dpdu = (e1 * d2.y - e2 * d1.y) / det;
    let dpdv = (e2 * d1.x - e1 * d2.x) / det;
    let area = e1.cross(e2).length() * 0.5;
    Some((dpdu.normalize_or_zero() * area, dpdv.normalize_or_zero() * area))
}

// ---------------------------------------------------------------------------------------
// Materials and textures

/// A map statement of an MTL material.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Slot {
    Albedo,
    Normal,
    Alpha,
    Emissive,
    /// `map_Pr` / `map_Pm` (MTL PBR extension): one channel (`-imfchan`, default red) of the
    /// file, merged into the material's roughness (green) / metallic (blue) map.
    Roughness(usize),
    Metallic(usize),
}

impl Slot {
    fn keyword(self) -> &'static str {
        match self {
            Slot::Albedo => "map_Kd",
            Slot::Normal => "normal map (norm/map_Bump/bump)",
            Slot::Alpha => "map_d",
            Slot::Emissive => "map_Ke",
            Slot::Roughness(_) => "map_Pr",
            Slot::Metallic(_) => "map_Pm",
        }
    }

    fn set(self, m: &mut Material, texture: usize) {
        let slot = match self {
            Slot::Albedo => &mut m.albedo_map,
            Slot::Normal => &mut m.normal_map,
            Slot::Alpha => &mut m.alpha_map,
            Slot::Emissive => &mut m.emissive_map,
            Slot::Roughness(_) | Slot::Metallic(_) => &mut m.metal_rough_map,
        };
        *slot = Some(texture);
    }
}

/// The channel an `-imfchan` option of a texture statement names (r g b m l z: 0..2, red
/// for the rest).
fn imfchan(spec: &str) -> usize {
    let words: Vec<&str> = spec.split_whitespace().collect();
    match words.iter().position(|w| *w == "-imfchan").and_then(|i| words.get(i + 1)) {
        Some(&"g") => 1,
        Some(&"b") => 2,
        _ => 0,
    }
}

/// A texture file a material asks for.
struct TexRequest {
    material: usize,
    material_name: String,
    slot: Slot,
    /// The MTL statement's argument, as written.
    raw: String,
    /// The resolved file.
    path: PathBuf,
    /// The MTL file that names it.
    mtl: PathBuf,
}

/// Materials in order of first use, converted from the MTL libraries.
struct Materials<'a> {
    /// `tobj`'s merged material list, with the file each came from.
    all: Vec<(&'a Path, &'a tobj::Material)>,
    by_id: HashMap<Option<usize>, usize>,
    list: Vec<Material>,
    names: Vec<String>,
    requests: Vec<TexRequest>,
}

impl<'a> Materials<'a> {
    fn new(libs: &'a [MtlFile]) -> Self {
        let all = libs.iter().flat_map(|l| l.materials.iter().map(|m| (l.path.as_path(), m))).collect();
        Materials { all, by_id: HashMap::new(), list: Vec::new(), names: Vec::new(), requests: Vec::new() }
    }

    /// Our index for `tobj`'s material id (`None` or unknown: the default material).
    fn index_of(&mut self, id: Option<usize>, warnings: &mut Vec<String>) -> usize {
        let id = id.filter(|&i| i < self.all.len());
        if let Some(&i) = self.by_id.get(&id) {
            return i;
        }
        let index = self.list.len();
        let (material, name) = match id {
            Some(i) => {
                let (mtl, m) = self.all[i];
                self.request_maps(index, mtl, m, warnings);
                (constants(m), m.name.clone())
            }
            None => (Material::default(), "default".to_string()),
        };
        self.list.push(material);
        self.names.push(name);
        self.by_id.insert(id, index);
        index
    }

    fn request_maps(&mut self, index: usize, mtl: &Path, m: &tobj::Material, warnings: &mut Vec<String>) {
        let normal = m.unknown_param.get("norm").or(m.normal_texture.as_ref());
        let param = |k: &str| m.unknown_param.get(k);
        let maps = [
            (Slot::Albedo, m.diffuse_texture.as_ref()),
            (Slot::Normal, normal),
            (Slot::Alpha, m.dissolve_texture.as_ref()),
            (Slot::Emissive, param("map_Ke")),
            (Slot::Roughness(param("map_Pr").map_or(0, |s| imfchan(s))), param("map_Pr")),
            (Slot::Metallic(param("map_Pm").map_or(0, |s| imfchan(s))), param("map_Pm")),
        ];
        if m.specular_texture.is_some() {
            warnings.push(format!(
                "material \"{}\" in {}: map_Ks has no place in the metallic-roughness model; it is left out",
                m.name,
                mtl.display()
            ));
        }
        let dir = mtl.parent().unwrap_or(Path::new(""));
        for (slot, raw) in maps {
            let Some(raw) = raw else { continue };
            let Some(file) = texture_file_name(raw) else {
                let k = slot.keyword();
                warnings.push(format!("material \"{}\" in {}: {k} \"{raw}\" names no file", m.name, mtl.display()));
                continue;
            };
            self.requests.push(TexRequest {
                material: index,
                material_name: m.name.clone(),
                slot,
                raw: raw.clone(),
                path: dir.join(file),
                mtl: mtl.to_path_buf(),
            });
        }
    }
}

/// The constants of an MTL material, in the metallic-roughness model. With any statement of
/// the MTL PBR extension (`Pr`, `Pm`, `map_Pr`, `map_Pm`) it is taken as written: Kd is the
/// base colour, `Pr` the roughness and `Pm` the metallic factor (1 where only a map is given),
/// Ks ignored. A classic (Blinn-Phong) material converts: Kd the base colour, a dielectric
/// (metallic 0), roughness (2 / (Ns + 2))^(1/4) (the GGX α whose lobe matches the Phong
/// exponent's, α² = 2 / (Ns + 2)), and Ks as dielectric specular: F0 = min(max(Ks), 0.04),
/// so Ks 0 is a purely diffuse surface and any visible Ks the usual 4%. `Ke` is the emissive
/// colour either way. Colours are linear; absent or non-finite values keep
/// [`Material::default`]'s; opacity is `d`, or `1 − Tr` where only `Tr` is given.
fn constants(m: &tobj::Material) -> Material {
    let d = Material::default();
    let colour = |c: Option<[f32; 3]>, fallback: Vec3| {
        c.map(Vec3::from).filter(|c| c.is_finite()).map_or(fallback, |c| c.max(Vec3::ZERO))
    };
    let number = |k: &str| {
        m.unknown_param.get(k).and_then(|t| t.split_whitespace().next()?.parse::<f32>().ok()).filter(|v| v.is_finite())
    };
    let words = |k: &str| {
        m.unknown_param.get(k).map(|t| t.split_whitespace().filter_map(|w| w.parse::<f32>().ok()).collect::<Vec<_>>())
    };
    let tr = number("Tr");
    let opacity = m.dissolve.or(tr.map(|t| 1.0 - t)).filter(|o| o.is_finite()).map_or(1.0, |o| o.clamp(0.0, 1.0));
    let emissive = match words("Ke").as_deref() {
        Some([v]) => Vec3::splat(*v),
        Some([r, g, b, ..]) => Vec3::new(*r, *g, *b),
        _ => Vec3::ZERO,
    };
    let emissive = if emissive.is_finite() { emissive.max(Vec3::ZERO) } else { Vec3::ZERO };
    let has = |k: &str| m.unknown_param.contains_key(k);
    let (metallic, roughness, specular) = if ["Pr", "Pm", "map_Pr", "map_Pm"].iter().any(|k| has(k)) {
        let factor = |k: &str, map: &str| number(k).unwrap_or(if has(map) { 1.0 } else { 0.0 });
        (factor("Pm", "map_Pm"), number("Pr").unwrap_or(if has("map_Pr") { 1.0 } else { d.roughness }), d.specular)
    } else {
        let ns = m.shininess.filter(|s| s.is_finite()).map_or(32.0, |s| s.max(0.0));
        let ks = colour(m.specular, Vec3::splat(0.04)).max_element();
        (0.0, (2.0 / (ns + 2.0)).powf(0.25), (ks / 0.04).min(1.0))
    };
    Material {
        albedo: colour(m.diffuse, d.albedo),
        metallic: metallic.clamp(0.0, 1.0),
        roughness: roughness.clamp(0.0, 1.0),
        specular,
        emissive,
        opacity,
        ..d
    }
}

/// MTL texture options and their (minimum, maximum) argument counts. `-colorspace` is
/// tinyobjloader's extension.
const TEXTURE_OPTIONS: &[(&str, usize, usize)] = &[
    ("-bm", 1, 1),
    ("-blendu", 1, 1),
    ("-blendv", 1, 1),
    ("-boost", 1, 1),
    ("-cc", 1, 1),
    ("-clamp", 1, 1),
    ("-colorspace", 1, 1),
    ("-imfchan", 1, 1),
    ("-mm", 2, 2),
    ("-o", 1, 3),
    ("-s", 1, 3),
    ("-t", 1, 3),
    ("-texres", 1, 1),
    ("-type", 1, 1),
];

/// The file name in a texture statement's argument (`-s 1 1 1 -o 0 0 0 my tex.png` →
/// `my tex.png`): options and their arguments are skipped wherever they stand, the name may
/// contain spaces, and `\` separators become `/`. `None` when nothing is left.
fn texture_file_name(spec: &str) -> Option<String> {
    let tokens = token_spans(spec);
    let word = |i: usize| &spec[tokens[i].0..tokens[i].1];
    let (mut name, mut i) = (None::<(usize, usize)>, 0);
    while i < tokens.len() {
        let Some(&(_, min, max)) = TEXTURE_OPTIONS.iter().find(|o| o.0 == word(i)) else {
            name = Some((name.map_or(tokens[i].0, |n| n.0), tokens[i].1));
            i += 1;
            continue;
        };
        let mut j = (i + 1 + min).min(tokens.len());
        // Optional numeric arguments, but keep one word for the name if none was seen yet.
        while j < (i + 1 + max).min(tokens.len())
            && word(j).parse::<f32>().is_ok()
            && (name.is_some() || j + 1 < tokens.len())
        {
            j += 1;
        }
        if name.is_none() && j >= tokens.len() && i + 1 < tokens.len() {
            j = tokens.len() - 1; // malformed options: the last word is the best guess
        }
        i = j;
    }
    name.map(|(a, b)| spec[a..b].replace('\\', "/"))
}

/// Byte ranges of the whitespace-separated words of `s`.
fn token_spans(s: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = None;
    for (i, c) in s.char_indices().chain(std::iter::once((s.len(), ' '))) {
        match (c.is_whitespace(), start) {
            (true, Some(a)) => {
                spans.push((a, i));
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    spans
}

/// Decodes every requested file once (in parallel), then gives each (file, use) its texture
/// and sets the material maps. Failures are warnings, or the error in strict mode.
fn load_textures(
    model: &mut Model,
    requests: &[TexRequest],
    strict: bool,
    warnings: &mut Vec<String>,
) -> Result<Vec<TextureData>, SceneError> {
    let keys: Vec<PathBuf> =
        requests.iter().map(|r| std::fs::canonicalize(&r.path).unwrap_or(r.path.clone())).collect();
    let mut files: Vec<&PathBuf> = Vec::new();
    for k in &keys {
        if !files.contains(&k) {
            files.push(k);
        }
    }
    let decoded: HashMap<&PathBuf, Result<TextureData, String>> =
        files.par_iter().map(|k| (*k, texture::decode(k, false))).collect();
    let mut textures = Vec::new();
    let mut variants: HashMap<(&PathBuf, bool, bool), usize> = HashMap::new();
    // Per material: the (texture, channel) of its roughness and metallic maps, merged below.
    let mut merges: Vec<(usize, [Option<(&TextureData, usize, &Path)>; 2])> = Vec::new();
    for (r, key) in requests.iter().zip(&keys) {
        match &decoded[key] {
            Ok(t) if matches!(r.slot, Slot::Roughness(_) | Slot::Metallic(_)) => {
                let i = merges.iter().position(|m| m.0 == r.material).unwrap_or_else(|| {
                    merges.push((r.material, [None, None]));
                    merges.len() - 1
                });
                match r.slot {
                    Slot::Roughness(c) => merges[i].1[0] = Some((t, c, &r.path)),
                    Slot::Metallic(c) => merges[i].1[1] = Some((t, c, &r.path)),
                    _ => {}
                }
            }
            Ok(t) => {
                let (srgb, alpha) = (matches!(r.slot, Slot::Albedo | Slot::Emissive), r.slot == Slot::Alpha);
                let index = *variants.entry((key, srgb, alpha)).or_insert_with(|| {
                    textures.push(variant(t, &r.path, srgb, alpha));
                    textures.len() - 1
                });
                r.slot.set(&mut model.materials[r.material], index);
            }
            Err(message) if strict => {
                return Err(SceneError::Texture {
                    path: r.path.clone(),
                    material: r.material_name.clone(),
                    referenced_by: r.mtl.clone(),
                    message: message.clone(),
                })
            }
            Err(message) => warnings.push(format!(
                "material \"{}\" in {}: {} \"{}\" ({}): {message}; the map is left out",
                r.material_name,
                r.mtl.display(),
                r.slot.keyword(),
                r.raw,
                r.path.display()
            )),
        }
    }
    for (material, [rough, metal]) in merges {
        textures.push(metal_rough(rough, metal));
        model.materials[material].metal_rough_map = Some(textures.len() - 1);
    }
    Ok(textures)
}

/// A roughness (green) and metallic (blue) map from one channel of each file (255 where a
/// map is absent: its factor applies as it is). The files may differ in size: the result has
/// the first one's, the other sampled at the nearest texel.
fn metal_rough(
    rough: Option<(&TextureData, usize, &Path)>,
    metal: Option<(&TextureData, usize, &Path)>,
) -> TextureData {
    let first = rough.or(metal).map(|r| r.0);
    let (width, height) = first.map_or((1, 1), |t| (t.width, t.height));
    let mut rgba = vec![255u8; (width * height * 4) as usize];
    let name = [rough, metal].iter().flatten().map(|r| r.2.display().to_string()).collect::<Vec<_>>().join(" + ");
    for (out, source) in [(1usize, rough), (2, metal)] {
        let Some((t, channel, _)) = source else { continue };
        for y in 0..height {
            for x in 0..width {
                let (sx, sy) = (x * t.width / width, y * t.height / height);
                let v = t.rgba[((sy * t.width + sx) * 4) as usize + channel];
                rgba[((y * width + x) * 4) as usize + out] = v;
            }
        }
    }
    for p in rgba.chunks_exact_mut(4) {
        p[0] = 0;
    }
    TextureData { name, width, height, rgba, srgb: false }
}

/// A decoded file as used by one slot. An alpha map without transparency (a grey-scale mask)
/// gets its red channel as alpha.
fn variant(t: &TextureData, path: &Path, srgb: bool, alpha: bool) -> TextureData {
    let mut t = TextureData { name: path.display().to_string(), srgb, ..t.clone() };
    if alpha && t.rgba.chunks_exact(4).all(|p| p[3] == 255) {
        for p in t.rgba.chunks_exact_mut(4) {
            p[3] = p[0];
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory for one test's files.
    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vkdefer-obj-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
        p
    }

    fn png(path: &Path, rgba: [u8; 4]) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        image::RgbaImage::from_pixel(4, 2, image::Rgba(rgba)).save(path).unwrap();
    }

    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";

    #[test]
    fn texture_options_are_stripped() {
        let name = |s: &str| texture_file_name(s);
        assert_eq!(name("tex.png").as_deref(), Some("tex.png"));
        assert_eq!(name("-bm 0.5 tex.png").as_deref(), Some("tex.png"));
        assert_eq!(name("-s 1 1 1 -o 0 0 0 tex.png").as_deref(), Some("tex.png"));
        assert_eq!(name("-o 0.1 diffuse.jpg").as_deref(), Some("diffuse.jpg"));
        assert_eq!(name("-s 0.1 0.2 specular.jpg").as_deref(), Some("specular.jpg"));
        assert_eq!(name("-clamp on x.png").as_deref(), Some("x.png"));
        assert_eq!(name("-mm 0.1 0.3 -texres 512 a b.png").as_deref(), Some("a b.png"));
        assert_eq!(name("-imfchan r bumpmap2.jpg -bm 1.5").as_deref(), Some("bumpmap2.jpg"));
        assert_eq!(name("-colorspace linear -bm 3 bumpmap.jpg").as_deref(), Some("bumpmap.jpg"));
        assert_eq!(name(".\\textures\\wood.jpg").as_deref(), Some("./textures/wood.jpg"));
        assert_eq!(name("-s 1 1 1 2").as_deref(), Some("2"), "a numeric file name is kept");
        assert_eq!(name("-bm tex.png").as_deref(), Some("tex.png"), "a missing option argument");
        assert_eq!(name("   "), None);
        assert_eq!(name("-bm"), None);
    }

    #[test]
    fn mtl_colours_with_one_value_are_expanded_and_bad_counts_rejected() {
        let out = prepare_mtl(b"newmtl a\nKd 0.5\nKs 1 2 3\n").unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "newmtl a\nKd 0.5 0.5 0.5\nKs 1 2 3\n");
        assert_eq!(prepare_mtl(b"newmtl a\n\nKa 1 2\n").unwrap_err().0, 3);
        assert_eq!(prepare_mtl(b"Ke\n").unwrap_err().0, 1);
        // Non-numeric forms are tobj's business (it reports them as parse errors).
        assert!(prepare_mtl(b"Kd spectral x.rfl\n").is_ok());
    }

    #[test]
    fn face_indices_are_checked_with_line_numbers() {
        let ok = format!("{QUAD}vn 0 0 1\nf 1/1/1 2/2/1 -2/-2/-1\nf -4 -3 4\n");
        assert!(check_face_indices(ok.as_bytes()).is_ok());
        let (line, m) = check_face_indices(format!("{QUAD}f 1 2 5\n").as_bytes()).unwrap_err();
        assert_eq!(line, 9);
        assert!(m.contains("index 5 is out of range (4 in the file)"), "{m}");
        let (line, m) = check_face_indices(b"v 0 0 0\nf -2 1 1\n").unwrap_err();
        assert_eq!(line, 2);
        assert!(m.contains("relative index -2"), "{m}");
        assert!(check_face_indices(b"v 0 0 0\nf 0 1 1\n").unwrap_err().1.contains("start at 1"));
        // Texture indices that reach before the first vt (tobj overflows on these).
        let (line, m) = check_face_indices(format!("{QUAD}f 1/-5 2/-5 3/-5\n").as_bytes()).unwrap_err();
        assert_eq!((line, m.contains("texture")), (9, true), "{m}");
        // Without any vt, texture indices are ignored, as tobj does.
        assert!(check_face_indices(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/7 2/7 3/7\n").is_ok());
    }

    #[test]
    fn inputs_that_make_tobj_panic_give_errors_or_warnings() {
        let d = dir("panics");
        write(&d, "a.mtl", "newmtl m\nKd 0.25\nKs\n");
        let p = write(&d, "a.obj", &format!("mtllib a.mtl\n{QUAD}usemtl m\nf 1/-9 2/1 3/1\n"));
        let e = load_obj(&p, &LoadOptions::default()).unwrap_err().to_string();
        assert!(e.contains("a.obj:11:"), "{e}");
        let p = write(&d, "b.obj", &format!("mtllib a.mtl\n{QUAD}usemtl m\nf 1/1 2/2 3/3\n"));
        let m = load_obj(&p, &LoadOptions::default()).unwrap();
        assert!(m.warnings.iter().any(|w| w.contains("a.mtl:3: Ks needs 1 or 3 numbers")), "{:?}", m.warnings);
        write(&d, "a.mtl", "newmtl m\nKd 0.25\n");
        let m = load_obj(&p, &LoadOptions::default()).unwrap();
        assert_eq!(m.materials[0].albedo, Vec3::splat(0.25));
        let e = load_obj(&p, &LoadOptions { strict: true });
        assert!(e.is_ok());
    }

    #[test]
    fn quad_with_material_texture_options_and_flipped_uvs() {
        let d = dir("quad");
        png(&d.join("tex/albedo.png"), [200, 100, 50, 255]);
        png(&d.join("tex/mask.png"), [90, 90, 90, 255]);
        write(
            &d,
            "mat/quad.mtl",
            "newmtl wood\nKd 0.5 0.4 0.3\nKs 0.2 0.2 0.2\nNs 0\nTr 0.25\n\
             map_Kd -s 1 1 1 -o 0 0 0 ..\\tex\\albedo.png\nmap_Ks -clamp on ../tex/albedo.png\n\
             map_bump -bm 0.5 ../tex/albedo.png\nmap_d ../tex/mask.png\n",
        );
        let p = write(&d, "quad.obj", &format!("mtllib mat/quad.mtl\n{QUAD}usemtl wood\nf 1/1 2/2 3/3 4/4\n"));
        let m = load_obj(&p, &LoadOptions { strict: true }).unwrap();
        assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
        assert!(m.warnings[0].contains("map_Ks has no place"), "{:?}", m.warnings);
        assert_eq!((m.meshes.len(), m.triangles, m.parts.as_slice()), (1, 2, &[(0, 0)][..]));
        let mat = m.materials[0];
        // Classic MTL: Ns 0 is the roughest surface (α² = 2 / (0 + 2)), Ks 0.2 a 4% dielectric.
        assert_eq!(
            (mat.albedo, mat.metallic, mat.roughness, mat.specular, mat.opacity),
            (Vec3::new(0.5, 0.4, 0.3), 0.0, 1.0, 1.0, 0.75)
        );
        // One file decoded once, but used as sRGB colour and as linear data: two textures.
        let [a, n, alpha] = [mat.albedo_map, mat.normal_map, mat.alpha_map].map(Option::unwrap);
        assert_eq!((a, n), (0, 1));
        assert!(m.textures[a].srgb && !m.textures[n].srgb);
        assert_eq!(mat.metal_rough_map, None);
        assert!(m.warnings.is_empty() || m.warnings.iter().all(|w| w.contains("map_Ks")), "{:?}", m.warnings);
        // A grey-scale mask moves into alpha.
        assert_eq!(&m.textures[alpha].rgba[..4], &[90, 90, 90, 90]);
        assert_eq!(m.material_names, ["wood"]);
        // v flipped: OBJ (0, 0) is the image's bottom-left, sampled at v = 1.
        let mesh = &m.meshes[0];
        let v0 = mesh.vertices.iter().find(|v| v.position == [0.0, 0.0, 0.0]).unwrap();
        assert_eq!(v0.uv, [0.0, 1.0]);
        assert!(mesh.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
        assert_eq!(m.bounds, (Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)));
    }

    #[test]
    fn missing_textures_warn_or_fail_in_strict_mode() {
        let d = dir("missing");
        write(&d, "m.mtl", "newmtl stone\nmap_Kd gone.png\n");
        let p = write(&d, "m.obj", &format!("mtllib m.mtl\n{QUAD}usemtl stone\nf 1/1 2/2 3/3\n"));
        let m = load_obj(&p, &LoadOptions::default()).unwrap();
        assert_eq!(m.materials[0].albedo_map, None);
        assert!(m.warnings.iter().any(|w| w.contains("\"stone\"") && w.contains("gone.png")), "{:?}", m.warnings);
        match load_obj(&p, &LoadOptions { strict: true }) {
            Err(SceneError::Texture { path, material, .. }) => {
                assert_eq!((path.file_name().unwrap(), material.as_str()), ("gone.png".as_ref(), "stone"));
            }
            other => panic!("expected a texture error, got {other:?}"),
        }
        // A missing MTL is a warning, or an error naming it in strict mode.
        let p = write(&d, "n.obj", &format!("mtllib nowhere.mtl\n{QUAD}usemtl stone\nf 1 2 3\n"));
        let m = load_obj(&p, &LoadOptions::default()).unwrap();
        assert!(m.warnings[0].contains("nowhere.mtl"), "{:?}", m.warnings);
        assert_eq!(m.material_names, ["default"]);
        let e = load_obj(&p, &LoadOptions { strict: true }).unwrap_err().to_string();
        assert!(e.contains("nowhere.mtl"), "{e}");
    }

    #[test]
    fn one_mesh_per_object_and_material_and_default_material_without_usemtl() {
        let d = dir("split");
        write(&d, "s.mtl", "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n");
        let obj = format!(
            "mtllib s.mtl\n{QUAD}o first\nf 1 2 3\nusemtl red\nf 1 3 4\nusemtl blue\nf 2 3 4\no second\nusemtl red\nf 1 2 4\n"
        );
        let m = load_obj(&write(&d, "s.obj", &obj), &LoadOptions::default()).unwrap();
        assert_eq!(m.meshes.len(), 4);
        assert_eq!(m.material_names, ["default", "red", "blue"]);
        assert_eq!(m.parts, [(0, 0), (1, 1), (2, 2), (3, 1)]);
        assert!(m.meshes.iter().all(|mesh| mesh.indices.len() == 3 && mesh.vertices.len() == 3));
        assert_eq!(m.materials[1].albedo, Vec3::X);
    }

    #[test]
    fn points_and_lines_are_skipped_and_no_triangles_is_an_error() {
        let d = dir("points");
        let obj = format!("{QUAD}o dots\np 1 2\nf 1\nf 2 3\nl 1 2 3\no tri\nf 1 2 3\n");
        let m = load_obj(&write(&d, "mixed.obj", &obj), &LoadOptions::default()).unwrap();
        assert_eq!((m.meshes.len(), m.triangles), (1, 1));
        assert!(m.warnings.iter().any(|w| w.contains("\"dots\"") && w.contains("points/lines")), "{:?}", m.warnings);
        assert!(m.warnings.iter().any(|w| w.contains("polyline")), "{:?}", m.warnings);
        for (name, text) in [("empty.obj", ""), ("only-points.obj", "v 0 0 0\nv 1 0 0\nf 1\nf 1 2\nl 1 2\n")] {
            let e = load_obj(&write(&d, name, text), &LoadOptions::default()).unwrap_err();
            assert!(matches!(e, SceneError::Obj { .. }) && e.to_string().contains(name), "{e}");
        }
        let e = load_obj(&d.join("absent.obj"), &LoadOptions::default()).unwrap_err();
        assert!(matches!(e, SceneError::Io { .. }) && e.to_string().contains("absent.obj"), "{e}");
    }

    #[test]
    fn parse_errors_name_the_line() {
        let d = dir("lines");
        let cases = [
            ("usemtl.obj", format!("{QUAD}usemtl \nf 1 2 3\n"), 9),
            ("face.obj", format!("{QUAD}f 1 2 x\n"), 9),
            ("position.obj", "v 0 0 0\nv 1 zero 0\n".to_string(), 2),
            ("utf16.obj", "\u{feff}v".encode_utf16().flat_map(|c| c.to_be_bytes()).map(|b| b as char).collect(), 1),
        ];
        for (name, text, line) in cases {
            let p = write(&d, name, "");
            let bytes: Vec<u8> =
                if name == "utf16.obj" { text.chars().map(|c| c as u8).collect() } else { text.into() };
            std::fs::write(&p, bytes).unwrap();
            match load_obj(&p, &LoadOptions::default()) {
                Err(SceneError::Obj { line: Some(l), path, .. }) => assert_eq!((l, path), (line, p)),
                other => panic!("{name}: expected an error on line {line}, got {other:?}"),
            }
        }
    }

    #[test]
    fn latin1_names_still_match_and_vertex_colours_are_ignored() {
        let d = dir("latin1");
        std::fs::write(d.join("l.mtl"), b"newmtl gr\xfcn\nKd 0 1 0\n").unwrap();
        let mut obj = b"mtllib l.mtl\nv 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nusemtl gr\xfcn\nf 1 2 3\n".to_vec();
        obj.extend_from_slice(b"\n");
        std::fs::write(d.join("l.obj"), obj).unwrap();
        let m = load_obj(&d.join("l.obj"), &LoadOptions::default()).unwrap();
        assert_eq!(m.material_names, ["gr\u{fc}n"]);
        assert_eq!(m.materials[0].albedo, Vec3::Y);
        assert!(m.warnings.iter().any(|w| w.contains("Latin-1")));
    }

    #[test]
    fn one_value_texture_coordinates_default_v_to_0() {
        let d = dir("vt");
        let p = write(&d, "vt.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5\nvt 1 1\nf 1/1 2/2 3/2\n");
        let m = load_obj(&p, &LoadOptions::default()).unwrap();
        let v0 = m.meshes[0].vertices.iter().find(|v| v.position == [0.0; 3]).unwrap();
        assert_eq!(v0.uv, [0.5, 1.0]);
    }

    fn quad_mesh(uvs: [[f32; 2]; 4]) -> MeshData {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let vertices =
            (0..4).map(|i| Vertex { position: p[i], normal: [0.0, 0.0, 1.0], uv: uvs[i], tangent: [0.0; 4] }).collect();
        MeshData { name: "quad".into(), vertices, indices: vec![0, 1, 2, 0, 2, 3] }
    }

    fn uv_area(m: &MeshData) -> f32 {
        let uv = |i: u32| Vec2::from(m.vertices[i as usize].uv);
        (uv(1) - uv(0)).perp_dot(uv(2) - uv(0))
    }

    #[test]
    fn tangent_handedness_follows_the_uv_winding() {
        let layouts = [
            [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], // counter-clockwise in UV
            [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [1.0, 1.0]], // mirrored in u
            [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]], // mirrored in v (an OBJ quad after the flip)
            [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]], // u and v swapped: mirrored
        ];
        for uvs in layouts {
            let mut m = quad_mesh(uvs);
            compute_tangents(&mut m);
            let area = uv_area(&m);
            for v in &m.vertices {
                let (t, n) = (Vec3::from_slice(&v.tangent[..3]), Vec3::from(v.normal));
                assert!((t.length() - 1.0).abs() < 1e-5 && t.dot(n).abs() < 1e-5);
                assert_eq!(v.tangent[3], area.signum(), "uvs {uvs:?}");
                // The tangent points along +u: from a vertex with smaller u towards larger u.
                let (a, b) = (&m.vertices[0], &m.vertices[1]);
                let du = b.uv[0] - a.uv[0];
                if du != 0.0 {
                    let dp = Vec3::from(b.position) - Vec3::from(a.position);
                    assert!(dp.dot(t) * du > 0.0);
                }
            }
        }
    }

    #[test]
    fn tangents_without_uvs_are_perpendicular_to_the_normal() {
        let mut m = quad_mesh([[0.0; 2]; 4]);
        for v in &mut m.vertices {
            v.normal = Vec3::new(1.0, 2.0, 3.0).normalize().into();
        }
        m.indices.extend_from_slice(&[0, 1, 99]); // out of range: ignored, no panic
        compute_tangents(&mut m);
        for v in &m.vertices {
            let t = Vec3::from_slice(&v.tangent[..3]);
            assert!((t.length() - 1.0).abs() < 1e-5 && t.dot(Vec3::from(v.normal)).abs() < 1e-5 && v.tangent[3] == 1.0);
        }
    }

    #[test]
    fn appended_models_shift_texture_indices() {
        let d = dir("append");
        png(&d.join("a.png"), [1, 2, 3, 255]);
        write(&d, "a.mtl", "newmtl a\nmap_Kd a.png\n");
        let p = write(&d, "a.obj", &format!("mtllib a.mtl\n{QUAD}usemtl a\nf 1/1 2/2 3/3\n"));
        let mut scene = Scene::default();
        scene.textures.push(texture::white());
        scene.meshes.push(MeshData::cube());
        let draws = load_obj(&p, &LoadOptions::default()).unwrap().append_to(&mut scene);
        assert_eq!(draws.len(), 1);
        assert_eq!((draws[0].0, draws[0].1.albedo_map), (1, Some(1)));
        assert_eq!((scene.meshes.len(), scene.textures.len()), (2, 2));
    }
}
