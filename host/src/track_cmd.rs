//! `gesticam track`: the 3D tracking stages on rendered scenes and stereo video.

use crate::frontend::background::ModelKind;
use crate::frontend::skin;
use crate::tracker::frontend_eval;
use crate::tracker::scenes::Scene;
use anyhow::Result;
use clap::Subcommand;
use gesticam_core::pipeline::frontend::FrontEndParams;
use std::path::PathBuf;

/// `gesticam track`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Scores the front end on rendered scenes: head and both hands found as separate skin
    /// hypotheses in the frames where they show and are apart.
    Frontend {
        /// A folder `gesticam synth` wrote.
        #[arg(long)]
        scenes: PathBuf,
        /// The background model configuration.
        #[arg(long, value_enum, default_value = "board")]
        model: ModelKind,
        /// The skin table the skin model is trained on (default: the shared data's).
        #[arg(long)]
        skin_table: Option<PathBuf>,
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

/// Reads front-end parameters (any subset; the rest default).
pub fn load_frontend_params(path: Option<&std::path::Path>) -> Result<FrontEndParams> {
    let Some(p) = path else {
        return Ok(FrontEndParams::default());
    };
    let text = std::fs::read_to_string(p)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", p.display()))?;
    toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
}

/// Runs `gesticam track`.
pub fn handle(a: &Args) -> Result<()> {
    match &a.action {
        Action::Frontend {
            scenes,
            model,
            skin_table,
            config,
            draw,
            json,
        } => {
            let scene = Scene::open(scenes)?;
            let table = skin_table.clone().unwrap_or_else(default_skin_table);
            let sm = skin::train(&skin::load_table(&table)?);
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
            }
            Ok(())
        }
    }
}
