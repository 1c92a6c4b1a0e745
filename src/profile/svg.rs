//! A small SVG writer for the profiler's charts, and a checker of their layout.
//!
//! The charts are laid out here rather than by a plotting crate so that every element's
//! box is known: each `<rect>` and `<text>` carries a `class` (`bar`, `legend`, `label`, …)
//! and its own coordinates, and [`layout_problems`] reads them back from the SVG text to
//! check that no legend box covers a bar and no two labels overlap.
//!
//! Text boxes are estimated, the same way when laying out and when checking: a glyph is
//! [`GLYPH_EM`] of the font size wide (generous for sans-serif digits and lower case),
//! a line is the font size tall; texts are centred vertically on their `y`
//! (`dominant-baseline="central"`).

use std::fmt::Write as _;

/// Estimated advance of one character, in em.
pub const GLYPH_EM: f64 = 0.6;

/// Estimated width of `s` at `size` px.
pub fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * GLYPH_EM * size
}

/// Horizontal anchor of a text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

impl Anchor {
    fn svg(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// An axis-aligned box: x0, y0, x1, y1 (x0 <= x1, y0 <= y1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    /// Whether the two boxes share area (touching edges do not count).
    pub fn overlaps(&self, o: &Rect) -> bool {
        const EPS: f64 = 0.01;
        self.x0 < o.x1 - EPS && o.x0 < self.x1 - EPS && self.y0 < o.y1 - EPS && o.y0 < self.y1 - EPS
    }
}

/// The box of a text at (x, y) (vertically centred), rotated by -90° about (x, y) when `vertical`.
pub fn text_box(s: &str, x: f64, y: f64, size: f64, anchor: Anchor, vertical: bool) -> Rect {
    let w = text_width(s, size);
    let (a, b) = match anchor {
        Anchor::Start => (0.0, w),
        Anchor::Middle => (-w / 2.0, w / 2.0),
        Anchor::End => (-w, 0.0),
    };
    if vertical {
        // Rotated -90°: the text runs upwards from (x, y).
        Rect { x0: x - size / 2.0, y0: y - b, x1: x + size / 2.0, y1: y - a }
    } else {
        Rect { x0: x + a, y0: y - size / 2.0, x1: x + b, y1: y + size / 2.0 }
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// An SVG document being written.
pub struct Svg {
    width: f64,
    height: f64,
    body: String,
}

impl Svg {
    pub fn new(width: f64, height: f64) -> Svg {
        let mut s = Svg { width, height, body: String::new() };
        s.rect("background", 0.0, 0.0, width, height, "#ffffff", None);
        s
    }

    /// A filled rectangle of class `class`, with an optional stroke colour.
    #[allow(clippy::too_many_arguments)]
    pub fn rect(&mut self, class: &str, x: f64, y: f64, w: f64, h: f64, fill: &str, stroke: Option<&str>) {
        let stroke = stroke.map_or(String::new(), |s| format!(r#" stroke="{s}" stroke-width="1""#));
        let _ = writeln!(
            self.body,
            r#"<rect class="{class}" x="{x:.2}" y="{y:.2}" width="{:.2}" height="{:.2}" fill="{fill}"{stroke}/>"#,
            w.max(0.0),
            h.max(0.0)
        );
    }

    pub fn line(&mut self, class: &str, (x1, y1): (f64, f64), (x2, y2): (f64, f64), stroke: &str, width: f64) {
        let _ = writeln!(
            self.body,
            r#"<line class="{class}" x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="{stroke}" stroke-width="{width}"/>"#
        );
    }

    pub fn polyline(&mut self, class: &str, points: &[(f64, f64)], stroke: &str, width: f64) {
        let pts: Vec<String> = points.iter().map(|(x, y)| format!("{x:.2},{y:.2}")).collect();
        let _ = writeln!(
            self.body,
            r#"<polyline class="{class}" points="{}" fill="none" stroke="{stroke}" stroke-width="{width}"/>"#,
            pts.join(" ")
        );
    }

    pub fn circle(&mut self, class: &str, (x, y): (f64, f64), r: f64, fill: &str) {
        let _ = writeln!(self.body, r#"<circle class="{class}" cx="{x:.2}" cy="{y:.2}" r="{r}" fill="{fill}"/>"#);
    }

    /// A text of class `class` centred vertically on `y`; `vertical` turns it -90° about (x, y).
    #[allow(clippy::too_many_arguments)]
    pub fn text(&mut self, class: &str, x: f64, y: f64, size: f64, anchor: Anchor, vertical: bool, s: &str) {
        let rotate = if vertical { format!(r#" transform="rotate(-90 {x:.2} {y:.2})""#) } else { String::new() };
        let _ = writeln!(
            self.body,
            r#"<text class="{class}" x="{x:.2}" y="{y:.2}" font-size="{size}" text-anchor="{}" dominant-baseline="central" font-family="sans-serif"{rotate}>{}</text>"#,
            anchor.svg(),
            escape(s)
        );
    }

    pub fn finish(self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n{}</svg>\n",
            self.body,
            w = self.width.ceil(),
            h = self.height.ceil()
        )
    }
}

/// Round tick values covering `lo..=hi`, about `n` of them (1, 2 or 5 times a power of ten apart).
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(hi > lo) || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// A tick label: no more decimals than the step needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 { 0 } else { (-step.log10().floor()) as usize };
    format!("{v:.decimals$}")
}

/// Log-scale ticks within `lo..=hi`: 1, 2 and 5 times powers of ten.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    if !(lo > 0.0 && hi > lo) {
        return out;
    }
    let mut p = 10f64.powf(lo.log10().floor());
    while p <= hi * 1.0001 {
        for m in [1.0, 2.0, 5.0] {
            let v = p * m;
            if v >= lo * 0.9999 && v <= hi * 1.0001 {
                out.push(v);
            }
        }
        p *= 10.0;
    }
    out
}

/// One legend entry: a swatch colour and its text; `line` draws a line swatch instead of a box.
pub struct LegendEntry {
    pub color: String,
    pub text: String,
    pub line: bool,
}

/// Legend row height and swatch size, px.
const LEGEND_ROW: f64 = 20.0;
const LEGEND_FONT: f64 = 13.0;

/// Width a legend of `entries` (and `title`) needs.
pub fn legend_width(title: &str, entries: &[LegendEntry]) -> f64 {
    let widest = entries.iter().map(|e| text_width(&e.text, LEGEND_FONT)).fold(text_width(title, 14.0), f64::max);
    widest + 44.0
}

/// Height a legend of `n` entries needs.
pub fn legend_height(n: usize) -> f64 {
    (n as f64 + 1.0) * LEGEND_ROW + 12.0
}

/// Draws a framed legend with its top-left corner at (x, y), outside any plot.
pub fn legend(svg: &mut Svg, x: f64, y: f64, title: &str, entries: &[LegendEntry]) {
    let w = legend_width(title, entries);
    svg.rect("legend", x, y, w, legend_height(entries.len()), "#ffffff", Some("#444444"));
    svg.text("legend-title", x + 8.0, y + 6.0 + LEGEND_ROW / 2.0, 14.0, Anchor::Start, false, title);
    for (i, e) in entries.iter().enumerate() {
        let cy = y + 6.0 + LEGEND_ROW * (i as f64 + 1.5);
        if e.line {
            svg.line("legend-swatch", (x + 8.0, cy), (x + 26.0, cy), &e.color, 2.5);
        } else {
            svg.rect("legend-swatch", x + 10.0, cy - 6.0, 14.0, 12.0, &e.color, None);
        }
        svg.text("legend", x + 32.0, cy, LEGEND_FONT, Anchor::Start, false, &e.text);
    }
}

/// An element read back from an SVG: its class, box and (for texts) content.
#[derive(Clone, Debug)]
pub struct Element {
    pub tag: String,
    pub class: String,
    pub rect: Rect,
    pub text: String,
    pub fill: String,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(tag[start..end].to_string())
}

fn num(tag: &str, name: &str) -> f64 {
    attr(tag, name).and_then(|v| v.parse().ok()).unwrap_or(0.0)
}

/// The `<rect>` and `<text>` elements of `svg` with their boxes, from their own attributes.
pub fn elements(svg: &str) -> Vec<Element> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find('<') {
        rest = &rest[i..];
        let end = rest.find('>').map_or(rest.len(), |e| e + 1);
        let tag = &rest[..end];
        let class = attr(tag, "class").unwrap_or_default();
        let fill = attr(tag, "fill").unwrap_or_default();
        if tag.starts_with("<rect") {
            let (x, y) = (num(tag, "x"), num(tag, "y"));
            let rect = Rect { x0: x, y0: y, x1: x + num(tag, "width"), y1: y + num(tag, "height") };
            out.push(Element { tag: "rect".into(), class, rect, text: String::new(), fill });
        } else if tag.starts_with("<text") {
            let close = rest.find("</text>").unwrap_or(end);
            let content = rest[end..close.max(end)]
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&amp;", "&");
            let anchor = match attr(tag, "text-anchor").as_deref() {
                Some("middle") => Anchor::Middle,
                Some("end") => Anchor::End,
                _ => Anchor::Start,
            };
            let vertical = attr(tag, "transform").is_some_and(|t| t.starts_with("rotate(-90"));
            let rect = text_box(&content, num(tag, "x"), num(tag, "y"), num(tag, "font-size"), anchor, vertical);
            out.push(Element { tag: "text".into(), class, rect, text: content, fill });
        }
        rest = &rest[end..];
    }
    out
}

/// What is wrong with a chart's layout: a legend box (frame or swatch) or legend text over a
/// bar or a plotted line's area, two texts overlapping, a text outside the image, or two
/// legend swatches of the same colour. Empty when the chart reads cleanly.
pub fn layout_problems(svg: &str) -> Vec<String> {
    let els = elements(svg);
    let mut problems = Vec::new();
    let (w, h) = els.iter().find(|e| e.class == "background").map_or((f64::MAX, f64::MAX), |b| (b.rect.x1, b.rect.y1));
    let bars: Vec<&Element> = els.iter().filter(|e| e.class == "bar" || e.class == "plot").collect();
    let legend: Vec<&Element> =
        els.iter().filter(|e| e.class.starts_with("legend") && (e.tag == "rect" || e.tag == "text")).collect();
    for l in &legend {
        for b in &bars {
            if l.rect.overlaps(&b.rect) {
                problems.push(format!("legend {} {:?} overlaps {} {:?}", l.tag, l.text, b.class, b.rect));
            }
        }
    }
    let texts: Vec<&Element> = els.iter().filter(|e| e.tag == "text" && !e.text.trim().is_empty()).collect();
    for (i, a) in texts.iter().enumerate() {
        if a.rect.x0 < 0.0 || a.rect.y0 < 0.0 || a.rect.x1 > w || a.rect.y1 > h {
            problems.push(format!("text {:?} {:?} leaves the image", a.text, a.rect));
        }
        for b in &texts[i + 1..] {
            if a.rect.overlaps(&b.rect) {
                problems.push(format!("text {:?} overlaps text {:?}", a.text, b.text));
            }
        }
    }
    let swatches: Vec<&Element> = els.iter().filter(|e| e.class == "legend-swatch" && e.tag == "rect").collect();
    for (i, a) in swatches.iter().enumerate() {
        if swatches[i + 1..].iter().any(|b| b.fill == a.fill) {
            problems.push(format!("two legend entries share the colour {}", a.fill));
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round() {
        assert_eq!(nice_ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(log_ticks(1.0, 120.0), vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]);
    }

    #[test]
    fn checker_finds_overlaps() {
        let mut s = Svg::new(400.0, 200.0);
        s.rect("bar", 10.0, 10.0, 50.0, 100.0, "#ff0000", None);
        s.text("label", 100.0, 150.0, 14.0, Anchor::Middle, false, "compact+ssao immediate");
        s.text("label", 120.0, 150.0, 14.0, Anchor::Middle, false, "compact+ssao tiled 128");
        legend(
            &mut s,
            40.0,
            20.0,
            "attachments",
            &[LegendEntry { color: "#ff0000".into(), text: "a".into(), line: false }],
        );
        let p = layout_problems(&s.finish());
        assert!(p.iter().any(|p| p.contains("overlaps text")), "{p:?}");
        assert!(p.iter().any(|p| p.starts_with("legend rect")), "{p:?}");
        let mut s = Svg::new(400.0, 200.0);
        s.rect("bar", 10.0, 10.0, 50.0, 100.0, "#ff0000", None);
        s.text("label", 100.0, 150.0, 14.0, Anchor::Middle, false, "immediate");
        s.text("label", 100.0, 170.0, 14.0, Anchor::Middle, false, "compact");
        s.text("axis", 20.0, 100.0, 14.0, Anchor::Middle, true, "MiB");
        legend(
            &mut s,
            200.0,
            20.0,
            "attachments",
            &[LegendEntry { color: "#ff0000".into(), text: "a".into(), line: false }],
        );
        assert!(layout_problems(&s.finish()).is_empty());
    }
}
