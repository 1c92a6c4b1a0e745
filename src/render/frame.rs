//! Per-frame data: the frame uniform block (its layout mirrors `shaders/common/frame.glsl`),
//! the bindings of the frame set ([`FrameBinding`]: each buffer binding's type, stages and
//! how a slot holds it, in one place), the data the passes put for a frame
//! ([`FrameWrites`]: each pass's `prepare` puts the bindings it owns), and the frame slots
//! that upload it and hold everything else that belongs to one frame in flight (the
//! settings it was recorded with, its queries and its retire queue).

use super::clusters::ClusterLists;
use super::cookies::Cookies;
use super::environment::Environment;
use super::lights::{FrameScene, GpuLight, LightCounts};
use super::queries::{FrameQueries, QueryDecl};
use super::shadows::{ShadowAtlas, ShadowFrame, ShadowUniforms};
use super::{ClusterGrid, DebugView, LightVolumes, MsaaShading};
use crate::scene::LightKind;
use crate::vk::{self as gpu, Buffer, DescriptorPool, DescriptorSetLayout, Device, RetireQueue, TexelBuffer};
use ash::vk;
use glam::{Vec3, Vec4};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniforms {
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub inv_proj: [[f32; 4]; 4],
    pub ambient: [f32; 4],
    pub sun_dir: [f32; 4],
    pub sun_color: [f32; 4],
    pub viewport: [f32; 4],
    /// x: samples per pixel of the multisampled attachments (1: no MSAA).
    pub msaa: [u32; 4],
    /// The environment's irradiance / π as SH9 (`render::environment`).
    pub env_sh: [[f32; 4]; 9],
    /// x: the prefiltered cube's last mip, y: the environment's intensity.
    pub env_params: [f32; 4],
    /// The unjittered projection times the view (`proj` and `inv_proj` carry the TAA jitter).
    pub view_proj: [[f32; 4]; 4],
    /// The last frame's unjittered `view_proj` (TAA's motion; this frame's without TAA).
    pub prev_view_proj: [[f32; 4]; 4],
    /// xy: the sub-pixel jitter of `proj` in NDC units (0 without TAA); z: the mip bias of
    /// material textures with TAA (log2 of the render scale: 0 at full size).
    pub jitter: [f32; 4],
}

/// What TAA adds to a frame: the jitter of its projection and the camera of the last frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TemporalFrame {
    /// The projection's offset in NDC units (2 / size per pixel).
    pub jitter: glam::Vec2,
    /// The last frame's unjittered projection times view (this frame's after a cut).
    pub prev_view_proj: glam::Mat4,
    /// The material textures' mip bias: log2 of the render scale (TAA upsamples the detail).
    pub lod_bias: f32,
    /// Neither the camera nor any draw moved since the last frame: every motion vector is 0
    /// (the TAA pass then binds its variant without reprojection).
    pub still: bool,
}

/// Frame uniforms for `scene` seen by its camera at `width × height`.
pub fn frame_uniforms_for(scene: &FrameScene, width: u32, height: u32) -> FrameUniforms {
    let camera = &scene.camera;
    let view = camera.view();
    let proj = camera.projection(width as f32 / height as f32);
    let sun = scene.lights.iter().find_map(|l| match l.kind {
        LightKind::Directional { direction } => Some((direction, l.radiance())),
        _ => None,
    });
    let (sun_dir, sun_color) = match sun {
        Some((d, c)) => (view.transform_vector3(-d).normalize().extend(0.0), c.extend(1.0)),
        None => (Vec4::Z, Vec4::ZERO),
    };
    FrameUniforms {
        view: view.to_cols_array_2d(),
        proj: proj.to_cols_array_2d(),
        inv_proj: proj.inverse().to_cols_array_2d(),
        ambient: scene.ambient.extend(0.0).into(),
        sun_dir: sun_dir.into(),
        sun_color: sun_color.into(),
        viewport: [width as f32, height as f32, 1.0 / width as f32, 1.0 / height as f32],
        msaa: [1, 0, 0, 0],
        env_sh: [[0.0; 4]; 9],
        env_params: [0.0; 4],
        view_proj: (proj * view).to_cols_array_2d(),
        prev_view_proj: (proj * view).to_cols_array_2d(),
        jitter: [0.0; 4],
    }
}

/// `u` with TAA's jitter on its projection (in clip space: x += jitter.x * w, so the image
/// moves by the sub-pixel offset and reconstructions through `inv_proj` stay exact) and the
/// last frame's camera.
pub fn with_temporal(mut u: FrameUniforms, t: &TemporalFrame) -> FrameUniforms {
    let jittered = glam::Mat4::from_translation(t.jitter.extend(0.0)) * glam::Mat4::from_cols_array_2d(&u.proj);
    u.proj = jittered.to_cols_array_2d();
    u.inv_proj = jittered.inverse().to_cols_array_2d();
    u.prev_view_proj = t.prev_view_proj.to_cols_array_2d();
    u.jitter = [t.jitter.x, t.jitter.y, t.lod_bias, 0.0];
    u
}

// --- frame slots ------------------------------------------------------------------------

/// What a frame was recorded with: the settings that may change between frames, fixed when
/// the slot is prepared so recording and reading its statistics agree.
#[derive(Clone, Copy, Debug)]
pub struct FrameParams {
    pub debug_view: DebugView,
    pub light_volumes: LightVolumes,
    /// Tonemap operator or debug display (`shaders/common/tonemap.glsl`).
    pub display_op: u32,
    /// Auto-exposure meter stride (0: no metering).
    pub meter_stride: u32,
    pub exposure: f32,
    pub background: Vec3,
    pub eye: Vec3,
    pub extent: vk::Extent2D,
    /// Lights in the scene (every kind).
    pub scene_lights: usize,
    /// Bin the point and spot lights into this grid (clustered lighting, translucent
    /// surfaces); `None`: the frame binds empty lists.
    pub clusters: Option<ClusterGrid>,
    /// Samples per pixel of the multisampled attachments (1: no MSAA).
    pub samples: u32,
    pub msaa_shading: MsaaShading,
    /// TAA on: the frame's jitter and last camera.
    pub temporal: Option<TemporalFrame>,
}

/// The bindings of the frame set (set 0), as the shaders number them (`shaders/common/`:
/// frame.glsl, lights.glsl, meter.glsl and list_meter.glsl, clusters.glsl, shadows.glsl,
/// ibl.glsl).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameBinding {
    /// The frame uniform block ([`FrameUniforms`]).
    Uniforms = 0,
    /// The light array ([`GpuLight`]s after a count).
    Lights = 1,
    /// The auto-exposure meter and the light-list read counters.
    Meter = 2,
    /// The cluster grid and light lists (`render::clusters`).
    ClusterLists = 3,
    /// The shadow atlas with its compare sampler.
    ShadowAtlas = 4,
    /// Shadow matrices and tiles ([`ShadowUniforms`]).
    ShadowUniforms = 5,
    /// The spot-light cookie strip with its sampler.
    Cookies = 6,
    /// The split-sum BRDF table (`render::environment`).
    BrdfLut = 7,
    /// The prefiltered environment cube.
    Environment = 8,
    /// TAA: the opaque draws' model matrices of the last frame (4 texels each; without TAA
    /// the light array's view stands in: no buffer), read by the geometry subpass's motion
    /// variant.
    PrevModels = 9,
}

impl FrameBinding {
    pub const ALL: [FrameBinding; 10] = [
        FrameBinding::Uniforms,
        FrameBinding::Lights,
        FrameBinding::Meter,
        FrameBinding::ClusterLists,
        FrameBinding::ShadowAtlas,
        FrameBinding::ShadowUniforms,
        FrameBinding::Cookies,
        FrameBinding::BrdfLut,
        FrameBinding::Environment,
        FrameBinding::PrevModels,
    ];

    pub fn index(self) -> u32 {
        self as u32
    }

    pub fn descriptor_type(self) -> vk::DescriptorType {
        match self {
            FrameBinding::Uniforms | FrameBinding::ShadowUniforms => vk::DescriptorType::UNIFORM_BUFFER,
            // Read-only and indexed per pixel: texel fetches, which lavapipe gathers in one
            // go where a storage-buffer read loops over the lanes (README: "What is off costs
            // nothing").
            FrameBinding::Lights | FrameBinding::ClusterLists | FrameBinding::PrevModels => {
                vk::DescriptorType::UNIFORM_TEXEL_BUFFER
            }
            FrameBinding::Meter => vk::DescriptorType::STORAGE_BUFFER,
            FrameBinding::ShadowAtlas | FrameBinding::Cookies | FrameBinding::BrdfLut | FrameBinding::Environment => {
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER
            }
        }
    }

    /// The stages that read it: the vertex stage reads the camera, the lights (volumes are
    /// placed from them) and the shadow matrices (casters); the rest is fragment work.
    fn stages(self) -> vk::ShaderStageFlags {
        match self {
            FrameBinding::Uniforms | FrameBinding::Lights | FrameBinding::ShadowUniforms => {
                vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT
            }
            FrameBinding::PrevModels => vk::ShaderStageFlags::VERTEX,
            _ => vk::ShaderStageFlags::FRAGMENT,
        }
    }

    /// One descriptor of each binding's type per set, for a pool of `sets` frame sets.
    fn pool_sizes(sets: u32) -> Vec<vk::DescriptorPoolSize> {
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for b in FrameBinding::ALL {
            match sizes.iter_mut().find(|p| p.ty == b.descriptor_type()) {
                Some(p) => p.descriptor_count += sets,
                None => sizes.push(vk::DescriptorPoolSize { ty: b.descriptor_type(), descriptor_count: sets }),
            }
        }
        sizes
    }
}

/// Bytes before the light array in the lights buffer (the count, padded).
pub const LIGHT_HEADER: usize = 16;

/// How a buffer binding of the frame set holds its data in each slot.
#[derive(Clone, Copy, Debug)]
enum Block {
    /// A uniform buffer of this many bytes.
    Uniform(usize),
    /// A storage buffer of this many bytes the CPU reads back (the meter).
    Readback(usize),
    /// A texel buffer of this format, at first this many bytes; it grows to what a frame puts.
    Texels(vk::Format, usize),
}

impl FrameBinding {
    /// How its data is held; `None` for the images (owned by the renderer).
    fn block(self) -> Option<Block> {
        use vk::Format as F;
        match self {
            FrameBinding::Uniforms => Some(Block::Uniform(std::mem::size_of::<FrameUniforms>())),
            FrameBinding::ShadowUniforms => Some(Block::Uniform(std::mem::size_of::<ShadowUniforms>())),
            FrameBinding::Meter => Some(Block::Readback(METER_BYTES)),
            FrameBinding::Lights => {
                Some(Block::Texels(F::R32G32B32A32_UINT, LIGHT_HEADER + 16 * std::mem::size_of::<GpuLight>()))
            }
            FrameBinding::ClusterLists => Some(Block::Texels(F::R32_UINT, 4 * 64)),
            FrameBinding::PrevModels => Some(Block::Texels(F::R32G32B32A32_UINT, 64)),
            FrameBinding::ShadowAtlas | FrameBinding::Cookies | FrameBinding::BrdfLut | FrameBinding::Environment => {
                None
            }
        }
    }
}

/// The meter: (log2 luminance sum in 1/64 stops, samples), then the light indices the
/// clustered pass read and those the translucent surfaces read, a u64 each.
pub const METER_BYTES: usize = 24;

/// The set-0 data one frame's passes prepared (`Pass::prepare`), merged for its slot: each
/// buffer binding's bytes come from the one pass that puts them first (passes that read the
/// same data prepare it alike, and skip it once it is there: [`FrameWrites::has`]), with what
/// they report beside it. [`FrameSlot::update`] uploads them; a binding no pass puts keeps
/// what it holds.
#[derive(Default)]
pub struct FrameWrites {
    blocks: Vec<(FrameBinding, Vec<u8>)>,
    /// With [`FrameBinding::Lights`]: the light array's counts by kind.
    pub counts: LightCounts,
    /// With [`FrameBinding::ClusterLists`]: light indices in the lists, and the CPU
    /// milliseconds the binning took.
    pub cluster_entries: usize,
    pub cluster_bin_ms: f64,
    /// With [`FrameBinding::ShadowUniforms`]: the tiles the shadow pass renders and each
    /// light's first tile (the light array names them).
    pub shadow: ShadowFrame,
}

impl FrameWrites {
    /// Whether some pass put `binding`'s data this frame.
    pub fn has(&self, binding: FrameBinding) -> bool {
        self.blocks.iter().any(|(b, _)| *b == binding)
    }

    /// `binding`'s data this frame (a buffer binding, put once).
    pub fn put<T: bytemuck::Pod>(&mut self, binding: FrameBinding, data: &[T]) {
        debug_assert!(binding.block().is_some(), "{binding:?} is not a buffer");
        debug_assert!(!self.has(binding), "{binding:?} put twice in a frame");
        self.blocks.push((binding, bytemuck::cast_slice(data).to_vec()));
    }
}

/// One buffer binding of a slot.
enum SlotBuffer {
    Plain(Buffer),
    Texels(TexelBuffer),
}

impl SlotBuffer {
    fn new(device: &Arc<Device>, binding: FrameBinding, bytes: usize, slot: u32) -> gpu::Result<SlotBuffer> {
        let name = format!("frame {binding:?} {slot}");
        Ok(match binding.block().expect("a buffer binding") {
            Block::Uniform(n) => SlotBuffer::Plain(Buffer::new(
                device,
                n as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
                &name,
            )?),
            Block::Readback(n) => SlotBuffer::Plain(Buffer::new(
                device,
                n as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuToCpu,
                &name,
            )?),
            Block::Texels(format, first) => SlotBuffer::Texels(TexelBuffer::new(
                device,
                bytes.max(first) as u64,
                format,
                MemoryLocation::CpuToGpu,
                &name,
            )?),
        })
    }

    fn buffer(&self) -> &Buffer {
        match self {
            SlotBuffer::Plain(b) => b,
            SlotBuffer::Texels(t) => &t.buffer,
        }
    }

    fn buffer_mut(&mut self) -> &mut Buffer {
        match self {
            SlotBuffer::Plain(b) => b,
            SlotBuffer::Texels(t) => &mut t.buffer,
        }
    }

    fn capacity(&self) -> usize {
        self.buffer().size as usize
    }
}

/// Per-frame-in-flight data: the CPU writes one slot while the GPU may read another's.
pub struct FrameSlot {
    index: u32,
    /// One per buffer binding of [`FrameBinding::ALL`], in that order.
    buffers: Vec<(FrameBinding, SlotBuffer)>,
    pub set: vk::DescriptorSet,
    _pool: DescriptorPool,
    /// The light array's counts by kind (`FrameWrites::counts`).
    pub counts: LightCounts,
    /// Light indices in the cluster lists (the light-list reads of the traffic model).
    pub cluster_entries: usize,
    /// CPU milliseconds this frame spent binning lights into the cluster lists.
    pub cluster_bin_ms: f64,
    pub params: Option<FrameParams>,
    pub queries: Option<FrameQueries>,
    /// Objects this slot's last frame may still use; drained after its fence.
    pub retired: RetireQueue,
    /// The tiles this slot's frame renders (`passes/shadow.rs`).
    pub shadow: ShadowFrame,
    /// The image bindings (owned by the renderer): the shadow atlas, the cookie strip, the
    /// BRDF table and the environment cube, each with its sampler.
    images: Vec<(FrameBinding, (vk::ImageView, vk::Sampler))>,
    /// The environment's uniforms (in the frame block).
    env_uniforms: ([[f32; 4]; 9], [f32; 4]),
}

impl FrameSlot {
    /// The frame set layout: every [`FrameBinding`].
    pub fn set_layout(device: &Arc<Device>) -> gpu::Result<DescriptorSetLayout> {
        let bindings: Vec<_> = FrameBinding::ALL
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.index())
                    .descriptor_type(b.descriptor_type())
                    .descriptor_count(1)
                    .stage_flags(b.stages())
            })
            .collect();
        DescriptorSetLayout::new(device, &bindings, "frame set layout")
    }

    pub fn new(
        device: &Arc<Device>,
        index: u32,
        layout: &DescriptorSetLayout,
        lights: usize,
        queries: Option<(&QueryDecl, usize, bool)>,
        shadow_atlas: &ShadowAtlas,
        cookies: &Cookies,
        environment: &Environment,
    ) -> gpu::Result<FrameSlot> {
        let pool =
            DescriptorPool::new(device, 1, &FrameBinding::pool_sizes(1), &format!("frame descriptor pool {index}"))?;
        let buffers = FrameBinding::ALL
            .iter()
            .filter(|b| b.block().is_some())
            .map(|&b| Ok((b, SlotBuffer::new(device, b, 0, index)?)))
            .collect::<gpu::Result<Vec<_>>>()?;
        let slot = FrameSlot {
            index,
            buffers,
            set: pool.allocate(&[layout.raw])?[0],
            _pool: pool,
            counts: LightCounts::default(),
            cluster_entries: 0,
            cluster_bin_ms: 0.0,
            params: None,
            queries: match queries {
                Some((decl, subpasses, counters)) => {
                    Some(FrameQueries::new(device, decl, subpasses, counters, lights)?)
                }
                None => None,
            },
            retired: RetireQueue::default(),
            shadow: ShadowFrame::default(),
            images: vec![
                (FrameBinding::ShadowAtlas, (shadow_atlas.image.view.raw, shadow_atlas.sampler.raw)),
                (FrameBinding::Cookies, (cookies.image.view.raw, cookies.sampler.raw)),
                (FrameBinding::BrdfLut, (environment.lut.view.raw, environment.sampler.raw)),
                (FrameBinding::Environment, (environment.cube.view.raw, environment.sampler.raw)),
            ],
            env_uniforms: environment.uniforms(1.0),
        };
        slot.write_set(device);
        Ok(slot)
    }

    /// Writes the frame uniforms for a frame of `scene` with `params`, then uploads what the
    /// passes prepared (`writes`), `lights` being the scene's light count (the queries).
    /// The slot's previous frame has completed (its fence was waited): what it retired is
    /// dropped now, and buffers that must grow are replaced and retired.
    pub fn update(
        &mut self,
        device: &Arc<Device>,
        scene: &FrameScene,
        params: FrameParams,
        mut writes: FrameWrites,
        lights: usize,
    ) -> gpu::Result<()> {
        self.retired.drain();
        let extent = params.extent;
        let mut u = frame_uniforms_for(scene, extent.width, extent.height);
        if let Some(t) = &params.temporal {
            u = with_temporal(u, t);
        }
        u.msaa[0] = params.samples;
        (u.env_sh, u.env_params) = self.env_uniforms;
        writes.put(FrameBinding::Uniforms, &[u]);
        let mut rewrite = false;
        for (binding, bytes) in std::mem::take(&mut writes.blocks) {
            let (_, buffer) = self.buffers.iter_mut().find(|(b, _)| *b == binding).expect("every buffer binding");
            if bytes.len() > buffer.capacity() {
                let grown = SlotBuffer::new(device, binding, bytes.len().next_power_of_two(), self.index)?;
                self.retired.retire(std::mem::replace(buffer, grown));
                rewrite = true;
            }
            buffer.buffer_mut().write(0, &bytes)?;
        }
        if rewrite {
            // The set is not in use: this slot's last frame has completed.
            self.write_set(device);
        }
        if let Some(q) = &mut self.queries {
            if let Some(old) = q.grow_lights(device, lights)? {
                self.retired.retire(old);
            }
        }
        self.counts = writes.counts;
        self.cluster_entries = writes.cluster_entries;
        self.cluster_bin_ms = writes.cluster_bin_ms;
        self.shadow = writes.shadow;
        self.params = Some(params);
        Ok(())
    }

    /// The bytes the GPU wrote into the meter (auto exposure, light-list counters) by the
    /// slot's last completed frame.
    pub fn meter(&self) -> Option<&[u8]> {
        self.buffer(FrameBinding::Meter).mapped()
    }

    fn buffer(&self, binding: FrameBinding) -> &Buffer {
        self.buffers.iter().find(|(b, _)| *b == binding).expect("every buffer binding").1.buffer()
    }

    /// Light indices the last frame's clustered pass read (0 unless it counted them).
    pub fn light_list_entries(&self) -> u64 {
        self.meter_u64(2)
    }

    /// Light indices the last frame's translucent surfaces read from their cluster lists
    /// (forward+; 0 unless it counted them).
    pub fn forward_list_entries(&self) -> u64 {
        self.meter_u64(4)
    }

    /// The 64-bit counter at words `i`, `i + 1` of the meter buffer.
    fn meter_u64(&self, i: usize) -> u64 {
        let Some(m) = self.meter() else { return 0 };
        let word = |i: usize| u32::from_ne_bytes([m[4 * i], m[4 * i + 1], m[4 * i + 2], m[4 * i + 3]]) as u64;
        word(i) | word(i + 1) << 32
    }

    /// The cluster lists of the last frame, read back from the buffer the GPU read.
    pub fn cluster_lists(&self) -> Option<ClusterLists> {
        let bytes = self.buffer(FrameBinding::ClusterLists).mapped()?;
        let words: Vec<u32> = bytes.chunks_exact(4).map(|b| u32::from_ne_bytes([b[0], b[1], b[2], b[3]])).collect();
        ClusterLists::from_words(&words)
    }

    /// Points the slot's descriptor set at its buffers and images: every binding, always
    /// (lavapipe faults on a bound set with a binding never written).
    fn write_set(&self, device: &Device) {
        let buffers: Vec<(FrameBinding, [vk::DescriptorBufferInfo; 1], [vk::BufferView; 1])> = self
            .buffers
            .iter()
            .map(|(b, buf)| {
                let info = [vk::DescriptorBufferInfo::default().buffer(buf.buffer().raw).range(vk::WHOLE_SIZE)];
                let view = [match buf {
                    SlotBuffer::Texels(t) => t.view,
                    SlotBuffer::Plain(_) => vk::BufferView::null(),
                }];
                (*b, info, view)
            })
            .collect();
        let images: Vec<(FrameBinding, [vk::DescriptorImageInfo; 1])> = self
            .images
            .iter()
            .map(|&(b, (view, sampler))| {
                let info = [vk::DescriptorImageInfo::default()
                    .sampler(sampler)
                    .image_view(view)
                    .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)];
                (b, info)
            })
            .collect();
        let writes: Vec<_> = FrameBinding::ALL
            .iter()
            .map(|&b| {
                let w = vk::WriteDescriptorSet::default()
                    .dst_set(self.set)
                    .dst_binding(b.index())
                    .descriptor_type(b.descriptor_type());
                if let Some((_, info)) = images.iter().find(|(i, _)| *i == b) {
                    return w.image_info(info);
                }
                let (_, info, view) = buffers.iter().find(|(i, ..)| *i == b).expect("a buffer or an image");
                match b.descriptor_type() {
                    vk::DescriptorType::UNIFORM_TEXEL_BUFFER => w.texel_buffer_view(view),
                    _ => w.buffer_info(info),
                }
            })
            .collect();
        device.update_descriptor_sets(&writes);
    }
}

#[cfg(test)]
mod tests {
    use super::FrameBinding;

    /// Every set-0 declaration in the shaders' common files names the binding and type that
    /// [`FrameBinding`] gives it.
    #[test]
    fn frame_bindings_follow_the_shaders() {
        let files = [
            ("frame.glsl", include_str!("../../shaders/common/frame.glsl")),
            ("lights.glsl", include_str!("../../shaders/common/lights.glsl")),
            ("meter.glsl", include_str!("../../shaders/common/meter.glsl")),
            ("list_meter.glsl", include_str!("../../shaders/common/list_meter.glsl")),
            ("clusters.glsl", include_str!("../../shaders/common/clusters.glsl")),
            ("shadows.glsl", include_str!("../../shaders/common/shadows.glsl")),
            ("ibl.glsl", include_str!("../../shaders/common/ibl.glsl")),
            ("motion.glsl", include_str!("../../shaders/common/motion.glsl")),
        ];
        let mut seen = Vec::new();
        for (file, text) in files {
            for line in text.lines().filter(|l| l.contains("set = 0, binding = ")) {
                let n: u32 = line
                    .split("binding = ")
                    .nth(1)
                    .unwrap()
                    .split(|c: char| !c.is_ascii_digit())
                    .next()
                    .unwrap()
                    .parse()
                    .unwrap();
                let b =
                    FrameBinding::ALL.iter().find(|b| b.index() == n).unwrap_or_else(|| panic!("{file}: binding {n}"));
                let ty = match b.descriptor_type() {
                    ash::vk::DescriptorType::UNIFORM_BUFFER => " uniform ",
                    ash::vk::DescriptorType::STORAGE_BUFFER => " buffer ",
                    ash::vk::DescriptorType::UNIFORM_TEXEL_BUFFER => " uniform usamplerBuffer ",
                    _ => " uniform sampler",
                };
                let sampler = line.contains(" uniform sampler");
                assert!(line.contains(ty) && (sampler == (ty == " uniform sampler")), "{file}: {line:?} is not {b:?}");
                seen.push(*b);
            }
        }
        for b in FrameBinding::ALL {
            assert!(seen.contains(&b), "no shader declares {b:?}");
        }
    }
}
