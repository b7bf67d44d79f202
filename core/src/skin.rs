//! Skin colour (Argyros & Lourakis): a Bayes classifier P(skin | Y band, U, V) over 32x32
//! histograms of the chroma, one per luminance band, blended online with the chroma statistics
//! of the last `W` frames, evaluated only inside the foreground.
//!
//! - Training (host): `P(s|c) = n_skin(c) / n(c)` per bin `c = (Y band, U >> 3, V >> 3)`, which
//!   equals `P(c|s)·P(s)/P(c)` (Bayes) with the priors of the training data. Empty bins have
//!   probability 0. One band is the thesis's P(skin | U, V); with 2 or 4 bands
//!   (`band = Y · bands / 256`) dark and bright skin get their own chroma histograms.
//! - Online: after the blob stage has decided which foreground pixels are skin, [`SkinDetector::adapt`]
//!   adds the frame's counts (skin pixels and all foreground pixels per chroma bin) to a ring of
//!   the last `W` frames; `P_recent(s|U,V) = Σ skin / Σ all` over the ring (bins never seen keep
//!   `P_train`), and the model used is `P = γ·P_train(s|band, U, V) + (1 − γ)·P_recent(s|U, V)`.
//! - Hysteresis happens in [`crate::blobs`]: pixels with `P ≥ T_max` seed blobs, connected
//!   pixels with `P ≥ T_min` join them.
//!
//! Formats: probabilities are `prob_q16` in the trained model (P · 65535) and `prob_q8` (P · 255)
//! in the per-pixel output. Memory: `SkinDetector<W>` holds `4·1024·W + 3·1024·MAX_BANDS`
//! bytes (W = 5: 32 KB), nothing frame-sized. A model blob is `2·1024·bands + 9` bytes.
//!
//! Guarantees: after [`SkinModel::from_postcard`] or [`SkinModel::from_counts`] returns `Ok`, the
//! model has 1, 2 or 4 bands of exactly [`BINS`]² bins; `classify` and `adapt` reject frames and
//! masks of different sizes and never index out of bounds or divide by zero (a bin's ratio is
//! taken only when its count is > 0).

use crate::image::{ImageError, Mask, MaskMut, YuyvFrame};
use core::fmt;
use serde::{Deserialize, Serialize};

/// Histogram bins per chroma axis.
pub const BINS: usize = 32;
/// Chroma bits dropped to index a bin (256 / 32 = 8 levels per bin).
pub const BIN_SHIFT: u32 = 3;
/// Most luminance bands of a model.
pub const MAX_BANDS: usize = 4;
/// Chroma bins of one band.
pub const BAND_BINS: usize = BINS * BINS;
/// Magic bytes of a skin model blob.
pub const SKIN_MAGIC: [u8; 4] = *b"GCSK";
/// Format version of the skin model blob (2 adds the luminance bands; 1 is read as one band).
pub const SKIN_FORMAT_VERSION: u16 = 2;
/// Bytes enough for a skin model blob.
pub const SKIN_BLOB_MAX_BYTES: usize = 16 + 3 * MAX_BANDS * BAND_BINS;

/// The table index of a pixel: its luminance band (`y >> band_shift`) and chroma bin.
#[inline(always)]
fn index(y: u8, u: u8, v: u8, band_shift: u32) -> usize {
    ((y as usize) >> band_shift) * BAND_BINS + bin(u, v)
}

/// `log2(256 / bands)`: the shift from Y to its band; `None` unless bands is 1, 2 or 4.
fn band_shift(bands: u8) -> Option<u32> {
    match bands {
        1 => Some(8),
        2 => Some(7),
        4 => Some(6),
        _ => None,
    }
}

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
        /// Luminance bands found.
        bands: u16,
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
            SkinError::Shape {
                bands,
                bins,
                values,
            } => write!(
                f,
                "skin model is {bands} band(s) of {}x{} bins with {values} values, this build \
                 needs 1, 2 or 4 bands of {BINS}x{BINS} ({BAND_BINS} values each)",
                bins.0, bins.1,
            ),
            SkinError::Malformed => write!(f, "skin model truncated or malformed"),
            SkinError::BufferTooSmall => write!(f, "buffer too small for the skin model"),
            SkinError::BadParameter(p) => write!(f, "skin parameter {p} is out of range"),
            SkinError::SizeMismatch(e) => write!(f, "skin: {e}"),
        }
    }
}

impl core::error::Error for SkinError {}

/// The whole of `bytes` as one postcard value (trailing bytes are an error).
fn exact<'de, T: Deserialize<'de>>(bytes: &'de [u8]) -> Result<T, SkinError> {
    match postcard::take_from_bytes(bytes) {
        Ok((v, [])) => Ok(v),
        _ => Err(SkinError::Malformed),
    }
}

/// A trained P(skin | Y band, U, V) table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkinModel {
    bands: u8,
    prob_q16: [u16; MAX_BANDS * BAND_BINS],
}

#[derive(Serialize, Deserialize)]
struct SkinBlob {
    magic: [u8; 4],
    version: u16,
    bands_y: u16,
    bins_u: u16,
    bins_v: u16,
    prob_q16: heapless::Vec<u16, { MAX_BANDS * BAND_BINS }>,
}

#[derive(Deserialize)]
struct SkinBlobV1 {
    _magic: [u8; 4],
    _version: u16,
    _bins_u: u16,
    _bins_v: u16,
    prob_q16: heapless::Vec<u16, BAND_BINS>,
}

impl SkinModel {
    /// A one-band model, P(skin | U, V), from `P · 65535` per chroma bin in [`bin`] order.
    pub fn uv(prob_q16: &[u16; BAND_BINS]) -> Self {
        let mut p = [0u16; MAX_BANDS * BAND_BINS];
        p[..BAND_BINS].copy_from_slice(prob_q16);
        SkinModel {
            bands: 1,
            prob_q16: p,
        }
    }

    /// A model of `bands` bands from `P · 65535` per bin, band-major (`bands · 1024` values).
    pub fn from_q16(bands: u8, prob_q16: &[u16]) -> Result<Self, SkinError> {
        let n = bands as usize * BAND_BINS;
        if band_shift(bands).is_none() || prob_q16.len() != n {
            return Err(SkinError::Shape {
                bands: bands as u16,
                bins: (BINS as u16, BINS as u16),
                values: prob_q16.len(),
            });
        }
        let mut p = [0u16; MAX_BANDS * BAND_BINS];
        p[..n].copy_from_slice(prob_q16);
        Ok(SkinModel { bands, prob_q16: p })
    }

    /// From per-bin counts of skin and of all training pixels, band-major (`bands · 1024` each;
    /// `P = skin / all`, 0 for empty bins).
    pub fn from_counts(bands: u8, skin: &[u32], all: &[u32]) -> Result<Self, SkinError> {
        let n = bands as usize * BAND_BINS;
        if band_shift(bands).is_none() || skin.len() != n || all.len() != n {
            return Err(SkinError::Shape {
                bands: bands as u16,
                bins: (BINS as u16, BINS as u16),
                values: skin.len().min(all.len()),
            });
        }
        let mut prob_q16 = [0u16; MAX_BANDS * BAND_BINS];
        for ((p, &s), &a) in prob_q16.iter_mut().zip(skin).zip(all) {
            if a > 0 {
                *p = ((s.min(a) as u64 * 65535 + a as u64 / 2) / a as u64) as u16;
            }
        }
        Ok(SkinModel { bands, prob_q16 })
    }

    /// Luminance bands (1, 2 or 4).
    pub fn bands(&self) -> u8 {
        self.bands
    }

    /// `P · 65535` per bin, band-major (`bands · 1024` values).
    pub fn prob_q16(&self) -> &[u16] {
        self.prob_q16
            .get(..self.bands as usize * BAND_BINS)
            .unwrap_or(&[])
    }

    /// P(s | Y, U, V) in [0, 1].
    pub fn probability(&self, y: u8, u: u8, v: u8) -> f32 {
        let shift = band_shift(self.bands).unwrap_or(8);
        self.prob_q16
            .get(index(y, u, v, shift))
            .copied()
            .unwrap_or(0) as f32
            / 65535.0
    }

    /// Writes the versioned postcard blob into `buf`; returns its length.
    pub fn to_postcard(&self, buf: &mut [u8]) -> Result<usize, SkinError> {
        let mut v = heapless::Vec::new();
        v.extend_from_slice(self.prob_q16())
            .map_err(|_| SkinError::BufferTooSmall)?;
        let blob = SkinBlob {
            magic: SKIN_MAGIC,
            version: SKIN_FORMAT_VERSION,
            bands_y: self.bands as u16,
            bins_u: BINS as u16,
            bins_v: BINS as u16,
            prob_q16: v,
        };
        Ok(postcard::to_slice(&blob, buf)
            .map_err(|_| SkinError::BufferTooSmall)?
            .len())
    }

    /// Reads a blob (version 2, or version 1 as one band), checking magic, version and shape;
    /// trailing bytes are an error.
    pub fn from_postcard(bytes: &[u8]) -> Result<Self, SkinError> {
        if bytes.get(..4) != Some(&SKIN_MAGIC[..]) {
            return Err(SkinError::BadMagic);
        }
        #[derive(Deserialize)]
        struct Version {
            _magic: [u8; 4],
            version: u16,
        }
        let (h, _): (Version, _) =
            postcard::take_from_bytes(bytes).map_err(|_| SkinError::Malformed)?;
        let shape = |bands: u16, bins: (u16, u16), values: usize| {
            if bands > MAX_BANDS as u16
                || band_shift(bands as u8).is_none()
                || bins != (BINS as u16, BINS as u16)
                || values != bands as usize * BAND_BINS
            {
                Err(SkinError::Shape {
                    bands,
                    bins,
                    values,
                })
            } else {
                Ok(())
            }
        };
        match h.version {
            1 => {
                #[derive(Deserialize)]
                struct Head {
                    _magic: [u8; 4],
                    _version: u16,
                    bins_u: u16,
                    bins_v: u16,
                    values: usize,
                }
                let (h, _): (Head, _) =
                    postcard::take_from_bytes(bytes).map_err(|_| SkinError::Malformed)?;
                shape(1, (h.bins_u, h.bins_v), h.values)?;
                let blob: SkinBlobV1 = exact(bytes)?;
                SkinModel::from_q16(1, &blob.prob_q16)
            }
            SKIN_FORMAT_VERSION => {
                #[derive(Deserialize)]
                struct Head {
                    _magic: [u8; 4],
                    _version: u16,
                    bands_y: u16,
                    bins_u: u16,
                    bins_v: u16,
                    values: usize,
                }
                let (h, _): (Head, _) =
                    postcard::take_from_bytes(bytes).map_err(|_| SkinError::Malformed)?;
                shape(h.bands_y, (h.bins_u, h.bins_v), h.values)?;
                let blob: SkinBlob = exact(bytes)?;
                SkinModel::from_q16(blob.bands_y as u8, &blob.prob_q16)
            }
            found => Err(SkinError::Version {
                found,
                expected: SKIN_FORMAT_VERSION,
            }),
        }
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
    band_shift: u32,
    blended_q8: [u8; MAX_BANDS * BAND_BINS],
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
        let band_shift = band_shift(trained.bands).ok_or(SkinError::Shape {
            bands: trained.bands as u16,
            bins: (BINS as u16, BINS as u16),
            values: trained.prob_q16().len(),
        })?;
        let mut d = SkinDetector {
            trained,
            ring_skin: [[0; BINS * BINS]; W],
            ring_all: [[0; BINS * BINS]; W],
            head: 0,
            frames: 0,
            gamma_q8: (params.gamma * 256.0 + 0.5) as u32,
            min_frames: params.min_frames,
            band_shift,
            blended_q8: [0; MAX_BANDS * BAND_BINS],
        };
        d.reblend();
        Ok(d)
    }

    /// The probability table in use, P · 255 per bin, band-major (`bands · 1024` values).
    pub fn table_q8(&self) -> &[u8] {
        self.blended_q8
            .get(..self.trained.bands as usize * BAND_BINS)
            .unwrap_or(&[])
    }

    fn reblend(&mut self) {
        let use_recent = self.frames >= self.min_frames.max(1);
        let bands = self.trained.bands as usize;
        // the recent ratio is per chroma bin: summed over the ring once, used by every band
        for i in 0..BAND_BINS {
            let (mut s, mut a) = (0u32, 0u32);
            for (rs, ra) in self.ring_skin.iter().zip(&self.ring_all) {
                s += rs.get(i).copied().unwrap_or(0) as u32;
                a += ra.get(i).copied().unwrap_or(0) as u32;
            }
            let recent_q8 = (use_recent && a > 0).then(|| (s.min(a) * 255 + a / 2) / a);
            for k in (0..bands).map(|b| b * BAND_BINS + i) {
                let t = self.trained.prob_q16.get(k).copied().unwrap_or(0) as u32;
                let t_q8 = (t * 255 + 32767) / 65535;
                let v = match recent_q8 {
                    Some(r_q8) => (self.gamma_q8 * t_q8 + (256 - self.gamma_q8) * r_q8 + 128) >> 8,
                    None => t_q8,
                };
                if let Some(out) = self.blended_q8.get_mut(k) {
                    *out = v.min(255) as u8;
                }
            }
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
                // the pair shares its chroma bin; each pixel looks it up in its own Y's band
                let (c, sh) = (bin(s4[1], s4[3]), self.band_shift);
                let at = |y: u8| ((y as usize) >> sh) * BAND_BINS + c;
                let p0 = self.blended_q8.get(at(s4[0])).copied();
                let p1 = self.blended_q8.get(at(s4[2])).copied();
                d2[0] = if f2[0] == 255 { p0.unwrap_or(0) } else { 0 };
                d2[1] = if f2[1] == 255 { p1.unwrap_or(0) } else { 0 };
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
        SkinModel::from_counts(1, &skin, &all).unwrap()
    }

    #[test]
    fn bayes_ratio_and_blob_round_trip() {
        let m = model();
        assert!((m.probability(0, 110, 160) - 0.9).abs() < 1e-4);
        assert!((m.probability(255, 110, 160) - 0.9).abs() < 1e-4);
        assert_eq!(m.probability(90, 128, 128), 0.0);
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
                expected: 2
            })
        );
        let mut b = buf;
        b[6] = 16; // bins_u = 16
        assert!(matches!(
            SkinModel::from_postcard(&b[..n]),
            Err(SkinError::Shape { bins: (16, 32), .. })
        ));
        let mut b = buf;
        b[5] = 3; // 3 bands
        assert!(matches!(
            SkinModel::from_postcard(&b[..n]),
            Err(SkinError::Shape { bands: 3, .. })
        ));
        assert_eq!(SkinModel::from_postcard(b"XXXX"), Err(SkinError::BadMagic));
    }

    #[test]
    fn version_1_blobs_read_as_one_band_and_bad_shapes_are_refused() {
        // A version-1 blob: magic, version 1, bins 32 x 32, 1024 values.
        let m = model();
        #[derive(Serialize)]
        struct V1<'a> {
            magic: [u8; 4],
            version: u16,
            bins_u: u16,
            bins_v: u16,
            prob_q16: &'a [u16],
        }
        let mut buf = [0u8; SKIN_BLOB_MAX_BYTES];
        let n = postcard::to_slice(
            &V1 {
                magic: SKIN_MAGIC,
                version: 1,
                bins_u: 32,
                bins_v: 32,
                prob_q16: m.prob_q16(),
            },
            &mut buf,
        )
        .unwrap()
        .len();
        let back = SkinModel::from_postcard(&buf[..n]).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.bands(), 1);
        assert!(matches!(
            SkinModel::from_q16(3, &[0; 3 * BAND_BINS]),
            Err(SkinError::Shape { bands: 3, .. })
        ));
        assert!(SkinModel::from_counts(2, &[0; BAND_BINS], &[0; 2 * BAND_BINS]).is_err());
    }

    #[test]
    fn each_pixel_is_classified_in_its_own_luminance_band() {
        // Two bands: dark pixels (Y < 128) see 0.2, bright ones 0.9, for the same chroma.
        let mut p = [0u16; 2 * BAND_BINS];
        p[bin(110, 160)] = 13107;
        p[BAND_BINS + bin(110, 160)] = 58982;
        let m = SkinModel::from_q16(2, &p).unwrap();
        assert!((m.probability(127, 110, 160) - 0.2).abs() < 1e-4);
        assert!((m.probability(128, 110, 160) - 0.9).abs() < 1e-4);
        let mut buf = [0u8; SKIN_BLOB_MAX_BYTES];
        let n = m.to_postcard(&mut buf).unwrap();
        assert_eq!(SkinModel::from_postcard(&buf[..n]).unwrap(), m);
        let d = SkinDetector::<1>::new(m, &SkinParams::default()).unwrap();
        // pixel 0: Y 40 (dark), pixel 1: Y 200 (bright), shared U 110, V 160
        let frame = [40u8, 110, 200, 160];
        let f = YuyvFrame::packed(&frame, 2, 1).unwrap();
        let fgb = [255u8, 255];
        let mut out = [0u8; 2];
        d.classify(
            &f,
            &Mask::new(&fgb, 2, 1, 2).unwrap(),
            &mut MaskMut::new(&mut out, 2, 1, 2).unwrap(),
        )
        .unwrap();
        assert_eq!(out, [51, 230]);
        assert_eq!(d.table_q8().len(), 2 * BAND_BINS);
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
