//! Errors that say what happened: an image larger than the device's memory heap fails with
//! an out-of-memory error that names the resource, the MiB it needed and the heap's size,
//! from the library (the variant and its fields) and from the command line (the message,
//! exit code 1, no panic), with validation on and silent.

use ash::vk as ash_vk;
use std::process::Command;
use vkdefer::vk::{mib, Device, DeviceChoice, Error, Image, ImageDesc, Instance, InstanceDesc};

/// A device with validation, and the largest device-local heap in bytes.
fn device() -> (std::sync::Arc<Device>, u64) {
    let instance = Instance::new(&InstanceDesc { validation: true, extensions: vec![] }).expect("instance");
    let device = Device::new(instance, &DeviceChoice::Auto, &[]).expect("device");
    let heaps = device.memory_heaps();
    let local = heaps.iter().filter(|h| h.1.contains(ash_vk::MemoryHeapFlags::DEVICE_LOCAL)).map(|h| h.0).max();
    let heap = local.or_else(|| heaps.iter().map(|h| h.0).max()).expect("a memory heap");
    (device, heap)
}

fn assert_no_validation_messages(device: &Device) {
    let msgs = device.instance().messages().messages();
    assert!(msgs.is_empty(), "validation messages: {msgs:?}");
}

/// The side of the largest square RGBA32F image the device allows, and its size in bytes.
fn largest_rgba32f(device: &Device) -> (u32, u64) {
    let side = device.caps.max_image_dimension_2d.min(16384);
    (side, u64::from(side) * u64::from(side) * 16)
}

#[test]
fn image_larger_than_the_heap_is_out_of_memory_with_sizes() {
    let (device, heap) = device();
    let (side, bytes) = largest_rgba32f(&device);
    if bytes <= heap {
        eprintln!("skipped: the {} heap holds a {side}x{side} RGBA32F image ({})", mib(heap), mib(bytes));
        return;
    }
    let desc = ImageDesc {
        name: "too.large",
        extent: ash_vk::Extent2D { width: side, height: side },
        format: ash_vk::Format::R32G32B32A32_SFLOAT,
        usage: ash_vk::ImageUsageFlags::COLOR_ATTACHMENT | ash_vk::ImageUsageFlags::INPUT_ATTACHMENT,
        mip_levels: 1,
        samples: 1,
        lazy: false,
        cube: false,
    };
    let err = match Image::new(&device, &desc) {
        Ok(_) => panic!("a {} image was created on a {} heap", mib(bytes), mib(heap)),
        Err(e) => e,
    };
    let Error::OutOfMemory(oom) = &err else { panic!("expected OutOfMemory, got {err:?}") };
    assert_eq!(oom.resource, "too.large");
    assert!(!oom.host);
    assert_eq!(oom.requested, Some(bytes));
    assert_eq!(oom.heap.map(|h| h.size), Some(heap));
    let text = err.to_string();
    eprintln!("{text}");
    for needle in ["too.large", &mib(bytes), &format!("is {}", mib(heap))] {
        assert!(text.contains(needle), "{text:?} does not mention {needle:?}");
    }
    assert_no_validation_messages(&device);
}

#[test]
fn render_larger_than_the_heap_names_the_attachment_and_sizes() {
    let (device, heap) = device();
    let (side, bytes) = largest_rgba32f(&device);
    drop(device);
    if bytes <= heap {
        eprintln!("skipped: the {} heap holds a {side}x{side} RGBA32F image ({})", mib(heap), mib(bytes));
        return;
    }
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("errors-too-large.png");
    let side = side.to_string();
    let o = Command::new(env!("CARGO_BIN_EXE_vkdefer"))
        .args(["render", "--width", &side, "--height", &side, "--gbuffer", "report", "--out"])
        .arg(&out)
        .env("VKDEFER_VALIDATION", "1")
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run vkdefer");
    let stderr = String::from_utf8_lossy(&o.stderr);
    eprintln!("{stderr}");
    assert_eq!(o.status.code(), Some(1), "stderr: {stderr}");
    assert!(!stderr.contains("panicked") && !stderr.contains("stack backtrace"), "panic: {stderr}");
    assert!(!stderr.contains("validation"), "validation messages: {stderr}");
    let line = stderr.lines().find(|l| l.starts_with("error: ")).unwrap_or_else(|| panic!("no error line: {stderr}"));
    // The report preset's first RGBA32F target is the position.
    for needle in ["out of device memory", "gbuffer.position", &mib(bytes), &format!("is {}", mib(heap))] {
        assert!(line.contains(needle), "{line:?} does not mention {needle:?}");
    }
}
