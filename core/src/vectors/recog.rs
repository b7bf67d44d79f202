//! Vector groups of [`crate::mlp`] and [`crate::gestures`], in the board configuration: poses
//! of [`FEATURES`] numbers, windows of [`WINDOW`], networks `INPUT → 25 → 90 → 1`.
//!
//! Blobs inside an input are `u32 length` then the bytes of [`crate::mlp::blob`].
//!
//! - `mlp.f32` (20) — input: f32 blob, `n` u32, `n × INPUT` f32 windows. Output: a status byte
//!   ([`blob_error_code`]; nothing follows an error), then `n` scores (f32).
//! - `mlp.int16` (21) — input: f32 blob, int16 blob, `n`, windows. Output: status, then per
//!   window the int16 score, the f32 score and a byte that is 1 when they differ by at most the
//!   int16 network's stated bound. Host and board must agree bit for bit on all of it.
//! - `gestures` (22) — the whole recogniser on a feature sequence. Input: a format byte (0 f32,
//!   1 int16), gate (lower, upper f32; idle, min interval u32), standardisation (`FEATURES`
//!   means, `FEATURES` reciprocal deviations), decider (`GESTURES` thresholds f32, refractory
//!   u32, delay u32, use-phase u8, `GESTURES` hand-rule bytes, `GESTURES` per-gesture refractory
//!   u32, `GESTURES` per-gesture early frames u32, smoothing f32), the ensemble size `e` (u8, 1 to [`MAX_ENSEMBLE`]), `m` u32 networks
//!   each `(role kind u8, gesture u8, hand u8, blob)` — role-major: each run of `e` consecutive
//!   networks is one role's ensemble ([`crate::mlp::Mean`]) and must name one role — then `t`
//!   u32 frames each `present u8` then (if 1) `FEATURES` f32.
//!   Output: a status byte, then per frame the event byte (0 none, else gesture + 1), the gate
//!   decision byte and the `m / e` role outputs (f32; each the mean of its ensemble).

use super::{Reader, VectorError, Writer};
use crate::gate::{Decision, GateConfig};
use crate::gestures::{DeciderConfig, Hand, HandRule, PoseNorm, Recognizer, Role};
use crate::mlp::blob::{self, BlobError};
use crate::mlp::fixed::MlpQ15;
use crate::mlp::{Mean, Mlp, Network};

/// Pose features of the board configuration.
pub const FEATURES: usize = 42;
/// Window length.
pub const WINDOW: usize = 5;
/// Network input.
pub const INPUT: usize = FEATURES * WINDOW;
/// Gestures.
pub const GESTURES: usize = 12;
/// Most roles (ensembles) in one recogniser vector.
pub const MAX_NETS: usize = 16;
/// Most networks per role.
pub const MAX_ENSEMBLE: usize = 8;
/// Most networks in one recogniser vector (roles × ensemble): the 42 of a 3-member ensemble
/// over 14 roles, with room to spare.
pub const MAX_NETWORKS: usize = 48;
/// The board's f32 network.
pub type BoardNet = Mlp<INPUT, 25, 90>;
/// The board's int16 network.
pub type BoardNetQ = MlpQ15<INPUT, 25, 90>;
/// Network input over the camera feature set ([`crate::pose::CAMERA_FEATURES`] per pose).
pub const CAMERA_INPUT: usize = crate::pose::CAMERA_FEATURES * WINDOW;
/// The board's f32 network over the camera feature set (a `pipeline` vector's).
pub type CameraNet = Mlp<CAMERA_INPUT, 25, 90>;

/// A stable byte per blob error (0 is success).
pub fn blob_error_code(e: &BlobError) -> u8 {
    match e {
        BlobError::Header => 1,
        BlobError::BadMagic => 2,
        BlobError::Version { .. } => 3,
        BlobError::Format { .. } => 4,
        BlobError::Shape { .. } => 5,
        BlobError::DataLength { .. } => 6,
        BlobError::NonFinite { .. } => 7,
        BlobError::OutputFull => 8,
        BlobError::Checksum { .. } => 9,
    }
}

/// Status byte of a recogniser that cannot be built.
pub const STATUS_RECOGNIZER: u8 = 20;
/// Status byte of networks that do not form ensembles: their count is not a multiple of the
/// ensemble size, or one run of `e` networks names more than one role.
pub const STATUS_ENSEMBLE: u8 = 21;

/// Encodes a blob field.
pub fn encode_blob(w: &mut Writer<'_>, blob: &[u8]) -> Result<(), VectorError> {
    w.u32(blob.len() as u32)?;
    w.bytes(blob)
}

/// Encodes an `mlp.f32` input.
pub fn encode_f32(
    w: &mut Writer<'_>,
    blob: &[u8],
    windows: &[[f32; INPUT]],
) -> Result<(), VectorError> {
    encode_blob(w, blob)?;
    encode_windows(w, windows)
}

/// Encodes an `mlp.int16` input.
pub fn encode_q15(
    w: &mut Writer<'_>,
    f32_blob: &[u8],
    q15_blob: &[u8],
    windows: &[[f32; INPUT]],
) -> Result<(), VectorError> {
    encode_blob(w, f32_blob)?;
    encode_blob(w, q15_blob)?;
    encode_windows(w, windows)
}

fn encode_windows(w: &mut Writer<'_>, windows: &[[f32; INPUT]]) -> Result<(), VectorError> {
    w.u32(windows.len() as u32)?;
    windows.iter().try_for_each(|x| w.f32s(x))
}

/// The recogniser's settings in a `gestures` vector (or, over the camera feature set, a
/// `pipeline` vector).
#[derive(Clone, Copy, Debug)]
pub struct RecogSettings<const F: usize = FEATURES> {
    /// Run the int16 networks.
    pub fixed: bool,
    /// Gate.
    pub gate: GateConfig,
    /// Standardisation.
    pub norm: PoseNorm<F>,
    /// Decider.
    pub decider: DeciderConfig<GESTURES>,
    /// Networks per role, averaged (1: one network per role).
    pub ensemble: u8,
}

fn role_bytes(r: &Role) -> [u8; 3] {
    let hand = |h: &Hand| match h {
        Hand::Body => 0,
        Hand::Left => 1,
        Hand::Right => 2,
    };
    match r {
        Role::Gesture { gesture, hand: h } => [0, *gesture, hand(h)],
        Role::Preparation => [1, 0, 0],
        Role::Retraction => [2, 0, 0],
    }
}

/// Encodes the recogniser's part of a `gestures` or `pipeline` input: settings and networks
/// `(role, blob)` (role-major, `s.ensemble` per role).
pub fn encode_settings<const F: usize>(
    w: &mut Writer<'_>,
    s: &RecogSettings<F>,
    nets: &[(Role, &[u8])],
) -> Result<(), VectorError> {
    w.u8(u8::from(s.fixed))?;
    w.f32s(&[s.gate.lower, s.gate.upper])?;
    w.u32(s.gate.idle_frames)?;
    w.u32(s.gate.min_interval_frames)?;
    w.f32s(&s.norm.mean)?;
    w.f32s(&s.norm.inv_std)?;
    w.f32s(&s.decider.threshold)?;
    w.u32(s.decider.refractory_frames)?;
    w.u32(s.decider.delay_frames)?;
    w.u8(u8::from(s.decider.use_phase))?;
    for r in &s.decider.rule {
        w.u8(match r {
            HandRule::Either => 0,
            HandRule::Both => 1,
        })?;
    }
    for &f in &s.decider.gesture_refractory_frames {
        w.u32(f)?;
    }
    for &f in &s.decider.gesture_early_frames {
        w.u32(f)?;
    }
    w.f32s(&[s.decider.smoothing])?;
    w.u8(s.ensemble)?;
    w.u32(nets.len() as u32)?;
    for (r, b) in nets {
        w.bytes(&role_bytes(r))?;
        encode_blob(w, b)?;
    }
    Ok(())
}

/// Encodes a `gestures` input: settings, networks `(role, blob)` (role-major, `s.ensemble`
/// per role) and frames.
pub fn encode_gestures(
    w: &mut Writer<'_>,
    s: &RecogSettings,
    nets: &[(Role, &[u8])],
    frames: &[Option<[f32; FEATURES]>],
) -> Result<(), VectorError> {
    encode_settings(w, s, nets)?;
    w.u32(frames.len() as u32)?;
    for f in frames {
        match f {
            None => w.u8(0)?,
            Some(p) => {
                w.u8(1)?;
                w.f32s(p)?;
            }
        }
    }
    Ok(())
}

fn read_blob<'a>(r: &mut Reader<'a>) -> Result<&'a [u8], VectorError> {
    let n = r.u32()? as usize;
    r.bytes(n)
}

fn read_windows<'a>(r: &mut Reader<'a>) -> Result<(u32, Reader<'a>), VectorError> {
    let n = r.u32()?;
    let bytes = r.bytes(
        (n as usize)
            .checked_mul(INPUT * 4)
            .ok_or(VectorError::Truncated)?,
    )?;
    Ok((n, Reader::new(bytes)))
}

pub(super) fn compute_f32(r: &mut Reader<'_>, w: &mut Writer<'_>) -> Result<u32, VectorError> {
    let b = read_blob(r)?;
    let (n, mut xs) = read_windows(r)?;
    let mut net = BoardNet::ZERO;
    if let Err(e) = blob::load_f32(b, &mut net) {
        w.u8(blob_error_code(&e))?;
        return Ok(0);
    }
    w.u8(0)?;
    for _ in 0..n {
        let x = xs.f32s::<INPUT>()?;
        w.f32(net.score(&x))?;
    }
    Ok(n)
}

pub(super) fn compute_q15(r: &mut Reader<'_>, w: &mut Writer<'_>) -> Result<u32, VectorError> {
    let bf = read_blob(r)?;
    let bq = read_blob(r)?;
    let (n, mut xs) = read_windows(r)?;
    let mut net = BoardNet::ZERO;
    let mut q = BoardNetQ::ZERO;
    if let Err(e) = blob::load_f32(bf, &mut net).and_then(|()| blob::load_q15(bq, &mut q)) {
        w.u8(blob_error_code(&e))?;
        return Ok(0);
    }
    w.u8(0)?;
    for _ in 0..n {
        let x = xs.f32s::<INPUT>()?;
        let (a, b) = (q.score(&x), net.score(&x));
        w.f32(a)?;
        w.f32(b)?;
        w.u8(u8::from((a - b).abs() <= q.bound))?;
    }
    Ok(n)
}

pub(super) fn decision_code(d: Decision) -> u8 {
    match d {
        Decision::Emit => 0,
        Decision::Hold => 1,
        Decision::Jump => 2,
        Decision::NonFinite => 3,
        Decision::Gap => 4,
    }
}

pub(super) struct Parsed<'a, const F: usize> {
    pub(super) settings: RecogSettings<F>,
    /// The role of every network (role-major).
    roles: [Role; MAX_NETWORKS],
    pub(super) blobs: [&'a [u8]; MAX_NETWORKS],
    /// Networks.
    pub(super) count: usize,
}

impl<const F: usize> Parsed<'_, F> {
    fn ensemble(&self) -> usize {
        usize::from(self.settings.ensemble).max(1)
    }

    /// One role per ensemble, or `None` when the networks do not form ensembles.
    fn group_roles(&self) -> Option<([Role; MAX_NETS], usize)> {
        let e = self.ensemble();
        let roles = self.roles.get(..self.count)?;
        if roles.len() % e != 0 || roles.len() / e > MAX_NETS {
            return None;
        }
        let mut out = [Role::Preparation; MAX_NETS];
        for (o, g) in out.iter_mut().zip(roles.chunks_exact(e)) {
            let first = g.first()?;
            if g.iter().any(|r| r != first) {
                return None;
            }
            *o = *first;
        }
        Some((out, roles.len() / e))
    }
}

pub(super) fn parse_settings<'a, const F: usize>(
    r: &mut Reader<'a>,
) -> Result<Parsed<'a, F>, VectorError> {
    let fixed = r.u8()? != 0;
    let [lower, upper] = r.f32s::<2>()?;
    let gate = GateConfig {
        lower,
        upper,
        idle_frames: r.u32()?,
        min_interval_frames: r.u32()?,
    };
    let norm = PoseNorm {
        mean: r.f32s::<F>()?,
        inv_std: r.f32s::<F>()?,
    };
    let threshold = r.f32s::<GESTURES>()?;
    let refractory_frames = r.u32()?;
    let delay_frames = r.u32()?;
    let use_phase = r.u8()? != 0;
    let mut rule = [HandRule::Either; GESTURES];
    for x in rule.iter_mut() {
        *x = match r.u8()? {
            0 => HandRule::Either,
            1 => HandRule::Both,
            _ => return Err(VectorError::BadInput),
        };
    }
    let mut gesture_refractory_frames = [0u32; GESTURES];
    for x in gesture_refractory_frames.iter_mut() {
        *x = r.u32()?;
    }
    let mut gesture_early_frames = [0u32; GESTURES];
    for x in gesture_early_frames.iter_mut() {
        *x = r.u32()?;
    }
    let [smoothing] = r.f32s::<1>()?;
    let ensemble = r.u8()?;
    if ensemble == 0 || usize::from(ensemble) > MAX_ENSEMBLE {
        return Err(VectorError::BadInput);
    }
    let count = r.u32()? as usize;
    if count > MAX_NETWORKS {
        return Err(VectorError::BadInput);
    }
    let mut roles = [Role::Preparation; MAX_NETWORKS];
    let mut blobs: [&[u8]; MAX_NETWORKS] = [&[]; MAX_NETWORKS];
    for k in 0..count {
        let [kind, gesture, hand] = [r.u8()?, r.u8()?, r.u8()?];
        let hand = match hand {
            0 => Hand::Body,
            1 => Hand::Left,
            2 => Hand::Right,
            _ => return Err(VectorError::BadInput),
        };
        let role = match kind {
            0 => Role::Gesture { gesture, hand },
            1 => Role::Preparation,
            2 => Role::Retraction,
            _ => return Err(VectorError::BadInput),
        };
        if let (Some(rs), Some(bs)) = (roles.get_mut(k), blobs.get_mut(k)) {
            *rs = role;
            *bs = read_blob(r)?;
        }
    }
    Ok(Parsed {
        settings: RecogSettings {
            fixed,
            gate,
            norm,
            decider: DeciderConfig {
                threshold,
                refractory_frames,
                use_phase,
                rule,
                delay_frames,
                gesture_refractory_frames,
                gesture_early_frames,
                smoothing,
            },
            ensemble,
        },
        roles,
        blobs,
        count,
    })
}

/// One [`Mean`] per role over its ensemble's consecutive networks, and the roles; `None`
/// when the networks do not form ensembles of one role each.
pub(super) fn means<'n, Net, const F: usize>(
    p: &Parsed<'_, F>,
    nets: &'n [Net],
) -> Option<(
    heapless::Vec<Mean<'n, Net>, MAX_NETS>,
    [Role; MAX_NETS],
    usize,
)> {
    let (group_roles, groups) = p.group_roles()?;
    let mut means: heapless::Vec<Mean<'n, Net>, MAX_NETS> = heapless::Vec::new();
    for g in nets.chunks_exact(p.ensemble()).take(groups) {
        means.push(Mean::new(g).ok()?).ok()?;
    }
    Some((means, group_roles, groups))
}

fn run_frames<Net: Network<INPUT>>(
    p: &Parsed<'_, FEATURES>,
    nets: &[Net],
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
) -> Result<(), VectorError> {
    let s = &p.settings;
    let Some((means, group_roles, groups)) = means(p, nets) else {
        skip_frames(r)?;
        return w.u8(STATUS_ENSEMBLE);
    };
    let roles = group_roles.get(..groups).unwrap_or(&[]);
    let mut rec =
        match Recognizer::<FEATURES, WINDOW, INPUT, GESTURES, MAX_NETS, Mean<'_, Net>>::new(
            s.norm, s.gate, &means, roles, s.decider,
        ) {
            Ok(rec) => rec,
            Err(_) => {
                // consume the frames so the caller's "all input read" check holds
                skip_frames(r)?;
                return w.u8(STATUS_RECOGNIZER);
            }
        };
    w.u8(0)?;
    let t = r.u32()?;
    for _ in 0..t {
        let pose = match r.u8()? {
            0 => None,
            1 => Some(r.f32s::<FEATURES>()?),
            _ => return Err(VectorError::BadInput),
        };
        let o = rec.push(pose.as_ref());
        w.u8(o.event.map_or(0, |e| e.gesture.saturating_add(1)))?;
        w.u8(decision_code(o.decision))?;
        w.f32s(rec.outputs())?;
    }
    Ok(())
}

/// Decodes the vector's `p.count` blobs into `nets` with `load` and runs the recogniser on
/// them; a blob that does not load gives its error code as the status.
fn load_and_run<N: Network<INPUT>>(
    p: &Parsed<'_, FEATURES>,
    nets: &mut [N],
    load: fn(&[u8], &mut N) -> Result<(), BlobError>,
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
) -> Result<(), VectorError> {
    let nets = nets.get_mut(..p.count).ok_or(VectorError::WorkTooSmall)?;
    for (n, b) in nets.iter_mut().zip(&p.blobs) {
        if let Err(e) = load(b, n) {
            skip_frames(r)?;
            return w.u8(blob_error_code(&e));
        }
    }
    run_frames(p, nets, r, w)
}

fn skip_frames(r: &mut Reader<'_>) -> Result<(), VectorError> {
    let t = r.u32()?;
    for _ in 0..t {
        if r.u8()? != 0 {
            r.f32s::<FEATURES>()?;
        }
    }
    Ok(())
}

pub(super) fn compute_gestures(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut super::Work<'_>,
) -> Result<u32, VectorError> {
    let p = parse_settings::<FEATURES>(r)?;
    if p.settings.fixed {
        load_and_run(&p, work.nets_q, blob::load_q15, r, w)?;
    } else {
        load_and_run(&p, work.nets, blob::load_f32, r, w)?;
    }
    Ok(1)
}
