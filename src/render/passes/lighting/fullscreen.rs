//! `--light-volumes fullscreen`: every light shades every geometry pixel, one instanced
//! full-screen draw (also the draw of the directional lights beyond the first, whatever
//! the method). One query for all.

use super::rates::{Kit, PerRate, Rates, Shade, Vertex, GEOMETRY_PIXELS};
use super::Method;
use crate::render::passes::FrameCtx;
use crate::vk::{self as gpu, Encoder};

pub(super) struct Fullscreen {
    /// One pipeline per kind of light: points, then spots.
    point: PerRate,
    spot: PerRate,
    heat: PerRate,
}

/// The directional lights beyond the first, whatever the method: full screen, instanced.
pub(super) struct Directional {
    shade: PerRate,
    heat: PerRate,
}

/// Full-screen light draws over the geometry pixels.
fn adjust(d: &mut gpu::GraphicsPipelineDesc) {
    d.depth = GEOMETRY_PIXELS;
}

impl Directional {
    pub fn new(kit: &Kit) -> gpu::Result<Directional> {
        Ok(Directional {
            shade: kit.lights("full screen", Vertex::LightFullscreen, Shade::Directional, adjust)?,
            heat: kit.lights("full screen", Vertex::LightFullscreen, Shade::Heat, adjust)?,
        })
    }

    /// The directional lights `first..first + count` of the light array (those beyond the
    /// first), each over every geometry pixel.
    pub fn draw(&self, enc: &Encoder, rates: &Rates, heat: bool, first: u32, count: u32) {
        draw(enc, rates, if heat { &self.heat } else { &self.shade }, first, count);
    }
}

impl Fullscreen {
    pub fn new(kit: &Kit) -> gpu::Result<Fullscreen> {
        Ok(Fullscreen {
            point: kit.lights("full screen", Vertex::LightFullscreen, Shade::Point, adjust)?,
            spot: kit.lights("full screen", Vertex::LightFullscreen, Shade::Spot, adjust)?,
            heat: kit.lights("full screen", Vertex::LightFullscreen, Shade::Heat, adjust)?,
        })
    }
}

/// The lights `first..first + count` of the light array with `pipelines`, each over every
/// geometry pixel (none when `count` is 0).
fn draw(enc: &Encoder, rates: &Rates, pipelines: &PerRate, first: u32, count: u32) {
    if count > 0 {
        rates.each(enc, pipelines, false, || enc.draw(3, count, 0, first));
    }
}

impl Method for Fullscreen {
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, heat: bool, counted: &dyn Fn(u32, &dyn Fn())) {
        let c = frame.slot.counts;
        counted(0, &|| match heat {
            true => draw(enc, rates, &self.heat, 0, c.volumes()),
            false => {
                draw(enc, rates, &self.point, 0, c.points);
                draw(enc, rates, &self.spot, c.points, c.spots);
            }
        });
    }
}
