//! The report of `vkdefer profile`: one [`PresetProfile`] per G-buffer preset, as an aligned
//! table for people ([`table`]), CSV and JSON for scripts ([`csv`], [`json`]) and an SVG bar
//! chart ([`svg_chart`]).
//!
//! Units: the table uses human units (B, KiB, MiB, GiB, powers of 1024); CSV and JSON use
//! machine units (bytes, MiB/s at 60 frames per second, milliseconds, decibels).

use super::svg::{self, Anchor, LegendEntry, Svg};
use super::traffic::{AttachmentTraffic, Traffic};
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
    /// The first frame's traffic where it differs from the steady frame's above (it renders
    /// every shadow map; later frames keep those of lights that did not move).
    #[serde(default)]
    pub first_frame: Option<FrameTraffic>,
}

/// The traffic of one frame under both models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameTraffic {
    pub traffic_immediate: Traffic,
    pub traffic_tiled: Traffic,
}

impl PresetProfile {
    /// (frame name, immediate, tiled): the steady frame, then the first where it differs.
    pub fn frames(&self) -> Vec<(&'static str, &Traffic, &Traffic)> {
        let mut v = vec![("steady", &self.traffic_immediate, &self.traffic_tiled)];
        if let Some(f) = &self.first_frame {
            v.push(("first", &f.traffic_immediate, &f.traffic_tiled));
        }
        v
    }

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
        out.push_str(&preset_table(p));
    }
    let mut rows = vec![[
        "preset",
        "G-buffer bits/px",
        "tile",
        "immediate/frame",
        "G-buffer immediate",
        "tiled/frame",
        "immediate@60fps",
        "tiled@60fps",
        "GPU ms",
        "PSNR vs report",
    ]
    .map(String::from)
    .to_vec()];
    for p in profiles {
        for (frame, imm, tiled) in p.frames() {
            let steady = frame == "steady";
            rows.push(vec![
                if steady { p.preset.clone() } else { format!("{} (first frame)", p.preset) },
                imm.gbuffer_bits_per_pixel.to_string(),
                tile_text(tiled),
                human_bytes(imm.total_bytes as f64),
                format!("{} ({})", human_bytes(imm.gbuffer_bytes as f64), share_text(imm)),
                human_bytes(tiled.total_bytes as f64),
                human_rate(imm.mib_per_s_at_60),
                human_rate(tiled.mib_per_s_at_60),
                if p.gpu_ms.is_empty() || !steady { "-".into() } else { format!("{:.3}", p.gpu_ms_total()) },
                if steady { psnr_text(p.psnr_vs_report) } else { "-".into() },
            ]);
        }
    }
    out.push_str("summary\n");
    out.push_str(&columns(&rows, 1, "  "));
    out
}

/// One preset's section of [`table`]: the G-buffer's share, then a row per attachment,
/// then the GPU time per pass and the PSNR.
fn preset_table(p: &PresetProfile) -> String {
    let mut out = String::new();
    let imm = &p.traffic_immediate;
    let tiled = &p.traffic_tiled;
    out.push_str(&format!(
        "{}: G-buffer {} bits/pixel, tiled model {}\n",
        p.preset,
        imm.gbuffer_bits_per_pixel,
        tile_text(tiled)
    ));
    out.push_str(&format!(
        "  G-buffer attachments {} of {} per frame immediate ({}), {} of {} tiled\n",
        human_bytes(imm.gbuffer_bytes as f64),
        human_bytes(imm.total_bytes as f64),
        share_text(imm),
        human_bytes(tiled.gbuffer_bytes as f64),
        human_bytes(tiled.total_bytes as f64),
    ));
    if let Some(f) = &p.first_frame {
        out.push_str(&format!(
            "  first frame (every shadow map rendered): {} immediate, {} tiled; the rows below are the steady frame\n",
            human_bytes(f.traffic_immediate.total_bytes as f64),
            human_bytes(f.traffic_tiled.total_bytes as f64),
        ));
    }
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
    out
}

/// The G-buffer attachments' share of the frame's bytes, in percent.
fn share_text(t: &Traffic) -> String {
    if t.total_bytes == 0 {
        return "-".into();
    }
    format!("{:.1}%", 100.0 * t.gbuffer_bytes as f64 / t.total_bytes as f64)
}

/// The CSV header of [`csv`].
pub const CSV_HEADER: &str = "preset,frame,model,tile_bits,fits_tile,attachment,format,bits_per_pixel,transient,\
allocation_bytes,clear_bytes,load_bytes,store_bytes,write_bytes,read_bytes,blend_bytes,total_bytes,\
frame_total_bytes,frame_gbuffer_bytes,frame_mib_per_s_at_60,gpu_ms_total,psnr_vs_report";

/// Quotes a CSV field that needs it (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// CSV with a header ([`CSV_HEADER`]) and one row per preset × frame (`steady`, and `first`
/// where it differs) × model × attachment, in
/// machine units: bytes per frame, MiB/s at 60 fps, milliseconds (sum of the per-pass
/// medians), dB. Empty fields: no tile budget (immediate), PSNR not measured or infinite.
pub fn csv(profiles: &[PresetProfile]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for p in profiles {
        let psnr = p.psnr_vs_report.filter(|v| v.is_finite()).map(|v| v.to_string()).unwrap_or_default();
        for (frame, imm, tiled) in p.frames() {
            for t in [imm, tiled] {
                for a in &t.per_attachment {
                    let cells = [
                        field(&p.preset),
                        frame.to_string(),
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
                        t.gbuffer_bytes.to_string(),
                        t.mib_per_s_at_60.to_string(),
                        p.gpu_ms_total().to_string(),
                        psnr.clone(),
                    ];
                    out.push_str(&cells.join(","));
                    out.push('\n');
                }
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

/// The colour ramp (dark, light) of an attachment class: G-buffer targets blue, depth grey,
/// accumulation orange, the SSAO chain green, the bloom chain purple, the shadow atlas teal,
/// the output (and the LDR image FXAA reads) red, anything else brown; the index orders the
/// classes in the chart's stacks.
fn attachment_family(name: &str) -> (usize, [u8; 3], [u8; 3]) {
    if name.starts_with("gbuffer.") {
        (0, [0x08, 0x30, 0x6b], [0x9e, 0xca, 0xe1])
    } else if name.starts_with("depth") {
        (1, [0x40, 0x40, 0x40], [0xb0, 0xb0, 0xb0])
    } else if name.starts_with("accum") {
        (2, [0xa6, 0x36, 0x03], [0xfd, 0xae, 0x6b])
    } else if name == "ao" || name.starts_with("ao.") {
        (3, [0x00, 0x44, 0x1b], [0x74, 0xc4, 0x76])
    } else if name.starts_with("bloom") {
        (4, [0x3f, 0x00, 0x7d], [0xbc, 0xbd, 0xdc])
    } else if name.starts_with("shadow") {
        (5, [0x01, 0x46, 0x36], [0x67, 0xa9, 0xcf])
    } else if name == "output" || name == "ldr" {
        (6, [0x99, 0x00, 0x0d], [0xfb, 0x6a, 0x4a])
    } else {
        (7, [0x8c, 0x6d, 0x31], [0xe7, 0xba, 0x52])
    }
}

/// One colour per attachment name: a shade of its class's ramp, no two alike.
pub fn attachment_colors(names: &[&str]) -> Vec<String> {
    names
        .iter()
        .map(|n| {
            let (family, dark, light) = attachment_family(n);
            let members: Vec<&&str> = names.iter().filter(|m| attachment_family(m).0 == family).collect();
            let i = members.iter().position(|m| *m == n).unwrap_or(0);
            let t = if members.len() > 1 { i as f64 / (members.len() - 1) as f64 } else { 0.4 };
            let c: Vec<u8> =
                (0..3).map(|k| (dark[k] as f64 + (light[k] as f64 - dark[k] as f64) * t).round() as u8).collect();
            format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
        })
        .collect()
}

/// Colours of the passes and of the sweep's methods (qualitative; none is on an attachment ramp).
const CATEGORICAL: [&str; 12] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
    "#393b79", "#637939",
];

const LEFT: f64 = 92.0;
const LABEL_FONT: f64 = 13.0;

/// A y axis from 0 with round ticks: (top value, ticks).
fn y_axis(max: f64) -> (f64, Vec<f64>) {
    let max = if max > 0.0 && max.is_finite() { max } else { 1.0 };
    let mut ticks = svg::nice_ticks(0.0, max * 1.05, 5);
    let step = if ticks.len() > 1 { ticks[1] - ticks[0] } else { max };
    while ticks.last().is_some_and(|t| *t < max * 1.05) {
        let next = ticks.last().copied().unwrap_or(0.0) + step;
        ticks.push(next);
    }
    (ticks.last().copied().unwrap_or(max), ticks)
}

/// Draws a value axis on the left of a plot box: grid lines, tick labels, a vertical title.
fn draw_y_axis(s: &mut Svg, plot: svg::Rect, ticks: &[f64], top: f64, title: &str) {
    let step = if ticks.len() > 1 { ticks[1] - ticks[0] } else { 1.0 };
    for &t in ticks {
        let y = plot.y1 - (t / top) * (plot.y1 - plot.y0);
        s.line("grid", (plot.x0, y), (plot.x1, y), "#e0e0e0", 1.0);
        s.text("tick", plot.x0 - 8.0, y, 12.0, Anchor::End, false, &svg::tick_label(t, step));
    }
    s.line("axis", (plot.x0, plot.y0), (plot.x0, plot.y1), "#000000", 1.0);
    s.line("axis", (plot.x0, plot.y1), (plot.x1, plot.y1), "#000000", 1.0);
    s.text("axis-title", 18.0, (plot.y0 + plot.y1) / 2.0, 14.0, Anchor::Middle, true, title);
}

/// The profile chart as SVG text: a top panel with, per preset, two bars (immediate and
/// tiled bytes per frame, stacked by attachment, coloured by attachment class) and a bottom
/// panel with each preset's median GPU ms stacked by pass; each panel's legend to its right,
/// outside the plot; x labels on separate lines (model, "spilled", preset).
pub fn chart_svg(profiles: &[PresetProfile]) -> String {
    const MIB: f64 = KIB * KIB;
    let (mut names, passes) = first_appearance(profiles);
    // Stacked by class (the G-buffer at the bottom, then depth, accumulation, SSAO, bloom,
    // shadow and output), so each class reads as one block.
    names.sort_by_key(|n| attachment_family(n).0);
    let colors = attachment_colors(&names);
    let pass_color = |pass: &str| CATEGORICAL[passes.iter().position(|p| *p == pass).unwrap_or(0) % CATEGORICAL.len()];
    let model_label = |t: &Traffic| match t.tile_bits {
        Some(b) => format!("tiled {b}"),
        None => "immediate".to_string(),
    };
    // Bar width: the widest of its labels, and half its preset's name.
    let mut bar_w: f64 = 64.0;
    for p in profiles {
        bar_w = bar_w.max(svg::text_width(&model_label(&p.traffic_tiled), LABEL_FONT) + 14.0);
        bar_w = bar_w.max(svg::text_width(&p.preset, 14.0) / 2.0 + 8.0);
    }
    let (inner_gap, group_gap) = (6.0, 32.0);
    let group_w = 2.0 * bar_w + inner_gap;
    let plot_w = profiles.len() as f64 * (group_w + group_gap) + group_gap;
    let group_x = |i: usize| LEFT + group_gap + i as f64 * (group_w + group_gap);

    let traffic_entries: Vec<LegendEntry> = names
        .iter()
        .zip(&colors)
        .map(|(n, c)| LegendEntry { color: c.clone(), text: n.to_string(), line: false })
        .collect();
    let pass_entries: Vec<LegendEntry> =
        passes.iter().map(|p| LegendEntry { color: pass_color(p).into(), text: p.to_string(), line: false }).collect();
    let (title1, title2) = ("attachment", "pass");
    let legend_w = svg::legend_width(title1, &traffic_entries).max(svg::legend_width(title2, &pass_entries));
    let legend_x = LEFT + plot_w + 28.0;
    let width = legend_x + legend_w + 16.0;
    let top1 = 56.0;
    let h1 = svg::legend_height(traffic_entries.len()).max(300.0);
    let labels_h = 66.0;
    let top2 = top1 + h1 + labels_h + 48.0;
    let h2 = svg::legend_height(pass_entries.len()).max(220.0);
    let height = top2 + h2 + 40.0;

    let mut s = Svg::new(width, height);
    s.text("caption", width / 2.0, 22.0, 20.0, Anchor::Middle, false, "Memory traffic per frame and GPU time per pass");

    // Panel 1: bytes per frame.
    let plot1 = svg::Rect { x0: LEFT, y0: top1, x1: LEFT + plot_w, y1: top1 + h1 };
    s.rect("plot", plot1.x0, plot1.y0, plot_w, h1, "#fcfcfc", None);
    let max_mib = profiles
        .iter()
        .flat_map(|p| [&p.traffic_immediate, &p.traffic_tiled])
        .map(|t| t.total_bytes as f64 / MIB)
        .fold(0.0, f64::max);
    let (top, ticks) = y_axis(max_mib);
    draw_y_axis(&mut s, plot1, &ticks, top, "MiB per frame");
    let y_of = |v: f64, plot: &svg::Rect, top: f64| plot.y1 - (v / top) * (plot.y1 - plot.y0);
    for (i, p) in profiles.iter().enumerate() {
        for (k, t) in [&p.traffic_immediate, &p.traffic_tiled].into_iter().enumerate() {
            let x = group_x(i) + k as f64 * (bar_w + inner_gap);
            let mut bottom = 0.0;
            for a in &t.per_attachment {
                if a.total_bytes == 0 {
                    continue;
                }
                let v = a.total_bytes as f64 / MIB;
                let color = names.iter().position(|n| *n == a.name).map_or("#000000", |j| colors[j].as_str());
                let (y0, y1) = (y_of(bottom + v, &plot1, top), y_of(bottom, &plot1, top));
                s.rect("bar", x, y0, bar_w, y1 - y0, color, None);
                bottom += v;
            }
            let cx = x + bar_w / 2.0;
            s.text("label", cx, plot1.y1 + 14.0, LABEL_FONT, Anchor::Middle, false, &model_label(t));
            if k == 1 && !t.fits_tile && t.tile_bits.is_some() {
                s.text("label", cx, plot1.y1 + 30.0, 12.0, Anchor::Middle, false, "spilled");
            }
        }
        let cx = group_x(i) + group_w / 2.0;
        s.text("label", cx, plot1.y1 + 50.0, 14.0, Anchor::Middle, false, &p.preset);
    }
    s.text(
        "axis-title",
        LEFT + plot_w / 2.0,
        plot1.y1 + labels_h + 4.0,
        13.0,
        Anchor::Middle,
        false,
        "preset and model (a spilled tile counts as immediate)",
    );
    svg::legend(&mut s, legend_x, top1, title1, &traffic_entries);

    // Panel 2: GPU ms per pass.
    s.text("caption", LEFT + plot_w / 2.0, top2 - 20.0, 16.0, Anchor::Middle, false, "GPU time per pass (median)");
    let plot2 = svg::Rect { x0: LEFT, y0: top2, x1: LEFT + plot_w, y1: top2 + h2 };
    let bar_x = |i: usize| group_x(i) + (group_w - bar_w) / 2.0;
    time_panel(&mut s, profiles, plot2, bar_w, &bar_x, &pass_color);
    svg::legend(&mut s, legend_x, top2, title2, &pass_entries);
    s.finish()
}

/// The attachments and the passes of `profiles`, in order of first appearance.
fn first_appearance(profiles: &[PresetProfile]) -> (Vec<&str>, Vec<&str>) {
    let mut names: Vec<&str> = Vec::new();
    let mut passes: Vec<&str> = Vec::new();
    for p in profiles {
        for t in [&p.traffic_immediate, &p.traffic_tiled] {
            for a in &t.per_attachment {
                if !names.contains(&a.name.as_str()) {
                    names.push(&a.name);
                }
            }
        }
        for (pass, _) in &p.gpu_ms {
            if !passes.contains(&pass.as_str()) {
                passes.push(pass);
            }
        }
    }
    (names, passes)
}

/// The chart's second panel in `plot`: each preset's GPU time per pass, stacked, in a bar of
/// `bar_w` at `bar_x(preset)`.
fn time_panel(
    s: &mut Svg,
    profiles: &[PresetProfile],
    plot2: svg::Rect,
    bar_w: f64,
    bar_x: &dyn Fn(usize) -> f64,
    pass_color: &dyn Fn(&str) -> &'static str,
) {
    let y_of = |v: f64, plot: &svg::Rect, top: f64| plot.y1 - (v / top) * (plot.y1 - plot.y0);
    s.rect("plot", plot2.x0, plot2.y0, plot2.x1 - plot2.x0, plot2.y1 - plot2.y0, "#fcfcfc", None);
    let max_ms = profiles.iter().map(PresetProfile::gpu_ms_total).fold(0.0, f64::max);
    let (top, ticks) = y_axis(max_ms);
    draw_y_axis(s, plot2, &ticks, top, "GPU ms");
    for (i, p) in profiles.iter().enumerate() {
        let x = bar_x(i);
        let mut bottom = 0.0;
        for (pass, ms) in &p.gpu_ms {
            let (y0, y1) = (y_of(bottom + ms, &plot2, top), y_of(bottom, &plot2, top));
            s.rect("bar", x, y0, bar_w, y1 - y0, pass_color(pass), None);
            bottom += ms;
        }
        let cx = x + bar_w / 2.0;
        let total = if p.gpu_ms.is_empty() { "not timed".to_string() } else { format!("{bottom:.2} ms") };
        s.text("value", cx, y_of(bottom, &plot2, top) - 10.0, 12.0, Anchor::Middle, false, &total);
        s.text("label", cx, plot2.y1 + 14.0, 14.0, Anchor::Middle, false, &p.preset);
    }
}

/// Writes [`chart_svg`] to `path`.
pub fn svg_chart(profiles: &[PresetProfile], path: &Path) -> Result<(), String> {
    if profiles.is_empty() {
        return Err("no profiles to chart".into());
    }
    std::fs::write(path, chart_svg(profiles)).map_err(|e| format!("chart {}: {e}", path.display()))
}

/// The G-buffer trade-off as SVG text: for each preset with a finite PSNR against `report`,
/// its bytes per frame (immediate model) across and that PSNR up, a labelled point; `report`
/// itself (the reference, infinite PSNR) is named under the plot with its bytes.
pub fn tradeoff_svg(title: &str, profiles: &[PresetProfile]) -> String {
    const MIB: f64 = KIB * KIB;
    let points: Vec<(&str, f64, f64)> = profiles
        .iter()
        .filter_map(|p| {
            let psnr = p.psnr_vs_report.filter(|v| v.is_finite())?;
            Some((p.preset.as_str(), p.traffic_immediate.total_bytes as f64 / MIB, psnr))
        })
        .collect();
    let (plot_w, plot_h, top): (f64, f64, f64) = (560.0, 360.0, 56.0);
    let x_hi = points.iter().map(|p| p.1).fold(1.0, f64::max) * 1.15;
    let (y_lo, y_hi) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.2), hi.max(p.2)));
    let (y_lo, y_hi) = if y_lo.is_finite() { ((y_lo - 3.0).floor(), (y_hi + 3.0).ceil()) } else { (30.0, 60.0) };
    let plot = svg::Rect { x0: LEFT, y0: top, x1: LEFT + plot_w, y1: top + plot_h };
    let xs = |v: f64| plot.x0 + v / x_hi * plot_w;
    let ys = |v: f64| plot.y1 - (v - y_lo) / (y_hi - y_lo) * plot_h;
    let mut s = Svg::new(LEFT + plot_w + 40.0, top + plot_h + 90.0);
    s.text("caption", (LEFT + plot_w) / 2.0, 22.0, 20.0, Anchor::Middle, false, title);
    s.rect("plot", plot.x0, plot.y0, plot_w, plot_h, "#fcfcfc", None);
    let x_ticks = svg::nice_ticks(0.0, x_hi, 6);
    let x_step = x_ticks.get(1).map_or(1.0, |t| t - x_ticks[0]);
    for t in x_ticks {
        let x = xs(t);
        s.line("grid", (x, plot.y0), (x, plot.y1), "#e0e0e0", 1.0);
        s.text("tick", x, plot.y1 + 14.0, 12.0, Anchor::Middle, false, &svg::tick_label(t, x_step));
    }
    for t in svg::nice_ticks(y_lo, y_hi, 6) {
        let y = ys(t);
        s.line("grid", (plot.x0, y), (plot.x1, y), "#e0e0e0", 1.0);
        s.text("tick", plot.x0 - 8.0, y, 12.0, Anchor::End, false, &svg::tick_label(t, 1.0));
    }
    s.line("axis", (plot.x0, plot.y0), (plot.x0, plot.y1), "#000000", 1.0);
    s.line("axis", (plot.x0, plot.y1), (plot.x1, plot.y1), "#000000", 1.0);
    s.text("axis-title", 18.0, (plot.y0 + plot.y1) / 2.0, 14.0, Anchor::Middle, true, "PSNR vs report (dB)");
    let x_title = "MiB moved per frame (immediate model)";
    s.text("axis-title", plot.x0 + plot_w / 2.0, plot.y1 + 40.0, 14.0, Anchor::Middle, false, x_title);
    // Labels beside their points, moved down a line while they would touch an earlier one.
    let mut placed: Vec<svg::Rect> = Vec::new();
    for (i, (name, mib, psnr)) in points.iter().enumerate() {
        let (x, y) = (xs(*mib), ys(*psnr));
        let color = CATEGORICAL[i % CATEGORICAL.len()];
        s.circle("point", (x, y), 5.0, color);
        let label = format!("{name} {psnr:.1} dB");
        let mut ly = y - 8.0;
        let mut b = svg::text_box(&label, x + 9.0, ly, 12.0, Anchor::Start, false);
        while placed.iter().any(|p| p.overlaps(&b)) {
            ly += 15.0;
            b = svg::text_box(&label, x + 9.0, ly, 12.0, Anchor::Start, false);
        }
        placed.push(b);
        s.text("point-label", x + 9.0, ly, 12.0, Anchor::Start, false, &label);
    }
    if let Some(r) = profiles.iter().find(|p| p.psnr_vs_report.is_some_and(|v| v.is_infinite())) {
        let mib = r.traffic_immediate.total_bytes as f64 / MIB;
        let note = format!("{}: the reference, {mib:.1} MiB per frame", r.preset);
        s.text("note", plot.x0, plot.y1 + 66.0, 12.0, Anchor::Start, false, &note);
    }
    s.finish()
}

/// The `bench --sweep` chart as SVG text: median GPU frame time against light count, log-log,
/// one line per method (`series`: method, (lights, ms) points), the legend right of the plot.
pub fn sweep_svg(title: &str, series: &[(String, Vec<(f64, f64)>)]) -> String {
    let entries: Vec<LegendEntry> = series
        .iter()
        .enumerate()
        .map(|(i, (m, _))| LegendEntry {
            color: CATEGORICAL[i % CATEGORICAL.len()].into(),
            text: m.clone(),
            line: true,
        })
        .collect();
    let pts = || series.iter().flat_map(|(_, p)| p.iter());
    let x_hi = pts().map(|p| p.0).fold(2.0, f64::max) * 1.2;
    let y_hi = pts().map(|p| p.1).fold(1.0, f64::max) * 1.5;
    let y_lo = pts().map(|p| p.1).fold(f64::INFINITY, f64::min).min(1.0).max(1e-3) * 0.8;
    let (x_lo, plot_w, plot_h, top): (f64, f64, f64, f64) = (1.0, 640.0, 400.0, 56.0);
    let legend_x = LEFT + plot_w + 28.0;
    let width = legend_x + svg::legend_width("method", &entries) + 16.0;
    let height = top + plot_h.max(svg::legend_height(entries.len())) + 70.0;
    let plot = svg::Rect { x0: LEFT, y0: top, x1: LEFT + plot_w, y1: top + plot_h };
    let xs = |v: f64| plot.x0 + (v.max(x_lo).ln() - x_lo.ln()) / (x_hi.ln() - x_lo.ln()) * plot_w;
    let ys = |v: f64| plot.y1 - (v.max(y_lo).ln() - y_lo.ln()) / (y_hi.ln() - y_lo.ln()) * plot_h;
    let mut s = Svg::new(width, height);
    s.text("caption", width / 2.0, 22.0, 20.0, Anchor::Middle, false, title);
    s.rect("plot", plot.x0, plot.y0, plot_w, plot_h, "#fcfcfc", None);
    // Tick labels that would touch the previous one are left out (the grid line stays).
    let mut last: Option<svg::Rect> = None;
    for t in svg::log_ticks(x_lo, x_hi) {
        let x = xs(t);
        s.line("grid", (x, plot.y0), (x, plot.y1), "#e0e0e0", 1.0);
        let label = svg::tick_label(t, 1.0);
        let b = svg::text_box(&label, x, plot.y1 + 14.0, 12.0, Anchor::Middle, false);
        if last.is_none_or(|l| l.x1 + 4.0 < b.x0) {
            s.text("tick", x, plot.y1 + 14.0, 12.0, Anchor::Middle, false, &label);
            last = Some(b);
        }
    }
    let mut last: Option<svg::Rect> = None;
    for t in svg::log_ticks(y_lo, y_hi) {
        let y = ys(t);
        s.line("grid", (plot.x0, y), (plot.x1, y), "#e0e0e0", 1.0);
        let label = svg::tick_label(t, t.min(1.0));
        let b = svg::text_box(&label, plot.x0 - 8.0, y, 12.0, Anchor::End, false);
        if last.is_none_or(|l| b.y1 + 2.0 < l.y0) {
            s.text("tick", plot.x0 - 8.0, y, 12.0, Anchor::End, false, &label);
            last = Some(b);
        }
    }
    s.line("axis", (plot.x0, plot.y0), (plot.x0, plot.y1), "#000000", 1.0);
    s.line("axis", (plot.x0, plot.y1), (plot.x1, plot.y1), "#000000", 1.0);
    s.text("axis-title", 18.0, (plot.y0 + plot.y1) / 2.0, 14.0, Anchor::Middle, true, "GPU ms per frame (log)");
    s.text(
        "axis-title",
        plot.x0 + plot_w / 2.0,
        plot.y1 + 40.0,
        14.0,
        Anchor::Middle,
        false,
        "lights in the scene (log)",
    );
    for ((_, points), e) in series.iter().zip(&entries) {
        let p: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (xs(x), ys(y))).collect();
        s.polyline("line", &p, &e.color, 2.0);
        for &q in &p {
            s.circle("point", q, 3.5, &e.color);
        }
    }
    svg::legend(&mut s, legend_x, top, "method", &entries);
    s.finish()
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
        ..FrameCounts::ZERO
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
                    first_frame: None,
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
            first_frame: None,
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
        // (After the preset's line and its G-buffer share line.)
        assert!(text.lines().nth(1).is_some_and(|l| l.contains("G-buffer attachments")), "{text}");
        let block: Vec<&str> = text.lines().skip(2).take(6).collect();
        let header = block[0];
        assert!(header.trim_start().starts_with("attachment"));
        assert_eq!(header.find("tiled@60fps").map(|i| i + "tiled@60fps".len()), block.iter().map(|l| l.len()).max());
    }

    #[test]
    fn csv_parses_back() {
        let ps = profiles();
        let text = csv(&ps);
        let columns = CSV_HEADER.split(',').count();
        assert_eq!(columns, 22);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(CSV_HEADER));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        let expected: usize = ps.iter().map(|p| 2 * p.traffic_immediate.per_attachment.len()).sum();
        assert_eq!(rows.len(), expected);
        for r in &rows {
            assert_eq!(r.len(), columns, "{r:?}");
            assert_eq!(r[1], "steady", "{r:?}");
            let total: u64 = r[16].parse().unwrap();
            let parts: u64 = r[10..16].iter().map(|v| v.parse::<u64>().unwrap()).sum();
            assert_eq!(total, parts);
        }
        let compact_output_tiled =
            rows.iter().find(|r| r[0] == "compact" && r[2] == "tiled" && r[5] == "output").unwrap();
        assert_eq!(compact_output_tiled[3], "128");
        assert_eq!(compact_output_tiled[16], (1920u64 * 1080 * 4).to_string());
        assert_eq!(field("a,\"b\""), "\"a,\"\"b\"\"\"");
    }

    #[test]
    fn tradeoff_chart_places_each_preset_by_bytes_and_psnr() {
        let ps = profiles();
        let chart = tradeoff_svg("trade-off", &ps);
        assert!(svg::layout_problems(&chart).is_empty(), "{:?}", svg::layout_problems(&chart));
        let texts: Vec<String> = svg::elements(&chart).into_iter().map(|e| e.text).collect();
        // Every preset but the reference (and the forward row, which has no PSNR) is a point.
        for p in ps.iter().filter(|p| p.psnr_vs_report.is_some_and(f64::is_finite)) {
            assert!(texts.iter().any(|t| *t == format!("{} 48.5 dB", p.preset)), "{}: {texts:?}", p.preset);
        }
        assert!(texts.iter().any(|t| t.starts_with("report: the reference")), "{texts:?}");
        assert_eq!(chart.matches("<circle").count(), Preset::ALL.len() - 1);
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
        let report = Preset::ALL.iter().position(|&p| p == Preset::Report).unwrap();
        assert!(v[report]["psnr_vs_report"].is_null());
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
        assert!(svg.contains("MiB per frame") && svg.contains("gbuffer.position") && svg.contains("tiled 128"));
        assert!(svg_chart(&[], &path).is_err());
        assert!(svg_chart(&profiles(), Path::new("/nonexistent/dir/chart.svg")).is_err());
    }

    /// The profile chart and the sweep chart read cleanly: legends outside the plots, no
    /// two labels overlapping, every legend colour distinct, attachments coloured by class.
    #[test]
    fn charts_have_no_overlaps() {
        let mut ps = profiles();
        // Long preset names like the profile's `compact+ssao` variants.
        ps[0].preset = "compact+ssao".into();
        let chart = chart_svg(&ps);
        let problems = svg::layout_problems(&chart);
        assert!(problems.is_empty(), "{problems:#?}");
        assert!(chart.contains("GPU time per pass") && chart.contains(">lighting<"));
        // The legend box lies right of every bar and of the plot.
        let els = svg::elements(&chart);
        let legend_x0 = els.iter().filter(|e| e.class == "legend").map(|e| e.rect.x0).fold(f64::MAX, f64::min);
        let bars_x1 =
            els.iter().filter(|e| e.class == "bar" || e.class == "plot").map(|e| e.rect.x1).fold(0.0, f64::max);
        assert!(legend_x0 > bars_x1, "legend at {legend_x0}, bars reach {bars_x1}");
        // Colour families: output red, G-buffer targets blue.
        let c = attachment_colors(&["gbuffer.position", "gbuffer.binormal", "output", "accum", "gbuffer.normal_map"]);
        let rgb =
            |s: &str| (0..3).map(|k| u8::from_str_radix(&s[1 + 2 * k..3 + 2 * k], 16).unwrap()).collect::<Vec<_>>();
        for g in [&c[0], &c[1], &c[4]] {
            let v = rgb(g);
            assert!(v[2] > v[0], "G-buffer colour {g} is not blue");
        }
        let out = rgb(&c[2]);
        assert!(out[0] > out[1] && out[0] > out[2], "output {} is not red", c[2]);
        let mut uniq = c.clone();
        uniq.sort();
        uniq.dedup();
        assert_eq!(uniq.len(), c.len());

        let series: Vec<(String, Vec<(f64, f64)>)> = ["stencil", "backface", "fullscreen", "forward"]
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let pts = [1.0, 4.0, 16.0, 64.0, 256.0, 1024.0]
                    .iter()
                    .map(|&l| (l, 0.5 + l * 0.01 * (i + 1) as f64))
                    .collect();
                (m.to_string(), pts)
            })
            .collect();
        let sweep = sweep_svg("GPU frame time against light count (1280x720, median)", &series);
        let problems = svg::layout_problems(&sweep);
        assert!(problems.is_empty(), "{problems:#?}");
        assert!(sweep.contains(">fullscreen<") && sweep.contains("polyline"));
    }
}
