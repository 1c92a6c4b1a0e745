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
