//! A trained recogniser: its manifest (features, gate, standardisation, network roles,
//! thresholds), its networks as core blobs (f32 and int16), fitting from labelled sequences, and
//! running it causally, frame by frame, through `gesticam_core::gestures::Recognizer`.
//!
//! On disk a model is a folder: `model.json` (the [`Manifest`]), one `<role>.f32.gcnn` and one
//! `<role>.q15.gcnn` blob per network (`<role>.m<k>.…` for member `k` of an ensemble; written
//! and read only by `gesticam_core::mlp::blob`),
//! and `loss.png`. Loading checks the manifest's format version, window and layer sizes, and
//! each blob's shape, naming the file in every error.

use crate::eval::{Counts, match_events, present_macro_f1};
use crate::features::{FULL, GESTURES, PositionUnit, Sequence, THESIS};
use crate::train::{
    Curve, FeatureSet, H1, H2, I_FULL, I_THESIS, Samples, TrainConfig, WINDOW, augment,
    default_rules, fit_norm, project, role_name, train_all, training_gate, windows,
};
use anyhow::{Context, Result, anyhow, bail};
use gesticam_core::gate::GateConfig;
use gesticam_core::gestures::{
    Decider, DeciderConfig, Event, HandRule, PoseNorm, Recognizer, Role,
};
use gesticam_core::mlp::fixed::{MlpQ15, quantize};
use gesticam_core::mlp::{Mean, Mlp, Network, blob};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::Path;
use std::time::Instant;

/// Manifest format name.
pub const FORMAT: &str = "gesticam-model";
/// Manifest format version (2: `ensemble`; version 1 manifests, which have a single set, are
/// still read).
pub const VERSION: u32 = 2;
/// Most network roles in a model (the recogniser's capacity).
pub const MAX_NETS: usize = 16;
/// Most ensemble members per role.
pub const MAX_ENSEMBLE: usize = 8;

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
    /// Window length (must equal the build's [`WINDOW`]).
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
    /// Peak picking, frames (0 = off, and in older models; see
    /// `gesticam_core::gestures::DeciderConfig::peak_frames`).
    #[serde(default)]
    pub peak_frames: u32,
    /// Subjects trained on.
    pub train_subjects: Vec<u32>,
    /// Subjects used for early stopping and threshold selection.
    pub validation_subjects: Vec<u32>,
    /// The training configuration.
    pub config: TrainConfig,
    /// Wall-clock seconds of training (networks only).
    pub train_seconds: f64,
    /// Validation macro-F1 (over present gestures) at the chosen thresholds (after
    /// [`tune`]: on the tuning subjects).
    pub validation_macro_f1: f64,
    /// Subjects the decision settings were chosen on again by [`tune`] (`gesticam tune`),
    /// after training; empty when they are the training's own choice on
    /// `validation_subjects`.
    #[serde(default)]
    pub tuned_subjects: Vec<u32>,
}

/// The networks of one input size, in both formats.
pub struct NetSet<const I: usize> {
    /// f32 networks, in manifest order.
    pub f32: Vec<Mlp<I, H1, H2>>,
    /// int16 networks, in manifest order.
    pub q15: Vec<MlpQ15<I, H1, H2>>,
}

/// The networks of a model (their input size depends on the feature set).
pub enum Nets {
    /// Thesis features.
    Thesis(NetSet<I_THESIS>),
    /// All features.
    Full(NetSet<I_FULL>),
}

/// A model in memory.
pub struct Model {
    /// The manifest.
    pub manifest: Manifest,
    /// The networks.
    pub nets: Nets,
    /// Loss curves (only after training).
    pub curves: Vec<Curve>,
}

impl Manifest {
    fn norm<const F: usize>(&self) -> Result<PoseNorm<F>> {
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
            peak_frames: self.peak_frames,
        })
    }

    /// One role per group of `ensemble` networks.
    fn roles(&self) -> Vec<Role> {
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

/// Per-frame combined scores of one sequence (for threshold selection).
pub type FrameScores = Vec<Option<([f32; GESTURES], f32, f32)>>;

/// Runs one sequence through the core recogniser; returns the events and per-frame scores.
fn run_generic<const F: usize, const I: usize, N: Network<I>>(
    m: &Manifest,
    nets: &[N],
    seq: &Sequence,
    decider: DeciderConfig<GESTURES>,
    keep_scores: bool,
) -> Result<(Vec<(usize, u8)>, FrameScores)> {
    let roles = m.roles();
    let means = nets
        .chunks(m.ensemble.max(1))
        .map(Mean::new)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow!("{e}"))?;
    let mut r = Recognizer::<F, WINDOW, I, GESTURES, MAX_NETS, Mean<N>>::new(
        m.norm::<F>()?,
        m.gate,
        &means,
        &roles,
        decider,
    )
    .map_err(|e| anyhow!("recogniser: {e}"))?;
    let mut events = Vec::new();
    let mut scores = Vec::new();
    for f in &seq.frames {
        let pose = f.as_ref().map(project::<F>);
        let o = r.push(pose.as_ref());
        if let Some(e) = o.event {
            events.push((e.frame as usize, e.gesture));
        }
        if keep_scores {
            scores.push(o.scores.map(|s| (s, o.phase.0, o.phase.1)));
        }
    }
    Ok((events, scores))
}

impl Model {
    /// Runs one sequence frame by frame; `fixed` selects the int16 networks.
    pub fn run(&self, seq: &Sequence, fixed: bool) -> Result<Vec<(usize, u8)>> {
        let d = self.manifest.decider()?;
        Ok(self.run_with(seq, fixed, d, false)?.0)
    }

    /// The scores the decider sees at every frame (before its smoothing): `None` at a gap or
    /// before the window filled, else the 12 gesture scores (after the hand rules) and the
    /// preparation and retraction scores.
    pub fn scores(&self, seq: &Sequence, fixed: bool) -> Result<FrameScores> {
        let d = self.manifest.decider()?;
        Ok(self.run_with(seq, fixed, d, true)?.1)
    }

    /// `seq` with its position features in the unit the model was trained on (borrowed when
    /// they already are; thesis-feature models have no position features and take any).
    pub fn prepare<'a>(&self, seq: &'a Sequence) -> Result<Cow<'a, Sequence>> {
        prepared(seq, self.features(), self.manifest.config.position_unit)
    }

    /// [`Model::prepare`] for every sequence, owned (a sequence already in the model's unit is
    /// kept as it is).
    pub fn prepare_all(&self, seqs: Vec<Sequence>) -> Result<Vec<Sequence>> {
        seqs.into_iter()
            .map(|s| {
                let converted = match self.prepare(&s)? {
                    Cow::Owned(c) => Some(c),
                    Cow::Borrowed(_) => None,
                };
                Ok(converted.unwrap_or(s))
            })
            .collect()
    }

    /// The feature set of the networks.
    fn features(&self) -> FeatureSet {
        match self.nets {
            Nets::Thesis(_) => FeatureSet::Thesis,
            Nets::Full(_) => FeatureSet::Full,
        }
    }

    fn run_with(
        &self,
        seq: &Sequence,
        fixed: bool,
        d: DeciderConfig<GESTURES>,
        keep: bool,
    ) -> Result<(Vec<(usize, u8)>, FrameScores)> {
        let seq = &*self.prepare(seq)?;
        let m = &self.manifest;
        match (&self.nets, fixed) {
            (Nets::Thesis(n), false) => run_generic::<THESIS, I_THESIS, _>(m, &n.f32, seq, d, keep),
            (Nets::Thesis(n), true) => run_generic::<THESIS, I_THESIS, _>(m, &n.q15, seq, d, keep),
            (Nets::Full(n), false) => run_generic::<FULL, I_FULL, _>(m, &n.f32, seq, d, keep),
            (Nets::Full(n), true) => run_generic::<FULL, I_FULL, _>(m, &n.q15, seq, d, keep),
        }
    }

    /// Evaluates on sequences: pooled counts and nanoseconds per frame.
    pub fn evaluate(&self, seqs: &[Sequence], fixed: bool) -> Result<(Counts, f64)> {
        let mut c = Counts::default();
        let (mut ns, mut frames) = (0u128, 0usize);
        for s in seqs {
            // the features in the model's unit first: feature making is not the recogniser
            let s = &*self.prepare(s)?;
            let t0 = Instant::now();
            let ev = self.run(s, fixed)?;
            ns += t0.elapsed().as_nanos();
            frames += s.frames.len();
            let mut one = match_events(&ev, &s.tags);
            // instance accuracy from the same recogniser's scores: a second, untimed run, so
            // the time per frame stays the recogniser's alone (keeping the scores in the timed
            // run measured 3.8-5.2 against 3.6-4.5 µs per frame, eval of p07-p08, four runs each)
            let d = self.manifest.decider()?;
            let (_, fs) = self.run_with(s, fixed, d, true)?;
            let per: Vec<_> = fs.iter().map(|f| f.map(|(g, _, _)| g)).collect();
            one.add_instances(&per, &s.tags);
            one.frames = s.frames.len() as u64;
            c.add(&one);
        }
        Ok((c, ns as f64 / frames.max(1) as f64))
    }

    /// Network sizes: `(f32 bytes, int16 bytes)` of one network's parameters.
    pub fn bytes_per_network(&self) -> (usize, usize) {
        match self.nets {
            Nets::Thesis(_) => (
                Mlp::<I_THESIS, H1, H2>::BYTES,
                MlpQ15::<I_THESIS, H1, H2>::BYTES,
            ),
            Nets::Full(_) => (
                Mlp::<I_FULL, H1, H2>::BYTES,
                MlpQ15::<I_FULL, H1, H2>::BYTES,
            ),
        }
    }

    /// Writes the model folder.
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut buf = vec![0u8; 1 << 20];
        for (k, e) in self.manifest.nets.iter().enumerate() {
            let (a, b) = match &self.nets {
                Nets::Thesis(n) => (
                    blob::write_f32(&n.f32[k], &mut buf).map(|l| buf[..l].to_vec()),
                    blob::write_q15(&n.q15[k], &mut buf).map(|l| buf[..l].to_vec()),
                ),
                Nets::Full(n) => (
                    blob::write_f32(&n.f32[k], &mut buf).map(|l| buf[..l].to_vec()),
                    blob::write_q15(&n.q15[k], &mut buf).map(|l| buf[..l].to_vec()),
                ),
            };
            for (file, bytes) in [(&e.f32_file, a), (&e.q15_file, b)] {
                let p = dir.join(file);
                let bytes = bytes.map_err(|err| anyhow!("{}: {err}", p.display()))?;
                std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
            }
        }
        let p = dir.join("model.json");
        std::fs::write(&p, serde_json::to_string_pretty(&self.manifest)?)
            .with_context(|| format!("writing {}", p.display()))?;
        if !self.curves.is_empty() {
            crate::plot::loss_curves(&self.curves, &dir.join("loss.png"))?;
        }
        Ok(())
    }

    /// Reads a model folder.
    pub fn load(dir: &Path) -> Result<Model> {
        let p = dir.join("model.json");
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let mut raw: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a model manifest", p.display()))?;
        // A configuration field missing from a manifest takes `better`'s value, except the
        // ones whose `better` value is not the old behaviour: models from before they existed
        // were trained without them.
        if let Some(c) = raw.get_mut("config").and_then(|c| c.as_object_mut()) {
            c.entry("label_smoothing").or_insert(serde_json::json!(0.0));
            c.entry("position_unit")
                .or_insert(serde_json::to_value(PositionUnit::ShoulderWidth)?);
            c.entry("stroke_shift").or_insert(serde_json::json!([]));
        }
        let m: Manifest = serde_json::from_value(raw)
            .with_context(|| format!("{}: not a model manifest", p.display()))?;
        if m.format != FORMAT || !(1..=VERSION).contains(&m.version) {
            bail!(
                "{}: format {:?} version {}, expected {FORMAT:?} version 1 to {VERSION}",
                p.display(),
                m.format,
                m.version
            );
        }
        if m.window != WINDOW || m.hidden != [H1, H2] {
            bail!(
                "{}: window {} hidden {:?}; this build runs window {WINDOW}, hidden [{H1}, {H2}]",
                p.display(),
                m.window,
                m.hidden
            );
        }
        m.check_ensemble()
            .with_context(|| format!("{}", p.display()))?;
        m.decider().with_context(|| format!("{}", p.display()))?;
        fn read<const I: usize>(dir: &Path, m: &Manifest) -> Result<NetSet<I>> {
            let mut set = NetSet {
                f32: Vec::new(),
                q15: Vec::new(),
            };
            for e in &m.nets {
                let pf = dir.join(&e.f32_file);
                let bytes =
                    std::fs::read(&pf).with_context(|| format!("reading {}", pf.display()))?;
                let mut net = Mlp::<I, H1, H2>::ZERO;
                blob::load_f32(&bytes, &mut net)
                    .map_err(|err| anyhow!("{}: {err}", pf.display()))?;
                set.f32.push(net);
                let pq = dir.join(&e.q15_file);
                let bytes =
                    std::fs::read(&pq).with_context(|| format!("reading {}", pq.display()))?;
                let mut q = MlpQ15::<I, H1, H2>::ZERO;
                blob::load_q15(&bytes, &mut q).map_err(|err| anyhow!("{}: {err}", pq.display()))?;
                set.q15.push(q);
            }
            Ok(set)
        }
        let nets = match m.features {
            FeatureSet::Thesis => Nets::Thesis(read(dir, &m)?),
            FeatureSet::Full => Nets::Full(read(dir, &m)?),
        };
        Ok(Model {
            manifest: m,
            nets,
            curves: Vec::new(),
        })
    }
}

/// `seq` as networks on `features` with positions in `unit` read it: thesis features have no
/// positions and take any sequence; the others convert it ([`Sequence::in_unit`]), borrowed
/// when it already is in `unit`.
fn prepared(seq: &Sequence, features: FeatureSet, unit: PositionUnit) -> Result<Cow<'_, Sequence>> {
    match features {
        FeatureSet::Thesis => Ok(Cow::Borrowed(seq)),
        FeatureSet::Full => seq.in_unit(unit),
    }
}

/// [`prepared`] for a set of sequences: the slice itself when none needs converting.
fn prepared_all(
    seqs: &[Sequence],
    features: FeatureSet,
    unit: PositionUnit,
) -> Result<Cow<'_, [Sequence]>> {
    if features == FeatureSet::Thesis || seqs.iter().all(|s| s.unit == unit) {
        return Ok(Cow::Borrowed(seqs));
    }
    seqs.iter()
        .map(|s| Ok(prepared(s, features, unit)?.into_owned()))
        .collect::<Result<Vec<_>>>()
        .map(Cow::Owned)
}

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
    let ts = windows::<F, I>(&augment(fit, cfg), &norm, training_gate(cfg), cfg)?;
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
        peak_frames: 0,
        train_subjects: subjects(fit),
        validation_subjects: subjects(val),
        tuned_subjects: Vec::new(),
        config: cfg.clone(),
        train_seconds: secs,
        validation_macro_f1: 0.0,
    };
    Ok((manifest, set, curves))
}

type Trained = Vec<(Role, crate::train::TrainNet, Curve)>;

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
    let ts = windows::<F, I>(&augment(all, cfg), &norm, training_gate(cfg), cfg)?;
    let epochs: Vec<usize> = curves.iter().map(|c| c.kept_epoch + 1).collect();
    let t0 = Instant::now();
    let trained = train_all(&ts, &Samples::default(), cfg, progress, Some(&epochs));
    let secs = t0.elapsed().as_secs_f64();
    let (set, _, curves) = to_sets::<I>(trained, m.ensemble.max(1))?;
    Ok((set, curves, secs))
}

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
    };
    let mut model = Model {
        manifest,
        nets,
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
    }
    Ok(model)
}

/// Settings of the (refractory, delay, smoothing) grid whose per-gesture thresholds are refined.
const REFINE: usize = 3;

/// Chooses the refractory period, the event delay, the smoothing, the peak picking and
/// per-gesture thresholds that maximise macro-F1 on `seqs`: for each (refractory, delay,
/// smoothing, peak) of the grids, the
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
    if cfg.peak_grid.is_empty() {
        bail!("peak_grid must not be empty ([0] = no peak picking)");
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
        cfg.delay_grid.iter().flat_map(move |&d| {
            cfg.smoothing_grid
                .iter()
                .flat_map(move |&a| cfg.peak_grid.iter().map(move |&p| (r, d, a, p)))
        })
    });
    let mut common = Vec::new();
    for (r, delay, smoothing, peak_frames) in combos {
        let mut d = DeciderConfig {
            refractory_frames: r,
            delay_frames: delay,
            smoothing,
            peak_frames,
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
    model.manifest.peak_frames = best.1.peak_frames;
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
/// delay, smoothing, peak picking — on other labelled sequences, for instance a new user's own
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
