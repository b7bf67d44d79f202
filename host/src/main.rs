//! The `gesticam` command.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use gesticam_core::vectors::{Group, VectorFile, check_all};
use std::path::PathBuf;
use std::time::Instant;

/// gesticam: arm-gesture recognition from a calibrated stereo pair.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The shared test vectors.
    Vectors {
        #[command(subcommand)]
        action: VectorsAction,
    },
    /// Stereo (or mono) calibration from chessboard images, correspondences or OpenCV YAML.
    Calibrate(Box<gesticam_host::calibrate_cmd::CalibrateArgs>),
}

#[derive(Subcommand)]
enum VectorsAction {
    /// Regenerates the vector file (inputs from a fixed seed, outputs from this host build).
    Generate {
        /// Where to write it.
        #[arg(long, default_value = "tests/vectors/core.gcv")]
        out: PathBuf,
    },
    /// Recomputes every vector with this host build and compares bit for bit.
    Check {
        /// The vector file.
        #[arg(long, default_value = "tests/vectors/core.gcv")]
        file: PathBuf,
    },
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Vectors { action } => match action {
            VectorsAction::Generate { out } => {
                let bytes = gesticam_host::vectors::generate()
                    .map_err(|e| anyhow::anyhow!("generating vectors: {e}"))?;
                std::fs::write(&out, &bytes)
                    .with_context(|| format!("writing {}", out.display()))?;
                let f = VectorFile::parse(&bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
                println!(
                    "wrote {} vectors, {} bytes, to {}",
                    f.len(),
                    bytes.len(),
                    out.display()
                );
            }
            VectorsAction::Check { file } => {
                let bytes =
                    std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
                let f = VectorFile::parse(&bytes)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
                let mut scratch = vec![0u8; 1 << 20];
                let t0 = Instant::now();
                let (n, same) = check_all(
                    &f,
                    &mut scratch,
                    || t0.elapsed().as_nanos() as u64,
                    |r| {
                        let name = Group::from_id(r.group).map_or("unknown", |g| g.name());
                        println!(
                            "{name:<20} vectors {:>4}  identical {:>4}  errors {}  host {:.1} µs",
                            r.vectors,
                            r.identical,
                            r.errors,
                            r.clock as f64 / 1e3
                        );
                    },
                );
                if n != same {
                    bail!("{}: {} of {n} vectors differ", file.display(), n - same);
                }
                println!("all {n} vectors identical");
            }
        },
        Command::Calibrate(args) => gesticam_host::calibrate_cmd::run(&args)?,
    }
    Ok(())
}
