//! `vkdefer profile`: how many bytes a frame moves, and the report of it.
//!
//! * [`traffic`]: the memory-traffic model. From the render pass [`Plan`](crate::render::Plan)
//!   (the same one the renderer builds its `VkRenderPass` from), a resolution and the fragment
//!   counts the renderer measured with queries ([`FrameCounts`]), it estimates the bytes each
//!   attachment moves per frame under an immediate-mode and a tile-based GPU model. Its doc
//!   comments are the project's definition of "bytes moved per frame".
//! * [`report`]: one [`PresetProfile`] per G-buffer preset, printed as an aligned table,
//!   CSV, JSON, or an SVG chart (written by [`svg`], whose checker tests the layout).
//!
//! Pure CPU code: the GPU queries that fill [`FrameCounts`] and the timings live in the renderer.

pub mod report;
pub mod svg;
pub mod traffic;

pub use report::{chart_svg, csv, json, svg_chart, sweep_svg, table, tradeoff_svg, FrameTraffic, PresetProfile};
pub use traffic::{estimate, AttachmentTraffic, FrameCounts, Model, Traffic, DEFAULT_TILE_BITS};
