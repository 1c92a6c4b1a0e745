//! Shading: an analytic Blinn-Phong pixel, deferred == forward for every light type and
//! camera placement, additivity of lights, stencil efficiency from the query counts, and
//! spot cones in arbitrary directions.

mod common;
use common::{diff, oracle, point, rgba16f, save_diff, spot, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::{LightVolumes, Preset, RenderedFrame, Renderer, RendererKind, Settings};
use vkdefer::scene::{builtin, Attenuation, Camera, Light, LightKind, Material, MeshData, Scene};

const W: u32 = 160;
const H: u32 = 96;

/// The built-in geometry with only the lights given (no sun unless listed).
fn stage(lights: Vec<Light>) -> Scene {
    let mut s = builtin::basic_scene();
    s.lights = lights;
    s
}

#[test]
fn lit_ground_pixel_matches_the_analytic_brdf() {
    // The sun alone (no ambient): the GGX + Smith + Schlick + Lambert value written in the
    // oracle from the glTF specification, at four ground pixels of different n·v and n·h.
    let gpu = Gpu::new();
    let scene = Scene { ambient: Vec3::ZERO, ..builtin::basic_scene() };
    let settings = Settings { capture: true, ..Default::default() };
    let frame = gpu.render(&settings, &scene, W, H);
    let ground = scene.objects[0].material;
    let cam = scene.camera;
    let mut checked = 0;
    for (x, y) in [(W / 2, H - 3), (10, H - 5), (W - 12, H - 8), (W / 3, H - 20)] {
        // The ray through the pixel, built from tan(fov/2) and the aspect (not the crate's camera).
        let (o, d) = oracle::ray(&cam, x as f32, y as f32, W, H);
        let t = -o.y / d.y;
        let p = o + d * t;
        // The pixel must be the ground plane: depth equals near / distance along the view axis.
        let (_, _, want_depth) = oracle::project(&cam, p, W, H).unwrap();
        let got_depth = frame.capture("depth").unwrap().depth(x, y);
        assert!(
            (got_depth - want_depth).abs() <= 1e-4 * want_depth.max(1e-3),
            "({x},{y}) is not ground: depth {got_depth} vs {want_depth}"
        );
        let n = Vec3::Y;
        let l = -builtin::SUN_DIRECTION.normalize();
        let v = (cam.position - p).normalize();
        let sun = scene.lights[0].color * scene.lights[0].intensity;
        let g = ground;
        let hdr = oracle::pbr(n, l, v, g.albedo, g.metallic, g.roughness, g.specular, sun);
        let px = frame.image.get_pixel(x, y);
        for c in 0..3 {
            let want = oracle::srgb_encode(oracle::aces(hdr[c])) * 255.0;
            assert!((px[c] as f32 - want).abs() <= 2.0, "({x},{y}) channel {c}: {} vs analytic {want:.2}", px[c]);
        }
        checked += 1;
    }
    assert_eq!(checked, 4);
    gpu.finish();
}

/// Renders deferred and forward and compares them: PSNR >= 45 dB and max difference <= 4/255.
/// Each of `bases` is the same scene without (some of) the lights under test: they must
/// visibly change the frame against it (over 1% of the pixels, by more than 20/255
/// somewhere), or the comparison proves nothing.
fn assert_deferred_matches_forward(gpu: &Gpu, label: &str, scene: &Scene, bases: &[&Scene], preset: Preset) {
    let deferred = gpu.render(&Settings { gbuffer: preset, ..Default::default() }, scene, W, H);
    let forward = gpu.render(&Settings { renderer: RendererKind::Forward, ..Default::default() }, scene, W, H);
    let d = diff(&deferred.image, &forward.image, |_, _| true);
    // 3/255 under Blinn-Phong; GGX's steeper highlights on 8-bit base colour and 10-bit
    // normals (compact) reach one level more.
    if d.psnr < 45.0 || d.max > 4 {
        let dir = save_diff(label, &deferred.image, &forward.image);
        panic!(
            "{label}: deferred vs forward PSNR {:.1} dB, max diff {}/255 over {} pixels (images in {})",
            d.psnr,
            d.max,
            d.differing,
            dir.display()
        );
    }
    for (i, base) in bases.iter().enumerate() {
        let without = gpu.render(&Settings { renderer: RendererKind::Forward, ..Default::default() }, base, W, H);
        let lit = diff(&forward.image, &without.image, |_, _| true);
        assert!(
            lit.max > 20 && lit.differing > (W * H / 100) as usize,
            "{label}: the lights under test change little against base {i} (max {}/255, {} pixels)",
            lit.max,
            lit.differing
        );
    }
}

#[test]
fn deferred_matches_forward_point_light() {
    let gpu = Gpu::new();
    assert_deferred_matches_forward(
        &gpu,
        "point",
        &stage(vec![point(Vec3::new(0.8, 0.6, 1.5), Vec3::new(1.0, 0.6, 0.3), 3.0)]),
        &[&stage(vec![])],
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
        assert_deferred_matches_forward(&gpu, &format!("spot{i}"), &s, &[&stage(vec![])], Preset::Compact);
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
    // Each light shows: against the stage lit by the other one alone.
    let bases = [&stage(vec![lights[1]]), &stage(vec![lights[0]])];
    assert_deferred_matches_forward(&gpu, "directional", &stage(lights), &bases, Preset::Compact);
    gpu.finish();
}

#[test]
fn deferred_matches_forward_camera_inside_volumes() {
    let gpu = Gpu::new();
    // Inside a point light's sphere.
    let mut s = stage(vec![point(Vec3::new(0.0, 2.5, 6.5), Vec3::new(1.0, 0.8, 0.5), 5.0)]);
    assert!((s.camera.position - Vec3::new(0.0, 2.5, 6.5)).length() < 5.0);
    assert_deferred_matches_forward(&gpu, "inside-point", &s, &[&stage(vec![])], Preset::Compact);
    // Inside a spot light's cone: the light sits just behind the camera, shining forward.
    let dir = (s.camera.target - s.camera.position).normalize();
    s.lights = vec![spot(s.camera.position - dir * 0.5, dir, Vec3::new(0.6, 1.0, 0.6), 14.0, 35.0)];
    assert_deferred_matches_forward(&gpu, "inside-spot", &s, &[&stage(vec![])], Preset::Compact);
    gpu.finish();
}

#[test]
fn deferred_matches_forward_volume_crossing_near_plane() {
    let gpu = Gpu::new();
    let mut s = stage(vec![]);
    s.camera.near = 0.5;
    // A sphere beside the camera, its centre 1.5 ahead and 4.2 to the right: the camera is
    // outside it, and the near plane cuts it inside the view.
    let (right, up, fwd) = oracle::basis(&s.camera);
    let r = 4.0;
    let centre = s.camera.position + fwd * 1.5 + right * 4.2;
    s.lights.push(point(centre, Vec3::new(0.9, 0.5, 1.0), r));
    let rel = centre - s.camera.position;
    assert!(rel.length() > r, "the camera must be outside the volume ({} < {r})", rel.length());
    let dz = rel.dot(fwd) - s.camera.near;
    assert!(dz.abs() < r, "the sphere must reach the near plane");
    // The circle the near plane cuts from the sphere overlaps the near plane's visible rectangle.
    let cut = (r * r - dz * dz).sqrt();
    let t = oracle::tan_half_fov(&s.camera);
    let (hx, hy) = (s.camera.near * t * W as f32 / H as f32, s.camera.near * t);
    let (ox, oy) = ((rel.dot(right).abs() - hx).max(0.0), (rel.dot(up).abs() - hy).max(0.0));
    assert!((ox * ox + oy * oy).sqrt() < cut, "the near plane cuts the sphere outside the view");
    assert_deferred_matches_forward(&gpu, "near-plane", &s, &[&stage(vec![])], Preset::Compact);
    gpu.finish();
}

#[test]
fn deferred_matches_forward_256_random_lights() {
    let gpu = Gpu::new();
    let mut s = builtin::basic_scene();
    s.lights.extend(builtin::random_lights(256, 7));
    // Against the stage with its sun only: the 256 lights themselves must show.
    let sun_only = builtin::basic_scene();
    assert_deferred_matches_forward(&gpu, "random256", &s, &[&sun_only], Preset::Compact);
    assert_deferred_matches_forward(&gpu, "random256-report", &s, &[&sun_only], Preset::Report);
    gpu.finish();
}

#[test]
fn every_light_volume_method_gives_the_same_image() {
    let gpu = Gpu::new();
    let mut s = builtin::basic_scene();
    s.lights.extend(builtin::random_lights(64, 3));
    // Every method, the clustered one too: the volume methods share one light shader, so
    // only the clustered draw's own loops would notice a mistake common to them.
    let methods = <LightVolumes as vkdefer::settings::Choice>::VARIANTS;
    let imgs: Vec<RenderedFrame> = methods
        .iter()
        .copied()
        .map(|m| gpu.render(&Settings { light_volumes: m, ..Default::default() }, &s, W, H))
        .collect();
    for (m, f) in methods.iter().zip(&imgs).skip(1) {
        let d = diff(&imgs[0].image, &f.image, |_, _| true);
        assert!(d.max <= 1, "{m} differs from stencil by {}/255", d.max);
    }
    // Methods that all dropped the 64 lights would agree too: the image must differ clearly
    // from the sun-only stage.
    let sun_only = gpu.render(&Settings::default(), &builtin::basic_scene(), W, H);
    let d = diff(&imgs[0].image, &sun_only.image, |_, _| true);
    assert!(
        d.max > 20 && d.differing > (W * H / 50) as usize,
        "the 64 lights barely show: max {}/255 over {} pixels",
        d.max,
        d.differing
    );
    gpu.finish();
}

/// `--light-volumes quad` places each light's rectangle from its sphere: it must light what
/// the forward renderer lights with the camera inside the sphere, with the sphere crossing the
/// near plane beside the view, and with the light behind the camera reaching forward (the
/// cases where the rectangle is the whole screen or is cut by the near plane); and nothing of
/// a light wholly behind the camera.
#[test]
fn quad_rectangles_light_what_forward_lights() {
    let gpu = Gpu::new();
    let quad = Settings { light_volumes: LightVolumes::Quad, ..Default::default() };
    let forward = Settings { renderer: RendererKind::Forward, ..Default::default() };
    let mut base = stage(vec![]);
    base.camera.near = 0.5;
    let (right, _, fwd) = oracle::basis(&base.camera);
    let eye = base.camera.position;
    let unlit = gpu.render(&forward, &base, W, H);
    for (label, centre, range, shows) in [
        ("inside", eye + fwd * 0.5, 5.0, true),
        ("near plane", eye + fwd * 1.5 + right * 4.2, 4.0, true),
        ("behind, reaching forward", eye - fwd * 1.0 - right * 0.5, 9.0, true),
        ("wholly behind", eye - fwd * 3.0, 2.0, false),
    ] {
        let mut s = base.clone();
        s.lights.push(point(centre, Vec3::new(0.9, 0.6, 1.0), range));
        let (q, f) = (gpu.render(&quad, &s, W, H), gpu.render(&forward, &s, W, H));
        let d = diff(&q.image, &f.image, |_, _| true);
        // 3/255 under Blinn-Phong; GGX's steeper highlights on 8-bit base colour and 10-bit
        // normals (compact) reach one level more.
        if d.psnr < 45.0 || d.max > 4 {
            let dir = save_diff(&format!("quad-{label}"), &q.image, &f.image);
            panic!(
                "quad {label}: PSNR {:.1} dB, max {}/255 against forward (images in {})",
                d.psnr,
                d.max,
                dir.display()
            );
        }
        let lit = diff(&f.image, &unlit.image, |_, _| true);
        assert_eq!(lit.max > 20, shows, "{label}: the light changes the frame by {}/255", lit.max);
    }
    gpu.finish();
}

/// A renderer builds only its own light-volume method's pipelines; switching to another
/// builds that one's. Each frame after a switch equals a renderer built with the method, and
/// the methods do differ in what they shade (their shaded-fragment counts).
#[test]
fn a_switched_light_volume_method_renders_as_one_built_with_it() {
    let gpu = Gpu::new();
    let mut s = builtin::basic_scene();
    s.lights.extend(builtin::random_lights(24, 5));
    let settings = Settings { light_volumes: LightVolumes::Stencil, stats: true, counters: true, ..Default::default() };
    let mut r = Renderer::new(&gpu.device, &settings, &s).expect("renderer");
    let mut shaded = vec![];
    for m in [LightVolumes::Quad, LightVolumes::Backface, LightVolumes::Stencil, LightVolumes::Clustered] {
        r.set_light_volumes(m).expect("switch");
        let switched = r.render(W, H).expect("render");
        let built = gpu.render(&Settings { light_volumes: m, ..settings.clone() }, &s, W, H);
        assert_eq!(switched.image, built.image, "{m}: switched and built renderers differ");
        let (a, b) = (switched.stats.unwrap().shaded_fragments, built.stats.unwrap().shaded_fragments);
        assert_eq!(a, b, "{m}: shaded fragments");
        shaded.push(a);
    }
    assert!(shaded[0] > shaded[1] && shaded[1] > shaded[2], "quad > backface > stencil: {shaded:?}");
    drop(r);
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
    let depth = frame.capture("depth").unwrap();
    let mut total = 0;
    for y in 0..H {
        for x in 0..W {
            let d = depth.depth(x, y);
            if d <= 0.0 {
                continue;
            }
            let p = oracle::world_position_from_depth(cam, x, y, W, H, d);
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
    let methods = [LightVolumes::Stencil, LightVolumes::Backface, LightVolumes::Fullscreen, LightVolumes::Quad];
    let counts: Vec<(u64, RenderedFrame)> = methods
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
    let (stencil, backface, fullscreen, quad) = (counts[0].0, counts[1].0, counts[2].0, counts[3].0);
    let minimum = pixels_inside_volumes(&s, &counts[0].1);
    println!(
        "shaded fragments: stencil {stencil}, backface {backface}, fullscreen {fullscreen}, quad {quad}, \
         minimum {minimum}"
    );
    // The rectangles bound every lit pixel (a quad that cut one off would shade fewer than the
    // pixels inside the volumes) and reject the surfaces in front of the spheres and off them.
    assert!(quad >= minimum, "quad {quad} shaded fewer pixels than lie inside the volumes ({minimum})");
    assert!(quad < fullscreen, "quad {quad} !< fullscreen {fullscreen}");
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

/// The wall of the hand-computed light tests: a fairly glossy dielectric (the default
/// specular 1, which every preset keeps exactly).
fn wall_material() -> Material {
    Material { albedo: Vec3::new(0.7, 0.5, 0.3), roughness: 0.4, ..Default::default() }
}

const WALL_Z: f32 = -5.0;

/// A wall at z = −5 facing +Z, filling the view of a camera above and to the right of the
/// axis that looks down at it; no ambient, no sun: the accumulation is the lights alone.
fn wall_scene(lights: Vec<Light>) -> Scene {
    let camera = Camera {
        position: Vec3::new(0.4, 0.8, 0.0),
        target: Vec3::new(0.0, 0.0, WALL_Z),
        up: Vec3::Y,
        fov_y_deg: 55.0,
        near: 0.1,
    };
    let mut s = Scene { camera, ambient: Vec3::ZERO, background: Vec3::ZERO, ..Default::default() };
    let m = s.add_mesh(MeshData::plane(60.0, 1.0));
    let rot = Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    s.add_object(m, wall_material(), Mat4::from_rotation_translation(rot, Vec3::new(0.0, 0.0, WALL_Z)));
    s.lights = lights;
    s
}

/// The HDR value of pixel (x, y) of `wall_scene(lights)`, from first principles: the pixel's
/// ray meets the wall; each light gives the BRDF × n·l × colour × intensity × attenuation
/// (1/(c + l·d + q·d²) in the range window) × the spot's cone factor.
fn wall_oracle(s: &Scene, x: u32, y: u32, w: u32, h: u32) -> Vec3 {
    let (o, d) = oracle::ray(&s.camera, x as f32, y as f32, w, h);
    let p = o + d * ((WALL_Z - o.z) / d.z);
    let (n, v) = (Vec3::Z, (s.camera.position - p).normalize());
    let m = wall_material();
    let mut sum = Vec3::ZERO;
    for l in &s.lights {
        let (position, a, range, cone) = match l.kind {
            LightKind::Point { position, attenuation, radius } => (position, attenuation, radius.unwrap(), 1.0),
            LightKind::Spot { position, direction, attenuation, radius, inner_deg, outer_deg, exponent } => {
                let from_light = (p - position).normalize();
                let angle = from_light.dot(direction.normalize()).clamp(-1.0, 1.0).acos().to_degrees();
                (position, attenuation, radius.unwrap(), oracle::spot_factor(angle, inner_deg, outer_deg, exponent))
            }
            LightKind::Directional { .. } => unreachable!("point and spot lights only"),
        };
        let dist = (position - p).length();
        let att = oracle::point_attenuation(a.constant, a.linear, a.quadratic, range, dist);
        let radiance = l.color * l.intensity * att * cone;
        sum += oracle::pbr(n, (position - p) / dist, v, m.albedo, m.metallic, m.roughness, m.specular, radiance);
    }
    sum
}

/// Compares the accumulation of every pixel with `wall_oracle` for the deferred renderer
/// (report and compact G-buffers) and the forward renderer. Returns the oracle's values.
fn assert_wall_matches_oracle(gpu: &Gpu, label: &str, s: &Scene) -> Vec<Vec3> {
    let (w, h) = (96, 72);
    let want: Vec<Vec3> =
        (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| wall_oracle(s, x, y, w, h)).collect();
    for (name, settings, rel) in [
        // Full-float G-buffer and the forward pass: half-float accumulation only.
        ("report", Settings { gbuffer: Preset::Report, capture: true, ..Default::default() }, 3e-3),
        ("forward", Settings { renderer: RendererKind::Forward, capture: true, ..Default::default() }, 3e-3),
        // 8-bit sRGB albedo and specular, 10-bit normals and shininess.
        ("compact", Settings { gbuffer: Preset::Compact, capture: true, ..Default::default() }, 2.5e-2),
    ] {
        let frame = gpu.render(&settings, s, w, h);
        let accum = frame.capture("accum").unwrap();
        let mut worst = (0.0f32, 0, 0, Vec3::ZERO, [0.0f32; 4]);
        for y in 0..h {
            for x in 0..w {
                let (e, g) = (want[(y * w + x) as usize], rgba16f(accum, x, y));
                for c in 0..3 {
                    let excess = (g[c] - e[c]).abs() / (rel * e[c] + 2e-4);
                    if excess > worst.0 {
                        worst = (excess, x, y, e, g);
                    }
                }
            }
        }
        let (excess, x, y, e, g) = worst;
        assert!(
            excess <= 1.0,
            "{label} {name}: pixel ({x},{y}) accumulates {:?}, hand-computed {e} (tolerance exceeded {excess:.1}x)",
            &g[..3]
        );
    }
    want
}

#[test]
fn point_light_matches_hand_computed_attenuation_and_range() {
    let gpu = Gpu::new();
    let light = Light {
        kind: LightKind::Point {
            position: Vec3::new(0.5, -0.3, WALL_Z + 1.4),
            attenuation: Attenuation { constant: 1.0, linear: 0.7, quadratic: 0.9 },
            radius: Some(2.8),
        },
        color: Vec3::new(1.0, 0.8, 0.6),
        intensity: 3.0 * std::f32::consts::PI,
        shadows: false,
    };
    let s = wall_scene(vec![light]);
    let want = assert_wall_matches_oracle(&gpu, "point", &s);
    // Both sides of the range: brightly lit pixels, and pixels beyond 2.8 that stay black.
    let bright = want.iter().filter(|v| v.x > 0.3).count();
    let dark = want.iter().filter(|v| v.max_element() == 0.0).count();
    assert!(bright > 200 && dark > 1000, "{bright} bright and {dark} unlit pixels");
    gpu.finish();
}

#[test]
fn spot_lights_match_hand_computed_cone_falloff() {
    let gpu = Gpu::new();
    let spot = |position, direction, inner_deg, outer_deg, exponent| Light {
        kind: LightKind::Spot {
            position,
            direction,
            attenuation: Attenuation { constant: 1.0, linear: 0.2, quadratic: 0.15 },
            radius: Some(7.0),
            inner_deg,
            outer_deg,
            exponent,
        },
        color: Vec3::new(0.9, 0.9, 1.0),
        intensity: 4.0,
        shadows: false,
    };
    // Smooth inner/outer falloff, aimed off the wall's normal (a direction of length 2, so a
    // renderer that forgets to normalise it fails); and the report's cutoff + exponent model.
    let smooth = spot(Vec3::new(-1.3, 0.4, -2.0), Vec3::new(0.3, -0.2, -2.0), 12.0, 24.0, None);
    let report = spot(Vec3::new(1.4, -0.1, -2.4), Vec3::new(-0.2, 0.15, -1.0), 0.0, 30.0, Some(12.0));
    for (label, l) in [("smooth spot", smooth), ("report spot", report)] {
        let s = wall_scene(vec![l]);
        assert_wall_matches_oracle(&gpu, label, &s);
        // The cone's regions each hold pixels: full (inner cone, or the exponent's peak), falloff, outside.
        let LightKind::Spot { position, direction, inner_deg, outer_deg, exponent, .. } = l.kind else {
            unreachable!()
        };
        let (mut inner, mut band, mut outside) = (0, 0, 0);
        for y in 0..72 {
            for x in 0..96 {
                let (o, d) = oracle::ray(&s.camera, x as f32, y as f32, 96, 72);
                let p = o + d * ((WALL_Z - o.z) / d.z);
                let angle = (p - position).normalize().dot(direction.normalize()).acos().to_degrees();
                let f = oracle::spot_factor(angle, inner_deg, outer_deg, exponent);
                inner += (f > 0.95) as u32;
                band += (f > 0.05 && f < 0.95) as u32;
                outside += (f == 0.0) as u32;
            }
        }
        assert!(
            inner > 30 && band > 100 && outside > 1000,
            "{label}: {inner} inner, {band} falloff, {outside} outside"
        );
    }
    gpu.finish();
}

#[test]
fn every_tonemap_operator_maps_radiance_by_its_formula() {
    // A quad filling the view, lit by ambient radiance `c` alone (albedo 1, no specular, no
    // lights, exposure 1): every pixel's value is the operator's curve at `c`, sRGB-encoded.
    // The curves are written here from their definitions: none (clamp), Reinhard c/(1+c), and
    // Narkowicz's ACES fit (oracle::aces). Tolerance: 1/255 (the 8-bit output's rounding).
    use vkdefer::render::Tonemap;
    let gpu = Gpu::new();
    let curves: [(Tonemap, fn(f32) -> f32); 3] =
        [(Tonemap::None, |c| c.min(1.0)), (Tonemap::Reinhard, |c| c / (1.0 + c)), (Tonemap::Aces, oracle::aces)];
    for c in [0.05_f32, 0.3, 0.8, 2.0, 6.0] {
        let mut scene = Scene {
            camera: Camera { position: Vec3::new(0.0, 0.0, 2.0), target: Vec3::ZERO, ..Default::default() },
            ambient: Vec3::splat(c),
            ..Default::default()
        };
        let plane = scene.add_mesh(MeshData::plane(10.0, 1.0));
        let m = Material { albedo: Vec3::ONE, specular: 0.0, ..Default::default() };
        scene.add_object(plane, m, Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2));
        for (op, curve) in curves {
            let mut s = Settings { tonemap: op, exposure: 1.0, auto_exposure: false, ..Default::default() };
            s.ssao.enabled = false;
            s.bloom.enabled = false;
            let img = gpu.render(&s, &scene, 32, 32).image;
            let want = (oracle::srgb_encode(curve(c)) * 255.0).round() as i32;
            let got = img.get_pixel(16, 16)[1] as i32;
            assert!((got - want).abs() <= 1, "{op:?} at radiance {c}: {got}/255, the curve gives {want}/255");
        }
    }
    gpu.finish();
}

#[test]
fn deferred_matches_forward_where_view_space_normals_point_away_from_the_camera() {
    // A wide field of view and a wall at its left edge that faces the camera while its
    // normal points forward (view-space z < 0): the compact preset's octahedral encoding
    // folds such normals into the outer triangles, which the lighting must unfold. Against
    // the forward reference, which never encodes a normal.
    let gpu = Gpu::new();
    let n = Vec3::new(1.0, 0.0, -0.4).normalize();
    let mut scene = Scene {
        camera: Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, up: Vec3::Y, fov_y_deg: 110.0, near: 0.1 },
        ambient: Vec3::splat(0.05),
        ..Default::default()
    };
    let plane = scene.add_mesh(MeshData::plane(8.0, 1.0));
    let wall = Mat4::from_rotation_translation(Quat::from_rotation_arc(Vec3::Y, n), Vec3::new(-3.0, 0.0, -4.0));
    let m = Material { albedo: Vec3::splat(0.8), roughness: 0.5, ..Default::default() };
    scene.add_object(plane, m, wall);
    let dark = scene.clone();
    scene.lights.push(Light::directional(Vec3::new(-1.0, -0.2, 0.5), Vec3::ONE, 1.0));
    assert_deferred_matches_forward(&gpu, "normals-facing-forward", &scene, &[&dark], Preset::Compact);
    gpu.finish();
}

/// The stencil method gives each light of a batch its own stencil bit (8 per batch, 7 beside
/// MSAA's edge bit). A light shades exactly the samples its own bit marks, whatever its
/// place in the batch: with the light order reversed every light changes bit and batch, and
/// each light's shaded-sample count (its occlusion query) stays exactly the same.
#[test]
fn each_light_shades_what_its_own_stencil_bit_marks() {
    let gpu = Gpu::new();
    // 20 point lights: three batches of 8 (two of 7 and one of 6 with the edge bit).
    let lights: Vec<Light> = builtin::random_lights(20, 7)
        .into_iter()
        .enumerate()
        .map(|(i, l)| {
            let (LightKind::Point { position, .. } | LightKind::Spot { position, .. }) = l.kind else {
                panic!("random lights are points and spots")
            };
            point(position, l.color, 2.0 + 0.15 * i as f32)
        })
        .collect();
    for msaa in [1, 4] {
        let settings = Settings {
            light_volumes: LightVolumes::Stencil,
            msaa,
            msaa_shading: vkdefer::render::MsaaShading::Edges,
            stats: true,
            counters: true,
            ..Default::default()
        };
        let counts = |lights: Vec<Light>| {
            let f = gpu.render(&settings, &stage(lights), W, H);
            f.stats.expect("stats on").shaded_per_light
        };
        let forward = counts(lights.clone());
        let mut reversed = counts(lights.iter().rev().copied().collect());
        reversed.reverse();
        assert_eq!(forward.len(), 20);
        let lit = forward.iter().filter(|&&c| c > 0).count();
        assert!(lit >= 15, "msaa {msaa}: only {lit} of 20 lights shaded anything: {forward:?}");
        let distinct: std::collections::HashSet<u64> = forward.iter().copied().collect();
        assert!(distinct.len() >= 15, "msaa {msaa}: the lights' counts must tell them apart: {forward:?}");
        assert_eq!(forward, reversed, "msaa {msaa}: per-light shaded samples depend on the light's stencil bit");
    }
    gpu.finish();
}
