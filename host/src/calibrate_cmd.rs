//! `gesticam calibrate`: runs the calibration ([`crate::calibrate::execute`]) and prints its
//! report (Bouguet-style text, or one JSON object).

use crate::calibrate::{execute, report_json, report_text};
use anyhow::Result;
use serde_json::json;

/// The arguments of `gesticam calibrate` (every calibration setting).
pub type Args = crate::calibrate::CalibrateArgs;

/// Runs `gesticam calibrate`: [`execute`], then the report (or JSON) on stdout.
pub fn handle(a: &Args) -> Result<()> {
    let Some(outcome) = execute(a)? else {
        if a.json {
            println!("{}", json!({"imported": a.import_opencv, "out": a.out}));
        } else {
            println!(
                "imported the OpenCV calibration from {}",
                a.import_opencv[0].display()
            );
        }
        return Ok(());
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report_json(&outcome))?);
    } else {
        print!("{}", report_text(&outcome));
        if let Some(d) = &a.draw {
            println!("\npictures of every view in {}", d.display());
        }
        if let Some(p) = &a.out {
            let what = if outcome.stereo.is_some() {
                "rig"
            } else {
                "camera file"
            };
            println!("\n{what} written to {}", p.display());
        }
        if let Some(p) = &a.export_opencv {
            println!("OpenCV YAML written to {}", p.display());
        }
    }
    Ok(())
}
