//! Folders of labelled sequences: MSRC-12 skeletons (`.csv[.gz]` with `.tagstream`) or
//! gesticam recordings (`.gcrec`), chosen by subject.

use crate::recognition::features::{GESTURES, PositionUnit, gesture_name, skeleton_features};
use crate::recognition::msrc12;
use crate::recognition::sequence::{Sequence, TagFrame};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The subject number of an MSRC-12 file name `..._pNN.csv[.gz]`.
pub fn subject_of(path: &Path) -> Option<u32> {
    let name = path.file_name()?.to_str()?;
    let stem = name.split('.').next()?;
    stem.rsplit('_').next()?.strip_prefix('p')?.parse().ok()
}

/// Parses a subject list such as `1-10`, `1,3,5-7`.
pub fn parse_subjects(s: &str) -> Result<Vec<u32>> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        if let Some((a, b)) = part.split_once('-') {
            let (a, b): (u32, u32) = (
                a.trim()
                    .parse()
                    .with_context(|| format!("subject range {part:?}"))?,
                b.trim()
                    .parse()
                    .with_context(|| format!("subject range {part:?}"))?,
            );
            if a > b {
                bail!("subject range {part:?} is empty");
            }
            out.extend(a..=b);
        } else {
            out.push(part.parse().with_context(|| format!("subject {part:?}"))?);
        }
    }
    out.sort_unstable();
    out.dedup();
    if out.is_empty() {
        bail!("no subjects in {s:?}");
    }
    Ok(out)
}

/// Loads one MSRC-12 sequence (skeleton file and its tagstream) with the 42 skeleton features.
pub fn load_msrc12_sequence(csv: &Path, tags: Option<&Path>) -> Result<Sequence> {
    load_msrc12_as(csv, tags, false)
}

/// Loads one MSRC-12 sequence with the camera feature set ([`crate::recognition::camera`]) or
/// the skeleton features.
pub fn load_msrc12_as(csv: &Path, tags: Option<&Path>, camera: bool) -> Result<Sequence> {
    let frames = msrc12::load_csv(csv)?;
    let mut tf = Vec::new();
    if let Some(t) = tags {
        for (frame, g) in msrc12::load_tag_frames(&frames, t)? {
            tf.push(TagFrame {
                frame,
                gesture: g - 1,
            });
        }
    }
    let name = csv
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("?")
        .trim_end_matches(".gz")
        .trim_end_matches(".csv")
        .to_string();
    let subject = subject_of(csv).with_context(|| format!("{}: no _pNN subject", csv.display()))?;
    if camera {
        return Ok(crate::recognition::camera::camera_sequence(
            name, subject, &frames, tf,
        ));
    }
    let (features, body_scale) = skeleton_features(&frames);
    Ok(Sequence {
        name,
        subject,
        frames: features,
        tags: tf,
        unit: PositionUnit::ShoulderWidth,
        kind: Default::default(),
        body_scale,
    })
}

/// Every MSRC-12 sequence of `dir` whose subject is in `subjects`, in name order.
pub fn load_msrc12(dir: &Path, subjects: &[u32]) -> Result<Vec<Sequence>> {
    load_msrc12_features(dir, subjects, false)
}

/// [`load_msrc12`] with the camera feature set when `camera`. A `.csv` whose name carries no
/// `_pNN` subject is noted ([`crate::notes::note`]) and left out; one line on standard error
/// gives the counts read and skipped.
pub fn load_msrc12_features(dir: &Path, subjects: &[u32], camera: bool) -> Result<Vec<Sequence>> {
    let listing = msrc12::list_sequences(dir)?;
    let mut tally = listing.tally.clone();
    let mut chosen: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
    let mut without_tags = 0;
    for (c, t) in &listing.sequences {
        match subject_of(c) {
            Some(s) if subjects.contains(&s) => {
                without_tags += usize::from(t.is_none());
                chosen.push((c.clone(), t.clone()));
            }
            Some(_) => {}
            None => {
                crate::notes::note(format!(
                    "{}: no _pNN subject in the name; left out",
                    c.display()
                ))?;
                tally.skip("not named _pNN");
            }
        }
    }
    if chosen.is_empty() {
        bail!("{}: no sequences of subjects {subjects:?}", dir.display());
    }
    tally.read = chosen.len();
    let what = format!(
        "sequences ({without_tags} without tags; {} listed in the folder)",
        listing.sequences.len()
    );
    eprintln!("{}: {}", dir.display(), tally.summary(&what));
    chosen
        .iter()
        .map(|(c, t)| load_msrc12_as(c, t.as_deref(), camera))
        .collect()
}

/// Loads sequences from a folder: MSRC-12 skeletons if it holds `.csv`/`.csv.gz` files, else
/// gesticam recordings (`.gcrec`, see [`crate::recognition::recording`]). Every tag must be
/// one of the recogniser's gestures (`G1`…`G12`): a recording that tags another gesture of the
/// vocabulary (`pointing`, …) is refused by name, since no model here has a network for it.
pub fn load_dir(dir: &Path, subjects: &[u32]) -> Result<Vec<Sequence>> {
    load_dir_as(dir, subjects, false)
}

/// [`load_dir`] with MSRC-12 skeletons turned into the camera feature set when `camera`
/// (recordings hold their own feature set, checked where a model reads them).
pub fn load_dir_as(dir: &Path, subjects: &[u32], camera: bool) -> Result<Vec<Sequence>> {
    let seqs = if msrc12::list_sequences_noting(dir).is_ok() {
        load_msrc12_features(dir, subjects, camera)?
    } else {
        crate::recognition::recording::load_dir(dir, subjects)?
    };
    for s in &seqs {
        if let Some(t) = s.tags.iter().find(|t| usize::from(t.gesture) >= GESTURES) {
            bail!(
                "{}: {} tags {} at frame {}, which is not one of the recogniser's gestures G1..G{GESTURES}",
                dir.display(),
                s.name,
                gesture_name(t.gesture),
                t.frame
            );
        }
    }
    Ok(seqs)
}

/// [`load_dir`] with a one-line summary on standard error (sequences, frames, tags, seconds):
/// what every recognition command prints after reading its data.
pub fn load_reporting(dir: &Path, subjects: &[u32]) -> Result<Vec<Sequence>> {
    load_for(crate::recognition::train::FeatureSet::Full, dir, subjects)
}

/// [`load_reporting`] of the sequences a model of `features` reads: MSRC-12 skeletons as the
/// camera feature set for a camera model, as skeleton features otherwise.
pub fn load_for(
    features: crate::recognition::train::FeatureSet,
    dir: &Path,
    subjects: &[u32],
) -> Result<Vec<Sequence>> {
    let t0 = Instant::now();
    let camera = features == crate::recognition::train::FeatureSet::Camera;
    let s = load_dir_as(dir, subjects, camera)?;
    eprintln!(
        "loaded {} sequences, {} frames, {} tags in {:.1} s",
        s.len(),
        s.iter().map(|q| q.frames.len()).sum::<usize>(),
        s.iter().map(|q| q.tags.len()).sum::<usize>(),
        t0.elapsed().as_secs_f64()
    );
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subjects_parse() {
        assert_eq!(parse_subjects("1-3,7").unwrap(), vec![1, 2, 3, 7]);
        assert!(parse_subjects("5-2").is_err());
        assert!(parse_subjects("x").is_err());
        assert_eq!(subject_of(Path::new("/a/P1_1_10_p06.csv.gz")), Some(6));
    }
}
