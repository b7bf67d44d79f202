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
//! | 37..39 | left, right hand's distance from the head joint, shoulder widths (goggles, change weapon) |
//! | 39 | distance between the hands, shoulder widths |
//! | 40 | hand asymmetry: distance between the left hand and the right hand mirrored about the torso's sagittal plane (features 9..15), shoulder widths (0 = both hands in mirror positions) |
//! | 41 | hand-velocity asymmetry: the same for the velocities 25..31 (0 = moving in mirror image, as in beat both; 0 after a gap) |
//!
//! The table gives positions in the frame's shoulder width, the unit a sequence is loaded in.
//! [`Sequence::in_unit`](crate::recognition::sequence::Sequence::in_unit) turns them into the person's limb lengths ([`PositionUnit`]), which
//! is what a configuration's `position_unit` asks for and what a model converts to on the way
//! in.
//!
//! Guarantees: a frame without a skeleton, with a degenerate torso, a zero shoulder width or an
//! arm whose angles are undefined is `None` (a gap, never zeros); every `Some` feature vector is
//! finite. Everything is causal: the features use only the current and the previous frame, the
//! limb lengths every frame so far.

use crate::recognition::msrc12::{Frame, JOINTS, joint};
use crate::recognition::torso::{Side, arm_in_torso, torso_axes};
use gesticam_core::kinematics::angles_from_points;
use gesticam_core::math::Vec3;
use serde::{Deserialize, Serialize};

/// The thesis's pose parameters: 4 angles per arm and the body yaw.
pub const THESIS: usize = 9;
/// All features.
pub const FULL: usize = 42;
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
    "l_hand_head",
    "r_hand_head",
    "hands_dist",
    "hands_asym",
    "hands_vasym",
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
/// Gestures a recording or a rendered scene may tag: MSRC-12's `G1`…`G12` (the recogniser's
/// [`GESTURES`], 0-based indices 0..12), then the thesis's three (`pointing`, `hello`,
/// `attention`, indices 12..15), which the scene simulator's generator makes.
pub const VOCABULARY: [&str; 15] = [
    "G1",
    "G2",
    "G3",
    "G4",
    "G5",
    "G6",
    "G7",
    "G8",
    "G9",
    "G10",
    "G11",
    "G12",
    "pointing",
    "hello",
    "attention",
];

/// The 0-based index of a gesture name of [`VOCABULARY`].
pub fn gesture_index(name: &str) -> Option<u8> {
    VOCABULARY.iter().position(|v| *v == name).map(|i| i as u8)
}

/// The name of a 0-based gesture index (`G13`… past the vocabulary, which no loader makes).
pub fn gesture_name(index: u8) -> String {
    VOCABULARY.get(usize::from(index)).map_or_else(
        || format!("G{}", u32::from(index) + 1),
        |s| (*s).to_string(),
    )
}

/// The nine arm gestures (0-based): G1, G3, G4, G5, G6, G8, G9, G10, G11.
pub const ARM_GESTURES: [usize; 9] = [0, 2, 3, 4, 5, 7, 8, 9, 10];

fn p(s: &[[f32; 3]; JOINTS], j: usize) -> Vec3 {
    Vec3::from_array(s[j])
}

/// Static features of one skeleton (no velocities): indices `0..25`, then the elbows of
/// `31..37` at `25..31` and the distances of `37..40` at `31..34`.
const STATIC: usize = 34;

/// Distance between `(f, l, u)` and the mirror image `(f, -l, u)` of `(f', l', u')` (mirrored
/// about the torso's sagittal plane): 0 when the two are mirror images of each other.
pub fn mirror_gap(a: &[f32], b: &[f32]) -> f32 {
    let d = [a[0] - b[0], a[1] + b[1], a[2] - b[2]];
    libm::sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
}

/// The static features of one skeleton (see [`STATIC`]), positions in shoulder widths, the
/// shoulder width (m) and the limb lengths ([`Limbs`]), or `None`.
fn static_features(s: &[[f32; 3]; JOINTS]) -> Option<([f32; STATIC], f32, Limbs)> {
    let mut f = [0f32; STATIC];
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
    let head = p(s, joint::HEAD);
    let (hl, hr) = (p(s, joint::HAND_L), p(s, joint::HAND_R));
    f[31] = hl.sub(head).norm() / sw;
    f[32] = hr.sub(head).norm() / sw;
    f[33] = hl.sub(hr).norm() / sw;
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
    let (arm_l, arm_l_straight) = limb(s, joint::SHOULDER_L, joint::ELBOW_L, joint::WRIST_L);
    let (arm_r, arm_r_straight) = limb(s, joint::SHOULDER_R, joint::ELBOW_R, joint::WRIST_R);
    let (leg_l, leg_l_straight) = limb(s, 12, 13, 14);
    let (leg_r, leg_r_straight) = limb(s, 16, 17, 18);
    let limbs = Limbs {
        arm: 0.5 * (arm_l + arm_r),
        arms_straight: arm_l_straight && arm_r_straight,
        leg: 0.5 * (leg_l + leg_r),
        legs_straight: leg_l_straight && leg_r_straight,
    };
    (f.iter().all(|v| v.is_finite()) && limbs.arm.is_finite() && limbs.arm > 1e-3)
        .then_some((f, sw, limbs))
}

/// The limb lengths of one skeleton (m, the mean of both sides; upper arm plus forearm, thigh
/// plus shank) and whether both limbs of a pair hang straight.
#[derive(Clone, Copy, Debug)]
struct Limbs {
    arm: f32,
    arms_straight: bool,
    leg: f32,
    legs_straight: bool,
}

/// A limb from joint `a` through `b` to `c` (shoulder, elbow, wrist or hip, knee, ankle): its
/// length, and whether it hangs straight, bent less than 25° at `b` (cos 25° = 0.9063) with
/// `c` below `b` below `a` (Kinect's `y` is up).
fn limb(s: &[[f32; 3]; JOINTS], a: usize, b: usize, c: usize) -> (f32, bool) {
    let (pa, pb, pc) = (p(s, a), p(s, b), p(s, c));
    let (u, v) = (pb.sub(pa), pc.sub(pb));
    let (nu, nv) = (u.norm(), v.norm());
    (
        nu + nv,
        u.dot(v) / (nu * nv) > 0.906_307_8 && pc.y < pb.y && pb.y < pa.y,
    )
}

/// Both arms hang straight (see [`limb`]).
#[cfg(test)]
fn hanging(s: &[[f32; 3]; JOINTS]) -> bool {
    static_features(s).is_some_and(|(_, _, l)| l.arms_straight)
}

/// A person's limb length so far: the mean over the frames where the limbs hang straight,
/// before the first such frame the mean over every frame.
#[derive(Clone, Copy, Debug, Default)]
struct RunningLength {
    all: (f64, f64),
    straight: (f64, f64),
}

impl RunningLength {
    /// Adds a frame's measurement (ignored unless a positive finite length) and returns the
    /// length so far (`None` before any measurement).
    fn add(&mut self, len: f32, straight: bool) -> Option<f32> {
        if len.is_finite() && len > 1e-3 {
            let l = f64::from(len);
            self.all = (self.all.0 + 1.0, self.all.1 + l);
            if straight {
                self.straight = (self.straight.0 + 1.0, self.straight.1 + l);
            }
        }
        let (n, sum) = if self.straight.0 > 0.0 {
            self.straight
        } else {
            self.all
        };
        (n > 0.0).then(|| (sum / n) as f32)
    }
}

/// Features of every frame of a skeleton sequence (`None` = gap), positions in shoulder
/// widths, and per frame the factors that turn those positions into limb lengths (see
/// [`PositionUnit`]; `[1, 1]` at a gap): the frame's shoulder width over the person's arm
/// length so far, and over their leg length so far (NaN before any leg was measured). A
/// limb length (upper arm plus forearm, or thigh plus shank, the mean of both sides) is
/// measured where the Kinect skeleton measures it best, on the frames so far where both limbs
/// hang straight (bent less than 25°, each joint below the one before); before the first such
/// frame it is the mean over every frame so far. Raised or forward arms are foreshortened in
/// the skeleton, so a mean over every frame would depend on the gesture being made. Causal:
/// frame `t` uses frames `≤ t`.
pub fn skeleton_features(frames: &[Frame]) -> (Vec<Option<[f32; FULL]>>, Vec<[f32; 2]>) {
    let mut out = Vec::with_capacity(frames.len());
    let mut scale = Vec::with_capacity(frames.len());
    let (mut arm, mut leg) = (RunningLength::default(), RunningLength::default());
    for fr in frames {
        let cur = fr.skeleton.as_ref().and_then(static_features);
        scale.push(cur.map_or([1.0; 2], |(_, sw, l)| {
            [
                arm.add(l.arm, l.arms_straight).map_or(f32::NAN, |u| sw / u),
                leg.add(l.leg, l.legs_straight).map_or(f32::NAN, |u| sw / u),
            ]
        }));
        out.push(cur.map(|(c, _, _)| {
            let mut f = [0f32; FULL];
            f[..25].copy_from_slice(&c[..25]);
            f[31..37].copy_from_slice(&c[25..31]);
            f[37..40].copy_from_slice(&c[31..34]);
            f
        }));
    }
    set_motion(&mut out);
    (out, scale)
}

/// Sets the hand velocities (25..31: the hands 9..15 minus the previous frame's, 0 at the
/// first frame and after a gap) and then the asymmetries ([`set_asymmetry`]) of every frame
/// from its positions. The one definition of the motion features: skeletons, unit changes and
/// resampled sequences all go through it.
pub fn set_motion(frames: &mut [Option<[f32; FULL]>]) {
    let mut prev: Option<[f32; FULL]> = None;
    for f in frames.iter_mut() {
        if let Some(f) = f.as_mut() {
            for k in 0..6 {
                f[25 + k] = prev.map_or(0.0, |p| f[9 + k] - p[9 + k]);
            }
            set_asymmetry(f);
        }
        prev = *f;
    }
}

/// The unit of the position features. The arm features are the hands and elbows relative to
/// the shoulder centre, their velocities, the hands' distances from the head and from each
/// other, and the hand asymmetries (features 9..15 and 25..42); the leg features are the hip
/// height and the ankles relative to the hip centre (18..25).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PositionUnit {
    /// Everything in the frame's own shoulder width.
    #[default]
    ShoulderWidth,
    /// The arm features in the person's arm length, measured causally on the frames where the
    /// arms hang straight (see [`skeleton_features`]), so that the arm's full reach is 1 for
    /// everyone; the leg features in the frame's shoulder width. Person to person, arm
    /// length over shoulder width ranges from 1.31 to 1.57 on MSRC-12 p01–p10.
    ArmLength,
    /// The arm features in the person's arm length and the leg features in their leg length,
    /// both measured on straight limbs: a standing hip height is about 1 for everyone.
    BodyLengths,
}

impl PositionUnit {
    /// Every unit.
    pub const ALL: [PositionUnit; 3] = [
        PositionUnit::ShoulderWidth,
        PositionUnit::ArmLength,
        PositionUnit::BodyLengths,
    ];

    /// The name in configurations and recordings.
    pub fn name(self) -> &'static str {
        match self {
            PositionUnit::ShoulderWidth => "shoulder-width",
            PositionUnit::ArmLength => "arm-length",
            PositionUnit::BodyLengths => "body-lengths",
        }
    }

    /// Parses [`PositionUnit::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|u| u.name() == s)
    }
}

/// Sets the asymmetry features 40 (hands) and 41 (hand velocities) from features 9..15 and
/// 25..31 of the same vector.
pub fn set_asymmetry(f: &mut [f32; FULL]) {
    f[40] = mirror_gap(&f[9..12], &f[12..15]);
    f[41] = mirror_gap(&f[25..28], &f[28..31]);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recognition::sequence::Sequence;
    use std::borrow::Cow;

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
        let f = skeleton_features(&frames).0;
        assert_eq!(f, vec![None, None]);
    }

    /// A person standing square to the camera, arms hanging, left and right mirror images
    /// (Kinect camera frame, metres: the subject's left at −x, up +y, 2 m away).
    fn standing() -> [[f32; 3]; JOINTS] {
        let mut s = [[0f32; 3]; JOINTS];
        let left = [
            (joint::SHOULDER_L, [-0.2, 0.5, 2.0]),
            (joint::ELBOW_L, [-0.25, 0.25, 1.95]),
            (joint::WRIST_L, [-0.26, 0.05, 1.9]),
            (joint::HAND_L, [-0.26, 0.0, 1.88]),
            (12, [-0.1, 0.0, 2.0]),
            (13, [-0.1, -0.45, 2.0]),
            (14, [-0.1, -0.9, 2.0]),
            (15, [-0.1, -0.95, 1.9]),
        ];
        for (j, [x, y, z]) in left {
            s[j] = [x, y, z];
            // the right joint of each pair is 4 indices on (arms 4→8, legs 12→16)
            s[j + 4] = [-x, y, z];
        }
        s[joint::HIP_CENTER] = [0.0, 0.0, 2.0];
        s[joint::SPINE] = [0.0, 0.2, 2.0];
        s[joint::SHOULDER_CENTER] = [0.0, 0.5, 2.0];
        s[joint::HEAD] = [0.0, 0.7, 2.0];
        s
    }

    #[test]
    fn arm_length_unit_is_measured_on_hanging_arms_and_converts_exactly() {
        // standing(): shoulder width 0.4 m, both arms hang straight, each arm
        // |(0.05, 0.25, 0.05)| + |(0.01, 0.2, 0.05)| m long
        let arm = (0.05f32 * 0.05 + 0.25 * 0.25 + 0.05 * 0.05).sqrt()
            + (0.01f32 * 0.01 + 0.2 * 0.2 + 0.05 * 0.05).sqrt();
        let still = standing();
        assert!(hanging(&still));
        // arms raised forward and foreshortened, as Kinect sees a push: not hanging, shorter
        let mut raised = still;
        for (sh, el, wr, ha) in [(4, 5, 6, 7), (8, 9, 10, 11)] {
            let s = raised[sh];
            raised[el] = [s[0], s[1], s[2] - 0.2];
            raised[wr] = [s[0], s[1], s[2] - 0.38];
            raised[ha] = [s[0], s[1], s[2] - 0.42];
        }
        assert!(!hanging(&raised));
        let seq = |poses: &[Option<[[f32; 3]; JOINTS]>]| -> Vec<Frame> {
            poses
                .iter()
                .enumerate()
                .map(|(t, s)| Frame {
                    time: t as u64,
                    skeleton: *s,
                })
                .collect()
        };
        let frames = seq(&[Some(still), Some(raised), None, Some(raised), Some(still)]);
        let (f, scale) = skeleton_features(&frames);
        assert_eq!(scale.len(), 5);
        // the unit comes from the hanging frames only: the raised ones do not shrink it
        // standing(): each leg 0.45 + 0.45 m, straight
        let leg = 0.9f32;
        for t in [0, 1, 3, 4] {
            assert!(
                (scale[t][0] - 0.4 / arm).abs() < 1e-5,
                "frame {t}: {:?}",
                scale[t]
            );
            assert!(
                (scale[t][1] - 0.4 / leg).abs() < 1e-5,
                "frame {t}: {:?}",
                scale[t]
            );
        }
        assert_eq!(scale[2], [1.0; 2], "a gap");
        // before any hanging frame: the mean over every frame so far
        let (_, early) = skeleton_features(&seq(&[Some(raised), Some(still)]));
        assert!((early[0][0] - 0.4 / 0.38).abs() < 1e-4, "{:?}", early[0]);
        assert!((early[1][0] - 0.4 / arm).abs() < 1e-5, "{:?}", early[1]);
        // no leg measured yet (legs missing): NaN, and a gap in body lengths
        let mut legless = still;
        for j in [12, 13, 14, 16, 17, 18] {
            legless[j] = still[joint::HIP_CENTER];
        }
        let (_, ls) = skeleton_features(&seq(&[Some(legless), Some(still)]));
        assert!(
            ls[0][1].is_nan() && (ls[1][1] - 0.4 / leg).abs() < 1e-5,
            "{ls:?}"
        );

        let s = Sequence {
            name: "p".into(),
            subject: 1,
            frames: f.clone(),
            tags: Vec::new(),
            unit: PositionUnit::ShoulderWidth,
            kind: Default::default(),
            body_scale: scale.clone(),
        };
        assert!(matches!(
            s.in_unit(PositionUnit::ShoulderWidth).unwrap(),
            Cow::Borrowed(_)
        ));
        let a = s.in_unit(PositionUnit::ArmLength).unwrap().into_owned();
        assert_eq!(a.unit, PositionUnit::ArmLength);
        assert!(a.frames[2].is_none(), "a gap stays a gap");
        for t in [0, 1, 3, 4] {
            let (sw, al) = (f[t].unwrap(), a.frames[t].unwrap());
            // angles, yaw, torso, legs: unchanged
            assert_eq!(sw[..9], al[..9]);
            assert_eq!(sw[15..25], al[15..25]);
            for k in (9..15).chain(31..40) {
                assert_eq!(al[k], sw[k] * scale[t][0], "frame {t} feature {k}");
            }
        }
        // in body lengths the legs change too: the standing hip height is the leg length
        let b = s.in_unit(PositionUnit::BodyLengths).unwrap().into_owned();
        let (sw0, b0) = (f[0].unwrap(), b.frames[0].unwrap());
        assert_eq!(b0[9..15], a.frames[0].unwrap()[9..15]);
        for k in 18..25 {
            assert_eq!(b0[k], sw0[k] * scale[0][1], "feature {k}");
        }
        assert!((b0[18] - 0.9 / leg).abs() < 1e-4, "hip height {}", b0[18]);
        // the lowered hand: 0.5 m below the shoulder centre, in arm lengths
        assert!((a.frames[0].unwrap()[11] + 0.5 / arm).abs() < 1e-4);
        // velocities from the converted hands, 0 after the gap
        let v = |t: usize, k: usize| a.frames[t].unwrap()[k];
        assert_eq!(v(1, 25 + 2), v(1, 9 + 2) - v(0, 9 + 2));
        assert_eq!(v(3, 25 + 2), 0.0);
        assert_eq!(v(4, 28), v(4, 12) - v(3, 12));
        assert!(v(4, 28).abs() > 0.1, "the right hand came down");
        // an arm-length sequence cannot go back, a recording without scale cannot convert
        let e = a
            .in_unit(PositionUnit::ShoulderWidth)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("p:") && e.contains("cannot be turned back"),
            "{e}"
        );
        let e = a
            .in_unit(PositionUnit::BodyLengths)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("both limb lengths") && e.contains("--unit"),
            "{e}"
        );
        let rec = Sequence {
            body_scale: Vec::new(),
            ..s.clone()
        };
        let e = rec
            .in_unit(PositionUnit::ArmLength)
            .unwrap_err()
            .to_string();
        assert!(e.contains("shoulder-width") && e.contains("--unit"), "{e}");
        for u in PositionUnit::ALL {
            assert_eq!(PositionUnit::from_name(u.name()), Some(u));
        }
        assert_eq!(PositionUnit::from_name("metres"), None);
    }

    #[test]
    fn head_distance_and_asymmetry_features() {
        let still = standing();
        let mut moved = still;
        moved[joint::HAND_L][1] += 0.1; // the left hand rises 10 cm, the right stays
        let frames: Vec<Frame> = [still, still, moved, still]
            .into_iter()
            .enumerate()
            .map(|(t, s)| Frame {
                time: t as u64,
                skeleton: Some(s),
            })
            .chain([Frame {
                time: 9,
                skeleton: None,
            }])
            .collect();
        let f = skeleton_features(&frames).0;
        assert_eq!(f.len(), 5);
        assert!(f[4].is_none(), "a gap stays a gap");
        let f: Vec<[f32; FULL]> = f[..4].iter().map(|v| v.expect("a usable pose")).collect();
        assert!(f.iter().all(|v| v.iter().all(|x| x.is_finite())));
        // hand to head: |(0.26, 0.7, 0.12)| / 0.4 shoulder widths, both hands alike
        let d = (0.26f32 * 0.26 + 0.7 * 0.7 + 0.12 * 0.12).sqrt() / 0.4;
        assert!((f[0][37] - d).abs() < 1e-4 && (f[0][38] - d).abs() < 1e-4);
        assert!((f[0][39] - 0.52 / 0.4).abs() < 1e-4, "hands {}", f[0][39]);
        // mirror images: no asymmetry, and no motion yet
        assert!(f[0][40].abs() < 1e-5 && f[1][40].abs() < 1e-5);
        assert_eq!((f[0][41], f[1][41]), (0.0, 0.0));
        // one hand up by 0.25 shoulder widths: position and velocity asymmetric by as much
        assert!((f[2][40] - 0.25).abs() < 1e-3, "asym {}", f[2][40]);
        assert!((f[2][41] - 0.25).abs() < 1e-3, "vasym {}", f[2][41]);
        assert!(
            (f[2][37] - f[0][37]).abs() > 1e-3,
            "the left hand came nearer the head"
        );
        assert!((f[3][41] - 0.25).abs() < 1e-3, "and went back");
        assert!(f[3][40].abs() < 1e-5);
    }
}
