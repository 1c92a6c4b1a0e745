//! The lights as the shaders see them (`shaders/common/lights.glsl`): the packed light and
//! its kinds, the order of the GPU light array, and the part of the scene a frame needs.
//! A leaf of `render`: the frame slots, the cluster binning and the shadow selection import
//! it, and it imports none of them.

use crate::scene::{Camera, Light, LightKind, Scene};
use glam::{Mat4, Quat, Vec3};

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
    /// x: spot exponent (report model) or 0 for the smooth inner/outer falloff; y: shadow
    /// tile (−1: none; point lights: the first of six); z: cookie in the cookie strip (−1:
    /// none; `render::cookies`).
    pub spot: [f32; 4],
}

/// `GpuLight::spot` of a light without spot exponent or shadow.
const NO_SHADOW: [f32; 4] = [0.0, -1.0, -1.0, 0.0];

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
            spot: NO_SHADOW,
        },
        LightKind::Point { position, attenuation, .. } => {
            let model = Mat4::from_scale_rotation_translation(Vec3::splat(range), Quat::IDENTITY, position);
            GpuLight {
                volume: (*view * model).to_cols_array_2d(),
                position_range: view.transform_point3(position).extend(range).into(),
                radiance_type: radiance.extend(LIGHT_POINT).into(),
                direction_cos_outer: [0.0, 0.0, -1.0, -1.0],
                attenuation_cos_inner: [attenuation.constant, attenuation.linear, attenuation.quadratic, -1.0],
                spot: NO_SHADOW,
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
                spot: [exponent.unwrap_or(0.0).max(0.0), -1.0, -1.0, 0.0],
            }
        }
    }
}

/// The part of the scene a frame needs (the meshes and textures live on the GPU only).
#[derive(Clone, Debug)]
pub struct FrameScene {
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub ambient: Vec3,
    pub background: Vec3,
}

impl FrameScene {
    pub fn of(scene: &Scene) -> FrameScene {
        FrameScene {
            camera: scene.camera,
            lights: scene.lights.clone(),
            ambient: scene.ambient,
            background: scene.background,
        }
    }
}

/// Order of lights in the GPU array: points, spots, then extra directional lights.
#[derive(Clone, Copy, Debug, Default)]
pub struct LightCounts {
    pub points: u32,
    pub spots: u32,
    pub directional: u32,
}

impl LightCounts {
    /// Point and spot lights: the ones with volumes.
    pub fn volumes(&self) -> u32 {
        self.points + self.spots
    }
}

/// The scene's lights packed in the GPU array's order (points, spots, then the directional
/// lights after the first, which the ambient pass shades as the sun), with each light's
/// shadow tile and cookie (indexed by scene light; −1 or absent: none).
pub fn pack_lights(lights: &[Light], view: &Mat4, tile_of: &[i32], cookie_of: &[i32]) -> (Vec<GpuLight>, LightCounts) {
    let first_dir = lights.iter().position(|l| matches!(l.kind, LightKind::Directional { .. }));
    let mut points = Vec::new();
    let mut spots = Vec::new();
    let mut dirs = Vec::new();
    for (i, l) in lights.iter().enumerate() {
        let mut packed = pack_light(l, view);
        match l.kind {
            LightKind::Point { .. } => {
                packed.spot[1] = tile_of.get(i).copied().unwrap_or(-1) as f32;
                points.push(packed)
            }
            LightKind::Spot { .. } => {
                packed.spot[1] = tile_of.get(i).copied().unwrap_or(-1) as f32;
                packed.spot[2] = cookie_of.get(i).copied().unwrap_or(-1) as f32;
                spots.push(packed)
            }
            LightKind::Directional { .. } if Some(i) != first_dir => dirs.push(packed),
            LightKind::Directional { .. } => {}
        }
    }
    let counts = LightCounts { points: points.len() as u32, spots: spots.len() as u32, directional: dirs.len() as u32 };
    (points.into_iter().chain(spots).chain(dirs).collect(), counts)
}
