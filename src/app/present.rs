//! The present loop: one frame per redraw (wait for the slot, prepare, record, submit,
//! present), the swapchain's recreation, the light animation, and what the overlay and the
//! title show.

use super::camera::Moves;
use super::overlay::{Overlay, Snapshot};
use super::screenshot::{record_image_copy, save_bgra_or_rgba};
use super::{State, FRAMES_IN_FLIGHT};
use anyhow::Result;
use ash::vk;
use std::time::Instant;
use vkdefer::render::{Settings, ShadowSettings};
use vkdefer::scene::LightKind;
use vkdefer::vk::{Acquired, Swapchain};
use winit::keyboard::KeyCode;

impl State {
    pub(super) fn recreate(&mut self, vsync: bool) -> Result<bool> {
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false);
        }
        // The old swapchain's images may still be read by frames in flight (no
        // VK_EXT_swapchain_maintenance1 fences on the drivers this runs on): wait, unless a
        // rebuild just did.
        if !self.idle {
            self.device.wait_idle()?;
        }
        let old = self.swapchain.take();
        let sc = Swapchain::new(
            &self.device,
            &self.surface,
            vk::Extent2D { width: size.width, height: size.height },
            vsync,
            old.as_ref(),
        )?;
        drop(old);
        if sc.extent.width == 0 || sc.extent.height == 0 {
            return Ok(false);
        }
        let size = self.shadow_size.for_frame(sc.extent.width, sc.extent.height);
        let s = self.renderer.settings();
        if size != s.shadows.size {
            let settings = Settings { shadows: ShadowSettings { size, ..s.shadows }, ..s.clone() };
            self.rebuild(settings, &format!("shadow maps of {} texels for the window", size.texels()))?;
        }
        let views: Vec<vk::ImageView> = sc.views.iter().map(|v| v.raw).collect();
        self.renderer.attach_swapchain(sc.extent, &views)?;
        if let Some(o) = &mut self.overlay {
            o.attach(sc.extent, &views)?;
        }
        self.swapchain = Some(sc);
        self.needs_recreate = false;
        Ok(true)
    }

    pub(super) fn animate(&mut self, dt: f32) {
        if !self.paused {
            self.light_time += dt;
        }
        let t = self.light_time;
        let scene = self.renderer.scene_mut();
        for (i, (l, base)) in scene.lights.iter_mut().zip(&self.base_lights).enumerate() {
            let phase = i as f32 * 0.7;
            // Zero at t = 0: a paused demo shows the scene exactly as given.
            let offset =
                glam::Vec3::new((t * 0.6 + phase).sin() - phase.sin(), 0.0, (t * 0.5 + phase).cos() - phase.cos())
                    * 0.6;
            match (&mut l.kind, &base.kind) {
                (LightKind::Point { position, .. }, LightKind::Point { position: p0, .. }) => *position = *p0 + offset,
                (LightKind::Spot { position, .. }, LightKind::Spot { position: p0, .. }) => *position = *p0 + offset,
                _ => {}
            }
        }
    }

    /// Draws one frame; returns false when nothing was drawn (minimized or outdated).
    pub(super) fn draw(&mut self, vsync: bool) -> Result<bool> {
        let slot = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        self.frames[slot].ctx.wait()?;
        self.slot_completed(slot)?;
        if self.needs_recreate && !self.recreate(vsync)? {
            return Ok(false);
        }
        if !self.advance(slot, vsync)? {
            return Ok(false);
        }
        self.present(slot)
    }

    /// The slot's previous frame is complete (its fence waited): its statistics, exposure
    /// meter and the overlay's retired objects.
    fn slot_completed(&mut self, slot: usize) -> Result<()> {
        if self.slot_written[slot] {
            // The slot's previous frame is complete: its timestamps and meter are ready.
            self.renderer.meter_exposure(slot, Some((Instant::now() - self.last).as_secs_f32().min(0.1)));
            if let Some(st) = self.renderer.slot_stats(slot)? {
                self.gpu_ms.0 += st.gpu_total_ms;
                self.gpu_ms.1 += 1;
                self.gpu_all.push(st.gpu_total_ms);
                self.last_stats = Some(st);
            }
        }
        if let Some(o) = &mut self.overlay {
            o.after_fence(slot);
        }
        Ok(())
    }

    /// Moves the camera and the lights by the time since the last frame, and runs the
    /// overlay's UI frame and the changes it asks for; false when the swapchain could not
    /// be recreated after them.
    fn advance(&mut self, slot: usize, vsync: bool) -> Result<bool> {
        let now = Instant::now();
        let frame_ms = (now - self.last).as_secs_f64() * 1e3;
        let dt = (frame_ms as f32 * 1e-3).min(0.1);
        self.last = now;
        // The first frame's interval is the start-up's.
        if let Some(scale) = self.dynres.as_mut().filter(|_| self.frame > 0).and_then(|d| d.observe(frame_ms)) {
            // No image is made or freed: the next frame renders a smaller or larger corner.
            // (A rebuild to settings without TAA or a scale has no upscale pass: it stays.)
            if let Err(e) = self.renderer.set_render_scale(scale) {
                eprintln!("demo: render scale {scale:.2} not applied: {e}");
            }
        }
        let m = Moves {
            forward: self.key(KeyCode::KeyW) - self.key(KeyCode::KeyS),
            right: self.key(KeyCode::KeyD) - self.key(KeyCode::KeyA),
            up: self.key(KeyCode::KeyE) - self.key(KeyCode::KeyQ),
            fast: self.shift,
        };
        self.camera.update(m, dt);
        self.animate(dt);
        self.renderer.scene_mut().camera = self.camera.camera();
        if self.overlay.as_ref().is_some_and(|o| o.visible) {
            let gpu = self.last_stats.as_ref().map_or(0.0, |s| s.gpu_total_ms as f32);
            let snap = self.snapshot();
            let o = self.overlay.as_mut().expect("visible");
            o.push_frame_time(dt * 1000.0, gpu);
            let actions = o.build(&self.window, &snap, slot)?;
            for a in actions {
                self.apply(a)?;
            }
            if self.needs_recreate && !self.recreate(vsync)? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Records, submits and presents frame slot `slot`; false when the swapchain is out of date.
    fn present(&mut self, slot: usize) -> Result<bool> {
        let sc = self.swapchain.as_ref().expect("recreated");
        let index = match sc.acquire(self.frames[slot].image_available.raw)? {
            Acquired::Outdated => {
                self.needs_recreate = true;
                return Ok(false);
            }
            Acquired::Image { index, suboptimal } => {
                self.needs_recreate |= suboptimal;
                index
            }
        };
        self.renderer.prepare_frame(slot)?;
        let f = &mut self.frames[slot];
        let enc = f.ctx.begin()?;
        self.renderer.record_frame(&enc, slot, index as usize);
        let sc = self.swapchain.as_ref().expect("recreated");
        let overlay = self.overlay.as_mut().filter(|o| o.visible);
        let with_overlay = self.screenshot_overlay && overlay.is_some();
        let mut shot = None;
        if !with_overlay {
            if let Some(path) = self.pending_shot.take() {
                shot = Some((path, record_image_copy(&self.device, &enc, sc, index)?));
            }
        }
        if let Some(o) = overlay {
            o.record(&enc, slot, index as usize)?;
            if with_overlay {
                if let Some(path) = self.pending_shot.take() {
                    shot = Some((path, record_image_copy(&self.device, &enc, sc, index)?));
                }
            }
            if shot.is_some() {
                if let Some([x0, y0, x1, y1]) = o.panel {
                    eprintln!("demo: overlay panel {x0} {y0} {x1} {y1}");
                }
            }
        }
        self.slot_written[slot] = true;
        self.started.get_or_insert_with(Instant::now);
        self.idle = false;
        f.ctx.submit(
            &[(f.image_available.raw, vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)],
            &[sc.render_finished[index as usize]],
        )?;
        self.needs_recreate |= sc.present(index)?;
        if let Some((path, buffer)) = shot {
            f.ctx.wait()?;
            save_bgra_or_rgba(&buffer, sc.format, sc.extent, &path)?;
            eprintln!("demo: wrote {}", path.display());
        }
        self.frame += 1;
        self.title_frames += 1;
        let extent = sc.extent;
        self.update_title(extent);
        Ok(true)
    }

    /// Every half second: frames per second, GPU time and the settings in the title.
    fn update_title(&mut self, extent: vk::Extent2D) {
        let elapsed = self.title_at.elapsed().as_secs_f32();
        if elapsed >= 0.5 {
            let s = self.renderer.settings();
            let on = |b: bool| if b { "on" } else { "off" };
            self.window.set_title(&format!(
                "vkdefer | {:.1} fps | GPU {:.1} ms | view {:?} | {} | {:?} | {} lights | SSAO {} | bloom {} | \
                 exposure {:.2}{} | {:?} | {:?} | MSAA {}x | {}x{}",
                self.title_frames as f32 / elapsed,
                self.gpu_ms.0 / self.gpu_ms.1.max(1) as f64,
                s.debug_view,
                s.gbuffer.name(),
                s.light_volumes,
                self.renderer.scene().lights.len(),
                on(s.ssao.enabled),
                on(s.bloom.enabled),
                self.renderer.exposure(),
                if s.auto_exposure { " (auto)" } else { "" },
                s.tonemap,
                s.aa,
                s.msaa,
                extent.width,
                extent.height
            ));
            self.title_at = Instant::now();
            self.title_frames = 0;
            self.gpu_ms = (0.0, 0);
        }
    }

    /// What the overlay shows this frame.
    pub(super) fn snapshot(&self) -> Snapshot {
        let st = self.last_stats.clone().unwrap_or_default();
        let extent = self.swapchain.as_ref().map_or(vk::Extent2D::default(), |s| s.extent);
        let s = self.renderer.settings();
        let traffic = self.last_stats.as_ref().filter(|_| s.counters).map(|st| {
            use vkdefer::profile::{estimate, Model};
            let counts = vkdefer::profile::FrameCounts::measured(st, extent.width, extent.height, s.renderer);
            let plan = self.renderer.plan();
            let imm = estimate(plan, extent.width, extent.height, &counts, Model::Immediate, false);
            let tiled = estimate(plan, extent.width, extent.height, &counts, Model::TILED, false);
            (imm.total_bytes, tiled.total_bytes, tiled.fits_tile)
        });
        Snapshot {
            settings: s.clone(),
            pass_ms: st.gpu_ms.clone(),
            gpu_total_ms: st.gpu_total_ms,
            lights: self.renderer.scene().lights.len(),
            shaded_fragments: st.shaded_fragments,
            traffic,
            camera: self.renderer.scene().camera,
            fly_speed: self.camera.speed,
            exposure: self.renderer.exposure(),
            extent,
            auto_exposure_supported: self.device.caps.fragment_stores,
            msaa_counts: self.msaa_counts(),
            overlay_ms: self.overlay.as_ref().and_then(Overlay::median_ms),
            dynres: self.dynres.as_ref().map(|d| (d.target_ms, d.measured_ms.unwrap_or(0.0))),
        }
    }

    /// One line on exit: frames, frames per second, median GPU frame time.
    pub(super) fn print_summary(&self) {
        let Some(t0) = self.started else { return };
        let secs = t0.elapsed().as_secs_f64();
        let mut g = self.gpu_all.clone();
        g.sort_by(|a, b| a.total_cmp(b));
        let median = g.get(g.len() / 2).copied().unwrap_or(0.0);
        eprintln!(
            "demo: {} frames in {secs:.1} s: {:.2} fps, median GPU frame {median:.1} ms",
            self.frame,
            self.frame as f64 / secs.max(1e-9)
        );
        if let Some(ms) = self.overlay.as_ref().and_then(Overlay::median_ms) {
            eprintln!("demo: overlay pass median GPU {ms:.3} ms");
        }
        let scale = self.renderer.settings().render_scale;
        match &self.dynres {
            Some(d) => eprintln!(
                "demo: render scale {scale:.2} (target {:.1} ms, last measured frame {:.1} ms)",
                d.target_ms,
                d.measured_ms.unwrap_or(0.0)
            ),
            None => eprintln!("demo: render scale {scale:.2}"),
        }
        let s = self.renderer.settings();
        eprintln!(
            "demo: final settings: preset {} ssao {} bloom {} aa {} bulbs {} lights {} shadows {} msaa {}",
            s.gbuffer.name(),
            s.ssao.enabled,
            s.bloom.enabled,
            s.aa,
            s.bulbs,
            self.renderer.scene().lights.len(),
            s.shadows.enabled,
            s.msaa
        );
    }
}
