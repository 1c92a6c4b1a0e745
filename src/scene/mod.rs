//! Scenes: meshes, materials, lights, the camera, and the built-in scene.

pub mod builtin;
pub mod camera;
pub mod light;
pub mod mesh;

pub use camera::Camera;
pub use light::{Attenuation, Light, LightKind};
pub use mesh::{MeshData, Vertex, VolumeMesh};

use glam::{Mat4, Vec3};

/// Blinn-Phong material constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Linear albedo.
    pub albedo: Vec3,
    /// Linear specular colour × intensity.
    pub specular: Vec3,
    pub shininess: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            albedo: Vec3::splat(0.8),
            specular: Vec3::splat(0.5),
            shininess: 32.0,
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
}

impl Scene {
    pub fn add_mesh(&mut self, mesh: MeshData) -> usize {
        self.meshes.push(mesh);
        self.meshes.len() - 1
    }
    pub fn add_object(&mut self, mesh: usize, material: Material, transform: Mat4) {
        self.objects.push(Object {
            mesh,
            material,
            transform,
        });
    }
}
