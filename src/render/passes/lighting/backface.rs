//! `--light-volumes backface`: the back faces of each volume behind the surface (reverse-Z
//! LESS_OR_EQUAL), one instanced draw per volume mesh, no stencil. One query for all.

use super::rates::{Kit, PerRate, Rates, Vertex};
use super::{draw_volumes_instanced, Method};
use crate::render::passes::FrameCtx;
use crate::vk::{self as gpu, DepthMode, Encoder};
use ash::vk;

pub(super) struct Backface {
    shade: PerRate,
    heat: PerRate,
}

impl Backface {
    pub fn new(kit: &Kit) -> gpu::Result<Backface> {
        let adjust = |d: &mut gpu::GraphicsPipelineDesc| {
            d.cull = vk::CullModeFlags::FRONT;
            d.depth = DepthMode { test: true, write: false, compare: vk::CompareOp::LESS_OR_EQUAL };
        };
        Ok(Backface {
            shade: kit.lights("backface", Vertex::Volume, false, adjust)?,
            heat: kit.lights("backface", Vertex::Volume, true, adjust)?,
        })
    }
}

impl Method for Backface {
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, heat: bool, counted: &dyn Fn(u32, &dyn Fn())) {
        let pipelines = if heat { &self.heat } else { &self.shade };
        counted(0, &|| rates.each(enc, pipelines, false, || draw_volumes_instanced(enc, frame)));
    }
}
