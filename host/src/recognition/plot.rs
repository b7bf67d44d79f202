//! The loss-curve picture of a training run (plotters, bitmap backend).
//!
//! Titles, axis ticks and the legend are drawn with DejaVu Sans when the font is installed
//! (Debian `fonts-dejavu-core`, which `scripts/setup` installs); without it the curves are drawn
//! unlabelled and `loss.csv` names them.
//!
//! Two panels: left, every final network's training loss per epoch (after refitting, the
//! refit on all training subjects); right, the validation loss of the early-stopping run whose
//! minimum chose the epoch count (a dot marks it; Adam runs only). Each curve is scaled by its
//! own first value so that networks with different class balance share one axis (1.0 = the
//! loss after the first epoch). The numbers are written beside the picture: `loss.csv` for the
//! final networks and, when the networks were refit, `stopping.csv` for the early-stopping run
//! (same columns).

use crate::recognition::train::Curve;
use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// Registers DejaVu Sans as plotters' "sans-serif" once; false when no font file is found.
fn font_ready() -> bool {
    static READY: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *READY.get_or_init(|| {
        const CANDIDATES: [&str; 2] = [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
        ];
        CANDIDATES.iter().any(|p| {
            std::fs::read(p).is_ok_and(|bytes| {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
            })
        })
    })
}

/// The curves as CSV (`network,epoch,train_loss,validation_loss`).
fn curves_csv(curves: &[Curve]) -> String {
    let mut csv = String::from("network,epoch,train_loss,validation_loss\n");
    for c in curves {
        for (e, t) in c.train.iter().enumerate() {
            let v = c.validation.get(e).map_or(String::new(), |v| v.to_string());
            let _ = writeln!(csv, "{},{e},{t},{v}", c.name);
        }
    }
    csv
}

/// Draws the final networks' `curves` and the early-stopping run's `stopping` curves into a
/// PNG at `path`; writes `loss.csv` (and `stopping.csv` when the two differ) next to it.
pub fn loss_curves(curves: &[Curve], stopping: &[Curve], path: &Path) -> Result<()> {
    let csv_path = path.with_file_name("loss.csv");
    std::fs::write(&csv_path, curves_csv(curves))
        .with_context(|| format!("writing {}", csv_path.display()))?;
    let stopping = if stopping.is_empty() {
        curves
    } else {
        stopping
    };
    let refit = !std::ptr::eq(stopping, curves) && stopping != curves;
    if refit {
        let p = path.with_file_name("stopping.csv");
        std::fs::write(&p, curves_csv(stopping))
            .with_context(|| format!("writing {}", p.display()))?;
    }

    let text = font_ready();
    let legend_rows = if text {
        curves.len().div_ceil(7) as u32
    } else {
        0
    };
    let (w, h) = (1000u32, 420u32 + 18 * legend_rows);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| anyhow!("{}: drawing failed: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (plots, legend) = root.split_vertically(420);
    if text {
        for (ci, c) in curves.iter().enumerate() {
            let (col, row) = ((ci % 7) as i32, (ci / 7) as i32);
            let (x, y) = (20 + col * 140, 4 + row * 18);
            let color = Palette99::pick(ci).to_rgba();
            legend
                .draw(&Rectangle::new(
                    [(x, y + 5), (x + 16, y + 9)],
                    color.filled(),
                ))
                .map_err(|e| err(&e))?;
            legend
                .draw(&Text::new(
                    c.name.clone(),
                    (x + 20, y),
                    ("sans-serif", 13).into_font(),
                ))
                .map_err(|e| err(&e))?;
        }
    }
    let panels = plots.split_evenly((1, 2));
    let max_epochs = curves
        .iter()
        .chain(stopping)
        .map(|c| c.train.len())
        .max()
        .unwrap_or(1)
        .max(2);
    for (pi, panel) in panels.iter().enumerate() {
        let (pw, ph) = panel.dim_in_pixel();
        let (x0, y0, x1, y1) = (40i32, 24i32, pw as i32 - 15, ph as i32 - 30);
        panel
            .draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1)))
            .map_err(|e| err(&e))?;
        if text {
            let font = ("sans-serif", 14).into_font();
            let title = match (pi, refit) {
                (0, true) => "training loss, refit on all training subjects (÷ epoch 0)",
                (0, false) => "training loss per epoch (÷ epoch 0; dot: kept)",
                _ => "validation loss, early-stopping run (÷ epoch 0; dot: kept)",
            };
            panel
                .draw(&Text::new(title, (x0, 4), font.clone()))
                .map_err(|e| err(&e))?;
            let small = ("sans-serif", 12).into_font();
            for k in 0..=5 {
                let y = y1 - ((y1 - y0) as f32 * k as f32 / 5.0) as i32;
                let label = format!("{:.2}", 1.25 * k as f32 / 5.0);
                panel
                    .draw(&Text::new(label, (4, y - 6), small.clone()))
                    .map_err(|e| err(&e))?;
            }
            let last = max_epochs - 1;
            panel
                .draw(&Text::new("epoch 0", (x0, y1 + 6), small.clone()))
                .map_err(|e| err(&e))?;
            panel
                .draw(&Text::new(
                    format!("epoch {last}"),
                    (x1 - 55, y1 + 6),
                    small,
                ))
                .map_err(|e| err(&e))?;
        }
        // grid lines at 0.25 steps of the scaled loss (0 .. 1.25)
        for k in 1..5 {
            let y = y1 - ((y1 - y0) as f32 * k as f32 / 5.0) as i32;
            panel
                .draw(&PathElement::new(
                    vec![(x0, y), (x1, y)],
                    RGBColor(220, 220, 220),
                ))
                .map_err(|e| err(&e))?;
        }
        let shown = if pi == 0 { curves } else { stopping };
        for (ci, c) in shown.iter().enumerate() {
            let series = if pi == 0 { &c.train } else { &c.validation };
            let Some(&first) = series.first() else {
                continue;
            };
            let first = if first > 0.0 { first } else { 1.0 };
            let pts: Vec<(i32, i32)> = series
                .iter()
                .enumerate()
                .map(|(e, v)| {
                    let fx = e as f32 / (max_epochs - 1) as f32;
                    let fy = (v / first / 1.25).clamp(0.0, 1.0);
                    (
                        x0 + ((x1 - x0) as f32 * fx) as i32,
                        y1 - ((y1 - y0) as f32 * fy) as i32,
                    )
                })
                .collect();
            let color = Palette99::pick(ci).to_rgba();
            panel
                .draw(&PathElement::new(pts.clone(), color.stroke_width(2)))
                .map_err(|e| err(&e))?;
            // the kept epoch is the early-stopping run's choice; a refit keeps its last
            let marked = pi == 1 || !refit;
            if let Some(&kept) = pts.get(c.kept_epoch).filter(|_| marked) {
                panel
                    .draw(&Circle::new(kept, 3, color.filled()))
                    .map_err(|e| err(&e))?;
            }
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
