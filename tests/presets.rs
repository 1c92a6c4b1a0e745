//! G-buffer presets and the render pass plan: every preset shades the same image within
//! its precision, format overrides keep the image, the merged plan keeps everything but the
//! output transient, and `vkdefer profile` reports traffic that follows the formats.

mod common;
use common::{diff, save_diff, Gpu};
use vkdefer::render::gbuffer::FormatOverride;
use vkdefer::render::{plan::Slot, Preset, Renderer, Settings};
use vkdefer::scene::builtin;

const W: u32 = 160;
const H: u32 = 96;

fn scene() -> vkdefer::scene::Scene {
    let mut s = builtin::default_scene();
    s.lights.extend(builtin::random_lights(64, 5));
    s
}

#[test]
fn every_preset_matches_the_report_preset() {
    let gpu = Gpu::new();
    let s = scene();
    // With SSAO too: every preset gives it the same shading normal (report rebuilds the
    // normal-mapped one from its four targets).
    for ssao in [false, true] {
        let base = Settings {
            ssao: vkdefer::render::SsaoSettings { enabled: ssao, ..Default::default() },
            ..Default::default()
        };
        let reference = gpu.render(&Settings { gbuffer: Preset::Report, ..base.clone() }, &s, W, H);
        for preset in [Preset::Compact, Preset::Wide] {
            let f = gpu.render(&Settings { gbuffer: preset, ..base.clone() }, &s, W, H);
            let d = diff(&f.image, &reference.image, |_, _| true);
            let name = format!("{}{}", preset.name(), if ssao { "+ssao" } else { "" });
            println!("{name}: PSNR {:.1} dB, max {}/255, {} pixels differ", d.psnr, d.max, d.differing);
            // 8-bit albedo and 10-bit octahedral normals (compact) or half floats (wide) against
            // 32-bit floats: small differences, largest in tight specular highlights. With
            // SSAO a hemisphere sample at a grazing angle can flip with the normal's precision
            // (one more level at the worst pixel).
            let max = if ssao { 4 } else { 3 };
            if d.psnr < 50.0 || d.max > max {
                let dir = save_diff(&name, &f.image, &reference.image);
                panic!("{name} vs report: PSNR {:.1} dB, max {} (images in {})", d.psnr, d.max, dir.display());
            }
        }
    }
    gpu.finish();
}

#[test]
fn format_overrides_keep_the_image() {
    let gpu = Gpu::new();
    let s = scene();
    let base = gpu.render(&Settings::default(), &s, W, H);
    let o: FormatOverride = "normal=R16G16B16A16_UNORM".parse().unwrap();
    let settings = Settings { gbuffer_formats: vec![o], capture: true, ..Default::default() };
    let f = gpu.render(&settings, &s, W, H);
    assert_eq!(f.capture("gbuffer.normal_shininess").unwrap().format, ash::vk::Format::R16G16B16A16_UNORM);
    let d = diff(&f.image, &base.image, |_, _| true);
    assert!(d.psnr > 45.0 && d.max <= 6, "16-bit normals vs 10-bit: PSNR {:.1}, max {}", d.psnr, d.max);
    // A format that cannot hold the target is refused with a message naming both.
    let bad = Settings { gbuffer_formats: vec!["normal=R16G16_SNORM".parse().unwrap()], ..Default::default() };
    let err = Renderer::new(&gpu.device, &bad, &s).err().expect("refused").to_string();
    assert!(err.contains("normal_shininess") && err.contains("R16G16_SNORM"), "{err}");
    gpu.finish();
}

#[test]
fn merged_plan_keeps_only_the_output() {
    let gpu = Gpu::new();
    let s = scene();
    for preset in Preset::ALL {
        let r = Renderer::new(&gpu.device, &Settings { gbuffer: preset, ..Default::default() }, &s).unwrap();
        assert_eq!(r.plan().passes.len(), 1, "one merged render pass");
        for (i, a) in r.plan().attachments.iter().enumerate() {
            if a.slot == Slot::Output {
                assert!(r.plan().stored(i as u32));
                assert!(!a.transient());
            } else {
                assert!(a.transient(), "{} is not transient", a.name);
                assert!(!r.plan().stored(i as u32), "{} is stored", a.name);
            }
        }
        assert_eq!(
            r.plan().attachments.iter().filter(|a| matches!(a.slot, Slot::GBuffer(_))).count(),
            preset.targets().len()
        );
        // Capture switches the G-buffer and depth to STORE for readback.
        let c =
            Renderer::new(&gpu.device, &Settings { gbuffer: preset, capture: true, ..Default::default() }, &s).unwrap();
        for (i, a) in c.plan().attachments.iter().enumerate() {
            if matches!(a.slot, Slot::GBuffer(_) | Slot::Depth) {
                assert!(c.plan().stored(i as u32), "{} not stored with capture", a.name);
                assert!(!a.transient());
            }
        }
    }
    gpu.finish();
}

#[test]
fn profile_reports_traffic_per_preset() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("profile");
    let _ = std::fs::remove_dir_all(&dir);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vkdefer"))
        .args(["profile", "--width", "96", "--height", "64", "--frames", "2", "--lights", "16", "--bloom", "off"])
        .arg("--out-dir")
        .arg(&dir)
        .env("VKDEFER_VALIDATION", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let table = String::from_utf8_lossy(&out.stdout);
    for name in ["compact", "wide", "report", "gbuffer.normal_shininess", "gbuffer.binormal", "PSNR"] {
        assert!(table.contains(name), "table lacks {name}:\n{table}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("profile.json")).unwrap()).unwrap();
    let by = |p: &str| json.as_array().unwrap().iter().find(|e| e["preset"] == p).unwrap().clone();
    let (compact, report, compact_ssao) = (by("compact"), by("report"), by("compact+ssao"));
    assert_eq!(compact["traffic_tiled"]["fits_tile"], true);
    assert_eq!(report["traffic_tiled"]["fits_tile"], false);
    let total = |e: &serde_json::Value, m: &str| e[m]["total_bytes"].as_u64().unwrap();
    assert!(total(&report, "traffic_immediate") > 2 * total(&compact, "traffic_immediate"));
    // Tiled: a compact frame only stores the output (96 x 64 x 4 bytes).
    assert_eq!(total(&compact, "traffic_tiled"), 96 * 64 * 4);
    // SSAO splits the frame (tiled, every pass fits the tile; bytes per pixel):
    //   G-buffer pass stores albedo_spec 4 + normal 4 + depth 4 (stencil is not kept) = 12;
    //   SSAO samples depth 4 + normal 4 and stores the half-resolution raw term 1/4;
    //   the blur samples the raw term 1/4 + depth 4 and stores the half-resolution AO and
    //   view z (R16G16, 4 bytes a texel) 1;
    //   the lighting pass loads albedo_spec, normal and depth (12) and stores the output (4),
    //   and the ambient pass samples the AO once per geometry pixel (at most 4).
    let px = 96 * 64;
    let tiled_ssao = total(&compact_ssao, "traffic_tiled");
    assert!((166 * px / 4..=182 * px / 4).contains(&tiled_ssao), "compact+ssao tiled: {tiled_ssao} bytes");
    // Immediate: the same 36.75 bytes per pixel more, at least (fragment traffic is unchanged).
    assert!(total(&compact_ssao, "traffic_immediate") >= total(&compact, "traffic_immediate") + 147 * px / 4);
    assert!(compact["psnr_vs_report"].as_f64().unwrap() > 40.0);
    let csv = std::fs::read_to_string(dir.join("profile.csv")).unwrap();
    assert!(csv.lines().count() > 20);
    assert!(std::fs::read_to_string(dir.join("profile.svg")).unwrap().contains("<svg"));
}

/// Two screen-filling planes: with `far_first` both pass the depth test (overdraw 2).
fn two_planes(far_first: bool) -> vkdefer::scene::Scene {
    use glam::{Mat4, Quat, Vec3};
    use vkdefer::scene::{Camera, Light, Material, MeshData, Scene};
    let mut s = Scene {
        camera: Camera { position: Vec3::ZERO, target: Vec3::NEG_Z, up: Vec3::Y, fov_y_deg: 50.0, near: 0.1 },
        ..Default::default()
    };
    let (a, b) = (s.add_mesh(MeshData::plane(100.0, 1.0)), s.add_mesh(MeshData::plane(100.0, 1.0)));
    let facing = Quat::from_rotation_arc(Vec3::Y, Vec3::Z);
    let (first, second) = if far_first { (-5.0, -4.0) } else { (-4.0, -5.0) };
    // Draws are sorted by material, then mesh: mesh `a` is drawn first.
    s.add_object(a, Material::default(), Mat4::from_rotation_translation(facing, Vec3::new(0.0, 0.0, first)));
    s.add_object(b, Material::default(), Mat4::from_rotation_translation(facing, Vec3::new(0.0, 0.0, second)));
    s.lights.push(Light::directional(Vec3::NEG_Z, Vec3::ONE, 1.0));
    s
}

#[test]
fn query_counts_and_traffic_for_a_known_overdraw() {
    use vkdefer::profile::{estimate, FrameCounts, Model};
    let gpu = Gpu::new();
    let (w, h) = (8u32, 4u32);
    let px = (w * h) as u64;
    for (far_first, overdraw) in [(true, 2), (false, 1)] {
        let s = two_planes(far_first);
        let mut r =
            Renderer::new(&gpu.device, &Settings { stats: true, counters: true, ..Default::default() }, &s).unwrap();
        let st = r.render(w, h).unwrap().stats.unwrap();
        assert_eq!(st.geometry_samples, overdraw * px, "geometry fragments (far first: {far_first})");
        assert_eq!(st.geometry_pixels, px);
        // Pipeline statistics count every shader invocation the driver makes (lavapipe runs
        // whole 2x2 quads and more), so only a lower bound holds there.
        assert!(st.fragment_invocations[0].1 >= overdraw * px, "geometry fragment-shader invocations");
    }
    // Bytes per frame for overdraw 2 (G = 64 fragments, A = 32 ambient fragments, no point
    // lights), worked out from the rules in src/profile/traffic.rs:
    //   output  RGBA8:   STORE 32×4 + resolve writes 32×4                         =   256
    //   accum   RGBA16F: CLEAR 32×8 + ambient writes 32×8 + resolve reads 32×8    =   768
    //   depth   D32S8:   CLEAR 32×5 + depth test 64×4 read + 64×4 write + 32×4 input reads = 800
    //   each G-buffer target of b bytes: writes 64×b + lighting reads 32×b        = 96·b
    let counts = FrameCounts {
        pixels: px,
        geometry_fragments: 2 * px,
        geometry_pixels: px,
        ambient_fragments: px,
        light_fragments: 0,
        mark_fragments: 0,
        resolve_fragments: px,
        forward_fragments: 0,
        light_list_entries: 0,
    };
    for (preset, gbuffer_bytes, fits) in
        [(Preset::Compact, 4 + 4, true), (Preset::Wide, 8 + 8 + 4, false), (Preset::Report, 7 * 16, false)]
    {
        let r =
            Renderer::new(&gpu.device, &Settings { gbuffer: preset, ..Default::default() }, &two_planes(true)).unwrap();
        let imm = estimate(r.plan(), w, h, &counts, Model::Immediate, false);
        let want = 256 + 768 + 800 + 96 * gbuffer_bytes;
        assert_eq!(imm.total_bytes, want, "{} immediate", preset.name());
        let tiled = estimate(r.plan(), w, h, &counts, Model::TILED, false);
        assert_eq!(tiled.fits_tile, fits, "{} fits a 128-bit tile", preset.name());
        assert_eq!(tiled.total_bytes, if fits { 32 * 4 } else { want }, "{} tiled", preset.name());
    }
    gpu.finish();
}
