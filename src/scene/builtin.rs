//! The built-in scene, generated in code: a ground plane, boxes and spheres, a directional light.

use super::{Attenuation, Camera, Light, LightKind, Material, MeshData, Scene};
use glam::{Mat4, Quat, Vec3};
use std::f32::consts::PI;

/// Direction the built-in sun travels (world space).
pub const SUN_DIRECTION: Vec3 = Vec3::new(-0.4, -1.0, -0.3);

/// The ground, boxes and spheres with one directional light; no point or spot lights.
pub fn basic_scene() -> Scene {
    let mut s = Scene {
        camera: Camera { position: Vec3::new(0.0, 3.0, 8.0), target: Vec3::new(0.0, 0.5, 0.0), ..Default::default() },
        ambient: Vec3::splat(0.06),
        background: Vec3::new(0.02, 0.025, 0.04),
        ..Default::default()
    };
    let plane = s.add_mesh(MeshData::plane(40.0, 20.0));
    let cube = s.add_mesh(MeshData::cube());
    let sphere = s.add_mesh(MeshData::sphere(48, 24));
    let ground = Material { albedo: Vec3::new(0.35, 0.35, 0.32), roughness: 0.8, ..Default::default() };
    s.add_object(plane, ground, Mat4::IDENTITY);
    let boxes = [
        (Vec3::new(-2.5, 0.75, -1.0), Vec3::new(1.5, 1.5, 1.5), 0.4, Vec3::new(0.7, 0.2, 0.15)),
        (Vec3::new(2.2, 0.5, -2.0), Vec3::new(1.0, 1.0, 2.0), -0.3, Vec3::new(0.2, 0.45, 0.7)),
        (Vec3::new(0.5, 1.5, -4.0), Vec3::new(2.0, 3.0, 1.0), 0.1, Vec3::new(0.6, 0.6, 0.6)),
    ];
    for (pos, size, yaw, albedo) in boxes {
        let m = Mat4::from_scale_rotation_translation(size, Quat::from_rotation_y(yaw), pos);
        s.add_object(cube, Material { albedo, roughness: 0.6, ..Default::default() }, m);
    }
    // A gold metal, a rough green dielectric and a polished silver metal.
    let spheres = [
        (Vec3::new(0.0, 0.8, 0.5), 0.8, Vec3::new(0.85, 0.75, 0.3), 1.0, 0.35),
        (Vec3::new(-1.0, 0.4, 2.0), 0.4, Vec3::new(0.3, 0.75, 0.35), 0.0, 0.7),
        (Vec3::new(1.8, 0.6, 1.2), 0.6, Vec3::new(0.75, 0.75, 0.8), 1.0, 0.15),
    ];
    for (pos, r, albedo, metallic, roughness) in spheres {
        let m = Mat4::from_scale_rotation_translation(Vec3::splat(r), Quat::IDENTITY, pos);
        s.add_object(sphere, Material { albedo, metallic, roughness, ..Default::default() }, m);
    }
    // Light intensities are illuminance (lux) or candela: a white Lambertian surface facing
    // E shows E / pi, so pi x the old Blinn-Phong values keeps the stage as bright as it was.
    s.lights.push(Light::directional(SUN_DIRECTION, Vec3::new(1.0, 0.95, 0.85), 0.9 * PI));
    s
}

/// The settings the built-in showcase scene asks for: SSAO, bloom (a strong one, so the bulbs
/// glow), light bulbs and shadows on.
pub fn default_settings() -> crate::settings::SettingsPatch {
    crate::settings::SettingsPatch {
        ssao: Some(true),
        shadows: Some(true),
        bloom: Some(true),
        bloom_intensity: Some(0.4),
        bulbs: Some(true),
        ..Default::default()
    }
}

/// The default scene, the showcase a new user sees first: the basic stage with procedural
/// brick, tile and checker materials (albedo, tangent-space normal and specular maps), a
/// translucent sphere, the sun, three coloured point lights and two spot lights.
pub fn default_scene() -> Scene {
    let mut s = basic_scene();
    let mut add_maps = |(albedo, normal, specular): super::texture::MaterialMaps| {
        let base = s.textures.len();
        s.textures.extend([albedo, normal, specular]);
        (base, base + 1, base + 2)
    };
    let tiles = add_maps(super::texture::tiles(512));
    let brick = add_maps(super::texture::brick(512));
    let checker = add_maps(super::texture::checker(256));
    let textured = |m: &mut super::Material, (a, n, sp): (usize, usize, usize)| {
        m.albedo = Vec3::ONE;
        m.metallic = 0.0;
        m.roughness = 1.0;
        m.albedo_map = Some(a);
        m.normal_map = Some(n);
        m.metal_rough_map = Some(sp);
    };
    // Ground: tiles; the two front boxes: brick; the big sphere: checker.
    textured(&mut s.objects[0].material, tiles);
    s.objects[0].material.albedo = Vec3::splat(0.5);
    for i in [1, 2] {
        textured(&mut s.objects[i].material, brick);
    }
    textured(&mut s.objects[4].material, checker);
    // The small green sphere is translucent glass (drawn after lighting, blended).
    s.objects[5].material.opacity = 0.45;
    s.objects[5].material.roughness = 0.05;
    let att = Attenuation { constant: 1.0, linear: 0.35, quadratic: 0.44 };
    for (p, c) in [
        (Vec3::new(-1.2, 0.6, 1.2), Vec3::new(1.0, 0.35, 0.1)),
        (Vec3::new(1.4, 0.5, 2.6), Vec3::new(0.2, 0.5, 1.0)),
        (Vec3::new(0.8, 1.2, -2.6), Vec3::new(0.3, 1.0, 0.4)),
    ] {
        // The 1/256 rule would give these a 40 m range; 4.5 m (with the shader's smooth
        // window) keeps each a local pool of light.
        let mut l = Light::point(p, c, 3.0 * PI, att);
        if let super::LightKind::Point { radius, .. } = &mut l.kind {
            *radius = Some(4.5);
        }
        s.lights.push(l);
    }
    for (p, d, c) in [
        (Vec3::new(-4.0, 3.5, 3.0), Vec3::new(0.55, -0.8, -0.4), Vec3::new(1.0, 0.85, 0.6)),
        (Vec3::new(4.5, 3.0, 1.0), Vec3::new(-0.7, -0.6, -0.5), Vec3::new(0.6, 0.7, 1.0)),
    ] {
        s.lights.push(Light {
            kind: super::LightKind::Spot {
                position: p,
                direction: d,
                attenuation: Attenuation { constant: 1.0, linear: 0.1, quadratic: 0.02 },
                radius: Some(9.0),
                inner_deg: 14.0,
                outer_deg: 22.0,
                exponent: None,
            },
            color: c,
            intensity: 4.0 * PI,
            shadows: true,
        });
    }
    // The first spot light projects a window frame onto the stage.
    let first_spot = s.lights.iter().position(|l| matches!(l.kind, super::LightKind::Spot { .. }));
    if let Some(light) = first_spot {
        s.cookies.push(super::Cookie { light, image: super::texture::window_cookie(128) });
    }
    s
}

/// A small, stable PCG32 generator: `--seed` gives the same lights on every platform and version.
pub struct Pcg32(u64);

impl Pcg32 {
    pub fn new(seed: u64) -> Pcg32 {
        let mut p = Pcg32(seed.wrapping_add(0x853c_49e6_748f_ea9b));
        p.next_u32();
        p
    }
    pub fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * (self.next_u32() >> 8) as f32 / (1u32 << 24) as f32
    }
}

/// `n` seeded point and spot lights (about one in four a spot) of varied colours and
/// radii over the built-in stage.
pub fn random_lights(n: usize, seed: u64) -> Vec<Light> {
    let mut rng = Pcg32::new(seed);
    let extent = 9.0 + (n as f32).sqrt() * 0.25;
    (0..n)
        .map(|_| {
            let hue = rng.range(0.0, 6.0);
            let color = hue_to_rgb(hue);
            let position = Vec3::new(rng.range(-extent, extent), rng.range(0.15, 2.5), rng.range(-extent, extent));
            let radius = rng.range(0.8, 3.0);
            // Attenuation that reaches 1/256 at `radius`: c=1, l=0, q=255/r².
            let attenuation = Attenuation { constant: 1.0, linear: 0.0, quadratic: 255.0 / (radius * radius) };
            let intensity = rng.range(1.5, 4.0) * PI;
            if rng.next_u32() % 4 == 0 {
                let direction =
                    Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, -0.3), rng.range(-1.0, 1.0)).normalize();
                let outer = rng.range(20.0, 45.0);
                Light {
                    kind: super::LightKind::Spot {
                        position,
                        direction,
                        attenuation,
                        radius: Some(radius * 1.5),
                        inner_deg: outer * 0.7,
                        outer_deg: outer,
                        exponent: None,
                    },
                    color,
                    intensity: intensity * 1.5,
                    shadows: true,
                }
            } else {
                Light {
                    kind: super::LightKind::Point { position, attenuation, radius: Some(radius) },
                    color,
                    intensity,
                    shadows: true,
                }
            }
        })
        .collect()
}

fn hue_to_rgb(h: f32) -> Vec3 {
    let x = 1.0 - ((h % 2.0) - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    Vec3::new(r, g, b) * 0.8 + Vec3::splat(0.2)
}

/// The default stage (tiled ground, sun, the default point and spot lights) with `model`
/// placed on it: rotated from Z-up when `z_up`, scaled to 2 units across, standing on the
/// ground at the origin, and the camera framing its bounds. A model that brings lights
/// (glTF KHR_lights_punctual) replaces the stage's; one that brings a camera is seen through
/// it. Both are moved with the model, and point and spot intensities scaled by the square
/// of the model's scale so the illuminance they give stays that of the file.
pub fn stage_with_model(model: super::obj::Model, z_up: bool) -> Scene {
    let mut s = default_scene();
    // Keep the ground (object 0) and the lights; drop the boxes and spheres.
    s.objects.truncate(1);
    let rot = if z_up { Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2) } else { Quat::IDENTITY };
    let (lo, hi) = model.bounds;
    let corners = (0..8).map(|i| {
        rot * Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    });
    let (rlo, rhi) = corners.fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(a, b), c| (a.min(c), b.max(c)));
    let extent = (rhi - rlo).max_element().max(1e-6);
    let scale = 2.0 / extent;
    let centre = (rlo + rhi) * 0.5;
    let offset = Vec3::new(-centre.x, -rlo.y, -centre.z) * scale;
    let transform = Mat4::from_scale_rotation_translation(Vec3::splat(scale), rot, offset);
    let (lights, camera) = (model.lights.clone(), model.camera);
    for (mesh, material, local) in model.append_to(&mut s) {
        s.add_object(mesh, material, transform * local);
    }
    if !lights.is_empty() {
        s.lights = lights.iter().map(|l| place_light(l, transform, scale)).collect();
    }
    let size = (rhi - rlo) * scale;
    let target = Vec3::new(0.0, size.y * 0.5, 0.0);
    let radius = size.length() * 0.5;
    let half_fov = s.camera.fov_y_deg.to_radians() * 0.5;
    let distance = radius / half_fov.sin() * 1.15;
    s.camera.position = target + Vec3::new(0.0, 0.35, 1.0).normalize() * distance;
    s.camera.target = target;
    if let Some(c) = camera {
        s.camera = Camera {
            position: transform.transform_point3(c.position),
            target: transform.transform_point3(c.target),
            up: transform.transform_vector3(c.up).normalize_or(Vec3::Y),
            fov_y_deg: c.fov_y_deg,
            near: (c.near * scale).max(1e-4),
        };
    }
    s
}

/// A model-space light moved by `transform` (uniform `scale`): positions and directions
/// follow it, ranges scale with it, and inverse-square intensities by its square.
pub fn place_light(l: &Light, transform: Mat4, scale: f32) -> Light {
    let mut l = *l;
    let dir = |d: Vec3| transform.transform_vector3(d).normalize_or(d);
    match &mut l.kind {
        LightKind::Directional { direction } => *direction = dir(*direction),
        LightKind::Point { position, radius, .. } => {
            *position = transform.transform_point3(*position);
            *radius = radius.map(|r| r * scale);
            l.intensity *= scale * scale;
        }
        LightKind::Spot { position, direction, radius, .. } => {
            *position = transform.transform_point3(*position);
            *direction = dir(*direction);
            *radius = radius.map(|r| r * scale);
            l.intensity *= scale * scale;
        }
    }
    l
}
