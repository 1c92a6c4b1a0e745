//! An opt-in record of what the device was asked to create, taken at the Vulkan call:
//! image usages and render pass attachment descriptions as the driver receives them. Tests
//! check the plan against it rather than against the plan's own description of itself.

use ash::vk;
use std::sync::Mutex;

/// One render pass attachment description, as passed to `vkCreateRenderPass2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttachmentRecord {
    pub format: vk::Format,
    pub load_op: vk::AttachmentLoadOp,
    pub store_op: vk::AttachmentStoreOp,
    pub stencil_load_op: vk::AttachmentLoadOp,
    pub stencil_store_op: vk::AttachmentStoreOp,
    pub final_layout: vk::ImageLayout,
}

/// An object the device created.
#[derive(Clone, Debug, PartialEq)]
pub enum Created {
    Image { name: String, format: vk::Format, extent: vk::Extent2D, usage: vk::ImageUsageFlags },
    RenderPass { name: String, attachments: Vec<AttachmentRecord> },
}

/// Off (`None`) unless [`crate::vk::Device::record_creations`] turned it on.
#[derive(Default, Debug)]
pub(crate) struct CreationLog(Mutex<Option<Vec<Created>>>);

impl CreationLog {
    pub(crate) fn set(&self, on: bool) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = on.then(Vec::new);
    }
    pub(crate) fn push(&self, c: impl FnOnce() -> Created) {
        if let Some(v) = self.0.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
            v.push(c());
        }
    }
    pub(crate) fn get(&self) -> Vec<Created> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone().unwrap_or_default()
    }
}

/// The attachment descriptions of a render pass create info.
pub(crate) fn attachments(info: &vk::RenderPassCreateInfo2<'_>) -> Vec<AttachmentRecord> {
    if info.attachment_count == 0 || info.p_attachments.is_null() {
        return Vec::new();
    }
    // SAFETY: a valid create info points at `attachment_count` descriptions.
    let list = unsafe { std::slice::from_raw_parts(info.p_attachments, info.attachment_count as usize) };
    list.iter()
        .map(|a| AttachmentRecord {
            format: a.format,
            load_op: a.load_op,
            store_op: a.store_op,
            stencil_load_op: a.stencil_load_op,
            stencil_store_op: a.stencil_store_op,
            final_layout: a.final_layout,
        })
        .collect()
}
