//! The memory-traffic model: the project's definition of "bytes moved per frame".
//!
//! [`estimate`] walks the frame's [`Plan`] (render passes with each attachment's load/store
//! ops; attachments with their formats, sizes and usages; subpasses with the attachments they
//! write, read as input attachments, test against and sample) and charges each attachment the
//! bytes a frame moves between the GPU and memory. Fragment counts come from GPU queries ([`FrameCounts`]), never from guesses.
//! One rule throughout: what the frame skips (a pass it does not run, a shadow tile it keeps
//! from an earlier frame) moves nothing; what it runs is charged from counters where they
//! exist and from the estimate stated below where not.
//! Every byte count is `count × bytes per texel`, with saturating arithmetic (absurd counts
//! give `u64::MAX`, not a panic).
//!
//! # Bytes per texel
//!
//! [`format_bytes`] of the format, split by aspect for depth/stencil formats:
//! `D32_SFLOAT_S8_UINT` is 4 depth bytes + 1 stencil byte (40 bits per pixel),
//! `D24_UNORM_S8_UINT` 3 + 1 (32 bits). The depth (or colour) load/store ops apply to the
//! depth (or colour) bytes, the stencil ops to the stencil byte.
//!
//! # Immediate model ([`Model::Immediate`]: desktop GPUs, lavapipe)
//!
//! Every access goes to memory. Per attachment and per render pass that uses it, with
//! `pixels` = the attachment's size (`width × height`, halved per level for bloom images):
//!
//! * **clear**: load op `CLEAR` writes every pixel once: `pixels × bytes`.
//! * **load**: load op `LOAD` reads every pixel once: `pixels × bytes` (the lighting pass
//!   loading the G-buffer and depth after SSAO split the frame).
//! * **store**: store op `STORE` writes every pixel once: `pixels × bytes` (a convention: it
//!   stands for the final contents reaching memory, counted even where the fragment writes
//!   below already put them there). `DONT_CARE` (and `NONE`) cost nothing.
//! * Per subpass, by its kind ([`SubpassKind`](crate::render::plan::SubpassKind), matched
//!   exhaustively, so a new kind must say what it moves):
//!   * `geometry`: each colour attachment (the G-buffer) is **written** once per fragment
//!     that passed the depth test: `geometry_fragments × bytes`. The depth test is charged
//!     one depth **read** and one depth **write** per such fragment
//!     (`geometry_fragments × depth bytes × 2`). This is an estimate: fragments that fail the
//!     depth test also read depth and are not counted, and early-Z/compression hardware
//!     moves less.
//!   * `lighting`: each input attachment is **read** once per lighting fragment,
//!     `(ambient_fragments + light_fragments) × bytes` (the depth input reads only the depth
//!     aspect). The accumulation colour attachment is **written** by the ambient/sun pass
//!     (`ambient_fragments × bytes`) and **blended** by every light fragment, a read plus a
//!     write: `light_fragments × bytes × 2`. Stencil marking charges the depth/stencil
//!     attachment, per `mark_fragments`, one depth **read** (the depth test; depth writes are
//!     off) and one stencil **read** plus one stencil **write** (the increment/decrement).
//!     Not modelled: the stencil test of the shading draw (it touches the bytes the mark
//!     just wrote, and `light_fragments` also counts full-screen lights without one).
//!   * `lighting` with `--light-volumes clustered` (one full-screen draw: `light_fragments`
//!     = the geometry pixels) also reads buffers, charged apart from the attachments (not in `total_bytes`) as
//!     `light_list_bytes`: per `ambient_fragments` the cluster's (first, count) pair
//!     (8 bytes), and per `light_list_entries` (measured by the shader) the 4-byte index and
//!     the 144-byte light it names. Caches absorb much of this on a GPU (neighbouring pixels
//!     share lists), so it is an upper bound. The translucent surfaces' forward+ lists are
//!     charged alike, per `forward_fragments` and per `forward_list_entries` (counted by
//!     their shader).
//!   * `ForwardReference` (the forward reference's shading) and `Translucent` (the deferred
//!     FORWARD subpass with light bulbs and translucent surfaces): each colour attachment (the accumulation) is
//!     **written** once per `forward_fragments`; the depth test as in `geometry`, with
//!     `forward_fragments` in place of `geometry_fragments` (the deferred subpass has depth
//!     writes off: a read only). Translucent blending's read is not counted.
//!   * `shadow` (the depth-only shadow pass): only the tiles rendered this frame move bytes,
//!     `shadow_texels` of them: each is **cleared** and **stored** (`shadow_texels × 4`);
//!     tiles kept from an earlier frame (the light and its casters did not move) cost
//!     nothing, so a frame that keeps every map charges the atlas no clear, load, store or
//!     depth test. The depth test is charged one **read** and one **write** per caster
//!     sample that passed it (`shadow_fragments`, an occlusion query; as in `geometry`,
//!     failing samples are not counted).
//!     The shadow atlas is then **sampled** once per fragment of each subpass that samples
//!     it (`ambient_fragments` in `lighting`, `forward_fragments` in the forward subpasses),
//!     a lower bound: the PCF taps are not counted.
//!   * `resolve`: each input attachment (the accumulation) is **read** once per
//!     `resolve_fragments`, each colour attachment (the output) **written** once per
//!     `resolve_fragments`.
//!   * a full-screen post subpass (SSAO, its blur, bloom, the tonemap with bloom, FXAA):
//!     its colour attachment is **written** once per pixel of it, and each image it samples
//!     is **sampled** once per texel of that image (`sample_bytes`: a lower bound that
//!     assumes the texture cache absorbs the overlapping taps of neighbouring pixels).
//!
//! # Tiled model ([`Model::Tiled`]: tile-based GPUs with subpass merging)
//!
//! Each render pass runs tile by tile in on-chip memory when the colour state of a pixel
//! fits the tile budget: the colour bits per pixel of the pass's colour and input
//! attachments (the merged pass: G-buffer + accumulation) `<= tile_bits` (default
//! [`DEFAULT_TILE_BITS`] = 128; depth/stencil has its own on-chip storage, and the LDR
//! result is written once as the pass ends, so neither counts).
//! Then only the `LOAD`s and `STORE`s of **non-transient** attachments leave the chip, and
//! sampled reads (textures are in memory); clears happen on chip, fragment reads, writes and
//! blends cost nothing, and transient attachments cost nothing at all. A pass over the budget
//! spills and is counted as in the immediate model ([`Traffic::fits_tile`] is `false` when
//! any pass spills).
//!
//! # MSAA
//!
//! A multisampled attachment (`--msaa N`: G-buffer, depth/stencil, accumulation) has N
//! texels per pixel: its loads, stores, clears and allocation are N times a pixel's, the
//! occlusion-query counts of the geometry, mark and light draws are in samples already, and
//! the ambient pass writes all N samples of each geometry pixel and the resolve reads all N.
//! The lighting draws' input reads are charged once per fragment (sample 0, a lower bound:
//! complex pixels read every sample). In the tiled model the pass's per-pixel footprint is its colour bits × samples:
//! while that fits the tile budget the multisampled attachments stay on chip (transient)
//! and only the resolved, single-sampled output leaves it; beyond it the pass spills.
//!
//! # Allocation
//!
//! `allocation_bytes = texels × bytes per texel` (the attachment's own size), or 0 for a transient attachment when the
//! device has lazily-allocated memory (its tiles never get backing memory). Driver padding,
//! alignment and compression metadata are not counted.

use crate::render::gbuffer::format_bytes;
use crate::render::plan::{Plan, Slot};
use crate::render::FrameStats;
use crate::settings::RendererKind;
use ash::vk;
use serde::{Deserialize, Serialize};

/// The default tile budget of [`Model::Tiled`], in colour bits per pixel.
pub const DEFAULT_TILE_BITS: u32 = 128;

/// Fragment counts of one frame, measured by the renderer with queries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameCounts {
    /// width × height (informative: [`estimate`] takes the resolution from its arguments).
    pub pixels: u64,
    /// Fragments that passed the depth test in the geometry subpass (occlusion query).
    pub geometry_fragments: u64,
    /// Pixels covered by geometry (final depth != clear value). Informative.
    pub geometry_pixels: u64,
    /// Fragments of the full-screen ambient/sun pass (the geometry pixels).
    pub ambient_fragments: u64,
    /// Point/spot/extra-directional light fragments shaded, summed over lights.
    pub light_fragments: u64,
    /// Stencil-mark fragments rasterized (each tests depth and updates stencil).
    pub mark_fragments: u64,
    /// Tonemap fragments (= pixels).
    pub resolve_fragments: u64,
    /// Fragments that passed the depth test in the `forward` subpass: the forward renderer's
    /// shading, or the deferred light bulbs and translucent surfaces.
    pub forward_fragments: u64,
    /// Light indices the clustered lighting pass read from the cluster lists (counted by its
    /// shader); 0 for the other methods.
    #[serde(default)]
    pub light_list_entries: u64,
    /// Light indices the translucent surfaces read from their fragments' cluster lists
    /// (forward+, counted by their shader).
    #[serde(default)]
    pub forward_list_entries: u64,
    /// Shadow atlas texels of the tiles the frame rendered (cleared, written, stored); kept
    /// tiles are not among them.
    #[serde(default)]
    pub shadow_texels: u64,
    /// Caster samples that passed the shadow pass's depth test (occlusion query).
    #[serde(default)]
    pub shadow_fragments: u64,
    /// MSAA complex pixels (their samples see different surfaces): those `--msaa-shading
    /// list` shades per sample in the compose subpass.
    #[serde(default)]
    pub complex_pixels: u64,
    /// The scene's size where it renders at a render scale below 1 (the passes before TAA or
    /// the upscale move that many pixels; the images keep the output's size); `None`: the
    /// output's.
    #[serde(default)]
    pub scene_size: Option<[u32; 2]>,
}

impl FrameCounts {
    /// The fragment counts of a frame measured with queries (`Settings::counters`).
    pub fn measured(s: &FrameStats, width: u32, height: u32, renderer: RendererKind) -> FrameCounts {
        let scene_size = (s.scene_size != [width, height] && s.scene_size[0] > 0).then_some(s.scene_size);
        let pixels = scene_size.map_or(width as u64 * height as u64, |[w, h]| u64::from(w) * u64::from(h));
        let forward = renderer == RendererKind::Forward;
        FrameCounts {
            pixels,
            geometry_fragments: if forward { 0 } else { s.geometry_samples },
            geometry_pixels: s.geometry_pixels,
            ambient_fragments: s.geometry_pixels,
            light_fragments: s.shaded_fragments + s.extra_directional as u64 * s.geometry_pixels,
            // Occlusion queries count the mark fragments that pass the depth test; the ones
            // that fail (and update the stencil) are not counted, so this is a lower bound.
            mark_fragments: s.mark_samples_passed,
            resolve_fragments: pixels,
            forward_fragments: if forward { s.geometry_samples } else { s.forward_samples },
            light_list_entries: s.light_list_entries,
            forward_list_entries: s.forward_list_entries,
            shadow_texels: s.shadow_texels_rendered,
            shadow_fragments: s.shadow_samples,
            complex_pixels: s.complex_pixels,
            scene_size,
        }
    }

    /// No fragments at all.
    pub const ZERO: FrameCounts = FrameCounts {
        pixels: 0,
        geometry_fragments: 0,
        geometry_pixels: 0,
        ambient_fragments: 0,
        light_fragments: 0,
        mark_fragments: 0,
        resolve_fragments: 0,
        forward_fragments: 0,
        light_list_entries: 0,
        forward_list_entries: 0,
        shadow_texels: 0,
        shadow_fragments: 0,
        complex_pixels: 0,
        scene_size: None,
    };
}

/// Which GPU memory model [`estimate`] applies (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Every access goes to memory (desktop GPUs, lavapipe).
    Immediate,
    /// Tile-based with subpass merging: on-chip while the colour state fits `tile_bits` per pixel.
    Tiled { tile_bits: u32 },
}

impl Model {
    /// [`Model::Tiled`] with the default budget of 128 bits per pixel.
    pub const TILED: Model = Model::Tiled { tile_bits: DEFAULT_TILE_BITS };

    /// `"immediate"` or `"tiled"`.
    pub fn name(self) -> &'static str {
        match self {
            Model::Immediate => "immediate",
            Model::Tiled { .. } => "tiled",
        }
    }
}

/// Bytes one attachment moves per frame, by cause. `total_bytes` is their sum.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AttachmentTraffic {
    /// The plan's attachment name (`output`, `accum`, `depth`, `gbuffer.<target>`).
    pub name: String,
    /// The Vulkan format, e.g. `R8G8B8A8_SRGB`.
    pub format: String,
    /// Bits per pixel of the format (40 for `D32_SFLOAT_S8_UINT`).
    pub bits_per_pixel: u32,
    /// Memory the image needs: `pixels × bytes per texel`, 0 if transient and lazily allocated.
    pub allocation_bytes: u64,
    /// The image never leaves the render pass (`TRANSIENT_ATTACHMENT`).
    pub transient: bool,
    /// Load op `CLEAR`: one write per pixel.
    pub clear_bytes: u64,
    /// Load op `LOAD`: one read per pixel.
    pub load_bytes: u64,
    /// Store op `STORE`: one write per pixel.
    pub store_bytes: u64,
    /// Fragment writes (colour output, depth writes, stencil updates).
    pub write_bytes: u64,
    /// Fragment reads (input attachments, depth tests, stencil reads).
    pub read_bytes: u64,
    /// Additive blending: one read plus one write per blended fragment.
    pub blend_bytes: u64,
    /// Reads by post passes that sample the image (once per texel per sampling pass).
    #[serde(default)]
    pub sample_bytes: u64,
    /// Sum of the seven causes above.
    pub total_bytes: u64,
}

/// Bytes moved per frame by one plan at one resolution under one [`Model`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Traffic {
    /// `"immediate"` or `"tiled"`.
    pub model: String,
    /// The tile budget of the tiled model; `None` for the immediate model.
    pub tile_bits: Option<u32>,
    /// One entry per plan attachment, in plan order.
    pub per_attachment: Vec<AttachmentTraffic>,
    /// Sum of the attachments' `total_bytes` (the preset-dependent part; `light_list_bytes`
    /// is apart).
    pub total_bytes: u64,
    /// Reads of the cluster light lists and of the lights they name by the clustered
    /// lighting pass (buffers in memory in both models; see the module documentation).
    #[serde(default)]
    pub light_list_bytes: u64,
    /// Colour bits per pixel of the G-buffer targets (0 for the forward plan).
    pub gbuffer_bits_per_pixel: u32,
    /// Sum of the G-buffer targets' `total_bytes` (a part of `total_bytes`): what the preset
    /// moves, whatever else the frame does.
    #[serde(default)]
    pub gbuffer_bytes: u64,
    /// Tiled model: G-buffer + accumulation bits fit the tile budget, so the pass stays on
    /// chip. Always `false` for the immediate model.
    pub fits_tile: bool,
    /// `total_bytes` × 60 frames / 2^20: the bandwidth in MiB/s at 60 frames per second.
    pub mib_per_s_at_60: f64,
}

impl Traffic {
    /// The entry of the attachment called `name`.
    pub fn attachment(&self, name: &str) -> Option<&AttachmentTraffic> {
        self.per_attachment.iter().find(|a| a.name == name)
    }
}

/// Bytes per texel of the (depth or colour, stencil) aspects of a format.
fn aspect_bytes(format: vk::Format) -> (u64, u64) {
    match format {
        vk::Format::D32_SFLOAT_S8_UINT => (4, 1),
        vk::Format::D24_UNORM_S8_UINT => (3, 1),
        vk::Format::S8_UINT => (0, 1),
        f => (u64::from(format_bytes(f)), 0),
    }
}

/// Bits per pixel of a format.
fn bits(format: vk::Format) -> u32 {
    format_bytes(format).saturating_mul(8)
}

fn times(count: u64, bytes: u64) -> u64 {
    count.saturating_mul(bytes)
}

/// Bytes a load op moves for `pixels` pixels of `bytes` each: (clear, load).
fn load_op(op: vk::AttachmentLoadOp, pixels: u64, bytes: u64) -> (u64, u64) {
    match op {
        vk::AttachmentLoadOp::CLEAR => (times(pixels, bytes), 0),
        vk::AttachmentLoadOp::LOAD => (0, times(pixels, bytes)),
        _ => (0, 0),
    }
}

fn store_op(op: vk::AttachmentStoreOp, pixels: u64, bytes: u64) -> u64 {
    if op == vk::AttachmentStoreOp::STORE {
        times(pixels, bytes)
    } else {
        0
    }
}

/// Texels of attachment `i` in a frame of `width × height`: its pixels times its samples
/// (MSAA), what its loads, stores and clears move.
fn attachment_pixels(plan: &Plan, i: u32, width: u32, height: u32) -> u64 {
    if width == 0 || height == 0 {
        return 0;
    }
    plan.attachments.get(i as usize).map_or(0, |a| {
        let e = a.extent(vk::Extent2D { width, height });
        u64::from(e.width) * u64::from(e.height) * u64::from(a.samples.max(1))
    })
}

/// One zeroed row per plan attachment, with its allocation.
fn empty_rows(plan: &Plan, width: u32, height: u32, lazy_memory: bool) -> Vec<AttachmentTraffic> {
    plan.attachments
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let transient = a.transient();
            let pixels = attachment_pixels(plan, i as u32, width, height);
            AttachmentTraffic {
                name: a.name.clone(),
                format: format!("{:?}", a.format),
                bits_per_pixel: bits(a.format),
                allocation_bytes: if transient && lazy_memory {
                    0
                } else {
                    times(pixels, u64::from(format_bytes(a.format)))
                },
                transient,
                ..Default::default()
            }
        })
        .collect()
}

/// What a frame's traffic is estimated from: its plan, size and measured counts.
#[derive(Clone, Copy)]
struct Frame<'a> {
    plan: &'a Plan,
    width: u32,
    height: u32,
    counts: &'a FrameCounts,
}

/// The immediate-model traffic of render pass `pass` of `f.plan`, added to `rows`.
fn pass_traffic(f: Frame, pass: usize, rows: &mut [AttachmentTraffic]) {
    attachment_ops(f, pass, rows);
    // Per-fragment traffic, subpass by subpass. Indices outside the plan are ignored.
    for index in f.plan.passes[pass].subpasses() {
        subpass_traffic(f, index, rows);
    }
}

/// The clears, loads and stores of pass `pass`'s attachments.
fn attachment_ops(f: Frame, pass: usize, rows: &mut [AttachmentTraffic]) {
    let Frame { plan, width, height, counts } = f;
    let p = &plan.passes[pass];
    for pa in &p.attachments {
        let i = pa.attachment;
        let (Some(a), Some(row)) = (plan.attachments.get(i as usize), rows.get_mut(i as usize)) else { continue };
        let pixels = attachment_pixels(plan, i, width, height);
        let (main, stencil) = aspect_bytes(a.format);
        if a.slot == Slot::ShadowAtlas {
            // Per tile rendered this frame: cleared, then stored; kept tiles move nothing
            // (the pass's whole-atlas LOAD/STORE keeps them where they are).
            let texels = times(counts.shadow_texels, main);
            row.clear_bytes = row.clear_bytes.saturating_add(texels);
            row.store_bytes = row.store_bytes.saturating_add(texels);
            continue;
        }
        let (clear_main, load_main) = load_op(pa.load, pixels, main);
        let (clear_stencil, load_stencil) = load_op(pa.stencil_load, pixels, stencil);
        row.clear_bytes = row.clear_bytes.saturating_add(clear_main).saturating_add(clear_stencil);
        row.load_bytes = row.load_bytes.saturating_add(load_main).saturating_add(load_stencil);
        row.store_bytes = row.store_bytes.saturating_add(store_op(pa.store, pixels, main)).saturating_add(store_op(
            pa.stencil_store,
            pixels,
            stencil,
        ));
    }
}

/// The per-fragment traffic of subpass `index`: colour writes and blends, depth tests,
/// input and texture reads.
fn subpass_traffic(f: Frame, index: usize, rows: &mut [AttachmentTraffic]) {
    let Frame { plan, counts, .. } = f;
    let lighting_fragments = counts.ambient_fragments.saturating_add(counts.light_fragments);
    let bytes_of = |i: u32| plan.attachments.get(i as usize).map(|a| aspect_bytes(a.format));
    let subpass = &plan.subpasses[index];
    use crate::render::plan::SubpassKind as K;
    // (fragments writing each colour attachment, fragments testing depth, fragments reading inputs)
    let (color_writes, depth_tests, input_reads) = match subpass.kind {
        // The caster samples that passed the depth test (counted).
        K::Shadow => (0, counts.shadow_fragments, 0),
        K::Geometry => (counts.geometry_fragments, counts.geometry_fragments, 0),
        K::Translucent | K::ForwardReference => (counts.forward_fragments, counts.forward_fragments, 0),
        // The ambient pass writes every sample of its pixels (the occlusion-query counts
        // of the other subpasses are in samples already).
        K::Lighting => {
            (times(counts.ambient_fragments, u64::from(plan.raster_samples(index).max(1))), 0, lighting_fragments)
        }
        K::Resolve => (counts.resolve_fragments, 0, counts.resolve_fragments),
        K::Compose => return compose_traffic(f, index, rows),
        K::Post(_) => (0, 0, 0),
    };
    if subpass.post().is_some() {
        return post_traffic(f, index, rows);
    }
    let lighting = subpass.kind == K::Lighting;
    // The AO texture (SSAO on) and the shadow atlas, read by the ambient pass; the shadow
    // atlas, read per forward fragment.
    let sampling_fragments = match subpass.kind {
        K::Lighting => counts.ambient_fragments,
        K::Translucent | K::ForwardReference => counts.forward_fragments,
        _ => 0,
    };
    for &i in &subpass.samples {
        let (Some((bytes, _)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { continue };
        row.sample_bytes = row.sample_bytes.saturating_add(times(sampling_fragments, bytes));
    }
    for &(i, _) in &subpass.colors {
        let (Some((bytes, _)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { continue };
        row.write_bytes = row.write_bytes.saturating_add(times(color_writes, bytes));
        if lighting {
            row.blend_bytes = row.blend_bytes.saturating_add(times(counts.light_fragments, bytes).saturating_mul(2));
        }
    }
    input_traffic(f, index, input_reads, rows);
    resolve_traffic(f, index, rows);
    if let Some((i, _)) = subpass.depth {
        let (Some((depth, stencil)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { return };
        // Depth test: read + write per fragment that passed it.
        let tested = times(depth_tests, depth);
        row.read_bytes = row.read_bytes.saturating_add(tested);
        if subpass.depth.is_some_and(|(_, l)| l == vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL) {
            row.write_bytes = row.write_bytes.saturating_add(tested);
        }
        if lighting {
            // Stencil marking: depth read, stencil read + write.
            let marked = times(counts.mark_fragments, stencil);
            row.read_bytes = row.read_bytes.saturating_add(times(counts.mark_fragments, depth)).saturating_add(marked);
            row.write_bytes = row.write_bytes.saturating_add(marked);
        }
    }
}

/// A post subpass: each colour attachment written and each sampled image read once per
/// pixel of its own size.
fn post_traffic(f: Frame, index: usize, rows: &mut [AttachmentTraffic]) {
    let Frame { plan, width, height, .. } = f;
    let bytes_of = |i: u32| plan.attachments.get(i as usize).map(|a| aspect_bytes(a.format));
    let subpass = &plan.subpasses[index];
    for &(i, _) in &subpass.colors {
        let (Some((bytes, _)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { continue };
        row.write_bytes = row.write_bytes.saturating_add(times(attachment_pixels(plan, i, width, height), bytes));
    }
    for &i in &subpass.samples {
        let (Some((bytes, _)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { continue };
        row.sample_bytes = row.sample_bytes.saturating_add(times(attachment_pixels(plan, i, width, height), bytes));
    }
}

/// The input attachments of subpass `index`, each read by `input_reads` fragments (the
/// resolve: every sample; the classification of `--msaa-shading list`: once per pixel more).
fn input_traffic(f: Frame, index: usize, input_reads: u64, rows: &mut [AttachmentTraffic]) {
    let Frame { plan, width, height, .. } = f;
    let bytes_of = |i: u32| plan.attachments.get(i as usize).map(|a| aspect_bytes(a.format));
    let subpass = &plan.subpasses[index];
    use crate::render::plan::SubpassKind as K;
    let lighting = subpass.kind == K::Lighting;
    // With the list, the lighting subpass's classification reads, once per pixel of the
    // frame: the resolved normal target and the mean depth (inputs the lights read too),
    // then sample 0's normal and depth (its own inputs, after the first targets + 1).
    let list = lighting && plan.settings.msaa_list;
    let pixels = u64::from(width) * u64::from(height);
    let first = plan.settings.gbuffer_targets.len() + 1;
    let normal = plan.settings.gbuffer.normal_targets()[0];
    for (k, &(i, _, aspect)) in subpass.inputs.iter().enumerate() {
        let (Some((main, stencil)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { continue };
        let bytes = if aspect == vk::ImageAspectFlags::STENCIL {
            stencil
        } else if aspect == vk::ImageAspectFlags::DEPTH {
            main
        } else {
            // COLOR, or DEPTH|STENCIL read together.
            main.saturating_add(stencil)
        };
        // The resolve reads every sample of a multisampled accumulation.
        let samples = if subpass.kind == K::Resolve {
            plan.attachments.get(i as usize).map_or(1, |a| u64::from(a.samples.max(1)))
        } else {
            1
        };
        let reads = match k {
            _ if !list => times(input_reads, bytes).saturating_mul(samples),
            k if k >= first => times(pixels, bytes),
            k if k == normal || k == first - 1 => times(input_reads.saturating_add(pixels), bytes),
            _ => times(input_reads, bytes),
        };
        row.read_bytes = row.read_bytes.saturating_add(reads);
    }
}

/// The colour and depth resolves at the end of subpass `index`.
fn resolve_traffic(f: Frame, index: usize, rows: &mut [AttachmentTraffic]) {
    let Frame { plan, width, height, .. } = f;
    let bytes_of = |i: u32| plan.attachments.get(i as usize).map(|a| aspect_bytes(a.format));
    let subpass = &plan.subpasses[index];
    let pixels = u64::from(width) * u64::from(height);
    for (&(from, _), &to) in subpass.colors.iter().zip(&subpass.resolves) {
        // A colour resolve: every sample read, the mean written once per pixel.
        let n = plan.attachments.get(from as usize).map_or(1, |a| u64::from(a.samples.max(1)));
        for (i, write) in [(from, false), (to, true)] {
            let (Some((bytes, _)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { continue };
            if write {
                row.write_bytes = row.write_bytes.saturating_add(times(pixels, bytes));
            } else {
                row.read_bytes = row.read_bytes.saturating_add(times(pixels, bytes).saturating_mul(n));
            }
        }
    }
    if let (Some((from, _)), Some(to)) = (subpass.depth, subpass.depth_resolve) {
        // The depth resolve (`--msaa-shading list`): sample 0 of depth and stencil, read and
        // written once per pixel.
        for (i, write) in [(from, false), (to, true)] {
            let (Some((depth, stencil)), Some(row)) = (bytes_of(i), rows.get_mut(i as usize)) else { continue };
            let moved = times(pixels, depth.saturating_add(stencil));
            if write {
                row.write_bytes = row.write_bytes.saturating_add(moved);
            } else {
                row.read_bytes = row.read_bytes.saturating_add(moved);
            }
        }
    }
}

/// The compose subpass (`--msaa-shading list`): every sample of the accumulation written
/// from its pixel's single-sampled value (read once per pixel), then every sample of each
/// complex pixel shaded again: its G-buffer, depth and sampled images read and its
/// accumulation sample written once more.
fn compose_traffic(f: Frame, index: usize, rows: &mut [AttachmentTraffic]) {
    let Frame { plan, width, height, counts } = f;
    let subpass = &plan.subpasses[index];
    let pixels = u64::from(width) * u64::from(height);
    let samples = u64::from(plan.raster_samples(index).max(1));
    let complex = counts.complex_pixels.saturating_mul(samples);
    let mut add = |i: u32, read: u64, write: u64, sampled: u64| {
        let (Some(a), Some(row)) = (plan.attachments.get(i as usize), rows.get_mut(i as usize)) else { return };
        let (main, stencil) = aspect_bytes(a.format);
        let bytes = if a.slot == Slot::Depth { main } else { main.saturating_add(stencil) };
        row.read_bytes = row.read_bytes.saturating_add(times(read, bytes));
        row.write_bytes = row.write_bytes.saturating_add(times(write, bytes));
        row.sample_bytes = row.sample_bytes.saturating_add(times(sampled, bytes));
    };
    for &(i, _) in &subpass.colors {
        add(i, 0, pixels.saturating_mul(samples).saturating_add(complex), 0);
    }
    for &(i, _, _) in &subpass.inputs {
        let single = plan.attachments.get(i as usize).is_some_and(|a| a.samples <= 1);
        add(i, if single { pixels } else { complex }, 0, 0);
    }
    if let Some((i, _)) = subpass.depth {
        add(i, complex, 0, 0);
    }
    for &i in &subpass.samples {
        add(i, 0, 0, complex);
    }
}

/// Bytes per light the clustered loop reads: the `GpuLight` struct (`render::frame`).
const LIGHT_BYTES: u64 = 144;

/// The clustered pass's buffer reads: per lighting fragment its cluster's (first, count)
/// pair, 8 bytes; per list entry read, the 4-byte index and the light it names.
fn light_list_bytes(counts: &FrameCounts) -> u64 {
    let lists = |fragments: u64, entries: u64| {
        if entries == 0 {
            0
        } else {
            times(fragments, 8).saturating_add(times(entries, 4 + LIGHT_BYTES))
        }
    };
    // The clustered lighting pass, and the translucent surfaces' forward+ lists.
    lists(counts.ambient_fragments, counts.light_list_entries)
        .saturating_add(lists(counts.forward_fragments, counts.forward_list_entries))
}

/// Tiled model while the pass fits the tile: only LOAD/STORE of non-transient attachments
/// and sampled reads.
fn on_chip(row: AttachmentTraffic) -> AttachmentTraffic {
    let (load_bytes, store_bytes) = if row.transient { (0, 0) } else { (row.load_bytes, row.store_bytes) };
    AttachmentTraffic { clear_bytes: 0, load_bytes, store_bytes, write_bytes: 0, read_bytes: 0, blend_bytes: 0, ..row }
}

fn add_rows(into: &mut [AttachmentTraffic], from: Vec<AttachmentTraffic>) {
    for (a, b) in into.iter_mut().zip(from) {
        a.clear_bytes = a.clear_bytes.saturating_add(b.clear_bytes);
        a.load_bytes = a.load_bytes.saturating_add(b.load_bytes);
        a.store_bytes = a.store_bytes.saturating_add(b.store_bytes);
        a.write_bytes = a.write_bytes.saturating_add(b.write_bytes);
        a.read_bytes = a.read_bytes.saturating_add(b.read_bytes);
        a.blend_bytes = a.blend_bytes.saturating_add(b.blend_bytes);
        a.sample_bytes = a.sample_bytes.saturating_add(b.sample_bytes);
    }
}

/// Estimates the bytes `plan` moves per frame at `width × height` with the measured
/// `counts`, under `model`; `lazy_memory` says whether the device has lazily-allocated
/// memory for transient attachments. The rules are in the module documentation.
pub fn estimate(
    plan: &Plan,
    width: u32,
    height: u32,
    counts: &FrameCounts,
    model: Model,
    lazy_memory: bool,
) -> Traffic {
    let gbuffer_bits_per_pixel = plan
        .attachments
        .iter()
        .filter(|a| matches!(a.slot, Slot::GBuffer(_)))
        .fold(0u32, |s, a| s.saturating_add(bits(a.format)));
    let mut rows = empty_rows(plan, width, height, lazy_memory);
    let mut fits_tile = matches!(model, Model::Tiled { .. });
    for (pi, pass) in plan.passes.iter().enumerate() {
        let mut pass_rows = empty_rows(plan, width, height, lazy_memory);
        // The scene's passes move the scaled part of their images; the output-size ones
        // (TAA, the upscale) the output's.
        let (w, h) = match counts.scene_size {
            Some([w, h]) if !pass.output_size => (w, h),
            _ => (width, height),
        };
        pass_traffic(Frame { plan, width: w, height: h, counts }, pi, &mut pass_rows);
        if let Model::Tiled { tile_bits } = model {
            let colour_bits = pass
                .attachments
                .iter()
                .filter_map(|pa| plan.attachments.get(pa.attachment as usize))
                .filter(|a| !a.usage.contains(vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT))
                .filter(|a| !matches!(a.slot, Slot::Output | Slot::Ldr))
                .fold(0u32, |s, a| s.saturating_add(bits(a.format).saturating_mul(a.samples.max(1))));
            if colour_bits <= tile_bits {
                pass_rows = pass_rows.into_iter().map(on_chip).collect();
            } else {
                fits_tile = false;
            }
        }
        add_rows(&mut rows, pass_rows);
    }
    let per_attachment: Vec<AttachmentTraffic> = rows
        .into_iter()
        .map(|mut r| {
            r.total_bytes = [
                r.clear_bytes,
                r.load_bytes,
                r.store_bytes,
                r.write_bytes,
                r.read_bytes,
                r.blend_bytes,
                r.sample_bytes,
            ]
            .iter()
            .fold(0u64, |s, &b| s.saturating_add(b));
            r
        })
        .collect();
    let light_list_bytes = light_list_bytes(counts);
    let total_bytes = per_attachment.iter().fold(0u64, |s, a| s.saturating_add(a.total_bytes));
    let gbuffer_bytes = per_attachment
        .iter()
        .zip(&plan.attachments)
        .filter(|(_, a)| matches!(a.slot, Slot::GBuffer(_)))
        .fold(0u64, |s, (r, _)| s.saturating_add(r.total_bytes));
    Traffic {
        model: model.name().to_string(),
        tile_bits: match model {
            Model::Tiled { tile_bits } => Some(tile_bits),
            Model::Immediate => None,
        },
        per_attachment,
        total_bytes,
        light_list_bytes,
        gbuffer_bits_per_pixel,
        gbuffer_bytes,
        fits_tile,
        mib_per_s_at_60: total_bytes as f64 * 60.0 / (1024.0 * 1024.0),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::render::{PlanSettings, Preset, RendererKind};

    /// The plan the renderer builds for an offscreen frame (see `Renderer::new`).
    pub(crate) fn plan(renderer: RendererKind, gbuffer: Preset) -> Plan {
        plan_msaa(renderer, gbuffer, 1)
    }

    /// The same with `samples` per pixel.
    pub(crate) fn plan_msaa(renderer: RendererKind, gbuffer: Preset, samples: u32) -> Plan {
        plan_with(renderer, gbuffer, samples, None)
    }

    /// The same with a shadow atlas of `atlas` texels.
    fn plan_with(renderer: RendererKind, gbuffer: Preset, samples: u32, atlas: Option<vk::Extent2D>) -> Plan {
        Plan::new(&PlanSettings {
            renderer,
            gbuffer,
            gbuffer_targets: gbuffer.targets().to_vec(),
            forward_subpass: false,
            fxaa: false,
            taa: false,
            upscale: false,
            ssao: false,
            bloom_levels: 0,
            output_format: vk::Format::R8G8B8A8_SRGB,
            output_final_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            depth_format: vk::Format::D32_SFLOAT_S8_UINT,
            accum_format: vk::Format::R16G16B16A16_SFLOAT,
            capture: false,
            shadow_atlas: atlas,
            samples,
            msaa_list: false,
        })
    }

    /// The compact plan with a 4096x2048 shadow atlas and its immediate traffic for `counts`
    /// at 640x360: (the atlas row, the whole frame).
    fn shadowed(counts: &FrameCounts) -> (AttachmentTraffic, Traffic) {
        let atlas = vk::Extent2D { width: 4096, height: 2048 };
        let p = plan_with(RendererKind::Deferred, Preset::Compact, 1, Some(atlas));
        let t = estimate(&p, 640, 360, counts, Model::Immediate, false);
        (t.attachment("shadow.atlas").expect("an atlas row").clone(), t)
    }

    #[test]
    fn a_rendered_shadow_tile_is_charged_its_rectangle_and_counted_casters() {
        // One spot map of 512x512 texels rendered this frame, 100,000 caster samples passing
        // the depth test; 50,000 geometry pixels sample the atlas. D32: 4 bytes a texel.
        let counts = FrameCounts {
            shadow_texels: 512 * 512,
            shadow_fragments: 100_000,
            ambient_fragments: 50_000,
            ..FrameCounts::ZERO
        };
        let (a, _) = shadowed(&counts);
        assert_eq!(a.clear_bytes, 512 * 512 * 4, "the tile cleared");
        assert_eq!(a.store_bytes, 512 * 512 * 4, "the tile stored");
        assert_eq!(a.load_bytes, 0, "kept tiles are not loaded");
        assert_eq!(a.read_bytes, 100_000 * 4, "a depth read per caster sample");
        assert_eq!(a.write_bytes, 100_000 * 4, "a depth write per caster sample");
        assert_eq!(a.sample_bytes, 50_000 * 4, "one sample per geometry pixel");
        assert_eq!(a.total_bytes, 2 * 512 * 512 * 4 + 2 * 100_000 * 4 + 50_000 * 4);
    }

    #[test]
    fn a_frame_that_keeps_every_shadow_map_charges_only_the_samples() {
        let counts = FrameCounts { ambient_fragments: 50_000, forward_fragments: 1_000, ..FrameCounts::ZERO };
        let (a, with) = shadowed(&counts);
        assert_eq!((a.clear_bytes, a.load_bytes, a.store_bytes, a.write_bytes, a.read_bytes), (0, 0, 0, 0, 0));
        assert_eq!(a.total_bytes, a.sample_bytes);
        // The forward subpass of this plan is off: the lighting subpass samples it alone.
        assert_eq!(a.sample_bytes, 50_000 * 4);
        // Everything else is the frame without shadows.
        let without =
            estimate(&plan(RendererKind::Deferred, Preset::Compact), 640, 360, &counts, Model::Immediate, false);
        assert_eq!(with.total_bytes, without.total_bytes + a.sample_bytes);
        assert_eq!(with.gbuffer_bytes, without.gbuffer_bytes);
    }

    #[test]
    fn a_pass_that_loads_an_earlier_pass_s_targets_is_charged_the_load() {
        // SSAO splits the frame after the geometry subpass: the lighting pass LOADs every
        // G-buffer target (one texel per pixel each); without the split nothing is loaded.
        let counts = FrameCounts::ZERO;
        let single = plan(RendererKind::Deferred, Preset::Compact);
        let split = Plan::new(&PlanSettings { ssao: true, ..single.settings.clone() });
        for (p, loaded) in [(&single, false), (&split, true)] {
            let t = estimate(p, 640, 360, &counts, Model::Immediate, false);
            for a in p.attachments.iter().filter(|a| matches!(a.slot, Slot::GBuffer(_))) {
                let row = t.attachment(&a.name).expect("a row per target");
                let want = if loaded { 640 * 360 * u64::from(format_bytes(a.format)) } else { 0 };
                assert_eq!(row.load_bytes, want, "{} (split: {loaded})", a.name);
            }
        }
    }

    #[test]
    fn an_empty_frame_moves_nothing() {
        let counts = FrameCounts { geometry_fragments: 10, ambient_fragments: 10, ..FrameCounts::ZERO };
        let p = plan(RendererKind::Deferred, Preset::Compact);
        for (w, h) in [(0, 360), (640, 0)] {
            let t = estimate(&p, w, h, &counts, Model::Immediate, false);
            let moved: u64 = t.per_attachment.iter().map(|a| a.clear_bytes + a.load_bytes + a.store_bytes).sum();
            assert_eq!(moved, 0, "{w}x{h}");
        }
    }

    #[test]
    fn the_gbuffer_total_is_the_sum_of_its_targets() {
        let counts = FrameCounts { geometry_fragments: 300_000, ambient_fragments: 200_000, ..FrameCounts::ZERO };
        for preset in Preset::ALL {
            let p = plan(RendererKind::Deferred, preset);
            let t = estimate(&p, 640, 360, &counts, Model::Immediate, false);
            let rows: u64 =
                t.per_attachment.iter().filter(|a| a.name.starts_with("gbuffer.")).map(|a| a.total_bytes).sum();
            assert_eq!(t.gbuffer_bytes, rows, "{preset:?}");
            assert!(rows > 0 && rows < t.total_bytes, "{preset:?}");
        }
    }

    #[test]
    fn forward_plus_list_reads_are_charged_like_the_clustered_ones() {
        let lists = FrameCounts { forward_fragments: 1_000, forward_list_entries: 3_000, ..FrameCounts::ZERO };
        let t = estimate(&plan(RendererKind::Deferred, Preset::Compact), 64, 64, &lists, Model::Immediate, false);
        // Per fragment its cluster's (first, count) pair, per entry the index and the light.
        assert_eq!(t.light_list_bytes, 1_000 * 8 + 3_000 * (4 + 144));
        let none = FrameCounts { forward_fragments: 1_000, ..FrameCounts::ZERO };
        let t = estimate(&plan(RendererKind::Deferred, Preset::Compact), 64, 64, &none, Model::Immediate, false);
        assert_eq!(t.light_list_bytes, 0, "no list read, no charge");
    }

    /// A 4×2 frame: 6 pixels covered with 10 depth-passing fragments (overdraw), 5 light
    /// fragments, 7 stencil-mark fragments.
    pub(crate) const COUNTS: FrameCounts = FrameCounts {
        pixels: 8,
        geometry_fragments: 10,
        geometry_pixels: 6,
        ambient_fragments: 6,
        light_fragments: 5,
        mark_fragments: 7,
        resolve_fragments: 8,
        forward_fragments: 9,
        light_list_entries: 0,
        ..FrameCounts::ZERO
    };

    /// The clustered pass: 8 bytes of (first, count) per lighting fragment and 4 + 144 bytes
    /// per list entry, in both models, apart from the attachments' total; nothing for the
    /// other methods.
    #[test]
    fn light_list_reads_are_charged_for_clustered_only() {
        let p = plan(RendererKind::Deferred, Preset::Compact);
        let clustered = FrameCounts { light_list_entries: 20, ..COUNTS };
        for model in [Model::Immediate, Model::TILED] {
            let (without, with) =
                (estimate(&p, 4, 2, &COUNTS, model, true), estimate(&p, 4, 2, &clustered, model, true));
            assert_eq!(without.light_list_bytes, 0);
            assert_eq!(with.light_list_bytes, 6 * 8 + 20 * (4 + 144));
            assert_eq!(with.total_bytes, without.total_bytes);
        }
    }

    /// (clear, load, store, write, read, blend, total) of an attachment.
    fn bytes(t: &Traffic, name: &str) -> [u64; 7] {
        let a = t.attachment(name).unwrap_or_else(|| panic!("no attachment {name}"));
        [a.clear_bytes, a.load_bytes, a.store_bytes, a.write_bytes, a.read_bytes, a.blend_bytes, a.total_bytes]
    }

    #[test]
    fn compact_deferred_by_hand() {
        let p = plan(RendererKind::Deferred, Preset::Compact);
        let t = estimate(&p, 4, 2, &COUNTS, Model::Immediate, false);
        assert_eq!(t.model, "immediate");
        assert_eq!(t.gbuffer_bits_per_pixel, 64);
        assert!(!t.fits_tile);
        // output RGBA8 (4 B): resolve writes 8×4, STORE 8×4.
        assert_eq!(bytes(&t, "output"), [0, 0, 32, 32, 0, 0, 64]);
        // accum RGBA16F (8 B): CLEAR 8×8, ambient writes 6×8, light blends 5×8×2, resolve reads 8×8.
        assert_eq!(bytes(&t, "accum"), [64, 0, 0, 48, 64, 80, 256]);
        // depth D32S8 (4+1 B): CLEAR 8×5; geometry test 10×4 read + 10×4 write;
        // lighting input (6+5)×4 read; marks 7×4 depth read + 7×1 stencil read + 7×1 write.
        assert_eq!(bytes(&t, "depth"), [40, 0, 0, 40 + 7, 40 + 44 + 28 + 7, 0, 206]);
        // G-buffer 4 B targets: geometry writes 10×4, lighting reads (6+5)×4.
        assert_eq!(bytes(&t, "gbuffer.base_metallic"), [0, 0, 0, 40, 44, 0, 84]);
        assert_eq!(bytes(&t, "gbuffer.normal_roughness"), [0, 0, 0, 40, 44, 0, 84]);
        assert_eq!(t.total_bytes, 64 + 256 + 206 + 84 + 84);
        assert!((t.mib_per_s_at_60 - 694.0 * 60.0 / 1048576.0).abs() < 1e-12);
        let depth = t.attachment("depth").unwrap();
        assert_eq!(
            (depth.bits_per_pixel, depth.allocation_bytes, depth.format.as_str()),
            (40, 40, "D32_SFLOAT_S8_UINT")
        );

        // 64 G-buffer + 64 accumulation bits fit 128: only the output's STORE leaves the chip.
        let tiled = estimate(&p, 4, 2, &COUNTS, Model::TILED, false);
        assert_eq!((tiled.model.as_str(), tiled.tile_bits, tiled.fits_tile), ("tiled", Some(128), true));
        assert_eq!(bytes(&tiled, "output"), [0, 0, 32, 0, 0, 0, 32]);
        for name in ["accum", "depth", "gbuffer.base_metallic", "gbuffer.normal_roughness"] {
            assert_eq!(bytes(&tiled, name), [0; 7], "{name}");
        }
        assert_eq!(tiled.total_bytes, 32);
    }

    /// With a render scale the scene's passes clear, load and store the scaled part of their
    /// images, the output-size ones (TAA) the output: at 8x4 from a 4x2 scene, the
    /// accumulation's CLEAR is 4x2x8 bytes, the output's STORE 8x4x4 and the history's (RGBA32F,
    /// stored for the next frame) 8x4x16; the images' allocations stay the output's.
    #[test]
    fn a_render_scale_charges_the_scene_passes_the_scaled_part() {
        let base = plan(RendererKind::Deferred, Preset::Compact);
        let p = Plan::new(&PlanSettings { taa: true, ..base.settings.clone() });
        let scaled = FrameCounts { scene_size: Some([4, 2]), ..FrameCounts::ZERO };
        let t = estimate(&p, 8, 4, &scaled, Model::Immediate, false);
        assert_eq!(bytes(&t, "accum")[0], 4 * 2 * 8, "the accumulation's clear");
        assert_eq!(bytes(&t, "output")[2], 8 * 4 * 4, "the output's store");
        assert_eq!(bytes(&t, "taa.history")[2], 8 * 4 * 16, "the history's store");
        assert_eq!(t.attachment("accum").unwrap().allocation_bytes, 8 * 4 * 8);
        let native = estimate(&p, 8, 4, &FrameCounts::ZERO, Model::Immediate, false);
        assert_eq!(bytes(&native, "accum")[0], 8 * 4 * 8);
    }

    #[test]
    fn msaa_by_hand() {
        // The counts of the query-measured subpasses are in samples already; the ambient pass
        // writes all 4 samples of its 6 pixels; the resolve reads all 4 samples of 8 pixels.
        let p = plan_msaa(RendererKind::Deferred, Preset::Compact, 4);
        let t = estimate(&p, 4, 2, &COUNTS, Model::Immediate, false);
        assert_eq!(bytes(&t, "output"), [0, 0, 32, 32, 0, 0, 64]);
        // accum: CLEAR 8×4×8, ambient writes 6×4×8, light blends 5×8×2, resolve reads 8×4×8.
        assert_eq!(bytes(&t, "accum"), [256, 0, 0, 192, 256, 80, 784]);
        // depth: CLEAR 8×4×5; geometry 10×4 read + write; lighting input (6+5)×4 (sample 0);
        // marks as without MSAA.
        assert_eq!(bytes(&t, "depth"), [160, 0, 0, 40 + 7, 40 + 44 + 28 + 7, 0, 326]);
        assert_eq!(bytes(&t, "gbuffer.base_metallic"), [0, 0, 0, 40, 44, 0, 84]);
        let allocations: Vec<u64> = t.per_attachment.iter().map(|a| a.allocation_bytes).collect();
        assert_eq!(allocations, vec![32, 256, 160, 128, 128]);
        // Tiled: (64 + 64) bits × 4 samples = 512 spills a 128-bit tile and fits a 512-bit one,
        // where only the resolved output leaves the chip.
        let spilled = estimate(&p, 4, 2, &COUNTS, Model::TILED, false);
        assert!(!spilled.fits_tile);
        assert_eq!(spilled.total_bytes, t.total_bytes);
        let fits = estimate(&p, 4, 2, &COUNTS, Model::Tiled { tile_bits: 512 }, false);
        assert!(fits.fits_tile);
        assert_eq!(fits.total_bytes, 32);
    }

    #[test]
    fn msaa_list_by_hand() {
        // --msaa-shading list, 4 samples, 4x2 pixels, 2 of them complex.
        let mut s = plan_msaa(RendererKind::Deferred, Preset::Compact, 4).settings;
        s.msaa_list = true;
        let p = Plan::new(&s);
        let counts = FrameCounts { complex_pixels: 2, ..COUNTS };
        let t = estimate(&p, 4, 2, &counts, Model::Immediate, false);
        // accum.pixel (single-sampled): CLEAR 8×8; ambient writes 6×8; light blends 5×8×2; the
        // compose subpass reads it once per pixel, 8×8.
        assert_eq!(bytes(&t, "accum.pixel"), [64, 0, 0, 48, 64, 80, 256]);
        // accum: no clear (the compose subpass writes every sample); writes (8 + 2)×4×8; the
        // resolve reads 8×4×8.
        assert_eq!(bytes(&t, "accum"), [0, 0, 0, 320, 256, 0, 576]);
        // depth: CLEAR 8×4×5; geometry 10×4 read + write; the depth resolve reads sample 0 of
        // depth and stencil, 8×5; compose: input and depth test, 2×4 samples × 4 each.
        assert_eq!(bytes(&t, "depth"), [160, 0, 0, 40, 40 + 40 + 32 + 32, 0, 344]);
        // depth.pixel: the stencil cleared, 8×1; written by the resolve, 8×5; read by the
        // classification, 8×4; the marks as without MSAA: 7×4 + 7 read, 7 written.
        assert_eq!(bytes(&t, "depth.pixel"), [8, 0, 0, 40 + 7, 32 + 35, 0, 122]);
        // Each target: geometry writes 10×4; its resolve reads 8×4×4; compose reads 2×4
        // samples × 4; the normals' sample 0 is read by the classification, 8×4.
        assert_eq!(bytes(&t, "gbuffer.base_metallic"), [0, 0, 0, 40, 128 + 32, 0, 200]);
        assert_eq!(bytes(&t, "gbuffer.normal_roughness"), [0, 0, 0, 40, 128 + 32 + 32, 0, 232]);
        // The resolved targets: written 8×4 by the resolve; read by the lighting fragments,
        // 11×4, the normals and the mean depth by the classification too, 8×4.
        assert_eq!(bytes(&t, "gbuffer.base_metallic.pixel"), [0, 0, 0, 32, 44, 0, 76]);
        assert_eq!(bytes(&t, "gbuffer.normal_roughness.pixel"), [0, 0, 0, 32, 76, 0, 108]);
        // The depths as a colour: CLEAR 8×4×4 (the sky's samples keep 0), geometry writes
        // 10×4, the resolve reads 8×4×4; their mean written 8×4, read (11 + 8)×4.
        assert_eq!(bytes(&t, "depth.samples"), [128, 0, 0, 40, 128, 0, 296]);
        assert_eq!(bytes(&t, "depth.mean"), [0, 0, 0, 32, 76, 0, 108]);
        assert_eq!(bytes(&t, "output"), [0, 0, 32, 32, 0, 0, 64]);
    }

    #[test]
    fn msaa_plan_multisamples_the_scene_attachments_only() {
        use crate::render::plan::SubpassKind;
        let p = plan_msaa(RendererKind::Deferred, Preset::Compact, 4);
        let samples: Vec<(&str, u32)> = p.attachments.iter().map(|a| (a.name.as_str(), a.samples)).collect();
        assert_eq!(
            samples,
            [("output", 1), ("accum", 4), ("depth", 4), ("gbuffer.base_metallic", 4), ("gbuffer.normal_roughness", 4)]
        );
        let raster = |k| p.raster_samples(p.subpass_of(k).unwrap());
        assert_eq!(
            (raster(SubpassKind::Geometry), raster(SubpassKind::Lighting), raster(SubpassKind::Resolve)),
            (4, 4, 1)
        );
        // A capture keeps the single-sampled images only (a multisampled one cannot be copied).
        let mut s = p.settings.clone();
        s.capture = true;
        let captured = Plan::new(&s);
        for a in &captured.attachments {
            let transfer = a.usage.contains(vk::ImageUsageFlags::TRANSFER_SRC);
            assert_eq!(transfer, a.samples == 1, "{}", a.name);
        }
    }

    #[test]
    fn allocation_with_and_without_lazy_memory() {
        let p = plan(RendererKind::Deferred, Preset::Compact);
        let alloc = |lazy| -> Vec<u64> {
            estimate(&p, 4, 2, &COUNTS, Model::Immediate, lazy)
                .per_attachment
                .iter()
                .map(|a| a.allocation_bytes)
                .collect()
        };
        // output, accum, depth, albedo_spec, normal_shininess
        assert_eq!(alloc(false), vec![32, 64, 40, 32, 32]);
        assert_eq!(alloc(true), vec![32, 0, 0, 0, 0]);
    }

    #[test]
    fn report_spills_compact_fits() {
        let report = plan(RendererKind::Deferred, Preset::Report);
        let imm = estimate(&report, 4, 2, &COUNTS, Model::Immediate, false);
        let tiled = estimate(&report, 4, 2, &COUNTS, Model::TILED, false);
        assert_eq!(tiled.gbuffer_bits_per_pixel, 896);
        assert!(!tiled.fits_tile);
        // A spilled pass is counted as immediate.
        assert_eq!(tiled.per_attachment, imm.per_attachment);
        assert_eq!(tiled.total_bytes, imm.total_bytes);
        assert!(imm.attachment("gbuffer.position").is_some());

        let compact = estimate(&plan(RendererKind::Deferred, Preset::Compact), 4, 2, &COUNTS, Model::TILED, false);
        assert!(compact.fits_tile);
        assert!(compact.total_bytes < tiled.total_bytes);

        // wide: 160 + 64 bits spills at 128 and fits a 256-bit tile.
        let wide = plan(RendererKind::Deferred, Preset::Wide);
        assert!(!estimate(&wide, 4, 2, &COUNTS, Model::TILED, false).fits_tile);
        assert!(estimate(&wide, 4, 2, &COUNTS, Model::Tiled { tile_bits: 256 }, false).fits_tile);
    }

    #[test]
    fn forward_plan() {
        let p = plan(RendererKind::Forward, Preset::Compact);
        let t = estimate(&p, 4, 2, &COUNTS, Model::Immediate, false);
        assert_eq!(t.per_attachment.len(), 3);
        assert_eq!(t.gbuffer_bits_per_pixel, 0);
        assert_eq!(bytes(&t, "output"), [0, 0, 32, 32, 0, 0, 64]);
        // CLEAR 8×8, forward writes 9×8, resolve reads 8×8.
        assert_eq!(bytes(&t, "accum"), [64, 0, 0, 72, 64, 0, 200]);
        // CLEAR 8×4 (the forward pass uses no stencil: DONT_CARE), depth test 9×4 read + 9×4 write.
        assert_eq!(bytes(&t, "depth"), [32, 0, 0, 36, 36, 0, 104]);
        assert_eq!(t.total_bytes, 368);
        let tiled = estimate(&p, 4, 2, &COUNTS, Model::TILED, false);
        assert!(tiled.fits_tile);
        assert_eq!(tiled.total_bytes, 32);
    }

    #[test]
    fn captured_targets_are_stored() {
        let mut settings = plan(RendererKind::Deferred, Preset::Compact).settings;
        settings.capture = true;
        let p = Plan::new(&settings);
        let tiled = estimate(&p, 4, 2, &COUNTS, Model::TILED, true);
        // Not transient any more: allocated, and their STOREs leave the chip (depth: 4 + 0 stencil bytes).
        assert_eq!(bytes(&tiled, "gbuffer.base_metallic"), [0, 0, 32, 0, 0, 0, 32]);
        assert_eq!(bytes(&tiled, "depth"), [0, 0, 32, 0, 0, 0, 32]);
        assert_eq!(tiled.attachment("accum").unwrap().allocation_bytes, 64);
    }

    #[test]
    fn huge_counts_saturate() {
        let p = plan(RendererKind::Deferred, Preset::Report);
        let counts = FrameCounts { geometry_fragments: u64::MAX, light_fragments: u64::MAX, ..COUNTS };
        let t = estimate(&p, u32::MAX, u32::MAX, &counts, Model::Immediate, false);
        assert_eq!(t.total_bytes, u64::MAX);
        let t = estimate(&p, 0, 0, &FrameCounts::default(), Model::TILED, false);
        assert_eq!(t.total_bytes, 0);
    }

    /// `measured` maps the renderer's counters onto the model's counts field by field. Each
    /// counter has a distinct value so a swapped or miscomputed field shows; the frame is
    /// 5x3 (pixels 15, where 5 + 3 = 8 and 5 / 3 = 1 would differ).
    #[test]
    fn measured_counts_come_from_the_frame_stats() {
        let s = FrameStats {
            geometry_samples: 11,
            geometry_pixels: 7,
            shaded_fragments: 13,
            extra_directional: 2,
            mark_samples_passed: 17,
            forward_samples: 19,
            light_list_entries: 23,
            forward_list_entries: 29,
            shadow_texels_rendered: 31,
            shadow_samples: 37,
            complex_pixels: 41,
            ..FrameStats::default()
        };
        // Deferred: the geometry subpass's samples are the geometry fragments; every extra
        // directional light shades each geometry pixel once more: 13 + 2 × 7 = 27.
        assert_eq!(
            FrameCounts::measured(&s, 5, 3, RendererKind::Deferred),
            FrameCounts {
                pixels: 15,
                geometry_fragments: 11,
                geometry_pixels: 7,
                ambient_fragments: 7,
                light_fragments: 27,
                mark_fragments: 17,
                resolve_fragments: 15,
                forward_fragments: 19,
                light_list_entries: 23,
                forward_list_entries: 29,
                shadow_texels: 31,
                shadow_fragments: 37,
                complex_pixels: 41,
                scene_size: None,
            }
        );
        // Forward: no geometry subpass; its one pass's samples are the forward fragments.
        let forward = FrameCounts::measured(&s, 5, 3, RendererKind::Forward);
        assert_eq!((forward.geometry_fragments, forward.forward_fragments), (0, 11));
        assert_eq!((forward.pixels, forward.resolve_fragments, forward.light_fragments), (15, 15, 27));
        // A 5x3 scene under a 10x6 output (render scale 0.5): the scene's pixels and size.
        let scaled =
            FrameCounts::measured(&FrameStats { scene_size: [5, 3], ..s.clone() }, 10, 6, RendererKind::Deferred);
        assert_eq!((scaled.pixels, scaled.resolve_fragments, scaled.scene_size), (15, 15, Some([5, 3])));
        let native =
            FrameCounts::measured(&FrameStats { scene_size: [10, 6], ..s.clone() }, 10, 6, RendererKind::Deferred);
        assert_eq!((native.pixels, native.scene_size), (60, None));
    }

    /// A forward subpass samples the shadow atlas once per forward fragment, besides the
    /// lighting subpass's once per geometry pixel: the deferred FORWARD subpass (bulbs,
    /// translucency) and the forward reference's shading pass alike. D32: 4 bytes a texel.
    #[test]
    fn forward_subpasses_sample_the_shadow_atlas_per_fragment() {
        let atlas = vk::Extent2D { width: 4096, height: 2048 };
        let counts = FrameCounts { ambient_fragments: 50_000, forward_fragments: 1_000, ..FrameCounts::ZERO };
        let sampled = |settings: &PlanSettings| {
            let t = estimate(&Plan::new(settings), 640, 360, &counts, Model::Immediate, false);
            t.attachment("shadow.atlas").expect("an atlas row").sample_bytes
        };
        let deferred = plan_with(RendererKind::Deferred, Preset::Compact, 1, Some(atlas)).settings;
        // (50,000 + 1,000) × 4.
        assert_eq!(sampled(&PlanSettings { forward_subpass: true, ..deferred }), 204_000);
        // The forward reference has no lighting subpass: 1,000 × 4.
        assert_eq!(sampled(&plan_with(RendererKind::Forward, Preset::Compact, 1, Some(atlas)).settings), 4_000);
    }

    /// The compose subpass reads a single-sampled input (the pixel's light) once per pixel
    /// and a multisampled one (G-buffer, depth) once per complex sample. With one complex
    /// pixel of 4 samples in the 4x2 frame (4 complex samples, 8 pixels) the two differ,
    /// unlike `msaa_list_by_hand`'s 2 × 4 = 8.
    #[test]
    fn msaa_list_compose_reads_per_pixel_and_per_complex_sample() {
        let mut s = plan_msaa(RendererKind::Deferred, Preset::Compact, 4).settings;
        s.msaa_list = true;
        let p = Plan::new(&s);
        let counts = FrameCounts { complex_pixels: 1, ..COUNTS };
        let t = estimate(&p, 4, 2, &counts, Model::Immediate, false);
        // accum.pixel as with two complex pixels: compose reads it once per pixel, 8×8.
        assert_eq!(bytes(&t, "accum.pixel"), [64, 0, 0, 48, 64, 80, 256]);
        // accum: compose writes (8 + 1)×4 samples × 8 = 288; the resolve reads 8×4×8 = 256.
        assert_eq!(bytes(&t, "accum"), [0, 0, 0, 288, 256, 0, 544]);
        // depth: CLEAR 8×4×5 = 160; geometry 10×4 read + write; depth resolve reads 8×5;
        // compose: input and depth test 1×4 samples × 4 each = 16 + 16.
        assert_eq!(bytes(&t, "depth"), [160, 0, 0, 40, 40 + 40 + 16 + 16, 0, 312]);
        // Targets: geometry writes 10×4; resolve reads 8×4×4 = 128; compose reads 1×4×4 = 16;
        // the normals' sample 0 by the classification, 8×4.
        assert_eq!(bytes(&t, "gbuffer.base_metallic"), [0, 0, 0, 40, 128 + 16, 0, 184]);
        assert_eq!(bytes(&t, "gbuffer.normal_roughness"), [0, 0, 0, 40, 128 + 16 + 32, 0, 216]);
    }

    /// Which attachments are transient is reported per row: in the compact deferred plan all
    /// but the output (the rows `allocation_with_and_without_lazy_memory` frees with lazy
    /// memory).
    #[test]
    fn rows_say_which_attachments_are_transient() {
        let t = estimate(&plan(RendererKind::Deferred, Preset::Compact), 4, 2, &COUNTS, Model::Immediate, false);
        let transient: Vec<(&str, bool)> = t.per_attachment.iter().map(|a| (a.name.as_str(), a.transient)).collect();
        assert_eq!(
            transient,
            [
                ("output", false),
                ("accum", true),
                ("depth", true),
                ("gbuffer.base_metallic", true),
                ("gbuffer.normal_roughness", true)
            ]
        );
    }

    /// In a pass that fits the tile, a transient attachment's LOAD and STORE stay on chip
    /// (it has no memory to go to). The compact plan's depth is given LOAD/STORE ops by hand:
    /// the immediate model charges them, the tiled model does not.
    #[test]
    fn a_fitting_pass_keeps_a_transient_attachment_s_load_and_store_on_chip() {
        let mut p = plan(RendererKind::Deferred, Preset::Compact);
        let depth = p.find(Slot::Depth).expect("a depth attachment");
        for pa in p.passes.iter_mut().flat_map(|pass| pass.attachments.iter_mut()).filter(|pa| pa.attachment == depth) {
            (pa.load, pa.stencil_load) = (vk::AttachmentLoadOp::LOAD, vk::AttachmentLoadOp::LOAD);
            (pa.store, pa.stencil_store) = (vk::AttachmentStoreOp::STORE, vk::AttachmentStoreOp::STORE);
        }
        // Immediate: 8 pixels × (4 depth + 1 stencil) bytes loaded and as many stored, no clear.
        let imm = estimate(&p, 4, 2, &COUNTS, Model::Immediate, false);
        let d = imm.attachment("depth").unwrap();
        assert_eq!((d.clear_bytes, d.load_bytes, d.store_bytes), (0, 40, 40));
        // Tiled: 64 + 64 colour bits fit 128; depth is transient, so nothing of it leaves the
        // chip, and only the output's STORE (8 × 4) does.
        let tiled = estimate(&p, 4, 2, &COUNTS, Model::TILED, false);
        assert!(tiled.fits_tile);
        assert_eq!(bytes(&tiled, "depth"), [0; 7]);
        assert_eq!(tiled.total_bytes, 32);
    }
}
