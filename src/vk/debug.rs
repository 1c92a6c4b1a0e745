//! Debug messenger, message log, object names and command-buffer labels.

use ash::vk;
use std::ffi::{c_void, CStr, CString};
use std::sync::Mutex;

/// One message from the validation layers (or the loader/driver).
#[derive(Clone, Debug)]
pub struct ValidationMessage {
    pub severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    pub kind: vk::DebugUtilsMessageTypeFlagsEXT,
    /// The VUID or message id name, e.g. `SYNC-HAZARD-WRITE-AFTER-WRITE`.
    pub id: String,
    pub text: String,
}

impl std::fmt::Display for ValidationMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sev = if self.severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            "error"
        } else if self.severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
            "warning"
        } else {
            "info"
        };
        write!(f, "[{sev}] {}: {}", self.id, self.text)
    }
}

/// Every message recorded by the debug messenger, in order.
#[derive(Default, Debug)]
pub struct MessageLog {
    entries: Mutex<Vec<ValidationMessage>>,
}

impl MessageLog {
    pub fn push(&self, m: ValidationMessage) {
        self.entries.lock().unwrap_or_else(|e| e.into_inner()).push(m);
    }
    /// All messages so far.
    pub fn messages(&self) -> Vec<ValidationMessage> {
        self.entries.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
    /// Removes and returns all messages so far.
    pub fn take(&self) -> Vec<ValidationMessage> {
        std::mem::take(&mut *self.entries.lock().unwrap_or_else(|e| e.into_inner()))
    }
    pub fn len(&self) -> usize {
        self.entries.lock().unwrap_or_else(|e| e.into_inner()).len()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

pub(crate) fn messenger_info(log: &MessageLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(log as *const MessageLog as *mut c_void)
}

/// # Safety
/// Called by the loader; `user_data` is the `MessageLog` owned by the `Instance`,
/// which outlives the messenger (and the instance create/destroy calls).
unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    if std::thread::panicking() || data.is_null() || user_data.is_null() {
        return vk::FALSE;
    }
    // SAFETY: the loader passes a valid callback-data struct for the duration of the call.
    let data = unsafe { &*data };
    let cstr = |p: *const std::ffi::c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-null strings from the loader are NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let msg = ValidationMessage { severity, kind, id: cstr(data.p_message_id_name), text: cstr(data.p_message) };
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        log::error!("{msg}");
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        log::warn!("{msg}");
    } else {
        // Status lines (layer settings, cache files): not findings, not recorded.
        log::debug!("{msg}");
        return vk::FALSE;
    }
    // SAFETY: see the function's safety note.
    let log = unsafe { &*(user_data as *const MessageLog) };
    log.push(msg);
    vk::FALSE
}

/// A command-buffer debug label, ended when dropped. Bind it: `let _label = ...`.
pub struct Label<'a> {
    utils: Option<&'a ash::ext::debug_utils::Device>,
    cmd: vk::CommandBuffer,
}

impl<'a> Label<'a> {
    pub(crate) fn begin(utils: Option<&'a ash::ext::debug_utils::Device>, cmd: vk::CommandBuffer, name: &str) -> Self {
        if let Some(u) = utils {
            let name = CString::new(name).unwrap_or_default();
            let info = vk::DebugUtilsLabelEXT::default().label_name(&name);
            // SAFETY: cmd is in the recording state (caller's contract).
            unsafe { u.cmd_begin_debug_utils_label(cmd, &info) };
        }
        Label { utils, cmd }
    }
}

impl Drop for Label<'_> {
    fn drop(&mut self) {
        if let Some(u) = self.utils {
            // SAFETY: matches the begin in `Label::begin` on the same command buffer.
            unsafe { u.cmd_end_debug_utils_label(self.cmd) };
        }
    }
}
