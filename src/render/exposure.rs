//! Automatic exposure: the tonemap meters the log2 luminance of a grid of pixels into a
//! storage buffer (`shaders/common/meter.glsl`); the exposure maps their geometric mean
//! to middle grey, and the demo adapts towards it over time.

/// The luminance the geometric mean is mapped to.
pub const KEY: f32 = 0.18;
/// Metered exposures are kept within this range.
pub const MIN: f32 = 1.0 / 256.0;
pub const MAX: f32 = 256.0;
/// Fixed-point scale of the metered log2 luminance (mirrors meter.glsl).
pub const FIXED: f32 = 64.0;
/// Adaptation speed: the remaining difference (in stops) shrinks by e every 1/RATE seconds.
pub const RATE: f32 = 2.0;

/// Every `stride`-th pixel in each axis is metered: at least 4, and few enough samples that
/// the 32-bit sum cannot overflow (2^20 samples of at most 16 × 64).
pub fn meter_stride(width: u32, height: u32) -> u32 {
    let pixels = width as f64 * height as f64;
    ((pixels / (1u64 << 20) as f64).sqrt().ceil() as u32).max(4)
}

/// The exposure that maps the metered geometric-mean luminance to [`KEY`], from the raw
/// meter (`log_sum` in 1/64 stops, `samples`); `None` without samples.
pub fn from_meter(log_sum: i32, samples: u32) -> Option<f32> {
    if samples == 0 {
        return None;
    }
    let mean_log2 = log_sum as f64 / (FIXED as f64 * samples as f64);
    Some((KEY / (mean_log2 as f32).exp2()).clamp(MIN, MAX))
}

/// One adaptation step from `current` towards `target` over `dt` seconds, in stops.
pub fn adapt(current: f32, target: f32, dt: f32) -> f32 {
    let (c, t) = (current.max(MIN).log2(), target.max(MIN).log2());
    (t + (c - t) * (-dt.max(0.0) * RATE).exp()).exp2()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_grey_maps_to_the_key() {
        // Every sample at luminance 0.72 (log2 = -0.474): exposure 0.25.
        let v = (0.72f32.log2() * FIXED).round() as i32;
        let e = from_meter(v * 100, 100).unwrap();
        assert!((e - 0.25).abs() < 0.01, "{e}");
        assert_eq!(from_meter(0, 0), None);
        assert_eq!(from_meter(-16 * 64 * 10, 10), Some(MAX));
    }

    #[test]
    fn adaptation_approaches_the_target_in_stops() {
        assert_eq!(adapt(1.0, 4.0, 0.0), 1.0);
        let half = adapt(1.0, 4.0, std::f32::consts::LN_2 / RATE);
        assert!((half - 2.0).abs() < 1e-3, "{half}"); // half the stops
        assert!((adapt(1.0, 4.0, 100.0) - 4.0).abs() < 1e-3);
    }

    #[test]
    fn stride_bounds_the_sample_count() {
        assert_eq!(meter_stride(1280, 720), 4);
        for (w, h) in [(1920, 1080), (16384, 16384), (1, 1)] {
            let s = meter_stride(w, h);
            let samples = w.div_ceil(s) as u64 * h.div_ceil(s) as u64;
            assert!(samples <= 1 << 20, "{w}x{h}: {samples}");
        }
    }
}
