//! Effects that read neighbouring pixels and split the frame: SSAO (crease darkening, open
//! floor at full ambient, the plan it needs), HDR bloom (a bright pixel's halo: symmetric,
//! with the energy the intensity asks for, nothing below the threshold) and automatic
//! exposure (the same image whatever the light level).

mod common;
use ash::vk::ImageUsageFlags as U;
use common::{oracle, rgba16f, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::plan::{self, Slot};
use vkdefer::render::{BloomSettings, Renderer, RendererKind, Settings, ShadowSettings, SsaoSettings, Tonemap};
use vkdefer::scene::{Camera, Light, Material, MeshData, Scene};

const AMBIENT: f32 = 0.5;
const ALBEDO: f32 = 0.8;

/// A floor and two walls meeting in a corner, a unit box in the corner, ambient light only.
fn corner_scene() -> Scene {
    let mut s = Scene {
        camera: Camera {
            position: Vec3::new(2.5, 2.2, 2.5),
            target: Vec3::new(-0.6, 0.2, -0.6),
            up: Vec3::Y,
            fov_y_deg: 55.0,
            near: 0.05,
        },
        ambient: Vec3::splat(AMBIENT),
        background: Vec3::ZERO,
        ..Default::default()
    };
    let plane = s.add_mesh(MeshData::plane(1.0, 1.0));
    let cube = s.add_mesh(MeshData::cube());
    let m = Material { albedo: Vec3::splat(ALBEDO), specular: 0.0, ..Default::default() };
    let scale = Vec3::splat(12.0);
    s.add_object(plane, m, Mat4::from_scale(scale));
    // Back wall (z = -2, facing +Z) and left wall (x = -2, facing +X).
    let back = Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    s.add_object(plane, m, Mat4::from_scale_rotation_translation(scale, back, Vec3::new(0.0, 0.0, -2.0)));
    let left = Quat::from_rotation_arc(Vec3::Y, Vec3::X);
    s.add_object(plane, m, Mat4::from_scale_rotation_translation(scale, left, Vec3::new(-2.0, 0.0, 0.0)));
    s.add_object(cube, m, Mat4::from_translation(Vec3::new(-1.4, 0.5, -1.4)));
    s
}

/// The pixel a world point lands on (projected by hand from tan(fov/2) and the aspect).
fn pixel(s: &Scene, p: Vec3, w: u32, h: u32) -> (u32, u32) {
    oracle::pixel(&s.camera, p, w, h)
}

fn ssao(enabled: bool) -> Settings {
    Settings { ssao: SsaoSettings { enabled, ..Default::default() }, capture: true, ..Default::default() }
}

#[test]
fn ssao_darkens_creases_and_leaves_the_open_floor_at_full_ambient() {
    let gpu = Gpu::new();
    let s = corner_scene();
    let (w, h) = (160, 120);
    let off = gpu.render(&ssao(false), &s, w, h);
    let on = gpu.render(&ssao(true), &s, w, h);
    assert!(off.capture("ao").is_none(), "SSAO off has no AO image");
    let ao = on.capture("ao").expect("AO captured");
    let lum = |f: &vkdefer::render::RenderedFrame, (x, y): (u32, u32)| rgba16f(f.capture("accum").unwrap(), x, y)[1];
    let ambient = ALBEDO * AMBIENT;
    // Points on the floor: beside the box's +X face, in the floor/back-wall crease, and in
    // the open (over 2 radii from every other surface).
    let crease_box = pixel(&s, Vec3::new(-0.85, 0.0, -1.4), w, h);
    let crease_wall = pixel(&s, Vec3::new(0.4, 0.0, -1.95), w, h);
    let open = pixel(&s, Vec3::new(1.0, 0.0, 0.6), w, h);
    for (name, p) in [("box crease", crease_box), ("wall crease", crease_wall), ("open floor", open)] {
        // SSAO off: the ambient term is albedo × ambient, as before SSAO existed.
        let base = lum(&off, p);
        assert!((base - ambient).abs() < 2e-3, "{name} {p:?}: SSAO off gives {base}, want {ambient}");
        // The AO is half resolution (R16G16: AO, view z), upsampled with bilinear and depth
        // weights: the accumulation is the ambient term times a value between the 2x2 AO
        // texels around the pixel.
        let (qx, qy) = ((p.0 as i32 - 1) / 2, (p.1 as i32 - 1) / 2);
        let texels: Vec<f32> = [(0, 0), (1, 0), (0, 1), (1, 1)]
            .iter()
            .map(|(dx, dy)| {
                let (x, y) = ((qx + dx).clamp(0, ao.width as i32 - 1), (qy + dy).clamp(0, ao.height as i32 - 1));
                let t = ao.texel(x as u32, y as u32);
                common::f16_to_f32(u16::from_le_bytes([t[0], t[1]]))
            })
            .collect();
        let (lo, hi) = texels.iter().fold((1.0f32, 0.0f32), |(lo, hi), &t| (lo.min(t), hi.max(t)));
        let occlusion = (lo + hi) * 0.5;
        let lit = lum(&on, p);
        assert!(
            lit >= ambient * lo - 4e-3 && lit <= ambient * hi + 4e-3,
            "{name}: {lit} not within {ambient} x [{lo}, {hi}]"
        );
        if name == "open floor" {
            assert!(occlusion > 0.97, "{name} {p:?} is occluded: {occlusion}");
        } else {
            assert!(occlusion < 0.8, "{name} {p:?} is not darkened: {occlusion}");
        }
    }
    gpu.finish();
}

/// A wall 10 units in front of the camera, facing it, and a 1x1 panel parallel to it `gap`
/// units in front of it; ambient light only.
fn panel_before_wall(gap: f32) -> Scene {
    let camera =
        Camera { position: Vec3::ZERO, target: Vec3::new(0.0, 0.0, -1.0), up: Vec3::Y, fov_y_deg: 40.0, near: 0.1 };
    let mut s = Scene { camera, ambient: Vec3::splat(AMBIENT), background: Vec3::ZERO, ..Default::default() };
    let m = Material { albedo: Vec3::splat(ALBEDO), specular: 0.0, ..Default::default() };
    let facing_camera = Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2); // the plane's +Y to +Z
    let wall = s.add_mesh(MeshData::plane(40.0, 1.0));
    s.add_object(wall, m, Mat4::from_translation(Vec3::new(0.0, 0.0, -10.0)) * facing_camera);
    let panel = s.add_mesh(MeshData::plane(1.0, 1.0));
    s.add_object(panel, m, Mat4::from_translation(Vec3::new(0.0, 0.0, -10.0 + gap)) * facing_camera);
    s
}

/// The smallest blurred AO over the wall's texels (the AO capture's second channel is the
/// texel's view z: the wall's is -10, the panel's -10 + gap).
fn wall_ao_min(frame: &vkdefer::render::RenderedFrame) -> f32 {
    let ao = frame.capture("ao").expect("AO captured");
    let half = |t: &[u8], i: usize| common::f16_to_f32(u16::from_le_bytes([t[i], t[i + 1]]));
    let mut wall = Vec::new();
    for y in 0..ao.height {
        for x in 0..ao.width {
            let t = ao.texel(x, y);
            if (half(t, 2) + 10.0).abs() < 0.05 {
                wall.push(half(t, 0));
            }
        }
    }
    assert!(wall.len() as u32 > ao.width * ao.height / 2, "only {} wall texels", wall.len());
    wall.into_iter().fold(1.0, f32::min)
}

/// SSAO's range check: a sample counts as occluded by a surface `d` in front of the shaded
/// point only with the weight smoothstep(0, 1, radius / d). The panel 6 units in front of
/// the wall covers the projections of many of the wall's samples around its outline, yet
/// darkens the wall by at most that weight; 0.3 units in front (within the radius) each
/// sample on it counts in full, which shows the samples do reach the panel.
#[test]
fn an_occluder_far_in_front_of_a_distant_wall_does_not_darken_it() {
    let gpu = Gpu::new();
    let (w, h) = (160, 120);
    let settings = ssao(true);
    let SsaoSettings { radius, power, .. } = settings.ssao;
    assert_eq!((radius, power), (0.6, 1.5), "the bound below is worked out for these");
    // By hand: radius / gap = 0.6 / 6 = 0.1; smoothstep(0.1) = 3 (0.1)² − 2 (0.1)³ = 0.028.
    // Even with every one of the samples on the panel, AO = (1 − 0.028)^1.5 = 0.972^1.5
    // = 0.9583; the blur averages wall texels only, so none is darker (f16: 2e-3 margin).
    let far = wall_ao_min(&gpu.render(&settings, &panel_before_wall(6.0), w, h));
    assert!(far >= 0.9583 - 2e-3, "a panel 6 units in front darkens the wall to {far}, below 0.958");
    // Within the radius the weight is 1 (smoothstep(0.6 / 0.3 = 2) = 1): the wall around the
    // panel's outline loses at least a tenth.
    let near = wall_ao_min(&gpu.render(&settings, &panel_before_wall(0.3), w, h));
    assert!(near < 0.9, "a panel 0.3 units in front leaves the wall at {near}: the samples miss the panel");
    gpu.finish();
}

/// Directional lights beyond the first are occluded by SSAO like the first: the corner scene
/// lit by two equal directional lights has the accumulation of one at twice the radiance,
/// creases included (shadows off: only the first would cast one).
#[test]
fn extra_directional_lights_are_occluded_like_the_first() {
    let gpu = Gpu::new();
    let (w, h) = (160, 120);
    let dir = Vec3::new(-0.3, -1.0, -0.5);
    let lit = |lights: Vec<Light>, ao: bool| {
        let mut s = corner_scene();
        s.lights = lights;
        let settings = Settings { shadows: ShadowSettings { enabled: false, ..Default::default() }, ..ssao(ao) };
        gpu.render(&settings, &s, w, h)
    };
    let two = lit(vec![Light::directional(dir, Vec3::ONE, 0.5); 2], true);
    let one = lit(vec![Light::directional(dir, Vec3::ONE, 1.0)], true);
    let unoccluded = lit(vec![Light::directional(dir, Vec3::ONE, 1.0)], false);
    let (a, b, c) =
        (two.capture("accum").unwrap(), one.capture("accum").unwrap(), unoccluded.capture("accum").unwrap());
    let (mut worst, mut darkened) = (0.0f32, 0);
    for y in 0..h {
        for x in 0..w {
            let (pa, pb, pc) = (rgba16f(a, x, y)[1], rgba16f(b, x, y)[1], rgba16f(c, x, y)[1]);
            worst = worst.max((pa - pb).abs() / pb.max(1.0));
            // Where the AO takes a tenth or more of the lit value, the comparison means something.
            darkened += (pb < 0.9 * pc) as u32;
        }
    }
    assert!(darkened > 200, "the AO darkens only {darkened} pixels: the comparison proves little");
    assert!(worst < 4e-3, "two half-lights differ from one light by {worst} (relative): one is not occluded");
    gpu.finish();
}

#[test]
fn ssao_plan_stores_depth_and_normal_and_adds_its_passes() {
    let gpu = Gpu::new();
    let s = corner_scene();
    let names = |r: &Renderer| r.plan().passes.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    let base = Settings { ssao: SsaoSettings { enabled: false, ..Default::default() }, ..Default::default() };
    let off = Renderer::new(&gpu.device, &base, &s).unwrap();
    assert_eq!(names(&off), ["scene"]);
    for (i, a) in off.plan().attachments.iter().enumerate() {
        assert_eq!(off.plan().stored(i as u32), a.slot == Slot::Output, "{}", a.name);
    }
    for preset in vkdefer::render::Preset::ALL {
        let settings =
            Settings { gbuffer: preset, ssao: SsaoSettings { enabled: true, ..Default::default() }, ..base.clone() };
        let on = Renderer::new(&gpu.device, &settings, &s).unwrap();
        let plan = on.plan();
        assert_eq!(names(&on), ["gbuffer", "ssao", "ssao_blur", "lighting"]);
        let normals: Vec<u32> = preset.normal_targets().iter().map(|&i| plan.find(Slot::GBuffer(i)).unwrap()).collect();
        let depth = plan.find(Slot::Depth).unwrap();
        for &a in normals.iter().chain([&depth]) {
            let att = &plan.attachments[a as usize];
            assert!(plan.stored(a), "{} stored", att.name);
            assert!(att.usage.contains(U::SAMPLED) && !att.transient(), "{} sampled", att.name);
        }
        let ssao = plan.subpasses.iter().find(|s| s.name == "ssao").unwrap();
        assert_eq!(ssao.samples, [&[depth][..], &normals].concat());
        assert!(normals.contains(&plan.find(Slot::GBuffer(preset.normal_target())).unwrap()));
        // The accumulation never leaves the lighting pass.
        assert!(!plan.stored(plan::ACCUM) && plan.attachments[plan::ACCUM as usize].transient());
    }
    drop(off);
    // What was created: the render passes and image usages as Vulkan received them.
    use ash::vk::{AttachmentLoadOp as Load, AttachmentStoreOp as Store};
    use vkdefer::vk::Created;
    let depth_format = gpu.device.depth_format;
    for (preset, normals) in [
        (vkdefer::render::Preset::Compact, &["gbuffer.normal_roughness"][..]),
        (vkdefer::render::Preset::Wide, &["gbuffer.normal_roughness"][..]),
        (
            vkdefer::render::Preset::Report,
            &["gbuffer.normal", "gbuffer.tangent", "gbuffer.binormal", "gbuffer.normal_map"][..],
        ),
    ] {
        let settings =
            Settings { gbuffer: preset, ssao: SsaoSettings { enabled: true, ..Default::default() }, ..base.clone() };
        let created = common::created_for(&gpu, &settings, &s, 48, 32);
        let passes: Vec<_> = created
            .iter()
            .filter_map(|c| match c {
                Created::RenderPass { name, attachments } => Some((name.as_str(), attachments)),
                _ => None,
            })
            .collect();
        let image = |n: &str| {
            created
                .iter()
                .find_map(|c| match c {
                    Created::Image { name, usage, extent, .. } if name == n => Some((*usage, *extent)),
                    _ => None,
                })
                .unwrap_or_else(|| panic!("{preset:?}: no image {n} in {created:?}"))
        };
        assert_eq!(passes.len(), 4, "{preset:?}: G-buffer, SSAO, blur, lighting: {passes:?}");
        // The G-buffer pass stores depth and the normal targets; the lighting pass loads depth.
        let gbuffer_pass = passes[0].1;
        let depth_att = gbuffer_pass.iter().find(|a| a.format == depth_format).expect("depth in the G-buffer pass");
        assert_eq!((depth_att.load_op, depth_att.store_op), (Load::CLEAR, Store::STORE), "{preset:?}");
        let lighting = passes[3].1;
        let depth_in = lighting.iter().find(|a| a.format == depth_format).expect("depth in the lighting pass");
        assert_eq!(depth_in.load_op, Load::LOAD, "{preset:?}: the lighting pass loads depth");
        // SSAO samples depth and the normals: sampled images, not transient.
        for n in ["depth"].iter().chain(normals) {
            let (usage, _) = image(n);
            assert!(
                usage.contains(U::SAMPLED) && !usage.contains(U::TRANSIENT_ATTACHMENT),
                "{preset:?} {n}: {usage:?}"
            );
        }
        // The accumulation stays transient; the AO images are half resolution.
        assert!(image("accum").0.contains(U::TRANSIENT_ATTACHMENT), "{preset:?}: accum");
        for n in ["ao.raw", "ao"] {
            let (usage, extent) = image(n);
            assert_eq!((extent.width, extent.height), (24, 16), "{preset:?} {n}");
            assert!(usage.contains(U::SAMPLED | U::COLOR_ATTACHMENT), "{preset:?} {n}: {usage:?}");
        }
        // The split frame keeps the whole G-buffer for the lighting pass, which loads it.
        let targets = preset.targets().len();
        assert_eq!(gbuffer_pass.len(), 1 + targets, "{preset:?}: {gbuffer_pass:?}");
        assert!(gbuffer_pass.iter().all(|a| a.store_op == Store::STORE), "{preset:?}: {gbuffer_pass:?}");
        let loaded = lighting.iter().filter(|a| a.load_op == Load::LOAD).count();
        assert_eq!(loaded, 1 + targets, "{preset:?}: the lighting pass loads depth and the G-buffer: {lighting:?}");
    }
    gpu.finish();
}

/// Black background, one white quad of `size_px` pixels centred at pixel-space `centre`
/// (x, y from the top left), lit by `value` of ambient: the accumulation is `value` there, 0
/// elsewhere.
fn bright_quad(w: u32, h: u32, centre: (f32, f32), size_px: f32, value: f32) -> Scene {
    let camera = Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, up: Vec3::Y, fov_y_deg: 40.0, near: 0.1 };
    let mut s = Scene { camera, ambient: Vec3::splat(value), background: Vec3::ZERO, ..Default::default() };
    let plane = s.add_mesh(MeshData::plane(1.0, 1.0));
    let (origin, dir) = oracle::ray(&s.camera, centre.0 - 0.5, centre.1 - 0.5, w, h);
    let at = origin + dir * (5.0 / -dir.z);
    let pixel_size = 2.0 * 5.0 * (20f32).to_radians().tan() / h as f32;
    let facing = Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    let m = Material { albedo: Vec3::ONE, specular: 0.0, ..Default::default() };
    s.add_object(plane, m, Mat4::from_scale_rotation_translation(Vec3::splat(pixel_size * size_px), facing, at));
    s
}

fn bloom(threshold: f32, intensity: f32) -> Settings {
    Settings {
        bloom: BloomSettings { enabled: true, threshold, intensity, ..Default::default() },
        tonemap: Tonemap::None,
        capture: true,
        ..Default::default()
    }
}

fn sum_rgb(c: &vkdefer::render::Capture) -> f32 {
    let mut sum = 0.0;
    for y in 0..c.height {
        for x in 0..c.width {
            sum += rgba16f(c, x, y)[1];
        }
    }
    sum
}

#[test]
fn bloom_spreads_a_bright_pixel_with_the_intensity_of_its_energy() {
    let gpu = Gpu::new();
    // Large enough that the deepest level's halo stays clear of the borders (clamped taps
    // there would duplicate energy).
    let (w, h) = (192, 192);
    let (value, threshold, intensity) = (6.0, 1.0, 0.25);
    let s = bright_quad(w, h, (90.5, 101.5), 0.6, value);
    let on = gpu.render(&bloom(threshold, intensity), &s, w, h);
    let accum = on.capture("accum").unwrap();
    let lit: Vec<(u32, u32)> =
        (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| rgba16f(accum, x, y)[1] > 0.0).collect();
    assert_eq!(lit.len(), 1, "one bright pixel: {lit:?}");
    assert!((rgba16f(accum, lit[0].0, lit[0].1)[1] - value).abs() < 0.01);
    // The top upsample level holds one copy of the bright energy per level; the tonemap adds
    // it (tent-upsampled, which keeps the sum) scaled by intensity / levels.
    let top = on.capture("bloom.up.1").unwrap();
    let levels = BloomSettings::default().levels as f32;
    let halo_energy = sum_rgb(top) * 4.0 * intensity / levels;
    let want = intensity * (value - threshold);
    assert!((halo_energy - want).abs() < 0.03 * want, "halo energy {halo_energy}, want {want}");
    // The tonemap pass adds exactly that: around the pixel (black in the accumulation) the
    // final image (tonemap none, exposure 1) is a bilinear tap of the top level times
    // intensity / levels, wherever it is well above 8-bit sRGB steps (0.0004 at 0.005).
    let (tw, th) = (top.width as i32, top.height as i32);
    let texel = |x: i32, y: i32| rgba16f(top, x.clamp(0, tw - 1) as u32, y.clamp(0, th - 1) as u32)[1];
    let bilinear = |px: u32, py: u32| {
        let (fx, fy) = ((px as f32 + 0.5) / w as f32 * tw as f32 - 0.5, (py as f32 + 0.5) / h as f32 * th as f32 - 0.5);
        let (x0, y0) = (fx.floor() as i32, fy.floor() as i32);
        let (ax, ay) = (fx - x0 as f32, fy - y0 as f32);
        let row = |y| texel(x0, y) * (1.0 - ax) + texel(x0 + 1, y) * ax;
        row(y0) * (1.0 - ay) + row(y0 + 1) * ay
    };
    let mut compared = 0;
    for py in lit[0].1 - 8..=lit[0].1 + 8 {
        for px in lit[0].0 - 8..=lit[0].0 + 8 {
            let want = bilinear(px, py) * intensity / levels;
            if (px, py) == lit[0] || !(0.003..0.9).contains(&want) {
                continue;
            }
            let got = vkdefer::render::srgb_to_linear(on.image.get_pixel(px, py)[1] as f32 / 255.0);
            assert!((got - want).abs() <= 0.0005 + 0.03 * want, "({px},{py}): halo {got}, want {want}");
            compared += 1;
        }
    }
    assert!(compared >= 8, "only {compared} halo pixels to compare");
    eprintln!("bloom: {compared} halo pixels equal the scaled top level");
    // The final image: brighter around the pixel, fading with distance.
    let off = gpu.render(&Settings { bloom: BloomSettings::default(), ..bloom(threshold, intensity) }, &s, w, h);
    let (x, y) = lit[0];
    let gain = |dx: i32| {
        let p = ((x as i32 + dx) as u32, y);
        on.image.get_pixel(p.0, p.1)[1] as i32 - off.image.get_pixel(p.0, p.1)[1] as i32
    };
    let profile: Vec<i32> = (-12..=12).map(gain).collect();
    assert!(gain(1) > gain(4) && gain(4) > gain(12) && gain(12) >= 0, "{profile:?}");
    assert!(gain(2) > 0);
    gpu.finish();
}

#[test]
fn bloom_halo_is_symmetric_and_nothing_below_the_threshold_changes() {
    let gpu = Gpu::new();
    let (w, h) = (64, 64);
    // A 2x2 block at the image centre: every level of the chain is symmetric about it.
    let s = bright_quad(w, h, (32.0, 32.0), 1.8, 6.0);
    let on = gpu.render(&bloom(1.0, 0.3), &s, w, h);
    let top = on.capture("bloom.up.1").unwrap();
    let g = |x: u32, y: u32| rgba16f(top, x, y)[1];
    let peak = g(15, 15);
    assert!(peak > 0.0);
    for y in 0..32 {
        for x in 0..32 {
            let v = g(x, y);
            for m in [g(31 - x, y), g(x, 31 - y), g(y, x)] {
                assert!((v - m).abs() <= 2e-3 * peak.max(v), "({x},{y}) {v} vs mirror {m}");
            }
        }
    }
    // Below the threshold the image is exactly the one without bloom.
    let dim = bright_quad(w, h, (32.0, 32.0), 1.8, 0.9);
    let with = gpu.render(&bloom(1.0, 0.3), &dim, w, h);
    let without = gpu.render(&Settings { bloom: BloomSettings::default(), ..bloom(1.0, 0.3) }, &dim, w, h);
    assert!(with.image.as_raw() == without.image.as_raw(), "bloom changed a scene below its threshold");
    assert!(with.image.get_pixel(32, 32)[1] > 200, "the block is there");
    gpu.finish();
}

/// A wall filling the view, ambient light only.
fn wall(ambient: f32) -> Scene {
    let camera =
        Camera { position: Vec3::new(0.0, 0.0, 3.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 40.0, near: 0.1 };
    let mut s = Scene { camera, ambient: Vec3::splat(ambient), background: Vec3::ZERO, ..Default::default() };
    let plane = s.add_mesh(MeshData::plane(20.0, 1.0));
    let m = Material { albedo: Vec3::splat(0.5), specular: 0.0, ..Default::default() };
    s.add_object(plane, m, Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2));
    s
}

#[test]
fn auto_exposure_maps_the_mean_luminance_to_middle_grey() {
    let gpu = Gpu::new();
    let want = (vkdefer::render::linear_to_srgb(Tonemap::Aces.apply(vkdefer::render::exposure::KEY)) * 255.0).round();
    let mut fixed = Vec::new();
    for ambient in [0.3, 4.0] {
        let s = wall(ambient);
        for renderer in [RendererKind::Deferred, RendererKind::Forward] {
            let settings = Settings { renderer, auto_exposure: true, ..Default::default() };
            let mut r = Renderer::new(&gpu.device, &settings, &s).unwrap();
            let f = r.render(32, 24).unwrap();
            let luminance = 0.5 * ambient;
            let e = r.exposure();
            assert!((e * luminance / 0.18 - 1.0).abs() < 0.02, "ambient {ambient}: exposure {e}");
            let got = f.image.get_pixel(16, 12)[1] as f32;
            assert!((got - want).abs() <= 1.0, "ambient {ambient} {renderer:?}: {got}, want {want}");
        }
        // With bloom the tonemap pass meters.
        let settings = Settings {
            auto_exposure: true,
            bloom: BloomSettings { enabled: true, ..Default::default() },
            ..Default::default()
        };
        let f = gpu.render(&settings, &s, 32, 24);
        assert!((f.image.get_pixel(16, 12)[1] as f32 - want).abs() <= 1.0);
        fixed.push(gpu.render(&Settings::default(), &s, 32, 24).image.get_pixel(16, 12)[1]);
    }
    assert!(fixed[1] > fixed[0] + 50, "fixed exposure follows the light: {fixed:?}");
    gpu.assert_clean();
    gpu.finish();
}

#[test]
fn light_bulbs_emit_the_light_radiance_where_the_light_is() {
    let gpu = Gpu::new();
    let (w, h) = (64, 48);
    // A wall behind a point light; the bulb sits between the camera and the wall.
    let mut s = wall(0.0);
    let light = vkdefer::scene::Light::point(
        Vec3::new(0.4, 0.2, 1.0),
        Vec3::new(1.0, 0.5, 0.25),
        2.0,
        vkdefer::scene::Attenuation::default(),
    );
    s.lights.push(light.clone());
    let at = pixel(&s, Vec3::new(0.4, 0.2, 1.0), w, h);
    for renderer in [RendererKind::Deferred, RendererKind::Forward] {
        let with = Settings { renderer, bulbs: true, capture: true, ..Default::default() };
        let on = gpu.render(&with, &s, w, h);
        let off = gpu.render(&Settings { bulbs: false, ..with }, &s, w, h);
        let c = rgba16f(on.capture("accum").unwrap(), at.0, at.1);
        let want = light.radiance();
        assert!((Vec3::new(c[0], c[1], c[2]) - want).abs().max_element() < 2e-3, "{renderer:?}: {c:?} vs {want}");
        let lit = rgba16f(off.capture("accum").unwrap(), at.0, at.1);
        assert!(Vec3::new(lit[0], lit[1], lit[2]).distance(want) > 0.5, "{renderer:?}: no bulb without bulbs");
        // Away from the bulb the two frames are the same.
        let far = (2, 2);
        assert_eq!(on.image.get_pixel(far.0, far.1), off.image.get_pixel(far.0, far.1));
    }
    gpu.finish();
}
