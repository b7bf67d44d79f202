//! `gesticam run`: the whole pipeline on a stereo pair of streams — front ends, head and hands
//! in space, the arm filters, the camera feature set, the gesture networks — printing each
//! gesture event as it is decided.

use crate::recognition::features::{GESTURE_NAMES, gesture_name};
use crate::recognition::model::Model;
use crate::recognition::train::FeatureSet;
use crate::track_cmd::{default_skin_table, load_tracker_params};
use crate::tracker::eval::{draw_pose, run_stream};
use crate::tracker::recognize::TrackedFeatures;
use crate::tracker::scenes::open_pair;
use anyhow::{Context, Result, bail};
use gesticam_core::pipeline::tracker::TrackerOutput;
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
    /// The skin table the skin model is trained on (default: the shared data's).
    #[arg(long)]
    pub skin_table: Option<PathBuf>,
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

/// Runs `gesticam run`.
pub fn handle(a: &Args) -> Result<()> {
    let model = Model::load(&a.model)?;
    if model.manifest.features != FeatureSet::Camera {
        bail!(
            "{}: the model reads {:?} features, which no camera gives; train it with --features camera",
            a.model.display(),
            model.manifest.features
        );
    }
    let rig = crate::synth::load_rig(&a.rig)?;
    let (mut l, mut r) = open_pair(&a.left, &a.right, &rig)?;
    let params = load_tracker_params(a.tracker_config.as_deref())?;
    let table = a.skin_table.clone().unwrap_or_else(default_skin_table);
    let sm = crate::frontend::skin::train(&crate::frontend::skin::load_table(&table)?);
    let mut events = match &a.events {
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
    let mut tf = TrackedFeatures::new(&rig, params.arms.ratios);
    let mut count = 0usize;
    let mut decided: Vec<(usize, u8)> = Vec::new();
    let (frames, secs) = model.online(|push| -> Result<(usize, f64)> {
        run_stream::<2, 1, 1>(
            &rig,
            &mut l,
            &mut r,
            &sm,
            &params,
            |t, frame, tr, o: &TrackerOutput| {
                bar.set_position(t as u64);
                let f = tf.push(o);
                if let Some((_, g, score)) = push(f.as_ref()) {
                    count += 1;
                    decided.push((t, g));
                    let line = EventLine {
                        frame: t,
                        gesture: gesture_name(g),
                        name: GESTURE_NAMES.get(usize::from(g)).copied().unwrap_or("?"),
                        hand: "body",
                        score,
                    };
                    bar.suspend(|| {
                        println!(
                            "frame {t:>6}  {:<4} {:<20} hand {}  score {score:.2}",
                            line.gesture, line.name, line.hand
                        )
                    });
                    if let Some(e) = events.as_mut() {
                        serde_json::to_writer(&mut *e, &line)?;
                        e.write_all(b"\n")?;
                    }
                }
                if let Some(d) = a.draw.as_ref().filter(|_| t.is_multiple_of(5)) {
                    let p = d.join(format!("frame{t:06}.png"));
                    draw_pose(
                        frame,
                        (w as usize, h as usize),
                        &rig,
                        o,
                        tr.front_ends().0.hypotheses(),
                    )
                    .save(&p)
                    .with_context(|| format!("cannot write {}", p.display()))?;
                }
                Ok(())
            },
        )
    })??;
    bar.finish_and_clear();
    if let Some(e) = events.as_mut() {
        e.flush()?;
    }
    println!(
        "{count} events in {frames} stereo frames ({:.2} ms per frame, one thread)",
        1e3 * secs / frames.max(1) as f64
    );
    if let Some(p) = &a.truth {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        let mut tags = Vec::new();
        for (i, l) in text.lines().enumerate() {
            let t: crate::synth::output::TruthFrame = serde_json::from_str(l)
                .with_context(|| format!("{}:{}: not a truth frame", p.display(), i + 1))?;
            if let Some(g) = t
                .tag
                .as_deref()
                .and_then(crate::recognition::features::gesture_index)
                .filter(|g| usize::from(*g) < crate::recognition::features::GESTURES)
            {
                tags.push(crate::recognition::sequence::TagFrame {
                    frame: t.frame,
                    gesture: g,
                });
            }
        }
        let shown: Vec<String> = tags
            .iter()
            .map(|t| format!("{} at {}", gesture_name(t.gesture), t.frame))
            .collect();
        println!("tags: {}", shown.join(", "));
        let c = crate::recognition::eval::match_events(&decided, &tags);
        let matched: u32 = c.tp.iter().sum();
        println!(
            "{matched} of {} tags matched by an event of their gesture within 15 frames; {} events matched none",
            tags.len(),
            decided.len() as u32 - matched
        );
    }
    Ok(())
}
