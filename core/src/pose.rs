//! Pose output (thesis ch. 5): what the tracker sees of a person, as the feature vector the
//! gesture networks read — computed by one function, whether the pose comes from the stereo
//! tracker or from a skeleton mapped through the same body model.
//!
//! [`CAMERA_FEATURES`] numbers per frame:
//!
//! | index | feature |
//! |---|---|
//! | 0..4, 4..8 | left, right arm θ1..θ4 (rad), in the arm frames of the body model's shoulders |
//! | 8 | body yaw (rad) |
//! | 9..15 | left, right hand relative to the head in the body frame `(forward, left, up)`, in arm lengths |
//! | 15..21 | left, right hand relative to its model shoulder in the body frame, arm lengths |
//! | 21 | the head's height above the floor over the person's standing height (1 standing, lower crouching or bowing) |
//! | 22..28 | velocities of 9..15, arm lengths per frame (0 at the first frame and after a gap) |
//! | 28 | velocity of 21 per frame |
//! | 29 | distance between the hands, arm lengths |
//! | 30 | hand asymmetry: the left hand against the right one mirrored about the body's sagittal plane (9..15) |
//! | 31 | the same for the velocities (22..28) |
//! | 32..38 | left, right elbow relative to the head in the body frame, arm lengths: the forward kinematics of the arm's angles from its model shoulder |
//! | 38, 39 | left, right hand's distance from the head, arm lengths |
//!
//! An arm length is the body model's upper arm, forearm and hand together; the standing
//! height is the mean head height of the frames so far (the tracker's body model). The first
//! 9 features are the thesis's pose parameters.
//!
//! Guarantees: [`PoseFeatures::push`] is causal (frame `t` uses frames `≤ t`) and returns
//! `None` for a pose with a non-finite value, never a NaN feature.

use crate::body::{Body, BodyFrame, BodyRatios, Side};
use crate::kinematics::{ArmAngles, angles_from_points, forward};
use crate::math::Vec3;

/// Features per frame of the camera feature set.
pub const CAMERA_FEATURES: usize = 40;

/// Names of the camera features, for recordings and reports.
pub const CAMERA_NAMES: [&str; CAMERA_FEATURES] = [
    "l_theta1",
    "l_theta2",
    "l_theta3",
    "l_theta4",
    "r_theta1",
    "r_theta2",
    "r_theta3",
    "r_theta4",
    "yaw",
    "l_hand_head_fwd",
    "l_hand_head_left",
    "l_hand_head_up",
    "r_hand_head_fwd",
    "r_hand_head_left",
    "r_hand_head_up",
    "l_hand_sh_fwd",
    "l_hand_sh_left",
    "l_hand_sh_up",
    "r_hand_sh_fwd",
    "r_hand_sh_left",
    "r_hand_sh_up",
    "head_height",
    "l_hand_vfwd",
    "l_hand_vleft",
    "l_hand_vup",
    "r_hand_vfwd",
    "r_hand_vleft",
    "r_hand_vup",
    "head_vheight",
    "hands_dist",
    "hands_asym",
    "hands_vasym",
    "l_elbow_head_fwd",
    "l_elbow_head_left",
    "l_elbow_head_up",
    "r_elbow_head_fwd",
    "r_elbow_head_left",
    "r_elbow_head_up",
    "l_hand_head",
    "r_hand_head",
];

/// What the cameras can see of a person in one frame (world frame of the rig, mm).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct CameraPose {
    /// The head's centre.
    pub head_mm: Vec3,
    /// The body's yaw.
    pub yaw_rad: f32,
    /// The arms' angles, left then right.
    pub angles: [ArmAngles; 2],
    /// The hands' centres, left then right.
    pub hands_mm: [Vec3; 2],
}

impl CameraPose {
    /// The pose of a skeleton's joints (head, shoulders, elbows, wrists, hands; left first)
    /// seen through `body`: the yaw of the shoulder line, the arms' angles by the inverse
    /// kinematics of the elbows and wrists from the body model's shoulders (as the tracker's
    /// angles are). `None` when an arm's angles are undefined.
    pub fn from_joints(
        body: &Body,
        head: Vec3,
        shoulders: [Vec3; 2],
        elbows: [Vec3; 2],
        wrists: [Vec3; 2],
        hands: [Vec3; 2],
    ) -> Option<CameraPose> {
        let yaw = BodyFrame::yaw_of_shoulders(shoulders[0], shoulders[1]);
        let f = BodyFrame::new(yaw);
        let model = body.shoulders(head, yaw);
        let mut angles = [ArmAngles::default(); 2];
        for (k, side) in Side::BOTH.into_iter().enumerate() {
            let e = f.to_arm(side, model[k], elbows[k]);
            let w = f.to_arm(side, model[k], wrists[k]);
            angles[k] = angles_from_points(e, w).ok()?;
        }
        Some(CameraPose {
            head_mm: head,
            yaw_rad: yaw,
            angles,
            hands_mm: hands,
        })
    }

    fn is_finite(&self) -> bool {
        self.head_mm.is_finite()
            && self.yaw_rad.is_finite()
            && self.hands_mm.iter().all(|h| h.is_finite())
            && self
                .angles
                .iter()
                .all(|a| a.theta_rad.iter().all(|x| x.is_finite()))
    }
}

fn mirror_gap(a: &[f32], b: &[f32]) -> f32 {
    let d = [a[0] - b[0], a[1] + b[1], a[2] - b[2]];
    libm::sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
}

/// The causal feature maker: the standing height so far and the previous frame's features.
#[derive(Clone, Debug)]
pub struct PoseFeatures {
    ratios: BodyRatios,
    floor_y_mm: f32,
    heights: (f64, u32),
    prev: Option<[f32; CAMERA_FEATURES]>,
}

impl PoseFeatures {
    /// Features for a person on a floor at world `y = floor_y_mm` (the rig's height above the
    /// floor), with body proportions `ratios`.
    pub fn new(floor_y_mm: f32, ratios: BodyRatios) -> PoseFeatures {
        PoseFeatures {
            ratios,
            floor_y_mm,
            heights: (0.0, 0),
            prev: None,
        }
    }

    /// Forgets the person (the next pose starts a new one).
    pub fn reset(&mut self) {
        self.heights = (0.0, 0);
        self.prev = None;
    }

    /// A frame without a pose: the velocities restart after it.
    pub fn gap(&mut self) {
        self.prev = None;
    }

    /// The body model so far, if any frame had a head.
    pub fn body(&self) -> Option<Body> {
        (self.heights.1 > 0)
            .then(|| {
                Body::from_head_height(
                    (self.heights.0 / f64::from(self.heights.1)) as f32,
                    &self.ratios,
                )
                .ok()
            })
            .flatten()
    }

    /// Adds a frame's head height to the standing height (the tracker's body model does the
    /// same); call before [`PoseFeatures::push`] when the pose came from joints.
    pub fn observe_head(&mut self, head: Vec3) {
        let h = self.floor_y_mm - head.y;
        if h.is_finite() && h > 300.0 {
            self.heights = (self.heights.0 + f64::from(h), self.heights.1 + 1);
        }
    }

    /// One tracked frame (see `pipeline::tracker::TrackerOutput::camera_pose`): its head
    /// joins the standing height and its features are made; `None` (no pose) is a gap.
    pub fn push_tracked(&mut self, pose: Option<&CameraPose>) -> Option<[f32; CAMERA_FEATURES]> {
        let Some(pose) = pose else {
            self.gap();
            return None;
        };
        self.observe_head(pose.head_mm);
        self.push(pose)
    }

    /// The features of one frame's pose; `None` (a gap) for a non-finite pose or before the
    /// body is known.
    pub fn push(&mut self, pose: &CameraPose) -> Option<[f32; CAMERA_FEATURES]> {
        if !pose.is_finite() {
            self.prev = None;
            return None;
        }
        let Some(body) = self.body() else {
            self.prev = None;
            return None;
        };
        let unit = 1.0 / body.reach_mm();
        let f = BodyFrame::new(pose.yaw_rad);
        let shoulders = body.shoulders(pose.head_mm, pose.yaw_rad);
        let local = |d: Vec3| {
            [
                d.dot(f.forward) * unit,
                d.dot(f.left) * unit,
                d.dot(f.up) * unit,
            ]
        };
        let mut x = [0f32; CAMERA_FEATURES];
        x[..4].copy_from_slice(&pose.angles[0].theta_rad);
        x[4..8].copy_from_slice(&pose.angles[1].theta_rad);
        x[8] = pose.yaw_rad;
        for k in 0..2 {
            x[9 + 3 * k..12 + 3 * k].copy_from_slice(&local(pose.hands_mm[k].sub(pose.head_mm)));
            x[15 + 3 * k..18 + 3 * k].copy_from_slice(&local(pose.hands_mm[k].sub(shoulders[k])));
        }
        x[21] = (self.floor_y_mm - pose.head_mm.y) / body.head_height_mm;
        if let Some(p) = self.prev {
            for k in 0..6 {
                x[22 + k] = x[9 + k] - p[9 + k];
            }
            x[28] = x[21] - p[21];
        }
        for (k, side) in Side::BOTH.into_iter().enumerate() {
            let e = forward(&body.arm, &pose.angles[k]).elbow_mm;
            let elbow = f.from_arm(side, shoulders[k], e);
            x[32 + 3 * k..35 + 3 * k].copy_from_slice(&local(elbow.sub(pose.head_mm)));
            x[38 + k] = pose.hands_mm[k].sub(pose.head_mm).norm() * unit;
        }
        let (l, r) = (pose.hands_mm[0], pose.hands_mm[1]);
        x[29] = l.sub(r).norm() * unit;
        x[30] = mirror_gap(&x[9..12], &x[12..15]);
        x[31] = mirror_gap(&x[22..25], &x[25..28]);
        if !x.iter().all(|v| v.is_finite()) {
            self.prev = None;
            return None;
        }
        self.prev = Some(x);
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_standing_person_facing_the_cameras_has_mirror_image_hands() {
        let mut pf = PoseFeatures::new(1000.0, BodyRatios::MEASURED);
        let head = Vec3::new(0.0, -600.0, 2500.0);
        pf.observe_head(head);
        let body = pf.body().unwrap();
        assert!((body.head_height_mm - 1600.0).abs() < 1e-3);
        let sh = body.shoulders(head, 0.0);
        let down = |s: Vec3| s.add(Vec3::new(0.0, 550.0, 0.0));
        let elbows = sh.map(|s| s.add(Vec3::new(0.0, 250.0, 0.0)));
        let wrists = sh.map(|s| s.add(Vec3::new(0.0, 480.0, -1.0)));
        let pose = CameraPose::from_joints(&body, head, sh, elbows, wrists, sh.map(down)).unwrap();
        assert!(pose.yaw_rad.abs() < 1e-6);
        let x = pf.push(&pose).unwrap();
        // mirror images: no asymmetry; standing: height 1; hands below the shoulders
        assert!(x[30].abs() < 1e-5, "{}", x[30]);
        assert!((x[21] - 1.0).abs() < 1e-5);
        assert!(x[17] < -0.5 && x[20] < -0.5, "{x:?}");
        assert_eq!(x[22..29], [0.0; 7]);
        // the left hand rises 100 mm: its velocity (up) and the asymmetry show it
        let mut hands = sh.map(down);
        hands[0].y -= 100.0;
        let p2 = CameraPose {
            hands_mm: hands,
            ..pose
        };
        let y = pf.push(&p2).unwrap();
        let up = 100.0 / body.reach_mm();
        assert!((y[24] - up).abs() < 1e-4 && y[27].abs() < 1e-6, "{y:?}");
        assert!((y[30] - up).abs() < 1e-4);
        // a NaN pose is a gap, and velocities restart after it
        let bad = CameraPose {
            yaw_rad: f32::NAN,
            ..pose
        };
        assert!(pf.push(&bad).is_none());
        assert_eq!(pf.push(&pose).unwrap()[22..29], [0.0; 7]);
    }
}
