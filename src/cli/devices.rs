//! `vkdefer devices`: the Vulkan devices vkdefer can use.

use super::args::GpuArgs;
use crate::cli::Result;
use anyhow::bail;
use vkdefer::vk::{Device, Instance, InstanceDesc};

pub(crate) fn devices(args: &GpuArgs) -> Result<()> {
    let instance = Instance::new(&InstanceDesc {
        validation: InstanceDesc::validation_from_env(args.validation),
        extensions: vec![],
    })?;
    let list = Device::enumerate(&instance)?;
    if list.is_empty() {
        bail!("the Vulkan loader reports no physical device");
    }
    for d in list {
        println!("{d}");
    }
    Ok(())
}
