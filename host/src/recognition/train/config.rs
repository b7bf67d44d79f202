//! What a training run depends on: [`TrainConfig`], its TOML form and its checks.
//!
//! The defaults are the adopted configuration (the `better` preset); every preset of
//! [`super::presets`] is written out in terms of them. A TOML file (`--config`) may set any
//! subset of the fields; a field it leaves out takes the default. `gesticam config print`
//! prints every field with its value and `host/config/train.toml` is the commented example.
//!
//! Guarantees: [`TrainConfig::from_toml`] and [`TrainConfig::overlaid`] refuse an unknown field
//! by name, and every configuration they return has passed [`TrainConfig::validate`]: finite
//! numbers within the ranges stated on each field, non-empty grids, sizes bounded.

use crate::recognition::features::{FULL, GESTURES, PositionUnit, THESIS};
use anyhow::{Result, bail};
use gesticam_core::gate::{Gate, GateConfig};
use serde::{Deserialize, Serialize};

/// Most ensemble members per role.
pub const MAX_ENSEMBLE: usize = 8;
/// The largest per-gesture [`TrainConfig::stroke_shift`], frames.
pub const MAX_STROKE_SHIFT: u32 = 12;
/// Most values in one search grid (thresholds, refractory periods, delays, smoothing).
pub const MAX_GRID: usize = 64;
/// Most negative samples per network.
pub const MAX_NEGATIVES: usize = 1_000_000;
/// Most epochs of either optimiser.
pub const MAX_EPOCHS: usize = 10_000;
/// Longest stroke label on either side of an action point, and longest phase, frames.
pub const MAX_LABEL_FRAMES: usize = 300;
/// Longest refractory period or event delay tried, frames.
pub const MAX_DECISION_FRAMES: u32 = 600;

/// Which pose features the networks see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeatureSet {
    /// The thesis's nine pose parameters.
    Thesis,
    /// All 42 skeleton features (see `features`).
    Full,
    /// The camera feature set (`gesticam_core::pose`): only what the stereo tracker sees —
    /// head, yaw, the arms' angles, the hands relative to head and shoulders, velocities.
    Camera,
}

impl FeatureSet {
    /// Features per pose.
    pub fn count(self) -> usize {
        match self {
            FeatureSet::Thesis => THESIS,
            FeatureSet::Full => FULL,
            FeatureSet::Camera => gesticam_core::pose::CAMERA_FEATURES,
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
        /// Learning rate, > 0 (0.1).
        lr: f32,
        /// Momentum, in [0, 1) (0.8).
        momentum: f32,
        /// Convergence criterion on the epoch's mean squared error, ≥ 0 (0.05).
        target_mse: f32,
        /// Epoch limit, 1 to [`MAX_EPOCHS`] (10).
        max_epochs: usize,
    },
    /// Mini-batch Adam on class-balanced binary cross-entropy, early stopping on the held-out
    /// subjects' loss.
    Adam {
        /// Learning rate, > 0 (0.001).
        lr: f32,
        /// Batch size, 1 to 65536 (32).
        batch: usize,
        /// Epoch limit, 1 to [`MAX_EPOCHS`] (40).
        max_epochs: usize,
        /// Epochs without a better validation loss before stopping (5).
        patience: usize,
        /// L2 weight decay, ≥ 0 (0.001).
        weight_decay: f32,
    },
}

/// Everything a training run depends on. [`Default`] is the adopted configuration (`better`);
/// ranges are checked by [`TrainConfig::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrainConfig {
    /// A name for reports ("better").
    pub name: String,
    /// Features the networks see (`full`).
    pub features: FeatureSet,
    /// Output gate (a pose every 9th frame: lower 0, upper `f32::MAX`, idle 9, min interval 9,
    /// so a window of 5 poses 9 frames apart is scored every 9th frame; the `with-gate` preset
    /// uses the thesis's motion gate).
    pub gate: GateConfig,
    /// Frames before an action point labelled as the gesture's stroke, 0 to
    /// [`MAX_LABEL_FRAMES`] (6).
    pub stroke_before: usize,
    /// Frames after an action point labelled as the stroke, 0 to [`MAX_LABEL_FRAMES`] (3).
    pub stroke_after: usize,
    /// Train the shared preparation and retraction networks and let them veto (true).
    pub phase_networks: bool,
    /// Negative samples per network: every hard negative (another gesture's stroke) plus
    /// random rest windows up to this, 1 to [`MAX_NEGATIVES`] (7000).
    pub negatives: usize,
    /// Hand speed below which (and near the rest pose) a frame is at rest, position units
    /// per frame, ≥ 0 (0.015).
    pub rest_speed: f32,
    /// Distance of both hands from the sequence's rest pose below which a frame is at rest,
    /// position units, ≥ 0 (0.35).
    pub rest_distance: f32,
    /// Longest preparation or retraction, frames, 0 to [`MAX_LABEL_FRAMES`] (45).
    pub max_phase_frames: usize,
    /// Optimiser and loss (Adam).
    pub optimizer: Optimizer,
    /// Refractory periods tried on the validation subjects, frames ([10, 20, 30]).
    pub refractory_grid: Vec<u32>,
    /// Event delays tried on the validation subjects, frames ([0, 4, 8, 12]).
    pub delay_grid: Vec<u32>,
    /// Thresholds tried on the validation subjects, each in [0, 1] (0.3 to 0.95 by 0.05,
    /// 0.97, 0.99).
    pub threshold_grid: Vec<f32>,
    /// How many of the training subjects (the highest-numbered) are held out for early stopping
    /// and the decision settings, at least 1 (3). With refitting the networks are trained again
    /// on all training subjects afterwards.
    pub validation_subjects: usize,
    /// Seed of every random choice (5).
    pub seed: u64,
    /// Repeat every positive sample so positives and negatives are equally many (false; the
    /// thesis preset sets it: online backpropagation on the squared error has no class weights,
    /// and without balancing it converges to "never" within one epoch).
    pub oversample_positives: bool,
    /// After early stopping and the decision settings, train every network again on the
    /// training and validation subjects together for the epoch count early stopping chose
    /// (Adam only; the settings are kept) (true).
    pub refit: bool,
    /// Refine the common event threshold per gesture on the validation subjects (true).
    pub per_gesture_thresholds: bool,
    /// Score smoothing factors tried on the validation subjects, each in [0, 1) (`[0, 0.5, 0.7,
    /// 0.8, 0.9]`; see `DeciderConfig::smoothing`).
    pub smoothing_grid: Vec<f32>,
    /// Per-gesture refractory periods tried on the validation subjects, frames (`[0, 20, 30,
    /// 45, 60, 90]`; empty: none).
    pub gesture_refractory_grid: Vec<u32>,
    /// Independently seeded networks per role whose outputs are averaged before the decider
    /// (`gesticam_core::mlp::Mean`), 1 to [`MAX_ENSEMBLE`] (3). Member `m` draws its
    /// initialisation and samples from network index `k + 64·m`.
    pub ensemble: usize,
    /// Label smoothing of the Adam cross-entropy: the stroke and rest targets become `1 − ε`
    /// and `ε`, in [0, 0.5) (0.05). Early stopping still uses the plain loss. Adam only; a TOML
    /// that picks the thesis optimiser and does not set it gets 0.
    pub label_smoothing: f32,
    /// The unit of the position features (`body-lengths`: the arm features in the person's arm
    /// length and the leg features in their leg length, each measured causally where the limbs
    /// hang straight; `arm-length`; `shoulder-width`; see [`PositionUnit`]). Sequences are
    /// converted on the way in (training, and every run of the model).
    pub position_unit: PositionUnit,
    /// Per gesture (G1 first), frames by which the positives of the gesture's *own* network
    /// sit after the action point, each at most [`MAX_STROKE_SHIFT`] (G11 5, the others 0;
    /// empty: none). MSRC-12 tags G11 (beat both) at the last beat of a series, so a window
    /// ending there looks like one ending at any earlier beat. The decider takes the shift off
    /// the gesture's event delay (`DeciderConfig::gesture_early_frames`).
    pub stroke_shift: Vec<u32>,
}

/// The adopted decision-threshold grid: 0.30 to 0.95 by 0.05, then 0.97 and 0.99.
pub fn default_threshold_grid() -> Vec<f32> {
    (6..=19)
        .map(|k| k as f32 * 0.05)
        .chain([0.97, 0.99])
        .collect()
}

impl Default for TrainConfig {
    fn default() -> Self {
        let mut stroke_shift = vec![0; GESTURES];
        stroke_shift[10] = 5;
        TrainConfig {
            name: "better".into(),
            features: FeatureSet::Full,
            gate: fixed_rate(9),
            stroke_before: 6,
            stroke_after: 3,
            phase_networks: true,
            negatives: 7_000,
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
            threshold_grid: default_threshold_grid(),
            validation_subjects: 3,
            seed: 5,
            oversample_positives: false,
            refit: true,
            per_gesture_thresholds: true,
            smoothing_grid: vec![0.0, 0.5, 0.7, 0.8, 0.9],
            gesture_refractory_grid: vec![0, 20, 30, 45, 60, 90],
            ensemble: 3,
            label_smoothing: 0.05,
            position_unit: PositionUnit::BodyLengths,
            stroke_shift,
        }
    }
}

/// A gate that emits exactly every `n`-th frame (lower 0, no jump rejection).
pub fn fixed_rate(n: u32) -> GateConfig {
    GateConfig {
        lower: 0.0,
        upper: f32::MAX,
        idle_frames: n,
        min_interval_frames: n,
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
    }
}

impl TrainConfig {
    /// The adopted configuration (the `better` preset): [`Default`].
    pub fn better() -> Self {
        TrainConfig::default()
    }

    /// Reads a TOML configuration; missing fields take the defaults.
    pub fn from_toml(text: &str) -> Result<Self> {
        TrainConfig::default().overlaid(text)
    }

    /// This configuration with the fields of a TOML text put over it (the other fields stay
    /// as they are; a partial `[gate]` table changes only the fields it names; unknown fields
    /// are refused). `label_smoothing` becomes 0 when the text picks the thesis optimiser and
    /// does not set it: that optimiser trains on plain 0 / 1 labels.
    pub fn overlaid(&self, text: &str) -> Result<Self> {
        let over: toml::Table = toml::from_str(text)?;
        Self::check_fields(&over)?;
        let mut t = toml::Table::try_from(self)?;
        let set = over.contains_key("label_smoothing");
        for (k, v) in over {
            match (t.get_mut(&k), v) {
                (Some(toml::Value::Table(base)), toml::Value::Table(part)) if k == "gate" => {
                    base.extend(part)
                }
                (_, v) => {
                    t.insert(k, v);
                }
            }
        }
        let mut c: TrainConfig = t.try_into()?;
        if matches!(c.optimizer, Optimizer::Thesis { .. }) && !set {
            c.label_smoothing = 0.0;
        }
        c.validate()?;
        Ok(c)
    }

    /// Refuses a field (or a field of `[gate]` or `[optimizer]`) that no configuration has: a
    /// misspelt name would otherwise be ignored without a word.
    fn check_fields(t: &toml::Table) -> Result<()> {
        let known = toml::Table::try_from(TrainConfig::default())?;
        let keys = |v: &toml::Value| -> Vec<String> {
            v.as_table()
                .map(|t| t.keys().cloned().collect())
                .unwrap_or_default()
        };
        let thesis = Optimizer::Thesis {
            lr: 0.1,
            momentum: 0.8,
            target_mse: 0.05,
            max_epochs: 10,
        };
        let mut optimizer_keys = keys(&toml::Value::try_from(TrainConfig::default().optimizer)?);
        optimizer_keys.extend(keys(&toml::Value::try_from(thesis)?));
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

    /// Checks every field against the range its documentation states (training refuses a
    /// configuration that fails this). Errors name the field, the value and the range.
    pub fn validate(&self) -> Result<()> {
        let c = self;
        Gate::<1>::new(c.gate).map_err(|e| anyhow::anyhow!("[gate]: {e}"))?;
        if !(1..=MAX_ENSEMBLE).contains(&c.ensemble) {
            bail!(
                "ensemble {}: expected 1 to {MAX_ENSEMBLE} network sets",
                c.ensemble
            );
        }
        for (name, v) in [
            ("stroke_before", c.stroke_before),
            ("stroke_after", c.stroke_after),
            ("max_phase_frames", c.max_phase_frames),
        ] {
            if v > MAX_LABEL_FRAMES {
                bail!("{name} {v}: expected 0 to {MAX_LABEL_FRAMES} frames");
            }
        }
        if !(1..=MAX_NEGATIVES).contains(&c.negatives) {
            bail!("negatives {}: expected 1 to {MAX_NEGATIVES}", c.negatives);
        }
        for (name, v) in [
            ("rest_speed", c.rest_speed),
            ("rest_distance", c.rest_distance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{name} {v}: expected a finite number ≥ 0");
            }
        }
        if c.validation_subjects == 0 {
            bail!("validation_subjects 0: at least 1 subject is held out");
        }
        match c.optimizer {
            Optimizer::Thesis {
                lr,
                momentum,
                target_mse,
                max_epochs,
            } => {
                check_lr(lr)?;
                if !(momentum.is_finite() && (0.0..1.0).contains(&momentum)) {
                    bail!("[optimizer] momentum {momentum}: expected a number in [0, 1)");
                }
                if !(target_mse.is_finite() && target_mse >= 0.0) {
                    bail!("[optimizer] target_mse {target_mse}: expected a finite number ≥ 0");
                }
                check_epochs(max_epochs)?;
            }
            Optimizer::Adam {
                lr,
                batch,
                max_epochs,
                patience: _,
                weight_decay,
            } => {
                check_lr(lr)?;
                if !(1..=65_536).contains(&batch) {
                    bail!("[optimizer] batch {batch}: expected 1 to 65536");
                }
                check_epochs(max_epochs)?;
                if !(weight_decay.is_finite() && weight_decay >= 0.0) {
                    bail!("[optimizer] weight_decay {weight_decay}: expected a finite number ≥ 0");
                }
            }
        }
        check_grid_u32("refractory_grid", &c.refractory_grid, false)?;
        check_grid_u32("delay_grid", &c.delay_grid, false)?;
        check_grid_u32("gesture_refractory_grid", &c.gesture_refractory_grid, true)?;
        check_grid_f32("threshold_grid", &c.threshold_grid, |t| {
            (0.0..=1.0).contains(&t)
        })
        .map_err(|e| anyhow::anyhow!("{e}: expected thresholds in [0, 1]"))?;
        check_grid_f32("smoothing_grid", &c.smoothing_grid, |s| {
            (0.0..1.0).contains(&s)
        })
        .map_err(|e| anyhow::anyhow!("{e}: expected smoothing factors in [0, 1)"))?;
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
        if !(c.label_smoothing.is_finite() && (0.0..0.5).contains(&c.label_smoothing)) {
            bail!(
                "label_smoothing {}: expected a number in [0, 0.5) (0 = off)",
                c.label_smoothing
            );
        }
        if c.label_smoothing != 0.0 && !matches!(c.optimizer, Optimizer::Adam { .. }) {
            bail!("label_smoothing needs the Adam optimiser (the thesis trains on 0 and 1)");
        }
        Ok(())
    }
}

fn check_lr(lr: f32) -> Result<()> {
    if !(lr.is_finite() && lr > 0.0) {
        bail!("[optimizer] lr {lr}: expected a finite learning rate > 0");
    }
    Ok(())
}

fn check_epochs(n: usize) -> Result<()> {
    if !(1..=MAX_EPOCHS).contains(&n) {
        bail!("[optimizer] max_epochs {n}: expected 1 to {MAX_EPOCHS}");
    }
    Ok(())
}

fn check_grid_u32(name: &str, g: &[u32], may_be_empty: bool) -> Result<()> {
    if g.is_empty() && !may_be_empty {
        bail!("{name} is empty: give at least one value");
    }
    if g.len() > MAX_GRID {
        bail!("{name} holds {} values, at most {MAX_GRID}", g.len());
    }
    if let Some(v) = g.iter().find(|&&v| v > MAX_DECISION_FRAMES) {
        bail!("{name}: {v} frames, expected 0 to {MAX_DECISION_FRAMES}");
    }
    Ok(())
}

fn check_grid_f32(name: &str, g: &[f32], ok: impl Fn(f32) -> bool) -> Result<()> {
    if g.is_empty() {
        bail!("{name} is empty: give at least one value");
    }
    if g.len() > MAX_GRID {
        bail!("{name} holds {} values, at most {MAX_GRID}", g.len());
    }
    if let Some(v) = g.iter().find(|&&v| !(v.is_finite() && ok(v))) {
        bail!("{name}: {v}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configs_parse_overlay_and_refuse_by_name() {
        let c = TrainConfig::from_toml("name = \"mine\"\nnegatives = 10\n[gate]\nlower = 0.2\nupper = 2.0\nidle_frames = 4\nmin_interval_frames = 1\n").unwrap();
        assert_eq!(c.negatives, 10);
        assert_eq!(c.gate.lower, 0.2);
        assert_eq!(c.features, FeatureSet::Full);
        // a partial [gate] changes only what it names
        let p = TrainConfig::from_toml("[gate]\nidle_frames = 12").unwrap();
        assert_eq!((p.gate.idle_frames, p.gate.min_interval_frames), (12, 9));
        let t = TrainConfig::from_toml("[optimizer]\nkind = \"thesis\"\nlr = 0.1\nmomentum = 0.8\ntarget_mse = 0.05\nmax_epochs = 3\n").unwrap();
        assert!(matches!(t.optimizer, Optimizer::Thesis { .. }));
        // the default's label smoothing does not carry over to plain-label training unless set
        assert_eq!(t.label_smoothing, 0.0);
        assert!(TrainConfig::from_toml("negatives = \"x\"").is_err());
        let e = TrainConfig::from_toml("histroy = 3")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field `histroy`") && e.contains("negatives"),
            "{e}"
        );
        let e = TrainConfig::from_toml("[gate]\ninterleave = 3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`interleave` in [gate]"), "{e}");
        // the defaults are the adopted configuration
        let b = TrainConfig::default();
        assert_eq!((b.ensemble, b.negatives, b.gate.idle_frames), (3, 7000, 9));
        assert_eq!(b.validation_subjects, 3);
        assert_eq!(b.position_unit, PositionUnit::BodyLengths);
        assert_eq!(b.stroke_shift[10], 5);
        assert_eq!(TrainConfig::from_toml("seed = 6").unwrap().ensemble, 3);
        // a printed configuration reads back as itself
        let text = toml::to_string(&b).unwrap();
        assert_eq!(TrainConfig::from_toml(&text).unwrap(), b);
    }

    #[test]
    fn every_out_of_range_setting_is_refused_naming_the_field() {
        for (bad, field) in [
            ("ensemble = 0", "ensemble"),
            ("ensemble = 9", "ensemble"),
            ("negatives = 0", "negatives"),
            ("stroke_before = 100000", "stroke_before"),
            ("rest_speed = nan", "rest_speed"),
            ("rest_distance = -1.0", "rest_distance"),
            ("validation_subjects = 0", "validation_subjects"),
            ("threshold_grid = []", "threshold_grid"),
            ("threshold_grid = [2.0]", "threshold_grid"),
            ("threshold_grid = [nan]", "threshold_grid"),
            ("smoothing_grid = [1.0]", "smoothing_grid"),
            ("delay_grid = [1000000000]", "delay_grid"),
            ("refractory_grid = []", "refractory_grid"),
            ("label_smoothing = 0.5", "label_smoothing"),
            ("label_smoothing = nan", "label_smoothing"),
            ("stroke_shift = [5]", "stroke_shift holds 1"),
            (
                "stroke_shift = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 13, 0]",
                "G11",
            ),
            ("[gate]\nmin_interval_frames = 0", "[gate]"),
            ("[gate]\nlower = nan", "[gate]"),
            (
                "[optimizer]\nkind = \"adam\"\nlr = -0.1\nbatch = 32\nmax_epochs = 40\npatience = 5\nweight_decay = 0.0",
                "lr -0.1",
            ),
            (
                "[optimizer]\nkind = \"adam\"\nlr = 0.001\nbatch = 0\nmax_epochs = 40\npatience = 5\nweight_decay = 0.0",
                "batch 0",
            ),
            (
                "[optimizer]\nkind = \"adam\"\nlr = 0.001\nbatch = 32\nmax_epochs = 0\npatience = 5\nweight_decay = 0.0",
                "max_epochs 0",
            ),
            (
                "[optimizer]\nkind = \"adam\"\nlr = 0.001\nbatch = 32\nmax_epochs = 4\npatience = 5\nweight_decay = -1.0",
                "weight_decay -1",
            ),
            (
                "[optimizer]\nkind = \"thesis\"\nlr = 0.1\nmomentum = 1.0\ntarget_mse = 0.05\nmax_epochs = 3",
                "momentum 1",
            ),
        ] {
            let e = TrainConfig::from_toml(bad).unwrap_err().to_string();
            assert!(e.contains(field), "{bad}: {e}");
        }
        // training refuses what the TOML reader refuses
        let bad = TrainConfig {
            threshold_grid: vec![f32::NAN],
            ..TrainConfig::default()
        };
        assert!(bad.validate().is_err());
    }
}
