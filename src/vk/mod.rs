//! The Vulkan layer: instance, device, memory, commands, pipelines, shaders.
//!
//! # Ownership
//! Every Vulkan object has exactly one Rust owner that destroys it in `Drop`.
//! Children hold an `Arc` of their parent, so destruction order follows from
//! the types: resources (buffers, images, pipelines, ...) hold `Arc<Device>`,
//! `Device` holds `Arc<Instance>`. The last `Arc<Device>` waits for the GPU to
//! go idle, checks the allocator for leaked allocations, drops the allocator and
//! destroys the device; `Instance` then destroys the debug messenger and the
//! instance. With validation on, vkDestroyDevice/vkDestroyInstance report any
//! object that is still alive, and those reports land in the message log.
//!
//! # Frames in flight
//! Headless rendering records one command buffer per frame and waits for its
//! fence before reading back, so a resource is never destroyed while the GPU
//! may read it. Size-dependent resources are replaced only after a wait.
//!
//! # Validation
//! With validation on, `VK_LAYER_KHRONOS_validation` runs with synchronization
//! validation enabled, and a debug messenger records every warning and error
//! (severity, VUID name, text) in a [`MessageLog`]. Tests fail on any entry.

mod command;
mod debug;
mod device;
mod error;
mod instance;
mod memory;
mod pipeline;
mod record;
pub mod shaders;
mod swapchain;

pub use command::{CommandContext, Fence, QueryPool};
pub use debug::{Label, MessageLog, ValidationMessage};
pub use device::{Device, DeviceChoice, PhysicalDeviceInfo};
pub use error::{Error, Result};
pub use instance::{Instance, InstanceDesc};
pub use memory::{Buffer, Image, ImageDesc};
pub use pipeline::{
    BlendMode, DepthMode, DescriptorPool, DescriptorSetLayout, Framebuffer, GraphicsPipelineDesc, ImageView, Pipeline,
    PipelineLayout, RenderPass, Sampler, Semaphore, ShaderModule, StencilMode, VertexLayout,
};
pub use record::{AttachmentRecord, Created};
pub use swapchain::{Acquired, Surface, Swapchain};
