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
    recog::encode_settings(w, settings, nets)?;
    tracker::encode_tracker(w, rig, params, skin, size.0, size.1, frames)
}

pub(super) fn compute(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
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
    for _ in 0..b.frames {
        let (left, right) = tracker::next_pair(r, b.size)?;
        let o = pipeline
            .push(&left, &right)
            .map_err(|_| VectorError::BadInput)?;
        tracker::write_frame(w, &o.tracker, o.features.as_ref())?;
        let rec = &o.recognition;
        w.u8(rec.event.map_or(0, |e| e.gesture.saturating_add(1)))?;
        w.u8(recog::decision_code(rec.decision))?;
        w.f32s(pipeline.recognizer().outputs())?;
    }
    Ok(b.frames)
}
