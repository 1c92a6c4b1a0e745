//! Textures on the CPU: decoding image files, the reference mip chain, and the procedural
//! textures of the built-in showcase scene.
//!
//! # Normal-map convention
//!
//! Tangent-space normal maps store `(n + 1) / 2` in RGB with the OpenGL / glTF convention:
//! red points along +u (the tangent), green points *up in the image* (towards row 0, i.e.
//! towards decreasing v of the top-down UVs the meshes carry), blue out of the surface. The
//! procedural maps below follow it, as do the usual OBJ/glTF assets (e.g. the water bottle).
//! Since the vertex bitangent `cross(n, t) · w` points along +v (down in the image), a shader
//! decodes `n = T·x − B·y + N·z`.

use super::TextureData;
use crate::color::{linear_to_srgb, srgb_to_linear};
use glam::{Vec3, Vec4};
use std::path::Path;

/// Decodes an image file (PNG, JPEG or TGA) to tightly packed RGBA8. The error is a short
/// human-readable reason (the caller names the file).
pub fn decode(path: &Path, srgb: bool) -> Result<TextureData, String> {
    let reader = image::ImageReader::open(path).map_err(|e| e.to_string())?;
    let reader = reader.with_guessed_format().map_err(|e| e.to_string())?;
    let img = reader.decode().map_err(|e| e.to_string())?.to_rgba8();
    let (width, height) = img.dimensions();
    if width == 0 || height == 0 {
        return Err("image has no pixels".into());
    }
    Ok(TextureData { name: path.display().to_string(), width, height, rgba: img.into_raw(), srgb })
}

/// Number of mip levels of a full chain down to 1×1.
pub fn mip_levels(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// The full mip chain of `t`, level 0 (a copy of `t`) first and 1×1 last. Each level is a
/// 2×2 box filter of the one above (odd sizes clamp at the last row/column). sRGB textures
/// are filtered in linear space; alpha is always linear. Levels are filtered from full
/// precision, so rounding does not accumulate down the chain.
pub fn mip_chain(t: &TextureData) -> Vec<TextureData> {
    let mut chain = vec![t.clone()];
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    if w * h * 4 != t.rgba.len() || w == 0 || h == 0 {
        return chain; // malformed: nothing sensible to filter
    }
    let mut level = to_linear(t);
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        level = downsample(&level, w, h, nw, nh);
        (w, h) = (nw, nh);
        let name = format!("{} (mip {})", t.name, chain.len());
        chain.push(TextureData {
            name,
            width: w as u32,
            height: h as u32,
            rgba: from_linear(&level, t.srgb),
            srgb: t.srgb,
        });
    }
    chain
}

/// Texels as linear floats in [0, 1].
fn to_linear(t: &TextureData) -> Vec<Vec4> {
    let lut: Vec<f32> =
        (0..256).map(|i| if t.srgb { srgb_to_linear(i as f32 / 255.0) } else { i as f32 / 255.0 }).collect();
    t.rgba
        .chunks_exact(4)
        .map(|p| Vec4::new(lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize], p[3] as f32 / 255.0))
        .collect()
}

fn from_linear(texels: &[Vec4], srgb: bool) -> Vec<u8> {
    let q = |c: f32| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    let enc = |c: f32| if srgb { q(linear_to_srgb(c)) } else { q(c) };
    texels.iter().flat_map(|p| [enc(p.x), enc(p.y), enc(p.z), q(p.w)]).collect()
}

fn downsample(src: &[Vec4], w: usize, h: usize, nw: usize, nh: usize) -> Vec<Vec4> {
    let at = |x: usize, y: usize| src[y.min(h - 1) * w + x.min(w - 1)];
    let mut out = Vec::with_capacity(nw * nh);
    for y in 0..nh {
        for x in 0..nw {
            let (sx, sy) = (2 * x, 2 * y);
            out.push((at(sx, sy) + at(sx + 1, sy) + at(sx, sy + 1) + at(sx + 1, sy + 1)) * 0.25);
        }
    }
    out
}

/// A 1×1 texture of one RGBA8 value.
fn solid(name: &str, rgba: [u8; 4], srgb: bool) -> TextureData {
    TextureData { name: name.into(), width: 1, height: 1, rgba: rgba.to_vec(), srgb }
}

/// 1×1 tangent-space normal map pointing straight out of the surface.
pub fn flat_normal() -> TextureData {
    solid("flat normal", [128, 128, 255, 255], false)
}

/// 1×1 white (1.0 in both encodings, so usable as an sRGB or a linear default).
pub fn white() -> TextureData {
    solid("white", [255; 4], false)
}

/// 1×1 black with opaque alpha.
pub fn black() -> TextureData {
    solid("black", [0, 0, 0, 255], false)
}

/// The three maps of a procedural material: base colour (sRGB), normal (linear), and
/// roughness in green (linear; red 0, blue 0: a dielectric).
pub type MaterialMaps = (TextureData, TextureData, TextureData);

/// What a procedural pattern says about one texel.
struct Texel {
    /// Linear albedo.
    albedo: Vec3,
    /// How glossy the texel is, 0..1: the map's roughness is 1 − gloss.
    specular: f32,
    /// Height in texels (the normal map is its gradient).
    height: f32,
}

/// Clamps to a power of two in 16..=4096.
fn pot(size: u32) -> u32 {
    size.clamp(16, 4096).next_power_of_two()
}

/// Evaluates `texel(x, y, size)` at every texel and builds the three maps.
fn build(name: &str, size: u32, texel: impl Fn(u32, u32, u32) -> Texel) -> MaterialMaps {
    let n = size as usize;
    let texels: Vec<Texel> = (0..size * size).map(|i| texel(i % size, i / size, size)).collect();
    let albedo = texels.iter().flat_map(|t| rgb8(t.albedo.to_array().map(linear_to_srgb))).collect();
    let specular = texels.iter().flat_map(|t| rgb8([0.0, 1.0 - t.specular, 0.0])).collect();
    let heights: Vec<f32> = texels.iter().map(|t| t.height).collect();
    let normal = normals_from_heights(&heights, n).iter().flat_map(|v| rgb8((*v * 0.5 + 0.5).to_array())).collect();
    let tex =
        |kind: &str, rgba, srgb| TextureData { name: format!("{name} {kind}"), width: size, height: size, rgba, srgb };
    (tex("albedo", albedo, true), tex("normal", normal, false), tex("roughness", specular, false))
}

fn rgb8(c: [f32; 3]) -> [u8; 4] {
    let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    [q(c[0]), q(c[1]), q(c[2]), 255]
}

/// Tangent-space normals (OpenGL convention, see the module docs) of a tiling height field
/// of `n`×`n` texels, heights in texel units, by central differences with wrap-around.
fn normals_from_heights(h: &[f32], n: usize) -> Vec<Vec3> {
    let at = |x: usize, y: usize| h[(y % n) * n + (x % n)];
    (0..n * n)
        .map(|i| {
            let (x, y) = (i % n, i / n);
            let dx = (at(x + 1, y) - at(x + n - 1, y)) * 0.5;
            let dy = (at(x, y + 1) - at(x, y + n - 1)) * 0.5; // rows run down the image
            Vec3::new(-dx, dy, 1.0).normalize()
        })
        .collect()
}

/// Deterministic hash of two integers and a seed to [0, 1).
fn hash(x: u32, y: u32, seed: u32) -> f32 {
    let mut h = x.wrapping_mul(0x8da6_b343) ^ y.wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297a_2d39);
    h ^= h >> 15;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Smooth value noise with period `period` cells, sampled at cell coordinates (x, y).
fn noise(x: f32, y: f32, period: u32, seed: u32) -> f32 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (smooth(x - x0), smooth(y - y0));
    let cell = |dx: u32, dy: u32| {
        let cx = (x0 as i64 + dx as i64).rem_euclid(period as i64) as u32;
        let cy = (y0 as i64 + dy as i64).rem_euclid(period as i64) as u32;
        hash(cx, cy, seed)
    };
    let top = cell(0, 0) + (cell(1, 0) - cell(0, 0)) * fx;
    let bottom = cell(0, 1) + (cell(1, 1) - cell(0, 1)) * fx;
    top + (bottom - top) * fy
}

fn smooth(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    smooth((x - e0) / (e1 - e0))
}

/// Where a texel lies in a grid of cells: the cell, and the distance in texels to its nearest edge.
struct Cell {
    col: u32,
    row: u32,
    edge: f32,
}

/// Cell lookup in a `cols`×`rows` grid over a `size` texture; odd rows shift by `shift` cells.
fn cell(x: u32, y: u32, size: u32, cols: u32, rows: u32, shift: f32) -> Cell {
    let (u, v) = ((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32);
    let fy = v * rows as f32;
    let row = fy as u32 % rows;
    let fx = u * cols as f32 + if row % 2 == 1 { shift } else { 0.0 };
    let (cw, ch) = (size as f32 / cols as f32, size as f32 / rows as f32);
    let (lx, ly) = (fx.fract(), fy.fract());
    let edge = (lx.min(1.0 - lx) * cw).min(ly.min(1.0 - ly) * ch);
    Cell { col: fx as u32 % cols, row, edge }
}

/// Running-bond brick wall: 4 bricks across, 8 rows, with recessed mortar joints and bevelled
/// brick edges; tiles seamlessly. `size` is rounded to a power of two in 16..=4096.
pub fn brick(size: u32) -> MaterialMaps {
    build("brick", pot(size), |x, y, s| {
        let c = cell(x, y, s, 4, 8, 0.5);
        let (joint, bevel) = (s as f32 / 128.0, s as f32 / 96.0);
        let brick = smoothstep(joint, joint + bevel, c.edge);
        let grain = noise(x as f32 / 8.0, y as f32 / 8.0, s / 8, 7);
        let tint = 0.75 + 0.5 * hash(c.col, c.row, 1);
        let brick_albedo = Vec3::new(0.42, 0.14, 0.08) * tint * (0.85 + 0.3 * grain);
        let mortar = Vec3::new(0.45, 0.43, 0.40) * (0.9 + 0.2 * grain);
        Texel {
            albedo: mortar.lerp(brick_albedo, brick),
            specular: 0.03 + 0.1 * brick * grain,
            height: (brick * (0.9 + 0.1 * grain)) * bevel * 0.6,
        }
    })
}

/// Glossy square ceramic tiles, 4×4, with rounded edges and recessed grout; tiles seamlessly.
/// `size` is rounded to a power of two in 16..=4096.
pub fn tiles(size: u32) -> MaterialMaps {
    build("tiles", pot(size), |x, y, s| {
        let c = cell(x, y, s, 4, 4, 0.0);
        let (grout, round) = (s as f32 / 128.0, s as f32 / 48.0);
        let tile = smoothstep(grout, grout + round, c.edge).sqrt();
        let shade = 0.85 + 0.15 * hash(c.col, c.row, 2);
        let glaze = Vec3::new(0.75, 0.78, 0.8) * shade;
        let grout_albedo = Vec3::splat(0.25) * (0.9 + 0.2 * noise(x as f32 / 4.0, y as f32 / 4.0, s / 4, 3));
        Texel { albedo: grout_albedo.lerp(glaze, tile), specular: 0.05 + 0.7 * tile, height: tile * round * 0.5 }
    })
}

/// An 8×8 checkerboard, flat: light matte squares and dark glossy ones. `size` is rounded
/// to a power of two in 16..=4096.
pub fn checker(size: u32) -> MaterialMaps {
    build("checker", pot(size), |x, y, s| {
        let c = cell(x, y, s, 8, 8, 0.0);
        let dark = (c.col + c.row) % 2 == 1;
        let (albedo, specular) = if dark { (Vec3::splat(0.04), 0.6) } else { (Vec3::splat(0.7), 0.15) };
        Texel { albedo, specular, height: 0.0 }
    })
}

/// A window-frame cookie (a spot light's projected texture): four panes of light in a dark
/// frame with a cross bar, `size` texels square, linear.
pub fn window_cookie(size: u32) -> TextureData {
    let mut rgba = Vec::with_capacity((size * size * 4) as usize);
    for y in 0..size {
        for x in 0..size {
            let (u, v) = ((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32);
            let bar = |t: f32| !(0.12..=0.88).contains(&t) || (t - 0.5).abs() < 0.04;
            let c = if bar(u) || bar(v) { 20 } else { 255 };
            rgba.extend([c, c, c, 255]);
        }
    }
    TextureData { name: "window cookie".into(), width: size, height: size, rgba, srgb: false }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn average_linear(t: &TextureData) -> Vec4 {
        let texels = to_linear(t);
        texels.iter().copied().sum::<Vec4>() / texels.len() as f32
    }

    fn noisy(size: u32, srgb: bool) -> TextureData {
        let rgba = (0..size * size * 4).map(|i| (hash(i, 17, 5) * 256.0) as u8).collect();
        TextureData { name: "noise".into(), width: size, height: size, rgba, srgb }
    }

    #[test]
    fn mip_levels_keep_the_average_colour() {
        for (size, srgb) in [(64, false), (64, true), (512, false), (512, true)] {
            let t = noisy(size, srgb);
            let chain = mip_chain(&t);
            assert_eq!(chain.len() as u32, mip_levels(size, size));
            assert_eq!((chain.last().unwrap().width, chain.last().unwrap().height), (1, 1));
            let base = average_linear(&t);
            for (i, level) in chain.iter().enumerate() {
                let d = (average_linear(level) - base).abs().max_element();
                assert!(d <= 1.0 / 255.0, "{size} srgb {srgb} level {i}: average off by {}/255", d * 255.0);
            }
        }
    }

    #[test]
    fn procedural_mip_levels_keep_the_average_colour() {
        let (albedo, normal, specular) = brick(128);
        for t in [albedo, normal, specular] {
            let base = average_linear(&t);
            for level in mip_chain(&t) {
                assert!((average_linear(&level) - base).abs().max_element() <= 1.0 / 255.0, "{}", level.name);
            }
        }
    }

    #[test]
    fn mip_chain_handles_non_square_and_odd_sizes() {
        let t = TextureData { name: "r".into(), width: 5, height: 2, rgba: vec![200; 40], srgb: true };
        let sizes: Vec<_> = mip_chain(&t).iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(5, 2), (2, 1), (1, 1)]);
        // A constant colour stays exactly constant (the sRGB round trip is exact).
        assert!(mip_chain(&t).iter().all(|l| l.rgba.iter().all(|&c| c == 200)));
        assert_eq!(mip_levels(5, 2), 3);
        assert_eq!(mip_levels(1024, 1), 11);
        let bad = TextureData { name: "bad".into(), width: 4, height: 4, rgba: vec![0; 3], srgb: false };
        assert_eq!(mip_chain(&bad).len(), 1);
    }

    #[test]
    fn srgb_byte_round_trip_is_exact() {
        for i in 0..=255u8 {
            let c = srgb_to_linear(i as f32 / 255.0);
            assert_eq!((linear_to_srgb(c) * 255.0 + 0.5) as u8, i);
        }
        // Any inverse pair round-trips; these fixed points of IEC 61966-2-1 pin the curve.
        assert!((srgb_to_linear(0.5) - 0.214_041_1).abs() < 2e-6);
        assert!((srgb_to_linear(0.02) - 0.02 / 12.92).abs() < 1e-7);
        assert!((linear_to_srgb(0.18) - 0.461_356_1).abs() < 2e-6);
    }

    fn normal_at(t: &TextureData, x: u32, y: u32) -> Vec3 {
        let i = ((y * t.width + x) * 4) as usize;
        Vec3::new(t.rgba[i] as f32, t.rgba[i + 1] as f32, t.rgba[i + 2] as f32) / 255.0 * 2.0 - 1.0
    }

    #[test]
    fn brick_normals_follow_the_mortar_grooves() {
        let (albedo, normal, specular) = brick(256);
        assert!(albedo.srgb && !normal.srgb && !specular.srgb);
        assert_eq!((normal.width, normal.height, normal.rgba.len()), (256, 256, 256 * 256 * 4));
        // Row 0 spans y 0..32; its bricks span x 0..64. The horizontal joint at y = 32:
        // just above it the brick surface falls away downwards (normal tilts down the image,
        // green below 0.5); just below it the next brick rises (green above 0.5).
        assert!(normal_at(&normal, 20, 29).y < -0.2, "{}", normal_at(&normal, 20, 29));
        assert!(normal_at(&normal, 20, 34).y > 0.2, "{}", normal_at(&normal, 20, 34));
        // Vertical joint of row 0 at x = 64: the brick edge left of it faces +u, the one right of it −u.
        assert!(normal_at(&normal, 61, 16).x > 0.2);
        assert!(normal_at(&normal, 66, 16).x < -0.2);
        // Brick centre and the bottom of the joint are almost flat.
        assert!(normal_at(&normal, 32, 16).z > 0.95);
        assert!(normal_at(&normal, 20, 32).z > 0.95);
    }

    #[test]
    fn procedural_maps_are_deterministic_and_power_of_two() {
        assert_eq!(brick(100), brick(100));
        for (a, n, s) in [brick(100), tiles(100), checker(100)] {
            for t in [&a, &n, &s] {
                assert_eq!((t.width, t.height), (128, 128));
                assert_eq!(t.rgba.len(), 128 * 128 * 4);
            }
            // Normals are unit length (within quantisation) and face out of the surface.
            for i in 0..128 * 128 {
                let v = normal_at(&n, i % 128, i / 128);
                assert!((v.length() - 1.0).abs() < 0.02 && v.z > 0.3);
            }
        }
        let (_, flat, _) = checker(64);
        assert!(flat.rgba.chunks_exact(4).all(|p| p == [128, 128, 255, 255]));
        assert_eq!(tiles(0).0.width, 16);
        assert_eq!(flat_normal().rgba, [128, 128, 255, 255]);
        assert_eq!((white().rgba[0], black().rgba[0], black().rgba[3]), (255, 0, 255));
    }

    #[test]
    fn decode_reports_missing_and_garbage_files() {
        let dir = std::env::temp_dir().join(format!("vkdefer-texture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(decode(&dir.join("none.png"), true).is_err());
        let junk = dir.join("junk.png");
        std::fs::write(&junk, b"not an image").unwrap();
        assert!(decode(&junk, true).is_err());
        let png = dir.join("ok.png");
        image::RgbImage::from_pixel(3, 2, image::Rgb([10, 20, 30])).save(&png).unwrap();
        let t = decode(&png, true).unwrap();
        assert_eq!((t.width, t.height, &t.rgba[..4], t.srgb), (3, 2, &[10, 20, 30, 255][..], true));
    }
}
