//! The tile cache: which tiles of the persistent atlas still hold this frame's maps.

use super::ShadowFrame;
use crate::render::scene_gpu::Draw;
use ash::vk;

/// What each atlas tile holds, across frames: the world → light-clip matrix it was last
/// rendered with and where. The atlas persists (the shadow pass loads it and clears only the
/// tiles it renders), so a tile whose matrix and place are unchanged keeps its map: a light
/// that did not move (a spot or point light) and kept its map size, or a cascade whose
/// fitted, texel-snapped box did not move. The casters never move (a renderer's meshes and
/// transforms are fixed when it is built), so that is the whole key; a tile another map was
/// rendered over since is forgotten. Frames run in the order they are prepared, on one queue.
/// What a tile was rendered with: its world → light-clip matrix and its rectangle.
type TileKey = ([[f32; 4]; 4], [i32; 4]);

#[derive(Debug, Default)]
pub struct TileCache {
    held: Vec<Option<TileKey>>,
}

pub(super) fn rect_key(r: vk::Rect2D) -> [i32; 4] {
    [r.offset.x, r.offset.y, r.extent.width as i32, r.extent.height as i32]
}

pub(super) fn overlap(a: [i32; 4], b: [i32; 4]) -> bool {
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
