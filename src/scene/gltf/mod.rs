//! glTF 2.0 (`.gltf` with its buffers and images, `.glb`, `data:` URIs) into the same
//! [`Model`] the OBJ loader fills: meshes, materials, decoded textures, one placement per
//! node that draws a primitive, and the file's lights and camera. Nothing below `scene`
//! knows the format.
//!
//! Parsing and validation are the `gltf` crate's (its errors carry the JSON path of what is
//! wrong, and the path is kept in ours). What this module adds:
//! * buffers and images resolved by itself ([`source`]): GLB chunk, base64 `data:` URIs and
//!   files beside the model only; short buffers, byte ranges, element types and counts
//!   checked before any reader runs ([`accessor`]), so a malformed file is an error naming
//!   the object, never a panic;
//! * the default scene's node tree walked parent-first (cycles are errors), a mesh used by
//!   several nodes drawn per node from one set of buffers, and a negative-determinant node
//!   drawn from a mirrored copy whose winding is reversed (so back-face culling stays right);
//! * strips and fans turned into lists, points and lines skipped with a warning, flat
//!   normals where NORMAL is absent, MikkTSpace tangents ([`super::tangents`]) where a
//!   normal map is used without TANGENT, glTF tangents turned to this renderer's handedness;
//! * materials mapped onto the renderer's material ([`material`]), KHR_texture_transform
//!   baked into the texture coordinates, doubleSided as a second, reversed copy of the
//!   triangles with flipped normals;
//! * KHR_lights_punctual lights as the renderer's own point, spot and directional lights;
//!   the first perspective camera as the default view.
//!
//! Images are decoded in parallel, each after its header's dimensions were checked against
//! [`MAX_IMAGE_DIMENSION`] and [`MAX_IMAGE_BYTES`].

mod accessor;
mod material;
mod source;

use super::error::SceneError;
use super::obj::{LoadOptions, Model};
use super::{tangents, Camera, Light, LightKind, MeshData, Vertex};
use glam::{Affine2, Mat3, Mat4, Quat, Vec2, Vec3};
use std::collections::HashMap;
use std::path::Path;

pub use material::{MAX_IMAGE_BYTES, MAX_IMAGE_DIMENSION};

/// Extensions the loader implements (a file may require them).
pub const SUPPORTED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_materials_unlit", "KHR_texture_transform", "KHR_materials_emissive_strength"];

/// Node trees deeper than this are refused (a real scene is a few levels deep; this bounds
/// the walk of a hostile file).
const MAX_DEPTH: usize = 256;

/// What went wrong, and where in the JSON.
#[derive(Debug)]
pub(super) struct Fail {
    json_path: String,
    message: String,
}

impl Fail {
    pub(super) fn at(json_path: impl Into<String>, message: impl Into<String>) -> Fail {
        Fail { json_path: json_path.into(), message: message.into() }
    }
}

/// Whether `path` names a glTF file (by extension: `.gltf` or `.glb`, any case).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// Loads a `.gltf` or `.glb` file with everything it refers to. Errors name the file and the
/// JSON path of the object; a file without a single triangle is an error too. With
/// `opts.strict` an image that cannot be read is an error, otherwise a warning (the map is
/// left out).
pub fn load_gltf(path: &Path, opts: &LoadOptions) -> Result<Model, SceneError> {
    let bytes = std::fs::read(path).map_err(|error| SceneError::Io { path: path.into(), error })?;
    let fail = |f: Fail| SceneError::Gltf { path: path.into(), json_path: f.json_path, message: f.message };
    let ::gltf::Gltf { document, blob } = parse(&bytes).map_err(fail)?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut warnings = Vec::new();
    for ext in document.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            warnings.push(format!("extension {ext} is not supported: what it adds is left out"));
        }
    }
    let buffers = source::buffers(&document, blob, dir).map_err(fail)?;
    let nodes = walk(&document).map_err(fail)?;
    let mut importer = Importer {
        doc: &document,
        buffers: &buffers,
        warnings,
        model: Model::default(),
        meshes: HashMap::new(),
        materials: material::Materials::new(&document, dir, opts.strict),
    };
    for n in &nodes {
        importer.place(n).map_err(fail)?;
    }
    let Importer { mut model, materials, mut warnings, .. } = importer;
    let (textures, materials, texture_warnings) = materials.finish(&buffers).map_err(fail)?;
    warnings.extend(texture_warnings);
    model.textures = textures;
    model.material_names = materials.iter().map(|(name, _)| name.clone()).collect();
    model.materials = materials.into_iter().map(|(_, m)| m).collect();
    model.camera = nodes.iter().find_map(|n| n.camera);
    model.lights = nodes.iter().filter_map(|n| n.light).collect();
    if document.animations().next().is_some() {
        warnings.push("animations are not played: the scene is shown in its rest pose".into());
    }
    if document.skins().next().is_some() {
        warnings.push("skins are not applied: skinned meshes are shown in their bind pose".into());
    }
    model.warnings = warnings;
    if model.parts.is_empty() {
        return Err(fail(Fail::at("scenes", "no triangles: the default scene draws no triangle primitive")));
    }
    model.bounds = bounds(&model);
    Ok(model)
}

/// Parses and validates the JSON (or GLB). The `gltf` crate's validation indexes the
/// accessor array with each primitive's POSITION before checking the index, so that one
/// reference is checked here first.
fn parse(bytes: &[u8]) -> Result<::gltf::Gltf, Fail> {
    let ::gltf::Gltf { document, blob } = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(parse_error)?;
    let root = document.into_json();
    for (i, mesh) in root.meshes.iter().enumerate() {
        for (j, p) in mesh.primitives.iter().enumerate() {
            let position = ::gltf::json::validation::Checked::Valid(::gltf::Semantic::Positions);
            if p.attributes.get(&position).is_some_and(|a| a.value() >= root.accessors.len()) {
                let path = format!("meshes[{i}].primitives[{j}].attributes.POSITION");
                return Err(Fail::at(path, format!("{}", ::gltf::json::validation::Error::IndexOutOfBounds)));
            }
        }
    }
    let document = ::gltf::Document::from_json(root).map_err(parse_error)?;
    Ok(::gltf::Gltf { document, blob })
}

/// The `gltf` crate's error as a JSON path and a message.
fn parse_error(e: ::gltf::Error) -> Fail {
    match e {
        ::gltf::Error::Validation(errors) => {
            let (path, error) = &errors[0];
            let more = match errors.len() {
                1 => String::new(),
                n => format!(" (and {} more problem{})", n - 1, if n == 2 { "" } else { "s" }),
            };
            Fail::at(path.to_string(), format!("{error}{more}"))
        }
        ::gltf::Error::Deserialize(e) => Fail::at("", format!("not valid glTF JSON: {e}")),
        ::gltf::Error::Binary(e) => Fail::at("", format!("not a valid GLB file: {e}")),
        ::gltf::Error::Io(e) => Fail::at("", e.to_string()),
    }
}

/// One node of the default scene, with its world transform and what it holds.
struct Node {
    world: Mat4,
    mesh: Option<usize>,
    camera: Option<Camera>,
    light: Option<Light>,
}

/// The default scene (or the first) walked parent-first. A node reached again below itself
/// is a cycle, an error naming the child reference that closes it.
fn walk(doc: &::gltf::Document) -> Result<Vec<Node>, Fail> {
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let roots: Vec<(String, ::gltf::Node)> = match &scene {
        Some(s) => s.nodes().enumerate().map(|(i, n)| (format!("scenes[{}].nodes[{i}]", s.index()), n)).collect(),
        None => {
            // No scene at all: every node that is nobody's child is a root.
            let children: std::collections::HashSet<usize> =
                doc.nodes().flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>()).collect();
            doc.nodes()
                .filter(|n| !children.contains(&n.index()))
                .map(|n| (format!("nodes[{}]", n.index()), n))
                .collect()
        }
    };
    let mut out = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    for (path, root) in roots {
        visit(root, Mat4::IDENTITY, &path, &mut stack, &mut out)?;
    }
    Ok(out)
}

fn visit(
    node: ::gltf::Node,
    parent: Mat4,
    path: &str,
    stack: &mut Vec<usize>,
    out: &mut Vec<Node>,
) -> Result<(), Fail> {
    if stack.contains(&node.index()) {
        return Err(Fail::at(path, format!("nodes[{}] is its own ancestor: the node graph has a cycle", node.index())));
    }
    if stack.len() >= MAX_DEPTH {
        return Err(Fail::at(path, format!("the node tree is deeper than {MAX_DEPTH} levels")));
    }
    let local = match node.transform() {
        ::gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        ::gltf::scene::Transform::Decomposed { translation, rotation, scale } => Mat4::from_scale_rotation_translation(
            scale.into(),
            Quat::from_array(rotation).normalize(),
            translation.into(),
        ),
    };
    if !local.is_finite() {
        return Err(Fail::at(format!("nodes[{}]", node.index()), "the transform holds NaN or infinite values"));
    }
    let world = parent * local;
    let camera = node.camera().and_then(|c| camera(&c, world));
    let light = node.light().map(|l| light(&l, world));
    out.push(Node { world, mesh: node.mesh().map(|m| m.index()), camera, light });
    stack.push(node.index());
    for (i, child) in node.children().enumerate() {
        visit(child, world, &format!("nodes[{}].children[{i}]", node.index()), stack, out)?;
    }
    stack.pop();
    Ok(())
}

/// A perspective camera at the node: it looks down the node's −Z with +Y up.
fn camera(c: &::gltf::Camera, world: Mat4) -> Option<Camera> {
    let ::gltf::camera::Projection::Perspective(p) = c.projection() else {
        return None;
    };
    let position = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    let fov = p.yfov().to_degrees();
    if forward == Vec3::ZERO || !fov.is_finite() || fov <= 0.0 || fov >= 180.0 {
        return None;
    }
    Some(Camera { position, target: position + forward, up, fov_y_deg: fov, near: p.znear().max(1e-6) })
}

/// A KHR_lights_punctual light as one of the renderer's: inverse-square falloff (candela for
/// point and spot, lux for directional), `range` as the light's radius where given.
fn light(l: &::gltf::khr_lights_punctual::Light, world: Mat4) -> Light {
    use ::gltf::khr_lights_punctual::Kind;
    let position = world.transform_point3(Vec3::ZERO);
    let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or(Vec3::NEG_Z);
    let color = Vec3::from(l.color());
    let intensity = l.intensity();
    // Inverse square: 1 / d², with a tiny constant so the light's own position stays finite.
    let attenuation = super::Attenuation { constant: 1e-4, linear: 0.0, quadratic: 1.0 };
    let radius = l.range();
    let kind = match l.kind() {
        Kind::Directional => LightKind::Directional { direction },
        Kind::Point => LightKind::Point { position, attenuation, radius },
        Kind::Spot { inner_cone_angle, outer_cone_angle } => LightKind::Spot {
            position,
            direction,
            attenuation,
            radius,
            inner_deg: inner_cone_angle.to_degrees(),
            outer_deg: outer_cone_angle.to_degrees(),
            exponent: None,
        },
    };
    Light { kind, color, intensity, shadows: true }
}

/// World bounds (min, max) of every placed part.
fn bounds(model: &Model) -> (Vec3, Vec3) {
    let mut b = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for (&(mesh, _), t) in model.parts.iter().zip(&model.transforms) {
        for v in &model.meshes[mesh].vertices {
            let p = t.transform_point3(Vec3::from(v.position));
            b = (b.0.min(p), b.1.max(p));
        }
    }
    b
}

/// Which copy of a primitive's triangles a node draws.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct MeshKey {
    mesh: usize,
    primitive: usize,
    /// Drawn by a node with a negative determinant: winding reversed.
    mirrored: bool,
}

struct Importer<'a> {
    doc: &'a ::gltf::Document,
    buffers: &'a [Vec<u8>],
    warnings: Vec<String>,
    model: Model,
    /// Model mesh index (None: the primitive draws nothing) and material per primitive copy.
    meshes: HashMap<MeshKey, Option<(usize, usize)>>,
    materials: material::Materials,
}

impl Importer<'_> {
    /// Adds one part per primitive of the node's mesh.
    fn place(&mut self, node: &Node) -> Result<(), Fail> {
        let Some(mesh) = node.mesh.and_then(|m| self.doc.meshes().nth(m)) else {
            return Ok(());
        };
        let mirrored = Mat3::from_mat4(node.world).determinant() < 0.0;
        for primitive in mesh.primitives() {
            let key = MeshKey { mesh: mesh.index(), primitive: primitive.index(), mirrored };
            let part = match self.meshes.get(&key) {
                Some(&part) => part,
                None => {
                    let part = self.primitive(&mesh, &primitive, mirrored)?;
                    self.meshes.insert(key, part);
                    part
                }
            };
            if let Some((mesh_index, material)) = part {
                let triangles = self.model.meshes[mesh_index].indices.len() / 3;
                let drawn = if self.materials.double_sided(material) { triangles / 2 } else { triangles };
                self.model.triangles += drawn;
                self.model.parts.push((mesh_index, material));
                self.model.transforms.push(node.world);
            }
        }
        Ok(())
    }

    /// Builds the mesh of one primitive (None when it draws no triangles).
    fn primitive(
        &mut self,
        mesh: &::gltf::Mesh,
        primitive: &::gltf::Primitive,
        mirrored: bool,
    ) -> Result<Option<(usize, usize)>, Fail> {
        use ::gltf::mesh::Mode;
        let path = format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
        let mesh_name = mesh.name().map_or_else(|| format!("meshes[{}]", mesh.index()), str::to_string);
        let mode = primitive.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            self.warnings.push(format!("{path} (mesh \"{mesh_name}\"): {mode:?} are not surfaces: skipped"));
            return Ok(None);
        }
        let material = self.materials.add(primitive.material())?;
        let Some(material) = material else {
            return Ok(None); // cut out completely (MASK with alpha below the cutoff)
        };
        let uv = self.materials.uv(material);
        let buffers = self.buffers;
        let get = |b: ::gltf::Buffer| buffers.get(b.index()).map(Vec::as_slice);
        let reader = primitive.reader(get);
        let attr = |name: &str| format!("{path}.attributes.{name}");

        let position = primitive
            .get(&::gltf::Semantic::Positions)
            .ok_or_else(|| Fail::at(format!("{path}.attributes"), "no POSITION attribute"))?;
        accessor::check(&attr("POSITION"), &position, &accessor::POSITION, buffers)?;
        let positions: Vec<[f32; 3]> = reader.read_positions().map(Iterator::collect).unwrap_or_default();
        let count = positions.len();
        if count != position.count() {
            return Err(Fail::at(attr("POSITION"), "could not be read"));
        }
        finite(&attr("POSITION"), positions.iter().flatten())?;

        let normals = match primitive.get(&::gltf::Semantic::Normals) {
            Some(a) => {
                accessor::check(&attr("NORMAL"), &a, &accessor::NORMAL, buffers)?;
                let n: Vec<[f32; 3]> = reader.read_normals().map(Iterator::collect).unwrap_or_default();
                same_count(&attr("NORMAL"), n.len(), count)?;
                finite(&attr("NORMAL"), n.iter().flatten())?;
                Some(n)
            }
            None => None,
        };
        let uvs = match primitive.get(&::gltf::Semantic::TexCoords(uv.set)) {
            Some(a) => {
                let name = format!("TEXCOORD_{}", uv.set);
                accessor::check(&attr(&name), &a, &accessor::TEXCOORD, buffers)?;
                let t: Vec<[f32; 2]> =
                    reader.read_tex_coords(uv.set).map(|t| t.into_f32().collect()).unwrap_or_default();
                same_count(&attr(&name), t.len(), count)?;
                finite(&attr(&name), t.iter().flatten())?;
                t
            }
            None => vec![[0.0; 2]; count],
        };
        let tangents = match primitive.get(&::gltf::Semantic::Tangents) {
            Some(a) if normals.is_some() => {
                accessor::check(&attr("TANGENT"), &a, &accessor::TANGENT, buffers)?;
                let t: Vec<[f32; 4]> = reader.read_tangents().map(Iterator::collect).unwrap_or_default();
                same_count(&attr("TANGENT"), t.len(), count)?;
                finite(&attr("TANGENT"), t.iter().flatten())?;
                Some(t)
            }
            _ => None,
        };
        if let Some(a) = primitive.get(&::gltf::Semantic::Colors(0)) {
            accessor::check(&attr("COLOR_0"), &a, &accessor::COLOR, buffers)?;
            self.warnings.push(format!("{path}: COLOR_0 is not applied yet (vertex colours are ignored)"));
        }
        let indices: Vec<u32> = match primitive.indices() {
            Some(a) => {
                accessor::check(&format!("{path}.indices"), &a, &accessor::INDICES, buffers)?;
                let i: Vec<u32> = reader.read_indices().map(|i| i.into_u32().collect()).unwrap_or_default();
                same_count(&format!("{path}.indices"), i.len(), a.count())?;
                if let Some((at, &bad)) = i.iter().enumerate().find(|(_, &v)| v as usize >= count) {
                    return Err(Fail::at(
                        format!("{path}.indices"),
                        format!("index {bad} (element {at}) is past the {count} vertices of POSITION"),
                    ));
                }
                i
            }
            None => (0..count as u32).collect(),
        };
        let indices = triangle_list(mode, &indices);
        if indices.is_empty() {
            self.warnings.push(format!("{path} (mesh \"{mesh_name}\"): no triangles: skipped"));
            return Ok(None);
        }

        let vertices: Vec<Vertex> = (0..count)
            .map(|i| {
                let uv = uv.transform.transform_point2(Vec2::from(uvs[i]));
                Vertex {
                    position: positions[i],
                    normal: normals.as_ref().map_or([0.0, 1.0, 0.0], |n| n[i]),
                    uv: uv.into(),
                    // glTF's bitangent cross(n, t)·w points up the image; ours down (+v).
                    tangent: tangents.as_ref().map_or([1.0, 0.0, 0.0, 1.0], |t| [t[i][0], t[i][1], t[i][2], -t[i][3]]),
                }
            })
            .collect();
        let mut data = MeshData { name: format!("{mesh_name}/{}", primitive.index()), vertices, indices };
        if normals.is_none() {
            flat_normals(&mut data);
        }
        if tangents.is_none() && self.materials.has_normal_map(material) && !tangents::generate(&mut data) {
            self.warnings.push(format!("{path}: no tangents could be generated: the normal map is flat here"));
        }
        if tangents.is_none() && !self.materials.has_normal_map(material) {
            for v in &mut data.vertices {
                v.tangent = Vec3::from(v.normal).any_orthonormal_vector().extend(1.0).into();
            }
        }
        if self.materials.double_sided(material) {
            add_back_faces(&mut data);
        }
        if mirrored {
            mirror(&mut data);
        }
        self.model.meshes.push(data);
        Ok(Some((self.model.meshes.len() - 1, material)))
    }
}

fn same_count(path: &str, got: usize, want: usize) -> Result<(), Fail> {
    if got != want {
        return Err(Fail::at(path, format!("holds {got} elements where {want} were expected")));
    }
    Ok(())
}

fn finite<'a>(path: &str, values: impl Iterator<Item = &'a f32>) -> Result<(), Fail> {
    for (i, v) in values.enumerate() {
        if !v.is_finite() {
            return Err(Fail::at(path, format!("component {i} is {v}: NaN and infinite values are not allowed")));
        }
    }
    Ok(())
}

/// Strips and fans as lists (glTF 2.0 §3.7.2.2: strip triangle i is (i, i+1+i%2, i+2−i%2),
/// fan triangle i is (i+1, i+2, 0)).
fn triangle_list(mode: ::gltf::mesh::Mode, idx: &[u32]) -> Vec<u32> {
    use ::gltf::mesh::Mode;
    match mode {
        Mode::TriangleStrip => {
            (0..idx.len().saturating_sub(2)).flat_map(|i| [idx[i], idx[i + 1 + i % 2], idx[i + 2 - i % 2]]).collect()
        }
        Mode::TriangleFan => (1..idx.len().saturating_sub(1)).flat_map(|i| [idx[i], idx[i + 1], idx[0]]).collect(),
        _ => idx[..idx.len() / 3 * 3].to_vec(),
    }
}

/// One vertex per corner, each with its triangle's normal (glTF: flat normals when NORMAL is
/// absent).
fn flat_normals(m: &mut MeshData) {
    let mut corners = Vec::with_capacity(m.indices.len());
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize]);
        let [pa, pb, pc] = [a, b, c].map(|v| Vec3::from(v.position));
        let n = (pb - pa).cross(pc - pa).normalize_or(Vec3::Y);
        for mut v in [a, b, c] {
            v.normal = n.into();
            corners.push(v);
        }
    }
    let (vertices, indices) = tangents::weld(&corners);
    m.vertices = vertices;
    m.indices = indices;
}

/// doubleSided: every triangle again, wound the other way, with the normal flipped (and the
/// handedness, so the bitangent stays along +v): the back side is lit as its own surface.
fn add_back_faces(m: &mut MeshData) {
    let base = m.vertices.len() as u32;
    let back: Vec<Vertex> = m
        .vertices
        .iter()
        .map(|v| {
            let n = -Vec3::from(v.normal);
            Vertex { normal: n.into(), tangent: [v.tangent[0], v.tangent[1], v.tangent[2], -v.tangent[3]], ..*v }
        })
        .collect();
    m.vertices.extend(back);
    let reversed: Vec<u32> = m.indices.chunks_exact(3).flat_map(|t| [t[0] + base, t[2] + base, t[1] + base]).collect();
    m.indices.extend(reversed);
}

/// For a node whose transform mirrors: reversed winding, so the front faces stay front faces
/// after the transform, and the handedness flipped (a mirror reverses cross(n, t)).
fn mirror(m: &mut MeshData) {
    for t in m.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    for v in &mut m.vertices {
        v.tangent[3] = -v.tangent[3];
    }
}

/// KHR_texture_transform's matrix: translation · rotation · scale (the extension's
/// definition, rotation counter-clockwise in UV space).
pub(super) fn uv_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Affine2 {
    let (s, c) = rotation.sin_cos();
    let rotate = glam::Mat2::from_cols(Vec2::new(c, -s), Vec2::new(s, c));
    Affine2::from_mat2_translation(rotate * glam::Mat2::from_diagonal(scale.into()), offset.into())
}
