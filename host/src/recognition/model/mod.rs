//! A trained recogniser: its [`manifest`] (features, gate, standardisation, network roles,
//! decision settings), its networks as core blobs (f32 and int16), [`fit`](mod@fit)ting from labelled
//! sequences, the [`decide`] settings search, and running it causally, frame by frame, through
//! `gesticam_core::gestures::Recognizer`.
//!
//! On disk a model is a folder: `model.json` (the [`Manifest`]), one `<role>.f32.gcnn` and one
//! `<role>.q15.gcnn` blob per network (`<role>.m<k>.…` for member `k` of an ensemble; written
//! and read only by `gesticam_core::mlp::blob`),
//! and `loss.png`. Loading checks the manifest's format version, window and layer sizes, and
//! each blob's shape, naming the file in every error.

pub mod decide;
pub mod fit;
pub mod manifest;

pub use decide::{Tuned, select_thresholds, tune, tune_with};
pub use fit::{fit, split_validation, train_on};
pub use manifest::{FORMAT, MAX_NETS, Manifest, NetEntry, VERSION};

use crate::recognition::eval::{Counts, match_events};
use crate::recognition::features::{FULL, GESTURES, PositionUnit, THESIS};
use crate::recognition::sequence::{FeatureKind, Sequence};
use crate::recognition::train::{
    Curve, FeatureSet, H1, H2, I_CAMERA, I_FULL, I_THESIS, WINDOW, project,
};
use anyhow::{Context, Result, anyhow, bail};
use gesticam_core::gestures::{DeciderConfig, Recognizer};
use gesticam_core::mlp::fixed::MlpQ15;
use gesticam_core::mlp::{Mean, Mlp, Network, blob};
use gesticam_core::pose::CAMERA_FEATURES;
use std::borrow::Cow;
use std::path::Path;
use std::time::Instant;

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
    /// The camera feature set.
    Camera(NetSet<I_CAMERA>),
}

/// A model in memory.
pub struct Model {
    /// The manifest.
    pub manifest: Manifest,
    /// The networks.
    pub nets: Nets,
    /// Loss curves of the final networks (only after training).
    pub curves: Vec<Curve>,
    /// Loss curves of the early-stopping run, whose validation losses chose the epochs (the
    /// same as `curves` without refitting; only after training).
    pub stopping: Vec<Curve>,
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
    with_recognizer::<F, I, N, _>(m, nets, decider, |mut r| {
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
        (events, scores)
    })
}

/// The core recogniser of a manifest over `F` features, its networks averaged in ensembles
/// of `m.ensemble`, lent to `body`.
fn with_recognizer<const F: usize, const I: usize, N: Network<I>, R>(
    m: &Manifest,
    nets: &[N],
    decider: DeciderConfig<GESTURES>,
    body: impl for<'a> FnOnce(Recognizer<'a, F, WINDOW, I, GESTURES, MAX_NETS, Mean<'a, N>>) -> R,
) -> Result<R> {
    let roles = m.roles();
    let means = nets
        .chunks(m.ensemble.max(1))
        .map(Mean::new)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow!("{e}"))?;
    let r = Recognizer::new(m.norm::<F>()?, m.gate, &means, &roles, decider)
        .map_err(|e| anyhow!("recogniser: {e}"))?;
    Ok(body(r))
}

/// An event of an online run: frame, gesture (0-based), score.
pub type OnlineEvent = (usize, u8, f32);

/// A camera-feature model's f32 network.
pub type CameraNet = Mlp<I_CAMERA, H1, H2>;

/// The core recogniser of a camera-feature model, its ensembles averaged.
pub type CameraRecognizer<'a> =
    Recognizer<'a, CAMERA_FEATURES, WINDOW, I_CAMERA, GESTURES, MAX_NETS, Mean<'a, CameraNet>>;

/// The online recogniser of [`Model::online`] for `F` features.
fn online_generic<const F: usize, const I: usize, N: Network<I>, R>(
    m: &Manifest,
    nets: &[N],
    body: impl FnOnce(&mut dyn FnMut(Option<&[f32; FULL]>) -> Option<OnlineEvent>) -> R,
) -> Result<R> {
    with_recognizer::<F, I, N, _>(m, nets, m.decider()?, |mut r| {
        let mut push = |f: Option<&[f32; FULL]>| {
            let pose = f.map(project::<F>);
            r.push(pose.as_ref())
                .event
                .map(|e| (e.frame as usize, e.gesture, e.score))
        };
        body(&mut push)
    })
}

impl Model {
    /// Runs the recogniser online: `body` gets a function that takes one frame's features (in
    /// the model's feature set and unit; `None` for a frame without a pose) and returns the
    /// event due at that frame. The f32 networks run.
    pub fn online<R>(
        &self,
        body: impl FnOnce(&mut dyn FnMut(Option<&[f32; FULL]>) -> Option<OnlineEvent>) -> R,
    ) -> Result<R> {
        let m = &self.manifest;
        match &self.nets {
            Nets::Thesis(n) => online_generic::<THESIS, I_THESIS, _, R>(m, &n.f32, body),
            Nets::Full(n) => online_generic::<FULL, I_FULL, _, R>(m, &n.f32, body),
            Nets::Camera(n) => online_generic::<CAMERA_FEATURES, I_CAMERA, _, R>(m, &n.f32, body),
        }
    }

    /// The core recogniser of a camera-feature model (f32 networks), lent to `body`: what
    /// `gesticam_core::pipeline::gestures::GesturePipeline` takes. Refuses a model of another
    /// feature set.
    pub fn with_camera_recognizer<R>(
        &self,
        body: impl for<'a> FnOnce(CameraRecognizer<'a>) -> R,
    ) -> Result<R> {
        let Nets::Camera(n) = &self.nets else {
            bail!(
                "the model reads {:?} features, which no camera gives; train it with --features camera",
                self.manifest.features
            );
        };
        let m = &self.manifest;
        with_recognizer::<CAMERA_FEATURES, I_CAMERA, _, R>(m, &n.f32, m.decider()?, body)
    }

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
            Nets::Camera(_) => FeatureSet::Camera,
        }
    }

    pub(crate) fn run_with(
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
            (Nets::Camera(n), false) => {
                run_generic::<CAMERA_FEATURES, I_CAMERA, _>(m, &n.f32, seq, d, keep)
            }
            (Nets::Camera(n), true) => {
                run_generic::<CAMERA_FEATURES, I_CAMERA, _>(m, &n.q15, seq, d, keep)
            }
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

    /// The network input at every frame with a pose of `seqs` (standardised, projected to the
    /// model's `F` features, windows of the last `WINDOW` poses, no gate): the worst case the
    /// networks can be asked to score, for timing and board vectors.
    pub fn ungated_windows<const F: usize, const I: usize>(
        &self,
        seqs: &[Sequence],
    ) -> Vec<[f32; I]> {
        let m = &self.manifest;
        let norm = gesticam_core::gestures::PoseNorm::<F> {
            mean: core::array::from_fn(|k| m.norm_mean.get(k).copied().unwrap_or(0.0)),
            inv_std: core::array::from_fn(|k| m.norm_inv_std.get(k).copied().unwrap_or(1.0)),
        };
        let mut w = gesticam_core::gestures::Window::<F, WINDOW>::default();
        let mut out = Vec::new();
        for s in seqs {
            for f in s.frames.iter().flatten() {
                w.push(&norm.apply(&project::<F>(f)));
                if w.is_full() {
                    out.push(w.input::<I>());
                }
            }
        }
        out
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
            Nets::Camera(_) => (
                Mlp::<I_CAMERA, H1, H2>::BYTES,
                MlpQ15::<I_CAMERA, H1, H2>::BYTES,
            ),
        }
    }

    /// Writes the model folder.
    ///
    /// The folder is replaced whole or not at all: the model is written into a sibling
    /// folder (`<dir>.writing`) that takes `dir`'s place once every file is written, so a
    /// failed write leaves an existing model as it was. An existing `dir` must be empty or hold
    /// a model (a `model.json`); anything else is refused, never overwritten.
    pub fn save(&self, dir: &Path) -> Result<()> {
        if dir.exists() {
            let empty = std::fs::read_dir(dir)
                .with_context(|| format!("{}: cannot read the folder", dir.display()))?
                .next()
                .is_none();
            if !empty && !dir.join("model.json").is_file() {
                bail!(
                    "{} exists and holds no model (no model.json): give a new or empty folder",
                    dir.display()
                );
            }
        }
        let sibling = |what: &str| {
            let mut name = dir.file_name().unwrap_or_default().to_os_string();
            name.push(format!(".{what}"));
            dir.with_file_name(name)
        };
        let (tmp, old) = (sibling("writing"), sibling("replaced"));
        for p in [&tmp, &old] {
            if p.exists() {
                std::fs::remove_dir_all(p).with_context(|| {
                    format!("{}: cannot remove what an earlier save left", p.display())
                })?;
            }
        }
        if let Err(e) = self.write_into(&tmp) {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
        if dir.exists() {
            std::fs::rename(dir, &old)
                .with_context(|| format!("cannot move {} aside", dir.display()))?;
        }
        std::fs::rename(&tmp, dir).with_context(|| {
            format!(
                "cannot move {} to {} (the previous model is in {})",
                tmp.display(),
                dir.display(),
                old.display()
            )
        })?;
        if old.exists() {
            std::fs::remove_dir_all(&old)
                .with_context(|| format!("cannot remove {}", old.display()))?;
        }
        Ok(())
    }

    /// Writes the model's files into a new folder `dir`; the manifest written records each
    /// blob's CRC-32 (version [`VERSION`]).
    fn write_into(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let mut buf = vec![0u8; 1 << 20];
        let mut manifest = self.manifest.clone();
        manifest.version = VERSION;
        let members = manifest.ensemble.max(1);
        for (k, e) in manifest.nets.iter_mut().enumerate() {
            let id = blob::BlobId::of(e.role, (k % members) as u8);
            let (a, b) = match &self.nets {
                Nets::Thesis(n) => (
                    blob::write_f32(&n.f32[k], id, &mut buf).map(|l| buf[..l].to_vec()),
                    blob::write_q15(&n.q15[k], id, &mut buf).map(|l| buf[..l].to_vec()),
                ),
                Nets::Full(n) => (
                    blob::write_f32(&n.f32[k], id, &mut buf).map(|l| buf[..l].to_vec()),
                    blob::write_q15(&n.q15[k], id, &mut buf).map(|l| buf[..l].to_vec()),
                ),
                Nets::Camera(n) => (
                    blob::write_f32(&n.f32[k], id, &mut buf).map(|l| buf[..l].to_vec()),
                    blob::write_q15(&n.q15[k], id, &mut buf).map(|l| buf[..l].to_vec()),
                ),
            };
            let mut crcs = [0u32; 2];
            for ((file, bytes), crc) in [(&e.f32_file, a), (&e.q15_file, b)]
                .into_iter()
                .zip(&mut crcs)
            {
                let p = dir.join(file);
                let bytes = bytes.map_err(|err| anyhow!("{}: {err}", p.display()))?;
                *crc = gesticam_core::crc::crc32(&bytes);
                std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
            }
            e.f32_crc32 = Some(crcs[0]);
            e.q15_crc32 = Some(crcs[1]);
        }
        let p = dir.join("model.json");
        std::fs::write(&p, serde_json::to_string_pretty(&manifest)?)
            .with_context(|| format!("writing {}", p.display()))?;
        if !self.curves.is_empty() {
            crate::recognition::plot::loss_curves(
                &self.curves,
                &self.stopping,
                &dir.join("loss.png"),
            )?;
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
        // decision features this build no longer has: a model that used them is refused
        // rather than run differently
        let copies = raw["gate"]["interleave"].as_u64().unwrap_or(1);
        let peak = raw["peak_frames"].as_u64().unwrap_or(0);
        if copies != 1 || peak != 0 {
            bail!(
                "{}: the model runs {copies} staggered gate copies and peak picking of {peak} frames, which this build does not have (see CHANGELOG.md, 2026-12-21); train it again",
                p.display()
            );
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
        m.check_files()
            .with_context(|| format!("{}", p.display()))?;
        m.config
            .validate()
            .with_context(|| format!("{}: config", p.display()))?;
        fn read<const I: usize>(dir: &Path, m: &Manifest) -> Result<NetSet<I>> {
            let mut set = NetSet {
                f32: Vec::new(),
                q15: Vec::new(),
            };
            // From version 3 each blob's bytes must have the CRC-32 the manifest records: a
            // blob swapped with another, taken from another model, or damaged is refused.
            let checked = |p: &Path, want: Option<u32>| -> Result<Vec<u8>> {
                let bytes = std::fs::read(p).with_context(|| format!("reading {}", p.display()))?;
                if m.version >= 3 {
                    let want = want.ok_or_else(|| {
                        anyhow!("{}: model.json records no checksum for it", p.display())
                    })?;
                    let got = gesticam_core::crc::crc32(&bytes);
                    if got != want {
                        bail!(
                            "{}: CRC-32 {got:#010x}, model.json records {want:#010x} (a blob \
                             of another network or model, or damaged)",
                            p.display()
                        );
                    }
                }
                Ok(bytes)
            };
            // A blob that records its role (GCNN version 2) must hold the network the
            // manifest puts there.
            let role_checked = |p: &Path, bytes: &[u8], want: blob::BlobId| -> Result<()> {
                let id = blob::identity(bytes).map_err(|err| anyhow!("{}: {err}", p.display()))?;
                if id != blob::BlobId::UNSPECIFIED && id != want {
                    bail!(
                        "{}: holds the network of {id}, model.json puts {want} there",
                        p.display()
                    );
                }
                Ok(())
            };
            for (k, e) in m.nets.iter().enumerate() {
                let want = blob::BlobId::of(e.role, (k % m.ensemble.max(1)) as u8);
                let pf = dir.join(&e.f32_file);
                let bytes = checked(&pf, e.f32_crc32)?;
                role_checked(&pf, &bytes, want)?;
                let mut net = Mlp::<I, H1, H2>::ZERO;
                blob::load_f32(&bytes, &mut net)
                    .map_err(|err| anyhow!("{}: {err}", pf.display()))?;
                set.f32.push(net);
                let pq = dir.join(&e.q15_file);
                let bytes = checked(&pq, e.q15_crc32)?;
                role_checked(&pq, &bytes, want)?;
                let mut q = MlpQ15::<I, H1, H2>::ZERO;
                blob::load_q15(&bytes, &mut q).map_err(|err| anyhow!("{}: {err}", pq.display()))?;
                set.q15.push(q);
            }
            Ok(set)
        }
        let nets = match m.features {
            FeatureSet::Thesis => Nets::Thesis(read(dir, &m)?),
            FeatureSet::Full => Nets::Full(read(dir, &m)?),
            FeatureSet::Camera => Nets::Camera(read(dir, &m)?),
        };
        Ok(Model {
            manifest: m,
            nets,
            curves: Vec::new(),
            stopping: Vec::new(),
        })
    }
}

/// `seq` as networks on `features` with positions in `unit` read it: thesis features have no
/// positions and take any sequence; the others convert it ([`Sequence::in_unit`]), borrowed
/// when it already is in `unit`.
pub(crate) fn prepared(
    seq: &Sequence,
    features: FeatureSet,
    unit: PositionUnit,
) -> Result<Cow<'_, Sequence>> {
    match (features, seq.kind) {
        (FeatureSet::Thesis, FeatureKind::Skeleton) => Ok(Cow::Borrowed(seq)),
        (FeatureSet::Full, _) => seq.in_unit(unit),
        (FeatureSet::Camera, FeatureKind::Camera) => Ok(Cow::Borrowed(seq)),
        (FeatureSet::Camera, FeatureKind::Skeleton) => bail!(
            "{}: holds skeleton features; a camera-feature model reads only what the cameras see (load the recordings with camera features: `--features camera`)",
            seq.name
        ),
        (FeatureSet::Thesis, FeatureKind::Camera) => bail!(
            "{}: holds camera features; a thesis-feature model reads skeleton features",
            seq.name
        ),
    }
}

/// [`prepared`] for a set of sequences: the slice itself when none needs converting.
pub(crate) fn prepared_all(
    seqs: &[Sequence],
    features: FeatureSet,
    unit: PositionUnit,
) -> Result<Cow<'_, [Sequence]>> {
    if seqs
        .iter()
        .all(|s| matches!(prepared(s, features, unit), Ok(Cow::Borrowed(_))))
    {
        return Ok(Cow::Borrowed(seqs));
    }
    seqs.iter()
        .map(|s| Ok(prepared(s, features, unit)?.into_owned()))
        .collect::<Result<Vec<_>>>()
        .map(Cow::Owned)
}
