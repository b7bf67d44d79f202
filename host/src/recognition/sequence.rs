//! Labelled sequences of pose features: what training, evaluation and tuning read, whatever
//! the source (MSRC-12 skeletons, `.gcrec` recordings).
//!
//! Guarantees: a [`Sequence`]'s frames are `None` at gaps and finite elsewhere (the loaders
//! check it); [`Sequence::in_unit`] either converts every frame or returns an error naming the
//! sequence, never a half-converted copy.

use crate::recognition::features::{FULL, PositionUnit, set_motion};
use anyhow::{Result, bail};
use std::borrow::Cow;

/// A ground-truth action point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TagFrame {
    /// Frame index in the sequence.
    pub frame: usize,
    /// Gesture, 0-based.
    pub gesture: u8,
}

/// Which feature layout a sequence's frames hold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeatureKind {
    /// The 42 skeleton features of [`crate::recognition::features`] (their first 9 are the
    /// thesis's).
    #[default]
    Skeleton,
    /// The camera feature set of `gesticam_core::pose` in the first
    /// `gesticam_core::pose::CAMERA_FEATURES` slots (the rest NaN).
    Camera,
}

/// One labelled sequence of pose features.
#[derive(Clone, Debug)]
pub struct Sequence {
    /// Name (file stem).
    pub name: String,
    /// Subject number (MSRC-12 `pNN`; recordings give it in their header).
    pub subject: u32,
    /// Per-frame features, `None` for gaps.
    pub frames: Vec<Option<[f32; FULL]>>,
    /// Action points.
    pub tags: Vec<TagFrame>,
    /// The unit of the position features in `frames` (skeleton features).
    pub unit: PositionUnit,
    /// The layout of `frames`.
    pub kind: FeatureKind,
    /// Per frame, the factors from shoulder widths to arm lengths and to leg lengths (see
    /// [`skeleton_features`](crate::recognition::features::skeleton_features)); empty when not known (recordings, resampled copies).
    pub body_scale: Vec<[f32; 2]>,
}

impl Sequence {
    /// The sequence with its position features in `unit`: borrowed when they already are,
    /// converted from shoulder widths with [`Sequence::body_scale`] otherwise (velocities and
    /// asymmetries recomputed from the converted positions, exactly as [`skeleton_features`](crate::recognition::features::skeleton_features)
    /// computes them; a frame before any leg was measured becomes a gap in leg lengths).
    /// Limb lengths cannot be turned back into shoulder widths, and a sequence without
    /// `body_scale` cannot be converted: both are errors naming the sequence.
    pub fn in_unit(&self, unit: PositionUnit) -> Result<Cow<'_, Sequence>> {
        if self.kind == FeatureKind::Camera {
            bail!(
                "{}: holds camera features; a skeleton-feature model cannot read it (train with --features camera)",
                self.name
            );
        }
        if self.unit == unit {
            return Ok(Cow::Borrowed(self));
        }
        if self.unit != PositionUnit::ShoulderWidth || self.body_scale.len() != self.frames.len() {
            bail!(
                "{}: position features in {}, needed in {}; {}",
                self.name,
                self.unit.name(),
                unit.name(),
                if self.unit == PositionUnit::ShoulderWidth {
                    "only skeletons carry the limb lengths (export the recording again with `--unit`)"
                } else if unit == PositionUnit::ShoulderWidth {
                    "limb lengths cannot be turned back into shoulder widths"
                } else {
                    "only skeletons carry both limb lengths (export the recording again with `--unit`)"
                }
            );
        }
        let legs = unit == PositionUnit::BodyLengths;
        let mut frames = self.frames.clone();
        for (f, &[arm, leg]) in frames.iter_mut().zip(&self.body_scale) {
            if legs && leg.is_nan() {
                *f = None;
            }
            if let Some(f) = f.as_mut() {
                for k in (9..15).chain(31..40) {
                    f[k] *= arm;
                }
                if legs {
                    for v in &mut f[18..25] {
                        *v *= leg;
                    }
                }
            }
        }
        set_motion(&mut frames);
        Ok(Cow::Owned(Sequence {
            name: self.name.clone(),
            subject: self.subject,
            frames,
            tags: self.tags.clone(),
            unit,
            kind: FeatureKind::Skeleton,
            body_scale: Vec::new(),
        }))
    }
}
