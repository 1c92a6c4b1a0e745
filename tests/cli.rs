//! The `vkdefer` binary: a PNG of the requested size that is not uniform, and bad input
//! that gives one clear error line and a non-zero exit, never a panic.

use std::process::{Command, Output};

fn vkdefer(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vkdefer"));
    c.args(args).env("VKDEFER_VALIDATION", "1").env("RUST_BACKTRACE", "1");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run vkdefer")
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
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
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
    let o = vkdefer(
        &[
            "render",
            "--width",
            "96",
            "--height",
            "64",
            "--out",
            &png,
            "--lights",
            "8",
            "--stats",
            &json,
            // Per-light counts come from the stencil method's per-light queries.
            "--light-volumes",
            "stencil",
        ],
        &[],
    );
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let passes: Vec<&str> = v["gpu_ms"].as_array().unwrap().iter().map(|p| p[0].as_str().unwrap()).collect();
    // The default scene has a translucent sphere (the FORWARD subpass blends it after
    // lighting) and turns SSAO and bloom on (their passes split the frame; the bloom chain
    // is timed as one group and a tonemap pass replaces the resolve subpass).
    assert_eq!(passes, ["geometry", "ssao", "lighting", "forward", "bloom", "tonemap"]);
    assert!(v["gpu_total_ms"].as_f64().unwrap() > 0.0);
    let frags = v["fragment_invocations"].as_array().unwrap();
    assert!(frags.iter().any(|f| f[0] == "geometry" && f[1].as_u64().unwrap() > 0));
    assert!(v["shaded_fragments"].as_u64().unwrap() > 0);
    // The bulbs and the translucent sphere pass the depth test in the FORWARD subpass.
    assert!(v["forward_samples"].as_u64().unwrap() > 0);
    // The default scene has 3 point and 2 spot lights; --lights 8 adds eight more.
    assert_eq!(v["shaded_per_light"].as_array().unwrap().len(), 13);

    // The forward renderer has no SSAO (no G-buffer); bloom stays on: a shading subpass,
    // the bloom chain and the tonemap pass, and one counted pass.
    let o = vkdefer(
        &["render", "--width", "96", "--height", "64", "--out", &png, "--renderer", "forward", "--stats", &json],
        &[],
    );
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let passes: Vec<&str> = v["gpu_ms"].as_array().unwrap().iter().map(|p| p[0].as_str().unwrap()).collect();
    assert_eq!(passes, ["forward", "bloom", "tonemap"]);
    assert!(v["fragment_invocations"][0][1].as_u64().unwrap() > 0);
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

#[test]
fn help_explains_every_flag() {
    let o = Command::new(env!("CARGO_BIN_EXE_vkdefer")).args(["render", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--width",
        "--height",
        "--out",
        "--validation",
        "--device",
        "--renderer",
        "--gbuffer",
        "--light-volumes",
        "--lights",
        "--seed",
        "--stats",
    ] {
        assert!(help.contains(flag), "render --help lacks {flag}");
    }
}

#[test]
fn renders_4096_lights() {
    let out = tmp("4096.png");
    let o = vkdefer(&["render", "--width", "128", "--height", "72", "--lights", "4096", "--out", &out], &[]);
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    // 4096 random lights plus the default scene's sun, 3 point and 2 spot lights.
    assert!(String::from_utf8_lossy(&o.stdout).contains("4102 lights"));
    let img = image::open(&out).unwrap().to_rgba8();
    let distinct: std::collections::HashSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 200, "{} colours", distinct.len());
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
        assert!(o.status.success(), "--view {view}: {}", String::from_utf8_lossy(&o.stderr));
    }
}
