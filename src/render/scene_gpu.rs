//! The scene on the GPU: one vertex and one index buffer for every mesh, the state-sorted
//! draw lists, the materials (textures and their descriptor sets), the light-volume meshes,
//! and the pipeline layout every mesh-drawing pass shares. Built once per renderer; the
//! CPU-side meshes and decoded textures are not kept.

use super::materials::Materials;
use crate::scene::{Scene, Vertex, VolumeMesh};
use crate::vk::{self as gpu, Buffer, DescriptorSetLayout, Device, Encoder, Pipeline, PipelineLayout};
use ash::vk;
use std::sync::Arc;

/// Per-draw push constants; mirrors `shaders/common/draw.glsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DrawPush {
    pub model: [[f32; 4]; 4],
    /// rgb base colour, w the MAP_* bits.
    pub albedo: [f32; 4],
    /// Metallic, roughness, specular, occlusion strength.
    pub material: [f32; 4],
    /// x opacity; translucent draws: y, z the first index and count of its light list (bits).
    pub params: [f32; 4],
    /// rgb emitted radiance.
    pub emissive: [f32; 4],
}

/// The first MAP_* bit of draws that belong to the translucency subpass (blend alpha, unlit).
pub const TRANSLUCENT_MAP_BITS: f32 = 64.0;

/// Stages that see the scene push constants and the frame set.
pub const SCENE_STAGES: vk::ShaderStageFlags =
    vk::ShaderStageFlags::from_raw(vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw());

#[derive(Clone)]
pub struct Draw {
    /// Index into `Materials::sets`; draws are sorted by it, then by mesh.
    pub material: usize,
    /// World-space centre of the mesh bounds (translucent draws are sorted by distance).
    pub centre: glam::Vec3,
    /// World-space radius of a sphere around the bounds.
    pub radius: f32,
    pub mesh: MeshRange,
    pub push: DrawPush,
    /// The scene object it draws (`Scene::objects` index).
    pub object: usize,
    /// The model matrix the last frame drew with (TAA's object motion; `push.model` after a
    /// history reset), and the one the frame before it used: [`SceneGpu::advance_motion`].
    pub prev_model: [[f32; 4]; 4],
    pub shown_model: [[f32; 4]; 4],
}

/// Where one mesh lies in the shared vertex and index buffers.
#[derive(Clone, Copy, Debug, Default)]
pub struct MeshRange {
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
}

/// The light-volume meshes (an enclosing icosphere, then an enclosing cone) in one buffer pair.
pub struct Volumes {
    pub vertices: Buffer,
    pub indices: Buffer,
    pub sphere: MeshRange,
    pub cone: MeshRange,
}

impl Volumes {
    fn new(device: &Arc<Device>) -> gpu::Result<Volumes> {
        let sphere_mesh = VolumeMesh::enclosing_icosphere(2);
        let cone_mesh = VolumeMesh::enclosing_cone(16);
        let sphere = MeshRange { first_index: 0, index_count: sphere_mesh.indices.len() as u32, vertex_offset: 0 };
        let cone = MeshRange {
            first_index: sphere.index_count,
            index_count: cone_mesh.indices.len() as u32,
            vertex_offset: sphere_mesh.positions.len() as i32,
        };
        let pos: Vec<[f32; 3]> = sphere_mesh.positions.iter().chain(&cone_mesh.positions).copied().collect();
        let idx: Vec<u32> = sphere_mesh.indices.iter().chain(&cone_mesh.indices).copied().collect();
        Ok(Volumes {
            vertices: Buffer::with_data(
                device,
                vk::BufferUsageFlags::VERTEX_BUFFER,
                bytemuck::cast_slice(&pos),
                "light volume vertices",
            )?,
            indices: Buffer::with_data(
                device,
                vk::BufferUsageFlags::INDEX_BUFFER,
                bytemuck::cast_slice(&idx),
                "light volume indices",
            )?,
            sphere,
            cone,
        })
    }

    pub fn bind(&self, enc: &Encoder) {
        enc.bind_vertex_buffer(&self.vertices);
        enc.bind_index_buffer(&self.indices);
    }

    /// `instances` copies of `mesh` (instance index = light index from `first`).
    pub fn draw(&self, enc: &Encoder, mesh: MeshRange, instances: u32, first: u32) {
        if instances > 0 {
            enc.draw_indexed(mesh.index_count, instances, mesh.first_index, mesh.vertex_offset, first);
        }
    }
}

/// Milliseconds spent building the scene's GPU data.
#[derive(Clone, Copy, Debug, Default)]
pub struct UploadTimings {
    pub textures_ms: f64,
    pub buffers_ms: f64,
}

pub struct SceneGpu {
    pub vertices: Buffer,
    pub indices: Buffer,
    /// Opaque and alpha-tested draws, state-sorted (material, then mesh).
    pub opaque: Vec<Draw>,
    /// Translucent draws; sorted back to front per frame.
    pub translucent: Vec<Draw>,
    /// The opaque draws that emit light (their emission is added in the FORWARD subpass).
    pub emissive: Vec<Draw>,
    pub materials: Materials,
    pub volumes: Volumes,
    /// Set 0 the frame set, set 1 a material; [`DrawPush`] constants.
    pub layout: PipelineLayout,
    pub timings: UploadTimings,
    /// Some spot light has a cookie (`render::cookies`).
    pub cookies: bool,
}

impl SceneGpu {
    pub fn new(device: &Arc<Device>, scene: &Scene, frame_layout: &DescriptorSetLayout) -> gpu::Result<SceneGpu> {
        let t0 = std::time::Instant::now();
        let materials = Materials::new(device, scene)?;
        let textures_ms = t0.elapsed().as_secs_f64() * 1e3;
        let push =
            [vk::PushConstantRange::default().stage_flags(SCENE_STAGES).size(std::mem::size_of::<DrawPush>() as u32)];
        let layout =
            PipelineLayout::new(device, &[frame_layout.raw, materials.layout.raw], &push, "scene pipeline layout")?;

        let t0 = std::time::Instant::now();
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut ranges = Vec::new();
        for m in &scene.meshes {
            ranges.push(MeshRange {
                first_index: indices.len() as u32,
                index_count: m.indices.len() as u32,
                vertex_offset: vertices.len() as i32,
            });
            vertices.extend_from_slice(&m.vertices);
            indices.extend_from_slice(&m.indices);
        }
        if vertices.is_empty() {
            vertices.push(Vertex::default());
            indices.extend_from_slice(&[0, 0, 0]);
        }
        let (mut opaque, mut translucent): (Vec<Draw>, Vec<Draw>) = scene
            .objects
            .iter()
            .enumerate()
            .filter(|(_, o)| o.mesh < ranges.len() && ranges[o.mesh].index_count > 0)
            .map(|(object, o)| {
                let m = &o.material;
                // Which maps to sample (and whether the draw is unlit); mirrors MAP_* in
                // shaders/common/material.glsl. Bits from 64 up mark translucency-subpass draws.
                let blend_alpha = if m.blend { m.albedo_map } else { None };
                let unlit = m.unlit.then_some(0);
                let maps = [
                    m.alpha_map,
                    m.albedo_map,
                    m.metal_rough_map,
                    m.normal_map,
                    m.occlusion_map,
                    m.emissive_map,
                    blend_alpha,
                    unlit,
                ]
                .iter()
                .enumerate()
                .filter(|(_, t)| t.is_some())
                .fold(0u32, |bits, (i, _)| bits | (1 << i));
                let (lo, hi) = scene.meshes[o.mesh].bounds();
                // The Frobenius norm of the linear part bounds how far it stretches.
                let l = glam::Mat3::from_mat4(o.transform);
                let stretch =
                    (l.x_axis.length_squared() + l.y_axis.length_squared() + l.z_axis.length_squared()).sqrt();
                Draw {
                    material: materials.index_of(&o.material),
                    centre: o.transform.transform_point3((lo + hi) * 0.5),
                    radius: (hi - lo).length() * 0.5 * stretch,
                    mesh: ranges[o.mesh],
                    push: DrawPush {
                        model: o.transform.to_cols_array_2d(),
                        albedo: m.albedo.extend(maps as f32).into(),
                        material: [m.metallic, m.roughness, m.specular, m.occlusion_strength],
                        params: [m.opacity.clamp(0.0, 1.0), 0.0, 0.0, 0.0],
                        emissive: m.emissive.extend(0.0).into(),
                    },
                    object,
                    prev_model: o.transform.to_cols_array_2d(),
                    shown_model: o.transform.to_cols_array_2d(),
                }
            })
            .partition(|d| d.push.params[0] >= 1.0 && d.push.albedo[3] < TRANSLUCENT_MAP_BITS);
        // State-sorted submission: one pipeline per pass, then material, then mesh.
        opaque.sort_by_key(|d| (d.material, d.mesh.first_index));
        translucent.sort_by_key(|d| (d.material, d.mesh.first_index));
        let vertices = Buffer::with_data(
            device,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&vertices),
            "scene vertices",
        )?;
        let indices = Buffer::with_data(
            device,
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&indices),
            "scene indices",
        )?;
        let volumes = Volumes::new(device)?;
        let buffers_ms = t0.elapsed().as_secs_f64() * 1e3;
        let emissive = opaque.iter().filter(|d| d.push.emissive[..3].iter().any(|&e| e > 0.0)).cloned().collect();
        Ok(SceneGpu {
            vertices,
            indices,
            opaque,
            translucent,
            emissive,
            materials,
            volumes,
            layout,
            timings: UploadTimings { textures_ms, buffers_ms },
            cookies: !scene.cookies.is_empty(),
        })
    }

    /// Moves scene object `object` to `transform` from the next frame on (its draws' model
    /// matrices; bounds centres follow). Returns false when no draw shows it.
    pub fn set_transform(&mut self, object: usize, transform: glam::Mat4) -> bool {
        let mut found = false;
        for d in self.opaque.iter_mut().chain(self.translucent.iter_mut()).filter(|d| d.object == object) {
            let old = glam::Mat4::from_cols_array_2d(&d.push.model);
            d.centre = (transform * old.inverse()).transform_point3(d.centre);
            d.push.model = transform.to_cols_array_2d();
            found = true;
        }
        found
    }

    /// The opaque draws' last model matrices, in draw order (what the motion variant reads).
    pub fn prev_models(&self) -> Vec<[[f32; 4]; 4]> {
        self.opaque.iter().map(|d| d.prev_model).collect()
    }

    /// Before a frame: each draw's `prev_model` becomes the model the last frame drew with
    /// (with `reset`, its current one: no motion). True when some draw moved since then.
    pub fn advance_motion(&mut self, reset: bool) -> bool {
        let mut moved = false;
        for d in self.opaque.iter_mut().chain(self.translucent.iter_mut()) {
            d.prev_model = if reset { d.push.model } else { d.shown_model };
            d.shown_model = d.push.model;
            moved |= d.prev_model != d.push.model;
        }
        moved
    }

    /// Draws `draws` with `pipeline` (set 0 `frame_set`), binding each material set once per run.
    pub fn draw_list<'a>(
        &self,
        enc: &Encoder,
        pipeline: &Pipeline,
        frame_set: vk::DescriptorSet,
        draws: impl IntoIterator<Item = &'a Draw>,
    ) {
        self.draw_list_numbered(enc, pipeline, frame_set, draws, false);
    }

    /// [`SceneGpu::draw_list`] with each draw's position in `draws` as its first instance (the
    /// geometry subpass's motion variant finds the draw's last model matrix by it:
    /// [`SceneGpu::prev_models`]).
    pub fn draw_list_numbered<'a>(
        &self,
        enc: &Encoder,
        pipeline: &Pipeline,
        frame_set: vk::DescriptorSet,
        draws: impl IntoIterator<Item = &'a Draw>,
        numbered: bool,
    ) {
        enc.bind(pipeline, &self.layout, &[frame_set]);
        enc.bind_vertex_buffer(&self.vertices);
        enc.bind_index_buffer(&self.indices);
        let mut bound = usize::MAX;
        for (i, draw) in draws.into_iter().enumerate() {
            if draw.material != bound {
                enc.bind_sets(&self.layout, 1, &[self.materials.sets[draw.material]]);
                bound = draw.material;
            }
            enc.push(&self.layout, SCENE_STAGES, &draw.push);
            let m = draw.mesh;
            let first_instance = if numbered { i as u32 } else { 0 };
            enc.draw_indexed(m.index_count, 1, m.first_index, m.vertex_offset, first_instance);
        }
    }
}

/// The scene's vertex layout (position, normal, uv, tangent).
pub fn scene_vertex() -> gpu::VertexLayout {
    gpu::VertexLayout {
        stride: std::mem::size_of::<Vertex>() as u32,
        attributes: vec![
            (vk::Format::R32G32B32_SFLOAT, 0),
            (vk::Format::R32G32B32_SFLOAT, 12),
            (vk::Format::R32G32_SFLOAT, 24),
            (vk::Format::R32G32B32A32_SFLOAT, 32),
        ],
    }
}

/// The scene's vertices with position (location 0) and uv (1) only: shadow casters and the
/// emission draw.
pub fn position_uv_vertex() -> gpu::VertexLayout {
    let mut v = scene_vertex();
    v.attributes = vec![v.attributes[0], v.attributes[2]];
    v
}

/// The light-volume vertex layout (position only).
pub fn volume_vertex() -> gpu::VertexLayout {
    gpu::VertexLayout { stride: 12, attributes: vec![(vk::Format::R32G32B32_SFLOAT, 0)] }
}
