//! The set-0 data several passes read, prepared by the first of them that runs (each calls
//! these in its `prepare`; `FrameWrites::has` makes the rest skip it): the light array with
//! the cluster lists, and the meter's reset.

use super::PrepareCtx;
use crate::render::clusters::{self, ClusterLists};
use crate::render::frame::{FrameBinding, LIGHT_HEADER, METER_BYTES};
use crate::render::lights::pack_lights;

/// The frame's lights and their cluster lists into `writes` (binding 1 and, with `grid`,
/// binding 3; empty lists without), unless a pass put them already this frame: every pass
/// that reads the lights calls this in its `prepare`, and the first one packs. The shadow
/// pass has put its tiles before (it comes first), which the light array names.
pub fn prepare_lights(ctx: &mut PrepareCtx) {
    if ctx.writes.has(FrameBinding::Lights) {
        return;
    }
    let scene = ctx.view;
    let shadow_tiles = &ctx.writes.shadow.light_tile;
    let (all, counts) = pack_lights(&scene.lights, &scene.camera.view(), shadow_tiles, ctx.cookie_of);
    let binning = std::time::Instant::now();
    let extent = ctx.extent;
    let lists = match ctx.clusters {
        Some(grid) => {
            let proj = scene.camera.projection(extent.width as f32 / extent.height as f32);
            let volumes = &all[..counts.volumes() as usize];
            clusters::bin(volumes, &proj, extent.width, extent.height, scene.camera.near, grid)
        }
        None => ClusterLists::empty(),
    };
    let w = &mut *ctx.writes;
    w.cluster_bin_ms = binning.elapsed().as_secs_f64() * 1e3;
    w.cluster_entries = lists.indices.len();
    w.put(FrameBinding::ClusterLists, &lists.to_words((counts.volumes(), counts.directional), counts.points));
    let mut bytes = vec![0u8; LIGHT_HEADER];
    bytes[..4].copy_from_slice(&(all.len() as u32).to_ne_bytes());
    bytes.extend_from_slice(bytemuck::cast_slice(&all));
    w.put(FrameBinding::Lights, &bytes);
    w.counts = counts;
}

/// The meter's counters from 0 (binding 2), unless a pass did so this frame: every pass that
/// writes the meter (the tonemap's exposure metering, the light-list counters) calls this in
/// its `prepare`.
pub fn reset_meter(ctx: &mut PrepareCtx) {
    if !ctx.writes.has(FrameBinding::Meter) {
        ctx.writes.put(FrameBinding::Meter, &[0u8; METER_BYTES]);
    }
}
