//! `gesticam background run|eval`: the background stage on image folders or Y4M files, scored
//! with the CDnet rules.

use crate::frontend::frames::{FrameSource, YuyvImage, image_files};
use anyhow::{Context, Result, bail};
use gesticam_core::background::{
    BackgroundError, BackgroundParams, BoardBackground, FrameStats, HostBackground, HostBackground5,
};
use gesticam_core::image::{MaskMut, YuyvFrame};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Which compiled configuration of the model runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// 3 modes over Y, U, V: 30 bytes/pixel, the host configuration.
    Host,
    /// 5 modes over Y, U, V (OpenCV MOG2's mixture size): 50 bytes/pixel.
    Host5,
    /// 2 luminance modes: 12 bytes/pixel, the board configuration.
    Board,
}

impl ModelKind {
    /// State bytes per pixel.
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            ModelKind::Host => HostBackground::BYTES_PER_PIXEL,
            ModelKind::Host5 => HostBackground5::BYTES_PER_PIXEL,
            ModelKind::Board => BoardBackground::BYTES_PER_PIXEL,
        }
    }
}

/// Reads a background parameter file (TOML; any subset of [`BackgroundParams`]' fields).
pub fn load_params(path: Option<&Path>) -> Result<BackgroundParams> {
    let Some(path) = path else {
        return Ok(BackgroundParams::default());
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// A model of either configuration over its own storage.
pub struct Runner {
    kind: ModelKind,
    storage: Vec<u16>,
    params: BackgroundParams,
    width: u16,
    height: u16,
    frames: u32,
}

impl Runner {
    /// A fresh model for `width`x`height` frames; parameters are checked here.
    pub fn new(kind: ModelKind, params: BackgroundParams, width: u16, height: u16) -> Result<Self> {
        let len = match kind {
            ModelKind::Host => HostBackground::storage_len(width, height),
            ModelKind::Host5 => HostBackground5::storage_len(width, height),
            ModelKind::Board => BoardBackground::storage_len(width, height),
        };
        let mut r = Runner {
            kind,
            storage: vec![0; len],
            params,
            width,
            height,
            frames: 0,
        };
        // validate now, so a bad parameter is reported before any work
        r.with_model(|_| Ok(FrameStats::default()))?;
        Ok(r)
    }

    fn with_model(
        &mut self,
        f: impl FnOnce(
            &mut dyn FnMut(
                &YuyvFrame<'_>,
                &mut MaskMut<'_>,
                Option<&mut MaskMut<'_>>,
            ) -> Result<FrameStats, BackgroundError>,
        ) -> Result<FrameStats, BackgroundError>,
    ) -> Result<FrameStats> {
        // The model borrows the storage; it is rebuilt around the same storage each call and
        // its frame counter restored, so the state carries over between frames.
        let (w, h, p, frames) = (self.width, self.height, self.params, self.frames);
        let res = match self.kind {
            ModelKind::Host => {
                let mut m = HostBackground::resume(&mut self.storage, w, h, &p, frames)?;
                f(&mut |a, b, c| m.update(a, b, c))
            }
            ModelKind::Host5 => {
                let mut m = HostBackground5::resume(&mut self.storage, w, h, &p, frames)?;
                f(&mut |a, b, c| m.update(a, b, c))
            }
            ModelKind::Board => {
                let mut m = BoardBackground::resume(&mut self.storage, w, h, &p, frames)?;
                f(&mut |a, b, c| m.update(a, b, c))
            }
        };
        Ok(res?)
    }

    /// Learns and classifies one frame.
    pub fn update(
        &mut self,
        frame: &YuyvImage,
        mask: &mut [u8],
        prob: Option<&mut [u8]>,
    ) -> Result<FrameStats> {
        let (w, h) = (self.width, self.height);
        let yf = YuyvFrame::packed(&frame.data, frame.width, frame.height)
            .map_err(|e| anyhow::anyhow!("{}: {e}", frame.name))?;
        let mut m = MaskMut::new(mask, w, h, w as usize)?;
        let mut pm = match prob {
            Some(p) => Some(MaskMut::new(p, w, h, w as usize)?),
            None => None,
        };
        let s = self
            .with_model(|up| up(&yf, &mut m, pm.as_mut()))
            .with_context(|| format!("frame {}", frame.name))?;
        self.frames += 1;
        Ok(s)
    }
}

/// `background run`: one PNG mask per input frame, named after it.
pub fn run(
    input: &Path,
    output: &Path,
    kind: ModelKind,
    params: BackgroundParams,
    prob_dir: Option<&Path>,
) -> Result<()> {
    let mut src = FrameSource::open(input)?;
    std::fs::create_dir_all(output)
        .with_context(|| format!("cannot create {}", output.display()))?;
    if let Some(p) = prob_dir {
        std::fs::create_dir_all(p).with_context(|| format!("cannot create {}", p.display()))?;
    }
    let bar = match src.len_hint() {
        Some(n) => indicatif::ProgressBar::new(n as u64),
        None => indicatif::ProgressBar::new_spinner(),
    };
    let mut state: Option<(Runner, Vec<u8>, Vec<u8>)> = None;
    let mut n = 0usize;
    while let Some(f) = src.next_frame()? {
        let (w, h) = (f.width, f.height);
        let (r, mask, prob) = match &mut state {
            Some(s) => s,
            None => {
                let px = w as usize * h as usize;
                state.insert((
                    Runner::new(kind, params, w, h)?,
                    vec![0u8; px],
                    vec![0u8; px],
                ))
            }
        };
        r.update(&f, mask, prob_dir.map(|_| prob.as_mut_slice()))?;
        let stem = Path::new(&f.name)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let out = output.join(format!("{stem}.png"));
        image::GrayImage::from_raw(w as u32, h as u32, mask.clone())
            .context("mask size")?
            .save(&out)
            .with_context(|| format!("cannot write {}", out.display()))?;
        if let Some(pd) = prob_dir {
            let out = pd.join(format!("{stem}.png"));
            image::GrayImage::from_raw(w as u32, h as u32, prob.clone())
                .context("probability size")?
                .save(&out)
                .with_context(|| format!("cannot write {}", out.display()))?;
        }
        n += 1;
        bar.inc(1);
    }
    bar.finish_and_clear();
    if n == 0 {
        bail!("{}: no frames", input.display());
    }
    println!("wrote {n} masks to {}", output.display());
    Ok(())
}

/// CDnet scores and speed of one evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Model configuration.
    pub model: ModelKind,
    /// State bytes per pixel.
    pub bytes_per_pixel: usize,
    /// Frames scored.
    pub frames_scored: usize,
    /// TP / (TP + FP).
    pub precision: f64,
    /// TP / (TP + FN).
    pub recall: f64,
    /// 2PR / (P + R).
    pub f_measure: f64,
    /// Model update alone, frames already decoded, one thread: ns per pixel.
    pub update_ns_per_pixel: f64,
    /// End to end (decode, convert, update, score) per frame, ms.
    pub ms_per_frame: f64,
}

/// Parses `A:B` (inclusive, 1-based frame numbers).
pub fn parse_range(s: &str) -> Result<(usize, usize)> {
    let (a, b) = s
        .split_once(':')
        .context("range must be FIRST:LAST, e.g. 470:1000")?;
    let (a, b): (usize, usize) = (
        a.trim().parse().context("range start")?,
        b.trim().parse().context("range end")?,
    );
    if a == 0 || b < a {
        bail!("range {s}: need 1 ≤ FIRST ≤ LAST");
    }
    Ok((a, b))
}

/// `background eval`: runs every frame of `input` (learning from the first), scores frames
/// `range` against `groundtruth` by the CDnet rules (255 foreground; 0 and 50 background; 85 and
/// 170 not scored; our 127 shadows count as background).
pub fn eval(
    input: &Path,
    groundtruth: &Path,
    range: (usize, usize),
    kind: ModelKind,
    params: BackgroundParams,
    quiet: bool,
) -> Result<EvalReport> {
    let t_all = Instant::now();
    let files = image_files(input)?;
    let gts = image_files(groundtruth)?;
    if range.1 > files.len() {
        bail!(
            "range ends at frame {} but {} has {} frames",
            range.1,
            input.display(),
            files.len()
        );
    }
    if gts.len() < range.1 {
        bail!(
            "range ends at frame {} but {} has {} ground-truth masks",
            range.1,
            groundtruth.display(),
            gts.len()
        );
    }
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(files.len() as u64)
    };
    // Frames are decoded one at a time (memory stays one frame); only the update is timed.
    let first = crate::frontend::frames::load_image(&files[0])?;
    let (w, h) = (first.width, first.height);
    let mut r = Runner::new(kind, params, w, h)?;
    let mut mask = vec![0u8; w as usize * h as usize];
    let (mut tp, mut fp, mut fneg) = (0u64, 0u64, 0u64);
    let mut update_time = Duration::ZERO;
    let mut next = Some(first);
    for (i, path) in files.iter().enumerate() {
        let f = match next.take() {
            Some(f) => f,
            None => crate::frontend::frames::load_image(path)?,
        };
        bar.inc(1);
        let f = &f;
        if (f.width, f.height) != (w, h) {
            bail!(
                "{}: frame is {}x{}, the first is {w}x{h}",
                f.name,
                f.width,
                f.height
            );
        }
        let t = Instant::now();
        r.update(f, &mut mask, None)?;
        update_time += t.elapsed();
        let n = i + 1;
        if n < range.0 || n > range.1 {
            continue;
        }
        let gt_path: &PathBuf = &gts[i];
        let gt = crate::frontend::frames::load_image_luma(gt_path).context("ground truth")?;
        if gt.dimensions() != (w as u32, h as u32) {
            bail!(
                "{}: ground truth is {:?}, frames are {w}x{h}",
                gt_path.display(),
                gt.dimensions()
            );
        }
        for (&g, &m) in gt.as_raw().iter().zip(&mask) {
            let fg = m == 255;
            match g {
                255 => {
                    if fg {
                        tp += 1
                    } else {
                        fneg += 1
                    }
                }
                0 | 50 if fg => fp += 1,
                _ => {}
            }
        }
    }
    bar.finish_and_clear();
    let precision = tp as f64 / (tp + fp).max(1) as f64;
    let recall = tp as f64 / (tp + fneg).max(1) as f64;
    let f_measure = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    let pixels = files.len() as f64 * w as f64 * h as f64;
    Ok(EvalReport {
        model: kind,
        bytes_per_pixel: kind.bytes_per_pixel(),
        frames_scored: range.1 - range.0 + 1,
        precision,
        recall,
        f_measure,
        update_ns_per_pixel: update_time.as_nanos() as f64 / pixels,
        ms_per_frame: t_all.elapsed().as_secs_f64() * 1e3 / files.len() as f64,
    })
}
