//! `--light-volumes clustered` (the default): one full-screen draw; each pixel loops over
//! its cluster's light list (`render::clusters`, binned before the render pass). Its heat
//! map shows the list's length. Outside the debug views this draw also writes the base
//! (ambient + sun) in place of the base draw: one G-buffer read and one blend per pixel
//! instead of two ([`merged_base`]); it then has no query of its own.

use super::rates::{Kit, PerRate, Rates};
use super::Method;
use crate::render::lights::LightCounts;
use crate::render::passes::FrameCtx;
use crate::render::{DebugView, LightVolumes};
use crate::vk::{self as gpu, BlendMode, Encoder};

pub(super) struct Clustered {
    /// Every point and spot light over the cluster lists (the heat map too: the push
    /// constant's view selects it).
    lights: PerRate,
    /// The same draw writing the base as well, blend replace.
    with_base: PerRate,
}

impl Clustered {
    pub fn new(kit: &Kit) -> gpu::Result<Clustered> {
        let path = "lighting/clustered.frag";
        Ok(Clustered {
            lights: kit.full("clustered lights", path, true, BlendMode::Additive)?,
            with_base: kit.full("clustered lights + base", path, true, BlendMode::Replace)?,
        })
    }
}

impl Method for Clustered {
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, _heat: bool, counted: &dyn Fn(u32, &dyn Fn())) {
        // With the base merged in, the one draw was recorded as the base.
        if !merged_base(frame.params.light_volumes, frame.params.debug_view, frame.slot.counts) {
            counted(0, &|| rates.each(enc, &self.lights, false, || enc.draw(3, 1, 0, 0)));
        }
    }

    /// The merged draw, recorded as the frame's base.
    fn record_with_base(&self, enc: &Encoder, rates: &Rates) {
        rates.each(enc, &self.with_base, true, || enc.draw(3, 1, 0, 0));
    }
}

/// Whether the clustered draw also writes the base (ambient + sun) in place of the base draw:
/// the clustered method with lights to shade, outside the debug views. Its shaded fragments
/// are then the base draw's (every geometry pixel), and it has no light query of its own.
pub(super) fn merged_base(method: LightVolumes, view: DebugView, counts: LightCounts) -> bool {
    method == LightVolumes::Clustered && view == DebugView::Final && counts.volumes() > 0
}
