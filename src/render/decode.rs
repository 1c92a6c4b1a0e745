//! CPU decoding of captured G-buffer targets into viewable images (`render --dump-gbuffer`).
//!
//! This is an independent implementation of `shaders/common/gbuffer.glsl`'s decode and of the
//! debug views' colour mapping, so comparing it with the GPU debug views checks both.

use super::readback::{Capture, RenderedFrame};
use super::{linear_to_srgb, srgb_to_linear, DebugView, Preset};
use crate::scene::Camera;
use glam::{Vec3, Vec4};

/// Everything the lighting pass knows about a pixel, decoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecodedSurface {
    pub position: Vec3,
    pub normal: Vec3,
    pub albedo: Vec3,
    pub specular: Vec3,
}

fn f16(bits: u16) -> f32 {
    let sign = if bits & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = ((bits >> 10) & 0x1f) as i32;
    let man = (bits & 0x3ff) as f32;
    sign * match exp {
        0 => man * 2f32.powi(-24),
        31 => f32::INFINITY,
        e => (1.0 + man / 1024.0) * 2f32.powi(e - 15),
    }
}

fn vec4_f16(c: &Capture, x: u32, y: u32) -> Vec4 {
    let t = c.texel(x, y);
    Vec4::from_array([0, 1, 2, 3].map(|i| f16(u16::from_le_bytes([t[2 * i], t[2 * i + 1]]))))
}

fn vec4_f32(c: &Capture, x: u32, y: u32) -> Vec4 {
    let t = c.texel(x, y);
    Vec4::from_array([0, 1, 2, 3].map(|i| f32::from_le_bytes([t[4 * i], t[4 * i + 1], t[4 * i + 2], t[4 * i + 3]])))
}

/// Octahedral decode of a [0,1]² encoding.
pub fn oct_decode(ex: f32, ey: f32) -> Vec3 {
    let (fx, fy) = (ex * 2.0 - 1.0, ey * 2.0 - 1.0);
    let mut n = Vec3::new(fx, fy, 1.0 - fx.abs() - fy.abs());
    let t = (-n.z).clamp(0.0, 1.0);
    n.x += if n.x >= 0.0 { -t } else { t };
    n.y += if n.y >= 0.0 { -t } else { t };
    n.normalize()
}

/// Decodes one pixel of a captured frame; `None` for sky (no geometry).
pub fn decode_pixel(frame: &RenderedFrame, preset: Preset, camera: &Camera, x: u32, y: u32) -> Option<DecodedSurface> {
    let depth = frame.capture("depth")?;
    let d = depth.depth(x, y);
    if d <= 0.0 {
        return None;
    }
    let (w, h) = (depth.width, depth.height);
    let get = |name: &str| frame.capture(&format!("gbuffer.{name}"));
    match preset {
        Preset::Compact => {
            let a = get("albedo_spec")?.texel(x, y);
            let packed = u32::from_le_bytes(get("normal_shininess")?.texel(x, y).try_into().ok()?);
            let unorm = |shift: u32| ((packed >> shift) & 0x3ff) as f32 / 1023.0;
            let inv = camera.projection(w as f32 / h as f32).inverse();
            let ndc = Vec3::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, (y as f32 + 0.5) / h as f32 * 2.0 - 1.0, d);
            Some(DecodedSurface {
                position: inv.project_point3(ndc),
                normal: oct_decode(unorm(0), unorm(10)),
                albedo: srgb8_to_linear(a),
                specular: Vec3::splat(a[3] as f32 / 255.0),
            })
        }
        Preset::Wide => {
            let p = vec4_f16(get("position")?, x, y);
            let n = vec4_f16(get("normal_shininess")?, x, y);
            let a = get("albedo_spec")?.texel(x, y);
            Some(DecodedSurface {
                position: p.truncate(),
                normal: n.truncate().normalize(),
                albedo: srgb8_to_linear(a),
                specular: Vec3::splat(a[3] as f32 / 255.0),
            })
        }
        Preset::Report => {
            let v = |name: &str| get(name).map(|c| vec4_f32(c, x, y).truncate());
            let (n, t, b, nm) = (
                v("normal")?.normalize(),
                v("tangent")?.normalize(),
                v("binormal")?.normalize(),
                v("normal_map")?.normalize(),
            );
            Some(DecodedSurface {
                position: v("position")?,
                normal: (t * nm.x + b * nm.y + n * nm.z).normalize(),
                albedo: v("colour")?,
                specular: v("specular")?,
            })
        }
    }
}

/// The value a debug view shows for a surface, in display (sRGB-encoded) units 0..1.
pub fn view_value(view: DebugView, s: &DecodedSurface) -> Vec3 {
    match view {
        DebugView::Albedo => s.albedo.map(linear_to_srgb),
        DebugView::Specular => s.specular.map(linear_to_srgb),
        DebugView::Normal => s.normal * 0.5 + 0.5,
        DebugView::Depth => Vec3::splat(1.0 - (-s.position.z / 30.0).clamp(0.0, 1.0)),
        DebugView::Position => (s.position * 0.05 + 0.5).clamp(Vec3::ZERO, Vec3::ONE),
        _ => Vec3::ZERO,
    }
}

/// The G-buffer views decodable from captures (those with `DebugView::shows_gbuffer`).
pub fn gbuffer_views() -> impl Iterator<Item = DebugView> {
    DebugView::ALL.into_iter().filter(|v| v.shows_gbuffer())
}

/// Decodes a captured frame into one image per G-buffer view (sky black).
pub fn decode_view(
    frame: &RenderedFrame,
    preset: Preset,
    camera: &Camera,
    view: DebugView,
) -> Option<image::RgbaImage> {
    let depth = frame.capture("depth")?;
    let (w, h) = (depth.width, depth.height);
    let mut img = image::RgbaImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let c = decode_pixel(frame, preset, camera, x, y).map(|s| view_value(view, &s)).unwrap_or(Vec3::ZERO);
            let px = c.to_array().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
            img.put_pixel(x, y, image::Rgba([px[0], px[1], px[2], 255]));
        }
    }
    Some(img)
}

/// The RGB of an sRGB8 texel, linearized.
fn srgb8_to_linear(t: &[u8]) -> Vec3 {
    Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32).map(|c| srgb_to_linear(c / 255.0))
}
