//! Leave-subjects-out cross-validation: each configuration trained on all subjects but one
//! fold and evaluated on that fold, the counts pooled over the folds.
//!
//! Guarantees: a fold's test subjects are never seen by its model (neither for training,
//! early stopping nor the decision settings).

use crate::recognition::dataset::load_for;
use crate::recognition::eval::{Counts, Prf, scores};
use crate::recognition::model::train_on;
use crate::recognition::sequence::Sequence;
use crate::recognition::train::{FeatureSet, TrainConfig};
use anyhow::{Result, bail};
use serde::Serialize;
use std::path::Path;

/// One configuration's result in `gesticam cv` (one JSON object of `cv --json`): the counts
/// of every test fold pooled, then scored as `eval` scores one evaluation.
#[derive(Serialize, Clone, Debug)]
pub struct CvRow {
    /// The configuration's name (`-int16` appended for the fixed-point run of `better`).
    pub config: String,
    /// Macro-F1 over the 12 gestures, pooled.
    pub macro_f1: f64,
    /// Macro-F1 over the nine arm gestures, pooled.
    pub arms_macro_f1: f64,
    /// Micro-F1, pooled.
    pub micro_f1: f64,
    /// Instance accuracy, mean reading, pooled.
    pub instance_accuracy: f64,
    /// Instance accuracy, peak reading, pooled.
    pub instance_accuracy_peak: f64,
    /// Stray events per minute, pooled.
    pub stray_per_minute: f64,
    /// Macro-F1 of each test fold alone, in fold order.
    pub fold_macro_f1: Vec<f64>,
    /// Arms-only macro-F1 of each test fold alone.
    pub fold_arms_macro_f1: Vec<f64>,
    /// Wall-clock training seconds of each fold's model.
    pub train_seconds_per_fold: Vec<f64>,
    /// Mean recogniser time per frame over the folds, µs.
    pub us_per_frame: f64,
    /// F1 per gesture G1..G12, pooled.
    pub per_gesture_f1: Vec<f64>,
    /// Stray events per gesture, pooled.
    pub per_gesture_stray: Vec<u32>,
    /// The pooled counts per gesture (tags, events, matched, …), as `eval --json` gives them.
    pub per_gesture: Vec<Prf>,
    /// The pooled confusion matrix (`confusion[tag][nearest event]`, last column none), as in
    /// `eval --json`.
    pub confusion: Vec<Vec<u32>>,
}

/// The rows `gesticam cv` prints: every configuration, trained and evaluated on each fold of
/// `subjects` (consecutive runs of `fold_size`), read from `dir`.
pub fn cv_rows(
    dir: &Path,
    subjects: &[u32],
    fold_size: usize,
    configs: &[TrainConfig],
) -> Result<Vec<CvRow>> {
    if fold_size == 0 || subjects.len() <= fold_size {
        bail!(
            "{} subjects in folds of {fold_size}: need more subjects than --fold-size (and a fold size of at least 1)",
            subjects.len()
        );
    }
    let folds: Vec<Vec<u32>> = subjects.chunks(fold_size).map(|c| c.to_vec()).collect();
    let mut rows = Vec::new();
    // the sequences of each feature kind, read once
    let (mut skeleton, mut camera): (Option<Vec<Sequence>>, Option<Vec<Sequence>>) = (None, None);
    for cfg in configs {
        let slot = if cfg.features == FeatureSet::Camera {
            &mut camera
        } else {
            &mut skeleton
        };
        if slot.is_none() {
            *slot = Some(load_for(cfg.features, dir, subjects)?);
        }
        let seqs: &[Sequence] = slot.as_deref().unwrap_or(&[]);
        let with_fixed = cfg.name == "better";
        let mut pooled = Counts::default();
        let mut pooled_q = Counts::default();
        let (mut fold_f1, mut fold_f1_q, mut secs) = (Vec::new(), Vec::new(), Vec::new());
        let (mut fold_arms, mut fold_arms_q) = (Vec::new(), Vec::new());
        let (mut ns, mut ns_q) = (0.0, 0.0);
        for test in &folds {
            let train_s: Vec<u32> = subjects
                .iter()
                .copied()
                .filter(|s| !test.contains(s))
                .collect();
            let model = train_on(seqs, &train_s, cfg, false)?;
            secs.push(model.manifest.train_seconds);
            let test_seqs: Vec<Sequence> = seqs
                .iter()
                .filter(|s| test.contains(&s.subject))
                .cloned()
                .collect();
            let (c, t) = model.evaluate(&test_seqs, false)?;
            ns += t / folds.len() as f64;
            let sc = scores(&c);
            fold_f1.push(sc.macro_f1);
            fold_arms.push(sc.arms_macro_f1);
            pooled.add(&c);
            if with_fixed {
                let (cq, tq) = model.evaluate(&test_seqs, true)?;
                ns_q += tq / folds.len() as f64;
                let sq = scores(&cq);
                fold_f1_q.push(sq.macro_f1);
                fold_arms_q.push(sq.arms_macro_f1);
                pooled_q.add(&cq);
            }
            eprintln!(
                "{}: test subjects {test:?}: macro-F1 {:.3} (train {:.1} s)",
                cfg.name,
                fold_f1.last().copied().unwrap_or(0.0),
                secs.last().copied().unwrap_or(0.0)
            );
        }
        let mut push = |label: String, c: &Counts, f: Vec<f64>, fa: Vec<f64>, us: f64| {
            let s = scores(c);
            rows.push(CvRow {
                config: label,
                macro_f1: s.macro_f1,
                arms_macro_f1: s.arms_macro_f1,
                micro_f1: s.micro_f1,
                instance_accuracy: s.instance_accuracy,
                instance_accuracy_peak: s.instance_accuracy_peak,
                stray_per_minute: s.stray_per_minute,
                fold_macro_f1: f,
                fold_arms_macro_f1: fa,
                train_seconds_per_fold: secs.clone(),
                us_per_frame: us,
                per_gesture_f1: s.per_gesture.iter().map(|p| p.f1).collect(),
                per_gesture_stray: s.per_gesture.iter().map(|p| p.stray).collect(),
                confusion: c.confusion.iter().map(|r| r.to_vec()).collect(),
                per_gesture: s.per_gesture,
            });
        };
        push(cfg.name.clone(), &pooled, fold_f1, fold_arms, ns / 1e3);
        if with_fixed {
            push(
                format!("{}-int16", cfg.name),
                &pooled_q,
                fold_f1_q,
                fold_arms_q,
                ns_q / 1e3,
            );
        }
    }
    Ok(rows)
}
