//! Compiles every GLSL shader under `shaders/` to SPIR-V in `OUT_DIR` with shaderc.
//!
//! * `#include "x.glsl"` resolves against the including file's folder, then `shaders/common/`.
//! * A shader that includes `gbuffer.glsl` is compiled once per G-buffer preset, with
//!   `GBUFFER_<PRESET>` defined; its key gets a `#preset` suffix.
//! * A shader whose `// variants:` line has `cookies` is also compiled with `SPOT_COOKIES`
//!   defined (spot-light cookies applied by the light function); that key gets a `+cookies`
//!   suffix (after the preset's).
//! * Every profile gets optimized SPIR-V (what the tests validate is what ships); debug
//!   builds also carry debug info.
//! * `msaa` in the `// variants:` line adds a variant with `MSAA` defined (key suffix
//!   `#msaa`, after the cookies'), `per-sample` one with `MSAA` + `PER_SAMPLE`
//!   (`#msaa-sample`), the per-sample shading of MSAA complex pixels; `msaa-only` compiles
//!   the `#msaa` variant alone, `per-sample-only` the `#msaa-sample` one alone. The words combine: `// variants: cookies msaa per-sample`.
//! * `motion` in the `// variants:` line adds a variant with `MOTION` defined (TAA's motion
//!   vectors; key suffix `+motion`, after the cookies', never with MSAA).
//! * A compile error fails the build with `shaders/<file>:<line>: <message>`.
//! * `OUT_DIR/shaders.rs` holds a table of `(key, bytes)` the crate embeds.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// G-buffer presets; the Rust side lists the same names in `render::gbuffer`.
const GBUFFER_PRESETS: &[&str] = &["compact", "standard", "wide", "report"];

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let shader_dir = root.join("shaders");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let release = std::env::var("PROFILE").map(|p| p == "release").unwrap_or(false);
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=shaders");

    let mut sources = Vec::new();
    collect(&shader_dir, &mut sources);
    sources.sort();

    let compiler = shaderc::Compiler::new().expect("shaderc: cannot create compiler");
    let mut table = String::from("pub static SHADERS: &[(&str, &[u8])] = &[\n");
    let mut errors = Vec::new();
    for path in &sources {
        println!("cargo:rerun-if-changed={}", path.display());
        let rel = path.strip_prefix(&shader_dir).unwrap().to_string_lossy().replace('\\', "/");
        if rel.starts_with("common/") {
            continue; // include files only
        }
        let kind = match path.extension().and_then(|e| e.to_str()) {
            Some("vert") => shaderc::ShaderKind::Vertex,
            Some("frag") => shaderc::ShaderKind::Fragment,
            Some("comp") => shaderc::ShaderKind::Compute,
            _ => continue,
        };
        let text = fs::read_to_string(path).unwrap();
        let presets: Vec<Option<&str>> = if uses_gbuffer(&text, &shader_dir) {
            GBUFFER_PRESETS.iter().map(|p| Some(*p)).collect()
        } else {
            vec![None]
        };
        let cookie_variants: &[bool] =
            if variant_words(&text).contains(&"cookies") { &[false, true] } else { &[false] };
        let motion_variants: &[bool] = if variant_words(&text).contains(&"motion") { &[false, true] } else { &[false] };
        let variants: Vec<(Option<&str>, bool, Msaa, bool)> = presets
            .iter()
            .flat_map(|&p| cookie_variants.iter().map(move |&c| (p, c)))
            .flat_map(|(p, c)| msaa_variants(&text).into_iter().map(move |m| (p, c, m)))
            .flat_map(|(p, c, m)| motion_variants.iter().map(move |&mo| (p, c, m, mo)))
            .filter(|&(_, _, m, mo)| !(mo && m != Msaa::Off))
            .collect();
        for (variant, cookies, msaa, motion) in variants {
            let included = std::rc::Rc::new(std::cell::RefCell::new(BTreeSet::new()));
            let mut opts = shaderc::CompileOptions::new().unwrap();
            opts.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_2 as u32);
            opts.set_target_spirv(shaderc::SpirvVersion::V1_5);
            opts.set_source_language(shaderc::SourceLanguage::GLSL);
            // Optimized in every profile, so the tests validate the SPIR-V a release build
            // ships (the optimizer removes unused interface variables, which validation's
            // interface checks see); debug builds also carry debug info.
            opts.set_optimization_level(shaderc::OptimizationLevel::Performance);
            if !release {
                opts.set_generate_debug_info();
            }
            if let Some(preset) = variant {
                opts.add_macro_definition(&format!("GBUFFER_{}", preset.to_uppercase()), Some("1"));
            }
            if cookies {
                opts.add_macro_definition("SPOT_COOKIES", Some("1"));
            }
            if motion {
                opts.add_macro_definition("MOTION", Some("1"));
            }
            if msaa != Msaa::Off {
                opts.add_macro_definition("MSAA", Some("1"));
            }
            if msaa == Msaa::PerSample {
                opts.add_macro_definition("PER_SAMPLE", Some("1"));
            }
            let common = shader_dir.join("common");
            let sd = shader_dir.clone();
            let inc_log = included.clone();
            opts.set_include_callback(move |name, _ty, from, _depth| {
                let from_dir = sd.join(from).parent().map(Path::to_path_buf).unwrap_or(sd.clone());
                for dir in [from_dir, common.clone()] {
                    let candidate = dir.join(name);
                    if let Ok(content) = fs::read_to_string(&candidate) {
                        inc_log.borrow_mut().insert(candidate.clone());
                        let resolved = candidate
                            .strip_prefix(&sd)
                            .map(|p| p.to_string_lossy().replace('\\', "/"))
                            .unwrap_or_else(|_| candidate.to_string_lossy().into_owned());
                        return Ok(shaderc::ResolvedInclude { resolved_name: resolved, content });
                    }
                }
                Err(format!("cannot find include \"{name}\" (looked next to {from} and in shaders/common/)"))
            });
            let result = compiler.compile_into_spirv(&text, kind, &rel, "main", Some(&opts));
            drop(opts);
            match result {
                Ok(artifact) => {
                    if artifact.get_num_warnings() > 0 {
                        for line in artifact.get_warning_messages().lines() {
                            println!("cargo:warning=shaders/{line}");
                        }
                    }
                    let mut key = match variant {
                        Some(p) => format!("{rel}#{p}"),
                        None => rel.clone(),
                    } + if cookies { "+cookies" } else { "" };
                    key.push_str(if motion { "+motion" } else { "" });
                    key.push_str(msaa.suffix());
                    let file = out_dir.join(format!("{}.spv", key.replace(['/', '#', '+'], "_")));
                    fs::write(&file, artifact.as_binary_u8()).unwrap();
                    writeln!(table, "    ({key:?}, include_bytes!({:?})),", file.display().to_string()).unwrap();
                }
                Err(e) => {
                    let v = variant.map(|p| format!(" [preset {p}]")).unwrap_or_default()
                        + if cookies { " [cookies]" } else { "" }
                        + if motion { " [motion]" } else { "" }
                        + msaa.suffix();
                    for line in e.to_string().lines().filter(|l| !l.trim().is_empty()) {
                        errors.push(format!("shaders/{}{v}", line.trim()));
                    }
                }
            }
            for inc in included.borrow().iter() {
                println!("cargo:rerun-if-changed={}", inc.display());
            }
        }
    }
    if !errors.is_empty() {
        for e in &errors {
            eprintln!("{e}");
        }
        eprintln!("error: {} shader compile error(s)", errors.len());
        std::process::exit(1);
    }
    table.push_str("];\n");
    fs::write(out_dir.join("shaders.rs"), table).unwrap();
}

/// The MSAA variant a shader is compiled as.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Msaa {
    Off,
    /// `MSAA` defined: multisampled inputs, shaded once per pixel.
    On,
    /// `MSAA` and `PER_SAMPLE` defined: shaded per sample (`gl_SampleID`).
    PerSample,
}

impl Msaa {
    fn suffix(self) -> &'static str {
        match self {
            Msaa::Off => "",
            Msaa::On => "#msaa",
            Msaa::PerSample => "#msaa-sample",
        }
    }
}

/// The words of a shader's `// variants:` line (none without one).
fn variant_words(text: &str) -> Vec<&str> {
    text.lines().find_map(|l| l.trim().strip_prefix("// variants:")).unwrap_or("").split_whitespace().collect()
}

/// The MSAA variants a shader's `// variants:` line asks for (always the plain one).
fn msaa_variants(text: &str) -> Vec<Msaa> {
    let words = variant_words(text);
    if words.contains(&"msaa-only") {
        return vec![Msaa::On];
    }
    if words.contains(&"per-sample-only") {
        return vec![Msaa::PerSample];
    }
    let mut v = vec![Msaa::Off];
    if words.contains(&"msaa") {
        v.push(Msaa::On);
    }
    if words.contains(&"per-sample") {
        v.push(Msaa::PerSample);
    }
    v
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// True when the shader (directly or through `common/` includes) includes `gbuffer.glsl`.
fn uses_gbuffer(text: &str, shader_dir: &Path) -> bool {
    let mut seen = BTreeSet::new();
    let mut stack = vec![text.to_owned()];
    while let Some(t) = stack.pop() {
        for line in t.lines() {
            let l = line.trim();
            if let Some(rest) = l.strip_prefix("#include") {
                let name = rest.trim().trim_matches(|c| c == '"' || c == '<' || c == '>');
                if name.ends_with("gbuffer.glsl") {
                    return true;
                }
                if seen.insert(name.to_owned()) {
                    if let Ok(inc) = fs::read_to_string(shader_dir.join("common").join(name)) {
                        stack.push(inc);
                    }
                }
            }
        }
    }
    false
}
