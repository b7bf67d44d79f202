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
    /// Trains the gesture networks (thesis or better configuration) and writes a model folder.
    Train(gesticam_host::recognize_cmd::TrainArgs),
    /// Evaluates a model frame by frame with the event-matching protocol.
    Eval(gesticam_host::recognize_cmd::EvalArgs),
    /// Leave-subjects-out cross-validation of configurations and ablations.
    Cv(gesticam_host::recognize_cmd::CvArgs),
    /// Times the networks and the recogniser per frame.
    Bench(gesticam_host::recognize_cmd::BenchArgs),
    /// Writes MSRC-12 sequences as gesticam recordings (.gcrec).
    ExportRecording(gesticam_host::recognize_cmd::ExportArgs),
}

#[derive(Subcommand)]
enum VectorsAction {
    /// Regenerates the vector file (inputs from a fixed seed, outputs from this host build).
    Generate {
        /// Where to write it.
        #[arg(long, default_value = "tests/vectors/core.gcv")]
        out: PathBuf,
    },
    /// Writes vectors of a trained model over recorded MSRC-12 feature sequences (for the
    /// emulated board: `GESTICAM_VECTORS=<out> cargo run -p gesticam-firmware-sim ...`).
    GenerateTrained(gesticam_host::recognize_cmd::TrainedVectorsArgs),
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
        Command::Train(a) => gesticam_host::recognize_cmd::train(&a)?,
        Command::Eval(a) => gesticam_host::recognize_cmd::eval(&a)?,
        Command::Cv(a) => gesticam_host::recognize_cmd::cv(&a)?,
        Command::Bench(a) => gesticam_host::recognize_cmd::bench(&a)?,
        Command::ExportRecording(a) => gesticam_host::recognize_cmd::export(&a)?,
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
            VectorsAction::GenerateTrained(a) => gesticam_host::recognize_cmd::trained_vectors(&a)?,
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
    }
    Ok(())
}
