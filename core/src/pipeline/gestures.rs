//! The whole pipeline: stereo frames in, gesture events out. The stereo tracker's pose of each
//! frame goes through the camera feature set ([`crate::pose::PoseFeatures`]) into the gesture
//! recogniser ([`crate::gestures::Recognizer`]) over `CAMERA_FEATURES` components.
//!
//! Memory: the tracker's (see [`super::tracker`]); the recogniser borrows its networks and
//! roles, so a board keeps them in flash. Guarantees: what the tracker and the recogniser
//! guarantee; a frame without a pose is a gap for the recogniser, never an error.
//!
//! ```
//! use gesticam_core::gestures::{DeciderConfig, HandRule, PoseNorm, Recognizer, Role, Hand};
//! use gesticam_core::gate::GateConfig;
//! use gesticam_core::mlp::Network;
//! use gesticam_core::pipeline::gestures::GesturePipeline;
//! use gesticam_core::pipeline::tracker::{StereoTracker, TrackerBuffers, TrackerParams};
//! use gesticam_core::pipeline::frontend::{FrontEnd, FrontEndBuffers};
//! use gesticam_core::pose::CAMERA_FEATURES;
//! # use gesticam_core::camera::{Camera, Distortion, Extrinsics, Intrinsics, StereoRig};
//! # use gesticam_core::math::{Mat3, Vec3};
//! # use gesticam_core::skin::{BINS, SkinModel};
//! # use gesticam_core::image::YuyvFrame;
//!
//! /// A stand-in network: the mean of its window (a trained model's networks go here).
//! struct Mean;
//! impl Network<{ CAMERA_FEATURES * 2 }> for Mean {
//!     fn score(&self, x: &[f32; CAMERA_FEATURES * 2]) -> f32 {
//!         x.iter().sum::<f32>() / x.len() as f32
//!     }
//! }
//!
//! # let (w, h) = (32u16, 24u16);
//! # let k = Intrinsics { fx: 30.0, fy: 30.0, cx: 16.0, cy: 12.0, skew: 0.0,
//! #     distortion: Distortion::default(), width: w, height: h };
//! # let right = Extrinsics { rotation: Mat3::IDENTITY, translation_mm: Vec3::new(-100.0, 0.0, 0.0) };
//! # let rig = StereoRig { left: Camera::new(k, Extrinsics::IDENTITY).unwrap(),
//! #     right: Camera::new(k, right).unwrap(), left_height_above_floor_mm: 1100.0 };
//! # let skin = SkinModel::uv(&[0; BINS * BINS]);
//! let p = TrackerParams::default();
//! // frame-sized storage, lent by the caller (a board uses statics)
//! let (m, b, l, s) = FrontEnd::<2, 1, 1>::lens(w, h);
//! let (mut m0, mut b0, mut l0, mut p0, mut a0) = (vec![0u16; m], vec![0u8; b], vec![0u16; l], vec![0u16; s], vec![0u32; s]);
//! let (mut m1, mut b1, mut l1, mut p1, mut a1) = (vec![0u16; m], vec![0u8; b], vec![0u16; l], vec![0u16; s], vec![0u32; s]);
//! let mut eroded = vec![0u8; StereoTracker::<2, 1, 1>::eroded_len(w, h)];
//! let buf = TrackerBuffers {
//!     left: FrontEndBuffers { model: &mut m0, masks: &mut b0, labels: &mut l0, parent: &mut p0, area: &mut a0 },
//!     right: FrontEndBuffers { model: &mut m1, masks: &mut b1, labels: &mut l1, parent: &mut p1, area: &mut a1 },
//!     eroded: &mut eroded,
//! };
//! let tracker = StereoTracker::<2, 1, 1>::new(rig, buf, skin, &p).unwrap();
//! let nets = [Mean];
//! let roles = [Role::Gesture { gesture: 0, hand: Hand::Body }];
//! let decider = DeciderConfig::<1> {
//!     threshold: [0.5], refractory_frames: 10, use_phase: false, rule: [HandRule::Either],
//!     delay_frames: 0, gesture_refractory_frames: [0], gesture_early_frames: [0], smoothing: 0.0,
//! };
//! let recognizer = Recognizer::<CAMERA_FEATURES, 2, { CAMERA_FEATURES * 2 }, 1, 1, Mean>::new(
//!     PoseNorm::IDENTITY, GateConfig::default(), &nets, &roles, decider).unwrap();
//! let mut pipeline = GesturePipeline::new(tracker, recognizer);
//! let frame = vec![128u8; 2 * w as usize * h as usize];
//! let f = YuyvFrame::packed(&frame, w, h).unwrap();
//! // one stereo frame per push: an empty room gives no pose, no features and no event
//! let out = pipeline.push(&f, &f).unwrap();
//! assert!(out.tracker.pose.is_none() && out.features.is_none() && out.recognition.event.is_none());
//! ```

use super::tracker::{StereoTracker, TrackerError, TrackerOutput};
use crate::gestures::{FrameOutput, Recognizer};
use crate::image::YuyvFrame;
use crate::mlp::Network;
use crate::pose::{CAMERA_FEATURES, PoseFeatures};

/// What one stereo frame gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PipelineOutput<const G: usize> {
    /// The tracker's output: head and hands, the pose.
    pub tracker: TrackerOutput,
    /// The frame's camera features (`None`: a gap, no pose or no body yet).
    pub features: Option<[f32; CAMERA_FEATURES]>,
    /// The recogniser's: gate decision, scores, the event if one fired.
    pub recognition: FrameOutput<G>,
}

/// The stereo tracker (front ends of `K` modes, `C` channels, tiles of `L`), the camera
/// features and a recogniser (window `W`, network input `I = CAMERA_FEATURES·W`, `G` gestures,
/// at most `N` networks of type `Net`).
pub struct GesturePipeline<
    'a,
    const K: usize,
    const C: usize,
    const L: usize,
    const W: usize,
    const I: usize,
    const G: usize,
    const N: usize,
    Net,
> {
    tracker: StereoTracker<'a, K, C, L>,
    features: PoseFeatures,
    recognizer: Recognizer<'a, CAMERA_FEATURES, W, I, G, N, Net>,
}

impl<
    'a,
    const K: usize,
    const C: usize,
    const L: usize,
    const W: usize,
    const I: usize,
    const G: usize,
    const N: usize,
    Net,
> GesturePipeline<'a, K, C, L, W, I, G, N, Net>
where
    Net: Network<I>,
{
    /// Wires a tracker to a recogniser; the features take the floor from the tracker's rig and
    /// the body ratios from its arm parameters.
    pub fn new(
        tracker: StereoTracker<'a, K, C, L>,
        recognizer: Recognizer<'a, CAMERA_FEATURES, W, I, G, N, Net>,
    ) -> Self {
        let features = PoseFeatures::new(
            tracker.rig().left_height_above_floor_mm,
            tracker.params().arms.ratios,
        );
        GesturePipeline {
            tracker,
            features,
            recognizer,
        }
    }

    /// The tracker (its front ends' masks and hypotheses of the last frame).
    pub fn tracker(&self) -> &StereoTracker<'a, K, C, L> {
        &self.tracker
    }

    /// The recogniser (its last network outputs).
    pub fn recognizer(&self) -> &Recognizer<'a, CAMERA_FEATURES, W, I, G, N, Net> {
        &self.recognizer
    }

    /// One stereo frame: tracked, turned into features, recognised. Refuses only what the
    /// tracker refuses (frames of another size than the rig's).
    pub fn push(
        &mut self,
        left: &YuyvFrame<'_>,
        right: &YuyvFrame<'_>,
    ) -> Result<PipelineOutput<G>, TrackerError> {
        let tracker = self.tracker.push(left, right)?;
        let features = self.features.push_tracked(tracker.camera_pose().as_ref());
        let recognition = self.recognizer.push(features.as_ref());
        Ok(PipelineOutput {
            tracker,
            features,
            recognition,
        })
    }
}
