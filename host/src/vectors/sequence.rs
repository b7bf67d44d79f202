//! Streamed pipeline sequences (`gesticam vectors sequence`): one rendered stereo sequence
//! through the board's whole pipeline with a whole trained model (every ensemble member),
//! written as a `.gcs` file ([`gesticam_core::vectors::sequence`]) whose records this host build
//! computed. The emulated board reads it frame by frame through semihosting
//! (`GESTICAM_SEQUENCE=FILE scripts/board`) and compares every record.

use crate::recognition::model::{Model, Nets};
use anyhow::{Context, Result, anyhow, bail};
use gesticam_core::camera::StereoRig;
use gesticam_core::gestures::{PoseNorm, Role};
use gesticam_core::mlp::blob;
use gesticam_core::pipeline::tracker::TrackerParams;
use gesticam_core::pose::CAMERA_FEATURES;
use gesticam_core::skin::SkinModel;
use gesticam_core::vectors::sequence::{self, MAX_RECORD, Stream};
use gesticam_core::vectors::{VectorError, Writer, pipeline, recog, tracker};
use std::io::Write;
use std::path::Path;

/// A camera-feature model's f32 networks as `(role, blob)`, role-major with every ensemble
/// member of a role in a row (`first_member_only`: one per role), and its recogniser settings
/// for a `pipeline` vector or a sequence.
pub fn camera_model_nets(
    model: &Model,
    dir: &Path,
    first_member_only: bool,
) -> Result<(recog::RecogSettings<CAMERA_FEATURES>, super::RoleBlobs)> {
    let Nets::Camera(set) = &model.nets else {
        bail!("{}: the model is not a camera-feature model", dir.display());
    };
    let m = &model.manifest;
    let e = m.ensemble.max(1);
    let step = if first_member_only { e } else { 1 };
    let mut buf = vec![0u8; 1 << 16];
    let mut nets = Vec::new();
    for (entry, net) in m.nets.iter().zip(&set.f32).step_by(step) {
        let n = blob::write_f32(net, blob::BlobId::UNSPECIFIED, &mut buf)
            .map_err(|_| VectorError::OutputFull)?;
        nets.push((entry.role, buf[..n].to_vec()));
    }
    if m.norm_mean.len() != CAMERA_FEATURES || m.norm_inv_std.len() != CAMERA_FEATURES {
        bail!("{}: normalisation of another feature count", dir.display());
    }
    let ensemble = if first_member_only { 1 } else { e };
    let settings = recog::RecogSettings {
        fixed: false,
        gate: m.gate,
        norm: PoseNorm {
            mean: core::array::from_fn(|k| m.norm_mean[k]),
            inv_std: core::array::from_fn(|k| m.norm_inv_std[k]),
        },
        decider: m.decider()?,
        ensemble: u8::try_from(ensemble)
            .map_err(|_| anyhow!("{}: ensemble of {ensemble}", dir.display()))?,
    };
    Ok((settings, nets))
}

/// What [`write()`] wrote.
#[derive(Debug)]
pub struct Written {
    /// Stereo frames.
    pub frames: u32,
    /// Bytes of the header (most of it the networks).
    pub header_bytes: usize,
    /// Networks in the header.
    pub networks: usize,
    /// The events the pipeline announced: (frame, gesture).
    pub events: Vec<(u32, u8)>,
    /// The two status bytes (0, 0 when the pipeline was built).
    pub status: [u8; 2],
}

/// Fills the left and the right packed YUYV frame; false at the end of the streams.
pub type NextFrame<'a> = dyn FnMut(&mut Vec<u8>, &mut Vec<u8>) -> Result<bool> + 'a;

/// What the pipeline runs on: stereo frames, `frames` of them.
pub struct Input<'a> {
    /// Fills the left and the right packed YUYV frame; false at the end of the streams.
    pub next: &'a mut NextFrame<'a>,
    /// Where they come from, for errors.
    pub name: &'a str,
    /// Frames to run.
    pub frames: u32,
}

struct Writing<'a, 'i, F: Write> {
    input: Input<'i>,
    file: &'a mut F,
    fa: Vec<u8>,
    fb: Vec<u8>,
    read: u32,
    events: Vec<(u32, u8)>,
    error: Option<anyhow::Error>,
    bar: &'a indicatif::ProgressBar,
}

impl<F: Write> Writing<'_, '_, F> {
    fn put(&mut self, b: &[u8]) -> Result<(), VectorError> {
        self.file.write_all(b).map_err(|e| {
            self.error = Some(anyhow!("writing the sequence: {e}"));
            VectorError::OutputFull
        })
    }
    fn fail(&mut self, e: anyhow::Error) -> VectorError {
        self.error = Some(e);
        VectorError::Truncated
    }
}

impl<F: Write> Stream for Writing<'_, '_, F> {
    fn next_frame(&mut self, frame: &mut [u8]) -> Result<(), VectorError> {
        let t = self.read;
        match (self.input.next)(&mut self.fa, &mut self.fb) {
            Ok(true) => {}
            Err(e) => return Err(self.fail(e)),
            Ok(false) => {
                let e = anyhow!(
                    "{}: the streams end at frame {t}, before the {} frames asked for",
                    self.input.name,
                    self.input.frames
                );
                return Err(self.fail(e));
            }
        }
        let n = self.fa.len();
        if frame.len() != 2 * n || self.fb.len() != n {
            let e = anyhow!("{}: frame {t} is not of the rig's size", self.input.name);
            return Err(self.fail(e));
        }
        frame[..n].copy_from_slice(&self.fa);
        frame[n..].copy_from_slice(&self.fb);
        self.read += 1;
        self.bar.set_position(u64::from(self.read));
        self.put(frame)
    }
    fn record(&mut self, index: u32, record: &[u8], event: Option<u8>) -> Result<(), VectorError> {
        if let Some(g) = event {
            self.events.push((index, g));
        }
        let mut file = |b: &[u8]| self.put(b);
        sequence::write_record(&mut file, record)
    }
}

/// Runs `input` through the board's whole pipeline (`rig`, `params`, `skin`, the model's
/// networks `nets` under `settings`) and writes every frame and its record to `file`.
#[allow(clippy::too_many_arguments)]
pub fn write<F: Write>(
    file: &mut F,
    input: Input<'_>,
    rig: &StereoRig,
    params: &TrackerParams,
    skin: &SkinModel,
    settings: &recog::RecogSettings<CAMERA_FEATURES>,
    nets: &[(Role, &[u8])],
) -> Result<Written> {
    let k = rig.left.intrinsics();
    let (w, h) = (k.width, k.height);
    if usize::from(w) * usize::from(h) > tracker::MAX_TRACKER_PIXELS {
        bail!(
            "the board's pipeline runs at most {} pixels per frame (160x120); {} is {w}x{h} (render it with --size 160x120)",
            tracker::MAX_TRACKER_PIXELS,
            input.name
        );
    }
    let mut header = vec![0u8; 8 << 20];
    let mut hw = Writer::new(&mut header);
    pipeline::encode_pipeline_header(
        &mut hw,
        settings,
        nets,
        rig,
        params,
        skin,
        (w, h),
        input.frames,
    )
    .map_err(|e| anyhow!("encoding the sequence's header: {e}"))?;
    let header_bytes = hw.len();
    let header = &header[..header_bytes];
    let mut start = Vec::new();
    sequence::write_start(
        &mut |b: &[u8]| {
            start.extend_from_slice(b);
            Ok(())
        },
        header,
    )
    .map_err(|e| anyhow!("{e}"))?;
    file.write_all(&start)
        .context("writing the sequence's header")?;
    let bar = indicatif::ProgressBar::new(u64::from(input.frames));
    if let Ok(st) =
        indicatif::ProgressStyle::with_template("{bar:40} frame {pos}/{len} ({per_sec})")
    {
        bar.set_style(st);
    }
    let frames = input.frames;
    let mut wr = Writing {
        input,
        file,
        fa: Vec::new(),
        fb: Vec::new(),
        read: 0,
        events: Vec::new(),
        error: None,
        bar: &bar,
    };
    let mut buffers = super::WorkBuffers::default();
    let mut work = buffers.work();
    let mut frame = vec![0u8; 4 * usize::from(w) * usize::from(h)];
    let mut out = vec![0u8; MAX_RECORD];
    let mut status = [0u8; 2];
    let ran = sequence::run(
        header,
        &mut work,
        &mut frame,
        &mut out,
        &mut status,
        &mut wr,
    );
    bar.finish_and_clear();
    if let Some(e) = wr.error.take() {
        return Err(e);
    }
    let ran = ran.map_err(|e| anyhow!("the pipeline: {e}"))?;
    if ran.frames != frames && status == [0, 0] {
        bail!("the pipeline ran {} of {frames} frames", ran.frames);
    }
    let events = std::mem::take(&mut wr.events);
    let mut end = Vec::new();
    sequence::write_end(
        &mut |b: &[u8]| {
            end.extend_from_slice(b);
            Ok(())
        },
        ran.frames,
        &status[..ran.status_len],
    )
    .map_err(|e| anyhow!("{e}"))?;
    wr.file
        .write_all(&end)
        .context("writing the sequence's end")?;
    wr.file.flush().context("writing the sequence")?;
    Ok(Written {
        frames: ran.frames,
        header_bytes,
        networks: nets.len(),
        events,
        status,
    })
}

/// Stereo frames held in memory as an [`Input`]'s supplier, in order.
pub fn from_memory(
    frames: &[super::StereoFrame],
) -> impl FnMut(&mut Vec<u8>, &mut Vec<u8>) -> Result<bool> + '_ {
    let mut it = frames.iter();
    move |a: &mut Vec<u8>, b: &mut Vec<u8>| {
        Ok(it.next().is_some_and(|(l, r)| {
            a.clone_from(l);
            b.clone_from(r);
            true
        }))
    }
}

/// The vectors' tracker scene (14 stereo 160x120 frames, [`super::tracker_scene`]) through the
/// bundled model — every ensemble member of every role — as a `.gcs` held in memory, with
/// what was written and the bytes of one stereo frame. What the tests damage and check.
pub fn tracker_scene_sequence() -> Result<(Vec<u8>, Written, usize)> {
    let (rig, skin, frames) = super::tracker_scene()?;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/model");
    let model = Model::load(&dir)?;
    let (settings, blobs) = camera_model_nets(&model, &dir, false)?;
    let nets: Vec<_> = blobs.iter().map(|(r, b)| (*r, b.as_slice())).collect();
    let mut next = from_memory(&frames);
    let input = Input {
        next: &mut next,
        name: "the tracker scene",
        frames: u32::try_from(frames.len())?,
    };
    let mut file = Vec::new();
    let params = TrackerParams::default();
    let w = write(&mut file, input, &rig, &params, &skin, &settings, &nets)?;
    let frame_bytes = frames.first().map_or(0, |f| f.0.len() + f.1.len());
    Ok((file, w, frame_bytes))
}

/// The offset of frame `k`'s stored record (after its length field) in a `.gcs` of stereo
/// frames of `frame_bytes` each; `None` past the end.
pub fn record_offset(file: &[u8], frame_bytes: usize, k: usize) -> Option<usize> {
    let u32_at = |at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(file.get(at..at + 4)?.try_into().ok()?) as usize)
    };
    let mut at = 12 + u32_at(8)?;
    for _ in 0..k {
        at += frame_bytes;
        at += 4 + u32_at(at)?;
    }
    let at = at + frame_bytes + 4;
    (at < file.len()).then_some(at)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gesticam_core::vectors::sequence::{CheckBuffers, Checked, Source, check};

    /// Reads a `.gcs` held in memory.
    struct Bytes<'a>(&'a [u8]);

    impl Source for Bytes<'_> {
        fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), VectorError> {
            let (head, rest) = self
                .0
                .split_at_checked(buf.len())
                .ok_or(VectorError::Truncated)?;
            buf.copy_from_slice(head);
            self.0 = rest;
            Ok(())
        }
    }

    fn check_bytes(file: &[u8]) -> Result<Checked, VectorError> {
        let mut header = vec![0u8; 4 << 20];
        let mut frame = vec![0u8; 4 * tracker::MAX_TRACKER_PIXELS];
        let (mut out, mut expected) = (vec![0u8; MAX_RECORD], vec![0u8; MAX_RECORD]);
        let mut buffers = crate::vectors::WorkBuffers::default();
        let mut t = 0u64;
        check(
            &mut Bytes(file),
            CheckBuffers {
                header: &mut header,
                frame: &mut frame,
                out: &mut out,
                expected: &mut expected,
            },
            &mut buffers.work(),
            || {
                t += 1;
                t
            },
        )
    }

    fn scene_sequence() -> (Vec<u8>, Written, usize) {
        tracker_scene_sequence().unwrap()
    }

    #[test]
    fn a_written_sequence_checks_identical_with_every_ensemble_member() {
        let (file, w, _) = scene_sequence();
        assert_eq!(w.frames, 14);
        assert_eq!(w.networks, 42, "14 roles x 3 members");
        assert_eq!(w.status, [0, 0]);
        let c = check_bytes(&file).unwrap();
        assert_eq!(c.frames, 14);
        assert_eq!(c.identical, 14);
        assert!(c.status_identical && c.all_identical());
        assert_eq!(c.events as usize, w.events.len());
        assert!(c.clock > 0);
    }

    #[test]
    fn a_changed_record_is_reported_at_its_frame_and_damage_is_refused() {
        let (file, _, frame_bytes) = scene_sequence();
        let record = record_offset(&file, frame_bytes, 3).unwrap();
        let mut changed = file.clone();
        changed[record + 1] ^= 0x40;
        let c = check_bytes(&changed).unwrap();
        assert_eq!(c.first_mismatch, Some(3));
        assert_eq!(c.identical, 13);
        assert!(!c.all_identical());

        assert_eq!(
            check_bytes(&file[..file.len() - 9]),
            Err(VectorError::Truncated)
        );
        let mut magic = file.clone();
        magic[0] = b'X';
        assert_eq!(check_bytes(&magic), Err(VectorError::BadMagic));
        let mut version = file.clone();
        version[4] = 9;
        assert_eq!(check_bytes(&version), Err(VectorError::Version(9)));
        // the end's frame count must be the header's
        let mut count = file.clone();
        let end = file.len() - 4 - 2 - 4;
        count[end] ^= 1;
        assert_eq!(check_bytes(&count), Err(VectorError::BadInput));
    }

    #[test]
    fn streams_shorter_than_the_frames_asked_for_are_an_error_naming_them() {
        let (rig, skin, frames) = crate::vectors::tracker_scene().unwrap();
        let (settings, blobs) = crate::vectors::bundled_member_nets().unwrap();
        let nets: Vec<_> = blobs.iter().map(|(r, b)| (*r, b.as_slice())).collect();
        let mut next = from_memory(&frames[..3]);
        let input = Input {
            next: &mut next,
            name: "scene/short",
            frames: 5,
        };
        let params = TrackerParams::default();
        let e = write(
            &mut Vec::new(),
            input,
            &rig,
            &params,
            &skin,
            &settings,
            &nets,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("scene/short") && e.contains("end at frame 3"),
            "{e}"
        );
    }
}
