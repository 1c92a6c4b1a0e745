//! Triangle meshes and the generators for the built-in shapes and light volumes.

use glam::{Vec2, Vec3, Vec4};

/// The vertex of every lit mesh: position, normal, uv, tangent (w: handedness).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    pub tangent: [f32; 4],
}

/// An indexed triangle list (counter-clockwise front faces).
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub name: String,
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

fn v(p: Vec3, n: Vec3, uv: Vec2, t: Vec4) -> Vertex {
    Vertex { position: p.into(), normal: n.into(), uv: uv.into(), tangent: t.into() }
}

impl MeshData {
    /// A square in the XZ plane, facing +Y, side `size`, uv repeated `tiles` times.
    pub fn plane(size: f32, tiles: f32) -> MeshData {
        let h = size * 0.5;
        let n = Vec3::Y;
        let t = Vec4::new(1.0, 0.0, 0.0, 1.0);
        let vertices = vec![
            v(Vec3::new(-h, 0.0, h), n, Vec2::new(0.0, 0.0), t),
            v(Vec3::new(h, 0.0, h), n, Vec2::new(tiles, 0.0), t),
            v(Vec3::new(h, 0.0, -h), n, Vec2::new(tiles, tiles), t),
            v(Vec3::new(-h, 0.0, -h), n, Vec2::new(0.0, tiles), t),
        ];
        MeshData { name: "plane".into(), vertices, indices: vec![0, 1, 2, 0, 2, 3] }
    }

    /// An axis-aligned unit cube centred at the origin (side 1), flat-shaded faces.
    pub fn cube() -> MeshData {
        let mut m = MeshData { name: "cube".into(), ..Default::default() };
        // (normal, tangent) per face; bitangent = n x t.
        let faces = [
            (Vec3::X, Vec3::NEG_Z),
            (Vec3::NEG_X, Vec3::Z),
            (Vec3::Y, Vec3::X),
            (Vec3::NEG_Y, Vec3::X),
            (Vec3::Z, Vec3::X),
            (Vec3::NEG_Z, Vec3::NEG_X),
        ];
        for (n, t) in faces {
            let b = n.cross(t);
            let base = m.vertices.len() as u32;
            for (du, dv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let p = (n + t * du + b * dv) * 0.5;
                m.vertices.push(v(p, n, Vec2::new((du + 1.0) * 0.5, (dv + 1.0) * 0.5), t.extend(1.0)));
            }
            m.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        m
    }

    /// A UV sphere of radius 1.
    pub fn sphere(segments: u32, rings: u32) -> MeshData {
        let mut m = MeshData { name: "sphere".into(), ..Default::default() };
        for r in 0..=rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                let phi = std::f32::consts::TAU * s as f32 / segments as f32;
                let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
                let t = Vec3::new(-phi.sin(), 0.0, -phi.cos());
                m.vertices.push(v(n, n, Vec2::new(s as f32 / segments as f32, r as f32 / rings as f32), t.extend(1.0)));
            }
        }
        let row = segments + 1;
        for r in 0..rings {
            for s in 0..segments {
                let a = r * row + s;
                let b = a + row;
                m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        m
    }

    /// Smooth per-vertex normals from the triangles (area weighted).
    pub fn compute_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.vertices.len()];
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(self.vertices[i as usize].position));
            let n = (b - a).cross(c - a);
            for &i in t {
                acc[i as usize] += n;
            }
        }
        for (vert, n) in self.vertices.iter_mut().zip(acc) {
            vert.normal = n.normalize_or(Vec3::Y).into();
        }
    }

    /// Bounds (min, max) of the positions.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.vertices.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), v| {
            let p = Vec3::from(v.position);
            (lo.min(p), hi.max(p))
        })
    }
}

/// Positions-only mesh of a light volume.
#[derive(Clone, Debug, Default)]
pub struct VolumeMesh {
    pub positions: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

impl VolumeMesh {
    /// An icosphere (`subdivisions` loop subdivisions) whose faces all lie *outside* the unit
    /// sphere: vertices are pushed out by 1/cos of the largest face-centre angle, so the mesh
    /// encloses the sphere it stands for and no lit pixel is cut off at the rim.
    pub fn enclosing_icosphere(subdivisions: u32) -> VolumeMesh {
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let mut pos: Vec<Vec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
        .collect();
        let mut tris: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..subdivisions {
            let mut mid = std::collections::HashMap::new();
            let mut midpoint = |a: u32, b: u32, pos: &mut Vec<Vec3>| -> u32 {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    pos.push(((pos[a as usize] + pos[b as usize]) * 0.5).normalize());
                    pos.len() as u32 - 1
                })
            };
            let mut next = Vec::with_capacity(tris.len() * 4);
            for [a, b, c] in tris {
                let ab = midpoint(a, b, &mut pos);
                let bc = midpoint(b, c, &mut pos);
                let ca = midpoint(c, a, &mut pos);
                next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            tris = next;
        }
        // Distance from the centre to the nearest point of each face plane is the
        // smallest over faces; scale so that it becomes 1.
        let min_plane = tris
            .iter()
            .map(|&[a, b, c]| {
                let (a, b, c) = (pos[a as usize], pos[b as usize], pos[c as usize]);
                let n = (b - a).cross(c - a).normalize();
                n.dot(a).abs()
            })
            .fold(f32::MAX, f32::min);
        let scale = 1.0 / min_plane * 1.0005;
        VolumeMesh {
            positions: pos.iter().map(|p| (*p * scale).into()).collect(),
            indices: tris.iter().flat_map(|t| t.iter().copied()).collect(),
        }
    }

    /// A cone with its apex at the origin opening along −Z, height 1 and base radius 1,
    /// with `segments` sides; the base polygon is scaled out so that it encloses the circle.
    pub fn enclosing_cone(segments: u32) -> VolumeMesh {
        let r = 1.0 / (std::f32::consts::PI / segments as f32).cos() * 1.0005;
        let mut positions = vec![[0.0, 0.0, 0.0], [0.0, 0.0, -1.0005]];
        for s in 0..segments {
            let a = std::f32::consts::TAU * s as f32 / segments as f32;
            positions.push([r * a.cos(), r * a.sin(), -1.0005]);
        }
        let mut indices = Vec::new();
        for s in 0..segments {
            let i = 2 + s;
            let j = 2 + (s + 1) % segments;
            // Side (seen from outside: counter-clockwise) and base cap (facing −Z).
            indices.extend_from_slice(&[0, i, j]);
            indices.extend_from_slice(&[1, j, i]);
        }
        VolumeMesh { positions, indices }
    }
}
