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
//! - With `interleave = c`, `c` staggered gate copies ([`GatedWindows`], which the host's
//!   training windows run too; copy `k` starts
//!   `GateConfig::copy_start(k)` frames into every run of poses — from the stream's first pose
//!   and again after every gap; until then it counts the frames as gap) feed `c` windows; the
//!   networks score whichever window a pose was just emitted into, so with fixed-rate gating every `n` frames a window of `K` poses `n`
//!   frames apart ends at every frame (`c = n`) or every `n / c`-th frame.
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

use crate::gate::{Decision, Gate, GateConfig, GateError, MAX_INTERLEAVE, RunClock};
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

/// The staggered gate copies and their windows: what turns a stream of standardised poses into
/// network inputs. The [`Recognizer`] runs one with `C = MAX_INTERLEAVE`; the host cuts its
/// training windows with the same code (with a capacity `C` of its own, since training may cut
/// windows at more phases than the recogniser runs).
///
/// Copy `k` of `gate.interleave` starts [`GateConfig::copy_start`]`(k)` frames into every run
/// of poses (from the stream's first pose and again after every gap; until then it counts the
/// frames as gap), so the copies stay staggered after leading or long gaps.
#[derive(Clone, Debug)]
pub struct GatedWindows<const F: usize, const K: usize, const C: usize> {
    gates: [Gate<F>; C],
    windows: [Window<F, K>; C],
    copies: usize,
    starts: [usize; C],
    /// The current run of poses; copy `k` waits `starts[k]` frames into it.
    run: RunClock,
}

impl<const F: usize, const K: usize, const C: usize> GatedWindows<F, K, C> {
    /// `gate.interleave` copies of the gate; the gate's thresholds and interval are checked as
    /// [`Gate::new`] checks them, then `interleave` must be 1 to `C`.
    pub fn new(gate: GateConfig) -> Result<Self, GateError> {
        let one = Gate::new(GateConfig {
            interleave: 1,
            ..gate
        })?;
        if gate.interleave == 0 || gate.interleave as usize > C {
            return Err(GateError::Interleave);
        }
        Ok(GatedWindows {
            gates: core::array::from_fn(|_| one.clone()),
            windows: core::array::from_fn(|_| Window::default()),
            copies: gate.interleave as usize,
            starts: core::array::from_fn(|k| gate.copy_start(k)),
            run: RunClock::default(),
        })
    }

    /// The stream's next frame: a standardised pose, or `None` when there is none. Each
    /// running copy offers the pose to its gate; a copy whose gate emits it appends it to its
    /// window, and when that window is full `emitted` gets its network input (`I = F·K`,
    /// checked at compile time). Returns the frame's gate decision: the first running copy's,
    /// or [`Decision::Emit`] when any copy emitted; [`Decision::Gap`] without a pose. A pose
    /// holding NaN/∞ ends the run like a gap ([`Decision::NonFinite`]).
    pub fn push<const I: usize>(
        &mut self,
        pose: Option<&[f32; F]>,
        mut emitted: impl FnMut(&[f32; I]),
    ) -> Decision {
        let copies = self.copies;
        let Some(z) = pose else {
            self.run.step(false);
            for g in self.gates.iter_mut().take(copies) {
                g.gap();
            }
            return Decision::Gap;
        };
        let into_run = self.run.step(z.iter().all(|v| v.is_finite())) as usize;
        let mut decision = Decision::Gap;
        let mut first = true;
        for ((g, w), &start) in self
            .gates
            .iter_mut()
            .zip(self.windows.iter_mut())
            .zip(&self.starts)
            .take(copies)
        {
            if into_run < start {
                g.gap();
                continue;
            }
            let d = g.push(z);
            if first || d == Decision::Emit {
                decision = d;
                first = false;
            }
            if d == Decision::Emit {
                w.push(z);
                if w.is_full() {
                    emitted(&w.input());
                }
            }
        }
        decision
    }

    /// True when any copy's window holds `K` poses.
    pub fn ready(&self) -> bool {
        self.windows.iter().take(self.copies).any(|w| w.is_full())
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
    /// Peak picking: 0 (off) decides an event on the first frame its gesture's score reaches
    /// the threshold. `n > 0` waits for the score's peak: from that crossing on, the decision
    /// is taken on the first frame the gesture's (smoothed) score falls below its running
    /// maximum, at the latest `n` frames after the crossing, or on a gap; the event is then
    /// emitted `delay_frames` later, so it is still causal with a delay of at most
    /// `n + delay_frames` frames. Re-arming and the refractory periods count from the crossing,
    /// and no other event is decided while one waits for its peak.
    pub peak_frames: u32,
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
    /// A crossing waiting for its peak (peak picking): gesture, highest score so far, frames
    /// since the crossing.
    peak: Option<(u8, f32, u32)>,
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
            peak: None,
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
            // a gap ends the wait for a peak: the best score so far is the event
            return self.peak.take().map(|(gesture, score, _)| Event {
                frame,
                gesture,
                score,
            });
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
        if let Some((g, top, waited)) = self.peak {
            let s = scores.get(usize::from(g)).copied().map_or(0.0, nan_to_zero);
            let waited = waited.saturating_add(1);
            if s < top || waited >= self.cfg.peak_frames {
                self.peak = None;
                return Some(Event {
                    frame,
                    gesture: g,
                    score: top.max(s),
                });
            }
            self.peak = Some((g, s, waited));
            return None;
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
            if self.cfg.peak_frames > 0 {
                self.peak = Some((g as u8, s, 0));
                return None;
            }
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
    windows: GatedWindows<F, K, MAX_INTERLEAVE>,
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
            windows: GatedWindows::new(gate).map_err(RecognizerError::Gate)?,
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
            peak_frames: 0,
        }
    }

    #[test]
    fn peak_picking_decides_at_the_peak_within_the_bound() {
        let run = |peak_frames: u32, delay_frames: u32, seq: &[Option<[f32; 2]>]| {
            let mut d = Decider::new(DeciderConfig {
                peak_frames,
                delay_frames,
                refractory_frames: 0,
                ..decider(false)
            });
            seq.iter()
                .filter_map(|x| d.step(x.as_ref().map(|x| (x, 0.0, 0.0))))
                .map(|e| (e.frame, e.gesture, e.score))
                .collect::<std::vec::Vec<_>>()
        };
        let s = |a: f32| Some([a, 0.0]);
        // crossing at 1, rising to 0.9 at 3, falling at 4: decided at 4 with the peak's score
        let rise = [s(0.1), s(0.6), s(0.7), s(0.9), s(0.8), s(0.2), s(0.1)];
        assert_eq!(run(10, 0, &rise), [(4, 0, 0.9)]);
        assert_eq!(run(10, 2, &rise), [(6, 0, 0.9)], "the delay comes on top");
        // off: the crossing itself; a bound of 2 frames: decided 2 frames after the crossing
        assert_eq!(run(0, 0, &rise), [(1, 0, 0.6)]);
        assert_eq!(run(2, 0, &rise), [(3, 0, 0.9)]);
        // a level score waits for the bound; a gap ends the wait (the event follows the gap)
        let level = [s(0.9), s(0.9), s(0.9), s(0.9), s(0.9), s(0.9)];
        assert_eq!(run(3, 0, &level), [(3, 0, 0.9)]);
        let gap = [s(0.6), s(0.7), None, s(0.1)];
        assert_eq!(run(10, 0, &gap), [(3, 0, 0.7)]);
        // nothing else is decided while an event waits; NaN scores count as 0 and end it
        let other = [s(0.6), Some([0.7, 0.95]), Some([0.1, 0.95]), s(0.1)];
        assert_eq!(run(10, 0, &other), [(2, 0, 0.7)]);
        let nan = [s(0.6), s(f32::NAN), s(0.1)];
        assert_eq!(run(10, 0, &nan), [(1, 0, 0.6)]);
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

    /// A fixed-rate gate every 9 frames in `copies` staggered copies.
    fn nine_frame_gate(copies: u32) -> GateConfig {
        GateConfig {
            lower: 0.0,
            upper: f32::MAX,
            idle_frames: 9,
            min_interval_frames: 9,
            interleave: copies,
        }
    }

    /// Pushes 27 poses into `r` and returns the frames on which its counting network ran.
    fn scored_frames(r: &mut Recognizer<4, 1, 4, 2, 8, Counter>, net: &Counter) -> [bool; 27] {
        core::array::from_fn(|t| {
            let before = net.0.get();
            r.push(Some(&[t as f32, 0.0, 0.0, 0.0]));
            net.0.get() > before
        })
    }

    #[test]
    fn staggered_copies_spread_over_the_gate_interval() {
        // frames at which the networks run, for a fixed-rate gate every 9 frames in `c` copies
        let scored = |c: u32| {
            let nets = [Counter(core::cell::Cell::new(0))];
            let roles = [Role::Preparation];
            let mut r = Recognizer::<4, 1, 4, 2, 8, Counter>::new(
                PoseNorm::IDENTITY,
                nine_frame_gate(c),
                &nets,
                &roles,
                decider(false),
            )
            .unwrap();
            scored_frames(&mut r, &nets[0])
        };
        let every = |n: usize| core::array::from_fn::<bool, 27, _>(|t| t % n == 0);
        assert_eq!(scored(1), every(9));
        assert_eq!(scored(3), every(3));
        // 9 copies would exceed MAX_INTERLEAVE; 8 copies start on consecutive frames
        let eight = scored(8);
        assert!((0..27).all(|t| eight[t] == (t % 9 != 8)));
        let g = GateConfig {
            min_interval_frames: 1,
            interleave: 3,
            ..GateConfig::default()
        };
        assert_eq!(
            [g.copy_start(0), g.copy_start(1), g.copy_start(2)],
            [0, 1, 2]
        );
    }

    #[test]
    fn gated_windows_run_more_copies_than_the_recogniser_when_their_capacity_allows() {
        // 9 copies of the 9-frame gate (training windows at every phase): a window of 2 poses
        // 9 frames apart ends at every frame from frame 9 on, each the pose 9 frames back and
        // the current one; the recogniser's capacity (MAX_INTERLEAVE = 8) refuses 9
        let mut gw = GatedWindows::<1, 2, 16>::new(nine_frame_gate(9)).unwrap();
        let mut got = [[f32::NAN; 2]; 27];
        for (t, slot) in got.iter_mut().enumerate() {
            let d = gw.push(Some(&[t as f32]), |x: &[f32; 2]| *slot = *x);
            assert_eq!(
                d,
                Decision::Emit,
                "frame {t}: every frame starts or continues a copy"
            );
            assert_eq!(gw.ready(), t >= 9, "frame {t}");
        }
        for (t, x) in got.iter().enumerate() {
            if t < 9 {
                assert!(x[0].is_nan(), "frame {t}: no window full yet");
            } else {
                assert_eq!(*x, [(t - 9) as f32, t as f32]);
            }
        }
        // a gap: no window and Gap
        assert_eq!(
            gw.push(None, |_: &[f32; 2]| panic!("no window on a gap")),
            Decision::Gap
        );
        for cap_err in [
            GatedWindows::<1, 2, MAX_INTERLEAVE>::new(nine_frame_gate(9)).err(),
            GatedWindows::<1, 2, 16>::new(nine_frame_gate(17)).err(),
            GatedWindows::<1, 2, 16>::new(nine_frame_gate(0)).err(),
        ] {
            assert_eq!(cap_err, Some(GateError::Interleave));
        }
        let bad = GateConfig {
            min_interval_frames: 0,
            ..nine_frame_gate(0)
        };
        // the gate's own checks come first, as in Gate::new
        assert_eq!(
            GatedWindows::<1, 2, 16>::new(bad).err(),
            Some(GateError::Interval)
        );
    }

    #[test]
    fn staggered_copies_stay_staggered_after_leading_and_long_gaps() {
        // a 9-frame gate in 3 copies over 20 gap frames (as every MSRC-12 recording begins),
        // 27 poses, a 12-frame gap (NaN poses), 27 poses: in every run the networks run on
        // every 3rd pose from the run's first, not on every 9th (copies in step)
        let nets = [Counter(core::cell::Cell::new(0))];
        let roles = [Role::Preparation];
        let mut r = Recognizer::<4, 1, 4, 2, 8, Counter>::new(
            PoseNorm::IDENTITY,
            nine_frame_gate(3),
            &nets,
            &roles,
            decider(false),
        )
        .unwrap();
        for _ in 0..20 {
            r.push(None);
        }
        let first = scored_frames(&mut r, &nets[0]);
        for _ in 0..12 {
            r.push(Some(&[f32::NAN; 4]));
        }
        let runs = [first, scored_frames(&mut r, &nets[0])];
        let every3 = core::array::from_fn::<bool, 27, _>(|t| t % 3 == 0);
        assert_eq!(runs, [every3, every3]);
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
            interleave: 1,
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
