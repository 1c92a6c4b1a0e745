//! Test harness: a headless lavapipe device with validation + synchronization validation,
//! and helpers to compare images. Any recorded validation message fails the test.
#![allow(dead_code)]

use std::mem::ManuallyDrop;
use std::path::PathBuf;
use std::sync::Arc;
use vkdefer::render::{Capture, RenderedFrame, Renderer, Settings};
use vkdefer::scene::Scene;
use vkdefer::vk::{Device, DeviceChoice, Instance, InstanceDesc, MessageLog, ValidationMessage};

pub mod help;
pub mod oracle;

use glam::Vec3;
use vkdefer::scene::{Attenuation, Light, LightKind};

/// A point light at `p` of colour `c` and range `r` (intensity 4; casts shadows when on).
pub fn point(p: Vec3, c: Vec3, r: f32) -> Light {
    Light {
        kind: LightKind::Point {
            position: p,
            attenuation: Attenuation { constant: 1.0, linear: 2.0 / r, quadratic: 1.0 / (r * r) },
            radius: Some(r),
        },
        color: c,
        intensity: 4.0,
        shadows: true,
    }
}

/// A spot light at `p` shining along `dir`, range `r`, outer half angle `outer` degrees.
pub fn spot(p: Vec3, dir: Vec3, c: Vec3, r: f32, outer: f32) -> Light {
    Light {
        kind: LightKind::Spot {
            position: p,
            direction: dir,
            attenuation: Attenuation { constant: 1.0, linear: 0.2, quadratic: 0.1 },
            radius: Some(r),
            inner_deg: outer * 0.6,
            outer_deg: outer,
            exponent: None,
        },
        color: c,
        intensity: 4.0,
        shadows: true,
    }
}

/// A fresh instance (validation and synchronization validation on) and device, with its
/// message log. For tests that provoke messages on purpose; the others use [`Gpu`].
pub fn validated_device() -> (Arc<Device>, Arc<MessageLog>) {
    let _ = env_logger::builder().is_test(true).try_init();
    let instance =
        Instance::new(&InstanceDesc { validation: true, extensions: vec![] }).expect("Vulkan instance with validation");
    let log = instance.messages().clone();
    let choice = std::env::var("VKDEFER_TEST_DEVICE").ok().map(|s| s.parse().unwrap()).unwrap_or(DeviceChoice::Auto);
    let device = Device::new(instance, &choice, &[]).expect("Vulkan device");
    (device, log)
}

/// Panics with every message in `msgs` (the harness's one rule: any message fails).
pub fn fail_on_messages(msgs: &[ValidationMessage]) {
    if !msgs.is_empty() {
        let text: Vec<String> = msgs.iter().map(|m| m.to_string()).collect();
        panic!("{} validation message(s):\n{}", msgs.len(), text.join("\n"));
    }
}

/// A validated device. Dropping it (or [`Gpu::finish`], which says so at the end of a
/// test) drops the device and instance and fails on any message, including objects and
/// allocations still alive at destruction. A test that forgets `finish()` is checked all
/// the same; one that is already panicking is not checked again (no double panic).
pub struct Gpu {
    /// Dropped by hand in `Drop`, before the log is checked.
    pub device: ManuallyDrop<Arc<Device>>,
    pub log: Arc<MessageLog>,
}

impl Gpu {
    pub fn new() -> Gpu {
        let (device, log) = validated_device();
        Gpu { device: ManuallyDrop::new(device), log }
    }

    /// Panics with every message recorded so far.
    pub fn assert_clean(&self) {
        fail_on_messages(&self.log.messages());
    }

    /// Drops the device (and instance, if nothing else holds it) and checks the log.
    pub fn finish(self) {
        drop(self);
    }

    /// Renders one frame and checks validation.
    pub fn render(&self, settings: &Settings, scene: &Scene, w: u32, h: u32) -> RenderedFrame {
        let frame = {
            let mut r = Renderer::new(&self.device, settings, scene).expect("renderer");
            r.render(w, h).expect("render")
        };
        self.assert_clean();
        frame
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        // SAFETY: taken exactly once, here; the field is not used afterwards.
        let device = unsafe { ManuallyDrop::take(&mut self.device) };
        let holders = Arc::strong_count(&device);
        drop(device);
        if std::thread::panicking() {
            return; // the test has failed already; a second panic would abort
        }
        assert_eq!(holders, 1, "something still holds the device at the end of the test");
        fail_on_messages(&self.log.messages());
    }
}

/// The images and render passes a renderer with `settings` creates for one w x h frame,
/// as passed to Vulkan (the device's creation record, not the plan's description).
pub fn created_for(gpu: &Gpu, settings: &Settings, scene: &Scene, w: u32, h: u32) -> Vec<vkdefer::vk::Created> {
    gpu.device.record_creations(true);
    {
        let mut r = Renderer::new(&gpu.device, settings, scene).expect("renderer");
        r.render(w, h).expect("render");
    }
    let c = gpu.device.creations();
    gpu.device.record_creations(false);
    gpu.assert_clean();
    c
}

/// The shared third-party assets (`../shared/assets`, next to the checkout);
/// `VKDEFER_TEST_ASSETS` points the tests elsewhere.
pub const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/assets");

/// The assets folder. Panics, naming what is missing, when the folder or any of the
/// files `required` (relative to it) is absent: a checkout without the assets cannot
/// report green.
pub fn assets(required: &[&str]) -> PathBuf {
    let dir = std::env::var_os("VKDEFER_TEST_ASSETS").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(ASSETS));
    assert!(
        dir.is_dir(),
        "missing the shared assets folder {} (these tests need the ../shared checkout next to this one, \
         with assets/README.txt's models and obj-test-corpora)",
        dir.display()
    );
    let missing: Vec<&str> = required.iter().copied().filter(|r| !dir.join(r).exists()).collect();
    assert!(missing.is_empty(), "missing from the shared assets at {}: {}", dir.display(), missing.join(", "));
    dir
}

/// The `vkdefer` binary with validation on (`VKDEFER_VALIDATION=1`) and `RUST_LOG=warn`
/// (its default, made explicit): every validation message and allocator leak report then
/// reaches stderr as a log line, including those at device and instance destruction,
/// which come after the binary's own check of its message log.
pub fn vkdefer_command() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_vkdefer"));
    c.env("VKDEFER_VALIDATION", "1").env("RUST_LOG", "warn").env("RUST_BACKTRACE", "1");
    c
}

/// Fails unless the command succeeded and its stderr holds no validation message and no
/// leak report from any point of the run, teardown included (see [`vkdefer_command`]).
pub fn assert_clean_run(o: &std::process::Output, what: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{what} failed: {stderr}");
    let bad: Vec<&str> = stderr
        .lines()
        .filter(|l| {
            l.starts_with("validation:")
                || l.contains("vkdefer::vk")
                || l.contains("gpu_allocator")
                || l.contains("leak detected")
                || l.contains("VUID")
                || l.starts_with("[ERROR")
                || l.starts_with("[WARN")
        })
        .collect();
    assert!(bad.is_empty(), "{what}: validation or leak reports on stderr:\n{}", bad.join("\n"));
}

pub fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("test-images");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// IEEE half → f32.
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1f) as i32;
    let man = (h & 0x3ff) as f32;
    sign * match exp {
        0 => man * 2f32.powi(-24),
        31 => {
            if man == 0.0 {
                f32::INFINITY
            } else {
                f32::NAN
            }
        }
        e => (1.0 + man / 1024.0) * 2f32.powi(e - 15),
    }
}

/// RGBA of an RGBA16F capture texel.
pub fn rgba16f(c: &Capture, x: u32, y: u32) -> [f32; 4] {
    let t = c.texel(x, y);
    [0, 1, 2, 3].map(|i| f16_to_f32(u16::from_le_bytes([t[2 * i], t[2 * i + 1]])))
}

/// RGBA of an RGBA32F capture texel.
pub fn rgba32f(c: &Capture, x: u32, y: u32) -> [f32; 4] {
    let t = c.texel(x, y);
    [0, 1, 2, 3].map(|i| f32::from_le_bytes([t[4 * i], t[4 * i + 1], t[4 * i + 2], t[4 * i + 3]]))
}

/// Image comparison: PSNR (dB, RGB) and the largest channel difference (0..255),
/// ignoring pixels where `mask` is false. Writes both images and a difference image
/// when `label` is given and the comparison fails the caller's tolerance.
pub struct Diff {
    pub psnr: f64,
    pub max: u8,
    pub differing: usize,
}

pub fn diff(a: &image::RgbaImage, b: &image::RgbaImage, mask: impl Fn(u32, u32) -> bool) -> Diff {
    assert_eq!(a.dimensions(), b.dimensions());
    let mut se = 0f64;
    let mut n = 0usize;
    let mut max = 0u8;
    let mut differing = 0;
    for (x, y, pa) in a.enumerate_pixels() {
        if !mask(x, y) {
            continue;
        }
        let pb = b.get_pixel(x, y);
        let mut px_max = 0;
        for c in 0..3 {
            let d = pa[c].abs_diff(pb[c]);
            px_max = px_max.max(d);
            se += (d as f64).powi(2);
            n += 1;
        }
        if px_max > 0 {
            differing += 1;
        }
        max = max.max(px_max);
    }
    let mse = se / n.max(1) as f64;
    let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() };
    Diff { psnr, max, differing }
}

/// Saves a, b and |a − b| × 16 under the test output folder; returns the folder.
pub fn save_diff(label: &str, a: &image::RgbaImage, b: &image::RgbaImage) -> PathBuf {
    let dir = out_dir();
    a.save(dir.join(format!("{label}-a.png"))).unwrap();
    b.save(dir.join(format!("{label}-b.png"))).unwrap();
    let d = image::RgbaImage::from_fn(a.width(), a.height(), |x, y| {
        let (pa, pb) = (a.get_pixel(x, y), b.get_pixel(x, y));
        image::Rgba(
            [0, 1, 2]
                .map(|c| pa[c].abs_diff(pb[c]).saturating_mul(16))
                .into_iter()
                .chain([255])
                .collect::<Vec<_>>()
                .try_into()
                .unwrap(),
        )
    });
    d.save(dir.join(format!("{label}-diff.png"))).unwrap();
    dir
}

/// Pixels within `r` of a pixel where `edge` differs from its neighbour are masked out.
pub fn rim_mask(edge: &[bool], w: u32, h: u32, r: i32) -> Vec<bool> {
    let mut keep = vec![true; (w * h) as usize];
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let i = (y * w as i32 + x) as usize;
            let e = edge[i];
            let boundary = [(1, 0), (0, 1), (-1, 0), (0, -1)].iter().any(|(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                nx >= 0 && ny >= 0 && nx < w as i32 && ny < h as i32 && edge[(ny * w as i32 + nx) as usize] != e
            });
            if boundary {
                for oy in -r..=r {
                    for ox in -r..=r {
                        let (nx, ny) = (x + ox, y + oy);
                        if nx >= 0 && ny >= 0 && nx < w as i32 && ny < h as i32 {
                            keep[(ny * w as i32 + nx) as usize] = false;
                        }
                    }
                }
            }
        }
    }
    keep
}
