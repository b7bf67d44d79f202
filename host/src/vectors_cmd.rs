//! `gesticam vectors generate|generate-trained|check|sequence`: the shared test vectors —
//! written by this host build, recomputed by any build (host, emulated board) and compared bit
//! for bit — and whole streamed sequences for the board.

use crate::recognition::dataset::{load_reporting, parse_subjects};
use crate::recognition::features::FULL;
use crate::recognition::model::{Model, Nets};
use crate::recognition::train::{I_FULL, WINDOW};
use anyhow::{Context, Result, bail};
use clap::Subcommand;
use gesticam_core::mlp::Network;
use gesticam_core::vectors::{Group, VectorFile, check_all, recog};
use std::path::PathBuf;
use std::time::Instant;

/// `gesticam vectors`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Regenerates the vector file (inputs from a fixed seed, outputs from this host build).
    Generate {
        /// Where to write it.
        #[arg(long, default_value = "tests/vectors/core.gcv")]
        out: PathBuf,
    },
    /// Writes vectors of a trained model over recorded MSRC-12 feature sequences (for the
    /// emulated board: `GESTICAM_VECTORS=<out> cargo run -p gesticam-firmware-sim ...`).
    GenerateTrained(TrainedArgs),
    /// Writes one rendered stereo sequence through the board's whole pipeline with a whole
    /// trained model as a streamed sequence (`.gcs`) for the emulated board
    /// (`GESTICAM_SEQUENCE=<out> scripts/board`), printing the events it announced.
    Sequence(SequenceArgs),
    /// Recomputes every vector with this host build and compares bit for bit.
    Check {
        /// The vector file.
        #[arg(long, default_value = "tests/vectors/core.gcv")]
        file: PathBuf,
    },
}

/// Runs `gesticam vectors`.
pub fn handle(a: &Args) -> Result<()> {
    match &a.action {
        Action::Generate { out } => {
            let bytes = crate::vectors::generate()
                .map_err(|e| anyhow::anyhow!("generating vectors: {e}"))?;
            std::fs::write(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
            let f = VectorFile::parse_exact(&bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
            println!(
                "wrote {} vectors, {} bytes, to {}",
                f.len(),
                bytes.len(),
                out.display()
            );
            Ok(())
        }
        Action::GenerateTrained(t) => trained(t),
        Action::Sequence(s) => sequence(s),
        Action::Check { file } => check(file),
    }
}

/// `gesticam vectors check`: one line per group, then the total; an error when any differs.
fn check(file: &std::path::Path) -> Result<()> {
    let bytes = std::fs::read(file).with_context(|| format!("cannot read {}", file.display()))?;
    let f =
        VectorFile::parse_exact(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let mut scratch = vec![0u8; 1 << 20];
    let mut buffers = crate::vectors::WorkBuffers::default();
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
    Ok(())
}

/// `gesticam vectors generate-trained`.
#[derive(clap::Args, Debug)]
pub struct TrainedArgs {
    /// The model folder (all-feature models only: the board configuration).
    #[arg(long)]
    pub model: PathBuf,
    /// Folder of MSRC-12 sequences or `.gcrec` recordings.
    #[arg(long)]
    pub msrc12: PathBuf,
    /// Subjects whose sequences are recorded into the vectors.
    #[arg(long, default_value = "10")]
    pub subjects: String,
    /// Sequences to include (the first ones by name).
    #[arg(long, default_value_t = 4)]
    pub sequences: usize,
    /// Frames per sequence.
    #[arg(long, default_value_t = 400)]
    pub frames: usize,
    /// Windows per network vector.
    #[arg(long, default_value_t = 50)]
    pub windows: usize,
    /// Recogniser vectors to write: `f32`, `int16` or `both`.
    #[arg(long, default_value = "both")]
    pub formats: String,
    /// Output vector file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gesticam vectors generate-trained`.
fn trained(a: &TrainedArgs) -> Result<()> {
    const _: () = assert!(I_FULL == recog::INPUT && WINDOW == recog::WINDOW);
    let model = Model::load(&a.model)?;
    let Nets::Full(set) = &model.nets else {
        bail!(
            "{}: the board configuration needs an all-feature model",
            a.model.display()
        );
    };
    let ensemble = model.manifest.ensemble.max(1);
    if ensemble > recog::MAX_ENSEMBLE || model.manifest.nets.len() > recog::MAX_NETWORKS {
        bail!(
            "{}: {} networks in ensembles of {ensemble}; the board vectors hold at most {} networks, {} per role",
            a.model.display(),
            model.manifest.nets.len(),
            recog::MAX_NETWORKS,
            recog::MAX_ENSEMBLE
        );
    }
    let subjects = parse_subjects(&a.subjects)?;
    let mut seqs = model.prepare_all(load_reporting(&a.msrc12, &subjects)?)?;
    seqs.truncate(a.sequences);
    let m = &model.manifest;
    let settings = recog::RecogSettings {
        fixed: false,
        gate: m.gate,
        norm: gesticam_core::gestures::PoseNorm {
            mean: core::array::from_fn(|k| m.norm_mean[k]),
            inv_std: core::array::from_fn(|k| m.norm_inv_std[k]),
        },
        decider: m.decider()?,
        ensemble: ensemble as u8,
    };
    let mut windows = model.ungated_windows::<FULL, I_FULL>(&seqs);
    if windows.is_empty() {
        bail!("no frames in the sequences of subjects {subjects:?}");
    }
    let step = (windows.len() / a.windows.max(1)).max(1);
    windows = windows.into_iter().step_by(step).take(a.windows).collect();
    let frames: Vec<Vec<Option<[f32; FULL]>>> = seqs
        .iter()
        .map(|s| s.frames.iter().take(a.frames).copied().collect())
        .collect();
    let nets: Vec<_> = m
        .nets
        .iter()
        .zip(set.f32.iter().zip(&set.q15))
        .map(|(e, (f, q))| (e.role, f, q))
        .collect();
    let formats: &[bool] = match a.formats.as_str() {
        "f32" => &[false],
        "int16" => &[true],
        "both" => &[false, true],
        other => bail!("--formats {other:?}: expected f32, int16 or both"),
    };
    // the int16 error on these windows against each network's stated bound
    let (mut worst, mut worst_ratio) = (0f32, 0f32);
    for (_, f, q) in &nets {
        for w in &windows {
            let d = (q.score(w) - f.score(w)).abs();
            worst = worst.max(d);
            worst_ratio = worst_ratio.max(d / q.bound.max(f32::MIN_POSITIVE));
        }
    }
    println!(
        "int16 vs f32 on {} windows x {} networks: largest error {worst:.2e}, at most {:.1} % of the stated bound",
        windows.len(),
        nets.len(),
        100.0 * worst_ratio
    );
    let bytes = crate::vectors::generate_trained(&nets, settings, &windows, &frames, formats)
        .map_err(|e| anyhow::anyhow!("generating vectors: {e}"))?;
    std::fs::write(&a.out, &bytes).with_context(|| format!("writing {}", a.out.display()))?;
    let f = VectorFile::parse_exact(&bytes).map_err(|e| anyhow::anyhow!("{e}"))?;
    let total_frames: usize = frames.iter().map(Vec::len).sum();
    println!(
        "wrote {} vectors, {} bytes, to {}: {} networks x {} windows (mlp.f32, mlp.int16), \
         gestures over {} frames ({}); instructions per frame = gestures instructions / {}",
        f.len(),
        bytes.len(),
        a.out.display(),
        nets.len(),
        windows.len(),
        total_frames,
        a.formats,
        formats.len() * total_frames
    );
    Ok(())
}

/// `gesticam vectors sequence`.
#[derive(clap::Args, Debug)]
struct SequenceArgs {
    /// A scene folder of `gesticam synth`, rendered at 160x120 (`--size 160x120`).
    #[arg(long)]
    scenes: PathBuf,
    /// The sequence (default: the scene's first).
    #[arg(long)]
    name: Option<String>,
    /// A model trained with `--features camera`: every ensemble member runs.
    #[arg(long, default_value = "host/config/model")]
    model: PathBuf,
    /// At most this many stereo frames (0: all).
    #[arg(long, default_value_t = 0)]
    max_frames: usize,
    /// A TOML of tracker parameters.
    #[arg(long)]
    tracker_config: Option<PathBuf>,
    /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
    #[command(flatten)]
    skin: crate::track_cmd::SkinSource,
    /// Where to write the `.gcs` file.
    #[arg(long)]
    out: PathBuf,
}

/// `gesticam vectors sequence`: writes the file, prints its size and the events.
fn sequence(a: &SequenceArgs) -> Result<()> {
    use crate::recognition::features::GESTURE_NAMES;
    use crate::tracker::scenes::Scene;
    let mut inputs: Vec<(&str, &std::path::Path)> =
        vec![("--scenes", &a.scenes), ("--model", &a.model)];
    if let Some(c) = &a.tracker_config {
        inputs.push(("--tracker-config", c));
    }
    crate::output::refuse_clashes(&[("--out", &a.out)], &inputs)?;
    let params = crate::track_cmd::load_tracker_params(a.tracker_config.as_deref())?;
    let model = crate::run_cmd::camera_model(&a.model)?;
    let (settings, blobs) = crate::vectors::sequence::camera_model_nets(&model, &a.model, false)?;
    let nets: Vec<_> = blobs.iter().map(|(r, b)| (*r, b.as_slice())).collect();
    let scene = Scene::open(&a.scenes)?;
    let name = match &a.name {
        Some(n) => n.clone(),
        None => scene
            .names
            .first()
            .cloned()
            .with_context(|| format!("{}: no sequence", a.scenes.display()))?,
    };
    if !scene.names.contains(&name) {
        bail!("{}: no sequence named {name}", a.scenes.display());
    }
    let mut seq = scene.sequence(&name)?;
    let total = seq.truth.len();
    let frames = if a.max_frames == 0 {
        total
    } else {
        a.max_frames.min(total)
    };
    let skin = crate::track_cmd::skin_model(&a.skin)?;
    let file = std::fs::File::create(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let mut file = std::io::BufWriter::new(file);
    let label = a.scenes.join(&name).display().to_string();
    let mut next = |a: &mut Vec<u8>, b: &mut Vec<u8>| -> Result<bool> {
        Ok(seq.left.next_into(a)? && seq.right.next_into(b)?)
    };
    let input = crate::vectors::sequence::Input {
        next: &mut next,
        name: &label,
        frames: u32::try_from(frames).context("too many frames")?,
    };
    let t0 = Instant::now();
    let written = crate::vectors::sequence::write(
        &mut file, input, &scene.rig, &params, &skin, &settings, &nets,
    );
    drop(file);
    let written = match written {
        Ok(w) => w,
        Err(e) => {
            let _ = std::fs::remove_file(&a.out);
            return Err(e);
        }
    };
    let bytes = std::fs::metadata(&a.out)
        .with_context(|| format!("cannot read {}", a.out.display()))?
        .len();
    for (f, g) in &written.events {
        let n = GESTURE_NAMES.get(usize::from(*g)).copied().unwrap_or("?");
        println!("frame {f:>6}  {n}");
    }
    let frames_run = written.frames as usize;
    let truth: Vec<_> = seq.truth.iter().take(frames_run).cloned().collect();
    let decided: Vec<(usize, u8)> = written
        .events
        .iter()
        .map(|(f, g)| (*f as usize, *g))
        .collect();
    crate::run_cmd::print_tag_match(&truth, &decided);
    println!(
        "wrote {}: {} stereo frames of {name}, {} events, {} networks ({} bytes of header), {bytes} bytes, status {:?}, in {:.1} s",
        a.out.display(),
        written.frames,
        written.events.len(),
        written.networks,
        written.header_bytes,
        written.status,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
