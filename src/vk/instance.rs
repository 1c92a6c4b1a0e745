//! Loader, instance, validation layer and debug messenger.

use super::debug::{messenger_info, MessageLog};
use super::error::{map_result, Context, Error, Result};
use ash::vk;
use std::ffi::{c_char, CStr};
use std::sync::Arc;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// What the instance needs.
#[derive(Clone, Debug, Default)]
pub struct InstanceDesc {
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronization validation.
    pub validation: bool,
    /// Extra instance extensions (the surface extensions of a window system).
    pub extensions: Vec<&'static CStr>,
}

impl InstanceDesc {
    /// Validation on when asked for, or when `VKDEFER_VALIDATION=1`.
    pub fn validation_from_env(flag: bool) -> bool {
        flag || std::env::var("VKDEFER_VALIDATION").map(|v| v == "1" || v == "true").unwrap_or(false)
    }
}

/// The Vulkan instance with its debug messenger. Owns the message log.
pub struct Instance {
    pub(crate) entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    log: Arc<MessageLog>,
    validation: bool,
}

impl Instance {
    pub fn new(desc: &InstanceDesc) -> Result<Arc<Instance>> {
        // SAFETY: loading the system loader library; no Vulkan calls are made yet.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
        // SAFETY: valid entry.
        let layers =
            unsafe { entry.enumerate_instance_layer_properties() }.ctx("vkEnumerateInstanceLayerProperties")?;
        // SAFETY: valid entry.
        let exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .ctx("vkEnumerateInstanceExtensionProperties")?;
        let has_ext = |name: &CStr| exts.iter().any(|e| e.extension_name_as_c_str() == Ok(name));
        let has_debug_utils = has_ext(ash::ext::debug_utils::NAME);

        let mut layer_names: Vec<*const c_char> = Vec::new();
        if desc.validation {
            if !layers.iter().any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER)) {
                return Err(Error::NoValidationLayer);
            }
            if !has_debug_utils {
                return Err(Error::Unsupported("validation needs VK_EXT_debug_utils".into()));
            }
            layer_names.push(VALIDATION_LAYER.as_ptr());
        }
        let mut ext_names: Vec<*const c_char> = desc.extensions.iter().map(|e| e.as_ptr()).collect();
        for e in &desc.extensions {
            if !has_ext(e) {
                return Err(Error::Unsupported(format!("instance extension {e:?} is not available")));
            }
        }
        if has_debug_utils {
            ext_names.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let portability = has_ext(ash::khr::portability_enumeration::NAME);
        if portability {
            ext_names.push(ash::khr::portability_enumeration::NAME.as_ptr());
        }

        let log = Arc::new(MessageLog::default());
        let app = vk::ApplicationInfo::default()
            .application_name(c"vkdefer")
            .engine_name(c"vkdefer")
            .api_version(vk::API_VERSION_1_2);
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        // Chained so that messages from vkCreateInstance/vkDestroyInstance are caught too.
        let mut chained = messenger_info(&log);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        if portability {
            info = info.flags(vk::InstanceCreateFlags::ENUMERATE_PORTABILITY_KHR);
        }
        if desc.validation {
            info = info.push_next(&mut features).push_next(&mut chained);
        }
        // SAFETY: all pointers in `info` outlive the call.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(|r| match r {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => {
                Error::NoDevice("no Vulkan driver (ICD) found; install mesa-vulkan-drivers or a GPU driver".into())
            }
            r => map_result("vkCreateInstance", r),
        })?;
        let debug_utils = has_debug_utils.then(|| ash::ext::debug_utils::Instance::new(&entry, &raw));
        let mut messenger = vk::DebugUtilsMessengerEXT::null();
        if desc.validation {
            if let Some(du) = &debug_utils {
                // SAFETY: the log outlives the messenger (both owned by `Instance`, messenger destroyed first).
                match unsafe { du.create_debug_utils_messenger(&messenger_info(&log), None) } {
                    Ok(m) => messenger = m,
                    Err(r) => {
                        // SAFETY: no child objects exist yet.
                        unsafe { raw.destroy_instance(None) };
                        return Err(map_result("vkCreateDebugUtilsMessengerEXT", r));
                    }
                }
            }
        }
        Ok(Arc::new(Instance { entry, raw, debug_utils, messenger, log, validation: desc.validation }))
    }

    /// The validation message log (empty when validation is off).
    pub fn messages(&self) -> &Arc<MessageLog> {
        &self.log
    }

    pub fn validation(&self) -> bool {
        self.validation
    }

    pub fn raw(&self) -> &ash::Instance {
        &self.raw
    }

    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if let Some(du) = &self.debug_utils {
            if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                // SAFETY: created by this instance; no other user.
                unsafe { du.destroy_debug_utils_messenger(self.messenger, None) };
            }
        }
        // SAFETY: every child holds an Arc<Instance>, so none is alive now.
        unsafe { self.raw.destroy_instance(None) };
    }
}
