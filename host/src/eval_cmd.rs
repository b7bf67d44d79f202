//! `gesticam eval`: a model run frame by frame over labelled sequences and scored with the
//! event-matching protocol (MSRC-12's), as a table or JSON; optionally every event and every
//! frame's scores as CSV.

use crate::recognition::dataset::{load_for, parse_subjects};
use crate::recognition::eval::{Scores, report, scores};
use crate::recognition::features::GESTURES;
use crate::recognition::model::{Manifest, Model};
use crate::recognition::sequence::Sequence;
use anyhow::Result;
use serde::Serialize;
use std::path::PathBuf;

/// A model and the labelled sequences it reads (`eval`, `tune`).
#[derive(clap::Args, Debug)]
pub struct ModelOn {
    /// Folder of MSRC-12 sequences or `.gcrec` recordings.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// The model folder.
    #[arg(long)]
    pub model: PathBuf,
    /// Subjects whose sequences are read.
    #[arg(long, default_value = "1-10")]
    pub subjects: String,
}

impl ModelOn {
    /// Loads the model, then the sequences of the subjects (clear errors naming the folder).
    pub fn open(&self) -> Result<(Model, Vec<u32>, Vec<Sequence>)> {
        let model = Model::load(&self.model)?;
        let subjects = parse_subjects(&self.subjects)?;
        let seqs = load_for(model.manifest.features, &self.msrc12, &subjects)?;
        Ok((model, subjects, seqs))
    }
}

/// The subjects of `seqs`, sorted, each once.
pub fn subjects_of(seqs: &[Sequence]) -> Vec<u32> {
    let mut v: Vec<u32> = seqs.iter().map(|s| s.subject).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Those of `subjects` the model was trained on or chose its settings on (in training or by
/// `tune`).
pub fn seen_by(m: &Manifest, subjects: &[u32]) -> Vec<u32> {
    subjects
        .iter()
        .copied()
        .filter(|s| {
            m.train_subjects.contains(s)
                || m.validation_subjects.contains(s)
                || m.tuned_subjects.contains(s)
        })
        .collect()
}

/// `gesticam eval`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of MSRC-12 sequences or `.gcrec` recordings (or give --scenes).
    #[arg(long, required_unless_present = "scenes", conflicts_with = "scenes")]
    pub msrc12: Option<PathBuf>,
    /// A folder `gesticam synth` rendered: the whole pipeline runs on its stereo video (a
    /// camera-feature model).
    #[arg(long)]
    pub scenes: Option<PathBuf>,
    /// With --scenes: feed the scenes' true joints through the camera feature function instead
    /// of the tracker.
    #[arg(long, requires = "scenes")]
    pub from_truth: bool,
    /// With --scenes: a TOML of tracker parameters.
    #[arg(long, requires = "scenes")]
    pub tracker_config: Option<PathBuf>,
    /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
    #[command(flatten)]
    pub skin: crate::track_cmd::SkinSource,
    /// The model folder.
    #[arg(long)]
    pub model: PathBuf,
    /// Subjects whose sequences are read (MSRC-12 or recordings).
    #[arg(long, default_value = "1-10")]
    pub subjects: String,
    /// Print JSON (`macro_f1`, `micro_f1`, `arms_macro_f1`, `per_gesture`, …) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run the int16 fixed-point networks instead of f32.
    #[arg(long)]
    pub fixed: bool,
    /// Also write every event and tag as CSV (`sequence,kind,frame,gesture`) to this file.
    #[arg(long)]
    pub events: Option<PathBuf>,
    /// Also write the scores the decider sees at every frame with a pose as CSV
    /// (`sequence,frame,g1,…,g12,preparation,retraction`) to this file.
    #[arg(long)]
    pub scores: Option<PathBuf>,
}

#[derive(Serialize)]
struct EvalJson<'a> {
    #[serde(flatten)]
    scores: &'a Scores,
    confusion: Vec<Vec<u32>>,
    us_per_frame: f64,
    fixed_point: bool,
    sequences: usize,
    frames: usize,
}

/// Runs `gesticam eval`.
pub fn handle(a: &Args) -> Result<()> {
    let outputs: Vec<(&str, &std::path::Path)> = [("--events", &a.events), ("--scores", &a.scores)]
        .into_iter()
        .filter_map(|(f, p)| p.as_deref().map(|p| (f, p)))
        .collect();
    let mut inputs = vec![("--model", a.model.as_path())];
    inputs.extend(a.msrc12.as_deref().map(|p| ("--msrc12", p)));
    inputs.extend(a.scenes.as_deref().map(|p| ("--scenes", p)));
    crate::output::refuse_clashes(&outputs, &inputs)?;
    let model = Model::load(&a.model)?;
    let seqs = match (&a.msrc12, &a.scenes) {
        (_, Some(dir)) => {
            crate::run_cmd::require_camera(&model, &a.model)?;
            let scene = crate::tracker::scenes::Scene::open(dir)?;
            let params = crate::track_cmd::load_tracker_params(a.tracker_config.as_deref())?;
            let sm = crate::track_cmd::skin_model(&a.skin)?;
            crate::tracker::recognize::scene_sequences(
                &scene,
                crate::frontend::background::ModelKind::Board,
                &sm,
                &params,
                a.from_truth,
                !a.json,
            )?
        }
        (Some(dir), None) => {
            let subjects = parse_subjects(&a.subjects)?;
            let seqs = load_for(model.manifest.features, dir, &subjects)?;
            let overlap = seen_by(&model.manifest, &subjects_of(&seqs));
            if !overlap.is_empty() {
                eprintln!(
                    "note: subjects {overlap:?} were used in training, threshold selection or tuning"
                );
            }
            seqs
        }
        (None, None) => anyhow::bail!("give --msrc12 DIR or --scenes DIR"),
    };
    let (c, ns) = model.evaluate(&seqs, a.fixed)?;
    let s = scores(&c);
    if let Some(p) = &a.events {
        use std::fmt::Write as _;
        let mut out = String::from("sequence,kind,frame,gesture\n");
        for q in &seqs {
            for (f, g) in model.run(q, a.fixed)? {
                let _ = writeln!(out, "{},event,{f},{}", q.name, g + 1);
            }
            for t in &q.tags {
                let _ = writeln!(out, "{},tag,{},{}", q.name, t.frame, t.gesture + 1);
            }
        }
        crate::output::write_atomic(p, out.as_bytes())?;
    }
    if let Some(p) = &a.scores {
        use std::fmt::Write as _;
        let mut out = String::from("sequence,frame");
        for g in 1..=GESTURES {
            let _ = write!(out, ",g{g}");
        }
        out.push_str(",preparation,retraction\n");
        for q in &seqs {
            for (f, s) in model.scores(q, a.fixed)?.iter().enumerate() {
                if let Some((g, prep, retr)) = s {
                    let _ = write!(out, "{},{f}", q.name);
                    for x in g {
                        let _ = write!(out, ",{x}");
                    }
                    let _ = writeln!(out, ",{prep},{retr}");
                }
            }
        }
        crate::output::write_atomic(p, out.as_bytes())?;
    }
    if a.json {
        let j = EvalJson {
            scores: &s,
            confusion: c.confusion.iter().map(|r| r.to_vec()).collect(),
            us_per_frame: ns / 1e3,
            fixed_point: a.fixed,
            sequences: seqs.len(),
            frames: seqs.iter().map(|q| q.frames.len()).sum(),
        };
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        print!("{}", report(&s, &c));
        println!(
            "\ntime per frame (gate, {} networks {}, decisions, one core): {:.2} µs",
            model.manifest.nets.len(),
            if a.fixed { "int16" } else { "f32" },
            ns / 1e3
        );
    }
    Ok(())
}
