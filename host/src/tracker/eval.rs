//! The stereo tracker on video: run over a pair of streams (poses as JSON lines, pictures of
//! what it sees), and scored against the truth of rendered scenes.
//!
//! Scores ([`TrackReport`]): median 3D errors of the wrists, elbows and head (mm) and of the
//! body yaw (degrees) over the frames after each sequence's first convergence (frames with a
//! person, not dropped); `converge_frames`, the median number of frames from the person's entry
//! (the first frame with a truth skeleton) to the first converged pose; `reacquire_frames`, the
//! median number of frames from the end of a run of dropped frames until both wrists are back
//! at the sequence's usual accuracy: each within the larger of [`REACQUIRED_MM`] and its median
//! error over the scored frames before the first drop. `conditions` splits the wrist error and
//! the hands found by what the truth shows of each hand ([`Condition`]).

use super::frontend_eval::OwnedBuffers;
use super::scenes::{Scene, StereoSequence};
use crate::frontend::background::ModelKind;
use crate::synth::output::TruthFrame;
use anyhow::{Context, Result, anyhow};
use gesticam_core::arm_tracker::Pose;
use gesticam_core::camera::StereoRig;
use gesticam_core::image::YuyvFrame;
use gesticam_core::locate::Target;
use gesticam_core::math::Vec3;
use gesticam_core::pipeline::tracker::{
    StereoTracker, TrackerBuffers, TrackerOutput, TrackerParams,
};
use gesticam_core::skin::SkinModel;
use serde::Serialize;

/// A wrist within this of the truth (or within its usual error, when that is larger) counts
/// as reacquired, mm.
pub const REACQUIRED_MM: f32 = 100.0;

/// The two hands closer than this in space count as together ([`Condition::Together`]), mm.
pub const TOGETHER_MM: f32 = 200.0;

/// What the truth shows of one hand in one scored frame; a hand is scored under the first of
/// these that holds (the discriminant is its index in [`Condition::ALL`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Condition {
    /// No skin pixel of the hand shows in at least one camera (behind the body, the other arm
    /// or out of view).
    Hidden = 0,
    /// The hands are crossed: their order along the shoulder line is the reverse of the
    /// shoulders'.
    Crossed = 1,
    /// The hands are within [`TOGETHER_MM`] of each other (not crossed).
    Together = 2,
    /// None of these.
    Clear = 3,
}

impl Condition {
    /// Every condition, in the order they are tested.
    pub const ALL: [Condition; 4] = [
        Condition::Hidden,
        Condition::Crossed,
        Condition::Together,
        Condition::Clear,
    ];

    /// Its JSON key.
    pub fn key(self) -> &'static str {
        match self {
            Condition::Hidden => "hidden",
            Condition::Crossed => "crossed",
            Condition::Together => "together",
            Condition::Clear => "clear",
        }
    }

    /// The condition of hand `side` (0 left, 1 right) in a truth frame with a skeleton.
    pub fn of(tr: &TruthFrame, side: usize) -> Condition {
        let name = ["hand_left", "hand_right"][side];
        let hidden = tr.skin_regions.as_ref().is_some_and(|r| {
            [&r.left, &r.right]
                .iter()
                .any(|m| m.get(name).is_none_or(|g| g.pixels == 0))
        });
        if hidden {
            return Condition::Hidden;
        }
        let Some(j) = &tr.joints_mm else {
            return Condition::Clear;
        };
        let v = |k: &str| j.get(k).map(|a| Vec3::from_array(*a));
        if let (Some(hl), Some(hr), Some(sl), Some(sr)) = (
            v("hand_left"),
            v("hand_right"),
            v("shoulder_left"),
            v("shoulder_right"),
        ) {
            if hl.sub(hr).dot(sl.sub(sr)) < 0.0 {
                return Condition::Crossed;
            }
            if hl.sub(hr).norm() < TOGETHER_MM {
                return Condition::Together;
            }
        }
        Condition::Clear
    }
}

/// The wrist error and the hands found under one [`Condition`].
#[derive(Clone, Debug, Default, Serialize)]
pub struct ConditionReport {
    /// Hands scored under it (a frame scores two).
    pub hands: usize,
    /// Median wrist error of those hands, mm.
    pub wrist_median_mm: f64,
    /// Fraction of them located within [`FOUND_MM`].
    pub hands_found: f64,
}

/// One frame's pose as `track run` writes it (a JSON line).
#[derive(Clone, Debug, Serialize)]
pub struct PoseLine {
    /// Frame index.
    pub frame: usize,
    /// True once the filters converged.
    pub converged: bool,
    /// Body yaw, radians.
    pub yaw_rad: Option<f32>,
    /// Head, shoulders, elbows, wrists, hands (mm, world), by name as in the truth files.
    pub joints_mm: Option<std::collections::BTreeMap<String, [f32; 3]>>,
    /// The arms' angles `[θ1..θ4]`, left then right.
    pub angles_rad: Option<[[f32; 4]; 2]>,
    /// The located head and hands (mm), by name, before the arm filters.
    pub located_mm: std::collections::BTreeMap<String, [f32; 3]>,
}

/// The joints of a pose by the truth files' names.
pub fn pose_joints(p: &Pose) -> std::collections::BTreeMap<String, [f32; 3]> {
    let mut m = std::collections::BTreeMap::new();
    let mut put = |k: &str, v: Vec3| {
        m.insert(k.to_string(), v.to_array());
    };
    put("head", p.head_mm);
    put("shoulder_left", p.shoulders_mm[0]);
    put("shoulder_right", p.shoulders_mm[1]);
    put("elbow_left", p.elbows_mm[0]);
    put("elbow_right", p.elbows_mm[1]);
    put("wrist_left", p.wrists_mm[0]);
    put("wrist_right", p.wrists_mm[1]);
    put("hand_left", p.hands_mm[0]);
    put("hand_right", p.hands_mm[1]);
    m
}

/// The tracker's scores on a scene (JSON keys as `track eval --json` prints them).
#[derive(Clone, Debug, Default, Serialize)]
pub struct TrackReport {
    /// Median 3D wrist error after first convergence, mm.
    pub wrist_median_mm: f64,
    /// Median 3D elbow error, mm.
    pub elbow_median_mm: f64,
    /// Median head error, mm.
    pub head_median_mm: f64,
    /// Median body-yaw error, degrees.
    pub yaw_median_deg: f64,
    /// Median frames from the person's entry to the first convergence.
    pub converge_frames: f64,
    /// Median frames to reacquire the wrists after a run of dropped frames (NaN without
    /// drops).
    pub reacquire_frames: f64,
    /// Stereo frames run.
    pub frames: usize,
    /// Frames scored (after convergence, person present, not dropped).
    pub scored: usize,
    /// Sequences that never converged.
    pub never_converged: usize,
    /// Front end and tracker, one thread, ms per stereo frame.
    pub ms_per_stereo_frame: f64,
    /// The 90th percentile of the wrist error, mm.
    pub wrist_p90_mm: f64,
    /// Median 3D error of the located hands (the locator's output, before the arm filters)
    /// against the truth's hand centres, mm, over the frames scored where a hand was located.
    pub hand_located_median_mm: f64,
    /// Its part along the left camera's ray (depth), median of the absolute value, mm.
    pub hand_depth_median_mm: f64,
    /// Its part across the ray, median, mm.
    pub hand_across_median_mm: f64,
    /// The median of the depth part's sign-kept value (positive: located behind the truth), mm.
    pub hand_depth_bias_mm: f64,
    /// Fraction of the scored frames' hands (two per frame) that the locator put within
    /// [`FOUND_MM`] of that hand's truth: the located median alone hides the hands not found.
    pub hands_found: f64,
    /// The wrist error and hands found by what the truth shows of each hand
    /// ([`Condition::key`] → its report).
    pub conditions: std::collections::BTreeMap<&'static str, ConditionReport>,
    /// Where the located hands lie, as fractions of the scored hands (two per scored frame):
    /// [`LocatedOn::key`] → fraction; the keys sum to 1.
    pub located_on: std::collections::BTreeMap<&'static str, f64>,
}

/// Where a located hand lies against the truth: what it was taken on. The first of these
/// within [`FOUND_MM`] (own hand first), else the nearest within it, else `elsewhere`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LocatedOn {
    /// Its own hand (a hand found).
    OwnHand,
    /// Its own forearm (the elbow–wrist segment): a bare forearm's skin joined to the hand.
    OwnForearm,
    /// The other hand.
    OtherHand,
    /// The other arm's forearm.
    OtherForearm,
    /// The head.
    Head,
    /// Nothing of the person within [`FOUND_MM`] (clothes, the room).
    Elsewhere,
    /// Not located.
    Missing,
}

impl LocatedOn {
    /// Every place, in report order.
    pub const ALL: [LocatedOn; 7] = [
        LocatedOn::OwnHand,
        LocatedOn::OwnForearm,
        LocatedOn::OtherHand,
        LocatedOn::OtherForearm,
        LocatedOn::Head,
        LocatedOn::Elsewhere,
        LocatedOn::Missing,
    ];
    /// Its JSON key.
    pub const fn key(self) -> &'static str {
        match self {
            LocatedOn::OwnHand => "own_hand",
            LocatedOn::OwnForearm => "own_forearm",
            LocatedOn::OtherHand => "other_hand",
            LocatedOn::OtherForearm => "other_forearm",
            LocatedOn::Head => "head",
            LocatedOn::Elsewhere => "elsewhere",
            LocatedOn::Missing => "missing",
        }
    }

    /// Classifies the located hand `x` of arm `side` (0 left, 1 right) against the truth
    /// joints `j` (the truth files' names).
    pub fn of(x: Option<Vec3>, side: usize, j: &TruthJoints) -> LocatedOn {
        let Some(x) = x else {
            return LocatedOn::Missing;
        };
        // (hand, elbow, wrist) of the left and the right arm
        const ARMS: [[&str; 3]; 2] = [
            ["hand_left", "elbow_left", "wrist_left"],
            ["hand_right", "elbow_right", "wrist_right"],
        ];
        let (own, other) = (ARMS[side], ARMS[1 - side]);
        let at = |k: &str| j.get(k).map(|v| Vec3::from_array(*v));
        let point = |k: &str| at(k).map(|p| x.sub(p).norm());
        let forearm =
            |arm: [&str; 3]| -> Option<f32> { Some(segment_distance(x, at(arm[1])?, at(arm[2])?)) };
        if point(own[0]).is_some_and(|d| d <= FOUND_MM) {
            return LocatedOn::OwnHand;
        }
        [
            (LocatedOn::OwnForearm, forearm(own)),
            (LocatedOn::OtherHand, point(other[0])),
            (LocatedOn::OtherForearm, forearm(other)),
            (LocatedOn::Head, point("head")),
        ]
        .into_iter()
        .filter_map(|(k, d)| d.filter(|d| *d <= FOUND_MM).map(|d| (d, k)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(LocatedOn::Elsewhere, |(_, k)| k)
    }
}

/// The truth's joints of one frame, by name, mm.
pub type TruthJoints = std::collections::BTreeMap<String, [f32; 3]>;

/// Distance from `x` to the segment `a`–`b`.
fn segment_distance(x: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b.sub(a);
    let len2 = ab.dot(ab);
    let t = if len2 > 0.0 {
        (x.sub(a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    x.sub(a.add(ab.scale(t))).norm()
}

/// A located hand this close to its truth counts as found ([`TrackReport::hands_found`]), mm.
pub const FOUND_MM: f32 = 200.0;

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q) as usize]
}

/// Accumulated errors.
#[derive(Default)]
struct Errors {
    wrist: Vec<f64>,
    elbow: Vec<f64>,
    head: Vec<f64>,
    yaw: Vec<f64>,
    hand: Vec<f64>,
    hand_depth: Vec<f64>,
    hand_across: Vec<f64>,
    hand_bias: Vec<f64>,
    /// Per [`Condition`] (indexed by it, [`Condition::ALL`] order): wrist errors and hands
    /// found.
    by_condition: [(Vec<f64>, usize); 4],
    /// Scored hands per [`LocatedOn`] ([`LocatedOn::ALL`] order).
    located_on: [usize; 7],
    converge: Vec<f64>,
    reacquire: Vec<f64>,
    frames: usize,
    never: usize,
    seconds: f64,
}

fn dist(a: Vec3, b: [f32; 3]) -> f64 {
    f64::from(a.sub(Vec3::from_array(b)).norm())
}

/// Runs the tracker over one stereo stream, calling `each` with every frame's output.
pub fn run_stream<const K: usize, const C: usize, const L: usize>(
    rig: &StereoRig,
    left: &mut crate::frontend::frames::Y4mReader,
    right: &mut crate::frontend::frames::Y4mReader,
    skin: &SkinModel,
    params: &TrackerParams,
    mut each: impl FnMut(usize, &[u8], &StereoTracker<'_, K, C, L>, &TrackerOutput) -> Result<()>,
) -> Result<(usize, f64)> {
    let (w, h) = left.size();
    with_tracker::<K, C, L, _>(rig, (w, h), skin, params, |mut tr| {
        let tr = &mut tr;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let (mut t, mut seconds) = (0usize, 0.0);
        while left.next_into(&mut a)? {
            if !right.next_into(&mut b)? {
                anyhow::bail!(
                    "the right stream ends at frame {t} but the left goes on: the streams must be of one length"
                );
            }
            let t0 = std::time::Instant::now();
            let out = push_pair(tr, &a, &b, (w, h), t)?;
            seconds += t0.elapsed().as_secs_f64();
            each(t, &a, tr, &out)?;
            t += 1;
        }
        if right.next_into(&mut b)? {
            anyhow::bail!(
                "the left stream ends at frame {t} but the right goes on: the streams must be of one length"
            );
        }
        Ok((t, seconds))
    })
}

/// A fresh tracker for `rig` on frame-sized buffers of its own (`w × h`), given to `body`.
pub fn with_tracker<const K: usize, const C: usize, const L: usize, R>(
    rig: &StereoRig,
    (w, h): (u16, u16),
    skin: &SkinModel,
    params: &TrackerParams,
    body: impl FnOnce(StereoTracker<'_, K, C, L>) -> Result<R>,
) -> Result<R> {
    let (mut bl, mut br) = (
        OwnedBuffers::new::<K, C, L>(w, h),
        OwnedBuffers::new::<K, C, L>(w, h),
    );
    let mut eroded = vec![0u8; StereoTracker::<K, C, L>::eroded_len(w, h)];
    let buf = TrackerBuffers {
        left: bl.lend(),
        right: br.lend(),
        eroded: &mut eroded,
    };
    let tr = StereoTracker::<K, C, L>::new(*rig, buf, skin.clone(), params)
        .map_err(|e| anyhow!("tracker: {e}"))?;
    body(tr)
}

fn push_pair<const K: usize, const C: usize, const L: usize>(
    tr: &mut StereoTracker<'_, K, C, L>,
    a: &[u8],
    b: &[u8],
    (w, h): (u16, u16),
    t: usize,
) -> Result<TrackerOutput> {
    tr.push(&packed(a, (w, h), t)?, &packed(b, (w, h), t)?)
        .map_err(|e| anyhow!("frame {t}: {e}"))
}

/// Frame `t`'s packed YUYV bytes as a frame of `w × h` (an error names the frame).
pub fn packed(d: &[u8], (w, h): (u16, u16), t: usize) -> Result<YuyvFrame<'_>> {
    YuyvFrame::packed(d, w, h).map_err(|e| anyhow!("frame {t}: {e}"))
}

/// The tracker on stereo frames held in memory (YUYV, the rig's image size): `each` gets every
/// output; returns the seconds spent in the tracker alone.
pub fn run_stream_frames<const K: usize, const C: usize, const L: usize>(
    rig: &StereoRig,
    pairs: &[(Vec<u8>, Vec<u8>)],
    skin: &SkinModel,
    params: &TrackerParams,
    mut each: impl FnMut(&TrackerOutput),
) -> Result<f64> {
    let k = rig.left.intrinsics();
    with_tracker::<K, C, L, _>(rig, (k.width, k.height), skin, params, |mut tr| {
        let mut seconds = 0.0;
        for (t, (a, b)) in pairs.iter().enumerate() {
            let t0 = std::time::Instant::now();
            let out = push_pair(&mut tr, a, b, (k.width, k.height), t)?;
            seconds += t0.elapsed().as_secs_f64();
            each(&out);
        }
        Ok(seconds)
    })
}

fn score_sequence<const K: usize, const C: usize, const L: usize>(
    scene: &Scene,
    seq: &mut StereoSequence,
    skin: &SkinModel,
    params: &TrackerParams,
    e: &mut Errors,
) -> Result<()> {
    let truth: &[TruthFrame] = &seq.truth;
    let entry = truth.iter().position(|t| t.joints_mm.is_some());
    let mut first: Option<usize> = None;
    let mut drop_end: Option<usize> = None;
    // each wrist's errors before the first drop: its usual accuracy
    let mut before_drop: [Vec<f64>; 2] = Default::default();
    let mut usual: Option<[f64; 2]> = None;
    let name = seq.name.clone();
    let (n, secs) = run_stream::<K, C, L>(
        &scene.rig,
        &mut seq.left,
        &mut seq.right,
        skin,
        params,
        |t, _, _, out| {
            let tr = truth
                .get(t)
                .with_context(|| format!("{name}: no truth for frame {t}"))?;
            if tr.dropped {
                drop_end = Some(t + 1);
                if usual.is_none() {
                    let bar = f64::from(REACQUIRED_MM);
                    usual = Some([0, 1].map(|i| median(&mut before_drop[i]).max(bar)));
                }
                return Ok(());
            }
            let (Some(pose), Some(j)) = (out.pose, &tr.joints_mm) else {
                return Ok(());
            };
            if pose.converged && first.is_none() {
                first = Some(t);
                if let Some(en) = entry {
                    e.converge.push((t - en.min(t)) as f64);
                }
            }
            if first.is_none() {
                return Ok(());
            }
            let we = [
                dist(pose.wrists_mm[0], j["wrist_left"]),
                dist(pose.wrists_mm[1], j["wrist_right"]),
            ];
            match (drop_end, usual) {
                (Some(end), Some(bar)) if we[0] <= bar[0] && we[1] <= bar[1] => {
                    e.reacquire.push((t - end) as f64);
                    drop_end = None;
                }
                (_, None) => {
                    before_drop[0].push(we[0]);
                    before_drop[1].push(we[1]);
                }
                _ => {}
            }
            e.wrist.extend(we);
            e.elbow.push(dist(pose.elbows_mm[0], j["elbow_left"]));
            e.elbow.push(dist(pose.elbows_mm[1], j["elbow_right"]));
            e.head.push(dist(pose.head_mm, j["head"]));
            let o = scene.rig.left.centre_mm();
            for (side, (t, name)) in [
                (Target::LeftHand, "hand_left"),
                (Target::RightHand, "hand_right"),
            ]
            .into_iter()
            .enumerate()
            {
                let on = LocatedOn::of(out.located.position(t), side, j);
                e.located_on[on as usize] += 1;
                let slot = &mut e.by_condition[Condition::of(tr, side) as usize];
                slot.0.push(we[side]);
                let truth = Vec3::from_array(j[name]);
                if let Some(x) = out.located.position(t) {
                    let d = x.sub(truth);
                    let ray = truth
                        .sub(o)
                        .normalized()
                        .unwrap_or(Vec3::new(0.0, 0.0, 1.0));
                    let along = d.dot(ray);
                    e.hand.push(f64::from(d.norm()));
                    if d.norm() <= FOUND_MM {
                        slot.1 += 1;
                    }
                    e.hand_depth.push(f64::from(along.abs()));
                    e.hand_bias.push(f64::from(along));
                    e.hand_across
                        .push(f64::from(d.sub(ray.scale(along)).norm()));
                }
            }
            if let Some(y) = tr.yaw_rad {
                let d = (pose.yaw_rad - y + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
                    - std::f32::consts::PI;
                e.yaw.push(f64::from(d.abs().to_degrees()));
            }
            Ok(())
        },
    )?;
    seq.check_frames(n)?;
    if first.is_none() {
        e.never += 1;
    }
    e.frames += n;
    e.seconds += secs;
    Ok(())
}

/// Scores the tracker on every sequence of `scene`.
pub fn eval(
    scene: &Scene,
    kind: ModelKind,
    skin: &SkinModel,
    params: &TrackerParams,
    progress: bool,
) -> Result<TrackReport> {
    let mut e = Errors::default();
    let bar = if progress {
        indicatif::ProgressBar::new(scene.names.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    for name in &scene.names {
        let mut seq = scene.sequence(name)?;
        match kind {
            ModelKind::Host => score_sequence::<3, 3, 8>(scene, &mut seq, skin, params, &mut e)?,
            ModelKind::Host5 => score_sequence::<5, 3, 8>(scene, &mut seq, skin, params, &mut e)?,
            ModelKind::Board => score_sequence::<2, 1, 1>(scene, &mut seq, skin, params, &mut e)?,
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(TrackReport {
        wrist_median_mm: median(&mut e.wrist),
        wrist_p90_mm: percentile(&mut e.wrist, 0.9),
        elbow_median_mm: median(&mut e.elbow),
        head_median_mm: median(&mut e.head),
        yaw_median_deg: median(&mut e.yaw),
        converge_frames: median(&mut e.converge),
        reacquire_frames: median(&mut e.reacquire),
        frames: e.frames,
        scored: e.head.len(),
        never_converged: e.never,
        ms_per_stereo_frame: 1e3 * e.seconds / e.frames.max(1) as f64,
        hand_located_median_mm: median(&mut e.hand),
        hand_depth_median_mm: median(&mut e.hand_depth),
        hand_across_median_mm: median(&mut e.hand_across),
        hand_depth_bias_mm: median(&mut e.hand_bias),
        hands_found: e.by_condition.iter().map(|c| c.1).sum::<usize>() as f64
            / (2 * e.head.len()).max(1) as f64,
        conditions: Condition::ALL
            .iter()
            .zip(e.by_condition.iter_mut())
            .map(|(c, (w, found))| {
                let hands = w.len();
                (
                    c.key(),
                    ConditionReport {
                        hands,
                        wrist_median_mm: median(w),
                        hands_found: *found as f64 / hands.max(1) as f64,
                    },
                )
            })
            .collect(),
        located_on: LocatedOn::ALL
            .iter()
            .zip(e.located_on)
            .map(|(k, n)| (k.key(), n as f64 / (2 * e.head.len()).max(1) as f64))
            .collect(),
    })
}

/// The left frame with what the tracker sees drawn on it: hypotheses (yellow), located targets
/// (green), the projected shoulders, elbows, wrists and hands of the pose (red).
pub fn draw_pose(
    yuyv: &[u8],
    size: (usize, usize),
    rig: &StereoRig,
    out: &TrackerOutput,
    hyps: &[gesticam_core::hypotheses::Hypothesis],
) -> image::RgbImage {
    use crate::synth::output::line;
    let mut img = crate::synth::output::yuyv_to_rgb(yuyv, size.0, size.1);
    let cross = |img: &mut image::RgbImage, c: [f32; 2], r: f32, col: [u8; 3]| {
        line(img, [c[0] - r, c[1]], [c[0] + r, c[1]], col);
        line(img, [c[0], c[1] - r], [c[0], c[1] + r], col);
    };
    for h in hyps {
        cross(&mut img, [h.ellipse.cx, h.ellipse.cy], 3.0, [255, 255, 0]);
    }
    for t in out.located.targets.iter().flatten() {
        if let Some(p) = t.position_mm.and_then(|p| rig.left.project(p).ok()) {
            cross(&mut img, p, 5.0, [0, 255, 0]);
        }
    }
    if let Some(p) = &out.pose {
        let px = |v: Vec3| rig.left.project(v).ok();
        for k in 0..2 {
            let chain = [
                p.shoulders_mm[k],
                p.elbows_mm[k],
                p.wrists_mm[k],
                p.hands_mm[k],
            ];
            for w in chain.windows(2) {
                if let (Some(a), Some(b)) = (px(w[0]), px(w[1])) {
                    line(&mut img, a, b, [255, 40, 40]);
                }
            }
        }
        if let (Some(a), Some(b)) = (px(p.shoulders_mm[0]), px(p.shoulders_mm[1])) {
            line(&mut img, a, b, [255, 40, 40]);
        }
    }
    img
}

/// `gesticam track run`: poses as JSON lines into `out`, pictures into `draw`.
#[allow(clippy::too_many_arguments)]
pub fn run_to_files(
    rig: &StereoRig,
    left: &mut crate::frontend::frames::Y4mReader,
    right: &mut crate::frontend::frames::Y4mReader,
    skin: &SkinModel,
    params: &TrackerParams,
    kind: ModelKind,
    out: Option<&std::path::Path>,
    draw: Option<&std::path::Path>,
) -> Result<()> {
    use std::io::Write;
    let mut file = match out {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot create {}", p.display()))?,
        )),
        None => None,
    };
    if let Some(d) = draw {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let (w, h) = left.size();
    let mut converged_at = None;
    let mut each = |t: usize,
                    frame: &[u8],
                    hyps: &[gesticam_core::hypotheses::Hypothesis],
                    o: &TrackerOutput|
     -> Result<()> {
        if let Some(f) = file.as_mut() {
            let line = PoseLine {
                frame: t,
                converged: o.pose.is_some_and(|p| p.converged),
                yaw_rad: o.pose.map(|p| p.yaw_rad),
                joints_mm: o.pose.as_ref().map(pose_joints),
                angles_rad: o
                    .pose
                    .map(|p| [p.angles[0].theta_rad, p.angles[1].theta_rad]),
                located_mm: ["head", "hand_left", "hand_right"]
                    .iter()
                    .zip(o.located.targets)
                    .filter_map(|(n, t)| {
                        t.and_then(|t| t.position_mm)
                            .map(|p| (n.to_string(), p.to_array()))
                    })
                    .collect(),
            };
            serde_json::to_writer(&mut *f, &line)?;
            f.write_all(b"\n")?;
        }
        if converged_at.is_none() && o.pose.is_some_and(|p| p.converged) {
            converged_at = Some(t);
        }
        if let Some(d) = draw.filter(|_| t.is_multiple_of(5)) {
            let p = d.join(format!("frame{t:06}.png"));
            draw_pose(frame, (w as usize, h as usize), rig, o, hyps)
                .save(&p)
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
        Ok(())
    };
    let (n, secs) = match kind {
        ModelKind::Host => run_stream::<3, 3, 8>(rig, left, right, skin, params, |t, f, tr, o| {
            each(t, f, tr.front_ends().0.hypotheses(), o)
        })?,
        ModelKind::Host5 => {
            run_stream::<5, 3, 8>(rig, left, right, skin, params, |t, f, tr, o| {
                each(t, f, tr.front_ends().0.hypotheses(), o)
            })?
        }
        ModelKind::Board => {
            run_stream::<2, 1, 1>(rig, left, right, skin, params, |t, f, tr, o| {
                each(t, f, tr.front_ends().0.hypotheses(), o)
            })?
        }
    };
    if let Some(f) = file.as_mut() {
        f.flush()?;
    }
    println!(
        "tracked {n} stereo frames in {secs:.1} s ({:.2} ms per frame, one thread); {}",
        1e3 * secs / n.max(1) as f64,
        match converged_at {
            Some(t) => format!("converged at frame {t}"),
            None => "never converged".into(),
        }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_located_hand_is_classed_by_the_part_of_the_person_it_lies_on() {
        let mut j = TruthJoints::new();
        for (k, v) in [
            ("head", [0.0, -600.0, 2500.0]),
            ("elbow_left", [250.0, -200.0, 2500.0]),
            ("wrist_left", [250.0, 100.0, 2500.0]),
            ("hand_left", [250.0, 180.0, 2500.0]),
            ("elbow_right", [-250.0, -200.0, 2500.0]),
            ("wrist_right", [-250.0, 100.0, 2500.0]),
            ("hand_right", [-250.0, 180.0, 2500.0]),
        ] {
            j.insert(k.to_string(), v);
        }
        let of = |x: [f32; 3], side| LocatedOn::of(Some(Vec3::from_array(x)), side, &j);
        assert_eq!(of([250.0, 150.0, 2550.0], 0), LocatedOn::OwnHand);
        // mid-forearm, 330 mm from the hand: on the forearm, not found
        assert_eq!(of([250.0, -150.0, 2500.0], 0), LocatedOn::OwnForearm);
        assert_eq!(of([-250.0, 180.0, 2500.0], 0), LocatedOn::OtherHand);
        assert_eq!(of([-250.0, -150.0, 2500.0], 0), LocatedOn::OtherForearm);
        assert_eq!(of([0.0, -600.0, 2450.0], 1), LocatedOn::Head);
        assert_eq!(of([0.0, 600.0, 2500.0], 1), LocatedOn::Elsewhere);
        assert_eq!(LocatedOn::of(None, 1, &j), LocatedOn::Missing);
    }
}
