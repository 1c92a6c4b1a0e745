//! `vkdefer gallery`: every glTF model of a folder in the Khronos layout
//! (`MODEL/glTF/*.gltf`, `MODEL/screenshot/screenshot.png|jpg`) rendered on the default
//! stage beside its reference screenshot, into one labelled PNG contact sheet.

use super::args::{check_validation, open_device, GpuArgs};
use crate::cli::Result;
use anyhow::{bail, Context as _};
use clap::Args;
use image::{Rgba, RgbaImage};
use std::path::{Path, PathBuf};
use vkdefer::render::Renderer;
use vkdefer::scene::builtin::stage_with_model;
use vkdefer::scene::gltf::load_gltf;
use vkdefer::scene::LoadOptions;
use vkdefer::settings::Settings;

#[derive(Args, Clone)]
pub(crate) struct GalleryArgs {
    #[command(flatten)]
    pub(crate) gpu: GpuArgs,
    /// Folder of models in the Khronos sample layout.
    #[arg(long, value_name = "DIR", default_value = "../shared/assets/gltf")]
    pub(crate) models: PathBuf,
    /// Output PNG: pairs of (vkdefer, reference) under each model's name.
    #[arg(long, short, default_value = "gallery.png")]
    pub(crate) out: PathBuf,
    /// Side of each square picture in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(64..=1024))]
    pub(crate) cell: u32,
    /// Pairs per row of the sheet.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub(crate) columns: u32,
}

/// (name, model file, reference screenshot if any) of every model under `dir`, by name.
fn models(dir: &Path) -> Result<Vec<(String, PathBuf, Option<PathBuf>)>> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("cannot read the models folder {}", dir.display()))?;
    let mut out = Vec::new();
    for e in entries {
        let folder = e?.path();
        let Ok(files) = std::fs::read_dir(folder.join("glTF")) else { continue };
        let mut gltf: Vec<PathBuf> = files
            .filter_map(|f| f.ok().map(|f| f.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "gltf"))
            .collect();
        gltf.sort();
        let Some(file) = gltf.into_iter().next() else { continue };
        let shot =
            ["screenshot.png", "screenshot.jpg"].iter().map(|s| folder.join("screenshot").join(s)).find(|p| p.exists());
        let name = folder.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        out.push((name, file, shot));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    if out.is_empty() {
        bail!("{}: no MODEL/glTF/*.gltf in this folder", dir.display());
    }
    Ok(out)
}

pub(crate) fn gallery(args: &GalleryArgs) -> Result<()> {
    let list = models(&args.models)?;
    let device = open_device(&args.gpu)?;
    // Lit as `render --model` lights a model: the staged environment where it exists, metered.
    let environment = vkdefer::scene::environment::staged().map_err(anyhow::Error::msg)?;
    let cell = args.cell;
    let label = 2 * GLYPH_H + 8;
    let columns = args.columns.min(list.len() as u32);
    let rows = (list.len() as u32).div_ceil(columns);
    let mut sheet = RgbaImage::from_pixel(columns * 2 * cell, rows * (cell + label), Rgba([24, 24, 28, 255]));
    for (i, (name, file, shot)) in list.iter().enumerate() {
        let t0 = std::time::Instant::now();
        let (x0, y0) = ((i as u32 % columns) * 2 * cell, (i as u32 / columns) * (cell + label));
        draw_text(&mut sheet, x0 + 4, y0 + 4, 2, &name.to_uppercase());
        let picture = match load_gltf(file, &LoadOptions::default()) {
            Ok(model) => {
                let mut scene = stage_with_model(model, false);
                scene.environment = environment.clone();
                let mut settings = Settings { auto_exposure: environment.is_some(), ..Settings::default() };
                settings.shadows.size = settings.shadows.size.for_frame(cell, cell);
                let mut renderer = Renderer::new(&device, &settings, &scene)?;
                renderer.render(cell, cell)?.image
            }
            Err(e) => {
                eprintln!("gallery: {e}");
                RgbaImage::from_pixel(cell, cell, Rgba([120, 0, 0, 255]))
            }
        };
        image::imageops::overlay(&mut sheet, &picture, x0 as i64, (y0 + label) as i64);
        match shot.as_ref().map(|p| (p, image::open(p).map(|i| i.to_rgba8()))) {
            Some((_, Ok(reference))) => {
                let fitted = fit(&reference, cell);
                let (dx, dy) = ((cell - fitted.width()) / 2, (cell - fitted.height()) / 2);
                image::imageops::overlay(&mut sheet, &fitted, (x0 + cell + dx) as i64, (y0 + label + dy) as i64);
            }
            Some((p, Err(e))) => eprintln!("gallery: {}: {e}", p.display()),
            None => draw_text(&mut sheet, x0 + cell + 8, y0 + label + cell / 2, 1, "NO REFERENCE"),
        }
        eprintln!("gallery: {}/{} {name} ({:.1} s)", i + 1, list.len(), t0.elapsed().as_secs_f64());
    }
    check_validation(&device)?;
    sheet.save(&args.out).with_context(|| format!("cannot write {}", args.out.display()))?;
    println!("wrote {} ({} models, {}x{})", args.out.display(), list.len(), sheet.width(), sheet.height());
    Ok(())
}

/// `img` scaled to fit a `side` square, aspect kept.
fn fit(img: &RgbaImage, side: u32) -> RgbaImage {
    let s = side as f32 / img.width().max(img.height()) as f32;
    let (w, h) = (((img.width() as f32 * s) as u32).max(1), ((img.height() as f32 * s) as u32).max(1));
    image::imageops::resize(img, w, h, image::imageops::FilterType::Triangle)
}

const GLYPH_W: u32 = 5;
const GLYPH_H: u32 = 7;

/// A 5×7 pixel font for the labels: rows top to bottom, bit 4 the leftmost column.
fn glyph(c: char) -> [u8; 7] {
    match c {
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '-' => [0, 0, 0, 0x1F, 0, 0, 0],
        '_' => [0, 0, 0, 0, 0, 0, 0x1F],
        '.' => [0, 0, 0, 0, 0, 0x0C, 0x0C],
        _ => [0; 7],
    }
}

/// Writes `text` in white at (x, y), each font pixel `scale`×`scale`, clipped to the image.
fn draw_text(img: &mut RgbaImage, x: u32, y: u32, scale: u32, text: &str) {
    for (i, c) in text.chars().enumerate() {
        let gx = x + i as u32 * (GLYPH_W + 1) * scale;
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..GLYPH_W {
                if bits & (0x10 >> col) == 0 {
                    continue;
                }
                for (dx, dy) in (0..scale * scale).map(|k| (k % scale, k / scale)) {
                    let (px, py) = (gx + col * scale + dx, y + row as u32 * scale + dy);
                    if px < img.width() && py < img.height() {
                        img.put_pixel(px, py, Rgba([235, 235, 235, 255]));
                    }
                }
            }
        }
    }
}
