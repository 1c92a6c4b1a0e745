//! The harness itself: validation messages are caught (API misuse, a synchronization
//! hazard, a leaked object, a leaked allocation), and a normal frame shuts down clean.

mod common;
use ash::vk;
use common::Gpu;
use gpu_allocator::MemoryLocation;
use vkdefer::render::Settings;
use vkdefer::scene::builtin;
use vkdefer::vk::{Buffer, CommandContext};

#[test]
fn catches_api_misuse() {
    let gpu = Gpu::new();
    let d = gpu.device.raw();
    // A sampler with an anisotropy above the device limit and without the feature check:
    // VUID-VkSamplerCreateInfo-anisotropyEnable-01070 / -01071.
    let info = vk::SamplerCreateInfo::default().anisotropy_enable(true).max_anisotropy(1.0e6);
    // SAFETY: deliberately invalid parameters; the sampler (if any) is destroyed below.
    if let Ok(s) = unsafe { d.create_sampler(&info, None) } {
        // SAFETY: not in use.
        unsafe { d.destroy_sampler(s, None) };
    }
    let msgs = gpu.log.take();
    assert!(!msgs.is_empty(), "validation missed an invalid VkSamplerCreateInfo");
    assert!(msgs.iter().any(|m| m.id.contains("VkSamplerCreateInfo")), "unexpected messages: {msgs:?}");
    gpu.finish();
}

#[test]
fn catches_synchronization_hazard() {
    let gpu = Gpu::new();
    let dev = &gpu.device;
    let src =
        Buffer::new(dev, 4096, vk::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::GpuOnly, "hazard src").unwrap();
    let dst =
        Buffer::new(dev, 4096, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuOnly, "hazard dst").unwrap();
    let ctx = CommandContext::new(dev, "hazard").unwrap();
    ctx.run(|cmd| {
        let region = vk::BufferCopy::default().size(4096);
        // Two writes to the same range with no barrier between them.
        // SAFETY: valid buffers; the hazard is the point of the test.
        unsafe {
            dev.raw().cmd_copy_buffer(cmd, src.raw, dst.raw, &[region]);
            dev.raw().cmd_copy_buffer(cmd, src.raw, dst.raw, &[region]);
        }
    })
    .unwrap();
    let msgs = gpu.log.take();
    assert!(
        msgs.iter().any(|m| m.id.contains("SYNC-HAZARD-WRITE-AFTER-WRITE")),
        "synchronization validation missed a WAW hazard: {msgs:?}"
    );
    drop((src, dst));
    gpu.finish();
}

#[test]
fn reports_objects_alive_at_device_destruction() {
    let gpu = Gpu::new();
    // SAFETY: valid create info; the fence is leaked on purpose.
    let _fence = unsafe { gpu.device.raw().create_fence(&vk::FenceCreateInfo::default(), None) }.unwrap();
    let log = gpu.log.clone();
    drop(gpu.device);
    let msgs = log.messages();
    assert!(
        msgs.iter().any(|m| m.text.contains("VkFence") || m.text.contains("OBJECT_TYPE_FENCE")),
        "validation did not report the leaked fence at vkDestroyDevice: {msgs:?}"
    );
}

#[test]
fn reports_leaked_allocation() {
    let gpu = Gpu::new();
    let buffer =
        Buffer::new(&gpu.device, 256, vk::BufferUsageFlags::UNIFORM_BUFFER, MemoryLocation::CpuToGpu, "leaked buffer")
            .unwrap();
    // Destroy the handle but keep the allocation: the allocator report must name it.
    let (raw, log) = (buffer.raw, gpu.log.clone());
    std::mem::forget(buffer);
    // SAFETY: the buffer is not in use; its Rust owner was forgotten.
    unsafe { gpu.device.raw().destroy_buffer(raw, None) };
    // The forgotten Buffer keeps one Arc<Device>; drop ours and release the other by hand.
    let device = gpu.device;
    let ptr = std::sync::Arc::into_raw(device);
    // SAFETY: two strong references exist (ours and the forgotten buffer's); release both.
    unsafe {
        std::sync::Arc::decrement_strong_count(ptr);
        drop(std::sync::Arc::from_raw(ptr));
    }
    let msgs = log.messages();
    assert!(
        msgs.iter().any(|m| m.id == "vkdefer-allocation-leak" && m.text.contains("leaked buffer")),
        "allocator leak not reported: {msgs:?}"
    );
}

#[test]
fn frame_shuts_down_clean() {
    let gpu = Gpu::new();
    let frame = gpu.render(
        &Settings { stats: true, counters: true, capture: true, ..Default::default() },
        &builtin::default_scene(),
        96,
        64,
    );
    assert_eq!(frame.image.dimensions(), (96, 64));
    gpu.finish();
}
