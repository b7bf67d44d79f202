//! `gesticam run`: the whole pipeline on a stereo pair of streams — front ends, head and hands
//! in space, the arm filters, the camera feature set, the gesture networks — printing each
//! gesture event as it is decided. The frames run through the core's
//! `pipeline::gestures::GesturePipeline`, what a board runs.

use crate::recognition::features::{GESTURE_NAMES, gesture_name};
use crate::recognition::model::Model;
use crate::recognition::train::FeatureSet;
use crate::track_cmd::{load_tracker_params, skin_model};
use crate::tracker::eval::{draw_pose, packed, with_tracker};
use crate::tracker::scenes::open_pair;
use anyhow::{Context, Result, anyhow, bail};
use gesticam_core::pipeline::gestures::GesturePipeline;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

/// `gesticam run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The left camera's stream (Y4M, 4:2:2 or 4:2:0).
    #[arg(long)]
    pub left: PathBuf,
    /// The right camera's stream.
    #[arg(long)]
    pub right: PathBuf,
    /// The rig (TOML from `gesticam calibrate`, or `bundled`) at the streams' image size.
    #[arg(long)]
    pub rig: PathBuf,
    /// A model trained with `--features camera`.
    #[arg(long)]
    pub model: PathBuf,
    /// Also write every event as a JSON line here.
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// Write every 5th frame with what the tracker sees drawn on it into this folder.
    #[arg(long)]
    pub draw: Option<PathBuf>,
    /// A TOML of tracker parameters.
    #[arg(long)]
    pub tracker_config: Option<PathBuf>,
    /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
    #[command(flatten)]
    pub skin: crate::track_cmd::SkinSource,
    /// A scene's truth (`NAME.truth.jsonl` of `gesticam synth`): its tags are printed beside
    /// the events and matched with them by the MSRC-12 protocol (15 frames).
    #[arg(long)]
    pub truth: Option<PathBuf>,
}

/// One event, as `--events` writes it.
#[derive(Serialize)]
struct EventLine<'a> {
    frame: usize,
    gesture: String,
    name: &'a str,
    hand: &'a str,
    score: f32,
}

/// Refuses a model (read from `path`) of another feature set than the camera's.
pub fn require_camera(model: &Model, path: &std::path::Path) -> Result<()> {
    if model.manifest.features != FeatureSet::Camera {
        bail!(
            "{}: the model reads {:?} features, which no camera gives; train it with --features camera",
            path.display(),
            model.manifest.features
        );
    }
    Ok(())
}

/// Loads a model and refuses one of another feature set than the camera's.
pub fn camera_model(path: &std::path::Path) -> Result<Model> {
    let model = Model::load(path)?;
    require_camera(&model, path)?;
    Ok(model)
}

/// Runs `gesticam run`.
pub fn handle(a: &Args) -> Result<()> {
    let mut outputs: Vec<(&str, &std::path::Path)> = Vec::new();
    if let Some(e) = &a.events {
        outputs.push(("--events", e));
    }
    if let Some(d) = &a.draw {
        outputs.push(("--draw", d));
    }
    let mut inputs: Vec<(&str, &std::path::Path)> = vec![
        ("--left", &a.left),
        ("--right", &a.right),
        ("--rig", &a.rig),
        ("--model", &a.model),
    ];
    if let Some(c) = &a.tracker_config {
        inputs.push(("--tracker-config", c));
    }
    if let Some(t) = &a.truth {
        inputs.push(("--truth", t));
    }
    crate::output::refuse_clashes(&outputs, &inputs)?;
    let params = load_tracker_params(a.tracker_config.as_deref())?;
    let model = camera_model(&a.model)?;
    let rig = crate::synth::load_rig(&a.rig)?;
    let (mut l, mut r) = open_pair(&a.left, &a.right, &rig)?;
    let sm = skin_model(&a.skin)?;
    // Events stream into `<events>.partial` and replace `--events` only when the run ends well:
    // a failed run leaves an existing file as it was (and its events so far in the partial).
    let partial = a.events.as_ref().map(|p| {
        let mut n = p.file_name().unwrap_or_default().to_os_string();
        n.push(".partial");
        p.with_file_name(n)
    });
    let mut events = match &partial {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("cannot create {}", p.display()))?,
        )),
        None => None,
    };
    if let Some(d) = &a.draw {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let bar = indicatif::ProgressBar::new_spinner();
    if let Ok(st) = indicatif::ProgressStyle::with_template("{spinner} frame {pos} ({per_sec})") {
        bar.set_style(st);
    }
    let (w, h) = l.size();
    let mut count = 0usize;
    let mut decided: Vec<(usize, u8)> = Vec::new();
    // the core's whole pipeline: tracker, camera features, recogniser
    let run = model.with_camera_recognizer(|rec| {
        with_tracker::<2, 1, 1, _>(&rig, (w, h), &sm, &params, |tracker| {
            let mut p = GesturePipeline::new(tracker, rec);
            let (mut fa, mut fb) = (Vec::new(), Vec::new());
            let (mut t, mut secs) = (0usize, 0.0f64);
            while l.next_into(&mut fa)? {
                if !r.next_into(&mut fb)? {
                    bail!(
                        "{} ends at frame {t} but {} goes on: the streams must be of one length",
                        a.right.display(),
                        a.left.display()
                    );
                }
                let t0 = std::time::Instant::now();
                let o = p
                    .push(&packed(&fa, (w, h), t)?, &packed(&fb, (w, h), t)?)
                    .map_err(|e| anyhow!("frame {t}: {e}"))?;
                secs += t0.elapsed().as_secs_f64();
                bar.set_position(t as u64);
                if let Some(e) = o.recognition.event {
                    let (g, score) = (e.gesture, e.score);
                    count += 1;
                    decided.push((e.frame as usize, g));
                    let line = EventLine {
                        frame: e.frame as usize,
                        gesture: gesture_name(g),
                        name: GESTURE_NAMES.get(usize::from(g)).copied().unwrap_or("?"),
                        hand: "body",
                        score,
                    };
                    bar.suspend(|| {
                        println!(
                            "frame {:>6}  {:<20} hand {:<5} score {score:.2}",
                            line.frame, line.name, line.hand
                        )
                    });
                    if let Some(ev) = events.as_mut() {
                        serde_json::to_writer(&mut *ev, &line)?;
                        ev.write_all(b"\n")?;
                    }
                }
                if let Some(d) = a.draw.as_ref().filter(|_| t.is_multiple_of(5)) {
                    let path = d.join(format!("frame{t:06}.png"));
                    draw_pose(
                        &fa,
                        (w as usize, h as usize),
                        &rig,
                        &o.tracker,
                        p.tracker().front_ends().0.hypotheses(),
                    )
                    .save(&path)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                }
                t += 1;
            }
            if r.next_into(&mut fb)? {
                bail!(
                    "{} ends at frame {t} but {} goes on: the streams must be of one length",
                    a.left.display(),
                    a.right.display()
                );
            }
            Ok((t, secs))
        })
    });
    bar.finish_and_clear();
    let (frames, secs) = match run.and_then(|r| r) {
        Ok(v) => v,
        Err(e) => {
            return Err(match &partial {
                Some(p) => anyhow::anyhow!(
                    "{e:#} (the events decided before it are in {})",
                    p.display()
                ),
                None => e,
            });
        }
    };
    if let (Some(e), Some(p), Some(dst)) = (events.as_mut(), &partial, &a.events) {
        e.flush()?;
        std::fs::rename(p, dst)
            .with_context(|| format!("cannot move {} to {}", p.display(), dst.display()))?;
    }
    println!(
        "{count} events in {frames} stereo frames ({:.2} ms per frame, one thread)",
        1e3 * secs / frames.max(1) as f64
    );
    if let Some(p) = &a.truth {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        let mut truth = Vec::new();
        for (i, l) in text.lines().enumerate() {
            let t: crate::synth::output::TruthFrame = serde_json::from_str(l)
                .with_context(|| format!("{}:{}: not a truth frame", p.display(), i + 1))?;
            truth.push(t);
        }
        print_tag_match(&truth, &decided);
    }
    Ok(())
}

/// Prints a scene's tags (from its truth) and how many the events `decided` (frame, gesture)
/// match by the MSRC-12 protocol (an event of the tag's gesture within 15 frames).
pub fn print_tag_match(truth: &[crate::synth::output::TruthFrame], decided: &[(usize, u8)]) {
    let tags: Vec<_> = truth
        .iter()
        .filter_map(|t| {
            let g = t
                .tag
                .as_deref()
                .and_then(crate::recognition::features::gesture_index)
                .filter(|g| usize::from(*g) < crate::recognition::features::GESTURES)?;
            Some(crate::recognition::sequence::TagFrame {
                frame: t.frame,
                gesture: g,
            })
        })
        .collect();
    let shown: Vec<String> = tags
        .iter()
        .map(|t| format!("{} at {}", gesture_name(t.gesture), t.frame))
        .collect();
    println!("tags: {}", shown.join(", "));
    let c = crate::recognition::eval::match_events(decided, &tags);
    let matched: u32 = c.tp.iter().sum();
    println!(
        "{matched} of {} tags matched by an event of their gesture within 15 frames; {} events matched none",
        tags.len(),
        decided.len() as u32 - matched
    );
}
