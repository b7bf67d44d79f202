//! Training the gesture networks on the host: phase labels, window samples produced by the
//! core's own gate and window, the thesis's online backpropagation and a better mini-batch Adam,
//! early stopping and event-threshold selection on subjects held out of training.
//!
//! Guarantees: every random choice comes from a `Pcg32` seeded by [`TrainConfig::seed`] (and
//! the network's index), so a run is reproducible bit for bit; the training inputs are made by
//! `gesticam_core::gate::Gate` and `gesticam_core::gestures::Window` exactly as the recogniser
//! makes them at run time; the test subjects of a cross-validation fold are never seen (neither
//! for training, early stopping, nor threshold selection).

use crate::features::{FULL, GESTURES, PositionUnit, Sequence, THESIS};
use anyhow::{Result, bail};
use gesticam_core::gate::GateConfig;
use gesticam_core::gestures::{GatedWindows, HandRule, PoseNorm, Role};
use gesticam_core::mlp::{Mlp, sigmoid};
use indicatif::{ProgressBar, ProgressStyle};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};

/// Poses in a network's window (compile-time: the core network types depend on it).
pub const WINDOW: usize = 5;
/// First hidden layer (the thesis's 25).
pub const H1: usize = 25;
/// Second hidden layer (the thesis's 90).
pub const H2: usize = 90;
/// Network input with the thesis's nine features.
pub const I_THESIS: usize = THESIS * WINDOW;
/// Network input with all features.
pub const I_FULL: usize = FULL * WINDOW;

/// Which pose features the networks see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeatureSet {
    /// The thesis's nine pose parameters.
    Thesis,
    /// All 42 features (see `features`).
    Full,
}

impl FeatureSet {
    /// Features per pose.
    pub fn count(self) -> usize {
        match self {
            FeatureSet::Thesis => THESIS,
            FeatureSet::Full => FULL,
        }
    }
}

/// The optimiser and loss.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Optimizer {
    /// The thesis: online backpropagation with momentum on the squared error, weights uniform in
    /// `±2.4/(fan-in+1)`, stop when an epoch's mean squared error is below `target_mse`.
    Thesis {
        /// Learning rate (0.1).
        lr: f32,
        /// Momentum (0.8).
        momentum: f32,
        /// Convergence criterion on the epoch's mean squared error (0.05).
        target_mse: f32,
        /// Epoch limit (30).
        max_epochs: usize,
    },
    /// Mini-batch Adam on class-balanced binary cross-entropy, early stopping on the held-out
    /// subjects' loss.
    Adam {
        /// Learning rate (0.001).
        lr: f32,
        /// Batch size (32).
        batch: usize,
        /// Epoch limit (40).
        max_epochs: usize,
        /// Epochs without a better validation loss before stopping (5).
        patience: usize,
        /// L2 weight decay (0.001).
        weight_decay: f32,
    },
}

/// Everything a training run depends on. Defaults are [`TrainConfig::better`]; a TOML file may
/// set any subset of the fields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrainConfig {
    /// A name for reports ("better").
    pub name: String,
    /// Features the networks see (full).
    pub features: FeatureSet,
    /// Output gate (default: fixed-rate, a pose every 9th frame — lower 0, upper `f32::MAX`,
    /// idle 9, min interval 9 — so a window of 5 poses 9 frames apart is scored every 9th
    /// frame ([`fixed_rate`]`(9)`); `round7` runs it in 3 staggered copies and scores every
    /// 3rd frame ([`staggered`]`(9, 3)`); `round2` used `dense(6)`, 6 interleaved copies of a
    /// pose every 6th frame, scored at every frame; the `with-gate` preset uses the motion
    /// gate: lower 0.8, upper 4.0, idle 15).
    pub gate: GateConfig,
    /// Frames before an action point labelled as the gesture's stroke (6).
    pub stroke_before: usize,
    /// Frames after an action point labelled as the stroke (3).
    pub stroke_after: usize,
    /// Train the shared preparation and retraction networks and let them veto (true).
    pub phase_networks: bool,
    /// Negative samples per network: every hard negative plus random ones up to this (7000;
    /// 20000 in `round2`).
    pub negatives: usize,
    /// At most this many hard negatives (stroke samples of other gestures) per network, a
    /// random subset (0 = all of them, the default). With dense windows there are six times as
    /// many, and all of them would crowd the rest windows out of the `negatives` budget.
    pub hard_negatives: usize,
    /// Hand speed below which (and near the rest pose) a frame is at rest, shoulder widths per
    /// frame (0.015).
    pub rest_speed: f32,
    /// Distance of both hands from the sequence's rest pose below which a frame is at rest,
    /// shoulder widths (0.35).
    pub rest_distance: f32,
    /// Longest preparation or retraction, frames (45).
    pub max_phase_frames: usize,
    /// Optimiser and loss.
    pub optimizer: Optimizer,
    /// Refractory periods tried on the validation subjects ([10, 20, 30]).
    pub refractory_grid: Vec<u32>,
    /// Event delays tried on the validation subjects, frames ([0, 4, 8, 12]).
    pub delay_grid: Vec<u32>,
    /// Thresholds tried on the validation subjects (0.3 to 0.95 by 0.05, 0.97, 0.99).
    pub threshold_grid: Vec<f32>,
    /// How many of the training subjects (the highest-numbered) are held out for early stopping
    /// and threshold selection (3; 2 in `round2` and `round3`). With refitting the networks
    /// are trained again on all training subjects anyway, so a third held-out subject costs
    /// the final networks nothing and makes the decision settings less particular to two
    /// people.
    pub validation_subjects: usize,
    /// Seed of every random choice (5).
    pub seed: u64,
    /// Uniform noise of this standard deviation added to every standardised training input,
    /// drawn afresh each epoch (0 = off, the default: it did not help on the validation
    /// subjects).
    pub input_noise: f32,
    /// Repeat every positive sample so positives and negatives are equally many (false; the
    /// thesis preset sets it: online backpropagation on the squared error has no class weights,
    /// and without balancing it converges to "never" within one epoch).
    pub oversample_positives: bool,
    /// After early stopping and threshold selection, train every network again on the
    /// training and validation subjects together for the epoch count early stopping chose
    /// (Adam only; the thresholds are kept) (false).
    pub refit: bool,
    /// Refine the common event threshold per gesture on the validation subjects (true).
    pub per_gesture_thresholds: bool,
    /// Score smoothing factors tried on the validation subjects (`[0]`: off; see
    /// `DeciderConfig::smoothing`).
    pub smoothing_grid: Vec<f32>,
    /// Peak-picking bounds tried on the validation subjects, frames (`[0]`: off, the default;
    /// see `DeciderConfig::peak_frames`: decide at the score's peak, at most this many frames
    /// after the threshold crossing). Must not be empty.
    pub peak_grid: Vec<u32>,
    /// Per-gesture refractory periods tried on the validation subjects, frames (empty: none).
    pub gesture_refractory_grid: Vec<u32>,
    /// Staggered gate copies used to cut *training* windows (0, the default: as many as the
    /// gate's `interleave`; 1 in `round7`: one phase, though the recogniser runs 3). With a
    /// fixed-rate gate every `n` frames, `n` gives a window ending at every frame: `n` times
    /// the examples, each a window the recogniser would see at another phase.
    pub train_interleave: u32,
    /// Polyak averaging (Adam only): the network validated and kept is an exponential moving
    /// average of the weights with this decay per mini-batch step (0 = off, the raw weights).
    /// Averaging along the optimiser's path is an ensemble at no inference cost.
    pub weight_averaging: f32,
    /// Time-warp augmentation: every fitting sequence is added again resampled at each of these
    /// speeds (1.2 = 20 % faster), tags moved with it (empty: none).
    pub time_warp: Vec<f32>,
    /// Independently seeded networks per role whose outputs are averaged before the decider
    /// (`gesticam_core::mlp::Mean`) (3; 1 in `round2`: a single set). Member 0 is the network a single-set
    /// model trains; member `m` draws its initialisation and samples from network index
    /// `k + 64·m`. Costs `ensemble` times the training and the per-window inference.
    pub ensemble: usize,
    /// Mirror augmentation: every fitting sequence whose action points are all of these
    /// gestures (MSRC-12 numbers 1..=12, G1 = 1) is added again as its mirror image
    /// ([`crate::features::mirror_features`]: left and right swapped in the torso frame), with
    /// the same tags. Meant for gestures that are their own mirror image (both arms alike);
    /// a one-handed gesture's mirror image is another movement (empty: none, the default).
    pub mirror_gestures: Vec<u8>,
    /// Shaped stroke targets: a window ending `d` frames (1 to `soft_margin`) outside a tag's
    /// stroke labels (`stroke_before`, `stroke_after`) is a partial positive of that gesture's
    /// network with target `1 − d/(soft_margin + 1)` (cross-entropy on the soft target, weighted
    /// between the positive and the negative class weight), instead of a plain negative; every
    /// such window joins that network's training samples. Other networks still see it as a
    /// negative (0 = off, binary stroke labels, the default). Adam only: the thesis optimiser
    /// trains on binary targets.
    pub soft_margin: usize,
    /// Loss weight of a hard negative — a window of another gesture's stroke — in a gesture
    /// network's training (Adam only; 1 = every negative alike, the default). Above 1 the
    /// networks are pushed to tell the gestures apart rather than gesture from rest; the
    /// validation loss for early stopping stays unweighted.
    pub hard_negative_weight: f32,
    /// Train the gesture networks of each ensemble member together (Adam only): every window is
    /// one of 13 classes — a gesture's stroke or none — and the 12 networks' pre-sigmoid
    /// outputs, with a fixed 0 for "none", are the logits of one softmax with class-balanced
    /// cross-entropy. At run time nothing changes (each network's sigmoid is then its
    /// gesture's probability against "none"), but the networks learn to rank the gestures
    /// against each other, as winner-takes-all uses them. The samples are every stroke window
    /// of every gesture plus `negatives` random rest windows; early stopping on the joint
    /// validation loss. The phase networks train alone as before (false, the default).
    pub joint_gestures: bool,
    /// Label smoothing of the Adam cross-entropy: the hard stroke and rest targets become
    /// `1 − ε` and `ε`, in `[0, 0.5)` (0.05; 0 = off, as before round 11 and in every preset
    /// but `better` and `round11`). The networks then stop short of 0 and 1. Early stopping
    /// still uses the plain loss. Adam only; a TOML that picks the thesis optimiser or
    /// `joint_gestures` and does not set it gets 0.
    pub label_smoothing: f32,
    /// The unit of the position features (`body-lengths`, the default: the arm features in the
    /// person's arm length and the leg features in their leg length, each measured causally
    /// where the limbs hang straight; `arm-length`: only the arm features so; `shoulder-width`:
    /// everything in the frame's shoulder width, as in every preset before round 12; see
    /// [`PositionUnit`]). Only the all-feature set has position features. Sequences are
    /// converted on the way in (training, and every run of the model); a recording in
    /// shoulder widths carries no limb lengths, cannot be converted and is refused by name.
    pub position_unit: PositionUnit,
    /// Per gesture (G1 first), frames by which the positives of the gesture's *own* network
    /// sit after the action point (empty: none; `better` shifts G11 by 5). MSRC-12 tags G11
    /// (beat both) at the last beat of a series: a window ending at that beat looks like one
    /// ending at any earlier beat, and only a few frames later has it seen the beating stop.
    /// The gesture's windows at the action point that fall outside the shifted labels become
    /// its network's hard negatives ("not yet"); every other network and the phase labels keep
    /// the labels at the action point ([`Labels::own`]). The decider takes the shift off the
    /// gesture's event delay (`DeciderConfig::gesture_early_frames`), so its events are not
    /// later than the others'. Empty or 12 values, each at most [`MAX_STROKE_SHIFT`] (events
    /// match tags at most 15 frames away).
    pub stroke_shift: Vec<u32>,
}

/// The largest per-gesture [`TrainConfig::stroke_shift`], frames.
pub const MAX_STROKE_SHIFT: u32 = 12;

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig::better()
    }
}

impl TrainConfig {
    /// The better configuration: [`TrainConfig::round15`] (issue 5, fifteenth round;
    /// BENCHMARKS.md round 15), round 12's (positions in the person's limb lengths) with G11's
    /// labels after its action point. Round
    /// 7 had adopted [`TrainConfig::round7`], but its evidence came from gate copies that ran in step (every
    /// MSRC-12 recording begins with gap frames); once the copies were fixed, scoring every 3rd
    /// frame no longer beat round 4 in the paired test.
    pub fn better() -> Self {
        TrainConfig {
            name: "better".into(),
            ..TrainConfig::round15()
        }
    }

    /// `better` of the fifteenth round: [`TrainConfig::round12`] with G11's own network
    /// trained to fire 5 frames after the action point and its event delay 5 frames shorter
    /// (`stroke_shift`; MSRC-12 tags G11 at the last beat of a series). It passed round 15's
    /// paired test on the inner folds' seeds 5–9 (+0.006 macro-F1, +0.010 arms-only) and on
    /// fresh seeds 20–24 (+0.007, +0.009), each more than 2.5 SE (BENCHMARKS.md round 15).
    pub fn round15() -> Self {
        let mut stroke_shift = vec![0; GESTURES];
        stroke_shift[10] = 5;
        TrainConfig {
            name: "round15".into(),
            stroke_shift,
            ..TrainConfig::round12()
        }
    }

    /// `better` of the twelfth round: [`TrainConfig::round11`] with the position features in
    /// the person's limb lengths instead of the frame's shoulder width (`position_unit =
    /// "body-lengths"`: the arms in arm lengths, the legs in leg lengths). It failed round 12's
    /// paired test on the inner folds' seeds 5–9 on arms-only (+0.009, 1.6 SE), passed the
    /// confirmation on fresh seeds 10–14 (+0.014 macro-F1, +0.012 arms-only, each more than
    /// 4 SE) and the outer CV's veto (BENCHMARKS.md round 12).
    pub fn round12() -> Self {
        TrainConfig {
            name: "round12".into(),
            position_unit: PositionUnit::BodyLengths,
            ..TrainConfig::round11()
        }
    }

    /// `better` of the eleventh round: [`TrainConfig::round4`] with label smoothing 0.05 on the
    /// stroke and rest targets (`label_smoothing`). It passed round 11's paired test on the
    /// inner folds (+0.013 macro-F1, +0.012 arms-only over seeds 5–9, each more than 3 SE).
    pub fn round11() -> Self {
        TrainConfig {
            name: "round11".into(),
            label_smoothing: 0.05,
            ..TrainConfig::round4()
        }
    }

    /// `better` of the seventh round: [`TrainConfig::round4`] scored every 3rd frame. The
    /// 9-frame gate runs in 3 staggered copies ([`staggered`]`(9, 3)`), so a window of 5 poses
    /// 9 frames apart ends at every 3rd frame instead of every 9th; the training windows are
    /// cut at one phase (`train_interleave = 1`). Round 7 measured it with the copies in step
    /// (scored every 9th frame, three times); since the copy-start fix it does what it says.
    pub fn round7() -> Self {
        TrainConfig {
            name: "round7".into(),
            gate: staggered(9, 3),
            train_interleave: 1,
            ..TrainConfig::round4()
        }
    }

    /// [`TrainConfig::round4`] with time-warp augmentation at 0.75× and 1.5× (every fitting
    /// sequence added again at both speeds, tags moved with it). Round 9's paired test on the
    /// inner folds (p01–p08, six training subjects) passed it, but on the outer folds (eight
    /// training subjects) it lost 0.009 arms-only on average and all three seeds lost on the
    /// one pair of subjects no selection had seen (p09–p10), so it was not made `better`
    /// (BENCHMARKS.md round 9).
    pub fn warp() -> Self {
        TrainConfig {
            name: "warp".into(),
            time_warp: vec![0.75, 1.5],
            ..TrainConfig::round4()
        }
    }

    /// `better` of the fourth round: [`TrainConfig::round3`] with early stopping and the
    /// decision settings chosen on **three** held-out subjects instead of two (then refit on
    /// all), on the 42 features of `features` (round 4 added the hands' distances from the
    /// head and from each other and their mirror asymmetry); scored every 9th frame.
    pub fn round4() -> Self {
        TrainConfig {
            name: "round4".into(),
            validation_subjects: 3,
            ..TrainConfig::round3()
        }
    }

    /// `better` of the third round: [`TrainConfig::round2`] with windows of 5 poses **9**
    /// frames apart (1.2 s) scored every 9th frame, and an **ensemble of 3** seeded network
    /// sets per role, averaged, each network trained on 7,000 negatives (so training takes
    /// about as long as one set on 20,000); two validation subjects. (It ran on 37 features;
    /// this preset uses today's 42.)
    pub fn round3() -> Self {
        TrainConfig {
            name: "round3".into(),
            gate: fixed_rate(9),
            ensemble: 3,
            negatives: 7_000,
            ..TrainConfig::round2()
        }
    }

    /// `better` of the second round: all features, fixed-rate windows of 5 poses 6 frames
    /// apart scored at every frame, one network per role, phase networks, Adam on balanced
    /// cross-entropy with early stopping, then refitting on every training subject; score
    /// smoothing and per-gesture refractory periods chosen on the validation subjects.
    pub fn round2() -> Self {
        TrainConfig {
            name: "round2".into(),
            features: FeatureSet::Full,
            gate: dense(6),
            stroke_before: 6,
            stroke_after: 3,
            phase_networks: true,
            negatives: 20_000,
            hard_negatives: 0,
            rest_speed: 0.015,
            rest_distance: 0.35,
            max_phase_frames: 45,
            optimizer: Optimizer::Adam {
                lr: 0.001,
                batch: 32,
                max_epochs: 40,
                patience: 5,
                weight_decay: 1e-3,
            },
            refractory_grid: vec![10, 20, 30],
            delay_grid: vec![0, 4, 8, 12],
            threshold_grid: (6..=19)
                .map(|k| k as f32 * 0.05)
                .chain([0.97, 0.99])
                .collect(),
            validation_subjects: 2,
            seed: 5,
            input_noise: 0.0,
            oversample_positives: false,
            refit: true,
            per_gesture_thresholds: true,
            smoothing_grid: vec![0.0, 0.5, 0.7, 0.8, 0.9],
            peak_grid: vec![0],
            gesture_refractory_grid: vec![0, 20, 30, 45, 60, 90],
            train_interleave: 0,
            time_warp: Vec::new(),
            weight_averaging: 0.0,
            ensemble: 1,
            mirror_gestures: Vec::new(),
            soft_margin: 0,
            hard_negative_weight: 1.0,
            joint_gestures: false,
            label_smoothing: 0.0,
            position_unit: PositionUnit::ShoulderWidth,
            stroke_shift: Vec::new(),
        }
    }

    /// The thesis's configuration: its nine features, the motion gate, phase networks, online
    /// backpropagation with momentum (lr 0.1, momentum 0.8, MSE, stop at 0.05, at most 10
    /// epochs) on balanced examples (positives repeated, 8000 negatives).
    pub fn thesis() -> Self {
        TrainConfig {
            name: "thesis".into(),
            features: FeatureSet::Thesis,
            gate: motion_gate(),
            negatives: 8000,
            oversample_positives: true,
            optimizer: Optimizer::Thesis {
                lr: 0.1,
                momentum: 0.8,
                target_mse: 0.05,
                max_epochs: 10,
            },
            ..TrainConfig::previous()
        }
    }

    /// `better` as it was before dense scoring, refitting, smoothing and per-gesture refractory
    /// periods (issue 5, first round): a window scored every 6th frame, networks fitted on the
    /// training subjects without the validation ones.
    pub fn previous() -> Self {
        TrainConfig {
            name: "previous".into(),
            gate: fixed_rate(6),
            refit: false,
            smoothing_grid: vec![0.0],
            gesture_refractory_grid: Vec::new(),
            ..TrainConfig::round2()
        }
    }

    /// A named built-in configuration: `better`, `round2`, `round3`, `round4`, `round7`,
    /// `round11`, `round12` and `round15` (the second to fourth, the seventh, the eleventh, the
    /// twelfth and the fifteenth rounds' `better`; `better` is `round15`, which is `round12`
    /// with G11's labels 5 frames after its action point; `round12` is `round11` with positions
    /// in limb lengths; `round11` is `round4` with label smoothing; `round7` is `round4` scored every
    /// 3rd frame), `warp` (`round4` with time-warped copies, see [`TrainConfig::warp`]),
    /// `thesis`, `previous` (see [`TrainConfig::previous`]), `stride` (`round2` scored every
    /// 6th frame only, trained on those windows), or an ablation of `better`: `no-features`
    /// (thesis features), `with-gate` (the motion gate instead of fixed-rate windows),
    /// `no-phase` (no preparation/retraction networks), `stride-ensemble3` (windows 6 frames
    /// apart instead of 9), `no-ensemble` (one network set on 20,000 negatives), `no-refit`
    /// (networks from the fitting subjects only), `no-smoothing` (no score smoothing, no
    /// per-gesture refractory periods), `no-label-smoothing` (hard 0 / 1 targets),
    /// `shoulder-width-units` (positions in the frame's shoulder width, i.e. `round11` with
    /// `stroke_shift`), `no-stroke-shift` (G11's labels at its action point, i.e. `round12`);
    /// `thesis-unbalanced` (the thesis without balancing).
    pub fn named(name: &str) -> Result<Self> {
        let b = TrainConfig::better();
        Ok(match name {
            "better" => b,
            "thesis" => TrainConfig::thesis(),
            "no-features" => TrainConfig {
                name: name.into(),
                features: FeatureSet::Thesis,
                ..b
            },
            "with-gate" => TrainConfig {
                name: name.into(),
                gate: motion_gate(),
                ..b
            },
            "thesis-unbalanced" => TrainConfig {
                name: name.into(),
                oversample_positives: false,
                ..TrainConfig::thesis()
            },
            "no-phase" => TrainConfig {
                name: name.into(),
                phase_networks: false,
                ..b
            },
            "round2" => TrainConfig::round2(),
            "round3" => TrainConfig::round3(),
            "round4" => TrainConfig::round4(),
            "round7" => TrainConfig::round7(),
            "round11" => TrainConfig::round11(),
            "round12" => TrainConfig::round12(),
            "round15" => TrainConfig::round15(),
            "no-stroke-shift" => TrainConfig {
                name: name.into(),
                stroke_shift: Vec::new(),
                ..b
            },
            "shoulder-width-units" => TrainConfig {
                name: name.into(),
                position_unit: PositionUnit::ShoulderWidth,
                ..b
            },
            "no-label-smoothing" => TrainConfig {
                name: name.into(),
                label_smoothing: 0.0,
                ..b
            },
            "warp" => TrainConfig::warp(),
            "stride" => TrainConfig {
                name: name.into(),
                gate: fixed_rate(6),
                ..TrainConfig::round2()
            },
            "no-ensemble" => TrainConfig {
                name: name.into(),
                ensemble: 1,
                negatives: 20_000,
                ..b
            },
            "no-refit" => TrainConfig {
                name: name.into(),
                refit: false,
                ..b
            },
            "no-smoothing" => TrainConfig {
                name: name.into(),
                smoothing_grid: vec![0.0],
                gesture_refractory_grid: Vec::new(),
                ..b
            },
            "stride-ensemble3" => TrainConfig {
                name: name.into(),
                gate: fixed_rate(6),
                ..b
            },
            "previous" => TrainConfig::previous(),
            other => bail!(
                "unknown configuration {other:?} (better, round2, round3, round4, round7, round11, round12, warp, thesis, thesis-unbalanced, previous, no-features, with-gate, no-phase, stride, stride-ensemble3, no-ensemble, no-refit, no-smoothing, no-label-smoothing, shoulder-width-units)"
            ),
        })
    }

    /// Reads a TOML configuration; missing fields take the [`TrainConfig::better`] defaults.
    pub fn from_toml(text: &str) -> Result<Self> {
        let t: toml::Table = toml::from_str(text)?;
        Self::check_fields(&t)?;
        let set = t.contains_key("label_smoothing");
        let mut c: TrainConfig = t.try_into()?;
        c.plain_labels_unless_set(set);
        c.validate()?;
        Ok(c)
    }

    /// `label_smoothing` is 0 when a TOML picks the thesis optimiser or `joint_gestures` and
    /// does not set it: those train on plain 0 / 1 labels, so `better`'s default does not
    /// carry over to them (setting it there explicitly is refused by `validate`).
    fn plain_labels_unless_set(&mut self, set: bool) {
        let plain = matches!(self.optimizer, Optimizer::Thesis { .. }) || self.joint_gestures;
        if plain && !set {
            self.label_smoothing = 0.0;
        }
    }

    /// This configuration with the fields of a TOML text put over it (the other fields stay
    /// as they are; unknown fields are refused, as in [`TrainConfig::from_toml`]).
    pub fn overlaid(&self, text: &str) -> Result<Self> {
        let over: toml::Table = toml::from_str(text)?;
        Self::check_fields(&over)?;
        let mut t = toml::Table::try_from(self)?;
        let set = over.contains_key("label_smoothing");
        for (k, v) in over {
            match (t.get_mut(&k), v) {
                // a partial `[gate]` table changes only the fields it names
                (Some(toml::Value::Table(base)), toml::Value::Table(part)) if k == "gate" => {
                    base.extend(part)
                }
                (_, v) => {
                    t.insert(k, v);
                }
            }
        }
        let mut c: TrainConfig = t.try_into()?;
        c.plain_labels_unless_set(set);
        c.validate()?;
        Ok(c)
    }

    /// Refuses a field (or a field of `[gate]` or `[optimizer]`) that no configuration has: a
    /// misspelt name would otherwise be ignored without a word.
    fn check_fields(t: &toml::Table) -> Result<()> {
        let known = toml::Table::try_from(TrainConfig::better())?;
        let keys = |v: &toml::Value| -> Vec<String> {
            v.as_table()
                .map(|t| t.keys().cloned().collect())
                .unwrap_or_default()
        };
        let mut optimizer_keys = keys(&toml::Value::try_from(TrainConfig::better().optimizer)?);
        optimizer_keys.extend(keys(&toml::Value::try_from(
            TrainConfig::thesis().optimizer,
        )?));
        for (k, v) in t {
            let Some(default) = known.get(k) else {
                bail!(
                    "unknown field `{k}`; the fields are: {}",
                    known.keys().cloned().collect::<Vec<_>>().join(", ")
                );
            };
            let allowed = match k.as_str() {
                "gate" => keys(default),
                "optimizer" => optimizer_keys.clone(),
                _ => continue,
            };
            for f in keys(v) {
                if !allowed.contains(&f) {
                    bail!(
                        "unknown field `{f}` in [{k}]; its fields are: {}",
                        allowed.join(", ")
                    );
                }
            }
        }
        Ok(())
    }

    /// Checks the settings a TOML file or a caller may get wrong (training refuses a
    /// configuration that fails this).
    pub fn validate(&self) -> Result<()> {
        let c = self;
        let max = crate::model::MAX_ENSEMBLE;
        if !(1..=max).contains(&c.ensemble) {
            bail!("ensemble {}: expected 1 to {max} network sets", c.ensemble);
        }
        if let Some(g) = c
            .mirror_gestures
            .iter()
            .find(|&&g| !(1..=GESTURES).contains(&(g as usize)))
        {
            bail!(
                "mirror_gestures: gesture {g} is not an MSRC-12 gesture number (1 to {GESTURES})"
            );
        }
        if c.peak_grid.is_empty() {
            bail!("peak_grid must not be empty ([0] = no peak picking)");
        }
        if !c.stroke_shift.is_empty() && c.stroke_shift.len() != GESTURES {
            bail!(
                "stroke_shift holds {} values: expected none or one per gesture ({GESTURES}, G1 first)",
                c.stroke_shift.len()
            );
        }
        if let Some((g, s)) = c
            .stroke_shift
            .iter()
            .enumerate()
            .find(|(_, s)| **s > MAX_STROKE_SHIFT)
        {
            bail!(
                "stroke_shift of G{}: {s} frames, at most {MAX_STROKE_SHIFT} (events match tags at most 15 frames away)",
                g + 1
            );
        }
        if c.train_interleave as usize > MAX_TRAIN_COPIES {
            bail!(
                "train_interleave {}: at most {MAX_TRAIN_COPIES} gate copies (0 = the gate's interleave)",
                c.train_interleave
            );
        }
        if !(c.hard_negative_weight.is_finite() && c.hard_negative_weight > 0.0) {
            bail!(
                "hard_negative_weight {}: expected a finite weight above 0 (1 = off)",
                c.hard_negative_weight
            );
        }
        if !(c.label_smoothing.is_finite() && (0.0..0.5).contains(&c.label_smoothing)) {
            bail!(
                "label_smoothing {}: expected a number in [0, 0.5) (0 = off)",
                c.label_smoothing
            );
        }
        if c.label_smoothing != 0.0 && !matches!(c.optimizer, Optimizer::Adam { .. }) {
            bail!("label_smoothing needs the Adam optimiser (the thesis trains on 0 and 1)");
        }
        if c.joint_gestures {
            if !matches!(c.optimizer, Optimizer::Adam { .. }) {
                bail!("joint_gestures needs the Adam optimiser");
            }
            if c.soft_margin != 0
                || c.weight_averaging != 0.0
                || c.input_noise != 0.0
                || c.hard_negative_weight != 1.0
                || c.label_smoothing != 0.0
                || c.oversample_positives
            {
                bail!(
                    "joint_gestures trains on plain class labels: soft_margin, weight_averaging, input_noise, label_smoothing must be 0, hard_negative_weight 1 and oversample_positives false"
                );
            }
        }
        Ok(())
    }
}

/// [`fixed_rate`] in `n` staggered copies: a window of poses `n` frames apart ends at every
/// frame (the networks run at every frame instead of every `n`-th).
pub fn dense(n: u32) -> GateConfig {
    staggered(n, n)
}

/// [`fixed_rate`] in `copies` staggered copies: copy `k` starts at frame `k·max(1, n /
/// copies)` (integer division, `GateConfig::copy_start`), so with `copies` dividing `n` a
/// window ends at every `n/copies`-th frame.
pub fn staggered(n: u32, copies: u32) -> GateConfig {
    GateConfig {
        interleave: copies,
        ..fixed_rate(n)
    }
}

/// A gate that emits exactly every `n`-th frame (lower 0, no jump rejection).
pub fn fixed_rate(n: u32) -> GateConfig {
    GateConfig {
        lower: 0.0,
        upper: f32::MAX,
        idle_frames: n,
        min_interval_frames: n,
        interleave: 1,
    }
}

/// The thesis's motion gate with the thresholds chosen on the validation subjects (lower 0.8,
/// upper 4.0 standardised RMS units, idle 15 frames).
pub fn motion_gate() -> GateConfig {
    GateConfig {
        lower: 0.8,
        upper: 4.0,
        idle_frames: 15,
        min_interval_frames: 1,
        interleave: 1,
    }
}

/// The gate that cuts training windows: the run-time gate with
/// [`TrainConfig::train_interleave`] copies (when set).
pub fn training_gate(cfg: &TrainConfig) -> GateConfig {
    let mut g = cfg.gate;
    if cfg.train_interleave > 0 {
        g.interleave = cfg.train_interleave;
    }
    g
}

/// `seq` resampled at `speed` (1.2 plays it 20 % faster): frame `j` of the result is frame
/// `j·speed` of the source, linearly interpolated (angles across the ±π cut take the nearer
/// frame; a gap on either side is a gap); hand velocities are recomputed from the resampled
/// hands exactly as [`crate::features::skeleton_features`] computes them; tags move to
/// `round(frame / speed)`. Causality is untouched: this only makes training sequences.
pub fn time_warp(seq: &Sequence, speed: f32) -> Sequence {
    let n = seq.frames.len();
    if n == 0 || !(speed.is_finite() && speed > 0.0) {
        return seq.clone();
    }
    let m = ((n - 1) as f64 / speed as f64).floor() as usize + 1;
    let mut frames: Vec<Option<[f32; FULL]>> = Vec::with_capacity(m);
    for j in 0..m {
        let x = j as f64 * speed as f64;
        let i = (x.floor() as usize).min(n - 1);
        let frac = (x - i as f64) as f32;
        let f = match (seq.frames[i], seq.frames.get(i + 1).copied().flatten()) {
            (Some(a), _) if frac < 1e-6 => Some(a),
            (Some(a), Some(b)) => Some(core::array::from_fn(|k| {
                if k < THESIS && (b[k] - a[k]).abs() > core::f32::consts::PI {
                    if frac < 0.5 { a[k] } else { b[k] }
                } else {
                    a[k] + frac * (b[k] - a[k])
                }
            })),
            _ => None,
        };
        frames.push(f);
    }
    // velocities (25..31) from the resampled hands (9..15), 0 after a gap, and the
    // asymmetries that depend on them
    crate::features::set_motion(&mut frames);
    let tags = seq
        .tags
        .iter()
        .map(|t| crate::features::TagFrame {
            frame: ((t.frame as f64 / speed as f64).round() as usize).min(m - 1),
            gesture: t.gesture,
        })
        .collect();
    Sequence {
        name: format!("{}@{speed}", seq.name),
        subject: seq.subject,
        frames,
        tags,
        unit: seq.unit,
        body_scale: Vec::new(),
    }
}

/// The mirror image of a sequence (every frame by [`crate::features::mirror_features`], gaps
/// stay gaps, the same tags).
pub fn mirror(seq: &Sequence) -> Sequence {
    Sequence {
        name: format!("{}@mirror", seq.name),
        subject: seq.subject,
        frames: seq
            .frames
            .iter()
            .map(|f| f.as_ref().map(crate::features::mirror_features))
            .collect(),
        tags: seq.tags.clone(),
        // mirroring commutes with the change of unit (both are linear in the positions)
        unit: seq.unit,
        body_scale: seq.body_scale.clone(),
    }
}

/// The fitting sequences; the mirror images of those whose tags are all in
/// [`TrainConfig::mirror_gestures`] (and that have a tag); and, for each
/// [`TrainConfig::time_warp`] speed, resampled copies of the originals.
pub fn augment(seqs: &[Sequence], cfg: &TrainConfig) -> Vec<Sequence> {
    let mut out = seqs.to_vec();
    let mirrored = |s: &&Sequence| {
        !s.tags.is_empty()
            && s.tags
                .iter()
                .all(|t| cfg.mirror_gestures.contains(&(t.gesture + 1)))
    };
    out.extend(seqs.iter().filter(mirrored).map(mirror));
    for &speed in &cfg.time_warp {
        out.extend(seqs.iter().map(|s| time_warp(s, speed)));
    }
    out
}

/// Frame-level targets of one sequence.
#[derive(Clone, Debug, Default)]
pub struct Labels {
    /// Gesture whose stroke covers the frame.
    pub stroke: Vec<Option<u8>>,
    /// Gesture whose own network takes the frame as a positive: the stroke, or for a gesture
    /// with a [`TrainConfig::stroke_shift`] its stroke labels moved that much later. Every
    /// other network, and the phase labels, keep [`Labels::stroke`].
    pub own: Vec<Option<u8>>,
    /// Preparation frames.
    pub preparation: Vec<bool>,
    /// Retraction frames.
    pub retraction: Vec<bool>,
    /// Shaped target near a stroke (see [`TrainConfig::soft_margin`]): the gesture and a value
    /// in (0, 1), on frames within the margin outside its stroke labels.
    pub soft: Vec<Option<(u8, f32)>>,
}

/// Stroke, preparation and retraction labels from the action points, the hands' speed and the
/// rest pose (thesis: a gesture starts when the hands leave the rest pose and ends when they
/// are back). The rest pose is the median hand position over the slowest quarter of the
/// sequence's frames.
pub fn label(seq: &Sequence, cfg: &TrainConfig) -> Labels {
    let n = seq.frames.len();
    let mut l = Labels {
        stroke: vec![None; n],
        own: vec![None; n],
        preparation: vec![false; n],
        retraction: vec![false; n],
        soft: vec![None; n],
    };
    let mut starts = Vec::new();
    // the frames a stroke labels around `centre`, within the sequence
    let span = |centre: usize| {
        (
            centre.saturating_sub(cfg.stroke_before),
            (centre + cfg.stroke_after).min(n.saturating_sub(1)),
        )
    };
    // the gesture's own labels sit `stroke_shift` frames after the action point
    let own_span = |t: &crate::features::TagFrame| {
        span(
            t.frame
                + cfg
                    .stroke_shift
                    .get(usize::from(t.gesture))
                    .map_or(0, |&s| s as usize),
        )
    };
    for t in &seq.tags {
        let (a, b) = span(t.frame);
        l.stroke
            .iter_mut()
            .take(b + 1)
            .skip(a)
            .for_each(|s| *s = Some(t.gesture));
        starts.push((a, b));
        let (a, b) = own_span(t);
        l.own
            .iter_mut()
            .take(b + 1)
            .skip(a)
            .for_each(|s| *s = Some(t.gesture));
    }
    let m = cfg.soft_margin;
    for t in &seq.tags {
        let (a, b) = own_span(t);
        let lo = a.saturating_sub(m);
        for k in lo..(b + m + 1).min(n) {
            let d = if k < a { a - k } else { k.saturating_sub(b) };
            if d == 0 || l.own[k].is_some() {
                continue;
            }
            let v = 1.0 - d as f32 / (m as f32 + 1.0);
            if l.soft[k].is_none_or(|(g, o)| g != t.gesture || o < v) {
                l.soft[k] = Some((t.gesture, v));
            }
        }
    }
    // hands (features 9..15) and their speed (25..31)
    let hands = |f: &[f32; FULL]| -> [f32; 6] { core::array::from_fn(|k| f[9 + k]) };
    let speed = |f: &[f32; FULL]| -> f32 { (25..31).map(|k| f[k] * f[k]).sum::<f32>().sqrt() };
    let mut valid: Vec<(f32, [f32; 6])> = seq
        .frames
        .iter()
        .flatten()
        .filter(|f| f[9..31].iter().all(|v| v.is_finite()))
        .map(|f| (speed(f), hands(f)))
        .collect();
    if valid.len() < 8 {
        return l;
    }
    valid.sort_by(|a, b| a.0.total_cmp(&b.0));
    let slow = &valid[..valid.len() / 4];
    let rest: [f32; 6] = core::array::from_fn(|k| {
        let mut v: Vec<f32> = slow.iter().map(|(_, h)| h[k]).collect();
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    });
    let at_rest: Vec<bool> = seq
        .frames
        .iter()
        .map(|f| match f {
            Some(f) if f[9..31].iter().all(|v| v.is_finite()) => {
                let h = hands(f);
                let d = (0..6).map(|k| (h[k] - rest[k]).powi(2)).sum::<f32>().sqrt();
                d < cfg.rest_distance && speed(f) < cfg.rest_speed
            }
            _ => false,
        })
        .collect();
    starts.sort_unstable();
    for (k, &(a, b)) in starts.iter().enumerate() {
        let prev_end = if k > 0 { starts[k - 1].1 + 1 } else { 0 };
        let next_start = starts.get(k + 1).map_or(n, |s| s.0);
        let mut t = a;
        while t > prev_end && a - t < cfg.max_phase_frames && !at_rest[t - 1] {
            t -= 1;
            if l.stroke[t].is_none() {
                l.preparation[t] = true;
            }
        }
        let mut t = b + 1;
        while t < next_start && t - b <= cfg.max_phase_frames && !at_rest[t] {
            if l.stroke[t].is_none() {
                l.retraction[t] = true;
            }
            t += 1;
        }
    }
    l
}

/// Means and reciprocal standard deviations of the first `F` features over every valid frame.
pub fn fit_norm<const F: usize>(seqs: &[Sequence]) -> PoseNorm<F> {
    let mut sum = [0f64; F];
    let mut sq = [0f64; F];
    let mut n = 0f64;
    for f in seqs.iter().flat_map(|s| s.frames.iter().flatten()) {
        if f[..F].iter().any(|v| !v.is_finite()) {
            continue;
        }
        n += 1.0;
        for k in 0..F {
            sum[k] += f[k] as f64;
            sq[k] += (f[k] as f64).powi(2);
        }
    }
    let n = n.max(1.0);
    let mean: [f32; F] = core::array::from_fn(|k| (sum[k] / n) as f32);
    let inv_std = core::array::from_fn(|k| {
        let var = (sq[k] / n - (sum[k] / n).powi(2)).max(0.0);
        (1.0 / var.sqrt().max(1e-3)) as f32
    });
    PoseNorm { mean, inv_std }
}

/// The first `F` features of a frame.
pub fn project<const F: usize>(f: &[f32; FULL]) -> [f32; F] {
    core::array::from_fn(|k| f[k])
}

/// Network inputs at every gate emission of a set of sequences, with their labels.
#[derive(Clone, Debug, Default)]
pub struct Samples {
    /// Inputs, `len × dim`, row-major.
    pub x: Vec<f32>,
    /// Input size.
    pub dim: usize,
    /// Stroke gesture per sample.
    pub stroke: Vec<Option<u8>>,
    /// The gesture whose own network takes the sample as a positive ([`Labels::own`]); empty
    /// when it is the stroke for every sample.
    pub own: Vec<Option<u8>>,
    /// Preparation per sample.
    pub preparation: Vec<bool>,
    /// Retraction per sample.
    pub retraction: Vec<bool>,
    /// Shaped stroke target per sample (see [`Labels::soft`]).
    pub soft: Vec<Option<(u8, f32)>>,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.stroke.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.stroke.is_empty()
    }
    fn row(&self, i: usize) -> &[f32] {
        &self.x[i * self.dim..(i + 1) * self.dim]
    }
    /// The target of sample `i` for a network of `role`.
    pub fn target(&self, i: usize, role: Role) -> bool {
        match role {
            Role::Gesture { gesture, .. } => {
                self.own.get(i).copied().unwrap_or(self.stroke[i]) == Some(gesture)
            }
            Role::Preparation => self.preparation[i],
            Role::Retraction => self.retraction[i],
        }
    }
    /// The target value of sample `i` for a network of `role`: 1 for a positive, the shaped
    /// value near a stroke of the role's gesture, else 0.
    pub fn target_value(&self, i: usize, role: Role) -> f32 {
        if self.target(i, role) {
            return 1.0;
        }
        match (role, self.soft.get(i).copied().flatten()) {
            (Role::Gesture { gesture, .. }, Some((g, v))) if g == gesture => v,
            _ => 0.0,
        }
    }
}

/// Most staggered gate copies the training windows may be cut with (`train_interleave`; the
/// recogniser itself runs at most `gesticam_core::gate::MAX_INTERLEAVE`).
pub const MAX_TRAIN_COPIES: usize = 16;

/// Runs the core's gate copies and windows (`gesticam_core::gestures::GatedWindows`, the code
/// the recogniser runs) over each sequence and collects every window a pose was emitted into,
/// once full, labelled with the frame's targets.
pub fn windows<const F: usize, const I: usize>(
    seqs: &[Sequence],
    norm: &PoseNorm<F>,
    gate: GateConfig,
    cfg: &TrainConfig,
) -> Result<Samples> {
    let mut s = Samples {
        dim: I,
        ..Samples::default()
    };
    if gate.interleave as usize > MAX_TRAIN_COPIES {
        bail!(
            "{} gate copies for the training windows: at most {MAX_TRAIN_COPIES}",
            gate.interleave
        );
    }
    for seq in seqs {
        let labels = label(seq, cfg);
        let mut gw = GatedWindows::<F, WINDOW, MAX_TRAIN_COPIES>::new(gate)
            .map_err(|e| anyhow::anyhow!("gate: {e}"))?;
        for (t, f) in seq.frames.iter().enumerate() {
            let z = f.as_ref().map(|f| norm.apply(&project::<F>(f)));
            gw.push(z.as_ref(), |x: &[f32; I]| {
                s.x.extend_from_slice(x);
                s.stroke.push(labels.stroke[t]);
                s.own.push(labels.own[t]);
                s.preparation.push(labels.preparation[t]);
                s.retraction.push(labels.retraction[t]);
                s.soft.push(labels.soft[t]);
            });
        }
    }
    Ok(s)
}

/// A trainable network of the thesis's shape with runtime sizes; parameters flat in the order
/// `w1 (H1×I) | b1 | w2 (H2×H1) | b2 | w3 (H2) | b3`.
#[derive(Clone, Debug)]
pub struct TrainNet {
    /// Inputs.
    pub inputs: usize,
    /// Parameters.
    pub p: Vec<f32>,
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut t: f32 = acc.iter().sum();
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

/// Four [`dot`]s of `w`'s rows with the same `x`, each summed exactly as `dot` sums it (eight
/// lanes, then the lanes in order, then the remainder in order), interleaved so that the four
/// chains of additions overlap: the same bits, without waiting on one chain at a time.
fn dot4(w: [&[f32]; 4], x: &[f32]) -> [f32; 4] {
    let mut acc = [[0f32; 8]; 4];
    let rows = w[0]
        .chunks_exact(8)
        .zip(w[1].chunks_exact(8))
        .zip(w[2].chunks_exact(8).zip(w[3].chunks_exact(8)));
    for (((a, b), (c, d)), xc) in rows.zip(x.chunks_exact(8)) {
        for k in 0..8 {
            acc[0][k] += a[k] * xc[k];
            acc[1][k] += b[k] * xc[k];
            acc[2][k] += c[k] * xc[k];
            acc[3][k] += d[k] * xc[k];
        }
    }
    let n = x.len() / 8 * 8;
    core::array::from_fn(|q| {
        let mut t: f32 = acc[q].iter().sum();
        for (a, b) in w[q][n..].iter().zip(&x[n..]) {
            t += a * b;
        }
        t
    })
}

/// A sigmoid layer: `out[j] = sigmoid(dot(w row j, x) + b[j])`, rows of `x.len()` weights, with
/// the same bits as computing each output alone.
fn layer(w: &[f32], b: &[f32], x: &[f32], out: &mut [f32]) {
    let n = x.len();
    let mut j = 0;
    while j + 4 <= out.len() {
        let r = |q: usize| &w[(j + q) * n..(j + q + 1) * n];
        let z = dot4([r(0), r(1), r(2), r(3)], x);
        out[j..j + 4].copy_from_slice(&z);
        j += 4;
    }
    for (jj, o) in out.iter_mut().enumerate().skip(j) {
        *o = dot(&w[jj * n..(jj + 1) * n], x);
    }
    // the logistic function over the whole layer at once (vectorised)
    for (o, bj) in out.iter_mut().zip(b) {
        *o = sigmoid(*o + bj);
    }
}

fn axpy(y: &mut [f32], a: f32, x: &[f32]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

struct Scratch {
    a1: Vec<f32>,
    a2: Vec<f32>,
    d1: Vec<f32>,
    d2: Vec<f32>,
}

impl TrainNet {
    /// Weights uniform in `±2.4/(fan-in+1)` (the thesis's initialisation), biases likewise.
    pub fn new(inputs: usize, rng: &mut Pcg32) -> Self {
        let mut p = Vec::with_capacity(Mlp::<1, H1, H2>::PARAMS + (inputs - 1) * H1);
        let mut layer = |fan_in: usize, count: usize, p: &mut Vec<f32>| {
            let a = 2.4 / (fan_in as f32 + 1.0);
            for _ in 0..count {
                let u = (rng.next_u32() >> 8) as f32 / 16_777_216.0;
                p.push(a * (2.0 * u - 1.0));
            }
        };
        layer(inputs, H1 * inputs + H1, &mut p);
        layer(H1, H2 * H1 + H2, &mut p);
        layer(H2, H2 + 1, &mut p);
        TrainNet { inputs, p }
    }

    fn offsets(&self) -> [usize; 6] {
        let i = self.inputs;
        let w1 = 0;
        let b1 = w1 + H1 * i;
        let w2 = b1 + H1;
        let b2 = w2 + H2 * H1;
        let w3 = b2 + H2;
        let b3 = w3 + H2;
        [w1, b1, w2, b2, w3, b3]
    }

    fn scratch() -> Scratch {
        Scratch {
            a1: vec![0.0; H1],
            a2: vec![0.0; H2],
            d1: vec![0.0; H1],
            d2: vec![0.0; H2],
        }
    }

    fn forward(&self, x: &[f32], s: &mut Scratch) -> f32 {
        sigmoid(self.forward_logit(x, s))
    }

    /// The output's pre-activation (the logit of [`TrainNet::forward`]).
    fn forward_logit(&self, x: &[f32], s: &mut Scratch) -> f32 {
        let [w1, b1, w2, b2, w3, b3] = self.offsets();
        let i = self.inputs;
        layer(&self.p[w1..w1 + H1 * i], &self.p[b1..b1 + H1], x, &mut s.a1);
        layer(
            &self.p[w2..w2 + H2 * H1],
            &self.p[b2..b2 + H2],
            &s.a1,
            &mut s.a2,
        );
        dot(&self.p[w3..w3 + H2], &s.a2) + self.p[b3]
    }

    /// Adds the gradient of the loss for one sample (with `dz3` the derivative at the output's
    /// pre-activation) into `g`.
    fn backward(&self, x: &[f32], s: &mut Scratch, dz3: f32, g: &mut [f32]) {
        let [w1, b1, w2, b2, w3, b3] = self.offsets();
        let i = self.inputs;
        g[b3] += dz3;
        axpy(&mut g[w3..w3 + H2], dz3, &s.a2);
        for j in 0..H2 {
            s.d2[j] = dz3 * self.p[w3 + j] * s.a2[j] * (1.0 - s.a2[j]);
        }
        s.d1.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..H2 {
            let d = s.d2[j];
            g[b2 + j] += d;
            axpy(&mut g[w2 + j * H1..w2 + (j + 1) * H1], d, &s.a1);
            axpy(&mut s.d1, d, &self.p[w2 + j * H1..w2 + (j + 1) * H1]);
        }
        for j in 0..H1 {
            let d = s.d1[j] * s.a1[j] * (1.0 - s.a1[j]);
            g[b1 + j] += d;
            axpy(&mut g[w1 + j * i..w1 + (j + 1) * i], d, x);
        }
    }

    /// Copies the parameters into a core network of matching shape.
    pub fn to_core<const I: usize>(&self, m: &mut Mlp<I, H1, H2>) -> Result<()> {
        if self.inputs != I {
            bail!("network has {} inputs, the model type {I}", self.inputs);
        }
        let [w1, b1, w2, b2, w3, b3] = self.offsets();
        // core layers are input-major: weight[i][j]
        for j in 0..H1 {
            for i in 0..I {
                m.l1.weight[i][j] = self.p[w1 + j * I + i];
            }
            m.l1.bias[j] = self.p[b1 + j];
        }
        for j in 0..H2 {
            for i in 0..H1 {
                m.l2.weight[i][j] = self.p[w2 + j * H1 + i];
            }
            m.l2.bias[j] = self.p[b2 + j];
            m.out.weight[j][0] = self.p[w3 + j];
        }
        m.out.bias[0] = self.p[b3];
        Ok(())
    }
}

/// The loss history of one network.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Curve {
    /// The network's name.
    pub name: String,
    /// Training loss per epoch.
    pub train: Vec<f32>,
    /// Validation loss per epoch (empty for the thesis optimiser).
    pub validation: Vec<f32>,
    /// Epoch whose weights were kept.
    pub kept_epoch: usize,
}

/// Indices of the samples a network trains on: every positive, every hard negative (a stroke
/// sample of another gesture) or a random `hard` of them when `hard > 0`, and random other
/// negatives up to `negatives` in all.
fn pick(s: &Samples, role: Role, negatives: usize, hard: usize, rng: &mut Pcg32) -> Vec<usize> {
    let (mut pos, rest): (Vec<usize>, Vec<usize>) =
        (0..s.len()).partition(|&i| s.target_value(i, role) > 0.0);
    let (mut hard_neg, mut neg): (Vec<usize>, Vec<usize>) =
        rest.into_iter().partition(|&i| s.stroke[i].is_some());
    if hard > 0 {
        partial_shuffle(&mut hard_neg, hard, rng);
    }
    let negatives = negatives.saturating_sub(hard_neg.len());
    pos.extend(hard_neg);
    partial_shuffle(&mut neg, negatives, rng);
    pos.extend(neg);
    pos.sort_unstable();
    pos
}

/// Keeps a uniformly random `k` of `v` (partial Fisher–Yates); all of it when `k ≥ len`.
fn partial_shuffle(v: &mut Vec<usize>, k: usize, rng: &mut Pcg32) {
    let k = k.min(v.len());
    for a in 0..k {
        let b = a + (rng.next_u64() % (v.len() - a) as u64) as usize;
        v.swap(a, b);
    }
    v.truncate(k);
}

fn shuffle(v: &mut [usize], rng: &mut Pcg32) {
    for a in (1..v.len()).rev() {
        let b = (rng.next_u64() % (a as u64 + 1)) as usize;
        v.swap(a, b);
    }
}

/// Mean loss over `idx` (cross-entropy weighted by `w_pos` for Adam, squared error for the
/// thesis optimiser).
fn mean_loss(net: &TrainNet, s: &Samples, idx: &[usize], role: Role, ce: bool, w_pos: f32) -> f32 {
    let mut sc = TrainNet::scratch();
    let (mut tot, mut wsum) = (0f64, 0f64);
    for &i in idx {
        let y = net.forward(s.row(i), &mut sc);
        let t = s.target(i, role);
        let tv = s.target_value(i, role);
        if ce && !t && tv > 0.0 {
            let (w, l) = soft_loss(y, tv, w_pos);
            tot += (w * l) as f64;
            wsum += w as f64;
        } else if ce {
            let w = if t { w_pos } else { 1.0 };
            let p = if t { y } else { 1.0 - y };
            tot += (w * -(p.max(1e-7)).ln()) as f64;
            wsum += w as f64;
        } else {
            let d = y - if t { 1.0 } else { 0.0 };
            tot += (d * d) as f64;
            wsum += 1.0;
        }
    }
    (tot / wsum.max(1.0)) as f32
}

/// Weight and cross-entropy of a shaped target `t` in (0, 1): the weight is between the
/// negative class weight 1 and `w_pos` in proportion to `t`.
fn soft_loss(y: f32, t: f32, w_pos: f32) -> (f32, f32) {
    let w = t * w_pos + (1.0 - t);
    let l = -(t * y.max(1e-7).ln() + (1.0 - t) * (1.0 - y).max(1e-7).ln());
    (w, l)
}

/// Trains one network for `role` on `train`, validating on `val`.
pub fn train_one(
    train: &Samples,
    val: &Samples,
    role: Role,
    cfg: &TrainConfig,
    index: u64,
    name: &str,
    fixed_epochs: Option<usize>,
) -> (TrainNet, Curve) {
    let mut rng = Pcg32::seed_from_u64(cfg.seed.wrapping_mul(1_000_003).wrapping_add(index));
    let mut net = TrainNet::new(train.dim, &mut rng);
    let mut idx = pick(train, role, cfg.negatives, cfg.hard_negatives, &mut rng);
    if cfg.oversample_positives {
        let pos: Vec<usize> = idx
            .iter()
            .copied()
            .filter(|&i| train.target(i, role))
            .collect();
        let neg = idx.len() - pos.len();
        if !pos.is_empty() {
            let extra = neg.saturating_sub(pos.len());
            idx.extend(pos.iter().cycle().take(extra));
        }
    }
    let vidx = pick(
        val,
        role,
        cfg.negatives / 3,
        cfg.hard_negatives / 3,
        &mut rng,
    );
    let npos = idx
        .iter()
        .filter(|&&i| train.target(i, role))
        .count()
        .max(1);
    // class balancing, softened: the square root of the negative/positive ratio
    let w_pos = ((idx.len() - npos.min(idx.len())) as f32 / npos as f32)
        .sqrt()
        .clamp(1.0, 10.0);
    let hard_w = cfg.hard_negative_weight;
    let ls = cfg.label_smoothing;
    let mut curve = Curve {
        name: name.to_string(),
        ..Curve::default()
    };
    let mut sc = TrainNet::scratch();
    let mut g = vec![0f32; net.p.len()];
    match cfg.optimizer {
        Optimizer::Thesis {
            lr,
            momentum,
            target_mse,
            max_epochs,
        } => {
            let mut v = vec![0f32; net.p.len()];
            for epoch in 0..max_epochs {
                shuffle(&mut idx, &mut rng);
                let mut sse = 0f64;
                for &i in &idx {
                    g.iter_mut().for_each(|x| *x = 0.0);
                    let x = train.row(i);
                    let y = net.forward(x, &mut sc);
                    let t = if train.target(i, role) { 1.0 } else { 0.0 };
                    sse += ((y - t) * (y - t)) as f64;
                    net.backward(x, &mut sc, (y - t) * y * (1.0 - y), &mut g);
                    for ((p, vi), gi) in net.p.iter_mut().zip(v.iter_mut()).zip(&g) {
                        *vi = momentum * *vi - lr * gi;
                        *p += *vi;
                    }
                }
                let mse = (sse / idx.len().max(1) as f64) as f32;
                curve.train.push(mse);
                curve.kept_epoch = epoch;
                if mse < target_mse {
                    break;
                }
            }
        }
        Optimizer::Adam {
            lr,
            batch,
            max_epochs,
            patience,
            weight_decay,
        } => {
            let mut m = vec![0f32; net.p.len()];
            let mut v2 = vec![0f32; net.p.len()];
            let mut step = 0i32;
            let mut best = (f32::INFINITY, net.p.clone(), 0usize);
            let avg_decay = if (0.0..1.0).contains(&cfg.weight_averaging) {
                cfg.weight_averaging
            } else {
                0.0
            };
            let mut avg = net.clone();
            let max_epochs = fixed_epochs.unwrap_or(max_epochs);
            for epoch in 0..max_epochs {
                shuffle(&mut idx, &mut rng);
                let mut tot = 0f64;
                let mut wsum = 0f64;
                let mut noisy = vec![0f32; train.dim];
                let amp = cfg.input_noise * 3f32.sqrt();
                for chunk in idx.chunks(batch.max(1)) {
                    g.iter_mut().for_each(|x| *x = 0.0);
                    let mut bw = 0f32;
                    for &i in chunk {
                        let x = if amp > 0.0 {
                            for (n, v) in noisy.iter_mut().zip(train.row(i)) {
                                let u = (rng.next_u32() >> 8) as f32 / 8_388_608.0 - 1.0;
                                *n = v + amp * u;
                            }
                            &noisy[..]
                        } else {
                            train.row(i)
                        };
                        let y = net.forward(x, &mut sc);
                        let t = train.target(i, role);
                        let soft = train.target_value(i, role);
                        let (w, tv) = if !t && soft > 0.0 {
                            let (w, l) = soft_loss(y, soft, w_pos);
                            tot += (w * l) as f64;
                            (w, soft)
                        } else {
                            let hard = !t
                                && matches!(role, Role::Gesture { .. })
                                && train.stroke[i].is_some();
                            let w = if t {
                                w_pos
                            } else if hard {
                                hard_w
                            } else {
                                1.0
                            };
                            let tv = if t { 1.0 - ls } else { ls };
                            tot += (w * soft_loss(y, tv, w_pos).1) as f64;
                            (w, tv)
                        };
                        wsum += w as f64;
                        bw += w;
                        net.backward(x, &mut sc, w * (y - tv), &mut g);
                    }
                    step += 1;
                    adam_step(&mut net.p, &g, &mut m, &mut v2, step, lr, weight_decay, bw);
                    if avg_decay > 0.0 {
                        // bias-corrected like Adam's moments: early steps follow the weights
                        let d = avg_decay.min(step as f32 / (step as f32 + 10.0));
                        for (a, p) in avg.p.iter_mut().zip(&net.p) {
                            *a = d * *a + (1.0 - d) * p;
                        }
                    }
                }
                let kept = if avg_decay > 0.0 { &avg } else { &net };
                curve.train.push((tot / wsum.max(1.0)) as f32);
                let vl = if vidx.is_empty() {
                    curve.train[epoch]
                } else {
                    mean_loss(kept, val, &vidx, role, true, w_pos)
                };
                curve.validation.push(vl);
                // with a fixed epoch count the last epoch is kept
                if fixed_epochs.is_some() || vl < best.0 {
                    best = (vl, kept.p.clone(), epoch);
                } else if epoch >= best.2 + patience {
                    break;
                }
            }
            net.p = best.1;
            curve.kept_epoch = best.2;
        }
    }
    (net, curve)
}

/// One Adam step on `p` with the summed gradient `g` of a batch of weight `bw`.
#[allow(clippy::too_many_arguments)]
fn adam_step(
    p: &mut [f32],
    g: &[f32],
    m: &mut [f32],
    v: &mut [f32],
    step: i32,
    lr: f32,
    weight_decay: f32,
    bw: f32,
) {
    let (b1, b2, eps) = (0.9f32, 0.999f32, 1e-8f32);
    let (c1, c2) = (1.0 - b1.powi(step), 1.0 - b2.powi(step));
    let inv = 1.0 / bw.max(1e-6);
    for k in 0..p.len() {
        let gk = g[k] * inv + weight_decay * p[k];
        m[k] = b1 * m[k] + (1.0 - b1) * gk;
        v[k] = b2 * v[k] + (1.0 - b2) * gk * gk;
        p[k] -= lr * (m[k] / c1) / ((v[k] / c2).sqrt() + eps);
    }
}

/// The class of a window for joint training: its stroke's gesture, or [`GESTURES`] (none).
fn class_of(s: &Samples, i: usize) -> usize {
    s.stroke[i].map_or(GESTURES, |g| usize::from(g).min(GESTURES))
}

/// Every stroke window plus a random `negatives` of the rest, sorted.
fn pick_joint(s: &Samples, negatives: usize, rng: &mut Pcg32) -> Vec<usize> {
    let (mut pos, mut neg): (Vec<usize>, Vec<usize>) =
        (0..s.len()).partition(|&i| s.stroke[i].is_some());
    partial_shuffle(&mut neg, negatives, rng);
    pos.extend(neg);
    pos.sort_unstable();
    pos
}

/// Softmax cross-entropy of one window over the 12 logits and a fixed 0 ("none"): the loss and,
/// in `dz`, its derivative with respect to each logit.
fn joint_loss(z: &[f32; GESTURES], class: usize, dz: &mut [f32; GESTURES]) -> f32 {
    let top = z.iter().fold(0f32, |a, &b| a.max(b));
    let mut e = [0f32; GESTURES];
    let none = (-top).exp();
    let mut sum = none;
    for (ei, &zi) in e.iter_mut().zip(z) {
        *ei = (zi - top).exp();
        sum += *ei;
    }
    for (k, (d, ei)) in dz.iter_mut().zip(&e).enumerate() {
        *d = ei / sum - if k == class { 1.0 } else { 0.0 };
    }
    let pc = e.get(class).copied().unwrap_or(none) / sum;
    -pc.max(1e-12).ln()
}

/// Mean class-weighted joint loss of `nets` over the windows `ids` of `s`.
fn joint_mean_loss(
    nets: &[TrainNet],
    s: &Samples,
    ids: &[usize],
    weight: &[f32; GESTURES + 1],
    sc: &mut [Scratch],
) -> f32 {
    let (mut tot, mut wsum) = (0f64, 0f64);
    let mut z = [0f32; GESTURES];
    let mut dz = [0f32; GESTURES];
    for &i in ids {
        for ((zg, n), s2) in z.iter_mut().zip(nets).zip(sc.iter_mut()) {
            *zg = n.forward_logit(s.row(i), s2);
        }
        let c = class_of(s, i);
        tot += f64::from(weight[c] * joint_loss(&z, c, &mut dz));
        wsum += f64::from(weight[c]);
    }
    (tot / wsum.max(1.0)) as f32
}

/// Trains the 12 gesture networks of ensemble member `member` together (see
/// [`TrainConfig::joint_gestures`]); `fixed_epochs` as in [`train_one`]. Returns the networks in
/// gesture order, each with the joint loss curve under its name from `names`.
pub fn train_joint(
    train: &Samples,
    val: &Samples,
    cfg: &TrainConfig,
    member: usize,
    names: &[String],
    fixed_epochs: Option<usize>,
) -> Vec<(TrainNet, Curve)> {
    let seed = cfg
        .seed
        .wrapping_mul(1_000_003)
        .wrapping_add(member_index(GESTURES + 2, member))
        ^ 0x4a4f_494e_5400;
    let mut rng = Pcg32::seed_from_u64(seed);
    let mut nets: Vec<TrainNet> = (0..GESTURES)
        .map(|_| TrainNet::new(train.dim, &mut rng))
        .collect();
    let mut idx = pick_joint(train, cfg.negatives, &mut rng);
    let vidx = pick_joint(val, cfg.negatives / 3, &mut rng);
    // class balancing, softened as in train_one: the square root of none/class, 1 to 10
    let mut count = [0usize; GESTURES + 1];
    for &i in &idx {
        count[class_of(train, i)] += 1;
    }
    let weight: [f32; GESTURES + 1] = core::array::from_fn(|c| {
        if c == GESTURES {
            1.0
        } else {
            (count[GESTURES] as f32 / count[c].max(1) as f32)
                .sqrt()
                .clamp(1.0, 10.0)
        }
    });
    // validate() refuses the thesis optimiser here; with it nothing would be trained
    let (lr, batch, max_epochs, patience, weight_decay) = match cfg.optimizer {
        Optimizer::Adam {
            lr,
            batch,
            max_epochs,
            patience,
            weight_decay,
        } => (lr, batch, max_epochs, patience, weight_decay),
        Optimizer::Thesis { .. } => (0.0, 1, 0, 0, 0.0),
    };
    let len = nets.first().map_or(0, |n| n.p.len());
    let mut grads = vec![vec![0f32; len]; GESTURES];
    let mut ms = vec![vec![0f32; len]; GESTURES];
    let mut vs = vec![vec![0f32; len]; GESTURES];
    let mut sc: Vec<Scratch> = (0..GESTURES).map(|_| TrainNet::scratch()).collect();
    let mut curve = Curve::default();
    let mut best = (f32::INFINITY, nets.clone(), 0usize);
    let mut step = 0i32;
    let max_epochs = fixed_epochs.unwrap_or(max_epochs);
    let mut z = [0f32; GESTURES];
    let mut dz = [0f32; GESTURES];
    for epoch in 0..max_epochs {
        shuffle(&mut idx, &mut rng);
        let (mut tot, mut wsum) = (0f64, 0f64);
        for chunk in idx.chunks(batch.max(1)) {
            grads
                .iter_mut()
                .for_each(|g| g.iter_mut().for_each(|x| *x = 0.0));
            let mut bw = 0f32;
            for &i in chunk {
                let x = train.row(i);
                for ((zg, n), s2) in z.iter_mut().zip(&nets).zip(sc.iter_mut()) {
                    *zg = n.forward_logit(x, s2);
                }
                let c = class_of(train, i);
                let w = weight[c];
                tot += f64::from(w * joint_loss(&z, c, &mut dz));
                wsum += f64::from(w);
                bw += w;
                for (((n, s2), g), &d) in nets.iter().zip(sc.iter_mut()).zip(&mut grads).zip(&dz) {
                    n.backward(x, s2, w * d, g);
                }
            }
            step += 1;
            for (((n, g), m), v) in nets.iter_mut().zip(&grads).zip(&mut ms).zip(&mut vs) {
                adam_step(&mut n.p, g, m, v, step, lr, weight_decay, bw);
            }
        }
        curve.train.push((tot / wsum.max(1.0)) as f32);
        let vl = if vidx.is_empty() {
            curve.train[epoch]
        } else {
            joint_mean_loss(&nets, val, &vidx, &weight, &mut sc)
        };
        curve.validation.push(vl);
        // with a fixed epoch count the last epoch is kept
        if fixed_epochs.is_some() || vl < best.0 {
            best = (vl, nets.clone(), epoch);
        } else if epoch >= best.2 + patience {
            break;
        }
    }
    curve.kept_epoch = best.2;
    best.1
        .into_iter()
        .enumerate()
        .map(|(g, n)| {
            let name = names
                .get(g)
                .cloned()
                .unwrap_or_else(|| format!("G{}", g + 1));
            (
                n,
                Curve {
                    name,
                    ..curve.clone()
                },
            )
        })
        .collect()
}

/// The networks of a configuration: one per gesture (whole body) plus, when enabled, the
/// preparation and retraction networks.
pub fn roles(cfg: &TrainConfig) -> Vec<Role> {
    let mut r: Vec<Role> = (0..GESTURES as u8)
        .map(|g| Role::Gesture {
            gesture: g,
            hand: gesticam_core::gestures::Hand::Body,
        })
        .collect();
    if cfg.phase_networks {
        r.push(Role::Preparation);
        r.push(Role::Retraction);
    }
    r
}

/// A short name of a network role.
pub fn role_name(r: &Role) -> String {
    match r {
        Role::Gesture { gesture, hand } => format!("g{:02}_{hand:?}", gesture + 1).to_lowercase(),
        Role::Preparation => "preparation".into(),
        Role::Retraction => "retraction".into(),
    }
}

/// Network index of ensemble member `member` of the `k`-th role (seeds its random choices).
pub fn member_index(k: usize, member: usize) -> u64 {
    (k + 64 * member) as u64
}

/// Trains every network of every ensemble member, role-major: entry `r·E + m` is member `m`
/// of role `r` (`E` = [`TrainConfig::ensemble`], at least 1); `progress` shows a bar when
/// true; `epochs` (in the same order) fixes each network's epoch count (refitting) instead of
/// early stopping.
pub fn train_all(
    train: &Samples,
    val: &Samples,
    cfg: &TrainConfig,
    progress: bool,
    epochs: Option<&[usize]>,
) -> Vec<(Role, TrainNet, Curve)> {
    let rs = roles(cfg);
    let members = cfg.ensemble.max(1);
    let bar = if progress {
        ProgressBar::new((rs.len() * members) as u64)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(st) =
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} networks {msg} ({elapsed})")
    {
        bar.set_style(st.progress_chars("=> "));
    }
    bar.set_prefix(format!("training {}", cfg.name));
    let name_of = |r: &Role, m: usize| {
        if members > 1 {
            format!("{}.m{m}", role_name(r))
        } else {
            role_name(r)
        }
    };
    // joint training: the gesture networks of each member at once (the first GESTURES roles
    // are the gestures, see `roles`); entry m yields member m's networks in gesture order
    let mut joint: Vec<std::vec::IntoIter<(TrainNet, Curve)>> = Vec::new();
    if cfg.joint_gestures {
        for m in 0..members {
            let names: Vec<String> = rs.iter().take(GESTURES).map(|r| name_of(r, m)).collect();
            bar.set_message(format!("gestures jointly, member {m}"));
            // a member's gesture networks share their kept epoch: take gesture 0's
            let fixed = epochs.and_then(|e| e.get(m).copied());
            joint.push(train_joint(train, val, cfg, m, &names, fixed).into_iter());
            bar.inc(GESTURES as u64);
        }
    }
    let mut out = Vec::new();
    for (k, r) in rs.iter().enumerate() {
        for m in 0..members {
            let from_joint = match r {
                Role::Gesture { .. } => joint.get_mut(m).and_then(|j| j.next()),
                _ => None,
            };
            if let Some((net, curve)) = from_joint {
                out.push((*r, net, curve));
                continue;
            }
            let name = name_of(r, m);
            bar.set_message(name.clone());
            let fixed = epochs.and_then(|e| e.get(k * members + m).copied());
            let (net, curve) = train_one(train, val, *r, cfg, member_index(k, m), &name, fixed);
            out.push((*r, net, curve));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    out
}

/// Default hand rules: every MSRC-12 network watches the whole body.
pub fn default_rules() -> [HandRule; GESTURES] {
    [HandRule::Either; GESTURES]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::TagFrame;

    fn toy_seq() -> Sequence {
        // hands at rest, then a movement of frames 20..40 with a tag at 30
        let frames = (0..60)
            .map(|t| {
                let mut f = [0f32; FULL];
                let moving = (20..40).contains(&t);
                let x = if moving {
                    (t - 20) as f32 * 0.05
                } else if t >= 40 {
                    1.0 - (t.min(50) - 40) as f32 * 0.1
                } else {
                    0.0
                };
                f[9] = x;
                f[25] = if moving {
                    0.05
                } else if (40..50).contains(&t) {
                    -0.1
                } else {
                    0.0
                };
                Some(f)
            })
            .collect();
        Sequence {
            name: "toy".into(),
            subject: 1,
            frames,
            tags: vec![TagFrame {
                frame: 30,
                gesture: 2,
            }],
            unit: PositionUnit::ArmLength,
            body_scale: Vec::new(),
        }
    }

    #[test]
    fn phases_surround_the_stroke() {
        let cfg = TrainConfig::better();
        let l = label(&toy_seq(), &cfg);
        assert_eq!(l.stroke[30], Some(2));
        assert_eq!(l.stroke[24], Some(2));
        assert_eq!(l.stroke[23], None);
        assert!(l.preparation[22] && l.preparation[20]);
        assert!(!l.preparation[10], "rest is not preparation");
        assert!(l.retraction[34] && l.retraction[45]);
        assert!(!l.retraction[55]);
    }

    #[test]
    fn stroke_shift_moves_one_gestures_labels_later() {
        // the toy's one tag is G3 (index 2) at frame 30: its stroke labels 24..=33 move to
        // 29..=38 with a shift of 5; a shift of another gesture changes nothing
        let seq = toy_seq();
        let mut shift = vec![0; GESTURES];
        shift[2] = 5;
        let cfg = TrainConfig {
            stroke_shift: shift,
            ..TrainConfig::better()
        };
        let l = label(&seq, &cfg);
        let own: Vec<usize> = (0..60).filter(|&t| l.own[t] == Some(2)).collect();
        assert_eq!(own, (29..=38).collect::<Vec<_>>());
        // only the gesture's own targets move: the stroke (other networks' hard negatives)
        // and the phases stay at the action point
        let plain = label(&seq, &TrainConfig::better());
        assert_eq!(
            (&l.stroke, &l.preparation, &l.retraction),
            (&plain.stroke, &plain.preparation, &plain.retraction)
        );
        assert_eq!(plain.own, plain.stroke);
        let mut other = vec![0; GESTURES];
        other[10] = 5;
        let l = label(
            &seq,
            &TrainConfig {
                stroke_shift: other,
                ..TrainConfig::better()
            },
        );
        assert_eq!(l.own, plain.own);
        // refused: a shift beyond the protocol's reach, and a list of the wrong length
        let e = TrainConfig::from_toml("stroke_shift = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 13, 0]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("G11") && e.contains("13"), "{e}");
        let e = TrainConfig::from_toml("stroke_shift = [5]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("stroke_shift holds 1"), "{e}");
    }

    #[test]
    fn training_windows_at_more_phases_than_the_run_time_gate_allows() {
        // windows of 5 poses 9 frames apart span 37 frames: in 60 frames one gate copy ends
        // windows at 36, 45, 54; nine copies (above the core's run-time limit of 8) at every
        // frame from 36 on
        let seq = toy_seq();
        let norm = fit_norm::<FULL>(std::slice::from_ref(&seq));
        let one = TrainConfig::better();
        let all = TrainConfig {
            train_interleave: 9,
            ..TrainConfig::better()
        };
        let count = |cfg: &TrainConfig| {
            windows::<FULL, I_FULL>(std::slice::from_ref(&seq), &norm, training_gate(cfg), cfg)
                .unwrap()
                .len()
        };
        assert_eq!((count(&one), count(&all)), (3, 24));
    }

    #[test]
    fn training_copies_cut_different_windows_after_leading_gaps() {
        // every MSRC-12 recording begins with about 20 gap frames: the 3 training copies of a
        // 9-frame gate must still cut windows 3 frames apart, not the same window 3 times
        let mut seq = toy_seq();
        seq.frames.splice(0..0, std::iter::repeat_n(None, 20));
        let norm = fit_norm::<FULL>(std::slice::from_ref(&seq));
        let cfg = TrainConfig {
            train_interleave: 3,
            ..TrainConfig::better()
        };
        let s =
            windows::<FULL, I_FULL>(std::slice::from_ref(&seq), &norm, training_gate(&cfg), &cfg)
                .unwrap();
        let rows: Vec<&[f32]> = (0..s.len()).map(|i| s.row(i)).collect();
        for (i, a) in rows.iter().enumerate() {
            for b in &rows[i + 1..] {
                assert_ne!(a, b, "two copies cut the same window");
            }
        }
        // 60 poses from frame 20: copy k's first full window ends 36 + 3k poses in
        assert_eq!(s.len(), 8);
    }

    /// A network that records every window it scores.
    struct Recorder(std::cell::RefCell<Vec<Vec<f32>>>);
    impl gesticam_core::mlp::Network<I_FULL> for Recorder {
        fn score(&self, x: &[f32; I_FULL]) -> f32 {
            self.0.borrow_mut().push(x.to_vec());
            0.0
        }
    }

    #[test]
    fn training_windows_are_the_windows_the_recogniser_scores() {
        // the training windows are the recogniser's (both run the core's GatedWindows, the
        // host with its own standardisation and projection): over a sequence with 20 leading
        // gap frames, a 12-frame gap and a 1-frame gap, both produce the same windows in the
        // same order, for staggered and one-copy gates
        use gesticam_core::gestures::{DeciderConfig, Recognizer};
        let mut seq = toy_seq();
        seq.frames.splice(0..0, std::iter::repeat_n(None, 20));
        seq.frames.extend(toy_seq().frames);
        for t in 70..82 {
            seq.frames[t] = None;
        }
        seq.frames[100] = None;
        let norm = fit_norm::<FULL>(std::slice::from_ref(&seq));
        for gate in [staggered(9, 3), dense(6), fixed_rate(9)] {
            let cfg = TrainConfig {
                gate,
                train_interleave: 0,
                ..TrainConfig::better()
            };
            let s = windows::<FULL, I_FULL>(
                std::slice::from_ref(&seq),
                &norm,
                training_gate(&cfg),
                &cfg,
            )
            .unwrap();
            let nets = [Recorder(std::cell::RefCell::new(Vec::new()))];
            let roles = [Role::Preparation];
            let decider = DeciderConfig {
                threshold: [1.0; GESTURES],
                refractory_frames: 0,
                use_phase: false,
                rule: default_rules(),
                delay_frames: 0,
                gesture_refractory_frames: [0; GESTURES],
                gesture_early_frames: [0; GESTURES],
                smoothing: 0.0,
                peak_frames: 0,
            };
            let mut r = Recognizer::<FULL, WINDOW, I_FULL, GESTURES, 1, Recorder>::new(
                norm, gate, &nets, &roles, decider,
            )
            .unwrap();
            for f in &seq.frames {
                r.push(f.as_ref());
            }
            let scored = nets[0].0.borrow();
            let host: Vec<Vec<f32>> = (0..s.len()).map(|i| s.row(i).to_vec()).collect();
            assert!(!host.is_empty());
            assert_eq!(host, *scored, "gate {gate:?}");
        }
    }

    #[test]
    fn pick_caps_hard_negatives_and_fills_with_rest() {
        // 10 positives (gesture 0), 100 hard negatives (gesture 1), 1000 rest samples
        let mut s = Samples {
            dim: 1,
            ..Samples::default()
        };
        for k in 0..1110 {
            s.x.push(0.0);
            s.stroke.push(match k {
                0..10 => Some(0),
                10..110 => Some(1),
                _ => None,
            });
            s.preparation.push(false);
            s.retraction.push(false);
        }
        let role = Role::Gesture {
            gesture: 0,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let count = |idx: &[usize]| {
            let hard = idx.iter().filter(|&&i| s.stroke[i] == Some(1)).count();
            let rest = idx.iter().filter(|&&i| s.stroke[i].is_none()).count();
            (hard, rest)
        };
        let mut rng = Pcg32::seed_from_u64(1);
        // no cap: every hard negative, rest up to 150 negatives in all
        let all = pick(&s, role, 150, 0, &mut rng);
        assert_eq!(count(&all), (100, 50));
        // a cap of 20: 20 hard, 130 rest; every positive either way, no index twice
        let capped = pick(&s, role, 150, 20, &mut rng);
        assert_eq!(count(&capped), (20, 130));
        assert!((0..10).all(|i| capped.contains(&i)));
        assert!(capped.windows(2).all(|w| w[0] < w[1]));
        // a cap above the supply and a budget above the samples take everything
        assert_eq!(pick(&s, role, 5000, 500, &mut rng).len(), 1110);
        // a shifted gesture (own labels): its network's positives are the own ones, and its
        // stroke samples outside them are its hard negatives; another network still sees
        // every stroke sample of gesture 0 as a hard negative
        s.own = (0..1110)
            .map(|k| match k {
                5..15 => Some(0),
                15..110 => Some(1),
                _ => None,
            })
            .collect();
        s.stroke[10..15].fill(None);
        let idx = pick(&s, role, 0, 0, &mut rng);
        let pos: Vec<usize> = (0..1110).filter(|&i| s.target(i, role)).collect();
        assert_eq!(pos, (5..15).collect::<Vec<_>>());
        assert!(
            (0..5).all(|i| idx.contains(&i)),
            "not-yet windows are hard negatives"
        );
        let other = Role::Gesture {
            gesture: 1,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let idx = pick(&s, other, 0, 0, &mut rng);
        assert!((0..10).all(|i| idx.contains(&i) && !s.target(i, other)));
    }

    #[test]
    fn time_warp_resamples_frames_tags_and_velocities() {
        let mut seq = toy_seq();
        seq.frames[10] = None;
        let fast = time_warp(&seq, 2.0);
        assert_eq!(fast.frames.len(), 30);
        assert_eq!(fast.tags[0].frame, 15);
        assert!(fast.frames[5].is_none(), "source frame 10 is a gap");
        // hands move 0.05 per source frame in 20..40: 0.1 per frame at twice the speed
        let f = fast.frames[12].unwrap();
        assert!((f[25] - 0.1).abs() < 1e-5, "velocity {}", f[25]);
        // the velocity asymmetry follows the recomputed velocities (the right hand is still)
        assert!((f[41] - 0.1).abs() < 1e-5, "velocity asymmetry {}", f[41]);
        assert!(
            fast.frames[6].unwrap()[25] == 0.0,
            "velocity after a gap is 0"
        );
        let slow = time_warp(&seq, 0.5);
        assert_eq!(slow.frames.len(), 119);
        assert_eq!(slow.tags[0].frame, 60);
        let mid = slow.frames[51].unwrap();
        assert!((mid[9] - 0.275).abs() < 1e-5, "interpolated {}", mid[9]);
        // angles across the ±π cut are not averaged through 0
        let mut wrap = toy_seq();
        wrap.frames[0].as_mut().unwrap()[0] = 3.1;
        wrap.frames[1].as_mut().unwrap()[0] = -3.1;
        let w = time_warp(&wrap, 0.5);
        assert!(w.frames[1].unwrap()[0].abs() > 3.0);
        // bad speeds leave the sequence alone; augment adds one copy per speed
        assert_eq!(time_warp(&seq, f32::NAN).frames.len(), 60);
        assert_eq!(time_warp(&seq, -1.0).frames.len(), 60);
        let cfg = TrainConfig {
            time_warp: vec![0.8, 1.25],
            ..TrainConfig::better()
        };
        assert_eq!(augment(&[seq], &cfg).len(), 3);
    }

    #[test]
    fn mirror_augmentation_adds_mirrored_copies_of_the_chosen_gestures() {
        let mut seq = toy_seq(); // one tag of G3 (index 2)
        seq.frames[5] = None;
        seq.frames[30].as_mut().unwrap()[9..15].copy_from_slice(&[0.5, 0.2, 0.1, 0.3, -0.4, 0.6]);
        let mut other = toy_seq();
        other.tags[0].gesture = 7; // G8
        let cfg = |g: Vec<u8>| TrainConfig {
            mirror_gestures: g,
            ..TrainConfig::better()
        };
        let out = augment(&[seq.clone(), other.clone()], &cfg(vec![3, 11]));
        assert_eq!(out.len(), 3, "only the G3 sequence is mirrored");
        let m = &out[2];
        assert_eq!((m.tags.clone(), m.subject), (seq.tags.clone(), seq.subject));
        assert!(m.frames[5].is_none(), "a gap stays a gap");
        // the hands swap and their left components change sign
        assert_eq!(
            &m.frames[30].unwrap()[9..15],
            &[0.3, 0.4, 0.6, 0.5, -0.2, 0.1]
        );
        assert_eq!(augment(&[seq.clone(), other], &cfg(vec![])).len(), 2);
        let mut untagged = seq;
        untagged.tags.clear();
        assert_eq!(augment(&[untagged], &cfg(vec![3])).len(), 1);
        // the field parses; a gesture number outside 1..=12 is refused with a clear error
        // a misspelt field is refused by name, at the top level and in [gate] / [optimizer]
        for (bad, name) in [
            ("validaton_subjects = 4", "validaton_subjects"),
            ("[gate]\nidle = 4", "idle"),
            (
                "[optimizer]\nkind = \"adam\"\nlearning_rate = 0.1",
                "learning_rate",
            ),
        ] {
            let e = TrainConfig::from_toml(bad).unwrap_err().to_string();
            assert!(
                e.contains("unknown field") && e.contains(name),
                "{bad}: {e}"
            );
        }
        // every field of a full configuration is known, and an overlay changes only what it names
        let t = toml::to_string(&TrainConfig::thesis()).unwrap();
        assert_eq!(TrainConfig::from_toml(&t).unwrap(), TrainConfig::thesis());
        let o = TrainConfig::thesis()
            .overlaid("per_gesture_thresholds = false\n[gate]\nidle_frames = 4")
            .unwrap();
        assert!(!o.per_gesture_thresholds && o.gate.idle_frames == 4);
        assert_eq!(o.gate.lower, TrainConfig::thesis().gate.lower);
        assert_eq!(o.optimizer, TrainConfig::thesis().optimizer);
        assert!(
            TrainConfig::thesis()
                .overlaid("threshold_gird = [0.5]")
                .is_err()
        );
        let c = TrainConfig::from_toml("mirror_gestures = [1, 5, 11]").unwrap();
        assert_eq!(c.mirror_gestures, vec![1, 5, 11]);
        assert!(TrainConfig::better().mirror_gestures.is_empty());
        for bad in ["mirror_gestures = [0]", "mirror_gestures = [13]"] {
            let e = TrainConfig::from_toml(bad).unwrap_err().to_string();
            assert!(e.contains("mirror_gestures"), "{bad}: {e}");
        }
    }

    #[test]
    fn soft_targets_fall_off_outside_the_stroke() {
        let seq = toy_seq(); // G3 tag at 30: stroke labels 24..=33
        let cfg = TrainConfig {
            soft_margin: 3,
            ..TrainConfig::better()
        };
        let l = label(&seq, &cfg);
        let soft: Vec<(usize, f32)> = (0..60)
            .filter_map(|t| l.soft[t].map(|(g, v)| (assert_eq!(g, 2), (t, v)).1))
            .collect();
        assert_eq!(
            soft,
            [
                (21, 0.25),
                (22, 0.5),
                (23, 0.75),
                (34, 0.75),
                (35, 0.5),
                (36, 0.25)
            ]
        );
        assert!(l.stroke[24] == Some(2) && l.soft[24].is_none());
        assert!(
            label(&seq, &TrainConfig::better())
                .soft
                .iter()
                .all(Option::is_none)
        );
        // samples: the shaped value for the tag's gesture only; a positive stays 1
        let mut s = Samples {
            dim: 1,
            ..Samples::default()
        };
        for t in [22, 30, 50] {
            s.x.push(0.0);
            s.stroke.push(l.stroke[t]);
            s.preparation.push(false);
            s.retraction.push(false);
            s.soft.push(l.soft[t]);
        }
        let g = |gesture| Role::Gesture {
            gesture,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let v = |r| (0..3).map(|i| s.target_value(i, r)).collect::<Vec<_>>();
        assert_eq!(v(g(2)), [0.5, 1.0, 0.0]);
        assert_eq!(v(g(0)), [0.0, 0.0, 0.0]);
        assert_eq!(v(Role::Preparation), [0.0, 0.0, 0.0]);
        // the partial positive joins the gesture's samples even with no random negatives
        let mut rng = Pcg32::seed_from_u64(1);
        assert_eq!(pick(&s, g(2), 0, 0, &mut rng), [0, 1]);
        // the loss of a shaped target is smallest at the target, its weight in between
        let (w, at) = soft_loss(0.5, 0.5, 9.0);
        assert_eq!(w, 5.0);
        assert!(soft_loss(0.2, 0.5, 9.0).1 > at && soft_loss(0.8, 0.5, 9.0).1 > at);
        assert_eq!(
            TrainConfig::from_toml("soft_margin = 9")
                .unwrap()
                .soft_margin,
            9
        );
        assert_eq!(TrainConfig::better().peak_grid, [0]);
        let c = TrainConfig::from_toml("peak_grid = [0, 18]").unwrap();
        assert_eq!(c.peak_grid, [0, 18]);
        let e = TrainConfig::from_toml("peak_grid = []")
            .unwrap_err()
            .to_string();
        assert!(e.contains("peak_grid"), "{e}");
        let e = TrainConfig::from_toml("soft_margin = -1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("soft_margin"), "{e}");
        assert_eq!(TrainConfig::better().label_smoothing, 0.05);
        assert_eq!(TrainConfig::round4().label_smoothing, 0.0);
        let off = TrainConfig::named("no-label-smoothing").unwrap();
        assert_eq!(
            TrainConfig {
                name: "round4".into(),
                position_unit: PositionUnit::ShoulderWidth,
                stroke_shift: Vec::new(),
                ..off
            },
            TrainConfig::round4()
        );
        // round 12: positions in limb lengths; the ablation is round 11
        assert_eq!(
            TrainConfig::better().position_unit,
            PositionUnit::BodyLengths
        );
        assert_eq!(
            TrainConfig::round11().position_unit,
            PositionUnit::ShoulderWidth
        );
        assert_eq!(
            TrainConfig {
                name: "round11".into(),
                stroke_shift: Vec::new(),
                ..TrainConfig::named("shoulder-width-units").unwrap()
            },
            TrainConfig::round11()
        );
        assert_eq!(
            TrainConfig::from_toml("position_unit = \"shoulder-width\"")
                .unwrap()
                .position_unit,
            PositionUnit::ShoulderWidth
        );
        assert_eq!(
            TrainConfig::from_toml("seed = 6").unwrap().position_unit,
            PositionUnit::BodyLengths
        );
        let e = format!(
            "{:#}",
            TrainConfig::from_toml("position_unit = \"metres\"").unwrap_err()
        );
        assert!(e.contains("metres") && e.contains("arm-length"), "{e}");
        for bad in [
            "label_smoothing = 0.5",
            "label_smoothing = -0.1",
            "label_smoothing = nan",
            "label_smoothing = 0.1\n[optimizer]\nkind = \"thesis\"\nlr = 0.1\nmomentum = 0.8\ntarget_mse = 0.05\nmax_epochs = 3",
            "label_smoothing = 0.1\njoint_gestures = true",
        ] {
            let e = TrainConfig::from_toml(bad).unwrap_err().to_string();
            assert!(e.contains("label_smoothing"), "{bad}: {e}");
        }
        assert_eq!(TrainConfig::better().hard_negative_weight, 1.0);
        let c = TrainConfig::from_toml("hard_negative_weight = 3.0").unwrap();
        assert_eq!(c.hard_negative_weight, 3.0);
        for bad in [
            "hard_negative_weight = 0.0",
            "hard_negative_weight = -2.0",
            "hard_negative_weight = nan",
        ] {
            let e = TrainConfig::from_toml(bad).unwrap_err().to_string();
            assert!(e.contains("hard_negative_weight"), "{bad}: {e}");
        }
        // training refuses what the TOML reader refuses
        let bad = TrainConfig {
            hard_negative_weight: f32::INFINITY,
            ..TrainConfig::better()
        };
        assert!(bad.validate().is_err());
    }

    /// 600 windows of 3 inputs `(a, b, 0.3)`, `a` and `b` uniform in [-1, 1), the stroke
    /// label from `stroke(a, b)`, no phases.
    fn toy_samples(seed: u64, stroke: impl Fn(f32, f32) -> Option<u8>) -> Samples {
        let mut s = Samples {
            dim: 3,
            ..Samples::default()
        };
        let mut rng = Pcg32::seed_from_u64(seed);
        for _ in 0..600 {
            let a = (rng.next_u32() % 1000) as f32 / 500.0 - 1.0;
            let b = (rng.next_u32() % 1000) as f32 / 500.0 - 1.0;
            s.x.extend([a, b, 0.3]);
            s.stroke.push(stroke(a, b));
            s.preparation.push(false);
            s.retraction.push(false);
        }
        s
    }

    /// `better` with a fast Adam for the toy problems.
    fn toy_adam(max_epochs: usize, patience: usize) -> TrainConfig {
        TrainConfig {
            optimizer: Optimizer::Adam {
                lr: 0.01,
                batch: 16,
                max_epochs,
                patience,
                weight_decay: 0.0,
            },
            // the toy problems test other things on plain 0 / 1 targets
            label_smoothing: 0.0,
            ..TrainConfig::better()
        }
    }

    #[test]
    fn joint_loss_is_softmax_cross_entropy_with_its_gradient() {
        let z: [f32; GESTURES] = core::array::from_fn(|g| (g as f32 - 5.0) * 0.3);
        for class in [0, 7, GESTURES] {
            let mut dz = [0f32; GESTURES];
            let l = joint_loss(&z, class, &mut dz);
            // the definition, in f64
            let e: Vec<f64> = z.iter().map(|&v| f64::from(v).exp()).collect();
            let sum = e.iter().sum::<f64>() + 1.0;
            let p = if class < GESTURES { e[class] } else { 1.0 } / sum;
            assert!((f64::from(l) + p.ln()).abs() < 1e-5, "{class}: {l}");
            // central differences
            for g in 0..GESTURES {
                let (mut a, mut b) = (z, z);
                a[g] += 1e-2;
                b[g] -= 1e-2;
                let mut d = [0f32; GESTURES];
                let num = (joint_loss(&a, class, &mut d) - joint_loss(&b, class, &mut d)) / 2e-2;
                assert!(
                    (num - dz[g]).abs() < 2e-3,
                    "{class}/{g}: {num} vs {}",
                    dz[g]
                );
            }
        }
        // large logits do not overflow
        let mut dz = [0f32; GESTURES];
        assert!(joint_loss(&[80.0; GESTURES], GESTURES, &mut dz).is_finite());
        assert!(dz.iter().all(|d| d.is_finite()));
    }

    #[test]
    fn joint_training_is_deterministic_and_ranks_the_gestures() {
        // gesture 0 where a > 0.4, gesture 1 where a < -0.4, rest between
        let s = toy_samples(3, |a, _| {
            if a > 0.4 {
                Some(0)
            } else if a < -0.4 {
                Some(1)
            } else {
                None
            }
        });
        let cfg = TrainConfig {
            joint_gestures: true,
            ..toy_adam(25, 25)
        };
        cfg.validate().unwrap();
        let names: Vec<String> = (0..GESTURES).map(|g| format!("g{g}")).collect();
        let a = train_joint(&s, &s, &cfg, 0, &names, None);
        let b = train_joint(&s, &s, &cfg, 0, &names, None);
        assert_eq!(a.len(), GESTURES);
        assert!(a.iter().zip(&b).all(|(x, y)| x.0.p == y.0.p));
        assert_eq!(a[3].1.name, "g3");
        let curve = &a[0].1;
        assert!(curve.validation.last().unwrap() < &curve.validation[0]);
        let mut sc = TrainNet::scratch();
        let mut right = 0;
        for i in 0..s.len() {
            let y: Vec<f32> = a
                .iter()
                .map(|(n, _)| n.forward(s.row(i), &mut sc))
                .collect();
            let top = (0..GESTURES)
                .max_by(|&p, &q| y[p].total_cmp(&y[q]))
                .unwrap();
            let fired = y[top] > 0.5;
            right += usize::from(match s.stroke[i] {
                Some(g) => fired && top == usize::from(g),
                None => !fired,
            });
        }
        assert!(right > 520, "{right}/600 windows ranked right");
        // another member, other networks; a thesis optimiser or soft targets are refused
        let c = train_joint(&s, &s, &cfg, 1, &names, None);
        assert_ne!(c[0].0.p, a[0].0.p);
        for bad in [
            TrainConfig {
                optimizer: TrainConfig::thesis().optimizer,
                ..cfg.clone()
            },
            TrainConfig {
                soft_margin: 3,
                ..cfg.clone()
            },
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains("joint_gestures"), "{e}");
        }
        // a fixed epoch count trains exactly that many epochs
        let f = train_joint(&s, &s, &cfg, 0, &names, Some(3));
        assert_eq!((f[0].1.train.len(), f[0].1.kept_epoch), (3, 2));
    }

    #[test]
    fn hard_negative_weight_pushes_other_gestures_strokes_down() {
        // gesture 0's stroke where a > 0.3, gesture 1's (hard negatives) where 0 < a <= 0.3,
        // rest elsewhere: the border between the two strokes moves with the weight
        let s = toy_samples(2, |a, _| {
            if a > 0.3 {
                Some(0)
            } else if a > 0.0 {
                Some(1)
            } else {
                None
            }
        });
        let role = Role::Gesture {
            gesture: 0,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let hard_mean = |w: f32| {
            let cfg = TrainConfig {
                hard_negative_weight: w,
                ..toy_adam(30, 30)
            };
            let (n, _) = train_one(&s, &s, role, &cfg, 0, "x", None);
            let mut sc = TrainNet::scratch();
            let hard: Vec<f32> = (0..s.len())
                .filter(|&i| s.stroke[i] == Some(1))
                .map(|i| n.forward(s.row(i), &mut sc))
                .collect();
            hard.iter().sum::<f32>() / hard.len() as f32
        };
        let (plain, weighted) = (hard_mean(1.0), hard_mean(8.0));
        assert!(
            weighted < 0.8 * plain,
            "hard negatives: {plain} (weight 1), {weighted} (weight 8)"
        );
    }

    #[test]
    fn training_is_deterministic_and_learns_a_toy_problem() {
        let mut s = Samples {
            dim: 3,
            ..Samples::default()
        };
        let mut rng = Pcg32::seed_from_u64(1);
        for k in 0..600 {
            let a = (rng.next_u32() % 1000) as f32 / 500.0 - 1.0;
            let b = (rng.next_u32() % 1000) as f32 / 500.0 - 1.0;
            s.x.extend([a, b, 0.3]);
            s.stroke.push((a * b > 0.1).then_some(0));
            s.preparation.push(k % 2 == 0);
            s.retraction.push(false);
        }
        let role = Role::Gesture {
            gesture: 0,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let cfg = TrainConfig {
            optimizer: Optimizer::Adam {
                lr: 0.01,
                batch: 16,
                max_epochs: 60,
                patience: 10,
                weight_decay: 0.0,
            },
            label_smoothing: 0.0,
            ..TrainConfig::better()
        };
        let (n1, c1) = train_one(&s, &s, role, &cfg, 0, "x", None);
        let (n2, _) = train_one(&s, &s, role, &cfg, 0, "x", None);
        assert_eq!(n1.p, n2.p);
        assert!(c1.validation.last().unwrap() < &c1.validation[0]);
        let mut sc = TrainNet::scratch();
        let acc = (0..s.len())
            .filter(|&i| (n1.forward(s.row(i), &mut sc) > 0.5) == s.target(i, role))
            .count();
        assert!(acc > 500, "accuracy {acc}/600");
        let thesis = TrainConfig::thesis();
        let (_, c) = train_one(&s, &s, role, &thesis, 0, "x", None);
        assert!(!c.train.is_empty());
        // Polyak averaging: deterministic, other weights, still learns; a bad decay is "off"
        let avg = TrainConfig {
            weight_averaging: 0.99,
            ..cfg.clone()
        };
        let (a1, ca) = train_one(&s, &s, role, &avg, 0, "x", None);
        let (a2, _) = train_one(&s, &s, role, &avg, 0, "x", None);
        assert_eq!(a1.p, a2.p);
        assert_ne!(a1.p, n1.p);
        assert!(ca.validation.last().unwrap() < &ca.validation[0]);
        let acc = (0..s.len())
            .filter(|&i| (a1.forward(s.row(i), &mut sc) > 0.5) == s.target(i, role))
            .count();
        assert!(acc > 500, "averaged accuracy {acc}/600");
        let bad = TrainConfig {
            weight_averaging: f32::NAN,
            ..cfg.clone()
        };
        assert_eq!(train_one(&s, &s, role, &bad, 0, "x", None).0.p, n1.p);
        // label smoothing: still learns, and the outputs stay off 0 and 1
        let ls = TrainConfig {
            label_smoothing: 0.1,
            ..cfg.clone()
        };
        let (l1, cl) = train_one(&s, &s, role, &ls, 0, "x", None);
        assert_ne!(l1.p, n1.p);
        assert!(cl.validation.last().unwrap() < &cl.validation[0]);
        let ys = |n: &TrainNet| -> Vec<f32> {
            let mut sc = TrainNet::scratch();
            (0..s.len()).map(|i| n.forward(s.row(i), &mut sc)).collect()
        };
        let (yl, yn) = (ys(&l1), ys(&n1));
        let acc = (0..s.len())
            .filter(|&i| (yl[i] > 0.5) == s.target(i, role))
            .count();
        assert!(acc > 500, "smoothed accuracy {acc}/600");
        let extreme = |y: &[f32]| y.iter().filter(|&&v| !(0.02..=0.98).contains(&v)).count();
        assert!(
            extreme(&yl) * 10 < extreme(&yn),
            "outputs beyond 0.02 / 0.98: smoothed {}, plain {}",
            extreme(&yl),
            extreme(&yn)
        );
    }

    #[test]
    fn host_training_to_blob_to_core_inference() {
        let mut rng = Pcg32::seed_from_u64(3);
        let net = TrainNet::new(I_THESIS, &mut rng);
        let mut m = Box::new(Mlp::<I_THESIS, H1, H2>::ZERO);
        net.to_core(&mut m).unwrap();
        let mut buf = vec![0u8; 1 << 16];
        let n = gesticam_core::mlp::blob::write_f32(&m, &mut buf).unwrap();
        let mut back = Box::new(Mlp::<I_THESIS, H1, H2>::ZERO);
        gesticam_core::mlp::blob::load_f32(&buf[..n], &mut back).unwrap();
        assert_eq!(back, m);
        let mut sc = TrainNet::scratch();
        for k in 0..50 {
            let x: [f32; I_THESIS] =
                core::array::from_fn(|i| ((i * 7 + k * 13) as f32 * 0.37).sin() * 2.0);
            let host = net.forward(&x, &mut sc);
            let core = back.score(&x);
            // same sigmoid, different summation order
            assert!((host - core).abs() < 1e-5, "{host} vs {core}");
        }
        let mut small = Box::new(Mlp::<I_FULL, H1, H2>::ZERO);
        assert!(net.to_core(&mut small).is_err());
    }

    #[test]
    fn configs_parse_and_name() {
        let c = TrainConfig::from_toml("name = \"mine\"\nnegatives = 10\n[gate]\nlower = 0.2\nupper = 2.0\nidle_frames = 4\nmin_interval_frames = 1\n").unwrap();
        assert_eq!(c.negatives, 10);
        assert_eq!(c.gate.lower, 0.2);
        assert_eq!(c.features, FeatureSet::Full);
        let t = TrainConfig::from_toml("[optimizer]\nkind = \"thesis\"\nlr = 0.1\nmomentum = 0.8\ntarget_mse = 0.05\nmax_epochs = 3\n").unwrap();
        assert!(matches!(t.optimizer, Optimizer::Thesis { .. }));
        // better's label smoothing does not carry over to plain-label training unless set
        assert_eq!(t.label_smoothing, 0.0);
        let j = TrainConfig::from_toml("joint_gestures = true").unwrap();
        assert_eq!(j.label_smoothing, 0.0);
        let j = TrainConfig::better()
            .overlaid("joint_gestures = true")
            .unwrap();
        assert_eq!(j.label_smoothing, 0.0);
        assert!(TrainConfig::from_toml("negatives = \"x\"").is_err());
        assert!(TrainConfig::named("nope").is_err());
        // more training copies than GatedWindows holds: refused, naming the field
        let e = TrainConfig::from_toml("train_interleave = 17")
            .unwrap_err()
            .to_string();
        assert!(e.contains("train_interleave 17") && e.contains("16"), "{e}");
        assert!(TrainConfig::from_toml("train_interleave = 16").is_ok());
        assert!(!TrainConfig::named("no-phase").unwrap().phase_networks);
        assert!(TrainConfig::named("thesis").unwrap().oversample_positives);
        // better is round2 with 9-frame windows and three averaged sets, three validation
        // subjects: round4, scored every 9th frame; round7 is it scored every 3rd frame
        let b = TrainConfig::named("better").unwrap();
        assert_eq!((b.ensemble, b.negatives, b.gate.idle_frames), (3, 7000, 9));
        assert_eq!(b.validation_subjects, 3);
        let r3 = TrainConfig::named("round3").unwrap();
        let r4 = TrainConfig::named("round4").unwrap();
        assert_eq!(
            TrainConfig {
                name: "round4".into(),
                validation_subjects: 3,
                ..r3
            },
            r4
        );
        assert_eq!((r4.gate, r4.train_interleave), (fixed_rate(9), 0));
        let r11 = TrainConfig::named("round11").unwrap();
        let r12 = TrainConfig::named("round12").unwrap();
        let r15 = TrainConfig::named("round15").unwrap();
        assert_eq!(
            TrainConfig {
                name: "round15".into(),
                ..b.clone()
            },
            r15
        );
        let mut shift = vec![0; GESTURES];
        shift[10] = 5;
        assert_eq!(r15.stroke_shift, shift);
        assert_eq!(
            TrainConfig {
                name: "round12".into(),
                stroke_shift: Vec::new(),
                ..r15.clone()
            },
            r12
        );
        assert_eq!(
            TrainConfig {
                name: "no-stroke-shift".into(),
                ..r12.clone()
            },
            TrainConfig::named("no-stroke-shift").unwrap()
        );
        assert_eq!(
            TrainConfig {
                name: "round11".into(),
                position_unit: PositionUnit::ShoulderWidth,
                ..r12
            },
            r11
        );
        assert_eq!(
            TrainConfig {
                name: "round4".into(),
                label_smoothing: 0.0,
                ..r11.clone()
            },
            r4
        );
        let warp = TrainConfig::named("warp").unwrap();
        assert_eq!(
            TrainConfig {
                name: "warp".into(),
                time_warp: vec![0.75, 1.5],
                ..r4.clone()
            },
            warp
        );
        let r7 = TrainConfig::named("round7").unwrap();
        assert_eq!(
            TrainConfig {
                name: "round7".into(),
                gate: staggered(9, 3),
                train_interleave: 1,
                ..r4
            },
            r7
        );
        // training windows at one phase, run time at three: copies start 0, 3, 6 frames in
        assert_eq!((r7.gate.interleave, training_gate(&r7).interleave), (3, 1));
        assert_eq!([0, 1, 2].map(|k| r7.gate.copy_start(k)), [0, 3, 6]);
        // round 6's il3 TOML is round7 (with round 11's label smoothing off, round 12's
        // positions in shoulder widths and round 15's shift off: a field a TOML leaves out
        // takes today's `better`)
        let il3 = TrainConfig::from_toml(
            "name = \"round7\"\nlabel_smoothing = 0.0\nposition_unit = \"shoulder-width\"\nstroke_shift = []\ntrain_interleave = 1\n[gate]\nlower = 0.0\nupper = 3.4028235e38\nidle_frames = 9\nmin_interval_frames = 9\ninterleave = 3\n",
        )
        .unwrap();
        assert_eq!(il3, r7);
        for n in ["round2", "previous", "thesis", "stride", "no-ensemble"] {
            assert_eq!(TrainConfig::named(n).unwrap().ensemble, 1, "{n}");
        }
        assert_eq!(TrainConfig::from_toml("seed = 6").unwrap().ensemble, 3);
        for bad in ["ensemble = 0", "ensemble = 9"] {
            let e = TrainConfig::from_toml(bad).unwrap_err().to_string();
            assert!(e.contains("ensemble"), "{bad}: {e}");
        }
    }
}
