//! `gesticam bench`: speed beside the peers, measured in the same run — the background model
//! beside OpenCV's MOG2, labelling beside OpenCV's connected components (both one thread,
//! pip `opencv-python-headless`), and the gesture networks per frame.

use crate::frontend::{background, bench};
use crate::recognition::dataset::{load_for, parse_subjects};
use crate::recognition::features::{FULL, THESIS};
use crate::recognition::model::{Model, Nets};
use crate::recognition::train::{I_CAMERA, I_FULL, I_THESIS};
use anyhow::{Result, bail};
use clap::Subcommand;
use gesticam_core::mlp::Network;
use gesticam_core::pose::CAMERA_FEATURES;
use std::path::PathBuf;
use std::time::Instant;

/// `gesticam bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Gesture-network inference time per frame on MSRC-12 sequences.
    Gestures {
        /// Folder of MSRC-12 sequences or `.gcrec` recordings (the frames to time).
        #[arg(long)]
        msrc12: PathBuf,
        /// The model folder.
        #[arg(long)]
        model: PathBuf,
        /// Subjects whose sequences are timed.
        #[arg(long, default_value = "1")]
        subjects: String,
        /// Repetitions of the timing, 1 to 100 (the fastest counts).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
        repeat: u32,
    },
    /// Connected-component labelling + moments beside OpenCV's connectedComponentsWithStats.
    Blobs {
        /// Folder of binary masks (PNG; 255 = set), e.g. CDnet ground truth.
        #[arg(long)]
        masks: PathBuf,
        /// Masks to use, at least 1.
        #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
        frames: u32,
        /// Runs per side, 1 to 100 (the fastest counts).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
        repeat: u32,
        /// Python with cv2 and numpy.
        #[arg(long, default_value = "python3")]
        python: String,
    },
    /// The whole pipeline per stereo frame, stage by stage, beside OpenCV MOG2 alone on the
    /// same two frames (pip opencv-python-headless), one thread each.
    Pipeline {
        /// A folder `gesticam synth` wrote (its first sequences' frames are timed).
        #[arg(long)]
        scenes: PathBuf,
        /// A camera-feature model whose features and networks are timed too.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Stereo frames to time, at least 1.
        #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(1..))]
        frames: u32,
        /// Runs per side, 1 to 100 (the fastest counts).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
        repeat: u32,
        /// A TOML of tracker parameters.
        #[arg(long)]
        tracker_config: Option<PathBuf>,
        /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
        #[command(flatten)]
        skin: crate::track_cmd::SkinSource,
        /// Python with cv2 and numpy.
        #[arg(long, default_value = "python3")]
        python: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// gesticam's background update beside OpenCV MOG2 (pip opencv-python-headless), one thread.
    Background {
        /// Folder of input frames (CDnet layout).
        #[arg(long)]
        input: PathBuf,
        /// Folder of ground truth (gtNNNNNN.png).
        #[arg(long)]
        groundtruth: PathBuf,
        /// Frames to run, at least 1.
        #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
        frames: u32,
        /// Frames scored.
        #[arg(long, default_value = "470:1000")]
        range: String,
        /// Runs per side, 1 to 100 (the fastest counts).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
        repeat: u32,
        /// Python with cv2 and numpy.
        #[arg(long, default_value = "python3")]
        python: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `gesticam bench`.
pub fn handle(a: &Args) -> Result<()> {
    match &a.action {
        Action::Gestures {
            msrc12,
            model,
            subjects,
            repeat,
        } => gestures(msrc12, model, subjects, *repeat as usize),
        Action::Blobs {
            masks,
            frames,
            repeat,
            python,
        } => {
            let (ns, comps, cv_ns, cv_comps, ver) =
                bench::blobs(masks, *frames as usize, *repeat as usize, python)?;
            println!("gesticam labelling + moments: {ns:.2} ns/pixel ({comps} components)");
            println!(
                "OpenCV {ver} connectedComponentsWithStats: {cv_ns:.2} ns/pixel ({cv_comps} components)"
            );
            println!("ratio OpenCV/gesticam: {:.2}", cv_ns / ns);
            Ok(())
        }
        Action::Pipeline {
            scenes,
            model,
            frames,
            repeat,
            tracker_config,
            skin,
            python,
            json,
        } => {
            let scene = crate::tracker::scenes::Scene::open(scenes)?;
            let params = crate::track_cmd::load_tracker_params(tracker_config.as_deref())?;
            let sm = crate::track_cmd::skin_model(skin)?;
            let model = match model {
                Some(p) => Some(crate::run_cmd::camera_model(p)?),
                None => None,
            };
            let r = crate::tracker::bench::pipeline(
                &scene,
                *frames as usize,
                *repeat as usize,
                &sm,
                &params,
                model.as_ref(),
                python,
            )?;
            if *json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "{} stereo {}x{} frames, one thread, fastest of {repeat} runs, ms per stereo frame:",
                    r.frames, r.width, r.height
                );
                let row = |what: &str, ms: f64| println!("  {what:<52} {ms:>7.3}");
                row("front ends alone (both cameras)", r.frontends_ms);
                row(
                    "stereo tracker (front ends, locator, arm filters)",
                    r.tracker_ms,
                );
                if model.is_some() {
                    row("camera features + gesture networks", r.recognition_ms);
                }
                row("whole pipeline", r.pipeline_ms);
                row(
                    &format!("OpenCV {} MOG2 alone (both cameras)", r.opencv),
                    r.opencv_mog2_ms,
                );
                println!(
                    "  MOG2 alone takes {:.2}x the whole pipeline's time",
                    r.opencv_mog2_ms / r.pipeline_ms
                );
            }
            Ok(())
        }
        Action::Background {
            input,
            groundtruth,
            frames,
            range,
            repeat,
            python,
            json,
        } => {
            let range = background::parse_range(range)?;
            let sides = bench::background(
                input,
                groundtruth,
                *frames as usize,
                range,
                *repeat as usize,
                python,
            )?;
            if *json {
                println!("{}", serde_json::to_string(&sides)?);
            } else {
                let peer = sides
                    .iter()
                    .find(|s| s.name.starts_with("OpenCV"))
                    .map(|s| s.update_ns_per_pixel);
                println!(
                    "{:<22} {:>6} {:>14} {:>9} {:>10}",
                    "model", "B/px", "update ns/px", "F", "speed-up"
                );
                for s in &sides {
                    let ratio = peer.map_or(f64::NAN, |p| p / s.update_ns_per_pixel);
                    println!(
                        "{:<22} {:>6} {:>14.2} {:>9.3} {:>9.2}x",
                        s.name, s.bytes_per_pixel, s.update_ns_per_pixel, s.f_measure, ratio
                    );
                }
            }
            Ok(())
        }
    }
}

/// The fastest of `repeat` runs of every network over every window, ns per window.
fn time_nets<const I: usize, N: Network<I>>(
    nets: &[N],
    windows: &[[f32; I]],
    repeat: usize,
) -> f64 {
    let mut best = f64::INFINITY;
    let mut sink = 0f32;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        for w in windows {
            for n in nets {
                sink += n.score(w);
            }
        }
        best = best.min(t0.elapsed().as_nanos() as f64 / windows.len().max(1) as f64);
    }
    std::hint::black_box(sink);
    best
}

/// `gesticam bench gestures`.
fn gestures(
    msrc12: &std::path::Path,
    model: &std::path::Path,
    subjects: &str,
    repeat: usize,
) -> Result<()> {
    let model = Model::load(model)?;
    let subjects = parse_subjects(subjects)?;
    let seqs = model.prepare_all(load_for(model.manifest.features, msrc12, &subjects)?)?;
    let (f, q, n) = match &model.nets {
        Nets::Thesis(s) => {
            let w = model.ungated_windows::<THESIS, I_THESIS>(&seqs);
            (
                time_nets(&s.f32, &w, repeat),
                time_nets(&s.q15, &w, repeat),
                w.len(),
            )
        }
        Nets::Full(s) => {
            let w = model.ungated_windows::<FULL, I_FULL>(&seqs);
            (
                time_nets(&s.f32, &w, repeat),
                time_nets(&s.q15, &w, repeat),
                w.len(),
            )
        }
        Nets::Camera(s) => {
            let w = model.ungated_windows::<CAMERA_FEATURES, I_CAMERA>(&seqs);
            (
                time_nets(&s.f32, &w, repeat),
                time_nets(&s.q15, &w, repeat),
                w.len(),
            )
        }
    };
    if n == 0 {
        bail!("no frames to time");
    }
    let mut best = f64::INFINITY;
    let frames: usize = seqs.iter().map(|s| s.frames.len()).sum();
    for _ in 0..repeat {
        let t0 = Instant::now();
        for s in &seqs {
            model.run(s, false)?;
        }
        best = best.min(t0.elapsed().as_nanos() as f64 / frames.max(1) as f64);
    }
    let (bf, bq) = model.bytes_per_network();
    let k = model.manifest.nets.len();
    println!("{k} networks, {n} windows (every frame, no gate: the worst case), best of {repeat}:");
    println!("  all networks f32:   {:.2} µs per frame", f / 1e3);
    println!("  all networks int16: {:.2} µs per frame", q / 1e3);
    println!(
        "  recogniser end to end (gate, f32 networks on emitted poses, decisions): {:.2} µs per frame over {frames} frames",
        best / 1e3
    );
    println!(
        "bytes per network: f32 {bf}, int16 {bq}; all {k} networks: f32 {}, int16 {}",
        bf * k,
        bq * k
    );
    Ok(())
}
