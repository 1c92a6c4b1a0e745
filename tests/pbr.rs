//! Physically based shading and image-based lighting, against oracles worked out here:
//! the white furnace, the split-sum table and the prefiltered environment against
//! brute-force integration (the BRDF itself against its formula: shading.rs).

mod common;

use common::{rgba16f, Gpu};
use glam::{Mat4, Vec3};
use std::f32::consts::PI;
use std::sync::Arc;
use vkdefer::render::environment::{brdf_scale_bias, mip_chain, prefiltered, uv_to_direction, Equirect};
use vkdefer::render::{RendererKind, Settings};
use vkdefer::scene::{Camera, Material, MeshData, Scene};

/// A row of spheres of base colour 1 (metallic `metallic`, roughness 0.05 .. 1) under a
/// uniform environment of radiance 1: flat ambient, or an environment map when `map`.
fn furnace(metallic: f32, map: bool) -> Scene {
    let mut s = Scene {
        camera: Camera {
            position: Vec3::new(0.0, 0.0, 6.0),
            target: Vec3::ZERO,
            fov_y_deg: 40.0,
            ..Default::default()
        },
        ambient: if map { Vec3::ZERO } else { Vec3::ONE },
        background: Vec3::ZERO,
        environment: map.then(|| Arc::new(Equirect::uniform(Vec3::ONE))),
        ..Default::default()
    };
    let sphere = s.add_mesh(MeshData::sphere(48, 24));
    for (i, roughness) in [0.05f32, 0.25, 0.5, 0.75, 1.0].into_iter().enumerate() {
        let m = Material { albedo: Vec3::ONE, metallic, roughness, ..Default::default() };
        let at = Mat4::from_translation(Vec3::new(i as f32 * 1.4 - 2.8, 0.0, 0.0)) * Mat4::from_scale(Vec3::splat(0.6));
        s.add_object(sphere, m, at);
    }
    s
}

#[test]
fn white_furnace_returns_what_it_receives() {
    // A non-absorbing surface (base colour 1) in a uniform environment of radiance 1 sends
    // back radiance 1 in every direction, whatever its roughness or metalness, once the
    // energy single scattering loses is added back (multiple-scattering compensation). The
    // accumulation (HDR, before tonemapping) of every sphere pixel: never above 1, within
    // 2% of it. Flat ambient and an environment map (SH irradiance, prefiltered cube), the
    // deferred presets and the forward renderer.
    let gpu = Gpu::new();
    let (w, h) = (320, 96);
    for map in [false, true] {
        for metallic in [0.0, 1.0] {
            let scene = furnace(metallic, map);
            let mut configs: Vec<Settings> = vkdefer::render::Preset::ALL
                .iter()
                .map(|&p| Settings { gbuffer: p, capture: true, ..Default::default() })
                .collect();
            configs.push(Settings { renderer: RendererKind::Forward, capture: true, ..Default::default() });
            for mut settings in configs {
                settings.ssao.enabled = false;
                settings.bloom.enabled = false;
                let frame = gpu.render(&settings, &scene, w, h);
                let (depth, accum) = (frame.capture("depth").unwrap(), frame.capture("accum").unwrap());
                let (mut n, mut worst) = (0, 0.0f32);
                for y in 0..h {
                    for x in 0..w {
                        if depth.depth(x, y) <= 0.0 {
                            continue;
                        }
                        let v = rgba16f(accum, x, y);
                        for c in &v[..3] {
                            assert!(
                                *c <= 1.0 + 2e-3,
                                "{:?} {:?} metallic {metallic} map {map}: ({x},{y}) returns {c} > 1",
                                settings.renderer,
                                settings.gbuffer
                            );
                            worst = worst.max((c - 1.0).abs());
                        }
                        n += 1;
                    }
                }
                assert!(n > 1000, "the spheres cover {n} pixels");
                assert!(
                    worst <= 0.02,
                    "{:?} {:?} metallic {metallic} map {map}: off by up to {worst}",
                    settings.renderer,
                    settings.gbuffer
                );
            }
        }
    }
    gpu.finish();
}

/// GGX with α = r², the Smith height-correlated visibility, Schlick's weight: the
/// specular lobe's directional albedo split into what multiplies F0 and F90, integrated
/// over the hemisphere by the midpoint rule in (cos θ, φ) (not importance sampling, as the
/// renderer's table is made).
fn brute_scale_bias(ndv: f32, roughness: f32) -> (f32, f32) {
    let a = roughness.max(0.045).powi(2);
    let a2 = a * a;
    let v = Vec3::new((1.0 - ndv * ndv).sqrt(), 0.0, ndv);
    let (nt, np) = (2000, 400);
    let (mut sa, mut sb) = (0.0f64, 0.0f64);
    for i in 0..nt {
        let ct = (i as f32 + 0.5) / nt as f32; // cos θ of l, uniform: dω = dcosθ dφ
        let st = (1.0 - ct * ct).sqrt();
        for j in 0..np {
            let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
            let l = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
            let hv = (l + v).normalize();
            let ndh = hv.z;
            let d = a2 / (PI * (ndh * ndh * (a2 - 1.0) + 1.0).powi(2));
            let vis = 0.5 / (ct * (ndv * ndv * (1.0 - a2) + a2).sqrt() + ndv * (ct * ct * (1.0 - a2) + a2).sqrt());
            let fc = (1.0 - v.dot(hv)).powi(5);
            let f = (d * vis * ct) as f64 * (1.0 / nt as f64) * (2.0 * PI as f64 / np as f64);
            sa += (1.0 - fc) as f64 * f;
            sb += fc as f64 * f;
        }
    }
    (sa as f32, sb as f32)
}

#[test]
fn split_sum_table_matches_brute_force_integration() {
    // From roughness 0.3: below it the midpoint rule cannot resolve the lobe's peak.
    for roughness in [0.3f32, 0.6, 1.0] {
        for ndv in [0.1f32, 0.5, 0.9] {
            let [a, b] = brdf_scale_bias(ndv, roughness, 512);
            let (ea, eb) = brute_scale_bias(ndv, roughness);
            assert!(
                (a - ea).abs() < 0.01 + 0.02 * ea && (b - eb).abs() < 0.01 + 0.02 * eb,
                "n.v {ndv} roughness {roughness}: table ({a}, {b}), integral ({ea}, {eb})"
            );
            assert!(a + b <= 1.0 + 1e-3, "single scattering reflects at most what arrives");
        }
    }
    // Rough surfaces lose energy to single scattering: what the compensation adds back.
    let [a, b] = brdf_scale_bias(0.5, 1.0, 512);
    assert!(a + b < 0.9, "a rough lobe loses energy: {}", a + b);
}

#[test]
fn prefiltered_environment_matches_brute_force_integration() {
    // An environment with a bright band above and a dark ground, coloured by azimuth. The
    // split-sum prefilter (n = v = r) is ∫ L(l) D(h) n·l dl / ∫ D(h) n·l dl over the upper
    // hemisphere of n; here summed over every texel of the map with its solid angle.
    let (w, h) = (128u32, 64u32);
    let texels = (0..w * h)
        .map(|i| {
            let d =
                uv_to_direction(glam::Vec2::new(((i % w) as f32 + 0.5) / w as f32, ((i / w) as f32 + 0.5) / h as f32));
            let sky = (d.y.max(0.0) * 4.0).min(1.0) * 3.0 + 0.1;
            Vec3::new(sky * (1.0 + 0.5 * d.x), sky, sky * (1.0 + 0.5 * d.z))
        })
        .collect();
    let env = Equirect { width: w, height: h, texels };
    let levels = mip_chain(&env);
    for n in [Vec3::Y, Vec3::new(0.6, 0.3, -0.74).normalize(), Vec3::new(-0.2, -0.9, 0.38).normalize()] {
        for roughness in [0.4f32, 0.7, 1.0] {
            let a = roughness * roughness;
            let a2 = a * a;
            let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
            for y in 0..h {
                let theta = (y as f32 + 0.5) / h as f32 * PI;
                let d_omega = (2.0 * PI / w as f32) * (PI / h as f32) * theta.sin();
                for x in 0..w {
                    let uv = glam::Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                    let l = uv_to_direction(uv);
                    let ndl = n.dot(l);
                    if ndl <= 0.0 {
                        continue;
                    }
                    let ndh = (n + l).normalize().dot(n);
                    let d = a2 / (PI * (ndh * ndh * (a2 - 1.0) + 1.0).powi(2));
                    sum += env.texels[(y * w + x) as usize] * d * ndl * d_omega;
                    weight += d * ndl * d_omega;
                }
            }
            let want = sum / weight;
            let got = prefiltered(&levels, n, roughness, 16);
            let err = ((got - want) / want).abs().max_element();
            // Mip-filtered samples trade noise for bias: the lobe's rare tail samples read
            // blurred levels, which on this 30:1 sky over ground mix sky across the horizon.
            assert!(
                err < 0.10,
                "n {n} roughness {roughness}: prefiltered {got}, integral {want} ({:.1}%)",
                err * 100.0
            );
        }
    }
}

/// A black plane facing the camera that emits `emissive`, half hidden behind a non-emissive
/// grey box; no lights, no ambient.
fn emissive_scene(emissive: Vec3) -> Scene {
    let mut s = Scene {
        camera: Camera {
            position: Vec3::new(0.0, 0.0, 4.0),
            target: Vec3::ZERO,
            fov_y_deg: 50.0,
            ..Default::default()
        },
        ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        ..Default::default()
    };
    let plane = s.add_mesh(MeshData::plane(6.0, 1.0));
    let m = Material { albedo: Vec3::ZERO, specular: 0.0, emissive, ..Default::default() };
    s.add_object(plane, m, Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2));
    let cube = s.add_mesh(MeshData::cube());
    let grey = Material { albedo: Vec3::splat(0.5), ..Default::default() };
    s.add_object(
        cube,
        grey,
        Mat4::from_translation(Vec3::new(1.5, 0.0, 1.0)) * Mat4::from_scale(Vec3::new(3.0, 6.0, 1.0)),
    );
    s
}

#[test]
fn emission_reaches_the_accumulation_where_the_surface_is_seen() {
    // The deferred path adds emission in its FORWARD subpass over the G-buffer pass's depth:
    // the visible emitter's pixels hold exactly its radiance, those behind the box none (the
    // box is lit by nothing). Every preset and the forward reference, which shades emission
    // in its opaque pass.
    let gpu = Gpu::new();
    let e = Vec3::new(0.5, 0.25, 0.125);
    let scene = emissive_scene(e);
    let (w, h) = (64, 48);
    let mut configs: Vec<Settings> = vkdefer::render::Preset::ALL
        .iter()
        .map(|&p| Settings { gbuffer: p, capture: true, ..Default::default() })
        .collect();
    configs.push(Settings { renderer: RendererKind::Forward, capture: true, ..Default::default() });
    for mut settings in configs {
        settings.ssao.enabled = false;
        settings.bloom.enabled = false;
        settings.bulbs = false;
        let frame = gpu.render(&settings, &scene, w, h);
        let accum = frame.capture("accum").unwrap();
        let label = format!("{:?} {:?}", settings.renderer, settings.gbuffer);
        // Left of centre: the emitter; right: the box in front of it.
        for y in [12, 24, 36] {
            let v = rgba16f(accum, 8, y);
            for c in 0..3 {
                assert!((v[c] - e[c]).abs() <= 1e-3 * e[c].max(1.0), "{label}: emitter at (8,{y}) shows {v:?}");
            }
            let v = rgba16f(accum, 56, y);
            assert!(v[..3].iter().all(|&c| c == 0.0), "{label}: the box at (56,{y}) shows {v:?}");
        }
    }
    gpu.finish();
}

#[test]
fn the_sky_shows_the_environment() {
    // Behind the scene the environment map replaces the background colour, seen along each
    // pixel's ray: a map bright above the horizon (radiance 2) and dark below (0.25), split
    // at the horizon, seen by a camera looking along -Z: the top rows show 2, the bottom rows
    // 0.25 (away from the horizon, where the cube's bilinear filter blends the two).
    let gpu = Gpu::new();
    let (w, h) = (64u32, 32u32);
    let texels = (0..w * h).map(|i| if (i / w) < h / 2 { Vec3::splat(2.0) } else { Vec3::splat(0.25) }).collect();
    let mut scene = Scene {
        camera: Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, fov_y_deg: 60.0, ..Default::default() },
        background: Vec3::new(0.0, 1.0, 0.0),
        environment: Some(Arc::new(Equirect { width: w, height: h, texels })),
        ..Default::default()
    };
    let far = scene.add_mesh(MeshData::cube());
    scene.add_object(far, Material::default(), Mat4::from_translation(Vec3::new(0.0, 0.0, 50.0)));
    let settings = Settings { capture: true, ..Default::default() };
    let frame = gpu.render(&settings, &scene, 48, 32);
    let accum = frame.capture("accum").unwrap();
    for x in [4, 24, 44] {
        let (top, bottom) = (rgba16f(accum, x, 2), rgba16f(accum, x, 29));
        assert!((top[0] - 2.0).abs() < 0.03 && (top[1] - 2.0).abs() < 0.03, "sky above at x {x}: {top:?}");
        assert!((bottom[1] - 0.25).abs() < 0.01, "ground below at x {x}: {bottom:?}");
    }
    // Without the environment: the background colour.
    scene.environment = None;
    let frame = gpu.render(&settings, &scene, 48, 32);
    let v = rgba16f(frame.capture("accum").unwrap(), 24, 2);
    assert_eq!([v[0], v[1], v[2]], [0.0, 1.0, 0.0], "the background");
    gpu.finish();
}

#[test]
fn metal_rough_spheres_highlights_fall_with_roughness_and_metals_tint_them() {
    // MetalRoughSpheresNoTextures (staged): spheres of metallic x roughness factors. Lit by
    // one directional light from the camera, no ambient, the specular peak at each sphere's
    // centre is GGX's D(1) = 1 / (pi alpha^2) times F and V: it must fall with roughness
    // along every row of equal metallic. The spheres' centres come from the model's own
    // node transforms (projected here), their roughness from their materials. From
    // roughness 1/3 up: below it the peak is narrower than a pixel at this size.
    let path = common::assets(&["gltf/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf"])
        .join("gltf/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf");
    let model = vkdefer::scene::load_model(&path, &vkdefer::scene::LoadOptions { strict: true }).unwrap();
    let (lo, hi) = model.bounds;
    let centre = (lo + hi) * 0.5;
    let mut scene = Scene {
        camera: Camera {
            position: centre + Vec3::new(0.0, 0.0, 0.02),
            target: centre,
            fov_y_deg: 30.0,
            near: 1e-3,
            ..Default::default()
        },
        ambient: Vec3::ZERO,
        background: Vec3::ZERO,
        ..Default::default()
    };
    let parts = model.append_to(&mut scene);
    let mut spheres = Vec::new();
    for (mesh, material, transform) in parts {
        let (a, b) = scene.meshes[mesh].bounds();
        // The sphere meshes (the labels are flat text meshes).
        if ((b - a).x - (b - a).z).abs() < 1e-5 && (b - a).x > 5e-4 {
            spheres.push((transform.transform_point3((a + b) * 0.5), material));
        }
        scene.add_object(mesh, material, transform);
    }
    assert!(spheres.len() >= 49, "{} spheres", spheres.len());
    scene.lights.push(vkdefer::scene::Light::directional(Vec3::NEG_Z, Vec3::ONE, 3.0));
    let (w, h) = (512u32, 512u32);
    let gpu = Gpu::new();
    let mut settings = Settings { capture: true, ..Default::default() };
    settings.ssao.enabled = false;
    let frame = gpu.render(&settings, &scene, w, h);
    let accum = frame.capture("accum").unwrap();
    // The brightest green value within 3 pixels of each sphere's projected centre.
    let cam = scene.camera;
    let peak = |p: Vec3| {
        let (x, y, _) = common::oracle::project(&cam, p, w, h).expect("in front of the camera");
        let (x, y) = (x as i32, y as i32);
        let mut best = 0.0f32;
        for dy in -3..=3 {
            for dx in -3..=3 {
                let (px, py) = ((x + dx).clamp(0, w as i32 - 1) as u32, (y + dy).clamp(0, h as i32 - 1) as u32);
                best = best.max(rgba16f(accum, px, py)[1]);
            }
        }
        best
    };
    let mut rows: Vec<(f32, Vec<(f32, f32)>)> = Vec::new();
    for (p, m) in &spheres {
        if m.roughness < 0.3 {
            continue;
        }
        let key = (m.metallic * 100.0).round() / 100.0;
        let v = peak(*p);
        match rows.iter_mut().find(|r| r.0 == key && r.1.len() < 16) {
            Some(r) => r.1.push((m.roughness, v)),
            None => rows.push((key, vec![(m.roughness, v)])),
        }
    }
    // A yellow sphere's highlight (base colour 0.60, 0.44, 0.012): a metal reflects with its
    // base colour (F0 = base: blue / red = 0.012 / 0.60, 2%), a dielectric with the light's
    // (F0 = 4% grey, the same in every channel, over a yellow diffuse of about 0.55 in red):
    // at roughness 1/3 to 1/2 the grey peak is 0.15 to 0.8, so blue / red is 0.2 or more.
    let peak_rgb = |p: Vec3| {
        let (x, y, _) = common::oracle::project(&cam, p, w, h).expect("in front of the camera");
        let mut best = [0.0f32; 4];
        for dy in -3..=3 {
            for dx in -3..=3 {
                let (px, py) =
                    ((x as i32 + dx).clamp(0, w as i32 - 1) as u32, (y as i32 + dy).clamp(0, h as i32 - 1) as u32);
                let v = rgba16f(accum, px, py);
                if v[0] > best[0] {
                    best = v;
                }
            }
        }
        best
    };
    let (mut metals, mut dielectrics) = (0, 0);
    for (p, m) in spheres.iter().filter(|(_, m)| m.albedo.z < 0.1 * m.albedo.x && (0.3..0.55).contains(&m.roughness)) {
        let v = peak_rgb(*p);
        let blue = v[2] / v[0];
        if m.metallic > 0.99 {
            assert!(blue < 0.05, "a yellow metal's highlight takes its colour: {v:?}");
            metals += 1;
        } else if m.metallic < 0.01 {
            assert!(blue > 0.15, "a yellow dielectric's highlight is the light's white: {v:?}");
            dielectrics += 1;
        }
    }
    assert!(metals >= 1 && dielectrics >= 1, "{metals} yellow metals and {dielectrics} yellow dielectrics checked");
    let mut checked = 0;
    for (metallic, mut row) in rows {
        row.sort_by(|a, b| a.0.total_cmp(&b.0));
        row.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-4);
        for pair in row.windows(2) {
            assert!(
                pair[1].1 < pair[0].1,
                "metallic {metallic}: the peak rises from roughness {} ({}) to {} ({})",
                pair[0].0,
                pair[0].1,
                pair[1].0,
                pair[1].1
            );
            checked += 1;
        }
    }
    assert!(checked >= 6, "{checked} roughness steps compared");
    gpu.finish();
}

#[test]
fn grazing_light_matches_the_brdf_where_fresnel_dominates() {
    // A glossy dielectric floor seen at a grazing angle, lit by a directional light from the
    // mirror direction: at the centre h = n and v.h = n.v = sin(7 degrees), where Schlick's
    // (1 - v.h)^5 lifts F from 4% to about 45%. Each pixel's HDR value against the BRDF
    // written from the specification (oracle::pbr), deferred (report) and forward.
    let camera = Camera {
        position: Vec3::new(0.0, 1.0, 8.0),
        target: Vec3::ZERO,
        fov_y_deg: 30.0,
        near: 0.1,
        ..Default::default()
    };
    let v0 = (camera.position - camera.target).normalize();
    let l = Vec3::new(-v0.x, v0.y, -v0.z); // v reflected about +Y
    let mut scene = Scene { camera, ambient: Vec3::ZERO, background: Vec3::ZERO, ..Default::default() };
    let plane = scene.add_mesh(MeshData::plane(40.0, 1.0));
    let m = Material { albedo: Vec3::splat(0.5), roughness: 0.3, ..Default::default() };
    scene.add_object(plane, m, Mat4::IDENTITY);
    scene.lights.push(vkdefer::scene::Light::directional(-l, Vec3::ONE, 2.0));
    let (w, h) = (64u32, 48u32);
    let gpu = Gpu::new();
    for settings in [
        Settings { gbuffer: vkdefer::render::Preset::Report, capture: true, ..Default::default() },
        Settings { renderer: RendererKind::Forward, capture: true, ..Default::default() },
    ] {
        let mut settings = settings;
        settings.ssao.enabled = false;
        settings.bloom.enabled = false;
        let frame = gpu.render(&settings, &scene, w, h);
        let accum = frame.capture("accum").unwrap();
        let mut checked = 0;
        for (x, y) in [(32, 25), (20, 26), (44, 26), (32, 30), (32, 36)] {
            let (o, d) = common::oracle::ray(&scene.camera, x as f32, y as f32, w, h);
            let p = o + d * (-o.y / d.y);
            let v = (scene.camera.position - p).normalize();
            let want =
                common::oracle::pbr(Vec3::Y, l, v, m.albedo, m.metallic, m.roughness, m.specular, Vec3::splat(2.0));
            let got = rgba16f(accum, x, y);
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() <= 0.01 * want[c] + 1e-3,
                    "{:?}: ({x},{y}) {got:?} vs the BRDF {want}",
                    settings.renderer
                );
            }
            checked += 1;
        }
        assert_eq!(checked, 5);
    }
    gpu.finish();
}
