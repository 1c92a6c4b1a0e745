//! `--light-volumes fullscreen`: every light shades every geometry pixel, one instanced
//! full-screen draw (also the draw of the directional lights beyond the first, whatever
//! the method). One query for all.

use super::rates::{Kit, PerRate, Rates, Vertex, GEOMETRY_PIXELS};
use super::Method;
use crate::render::passes::FrameCtx;
use crate::vk::{self as gpu, Encoder};

pub(super) struct Fullscreen {
    shade: PerRate,
    heat: PerRate,
}

impl Fullscreen {
    pub fn new(kit: &Kit) -> gpu::Result<Fullscreen> {
        let adjust = |d: &mut gpu::GraphicsPipelineDesc| d.depth = GEOMETRY_PIXELS;
        Ok(Fullscreen {
            shade: kit.lights("full screen", Vertex::LightFullscreen, false, adjust)?,
            heat: kit.lights("full screen", Vertex::LightFullscreen, true, adjust)?,
        })
    }

    /// The lights `first..first + count` of the light array, each over every geometry pixel.
    pub fn draw(&self, enc: &Encoder, rates: &Rates, heat: bool, first: u32, count: u32) {
        let pipelines = if heat { &self.heat } else { &self.shade };
        rates.each(enc, pipelines, false, || enc.draw(3, count, 0, first));
    }
}

impl Method for Fullscreen {
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, heat: bool, counted: &dyn Fn(u32, &dyn Fn())) {
        counted(0, &|| self.draw(enc, rates, heat, 0, frame.slot.counts.volumes()));
    }
}
