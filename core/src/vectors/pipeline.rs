//! The `pipeline` vector group: the whole pipeline ([`crate::pipeline::gestures`]) over a short
//! stereo sequence — both cameras' front ends, the locator, the arm filters, the camera
//! features and the gesture recogniser — with f32 networks over the camera feature set
//! ([`recog::CameraNet`]). The board configuration of the background model (2 luminance modes)
//! runs.
//!
//! Input: the recogniser's settings and networks as in a `gestures` vector
//! ([`recog::encode_settings`], over [`CAMERA_FEATURES`] per pose; the format byte must be 0,
//! f32), then a `tracker` vector's input ([`tracker::encode_tracker`]).
//!
//! Output: the recogniser's status byte (0, a blob error code, [`recog::STATUS_ENSEMBLE`] or
//! [`recog::STATUS_RECOGNIZER`]; nothing follows an error), the tracker's status byte (as in a
//! `tracker` vector), then per stereo frame the `tracker` vector's frame record followed by
//! the event byte (0 none, else gesture + 1), the gate decision byte and the role outputs.

use super::{Reader, VectorError, Work, Writer, recog, tracker};
use crate::camera::StereoRig;
use crate::gestures::{Recognizer, Role};
use crate::image::YuyvFrame;
use crate::mlp::{Mean, blob};
use crate::pipeline::gestures::GesturePipeline;
use crate::pipeline::tracker::TrackerParams;
use crate::pose::CAMERA_FEATURES;
use crate::skin::SkinModel;
use recog::{CAMERA_INPUT, CameraNet, GESTURES, MAX_NETS, RecogSettings, WINDOW};

/// Encodes a `pipeline` vector's input.
#[allow(clippy::too_many_arguments)]
pub fn encode_pipeline(
    w: &mut Writer<'_>,
    settings: &RecogSettings<CAMERA_FEATURES>,
    nets: &[(Role, &[u8])],
    rig: &StereoRig,
    params: &TrackerParams,
    skin: &SkinModel,
    size: (u16, u16),
    frames: &[(&[u8], &[u8])],
) -> Result<(), VectorError> {
    let n = u32::try_from(frames.len()).map_err(|_| VectorError::BadInput)?;
    encode_pipeline_header(w, settings, nets, rig, params, skin, size, n)?;
    tracker::encode_frames(w, frames)
}

/// Encodes a `pipeline` input up to its frames (the header of a streamed sequence,
/// [`super::sequence`]): everything but the `frames` stereo frames.
#[allow(clippy::too_many_arguments)]
pub fn encode_pipeline_header(
    w: &mut Writer<'_>,
    settings: &RecogSettings<CAMERA_FEATURES>,
    nets: &[(Role, &[u8])],
    rig: &StereoRig,
    params: &TrackerParams,
    skin: &SkinModel,
    size: (u16, u16),
    frames: u32,
) -> Result<(), VectorError> {
    recog::encode_settings(w, settings, nets)?;
    tracker::encode_tracker_header(w, rig, params, skin, size.0, size.1, frames)
}

/// The board's whole pipeline, as a `pipeline` vector builds it.
pub(super) type BoardPipeline<'a> =
    GesturePipeline<'a, 2, 1, 1, WINDOW, CAMERA_INPUT, GESTURES, MAX_NETS, Mean<'a, CameraNet>>;

/// What runs the frames through a pipeline [`build`] made: from the vector's own input, or
/// streamed ([`super::sequence`]).
pub(super) trait Frames {
    /// Runs `frames` stereo frames of `size` through `pipeline`; `r` is the input after the
    /// tracker's header, `w` the output after the two status bytes. Returns the frames run.
    fn run(
        &mut self,
        pipeline: &mut BoardPipeline<'_>,
        frames: u32,
        size: (u16, u16),
        r: &mut Reader<'_>,
        w: &mut Writer<'_>,
    ) -> Result<u32, VectorError>;
}

/// Runs one stereo frame through `pipeline` and writes its record: the `tracker` frame
/// record, the event byte, the gate decision byte and the role outputs. Returns the event (a
/// gesture), if any. One copy of the whole pipeline's code serves both callers.
#[inline(never)]
pub(super) fn push_frame(
    pipeline: &mut BoardPipeline<'_>,
    left: &YuyvFrame<'_>,
    right: &YuyvFrame<'_>,
    w: &mut Writer<'_>,
) -> Result<Option<u8>, VectorError> {
    let o = pipeline
        .push(left, right)
        .map_err(|_| VectorError::BadInput)?;
    tracker::write_frame(w, &o.tracker, o.features.as_ref())?;
    let rec = &o.recognition;
    let event = rec.event.map(|e| e.gesture);
    w.u8(event.map_or(0, |g| g.saturating_add(1)))?;
    w.u8(recog::decision_code(rec.decision))?;
    w.f32s(pipeline.recognizer().outputs())?;
    Ok(event)
}

/// Frames that follow in the vector's input.
struct InInput;

impl Frames for InInput {
    fn run(
        &mut self,
        pipeline: &mut BoardPipeline<'_>,
        frames: u32,
        size: (u16, u16),
        r: &mut Reader<'_>,
        w: &mut Writer<'_>,
    ) -> Result<u32, VectorError> {
        for _ in 0..frames {
            let (left, right) = tracker::next_pair(r, size)?;
            push_frame(pipeline, &left, &right, w)?;
        }
        Ok(frames)
    }
}

pub(super) fn compute(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
) -> Result<u32, VectorError> {
    drive(r, w, work, &mut InInput)
}

/// Builds the pipeline from a `pipeline` input (up to its frames) on `work`, writes the two
/// status bytes, and hands the pipeline to `frames`. Returns the frames run (0 when a status
/// byte reports a refusal; nothing follows it).
pub(super) fn drive(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
    frames: &mut dyn Frames,
) -> Result<u32, VectorError> {
    let p = recog::parse_settings::<CAMERA_FEATURES>(r)?;
    if p.settings.fixed {
        return Err(VectorError::BadInput);
    }
    let nets = work
        .camera_nets
        .get_mut(..p.count)
        .ok_or(VectorError::WorkTooSmall)?;
    for (n, b) in nets.iter_mut().zip(&p.blobs) {
        if let Err(e) = blob::load_f32(b, n) {
            r.rest();
            w.u8(recog::blob_error_code(&e))?;
            return Ok(0);
        }
    }
    let nets: &[CameraNet] = nets;
    let Some((means, group_roles, groups)) = recog::means(&p, nets) else {
        r.rest();
        w.u8(recog::STATUS_ENSEMBLE)?;
        return Ok(0);
    };
    let roles = group_roles.get(..groups).unwrap_or(&[]);
    let s = &p.settings;
    let Ok(rec) = Recognizer::<
        CAMERA_FEATURES,
        WINDOW,
        CAMERA_INPUT,
        GESTURES,
        MAX_NETS,
        Mean<'_, CameraNet>,
    >::new(s.norm, s.gate, &means, roles, s.decider) else {
        r.rest();
        w.u8(recog::STATUS_RECOGNIZER)?;
        return Ok(0);
    };
    w.u8(0)?;
    let bufs = (&mut *work.u8s, &mut *work.u16s, &mut *work.u32s);
    let b = match tracker::build(r, bufs)? {
        Ok(b) => b,
        Err(status) => {
            w.u8(status)?;
            return Ok(0);
        }
    };
    w.u8(0)?;
    let mut pipeline = GesturePipeline::new(b.tracker, rec);
    frames.run(&mut pipeline, b.frames, b.size, r, w)
}
