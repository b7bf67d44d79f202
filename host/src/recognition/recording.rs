//! A plain-text recording format for users' own gestures: pose-feature sequences with labelled
//! action points, read by `gesticam train` and `gesticam eval` like MSRC-12 folders.
//!
//! ```text
//! gesticam-recording 1
//! subject 11
//! features 9              # 9 (the thesis's pose parameters) or 42 (all, see features.rs), or
//!                         # 40: the camera feature set (gesticam_core::pose)
//! unit arm-length         # optional: the unit of the position features, shoulder-width (the
//!                         # default, what files without the line hold), arm-length or
//!                         # body-lengths (see features::PositionUnit)
//! f 0.12 -0.3 ... 0.0     # one frame: exactly `features` numbers
//! f -                     # a frame without a pose (a gap)
//! tag 57 G3               # action point of gesture G3 at frame 57 (0-based); the gestures
//!                         # are features::VOCABULARY: G1..G12, pointing, hello, attention
//! ```
//!
//! Blank lines and `#` comments are ignored; tags may come anywhere. Guarantees: every error
//! names the file and the line; a recording with 9 features has its other features NaN (the
//! recogniser treats a NaN pose as a gap, so only a thesis-feature model can use it); a tag
//! outside the recorded frames is an error.

use crate::recognition::features::{
    FULL, PositionUnit, THESIS, VOCABULARY, gesture_index, gesture_name,
};
use crate::recognition::sequence::{FeatureKind, Sequence, TagFrame};
use anyhow::{Context, Result, anyhow, bail};
use gesticam_core::pose::CAMERA_FEATURES;
use std::fmt::Write as _;
use std::path::Path;

/// The first line of a recording.
pub const HEADER: &str = "gesticam-recording 1";
/// File extension of recordings.
pub const EXTENSION: &str = "gcrec";

/// Parses a recording; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<Sequence> {
    let mut lines = text.lines().enumerate();
    let err = |line: usize, what: String| anyhow!("{}:{}: {what}", path.display(), line + 1);
    match lines.next() {
        Some((_, h)) if h.trim() == HEADER => {}
        Some((i, h)) => return Err(err(i, format!("header {h:?}, expected {HEADER:?}"))),
        None => bail!("{}: empty file, expected {HEADER:?}", path.display()),
    }
    let (mut subject, mut nfeat) = (None, None);
    let mut unit = PositionUnit::ShoulderWidth;
    let mut frames: Vec<Option<[f32; FULL]>> = Vec::new();
    let mut tags = Vec::new();
    for (i, raw) in lines {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut it = line.split_ascii_whitespace();
        let key = it.next().unwrap_or("");
        match key {
            "subject" => {
                let v = it
                    .next()
                    .ok_or_else(|| err(i, "subject needs a number".into()))?;
                subject = Some(
                    v.parse::<u32>()
                        .map_err(|_| err(i, format!("subject {v:?}")))?,
                );
            }
            "features" => {
                let v = it
                    .next()
                    .ok_or_else(|| err(i, "features needs a count".into()))?;
                let n: usize = v.parse().map_err(|_| err(i, format!("features {v:?}")))?;
                if n != THESIS && n != FULL && n != CAMERA_FEATURES {
                    return Err(err(
                        i,
                        format!(
                            "features {n}, expected {THESIS} or {FULL} (skeleton) or {CAMERA_FEATURES} (camera)"
                        ),
                    ));
                }
                nfeat = Some(n);
            }
            "unit" => {
                let v = it.next().unwrap_or("");
                unit = PositionUnit::from_name(v).ok_or_else(|| {
                    err(
                        i,
                        format!("unit {v:?}, expected shoulder-width, arm-length or body-lengths"),
                    )
                })?;
            }
            "f" => {
                let n = nfeat.ok_or_else(|| err(i, "frame before the features line".into()))?;
                let vals: Vec<&str> = it.collect();
                if vals == ["-"] {
                    frames.push(None);
                    continue;
                }
                if vals.len() != n {
                    return Err(err(
                        i,
                        format!("{} numbers, expected {n} (truncated line?)", vals.len()),
                    ));
                }
                let mut f = [f32::NAN; FULL];
                for (k, v) in vals.iter().enumerate() {
                    f[k] = v
                        .parse()
                        .map_err(|_| err(i, format!("value {} ({v:?}) is not a number", k + 1)))?;
                }
                frames.push(Some(f));
            }
            "tag" => {
                let (Some(fr), Some(g)) = (it.next(), it.next()) else {
                    return Err(err(i, "tag needs a frame and a gesture".into()));
                };
                let frame: usize = fr
                    .parse()
                    .map_err(|_| err(i, format!("tag frame {fr:?}")))?;
                let gesture = gesture_index(g).ok_or_else(|| {
                    err(
                        i,
                        format!("gesture {g:?} is not one of {}", VOCABULARY.join(", ")),
                    )
                })?;
                tags.push((i, TagFrame { frame, gesture }));
            }
            other => return Err(err(i, format!("unknown line kind {other:?}"))),
        }
    }
    if let Some((i, t)) = tags.iter().find(|(_, t)| t.frame >= frames.len()) {
        return Err(err(
            *i,
            format!("tag at frame {} but only {} frames", t.frame, frames.len()),
        ));
    }
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("?")
        .to_string();
    Ok(Sequence {
        name,
        subject: subject.ok_or_else(|| anyhow!("{}: no subject line", path.display()))?,
        frames,
        tags: tags.into_iter().map(|(_, t)| t).collect(),
        unit,
        kind: if nfeat == Some(CAMERA_FEATURES) {
            FeatureKind::Camera
        } else {
            FeatureKind::Skeleton
        },
        body_scale: Vec::new(),
    })
}

/// Writes a sequence as a recording with `features` (9 or 42) numbers per frame (and, with
/// 42, the `unit` of its positions).
pub fn to_text(seq: &Sequence, features: usize) -> String {
    let mut s = format!("{HEADER}\nsubject {}\nfeatures {features}\n", seq.subject);
    if features == FULL && seq.kind == FeatureKind::Skeleton {
        let _ = writeln!(s, "unit {}", seq.unit.name());
    }
    for f in &seq.frames {
        match f {
            None => s.push_str("f -\n"),
            Some(v) => {
                s.push('f');
                for x in &v[..features] {
                    let _ = write!(s, " {x}");
                }
                s.push('\n');
            }
        }
    }
    for t in &seq.tags {
        let _ = writeln!(s, "tag {} {}", t.frame, gesture_name(t.gesture));
    }
    s
}

/// Loads every `.gcrec` recording of `dir` whose subject is in `subjects`.
pub fn load_dir(dir: &Path, subjects: &[u32]) -> Result<Vec<Sequence>> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == EXTENSION))
        .collect();
    paths.sort();
    if paths.is_empty() {
        bail!(
            "{}: neither MSRC-12 sequences nor .{EXTENSION} recordings",
            dir.display()
        );
    }
    let mut out = Vec::new();
    for p in paths {
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let s = parse(&text, &p)?;
        if subjects.contains(&s.subject) {
            out.push(s);
        }
    }
    if out.is_empty() {
        bail!("{}: no recordings of subjects {subjects:?}", dir.display());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let text = "gesticam-recording 1\nsubject 3\nfeatures 9\n# a comment\n\
                    f 1 2 3 4 5 6 7 8 9\nf -\nf 1 2 3 4 5 6 7 8 9.5\ntag 2 G4\n";
        let s = parse(text, Path::new("a.gcrec")).unwrap();
        assert_eq!(s.subject, 3);
        assert_eq!(s.frames.len(), 3);
        assert!(s.frames[1].is_none());
        assert!(s.frames[0].unwrap()[9].is_nan());
        assert_eq!(
            s.tags,
            vec![TagFrame {
                frame: 2,
                gesture: 3
            }]
        );
        let again = parse(&to_text(&s, 9), Path::new("b.gcrec")).unwrap();
        assert_eq!(again.tags, s.tags);
        assert_eq!(again.frames[2].unwrap()[8], 9.5);

        let e = parse(
            "gesticam-recording 1\nsubject 1\nfeatures 9\nf 1 2 3\n",
            Path::new("t.gcrec"),
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("t.gcrec:4:"), "{e}");
        assert!(e.to_string().contains("truncated"), "{e}");
        // the unit of the positions: shoulder widths unless the file says otherwise
        assert_eq!(s.unit, PositionUnit::ShoulderWidth);
        let full = format!(
            "gesticam-recording 1\nsubject 2\nfeatures 42\nunit arm-length\nf{}\n",
            " 0.5".repeat(FULL)
        );
        let a = parse(&full, Path::new("u.gcrec")).unwrap();
        assert_eq!(a.unit, PositionUnit::ArmLength);
        assert!(to_text(&a, FULL).contains("\nunit arm-length\n"));
        assert_eq!(
            parse(&to_text(&a, FULL), Path::new("v.gcrec"))
                .unwrap()
                .unit,
            a.unit
        );
        let e = parse(&full.replace("arm-length", "cubits"), Path::new("w.gcrec")).unwrap_err();
        assert!(
            e.to_string().starts_with("w.gcrec:4:") && e.to_string().contains("cubits"),
            "{e}"
        );
        let e = parse("f 1\n", Path::new("h.gcrec")).unwrap_err();
        assert!(e.to_string().contains("header"), "{e}");
        let e = parse(
            "gesticam-recording 1\nsubject 1\nfeatures 9\ntag 5 G2\n",
            Path::new("x.gcrec"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("only 0 frames"), "{e}");
        let e = parse(
            "gesticam-recording 1\nsubject 1\nfeatures 9\nf 1 2 3 4 5 6 7 8 nan\ntag 0 G13\n",
            Path::new("x.gcrec"),
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("x.gcrec:5:")
                && e.to_string().contains("\"G13\" is not one of G1,"),
            "{e}"
        );
    }
}
