//! `gesticam bench background`: gesticam's background update and OpenCV's MOG2 on the same
//! decoded frames, in one run, one thread each, side by side.
//!
//! The frames are decoded once here; the RGB pixels are handed to OpenCV (as BGR, through a raw
//! file read by `host/scripts/mog2_bench.py`) and, converted to YUYV, to gesticam. Only the
//! model updates are timed (OpenCV's `apply`, gesticam's `update`). Each side runs `repeat`
//! times alternately and the fastest run counts, which damps other load on the machine.

use crate::frontend::background::{ModelKind, Runner};
use crate::frontend::color::rgb_to_yuyv;
use crate::frontend::frames::{YuyvImage, image_files};
use anyhow::{Context, Result, bail};
use gesticam_core::background::BackgroundParams;
use serde::Serialize;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Runs one of the peer's scripts (`host/scripts/NAME`) with `args` and reads the one JSON
/// object it prints; a failing script is an error carrying its stderr.
pub fn peer_script(python: &str, name: &str, args: &[String]) -> Result<serde_json::Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts")
        .join(name);
    let out = Command::new(python)
        .arg(&script)
        .args(args)
        .output()
        .with_context(|| format!("cannot run {python} {}", script.display()))?;
    if !out.status.success() {
        bail!(
            "{}: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    serde_json::from_slice(&out.stdout).with_context(|| format!("{} output", script.display()))
}

/// One side's result.
#[derive(Clone, Debug, Serialize)]
pub struct Side {
    /// What ran.
    pub name: String,
    /// State bytes per pixel (OpenCV: 5 float modes of weight, 3 means, variance).
    pub bytes_per_pixel: usize,
    /// Fastest update time per pixel, ns.
    pub update_ns_per_pixel: f64,
    /// CDnet F-measure over the scored range.
    pub f_measure: f64,
}

/// Runs the comparison on the first `frames` frames of `input`, scoring `range` against
/// `groundtruth`.
pub fn background(
    input: &Path,
    groundtruth: &Path,
    frames: usize,
    range: (usize, usize),
    repeat: usize,
    python: &str,
) -> Result<Vec<Side>> {
    let files = image_files(input)?;
    if frames > files.len() || range.1 > frames {
        bail!(
            "{} has {} frames; asked for {frames} with range up to {}",
            input.display(),
            files.len(),
            range.1
        );
    }
    let mut rgb_all = Vec::new();
    let mut yuyv = Vec::new();
    let (mut w, mut h) = (0u32, 0u32);
    for p in &files[..frames] {
        let img = crate::frontend::frames::load_image_rgb(p)?;
        (w, h) = img.dimensions();
        let mut data = Vec::new();
        rgb_to_yuyv(img.as_raw(), w as usize, h as usize, &mut data);
        rgb_all.extend_from_slice(img.as_raw());
        yuyv.push(YuyvImage {
            name: p.display().to_string(),
            width: w as u16,
            height: h as u16,
            data,
        });
    }
    let raw = std::env::temp_dir().join(format!("gesticam-bench-{}.rgb", std::process::id()));
    std::fs::write(&raw, &rgb_all).with_context(|| format!("cannot write {}", raw.display()))?;
    let pixels = (frames * w as usize * h as usize) as f64;
    let kinds = [ModelKind::Host, ModelKind::Host5, ModelKind::Board];
    let mut best: Vec<Option<Side>> = vec![None; kinds.len() + 1];
    for _ in 0..repeat.max(1) {
        for (i, kind) in kinds.into_iter().enumerate() {
            let mut r = Runner::new(kind, BackgroundParams::default(), w as u16, h as u16)?;
            let mut mask = vec![0u8; (w * h) as usize];
            let mut t = Duration::ZERO;
            let (mut tp, mut fp, mut fneg) = (0u64, 0u64, 0u64);
            for (n, f) in yuyv.iter().enumerate() {
                let t0 = Instant::now();
                r.update(f, &mut mask, None)?;
                t += t0.elapsed();
                if n + 1 >= range.0 && n < range.1 {
                    let gt = crate::frontend::frames::load_image_luma(
                        &groundtruth.join(format!("gt{:06}.png", n + 1)),
                    )?;
                    for (&g, &m) in gt.as_raw().iter().zip(&mask) {
                        match (g, m == 255) {
                            (255, true) => tp += 1,
                            (255, false) => fneg += 1,
                            (0 | 50, true) => fp += 1,
                            _ => {}
                        }
                    }
                }
            }
            let p = tp as f64 / (tp + fp).max(1) as f64;
            let rc = tp as f64 / (tp + fneg).max(1) as f64;
            let side = Side {
                name: format!("gesticam {kind:?}").to_lowercase(),
                bytes_per_pixel: kind.bytes_per_pixel(),
                update_ns_per_pixel: t.as_nanos() as f64 / pixels,
                f_measure: 2.0 * p * rc / (p + rc).max(1e-12),
            };
            if best[i]
                .as_ref()
                .is_none_or(|b| side.update_ns_per_pixel < b.update_ns_per_pixel)
            {
                best[i] = Some(side);
            }
        }
        let v = peer_script(
            python,
            "mog2_bench.py",
            &[
                raw.display().to_string(),
                frames.to_string(),
                h.to_string(),
                w.to_string(),
                groundtruth.display().to_string(),
                range.0.to_string(),
                range.1.to_string(),
            ],
        )?;
        let side = Side {
            name: format!("OpenCV {} MOG2", v["opencv"].as_str().unwrap_or("?")),
            bytes_per_pixel: 5 * 5 * 4,
            update_ns_per_pixel: v["update_ns_per_pixel"].as_f64().unwrap_or(f64::NAN),
            f_measure: v["f_measure"].as_f64().unwrap_or(f64::NAN),
        };
        if best[kinds.len()]
            .as_ref()
            .is_none_or(|b| side.update_ns_per_pixel < b.update_ns_per_pixel)
        {
            best[kinds.len()] = Some(side);
        }
    }
    std::fs::remove_file(&raw).ok();
    Ok(best.into_iter().flatten().collect())
}

/// `gesticam bench blobs`: gesticam's labelling + moments beside OpenCV's
/// `connectedComponentsWithStats` on the same binary masks (255 = set), one thread each.
/// Returns `(gesticam ns/px, gesticam components, OpenCV ns/px, OpenCV components, OpenCV version)`.
pub fn blobs(
    masks_dir: &Path,
    frames: usize,
    repeat: usize,
    python: &str,
) -> Result<(f64, u64, f64, u64, String)> {
    use gesticam_core::blobs::{self as gb, BlobParams, Blobs};
    use gesticam_core::image::{LabelMapMut, Mask};
    let files = image_files(masks_dir)?;
    let files = &files[..frames.min(files.len())];
    let mut masks = Vec::new();
    let (mut w, mut h) = (0u32, 0u32);
    for p in files {
        let m = crate::frontend::frames::load_image_luma(p)?;
        (w, h) = m.dimensions();
        masks.extend(m.as_raw().iter().map(|&v| if v == 255 { 255u8 } else { 0 }));
    }
    let n = (w * h) as usize;
    let (wu, hu) = (w as u16, h as u16);
    let mut labels = vec![0u16; n];
    let mut parent = vec![0u16; gb::scratch_len(wu, hu)];
    let mut area = vec![0u32; gb::scratch_len(wu, hu)];
    let mut out = Blobs::<256>::default();
    // every component, as OpenCV reports every component: no hysteresis, no size filter
    let p = BlobParams {
        t_low: 1,
        t_high: 1,
        min_area: 1,
    };
    let mut best = f64::INFINITY;
    let mut comps = 0u64;
    let raw = std::env::temp_dir().join(format!("gesticam-cc-{}.raw", std::process::id()));
    std::fs::write(&raw, &masks).with_context(|| format!("cannot write {}", raw.display()))?;
    let mut cv_best = f64::INFINITY;
    let (mut cv_comps, mut cv_version) = (0u64, String::new());
    for _ in 0..repeat.max(1) {
        let mut t = Duration::ZERO;
        comps = 0;
        for m in masks.chunks_exact(n) {
            let img = Mask::new(m, wu, hu, w as usize)?;
            let mut l = LabelMapMut::new(&mut labels, wu, hu, w as usize)?;
            let t0 = Instant::now();
            gb::label(&img, &p, &mut l, &mut parent, &mut area, &mut out)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            t += t0.elapsed();
            comps += (out.list.len() as u32 + out.dropped) as u64;
        }
        best = best.min(t.as_nanos() as f64 / masks.len() as f64);
        let v = peer_script(
            python,
            "cc_bench.py",
            &[
                raw.display().to_string(),
                (masks.len() / n).to_string(),
                h.to_string(),
                w.to_string(),
            ],
        )?;
        cv_best = cv_best.min(v["ns_per_pixel"].as_f64().unwrap_or(f64::NAN));
        cv_comps = v["components"].as_u64().unwrap_or(0);
        cv_version = v["opencv"].as_str().unwrap_or("?").to_string();
    }
    std::fs::remove_file(&raw).ok();
    Ok((best, comps, cv_best, cv_comps, cv_version))
}
