//! `gesticam cv`: leave-subjects-out cross-validation of configurations and ablations
//! ([`crate::recognition::cv`]), as a table or JSON.

use crate::recognition::cv::{CvRow, cv_rows};
use crate::recognition::dataset::parse_subjects;
use crate::recognition::train::presets;
use anyhow::Result;
use std::path::PathBuf;

/// `gesticam cv`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of MSRC-12 sequences or `.gcrec` recordings.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// Subjects; folds take consecutive pairs in order.
    #[arg(long, default_value = "1-10")]
    pub subjects: String,
    /// Subjects per test fold.
    #[arg(long, default_value_t = 2)]
    pub fold_size: usize,
    /// Configurations to cross-validate (preset names or TOML files, comma-separated);
    /// `better` is also evaluated with its int16 networks (the fixed-point ablation).
    #[arg(long, default_value = "better,thesis,with-gate,no-features,no-phase")]
    pub configs: String,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gesticam cv`.
pub fn handle(a: &Args) -> Result<()> {
    let subjects = parse_subjects(&a.subjects)?;
    let configs = a
        .configs
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(presets::named_or_file)
        .collect::<Result<Vec<_>>>()?;
    if configs.is_empty() {
        anyhow::bail!("--configs {:?} names no configuration", a.configs);
    }
    let rows = cv_rows(&a.msrc12, &subjects, a.fold_size, &configs)?;
    print_cv(a, &rows)
}

fn print_cv(a: &Args, rows: &[CvRow]) -> Result<()> {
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
