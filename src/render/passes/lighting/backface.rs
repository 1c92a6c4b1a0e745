//! `--light-volumes backface`: the back faces of each volume behind the surface (reverse-Z
//! LESS_OR_EQUAL), one instanced draw per volume mesh, no stencil. One query for all.

use super::rates::{Kit, PerRate, Rates, Shade, Vertex};
use super::{draw_volumes_instanced, Method};
use crate::render::passes::FrameCtx;
use crate::vk::{self as gpu, DepthMode, Encoder};
use ash::vk;

pub(super) struct Backface {
    /// One pipeline per kind of light: the spheres, then the cones.
    point: PerRate,
    spot: PerRate,
    heat: PerRate,
}

impl Backface {
    pub fn new(kit: &Kit) -> gpu::Result<Backface> {
        let adjust = |d: &mut gpu::GraphicsPipelineDesc| {
            d.cull = vk::CullModeFlags::FRONT;
            d.depth = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS_OR_EQUAL };
        };
        Ok(Backface {
            point: kit.lights("backface", Vertex::Volume, Shade::Point, adjust)?,
            spot: kit.lights("backface", Vertex::Volume, Shade::Spot, adjust)?,
            heat: kit.lights("backface", Vertex::Volume, Shade::Heat, adjust)?,
        })
    }
}

impl Method for Backface {
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, heat: bool, counted: &dyn Fn(u32, &dyn Fn())) {
        let (c, v) = (frame.slot.counts, &frame.scene.volumes);
        counted(0, &|| {
            if heat {
                rates.each(enc, &self.heat, false, || draw_volumes_instanced(enc, frame));
                return;
            }
            if c.points > 0 {
                rates.each(enc, &self.point, false, || v.draw(enc, v.sphere, c.points, 0));
            }
            if c.spots > 0 {
                rates.each(enc, &self.spot, false, || v.draw(enc, v.cone, c.spots, c.points));
            }
        });
    }
}
