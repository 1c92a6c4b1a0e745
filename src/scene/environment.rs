//! Environment maps: equirectangular Radiance HDR images that light a scene (image-based
//! lighting, `render::environment`) and show behind it.

use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::path::Path;

/// The environment a model on the default stage gets when none is chosen (`--environment`):
/// the staged Khronos sample environment, where it exists.
pub const STAGED: &str = "../shared/assets/gltf/environment/royal_esplanade_1k.hdr";

/// [`STAGED`] loaded, `None` where the file is not there; errors name the file.
pub fn staged() -> Result<Option<std::sync::Arc<Equirect>>, String> {
    let path = Path::new(STAGED);
    if !path.is_file() {
        return Ok(None);
    }
    Equirect::load(path).map(|e| Some(std::sync::Arc::new(e))).map_err(|e| format!("{}: {e}", path.display()))
}

/// An equirectangular HDR image (linear RGB, row 0 at the top: +Y up).
#[derive(Clone, Debug)]
pub struct Equirect {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
}

impl Equirect {
    /// Reads a Radiance `.hdr` file.
    pub fn load(path: &Path) -> Result<Equirect, String> {
        let reader = image::ImageReader::open(path).map_err(|e| e.to_string())?;
        let reader = reader.with_guessed_format().map_err(|e| e.to_string())?;
        if reader.format() != Some(image::ImageFormat::Hdr) {
            return Err("not a Radiance HDR (.hdr) image".into());
        }
        let (w, h) = reader.into_dimensions().map_err(|e| format!("cannot read the image header: {e}"))?;
        if w < 2 || h < 1 || w > 16384 || h > 8192 {
            return Err(format!("{w}x{h} is not an equirectangular map this renderer takes (2x1 to 16384x8192)"));
        }
        let img = image::ImageReader::open(path)
            .map_err(|e| e.to_string())?
            .with_guessed_format()
            .map_err(|e| e.to_string())?
            .decode()
            .map_err(|e| format!("cannot decode: {e}"))?
            .into_rgb32f();
        let texels: Vec<Vec3> = img.pixels().map(|p| Vec3::from(p.0)).collect();
        if texels.iter().any(|t| !t.is_finite()) {
            return Err("the image holds non-finite values".into());
        }
        Ok(Equirect { width: w, height: h, texels: texels.into_iter().map(|t| t.max(Vec3::ZERO)).collect() })
    }

    /// A constant environment of radiance `c` (tests: the white furnace).
    pub fn uniform(c: Vec3) -> Equirect {
        Equirect { width: 64, height: 32, texels: vec![c; 64 * 32] }
    }

    /// Half the size, each texel the mean of the 2×2 it covers.
    pub fn half(&self) -> Equirect {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let at = |x: u32, y: u32| self.texels[(y.min(self.height - 1) * self.width + x.min(self.width - 1)) as usize];
        let texels = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w * 2, i / w * 2);
                (at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1)) * 0.25
            })
            .collect();
        Equirect { width: w, height: h, texels }
    }

    /// Bilinear radiance along world-space unit `d` (u wraps, v clamps).
    pub fn sample(&self, d: Vec3) -> Vec3 {
        let uv = direction_to_uv(d);
        let (w, h) = (self.width as f32, self.height as f32);
        let (x, y) = (uv.x * w - 0.5, (uv.y * h - 0.5).clamp(0.0, h - 1.0));
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |xi: f32, yi: f32| {
            let xi = (xi as i64).rem_euclid(self.width as i64) as u32;
            let yi = (yi as u32).min(self.height - 1);
            self.texels[(yi * self.width + xi) as usize]
        };
        let top = at(x0, y0).lerp(at(x0 + 1.0, y0), fx);
        let bottom = at(x0, y0 + 1.0).lerp(at(x0 + 1.0, y0 + 1.0), fx);
        top.lerp(bottom, fy)
    }
}

/// Where world-space unit direction `d` lies on an equirectangular map: u = 0.5 looks along
/// −Z, u grows towards +X; v = 0 is straight up (+Y).
pub fn direction_to_uv(d: Vec3) -> Vec2 {
    let u = 0.5 + d.x.atan2(-d.z) / (2.0 * PI);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    Vec2::new(u.rem_euclid(1.0), v)
}

/// Inverse of [`direction_to_uv`].
pub fn uv_to_direction(uv: Vec2) -> Vec3 {
    let phi = (uv.x - 0.5) * 2.0 * PI;
    let theta = uv.y * PI;
    Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
}
