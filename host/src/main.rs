//! The `gesticam` command.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use gesticam_core::vectors::{Group, VectorFile, check_all};
use gesticam_host::background_cmd::{self, ModelKind};
use gesticam_host::skin_cmd;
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
    /// Benchmarks against peers, measured in the same run.
    Bench {
        #[command(subcommand)]
        action: BenchAction,
    },
    /// The skin-colour model.
    Skin {
        #[command(subcommand)]
        action: SkinAction,
    },
    /// The background stage (adaptive Gaussian mixture).
    Background {
        #[command(subcommand)]
        action: BackgroundAction,
    },
    /// The shared test vectors.
    Vectors {
        #[command(subcommand)]
        action: VectorsAction,
    },
    /// Trains the gesture networks (thesis or better configuration) and writes a model folder.
    Train(gesticam_host::recognize_cmd::TrainArgs),
    /// Evaluates a model frame by frame with the event-matching protocol.
    Eval(gesticam_host::recognize_cmd::EvalArgs),
    /// Chooses a trained model's decision settings (thresholds, refractory periods, delay,
    /// smoothing) again on other labelled recordings, e.g. a new user's; networks unchanged.
    Tune(gesticam_host::recognize_cmd::TuneArgs),
    /// Leave-subjects-out cross-validation of configurations and ablations.
    Cv(gesticam_host::recognize_cmd::CvArgs),
    /// Writes MSRC-12 sequences as gesticam recordings (.gcrec).
    ExportRecording(gesticam_host::recognize_cmd::ExportArgs),
    /// Stereo (or mono) calibration from chessboard images, correspondences or OpenCV YAML.
    Calibrate(Box<gesticam_host::calibrate_cmd::CalibrateArgs>),
}

#[derive(Subcommand)]
enum BackgroundAction {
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

#[derive(Subcommand)]
enum SkinAction {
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
        /// P(skin) at or above which a colour is skin.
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
        /// P(skin) at or above which a colour is skin.
        #[arg(long, default_value_t = 0.5)]
        threshold: f32,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum BenchAction {
    /// Gesture-network inference time per frame on MSRC-12 sequences.
    Gestures(gesticam_host::recognize_cmd::BenchArgs),
    /// Connected-component labelling + moments beside OpenCV's connectedComponentsWithStats.
    Blobs {
        /// Folder of binary masks (PNG; 255 = set), e.g. CDnet ground truth.
        #[arg(long)]
        masks: PathBuf,
        /// Masks to use.
        #[arg(long, default_value_t = 1000)]
        frames: usize,
        /// Runs per side (the fastest counts).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Python with cv2 and numpy.
        #[arg(long, default_value = "python3")]
        python: String,
    },
    /// gesticam's background update beside OpenCV MOG2 (pip opencv-python-headless), one thread.
    Background {
        /// Folder of input frames (CDnet layout).
        #[arg(long)]
        input: PathBuf,
        /// Folder of ground truth (gtNNNNNN.png).
        #[arg(long)]
        groundtruth: PathBuf,
        /// Frames to run.
        #[arg(long, default_value_t = 1000)]
        frames: usize,
        /// Frames scored.
        #[arg(long, default_value = "470:1000")]
        range: String,
        /// Runs per side (the fastest counts).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Python with cv2 and numpy.
        #[arg(long, default_value = "python3")]
        python: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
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

/// Exit status when the reader of our standard output went away (128 + SIGPIPE, as a shell
/// reports a command ended by a broken pipe).
const BROKEN_PIPE_EXIT: i32 = 141;

/// `println!` panics when standard output is a pipe whose reader has gone (`gesticam … |
/// head`). Without `unsafe` the signal cannot be restored, so that one panic ends the program
/// quietly with [`BROKEN_PIPE_EXIT`], as other command-line tools end; every other panic is
/// reported as before.
fn quiet_on_broken_pipe() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(BROKEN_PIPE_EXIT);
        }
        report(info)
    }));
}

fn main() -> Result<()> {
    quiet_on_broken_pipe();
    let cli = Cli::parse();
    match cli.command {
        Command::Bench { action } => match action {
            BenchAction::Gestures(a) => gesticam_host::recognize_cmd::bench(&a)?,
            BenchAction::Blobs {
                masks,
                frames,
                repeat,
                python,
            } => {
                let (ns, comps, cv_ns, cv_comps, ver) =
                    gesticam_host::bench_cmd::blobs(&masks, frames, repeat, &python)?;
                println!("gesticam labelling + moments: {ns:.2} ns/pixel ({comps} components)");
                println!(
                    "OpenCV {ver} connectedComponentsWithStats: {cv_ns:.2} ns/pixel ({cv_comps} components)"
                );
                println!("ratio OpenCV/gesticam: {:.2}", cv_ns / ns);
            }
            BenchAction::Background {
                input,
                groundtruth,
                frames,
                range,
                repeat,
                python,
                json,
            } => {
                let range = background_cmd::parse_range(&range)?;
                let sides = gesticam_host::bench_cmd::background(
                    &input,
                    &groundtruth,
                    frames,
                    range,
                    repeat,
                    &python,
                )?;
                if json {
                    println!("{}", serde_json::to_string(&sides)?);
                } else {
                    let peer = sides
                        .iter()
                        .find(|s| s.name.starts_with("OpenCV"))
                        .map(|s| s.update_ns_per_pixel);
                    println!(
                        "{:<22} {:>6} {:>14} {:>9} {:>10}",
                        "model", "B/px", "update ns/px", "F", "speed-up"
                    );
                    for s in &sides {
                        let ratio = peer.map_or(f64::NAN, |p| p / s.update_ns_per_pixel);
                        println!(
                            "{:<22} {:>6} {:>14.2} {:>9.3} {:>9.2}x",
                            s.name, s.bytes_per_pixel, s.update_ns_per_pixel, s.f_measure, ratio
                        );
                    }
                }
            }
        },
        Command::Skin { action } => match action {
            SkinAction::Train {
                table,
                images,
                masks,
                out,
            } => {
                let samples = match (table, images, masks) {
                    (Some(t), _, _) => skin_cmd::load_table(&t)?,
                    (None, Some(i), Some(m)) => skin_cmd::load_marked(&i, &m)?,
                    _ => bail!("give --table, or --images with --masks"),
                };
                let model = skin_cmd::train(&samples);
                skin_cmd::save_model(&out, &model)?;
                let skin = samples.iter().filter(|s| s.skin).count();
                println!(
                    "trained on {} samples ({skin} skin); wrote {}",
                    samples.len(),
                    out.display()
                );
            }
            SkinAction::Eval {
                model,
                table,
                threshold,
                json,
            } => {
                let m = skin_cmd::load_model(&model)?;
                let s = skin_cmd::scores(skin_cmd::confusion(
                    &m,
                    &skin_cmd::load_table(&table)?,
                    threshold,
                ));
                if json {
                    println!("{}", serde_json::to_string(&s)?);
                } else {
                    println!(
                        "accuracy {:.4}  precision {:.4}  recall {:.4}  F1 {:.4}",
                        s.accuracy, s.precision, s.recall, s.f1
                    );
                }
            }
            SkinAction::Cv {
                table,
                folds,
                threshold,
                json,
            } => {
                let samples = skin_cmd::load_table(&table)?;
                let (per, pooled) = skin_cmd::cross_validate(&samples, folds, threshold)?;
                if json {
                    println!("{}", serde_json::json!({"folds": per, "pooled": pooled}));
                } else {
                    for (i, s) in per.iter().enumerate() {
                        println!(
                            "fold {}: accuracy {:.4}  precision {:.4}  recall {:.4}  F1 {:.4}",
                            i + 1,
                            s.accuracy,
                            s.precision,
                            s.recall,
                            s.f1
                        );
                    }
                    println!(
                        "pooled: accuracy {:.4}  precision {:.4}  recall {:.4}  F1 {:.4}",
                        pooled.accuracy, pooled.precision, pooled.recall, pooled.f1
                    );
                }
            }
        },
        Command::Background { action } => match action {
            BackgroundAction::Run {
                input,
                output,
                config,
                model,
                shadows,
                probability,
            } => {
                let mut p = background_cmd::load_params(config.as_deref())?;
                p.detect_shadows |= shadows;
                background_cmd::run(&input, &output, model, p, probability.as_deref())?;
            }
            BackgroundAction::Eval {
                input,
                groundtruth,
                range,
                config,
                model,
                shadows,
                json,
            } => {
                let mut p = background_cmd::load_params(config.as_deref())?;
                p.detect_shadows |= shadows;
                let range = background_cmd::parse_range(&range)?;
                let r = background_cmd::eval(&input, &groundtruth, range, model, p, json)?;
                if json {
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
            }
        },
        Command::Train(a) => gesticam_host::recognize_cmd::train(&a)?,
        Command::Eval(a) => gesticam_host::recognize_cmd::eval(&a)?,
        Command::Tune(a) => gesticam_host::recognize_cmd::tune(&a)?,
        Command::Cv(a) => gesticam_host::recognize_cmd::cv(&a)?,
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
                let mut buffers = gesticam_host::vectors::WorkBuffers::default();
                let mut work = buffers.work();
                let t0 = Instant::now();
                let (n, same) = check_all(
                    &f,
                    &mut scratch,
                    &mut work,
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
