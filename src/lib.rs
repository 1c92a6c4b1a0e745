//! vkdefer: a deferred shading renderer on raw Vulkan.
//!
//! * [`vk`]: the Vulkan layer (instance, device, memory, commands, pipelines).
//! * [`settings`]: what selects how a frame is rendered ([`settings::Settings`] and its enums).
//! * [`color`]: colour-space conversions.
//! * [`scene`]: meshes, materials, lights, camera, the built-in scene (uses `settings`, not `render`).
//! * [`render`]: the render pass plan, G-buffer presets, deferred and forward renderers.
//! * [`profile`]: the memory-traffic model and the report of `vkdefer profile`.
//!
//! Layers point one way: `vk`, `settings` and `color` import nothing above them; `scene`
//! imports `settings` and `color`; `render` imports all of those; the command line
//! (`src/cli/`, the binary) sits on top and is the only place that knows clap.
#![warn(unsafe_op_in_unsafe_fn)]

pub mod color;
pub mod profile;
pub mod render;
pub mod scene;
pub mod settings;
pub mod vk;
