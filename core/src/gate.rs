//! The output gate (thesis chapter 5 opening): a pose goes on to the gesture networks only when
//! its change from the last emitted pose lies between a lower and an upper threshold, or after a
//! period of inactivity. Small changes (a still or jittering arm) are not emitted, so the window
//! of emitted poses advances with the arm's *path*, not with the clock: recognition becomes
//! independent of gesture speed. Changes above the upper threshold are jumps (a tracking
//! glitch) and are rejected.
//!
//! Guarantees: [`Gate::push`] is O(F), never divides by zero and never panics. A pose holding
//! NaN or infinity is [`Decision::NonFinite`] and treated as a gap (not emitted, counts towards
//! inactivity). The first finite pose is always emitted.

use core::fmt;

/// Gate thresholds. The change is the root-mean-square difference of the (standardised) pose
/// components, `sqrt(Σ (x_i − e_i)² / F)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GateConfig {
    /// Emit only when the change is at least this (default 0.12).
    pub lower: f32,
    /// Reject changes above this as jumps (default 3.0).
    pub upper: f32,
    /// Emit anyway after this many frames without an emission (default 8).
    pub idle_frames: u32,
    /// Never emit more often than every this many frames (default 1; with `lower = 0` and a
    /// large `upper` this turns the gate into fixed-rate subsampling).
    pub min_interval_frames: u32,
}

impl Default for GateConfig {
    fn default() -> Self {
        GateConfig {
            lower: 0.12,
            upper: 3.0,
            idle_frames: 8,
            min_interval_frames: 1,
        }
    }
}

/// Why a gate configuration is unusable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum GateError {
    /// A threshold is negative, NaN, or `lower > upper`.
    Thresholds,
    /// `min_interval_frames` is zero.
    Interval,
}

impl fmt::Display for GateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GateError::Thresholds => write!(f, "gate thresholds must satisfy 0 <= lower <= upper"),
            GateError::Interval => write!(f, "gate min_interval_frames must be at least 1"),
        }
    }
}

impl core::error::Error for GateError {}

/// What the gate did with one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Decision {
    /// The pose was emitted.
    Emit,
    /// The change was below `lower` (or within `min_interval_frames`); held back.
    Hold,
    /// The change was above `upper`: a jump, rejected.
    Jump,
    /// The pose held NaN or infinity (treated as a gap).
    NonFinite,
    /// No pose this frame.
    Gap,
}

/// The gate's state: the last emitted pose and the frames since.
#[derive(Clone, Debug)]
pub struct Gate<const F: usize> {
    cfg: GateConfig,
    last: [f32; F],
    has_last: bool,
    since: u32,
}

impl<const F: usize> Gate<F> {
    /// A gate with validated thresholds.
    pub fn new(cfg: GateConfig) -> Result<Self, GateError> {
        if !(cfg.lower >= 0.0 && cfg.upper >= cfg.lower) {
            return Err(GateError::Thresholds);
        }
        if cfg.min_interval_frames == 0 {
            return Err(GateError::Interval);
        }
        Ok(Gate {
            cfg,
            last: [0.0; F],
            has_last: false,
            since: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GateConfig {
        &self.cfg
    }

    /// Forgets the last emitted pose (the next finite pose is emitted).
    pub fn reset(&mut self) {
        self.has_last = false;
        self.since = 0;
    }

    /// RMS change of `pose` from the last emitted pose (0 before the first emission).
    pub fn change(&self, pose: &[f32; F]) -> f32 {
        if !self.has_last || F == 0 {
            return 0.0;
        }
        let s: f32 = pose
            .iter()
            .zip(&self.last)
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        libm::sqrtf(s / F as f32)
    }

    /// A frame without a pose.
    pub fn gap(&mut self) -> Decision {
        self.since = self.since.saturating_add(1);
        Decision::Gap
    }

    /// Offers one pose; on [`Decision::Emit`] the caller passes it on.
    pub fn push(&mut self, pose: &[f32; F]) -> Decision {
        if pose.iter().any(|v| !v.is_finite()) {
            self.since = self.since.saturating_add(1);
            return Decision::NonFinite;
        }
        self.since = self.since.saturating_add(1);
        let emit = if !self.has_last {
            Decision::Emit
        } else if self.since < self.cfg.min_interval_frames {
            Decision::Hold
        } else if self.since >= self.cfg.idle_frames.max(1) {
            Decision::Emit
        } else {
            let d = self.change(pose);
            if d > self.cfg.upper {
                Decision::Jump
            } else if d >= self.cfg.lower {
                Decision::Emit
            } else {
                Decision::Hold
            }
        };
        if emit == Decision::Emit {
            self.last = *pose;
            self.has_last = true;
            self.since = 0;
        }
        emit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> GateConfig {
        GateConfig {
            lower: 0.1,
            upper: 1.0,
            idle_frames: 5,
            min_interval_frames: 1,
        }
    }

    #[test]
    fn emits_between_thresholds_and_after_idle() {
        let mut g = Gate::<2>::new(cfg()).unwrap();
        assert_eq!(g.push(&[0.0, 0.0]), Decision::Emit);
        assert_eq!(g.push(&[0.05, 0.0]), Decision::Hold); // rms 0.035
        assert_eq!(g.push(&[0.2, 0.0]), Decision::Emit); // rms 0.141
        assert_eq!(g.push(&[5.0, 5.0]), Decision::Jump);
        assert_eq!(g.push(&[0.2, 0.0]), Decision::Hold);
        assert_eq!(g.gap(), Decision::Gap);
        assert_eq!(g.push(&[f32::NAN, 0.0]), Decision::NonFinite);
        // five frames since the last emission: inactivity emits even the jump pose
        assert_eq!(g.push(&[5.0, 5.0]), Decision::Emit);
    }

    #[test]
    fn speed_independence() {
        // the same path at two speeds gives the same emitted poses
        let path = |t: f32| [t, 0.5 * t];
        let run = |steps: usize| {
            let mut g = Gate::<2>::new(GateConfig {
                idle_frames: 1000,
                ..cfg()
            })
            .unwrap();
            let mut n = 0u32;
            for k in 0..=steps {
                if g.push(&path(k as f32 / steps as f32)) == Decision::Emit {
                    n += 1;
                }
            }
            n
        };
        let (slow, fast) = (run(400), run(100));
        assert!(slow.abs_diff(fast) <= 1, "{slow} vs {fast}");
        assert!(slow >= 5);
    }

    #[test]
    fn bad_configs_refused_and_interval_respected() {
        let mut c = cfg();
        c.lower = 2.0;
        assert_eq!(Gate::<2>::new(c).unwrap_err(), GateError::Thresholds);
        c.lower = f32::NAN;
        assert_eq!(Gate::<2>::new(c).unwrap_err(), GateError::Thresholds);
        let mut c = cfg();
        c.min_interval_frames = 0;
        assert_eq!(Gate::<2>::new(c).unwrap_err(), GateError::Interval);
        let mut g = Gate::<1>::new(GateConfig {
            lower: 0.0,
            upper: f32::INFINITY,
            idle_frames: 100,
            min_interval_frames: 3,
        })
        .unwrap();
        let d: std::vec::Vec<_> = (0..7).map(|k| g.push(&[k as f32])).collect();
        use Decision::*;
        assert_eq!(d, [Emit, Hold, Hold, Emit, Hold, Hold, Emit]);
    }
}
