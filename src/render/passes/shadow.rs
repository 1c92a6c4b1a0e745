//! SHADOW pass: every shadow map of the frame into its tile of the shadow atlas, depth only,
//! before the scene render pass (`render::shadows` chooses the tiles and their matrices).
//!
//! One viewport and scissor per tile that renders this frame (`shadows::TileCache`: the
//! others keep their maps in the loaded atlas), cleared first; the opaque draws whose
//! bounding sphere may touch the tile's volume (culled when the frame is prepared), with the tile index in the push constants (in the draw's unused emissive.w), so the
//! caster vertex shader picks the tile's world → light-clip matrix from the frame set.
//! Alpha-tested materials get a fragment shader that discards their cut-outs; the rest have
//! none. Faces of both sides cast (no culling: open meshes and planes cast too); a slope-scaled
//! rasterizer bias plus the receivers' normal offset keep lit surfaces free of acne.

use super::{desc, BuildCtx, FrameCtx, Pass, PrepareCtx};
use crate::render::frame::{FrameBinding, FrameSlot};
use crate::render::queries::{Counter, QueryResults};
use crate::render::scene_gpu::{DrawPush, SCENE_STAGES};
use crate::render::shadows::{self, AtlasLayout, TileCache, CASTER_DEPTH_BIAS};
use crate::render::FrameStats;
use crate::vk::{self as gpu, BlendMode, DepthMode, Encoder, Pipeline, PipelineLayout, ShaderModule};
use ash::vk;

/// Bit of `DrawPush::albedo.w` for an alpha map (`MAP_ALPHA` in material.glsl).
const MAP_ALPHA: u32 = 1;

/// The caster push constants: the draw's, with its tile's index in the bits of the unused
/// `emissive.w` (the draw's block is the 128 bytes every device takes). Mirrors
/// `shadow/caster.vert`.
fn caster_push(draw: &DrawPush, tile: u32) -> DrawPush {
    let mut p = *draw;
    p.emissive[3] = f32::from_bits(tile);
    p
}

/// The scene's vertices as the casters read them: position (location 0) and uv (1) only.
fn caster_vertex() -> gpu::VertexLayout {
    crate::render::scene_gpu::position_uv_vertex()
}

pub struct Shadow {
    layout: PipelineLayout,
    /// Depth only, no fragment shader.
    solid: Pipeline,
    /// With the alpha cut-out.
    alpha: Pipeline,
    /// Caster samples that passed the depth test (the traffic model's shadow depth tests).
    counter: Counter,
    /// Where the maps lie in the atlas.
    atlas: AtlasLayout,
    /// Bounds of every mesh draw (the cascades' depth ranges cover them).
    bounds: (glam::Vec3, glam::Vec3),
    /// What each tile holds across frames (`--shadow-cache`).
    cache: TileCache,
    keep_maps: bool,
}

impl Shadow {
    pub fn new(ctx: &mut BuildCtx) -> gpu::Result<Shadow> {
        let device = ctx.device;
        let push =
            [vk::PushConstantRange::default().stage_flags(SCENE_STAGES).size(std::mem::size_of::<DrawPush>() as u32)];
        let layout = PipelineLayout::new(
            device,
            &[ctx.frame_layout.raw, ctx.scene.materials.layout.raw],
            &push,
            "shadow caster pipeline layout",
        )?;
        let vs = ShaderModule::new(device, "shadow/caster.vert")?;
        let fs = ShaderModule::new(device, "shadow/caster_alpha.frag")?;
        let caster = |name: &'static str, fs: Option<vk::ShaderModule>| {
            let mut d = desc(ctx, name, layout.raw, vs.raw, fs);
            d.vertex = Some(caster_vertex());
            d.depth = DepthMode { test: true, write: true, compare: vk::CompareOp::LESS };
            d.depth_bias = Some(CASTER_DEPTH_BIAS);
            d.blend = BlendMode::NoColor;
            d.color_attachments = 0;
            Pipeline::graphics(device, &d)
        };
        let scene = ctx.scene;
        Ok(Shadow {
            atlas: *ctx.atlas.expect("a shadow pass has an atlas layout"),
            bounds: shadows::scene_bounds(scene.opaque.iter().chain(&scene.translucent)),
            cache: TileCache::default(),
            keep_maps: ctx.settings.shadows.cache,
            solid: caster("shadow caster", None)?,
            alpha: caster("shadow caster (alpha cut-out)", Some(fs.raw))?,
            layout,
            counter: ctx.queries.counter("shadow", false, true),
        })
    }
}

impl Pass for Shadow {
    /// The frame's maps: which lights get one, where, with what matrices (smaller with a
    /// render scale below 1); then which tiles still hold theirs and which casters the others
    /// draw.
    fn prepare(&mut self, ctx: &mut PrepareCtx) {
        let atlas = self.atlas.at_render_scale(ctx.render_scale);
        let mut frame = shadows::frame(&atlas, ctx.view, self.bounds, ctx.extent);
        self.cache.plan(&mut frame, &ctx.scene.opaque, self.keep_maps);
        ctx.writes.put(FrameBinding::ShadowUniforms, &[frame.uniforms]);
        ctx.writes.shadow = frame;
    }

    fn record(&self, enc: &Encoder, frame: &FrameCtx) {
        // The counter is recorded even when every map is kept (it then counts 0), so every
        // declared query of the frame has a result.
        frame.counted(enc, self.counter, || self.record_tiles(enc, frame));
    }

    fn stats(&self, results: &QueryResults, _slot: &FrameSlot, stats: &mut FrameStats) {
        stats.shadow_samples = results.samples(self.counter).unwrap_or(0);
    }

    /// The tiles rendered and kept, their casters and texels.
    fn frame_stats(&self, slot: &FrameSlot, stats: &mut FrameStats) {
        let rendered = slot.shadow.tiles.iter().filter(|t| t.render);
        stats.shadow_tiles_rendered = rendered.clone().count() as u32;
        stats.shadow_tiles_cached = slot.shadow.tiles.len() as u32 - stats.shadow_tiles_rendered;
        stats.shadow_draws = rendered.clone().map(|t| t.draws.len() as u32).sum();
        stats.shadow_texels_rendered =
            rendered.map(|t| u64::from(t.rect.extent.width) * u64::from(t.rect.extent.height)).sum();
    }
}

impl Shadow {
    /// The tiles that render this frame, each cleared, then its casters.
    fn record_tiles(&self, enc: &Encoder, frame: &FrameCtx) {
        let scene = frame.scene;
        // Every map kept: record nothing. (lavapipe crashes in its queue thread on a command
        // buffer that binds sets and buffers here but no pipeline and draws nothing: seen in
        // the demo's second frame slot.)
        if !frame.slot.shadow.tiles.iter().any(|t| t.render) {
            return;
        }
        enc.bind_sets(&self.layout, 0, &[frame.frame_set()]);
        enc.bind_vertex_buffer(&scene.vertices);
        enc.bind_index_buffer(&scene.indices);
        // Tiles not rendered keep the map an earlier frame left in the (loaded) atlas.
        for tile in frame.slot.shadow.tiles.iter().filter(|t| t.render) {
            let _l = enc.label(&format!("shadow tile {}", tile.index));
            enc.set_viewport_scissor(tile.rect);
            // Shadow maps keep forward depth (nearer is less): cleared to the far plane.
            enc.clear_depth(tile.rect, 1.0);
            // (pipeline is alpha-tested, bound material)
            let mut bound: Option<(bool, usize)> = None;
            for draw in tile.draws.iter().map(|&d| &scene.opaque[d as usize]) {
                let alpha = (draw.push.albedo[3] + 0.5) as u32 & MAP_ALPHA != 0;
                if bound.map(|b| b.0) != Some(alpha) {
                    enc.bind_pipeline(if alpha { &self.alpha } else { &self.solid });
                }
                if alpha && bound != Some((true, draw.material)) {
                    enc.bind_sets(&self.layout, 1, &[scene.materials.sets[draw.material]]);
                }
                bound = Some((alpha, if alpha { draw.material } else { usize::MAX }));
                enc.push(&self.layout, SCENE_STAGES, &caster_push(&draw.push, tile.index));
                let m = draw.mesh;
                enc.draw_indexed(m.index_count, 1, m.first_index, m.vertex_offset, 0);
            }
        }
    }
}
