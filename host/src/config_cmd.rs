//! `gesticam config print|presets`: every training setting with its value, as a TOML that
//! `--config` reads back, and the built-in presets.

use crate::recognition::train::presets::{self, PRESETS};
use anyhow::Result;
use clap::Subcommand;

/// `gesticam config`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Prints every setting of a configuration as TOML (`gesticam train --config` reads it).
    Print {
        /// A preset (default: the adopted configuration, `better`).
        #[arg(long, value_parser = presets::value_parser())]
        preset: Option<String>,
    },
    /// Lists the presets, one per line: name, then what it is.
    Presets,
}

/// Runs `gesticam config`.
pub fn handle(a: &Args) -> Result<()> {
    match &a.action {
        Action::Print { preset } => {
            let cfg = presets::resolve(None, preset.as_deref())?;
            print!("{}", toml::to_string(&cfg)?);
        }
        Action::Presets => {
            for p in PRESETS {
                println!("{:<22} {}", p.name, p.summary);
            }
        }
    }
    Ok(())
}
