//! Materials on the GPU: one descriptor set per distinct material (base colour,
//! metallic-roughness, normal, alpha, occlusion and emissive maps, defaults where absent),
//! built once per scene.

use super::textures::{DefaultTexture, TextureSet};
use crate::scene::{Material, Scene, TextureData};
use crate::vk::{self as gpu, DescriptorPool, DescriptorSetLayout, Device};
use ash::vk;
use std::sync::Arc;

/// Bindings of set 1 of the scene pipelines; mirrors `shaders/common/material.glsl`.
const BINDINGS: u32 = 6;

pub struct Materials {
    /// The distinct materials of the scene, in first-use order.
    pub table: Vec<Material>,
    pub sets: Vec<vk::DescriptorSet>,
    _pool: DescriptorPool,
    pub layout: DescriptorSetLayout,
    pub textures: TextureSet,
}

/// Alpha maps given as grey images carry the cut-out in their colour channels: move it to alpha.
fn alpha_ready(t: &TextureData) -> TextureData {
    let mut t = t.clone();
    if t.rgba.chunks_exact(4).all(|p| p[3] == 255) {
        for p in t.rgba.chunks_exact_mut(4) {
            p[3] = p[0];
        }
    }
    t
}

impl Materials {
    pub fn new(device: &Arc<Device>, scene: &Scene) -> gpu::Result<Materials> {
        let mut table: Vec<Material> = Vec::new();
        for o in &scene.objects {
            if !table.contains(&o.material) {
                table.push(o.material);
            }
        }
        if table.is_empty() {
            table.push(Material::default());
        }
        let alpha_maps: Vec<usize> = table.iter().filter_map(|m| m.alpha_map).collect();
        let textures: Vec<TextureData> = scene
            .textures
            .iter()
            .enumerate()
            .map(|(i, t)| if alpha_maps.contains(&i) { alpha_ready(t) } else { t.clone() })
            .collect();
        let mut textures = TextureSet::new(device, &textures)?;
        let samplers: Vec<_> = table.iter().map(|m| m.sampler).collect();
        textures.add_samplers(device, &samplers)?;
        let layout = DescriptorSetLayout::fragment_samplers(device, BINDINGS, "material set layout")?;
        let n = table.len() as u32;
        let pool = DescriptorPool::new(
            device,
            n,
            &[vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: n * BINDINGS,
            }],
            "material descriptor pool",
        )?;
        let sets = pool.allocate(&vec![layout.raw; n as usize])?;
        for (m, &set) in table.iter().zip(&sets) {
            // Every binding is written (lavapipe requires it): defaults where a map is absent.
            let views = [
                textures.view(m.albedo_map, DefaultTexture::White),
                textures.view(m.metal_rough_map, DefaultTexture::White),
                textures.view(m.normal_map, DefaultTexture::FlatNormal),
                textures.view(m.alpha_map, DefaultTexture::White),
                textures.view(m.occlusion_map, DefaultTexture::White),
                textures.view(m.emissive_map, DefaultTexture::White),
            ];
            let (ty, layout) = (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
            let sampler = textures.sampler(m.sampler);
            let images = views.map(|v| (ty, v, layout, sampler));
            // Fresh sets; views and sampler live as long as `Materials`.
            device.write_image_set(set, &images);
        }
        Ok(Materials { table, sets, _pool: pool, layout, textures })
    }

    /// Index of `m` in the table.
    pub fn index_of(&self, m: &Material) -> usize {
        self.table.iter().position(|t| t == m).unwrap_or(0)
    }
}
