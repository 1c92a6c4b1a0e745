//! Shadow maps (DESIGN.md §8), the CPU side: which lights cast shadows and where their maps
//! lie in the shadow atlas ([`AtlasLayout`]), the atlas image and its depth-compare sampler
//! ([`ShadowAtlas`]), and each frame's light-space matrices ([`ShadowFrame`], mirrored by
//! `shaders/common/shadows.glsl`). The depth-only pass that renders the maps is
//! `passes/shadow.rs`.
//!
//! * **Sun** (the first directional light, the one the ambient pass shades): `cascades` tiles.
//!   The view range that has geometry (camera near plane to the farthest corner of the scene
//!   bounds) is split by the practical scheme (log/linear blend, λ = [`SPLIT_LAMBDA`]). Each
//!   cascade is an orthographic map of a bounding sphere of its frustum slice (or of the
//!   scene, when that is smaller), so its size does not change when the camera turns, and its
//!   origin is snapped to whole texels in light space, so its texels do not crawl when the
//!   camera moves: static shadow edges stay where they are. The depth range covers the scene
//!   bounds, so every caster between the light and the slice is in the map. The last
//!   [`BLEND_BAND`] of each cascade blends into the next.
//! * **Spot lights**: a perspective map from the light along its axis, covering the cone
//!   (plus a small margin) out to its range.
//! * **Point lights**: six perspective faces (at most half a cascade's size per side) along
//!   ±X, ±Y, ±Z, each a few texels wider than 90° so the PCF kernel of a pixel never leaves
//!   the face its major axis picks (no seams); depth, not linear distance.
//! * **Tile sizes** ([`AtlasLayout`], [`pack`]): the cascades have fixed tiles of
//!   `--shadow-size`; the point and spot maps of a frame share a few more blocks of that
//!   size (enough for the budget's worst mix at full size, at most one atlas row). Each
//!   picked light's map is sized by its screen size (about one map texel per pixel across
//!   the light's range sphere on screen, a power of two between 1/8 of its full size and
//!   the full size); when the maps do not fit, the least important light's map is halved,
//!   then the next one's, until they do. Maps are whole numbers of 1/16-block cells and
//!   powers of two, so they pack without gaps along a Z-order curve, largest first.
//! * **Budget** (`--shadow-budget N`, [`select`]): each frame, of the point and spot lights
//!   whose `shadows` flag is set, the `N` with the largest estimated screen contribution
//!   ([`importance`]: luminance of the radiance times the fraction of the screen covered by
//!   the projection of the light's range sphere; 0 when the sphere is outside the view
//!   frustum) get a map, at most [`MAX_SPOT_SHADOWS`] spot and [`MAX_POINT_SHADOWS`] point
//!   lights (a light whose kind has no free tile left is passed over); ties go to scene
//!   order. The rest are unshadowed.
//! * **Filtering and bias** (shader): the receiver is pushed along its normal by a number of
//!   the map's texels (at its distance, for perspective maps) that grows with the slope
//!   (`sin` of the angle to the light), plus a rasterizer slope-scaled depth bias on the
//!   casters; then a 3×3 PCF kernel of hardware 2×2 comparisons (LINEAR compare filter where
//!   the format allows it, else NEAREST taps).

use super::frame::FrameScene;
use super::plan::SHADOW_FORMAT;
use super::scene_gpu::Draw;
use crate::scene::{Camera, Light, LightKind};
use crate::settings::{ShadowSettings, MAX_CASCADES};
use crate::vk::{self as gpu, image_barrier, Device, Image, ImageDesc, Sampler};
use ash::vk;
use glam::{Mat4, Vec2, Vec3, Vec4};
use std::sync::Arc;

/// Spot lights with a shadow map per frame.
pub const MAX_SPOT_SHADOWS: usize = 4;
/// Point lights with a (six-face) shadow map per frame.
pub const MAX_POINT_SHADOWS: usize = 4;
/// Shadowed point and spot lights at most (`--shadow-budget`).
pub const MAX_BUDGET: u32 = (MAX_SPOT_SHADOWS + MAX_POINT_SHADOWS) as u32;
/// Tiles of the atlas at most: the sun's cascades, the spot lights, six faces per point light.
pub const MAX_TILES: usize = MAX_CASCADES as usize + MAX_SPOT_SHADOWS + 6 * MAX_POINT_SHADOWS;
/// Full-size blocks (cascade tiles, or room for point and spot maps) per atlas row.
const ATLAS_COLUMNS: u32 = 4;
/// Cells per side of a block: point and spot maps are whole, power-of-two numbers of cells.
const BLOCK_CELLS: u32 = 16;
/// A spot map at full size, in cells per side: one block.
const SPOT_CELLS: u32 = BLOCK_CELLS;
/// A cube face at full size: half a block per side.
const FACE_CELLS: u32 = BLOCK_CELLS / 2;
/// Halvings at most of a point or spot map below its full size.
pub const MAX_HALVINGS: u32 = 3;
/// Cube faces, in tile order: the axis each looks along and its up vector.
const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::Y),
    (Vec3::NEG_X, Vec3::Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::Z),
    (Vec3::Z, Vec3::Y),
    (Vec3::NEG_Z, Vec3::Y),
];
/// Practical split: the weight of the logarithmic split against the uniform one.
pub const SPLIT_LAMBDA: f32 = 0.75;
/// Fraction of a cascade's depth range, at its far end, that blends into the next cascade.
pub const BLEND_BAND: f32 = 0.1;
/// Extra half-angle of a spot light's map beyond its outer cone (degrees): the PCF kernel at
/// the cone's rim stays inside the map.
const SPOT_MARGIN_DEG: f32 = 2.0;
/// Rasterizer depth bias of the casters (constant, slope factor).
pub const CASTER_DEPTH_BIAS: (f32, f32) = (1.0, 1.5);

/// The shadow uniform block (set 0, binding 5; std140). Mirrors `shadows.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowUniforms {
    /// View space → the tile's light clip space (sampling).
    pub from_view: [[[f32; 4]; 4]; MAX_TILES],
    /// World space → the tile's light clip space (rendering the casters).
    pub from_world: [[[f32; 4]; 4]; MAX_TILES],
    /// The tile in atlas texture coordinates: offset xy, scale zw.
    pub rect: [[f32; 4]; MAX_TILES],
    /// x: world size of one texel (orthographic), or per unit of distance along the axis
    /// (perspective); y: 1 for a perspective map.
    pub texel: [[f32; 4]; MAX_TILES],
    /// View-space far distance of each cascade.
    pub splits: [f32; 4],
    /// x: sun cascades (0: the sun casts no shadow), y: blend band, zw: one atlas texel in
    /// texture coordinates.
    pub params: [f32; 4],
}

impl Default for ShadowUniforms {
    fn default() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

/// The blocks of the shadow atlas, fixed when the renderer is built from the scene's lights:
/// rows of [`ATLAS_COLUMNS`] square blocks of `tile` texels, the sun's cascades first (one
/// each), then `blocks` shared by the point and spot maps of each frame ([`pack`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AtlasLayout {
    /// Texels per side of one block: a cascade, or a spot map at full size (`--shadow-size`).
    pub tile: u32,
    /// Tiles `0..cascades`: the sun's cascades (0: no directional light casts shadows).
    pub cascades: u32,
    /// Tile indices after the cascades: spot lights.
    pub spots: u32,
    /// Then six tiles (cube faces) per point light.
    pub points: u32,
    /// Point and spot lights shadowed per frame at most ([`select`]).
    pub budget: u32,
    /// Blocks after the cascades for the point and spot maps.
    pub blocks: u32,
}

/// The first directional light (the sun the ambient pass shades), with its index.
fn sun(lights: &[Light]) -> Option<(usize, &Light)> {
    lights.iter().enumerate().find(|(_, l)| matches!(l.kind, LightKind::Directional { .. }))
}

impl AtlasLayout {
    /// The layout for `lights` under `settings`: `None` when shadows are off or no light
    /// casts one.
    pub fn for_scene(settings: &ShadowSettings, lights: &[Light]) -> Option<AtlasLayout> {
        if !settings.enabled {
            return None;
        }
        let cascades = match sun(lights) {
            Some((_, l)) if l.shadows => settings.cascades.clamp(1, MAX_CASCADES),
            _ => 0,
        };
        // Tile indices for as many of each kind as the budget may pick in any frame.
        let budget = settings.budget.min(MAX_BUDGET);
        let spots = lights.iter().filter(|l| l.shadows && matches!(l.kind, LightKind::Spot { .. })).count();
        let spots = (spots as u32).min(MAX_SPOT_SHADOWS as u32).min(budget);
        let points = lights.iter().filter(|l| l.shadows && matches!(l.kind, LightKind::Point { .. })).count();
        let points = (points as u32).min(MAX_POINT_SHADOWS as u32).min(budget);
        // Room for the budget's worst mix at full size (a spot map: one block, a point light's
        // six faces: one and a half), at most one atlas row: beyond that, maps shrink.
        let half_blocks = (0..=spots).map(|s| 2 * s + 3 * points.min(budget - s)).max().unwrap_or(0);
        let blocks = half_blocks.div_ceil(2).min(ATLAS_COLUMNS);
        (cascades + blocks > 0).then_some(AtlasLayout { tile: settings.size, cascades, spots, points, budget, blocks })
    }

    /// Point and spot lights that may have a map in one frame: the budget.
    pub fn budget(&self) -> u32 {
        self.budget
    }

    pub fn tiles(&self) -> u32 {
        self.first_face() + 6 * self.points
    }

    /// The first cube face's tile index (after the cascades and the spot lights).
    fn first_face(&self) -> u32 {
        self.cascades + self.spots
    }

    /// Texels per side of one cell of the point and spot blocks.
    fn cell(&self) -> u32 {
        (self.tile / BLOCK_CELLS).max(1)
    }

    /// The atlas size: rows of [`ATLAS_COLUMNS`] blocks.
    pub fn extent(&self) -> vk::Extent2D {
        let n = self.cascades + self.blocks;
        vk::Extent2D {
            width: (n.min(ATLAS_COLUMNS) * self.tile).max(1),
            height: (n.div_ceil(ATLAS_COLUMNS) * self.tile).max(1),
        }
    }

    /// Block `b` (cascades first) in atlas texels.
    pub fn block(&self, b: u32) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D {
                x: ((b % ATLAS_COLUMNS) * self.tile) as i32,
                y: ((b / ATLAS_COLUMNS) * self.tile) as i32,
            },
            extent: vk::Extent2D { width: self.tile, height: self.tile },
        }
    }
}

/// Cell `(x, y)` of the `m`-th cell along a Z-order (Morton) curve.
fn morton_cell(m: u32) -> (u32, u32) {
    let (mut x, mut y) = (0, 0);
    for bit in 0..16 {
        x |= ((m >> (2 * bit)) & 1) << bit;
        y |= ((m >> (2 * bit + 1)) & 1) << bit;
    }
    (x, y)
}

/// Places squares of `sides` cells (powers of two, at most a block) in the point and spot
/// blocks of `layout`: the largest first, each at the next free run of cells along a Z-order
/// curve through the blocks. A run of 4^k cells that starts at a multiple of 4^k is an
/// aligned square of 2^k cells, and largest first keeps every start such a multiple, so the
/// squares tile the blocks without gaps or overlaps. `None` when they do not fit.
pub fn pack(layout: &AtlasLayout, sides: &[u32]) -> Option<Vec<vk::Rect2D>> {
    let mut order: Vec<usize> = (0..sides.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(sides[i]));
    let cell = layout.cell();
    let per_block = BLOCK_CELLS * BLOCK_CELLS;
    let mut rects = vec![vk::Rect2D::default(); sides.len()];
    let mut cursor = 0u32;
    for i in order {
        let side = sides[i];
        debug_assert!(side.is_power_of_two() && side <= BLOCK_CELLS, "side {side}");
        let area = side * side;
        debug_assert_eq!(cursor % area, 0);
        let block = cursor / per_block;
        if block >= layout.blocks {
            return None;
        }
        let origin = layout.block(layout.cascades + block).offset;
        let (x, y) = morton_cell(cursor % per_block);
        rects[i] = vk::Rect2D {
            offset: vk::Offset2D { x: origin.x + (x * cell) as i32, y: origin.y + (y * cell) as i32 },
            extent: vk::Extent2D { width: side * cell, height: side * cell },
        };
        cursor += area;
    }
    Some(rects)
}

/// The atlas image (or a 1×1 stand-in with shadows off, so the frame set's binding is
/// always valid) and its depth-compare sampler.
pub struct ShadowAtlas {
    pub image: Image,
    pub sampler: Sampler,
    pub layout: Option<AtlasLayout>,
    /// The compare sampler filters LINEAR (2×2 hardware PCF per tap).
    pub linear: bool,
}

impl ShadowAtlas {
    /// Creates the atlas of `layout` with `usage` (the plan's), checking its size against the
    /// device.
    pub fn new(device: &Arc<Device>, layout: Option<AtlasLayout>, usage: vk::ImageUsageFlags) -> gpu::Result<Self> {
        let extent = layout.map_or(vk::Extent2D { width: 1, height: 1 }, |l| l.extent());
        let max = device.caps.max_image_dimension_2d;
        if let Some(l) = layout.filter(|_| extent.width > max || extent.height > max) {
            return Err(gpu::Error::Unsupported(format!(
                "the shadow atlas ({} cascades and {} blocks for point and spot maps, {}x{} each: {}x{}) exceeds \
                 the maximum image dimension {max} of {}; use --shadow-size {} or less",
                l.cascades,
                l.blocks,
                l.tile,
                l.tile,
                extent.width,
                extent.height,
                device.info.name,
                (u64::from(max) * u64::from(l.tile) / u64::from(extent.width.max(extent.height))) as u32
            )));
        }
        let features = device.format_features(SHADOW_FORMAT);
        let needed = vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT | vk::FormatFeatureFlags::SAMPLED_IMAGE;
        if !features.contains(needed) {
            return Err(gpu::Error::Unsupported(format!(
                "shadow maps need a sampled D32_SFLOAT depth attachment; {} lacks it; use --shadows off",
                device.info.name
            )));
        }
        let linear = features.contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR);
        let image = Image::new(
            device,
            &ImageDesc {
                name: if layout.is_some() { "shadow atlas" } else { "shadow atlas (off)" },
                extent,
                format: SHADOW_FORMAT,
                usage: usage | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                mip_levels: 1,
                samples: 1,
                lazy: false,
            },
        )?;
        let filter = if linear { vk::Filter::LINEAR } else { vk::Filter::NEAREST };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE)
            .compare_enable(true)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let sampler = Sampler::new(device, &info, "shadow compare sampler")?;
        Ok(ShadowAtlas { image, sampler, layout, linear })
    }

    /// UNDEFINED → SHADER_READ_ONLY_OPTIMAL, once before the first frame: the layout the
    /// frame set's binding names (the shadow pass leaves it there every frame).
    pub fn initial_barrier(&self) -> vk::ImageMemoryBarrier<'static> {
        image_barrier(
            self.image.raw,
            self.image.full_range(),
            (vk::ImageLayout::UNDEFINED, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            (vk::AccessFlags::empty(), vk::AccessFlags::SHADER_READ),
        )
    }
}

/// Which draws a tile's casters may be (a conservative test on their bounding spheres).
#[derive(Clone, Copy, Debug)]
pub enum Cull {
    /// An orthographic map: light-space rotation and the map's xy bounds (all depths).
    Ortho { rotation: Mat4, min: Vec2, max: Vec2 },
    /// A perspective map (a spot light, a cube face): the six planes of its view volume,
    /// world space, `xyz · p + w ≥ 0` inside.
    Frustum { planes: [Vec4; 6] },
}

impl Cull {
    pub fn keeps(&self, centre: Vec3, radius: f32) -> bool {
        match *self {
            Cull::Ortho { rotation, min, max } => {
                let c = rotation.transform_point3(centre).truncate();
                c.cmpge(min - radius).all() && c.cmple(max + radius).all()
            }
            Cull::Frustum { planes } => planes.iter().all(|p| p.truncate().dot(centre) + p.w >= -radius),
        }
    }

    /// The view volume of `clip_from_world` (a perspective map; Vulkan clip space: depth
    /// 0..w), from the rows of the matrix.
    pub fn frustum(clip_from_world: Mat4) -> Cull {
        let r = |i| clip_from_world.row(i);
        let planes = [r(3) + r(0), r(3) - r(0), r(3) + r(1), r(3) - r(1), r(2), r(3) - r(2)]
            .map(|p| p / p.truncate().length().max(1e-12));
        Cull::Frustum { planes }
    }
}

/// One tile of this frame.
#[derive(Clone, Debug)]
pub struct TileFrame {
    /// Index into the uniforms' tile arrays (the caster shader's push constant).
    pub index: u32,
    /// Its viewport and scissor in the atlas.
    pub rect: vk::Rect2D,
    pub cull: Cull,
    /// Rendered this frame (else the atlas still holds its map: [`TileCache`]).
    pub render: bool,
    /// Indices of the opaque draws that may cast into it (when rendered).
    pub draws: Vec<u32>,
}

/// What each atlas tile holds, across frames: the world → light-clip matrix it was last
/// rendered with and where. The atlas persists (the shadow pass loads it and clears only the
/// tiles it renders), so a tile whose matrix and place are unchanged keeps its map: a light
/// that did not move (a spot or point light) and kept its map size, or a cascade whose
/// fitted, texel-snapped box did not move. The casters never move (a renderer's meshes and
/// transforms are fixed when it is built), so that is the whole key; a tile another map was
/// rendered over since is forgotten. Frames run in the order they are prepared, on one queue.
#[derive(Debug, Default)]
pub struct TileCache {
    held: Vec<Option<([[f32; 4]; 4], [i32; 4])>>,
}

fn rect_key(r: vk::Rect2D) -> [i32; 4] {
    [r.offset.x, r.offset.y, r.extent.width as i32, r.extent.height as i32]
}

fn overlap(a: [i32; 4], b: [i32; 4]) -> bool {
    a[0] < b[0] + b[2] && b[0] < a[0] + a[2] && a[1] < b[1] + b[3] && b[1] < a[1] + a[3]
}

impl TileCache {
    /// Marks which tiles of `frame` render (all of them when `enabled` is false) and culls
    /// their casters from `draws`; then remembers what the atlas holds after the frame.
    pub fn plan(&mut self, frame: &mut ShadowFrame, draws: &[Draw], enabled: bool) {
        for tile in &mut frame.tiles {
            let i = tile.index as usize;
            if self.held.len() <= i {
                self.held.resize(i + 1, None);
            }
            let key = (frame.uniforms.from_world[i], rect_key(tile.rect));
            tile.render = !enabled || self.held[i] != Some(key);
            if tile.render {
                let cull = tile.cull;
                tile.draws = (0..draws.len() as u32)
                    .filter(|&d| cull.keeps(draws[d as usize].centre, draws[d as usize].radius))
                    .collect();
                // Maps this one is drawn over are gone.
                for held in self.held.iter_mut().filter(|h| h.is_some_and(|(_, r)| overlap(r, key.1))) {
                    *held = None;
                }
            }
        }
        for tile in &frame.tiles {
            self.held[tile.index as usize] =
                Some((frame.uniforms.from_world[tile.index as usize], rect_key(tile.rect)));
        }
    }
}

/// A frame's shadows: the uniform block, the tiles to render, and each light's tile.
#[derive(Clone, Debug, Default)]
pub struct ShadowFrame {
    pub uniforms: ShadowUniforms,
    pub tiles: Vec<TileFrame>,
    /// Per scene light: its first tile, or −1 (no shadow).
    pub light_tile: Vec<i32>,
}

/// Bounds of every mesh draw (casters and receivers), world space: `(min, max)`.
pub fn scene_bounds<'a>(draws: impl IntoIterator<Item = &'a Draw>) -> (Vec3, Vec3) {
    let (lo, hi) = draws.into_iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), d| {
        (lo.min(d.centre - d.radius), hi.max(d.centre + d.radius))
    });
    if lo.x > hi.x {
        (Vec3::splat(-1.0), Vec3::splat(1.0))
    } else {
        (lo, hi)
    }
}

fn corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// An up vector not parallel to `dir`.
fn up_for(dir: Vec3) -> Vec3 {
    if dir.normalize().y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    }
}

/// Far distance of each of `n` cascades over view depths `near..far`: the practical split.
pub fn practical_splits(near: f32, far: f32, n: u32) -> Vec<f32> {
    (1..=n)
        .map(|i| {
            let t = i as f32 / n as f32;
            let log = near * (far / near).powf(t);
            let uniform = near + (far - near) * t;
            SPLIT_LAMBDA * log + (1.0 - SPLIT_LAMBDA) * uniform
        })
        .collect()
}

/// A sphere around the view frustum slice `near..far` (view space on the −Z axis: its
/// centre depth and radius), depending only on the slice and the lens, so it does not
/// change when the camera turns. `k2` is tan²(half fov x) + tan²(half fov y).
fn slice_sphere(near: f32, far: f32, k2: f32) -> (f32, f32) {
    // The smallest sphere through the far corners centred on the axis, moved no further than
    // the far plane; it then contains the near corners too (checked below).
    let zc = ((near + far) * 0.5 * (1.0 + k2)).min(far);
    let r_far = (k2 * far * far + (far - zc) * (far - zc)).sqrt();
    let r_near = (k2 * near * near + (zc - near) * (zc - near)).sqrt();
    (zc, r_far.max(r_near))
}

/// The orthographic map of a sphere (`centre`, `radius`) seen along `dir`, texel-snapped,
/// with a depth range covering `bounds`: (world → clip, world size of a texel, culling).
fn ortho_tile(centre: Vec3, radius: f32, dir: Vec3, size: u32, bounds: (Vec3, Vec3)) -> (Mat4, f32, Cull) {
    // Rounded up so that float noise in the radius cannot change the texel size.
    let radius = (radius * 64.0).ceil() / 64.0;
    let rotation = Mat4::look_to_rh(Vec3::ZERO, dir, up_for(dir));
    let texel = 2.0 * radius / size as f32;
    let c = rotation.transform_point3(centre);
    let snap = |v: f32| (v / texel).floor() * texel;
    let (cx, cy) = (snap(c.x), snap(c.y));
    let (mut near, mut far) = (f32::MAX, f32::MIN);
    for p in corners(bounds) {
        let d = -rotation.transform_point3(p).z;
        near = near.min(d);
        far = far.max(d);
    }
    let pad = (far - near).max(1e-3) * 0.01;
    let proj = Mat4::orthographic_rh(cx - radius, cx + radius, cy - radius, cy + radius, near - pad, far + pad);
    let min = Vec2::new(cx - radius, cy - radius);
    let cull = Cull::Ortho { rotation, min, max: min + 2.0 * radius };
    (proj * rotation, texel, cull)
}

/// The radius of a point or spot light's range sphere on screen, in NDC units of the screen
/// height (which is 2): infinite with the camera inside the sphere, `None` when the sphere
/// is outside the view frustum (and for directional lights).
fn screen_radius(light: &Light, camera: &Camera, aspect: f32) -> Option<f32> {
    let position = match light.kind {
        LightKind::Point { position, .. } | LightKind::Spot { position, .. } => position,
        LightKind::Directional { .. } => return None,
    };
    let r = light.range();
    let c = camera.view().transform_point3(position);
    let d = c.length();
    if d <= r + camera.near {
        return Some(f32::INFINITY);
    }
    // Outside the frustum: behind the near plane or beyond a side plane.
    let tan_y = (camera.fov_y_deg.to_radians() * 0.5).tan();
    let tan_x = tan_y * aspect;
    let outside = |t: f32, v: f32| (v.abs() + c.z * t) / (1.0 + t * t).sqrt() > r;
    if c.z - r > -camera.near || outside(tan_x, c.x) || outside(tan_y, c.y) {
        return None;
    }
    // The sphere's projection: a disc of radius tan(asin(r/d)) / tan_y.
    let s = r / d;
    Some(s / (1.0 - s * s).sqrt() / tan_y)
}

/// The estimated screen contribution of a point or spot light (the shadow budget's rule):
/// the luminance of its radiance times the fraction of the screen its range sphere covers
/// (1 with the camera inside it, 0 when it is outside the view frustum). Directional
/// lights: 0 (the sun has its cascades).
pub fn importance(light: &Light, camera: &Camera, aspect: f32) -> f32 {
    let Some(rho) = screen_radius(light, camera, aspect) else { return 0.0 };
    let radiance = light.radiance();
    let luminance = (0.2126 * radiance.x + 0.7152 * radiance.y + 0.0722 * radiance.z).max(0.0);
    // The screen is 2 high and 2 wide.
    let area = std::f32::consts::PI * rho * rho / aspect / 4.0;
    luminance * area.min(1.0)
}

/// Halvings of a light's map below its full size (`full` cells per side) that its size on
/// screen allows: about one map texel per pixel across its range sphere's disc (a spot map
/// spans the disc, a cube face about half of it), rounded up to a power of two.
fn screen_halvings(light: &Light, camera: &Camera, aspect: f32, height: u32, full_texels: u32) -> u32 {
    let rho = screen_radius(light, camera, aspect).unwrap_or(0.0);
    let across = rho * height as f32 * if matches!(light.kind, LightKind::Point { .. }) { 0.5 } else { 1.0 };
    let mut h = 0;
    while h < MAX_HALVINGS && (full_texels >> (h + 1)) as f32 >= across {
        h += 1;
    }
    h
}

/// The point and spot lights that get a map this frame (indices into `lights`, best first)
/// under the budget and the tile counts of `layout`: see the module note.
pub fn select(layout: &AtlasLayout, lights: &[Light], camera: &Camera, aspect: f32) -> Vec<usize> {
    let mut ranked: Vec<(usize, f32)> = lights
        .iter()
        .enumerate()
        .filter(|(_, l)| l.shadows && !matches!(l.kind, LightKind::Directional { .. }))
        .map(|(i, l)| (i, importance(l, camera, aspect)))
        .filter(|&(_, score)| score > 0.0)
        .collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let (mut spots, mut points, mut out) = (0, 0, Vec::new());
    for (i, _) in ranked {
        if out.len() as u32 >= layout.budget {
            break;
        }
        let room = match lights[i].kind {
            LightKind::Spot { .. } => (spots < layout.spots).then(|| spots += 1),
            _ => (points < layout.points).then(|| points += 1),
        };
        if room.is_some() {
            out.push(i);
        }
    }
    out
}

/// The shadows of a frame of `scene` at `viewport` pixels, for the atlas `layout`; `bounds`
/// are the scene's mesh bounds.
pub fn frame(layout: &AtlasLayout, scene: &FrameScene, bounds: (Vec3, Vec3), viewport: vk::Extent2D) -> ShadowFrame {
    let aspect = viewport.width as f32 / viewport.height.max(1) as f32;
    let camera = &scene.camera;
    let view = camera.view();
    let inv_view = view.inverse();
    let atlas = layout.extent();
    let mut f = ShadowFrame { light_tile: vec![-1; scene.lights.len()], ..Default::default() };
    let u = &mut f.uniforms;
    u.params = [0.0, BLEND_BAND, 1.0 / atlas.width as f32, 1.0 / atlas.height as f32];
    u.splits = [f32::MAX; 4];
    let put =
        |u: &mut ShadowUniforms, tiles: &mut Vec<TileFrame>, t: u32, r: vk::Rect2D, from_world: Mat4, texel, cull| {
            let i = t as usize;
            u.from_world[i] = from_world.to_cols_array_2d();
            u.from_view[i] = (from_world * inv_view).to_cols_array_2d();
            u.texel[i] = texel;
            u.rect[i] = [
                r.offset.x as f32 / atlas.width as f32,
                r.offset.y as f32 / atlas.height as f32,
                r.extent.width as f32 / atlas.width as f32,
                r.extent.height as f32 / atlas.height as f32,
            ];
            tiles.push(TileFrame { index: t, rect: r, cull, render: true, draws: Vec::new() });
        };

    if let Some((i, LightKind::Directional { direction })) =
        sun(&scene.lights).filter(|(_, l)| l.shadows && layout.cascades > 0).map(|(i, l)| (i, l.kind))
    {
        // The view range that has geometry.
        let depths = corners(bounds).map(|p| -view.transform_point3(p).z);
        let near = camera.near;
        let far = depths.iter().copied().fold(near * 2.0, f32::max);
        let tan_y = (camera.fov_y_deg.to_radians() * 0.5).tan();
        let k2 = tan_y * tan_y * (1.0 + aspect * aspect);
        let scene_centre = (bounds.0 + bounds.1) * 0.5;
        let scene_radius = (bounds.1 - bounds.0).length() * 0.5;
        let n = layout.cascades;
        let splits = practical_splits(near, far, n);
        let mut from = near;
        for (c, &to) in splits.iter().enumerate() {
            let (zc, r) = slice_sphere(from, to, k2);
            let (centre, r) = if scene_radius < r {
                (scene_centre, scene_radius)
            } else {
                (inv_view.transform_point3(Vec3::new(0.0, 0.0, -zc)), r)
            };
            let (m, texel, cull) = ortho_tile(centre, r, direction, layout.tile, bounds);
            put(u, &mut f.tiles, c as u32, layout.block(c as u32), m, [texel, 0.0, 0.0, 0.0], cull);
            u.splits[c] = to;
            from = to;
        }
        u.params[0] = n as f32;
        f.light_tile[i] = 0;
    }

    // The picked lights' map sizes: by screen size, then the least important halved until
    // every map fits the blocks (see the module note).
    let mut chosen = select(layout, &scene.lights, camera, aspect);
    let full = |i: usize| match scene.lights[i].kind {
        LightKind::Spot { .. } => SPOT_CELLS,
        _ => FACE_CELLS,
    };
    let mut halvings: Vec<u32> = chosen
        .iter()
        .map(|&i| screen_halvings(&scene.lights[i], camera, aspect, viewport.height, full(i) * layout.cell()))
        .collect();
    let rects = loop {
        let sides: Vec<u32> = chosen
            .iter()
            .zip(&halvings)
            .flat_map(|(&i, &h)| {
                let faces = if matches!(scene.lights[i].kind, LightKind::Spot { .. }) { 1 } else { 6 };
                std::iter::repeat_n(full(i) >> h, faces)
            })
            .collect();
        if let Some(rects) = pack(layout, &sides) {
            break rects;
        }
        match halvings.iter().rposition(|&h| h < MAX_HALVINGS) {
            Some(k) => halvings[k] += 1,
            None => {
                chosen.pop();
                halvings.pop();
            }
        }
    };

    let mut rects = rects.into_iter();
    let (mut next_spot, mut next_face) = (layout.cascades, layout.first_face());
    for &i in &chosen {
        let l = &scene.lights[i];
        let range = l.range();
        let near = (range * 0.01).max(0.02);
        match l.kind {
            LightKind::Spot { position, direction, outer_deg, .. } => {
                let r = rects.next().expect("a rect per map");
                let half = (outer_deg.clamp(0.1, 89.0) + SPOT_MARGIN_DEG).min(85.0).to_radians();
                let proj = Mat4::perspective_rh(2.0 * half, 1.0, near, range.max(near * 2.0));
                let light_view = Mat4::look_to_rh(position, direction, up_for(direction));
                let texel = 2.0 * half.tan() / r.extent.width as f32;
                let m = proj * light_view;
                put(u, &mut f.tiles, next_spot, r, m, [texel, 1.0, 0.0, 0.0], Cull::frustum(m));
                f.light_tile[i] = next_spot as i32;
                next_spot += 1;
            }
            // Six perspective faces, each a little wider than 90° so that the PCF kernel of a
            // pixel whose major axis picks the face stays on the face (no seams).
            LightKind::Point { position, .. } => {
                for (k, (axis, up)) in CUBE_FACES.iter().enumerate() {
                    let r = rects.next().expect("a rect per map");
                    let size = r.extent.width;
                    let tan_half = 1.0 + 8.0 / size as f32;
                    let proj = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, near, range.max(near * 2.0));
                    let texel = 2.0 * tan_half / size as f32;
                    let m = proj * Mat4::look_to_rh(position, *axis, *up);
                    put(u, &mut f.tiles, next_face + k as u32, r, m, [texel, 1.0, 0.0, 0.0], Cull::frustum(m));
                }
                f.light_tile[i] = next_face as i32;
                next_face += 6;
            }
            LightKind::Directional { .. } => {}
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Camera;

    #[test]
    fn splits_end_at_far_and_grow() {
        let s = practical_splits(0.1, 100.0, 4);
        assert!((s[3] - 100.0).abs() < 1e-3);
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn slice_sphere_contains_the_slice() {
        for (n, f, k2) in [(0.1, 2.0, 0.5), (5.0, 40.0, 1.2), (1.0, 1.5, 0.1)] {
            let (zc, r) = slice_sphere(n, f, k2);
            for (z, k) in [(n, k2), (f, k2)] {
                let d = (k * z * z + (z - zc) * (z - zc)).sqrt();
                assert!(d <= r + 1e-4, "corner at {z} outside: {d} > {r}");
            }
        }
    }

    #[test]
    fn layout_rows_of_four() {
        let settings = ShadowSettings { enabled: true, size: 512, ..Default::default() };
        let sun = Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0);
        let point = Light { shadows: true, ..Light::point(Vec3::ZERO, Vec3::ONE, 1.0, Default::default()) };
        let spot = spot_at(Vec3::ZERO, 1.0);
        // Four cascades, then room for the budget's worst mix (one spot and three points at
        // full size: 5.5 blocks), at most one row.
        let l = AtlasLayout::for_scene(&settings, &[sun, spot, spot, point, point, point]).expect("a layout");
        assert_eq!((l.cascades, l.spots, l.points, l.blocks), (4, 2, 3, 4));
        assert_eq!(l.extent(), vk::Extent2D { width: 2048, height: 1024 });
        assert_eq!(l.block(5).offset, vk::Offset2D { x: 512, y: 512 });
        // One point light, no sun: its six faces at full size need one and a half blocks.
        let l = AtlasLayout::for_scene(&settings, &[point]).expect("a layout");
        assert_eq!((l.cascades, l.blocks, l.extent().width, l.extent().height), (0, 2, 1024, 512));
    }

    /// Largest first along the Z-order curve: power-of-two squares of any mix fill the
    /// blocks without overlap, inside the blocks, and a mix that does not fit is refused.
    #[test]
    fn packing_fills_blocks_without_overlap() {
        let layout = AtlasLayout { tile: 512, cascades: 3, spots: 4, points: 4, budget: 8, blocks: 2 };
        let cell = 512 / BLOCK_CELLS as i32;
        let sides = [2, 16, 8, 8, 8, 4, 4, 1, 1, 1, 1, 2, 2];
        let area: u32 = sides.iter().map(|s| s * s).sum();
        assert!(area <= 2 * 256);
        let rects = pack(&layout, &sides).expect("fits");
        let blocks = [layout.block(3), layout.block(4)].map(rect_key);
        for (i, r) in rects.iter().enumerate() {
            let k = rect_key(*r);
            assert_eq!(k[2], sides[i] as i32 * cell, "map {i} size");
            assert_eq!((k[0] % k[2], k[1] % k[3]), (0, 0), "map {i} aligned to its size");
            let inside = blocks
                .iter()
                .any(|b| k[0] >= b[0] && k[1] >= b[1] && k[0] + k[2] <= b[0] + b[2] && k[1] + k[3] <= b[1] + b[3]);
            assert!(inside, "map {i} {k:?} outside the blocks {blocks:?}");
            for (j, o) in rects.iter().enumerate().skip(i + 1) {
                assert!(!overlap(k, rect_key(*o)), "maps {i} and {j} overlap");
            }
        }
        assert!(pack(&layout, &[16, 16, 1]).is_none(), "two blocks full, one cell more");
        assert!(pack(&layout, &[16, 16]).is_some());
    }

    /// A far light's map is smaller than a near one's; a kept tile whose cells another map
    /// was drawn over renders again.
    #[test]
    fn maps_sized_by_screen_size_and_overdrawn_tiles_forgotten() {
        let camera = Camera { position: Vec3::new(0.0, 2.0, 10.0), target: Vec3::ZERO, ..Default::default() };
        let near = spot_at(Vec3::new(0.0, 2.0, 6.0), 4.0);
        let far = spot_at(Vec3::new(0.0, 2.0, -60.0), 4.0);
        let (h_near, h_far) =
            (screen_halvings(&near, &camera, 1.5, 720, 2048), screen_halvings(&far, &camera, 1.5, 720, 2048));
        assert!(h_near < h_far, "near {h_near} far {h_far}");
        assert_eq!(
            screen_halvings(&near, &camera, 1.5, 720, 64),
            0,
            "a map smaller than the light on screen keeps its full size"
        );

        let mut cache = TileCache::default();
        let tile = |index, x| TileFrame {
            index,
            rect: vk::Rect2D { offset: vk::Offset2D { x, y: 0 }, extent: vk::Extent2D { width: 64, height: 64 } },
            cull: Cull::frustum(Mat4::IDENTITY),
            render: true,
            draws: Vec::new(),
        };
        let mut f = ShadowFrame { tiles: vec![tile(0, 0)], ..Default::default() };
        cache.plan(&mut f, &[], true);
        assert!(f.tiles[0].render);
        cache.plan(&mut f, &[], true);
        assert!(!f.tiles[0].render, "unchanged: kept");
        let mut other = ShadowFrame { tiles: vec![tile(1, 32)], ..Default::default() };
        cache.plan(&mut other, &[], true);
        cache.plan(&mut f, &[], true);
        assert!(f.tiles[0].render, "drawn over: rendered again");
    }

    /// Sub-texel camera moves leave each cascade's texel grid where it was: the cascade's
    /// light-space origin moves by whole texels only.
    #[test]
    fn cascades_are_texel_snapped() {
        let light = Light::directional(Vec3::new(-0.4, -1.0, -0.3), Vec3::ONE, 1.0);
        let mut scene =
            FrameScene { camera: Camera::default(), lights: vec![light], ambient: Vec3::ZERO, background: Vec3::ZERO };
        let layout = AtlasLayout { tile: 1024, cascades: 4, spots: 0, points: 0, budget: 0, blocks: 0 };
        let bounds = (Vec3::splat(-10.0), Vec3::splat(10.0));
        let viewport = vk::Extent2D { width: 1600, height: 900 };
        let a = frame(&layout, &scene, bounds, viewport);
        scene.camera.position += Vec3::new(0.003, 0.0, 0.002);
        scene.camera.target += Vec3::new(0.003, 0.0, 0.002);
        let b = frame(&layout, &scene, bounds, viewport);
        for c in 0..4 {
            let (ma, mb) = (
                Mat4::from_cols_array_2d(&a.uniforms.from_world[c]),
                Mat4::from_cols_array_2d(&b.uniforms.from_world[c]),
            );
            // The world origin's texel position differs by a whole number of texels.
            let (pa, pb) = (ma.transform_point3(Vec3::ZERO), mb.transform_point3(Vec3::ZERO));
            let shift = (pa.truncate() - pb.truncate()) * 0.5 * layout.tile as f32;
            assert!((shift - shift.round()).abs().max_element() < 1e-2, "cascade {c}: shift {shift}");
            assert_eq!(a.uniforms.texel[c][0], b.uniforms.texel[c][0], "cascade {c} texel size changed");
        }
    }

    fn spot_at(position: Vec3, intensity: f32) -> Light {
        Light {
            kind: LightKind::Spot {
                position,
                direction: Vec3::NEG_Y,
                attenuation: crate::scene::Attenuation::default(),
                radius: Some(5.0),
                inner_deg: 20.0,
                outer_deg: 30.0,
                exponent: None,
            },
            color: Vec3::ONE,
            intensity,
            shadows: true,
        }
    }

    /// The budget's rule: a near light outranks a far one of the same intensity, a far one
    /// bright enough outranks it, lights outside the view or opted out are never picked.
    #[test]
    fn budget_ranks_by_screen_contribution() {
        let camera = Camera { position: Vec3::new(0.0, 2.0, 10.0), target: Vec3::ZERO, ..Default::default() };
        let layout = AtlasLayout { tile: 256, cascades: 0, spots: 4, points: 0, budget: 1, blocks: 1 };
        let near = spot_at(Vec3::new(0.0, 2.0, 2.0), 4.0);
        let far = spot_at(Vec3::new(0.0, 2.0, -30.0), 4.0);
        assert_eq!(select(&layout, &[far, near], &camera, 1.5), [1]);
        let bright_far = Light { intensity: 400.0, ..far };
        assert_eq!(select(&layout, &[bright_far, near], &camera, 1.5), [0]);
        let behind = spot_at(Vec3::new(0.0, 2.0, 30.0), 100.0);
        assert_eq!(importance(&behind, &camera, 1.5), 0.0);
        let opted_out = Light { shadows: false, ..near };
        assert_eq!(select(&layout, &[opted_out, far], &camera, 1.5), [1]);
        let two = AtlasLayout { budget: 2, ..layout };
        assert_eq!(select(&two, &[far, near, behind], &camera, 1.5), [1, 0]);
    }

    /// A cube face's (or spot light's) caster culling keeps the spheres that reach into its
    /// view volume: in front, beside it within their radius; not behind the light, beside
    /// another face, or beyond the range.
    #[test]
    fn frustum_culling_keeps_what_the_map_sees() {
        let proj = Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, 0.1, 10.0);
        // Looking along +X from (1, 2, 3).
        let eye = Vec3::new(1.0, 2.0, 3.0);
        let cull = Cull::frustum(proj * Mat4::look_to_rh(eye, Vec3::X, Vec3::Y));
        assert!(cull.keeps(eye + Vec3::new(5.0, 0.0, 0.0), 0.5), "in front");
        assert!(cull.keeps(eye + Vec3::new(5.0, 5.4, 0.0), 0.5), "just beside, touching the side plane");
        assert!(!cull.keeps(eye + Vec3::new(5.0, 6.0, 0.0), 0.5), "beside the face");
        assert!(!cull.keeps(eye + Vec3::new(-3.0, 0.0, 0.0), 0.5), "behind the light");
        assert!(!cull.keeps(eye + Vec3::new(11.0, 0.0, 0.0), 0.5), "beyond the range");
        assert!(cull.keeps(eye + Vec3::new(10.3, 0.0, 0.0), 0.5), "reaching into the range");
    }
}
