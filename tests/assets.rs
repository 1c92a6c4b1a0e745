//! The OBJ loader on the shared third-party assets (`../shared/assets`, see its README.txt):
//! triangle counts, textures, tangent frames, and the parser test corpora, which must give a
//! model or an error naming the file, never a panic. Pure CPU: no Vulkan needed.

mod common;
use common::assets;
use glam::{Vec2, Vec3};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use vkdefer::scene::{load_obj, load_scene_file, LoadOptions, MeshData, Model, SceneError};

fn load(rel: &str) -> Model {
    let path = assets(&[rel]).join(rel);
    load_obj(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Unit normals, unit tangents orthogonal to them, handedness ±1.
fn check_frames(name: &str, m: &MeshData) {
    for (i, v) in m.vertices.iter().enumerate() {
        let (n, t) = (Vec3::from(v.normal), Vec3::from_slice(&v.tangent[..3]));
        assert!((n.length() - 1.0).abs() < 1e-3, "{name} vertex {i}: normal {n}");
        assert!((t.length() - 1.0).abs() < 1e-3, "{name} vertex {i}: tangent {t}");
        assert!(t.dot(n).abs() < 1e-3, "{name} vertex {i}: tangent·normal = {}", t.dot(n));
        assert!(v.tangent[3] == 1.0 || v.tangent[3] == -1.0, "{name} vertex {i}: w = {}", v.tangent[3]);
    }
    assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()), "{name}: index out of range");
}

/// Fraction of UV-mapped triangles whose vertices' handedness matches the sign of the
/// triangle's area in UV space.
fn handedness_agreement(m: &MeshData) -> f32 {
    let (mut agree, mut total) = (0, 0);
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| &m.vertices[i as usize]);
        let area = (Vec2::from(b.uv) - Vec2::from(a.uv)).perp_dot(Vec2::from(c.uv) - Vec2::from(a.uv));
        if area.abs() < 1e-9 {
            continue;
        }
        total += 1;
        agree += [a, b, c].iter().all(|v| v.tangent[3] == area.signum()) as usize;
    }
    agree as f32 / total.max(1) as f32
}

#[test]
fn assets_load_with_their_triangle_counts_and_sane_frames() {
    let cases = [
        ("stanford-bunny/stanford-bunny.obj", 69_451),
        ("utah-teapot/teapot.obj", 6_320),
        ("spot/spot_textured.obj", 5_856),
        ("viking-room/viking_room.obj", 3_828),
        ("water-bottle-normalmap/WaterBottle.obj", 4_510),
        ("stanford-dragon-100k/dragon.obj", 100_000),
    ];
    for (rel, triangles) in cases {
        let m = load(rel);
        assert_eq!(m.triangles, triangles, "{rel}");
        assert_eq!(m.meshes.iter().map(|x| x.indices.len() / 3).sum::<usize>(), triangles, "{rel}");
        let (lo, hi) = m.bounds;
        assert!(lo.is_finite() && hi.is_finite() && (hi - lo).min_element() > 0.0, "{rel}: bounds {lo} {hi}");
        for mesh in &m.meshes {
            check_frames(rel, mesh);
        }
        assert!(m.parts.iter().all(|&(mesh, mat)| mesh < m.meshes.len() && mat < m.materials.len()), "{rel}");
        println!(
            "{rel}: {} tris, {} meshes, {} textures, warnings {:?}",
            m.triangles,
            m.meshes.len(),
            m.textures.len(),
            m.warnings
        );
    }
}

fn albedo_texture(m: &Model) -> &vkdefer::scene::TextureData {
    let i = m.materials[m.parts[0].1].albedo_map.expect("an albedo map");
    &m.textures[i]
}

#[test]
fn textured_assets_have_their_maps() {
    for rel in ["spot/spot_textured.obj", "viking-room/viking_room.obj"] {
        let m = load(rel);
        assert!(m.warnings.is_empty(), "{rel}: {:?}", m.warnings);
        let t = albedo_texture(&m);
        assert!(t.srgb && (t.width, t.height) == (1024, 1024) && t.rgba.len() == 1024 * 1024 * 4, "{rel}");
        // UV-mapped: the tangent handedness follows the UV winding almost everywhere.
        let agree = handedness_agreement(&m.meshes[0]);
        assert!(agree > 0.95, "{rel}: handedness matches the UV winding on only {:.1}%", agree * 100.0);
    }
    let m = load("water-bottle-normalmap/WaterBottle.obj");
    let mat = m.materials[m.parts[0].1];
    let normal = &m.textures[mat.normal_map.expect("a normal map")];
    assert!(!normal.srgb && (normal.width, normal.height) == (2048, 2048));
    assert!(albedo_texture(&m).srgb);
    // Its MTL uses the PBR extension: map_Pr (-imfchan g) and map_Pm (-imfchan b) of the
    // glTF occlusion-roughness-metallic file merge into one linear map, green roughness and
    // blue metallic, as glTF packs them; map_Ke is the emissive map (sRGB).
    let orm = &m.textures[mat.metal_rough_map.expect("a metallic-roughness map")];
    assert!(!orm.srgb && (orm.width, orm.height) == (2048, 2048));
    assert!(orm.rgba.chunks_exact(4).all(|p| p[0] == 0 && p[3] == 255), "red unused, opaque");
    assert!(m.textures[mat.emissive_map.expect("an emissive map")].srgb);
    assert!(mat.alpha_map.is_none() && (mat.metallic, mat.roughness) == (1.0, 1.0));
    assert!(handedness_agreement(&m.meshes[0]) > 0.95);
}

#[test]
fn dragon_reports_its_missing_texture_or_fails_in_strict_mode() {
    let m = load("stanford-dragon-100k/dragon.obj");
    let mat = m.materials[m.parts[0].1];
    assert_eq!(mat.albedo_map, None);
    assert!((mat.albedo - Vec3::new(0.3412, 0.8784, 0.7765)).abs().max_element() < 1e-4, "Kd {}", mat.albedo);
    assert_eq!(mat.opacity, 1.0, "d 1 wins over Tr 1");
    let warning = m.warnings.iter().find(|w| w.contains("wal67ar_small.jpg")).expect("a missing-texture warning");
    assert!(warning.contains("wire_087224198") && warning.contains("map_Kd"), "{warning}");
    let path = assets(&[]).join("stanford-dragon-100k/dragon.obj");
    match load_obj(&path, &LoadOptions { strict: true }) {
        Err(e @ SceneError::Texture { .. }) => assert!(e.to_string().contains("wal67ar_small.jpg"), "{e}"),
        other => panic!("strict: expected a texture error, got {:?}", other.map(|m| m.triangles)),
    }
}

#[test]
fn a_hand_built_quad_has_tangents_that_follow_its_uv_winding() {
    let dir = std::env::temp_dir().join(format!("vkdefer-assets-quad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The same quad twice: UVs as usual, and mirrored in u.
    let quads =
        [("quad.obj", "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"), ("mirrored.obj", "vt 1 0\nvt 0 0\nvt 0 1\nvt 1 1\n")];
    let mut signs = Vec::new();
    for (name, vt) in quads {
        let path = dir.join(name);
        std::fs::write(&path, format!("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n{vt}f 1/1 2/2 3/3 4/4\n")).unwrap();
        let m = load_obj(&path, &LoadOptions::default()).unwrap();
        let mesh = &m.meshes[0];
        check_frames(name, mesh);
        assert_eq!(handedness_agreement(mesh), 1.0, "{name}");
        // The tangent points along +u in both.
        let v = |p: [f32; 3]| mesh.vertices.iter().find(|v| v.position == p).unwrap();
        let (a, b) = (v([0.0, 0.0, 0.0]), v([1.0, 0.0, 0.0]));
        assert!(Vec3::from_slice(&a.tangent[..3]).x * (b.uv[0] - a.uv[0]) > 0.99, "{name}");
        signs.push(a.tangent[3]);
    }
    assert_eq!(signs[0], -signs[1], "mirroring the UVs flips the handedness");
}

#[test]
fn a_scene_file_places_real_assets() {
    let assets = assets(&["spot/spot_textured.obj", "viking-room/viking_room.obj", "stanford-dragon-100k/dragon.obj"]);
    let dir = std::env::temp_dir().join(format!("vkdefer-assets-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = assets.display();
    let text = format!(
        "[camera]\nposition = [0, 2, 6]\ntarget = [0, 0.5, 0]\nfov = 60\n\n\
         [[model]]\npath = \"{a}/spot/spot_textured.obj\"\nrotation = [0, 90, 0]\n\n\
         [[model]]\npath = \"{a}/spot/spot_textured.obj\"\ntranslation = [2, 0, 0]\n\n\
         [[model]]\npath = \"{a}/viking-room/viking_room.obj\"\nup = \"z\"\nscale = 2\n\n\
         [[model]]\npath = \"{a}/stanford-dragon-100k/dragon.obj\"\nscale = 0.1\n\n\
         [[light]]\ntype = \"point\"\nposition = [1, 2, 3]\nattenuation = [1, 0.35, 0.44]\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let (scene, settings) = load_scene_file(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    // Spot is loaded once for its two placements.
    assert_eq!((scene.meshes.len(), scene.objects.len(), scene.textures.len()), (3, 4, 2));
    assert!(scene.objects.iter().all(|o| o.mesh < scene.meshes.len()));
    let maps: Vec<_> = scene.objects.iter().map(|o| o.material.albedo_map).collect();
    assert_eq!(maps, [Some(0), Some(0), Some(1), None]);
    assert!(settings.warnings.iter().any(|w| w.contains("dragon.obj") && w.contains("wal67ar_small.jpg")));
    // Strict mode turns the dragon's missing texture into an error pointing at its path value.
    match load_scene_file(&path, &LoadOptions { strict: true }) {
        Err(SceneError::SceneFile { line, column, message, .. }) => {
            assert_eq!((line, column), (20, 8), "{message}");
            assert!(message.contains("wal67ar_small.jpg"), "{message}");
        }
        other => panic!("expected a scene-file error, got {:?}", other.map(|(s, _)| s.objects.len())),
    }
}

/// Every file in the corpora through `load_obj` (not only the .obj files: MTL, image and
/// licence files make good garbage input), normal and strict, inside `catch_unwind`.
#[test]
fn parser_corpora_give_models_or_errors_naming_the_file_never_panics() {
    let assets = assets(&["obj-test-corpora"]);
    let mut files = Vec::new();
    collect(&assets.join("obj-test-corpora"), &mut files);
    files.sort();
    assert!(files.len() > 100, "only {} corpus files", files.len());
    let (mut ok, mut err, mut obj_ok, mut obj_err) = (0, 0, 0, 0);
    for file in &files {
        for strict in [false, true] {
            let result = catch_unwind(AssertUnwindSafe(|| load_obj(file, &LoadOptions { strict })));
            let is_obj = file.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj"));
            match result {
                Err(_) => panic!("load_obj panicked on {} (strict: {strict})", file.display()),
                Ok(Ok(m)) => {
                    assert!(m.triangles > 0 && m.meshes.iter().all(|x| !x.indices.is_empty()), "{}", file.display());
                    if !strict {
                        ok += 1;
                        obj_ok += is_obj as usize;
                    }
                }
                Ok(Err(e)) => {
                    let message = e.to_string();
                    let named = if strict { e.path().display().to_string() } else { file.display().to_string() };
                    assert!(message.contains(&named), "{}: error does not name the file: {message}", file.display());
                    if !strict {
                        err += 1;
                        obj_err += is_obj as usize;
                        if is_obj {
                            println!("error: {message}");
                        }
                    }
                }
            }
        }
    }
    println!(
        "corpora: {} files: {ok} loaded, {err} errors; of them {} .obj: {obj_ok} loaded, {obj_err} errors",
        files.len(),
        obj_ok + obj_err
    );
    // A loader that rejects everything (or most things) must not pass: the corpora as
    // staged hold 86 .obj files of which 70 are valid models (the other 16 are the
    // corpora's deliberately broken files), and no file that is not an .obj parses.
    assert_eq!(obj_ok + obj_err, 86, "the corpora changed: {} .obj files", obj_ok + obj_err);
    assert!(obj_ok >= 70, "only {obj_ok} of the corpora's .obj files load (70 did)");
    assert_eq!(ok, obj_ok, "{} files that are not .obj loaded as models", ok - obj_ok);
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else {
            out.push(p);
        }
    }
}
