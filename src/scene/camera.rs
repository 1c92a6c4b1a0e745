//! Perspective camera with a reverse-Z, infinite-far projection (Vulkan clip space).

use glam::{Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f32,
    /// Near plane distance; there is no far plane.
    pub near: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Camera { position: Vec3::new(0.0, 2.0, 6.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 60.0, near: 0.05 }
    }
}

impl Camera {
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.position, self.target, self.up)
    }

    /// Reverse-Z (near → 1, infinity → 0) with Y pointing down in clip space, as Vulkan wants.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let mut p = Mat4::perspective_infinite_reverse_rh(self.fov_y_deg.to_radians(), aspect, self.near);
        p.y_axis.y = -p.y_axis.y;
        p
    }

    /// The world-space ray through pixel centre (x, y) of a width × height image.
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> (Vec3, Vec3) {
        let aspect = width as f32 / height as f32;
        let inv = (self.projection(aspect)).inverse();
        let ndc_x = (x + 0.5) / width as f32 * 2.0 - 1.0;
        let ndc_y = (y + 0.5) / height as f32 * 2.0 - 1.0;
        let p = inv.project_point3(Vec3::new(ndc_x, ndc_y, 0.5));
        let view_inv = self.view().inverse();
        let origin = self.position;
        let dir = (view_inv.transform_point3(p) - origin).normalize();
        (origin, dir)
    }
}
