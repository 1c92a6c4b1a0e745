//! The report of `vkdefer profile`: one [`PresetProfile`] per G-buffer preset, as an aligned
//! table for people ([`table`]), CSV and JSON for scripts ([`csv`], [`json`]) and an SVG bar
//! chart ([`svg_chart`]).
//!
//! Units: the table uses human units (B, KiB, MiB, GiB, powers of 1024); CSV and JSON use
//! machine units (bytes, MiB/s at 60 frames per second, milliseconds, decibels).

use super::traffic::{AttachmentTraffic, Traffic};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything measured for one G-buffer preset (or the forward reference).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PresetProfile {
    /// Preset name (`compact`, `wide`, `report`, or `forward` for the forward reference).
    pub preset: String,
    /// Bytes per frame under the immediate model.
    pub traffic_immediate: Traffic,
    /// Bytes per frame under the tiled model.
    pub traffic_tiled: Traffic,
    /// Median GPU time per pass in milliseconds (timestamp queries), in frame order.
    pub gpu_ms: Vec<(String, f64)>,
    /// PSNR in dB of this preset's image against the `report` preset's (`None`: not measured;
    /// identical images give infinity, which JSON writes as `null`).
    pub psnr_vs_report: Option<f64>,
}

impl PresetProfile {
    /// Sum of the per-pass GPU times, in milliseconds.
    pub fn gpu_ms_total(&self) -> f64 {
        self.gpu_ms.iter().map(|(_, ms)| ms).sum()
    }
}

const KIB: f64 = 1024.0;

/// `bytes` in B, KiB, MiB or GiB.
fn human_bytes(bytes: f64) -> String {
    if !bytes.is_finite() {
        return format!("{bytes}");
    }
    let units = ["KiB", "MiB", "GiB", "TiB"];
    if bytes.abs() < KIB {
        return format!("{bytes:.0} B");
    }
    let mut value = bytes / KIB;
    let mut unit = units[0];
    for u in &units[1..] {
        if value.abs() < KIB {
            break;
        }
        value /= KIB;
        unit = u;
    }
    format!("{value:.2} {unit}")
}

/// MiB/s in human units per second.
fn human_rate(mib_per_s: f64) -> String {
    format!("{}/s", human_bytes(mib_per_s * KIB * KIB))
}

fn psnr_text(psnr: Option<f64>) -> String {
    match psnr {
        None => "-".into(),
        Some(p) if p.is_infinite() && p > 0.0 => "identical".into(),
        Some(p) => format!("{p:.2} dB"),
    }
}

fn tile_text(t: &Traffic) -> String {
    match (t.tile_bits, t.fits_tile) {
        (Some(bits), true) => format!("fits {bits}-bit tile"),
        (Some(bits), false) => format!("spills {bits}-bit tile"),
        (None, _) => "-".into(),
    }
}

/// Lays out rows in columns: the first `left` columns left-aligned, the others right-aligned.
fn columns(rows: &[Vec<String>], left: usize, indent: &str) -> String {
    let n = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> =
        (0..n).map(|c| rows.iter().filter_map(|r| r.get(c)).map(|s| s.chars().count()).max().unwrap_or(0)).collect();
    let mut out = String::new();
    for row in rows {
        let mut line = String::from(indent);
        for (c, cell) in row.iter().enumerate() {
            if c > 0 {
                line.push_str("  ");
            }
            if c < left {
                line.push_str(&format!("{cell:<w$}", w = widths[c]));
            } else {
                line.push_str(&format!("{cell:>w$}", w = widths[c]));
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The tiled entry matching an immediate one (same plan, so same name).
fn tiled_of<'a>(p: &'a PresetProfile, a: &AttachmentTraffic) -> Option<&'a AttachmentTraffic> {
    p.traffic_tiled.attachment(&a.name)
}

fn per_second(bytes: u64) -> f64 {
    bytes as f64 * 60.0 / (KIB * KIB)
}

/// An aligned text table: per preset, one line per attachment (bits per pixel, allocation,
/// bytes per frame and bandwidth at 60 fps under both models), the totals, the median GPU
/// time per pass and the PSNR against `report`; then a summary line per preset.
pub fn table(profiles: &[PresetProfile]) -> String {
    let mut out = String::new();
    for p in profiles {
        let imm = &p.traffic_immediate;
        let tiled = &p.traffic_tiled;
        out.push_str(&format!(
            "{}: G-buffer {} bits/pixel, tiled model {}\n",
            p.preset,
            imm.gbuffer_bits_per_pixel,
            tile_text(tiled)
        ));
        let mut rows = vec![[
            "attachment",
            "format",
            "bits/px",
            "transient",
            "allocation",
            "immediate/frame",
            "tiled/frame",
            "immediate@60fps",
            "tiled@60fps",
        ]
        .map(String::from)
        .to_vec()];
        for a in &imm.per_attachment {
            let t = tiled_of(p, a).map_or(0, |t| t.total_bytes);
            rows.push(vec![
                a.name.clone(),
                a.format.clone(),
                a.bits_per_pixel.to_string(),
                if a.transient { "yes" } else { "no" }.into(),
                human_bytes(a.allocation_bytes as f64),
                human_bytes(a.total_bytes as f64),
                human_bytes(t as f64),
                human_rate(per_second(a.total_bytes)),
                human_rate(per_second(t)),
            ]);
        }
        let allocation: u64 = imm.per_attachment.iter().fold(0, |s, a| s.saturating_add(a.allocation_bytes));
        rows.push(vec![
            "total".into(),
            String::new(),
            imm.per_attachment.iter().map(|a| a.bits_per_pixel).sum::<u32>().to_string(),
            String::new(),
            human_bytes(allocation as f64),
            human_bytes(imm.total_bytes as f64),
            human_bytes(tiled.total_bytes as f64),
            human_rate(imm.mib_per_s_at_60),
            human_rate(tiled.mib_per_s_at_60),
        ]);
        out.push_str(&columns(&rows, 2, "  "));
        let passes: Vec<String> = p.gpu_ms.iter().map(|(pass, ms)| format!("{pass} {ms:.3}")).collect();
        if passes.is_empty() {
            out.push_str("  GPU ms per pass (median): -\n");
        } else {
            out.push_str(&format!("  GPU ms per pass (median): {} (sum {:.3})\n", passes.join(", "), p.gpu_ms_total()));
        }
        out.push_str(&format!("  PSNR vs report: {}\n\n", psnr_text(p.psnr_vs_report)));
    }
    let mut rows = vec![[
        "preset",
        "G-buffer bits/px",
        "tile",
        "immediate/frame",
        "tiled/frame",
        "immediate@60fps",
        "tiled@60fps",
        "GPU ms",
        "PSNR vs report",
    ]
    .map(String::from)
    .to_vec()];
    for p in profiles {
        rows.push(vec![
            p.preset.clone(),
            p.traffic_immediate.gbuffer_bits_per_pixel.to_string(),
            tile_text(&p.traffic_tiled),
            human_bytes(p.traffic_immediate.total_bytes as f64),
            human_bytes(p.traffic_tiled.total_bytes as f64),
            human_rate(p.traffic_immediate.mib_per_s_at_60),
            human_rate(p.traffic_tiled.mib_per_s_at_60),
            if p.gpu_ms.is_empty() { "-".into() } else { format!("{:.3}", p.gpu_ms_total()) },
            psnr_text(p.psnr_vs_report),
        ]);
    }
    out.push_str("summary\n");
    out.push_str(&columns(&rows, 1, "  "));
    out
}

/// The CSV header of [`csv`].
pub const CSV_HEADER: &str = "preset,model,tile_bits,fits_tile,attachment,format,bits_per_pixel,transient,\
allocation_bytes,clear_bytes,load_bytes,store_bytes,write_bytes,read_bytes,blend_bytes,total_bytes,\
frame_total_bytes,frame_mib_per_s_at_60,gpu_ms_total,psnr_vs_report";

/// Quotes a CSV field that needs it (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// CSV with a header ([`CSV_HEADER`]) and one row per preset × attachment × model, in
/// machine units: bytes per frame, MiB/s at 60 fps, milliseconds (sum of the per-pass
/// medians), dB. Empty fields: no tile budget (immediate), PSNR not measured or infinite.
pub fn csv(profiles: &[PresetProfile]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for p in profiles {
        let psnr = p.psnr_vs_report.filter(|v| v.is_finite()).map(|v| v.to_string()).unwrap_or_default();
        for t in [&p.traffic_immediate, &p.traffic_tiled] {
            for a in &t.per_attachment {
                let cells = [
                    field(&p.preset),
                    field(&t.model),
                    t.tile_bits.map(|b| b.to_string()).unwrap_or_default(),
                    t.fits_tile.to_string(),
                    field(&a.name),
                    field(&a.format),
                    a.bits_per_pixel.to_string(),
                    a.transient.to_string(),
                    a.allocation_bytes.to_string(),
                    a.clear_bytes.to_string(),
                    a.load_bytes.to_string(),
                    a.store_bytes.to_string(),
                    a.write_bytes.to_string(),
                    a.read_bytes.to_string(),
                    a.blend_bytes.to_string(),
                    a.total_bytes.to_string(),
                    t.total_bytes.to_string(),
                    t.mib_per_s_at_60.to_string(),
                    p.gpu_ms_total().to_string(),
                    psnr.clone(),
                ];
                out.push_str(&cells.join(","));
                out.push('\n');
            }
        }
    }
    out
}

/// The profiles as a JSON array (the serde form of [`PresetProfile`]; `gpu_ms` is an array
/// of `[pass, ms]` pairs; non-finite numbers become `null`).
pub fn json(profiles: &[PresetProfile]) -> serde_json::Value {
    serde_json::to_value(profiles).unwrap_or(serde_json::Value::Null)
}

/// Writes an SVG bar chart to `path`: per preset two bars, immediate and tiled, each the
/// bytes per frame in MiB stacked by attachment, with a legend of the attachments.
pub fn svg_chart(profiles: &[PresetProfile], path: &Path) -> Result<(), String> {
    if profiles.is_empty() {
        return Err("no profiles to chart".into());
    }
    const MIB: f64 = KIB * KIB;
    // Bars: (label, traffic); a gap after each preset's pair.
    let mut bars: Vec<Option<(String, &Traffic)>> = Vec::new();
    for p in profiles {
        bars.push(Some((format!("{} immediate", p.preset), &p.traffic_immediate)));
        let tile = p.traffic_tiled.tile_bits.map_or(String::new(), |b| format!(" {b}"));
        let spilled = if p.traffic_tiled.fits_tile { "" } else { " spilled" };
        bars.push(Some((format!("{} tiled{tile}{spilled}", p.preset), &p.traffic_tiled)));
        bars.push(None);
    }
    bars.pop();
    // Attachments in order of first appearance, for the stacking and the legend.
    let mut names: Vec<&str> = Vec::new();
    for (_, t) in bars.iter().flatten() {
        for a in &t.per_attachment {
            if !names.contains(&a.name.as_str()) {
                names.push(&a.name);
            }
        }
    }
    let max_mib = bars.iter().flatten().map(|(_, t)| t.total_bytes as f64 / MIB).fold(0.0, f64::max);
    let y_max = if max_mib > 0.0 && max_mib.is_finite() { max_mib * 1.15 } else { 1.0 };
    let decimals = (2.0 - y_max.log10().floor()).clamp(0.0, 8.0) as usize;

    let width = (120 * bars.len() as u32 + 200).clamp(640, 4000);
    let root = SVGBackend::new(path, (width, 540)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| format!("chart {}: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Memory traffic per frame, stacked by attachment", ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((0..bars.len() as i32).into_segmented(), 0.0..y_max)
        .map_err(|e| err(&e))?;
    let label_of = |v: &SegmentValue<i32>| match v {
        SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => usize::try_from(*i)
            .ok()
            .and_then(|i| bars.get(i))
            .and_then(|b| b.as_ref())
            .map_or(String::new(), |(label, _)| label.clone()),
        SegmentValue::Last => String::new(),
    };
    let y_fmt = |v: &f64| format!("{v:.decimals$}");
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(WHITE)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_labels(bars.len() + 1)
        .x_label_formatter(&label_of)
        .y_label_formatter(&y_fmt)
        .x_desc("preset and model (a spilled tile counts as immediate)")
        .y_desc("MiB per frame")
        .draw()
        .map_err(|e| err(&e))?;

    let mut bottoms = vec![0.0f64; bars.len()];
    for (n, name) in names.iter().enumerate() {
        let color = Palette99::pick(n).to_rgba();
        let mut rects = Vec::new();
        for (i, bar) in bars.iter().enumerate() {
            let Some((_, t)) = bar else { continue };
            let Some(a) = t.attachment(name) else { continue };
            if a.total_bytes == 0 {
                continue;
            }
            let (x, bottom) = (i as i32, bottoms[i]);
            let top = bottom + a.total_bytes as f64 / MIB;
            bottoms[i] = top;
            let mut r =
                Rectangle::new([(SegmentValue::Exact(x), bottom), (SegmentValue::Exact(x + 1), top)], color.filled());
            r.set_margin(0, 0, 8, 8);
            rects.push(r);
        }
        chart
            .draw_series(rects)
            .map_err(|e| err(&e))?
            .label(*name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 12, y + 6)], color.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::traffic::tests::plan;
    use crate::profile::traffic::{estimate, FrameCounts, Model};
    use crate::render::{Preset, RendererKind};

    /// A plausible 1920×1080 frame: 1.8 M covered pixels, some overdraw, a few lights.
    const COUNTS: FrameCounts = FrameCounts {
        pixels: 1920 * 1080,
        geometry_fragments: 2_500_000,
        geometry_pixels: 1_800_000,
        ambient_fragments: 1_800_000,
        light_fragments: 4_000_000,
        mark_fragments: 6_000_000,
        resolve_fragments: 1920 * 1080,
        forward_fragments: 2_200_000,
        light_list_entries: 0,
    };

    fn profiles() -> Vec<PresetProfile> {
        let mut out: Vec<PresetProfile> = Preset::ALL
            .iter()
            .map(|&preset| {
                let p = plan(RendererKind::Deferred, preset);
                PresetProfile {
                    preset: preset.name().into(),
                    traffic_immediate: estimate(&p, 1920, 1080, &COUNTS, Model::Immediate, false),
                    traffic_tiled: estimate(&p, 1920, 1080, &COUNTS, Model::TILED, false),
                    gpu_ms: vec![("geometry".into(), 0.25), ("lighting".into(), 0.5), ("resolve".into(), 0.125)],
                    psnr_vs_report: if preset == Preset::Report { Some(f64::INFINITY) } else { Some(48.5) },
                }
            })
            .collect();
        let f = plan(RendererKind::Forward, Preset::Compact);
        out.push(PresetProfile {
            preset: "forward".into(),
            traffic_immediate: estimate(&f, 1920, 1080, &COUNTS, Model::Immediate, false),
            traffic_tiled: estimate(&f, 1920, 1080, &COUNTS, Model::TILED, false),
            gpu_ms: vec![],
            psnr_vs_report: None,
        });
        out
    }

    #[test]
    fn human_units() {
        assert_eq!(human_bytes(0.0), "0 B");
        assert_eq!(human_bytes(1023.0), "1023 B");
        assert_eq!(human_bytes(1536.0), "1.50 KiB");
        assert_eq!(human_bytes(3.0 * 1024.0 * 1024.0), "3.00 MiB");
        assert_eq!(human_bytes(5.0 * 1024f64.powi(3)), "5.00 GiB");
        assert_eq!(human_rate(2.0), "2.00 MiB/s");
    }

    #[test]
    fn table_names_every_attachment() {
        let ps = profiles();
        let text = table(&ps);
        for p in &ps {
            assert!(text.contains(&format!("{}:", p.preset)), "{text}");
            for a in &p.traffic_immediate.per_attachment {
                assert!(text.contains(&a.name), "{} missing:\n{text}", a.name);
            }
        }
        assert!(text.contains("spills 128-bit tile") && text.contains("fits 128-bit tile"), "{text}");
        assert!(text.contains("geometry 0.250") && text.contains("48.50 dB") && text.contains("identical"), "{text}");
        // 1920×1080 RGBA8 output: 7.91 MiB allocated.
        assert!(text.contains("7.91 MiB"), "{text}");
        // Columns are aligned: every row of a block is as long as its header or shorter.
        let block: Vec<&str> = text.lines().skip(1).take(6).collect();
        let header = block[0];
        assert!(header.trim_start().starts_with("attachment"));
        assert_eq!(header.find("tiled@60fps").map(|i| i + "tiled@60fps".len()), block.iter().map(|l| l.len()).max());
    }

    #[test]
    fn csv_parses_back() {
        let ps = profiles();
        let text = csv(&ps);
        let columns = CSV_HEADER.split(',').count();
        assert_eq!(columns, 20);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(CSV_HEADER));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        let expected: usize = ps.iter().map(|p| 2 * p.traffic_immediate.per_attachment.len()).sum();
        assert_eq!(rows.len(), expected);
        for r in &rows {
            assert_eq!(r.len(), columns, "{r:?}");
            let total: u64 = r[15].parse().unwrap();
            let parts: u64 = r[9..15].iter().map(|v| v.parse::<u64>().unwrap()).sum();
            assert_eq!(total, parts);
        }
        let compact_output_tiled =
            rows.iter().find(|r| r[0] == "compact" && r[1] == "tiled" && r[4] == "output").unwrap();
        assert_eq!(compact_output_tiled[2], "128");
        assert_eq!(compact_output_tiled[15], (1920u64 * 1080 * 4).to_string());
        assert_eq!(field("a,\"b\""), "\"a,\"\"b\"\"\"");
    }

    #[test]
    fn json_round_trips() {
        let ps = profiles();
        let v = json(&ps);
        assert_eq!(v.as_array().map(Vec::len), Some(ps.len()));
        assert_eq!(v[0]["preset"], "compact");
        assert_eq!(v[0]["traffic_tiled"]["fits_tile"], true);
        assert_eq!(v[0]["gpu_ms"][1][0], "lighting");
        // The report's infinite PSNR is written as null.
        assert!(v[2]["psnr_vs_report"].is_null());
        let back: Vec<PresetProfile> = serde_json::from_value(v).unwrap();
        assert_eq!(back[0], ps[0]);
    }

    #[test]
    fn svg_is_written() {
        let path = std::env::temp_dir().join(format!("vkdefer-profile-{}.svg", std::process::id()));
        svg_chart(&profiles(), &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert!(svg.contains("<svg"));
        assert!(svg.contains("MiB per frame") && svg.contains("gbuffer.position") && svg.contains("compact tiled 128"));
        assert!(svg_chart(&[], &path).is_err());
        assert!(svg_chart(&profiles(), Path::new("/nonexistent/dir/chart.svg")).is_err());
    }
}
