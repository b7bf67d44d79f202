//! `gesticam bench pipeline`: the whole pipeline per stereo frame, stage by stage, beside
//! OpenCV's MOG2 alone on the same two frames, in one run, one thread each.
//!
//! The stereo frames are decoded once into memory (the first `frames` of a scene's sequences,
//! in order). gesticam's side times both cameras' front ends alone (background, skin, blobs,
//! hypotheses), then the whole stereo tracker (front ends, locator, arm filters), then the
//! camera features and the gesture networks of a model on the tracker's output. OpenCV's side
//! (`host/scripts/mog2_pair_bench.py`) runs one MOG2 per camera on the same frames converted to
//! RGB. Each side runs `repeat` times alternately and the fastest run counts.

use super::eval::{packed, run_stream_frames};
use super::frontend_eval::OwnedBuffers;
use super::recognize::TrackedFeatures;
use super::scenes::Scene;
use crate::frontend::bench::peer_script;
use crate::recognition::model::Model;
use anyhow::{Context, Result, anyhow, bail};
use gesticam_core::pipeline::frontend::FrontEnd;
use gesticam_core::pipeline::tracker::TrackerParams;
use gesticam_core::skin::SkinModel;
use serde::Serialize;

use std::time::Instant;

/// ms per stereo frame of each part (the fastest of the runs).
#[derive(Clone, Debug, Serialize)]
pub struct PipelineBench {
    /// Stereo frames timed per run.
    pub frames: usize,
    /// Image size.
    pub width: u16,
    /// Image size.
    pub height: u16,
    /// Both cameras' front ends alone.
    pub frontends_ms: f64,
    /// The stereo tracker: front ends, locator, arm filters.
    pub tracker_ms: f64,
    /// The camera features and the gesture networks on the tracker's output (NaN without a
    /// model).
    pub recognition_ms: f64,
    /// The whole pipeline: tracker and recognition.
    pub pipeline_ms: f64,
    /// OpenCV MOG2 alone, one per camera, on the same frames.
    pub opencv_mog2_ms: f64,
    /// Its version.
    pub opencv: String,
}

/// Runs the comparison on the first `frames` stereo frames of `scene`.
pub fn pipeline(
    scene: &Scene,
    frames: usize,
    repeat: usize,
    skin: &SkinModel,
    params: &TrackerParams,
    model: Option<&Model>,
    python: &str,
) -> Result<PipelineBench> {
    let (w, h) = (
        scene.rig.left.intrinsics().width,
        scene.rig.left.intrinsics().height,
    );
    let mut pairs: Vec<(Vec<u8>, Vec<u8>)> = Vec::new();
    'seqs: for name in &scene.names {
        let mut seq = scene.sequence(name)?;
        loop {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            if pairs.len() == frames || !seq.left.next_into(&mut a)? {
                break;
            }
            if !seq.right.next_into(&mut b)? {
                bail!("{name}: the right stream is shorter than the left");
            }
            pairs.push((a, b));
        }
        if pairs.len() == frames {
            break 'seqs;
        }
    }
    if pairs.len() < frames {
        bail!(
            "{} holds {} stereo frames; asked for {frames}",
            scene.dir.display(),
            pairs.len()
        );
    }
    // the OpenCV side's frames: the same YUYV frames as RGB, left and right interleaved
    let mut rgb = Vec::with_capacity(frames * 2 * w as usize * h as usize * 3);
    for (a, b) in &pairs {
        for f in [a, b] {
            rgb.extend_from_slice(
                crate::synth::output::yuyv_to_rgb(f, w as usize, h as usize).as_raw(),
            );
        }
    }
    let raw = std::env::temp_dir().join(format!("gesticam-pipeline-{}.rgb", std::process::id()));
    std::fs::write(&raw, &rgb).with_context(|| format!("cannot write {}", raw.display()))?;
    let n = frames.max(1) as f64;
    // fastest front ends, tracker, recognition
    let mut best = [f64::INFINITY; 3];
    let (mut cv_best, mut version) = (f64::INFINITY, String::new());
    for _ in 0..repeat.max(1) {
        // the front ends alone
        let (mut bl, mut br) = (
            OwnedBuffers::new::<2, 1, 1>(w, h),
            OwnedBuffers::new::<2, 1, 1>(w, h),
        );
        let mut fl = FrontEnd::<2, 1, 1>::new(bl.lend(), w, h, skin.clone(), &params.frontend)
            .map_err(|e| anyhow!("front end: {e}"))?;
        let mut fr = FrontEnd::<2, 1, 1>::new(br.lend(), w, h, skin.clone(), &params.frontend)
            .map_err(|e| anyhow!("front end: {e}"))?;
        let t0 = Instant::now();
        for (t, (a, b)) in pairs.iter().enumerate() {
            fl.push(&packed(a, (w, h), t)?)
                .map_err(|e| anyhow!("frame {t}: {e}"))?;
            fr.push(&packed(b, (w, h), t)?)
                .map_err(|e| anyhow!("frame {t}: {e}"))?;
        }
        best[0] = best[0].min(t0.elapsed().as_secs_f64() * 1e3 / n);
        // the tracker, then features and networks on its outputs
        let mut outs = Vec::with_capacity(frames);
        let secs = run_stream_frames::<2, 1, 1>(&scene.rig, &pairs, skin, params, |o| {
            outs.push(*o);
        })?;
        best[1] = best[1].min(secs * 1e3 / n);
        if let Some(m) = model {
            let mut tf = TrackedFeatures::new(&scene.rig, params.arms.ratios);
            let t0 = Instant::now();
            m.online(|push| {
                for o in &outs {
                    std::hint::black_box(push(tf.push(o).as_ref()));
                }
            })?;
            best[2] = best[2].min(t0.elapsed().as_secs_f64() * 1e3 / n);
        }
        let v = peer_script(
            python,
            "mog2_pair_bench.py",
            &[
                raw.display().to_string(),
                frames.to_string(),
                h.to_string(),
                w.to_string(),
            ],
        )?;
        cv_best = cv_best.min(v["ms_per_stereo_frame"].as_f64().unwrap_or(f64::NAN));
        version = v["opencv"].as_str().unwrap_or("?").to_string();
    }
    std::fs::remove_file(&raw).ok();
    let recognition = model.map(|_| best[2]);
    Ok(PipelineBench {
        frames,
        width: w,
        height: h,
        frontends_ms: best[0],
        tracker_ms: best[1],
        recognition_ms: recognition.unwrap_or(f64::NAN),
        pipeline_ms: best[1] + recognition.unwrap_or(0.0),
        opencv_mog2_ms: cv_best,
        opencv: version,
    })
}
