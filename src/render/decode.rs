//! CPU decoding of captured G-buffer targets into viewable images (`render --dump-gbuffer`).
//!
//! This is an independent implementation of `shaders/common/gbuffer.glsl`'s decode and of the
//! debug views' colour mapping, so comparing it with the GPU debug views checks both.

use super::readback::{Capture, RenderedFrame};
use super::{linear_to_srgb, srgb_to_linear, DebugView, Preset};
use crate::scene::Camera;
use ash::vk;
use glam::{Vec3, Vec4};

/// Everything the lighting pass knows about a pixel, decoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecodedSurface {
    pub position: Vec3,
    pub normal: Vec3,
    /// Base colour.
    pub albedo: Vec3,
    /// Metallic, roughness, occlusion.
    pub material: Vec3,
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

/// A texel as the shader reads it (UNORM/SNORM normalized, sRGB linearized), for every
/// format a G-buffer target can have.
pub fn texel(c: &Capture, x: u32, y: u32) -> Option<Vec4> {
    let t = c.texel(x, y);
    let u16s = |i: usize| u16::from_le_bytes([t[2 * i], t[2 * i + 1]]);
    let f32s = |i: usize| f32::from_le_bytes([t[4 * i], t[4 * i + 1], t[4 * i + 2], t[4 * i + 3]]);
    let snorm = |v: f32, max: f32| (v / max).max(-1.0);
    Some(match c.format {
        vk::Format::R8G8B8A8_UNORM => Vec4::from_array([0, 1, 2, 3].map(|i| t[i] as f32 / 255.0)),
        vk::Format::R8G8B8A8_SRGB => {
            let rgb = [0, 1, 2].map(|i| srgb_to_linear(t[i] as f32 / 255.0));
            Vec4::new(rgb[0], rgb[1], rgb[2], t[3] as f32 / 255.0)
        }
        vk::Format::R8G8B8A8_SNORM => Vec4::from_array([0, 1, 2, 3].map(|i| snorm(t[i] as i8 as f32, 127.0))),
        vk::Format::A2B10G10R10_UNORM_PACK32 => {
            let p = u32::from_le_bytes([t[0], t[1], t[2], t[3]]);
            let u = |shift: u32, bits: u32| ((p >> shift) & ((1 << bits) - 1)) as f32 / ((1 << bits) - 1) as f32;
            Vec4::new(u(0, 10), u(10, 10), u(20, 10), u(30, 2))
        }
        vk::Format::R8G8_UNORM => Vec4::new(t[0] as f32 / 255.0, t[1] as f32 / 255.0, 0.0, 1.0),
        vk::Format::R16G16_UNORM => Vec4::new(u16s(0) as f32 / 65535.0, u16s(1) as f32 / 65535.0, 0.0, 1.0),
        vk::Format::R16G16_SNORM => {
            Vec4::new(snorm(u16s(0) as i16 as f32, 32767.0), snorm(u16s(1) as i16 as f32, 32767.0), 0.0, 1.0)
        }
        vk::Format::R16G16_SFLOAT => Vec4::new(f16(u16s(0)), f16(u16s(1)), 0.0, 1.0),
        vk::Format::R16G16B16A16_UNORM => Vec4::from_array([0, 1, 2, 3].map(|i| u16s(i) as f32 / 65535.0)),
        vk::Format::R16G16B16A16_SNORM => Vec4::from_array([0, 1, 2, 3].map(|i| snorm(u16s(i) as i16 as f32, 32767.0))),
        vk::Format::R16G16B16A16_SFLOAT => Vec4::from_array([0, 1, 2, 3].map(|i| f16(u16s(i)))),
        vk::Format::R32G32_SFLOAT => Vec4::new(f32s(0), f32s(1), 0.0, 1.0),
        vk::Format::R32G32B32A32_SFLOAT => Vec4::from_array([0, 1, 2, 3].map(f32s)),
        _ => return None,
    })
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
    let get = |name: &str| get(name).and_then(|c| texel(c, x, y));
    let from_depth = || {
        let inv = camera.projection(w as f32 / h as f32).inverse();
        let ndc = Vec3::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, (y as f32 + 0.5) / h as f32 * 2.0 - 1.0, d);
        inv.project_point3(ndc)
    };
    match preset {
        Preset::Compact => {
            let (a, n) = (get("base_metallic")?, get("normal_roughness")?);
            Some(DecodedSurface {
                position: from_depth(),
                normal: oct_decode(n.x, n.y),
                albedo: a.truncate(),
                material: Vec3::new(a.w, n.z, 1.0),
            })
        }
        Preset::Standard => {
            let (a, n, o) = (get("base_metallic")?, get("normal_roughness")?, get("occlusion_specular")?);
            Some(DecodedSurface {
                position: from_depth(),
                normal: oct_decode(n.x, n.y),
                albedo: a.truncate(),
                material: Vec3::new(a.w, n.z, o.x),
            })
        }
        Preset::Wide => {
            let (p, n, a) = (get("position_occlusion")?, get("normal_roughness")?, get("base_metallic")?);
            Some(DecodedSurface {
                position: p.truncate(),
                normal: oct_decode(n.x, n.y),
                albedo: a.truncate(),
                material: Vec3::new(a.w, n.z, p.w),
            })
        }
        Preset::Report => {
            let v = |name: &str| get(name).map(|c| c.truncate());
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
                material: v("material")?,
            })
        }
    }
}

/// The value a debug view shows for a surface, in display (sRGB-encoded) units 0..1.
pub fn view_value(view: DebugView, s: &DecodedSurface) -> Vec3 {
    match view {
        DebugView::Albedo => s.albedo.map(linear_to_srgb),
        DebugView::Material => s.material.map(linear_to_srgb),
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
