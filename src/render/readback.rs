//! Frames read back from the GPU: the output image and, with capture on, the raw G-buffer.

use ash::vk;

/// The raw bytes of one captured attachment.
#[derive(Clone, Debug)]
pub struct Capture {
    pub name: String,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    /// Tightly packed texels (depth: f32 per texel).
    pub bytes: Vec<u8>,
}

impl Capture {
    /// Texel (x, y) as bytes.
    pub fn texel(&self, x: u32, y: u32) -> &[u8] {
        let bpp = self.bytes.len() / (self.width * self.height) as usize;
        let i = (y * self.width + x) as usize * bpp;
        &self.bytes[i..i + bpp]
    }
    /// Depth value at (x, y) of a depth capture.
    pub fn depth(&self, x: u32, y: u32) -> f32 {
        let t = self.texel(x, y);
        f32::from_le_bytes([t[0], t[1], t[2], t[3]])
    }
}

/// One rendered frame.
#[derive(Clone, Debug)]
pub struct RenderedFrame {
    pub image: image::RgbaImage,
    /// G-buffer targets then depth, when the renderer was built with capture on.
    pub captures: Vec<Capture>,
    pub stats: Option<super::FrameStats>,
}

impl RenderedFrame {
    pub fn capture(&self, name: &str) -> Option<&Capture> {
        self.captures.iter().find(|c| c.name == name)
    }
}

/// PSNR in dB of two same-sized RGBA images over the RGB channels (infinity when identical).
pub fn psnr(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let mut se = 0f64;
    let mut n = 0u64;
    for (pa, pb) in a.pixels().zip(b.pixels()) {
        for c in 0..3 {
            se += (pa[c] as f64 - pb[c] as f64).powi(2);
            n += 1;
        }
    }
    if se == 0.0 || n == 0 {
        return f64::INFINITY;
    }
    10.0 * (255.0f64 * 255.0 / (se / n as f64)).log10()
}
