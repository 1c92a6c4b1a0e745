//! vkdefer: a deferred shading renderer on raw Vulkan.
//!
//! * [`vk`]: the Vulkan layer (instance, device, memory, commands, pipelines).
//! * [`render`]: the render pass plan, G-buffer presets, deferred and forward renderers.
//! * [`scene`]: meshes, materials, lights, camera, the built-in scene.
//! * [`profile`]: the memory-traffic model and the report of `vkdefer profile`.
#![warn(unsafe_op_in_unsafe_fn)]

pub mod profile;
pub mod render;
pub mod scene;
pub mod vk;
