//! The demo's control and profiling overlay: egui (UI), egui-winit (input) and
//! egui-ash-renderer (drawing), in a render pass of its own after the renderer's.
//!
//! * **Pass.** One colour attachment, the swapchain image: LOAD (the frame under it), STORE,
//!   PRESENT_SRC_KHR in and out. EXTERNAL → 0 waits for the renderer's colour writes and a
//!   screenshot's copy (both end in COLOR_ATTACHMENT_OUTPUT or TRANSFER); 0 → EXTERNAL makes
//!   the UI's writes visible to a later screenshot copy (present waits on the semaphore).
//!   Hidden, nothing is recorded: no pass, no timestamps, no cost.
//! * **Frames in flight.** egui-ash-renderer keeps one vertex/index buffer per frame in flight
//!   and takes the next on each draw; we draw at most once per frame and wait for a slot's
//!   fence before recording into it, so a buffer is never rewritten while the GPU reads it.
//!   Textures egui frees, and framebuffers of an old swapchain, are retired into frame
//!   slots and destroyed after those slots' fences. Texture uploads (the font atlas, once)
//!   go through the library's own copy, which waits for the queue.
//! * **Memory.** Through the device's gpu-allocator, with named allocations
//!   (`overlay.vertices`, `overlay.indices`, `overlay.texture`), so leak reports name them.
//! * **Cost.** Two timestamps around the pass per slot; [`Overlay::median_ms`] is the median
//!   over the frames drawn.

#[cfg(test)]
mod surfaces;
mod ui;

use ui::panels;
pub use ui::{Action, Snapshot};

use anyhow::{anyhow, Context as _, Result};
use ash::vk;
use egui_ash_renderer::{Options, RenderMode, RendererError, RendererResult};
use gpu_allocator::MemoryLocation;
use std::collections::VecDeque;
use std::sync::Arc;
use vkdefer::vk::{
    Buffer, CommandContext, Device, Encoder, Framebuffer, Image, ImageDesc, QueryPool, RenderPass, RetireQueue,
};
use winit::window::Window;

/// Frames kept in the frame-time graph.
pub(super) const HISTORY: usize = 300;

/// egui-ash-renderer's allocator: its buffers and its texture are `vkdefer::vk` buffers and
/// images (named, so leak reports name them), which own their handles and memory.
pub struct NamedAllocator {
    device: Arc<Device>,
}

/// What the painter holds for one of its buffers or images.
pub enum OverlayMemory {
    Buffer(Buffer),
    /// Held for its drop: the painter samples the texture through its own view.
    #[allow(dead_code)]
    Image(Image),
}

fn renderer_err(e: vkdefer::vk::Error) -> RendererError {
    RendererError::Allocator(e.to_string())
}

impl egui_ash_renderer::allocator::Allocator for NamedAllocator {
    type Allocation = OverlayMemory;

    fn create_buffer(
        &mut self,
        _device: &ash::Device,
        size: usize,
        usage: vk::BufferUsageFlags,
    ) -> RendererResult<(vk::Buffer, OverlayMemory)> {
        let name = if usage.contains(vk::BufferUsageFlags::VERTEX_BUFFER) {
            "overlay.vertices"
        } else if usage.contains(vk::BufferUsageFlags::INDEX_BUFFER) {
            "overlay.indices"
        } else {
            "overlay.staging"
        };
        let buffer =
            Buffer::new(&self.device, size as u64, usage, MemoryLocation::CpuToGpu, name).map_err(renderer_err)?;
        Ok((buffer.raw, OverlayMemory::Buffer(buffer)))
    }

    fn create_image(
        &mut self,
        _device: &ash::Device,
        width: u32,
        height: u32,
    ) -> RendererResult<(vk::Image, OverlayMemory)> {
        let desc = ImageDesc {
            name: "overlay.texture",
            extent: vk::Extent2D { width, height },
            format: vk::Format::R8G8B8A8_SRGB,
            usage: vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED,
            mip_levels: 1,
            samples: 1,
            lazy: false,
            cube: false,
        };
        let image = Image::new(&self.device, &desc).map_err(renderer_err)?;
        Ok((image.raw, OverlayMemory::Image(image)))
    }

    // The painter destroys a buffer only once no frame in flight uses it, and the demo
    // retires the textures egui frees into frame slots: dropping the owner is the destroy.
    fn destroy_buffer(&mut self, _: &ash::Device, _: vk::Buffer, memory: OverlayMemory) -> RendererResult<()> {
        drop(memory);
        Ok(())
    }

    fn destroy_image(&mut self, _: &ash::Device, _: vk::Image, memory: OverlayMemory) -> RendererResult<()> {
        drop(memory);
        Ok(())
    }

    fn update_buffer<T: Copy>(
        &mut self,
        _device: &ash::Device,
        memory: &mut OverlayMemory,
        data: &[T],
    ) -> RendererResult<()> {
        let OverlayMemory::Buffer(buffer) = memory else {
            return Err(RendererError::Allocator("overlay image written as a buffer".into()));
        };
        // SAFETY: the painter writes egui's vertices (plain `#[repr(C)]` floats and bytes,
        // no padding) and u32 indices: every byte of `data` is initialised.
        let bytes = unsafe { std::slice::from_raw_parts(data.as_ptr().cast::<u8>(), std::mem::size_of_val(data)) };
        buffer.write(0, bytes).map_err(renderer_err)
    }
}

/// The overlay: egui state, its renderer and render pass, framebuffers, timestamps.
/// Field order is drop order; `Drop` destroys the raw Vulkan objects after the painter.
pub struct Overlay {
    painter: egui_ash_renderer::Renderer<NamedAllocator>,
    pub ctx: egui::Context,
    input: egui_winit::State,
    render_pass: RenderPass,
    framebuffers: Vec<Framebuffer>,
    extent: vk::Extent2D,
    /// Per frame slot: framebuffers of an old swapchain, dropped after the slot's fence.
    retired: Vec<RetireQueue>,
    /// Per frame slot: egui textures to free after the slot's fence.
    freed: Vec<Vec<egui::TextureId>>,
    /// Per frame slot: two timestamps around the pass.
    queries: Vec<QueryPool>,
    /// Per slot: timestamps written by the frame in flight there.
    timed: Vec<bool>,
    /// Overlay pass GPU ms of every drawn frame.
    costs: Vec<f64>,
    /// Tessellated UI of the frame being built, and its scale.
    primitives: Vec<egui::ClippedPrimitive>,
    pixels_per_point: f32,
    /// The command pool the painter's texture uploads allocate from.
    uploads: CommandContext,
    pub visible: bool,
    /// Frame times, ms (CPU, between frames), and GPU totals, ms.
    history: VecDeque<(f32, f32)>,
    /// The panel's rectangle in physical pixels of the last UI frame.
    pub panel: Option<[u32; 4]>,
    /// Rectangles of the named widgets in the last UI frame (points), for scripted clicks.
    pub widgets: Vec<(String, egui::Rect)>,
    /// Events to feed egui with the next frame's input (scripted clicks).
    pub injected: Vec<egui::Event>,
    /// Where the scripted click being made was pressed (released there too).
    pub pressed_at: Option<egui::Pos2>,
    /// egui's input time of the last UI frame, s.
    last_input_time: Option<f64>,
    random_lights: usize,
    device: Arc<Device>,
}

impl Overlay {
    pub fn new(
        device: &Arc<Device>,
        window: &Window,
        format: vk::Format,
        frames_in_flight: usize,
        random_lights: usize,
        visible: bool,
    ) -> Result<Overlay> {
        let attachment = [vk::AttachmentDescription2::default()
            .format(format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::PRESENT_SRC_KHR)
            .final_layout(vk::ImageLayout::PRESENT_SRC_KHR)];
        let color = [vk::AttachmentReference2::default()
            .attachment(0)
            .layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .aspect_mask(vk::ImageAspectFlags::COLOR)];
        let subpass = [vk::SubpassDescription2::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .color_attachments(&color)];
        let color_out = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT;
        let rw = vk::AccessFlags::COLOR_ATTACHMENT_READ | vk::AccessFlags::COLOR_ATTACHMENT_WRITE;
        let deps = [
            // The renderer's output writes and a screenshot's copy before the UI loads the image.
            vk::SubpassDependency2::default()
                .src_subpass(vk::SUBPASS_EXTERNAL)
                .dst_subpass(0)
                .src_stage_mask(color_out | vk::PipelineStageFlags::TRANSFER)
                .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
                .dst_stage_mask(color_out)
                .dst_access_mask(rw),
            // The UI's writes before a screenshot copy of the image.
            vk::SubpassDependency2::default()
                .src_subpass(0)
                .dst_subpass(vk::SUBPASS_EXTERNAL)
                .src_stage_mask(color_out)
                .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
                .dst_stage_mask(color_out | vk::PipelineStageFlags::TRANSFER)
                .dst_access_mask(rw | vk::AccessFlags::TRANSFER_READ),
        ];
        let info =
            vk::RenderPassCreateInfo2::default().attachments(&attachment).subpasses(&subpass).dependencies(&deps);
        let render_pass = RenderPass::new(device, &info, "overlay render pass").context("overlay render pass")?;
        let queries = (0..frames_in_flight)
            .map(|i| {
                let name = format!("overlay timestamps {i}");
                QueryPool::new(device, vk::QueryType::TIMESTAMP, 2, vk::QueryPipelineStatisticFlags::empty(), &name)
            })
            .collect::<Result<Vec<_>, _>>()
            .context("overlay query pools")?;
        let uploads = CommandContext::new(device, "overlay uploads").context("overlay upload pool")?;
        let srgb =
            matches!(format, vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB | vk::Format::A8B8G8R8_SRGB_PACK32);
        let painter = egui_ash_renderer::Renderer::with_allocator(
            NamedAllocator { device: device.clone() },
            // SAFETY: the painter's buffers, images and pipelines are destroyed when it drops,
            // before the overlay's device reference does; it destroys nothing of vkdefer's.
            unsafe { device.raw() }.clone(),
            RenderMode::RenderPass(render_pass.raw),
            Options { in_flight_frames: frames_in_flight, srgb_framebuffer: srgb, ..Default::default() },
        )
        .map_err(|e| anyhow!("overlay renderer: {e}"))?;
        let ctx = egui::Context::default();
        // No anti-aliasing feather strips around shapes: on a CPU rasterizer every extra
        // (mostly transparent) fragment costs; text is unaffected.
        ctx.tessellation_options_mut(|t| t.feathering = false);
        let input = egui_winit::State::new(ctx.clone(), egui::ViewportId::ROOT, window, None, None, None);
        Ok(Overlay {
            painter,
            ctx,
            input,
            render_pass,
            framebuffers: Vec::new(),
            extent: vk::Extent2D::default(),
            retired: (0..frames_in_flight).map(|_| RetireQueue::default()).collect(),
            freed: vec![Vec::new(); frames_in_flight],
            queries,
            timed: vec![false; frames_in_flight],
            costs: Vec::new(),
            primitives: Vec::new(),
            pixels_per_point: 1.0,
            uploads,
            visible,
            history: VecDeque::new(),
            panel: None,
            widgets: Vec::new(),
            injected: Vec::new(),
            pressed_at: None,
            last_input_time: None,
            random_lights,
            device: device.clone(),
        })
    }

    /// Framebuffers for swapchain images `views` of size `extent`; the old ones are retired
    /// into every frame slot.
    pub fn attach(&mut self, extent: vk::Extent2D, views: &[vk::ImageView]) -> Result<()> {
        let fbs = views
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                Framebuffer::new(&self.device, self.render_pass.raw, &[v], extent, &format!("overlay framebuffer {i}"))
            })
            .collect::<Result<Vec<_>, _>>()
            .context("overlay framebuffer")?;
        let old = std::mem::replace(&mut self.framebuffers, fbs);
        vkdefer::vk::retire_into_all(self.retired.iter_mut(), old);
        self.extent = extent;
        Ok(())
    }

    /// Slot `slot`'s previous frame has completed: reads its timestamps, drops what it retired.
    pub fn after_fence(&mut self, slot: usize) {
        self.retired[slot].drain();
        for id in std::mem::take(&mut self.freed[slot]) {
            let _ = self.painter.free_texture(id);
        }
        if std::mem::take(&mut self.timed[slot]) {
            if let Ok(ts) = self.queries[slot].results(2) {
                let ms = ts[1].saturating_sub(ts[0]) as f64 * self.device.caps.timestamp_period_ns as f64 * 1e-6;
                self.costs.push(ms);
            }
        }
    }

    /// Median GPU ms of the overlay pass over the frames drawn (`None`: never drawn).
    pub fn median_ms(&self) -> Option<f64> {
        let mut c = self.costs.clone();
        c.sort_by(|a, b| a.total_cmp(b));
        c.get(c.len() / 2).copied()
    }

    /// Forwards a window event to egui; true when egui wants it for itself (pointer over
    /// the panel, a focused text field), so the demo's own handling should skip it.
    pub fn on_event(&mut self, window: &Window, event: &winit::event::WindowEvent) -> bool {
        if !self.visible {
            return false;
        }
        let r = self.input.on_window_event(window, event);
        use winit::event::WindowEvent as W;
        match event {
            W::KeyboardInput { .. } => r.consumed && self.ctx.egui_wants_keyboard_input(),
            W::MouseInput { .. } | W::MouseWheel { .. } => r.consumed || self.ctx.is_pointer_over_egui(),
            _ => false,
        }
    }

    /// Records a frame time (ms) and the last GPU total for the graph.
    pub fn push_frame_time(&mut self, cpu_ms: f32, gpu_ms: f32) {
        self.history.push_back((cpu_ms, gpu_ms));
        while self.history.len() > HISTORY {
            self.history.pop_front();
        }
    }

    /// Runs one UI frame over `snap`, uploads its textures, keeps its primitives for
    /// [`record`](Self::record); returns what the user changed.
    pub fn build(&mut self, window: &Window, snap: &Snapshot, slot: usize) -> Result<Vec<Action>> {
        let mut raw = self.input.take_egui_input(window);
        raw.events.append(&mut self.injected);
        // A press read in one frame and its release in the next are a click however slow the
        // frame (a CPU rasterizer's can take a second): egui's limit on a click's length
        // (0.8 s) grows to one and a half frame intervals.
        if let (Some(now), Some(last)) = (raw.time, self.last_input_time) {
            self.ctx.options_mut(|o| o.input_options.max_click_duration = (1.5 * (now - last)).max(0.8));
        }
        self.last_input_time = raw.time;
        let mut actions = Vec::new();
        let mut panel = None;
        let mut widgets = Vec::new();
        let random_lights = &mut self.random_lights;
        let history = &self.history;
        let mut out = self.ctx.run_ui(raw, |ui| {
            let ctx = &ui.ctx().clone();
            let style = ui.style().clone();
            let max_h = (ctx.content_rect().height() - 48.0).max(32.0);
            let r = egui::Window::new("vkdefer")
                .default_pos([8.0, 8.0])
                .default_width(300.0)
                // No title bar: F1 hides the panel, the sections collapse; 10k fewer pixels.
                .title_bar(false)
                .resizable(false)
                .frame(egui::Frame::window(&style).shadow(egui::epaint::Shadow::NONE))
                .show(ctx, |ui| {
                    egui::ScrollArea::vertical().max_height(max_h).min_scrolled_height(max_h).show(ui, |ui| {
                        panels(ui, snap, history, random_lights, &mut actions, &mut widgets);
                    });
                });
            panel = r.map(|r| r.response.rect);
        });
        self.input.handle_platform_output(window, std::mem::take(&mut out.platform_output));
        let ppp = out.pixels_per_point;
        self.pixels_per_point = ppp;
        self.panel = panel.map(|r| {
            let r = r.expand(1.0);
            [
                (r.min.x * ppp).floor().max(0.0) as u32,
                (r.min.y * ppp).floor().max(0.0) as u32,
                (r.max.x * ppp).ceil().max(0.0) as u32,
                (r.max.y * ppp).ceil().max(0.0) as u32,
            ]
        });
        self.widgets = widgets;
        {
            let q = self.device.queue();
            for (id, deltas) in out.textures_delta.set.drain() {
                for delta in deltas {
                    self.painter
                        .set_texture(*q, self.uploads.pool(), id, &delta)
                        .map_err(|e| anyhow!("overlay texture: {e}"))?;
                }
            }
        }
        self.freed[slot].extend(out.textures_delta.free.drain());
        self.primitives = self.ctx.tessellate(std::mem::take(&mut out.shapes), ppp);
        Ok(actions)
    }

    /// The pixels the UI draws to: the union of its meshes' bounds within their clip rectangles, so the pass
    /// loads and stores only those (the whole image costs a CPU rasterizer a full copy).
    fn drawn_area(&self) -> vk::Rect2D {
        let ppp = self.pixels_per_point;
        let r = self.primitives.iter().fold(egui::Rect::NOTHING, |r, p| match &p.primitive {
            egui::epaint::Primitive::Mesh(m) => {
                let bounds =
                    m.vertices.iter().fold(egui::Rect::NOTHING, |b, v| b.union(egui::Rect::from_min_max(v.pos, v.pos)));
                r.union(bounds.intersect(p.clip_rect))
            }
            egui::epaint::Primitive::Callback(c) => r.union(c.rect.intersect(p.clip_rect)),
        });
        let (w, h) = (self.extent.width as f32, self.extent.height as f32);
        let x0 = (r.min.x * ppp).floor().clamp(0.0, w);
        let y0 = (r.min.y * ppp).floor().clamp(0.0, h);
        let x1 = (r.max.x * ppp).ceil().clamp(x0, w);
        let y1 = (r.max.y * ppp).ceil().clamp(y0, h);
        vk::Rect2D {
            offset: vk::Offset2D { x: x0 as i32, y: y0 as i32 },
            extent: vk::Extent2D { width: (x1 - x0) as u32, height: (y1 - y0) as u32 },
        }
    }

    /// Records the overlay pass with `enc` on swapchain image `image` (in PRESENT_SRC_KHR,
    /// left there), timed with slot `slot`'s timestamps.
    pub fn record(&mut self, enc: &Encoder, slot: usize, image: usize) -> Result<()> {
        let Some(fb) = self.framebuffers.get(image) else { return Ok(()) };
        let queries = &self.queries[slot];
        let _label = enc.label("overlay render pass");
        // The slot's previous frame has completed (after_fence), so its queries may be reset.
        enc.reset_queries(queries);
        enc.timestamp(queries, 0);
        // The painter sets its own viewport and scissors.
        enc.begin_render_pass_area(self.render_pass.raw, fb.raw, self.drawn_area(), &[]);
        let drawn = self.painter.cmd_draw(enc.raw(), self.extent, self.pixels_per_point, &self.primitives);
        enc.end_render_pass();
        enc.timestamp(queries, 1);
        self.timed[slot] = true;
        drawn.map_err(|e| anyhow!("overlay draw: {e}"))
    }
}

impl Drop for Overlay {
    fn drop(&mut self) {
        // Framebuffers, query pools, the pass and the upload pool drop with their owners
        // (after the painter, first in field order); none may go while the GPU uses it.
        let _ = self.device.wait_idle();
    }
}
