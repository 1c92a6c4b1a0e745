//! Physical-device selection, the logical device, its queue and the allocator.

use super::debug::Label;
use super::error::{Context, Error, Result};
use super::instance::Instance;
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_char, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex, MutexGuard};

/// Which physical device to use: `--device NAME-or-index`.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum DeviceChoice {
    /// Discrete > integrated > virtual > CPU.
    #[default]
    Auto,
    /// Index in enumeration order (as `vkdefer devices` prints it).
    Index(usize),
    /// Case-insensitive substring of the device name.
    Name(String),
}

impl std::str::FromStr for DeviceChoice {
    type Err = std::convert::Infallible;
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        Ok(match s.trim() {
            "" | "auto" => DeviceChoice::Auto,
            t => t.parse::<usize>().map(DeviceChoice::Index).unwrap_or_else(|_| DeviceChoice::Name(t.to_owned())),
        })
    }
}

/// What selection knows about a physical device.
#[derive(Clone, Debug)]
pub struct PhysicalDeviceInfo {
    pub index: usize,
    pub name: String,
    pub kind: vk::PhysicalDeviceType,
    pub api_version: u32,
}

impl std::fmt::Display for PhysicalDeviceInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.kind {
            vk::PhysicalDeviceType::DISCRETE_GPU => "discrete",
            vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated",
            vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual",
            vk::PhysicalDeviceType::CPU => "cpu",
            _ => "other",
        };
        write!(
            f,
            "{}: {} ({kind}, Vulkan {}.{})",
            self.index,
            self.name,
            vk::api_version_major(self.api_version),
            vk::api_version_minor(self.api_version)
        )
    }
}

fn rank(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 4,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 1,
        _ => 0,
    }
}

/// Optional device capabilities the renderer adapts to.
#[derive(Clone, Copy, Debug, Default)]
pub struct Capabilities {
    pub pipeline_statistics: bool,
    /// Occlusion queries return exact sample counts.
    pub occlusion_precise: bool,
    pub fill_mode_non_solid: bool,
    /// Per-sample shading (`gl_SampleID`), for MSAA's complex pixels.
    pub sample_rate_shading: bool,
    pub sampler_anisotropy: bool,
    /// Colour attachments of one pipeline may blend (and mask) differently: TAA's still
    /// geometry pipeline leaves the motion target unwritten.
    pub independent_blend: bool,
    /// Fragment shaders may write storage buffers (the auto-exposure meter).
    pub fragment_stores: bool,
    pub timestamp_period_ns: f32,
    pub timestamps: bool,
    pub max_image_dimension_2d: u32,
    pub max_color_attachments: u32,
    pub max_input_attachments: u32,
    /// Texels one texel-buffer view may hold (`maxTexelBufferElements`, at least 65,536).
    pub max_texel_buffer_elements: u32,
    pub max_anisotropy: f32,
    pub lazily_allocated_memory: bool,
    /// The largest single memory allocation (`maxMemoryAllocationSize`), in bytes.
    pub max_memory_allocation_size: u64,
}

/// The logical device with its one graphics queue and the memory allocator.
pub struct Device {
    pub(crate) instance: Arc<Instance>,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) raw: ash::Device,
    queue: Mutex<vk::Queue>,
    pub(crate) queue_family: u32,
    /// Shared (`Arc`) so that a UI renderer (egui-ash-renderer) can allocate from it too; its
    /// clones must be gone before the device drops.
    pub(crate) allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Device>,
    pub info: PhysicalDeviceInfo,
    pub caps: Capabilities,
    pub depth_format: vk::Format,
    pub(crate) memory_props: vk::PhysicalDeviceMemoryProperties,
    pub(crate) creations: super::record::CreationLog,
}

impl Device {
    /// Lists the physical devices that can run vkdefer (Vulkan 1.2, a graphics queue).
    pub fn enumerate(instance: &Instance) -> Result<Vec<PhysicalDeviceInfo>> {
        // SAFETY: valid instance.
        let list = unsafe { instance.raw.enumerate_physical_devices() }.ctx("vkEnumeratePhysicalDevices")?;
        Ok(list
            .iter()
            .enumerate()
            .map(|(index, &pd)| {
                // SAFETY: pd comes from this instance.
                let p = unsafe { instance.raw.get_physical_device_properties(pd) };
                PhysicalDeviceInfo {
                    index,
                    name: p.device_name_as_c_str().map(|c| c.to_string_lossy().into_owned()).unwrap_or_default(),
                    kind: p.device_type,
                    api_version: p.api_version,
                }
            })
            .collect())
    }

    /// Picks a physical device and opens it. `extensions`: extra device extensions (swapchain).
    pub fn new(instance: Arc<Instance>, choice: &DeviceChoice, extensions: &[&'static CStr]) -> Result<Arc<Device>> {
        // SAFETY: valid instance.
        let physicals = unsafe { instance.raw.enumerate_physical_devices() }.ctx("vkEnumeratePhysicalDevices")?;
        let infos = Device::enumerate(&instance)?;
        if infos.is_empty() {
            return Err(Error::NoDevice("the Vulkan loader reports no physical device (is mesa-vulkan-drivers or a GPU driver installed? is VK_DRIVER_FILES/VK_ICD_FILENAMES set to a missing file?)".into()));
        }
        let info = choose(&instance, &physicals, &infos, choice)?;
        let physical = physicals[info.index];
        let queue_family = graphics_family(&instance, physical).unwrap_or(0);

        let (caps, memory_props) = capabilities(&instance, physical, queue_family);
        let enabled = vk::PhysicalDeviceFeatures::default()
            .pipeline_statistics_query(caps.pipeline_statistics)
            .occlusion_query_precise(caps.occlusion_precise)
            .fill_mode_non_solid(caps.fill_mode_non_solid)
            .sample_rate_shading(caps.sample_rate_shading)
            .sampler_anisotropy(caps.sampler_anisotropy)
            .independent_blend(caps.independent_blend)
            .fragment_stores_and_atomics(caps.fragment_stores);

        // SAFETY: as above.
        let dev_exts = unsafe { instance.raw.enumerate_device_extension_properties(physical) }
            .ctx("vkEnumerateDeviceExtensionProperties")?;
        for e in extensions {
            if !dev_exts.iter().any(|d| d.extension_name_as_c_str() == Ok(*e)) {
                return Err(Error::Unsupported(format!("{} lacks device extension {e:?}", info.name)));
            }
        }
        let ext_names: Vec<*const c_char> = extensions.iter().map(|e| e.as_ptr()).collect();
        let priorities = [1.0f32];
        let queues =
            [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        let dinfo = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_extension_names(&ext_names)
            .enabled_features(&enabled);
        // SAFETY: pointers in dinfo outlive the call.
        let raw = unsafe { instance.raw.create_device(physical, &dinfo, None) }.ctx("vkCreateDevice")?;
        // SAFETY: family/index were requested above.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };

        // Non-exhaustive since gpu-allocator 0.28: start from the defaults.
        let mut debug_settings = gpu_allocator::AllocatorDebugSettings::default();
        debug_settings.log_leaks_on_shutdown = true;
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: physical,
            debug_settings,
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { raw.destroy_device(None) };
                return Err(Error::Alloc { name: "allocator".into(), source: e });
            }
        };
        let debug_utils =
            instance.debug_utils.as_ref().map(|_| ash::ext::debug_utils::Device::new(&instance.raw, &raw));

        let depth_format = [vk::Format::D32_SFLOAT_S8_UINT, vk::Format::D24_UNORM_S8_UINT]
            .into_iter()
            .find(|&f| {
                // SAFETY: valid physical device.
                let p = unsafe { instance.raw.get_physical_device_format_properties(physical, f) };
                p.optimal_tiling_features.contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
            })
            .unwrap_or(vk::Format::D32_SFLOAT_S8_UINT);

        let device = Arc::new(Device {
            instance,
            physical,
            raw,
            queue: Mutex::new(queue),
            queue_family,
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
            debug_utils,
            info,
            caps,
            depth_format,
            memory_props,
            creations: Default::default(),
        });
        device.name(queue, "graphics queue");
        Ok(device)
    }

    /// Writes descriptor sets. The caller makes sure no pending command buffer uses them.
    pub fn update_descriptor_sets(&self, writes: &[vk::WriteDescriptorSet<'_>]) {
        // SAFETY: the writes name live sets, buffers, views and samplers (the caller's
        // contract), and the sets are not in use by the GPU.
        unsafe { self.raw.update_descriptor_sets(writes, &[]) };
    }

    /// Writes one image descriptor per binding of `set`, binding `i` from `images[i]`
    /// (descriptor type, view, layout, sampler or null) — every binding, as lavapipe needs.
    /// The caller makes sure no pending command buffer uses the set.
    pub fn write_image_set(
        &self,
        set: vk::DescriptorSet,
        images: &[(vk::DescriptorType, vk::ImageView, vk::ImageLayout, vk::Sampler)],
    ) {
        let infos: Vec<[vk::DescriptorImageInfo; 1]> = images
            .iter()
            .map(|&(_, view, layout, sampler)| {
                [vk::DescriptorImageInfo::default().image_view(view).image_layout(layout).sampler(sampler)]
            })
            .collect();
        let writes: Vec<_> = images
            .iter()
            .zip(&infos)
            .enumerate()
            .map(|(b, ((ty, ..), info))| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(b as u32)
                    .descriptor_type(*ty)
                    .image_info(info)
            })
            .collect();
        self.update_descriptor_sets(&writes);
    }

    /// The `ash` device, for a library that records and creates Vulkan objects itself (the
    /// demo overlay's renderer).
    ///
    /// # Safety
    /// What the caller creates through it is its own: destroyed before this device is, and
    /// out of the validation record of `Device::created`. It must not destroy or change
    /// objects that `vk` owns.
    pub unsafe fn raw(&self) -> &ash::Device {
        &self.raw
    }
    pub fn instance(&self) -> &Arc<Instance> {
        &self.instance
    }
    pub fn physical(&self) -> vk::PhysicalDevice {
        self.physical
    }
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }

    /// The queue, locked for a submit or present.
    pub fn queue(&self) -> MutexGuard<'_, vk::Queue> {
        self.queue.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The memory allocator itself, for a library that allocates through it (the overlay's
    /// egui renderer). Drop every clone before the device: the device reports one still alive.
    pub fn shared_allocator(&self) -> Arc<Mutex<Allocator>> {
        Arc::clone(&self.allocator)
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Names a Vulkan object for validation messages and capture tools.
    pub fn name<H: vk::Handle>(&self, handle: H, name: &str) {
        if let Some(du) = &self.debug_utils {
            let name = CString::new(name).unwrap_or_default();
            let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
            // SAFETY: handle belongs to this device.
            let _ = unsafe { du.set_debug_utils_object_name(&info) };
        }
    }

    /// Starts (clearing what was recorded) or stops recording the images and render passes
    /// this device creates, as passed to Vulkan: see [`Device::creations`].
    pub fn record_creations(&self, on: bool) {
        self.creations.set(on);
    }

    /// The images and render passes created while recording was on, in order.
    pub fn creations(&self) -> Vec<super::Created> {
        self.creations.get()
    }

    /// Opens a debug label on a recording command buffer; it closes when dropped.
    pub fn label(&self, cmd: vk::CommandBuffer, name: &str) -> Label<'_> {
        Label::begin(self.debug_utils.as_ref(), cmd, name)
    }

    /// The sample counts optimal-tiling 2D images of `format` with `usage` may have (empty
    /// when the device cannot make them at all).
    pub fn sample_counts(&self, format: vk::Format, usage: vk::ImageUsageFlags) -> vk::SampleCountFlags {
        // SAFETY: valid physical device and parameters.
        unsafe {
            self.instance.raw.get_physical_device_image_format_properties(
                self.physical,
                format,
                vk::ImageType::TYPE_2D,
                vk::ImageTiling::OPTIMAL,
                usage,
                vk::ImageCreateFlags::empty(),
            )
        }
        .map_or(vk::SampleCountFlags::empty(), |p| p.sample_counts)
    }

    pub fn format_features(&self, format: vk::Format) -> vk::FormatFeatureFlags {
        // SAFETY: valid physical device.
        unsafe { self.instance.raw.get_physical_device_format_properties(self.physical, format) }
            .optimal_tiling_features
    }

    /// A memory type allowed by `bits` with all of `flags`.
    pub(crate) fn memory_type(&self, bits: u32, flags: vk::MemoryPropertyFlags) -> Option<u32> {
        let p = &self.memory_props;
        (0..p.memory_type_count)
            .find(|&i| bits & (1 << i) != 0 && p.memory_types[i as usize].property_flags.contains(flags))
    }

    /// The memory heaps: (size in bytes, flags).
    pub fn memory_heaps(&self) -> Vec<(u64, vk::MemoryHeapFlags)> {
        let p = &self.memory_props;
        p.memory_heaps[..p.memory_heap_count as usize].iter().map(|h| (h.size, h.flags)).collect()
    }

    /// The heap of memory type `index`.
    pub(crate) fn heap_of_type(&self, index: u32) -> u32 {
        self.memory_props.memory_types[index as usize].heap_index
    }

    pub fn wait_idle(&self) -> Result<()> {
        // SAFETY: valid device.
        unsafe { self.raw.device_wait_idle() }.ctx("vkDeviceWaitIdle")
    }

    /// Submits command buffers to the queue.
    pub fn submit(&self, submits: &[vk::SubmitInfo<'_>], fence: vk::Fence) -> Result<()> {
        let q = self.queue();
        // SAFETY: command buffers are executable; the queue is externally synchronized by the lock.
        unsafe { self.raw.queue_submit(*q, submits, fence) }.ctx("vkQueueSubmit")
    }
}

fn graphics_family(instance: &Instance, pd: vk::PhysicalDevice) -> Option<u32> {
    // SAFETY: pd comes from this instance.
    let q = unsafe { instance.raw.get_physical_device_queue_family_properties(pd) };
    q.iter().position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS)).map(|i| i as u32)
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: the last owner; nothing else uses the device now.
        unsafe {
            let _ = self.raw.device_wait_idle();
        }
        let report = self.allocator().generate_report();
        for a in &report.allocations {
            self.instance.messages().push(super::ValidationMessage {
                severity: vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                kind: vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION,
                id: "vkdefer-allocation-leak".into(),
                text: format!("allocation {:?} ({} bytes) still alive at device destruction", a.name, a.size),
            });
        }
        if Arc::strong_count(&self.allocator) > 1 {
            self.instance.messages().push(super::ValidationMessage {
                severity: vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                kind: vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION,
                id: "vkdefer-allocation-leak".into(),
                text: "the memory allocator is still shared at device destruction".into(),
            });
        }
        // SAFETY: dropped exactly once, before the device it allocates from.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        // SAFETY: every child object holds an Arc<Device>, so none is alive now.
        unsafe { self.raw.destroy_device(None) };
    }
}

/// The physical device `choice` names (or the best usable one), with an error listing the
/// available devices when there is none.
fn choose(
    instance: &Instance,
    physicals: &[vk::PhysicalDevice],
    infos: &[PhysicalDeviceInfo],
    choice: &DeviceChoice,
) -> Result<PhysicalDeviceInfo> {
    let usable = |i: &PhysicalDeviceInfo| -> bool {
        i.api_version >= vk::API_VERSION_1_2 && graphics_family(instance, physicals[i.index]).is_some()
    };
    let available = infos.iter().map(|i| i.to_string()).collect::<Vec<_>>().join("; ");
    let chosen = match choice {
        DeviceChoice::Auto => {
            infos.iter().filter(|i| usable(i)).max_by_key(|i| (rank(i.kind), std::cmp::Reverse(i.index)))
        }
        DeviceChoice::Index(n) => infos.get(*n),
        DeviceChoice::Name(s) => {
            let s = s.to_lowercase();
            infos.iter().find(|i| i.name.to_lowercase().contains(&s))
        }
    };
    let info = match chosen {
        Some(i) => i.clone(),
        None if *choice == DeviceChoice::Auto => {
            return Err(Error::NoDevice(format!(
                "no device supports Vulkan 1.2 with a graphics queue (found: {available})"
            )))
        }
        None => {
            let wanted = match choice {
                DeviceChoice::Index(n) => n.to_string(),
                DeviceChoice::Name(s) => s.clone(),
                DeviceChoice::Auto => unreachable!(),
            };
            return Err(Error::UnknownDevice { wanted, available });
        }
    };
    if !usable(&info) {
        return Err(Error::NoDevice(format!("{info} does not support Vulkan 1.2 with a graphics queue")));
    }
    Ok(info)
}

/// What the renderer needs to know about `physical` (features, limits, memory).
fn capabilities(
    instance: &Instance,
    physical: vk::PhysicalDevice,
    queue_family: u32,
) -> (Capabilities, vk::PhysicalDeviceMemoryProperties) {
    // SAFETY: physical comes from this instance.
    let (props, feats, memory_props) = unsafe {
        (
            instance.raw.get_physical_device_properties(physical),
            instance.raw.get_physical_device_features(physical),
            instance.raw.get_physical_device_memory_properties(physical),
        )
    };
    let mut maintenance3 = vk::PhysicalDeviceMaintenance3Properties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut maintenance3);
    // SAFETY: as above; the device supports Vulkan 1.2 (checked in selection).
    unsafe { instance.raw.get_physical_device_properties2(physical, &mut props2) };
    let max_memory_allocation_size = maintenance3.max_memory_allocation_size;
    // SAFETY: as above.
    let qprops = unsafe { instance.raw.get_physical_device_queue_family_properties(physical) };
    let caps = Capabilities {
        pipeline_statistics: feats.pipeline_statistics_query == vk::TRUE,
        occlusion_precise: feats.occlusion_query_precise == vk::TRUE,
        fill_mode_non_solid: feats.fill_mode_non_solid == vk::TRUE,
        sample_rate_shading: feats.sample_rate_shading == vk::TRUE,
        sampler_anisotropy: feats.sampler_anisotropy == vk::TRUE,
        independent_blend: feats.independent_blend == vk::TRUE,
        fragment_stores: feats.fragment_stores_and_atomics == vk::TRUE,
        timestamp_period_ns: props.limits.timestamp_period,
        timestamps: qprops[queue_family as usize].timestamp_valid_bits > 0,
        max_image_dimension_2d: props.limits.max_image_dimension2_d,
        max_color_attachments: props.limits.max_color_attachments,
        max_input_attachments: props.limits.max_per_stage_descriptor_input_attachments,
        max_texel_buffer_elements: props.limits.max_texel_buffer_elements,
        max_anisotropy: props.limits.max_sampler_anisotropy,
        lazily_allocated_memory: memory_props.memory_types[..memory_props.memory_type_count as usize]
            .iter()
            .any(|t| t.property_flags.contains(vk::MemoryPropertyFlags::LAZILY_ALLOCATED)),
        max_memory_allocation_size,
    };
    (caps, memory_props)
}
