//! Image-based lighting's precomputed data (`shaders/common/ibl.glsl`), built once per
//! environment when the renderer is made:
//! * the split-sum BRDF table (Karis 2013): for (n·v, perceptual roughness), the scale and
//!   bias of F0 and F90 in GGX + Smith (height-correlated) + Schlick single scattering
//!   under uniform light, importance-sampled;
//! * the environment's diffuse irradiance as nine spherical-harmonic coefficients
//!   (Ramamoorthi & Hanrahan 2001), convolved with the clamped cosine and divided by π;
//! * its specular radiance prefiltered with GGX into a cube, one roughness per mip
//!   (roughness = mip / (mips − 1); n = v = r as in the split sum), importance-sampled with
//!   mip-filtered samples (each sample reads the level of the equirectangular map whose
//!   texel covers the sample's solid angle; Křivánek & Colbert 2008).
//!
//! The SH and the prefiltered cube are cached on disk by the map's content hash
//! (`cache_dir`), so a second start with the same environment skips the precompute.
//!
//! On a CPU device the device *is* the CPU: the precompute runs here, in parallel (rayon),
//! in well under a second for the staged 1k map, and its result is deterministic, so tests
//! can check it against brute-force integration. Without an environment the table is still
//! made (the flat ambient light uses it) and a 1×1 black cube stands in for binding 8.

pub use crate::scene::environment::{direction_to_uv, uv_to_direction, Equirect};
use crate::vk::{self as gpu, image_barrier, Buffer, CommandContext, Device, Image, ImageDesc, Sampler};
use ash::vk;
use glam::{Vec2, Vec3};
use gpu_allocator::MemoryLocation;
use rayon::prelude::*;
use std::f32::consts::PI;
use std::sync::Arc;

/// Texels per side of the BRDF table.
pub const LUT_SIZE: u32 = 32;
/// Texels per side of the prefiltered cube's first mip.
pub const CUBE_SIZE: u32 = 128;
/// Mips of the prefiltered cube (128 down to 4 texels).
pub const CUBE_MIPS: u32 = 6;
/// Importance samples per texel of the BRDF table and of each prefiltered texel.
const LUT_SAMPLES: u32 = 512;
const PREFILTER_SAMPLES: u32 = 256;
/// The coarsest level of the equirectangular chain a prefilter sample reads: 32 texels
/// across (11° each). Coarser levels average the sky with the ground, and the lobe's rare
/// tail samples (which the mip filter sends there) would carry that mix far below the horizon.
const PREFILTER_MIN_WIDTH: u32 = 32;
/// Smallest perceptual roughness the BRDF takes (`MIN_ROUGHNESS` of brdf.glsl).
pub const MIN_ROUGHNESS: f32 = 0.045;

/// The world-space unit direction through texel coordinates `(s, t)` in −1..1 of cube face
/// `face` (+X, −X, +Y, −Y, +Z, −Z; s right, t down), the Vulkan cube-map convention.
pub fn cube_direction(face: usize, s: f32, t: f32) -> Vec3 {
    let d = match face {
        0 => Vec3::new(1.0, -t, -s),
        1 => Vec3::new(-1.0, -t, s),
        2 => Vec3::new(s, 1.0, t),
        3 => Vec3::new(s, -1.0, -t),
        4 => Vec3::new(s, -t, 1.0),
        _ => Vec3::new(-s, -t, -1.0),
    };
    d.normalize()
}

/// The i-th of n points of the Hammersley set in [0,1)².
fn hammersley(i: u32, n: u32) -> Vec2 {
    Vec2::new(i as f32 / n as f32, i.reverse_bits() as f32 * (1.0 / 4_294_967_296.0))
}

/// A half vector around +Z distributed as GGX's D(h) (n·h) for `alpha`, from `xi`.
fn importance_ggx(xi: Vec2, alpha: f32) -> Vec3 {
    let phi = 2.0 * PI * xi.x;
    let cos_theta = ((1.0 - xi.y) / (1.0 + (alpha * alpha - 1.0) * xi.y)).max(0.0).sqrt();
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

fn d_ggx(ndh: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let f = (ndh * a2 - ndh) * ndh + 1.0;
    a2 / (PI * f * f)
}

fn v_smith_correlated(ndv: f32, ndl: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = ndl * (ndv * ndv * (1.0 - a2) + a2).sqrt();
    let gl = ndv * (ndl * ndl * (1.0 - a2) + a2).sqrt();
    0.5 / (gv + gl).max(1e-7)
}

fn alpha_of(roughness: f32) -> f32 {
    let r = roughness.max(MIN_ROUGHNESS);
    r * r
}

/// The split-sum table: `LUT_SIZE`² (scale, bias) pairs, row = roughness, column = n·v, each
/// at its texel's centre.
pub fn brdf_lut() -> Vec<[f32; 2]> {
    (0..LUT_SIZE * LUT_SIZE)
        .into_par_iter()
        .map(|i| {
            let ndv = ((i % LUT_SIZE) as f32 + 0.5) / LUT_SIZE as f32;
            let roughness = ((i / LUT_SIZE) as f32 + 0.5) / LUT_SIZE as f32;
            brdf_scale_bias(ndv, roughness, LUT_SAMPLES)
        })
        .collect()
}

/// ∫ (1 − Fc) f n·l dl and ∫ Fc f n·l dl of the GGX specular lobe (F = 1) at n·v `ndv`,
/// with Schlick's weight Fc = (1 − v·h)⁵: what multiplies F0 and F90.
pub fn brdf_scale_bias(ndv: f32, roughness: f32, samples: u32) -> [f32; 2] {
    let alpha = alpha_of(roughness);
    let v = Vec3::new((1.0 - ndv * ndv).max(0.0).sqrt(), 0.0, ndv);
    let (mut a, mut b) = (0.0f32, 0.0f32);
    for k in 0..samples {
        let h = importance_ggx(hammersley(k, samples), alpha);
        let vdh = v.dot(h);
        let l = 2.0 * vdh * h - v;
        let (ndl, ndh) = (l.z, h.z);
        if ndl > 0.0 && vdh > 0.0 {
            // Sample weight f n·l / pdf with pdf = D n·h / (4 v·h), f = D V (F = 1).
            let g = v_smith_correlated(ndv, ndl, alpha) * 4.0 * ndl * vdh / ndh;
            let fc = (1.0 - vdh).powi(5);
            a += (1.0 - fc) * g;
            b += fc * g;
        }
    }
    [a / samples as f32, b / samples as f32]
}

/// The nine SH coefficients of irradiance / π (ibl.glsl's `env_irradiance` order: 1, y, z,
/// x, xy, yz, 3z² − 1, xz, x² − y²), projected from a level of at most 256 texels across.
pub fn irradiance_sh(env: &Equirect) -> [Vec3; 9] {
    let mut level = env.clone();
    while level.width > 256 {
        level = level.half();
    }
    let (w, h) = (level.width, level.height);
    // The midpoint rule's solid angles, scaled to sum to exactly 4π (a coarse map's rows
    // would otherwise over-count the sphere by a few percent).
    let row_omega = |y: u32| (2.0 * PI / w as f32) * (PI / h as f32) * ((y as f32 + 0.5) / h as f32 * PI).sin();
    let total: f32 = (0..h).map(|y| row_omega(y) * w as f32).sum();
    let norm = 4.0 * PI / total;
    let rows: Vec<[Vec3; 9]> = (0..h)
        .into_par_iter()
        .map(|y| {
            let d_omega = row_omega(y) * norm;
            let mut acc = [Vec3::ZERO; 9];
            for x in 0..w {
                let uv = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                let d = uv_to_direction(uv);
                let c = level.texels[(y * w + x) as usize] * d_omega;
                for (a, basis) in acc.iter_mut().zip(sh_basis(d)) {
                    *a += c * basis;
                }
            }
            acc
        })
        .collect();
    let mut l = [Vec3::ZERO; 9];
    for r in rows {
        for (a, b) in l.iter_mut().zip(r) {
            *a += b;
        }
    }
    // Irradiance = Σ Â_l L_lm Y_lm with Â = π, 2π/3, π/4; over π, each Y's constant folded in.
    let band = [1.0, 2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 0.25, 0.25, 0.25, 0.25, 0.25];
    let k = SH_CONSTANTS;
    std::array::from_fn(|i| l[i] * band[i] * k[i])
}

/// Constants of the real SH basis in `irradiance_sh`'s order (ibl.glsl multiplies the
/// polynomials only).
const SH_CONSTANTS: [f32; 9] =
    [0.282095, 0.488603, 0.488603, 0.488603, 1.092548, 1.092548, 0.315392, 1.092548, 0.546274];

fn sh_basis(d: Vec3) -> [f32; 9] {
    let k = SH_CONSTANTS;
    [
        k[0],
        k[1] * d.y,
        k[2] * d.z,
        k[3] * d.x,
        k[4] * d.x * d.y,
        k[5] * d.y * d.z,
        k[6] * (3.0 * d.z * d.z - 1.0),
        k[7] * d.x * d.z,
        k[8] * (d.x * d.x - d.y * d.y),
    ]
}

/// The prefiltered cube: per mip (`CUBE_SIZE` >> mip texels per side), six faces of RGB
/// texels, face after face, rows top-down.
pub fn prefilter(env: &Equirect) -> Vec<Vec<Vec3>> {
    let levels = mip_chain(env);
    (0..CUBE_MIPS)
        .map(|mip| {
            let size = (CUBE_SIZE >> mip).max(1);
            let roughness = mip as f32 / (CUBE_MIPS - 1) as f32;
            (0..6 * size * size)
                .into_par_iter()
                .map(|i| {
                    let (face, texel) = ((i / (size * size)) as usize, i % (size * size));
                    let s = ((texel % size) as f32 + 0.5) / size as f32 * 2.0 - 1.0;
                    let t = ((texel / size) as f32 + 0.5) / size as f32 * 2.0 - 1.0;
                    prefiltered(&levels, cube_direction(face, s, t), roughness, size)
                })
                .collect()
        })
        .collect()
}

/// `env` and its halvings down to one texel across: what the prefilter's samples read.
pub fn mip_chain(env: &Equirect) -> Vec<Equirect> {
    let mut levels = vec![env.clone()];
    while levels.last().is_some_and(|l| l.width > 1) {
        let next = levels.last().map(Equirect::half).unwrap_or_else(|| env.clone());
        levels.push(next);
    }
    levels
}

/// Trilinear read of the equirectangular mip chain at fractional level `lod`.
fn sample_levels(levels: &[Equirect], d: Vec3, lod: f32) -> Vec3 {
    let coarsest = levels.iter().rposition(|l| l.width >= PREFILTER_MIN_WIDTH).unwrap_or(0);
    let lod = lod.clamp(0.0, coarsest as f32);
    let (l0, f) = (lod.floor() as usize, lod.fract());
    let a = levels[l0].sample(d);
    if f <= 0.0 || l0 + 1 >= levels.len() {
        return a;
    }
    a.lerp(levels[l0 + 1].sample(d), f)
}

/// GGX-prefiltered radiance around `n` (= v = r) for `roughness`, written to a cube face of
/// `size` texels per side.
pub fn prefiltered(levels: &[Equirect], n: Vec3, roughness: f32, size: u32) -> Vec3 {
    let base = &levels[0];
    // Solid angle of one texel of level 0 (mean over the sphere) and of the cube face texel.
    let texel_omega = 4.0 * PI / (base.width * base.height) as f32;
    if roughness <= 0.0 {
        let face_omega = 4.0 * PI / (6 * size * size) as f32;
        return sample_levels(levels, n, 0.5 * (face_omega / texel_omega).log2().max(0.0));
    }
    let alpha = alpha_of(roughness);
    let up = if n.z.abs() < 0.999 { Vec3::Z } else { Vec3::X };
    let tx = up.cross(n).normalize();
    let ty = n.cross(tx);
    let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
    for k in 0..PREFILTER_SAMPLES {
        let h = importance_ggx(hammersley(k, PREFILTER_SAMPLES), alpha);
        let h = tx * h.x + ty * h.y + n * h.z;
        let ndh = n.dot(h).max(0.0);
        let l = 2.0 * ndh * h - n;
        let ndl = n.dot(l);
        if ndl > 0.0 {
            // pdf(l) = D n·h / (4 v·h) = D / 4 with n = v; the texel level covering 1 / (N pdf).
            let pdf = d_ggx(ndh, alpha) / 4.0;
            let sample_omega = 1.0 / (PREFILTER_SAMPLES as f32 * pdf + 1e-6);
            let lod = 0.5 * (sample_omega / texel_omega).log2();
            sum += sample_levels(levels, l, lod) * ndl;
            weight += ndl;
        }
    }
    if weight > 0.0 {
        sum / weight
    } else {
        base.sample(n)
    }
}

/// Bumped whenever what the precompute writes changes, so older cache files are not read.
const CACHE_VERSION: u64 = 1;

/// Where precomputed environments are kept: `$VKDEFER_CACHE_DIR`, else
/// `$XDG_CACHE_HOME/vkdefer`, else `~/.cache/vkdefer`.
fn cache_dir() -> Option<std::path::PathBuf> {
    if let Some(d) = std::env::var_os("VKDEFER_CACHE_DIR") {
        return Some(d.into());
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(std::path::PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| std::path::Path::new(&h).join(".cache")))?;
    Some(base.join("vkdefer"))
}

/// FNV-1a over the map's size and texels and the precompute's parameters.
fn content_hash(env: &Equirect) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h = (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for v in [
        CACHE_VERSION,
        env.width as u64,
        env.height as u64,
        CUBE_SIZE as u64,
        CUBE_MIPS as u64,
        PREFILTER_SAMPLES as u64,
    ] {
        eat(&v.to_le_bytes());
    }
    for t in &env.texels {
        for c in t.to_array() {
            eat(&c.to_le_bytes());
        }
    }
    h
}

type Precomputed = ([Vec3; 9], Vec<Vec<Vec3>>);

/// The SH and prefiltered cube of `env` from the disk cache (by content hash), or computed
/// by `compute` and written there. A cache that cannot be read or written is skipped.
fn cached_or(env: &Equirect, compute: impl FnOnce() -> Precomputed) -> Precomputed {
    let path = cache_dir().map(|d| d.join(format!("environment-{:016x}.bin", content_hash(env))));
    let floats_per_level = |mip: u32| 6 * ((CUBE_SIZE >> mip).max(1) as usize).pow(2) * 3;
    let expected = 27 + (0..CUBE_MIPS).map(floats_per_level).sum::<usize>();
    if let Some(bytes) = path.as_ref().and_then(|p| std::fs::read(p).ok()).filter(|b| b.len() == expected * 4) {
        let f: Vec<f32> = bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        let sh = std::array::from_fn(|i| Vec3::from_slice(&f[i * 3..i * 3 + 3]));
        let mut at = 27;
        let levels = (0..CUBE_MIPS)
            .map(|mip| {
                let n = floats_per_level(mip);
                let level = f[at..at + n].chunks_exact(3).map(Vec3::from_slice).collect();
                at += n;
                level
            })
            .collect();
        return (sh, levels);
    }
    let (sh, levels) = compute();
    if let Some(p) = &path {
        let mut bytes = Vec::with_capacity(expected * 4);
        for v in sh.iter().chain(levels.iter().flatten()) {
            for c in v.to_array() {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        // Written whole under a temporary name, then renamed: a reader never sees half a file.
        let tmp = p.with_extension(format!("tmp{}", std::process::id()));
        let written = p.parent().is_some_and(|d| std::fs::create_dir_all(d).is_ok())
            && std::fs::write(&tmp, &bytes).is_ok()
            && std::fs::rename(&tmp, p).is_ok();
        if !written {
            let _ = std::fs::remove_file(&tmp);
        }
    }
    (sh, levels)
}

/// The environment on the device: the BRDF table, the prefiltered cube and the SH
/// coefficients for the frame uniforms.
pub struct Environment {
    pub lut: Image,
    pub cube: Image,
    pub sampler: Sampler,
    /// Irradiance / π as SH9 (zero without an environment).
    pub sh: [Vec3; 9],
    /// Whether an environment lights the scene (`CFG_IBL`).
    pub enabled: bool,
    /// CPU milliseconds the precompute took.
    pub precompute_ms: f64,
}

fn f16_bytes(values: impl Iterator<Item = f32>) -> Vec<u8> {
    values.flat_map(|v| half::f16::from_f32(v).to_le_bytes()).collect()
}

impl Environment {
    /// Precomputes and uploads `env` (None: the flat ambient's table and a black stand-in).
    pub fn new(device: &Arc<Device>, env: Option<&Equirect>) -> gpu::Result<Environment> {
        let start = std::time::Instant::now();
        // The table depends on nothing but the BRDF: made once per process (the demo builds a
        // renderer for every settings change).
        static LUT: std::sync::OnceLock<Vec<[f32; 2]>> = std::sync::OnceLock::new();
        let lut = LUT.get_or_init(brdf_lut);
        let (sh, levels, size) = match env {
            Some(e) => {
                let (sh, levels) = cached_or(e, || (irradiance_sh(e), prefilter(e)));
                (sh, levels, CUBE_SIZE)
            }
            None => ([Vec3::ZERO; 9], vec![vec![Vec3::ZERO; 6]], 1),
        };
        let precompute_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut ctx = CommandContext::new(device, "environment upload")?;
        let lut_bytes = f16_bytes(lut.iter().flat_map(|v| *v));
        let cube_bytes: Vec<Vec<u8>> =
            levels.iter().map(|l| f16_bytes(l.iter().flat_map(|t| [t.x, t.y, t.z, 1.0]))).collect();
        let image = |name: &str, extent, format, mips, cube| {
            Image::new(
                device,
                &ImageDesc {
                    name,
                    extent,
                    format,
                    usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                    mip_levels: mips,
                    samples: 1,
                    lazy: false,
                    cube,
                },
            )
        };
        let square = |s: u32| vk::Extent2D { width: s, height: s };
        let lut_image = image("BRDF table", square(LUT_SIZE), vk::Format::R16G16_SFLOAT, 1, false)?;
        let cube = image("environment cube", square(size), vk::Format::R16G16B16A16_SFLOAT, levels.len() as u32, true)?;
        let total: usize = lut_bytes.len() + cube_bytes.iter().map(Vec::len).sum::<usize>();
        let mut staging = Buffer::new(
            device,
            total as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
            "environment staging",
        )?;
        staging.write(0, &lut_bytes)?;
        let mut offset = lut_bytes.len();
        let mut offsets = Vec::new();
        for b in &cube_bytes {
            staging.write(offset, b)?;
            offsets.push(offset);
            offset += b.len();
        }
        {
            use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
            let enc = ctx.begin()?;
            let to =
                |img: &Image, from, to, access: (A, A)| image_barrier(img.raw, img.full_range(), (from, to), access);
            enc.barrier(
                S::TOP_OF_PIPE,
                S::TRANSFER,
                &[],
                &[
                    to(&lut_image, L::UNDEFINED, L::TRANSFER_DST_OPTIMAL, (A::empty(), A::TRANSFER_WRITE)),
                    to(&cube, L::UNDEFINED, L::TRANSFER_DST_OPTIMAL, (A::empty(), A::TRANSFER_WRITE)),
                ],
            );
            enc.copy_buffer_to_layers(&staging, 0, lut_image.raw, 0, 1, square(LUT_SIZE));
            for (mip, &o) in offsets.iter().enumerate() {
                enc.copy_buffer_to_layers(&staging, o as u64, cube.raw, mip as u32, 6, square((size >> mip).max(1)));
            }
            let read = (A::TRANSFER_WRITE, A::SHADER_READ);
            enc.barrier(
                S::TRANSFER,
                S::FRAGMENT_SHADER,
                &[],
                &[
                    to(&lut_image, L::TRANSFER_DST_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL, read),
                    to(&cube, L::TRANSFER_DST_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL, read),
                ],
            );
        }
        ctx.submit_and_wait()?;
        drop(staging);
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(vk::LOD_CLAMP_NONE);
        let sampler = Sampler::new(device, &info, "environment sampler")?;
        Ok(Environment { lut: lut_image, cube, sampler, sh, enabled: env.is_some(), precompute_ms })
    }

    /// `FrameUniforms::env_sh` and `env_params` (x: the cube's last mip, y: intensity).
    pub fn uniforms(&self, intensity: f32) -> ([[f32; 4]; 9], [f32; 4]) {
        let sh = self.sh.map(|c| c.extend(0.0).to_array());
        (sh, [(self.cube.mip_levels - 1) as f32, intensity, 0.0, 0.0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_faces_and_equirect_round_trip() {
        // Face centres point along their axes.
        let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
        for (f, a) in axes.iter().enumerate() {
            assert!(cube_direction(f, 0.0, 0.0).distance(*a) < 1e-6, "face {f}");
        }
        // +Y face: t = -1 (its top row) lies towards -Z.
        assert!(cube_direction(2, 0.0, -1.0).z < 0.0);
        for d in [Vec3::new(0.3, 0.5, -0.8), Vec3::new(-0.9, -0.2, 0.1), Vec3::new(0.0, 0.1, 1.0)] {
            let d = d.normalize();
            assert!(uv_to_direction(direction_to_uv(d)).distance(d) < 1e-5, "{d}");
        }
        assert!((direction_to_uv(Vec3::NEG_Z).x - 0.5).abs() < 1e-6);
    }

    #[test]
    fn uniform_environment_irradiance_is_its_radiance() {
        // E = π L for uniform radiance L: irradiance / π = L whatever the normal.
        let sh = irradiance_sh(&Equirect::uniform(Vec3::splat(2.0)));
        assert!((sh[0].x - 2.0).abs() < 0.01, "{:?}", sh[0]);
        for c in &sh[1..] {
            assert!(c.abs().max_element() < 0.01, "{c:?}");
        }
    }
}
