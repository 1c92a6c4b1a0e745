//! Spot-light cookies (projected textures): a checker cookie projects a checker onto a wall
//! facing the spot at the pixels the analytic projection predicts, and deferred (every
//! light-volume method, translucent surfaces included) == forward with a cookie.
//!
//! The cookie's effect is read from the HDR accumulation: the scene renders with and without
//! the cookie (no ambient light, one spot light), and the ratio of the two is the cookie's
//! value at the pixel's wall point (1 in a white cell, 0 in a black one).

mod common;
use common::{diff, rgba16f, save_diff, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::{LightVolumes, RenderedFrame, RendererKind, Settings};
use vkdefer::scene::{Attenuation, Camera, Cookie, Light, LightKind, Material, MeshData, Scene, TextureData};

/// Cells of the checker per side.
const CELLS: u32 = 4;
const POSITION: Vec3 = Vec3::new(0.0, 1.5, 4.0);
const OUTER_DEG: f32 = 30.0;

/// A 256² black-and-white checker of CELLS² cells, white in the top-left cell.
fn checker() -> TextureData {
    let size = 256;
    let mut rgba = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let white = (x * CELLS / size + y * CELLS / size).is_multiple_of(2);
            let c = if white { 255 } else { 0 };
            rgba.extend([c, c, c, 255]);
        }
    }
    TextureData { name: "checker cookie".into(), width: size, height: size, rgba, srgb: true }
}

/// A wall in the plane z = 0 facing +Z, lit by a spot light at POSITION shining along -Z
/// (with the checker cookie or without), seen by a camera in front of it.
fn scene(cookie: bool) -> Scene {
    let camera = Camera { position: Vec3::new(0.6, 1.9, 6.5), target: Vec3::new(0.0, 1.5, 0.0), ..Default::default() };
    let mut s = Scene { camera, ambient: Vec3::ZERO, background: Vec3::ZERO, ..Default::default() };
    let plane = s.add_mesh(MeshData::plane(12.0, 1.0));
    let grey = Material { albedo: Vec3::splat(0.7), specular: 0.0, ..Default::default() };
    let wall = Mat4::from_rotation_translation(Quat::from_rotation_arc(Vec3::Y, Vec3::Z), Vec3::new(0.0, 1.5, 0.0));
    s.add_object(plane, grey, wall);
    s.lights.push(Light {
        kind: LightKind::Spot {
            position: POSITION,
            direction: Vec3::NEG_Z,
            attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.02 },
            radius: Some(10.0),
            inner_deg: OUTER_DEG * 0.9,
            outer_deg: OUTER_DEG,
            exponent: None,
        },
        color: Vec3::ONE,
        intensity: 4.0,
        shadows: true,
    });
    if cookie {
        s.cookies.push(Cookie { light: 0, image: checker() });
    }
    s
}

fn luminance(f: &RenderedFrame, x: u32, y: u32) -> f32 {
    let c = rgba16f(f.capture("accum").expect("accum captured"), x, y);
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// The cookie's analytic value at wall point `p`: its place in the image under the spot's
/// projection (right = +X, up = +Y for a light along -Z, over tan(outer)), and whether it is
/// at least `margin` (in image units) from a cell edge.
fn analytic(p: Vec3, margin: f32) -> Option<bool> {
    let q = p - POSITION;
    let z = -q.z;
    let t = OUTER_DEG.to_radians().tan();
    let (s, u) = (q.x / (z * t) * 0.5 + 0.5, -q.y / (z * t) * 0.5 + 0.5);
    let (cs, cu) = (s * CELLS as f32, u * CELLS as f32);
    let edge = (cs - cs.round()).abs().min((cu - cu.round()).abs()) / CELLS as f32;
    if !(0.0..1.0).contains(&s) || !(0.0..1.0).contains(&u) || edge < margin {
        return None;
    }
    Some((cs.floor() as i32 + cu.floor() as i32) % 2 == 0)
}

#[test]
fn checker_cookie_projects_a_checker_on_the_wall() {
    let gpu = Gpu::new();
    let (w, h) = (240, 160);
    let st = Settings { capture: true, ..Default::default() };
    let with = gpu.render(&st, &scene(true), w, h);
    let without = gpu.render(&st, &scene(false), w, h);
    let s = scene(true);
    let peak = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| luminance(&without, x, y));
    let peak = peak.fold(0.0, f32::max);
    let (mut agree, mut n, mut whites, mut blacks) = (0, 0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let off = luminance(&without, x, y);
            if off < peak * 0.1 {
                continue; // outside the cone (or at its rim)
            }
            let (o, d) = s.camera.ray(x as f32, y as f32, w, h);
            let p = o + d * (-o.z / d.z);
            // 2 texels of the 256² image from any cell edge (bilinear filtering).
            let Some(white) = analytic(p, 2.0 / 256.0) else { continue };
            n += 1;
            if white {
                whites += 1
            } else {
                blacks += 1
            }
            let ratio = luminance(&with, x, y) / off;
            if (ratio > 0.5) == white && !(0.05..=0.95).contains(&ratio) {
                agree += 1;
            }
        }
    }
    let frac = agree as f64 / n.max(1) as f64;
    eprintln!("cookie: {agree} of {n} wall pixels agree ({:.2}%; {whites} white, {blacks} black)", frac * 100.0);
    assert!(whites > 500 && blacks > 500, "too few pixels to judge: {whites} white, {blacks} black");
    assert!(frac >= 0.98, "cookie: {agree} of {n} pixels agree ({:.2}%)", frac * 100.0);
    gpu.finish();
}

/// Deferred (each light-volume method) == forward with the cookie on the wall and a
/// translucent sphere in the cone (the deferred FORWARD subpass lights it through the
/// cluster lists); the cookie must change the image, or the comparison proves nothing.
#[test]
fn deferred_matches_forward_with_a_cookie() {
    let gpu = Gpu::new();
    let (w, h) = (160, 96);
    let mut s = scene(true);
    let sphere = s.add_mesh(MeshData::sphere(24, 16));
    let glass = Material { albedo: Vec3::new(0.3, 0.6, 0.9), opacity: 0.5, ..Default::default() };
    s.add_object(
        sphere,
        glass,
        Mat4::from_scale_rotation_translation(Vec3::splat(0.5), Quat::IDENTITY, Vec3::new(0.3, 1.4, 1.0)),
    );
    let forward = gpu.render(&Settings { renderer: RendererKind::Forward, ..Default::default() }, &s, w, h);
    for method in [LightVolumes::Stencil, LightVolumes::Backface, LightVolumes::Fullscreen, LightVolumes::Clustered] {
        let deferred = gpu.render(&Settings { light_volumes: method, ..Default::default() }, &s, w, h);
        let d = diff(&deferred.image, &forward.image, |_, _| true);
        if d.psnr < 45.0 {
            let dir = save_diff(&format!("cookie-deferred-forward-{method:?}"), &deferred.image, &forward.image);
            panic!(
                "{method:?}: deferred vs forward with a cookie: PSNR {:.1} dB (images in {})",
                d.psnr,
                dir.display()
            );
        }
        eprintln!("{method:?}: deferred vs forward with a cookie: PSNR {:.1} dB, max {}", d.psnr, d.max);
    }
    let mut plain = s.clone();
    plain.cookies.clear();
    let without = gpu.render(&Settings::default(), &plain, w, h);
    let changed = diff(&forward.image, &without.image, |_, _| true);
    assert!(changed.differing > 500 && changed.max > 40, "the cookie changes too little: {} pixels", changed.differing);
    gpu.finish();
}

/// Every wall pixel in the cone is lit by the cookie texel its point projects to, to within
/// about one of the image's 256 texels: a linear ramp (red along the image's x, green along
/// its y) stored linear, so the bilinear sample at the analytic image position is the ramp's
/// value there, and the lit/unlit ratio per channel reads the position back; a cookie read
/// two texels off fails.
#[test]
fn each_wall_point_reads_the_cookie_texel_it_projects_to() {
    let gpu = Gpu::new();
    let (w, h) = (240, 160);
    let size = 256u32;
    let ramp = |t: f32| ((t * size as f32 - 0.5) / (size - 1) as f32).clamp(0.0, 1.0);
    let mut rgba = Vec::new();
    for y in 0..size {
        for x in 0..size {
            rgba.extend([(x * 255 / (size - 1)) as u8, (y * 255 / (size - 1)) as u8, 255, 255]);
        }
    }
    let image = TextureData { name: "ramp cookie".into(), width: size, height: size, rgba, srgb: false };
    let mut with = scene(false);
    with.cookies.push(Cookie { light: 0, image });
    let st = Settings { capture: true, ..Default::default() };
    let lit = gpu.render(&st, &with, w, h);
    let plain = gpu.render(&st, &scene(false), w, h);
    let accum = |f: &RenderedFrame, x, y| rgba16f(f.capture("accum").expect("accum captured"), x, y);
    let peak = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| accum(&plain, x, y)[0]);
    let peak = peak.fold(0.0, f32::max);
    // 8-bit storage (sRGB-encoded, decoded before filtering) and half floats: measured
    // worst 0.0051, i.e. 1.3/255. A cookie read one texel off moves every value by 1/255.
    const TEXEL_TOLERANCE: f32 = 2.0 / 255.0;
    let (mut n, mut within, mut worst) = (0, 0, 0.0f32);
    for y in 0..h {
        for x in 0..w {
            let off = accum(&plain, x, y);
            if off[0] < peak * 0.2 {
                continue;
            }
            let (o, d) = with.camera.ray(x as f32, y as f32, w, h);
            let p = o + d * (-o.z / d.z);
            let q = p - POSITION;
            let t = OUTER_DEG.to_radians().tan();
            let (s, u) = (q.x / (-q.z * t) * 0.5 + 0.5, -q.y / (-q.z * t) * 0.5 + 0.5);
            if !(0.02..0.98).contains(&s) || !(0.02..0.98).contains(&u) {
                continue;
            }
            let on = accum(&lit, x, y);
            // One texel of the ramp is 1/255; 8-bit storage and half floats add a little.
            for (got, want) in [(on[0] / off[0], ramp(s)), (on[1] / off[1], ramp(u))] {
                let err = (got - want).abs();
                worst = worst.max(err);
                n += 1;
                if err <= TEXEL_TOLERANCE {
                    within += 1;
                }
            }
        }
    }
    eprintln!("ramp cookie: {within} of {n} channel values within a texel; worst {:.4}", worst);
    assert!(n > 2000, "too few cone pixels on the wall: {}", n / 2);
    assert!(within * 100 >= n * 99, "{within} of {n} channel values within a texel (worst {worst:.4})");
    gpu.finish();
}
