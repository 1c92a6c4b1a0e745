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

/// Distance where the brightest radiance channel `peak` has fallen to `CUTOFF_FRACTION` (1/256), i.e.
/// where `c + l·d + q·d² = peak / CUTOFF_FRACTION`. Returns `fallback` when the light never
/// fades (no linear or quadratic term), 0 when it is never that bright.
pub fn radius_from_attenuation(a: &Attenuation, peak: f32, fallback: f32) -> f32 {
    let target = peak / CUTOFF_FRACTION;
    if target <= a.constant {
        return 0.0; // never as bright as the cutoff
    }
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
        /// The original report's model instead: `cos(angle)^exponent` inside the cutoff
        /// (`outer_deg`), as OpenGL's spotExponent/spotCutoff; `inner_deg` is then unused.
        exponent: Option<f32>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    /// Linear colour; radiance = colour · intensity.
    pub color: Vec3,
    pub intensity: f32,
    /// Casts shadows while shadows are on (`--shadows`); scene files: `shadows = false` opts out.
    pub shadows: bool,
}

impl Light {
    pub fn directional(direction: Vec3, color: Vec3, intensity: f32) -> Light {
        Light { kind: LightKind::Directional { direction: direction.normalize() }, color, intensity, shadows: true }
    }
    pub fn point(position: Vec3, color: Vec3, intensity: f32, attenuation: Attenuation) -> Light {
        Light { kind: LightKind::Point { position, attenuation, radius: None }, color, intensity, shadows: true }
    }

    pub fn radiance(&self) -> Vec3 {
        self.color * self.intensity
    }

    /// Range of a point or spot light: explicit, or where it falls to 1/256 of its peak.
    pub fn range(&self) -> f32 {
        match self.kind {
            LightKind::Directional { .. } => f32::INFINITY,
            LightKind::Point { attenuation, radius, .. } | LightKind::Spot { attenuation, radius, .. } => {
                let peak = self.radiance().max_element();
                radius.unwrap_or_else(|| radius_from_attenuation(&attenuation, peak, 100.0))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_radius_is_where_the_brightest_channel_reaches_1_256() {
        let a = Attenuation { constant: 1.0, linear: 0.35, quadratic: 0.44 };
        let l = Light::point(Vec3::ZERO, Vec3::new(1.0, 0.5, 0.2), 3.0, a);
        let r = l.range();
        // The brightest channel (3.0) has fallen to 1/256 at the range: 3 · att(r) = 1/256.
        assert!((3.0 * a.at(r) - 1.0 / 256.0).abs() < 1e-6, "r = {r}");
        let linear_only = Attenuation { constant: 1.0, linear: 0.5, quadratic: 0.0 };
        assert!((radius_from_attenuation(&linear_only, 1.0, 9.0) - 510.0).abs() < 1e-3);
        let never = Attenuation { constant: 1.0, linear: 0.0, quadratic: 0.0 };
        assert_eq!(radius_from_attenuation(&never, 1.0, 9.0), 9.0);
        assert_eq!(radius_from_attenuation(&a, 0.001, 9.0), 0.0);
    }
}
