//! The binary's `--help` as data: the subcommands `vkdefer --help` lists and the long flags
//! of a subcommand's options section, each with its description. Both of clap's layouts are
//! read: one line per flag (`--flag <V>  text`) and the long one (the text on the lines below).

use std::collections::BTreeMap;

/// `vkdefer ARGS`, which must exit 0 and write nothing on stderr; its stdout.
pub fn run_help(args: &[&str]) -> String {
    let o = super::vkdefer_command().args(args).output().expect("run vkdefer");
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "vkdefer {args:?} exited with {:?}: {stderr}", o.status.code());
    assert!(stderr.trim().is_empty(), "vkdefer {args:?} wrote to stderr: {stderr}");
    stdout.into_owned()
}

/// The subcommands of `vkdefer --help` (its `Commands:` section), without clap's `help`.
pub fn subcommands() -> Vec<String> {
    let help = run_help(&["--help"]);
    let section = help.split("\nCommands:\n").nth(1).expect("vkdefer --help has a Commands: section");
    let names: Vec<String> = section
        .lines()
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect();
    assert!(!names.is_empty(), "no subcommands in: {help}");
    names
}

/// The long flags of an options section (`--name` without the dashes) and each one's
/// description: its help text without clap's `[default: ..]` and possible-values lines.
pub fn flags(help: &str) -> BTreeMap<String, String> {
    let section = help.split("\nOptions:\n").nth(1).unwrap_or_else(|| panic!("no Options: section in: {help}"));
    let mut flags = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in section.lines() {
        if !line.is_empty() && !line.starts_with(' ') {
            break; // after_help text (the demo's keys)
        }
        let indent = line.len() - line.trim_start().len();
        let text = line.trim();
        // A flag line is indented less than the description below it (10 spaces, where the
        // possible values' `- name: help` lines are too).
        if indent < 10 && text.starts_with('-') {
            let long = text.split_whitespace().find(|t| t.starts_with("--"));
            let Some(long) = long else { panic!("flag line without a long flag: {line:?}") };
            let name = long.trim_start_matches("--").to_string();
            // The short layout: `--name <VALUE>  description` on one line.
            let rest = text[text.find(long).unwrap() + long.len()..].trim_start();
            let rest = if rest.starts_with('<') { rest.split_once('>').map_or("", |(_, r)| r) } else { rest };
            let inline = description_line(rest.trim_start_matches("...").trim());
            assert!(flags.insert(name.clone(), inline.to_string()).is_none(), "--{name} listed twice");
            current = Some(name);
        } else if let Some(name) = &current {
            let d = flags.get_mut(name).unwrap();
            if d.is_empty() {
                d.push_str(description_line(text));
            }
        }
    }
    flags
}

/// A description line as it counts: empty for clap's own annotations.
fn description_line(text: &str) -> &str {
    let annotation = text.starts_with("[default:")
        || text.starts_with("[possible values:")
        || text.starts_with("Possible values:")
        || text.starts_with("- ");
    if annotation {
        ""
    } else {
        text
    }
}
