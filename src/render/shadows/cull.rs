//! Caster culling: which draws may cast into a tile.

use glam::{Mat4, Vec2, Vec3, Vec4};

/// Which draws a tile's casters may be (a conservative test on their bounding spheres).
#[derive(Clone, Copy, Debug)]
pub enum Cull {
    /// An orthographic map: light-space rotation and the map's xy bounds (all depths).
    Ortho { rotation: Mat4, min: Vec2, max: Vec2 },
    /// A perspective map (a spot light, a cube face): the six planes of its view volume,
    /// world space, `xyz · p + w ≥ 0` inside.
    Frustum { planes: [Vec4; 6] },
}

impl Cull {
    pub fn keeps(&self, centre: Vec3, radius: f32) -> bool {
        match *self {
            Cull::Ortho { rotation, min, max } => {
                let c = rotation.transform_point3(centre).truncate();
                c.cmpge(min - radius).all() && c.cmple(max + radius).all()
            }
            Cull::Frustum { planes } => planes.iter().all(|p| p.truncate().dot(centre) + p.w >= -radius),
        }
    }

    /// The view volume of `clip_from_world` (a perspective map; Vulkan clip space: depth
    /// 0..w), from the rows of the matrix.
    pub fn frustum(clip_from_world: Mat4) -> Cull {
        let r = |i| clip_from_world.row(i);
        let planes = [r(3) + r(0), r(3) - r(0), r(3) + r(1), r(3) - r(1), r(2), r(3) - r(2)]
            .map(|p| p / p.truncate().length().max(1e-12));
        Cull::Frustum { planes }
    }
}
