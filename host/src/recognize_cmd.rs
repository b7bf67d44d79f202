//! The recognition subcommands of `gesticam`: `train`, `eval`, `tune`, `cv`, `bench` and
//! `export-recording`. Each takes a folder of MSRC-12 sequences or of `.gcrec` recordings.

use crate::eval::{Counts, Scores, report, scores};
use crate::features::{
    self, FULL, GESTURES, PositionUnit, Sequence, THESIS, load_dir, parse_subjects,
};
use crate::model::{Model, Nets, train_on};
use crate::train::{I_FULL, I_THESIS, TrainConfig};
use anyhow::{Context, Result, bail};
use clap::Args;
use gesticam_core::mlp::Network;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// `gesticam train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Folder of MSRC-12 sequences (`.csv[.gz]` + `.tagstream`) or `.gcrec` recordings.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// Subjects to train on (the highest `validation_subjects` of them, 3 by default, are held out
    /// for early stopping and the decision settings, then the networks are refit on all).
    #[arg(long, default_value = "1-10")]
    pub subjects: String,
    /// A TOML training configuration (fields missing take the `better` defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A built-in configuration instead: better, thesis, thesis-unbalanced, previous, with-gate,
    /// no-features, no-phase, round2, round3, round4, round7, round11, round12, round15, warp,
    /// stride, stride-ensemble3, no-ensemble, no-refit, no-smoothing, no-label-smoothing,
    /// shoulder-width-units, no-stroke-shift.
    #[arg(long, conflicts_with = "config")]
    pub preset: Option<String>,
    /// The model folder to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// A model and the labelled sequences it reads (`eval`, `tune`).
#[derive(Args, Debug)]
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
    fn open(&self) -> Result<(Model, Vec<u32>, Vec<Sequence>)> {
        let model = Model::load(&self.model)?;
        let subjects = parse_subjects(&self.subjects)?;
        let seqs = load(&self.msrc12, &subjects)?;
        Ok((model, subjects, seqs))
    }
}

/// The subjects of `seqs`, sorted, each once.
fn subjects_of(seqs: &[Sequence]) -> Vec<u32> {
    let mut v: Vec<u32> = seqs.iter().map(|s| s.subject).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Those of `subjects` the model was trained on or chose its settings on (in training or by
/// `tune`).
fn seen_by(m: &crate::model::Manifest, subjects: &[u32]) -> Vec<u32> {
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
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The model and the sequences it is evaluated on.
    #[command(flatten)]
    pub on: ModelOn,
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

/// `gesticam tune`.
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// The trained model and the sequences its settings are chosen on (for instance a new
    /// user's own recordings, with tags).
    #[command(flatten)]
    pub on: ModelOn,
    /// Also tune on the model's own validation subjects, read from this folder of MSRC-12
    /// sequences or recordings (the training data): the new settings then fit the new user
    /// without forgetting the people they were first chosen on.
    #[arg(long)]
    pub with_validation: Option<PathBuf>,
    /// A TOML of training-configuration fields that replace the model's own for the search
    /// (`threshold_grid`, `refractory_grid`, `delay_grid`, `smoothing_grid`, `peak_grid`,
    /// `gesture_refractory_grid`, `per_gesture_thresholds`); the model's configuration is
    /// recorded unchanged.
    #[arg(long)]
    pub grids: Option<PathBuf>,
    /// The model folder to write (the same networks, the new decision settings).
    #[arg(long)]
    pub out: PathBuf,
}

/// `gesticam cv`.
#[derive(Args, Debug)]
pub struct CvArgs {
    /// Folder of MSRC-12 sequences or `.gcrec` recordings.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// Subjects; folds take consecutive pairs in order.
    #[arg(long, default_value = "1-10")]
    pub subjects: String,
    /// Subjects per test fold.
    #[arg(long, default_value_t = 2)]
    pub fold_size: usize,
    /// Configurations to cross-validate (built-in names or TOML files); `better` is also
    /// evaluated with its int16 networks (the fixed-point ablation).
    #[arg(long, default_value = "better,thesis,with-gate,no-features,no-phase")]
    pub configs: String,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `gesticam bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Folder of MSRC-12 sequences or `.gcrec` recordings (the frames to time).
    #[arg(long)]
    pub msrc12: PathBuf,
    /// The model folder.
    #[arg(long)]
    pub model: PathBuf,
    /// Subjects whose sequences are timed.
    #[arg(long, default_value = "1")]
    pub subjects: String,
    /// Repetitions of the timing.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
}

/// `gesticam export-recording`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Folder of MSRC-12 sequences.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// Subjects to export.
    #[arg(long, default_value = "1")]
    pub subjects: String,
    /// Features per frame: 9 (thesis) or 42 (all).
    #[arg(long, default_value_t = FULL)]
    pub features: usize,
    /// Unit of the position features with 42: `shoulder-width`, `arm-length` or
    /// `body-lengths` (default: the unit `better` trains on).
    #[arg(long)]
    pub unit: Option<String>,
    /// Output folder of `.gcrec` files.
    #[arg(long)]
    pub out: PathBuf,
}

fn config_from(config: Option<&PathBuf>, preset: Option<&str>) -> Result<TrainConfig> {
    match (config, preset) {
        (Some(p), _) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            TrainConfig::from_toml(&text)
                .with_context(|| format!("{}: bad configuration", p.display()))
        }
        (None, Some(n)) => TrainConfig::named(n),
        (None, None) => Ok(TrainConfig::better()),
    }
}

fn load(dir: &std::path::Path, subjects: &[u32]) -> Result<Vec<Sequence>> {
    let t0 = Instant::now();
    let s = load_dir(dir, subjects)?;
    eprintln!(
        "loaded {} sequences, {} frames, {} tags in {:.1} s",
        s.len(),
        s.iter().map(|q| q.frames.len()).sum::<usize>(),
        s.iter().map(|q| q.tags.len()).sum::<usize>(),
        t0.elapsed().as_secs_f64()
    );
    Ok(s)
}

/// Runs `gesticam train`.
pub fn train(a: &TrainArgs) -> Result<()> {
    let cfg = config_from(a.config.as_ref(), a.preset.as_deref())?;
    let subjects = parse_subjects(&a.subjects)?;
    let seqs = load(&a.msrc12, &subjects)?;
    let t0 = Instant::now();
    let model = train_on(&seqs, &subjects, &cfg, true)?;
    let total = t0.elapsed().as_secs_f64();
    model.save(&a.out)?;
    let (bf, bq) = model.bytes_per_network();
    let m = &model.manifest;
    let bound = m.nets.iter().map(|n| n.q15_bound).fold(0.0f32, f32::max);
    println!(
        "trained {} networks ({}) on subjects {:?}, validation {:?}: networks {:.1} s, with windows and threshold selection {:.1} s (one core)",
        m.nets.len(),
        cfg.name,
        m.train_subjects,
        m.validation_subjects,
        m.train_seconds,
        total
    );
    println!(
        "bytes per network: f32 {bf}, int16 {bq}; largest int16 error bound {bound:.4}; validation macro-F1 {:.3}; refractory {} frames",
        m.validation_macro_f1, m.refractory_frames
    );
    println!(
        "wrote {} (model.json, blobs, loss.png, loss.csv)",
        a.out.display()
    );
    Ok(())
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
pub fn eval(a: &EvalArgs) -> Result<()> {
    let (model, _, seqs) = a.on.open()?;
    let overlap = seen_by(&model.manifest, &subjects_of(&seqs));
    if !overlap.is_empty() {
        eprintln!(
            "note: subjects {overlap:?} were used in training, threshold selection or tuning"
        );
    }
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
        std::fs::write(p, out).with_context(|| format!("writing {}", p.display()))?;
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
        std::fs::write(p, out).with_context(|| format!("writing {}", p.display()))?;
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

/// Runs `gesticam tune`: the model's decision settings chosen again on other labelled
/// sequences (the networks unchanged).
pub fn tune(a: &TuneArgs) -> Result<()> {
    // `load` refuses a folder without sequences of the subjects asked for, naming both
    let (mut model, _, mut seqs) = a.on.open()?;
    if let Some(dir) = &a.with_validation {
        seqs.extend(load(dir, &model.manifest.validation_subjects)?);
    }
    let present = subjects_of(&seqs);
    let overlap = seen_by(&model.manifest, &present);
    if !overlap.is_empty() && a.with_validation.is_none() {
        eprintln!(
            "note: subjects {overlap:?} were used in training; settings chosen on them favour them"
        );
    }
    let search = match &a.grids {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            model
                .manifest
                .config
                .overlaid(&text)
                .with_context(|| format!("{}: bad search settings", p.display()))?
        }
        None => model.manifest.config.clone(),
    };
    let t0 = Instant::now();
    let t = crate::model::tune_with(&mut model, &seqs, &present, &search)?;
    let m = &model.manifest;
    println!(
        "macro-F1 over the gestures present, subjects {present:?}: {:.3} with the trained settings, {:.3} with the settings chosen on them ({:.1} s)",
        t.before,
        t.chosen,
        t0.elapsed().as_secs_f64()
    );
    if t.kept {
        println!(
            "kept the new settings: refractory {} frames, delay {}, smoothing {}, peak {}, thresholds {:?}, per-gesture refractory {:?}",
            m.refractory_frames,
            m.delay_frames,
            m.smoothing,
            m.peak_frames,
            m.thresholds,
            m.gesture_refractory_frames
        );
    } else {
        println!("the trained settings are better on these sequences; kept them");
    }
    model.save(&a.out)?;
    for f in ["loss.png", "loss.csv"] {
        let (from, to) = (a.on.model.join(f), a.out.join(f));
        if from.exists() && from != to {
            std::fs::copy(&from, &to)
                .with_context(|| format!("copying {} to {}", from.display(), to.display()))?;
        }
    }
    println!("wrote {}", a.out.display());
    Ok(())
}

/// One configuration's result in `gesticam cv` (one JSON object of `cv --json`): the counts
/// of every test fold pooled, then scored as `eval` scores one evaluation.
#[derive(Serialize, Clone, Debug)]
pub struct CvRow {
    /// The configuration's name (`-int16` appended for the fixed-point run of `better`).
    pub config: String,
    /// Macro-F1 over the 12 gestures, pooled.
    pub macro_f1: f64,
    /// Macro-F1 over the nine arm gestures, pooled.
    pub arms_macro_f1: f64,
    /// Micro-F1, pooled.
    pub micro_f1: f64,
    /// Instance accuracy, mean reading, pooled.
    pub instance_accuracy: f64,
    /// Instance accuracy, peak reading, pooled.
    pub instance_accuracy_peak: f64,
    /// Stray events per minute, pooled.
    pub stray_per_minute: f64,
    /// Macro-F1 of each test fold alone, in fold order.
    pub fold_macro_f1: Vec<f64>,
    /// Arms-only macro-F1 of each test fold alone.
    pub fold_arms_macro_f1: Vec<f64>,
    /// Wall-clock training seconds of each fold's model.
    pub train_seconds_per_fold: Vec<f64>,
    /// Mean recogniser time per frame over the folds, µs.
    pub us_per_frame: f64,
    /// F1 per gesture G1..G12, pooled.
    pub per_gesture_f1: Vec<f64>,
    /// Stray events per gesture, pooled.
    pub per_gesture_stray: Vec<u32>,
    /// The pooled counts per gesture (tags, events, matched, …), as `eval --json` gives them.
    pub per_gesture: Vec<crate::eval::Prf>,
    /// The pooled confusion matrix (`confusion[tag][nearest event]`, last column none), as in
    /// `eval --json`.
    pub confusion: Vec<Vec<u32>>,
}

/// Runs `gesticam cv`.
pub fn cv(a: &CvArgs) -> Result<()> {
    let rows = cv_rows(a)?;
    print_cv(a, &rows)
}

/// The rows `gesticam cv` prints: every configuration of `a.configs`, trained and evaluated on
/// each fold of `a.subjects`.
pub fn cv_rows(a: &CvArgs) -> Result<Vec<CvRow>> {
    let subjects = parse_subjects(&a.subjects)?;
    if a.fold_size == 0 || subjects.len() <= a.fold_size {
        bail!("need more subjects than --fold-size");
    }
    let seqs = load(&a.msrc12, &subjects)?;
    let folds: Vec<Vec<u32>> = subjects.chunks(a.fold_size).map(|c| c.to_vec()).collect();
    let mut rows = Vec::new();
    for name in a
        .configs
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        let cfg = if name.ends_with(".toml") {
            config_from(Some(&PathBuf::from(name)), None)?
        } else {
            TrainConfig::named(name)?
        };
        let with_fixed = cfg.name == "better";
        let mut pooled = Counts::default();
        let mut pooled_q = Counts::default();
        let (mut fold_f1, mut fold_f1_q, mut secs) = (Vec::new(), Vec::new(), Vec::new());
        let (mut fold_arms, mut fold_arms_q) = (Vec::new(), Vec::new());
        let (mut ns, mut ns_q) = (0.0, 0.0);
        for test in &folds {
            let train_s: Vec<u32> = subjects
                .iter()
                .copied()
                .filter(|s| !test.contains(s))
                .collect();
            let model = train_on(&seqs, &train_s, &cfg, false)?;
            secs.push(model.manifest.train_seconds);
            let test_seqs: Vec<Sequence> = seqs
                .iter()
                .filter(|s| test.contains(&s.subject))
                .cloned()
                .collect();
            let (c, t) = model.evaluate(&test_seqs, false)?;
            ns += t / folds.len() as f64;
            let sc = scores(&c);
            fold_f1.push(sc.macro_f1);
            fold_arms.push(sc.arms_macro_f1);
            pooled.add(&c);
            if with_fixed {
                let (cq, tq) = model.evaluate(&test_seqs, true)?;
                ns_q += tq / folds.len() as f64;
                let sq = scores(&cq);
                fold_f1_q.push(sq.macro_f1);
                fold_arms_q.push(sq.arms_macro_f1);
                pooled_q.add(&cq);
            }
            eprintln!(
                "{}: test subjects {test:?}: macro-F1 {:.3} (train {:.1} s)",
                cfg.name,
                fold_f1.last().copied().unwrap_or(0.0),
                secs.last().copied().unwrap_or(0.0)
            );
        }
        let mut push = |label: String, c: &Counts, f: Vec<f64>, fa: Vec<f64>, us: f64| {
            let s = scores(c);
            rows.push(CvRow {
                config: label,
                macro_f1: s.macro_f1,
                arms_macro_f1: s.arms_macro_f1,
                micro_f1: s.micro_f1,
                instance_accuracy: s.instance_accuracy,
                instance_accuracy_peak: s.instance_accuracy_peak,
                stray_per_minute: s.stray_per_minute,
                fold_macro_f1: f,
                fold_arms_macro_f1: fa,
                train_seconds_per_fold: secs.clone(),
                us_per_frame: us,
                per_gesture_f1: s.per_gesture.iter().map(|p| p.f1).collect(),
                per_gesture_stray: s.per_gesture.iter().map(|p| p.stray).collect(),
                confusion: c.confusion.iter().map(|r| r.to_vec()).collect(),
                per_gesture: s.per_gesture,
            });
        };
        push(cfg.name.clone(), &pooled, fold_f1, fold_arms, ns / 1e3);
        if with_fixed {
            push(
                format!("{}-int16", cfg.name),
                &pooled_q,
                fold_f1_q,
                fold_arms_q,
                ns_q / 1e3,
            );
        }
    }
    Ok(rows)
}

fn print_cv(a: &CvArgs, rows: &[CvRow]) -> Result<()> {
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!(
            "{:<16} {:>8} {:>8} {:>8} {:>11} {:>10} {:>9}   per-gesture F1 G1..G12",
            "config", "macro", "arms", "micro", "inst m/p", "train s", "µs/frame"
        );
        for r in rows {
            let mean_s = r.train_seconds_per_fold.iter().sum::<f64>()
                / r.train_seconds_per_fold.len().max(1) as f64;
            let pg: Vec<String> = r.per_gesture_f1.iter().map(|f| format!("{f:.2}")).collect();
            println!(
                "{:<16} {:>8.3} {:>8.3} {:>8.3} {:>11} {:>10.1} {:>9.2}   {}",
                r.config,
                r.macro_f1,
                r.arms_macro_f1,
                r.micro_f1,
                format!("{:.3}/{:.3}", r.instance_accuracy, r.instance_accuracy_peak),
                mean_s,
                r.us_per_frame,
                pg.join(" ")
            );
        }
        println!(
            "(pooled over {} folds of {} subjects; early stopping and decision settings on each configuration's validation subjects, the highest-numbered training subjects of each fold)",
            rows.first().map_or(0, |r| r.fold_macro_f1.len()),
            a.fold_size
        );
    }
    Ok(())
}

fn bench_nets<const I: usize, N: Network<I>>(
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

fn windows_of<const F: usize, const I: usize>(
    model: &Model,
    seqs: &[Sequence],
) -> Result<Vec<[f32; I]>> {
    let m = &model.manifest;
    let norm = gesticam_core::gestures::PoseNorm::<F> {
        mean: core::array::from_fn(|k| m.norm_mean.get(k).copied().unwrap_or(0.0)),
        inv_std: core::array::from_fn(|k| m.norm_inv_std.get(k).copied().unwrap_or(1.0)),
    };
    let mut w = gesticam_core::gestures::Window::<F, { crate::train::WINDOW }>::default();
    let mut out = Vec::new();
    for s in seqs {
        for f in s.frames.iter().flatten() {
            w.push(&norm.apply(&crate::train::project::<F>(f)));
            if w.is_full() {
                out.push(w.input::<I>());
            }
        }
    }
    if out.is_empty() {
        bail!("no frames to time");
    }
    Ok(out)
}

/// Runs `gesticam bench`.
pub fn bench(a: &BenchArgs) -> Result<()> {
    let model = Model::load(&a.model)?;
    let subjects = parse_subjects(&a.subjects)?;
    let seqs = model.prepare_all(load(&a.msrc12, &subjects)?)?;
    let (f, q, n) = match &model.nets {
        Nets::Thesis(s) => {
            let w = windows_of::<THESIS, I_THESIS>(&model, &seqs)?;
            (
                bench_nets(&s.f32, &w, a.repeat),
                bench_nets(&s.q15, &w, a.repeat),
                w.len(),
            )
        }
        Nets::Full(s) => {
            let w = windows_of::<FULL, I_FULL>(&model, &seqs)?;
            (
                bench_nets(&s.f32, &w, a.repeat),
                bench_nets(&s.q15, &w, a.repeat),
                w.len(),
            )
        }
    };
    let mut best = f64::INFINITY;
    let frames: usize = seqs.iter().map(|s| s.frames.len()).sum();
    for _ in 0..a.repeat.max(1) {
        let t0 = Instant::now();
        for s in &seqs {
            model.run(s, false)?;
        }
        best = best.min(t0.elapsed().as_nanos() as f64 / frames.max(1) as f64);
    }
    let (bf, bq) = model.bytes_per_network();
    let k = model.manifest.nets.len();
    println!(
        "{} networks, {n} windows (every frame, no gate: the worst case), best of {}:",
        k, a.repeat
    );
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

/// Runs `gesticam export-recording`.
pub fn export(a: &ExportArgs) -> Result<()> {
    if a.features != THESIS && a.features != FULL {
        bail!("--features must be {THESIS} or {FULL}");
    }
    let unit = match &a.unit {
        None => TrainConfig::better().position_unit,
        Some(u) => PositionUnit::from_name(u).with_context(|| {
            format!("--unit {u:?}: expected shoulder-width, arm-length or body-lengths")
        })?,
    };
    let subjects = parse_subjects(&a.subjects)?;
    let seqs = features::load_msrc12(&a.msrc12, &subjects)?
        .iter()
        .map(|s| Ok(s.in_unit(unit)?.into_owned()))
        .collect::<Result<Vec<_>>>()?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    for s in &seqs {
        let p = a
            .out
            .join(format!("{}.{}", s.name, crate::recording::EXTENSION));
        std::fs::write(&p, crate::recording::to_text(s, a.features))
            .with_context(|| format!("writing {}", p.display()))?;
    }
    println!(
        "wrote {} recordings ({} features{}, {GESTURES} gestures) to {}",
        seqs.len(),
        a.features,
        if a.features == FULL {
            format!(", positions in {}", unit.name())
        } else {
            String::new()
        },
        a.out.display()
    );
    Ok(())
}

/// `gesticam vectors generate-trained`.
#[derive(Args, Debug)]
pub struct TrainedVectorsArgs {
    /// The model folder (all-feature models only: the board configuration).
    #[arg(long)]
    pub model: PathBuf,
    /// Folder of MSRC-12 sequences or `.gcrec` recordings.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// Subjects whose sequences are recorded into the vectors.
    #[arg(long, default_value = "10")]
    pub subjects: String,
    /// Sequences to include (the first ones by name).
    #[arg(long, default_value_t = 4)]
    pub sequences: usize,
    /// Frames per sequence.
    #[arg(long, default_value_t = 400)]
    pub frames: usize,
    /// Windows per network vector.
    #[arg(long, default_value_t = 50)]
    pub windows: usize,
    /// Recogniser vectors to write: `f32`, `int16` or `both`.
    #[arg(long, default_value = "both")]
    pub formats: String,
    /// Output vector file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gesticam vectors generate-trained`.
pub fn trained_vectors(a: &TrainedVectorsArgs) -> Result<()> {
    use gesticam_core::vectors::{VectorFile, recog};
    const _: () = assert!(I_FULL == recog::INPUT && crate::train::WINDOW == recog::WINDOW);
    let model = Model::load(&a.model)?;
    let Nets::Full(set) = &model.nets else {
        bail!(
            "{}: the board configuration needs an all-feature model",
            a.model.display()
        );
    };
    let ensemble = model.manifest.ensemble.max(1);
    if ensemble > recog::MAX_ENSEMBLE || model.manifest.nets.len() > recog::MAX_NETWORKS {
        bail!(
            "{}: {} networks in ensembles of {ensemble}; the board vectors hold at most {} networks, {} per role",
            a.model.display(),
            model.manifest.nets.len(),
            recog::MAX_NETWORKS,
            recog::MAX_ENSEMBLE
        );
    }
    if model.manifest.peak_frames != 0 {
        bail!(
            "{}: the model decides with peak picking ({} frames), which the board vector format does not carry",
            a.model.display(),
            model.manifest.peak_frames
        );
    }
    let subjects = parse_subjects(&a.subjects)?;
    let mut seqs = model.prepare_all(load(&a.msrc12, &subjects)?)?;
    seqs.truncate(a.sequences);
    let m = &model.manifest;
    let settings = recog::RecogSettings {
        fixed: false,
        gate: m.gate,
        norm: gesticam_core::gestures::PoseNorm {
            mean: core::array::from_fn(|k| m.norm_mean[k]),
            inv_std: core::array::from_fn(|k| m.norm_inv_std[k]),
        },
        decider: m.decider()?,
        ensemble: ensemble as u8,
    };
    let mut windows = windows_of::<FULL, I_FULL>(&model, &seqs)?;
    let step = (windows.len() / a.windows.max(1)).max(1);
    windows = windows.into_iter().step_by(step).take(a.windows).collect();
    let frames: Vec<Vec<Option<[f32; FULL]>>> = seqs
        .iter()
        .map(|s| s.frames.iter().take(a.frames).copied().collect())
        .collect();
    let nets: Vec<_> = m
        .nets
        .iter()
        .zip(set.f32.iter().zip(&set.q15))
        .map(|(e, (f, q))| (e.role, f, q))
        .collect();
    let formats: &[bool] = match a.formats.as_str() {
        "f32" => &[false],
        "int16" => &[true],
        "both" => &[false, true],
        other => bail!("--formats {other:?}: expected f32, int16 or both"),
    };
    // the int16 error on these windows against each network's stated bound
    let (mut worst, mut worst_ratio) = (0f32, 0f32);
    for (_, f, q) in &nets {
        for w in &windows {
            let d = (q.score(w) - f.score(w)).abs();
            worst = worst.max(d);
            worst_ratio = worst_ratio.max(d / q.bound.max(f32::MIN_POSITIVE));
        }
    }
    println!(
        "int16 vs f32 on {} windows x {} networks: largest error {worst:.2e}, at most {:.1} % of the stated bound",
        windows.len(),
        nets.len(),
        100.0 * worst_ratio
    );
    let bytes = crate::vectors::generate_trained(&nets, settings, &windows, &frames, formats)
        .map_err(|e| anyhow::anyhow!("generating vectors: {e}"))?;
    std::fs::write(&a.out, &bytes).with_context(|| format!("writing {}", a.out.display()))?;
    let f = VectorFile::parse(&bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
    let total_frames: usize = frames.iter().map(Vec::len).sum();
    println!(
        "wrote {} vectors, {} bytes, to {}: {} networks x {} windows (mlp.f32, mlp.int16), \
         gestures over {} frames ({}); instructions per frame = gestures instructions / {}",
        f.len(),
        bytes.len(),
        a.out.display(),
        nets.len(),
        windows.len(),
        total_frames,
        a.formats,
        formats.len() * total_frames
    );
    Ok(())
}
