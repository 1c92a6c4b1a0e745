//! Scenes: meshes, materials, lights, the camera, and the built-in scene.

pub mod builtin;
pub mod camera;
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

/// Blinn-Phong material: constants, optionally modulated by maps (indices into
/// [`Scene::textures`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Linear albedo (multiplies `albedo_map`).
    pub albedo: Vec3,
    /// Linear specular colour × intensity (multiplies `specular_map`).
    pub specular: Vec3,
    pub shininess: f32,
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
    /// Specular colour/intensity map (`map_Ks`), linear.
    pub specular_map: Option<usize>,
    /// Tangent-space normal map (`map_bump`/`bump`/`norm`), linear, RGB = (n + 1) / 2.
    pub normal_map: Option<usize>,
    /// Alpha map (`map_d`): texels with alpha below 0.5 are cut out in the geometry pass.
    pub alpha_map: Option<usize>,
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
            specular: Vec3::splat(0.5),
            shininess: 32.0,
            opacity: 1.0,
            blend: false,
            unlit: false,
            albedo_map: None,
            specular_map: None,
            normal_map: None,
            alpha_map: None,
            sampler: SamplerDesc::default(),
        }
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
