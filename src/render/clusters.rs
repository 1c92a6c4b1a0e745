//! Clustered light lists (DESIGN.md §10): point and spot lights binned on the CPU into a 3D
//! grid of clusters, square screen tiles × exponential view-depth slices, before the render
//! pass. The lighting subpass of `--light-volumes clustered` and the translucent surfaces
//! (forward+) find their pixel's cluster and loop over its list.
//!
//! * Slices: slice `k` holds view depths `near · e^(k / scale) .. near · e^((k + 1) / scale)`,
//!   `scale = slices / ln(far / near)`, `far` the farthest reach of any light (nothing is lit
//!   beyond it), `near` where the exponential slicing starts ([`FIRST_SLICE`], not the
//!   camera's near plane); slice 0 also holds every nearer depth. The shader computes
//!   `max(floor(ln(depth / near) · scale), 0)` — the same formula.
//! * Binning runs one slice per rayon task: each light whose depth range meets the slice
//!   projects its bounding box (clipped to the slice) to a tile rectangle; each cluster of the
//!   rectangle keeps the light if its range sphere meets the cluster's view-space box and, for
//!   a spot light, its cone meets the box's bounding sphere. Every test is conservative (boxes
//!   grown by [`MARGIN`]), so a light is never missed; a cluster may list a light that lights
//!   none of its pixels.
//! * The buffer (`shaders/common/clusters.glsl`): a 48-byte header (grid, depth mapping,
//!   first spot light, extra directional lights), then per cluster `(first, count)` with
//!   `first` counting from the end of the header, then the light indices. Cluster `c = (slice · tiles_y + tile_y) · tiles_x + tile_x`.
//!   Lists keep the light order (ascending indices).

use super::lights::{GpuLight, LIGHT_SPOT};

/// View depth (world units) where the exponential slicing starts: slice 0 runs from it to
/// `near · e^(1 / scale)` and also holds every nearer depth.
pub const FIRST_SLICE: f32 = 1.0;
use crate::settings::ClusterGrid;
use glam::{Mat4, Vec3};
use rayon::prelude::*;

/// Relative growth of every cluster box and light sphere against float round-off between
/// the CPU's and the shader's cluster arithmetic (and fp16 G-buffer positions).
const MARGIN: f32 = 1e-3;

/// Words before the per-cluster `(first, count)` pairs.
pub const HEADER_WORDS: usize = 12;

/// The grid of one frame: its size and the depth → slice mapping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub tiles_x: u32,
    pub tiles_y: u32,
    /// 0: no lists this frame (every cluster empty).
    pub slices: u32,
    pub tile_px: u32,
    pub near: f32,
    /// slices / ln(far / near).
    pub scale: f32,
}

impl Grid {
    /// The grid for `width × height` pixels with lights reaching view depth `far` at most.
    pub fn new(settings: ClusterGrid, width: u32, height: u32, near: f32, far: f32) -> Grid {
        let tile_px = settings.tile_px.max(1);
        let slices = settings.slices.max(1);
        // The exponential slicing starts at `FIRST_SLICE` (or nearer when every light is
        // nearer), slice 0 also holding every depth in front of it: slicing from a near plane
        // of a few centimetres would spend a third of the slices in front of any geometry.
        let first = FIRST_SLICE.min(far * 0.5).max(near);
        let far = far.max(first * 1.01);
        Grid {
            tiles_x: width.div_ceil(tile_px),
            tiles_y: height.div_ceil(tile_px),
            slices,
            tile_px,
            near: first,
            scale: slices as f32 / (far / first).ln(),
        }
    }

    pub fn clusters(&self) -> usize {
        (self.tiles_x * self.tiles_y * self.slices) as usize
    }

    /// The slice of view depth `depth` (> 0), `None` beyond the last one.
    pub fn slice_of(&self, depth: f32) -> Option<u32> {
        let s = ((depth / self.near).ln() * self.scale).floor().max(0.0);
        (s < self.slices as f32).then_some(s as u32)
    }

    /// The cluster of the fragment at `frag` (pixel centre) with view depth `depth`.
    pub fn cluster_of(&self, frag: (f32, f32), depth: f32) -> Option<usize> {
        let s = self.slice_of(depth)?;
        let tx = (frag.0 as u32 / self.tile_px).min(self.tiles_x - 1);
        let ty = (frag.1 as u32 / self.tile_px).min(self.tiles_y - 1);
        Some(((s * self.tiles_y + ty) * self.tiles_x + tx) as usize)
    }

    /// View depths bounding slice `k` (slice 0 also holds everything nearer than `near`).
    fn slice_depths(&self, k: u32) -> (f32, f32) {
        let d = |k: u32| self.near * (k as f32 / self.scale).exp();
        let start = if k == 0 { 0.0 } else { d(k) * (1.0 - MARGIN) };
        (start, d(k + 1) * (1.0 + MARGIN))
    }
}

/// One frame's lists, as binned or as read back from the GPU buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct ClusterLists {
    pub grid: Grid,
    /// Per cluster: (first index into `indices`, count).
    pub cells: Vec<(u32, u32)>,
    pub indices: Vec<u32>,
}

impl ClusterLists {
    /// No lists (a grid of zero slices): what a frame without clustered lighting or
    /// translucent surfaces binds.
    pub fn empty() -> ClusterLists {
        let grid = Grid { tiles_x: 1, tiles_y: 1, slices: 0, tile_px: 1, near: 1.0, scale: 1.0 };
        ClusterLists { grid, cells: Vec::new(), indices: Vec::new() }
    }

    /// The light indices of cluster `c`.
    pub fn list(&self, c: usize) -> &[u32] {
        let (first, count) = self.cells.get(c).copied().unwrap_or_default();
        &self.indices[first as usize..(first + count) as usize]
    }

    /// The words of the GPU buffer; `directional` = (first, count) of the extra directional
    /// lights in the light array, `first_spot` the index of its first spot light (the point
    /// lights come before it: the shader loops over a list's points, then its spots).
    pub fn to_words(&self, directional: (u32, u32), first_spot: u32) -> Vec<u32> {
        let g = &self.grid;
        // `first` counts from the word after the header (the shader's `cluster_light(0)`).
        let base = (2 * self.cells.len()) as u32;
        let mut w = Vec::with_capacity(HEADER_WORDS + base as usize + self.indices.len());
        w.extend([g.tiles_x, g.tiles_y, g.slices, g.tile_px]);
        w.extend([g.near.to_bits(), g.scale.to_bits(), first_spot, 0]);
        w.extend([directional.0, directional.1, 0, 0]);
        w.extend(self.cells.iter().flat_map(|&(first, count)| [base + first, count]));
        w.extend_from_slice(&self.indices);
        w
    }

    /// The lists from the GPU buffer's words (inverse of [`ClusterLists::to_words`]).
    pub fn from_words(w: &[u32]) -> Option<ClusterLists> {
        let h = w.get(..HEADER_WORDS)?;
        let grid = Grid {
            tiles_x: h[0],
            tiles_y: h[1],
            slices: h[2],
            tile_px: h[3],
            near: f32::from_bits(h[4]),
            scale: f32::from_bits(h[5]),
        };
        let n = grid.clusters();
        let base = HEADER_WORDS + 2 * n;
        let pairs = w.get(HEADER_WORDS..base)?;
        let cells: Vec<(u32, u32)> = pairs.chunks(2).map(|p| (p[0].wrapping_sub(2 * n as u32), p[1])).collect();
        let total = cells.iter().map(|&(f, c)| (f + c) as usize).max().unwrap_or(0);
        let indices = w.get(base..base + total)?.to_vec();
        Some(ClusterLists { grid, cells, indices })
    }
}

/// A point or spot light as the binning sees it (view space).
struct Bounds {
    centre: Vec3,
    range: f32,
    /// Spot lights: (axis, cos outer, sin outer).
    cone: Option<(Vec3, f32, f32)>,
}

/// Bins `lights` (the point and spot lights of the GPU array, view space, in array order)
/// for a `width × height` frame with projection `proj` (reverse-Z, near plane `near`).
pub fn bin(
    lights: &[GpuLight],
    proj: &Mat4,
    width: u32,
    height: u32,
    near: f32,
    settings: ClusterGrid,
) -> ClusterLists {
    let bounds = light_bounds(lights);
    let far = bounds.iter().map(|b| -b.centre.z + b.range).fold(near * 2.0, f32::max);
    let grid = Grid::new(settings, width, height, near, far);
    // View-space slopes (x / depth, y / depth) of the tile boundaries: x_view = slope · depth.
    let (px, py) = (proj.x_axis.x, proj.y_axis.y);
    let slope_x: Vec<f32> =
        (0..=grid.tiles_x).map(|t| ((t * grid.tile_px).min(width) as f32 / width as f32 * 2.0 - 1.0) / px).collect();
    let slope_y: Vec<f32> =
        (0..=grid.tiles_y).map(|t| ((t * grid.tile_px).min(height) as f32 / height as f32 * 2.0 - 1.0) / py).collect();
    // Tile of a slope (inverse of the above), clamped to the grid.
    let tile_of = |slope: f32, proj_scale: f32, size: u32, tiles: u32| -> i64 {
        let pixel = (slope * proj_scale + 1.0) * 0.5 * size as f32;
        ((pixel / grid.tile_px as f32).floor() as i64).clamp(0, tiles as i64 - 1)
    };
    let per_tile = (grid.tiles_x * grid.tiles_y) as usize;
    let slices: Vec<(Vec<u32>, Vec<u32>)> = (0..grid.slices)
        .into_par_iter()
        .map(|k| {
            let (d0, d1) = grid.slice_depths(k);
            let mut pairs: Vec<(u32, u32)> = Vec::new();
            for (li, b) in bounds.iter().enumerate() {
                let depth = -b.centre.z;
                let (a0, a1) = ((depth - b.range).max(d0), (depth + b.range).min(d1));
                if a0 > a1 {
                    continue;
                }
                // Tile rectangle of the sphere's box clipped to the slice (all in front of
                // the camera, so the box projects inside its corners' hull).
                let (x0, x1) = (b.centre.x - b.range, b.centre.x + b.range);
                let (y0, y1) = (b.centre.y - b.range, b.centre.y + b.range);
                let sx = [x0 / a0, x0 / a1, x1 / a0, x1 / a1];
                let sy = [y0 / a0, y0 / a1, y1 / a0, y1 / a1];
                let range_of = |s: [f32; 4], scale: f32, size: u32, tiles: u32| {
                    let lo = s.iter().copied().fold(f32::MAX, f32::min);
                    let hi = s.iter().copied().fold(f32::MIN, f32::max);
                    let (t0, t1) = (tile_of(lo, scale, size, tiles), tile_of(hi, scale, size, tiles));
                    (t0.min(t1) as u32, t0.max(t1) as u32)
                };
                let (tx0, tx1) = range_of(sx, px, width, grid.tiles_x);
                let (ty0, ty1) = range_of(sy, py, height, grid.tiles_y);
                for ty in ty0..=ty1 {
                    let (ya, yb) = (slope_y[ty as usize], slope_y[ty as usize + 1]);
                    let (ylo, yhi) = span(ya, yb, d0, d1);
                    for tx in tx0..=tx1 {
                        let (xa, xb) = (slope_x[tx as usize], slope_x[tx as usize + 1]);
                        let (xlo, xhi) = span(xa, xb, d0, d1);
                        let lo = Vec3::new(xlo, ylo, -d1);
                        let hi = Vec3::new(xhi, yhi, -d0);
                        if touches(b, lo, hi) {
                            pairs.push((ty * grid.tiles_x + tx, li as u32));
                        }
                    }
                }
            }
            sort_by_cluster(&pairs, per_tile)
        })
        .collect();
    let mut cells = Vec::with_capacity(grid.clusters());
    let mut indices = Vec::with_capacity(slices.iter().map(|s| s.1.len()).sum());
    for (counts, list) in slices {
        let mut first = indices.len() as u32;
        for n in counts {
            cells.push((first, n));
            first += n;
        }
        indices.extend(list);
    }
    ClusterLists { grid, cells, indices }
}

/// Each light's bounding sphere (its range with the margin) and, for a spot light, its cone.
fn light_bounds(lights: &[GpuLight]) -> Vec<Bounds> {
    lights
        .iter()
        .map(|l| {
            let p = l.position_range;
            let range = p[3] * (1.0 + MARGIN);
            let cone = (l.radiance_type[3] == LIGHT_SPOT).then(|| {
                let d = l.direction_cos_outer;
                let cos = d[3].clamp(-1.0, 1.0);
                (Vec3::new(d[0], d[1], d[2]).normalize(), cos, (1.0 - cos * cos).max(0.0).sqrt())
            });
            Bounds { centre: Vec3::new(p[0], p[1], p[2]), range, cone }
        })
        .collect()
}

/// (cluster, light) pairs sorted by cluster, stably (each list keeps the light order): the
/// light count of each of `clusters` clusters, and the lights cluster after cluster.
fn sort_by_cluster(pairs: &[(u32, u32)], clusters: usize) -> (Vec<u32>, Vec<u32>) {
    let mut counts = vec![0u32; clusters];
    for &(c, _) in pairs {
        counts[c as usize] += 1;
    }
    let mut next: Vec<u32> = counts
        .iter()
        .scan(0u32, |acc, &n| {
            let first = *acc;
            *acc += n;
            Some(first)
        })
        .collect();
    let mut indices = vec![0u32; pairs.len()];
    for &(c, l) in pairs {
        indices[next[c as usize] as usize] = l;
        next[c as usize] += 1;
    }
    (counts, indices)
}

/// View-space extent along one axis of a tile between boundary slopes `a`, `b`, over view
/// depths `d0..d1`, grown by the margin.
fn span(a: f32, b: f32, d0: f32, d1: f32) -> (f32, f32) {
    let v = [a * d0, a * d1, b * d0, b * d1];
    let lo = v.iter().copied().fold(f32::MAX, f32::min);
    let hi = v.iter().copied().fold(f32::MIN, f32::max);
    let pad = (hi - lo).abs() * MARGIN + 1e-5;
    (lo - pad, hi + pad)
}

/// Whether light `b` may reach a point of the box `lo..hi`: its range sphere meets the box
/// and, for a spot light, its cone meets the box's bounding sphere.
fn touches(b: &Bounds, lo: Vec3, hi: Vec3) -> bool {
    let closest = b.centre.clamp(lo, hi);
    if closest.distance_squared(b.centre) > b.range * b.range {
        return false;
    }
    let Some((axis, cos, sin)) = b.cone else { return true };
    let centre = (lo + hi) * 0.5;
    let radius = (hi - lo).length() * 0.5;
    let v = centre - b.centre;
    let along = v.dot(axis);
    let across = (v.length_squared() - along * along).max(0.0).sqrt();
    // Signed distance of the sphere centre from the cone's side (Wronski's test).
    let outside_side = cos * across - along * sin > radius;
    let behind = along < -radius;
    let beyond = along > radius + b.range;
    !(outside_side || behind || beyond)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::lights::{pack_light, LIGHT_POINT};
    use crate::scene::{Attenuation, Camera, Light, LightKind};

    /// A grid of 4 slices from depth 2 with scale 1: slice k holds depths 2·e^k .. 2·e^(k+1)
    /// (slice 0 also everything nearer), by hand.
    fn hand_grid() -> Grid {
        Grid { tiles_x: 3, tiles_y: 2, slices: 4, tile_px: 16, near: 2.0, scale: 1.0 }
    }

    #[test]
    fn slices_and_clusters_by_hand() {
        let g = hand_grid();
        let at = |k: f32| 2.0 * k.exp();
        assert_eq!(g.slice_of(0.5), Some(0), "nearer than the first slice's end");
        assert_eq!(g.slice_of(at(0.5)), Some(0));
        assert_eq!(g.slice_of(at(1.5)), Some(1));
        assert_eq!(g.slice_of(at(3.5)), Some(3));
        assert_eq!(g.slice_of(at(4.5)), None, "beyond the last slice");
        // Tiles: x / 16 and y / 16, clamped to the grid; cluster (slice · 2 + ty) · 3 + tx.
        assert_eq!(g.cluster_of((0.5, 0.5), at(0.5)), Some(0));
        assert_eq!(g.cluster_of((40.5, 20.5), at(1.5)), Some((2 + 1) * 3 + 2));
        assert_eq!(g.cluster_of((1e6, 1e6), at(3.5)), Some((3 * 2 + 1) * 3 + 2), "clamped to the last tile");
        assert_eq!(g.cluster_of((0.5, 0.5), at(4.5)), None);
        assert_eq!(g.clusters(), 3 * 2 * 4);
        // Each slice's bounds hold its depths, grown by the margin and no more.
        for k in 0..4 {
            let (start, end) = g.slice_depths(k);
            let (lo, hi) = (if k == 0 { 0.0 } else { at(k as f32) }, at(k as f32 + 1.0));
            assert!(start <= lo && start >= lo * (1.0 - 2.0 * MARGIN), "slice {k} starts at {start}, not {lo}");
            assert!(end >= hi && end <= hi * (1.0 + 2.0 * MARGIN), "slice {k} ends at {end}, not {hi}");
        }
    }

    fn point(p: Vec3, r: f32) -> Light {
        Light {
            kind: LightKind::Point {
                position: p,
                attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 },
                radius: Some(r),
            },
            color: Vec3::ONE,
            intensity: 1.0,
            shadows: false,
        }
    }

    /// Every cluster that holds a point inside a light's sphere lists the light: points
    /// sampled through each cluster's whole volume (5 x 5 across its tile, 5 depths through
    /// its slice), not only on a depth field, so a tile rectangle or slice range that drops a
    /// cluster the sphere reaches is found; and the lists hold little more than that.
    #[test]
    fn every_cluster_a_sphere_reaches_lists_it() {
        let cam = Camera::default();
        let (w, h) = (96, 64);
        let proj = cam.projection(w as f32 / h as f32);
        let mut seed = 11u32;
        let mut rnd = || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        // View space: in front of the camera, some crossing the screen's edges.
        let lights: Vec<Light> = (0..40)
            .map(|_| point(Vec3::new(rnd() * 10.0 - 5.0, rnd() * 6.0 - 3.0, -0.5 - rnd() * 12.0), 0.3 + rnd() * 2.0))
            .collect();
        let gpu: Vec<GpuLight> = lights.iter().map(|l| pack_light(l, &Mat4::IDENTITY)).collect();
        let lists = bin(&gpu, &proj, w, h, cam.near, ClusterGrid { tile_px: 8, slices: 16 });
        let g = lists.grid;
        let (px, py) = (proj.x_axis.x, proj.y_axis.y);
        let mut reached = 0;
        for k in 0..g.slices {
            let (d0, d1) = (g.near * (k as f32 / g.scale).exp(), g.near * ((k + 1) as f32 / g.scale).exp());
            let d0 = if k == 0 { cam.near } else { d0 };
            for ty in 0..g.tiles_y {
                for tx in 0..g.tiles_x {
                    let c = ((k * g.tiles_y + ty) * g.tiles_x + tx) as usize;
                    let list = lists.list(c);
                    for (li, l) in lights.iter().enumerate() {
                        let LightKind::Point { position, radius: Some(r), .. } = l.kind else { unreachable!() };
                        let inside = (0..125).any(|i| {
                            let (a, b, d) = ((i % 5) as f32 / 4.0, ((i / 5) % 5) as f32 / 4.0, (i / 25) as f32 / 4.0);
                            let x = ((tx as f32 + a) * 8.0).min(w as f32) / w as f32 * 2.0 - 1.0;
                            let y = ((ty as f32 + b) * 8.0).min(h as f32) / h as f32 * 2.0 - 1.0;
                            let depth = d0 + (d1 - d0) * d;
                            Vec3::new(x / px * depth, y / py * depth, -depth).distance(position) < r * 0.999
                        });
                        if inside {
                            reached += 1;
                            assert!(list.contains(&(li as u32)), "cluster ({tx}, {ty}, {k}) misses light {li}");
                        }
                    }
                }
            }
        }
        assert!(reached > 500, "only {reached} cluster-light pairs reached");
        // Conservative, but only by the sphere-box test's slack: 1923 listed against 1693
        // reached here; listing the whole tile rectangle of each sphere would be 2608.
        let listed = lists.indices.len();
        assert!(listed * 10 <= reached * 13, "{listed} entries listed for {reached} reached: the lists are loose");
    }

    /// The slices end where the farthest light's sphere does (nothing beyond it is lit);
    /// without lights the grid spans twice the near plane.
    #[test]
    fn the_slices_reach_the_farthest_light() {
        let cam = Camera::default();
        let view = Mat4::IDENTITY; // lights given in view space
        let proj = cam.projection(1.5);
        let grid = ClusterGrid { tile_px: 16, slices: 8 };
        let end = |g: &Grid| g.near * (g.slices as f32 / g.scale).exp();
        let lights = [point(Vec3::new(0.0, 0.0, -10.0), 2.0), point(Vec3::new(1.0, 0.0, -4.0), 1.0)];
        let gpu: Vec<GpuLight> = lights.iter().map(|l| pack_light(l, &view)).collect();
        let g = bin(&gpu, &proj, 96, 64, 0.1, grid).grid;
        assert!((end(&g) - 12.0).abs() < 12e-3, "last slice ends at {}, the far light at 12", end(&g));
        assert_eq!(g.near, FIRST_SLICE);
        let g = bin(&[], &proj, 96, 64, 0.1, grid).grid;
        assert!((g.near - 0.1).abs() < 1e-6 && (end(&g) - 0.2).abs() < 2e-4, "no lights: {} .. {}", g.near, end(&g));
    }

    /// Every pixel of a dense depth grid finds every light whose sphere (or cone) holds its
    /// view-space point in its cluster's list.
    #[test]
    fn no_light_missed_on_a_synthetic_depth_field() {
        let cam = Camera::default();
        let (w, h) = (96, 64);
        let proj = cam.projection(w as f32 / h as f32);
        let view = cam.view();
        let mut lights = Vec::new();
        let mut seed = 7u32;
        let mut rnd = || {
            seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        for i in 0..200 {
            let p = Vec3::new(rnd() * 12.0 - 6.0, rnd() * 4.0 - 1.0, rnd() * 14.0 - 9.0);
            let r = 0.2 + rnd() * 2.5;
            if i % 3 == 0 {
                lights.push(Light {
                    kind: LightKind::Spot {
                        position: p,
                        direction: Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5),
                        attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 },
                        radius: Some(r),
                        inner_deg: 10.0,
                        outer_deg: 10.0 + rnd() * 60.0,
                        exponent: None,
                    },
                    color: Vec3::ONE,
                    intensity: 1.0,
                    shadows: false,
                });
            } else {
                lights.push(point(p, r));
            }
        }
        lights.push(point(cam.position, 1.0)); // the camera inside a light
        let gpu: Vec<GpuLight> = lights.iter().map(|l| pack_light(l, &view)).collect();
        let lists = bin(&gpu, &proj, w, h, cam.near, ClusterGrid { tile_px: 8, slices: 16 });
        let inv = proj.inverse();
        let mut checked = 0;
        for y in 0..h {
            for x in 0..w {
                for depth in [0.06f32, 0.3, 1.0, 2.5, 5.0, 9.0, 14.0] {
                    let frag = (x as f32 + 0.5, y as f32 + 0.5);
                    let ndc = glam::Vec2::new(frag.0 / w as f32 * 2.0 - 1.0, frag.1 / h as f32 * 2.0 - 1.0);
                    let d = proj.project_point3(Vec3::new(0.0, 0.0, -depth)).z;
                    let p = inv.project_point3(ndc.extend(d));
                    let cluster = lists.grid.cluster_of(frag, -p.z);
                    for (i, l) in gpu.iter().enumerate() {
                        if lights_point(l, p) {
                            let c = cluster.unwrap_or_else(|| panic!("lit point {p} beyond the last slice"));
                            assert!(lists.list(c).contains(&(i as u32)), "light {i} missed at {frag:?} depth {depth}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 1000, "only {checked} lit samples");
    }

    /// The shader's test: inside the range and (spot) inside the outer cone.
    fn lights_point(l: &GpuLight, p: Vec3) -> bool {
        let c = Vec3::from_slice(&l.position_range[..3]);
        let to = p - c;
        let d = to.length();
        if d >= l.position_range[3] || d <= 0.0 {
            return false;
        }
        if l.radiance_type[3] == LIGHT_SPOT {
            let axis = Vec3::from_slice(&l.direction_cos_outer[..3]);
            return (to / d).dot(axis) > l.direction_cos_outer[3];
        }
        true
    }

    #[test]
    fn words_round_trip() {
        let cam = Camera::default();
        let view = cam.view();
        let gpu: Vec<GpuLight> =
            (0..20).map(|i| pack_light(&point(Vec3::new(i as f32 * 0.5 - 5.0, 0.5, -2.0), 1.5), &view)).collect();
        let lists = bin(&gpu, &cam.projection(1.5), 120, 80, cam.near, ClusterGrid::default());
        assert!(!lists.indices.is_empty());
        assert_eq!(ClusterLists::from_words(&lists.to_words((20, 0), 12)), Some(lists));
    }

    /// The shader splits a list into its point lights, then its spot lights, at the first
    /// spot's index (header word 6): that holds only if the light array puts every point
    /// before every spot and each list ascends. Lights given interleaved, in one cluster.
    #[test]
    fn lists_ascend_and_run_points_before_spots() {
        let cam = Camera::default();
        let proj = cam.projection(1.0);
        let ahead = Vec3::new(0.0, 0.0, -4.0);
        let down = Vec3::new(0.0, 0.0, -1.0);
        let scene = [
            spot(ahead, down, 3.0, 40.0),
            point(ahead, 3.0),
            spot(ahead + Vec3::X * 0.1, down, 3.0, 40.0),
            point(ahead - Vec3::X * 0.1, 3.0),
        ];
        let view = Mat4::IDENTITY;
        let (all, counts) = crate::render::lights::pack_lights(&scene, &view, &[], &[]);
        assert_eq!((counts.points, counts.spots), (2, 2));
        let kinds: Vec<f32> = all.iter().map(|l| l.radiance_type[3]).collect();
        assert_eq!(kinds, [LIGHT_POINT, LIGHT_POINT, LIGHT_SPOT, LIGHT_SPOT]);
        let lists = bin(&all, &proj, 64, 64, cam.near, ClusterGrid { tile_px: 16, slices: 8 });
        let centre = cluster_at(&lists.grid, &proj, (64, 64), cam.near, ahead).expect("on screen");
        assert_eq!(lists.list(centre), [0, 1, 2, 3], "every light reaches the centre");
        for c in 0..lists.grid.clusters() {
            let list = lists.list(c);
            assert!(list.windows(2).all(|w| w[0] < w[1]), "cluster {c}: {list:?} does not ascend");
        }
        let words = lists.to_words((counts.volumes(), counts.directional), counts.points);
        assert_eq!(words[6], 2, "the first spot's index");
    }

    fn spot(p: Vec3, dir: Vec3, r: f32, outer_deg: f32) -> Light {
        Light {
            kind: LightKind::Spot {
                position: p,
                direction: dir,
                attenuation: Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 },
                radius: Some(r),
                inner_deg: 0.0,
                outer_deg,
                exponent: None,
            },
            color: Vec3::ONE,
            intensity: 1.0,
            shadows: false,
        }
    }

    /// The cluster the shader looks up for view-space point `p` (projected to its pixel), or
    /// `None` off screen or in front of the near plane.
    fn cluster_at(g: &Grid, proj: &Mat4, (w, h): (u32, u32), near: f32, p: Vec3) -> Option<usize> {
        let ndc = proj.project_point3(p);
        let frag = ((ndc.x + 1.0) * 0.5 * w as f32, (ndc.y + 1.0) * 0.5 * h as f32);
        let on_screen = frag.0 >= 0.0 && frag.0 < w as f32 && frag.1 >= 0.0 && frag.1 < h as f32;
        if -p.z < near || !on_screen {
            return None;
        }
        Some(g.cluster_of(frag, -p.z).unwrap_or_else(|| panic!("lit point {p} beyond the last slice")))
    }

    /// Brute-force check of one binning, both ways, for lights given in view space:
    /// * no miss: a lattice of points through each light's volume (strictly inside its range
    ///   and, for a spot, its cone; in front of the near plane, on screen) finds the light in
    ///   the list of its pixel's cluster;
    /// * no far-off listing: a cluster lists a light only if the cluster's cell (its tile's
    ///   frustum between the slice's depths, slice 0 from the eye) could meet it: its
    ///   axis-aligned box (from the cell's 8 corners) lies within the range sphere's reach,
    ///   and for a spot the box's bounding ball comes near the cone (exact ball–cone distance,
    ///   with slack for the binning's conservative side test and margins).
    ///
    /// Returns (lattice points checked, cluster-light pairs ruled out).
    fn check_binning(lights: &[Light], (w, h): (u32, u32), near: f32, settings: ClusterGrid) -> (usize, usize) {
        let cam = Camera { near, ..Camera::default() };
        let proj = cam.projection(w as f32 / h as f32);
        let gpu: Vec<GpuLight> = lights.iter().map(|l| pack_light(l, &Mat4::IDENTITY)).collect();
        let lists = bin(&gpu, &proj, w, h, near, settings);
        let g = lists.grid;
        let (mut lit, mut ruled_out) = (0, 0);
        for (li, l) in gpu.iter().enumerate() {
            let c = Vec3::from_slice(&l.position_range[..3]);
            let r = l.position_range[3];
            let n = 12;
            for i in 0..(2 * n + 1) * (2 * n + 1) * (2 * n + 1) {
                let f = |j: i32| (j - n) as f32 / n as f32;
                let q =
                    Vec3::new(f(i % (2 * n + 1)), f(i / (2 * n + 1) % (2 * n + 1)), f(i / (2 * n + 1) / (2 * n + 1)));
                let p = c + q * r;
                let to = p - c;
                let inside = to.length() < r * 0.999
                    && (l.radiance_type[3] != LIGHT_SPOT
                        || to.normalize_or_zero().dot(Vec3::from_slice(&l.direction_cos_outer[..3]))
                            > l.direction_cos_outer[3] + 1e-4);
                if let Some(cl) = cluster_at(&g, &proj, (w, h), near, p).filter(|_| inside) {
                    assert!(lists.list(cl).contains(&(li as u32)), "light {li} missed at {p} (cluster {cl})");
                    lit += 1;
                }
            }
        }
        let (px, py) = (proj.x_axis.x, proj.y_axis.y);
        let depth = |k: u32| if k == 0 { 0.0 } else { g.near * (k as f32 / g.scale).exp() };
        for k in 0..g.slices {
            for ty in 0..g.tiles_y {
                for tx in 0..g.tiles_x {
                    let list = lists.list(((k * g.tiles_y + ty) * g.tiles_x + tx) as usize);
                    let sx = |t: u32| ((t * g.tile_px).min(w) as f32 / w as f32 * 2.0 - 1.0) / px;
                    let sy = |t: u32| ((t * g.tile_px).min(h) as f32 / h as f32 * 2.0 - 1.0) / py;
                    let corners = (0..8).map(|i| {
                        let d = depth(k + (i >> 2));
                        Vec3::new(sx(tx + (i & 1)) * d, sy(ty + ((i >> 1) & 1)) * d, -d)
                    });
                    let (lo, hi) = corners.fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| (lo.min(p), hi.max(p)));
                    let size = (hi - lo).length();
                    for (li, l) in lights.iter().enumerate() {
                        let (c, r, cone) = match l.kind {
                            LightKind::Point { position, radius: Some(r), .. } => (position, r, None),
                            LightKind::Spot { position, direction, radius: Some(r), outer_deg, .. } => {
                                (position, r, Some((direction.normalize(), outer_deg.to_radians())))
                            }
                            _ => unreachable!(),
                        };
                        let far_off = c.clamp(lo, hi).distance(c) > r * 1.01 + size * 0.01 + 1e-4;
                        let off_cone = cone.is_some_and(|(axis, theta)| {
                            // Distance from the box's ball centre to the cone: 0 inside, then
                            // to its side, then to its apex.
                            let v = (lo + hi) * 0.5 - c;
                            let phi = v.angle_between(axis);
                            let to_cone = if phi <= theta {
                                0.0
                            } else if phi - theta < std::f32::consts::FRAC_PI_2 {
                                v.length() * (phi - theta).sin()
                            } else {
                                v.length()
                            };
                            to_cone > size * 0.5 * 1.5 + 1e-3
                        });
                        if far_off || off_cone {
                            ruled_out += 1;
                            assert!(!list.contains(&(li as u32)), "cluster ({tx}, {ty}, {k}) lists far-off light {li}");
                        }
                    }
                }
            }
        }
        (lit, ruled_out)
    }

    /// Lights near the eye, in and around slice 0 (depths under 1, where dividing by the
    /// slice's start depth and multiplying by it differ in direction), on every side of the
    /// view axis: the tile rectangle keeps each box corner's projection and the cell boxes
    /// are no bigger than the cells' hull plus the margins.
    #[test]
    fn near_lights_on_every_side_of_the_axis() {
        let mut lights = Vec::new();
        for (x, y) in [(-0.3, 0.0), (0.3, 0.0), (0.0, -0.25), (0.0, 0.25), (-0.35, -0.2), (0.35, 0.2)] {
            lights.push(point(Vec3::new(x, y, -0.8), 0.3));
            lights.push(point(Vec3::new(x * 3.0, y * 3.0, -2.5), 0.6));
        }
        // Just off the axis vertically: the sphere's top (bottom) edge dips below (above) the
        // axis, and only its corner at the start of slice 0 reaches the second tile row out.
        lights.extend([0.05, -0.05].map(|y| point(Vec3::new(0.0, y, -0.8), 0.3)));
        lights.push(point(Vec3::new(0.0, 0.0, -6.0), 0.5)); // sets the far end
        let (lit, ruled_out) = check_binning(&lights, (88, 56), 0.05, ClusterGrid { tile_px: 8, slices: 16 });
        assert!(lit > 5000 && ruled_out > 10000, "{lit} lit points, {ruled_out} pairs ruled out");
    }

    /// Lights wholly above, below, left or right of the view axis in thick slices (3 over the
    /// depth range): the box corner nearest the axis bounds the tile rectangle on that side,
    /// at the slice's far end for one sign and its near end for the other.
    #[test]
    fn lights_off_the_axis_in_thick_slices() {
        let mut lights = Vec::new();
        for d in [2.0f32, 3.5, 5.0] {
            for s in [0.06f32, 0.15, 0.3] {
                let r = 0.35 * d;
                let off = s * d + r; // the sphere's inner edge at slope ±s
                lights.extend([Vec3::new(off, 0.0, -d), Vec3::new(-off, 0.0, -d)].map(|p| point(p, r)));
                lights.extend([Vec3::new(0.0, off, -d), Vec3::new(0.0, -off, -d)].map(|p| point(p, r)));
            }
        }
        let (lit, ruled_out) = check_binning(&lights, (88, 56), 0.05, ClusterGrid { tile_px: 8, slices: 3 });
        assert!(lit > 5000 && ruled_out > 1000, "{lit} lit points, {ruled_out} pairs ruled out");
    }

    /// Spot cones: a narrow one from the eye (cells off to the side, outside it, are left out;
    /// cells along it kept), one pointing away from the eye (cells behind its apex on the
    /// axis left out), one across the view and one towards the eye.
    #[test]
    fn spot_cones_keep_their_cells_and_no_others() {
        let lights = [
            spot(Vec3::ZERO, Vec3::NEG_Z, 20.0, 10.0),
            spot(Vec3::new(0.0, 0.0, -8.0), Vec3::NEG_Z, 6.0, 10.0),
            spot(Vec3::new(1.5, 0.5, -5.0), Vec3::new(-1.0, 0.0, -0.3), 6.0, 25.0),
            spot(Vec3::new(0.0, -0.5, -10.0), Vec3::new(0.1, 0.0, 1.0), 9.0, 15.0),
        ];
        let (lit, ruled_out) = check_binning(&lights, (88, 56), 0.05, ClusterGrid { tile_px: 8, slices: 24 });
        assert!(lit > 300 && ruled_out > 5000, "{lit} lit points, {ruled_out} pairs ruled out");
    }

    /// The cell boxes' growth by the margin on both sides across the view (not only on one):
    /// a small light (radius 0.05) just outside the central tile's left or right edge, at the
    /// far end of a slice, reaches 0.4 mm into the cell's corner; the slack its own range
    /// margin gives (0.05 mm) is less, so only the box's side growth keeps it.
    #[test]
    fn a_small_light_reaching_a_cell_corner_from_either_side_is_listed() {
        let (w, h) = (48, 48);
        let cam = Camera { near: 0.05, ..Camera::default() };
        let proj = cam.projection(1.0);
        // The far light fixes the slices: near 1, scale 8 / ln(far), far = 50 + its range.
        let far = 50.0 + 0.5 * (1.0 + MARGIN);
        let d3 = (3.0 * far.ln() / 8.0).exp(); // where slice 2 ends
        let b = (1.0 / 3.0) / proj.x_axis.x; // the central tile's right edge: x = b · depth
        let (r, sliver) = (0.05, 4e-4);
        let lights = [
            point(Vec3::new(0.0, 0.0, -50.0), 0.5),
            point(Vec3::new(b * d3 + r - sliver, 0.0, -d3), r),
            point(Vec3::new(-(b * d3 + r - sliver), 0.0, -d3), r),
        ];
        let gpu: Vec<GpuLight> = lights.iter().map(|l| pack_light(l, &Mat4::IDENTITY)).collect();
        let lists = bin(&gpu, &proj, w, h, cam.near, ClusterGrid { tile_px: 16, slices: 8 });
        let g = lists.grid;
        assert_eq!(g.near, FIRST_SLICE);
        assert!((g.near * (3.0 / g.scale).exp() / d3 - 1.0).abs() < 1e-5, "slice 2 ends at {d3}");
        for (li, side) in [(1u32, 1.0f32), (2, -1.0)] {
            // Inside the cell: just nearer than its far end, just inside the tile's edge.
            let depth = d3 * (1.0 - 1e-4);
            let p = Vec3::new(side * (b * depth - 1e-4), 0.0, -depth);
            assert!(p.distance(Vec3::from_slice(&gpu[li as usize].position_range[..3])) < r - 1e-4);
            let c = cluster_at(&g, &proj, (w, h), cam.near, p);
            assert_eq!(c, Some((2 * 3 + 1) * 3 + 1), "the centre tile of slice 2");
            assert!(lists.list(c.unwrap()).contains(&li), "light {li} missed at {p}");
        }
    }
}
