//! The `gesticam` command: parses the command line and hands each subcommand to its
//! `*_cmd` module in `gesticam_host`.

use anyhow::Result;
use clap::{Parser, Subcommand};
use gesticam_host::{
    background_cmd, bench_cmd, calibrate_cmd, config_cmd, cv_cmd, eval_cmd, export_cmd, run_cmd,
    skin_cmd, synth_cmd, track_cmd, train_cmd, tune_cmd, vectors_cmd,
};

/// gesticam: arm-gesture recognition from a calibrated stereo pair.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    /// Treat every loader warning as an error: a duplicate or untagged sequence, a file named
    /// like no data set, a non-image in a frame folder, an image whose board is not found.
    #[arg(long, global = true)]
    strict: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Recognises gestures in a stereo pair of streams: the whole pipeline, events as they
    /// happen.
    Run(Box<run_cmd::Args>),
    /// Stereo (or mono) calibration from chessboard images, correspondences or OpenCV YAML.
    Calibrate(Box<calibrate_cmd::Args>),
    /// The background stage (adaptive Gaussian mixture).
    Background(background_cmd::Args),
    /// The skin-colour model.
    Skin(skin_cmd::Args),
    /// Trains the gesture networks and writes a model folder.
    Train(train_cmd::Args),
    /// Evaluates a model frame by frame with the event-matching protocol.
    Eval(eval_cmd::Args),
    /// Chooses a trained model's decision settings (thresholds, refractory periods, delay,
    /// smoothing) again on other labelled recordings, e.g. a new user's; networks unchanged.
    Tune(tune_cmd::Args),
    /// Leave-subjects-out cross-validation of configurations and ablations.
    Cv(cv_cmd::Args),
    /// Training configurations: every setting as TOML, the presets.
    Config(config_cmd::Args),
    /// Renders stereo scenes with ground truth from recorded or generated motion.
    Synth(Box<synth_cmd::Args>),
    /// 3D tracking: the front end and the tracker on rendered scenes or stereo video.
    Track(track_cmd::Args),
    /// Writes MSRC-12 sequences as gesticam recordings (.gcrec).
    ExportRecording(export_cmd::Args),
    /// Benchmarks against peers, measured in the same run.
    Bench(bench_cmd::Args),
    /// The shared test vectors.
    Vectors(vectors_cmd::Args),
}

fn main() {
    gesticam_host::cli::quiet_on_broken_pipe();
    let cli = Cli::parse();
    gesticam_host::notes::set_strict(cli.strict);
    let mut command = cli.command;
    if let Command::Calibrate(a) = &mut command {
        a.strict = cli.strict;
    }
    if let Err(e) = run(command) {
        // one line (the causes joined), no backtrace: what a user of a command expects
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Run(a) => run_cmd::handle(&a),
        Command::Calibrate(a) => calibrate_cmd::handle(&a),
        Command::Background(a) => background_cmd::handle(&a),
        Command::Skin(a) => skin_cmd::handle(&a),
        Command::Train(a) => train_cmd::handle(&a),
        Command::Eval(a) => eval_cmd::handle(&a),
        Command::Tune(a) => tune_cmd::handle(&a),
        Command::Cv(a) => cv_cmd::handle(&a),
        Command::Config(a) => config_cmd::handle(&a),
        Command::Synth(a) => synth_cmd::handle(&a),
        Command::Track(a) => track_cmd::handle(&a),
        Command::ExportRecording(a) => export_cmd::handle(&a),
        Command::Bench(a) => bench_cmd::handle(&a),
        Command::Vectors(a) => vectors_cmd::handle(&a),
    }
}
