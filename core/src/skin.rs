//! Skin colour (Argyros & Lourakis): a Bayes classifier P(skin | U, V) over a 32x32 histogram of
//! the chroma, blended online with the statistics of the last `W` frames, evaluated only inside
//! the foreground.
//!
//! - Training (host): `P(s|c) = n_skin(c) / n(c)` per chroma bin `c = (U >> 3, V >> 3)`, which
//!   equals `P(c|s)·P(s)/P(c)` (Bayes) with the priors of the training data. Empty bins have
//!   probability 0.
//! - Online: after the blob stage has decided which foreground pixels are skin, [`SkinDetector::adapt`]
//!   adds the frame's counts (skin pixels and all foreground pixels per bin) to a ring of the last
//!   `W` frames; `P_recent(s|c) = Σ skin / Σ all` over the ring (bins never seen keep `P_train`),
//!   and the model used is `P = γ·P_train + (1 − γ)·P_recent`.
//! - Hysteresis happens in [`crate::blobs`]: pixels with `P ≥ T_max` seed blobs, connected
//!   pixels with `P ≥ T_min` join them.
//!
//! Formats: probabilities are `prob_q16` in the trained model (P · 65535) and `prob_q8` (P · 255)
//! in the per-pixel output. Memory: `SkinDetector<W>` holds `4·1024·W + 3·1024` bytes
//! (W = 5: 23.5 KB), nothing frame-sized.
//!
//! Guarantees: after [`SkinModel::from_postcard`] returns `Ok`, the model has exactly
//! [`BINS`]² bins; `classify` and `adapt` reject frames and masks of different sizes and never
//! index out of bounds or divide by zero (a bin's ratio is taken only when its count is > 0).

use crate::image::{ImageError, Mask, MaskMut, YuyvFrame};
use core::fmt;
use serde::{Deserialize, Serialize};

/// Histogram bins per chroma axis.
pub const BINS: usize = 32;
/// Chroma bits dropped to index a bin (256 / 32 = 8 levels per bin).
pub const BIN_SHIFT: u32 = 3;
/// Magic bytes of a skin model blob.
pub const SKIN_MAGIC: [u8; 4] = *b"GCSK";
/// Format version of the skin model blob.
pub const SKIN_FORMAT_VERSION: u16 = 1;
/// Bytes enough for a skin model blob.
pub const SKIN_BLOB_MAX_BYTES: usize = 16 + 3 * BINS * BINS;

/// The bin of a chroma pair.
#[inline(always)]
pub fn bin(u: u8, v: u8) -> usize {
    ((u >> BIN_SHIFT) as usize) * BINS + (v >> BIN_SHIFT) as usize
}

/// Errors of the skin stage.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum SkinError {
    /// The blob does not start with [`SKIN_MAGIC`].
    BadMagic,
    /// Another blob version.
    Version {
        /// Found.
        found: u16,
        /// Read by this build.
        expected: u16,
    },
    /// The blob's histogram has another shape.
    Shape {
        /// Bins along U and V found.
        bins: (u16, u16),
        /// Probability values found.
        values: usize,
    },
    /// The blob is truncated or malformed.
    Malformed,
    /// The output buffer is too small.
    BufferTooSmall,
    /// A parameter is out of range; names which.
    BadParameter(&'static str),
    /// A frame and a mask differ in size.
    SizeMismatch(ImageError),
}

impl fmt::Display for SkinError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SkinError::BadMagic => write!(f, "not a gesticam skin model (bad magic)"),
            SkinError::Version { found, expected } => {
                write!(f, "skin model version {found}, this build reads {expected}")
            }
            SkinError::Shape { bins, values } => write!(
                f,
                "skin model is {}x{} bins with {values} values, this build needs {BINS}x{BINS} with {}",
                bins.0,
                bins.1,
                BINS * BINS
            ),
            SkinError::Malformed => write!(f, "skin model truncated or malformed"),
            SkinError::BufferTooSmall => write!(f, "buffer too small for the skin model"),
            SkinError::BadParameter(p) => write!(f, "skin parameter {p} is out of range"),
            SkinError::SizeMismatch(e) => write!(f, "skin: {e}"),
        }
    }
}

impl core::error::Error for SkinError {}

/// A trained P(skin | U, V) table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkinModel {
    /// P(s|c) · 65535 per bin, `bin(u, v)` order.
    pub prob_q16: [u16; BINS * BINS],
}

#[derive(Serialize, Deserialize)]
struct SkinBlob {
    magic: [u8; 4],
    version: u16,
    bins_u: u16,
    bins_v: u16,
    prob_q16: heapless::Vec<u16, { BINS * BINS }>,
}

impl SkinModel {
    /// From per-bin counts of skin and of all training pixels (`P = skin / all`, 0 for empty bins).
    pub fn from_counts(skin: &[u32; BINS * BINS], all: &[u32; BINS * BINS]) -> Self {
        let mut prob_q16 = [0u16; BINS * BINS];
        for ((p, &s), &a) in prob_q16.iter_mut().zip(skin).zip(all) {
            if a > 0 {
                *p = ((s.min(a) as u64 * 65535 + a as u64 / 2) / a as u64) as u16;
            }
        }
        SkinModel { prob_q16 }
    }

    /// P(s | U, V) in [0, 1].
    pub fn probability(&self, u: u8, v: u8) -> f32 {
        self.prob_q16.get(bin(u, v)).copied().unwrap_or(0) as f32 / 65535.0
    }

    /// Writes the versioned postcard blob into `buf`; returns its length.
    pub fn to_postcard(&self, buf: &mut [u8]) -> Result<usize, SkinError> {
        let mut v = heapless::Vec::new();
        v.extend_from_slice(&self.prob_q16)
            .map_err(|_| SkinError::BufferTooSmall)?;
        let blob = SkinBlob {
            magic: SKIN_MAGIC,
            version: SKIN_FORMAT_VERSION,
            bins_u: BINS as u16,
            bins_v: BINS as u16,
            prob_q16: v,
        };
        Ok(postcard::to_slice(&blob, buf)
            .map_err(|_| SkinError::BufferTooSmall)?
            .len())
    }

    /// Reads a blob, checking magic, version and shape; trailing bytes are an error.
    pub fn from_postcard(bytes: &[u8]) -> Result<Self, SkinError> {
        if bytes.get(..4) != Some(&SKIN_MAGIC[..]) {
            return Err(SkinError::BadMagic);
        }
        #[derive(Deserialize)]
        struct Head {
            _magic: [u8; 4],
            version: u16,
            bins_u: u16,
            bins_v: u16,
            values: usize,
        }
        let (h, _): (Head, _) =
            postcard::take_from_bytes(bytes).map_err(|_| SkinError::Malformed)?;
        if h.version != SKIN_FORMAT_VERSION {
            return Err(SkinError::Version {
                found: h.version,
                expected: SKIN_FORMAT_VERSION,
            });
        }
        if h.bins_u as usize != BINS || h.bins_v as usize != BINS || h.values != BINS * BINS {
            return Err(SkinError::Shape {
                bins: (h.bins_u, h.bins_v),
                values: h.values,
            });
        }
        let (blob, rest): (SkinBlob, _) =
            postcard::take_from_bytes(bytes).map_err(|_| SkinError::Malformed)?;
        if !rest.is_empty() {
            return Err(SkinError::Malformed);
        }
        let mut prob_q16 = [0u16; BINS * BINS];
        prob_q16.copy_from_slice(&blob.prob_q16);
        Ok(SkinModel { prob_q16 })
    }
}

/// Online-adaptation and output parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkinParams {
    /// γ: weight of the trained model in the blend (1 = no adaptation). Default 0.8.
    pub gamma: f32,
    /// Frames before the recent statistics are used at all (they need support). Default 1.
    pub min_frames: u32,
}

impl Default for SkinParams {
    fn default() -> Self {
        SkinParams {
            gamma: 0.8,
            min_frames: 1,
        }
    }
}

/// The adaptive detector: the trained model, a ring of the last `W` frames' counts, and the
/// blended table in use.
pub struct SkinDetector<const W: usize> {
    trained: SkinModel,
    ring_skin: [[u16; BINS * BINS]; W],
    ring_all: [[u16; BINS * BINS]; W],
    head: usize,
    frames: u32,
    gamma_q8: u32,
    min_frames: u32,
    blended_q8: [u8; BINS * BINS],
}

fn same_size(a: (u16, u16), b: (u16, u16)) -> Result<(), SkinError> {
    if a == b {
        Ok(())
    } else {
        Err(SkinError::SizeMismatch(ImageError::SizeMismatch {
            expected: a,
            found: b,
        }))
    }
}

impl<const W: usize> SkinDetector<W> {
    const CHECK: () = assert!(W >= 1, "the adaptation window needs at least one frame");

    /// A detector from a trained model.
    pub fn new(trained: SkinModel, params: &SkinParams) -> Result<Self, SkinError> {
        let () = Self::CHECK;
        if !(params.gamma.is_finite() && (0.0..=1.0).contains(&params.gamma)) {
            return Err(SkinError::BadParameter("gamma"));
        }
        let mut d = SkinDetector {
            trained,
            ring_skin: [[0; BINS * BINS]; W],
            ring_all: [[0; BINS * BINS]; W],
            head: 0,
            frames: 0,
            gamma_q8: (params.gamma * 256.0 + 0.5) as u32,
            min_frames: params.min_frames,
            blended_q8: [0; BINS * BINS],
        };
        d.reblend();
        Ok(d)
    }

    /// The probability table in use, P · 255 per bin.
    pub fn table_q8(&self) -> &[u8; BINS * BINS] {
        &self.blended_q8
    }

    fn reblend(&mut self) {
        let use_recent = self.frames >= self.min_frames.max(1);
        for (i, out) in self.blended_q8.iter_mut().enumerate() {
            let t = self.trained.prob_q16.get(i).copied().unwrap_or(0) as u32;
            let t_q8 = (t * 255 + 32767) / 65535;
            let (mut s, mut a) = (0u32, 0u32);
            for (rs, ra) in self.ring_skin.iter().zip(&self.ring_all) {
                s += rs.get(i).copied().unwrap_or(0) as u32;
                a += ra.get(i).copied().unwrap_or(0) as u32;
            }
            let v = if use_recent && a > 0 {
                let r_q8 = (s.min(a) * 255 + a / 2) / a;
                (self.gamma_q8 * t_q8 + (256 - self.gamma_q8) * r_q8 + 128) >> 8
            } else {
                t_q8
            };
            *out = v.min(255) as u8;
        }
    }

    /// Skin probability (P · 255) of every foreground pixel (`foreground[p] == 255`) into `out`;
    /// 0 elsewhere.
    pub fn classify(
        &self,
        frame: &YuyvFrame<'_>,
        foreground: &Mask<'_>,
        out: &mut MaskMut<'_>,
    ) -> Result<(), SkinError> {
        let size = (frame.width(), frame.height());
        same_size(size, (foreground.width(), foreground.height()))?;
        same_size(size, (out.width(), out.height()))?;
        for y in 0..frame.height() {
            let (Some(src), Some(fg), Some(dst)) =
                (frame.row(y), foreground.row(y), out.row_mut(y))
            else {
                break;
            };
            for ((s4, f2), d2) in src
                .chunks_exact(4)
                .zip(fg.chunks_exact(2))
                .zip(dst.chunks_exact_mut(2))
            {
                let p = self.blended_q8.get(bin(s4[1], s4[3])).copied().unwrap_or(0);
                d2[0] = if f2[0] == 255 { p } else { 0 };
                d2[1] = if f2[1] == 255 { p } else { 0 };
            }
        }
        Ok(())
    }

    /// Adds this frame's statistics — per bin, the foreground pixels and those the blob stage
    /// kept as skin (`skin[p] != 0`) — to the window, dropping the oldest frame, and re-blends.
    pub fn adapt(
        &mut self,
        frame: &YuyvFrame<'_>,
        foreground: &Mask<'_>,
        skin: &Mask<'_>,
    ) -> Result<(), SkinError> {
        let size = (frame.width(), frame.height());
        same_size(size, (foreground.width(), foreground.height()))?;
        same_size(size, (skin.width(), skin.height()))?;
        let slot = self.head % W;
        let (Some(rs), Some(ra)) = (self.ring_skin.get_mut(slot), self.ring_all.get_mut(slot))
        else {
            return Ok(());
        };
        rs.fill(0);
        ra.fill(0);
        for y in 0..frame.height() {
            let (Some(src), Some(fg), Some(sk)) = (frame.row(y), foreground.row(y), skin.row(y))
            else {
                break;
            };
            for ((s4, f2), k2) in src
                .chunks_exact(4)
                .zip(fg.chunks_exact(2))
                .zip(sk.chunks_exact(2))
            {
                let b = bin(s4[1], s4[3]);
                for j in 0..2 {
                    if f2[j] == 255 {
                        if let Some(c) = ra.get_mut(b) {
                            *c = c.saturating_add(1);
                        }
                        if k2[j] != 0
                            && let Some(c) = rs.get_mut(b)
                        {
                            *c = c.saturating_add(1);
                        }
                    }
                }
            }
        }
        self.head = (self.head + 1) % W;
        self.frames = self.frames.saturating_add(1);
        self.reblend();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> SkinModel {
        let mut skin = [0u32; BINS * BINS];
        let mut all = [0u32; BINS * BINS];
        skin[bin(110, 160)] = 90;
        all[bin(110, 160)] = 100;
        all[bin(128, 128)] = 100;
        SkinModel::from_counts(&skin, &all)
    }

    #[test]
    fn bayes_ratio_and_blob_round_trip() {
        let m = model();
        assert!((m.probability(110, 160) - 0.9).abs() < 1e-4);
        assert_eq!(m.probability(128, 128), 0.0);
        let mut buf = [0u8; SKIN_BLOB_MAX_BYTES];
        let n = m.to_postcard(&mut buf).unwrap();
        assert_eq!(SkinModel::from_postcard(&buf[..n]).unwrap(), m);
        assert_eq!(
            SkinModel::from_postcard(&buf[..n - 1]),
            Err(SkinError::Malformed)
        );
        let mut b = buf;
        b[4] = 9;
        assert_eq!(
            SkinModel::from_postcard(&b[..n]),
            Err(SkinError::Version {
                found: 9,
                expected: 1
            })
        );
        let mut b = buf;
        b[5] = 16; // bins_u = 16
        assert!(matches!(
            SkinModel::from_postcard(&b[..n]),
            Err(SkinError::Shape { bins: (16, 32), .. })
        ));
        assert_eq!(SkinModel::from_postcard(b"XXXX"), Err(SkinError::BadMagic));
    }

    #[test]
    fn only_foreground_is_classified_and_adaptation_blends() {
        let mut d = SkinDetector::<3>::new(
            model(),
            &SkinParams {
                gamma: 0.5,
                min_frames: 1,
            },
        )
        .unwrap();
        let frame = [100u8, 110, 100, 160, 100, 110, 100, 160];
        let f = YuyvFrame::packed(&frame, 4, 1).unwrap();
        let fgb = [255u8, 0, 255, 255];
        let fg = Mask::new(&fgb, 4, 1, 4).unwrap();
        let mut out = [0u8; 4];
        let mut o = MaskMut::new(&mut out, 4, 1, 4).unwrap();
        d.classify(&f, &fg, &mut o).unwrap();
        assert_eq!(out, [230, 0, 230, 230]);
        // the blob stage rejected every pixel of this colour: the blend halves towards 0
        let none = [0u8; 4];
        d.adapt(&f, &fg, &Mask::new(&none, 4, 1, 4).unwrap())
            .unwrap();
        assert_eq!(d.table_q8()[bin(110, 160)], 115);
        // unseen bins keep the trained value
        assert_eq!(d.table_q8()[bin(128, 128)], 0);
        let small = [0u8; 2];
        assert!(matches!(
            d.classify(
                &f,
                &Mask::new(&small, 2, 1, 2).unwrap(),
                &mut MaskMut::new(&mut out, 4, 1, 4).unwrap()
            ),
            Err(SkinError::SizeMismatch(_))
        ));
        assert!(
            SkinDetector::<2>::new(
                model(),
                &SkinParams {
                    gamma: 1.5,
                    min_frames: 1
                }
            )
            .is_err()
        );
    }
}
