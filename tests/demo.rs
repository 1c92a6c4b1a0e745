//! The windowed demo under Xvfb with validation on: scripted resizes (down to 1x1 and back),
//! a minimize/restore, every debug view, a swapchain screenshot that matches a headless render,
//! and G-buffer views that match the CPU-decoded `render --dump-gbuffer` output.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// An Xvfb server started for the test (or the session's own display when one is set).
/// Tests of this file run one at a time (`SERIAL`), so two never race for a display number.
struct Display {
    name: String,
    server: Option<Child>,
    _serial: std::sync::MutexGuard<'static, ()>,
}

static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Display {
    fn open() -> Display {
        let serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        if let Ok(d) = std::env::var("DISPLAY") {
            if !d.is_empty() {
                return Display { name: d, server: None, _serial: serial };
            }
        }
        for n in 70..99 {
            if display_in_use(n) {
                continue;
            }
            let mut server = Command::new("Xvfb")
                .args([format!(":{n}").as_str(), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("Xvfb (installed by tools/setup)");
            for _ in 0..100 {
                // A server that exited at once lost the display number to another one.
                if server.try_wait().ok().flatten().is_some() {
                    break;
                }
                if Path::new(&format!("/tmp/.X11-unix/X{n}")).exists() {
                    return Display { name: format!(":{n}"), server: Some(server), _serial: serial };
                }
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
            stop(&mut server);
        }
        panic!("could not start Xvfb");
    }
}

/// A display number is in use while its lock file names a live process.
fn display_in_use(n: u32) -> bool {
    let Ok(text) = std::fs::read_to_string(format!("/tmp/.X{n}-lock")) else { return false };
    text.trim().parse::<u32>().is_ok_and(|pid| Path::new(&format!("/proc/{pid}")).exists())
}

/// SIGTERM, so that Xvfb removes its lock file and socket; SIGKILL only as a last resort.
fn stop(server: &mut Child) {
    let _ = Command::new("kill").arg(server.id().to_string()).status();
    for _ in 0..40 {
        if server.try_wait().ok().flatten().is_some() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let _ = server.kill();
    let _ = server.wait();
}

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(s) = &mut self.server {
            stop(s);
        }
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("demo").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn vkdefer(args: &[&str], display: Option<&str>) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vkdefer"));
    c.args(args).env("VKDEFER_VALIDATION", "1").env_remove("WAYLAND_DISPLAY");
    match display {
        Some(d) => c.env("DISPLAY", d),
        None => c.env_remove("DISPLAY"),
    };
    c.output().expect("run vkdefer")
}

fn load(p: &Path) -> image::RgbaImage {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgba8()
}

/// (largest channel difference, fraction of pixels differing by more than `tol`)
fn compare(a: &image::RgbaImage, b: &image::RgbaImage, tol: u8) -> (u8, f64) {
    assert_eq!(a.dimensions(), b.dimensions(), "image sizes differ");
    let mut max = 0;
    let mut over = 0usize;
    for (pa, pb) in a.pixels().zip(b.pixels()) {
        let d = (0..3).map(|c| pa[c].abs_diff(pb[c])).max().unwrap();
        max = max.max(d);
        over += (d > tol) as usize;
    }
    (max, over as f64 / (a.width() * a.height()) as f64)
}

#[test]
fn demo_survives_resizes_and_matches_headless_renders() {
    let display = Display::open();
    let dir = tmp("run");
    let shot = dir.join("shot.png");
    let views = dir.join("views");
    std::fs::create_dir_all(&views).unwrap();
    let out = vkdefer(
        &[
            "demo",
            "--width",
            "320",
            "--height",
            "200",
            // At full size: the frames are compared with headless renders.
            "--target-fps",
            "off",
            "--frames",
            "40",
            "--resize-script",
            "--paused",
            "--lights",
            "16",
            "--screenshot",
            shot.to_str().unwrap(),
            "--view-screenshots",
            views.to_str().unwrap(),
        ],
        Some(&display.name),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "demo failed: {stderr}");
    assert!(!stderr.contains("validation"), "validation messages: {stderr}");

    // The presented image equals a headless render of the same scene and camera.
    let presented = load(&shot);
    let (w, h) = presented.dimensions();
    assert_eq!((w, h), (640, 400), "the last scripted size");
    let headless = dir.join("headless.png");
    let dump = dir.join("dump");
    let r = vkdefer(
        &[
            "render",
            "--width",
            &w.to_string(),
            "--height",
            &h.to_string(),
            "--lights",
            "16",
            "--out",
            headless.to_str().unwrap(),
            "--dump-gbuffer",
            dump.to_str().unwrap(),
        ],
        None,
    );
    assert!(r.status.success(), "render failed: {}", String::from_utf8_lossy(&r.stderr));
    // Tolerance: at most 0.2% of pixels may differ by more than 1/255. The demo's fly camera
    // rebuilds the view from yaw/pitch, so float rounding can move an edge by a pixel.
    let (max, frac) = compare(&presented, &load(&headless), 1);
    assert!(frac < 0.002, "screenshot vs headless: max diff {max}, {:.3}% pixels > 1/255", frac * 100.0);

    // Each G-buffer debug view (decoded on the GPU) equals the CPU-decoded dump.
    for v in ["albedo", "normal", "material", "depth", "position"] {
        let (max, frac) = compare(&load(&views.join(format!("{v}.png"))), &load(&dump.join(format!("{v}.png"))), 2);
        assert!(frac < 0.002 && max <= 8, "view {v}: max diff {max}, {:.3}% pixels > 2/255", frac * 100.0);
    }
    // The other views show something else than the final image.
    let fin = load(&views.join("final.png"));
    assert!(compare(&fin, &presented, 1).0 <= 2, "the final view is the presented image");
    for v in ["accumulation", "light-volumes", "light-heat", "ao", "bloom", "shadow-cascades", "shadow-atlas"] {
        let img = load(&views.join(format!("{v}.png")));
        assert!(compare(&img, &fin, 8).1 > 0.01, "view {v} looks like the final image");
    }
    // The raw AO and bloom views equal their headless renders (the built-in scene has both on).
    for v in ["ao", "bloom"] {
        let path = dir.join(format!("headless-{v}.png"));
        let args = ["render", "--width", &w.to_string(), "--height", &h.to_string(), "--lights", "16", "--view", v];
        let r = vkdefer(&[&args[..], &["--out", path.to_str().unwrap()]].concat(), None);
        assert!(r.status.success(), "render --view {v}: {}", String::from_utf8_lossy(&r.stderr));
        let (max, frac) = compare(&load(&views.join(format!("{v}.png"))), &load(&path), 1);
        assert!(frac < 0.002, "view {v} vs headless: max diff {max}, {:.3}% pixels > 1/255", frac * 100.0);
    }
}

#[test]
fn demo_without_display_says_so() {
    let out = vkdefer(&["demo", "--frames", "1"], None);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error: no display") && stderr.contains("vkdefer render"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// Runs the demo at 320x200 for `frames` frames with the resize script, lights paused, and
/// `extra` flags; fails unless it succeeds without validation messages and its last frame
/// (at the script's last size, 640x400) equals a headless `render` with `same` flags, the
/// settings the demo should have reached. Returns the demo's stderr and the screenshot.
fn scripted_demo(name: &str, frames: u32, extra: &[&str], same: &[&str]) -> (String, image::RgbaImage) {
    let display = Display::open();
    let dir = tmp(name);
    let shot = dir.join("shot.png");
    let frames = frames.to_string();
    let base = [
        "demo",
        "--width",
        "320",
        "--height",
        "200",
        "--target-fps",
        "off",
        "--frames",
        &frames,
        "--resize-script",
        "--paused",
        "--screenshot",
    ];
    let out = vkdefer(&[&base[..], &[shot.to_str().unwrap()], extra].concat(), Some(&display.name));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success() && !stderr.contains("validation"), "demo failed: {stderr}");
    let img = load(&shot);
    assert_eq!(img.dimensions(), (640, 400), "the last scripted size");
    // As in the first test: at most 0.2% of pixels may differ by more than 1/255.
    let (max, frac) = compare(&img, &headless_640x400(same), 1);
    assert!(frac < 0.002, "{name}: screenshot vs render {same:?}: max diff {max}, {:.3}% pixels > 1/255", frac * 100.0);
    (stderr, img)
}

/// The headless render of the default scene at 640x400 with `flags`, rendered once per test
/// binary for each set of flags (the scripted demos and [`settings_apart`] ask for the same
/// settings several times; a render is deterministic, so a second one would only cost time).
fn headless_640x400(flags: &[&str]) -> image::RgbaImage {
    static RENDERS: std::sync::Mutex<Vec<(String, image::RgbaImage)>> = std::sync::Mutex::new(Vec::new());
    let key = flags.join(" ");
    let done = |renders: &[(String, image::RgbaImage)]| renders.iter().find(|(k, _)| *k == key).map(|r| r.1.clone());
    if let Some(img) = done(&RENDERS.lock().unwrap_or_else(|e| e.into_inner())) {
        return img;
    }
    // Not locked while rendering (two tests asking for the same flags at once both render).
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = tmp(&format!("headless-{n}")).join("frame.png");
    let args = ["render", "--width", "640", "--height", "400", "--out", path.to_str().unwrap()];
    let r = vkdefer(&[&args[..], flags].concat(), None);
    assert!(r.status.success(), "render {flags:?}: {}", String::from_utf8_lossy(&r.stderr));
    let img = load(&path);
    RENDERS.lock().unwrap_or_else(|e| e.into_inner()).push((key, img.clone()));
    img
}

/// Fraction of pixels where two headless renders of the default scene at 640x400 differ by
/// more than 1/255: how far apart the settings `a` and `b` are.
fn settings_apart(a: &[&str], b: &[&str]) -> f64 {
    compare(&headless_640x400(a), &headless_640x400(b), 1).1
}

/// Key V switches the light-volume method live (clustered, the default, then stencil, then
/// backface), each method's pipelines built on first use without rebuilding the renderer.
/// The heat map (key 9) shows which method draws: the last frame is the headless heat map
/// of backface, which is far from the default's.
#[test]
fn demo_switches_the_light_volume_method_with_key_v() {
    let heat = ["--light-volumes", "backface", "--view", "light-heat"];
    let (stderr, _) = scripted_demo("volumes", 40, &["--key-script", "VV9"], &heat);
    for line in ["demo: light volumes Stencil", "demo: light volumes Backface"] {
        assert!(stderr.contains(line), "no {line:?} in: {stderr}");
    }
    let apart = settings_apart(&heat, &["--view", "light-heat"]);
    assert!(apart > 0.05, "backface's heat map is close to clustered's: {:.3}% apart", apart * 100.0);
}

#[test]
fn demo_with_fxaa_post_pass_survives_resizes() {
    scripted_demo("fxaa", 40, &["--aa", "fxaa"], &["--aa", "fxaa"]);
    // The comparison tells FXAA on from off.
    let apart = settings_apart(&["--aa", "fxaa"], &[]);
    assert!(apart > 0.01, "FXAA changes only {:.3}% of the pixels", apart * 100.0);
}

#[test]
fn demo_toggles_every_effect_live() {
    // Keys one every 4 frames: SSAO off, bloom off, bulbs off, auto exposure on, tonemap,
    // FXAA on, the AO view (switches SSAO back on), the bloom view (bloom back on), exposure
    // up, next G-buffer preset, the final view, auto exposure off, exposure down (back to 1),
    // shadows off; with resizes in between. Every rebuild is validation-clean, and the last
    // frame is the headless render of the settings the keys reached.
    let reached =
        ["--bulbs", "off", "--tonemap", "reinhard", "--aa", "fxaa", "--gbuffer", "standard", "--shadows", "off"];
    let (stderr, _) = scripted_demo("keys", 64, &["--key-script", "OBLXTF0-]G1X[H"], &reached);
    for line in [
        "demo: SSAO off",
        "demo: bloom off",
        "demo: light bulbs off",
        "demo: auto exposure on",
        "demo: tonemap Reinhard",
        "demo: anti-aliasing Fxaa",
        "demo: view Ao (its effect switched on)",
        "demo: view Bloom (its effect switched on)",
        "demo: G-buffer preset standard",
        "demo: auto exposure off",
        "demo: shadows off",
    ] {
        assert!(stderr.contains(line), "no {line:?} in: {stderr}");
    }
    // Each key the comparison relies on changes the image: undoing any one of them is far
    // from the reached settings.
    let undos = [["--bulbs", "on"], ["--tonemap", "aces"], ["--aa", "none"], ["--shadows", "on"]];
    for undo in undos {
        let mut other = reached.to_vec();
        let k = other.iter().position(|f| *f == undo[0]).unwrap();
        other[k + 1] = undo[1];
        let apart = settings_apart(&reached, &other);
        assert!(apart > 0.01, "{undo:?} changes only {:.3}% of the pixels", apart * 100.0);
    }
}

#[test]
fn overlay_survives_resizes_preset_changes_and_hiding() {
    // G-buffer preset, F1 (hide), FXAA, F1 (show), preset again; with the scripted resizes
    // (down to 1x1). Validation-clean throughout, and the screenshot taken before the overlay
    // pass is the headless frame of the settings reached.
    let keys = ["--overlay", "on", "--screenshot-overlay", "off", "--key-script", "G!F!G"];
    let (stderr, _) = scripted_demo("overlay", 48, &keys, &["--gbuffer", "wide", "--aa", "fxaa"]);
    for line in [
        "demo: G-buffer preset standard",
        "demo: G-buffer preset wide",
        "demo: overlay hidden",
        "demo: overlay shown",
        "demo: overlay panel",
    ] {
        assert!(stderr.contains(line), "no {line:?} in: {stderr}");
    }
}

/// Runs the demo at 640x720, paused, for `frames` frames with `extra` flags and a
/// screenshot; returns (stderr, screenshot, stdout).
fn overlay_demo(dir: &Path, name: &str, frames: u32, extra: &[&str]) -> (String, image::RgbaImage, String) {
    let display = Display::open();
    let shot = dir.join(format!("{name}.png"));
    let frames = frames.to_string();
    let base = [
        "demo",
        "--width",
        "640",
        "--height",
        "720",
        "--target-fps",
        "off",
        "--frames",
        &frames,
        "--paused",
        "--lights",
        "16",
    ];
    let out = vkdefer(&[&base[..], &["--screenshot", shot.to_str().unwrap()], extra].concat(), Some(&display.name));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success() && !stderr.contains("validation"), "demo failed: {stderr}");
    (stderr, load(&shot), String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn overlay_screenshot_differs_only_inside_the_panel() {
    let dir = tmp("overlay-shots");
    let (_, without, _) = overlay_demo(&dir, "without", 10, &["--screenshot-overlay", "off"]);
    let (stderr, with, _) = overlay_demo(&dir, "with", 10, &["--screenshot-overlay", "on"]);
    let line = stderr.lines().rev().find(|l| l.starts_with("demo: overlay panel ")).expect("panel rectangle");
    let r: Vec<u32> = line["demo: overlay panel ".len()..].split(' ').map(|v| v.parse().unwrap()).collect();
    let inside = |x: u32, y: u32| x >= r[0] && x < r[2] && y >= r[1] && y < r[3];
    assert!(r[2] > r[0] + 100 && r[3] > r[1] + 100 && r[2] <= 640 && r[3] <= 720, "panel {r:?}");
    let (mut outside_diff, mut inside_diff, mut inside_n) = (0usize, 0usize, 0usize);
    for (x, y, p) in with.enumerate_pixels() {
        let q = without.get_pixel(x, y);
        let d = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap();
        if inside(x, y) {
            inside_n += 1;
            inside_diff += (d > 8) as usize;
        } else {
            outside_diff += (d > 1) as usize;
        }
    }
    assert_eq!(outside_diff, 0, "{outside_diff} pixels outside the panel {r:?} differ");
    assert!(inside_diff * 2 > inside_n, "only {inside_diff} of {inside_n} pixels inside the panel differ");
}

#[test]
fn overlay_click_toggles_the_setting_it_names() {
    let dir = tmp("overlay-click");
    // Clicks through egui's input events: the closed Settings section open, then the SSAO,
    // shadows and FXAA checkboxes and the MSAA 4x button (absent until Settings is open: the
    // script fails if the click on its header did not open it).
    let script = "Settings@2,SSAO@7,shadows@11,FXAA@15,MSAA 4x@19";
    let (stderr, _, _) = overlay_demo(&dir, "click", 24, &["--click-script", script]);
    for line in [
        "demo: click Settings",
        "demo: click SSAO",
        "demo: SSAO off",
        "demo: click shadows",
        "demo: shadows off",
        "demo: click FXAA",
        "demo: anti-aliasing Fxaa",
        "demo: click MSAA 4x",
        "demo: MSAA 4x",
    ] {
        assert!(stderr.contains(line), "no {line:?} in: {stderr}");
    }
    assert!(
        stderr.contains(
            "final settings: preset compact ssao false bloom true aa fxaa bulbs true lights 22 shadows false msaa 4"
        ),
        "{stderr}"
    );
}

#[test]
fn overlay_copies_the_camera_as_a_scene_file_block() {
    let dir = tmp("overlay-camera");
    let (stderr, _, stdout) = overlay_demo(&dir, "camera", 12, &["--click-script", "Camera@2,copy camera@7"]);
    assert!(stderr.contains("demo: camera printed to stdout"), "{stderr}");
    // The printed block is the built-in scene's camera, near plane included, in the scene
    // file's own format.
    let block = &stdout[stdout.find("[camera]").unwrap_or_else(|| panic!("no [camera] in: {stdout}"))..];
    let v: toml::Value = toml::from_str(block).unwrap_or_else(|e| panic!("{e}: {block}"));
    let c = &v["camera"];
    let floats = |k: &str| -> Vec<f64> {
        c[k].as_array().unwrap_or_else(|| panic!("no {k}")).iter().map(|x| x.as_float().unwrap()).collect()
    };
    let (p, t) = (floats("position"), floats("target"));
    assert_eq!(p, [0.0, 3.0, 8.0], "{block}");
    // The fly camera keeps its target one unit ahead, along the built-in view direction
    // from (0, 3, 8) to (0, 0.5, 0).
    let d: Vec<f64> = (0..3).map(|i| t[i] - p[i]).collect();
    let want = [0.0, -2.5, -8.0];
    let (dl, wl) = (d.iter().map(|x| x * x).sum::<f64>().sqrt(), (2.5f64 * 2.5 + 64.0).sqrt());
    assert!((0..3).all(|i| (d[i] / dl - want[i] / wl).abs() < 2e-3), "{block}");
    assert_eq!((c["fov"].as_float(), c["near"].as_float()), (Some(60.0), Some(0.05)), "{block}");
}

#[test]
fn demo_switches_msaa_live_with_key_m() {
    // M steps to the next sample count the device allows (lavapipe: 1 -> 4), through the
    // scripted resizes; the last frame is the headless render at that count, which differs
    // from the single-sampled frame (its edges are anti-aliased).
    let out = tmp("msaa-probe").join("probe.png");
    let probe =
        vkdefer(&["render", "--msaa", "2", "--width", "8", "--height", "8", "--out", out.to_str().unwrap()], None);
    let n = if probe.status.success() { "2" } else { "4" };
    let (stderr, _) = scripted_demo("msaa", 40, &["--key-script", "M"], &["--msaa", n]);
    assert!(stderr.contains(&format!("demo: MSAA {n}x")), "no MSAA switch in: {stderr}");
    let apart = settings_apart(&["--msaa", n], &[]);
    assert!(apart > 0.005, "MSAA changes only {:.3}% of the pixels", apart * 100.0);
}

/// A model file dropped on the window replaces the scene: the demo loads it on the default
/// stage with the settings it runs with (the built-in scene's: SSAO, bloom, bulbs, shadows,
/// exposure 1, where `render --model` would meter the environment-lit model) and the staged
/// environment, and its last frame is the headless render of that model with those settings. A file that
/// cannot be loaded is reported and the scene kept.
#[test]
fn demo_loads_a_dropped_model() {
    let duck = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/assets/gltf/Duck/glTF/Duck.gltf");
    assert!(Path::new(duck).exists(), "the shared glTF assets (../shared/assets/gltf)");
    let drop = format!("{duck}@8");
    let same = [
        "--model",
        duck,
        "--ssao",
        "on",
        "--bloom",
        "on",
        "--bloom-intensity",
        "0.4",
        "--bulbs",
        "on",
        "--shadows",
        "on",
        "--exposure",
        "1",
    ];
    let (stderr, _) = scripted_demo("drop", 40, &["--drop-script", &drop], &same);
    assert!(stderr.contains(&format!("demo: loaded {duck}")), "{stderr}");
    let (stderr, _) = scripted_demo("drop-bad", 40, &["--drop-script", "/nonexistent/model.gltf@8"], &[]);
    assert!(stderr.contains("demo: cannot load the dropped file: /nonexistent/model.gltf:"), "{stderr}");
}

/// `--target-fps`: by default on a CPU device (lavapipe) the demo holds 12 fps by the render
/// scale, starting at 0.35; a target no frame can meet drives the scale to its lower
/// limit (0.25) and one every frame meets to full size, each by the exit line; `off` keeps
/// the scale at 1 and names no target.
#[test]
fn dynamic_resolution_is_the_cpu_default_and_follows_its_target() {
    let display = Display::open();
    let run = |extra: &[&str]| {
        let base = ["demo", "--width", "320", "--height", "200", "--frames", "40", "--paused"];
        let out = vkdefer(&[&base[..], extra].concat(), Some(&display.name));
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success() && !stderr.contains("validation"), "demo {extra:?} failed: {stderr}");
        stderr
    };
    let default = run(&[]);
    assert!(
        default.contains("demo: dynamic resolution towards 12 fps (--target-fps), from render scale 0.35"),
        "{default}"
    );
    assert!(default.contains("(target 83.3 ms, last measured frame "), "{default}");
    // 1000 fps: no lavapipe frame takes 1 ms; 0.5 fps: every one is faster than 2 s.
    let fast = run(&["--target-fps", "1000"]);
    assert!(fast.contains("demo: render scale 0.25 (target 1.0 ms"), "{fast}");
    let slow = run(&["--target-fps", "0.5"]);
    assert!(slow.contains("demo: render scale 1.00 (target 2000.0 ms"), "{slow}");
    let off = run(&["--target-fps", "off"]);
    assert!(!off.contains("dynamic resolution") && off.contains("demo: render scale 1.00\n"), "{off}");
}
