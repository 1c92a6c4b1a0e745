//! MSAA inside the deferred subpasses: edges blend and flat surfaces stay as without MSAA,
//! the complex-pixel mark agrees with the edges found on the CPU, deferred MSAA equals the
//! forward MSAA reference for every light type and across stencil batches, and the HDR
//! resolve (tonemap per sample, then average) gives smooth edges to very bright surfaces.

mod common;
use common::{diff, oracle, point, save_diff, spot, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::decode::decode_pixel;
use vkdefer::render::{LightVolumes, MsaaShading, Preset, RenderedFrame, RendererKind, Settings};
use vkdefer::scene::{builtin, Camera, Light, Material, MeshData, Scene};

const W: u32 = 160;
const H: u32 = 96;

/// Effects that read neighbouring pixels off, so pixels can be compared one by one.
fn plain(msaa: u32) -> Settings {
    let mut s = Settings { msaa, ..Default::default() };
    s.ssao.enabled = false;
    s.bloom.enabled = false;
    s.shadows.enabled = false;
    s
}

/// The built-in geometry (boxes and spheres on a ground plane) with the given lights.
fn stage(lights: Vec<Light>) -> Scene {
    let mut s = builtin::basic_scene();
    s.lights = lights;
    s
}

/// Per pixel: does it see another surface than one of its 4 neighbours (sky against
/// geometry, normals apart by more than ~18°, or the neighbour off this pixel's plane by more
/// than 1% of the distance)? From a single-sampled G-buffer capture: the CPU's edge map.
fn cpu_edges(frame: &RenderedFrame, cam: &Camera) -> Vec<bool> {
    let s: Vec<_> = (0..W * H).map(|i| decode_pixel(frame, Preset::Compact, cam, i % W, i / W)).collect();
    let apart = |a: usize, b: usize| match (&s[a], &s[b]) {
        (None, None) => false,
        (Some(p), Some(q)) => {
            p.normal.dot(q.normal) < 0.95
                || (q.position - p.position).dot(p.normal).abs() > 0.01 * (-p.position.z).max(0.05)
        }
        _ => true,
    };
    (0..(W * H) as usize)
        .map(|i| {
            let (x, y) = ((i as u32) % W, (i as u32) / W);
            [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|&(dx, dy)| {
                let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                nx >= 0 && ny >= 0 && nx < W as i32 && ny < H as i32 && apart(i, (ny as u32 * W + nx as u32) as usize)
            })
        })
        .collect()
}

/// Pixels with no edge pixel in their 5×5 neighbourhood: one flat surface (or sky).
fn flat(edges: &[bool]) -> Vec<bool> {
    (0..(W * H) as usize)
        .map(|i| {
            let (x, y) = ((i as u32 % W) as i32, (i as u32 / W) as i32);
            (-2..=2).all(|dy| {
                (-2..=2).all(|dx| {
                    let (nx, ny) = ((x + dx).clamp(0, W as i32 - 1), (y + dy).clamp(0, H as i32 - 1));
                    !edges[(ny * W as i32 + nx) as usize]
                })
            })
        })
        .collect()
}

#[test]
fn edges_blend_and_flat_surfaces_equal_the_single_sampled_frame() {
    let gpu = Gpu::new();
    let scene = stage(vec![
        point(Vec3::new(0.8, 0.6, 1.5), Vec3::new(1.0, 0.6, 0.3), 3.0),
        spot(Vec3::new(-1.5, 2.5, 1.0), Vec3::new(0.2, -1.0, -0.3), Vec3::new(0.4, 0.8, 1.0), 7.0, 35.0),
        Light::directional(builtin::SUN_DIRECTION, Vec3::new(1.0, 0.95, 0.85), 0.7),
    ]);
    let single = gpu.render(&Settings { capture: true, ..plain(1) }, &scene, W, H);
    for shading in [MsaaShading::Edges, MsaaShading::List] {
        let multi = gpu.render(&Settings { counters: true, msaa_shading: shading, ..plain(4) }, &scene, W, H);
        edges_blend_and_flat_surfaces_are_as(&single, &multi, &scene, shading);
    }
    gpu.finish();
}

fn edges_blend_and_flat_surfaces_are_as(
    single: &RenderedFrame,
    multi: &RenderedFrame,
    scene: &Scene,
    shading: MsaaShading,
) {
    let edges = cpu_edges(single, &scene.camera);
    let flat = flat(&edges);
    let n_edges = edges.iter().filter(|&&e| e).count();
    let n_flat = flat.iter().filter(|&&f| f).count();
    assert!(n_edges > 200 && n_flat > (W * H / 2) as usize, "scene: {n_edges} edge and {n_flat} flat pixels");

    // Flat surfaces: lit once from the first sample, at the mean depth: as without MSAA.
    // Measured here: all but a handful (9 of ~10,000, on a face's triangle diagonal and on
    // the shiniest sphere) within 1/255, those within 3/255.
    let d = diff(&single.image, &multi.image, |x, y| flat[(y * W + x) as usize]);
    let off = (0..W * H)
        .filter(|&i| {
            let (a, b) = (single.image.get_pixel(i % W, i / W), multi.image.get_pixel(i % W, i / W));
            flat[i as usize] && (0..3).any(|c| a[c].abs_diff(b[c]) > 1)
        })
        .count();
    if d.max > 4 || off * 500 > n_flat {
        let dir = save_diff(&format!("msaa-flat-{shading}"), &single.image, &multi.image);
        panic!(
            "{shading}: flat pixels: {off} of {n_flat} differ from --msaa 1 by more than 1/255, by up to {}/255 (images in {})",
            d.max,
            dir.display()
        );
    }
    // Edges: anti-aliased, so many of them change.
    let changed = diff(&single.image, &multi.image, |x, y| edges[(y * W + x) as usize]);
    assert!(
        changed.differing * 3 > n_edges && changed.max > 20,
        "{shading}: only {} of {n_edges} edge pixels change with --msaa 4 (max {}/255)",
        changed.differing,
        changed.max
    );

    // The complex-pixel mark against the CPU's edge map. A silhouette makes CPU edge pixels
    // on both sides of it, the GPU marks the pixels whose samples straddle it: expect
    // between a fifth and the whole of the CPU count.
    let stats = multi.stats.as_ref().expect("counters on");
    let complex = stats.complex_pixels as usize;
    assert_eq!(stats.msaa_samples, 4);
    eprintln!("{shading}: complex pixels {complex}, CPU edge pixels {n_edges}, flat pixels {n_flat} of {}", W * H);
    assert!(
        complex * 5 >= n_edges && complex <= n_edges,
        "{shading}: {complex} complex pixels against {n_edges} edge pixels from the single-sampled G-buffer"
    );
}

/// A quad facing the camera, rolled so its edges are slanted, over a black background; lit
/// by ambient `radiance` only, so every pixel it covers has one value.
fn slanted_quad(radiance: f32) -> Scene {
    let mut s = Scene {
        camera: Camera { position: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, ..Default::default() },
        ambient: Vec3::splat(radiance),
        background: Vec3::ZERO,
        ..Default::default()
    };
    let plane = s.add_mesh(MeshData::plane(2.0, 1.0));
    let m = Mat4::from_quat(Quat::from_rotation_z(0.17)) * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2);
    s.add_object(plane, Material { albedo: Vec3::ONE, specular: 0.0, ..Default::default() }, m);
    s
}

/// Pixels of `img` strictly between black and the quad's value `full` (margins of 6/255).
fn intermediate(img: &image::RgbaImage, full: u8) -> usize {
    img.pixels().filter(|p| p[1] > 6 && p[1] < full.saturating_sub(6)).count()
}

#[test]
fn a_hard_edge_gets_intermediate_values_only_with_msaa() {
    let gpu = Gpu::new();
    let scene = slanted_quad(0.5);
    let single = gpu.render(&plain(1), &scene, W, H);
    let multi = gpu.render(&plain(4), &scene, W, H);
    let full = single.image.get_pixel(W / 2, H / 2)[1];
    assert!(full > 60, "the quad is lit ({full}/255 at the centre)");
    assert_eq!(intermediate(&single.image, full), 0, "--msaa 1 has only quad and background values");
    // Four slanted edges, each about 40 px long at this distance: most edge pixels are mixed.
    let mixed = intermediate(&multi.image, full);
    assert!(mixed > 80, "--msaa 4 blends only {mixed} edge pixels");
    gpu.finish();
}

/// The translucent surfaces are drawn in the FORWARD subpass into the multisampled
/// accumulation: a glass quad's slanted edges over the black background get intermediate
/// values with MSAA (coverage per sample), none without it.
#[test]
fn translucent_edges_are_antialiased_with_msaa() {
    let gpu = Gpu::new();
    let mut scene = slanted_quad(0.8);
    scene.objects[0].material.opacity = 0.5;
    let single = gpu.render(&plain(1), &scene, W, H);
    let multi = gpu.render(&plain(4), &scene, W, H);
    let full = single.image.get_pixel(W / 2, H / 2)[1];
    assert!(full > 40, "the glass is drawn ({full}/255 at the centre)");
    assert_eq!(multi.image.get_pixel(W / 2, H / 2)[1], full, "the inside of the glass is the same with MSAA");
    assert_eq!(intermediate(&single.image, full), 0, "--msaa 1 has only glass and background values");
    let mixed = intermediate(&multi.image, full);
    assert!(mixed > 80, "--msaa 4 blends only {mixed} pixels along the glass's edges");
    gpu.finish();
}

#[test]
fn very_bright_edges_resolve_smoothly_after_tonemapping() {
    // Radiance 50: averaging HDR samples first would saturate every partly covered pixel
    // (a quarter of 50 still tonemaps to near white); tonemapping each sample first leaves
    // steps of a quarter, half and three quarters.
    let gpu = Gpu::new();
    let scene = slanted_quad(50.0);
    let img = gpu.render(&plain(4), &scene, W, H).image;
    let full = img.get_pixel(W / 2, H / 2)[1];
    assert!(full > 240, "the quad is white ({full}/255)");
    let mixed = intermediate(&img, full);
    assert!(mixed > 80, "only {mixed} edge pixels between black and white: the edge steps");
    // Along every row through the quad's left edge, values rise monotonically from the
    // background to the quad (no dark or bright outliers).
    let mut rows = 0;
    for y in H / 4..3 * H / 4 {
        let first_lit = (0..W).find(|&x| img.get_pixel(x, y)[1] > 6);
        let Some(x0) = first_lit else { continue };
        let x_full = (x0..W).find(|&x| img.get_pixel(x, y)[1] >= full - 6).expect("the row reaches the quad");
        let values: Vec<u8> = (x0.saturating_sub(1)..=x_full).map(|x| img.get_pixel(x, y)[1]).collect();
        assert!(values.windows(2).all(|w| w[1].saturating_add(2) >= w[0]), "row {y} is not monotonic: {values:?}");
        rows += 1;
    }
    assert!(rows > H as usize / 3, "{rows} rows crossed the edge");
    gpu.finish();
}

/// Deferred MSAA against the forward reference with MSAA (hardware multisampling, the same
/// resolve).
fn assert_matches_forward(gpu: &Gpu, label: &str, scene: &Scene, settings: &Settings) {
    let deferred = gpu.render(settings, scene, W, H);
    let forward = gpu.render(&Settings { renderer: RendererKind::Forward, ..settings.clone() }, scene, W, H);
    let d = diff(&deferred.image, &forward.image, |_, _| true);
    if d.psnr < 40.0 {
        let dir = save_diff(label, &deferred.image, &forward.image);
        panic!(
            "{label}: deferred vs forward with MSAA: PSNR {:.1} dB, max {}/255 (images in {})",
            d.psnr,
            d.max,
            dir.display()
        );
    }
}

#[test]
fn deferred_msaa_matches_the_forward_msaa_reference() {
    let gpu = Gpu::new();
    let warm = Vec3::new(1.0, 0.6, 0.3);
    let cases = [
        ("point", stage(vec![point(Vec3::new(0.8, 0.6, 1.5), warm, 3.0)]), None),
        ("spot", stage(vec![spot(Vec3::new(0.0, 2.5, 1.5), Vec3::new(0.3, -0.7, -0.5), warm, 7.0, 30.0)]), None),
        ("directional", stage(vec![Light::directional(builtin::SUN_DIRECTION, warm, 0.8)]), None),
        // The camera inside a point light's volume.
        ("inside", stage(vec![point(Vec3::new(0.0, 3.0, 7.5), warm, 4.0)]), None),
        ("inside-stencil", stage(vec![point(Vec3::new(0.0, 3.0, 7.5), warm, 4.0)]), Some(LightVolumes::Stencil)),
    ];
    for (label, scene, volumes) in cases {
        let mut s = plain(4);
        s.light_volumes = volumes.unwrap_or(s.light_volumes);
        assert_matches_forward(&gpu, &format!("msaa-{label}"), &scene, &s);
    }
    gpu.finish();
}

#[test]
fn stencil_batches_beside_the_edge_bit_match_the_forward_reference() {
    // 7 lights per stencil batch with the edge bit: 20 lights take three batches.
    let gpu = Gpu::new();
    let mut scene = stage(vec![]);
    scene.lights.extend(builtin::random_lights(20, 7));
    for volumes in [LightVolumes::Stencil, LightVolumes::Backface, LightVolumes::Clustered] {
        let s = Settings { light_volumes: volumes, msaa_shading: MsaaShading::Edges, ..plain(4) };
        assert_matches_forward(&gpu, &format!("msaa-batches-{volumes}"), &scene, &s);
    }
    // The list's single-sampled lighting has all 8 bits (stencil: 3 batches of 8).
    for volumes in [LightVolumes::Stencil, LightVolumes::Backface] {
        let s = Settings { light_volumes: volumes, msaa_shading: MsaaShading::List, ..plain(4) };
        assert_matches_forward(&gpu, &format!("msaa-list-{volumes}"), &scene, &s);
    }
    gpu.finish();
}

/// The built-in stage plus a wall parallel to the camera right behind a box (box edges in
/// front of a parallel surface: depth jumps, the normal stays), a thin dark bar and, behind
/// it, a bright light on the wall (a bright-against-dark edge), with the sky above.
fn edge_cases() -> Scene {
    let mut s = stage(builtin::random_lights(8, 5));
    let plane = s.add_mesh(MeshData::plane(1.0, 1.0));
    let cube = s.add_mesh(MeshData::cube());
    let wall = Mat4::from_translation(Vec3::new(0.0, 1.0, -2.2))
        * Mat4::from_scale(Vec3::new(6.0, 1.0, 2.0))
        * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2);
    s.add_object(plane, Material { albedo: Vec3::splat(0.8), ..Default::default() }, wall);
    let bar = Mat4::from_translation(Vec3::new(0.3, 1.0, -1.0)) * Mat4::from_scale(Vec3::new(0.04, 1.6, 0.04));
    s.add_object(cube, Material { albedo: Vec3::splat(0.02), specular: 0.0, ..Default::default() }, bar);
    s.lights.push(point(Vec3::new(0.3, 1.0, -2.0), Vec3::new(40.0, 36.0, 30.0), 1.5));
    s
}

#[test]
fn every_shading_choice_gives_the_image_of_shading_every_sample() {
    // Tolerance: PSNR 45 dB over the image, and at most 0.2% of the pixels more than 8/255
    // apart (none more than 128/255). Shading a simple pixel once, from the mean depth and
    // sample 0's attributes, is not the mean of four shadings where the light changes fast
    // across the pixel: next to the bright light and on sharp highlights. Measured here:
    // `edges` 55-60 dB, at most 4 pixels over 8/255, the largest 43/255 (lavapipe runs its
    // per-pixel rate per sample in a multisampled subpass); `list`, which shades a simple
    // pixel once at its centre in a single-sampled subpass, 49-52 dB, at most 10 pixels over
    // 8/255, all beside the bright light, whose volume covers about three pixels of the wall:
    // rasterized once per pixel, the stencil method's volume misses a pixel that three of
    // its four samples see lit (100/255 there; the clustered lists are conservative: 50/255).
    let gpu = Gpu::new();
    let scene = edge_cases();
    for volumes in [LightVolumes::Clustered, LightVolumes::Stencil, LightVolumes::Fullscreen] {
        let s = |m| Settings { msaa_shading: m, light_volumes: volumes, ..plain(4) };
        let all = gpu.render(&s(MsaaShading::All), &scene, W, H);
        for shading in [MsaaShading::Edges, MsaaShading::List, MsaaShading::Auto] {
            let other = gpu.render(&s(shading), &scene, W, H);
            let d = diff(&other.image, &all.image, |_, _| true);
            let far = (0..W * H)
                .filter(|&i| {
                    let (p, q) = (other.image.get_pixel(i % W, i / W), all.image.get_pixel(i % W, i / W));
                    (0..3).any(|c| p[c].abs_diff(q[c]) > 8)
                })
                .count();
            eprintln!(
                "{shading} vs all ({volumes}): PSNR {:.1} dB, max {}/255, {far} pixels over 8/255",
                d.psnr, d.max
            );
            if d.psnr < 45.0 || d.max > 128 || far * 500 > (W * H) as usize {
                let dir = save_diff(&format!("msaa-{shading}-{volumes}"), &other.image, &all.image);
                panic!(
                    "--msaa-shading {shading} vs all ({volumes}): PSNR {:.1} dB, max {}/255, {far} pixels over 8/255 (images in {})",
                    d.psnr,
                    d.max,
                    dir.display()
                );
            }
        }
    }
    gpu.finish();
}

/// Floor and back wall meeting in a 90° crease, seen slanted (the camera rolled), filling
/// the view: depth is continuous across the crease and only the normals tell the faces
/// apart. Returns the scene and the crease's two ends.
fn crease() -> (Scene, Vec3, Vec3) {
    let mut s = Scene {
        camera: Camera {
            position: Vec3::new(0.0, 1.2, 3.0),
            target: Vec3::new(0.0, 0.3, -1.0),
            up: Vec3::new(0.25, 1.0, 0.0).normalize(),
            ..Default::default()
        },
        ambient: Vec3::splat(0.3),
        background: Vec3::ZERO,
        ..Default::default()
    };
    s.lights.push(Light::directional(builtin::SUN_DIRECTION, Vec3::ONE, 0.8));
    let plane = s.add_mesh(MeshData::plane(20.0, 1.0));
    let m = Material { albedo: Vec3::splat(0.7), ..Default::default() };
    s.add_object(plane, m.clone(), Mat4::from_translation(Vec3::new(0.0, 0.0, 9.0)));
    let wall = Mat4::from_translation(Vec3::new(0.0, 10.0, -1.0)) * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2);
    s.add_object(plane, m, wall);
    (s, Vec3::new(-10.0, 0.0, -1.0), Vec3::new(10.0, 0.0, -1.0))
}

/// The standard 4-sample positions (Vulkan spec, "Standard sample locations"), relative to
/// the pixel's top-left corner.
const SAMPLES: [(f32, f32); 4] = [(0.375, 0.125), (0.875, 0.375), (0.125, 0.625), (0.625, 0.875)];

/// What the CPU knows of a pixel against an edge projected on it.
#[derive(Clone, Copy, PartialEq)]
enum Truth {
    /// Samples on both sides, none within a hair of the edge: must be complex.
    Straddles,
    /// Every sample well away from every edge: must not be complex.
    Far,
    /// Too close to call.
    Unsure,
}

/// Every pixel of a `size` frame that `truth` says straddles `edge` is `complex`, and none it
/// says is far from it; at least `min_straddling` straddle and half the frame is far.
fn assert_complex_exactly_where(
    (w, h): (u32, u32),
    edge: &str,
    truth: impl Fn(u32, u32) -> Truth,
    complex: impl Fn(u32, u32) -> bool,
    min_straddling: usize,
) {
    let (mut straddling, mut missed, mut far, mut wrong) = (0, vec![], 0, vec![]);
    for y in 0..h {
        for x in 0..w {
            match truth(x, y) {
                Truth::Straddles => {
                    straddling += 1;
                    if !complex(x, y) {
                        missed.push((x, y));
                    }
                }
                Truth::Far => {
                    far += 1;
                    if complex(x, y) {
                        wrong.push((x, y));
                    }
                }
                Truth::Unsure => {}
            }
        }
    }
    assert!(straddling > min_straddling && far > (w * h / 2) as usize, "{straddling} straddling, {far} far pixels");
    let first = |v: &Vec<(u32, u32)>| v[..v.len().min(8)].to_vec();
    assert!(
        missed.is_empty(),
        "{} of {straddling} pixels across {edge} not complex: {:?}",
        missed.len(),
        first(&missed)
    );
    assert!(wrong.is_empty(), "{} pixels away from {edge} shown complex: {:?}", wrong.len(), first(&wrong));
}

#[test]
fn the_complex_pixels_are_exactly_those_whose_samples_straddle_a_crease() {
    // The complex-pixel view (edge shading: red where the per-sample rate ran) against the
    // crease projected on the CPU with the standard 4-sample positions (Vulkan spec): a
    // pixel with samples on both sides of it (each more than 0.02 px from the line) must be
    // complex, one with every sample on one side by more than 1.5 px must not. At this size a
    // sample on the wall lies within 1% of the view distance of the floor's plane, so only
    // the normal test can find the crease.
    const CW: u32 = 320;
    const CH: u32 = 200;
    let gpu = Gpu::new();
    let (scene, a, b) = crease();
    let view = vkdefer::render::DebugView::Complex;
    for shading in [MsaaShading::Edges, MsaaShading::List] {
        let s = Settings { msaa_shading: shading, counters: true, debug_view: view, ..plain(4) };
        complex_exactly_along_the_crease(&gpu.render(&s, &scene, CW, CH), &scene, (a, b), (CW, CH));
    }
    gpu.finish();
}

fn complex_exactly_along_the_crease(frame: &RenderedFrame, scene: &Scene, (a, b): (Vec3, Vec3), (cw, ch): (u32, u32)) {
    let red = |x: u32, y: u32| {
        let p = frame.image.get_pixel(x, y);
        p[0] > 200 && p[1] < 80 && p[2] < 80
    };
    let cam = &scene.camera;
    let (ax, ay, _) = oracle::project(cam, a, cw, ch).expect("crease end in front");
    let (bx, by, _) = oracle::project(cam, b, cw, ch).expect("crease end in front");
    let (dx, dy) = (bx - ax, by - ay);
    let len = (dx * dx + dy * dy).sqrt();
    // Signed distance in pixels of a framebuffer point from the projected crease.
    let side = |x: f32, y: f32| (dx * (y - ay) - dy * (x - ax)) / len;
    let truth = |x: u32, y: u32| {
        let d: Vec<f32> = SAMPLES.iter().map(|&(sx, sy)| side(x as f32 + sx, y as f32 + sy)).collect();
        if d.iter().any(|&v| v > 0.02) && d.iter().any(|&v| v < -0.02) {
            Truth::Straddles
        } else if d.iter().all(|&v| v.abs() > 1.5) {
            Truth::Far
        } else {
            Truth::Unsure
        }
    };
    assert_complex_exactly_where((cw, ch), "the crease", truth, red, 200);
    let shown = (0..cw * ch).filter(|&i| red(i % cw, i / cw)).count();
    // The edge mark's counter (every sample of each complex pixel; with the list: the
    // listed pixels' background draw) counts the pixels shown.
    let stats = frame.stats.as_ref().expect("counters on");
    assert_eq!(stats.complex_pixels as usize, shown, "complex samples / 4 against the red pixels");
}

#[test]
fn ssao_bloom_fxaa_and_shadows_work_with_msaa() {
    // MSAA changes edges; the effects on top (SSAO from sample 0's depth and normal, bloom
    // from the per-sample bright pass, the per-sample tonemap with bloom, FXAA after it, the
    // shadow maps) must not add differences of their own.
    let gpu = Gpu::new();
    let scene = builtin::default_scene();
    let mut fx = Settings { aa: vkdefer::render::Antialias::Fxaa, ..Default::default() };
    builtin::default_settings().apply(&mut fx);
    assert!(fx.ssao.enabled && fx.bloom.enabled && fx.shadows.enabled);
    let plain_shadows = |msaa| Settings { shadows: fx.shadows, ..plain(msaa) };
    let render = |s: &Settings| gpu.render(s, &scene, W, H).image;
    let aa_only = diff(&render(&plain_shadows(1)), &render(&plain_shadows(4)), |_, _| true);
    let (single, multi) = (render(&Settings { msaa: 1, ..fx.clone() }), render(&Settings { msaa: 4, ..fx.clone() }));
    let with_fx = diff(&single, &multi, |_, _| true);
    if with_fx.psnr < aa_only.psnr - 3.0 || with_fx.differing < 100 {
        let dir = save_diff("msaa-effects", &single, &multi);
        panic!(
            "--msaa 4 vs 1: PSNR {:.1} dB with SSAO, bloom and FXAA ({} pixels differ), {:.1} dB without (images in {})",
            with_fx.psnr,
            with_fx.differing,
            aa_only.psnr,
            dir.display()
        );
    }
    gpu.finish();
}

#[test]
fn the_complex_pixels_are_exactly_those_whose_samples_straddle_the_sky_edge() {
    // The slanted quad against the sky (black): a pixel whose samples lie some inside the
    // quad and some outside (each more than 0.02 px from its edges, projected on the CPU) must
    // be complex, one whose samples are all more than 1.5 px from every edge must not. The
    // complex-pixel view (edge shading) shows complex pixels red on their geometry samples
    // (the sky samples keep the background), the rest grey or black.
    let gpu = Gpu::new();
    let scene = slanted_quad(0.5);
    let view = vkdefer::render::DebugView::Complex;
    for shading in [MsaaShading::Edges, MsaaShading::List] {
        let s = Settings { msaa_shading: shading, debug_view: view, ..plain(4) };
        complex_exactly_along_the_sky_edge(&gpu.render(&s, &scene, W, H).image, &scene);
    }
    gpu.finish();
}

fn complex_exactly_along_the_sky_edge(img: &image::RgbaImage, scene: &Scene) {
    let m = Mat4::from_quat(Quat::from_rotation_z(0.17)) * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let corners: Vec<(f32, f32)> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|&(x, z)| {
            let p = oracle::project(&scene.camera, m.transform_point3(Vec3::new(x, 0.0, z)), W, H).expect("in front");
            (p.0, p.1)
        })
        .collect();
    // Signed distances of a framebuffer point from the quad's four edge lines (one sign
    // inside: the corners go round the quad).
    let distances = |x: f32, y: f32| -> Vec<f32> {
        (0..4)
            .map(|i| {
                let ((ax, ay), (bx, by)) = (corners[i], corners[(i + 1) % 4]);
                let (dx, dy) = (bx - ax, by - ay);
                (dx * (y - ay) - dy * (x - ax)) / (dx * dx + dy * dy).sqrt()
            })
            .collect()
    };
    let sign =
        distances(corners.iter().map(|c| c.0).sum::<f32>() / 4.0, corners.iter().map(|c| c.1).sum::<f32>() / 4.0)[0]
            .signum();
    let truth = |x: u32, y: u32| {
        let d: Vec<Vec<f32>> = SAMPLES.iter().map(|&(sx, sy)| distances(x as f32 + sx, y as f32 + sy)).collect();
        let clear = d.iter().all(|e| e.iter().all(|v| v.abs() > 0.02));
        let inside: Vec<bool> = d.iter().map(|e| e.iter().all(|v| v * sign > 0.0)).collect();
        if clear && inside.iter().any(|&i| i) && inside.iter().any(|&i| !i) {
            Truth::Straddles
        } else if d.iter().all(|e| e.iter().all(|v| v.abs() > 1.5)) {
            Truth::Far
        } else {
            Truth::Unsure
        }
    };
    let complex = |x: u32, y: u32| {
        let p = img.get_pixel(x, y);
        p[0] as i32 > p[1] as i32 + 30
    };
    assert_complex_exactly_where((W, H), "the sky edge", truth, complex, 80);
}

#[test]
fn the_list_shades_a_flat_pixel_once_and_a_complex_pixel_once_per_sample() {
    // The crease fills the view (no sky): every complex pixel has four geometry samples.
    // Counted on the GPU: the clustered lighting's own count of the light indices it reads
    // (an atomic add per invocation; pipeline statistics on lavapipe count a pixel's
    // invocations once whatever the sample rate) is the single-sampled frame's with the
    // list, four times it with `all`; the compose subpass shades exactly the four samples of
    // each listed pixel (occlusion query) and nothing else.
    const CW: u32 = 320;
    const CH: u32 = 200;
    let gpu = Gpu::new();
    let (mut scene, a, b) = crease();
    for (i, p) in [a, b, (a + b) * 0.5].into_iter().enumerate() {
        let colour = [Vec3::new(1.0, 0.5, 0.2), Vec3::new(0.2, 0.6, 1.0), Vec3::ONE][i];
        scene.lights.push(point(p + Vec3::new(0.0, 0.4, 0.4), colour, 2.5));
    }
    let run = |msaa, shading| {
        let s = Settings { msaa_shading: shading, counters: true, ..plain(msaa) };
        gpu.render(&s, &scene, CW, CH).stats.expect("counters on")
    };
    let single = run(1, MsaaShading::All);
    let (list, all) = (run(4, MsaaShading::List), run(4, MsaaShading::All));
    let reads = |s: &vkdefer::render::FrameStats| s.light_list_entries as f64;
    eprintln!(
        "list entries read: msaa 1 {}, list {}, all {}; complex {} pixels, {} samples shaded",
        reads(&single),
        reads(&list),
        reads(&all),
        list.complex_pixels,
        list.complex_samples_shaded
    );
    assert_eq!(list.geometry_pixels, u64::from(CW * CH), "the crease fills the view");
    assert!(reads(&single) > f64::from(CW * CH / 2), "{} list entries read at msaa 1", reads(&single));
    let (r_list, r_all) = (reads(&list) / reads(&single), reads(&all) / reads(&single));
    assert!((0.99..=1.01).contains(&r_list), "list: {r_list:.3} x the single-sampled reads");
    assert!((3.96..=4.04).contains(&r_all), "all: {r_all:.3} x the single-sampled reads");
    assert!(list.complex_pixels > 200, "{} complex pixels along the crease", list.complex_pixels);
    assert_eq!(list.complex_samples_shaded, 4 * list.complex_pixels);
    gpu.finish();
}
