//! The sun's cascades: the practical split of the view range, a sphere around each slice,
//! and the texel-snapped orthographic map of each.

use super::Cull;
use crate::render::scene_gpu::Draw;
use glam::{Mat4, Vec2, Vec3};

/// Practical split: the weight of the logarithmic split against the uniform one.
pub const SPLIT_LAMBDA: f32 = 0.75;
/// Fraction of a cascade's depth range, at its far end, that blends into the next cascade.
pub const BLEND_BAND: f32 = 0.1;

/// Bounds of every mesh draw (casters and receivers), world space: `(min, max)`.
pub fn scene_bounds<'a>(draws: impl IntoIterator<Item = &'a Draw>) -> (Vec3, Vec3) {
    let (lo, hi) = draws.into_iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), d| {
        (lo.min(d.centre - d.radius), hi.max(d.centre + d.radius))
    });
    if lo.x > hi.x {
        (Vec3::splat(-1.0), Vec3::splat(1.0))
    } else {
        (lo, hi)
    }
}

pub(super) fn corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// An up vector not parallel to `dir`.
pub(super) fn up_for(dir: Vec3) -> Vec3 {
    if dir.normalize().y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    }
}

/// Far distance of each of `n` cascades over view depths `near..far`: the practical split.
pub fn practical_splits(near: f32, far: f32, n: u32) -> Vec<f32> {
    (1..=n)
        .map(|i| {
            let t = i as f32 / n as f32;
            let log = near * (far / near).powf(t);
            let uniform = near + (far - near) * t;
            SPLIT_LAMBDA * log + (1.0 - SPLIT_LAMBDA) * uniform
        })
        .collect()
}

/// A sphere around the view frustum slice `near..far` (view space on the −Z axis: its
/// centre depth and radius), depending only on the slice and the lens, so it does not
/// change when the camera turns. `k2` is tan²(half fov x) + tan²(half fov y).
pub(super) fn slice_sphere(near: f32, far: f32, k2: f32) -> (f32, f32) {
    // The smallest sphere through the far corners centred on the axis, moved no further than
    // the far plane; it then contains the near corners too (checked below).
    let zc = ((near + far) * 0.5 * (1.0 + k2)).min(far);
    let r_far = (k2 * far * far + (far - zc) * (far - zc)).sqrt();
    let r_near = (k2 * near * near + (zc - near) * (zc - near)).sqrt();
    (zc, r_far.max(r_near))
}

/// The orthographic map of a sphere (`centre`, `radius`) seen along `dir`, texel-snapped,
/// with a depth range covering `bounds`: (world → clip, world size of a texel, culling).
pub(super) fn ortho_tile(centre: Vec3, radius: f32, dir: Vec3, size: u32, bounds: (Vec3, Vec3)) -> (Mat4, f32, Cull) {
    // Rounded up so that float noise in the radius cannot change the texel size.
    let radius = (radius * 64.0).ceil() / 64.0;
    let rotation = Mat4::look_to_rh(Vec3::ZERO, dir, up_for(dir));
    let texel = 2.0 * radius / size as f32;
    let c = rotation.transform_point3(centre);
    let snap = |v: f32| (v / texel).floor() * texel;
    let (cx, cy) = (snap(c.x), snap(c.y));
    let (mut near, mut far) = (f32::MAX, f32::MIN);
    for p in corners(bounds) {
        let d = -rotation.transform_point3(p).z;
        near = near.min(d);
        far = far.max(d);
    }
    let pad = (far - near).max(1e-3) * 0.01;
    let proj = Mat4::orthographic_rh(cx - radius, cx + radius, cy - radius, cy + radius, near - pad, far + pad);
    let min = Vec2::new(cx - radius, cy - radius);
    let cull = Cull::Ortho { rotation, min, max: min + 2.0 * radius };
    (proj * rotation, texel, cull)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene_gpu::MeshRange;

    fn draw(centre: Vec3, radius: f32) -> Draw {
        let m = [[0.0; 4]; 4];
        let push = bytemuck::Zeroable::zeroed();
        Draw { material: 0, centre, radius, mesh: MeshRange::default(), push, object: 0, prev_model: m, shown_model: m }
    }

    /// The bounds of the draws' spheres, by hand; without draws a unit box around the origin.
    #[test]
    fn scene_bounds_hold_every_draw_s_sphere() {
        let draws = [draw(Vec3::new(1.0, 2.0, 3.0), 0.5), draw(Vec3::new(-4.0, 0.0, 1.0), 2.0)];
        assert_eq!(scene_bounds(&draws), (Vec3::new(-6.0, -2.0, -1.0), Vec3::new(1.5, 2.5, 3.5)));
        assert_eq!(scene_bounds(&draws[..1]), (Vec3::new(0.5, 1.5, 2.5), Vec3::new(1.5, 2.5, 3.5)));
        assert_eq!(scene_bounds(&[]), (Vec3::splat(-1.0), Vec3::splat(1.0)));
    }

    /// Only an empty fold (lo.x > hi.x, the MAX/MIN seeds untouched) falls back to the unit
    /// box: zero-radius draws sharing one x give lo.x == hi.x, a flat box that is kept.
    /// By hand: points (2, 0, -1) and (2, 3, -1) give min (2, 0, -1), max (2, 3, -1); one
    /// point alone is its own (degenerate) box.
    #[test]
    fn scene_bounds_keep_a_flat_box() {
        let draws = [draw(Vec3::new(2.0, 0.0, -1.0), 0.0), draw(Vec3::new(2.0, 3.0, -1.0), 0.0)];
        assert_eq!(scene_bounds(&draws), (Vec3::new(2.0, 0.0, -1.0), Vec3::new(2.0, 3.0, -1.0)));
        assert_eq!(scene_bounds(&draws[..1]), (Vec3::new(2.0, 0.0, -1.0), Vec3::new(2.0, 0.0, -1.0)));
    }

    /// The practical split by hand, SPLIT_LAMBDA = 0.75, near 1, far 16, four cascades:
    /// split i at t = i/4 is 0.75·(1·16^t) + 0.25·(1 + 15·t):
    ///   t = 0.25: 0.75·2 + 0.25·4.75  = 1.5 + 1.1875 = 2.6875
    ///   t = 0.5:  0.75·4 + 0.25·8.5   = 3 + 2.125    = 5.125
    ///   t = 0.75: 0.75·8 + 0.25·12.25 = 6 + 3.0625   = 9.0625
    ///   t = 1:    0.75·16 + 0.25·16   = 16 (the last split is far).
    /// Pins the blend weights, the log and uniform terms and t = i/n over 1..=n; one cascade
    /// is the whole range (t = 1 only).
    #[test]
    fn practical_splits_by_hand() {
        let s = practical_splits(1.0, 16.0, 4);
        assert_eq!(s.len(), 4);
        for (got, want) in s.iter().zip([2.6875, 5.125, 9.0625, 16.0]) {
            assert!((got - want).abs() < 1e-5, "{s:?}");
        }
        let one = practical_splits(1.0, 16.0, 1);
        assert_eq!(one.len(), 1);
        assert!((one[0] - 16.0).abs() < 1e-5, "{one:?}");
    }

    /// Corner i takes hi on the axes of its set bits (x: 1, y: 2, z: 4).
    #[test]
    fn corners_by_their_bits() {
        let c = corners((Vec3::new(-1.0, -2.0, -3.0), Vec3::new(1.0, 2.0, 3.0)));
        assert_eq!(c[0], Vec3::new(-1.0, -2.0, -3.0));
        assert_eq!(c[1], Vec3::new(1.0, -2.0, -3.0));
        assert_eq!(c[2], Vec3::new(-1.0, 2.0, -3.0));
        assert_eq!(c[4], Vec3::new(-1.0, -2.0, 3.0));
        assert_eq!(c[7], Vec3::new(1.0, 2.0, 3.0));
    }

    /// +Y unless the direction is within about 8° of vertical (either way), then +Z.
    #[test]
    fn up_is_not_parallel_to_the_light() {
        assert_eq!(up_for(Vec3::new(1.0, -1.0, 0.0)), Vec3::Y);
        assert_eq!(up_for(Vec3::new(0.0, -5.0, 0.1)), Vec3::Z, "not normalised: still near vertical");
        assert_eq!(up_for(Vec3::new(0.0, 5.0, 0.1)), Vec3::Z);
        assert_eq!(up_for(Vec3::new(0.0, 1.0, 0.2)), Vec3::Y, "11° from vertical");
    }

    /// The slice sphere against brute force: the eight corners of the slice `near..far`
    /// (from the lens: x = ±z·tan_x, y = ±z·tan_y at depth z) lie inside it, and no sphere
    /// centred on the axis holds them with a smaller radius (a scan of centre depths over
    /// 0..2·far). Slices near and far from the eye, thin and thick, narrow and wide lenses.
    #[test]
    fn slice_sphere_is_the_least_axis_sphere_holding_the_corners() {
        for (tan_y, aspect) in [(0.2, 1.0), (0.577, 1.5), (1.0, 2.0)] {
            let tan_x = tan_y * aspect;
            let k2 = tan_x * tan_x + tan_y * tan_y;
            for (near, far) in [(0.1, 0.5), (0.1, 3.0), (0.5, 0.8), (2.0, 3.0), (5.0, 40.0), (1.5, 1.6), (20.0, 21.0)] {
                let corners: Vec<Vec3> = [near, far]
                    .into_iter()
                    .flat_map(|z| {
                        [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
                            .map(|(sx, sy)| Vec3::new(sx * z * tan_x, sy * z * tan_y, -z))
                    })
                    .collect();
                let reach = |zc: f32| corners.iter().map(|p| p.distance(Vec3::new(0.0, 0.0, -zc))).fold(0.0, f32::max);
                let (zc, r) = slice_sphere(near, far, k2);
                let case = format!("tan_y {tan_y} aspect {aspect} slice {near}..{far}: centre {zc} radius {r}");
                assert!(reach(zc) <= r * (1.0 + 1e-5), "{case}: a corner at {}", reach(zc));
                let steps = 4000;
                let best = (0..=steps).map(|i| reach(2.0 * far * i as f32 / steps as f32)).fold(f32::MAX, f32::min);
                assert!(r <= best * (1.0 + 1e-5), "{case}: a sphere of {best} holds the slice");
            }
        }
    }

    /// The two cases by hand (centre depth c on the axis: a corner at depth z is at
    /// sqrt(k2·z² + (z - c)²)). near 1, far 3, k2 0.25: the far and near corners are
    /// equidistant at c = (1 + 3)·(1 + 0.25)/2 = 2.5, before the far plane; radius
    /// sqrt(0.25·9 + 0.25) = sqrt(0.25 + 2.25) = sqrt(2.5). k2 1: that point, 4, is past the
    /// far plane, so the centre stops there: radius sqrt(1·9) = 3 (the near corners:
    /// sqrt(1 + 4) = 2.24, inside).
    #[test]
    fn slice_sphere_by_hand() {
        let (zc, r) = slice_sphere(1.0, 3.0, 0.25);
        assert!((zc - 2.5).abs() < 1e-6 && (r - 2.5f32.sqrt()).abs() < 1e-6, "{zc} {r}");
        let (zc, r) = slice_sphere(1.0, 3.0, 1.0);
        assert!((zc - 3.0).abs() < 1e-6 && (r - 3.0).abs() < 1e-6, "{zc} {r}");
    }

    /// The orthographic tile by hand, the sun straight down (-Y; up +Z): light space is
    /// x = -world x, y = world z, z = world y (glam's look_to_rh: s = f × up = -X, u = s × f
    /// = +Z, rows s, u, -f). A radius of 1.49 rounds up to 1.5 (96/64), so 8 texels of
    /// 0.375. The centre (3.3, 1, -1.7) is at light (-3.3, -1.7): snapped down to whole
    /// texels (-3.3/0.375 = -8.8 → -9, -1.7/0.375 = -4.53 → -5), (-3.375, -1.875), so the
    /// map spans light x -4.875..-1.875, y -3.375..-0.375 (world x 1.875..4.875, z
    /// -3.375..-0.375). The bounds' depths (-world y) run -6..2, padded by 1% of 8 each way:
    /// -6.08..2.08, so world y 6 is at clip depth 0.08/8.16 and -2 at 8.08/8.16.
    #[test]
    fn ortho_tile_by_hand() {
        let bounds = (Vec3::new(-10.0, -2.0, -10.0), Vec3::new(10.0, 6.0, 10.0));
        let (m, texel, cull) = ortho_tile(Vec3::new(3.3, 1.0, -1.7), 1.49, Vec3::NEG_Y, 8, bounds);
        assert_eq!(texel, 0.375);
        // (A distance, so that NaN fails.)
        let near = |a: Vec3, b: Vec3| a.distance(b) < 1e-5;
        // Opposite corners of the map's box: world x 1.875 is light x -1.875, the right edge.
        let a = m.transform_point3(Vec3::new(1.875, 6.0, -3.375));
        let b = m.transform_point3(Vec3::new(4.875, -2.0, -0.375));
        assert!(near(a, Vec3::new(1.0, -1.0, 0.08 / 8.16)), "{a}");
        assert!(near(b, Vec3::new(-1.0, 1.0, 8.08 / 8.16)), "{b}");
        let Cull::Ortho { rotation, min, max } = cull else { panic!("an orthographic cull") };
        assert!(near(rotation.transform_point3(Vec3::new(1.0, 2.0, 3.0)), Vec3::new(-1.0, 3.0, 2.0)));
        assert_eq!((min, max), (Vec2::new(-4.875, -3.375), Vec2::new(-1.875, -0.375)));
    }
}
