//! Pose features of a Kinect skeleton, and the labelled sequences training and evaluation read.
//!
//! Every frame with a usable skeleton gives [`FULL`] numbers; its first [`THESIS`] are the
//! thesis's nine pose parameters:
//!
//! | index | feature |
//! |---|---|
//! | 0..4 | left arm θ1..θ4 (rad), by `gesticam_core::kinematics::angles_from_points` in the arm's base frame |
//! | 4..8 | right arm θ1..θ4 (rad), mirrored frame (same angles mean the same movement) |
//! | 8 | body yaw (rad) of the shoulder line about the vertical, 0 facing the camera |
//! | 9..15 | left, right hand relative to the shoulder centre in the torso frame `(forward, left, up)`, shoulder widths |
//! | 15..18 | torso `up` axis in the yaw-normalised camera frame `(forward, left, vertical)` (lean, bow) |
//! | 18 | hip-centre height above the lower ankle, shoulder widths (crouch) |
//! | 19..25 | left, right ankle relative to the hip centre, yaw-normalised frame, shoulder widths (kick) |
//! | 25..31 | left, right hand velocity (features 9..15 minus the previous frame's; 0 after a gap), per frame |
//! | 31..37 | left, right elbow relative to the shoulder centre in the torso frame, shoulder widths |
//!
//! Guarantees: a frame without a skeleton, with a degenerate torso, a zero shoulder width or an
//! arm whose angles are undefined is `None` (a gap, never zeros); every `Some` feature vector is
//! finite. Everything uses only the current and the previous frame (causal).

use crate::msrc12::{self, Frame, JOINTS, joint};
use crate::torso::{Side, arm_in_torso, torso_axes};
use anyhow::{Context, Result, bail};
use gesticam_core::kinematics::angles_from_points;
use gesticam_core::math::Vec3;
use std::path::{Path, PathBuf};

/// The thesis's pose parameters: 4 angles per arm and the body yaw.
pub const THESIS: usize = 9;
/// All features.
pub const FULL: usize = 37;
/// Feature names, for recordings and reports.
pub const NAMES: [&str; FULL] = [
    "l_theta1",
    "l_theta2",
    "l_theta3",
    "l_theta4",
    "r_theta1",
    "r_theta2",
    "r_theta3",
    "r_theta4",
    "yaw",
    "l_hand_fwd",
    "l_hand_left",
    "l_hand_up",
    "r_hand_fwd",
    "r_hand_left",
    "r_hand_up",
    "up_fwd",
    "up_left",
    "up_vert",
    "hip_height",
    "l_ankle_fwd",
    "l_ankle_left",
    "l_ankle_up",
    "r_ankle_fwd",
    "r_ankle_left",
    "r_ankle_up",
    "l_hand_vfwd",
    "l_hand_vleft",
    "l_hand_vup",
    "r_hand_vfwd",
    "r_hand_vleft",
    "r_hand_vup",
    "l_elbow_fwd",
    "l_elbow_left",
    "l_elbow_up",
    "r_elbow_fwd",
    "r_elbow_left",
    "r_elbow_up",
];
/// Number of MSRC-12 gestures.
pub const GESTURES: usize = 12;
/// Short names of the MSRC-12 gestures G1..G12.
pub const GESTURE_NAMES: [&str; GESTURES] = [
    "G1 start/lift arms",
    "G2 crouch",
    "G3 push right",
    "G4 goggles",
    "G5 wind it up",
    "G6 shoot",
    "G7 bow",
    "G8 throw",
    "G9 had enough",
    "G10 change weapon",
    "G11 beat both",
    "G12 kick",
];
/// The nine arm gestures (0-based): G1, G3, G4, G5, G6, G8, G9, G10, G11.
pub const ARM_GESTURES: [usize; 9] = [0, 2, 3, 4, 5, 7, 8, 9, 10];

fn p(s: &[[f32; 3]; JOINTS], j: usize) -> Vec3 {
    Vec3::from_array(s[j])
}

/// The features of one skeleton without velocities (indices `0..25`, then the elbows of
/// `31..37` at `25..31`), or `None`.
fn static_features(s: &[[f32; 3]; JOINTS]) -> Option<[f32; 31]> {
    let mut f = [0f32; 31];
    let (fwd, lat, up) = torso_axes(s)?;
    for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let arm = arm_in_torso(s, side)?;
        let a = angles_from_points(arm.elbow_mm, arm.wrist_mm).ok()?;
        f[4 * k..4 * k + 4].copy_from_slice(&a.theta_rad);
    }
    let lateral = p(s, joint::SHOULDER_L).sub(p(s, joint::SHOULDER_R));
    let sw = lateral.norm();
    if sw.is_nan() || sw <= 1e-3 {
        return None;
    }
    f[8] = libm::atan2f(lateral.z, -lateral.x);
    let sc = p(s, joint::SHOULDER_CENTER);
    for (k, h) in [joint::HAND_L, joint::HAND_R].into_iter().enumerate() {
        let d = p(s, h).sub(sc).scale(1.0 / sw);
        f[9 + 3 * k] = d.dot(fwd);
        f[10 + 3 * k] = d.dot(lat);
        f[11 + 3 * k] = d.dot(up);
    }
    for (k, e) in [joint::ELBOW_L, joint::ELBOW_R].into_iter().enumerate() {
        let d = p(s, e).sub(sc).scale(1.0 / sw);
        f[25 + 3 * k] = d.dot(fwd);
        f[26 + 3 * k] = d.dot(lat);
        f[27 + 3 * k] = d.dot(up);
    }
    // yaw-normalised camera frame: vertical = camera y, left = horizontal shoulder line
    let vert = Vec3::new(0.0, 1.0, 0.0);
    let left_h = Vec3::new(lateral.x, 0.0, lateral.z).normalized()?;
    let fwd_h = left_h.cross(vert);
    f[15] = up.dot(fwd_h);
    f[16] = up.dot(left_h);
    f[17] = up.dot(vert);
    let hip = p(s, joint::HIP_CENTER);
    let (al, ar) = (p(s, 14), p(s, 18));
    f[18] = (hip.y - al.y.min(ar.y)) / sw;
    for (k, a) in [al, ar].into_iter().enumerate() {
        let d = a.sub(hip).scale(1.0 / sw);
        f[19 + 3 * k] = d.dot(fwd_h);
        f[20 + 3 * k] = d.dot(left_h);
        f[21 + 3 * k] = d.dot(vert);
    }
    f.iter().all(|v| v.is_finite()).then_some(f)
}

/// Features of every frame of a skeleton sequence (`None` = gap).
pub fn sequence_features(frames: &[Frame]) -> Vec<Option<[f32; FULL]>> {
    let mut out = Vec::with_capacity(frames.len());
    let mut prev: Option<[f32; 31]> = None;
    for fr in frames {
        let cur = fr.skeleton.as_ref().and_then(static_features);
        out.push(cur.map(|c| {
            let mut f = [0f32; FULL];
            f[..25].copy_from_slice(&c[..25]);
            f[31..37].copy_from_slice(&c[25..31]);
            if let Some(pv) = prev {
                for k in 0..6 {
                    f[25 + k] = c[9 + k] - pv[9 + k];
                }
            }
            f
        }));
        prev = cur;
    }
    out
}

/// A ground-truth action point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TagFrame {
    /// Frame index in the sequence.
    pub frame: usize,
    /// Gesture, 0-based.
    pub gesture: u8,
}

/// One labelled sequence of pose features.
#[derive(Clone, Debug)]
pub struct Sequence {
    /// Name (file stem).
    pub name: String,
    /// Subject number (MSRC-12 `pNN`; recordings give it in their header).
    pub subject: u32,
    /// Per-frame features, `None` for gaps.
    pub frames: Vec<Option<[f32; FULL]>>,
    /// Action points.
    pub tags: Vec<TagFrame>,
}

/// The subject number of an MSRC-12 file name `..._pNN.csv[.gz]`.
pub fn subject_of(path: &Path) -> Option<u32> {
    let name = path.file_name()?.to_str()?;
    let stem = name.split('.').next()?;
    stem.rsplit('_').next()?.strip_prefix('p')?.parse().ok()
}

/// Parses a subject list such as `1-10`, `1,3,5-7`.
pub fn parse_subjects(s: &str) -> Result<Vec<u32>> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        if let Some((a, b)) = part.split_once('-') {
            let (a, b): (u32, u32) = (
                a.trim()
                    .parse()
                    .with_context(|| format!("subject range {part:?}"))?,
                b.trim()
                    .parse()
                    .with_context(|| format!("subject range {part:?}"))?,
            );
            if a > b {
                bail!("subject range {part:?} is empty");
            }
            out.extend(a..=b);
        } else {
            out.push(part.parse().with_context(|| format!("subject {part:?}"))?);
        }
    }
    out.sort_unstable();
    out.dedup();
    if out.is_empty() {
        bail!("no subjects in {s:?}");
    }
    Ok(out)
}

/// Loads one MSRC-12 sequence (skeleton file and its tagstream).
pub fn load_msrc12_sequence(csv: &Path, tags: Option<&Path>) -> Result<Sequence> {
    let frames = msrc12::load_csv(csv)?;
    let mut tf = Vec::new();
    if let Some(t) = tags {
        for tag in msrc12::load_tagstream(t)? {
            if let Some(i) = msrc12::nearest_frame(&frames, tag.time) {
                tf.push(TagFrame {
                    frame: i,
                    gesture: tag.gesture - 1,
                });
            }
        }
    }
    let name = csv
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("?")
        .trim_end_matches(".gz")
        .trim_end_matches(".csv")
        .to_string();
    Ok(Sequence {
        name,
        subject: subject_of(csv).with_context(|| format!("{}: no _pNN subject", csv.display()))?,
        frames: sequence_features(&frames),
        tags: tf,
    })
}

/// Every MSRC-12 sequence of `dir` whose subject is in `subjects`, in name order.
pub fn load_msrc12(dir: &Path, subjects: &[u32]) -> Result<Vec<Sequence>> {
    let list = msrc12::list_sequences(dir)?;
    let chosen: Vec<(PathBuf, Option<PathBuf>)> = list
        .into_iter()
        .filter(|(c, _)| subject_of(c).is_some_and(|s| subjects.contains(&s)))
        .collect();
    if chosen.is_empty() {
        bail!("{}: no sequences of subjects {subjects:?}", dir.display());
    }
    chosen
        .iter()
        .map(|(c, t)| load_msrc12_sequence(c, t.as_deref()))
        .collect()
}

/// Loads sequences from a folder: MSRC-12 skeletons if it holds `.csv`/`.csv.gz` files, else
/// gesticam recordings (`.gcrec`, see [`crate::recording`]).
pub fn load_dir(dir: &Path, subjects: &[u32]) -> Result<Vec<Sequence>> {
    if msrc12::list_sequences(dir).is_ok() {
        load_msrc12(dir, subjects)
    } else {
        crate::recording::load_dir(dir, subjects)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subjects_parse() {
        assert_eq!(parse_subjects("1-3,7").unwrap(), vec![1, 2, 3, 7]);
        assert!(parse_subjects("5-2").is_err());
        assert!(parse_subjects("x").is_err());
        assert_eq!(subject_of(Path::new("/a/P1_1_10_p06.csv.gz")), Some(6));
    }

    #[test]
    fn gaps_stay_gaps() {
        let frames = vec![
            Frame {
                time: 0,
                skeleton: None,
            },
            Frame {
                time: 1,
                skeleton: Some([[0.0; 3]; JOINTS]),
            },
        ];
        let f = sequence_features(&frames);
        assert_eq!(f, vec![None, None]);
    }
}
