//! Independent oracles: camera rays, projection and the light model written from their
//! definitions, without calling the crate's camera or light code. A wrong field of view,
//! aspect, Y direction, attenuation term or cone falloff in the renderer cannot cancel out
//! against these.
//!
//! Conventions (DESIGN.md §2, the report): a right-handed look-at camera (`up` is the image's
//! up), vertical field of view `fov_y_deg`, pixel (0, 0) at the top left, pixel centres at
//! +0.5; reverse-Z with an infinite far plane, so the stored depth of a point at distance `z`
//! in front of the camera is `near / z`.
#![allow(dead_code)]

use glam::Vec3;
use vkdefer::scene::Camera;

/// The camera's orthonormal frame: (right, up, forward) in world space.
pub fn basis(cam: &Camera) -> (Vec3, Vec3, Vec3) {
    let f = (cam.target - cam.position).normalize();
    let r = f.cross(cam.up).normalize();
    let u = r.cross(f);
    (r, u, f)
}

/// tan(fov_y / 2).
pub fn tan_half_fov(cam: &Camera) -> f32 {
    (cam.fov_y_deg.to_radians() * 0.5).tan()
}

/// World-space ray (origin, unit direction) through pixel (x, y)'s centre of a w × h image
/// (`x`, `y` may be fractional: the ray goes through (x + 0.5, y + 0.5)).
pub fn ray(cam: &Camera, x: f32, y: f32, w: u32, h: u32) -> (Vec3, Vec3) {
    let (r, u, f) = basis(cam);
    let t = tan_half_fov(cam);
    let aspect = w as f32 / h as f32;
    let sx = ((x + 0.5) / w as f32 * 2.0 - 1.0) * t * aspect;
    // Image rows go down, the camera's up goes up.
    let sy = (1.0 - (y + 0.5) / h as f32 * 2.0) * t;
    (cam.position, (f + r * sx + u * sy).normalize())
}

/// Where a world point lands: continuous pixel coordinates (pixel centres at +0.5) and
/// the reverse-Z depth `near / z`. `None` behind the camera.
pub fn project(cam: &Camera, p: Vec3, w: u32, h: u32) -> Option<(f32, f32, f32)> {
    let (r, u, f) = basis(cam);
    let v = p - cam.position;
    let z = v.dot(f);
    if z <= 0.0 {
        return None;
    }
    let t = tan_half_fov(cam);
    let aspect = w as f32 / h as f32;
    let nx = v.dot(r) / (z * t * aspect);
    let ny = v.dot(u) / (z * t);
    Some(((nx + 1.0) * 0.5 * w as f32, (1.0 - ny) * 0.5 * h as f32, cam.near / z))
}

/// The pixel a world point lands on.
pub fn pixel(cam: &Camera, p: Vec3, w: u32, h: u32) -> (u32, u32) {
    let (x, y, _) = project(cam, p, w, h).expect("point in front of the camera");
    (x.floor() as u32, y.floor() as u32)
}

/// View-space coordinates of a world point (x right, y up, −z forward).
pub fn to_view(cam: &Camera, p: Vec3) -> Vec3 {
    let (r, u, f) = basis(cam);
    let v = p - cam.position;
    Vec3::new(v.dot(r), v.dot(u), -v.dot(f))
}

/// View-space direction of a world direction.
pub fn dir_to_view(cam: &Camera, d: Vec3) -> Vec3 {
    let (r, u, f) = basis(cam);
    Vec3::new(d.dot(r), d.dot(u), -d.dot(f))
}

/// View-space position of pixel (x, y) with stored reverse-Z depth `depth`: the ray's
/// point at distance `near / depth` along the forward axis.
pub fn view_position_from_depth(cam: &Camera, x: u32, y: u32, w: u32, h: u32, depth: f32) -> Vec3 {
    let t = tan_half_fov(cam);
    let aspect = w as f32 / h as f32;
    let z = cam.near / depth;
    let sx = ((x as f32 + 0.5) / w as f32 * 2.0 - 1.0) * t * aspect;
    let sy = (1.0 - (y as f32 + 0.5) / h as f32 * 2.0) * t;
    Vec3::new(sx * z, sy * z, -z)
}

/// glTF 2.0's metallic-roughness BRDF (specification, Appendix B) times n·l times the
/// illuminance `e` a surface facing the light receives, written from the specification:
/// F0 = mix(0.04 · specular, base, metallic), F90 = mix(specular, 1, metallic), Schlick's F on
/// v·h, GGX D with α = roughness² (roughness at least 0.045), the height-correlated Smith
/// visibility, Lambert diffuse (1 − F)(1 − metallic) base / π. `n`, `l` (towards the light)
/// and `v` (towards the eye) unit; nothing where n·l <= 0.
#[allow(clippy::too_many_arguments)]
pub fn pbr(n: Vec3, l: Vec3, v: Vec3, base: Vec3, metallic: f32, roughness: f32, specular: f32, e: Vec3) -> Vec3 {
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    let pi = std::f32::consts::PI;
    let h = (l + v).normalize();
    let (ndv, ndh, vdh) = (n.dot(v).max(1e-4), n.dot(h).max(0.0), v.dot(h).max(0.0));
    let r = roughness.max(0.045);
    let a2 = (r * r) * (r * r);
    let d = a2 / (pi * ((ndh * ndh) * (a2 - 1.0) + 1.0).powi(2));
    let vis = 0.5 / (ndl * (ndv * ndv * (1.0 - a2) + a2).sqrt() + ndv * (ndl * ndl * (1.0 - a2) + a2).sqrt());
    let f0 = Vec3::splat(0.04 * specular).lerp(base, metallic);
    let f90 = specular + (1.0 - specular) * metallic;
    let f = f0 + (Vec3::splat(f90) - f0) * (1.0 - vdh).powi(5);
    let diffuse = (Vec3::ONE - f) * base * (1.0 - metallic) / pi;
    (diffuse + f * d * vis) * ndl * e
}

/// Point-light attenuation at distance `d`: 1 / (c + l·d + q·d²), times the smooth range
/// window (1 − (d/r)⁴)² that takes the light to exactly zero at its range `r` (and beyond).
pub fn point_attenuation(c: f32, l: f32, q: f32, range: f32, d: f32) -> f32 {
    if d >= range {
        return 0.0;
    }
    let x = d / range;
    let window = (1.0 - x.powi(4)).clamp(0.0, 1.0);
    window * window / (c + l * d + q * d * d)
}

/// Hermite smoothstep, as GLSL defines it.
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Spot cone factor for the angle `angle_deg` between the spot axis and the direction
/// from the light to the surface. Smooth model: 1 inside `inner`, 0 outside `outer`, a
/// smoothstep of the cosine between. The report's model (`exponent`): cos(angle)^exponent
/// inside the cutoff `outer`, 0 outside (OpenGL's spotExponent / spotCutoff).
pub fn spot_factor(angle_deg: f32, inner_deg: f32, outer_deg: f32, exponent: Option<f32>) -> f32 {
    if angle_deg >= outer_deg {
        return 0.0;
    }
    let c = angle_deg.to_radians().cos();
    match exponent {
        Some(e) => c.powf(e),
        None => smoothstep(outer_deg.to_radians().cos(), inner_deg.to_radians().cos(), c),
    }
}

/// IEC 61966-2-1 sRGB decoding, written out.
pub fn srgb_decode(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// IEC 61966-2-1 sRGB encoding, written out (clamped to [0, 1]).
pub fn srgb_encode(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.0031308 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Narkowicz's 2015 fit of the ACES filmic curve, clamped to [0, 1].
pub fn aces(c: f32) -> f32 {
    let c = c.max(0.0);
    ((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// World position of pixel (x, y) with stored reverse-Z depth `depth`.
pub fn world_position_from_depth(cam: &Camera, x: u32, y: u32, w: u32, h: u32, depth: f32) -> Vec3 {
    let v = view_position_from_depth(cam, x, y, w, h, depth);
    let (r, u, f) = basis(cam);
    cam.position + r * v.x + u * v.y - f * v.z
}
