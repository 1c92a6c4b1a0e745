//! The overlay's panels: settings and camera, then profiling (timings, counts, the traffic
//! model, a frame-time graph). They read a [`Snapshot`] of the demo and return [`Action`]s.

use super::HISTORY;
use ash::vk;
use std::collections::VecDeque;
use vkdefer::settings::{Exposure, SettingsPatch, SizeChoice};

/// What the panels show, taken from the demo each frame.
pub struct Snapshot {
    pub settings: vkdefer::render::Settings,
    /// Per-pass GPU ms of the last completed frame.
    pub pass_ms: Vec<(String, f64)>,
    pub gpu_total_ms: f64,
    pub lights: usize,
    pub shaded_fragments: u64,
    /// Traffic model bytes per frame: (immediate, tiled, tiled fits the tile budget).
    pub traffic: Option<(u64, u64, bool)>,
    pub camera: vkdefer::scene::Camera,
    /// The fly camera's speed, units per second.
    pub fly_speed: f32,
    pub exposure: f32,
    pub extent: vk::Extent2D,
    pub auto_exposure_supported: bool,
    /// The MSAA sample counts the device allows (1 first).
    pub msaa_counts: Vec<u32>,
    pub overlay_ms: Option<f64>,
    /// Dynamic resolution: (target, last measured) frame ms (wall clock).
    pub dynres: Option<(f64, f64)>,
}

/// A change the panels ask for; the demo applies it after the UI frame.
pub enum Action {
    /// Rebuild the renderer with these settings (saying `what` changed).
    Settings(vkdefer::render::Settings, String),
    View(vkdefer::render::DebugView),
    Tonemap(vkdefer::render::Tonemap),
    Exposure(f32),
    LightVolumes(vkdefer::render::LightVolumes),
    /// Set the number of seeded random lights added to the scene.
    RandomLights(usize),
    CopyCamera,
}

/// The panels: settings and camera (closed until clicked: on a CPU rasterizer the overlay's
/// cost is the panel's area, so it starts short), then profiling (open).
pub(super) fn panels(
    ui: &mut egui::Ui,
    snap: &Snapshot,
    history: &VecDeque<(f32, f32)>,
    random_lights: &mut usize,
    actions: &mut Vec<Action>,
    widgets: &mut Vec<(String, egui::Rect)>,
) {
    let mut section = |ui: &mut egui::Ui, title: &str, open: bool, body: &mut dyn FnMut(&mut egui::Ui)| {
        let r = egui::CollapsingHeader::new(title).default_open(open).show(ui, |ui| body(ui));
        widgets.push((title.to_string(), r.header_response.rect));
    };
    let mut named = Vec::new();
    // Settings and Camera first: their headers keep their place while the profiling numbers
    // change height from frame to frame (a click lands where it was aimed).
    section(ui, "Settings", false, &mut |ui| settings(ui, snap, random_lights, actions, &mut named));
    section(ui, "Camera", false, &mut |ui| {
        let c = &snap.camera;
        ui.label(format!("position {:.2} {:.2} {:.2}", c.position.x, c.position.y, c.position.z));
        ui.label(format!("target   {:.2} {:.2} {:.2}", c.target.x, c.target.y, c.target.z));
        ui.label(format!("fov {:.1}°  near {:.3}  fly speed {:.2}/s", c.fov_y_deg, c.near, snap.fly_speed));
        ui.label(format!("exposure {:.2}", snap.exposure));
        let scale = snap.settings.render_scale;
        ui.label(match snap.dynres {
            Some((target, measured)) => {
                format!("render scale {scale:.2}: target {target:.1} ms, frame {measured:.1} ms")
            }
            None => format!("render scale {scale:.2}"),
        });
        let r = ui.button("copy as scene-file [camera]");
        named.push(("copy camera".into(), r.rect));
        if r.clicked() {
            actions.push(Action::CopyCamera);
        }
    });
    section(ui, "Profiling", true, &mut |ui| profiling(ui, snap, history));
    widgets.append(&mut named);
}

/// Timings, the light count, shaded fragments and the traffic model.
fn profiling(ui: &mut egui::Ui, snap: &Snapshot, history: &VecDeque<(f32, f32)>) {
    ui.label(format!(
        "{}x{}  GPU {:.2} ms  overlay {}",
        snap.extent.width,
        snap.extent.height,
        snap.gpu_total_ms,
        snap.overlay_ms.map_or("-".into(), |m| format!("{m:.2} ms"))
    ));
    pass_bar(ui, &snap.pass_ms);
    frame_graph(ui, history);
    ui.label(format!("lights {}   shaded fragments {}", snap.lights, snap.shaded_fragments));
    match snap.traffic {
        Some((imm, tiled, fits)) => ui.label(format!(
            "traffic/frame: immediate {}, tiled {}{}",
            human_bytes(imm),
            human_bytes(tiled),
            if fits { "" } else { " (spills)" }
        )),
        None => ui.label("traffic/frame: -"),
    };
}

/// Every switch the keys and the command line have; a change that needs new pipelines or
/// targets rebuilds the renderer, as the keys do. Parameters sit in closed sub-sections.
fn settings(
    ui: &mut egui::Ui,
    snap: &Snapshot,
    random_lights: &mut usize,
    actions: &mut Vec<Action>,
    widgets: &mut Vec<(String, egui::Rect)>,
) {
    choices(ui, snap, actions);
    switches(ui, snap, actions, widgets);
    msaa(ui, snap, actions, widgets);
    let mut n = *random_lights;
    let r = ui.add(egui::Slider::new(&mut n, 0..=1024).logarithmic(true).text("random lights"));
    if r.changed() && n != *random_lights {
        *random_lights = n;
        actions.push(Action::RandomLights(n));
    }
    parameters(ui, snap, actions, widgets);
}

/// The choices by name (preset, light volumes, debug view, tonemap) and the exposure.
fn choices(ui: &mut egui::Ui, snap: &Snapshot, actions: &mut Vec<Action>) {
    use vkdefer::render::{DebugView, LightVolumes, Preset, Tonemap};
    use vkdefer::settings::Choice;
    let s = &snap.settings;
    let mut preset = s.gbuffer;
    egui::ComboBox::from_label("G-buffer preset").selected_text(preset.name()).show_ui(ui, |ui| {
        for p in Preset::ALL {
            ui.selectable_value(&mut preset, p, p.name());
        }
    });
    if preset != s.gbuffer {
        actions.push(rebuild(
            vkdefer::render::Settings { gbuffer: preset, ..s.clone() },
            format!("G-buffer preset {}", preset.name()),
        ));
    }
    let mut lv = s.light_volumes;
    egui::ComboBox::from_label("light volumes").selected_text(lv.name()).show_ui(ui, |ui| {
        for m in LightVolumes::VARIANTS {
            ui.selectable_value(&mut lv, *m, m.name());
        }
    });
    if lv != s.light_volumes {
        actions.push(Action::LightVolumes(lv));
    }
    let mut view = s.debug_view;
    egui::ComboBox::from_label("debug view").selected_text(view.name()).show_ui(ui, |ui| {
        for v in DebugView::ALL {
            ui.selectable_value(&mut view, v, v.name());
        }
    });
    if view != s.debug_view {
        actions.push(Action::View(view));
    }
    let mut tm = s.tonemap;
    egui::ComboBox::from_label("tonemap").selected_text(format!("{tm:?}")).show_ui(ui, |ui| {
        for t in [Tonemap::Aces, Tonemap::Reinhard, Tonemap::None] {
            ui.selectable_value(&mut tm, t, format!("{t:?}"));
        }
    });
    if tm != s.tonemap {
        actions.push(Action::Tonemap(tm));
    }
    let mut exposure = s.exposure;
    if ui
        .add(egui::Slider::new(&mut exposure, vkdefer::settings::limits::EXPOSURE).logarithmic(true).text("exposure"))
        .changed()
    {
        actions.push(Action::Exposure(exposure));
    }
}

/// The on/off switches, wrapped two or three to a row.
fn switches(ui: &mut egui::Ui, snap: &Snapshot, actions: &mut Vec<Action>, widgets: &mut Vec<(String, egui::Rect)>) {
    use vkdefer::render::Antialias;
    let s = &snap.settings;
    let onoff = |b: bool| if b { "on" } else { "off" };
    // The on/off switches, wrapped two or three to a row.
    ui.horizontal_wrapped(|ui| {
        let mut check = |ui: &mut egui::Ui, label: &str, value: bool| -> Option<bool> {
            let mut v = value;
            let r = ui.checkbox(&mut v, label);
            widgets.push((label.to_string(), r.rect));
            (v != value).then_some(v)
        };
        if let Some(v) = check(ui, "SSAO", s.ssao.enabled) {
            actions.push(change(s, SettingsPatch { ssao: Some(v), ..none() }, format!("SSAO {}", onoff(v))));
        }
        if let Some(v) = check(ui, "bloom", s.bloom.enabled) {
            actions.push(change(s, SettingsPatch { bloom: Some(v), ..none() }, format!("bloom {}", onoff(v))));
        }
        if let Some(v) = check(ui, "shadows", s.shadows.enabled) {
            actions.push(change(s, SettingsPatch { shadows: Some(v), ..none() }, format!("shadows {}", onoff(v))));
        }
        if let Some(v) = check(ui, "light bulbs", s.bulbs) {
            actions.push(change(s, SettingsPatch { bulbs: Some(v), ..none() }, format!("light bulbs {}", onoff(v))));
        }
        if snap.auto_exposure_supported {
            if let Some(v) = check(ui, "auto exposure", s.auto_exposure) {
                // Off keeps the exposure compensation as the fixed exposure.
                let exposure = if v { Exposure::Auto } else { Exposure::Fixed(s.exposure) };
                let what = format!("auto exposure {}", onoff(v));
                actions.push(change(s, SettingsPatch { exposure: Some(exposure), ..none() }, what));
            }
        }
        if let Some(v) = check(ui, "FXAA", s.aa == Antialias::Fxaa) {
            let aa = if v { Antialias::Fxaa } else { Antialias::None };
            actions.push(change(s, SettingsPatch { aa: Some(aa), ..none() }, format!("anti-aliasing {aa:?}")));
        }
        // TAA needs the deferred renderer without MSAA: the box is there only then.
        if s.msaa == 1 && s.renderer == vkdefer::render::RendererKind::Deferred {
            if let Some(v) = check(ui, "TAA", s.aa == Antialias::Taa) {
                let aa = if v { Antialias::Taa } else { Antialias::None };
                actions.push(change(s, SettingsPatch { aa: Some(aa), ..none() }, format!("anti-aliasing {aa:?}")));
            }
        }
    });
}

/// MSAA: the sample counts the device allows (one button each), and which pixels are lit
/// per sample.
fn msaa(ui: &mut egui::Ui, snap: &Snapshot, actions: &mut Vec<Action>, widgets: &mut Vec<(String, egui::Rect)>) {
    use vkdefer::render::MsaaShading;
    use vkdefer::settings::Choice;
    let s = &snap.settings;
    // MSAA: the sample counts the device allows (one button each), and which pixels are lit
    // per sample.
    let mut msaa = s.msaa;
    ui.horizontal(|ui| {
        ui.label("MSAA");
        for &n in &snap.msaa_counts {
            let label = if n == 1 { "off".to_string() } else { format!("{n}x") };
            let r = ui.selectable_value(&mut msaa, n, &label);
            widgets.push((format!("MSAA {label}"), r.rect));
        }
    });
    let mut shading = s.msaa_shading;
    if s.msaa > 1 {
        egui::ComboBox::from_label("per-sample shading").selected_text(shading.name()).show_ui(ui, |ui| {
            for &m in MsaaShading::VARIANTS {
                ui.selectable_value(&mut shading, m, m.name());
            }
        });
    }
    if msaa != s.msaa || shading != s.msaa_shading {
        let what = if msaa != s.msaa { format!("MSAA {msaa}x") } else { format!("MSAA shading {}", shading.name()) };
        let patch = SettingsPatch { msaa: Some(msaa.into()), msaa_shading: Some(shading), ..none() };
        actions.push(change(s, patch, what));
    }
}

/// The parameters, in closed sub-sections: SSAO and bloom, shadow maps, the cluster grid.
fn parameters(ui: &mut egui::Ui, snap: &Snapshot, actions: &mut Vec<Action>, widgets: &mut Vec<(String, egui::Rect)>) {
    use vkdefer::settings::limits;
    let s = &snap.settings;
    let mut sub = |ui: &mut egui::Ui, title: &str, body: &mut dyn FnMut(&mut egui::Ui)| {
        let r = egui::CollapsingHeader::new(title).default_open(false).show(ui, |ui| body(ui));
        widgets.push((title.to_string(), r.header_response.rect));
    };
    sub(ui, "SSAO and bloom", &mut |ui| {
        let mut radius = s.ssao.radius;
        let r = ui.add(egui::Slider::new(&mut radius, limits::SSAO_RADIUS).text("SSAO radius"));
        if released(&r) && radius != s.ssao.radius {
            let what = format!("SSAO radius {radius:.2}");
            actions.push(change(s, SettingsPatch { ssao_radius: Some(radius), ..none() }, what));
        }
        let mut samples = s.ssao.samples;
        let r = ui.add(egui::Slider::new(&mut samples, limits::SSAO_SAMPLES).text("SSAO samples"));
        if released(&r) && samples != s.ssao.samples {
            let what = format!("SSAO samples {samples}");
            actions.push(change(s, SettingsPatch { ssao_samples: Some(samples.into()), ..none() }, what));
        }
        render_scale(ui, s, actions);
        let mut threshold = s.bloom.threshold;
        let r = ui.add(egui::Slider::new(&mut threshold, limits::BLOOM_THRESHOLD).text("bloom threshold"));
        if released(&r) && threshold != s.bloom.threshold {
            let what = format!("bloom threshold {threshold:.2}");
            actions.push(change(s, SettingsPatch { bloom_threshold: Some(threshold), ..none() }, what));
        }
        let mut intensity = s.bloom.intensity;
        let r = ui.add(egui::Slider::new(&mut intensity, limits::BLOOM_INTENSITY).text("bloom intensity"));
        if released(&r) && intensity != s.bloom.intensity {
            let what = format!("bloom intensity {intensity:.2}");
            actions.push(change(s, SettingsPatch { bloom_intensity: Some(intensity), ..none() }, what));
        }
    });
    sub(ui, "Shadow maps", &mut |ui| {
        let mut cascades = s.shadows.cascades;
        let r = ui.add(egui::Slider::new(&mut cascades, limits::SHADOW_CASCADES).text("sun cascades"));
        if released(&r) && cascades != s.shadows.cascades {
            let what = format!("shadow cascades {cascades}");
            actions.push(change(s, SettingsPatch { shadow_cascades: Some(cascades.into()), ..none() }, what));
        }
        // The demo resolves `auto` for its window when it starts: the overlay shows texels.
        let now = s.shadows.size.texels();
        let mut size = now;
        egui::ComboBox::from_label("map size").selected_text(format!("{size} px")).show_ui(ui, |ui| {
            for v in SHADOW_SIZES.into_iter().chain((!SHADOW_SIZES.contains(&now)).then_some(now)) {
                ui.selectable_value(&mut size, v, format!("{v} px"));
            }
        });
        if size != now {
            let patch = SettingsPatch { shadow_size: Some(SizeChoice::Texels(size.into())), ..none() };
            actions.push(change(s, patch, format!("shadow size {size}")));
        }
        let mut budget = s.shadows.budget;
        let r = ui.add(egui::Slider::new(&mut budget, limits::SHADOW_BUDGET).text("shadowed lights"));
        if released(&r) && budget != s.shadows.budget {
            let what = format!("shadow budget {budget}");
            actions.push(change(s, SettingsPatch { shadow_budget: Some(budget.into()), ..none() }, what));
        }
        let mut cache = s.shadows.cache;
        if ui.checkbox(&mut cache, "keep still maps").changed() {
            let what = format!("shadow cache {}", if cache { "on" } else { "off" });
            actions.push(change(s, SettingsPatch { shadow_cache: Some(cache), ..none() }, what));
        }
    });
    sub(ui, "Cluster grid", &mut |ui| {
        let mut tile = s.clusters.tile_px;
        let r = ui.add(egui::Slider::new(&mut tile, limits::CLUSTER_TILE).logarithmic(true).text("tile px"));
        if released(&r) && tile != s.clusters.tile_px {
            let what = format!("cluster tile {tile} px");
            actions.push(change(s, SettingsPatch { cluster_tile: Some(tile.into()), ..none() }, what));
        }
        let mut slices = s.clusters.slices;
        let r = ui.add(egui::Slider::new(&mut slices, limits::CLUSTER_SLICES).logarithmic(true).text("depth slices"));
        if released(&r) && slices != s.clusters.slices {
            let what = format!("cluster slices {slices}");
            actions.push(change(s, SettingsPatch { cluster_slices: Some(slices.into()), ..none() }, what));
        }
    });
}

/// The shadow map sizes the overlay offers (`--shadow-size` takes any 16..=16384).
const SHADOW_SIZES: [u32; 4] = [512, 1024, 2048, 4096];

/// Bytes in B, KiB, MiB or GiB.
fn human_bytes(b: u64) -> String {
    let mut v = b as f64;
    for unit in ["B", "KiB", "MiB", "GiB"] {
        if v < 1024.0 || unit == "GiB" {
            return if unit == "B" { format!("{b} B") } else { format!("{v:.2} {unit}") };
        }
        v /= 1024.0;
    }
    unreachable!()
}

/// A rebuild with `patch` over settings `s`, saying `what` changed.
fn change(s: &vkdefer::render::Settings, patch: SettingsPatch, what: String) -> Action {
    debug_assert_eq!(patch.validate(), Ok(()), "the overlay offers values within the limits");
    let mut n = s.clone();
    patch.apply(&mut n);
    rebuild(n, what)
}

/// Nothing chosen: the base of each [`change`]'s patch.
fn none() -> SettingsPatch {
    SettingsPatch::default()
}

/// A rebuild with settings `n`; a debug view that needs what was switched off falls back
/// to the final image.
fn rebuild(mut n: vkdefer::render::Settings, what: String) -> Action {
    if n.debug_view.requirement(&n).is_some() {
        n.debug_view = vkdefer::render::DebugView::Final;
    }
    Action::Settings(n, what)
}

/// A slider's value is final: released after a drag, or changed without one (click, keys).
fn released(r: &egui::Response) -> bool {
    r.drag_stopped() || (r.changed() && !r.dragged())
}

/// Colours of the passes in the stacked bar (the profile chart's categorical palette).
const PASS_COLORS: [egui::Color32; 10] = [
    egui::Color32::from_rgb(0x1f, 0x77, 0xb4),
    egui::Color32::from_rgb(0xff, 0x7f, 0x0e),
    egui::Color32::from_rgb(0x2c, 0xa0, 0x2c),
    egui::Color32::from_rgb(0xd6, 0x27, 0x28),
    egui::Color32::from_rgb(0x94, 0x67, 0xbd),
    egui::Color32::from_rgb(0x8c, 0x56, 0x4b),
    egui::Color32::from_rgb(0xe3, 0x77, 0xc2),
    egui::Color32::from_rgb(0x7f, 0x7f, 0x7f),
    egui::Color32::from_rgb(0xbc, 0xbd, 0x22),
    egui::Color32::from_rgb(0x17, 0xbe, 0xcf),
];

/// One bar: the passes' GPU ms stacked left to right, with a legend below.
fn pass_bar(ui: &mut egui::Ui, passes: &[(String, f64)]) {
    let total: f64 = passes.iter().map(|(_, ms)| ms).sum();
    let (rect, _) = ui.allocate_exact_size(egui::vec2(ui.available_width().min(280.0), 18.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(40));
    if total > 0.0 {
        let mut x = rect.min.x;
        for (i, (_, ms)) in passes.iter().enumerate() {
            let w = (*ms / total) as f32 * rect.width();
            let r = egui::Rect::from_min_max(egui::pos2(x, rect.min.y), egui::pos2(x + w, rect.max.y));
            painter.rect_filled(r, 0.0, PASS_COLORS[i % PASS_COLORS.len()]);
            x += w;
        }
    }
    ui.horizontal_wrapped(|ui| {
        for (i, (name, ms)) in passes.iter().enumerate() {
            ui.colored_label(PASS_COLORS[i % PASS_COLORS.len()], format!("■ {name} {ms:.2}"));
        }
    });
}

/// The last frames' times as a scrolling line graph: frame time (white), GPU time (green).
fn frame_graph(ui: &mut egui::Ui, history: &VecDeque<(f32, f32)>) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(ui.available_width().min(280.0), 60.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(24));
    let max = history.iter().map(|(c, g)| c.max(*g)).fold(1.0f32, f32::max) * 1.1;
    let n = HISTORY as f32;
    let point = |i: usize, v: f32| {
        let x = rect.max.x - (history.len() - i) as f32 / n * rect.width();
        egui::pos2(x, rect.max.y - v / max * rect.height())
    };
    let cpu: Vec<egui::Pos2> = history.iter().enumerate().map(|(i, (c, _))| point(i, *c)).collect();
    let gpu: Vec<egui::Pos2> = history.iter().enumerate().map(|(i, (_, g))| point(i, *g)).collect();
    painter.add(egui::Shape::line(cpu, egui::Stroke::new(1.0, egui::Color32::WHITE)));
    painter.add(egui::Shape::line(gpu, egui::Stroke::new(1.0, egui::Color32::from_rgb(0x2c, 0xe0, 0x2c))));
    painter.text(
        rect.left_top() + egui::vec2(4.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("frame ms (white), GPU ms (green), max {max:.1}"),
        egui::FontId::proportional(10.0),
        egui::Color32::LIGHT_GRAY,
    );
}

/// The render scale's slider (a rebuild: a renderer built at scale 1 without TAA has no
/// upscale pass to change it with).
fn render_scale(ui: &mut egui::Ui, s: &vkdefer::render::Settings, actions: &mut Vec<Action>) {
    let mut scale = s.render_scale;
    let r = ui.add(egui::Slider::new(&mut scale, vkdefer::settings::limits::RENDER_SCALE).text("render scale"));
    if released(&r) && scale != s.render_scale {
        let what = format!("render scale {scale:.2}");
        actions.push(change(s, SettingsPatch { render_scale: Some(scale), ..none() }, what));
    }
}
