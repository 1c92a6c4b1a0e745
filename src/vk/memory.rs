//! Buffers and images, each owning its handle and its gpu-allocator allocation.

use super::command::CommandContext;
use super::device::Device;
use super::error::{Context, Error, Result};
use super::pipeline::ImageView;
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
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
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: not bound or used yet.
                unsafe { device.raw.destroy_buffer(raw, None) };
                return Err(Error::Alloc { name: name.into(), source: e });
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
        staging.mapped_mut().ok_or_else(|| Error::Unsupported("staging memory is not host-visible".into()))?
            [..data.len()]
            .copy_from_slice(data);
        let ctx = CommandContext::new(device, "upload")?;
        ctx.run(|cmd| {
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
        let slice =
            self.mapped_mut().ok_or_else(|| Error::Unsupported(format!("buffer {name} is not host-visible")))?;
        slice
            .get_mut(offset..offset + bytes.len())
            .ok_or_else(|| {
                Error::Unsupported(format!("write of {} bytes at {offset} overflows buffer {name}", bytes.len()))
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

/// How to make an image.
#[derive(Clone, Debug)]
pub struct ImageDesc<'a> {
    pub name: &'a str,
    pub extent: vk::Extent2D,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub mip_levels: u32,
    /// Back a TRANSIENT_ATTACHMENT image with lazily-allocated memory when the device has it
    /// (tile-based GPUs: the memory may never be committed). gpu-allocator has no location for
    /// it, so such images get a dedicated `vkAllocateMemory`.
    pub lazy: bool,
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
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.extent.width, height: desc.extent.height, depth: 1 })
            .mip_levels(desc.mip_levels.max(1))
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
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
            return Err(Error::Call { what: format!("vkBindImageMemory {name}"), result: r });
        }
        device.name(raw, name);
        let aspect = aspect_of(desc.format);
        let view =
            match ImageView::new(device, raw, desc.format, aspect, desc.mip_levels.max(1), &format!("{name} view")) {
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
            name: name.into(),
        })
    }

    /// A view of one aspect (e.g. the depth aspect of a depth/stencil image for an input attachment).
    pub fn aspect_view(&self, aspect: vk::ImageAspectFlags, name: &str) -> Result<ImageView> {
        ImageView::new(&self.device, self.raw, self.format, aspect, self.mip_levels, name)
    }

    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default().aspect_mask(self.aspect).level_count(self.mip_levels).layer_count(1)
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
    if desc.lazy && desc.usage.contains(vk::ImageUsageFlags::TRANSIENT_ATTACHMENT) {
        let lazy = vk::MemoryPropertyFlags::LAZILY_ALLOCATED;
        if let Some(index) = device.memory_type(requirements.memory_type_bits, lazy) {
            let info = vk::MemoryAllocateInfo::default().allocation_size(requirements.size).memory_type_index(index);
            // SAFETY: valid allocate info for a memory type of this device.
            let mem = unsafe { device.raw.allocate_memory(&info, None) }
                .ctx(format!("vkAllocateMemory (lazy) {}", desc.name))?;
            device.name(mem, &format!("{} (lazily allocated)", desc.name));
            return Ok(ImageMemory::Lazy(mem));
        }
    }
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
        .map_err(|e| Error::Alloc { name: desc.name.into(), source: e })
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
