//! Skin-object hypotheses tracked across frames (Argyros & Lourakis 2004; thesis fig. 11).
//!
//! Each hypothesis is an ellipse (centre, covariance) with a velocity. Per frame:
//! 1. **prediction** — every centre moves by its last displacement, `C(t) = C(t−1) + ΔC`;
//! 2. **support** — a pixel `p` of a blob lies inside hypothesis `h` when
//!    `D(p, h)² = (p − c)ᵀ (s²Σ)⁻¹ (p − c) ≤ 1` (eq. 11–12; `s` = [`TrackParams::ellipse_scale`]
//!    scales the 1-σ ellipse to the blob's extent, 2 for a uniform ellipse); with
//!    [`TrackParams::support_at_rest`] (the default) also when it lies inside the same ellipse
//!    at the last centre;
//! 3. **creation** — a blob none of whose pixels lies inside any ellipse starts a new hypothesis;
//! 4. **association** — a hypothesis supported by several blobs keeps the blob under its
//!    predicted centre, else the one it shares most pixels with; one supported by none is lost;
//! 5. **pixel assignment** — a pixel of a blob goes to every hypothesis of that blob whose ellipse
//!    contains it, else to the closest (smallest D) of them; each hypothesis is re-estimated from
//!    its pixels, and its displacement becomes the new velocity;
//! 6. **removal** — a hypothesis lost for more than [`TrackParams::grace_frames`] frames ends;
//!    so does one whose centre has lain inside an older hypothesis's ellipse on the same blob
//!    for [`TrackParams::merge_after_frames`] frames in a row (the default; 0: never).
//!
//! Ids are stable: a hypothesis keeps its id for its whole life; new ids count up from 1.
//!
//! Guarantees: the tracker holds at most `H` hypotheses (a creation beyond is counted in
//! [`TrackStats::not_created`]); every covariance is regularised by [`COV_FLOOR`] before inversion,
//! so no division by zero; a label map whose labels exceed the blob list is rejected.

use crate::blobs::{Blobs, Ellipse, Moments};
use crate::image::LabelMap;
use core::fmt;
use serde::{Deserialize, Serialize};

/// Added to the covariance diagonal before inversion, px² (a line of pixels still has width).
pub const COV_FLOOR: f32 = 0.25;

/// Tracker parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackParams {
    /// Frames a hypothesis may go without support before it is removed. Default 5.
    pub grace_frames: u16,
    /// Semi-axes of the support ellipse in standard deviations. Default 2.
    pub ellipse_scale: f32,
    /// A hypothesis is also supported by the pixels inside its ellipse where it was, not only
    /// where it is predicted (default true; false: the thesis, the prediction alone). A hand
    /// that stops after a fast move then keeps its hypothesis, instead of being found by a new,
    /// young one while the old one coasts on its last velocity.
    pub support_at_rest: bool,
    /// A hypothesis whose centre has lain inside an older one's ellipse, both on the same
    /// blob, for this many frames in a row is merged into the older one (default 10; 0: never,
    /// the thesis, which keeps both). Without it several hypotheses gather on one face and fill
    /// the tracker, leaving no room for the hands; two hands crossing share a blob for a few
    /// frames only, and keep their hypotheses.
    pub merge_after_frames: u16,
    /// The support ellipse's semi-axes are at least this, pixels (default 0: the ellipse of
    /// the hypothesis's own pixels, the thesis). A small or fast skin object whose 2-σ ellipse
    /// misses the next frame's blob is otherwise found again by a new, young hypothesis each
    /// frame while the old one coasts unsupported; pixels are still assigned by the
    /// hypotheses' own ellipses.
    pub min_support_px: f32,
    /// Recapture (default 0: off, the thesis): a blob that no ellipse covers is first given to
    /// the nearest hypothesis left without support this frame whose predicted centre lies
    /// within `recapture · (s·σ_major + |velocity|)` pixels of the blob's centroid, one blob per
    /// hypothesis; only blobs left over start new hypotheses. A fast hand whose ellipse misses
    /// its next blob then keeps its hypothesis, and its age, instead of being taken over by a
    /// new one; unlike [`TrackParams::min_support_px`] no ellipse grows, so nothing else is
    /// supported more widely.
    pub recapture: f32,
}

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams {
            grace_frames: 5,
            ellipse_scale: 2.0,
            support_at_rest: true,
            merge_after_frames: 10,
            min_support_px: 0.0,
            recapture: 0.0,
        }
    }
}

/// One tracked skin object.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Hypothesis {
    /// Stable id (from 1).
    pub id: u32,
    /// Current ellipse (after this frame's update).
    pub ellipse: Ellipse,
    /// Last displacement of the centre, px/frame.
    pub velocity: [f32; 2],
    /// Frames in a row without support.
    pub unsupported: u16,
    /// Frames since creation.
    pub age: u32,
    /// Label of the blob it was associated with this frame (0: none).
    pub blob: u16,
    /// Mean chroma `[U, V]` of the blob it was last associated with ([`crate::blobs::Blob::chroma`]).
    pub chroma: [u8; 2],
    /// Frames in a row its centre has lain inside an older hypothesis's ellipse on the same
    /// blob ([`TrackParams::merge_after_frames`]).
    pub merging: u16,
}

/// Counts of one update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct TrackStats {
    /// Hypotheses created.
    pub created: u32,
    /// Hypotheses removed after their grace period.
    pub removed: u32,
    /// Creations refused because the tracker was full.
    pub not_created: u32,
}

/// Why an update was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum TrackError {
    /// A label in the map has no blob in the list.
    UnknownLabel(u16),
    /// A parameter is out of range.
    BadParameter(&'static str),
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            TrackError::UnknownLabel(l) => write!(f, "label {l} has no blob"),
            TrackError::BadParameter(p) => {
                let range = match p {
                    "ellipse_scale" => "finite and above 0",
                    "min_support_px" => "in [0, 100] px",
                    "recapture" => "in [0, 10]",
                    _ => "in its range",
                };
                write!(f, "tracker parameter {p} must be {range}")
            }
        }
    }
}

impl core::error::Error for TrackError {}

/// `(a, b, c)` with `D² = a·dx² + 2b·dx·dy + c·dy²`, the inverse of `s²(Σ + floor·I)`.
fn inverse_form(e: &Ellipse, scale: f32) -> (f32, f32, f32) {
    inverse_form_floored(e, scale, COV_FLOOR)
}

/// [`inverse_form`] with the covariance floor `floor` (px², at least [`COV_FLOOR`]).
fn inverse_form_floored(e: &Ellipse, scale: f32, floor: f32) -> (f32, f32, f32) {
    let s2 = scale * scale;
    let (xx, xy, yy) = ((e.cxx + floor) * s2, e.cxy * s2, (e.cyy + floor) * s2);
    let det = (xx * yy - xy * xy).max(1e-6);
    (yy / det, -xy / det, xx / det)
}

/// The tracker: up to `H` hypotheses.
#[derive(Clone, Debug)]
pub struct Tracker<const H: usize> {
    hyps: heapless::Vec<Hypothesis, H>,
    next_id: u32,
    params: TrackParams,
}

impl<const H: usize> Tracker<H> {
    /// An empty tracker.
    pub fn new(params: TrackParams) -> Result<Self, TrackError> {
        if !(params.ellipse_scale.is_finite() && params.ellipse_scale > 0.0) {
            return Err(TrackError::BadParameter("ellipse_scale"));
        }
        if !(params.min_support_px.is_finite() && (0.0..=100.0).contains(&params.min_support_px)) {
            return Err(TrackError::BadParameter("min_support_px"));
        }
        if !(params.recapture.is_finite() && (0.0..=10.0).contains(&params.recapture)) {
            return Err(TrackError::BadParameter("recapture"));
        }
        Ok(Tracker {
            hyps: heapless::Vec::new(),
            next_id: 1,
            params,
        })
    }

    /// The live hypotheses.
    pub fn hypotheses(&self) -> &[Hypothesis] {
        &self.hyps
    }

    /// One frame: `labels` and `blobs` from [`crate::blobs::label`] (label `i + 1` is blob `i`).
    pub fn update<const N: usize>(
        &mut self,
        labels: &LabelMap<'_>,
        blobs: &Blobs<N>,
    ) -> Result<TrackStats, TrackError> {
        let nb = blobs.list.len();
        let mut stats = TrackStats::default();
        // 1. prediction
        let mut pred = [(0.0f32, 0.0f32, (0.0f32, 0.0f32, 0.0f32)); H];
        let mut rest = [(0.0f32, 0.0f32); H];
        for ((p, r), h) in pred.iter_mut().zip(rest.iter_mut()).zip(self.hyps.iter()) {
            *p = (
                h.ellipse.cx + h.velocity[0],
                h.ellipse.cy + h.velocity[1],
                inverse_form(&h.ellipse, self.params.ellipse_scale),
            );
            // without support at rest, the rest ellipse is the predicted one
            *r = if self.params.support_at_rest {
                (h.ellipse.cx, h.ellipse.cy)
            } else {
                (p.0, p.1)
            };
        }
        let n_old = self.hyps.len();
        // the support ellipses: semi-axes of at least `min_support_px`
        let floor = {
            let r = self.params.min_support_px / self.params.ellipse_scale;
            COV_FLOOR.max(r * r)
        };
        let mut support_pred = pred;
        for (s, h) in support_pred.iter_mut().zip(self.hyps.iter()) {
            s.2 = inverse_form_floored(&h.ellipse, self.params.ellipse_scale, floor);
        }
        let form = |p: &(f32, f32, (f32, f32, f32)), cx: f32, cy: f32, x: f32, y: f32| {
            let (dx, dy) = (x - cx, y - cy);
            let (a, b, c) = p.2;
            a * dx * dx + 2.0 * b * dx * dy + c * dy * dy
        };
        // the smaller distance of the predicted and the rest ellipse
        let d2h = |hi: usize, p: &(f32, f32, (f32, f32, f32)), x: f32, y: f32| {
            let d = form(p, p.0, p.1, x, y);
            match rest.get(hi) {
                Some(&(rx, ry)) if hi < n_old && (rx, ry) != (p.0, p.1) => {
                    d.min(form(p, rx, ry, x, y))
                }
                _ => d,
            }
        };
        // 2. support counts: support[b][h] = pixels of blob b inside ellipse h; and which blob
        //    lies under each predicted centre
        let mut support = [[0u32; H]; N];
        let mut any_inside = [false; N];
        for y in 0..labels.height() {
            let Some(row) = labels.row(y) else { break };
            for (x, &l) in row.iter().enumerate() {
                if l == 0 {
                    continue;
                }
                let b = l as usize - 1;
                if b >= nb {
                    return Err(TrackError::UnknownLabel(l));
                }
                let (xf, yf) = (x as f32, y as f32);
                for (hi, p) in support_pred.iter().enumerate().take(n_old) {
                    if d2h(hi, p, xf, yf) <= 1.0 {
                        if let Some(s) = support.get_mut(b).and_then(|r| r.get_mut(hi)) {
                            *s += 1;
                        }
                        if let Some(a) = any_inside.get_mut(b) {
                            *a = true;
                        }
                    }
                }
            }
        }
        // 4. association of the existing hypotheses
        let mut chosen = [0u16; H]; // blob label per hypothesis (0: none)
        for (hi, c) in chosen.iter_mut().enumerate().take(n_old) {
            let (px, py) = (pred[hi].0, pred[hi].1);
            let under = if px >= 0.0 && py >= 0.0 {
                labels
                    .get((px + 0.5) as u16, (py + 0.5) as u16)
                    .unwrap_or(0)
            } else {
                0
            };
            let supported_under = under != 0
                && support
                    .get(under as usize - 1)
                    .and_then(|r| r.get(hi))
                    .is_some_and(|&s| s > 0);
            *c = if supported_under {
                under
            } else {
                let mut best = (0u32, 0u16);
                for (b, row) in support.iter().enumerate().take(nb) {
                    let s = row.get(hi).copied().unwrap_or(0);
                    if s > best.0 {
                        best = (s, b as u16 + 1);
                    }
                }
                best.1
            };
        }
        // 3a. recapture: uncovered blobs to unsupported hypotheses near them, nearest first
        let mut recaptured = [false; N];
        if self.params.recapture > 0.0 {
            // each hypothesis's gate, `recapture · (s·σ_major + |velocity|)`
            let mut gate = [0.0f32; H];
            for (g, h) in gate.iter_mut().zip(self.hyps.iter()) {
                let speed =
                    libm::sqrtf(h.velocity[0] * h.velocity[0] + h.velocity[1] * h.velocity[1]);
                *g = self.params.recapture
                    * (self.params.ellipse_scale * h.ellipse.axes().0 + speed);
            }
            loop {
                let mut best = (f32::INFINITY, usize::MAX, usize::MAX);
                for (b, blob) in blobs.list.iter().enumerate() {
                    if any_inside.get(b).copied().unwrap_or(true)
                        || recaptured.get(b).copied().unwrap_or(true)
                    {
                        continue;
                    }
                    for (hi, (p, &g)) in pred.iter().zip(&gate).enumerate().take(n_old) {
                        if chosen.get(hi).copied() != Some(0) {
                            continue;
                        }
                        let (dx, dy) = (blob.ellipse.cx - p.0, blob.ellipse.cy - p.1);
                        let d = libm::sqrtf(dx * dx + dy * dy);
                        if d <= g && d < best.0 {
                            best = (d, b, hi);
                        }
                    }
                }
                let (_, b, hi) = best;
                let (Some(blob), Some(c), Some(r)) =
                    (blobs.list.get(b), chosen.get_mut(hi), recaptured.get_mut(b))
                else {
                    break;
                };
                *c = blob.label;
                *r = true;
            }
        }
        // 3. creation from blobs neither covered nor recaptured
        let mut n_all = n_old;
        for (b, blob) in blobs.list.iter().enumerate() {
            if any_inside.get(b).copied().unwrap_or(true)
                || recaptured.get(b).copied().unwrap_or(true)
            {
                continue;
            }
            let h = Hypothesis {
                id: self.next_id,
                ellipse: blob.ellipse,
                velocity: [0.0, 0.0],
                unsupported: 0,
                age: 0,
                blob: blob.label,
                chroma: blob.chroma,
                merging: 0,
            };
            if self.hyps.push(h).is_err() {
                stats.not_created += 1;
                continue;
            }
            self.next_id = self.next_id.wrapping_add(1).max(1);
            if let Some(c) = chosen.get_mut(n_all) {
                *c = blob.label;
            }
            if let Some(p) = pred.get_mut(n_all) {
                *p = (
                    blob.ellipse.cx,
                    blob.ellipse.cy,
                    inverse_form(&blob.ellipse, self.params.ellipse_scale),
                );
            }
            n_all += 1;
            stats.created += 1;
        }
        // 5. pixel assignment and re-estimation
        let mut mom = [Moments::default(); H];
        for y in 0..labels.height() {
            let Some(row) = labels.row(y) else { break };
            for (x, &l) in row.iter().enumerate() {
                if l == 0 {
                    continue;
                }
                let (xf, yf) = (x as f32, y as f32);
                let mut inside_any = false;
                let mut closest = (f32::INFINITY, usize::MAX);
                for hi in 0..n_all {
                    if chosen.get(hi).copied() != Some(l) {
                        continue;
                    }
                    let Some(p) = pred.get(hi) else { continue };
                    let d = d2h(hi, p, xf, yf);
                    if d <= 1.0 {
                        inside_any = true;
                        if let Some(m) = mom.get_mut(hi) {
                            m.add(x as u64, y as u64);
                        }
                    } else if d < closest.0 {
                        closest = (d, hi);
                    }
                }
                if !inside_any && let Some(m) = mom.get_mut(closest.1) {
                    m.add(x as u64, y as u64);
                }
            }
        }
        for (hi, h) in self.hyps.iter_mut().enumerate() {
            let c = chosen.get(hi).copied().unwrap_or(0);
            let m = mom.get(hi).copied().unwrap_or_default();
            let is_new = hi >= n_old;
            if c != 0 && m.n > 0 {
                let e = m.ellipse();
                if !is_new {
                    h.velocity = [e.cx - h.ellipse.cx, e.cy - h.ellipse.cy];
                    h.age += 1;
                }
                h.ellipse = e;
                h.unsupported = 0;
                h.blob = c;
                if let Some(b) = c
                    .checked_sub(1)
                    .and_then(|i| blobs.list.get(usize::from(i)))
                {
                    h.chroma = b.chroma;
                }
            } else {
                // lost: carried by its prediction
                h.ellipse.cx += h.velocity[0];
                h.ellipse.cy += h.velocity[1];
                h.unsupported = h.unsupported.saturating_add(1);
                h.age += 1;
                h.blob = 0;
            }
        }
        // 6. removal after the grace period, and of duplicates
        let grace = self.params.grace_frames;
        let before = self.hyps.len();
        let after = self.params.merge_after_frames;
        if after > 0 {
            let scale = self.params.ellipse_scale;
            let mut inside = [false; H];
            for (i, h) in self.hyps.iter().enumerate() {
                if h.blob == 0 {
                    continue;
                }
                inside[i] = self.hyps.iter().any(|o| {
                    let (a, b, c) = inverse_form(&o.ellipse, scale);
                    let (dx, dy) = (h.ellipse.cx - o.ellipse.cx, h.ellipse.cy - o.ellipse.cy);
                    o.blob == h.blob
                        && (o.age, u32::MAX - o.id) > (h.age, u32::MAX - h.id)
                        && a * dx * dx + 2.0 * b * dx * dy + c * dy * dy <= 1.0
                });
            }
            for (h, &inside) in self.hyps.iter_mut().zip(inside.iter()) {
                h.merging = if inside {
                    h.merging.saturating_add(1)
                } else {
                    0
                };
            }
            self.hyps.retain(|h| h.merging < after);
        }
        self.hyps.retain(|h| h.unsupported <= grace);
        stats.removed = (before - self.hyps.len()) as u32;
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blobs::{self, BlobParams};
    use crate::image::{LabelMapMut, Mask};
    use std::vec::Vec;

    const W: u16 = 80;
    const HGT: u16 = 40;

    /// Draws filled discs (cx, cy, r), labels them and steps the tracker.
    fn step(tr: &mut Tracker<8>, discs: &[(f32, f32, f32)]) -> TrackStats {
        let mut img = std::vec![0u8; W as usize * HGT as usize];
        for &(cx, cy, r) in discs {
            for y in 0..HGT {
                for x in 0..W {
                    let (dx, dy) = (x as f32 - cx, y as f32 - cy);
                    if dx * dx + dy * dy <= r * r {
                        img[y as usize * W as usize + x as usize] = 255;
                    }
                }
            }
        }
        let mut labels = std::vec![0u16; img.len()];
        let mut parent = std::vec![0u16; blobs::scratch_len(W, HGT)];
        let mut area = std::vec![0u32; blobs::scratch_len(W, HGT)];
        let mut out = Blobs::<8>::default();
        let m = Mask::new(&img, W, HGT, W as usize).unwrap();
        let mut l = LabelMapMut::new(&mut labels, W, HGT, W as usize).unwrap();
        blobs::label(
            &m,
            &BlobParams::default(),
            &mut l,
            &mut parent,
            &mut area,
            &mut out,
        )
        .unwrap();
        tr.update(&l.as_plane(), &out).unwrap()
    }

    fn ids(tr: &Tracker<8>) -> Vec<(u32, i32)> {
        let mut v: Vec<(u32, i32)> = tr
            .hypotheses()
            .iter()
            .map(|h| (h.id, h.ellipse.cx.round() as i32))
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_new_blob_starts_a_hypothesis() {
        let mut tr = Tracker::<8>::new(TrackParams::default()).unwrap();
        assert_eq!(step(&mut tr, &[(20.0, 20.0, 5.0)]).created, 1);
        assert_eq!(step(&mut tr, &[(21.0, 20.0, 5.0)]).created, 0);
        let s = step(&mut tr, &[(22.0, 20.0, 5.0), (60.0, 20.0, 5.0)]);
        assert_eq!(s.created, 1);
        assert_eq!(ids(&tr), [(1, 22), (2, 60)]);
    }

    #[test]
    fn a_lost_hypothesis_survives_its_grace_period_then_ends() {
        let p = TrackParams {
            grace_frames: 2,
            ..Default::default()
        };
        let mut tr = Tracker::<8>::new(p).unwrap();
        step(&mut tr, &[(20.0, 20.0, 5.0)]);
        for _ in 0..2 {
            assert_eq!(step(&mut tr, &[]).removed, 0);
            assert_eq!(tr.hypotheses().len(), 1);
        }
        assert_eq!(step(&mut tr, &[]).removed, 1);
        assert!(tr.hypotheses().is_empty());
        // a hypothesis that comes back within its grace period keeps its id
        let mut tr = Tracker::<8>::new(p).unwrap();
        step(&mut tr, &[(20.0, 20.0, 5.0)]);
        step(&mut tr, &[]);
        step(&mut tr, &[(20.0, 20.0, 5.0)]);
        assert_eq!(ids(&tr), [(1, 20)]);
    }

    #[test]
    fn a_blob_shared_by_two_ellipses_feeds_both() {
        let mut tr = Tracker::<8>::new(TrackParams::default()).unwrap();
        step(&mut tr, &[(30.0, 20.0, 4.0), (46.0, 20.0, 4.0)]);
        // the two blobs join into one: both hypotheses are supported by it and survive
        let s = step(
            &mut tr,
            &[(31.0, 20.0, 4.0), (45.0, 20.0, 4.0), (38.0, 20.0, 4.5)],
        );
        assert_eq!((s.created, s.removed), (0, 0));
        let h = tr.hypotheses();
        assert_eq!(h.len(), 2);
        assert_eq!(h[0].blob, h[1].blob, "both on the one blob");
        assert!(
            h[0].ellipse.cx < 36.0 && h[1].ellipse.cx > 40.0,
            "{:?}",
            ids(&tr)
        );
    }

    #[test]
    fn an_ellipse_over_two_blobs_keeps_one() {
        let mut tr = Tracker::<8>::new(TrackParams::default()).unwrap();
        // one elongated object...
        step(
            &mut tr,
            &[(36.0, 20.0, 5.0), (40.0, 20.0, 5.0), (44.0, 20.0, 5.0)],
        );
        // ...splits into two blobs, both under its ellipse: it keeps the one under its centre
        // side (here the larger share), no new hypothesis is made
        let s = step(&mut tr, &[(33.0, 20.0, 4.0), (47.0, 20.0, 3.0)]);
        assert_eq!(s.created, 0);
        assert_eq!(tr.hypotheses().len(), 1);
        assert!(tr.hypotheses()[0].ellipse.cx < 36.0, "{:?}", ids(&tr));
    }

    #[test]
    fn two_hands_crossing_keep_their_ids() {
        let mut tr = Tracker::<8>::new(TrackParams::default()).unwrap();
        // hand 1 moves right, hand 2 left, 2 px per frame; they overlap in the middle
        for t in 0..21 {
            let a = 15.0 + 2.0 * t as f32;
            let b = 65.0 - 2.0 * t as f32;
            step(&mut tr, &[(a, 20.0, 4.0), (b, 20.0, 4.0)]);
        }
        let h = tr.hypotheses();
        assert_eq!(h.len(), 2, "{:?}", ids(&tr));
        let one = h.iter().find(|h| h.id == 1).unwrap();
        let two = h.iter().find(|h| h.id == 2).unwrap();
        // hand 1 started on the left, so after crossing it is the right one
        assert!(
            one.ellipse.cx > 50.0 && two.ellipse.cx < 30.0,
            "{:?}",
            ids(&tr)
        );
    }

    #[test]
    fn a_hand_that_stops_after_a_fast_move_keeps_its_hypothesis() {
        let run = |support_at_rest: bool| {
            let p = TrackParams {
                support_at_rest,
                ..Default::default()
            };
            let mut tr = Tracker::<8>::new(p).unwrap();
            // a hand accelerating to 8 px per frame (the prediction follows it), then a stop:
            // the prediction lands 8 px past the disc, outside it
            for x in [10.0, 12.0, 16.0, 22.0, 30.0] {
                assert_eq!(
                    step(&mut tr, &[(x, 20.0, 3.0)]).created,
                    u32::from(x == 10.0)
                );
            }
            let s = step(&mut tr, &[(30.0, 20.0, 3.0)]);
            (s.created, ids(&tr))
        };
        assert_eq!(run(true), (0, std::vec![(1, 30)]));
        // the thesis's prediction alone misses the stopped hand: a new hypothesis finds it
        let (created, thesis) = run(false);
        assert_eq!(created, 1, "{thesis:?}");
        assert!(
            thesis.iter().any(|&(id, x)| id == 2 && x == 30),
            "{thesis:?}"
        );
    }

    #[test]
    fn a_younger_hypothesis_inside_an_older_one_on_the_same_blob_is_merged() {
        let run = |merge_after_frames: u16| {
            let p = TrackParams {
                merge_after_frames,
                ..Default::default()
            };
            let mut tr = Tracker::<8>::new(p).unwrap();
            // two blobs close together, then joined into one face-sized blob whose both
            // hypotheses end up on it, the younger's centre inside the older's ellipse
            step(&mut tr, &[(36.0, 20.0, 3.0), (44.0, 20.0, 3.0)]);
            let mut n = std::vec::Vec::new();
            for _ in 0..16 {
                step(&mut tr, &[(40.0, 20.0, 8.0)]);
                n.push(tr.hypotheses().len());
            }
            (n, ids(&tr))
        };
        // merged after 10 frames inside, not before
        let (n, merged) = run(10);
        assert_eq!(merged, std::vec![(1, 40)]);
        let first_one = n.iter().position(|&k| k == 1).unwrap();
        assert!((9..=11).contains(&first_one), "{n:?}");
        let (_, thesis) = run(0);
        assert_eq!(thesis.len(), 2, "the thesis keeps both: {thesis:?}");
        // blobs apart keep their own hypotheses either way
        let mut tr = Tracker::<8>::new(TrackParams::default()).unwrap();
        for _ in 0..3 {
            step(&mut tr, &[(20.0, 20.0, 4.0), (60.0, 20.0, 4.0)]);
        }
        assert_eq!(ids(&tr), [(1, 20), (2, 60)]);
    }

    #[test]
    fn a_support_floor_keeps_a_small_fast_object_on_its_hypothesis() {
        for (min_support_px, created) in [(0.0, 1), (8.0, 0)] {
            let p = TrackParams {
                min_support_px,
                ..Default::default()
            };
            let mut tr = Tracker::<8>::new(p).unwrap();
            step(&mut tr, &[(20.0, 20.0, 2.0)]);
            step(&mut tr, &[(20.0, 20.0, 2.0)]);
            // a jump of 6 px (the prediction stays put): beyond the 2-σ ellipse of a
            // 2-px disc, within an 8-px floor
            let s = step(&mut tr, &[(26.0, 20.0, 2.0)]);
            assert_eq!(s.created, created, "min_support_px {min_support_px}");
            let live: Vec<_> = ids(&tr).into_iter().filter(|&(_, x)| x == 26).collect();
            assert_eq!(live.len(), 1);
            assert_eq!(live[0].0 == 1, created == 0, "{live:?}");
        }
        assert_eq!(
            Tracker::<8>::new(TrackParams {
                min_support_px: f32::NAN,
                ..Default::default()
            })
            .unwrap_err(),
            TrackError::BadParameter("min_support_px")
        );
    }

    #[test]
    fn recapture_gives_an_uncovered_blob_to_the_hypothesis_it_escaped() {
        let run = |recapture: f32, far: f32| {
            let p = TrackParams {
                recapture,
                ..Default::default()
            };
            let mut tr = Tracker::<8>::new(p).unwrap();
            // a 2-px hand moving 3 px per frame, then a jump of 9 px (prediction 3 px on):
            // 6 px from the prediction, beyond its 2-σ ellipse (about 2.4 px)
            for x in [10.0, 13.0, 16.0] {
                step(&mut tr, &[(x, 20.0, 2.0)]);
            }
            let s = step(&mut tr, &[(16.0 + far, 20.0, 2.0)]);
            (s.created, ids(&tr))
        };
        // off (the thesis): a new hypothesis takes the hand over, the old one coasts
        let (created, off) = run(0.0, 9.0);
        assert_eq!(created, 1, "{off:?}");
        assert!(off.contains(&(2, 25)) && off.contains(&(1, 19)), "{off:?}");
        // on: the gate 1.5 · (2σ + |v|), about 8 px, holds the 6 px; the hand keeps id 1
        let (created, on) = run(1.5, 9.0);
        assert_eq!((created, on), (0, std::vec![(1, 25)]));
        // a blob beyond the gate is a new object even with recapture on
        let (created, far) = run(1.5, 20.0);
        assert_eq!(created, 1, "{far:?}");
        assert!(far.contains(&(2, 36)), "{far:?}");
        // a covered blob is not recaptured by another, unsupported hypothesis: two objects
        // apart keep their own ids
        let mut tr = Tracker::<8>::new(TrackParams {
            recapture: 1.5,
            ..Default::default()
        })
        .unwrap();
        for _ in 0..3 {
            step(&mut tr, &[(20.0, 20.0, 3.0), (60.0, 20.0, 3.0)]);
        }
        assert_eq!(ids(&tr), [(1, 20), (2, 60)]);
        for bad in [f32::NAN, -1.0, 11.0] {
            assert_eq!(
                Tracker::<8>::new(TrackParams {
                    recapture: bad,
                    ..Default::default()
                })
                .unwrap_err(),
                TrackError::BadParameter("recapture")
            );
        }
    }
}
