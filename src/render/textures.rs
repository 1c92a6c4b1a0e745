//! Material textures on the GPU: one upload for all of a scene's textures, mipmaps made with
//! blits (a CPU box filter where the format cannot be blitted), one anisotropic sampler, and
//! 1×1 defaults for absent maps (white albedo/specular/alpha, flat normal).

use crate::scene::{SamplerDesc, TextureData, Wrap};
use crate::vk::{
    self as gpu, color_levels, image_barrier, Buffer, CommandContext, Device, Encoder, Image, ImageDesc, Sampler,
};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Which default stands in for an absent map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefaultTexture {
    White,
    FlatNormal,
}

/// All textures of a scene, then the defaults, uploaded and mipmapped.
pub struct TextureSet {
    pub images: Vec<Image>,
    pub white: Image,
    pub flat_normal: Image,
    /// The default sampler (repeat, linear), and one per other [`SamplerDesc`] the scene's
    /// materials use.
    pub sampler: Sampler,
    samplers: Vec<(SamplerDesc, Sampler)>,
}

impl TextureSet {
    pub fn new(device: &Arc<Device>, textures: &[TextureData]) -> gpu::Result<TextureSet> {
        let white = TextureData { name: "default white".into(), width: 1, height: 1, rgba: vec![255; 4], srgb: false };
        let flat = TextureData {
            name: "default flat normal".into(),
            width: 1,
            height: 1,
            rgba: vec![128, 128, 255, 255],
            srgb: false,
        };
        let all: Vec<&TextureData> = textures.iter().chain([&white, &flat]).collect();
        let mut images = Vec::with_capacity(all.len());
        let mut staging = Vec::new();
        let ctx = CommandContext::new(device, "texture upload")?;
        let mut ctx = ctx;
        let enc = ctx.begin()?;
        for t in &all {
            let (img, bufs) = upload(device, &enc, t)?;
            images.push(img);
            staging.extend(bufs);
        }
        ctx.submit_and_wait()?;
        drop(staging);
        let flat_normal = images.pop().expect("pushed");
        let white = images.pop().expect("pushed");
        let sampler = material_sampler(device, SamplerDesc::default())?;
        Ok(TextureSet { images, white, flat_normal, sampler, samplers: Vec::new() })
    }

    /// Creates the samplers of `descs` not made yet (the default one always exists).
    pub fn add_samplers(&mut self, device: &Arc<Device>, descs: &[SamplerDesc]) -> gpu::Result<()> {
        for &d in descs {
            if d != SamplerDesc::default() && !self.samplers.iter().any(|(k, _)| *k == d) {
                self.samplers.push((d, material_sampler(device, d)?));
            }
        }
        Ok(())
    }

    /// The sampler of `desc` (made by [`TextureSet::add_samplers`]; the default otherwise).
    pub fn sampler(&self, desc: SamplerDesc) -> vk::Sampler {
        self.samplers.iter().find(|(k, _)| *k == desc).map_or(self.sampler.raw, |(_, s)| s.raw)
    }

    /// The view of texture `index`, or of the default.
    pub fn view(&self, index: Option<usize>, default: DefaultTexture) -> vk::ImageView {
        match index.and_then(|i| self.images.get(i)) {
            Some(img) => img.view.raw,
            None => match default {
                DefaultTexture::White => self.white.view.raw,
                DefaultTexture::FlatNormal => self.flat_normal.view.raw,
            },
        }
    }
}

/// A material sampler: trilinear minification, `desc`'s wrapping and magnification.
/// Anisotropic filtering where the device has it, except on CPU devices (lavapipe), where it
/// multiplies the geometry pass's cost several times over.
fn material_sampler(device: &Arc<Device>, desc: SamplerDesc) -> gpu::Result<Sampler> {
    let aniso = device.caps.sampler_anisotropy && device.info.kind != vk::PhysicalDeviceType::CPU;
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
    };
    let mag = if desc.nearest { vk::Filter::NEAREST } else { vk::Filter::LINEAR };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(mag)
        .min_filter(vk::Filter::LINEAR)
        .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
        .address_mode_u(wrap(desc.wrap_u))
        .address_mode_v(wrap(desc.wrap_v))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .anisotropy_enable(aniso)
        .max_anisotropy(if aniso { device.caps.max_anisotropy.min(8.0) } else { 1.0 })
        .max_lod(vk::LOD_CLAMP_NONE);
    let name = if desc == SamplerDesc::default() {
        "material sampler".to_string()
    } else {
        format!("material sampler {desc:?}")
    };
    Sampler::new(device, &info, &name)
}

/// Records the upload of one texture with its whole mip chain; returns the image and the
/// staging buffers that must live until the command buffer has run.
pub(super) fn upload(device: &Arc<Device>, enc: &Encoder, t: &TextureData) -> gpu::Result<(Image, Vec<Buffer>)> {
    let format = if t.srgb { vk::Format::R8G8B8A8_SRGB } else { vk::Format::R8G8B8A8_UNORM };
    let levels = crate::scene::texture::mip_levels(t.width, t.height);
    let blit = device.format_features(format).contains(
        vk::FormatFeatureFlags::BLIT_SRC
            | vk::FormatFeatureFlags::BLIT_DST
            | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR,
    );
    let image = Image::new(
        device,
        &ImageDesc {
            name: &t.name,
            extent: vk::Extent2D { width: t.width, height: t.height },
            format,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
            mip_levels: levels,
            samples: 1,
            lazy: false,
            cube: false,
        },
    )?;
    // Level data: level 0 always; every level on the CPU when the GPU cannot blit the format.
    let cpu_levels: Vec<(Vec<u8>, u32, u32)> = if blit {
        vec![(t.rgba.clone(), t.width, t.height)]
    } else {
        crate::scene::texture::mip_chain(t).into_iter().map(|l| (l.rgba, l.width, l.height)).collect()
    };
    use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
    let all = color_levels(0, levels);
    let to_dst =
        image_barrier(image.raw, all, (L::UNDEFINED, L::TRANSFER_DST_OPTIMAL), (A::empty(), A::TRANSFER_WRITE));
    enc.barrier(S::TOP_OF_PIPE, S::TRANSFER, &[], &[to_dst]);
    let mut staging = Vec::new();
    for (level, (data, w, h)) in cpu_levels.iter().enumerate() {
        let usage = vk::BufferUsageFlags::TRANSFER_SRC;
        let mut buf =
            Buffer::new(device, data.len() as u64, usage, MemoryLocation::CpuToGpu, &format!("{} staging", t.name))?;
        buf.write(0, data)?;
        enc.copy_buffer_to_level(&buf, image.raw, level as u32, vk::Extent2D { width: *w, height: *h });
        staging.push(buf);
    }
    let to_read = |range, from, access| {
        image_barrier(image.raw, range, (from, L::SHADER_READ_ONLY_OPTIMAL), (access, A::SHADER_READ))
    };
    if !blit {
        enc.barrier(S::TRANSFER, S::FRAGMENT_SHADER, &[], &[to_read(all, L::TRANSFER_DST_OPTIMAL, A::TRANSFER_WRITE)]);
        return Ok((image, staging));
    }
    // Each level is blitted from the one above, which moves to TRANSFER_SRC first.
    let mut size = vk::Extent2D { width: t.width, height: t.height };
    for level in 1..levels {
        let above = color_levels(level - 1, 1);
        let src = image_barrier(
            image.raw,
            above,
            (L::TRANSFER_DST_OPTIMAL, L::TRANSFER_SRC_OPTIMAL),
            (A::TRANSFER_WRITE, A::TRANSFER_READ),
        );
        enc.barrier(S::TRANSFER, S::TRANSFER, &[], &[src]);
        let next = vk::Extent2D { width: (size.width / 2).max(1), height: (size.height / 2).max(1) };
        enc.blit_mip(image.raw, level, size, next);
        size = next;
    }
    // Levels 0..n-1 are TRANSFER_SRC, the last one TRANSFER_DST.
    let mut to_shader = Vec::new();
    if levels > 1 {
        to_shader.push(to_read(color_levels(0, levels - 1), L::TRANSFER_SRC_OPTIMAL, A::TRANSFER_READ));
    }
    to_shader.push(to_read(color_levels(levels - 1, 1), L::TRANSFER_DST_OPTIMAL, A::TRANSFER_WRITE));
    enc.barrier(S::TRANSFER, S::FRAGMENT_SHADER, &[], &to_shader);
    Ok((image, staging))
}

/// Reads mip `level` of a sampled RGBA8 texture back (tightly packed), e.g. to check mipmaps.
/// The image is in SHADER_READ_ONLY_OPTIMAL before and after.
pub fn read_level(device: &Arc<Device>, image: &Image, level: u32) -> gpu::Result<Vec<u8>> {
    use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
    let extent =
        vk::Extent2D { width: (image.extent.width >> level).max(1), height: (image.extent.height >> level).max(1) };
    let size = extent.width as u64 * extent.height as u64 * 4;
    let buffer =
        Buffer::new(device, size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, "mip readback")?;
    let range = color_levels(level, 1);
    let to_src = image_barrier(
        image.raw,
        range,
        (L::SHADER_READ_ONLY_OPTIMAL, L::TRANSFER_SRC_OPTIMAL),
        (A::SHADER_READ, A::TRANSFER_READ),
    );
    let back = image_barrier(
        image.raw,
        range,
        (L::TRANSFER_SRC_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL),
        (A::TRANSFER_READ, A::SHADER_READ),
    );
    let host = vk::MemoryBarrier::default().src_access_mask(A::TRANSFER_WRITE).dst_access_mask(A::HOST_READ);
    CommandContext::new(device, "mip readback")?.run(|enc| {
        enc.barrier(S::FRAGMENT_SHADER, S::TRANSFER, &[], &[to_src]);
        enc.copy_level_to_buffer(image.raw, vk::ImageAspectFlags::COLOR, level, extent, &buffer);
        enc.barrier(S::TRANSFER, S::FRAGMENT_SHADER | S::HOST, &[host], &[back]);
    })?;
    Ok(buffer.mapped().map(|m| m[..size as usize].to_vec()).unwrap_or_default())
}
