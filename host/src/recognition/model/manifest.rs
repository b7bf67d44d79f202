//! A model's manifest (`model.json`): everything about a trained recogniser except its
//! weights, and the checks that make a manifest safe to run.
//!
//! Guarantees: a manifest that passed [`Manifest::decider`] and [`Manifest::check_ensemble`]
//! gives a recogniser configuration the core accepts, with every decision setting in its
//! stated range.

use crate::recognition::features::GESTURES;
use crate::recognition::train::config::MAX_DECISION_FRAMES;
use crate::recognition::train::{FeatureSet, MAX_ENSEMBLE, TrainConfig};
use anyhow::{Result, bail};
use gesticam_core::gate::GateConfig;
use gesticam_core::gestures::{DeciderConfig, HandRule, PoseNorm, Role};
use serde::{Deserialize, Serialize};

/// Manifest format name.
pub const FORMAT: &str = "gesticam-model";
/// Manifest format version (3: each blob's CRC-32; 2: `ensemble`; versions 1 and 2 are still
/// read, without the checksums; see CHANGELOG.md).
pub const VERSION: u32 = 3;
/// Most network roles in a model (the recogniser's capacity).
pub const MAX_NETS: usize = 16;

fn one() -> usize {
    1
}

/// One network of a model.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetEntry {
    /// What it recognises.
    pub role: Role,
    /// Its f32 blob, relative to the model folder.
    pub f32_file: String,
    /// Its int16 blob.
    pub q15_file: String,
    /// The int16 network's error bound.
    pub q15_bound: f32,
    /// CRC-32 of the f32 blob's bytes (version 3; checked on loading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f32_crc32: Option<u32>,
    /// CRC-32 of the int16 blob's bytes (version 3; checked on loading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q15_crc32: Option<u32>,
}

/// Everything about a model except the weights.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Features the networks see.
    pub features: FeatureSet,
    /// Window length (must equal the build's [`WINDOW`](crate::recognition::train::WINDOW)).
    pub window: usize,
    /// Hidden sizes (must equal the build's 25 and 90).
    pub hidden: [usize; 2],
    /// The gate.
    pub gate: GateConfig,
    /// Standardisation means.
    pub norm_mean: Vec<f32>,
    /// Standardisation reciprocal standard deviations.
    pub norm_inv_std: Vec<f32>,
    /// Networks per role, averaged (1 in version 1 manifests).
    #[serde(default = "one")]
    pub ensemble: usize,
    /// The networks, role-major: entry `r·ensemble + m` is member `m` of role `r`.
    pub nets: Vec<NetEntry>,
    /// Per-gesture event thresholds.
    pub thresholds: Vec<f32>,
    /// Refractory period, frames.
    pub refractory_frames: u32,
    /// Whether the phase networks veto.
    pub use_phase: bool,
    /// Frames between an event's decision and its emission.
    pub delay_frames: u32,
    /// Per-gesture hand rules.
    pub rules: Vec<HandRule>,
    /// Per-gesture refractory periods, frames (empty in older models: none).
    #[serde(default)]
    pub gesture_refractory_frames: Vec<u32>,
    /// Causal exponential smoothing factor of the scores (0 = off).
    #[serde(default)]
    pub smoothing: f32,
    /// Subjects trained on.
    pub train_subjects: Vec<u32>,
    /// Subjects used for early stopping and threshold selection.
    pub validation_subjects: Vec<u32>,
    /// The training configuration.
    pub config: TrainConfig,
    /// Wall-clock seconds of training (networks only).
    pub train_seconds: f64,
    /// Validation macro-F1 (over present gestures) at the chosen thresholds (after
    /// [`tune`](super::tune): on the tuning subjects).
    pub validation_macro_f1: f64,
    /// Subjects the decision settings were chosen on again by [`tune`](super::tune) (`gesticam tune`),
    /// after training; empty when they are the training's own choice on
    /// `validation_subjects`.
    #[serde(default)]
    pub tuned_subjects: Vec<u32>,
}

impl Manifest {
    /// The standardisation as the core type; an error when its length is not `F`.
    pub fn norm<const F: usize>(&self) -> Result<PoseNorm<F>> {
        if self.norm_mean.len() != F || self.norm_inv_std.len() != F {
            bail!(
                "standardisation has {} / {} entries, the feature set needs {F}",
                self.norm_mean.len(),
                self.norm_inv_std.len()
            );
        }
        Ok(PoseNorm {
            mean: core::array::from_fn(|k| self.norm_mean[k]),
            inv_std: core::array::from_fn(|k| self.norm_inv_std[k]),
        })
    }

    /// The event rules.
    pub fn decider(&self) -> Result<DeciderConfig<GESTURES>> {
        if self.thresholds.len() != GESTURES || self.rules.len() != GESTURES {
            bail!("thresholds and rules need {GESTURES} entries each");
        }
        if !self.gesture_refractory_frames.is_empty()
            && self.gesture_refractory_frames.len() != GESTURES
        {
            bail!("gesture_refractory_frames needs {GESTURES} entries (or none)");
        }
        if !(0.0..1.0).contains(&self.smoothing) {
            bail!("smoothing {} is not in [0, 1)", self.smoothing);
        }
        if let Some((g, t)) = self
            .thresholds
            .iter()
            .enumerate()
            .find(|(_, t)| !(t.is_finite() && (0.0..=1.0).contains(*t)))
        {
            bail!("thresholds: G{} is {t}, expected a score in [0, 1]", g + 1);
        }
        for (name, v) in [
            ("refractory_frames", self.refractory_frames),
            ("delay_frames", self.delay_frames),
        ]
        .into_iter()
        .chain(
            self.gesture_refractory_frames
                .iter()
                .map(|&v| ("gesture_refractory_frames", v)),
        ) {
            if v > MAX_DECISION_FRAMES {
                bail!("{name} {v}: expected 0 to {MAX_DECISION_FRAMES} frames");
            }
        }
        Ok(DeciderConfig {
            threshold: core::array::from_fn(|g| self.thresholds[g]),
            refractory_frames: self.refractory_frames,
            use_phase: self.use_phase,
            rule: core::array::from_fn(|g| self.rules[g]),
            delay_frames: self.delay_frames,
            gesture_refractory_frames: core::array::from_fn(|g| {
                self.gesture_refractory_frames.get(g).copied().unwrap_or(0)
            }),
            gesture_early_frames: core::array::from_fn(|g| {
                self.config.stroke_shift.get(g).copied().unwrap_or(0)
            }),
            smoothing: self.smoothing,
        })
    }

    /// Checks that every blob named is a plain file name inside the model folder (no path
    /// separator, no `..`, not absolute), so loading a model reads only its own folder.
    pub fn check_files(&self) -> Result<()> {
        for e in &self.nets {
            for f in [&e.f32_file, &e.q15_file] {
                let plain = !f.is_empty()
                    && !f.contains(['/', '\\', ':'])
                    && f != "."
                    && f != ".."
                    && std::path::Path::new(f.as_str()).is_relative();
                if !plain {
                    bail!("blob file {f:?} is not a file name inside the model folder");
                }
            }
        }
        Ok(())
    }

    /// One role per group of `ensemble` networks.
    pub(crate) fn roles(&self) -> Vec<Role> {
        self.nets
            .iter()
            .step_by(self.ensemble.max(1))
            .map(|n| n.role)
            .collect()
    }

    /// Checks the ensemble layout: `1 ≤ ensemble ≤ MAX_ENSEMBLE`, a whole number of groups,
    /// at most [`MAX_NETS`] roles, and one role within each group.
    pub fn check_ensemble(&self) -> Result<()> {
        let e = self.ensemble;
        if !(1..=MAX_ENSEMBLE).contains(&e) {
            bail!("ensemble {e}: expected 1 to {MAX_ENSEMBLE}");
        }
        if self.nets.is_empty() || !self.nets.len().is_multiple_of(e) {
            bail!(
                "{} networks are not a whole number of ensembles of {e}",
                self.nets.len()
            );
        }
        if self.nets.len() / e > MAX_NETS {
            bail!("{} network roles, at most {MAX_NETS}", self.nets.len() / e);
        }
        for (g, group) in self.nets.chunks(e).enumerate() {
            if group.iter().any(|n| n.role != group[0].role) {
                bail!("ensemble group {g} mixes roles");
            }
        }
        Ok(())
    }
}
