//! Recognition from what the cameras see: the stereo tracker's poses (or a scene's true joints)
//! through the camera feature set (`gesticam_core::pose`) into a camera-feature model.
//!
//! A tracked frame's pose for the features: the located head, the tracked yaw and arm angles,
//! and each hand where the locator found it (the arm filter's hand where it did not). A frame
//! without a pose is a gap.

use super::eval::run_stream;
use super::scenes::Scene;
use crate::frontend::background::ModelKind;
use crate::recognition::camera::features_of_joints;
use crate::recognition::features::{FULL, PositionUnit, gesture_index};
use crate::recognition::sequence::{FeatureKind, Sequence, TagFrame};
use crate::synth::output::{JOINT_NAMES, TruthFrame};
use anyhow::{Result, bail};
use gesticam_core::body::BodyRatios;
use gesticam_core::camera::StereoRig;
use gesticam_core::math::Vec3;
use gesticam_core::pipeline::tracker::{TrackerOutput, TrackerParams};
use gesticam_core::pose::{CAMERA_FEATURES, PoseFeatures};
use gesticam_core::skin::SkinModel;

/// The camera features of every frame of a tracker run, as `push` takes them.
pub struct TrackedFeatures {
    pf: PoseFeatures,
}

impl TrackedFeatures {
    /// For a rig (its floor).
    pub fn new(rig: &StereoRig, ratios: BodyRatios) -> TrackedFeatures {
        TrackedFeatures {
            pf: PoseFeatures::new(rig.left_height_above_floor_mm, ratios),
        }
    }

    /// One frame's features (first [`CAMERA_FEATURES`] slots), or `None`.
    pub fn push(&mut self, out: &TrackerOutput) -> Option<[f32; FULL]> {
        self.pf.push_tracked(out.camera_pose().as_ref()).map(|x| {
            let mut f = [f32::NAN; FULL];
            f[..CAMERA_FEATURES].copy_from_slice(&x);
            f
        })
    }
}

/// The tags of a scene sequence's truth, as gesture indices (a tag outside the recogniser's
/// gestures is an error naming it).
fn tags(name: &str, truth: &[TruthFrame]) -> Result<Vec<TagFrame>> {
    truth
        .iter()
        .filter_map(|t| t.tag.as_ref().map(|g| (t.frame, g)))
        .map(|(frame, g)| match gesture_index(g) {
            Some(gesture) if usize::from(gesture) < crate::recognition::features::GESTURES => {
                Ok(TagFrame { frame, gesture })
            }
            _ => bail!(
                "{name}: tag {g} at frame {frame} is not one of the recogniser's gestures G1..G12"
            ),
        })
        .collect()
}

/// Every sequence of `scene` as camera features: from the stereo tracker, or (`from_truth`)
/// from the truth's joints through the same feature function.
pub fn scene_sequences(
    scene: &Scene,
    kind: ModelKind,
    skin: &SkinModel,
    params: &TrackerParams,
    from_truth: bool,
    progress: bool,
) -> Result<Vec<Sequence>> {
    let bar = if progress {
        indicatif::ProgressBar::new(scene.names.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut out = Vec::new();
    for (k, name) in scene.names.iter().enumerate() {
        let mut seq = scene.sequence(name)?;
        let tags = tags(name, &seq.truth)?;
        let frames = if from_truth {
            let joints = seq.truth.iter().map(|t| {
                let j = t.joints_mm.as_ref()?;
                let mut a = [Vec3::ZERO; 9];
                for (slot, n) in a.iter_mut().zip(JOINT_NAMES) {
                    *slot = Vec3::from_array(*j.get(n)?);
                }
                Some(a)
            });
            features_of_joints(
                joints,
                scene.rig.left_height_above_floor_mm,
                params.arms.ratios,
            )
        } else {
            let mut tf = TrackedFeatures::new(&scene.rig, params.arms.ratios);
            let mut frames = Vec::new();
            let mut each = |_: usize, o: &TrackerOutput| {
                frames.push(tf.push(o));
                Ok(())
            };
            let (n, _) = match kind {
                ModelKind::Host => run_stream::<3, 3, 8>(
                    &scene.rig,
                    &mut seq.left,
                    &mut seq.right,
                    skin,
                    params,
                    |t, _, _, o| each(t, o),
                )?,
                ModelKind::Host5 => run_stream::<5, 3, 8>(
                    &scene.rig,
                    &mut seq.left,
                    &mut seq.right,
                    skin,
                    params,
                    |t, _, _, o| each(t, o),
                )?,
                ModelKind::Board => run_stream::<2, 1, 1>(
                    &scene.rig,
                    &mut seq.left,
                    &mut seq.right,
                    skin,
                    params,
                    |t, _, _, o| each(t, o),
                )?,
            };
            seq.check_frames(n)?;
            frames
        };
        out.push(Sequence {
            name: name.clone(),
            subject: 1000 + k as u32,
            frames,
            tags,
            unit: PositionUnit::ShoulderWidth,
            kind: FeatureKind::Camera,
            body_scale: Vec::new(),
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(out)
}
