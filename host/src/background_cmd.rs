//! `gesticam background run|eval`: the background stage on image folders or Y4M files, scored
//! with the CDnet rules.

use crate::frontend::background::{self, ModelKind};
use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

/// `gesticam background`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Writes one PNG mask per input frame (0 background, 255 foreground, 127 shadow).
    Run {
        /// A folder of images (sorted by name) or a .y4m file.
        #[arg(long)]
        input: PathBuf,
        /// Folder for the masks, named after the input frames.
        #[arg(long)]
        output: PathBuf,
        /// TOML file setting any background parameter (defaults: OpenCV MOG2's).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Model configuration.
        #[arg(long, value_enum, default_value = "host")]
        model: ModelKind,
        /// Mark shadows (127), overriding the config.
        #[arg(long)]
        shadows: bool,
        /// Also write foreground-probability images here.
        #[arg(long)]
        probability: Option<PathBuf>,
    },
    /// Scores masks against CDnet ground truth: precision, recall, F-measure, speed.
    Eval {
        /// Folder of input frames.
        #[arg(long)]
        input: PathBuf,
        /// Folder of ground-truth PNGs (same order).
        #[arg(long)]
        groundtruth: PathBuf,
        /// Frames scored, FIRST:LAST, 1-based inclusive (the model learns from frame 1).
        #[arg(long, default_value = "470:1000")]
        range: String,
        /// TOML parameter file.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Model configuration.
        #[arg(long, value_enum, default_value = "host")]
        model: ModelKind,
        /// Mark shadows (scored as background).
        #[arg(long)]
        shadows: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `gesticam background`.
pub fn handle(a: &Args) -> Result<()> {
    match &a.action {
        Action::Run {
            input,
            output,
            config,
            model,
            shadows,
            probability,
        } => {
            let mut p = background::load_params(config.as_deref())?;
            p.detect_shadows |= shadows;
            background::run(input, output, *model, p, probability.as_deref())
        }
        Action::Eval {
            input,
            groundtruth,
            range,
            config,
            model,
            shadows,
            json,
        } => {
            let mut p = background::load_params(config.as_deref())?;
            p.detect_shadows |= shadows;
            let range = background::parse_range(range)?;
            let r = background::eval(input, groundtruth, range, *model, p, *json)?;
            if *json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "model {:?} ({} B/pixel), frames {}..={} scored\nprecision {:.3}  recall {:.3}  F-measure {:.3}\nupdate {:.2} ns/pixel (one thread), {:.2} ms/frame end to end",
                    r.model,
                    r.bytes_per_pixel,
                    range.0,
                    range.1,
                    r.precision,
                    r.recall,
                    r.f_measure,
                    r.update_ns_per_pixel,
                    r.ms_per_frame
                );
            }
            Ok(())
        }
    }
}
