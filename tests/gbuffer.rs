//! G-buffer contents for a known set-up: a plane in front of the camera. Normals decode to
//! the analytic view-space normal and positions (stored or reconstructed from depth) match
//! the ray–plane intersection.

mod common;
use common::{oracle, rgba16f, rgba32f, Gpu};
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::{Preset, RenderedFrame, Settings};
use vkdefer::scene::{Camera, Light, Material, MeshData, Scene};

const W: u32 = 64;
const H: u32 = 48;
const PLANE_POINT: Vec3 = Vec3::new(0.0, 0.0, -5.0);

fn plane_scene(normal: Vec3, material: Material) -> Scene {
    let mut s = Scene {
        // Camera at the origin looking down −Z: view space == world space.
        camera: Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, up: Vec3::Y, fov_y_deg: 50.0, near: 0.1 },
        ambient: Vec3::splat(0.1),
        ..Default::default()
    };
    let m = s.add_mesh(MeshData::plane(100.0, 1.0));
    let rot = Quat::from_rotation_arc(Vec3::Y, normal.normalize());
    s.add_object(m, material, Mat4::from_rotation_translation(rot, PLANE_POINT));
    s.lights.push(Light::directional(Vec3::new(0.0, 0.0, -1.0), Vec3::ONE, 1.0));
    s
}

/// Analytic view-space position seen through pixel (x, y): the ray built by hand from
/// tan(fov/2) and the aspect (the camera sits at the origin looking down −Z, so view space
/// is world space), met with the plane.
fn analytic_position(cam: &Camera, n: Vec3, x: u32, y: u32) -> Vec3 {
    let (o, d) = oracle::ray(cam, x as f32, y as f32, W, H);
    let t = (PLANE_POINT - o).dot(n) / d.dot(n);
    o + d * t
}

/// View-space position from the depth capture: distance near / depth along the pixel's
/// hand-built ray (reverse-Z, infinite far plane).
fn position_from_depth(cam: &Camera, frame: &RenderedFrame, x: u32, y: u32) -> Vec3 {
    let depth = frame.capture("depth").expect("depth captured").depth(x, y);
    oracle::view_position_from_depth(cam, x, y, W, H, depth)
}

fn oct_decode(e: [f32; 2]) -> Vec3 {
    let f = [e[0] * 2.0 - 1.0, e[1] * 2.0 - 1.0];
    let mut n = Vec3::new(f[0], f[1], 1.0 - f[0].abs() - f[1].abs());
    let t = (-n.z).clamp(0.0, 1.0);
    n.x += if n.x >= 0.0 { -t } else { t };
    n.y += if n.y >= 0.0 { -t } else { t };
    n.normalize()
}

const PIXELS: [(u32, u32); 5] = [(32, 24), (3, 3), (60, 5), (10, 44), (50, 40)];

fn normals() -> [Vec3; 3] {
    [Vec3::Z, Vec3::new(0.3, 0.2, 1.0).normalize(), Vec3::new(-0.5, 0.4, 0.8).normalize()]
}

fn material() -> Material {
    Material { albedo: Vec3::new(0.6, 0.3, 0.1), metallic: 0.4, roughness: 0.7, ..Default::default() }
}

#[test]
fn compact_normals_albedo_and_depth_positions() {
    let gpu = Gpu::new();
    for n in normals() {
        let scene = plane_scene(n, material());
        let frame =
            gpu.render(&Settings { gbuffer: Preset::Compact, capture: true, ..Default::default() }, &scene, W, H);
        let a = frame.capture("gbuffer.base_metallic").unwrap();
        let b = frame.capture("gbuffer.normal_roughness").unwrap();
        for (x, y) in PIXELS {
            let p = analytic_position(&scene.camera, n, x, y);
            let q = position_from_depth(&scene.camera, &frame, x, y);
            assert!((p - q).length() <= 1e-3 * p.length(), "pixel ({x},{y}): position from depth {q} vs analytic {p}");

            let packed = u32::from_le_bytes(b.texel(x, y).try_into().unwrap());
            let unorm = |shift: u32| ((packed >> shift) & 0x3ff) as f32 / 1023.0;
            let decoded = oct_decode([unorm(0), unorm(10)]);
            // 10-bit octahedral encoding: about 0.1 degree worst case.
            assert!(decoded.angle_between(n) < 0.003, "pixel ({x},{y}): normal {decoded} vs {n}");
            // Roughness in 10 bits; the default specular 1 in the 2-bit alpha.
            assert!((unorm(20) - 0.7).abs() <= 0.5 / 1023.0, "roughness {}", unorm(20));
            assert_eq!(packed >> 30, 3, "specular 1");

            let t = a.texel(x, y);
            let m = material();
            for (c, want) in [m.albedo.x, m.albedo.y, m.albedo.z].into_iter().enumerate() {
                let got = oracle::srgb_decode(t[c] as f32 / 255.0);
                assert!((got - want).abs() < 0.004, "albedo channel {c}: {got} vs {want}");
            }
            assert!((t[3] as f32 / 255.0 - 0.4).abs() <= 0.5 / 255.0, "metallic {}", t[3]);
        }
    }
    gpu.finish();
}

#[test]
fn wide_and_report_store_positions_and_normals() {
    let gpu = Gpu::new();
    for n in normals() {
        let scene = plane_scene(n, material());
        let wide = gpu.render(&Settings { gbuffer: Preset::Wide, capture: true, ..Default::default() }, &scene, W, H);
        let report =
            gpu.render(&Settings { gbuffer: Preset::Report, capture: true, ..Default::default() }, &scene, W, H);
        for (x, y) in PIXELS {
            let p = analytic_position(&scene.camera, n, x, y);
            let wp = rgba16f(wide.capture("gbuffer.position_occlusion").unwrap(), x, y);
            assert!((Vec3::new(wp[0], wp[1], wp[2]) - p).length() <= 4e-3 * p.length(), "wide position {wp:?} vs {p}");
            let wn = rgba16f(wide.capture("gbuffer.normal_roughness").unwrap(), x, y);
            let decoded = oct_decode([wn[0], wn[1]]);
            assert!(decoded.angle_between(n) < 0.002, "wide normal {wn:?} vs {n}");
            assert!(
                (wn[2] - 0.7).abs() < 1e-3 && wn[3] == 1.0 && wp[3] == 1.0,
                "wide roughness, specular, occlusion {wn:?}"
            );

            let rp = rgba32f(report.capture("gbuffer.position").unwrap(), x, y);
            assert!(
                (Vec3::new(rp[0], rp[1], rp[2]) - p).length() <= 1e-4 * p.length(),
                "report position {rp:?} vs {p}"
            );
            let rn = rgba32f(report.capture("gbuffer.normal").unwrap(), x, y);
            assert!(Vec3::new(rn[0], rn[1], rn[2]).angle_between(n) < 1e-4, "report normal {rn:?} vs {n}");
            let t = rgba32f(report.capture("gbuffer.tangent").unwrap(), x, y);
            let b = rgba32f(report.capture("gbuffer.binormal").unwrap(), x, y);
            let (t, b) = (Vec3::new(t[0], t[1], t[2]), Vec3::new(b[0], b[1], b[2]));
            assert!(
                t.dot(n).abs() < 1e-4 && b.dot(n).abs() < 1e-4 && t.dot(b).abs() < 1e-4,
                "tangent frame not orthogonal"
            );
            assert!((t.length() - 1.0).abs() < 1e-4 && (b.length() - 1.0).abs() < 1e-4);
            let nm = rgba32f(report.capture("gbuffer.normal_map").unwrap(), x, y);
            assert!((Vec3::new(nm[0], nm[1], nm[2]) - Vec3::Z).length() < 1e-5, "flat normal map: {nm:?}");
            let c = rgba32f(report.capture("gbuffer.colour").unwrap(), x, y);
            assert!((Vec3::new(c[0], c[1], c[2]) - material().albedo).length() < 1e-6);
        }
    }
    gpu.finish();
}

#[test]
fn sky_pixels_keep_far_depth_and_background() {
    let gpu = Gpu::new();
    let mut scene = plane_scene(Vec3::Z, material());
    // Plane seen edge-on above the camera: the lower half of the image is sky.
    scene.objects[0].transform =
        Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)) * Mat4::from_rotation_x(std::f32::consts::PI);
    scene.background = Vec3::new(0.25, 0.5, 0.75);
    let frame = gpu.render(
        &Settings { capture: true, tonemap: vkdefer::render::Tonemap::None, ..Default::default() },
        &scene,
        W,
        H,
    );
    let depth = frame.capture("depth").unwrap();
    assert_eq!(depth.depth(32, 46), 0.0, "sky keeps the reverse-Z clear value");
    assert!(depth.depth(32, 2) > 0.0, "ceiling plane drawn at the top");
    let px = frame.image.get_pixel(32, 46);
    for (c, want) in [0.25f32, 0.5, 0.75].into_iter().enumerate() {
        let want = (oracle::srgb_encode(want) * 255.0).round();
        assert!((px[c] as f32 - want).abs() <= 1.0, "background channel {c}: {} vs {want}", px[c]);
    }
    gpu.finish();
}
