//! README.md's flags tables cannot drift from the binary: every flag a table lists exists in
//! the `--help` of each subcommand the table is for, and every flag of every subcommand's
//! `--help` is in a table for that subcommand.
//!
//! A table is the one after a `<!-- flags: render demo bench -->` line (the subcommands it is
//! for), or after `<!-- flags: the first column -->` (each row names its subcommand in the
//! first column). The flags of a row are the `--names` of its flag cell.
//!
//! The README's scene-file sample is a scene file that loads: every key it shows exists.

mod common;
use std::collections::{BTreeMap, BTreeSet};
use vkdefer::scene::{load_scene_file, LoadOptions};

fn readme() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap()
}

/// (subcommand, flag without dashes) for every flag the README's tables list.
fn readme_flags(readme: &str) -> BTreeSet<(String, String)> {
    let mut out = BTreeSet::new();
    let mut lines = readme.lines().peekable();
    let mut tables = 0;
    while let Some(line) = lines.next() {
        let Some(marker) = line.trim().strip_prefix("<!-- flags:").and_then(|m| m.strip_suffix("-->")) else {
            continue;
        };
        let marker = marker.trim();
        let per_row = marker == "the first column";
        let commands: Vec<&str> = if per_row { vec![] } else { marker.split_whitespace().collect() };
        assert!(per_row || !commands.is_empty(), "empty flags marker: {line:?}");
        tables += 1;
        let mut rows = 0;
        while let Some(row) = lines.next_if(|l| l.starts_with('|')) {
            // Cells, with `\|` (a `|` inside a cell) kept inside its cell.
            let row = row.replace("\\|", "\u{1}");
            let cells: Vec<&str> = row.trim().trim_matches('|').split('|').map(str::trim).collect();
            if cells.iter().all(|c| c.chars().all(|ch| ch == '-' || ch == ':')) {
                continue; // the separator row
            }
            rows += 1;
            if rows == 1 {
                continue; // the header row
            }
            let (row_commands, cell) = if per_row { (vec![cells[0]], cells[1]) } else { (commands.clone(), cells[0]) };
            let found = long_flags(cell);
            assert!(!found.is_empty(), "a flags-table row without a flag: {row:?}");
            for c in &row_commands {
                for f in &found {
                    out.insert((c.to_string(), f.clone()));
                }
            }
        }
        assert!(rows > 1, "the table after {line:?} has no rows");
    }
    assert!(tables > 0, "README.md has no <!-- flags: ... --> table");
    out
}

/// The `--names` in a table cell, without the dashes, whole: `--light-volumes` is
/// `light-volumes`, never `lights`.
fn long_flags(cell: &str) -> Vec<String> {
    let mut flags = Vec::new();
    let mut rest = cell;
    while let Some(i) = rest.find("--") {
        let name: String =
            rest[i + 2..].chars().take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '-').collect();
        if !name.is_empty() {
            flags.push(name.clone());
        }
        rest = &rest[i + 2 + name.len()..];
    }
    flags
}

#[test]
fn table_parsing_takes_whole_flags_and_the_rows_subcommands() {
    assert_eq!(long_flags("`--lights N --seed S`"), ["lights", "seed"]);
    assert_eq!(long_flags("`--light-volumes stencil|quad` (or VKDEFER_VALIDATION=1)"), ["light-volumes"]);
    let readme = "<!-- flags: render demo -->\n| flag | meaning |\n|---|---|\n| `--ssao on\\|off [--ssao-samples N]` | x |\n\n\
                  <!-- flags: the first column -->\n| command | flag | meaning |\n|---|---|---|\n| bench | `--frames N` | y |\n";
    let pairs: Vec<(String, String)> = readme_flags(readme).into_iter().collect();
    let want = [
        ("bench", "frames"),
        ("demo", "ssao"),
        ("demo", "ssao-samples"),
        ("render", "ssao"),
        ("render", "ssao-samples"),
    ];
    assert_eq!(pairs, want.map(|(c, f)| (c.to_string(), f.to_string())));
}

#[test]
fn readme_flags_tables_list_exactly_the_flags_of_each_subcommand() {
    let listed = readme_flags(&readme());
    let help: BTreeMap<String, BTreeSet<String>> = common::help::subcommands()
        .into_iter()
        .map(|sub| {
            let flags = common::help::flags(&common::help::run_help(&[&sub, "--help"]));
            (sub, flags.into_keys().filter(|f| f != "help" && f != "version").collect())
        })
        .collect();
    let mut wrong = Vec::new();
    for (sub, flag) in &listed {
        match help.get(sub) {
            None => wrong.push(format!("README lists a subcommand `{sub}` that vkdefer --help does not have")),
            Some(flags) if !flags.contains(flag) => {
                wrong.push(format!("README lists --{flag} for `{sub}`, which `vkdefer {sub} --help` does not have"))
            }
            Some(_) => {}
        }
    }
    for (sub, flags) in &help {
        for flag in flags {
            if !listed.contains(&(sub.clone(), flag.clone())) {
                wrong.push(format!(
                    "`vkdefer {sub} --help` has --{flag}, which no README flags table lists for `{sub}`"
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "README.md's flags tables drifted from the binary:\n{}", wrong.join("\n"));
}

/// The ```toml block of the README loads as a scene file (its model path pointed at the shared
/// assets, wherever they are): no unknown key, no value out of range. Its one warning is the
/// sample cookie, which is not a file.
#[test]
fn readme_scene_file_sample_loads() {
    let readme = readme();
    let sample = readme.split("```toml\n").nth(1).and_then(|rest| rest.split("```").next()).expect("a ```toml block");
    let model = "\"../shared/assets/spot/spot_textured.obj\"";
    assert!(sample.contains(model), "the sample's model is no longer {model}");
    let assets = common::assets(&["spot/spot_textured.obj"]);
    let sample = sample.replace(model, &format!("{:?}", assets.join("spot/spot_textured.obj")));
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("readme");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sample.toml");
    std::fs::write(&path, sample).unwrap();
    let (scene, settings) = load_scene_file(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        !scene.objects.is_empty() && scene.lights.len() == 3,
        "{} objects, {} lights",
        scene.objects.len(),
        scene.lights.len()
    );
    assert!(settings.warnings.iter().all(|w| w.contains("window.png")), "{:?}", settings.warnings);
    assert_eq!(settings.patch.msaa, Some(4), "the sample's [settings] were not read");
}
