//! Gesture recognition from a stream of poses: standardise, gate, keep a window of the last `K`
//! gated poses, score it with one network per gesture (and hand) plus the shared preparation and
//! retraction networks, then winner-takes-all with a threshold, re-arming and a refractory
//! period to emit events.
//!
//! ```text
//! pose ─► PoseNorm ─► Gate ─(emit)─► Window<K> ─► networks ─► combine (two-hand rules)
//!                                                              └─► Decider ─► Event
//! ```
//!
//! Guarantees:
//! - Causal: the output at frame `t` depends only on poses `≤ t`.
//! - One gate feeds one window ([`GatedWindow`], which the host's training windows run too):
//!   the networks score the window each time a pose is emitted into it once it holds `K`
//!   poses, so with fixed-rate gating every `n` frames a window of `K` poses `n` frames apart
//!   is scored every `n`-th frame.
//! - [`Recognizer::push`] is O(networks · parameters), allocates nothing and never panics. A
//!   missing pose (`None`) or one holding NaN/∞ is a gap: the networks are not run, their last
//!   outputs are cleared to 0 and no event is emitted on that frame.
//! - A network output that is NaN never wins (it counts as 0).
//! - After an event for gesture `g`, `g` fires again only after its score fell below its
//!   threshold (re-arming), at least `refractory_frames` frames passed since any event and at
//!   least `gesture_refractory_frames[g]` since the last event of `g`. An event of `g` is
//!   emitted `delay_frames − gesture_early_frames[g]` (at least 0) frames after its decision
//!   (at most one waits at a time).
//! - Optional causal smoothing: the decider works on an exponential moving average of each
//!   score over the frames since the last gap (`smoothing` = 0 is off); it never looks ahead.
//! - Two-hand rules: a gesture whose rule is [`HandRule::Both`] scores the *minimum* of its left-
//!   and right-hand networks (both hands must agree, e.g. attention = both hands waving hello);
//!   [`HandRule::Either`] takes the maximum. Whole-body networks ([`Hand::Body`]) score directly.

use crate::gate::{Decision, Gate, GateConfig, GateError};
use crate::mlp::Network;
use core::fmt;

/// Standardised pose components are clamped to `±CLAMP` (the fixed-point input range).
pub const CLAMP: f32 = 8.0;

/// Per-component standardisation `z = clamp((x − mean)·inv_std, ±8)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseNorm<const F: usize> {
    /// Means.
    pub mean: [f32; F],
    /// Reciprocal standard deviations.
    pub inv_std: [f32; F],
}

impl<const F: usize> PoseNorm<F> {
    /// The identity standardisation.
    pub const IDENTITY: Self = PoseNorm {
        mean: [0.0; F],
        inv_std: [1.0; F],
    };
    /// Standardises one pose (NaN stays NaN).
    pub fn apply(&self, x: &[f32; F]) -> [f32; F] {
        core::array::from_fn(|i| {
            let z = (x[i] - self.mean[i]) * self.inv_std[i];
            if z.is_nan() {
                z
            } else {
                z.clamp(-CLAMP, CLAMP)
            }
        })
    }
}

/// The last `K` gated poses, oldest first.
#[derive(Clone, Debug)]
pub struct Window<const F: usize, const K: usize> {
    poses: [[f32; F]; K],
    next: usize,
    len: usize,
}

impl<const F: usize, const K: usize> Default for Window<F, K> {
    fn default() -> Self {
        Window {
            poses: [[0.0; F]; K],
            next: 0,
            len: 0,
        }
    }
}

impl<const F: usize, const K: usize> Window<F, K> {
    /// Appends a pose, dropping the oldest when full.
    pub fn push(&mut self, pose: &[f32; F]) {
        if let Some(slot) = self.poses.get_mut(self.next) {
            *slot = *pose;
        }
        self.next = if self.next + 1 >= K { 0 } else { self.next + 1 };
        self.len = (self.len + 1).min(K);
    }
    /// True when `K` poses are held.
    pub fn is_full(&self) -> bool {
        self.len == K
    }
    /// Empties the window.
    pub fn clear(&mut self) {
        self.len = 0;
        self.next = 0;
    }
    /// The network input: the `K` poses oldest first, flattened (`I` must be `F·K`, checked at
    /// compile time).
    pub fn input<const I: usize>(&self) -> [f32; I] {
        const { assert!(I == F * K, "network input must be F·K") };
        let mut out = [0.0f32; I];
        for (k, chunk) in out.chunks_exact_mut(F.max(1)).enumerate() {
            let idx = (self.next + k) % K.max(1);
            if let Some(p) = self.poses.get(idx) {
                chunk.copy_from_slice(p);
            }
        }
        out
    }
}

/// The gate and its window: what turns a stream of standardised poses into network inputs.
/// The [`Recognizer`] runs one; the host cuts its training windows with the same code, so a
/// training window is exactly a window the recogniser scores.
#[derive(Clone, Debug)]
pub struct GatedWindow<const F: usize, const K: usize> {
    gate: Gate<F>,
    window: Window<F, K>,
}

impl<const F: usize, const K: usize> GatedWindow<F, K> {
    /// A gate checked as [`Gate::new`] checks it, and an empty window.
    pub fn new(gate: GateConfig) -> Result<Self, GateError> {
        Ok(GatedWindow {
            gate: Gate::new(gate)?,
            window: Window::default(),
        })
    }

    /// The stream's next frame: a standardised pose, or `None` when there is none. The gate
    /// decides; an emitted pose is appended to the window, and when the window is full
    /// `emitted` gets its network input (`I = F·K`, checked at compile time). Returns the
    /// gate's decision ([`Decision::Gap`] without a pose, [`Decision::NonFinite`] for a pose
    /// holding NaN/∞, which the gate treats as a gap).
    pub fn push<const I: usize>(
        &mut self,
        pose: Option<&[f32; F]>,
        mut emitted: impl FnMut(&[f32; I]),
    ) -> Decision {
        let Some(z) = pose else {
            return self.gate.gap();
        };
        let d = self.gate.push(z);
        if d == Decision::Emit {
            self.window.push(z);
            if self.window.is_full() {
                emitted(&self.window.input());
            }
        }
        d
    }

    /// True when the window holds `K` poses.
    pub fn ready(&self) -> bool {
        self.window.is_full()
    }
}

/// Which hand a gesture network watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Hand {
    /// The whole body's features.
    Body,
    /// The left hand's.
    Left,
    /// The right hand's.
    Right,
}

/// How a gesture's per-hand networks combine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum HandRule {
    /// Either hand (maximum).
    #[default]
    Either,
    /// Both hands (minimum).
    Both,
}

/// What a network recognises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Role {
    /// The stroke of gesture `gesture` (0-based) by `hand`.
    Gesture {
        /// Gesture index, 0-based.
        gesture: u8,
        /// Which hand.
        hand: Hand,
    },
    /// Preparation (moving into a gesture), shared by all gestures.
    Preparation,
    /// Retraction (returning to rest), shared by all gestures.
    Retraction,
}

/// Event rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeciderConfig<const G: usize> {
    /// Score a gesture must reach to fire.
    pub threshold: [f32; G],
    /// Frames after any event during which no other fires.
    pub refractory_frames: u32,
    /// When true, the preparation and retraction networks take part in winner-takes-all: a
    /// frame whose phase score beats the best gesture emits nothing.
    pub use_phase: bool,
    /// Per-gesture hand rules.
    pub rule: [HandRule; G],
    /// Frames between the decision and the event's emission (0 = at once). A network that
    /// recognises a stroke before its action point fires early; delaying moves the event
    /// towards the action point while staying causal (the event of frame `t` is emitted at `t`).
    pub delay_frames: u32,
    /// Per gesture: frames after an event of this gesture before it may fire again (on top of
    /// `refractory_frames`; 0 = no extra wait). A gesture whose score wavers during one stroke
    /// needs a long one, a gesture repeated quickly a short one.
    pub gesture_refractory_frames: [u32; G],
    /// Per gesture: frames by which its event goes out sooner than `delay_frames` (the delay
    /// is `delay_frames` minus this, at least 0; 0 = the common delay). A gesture whose network
    /// was trained to fire later than the others (its stroke labels after the action point,
    /// the host's `stroke_shift`) needs that much less delay.
    pub gesture_early_frames: [u32; G],
    /// Causal exponential smoothing of the gesture and phase scores, `s ← a·s + (1 − a)·x` per
    /// frame, restarted after every gap. `a = 0` is off; values are clamped to `[0, 0.99]`
    /// and NaN counts as 0.
    pub smoothing: f32,
}

/// One recognised gesture.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Event {
    /// Frame index (0 = the first frame pushed).
    pub frame: u32,
    /// Gesture index, 0-based.
    pub gesture: u8,
    /// The winning score.
    pub score: f32,
}

/// Winner-takes-all with threshold, re-arming and refractory period, on per-frame scores.
#[derive(Clone, Debug)]
pub struct Decider<const G: usize> {
    cfg: DeciderConfig<G>,
    armed: [bool; G],
    since: u32,
    since_gesture: [u32; G],
    frame: u32,
    pending: Option<(u32, u8, f32)>,
    /// Smoothed gesture scores, then preparation and retraction; `None` after a gap.
    smoothed: Option<([f32; G], f32, f32)>,
    /// `cfg.smoothing` made usable once: clamped to `[0, 0.99]`, NaN or infinite = 0 (off).
    smoothing: f32,
}

fn nan_to_zero(x: f32) -> f32 {
    if x.is_nan() { 0.0 } else { x }
}

impl<const G: usize> Decider<G> {
    /// A decider with every gesture armed.
    pub fn new(cfg: DeciderConfig<G>) -> Self {
        Decider {
            cfg,
            armed: [true; G],
            since: u32::MAX,
            since_gesture: [u32::MAX; G],
            frame: 0,
            pending: None,
            smoothed: None,
            smoothing: if cfg.smoothing.is_finite() {
                cfg.smoothing.clamp(0.0, 0.99)
            } else {
                0.0
            },
        }
    }
    /// The configuration.
    pub fn config(&self) -> &DeciderConfig<G> {
        &self.cfg
    }
    /// One frame: `scores` per gesture (None for a gap) and the phase scores. Returns the event
    /// due at this frame (decided `delay_frames` ago, or now when the delay is 0).
    pub fn step(&mut self, scores: Option<(&[f32; G], f32, f32)>) -> Option<Event> {
        let frame = self.frame;
        let gap = scores.is_none();
        let decided = self.decide(scores);
        if let (Some(e), None) = (decided, self.pending) {
            let early = self
                .cfg
                .gesture_early_frames
                .get(usize::from(e.gesture))
                .copied()
                .unwrap_or(0);
            self.pending = Some((
                frame.saturating_add(self.cfg.delay_frames.saturating_sub(early)),
                e.gesture,
                e.score,
            ));
        }
        if gap {
            // a waiting event goes out on the next frame with a pose
            return None;
        }
        match self.pending {
            Some((due, gesture, score)) if due <= frame => {
                self.pending = None;
                Some(Event {
                    frame,
                    gesture,
                    score,
                })
            }
            _ => None,
        }
    }

    fn decide(&mut self, scores: Option<(&[f32; G], f32, f32)>) -> Option<Event> {
        let frame = self.frame;
        self.frame = self.frame.saturating_add(1);
        self.since = self.since.saturating_add(1);
        for s in self.since_gesture.iter_mut() {
            *s = s.saturating_add(1);
        }
        let Some((raw, prep, retr)) = scores else {
            self.smoothed = None;
            return None;
        };
        let a = self.smoothing;
        let mix = |old: f32, new: f32| a * old + (1.0 - a) * nan_to_zero(new);
        let next = match self.smoothed {
            Some((s, p, r)) => (
                core::array::from_fn(|g| mix(s[g], raw[g])),
                mix(p, prep),
                mix(r, retr),
            ),
            None => (
                core::array::from_fn(|g| nan_to_zero(raw[g])),
                nan_to_zero(prep),
                nan_to_zero(retr),
            ),
        };
        self.smoothed = Some(next);
        let (scores, prep, retr) = (&next.0, next.1, next.2);
        let mut best: Option<(usize, f32)> = None;
        for (g, &s) in scores.iter().enumerate() {
            let s = nan_to_zero(s);
            if s < self.cfg.threshold.get(g).copied().unwrap_or(1.0)
                && let Some(a) = self.armed.get_mut(g)
            {
                *a = true;
            }
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((g, s));
            }
        }
        let (g, s) = best?;
        if self.cfg.use_phase && nan_to_zero(prep).max(nan_to_zero(retr)) >= s {
            return None;
        }
        let thr = self.cfg.threshold.get(g).copied().unwrap_or(1.0);
        let armed = self.armed.get(g).copied().unwrap_or(false);
        let own_wait = self
            .cfg
            .gesture_refractory_frames
            .get(g)
            .copied()
            .unwrap_or(0);
        let own_since = self.since_gesture.get(g).copied().unwrap_or(u32::MAX);
        if s >= thr && armed && self.since >= self.cfg.refractory_frames && own_since >= own_wait {
            if let Some(a) = self.armed.get_mut(g) {
                *a = false;
            }
            if let Some(t) = self.since_gesture.get_mut(g) {
                *t = 0;
            }
            self.since = 0;
            return Some(Event {
                frame,
                gesture: g as u8,
                score: s,
            });
        }
        None
    }
}

/// Why a recogniser cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum RecognizerError {
    /// The gate configuration is invalid.
    Gate(GateError),
    /// `roles` and `nets` differ in length, or there are more than `N` networks.
    Count {
        /// Networks given.
        nets: usize,
        /// Roles given.
        roles: usize,
        /// Capacity `N`.
        capacity: usize,
    },
    /// A role names a gesture index `≥ G`.
    Gesture {
        /// The index.
        gesture: u8,
    },
}

impl fmt::Display for RecognizerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RecognizerError::Gate(e) => write!(f, "{e}"),
            RecognizerError::Count {
                nets,
                roles,
                capacity,
            } => write!(
                f,
                "{nets} networks, {roles} roles, capacity {capacity}: counts must agree and fit"
            ),
            RecognizerError::Gesture { gesture } => {
                write!(
                    f,
                    "a network role names gesture index {gesture}, out of range"
                )
            }
        }
    }
}

impl core::error::Error for RecognizerError {}

/// The whole recogniser: `F` pose components, window of `K`, network input `I = F·K`, `G`
/// gestures, at most `N` networks of type `Net` (borrowed, so the board can keep them in
/// flash or a static).
pub struct Recognizer<
    'a,
    const F: usize,
    const K: usize,
    const I: usize,
    const G: usize,
    const N: usize,
    Net,
> {
    norm: PoseNorm<F>,
    windows: GatedWindow<F, K>,
    nets: &'a [Net],
    roles: &'a [Role],
    outputs: [f32; N],
    decider: Decider<G>,
    last: Decision,
}

/// What one frame produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOutput<const G: usize> {
    /// The gate's decision.
    pub decision: Decision,
    /// Combined per-gesture scores (None on a gap or before the window filled).
    pub scores: Option<[f32; G]>,
    /// Preparation and retraction scores (0 when absent).
    pub phase: (f32, f32),
    /// The event, if one fired.
    pub event: Option<Event>,
}

impl<'a, const F: usize, const K: usize, const I: usize, const G: usize, const N: usize, Net>
    Recognizer<'a, F, K, I, G, N, Net>
where
    Net: Network<I>,
{
    /// Checks the configuration once.
    pub fn new(
        norm: PoseNorm<F>,
        gate: GateConfig,
        nets: &'a [Net],
        roles: &'a [Role],
        decider: DeciderConfig<G>,
    ) -> Result<Self, RecognizerError> {
        const { assert!(I == F * K, "network input must be F·K") };
        if nets.len() != roles.len() || nets.len() > N {
            return Err(RecognizerError::Count {
                nets: nets.len(),
                roles: roles.len(),
                capacity: N,
            });
        }
        for r in roles {
            if let Role::Gesture { gesture, .. } = r
                && usize::from(*gesture) >= G
            {
                return Err(RecognizerError::Gesture { gesture: *gesture });
            }
        }
        Ok(Recognizer {
            norm,
            windows: GatedWindow::new(gate).map_err(RecognizerError::Gate)?,
            nets,
            roles,
            outputs: [0.0; N],
            decider: Decider::new(decider),
            last: Decision::Gap,
        })
    }

    /// The raw network outputs of the last evaluation, in `nets` order.
    pub fn outputs(&self) -> &[f32] {
        self.outputs.get(..self.nets.len()).unwrap_or(&[])
    }

    /// The last gate decision.
    pub fn last_decision(&self) -> Decision {
        self.last
    }

    fn combine(&self) -> ([f32; G], f32, f32) {
        let mut body = [0.0f32; G];
        let mut left = [0.0f32; G];
        let mut right = [0.0f32; G];
        let (mut prep, mut retr) = (0.0f32, 0.0f32);
        for (r, &o) in self.roles.iter().zip(&self.outputs) {
            let o = nan_to_zero(o);
            match *r {
                Role::Gesture { gesture, hand } => {
                    let g = usize::from(gesture);
                    let slot = match hand {
                        Hand::Body => body.get_mut(g),
                        Hand::Left => left.get_mut(g),
                        Hand::Right => right.get_mut(g),
                    };
                    if let Some(s) = slot {
                        *s = s.max(o);
                    }
                }
                Role::Preparation => prep = prep.max(o),
                Role::Retraction => retr = retr.max(o),
            }
        }
        let rules = self.decider.config().rule;
        let scores = core::array::from_fn(|g| {
            let hands = match rules[g] {
                HandRule::Either => left[g].max(right[g]),
                HandRule::Both => left[g].min(right[g]),
            };
            body[g].max(hands)
        });
        (scores, prep, retr)
    }

    /// One frame: a raw pose (`None` when no skeleton was seen).
    pub fn push(&mut self, pose: Option<&[f32; F]>) -> FrameOutput<G> {
        let z = pose.map(|p| self.norm.apply(p));
        let (nets, outputs) = (self.nets, &mut self.outputs);
        let decision = self.windows.push(z.as_ref(), |x: &[f32; I]| {
            for (o, n) in outputs.iter_mut().zip(nets) {
                *o = n.score(x);
            }
        });
        self.last = decision;
        let gap = matches!(decision, Decision::Gap | Decision::NonFinite);
        if gap {
            self.outputs = [0.0; N];
        }
        let ready = self.windows.ready();
        if gap || !ready {
            let event = self.decider.step(None);
            return FrameOutput {
                decision,
                scores: None,
                phase: (0.0, 0.0),
                event,
            };
        }
        let (scores, prep, retr) = self.combine();
        let event = self.decider.step(Some((&scores, prep, retr)));
        FrameOutput {
            decision,
            scores: Some(scores),
            phase: (prep, retr),
            event,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A network that reports one input component.
    struct Probe(usize);
    impl Network<4> for Probe {
        fn score(&self, x: &[f32; 4]) -> f32 {
            x[self.0]
        }
    }

    fn decider(use_phase: bool) -> DeciderConfig<2> {
        DeciderConfig {
            threshold: [0.5, 0.5],
            refractory_frames: 4,
            use_phase,
            rule: [HandRule::Either, HandRule::Both],
            delay_frames: 0,
            gesture_refractory_frames: [0; 2],
            gesture_early_frames: [0; 2],
            smoothing: 0.0,
        }
    }

    #[test]
    fn delay_moves_events_later() {
        let mut d = Decider::new(DeciderConfig {
            delay_frames: 3,
            ..decider(false)
        });
        let frames: std::vec::Vec<u32> = (0..8)
            .filter_map(|k| {
                let s = if k == 1 { [0.9, 0.0] } else { [0.1, 0.0] };
                d.step(Some((&s, 0.0, 0.0)))
            })
            .map(|e| e.frame)
            .collect();
        assert_eq!(frames, [4]);
    }

    #[test]
    fn early_frames_shorten_one_gestures_delay() {
        // delay 3; gesture 1 goes out 2 frames sooner, and an early count above the delay
        // means no delay at all
        let run = |early: [u32; 2]| {
            let mut d = Decider::new(DeciderConfig {
                delay_frames: 3,
                refractory_frames: 0,
                rule: [HandRule::Either; 2],
                gesture_early_frames: early,
                ..decider(false)
            });
            (0..16)
                .filter_map(|k| {
                    let s = match k {
                        1 => [0.9, 0.0],
                        8 => [0.0, 0.9],
                        _ => [0.1, 0.1],
                    };
                    d.step(Some((&s, 0.0, 0.0)))
                })
                .map(|e| (e.frame, e.gesture))
                .collect::<std::vec::Vec<_>>()
        };
        assert_eq!(run([0, 0]), [(4, 0), (11, 1)]);
        assert_eq!(run([0, 2]), [(4, 0), (9, 1)]);
        assert_eq!(run([0, 7]), [(4, 0), (8, 1)]);
    }

    #[test]
    fn window_orders_oldest_first() {
        let mut w = Window::<2, 3>::default();
        for k in 0..4 {
            w.push(&[k as f32, 10.0 + k as f32]);
        }
        assert!(w.is_full());
        assert_eq!(w.input::<6>(), [1.0, 11.0, 2.0, 12.0, 3.0, 13.0]);
    }

    #[test]
    fn decider_rearms_and_respects_refractory() {
        let mut d = Decider::new(decider(false));
        let s = |a: f32, b: f32| [a, b];
        let seq = [
            s(0.9, 0.1),
            s(0.9, 0.1),
            s(0.2, 0.1),
            s(0.9, 0.1),
            s(0.1, 0.1),
            s(0.1, 0.1),
            s(0.9, 0.1),
        ];
        let ev: std::vec::Vec<_> = seq
            .iter()
            .filter_map(|x| d.step(Some((x, 0.0, 0.0))))
            .map(|e| e.frame)
            .collect();
        // frame 0 fires; frame 3 is re-armed but inside the refractory period; frame 6 fires
        assert_eq!(ev, [0, 6]);
        let mut d = Decider::new(decider(false));
        assert!(d.step(Some((&[f32::NAN, 0.1], 0.0, 0.0))).is_none());
        assert!(d.step(None).is_none());
    }

    #[test]
    fn gesture_refractory_blocks_only_its_gesture() {
        let mut d = Decider::new(DeciderConfig {
            refractory_frames: 0,
            gesture_refractory_frames: [5, 0],
            rule: [HandRule::Either; 2],
            ..decider(false)
        });
        // gesture 0 fires at 0, re-arms at 1, is blocked at 2..4, fires at 5; gesture 1 is free
        let seq = [
            [0.9, 0.0],
            [0.1, 0.0],
            [0.9, 0.0],
            [0.1, 0.8],
            [0.1, 0.0],
            [0.9, 0.0],
        ];
        let ev: std::vec::Vec<_> = seq
            .iter()
            .filter_map(|x| d.step(Some((x, 0.0, 0.0))))
            .map(|e| (e.frame, e.gesture))
            .collect();
        assert_eq!(ev, [(0, 0), (3, 1), (5, 0)]);
    }

    #[test]
    fn smoothing_is_causal_restarts_after_gaps_and_ignores_bad_factors() {
        let cfg = DeciderConfig {
            smoothing: 0.5,
            ..decider(false)
        };
        // 0.4, then 0.9: smoothed 0.4, 0.65 → fires on the second frame, not the first
        let mut d = Decider::new(cfg);
        assert!(d.step(Some((&[0.4, 0.0], 0.0, 0.0))).is_none());
        let e = d
            .step(Some((&[0.9, 0.0], 0.0, 0.0)))
            .map(|e| (e.frame, e.score));
        assert_eq!(e, Some((1, 0.65)));
        // a gap restarts the average: a single 0.9 right after it fires at once
        let mut d = Decider::new(cfg);
        assert!(d.step(Some((&[0.0, 0.0], 0.0, 0.0))).is_none());
        assert!(d.step(None).is_none());
        assert!(d.step(Some((&[0.9, 0.0], 0.0, 0.0))).is_some());
        // NaN scores count as 0 inside the average; NaN or out-of-range factors do not panic
        for a in [f32::NAN, -3.0, 7.0, f32::INFINITY] {
            let mut d = Decider::new(DeciderConfig {
                smoothing: a,
                ..decider(false)
            });
            for x in [[f32::NAN, 0.2], [0.9, 0.1], [0.9, f32::NAN]] {
                let _ = d.step(Some((&x, f32::NAN, 0.0)));
            }
        }
        let mut d = Decider::new(DeciderConfig {
            smoothing: f32::NAN,
            ..decider(false)
        });
        assert!(
            d.step(Some((&[0.9, 0.0], 0.0, 0.0))).is_some(),
            "NaN factor = off"
        );
    }

    #[test]
    fn phase_networks_veto_when_they_win() {
        let mut d = Decider::new(decider(true));
        assert!(d.step(Some((&[0.8, 0.0], 0.9, 0.0))).is_none());
        assert!(d.step(Some((&[0.8, 0.0], 0.1, 0.3))).is_some());
    }

    /// A network that counts its evaluations.
    struct Counter(core::cell::Cell<u32>);
    impl Network<4> for Counter {
        fn score(&self, _: &[f32; 4]) -> f32 {
            self.0.set(self.0.get() + 1);
            0.0
        }
    }

    /// A fixed-rate gate every 9 frames.
    fn nine_frame_gate() -> GateConfig {
        GateConfig {
            lower: 0.0,
            upper: f32::MAX,
            idle_frames: 9,
            min_interval_frames: 9,
        }
    }

    #[test]
    fn a_fixed_rate_window_is_scored_every_ninth_frame_and_restarts_after_gaps() {
        // 20 gap frames (as every MSRC-12 recording begins), 27 poses, a 12-frame run of NaN
        // poses, 27 poses: the networks run at the 9-frame gate's emissions once the window of
        // one pose is full, counted from each run's first pose
        let nets = [Counter(core::cell::Cell::new(0))];
        let roles = [Role::Preparation];
        let mut r = Recognizer::<4, 1, 4, 2, 8, Counter>::new(
            PoseNorm::IDENTITY,
            nine_frame_gate(),
            &nets,
            &roles,
            decider(false),
        )
        .unwrap();
        for _ in 0..20 {
            r.push(None);
        }
        let scored = |r: &mut Recognizer<4, 1, 4, 2, 8, Counter>| -> [bool; 27] {
            core::array::from_fn(|t| {
                let before = nets[0].0.get();
                r.push(Some(&[t as f32, 0.0, 0.0, 0.0]));
                nets[0].0.get() > before
            })
        };
        let first = scored(&mut r);
        for _ in 0..12 {
            r.push(Some(&[f32::NAN; 4]));
        }
        let second = scored(&mut r);
        let every9 = core::array::from_fn::<bool, 27, _>(|t| t % 9 == 0);
        assert_eq!(first, every9);
        // after 12 NaN frames the idle period has passed: the first pose is emitted at once
        assert_eq!(second, every9);
    }

    #[test]
    fn gated_window_gives_windows_of_emitted_poses() {
        // a window of 2 poses 9 frames apart: full from the second emission (frame 9) on,
        // each the previous emitted pose and the current one
        let mut gw = GatedWindow::<1, 2>::new(nine_frame_gate()).unwrap();
        let mut got = std::vec::Vec::new();
        for t in 0..27 {
            let d = gw.push(Some(&[t as f32]), |x: &[f32; 2]| got.push((t, *x)));
            assert_eq!(d == Decision::Emit, t % 9 == 0, "frame {t}");
            assert_eq!(gw.ready(), t >= 9, "frame {t}");
        }
        assert_eq!(got, [(9, [0.0, 9.0]), (18, [9.0, 18.0])]);
        assert_eq!(
            gw.push(None, |_: &[f32; 2]| panic!("no window on a gap")),
            Decision::Gap
        );
        let bad = GateConfig {
            min_interval_frames: 0,
            ..nine_frame_gate()
        };
        assert_eq!(
            GatedWindow::<1, 2>::new(bad).err(),
            Some(GateError::Interval)
        );
    }

    #[test]
    fn recognizer_two_hand_rule_and_gaps() {
        // gesture 0: body net on component 0; gesture 1: both hands, left on 1, right on 2;
        // preparation on 3.
        let nets = [Probe(0), Probe(1), Probe(2), Probe(3)];
        let roles = [
            Role::Gesture {
                gesture: 0,
                hand: Hand::Body,
            },
            Role::Gesture {
                gesture: 1,
                hand: Hand::Left,
            },
            Role::Gesture {
                gesture: 1,
                hand: Hand::Right,
            },
            Role::Preparation,
        ];
        let gate = GateConfig {
            lower: 0.0,
            upper: f32::INFINITY,
            idle_frames: 1,
            min_interval_frames: 1,
        };
        let mut r = Recognizer::<4, 1, 4, 2, 8, Probe>::new(
            PoseNorm::IDENTITY,
            gate,
            &nets,
            &roles,
            decider(false),
        )
        .unwrap();
        // only the left hand: the Both rule keeps gesture 1 silent
        let o = r.push(Some(&[0.0, 0.9, 0.1, 0.0]));
        assert_eq!(o.scores, Some([0.0, 0.1]));
        assert!(o.event.is_none());
        let o = r.push(Some(&[0.0, 0.9, 0.8, 0.0]));
        assert_eq!(o.event.map(|e| (e.frame, e.gesture)), Some((1, 1)));
        let o = r.push(None);
        assert!(o.scores.is_none() && o.event.is_none());
        assert!(r.outputs().iter().all(|&x| x == 0.0));
        let o = r.push(Some(&[f32::NAN, 0.0, 0.0, 0.0]));
        assert_eq!(o.decision, Decision::NonFinite);
        assert!(o.event.is_none());
        let bad = [Role::Gesture {
            gesture: 5,
            hand: Hand::Body,
        }];
        assert!(matches!(
            Recognizer::<4, 1, 4, 2, 8, Probe>::new(
                PoseNorm::IDENTITY,
                gate,
                &nets[..1],
                &bad,
                decider(false)
            ),
            Err(RecognizerError::Gesture { gesture: 5 })
        ));
        assert!(matches!(
            Recognizer::<4, 1, 4, 2, 8, Probe>::new(
                PoseNorm::IDENTITY,
                gate,
                &nets,
                &roles[..2],
                decider(false)
            ),
            Err(RecognizerError::Count { .. })
        ));
    }
}
