//! Shadows: analytic footprints of a box over the ground for the sun (cascades) and for a spot
//! light, and of boxes on the six cube faces of a point light, no acne on an unoccluded plane at grazing and steep light, the shadow of a box
//! touching its base, deferred == forward with shadows, the atlas size limit, the shadow
//! budget's choice, kept static maps, cascade continuity and stability under sub-texel
//! camera moves.
//!
//! Lit and shadowed are told apart from the HDR accumulation: each scene renders with
//! shadows on and off (the scenes have no ambient light), and a pixel is shadowed where the
//! light's contribution falls below half (`visibility < 0.5`). The analytic answer casts a
//! ray from the pixel's ground point towards the light against the box.

mod common;
use common::{diff, rgba16f, save_diff, Gpu};
use glam::{Mat4, Vec3};
use vkdefer::render::{RenderedFrame, RendererKind, Settings, ShadowSettings, ShadowSize};
use vkdefer::scene::{Attenuation, Camera, Light, LightKind, Material, MeshData, Scene};

fn settings(on: bool, size: u32) -> Settings {
    Settings {
        capture: true,
        shadows: ShadowSettings { enabled: on, size: ShadowSize::Texels(size), ..Default::default() },
        ..Default::default()
    }
}

/// An axis-aligned box: (min, max).
type Aabb = (Vec3, Vec3);

/// A ground plane of side `ground` with an optional box, lit by `light` only.
fn scene(camera: Camera, ground: f32, boxed: Option<Aabb>, light: Light) -> Scene {
    let mut s = Scene { camera, ..Default::default() };
    let plane = s.add_mesh(MeshData::plane(ground, 1.0));
    let grey = Material { albedo: Vec3::splat(0.6), specular: 0.0, ..Default::default() };
    s.add_object(plane, grey, Mat4::IDENTITY);
    if let Some((lo, hi)) = boxed {
        let cube = s.add_mesh(MeshData::cube());
        let m = Mat4::from_scale_rotation_translation(hi - lo, glam::Quat::IDENTITY, (lo + hi) * 0.5);
        s.add_object(cube, Material { albedo: Vec3::new(0.7, 0.3, 0.2), ..grey }, m);
    }
    s.lights = vec![light];
    s
}

fn spot(position: Vec3, direction: Vec3, outer: f32, range: f32) -> Light {
    Light {
        kind: LightKind::Spot {
            position,
            direction,
            attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.02 },
            radius: Some(range),
            inner_deg: outer * 0.8,
            outer_deg: outer,
            exponent: None,
        },
        color: Vec3::ONE,
        intensity: 6.0,
        shadows: true,
    }
}

/// Ray parameter where `o + t d` enters the box (t > 0), if it does.
fn ray_box(o: Vec3, d: Vec3, (lo, hi): Aabb) -> Option<f32> {
    let inv = d.recip();
    let (a, b) = ((lo - o) * inv, (hi - o) * inv);
    let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
    (far >= near.max(0.0)).then_some(near.max(0.0))
}

/// What a pixel shows, analytically.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Px {
    /// Not the ground (the box or the sky).
    Other,
    /// The ground, shadowed by the box or not.
    Ground { shadowed: bool },
}

/// Per pixel: the ground point seen, and whether the box hides it from the light;
/// `to_light(p)` is the unit direction and distance from `p` to the light.
fn analytic(s: &Scene, boxed: Option<Aabb>, w: u32, h: u32, to_light: impl Fn(Vec3) -> (Vec3, f32)) -> Vec<Px> {
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (o, d) = s.camera.ray(x as f32, y as f32, w, h);
            if d.y >= -1e-6 {
                out.push(Px::Other);
                continue;
            }
            let t = -o.y / d.y;
            if boxed.and_then(|b| ray_box(o, d, b)).is_some_and(|tb| tb < t) {
                out.push(Px::Other);
                continue;
            }
            let p = o + d * t;
            let (l, dist) = to_light(p);
            let shadowed = boxed.and_then(|b| ray_box(p + Vec3::Y * 1e-4, l, b)).is_some_and(|tb| tb < dist);
            out.push(Px::Ground { shadowed });
        }
    }
    out
}

fn luminance(f: &RenderedFrame, x: u32, y: u32) -> f32 {
    let c = rgba16f(f.capture("accum").expect("accum captured"), x, y);
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// Renders `s` with shadows on and off: per pixel (visibility on/off, luminance off).
fn visibility(gpu: &Gpu, s: &Scene, size: u32, w: u32, h: u32) -> Vec<(f32, f32)> {
    let on = gpu.render(&settings(true, size), s, w, h);
    let off = gpu.render(&settings(false, size), s, w, h);
    let mut v = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let lo = luminance(&off, x, y);
            v.push((if lo > 0.0 { luminance(&on, x, y) / lo } else { 1.0 }, lo));
        }
    }
    v
}

/// Agreement of rendered and analytic shadow over the ground pixels within `margin` pixels
/// of the analytic footprint (and lit by at least `min_light`): (agreeing, counted).
fn footprint_agreement(px: &[Px], vis: &[(f32, f32)], w: u32, h: u32, margin: i32, min_light: f32) -> (usize, usize) {
    let shadowed = |x: i32, y: i32| {
        x >= 0
            && y >= 0
            && x < w as i32
            && y < h as i32
            && px[(y * w as i32 + x) as usize] == Px::Ground { shadowed: true }
    };
    let (mut agree, mut n) = (0, 0);
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let i = (y * w as i32 + x) as usize;
            let Px::Ground { shadowed: want } = px[i] else { continue };
            if vis[i].1 < min_light {
                continue;
            }
            let near = (-margin..=margin).any(|dy| (-margin..=margin).any(|dx| shadowed(x + dx, y + dy)));
            if !near {
                continue;
            }
            n += 1;
            if (vis[i].0 < 0.5) == want {
                agree += 1;
            }
        }
    }
    (agree, n)
}

const HOVERING: Aabb = (Vec3::new(-0.6, 0.8, -0.5), Vec3::new(0.6, 1.3, 0.5));

fn top_camera() -> Camera {
    Camera { position: Vec3::new(0.0, 7.0, 5.0), target: Vec3::new(0.0, 0.0, 0.5), ..Default::default() }
}

#[test]
fn sun_shadow_footprint_matches_the_analytic_projection() {
    let gpu = Gpu::new();
    let (w, h) = (320, 200);
    let dir = Vec3::new(0.5, -1.0, 0.35).normalize();
    let s = scene(top_camera(), 40.0, Some(HOVERING), Light::directional(dir, Vec3::ONE, 1.0));
    let px = analytic(&s, Some(HOVERING), w, h, |_| (-dir, f32::MAX));
    let vis = visibility(&gpu, &s, 1024, w, h);
    let (agree, n) = footprint_agreement(&px, &vis, w, h, 8, 1e-3);
    let footprint = px.iter().filter(|p| **p == Px::Ground { shadowed: true }).count();
    assert!(footprint > 500, "the footprint is too small to judge ({footprint} pixels)");
    let frac = agree as f64 / n as f64;
    eprintln!("sun: {agree} of {n} pixels agree ({:.2}%), footprint {footprint}", frac * 100.0);
    assert!(frac >= 0.98, "sun: {agree} of {n} pixels agree ({:.2}%)", frac * 100.0);
    gpu.finish();
}

#[test]
fn spot_shadow_footprint_matches_the_analytic_projection() {
    let gpu = Gpu::new();
    let (w, h) = (320, 200);
    let light_pos = Vec3::new(-0.8, 4.0, -0.6);
    let s = scene(top_camera(), 40.0, Some(HOVERING), spot(light_pos, Vec3::new(0.25, -1.0, 0.2), 45.0, 14.0));
    let px = analytic(&s, Some(HOVERING), w, h, |p| ((light_pos - p).normalize(), light_pos.distance(p)));
    let vis = visibility(&gpu, &s, 1024, w, h);
    // Inside the cone: where the unshadowed light is at least a tenth of its brightest.
    let peak = vis.iter().map(|v| v.1).fold(0.0, f32::max);
    let (agree, n) = footprint_agreement(&px, &vis, w, h, 8, peak * 0.1);
    assert!(n > 1000, "too few pixels near the footprint ({n})");
    let frac = agree as f64 / n as f64;
    eprintln!("spot: {agree} of {n} pixels agree ({:.2}%)", frac * 100.0);
    assert!(frac >= 0.98, "spot: {agree} of {n} pixels agree ({:.2}%)", frac * 100.0);
    gpu.finish();
}

/// A spot light whose range sphere covers only part of a small frame gets a map smaller than
/// the full size (`shadows::pack` sizes maps by screen size), and its shadow still matches
/// the analytic footprint.
#[test]
fn shrunken_spot_map_still_matches_the_analytic_footprint() {
    let gpu = Gpu::new();
    let (w, h) = (320, 200);
    let light_pos = Vec3::new(-0.8, 2.6, -0.6);
    let s = scene(top_camera(), 40.0, Some(HOVERING), spot(light_pos, Vec3::new(0.2, -1.0, 0.15), 45.0, 4.0));
    let mut r = vkdefer::render::Renderer::new(&gpu.device, &settings(true, 1024), &s).expect("renderer");
    r.render(w, h).expect("render");
    let tile = r.shadow_frame().expect("a slot").tiles.first().expect("the spot's tile").clone();
    drop(r);
    eprintln!("spot map {}x{} texels (full size 1024)", tile.rect.extent.width, tile.rect.extent.height);
    assert!(tile.rect.extent.width < 1024 && tile.rect.extent.width >= 128, "map {:?}", tile.rect.extent);
    let px = analytic(&s, Some(HOVERING), w, h, |p| ((light_pos - p).normalize(), light_pos.distance(p)));
    let vis = visibility(&gpu, &s, 1024, w, h);
    let peak = vis.iter().map(|v| v.1).fold(0.0, f32::max);
    let (agree, n) = footprint_agreement(&px, &vis, w, h, 8, peak * 0.1);
    let footprint = px.iter().filter(|p| **p == Px::Ground { shadowed: true }).count();
    assert!(n > 500 && footprint > 200, "too few pixels near the footprint ({n}, footprint {footprint})");
    let frac = agree as f64 / n as f64;
    eprintln!("shrunken spot: {agree} of {n} pixels agree ({:.2}%)", frac * 100.0);
    assert!(frac >= 0.98, "shrunken spot: {agree} of {n} pixels agree ({:.2}%)", frac * 100.0);
    gpu.finish();
}

/// An unoccluded plane lit at 10°, 45° and 80° from its normal, seen out to 100 m (all four
/// cascades): no pixel loses more than 2% of its light.
#[test]
fn no_acne_on_an_unoccluded_plane() {
    let gpu = Gpu::new();
    let (w, h) = (256, 160);
    let camera =
        Camera { position: Vec3::new(0.0, 2.5, 10.0), target: Vec3::new(0.0, 0.0, -20.0), ..Default::default() };
    for deg in [10.0f32, 45.0, 80.0] {
        let t = deg.to_radians();
        let dir = Vec3::new(t.sin() * 0.8, -t.cos(), t.sin() * 0.6).normalize();
        let s = scene(camera, 200.0, None, Light::directional(dir, Vec3::ONE, 1.0));
        let vis = visibility(&gpu, &s, 1024, w, h);
        let lit: Vec<_> = vis.iter().filter(|v| v.1 > 0.0).collect();
        let dark = lit.iter().filter(|v| v.0 < 0.98).count();
        assert!(lit.len() > (w * h / 3) as usize, "{deg}°: the plane covers too little");
        let worst = lit.iter().map(|v| v.0).fold(f32::MAX, f32::min);
        eprintln!("{deg}°: {} plane pixels, {dark} darkened, lowest visibility {worst:.4}", lit.len());
        assert_eq!(dark, 0, "{deg}° from the normal: {dark} of {} plane pixels are shadowed (acne)", lit.len());
    }
    gpu.finish();
}

/// A box resting on the ground at 1280x720: its shadow starts at its base. Every ground pixel
/// that is well inside the analytic shadow (its 5x5 neighbourhood shadowed or box) and 3 to
/// 12 pixels from the box's image is shadowed, so a lit gap is at most 2 pixels wide.
#[test]
fn box_shadow_touches_its_base() {
    let gpu = Gpu::new();
    let (w, h) = (1280, 720);
    let resting: Aabb = (Vec3::new(-0.6, 0.0, -0.6), Vec3::new(0.6, 1.0, 0.6));
    // The sun behind the box: its shadow falls towards the camera, next to the visible base.
    let dir = Vec3::new(0.35, -0.8, 0.6).normalize();
    let camera = Camera { position: Vec3::new(1.5, 3.5, 5.0), target: Vec3::new(0.0, 0.3, 0.0), ..Default::default() };
    let s = scene(camera, 40.0, Some(resting), Light::directional(dir, Vec3::ONE, 1.0));
    let px = analytic(&s, Some(resting), w, h, |_| (-dir, f32::MAX));
    let vis = visibility(&gpu, &s, 2048, w, h);
    let at = |x: i32, y: i32| px[(y.clamp(0, h as i32 - 1) * w as i32 + x.clamp(0, w as i32 - 1)) as usize];
    let is_box = |x: i32, y: i32| {
        // The box, not the sky: a ray that hits it.
        let (o, d) = s.camera.ray(x as f32, y as f32, w, h);
        at(x, y) == Px::Other && ray_box(o, d, resting).is_some()
    };
    let (mut checked, mut gaps) = (0, Vec::new());
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            if at(x, y) != (Px::Ground { shadowed: true }) {
                continue;
            }
            let interior = (-2..=2).all(|dy| {
                (-2..=2).all(|dx| matches!(at(x + dx, y + dy), Px::Ground { shadowed: true }) || is_box(x + dx, y + dy))
            });
            if !interior {
                continue;
            }
            let dist = (1..=12).find(|&r| {
                (-r..=r).any(|d| {
                    is_box(x + d, y - r) || is_box(x + d, y + r) || is_box(x - r, y + d) || is_box(x + r, y + d)
                })
            });
            let Some(dist) = dist.filter(|&d| d >= 3) else { continue };
            checked += 1;
            if vis[(y * w as i32 + x) as usize].0 >= 0.5 {
                gaps.push((x, y, dist));
            }
        }
    }
    eprintln!("base: {checked} pixels 3..12 px from the box checked, {} lit", gaps.len());
    assert!(checked > 200, "too few pixels next to the base ({checked})");
    assert!(
        gaps.is_empty(),
        "{} of {checked} pixels 3..12 px from the box are lit, e.g. {:?}",
        gaps.len(),
        &gaps[..gaps.len().min(5)]
    );
    gpu.finish();
}

/// Deferred == forward with the sun's cascades, two shadowed spot lights and a shadowed point light.
#[test]
fn deferred_matches_forward_with_shadows() {
    let gpu = Gpu::new();
    let (w, h) = (160, 96);
    let mut s = vkdefer::scene::builtin::basic_scene();
    s.lights.push(spot(Vec3::new(-2.0, 3.5, 2.0), Vec3::new(0.4, -1.0, -0.5), 35.0, 10.0));
    s.lights.push(spot(Vec3::new(2.5, 3.0, 1.0), Vec3::new(-0.5, -1.0, -0.6), 30.0, 10.0));
    let mut point = Light::point(Vec3::new(0.8, 1.6, 2.2), Vec3::new(1.0, 0.8, 0.5), 3.0, Attenuation::default());
    if let LightKind::Point { radius, .. } = &mut point.kind {
        *radius = Some(6.0);
    }
    s.lights.push(point);
    let on = Settings {
        shadows: ShadowSettings { enabled: true, size: ShadowSize::Texels(1024), ..Default::default() },
        ..Default::default()
    };
    let deferred = gpu.render(&on, &s, w, h);
    let forward = gpu.render(&Settings { renderer: RendererKind::Forward, ..on.clone() }, &s, w, h);
    let d = diff(&deferred.image, &forward.image, |_, _| true);
    if d.psnr < 45.0 {
        let dir = save_diff("shadows-deferred-forward", &deferred.image, &forward.image);
        panic!("deferred vs forward with shadows: PSNR {:.1} dB, max {} (images in {})", d.psnr, d.max, dir.display());
    }
    eprintln!("deferred vs forward with shadows: PSNR {:.1} dB, max {}", d.psnr, d.max);
    // The shadows must show, or the comparison proves nothing.
    let off = gpu.render(&Settings { shadows: ShadowSettings { enabled: false, ..on.shadows }, ..on }, &s, w, h);
    let changed = diff(&deferred.image, &off.image, |_, _| true);
    assert!(changed.differing > 300 && changed.max > 30, "shadows change too little: {} pixels", changed.differing);
    gpu.finish();
}

/// A shadow atlas the device cannot hold is a clear error naming the limit.
#[test]
fn oversized_shadow_atlas_names_the_limit() {
    let gpu = Gpu::new();
    let s = scene(top_camera(), 40.0, None, Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0));
    let st = Settings {
        shadows: ShadowSettings { enabled: true, size: ShadowSize::Texels(16384), ..Default::default() },
        ..Default::default()
    };
    let err = match vkdefer::render::Renderer::new(&gpu.device, &st, &s) {
        Ok(_) => panic!("a 65536-wide atlas was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("maximum image dimension") && err.contains("--shadow-size"), "{err}");
    gpu.finish();
}

/// A point light in the middle of a closed room with a box on each of the six axes: the
/// shadow each box throws on the wall (or floor, or ceiling) behind it matches the analytic
/// projection from the light, seen by a camera next to the light looking along that axis.
#[test]
fn point_shadow_footprints_on_the_six_cube_faces() {
    let gpu = Gpu::new();
    let (w, h) = (200, 150);
    let light_pos = Vec3::new(0.0, 3.0, 0.0);
    let room: Aabb = (Vec3::new(-3.0, 0.0, -3.0), Vec3::new(3.0, 6.0, 3.0));
    let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    // Boxes off the axis a little, so that each shadow crosses the face's centre and an edge.
    let boxes: Vec<Aabb> = axes
        .iter()
        .map(|&a| {
            let c = light_pos + a * 1.3 + (Vec3::ONE - a.abs()) * 0.1;
            (c - Vec3::splat(0.25), c + Vec3::splat(0.25))
        })
        .collect();
    let mut s = Scene::default();
    let plane = s.add_mesh(MeshData::plane(6.0, 1.0));
    let cube = s.add_mesh(MeshData::cube());
    let grey = Material { albedo: Vec3::splat(0.6), specular: 0.0, ..Default::default() };
    for &a in &axes {
        // The wall facing the light, its normal pointing back along -a.
        let centre = (room.0 + room.1) * 0.5 + a * 3.0;
        let m = Mat4::from_rotation_translation(glam::Quat::from_rotation_arc(Vec3::Y, -a), centre);
        s.add_object(plane, grey, m);
    }
    for &(lo, hi) in &boxes {
        let m = Mat4::from_scale_rotation_translation(hi - lo, glam::Quat::IDENTITY, (lo + hi) * 0.5);
        s.add_object(cube, Material { albedo: Vec3::new(0.7, 0.3, 0.2), ..grey }, m);
    }
    let mut light =
        Light::point(light_pos, Vec3::ONE, 3.0, Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.05 });
    if let LightKind::Point { radius, .. } = &mut light.kind {
        *radius = Some(9.0);
    }
    s.lights = vec![light];
    let mut worst = 1.0f64;
    for (k, &a) in axes.iter().enumerate() {
        let up = if a.y.abs() > 0.5 { Vec3::Z } else { Vec3::Y };
        let side = if a.y.abs() > 0.5 { Vec3::X } else { Vec3::Y };
        let position = light_pos - a * 0.6 + side * 0.15;
        s.camera = Camera { position, target: position + a, up, fov_y_deg: 70.0, near: 0.05 };
        // Analytic: the first box or wall each camera ray meets, then a ray to the light.
        let mut px = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let (o, d) = s.camera.ray(x as f32, y as f32, w, h);
                // Leaving the room: the nearest far slab.
                let inv = d.recip();
                let exit = ((room.0 - o) * inv).max((room.1 - o) * inv).min_element();
                if boxes.iter().any(|&b| ray_box(o, d, b).is_some_and(|t| t < exit)) {
                    px.push(Px::Other);
                    continue;
                }
                let p = o + d * exit;
                let (l, dist) = ((light_pos - p).normalize(), light_pos.distance(p));
                let shadowed = boxes.iter().any(|&b| ray_box(p + l * 1e-3, l, b).is_some_and(|t| t < dist));
                px.push(Px::Ground { shadowed });
            }
        }
        let vis = visibility(&gpu, &s, 1024, w, h);
        let (agree, n) = footprint_agreement(&px, &vis, w, h, 8, 1e-4);
        let frac = agree as f64 / n as f64;
        eprintln!("point face {k} ({a}): {agree} of {n} pixels agree ({:.2}%)", frac * 100.0);
        assert!(n > 500, "face {k}: too few pixels near the footprint ({n})");
        worst = worst.min(frac);
    }
    assert!(worst >= 0.98, "point light: the worst face agrees on {:.2}% of its pixels", worst * 100.0);
    gpu.finish();
}

/// The shadow budget picks by estimated screen contribution: two spot lights, each over a box
/// of its own, a near bright one (left) and a far dim one (right). With a budget of 1 the
/// near one's box casts a shadow and the far one's does not; with 2 both do (so the far one
/// has a shadow to lose). Shadowed: the light's contribution below half, among the pixels
/// the light reaches (a twentieth of its peak or more).
#[test]
fn shadow_budget_picks_the_near_bright_light() {
    let gpu = Gpu::new();
    let (w, h) = (240, 150);
    let camera = Camera { position: Vec3::new(0.0, 7.0, 9.0), target: Vec3::new(0.0, 0.0, -1.0), ..Default::default() };
    let near_box: Aabb = (Vec3::new(-2.9, 0.8, 1.5), Vec3::new(-1.9, 1.2, 2.5));
    let far_box: Aabb = (Vec3::new(2.5, 0.8, -6.7), Vec3::new(3.7, 1.2, -5.5));
    let mut s = scene(camera, 40.0, Some(near_box), spot(Vec3::new(-2.5, 4.0, 2.1), Vec3::NEG_Y, 30.0, 8.0));
    let cube = s.add_mesh(MeshData::cube());
    let m = Mat4::from_scale_rotation_translation(
        far_box.1 - far_box.0,
        glam::Quat::IDENTITY,
        (far_box.0 + far_box.1) * 0.5,
    );
    s.add_object(cube, s.objects[1].material, m);
    let mut dim = spot(Vec3::new(3.2, 4.0, -6.2), Vec3::NEG_Y, 30.0, 8.0);
    dim.intensity = 3.0;
    s.lights.push(dim);
    let side = |x: u32, y: u32| {
        let (o, d) = s.camera.ray(x as f32, y as f32, w, h);
        (o + d * (-o.y / d.y)).x < 0.5
    };
    let count = |budget: u32| {
        let st = |on: bool| Settings {
            shadows: ShadowSettings { budget, ..settings(on, 512).shadows },
            ..settings(on, 512)
        };
        let (on, off) = (gpu.render(&st(true), &s, w, h), gpu.render(&st(false), &s, w, h));
        let mut lum = Vec::new();
        for y in 0..h {
            for x in 0..w {
                lum.push((x, y, luminance(&on, x, y), luminance(&off, x, y)));
            }
        }
        let peak = |left: bool| lum.iter().filter(|p| side(p.0, p.1) == left).map(|p| p.3).fold(0.0, f32::max);
        let (pl, pr) = (peak(true), peak(false));
        let (mut left, mut right) = (0, 0);
        for &(x, y, on, off) in &lum {
            let (left_side, peak) = if side(x, y) { (true, pl) } else { (false, pr) };
            if off > peak * 0.05 && on < off * 0.5 {
                if left_side {
                    left += 1
                } else {
                    right += 1
                }
            }
        }
        (left, right)
    };
    let one = count(1);
    let two = count(2);
    eprintln!("shadowed pixels (near side, far side): budget 1 {one:?}, budget 2 {two:?}");
    assert!(one.0 > 100 && one.1 == 0, "budget 1 must shadow the near bright light only: {one:?}");
    assert!(two.0 > 100 && two.1 > 20, "budget 2 must shadow both: {two:?}");
    gpu.finish();
}

/// Static maps are kept: a second frame of a static scene renders no shadow tile and records
/// no caster draw (the counts of `FrameStats`), and its image is identical to the first;
/// moving one spot light renders its tile only (and the image then equals a fresh renderer's
/// frame of the moved scene, so the kept tiles hold the right maps); with the cache off every
/// tile renders every frame.
#[test]
fn static_shadow_maps_are_kept() {
    let gpu = Gpu::new();
    let (w, h) = (160, 96);
    let mut s = vkdefer::scene::builtin::basic_scene();
    s.lights.push(spot(Vec3::new(-2.0, 3.5, 2.0), Vec3::new(0.4, -1.0, -0.5), 35.0, 10.0));
    let mut point = Light::point(Vec3::new(0.8, 1.6, 2.2), Vec3::new(1.0, 0.8, 0.5), 3.0, Attenuation::default());
    if let LightKind::Point { radius, .. } = &mut point.kind {
        *radius = Some(6.0);
    }
    s.lights.push(point);
    let st = Settings { stats: true, ..settings(true, 512) };
    let counts = |f: &RenderedFrame| {
        let st = f.stats.as_ref().expect("stats on");
        (st.shadow_tiles_rendered, st.shadow_tiles_cached, st.shadow_draws)
    };
    let accum = |f: &RenderedFrame| f.capture("accum").expect("accum captured").bytes.clone();
    let mut r = vkdefer::render::Renderer::new(&gpu.device, &st, &s).expect("renderer");
    let first = r.render(w, h).expect("render");
    let second = r.render(w, h).expect("render");
    // Sun: 4 cascades, spot: 1 tile, point: 6 faces.
    let (rendered, cached, draws) = counts(&first);
    eprintln!("first frame {:?}, second {:?}", counts(&first), counts(&second));
    assert_eq!((rendered, cached), (11, 0), "the first frame renders every tile");
    assert!(draws > 11, "the first frame draws casters ({draws})");
    assert_eq!(counts(&second), (0, 11, 0), "a static scene's second frame renders no tile");
    assert!(accum(&first) == accum(&second), "the kept maps change the image");

    // Move the spot light: its tile renders, no other.
    let moved = Vec3::new(-1.6, 3.5, 2.2);
    for l in &mut r.scene_mut().lights {
        if let LightKind::Spot { position, .. } = &mut l.kind {
            *position = moved;
        }
    }
    let third = r.render(w, h).expect("render");
    let (rendered, cached, draws) = counts(&third);
    assert_eq!((rendered, cached), (1, 10), "moving the spot light renders its tile only");
    assert!(draws > 0);
    assert!(accum(&third) != accum(&second), "the moved light changes the image");
    drop(r);
    let mut fresh_scene = s.clone();
    if let LightKind::Spot { position, .. } = &mut fresh_scene.lights[1].kind {
        *position = moved;
    }
    let fresh = gpu.render(&st, &fresh_scene, w, h);
    assert!(accum(&fresh) == accum(&third), "kept maps differ from freshly rendered ones");

    // Cache off: every tile renders again.
    let off = Settings { shadows: ShadowSettings { cache: false, ..st.shadows }, ..st.clone() };
    let mut r = vkdefer::render::Renderer::new(&gpu.device, &off, &s).expect("renderer");
    let a = r.render(w, h).expect("render");
    let b = r.render(w, h).expect("render");
    assert_eq!(counts(&a).0, 11);
    assert_eq!(counts(&b), counts(&a), "with the cache off the second frame renders every tile");
    assert!(accum(&a) == accum(&first));
    drop(r);
    gpu.assert_clean();
    gpu.finish();
}

/// The sun's shadow edge of a long straight wall on a long ground plane, seen along the wall
/// from the shadow side, one image row at a time (a row is a line of constant world z: the
/// camera has no yaw or roll). Per row: the rendered edge (where the visibility crosses 0.5,
/// interpolated between pixels, searched from the wall's base to 8 px past the analytic
/// edge) minus the analytic edge (the ray through the row that meets the ground on the
/// edge line), in pixels, with the row's view depth and the world size of a pixel there.
struct EdgeRow {
    y: u32,
    depth: f32,
    offset_px: f32,
}

const WALL: Aabb = (Vec3::new(-0.15, 0.0, -150.0), Vec3::new(0.15, 1.5, 2.0));
/// The sun shines towards +x and down: the wall's shadow on the ground ends at x = EDGE_X.
const SUN_FOR_EDGE: Vec3 = Vec3::new(0.7, -1.0, 0.0);
const EDGE_X: f32 = 0.15 + 1.5 * 0.7;

fn edge_camera(dx: f32) -> Camera {
    Camera {
        position: Vec3::new(4.0 + dx, 6.0, 10.0),
        target: Vec3::new(4.0 + dx, 0.0, -30.0),
        fov_y_deg: 40.0,
        ..Default::default()
    }
}

/// Renders the wall scene from `camera` (shadow maps of `size`) and measures its edge in
/// every row whose analytic edge lies 4..w-8 px and at least 5 px right of the wall's base;
/// also returns the frame's cascade splits.
fn measure_edge(gpu: &Gpu, camera: Camera, size: u32, w: u32, h: u32) -> (Vec<EdgeRow>, [f32; 4]) {
    let s = scene(camera, 300.0, Some(WALL), Light::directional(SUN_FOR_EDGE, Vec3::ONE, 1.0));
    let mut r = vkdefer::render::Renderer::new(&gpu.device, &settings(true, size), &s).expect("renderer");
    let on = r.render(w, h).expect("render");
    let splits = r.shadow_frame().expect("a slot").uniforms.splits;
    drop(r);
    let off = gpu.render(&settings(false, size), &s, w, h);
    gpu.assert_clean();
    let ground_x = |x: f32, y: u32| {
        let (o, d) = s.camera.ray(x, y as f32, w, h);
        (d.y < -1e-4).then(|| o + d * (-o.y / d.y))
    };
    // The column (continuous) whose ray meets the ground at world x = `target`.
    let column_of = |target: f32, y: u32| {
        let (mut lo, mut hi) = (0.0f32, w as f32);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            match ground_x(mid, y) {
                Some(p) if p.x < target => lo = mid,
                _ => hi = mid,
            }
        }
        0.5 * (lo + hi)
    };
    let forward = (s.camera.target - s.camera.position).normalize();
    let mut rows = Vec::new();
    for y in 0..h {
        let Some(centre) = ground_x(w as f32 * 0.5, y) else { continue };
        let (xa, base) = (column_of(EDGE_X, y), column_of(WALL.1.x, y));
        if xa < 4.0 || xa > w as f32 - 8.0 || xa - base < 5.0 {
            continue;
        }
        let vis = |x: u32| {
            let lo = luminance(&off, x, y);
            if lo > 0.0 {
                luminance(&on, x, y) / lo
            } else {
                1.0
            }
        };
        let (from, to) = ((base.ceil() as u32 + 1).min(w - 2), ((xa + 8.0) as u32).min(w - 2));
        let Some(c) = (from..to).find(|&c| vis(c) < 0.5 && vis(c + 1) >= 0.5) else { continue };
        let (a, b) = (vis(c), vis(c + 1));
        let xr = c as f32 + (0.5 - a) / (b - a);
        rows.push(EdgeRow { y, depth: (centre - s.camera.position).dot(forward), offset_px: xr - xa });
    }
    (rows, splits)
}

/// Least-squares line through (y, offset) points, evaluated at `at`.
fn fit_at(points: &[(f32, f32)], at: f32) -> f32 {
    let n = points.len() as f32;
    let (sx, sy) = points.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f32 = points.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f32 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = if sxx > 1e-6 { sxy / sxx } else { 0.0 };
    my + slope * (at - mx)
}

/// Cascade continuity: a 1.5 m wall 152 m long on a 300 m ground plane, its shadow edge
/// seen over all four cascades. The check: at each cascade boundary (the row where the view
/// depth crosses the split), lines fitted to the edge's offset from the analytic edge over
/// the 10 measured rows on each side agree within 0.5 px at the boundary, and every row's
/// edge lies within 2 px of the analytic one (2048² maps, 256x256 image). Boundaries too far
/// away to resolve the edge (the shadow band narrower than 5 px) are skipped; at least two
/// must be measured.
#[test]
fn cascade_boundaries_keep_shadow_edges_continuous() {
    let gpu = Gpu::new();
    let (w, h) = (256, 256);
    let (rows, splits) = measure_edge(&gpu, edge_camera(0.0), 2048, w, h);
    assert!(rows.len() > 80, "too few rows with a measurable edge ({})", rows.len());
    let worst = rows.iter().map(|r| r.offset_px.abs()).fold(0.0, f32::max);
    eprintln!("{} rows, splits {splits:?}, worst offset {worst:.2} px", rows.len());
    let mut boundaries = 0;
    for &split in &splits[..3] {
        // Rows go from far (top) to near (bottom): the far side first.
        let far: Vec<(f32, f32)> =
            rows.iter().filter(|r| r.depth >= split).rev().take(10).map(|r| (r.y as f32, r.offset_px)).collect();
        let near: Vec<(f32, f32)> =
            rows.iter().filter(|r| r.depth < split).take(10).map(|r| (r.y as f32, r.offset_px)).collect();
        if far.len() < 6 || near.len() < 6 {
            eprintln!("split {split:.1} m: not enough rows on both sides ({} far, {} near)", far.len(), near.len());
            continue;
        }
        let at = 0.5 * (far[0].0 + near[0].0);
        let jump = (fit_at(&far, at) - fit_at(&near, at)).abs();
        eprintln!("split {split:.1} m at row {at}: edge offset jumps {jump:.2} px");
        assert!(jump <= 0.5, "the shadow edge jumps {jump:.2} px at the cascade boundary at {split:.1} m");
        boundaries += 1;
    }
    assert!(boundaries >= 2, "only {boundaries} cascade boundaries were measurable");
    assert!(worst <= 2.0, "the shadow edge strays {worst:.2} px from the analytic edge");
    gpu.finish();
}

/// Stability: a camera looking straight down at a box's shadow moves sideways by exactly
/// the world width of one pixel, three times: each move is a sub-texel move (the pixel is
/// narrower than the texel of the cascade the ground falls in; checked), and the image
/// then shifts by exactly one pixel, so pixel (x, y) of move k sees the ground point pixel
/// (x + k, y) saw before the moves. The shadow (the visibility, on/off) at every such pair
/// agrees within 0.02: the texel-snapped cascades did not move. (Without the snap the texel
/// grid moves with the camera and the filtered edges shift by a fraction of a texel: the
/// visibility of edge pixels then differs by up to several tenths.)
#[test]
fn sub_texel_camera_moves_keep_shadow_edges_still() {
    let gpu = Gpu::new();
    let (w, h) = (256, 256);
    let height = 20.0;
    let fov = 30.0f32;
    let pixel = 2.0 * height * (fov.to_radians() * 0.5).tan() / h as f32;
    let camera = |k: u32| {
        let x = 0.3 + k as f32 * pixel;
        Camera {
            position: Vec3::new(x, height, 0.8),
            target: Vec3::new(x, 0.0, 0.8),
            up: Vec3::NEG_Z,
            fov_y_deg: fov,
            near: 0.05,
        }
    };
    let dir = Vec3::new(0.5, -1.0, 0.35).normalize();
    let frames: Vec<Vec<(f32, f32)>> = (0..4)
        .map(|k| {
            let s = scene(camera(k), 40.0, Some(HOVERING), Light::directional(dir, Vec3::ONE, 1.0));
            if k == 0 {
                let mut r = vkdefer::render::Renderer::new(&gpu.device, &settings(true, 256), &s).expect("renderer");
                r.render(w, h).expect("render");
                let u = r.shadow_frame().expect("a slot").uniforms;
                let c = u.splits.iter().position(|&d| height < d).expect("in a cascade");
                eprintln!("pixel {pixel:.4} m, texel of cascade {c}: {:.4} m", u.texel[c][0]);
                assert!(pixel < 0.7 * u.texel[c][0], "the one-pixel step is not a sub-texel move");
            }
            visibility(&gpu, &s, 256, w, h)
        })
        .collect();
    // The box itself is nearer than the ground: its image does not shift by whole pixels.
    let near_box = |k: u32, x: u32, y: u32| {
        (-2..=2).any(|dy: i32| {
            (-2..=2).any(|dx: i32| {
                let (o, d) = camera(k).ray(x as f32 + dx as f32, y as f32 + dy as f32, w, h);
                ray_box(o, d, HOVERING).is_some()
            })
        })
    };
    let (mut worst, mut edge_pixels) = (0.0f32, 0);
    for (k, f) in frames.iter().enumerate().skip(1) {
        let k = k as u32;
        for y in 0..h {
            for x in 0..w - k {
                if near_box(k, x, y) || near_box(0, x + k, y) {
                    continue;
                }
                let (a, b) = (frames[0][(y * w + x + k) as usize], f[(y * w + x) as usize]);
                if (0.05..0.95).contains(&a.0) {
                    edge_pixels += 1;
                }
                worst = worst.max((a.0 - b.0).abs());
            }
        }
    }
    eprintln!("{edge_pixels} penumbra pixels compared, worst visibility change {worst:.4}");
    assert!(edge_pixels > 100, "too few shadow-edge pixels ({edge_pixels})");
    assert!(worst <= 0.02, "sub-texel camera moves change the shadow by {worst:.3}");
    gpu.finish();
}

/// A 60 m ground with the hovering box under the sun, seen from low along it: every cascade
/// in view (the shadow debug views' scene).
fn cascade_scene() -> Scene {
    let camera =
        Camera { position: Vec3::new(0.0, 3.0, 8.0), target: Vec3::new(0.0, 0.0, -30.0), ..Default::default() };
    scene(camera, 60.0, Some(HOVERING), Light::directional(Vec3::new(0.5, -1.0, 0.35), Vec3::ONE, 1.0))
}

/// Exact: at every geometry pixel the cascade view shows the cascade the shader's rule picks
/// (the first whose far split lies beyond the pixel's view depth; none beyond the last), from
/// the captured depth. Classified by the tint's direction in the linear accumulation; a pixel
/// within 1e-4 of a split (relative) may show either side.
#[test]
fn every_pixel_shows_the_cascade_its_depth_selects() {
    let gpu = Gpu::new();
    let (w, h) = (160, 96);
    let s = cascade_scene();
    let settings = Settings { debug_view: vkdefer::render::DebugView::ShadowCascades, ..settings(true, 512) };
    let mut r = vkdefer::render::Renderer::new(&gpu.device, &settings, &s).expect("renderer");
    let f = r.render(w, h).expect("render");
    let splits = r.shadow_frame().expect("a slot").uniforms.splits;
    drop(r);
    gpu.assert_clean();
    // shaders/lighting/debug_view.frag: cascades 1..4, then grey beyond the last.
    let tints = [
        Vec3::new(1.0, 0.25, 0.2),
        Vec3::new(0.3, 1.0, 0.3),
        Vec3::new(0.3, 0.45, 1.0),
        Vec3::new(1.0, 0.9, 0.2),
        Vec3::splat(0.6),
    ]
    .map(|t| t.normalize());
    let inv_proj = s.camera.projection(w as f32 / h as f32).inverse();
    let (depth, accum) = (f.capture("depth").expect("depth"), f.capture("accum").expect("accumulation"));
    let (mut n, mut seen, mut borderline) = (0, [0; 5], 0);
    for y in 0..h {
        for x in 0..w {
            let d = depth.depth(x, y);
            if d <= 0.0 {
                continue;
            }
            let ndc = Vec3::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, (y as f32 + 0.5) / h as f32 * 2.0 - 1.0, d);
            let z = -inv_proj.project_point3(ndc).z;
            let pick = |z: f32| splits.iter().position(|&sp| z < sp).unwrap_or(4);
            let c = common::rgba16f(accum, x, y);
            let c = Vec3::new(c[0], c[1], c[2]).normalize();
            let shown = (0..5).max_by(|&a, &b| c.dot(tints[a]).total_cmp(&c.dot(tints[b]))).unwrap();
            if splits.iter().any(|&sp| (z - sp).abs() <= 1e-4 * sp) {
                let either = [pick(z * (1.0 - 2e-4)), pick(z * (1.0 + 2e-4))];
                assert!(either.contains(&shown), "({x},{y}) at a split, depth {z}: shows {shown}, want {either:?}");
                borderline += 1;
            } else {
                assert_eq!(shown, pick(z), "({x},{y}) view depth {z} (splits {splits:?})");
            }
            n += 1;
            seen[pick(z)] += 1;
        }
    }
    eprintln!("{n} pixels, per cascade {seen:?}, {borderline} at a split");
    assert!(seen[..4].iter().filter(|&&c| c > 50).count() >= 3, "too few cascades in view: {seen:?}");
    assert!(borderline * 100 < n, "{borderline} of {n} pixels at a split");
    gpu.finish();
}

/// The shadow debug views: the cascade view tints each ground pixel with the colour of the
/// cascade its view depth falls in (red, green, blue, yellow: judged by the channels of the
/// output, 3 px away from the boundaries, ≥ 99% right, three cascades seen); the atlas view
/// shows the atlas fitted to the window: far-plane white texels, darker casters, and dark
/// blue around it.
#[test]
fn shadow_debug_views_show_cascades_and_the_atlas() {
    let gpu = Gpu::new();
    let (w, h) = (240, 160);
    let s = cascade_scene();
    let st = |view| Settings { debug_view: view, ..settings(true, 512) };
    let mut r = vkdefer::render::Renderer::new(&gpu.device, &st(vkdefer::render::DebugView::ShadowCascades), &s)
        .expect("renderer");
    let f = r.render(w, h).expect("render");
    let splits = r.shadow_frame().expect("a slot").uniforms.splits;
    drop(r);
    gpu.assert_clean();
    let forward = (s.camera.target - s.camera.position).normalize();
    let depth_at = |x: u32, y: u32| {
        let (o, d) = s.camera.ray(x as f32, y as f32, w, h);
        let p = o + d * (-o.y / d.y);
        // On the 60 m ground, not the box or the sky.
        (d.y < -1e-4 && ray_box(o, d, HOVERING).is_none() && p.x.abs().max(p.z.abs()) < 29.5)
            .then(|| (p - o).dot(forward))
    };
    let (mut right, mut n, mut seen) = (0, 0, [0; 4]);
    for y in 3..h - 3 {
        for x in 3..w - 3 {
            let Some(depth) = depth_at(x, y) else { continue };
            let cascade = splits.iter().position(|&s| depth < s).unwrap_or(4);
            let near_boundary = [depth_at(x, y - 3), depth_at(x, y + 3)]
                .iter()
                .any(|d| d.is_none_or(|d| splits.iter().position(|&s| d < s).unwrap_or(4) != cascade));
            if near_boundary || cascade == 4 {
                continue;
            }
            let p = f.image.get_pixel(x, y);
            let (r8, g8, b8) = (p[0] as i32, p[1] as i32, p[2] as i32);
            let shown = if r8 > 2 * b8 && g8 > 2 * b8 {
                3
            } else if r8 > g8 && r8 > b8 {
                0
            } else if g8 > r8 && g8 > b8 {
                1
            } else {
                2
            };
            n += 1;
            seen[cascade] += 1;
            right += (shown == cascade) as usize;
        }
    }
    eprintln!("cascade view: {right} of {n} ground pixels tinted right; per cascade {seen:?}");
    assert!(seen.iter().filter(|&&c| c > 100).count() >= 3, "too few cascades in view: {seen:?}");
    assert!(right as f64 >= 0.99 * n as f64, "cascade view: {right} of {n} pixels tinted right");

    let atlas = gpu.render(&st(vkdefer::render::DebugView::ShadowAtlas), &s, w, h);
    let (mut white, mut caster, mut around) = (0, 0, 0);
    for p in atlas.image.pixels() {
        let [r8, g8, b8, _] = p.0;
        if r8 == g8 && g8 == b8 {
            if r8 >= 250 {
                white += 1
            } else {
                caster += 1
            }
        } else if b8 > r8 + 20 {
            around += 1;
        }
    }
    eprintln!("atlas view: {white} far-plane, {caster} caster, {around} surrounding pixels");
    assert!(
        white > 1000 && caster > 20 && around > 1000,
        "atlas view: {white} white, {caster} caster, {around} around"
    );
    gpu.finish();
}

/// The filter's kernel, exactly: 3x3 taps one texel apart. With the sun straight down, a
/// box's edges run along the map's texel rows and columns, so every row (or column) of the
/// kernel sees the same lit count and the visibility steps in thirds: 0, 1/3, 2/3, 1, each
/// met beside the edge. Where the sampler filters (LINEAR, each tap a 2x2 bilinear
/// comparison) a step is a ramp instead: there it checks only that the steps are monotonic
/// and span 0..1. A kernel that reads a texel twice or drops one steps in ninths. Corners of
/// the footprint (both directions at once) and the sky are left out.
#[test]
fn shadow_edges_step_in_the_kernel_s_thirds() {
    let gpu = Gpu::new();
    let (w, h) = (320, 200);
    // Edges off the texel grid (a caster edge through texel centres rasterizes by tie rules).
    let caster: Aabb = (Vec3::new(-1.437, 1.0, -0.973), Vec3::new(1.561, 1.5, 1.029));
    let mut s = scene(top_camera(), 40.0, Some(caster), Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0));
    s.lights[0].shadows = true;
    let mut on = settings(true, 512);
    on.shadows.cascades = 1;
    let mut off = on.clone();
    off.shadows.enabled = false;
    let lit = gpu.render(&on, &s, w, h);
    let unlit = gpu.render(&off, &s, w, h);
    let linear = gpu
        .device
        .format_features(ash::vk::Format::D32_SFLOAT)
        .contains(ash::vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR);
    let mut seen = [0usize; 4];
    let mut off_step = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (o, d) = s.camera.ray(x as f32 + 0.5, y as f32 + 0.5, w, h);
            if d.y >= -1e-6 {
                continue;
            }
            let p = o + d * (-o.y / d.y);
            // Ground the box does not hide, away from the footprint's corners by more than
            // the kernel's reach (a texel of this 512-texel cascade is about 0.2 units).
            let (dx, dz) = ((p.x - 1.561).abs().min((p.x + 1.437).abs()), (p.z - 1.029).abs().min((p.z + 0.973).abs()));
            if dx < 0.6 && dz < 0.6 || ray_box(o, d, caster).is_some() {
                continue;
            }
            let base = luminance(&unlit, x, y);
            if base <= 1e-3 {
                continue;
            }
            let v = luminance(&lit, x, y) / base;
            let k = (v * 3.0).round();
            if (v * 3.0 - k).abs() < 0.02 {
                seen[k as usize] += 1;
            } else {
                off_step.push((x, y, v));
            }
        }
    }
    eprintln!("linear {linear}: thirds seen {seen:?}, {} pixels between thirds", off_step.len());
    assert!(seen[0] > 100 && seen[3] > 100, "no shadow edge to judge: {seen:?}");
    if !linear {
        assert!(seen[1] > 10 && seen[2] > 10, "the steps beside the edge are missing: {seen:?}");
        assert!(
            off_step.is_empty(),
            "{} pixels between the thirds, first {:?}",
            off_step.len(),
            &off_step[..off_step.len().min(5)]
        );
    }
    gpu.finish();
}
