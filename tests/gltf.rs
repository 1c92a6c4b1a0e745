//! glTF 2.0: the staged Khronos sample models load with the triangle counts their
//! README.txt gives and render validation-clean; each model's own test (texture
//! coordinates, node orientation, alpha modes, sparse accessors, two-sided surfaces,
//! generated tangents) checked against what its upstream README says; the same water bottle
//! as OBJ and as glTF gives the same G-buffer; and a corpus of broken files, made here by
//! mutating Box and BoxTextured, each fails with its own error naming the file and object.

mod common;
use common::{assets, diff, oracle, Gpu};
use glam::Vec3;
use std::path::{Path, PathBuf};
use vkdefer::render::{DebugView, Preset, Settings};
use vkdefer::scene::builtin::stage_with_model;
use vkdefer::scene::gltf::load_gltf;
use vkdefer::scene::{load_obj, LoadOptions, Model, Scene};

/// The staged models (folder names under `gltf/`).
const MODELS: &[&str] = &[
    "Box",
    "BoxTextured",
    "Duck",
    "Avocado",
    "DamagedHelmet",
    "WaterBottle",
    "MetalRoughSpheresNoTextures",
    "NormalTangentTest",
    "TextureCoordinateTest",
    "OrientationTest",
    "AlphaBlendModeTest",
    "MultiUVTest",
    "TextureTransformTest",
    "UnlitTest",
    "TwoSidedPlane",
    "SimpleSparseAccessor",
];

fn gltf_dir() -> PathBuf {
    assets(&["gltf/README.txt"]).join("gltf")
}

fn load(rel: &str) -> Model {
    let path = gltf_dir().join(rel);
    load_gltf(&path, &LoadOptions { strict: true }).unwrap_or_else(|e| panic!("{e}"))
}

/// `(file relative to gltf/, triangles)` of every model file a README.txt lists: the line
/// after the file's name reads `triangles : N` (the count drawn by the default scene).
fn readme_counts(model: &str) -> Vec<(String, usize)> {
    let text = std::fs::read_to_string(gltf_dir().join(model).join("README.txt")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for w in lines.windows(2) {
        let file = w[0].trim();
        let Some(count) = w[1].trim().strip_prefix("triangles :") else { continue };
        if !(file.ends_with(".gltf") || file.ends_with(".glb")) {
            continue;
        }
        // "18 in meshes, 24 drawn by the scene": the drawn count is the last number.
        let numbers: Vec<usize> = count
            .split(|c: char| !c.is_ascii_digit() && c != ',')
            .filter_map(|n| n.replace(',', "").parse().ok())
            .collect();
        out.push((format!("{model}/{file}"), *numbers.last().expect("a triangle count")));
    }
    assert!(!out.is_empty(), "{model}/README.txt lists no model file");
    out
}

#[test]
fn every_staged_model_loads_with_its_triangle_count_and_renders() {
    let gpu = Gpu::new();
    let (w, h) = (160, 90);
    let mut files = 0;
    for model in MODELS {
        for (rel, triangles) in readme_counts(model) {
            let m = load(&rel);
            assert_eq!(m.triangles, triangles, "{rel}: triangles drawn by the default scene");
            files += 1;
            if !rel.contains("/glTF/") {
                continue; // .glb and embedded copies: loaded and counted, rendered once
            }
            let scene = stage_with_model(m, false);
            let settings = Settings { shadows: Default::default(), ..Default::default() };
            let frame = gpu.render(&settings, &scene, w, h);
            let mut bare = scene.clone();
            bare.objects.truncate(1);
            let without = gpu.render(&settings, &bare, w, h);
            let covered = diff(&frame.image, &without.image, |_, _| true).differing;
            assert!(covered > (w * h / 100) as usize, "{rel}: the model covers only {covered} pixels");
        }
    }
    assert!(files >= 20, "{files} model files listed");
    gpu.finish();
}

#[test]
fn glb_and_embedded_copies_load_as_the_separate_files_do() {
    for (a, b) in [
        ("Box/glTF/Box.gltf", "Box/glTF-Binary/Box.glb"),
        ("Box/glTF/Box.gltf", "Box/glTF-Embedded/Box.gltf"),
        ("BoxTextured/glTF/BoxTextured.gltf", "BoxTextured/glTF-Binary/BoxTextured.glb"),
        ("Duck/glTF/Duck.gltf", "Duck/glTF-Binary/Duck.glb"),
    ] {
        let (a, b) = (load(a), load(b));
        assert_eq!(a.meshes.len(), b.meshes.len());
        for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
            assert_eq!(ma.vertices, mb.vertices);
            assert_eq!(ma.indices, mb.indices);
        }
        assert_eq!(a.materials, b.materials);
        assert_eq!(a.textures.len(), b.textures.len());
        for (ta, tb) in a.textures.iter().zip(&b.textures) {
            assert_eq!((ta.width, ta.height, &ta.rgba), (tb.width, tb.height, &tb.rgba));
        }
    }
}

/// Centroid of a part's vertices in model space.
fn centroid(m: &Model, part: usize) -> Vec3 {
    let (mesh, _) = m.parts[part];
    let t = m.transforms[part];
    let v = &m.meshes[mesh].vertices;
    v.iter().map(|v| t.transform_point3(Vec3::from(v.position))).sum::<Vec3>() / v.len() as f32
}

/// The unit direction of greatest extent of a part (power iteration on the covariance).
fn main_axis(m: &Model, part: usize) -> Vec3 {
    let (mesh, _) = m.parts[part];
    let t = m.transforms[part];
    let c = centroid(m, part);
    let pts: Vec<Vec3> =
        m.meshes[mesh].vertices.iter().map(|v| t.transform_point3(Vec3::from(v.position)) - c).collect();
    let cov = pts.iter().fold(glam::Mat3::ZERO, |acc, p| acc + glam::Mat3::from_cols(*p * p.x, *p * p.y, *p * p.z));
    let mut axis = Vec3::new(0.577, 0.578, 0.579);
    for _ in 0..100 {
        axis = (cov * axis).normalize();
    }
    axis
}

#[test]
fn orientation_test_arrows_point_at_their_targets() {
    // OrientationTest (upstream README): each arrow, placed by a node rotation (quaternions for
    // X1/Y1/Z1, matrices for X2/Y2/Z2), must point straight at the target of its colour, whose
    // position is baked into its vertices. The arrow's long axis must then run through the
    // target: the angle between that axis and the direction from the arrow to the target is
    // (nearly) zero. A transposed rotation turns the arrow away by twice its angle (15 to 35
    // degrees here).
    let m = load("OrientationTest/glTF/OrientationTest.gltf");
    // Scene node order [5, 12, 10, 3, 1, 8, 11, 4, 7, 0, 9, 2, 6] draws one part per node;
    // the arrows are nodes 0-5, their targets nodes 7-12 (ArrowX1 -> TargetX1 = node 7, ...).
    let order = [5usize, 12, 10, 3, 1, 8, 11, 4, 7, 0, 9, 2, 6];
    let part_of = |node: usize| order.iter().position(|&n| n == node).unwrap();
    assert_eq!(m.parts.len(), order.len());
    for (arrow, target) in (0..6).zip(7..13) {
        let (a, t) = (part_of(arrow), part_of(target));
        let axis = main_axis(&m, a);
        let to_target = (centroid(&m, t) - centroid(&m, a)).normalize();
        let angle = axis.dot(to_target).abs().clamp(0.0, 1.0).acos().to_degrees();
        assert!(angle < 4.0, "arrow node {arrow}: its axis is {angle:.1} degrees off its target");
    }
}

/// A camera looking straight at the XY plane (z = 0) from +Z, framing [-half, half]².
fn facing_camera(centre: Vec3, half: f32) -> vkdefer::scene::Camera {
    let fov = 40f32;
    let distance = half / (fov.to_radians() * 0.5).tan();
    vkdefer::scene::Camera {
        position: centre + Vec3::Z * distance,
        target: centre,
        up: Vec3::Y,
        fov_y_deg: fov,
        near: 0.01,
    }
}

/// The model alone, lit by one directional light from the camera's side, no effects.
fn lone_scene(m: Model, camera: vkdefer::scene::Camera, light_dir: Vec3) -> Scene {
    let mut s = Scene { camera, ambient: Vec3::splat(0.0), background: Vec3::ZERO, ..Default::default() };
    for (mesh, material, t) in m.append_to(&mut s) {
        s.add_object(mesh, material, t);
    }
    s.lights.push(vkdefer::scene::Light::directional(light_dir, Vec3::ONE, 1.0));
    s
}

fn plain_settings(view: DebugView) -> Settings {
    let mut s = Settings { debug_view: view, gbuffer: Preset::Report, bulbs: false, ..Default::default() };
    s.ssao.enabled = false;
    s.bloom.enabled = false;
    s.shadows.enabled = false;
    s
}

#[test]
fn texture_coordinate_test_shows_each_labelled_square_at_its_place() {
    // TextureCoordinateTest (upstream README): UV (0, 0) is the top-left of the image. Each
    // of the four squares maps one corner region of the template (its label and checkered
    // corner) with UVs that run from 0 at the image's top-left. Checked through the albedo
    // G-buffer view: on a grid over each square, every point whose texel (read here from the
    // PNG, row 0 at the top) is dark renders dark, and every point whose texel is white
    // renders in the material's colour. UVs read bottom-up would put the labels' ink where
    // the template is white.
    let path = gltf_dir().join("TextureCoordinateTest/glTF/TextureCoordinateTest.gltf");
    let m = load("TextureCoordinateTest/glTF/TextureCoordinateTest.gltf");
    let (lo, hi) = m.bounds;
    let centre = (lo + hi) * 0.5;
    let half = (hi - lo).max_element() * 0.55;
    let cam = facing_camera(centre, half);
    let (w, h) = (512, 512);
    let texture = image::open(path.parent().unwrap().join("TextureCoordinateTemplate.png")).unwrap().to_luma8();
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let scene = lone_scene(m.clone(), cam, Vec3::NEG_Z);
    let gpu = Gpu::new();
    let frame = gpu.render(&plain_settings(DebugView::Albedo), &scene, w, h);
    gpu.finish();
    let (mut report, mut counts) = (Vec::new(), Vec::new());
    let mut squares = 0;
    for (part, &(mesh, material)) in m.parts.iter().enumerate() {
        let data = &m.meshes[mesh];
        if data.name.starts_with("BackPlane") {
            continue; // the background the four labelled squares stand on
        }
        squares += 1;
        // Which square this is (by its name), and the UV range the file's accessor of that
        // name gives (its min and max, read from the JSON here). The convention under test:
        // the square's top-left corner in the world shows (u min, v min), its right edge
        // u max, its bottom edge v max.
        let label = data.name.split("Mesh").next().unwrap().to_string();
        let acc = json["accessors"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["name"] == format!("{label}_TEXCOORD_0"))
            .unwrap_or_else(|| panic!("accessor {label}_TEXCOORD_0"));
        let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap() as f32;
        let (ulo, uhi) = (
            glam::Vec2::new(f(&acc["min"], 0), f(&acc["min"], 1)),
            glam::Vec2::new(f(&acc["max"], 0), f(&acc["max"], 1)),
        );
        let t = m.transforms[part];
        let (wlo, whi) = data
            .vertices
            .iter()
            .map(|v| t.transform_point3(Vec3::from(v.position)))
            .fold((Vec3::MAX, Vec3::MIN), |(l, h), p| (l.min(p), h.max(p)));
        let at = |uv: glam::Vec2| {
            let s = (uv - ulo) / (uhi - ulo);
            Vec3::new(wlo.x + (whi.x - wlo.x) * s.x, whi.y - (whi.y - wlo.y) * s.y, (wlo.z + whi.z) * 0.5)
        };
        let colour = m.materials[material].albedo;
        let (mut dark_ok, mut dark, mut light_ok, mut light) = (0, 0, 0, 0);
        for iy in 1..100 {
            for ix in 1..100 {
                let uv = ulo + (uhi - ulo) * glam::Vec2::new(ix as f32 / 100.0, iy as f32 / 100.0);
                let (tx, ty) = ((uv.x * texture.width() as f32) as u32, (uv.y * texture.height() as f32) as u32);
                // Only texels whose 3x3 neighbourhood is all ink or all paper: filtering
                // blurs the rest.
                let near: Vec<u8> = (0..9)
                    .map(|k| {
                        let x = (tx as i32 + k % 3 - 1).clamp(0, texture.width() as i32 - 1) as u32;
                        let y = (ty as i32 + k / 3 - 1).clamp(0, texture.height() as i32 - 1) as u32;
                        texture.get_pixel(x, y).0[0]
                    })
                    .collect();
                let (px, py) = oracle::pixel(&cam, at(uv), w, h);
                let got = frame.image.get_pixel(px, py).0;
                let brightest = (0..3).map(|i| got[i]).max().unwrap();
                if near.iter().all(|&l| l < 60) {
                    dark += 1;
                    dark_ok += usize::from(brightest < 90);
                } else if near.iter().all(|&l| l > 200) {
                    light += 1;
                    let want = colour.to_array().map(oracle::srgb_encode).map(|c| (c * 255.0) as i32);
                    light_ok += usize::from((0..3).all(|i| (got[i] as i32 - want[i]).abs() < 24));
                }
            }
        }
        // Labels read upside down (UVs taken bottom-up) put about 2% of the paper samples
        // under ink: allow 0.5%.
        if dark < 20 || dark_ok * 20 < dark * 19 || light_ok * 200 < light * 199 {
            report.push(format!("{}: ink {dark_ok}/{dark} dark, paper {light_ok}/{light} in its colour", data.name));
        }
        counts.push(format!("{}: ink {dark_ok}/{dark} dark, paper {light_ok}/{light} in its colour", data.name));
    }
    assert_eq!(squares, 4, "the four labelled squares");
    assert!(report.is_empty(), "{}", report.join("\n"));
    eprintln!("{}", counts.join("\n"));
}

/// World position as an affine function of uv over a flat part, from three of its corners.
fn uv_to_world(m: &Model, part: usize) -> impl Fn(glam::Vec2) -> Vec3 {
    let (mesh, _) = m.parts[part];
    let t = m.transforms[part];
    let v = &m.meshes[mesh].vertices;
    let corner = |i: usize| (glam::Vec2::from(v[i].uv), t.transform_point3(Vec3::from(v[i].position)));
    let (a, b, c) = (corner(0), corner(1), corner(2));
    let (du1, du2) = (b.0 - a.0, c.0 - a.0);
    let det = du1.x * du2.y - du2.x * du1.y;
    move |uv: glam::Vec2| {
        let d = uv - a.0;
        let s = (d.x * du2.y - du2.x * d.y) / det;
        let r = (du1.x * d.y - d.x * du1.y) / det;
        a.1 + (b.1 - a.1) * s + (c.1 - a.1) * r
    }
}

#[test]
fn alpha_blend_mode_test_cuts_blends_and_ignores_alpha_as_its_modes_say() {
    // AlphaBlendModeTest (upstream README): five boxes share one texture whose alpha is a
    // linear ramp. OPAQUE ignores the alpha (the whole box shows); BLEND shows what is behind
    // where alpha is 0 and mixes where it is between; MASK with alphaCutoff 0.25, the default
    // (0.5) and 0.75 cuts each texel away below its cutoff. Checked on a grid over each box:
    // whether the box shows at a point (the render differs from one without the boxes) against
    // the texture's alpha there, read from the PNG here.
    let path = gltf_dir().join("AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf");
    let m = load("AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf");
    let alpha = image::open(path.parent().unwrap().join("AlphaBlendLabels.png")).unwrap().to_rgba8();
    let (lo, hi) = m.bounds;
    let centre = Vec3::new((lo.x + hi.x) * 0.5, 1.05, 0.0);
    let cam = facing_camera(centre, 1.9);
    let (w, h) = (1024, 512);
    let mut bare = m.clone();
    let keep: Vec<usize> = (0..m.parts.len()).filter(|&p| !m.meshes[m.parts[p].0].name.starts_with("Test")).collect();
    bare.parts = keep.iter().map(|&p| m.parts[p]).collect();
    bare.transforms = keep.iter().map(|&p| m.transforms[p]).collect();
    let light = Vec3::new(0.2, -0.3, -1.0);
    let gpu = Gpu::new();
    let albedo = gpu.render(&plain_settings(DebugView::Albedo), &lone_scene(m.clone(), cam, light), w, h);
    let albedo_bare = gpu.render(&plain_settings(DebugView::Albedo), &lone_scene(bare.clone(), cam, light), w, h);
    let lit = gpu.render(&plain_settings(DebugView::Final), &lone_scene(m.clone(), cam, light), w, h);
    let lit_bare = gpu.render(&plain_settings(DebugView::Final), &lone_scene(bare, cam, light), w, h);
    gpu.finish();
    let texel_alpha = |uv: glam::Vec2| {
        // The ramp's alpha where its 3x3 neighbourhood is even (within 2%), else None.
        let (tx, ty) = ((uv.x * alpha.width() as f32) as i32, (uv.y * alpha.height() as f32) as i32);
        let near: Vec<f32> = (0..9)
            .map(|k| {
                let x = (tx + k % 3 - 1).clamp(0, alpha.width() as i32 - 1) as u32;
                let y = (ty + k / 3 - 1).clamp(0, alpha.height() as i32 - 1) as u32;
                alpha.get_pixel(x, y).0[3] as f32 / 255.0
            })
            .collect();
        let (a, b) = near.iter().fold((1f32, 0f32), |(a, b), &v| (a.min(v), b.max(v)));
        (b - a < 0.02).then_some(near[4])
    };
    let differs = |a: &image::RgbaImage, b: &image::RgbaImage, x: u32, y: u32, by: i32| {
        let (p, q) = (a.get_pixel(x, y).0, b.get_pixel(x, y).0);
        (0..3).any(|i| (p[i] as i32 - q[i] as i32).abs() > by)
    };
    let mut report = Vec::new();
    for (part, &(mesh, _)) in m.parts.iter().enumerate() {
        let name = m.meshes[mesh].name.clone();
        let cutoff = match name.split("Mesh").next().unwrap() {
            "TestCutoff25" => Some(0.25),
            "TestCutoffDefault" => Some(0.5),
            "TestCutoff75" => Some(0.75),
            "TestOpaque" | "TestBlend" => None,
            _ => continue,
        };
        let at = uv_to_world(&m, part);
        let v = &m.meshes[mesh].vertices;
        let (ulo, uhi) = v.iter().fold((glam::Vec2::MAX, glam::Vec2::MIN), |(l, h), v| {
            (l.min(glam::Vec2::from(v.uv)), h.max(glam::Vec2::from(v.uv)))
        });
        let (mut agree, mut total, mut clear, mut mixed) = (0, 0, 0, 0);
        for iy in 2..98 {
            for ix in 2..98 {
                let uv = ulo + (uhi - ulo) * glam::Vec2::new(ix as f32 / 100.0, iy as f32 / 100.0);
                let Some(a) = texel_alpha(uv) else { continue };
                let (x, y) = oracle::pixel(&cam, at(uv), w, h);
                match (name.as_str(), cutoff) {
                    (_, Some(c)) => {
                        if (a - c).abs() < 0.04 {
                            continue; // at the cut: filtering decides
                        }
                        total += 1;
                        agree += usize::from(differs(&albedo.image, &albedo_bare.image, x, y, 2) == (a >= c));
                    }
                    (n, None) if n.starts_with("TestOpaque") => {
                        total += 1;
                        clear += usize::from(a < 0.05);
                        agree += usize::from(differs(&albedo.image, &albedo_bare.image, x, y, 2));
                    }
                    _ => {
                        // BLEND: behind shows through unchanged where alpha is 0, and the box
                        // mixes in where alpha is well between 0 and 1.
                        if a < 0.01 {
                            total += 1;
                            clear += 1;
                            agree += usize::from(!differs(&lit.image, &lit_bare.image, x, y, 3));
                        } else if (0.3..0.7).contains(&a) {
                            total += 1;
                            mixed += 1;
                            agree += usize::from(differs(&lit.image, &lit_bare.image, x, y, 6));
                        }
                    }
                }
            }
        }
        let enough = match cutoff {
            Some(_) => total > 500,
            None if name.starts_with("TestOpaque") => clear > 100,
            None => clear > 100 && mixed > 100,
        };
        if !enough || agree * 100 < total * 98 {
            report.push(format!("{name}: {agree} of {total} points as the mode says ({clear} clear, {mixed} mixed)"));
        }
    }
    assert!(report.is_empty(), "{}", report.join("\n"));
}

#[test]
fn unlit_materials_show_their_exact_base_colour() {
    // UnlitTest (upstream README): KHR_materials_unlit (required by the file) shows the base
    // colour whatever the lights: with tonemapping off and exposure 1, every pixel well inside
    // each object is the sRGB encoding of its baseColorFactor (read from the JSON here),
    // however it faces the light.
    let path = gltf_dir().join("UnlitTest/glTF/UnlitTest.gltf");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let m = load("UnlitTest/glTF/UnlitTest.gltf");
    let (lo, hi) = m.bounds;
    let cam = vkdefer::scene::Camera {
        position: (lo + hi) * 0.5 + Vec3::new(0.8, 1.2, 4.0),
        target: (lo + hi) * 0.5,
        up: Vec3::Y,
        fov_y_deg: 50.0,
        near: 0.01,
    };
    let (w, h) = (320, 180);
    let mut settings = plain_settings(DebugView::Final);
    settings.tonemap = vkdefer::render::Tonemap::None;
    let gpu = Gpu::new();
    let frame = gpu.render(&settings, &lone_scene(m.clone(), cam, Vec3::new(-1.0, -0.5, -0.3)), w, h);
    gpu.finish();
    for (part, &(_, material)) in m.parts.iter().enumerate() {
        let name = &m.material_names[material];
        let factor = json["materials"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| j["name"] == name.as_str())
            .map(|j| j["pbrMetallicRoughness"]["baseColorFactor"].clone())
            .unwrap();
        let want: Vec<i32> =
            (0..3).map(|i| (oracle::srgb_encode(factor[i].as_f64().unwrap() as f32) * 255.0).round() as i32).collect();
        let (x, y) = oracle::pixel(&cam, centroid(&m, part), w, h);
        // The 5x5 pixels around the object's centre, which faces the camera and the light
        // at different angles across the object's faces.
        for dy in -2..=2i32 {
            for dx in -2..=2i32 {
                let p = frame.image.get_pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32).0;
                for i in 0..3 {
                    assert!((p[i] as i32 - want[i]).abs() <= 1, "{name} at ({x}+{dx}, {y}+{dy}): {p:?}, want {want:?}");
                }
            }
        }
    }
}

#[test]
fn sparse_accessor_moves_the_vertices_it_names() {
    // SimpleSparseAccessor: POSITION is a base grid of 14 vertices with a sparse override
    // of some of them (upstream README: the override lifts the middle vertices, giving the
    // shape of the screenshot). Read the file's bytes by hand here and check the loaded
    // positions equal the sparse values at the sparse indices and the base elsewhere.
    let dir = gltf_dir().join("SimpleSparseAccessor/glTF");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("SimpleSparseAccessor.gltf")).unwrap()).unwrap();
    let buffer_uri = json["buffers"][0]["uri"].as_str().unwrap();
    let bin = std::fs::read(dir.join(buffer_uri)).unwrap();
    let pos = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"].as_u64().unwrap() as usize;
    let acc = &json["accessors"][pos];
    let view_start = |v: &serde_json::Value| {
        let view = &json["bufferViews"][v["bufferView"].as_u64().unwrap() as usize];
        view["byteOffset"].as_u64().unwrap_or(0) as usize + v["byteOffset"].as_u64().unwrap_or(0) as usize
    };
    let f32_at = |o: usize| f32::from_le_bytes(bin[o..o + 4].try_into().unwrap());
    let count = acc["count"].as_u64().unwrap() as usize;
    let base = view_start(acc);
    let mut want: Vec<Vec3> = (0..count)
        .map(|i| Vec3::new(f32_at(base + 12 * i), f32_at(base + 12 * i + 4), f32_at(base + 12 * i + 8)))
        .collect();
    let sparse = &acc["sparse"];
    let n = sparse["count"].as_u64().unwrap() as usize;
    assert_eq!(sparse["indices"]["componentType"], 5123, "u16 sparse indices in this file");
    let (is, vs) = (view_start(&sparse["indices"]), view_start(&sparse["values"]));
    let mut moved = 0;
    for k in 0..n {
        let i = u16::from_le_bytes(bin[is + 2 * k..is + 2 * k + 2].try_into().unwrap()) as usize;
        let v = Vec3::new(f32_at(vs + 12 * k), f32_at(vs + 12 * k + 4), f32_at(vs + 12 * k + 8));
        moved += usize::from(v != want[i]);
        want[i] = v;
    }
    assert!(moved > 0, "the sparse values change some vertex");
    let m = load("SimpleSparseAccessor/glTF/SimpleSparseAccessor.gltf");
    // No NORMAL: flat normals unweld the corners; every loaded vertex is one of the wanted
    // positions, and every wanted position a corner uses is there.
    let got: Vec<Vec3> = m.meshes[0].vertices.iter().map(|v| Vec3::from(v.position)).collect();
    for p in &got {
        assert!(want.contains(p), "vertex {p} is neither a base nor a sparse position");
    }
    let (lo, hi) = m.bounds;
    let (wlo, whi) = want.iter().fold((Vec3::MAX, Vec3::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
    assert_eq!((lo, hi), (wlo, whi), "bounds include the moved vertices");
}

#[test]
fn two_sided_plane_is_lit_from_both_sides() {
    // TwoSidedPlane: one doubleSided quad; seen from the front and from the back with the
    // light behind the camera each time, both sides are lit (a one-sided quad would be culled
    // from the back, or lit as its front's back: black).
    let m = load("TwoSidedPlane/glTF/TwoSidedPlane.gltf");
    let (lo, hi) = m.bounds;
    let centre = (lo + hi) * 0.5;
    // The plane's normal: the thinnest axis of its bounds.
    let size = hi - lo;
    let normal = if size.x <= size.y && size.x <= size.z {
        Vec3::X
    } else if size.y <= size.z {
        Vec3::Y
    } else {
        Vec3::Z
    };
    let gpu = Gpu::new();
    let (w, h) = (64, 64);
    for side in [1.0f32, -1.0] {
        let eye = centre + normal * side * size.max_element() * 2.0;
        let up = if normal == Vec3::Y { Vec3::Z } else { Vec3::Y };
        let cam = vkdefer::scene::Camera { position: eye, target: centre, up, fov_y_deg: 45.0, near: 0.01 };
        let scene = lone_scene(m.clone(), cam, (centre - eye).normalize());
        let frame = gpu.render(&plain_settings(DebugView::Final), &scene, w, h);
        let p = frame.image.get_pixel(w / 2, h / 2).0;
        assert!(p[0] as u32 + p[1] as u32 + p[2] as u32 > 60, "side {side}: the centre is dark: {p:?}");
    }
    gpu.finish();
}

/// (corners whose tangent runs along +u and whose bitangent cross(n, t)·w runs along +v,
/// corners checked), over every triangle with non-degenerate UVs; ∂p/∂u and ∂p/∂v are
/// worked out from each triangle here.
fn tangent_agreement(m: &Model) -> (usize, usize) {
    let (mut agree, mut total) = (0usize, 0usize);
    for mesh in &m.meshes {
        for t in mesh.indices.chunks_exact(3) {
            let v = [t[0], t[1], t[2]].map(|i| mesh.vertices[i as usize]);
            let p = v.map(|v| Vec3::from(v.position));
            let uv = v.map(|v| glam::Vec2::from(v.uv));
            let (e1, e2, d1, d2) = (p[1] - p[0], p[2] - p[0], uv[1] - uv[0], uv[2] - uv[0]);
            let det = d1.x * d2.y - d2.x * d1.y;
            if det.abs() < 1e-9 {
                continue;
            }
            let dpdu = (e1 * d2.y - e2 * d1.y) / det;
            let dpdv = (e2 * d1.x - e1 * d2.x) / det;
            for c in &v {
                let (n, tan) = (Vec3::from(c.normal), Vec3::from_slice(&c.tangent[..3]));
                let bitangent = n.cross(tan) * c.tangent[3];
                total += 1;
                agree += usize::from(tan.dot(dpdu) > 0.0 && bitangent.dot(dpdv) > 0.0);
            }
        }
    }
    (agree, total)
}

#[test]
fn tangents_run_along_u_and_bitangents_along_v_generated_or_supplied() {
    // NormalTangentTest and DamagedHelmet have no TANGENT attribute: the loader generates
    // MikkTSpace tangents. NormalTangentTest's squares (upstream README) look like
    // hemispheres lit from one side only when the tangent runs along +u and the bitangent
    // cross(n, t)·w along +v of the top-down UVs, the frame the shader decodes normal maps
    // in (a flipped handedness mirrors the bump's green channel, as the README's
    // incorrect-flipped-y screenshot shows). WaterBottle and Avocado supply TANGENT, whose
    // w glTF defines against a bitangent pointing up the image: the loader turns it to
    // this frame. MikkTSpace averages over smooth groups and exporters round, so a corner at
    // a seam may lean either way: all but 1% must agree.
    for rel in [
        "NormalTangentTest/glTF/NormalTangentTest.gltf",
        "DamagedHelmet/glTF/DamagedHelmet.gltf",
        "WaterBottle/glTF/WaterBottle.gltf",
        "Avocado/glTF/Avocado.gltf",
    ] {
        let (agree, total) = tangent_agreement(&load(rel));
        assert!(total > 1000, "{rel}: {total} corners");
        assert!(agree as f64 > total as f64 * 0.99, "{rel}: {agree} of {total} corners agree with the UV directions");
    }
}

#[test]
fn water_bottle_as_obj_and_as_gltf_gives_the_same_gbuffer() {
    // The same bottle exported both ways (the OBJ's MTL carries the same base colour and
    // normal maps): on the same stage, albedo and normal G-buffer views agree within 1/255
    // on all but a sliver of pixels (the two files' tangents differ in rounding).
    let dir = assets(&["water-bottle-normalmap/WaterBottle.obj"]);
    let obj = load_obj(&dir.join("water-bottle-normalmap/WaterBottle.obj"), &LoadOptions::default()).unwrap();
    let gltf = load("WaterBottle/glTF/WaterBottle.gltf");
    let (a, b) = (stage_with_model(obj, false), stage_with_model(gltf, false));
    assert!((a.camera.position - b.camera.position).length() < 1e-3, "same framing");
    let gpu = Gpu::new();
    let (w, h) = (160, 160);
    for view in [DebugView::Albedo, DebugView::Normal] {
        let fa = gpu.render(&plain_settings(view), &a, w, h);
        let fb = gpu.render(&plain_settings(view), &b, w, h);
        let d = diff(&fa.image, &fb.image, |_, _| true);
        assert!(d.psnr > 35.0, "{view:?}: OBJ vs glTF PSNR {:.1} dB", d.psnr);
    }
    gpu.finish();
}

// ---------------------------------------------------------------------------------------
// Broken files

/// A copy of a staged model's folder in a fresh temporary folder.
fn copy_model(name: &str, variant: &str, case: &str) -> PathBuf {
    let src = gltf_dir().join(name).join(variant);
    let dst = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("gltf-corpus").join(case);
    let _ = std::fs::remove_dir_all(&dst);
    std::fs::create_dir_all(&dst).unwrap();
    for e in std::fs::read_dir(&src).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dst.join(e.file_name())).unwrap();
    }
    dst
}

fn edit_json(file: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(file).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(file, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
}

fn edit_bytes(file: &Path, edit: impl FnOnce(&mut Vec<u8>)) {
    let mut b = std::fs::read(file).unwrap();
    edit(&mut b);
    std::fs::write(file, b).unwrap();
}

type Mutation = Box<dyn Fn(&Path)>;

/// CRC-32 (ISO 3309, as PNG chunks use), bit by bit.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

/// (case, model, mutation of the copied folder, file to load, expected error text).
fn corpus() -> Vec<(&'static str, &'static str, Mutation, &'static str, &'static str)> {
    let json = |edit: fn(&mut serde_json::Value)| -> Mutation {
        Box::new(move |d: &Path| edit_json(&d.join("Box.gltf"), edit))
    };
    vec![
        (
            "truncated-json",
            "Box",
            Box::new(|d: &Path| edit_bytes(&d.join("Box.gltf"), |b| b.truncate(b.len() / 2))),
            "Box.gltf",
            "Box.gltf: not valid glTF JSON",
        ),
        (
            "short-buffer",
            "Box",
            Box::new(|d: &Path| edit_bytes(&d.join("Box0.bin"), |b| b.truncate(600))),
            "Box.gltf",
            "Box.gltf: buffers[0]: holds 600 bytes, but its byteLength is 648",
        ),
        (
            "missing-buffer",
            "Box",
            Box::new(|d: &Path| std::fs::remove_file(d.join("Box0.bin")).unwrap()),
            "Box.gltf",
            "Box.gltf: buffers[0].uri: cannot read",
        ),
        (
            "accessor-past-view",
            "Box",
            json(|v| v["accessors"][2]["byteOffset"] = 300.into()),
            "Box.gltf",
            "Box.gltf: accessors[2]: 24 elements of 12 bytes from byte 300 (stride 12) do not fit bufferViews[1] (576 bytes)",
        ),
        (
            "view-past-buffer",
            "Box",
            json(|v| v["bufferViews"][0]["byteLength"] = 720.into()),
            "Box.gltf",
            "Box.gltf: bufferViews[0]: bytes 576..1296 lie outside buffers[0] (648 bytes)",
        ),
        (
            "index-past-vertices",
            "Box",
            Box::new(|d: &Path| edit_bytes(&d.join("Box0.bin"), |b| b[576..578].copy_from_slice(&40u16.to_le_bytes()))),
            "Box.gltf",
            "Box.gltf: meshes[0].primitives[0].indices: index 40 (element 0) is past the 24 vertices of POSITION",
        ),
        (
            "nan-position",
            "Box",
            Box::new(|d: &Path| edit_bytes(&d.join("Box0.bin"), |b| b[296..300].copy_from_slice(&f32::NAN.to_le_bytes()))),
            "Box.gltf",
            "Box.gltf: meshes[0].primitives[0].attributes.POSITION: component 2 is NaN",
        ),
        (
            "cyclic-nodes",
            "Box",
            json(|v| v["nodes"][1]["children"] = serde_json::json!([0])),
            "Box.gltf",
            "Box.gltf: nodes[1].children[0]: nodes[0] is its own ancestor: the node graph has a cycle",
        ),
        (
            "required-extension",
            "Box",
            json(|v| {
                v["extensionsUsed"] = serde_json::json!(["KHR_draco_mesh_compression"]);
                v["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
            }),
            "Box.gltf",
            "Box.gltf: extensionsRequired[0] = \"KHR_draco_mesh_compression\": Unsupported extension",
        ),
        (
            "remote-uri",
            "Box",
            json(|v| v["buffers"][0]["uri"] = "https://example.org/Box0.bin".into()),
            "Box.gltf",
            "Box.gltf: buffers[0].uri: URI \"https://example.org/Box0.bin\" is remote",
        ),
        (
            "uri-leaves-folder",
            "Box",
            json(|v| v["buffers"][0]["uri"] = "../other/Box0.bin".into()),
            "Box.gltf",
            "Box.gltf: buffers[0].uri: URI \"../other/Box0.bin\" leaves the model's folder",
        ),
        (
            "position-wrong-type",
            "Box",
            json(|v| v["accessors"][2]["type"] = "VEC2".into()),
            "Box.gltf",
            "Box.gltf: meshes[0].primitives[0].attributes.POSITION: accessors[2] is Vec2 of F32",
        ),
        (
            "attribute-index-out-of-range",
            "Box",
            json(|v| v["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 9.into()),
            "Box.gltf",
            "Box.gltf: meshes[0].primitives[0].attributes.POSITION: Index out of bounds",
        ),
        (
            "no-triangles",
            "Box",
            json(|v| v["meshes"][0]["primitives"][0]["mode"] = 1.into()),
            "Box.gltf",
            "Box.gltf: scenes: no triangles",
        ),
        (
            "truncated-glb",
            "Box",
            Box::new(|d: &Path| {
                std::fs::copy(gltf_dir().join("Box/glTF-Binary/Box.glb"), d.join("Box.glb")).unwrap();
                edit_bytes(&d.join("Box.glb"), |b| b.truncate(b.len() - 100));
            }),
            "Box.glb",
            "Box.glb: not a valid GLB file",
        ),
        (
            "unreadable-image",
            "BoxTextured",
            Box::new(|d: &Path| std::fs::write(d.join("CesiumLogoFlat.png"), b"not a png at all").unwrap()),
            "BoxTextured.gltf",
            "BoxTextured.gltf: images[0]: cannot read the image header",
        ),
        (
            "huge-image-header",
            "BoxTextured",
            Box::new(|d: &Path| {
                // The PNG's IHDR made to claim 40000 x 40000 (CRC fixed): refused before
                // decoding.
                edit_bytes(&d.join("CesiumLogoFlat.png"), |b| {
                    b[16..20].copy_from_slice(&40000u32.to_be_bytes());
                    b[20..24].copy_from_slice(&40000u32.to_be_bytes());
                    let crc = crc32(&b[12..29]);
                    b[29..33].copy_from_slice(&crc.to_be_bytes());
                })
            }),
            "BoxTextured.gltf",
            "BoxTextured.gltf: images[0]: 40000x40000 exceeds the largest image the device takes (16384)",
        ),
    ]
}

#[test]
fn broken_files_fail_naming_the_file_and_the_object() {
    for (case, model, mutate, file, want) in corpus() {
        let dir = copy_model(model, "glTF", case);
        mutate(&dir);
        let path = dir.join(file);
        let got = match load_gltf(&path, &LoadOptions { strict: true }) {
            Ok(_) => panic!("{case}: loaded"),
            Err(e) => e.to_string(),
        };
        let want = format!("{}/{want}", dir.display());
        assert!(got.starts_with(&want), "{case}:\n got: {got}\nwant: {want}...");
    }
}

#[test]
fn an_unreadable_image_is_a_warning_unless_strict_and_the_command_line_says_error() {
    let dir = copy_model("BoxTextured", "glTF", "cli-unreadable-image");
    std::fs::write(dir.join("CesiumLogoFlat.png"), b"not a png at all").unwrap();
    let path = dir.join("BoxTextured.gltf");
    let m = load_gltf(&path, &LoadOptions::default()).expect("loads without the texture");
    assert!(m.textures.is_empty());
    assert!(m.warnings.iter().any(|w| w.starts_with("images[0]: cannot read the image header")), "{:?}", m.warnings);
    let o = common::vkdefer_command()
        .args(["render", "--strict", "--width", "32", "--height", "32", "--model"])
        .arg(&path)
        .arg("--out")
        .arg(dir.join("out.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "exit status {}", o.status);
    let line = format!("error: {}: images[0]: cannot read the image header", path.display());
    assert!(stderr.lines().any(|l| l.starts_with(&line)), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
