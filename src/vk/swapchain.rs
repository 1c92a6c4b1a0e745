//! Window surface and swapchain, with per-image "render finished" semaphores.
//!
//! The semaphore a submission signals for present is indexed by *swapchain image*, not by
//! frame in flight: the presentation engine may still hold a per-frame semaphore when the
//! same frame slot comes round again, which validation reports as reuse of a semaphore in use.

use super::device::Device;
use super::error::{map_result, Context, Error, Result};
use super::instance::Instance;
use super::pipeline::ImageView;
use ash::vk;
use std::sync::Arc;

/// A `VkSurfaceKHR` for a window.
pub struct Surface {
    instance: Arc<Instance>,
    pub(crate) loader: ash::khr::surface::Instance,
    pub raw: vk::SurfaceKHR,
}

impl Surface {
    /// # Safety
    /// The window behind the handles must outlive the surface.
    pub unsafe fn new(
        instance: &Arc<Instance>,
        display: raw_window_handle::RawDisplayHandle,
        window: raw_window_handle::RawWindowHandle,
    ) -> Result<Surface> {
        // SAFETY: the caller guarantees the handles are valid for the surface's lifetime.
        let raw = unsafe { ash_window::create_surface(&instance.entry, &instance.raw, display, window, None) }
            .ctx("vkCreate*SurfaceKHR")?;
        let loader = ash::khr::surface::Instance::new(&instance.entry, &instance.raw);
        Ok(Surface { instance: instance.clone(), loader, raw })
    }

    pub fn supports(&self, device: &Device) -> bool {
        // SAFETY: valid physical device and surface of the same instance.
        unsafe { self.loader.get_physical_device_surface_support(device.physical, device.queue_family, self.raw) }
            .unwrap_or(false)
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        let _ = &self.instance;
        // SAFETY: every swapchain of this surface holds an Arc<Surface> and is gone.
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}

/// Result of acquiring an image.
pub enum Acquired {
    Image {
        index: u32,
        suboptimal: bool,
    },
    /// The surface changed: recreate the swapchain.
    Outdated,
}

pub struct Swapchain {
    device: Arc<Device>,
    surface: Arc<Surface>,
    loader: ash::khr::swapchain::Device,
    pub raw: vk::SwapchainKHR,
    pub images: Vec<vk::Image>,
    pub views: Vec<ImageView>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub present_mode: vk::PresentModeKHR,
    /// One per swapchain image, signalled by the frame that renders into it.
    pub render_finished: Vec<vk::Semaphore>,
}

impl Swapchain {
    /// Creates a swapchain of `wanted` size (clamped to the surface's limits), replacing `old`.
    pub fn new(
        device: &Arc<Device>,
        surface: &Arc<Surface>,
        wanted: vk::Extent2D,
        vsync: bool,
        old: Option<&Swapchain>,
    ) -> Result<Swapchain> {
        let (pd, s) = (device.physical, surface.raw);
        // SAFETY: valid physical device and surface.
        let (caps, formats, modes) = unsafe {
            (
                surface
                    .loader
                    .get_physical_device_surface_capabilities(pd, s)
                    .ctx("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_formats(pd, s)
                    .ctx("vkGetPhysicalDeviceSurfaceFormatsKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_present_modes(pd, s)
                    .ctx("vkGetPhysicalDeviceSurfacePresentModesKHR")?,
            )
        };
        let (format, present_mode, extent) = choose(&caps, &formats, &modes, wanted, vsync)?;
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let usage =
            vk::ImageUsageFlags::COLOR_ATTACHMENT | (caps.supported_usage_flags & vk::ImageUsageFlags::TRANSFER_SRC);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(s)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(old.map(|o| o.raw).unwrap_or_default());
        let loader = ash::khr::swapchain::Device::new(&device.instance.raw, &device.raw);
        // SAFETY: valid create info; `old` is retired by this call.
        let raw = unsafe { loader.create_swapchain(&info, None) }.ctx("vkCreateSwapchainKHR")?;
        device.name(raw, "swapchain");
        // SAFETY: raw was just created.
        let images = unsafe { loader.get_swapchain_images(raw) }.ctx("vkGetSwapchainImagesKHR")?;
        let mut sc = Swapchain {
            device: device.clone(),
            surface: surface.clone(),
            loader,
            raw,
            images: images.clone(),
            views: Vec::new(),
            format: format.format,
            extent,
            present_mode,
            render_finished: Vec::new(),
        };
        for (i, &img) in images.iter().enumerate() {
            sc.views.push(ImageView::new(
                device,
                img,
                format.format,
                vk::ImageAspectFlags::COLOR,
                1,
                &format!("swapchain image {i}"),
            )?);
            // SAFETY: valid create info.
            let sem = unsafe { device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
                .ctx("vkCreateSemaphore")?;
            device.name(sem, &format!("render finished {i}"));
            sc.render_finished.push(sem);
        }
        Ok(sc)
    }

    pub fn acquire(&self, signal: vk::Semaphore) -> Result<Acquired> {
        // SAFETY: valid swapchain and unsignalled semaphore.
        match unsafe { self.loader.acquire_next_image(self.raw, u64::MAX, signal, vk::Fence::null()) } {
            Ok((index, suboptimal)) => Ok(Acquired::Image { index, suboptimal }),
            Err(r) => match map_result("vkAcquireNextImageKHR", r) {
                e if e.is_outdated() => Ok(Acquired::Outdated),
                e => Err(e),
            },
        }
    }

    /// Presents `index`; `Ok(true)` means the swapchain should be recreated.
    pub fn present(&self, index: u32) -> Result<bool> {
        let waits = [self.render_finished[index as usize]];
        let swapchains = [self.raw];
        let indices = [index];
        let info =
            vk::PresentInfoKHR::default().wait_semaphores(&waits).swapchains(&swapchains).image_indices(&indices);
        let q = self.device.queue();
        // SAFETY: the queue is locked; index was acquired and rendered.
        match unsafe { self.loader.queue_present(*q, &info) } {
            Ok(suboptimal) => Ok(suboptimal),
            Err(r) => match map_result("vkQueuePresentKHR", r) {
                e if e.is_outdated() => Ok(true),
                e => Err(e),
            },
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        let _ = self.device.wait_idle();
        for s in self.render_finished.drain(..) {
            // SAFETY: the device is idle.
            unsafe { self.device.raw.destroy_semaphore(s, None) };
        }
        self.views.clear();
        let _ = &self.surface;
        // SAFETY: the device is idle; images are owned by the swapchain.
        unsafe { self.loader.destroy_swapchain(self.raw, None) };
    }
}

/// The surface format (B8G8R8A8 or R8G8B8A8 sRGB), the present mode (FIFO with `vsync`, else
/// MAILBOX or IMMEDIATE where offered) and the extent (the surface's, or `wanted` clamped).
fn choose(
    caps: &vk::SurfaceCapabilitiesKHR,
    formats: &[vk::SurfaceFormatKHR],
    modes: &[vk::PresentModeKHR],
    wanted: vk::Extent2D,
    vsync: bool,
) -> Result<(vk::SurfaceFormatKHR, vk::PresentModeKHR, vk::Extent2D)> {
    let format = formats
        .iter()
        .find(|f| f.format == vk::Format::B8G8R8A8_SRGB && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR)
        .or_else(|| formats.iter().find(|f| f.format == vk::Format::R8G8B8A8_SRGB))
        .copied()
        .ok_or_else(|| Error::Unsupported("the surface offers no sRGB format".into()))?;
    let present_mode = if vsync {
        vk::PresentModeKHR::FIFO
    } else {
        [vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE]
            .into_iter()
            .find(|m| modes.contains(m))
            .unwrap_or(vk::PresentModeKHR::FIFO)
    };
    let extent = if caps.current_extent.width != u32::MAX {
        caps.current_extent
    } else {
        vk::Extent2D {
            width: wanted.width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
            height: wanted.height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
        }
    };
    Ok((format, present_mode, extent))
}
