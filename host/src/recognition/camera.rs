//! The camera feature set (`gesticam_core::pose`) of skeletons: MSRC-12 joints mapped through
//! the body model the stereo tracker uses, so that a model trained on them reads what the
//! tracker gives at run time.
//!
//! A Kinect skeleton goes into the rig's world as the scene simulator's default placement puts
//! it (`1000·(−x, −y, z)`: the left camera where the Kinect was); the floor is the sequence's
//! lowest foot joint (its 2nd percentile); the body model is the running mean of the head's
//! height above it (causal). The pose is the head joint, the yaw of the shoulder line, the
//! arms' angles by inverse kinematics from the model's shoulders, and the hand joints.

use crate::recognition::features::{FULL, PositionUnit};
use crate::recognition::msrc12::{Frame, joint};
use crate::recognition::sequence::{FeatureKind, Sequence, TagFrame};
use gesticam_core::body::BodyRatios;
use gesticam_core::math::Vec3;
use gesticam_core::pose::{CAMERA_FEATURES, CameraPose, PoseFeatures};

/// A Kinect point (m) in the world of the default placement (mm, `y` down).
fn world(p: [f32; 3]) -> Vec3 {
    Vec3::new(-1000.0 * p[0], -1000.0 * p[1], 1000.0 * p[2])
}

/// The floor's world `y` of a skeleton sequence (the 2nd percentile of the lower foot).
pub fn floor_y(frames: &[Frame]) -> Option<f32> {
    let mut ys: Vec<f32> = frames
        .iter()
        .filter_map(|f| f.skeleton.as_ref())
        .map(|s| world(s[15]).y.max(world(s[19]).y))
        .filter(|y| y.is_finite())
        .collect();
    if ys.is_empty() {
        return None;
    }
    ys.sort_by(f32::total_cmp);
    Some(ys[(ys.len() - 1) * 98 / 100])
}

/// Frames of camera features (first [`CAMERA_FEATURES`] slots; `None` = gap) from named joints
/// per frame: `head, shoulders, elbows, wrists, hands` (left first), world mm.
pub fn features_of_joints(
    joints: impl Iterator<Item = Option<[Vec3; 9]>>,
    floor_y_mm: f32,
    ratios: BodyRatios,
) -> Vec<Option<[f32; FULL]>> {
    let mut pf = PoseFeatures::new(floor_y_mm, ratios);
    joints
        .map(|j| {
            let Some(j) = j else {
                pf.gap();
                return None;
            };
            pf.observe_head(j[0]);
            let body = pf.body()?;
            let pose = CameraPose::from_joints(
                &body,
                j[0],
                [j[1], j[2]],
                [j[3], j[4]],
                [j[5], j[6]],
                [j[7], j[8]],
            );
            let Some(pose) = pose else {
                pf.gap();
                return None;
            };
            pf.push(&pose).map(|x| {
                let mut f = [f32::NAN; FULL];
                f[..CAMERA_FEATURES].copy_from_slice(&x);
                f
            })
        })
        .collect()
}

/// The camera-feature sequence of an MSRC-12 recording.
pub fn camera_sequence(
    name: String,
    subject: u32,
    frames: &[Frame],
    tags: Vec<TagFrame>,
) -> Sequence {
    let floor = floor_y(frames).unwrap_or(1000.0);
    let joints = frames.iter().map(|f| {
        f.skeleton
            .as_ref()
            .map(|s| joint::TRACKED.map(|k| world(s[k])))
    });
    Sequence {
        name,
        subject,
        frames: features_of_joints(joints, floor, BodyRatios::MEASURED),
        tags,
        unit: PositionUnit::ShoulderWidth,
        kind: FeatureKind::Camera,
        body_scale: Vec::new(),
    }
}
