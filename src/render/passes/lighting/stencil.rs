//! `--light-volumes stencil`: batches of lights, one stencil bit each. Mark every light of
//! the batch (colour off, both faces, depth-fail inverts the light's bit), then shade each
//! (its bit set, front faces culled, pass op zero so the next batch starts clear): two
//! pipeline binds per batch. Each light has two queries: its marked and its shaded samples.

use super::rates::{Kit, PerRate, Rates, Shade, Vertex};
use super::Method;
use crate::render::passes::FrameCtx;
use crate::render::FrameStats;
use crate::vk::{self as gpu, BlendMode, DepthMode, Encoder, Pipeline, StencilMode};
use ash::vk;

pub(super) struct Stencil {
    /// Two-sided stencil marking of a light volume: no colour, depth test without writes.
    mark: Pipeline,
    /// Shade where the mark is set (then zero it); front faces culled, no depth test. One
    /// pipeline per kind of light: a batch binds the spot lights' when it reaches them.
    point: PerRate,
    spot: PerRate,
    heat: PerRate,
}

impl Stencil {
    pub fn new(kit: &Kit) -> gpu::Result<Stencil> {
        let mut d = kit.desc("light volume mark", Vertex::Volume, None);
        d.depth = DepthMode::REVERSE_Z_READ;
        d.stencil = StencilMode::MarkVolume;
        d.blend = BlendMode::NoColor;
        let mark = Pipeline::graphics(kit.ctx.device, &d)?;
        let adjust = |d: &mut gpu::GraphicsPipelineDesc| {
            d.cull = vk::CullModeFlags::FRONT;
            d.stencil = StencilMode::ShadeMarked;
        };
        Ok(Stencil {
            mark,
            point: kit.lights("stencil", Vertex::Volume, Shade::Point, adjust)?,
            spot: kit.lights("stencil", Vertex::Volume, Shade::Spot, adjust)?,
            heat: kit.lights("stencil", Vertex::Volume, Shade::Heat, adjust)?,
        })
    }
}

impl Method for Stencil {
    fn record(&self, enc: &Encoder, frame: &FrameCtx, rates: &Rates, heat: bool, counted: &dyn Fn(u32, &dyn Fn())) {
        let c = frame.slot.counts;
        let v = &frame.scene.volumes;
        let draw = |i: u32| v.draw(enc, if i < c.points { v.sphere } else { v.cone }, 1, i);
        // Points come first in the light array, then spots.
        let shade = |i: u32| match (heat, i < c.points) {
            (true, _) => &self.heat,
            (false, true) => &self.point,
            (false, false) => &self.spot,
        };
        let batch_size = rates.batch();
        for batch in (0..c.volumes()).step_by(batch_size as usize) {
            let lights = batch..(batch + batch_size).min(c.volumes());
            enc.bind_pipeline(&self.mark);
            for i in lights.clone() {
                enc.stencil(0xff, 1 << (i - batch), 0);
                counted(2 * i, &|| draw(i));
            }
            for i in lights {
                let bit = 1 << (i - batch);
                // One rate: bound at the batch's first light and where the spots begin.
                if rates.single() && (i == batch || i == c.points) {
                    enc.bind_pipeline(&shade(i)[0]);
                }
                // Every rate inside the light's one query (its shaded samples).
                counted(2 * i + 1, &|| {
                    for (rate, pipeline) in rates.iter().zip(shade(i)) {
                        if !rates.single() {
                            enc.bind_pipeline(pipeline);
                        }
                        enc.stencil(bit | rates.edge_mask, bit, bit | rate.edge_ref);
                        draw(i);
                    }
                });
            }
        }
    }

    fn light_queries(&self, volumes: u32) -> u32 {
        2 * volumes
    }

    fn stats(&self, lights: &[u64], stats: &mut FrameStats) {
        stats.mark_samples_passed = lights.iter().step_by(2).sum();
        stats.shaded_per_light = lights.iter().skip(1).step_by(2).copied().collect();
        stats.shaded_fragments = stats.shaded_per_light.iter().sum();
    }
}
