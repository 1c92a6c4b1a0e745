//! The errors of the Vulkan layer and of the renderer built on it.
//!
//! What failed decides the variant, so callers can tell apart what a user can fix (a smaller
//! image, another setting), what a caller got wrong, and what is recoverable:
//!
//! | variant | meaning |
//! |---|---|
//! | [`Error::Unsupported`] | the device cannot do this: a feature, format, extension or limit it lacks (the message names the limit) |
//! | [`Error::Misuse`] | the caller used the API wrongly (call order, a setting that needs another one) |
//! | [`Error::OutOfMemory`] | host or device memory ran out: the resource, the bytes asked for and the heap size |
//! | [`Error::DeviceLost`] | `VK_ERROR_DEVICE_LOST`: the device is gone; nothing on it can be used again |
//! | [`Error::Outdated`] | `VK_ERROR_OUT_OF_DATE_KHR`: recoverable, recreate the swapchain |
//! | [`Error::Call`] | any other failed call, with its `VkResult` |
//!
//! [`map_result`] is the one place that classifies a `VkResult`; [`Context::ctx`] applies it.

use ash::vk;

/// Errors of the Vulkan layer and the renderer. Each carries what was being done.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot load the Vulkan loader (libvulkan.so.1): {0}. Install it with tools/setup (Debian: libvulkan1 mesa-vulkan-drivers)")]
    Loader(String),
    #[error("no Vulkan device: {0}")]
    NoDevice(String),
    #[error("unknown --device {wanted:?}; available devices: {available}")]
    UnknownDevice { wanted: String, available: String },
    /// The device cannot do this: it lacks a feature, format or extension, or a limit is
    /// exceeded. The message names the device and the limit.
    #[error("{0}")]
    Unsupported(String),
    /// The caller used the API wrongly: a call out of order, or a setting that needs another.
    #[error("{0}")]
    Misuse(String),
    /// Host or device memory ran out (see [`OutOfMemory`] for what it says).
    #[error("{0}")]
    OutOfMemory(Box<OutOfMemory>),
    /// `VK_ERROR_DEVICE_LOST`: the GPU hung, was reset or removed. Everything made on the
    /// device is unusable; only dropping it (and opening a new one) is left.
    #[error("{what}: the Vulkan device was lost (VK_ERROR_DEVICE_LOST: the GPU hung, was reset or removed)")]
    DeviceLost { what: String },
    /// `VK_ERROR_OUT_OF_DATE_KHR`: the surface changed under the swapchain. Recoverable:
    /// recreate the swapchain and render the frame again.
    #[error("{what}: the swapchain no longer matches the surface (VK_ERROR_OUT_OF_DATE_KHR); recreate it")]
    Outdated { what: String },
    #[error("{what} failed: {result}")]
    Call { what: String, result: vk::Result },
    #[error("validation layer VK_LAYER_KHRONOS_validation is not installed (Debian: vulkan-validationlayers)")]
    NoValidationLayer,
    /// gpu-allocator failures other than running out of memory (those are [`Error::OutOfMemory`]).
    #[error("allocating {name}: {source}")]
    Alloc {
        name: String,
        #[source]
        source: gpu_allocator::AllocationError,
    },
    #[error("shader {0}: {1}")]
    Shader(String, String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What ran out of memory, and how much was asked of how much.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutOfMemory {
    /// The resource that could not get its memory (its debug name, e.g. `gbuffer.position`),
    /// or the call that ran out when no resource is known.
    pub resource: String,
    /// More about the resource (`16384x16384 R32G32B32A32_SFLOAT image`), if anything.
    pub detail: String,
    /// Host (CPU) memory rather than device memory.
    pub host: bool,
    /// Bytes asked for, when known.
    pub requested: Option<u64>,
    /// The heap it was asked from, when known.
    pub heap: Option<HeapUse>,
}

/// A memory heap: its index, its size and what this device's allocator holds in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeapUse {
    pub index: u32,
    pub size: u64,
    /// Bytes already allocated from the heap (by the allocator: all heaps together when the
    /// allocator cannot tell them apart), when known.
    pub allocated: Option<u64>,
}

/// Bytes as MiB for messages: `4096 MiB`, `0.3 MiB`.
pub fn mib(bytes: u64) -> String {
    let m = bytes as f64 / (1024.0 * 1024.0);
    if m >= 10.0 || m == m.round() {
        format!("{m:.0} MiB")
    } else {
        format!("{m:.1} MiB")
    }
}

impl std::fmt::Display for OutOfMemory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if self.host { "host" } else { "device" };
        write!(f, "out of {kind} memory for {}", self.resource)?;
        if !self.detail.is_empty() {
            write!(f, " ({})", self.detail)?;
        }
        if let Some(r) = self.requested {
            write!(f, ": it needs {}", mib(r))?;
        }
        if let Some(h) = self.heap {
            write!(f, "; memory heap {} is {}", h.index, mib(h.size))?;
            if let Some(a) = h.allocated.filter(|&a| a > 0) {
                write!(f, " ({} already allocated from it)", mib(a))?;
            }
        }
        Ok(())
    }
}

impl Error {
    /// An [`Error::OutOfMemory`].
    pub fn out_of_memory(oom: OutOfMemory) -> Error {
        Error::OutOfMemory(Box::new(oom))
    }

    /// Whether the caller can recover by recreating the swapchain ([`Error::Outdated`]).
    pub fn is_outdated(&self) -> bool {
        matches!(self, Error::Outdated { .. })
    }
}

/// Classifies a failed Vulkan call `what` (the call and the object it was making, e.g.
/// `vkCreateImage gbuffer.position`). Covers:
///
/// * `ERROR_OUT_OF_HOST_MEMORY` → [`Error::OutOfMemory`] (host), naming `what`;
/// * `ERROR_OUT_OF_DEVICE_MEMORY` → [`Error::OutOfMemory`] (device), naming `what`
///   (allocations of buffers and images add the bytes and the heap, see `memory.rs`);
/// * `ERROR_DEVICE_LOST` → [`Error::DeviceLost`];
/// * `ERROR_OUT_OF_DATE_KHR` → [`Error::Outdated`], a recoverable value;
/// * anything else → [`Error::Call`] with the `VkResult`.
pub fn map_result(what: impl Into<String>, result: vk::Result) -> Error {
    let what = what.into();
    match result {
        vk::Result::ERROR_OUT_OF_HOST_MEMORY | vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => {
            Error::out_of_memory(OutOfMemory {
                resource: what,
                detail: String::new(),
                host: result == vk::Result::ERROR_OUT_OF_HOST_MEMORY,
                requested: None,
                heap: None,
            })
        }
        vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost { what },
        vk::Result::ERROR_OUT_OF_DATE_KHR => Error::Outdated { what },
        result => Error::Call { what, result },
    }
}

/// Adds the name of the failed call to a `VkResult`, classified by [`map_result`].
pub(crate) trait Context<T> {
    fn ctx(self, what: impl Into<String>) -> Result<T>;
}

impl<T> Context<T> for std::result::Result<T, vk::Result> {
    fn ctx(self, what: impl Into<String>) -> Result<T> {
        self.map_err(|result| map_result(what, result))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_are_classified() {
        assert!(matches!(map_result("vkQueueSubmit", vk::Result::ERROR_DEVICE_LOST), Error::DeviceLost { .. }));
        assert!(map_result("vkAcquireNextImageKHR", vk::Result::ERROR_OUT_OF_DATE_KHR).is_outdated());
        let e = map_result("vkCreateImage accum", vk::Result::ERROR_OUT_OF_DEVICE_MEMORY);
        assert_eq!(e.to_string(), "out of device memory for vkCreateImage accum");
        let e = map_result("vkCreateFence", vk::Result::ERROR_OUT_OF_HOST_MEMORY);
        assert_eq!(e.to_string(), "out of host memory for vkCreateFence");
        assert!(matches!(map_result("x", vk::Result::ERROR_INITIALIZATION_FAILED), Error::Call { .. }));
    }

    #[test]
    fn out_of_memory_names_the_resource_and_the_sizes() {
        let e = Error::out_of_memory(OutOfMemory {
            resource: "gbuffer.position".into(),
            detail: "16384x16384 R32G32B32A32_SFLOAT image".into(),
            host: false,
            requested: Some(4 << 30),
            heap: Some(HeapUse { index: 0, size: 2 << 30, allocated: Some(3 << 29) }),
        });
        assert_eq!(
            e.to_string(),
            "out of device memory for gbuffer.position (16384x16384 R32G32B32A32_SFLOAT image): it needs 4096 MiB; \
             memory heap 0 is 2048 MiB (1536 MiB already allocated from it)"
        );
        assert_eq!(mib(300 * 1024), "0.3 MiB");
    }
}
