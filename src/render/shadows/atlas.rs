//! The atlas on the GPU: one depth image and its compare sampler.

use super::AtlasLayout;
use crate::render::plan::SHADOW_FORMAT;
use crate::vk::{self as gpu, image_barrier, Device, Image, ImageDesc, Sampler};
use ash::vk;
use std::sync::Arc;

/// The atlas image (or a 1×1 stand-in with shadows off, so the frame set's binding is
/// always valid) and its depth-compare sampler.
pub struct ShadowAtlas {
    pub image: Image,
    pub sampler: Sampler,
    pub layout: Option<AtlasLayout>,
    /// The compare sampler filters LINEAR (2×2 hardware PCF per tap).
    pub linear: bool,
}

impl ShadowAtlas {
    /// Creates the atlas of `layout` with `usage` (the plan's), checking its size against the
    /// device.
    pub fn new(device: &Arc<Device>, layout: Option<AtlasLayout>, usage: vk::ImageUsageFlags) -> gpu::Result<Self> {
        let extent = layout.map_or(vk::Extent2D { width: 1, height: 1 }, |l| l.extent());
        let max = device.caps.max_image_dimension_2d;
        if let Some(l) = layout.filter(|_| extent.width > max || extent.height > max) {
            return Err(gpu::Error::Unsupported(format!(
                "the shadow atlas ({} cascades and {} blocks for point and spot maps, {}x{} each: {}x{}) exceeds \
                 the maximum image dimension {max} of {}; use --shadow-size {} or less",
                l.cascades,
                l.blocks,
                l.tile,
                l.tile,
                extent.width,
                extent.height,
                device.info.name,
                (u64::from(max) * u64::from(l.tile) / u64::from(extent.width.max(extent.height))) as u32
            )));
        }
        let features = device.format_features(SHADOW_FORMAT);
        let needed = vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT | vk::FormatFeatureFlags::SAMPLED_IMAGE;
        if !features.contains(needed) {
            return Err(gpu::Error::Unsupported(format!(
                "shadow maps need a sampled D32_SFLOAT depth attachment; {} lacks it; use --shadows off",
                device.info.name
            )));
        }
        let linear = features.contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR);
        let image = Image::new(
            device,
            &ImageDesc {
                name: if layout.is_some() { "shadow atlas" } else { "shadow atlas (off)" },
                extent,
                format: SHADOW_FORMAT,
                usage: usage | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                mip_levels: 1,
                samples: 1,
                lazy: false,
                cube: false,
            },
        )?;
        let filter = if linear { vk::Filter::LINEAR } else { vk::Filter::NEAREST };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE)
            .compare_enable(true)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let sampler = Sampler::new(device, &info, "shadow compare sampler")?;
        Ok(ShadowAtlas { image, sampler, layout, linear })
    }

    /// UNDEFINED → SHADER_READ_ONLY_OPTIMAL, once before the first frame: the layout the
    /// frame set's binding names (the shadow pass leaves it there every frame).
    pub fn initial_barrier(&self) -> vk::ImageMemoryBarrier<'static> {
        image_barrier(
            self.image.raw,
            self.image.full_range(),
            (vk::ImageLayout::UNDEFINED, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            (vk::AccessFlags::empty(), vk::AccessFlags::SHADER_READ),
        )
    }
}
