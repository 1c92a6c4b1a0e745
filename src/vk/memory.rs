//! Buffers and images, each owning its handle and its gpu-allocator allocation.

use super::command::CommandContext;
use super::device::Device;
use super::error::{map_result, mib, Context, Error, HeapUse, OutOfMemory, Result};
use super::pipeline::ImageView;
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::{AllocationError, MemoryLocation};
use std::sync::Arc;

/// A buffer and its memory. Destroyed (handle, then allocation) when dropped.
pub struct Buffer {
    device: Arc<Device>,
    pub raw: vk::Buffer,
    allocation: Option<Allocation>,
    pub size: u64,
    pub name: String,
}

impl Buffer {
    pub fn new(
        device: &Arc<Device>,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
        name: &str,
    ) -> Result<Buffer> {
        let info =
            vk::BufferCreateInfo::default().size(size.max(1)).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_buffer(&info, None) }.ctx(format!("vkCreateBuffer {name}"))?;
        // SAFETY: raw was just created on this device.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let request = Request { name, detail: "buffer", requirements, location };
        let allocation = request.check(device).and_then(|()| {
            let allocation = device.allocator().allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            });
            allocation.map_err(|e| request.error(device, e))
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: not bound or used yet.
                unsafe { device.raw.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        let buffer = Buffer { device: device.clone(), raw, allocation: Some(allocation), size, name: name.into() };
        let a = buffer.allocation.as_ref().expect("just set");
        // SAFETY: memory and offset come from an allocation made for these requirements.
        unsafe { device.raw.bind_buffer_memory(raw, a.memory(), a.offset()) }
            .ctx(format!("vkBindBufferMemory {name}"))?;
        device.name(raw, name);
        Ok(buffer)
    }

    /// A GPU buffer holding `data`: written directly when the memory is host-visible
    /// (lavapipe, integrated GPUs), otherwise through a staging buffer and a copy.
    pub fn with_data(device: &Arc<Device>, usage: vk::BufferUsageFlags, data: &[u8], name: &str) -> Result<Buffer> {
        let mut buffer = Buffer::new(
            device,
            data.len() as u64,
            usage | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
            name,
        )?;
        if let Some(slice) = buffer.mapped_mut() {
            slice[..data.len()].copy_from_slice(data);
            return Ok(buffer);
        }
        let mut staging = Buffer::new(
            device,
            data.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
            &format!("{name} staging"),
        )?;
        staging
            .mapped_mut()
            .ok_or_else(|| Error::Unsupported(format!("{}: staging memory is not host-visible", device.info.name)))?
            [..data.len()]
            .copy_from_slice(data);
        let ctx = CommandContext::new(device, "upload")?;
        ctx.run(|enc| {
            let cmd = enc.raw();
            let region = vk::BufferCopy::default().size(data.len() as u64);
            // SAFETY: both buffers are valid and large enough; cmd is recording.
            unsafe { device.raw.cmd_copy_buffer(cmd, staging.raw, buffer.raw, &[region]) };
            let barrier = vk::MemoryBarrier::default()
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::MEMORY_READ);
            // SAFETY: cmd is recording.
            unsafe {
                device.raw.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::ALL_COMMANDS,
                    vk::DependencyFlags::empty(),
                    &[barrier],
                    &[],
                    &[],
                )
            };
        })?;
        Ok(buffer)
    }

    /// The mapped bytes, when the memory is host-visible.
    pub fn mapped_mut(&mut self) -> Option<&mut [u8]> {
        self.allocation.as_mut().and_then(|a| a.mapped_slice_mut())
    }

    pub fn mapped(&self) -> Option<&[u8]> {
        self.allocation.as_ref().and_then(|a| a.mapped_slice())
    }

    /// Writes plain data at a byte offset of a host-visible buffer.
    pub fn write<T: bytemuck::Pod>(&mut self, offset: usize, data: &[T]) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let name = self.name.clone();
        let slice = self.mapped_mut().ok_or_else(|| Error::Misuse(format!("buffer {name} is not host-visible")))?;
        slice
            .get_mut(offset..offset + bytes.len())
            .ok_or_else(|| {
                Error::Misuse(format!("write of {} bytes at {offset} overflows buffer {name}", bytes.len()))
            })?
            .copy_from_slice(bytes);
        Ok(())
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses this buffer.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator().free(a);
        }
    }
}

/// A host-written buffer read in shaders as texels of one format (a uniform texel buffer,
/// `texelFetch` on a `usamplerBuffer`). Software rasterizers gather texel fetches across a
/// SIMD row in one go, where each lane of a storage-buffer read may be a load of its own.
/// Destroyed view first, then the buffer.
pub struct TexelBuffer {
    pub buffer: Buffer,
    pub view: vk::BufferView,
}

impl TexelBuffer {
    /// `size` bytes in `location`, viewed whole as `format` (a format every device supports
    /// for uniform texel buffers, such as `R32_UINT` or `R32G32B32A32_UINT`).
    pub fn new(
        device: &Arc<Device>,
        size: u64,
        format: vk::Format,
        location: MemoryLocation,
        name: &str,
    ) -> Result<TexelBuffer> {
        let texels = size / u64::from(format_bytes(format).max(1));
        let max = device.caps.max_texel_buffer_elements;
        if texels > u64::from(max) {
            return Err(Error::Unsupported(format!(
                "{name}: {texels} texels of {format:?} exceed the texel-buffer limit {max} of {}; \
                 use fewer lights or a coarser cluster grid (--cluster-tile, --cluster-slices)",
                device.info.name
            )));
        }
        let buffer = Buffer::new(device, size, vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER, location, name)?;
        let info = vk::BufferViewCreateInfo::default().buffer(buffer.raw).format(format).range(vk::WHOLE_SIZE);
        // SAFETY: the buffer is valid, bound to memory and made for texel-buffer use.
        let view = unsafe { device.raw.create_buffer_view(&info, None) }.ctx(format!("vkCreateBufferView {name}"))?;
        device.name(view, name);
        Ok(TexelBuffer { buffer, view })
    }
}

impl Drop for TexelBuffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses the view; the buffer outlives it.
        unsafe { self.buffer.device.raw.destroy_buffer_view(self.view, None) };
    }
}

/// How to make an image.
#[derive(Clone, Debug)]
pub struct ImageDesc<'a> {
    pub name: &'a str,
    pub extent: vk::Extent2D,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub mip_levels: u32,
    /// Samples per texel (1: single-sampled).
    pub samples: u32,
    /// Back a TRANSIENT_ATTACHMENT image with lazily-allocated memory when the device has it
    /// (tile-based GPUs: the memory may never be committed). gpu-allocator has no location for
    /// it, so such images get a dedicated `vkAllocateMemory`.
    pub lazy: bool,
    /// A cube map: six square layers (+X, −X, +Y, −Y, +Z, −Z) seen through a cube view.
    pub cube: bool,
}

/// Where an image's memory came from.
enum ImageMemory {
    Allocator(Allocation),
    /// Dedicated lazily-allocated memory.
    Lazy(vk::DeviceMemory),
}

/// A 2D image, its memory and a view of all its aspects and levels.
pub struct Image {
    device: Arc<Device>,
    pub raw: vk::Image,
    memory: Option<ImageMemory>,
    pub view: ImageView,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub aspect: vk::ImageAspectFlags,
    pub mip_levels: u32,
    /// 6 for a cube map, else 1.
    pub layers: u32,
    pub name: String,
}

pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D32_SFLOAT_S8_UINT | vk::Format::D24_UNORM_S8_UINT | vk::Format::D16_UNORM_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::X8_D24_UNORM_PACK32 => vk::ImageAspectFlags::DEPTH,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

impl Image {
    pub fn new(device: &Arc<Device>, desc: &ImageDesc<'_>) -> Result<Image> {
        let name = desc.name;
        let layers = if desc.cube { 6 } else { 1 };
        let flags = if desc.cube { vk::ImageCreateFlags::CUBE_COMPATIBLE } else { vk::ImageCreateFlags::empty() };
        let info = vk::ImageCreateInfo::default()
            .flags(flags)
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.extent.width, height: desc.extent.height, depth: 1 })
            .mip_levels(desc.mip_levels.max(1))
            .array_layers(layers)
            .samples(vk::SampleCountFlags::from_raw(desc.samples.max(1)))
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        check_image(device, desc)?;
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_image(&info, None) }.ctx(format!("vkCreateImage {name}"))?;
        device.creations.push(|| super::Created::Image {
            name: name.into(),
            format: info.format,
            extent: vk::Extent2D { width: info.extent.width, height: info.extent.height },
            usage: info.usage,
        });
        let memory = match allocate_image_memory(device, raw, desc) {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: not bound or used yet.
                unsafe { device.raw.destroy_image(raw, None) };
                return Err(e);
            }
        };
        let (mem, offset) = match &memory {
            // SAFETY: the allocation stays alive as long as the image (freed after destroy).
            ImageMemory::Allocator(a) => (unsafe { a.memory() }, a.offset()),
            ImageMemory::Lazy(m) => (*m, 0),
        };
        // SAFETY: memory and offset come from an allocation made for this image's requirements.
        if let Err(r) = unsafe { device.raw.bind_image_memory(raw, mem, offset) } {
            // SAFETY: not used yet.
            unsafe { device.raw.destroy_image(raw, None) };
            free_image_memory(device, memory);
            return Err(map_result(format!("vkBindImageMemory {name}"), r));
        }
        device.name(raw, name);
        let aspect = aspect_of(desc.format);
        let view_name = format!("{name} view");
        let view = if desc.cube {
            ImageView::cube(device, raw, desc.format, desc.mip_levels.max(1), &view_name)
        } else {
            ImageView::new(device, raw, desc.format, aspect, desc.mip_levels.max(1), &view_name)
        };
        let view = match view {
            Ok(v) => v,
            Err(e) => {
                // SAFETY: not used yet.
                unsafe { device.raw.destroy_image(raw, None) };
                free_image_memory(device, memory);
                return Err(e);
            }
        };
        Ok(Image {
            device: device.clone(),
            raw,
            memory: Some(memory),
            view,
            format: desc.format,
            extent: desc.extent,
            aspect,
            mip_levels: desc.mip_levels.max(1),
            layers,
            name: name.into(),
        })
    }

    /// A view of one aspect (e.g. the depth aspect of a depth/stencil image for an input attachment).
    pub fn aspect_view(&self, aspect: vk::ImageAspectFlags, name: &str) -> Result<ImageView> {
        ImageView::new(&self.device, self.raw, self.format, aspect, self.mip_levels, name)
    }

    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default()
            .aspect_mask(self.aspect)
            .level_count(self.mip_levels)
            .layer_count(self.layers)
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // The view field drops after this body: destroy it first explicitly.
        self.view.destroy_now();
        // SAFETY: the owner guarantees the GPU no longer uses this image.
        unsafe { self.device.raw.destroy_image(self.raw, None) };
        if let Some(m) = self.memory.take() {
            free_image_memory(&self.device, m);
        }
    }
}

fn allocate_image_memory(device: &Arc<Device>, image: vk::Image, desc: &ImageDesc<'_>) -> Result<ImageMemory> {
    // SAFETY: image was just created on this device.
    let requirements = unsafe { device.raw.get_image_memory_requirements(image) };
    let detail = image_detail(desc);
    let request = Request { name: desc.name, detail: &detail, requirements, location: MemoryLocation::GpuOnly };
    if desc.lazy && desc.usage.contains(vk::ImageUsageFlags::TRANSIENT_ATTACHMENT) {
        let lazy = vk::MemoryPropertyFlags::LAZILY_ALLOCATED;
        if let Some(index) = device.memory_type(requirements.memory_type_bits, lazy) {
            let info = vk::MemoryAllocateInfo::default().allocation_size(requirements.size).memory_type_index(index);
            // SAFETY: valid allocate info for a memory type of this device.
            let mem = unsafe { device.raw.allocate_memory(&info, None) }.map_err(|r| match r {
                vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => {
                    request.out_of_memory(device, Some(device.heap_of_type(index)))
                }
                r => map_result(format!("vkAllocateMemory (lazy) {}", desc.name), r),
            })?;
            device.name(mem, &format!("{} (lazily allocated)", desc.name));
            return Ok(ImageMemory::Lazy(mem));
        }
    }
    request.check(device)?;
    device
        .allocator()
        .allocate(&AllocationCreateDesc {
            name: desc.name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })
        .map(ImageMemory::Allocator)
        .map_err(|e| request.error(device, e))
}

/// `1, 4`: the sample counts of a mask, for messages.
pub fn sample_count_list(counts: vk::SampleCountFlags) -> String {
    let list: Vec<String> = (0..7)
        .map(|b| 1u32 << b)
        .filter(|&n| counts.contains(vk::SampleCountFlags::from_raw(n)))
        .map(|n| n.to_string())
        .collect();
    list.join(", ")
}

/// `16384x16384 R32G32B32A32_SFLOAT image`, for errors.
fn image_detail(desc: &ImageDesc<'_>) -> String {
    let mips = if desc.mip_levels > 1 { format!(", {} mip levels", desc.mip_levels) } else { String::new() };
    let ms = if desc.samples > 1 { format!(", {} samples", desc.samples) } else { String::new() };
    format!("{}x{} {:?} image{mips}{ms}", desc.extent.width, desc.extent.height, desc.format)
}

/// Checks an image against the device before creating it, so that a request the device
/// cannot hold fails with a clear error instead of inside the driver (or with a validation
/// message): the format and usage must be supported, the extent and the estimated size
/// within the format's limits, and the size within the largest device-local heap.
fn check_image(device: &Device, desc: &ImageDesc<'_>) -> Result<()> {
    let detail = image_detail(desc);
    // SAFETY: valid physical device and parameters.
    let props = unsafe {
        device.instance.raw.get_physical_device_image_format_properties(
            device.physical,
            desc.format,
            vk::ImageType::TYPE_2D,
            vk::ImageTiling::OPTIMAL,
            desc.usage,
            vk::ImageCreateFlags::empty(),
        )
    };
    let props = match props {
        Ok(p) => p,
        Err(vk::Result::ERROR_FORMAT_NOT_SUPPORTED) => {
            return Err(Error::Unsupported(format!(
                "{} cannot make {} ({detail}): {:?} images with usage {:?} are not supported",
                device.info.name, desc.name, desc.format, desc.usage
            )));
        }
        Err(r) => return Err(map_result(format!("vkGetPhysicalDeviceImageFormatProperties {}", desc.name), r)),
    };
    let (w, h) = (desc.extent.width, desc.extent.height);
    if w > props.max_extent.width || h > props.max_extent.height || desc.mip_levels.max(1) > props.max_mip_levels {
        return Err(Error::Unsupported(format!(
            "{} ({detail}) is too large: {} makes {:?} images of at most {}x{} with {} mip levels",
            desc.name,
            device.info.name,
            desc.format,
            props.max_extent.width,
            props.max_extent.height,
            props.max_mip_levels
        )));
    }
    let samples = vk::SampleCountFlags::from_raw(desc.samples.max(1));
    if !props.sample_counts.contains(samples) {
        return Err(Error::Unsupported(format!(
            "{} ({detail}) needs {} samples per texel; {} makes {:?} images with {:?} at {} samples",
            desc.name,
            desc.samples,
            device.info.name,
            desc.format,
            desc.usage,
            sample_count_list(props.sample_counts)
        )));
    }
    let texel = u64::from(format_bytes(desc.format)) * u64::from(desc.samples.max(1));
    let bytes: u64 =
        (0..desc.mip_levels.max(1)).map(|l| texel * u64::from((w >> l).max(1)) * u64::from((h >> l).max(1))).sum();
    let heaps = device.memory_heaps();
    let device_local = |i: &usize| heaps[*i].1.contains(vk::MemoryHeapFlags::DEVICE_LOCAL);
    let largest = (0..heaps.len()).filter(device_local).max_by_key(|&i| heaps[i].0);
    if let Some(i) = largest.or_else(|| (0..heaps.len()).max_by_key(|&i| heaps[i].0)) {
        if bytes > heaps[i].0 {
            let request = Request {
                name: desc.name,
                detail: &detail,
                requirements: vk::MemoryRequirements { size: bytes, ..Default::default() },
                location: MemoryLocation::GpuOnly,
            };
            return Err(request.out_of_memory(device, Some(i as u32)));
        }
    }
    if bytes > props.max_resource_size {
        return Err(Error::Unsupported(format!(
            "{} ({detail}) needs {}; {} makes {:?} images of at most {} (maxResourceSize)",
            desc.name,
            mib(bytes),
            device.info.name,
            desc.format,
            mib(props.max_resource_size)
        )));
    }
    Ok(())
}

/// A named request for memory, for the checks before allocating and the errors after.
struct Request<'a> {
    name: &'a str,
    detail: &'a str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
}

impl Request<'_> {
    /// The heap gpu-allocator takes this request from (that of the memory type it tries
    /// first: its preferred flags for the location, then the ones it needs).
    fn heap(&self, device: &Device) -> Option<u32> {
        use vk::MemoryPropertyFlags as F;
        let host = F::HOST_VISIBLE | F::HOST_COHERENT;
        let (preferred, needed) = match self.location {
            MemoryLocation::GpuOnly => (F::DEVICE_LOCAL, F::empty()),
            MemoryLocation::CpuToGpu => (host | F::DEVICE_LOCAL, host),
            MemoryLocation::GpuToCpu => (host | F::HOST_CACHED, host),
            _ => (F::empty(), F::empty()),
        };
        let bits = self.requirements.memory_type_bits;
        let index = device.memory_type(bits, preferred).or_else(|| device.memory_type(bits, needed))?;
        Some(device.heap_of_type(index))
    }

    /// Refuses, before asking the allocator, what no allocation can hold: more than the
    /// heap (out of memory) or more than `maxMemoryAllocationSize` (a device limit).
    fn check(&self, device: &Device) -> Result<()> {
        let size = self.requirements.size;
        let heap = self.heap(device);
        if let Some(h) = heap {
            if size > device.memory_heaps()[h as usize].0 {
                return Err(self.out_of_memory(device, heap));
            }
        }
        let max = device.caps.max_memory_allocation_size;
        if max > 0 && size > max {
            return Err(Error::Unsupported(format!(
                "{} ({}) needs {} in one allocation; {} allocates at most {} at once (maxMemoryAllocationSize)",
                self.name,
                self.detail,
                mib(size),
                device.info.name,
                mib(max)
            )));
        }
        Ok(())
    }

    /// The error of a failed allocation: out of memory with the sizes, or the allocator's error.
    fn error(&self, device: &Device, e: AllocationError) -> Error {
        match e {
            AllocationError::OutOfMemory => self.out_of_memory(device, self.heap(device)),
            e => Error::Alloc { name: self.name.into(), source: e },
        }
    }

    /// [`Error::OutOfMemory`] for this request from heap `heap`. What the allocator already
    /// holds is told only on a one-heap device, where it is all in that heap.
    fn out_of_memory(&self, device: &Device, heap: Option<u32>) -> Error {
        let heaps = device.memory_heaps();
        let allocated = || (heaps.len() == 1).then(|| device.allocator().generate_report().total_capacity_bytes);
        Error::out_of_memory(OutOfMemory {
            resource: self.name.into(),
            detail: self.detail.into(),
            host: false,
            requested: Some(self.requirements.size),
            heap: heap.map(|index| HeapUse { index, size: heaps[index as usize].0, allocated: allocated() }),
        })
    }
}

/// Bytes per texel of the formats vkdefer uses (depth/stencil: both aspects; others: 4).
pub fn format_bytes(format: vk::Format) -> u32 {
    match format {
        vk::Format::R8_UNORM | vk::Format::R8_SNORM | vk::Format::S8_UINT => 1,
        vk::Format::R8G8_UNORM | vk::Format::R16_SFLOAT | vk::Format::R16_UNORM | vk::Format::D16_UNORM => 2,
        vk::Format::R8G8B8A8_SRGB
        | vk::Format::R8G8B8A8_UNORM
        | vk::Format::R8G8B8A8_SNORM
        | vk::Format::B8G8R8A8_SRGB
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::A2B10G10R10_UNORM_PACK32
        | vk::Format::B10G11R11_UFLOAT_PACK32
        | vk::Format::R16G16_SNORM
        | vk::Format::R16G16_UNORM
        | vk::Format::R16G16_SFLOAT
        | vk::Format::R32_SFLOAT
        | vk::Format::R32_UINT
        | vk::Format::D32_SFLOAT
        | vk::Format::D24_UNORM_S8_UINT => 4,
        vk::Format::R16G16B16A16_SFLOAT
        | vk::Format::R16G16B16A16_UNORM
        | vk::Format::R16G16B16A16_SNORM
        | vk::Format::R32G32_SFLOAT => 8,
        vk::Format::R32G32B32A32_SFLOAT | vk::Format::R32G32B32A32_UINT => 16,
        vk::Format::D32_SFLOAT_S8_UINT => 5,
        _ => 4,
    }
}

fn free_image_memory(device: &Device, memory: ImageMemory) {
    match memory {
        ImageMemory::Allocator(a) => {
            let _ = device.allocator().free(a);
        }
        // SAFETY: the image bound to it is destroyed (callers destroy the image first).
        ImageMemory::Lazy(m) => unsafe { device.raw.free_memory(m, None) },
    }
}
