//! `gesticam skin train|eval|cv`: the skin-colour model from a UCI-format table or marked
//! images, scored on a table.

use crate::frontend::skin;
use anyhow::{Result, bail};
use clap::Subcommand;
use std::path::PathBuf;

/// `gesticam skin`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Trains P(skin | U, V) from a UCI-format table or from marked images.
    Train {
        /// A UCI "Skin Segmentation" table (B G R label).
        #[arg(long, conflicts_with_all = ["images", "masks"])]
        table: Option<PathBuf>,
        /// A folder of images...
        #[arg(long, requires = "masks")]
        images: Option<PathBuf>,
        /// ...and their masks (same stem, PNG: 255 skin, 0 non-skin, 128 unmarked).
        #[arg(long, requires = "images")]
        masks: Option<PathBuf>,
        /// The model blob to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Scores a model on a table: accuracy, precision, recall, F1.
    Eval {
        /// The model blob.
        #[arg(long)]
        model: PathBuf,
        /// A UCI-format table.
        #[arg(long)]
        table: PathBuf,
        /// P(skin) at or above which a colour is skin, in [0, 1].
        #[arg(long, default_value_t = 0.5)]
        threshold: f32,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Block cross-validation on a table (skin and non-skin rows each cut into consecutive blocks).
    Cv {
        /// A UCI-format table.
        #[arg(long)]
        table: PathBuf,
        /// Folds.
        #[arg(long, default_value_t = 5)]
        folds: usize,
        /// P(skin) at or above which a colour is skin, in [0, 1].
        #[arg(long, default_value_t = 0.5)]
        threshold: f32,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

fn check_threshold(t: f32) -> Result<()> {
    if !(t.is_finite() && (0.0..=1.0).contains(&t)) {
        bail!("--threshold {t}: expected a probability in [0, 1]");
    }
    Ok(())
}

fn print_scores(s: &skin::Scores) {
    println!(
        "accuracy {:.4}  precision {:.4}  recall {:.4}  F1 {:.4}",
        s.accuracy, s.precision, s.recall, s.f1
    );
}

/// Runs `gesticam skin`.
pub fn handle(a: &Args) -> Result<()> {
    match &a.action {
        Action::Train {
            table,
            images,
            masks,
            out,
        } => {
            let mut inputs: Vec<(&str, &std::path::Path)> = Vec::new();
            for (flag, p) in [("--table", table), ("--images", images), ("--masks", masks)] {
                if let Some(p) = p {
                    inputs.push((flag, p.as_path()));
                }
            }
            crate::output::refuse_clashes(&[("--out", out.as_path())], &inputs)?;
            let samples = match (table, images, masks) {
                (Some(t), _, _) => skin::load_table(t)?,
                (None, Some(i), Some(m)) => skin::load_marked(i, m)?,
                _ => bail!("give --table, or --images with --masks"),
            };
            let model = skin::train(&samples);
            skin::save_model(out, &model)?;
            let skin_rows = samples.iter().filter(|s| s.skin).count();
            println!(
                "trained on {} samples ({skin_rows} skin); wrote {}",
                samples.len(),
                out.display()
            );
        }
        Action::Eval {
            model,
            table,
            threshold,
            json,
        } => {
            check_threshold(*threshold)?;
            let m = skin::load_model(model)?;
            let s = skin::scores(skin::confusion(&m, &skin::load_table(table)?, *threshold));
            if *json {
                println!("{}", serde_json::to_string(&s)?);
            } else {
                print_scores(&s);
            }
        }
        Action::Cv {
            table,
            folds,
            threshold,
            json,
        } => {
            check_threshold(*threshold)?;
            let samples = skin::load_table(table)?;
            let (per, pooled) = skin::cross_validate(&samples, *folds, *threshold)?;
            if *json {
                println!("{}", serde_json::json!({"folds": per, "pooled": pooled}));
            } else {
                for (i, s) in per.iter().enumerate() {
                    print!("fold {}: ", i + 1);
                    print_scores(s);
                }
                print!("pooled: ");
                print_scores(&pooled);
            }
        }
    }
    Ok(())
}
