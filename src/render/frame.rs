//! GPU-side per-frame data: the frame uniform block and the light array.
//! Layouts mirror `shaders/common/frame.glsl` and `shaders/common/lights.glsl`.

use crate::scene::{Camera, Light, LightKind, Scene};
use glam::{Mat4, Quat, Vec3, Vec4};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub inv_proj: [[f32; 4]; 4],
    pub ambient: [f32; 4],
    pub sun_dir: [f32; 4],
    pub sun_color: [f32; 4],
    pub viewport: [f32; 4],
}

pub const LIGHT_POINT: f32 = 1.0;
pub const LIGHT_SPOT: f32 = 2.0;
pub const LIGHT_DIRECTIONAL: f32 = 3.0;

/// One light as the shaders see it (std430, 144 bytes), in view space.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLight {
    /// View-space volume transform: unit icosphere/cone → light volume.
    pub volume: [[f32; 4]; 4],
    /// xyz view-space position, w range.
    pub position_range: [f32; 4],
    /// rgb radiance, w type (1 point, 2 spot, 3 directional).
    pub radiance_type: [f32; 4],
    /// xyz view-space direction the light shines (spot axis / directional), w cos(outer).
    pub direction_cos_outer: [f32; 4],
    /// constant, linear, quadratic attenuation, cos(inner).
    pub attenuation_cos_inner: [f32; 4],
    /// x: spot exponent (report model) or 0 for the smooth inner/outer falloff.
    pub spot: [f32; 4],
}

/// Packs a light for the GPU. Directional lights get no volume.
pub fn pack_light(light: &Light, view: &Mat4) -> GpuLight {
    let radiance = light.radiance();
    let range = light.range();
    match light.kind {
        LightKind::Directional { direction } => GpuLight {
            volume: Mat4::IDENTITY.to_cols_array_2d(),
            position_range: [0.0, 0.0, 0.0, f32::MAX],
            radiance_type: radiance.extend(LIGHT_DIRECTIONAL).into(),
            direction_cos_outer: view.transform_vector3(direction).normalize().extend(-1.0).into(),
            attenuation_cos_inner: [1.0, 0.0, 0.0, -1.0],
            spot: [0.0; 4],
        },
        LightKind::Point { position, attenuation, .. } => {
            let model = Mat4::from_scale_rotation_translation(Vec3::splat(range), Quat::IDENTITY, position);
            GpuLight {
                volume: (*view * model).to_cols_array_2d(),
                position_range: view.transform_point3(position).extend(range).into(),
                radiance_type: radiance.extend(LIGHT_POINT).into(),
                direction_cos_outer: [0.0, 0.0, -1.0, -1.0],
                attenuation_cos_inner: [attenuation.constant, attenuation.linear, attenuation.quadratic, -1.0],
                spot: [0.0; 4],
            }
        }
        LightKind::Spot { position, direction, attenuation, inner_deg, outer_deg, exponent, .. } => {
            let dir = direction.normalize();
            let outer = outer_deg.clamp(0.1, 89.0).to_radians();
            let inner = inner_deg.clamp(0.0, outer_deg.clamp(0.1, 89.0)).to_radians();
            // The unit cone opens along −Z: rotate −Z onto the light direction (any direction).
            let rot = Quat::from_rotation_arc(Vec3::NEG_Z, dir);
            let base = range * outer.tan();
            let model = Mat4::from_scale_rotation_translation(Vec3::new(base, base, range), rot, position);
            GpuLight {
                volume: (*view * model).to_cols_array_2d(),
                position_range: view.transform_point3(position).extend(range).into(),
                radiance_type: radiance.extend(LIGHT_SPOT).into(),
                direction_cos_outer: view.transform_vector3(dir).normalize().extend(outer.cos()).into(),
                attenuation_cos_inner: [attenuation.constant, attenuation.linear, attenuation.quadratic, inner.cos()],
                spot: [exponent.unwrap_or(0.0).max(0.0), 0.0, 0.0, 0.0],
            }
        }
    }
}

/// Frame uniforms for a scene seen by `camera` at `width × height`.
pub fn frame_uniforms(scene: &Scene, camera: &Camera, width: u32, height: u32) -> FrameUniforms {
    let view = camera.view();
    let proj = camera.projection(width as f32 / height as f32);
    let sun = scene.lights.iter().find_map(|l| match l.kind {
        LightKind::Directional { direction } => Some((direction, l.radiance())),
        _ => None,
    });
    let (sun_dir, sun_color) = match sun {
        Some((d, c)) => (view.transform_vector3(-d).normalize().extend(0.0), c.extend(1.0)),
        None => (Vec4::Z, Vec4::ZERO),
    };
    FrameUniforms {
        view: view.to_cols_array_2d(),
        proj: proj.to_cols_array_2d(),
        inv_proj: proj.inverse().to_cols_array_2d(),
        ambient: scene.ambient.extend(0.0).into(),
        sun_dir: sun_dir.into(),
        sun_color: sun_color.into(),
        viewport: [width as f32, height as f32, 1.0 / width as f32, 1.0 / height as f32],
    }
}
