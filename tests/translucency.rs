//! Translucent surfaces (opacity < 1) are drawn after lighting, back to front, blended with
//! straight alpha: a 50% red quad over a white wall gives the blend the forward formula
//! predicts, and two overlapping quads composite in the right order from both sides.

mod common;
use common::{rgba16f, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::{RendererKind, Settings};
use vkdefer::scene::{Camera, Material, MeshData, Scene};

/// Ambient light only: a surface's radiance is albedo × ambient, with no view dependence.
const AMBIENT: f32 = 0.5;

fn quad_scene(eye: Vec3, wall: bool, quads: &[(f32, Vec3, f32)]) -> Scene {
    let mut s = Scene {
        camera: Camera { position: eye, target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 40.0, near: 0.1 },
        ambient: Vec3::splat(AMBIENT),
        background: Vec3::new(0.0, 0.2, 0.0),
        ..Default::default()
    };
    let plane = s.add_mesh(MeshData::plane(2.0, 1.0));
    let facing = Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    let flat = |albedo: Vec3, opacity: f32| Material { albedo, specular: 0.0, opacity, ..Default::default() };
    if wall {
        let m = Mat4::from_scale_rotation_translation(Vec3::splat(10.0), facing, Vec3::new(0.0, 0.0, -3.0));
        s.add_object(plane, flat(Vec3::ONE, 1.0), m);
    }
    for &(z, albedo, opacity) in quads {
        s.add_object(plane, flat(albedo, opacity), Mat4::from_rotation_translation(facing, Vec3::new(0.0, 0.0, z)));
    }
    s
}

fn centre(gpu: &Gpu, scene: &Scene, renderer: RendererKind) -> Vec3 {
    let f = gpu.render(&Settings { renderer, capture: true, ..Default::default() }, scene, 64, 48);
    let c = rgba16f(f.capture("accum").unwrap(), 32, 24);
    Vec3::new(c[0], c[1], c[2])
}

fn over(src: Vec3, alpha: f32, dst: Vec3) -> Vec3 {
    src * alpha + dst * (1.0 - alpha)
}

#[test]
fn half_transparent_red_over_white_wall() {
    let gpu = Gpu::new();
    let scene = quad_scene(Vec3::new(0.0, 0.0, 4.0), true, &[(0.0, Vec3::X, 0.5)]);
    let want = over(Vec3::X * AMBIENT, 0.5, Vec3::ONE * AMBIENT);
    for r in [RendererKind::Deferred, RendererKind::Forward] {
        let got = centre(&gpu, &scene, r);
        assert!((got - want).abs().max_element() < 2e-3, "{r:?}: {got} vs {want}");
    }
    gpu.finish();
}

#[test]
fn overlapping_quads_composite_back_to_front_from_both_sides() {
    let gpu = Gpu::new();
    let (red, blue) = (Vec3::X, Vec3::Z);
    // Red at z = 0.5 and blue at z = −0.5, both 60% opaque, over the green background.
    let quads = [(0.5, red, 0.6), (-0.5, blue, 0.6)];
    let bg = Vec3::new(0.0, 0.2, 0.0);
    for (eye, near, far) in [(Vec3::new(0.0, 0.0, 4.0), red, blue), (Vec3::new(0.0, 0.0, -4.0), blue, red)] {
        let scene = quad_scene(eye, false, &quads);
        let want = over(near * AMBIENT, 0.6, over(far * AMBIENT, 0.6, bg));
        for r in [RendererKind::Deferred, RendererKind::Forward] {
            let got = centre(&gpu, &scene, r);
            assert!((got - want).abs().max_element() < 2e-3, "eye {eye}, {r:?}: {got} vs {want}");
        }
    }
    gpu.finish();
}

/// A sphere among many point lights, most of them out of its reach.
fn sphere_among_lights(opacity: f32) -> Scene {
    let mut s = Scene {
        camera: Camera {
            position: Vec3::new(0.0, 0.5, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 40.0,
            near: 0.1,
        },
        ambient: Vec3::splat(0.02),
        background: Vec3::ZERO,
        ..Default::default()
    };
    let sphere = s.add_mesh(MeshData::sphere(48, 24));
    let m = Material { albedo: Vec3::new(0.8, 0.7, 0.6), roughness: 0.4, opacity, ..Default::default() };
    s.add_object(sphere, m, Mat4::IDENTITY);
    // Lights on a grid 10 x 10 at y = 0.5: range 1.5, so only those near the sphere reach it.
    for i in 0..100 {
        let p = Vec3::new((i % 10) as f32 - 4.5, 0.5, (i / 10) as f32 - 4.5) * 1.2;
        let c = Vec3::new(0.5 + 0.5 * (i as f32 * 0.7).sin(), 0.6, 0.5 + 0.5 * (i as f32 * 1.3).cos());
        let mut l = vkdefer::scene::Light::point(p, c, 2.0, vkdefer::scene::Attenuation::default());
        if let vkdefer::scene::LightKind::Point { radius, .. } = &mut l.kind {
            *radius = Some(1.5);
        }
        s.lights.push(l);
    }
    s
}

#[test]
fn translucent_light_lists_keep_every_light_that_reaches() {
    // A nearly opaque translucent sphere (forward-lit with its light list) looks like the
    // opaque one (G-buffer + stencil light volumes): no reaching light is left out.
    let gpu = Gpu::new();
    let (w, h) = (96, 72);
    // The report preset keeps full-precision albedo, specular colour and normals, as forward shading has.
    let settings = Settings { capture: true, gbuffer: vkdefer::render::Preset::Report, ..Default::default() };
    let opaque = gpu.render(&settings, &sphere_among_lights(1.0), w, h);
    // 0.01% of the back face shows through: the back face, lit on its inner side, has GGX's
    // grazing peaks at the silhouette (several units of radiance where n.v is near 0), so a
    // larger share would show them.
    let translucent = gpu.render(&settings, &sphere_among_lights(0.9999), w, h);
    let (a, b) = (opaque.capture("accum").unwrap(), translucent.capture("accum").unwrap());
    let mut lit = 0;
    for y in 0..h {
        for x in 0..w {
            let (p, q) = (rgba16f(a, x, y), rgba16f(b, x, y));
            let (p, q) = (Vec3::new(p[0], p[1], p[2]), Vec3::new(q[0], q[1], q[2]));
            if p.max_element() > 0.1 {
                lit += 1;
            }
            // Half floats hold ~3 digits.
            assert!((p - q).abs().max_element() <= 0.01 * p.max_element().max(0.1), "({x},{y}): {p} vs {q}");
        }
    }
    assert!(lit > 500, "the lights reach the sphere ({lit} lit pixels)");
    gpu.finish();
}

/// Both faces of a translucent surface are lit: its normal faces the viewer. A quad seen
/// from the front with a light in front of it, and seen from behind with the light behind
/// it (the mirror image), has the same centre; the light must add to it, or the comparison
/// proves nothing.
#[test]
fn both_faces_of_a_translucent_quad_are_lit_from_the_viewer_s_side() {
    let gpu = Gpu::new();
    let centre_lit = |side: f32, light: bool, r: RendererKind| {
        let mut s = quad_scene(Vec3::new(0.0, 0.0, 4.0 * side), false, &[(0.0, Vec3::ONE, 0.5)]);
        if light {
            s.lights.push(common::point(Vec3::new(0.0, 0.0, 1.5 * side), Vec3::ONE, 4.0));
        }
        centre(&gpu, &s, r)
    };
    for r in [RendererKind::Deferred, RendererKind::Forward] {
        let (front, back) = (centre_lit(1.0, true, r), centre_lit(-1.0, true, r));
        let unlit = centre_lit(1.0, false, r);
        assert!((front - unlit).min_element() > 0.2, "{r:?}: the light adds too little: {front} vs {unlit}");
        assert!((front - back).abs().max_element() < 2e-3, "{r:?}: front {front}, back {back}");
    }
    gpu.finish();
}
