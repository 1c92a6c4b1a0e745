//! The command encoder: every `vkCmd*` call the render passes make, each wrapped in one
//! small `unsafe` block, so that `src/render/` records without `unsafe` of its own.
//!
//! An [`Encoder`] borrows the device and a command buffer in the recording state; outside
//! `vk` the only way to get one is [`super::CommandContext::begin`], which begins the
//! recording and lends the encoder for as long as the context is not submitted. What is
//! left to its users: every object passed to a method outlives the command buffer's
//! execution (the renderer owns them and waits for the frame's fence before dropping them,
//! or retires them to the frame slot's deletion queue). Vulkan's remaining valid-usage
//! rules (render-pass state, bound layouts) are checked by the validation layer in tests.

use super::{Buffer, Device, Label, Pipeline, PipelineLayout, QueryPool};
use ash::vk;

/// Records into one command buffer.
#[derive(Clone, Copy)]
pub struct Encoder<'a> {
    device: &'a Device,
    cmd: vk::CommandBuffer,
}

impl<'a> Encoder<'a> {
    /// An encoder for `cmd`.
    ///
    /// # Safety
    /// `cmd` was allocated from `device` and stays in the recording state, recorded by no
    /// one else, for as long as the encoder (or a copy) is used.
    pub(crate) unsafe fn new(device: &'a Device, cmd: vk::CommandBuffer) -> Encoder<'a> {
        Encoder { device, cmd }
    }

    pub fn raw(&self) -> vk::CommandBuffer {
        self.cmd
    }

    /// A debug label around what is recorded until the returned guard drops.
    pub fn label(&self, name: &str) -> Label<'a> {
        self.device.label(self.cmd, name)
    }

    // --- render passes --------------------------------------------------------------------

    /// Begins `render_pass` on `framebuffer` over `extent` (inline contents) and sets the
    /// viewport and scissor to the whole area.
    pub fn begin_render_pass(
        &self,
        render_pass: vk::RenderPass,
        framebuffer: vk::Framebuffer,
        extent: vk::Extent2D,
        clears: &[vk::ClearValue],
    ) {
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(render_pass)
            .framebuffer(framebuffer)
            .render_area(area)
            .clear_values(clears);
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let d = &self.device.raw;
        // SAFETY: recording outside a render pass (encoder contract); the pass and
        // framebuffer are compatible (built from the same plan pass).
        unsafe { d.cmd_begin_render_pass(self.cmd, &begin, vk::SubpassContents::INLINE) };
        // SAFETY: inside the render pass just begun; every pipeline uses dynamic viewport/scissor.
        unsafe { d.cmd_set_viewport(self.cmd, 0, &[viewport]) };
        // SAFETY: as above.
        unsafe { d.cmd_set_scissor(self.cmd, 0, &[area]) };
    }

    /// Begins `render_pass` on `framebuffer` over `area` only (inline contents), leaving the
    /// viewport and scissor to the caller: a pass that touches part of the image (the overlay
    /// loads and stores only the pixels its UI covers).
    pub fn begin_render_pass_area(
        &self,
        render_pass: vk::RenderPass,
        framebuffer: vk::Framebuffer,
        area: vk::Rect2D,
        clears: &[vk::ClearValue],
    ) {
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(render_pass)
            .framebuffer(framebuffer)
            .render_area(area)
            .clear_values(clears);
        // SAFETY: recording outside a render pass (encoder contract); the pass and framebuffer
        // are compatible and `area` lies inside the framebuffer (checked by validation).
        unsafe { self.device.raw.cmd_begin_render_pass(self.cmd, &begin, vk::SubpassContents::INLINE) };
    }

    /// Viewport and scissor of `rect` (depth 0..1): one tile of an atlas.
    pub fn set_viewport_scissor(&self, rect: vk::Rect2D) {
        let viewport = vk::Viewport {
            x: rect.offset.x as f32,
            y: rect.offset.y as f32,
            width: rect.extent.width as f32,
            height: rect.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let d = &self.device.raw;
        // SAFETY: inside a render pass; every pipeline uses dynamic viewport/scissor.
        unsafe { d.cmd_set_viewport(self.cmd, 0, &[viewport]) };
        // SAFETY: as above; the rect lies inside the render area (the caller's tile layout).
        unsafe { d.cmd_set_scissor(self.cmd, 0, &[rect]) };
    }

    /// Clears `rect` of the current subpass's depth attachment to `depth` (one tile of an
    /// atlas).
    pub fn clear_depth(&self, rect: vk::Rect2D, depth: f32) {
        let clear = vk::ClearAttachment {
            aspect_mask: vk::ImageAspectFlags::DEPTH,
            color_attachment: 0,
            clear_value: vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth, stencil: 0 } },
        };
        let rects = [vk::ClearRect { rect, base_array_layer: 0, layer_count: 1 }];
        // SAFETY: inside a render pass whose current subpass has a depth attachment; the rect
        // lies inside the render area (the caller's tile layout).
        unsafe { self.device.raw.cmd_clear_attachments(self.cmd, &[clear], &rects) };
    }

    pub fn next_subpass(&self) {
        // SAFETY: inside a render pass with a further subpass (the plan's subpass count).
        unsafe { self.device.raw.cmd_next_subpass(self.cmd, vk::SubpassContents::INLINE) };
    }

    pub fn end_render_pass(&self) {
        // SAFETY: inside a render pass, in its last subpass.
        unsafe { self.device.raw.cmd_end_render_pass(self.cmd) };
    }

    // --- state ----------------------------------------------------------------------------

    pub fn bind_pipeline(&self, pipeline: &Pipeline) {
        // SAFETY: the pipeline is alive (encoder contract).
        unsafe { self.device.raw.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw) };
    }

    /// Binds `sets` of `layout` starting at set `first`.
    pub fn bind_sets(&self, layout: &PipelineLayout, first: u32, sets: &[vk::DescriptorSet]) {
        // SAFETY: the layout and sets are alive and every binding of the sets was written.
        unsafe {
            self.device.raw.cmd_bind_descriptor_sets(
                self.cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout.raw,
                first,
                sets,
                &[],
            )
        };
    }

    /// Binds `pipeline` and `sets` (from set 0) of its `layout`.
    pub fn bind(&self, pipeline: &Pipeline, layout: &PipelineLayout, sets: &[vk::DescriptorSet]) {
        self.bind_pipeline(pipeline);
        self.bind_sets(layout, 0, sets);
    }

    /// Push constants at offset 0 of `layout`'s range for `stages`.
    pub fn push<T: bytemuck::NoUninit>(&self, layout: &PipelineLayout, stages: vk::ShaderStageFlags, value: &T) {
        self.push_bytes(layout, stages, bytemuck::bytes_of(value));
    }

    pub fn push_bytes(&self, layout: &PipelineLayout, stages: vk::ShaderStageFlags, bytes: &[u8]) {
        // SAFETY: the layout has a push range for `stages` covering `bytes` (checked by validation).
        unsafe { self.device.raw.cmd_push_constants(self.cmd, layout.raw, stages, 0, bytes) };
    }

    pub fn bind_vertex_buffer(&self, buffer: &Buffer) {
        // SAFETY: the buffer is alive and has VERTEX_BUFFER usage.
        unsafe { self.device.raw.cmd_bind_vertex_buffers(self.cmd, 0, &[buffer.raw], &[0]) };
    }

    /// Binds `buffer` as the 32-bit index buffer.
    pub fn bind_index_buffer(&self, buffer: &Buffer) {
        // SAFETY: the buffer is alive and has INDEX_BUFFER usage.
        unsafe { self.device.raw.cmd_bind_index_buffer(self.cmd, buffer.raw, 0, vk::IndexType::UINT32) };
    }

    /// The stencil state of the bound pipeline's draws: `compare` and `write` masks and the
    /// `reference` value, both faces.
    pub fn stencil(&self, compare: u32, write: u32, reference: u32) {
        let both = vk::StencilFaceFlags::FRONT_AND_BACK;
        // SAFETY: the bound pipeline has dynamic stencil masks and reference.
        unsafe {
            self.device.raw.cmd_set_stencil_compare_mask(self.cmd, both, compare);
            self.device.raw.cmd_set_stencil_write_mask(self.cmd, both, write);
            self.device.raw.cmd_set_stencil_reference(self.cmd, both, reference);
        }
    }

    // --- draws ----------------------------------------------------------------------------

    pub fn draw(&self, vertices: u32, instances: u32, first_vertex: u32, first_instance: u32) {
        // SAFETY: inside a render pass with a pipeline bound.
        unsafe { self.device.raw.cmd_draw(self.cmd, vertices, instances, first_vertex, first_instance) };
    }

    /// One draw with the parameters (`VkDrawIndirectCommand`) at the start of `buffer`.
    pub fn draw_indirect(&self, buffer: &Buffer) {
        // SAFETY: inside a render pass with a pipeline bound; the buffer has INDIRECT_BUFFER
        // usage and holds one command at offset 0.
        unsafe { self.device.raw.cmd_draw_indirect(self.cmd, buffer.raw, 0, 1, 0) };
    }

    pub fn draw_indexed(
        &self,
        indices: u32,
        instances: u32,
        first_index: u32,
        vertex_offset: i32,
        first_instance: u32,
    ) {
        // SAFETY: inside a render pass with a pipeline, vertex and index buffer bound.
        unsafe {
            self.device.raw.cmd_draw_indexed(self.cmd, indices, instances, first_index, vertex_offset, first_instance)
        };
    }

    // --- queries --------------------------------------------------------------------------

    pub fn reset_queries(&self, pool: &QueryPool) {
        pool.cmd_reset(self.cmd);
    }

    pub fn begin_query(&self, pool: &QueryPool, index: u32, flags: vk::QueryControlFlags) {
        // SAFETY: the query was reset in this command buffer and is not active.
        unsafe { self.device.raw.cmd_begin_query(self.cmd, pool.raw, index, flags) };
    }

    pub fn end_query(&self, pool: &QueryPool, index: u32) {
        // SAFETY: the query is active, begun in the same subpass.
        unsafe { self.device.raw.cmd_end_query(self.cmd, pool.raw, index) };
    }

    /// A timestamp once every earlier command has finished.
    pub fn timestamp(&self, pool: &QueryPool, index: u32) {
        // SAFETY: the query was reset in this command buffer.
        unsafe {
            self.device.raw.cmd_write_timestamp(self.cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, pool.raw, index)
        };
    }

    // --- transfers and barriers -----------------------------------------------------------

    /// A pipeline barrier (outside a render pass).
    pub fn barrier(
        &self,
        src: vk::PipelineStageFlags,
        dst: vk::PipelineStageFlags,
        memory: &[vk::MemoryBarrier<'_>],
        images: &[vk::ImageMemoryBarrier<'_>],
    ) {
        // SAFETY: outside a render pass; the barriers name live images.
        unsafe {
            self.device.raw.cmd_pipeline_barrier(self.cmd, src, dst, vk::DependencyFlags::empty(), memory, &[], images)
        };
    }

    /// Writes `words` at the start of `buffer` (outside a render pass; TRANSFER_DST usage).
    pub fn update_buffer(&self, buffer: &Buffer, words: &[u32]) {
        assert!(words.len() * 4 <= buffer.size as usize && words.len() * 4 <= 65536);
        // SAFETY: outside a render pass; the data fits the buffer and vkCmdUpdateBuffer's limit.
        unsafe { self.device.raw.cmd_update_buffer(self.cmd, buffer.raw, 0, bytemuck::cast_slice(words)) };
    }

    /// Copies mip 0 of colour image `src` (in TRANSFER_SRC_OPTIMAL) into `dst` (in
    /// TRANSFER_DST_OPTIMAL, the same format), `extent` from the corner.
    pub fn copy_color_image(&self, src: vk::Image, dst: vk::Image, extent: vk::Extent2D) {
        let region = vk::ImageCopy::default()
            .src_subresource(layers(vk::ImageAspectFlags::COLOR, 0))
            .dst_subresource(layers(vk::ImageAspectFlags::COLOR, 0))
            .extent(vk::Extent3D { width: extent.width, height: extent.height, depth: 1 });
        // SAFETY: outside a render pass; both images hold the region and are in the layouts named.
        unsafe {
            self.device.raw.cmd_copy_image(
                self.cmd,
                src,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }

    /// Copies one aspect of mip 0 of `image` (in TRANSFER_SRC_OPTIMAL) into `buffer`.
    pub fn copy_image_to_buffer(
        &self,
        image: vk::Image,
        aspect: vk::ImageAspectFlags,
        extent: vk::Extent2D,
        buffer: &Buffer,
    ) {
        self.copy_level_to_buffer(image, aspect, 0, extent, buffer);
    }

    /// Copies one aspect of mip `level` (of size `extent`) of `image` (in
    /// TRANSFER_SRC_OPTIMAL) into `buffer`, tightly packed.
    pub fn copy_level_to_buffer(
        &self,
        image: vk::Image,
        aspect: vk::ImageAspectFlags,
        level: u32,
        extent: vk::Extent2D,
        buffer: &Buffer,
    ) {
        let region = vk::BufferImageCopy::default()
            .image_subresource(layers(aspect, level))
            .image_extent(vk::Extent3D { width: extent.width, height: extent.height, depth: 1 });
        // SAFETY: the image is in TRANSFER_SRC_OPTIMAL and the buffer holds the region.
        unsafe {
            self.device.raw.cmd_copy_image_to_buffer(
                self.cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer.raw,
                &[region],
            )
        };
    }

    /// Copies `buffer` (tightly packed) into colour mip `level` (of size `extent`) of `image`,
    /// which is in TRANSFER_DST_OPTIMAL.
    pub fn copy_buffer_to_level(&self, buffer: &Buffer, image: vk::Image, level: u32, extent: vk::Extent2D) {
        self.copy_buffer_to_layers(buffer, 0, image, level, 1, extent);
    }

    /// Copies `buffer` from byte `offset` (the layers one after another, tightly packed) into
    /// colour mip `level` (of size `extent`) of every one of the `layers` layers of `image`,
    /// which is in TRANSFER_DST_OPTIMAL.
    pub fn copy_buffer_to_layers(
        &self,
        buffer: &Buffer,
        offset: u64,
        image: vk::Image,
        level: u32,
        layers: u32,
        extent: vk::Extent2D,
    ) {
        let region = vk::BufferImageCopy::default()
            .buffer_offset(offset)
            .image_subresource(self::layers(vk::ImageAspectFlags::COLOR, level).layer_count(layers))
            .image_extent(vk::Extent3D { width: extent.width, height: extent.height, depth: 1 });
        // SAFETY: the image is in TRANSFER_DST_OPTIMAL and the buffer holds the region.
        unsafe {
            self.device.raw.cmd_copy_buffer_to_image(
                self.cmd,
                buffer.raw,
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }

    /// Linearly filtered blit of colour mip `level - 1` (size `from`, TRANSFER_SRC_OPTIMAL) into
    /// mip `level` (size `to`, TRANSFER_DST_OPTIMAL) of the same image.
    pub fn blit_mip(&self, image: vk::Image, level: u32, from: vk::Extent2D, to: vk::Extent2D) {
        let corner = |e: vk::Extent2D| vk::Offset3D { x: e.width as i32, y: e.height as i32, z: 1 };
        let region = vk::ImageBlit::default()
            .src_subresource(layers(vk::ImageAspectFlags::COLOR, level - 1))
            .src_offsets([vk::Offset3D::default(), corner(from)])
            .dst_subresource(layers(vk::ImageAspectFlags::COLOR, level))
            .dst_offsets([vk::Offset3D::default(), corner(to)]);
        // SAFETY: the two levels are in the layouts named; the format supports linear blits
        // (the caller checked BLIT_SRC | BLIT_DST | SAMPLED_IMAGE_FILTER_LINEAR).
        unsafe {
            self.device.raw.cmd_blit_image(
                self.cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
                vk::Filter::LINEAR,
            )
        };
    }
}

fn layers(aspect: vk::ImageAspectFlags, level: u32) -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers::default().aspect_mask(aspect).mip_level(level).layer_count(1)
}

/// Colour mips `base..base + count` of layer 0.
pub fn color_levels(base: u32, count: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .base_mip_level(base)
        .level_count(count)
        .layer_count(1)
}

/// The one image barrier builder: a layout transition of `range` of `image` with the access
/// masks that order it (no queue family transfer).
pub fn image_barrier(
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    (old, new): (vk::ImageLayout, vk::ImageLayout),
    (src, dst): (vk::AccessFlags, vk::AccessFlags),
) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .image(image)
        .subresource_range(range)
        .old_layout(old)
        .new_layout(new)
        .src_access_mask(src)
        .dst_access_mask(dst)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
}
