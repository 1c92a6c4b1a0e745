//! Fly camera: WASD + Q/E, mouse look with the right button held, scroll for speed.

use glam::Vec3;
use vkdefer::scene::Camera;

#[derive(Clone, Debug)]
pub struct FlyCamera {
    pub position: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub speed: f32,
    pub fov_y_deg: f32,
    pub near: f32,
    initial: (Vec3, f32, f32),
}

#[derive(Clone, Copy, Debug, Default)]
pub struct Moves {
    pub forward: f32,
    pub right: f32,
    pub up: f32,
    pub fast: bool,
}

impl FlyCamera {
    pub fn from_camera(c: &Camera) -> FlyCamera {
        let d = (c.target - c.position).normalize_or(Vec3::NEG_Z);
        let yaw = d.x.atan2(-d.z);
        let pitch = d.y.clamp(-1.0, 1.0).asin();
        FlyCamera {
            position: c.position,
            yaw,
            pitch,
            speed: 3.0,
            fov_y_deg: c.fov_y_deg,
            near: c.near,
            initial: (c.position, yaw, pitch),
        }
    }

    pub fn forward(&self) -> Vec3 {
        Vec3::new(self.yaw.sin() * self.pitch.cos(), self.pitch.sin(), -self.yaw.cos() * self.pitch.cos())
    }

    pub fn camera(&self) -> Camera {
        Camera {
            position: self.position,
            target: self.position + self.forward(),
            up: Vec3::Y,
            fov_y_deg: self.fov_y_deg,
            near: self.near,
        }
    }

    /// Moves by `dt` seconds of input: frame-rate independent.
    pub fn update(&mut self, m: Moves, dt: f32) {
        let f = self.forward();
        let right = f.cross(Vec3::Y).normalize_or(Vec3::X);
        let v = f * m.forward + right * m.right + Vec3::Y * m.up;
        if v.length_squared() > 0.0 {
            let speed = self.speed * if m.fast { 4.0 } else { 1.0 };
            self.position += v.normalize() * speed * dt;
        }
    }

    /// Mouse-look by a pixel delta.
    pub fn look(&mut self, dx: f32, dy: f32) {
        self.yaw += dx * 0.004;
        self.pitch = (self.pitch - dy * 0.004).clamp(-1.55, 1.55);
    }

    pub fn scroll(&mut self, lines: f32) {
        self.speed = (self.speed * 1.2f32.powf(lines)).clamp(0.1, 200.0);
    }

    pub fn reset(&mut self) {
        (self.position, self.yaw, self.pitch) = self.initial;
    }
}
