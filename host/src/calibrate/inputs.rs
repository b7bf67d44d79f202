//! The calibration's inputs: image arguments with `*` and `?` expanded, and chessboard corners
//! found in every image (with the reason for each image left out).

use anyhow::{Context, Result, anyhow, bail};
use gesticam_calib::chessboard::{DetectParams, Pattern};
use gesticam_calib::mono::View;
use std::path::{Path, PathBuf};

fn wildcard(pat: &[u8], s: &[u8]) -> bool {
    match (pat.first(), s.first()) {
        (None, None) => true,
        (Some(b'*'), _) => wildcard(&pat[1..], s) || (!s.is_empty() && wildcard(pat, &s[1..])),
        (Some(b'?'), Some(_)) => wildcard(&pat[1..], &s[1..]),
        (Some(a), Some(b)) if a == b => wildcard(&pat[1..], &s[1..]),
        _ => false,
    }
}

/// Expands `*` and `?` in the last path component of each argument; plain paths pass through.
/// The result is sorted by file name within each argument.
pub fn expand(args: &[String], flag: &str) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for a in args {
        let p = Path::new(a);
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !name.contains(['*', '?']) {
            out.push(p.to_path_buf());
            continue;
        }
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
            .with_context(|| format!("{flag} {a}: cannot list {}", dir.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| {
                e.file_name()
                    .to_str()
                    .is_some_and(|n| wildcard(name.as_bytes(), n.as_bytes()))
            })
            .map(|e| e.path())
            .collect();
        found.sort();
        if found.is_empty() {
            bail!("{flag} {a}: no file matches");
        }
        out.extend(found);
    }
    Ok(out)
}

/// Detected views of one camera: the views found and, per input image, the failure if any.
pub(crate) struct Detected {
    pub(crate) views: Vec<Option<(View, PathBuf)>>,
    pub(crate) detect_s: Vec<f64>,
    pub(crate) failures: Vec<(PathBuf, String)>,
    pub(crate) size: Option<(u32, u32)>,
}

pub(crate) fn detect_all(
    paths: &[PathBuf],
    pattern: Pattern,
    square: f64,
    p: &DetectParams,
    bar: &indicatif::ProgressBar,
) -> Result<Detected> {
    let mut views = Vec::new();
    let mut failures = Vec::new();
    let mut size: Option<(u32, u32)> = None;
    let mut detect_s = Vec::with_capacity(paths.len());
    for path in paths {
        bar.set_message(path.display().to_string());
        let g = gesticam_calib::chessboard::load_gray(path).map_err(|e| anyhow!(e))?;
        let t0 = std::time::Instant::now();
        let found = gesticam_calib::chessboard::detect(&g, pattern, p)
            .map(|c| (c, (g.width, g.height)))
            .map_err(|e| format!("{}: {e}", path.display()));
        detect_s.push(t0.elapsed().as_secs_f64());
        match found {
            Ok((corners, (w, h))) => {
                let s = (w as u32, h as u32);
                if let Some(prev) = size
                    && prev != s
                {
                    bail!(
                        "{}: image is {}x{}, the others {}x{}",
                        path.display(),
                        s.0,
                        s.1,
                        prev.0,
                        prev.1
                    );
                }
                size = Some(s);
                views.push(Some((
                    View {
                        name: path.display().to_string(),
                        object: pattern.object_points(square),
                        image: corners.iter().map(|c| [c[0] as f64, c[1] as f64]).collect(),
                    },
                    path.clone(),
                )));
            }
            Err(e) => {
                failures.push((path.clone(), e));
                views.push(None);
            }
        }
        bar.inc(1);
    }
    Ok(Detected {
        views,
        detect_s,
        failures,
        size,
    })
}
