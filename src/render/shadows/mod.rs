//! Shadow maps (DESIGN.md §8), the CPU side; the depth-only pass that renders the maps is
//! `passes/shadow.rs`. One file per concern: [`layout`] (where the maps lie in the atlas),
//! [`atlas`] (the GPU image), [`cull`] (casters per tile), [`cache`] (tiles kept across
//! frames), [`cascades`] (the sun), [`select`] (the budget); this file puts a frame's tiles
//! together ([`frame`], mirrored by `shaders/common/shadows.glsl`).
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

mod atlas;
mod cache;
mod cascades;
mod cull;
mod layout;
mod select;

pub use atlas::ShadowAtlas;
pub use cache::TileCache;
pub use cascades::{practical_splits, scene_bounds, BLEND_BAND, SPLIT_LAMBDA};
pub use cull::Cull;
pub use layout::{pack, AtlasLayout};
pub use select::{importance, select};

use super::lights::FrameScene;
use crate::scene::Camera;
use crate::scene::LightKind;
use crate::settings::MAX_CASCADES;
pub use crate::settings::{MAX_BUDGET, MAX_POINT_SHADOWS, MAX_SPOT_SHADOWS};
use ash::vk;
use cascades::{corners, ortho_tile, slice_sphere, up_for};
use glam::{Mat4, Vec3};
use layout::sun;
use select::sized_maps;

/// Tiles of the atlas at most: the sun's cascades, the spot lights, six faces per point light.
pub const MAX_TILES: usize = MAX_CASCADES as usize + MAX_SPOT_SHADOWS + 6 * MAX_POINT_SHADOWS;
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

/// A frame's shadows: the uniform block, the tiles to render, and each light's tile.
#[derive(Clone, Debug, Default)]
pub struct ShadowFrame {
    pub uniforms: ShadowUniforms,
    pub tiles: Vec<TileFrame>,
    /// Per scene light: its first tile, or −1 (no shadow).
    pub light_tile: Vec<i32>,
}

/// One tile's map: where it lies in the atlas and how the casters project into it.
struct TileMap {
    index: u32,
    rect: vk::Rect2D,
    from_world: Mat4,
    /// `ShadowUniforms::texel`.
    texel: [f32; 4],
    cull: Cull,
}

impl TileMap {
    /// A perspective map (a spot light, a cube face) of `texel` per unit of distance.
    fn perspective(index: u32, rect: vk::Rect2D, from_world: Mat4, texel: f32) -> TileMap {
        TileMap { index, rect, from_world, texel: [texel, 1.0, 0.0, 0.0], cull: Cull::frustum(from_world) }
    }
}

/// The shadows of a frame of `scene` at `viewport` pixels, for the atlas `layout`; `bounds`
/// are the scene's mesh bounds.
pub fn frame(layout: &AtlasLayout, scene: &FrameScene, bounds: (Vec3, Vec3), viewport: vk::Extent2D) -> ShadowFrame {
    let aspect = viewport.width as f32 / viewport.height.max(1) as f32;
    let atlas = layout.extent();
    let mut f = ShadowFrame { light_tile: vec![-1; scene.lights.len()], ..Default::default() };
    f.uniforms.params = [0.0, BLEND_BAND, 1.0 / atlas.width as f32, 1.0 / atlas.height as f32];
    f.uniforms.splits = [f32::MAX; 4];
    let mut maps = Vec::new();
    if let Some((i, LightKind::Directional { direction })) =
        sun(&scene.lights).filter(|(_, l)| l.shadows && layout.cascades > 0).map(|(i, l)| (i, l.kind))
    {
        let splits = sun_cascades(layout, &scene.camera, aspect, direction, bounds, &mut maps);
        f.uniforms.splits[..splits.len()].copy_from_slice(&splits);
        f.uniforms.params[0] = splits.len() as f32;
        f.light_tile[i] = 0;
    }
    light_maps(layout, scene, aspect, viewport.height, &mut maps, &mut f.light_tile);
    let inv_view = scene.camera.view().inverse();
    for m in maps {
        let (u, i, r) = (&mut f.uniforms, m.index as usize, m.rect);
        u.from_world[i] = m.from_world.to_cols_array_2d();
        u.from_view[i] = (m.from_world * inv_view).to_cols_array_2d();
        u.texel[i] = m.texel;
        u.rect[i] = [
            r.offset.x as f32 / atlas.width as f32,
            r.offset.y as f32 / atlas.height as f32,
            r.extent.width as f32 / atlas.width as f32,
            r.extent.height as f32 / atlas.height as f32,
        ];
        f.tiles.push(TileFrame { index: m.index, rect: r, cull: m.cull, render: true, draws: Vec::new() });
    }
    f
}

/// The sun's cascade maps (tiles `0..layout.cascades`), appended to `maps`; returns the
/// view-space far distance of each cascade.
fn sun_cascades(
    layout: &AtlasLayout,
    camera: &Camera,
    aspect: f32,
    direction: Vec3,
    bounds: (Vec3, Vec3),
    maps: &mut Vec<TileMap>,
) -> Vec<f32> {
    let view = camera.view();
    let inv_view = view.inverse();
    // The view range that has geometry.
    let depths = corners(bounds).map(|p| -view.transform_point3(p).z);
    let near = camera.near;
    let far = depths.iter().copied().fold(near * 2.0, f32::max);
    let tan_y = (camera.fov_y_deg.to_radians() * 0.5).tan();
    let k2 = tan_y * tan_y * (1.0 + aspect * aspect);
    let scene_centre = (bounds.0 + bounds.1) * 0.5;
    let scene_radius = (bounds.1 - bounds.0).length() * 0.5;
    let splits = practical_splits(near, far, layout.cascades);
    let mut from = near;
    for (c, &to) in splits.iter().enumerate() {
        let (zc, r) = slice_sphere(from, to, k2);
        let (centre, r) = if scene_radius < r {
            (scene_centre, scene_radius)
        } else {
            (inv_view.transform_point3(Vec3::new(0.0, 0.0, -zc)), r)
        };
        let (from_world, texel, cull) = ortho_tile(centre, r, direction, layout.tile, bounds);
        let (index, rect) = (c as u32, layout.block(c as u32));
        maps.push(TileMap { index, rect, from_world, texel: [texel, 0.0, 0.0, 0.0], cull });
        from = to;
    }
    splits
}

/// The maps of the point and spot lights [`select::sized_maps`] picks, appended to `maps`,
/// with each light's first tile in `light_tile`.
fn light_maps(
    layout: &AtlasLayout,
    scene: &FrameScene,
    aspect: f32,
    height: u32,
    maps: &mut Vec<TileMap>,
    light_tile: &mut [i32],
) {
    let (chosen, rects) = sized_maps(layout, &scene.lights, &scene.camera, aspect, height);
    let mut rects = rects.into_iter();
    let (mut next_spot, mut next_face) = (layout.cascades, layout.first_face());
    for &i in &chosen {
        let l = &scene.lights[i];
        let range = l.range();
        let near = (range * 0.01).max(0.02);
        match l.kind {
            LightKind::Spot { position, direction, outer_deg, .. } => {
                let rect = rects.next().expect("a rect per map");
                let half = (outer_deg.clamp(0.1, 89.0) + SPOT_MARGIN_DEG).min(85.0).to_radians();
                let proj = Mat4::perspective_rh(2.0 * half, 1.0, near, range.max(near * 2.0));
                let light_view = Mat4::look_to_rh(position, direction, up_for(direction));
                let texel = 2.0 * half.tan() / rect.extent.width as f32;
                maps.push(TileMap::perspective(next_spot, rect, proj * light_view, texel));
                light_tile[i] = next_spot as i32;
                next_spot += 1;
            }
            // Six perspective faces, each a little wider than 90° so that the PCF kernel of a
            // pixel whose major axis picks the face stays on the face (no seams).
            LightKind::Point { position, .. } => {
                for (k, (axis, up)) in CUBE_FACES.iter().enumerate() {
                    let rect = rects.next().expect("a rect per map");
                    let size = rect.extent.width;
                    let tan_half = 1.0 + 8.0 / size as f32;
                    let proj = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, near, range.max(near * 2.0));
                    let texel = 2.0 * tan_half / size as f32;
                    let m = proj * Mat4::look_to_rh(position, *axis, *up);
                    maps.push(TileMap::perspective(next_face + k as u32, rect, m, texel));
                }
                light_tile[i] = next_face as i32;
                next_face += 6;
            }
            LightKind::Directional { .. } => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::cache::{overlap, rect_key};
    use super::layout::{BLOCK_CELLS, FACE_CELLS};
    use super::select::screen_halvings;
    use super::*;
    use crate::scene::Light;
    use crate::settings::{ShadowSettings, ShadowSize};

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
        let settings = ShadowSettings { enabled: true, size: ShadowSize::Texels(512), ..Default::default() };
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

    /// A lower render scale shrinks the maps in their blocks (a halving per halving of the
    /// side, rounded in log2, at least 128 texels) and moves no block: the atlas's size and the
    /// blocks' corners stay those of the allocation; the cascades and the point and spot maps
    /// of a frame at that scale lie inside the top-left corner of their blocks.
    #[test]
    fn render_scale_shrinks_the_maps_in_their_blocks() {
        let settings = ShadowSettings { enabled: true, size: ShadowSize::Texels(2048), ..Default::default() };
        let sun = Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0);
        let l = AtlasLayout::for_scene(&settings, &[sun, spot_at(Vec3::new(0.0, 3.0, -4.0), 1.0)]).expect("a layout");
        let tiles: Vec<u32> = [1.0, 0.75, 0.7, 0.5, 0.35, 0.25].iter().map(|&s| l.at_render_scale(s).tile).collect();
        // log2(1 / s): 0, 0.42, 0.51, 1, 1.51, 2.
        assert_eq!(tiles, [2048, 2048, 1024, 1024, 512, 512]);
        let small = AtlasLayout { stride: 256, tile: 256, ..l };
        assert_eq!(small.at_render_scale(0.25).tile, 128, "never below 128 texels");
        let q = l.at_render_scale(0.25);
        assert_eq!(q.extent(), l.extent());
        assert_eq!(q.block(5).offset, l.block(5).offset);
        assert_eq!(q.block(5).extent, vk::Extent2D { width: 512, height: 512 });
        let (scene, _) = sun_down_the_axis(4);
        let scene = FrameScene { lights: vec![sun, spot_at(Vec3::new(0.0, 3.0, -4.0), 1.0)], ..scene };
        let f = frame(&q, &scene, (Vec3::splat(-5.0), Vec3::splat(5.0)), vk::Extent2D { width: 320, height: 180 });
        let indices: Vec<u32> = f.tiles.iter().map(|t| t.index).collect();
        assert_eq!(indices, [0, 1, 2, 3, 4], "four cascades and the spot map");
        for t in &f.tiles {
            let b = (t.rect.offset.x as u32 / 2048, t.rect.offset.y as u32 / 2048);
            let corner = (b.0 * 2048, b.1 * 2048);
            let end = (t.rect.offset.x as u32 + t.rect.extent.width, t.rect.offset.y as u32 + t.rect.extent.height);
            assert!(end.0 <= corner.0 + 512 && end.1 <= corner.1 + 512, "tile {}: {:?}", t.index, t.rect);
        }
    }

    /// The blocks for the point and spot maps hold the budget's worst mix at full size (a
    /// spot: one block, a point light's six half-block faces: one and a half), at most a
    /// row of four; tiles number the cascades, then spots, then six faces per point light.
    #[test]
    fn layout_blocks_hold_the_budget_s_worst_mix() {
        let sun = Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0);
        let point = Light { shadows: true, ..Light::point(Vec3::ZERO, Vec3::ONE, 1.0, Default::default()) };
        let spot = spot_at(Vec3::ZERO, 1.0);
        let layout = |budget: u32, lights: &[Light]| {
            let settings =
                ShadowSettings { enabled: true, budget, size: ShadowSize::Texels(256), ..Default::default() };
            AtlasLayout::for_scene(&settings, lights)
        };
        // Spots only: a block each, up to the budget.
        let l = layout(4, &[spot; 4]).expect("spots");
        assert_eq!((l.spots, l.points, l.blocks, l.budget()), (4, 0, 4, 4));
        let l = layout(3, &[spot; 4]).expect("spots");
        assert_eq!((l.spots, l.blocks, l.budget()), (3, 2 * 3 / 2, 3));
        // One spot and four points under a budget of two: the worst mix is two points (three
        // blocks), not a spot and a point (two and a half, rounded up to three as well), and
        // never more points than the budget.
        let l = layout(2, &[spot, point, point, point, point]).expect("mixed");
        assert_eq!((l.spots, l.points, l.blocks, l.budget()), (1, 2, 3, 2));
        assert_eq!(l.tiles(), 1 + 6 * 2);
        assert_eq!(l.first_face(), 1);
        // With the sun: its cascades come first.
        let l = layout(4, &[sun, spot, spot, point, point, point]).expect("all kinds");
        assert_eq!((l.cascades, l.spots, l.points), (4, 2, 3));
        assert_eq!((l.first_face(), l.tiles()), (4 + 2, 4 + 2 + 6 * 3));
        // A sun that casts no shadow has no cascades; nothing left to shadow: no atlas.
        let dark_sun = Light { shadows: false, ..sun };
        assert_eq!(layout(4, &[dark_sun, spot]).expect("the spot").cascades, 0);
        assert_eq!(layout(4, &[dark_sun]), None);
        assert_eq!(layout(0, &[point, spot]), None, "a budget of 0 shadows no point or spot light");
        // Blocks in rows of four, 256 texels each.
        for (b, x, y) in [(0, 0, 0), (3, 768, 0), (4, 0, 256), (6, 512, 256), (9, 256, 512)] {
            assert_eq!(l.block(b).offset, vk::Offset2D { x, y }, "block {b}");
            assert_eq!(l.block(b).extent, vk::Extent2D { width: 256, height: 256 });
        }
        // A cube face is half a block per side, so a block holds four faces.
        assert_eq!(FACE_CELLS * 2, BLOCK_CELLS);
    }

    /// Largest first along the Z-order curve: power-of-two squares of any mix fill the
    /// blocks without overlap, inside the blocks, and a mix that does not fit is refused.
    #[test]
    fn packing_fills_blocks_without_overlap() {
        let layout = AtlasLayout { tile: 512, stride: 512, cascades: 3, spots: 4, points: 4, budget: 8, blocks: 2 };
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
        let layout = AtlasLayout { tile: 1024, stride: 1024, cascades: 4, spots: 0, points: 0, budget: 0, blocks: 0 };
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
        let layout = AtlasLayout { tile: 256, stride: 256, cascades: 0, spots: 4, points: 0, budget: 1, blocks: 1 };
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

    /// A point light whose range is `radius`, shadowed.
    fn point_at(position: Vec3, radius: f32) -> Light {
        Light {
            kind: LightKind::Point { position, attenuation: Default::default(), radius: Some(radius) },
            color: Vec3::ONE,
            intensity: 1.0,
            shadows: true,
        }
    }

    /// Where `m` (world → clip) puts `p`, after the perspective divide.
    fn ndc(m: [[f32; 4]; 4], p: Vec3) -> Vec3 {
        Mat4::from_cols_array_2d(&m).project_point3(p)
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-4
    }

    /// A camera at the origin looking down −Z (tan(fov/2) = 0.5, near 1), a sun straight
    /// down, and an atlas of `cascades` 512-texel cascades and no other maps.
    fn sun_down_the_axis(cascades: u32) -> (FrameScene, AtlasLayout) {
        let camera = Camera {
            position: Vec3::ZERO,
            target: Vec3::NEG_Z,
            up: Vec3::Y,
            fov_y_deg: 2.0 * 0.5f32.atan().to_degrees(),
            near: 1.0,
        };
        let sun = Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0);
        let scene = FrameScene { camera, lights: vec![sun], ambient: Vec3::ZERO, background: Vec3::ZERO };
        let layout = AtlasLayout { tile: 512, stride: 512, cascades, spots: 0, points: 0, budget: 0, blocks: 0 };
        (scene, layout)
    }

    /// The sun's two cascades by hand. The camera sits at the origin looking down −Z (its
    /// view is the identity), tan(half fov y) = 0.5, aspect 200/100 = 2, near 1: k2 =
    /// 0.5² × (1 + 2²) = 1.25. The scene box (−10, −10, −20)..(10, 10, −4) has its farthest
    /// corner 20 deep, its centre at (0, 0, −12) and radius √(20² + 20² + 16²)/2 = 16.2481.
    /// Splits of 1..20 (λ 0.75): 0.75 × √20 + 0.25 × 10.5 = 5.979102, then 20.
    /// Cascade 0 (1..5.979102): zc = min(6.979102 × 0.5 × 2.25, 5.979102) = 5.979102,
    /// r = √(1.25 × 5.979102²) = 6.684839 < 16.2481: the slice's sphere, centred 5.979102
    /// down the view axis; rounded up to 1/64: 6.6875, a texel 2 × 6.6875 / 512 = 0.026123.
    /// Cascade 1 (5.979102..20): zc = 20, r = √(1.25 × 400) = 22.36068 > 16.2481: the
    /// scene's sphere instead, 16.25 rounded, a texel 32.5 / 512 = 0.063477.
    #[test]
    fn sun_cascades_by_hand() {
        let (scene, layout) = sun_down_the_axis(2);
        let bounds = (Vec3::new(-10.0, -10.0, -20.0), Vec3::new(10.0, 10.0, -4.0));
        let f = frame(&layout, &scene, bounds, vk::Extent2D { width: 200, height: 100 });
        let u = &f.uniforms;
        assert_eq!(f.light_tile, [0]);
        assert!(close(u.splits[0], 5.979_102) && close(u.splits[1], 20.0), "{:?}", u.splits);
        assert_eq!(&u.splits[2..], [f32::MAX; 2]);
        // Two cascades; the atlas is two 512 blocks side by side: 1024 × 512.
        assert_eq!(u.params, [2.0, BLEND_BAND, 1.0 / 1024.0, 1.0 / 512.0]);
        assert!(close(u.texel[0][0], 0.026_123) && close(u.texel[1][0], 0.063_477), "{:?}", &u.texel[..2]);
        assert_eq!((u.texel[0][1], u.texel[1][1]), (0.0, 0.0), "orthographic");
        assert_eq!(u.rect[..2], [[0.0, 0.0, 0.5, 1.0], [0.5, 0.0, 0.5, 1.0]]);
        // Each map is centred on its sphere, to within the snapping: a texel over the
        // radius, 2 / 512 of the map's half-width.
        for (c, centre) in [(0, Vec3::new(0.0, 0.0, -5.979_102)), (1, Vec3::new(0.0, 0.0, -12.0))] {
            let p = ndc(u.from_world[c], centre);
            assert!(p.x.abs().max(p.y.abs()) <= 2.0 / 512.0 + 1e-5, "cascade {c}: centre at {p}");
        }
        let tiles: Vec<(u32, bool)> = f.tiles.iter().map(|t| (t.index, t.render)).collect();
        assert_eq!(tiles, [(0, true), (1, true)]);
    }

    /// No cascades when the layout has none or the sun casts no shadow: the sun keeps no
    /// tile, the uniforms say 0 cascades and every split is open.
    #[test]
    fn a_sun_without_cascades_has_no_tile() {
        let sun = Light::directional(Vec3::NEG_Y, Vec3::ONE, 1.0);
        let spot = spot_at(Vec3::new(0.0, 2.0, 0.0), 1.0);
        let bounds = (Vec3::splat(-10.0), Vec3::splat(10.0));
        let viewport = vk::Extent2D { width: 160, height: 90 };
        let no_cascades =
            AtlasLayout { tile: 512, stride: 512, cascades: 0, spots: 1, points: 0, budget: 1, blocks: 1 };
        let dark_sun = Light { shadows: false, ..sun };
        let two = AtlasLayout { tile: 512, stride: 512, cascades: 2, spots: 0, points: 0, budget: 0, blocks: 0 };
        for (layout, lights, light_tile) in
            [(no_cascades, vec![sun, spot], vec![-1, 0]), (two, vec![dark_sun], vec![-1])]
        {
            let scene = FrameScene { camera: Camera::default(), lights, ambient: Vec3::ZERO, background: Vec3::ZERO };
            let f = frame(&layout, &scene, bounds, viewport);
            assert_eq!(f.light_tile, light_tile, "{layout:?}");
            assert_eq!((f.uniforms.params[0], f.uniforms.splits), (0.0, [f32::MAX; 4]), "{layout:?}");
            assert!(f.tiles.iter().all(|t| t.index >= layout.cascades), "{layout:?}");
        }
    }

    /// The spot and point maps of a frame, checked against their definitions: a spot map
    /// looks down the light's axis with a half-angle of outer cone + 2° (30° + 2°), from
    /// near = max(range / 100, 0.02) to the range; a cube face k looks along `CUBE_FACES[k]`
    /// with tan(half-angle) = 1 + 8 / its size; texels are 2 tan(half-angle) / size per unit
    /// of distance. Tiles: 4 cascades, then the 2 spots (4, 5), then 6 faces per point
    /// light (6.., 12..); the atlas is two rows of four 512 blocks, 2048 × 1024.
    #[test]
    fn spot_and_point_maps_follow_their_lights() {
        let settings = ShadowSettings { enabled: true, size: ShadowSize::Texels(512), budget: 4, ..Default::default() };
        let sun = Light::directional(Vec3::new(-0.3, -1.0, -0.2), Vec3::ONE, 1.0);
        let lights = vec![
            sun,
            spot_at(Vec3::new(-1.0, 2.0, 0.0), 1.0),
            spot_at(Vec3::new(1.0, 2.0, 0.0), 1.0),
            point_at(Vec3::new(-1.0, 1.0, -1.0), 3.0),
            point_at(Vec3::new(1.0, 1.0, -1.0), 3.0),
            Light { shadows: false, ..point_at(Vec3::ZERO, 3.0) },
        ];
        let layout = AtlasLayout::for_scene(&settings, &lights).expect("a layout");
        assert_eq!(layout.extent(), vk::Extent2D { width: 2048, height: 1024 });
        let scene = FrameScene { camera: Camera::default(), lights, ambient: Vec3::ZERO, background: Vec3::ZERO };
        let f = frame(&layout, &scene, (Vec3::splat(-5.0), Vec3::splat(5.0)), vk::Extent2D { width: 300, height: 200 });
        let u = &f.uniforms;
        let (lt, spot_tiles, point_tiles) =
            (&f.light_tile, [f.light_tile[1], f.light_tile[2]], [f.light_tile[3], f.light_tile[4]]);
        assert_eq!((lt[0], lt[5]), (0, -1), "{lt:?}");
        assert!(spot_tiles == [4, 5] || spot_tiles == [5, 4], "{lt:?}");
        assert!(point_tiles == [6, 12] || point_tiles == [12, 6], "{lt:?}");
        let mut indices: Vec<u32> = f.tiles.iter().map(|t| t.index).collect();
        indices.sort_unstable();
        assert_eq!(indices, (0..18).collect::<Vec<u32>>());
        let view = scene.camera.view();
        for t in &f.tiles {
            let (i, r) = (t.index as usize, t.rect);
            assert_eq!(
                u.rect[i],
                [
                    r.offset.x as f32 / 2048.0,
                    r.offset.y as f32 / 1024.0,
                    r.extent.width as f32 / 2048.0,
                    r.extent.height as f32 / 1024.0
                ],
                "tile {i}"
            );
            if i >= 4 {
                assert!(r.offset.y >= 512, "tile {i}: the point and spot blocks are the second row");
            }
            // from_view is from_world after the camera's inverse view.
            let p = Vec3::new(0.3, 1.2, -0.7);
            let (a, b) = (ndc(u.from_view[i], view.transform_point3(p)), ndc(u.from_world[i], p));
            assert!((a - b).abs().max_element() < 1e-3, "tile {i}: {a} != {b}");
        }
        let size = |i: usize| f.tiles.iter().find(|t| t.index as usize == i).expect("a tile").rect.extent.width as f32;
        let tan32 = 32f32.to_radians().tan();
        for (k, &tile) in spot_tiles.iter().enumerate() {
            let (i, p) = (tile as usize, scene.lights[1 + k].kind);
            let LightKind::Spot { position, .. } = p else { unreachable!() };
            assert!(close(u.texel[i][0] * size(i), 2.0 * tan32) && u.texel[i][1] == 1.0, "spot {k}: {:?}", u.texel[i]);
            let down = |d: f32| ndc(u.from_world[i], position + Vec3::NEG_Y * d);
            assert!(down(2.0).truncate().abs().max_element() < 1e-4, "spot {k}: the axis at the centre");
            // near = max(5 / 100, 0.02) = 0.05 at depth 0, the range 5 at depth 1.
            assert!(close(down(0.05).z, 0.0) && close(down(5.0).z, 1.0), "spot {k}: {} {}", down(0.05), down(5.0));
            // The map's edge: 32° off the axis (along X, which is not the up vector Z).
            let edge = ndc(u.from_world[i], position + 2.0 * (Vec3::NEG_Y + tan32 * Vec3::X));
            assert!(close(edge.x.abs().max(edge.y.abs()), 1.0), "spot {k}: edge at {edge}");
        }
        for (k, &first) in point_tiles.iter().enumerate() {
            let LightKind::Point { position, .. } = scene.lights[3 + k].kind else { unreachable!() };
            for (face, (axis, up)) in CUBE_FACES.iter().enumerate() {
                let i = first as usize + face;
                let tan_half = 1.0 + 8.0 / size(i);
                assert!(
                    close(u.texel[i][0] * size(i), 2.0 * tan_half) && u.texel[i][1] == 1.0,
                    "point {k} face {face}"
                );
                let along = |d: f32| ndc(u.from_world[i], position + *axis * d);
                assert!(along(1.5).truncate().abs().max_element() < 1e-4, "point {k} face {face}: the axis");
                // near = max(3 / 100, 0.02) = 0.03, far = the range 3.
                assert!(close(along(0.03).z, 0.0) && close(along(3.0).z, 1.0), "point {k} face {face}");
                let edge = ndc(u.from_world[i], position + 1.5 * (*axis + tan_half * *up));
                assert!(close(edge.y.abs(), 1.0) && edge.x.abs() < 1e-4, "point {k} face {face}: edge {edge}");
            }
        }
    }

    /// A light whose range is under twice its near plane (0.02 at least) gets a far plane of
    /// twice the near one: range 0.03, near 0.02, far 0.04.
    #[test]
    fn a_tiny_light_s_map_reaches_twice_its_near_plane() {
        let settings = ShadowSettings { enabled: true, size: ShadowSize::Texels(512), budget: 2, ..Default::default() };
        let spot = Light {
            kind: LightKind::Spot {
                position: Vec3::new(-0.5, 0.0, 0.0),
                direction: Vec3::NEG_Y,
                attenuation: Default::default(),
                radius: Some(0.03),
                inner_deg: 20.0,
                outer_deg: 30.0,
                exponent: None,
            },
            ..spot_at(Vec3::ZERO, 1.0)
        };
        let point = point_at(Vec3::new(0.5, 0.0, 0.0), 0.03);
        let lights = vec![spot, point];
        let layout = AtlasLayout::for_scene(&settings, &lights).expect("a layout");
        let scene = FrameScene { camera: Camera::default(), lights, ambient: Vec3::ZERO, background: Vec3::ZERO };
        let f = frame(&layout, &scene, (Vec3::splat(-1.0), Vec3::splat(1.0)), vk::Extent2D { width: 64, height: 64 });
        assert_eq!(f.light_tile, [0, 1]);
        let depth = |i: usize, p: Vec3| ndc(f.uniforms.from_world[i], p).z;
        let (s, p) = (Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0));
        assert!(close(depth(0, s + Vec3::NEG_Y * 0.02), 0.0) && close(depth(0, s + Vec3::NEG_Y * 0.04), 1.0));
        assert!(close(depth(1, p + Vec3::X * 0.02), 0.0) && close(depth(1, p + Vec3::X * 0.04), 1.0));
    }

    /// The uniform block's tile arrays have as many entries as `shaders/common/shadows.glsl`
    /// declares: 4 cascades + 4 spot maps + 6 faces × 4 point lights = 32.
    #[test]
    fn the_tile_count_mirrors_the_shader() {
        assert_eq!(MAX_TILES, 32);
        let glsl = include_str!("../../../shaders/common/shadows.glsl");
        assert!(glsl.contains("#define SHADOW_TILES 32"), "shadows.glsl disagrees");
    }

    /// A scene that ends before twice the near plane still gets a cascade range of
    /// near..2 × near. Camera at the origin looking down −Z, near 1, tan(half fov y) = 0.5,
    /// aspect 300/100 = 3: k2 = 0.5² × (1 + 3²) = 2.5. The box (−10, −10, −1.5)..(10, 10,
    /// −0.5) is at most 1.5 deep, so far = 2 and one cascade splits at 2. Its slice 1..2:
    /// zc = min(3 × 0.5 × 3.5, 2) = 2, r = max(√(2.5 × 4), √(2.5 + 1)) = √10 = 3.162278,
    /// under the scene's √(20² + 20² + 1²)/2 = 14.151; rounded up to 1/64: 203/64 = 3.171875,
    /// a texel 2 × 3.171875 / 512 = 0.012390.
    #[test]
    fn a_shallow_scene_s_cascade_reaches_twice_the_near_plane() {
        let (scene, layout) = sun_down_the_axis(1);
        let bounds = (Vec3::new(-10.0, -10.0, -1.5), Vec3::new(10.0, 10.0, -0.5));
        let f = frame(&layout, &scene, bounds, vk::Extent2D { width: 300, height: 100 });
        assert!(close(f.uniforms.splits[0], 2.0), "{:?}", f.uniforms.splits);
        assert!(close(f.uniforms.texel[0][0], 0.012_390), "{:?}", f.uniforms.texel[0]);
    }
}
