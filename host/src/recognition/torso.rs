//! Arm points of a Kinect skeleton in each arm's kinematic base frame.
//!
//! The torso frame is built from the shoulder line and the spine: `up` runs from SPINE to
//! SHOULDER_CENTER, `lateral` from the right to the left shoulder made orthogonal to `up`, and
//! `forward = lateral × up`. Each arm's base frame (see `gesticam_core::kinematics`) has its
//! origin at that arm's shoulder and axes `(forward, outward, up)`, where outward is `lateral`
//! for the left arm and `−lateral` for the right (a mirror image), so both arms share angle
//! conventions. Positions are in millimetres.

use crate::recognition::msrc12::{JOINTS, joint};
use gesticam_core::math::Vec3;

/// Which arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The subject's left arm.
    Left,
    /// The subject's right arm.
    Right,
}

/// Shoulder, elbow and wrist of one arm in its base frame (the shoulder is the origin), mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmInTorso {
    /// Elbow relative to the shoulder, mm.
    pub elbow_mm: Vec3,
    /// Wrist relative to the shoulder, mm.
    pub wrist_mm: Vec3,
}

fn v(p: [f32; 3]) -> Vec3 {
    Vec3::from_array(p).scale(1000.0)
}

/// The torso axes `(forward, lateral_left, up)`, or `None` when the spine or shoulder line is
/// degenerate.
pub fn torso_axes(s: &[[f32; 3]; JOINTS]) -> Option<(Vec3, Vec3, Vec3)> {
    let up = v(s[joint::SHOULDER_CENTER])
        .sub(v(s[joint::SPINE]))
        .normalized()?;
    let l = v(s[joint::SHOULDER_L]).sub(v(s[joint::SHOULDER_R]));
    let lateral = l.sub(up.scale(l.dot(up))).normalized()?;
    Some((lateral.cross(up), lateral, up))
}

/// One arm of a skeleton in its base frame; `None` when the torso frame is degenerate.
pub fn arm_in_torso(s: &[[f32; 3]; JOINTS], side: Side) -> Option<ArmInTorso> {
    let (fwd, lat, up) = torso_axes(s)?;
    let (sh, el, wr, out) = match side {
        Side::Left => (joint::SHOULDER_L, joint::ELBOW_L, joint::WRIST_L, lat),
        Side::Right => (
            joint::SHOULDER_R,
            joint::ELBOW_R,
            joint::WRIST_R,
            lat.scale(-1.0),
        ),
    };
    let origin = v(s[sh]);
    let to_frame = |p: [f32; 3]| {
        let d = v(p).sub(origin);
        Vec3::new(d.dot(fwd), d.dot(out), d.dot(up))
    };
    Some(ArmInTorso {
        elbow_mm: to_frame(s[el]),
        wrist_mm: to_frame(s[wr]),
    })
}
