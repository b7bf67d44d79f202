//! Fitting a model: standardisation, training windows and networks on the fitting subjects,
//! early stopping and the decision settings on the validation subjects, then refitting on all
//! of them for the epochs early stopping chose.

use super::decide::select_thresholds;
use super::manifest::{FORMAT, Manifest, NetEntry, VERSION};
use super::{Model, NetSet, Nets, prepared_all};
use crate::recognition::features::{FULL, GESTURES, THESIS};
use crate::recognition::sequence::Sequence;
use crate::recognition::train::{
    Curve, FeatureSet, H1, H2, I_CAMERA, I_FULL, I_THESIS, Samples, TrainConfig, TrainNet, WINDOW,
    default_rules, fit_norm, role_name, train_all, windows,
};
use anyhow::{Result, anyhow, bail};
use gesticam_core::gestures::Role;
use gesticam_core::mlp::Mlp;
use gesticam_core::mlp::fixed::{MlpQ15, quantize};
use gesticam_core::pose::CAMERA_FEATURES;
use std::time::Instant;

/// Splits training subjects into (fit, validation): the highest-numbered
/// `cfg.validation_subjects` are held out (none when that would leave nothing to fit).
pub fn split_validation(subjects: &[u32], cfg: &TrainConfig) -> (Vec<u32>, Vec<u32>) {
    let mut s = subjects.to_vec();
    s.sort_unstable();
    let k = cfg.validation_subjects.min(s.len().saturating_sub(1));
    let val = s.split_off(s.len() - k);
    (s, val)
}

fn fit_generic<const F: usize, const I: usize>(
    fit: &[Sequence],
    val: &[Sequence],
    cfg: &TrainConfig,
    progress: bool,
) -> Result<(Manifest, NetSet<I>, Vec<Curve>)> {
    let norm = fit_norm::<F>(fit);
    let ts = windows::<F, I>(fit, &norm, cfg.gate, cfg)?;
    let vs = windows::<F, I>(val, &norm, cfg.gate, cfg)?;
    if ts.is_empty() {
        bail!("no training windows (are the sequences empty or all gaps?)");
    }
    if progress {
        eprintln!(
            "windows: {} training ({} frames), {} validation",
            ts.len(),
            fit.iter().map(|s| s.frames.len()).sum::<usize>(),
            vs.len()
        );
    }
    let t0 = Instant::now();
    let trained = train_all(&ts, &vs, cfg, progress, None);
    let secs = t0.elapsed().as_secs_f64();
    let (set, entries, curves) = to_sets::<I>(trained, cfg.ensemble.max(1))?;
    let subjects = |s: &[Sequence]| {
        let mut v: Vec<u32> = s.iter().map(|q| q.subject).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let manifest = Manifest {
        format: FORMAT.into(),
        version: VERSION,
        features: cfg.features,
        window: WINDOW,
        hidden: [H1, H2],
        gate: cfg.gate,
        ensemble: cfg.ensemble.max(1),
        norm_mean: norm.mean.to_vec(),
        norm_inv_std: norm.inv_std.to_vec(),
        nets: entries,
        thresholds: vec![0.5; GESTURES],
        refractory_frames: cfg.refractory_grid.first().copied().unwrap_or(20),
        use_phase: cfg.phase_networks,
        delay_frames: 0,
        rules: default_rules().to_vec(),
        gesture_refractory_frames: vec![0; GESTURES],
        smoothing: 0.0,
        train_subjects: subjects(fit),
        validation_subjects: subjects(val),
        tuned_subjects: Vec::new(),
        config: cfg.clone(),
        train_seconds: secs,
        validation_macro_f1: 0.0,
    };
    Ok((manifest, set, curves))
}

type Trained = Vec<(Role, TrainNet, Curve)>;

/// Core networks and manifest entries of role-major trained networks (`ensemble` per role).
fn to_sets<const I: usize>(
    trained: Trained,
    ensemble: usize,
) -> Result<(NetSet<I>, Vec<NetEntry>, Vec<Curve>)> {
    let mut set = NetSet::<I> {
        f32: Vec::new(),
        q15: Vec::new(),
    };
    let mut entries = Vec::new();
    let mut curves = Vec::new();
    for (k, (role, tn, curve)) in trained.into_iter().enumerate() {
        let mut m = Mlp::<I, H1, H2>::ZERO;
        tn.to_core(&mut m)?;
        let mut q = MlpQ15::<I, H1, H2>::ZERO;
        quantize(&m, &mut q).map_err(|e| anyhow!("quantising {}: {e}", role_name(&role)))?;
        let name = if ensemble > 1 {
            format!("{}.m{}", role_name(&role), k % ensemble)
        } else {
            role_name(&role)
        };
        entries.push(NetEntry {
            role,
            f32_file: format!("{name}.f32.gcnn"),
            q15_file: format!("{name}.q15.gcnn"),
            q15_bound: q.bound,
            f32_crc32: None,
            q15_crc32: None,
        });
        set.f32.push(m);
        set.q15.push(q);
        curves.push(curve);
    }
    Ok((set, entries, curves))
}

/// Trains the networks again on `all` sequences with the manifest's standardisation for the
/// epoch counts early stopping chose.
fn refit_generic<const F: usize, const I: usize>(
    all: &[Sequence],
    m: &Manifest,
    curves: &[Curve],
    cfg: &TrainConfig,
    progress: bool,
) -> Result<(NetSet<I>, Vec<Curve>, f64)> {
    let norm = m.norm::<F>()?;
    let ts = windows::<F, I>(all, &norm, cfg.gate, cfg)?;
    let epochs: Vec<usize> = curves.iter().map(|c| c.kept_epoch + 1).collect();
    let t0 = Instant::now();
    let trained = train_all(&ts, &Samples::default(), cfg, progress, Some(&epochs));
    let secs = t0.elapsed().as_secs_f64();
    let (set, _, curves) = to_sets::<I>(trained, m.ensemble.max(1))?;
    Ok((set, curves, secs))
}

/// Trains a model on `fit` sequences, with early stopping and threshold selection on `val`
/// (when `val` is empty, selection uses `fit`).
pub fn fit(fit: &[Sequence], val: &[Sequence], cfg: &TrainConfig, progress: bool) -> Result<Model> {
    cfg.validate()?;
    let (fit, val) = (
        prepared_all(fit, cfg.features, cfg.position_unit)?,
        prepared_all(val, cfg.features, cfg.position_unit)?,
    );
    let (fit, val) = (&fit[..], &val[..]);
    let (manifest, nets, curves) = match cfg.features {
        FeatureSet::Thesis => {
            let (m, n, c) = fit_generic::<THESIS, I_THESIS>(fit, val, cfg, progress)?;
            (m, Nets::Thesis(n), c)
        }
        FeatureSet::Full => {
            let (m, n, c) = fit_generic::<FULL, I_FULL>(fit, val, cfg, progress)?;
            (m, Nets::Full(n), c)
        }
        FeatureSet::Camera => {
            let (m, n, c) = fit_generic::<CAMERA_FEATURES, I_CAMERA>(fit, val, cfg, progress)?;
            (m, Nets::Camera(n), c)
        }
    };
    let mut model = Model {
        manifest,
        nets,
        stopping: curves.clone(),
        curves,
    };
    select_thresholds(&mut model, if val.is_empty() { fit } else { val }, cfg)?;
    if cfg.refit && !val.is_empty() {
        let all: Vec<Sequence> = fit.iter().chain(val).cloned().collect();
        let m = &model.manifest;
        let secs = match cfg.features {
            FeatureSet::Thesis => {
                let (n, c, t) =
                    refit_generic::<THESIS, I_THESIS>(&all, m, &model.curves, cfg, progress)?;
                model.nets = Nets::Thesis(n);
                model.curves = c;
                t
            }
            FeatureSet::Full => {
                let (n, c, t) =
                    refit_generic::<FULL, I_FULL>(&all, m, &model.curves, cfg, progress)?;
                model.nets = Nets::Full(n);
                model.curves = c;
                t
            }
            FeatureSet::Camera => {
                let (n, c, t) = refit_generic::<CAMERA_FEATURES, I_CAMERA>(
                    &all,
                    m,
                    &model.curves,
                    cfg,
                    progress,
                )?;
                model.nets = Nets::Camera(n);
                model.curves = c;
                t
            }
        };
        let m = &mut model.manifest;
        m.train_seconds += secs;
        m.train_subjects
            .extend(m.validation_subjects.iter().copied());
        m.train_subjects.sort_unstable();
        if let Nets::Full(n) = &model.nets {
            for (e, q) in m.nets.iter_mut().zip(&n.q15) {
                e.q15_bound = q.bound;
            }
        }
        if let Nets::Thesis(n) = &model.nets {
            for (e, q) in m.nets.iter_mut().zip(&n.q15) {
                e.q15_bound = q.bound;
            }
        }
        if let Nets::Camera(n) = &model.nets {
            for (e, q) in m.nets.iter_mut().zip(&n.q15) {
                e.q15_bound = q.bound;
            }
        }
    }
    Ok(model)
}

/// Loads the sequences of `subjects`, splits off validation subjects, and trains.
pub fn train_on(
    all: &[Sequence],
    subjects: &[u32],
    cfg: &TrainConfig,
    progress: bool,
) -> Result<Model> {
    let (fit_s, val_s) = split_validation(subjects, cfg);
    let pick = |ss: &[u32]| -> Vec<Sequence> {
        all.iter()
            .filter(|s| ss.contains(&s.subject))
            .cloned()
            .collect()
    };
    let (f, v) = (pick(&fit_s), pick(&val_s));
    if f.is_empty() {
        bail!("no training sequences for subjects {fit_s:?}");
    }
    fit(&f, &v, cfg, progress)
}
