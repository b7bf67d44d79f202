//! Connected components of a probability image with hysteresis, and their ellipses.
//!
//! Two-pass 8-connected labelling with a union-find over provisional labels, scanning with the
//! SAUF decision tree (Wu, Otoo, Suzuki): of the neighbours `a b c / d ·`, `b` alone decides
//! when set; otherwise `c` (merged with `a` or `d`), then `a`, then `d`. Pixels with value
//! `≥ t_low` form components; a component is kept only if one of its pixels is `≥ t_high` (the
//! skin stage's hysteresis T_min / T_max) and it has at least `min_area` pixels. The kept
//! components are the `N` largest; the rest are counted in [`Blobs::dropped`]. The second pass
//! writes the final label (1..=blobs, 0 = none) and accumulates area, bounding box, centroid and
//! second moments, from which each blob's ellipse follows (thesis eq. 13): centre, axes `√λ1 ≥
//! √λ2` of the covariance, orientation of the major axis.
//!
//! Memory: the label map (`u16` per pixel) and the scratch ([`scratch_len`] `u16` + `u32`
//! values, 6 bytes per provisional label; 160x120: 29 KB) are lent by the caller.
//!
//! Guarantees: provisional labels never exceed the scratch (8-connected components of a
//! `w x h` image number at most `⌈w/2⌉·⌈h/2⌉`, checked at entry), sums are wide enough
//! (`u64` second moments), and no division by zero (every kept blob has area ≥ 1).

use crate::image::{ImageError, LabelMap, LabelMapMut, Mask, YuyvFrame};
use core::fmt;
use serde::{Deserialize, Serialize};

const SEED_BIT: u32 = 1 << 31;

/// Hysteresis and size parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlobParams {
    /// T_min · 255: pixels at or above join a component. Default 64 (P = 0.25).
    pub t_low: u8,
    /// T_max · 255: a component needs one pixel at or above. Default 128 (P = 0.5).
    pub t_high: u8,
    /// Smallest kept component, pixels. Default 8.
    pub min_area: u32,
}

impl Default for BlobParams {
    fn default() -> Self {
        BlobParams {
            t_low: 64,
            t_high: 128,
            min_area: 8,
        }
    }
}

/// Why labelling failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum BlobError {
    /// The input and the label map differ in size.
    SizeMismatch(ImageError),
    /// The scratch is smaller than [`scratch_len`].
    ScratchTooSmall {
        /// Values given (the smaller of the two slices).
        len: usize,
        /// Values needed.
        needed: usize,
    },
    /// The image is too large for 16-bit provisional labels.
    TooLarge,
    /// `t_low > t_high` or `t_low == 0`.
    BadThresholds,
}

impl fmt::Display for BlobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BlobError::SizeMismatch(e) => write!(f, "blobs: {e}"),
            BlobError::ScratchTooSmall { len, needed } => {
                write!(f, "blob scratch holds {len} labels, needs {needed}")
            }
            BlobError::TooLarge => write!(f, "image too large for 16-bit labels"),
            BlobError::BadThresholds => write!(f, "blob thresholds need 0 < t_low ≤ t_high"),
        }
    }
}

impl core::error::Error for BlobError {}

/// Provisional labels a `width`x`height` image may need (including label 0).
pub const fn scratch_len(width: u16, height: u16) -> usize {
    (width as usize).div_ceil(2) * (height as usize).div_ceil(2) + 1
}

/// An ellipse in pixel coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Ellipse {
    /// Centre x, pixels.
    pub cx: f32,
    /// Centre y, pixels.
    pub cy: f32,
    /// Covariance xx, px².
    pub cxx: f32,
    /// Covariance xy, px².
    pub cxy: f32,
    /// Covariance yy, px².
    pub cyy: f32,
}

impl Ellipse {
    /// From area and raw sums Σx, Σy, Σx², Σy², Σxy (`n ≥ 1`).
    pub fn from_sums(n: u32, sx: u64, sy: u64, sxx: u64, syy: u64, sxy: u64) -> Ellipse {
        let nf = n.max(1) as f32;
        let (mx, my) = (sx as f32 / nf, sy as f32 / nf);
        // central moments in f64-free form: E[x²] − mx², clamped at 0 against rounding
        let cxx = (sxx as f32 / nf - mx * mx).max(0.0);
        let cyy = (syy as f32 / nf - my * my).max(0.0);
        let cxy = sxy as f32 / nf - mx * my;
        Ellipse {
            cx: mx,
            cy: my,
            cxx,
            cxy,
            cyy,
        }
    }
    /// The axes `(√λ1, √λ2)`, λ1 ≥ λ2 the covariance eigenvalues.
    pub fn axes(&self) -> (f32, f32) {
        let h = 0.5 * (self.cxx + self.cyy);
        let d =
            libm::sqrtf(0.25 * (self.cxx - self.cyy) * (self.cxx - self.cyy) + self.cxy * self.cxy);
        (libm::sqrtf((h + d).max(0.0)), libm::sqrtf((h - d).max(0.0)))
    }
    /// Orientation of the major axis, radians in (−π/2, π/2].
    pub fn angle_rad(&self) -> f32 {
        0.5 * libm::atan2f(2.0 * self.cxy, self.cxx - self.cyy)
    }
}

/// Raw moments of a pixel set: count, Σx, Σy, Σx², Σy², Σxy (64-bit: no overflow for any
/// 16-bit image).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Moments {
    /// Pixels.
    pub n: u32,
    /// Σx.
    pub sx: u64,
    /// Σy.
    pub sy: u64,
    /// Σx².
    pub sxx: u64,
    /// Σy².
    pub syy: u64,
    /// Σxy.
    pub sxy: u64,
}

impl Moments {
    /// Adds pixel `(x, y)`.
    #[inline(always)]
    pub fn add(&mut self, x: u64, y: u64) {
        self.n += 1;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.syy += y * y;
        self.sxy += x * y;
    }
    /// The centroid and covariance (a set of no pixels gives the origin and zero covariance).
    pub fn ellipse(&self) -> Ellipse {
        Ellipse::from_sums(self.n, self.sx, self.sy, self.sxx, self.syy, self.sxy)
    }
}

/// One connected component.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Blob {
    /// Its value in the label map (1-based).
    pub label: u16,
    /// Pixels.
    pub area: u32,
    /// Bounding box `[x0, y0, x1, y1]`, inclusive.
    pub bbox: [u16; 4],
    /// Centroid and covariance.
    pub ellipse: Ellipse,
    /// Mean chroma `[U, V]` of its pixels in the frame ([`measure_chroma`]; `[0, 0]` until
    /// measured: labelling sees only the probability image).
    pub chroma: [u8; 2],
}

/// The blobs of a frame.
#[derive(Clone, Debug, Default)]
pub struct Blobs<const N: usize> {
    /// Kept components in label order: label `i + 1` is at index `i`.
    pub list: heapless::Vec<Blob, N>,
    /// Components that qualified but did not fit in `N` (the smallest were dropped).
    pub dropped: u32,
    /// Components rejected by hysteresis or size.
    pub rejected: u32,
}

/// Labels `input` into `labels` and measures the kept components into `out`.
pub fn label<const N: usize>(
    input: &Mask<'_>,
    params: &BlobParams,
    labels: &mut LabelMapMut<'_>,
    parent: &mut [u16],
    area: &mut [u32],
    out: &mut Blobs<N>,
) -> Result<(), BlobError> {
    let (w, h) = (input.width(), input.height());
    if (labels.width(), labels.height()) != (w, h) {
        return Err(BlobError::SizeMismatch(ImageError::SizeMismatch {
            expected: (w, h),
            found: (labels.width(), labels.height()),
        }));
    }
    if params.t_low == 0 || params.t_low > params.t_high {
        return Err(BlobError::BadThresholds);
    }
    let needed = scratch_len(w, h);
    if needed > u16::MAX as usize {
        return Err(BlobError::TooLarge);
    }
    let len = parent.len().min(area.len());
    if len < needed {
        return Err(BlobError::ScratchTooSmall { len, needed });
    }
    let (parent, area) = (&mut parent[..needed], &mut area[..needed]);
    out.list.clear();
    out.dropped = 0;
    out.rejected = 0;

    // pass 1: provisional labels, areas and seed flags
    let mut next: usize = 1;
    let (t_low, t_high) = (params.t_low, params.t_high);
    for y in 0..h {
        let (Some(src), Some((prev, cur))) = (input.row(y), labels.rows_prev_and_mut(y)) else {
            break;
        };
        let mut left: u16 = 0;
        for x in 0..w as usize {
            let v = src.get(x).copied().unwrap_or(0);
            if v < t_low {
                left = 0;
                if let Some(c) = cur.get_mut(x) {
                    *c = 0;
                }
                continue;
            }
            let (a, b, c) = match prev {
                Some(p) => (
                    if x > 0 {
                        p.get(x - 1).copied().unwrap_or(0)
                    } else {
                        0
                    },
                    p.get(x).copied().unwrap_or(0),
                    p.get(x + 1).copied().unwrap_or(0),
                ),
                None => (0, 0, 0),
            };
            let d = left;
            let l = if b != 0 {
                b
            } else if c != 0 {
                if a != 0 {
                    union(parent, c, a)
                } else if d != 0 {
                    union(parent, c, d)
                } else {
                    c
                }
            } else if a != 0 {
                a
            } else if d != 0 {
                d
            } else {
                // a new provisional label; the bound `scratch_len` cannot be passed
                let n = next.min(needed - 1);
                if let Some(p) = parent.get_mut(n) {
                    *p = n as u16;
                }
                if let Some(ar) = area.get_mut(n) {
                    *ar = 0;
                }
                next = (next + 1).min(needed);
                n as u16
            };
            if let Some(ar) = area.get_mut(l as usize) {
                *ar += 1;
                if v >= t_high {
                    *ar |= SEED_BIT;
                }
            }
            if let Some(cc) = cur.get_mut(x) {
                *cc = l;
            }
            left = l;
        }
    }

    // resolve: parent[l] ≤ l, so one increasing sweep flattens every chain to its root
    for l in 1..next {
        let p = parent.get(l).copied().unwrap_or(0) as usize;
        if p != l {
            let root = parent.get(p).copied().unwrap_or(0);
            if let Some(x) = parent.get_mut(l) {
                *x = root;
            }
            let al = area.get(l).copied().unwrap_or(0);
            if let Some(ar) = area.get_mut(root as usize) {
                *ar = ((*ar & !SEED_BIT) + (al & !SEED_BIT)) | ((*ar | al) & SEED_BIT);
            }
        }
    }
    // choose the N largest qualifying roots
    let mut chosen: heapless::Vec<(u32, u16), N> = heapless::Vec::new();
    for l in 1..next {
        if parent.get(l).copied() != Some(l as u16) {
            continue;
        }
        let a = area.get(l).copied().unwrap_or(0);
        let (size, seeded) = (a & !SEED_BIT, a & SEED_BIT != 0);
        if !seeded || size < params.min_area {
            out.rejected += 1;
            continue;
        }
        if let Err(item) = chosen.push((size, l as u16)) {
            out.dropped += 1;
            if let Some((i, _)) = chosen.iter().enumerate().min_by_key(|(_, c)| c.0)
                && chosen.get(i).is_some_and(|c| c.0 < item.0)
                && let Some(slot) = chosen.get_mut(i)
            {
                *slot = item;
            }
        }
    }
    // final ids in root order (deterministic); reuse `area` as root → final id
    chosen.sort_unstable_by_key(|c| c.1);
    for l in 1..next {
        if parent.get(l).copied() == Some(l as u16)
            && let Some(ar) = area.get_mut(l)
        {
            *ar = 0;
        }
    }
    for (i, &(_, root)) in chosen.iter().enumerate() {
        if let Some(ar) = area.get_mut(root as usize) {
            *ar = i as u32 + 1;
        }
    }
    if let Some(a0) = area.get_mut(0) {
        *a0 = 0;
    }
    if let Some(p0) = parent.get_mut(0) {
        *p0 = 0;
    }

    // pass 2: final labels and moments
    let mut acc = [Moments::default(); N];
    let mut bbox = [[u16::MAX, u16::MAX, 0u16, 0u16]; N];
    for y in 0..h {
        let Some(row) = labels.row_mut(y) else { break };
        for (x, l) in row.iter_mut().enumerate() {
            if *l == 0 {
                continue;
            }
            let root = parent.get(*l as usize).copied().unwrap_or(0);
            let fid = area.get(root as usize).copied().unwrap_or(0);
            *l = fid as u16;
            if fid == 0 {
                continue;
            }
            if let (Some(a), Some(b)) = (
                acc.get_mut(fid as usize - 1),
                bbox.get_mut(fid as usize - 1),
            ) {
                a.add(x as u64, y as u64);
                *b = [
                    b[0].min(x as u16),
                    b[1].min(y),
                    b[2].max(x as u16),
                    b[3].max(y),
                ];
            }
        }
    }
    for (i, (a, b)) in acc.iter().zip(bbox).enumerate().take(chosen.len()) {
        let blob = Blob {
            label: i as u16 + 1,
            area: a.n,
            bbox: b,
            ellipse: a.ellipse(),
            chroma: [0, 0],
        };
        let _ = out.list.push(blob);
    }
    Ok(())
}

/// Measures each blob's mean chroma ([`Blob::chroma`]) in `frame` over its pixels of `labels`
/// (the map [`label`] wrote), within its bounding box. A person's hands have the colour of
/// their face far more closely than skin-coloured clothes or furniture do, which the skin model
/// (trained on every skin) cannot tell apart.
pub fn measure_chroma<const N: usize>(
    frame: &YuyvFrame<'_>,
    labels: &LabelMap<'_>,
    blobs: &mut Blobs<N>,
) -> Result<(), ImageError> {
    let (w, h) = (labels.width(), labels.height());
    if (frame.width(), frame.height()) != (w, h) {
        return Err(ImageError::SizeMismatch {
            expected: (w, h),
            found: (frame.width(), frame.height()),
        });
    }
    for b in blobs.list.iter_mut() {
        let [x0, y0, x1, y1] = b.bbox;
        let (mut su, mut sv, mut n) = (0u64, 0u64, 0u64);
        for y in y0..=y1.min(h.saturating_sub(1)) {
            let (Some(lr), Some(fr)) = (labels.row(y), frame.row(y)) else {
                break;
            };
            for x in x0 as usize..=(x1 as usize).min(w as usize - 1) {
                if lr.get(x).copied() != Some(b.label) {
                    continue;
                }
                let pair = (x / 2) * 4;
                if let (Some(&u), Some(&v)) = (fr.get(pair + 1), fr.get(pair + 3)) {
                    su += u64::from(u);
                    sv += u64::from(v);
                    n += 1;
                }
            }
        }
        // rounded means (each at most 255); no pixel: [0, 0]
        let mean = |sum: u64| (sum + n / 2).checked_div(n).map_or(0, |m| m.min(255) as u8);
        b.chroma = [mean(su), mean(sv)];
    }
    Ok(())
}

fn find(parent: &[u16], mut x: u16) -> u16 {
    loop {
        let p = parent.get(x as usize).copied().unwrap_or(x);
        if p == x {
            return x;
        }
        x = p;
    }
}

/// Joins the trees of `i` and `j`; the smaller root becomes the parent, so `parent[l] ≤ l`.
fn union(parent: &mut [u16], i: u16, j: u16) -> u16 {
    let (ri, rj) = (find(parent, i), find(parent, j));
    let (lo, hi) = if ri < rj { (ri, rj) } else { (rj, ri) };
    if let Some(p) = parent.get_mut(hi as usize) {
        *p = lo;
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::{LabelMapMut, Mask};
    use std::vec;

    fn run(img: &[u8], w: u16, h: u16, p: &BlobParams) -> (Blobs<8>, std::vec::Vec<u16>) {
        let mut labels = vec![0u16; img.len()];
        let mut parent = vec![0u16; scratch_len(w, h)];
        let mut area = vec![0u32; scratch_len(w, h)];
        let mut out = Blobs::<8>::default();
        let m = Mask::new(img, w, h, w as usize).unwrap();
        let mut l = LabelMapMut::new(&mut labels, w, h, w as usize).unwrap();
        label(&m, p, &mut l, &mut parent, &mut area, &mut out).unwrap();
        (out, labels)
    }

    #[test]
    fn chroma_is_the_mean_of_each_blobs_own_pixels() {
        // two blobs on a 4x2 frame: the left column pair and the right column pair
        #[rustfmt::skip]
        let img: [u8; 8] = [
            200, 0, 0, 200,
            200, 0, 0, 200,
        ];
        let p = BlobParams {
            min_area: 1,
            ..Default::default()
        };
        let (mut b, labels) = run(&img, 4, 2, &p);
        assert_eq!(b.list.len(), 2);
        assert!(
            b.list.iter().all(|x| x.chroma == [0, 0]),
            "not measured yet"
        );
        // YUYV: pixels 0-1 share (U, V) = (100, 150) on row 0, (102, 151) on row 1; pixels 2-3
        // (60, 200) on both rows
        #[rustfmt::skip]
        let yuyv: [u8; 16] = [
            50, 100, 50, 150, 50, 60, 50, 200,
            50, 102, 50, 151, 50, 60, 50, 200,
        ];
        let frame = YuyvFrame::packed(&yuyv, 4, 2).unwrap();
        let lm = LabelMap::new(&labels, 4, 2, 4).unwrap();
        measure_chroma(&frame, &lm, &mut b).unwrap();
        let of = |x: usize| b.list[usize::from(labels[x]) - 1].chroma;
        assert_eq!(
            of(0),
            [101, 151],
            "rounded mean of (100, 150) and (102, 151)"
        );
        assert_eq!(of(3), [60, 200]);
        // a frame of another size is refused
        let small = YuyvFrame::packed(&yuyv[..8], 4, 1).unwrap();
        assert!(measure_chroma(&small, &lm, &mut b).is_err());
    }

    #[test]
    fn u_shape_merges_and_diagonals_connect() {
        // a U whose arms meet only at the bottom, plus a diagonal line
        #[rustfmt::skip]
        let img: [u8; 36] = [
            200, 0, 200, 0, 0, 200,
            200, 0, 200, 0, 200, 0,
            200, 200, 200, 0, 0, 0,
            0, 0, 0, 0, 0, 0,
            0, 0, 0, 0, 0, 0,
            0, 0, 0, 0, 0, 0,
        ];
        let p = BlobParams {
            min_area: 1,
            ..Default::default()
        };
        let (b, labels) = run(&img, 6, 6, &p);
        assert_eq!(b.list.len(), 2);
        assert_eq!(b.list[0].area, 7);
        assert_eq!(b.list[1].area, 2);
        assert_eq!(labels[0], labels[2]);
        assert_eq!(labels[5], labels[10]);
    }

    #[test]
    fn hysteresis_size_and_capacity() {
        let mut img = [0u8; 10 * 3];
        img[0] = 100; // weak only: rejected
        img[3] = 100;
        img[4] = 130; // weak + strong: kept
        let p = BlobParams::default();
        let (b, _) = run(&img, 10, 3, &BlobParams { min_area: 1, ..p });
        assert_eq!(b.list.len(), 1);
        assert_eq!(b.rejected, 1);
        let (b, _) = run(&img, 10, 3, &BlobParams { min_area: 3, ..p });
        assert_eq!((b.list.len(), b.rejected), (0, 2));
        // 10 separate seeds in a capacity of 8: the 2 smallest are dropped
        let mut many = [0u8; 40 * 2];
        for i in 0..10 {
            many[4 * i] = 255;
            if i >= 2 {
                many[4 * i + 1] = 255;
            }
        }
        let (b, labels) = run(&many, 40, 2, &BlobParams { min_area: 1, ..p });
        assert_eq!((b.list.len(), b.dropped), (8, 2));
        assert!(b.list.iter().all(|bl| bl.area == 2));
        assert_eq!(labels[0], 0, "dropped blobs are unlabelled");
    }

    #[test]
    fn ellipse_of_a_tilted_bar() {
        let (w, h) = (40u16, 40u16);
        let mut img = vec![0u8; 1600];
        for t in 0..30 {
            for o in 0..3 {
                let (x, y) = (5 + t, 5 + t + o);
                img[y * 40 + x] = 255;
            }
        }
        let (b, _) = run(&img, w, h, &BlobParams::default());
        let e = b.list[0].ellipse;
        assert!(
            (e.angle_rad() - core::f32::consts::FRAC_PI_4).abs() < 0.05,
            "{}",
            e.angle_rad()
        );
        let (a1, a2) = e.axes();
        assert!(a1 > 10.0 && a2 < 1.5, "{a1} {a2}");
        assert_eq!(b.list[0].bbox, [5, 5, 34, 36]);
    }

    #[test]
    fn empty_full_and_bad_inputs() {
        let (b, labels) = run(&[0u8; 64], 8, 8, &BlobParams::default());
        assert!(b.list.is_empty() && labels.iter().all(|&l| l == 0));
        let (b, _) = run(&[255u8; 64], 8, 8, &BlobParams::default());
        assert_eq!(b.list[0].area, 64);
        let img = [0u8; 16];
        let m = Mask::new(&img, 4, 4, 4).unwrap();
        let mut lb = [0u16; 16];
        let mut out = Blobs::<2>::default();
        let mut parent = [0u16; 2];
        let mut area = [0u32; 2];
        let mut l = LabelMapMut::new(&mut lb, 4, 4, 4).unwrap();
        assert!(matches!(
            label(
                &m,
                &BlobParams::default(),
                &mut l,
                &mut parent,
                &mut area,
                &mut out
            ),
            Err(BlobError::ScratchTooSmall { needed: 5, .. })
        ));
        let mut parent = [0u16; 5];
        let mut area = [0u32; 5];
        let bad = BlobParams {
            t_low: 200,
            t_high: 100,
            min_area: 1,
        };
        assert_eq!(
            label(&m, &bad, &mut l, &mut parent, &mut area, &mut out),
            Err(BlobError::BadThresholds)
        );
    }
}
