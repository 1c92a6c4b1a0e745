//! The `vkdefer` binary: a PNG of the requested size that is not uniform, and bad input
//! that gives one clear error line and a non-zero exit, never a panic.

mod common;
use common::oracle;
use glam::Vec3;
use std::process::Output;
use vkdefer::scene::{builtin, Light, LightKind};

/// Runs the binary with validation on; see `common::vkdefer_command`.
fn vkdefer(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = common::vkdefer_command();
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run vkdefer")
}

fn assert_clean_success(o: &Output, what: &str) {
    common::assert_clean_run(o, what);
}

fn tmp(name: &str) -> String {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name).to_string_lossy().into_owned()
}

/// Fails unless the command failed with an `error:` line containing `needle` and no panic.
fn assert_clean_failure(out: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure, got success; stderr: {stderr}");
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(!stderr.contains("panicked") && !stderr.contains("stack backtrace"), "panic: {stderr}");
    let line =
        stderr.lines().find(|l| l.starts_with("error: ")).unwrap_or_else(|| panic!("no error line in: {stderr}"));
    assert!(line.contains(needle), "error line {line:?} does not mention {needle:?}");
}

#[test]
fn render_writes_png_of_requested_size() {
    let out = tmp("render.png");
    let o = vkdefer(&["render", "--width", "200", "--height", "120", "--out", &out, "--lights", "16"], &[]);
    assert_clean_success(&o, "render");
    let img = image::open(&out).expect("PNG written").to_rgba8();
    assert_eq!(img.dimensions(), (200, 120));
    let first = *img.get_pixel(0, 0);
    let distinct: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    assert!(img.pixels().any(|p| *p != first), "uniform image");
    assert!(distinct.len() > 500, "only {} distinct colours: not a lit scene", distinct.len());
    // The scene is lit: the brightest pixel is well above the background.
    let max_luma = img.pixels().map(|p| p[0] as u32 + p[1] as u32 + p[2] as u32).max().unwrap();
    assert!(max_luma > 300, "brightest pixel {max_luma}/765");
}

#[test]
fn render_writes_stats_json() {
    let (png, json) = (tmp("stats.png"), tmp("stats.json"));
    // Per-light counts come from the stencil method's per-light queries.
    let args = ["render", "--width", "96", "--height", "64", "--out", &png, "--lights", "8", "--stats", &json];
    let o = vkdefer(&[&args[..], &["--light-volumes", "stencil"]].concat(), &[]);
    assert_clean_success(&o, "render --stats");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let passes: Vec<&str> = v["gpu_ms"].as_array().unwrap().iter().map(|p| p[0].as_str().unwrap()).collect();
    // The default scene has a translucent sphere (the FORWARD subpass blends it after
    // lighting) and turns SSAO and bloom on (their passes split the frame; the bloom chain
    // is timed as one group and a tonemap pass replaces the resolve subpass); its shadows
    // render first.
    assert_eq!(passes, ["shadow", "geometry", "ssao", "lighting", "forward", "bloom", "tonemap"]);
    check_pass_times(&v);
    let frags = v["fragment_invocations"].as_array().unwrap();
    assert!(frags.iter().any(|f| f[0] == "geometry" && f[1].as_u64().unwrap() > 0));
    assert!(v["shaded_fragments"].as_u64().unwrap() > 0);
    // The bulbs and the translucent sphere pass the depth test in the FORWARD subpass.
    assert!(v["forward_samples"].as_u64().unwrap() > 0);
    // The default scene's 3 point and 2 spot lights all light the visible stage; of the 8
    // random ones, those reaching the visible ground shade too.
    let mut lights = builtin::default_scene().lights;
    lights.extend(builtin::random_lights(8, 1));
    let (must, _) = check_per_light(&v, &lights, 96, 64);
    assert!(must >= 5, "only {must} lights on screen");
    let points = lights.iter().filter(|l| matches!(l.kind, LightKind::Point { .. })).count();
    let per_light = v["shaded_per_light"].as_array().unwrap();
    for i in [0, 1, 2, points, points + 1] {
        assert!(per_light[i].as_u64().unwrap() > 0, "default light {i} (GPU order) shaded nothing: {per_light:?}");
    }
    assert_eq!(v["shaded_per_light"].as_array().unwrap().len(), 13);

    // The forward renderer has no SSAO (no G-buffer); bloom stays on: a shading subpass,
    // the bloom chain and the tonemap pass, and one counted pass.
    let o = vkdefer(
        &["render", "--width", "96", "--height", "64", "--out", &png, "--renderer", "forward", "--stats", &json],
        &[],
    );
    assert_clean_success(&o, "render --stats");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let passes: Vec<&str> = v["gpu_ms"].as_array().unwrap().iter().map(|p| p[0].as_str().unwrap()).collect();
    assert_eq!(passes, ["shadow", "forward", "bloom", "tonemap"]);
    assert!(v["fragment_invocations"][0][1].as_u64().unwrap() > 0);
}

/// `--shadow-size auto` (the default) takes the frame's longer side rounded up to a power of
/// two, 512..=2048: the maps a first frame renders hold exactly the texels of that size
/// chosen by hand (and the size matters: larger sizes render more).
#[test]
fn auto_shadow_size_follows_the_frame() {
    let texels = |size: &str, w: &str, h: &str| -> u64 {
        let (png, json) = (tmp(&format!("shadow-{size}-{w}.png")), tmp(&format!("shadow-{size}-{w}.json")));
        let mut args = vec!["render", "--width", w, "--height", h, "--ssao", "off", "--bloom", "off"];
        args.extend(["--out", &png, "--stats", &json]);
        if !size.is_empty() {
            args.extend(["--shadow-size", size]);
        }
        let o = vkdefer(&args, &[]);
        assert_clean_success(&o, "render with shadows");
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        v["shadow_texels_rendered"].as_u64().expect("shadow_texels_rendered")
    };
    let small = texels("", "160", "90");
    assert!(small > 0, "no shadow map rendered");
    assert_eq!(small, texels("512", "160", "90"), "auto at 160x90 is not 512");
    assert_eq!(texels("auto", "160", "90"), small);
    let (mid, large) = (texels("1024", "160", "90"), texels("2048", "160", "90"));
    assert!(small * 3 < mid && mid * 3 < large, "texels {small}, {mid}, {large} do not grow with the size");
    assert_eq!(texels("", "1100", "24"), texels("2048", "1100", "24"), "auto at 1100x24 is not 2048");
}

#[test]
fn no_vulkan_driver_is_a_clear_error() {
    let o = vkdefer(
        &["render", "--out", &tmp("nodriver.png")],
        &[("VK_DRIVER_FILES", "/nonexistent"), ("VK_ICD_FILENAMES", "/nonexistent")],
    );
    assert_clean_failure(&o, "no Vulkan");
}

#[test]
fn unknown_device_lists_the_available_ones() {
    for d in ["42", "no-such-gpu"] {
        let o = vkdefer(&["render", "--device", d, "--out", &tmp("dev.png")], &[]);
        assert_clean_failure(&o, "unknown --device");
        assert!(String::from_utf8_lossy(&o.stderr).contains("available devices: 0:"));
    }
}

#[test]
fn bad_sizes_are_rejected() {
    assert_clean_failure(&vkdefer(&["render", "--width", "0", "--out", &tmp("z.png")], &[]), "at least 1");
    assert_clean_failure(
        &vkdefer(&["render", "--height", "999999", "--out", &tmp("z.png")], &[]),
        "maximum image dimension",
    );
}

#[test]
fn unwritable_output_is_rejected() {
    assert_clean_failure(
        &vkdefer(&["render", "--out", "/nonexistent-dir/x.png"], &[]),
        "cannot write /nonexistent-dir/x.png",
    );
}

/// A render that fails after the output was checked writable (here: a bad scene file) leaves
/// no empty image behind, and keeps a file that was there before untouched.
#[test]
fn a_failed_render_leaves_no_empty_image() {
    let scene = tmp("bad-settings.toml");
    std::fs::write(&scene, "[settings]\nmsaa = 3\n").unwrap();
    let out = tmp("never-written.png");
    let _ = std::fs::remove_file(&out);
    assert_clean_failure(&vkdefer(&["render", "--scene", &scene, "--out", &out], &[]), "msaa must be 1, 2, 4 or 8");
    assert!(!std::path::Path::new(&out).exists(), "{out} was left behind");
    let kept = tmp("kept.png");
    std::fs::write(&kept, b"an earlier image").unwrap();
    assert_clean_failure(&vkdefer(&["render", "--scene", &scene, "--out", &kept], &[]), "msaa must be 1, 2, 4 or 8");
    assert_eq!(std::fs::read(&kept).unwrap(), b"an earlier image");
}

/// Every subcommand's `--help` exits 0, and every long flag of its options section has a
/// description; `render` has the flags this file and the README lean on, each as a flag of its
/// own (`--lights` is not found inside `--light-volumes`).
#[test]
fn help_explains_every_flag() {
    let subcommands = common::help::subcommands();
    for sub in ["render", "demo", "bench", "profile", "devices"] {
        assert!(subcommands.iter().any(|s| s == sub), "vkdefer --help lacks {sub}: {subcommands:?}");
    }
    for sub in &subcommands {
        let flags = common::help::flags(&common::help::run_help(&[sub, "--help"]));
        assert!(flags.contains_key("help") && flags.len() > 1, "{sub} --help lists only {flags:?}");
        for (flag, description) in &flags {
            assert!(!description.is_empty(), "{sub} --help: --{flag} has no description");
        }
    }
    let render = common::help::flags(&common::help::run_help(&["render", "--help"]));
    for flag in [
        "width",
        "height",
        "out",
        "validation",
        "device",
        "renderer",
        "gbuffer",
        "light-volumes",
        "lights",
        "seed",
        "stats",
    ] {
        assert!(render.contains_key(flag), "render --help lacks --{flag}: {:?}", render.keys());
    }
}

/// The help parser reads both of clap's layouts, takes flags whole and counts clap's own
/// annotations (default, possible values) as no description.
#[test]
fn help_parser_reads_both_layouts() {
    let short = "Usage: vkdefer devices [OPTIONS]\n\nOptions:\n      --validation              Check it\n      \
                 --device <NAME-or-INDEX>  Pick one [default: auto]\n      --bare <N>  [default: 1]\n  -h, --help  Print help\n";
    let flags = common::help::flags(short);
    let want =
        [("bare", ""), ("device", "Pick one [default: auto]"), ("help", "Print help"), ("validation", "Check it")];
    assert_eq!(flags.into_iter().collect::<Vec<_>>(), want.map(|(f, d)| (f.to_string(), d.to_string())));
    let long = "Usage: vkdefer demo [OPTIONS]\n\nOptions:\n      --light-volumes <LIGHT_VOLUMES>\n          How lights find pixels\n\n          \
                Possible values:\n          - stencil: Marked\n          - quad\n\n      --lights <LIGHTS>\n          [default: 0]\n\n  \
                -q, --quiet\n          Quiet\n\nkeys: WASD move,\n  - bloom buffer\n";
    let flags = common::help::flags(long);
    let want = [("light-volumes", "How lights find pixels"), ("lights", ""), ("quiet", "Quiet")];
    assert_eq!(flags.into_iter().collect::<Vec<_>>(), want.map(|(f, d)| (f.to_string(), d.to_string())));
}

/// Where a point or spot light's volume meets the ground (y = 0) around its axis: the centre
/// and radius of the lit disc below a point light, or where a spot's axis lands and the
/// radius its cone has there (the inner cone, where it is at full strength). `None` when
/// the range stops short of the ground.
fn ground_footprint(l: &Light) -> Option<(Vec3, f32)> {
    match l.kind {
        LightKind::Point { position, radius, .. } => {
            let r = radius.unwrap();
            (position.y < r).then(|| (position * Vec3::new(1.0, 0.0, 1.0), (r * r - position.y * position.y).sqrt()))
        }
        LightKind::Spot { position, direction, radius, inner_deg, .. } => {
            let d = direction.normalize();
            let t = -position.y / d.y;
            (d.y < 0.0 && t < 0.8 * radius.unwrap()).then(|| (position + d * t, t * inner_deg.to_radians().tan()))
        }
        LightKind::Directional { .. } => None,
    }
}

/// The scene's point and spot lights in the order of `shaded_per_light` (points, then spots).
fn gpu_order(lights: &[Light]) -> Vec<Light> {
    let points = lights.iter().filter(|l| matches!(l.kind, LightKind::Point { .. }));
    let spots = lights.iter().filter(|l| matches!(l.kind, LightKind::Spot { .. }));
    points.chain(spots).copied().collect()
}

/// Checks `shaded_per_light` against the lights the camera must see shading: every light whose
/// volume reaches the ground at a point that projects well inside the image (on the 40 x 40
/// ground) shades fragments. Returns (lights that must shade, lights that do).
fn check_per_light(v: &serde_json::Value, lights: &[Light], w: u32, h: u32) -> (usize, usize) {
    let cam = builtin::basic_scene().camera;
    let per_light: Vec<u64> = v["shaded_per_light"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    let order = gpu_order(lights);
    assert_eq!(per_light.len(), order.len(), "one count per point and spot light");
    let t = oracle::tan_half_fov(&cam);
    let mut must = Vec::new();
    for (i, l) in order.iter().enumerate() {
        let Some((p, radius)) = ground_footprint(l) else { continue };
        if p.x.abs() > 19.0 || p.z.abs() > 19.0 {
            continue;
        }
        let Some((x, y, depth)) = oracle::project(&cam, p, w, h) else { continue };
        // The lit disc must span a few pixels: its radius over the pixel size at that distance.
        let pixel = 2.0 * (cam.near / depth) * t / h as f32;
        if x > 2.0 && y > 2.0 && x < w as f32 - 2.0 && y < h as f32 - 2.0 && radius / pixel > 3.0 {
            must.push(i);
        }
    }
    // Boxes and spheres hide a few of the footprints: at most 5%.
    let missing: Vec<usize> = must.iter().copied().filter(|&i| per_light[i] == 0).collect();
    println!("{} lights reach the visible ground, {} of them shaded nothing", must.len(), missing.len());
    assert!(
        missing.len() * 20 <= must.len(),
        "{} of {} on-screen lights shaded nothing: {:?}",
        missing.len(),
        must.len(),
        missing.iter().take(10).map(|&i| (i, order[i])).collect::<Vec<_>>()
    );
    let sum: u64 = per_light.iter().sum();
    assert_eq!(sum, v["shaded_fragments"].as_u64().unwrap(), "per-light counts sum to shaded_fragments");
    (must.len(), per_light.iter().filter(|&&c| c > 0).count())
}

/// Per-pass GPU times sum to the frame's total.
fn check_pass_times(v: &serde_json::Value) {
    let total = v["gpu_total_ms"].as_f64().unwrap();
    let sum: f64 = v["gpu_ms"].as_array().unwrap().iter().map(|p| p[1].as_f64().unwrap()).sum();
    assert!(total > 0.0 && (sum - total).abs() <= 1e-6 * total, "passes sum to {sum} ms, total {total} ms");
}

#[test]
fn renders_4096_lights() {
    let (out, none, json) = (tmp("4096.png"), tmp("4096-none.png"), tmp("4096.json"));
    // Per-light counts come from the stencil method's per-light queries.
    let size = ["--width", "128", "--height", "72", "--light-volumes", "stencil"];
    let o = vkdefer(&[&["render", "--lights", "4096", "--out", &out, "--stats", &json][..], &size].concat(), &[]);
    assert_clean_success(&o, "render --lights 4096");
    // 4096 random lights plus the default scene's sun, 3 point and 2 spot lights.
    assert!(String::from_utf8_lossy(&o.stdout).contains("4102 lights"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["lights"], 4102);
    let mut lights = builtin::default_scene().lights;
    lights.extend(builtin::random_lights(4096, 1));
    // Hundreds of the random lights reach the visible ground at 128 x 72, and all of those shade.
    let (must, shading) = check_per_light(&v, &lights, 128, 72);
    assert!(must > 500 && shading * 20 >= must * 19, "{must} lights must shade, {shading} do");
    check_pass_times(&v);
    // The lights show: the image differs clearly from the same render without them.
    let o = vkdefer(&[&["render", "--lights", "0", "--out", &none][..], &size].concat(), &[]);
    assert_clean_success(&o, "render --lights 0");
    let (a, b) = (image::open(&out).unwrap().to_rgba8(), image::open(&none).unwrap().to_rgba8());
    let changed = a.pixels().zip(b.pixels()).filter(|(p, q)| (0..3).any(|c| p[c].abs_diff(q[c]) > 8)).count();
    assert!(changed > (128 * 72) / 5, "the 4096 lights change only {changed} pixels by more than 8/255");
}

#[test]
fn post_effect_settings_are_checked() {
    let out = tmp("post.png");
    let run = |extra: &[&str]| {
        let args = [&["render", "--width", "32", "--height", "24", "--out", &out][..], extra].concat();
        vkdefer(&args, &[])
    };
    assert_clean_failure(&run(&["--view", "ao", "--ssao", "off"]), "the AO view needs SSAO on");
    assert_clean_failure(&run(&["--view", "bloom", "--bloom", "off"]), "the bloom view needs bloom on");
    assert_clean_failure(&run(&["--ssao", "on", "--renderer", "forward"]), "needs the deferred renderer");
    assert_clean_failure(&run(&["--bloom-intensity", "0"]), "--bloom-intensity must be a positive number");
    assert_clean_failure(&run(&["--ssao-radius", "nan"]), "--ssao-radius must be a positive number");
    // Clap's own errors: usage error status 2, naming what is accepted.
    let o = run(&["--exposure", "bright"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("expected `auto` or a positive number"), "{stderr}");
    let o = run(&["--ssao-samples", "65"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    // The effects' views render when the effect is on.
    for view in ["ao", "bloom"] {
        let o = run(&["--view", view, "--ssao", "on", "--bloom", "on"]);
        assert_clean_success(&o, &format!("--view {view}"));
    }
}

#[test]
fn bench_and_devices_run_validation_clean() {
    // One configuration, then a sweep over every light-volume method and the forward renderer.
    let o =
        vkdefer(&["bench", "--width", "64", "--height", "48", "--frames", "2", "--warmup", "0", "--lights", "16"], &[]);
    assert_clean_success(&o, "bench");
    // The default light-volume method.
    assert!(String::from_utf8_lossy(&o.stdout).contains("clustered"), "{}", String::from_utf8_lossy(&o.stdout));
    let (csv, chart) = (tmp("bench.csv"), tmp("bench.svg"));
    let o = vkdefer(
        &[
            "bench", "--width", "48", "--height", "32", "--frames", "1", "--warmup", "0", "--sweep", "lights=4",
            "--csv", &csv, "--chart", &chart,
        ],
        &[],
    );
    assert_clean_success(&o, "bench --sweep");
    let rows = std::fs::read_to_string(&csv).unwrap();
    for method in ["stencil", "backface", "fullscreen", "forward"] {
        assert!(rows.contains(method), "the sweep lacks {method}:\n{rows}");
    }
    // The clustered row reports the CPU time its binning took.
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "bin_median_ms").unwrap_or_else(|| panic!("no bin column: {rows}"));
    let clustered = rows.lines().find(|l| l.starts_with("clustered,")).unwrap_or_else(|| panic!("{rows}"));
    let bin: f64 = clustered.split(',').nth(col).unwrap().parse().unwrap();
    assert!(bin > 0.0, "clustered binning took {bin} ms:\n{rows}");
    let o = vkdefer(&["devices"], &[]);
    assert_clean_success(&o, "devices");
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("0: "), "{}", String::from_utf8_lossy(&o.stdout));
}

/// `bench --msaa-sweep 1,4` prints, per multisampled row, the lighting beyond the
/// single-sampled row and the pixels it lit per sample: the edge mark's complex pixels with
/// `edges` (as in the CSV), every pixel with `all`.
#[test]
fn bench_msaa_sweep_reports_the_lighting_per_pixel_lit_per_sample() {
    let csv = tmp("msaa-sweep.csv");
    let args = ["bench", "--width", "64", "--height", "48", "--frames", "1", "--warmup", "0", "--shadows", "off"];
    let o = vkdefer(&[&args[..], &["--msaa-sweep", "1,4", "--csv", &csv]].concat(), &[]);
    assert_clean_success(&o, "bench --msaa-sweep");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let summary = stdout.split("lighting beyond --msaa 1").nth(1).unwrap_or_else(|| panic!("no summary: {stdout}"));
    let row = |method: &str| -> Vec<String> {
        let line = summary.lines().find(|l| l.starts_with(method)).unwrap_or_else(|| panic!("no {method}: {summary}"));
        line[method.len()..].split_whitespace().map(str::to_string).collect()
    };
    let rows = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "complex_pixels").expect("complex_pixels column");
    let line = rows.lines().find(|l| l.starts_with("clustered msaa4 edges,")).unwrap_or_else(|| panic!("{rows}"));
    let complex: u64 = line.split(',').nth(col).unwrap().parse().unwrap();
    assert!(complex > 0, "the built-in scene has edges");
    // Columns after the method: lights, complex %, px per sample, lighting, msaa 1, extra, extra us/px.
    let (edges, all) = (row("clustered msaa4 edges"), row("clustered msaa4 all"));
    assert_eq!(edges[2].parse::<u64>().unwrap(), complex, "{edges:?}");
    assert_eq!(all[2], (64 * 48).to_string(), "{all:?}");
    for r in [&edges, &all] {
        let v: Vec<f64> = r[3..6].iter().map(|c| c.parse().unwrap()).collect();
        assert!((v[0] - v[1] - v[2]).abs() < 0.11, "extra ms is not lighting - msaa 1: {r:?}");
        let per_px: f64 = r[6].parse().unwrap();
        let px: f64 = r[2].parse().unwrap();
        // Both printed rounded: extra to 0.1 ms, the rate to 0.001 us.
        assert!((per_px - v[2] * 1e3 / px).abs() <= 0.05e3 / px + 0.0005, "{r:?}");
    }
}

#[test]
fn msaa_sample_counts_are_checked() {
    // Not a sample count: the command line names the allowed values.
    let o = vkdefer(&["render", "--msaa", "3", "--out", &tmp("msaa3.png")], &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("one of 1, 2, 4, 8"), "{stderr}");
    // A count the device cannot make (lavapipe: 1 and 4 only) names the attachment, its
    // format and the counts it has; a device that can renders.
    let o = vkdefer(&["render", "--msaa", "8", "--width", "32", "--height", "32", "--out", &tmp("msaa8.png")], &[]);
    if o.status.success() {
        assert_clean_success(&o, "render --msaa 8");
    } else {
        assert_clean_failure(&o, "--msaa 8: ");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains("R16G16B16A16_SFLOAT") && stderr.contains("samples per pixel"), "{stderr}");
    }
    // The G-buffer dump reads single-sampled images back.
    let dump = tmp("msaa-dump");
    let o = vkdefer(&["render", "--msaa", "4", "--dump-gbuffer", &dump, "--out", &tmp("msaa-dump.png")], &[]);
    assert_clean_failure(&o, "use --msaa 1");
}

#[test]
fn render_with_taa_writes_the_converged_frame() {
    // `render --aa taa` draws one jitter cycle of the still camera and writes its last frame,
    // which approaches a supersampled render: a flat white triangle over a dark background at
    // 320x180 against the same at 1280x720 box-filtered down 4x4 (its edges are all there is
    // to resolve). TAA must be well above one frame without anti-aliasing.
    let obj = tmp("aa-triangle.obj");
    std::fs::write(&obj, "v -1 -0.8 0\nv 1.2 -0.5 0\nv -0.3 0.9 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").unwrap();
    let scene = tmp("aa-triangle.toml");
    std::fs::write(
        &scene,
        format!(
            "[camera]\nposition = [0, 0, 3]\ntarget = [0, 0, 0]\n\n[[model]]\npath = {obj:?}\n\n\
             [[light]]\ntype = \"ambient\"\ncolor = [1, 1, 1]\nintensity = 1\n\n\
             [settings]\ntonemap = \"none\"\n"
        ),
    )
    .unwrap();
    let (none, taa, big) = (tmp("aa-none.png"), tmp("aa-taa.png"), tmp("aa-4x.png"));
    for (out, w, h, aa) in [(&none, "320", "180", "none"), (&taa, "320", "180", "taa"), (&big, "1280", "720", "none")] {
        let o = vkdefer(&["render", "--scene", &scene, "--out", out, "--width", w, "--height", h, "--aa", aa], &[]);
        assert_clean_success(&o, out);
    }
    let big = image::open(&big).unwrap().to_rgba8();
    // The 4x4 box filter, in linear light (the images are sRGB-encoded).
    let lin = |c: u8| vkdefer::render::srgb_to_linear(c as f32 / 255.0);
    let reference = image::RgbaImage::from_fn(320, 180, |x, y| {
        let mut sum = [0.0f32; 3];
        for dy in 0..4 {
            for dx in 0..4 {
                let p = big.get_pixel(x * 4 + dx, y * 4 + dy);
                for c in 0..3 {
                    sum[c] += lin(p[c]) / 16.0;
                }
            }
        }
        let e = |v: f32| (vkdefer::render::linear_to_srgb(v) * 255.0).round() as u8;
        image::Rgba([e(sum[0]), e(sum[1]), e(sum[2]), 255])
    });
    let psnr = |p: &str| vkdefer::render::psnr(&image::open(p).unwrap().to_rgba8(), &reference);
    let (p_none, p_taa) = (psnr(&none), psnr(&taa));
    println!("against the 4x4-supersampled frame: no AA {p_none:.2} dB, TAA {p_taa:.2} dB");
    assert!(p_taa > p_none + 3.0, "TAA {p_taa:.2} dB is not well above no AA {p_none:.2} dB");
}
