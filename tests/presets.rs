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
    // Without the built-in spot light's cookie: its window bars move the worst pixel of
    // wide vs report from 2 to 4 levels (PSNR 55.8 -> 55.7 dB); this test calibrates the
    // presets' precision, and deferred == forward with a cookie is tests/cookies.rs.
    let mut s = scene();
    s.cookies.clear();
    // With SSAO too: every preset gives it the same shading normal (report rebuilds the
    // normal-mapped one from its four targets).
    for ssao in [false, true] {
        let base = Settings {
            ssao: vkdefer::render::SsaoSettings { enabled: ssao, ..Default::default() },
            ..Default::default()
        };
        let reference = gpu.render(&Settings { gbuffer: Preset::Report, ..base.clone() }, &s, W, H);
        for preset in [Preset::Compact, Preset::Standard, Preset::Wide] {
            let f = gpu.render(&Settings { gbuffer: preset, ..base.clone() }, &s, W, H);
            let d = diff(&f.image, &reference.image, |_, _| true);
            let name = format!("{}{}", preset.name(), if ssao { "+ssao" } else { "" });
            println!("{name}: PSNR {:.1} dB, max {}/255, {} pixels differ", d.psnr, d.max, d.differing);
            // 8-bit albedo and 10-bit octahedral normals (compact) or half floats (wide) against
            // 32-bit floats: small differences, largest in tight specular highlights. With
            // SSAO a hemisphere sample at a grazing angle can flip with the normal's precision
            // (one more level at the worst pixel). GGX's peak on the glossy tiles (roughness
            // 0.25 x the map) is steeper than the Blinn-Phong lobe these bounds were first
            // set for: one level more.
            let max = if ssao { 5 } else { 4 };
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
    assert_eq!(f.capture("gbuffer.normal_roughness").unwrap().format, ash::vk::Format::R16G16B16A16_UNORM);
    let d = diff(&f.image, &base.image, |_, _| true);
    assert!(d.psnr > 45.0 && d.max <= 6, "16-bit normals vs 10-bit: PSNR {:.1}, max {}", d.psnr, d.max);
    // A format that cannot hold the target is refused with a message naming both.
    let bad = Settings { gbuffer_formats: vec!["normal=R16G16_SNORM".parse().unwrap()], ..Default::default() };
    let err = Renderer::new(&gpu.device, &bad, &s).err().expect("refused").to_string();
    assert!(err.contains("normal_roughness") && err.contains("R16G16_SNORM"), "{err}");
    gpu.finish();
}

#[test]
fn merged_render_pass_stores_only_the_output() {
    use ash::vk::{AttachmentStoreOp as Store, Format as F, ImageLayout, ImageUsageFlags as U};
    use vkdefer::vk::Created;
    let gpu = Gpu::new();
    let s = scene();
    // DESIGN.md §4: the targets and formats of each preset.
    let presets: [(Preset, &[F]); 3] = [
        (Preset::Compact, &[F::R8G8B8A8_SRGB, F::A2B10G10R10_UNORM_PACK32]),
        (Preset::Wide, &[F::R16G16B16A16_SFLOAT, F::R16G16B16A16_SFLOAT, F::R8G8B8A8_SRGB]),
        (Preset::Report, &[F::R32G32B32A32_SFLOAT; 7]),
    ];
    for (preset, targets) in presets {
        for capture in [false, true] {
            let settings = Settings { gbuffer: preset, capture, ..Default::default() };
            let created = common::created_for(&gpu, &settings, &s, 48, 32);
            let passes: Vec<_> = created
                .iter()
                .filter_map(|c| match c {
                    Created::RenderPass { name, attachments } => Some((name, attachments)),
                    _ => None,
                })
                .collect();
            let images: Vec<_> = created
                .iter()
                .filter_map(|c| match c {
                    Created::Image { name, format, usage, .. } => Some((name.as_str(), *format, *usage)),
                    _ => None,
                })
                .collect();
            let label = format!("{preset:?} capture {capture}");
            assert_eq!(passes.len(), 1, "{label}: one merged render pass, got {passes:?}");
            let atts = passes[0].1;
            // Output, accumulation, depth and the G-buffer targets.
            assert_eq!(atts.len(), 3 + targets.len(), "{label}: {atts:?}");
            let stored: Vec<_> = atts.iter().filter(|a| a.store_op == Store::STORE).collect();
            let gbuffer: Vec<_> = images.iter().filter(|i| i.0.starts_with("gbuffer.")).collect();
            assert_eq!(gbuffer.iter().map(|i| i.1).collect::<Vec<_>>(), targets, "{label}: G-buffer formats");
            if capture {
                // Readback: everything is stored and can be copied out.
                assert_eq!(stored.len(), atts.len(), "{label}: {atts:?}");
                // Not frame attachments: the default textures and, with shadows off, the 1x1
                // stand-in the frame set's shadow binding points at.
                // Nor image-based lighting's BRDF table and environment cube.
                let attachment = |n: &str| {
                    !n.starts_with("default")
                        && n != "shadow atlas (off)"
                        && n != "BRDF table"
                        && n != "environment cube"
                };
                for (name, _, usage) in images.iter().filter(|i| attachment(i.0)) {
                    assert!(
                        usage.contains(U::TRANSFER_SRC) && !usage.contains(U::TRANSIENT_ATTACHMENT),
                        "{label} {name}"
                    );
                }
            } else {
                assert_eq!(stored.len(), 1, "{label}: only the output is stored: {atts:?}");
                assert_eq!(
                    (stored[0].format, stored[0].final_layout),
                    (F::R8G8B8A8_SRGB, ImageLayout::TRANSFER_SRC_OPTIMAL),
                    "{label}"
                );
                assert!(atts.iter().all(|a| a.stencil_store_op == Store::DONT_CARE), "{label}: stencil stored");
                for (name, _, usage) in &images {
                    match *name {
                        "output" => assert!(!usage.contains(U::TRANSIENT_ATTACHMENT), "{label}: output"),
                        n if n == "accum" || n == "depth" || n.starts_with("gbuffer.") => assert!(
                            usage.contains(U::TRANSIENT_ATTACHMENT)
                                && !usage.intersects(U::SAMPLED | U::TRANSFER_SRC | U::STORAGE),
                            "{label}: {n} is not a transient attachment: {usage:?}"
                        ),
                        _ => {} // textures
                    }
                }
            }
        }
    }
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
    let out = common::vkdefer_command()
        .args(["profile", "--width", "96", "--height", "64", "--frames", "2", "--lights", "16", "--bloom", "off"])
        // The G-buffer presets compared alone: the shadow atlas would dominate a 96x64 frame.
        .args(["--shadows", "off"])
        .arg("--out-dir")
        .arg(&dir)
        .output()
        .unwrap();
    // Validation-clean to the end, device and instance destruction included.
    common::assert_clean_run(&out, "profile");
    let table = String::from_utf8_lossy(&out.stdout);
    for name in ["compact", "wide", "report", "gbuffer.normal_roughness", "gbuffer.binormal", "PSNR"] {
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
    check_traffic_by_hand(&json, px);
    check_csv_matches_json(&csv, &json);
    assert!(std::fs::read_to_string(dir.join("profile.svg")).unwrap().contains("<svg"));
    let tradeoff = std::fs::read_to_string(dir.join("profile-tradeoff.svg")).unwrap();
    assert!(tradeoff.contains("compact ") && tradeoff.contains(" dB"), "the trade-off chart names the presets");
}

#[test]
fn profile_charges_only_the_shadow_tiles_a_frame_renders() {
    // The built-in scene (shadow maps on) and the same with shadows off, compact and report.
    let run = |shadows: &str| {
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("profile-shadows-{shadows}"));
        let _ = std::fs::remove_dir_all(&dir);
        let out = common::vkdefer_command()
            .args(["profile", "--width", "160", "--height", "96", "--frames", "1", "--gbuffer", "compact,report"])
            .args(["--ssao", "off", "--bloom", "off", "--shadows", shadows, "--out-dir"])
            .arg(&dir)
            .output()
            .unwrap();
        common::assert_clean_run(&out, "profile");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("profile.json")).unwrap()).unwrap();
        (json, std::fs::read_to_string(dir.join("profile.csv")).unwrap())
    };
    let ((on, on_csv), (off, _)) = (run("on"), run("off"));
    let by = |j: &serde_json::Value, p: &str| j.as_array().unwrap().iter().find(|e| e["preset"] == p).unwrap().clone();
    let u = |v: &serde_json::Value| v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"));
    let atlas = |t: &serde_json::Value| {
        t["per_attachment"].as_array().unwrap().iter().find(|a| a["name"] == "shadow.atlas").expect("atlas row").clone()
    };
    let mut totals = Vec::new();
    for preset in ["compact", "report"] {
        let (with, without) = (by(&on, preset), by(&off, preset));
        // The steady frame keeps every map: the atlas is only sampled.
        let steady = &with["traffic_immediate"];
        let a = atlas(steady);
        for k in ["clear_bytes", "load_bytes", "store_bytes", "write_bytes", "read_bytes"] {
            assert_eq!(u(&a[k]), 0, "{preset}: kept maps charge {k}");
        }
        let samples = u(&a["sample_bytes"]);
        assert!(samples > 0, "{preset}: the lit pixels sample the atlas");
        // Everything else is what the frame moves without shadows (within 1%).
        let (s, o) = (u(&steady["total_bytes"]) - samples, u(&without["traffic_immediate"]["total_bytes"]));
        assert!(s.abs_diff(o) * 100 <= o, "{preset}: steady frame less atlas samples {s} vs shadows off {o}");
        assert_eq!(steady["gbuffer_bytes"], without["traffic_immediate"]["gbuffer_bytes"], "{preset}");
        // The first frame renders the maps: each tile cleared and stored, the casters tested.
        let first = &with["first_frame"]["traffic_immediate"];
        let f = atlas(first);
        assert!(u(&f["clear_bytes"]) > 0 && u(&f["clear_bytes"]) == u(&f["store_bytes"]), "{preset}: {f}");
        assert!(u(&f["read_bytes"]) > 0 && u(&f["load_bytes"]) == 0, "{preset}: {f}");
        assert!(u(&first["total_bytes"]) > u(&steady["total_bytes"]), "{preset}");
        assert!(without["first_frame"].is_null(), "{preset}: without shadows every frame is the same");
        totals.push((u(&steady["total_bytes"]), u(&steady["gbuffer_bytes"]), u(&steady["gbuffer_bits_per_pixel"])));
    }
    // The presets apart again, and their G-buffer bytes in the ratio of their bits (10%).
    let ((c_total, c_gb, c_bits), (r_total, r_gb, r_bits)) = (totals[0], totals[1]);
    assert!(c_total * 10 <= r_total * 4, "compact {c_total} vs report {r_total}: more than 0.4");
    let (bytes, bits) = (c_gb as f64 / r_gb as f64, c_bits as f64 / r_bits as f64);
    assert!((bytes / bits - 1.0).abs() <= 0.1, "G-buffer bytes {bytes:.4} vs bits {bits:.4}");
    check_csv_matches_json(&on_csv, &on);
}

/// Bits per texel of each attachment format, from the Vulkan format definitions (depth +
/// stencil: 32 + 8).
fn format_bits(format: &str) -> u64 {
    match format {
        "R8_UNORM" => 8,
        "R8G8_UNORM" => 16,
        "R8G8B8A8_SRGB" | "R8G8B8A8_UNORM" | "A2B10G10R10_UNORM_PACK32" | "R16G16_SFLOAT" => 32,
        "D32_SFLOAT_S8_UINT" => 40,
        "D24_UNORM_S8_UINT" => 32,
        "R16G16B16A16_SFLOAT" => 64,
        "R32G32B32A32_SFLOAT" => 128,
        other => panic!("no hand-written size for {other}"),
    }
}

const PARTS: [&str; 7] =
    ["clear_bytes", "load_bytes", "store_bytes", "write_bytes", "read_bytes", "blend_bytes", "sample_bytes"];

/// The traffic model's byte rule recomputed from the formats, the resolution and DESIGN.md §4-5.
fn check_traffic_by_hand(json: &serde_json::Value, px: u64) {
    let u = |v: &serde_json::Value| v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"));
    let mut gbuffer_writes = Vec::new();
    let mut gbuffer_reads = Vec::new();
    for e in json.as_array().unwrap() {
        let preset = e["preset"].as_str().unwrap();
        let ssao = preset.ends_with("+ssao");
        let (imm, tiled) = (&e["traffic_immediate"], &e["traffic_tiled"]);
        for m in [imm, tiled] {
            let model = m["model"].as_str().unwrap();
            let atts = m["per_attachment"].as_array().unwrap();
            let mut frame = 0;
            let mut gbuffer_bits = 0;
            for a in atts {
                let name = a["name"].as_str().unwrap();
                let bits = format_bits(a["format"].as_str().unwrap());
                assert_eq!(u(&a["bits_per_pixel"]), bits, "{preset} {model} {name}: bits per pixel");
                // The AO images are half resolution in each direction.
                let texels = if name.starts_with("ao") { px / 4 } else { px };
                assert_eq!(u(&a["allocation_bytes"]), texels * bits / 8, "{preset} {model} {name}: allocation");
                let parts: u64 = PARTS.iter().map(|k| u(&a[*k])).sum();
                assert_eq!(u(&a["total_bytes"]), parts, "{preset} {model} {name}: total is the sum of its parts");
                frame += parts;
                if name.starts_with("gbuffer.") {
                    gbuffer_bits += bits;
                    if model == "immediate" && !ssao {
                        // Writes: the geometry fragments that passed the depth test × the texel
                        // size; reads: the lighting fragments × the texel size. The same
                        // fragment counts for every target of every preset (the same scene).
                        gbuffer_writes
                            .push((format!("{preset} {name}"), u(&a["write_bytes"]) as f64 / (bits / 8) as f64));
                        gbuffer_reads
                            .push((format!("{preset} {name}"), u(&a["read_bytes"]) as f64 / (bits / 8) as f64));
                    }
                }
                if model == "tiled" && m["fits_tile"] == true && !ssao {
                    // On chip: only stores of what is kept (the output) leave the tile.
                    let kept = !a["transient"].as_bool().unwrap();
                    let want = if kept { texels * bits / 8 } else { 0 };
                    assert_eq!(parts, want, "{preset} tiled {name}: only the kept output is stored");
                }
            }
            assert_eq!(u(&m["total_bytes"]), frame, "{preset} {model}: frame total is the sum of the attachments");
            if model == "immediate" && !ssao {
                // The per-fragment rules of the merged pass (src/profile/traffic.rs, DESIGN.md
                // §5), recovered from the counts: G-buffer writes = geometry fragments G,
                // G-buffer reads = ambient + light fragments A + L, accumulation blend =
                // L × 8 × 2 (a read and a write), accumulation reads = resolve fragments
                // = output writes.
                let att = |n: &str| atts.iter().find(|a| a["name"] == n).unwrap_or_else(|| panic!("{preset}: no {n}"));
                let (accum, output) = (att("accum"), att("output"));
                let g = atts.iter().find(|a| a["name"].as_str().unwrap().starts_with("gbuffer.")).unwrap();
                let g_bytes = format_bits(g["format"].as_str().unwrap()) / 8;
                let (geometry, lighting) = (u(&g["write_bytes"]) / g_bytes, u(&g["read_bytes"]) / g_bytes);
                assert_eq!(u(&accum["blend_bytes"]) % 16, 0, "{preset}: blend is a read and a write of 8 bytes");
                let light = u(&accum["blend_bytes"]) / 16;
                assert!(light > 0 && light < lighting, "{preset}: {light} light fragments of {lighting} lighting ones");
                // One ambient fragment per covered pixel: at most one per pixel, at most one per
                // geometry fragment that passed the depth test.
                let ambient = lighting - light;
                assert!(
                    ambient > px / 4 && ambient <= px && ambient <= geometry,
                    "{preset}: {ambient} ambient fragments"
                );
                // The accumulation is written by the ambient pass (and the FORWARD subpass).
                assert!(u(&accum["write_bytes"]) >= ambient * 8, "{preset}: accumulation writes");
                assert_eq!(u(&accum["clear_bytes"]), px * 8, "{preset}: accumulation cleared once");
                // Depth and stencil cleared once: 4 + 1 bytes a pixel.
                assert_eq!(u(&att("depth")["clear_bytes"]), px * 5, "{preset}: depth/stencil cleared once");
                let resolve = u(&accum["read_bytes"]) / 8;
                assert_eq!(u(&output["write_bytes"]), resolve * 4, "{preset}: resolve reads accum, writes output");
                assert!(resolve <= px && resolve > 0, "{preset}: {resolve} resolve fragments");
                assert_eq!(u(&output["store_bytes"]), px * 4, "{preset}: the output is stored once");
            }
            let mib = frame as f64 * 60.0 / (1024.0 * 1024.0);
            assert!((m["mib_per_s_at_60"].as_f64().unwrap() - mib).abs() < 1e-6 * mib, "{preset} {model}: MiB/s");
            // DESIGN.md §4: colour bits per pixel of each preset's G-buffer.
            let want_bits = match preset.trim_end_matches("+ssao") {
                "compact" => 64,
                "standard" => 80,
                "wide" => 160,
                "report" => 896,
                other => panic!("unknown preset {other}"),
            };
            assert_eq!(gbuffer_bits, want_bits, "{preset}: G-buffer bits per pixel");
            assert_eq!(u(&m["gbuffer_bits_per_pixel"]), want_bits, "{preset} {model}: gbuffer_bits_per_pixel");
            // The 128-bit tile budget holds the G-buffer and the 64-bit accumulation: compact
            // fits, standard, wide and report spill.
            if model == "tiled" {
                assert_eq!(m["fits_tile"] == true, want_bits + 64 <= 128, "{preset}: fits_tile");
                if want_bits + 64 > 128 && !ssao {
                    assert_eq!(frame, u(&imm["total_bytes"]), "{preset}: a spilled tile counts as immediate");
                }
            }
        }
    }
    for counts in [&gbuffer_writes, &gbuffer_reads] {
        assert!(counts.len() >= 12 && counts[0].1 > 0.0, "{counts:?}");
        assert!(counts.iter().all(|c| c.1 == counts[0].1), "fragment counts differ between targets: {counts:?}");
    }
}

/// Every CSV row is the JSON's attachment entry, field by field, and every entry has a row;
/// the G-buffer total of each frame and model is the sum of its G-buffer rows, in both.
fn check_csv_matches_json(csv: &str, json: &serde_json::Value) {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |row: &[&str], name: &str| row[header.iter().position(|h| *h == name).unwrap()].to_string();
    let mut rows = 0;
    // (preset, frame, model) -> (sum of the G-buffer rows, the rows' frame_gbuffer_bytes)
    let mut gbuffer: Vec<((String, String, String), u64, String)> = Vec::new();
    for line in lines {
        let row: Vec<&str> = line.split(',').collect();
        assert_eq!(row.len(), header.len(), "{line}");
        let e = json.as_array().unwrap().iter().find(|e| e["preset"] == col(&row, "preset").as_str()).unwrap();
        let traffic = format!("traffic_{}", col(&row, "model"));
        let m = match col(&row, "frame").as_str() {
            "steady" => &e[traffic],
            "first" => &e["first_frame"][traffic],
            f => panic!("frame {f:?} in {line}"),
        };
        assert!(m.is_object(), "no JSON traffic for {line}");
        let key = (col(&row, "preset"), col(&row, "frame"), col(&row, "model"));
        let k = match gbuffer.iter().position(|g| g.0 == key) {
            Some(k) => k,
            None => {
                gbuffer.push((key, 0, col(&row, "frame_gbuffer_bytes")));
                gbuffer.len() - 1
            }
        };
        assert_eq!(col(&row, "frame_gbuffer_bytes"), gbuffer[k].2, "{line}");
        assert_eq!(col(&row, "frame_gbuffer_bytes"), m["gbuffer_bytes"].to_string(), "{line}");
        if col(&row, "attachment").starts_with("gbuffer.") {
            gbuffer[k].1 += col(&row, "total_bytes").parse::<u64>().unwrap();
        }
        let a = m["per_attachment"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["name"] == col(&row, "attachment").as_str())
            .unwrap_or_else(|| panic!("no JSON entry for {line}"));
        for k in ["format", "bits_per_pixel", "transient", "allocation_bytes", "total_bytes"]
            .into_iter()
            .chain(PARTS.into_iter().filter(|k| *k != "sample_bytes"))
        {
            let v = &a[k];
            let want = v.as_str().map(str::to_string).unwrap_or_else(|| v.to_string());
            assert_eq!(col(&row, k), want, "{k} of {line}");
        }
        assert_eq!(col(&row, "frame_total_bytes"), m["total_bytes"].to_string(), "{line}");
        assert_eq!(col(&row, "fits_tile"), m["fits_tile"].to_string(), "{line}");
        let f = |s: String| s.parse::<f64>().unwrap();
        assert!((f(col(&row, "frame_mib_per_s_at_60")) - m["mib_per_s_at_60"].as_f64().unwrap()).abs() < 1e-9);
        match e["psnr_vs_report"].as_f64() {
            Some(p) => assert!((f(col(&row, "psnr_vs_report")) - p).abs() < 1e-9, "{line}"),
            None => assert_eq!(col(&row, "psnr_vs_report"), "", "{line}"),
        }
        rows += 1;
    }
    let entries: usize = json
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            let frames = if e["first_frame"].is_null() { 1 } else { 2 };
            2 * frames * e["traffic_immediate"]["per_attachment"].as_array().unwrap().len()
        })
        .sum();
    assert_eq!(rows, entries, "one CSV row per preset, frame, model and attachment");
    for (key, sum, total) in &gbuffer {
        assert_eq!(sum.to_string(), *total, "{key:?}: the G-buffer total is the sum of its rows");
    }
    assert!(gbuffer.iter().any(|g| g.1 > 0), "no G-buffer traffic at all");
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
        ..FrameCounts::ZERO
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
