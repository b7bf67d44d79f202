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
    /// Trains P(skin | Y band, U, V) from a UCI-format table or from marked images.
    Train {
        /// Luminance bands, each with its own 32x32 chroma histogram: 1 (the thesis's
        /// P(skin | U, V)), 2 or 4.
        #[arg(long, default_value_t = skin::SkinTrain::default().bands)]
        bands: u8,
        /// Smoothing radius of the counts, in chroma bins (0..=3).
        #[arg(long, default_value_t = skin::SkinTrain::default().smooth_radius)]
        smooth: u8,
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
    /// Block cross-validation on a table (skin and non-skin rows each cut into consecutive
    /// blocks): the model of --bands/--smooth/--threshold beside the plain 32x32 P(skin | U, V)
    /// histogram at 0.5 in the same run; --select adds the nested selection of all three.
    Cv {
        /// Luminance bands of the model scored (1, 2 or 4).
        #[arg(long, default_value_t = skin::SkinTrain::default().bands)]
        bands: u8,
        /// Smoothing radius of the model scored (0..=3).
        #[arg(long, default_value_t = skin::SkinTrain::default().smooth_radius)]
        smooth: u8,
        /// Also choose bands, smoothing and threshold by inner block CV in each outer fold and
        /// score the choice on the outer test block.
        #[arg(long)]
        select: bool,
        /// Inner folds of --select.
        #[arg(long, default_value_t = 4)]
        inner_folds: usize,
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
            bands,
            smooth,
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
            let t = skin::SkinTrain {
                bands: *bands,
                smooth_radius: *smooth,
            };
            t.check()?;
            let model = skin::train(&samples, &t)?;
            skin::save_model(out, &model)?;
            let skin_rows = samples.iter().filter(|s| s.skin).count();
            println!(
                "trained on {} samples ({skin_rows} skin): {} band(s), smoothing radius {}; \
                 wrote {} ({} bytes)",
                samples.len(),
                t.bands,
                t.smooth_radius,
                out.display(),
                std::fs::metadata(out).map(|m| m.len()).unwrap_or(0)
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
            bands,
            smooth,
            select,
            inner_folds,
            table,
            folds,
            threshold,
            json,
        } => {
            check_threshold(*threshold)?;
            let t = skin::SkinTrain {
                bands: *bands,
                smooth_radius: *smooth,
            };
            t.check()?;
            let samples = skin::load_table(table)?;
            let thesis = skin::SkinTrain::THESIS;
            let reference = skin::cross_validate(&samples, *folds, 0.5, &thesis)?;
            let model = skin::cross_validate(&samples, *folds, *threshold, &t)?;
            let selected = if *select {
                Some(skin::select(&samples, *folds, *inner_folds)?)
            } else {
                None
            };
            if *json {
                let mut j = serde_json::json!({
                    "reference": {"bands": 1, "smooth_radius": 0, "threshold": 0.5,
                                  "folds": reference.0, "pooled": reference.1},
                    "model": {"bands": t.bands, "smooth_radius": t.smooth_radius,
                              "threshold": threshold, "folds": model.0, "pooled": model.1},
                });
                if let Some((per, pooled)) = &selected {
                    j["select"] = serde_json::json!({"folds": per, "pooled": pooled});
                }
                println!("{j}");
            } else {
                let name = format!(
                    "model, {} band(s), smoothing {} at {threshold}",
                    t.bands, t.smooth_radius
                );
                for (name, (per, pooled)) in [
                    (
                        "reference, 32x32 P(skin | U, V) at 0.5".to_string(),
                        &reference,
                    ),
                    (name, &model),
                ] {
                    println!("{name}:");
                    for (i, s) in per.iter().enumerate() {
                        print!("  fold {}: ", i + 1);
                        print_scores(s);
                    }
                    print!("  pooled: ");
                    print_scores(pooled);
                }
                if let Some((per, pooled)) = &selected {
                    println!("nested selection ({inner_folds} inner folds per outer fold):");
                    for (i, (sel, s)) in per.iter().enumerate() {
                        print!(
                            "  fold {}: chose {} band(s), smoothing {}, threshold {} \
                             (inner F1 {:.4}): ",
                            i + 1,
                            sel.train.bands,
                            sel.train.smooth_radius,
                            sel.threshold,
                            sel.inner_f1
                        );
                        print_scores(s);
                    }
                    print!("  pooled: ");
                    print_scores(pooled);
                }
            }
        }
    }
    Ok(())
}
