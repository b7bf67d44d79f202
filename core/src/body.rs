//! The body model (thesis §4.2): a person's limb lengths from the height of their head above
//! the floor, the body frame of a candidate yaw, the shoulders it puts beside the head, and each
//! arm's kinematic base frame ([`crate::kinematics`]).
//!
//! **World frame.** The rig's world (see [`crate::camera::StereoRig`]) has its origin at the left
//! camera's centre, `y` pointing **down** along gravity, `x` the left camera's horizontal right
//! and `z` horizontal forward; the floor is the plane `y = left_height_above_floor_mm`. A rig
//! from `gesticam calibrate` has the left camera as its world frame, which is this frame when
//! the camera looks level.
//!
//! **Yaw.** A person standing upright with yaw ψ faces `forward(ψ) = (sin ψ, 0, −cos ψ)`: ψ = 0
//! faces the cameras, ψ > 0 turns the person to their left. Their left is `left(ψ) = (cos ψ, 0,
//! sin ψ)`, up is `(0, −1, 0)`. An arm's base frame has its origin at that arm's shoulder and axes
//! `(forward, outward, up)`, outward being `left` for the left arm and `−left` for the right
//! (the mirror image), so the same joint angles mean the same movement for either arm — the
//! convention `gesticam-host` uses for Kinect skeletons.
//!
//! Guarantees: [`Body::from_head_height`] refuses a non-finite or non-positive height and
//! ratios; every other function is total on finite input and computes with `+ − × ÷`, `sqrt`
//! and `libm` only, so the host and the board agree bit for bit.

use crate::kinematics::ArmLengths;
use crate::math::Vec3;
use core::fmt;
use serde::{Deserialize, Serialize};

/// Which arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Side {
    /// The person's left arm.
    Left,
    /// The person's right arm.
    Right,
}

impl Side {
    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
    /// 0 for the left arm, 1 for the right.
    pub const fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// Body proportions as fractions of the head's height above the floor (the height of the head's
/// centre, which is what the tracker measures).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[serde(deny_unknown_fields)]
pub struct BodyRatios {
    /// Shoulder to elbow.
    pub upper_arm: f32,
    /// Elbow to wrist.
    pub forearm: f32,
    /// Wrist to the hand's centre (where its skin blob's centroid lies).
    pub hand: f32,
    /// Half the distance between the shoulder joints.
    pub shoulder_half_width: f32,
    /// How far the shoulder line lies below the head's centre.
    pub shoulder_drop: f32,
}

impl BodyRatios {
    /// Medians measured on the MSRC-12 skeletons of p01–p10 (every 10th frame of every
    /// recording, the floor at the 2nd percentile of the lower foot joint): upper arm 0.152,
    /// forearm 0.140, wrist to hand joint 0.049, shoulder width 0.200, shoulder line 0.181
    /// below the head joint (per-person ranges 0.139–0.167, 0.131–0.149, 0.042–0.054,
    /// 0.192–0.207, 0.161–0.203). The default.
    pub const MEASURED: BodyRatios = BodyRatios {
        upper_arm: 0.152,
        forearm: 0.140,
        hand: 0.049,
        shoulder_half_width: 0.100,
        shoulder_drop: 0.181,
    };
    /// The thesis's anthropometric rule: the wingspan equals the height, the forearm is 0.15
    /// and the hand 0.11 of it (its centre half that from the wrist), the upper arm about the
    /// forearm; the shoulders from Drillis and Contini's table (biacromial width 0.259, the
    /// shoulder line 0.182 of the height below the head's top, taken here from its centre as
    /// 0.11).
    pub const THESIS: BodyRatios = BodyRatios {
        upper_arm: 0.15,
        forearm: 0.15,
        hand: 0.055,
        shoulder_half_width: 0.1295,
        shoulder_drop: 0.11,
    };
}

impl Default for BodyRatios {
    fn default() -> Self {
        BodyRatios::MEASURED
    }
}

/// Why a body model cannot be made.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum BodyError {
    /// The head's height above the floor is not a positive finite number (mm).
    Height(f32),
    /// A ratio is not a positive finite number; names which.
    Ratio(&'static str),
}

impl fmt::Display for BodyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BodyError::Height(h) => write!(f, "head height {h} mm is not a positive length"),
            BodyError::Ratio(r) => write!(f, "body ratio {r} is not a positive number"),
        }
    }
}

impl core::error::Error for BodyError {}

/// One person's body model, mm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Body {
    /// The head centre's height above the floor.
    pub head_height_mm: f32,
    /// Upper arm and forearm.
    pub arm: ArmLengths,
    /// Wrist to the hand's centre.
    pub hand_mm: f32,
    /// Half the shoulder width.
    pub shoulder_half_width_mm: f32,
    /// The shoulder line's distance below the head's centre.
    pub shoulder_drop_mm: f32,
}

impl Body {
    /// The body of a person whose head centre is `head_height_mm` above the floor.
    pub fn from_head_height(head_height_mm: f32, r: &BodyRatios) -> Result<Body, BodyError> {
        if !(head_height_mm.is_finite() && head_height_mm > 0.0) {
            return Err(BodyError::Height(head_height_mm));
        }
        for (name, v) in [
            ("upper_arm", r.upper_arm),
            ("forearm", r.forearm),
            ("hand", r.hand),
            ("shoulder_half_width", r.shoulder_half_width),
            ("shoulder_drop", r.shoulder_drop),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(BodyError::Ratio(name));
            }
        }
        let h = head_height_mm;
        Ok(Body {
            head_height_mm: h,
            arm: ArmLengths {
                upper_mm: r.upper_arm * h,
                fore_mm: r.forearm * h,
            },
            hand_mm: r.hand * h,
            shoulder_half_width_mm: r.shoulder_half_width * h,
            shoulder_drop_mm: r.shoulder_drop * h,
        })
    }

    /// The farthest a hand's centre can be from its shoulder, mm.
    pub fn reach_mm(&self) -> f32 {
        self.arm.upper_mm + self.arm.fore_mm + self.hand_mm
    }

    /// The shoulders `[left, right]` of a person with their head centre at `head_mm` facing
    /// `yaw_rad`: the shoulder line `shoulder_drop_mm` straight below the head, each shoulder
    /// `shoulder_half_width_mm` to its side.
    pub fn shoulders(&self, head_mm: Vec3, yaw_rad: f32) -> [Vec3; 2] {
        let f = BodyFrame::new(yaw_rad);
        let centre = head_mm.add(Vec3::new(0.0, self.shoulder_drop_mm, 0.0));
        [
            centre.add(f.left.scale(self.shoulder_half_width_mm)),
            centre.sub(f.left.scale(self.shoulder_half_width_mm)),
        ]
    }
}

/// The axes of an upright body of one yaw, in the world frame (`y` down).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BodyFrame {
    /// The yaw, radians (0 = facing the cameras).
    pub yaw_rad: f32,
    /// Where the person faces, horizontal.
    pub forward: Vec3,
    /// The person's left, horizontal.
    pub left: Vec3,
    /// Up, `(0, −1, 0)`.
    pub up: Vec3,
}

impl BodyFrame {
    /// The frame of yaw `yaw_rad`.
    pub fn new(yaw_rad: f32) -> BodyFrame {
        let (s, c) = libm::sincosf(yaw_rad);
        BodyFrame {
            yaw_rad,
            forward: Vec3::new(s, 0.0, -c),
            left: Vec3::new(c, 0.0, s),
            up: Vec3::new(0.0, -1.0, 0.0),
        }
    }

    /// The yaw of a shoulder line: the person whose left shoulder is at `left` and right at
    /// `right` faces `forward = left_dir × up` with the line's horizontal direction.
    pub fn yaw_of_shoulders(left: Vec3, right: Vec3) -> f32 {
        let d = left.sub(right);
        // left(ψ) = (cos ψ, 0, sin ψ)
        libm::atan2f(d.z, d.x)
    }

    /// The outward axis of `side`'s arm: `left` for the left arm, `−left` for the right.
    pub fn outward(&self, side: Side) -> Vec3 {
        match side {
            Side::Left => self.left,
            Side::Right => self.left.scale(-1.0),
        }
    }

    /// A world point in `side`'s arm base frame `(forward, outward, up)` with its origin at
    /// `shoulder_mm`.
    pub fn to_arm(&self, side: Side, shoulder_mm: Vec3, world_mm: Vec3) -> Vec3 {
        let d = world_mm.sub(shoulder_mm);
        Vec3::new(
            d.dot(self.forward),
            d.dot(self.outward(side)),
            d.dot(self.up),
        )
    }

    /// The inverse of [`BodyFrame::to_arm`]: a point of `side`'s arm base frame in the world.
    pub fn from_arm(&self, side: Side, shoulder_mm: Vec3, arm_mm: Vec3) -> Vec3 {
        shoulder_mm
            .add(self.forward.scale(arm_mm.x))
            .add(self.outward(side).scale(arm_mm.y))
            .add(self.up.scale(arm_mm.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        a.sub(b).norm() < 1e-3
    }

    #[test]
    fn a_person_facing_the_cameras_has_their_left_on_the_cameras_right() {
        let f = BodyFrame::new(0.0);
        assert!(close(f.forward, Vec3::new(0.0, 0.0, -1.0)));
        assert!(close(f.left, Vec3::new(1.0, 0.0, 0.0)));
        // (forward, left, up) is right-handed: forward = left × up
        assert!(close(f.left.cross(f.up), f.forward));
        // turning a quarter to the left faces where the left was
        let q = BodyFrame::new(core::f32::consts::FRAC_PI_2);
        assert!(close(q.forward, f.left));
        for yaw in [-2.5f32, -0.7, 0.0, 0.3, 1.9, 3.0] {
            let b = Body::from_head_height(1600.0, &BodyRatios::MEASURED).unwrap();
            let [l, r] = b.shoulders(Vec3::new(100.0, -200.0, 2500.0), yaw);
            assert!(
                (BodyFrame::yaw_of_shoulders(l, r) - yaw).abs() < 1e-5,
                "{yaw}"
            );
            assert!((l.sub(r).norm() - 2.0 * b.shoulder_half_width_mm).abs() < 1e-3);
        }
    }

    #[test]
    fn arm_frames_round_trip_and_mirror() {
        let f = BodyFrame::new(0.6);
        let sh = Vec3::new(-150.0, 300.0, 2800.0);
        let p = Vec3::new(40.0, -20.0, 2500.0);
        for side in Side::BOTH {
            let a = f.to_arm(side, sh, p);
            assert!(close(f.from_arm(side, sh, a), p));
        }
        // a hand straight out to the side is +outward for either arm
        let out_l = f.from_arm(Side::Left, sh, Vec3::new(0.0, 500.0, 0.0));
        let out_r = f.from_arm(Side::Right, sh, Vec3::new(0.0, 500.0, 0.0));
        assert!(close(out_l.sub(sh), f.left.scale(500.0)));
        assert!(close(out_r.sub(sh), f.left.scale(-500.0)));
    }

    #[test]
    fn lengths_follow_the_ratios_and_bad_input_is_refused() {
        let b = Body::from_head_height(1600.0, &BodyRatios::THESIS).unwrap();
        assert!((b.arm.fore_mm - 240.0).abs() < 1e-3);
        assert!((b.reach_mm() - 1600.0 * (0.15 + 0.15 + 0.055)).abs() < 1e-2);
        assert!(matches!(
            Body::from_head_height(f32::NAN, &BodyRatios::MEASURED),
            Err(BodyError::Height(h)) if h.is_nan()
        ));
        assert!(matches!(
            Body::from_head_height(-3.0, &BodyRatios::MEASURED),
            Err(BodyError::Height(_))
        ));
        let bad = BodyRatios {
            hand: 0.0,
            ..BodyRatios::MEASURED
        };
        assert_eq!(
            Body::from_head_height(1600.0, &bad),
            Err(BodyError::Ratio("hand"))
        );
    }
}
