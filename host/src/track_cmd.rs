//! `gesticam track`: the 3D tracking stages on rendered scenes and stereo video.

use crate::frontend::background::ModelKind;
use crate::frontend::skin;
use crate::tracker::frontend_eval;
use crate::tracker::scenes::Scene;
use anyhow::{Result, bail};
use clap::Subcommand;
use gesticam_core::pipeline::frontend::FrontEndParams;
use gesticam_core::pipeline::tracker::TrackerParams;
use std::path::PathBuf;

/// `gesticam track`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Tracks a person in a stereo pair of Y4M streams: poses as JSON lines, pictures.
    Run {
        /// The left camera's stream.
        #[arg(long)]
        left: PathBuf,
        /// The right camera's stream.
        #[arg(long)]
        right: PathBuf,
        /// The rig (TOML from `gesticam calibrate`, or `bundled`), for the streams' size.
        #[arg(long)]
        rig: PathBuf,
        /// Write one pose per frame as JSON lines here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write every 5th frame with the front end, the located targets and the projected
        /// arms drawn on it into this folder.
        #[arg(long)]
        draw: Option<PathBuf>,
        /// The background model configuration.
        #[arg(long, value_enum, default_value = "board")]
        model: ModelKind,
        /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
        #[command(flatten)]
        skin: crate::track_cmd::SkinSource,
        /// A TOML of tracker parameters (`[frontend]`, `[locate]`, `[arms]`, …).
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Writes the camera feature set of every sequence of rendered scenes, as the tracker sees
    /// it (or from the truth's joints), as recordings (`.gcrec`) with the scenes' tags: what a
    /// camera-feature model trains on.
    Export {
        /// A folder `gesticam synth` wrote.
        #[arg(long)]
        scenes: PathBuf,
        /// The folder of recordings to write.
        #[arg(long)]
        out: PathBuf,
        /// Features from the truth's joints instead of the tracker.
        #[arg(long)]
        from_truth: bool,
        /// The subject number written into the recordings (default: 1000 + the sequence's
        /// index); an MSRC-12 sequence keeps its `pNN`.
        #[arg(long)]
        subject: Option<u32>,
        /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
        #[command(flatten)]
        skin: crate::track_cmd::SkinSource,
        /// A TOML of tracker parameters.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Scores the tracker on rendered scenes against their truth.
    Eval {
        /// A folder `gesticam synth` wrote.
        #[arg(long)]
        scenes: PathBuf,
        /// The background model configuration.
        #[arg(long, value_enum, default_value = "board")]
        model: ModelKind,
        /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
        #[command(flatten)]
        skin: crate::track_cmd::SkinSource,
        /// A TOML of tracker parameters (`[frontend]`, `[locate]`, `[arms]`, …).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Scores the front end on rendered scenes: head and both hands found as separate skin
    /// hypotheses in the frames where they show and are apart.
    Frontend {
        /// A folder `gesticam synth` wrote.
        #[arg(long)]
        scenes: PathBuf,
        /// The background model configuration.
        #[arg(long, value_enum, default_value = "board")]
        model: ModelKind,
        /// The skin model (`--skin-table`, `--skin-bands`, `--skin-smooth`).
        #[command(flatten)]
        skin: crate::track_cmd::SkinSource,
        /// A TOML of front-end parameters (`[background]`, `[skin]`, `[blobs]`, `[track]`).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Also write every 10th left frame with the front end's view drawn on it here.
        #[arg(long)]
        draw: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// The default skin table: the shared data's dev half.
pub fn default_skin_table() -> PathBuf {
    crate::data::data_root().join("skin/uci-skin-nonskin-dev.txt")
}

/// Reads a TOML of parameters (any subset; the rest default), or the defaults without a file.
fn read_params<T: serde::de::DeserializeOwned + Default>(
    path: Option<&std::path::Path>,
) -> Result<T> {
    let Some(p) = path else {
        return Ok(T::default());
    };
    let text = std::fs::read_to_string(p)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", p.display()))?;
    toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
}

/// Reads front-end parameters (any subset; the rest default); the hypothesis tracker's and the
/// blob thresholds' ranges are checked here, naming the file and the section.
pub fn load_frontend_params(path: Option<&std::path::Path>) -> Result<FrontEndParams> {
    let f: FrontEndParams = read_params(path)?;
    if let Some(p) = path {
        check_frontend(&f, p, "")?;
    }
    Ok(f)
}

/// The checks of [`load_frontend_params`], sections prefixed by `prefix` (`frontend.` inside
/// a tracker configuration).
fn check_frontend(f: &FrontEndParams, p: &std::path::Path, prefix: &str) -> Result<()> {
    gesticam_core::hypotheses::Tracker::<1>::new(f.track)
        .map_err(|e| anyhow::anyhow!("{}: [{prefix}track]: {e}", p.display()))?;
    let b = f.blobs;
    if b.t_low == 0 || b.t_low > b.t_high {
        bail!(
            "{}: [{prefix}blobs]: t_low must be 1..=t_high (t_low {}, t_high {})",
            p.display(),
            b.t_low,
            b.t_high
        );
    }
    Ok(())
}

/// Reads tracker parameters (any subset; the rest default).
pub fn load_tracker_params(path: Option<&std::path::Path>) -> Result<TrackerParams> {
    let t: TrackerParams = read_params(path)?;
    if let Some(p) = path {
        t.arms
            .validate()
            .map_err(|e| anyhow::anyhow!("{}: [arms]: {e}", p.display()))?;
        t.locate
            .validate()
            .map_err(|e| anyhow::anyhow!("{}: [locate]: {e}", p.display()))?;
        check_frontend(&t.frontend, p, "frontend.")?;
    }
    Ok(t)
}

/// Where the tracker's skin model comes from: trained on a table with these settings.
#[derive(clap::Args, Debug, Clone)]
pub struct SkinSource {
    /// The skin table the skin model is trained on (default: the shared data's).
    #[arg(long)]
    pub skin_table: Option<PathBuf>,
    /// Luminance bands of that skin model: 1 (the thesis's P(skin | U, V)), 2 or 4.
    #[arg(long, default_value_t = TRACKER_SKIN.bands)]
    pub skin_bands: u8,
    /// Smoothing radius of its counts, in chroma bins (0..=3).
    #[arg(long, default_value_t = TRACKER_SKIN.smooth_radius)]
    pub skin_smooth: u8,
}

/// The tracker's skin training settings: the thesis's one-band P(skin | U, V). The banded
/// default of `gesticam skin train` (`--skin-bands 4 --skin-smooth 1`) wins on the UCI table and
/// on the tracker's errors of two rendered subjects, but finds head and both hands in fewer
/// camera frames over all ten (BENCHMARKS.md, "3D tracking").
pub const TRACKER_SKIN: skin::SkinTrain = skin::SkinTrain::THESIS;

/// The skin model of `s` (table default: [`default_skin_table`]).
pub fn skin_model(s: &SkinSource) -> Result<gesticam_core::skin::SkinModel> {
    let table = s.skin_table.clone().unwrap_or_else(default_skin_table);
    let t = skin::SkinTrain {
        bands: s.skin_bands,
        smooth_radius: s.skin_smooth,
    };
    t.check()
        .map_err(|e| anyhow::anyhow!("--skin-bands/--skin-smooth: {e}"))?;
    skin::train(&skin::load_table(&table)?, &t)
}

/// Runs `gesticam track`.
pub fn handle(a: &Args) -> Result<()> {
    match &a.action {
        Action::Run {
            left,
            right,
            rig,
            out,
            draw,
            model,
            skin,
            config,
        } => {
            let mut outputs: Vec<(&str, &std::path::Path)> = Vec::new();
            if let Some(o) = out {
                outputs.push(("--out", o));
            }
            if let Some(d) = draw {
                outputs.push(("--draw", d));
            }
            let mut inputs: Vec<(&str, &std::path::Path)> =
                vec![("--left", left), ("--right", right), ("--rig", rig)];
            if let Some(c) = config {
                inputs.push(("--config", c));
            }
            crate::output::refuse_clashes(&outputs, &inputs)?;
            let params = load_tracker_params(config.as_deref())?;
            let rig = crate::synth::load_rig(rig)?;
            let (mut l, mut r) = crate::tracker::scenes::open_pair(left, right, &rig)?;
            let sm = skin_model(skin)?;
            crate::tracker::eval::run_to_files(
                &rig,
                &mut l,
                &mut r,
                &sm,
                &params,
                *model,
                out.as_deref(),
                draw.as_deref(),
            )
        }
        Action::Export {
            scenes,
            out,
            from_truth,
            subject,
            skin,
            config,
        } => {
            crate::output::refuse_clashes(&[("--out", out)], &[("--scenes", scenes)])?;
            let scene = Scene::open(scenes)?;
            let params = load_tracker_params(config.as_deref())?;
            let sm = skin_model(skin)?;
            let seqs = crate::tracker::recognize::scene_sequences(
                &scene,
                ModelKind::Board,
                &sm,
                &params,
                *from_truth,
                true,
            )?;
            std::fs::create_dir_all(out)
                .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", out.display()))?;
            for mut s in seqs {
                s.subject = subject.unwrap_or_else(|| {
                    crate::recognition::dataset::subject_of(std::path::Path::new(&format!(
                        "{}.csv",
                        s.name
                    )))
                    .unwrap_or(s.subject)
                });
                let p = out.join(format!(
                    "{}.{}",
                    s.name,
                    crate::recognition::recording::EXTENSION
                ));
                std::fs::write(
                    &p,
                    crate::recognition::recording::to_text(
                        &s,
                        gesticam_core::pose::CAMERA_FEATURES,
                    ),
                )
                .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", p.display()))?;
            }
            println!(
                "wrote {} recordings of camera features ({}) to {}",
                scene.names.len(),
                if *from_truth {
                    "from the truth's joints"
                } else {
                    "as the tracker sees them"
                },
                out.display()
            );
            Ok(())
        }
        Action::Eval {
            scenes,
            model,
            skin,
            config,
            json,
        } => {
            let scene = Scene::open(scenes)?;
            let params = load_tracker_params(config.as_deref())?;
            let sm = skin_model(skin)?;
            let r = crate::tracker::eval::eval(&scene, *model, &sm, &params, !json)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "{} stereo frames of {} sequences, {} scored after convergence ({} never converged)",
                    r.frames,
                    scene.names.len(),
                    r.scored,
                    r.never_converged
                );
                println!(
                    "median error: wrist {:.0} mm (90 % under {:.0}), elbow {:.0} mm, head {:.0} mm, yaw {:.1}°",
                    r.wrist_median_mm,
                    r.wrist_p90_mm,
                    r.elbow_median_mm,
                    r.head_median_mm,
                    r.yaw_median_deg
                );
                println!(
                    "located hands (before the arm filters): {:.1} % found within {:.0} mm; median {:.0} mm, {:.0} mm of it in depth (bias {:+.0}) and {:.0} mm across the ray",
                    100.0 * r.hands_found,
                    crate::tracker::eval::FOUND_MM,
                    r.hand_located_median_mm,
                    r.hand_depth_median_mm,
                    r.hand_depth_bias_mm,
                    r.hand_across_median_mm
                );
                let by: Vec<String> = crate::tracker::eval::Condition::ALL
                    .iter()
                    .filter_map(|c| r.conditions.get(c.key()).map(|x| (c.key(), x)))
                    .map(|(k, x)| {
                        format!(
                            "{k} {} hands, wrist {:.0} mm, {:.1} % found",
                            x.hands,
                            x.wrist_median_mm,
                            100.0 * x.hands_found
                        )
                    })
                    .collect();
                println!("by what the truth shows of each hand: {}", by.join("; "));
                let on: Vec<String> = crate::tracker::eval::LocatedOn::ALL
                    .iter()
                    .filter_map(|k| r.located_on.get(k.key()).map(|f| (k.key(), f)))
                    .map(|(k, f)| format!("{k} {:.1} %", 100.0 * f))
                    .collect();
                println!("located hands lie on: {}", on.join(", "));
                let reacquired = if r.reacquire_frames.is_nan() {
                    "no dropped frames".to_string()
                } else {
                    format!(
                        "reacquired {:.0} frames after dropped frames",
                        r.reacquire_frames
                    )
                };
                println!(
                    "first convergence {:.0} frames after the person appears (median); {reacquired}; {:.2} ms per stereo frame (one thread)",
                    r.converge_frames, r.ms_per_stereo_frame
                );
            }
            Ok(())
        }
        Action::Frontend {
            scenes,
            model,
            skin,
            config,
            draw,
            json,
        } => {
            let scene = Scene::open(scenes)?;
            let sm = skin_model(skin)?;
            let params = load_frontend_params(config.as_deref())?;
            let r = frontend_eval::eval(&scene, *model, &sm, &params, !json, draw.as_deref())?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "head and both hands found as separate hypotheses in {} of {} camera frames ({:.1} %) where all three show and are apart ({} camera frames with a person)",
                    r.found,
                    r.counted,
                    100.0 * r.found_share,
                    r.frames
                );
                for (name, shown, hit) in &r.per_region {
                    println!(
                        "  {name:<11} shows in {shown:>7} camera frames, a hypothesis on it in {:.1} %",
                        100.0 * *hit as f64 / (*shown).max(1) as f64
                    );
                }
                println!(
                    "front ends ({model:?} background): {:.2} ms per stereo frame (one thread)",
                    r.ms_per_stereo_frame
                );
                for ((name, a), (_, b)) in r
                    .centroid_triangulation_mm
                    .iter()
                    .zip(&r.hypothesis_triangulation_mm)
                {
                    println!(
                        "  {name:<11} triangulated from the true skin centroids {a:.0} mm from its joint (median), from the hypotheses {b:.0} mm"
                    );
                }
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A TOML file of `text` in a fresh temporary folder.
    fn toml_file(name: &str, text: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("gesticam-track-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn tracker_settings_out_of_range_name_the_file_section_and_range() {
        for (name, text, want) in [
            (
                "a.toml",
                "[frontend.track]\nmin_support_px = nan\n",
                "[frontend.track]: tracker parameter min_support_px must be in [0, 100] px",
            ),
            (
                "b.toml",
                "[frontend.blobs]\nt_low = 0\n",
                "[frontend.blobs]: t_low must be 1..=t_high",
            ),
            (
                "c.toml",
                "[locate]\nrefine_px = 40\n",
                "[locate]: locate parameter refine_px must be 0..=16",
            ),
        ] {
            let p = toml_file(name, text);
            let e = format!("{:#}", load_tracker_params(Some(&p)).unwrap_err());
            assert!(
                e.contains(&p.display().to_string()) && e.contains(want),
                "{e}"
            );
        }
        let p = toml_file("d.toml", "[track]\nellipse_scale = -1\n");
        let e = format!("{:#}", load_frontend_params(Some(&p)).unwrap_err());
        assert!(
            e.contains("[track]: tracker parameter ellipse_scale must be finite and above 0"),
            "{e}"
        );
        let p = toml_file("e.toml", "[frontend.track]\nmin_support_px = 6\n");
        assert_eq!(
            load_tracker_params(Some(&p))
                .unwrap()
                .frontend
                .track
                .min_support_px,
            6.0
        );
    }
}
