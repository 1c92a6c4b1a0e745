//! Material textures on the GPU: one upload for all of a scene's textures, mipmaps made with
//! blits (a CPU box filter where the format cannot be blitted), one anisotropic sampler, and
//! 1×1 defaults for absent maps (white albedo/specular/alpha, flat normal).

use crate::scene::TextureData;
use crate::vk::{self as gpu, Buffer, CommandContext, Device, Image, ImageDesc, Sampler};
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
    pub sampler: Sampler,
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
        let cmd = ctx.begin()?;
        for t in &all {
            let (img, bufs) = upload(device, cmd, t)?;
            images.push(img);
            staging.extend(bufs);
        }
        ctx.submit_and_wait()?;
        drop(staging);
        let flat_normal = images.pop().expect("pushed");
        let white = images.pop().expect("pushed");
        // Anisotropic filtering where the device has it, except on CPU devices (lavapipe),
        // where it multiplies the geometry pass's cost several times over.
        let aniso = device.caps.sampler_anisotropy && device.info.kind != vk::PhysicalDeviceType::CPU;
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .address_mode_u(vk::SamplerAddressMode::REPEAT)
            .address_mode_v(vk::SamplerAddressMode::REPEAT)
            .address_mode_w(vk::SamplerAddressMode::REPEAT)
            .anisotropy_enable(aniso)
            .max_anisotropy(if aniso { device.caps.max_anisotropy.min(8.0) } else { 1.0 })
            .max_lod(vk::LOD_CLAMP_NONE);
        let sampler = Sampler::new(device, &info, "material sampler")?;
        Ok(TextureSet { images, white, flat_normal, sampler })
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

/// Records the upload of one texture with its whole mip chain; returns the image and the
/// staging buffers that must live until the command buffer has run.
fn upload(device: &Arc<Device>, cmd: vk::CommandBuffer, t: &TextureData) -> gpu::Result<(Image, Vec<Buffer>)> {
    let format = if t.srgb { vk::Format::R8G8B8A8_SRGB } else { vk::Format::R8G8B8A8_UNORM };
    let levels = crate::scene::texture::mip_levels(t.width, t.height);
    let features = device.format_features(format);
    let blit = features.contains(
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
            lazy: false,
        },
    )?;
    // Level data: level 0 always; every level on the CPU when the GPU cannot blit the format.
    let cpu_levels: Vec<(Vec<u8>, u32, u32)> = if blit {
        vec![(t.rgba.clone(), t.width, t.height)]
    } else {
        crate::scene::texture::mip_chain(t).into_iter().map(|l| (l.rgba, l.width, l.height)).collect()
    };
    let d = device.raw();
    let range = |base: u32, count: u32| {
        vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .base_mip_level(base)
            .level_count(count)
            .layer_count(1)
    };
    let barrier = |img: vk::Image,
                   r: vk::ImageSubresourceRange,
                   from: vk::ImageLayout,
                   to: vk::ImageLayout,
                   src: vk::AccessFlags,
                   dst: vk::AccessFlags| {
        vk::ImageMemoryBarrier::default()
            .image(img)
            .subresource_range(r)
            .old_layout(from)
            .new_layout(to)
            .src_access_mask(src)
            .dst_access_mask(dst)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
    };
    let transfer = vk::PipelineStageFlags::TRANSFER;
    let none = vk::DependencyFlags::empty();
    let mut staging = Vec::new();
    // SAFETY (whole block): cmd is recording outside a render pass; image and buffers live
    // until the submission completes (the caller keeps the staging buffers).
    unsafe {
        let to_dst = barrier(
            image.raw,
            range(0, levels),
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::AccessFlags::empty(),
            vk::AccessFlags::TRANSFER_WRITE,
        );
        d.cmd_pipeline_barrier(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, transfer, none, &[], &[], &[to_dst]);
        for (level, (data, w, h)) in cpu_levels.iter().enumerate() {
            let mut buf = Buffer::new(
                device,
                data.len() as u64,
                vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::CpuToGpu,
                &format!("{} staging", t.name),
            )?;
            buf.write(0, data)?;
            let region = vk::BufferImageCopy::default()
                .image_subresource(
                    vk::ImageSubresourceLayers::default()
                        .aspect_mask(vk::ImageAspectFlags::COLOR)
                        .mip_level(level as u32)
                        .layer_count(1),
                )
                .image_extent(vk::Extent3D { width: *w, height: *h, depth: 1 });
            d.cmd_copy_buffer_to_image(cmd, buf.raw, image.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &[region]);
            staging.push(buf);
        }
        if blit {
            let (mut w, mut h) = (t.width as i32, t.height as i32);
            for level in 1..levels {
                let src = barrier(
                    image.raw,
                    range(level - 1, 1),
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    vk::AccessFlags::TRANSFER_WRITE,
                    vk::AccessFlags::TRANSFER_READ,
                );
                d.cmd_pipeline_barrier(cmd, transfer, transfer, none, &[], &[], &[src]);
                let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
                let layers = |l: u32| {
                    vk::ImageSubresourceLayers::default()
                        .aspect_mask(vk::ImageAspectFlags::COLOR)
                        .mip_level(l)
                        .layer_count(1)
                };
                let region = vk::ImageBlit::default()
                    .src_subresource(layers(level - 1))
                    .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: w, y: h, z: 1 }])
                    .dst_subresource(layers(level))
                    .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: nw, y: nh, z: 1 }]);
                d.cmd_blit_image(
                    cmd,
                    image.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    image.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &[region],
                    vk::Filter::LINEAR,
                );
                (w, h) = (nw, nh);
            }
            // Levels 0..n-1 are TRANSFER_SRC, the last one TRANSFER_DST.
            let mut to_read = Vec::new();
            if levels > 1 {
                to_read.push(barrier(
                    image.raw,
                    range(0, levels - 1),
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    vk::AccessFlags::TRANSFER_READ,
                    vk::AccessFlags::SHADER_READ,
                ));
            }
            to_read.push(barrier(
                image.raw,
                range(levels - 1, 1),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                vk::AccessFlags::TRANSFER_WRITE,
                vk::AccessFlags::SHADER_READ,
            ));
            d.cmd_pipeline_barrier(cmd, transfer, vk::PipelineStageFlags::FRAGMENT_SHADER, none, &[], &[], &to_read);
        } else {
            let to_read = barrier(
                image.raw,
                range(0, levels),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                vk::AccessFlags::TRANSFER_WRITE,
                vk::AccessFlags::SHADER_READ,
            );
            d.cmd_pipeline_barrier(cmd, transfer, vk::PipelineStageFlags::FRAGMENT_SHADER, none, &[], &[], &[to_read]);
        }
    }
    Ok((image, staging))
}

/// Reads mip `level` of a sampled RGBA8 texture back (tightly packed), e.g. to check mipmaps.
/// The image is in SHADER_READ_ONLY_OPTIMAL before and after.
pub fn read_level(device: &Arc<Device>, image: &Image, level: u32) -> gpu::Result<Vec<u8>> {
    let (w, h) = ((image.extent.width >> level).max(1), (image.extent.height >> level).max(1));
    let buffer = Buffer::new(
        device,
        w as u64 * h as u64 * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
        "mip readback",
    )?;
    let range = vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .base_mip_level(level)
        .level_count(1)
        .layer_count(1);
    let to_src = vk::ImageMemoryBarrier::default()
        .image(image.raw)
        .subresource_range(range)
        .old_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
        .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .src_access_mask(vk::AccessFlags::SHADER_READ)
        .dst_access_mask(vk::AccessFlags::TRANSFER_READ)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED);
    let back = to_src
        .old_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
        .new_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
        .src_access_mask(vk::AccessFlags::TRANSFER_READ)
        .dst_access_mask(vk::AccessFlags::SHADER_READ);
    let region = vk::BufferImageCopy::default()
        .image_subresource(
            vk::ImageSubresourceLayers::default()
                .aspect_mask(vk::ImageAspectFlags::COLOR)
                .mip_level(level)
                .layer_count(1),
        )
        .image_extent(vk::Extent3D { width: w, height: h, depth: 1 });
    let host = vk::MemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
        .dst_access_mask(vk::AccessFlags::HOST_READ);
    let d = device.raw();
    CommandContext::new(device, "mip readback")?.run(|cmd| {
        let (frag, transfer, none) =
            (vk::PipelineStageFlags::FRAGMENT_SHADER, vk::PipelineStageFlags::TRANSFER, vk::DependencyFlags::empty());
        // SAFETY: cmd is recording outside a render pass; image and buffer are alive.
        unsafe {
            d.cmd_pipeline_barrier(cmd, frag, transfer, none, &[], &[], &[to_src]);
            d.cmd_copy_image_to_buffer(cmd, image.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer.raw, &[region]);
            d.cmd_pipeline_barrier(cmd, transfer, frag | vk::PipelineStageFlags::HOST, none, &[host], &[], &[back]);
        }
    })?;
    Ok(buffer.mapped().map(|m| m[..(w * h * 4) as usize].to_vec()).unwrap_or_default())
}
