//! `gesticam tune`: a trained model's decision settings chosen again on other labelled
//! recordings (e.g. a new user's), the networks unchanged.

use crate::eval_cmd::{ModelOn, seen_by, subjects_of};
use crate::recognition::dataset::load_for;
use crate::recognition::model::tune_with;
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::time::Instant;

/// `gesticam tune`.
#[derive(clap::Args, Debug)]
pub struct Args {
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
    /// (`threshold_grid`, `refractory_grid`, `delay_grid`, `smoothing_grid`,
    /// `gesture_refractory_grid`, `per_gesture_thresholds`); the model's configuration is
    /// recorded unchanged.
    #[arg(long)]
    pub grids: Option<PathBuf>,
    /// The model folder to write (the same networks, the new decision settings).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gesticam tune`: the model's decision settings chosen again on other labelled
/// sequences (the networks unchanged).
pub fn handle(a: &Args) -> Result<()> {
    let mut inputs: Vec<(&str, &std::path::Path)> =
        vec![("--model", &a.on.model), ("--msrc12", &a.on.msrc12)];
    if let Some(v) = &a.with_validation {
        inputs.push(("--with-validation", v));
    }
    if let Some(g) = &a.grids {
        inputs.push(("--grids", g));
    }
    crate::output::refuse_clashes(&[("--out", &a.out)], &inputs)?;
    // `load` refuses a folder without sequences of the subjects asked for, naming both
    let (mut model, _, mut seqs) = a.on.open()?;
    if let Some(dir) = &a.with_validation {
        seqs.extend(load_for(
            model.manifest.features,
            dir,
            &model.manifest.validation_subjects,
        )?);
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
    let t = tune_with(&mut model, &seqs, &present, &search)?;
    let m = &model.manifest;
    println!(
        "macro-F1 over the gestures present, subjects {present:?}: {:.3} with the trained settings, {:.3} with the settings chosen on them ({:.1} s)",
        t.before,
        t.chosen,
        t0.elapsed().as_secs_f64()
    );
    if t.kept {
        println!(
            "kept the new settings: refractory {} frames, delay {}, smoothing {}, thresholds {:?}, per-gesture refractory {:?}",
            m.refractory_frames,
            m.delay_frames,
            m.smoothing,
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
