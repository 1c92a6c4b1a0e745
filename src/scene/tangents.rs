//! MikkTSpace tangents (the `mikktspace` crate) for meshes that have normals and texture
//! coordinates but no tangents: what the bakers of the usual normal maps assume.
//!
//! The result follows the vertex convention of [`super::mesh::Vertex`]: the tangent points
//! along +u and `cross(normal, tangent) · w` along +v of the top-down UVs.

use super::{MeshData, Vertex};
use std::collections::HashMap;

/// A mesh unwelded into one vertex per triangle corner, as MikkTSpace wants to write them.
struct Corners {
    corners: Vec<Vertex>,
}

impl mikktspace::Geometry for Corners {
    fn num_faces(&self) -> usize {
        self.corners.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.corners[face * 3 + vert].position
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.corners[face * 3 + vert].normal
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.corners[face * 3 + vert].uv
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.corners[face * 3 + vert].tangent = tangent;
    }
}

/// Replaces every tangent of `mesh` by MikkTSpace's. Corners that end up with equal vertices
/// are welded again, so a smooth mesh stays indexed; a vertex whose corners get different
/// tangents (a UV seam or mirror line) is split. Returns false (and leaves `mesh` as it was)
/// when MikkTSpace fails, which it does only for meshes without a single usable triangle.
pub fn generate(mesh: &mut MeshData) -> bool {
    let corners: Vec<Vertex> = mesh.indices.iter().filter_map(|&i| mesh.vertices.get(i as usize).copied()).collect();
    if corners.len() != mesh.indices.len() || corners.is_empty() {
        return false;
    }
    let mut geometry = Corners { corners };
    if !mikktspace::generate_tangents(&mut geometry) {
        return false;
    }
    for v in &mut geometry.corners {
        if !v.tangent.iter().all(|c| c.is_finite()) || v.tangent[..3].iter().all(|&c| c == 0.0) {
            let n = glam::Vec3::from(v.normal);
            v.tangent = n.any_orthonormal_vector().extend(1.0).into();
        }
        v.tangent[3] = if v.tangent[3] < 0.0 { -1.0 } else { 1.0 };
    }
    let (vertices, indices) = weld(&geometry.corners);
    mesh.vertices = vertices;
    mesh.indices = indices;
    true
}

/// One vertex per distinct bit pattern, in first-use order, and the index of each corner.
pub fn weld(corners: &[Vertex]) -> (Vec<Vertex>, Vec<u32>) {
    let mut seen: HashMap<[u32; 12], u32> = HashMap::with_capacity(corners.len());
    let mut vertices = Vec::with_capacity(corners.len() / 2);
    let indices = corners
        .iter()
        .map(|v| {
            let key: [u32; 12] = bytemuck::cast(*v);
            *seen.entry(key).or_insert_with(|| {
                vertices.push(*v);
                vertices.len() as u32 - 1
            })
        })
        .collect();
    (vertices, indices)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_plane_gets_tangents_along_u_and_bitangents_along_v() {
        // The XZ plane facing +Y: u runs along +X, v along -Z (MeshData::plane).
        let mut m = MeshData::plane(2.0, 1.0);
        for v in &mut m.vertices {
            v.tangent = [0.0; 4];
        }
        assert!(generate(&mut m));
        assert_eq!(m.vertices.len(), 4, "a flat quad welds back to four vertices");
        for v in &m.vertices {
            let (n, t) = (Vec3::from(v.normal), Vec3::from_slice(&v.tangent[..3]));
            assert!((t - Vec3::X).length() < 1e-4, "tangent {t}");
            let b = n.cross(t) * v.tangent[3];
            assert!((b - Vec3::NEG_Z).length() < 1e-4, "bitangent {b}");
        }
    }

    #[test]
    fn mirrored_uvs_split_the_seam_with_opposite_handedness() {
        // Two triangles sharing an edge; the right one's u runs the other way (a mirror line).
        let vert = |p: [f32; 3], uv: [f32; 2]| Vertex { position: p, normal: [0.0, 0.0, 1.0], uv, tangent: [0.0; 4] };
        let mut m = MeshData {
            name: "mirror".into(),
            vertices: vec![
                vert([0.0, 0.0, 0.0], [1.0, 1.0]),
                vert([0.0, 1.0, 0.0], [1.0, 0.0]),
                vert([-1.0, 0.0, 0.0], [0.0, 1.0]),
                vert([1.0, 0.0, 0.0], [0.0, 1.0]),
            ],
            indices: vec![0, 1, 2, 0, 3, 1],
        };
        assert!(generate(&mut m));
        let w: Vec<f32> = m.indices.iter().map(|&i| m.vertices[i as usize].tangent[3]).collect();
        assert!(w[..3].iter().all(|&s| s == w[0]) && w[3..].iter().all(|&s| s == w[3]), "{w:?}");
        assert_ne!(w[0], w[3], "the two halves have opposite handedness");
        assert_eq!(m.vertices.len(), 6, "the shared edge is split");
    }
}
