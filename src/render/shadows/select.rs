//! Which point and spot lights get a map each frame (the budget), and at what size.

use super::layout::{pack, FACE_CELLS, SPOT_CELLS};
use super::{AtlasLayout, MAX_HALVINGS};
use crate::scene::{Camera, Light, LightKind};
use ash::vk;

/// The radius of a point or spot light's range sphere on screen, in NDC units of the screen
/// height (which is 2): infinite with the camera inside the sphere, `None` when the sphere
/// is outside the view frustum (and for directional lights).
fn screen_radius(light: &Light, camera: &Camera, aspect: f32) -> Option<f32> {
    let position = match light.kind {
        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => position,
        LightKind::Directional { .. } => return None,
    };
    let r = light.range();
    let c = camera.view().transform_point3(position);
    let d = c.length();
    if d <= r + camera.near {
        return Some(f32::INFINITY);
    }
    // Outside the frustum: behind the near plane or beyond a side plane.
    let tan_y = (camera.fov_y_deg.to_radians() * 0.5).tan();
    let tan_x = tan_y * aspect;
    let outside = |t: f32, v: f32| (v.abs() + c.z * t) / (1.0 + t * t).sqrt() > r;
    if c.z - r > -camera.near || outside(tan_x, c.x) || outside(tan_y, c.y) {
        return None;
    }
    // The sphere's projection: a disc of radius tan(asin(r/d)) / tan_y.
    let s = r / d;
    Some(s / (1.0 - s * s).sqrt() / tan_y)
}

/// The estimated screen contribution of a point or spot light (the shadow budget's rule):
/// the luminance of its radiance times the fraction of the screen its range sphere covers
/// (1 with the camera inside it, 0 when it is outside the view frustum). Directional
/// lights: 0 (the sun has its cascades).
pub fn importance(light: &Light, camera: &Camera, aspect: f32) -> f32 {
    let Some(rho) = screen_radius(light, camera, aspect) else { return 0.0 };
    let radiance = light.radiance();
    let luminance = (0.2126 * radiance.x + 0.7152 * radiance.y + 0.0722 * radiance.z).max(0.0);
    // The screen is 2 high and 2 wide.
    let area = std::f32::consts::PI * rho * rho / aspect / 4.0;
    luminance * area.min(1.0)
}

/// Halvings of a light's map below its full size (`full` cells per side) that its size on
/// screen allows: about one map texel per pixel across its range sphere's disc (a spot map
/// spans the disc, a cube face about half of it), rounded up to a power of two.
pub(super) fn screen_halvings(light: &Light, camera: &Camera, aspect: f32, height: u32, full_texels: u32) -> u32 {
    let rho = screen_radius(light, camera, aspect).unwrap_or(0.0);
    let across = rho * height as f32 * if matches!(light.kind, LightKind::Point { .. }) { 0.5 } else { 1.0 };
    let mut h = 0;
    while h < MAX_HALVINGS && (full_texels >> (h + 1)) as f32 >= across {
        h += 1;
    }
    h
}

/// The point and spot lights that get a map this frame (indices into `lights`, best first)
/// under the budget and the tile counts of `layout`: see the module note.
pub fn select(layout: &AtlasLayout, lights: &[Light], camera: &Camera, aspect: f32) -> Vec<usize> {
    let mut ranked: Vec<(usize, f32)> = lights
        .iter()
        .enumerate()
        .filter(|(_, l)| l.shadows && !matches!(l.kind, LightKind::Directional { .. }))
        .map(|(i, l)| (i, importance(l, camera, aspect)))
        .filter(|&(_, score)| score > 0.0)
        .collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let (mut spots, mut points, mut out) = (0, 0, Vec::new());
    for (i, _) in ranked {
        if out.len() as u32 >= layout.budget {
            break;
        }
        let room = match lights[i].kind {
            LightKind::Spot { .. } => (spots < layout.spots).then(|| spots += 1),
            _ => (points < layout.points).then(|| points += 1),
        };
        if room.is_some() {
            out.push(i);
        }
    }
    out
}

/// The point and spot lights that get a map this frame ([`select`], best first) and each
/// one's rectangles in the atlas (one per spot light, six per point light, in that order):
/// sized by their size on screen, then the least important halved until every map fits the
/// blocks (see the module note of `shadows`).
pub(super) fn sized_maps(
    layout: &AtlasLayout,
    lights: &[Light],
    camera: &Camera,
    aspect: f32,
    height: u32,
) -> (Vec<usize>, Vec<vk::Rect2D>) {
    let mut chosen = select(layout, lights, camera, aspect);
    let full = |i: usize| match lights[i].kind {
        LightKind::Spot { .. } => SPOT_CELLS,
        _ => FACE_CELLS,
    };
    let mut halvings: Vec<u32> =
        chosen.iter().map(|&i| screen_halvings(&lights[i], camera, aspect, height, full(i) * layout.cell())).collect();
    let rects = loop {
        let sides: Vec<u32> = chosen
            .iter()
            .zip(&halvings)
            .flat_map(|(&i, &h)| {
                let faces = if matches!(lights[i].kind, LightKind::Spot { .. }) { 1 } else { 6 };
                std::iter::repeat_n(full(i) >> h, faces)
            })
            .collect();
        if let Some(rects) = pack(layout, &sides) {
            break rects;
        }
        match halvings.iter().rposition(|&h| h < MAX_HALVINGS) {
            Some(k) => halvings[k] += 1,
            None => {
                chosen.pop();
                halvings.pop();
            }
        }
    };
    (chosen, rects)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::light::Attenuation;
    use glam::Vec3;

    /// A white point light of intensity 1 with range `r`.
    fn point(position: Vec3, r: f32) -> Light {
        let attenuation = Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 };
        Light {
            kind: LightKind::Point { position, attenuation, radius: Some(r) },
            color: Vec3::ONE,
            intensity: 1.0,
            shadows: true,
        }
    }

    /// A white spot light of intensity 1 with range `r`, looking down -Z.
    fn spot(position: Vec3, r: f32) -> Light {
        Light {
            kind: LightKind::Spot {
                position,
                direction: Vec3::NEG_Z,
                attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 },
                radius: Some(r),
                inner_deg: 20.0,
                outer_deg: 30.0,
                exponent: None,
            },
            ..point(position, r)
        }
    }

    /// Looking down -Z from the origin: view space is world space.
    fn camera() -> Camera {
        Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, up: Vec3::Y, fov_y_deg: 60.0, near: 0.1 }
    }

    /// The share of a `w` × `h` frame whose pixel-centre rays hit the sphere (`c`, `r`).
    fn covered(cam: &Camera, c: Vec3, r: f32, (w, h): (u32, u32)) -> f32 {
        let mut hits = 0;
        for y in 0..h {
            for x in 0..w {
                let (o, d) = cam.ray(x as f32, y as f32, w, h);
                // Ray-sphere: the closest approach of the ray to the centre, in front.
                let t = (c - o).dot(d);
                if t > 0.0 && (o + d * t - c).length() <= r {
                    hits += 1;
                }
            }
        }
        hits as f32 / (w * h) as f32
    }

    /// A sphere on the view axis projects to a disc: the radius `screen_radius` gives, and
    /// the share of the screen `importance` charges, against rays cast through every pixel.
    #[test]
    fn importance_is_the_share_of_the_screen_the_range_sphere_covers() {
        let cam = camera();
        let (w, h) = (320, 240);
        let aspect = w as f32 / h as f32;
        for (d, r) in [(10.0, 1.0), (4.0, 1.5), (30.0, 2.0), (2.5, 1.2)] {
            let light = point(Vec3::new(0.0, 0.0, -d), r);
            let share = covered(&cam, Vec3::new(0.0, 0.0, -d), r, (w, h));
            let got = importance(&light, &cam, aspect);
            assert!((got - share).abs() <= 0.03 * share + 2.0 / (w * h) as f32, "d {d} r {r}: {got} vs rays {share}");
            // The disc's radius in NDC units of the screen height: half the rays' extent on
            // the centre column, over half the frame's height.
            let column = (0..h).filter(|&y| {
                let (o, dir) = cam.ray(w as f32 / 2.0, y as f32, w, h);
                let t = (Vec3::new(0.0, 0.0, -d) - o).dot(dir);
                (o + dir * t - Vec3::new(0.0, 0.0, -d)).length() <= r
            });
            let rho = column.count() as f32 / h as f32;
            let want = screen_radius(&light, &cam, aspect).expect("in view");
            assert!((want - rho).abs() <= 2.5 / h as f32, "d {d} r {r}: radius {want} vs rays {rho}");
        }
        // Radiance scales it by its luminance (Rec. 709 weights).
        let red = Light { color: Vec3::new(1.0, 0.0, 0.0), intensity: 2.0, ..point(Vec3::new(0.0, 0.0, -10.0), 1.0) };
        let white = importance(&point(Vec3::new(0.0, 0.0, -10.0), 1.0), &cam, aspect);
        assert!((importance(&red, &cam, aspect) - 2.0 * 0.2126 * white).abs() < 1e-6);
    }

    /// Inside the range sphere (or within the near plane of it) the light covers the whole
    /// screen; just outside, a finite disc.
    #[test]
    fn a_camera_inside_the_range_sphere_sees_it_cover_the_screen() {
        let cam = camera();
        for (d, inside) in [(1.05, true), (1.1, true), (1.11, false), (3.0, false)] {
            let light = point(Vec3::new(0.0, 0.0, -d), 1.0);
            let rho = screen_radius(&light, &cam, 1.5).expect("in view");
            assert_eq!(rho.is_infinite(), inside, "distance {d}");
            if inside {
                assert_eq!(importance(&light, &cam, 1.5), 1.0);
            }
        }
        // Behind the camera, beyond the sphere's reach: nothing. Also where no side plane
        // excludes it (behind the near plane only).
        assert_eq!(screen_radius(&point(Vec3::new(0.0, 0.0, 3.0), 1.0), &cam, 1.5), None);
        assert_eq!(screen_radius(&point(Vec3::new(0.0, 0.0, 1.5), 1.2), &cam, 1.5), None);
        // Beside the eye and reaching through the near plane: in view.
        assert!(screen_radius(&point(Vec3::new(0.5, 0.0, -0.15), 0.3), &cam, 1.5).is_some());
        assert_eq!(screen_radius(&Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0), &cam, 1.5), None);
    }

    /// The map halvings a light's size on screen allows, by hand (camera: fov 60°, 720
    /// rows, 2048-texel maps; `tan 30° = 0.57735`): a range sphere at distance d with range
    /// r covers a disc of radius `(r/d) / sqrt(1 - (r/d)²) / tan 30°` screen heights, a spot
    /// map spans the disc's 720·radius rows, a cube face half of it; each halving keeps at
    /// least that many texels, and at most `MAX_HALVINGS` (3) are taken.
    #[test]
    fn maps_halve_while_they_keep_a_texel_per_pixel_of_the_light_on_screen() {
        let cam = camera();
        // (d, r): rows the spot's disc spans, then the halvings of a spot map and a cube face.
        //   (5, 4): 1662.8 rows: 0 (1024 < 1662.8); a face 831.4: 1 (512 < 831.4)
        //   (5, 3):  935.3: 1 (512 < 935.3); a face 467.7: 2 (256 < 467.7)
        //   (5, 2):  544.3: 1 (512 < 544.3); a face 272.1: 2 (256 < 272.1)
        //   (10, 1): 125.3: 3, the most (256 >= 125.3); a face 62.7: 3
        for (d, r, spot_h, face_h) in [(5.0, 4.0, 0, 1), (5.0, 3.0, 1, 2), (5.0, 2.0, 1, 2), (10.0, 1.0, 3, 3)] {
            let c = Vec3::new(0.0, 0.0, -d);
            assert_eq!(screen_halvings(&spot(c, r), &cam, 1.5, 720, 2048), spot_h, "spot at {d}, range {r}");
            assert_eq!(screen_halvings(&point(c, r), &cam, 1.5, 720, 2048), face_h, "point at {d}, range {r}");
        }
        // Out of view: as small as allowed.
        assert_eq!(screen_halvings(&point(Vec3::new(0.0, 0.0, 30.0), 1.0), &cam, 1.5, 720, 2048), MAX_HALVINGS);
    }

    /// A sphere beside the view is outside exactly when its centre lies more than its radius
    /// beyond a side plane (the plane through the eye and a frustum edge), on each side.
    #[test]
    fn spheres_beyond_a_side_plane_by_more_than_their_radius_are_out_of_view() {
        let cam = camera();
        let aspect = 1.5;
        let tan_y = (30.0f32).to_radians().tan();
        let r = 0.8;
        for (tan, axis) in [(tan_y * aspect, Vec3::X), (tan_y, Vec3::Y)] {
            for sign in [1.0, -1.0] {
                // A point on the side plane 10 in front, and the plane's outward normal.
                let on_plane = axis * sign * tan * 10.0 + Vec3::new(0.0, 0.0, -10.0);
                let normal = (axis * sign + Vec3::new(0.0, 0.0, tan)).normalize();
                for (k, visible) in [(0.98, true), (1.02, false)] {
                    let c = on_plane + normal * (k * r);
                    let got = screen_radius(&point(c, r), &cam, aspect);
                    assert_eq!(got.is_some(), visible, "axis {axis} side {sign}: {k} radii beyond");
                }
            }
        }
    }

    /// The budget loop: best first (a larger disc on screen first, ties in scene order),
    /// at most `budget` picks, a light whose kind has no tile left passed over (not the end
    /// of the list), lights opted out, directional or scoring 0 never picked.
    #[test]
    fn select_takes_the_best_lights_that_have_a_tile_of_their_kind() {
        let cam = camera();
        // Range 1 on the view axis at distance d: the disc grows with r/d (below a full
        // screen: r/d = 0.2 covers π·(0.204/0.577)²/4/1.5 = 0.065 of it), so the order is
        // by distance; equal distances tie whatever the kind.
        let on_axis = |d: f32| Vec3::new(0.0, 0.0, -d);
        let lights = [
            spot(on_axis(10.0), 1.0),                             // 0: second (ties with 4)
            point(on_axis(20.0), 1.0),                            // 1: fourth
            spot(on_axis(5.0), 1.0),                              // 2: best
            Light { shadows: false, ..point(on_axis(5.0), 1.0) }, // 3: opted out
            point(on_axis(10.0), 1.0),                            // 4: third (after 0)
            Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0),      // 5: the sun
            point(Vec3::new(0.0, 0.0, 5.0), 1.0),                 // 6: behind: scores 0
            Light { intensity: 0.0, ..point(on_axis(5.0), 1.0) }, // 7: black: scores 0
        ];
        let layout = |spots, points, budget| AtlasLayout {
            tile: 256,
            stride: 256,
            cascades: 0,
            spots,
            points,
            budget,
            blocks: 4,
        };
        // Room for everything: the four that score, best first; 0 before 4 (scene order).
        assert_eq!(select(&layout(4, 4, 8), &lights, &cam, 1.5), [2, 0, 4, 1]);
        // The budget stops it after two.
        assert_eq!(select(&layout(4, 4, 2), &lights, &cam, 1.5), [2, 0]);
        // One spot tile: spot 0 is passed over, the points after it still picked.
        assert_eq!(select(&layout(1, 2, 3), &lights, &cam, 1.5), [2, 4, 1]);
        // One point tile: point 1 is passed over once 4 has it.
        assert_eq!(select(&layout(2, 1, 4), &lights, &cam, 1.5), [2, 0, 4]);
        // No point tiles: spots only.
        assert_eq!(select(&layout(2, 0, 4), &lights, &cam, 1.5), [2, 0]);
    }

    /// Sizes from the screen when the maps fit (the halvings of each light's own size, a
    /// rectangle per spot and six per point light in the picked order, packed largest first
    /// along the Z-order curve in the blocks after the cascades).
    #[test]
    fn sized_maps_keep_the_screen_sizes_when_they_fit() {
        let cam = camera();
        // Tile 256: a cell is 16 texels; a spot map is 16 cells (256 texels), a face 8 (128).
        let layout = AtlasLayout { tile: 256, stride: 256, cascades: 1, spots: 2, points: 2, budget: 2, blocks: 2 };
        // At distance 5 with range 3: r/d = 0.6, a disc of 0.6/0.8/tan 30° = 1.299 screen
        // heights; 90 rows: a spot map spans 116.9 texels, a face 58.5. Spot: 128 >= 116.9
        // but 64 < 116.9: one halving (8 cells); face: 64 >= 58.5, 32 < 58.5: one (4 cells).
        // The point light is brighter: picked first.
        let c = Vec3::new(0.0, 0.0, -5.0);
        let lights = [spot(c, 3.0), Light { intensity: 2.0, ..point(c, 3.0) }];
        let (chosen, rects) = sized_maps(&layout, &lights, &cam, 1.5, 90);
        assert_eq!(chosen, [1, 0]);
        // Block 1 (after the cascade) starts at x = 256. The spot (largest) takes cells
        // 0..64 of the curve: (0, 0), 128 texels. The faces take 16 cells each from 64:
        // Z-order (even bits x, odd bits y) 64 → (8, 0), 80 → (12, 0), 96 → (8, 4),
        // 112 → (12, 4), 128 → (0, 8), 144 → (4, 8), times 16 texels.
        let rect = |x: i32, y: i32, side: u32| vk::Rect2D {
            offset: vk::Offset2D { x: 256 + x * 16, y: y * 16 },
            extent: vk::Extent2D { width: side, height: side },
        };
        let want = [
            rect(8, 0, 64),
            rect(12, 0, 64),
            rect(8, 4, 64),
            rect(12, 4, 64),
            rect(0, 8, 64),
            rect(4, 8, 64),
            rect(0, 0, 128),
        ];
        assert_eq!(rects, want);
        // Twice the rows (180): a spot spans 233.8 texels (128 < 233.8: full size, 16
        // cells), a face 116.9 (64 < 116.9: full, 8 cells): 256 + 6·64 = 640 cells over the
        // two blocks' 512, so the least important map, the spot's, is halved: 64 + 384 = 448.
        // All seven are 8 cells, packed in order (stable): faces at curve cells 0, 64, 128,
        // 192 of block 1 → (0, 0), (8, 0), (0, 8), (8, 8), then 0, 64 of block 2 (x = 512),
        // the spot at 128 of block 2 → (0, 8).
        let (chosen, rects) = sized_maps(&layout, &lights, &cam, 1.5, 180);
        assert_eq!(chosen, [1, 0]);
        let want = [
            rect(0, 0, 128),
            rect(8, 0, 128),
            rect(0, 8, 128),
            rect(8, 8, 128),
            rect(16, 0, 128),
            rect(24, 0, 128),
            rect(16, 8, 128),
        ];
        assert_eq!(rects, want);
    }

    /// When the maps do not fit, the least important map is halved first, down to the
    /// most halvings, then the next one's; when nothing is left to halve, the least
    /// important light is dropped.
    #[test]
    fn sized_maps_halve_the_least_important_first_then_drop() {
        let cam = camera();
        let layout = AtlasLayout { tile: 256, stride: 256, cascades: 0, spots: 2, points: 2, budget: 2, blocks: 1 };
        // Range 3 at 5: 1.299 screen heights, 1000 rows: 1299 texels, full size for both.
        let c = Vec3::new(0.0, 0.0, -5.0);
        let lights = [spot(c, 3.0), spot(c, 3.0)];
        // One block is 256 cells: 16² + 16² no; the second halved: 16² + 8², 4², 2² (its
        // most, 3 halvings) still over 256; then the first: 8² + 2² = 68 fits.
        let (chosen, rects) = sized_maps(&layout, &lights, &cam, 1.5, 1000);
        assert_eq!(chosen, [0, 1]);
        let rect = |x, side| vk::Rect2D {
            offset: vk::Offset2D { x, y: 0 },
            extent: vk::Extent2D { width: side, height: side },
        };
        // The 8-cell map at cell 0, the 2-cell one at curve cell 64 → (8, 0): 128 texels.
        assert_eq!(rects, [rect(0, 128), rect(128, 32)]);
        // No blocks: every map halved to the most, then both lights dropped.
        let none = AtlasLayout { blocks: 0, ..layout };
        assert_eq!(sized_maps(&none, &lights, &cam, 1.5, 1000), (vec![], vec![]));
        let point_too = [point(c, 3.0), spot(c, 3.0)];
        assert_eq!(sized_maps(&none, &point_too, &cam, 1.5, 1000), (vec![], vec![]));
    }
}
