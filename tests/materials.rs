//! Material maps: the GPU mip chain keeps each level's average colour, a known normal map
//! perturbs the stored normal as the analytic tangent frame says, alpha maps cut out.

mod common;
use common::{oracle, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::decode::oct_decode;
use vkdefer::render::textures::{read_level, TextureSet};
use vkdefer::render::Settings;
use vkdefer::scene::{Camera, Light, Material, MeshData, Scene, TextureData};

fn checker(size: u32, srgb: bool) -> TextureData {
    let mut rgba = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let on = ((x / 4) + (y / 4)) % 2 == 0;
            rgba.extend_from_slice(if on { &[230, 40, 20, 255] } else { &[20, 90, 200, 255] });
        }
    }
    TextureData { name: format!("checker {size}"), width: size, height: size, rgba, srgb }
}

/// Mean of each channel, decoded with the sRGB definition written out (tests/common/oracle.rs)
/// for the colour channels of an sRGB texture.
fn average(rgba: &[u8], srgb: bool) -> [f32; 4] {
    let n = (rgba.len() / 4) as f32;
    let mut acc = [0f32; 4];
    for p in rgba.chunks_exact(4) {
        for c in 0..4 {
            let v = p[c] as f32 / 255.0;
            acc[c] += if srgb && c < 3 { oracle::srgb_decode(v) } else { v };
        }
    }
    acc.map(|a| a / n)
}

#[test]
fn every_mip_level_keeps_the_average_colour() {
    let gpu = Gpu::new();
    // The checker's two colours, (230, 40, 20) and (20, 90, 200), in equal parts. By hand:
    // sRGB decodes them to (0.7913, 0.0212, 0.0070) and (0.0070, 0.1022, 0.5776), mean
    // (0.3991, 0.0617, 0.2923), which encodes to bytes (169, 70, 147); as linear bytes the
    // mean is (125, 65, 110) / 255.
    for (srgb, mean, mixed) in [
        (false, [125.0 / 255.0, 65.0 / 255.0, 110.0 / 255.0, 1.0], [125u8, 65, 110, 255]),
        (true, [0.399_146_7, 0.061_730_4, 0.292_287_9, 1.0], [169, 70, 147, 255]),
    ] {
        let t = checker(64, srgb);
        let set = TextureSet::new(&gpu.device, std::slice::from_ref(&t)).unwrap();
        let img = &set.images[0];
        assert_eq!(img.mip_levels, 7, "64 → 1 is 7 levels");
        for level in 0..img.mip_levels {
            let data = read_level(&gpu.device, img, level).unwrap();
            let size = (64 >> level).max(1);
            assert_eq!(data.len() as u32, size * size * 4);
            let avg = average(&data, srgb);
            for c in 0..4 {
                assert!(
                    (avg[c] - mean[c]).abs() <= 2.5 / 255.0,
                    "srgb={srgb} level {level} channel {c}: {} vs {}",
                    avg[c],
                    mean[c]
                );
            }
            // From level 3 (8 x 8) on, each texel covers 2 x 2 whole 4-texel cells: every
            // texel is the mix itself (GPU filtering may round either way).
            if level >= 3 {
                for p in data.chunks_exact(4) {
                    assert!(
                        (0..4).all(|c| p[c].abs_diff(mixed[c]) <= 1),
                        "srgb={srgb} level {level}: texel {p:?}, want {mixed:?}"
                    );
                }
            }
        }
        // The last level is one texel: the average itself, not a sample of one square.
        assert_eq!(read_level(&gpu.device, img, 6).unwrap().len(), 4);
        drop(set);
    }
    gpu.assert_clean();
    gpu.finish();
}

/// A plane facing the camera (view space = world space) with one uniform normal-map texel.
fn normal_mapped_plane(texel: [u8; 3], tangent_rot: f32) -> Scene {
    let mut s = Scene {
        camera: Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, up: Vec3::Y, fov_y_deg: 50.0, near: 0.1 },
        ambient: Vec3::splat(0.05),
        ..Default::default()
    };
    s.textures.push(TextureData {
        name: "normal map".into(),
        width: 4,
        height: 4,
        rgba: [texel[0], texel[1], texel[2], 255].repeat(16),
        srgb: false,
    });
    let m = s.add_mesh(MeshData::plane(40.0, 1.0));
    // Face +Z, and spin the plane about its normal so the tangent is not an axis.
    let rot = Quat::from_rotation_z(tangent_rot) * Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    let material = Material { normal_map: Some(0), ..Default::default() };
    s.add_object(m, material, Mat4::from_rotation_translation(rot, Vec3::new(0.0, 0.0, -5.0)));
    s.lights.push(Light::directional(Vec3::new(0.3, -0.2, -1.0), Vec3::ONE, 1.0));
    s
}

#[test]
fn normal_map_perturbs_the_normal_analytically() {
    let gpu = Gpu::new();
    for (texel, spin) in [([200u8, 128, 200], 0.0f32), ([128, 60, 220], 0.7), ([90, 170, 230], -1.9)] {
        let scene = normal_mapped_plane(texel, spin);
        let frame = gpu.render(&Settings { capture: true, ..Default::default() }, &scene, 64, 48);
        // Tangent space: plane mesh tangent +X, bitangent = n × t, rotated with the plane.
        let rot = Quat::from_rotation_z(spin) * Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
        let (n, t) = (rot * Vec3::Y, rot * Vec3::X);
        let b = n.cross(t);
        let ts = Vec3::new(texel[0] as f32, texel[1] as f32, texel[2] as f32).map(|v| (v - 128.0) / 127.0).normalize();
        // Green points up the image, the bitangent down it (+v): n = T·x − B·y + N·z.
        let expected = (t * ts.x - b * ts.y + n * ts.z).normalize();
        let g = frame.capture("gbuffer.normal_roughness").unwrap();
        let packed = u32::from_le_bytes(g.texel(32, 24).try_into().unwrap());
        let unorm = |shift: u32| ((packed >> shift) & 0x3ff) as f32 / 1023.0;
        let got = oct_decode(unorm(0), unorm(10));
        assert!(got.angle_between(expected) < 0.004, "texel {texel:?} spin {spin}: normal {got} vs {expected}");
        assert!(got.angle_between(n) > 0.1, "the map must actually tilt the normal");
    }
    gpu.finish();
}

#[test]
fn alpha_map_cuts_out_geometry() {
    let gpu = Gpu::new();
    let mut scene = normal_mapped_plane([128, 128, 255], 0.0);
    // Left half transparent (grey alpha map: black = cut), right half opaque.
    let mut rgba = Vec::new();
    for _y in 0..2 {
        for x in 0..2 {
            let v = if x == 0 { 0 } else { 255 };
            rgba.extend_from_slice(&[v, v, v, 255]);
        }
    }
    scene.textures.push(TextureData { name: "cut-out".into(), width: 2, height: 2, rgba, srgb: false });
    scene.objects[0].material.alpha_map = Some(1);
    // Plane of 40 units at 5 units: one texel covers far more than the view; make it 4 units.
    scene.meshes[0] = MeshData::plane(4.0, 1.0);
    let frame = gpu.render(&Settings { capture: true, ..Default::default() }, &scene, 64, 48);
    let depth = frame.capture("depth").unwrap();
    // The plane spans x ≈ 11..53 of 64 pixels (±2 units at 5 units, 50° fov); uv.x is 0 at
    // world −X, so its left half (x ≈ 11..32) is cut out and its right half kept.
    let (mut cut, mut kept, mut n) = (0, 0, 0);
    for y in 12..36 {
        for x in 14..28 {
            cut += (depth.depth(x, y) == 0.0) as u32;
            kept += (depth.depth(x + 22, y) > 0.0) as u32;
            n += 1;
        }
    }
    assert_eq!((cut, kept), (n, n), "cut {cut} and kept {kept} of {n} pixels each");
    gpu.finish();
}

/// A plane facing the camera at 5 units with `material`, ambient radiance `ambient`, no
/// lights, and a 64x2 texture (index 0) whose left half (uv.x < 0.5) is `left`, right half
/// `right`, for the material's map to use.
fn two_halves_plane(ambient: Vec3, name: &str, [left, right]: [[u8; 4]; 2], srgb: bool, material: Material) -> Scene {
    let mut s = Scene {
        camera: Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, up: Vec3::Y, fov_y_deg: 50.0, near: 0.1 },
        ambient,
        ..Default::default()
    };
    let rgba: Vec<u8> = (0..2).flat_map(|_| (0..64).flat_map(|x| if x < 32 { left } else { right })).collect();
    s.textures.push(TextureData { name: name.into(), width: 64, height: 2, rgba, srgb });
    let m = s.add_mesh(MeshData::plane(4.0, 1.0));
    let rot = Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    s.add_object(m, material, Mat4::from_rotation_translation(rot, Vec3::new(0.0, 0.0, -5.0)));
    s
}

/// White base colour, no dielectric specular (so a metal reflects and a dielectric only
/// diffuses), roughness 0.5, metallic factor `metallic`, lit by a sun from just above the
/// camera, no ambient. With `map`, a 64x2 metallic-roughness map: blue 0 on its left half,
/// 255 on its right, green 255 (roughness = the factor) on both.
fn metal_plane(map: bool, metallic: f32) -> Scene {
    let material = Material {
        albedo: Vec3::ONE,
        specular: 0.0,
        metallic,
        roughness: 0.5,
        metal_rough_map: map.then_some(0),
        ..Default::default()
    };
    let halves = [[0, 255, 0, 255], [0, 255, 255, 255]];
    let mut s = two_halves_plane(Vec3::ZERO, "metallic-roughness map", halves, false, material);
    s.lights.push(Light::directional(Vec3::new(0.0, 0.2, -1.0), Vec3::ONE, 1.0));
    s
}

#[test]
fn metallic_roughness_map_sets_metallic_per_texel() {
    // glTF keeps metallic in the map's blue channel, roughness in its green. With the map
    // (blue 0 | 255) and metallic factor 1, the left half must light as the same plane with
    // metallic 0 everywhere (diffuse only) and the right half as metallic 1 (a white metal's
    // reflection): the two differ by far (checked), so each half shows which channel drove
    // it. Deferred (every preset) and forward.
    let gpu = Gpu::new();
    let (w, h) = (64u32, 48u32);
    use vkdefer::render::Preset;
    let mut configs: Vec<_> = Preset::ALL.iter().map(|&p| (vkdefer::render::RendererKind::Deferred, p)).collect();
    configs.push((vkdefer::render::RendererKind::Forward, Preset::Compact));
    for (renderer, gbuffer) in configs {
        let settings = Settings { renderer, gbuffer, capture: true, ..Default::default() };
        let [mapped, dielectric, metal] =
            [(true, 1.0), (false, 0.0), (false, 1.0)].map(|(map, m)| gpu.render(&settings, &metal_plane(map, m), w, h));
        let accum = |f: &vkdefer::render::RenderedFrame| f.capture("accum").unwrap().clone();
        let (mapped, dielectric, metal) = (accum(&mapped), accum(&dielectric), accum(&metal));
        // Pixels well inside each half (the plane spans x ≈ 11..52; the halves of the map
        // blend only near its middle, x ≈ 32).
        let mut checked = 0;
        for y in [18, 24, 30] {
            for (xs, want) in [(14u32..27, &dielectric), (38..51, &metal)] {
                for x in xs {
                    let (a, b) = (common::rgba16f(&mapped, x, y)[1], common::rgba16f(want, x, y)[1]);
                    let (d, m) = (common::rgba16f(&dielectric, x, y)[1], common::rgba16f(&metal, x, y)[1]);
                    assert!((d - m).abs() > 0.05 * d.max(m), "{renderer:?} {gbuffer:?}: metal and dielectric alike");
                    assert!(
                        (a / b - 1.0).abs() < 1e-2,
                        "{renderer:?} {gbuffer:?} ({x},{y}): with the map {a}, want {b} (dielectric {d}, metal {m})"
                    );
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 3 * 26);
    }
    gpu.finish();
}

/// Lit by ambient radiance 1 alone, albedo `tint`, with (or without) a 64x2 sRGB albedo map
/// of two colours, one per half.
fn albedo_plane(map: bool, tint: Vec3) -> Scene {
    let material = Material { albedo: tint, specular: 0.0, albedo_map: map.then_some(0), ..Default::default() };
    two_halves_plane(Vec3::ONE, "albedo map", [ALBEDO_LEFT, ALBEDO_RIGHT], true, material)
}

const ALBEDO_LEFT: [u8; 4] = [200, 100, 50, 255];
const ALBEDO_RIGHT: [u8; 4] = [30, 180, 240, 255];

#[test]
fn albedo_map_multiplies_the_albedo_in_linear_light() {
    // Ambient 1 and no lights: the accumulation is the albedo itself. With the map it is the
    // material's tint times the texel decoded from sRGB by its definition (oracle), on each
    // half; without it, the tint. Deferred (every preset) and forward. Tolerance 1.5% + 2e-3
    // per channel: the compact preset keeps albedo in 8 bits (measured there: up to 0.7%).
    let gpu = Gpu::new();
    let tint = Vec3::new(0.9, 0.6, 0.8);
    let decode = |t: [u8; 4]| Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32).map(|v| oracle::srgb_decode(v / 255.0));
    let configs = [
        (vkdefer::render::RendererKind::Deferred, vkdefer::render::Preset::Compact),
        (vkdefer::render::RendererKind::Deferred, vkdefer::render::Preset::Wide),
        (vkdefer::render::RendererKind::Deferred, vkdefer::render::Preset::Report),
        (vkdefer::render::RendererKind::Forward, vkdefer::render::Preset::Compact),
    ];
    for (renderer, gbuffer) in configs {
        let mut settings = Settings { renderer, gbuffer, capture: true, ..Default::default() };
        settings.ssao.enabled = false;
        settings.bloom.enabled = false;
        for map in [true, false] {
            let frame = gpu.render(&settings, &albedo_plane(map, tint), 64, 48);
            let accum = frame.capture("accum").unwrap();
            for y in [18, 24, 30] {
                for (xs, texel) in [(14u32..27, ALBEDO_LEFT), (38..51, ALBEDO_RIGHT)] {
                    let want = if map { tint * decode(texel) } else { tint };
                    for x in xs {
                        let got = common::rgba16f(accum, x, y);
                        let got = Vec3::new(got[0], got[1], got[2]);
                        let tolerance = want * 0.015 + Vec3::splat(2e-3);
                        assert!(
                            (got - want).abs().cmplt(tolerance).all(),
                            "{renderer:?} {gbuffer:?} map {map} ({x},{y}): {got} want {want}"
                        );
                    }
                }
            }
        }
    }
    gpu.finish();
}
