//! Scenes: meshes, materials, lights, the camera, and the built-in scene.

pub mod builtin;
pub mod camera;
pub mod environment;
pub mod error;
pub mod file;
pub mod gltf;
pub mod light;
pub mod mesh;
pub mod obj;
pub mod tangents;
pub mod texture;

pub use camera::Camera;
pub use error::SceneError;
pub use file::{load_scene_file, SceneSettings};
pub use light::{Attenuation, Light, LightKind};
pub use mesh::{MeshData, Vertex, VolumeMesh};
pub use obj::{load_obj, LoadOptions, Model};

/// Loads a model file by its extension: `.gltf` and `.glb` as glTF 2.0, anything else as
/// Wavefront OBJ.
pub fn load_model(path: &std::path::Path, opts: &LoadOptions) -> Result<Model, SceneError> {
    if gltf::is_gltf(path) {
        gltf::load_gltf(path, opts)
    } else {
        load_obj(path, opts)
    }
}

use glam::{Mat4, Vec3};

/// Metallic-roughness material (glTF 2.0's model, `shaders/common/brdf.glsl`): constants,
/// optionally modulated by maps (indices into [`Scene::textures`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Linear base colour (multiplies `albedo_map`): the albedo of a dielectric, the
    /// reflectance of a metal.
    pub albedo: Vec3,
    /// 0 dielectric .. 1 metal (multiplies the blue channel of `metal_rough_map`).
    pub metallic: f32,
    /// Perceptual roughness 0..1, GGX α = roughness² (multiplies the green channel).
    pub roughness: f32,
    /// Dielectric reflectance scale (KHR_materials_specular's factor): F0 = 0.04 × specular,
    /// 0 a purely diffuse surface.
    pub specular: f32,
    /// Linear emitted radiance (multiplies `emissive_map`), added whatever the lights.
    pub emissive: Vec3,
    /// How much of `occlusion_map` applies (glTF occlusion strength).
    pub occlusion_strength: f32,
    /// Opacity `d` (1 opaque). Below 1 the material is translucent.
    pub opacity: f32,
    /// Alpha-blended whatever `opacity` says (glTF alphaMode BLEND): drawn in the
    /// translucency subpass with opacity × the albedo map's alpha.
    pub blend: bool,
    /// Shown in its albedo (× maps), unaffected by lights, shadows and ambient (glTF
    /// KHR_materials_unlit): drawn in the translucency subpass, with `opacity`.
    pub unlit: bool,
    /// sRGB colour map (`map_Kd`).
    pub albedo_map: Option<usize>,
    /// Roughness (green) and metallic (blue) map, linear (glTF metallicRoughnessTexture;
    /// MTL `map_Pr`/`map_Pm` merged).
    pub metal_rough_map: Option<usize>,
    /// Tangent-space normal map (`map_bump`/`bump`/`norm`), linear, RGB = (n + 1) / 2.
    pub normal_map: Option<usize>,
    /// Alpha map (`map_d`): texels with alpha below 0.5 are cut out in the geometry pass.
    pub alpha_map: Option<usize>,
    /// Ambient occlusion in the red channel, linear; it darkens the ambient light only.
    pub occlusion_map: Option<usize>,
    /// Emissive colour map, sRGB (`map_Ke`).
    pub emissive_map: Option<usize>,
    /// How the maps are sampled (glTF samplers; OBJ: repeat, linear).
    pub sampler: SamplerDesc,
}

/// Texture-coordinate wrapping outside 0..1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    #[default]
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

/// The sampler of a material's maps: wrapping per axis and magnification filter
/// (minification is always trilinear over the mip chain).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct SamplerDesc {
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
    /// Nearest-texel magnification (glTF `magFilter` NEAREST).
    pub nearest: bool,
}

/// A decoded texture, tightly packed RGBA8.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    /// Where it came from (file path or a procedural name), for messages and caching.
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
    /// Colour data (sampled through an `_SRGB` format) rather than linear data.
    pub srgb: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            albedo: Vec3::splat(0.8),
            metallic: 0.0,
            roughness: 0.5,
            specular: 1.0,
            emissive: Vec3::ZERO,
            occlusion_strength: 1.0,
            opacity: 1.0,
            blend: false,
            unlit: false,
            albedo_map: None,
            metal_rough_map: None,
            normal_map: None,
            alpha_map: None,
            occlusion_map: None,
            emissive_map: None,
            sampler: SamplerDesc::default(),
        }
    }
}

impl Material {
    /// The map slots, each an index into [`Scene::textures`] or `None`.
    pub fn maps_mut(&mut self) -> [&mut Option<usize>; 6] {
        [
            &mut self.albedo_map,
            &mut self.metal_rough_map,
            &mut self.normal_map,
            &mut self.alpha_map,
            &mut self.occlusion_map,
            &mut self.emissive_map,
        ]
    }
}

/// One mesh placed in the world with a material.
#[derive(Clone, Debug)]
pub struct Object {
    pub mesh: usize,
    pub material: Material,
    pub transform: Mat4,
}

/// Everything a frame renders.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub camera: Camera,
    pub meshes: Vec<MeshData>,
    pub objects: Vec<Object>,
    pub lights: Vec<Light>,
    /// Ambient radiance.
    pub ambient: Vec3,
    /// Linear HDR colour of pixels with no geometry.
    pub background: Vec3,
    /// Textures the materials refer to.
    pub textures: Vec<TextureData>,
    /// Projected textures of spot lights (at most one per light).
    pub cookies: Vec<Cookie>,
    /// The environment that lights the scene (image-based lighting) and shows behind it;
    /// `None`: the flat `ambient` radiance and `background`.
    pub environment: Option<std::sync::Arc<environment::Equirect>>,
}

/// A spot light's projected texture ("cookie"): the image modulates the light inside the
/// cone, projected along the spot's axis over its outer cone (the image's top towards the
/// light-space up: world +Y, or +Z for a light pointing straight up or down).
#[derive(Clone, Debug, PartialEq)]
pub struct Cookie {
    /// Index of the spot light in [`Scene::lights`].
    pub light: usize,
    /// sRGB colour (`srgb` set) or linear RGB; alpha is ignored.
    pub image: TextureData,
}

impl Scene {
    pub fn add_mesh(&mut self, mesh: MeshData) -> usize {
        self.meshes.push(mesh);
        self.meshes.len() - 1
    }
    /// Whether the material is drawn in the translucency subpass.
    pub fn is_translucent(m: &Material) -> bool {
        m.opacity < 1.0 || m.blend || m.unlit
    }
    pub fn add_object(&mut self, mesh: usize, material: Material, transform: Mat4) {
        self.objects.push(Object { mesh, material, transform });
    }
}
