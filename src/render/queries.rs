//! GPU queries as named slots: passes declare the counters they record when they are built
//! ([`QueryDecl`]), each frame slot owns pools sized to the declarations ([`FrameQueries`]),
//! and results are read back by slot, never by a bare index.
//!
//! * timestamps: one before the frame and one after every subpass (subpass `i` runs between
//!   timestamps `i` and `i + 1`), with `Settings::stats` or `counters`;
//! * counters (with `Settings::counters`): a pipeline-statistics query of fragment-shader
//!   invocations and/or an occlusion query of samples that passed, per declared counter;
//! * per-light occlusion queries of the lighting pass (two per point/spot light), grown with
//!   the light count.

use crate::vk::{self as gpu, Device, Encoder, QueryPool};
use ash::vk;
use std::sync::Arc;

/// A declared counter: which queries of the frame's pools it owns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counter {
    invocations: Option<u32>,
    samples: Option<u32>,
}

/// The counters every pass declared, in declaration order.
#[derive(Clone, Debug, Default)]
pub struct QueryDecl {
    /// Names of the fragment-invocation counters (reported in `FrameStats`).
    pub invocation_names: Vec<&'static str>,
    pub samples: u32,
}

impl QueryDecl {
    /// Declares a counter called `name` counting fragment-shader invocations (reported under
    /// that name) and/or samples that passed every test.
    pub fn counter(&mut self, name: &'static str, invocations: bool, samples: bool) -> Counter {
        let mut c = Counter::default();
        if invocations {
            c.invocations = Some(self.invocation_names.len() as u32);
            self.invocation_names.push(name);
        }
        if samples {
            c.samples = Some(self.samples);
            self.samples += 1;
        }
        c
    }
}

/// One frame slot's query pools.
pub struct FrameQueries {
    pub timestamps: QueryPool,
    invocations: Option<QueryPool>,
    samples: Option<QueryPool>,
    /// Two per point/spot light (mark, shade); `None` without counters.
    lights: Option<QueryPool>,
    precise: vk::QueryControlFlags,
}

/// Results of one completed frame, by slot.
#[derive(Clone, Debug, Default)]
pub struct QueryResults {
    pub timestamps: Vec<u64>,
    invocations: Vec<u64>,
    samples: Vec<u64>,
    /// Per-light occlusion results (two per light), as many as the frame used.
    pub lights: Vec<u64>,
}

impl QueryResults {
    pub fn invocations(&self, c: Counter) -> Option<u64> {
        c.invocations.and_then(|i| self.invocations.get(i as usize).copied())
    }
    pub fn samples(&self, c: Counter) -> Option<u64> {
        c.samples.and_then(|i| self.samples.get(i as usize).copied())
    }
    /// Fragment invocations by counter name, in declaration order.
    pub fn named_invocations(&self, decl: &QueryDecl) -> Vec<(String, u64)> {
        decl.invocation_names.iter().zip(&self.invocations).map(|(n, v)| (n.to_string(), *v)).collect()
    }
}

fn light_pool(device: &Arc<Device>, lights: usize) -> gpu::Result<QueryPool> {
    QueryPool::new(
        device,
        vk::QueryType::OCCLUSION,
        2 * lights.max(1) as u32,
        vk::QueryPipelineStatisticFlags::empty(),
        "light occlusion queries",
    )
}

impl FrameQueries {
    /// Pools for `subpasses` timestamps and the declared counters (`counters`: whether to
    /// count at all), with room for `lights` point/spot lights.
    pub fn new(
        device: &Arc<Device>,
        decl: &QueryDecl,
        subpasses: usize,
        counters: bool,
        lights: usize,
    ) -> gpu::Result<FrameQueries> {
        let stats = vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS;
        let n_inv = decl.invocation_names.len() as u32;
        let invocations = if counters && device.caps.pipeline_statistics && n_inv > 0 {
            Some(QueryPool::new(device, vk::QueryType::PIPELINE_STATISTICS, n_inv, stats, "fragment invocations")?)
        } else {
            None
        };
        let samples = if counters && decl.samples > 0 {
            Some(QueryPool::new(
                device,
                vk::QueryType::OCCLUSION,
                decl.samples,
                vk::QueryPipelineStatisticFlags::empty(),
                "pass occlusion queries",
            )?)
        } else {
            None
        };
        Ok(FrameQueries {
            timestamps: QueryPool::new(
                device,
                vk::QueryType::TIMESTAMP,
                subpasses as u32 + 1,
                vk::QueryPipelineStatisticFlags::empty(),
                "pass timestamps",
            )?,
            invocations,
            samples,
            lights: if counters { Some(light_pool(device, lights)?) } else { None },
            precise: if device.caps.occlusion_precise {
                vk::QueryControlFlags::PRECISE
            } else {
                vk::QueryControlFlags::empty()
            },
        })
    }

    /// Makes room for `lights` point/spot lights; returns the pool it replaced, which a
    /// frame in flight may still use (retire it).
    pub fn grow_lights(&mut self, device: &Arc<Device>, lights: usize) -> gpu::Result<Option<QueryPool>> {
        match &self.lights {
            Some(p) if p.count < 2 * lights.max(1) as u32 => Ok(self.lights.replace(light_pool(device, lights)?)),
            _ => Ok(None),
        }
    }

    /// Resets every pool (outside a render pass, before the frame).
    pub fn reset(&self, enc: &Encoder) {
        enc.reset_queries(&self.timestamps);
        for p in [&self.lights, &self.samples, &self.invocations].into_iter().flatten() {
            enc.reset_queries(p);
        }
    }

    pub fn timestamp(&self, enc: &Encoder, index: u32) {
        enc.timestamp(&self.timestamps, index);
    }

    pub fn begin(&self, enc: &Encoder, c: Counter) {
        if let (Some(p), Some(i)) = (&self.samples, c.samples) {
            enc.begin_query(p, i, self.precise);
        }
        if let (Some(p), Some(i)) = (&self.invocations, c.invocations) {
            enc.begin_query(p, i, vk::QueryControlFlags::empty());
        }
    }

    pub fn end(&self, enc: &Encoder, c: Counter) {
        if let (Some(p), Some(i)) = (&self.samples, c.samples) {
            enc.end_query(p, i);
        }
        if let (Some(p), Some(i)) = (&self.invocations, c.invocations) {
            enc.end_query(p, i);
        }
    }

    /// Whether per-light queries are recorded.
    pub fn counts_lights(&self) -> bool {
        self.lights.is_some()
    }

    /// Runs `draw` inside per-light occlusion query `index` (when counting).
    pub fn light(&self, enc: &Encoder, index: u32, draw: impl FnOnce()) {
        match &self.lights {
            Some(p) => {
                enc.begin_query(p, index, self.precise);
                draw();
                enc.end_query(p, index);
            }
            None => draw(),
        }
    }

    /// Results of the completed frame: every timestamp and counter, and the first
    /// `light_queries` per-light queries.
    pub fn results(&self, light_queries: u32) -> gpu::Result<QueryResults> {
        let all = |p: &Option<QueryPool>, n: u32| p.as_ref().map_or(Ok(vec![]), |p| p.results(n.min(p.count)));
        Ok(QueryResults {
            timestamps: self.timestamps.results(self.timestamps.count)?,
            invocations: all(&self.invocations, u32::MAX)?,
            samples: all(&self.samples, u32::MAX)?,
            lights: if light_queries > 0 { all(&self.lights, light_queries)? } else { vec![] },
        })
    }
}
