//! One camera's front end: background model → foreground → skin probability inside it →
//! hysteresis blobs → skin-object hypotheses tracked across frames, with the skin model's
//! online adaptation on the blobs kept (thesis ch. 3).
//!
//! Memory: everything frame-sized is lent by the caller ([`FrontEndBuffers`]); the front end
//! itself holds the skin detector (23.5 KB), the blob list and the tracker.
//!
//! Guarantees: [`FrontEnd::new`] checks the buffers' sizes and every parameter once; after it
//! returns `Ok`, [`FrontEnd::push`] refuses only a frame of another size and never indexes out
//! of bounds.

use crate::background::{BackgroundError, BackgroundModel, BackgroundParams};
use crate::blobs::{self, BlobError, BlobParams, Blobs};
use crate::hypotheses::{Hypothesis, TrackError, TrackParams, Tracker};
use crate::image::{ImageError, LabelMap, LabelMapMut, Mask, MaskMut, YuyvFrame};
use crate::skin::{SkinDetector, SkinError, SkinModel, SkinParams};
use core::fmt;
use serde::{Deserialize, Serialize};

/// Frames of skin statistics the online adaptation blends in.
pub const SKIN_WINDOW: usize = 5;
/// Most blobs per frame (the largest are kept).
pub const MAX_BLOBS: usize = 16;
/// Most skin-object hypotheses tracked per camera.
pub const MAX_HYPOTHESES: usize = 8;

/// Every front-end parameter, with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrontEndParams {
    /// The background model: OpenCV MOG2's defaults but a fixed learning rate of
    /// [`FRONTEND_LEARNING_RATE`] (MOG2's automatic rate, `1/min(2·frames, 500)`, learns fast
    /// at the start and absorbs a person who stands still within two seconds).
    pub background: BackgroundParams,
    /// The skin detector.
    pub skin: SkinParams,
    /// Blob hysteresis and size.
    pub blobs: BlobParams,
    /// The hypothesis tracker.
    pub track: TrackParams,
}

/// The front end's background learning rate: a person standing still becomes background
/// after about 210 frames (7 s at 30 Hz), and the model follows an illumination step as fast.
/// Chosen on scenes rendered from MSRC-12 p01 (1/500: 82 % of the frames found, 1/2000:
/// 97.5 %, 1/5000: 97.8 %; BENCHMARKS.md measures it on p02–p10).
pub const FRONTEND_LEARNING_RATE: f32 = 0.0005;

impl Default for FrontEndParams {
    fn default() -> Self {
        FrontEndParams {
            background: BackgroundParams {
                learning_rate: Some(FRONTEND_LEARNING_RATE),
                ..BackgroundParams::default()
            },
            skin: SkinParams::default(),
            blobs: BlobParams::default(),
            track: TrackParams::default(),
        }
    }
}

/// Why the front end failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum FrontEndError {
    /// The background model refused (parameters, storage, frame size).
    Background(BackgroundError),
    /// The skin stage refused.
    Skin(SkinError),
    /// Labelling refused.
    Blobs(BlobError),
    /// The tracker refused.
    Track(TrackError),
    /// A lent buffer is too small: which, and the values it needs.
    Buffer {
        /// The buffer.
        what: &'static str,
        /// Values needed.
        needed: usize,
    },
    /// An image view could not be made (a size of zero or too large).
    Image(ImageError),
}

impl fmt::Display for FrontEndError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrontEndError::Background(e) => write!(f, "background: {e}"),
            FrontEndError::Skin(e) => write!(f, "skin: {e}"),
            FrontEndError::Blobs(e) => write!(f, "blobs: {e}"),
            FrontEndError::Track(e) => write!(f, "hypotheses: {e}"),
            FrontEndError::Buffer { what, needed } => {
                write!(f, "front-end buffer {what} needs {needed} values")
            }
            FrontEndError::Image(e) => write!(f, "front-end image: {e}"),
        }
    }
}

impl core::error::Error for FrontEndError {}

/// The frame-sized storage a front end borrows.
#[derive(Debug)]
pub struct FrontEndBuffers<'a> {
    /// The background model's state ([`FrontEnd::lens`]`.0` values).
    pub model: &'a mut [u16],
    /// Masks: foreground, skin probability, kept blobs (`3·w·h` bytes).
    pub masks: &'a mut [u8],
    /// The label map (`w·h`).
    pub labels: &'a mut [u16],
    /// Labelling scratch ([`blobs::scratch_len`] each).
    pub parent: &'a mut [u16],
    /// Labelling scratch.
    pub area: &'a mut [u32],
}

/// Counts of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FrontEndStats {
    /// Foreground pixels.
    pub foreground: u32,
    /// Blobs kept.
    pub blobs: u32,
    /// Hypotheses tracked after the frame.
    pub hypotheses: u32,
}

/// One camera's front end over a background model of `K` modes, `C` channels, tiles of `L`.
pub struct FrontEnd<'a, const K: usize, const C: usize, const L: usize> {
    bg: BackgroundModel<'a, K, C, L>,
    skin: SkinDetector<SKIN_WINDOW>,
    tracker: Tracker<MAX_HYPOTHESES>,
    blobs: Blobs<MAX_BLOBS>,
    blob_params: BlobParams,
    fg: &'a mut [u8],
    prob: &'a mut [u8],
    kept: &'a mut [u8],
    labels: &'a mut [u16],
    parent: &'a mut [u16],
    area: &'a mut [u32],
    width: u16,
    height: u16,
}

impl<'a, const K: usize, const C: usize, const L: usize> FrontEnd<'a, K, C, L> {
    /// Values each buffer needs for `width × height`: (model u16s, mask bytes, label u16s,
    /// scratch values each).
    pub const fn lens(width: u16, height: u16) -> (usize, usize, usize, usize) {
        let n = width as usize * height as usize;
        (
            BackgroundModel::<K, C, L>::storage_len(width, height),
            3 * n,
            n,
            blobs::scratch_len(width, height),
        )
    }

    /// A front end for `width × height` frames on `buf`, with the trained skin model.
    pub fn new(
        buf: FrontEndBuffers<'a>,
        width: u16,
        height: u16,
        skin: SkinModel,
        p: &FrontEndParams,
    ) -> Result<Self, FrontEndError> {
        let (nm, nb, nl, ns) = Self::lens(width, height);
        let need = |what, len: usize, needed: usize| {
            if len < needed {
                Err(FrontEndError::Buffer { what, needed })
            } else {
                Ok(())
            }
        };
        need("model", buf.model.len(), nm)?;
        need("masks", buf.masks.len(), nb)?;
        need("labels", buf.labels.len(), nl)?;
        need("parent", buf.parent.len(), ns)?;
        need("area", buf.area.len(), ns)?;
        if p.blobs.t_low == 0 || p.blobs.t_low > p.blobs.t_high {
            return Err(FrontEndError::Blobs(BlobError::BadThresholds));
        }
        let n = nl;
        let (fg, rest) = buf.masks.split_at_mut(n);
        let (prob, rest) = rest.split_at_mut(n);
        let kept = &mut rest[..n];
        Ok(FrontEnd {
            bg: BackgroundModel::new(buf.model, width, height, &p.background)
                .map_err(FrontEndError::Background)?,
            skin: SkinDetector::new(skin, &p.skin).map_err(FrontEndError::Skin)?,
            tracker: Tracker::new(p.track).map_err(FrontEndError::Track)?,
            blobs: Blobs::default(),
            blob_params: p.blobs,
            fg,
            prob,
            kept,
            labels: &mut buf.labels[..n],
            parent: &mut buf.parent[..ns],
            area: &mut buf.area[..ns],
            width,
            height,
        })
    }

    /// One frame through every stage.
    pub fn push(&mut self, frame: &YuyvFrame<'_>) -> Result<FrontEndStats, FrontEndError> {
        let (w, h) = (self.width, self.height);
        let ws = w as usize;
        let img = FrontEndError::Image;
        let stats = {
            let mut m = MaskMut::new(self.fg, w, h, ws).map_err(img)?;
            self.bg
                .update(frame, &mut m, None)
                .map_err(FrontEndError::Background)?
        };
        let fg = Mask::new(self.fg, w, h, ws).map_err(img)?;
        {
            let mut pm = MaskMut::new(self.prob, w, h, ws).map_err(img)?;
            self.skin
                .classify(frame, &fg, &mut pm)
                .map_err(FrontEndError::Skin)?;
        }
        {
            let prob = Mask::new(self.prob, w, h, ws).map_err(img)?;
            let mut l = LabelMapMut::new(self.labels, w, h, ws).map_err(img)?;
            blobs::label(
                &prob,
                &self.blob_params,
                &mut l,
                self.parent,
                self.area,
                &mut self.blobs,
            )
            .map_err(FrontEndError::Blobs)?;
            blobs::measure_chroma(frame, &l.as_plane(), &mut self.blobs).map_err(img)?;
        }
        for (k, &lab) in self.kept.iter_mut().zip(self.labels.iter()) {
            *k = if lab != 0 { 255 } else { 0 };
        }
        let kept = Mask::new(self.kept, w, h, ws).map_err(img)?;
        self.skin
            .adapt(frame, &fg, &kept)
            .map_err(FrontEndError::Skin)?;
        let labels = LabelMap::new(self.labels, w, h, ws).map_err(img)?;
        self.tracker
            .update(&labels, &self.blobs)
            .map_err(FrontEndError::Track)?;
        Ok(FrontEndStats {
            foreground: stats.foreground,
            blobs: self.blobs.list.len() as u32,
            hypotheses: self.tracker.hypotheses().len() as u32,
        })
    }

    /// The skin-object hypotheses after the last frame.
    pub fn hypotheses(&self) -> &[Hypothesis] {
        self.tracker.hypotheses()
    }

    /// The last frame's foreground mask (255 foreground, 127 shadow, 0 background).
    pub fn foreground(&self) -> Result<Mask<'_>, FrontEndError> {
        Mask::new(self.fg, self.width, self.height, self.width as usize)
            .map_err(FrontEndError::Image)
    }

    /// The last frame's skin probability inside the foreground (P · 255).
    pub fn skin_probability(&self) -> Result<Mask<'_>, FrontEndError> {
        Mask::new(self.prob, self.width, self.height, self.width as usize)
            .map_err(FrontEndError::Image)
    }

    /// Frames seen.
    pub fn frames(&self) -> u32 {
        self.bg.frames()
    }

    /// The frame size.
    pub fn size(&self) -> (u16, u16) {
        (self.width, self.height)
    }
}
