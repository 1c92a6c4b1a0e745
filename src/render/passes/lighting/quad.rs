//! `--light-volumes quad`: each light's bounding rectangle on the screen, the projection of
//! its range sphere's view-space box (`shaders/lighting/light_quad.vert`), drawn at the depth
//! of the sphere's nearest point: the depth test rejects the pixels whose surface lies in
//! front of the light. No mesh and no stencil: one instanced draw of two triangles per kind
//! of light. It shades more pixels than `backface` (the rectangle's corners, the surfaces
//! behind the sphere) for less vertex work. One query for all.

use super::rates::{Kit, PerRate, Rates, Shade, Vertex};
use super::Method;
use crate::render::passes::FrameCtx;
use crate::vk::{self as gpu, DepthMode, Encoder};
use ash::vk;

pub(super) struct Quad {
    point: PerRate,
    spot: PerRate,
    heat: PerRate,
}

impl Quad {
    pub fn new(kit: &Kit) -> gpu::Result<Quad> {
        // Reverse Z: the surface passes where it is no nearer than the sphere's front.
        let adjust = |d: &mut gpu::GraphicsPipelineDesc| {
            d.depth = DepthMode { test: true, write: false, compare: vk::CompareOp::GREATER_OR_EQUAL };
        };
        Ok(Quad {
            point: kit.lights("quad", Vertex::LightQuad, Shade::Point, adjust)?,
            spot: kit.lights("quad", Vertex::LightQuad, Shade::Spot, adjust)?,
            heat: kit.lights("quad", Vertex::LightQuad, Shade::Heat, adjust)?,
        })
    }
}

impl Method for Quad {
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, heat: bool, counted: &dyn Fn(u32, &dyn Fn())) {
        let c = frame.slot.counts;
        let quads = |pipelines: &PerRate, first: u32, count: u32| {
            if count > 0 {
                rates.each(enc, pipelines, false, || enc.draw(6, count, 0, first));
            }
        };
        counted(0, &|| match heat {
            true => quads(&self.heat, 0, c.volumes()),
            false => {
                quads(&self.point, 0, c.points);
                quads(&self.spot, c.points, c.spots);
            }
        });
    }
}
