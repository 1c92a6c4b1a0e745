//! Every shared model renders validation-clean on the default stage, and the deferred image
//! of each (textures, normal maps and all) matches the forward reference renderer: the
//! oracle stands in for stored golden images, which the code under test would have made.
//! A TOML scene file with several models renders too.

mod common;
use common::{assets, diff, save_diff, Gpu};
use glam::Vec3;
use std::path::PathBuf;
use vkdefer::render::{Preset, RendererKind, Settings};
use vkdefer::scene::builtin::stage_with_model;
use vkdefer::scene::{load_obj, load_scene_file, Camera, LoadOptions, Scene};

const MODELS: &[(&str, bool)] = &[
    ("stanford-bunny/stanford-bunny.obj", false),
    ("utah-teapot/teapot.obj", false),
    ("spot/spot_textured.obj", false),
    ("viking-room/viking_room.obj", true),
    ("water-bottle-normalmap/WaterBottle.obj", false),
    ("stanford-dragon-100k/dragon.obj", false),
];

#[test]
fn every_model_renders_and_matches_the_forward_reference() {
    let dir = assets(&MODELS.iter().map(|m| m.0).collect::<Vec<_>>());
    let gpu = Gpu::new();
    let (w, h) = (192, 108);
    for &(rel, z_up) in MODELS {
        let model = load_obj(&dir.join(rel), &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let textured = !model.textures.is_empty();
        let scene = stage_with_model(model, z_up);
        // The report preset keeps full RGB specular and 32-bit normals, like the forward pass.
        let deferred = gpu.render(&Settings { gbuffer: Preset::Report, ..Default::default() }, &scene, w, h);
        let forward = gpu.render(&Settings { renderer: RendererKind::Forward, ..Default::default() }, &scene, w, h);
        // The model covers part of the frame: against the same stage, camera and settings
        // without it (object 0 is the ground), over 2% of the pixels change.
        let mut without = scene.clone();
        without.objects.truncate(1);
        assert!(scene.objects.len() > 1, "{rel}: no objects added");
        let bare = gpu.render(&Settings { gbuffer: Preset::Report, ..Default::default() }, &without, w, h);
        let covered = diff(&deferred.image, &bare.image, |_, _| true).differing;
        assert!(covered > (w * h / 50) as usize, "{rel} is not visible: {covered} pixels change");
        let d = diff(&deferred.image, &forward.image, |_, _| true);
        let label = rel.split('/').next().unwrap();
        // Tolerance: PSNR >= 45 dB and at most 4/255 anywhere (HDR accumulation in half floats
        // between the light passes; the forward pass sums in 32-bit floats).
        if d.psnr < 45.0 || d.max > 4 {
            let out = save_diff(label, &deferred.image, &forward.image);
            panic!(
                "{rel} (textured: {textured}): deferred vs forward PSNR {:.1} dB, max {} (images in {})",
                d.psnr,
                d.max,
                out.display()
            );
        }
    }
    gpu.finish();
}

#[test]
fn scene_file_with_models_and_lights_renders() {
    let dir = assets(&["spot/spot_textured.obj", "viking-room/viking_room.obj"]);
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("scene-file");
    std::fs::create_dir_all(&tmp).unwrap();
    let scene_path = tmp.join("two-models.toml");
    let text = format!(
        r#"
[camera]
position = [0, 2.0, 4.5]
target = [0, 0.8, 0]
fov = 55

[[model]]
path = "{spot}"
translation = [-1.2, 0.7, 0]
rotation = [0, 150, 0]
scale = 1.0

[[model]]
path = "{room}"
translation = [1.4, 0, -0.5]
scale = 1.2
up = "z"

[[light]]
type = "directional"
direction = [-0.3, -1, -0.4]
color = [1, 0.95, 0.9]
intensity = 0.8

[[light]]
type = "point"
position = [0, 1.5, 1.5]
color = [1, 0.5, 0.2]
intensity = 3
attenuation = [1, 0.35, 0.44]
radius = 5

[[light]]
type = "spot"
position = [2, 3, 2]
direction = [-0.5, -1, -0.5]
color = [0.4, 0.6, 1]
intensity = 5
inner = 15
outer = 25
radius = 8

[settings]
gbuffer = "wide"
background = [0.1, 0.1, 0.15]
"#,
        spot = dir.join("spot/spot_textured.obj").display(),
        room = dir.join("viking-room/viking_room.obj").display()
    );
    std::fs::write(&scene_path, text).unwrap();
    let (scene, settings) = load_scene_file(&scene_path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(settings.gbuffer, Some(Preset::Wide));
    assert_eq!(scene.lights.len(), 3);
    let mut s = Settings::default();
    settings.apply(&mut s);
    let gpu = Gpu::new();
    let frame = gpu.render(&s, &scene, 160, 90);
    let distinct: std::collections::HashSet<[u8; 4]> = frame.image.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 300, "only {} colours", distinct.len());
    let bg = frame.image.get_pixel(0, 0).0;
    let covered = frame.image.pixels().filter(|p| p.0 != bg).count();
    assert!(covered > 160 * 90 / 40, "the models cover {covered} pixels");
    gpu.finish();

    // The same file through the command line.
    let out = tmp.join("two-models.png");
    let o = common::vkdefer_command()
        .args(["render", "--width", "160", "--height", "90", "--scene"])
        .arg(&scene_path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    common::assert_clean_run(&o, "render --scene");
    assert!(String::from_utf8_lossy(&o.stdout).contains("wide"), "the scene file's G-buffer preset is used");
}

#[test]
fn bad_scene_file_is_a_clear_error() {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("scene-file");
    std::fs::create_dir_all(&tmp).unwrap();
    let p = tmp.join("bad.toml");
    std::fs::write(&p, "[[light]]\ntype = \"laser\"\ncolor = [1, 1, 1]\n").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vkdefer"))
        .args(["render", "--scene"])
        .arg(&p)
        .arg("--out")
        .arg(tmp.join("bad.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("bad.toml:2:") && stderr.contains("laser"), "{stderr}");
    assert!(!stderr.contains("panicked"));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vkdefer"))
        .args(["render", "--model", "/nonexistent/model.obj", "--out"])
        .arg(tmp.join("bad.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("/nonexistent/model.obj"), "{stderr}");
}

fn obj_files(dir: &std::path::Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            obj_files(&p, out);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("obj")) {
            out.push(p);
        }
    }
}

#[test]
fn every_loadable_corpus_model_renders() {
    let dir = assets(&["obj-test-corpora"]);
    let mut files = Vec::new();
    obj_files(&dir.join("obj-test-corpora"), &mut files);
    files.sort();
    let gpu = Gpu::new();
    let mut rendered = 0;
    // The stage's procedural textures come first; 1x1 stand-ins keep 70 renderers quick.
    let stage_textures = vkdefer::scene::builtin::default_scene().textures.len();
    let tiny = vkdefer::scene::TextureData { name: "tiny".into(), width: 1, height: 1, rgba: vec![200; 4], srgb: true };
    let mut invisible = Vec::new();
    for f in &files {
        // Errors (with the file named) are the loader tests' business; here: what loads renders.
        let Ok(model) = load_obj(f, &LoadOptions::default()) else { continue };
        let mut scene = stage_with_model(model, false);
        scene.textures[..stage_textures].fill(tiny.clone());
        // The model alone (flat models lie in the ground's plane) against the same scene
        // without it, from the stage's camera and, for flat or single-triangle models seen
        // edge-on or from behind there, from each axis.
        scene.objects.remove(0);
        let bare = Scene { objects: vec![], ..scene.clone() };
        let (target, distance) = (scene.camera.target, (scene.camera.position - scene.camera.target).length());
        let views = [
            None,
            Some(Vec3::X),
            Some(Vec3::NEG_X),
            Some(Vec3::Z),
            Some(Vec3::NEG_Z),
            Some(Vec3::Y),
            Some(Vec3::NEG_Y),
        ];
        let mut changed = 0;
        // One renderer per scene, its camera moved between views (the frame scene is what
        // changes between frames; a fresh renderer per view would only rebuild the same
        // pipelines).
        let mut renderers = [&scene, &bare].map(|s| {
            vkdefer::render::Renderer::new(&gpu.device, &Settings::default(), s)
                .unwrap_or_else(|e| panic!("{}: {e}", f.display()))
        });
        for view in views {
            let camera = match view {
                None => scene.camera,
                Some(d) => Camera {
                    position: target + d * distance,
                    up: if d.y == 0.0 { Vec3::Y } else { Vec3::Z },
                    ..scene.camera
                },
            };
            let frames = renderers.each_mut().map(|r| {
                r.scene_mut().camera = camera;
                r.render(48, 36).unwrap_or_else(|e| panic!("{}: {e}", f.display())).image
            });
            let msgs = gpu.log.take();
            assert!(msgs.is_empty(), "{}: {} validation messages, first: {}", f.display(), msgs.len(), msgs[0]);
            changed = changed.max(diff(&frames[0], &frames[1], |_, _| true).differing);
            if changed >= 20 {
                break;
            }
        }
        if changed == 0 {
            invisible.push(format!("{} ({changed} pixels)", f.display()));
        }
        rendered += 1;
    }
    println!("rendered {rendered} of {} corpus OBJ files", files.len());
    // 70 of the corpora's .obj files load (see tests/assets.rs); each must show on the stage.
    assert!(rendered >= 70, "only {rendered} corpus models rendered");
    assert!(invisible.is_empty(), "models that leave the frame unchanged: {invisible:#?}");
    gpu.finish();
}
