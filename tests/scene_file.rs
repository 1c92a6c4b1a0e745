//! Scene files (`src/scene/file.rs`): how a `[[model]]`'s placement keys become its world
//! transform. Pure CPU: no Vulkan needed.

use glam::{Mat4, Vec3};
use vkdefer::scene::{load_scene_file, LoadOptions};

/// The transform of the one model of a scene file whose `[[model]]` has `keys` besides its
/// path (a one-triangle OBJ beside the file).
fn model_transform(name: &str, keys: &str) -> Mat4 {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("scene_file").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tri.obj"), "v 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n").unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, format!("[[model]]\npath = \"tri.obj\"\n{keys}\n")).unwrap();
    let (scene, _) = load_scene_file(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.objects.len(), 1);
    scene.objects[0].transform
}

fn assert_maps(m: Mat4, from: Vec3, to: Vec3, what: &str) {
    let got = m.transform_point3(from);
    assert!(got.abs_diff_eq(to, 1e-5), "{what}: {from} goes to {got}, want {to}");
}

/// `rotation = [x, y, z]` turns the model by x degrees about the world X axis, then y about
/// the world Y axis, then z about the world Z axis: R = Rz · Ry · Rx. Worked out by hand with
/// the right-handed quarter turns Rx: Y → Z, Z → −Y; Ry: Z → X, X → −Z; Rz: X → Y, Y → −X.
/// Each pair of axes is turned at once, so any other order (or the intrinsic reading, which
/// reverses it) moves some axis elsewhere.
#[test]
fn rotation_angles_compose_about_the_world_x_then_y_then_z_axes() {
    let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
    // [90, 90, 0]: X stays under Rx, then Ry takes it to −Z; Y → Z → X; Z → −Y → −Y.
    let m = model_transform("xy", "rotation = [90, 90, 0]");
    assert_maps(m, x, -z, "[90, 90, 0]");
    assert_maps(m, y, x, "[90, 90, 0]");
    assert_maps(m, z, -y, "[90, 90, 0]");
    // [0, 90, 90]: X → −Z → −Z; Y → Y → −X; Z → X → Y.
    let m = model_transform("yz", "rotation = [0, 90, 90]");
    assert_maps(m, x, -z, "[0, 90, 90]");
    assert_maps(m, y, -x, "[0, 90, 90]");
    assert_maps(m, z, y, "[0, 90, 90]");
    // [90, 0, 90]: X → X → Y; Y → Z → Z; Z → −Y → X.
    let m = model_transform("xz", "rotation = [90, 0, 90]");
    assert_maps(m, x, y, "[90, 0, 90]");
    assert_maps(m, y, z, "[90, 0, 90]");
    assert_maps(m, z, x, "[90, 0, 90]");
    // With translation and scale: translation · rotation · scale, so (1, 0, 0) scaled by 2
    // then turned by [90, 90, 0] lands at −2 Z, then moves by the translation.
    let m = model_transform("trs", "rotation = [90, 90, 0]\ntranslation = [1, 2, 3]\nscale = 2");
    assert_maps(m, x, Vec3::new(1.0, 2.0, 1.0), "[90, 90, 0], scale 2, translation [1, 2, 3]");
    assert_maps(m, Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), "the origin");
}
