use ash::vk;

/// Errors of the Vulkan layer. Each carries what was being done.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot load the Vulkan loader (libvulkan.so.1): {0}. Install it with tools/setup (Debian: libvulkan1 mesa-vulkan-drivers)")]
    Loader(String),
    #[error("no Vulkan device: {0}")]
    NoDevice(String),
    #[error("unknown --device {wanted:?}; available devices: {available}")]
    UnknownDevice { wanted: String, available: String },
    #[error("{what} failed: {result}")]
    Call { what: String, result: vk::Result },
    #[error("validation layer VK_LAYER_KHRONOS_validation is not installed (Debian: vulkan-validationlayers)")]
    NoValidationLayer,
    #[error("allocating {name}: {source}")]
    Alloc {
        name: String,
        #[source]
        source: gpu_allocator::AllocationError,
    },
    #[error("{0}")]
    Unsupported(String),
    #[error("shader {0}: {1}")]
    Shader(String, String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Adds the name of the failed call to a `VkResult`.
pub(crate) trait Context<T> {
    fn ctx(self, what: impl Into<String>) -> Result<T>;
}

impl<T> Context<T> for std::result::Result<T, vk::Result> {
    fn ctx(self, what: impl Into<String>) -> Result<T> {
        self.map_err(|result| Error::Call { what: what.into(), result })
    }
}
