//! The decision settings of a model: thresholds, refractory periods, event delay and smoothing,
//! chosen by grid search on labelled sequences the networks were scored on once (training's
//! validation subjects, or a new user's recordings with `gesticam tune`).
//!
//! Guarantees: the search runs the networks once per sequence and replays the decider on the
//! cached scores; every setting it writes comes from the configuration's grids.

use super::{FrameScores, Model};
use crate::recognition::eval::{Counts, match_events, present_macro_f1};
use crate::recognition::features::GESTURES;
use crate::recognition::sequence::Sequence;
use crate::recognition::train::TrainConfig;
use anyhow::{Result, bail};
use gesticam_core::gestures::{Decider, DeciderConfig, Event};

/// Events of cached per-frame scores under a decider configuration.
fn decide(scores: &FrameScores, d: DeciderConfig<GESTURES>) -> Vec<(usize, u8)> {
    let mut dec = Decider::new(d);
    scores
        .iter()
        .filter_map(|s| dec.step(s.as_ref().map(|(g, p, r)| (g, *p, *r))))
        .map(|e: Event| (e.frame as usize, e.gesture))
        .collect()
}

fn val_f1(cache: &[(FrameScores, &Sequence)], d: DeciderConfig<GESTURES>) -> f64 {
    let mut c = Counts::default();
    for (s, seq) in cache {
        c.add(&match_events(&decide(s, d), &seq.tags));
    }
    present_macro_f1(&c)
}

/// Settings of the (refractory, delay, smoothing) grid whose per-gesture thresholds are refined.
const REFINE: usize = 3;

/// Chooses the refractory period, the event delay, the smoothing and per-gesture thresholds
/// that maximise macro-F1 on `seqs`: for each (refractory, delay, smoothing) of the grids, the
/// best common threshold; for the `REFINE` (3) best of those, one pass of per-gesture coordinate
/// ascent on the thresholds; on the best result, one pass over the per-gesture refractory
/// periods and one more over the thresholds.
pub fn select_thresholds(model: &mut Model, seqs: &[Sequence], cfg: &TrainConfig) -> Result<()> {
    select_for(model, seqs, cfg, &[true; GESTURES])
}

/// [`select_thresholds`] for the gestures marked in `tunable` only: every other gesture keeps
/// the model's threshold and per-gesture refractory period (sequences without a tag of a
/// gesture can only teach it to never fire).
fn select_for(
    model: &mut Model,
    seqs: &[Sequence],
    cfg: &TrainConfig,
    tunable: &[bool; GESTURES],
) -> Result<()> {
    let never = DeciderConfig {
        threshold: [f32::INFINITY; GESTURES],
        ..model.manifest.decider()?
    };
    let mut cache = Vec::new();
    for s in seqs {
        cache.push((model.run_with(s, false, never, true)?.1, s));
    }
    let base = model.manifest.decider()?;
    let grid = &cfg.threshold_grid;
    if grid.is_empty() || cfg.refractory_grid.is_empty() || cfg.delay_grid.is_empty() {
        bail!("threshold_grid, refractory_grid and delay_grid must not be empty");
    }
    if cfg.smoothing_grid.is_empty() || cfg.smoothing_grid.iter().any(|a| !(0.0..1.0).contains(a)) {
        bail!("smoothing_grid must not be empty and hold values in [0, 1)");
    }
    let per_gesture = |cur: &mut (f64, DeciderConfig<GESTURES>)| {
        for g in (0..GESTURES).filter(|&g| cfg.per_gesture_thresholds && tunable[g]) {
            let mut d = cur.1;
            for &t in grid {
                d.threshold[g] = t;
                let f = val_f1(&cache, d);
                if f > cur.0 {
                    *cur = (f, d);
                }
            }
        }
    };
    let combos = cfg.refractory_grid.iter().flat_map(|&r| {
        cfg.delay_grid
            .iter()
            .flat_map(move |&d| cfg.smoothing_grid.iter().map(move |&a| (r, d, a)))
    });
    let mut common = Vec::new();
    for (r, delay, smoothing) in combos {
        let mut d = DeciderConfig {
            refractory_frames: r,
            delay_frames: delay,
            smoothing,
            gesture_refractory_frames: core::array::from_fn(|g| {
                if tunable[g] {
                    0
                } else {
                    base.gesture_refractory_frames[g]
                }
            }),
            ..base
        };
        let mut cur = (f64::NEG_INFINITY, d);
        for &t in grid {
            d.threshold = core::array::from_fn(|g| if tunable[g] { t } else { base.threshold[g] });
            let f = val_f1(&cache, d);
            if f > cur.0 {
                cur = (f, d);
            }
        }
        common.push(cur);
    }
    // per-gesture thresholds for the REFINE best settings by their common threshold (stable
    // sort: ties keep grid order)
    common.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut best = (f64::NEG_INFINITY, base);
    for mut cur in common.into_iter().take(REFINE) {
        per_gesture(&mut cur);
        if cur.0 > best.0 {
            best = cur;
        }
    }
    if !cfg.gesture_refractory_grid.is_empty() {
        // per-gesture refractory periods on the best setting, then the thresholds once more
        for g in (0..GESTURES).filter(|&g| tunable[g]) {
            let mut d = best.1;
            for &w in &cfg.gesture_refractory_grid {
                d.gesture_refractory_frames[g] = w;
                let f = val_f1(&cache, d);
                if f > best.0 {
                    best = (f, d);
                }
            }
        }
        per_gesture(&mut best);
    }
    model.manifest.thresholds = best.1.threshold.to_vec();
    model.manifest.refractory_frames = best.1.refractory_frames;
    model.manifest.delay_frames = best.1.delay_frames;
    model.manifest.smoothing = best.1.smoothing;
    model.manifest.gesture_refractory_frames = best.1.gesture_refractory_frames.to_vec();
    model.manifest.validation_macro_f1 = best.0;
    Ok(())
}

/// What [`tune`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuned {
    /// Macro-F1 over the gestures present in the tuning sequences with the model's settings
    /// before tuning.
    pub before: f64,
    /// The same with the settings chosen on them (the grids of the model's own training
    /// configuration, searched as in training).
    pub chosen: f64,
    /// Whether the chosen settings were kept: only when they score at least `before` on the
    /// tuning sequences; otherwise the model keeps its settings.
    pub kept: bool,
}

/// Chooses a trained model's decision settings again — thresholds, refractory periods, event
/// delay, smoothing — on other labelled sequences, for instance a new user's own
/// recordings, by the search training runs on its validation subjects ([`select_thresholds`]
/// with the grids of the model's training configuration). A gesture without a tag in `seqs`
/// keeps its threshold and its refractory period. The networks are not touched. The new
/// settings are kept only when they are at least as good on `seqs` as the old ones; the
/// manifest then records `subjects` as `tuned_subjects` and their macro-F1 as
/// `validation_macro_f1`.
pub fn tune(model: &mut Model, seqs: &[Sequence], subjects: &[u32]) -> Result<Tuned> {
    let cfg = model.manifest.config.clone();
    tune_with(model, seqs, subjects, &cfg)
}

/// [`tune`] with the search's grids and switches taken from `search` instead of the model's
/// training configuration (e.g. `per_gesture_thresholds = false` for a few recordings).
pub fn tune_with(
    model: &mut Model,
    seqs: &[Sequence],
    subjects: &[u32],
    search: &TrainConfig,
) -> Result<Tuned> {
    if seqs.is_empty() {
        bail!("no sequences to tune on (subjects {subjects:?})");
    }
    if seqs.iter().all(|s| s.tags.is_empty()) {
        bail!(
            "the {} sequences to tune on hold no tags (subjects {subjects:?})",
            seqs.len()
        );
    }
    // scored by the recogniser itself before and after (the search scores cached outputs)
    let f1 = |m: &Model| -> Result<f64> {
        let mut c = Counts::default();
        for s in seqs {
            c.add(&match_events(&m.run(s, false)?, &s.tags));
        }
        Ok(present_macro_f1(&c))
    };
    let before = f1(model)?;
    let old = model.manifest.clone();
    let mut tunable = [false; GESTURES];
    for t in seqs.iter().flat_map(|s| &s.tags) {
        if let Some(x) = tunable.get_mut(t.gesture as usize) {
            *x = true;
        }
    }
    select_for(model, seqs, search, &tunable)?;
    let chosen = f1(model)?;
    model.manifest.validation_macro_f1 = chosen;
    let kept = chosen >= before;
    if kept {
        model.manifest.tuned_subjects = subjects.to_vec();
    } else {
        model.manifest = old;
    }
    Ok(Tuned {
        before,
        chosen,
        kept,
    })
}
