//! Rendered scenes as the tracker reads them: per sequence the two Y4M streams (read frame by
//! frame) and the truth, checked against each other and against the scene's rig.

use crate::frontend::frames::Y4mReader;
use crate::synth::output::TruthFrame;
use crate::synth::{read_truth, scene_rig, scene_sequences};
use anyhow::{Result, bail};
use gesticam_core::camera::StereoRig;
use std::path::{Path, PathBuf};

/// One sequence of a scene folder, open for reading.
pub struct StereoSequence {
    /// Its name.
    pub name: String,
    /// The left stream.
    pub left: Y4mReader,
    /// The right stream.
    pub right: Y4mReader,
    /// The truth, one entry per frame.
    pub truth: Vec<TruthFrame>,
}

/// Opens `left` and `right` as one stereo stream for `rig`: both the size the rig was
/// calibrated for (after scaling: a rig for another size is an error naming both sizes).
pub fn open_pair(left: &Path, right: &Path, rig: &StereoRig) -> Result<(Y4mReader, Y4mReader)> {
    let (l, r) = (Y4mReader::open(left)?, Y4mReader::open(right)?);
    if l.size() != r.size() {
        bail!(
            "{} is {}x{} but {} is {}x{}: the two cameras' streams must be one size",
            left.display(),
            l.size().0,
            l.size().1,
            right.display(),
            r.size().0,
            r.size().1
        );
    }
    let k = rig.left.intrinsics();
    if (k.width, k.height) != l.size() {
        bail!(
            "the rig is for {}x{} images but {} is {}x{} (scale the rig or render at its size)",
            k.width,
            k.height,
            left.display(),
            l.size().0,
            l.size().1
        );
    }
    Ok((l, r))
}

/// A scene folder: its rig and the names of its sequences.
pub struct Scene {
    /// The folder.
    pub dir: PathBuf,
    /// The written rig.
    pub rig: StereoRig,
    /// Sequence names.
    pub names: Vec<String>,
}

impl Scene {
    /// Opens a folder `gesticam synth` wrote.
    pub fn open(dir: &Path) -> Result<Scene> {
        let rig = scene_rig(dir)?;
        rig.check()
            .map_err(|e| anyhow::anyhow!("{}: {e}", dir.join("rig.toml").display()))?;
        Ok(Scene {
            dir: dir.to_path_buf(),
            rig,
            names: scene_sequences(dir)?,
        })
    }

    /// Opens sequence `name`: both streams and the truth, of one length.
    pub fn sequence(&self, name: &str) -> Result<StereoSequence> {
        let p = |s: &str| self.dir.join(format!("{name}.{s}"));
        let (left, right) = open_pair(&p("left.y4m"), &p("right.y4m"), &self.rig)?;
        let truth = read_truth(&self.dir, name)?;
        Ok(StereoSequence {
            name: name.to_string(),
            left,
            right,
            truth,
        })
    }
}

impl StereoSequence {
    /// Refuses a sequence whose streams held `frames` frames but whose truth has another count.
    pub fn check_frames(&self, frames: usize) -> Result<()> {
        if frames != self.truth.len() {
            bail!(
                "{}: the streams hold {frames} frames but its truth has {} (NAME.truth.jsonl must have one line per frame)",
                self.name,
                self.truth.len()
            );
        }
        Ok(())
    }
}
