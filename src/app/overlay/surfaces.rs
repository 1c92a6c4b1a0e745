//! Every [`SettingsPatch`] field reaches each place a setting is chosen: a command-line flag
//! of `render`, `demo`, `bench` and `profile`, a scene-file `[settings]` key, and an overlay
//! control, or [`SURFACES`] says why not. The fields are the ones serde's derive knows (the
//! scene file's keys), so a new field without a row fails [`every_field_has_a_row`].

use super::ui::{panels, Action, Snapshot};
use clap::FromArgMatches as _;
use std::collections::VecDeque;
use vkdefer::settings::{Settings, SettingsPatch};

/// Where one field is chosen: a value in a scene file and the same value as its flag, and
/// the overlay control that sets it (the label it is drawn with).
struct Surface {
    field: &'static str,
    /// The value in a scene file's `[settings]` (TOML).
    toml: &'static str,
    /// The same value on the command line, or why the field has no flag.
    flag: Result<&'static str, &'static str>,
    /// The overlay control's label, or why the field has none.
    overlay: Result<&'static str, &'static str>,
}

const fn row(field: &'static str, toml: &'static str, flag: &'static str, overlay: &'static str) -> Surface {
    Surface { field, toml, flag: Ok(flag), overlay: Ok(overlay) }
}

/// Each field of [`SettingsPatch`], in its order.
const SURFACES: &[Surface] = &[
    row("gbuffer", "\"wide\"", "wide", "G-buffer preset"),
    row("light_volumes", "\"quad\"", "quad", "light volumes"),
    row("cluster_tile", "16", "16", "tile px"),
    row("cluster_slices", "64", "64", "depth slices"),
    row("aa", "\"fxaa\"", "fxaa", "FXAA"),
    row("msaa", "4", "4", "MSAA"),
    row("msaa_shading", "\"all\"", "all", "per-sample shading"),
    row("render_scale", "0.5", "0.5", "render scale"),
    row("tonemap", "\"reinhard\"", "reinhard", "tonemap"),
    row("exposure", "\"auto\"", "auto", "auto exposure"),
    Surface {
        field: "background",
        toml: "[0.1, 0.2, 0.3]",
        flag: Err("the scene's radiance, not a render setting: it belongs to the scene file"),
        overlay: Err("the scene's radiance, not a render setting: it belongs to the scene file"),
    },
    row("ssao", "true", "on", "SSAO"),
    row("ssao_samples", "8", "8", "SSAO samples"),
    row("ssao_radius", "0.5", "0.5", "SSAO radius"),
    row("bloom", "true", "on", "bloom"),
    row("bloom_threshold", "2.5", "2.5", "bloom threshold"),
    row("bloom_intensity", "0.5", "0.5", "bloom intensity"),
    row("bulbs", "true", "on", "light bulbs"),
    row("shadows", "false", "off", "shadows"),
    row("shadow_cascades", "2", "2", "sun cascades"),
    row("shadow_size", "512", "512", "map size"),
    row("shadow_budget", "2", "2", "shadowed lights"),
    row("shadow_cache", "false", "off", "keep still maps"),
];

/// `profile` takes lists of these (its own `--gbuffer`, `--ssao` and `--msaa`).
const PROFILE_SWEEPS: [&str; 3] = ["gbuffer", "ssao", "msaa"];

/// The field names serde's derive hands to `deserialize_struct`: the scene file's keys.
fn patch_fields() -> &'static [&'static str] {
    use serde::de::{Deserializer, Visitor};
    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("stop")
        }
    }
    impl std::error::Error for Stop {}
    impl serde::de::Error for Stop {
        fn custom<T: std::fmt::Display>(_: T) -> Self {
            Stop
        }
    }
    struct Fields<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Fields<'_> {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            *self.0 = fields;
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option unit
            unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = <SettingsPatch as serde::Deserialize>::deserialize(Fields(&mut fields));
    fields
}

#[test]
fn every_field_has_a_row() {
    let fields = patch_fields();
    assert_eq!(fields.len(), 23, "{fields:?}");
    let rows: Vec<&str> = SURFACES.iter().map(|s| s.field).collect();
    assert_eq!(rows, fields, "SURFACES lists the fields of SettingsPatch in order");
}

/// Each row's value chooses something through the scene file's key, and its flag chooses
/// the same in every subcommand that renders (in `profile`, but the three it sweeps).
#[test]
fn each_flag_chooses_what_its_scene_file_key_does() {
    let cli = crate::cli::command();
    for s in SURFACES {
        let file: SettingsPatch = toml::from_str(&format!("{} = {}", s.field, s.toml))
            .unwrap_or_else(|e| panic!("[settings] {} = {}: {e}", s.field, s.toml));
        assert_ne!(file, SettingsPatch::default(), "{} chooses nothing", s.field);
        let flag = format!("--{}", s.field.replace('_', "-"));
        for sub in ["render", "demo", "bench", "profile"] {
            let has = cli.find_subcommand(sub).unwrap().get_arguments().any(|a| a.get_long() == Some(&flag[2..]));
            assert_eq!(has, s.flag.is_ok() || sub == "profile" && PROFILE_SWEEPS.contains(&s.field), "{sub} {flag}");
            let Ok(value) = s.flag else { continue };
            if sub == "profile" && PROFILE_SWEEPS.contains(&s.field) {
                continue;
            }
            let m = cli.clone().try_get_matches_from(["vkdefer", sub, &flag, value]).unwrap_or_else(|e| panic!("{e}"));
            let m = m.subcommand_matches(sub).unwrap();
            let parsed = match sub {
                "profile" => crate::cli::profile::ProfileSettings::from_arg_matches(m).unwrap().0,
                _ => SettingsPatch::from_arg_matches(m).unwrap(),
            };
            assert_eq!(parsed, file, "{sub} {flag} {value} and {} = {}", s.field, s.toml);
        }
    }
}

/// The text of every shape the overlay drew, nested shapes included.
fn texts(shapes: &[egui::epaint::ClippedShape]) -> Vec<String> {
    fn walk(shape: &egui::Shape, out: &mut Vec<String>) {
        match shape {
            egui::Shape::Text(t) => out.push(t.galley.text().to_string()),
            egui::Shape::Vec(v) => v.iter().for_each(|s| walk(s, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    shapes.iter().for_each(|c| walk(&c.shape, &mut out));
    out
}

/// The overlay, drawn headless with every section opened by a click on its header, draws
/// each row's control.
#[test]
fn the_overlay_draws_a_control_for_each_field() {
    let mut settings = Settings { msaa: 4, ..Settings::default() };
    (settings.ssao.enabled, settings.bloom.enabled, settings.shadows.enabled) = (true, true, true);
    let snap = Snapshot {
        settings,
        pass_ms: vec![],
        gpu_total_ms: 0.0,
        lights: 0,
        shaded_fragments: 0,
        traffic: None,
        camera: vkdefer::scene::Camera::default(),
        fly_speed: 1.0,
        exposure: 1.0,
        extent: ash::vk::Extent2D { width: 64, height: 64 },
        auto_exposure_supported: true,
        msaa_counts: vec![1, 4],
        overlay_ms: None,
        dynres: None,
    };
    let ctx = egui::Context::default();
    ctx.all_styles_mut(|s| s.animation_time = 0.0);
    let (mut random_lights, history) = (0, VecDeque::new());
    let mut frame = |events: Vec<egui::Event>, i: usize| {
        let (mut actions, mut widgets): (Vec<Action>, _) = (Vec::new(), Vec::new());
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(600.0, 4000.0))),
            time: Some(i as f64 * 0.05),
            events,
            ..Default::default()
        };
        let out = ctx.run_ui(raw, |ui| panels(ui, &snap, &history, &mut random_lights, &mut actions, &mut widgets));
        assert!(actions.is_empty(), "a click on a header changed a setting");
        (texts(&out.shapes), widgets)
    };
    let headers = ["Settings", "SSAO and bloom", "Shadow maps", "Cluster grid"];
    let (mut drawn, mut widgets) = frame(vec![], 0);
    for (i, header) in headers.into_iter().enumerate() {
        let rect = widgets.iter().find(|w| w.0 == header).unwrap_or_else(|| panic!("no {header} header")).1;
        let press = |pressed| egui::Event::PointerButton {
            pos: rect.center(),
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Default::default(),
        };
        frame(vec![egui::Event::PointerMoved(rect.center()), press(true)], 2 * i + 1);
        (drawn, widgets) = frame(vec![press(false)], 2 * i + 2);
    }
    for s in SURFACES {
        if let Ok(label) = s.overlay {
            assert!(drawn.iter().any(|t| t == label), "no overlay control {label:?} for {}: {drawn:?}", s.field);
        }
    }
}
