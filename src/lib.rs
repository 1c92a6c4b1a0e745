//! vkdefer: a deferred shading renderer on raw Vulkan.
#![warn(unsafe_op_in_unsafe_fn)]

pub mod vk;
