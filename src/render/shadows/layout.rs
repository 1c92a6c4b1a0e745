//! Where the maps lie in the shadow atlas: its blocks (fixed when the renderer is built)
//! and the packing of each frame's point and spot maps into them.

use super::{MAX_BUDGET, MAX_POINT_SHADOWS, MAX_SPOT_SHADOWS};
use crate::scene::{Light, LightKind};
use crate::settings::{ShadowSettings, MAX_CASCADES};
use ash::vk;

/// Full-size blocks (cascade tiles, or room for point and spot maps) per atlas row.
const ATLAS_COLUMNS: u32 = 4;
/// Cells per side of a block: point and spot maps are whole, power-of-two numbers of cells.
pub(super) const BLOCK_CELLS: u32 = 16;
/// The smallest block a lower render scale shrinks the maps to ([`AtlasLayout::at_render_scale`]).
pub const MIN_LIVE_TILE: u32 = 128;
/// A spot map at full size, in cells per side: one block.
pub(super) const SPOT_CELLS: u32 = BLOCK_CELLS;
/// A cube face at full size: half a block per side.
pub(super) const FACE_CELLS: u32 = BLOCK_CELLS / 2;
/// The blocks of the shadow atlas, fixed when the renderer is built from the scene's lights:
/// rows of [`ATLAS_COLUMNS`] square blocks of `tile` texels, the sun's cascades first (one
/// each), then `blocks` shared by the point and spot maps of each frame ([`pack`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AtlasLayout {
    /// Texels per side of one block this frame: a cascade, or a spot map at full size
    /// (`--shadow-size` at render scale 1; smaller below it: [`AtlasLayout::at_render_scale`]).
    pub tile: u32,
    /// Texels per side of one block as allocated (`--shadow-size`): blocks lie `stride` apart,
    /// and a smaller `tile` uses the top-left corner of each.
    pub stride: u32,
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
pub(super) fn sun(lights: &[Light]) -> Option<(usize, &Light)> {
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
        let tile = settings.size.texels();
        (cascades + blocks > 0).then_some(AtlasLayout { tile, stride: tile, cascades, spots, points, budget, blocks })
    }

    /// The layout of a frame rendered at `scale` of the output per side: the maps shrink with
    /// the pixels, a halving of `tile` per halving of the side (rounded in log2), never below
    /// [`MIN_LIVE_TILE`] texels; the blocks stay where the allocation put them, so a scale
    /// change reallocates nothing. Scale 1 is this layout.
    pub fn at_render_scale(&self, scale: f32) -> AtlasLayout {
        let halvings = if scale > 0.0 && scale < 1.0 { (1.0 / scale).log2().round() as u32 } else { 0 };
        let tile = (self.stride >> halvings.min(16)).max(MIN_LIVE_TILE).min(self.stride);
        AtlasLayout { tile, ..*self }
    }

    /// Point and spot lights that may have a map in one frame: the budget.
    pub fn budget(&self) -> u32 {
        self.budget
    }

    pub fn tiles(&self) -> u32 {
        self.first_face() + 6 * self.points
    }

    /// The first cube face's tile index (after the cascades and the spot lights).
    pub(super) fn first_face(&self) -> u32 {
        self.cascades + self.spots
    }

    /// Texels per side of one cell of the point and spot blocks.
    pub(super) fn cell(&self) -> u32 {
        (self.tile / BLOCK_CELLS).max(1)
    }

    /// The atlas size: rows of [`ATLAS_COLUMNS`] blocks.
    pub fn extent(&self) -> vk::Extent2D {
        let n = self.cascades + self.blocks;
        vk::Extent2D {
            width: (n.min(ATLAS_COLUMNS) * self.stride).max(1),
            height: (n.div_ceil(ATLAS_COLUMNS) * self.stride).max(1),
        }
    }

    /// Block `b` (cascades first) in atlas texels: this frame's `tile` at the block's corner.
    pub fn block(&self, b: u32) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D {
                x: ((b % ATLAS_COLUMNS) * self.stride) as i32,
                y: ((b / ATLAS_COLUMNS) * self.stride) as i32,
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
