//! The `tracker` vector group: the stereo tracker ([`crate::pipeline::tracker`]: both cameras'
//! front ends, the locator, the coupled yaw/arm filters) over a short stereo sequence, and the
//! camera features ([`crate::pose`]) of its poses — everything between two cameras' frames and
//! the recogniser's input. The board configuration of the background model (2 luminance
//! modes) runs.
//!
//! Input (little-endian): `w h` u16 (at most [`MAX_TRACKER_PIXELS`]); the rig as its postcard
//! blob (`len` u32 + bytes, [`StereoRig::to_postcard`], for `w × h`); the tracker parameters
//! as postcard (`len` u32 + bytes); the skin model (`bands` u8, `bands · 1024` × `prob_q16` u16); `n` u32; `n` stereo
//! frames (left then right YUYV).
//!
//! Output: a status byte (0, or [`STATUS_RIG`], [`STATUS_PARAMS`], [`STATUS_TRACKER`] — the
//! tracker refused, or the rig is for another size — and nothing more); then per frame both front ends' counts, the three targets (`present` u8;
//! hypothesis ids u32 × 2, `located` u8 and position f32 × 3, quality f32), the pose (`present`
//! u8; yaw, head, shoulders, elbows, wrists, hands, both arms' four angles, weights f32,
//! `converged` u8) and the features (`present` u8, [`CAMERA_FEATURES`] f32).

use super::{Reader, VectorError, Work, Writer};
use crate::camera::StereoRig;
use crate::image::YuyvFrame;
use crate::math::Vec3;
use crate::pipeline::frontend::{FrontEnd, FrontEndBuffers};
use crate::pipeline::tracker::{StereoTracker, TrackerBuffers, TrackerOutput, TrackerParams};
use crate::pose::{CAMERA_FEATURES, PoseFeatures};
use crate::skin::SkinModel;

/// Largest frame of the group, pixels (160x120).
pub const MAX_TRACKER_PIXELS: usize = 160 * 120;
/// Most bytes of the encoded tracker parameters.
pub const MAX_PARAMS_BYTES: usize = 512;

/// Status: the rig blob does not decode.
pub const STATUS_RIG: u8 = 1;
/// Status: the parameters do not decode.
pub const STATUS_PARAMS: u8 = 2;
/// Status: the tracker refused the rig, the parameters or the frame size.
pub const STATUS_TRACKER: u8 = 3;

pub(super) type Board<'a> = StereoTracker<'a, 2, 1, 1>;
type BoardFrontEnd<'a> = FrontEnd<'a, 2, 1, 1>;

/// Values of each [`Work`] buffer the group needs at `w × h`: (u8, u16, u32).
pub const fn work_len(width: u16, height: u16) -> (usize, usize, usize) {
    let (nm, nb, nl, ns) = BoardFrontEnd::lens(width, height);
    (
        2 * nb + Board::eroded_len(width, height),
        2 * (nm + nl + ns),
        2 * ns,
    )
}

/// Encodes a `tracker` vector's input.
pub fn encode_tracker(
    w: &mut Writer<'_>,
    rig: &StereoRig,
    params: &TrackerParams,
    skin: &SkinModel,
    width: u16,
    height: u16,
    frames: &[(&[u8], &[u8])],
) -> Result<(), VectorError> {
    let n = u32::try_from(frames.len()).map_err(|_| VectorError::BadInput)?;
    encode_tracker_header(w, rig, params, skin, width, height, n)?;
    encode_frames(w, frames)
}

/// Encodes the stereo frames that follow a `tracker` (or `pipeline`) input's header: each
/// left then right YUYV frame.
pub(super) fn encode_frames(
    w: &mut Writer<'_>,
    frames: &[(&[u8], &[u8])],
) -> Result<(), VectorError> {
    frames.iter().try_for_each(|(l, r)| {
        w.bytes(l)?;
        w.bytes(r)
    })
}

/// Encodes a `tracker` input up to its frames: everything but the `frames` stereo frames that
/// follow it.
pub fn encode_tracker_header(
    w: &mut Writer<'_>,
    rig: &StereoRig,
    params: &TrackerParams,
    skin: &SkinModel,
    width: u16,
    height: u16,
    frames: u32,
) -> Result<(), VectorError> {
    w.u16(width)?;
    w.u16(height)?;
    let mut buf = [0u8; crate::camera::RIG_BLOB_MAX_BYTES];
    let n = rig
        .to_postcard(&mut buf)
        .map_err(|_| VectorError::BadInput)?;
    w.u32(n as u32)?;
    w.bytes(&buf[..n])?;
    let mut pbuf = [0u8; MAX_PARAMS_BYTES];
    let used = postcard::to_slice(params, &mut pbuf)
        .map_err(|_| VectorError::OutputFull)?
        .len();
    w.u32(used as u32)?;
    w.bytes(&pbuf[..used])?;
    super::frontend::encode_skin_model(w, skin)?;
    w.u32(frames)
}

fn write_vec(w: &mut Writer<'_>, v: Vec3) -> Result<(), VectorError> {
    w.f32s(&v.to_array())
}

pub(super) fn write_frame(
    w: &mut Writer<'_>,
    out: &TrackerOutput,
    features: Option<&[f32; CAMERA_FEATURES]>,
) -> Result<(), VectorError> {
    for s in &out.frontend {
        w.u32(s.foreground)?;
        w.u32(s.blobs)?;
        w.u32(s.hypotheses)?;
    }
    for t in &out.located.targets {
        let Some(t) = t else {
            w.u8(0)?;
            continue;
        };
        w.u8(1)?;
        w.u32(t.ids[0])?;
        w.u32(t.ids[1])?;
        match t.position_mm {
            Some(x) => {
                w.u8(1)?;
                write_vec(w, x)?;
            }
            None => w.u8(0)?,
        }
        w.f32(t.quality)?;
    }
    match &out.pose {
        None => w.u8(0)?,
        Some(p) => {
            w.u8(1)?;
            w.f32(p.yaw_rad)?;
            write_vec(w, p.head_mm)?;
            for v in p
                .shoulders_mm
                .iter()
                .chain(&p.elbows_mm)
                .chain(&p.wrists_mm)
                .chain(&p.hands_mm)
            {
                write_vec(w, *v)?;
            }
            for a in &p.angles {
                w.f32s(&a.theta_rad)?;
            }
            w.f32s(&p.weight)?;
            w.u8(u8::from(p.converged))?;
        }
    }
    match features {
        None => w.u8(0),
        Some(f) => {
            w.u8(1)?;
            w.f32s(f)
        }
    }
}

/// A tracker built from a `tracker` input on the caller's buffers, with what remains to read.
pub(super) struct Built<'w> {
    /// The tracker.
    pub tracker: Board<'w>,
    /// Stereo frames that follow in the input.
    pub frames: u32,
    /// Frame size.
    pub size: (u16, u16),
}

/// Reads a `tracker` input up to its frames and builds the tracker on `(u8s, u16s, u32s)`;
/// `Ok(Err(status))` when the input decodes but the tracker refuses it (the rest of the
/// input is then consumed).
pub(super) fn build<'w>(
    r: &mut Reader<'_>,
    (u8s, u16s, u32s): (&'w mut [u8], &'w mut [u16], &'w mut [u32]),
) -> Result<Result<Built<'w>, u8>, VectorError> {
    let (width, height) = (r.u16()?, r.u16()?);
    let n = width as usize * height as usize;
    if width == 0 || height == 0 || width % 2 != 0 || n > MAX_TRACKER_PIXELS {
        return Err(VectorError::BadInput);
    }
    let rig_len = r.u32()? as usize;
    let rig = StereoRig::from_postcard(r.bytes(rig_len)?);
    let params_len = r.u32()? as usize;
    let params: Result<TrackerParams, _> = postcard::from_bytes(r.bytes(params_len)?);
    let skin = super::frontend::read_skin_model(r)?;
    let frames = r.u32()?;
    let status = match (&rig, &params) {
        (Err(_), _) => STATUS_RIG,
        (_, Err(_)) => STATUS_PARAMS,
        _ => 0,
    };
    let (Ok(rig), Ok(params)) = (rig, params) else {
        r.rest();
        return Ok(Err(status));
    };
    let k = rig.left.intrinsics();
    if (k.width, k.height) != (width, height) {
        r.rest();
        return Ok(Err(STATUS_TRACKER));
    }
    let (n8, n16, n32) = work_len(width, height);
    if u8s.len() < n8 || u16s.len() < n16 || u32s.len() < n32 {
        return Err(VectorError::WorkTooSmall);
    }
    let (nm, nb, nl, ns) = BoardFrontEnd::lens(width, height);
    let (masks_l, rest8) = u8s.split_at_mut(nb);
    let (masks_r, rest8) = rest8.split_at_mut(nb);
    let eroded = &mut rest8[..Board::eroded_len(width, height)];
    let (model_l, rest16) = u16s.split_at_mut(nm);
    let (model_r, rest16) = rest16.split_at_mut(nm);
    let (labels_l, rest16) = rest16.split_at_mut(nl);
    let (labels_r, rest16) = rest16.split_at_mut(nl);
    let (parent_l, rest16) = rest16.split_at_mut(ns);
    let parent_r = &mut rest16[..ns];
    let (area_l, rest32) = u32s.split_at_mut(ns);
    let area_r = &mut rest32[..ns];
    let buffers = TrackerBuffers {
        left: FrontEndBuffers {
            model: model_l,
            masks: masks_l,
            labels: labels_l,
            parent: parent_l,
            area: area_l,
        },
        right: FrontEndBuffers {
            model: model_r,
            masks: masks_r,
            labels: labels_r,
            parent: parent_r,
            area: area_r,
        },
        eroded,
    };
    match Board::new(rig, buffers, skin, &params) {
        Ok(tracker) => Ok(Ok(Built {
            tracker,
            frames,
            size: (width, height),
        })),
        Err(_) => {
            r.rest();
            Ok(Err(STATUS_TRACKER))
        }
    }
}

/// The next stereo frame of the input.
pub(super) fn next_pair<'a>(
    r: &mut Reader<'a>,
    (width, height): (u16, u16),
) -> Result<(YuyvFrame<'a>, YuyvFrame<'a>), VectorError> {
    let len = 2 * width as usize * height as usize;
    let bad = |_| VectorError::BadInput;
    let left = YuyvFrame::packed(r.bytes(len)?, width, height).map_err(bad)?;
    let right = YuyvFrame::packed(r.bytes(len)?, width, height).map_err(bad)?;
    Ok((left, right))
}

pub(super) fn compute(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
) -> Result<u32, VectorError> {
    let bufs = (&mut *work.u8s, &mut *work.u16s, &mut *work.u32s);
    let mut b = match build(r, bufs)? {
        Ok(b) => b,
        Err(status) => {
            w.u8(status)?;
            return Ok(0);
        }
    };
    let rig = *b.tracker.rig();
    let mut features = PoseFeatures::new(
        rig.left_height_above_floor_mm,
        crate::body::BodyRatios::MEASURED,
    );
    w.u8(0)?;
    for _ in 0..b.frames {
        let (left, right) = next_pair(r, b.size)?;
        let out = b
            .tracker
            .push(&left, &right)
            .map_err(|_| VectorError::BadInput)?;
        let f = features.push_tracked(out.camera_pose().as_ref());
        write_frame(w, &out, f.as_ref())?;
    }
    Ok(b.frames)
}
