//! FXAA (`Settings::aa`): a hard diagonal edge gets intermediate values and flat regions stay
//! exactly as they were; the post pass is validation-clean.

mod common;
use common::Gpu;
use glam::{Mat4, Quat, Vec3};
use vkdefer::render::{Antialias, Settings, Tonemap};
use vkdefer::scene::{Camera, Material, MeshData, Scene};

/// A white unlit-looking square rotated 30° about the view axis, its edge crossing the image.
fn edge_scene() -> Scene {
    let mut s = Scene {
        camera: Camera {
            position: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 40.0,
            near: 0.1,
        },
        ambient: Vec3::ONE,
        ..Default::default()
    };
    let plane = s.add_mesh(MeshData::plane(10.0, 1.0));
    let rot = Quat::from_rotation_z(30f32.to_radians()) * Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    // Shifted so that one edge passes near the image centre.
    let m = Mat4::from_rotation_translation(rot, rot * Vec3::new(5.0, 0.0, 0.0));
    s.add_object(plane, Material { albedo: Vec3::ONE, specular: 0.0, ..Default::default() }, m);
    s
}

#[test]
fn fxaa_smooths_edges_and_keeps_flat_regions() {
    let gpu = Gpu::new();
    let s = edge_scene();
    let base = Settings { tonemap: Tonemap::None, ..Default::default() };
    let (w, h) = (128, 96);
    let plain = gpu.render(&base, &s, w, h).image;
    let smooth = gpu.render(&Settings { aa: Antialias::Fxaa, ..base }, &s, w, h).image;
    let intermediate = |img: &image::RgbaImage| img.pixels().filter(|p| p[0] > 25 && p[0] < 230).count();
    let (white, black) = (plain.pixels().filter(|p| p[0] == 255).count(), plain.pixels().filter(|p| p[0] == 0).count());
    assert!(white > 1000 && black > 1000, "the edge splits the image ({white} white, {black} black)");
    assert_eq!(intermediate(&plain), 0, "without FXAA the edge is hard");
    let soft = intermediate(&smooth);
    assert!(soft > 40, "FXAA left the edge hard ({soft} intermediate pixels)");
    // Pixels whose 5x5 neighbourhood is flat in the plain image are unchanged.
    let mut flat_checked = 0;
    for y in 2..h - 2 {
        for x in 2..w - 2 {
            let v = plain.get_pixel(x, y)[0];
            let flat = (0..5).all(|dy| (0..5).all(|dx| plain.get_pixel(x + dx - 2, y + dy - 2)[0] == v));
            if flat {
                assert_eq!(smooth.get_pixel(x, y), plain.get_pixel(x, y), "flat pixel ({x},{y}) changed");
                flat_checked += 1;
            }
        }
    }
    assert!(flat_checked > 8000, "{flat_checked} flat pixels checked");
    gpu.finish();
}
