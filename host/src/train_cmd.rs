//! `gesticam train`: trains the gesture networks on labelled sequences and writes a model
//! folder (`model.json`, the blobs, `loss.png`, `loss.csv`).

use crate::recognition::dataset::{load_for, parse_subjects};
use crate::recognition::model::train_on;
use crate::recognition::train::FeatureSet;
use crate::recognition::train::presets;
use anyhow::Result;
use std::path::PathBuf;
use std::time::Instant;

/// `gesticam train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of MSRC-12 sequences (`.csv[.gz]` + `.tagstream`) or `.gcrec` recordings.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// Subjects to train on (the highest `validation_subjects` of them, 3 by default, are held out
    /// for early stopping and the decision settings, then the networks are refit on all).
    #[arg(long, default_value = "1-10")]
    pub subjects: String,
    /// A TOML training configuration (fields missing take the defaults; `gesticam config print`
    /// shows every field).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A built-in configuration instead of --config.
    #[arg(long, conflicts_with = "config", value_parser = presets::value_parser())]
    pub preset: Option<String>,
    /// The feature set, over the configuration's: `camera` (what the stereo tracker sees),
    /// `skeleton` (the 42 Kinect skeleton features) or `thesis` (its nine).
    #[arg(long, value_parser = ["camera", "skeleton", "thesis"])]
    pub features: Option<String>,
    /// The model folder to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gesticam train`.
pub fn handle(a: &Args) -> Result<()> {
    let mut cfg = presets::resolve(a.config.as_deref(), a.preset.as_deref())?;
    if let Some(f) = &a.features {
        cfg.features = match f.as_str() {
            "camera" => FeatureSet::Camera,
            "thesis" => FeatureSet::Thesis,
            _ => FeatureSet::Full,
        };
    }
    let subjects = parse_subjects(&a.subjects)?;
    let seqs = load_for(cfg.features, &a.msrc12, &subjects)?;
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
