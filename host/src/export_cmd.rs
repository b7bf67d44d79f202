//! `gesticam export-recording`: MSRC-12 sequences written as gesticam recordings (`.gcrec`),
//! the format users record their own gestures in.

use crate::recognition::dataset::{load_msrc12, parse_subjects};
use crate::recognition::features::{FULL, GESTURES, PositionUnit, THESIS};
use crate::recognition::recording;
use crate::recognition::train::TrainConfig;
use anyhow::{Context, Result, bail};
use std::path::PathBuf;

/// `gesticam export-recording`.
#[derive(clap::Args, Debug)]
pub struct Args {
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

/// Runs `gesticam export-recording`.
pub fn handle(a: &Args) -> Result<()> {
    crate::output::refuse_clashes(&[("--out", &a.out)], &[("--msrc12", &a.msrc12)])?;
    if a.features != THESIS && a.features != FULL {
        bail!("--features must be {THESIS} or {FULL}");
    }
    let unit = match &a.unit {
        None => TrainConfig::default().position_unit,
        Some(u) => PositionUnit::from_name(u).with_context(|| {
            format!("--unit {u:?}: expected shoulder-width, arm-length or body-lengths")
        })?,
    };
    let subjects = parse_subjects(&a.subjects)?;
    let seqs = load_msrc12(&a.msrc12, &subjects)?
        .iter()
        .map(|s| Ok(s.in_unit(unit)?.into_owned()))
        .collect::<Result<Vec<_>>>()?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    for s in &seqs {
        let p = a.out.join(format!("{}.{}", s.name, recording::EXTENSION));
        std::fs::write(&p, recording::to_text(s, a.features))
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
