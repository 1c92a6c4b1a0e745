//! The light model of the original report: ambient, directional, point and spot lights.

use glam::Vec3;

/// Attenuation `1 / (c + l·d + q·d²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attenuation {
    pub constant: f32,
    pub linear: f32,
    pub quadratic: f32,
}

impl Default for Attenuation {
    fn default() -> Self {
        Attenuation { constant: 1.0, linear: 0.0, quadratic: 1.0 }
    }
}

impl Attenuation {
    pub fn at(&self, d: f32) -> f32 {
        1.0 / (self.constant + self.linear * d + self.quadratic * d * d)
    }
}

/// Intensity below which a light is cut off: 1/256 of its brightest channel.
pub const CUTOFF_FRACTION: f32 = 1.0 / 256.0;

/// Distance where `radiance_max · att(d) = radiance_max · CUTOFF_FRACTION`, i.e. where
/// `c + l·d + q·d² = 1 / CUTOFF_FRACTION`. Returns `fallback` when the light never fades.
pub fn radius_from_attenuation(a: &Attenuation, fallback: f32) -> f32 {
    let target = 1.0 / CUTOFF_FRACTION;
    let (c, l, q) = (a.constant - target, a.linear, a.quadratic);
    if q > 0.0 {
        let disc = l * l - 4.0 * q * c;
        if disc >= 0.0 {
            return ((-l + disc.sqrt()) / (2.0 * q)).max(0.0);
        }
    } else if l > 0.0 {
        return (-c / l).max(0.0);
    }
    fallback
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Directional {
        /// World-space direction the light travels (from the light towards the scene).
        direction: Vec3,
    },
    Point {
        position: Vec3,
        attenuation: Attenuation,
        /// Explicit range; default from the attenuation.
        radius: Option<f32>,
    },
    Spot {
        position: Vec3,
        /// World-space axis of the cone (direction the light shines).
        direction: Vec3,
        attenuation: Attenuation,
        radius: Option<f32>,
        /// Full intensity inside `inner_deg`, smooth falloff to zero at `outer_deg` (half angles).
        inner_deg: f32,
        outer_deg: f32,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Linear colour; radiance = colour · intensity.
    pub color: Vec3,
    pub intensity: f32,
}

impl Light {
    pub fn directional(direction: Vec3, color: Vec3, intensity: f32) -> Light {
        Light { kind: LightKind::Directional { direction: direction.normalize() }, color, intensity }
    }
    pub fn point(position: Vec3, color: Vec3, intensity: f32, attenuation: Attenuation) -> Light {
        Light { kind: LightKind::Point { position, attenuation, radius: None }, color, intensity }
    }

    pub fn radiance(&self) -> Vec3 {
        self.color * self.intensity
    }

    /// Range of a point or spot light: explicit, or where it falls to 1/256 of its peak.
    pub fn range(&self) -> f32 {
        match self.kind {
            LightKind::Directional { .. } => f32::INFINITY,
            LightKind::Point { attenuation, radius, .. } | LightKind::Spot { attenuation, radius, .. } => {
                radius.unwrap_or_else(|| radius_from_attenuation(&attenuation, 100.0))
            }
        }
    }
}
