//! Shading: an analytic Blinn-Phong pixel, deferred == forward for every light type and
//! camera placement, additivity of lights, stencil efficiency from the query counts, and
//! spot cones in arbitrary directions.

mod common;
use common::{diff, rgba16f, save_diff, Gpu};
use glam::{Vec3, Vec4Swizzles};
use vkdefer::render::{linear_to_srgb, LightVolumes, Preset, RenderedFrame, RendererKind, Settings, Tonemap};
use vkdefer::scene::{builtin, Attenuation, Light, LightKind, Scene};

const W: u32 = 160;
const H: u32 = 96;

/// The built-in geometry with only the lights given (no sun unless listed).
fn stage(lights: Vec<Light>) -> Scene {
    let mut s = builtin::basic_scene();
    s.lights = lights;
    s
}

fn point(p: Vec3, c: Vec3, r: f32) -> Light {
    Light {
        kind: LightKind::Point {
            position: p,
            attenuation: Attenuation { constant: 1.0, linear: 2.0 / r, quadratic: 1.0 / (r * r) },
            radius: Some(r),
        },
        color: c,
        intensity: 4.0,
        shadows: true,
    }
}

fn spot(p: Vec3, dir: Vec3, c: Vec3, r: f32, outer: f32) -> Light {
    Light {
        kind: LightKind::Spot {
            position: p,
            direction: dir,
            attenuation: Attenuation { constant: 1.0, linear: 0.2, quadratic: 0.1 },
            radius: Some(r),
            inner_deg: outer * 0.6,
            outer_deg: outer,
            exponent: None,
        },
        color: c,
        intensity: 4.0,
        shadows: true,
    }
}

#[test]
fn lit_ground_pixel_matches_analytic_blinn_phong() {
    let gpu = Gpu::new();
    let scene = builtin::basic_scene();
    let settings = Settings { capture: true, ..Default::default() };
    let frame = gpu.render(&settings, &scene, W, H);
    let ground = scene.objects[0].material;
    let cam = scene.camera;
    let mut checked = 0;
    for (x, y) in [(W / 2, H - 3), (10, H - 5), (W - 12, H - 8), (W / 3, H - 20)] {
        let (o, d) = cam.ray(x as f32, y as f32, W, H);
        let t = -o.y / d.y;
        let p = o + d * t;
        // The pixel must be the ground plane: depth equals the projected hit point.
        let clip = cam.projection(W as f32 / H as f32) * cam.view() * p.extend(1.0);
        let want_depth = clip.z / clip.w;
        let got_depth = frame.capture("depth").unwrap().depth(x, y);
        assert!(
            (got_depth - want_depth).abs() <= 1e-4 * want_depth.max(1e-3),
            "({x},{y}) is not ground: depth {got_depth} vs {want_depth}"
        );
        let n = Vec3::Y;
        let l = -builtin::SUN_DIRECTION.normalize();
        let v = (cam.position - p).normalize();
        let h = (l + v).normalize();
        let ndl = n.dot(l).max(0.0);
        let sun = scene.lights[0].radiance();
        let spec = if ndl > 0.0 { n.dot(h).max(0.0).powf(ground.shininess) } else { 0.0 };
        // The compact G-buffer keeps the mean specular intensity (grey).
        let spec_i = (ground.specular.x + ground.specular.y + ground.specular.z) / 3.0;
        let hdr = ground.albedo * scene.ambient + sun * (ground.albedo * ndl + Vec3::splat(spec_i * spec));
        let px = frame.image.get_pixel(x, y);
        for c in 0..3 {
            let want = linear_to_srgb(Tonemap::Aces.apply(hdr[c])) * 255.0;
            assert!((px[c] as f32 - want).abs() <= 2.0, "({x},{y}) channel {c}: {} vs analytic {want:.2}", px[c]);
        }
        checked += 1;
    }
    assert_eq!(checked, 4);
    gpu.finish();
}

/// Renders deferred and forward and compares them: PSNR >= 45 dB and max difference <= 3/255.
fn assert_deferred_matches_forward(gpu: &Gpu, label: &str, scene: &Scene, preset: Preset) {
    let deferred = gpu.render(&Settings { gbuffer: preset, ..Default::default() }, scene, W, H);
    let forward = gpu.render(&Settings { renderer: RendererKind::Forward, ..Default::default() }, scene, W, H);
    let d = diff(&deferred.image, &forward.image, |_, _| true);
    if d.psnr < 45.0 || d.max > 3 {
        let dir = save_diff(label, &deferred.image, &forward.image);
        panic!(
            "{label}: deferred vs forward PSNR {:.1} dB, max diff {}/255 over {} pixels (images in {})",
            d.psnr,
            d.max,
            d.differing,
            dir.display()
        );
    }
    // The lights must visibly contribute, or the comparison proves nothing.
    let unlit = gpu.render(&Settings::default(), &stage(vec![]), W, H);
    let lit_diff = diff(&forward.image, &unlit.image, |_, _| true);
    assert!(
        lit_diff.max > 20 || label.starts_with("directional"),
        "{label}: lights change nothing (max {})",
        lit_diff.max
    );
}

#[test]
fn deferred_matches_forward_point_light() {
    let gpu = Gpu::new();
    assert_deferred_matches_forward(
        &gpu,
        "point",
        &stage(vec![point(Vec3::new(0.8, 0.6, 1.5), Vec3::new(1.0, 0.6, 0.3), 3.0)]),
        Preset::Compact,
    );
    gpu.finish();
}

#[test]
fn deferred_matches_forward_spot_lights_off_axis() {
    let gpu = Gpu::new();
    for (i, dir) in [
        Vec3::new(1.0, -0.4, 0.0),
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(-0.6, -0.5, -0.6),
        Vec3::new(0.3, -0.7, 0.9),
        Vec3::new(0.0, -0.2, -1.0),
    ]
    .into_iter()
    .enumerate()
    {
        let s = stage(vec![spot(Vec3::new(0.0, 2.5, 1.5), dir, Vec3::new(0.4, 0.8, 1.0), 7.0, 30.0)]);
        assert_deferred_matches_forward(&gpu, &format!("spot{i}"), &s, Preset::Compact);
    }
    gpu.finish();
}

#[test]
fn deferred_matches_forward_directional() {
    let gpu = Gpu::new();
    let lights = vec![
        Light::directional(builtin::SUN_DIRECTION, Vec3::new(1.0, 0.9, 0.8), 0.8),
        Light::directional(Vec3::new(0.7, -0.5, 0.2), Vec3::new(0.2, 0.3, 0.6), 0.6),
    ];
    assert_deferred_matches_forward(&gpu, "directional", &stage(lights), Preset::Compact);
    gpu.finish();
}

#[test]
fn deferred_matches_forward_camera_inside_volumes() {
    let gpu = Gpu::new();
    // Inside a point light's sphere.
    let mut s = stage(vec![point(Vec3::new(0.0, 2.5, 6.5), Vec3::new(1.0, 0.8, 0.5), 5.0)]);
    assert!((s.camera.position - Vec3::new(0.0, 2.5, 6.5)).length() < 5.0);
    assert_deferred_matches_forward(&gpu, "inside-point", &s, Preset::Compact);
    // Inside a spot light's cone: the light sits just behind the camera, shining forward.
    let dir = (s.camera.target - s.camera.position).normalize();
    s.lights = vec![spot(s.camera.position - dir * 0.5, dir, Vec3::new(0.6, 1.0, 0.6), 14.0, 35.0)];
    assert_deferred_matches_forward(&gpu, "inside-spot", &s, Preset::Compact);
    gpu.finish();
}

#[test]
fn deferred_matches_forward_volume_crossing_near_plane() {
    let gpu = Gpu::new();
    let mut s = stage(vec![]);
    s.camera.near = 0.5;
    // Sphere centred just in front of the camera, crossing the near plane.
    let fwd = (s.camera.target - s.camera.position).normalize();
    s.lights.push(point(s.camera.position + fwd * 0.3 + Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.9, 0.5, 1.0), 4.0));
    assert_deferred_matches_forward(&gpu, "near-plane", &s, Preset::Compact);
    gpu.finish();
}

#[test]
fn deferred_matches_forward_256_random_lights() {
    let gpu = Gpu::new();
    let mut s = builtin::basic_scene();
    s.lights.extend(builtin::random_lights(256, 7));
    assert_deferred_matches_forward(&gpu, "random256", &s, Preset::Compact);
    assert_deferred_matches_forward(&gpu, "random256-report", &s, Preset::Report);
    gpu.finish();
}

#[test]
fn every_light_volume_method_gives_the_same_image() {
    let gpu = Gpu::new();
    let mut s = builtin::basic_scene();
    s.lights.extend(builtin::random_lights(64, 3));
    let imgs: Vec<RenderedFrame> = [LightVolumes::Stencil, LightVolumes::Backface, LightVolumes::Fullscreen]
        .into_iter()
        .map(|m| gpu.render(&Settings { light_volumes: m, ..Default::default() }, &s, W, H))
        .collect();
    for (i, f) in imgs.iter().enumerate().skip(1) {
        let d = diff(&imgs[0].image, &f.image, |_, _| true);
        assert!(d.max <= 1, "method {i} differs from stencil by {}/255", d.max);
    }
    gpu.finish();
}

#[test]
fn lights_are_additive_in_hdr() {
    let gpu = Gpu::new();
    let a = point(Vec3::new(-1.0, 0.7, 1.5), Vec3::new(1.0, 0.3, 0.2), 3.0);
    let b = spot(Vec3::new(1.0, 2.5, 1.0), Vec3::new(-0.3, -1.0, -0.2), Vec3::new(0.2, 0.5, 1.0), 6.0, 35.0);
    let settings = Settings { capture: true, ..Default::default() };
    let accum = |lights: Vec<Light>| gpu.render(&settings, &stage(lights), W, H);
    let (none, fa, fb, fab) = (accum(vec![]), accum(vec![a]), accum(vec![b]), accum(vec![a, b]));
    let get = |f: &RenderedFrame, x, y| rgba16f(f.capture("accum").unwrap(), x, y);
    let mut worst = 0f32;
    let mut lit = 0;
    for y in 0..H {
        for x in 0..W {
            let (n, pa, pb, pab) = (get(&none, x, y), get(&fa, x, y), get(&fb, x, y), get(&fab, x, y));
            for c in 0..3 {
                let want = pa[c] + pb[c] - n[c];
                // Half-float accumulation: relative 2^-10 per stored value, three values.
                let tol = 3.0 * (want.abs() + n[c].abs()) / 1024.0 + 1e-4;
                worst = worst.max((pab[c] - want).abs() / tol);
                assert!((pab[c] - want).abs() <= tol, "({x},{y}) c{c}: A+B {} vs A + B {want}", pab[c]);
            }
            if pa[0] - n[0] > 0.01 && pb[2] - n[2] > 0.01 {
                lit += 1;
            }
        }
    }
    assert!(lit > 20, "A and B must overlap on some pixels (got {lit})");
    let _ = worst;
    gpu.finish();
}

/// Pixels whose surface lies inside each light's volume, from the depth readback.
fn pixels_inside_volumes(scene: &Scene, frame: &RenderedFrame) -> u64 {
    let cam = &scene.camera;
    let inv_vp = (cam.projection(W as f32 / H as f32) * cam.view()).inverse();
    let depth = frame.capture("depth").unwrap();
    let mut total = 0;
    for y in 0..H {
        for x in 0..W {
            let d = depth.depth(x, y);
            if d <= 0.0 {
                continue;
            }
            let ndc = glam::Vec4::new(
                (x as f32 + 0.5) / W as f32 * 2.0 - 1.0,
                (y as f32 + 0.5) / H as f32 * 2.0 - 1.0,
                d,
                1.0,
            );
            let w = inv_vp * ndc;
            let p = w.xyz() / w.w;
            for l in &scene.lights {
                let inside = match l.kind {
                    LightKind::Point { position, .. } => (p - position).length() <= l.range(),
                    LightKind::Spot { position, direction, outer_deg, .. } => {
                        let axial = (p - position).dot(direction.normalize());
                        let radial = ((p - position) - direction.normalize() * axial).length();
                        axial > 0.0 && axial <= l.range() && radial <= axial * outer_deg.to_radians().tan()
                    }
                    LightKind::Directional { .. } => false,
                };
                total += inside as u64;
            }
        }
    }
    total
}

#[test]
fn stencil_shades_close_to_the_minimum() {
    let gpu = Gpu::new();
    let mut s = builtin::basic_scene();
    s.lights = builtin::random_lights(48, 11);
    let counts: Vec<(u64, RenderedFrame)> = [LightVolumes::Stencil, LightVolumes::Backface, LightVolumes::Fullscreen]
        .into_iter()
        .map(|m| {
            let f = gpu.render(
                &Settings { light_volumes: m, stats: true, counters: true, capture: true, ..Default::default() },
                &s,
                W,
                H,
            );
            (f.stats.as_ref().unwrap().shaded_fragments, f)
        })
        .collect();
    let (stencil, backface, fullscreen) = (counts[0].0, counts[1].0, counts[2].0);
    let minimum = pixels_inside_volumes(&s, &counts[0].1);
    println!("shaded fragments: stencil {stencil}, backface {backface}, fullscreen {fullscreen}, minimum {minimum}");
    assert!(minimum > 500, "the lights must cover some surface (minimum {minimum})");
    assert!(stencil < backface, "stencil {stencil} !< backface {backface}");
    assert!(backface < fullscreen, "backface {backface} !< fullscreen {fullscreen}");
    assert!(
        stencil >= minimum,
        "stencil {stencil} shaded fewer pixels than lie inside the volumes ({minimum}): the volumes cut off light"
    );
    assert!(stencil as f64 <= 1.05 * minimum as f64, "stencil {stencil} > 1.05 x minimum {minimum}");
    gpu.finish();
}

#[test]
fn spot_cones_light_exactly_the_forward_pixels() {
    let gpu = Gpu::new();
    let settings_d = Settings { capture: true, ..Default::default() };
    let settings_f = Settings { capture: true, renderer: RendererKind::Forward, ..Default::default() };
    for (name, pos, dir) in [
        ("+X", Vec3::new(-3.5, 1.0, 0.5), Vec3::X),
        ("-Y", Vec3::new(0.5, 3.0, 1.5), Vec3::NEG_Y),
        ("diagonal", Vec3::new(2.5, 2.5, 3.0), Vec3::new(-0.5, -0.6, -0.62)),
    ] {
        let mut s = stage(vec![spot(pos, dir, Vec3::ONE, 8.0, 25.0)]);
        s.ambient = Vec3::ZERO;
        let d = gpu.render(&settings_d, &s, W, H);
        let f = gpu.render(&settings_f, &s, W, H);
        let (ad, af) = (d.capture("accum").unwrap(), f.capture("accum").unwrap());
        // No ambient, no sun: a geometry pixel's accumulation is exactly 0 unless the spot lights it.
        // A mismatch is a pixel visibly lit (> 1/500) by one renderer and not at all by the other;
        // G-buffer quantization may move values that are already almost zero.
        let depth = d.capture("depth").unwrap();
        let sum = |c: [f32; 4]| c[0] + c[1] + c[2];
        let (mut both, mut mismatch) = (0, 0);
        for y in 0..H {
            for x in 0..W {
                if depth.depth(x, y) <= 0.0 {
                    continue; // sky
                }
                let (vd, vf) = (sum(rgba16f(ad, x, y)), sum(rgba16f(af, x, y)));
                both += (vd > 0.0 && vf > 0.0) as u32;
                mismatch += ((vd > 2e-3 && vf == 0.0) || (vf > 2e-3 && vd == 0.0)) as u32;
            }
        }
        assert!(both > 100, "{name}: the cone lights too few pixels ({both})");
        assert_eq!(mismatch, 0, "{name}: {mismatch} pixels lit by one renderer only ({both} lit by both)");
    }
    gpu.finish();
}
