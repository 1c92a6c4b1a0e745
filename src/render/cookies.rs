//! Spot-light cookies (projected textures) on the GPU: every cookie of the scene resized to
//! [`COOKIE_SIZE`]² and laid side by side in one sRGB strip (a 1×1 white stand-in without
//! cookies, so the frame set's binding 6 is always written), with a clamped bilinear
//! sampler. `shaders/common/lights.glsl` (`spot_cookie`) projects a spot light's cookie over
//! its outer cone along its axis; the light's `GpuLight::spot.z` is its cookie's place in the
//! strip (−1: none).

use crate::color::linear_to_srgb;
use crate::scene::{Cookie, TextureData};
use crate::vk::{self as gpu, CommandContext, Device, Image, Sampler};
use ash::vk;
use std::sync::Arc;

/// Texels per side of one cookie in the strip.
pub const COOKIE_SIZE: u32 = 256;

pub struct Cookies {
    pub image: Image,
    pub sampler: Sampler,
    /// Per scene light: its cookie's index in the strip, or −1.
    pub of_light: Vec<i32>,
}

/// `image` as COOKIE_SIZE² sRGB-encoded RGBA8 (alpha opaque).
fn square(image: &TextureData) -> Vec<u8> {
    let src = image::RgbaImage::from_raw(image.width, image.height, image.rgba.clone())
        .unwrap_or_else(|| image::RgbaImage::from_pixel(1, 1, image::Rgba([255; 4])));
    let sized = if src.dimensions() == (COOKIE_SIZE, COOKIE_SIZE) {
        src
    } else {
        image::imageops::resize(&src, COOKIE_SIZE, COOKIE_SIZE, image::imageops::FilterType::Triangle)
    };
    let mut out = sized.into_raw();
    for px in out.chunks_exact_mut(4) {
        if !image.srgb {
            for c in &mut px[..3] {
                *c = (linear_to_srgb(*c as f32 / 255.0) * 255.0).round() as u8;
            }
        }
        px[3] = 255;
    }
    out
}

impl Cookies {
    /// Uploads the cookies of a scene with `lights` lights.
    pub fn new(device: &Arc<Device>, cookies: &[Cookie], lights: usize) -> gpu::Result<Cookies> {
        let mut of_light = vec![-1; lights];
        let max = device.caps.max_image_dimension_2d;
        if cookies.len() as u64 * COOKIE_SIZE as u64 > max as u64 {
            return Err(gpu::Error::Unsupported(format!(
                "{} spot-light cookies need a {}-texel strip; the maximum image dimension of {} is {max}",
                cookies.len(),
                cookies.len() as u64 * COOKIE_SIZE as u64,
                device.info.name
            )));
        }
        let strip = if cookies.is_empty() {
            TextureData { name: "cookies (none)".into(), width: 1, height: 1, rgba: vec![255; 4], srgb: true }
        } else {
            let (n, size) = (cookies.len() as u32, COOKIE_SIZE as usize);
            let mut rgba = vec![0u8; n as usize * size * size * 4];
            for (k, cookie) in cookies.iter().enumerate() {
                if let Some(slot) = of_light.get_mut(cookie.light) {
                    *slot = k as i32;
                }
                let texels = square(&cookie.image);
                for y in 0..size {
                    let row = (y * n as usize + k) * size * 4;
                    rgba[row..row + size * 4].copy_from_slice(&texels[y * size * 4..(y + 1) * size * 4]);
                }
            }
            TextureData { name: "cookies".into(), width: n * COOKIE_SIZE, height: COOKIE_SIZE, rgba, srgb: true }
        };
        let mut ctx = CommandContext::new(device, "cookie upload")?;
        let (image, staging) = super::textures::upload(device, &ctx.begin()?, &strip)?;
        ctx.submit_and_wait()?;
        drop(staging);
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE);
        let sampler = Sampler::new(device, &info, "cookie sampler")?;
        Ok(Cookies { image, sampler, of_light })
    }
}
