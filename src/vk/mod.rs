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
//! fence before reading back. The windowed demo has several frame slots in flight;
//! a resource a pending frame may still use is never dropped on the frame path:
//! it is retired into the frame slots' [`RetireQueue`]s and dropped when each of
//! those slots has passed its fence (growing a light buffer, rebuilding
//! size-dependent targets). Only rebuilding the whole renderer waits for idle.
//!
//! # Recording
//! [`Encoder`] wraps every `vkCmd*` call the renderer makes, one small `unsafe`
//! block each, so the render passes (`src/render/passes/`) contain no `unsafe`.
//!
//! # Validation
//! With validation on, `VK_LAYER_KHRONOS_validation` runs with synchronization
//! validation enabled, and a debug messenger records every warning and error
//! (severity, VUID name, text) in a [`MessageLog`]. Tests fail on any entry.

mod command;
mod debug;
mod device;
mod encoder;
mod error;
mod instance;
mod memory;
mod pipeline;
mod record;
mod retire;
pub mod shaders;
mod swapchain;

pub use command::{CommandContext, Fence, QueryPool};
pub use debug::{Label, MessageLog, ValidationMessage};
pub use device::{Device, DeviceChoice, PhysicalDeviceInfo};
pub use encoder::{color_levels, image_barrier, Encoder};
pub use error::{map_result, mib, Error, HeapUse, OutOfMemory, Result};
pub use instance::{Instance, InstanceDesc};
pub use memory::{format_bytes, sample_count_list, Buffer, Image, ImageDesc, TexelBuffer};
pub use pipeline::{
    BlendMode, DepthMode, DescriptorPool, DescriptorSetLayout, Framebuffer, GraphicsPipelineDesc, ImageView, Pipeline,
    PipelineLayout, RenderPass, Sampler, Semaphore, ShaderModule, StencilMode, VertexLayout,
};
pub use record::{AttachmentRecord, Created};
pub use retire::{retire_into_all, RetireQueue};
pub use swapchain::{Acquired, Surface, Swapchain};
