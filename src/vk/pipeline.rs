//! Owned wrappers of the small Vulkan objects, and the graphics-pipeline builder.

use super::device::Device;
use super::error::{map_result, Context, Error, Result};
use ash::vk;
use std::ffi::CString;
use std::sync::Arc;

/// An owned handle destroyed with `$destroy` when dropped.
macro_rules! owned_handle {
    ($(#[$m:meta])* $name:ident, $raw:ty, $destroy:ident) => {
        $(#[$m])*
        pub struct $name {
            device: Arc<Device>,
            pub raw: $raw,
        }
        impl $name {
            /// Takes ownership of `raw`, naming it.
            pub fn from_raw(device: &Arc<Device>, raw: $raw, name: &str) -> Self {
                device.name(raw, name);
                $name { device: device.clone(), raw }
            }
            /// Destroys the handle now (idempotent); `Drop` then does nothing.
            pub fn destroy_now(&mut self) {
                if self.raw != <$raw>::null() {
                    // SAFETY: owned handle, no longer used by the GPU (owner's contract).
                    unsafe { self.device.raw.$destroy(self.raw, None) };
                    self.raw = <$raw>::null();
                }
            }
        }
        impl Drop for $name {
            fn drop(&mut self) {
                self.destroy_now();
            }
        }
    };
}

owned_handle!(RenderPass, vk::RenderPass, destroy_render_pass);
owned_handle!(Framebuffer, vk::Framebuffer, destroy_framebuffer);
owned_handle!(ImageView, vk::ImageView, destroy_image_view);
owned_handle!(Sampler, vk::Sampler, destroy_sampler);
owned_handle!(ShaderModule, vk::ShaderModule, destroy_shader_module);
owned_handle!(PipelineLayout, vk::PipelineLayout, destroy_pipeline_layout);
owned_handle!(Pipeline, vk::Pipeline, destroy_pipeline);
owned_handle!(DescriptorSetLayout, vk::DescriptorSetLayout, destroy_descriptor_set_layout);
owned_handle!(DescriptorPool, vk::DescriptorPool, destroy_descriptor_pool);
owned_handle!(Semaphore, vk::Semaphore, destroy_semaphore);

impl Semaphore {
    pub fn new(device: &Arc<Device>, name: &str) -> Result<Semaphore> {
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
            .ctx(format!("vkCreateSemaphore {name}"))?;
        Ok(Semaphore::from_raw(device, raw, name))
    }
}

impl ImageView {
    /// A cube view of the six layers and `levels` mips of a CUBE_COMPATIBLE colour image.
    pub fn cube(
        device: &Arc<Device>,
        image: vk::Image,
        format: vk::Format,
        levels: u32,
        name: &str,
    ) -> Result<ImageView> {
        let info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::CUBE)
            .format(format)
            .subresource_range(
                vk::ImageSubresourceRange::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .level_count(levels)
                    .layer_count(6),
            );
        // SAFETY: valid image of this device, created with six layers and CUBE_COMPATIBLE.
        let raw = unsafe { device.raw.create_image_view(&info, None) }.ctx(format!("vkCreateImageView {name}"))?;
        Ok(ImageView::from_raw(device, raw, name))
    }

    pub fn new(
        device: &Arc<Device>,
        image: vk::Image,
        format: vk::Format,
        aspect: vk::ImageAspectFlags,
        levels: u32,
        name: &str,
    ) -> Result<ImageView> {
        let info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(
                vk::ImageSubresourceRange::default().aspect_mask(aspect).level_count(levels).layer_count(1),
            );
        // SAFETY: valid image of this device.
        let raw = unsafe { device.raw.create_image_view(&info, None) }.ctx(format!("vkCreateImageView {name}"))?;
        Ok(ImageView::from_raw(device, raw, name))
    }
}

impl ShaderModule {
    /// A module from embedded SPIR-V (`vk::shaders::get`).
    pub fn new(device: &Arc<Device>, key: &str) -> Result<ShaderModule> {
        let bytes = super::shaders::get(key)?;
        let words = ash::util::read_spv(&mut std::io::Cursor::new(bytes))
            .map_err(|e| Error::Shader(key.into(), e.to_string()))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: words is valid SPIR-V produced by build.rs.
        let raw = unsafe { device.raw.create_shader_module(&info, None) }.ctx(format!("vkCreateShaderModule {key}"))?;
        Ok(ShaderModule::from_raw(device, raw, key))
    }
}

impl DescriptorSetLayout {
    pub fn new(device: &Arc<Device>, bindings: &[vk::DescriptorSetLayoutBinding<'_>], name: &str) -> Result<Self> {
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(bindings);
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
            .ctx(format!("vkCreateDescriptorSetLayout {name}"))?;
        Ok(Self::from_raw(device, raw, name))
    }

    /// `count` combined image samplers at bindings 0.., read by fragment shaders.
    pub fn fragment_samplers(device: &Arc<Device>, count: u32, name: &str) -> Result<Self> {
        let bindings: Vec<_> = (0..count)
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        Self::new(device, &bindings, name)
    }
}

impl PipelineLayout {
    pub fn new(
        device: &Arc<Device>,
        sets: &[vk::DescriptorSetLayout],
        push: &[vk::PushConstantRange],
        name: &str,
    ) -> Result<Self> {
        let info = vk::PipelineLayoutCreateInfo::default().set_layouts(sets).push_constant_ranges(push);
        // SAFETY: valid create info.
        let raw =
            unsafe { device.raw.create_pipeline_layout(&info, None) }.ctx(format!("vkCreatePipelineLayout {name}"))?;
        Ok(Self::from_raw(device, raw, name))
    }
}

impl DescriptorPool {
    pub fn new(device: &Arc<Device>, max_sets: u32, sizes: &[vk::DescriptorPoolSize], name: &str) -> Result<Self> {
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(max_sets).pool_sizes(sizes);
        // SAFETY: valid create info.
        let raw =
            unsafe { device.raw.create_descriptor_pool(&info, None) }.ctx(format!("vkCreateDescriptorPool {name}"))?;
        Ok(Self::from_raw(device, raw, name))
    }

    /// Allocates one set per layout (freed with the pool).
    pub fn allocate(&self, layouts: &[vk::DescriptorSetLayout]) -> Result<Vec<vk::DescriptorSet>> {
        let info = vk::DescriptorSetAllocateInfo::default().descriptor_pool(self.raw).set_layouts(layouts);
        // SAFETY: pool and layouts are valid.
        unsafe { self.device.raw.allocate_descriptor_sets(&info) }.ctx("vkAllocateDescriptorSets")
    }
}

impl Framebuffer {
    pub fn new(
        device: &Arc<Device>,
        pass: vk::RenderPass,
        views: &[vk::ImageView],
        extent: vk::Extent2D,
        name: &str,
    ) -> Result<Self> {
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(pass)
            .attachments(views)
            .width(extent.width)
            .height(extent.height)
            .layers(1);
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_framebuffer(&info, None) }.ctx(format!("vkCreateFramebuffer {name}"))?;
        Ok(Self::from_raw(device, raw, name))
    }
}

/// Vertex input of a pipeline: one interleaved binding.
#[derive(Clone, Debug, Default)]
pub struct VertexLayout {
    pub stride: u32,
    pub attributes: Vec<(vk::Format, u32)>, // (format, offset), location = index
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthMode {
    pub test: bool,
    pub write: bool,
    pub compare: vk::CompareOp,
}

impl DepthMode {
    pub const OFF: DepthMode = DepthMode { test: false, write: false, compare: vk::CompareOp::ALWAYS };
    /// Reverse-Z: nearer is greater.
    pub const REVERSE_Z_WRITE: DepthMode = DepthMode { test: true, write: true, compare: vk::CompareOp::GREATER };
    pub const REVERSE_Z_READ: DepthMode =
        DepthMode { test: true, write: false, compare: vk::CompareOp::GREATER_OR_EQUAL };
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StencilMode {
    Off,
    /// Two-sided depth-fail marking of one stencil bit: a face that fails the depth test
    /// inverts the bit (write mask set per draw). For a convex volume a pixel's surface is
    /// inside exactly when one face (the back face) fails, so the bit ends at 1 there and at
    /// 0 in front of or behind the volume. It equals the classic back-increment /
    /// front-decrement count, but one bit per light lets a batch of lights share the stencil.
    MarkVolume,
    /// Passes where `stencil & compare == reference` (the light's bit set, and with MSAA the
    /// edge bit as the draw's shading rate wants) and zeroes the written bits (the light's:
    /// no clear needed for the next batch); masks and reference set per draw.
    ShadeMarked,
    /// Passes where `stencil & compare == reference`, writes nothing: the MSAA shading rate
    /// of a draw (the edge bit clear: once per pixel, set: per sample).
    Test,
    /// Replaces the written bits by the reference where the fragment survives: the edge
    /// mark (its shader discards simple pixels).
    Mark,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BlendMode {
    /// Colour written, no blending.
    Replace,
    /// ONE + ONE.
    Additive,
    /// Colour writes off.
    NoColor,
    /// Straight alpha: src·a + dst·(1−a).
    Alpha,
}

/// Everything that differs between the project's graphics pipelines.
#[derive(Clone, Debug)]
pub struct GraphicsPipelineDesc<'a> {
    pub name: &'a str,
    pub layout: vk::PipelineLayout,
    pub render_pass: vk::RenderPass,
    pub subpass: u32,
    pub vertex_shader: vk::ShaderModule,
    pub fragment_shader: Option<vk::ShaderModule>,
    pub vertex: Option<VertexLayout>,
    pub cull: vk::CullModeFlags,
    pub depth: DepthMode,
    pub stencil: StencilMode,
    pub blend: BlendMode,
    pub color_attachments: u32,
    /// The last this many colour attachments are not written (write mask 0; the fragment
    /// shader has no output for them): they keep what the render pass loaded or cleared.
    pub unwritten_attachments: u32,
    pub polygon_mode: vk::PolygonMode,
    pub topology: vk::PrimitiveTopology,
    /// Rasterizer depth bias (constant factor, slope factor); no clamp.
    pub depth_bias: Option<(f32, f32)>,
    /// Rasterization samples (those of the subpass's attachments).
    pub samples: u32,
    /// Shade every sample (minSampleShading 1; needs the sampleRateShading feature).
    pub sample_shading: bool,
    /// Specialization constants of both stages: `constant_id = i` gets `specialization[i]`
    /// (bools as 0/1). Ids a shader does not declare are ignored.
    pub specialization: &'a [u32],
}

impl<'a> GraphicsPipelineDesc<'a> {
    pub fn new(
        name: &'a str,
        layout: vk::PipelineLayout,
        render_pass: vk::RenderPass,
        subpass: u32,
        vs: vk::ShaderModule,
        fs: Option<vk::ShaderModule>,
    ) -> Self {
        GraphicsPipelineDesc {
            name,
            layout,
            render_pass,
            subpass,
            vertex_shader: vs,
            fragment_shader: fs,
            vertex: None,
            cull: vk::CullModeFlags::NONE,
            depth: DepthMode::OFF,
            stencil: StencilMode::Off,
            blend: BlendMode::Replace,
            color_attachments: 1,
            unwritten_attachments: 0,
            polygon_mode: vk::PolygonMode::FILL,
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            depth_bias: None,
            samples: 1,
            sample_shading: false,
            specialization: &[],
        }
    }
}

/// The colour blend state of one attachment for `mode`.
fn blend_state(mode: BlendMode) -> vk::PipelineColorBlendAttachmentState {
    match mode {
        BlendMode::Replace => {
            vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA)
        }
        BlendMode::NoColor => {
            vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::empty())
        }
        BlendMode::Additive => vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(true)
            .src_color_blend_factor(vk::BlendFactor::ONE)
            .dst_color_blend_factor(vk::BlendFactor::ONE)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ONE)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE)
            .alpha_blend_op(vk::BlendOp::ADD)
            .color_write_mask(vk::ColorComponentFlags::RGBA),
        BlendMode::Alpha => vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(true)
            .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
            .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ZERO)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE)
            .alpha_blend_op(vk::BlendOp::ADD)
            .color_write_mask(vk::ColorComponentFlags::RGBA),
    }
}

/// The binding and attribute descriptions of `vertex` (none: vertices from the index alone).
fn vertex_input(
    vertex: Option<&VertexLayout>,
) -> (Vec<vk::VertexInputBindingDescription>, Vec<vk::VertexInputAttributeDescription>) {
    match vertex {
        Some(v) => (
            vec![vk::VertexInputBindingDescription::default()
                .binding(0)
                .stride(v.stride)
                .input_rate(vk::VertexInputRate::VERTEX)],
            v.attributes
                .iter()
                .enumerate()
                .map(|(i, &(format, offset))| {
                    vk::VertexInputAttributeDescription::default()
                        .location(i as u32)
                        .binding(0)
                        .format(format)
                        .offset(offset)
                })
                .collect(),
        ),
        None => (vec![], vec![]),
    }
}

fn stencil_state(mode: StencilMode) -> (bool, vk::StencilOpState, vk::StencilOpState) {
    let base = vk::StencilOpState::default()
        .fail_op(vk::StencilOp::KEEP)
        .pass_op(vk::StencilOp::KEEP)
        .depth_fail_op(vk::StencilOp::KEEP)
        .compare_op(vk::CompareOp::ALWAYS)
        .compare_mask(0xff)
        .write_mask(0xff)
        .reference(0);
    match mode {
        StencilMode::Off => (false, base, base),
        StencilMode::MarkVolume => {
            let s = base.depth_fail_op(vk::StencilOp::INVERT);
            (true, s, s)
        }
        StencilMode::ShadeMarked => {
            let s = base.compare_op(vk::CompareOp::EQUAL).pass_op(vk::StencilOp::ZERO);
            (true, s, s)
        }
        StencilMode::Test => {
            let s = base.compare_op(vk::CompareOp::EQUAL).write_mask(0);
            (true, s, s)
        }
        StencilMode::Mark => {
            let s = base.pass_op(vk::StencilOp::REPLACE);
            (true, s, s)
        }
    }
}

impl Pipeline {
    /// Builds a graphics pipeline with dynamic viewport and scissor.
    pub fn graphics(device: &Arc<Device>, d: &GraphicsPipelineDesc<'_>) -> Result<Pipeline> {
        let entry = CString::new("main").expect("static");
        let entries: Vec<vk::SpecializationMapEntry> = (0..d.specialization.len() as u32)
            .map(|i| vk::SpecializationMapEntry { constant_id: i, offset: 4 * i, size: 4 })
            .collect();
        let spec = vk::SpecializationInfo::default().map_entries(&entries).data(bytemuck::cast_slice(d.specialization));
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(d.vertex_shader)
            .name(&entry)
            .specialization_info(&spec)];
        if let Some(fs) = d.fragment_shader {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(fs)
                    .name(&entry)
                    .specialization_info(&spec),
            );
        }
        let (bindings, attributes) = vertex_input(d.vertex.as_ref());
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(d.topology);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(d.polygon_mode)
            .cull_mode(d.cull)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0)
            .depth_bias_enable(d.depth_bias.is_some())
            .depth_bias_constant_factor(d.depth_bias.map_or(0.0, |b| b.0))
            .depth_bias_slope_factor(d.depth_bias.map_or(0.0, |b| b.1));
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::from_raw(d.samples.max(1)))
            .sample_shading_enable(d.sample_shading)
            .min_sample_shading(if d.sample_shading { 1.0 } else { 0.0 });
        let (stencil_on, front, back) = stencil_state(d.stencil);
        let depth_stencil = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(d.depth.test)
            .depth_write_enable(d.depth.write)
            .depth_compare_op(d.depth.compare)
            .stencil_test_enable(stencil_on)
            .front(front)
            .back(back);
        let written = d.color_attachments.saturating_sub(d.unwritten_attachments) as usize;
        let mut blends = vec![blend_state(d.blend); d.color_attachments as usize];
        for b in &mut blends[written..] {
            *b = vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::empty());
        }
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blends);
        let mut dynamic_states = vec![vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        if stencil_on {
            // Which stencil bits a draw marks or tests, and their value.
            dynamic_states.extend([
                vk::DynamicState::STENCIL_COMPARE_MASK,
                vk::DynamicState::STENCIL_WRITE_MASK,
                vk::DynamicState::STENCIL_REFERENCE,
            ]);
        }
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth_stencil)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(d.layout)
            .render_pass(d.render_pass)
            .subpass(d.subpass);
        // SAFETY: all referenced state outlives the call.
        let raw = unsafe { device.raw.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) }
            .map_err(|(_, r)| map_result(format!("vkCreateGraphicsPipelines {}", d.name), r))?;
        Ok(Pipeline::from_raw(device, raw[0], d.name))
    }
}

impl Sampler {
    pub fn new(device: &Arc<Device>, info: &vk::SamplerCreateInfo<'_>, name: &str) -> Result<Sampler> {
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_sampler(info, None) }.ctx(format!("vkCreateSampler {name}"))?;
        Ok(Sampler::from_raw(device, raw, name))
    }
}

impl RenderPass {
    pub fn new(device: &Arc<Device>, info: &vk::RenderPassCreateInfo2<'_>, name: &str) -> Result<RenderPass> {
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_render_pass2(info, None) }.ctx(format!("vkCreateRenderPass2 {name}"))?;
        device
            .creations
            .push(|| super::Created::RenderPass { name: name.into(), attachments: super::record::attachments(info) });
        Ok(RenderPass::from_raw(device, raw, name))
    }
}
