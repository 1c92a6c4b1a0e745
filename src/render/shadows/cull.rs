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

#[cfg(test)]
mod tests {
    use super::Cull;
    use glam::{Mat4, Vec2, Vec3};

    /// An orthographic map keeps a sphere that reaches its xy bounds, on each side and
    /// after its light-space transform, and drops one beyond them on either axis.
    #[test]
    fn ortho_keeps_spheres_that_reach_its_bounds() {
        let square = |rotation| Cull::Ortho { rotation, min: Vec2::splat(-1.0), max: Vec2::splat(1.0) };
        let c = square(Mat4::IDENTITY);
        for (x, y, kept) in [
            (1.4, 0.0, true),
            (1.6, 0.0, false),
            (-1.4, 0.0, true),
            (-1.6, 0.0, false),
            (0.0, 1.4, true),
            (0.0, -1.6, false),
            (1.4, 1.6, false),
            (-1.6, 1.4, false),
        ] {
            assert_eq!(c.keeps(Vec3::new(x, y, 7.0), 0.5), kept, "({x}, {y})");
        }
        // The centre is moved into light space first (rotation and translation).
        let moved = square(Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0)));
        assert!(moved.keeps(Vec3::new(-10.0, 0.0, 0.0), 0.1) && !moved.keeps(Vec3::ZERO, 0.1));
        let turned = square(Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2));
        assert!(turned.keeps(Vec3::new(0.0, 1.4, 0.0), 0.5) && !turned.keeps(Vec3::new(0.0, 3.0, 0.0), 0.5));
    }

    /// A 90° perspective map from the origin along -Z, depth 1..10: each of the six planes
    /// keeps a sphere that reaches it and drops one just beyond it (distances by hand: the
    /// side planes are at 45°, so a point's distance is (|z| - |x|) / √2).
    #[test]
    fn frustum_planes_keep_spheres_that_reach_the_view_volume() {
        let c = Cull::frustum(Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, 1.0, 10.0));
        let beyond = (5.4 - 5.0) / std::f32::consts::SQRT_2; // 0.283 outside each side plane
        for side in [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y] {
            let p = side * 5.4 + Vec3::new(0.0, 0.0, -5.0);
            assert!(!c.keeps(p, beyond - 0.02), "{side} side: dropped short of the plane");
            assert!(c.keeps(p, beyond + 0.02), "{side} side: kept once it reaches the plane");
        }
        assert!(c.keeps(Vec3::new(0.0, 0.0, -5.0), 0.01), "inside");
        assert!(!c.keeps(Vec3::new(0.0, 0.0, -0.5), 0.45) && c.keeps(Vec3::new(0.0, 0.0, -0.5), 0.55), "near");
        assert!(!c.keeps(Vec3::new(0.0, 0.0, -11.0), 0.95) && c.keeps(Vec3::new(0.0, 0.0, -11.0), 1.05), "far");
        assert!(!c.keeps(Vec3::new(0.0, 0.0, 3.0), 1.0), "behind the light");
    }
}
