//! Dynamic resolution (`demo --target-fps`): the render scale follows the measured frame
//! time towards a target, once every few frames, with hysteresis.
//!
//! The measured time is the wall-clock interval between frames (what the user sees: on a
//! CPU device the GPU's time and the CPU's compete for the same cores, and presenting costs
//! too), not the GPU time alone. Most of a frame's time is about proportional to its
//! pixels, so the scale that meets the target is about `scale * sqrt(target / measured)`
//! (the median of the last [`WINDOW`] frames); the part that does not shrink (the output-size
//! passes, presenting) makes that step too small, never too large, so it approaches the
//! target from one side over a few windows. Frames slower than the target always step down
//! (at least one [`STEP`]); faster ones step up only when the ideal scale is [`DEAD_BAND`]
//! above the current one, rounded down: the scale settles where the target is met.
//! The scale moves only when that is more than [`DEAD_BAND`] away (no back and forth around
//! the target), in steps of [`STEP`], within [`limits::RENDER_SCALE`].

use vkdefer::settings::limits;

/// Frames measured between decisions.
pub const WINDOW: usize = 8;
/// The scale rises only when the target allows this much more (relative): a frame that
/// meets the target keeps its scale (no back and forth around it).
pub const DEAD_BAND: f32 = 0.08;
/// A frame slower than the target by more than this (relative) steps the scale down.
pub const SLOW_BY: f64 = 0.03;
/// The scale moves in these steps.
pub const STEP: f32 = 0.05;
/// The scale the demo starts at when dynamic resolution chooses it: where a 2-core CPU device
/// holds 12 fps (0.30-0.35 measured); faster devices climb from it within a few windows.
pub const START_SCALE: f32 = 0.35;

pub struct DynamicResolution {
    pub target_ms: f64,
    pub scale: f32,
    /// The median frame time of the last decision's window.
    pub measured_ms: Option<f64>,
    window: Vec<f64>,
}

impl DynamicResolution {
    /// Towards `fps` frames per second, starting from `scale`.
    pub fn new(fps: f32, scale: f32) -> DynamicResolution {
        DynamicResolution { target_ms: 1000.0 / f64::from(fps), scale, measured_ms: None, window: Vec::new() }
    }

    /// One frame's time (milliseconds since the last); the new scale when this frame ends a
    /// window and the scale moves.
    pub fn observe(&mut self, frame_ms: f64) -> Option<f32> {
        self.window.push(frame_ms);
        if self.window.len() < WINDOW {
            return None;
        }
        let mut w = std::mem::take(&mut self.window);
        w.sort_by(f64::total_cmp);
        let median = w[w.len() / 2];
        self.measured_ms = Some(median);
        let ideal = self.scale * (self.target_ms / median.max(1e-3)).sqrt() as f32;
        let (lo, hi) = (*limits::RENDER_SCALE.start(), *limits::RENDER_SCALE.end());
        // Whole steps divided (not multiplied: 18 / 20 is the float nearest 0.9).
        let down = |v: f32| (v / STEP + 1e-3).floor() / (1.0 / STEP);
        let next = if median > self.target_ms * (1.0 + SLOW_BY) {
            // Too slow: at least a step down.
            down(ideal).min(down(self.scale - STEP / 2.0))
        } else if ideal > self.scale * (1.0 + DEAD_BAND) {
            // Well under the target: up, rounded down (no overshoot).
            down(ideal)
        } else {
            return None;
        };
        let next = next.clamp(lo, hi);
        ((next - self.scale).abs() > 1e-4).then(|| {
            self.scale = next;
            next
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feed(d: &mut DynamicResolution, ms: f64) -> Option<f32> {
        (0..WINDOW).map(|_| d.observe(ms)).last().flatten()
    }

    /// By hand: at scale 1, 400 ms against a 100 ms target is sqrt(1/4) = 0.5; at 0.5, 104 ms
    /// is too slow (more than 3% over): one step down to 0.45, though sqrt(100/104) x 0.5 =
    /// 0.49; then 98 ms meets the target and sqrt(100/98) x 0.45 = 0.4545 is not 8% up: it
    /// stays; 25 ms is sqrt(4) = 2x: 0.9; far too slow clamps at 0.25, far too fast at 1.
    #[test]
    fn the_scale_follows_the_time_with_hysteresis() {
        let mut d = DynamicResolution::new(10.0, 1.0);
        assert_eq!((0..WINDOW - 1).map(|_| d.observe(400.0)).find(|s| s.is_some()), None, "one decision a window");
        assert_eq!(d.observe(400.0), Some(0.5));
        assert_eq!(feed(&mut d, 104.0), Some(0.45));
        assert_eq!(d.measured_ms, Some(104.0));
        assert_eq!(feed(&mut d, 102.0), None, "within 3% of the target");
        assert_eq!(feed(&mut d, 98.0), None);
        assert_eq!(feed(&mut d, 25.0), Some(0.9));
        assert_eq!(feed(&mut d, 10_000.0), Some(0.25));
        assert_eq!(feed(&mut d, 10_000.0), None, "already at the lower limit");
        assert_eq!(feed(&mut d, 1.0), Some(1.0));
        assert_eq!(feed(&mut d, 1.0), None, "already at the upper limit");
    }
}
