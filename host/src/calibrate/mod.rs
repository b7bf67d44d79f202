//! Calibration on the host: chessboard images or correspondence CSVs (or an OpenCV
//! calibration) in, a calibration report and a rig file out (`gesticam calibrate`).
//!
//! ```text
//! gesticam calibrate --pattern 9x6 --square-mm 30 --left 'left*.jpg' [--right 'right*.jpg'] --out rig.toml [--json]
//! gesticam calibrate --points left.csv [--points-right right.csv] --image-size 640x480 --out rig.toml
//! gesticam calibrate --import-opencv intrinsics.yml extrinsics.yml --image-size 640x480 --out rig.toml
//! ```
//!
//! Images are paired in sorted file-name order; an image whose board is not found is reported
//! (file and reason) and left out — with `--strict` it is an error. `--json` prints one object
//! (see [`report_json`]); otherwise a report like Bouguet's toolbox prints. Every failure is one
//! line naming the file and what is wrong.

use anyhow::{Result, anyhow, bail};
use clap::Args;
use gesticam_calib::chessboard::{DetectParams, Pattern};
use gesticam_calib::lm::LmParams;
use gesticam_calib::mono::{self, CalibOptions, CameraCalibration, View};
use gesticam_calib::opencv_yaml::{self, OpenCvStereo};
use gesticam_calib::stereo::{self, StereoCalibration, StereoOptions};
use gesticam_calib::{camera_file, points_csv, rig_file};
use gesticam_core::camera::StereoRig;
use std::path::{Path, PathBuf};

pub mod inputs;
pub mod report;

pub use inputs::expand;
use inputs::{Detected, detect_all};
use report::draw_all;
pub use report::{report_json, report_text};

/// Arguments of `gesticam calibrate`.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Inner corners of the chessboard, COLSxROWS.
    #[arg(long, default_value = "9x6")]
    pub pattern: String,
    /// Side of one square in mm.
    #[arg(long, default_value_t = 30.0)]
    pub square_mm: f64,
    /// Left (reference) camera images: a quoted glob ('left*.jpg') or a list of files.
    #[arg(long, num_args = 1..)]
    pub left: Vec<String>,
    /// Right camera images, paired with --left in sorted order.
    #[arg(long, num_args = 1..)]
    pub right: Vec<String>,
    /// Left camera correspondences: CSV `view,X,Y,Z,u,v` (Z = 0, planar target).
    #[arg(long)]
    pub points: Option<PathBuf>,
    /// Right camera correspondences (views paired with --points by view id).
    #[arg(long)]
    pub points_right: Option<PathBuf>,
    /// mm per unit of the CSV object points (rig translations are in mm).
    #[arg(long, default_value_t = 1.0)]
    pub points_unit_mm: f64,
    /// An OpenCV stereo calibration (FileStorage YAML with M1 D1 M2 D2 R T; T in mm), one file or
    /// intrinsics.yml + extrinsics.yml. Needs --image-size.
    #[arg(long, num_args = 1..=2)]
    pub import_opencv: Vec<PathBuf>,
    /// Image size WIDTHxHEIGHT for --points and --import-opencv.
    #[arg(long)]
    pub image_size: Option<String>,
    /// Distortion terms estimated, of k1,k2,p1,p2,k3 (the rest held at zero); `none` for none.
    #[arg(long, default_value = "k1,k2,p1,p2,k3")]
    pub distortion: String,
    /// Estimate the skew too (default: held at zero, as OpenCV and Bouguet do).
    #[arg(long)]
    pub skew: bool,
    /// Keep each camera's mono intrinsics fixed in the stereo refinement.
    #[arg(long)]
    pub fix_intrinsics: bool,
    /// Height of the left camera above the floor in mm (the thesis's one set-up input).
    #[arg(long, default_value_t = 0.0)]
    pub height_mm: f32,
    /// Where to write the rig file (TOML); for one camera, its camera file (TOML, the rig's
    /// camera section).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the board's postcard blob of the rig here (needs a pair).
    #[arg(long)]
    pub blob: Option<PathBuf>,
    /// Also write the calibration as OpenCV FileStorage YAML (a pair: M1 D1 M2 D2 R T, T in mm;
    /// one camera: camera_matrix, distortion_coefficients as OpenCV's calibration sample).
    #[arg(long)]
    pub export_opencv: Option<PathBuf>,
    /// Write one PNG per view with detected corners and reprojections into this folder.
    #[arg(long)]
    pub draw: Option<PathBuf>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    pub json: bool,
    /// Fail when any image's board is not found (default: report it and go on). On the
    /// command line this is the global `gesticam --strict`.
    #[arg(skip)]
    pub strict: bool,
    /// Sub-pixel window half size (the window is 2n+1 square; OpenCV's winSize is this n).
    #[arg(long, default_value_t = 5)]
    pub subpix_half_window: usize,
    /// Gaussian blur before corner detection, pixels.
    #[arg(long, default_value_t = 1.5)]
    pub blur_sigma: f32,
    /// Sub-pixel refinement: most iterations per corner.
    #[arg(long, default_value_t = 30)]
    pub subpix_iterations: u32,
    /// Sub-pixel refinement: stop when a step is shorter than this, pixels.
    #[arg(long, default_value_t = 0.01)]
    pub subpix_epsilon: f32,
    /// Radius of the X-junction ring test, pixels.
    #[arg(long, default_value_t = 4.0)]
    pub ring_radius: f32,
    /// Smallest dark/bright grey-level difference around a corner (0–255).
    #[arg(long, default_value_t = 20.0)]
    pub min_contrast: f32,
    /// Also search images averaged over 2x2, 4x4, … blocks up to this factor.
    #[arg(long, default_value_t = 8)]
    pub max_downscale: usize,
    /// Also refuse views whose orientations are this alike (Zhang's system σ(n−1)/σ1, in
    /// [0, 1); 0 = off). An explicit override: the default refusal is --max-relative-3sigma.
    #[arg(long, default_value_t = 0.0)]
    pub min_view_diversity: f64,
    /// Refuse the views when a 3σ of fx or fy exceeds this fraction of the value, or of cx or
    /// cy this fraction of half the image size (the views do not determine it), > 0.
    #[arg(long, default_value_t = 0.10)]
    pub max_relative_3sigma: f64,
    /// Warn, naming the parameter, when a 3σ exceeds this fraction, in (0, --max-relative-3sigma].
    #[arg(long, default_value_t = 0.03)]
    pub warn_relative_3sigma: f64,
    /// The two gates judge the 3σ at no less than this corner noise (σ per axis, px), ≥ 0.
    #[arg(long, default_value_t = 0.1)]
    pub gate_noise_floor_px: f64,
    /// Most Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = 200)]
    pub max_iterations: usize,
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let [w, h] = crate::cli::parse_size("--image-size", s)?;
    Ok((w.into(), h.into()))
}

/// Parses `--distortion`: which of `[k1, k2, p1, p2, k3]` are estimated.
pub fn parse_distortion(s: &str) -> Result<[bool; 5]> {
    let names = ["k1", "k2", "p1", "p2", "k3"];
    let mut out = [false; 5];
    if s.trim() == "none" {
        return Ok(out);
    }
    for t in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let i = names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(t))
            .ok_or_else(|| anyhow!("--distortion: unknown term {t:?} (use k1,k2,p1,p2,k3)"))?;
        out[i] = true;
    }
    Ok(out)
}

/// Everything a calibration run produced, for the reports.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Left first; after stereo refinement for a pair.
    pub cameras: Vec<CameraCalibration>,
    /// The views each camera was calibrated on (for a pair: the common ones, in pair order).
    pub views: Vec<Vec<View>>,
    /// The image of each view, when calibrated from images.
    pub images: Vec<Vec<Option<PathBuf>>>,
    /// The stereo calibration of a pair.
    pub stereo: Option<StereoCalibration>,
    /// Images left out and why (the reason names the file).
    pub failures: Vec<(PathBuf, String)>,
    /// The rig written, for a pair.
    pub rig: Option<StereoRig>,
    /// Corner detection time per image (decoded image in, refined corners out), seconds.
    pub detect_s: Vec<f64>,
    unit: &'static str,
    unit_mm: f64,
    cols: usize,
}

#[derive(clap::Parser)]
struct Standalone {
    #[command(flatten)]
    args: CalibrateArgs,
}

impl CalibrateArgs {
    /// Parses arguments as `gesticam calibrate` would (the first item is the program name).
    pub fn try_parse_from<I, T>(args: I) -> Result<CalibrateArgs, clap::Error>
    where
        I: IntoIterator<Item = T>,
        T: Into<std::ffi::OsString> + Clone,
    {
        use clap::Parser;
        Standalone::try_parse_from(args).map(|s| s.args)
    }
}

fn select_poses(c: &CameraCalibration, idx: &[usize]) -> CameraCalibration {
    CameraCalibration {
        poses: idx.iter().map(|&i| c.poses[i]).collect(),
        per_view_rms_px: idx.iter().map(|&i| c.per_view_rms_px[i]).collect(),
        ..c.clone()
    }
}

/// The right camera's views and the pairs `(left index, right index)`.
type RightViews = (Vec<View>, Vec<(usize, usize)>);
/// Cameras, their views, and the stereo calibration of a pair.
type Calibrated = (
    Vec<CameraCalibration>,
    Vec<Vec<View>>,
    Option<StereoCalibration>,
);

/// Calibrates mono or stereo from views; `pairs[i] = (left index, right index)`.
fn calibrate_views(
    labels: [String; 2],
    left: Vec<View>,
    right: Option<RightViews>,
    size_l: (u32, u32),
    size_r: (u32, u32),
    opts: &CalibOptions,
    sopts: &StereoOptions,
) -> Result<Calibrated> {
    let cl = mono::calibrate(&left, size_l.0, size_l.1, opts)
        .map_err(|e| anyhow!("{}: {e}", labels[0]))?;
    let Some((right, pairs)) = right else {
        return Ok((vec![cl], vec![left], None));
    };
    let cr = mono::calibrate(&right, size_r.0, size_r.1, opts)
        .map_err(|e| anyhow!("{}: {e}", labels[1]))?;
    let li: Vec<usize> = pairs.iter().map(|p| p.0).collect();
    let ri: Vec<usize> = pairs.iter().map(|p| p.1).collect();
    let lv: Vec<View> = li.iter().map(|&i| left[i].clone()).collect();
    let rv: Vec<View> = ri.iter().map(|&i| right[i].clone()).collect();
    let s = stereo::calibrate(
        &lv,
        &rv,
        &select_poses(&cl, &li),
        &select_poses(&cr, &ri),
        sopts,
    )
    .map_err(|e| anyhow!("stereo, {} and {}: {e}", labels[0], labels[1]))?;
    Ok((vec![s.left.clone(), s.right.clone()], vec![lv, rv], Some(s)))
}

fn run_images(a: &CalibrateArgs, opts: &CalibOptions, sopts: &StereoOptions) -> Result<Outcome> {
    let pattern = Pattern::parse(&a.pattern).map_err(|e| anyhow!("--pattern: {e}"))?;
    if !(a.square_mm > 0.0 && a.square_mm.is_finite()) {
        bail!("--square-mm {} must be a positive length", a.square_mm);
    }
    let dp = DetectParams {
        blur_sigma_px: a.blur_sigma,
        ring_radius_px: a.ring_radius,
        min_contrast: a.min_contrast,
        max_downscale: a.max_downscale,
        subpix: gesticam_calib::subpix::SubPixParams {
            half_window: a.subpix_half_window,
            max_iterations: a.subpix_iterations,
            epsilon_px: a.subpix_epsilon,
        },
        ..Default::default()
    };
    if let Err(gesticam_calib::chessboard::DetectError::BadParameter {
        name,
        value,
        allowed,
    }) = dp.check()
    {
        let flag = match name {
            "blur_sigma_px" => "--blur-sigma",
            "ring_radius_px" => "--ring-radius",
            "min_contrast" => "--min-contrast",
            "max_downscale" => "--max-downscale",
            "subpix.half_window" => "--subpix-half-window",
            "subpix.max_iterations" => "--subpix-iterations",
            "subpix.epsilon_px" => "--subpix-epsilon",
            other => other,
        };
        bail!("{flag} {value} is outside {allowed}");
    }
    let lp = expand(&a.left, "--left")?;
    let rp = expand(&a.right, "--right")?;
    if !rp.is_empty() && rp.len() != lp.len() {
        bail!(
            "--left gives {} images but --right {}: pairs need the same count",
            lp.len(),
            rp.len()
        );
    }
    let bar = indicatif::ProgressBar::new((lp.len() + rp.len()) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("detecting {bar:30} {pos}/{len} {wide_msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let dl = detect_all(&lp, pattern, a.square_mm, &dp, &bar)?;
    let dr = if rp.is_empty() {
        None
    } else {
        Some(detect_all(&rp, pattern, a.square_mm, &dp, &bar)?)
    };
    bar.finish_and_clear();
    let mut detect_s = dl.detect_s.clone();
    if let Some(d) = &dr {
        detect_s.extend(&d.detect_s);
    }
    let mut failures = dl.failures.clone();
    if let Some(d) = &dr {
        failures.extend(d.failures.clone());
    }
    if a.strict && !failures.is_empty() {
        let (f, why) = &failures[0];
        bail!(
            "{why} (--strict; {} image(s) failed, first {})",
            failures.len(),
            f.display()
        );
    }
    let compact = |d: &Detected| -> (Vec<View>, Vec<Option<usize>>, Vec<PathBuf>) {
        let mut v = Vec::new();
        let mut idx = Vec::new();
        let mut paths = Vec::new();
        for x in &d.views {
            match x {
                Some((view, p)) => {
                    idx.push(Some(v.len()));
                    v.push(view.clone());
                    paths.push(p.clone());
                }
                None => idx.push(None),
            }
        }
        (v, idx, paths)
    };
    let (lv, lidx, lpaths) = compact(&dl);
    if lv.len() < mono::MIN_VIEWS {
        bail!(
            "left camera ({}): the board was found in {} of {} images, calibration needs at least {}{}",
            a.left.join(" "),
            lv.len(),
            lp.len(),
            mono::MIN_VIEWS,
            failures
                .first()
                .map(|(_, w)| format!(" (e.g. {w})"))
                .unwrap_or_default()
        );
    }
    let size_l = dl.size.unwrap_or((0, 0));
    let (right, size_r, rpaths) = match &dr {
        None => (None, size_l, Vec::new()),
        Some(d) => {
            let (rv, ridx, rpaths) = compact(d);
            let pairs: Vec<(usize, usize)> = lidx
                .iter()
                .zip(&ridx)
                .filter_map(|(l, r)| Some(((*l)?, (*r)?)))
                .collect();
            (Some((rv, pairs)), d.size.unwrap_or(size_l), rpaths)
        }
    };
    let pair_paths: Option<(Vec<PathBuf>, Vec<PathBuf>)> = right.as_ref().map(|(_, pairs)| {
        (
            pairs.iter().map(|p| lpaths[p.0].clone()).collect(),
            pairs.iter().map(|p| rpaths[p.1].clone()).collect(),
        )
    });
    let labels = [
        format!("left camera ({})", a.left.join(" ")),
        format!("right camera ({})", a.right.join(" ")),
    ];
    let (cameras, views, stereo) = calibrate_views(labels, lv, right, size_l, size_r, opts, sopts)?;
    let images = match pair_paths {
        Some((l, r)) => vec![
            l.into_iter().map(Some).collect(),
            r.into_iter().map(Some).collect(),
        ],
        None => vec![lpaths.into_iter().map(Some).collect()],
    };
    Ok(Outcome {
        cameras,
        views,
        images,
        stereo,
        failures,
        rig: None,
        detect_s,
        unit: "mm",
        unit_mm: 1.0,
        cols: pattern.cols,
    })
}

fn run_points(a: &CalibrateArgs, opts: &CalibOptions, sopts: &StereoOptions) -> Result<Outcome> {
    let size = parse_size(
        a.image_size
            .as_deref()
            .ok_or_else(|| anyhow!("--points needs --image-size WIDTHxHEIGHT"))?,
    )?;
    if !(a.points_unit_mm > 0.0 && a.points_unit_mm.is_finite()) {
        bail!("--points-unit-mm {} must be positive", a.points_unit_mm);
    }
    let Some(lpath) = &a.points else {
        bail!("no input: give --left images, --points CSV or --import-opencv YAML");
    };
    let l = points_csv::load(lpath).map_err(|e| anyhow!(e))?;
    let lv: Vec<View> = l.iter().map(|(_, v)| v.clone()).collect();
    let right = match &a.points_right {
        None => None,
        Some(rpath) => {
            let r = points_csv::load(rpath).map_err(|e| anyhow!(e))?;
            let pairs: Vec<(usize, usize)> = l
                .iter()
                .enumerate()
                .filter_map(|(i, (id, _))| r.iter().position(|(rid, _)| rid == id).map(|j| (i, j)))
                .collect();
            if pairs.len() < mono::MIN_VIEWS {
                bail!(
                    "{} and {}: {} view ids in common, stereo needs at least {}",
                    lpath.display(),
                    rpath.display(),
                    pairs.len(),
                    mono::MIN_VIEWS
                );
            }
            Some((r.into_iter().map(|(_, v)| v).collect::<Vec<_>>(), pairs))
        }
    };
    let labels = [
        lpath.display().to_string(),
        a.points_right
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
    ];
    let (cameras, views, stereo) = calibrate_views(labels, lv, right, size, size, opts, sopts)?;
    let images = views.iter().map(|v| vec![None; v.len()]).collect();
    Ok(Outcome {
        cameras,
        views,
        images,
        stereo,
        failures: Vec::new(),
        rig: None,
        detect_s: Vec::new(),
        unit: "unit",
        unit_mm: a.points_unit_mm,
        cols: 0,
    })
}

/// The requested outputs as `(flag, path)`.
fn outputs(a: &CalibrateArgs) -> Vec<(&'static str, &Path)> {
    [
        ("--out", &a.out),
        ("--blob", &a.blob),
        ("--export-opencv", &a.export_opencv),
    ]
    .into_iter()
    .filter_map(|(f, p)| p.as_deref().map(|p| (f, p)))
    .collect()
}

/// Writes the rig file, blob and OpenCV YAML asked for, all or none.
fn write_outputs(a: &CalibrateArgs, rig: &StereoRig) -> Result<()> {
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if let Some(p) = &a.out {
        let text = rig_file::to_toml(rig).map_err(|e| anyhow!("{}: {e}", p.display()))?;
        files.push((p, text.into_bytes()));
    }
    if let Some(p) = &a.blob {
        files.push((
            p,
            rig_file::to_blob(rig).map_err(|e| anyhow!("{}: {e}", p.display()))?,
        ));
    }
    if let Some(p) = &a.export_opencv {
        let yaml = opencv_yaml::to_yaml(&OpenCvStereo::from_rig(rig));
        files.push((p, yaml.into_bytes()));
    }
    let refs: Vec<(&Path, &[u8])> = files.iter().map(|(p, b)| (*p, b.as_slice())).collect();
    crate::output::write_all_atomic(&refs)
}

/// Writes a mono calibration: `--out` as a camera file (TOML), `--export-opencv` as OpenCV's
/// `calibration` sample YAML, all or none. `--blob` is the board's rig blob and needs a pair.
fn write_camera_outputs(a: &CalibrateArgs, c: &CameraCalibration) -> Result<()> {
    if a.blob.is_some() {
        bail!("--blob writes the board's stereo rig blob: give --right (or --points-right) too");
    }
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if let Some(p) = &a.out {
        let k = rig_file::core_intrinsics(&c.intrinsics, c.width, c.height)
            .and_then(|k| {
                gesticam_core::camera::Camera::new(k, gesticam_core::camera::Extrinsics::IDENTITY)
            })
            .map_err(|e| anyhow!("{}: the calibrated camera is invalid: {e}", p.display()))?;
        let text = camera_file::to_toml(&k).map_err(|e| anyhow!("{}: {e}", p.display()))?;
        files.push((p, text.into_bytes()));
    }
    if let Some(p) = &a.export_opencv {
        let yaml = opencv_yaml::to_yaml_camera(c.width, c.height, &c.intrinsics, c.rms_px);
        files.push((p, yaml.into_bytes()));
    }
    let refs: Vec<(&Path, &[u8])> = files.iter().map(|(p, b)| (*p, b.as_slice())).collect();
    crate::output::write_all_atomic(&refs)
}

/// Runs a calibration (or an import) and writes the requested files; returns the outcome for
/// the reports (`None` for an import). Prints nothing but warnings for images left out.
pub fn execute(a: &CalibrateArgs) -> Result<Option<Outcome>> {
    let mut inputs: Vec<(&str, &Path)> = Vec::new();
    inputs.extend(a.points.as_deref().map(|p| ("--points", p)));
    inputs.extend(a.points_right.as_deref().map(|p| ("--points-right", p)));
    inputs.extend(
        a.import_opencv
            .iter()
            .map(|p| ("--import-opencv", p.as_path())),
    );
    crate::output::refuse_clashes(&outputs(a), &inputs)?;
    if !a.import_opencv.is_empty() {
        let size = parse_size(
            a.image_size
                .as_deref()
                .ok_or_else(|| anyhow!("--import-opencv needs --image-size WIDTHxHEIGHT"))?,
        )?;
        let paths: Vec<&Path> = a.import_opencv.iter().map(PathBuf::as_path).collect();
        let cv = OpenCvStereo::load(&paths).map_err(|e| anyhow!(e))?;
        let rig = cv
            .to_rig(size.0 as u16, size.1 as u16, a.height_mm)
            .map_err(|e| anyhow!("{}: {e}", a.import_opencv[0].display()))?;
        write_outputs(a, &rig)?;
        return Ok(None);
    }
    let opts = CalibOptions {
        estimate_distortion: parse_distortion(&a.distortion)?,
        estimate_skew: a.skew,
        min_view_diversity: a.min_view_diversity,
        max_relative_3sigma: a.max_relative_3sigma,
        warn_relative_3sigma: a.warn_relative_3sigma,
        gate_noise_floor_px: a.gate_noise_floor_px,
        lm: LmParams {
            max_iterations: a.max_iterations,
            ..Default::default()
        },
    };
    // Before any detection work.
    if let Err(e) = opts.check() {
        let flag = match e {
            mono::CalibError::BadOption { name, .. } => name.replace('_', "-"),
            _ => String::new(),
        };
        bail!("--{flag}: {e}");
    }
    let sopts = StereoOptions {
        fix_intrinsics: a.fix_intrinsics,
        lm: opts.lm,
    };
    let mut outcome = if !a.left.is_empty() {
        if a.points.is_some() {
            bail!("give either --left images or --points CSV, not both");
        }
        run_images(a, &opts, &sopts)?
    } else {
        if !a.right.is_empty() {
            bail!("--right needs --left");
        }
        run_points(a, &opts, &sopts)?
    };
    if !a.json {
        for (_, why) in &outcome.failures {
            eprintln!("warning: {why}");
        }
        for (c, side) in outcome.cameras.iter().zip(["left", "right"]) {
            for w in &c.warnings {
                eprintln!("warning: {side} camera: {w}");
            }
        }
    }
    let wants_rig = a.out.is_some() || a.blob.is_some() || a.export_opencv.is_some();
    if let Some(s) = &outcome.stereo {
        let rig = rig_file::rig_from_stereo(s, outcome.unit_mm, a.height_mm)
            .map_err(|e| anyhow!("the calibrated rig is invalid: {e}"))?;
        write_outputs(a, &rig)?;
        outcome.rig = Some(rig);
    } else if wants_rig {
        write_camera_outputs(a, &outcome.cameras[0])?;
    }
    if let Some(d) = &a.draw {
        draw_all(&outcome, d)?;
    }
    Ok(Some(outcome))
}
