//! The README's anti-aliasing picture and its numbers: the built-in scene (without SSAO and
//! bloom, which differ with the render size) at 1280x720 without
//! anti-aliasing, with FXAA, with TAA, and with TAA upsampling from render scales 0.5, 0.35
//! and 0.25 (each TAA image after one jitter cycle of a still camera, as `vkdefer render
//! --aa taa` writes it). Prints each frame's PSNR against native TAA, and writes a
//! 3x-magnified crop of the first four to `docs/images/aa-<name>.png` (the README's picture). (Against a supersampled frame
//! the built-in scene says little: a frame rendered 4x larger reads finer mips of every
//! texture, so it differs from any 1280x720 frame by its textures' sharpness more than by
//! aliasing; `tests/taa.rs` measures aliasing on untextured edges.)
//!
//! `cargo run --release --example aa_crops [OUT_DIR]`

use std::path::PathBuf;
use vkdefer::render::{psnr, Antialias, Renderer, Settings};
use vkdefer::scene::builtin;
use vkdefer::settings::ShadowSize;
use vkdefer::vk::{Device, DeviceChoice, Instance, InstanceDesc};

const W: u32 = 1280;
const H: u32 = 720;
/// The crop: the checkered sphere's outline, the brick box's edges and the floor's horizon.
const CROP: (u32, u32, u32, u32) = (560, 230, 160, 100);
const MAGNIFY: u32 = 3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "docs/images".into()));
    std::fs::create_dir_all(&out)?;
    let instance =
        Instance::new(&InstanceDesc { validation: InstanceDesc::validation_from_env(false), extensions: vec![] })?;
    let device = Device::new(instance, &DeviceChoice::Auto, &[])?;
    let scene = builtin::default_scene();
    let mut base = Settings::default();
    builtin::default_settings().apply(&mut base);
    // SSAO and bloom follow the render size (their kernels are in pixels): without them the
    // frames differ by their sampling only.
    base.ssao.enabled = false;
    base.bloom.enabled = false;
    let render = |settings: &Settings, w: u32, h: u32| -> Result<image::RgbaImage, Box<dyn std::error::Error>> {
        let mut s = settings.clone();
        s.shadows.size = ShadowSize::Auto.for_frame(W, H);
        let mut r = Renderer::new(&device, &s, &scene)?;
        let frames = if s.aa == Antialias::Taa { r.jitter_phases() } else { 1 };
        for _ in 1..frames {
            r.render(w, h)?;
        }
        Ok(r.render(w, h)?.image)
    };
    let taa = Settings { aa: Antialias::Taa, ..base.clone() };
    let native_taa = render(&taa, W, H)?;
    let cases: [(&str, Settings); 6] = [
        ("none", base.clone()),
        ("fxaa", Settings { aa: Antialias::Fxaa, ..base.clone() }),
        ("taa", taa.clone()),
        ("taa-0.5", Settings { render_scale: 0.5, ..taa.clone() }),
        ("taa-0.35", Settings { render_scale: 0.35, ..taa.clone() }),
        ("taa-0.25", Settings { render_scale: 0.25, ..taa.clone() }),
    ];
    println!("| image | PSNR vs native TAA |");
    println!("|---|---|");
    for (name, settings) in &cases {
        eprintln!("aa_crops: {name}");
        let img = if *name == "taa" { native_taa.clone() } else { render(settings, W, H)? };
        println!("| {name} | {:.2} dB |", psnr(&img, &native_taa));
        if matches!(*name, "taa-0.35" | "taa-0.25") {
            continue; // measured, not pictured
        }
        let (x, y, w, h) = CROP;
        let crop = image::imageops::crop_imm(&img, x, y, w, h).to_image();
        let big = image::imageops::resize(&crop, w * MAGNIFY, h * MAGNIFY, image::imageops::FilterType::Nearest);
        let path = out.join(format!("aa-{name}.png"));
        big.save(&path)?;
        eprintln!("aa_crops: wrote {}", path.display());
    }
    Ok(())
}
