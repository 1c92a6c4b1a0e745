//! The harness itself: validation messages are caught (API misuse, a synchronization
//! hazard, a leaked object, a leaked allocation), and a normal frame shuts down clean (no
//! leak report at device destruction, where one leaked fence is reported).

mod common;
use ash::vk;
use common::{validated_device, Gpu};
use gpu_allocator::MemoryLocation;
use std::panic::{catch_unwind, AssertUnwindSafe};
use vkdefer::render::Settings;
use vkdefer::scene::builtin;
use vkdefer::vk::{Buffer, CommandContext, ValidationMessage};

#[test]
fn catches_api_misuse() {
    let gpu = Gpu::new();
    // SAFETY: the sampler made through it is destroyed below.
    let d = unsafe { gpu.device.raw() };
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
    ctx.run(|enc| {
        let region = vk::BufferCopy::default().size(4096);
        // Two writes to the same range with no barrier between them.
        // SAFETY: valid buffers, a recording command buffer; the hazard is the point of the test.
        unsafe {
            dev.raw().cmd_copy_buffer(enc.raw(), src.raw, dst.raw, &[region]);
            dev.raw().cmd_copy_buffer(enc.raw(), src.raw, dst.raw, &[region]);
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
    let (device, log) = validated_device();
    // SAFETY: valid create info; the fence is leaked on purpose.
    let _fence = unsafe { device.raw().create_fence(&vk::FenceCreateInfo::default(), None) }.unwrap();
    drop(device);
    let msgs = log.messages();
    assert!(
        msgs.iter().any(|m| m.text.contains("VkFence") || m.text.contains("OBJECT_TYPE_FENCE")),
        "validation did not report the leaked fence at vkDestroyDevice: {msgs:?}"
    );
}

#[test]
fn reports_leaked_allocation() {
    let (device, log) = validated_device();
    let buffer =
        Buffer::new(&device, 256, vk::BufferUsageFlags::UNIFORM_BUFFER, MemoryLocation::CpuToGpu, "leaked buffer")
            .unwrap();
    // Destroy the handle but keep the allocation: the allocator report must name it.
    let raw = buffer.raw;
    std::mem::forget(buffer);
    // SAFETY: the buffer is not in use; its Rust owner was forgotten.
    unsafe { device.raw().destroy_buffer(raw, None) };
    // The forgotten Buffer keeps one Arc<Device>; drop ours and release the other by hand.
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

/// One frame with every query and readback on, then the shutdown: the renderer, then the
/// device and instance (the validation layer's object tracker reports, at vkDestroyDevice,
/// every object still alive). With `leak_fence`, one fence is left alive on purpose. Returns
/// every message recorded, the teardown's included.
fn frame_then_shutdown(leak_fence: bool) -> Vec<ValidationMessage> {
    let (device, log) = validated_device();
    let settings = Settings { stats: true, counters: true, capture: true, ..Default::default() };
    let frame = {
        let mut r = vkdefer::render::Renderer::new(&device, &settings, &builtin::default_scene()).expect("renderer");
        r.render(96, 64).expect("render")
    };
    assert_eq!(frame.image.dimensions(), (96, 64));
    let first = *frame.image.get_pixel(0, 0);
    assert!(frame.image.pixels().any(|p| *p != first), "the frame is one colour");
    assert!(frame.stats.is_some(), "no statistics from a frame with stats on");
    if leak_fence {
        // SAFETY: valid create info; the fence is leaked on purpose.
        let _fence = unsafe { device.raw().create_fence(&vk::FenceCreateInfo::default(), None) }.unwrap();
    }
    assert_eq!(std::sync::Arc::strong_count(&device), 1, "the dropped renderer still holds the device");
    drop(device);
    log.messages()
}

/// A frame's renderer leaves nothing alive: no message at all, the leak report at device
/// destruction included; and the same shutdown with one fence left alive does report it
/// (the check above is not vacuous: the object tracker is on and its report reaches the log).
#[test]
fn frame_shuts_down_clean() {
    let msgs = frame_then_shutdown(false);
    assert!(
        msgs.is_empty(),
        "the frame's shutdown reported:\n{}",
        msgs.iter().map(|m| format!("{m}\n")).collect::<String>()
    );
    let msgs = frame_then_shutdown(true);
    assert!(
        msgs.iter().any(|m| m.text.contains("VkFence") || m.text.contains("OBJECT_TYPE_FENCE")),
        "the leaked fence was not reported at shutdown: {msgs:?}"
    );
    assert!(
        msgs.iter().all(|m| m.text.contains("VkFence") || m.text.contains("OBJECT_TYPE_FENCE")),
        "the shutdown reported more than the leaked fence: {msgs:?}"
    );
}

fn injected() -> ValidationMessage {
    ValidationMessage {
        severity: vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        kind: vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION,
        id: "VUID-injected-by-the-harness-test".into(),
        text: "a message the harness must not let through".into(),
    }
}

/// The panic message of a `catch_unwind` result that must have panicked.
fn panic_text(r: std::thread::Result<()>, what: &str) -> String {
    let payload = r.err().unwrap_or_else(|| panic!("{what}: a recorded validation message did not fail the test"));
    payload
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

#[test]
fn a_recorded_message_fails_the_test_at_every_check() {
    // assert_clean, the check after each render, finish(), and a plain drop of the Gpu
    // (a test that forgot finish()) all fail on one recorded message, and say which.
    type Check = (&'static str, fn(Gpu));
    let checks: [Check; 4] = [
        ("assert_clean", |gpu| {
            gpu.assert_clean();
            std::mem::forget(gpu); // the check under test must be the one that panics
        }),
        ("render", |gpu| {
            gpu.render(&Settings::default(), &builtin::basic_scene(), 32, 24);
            std::mem::forget(gpu);
        }),
        ("finish", |gpu| gpu.finish()),
        ("drop", drop),
    ];
    for (what, check) in checks {
        let gpu = Gpu::new();
        gpu.log.push(injected());
        let text = panic_text(catch_unwind(AssertUnwindSafe(|| check(gpu))), what);
        assert!(
            text.contains("1 validation message(s)") && text.contains("VUID-injected-by-the-harness-test"),
            "{what}: unexpected panic message: {text}"
        );
    }
    // A clean device passes every check.
    let gpu = Gpu::new();
    gpu.assert_clean();
    gpu.finish();
}

#[test]
fn a_test_that_forgets_finish_still_fails_on_a_leak_at_destruction() {
    let r = catch_unwind(|| {
        let gpu = Gpu::new();
        // SAFETY: valid create info; the fence is leaked on purpose.
        let _fence = unsafe { gpu.device.raw().create_fence(&vk::FenceCreateInfo::default(), None) }.unwrap();
        gpu.assert_clean(); // nothing yet: the leak shows only when the device goes
                            // no finish(): the Gpu's Drop runs the teardown checks
    });
    let text = panic_text(r, "leaked fence");
    assert!(text.contains("VkFence") || text.contains("OBJECT_TYPE_FENCE"), "unexpected panic message: {text}");
}

#[test]
fn a_failing_test_does_not_double_panic_in_the_teardown_checks() {
    // A test that panics with a message recorded: the Gpu drops during unwinding and must
    // not panic again (that would abort the whole test binary).
    let r = catch_unwind(|| {
        let gpu = Gpu::new();
        gpu.log.push(injected());
        panic!("the test's own failure");
    });
    assert_eq!(panic_text(r, "own failure"), "the test's own failure");
}
