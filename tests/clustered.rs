//! Clustered light lists (`--light-volumes clustered`): the image equals the stencil
//! method's for 1, 64 and 1,024 random lights (with lights crossing the near plane and the
//! camera inside a light); the lists read back from the GPU buffer hold every light that
//! reaches each pixel; translucent surfaces lit through the lists (forward+) equal the
//! forward reference, which loops over every light.

mod common;
use common::{diff, rgba16f, save_diff, Gpu};
use glam::{Mat4, Vec3};
use vkdefer::render::lights::{pack_light, GpuLight, LIGHT_SPOT};
use vkdefer::render::{LightVolumes, Preset, Renderer, RendererKind, Settings};
use vkdefer::scene::{builtin, Attenuation, Light, LightKind, Material, MeshData, Scene};

const W: u32 = 160;
const H: u32 = 96;

fn point(p: Vec3, c: Vec3, r: f32) -> Light {
    Light {
        kind: LightKind::Point {
            position: p,
            attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic: 255.0 / (r * r) },
            radius: Some(r),
        },
        color: c,
        intensity: 3.0,
        shadows: false,
    }
}

/// The built-in stage with `n` seeded random lights, a point light around the camera, and a
/// point and a spot light crossing the near plane.
fn scene(n: usize, seed: u64) -> Scene {
    let mut s = builtin::basic_scene();
    s.lights.extend(builtin::random_lights(n, seed));
    let cam = s.camera;
    let forward = (cam.target - cam.position).normalize();
    s.lights.push(point(cam.position, Vec3::new(1.0, 0.8, 0.6), 4.0));
    s.lights.push(point(cam.position + forward * cam.near + Vec3::X * 0.5, Vec3::new(0.3, 0.6, 1.0), 2.0));
    s.lights.push(Light {
        kind: LightKind::Spot {
            position: cam.position - forward * 0.3,
            direction: forward + Vec3::new(0.1, -0.3, 0.0),
            attenuation: Attenuation { constant: 1.0, linear: 0.1, quadratic: 0.05 },
            radius: Some(9.0),
            inner_deg: 12.0,
            outer_deg: 20.0,
            exponent: None,
        },
        color: Vec3::new(1.0, 0.4, 0.2),
        intensity: 4.0,
        shadows: false,
    });
    s
}

fn assert_clustered_matches_stencil(gpu: &Gpu, label: &str, scene: &Scene, preset: Preset) {
    let render = |m| gpu.render(&Settings { light_volumes: m, gbuffer: preset, ..Default::default() }, scene, W, H);
    let (stencil, clustered) = (render(LightVolumes::Stencil), render(LightVolumes::Clustered));
    let d = diff(&stencil.image, &clustered.image, |_, _| true);
    if d.max > 1 {
        let dir = save_diff(label, &clustered.image, &stencil.image);
        panic!(
            "{label}: clustered vs stencil max diff {}/255 over {} pixels (images in {})",
            d.max,
            d.differing,
            dir.display()
        );
    }
    // The lights must visibly contribute, or the comparison proves nothing.
    let mut unlit = scene.clone();
    unlit.lights.retain(|l| matches!(l.kind, LightKind::Directional { .. }));
    let dark = gpu.render(&Settings { gbuffer: preset, ..Default::default() }, &unlit, W, H);
    assert!(diff(&clustered.image, &dark.image, |_, _| true).max > 20, "{label}: the lights change nothing");
}

#[test]
fn clustered_matches_stencil_1_light() {
    let gpu = Gpu::new();
    assert_clustered_matches_stencil(&gpu, "clustered1", &scene(1, 11), Preset::Compact);
    gpu.finish();
}

#[test]
fn clustered_matches_stencil_64_lights() {
    let gpu = Gpu::new();
    let s = scene(64, 3);
    assert_clustered_matches_stencil(&gpu, "clustered64", &s, Preset::Compact);
    assert_clustered_matches_stencil(&gpu, "clustered64-wide", &s, Preset::Wide);
    gpu.finish();
}

#[test]
fn clustered_matches_stencil_1024_lights() {
    let gpu = Gpu::new();
    assert_clustered_matches_stencil(&gpu, "clustered1024", &scene(1024, 5), Preset::Compact);
    gpu.finish();
}

/// Whether `l` lights the view-space point `p` (the shader's test: inside the range and,
/// for a spot light, inside the outer cone).
fn reaches(l: &GpuLight, p: Vec3) -> bool {
    let to = p - Vec3::from_slice(&l.position_range[..3]);
    let d = to.length();
    if d >= l.position_range[3] || d <= 0.0 {
        return false;
    }
    l.radiance_type[3] != LIGHT_SPOT
        || (to / d).dot(Vec3::from_slice(&l.direction_cos_outer[..3])) > l.direction_cos_outer[3]
}

#[test]
fn every_light_reaching_a_pixel_is_in_its_cluster_list() {
    let gpu = Gpu::new();
    let s = scene(512, 21);
    let settings = Settings { light_volumes: LightVolumes::Clustered, capture: true, ..Default::default() };
    let (frame, lists) = {
        let mut r = Renderer::new(&gpu.device, &settings, &s).expect("renderer");
        let frame = r.render(W, H).expect("render");
        (frame, r.cluster_lists().expect("cluster lists read back"))
    };
    gpu.assert_clean();
    // The GPU light array: point lights, then spot lights (`render::frame`).
    let view = s.camera.view();
    let points = s.lights.iter().filter(|l| matches!(l.kind, LightKind::Point { .. }));
    let spots = s.lights.iter().filter(|l| matches!(l.kind, LightKind::Spot { .. }));
    let lights: Vec<GpuLight> = points.chain(spots).map(|l| pack_light(l, &view)).collect();
    let inv_proj = s.camera.projection(W as f32 / H as f32).inverse();
    let depth = frame.capture("depth").expect("depth capture");
    let (mut pairs, mut listed) = (0usize, 0usize);
    for y in 0..H {
        for x in 0..W {
            let d = depth.depth(x, y);
            if d <= 0.0 {
                continue; // sky
            }
            let frag = (x as f32 + 0.5, y as f32 + 0.5);
            let ndc = Vec3::new(frag.0 / W as f32 * 2.0 - 1.0, frag.1 / H as f32 * 2.0 - 1.0, d);
            let p = inv_proj.project_point3(ndc);
            let cluster = lists.grid.cluster_of(frag, -p.z);
            listed += cluster.map_or(0, |c| lists.list(c).len());
            for (i, l) in lights.iter().enumerate() {
                if reaches(l, p) {
                    let c = cluster.unwrap_or_else(|| panic!("({x},{y}) lit by light {i} beyond the last slice"));
                    assert!(
                        lists.list(c).contains(&(i as u32)),
                        "({x},{y}): light {i} reaches it, missing from cluster {c}"
                    );
                    pairs += 1;
                }
            }
        }
    }
    println!("{pairs} (pixel, light) pairs checked; lists hold {listed} entries over those pixels");
    assert!(pairs > 10_000, "only {pairs} lit (pixel, light) pairs: the check proves little");
    // Culling works: the lists are not every light.
    assert!(listed < pairs * 8, "lists hold {listed} entries for {pairs} reaching pairs");
    gpu.finish();
}

#[test]
fn every_pixel_reads_the_cluster_its_depth_and_tile_name() {
    // The light-heat view writes the length of the list the shader read (1/64 per light,
    // exact in half floats): it must be the length of the list of the pixel's own cluster,
    // from the captured depth and the lists read back, at every geometry pixel.
    let gpu = Gpu::new();
    let s = scene(512, 21);
    let settings = Settings {
        light_volumes: LightVolumes::Clustered,
        debug_view: vkdefer::render::DebugView::LightHeat,
        capture: true,
        ..Default::default()
    };
    let (frame, lists) = {
        let mut r = Renderer::new(&gpu.device, &settings, &s).expect("renderer");
        let frame = r.render(W, H).expect("render");
        (frame, r.cluster_lists().expect("cluster lists read back"))
    };
    gpu.assert_clean();
    let inv_proj = s.camera.projection(W as f32 / H as f32).inverse();
    let depth = frame.capture("depth").expect("depth capture");
    let accum = frame.capture("accum").expect("accumulation capture");
    let g = &lists.grid;
    let (mut checked, mut nonempty, mut borderline) = (0, 0, 0);
    for y in 0..H {
        for x in 0..W {
            let d = depth.depth(x, y);
            if d <= 0.0 {
                continue; // sky: the view draws nothing
            }
            let frag = (x as f32 + 0.5, y as f32 + 0.5);
            let ndc = Vec3::new(frag.0 / W as f32 * 2.0 - 1.0, frag.1 / H as f32 * 2.0 - 1.0, d);
            let z = -inv_proj.project_point3(ndc).z;
            let read = rgba16f(accum, x, y)[0] * 64.0;
            assert_eq!(read, read.round(), "({x},{y}): {read} is not a list length");
            let len = |depth: f32| g.cluster_of(frag, depth).map_or(0, |c| lists.list(c).len()) as f32;
            // The shader computes the slice in 32-bit floats from its own depth reconstruction:
            // within 1e-4 of a slice boundary either neighbour is the pixel's own.
            let f = (z / g.near).ln() * g.scale;
            let near_boundary = (f - f.round()).abs() < 1e-4;
            if near_boundary {
                let (below, above) = (len(z * (1.0 - 1e-3)), len(z * (1.0 + 1e-3)));
                assert!(read == below || read == above, "({x},{y}) at a slice boundary: read {read}");
                borderline += 1;
            } else {
                assert_eq!(read, len(z), "({x},{y}) view depth {z}: the list read is not its cluster's");
            }
            checked += 1;
            nonempty += (read > 0.0) as usize;
        }
    }
    println!("{checked} pixels checked ({nonempty} with lights, {borderline} at slice boundaries)");
    assert!(checked > (W * H / 2) as usize && nonempty > checked / 4, "{checked} pixels, {nonempty} lit");
    assert!(borderline * 100 < checked, "{borderline} of {checked} pixels at slice boundaries");
    gpu.finish();
}

/// Translucent spheres over an unlit background among many lights: only forward lighting
/// contributes, through the cluster lists (deferred) or over every light (forward).
fn translucent_scene() -> Scene {
    let mut s = builtin::basic_scene();
    s.objects.clear();
    s.ambient = Vec3::splat(0.02);
    s.background = Vec3::ZERO;
    let sphere = s.add_mesh(MeshData::sphere(32, 16));
    for (i, x) in [-2.5f32, 0.0, 2.5].into_iter().enumerate() {
        let m = Material {
            albedo: Vec3::new(0.8, 0.7, 0.6),
            roughness: 0.4,
            opacity: 0.5 + 0.2 * i as f32,
            ..Default::default()
        };
        s.add_object(sphere, m, Mat4::from_translation(Vec3::new(x, 0.8, 0.0)));
    }
    s.lights.extend(builtin::random_lights(400, 9));
    // Spot lights aimed at the spheres from above and from the side (cone culling matters).
    for (position, target) in
        [(Vec3::new(-2.5, 4.0, 1.0), Vec3::new(-2.5, 0.8, 0.0)), (Vec3::new(3.5, 1.5, 3.0), Vec3::new(2.5, 0.8, 0.0))]
    {
        s.lights.push(Light {
            kind: LightKind::Spot {
                position,
                direction: target - position,
                attenuation: Attenuation { constant: 1.0, linear: 0.1, quadratic: 0.05 },
                radius: Some(7.0),
                inner_deg: 8.0,
                outer_deg: 14.0,
                exponent: None,
            },
            color: Vec3::new(0.3, 0.7, 1.0),
            intensity: 5.0,
            shadows: false,
        });
    }
    // A second directional light: not in the cluster lists, looped over separately.
    s.lights.push(Light {
        kind: LightKind::Directional { direction: Vec3::new(1.0, -0.5, 0.2) },
        color: Vec3::ONE,
        intensity: 0.3,
        shadows: false,
    });
    s
}

#[test]
fn translucent_with_cluster_lists_matches_forward_reference() {
    let gpu = Gpu::new();
    let s = translucent_scene();
    let settings =
        |renderer| Settings { renderer, light_volumes: LightVolumes::Clustered, capture: true, ..Default::default() };
    let deferred = gpu.render(&settings(RendererKind::Deferred), &s, W, H);
    let forward = gpu.render(&settings(RendererKind::Forward), &s, W, H);
    let (a, b) = (deferred.capture("accum").unwrap(), forward.capture("accum").unwrap());
    let mut lit = 0;
    for y in 0..H {
        for x in 0..W {
            let (p, q) = (rgba16f(a, x, y), rgba16f(b, x, y));
            let (p, q) = (Vec3::new(p[0], p[1], p[2]), Vec3::new(q[0], q[1], q[2]));
            if q.max_element() > 0.1 {
                lit += 1;
            }
            // Half floats hold ~3 digits.
            assert!(
                (p - q).abs().max_element() <= 2e-3 * q.max_element().max(0.1),
                "({x},{y}): deferred {p} vs forward {q}"
            );
        }
    }
    assert!(lit > 600, "the lights reach the spheres ({lit} lit pixels)");
    let d = diff(&deferred.image, &forward.image, |_, _| true);
    assert!(d.max <= 1, "images differ by {}/255", d.max);
    gpu.finish();
}
