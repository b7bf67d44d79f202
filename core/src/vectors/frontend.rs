//! Vector groups of the image front end: [`crate::background`], [`crate::skin`],
//! [`crate::blobs`], [`crate::hypotheses`], and all four chained.
//!
//! Frames are at most 160x120 ([`MAX_PIXELS`]) so every group fits the [`Work`] sizes of
//! `super`. Outputs hash large images with 64-bit FNV-1a ([`fnv64`]) per frame and give the last
//! frame's images in full, so a mismatch can be located.
//!
//! Inputs (little-endian):
//! - background: [`encode_background_params`], `w h` u16, `n` u32, `n` YUYV frames;
//!   output per frame `foreground shadow` u32, `fnv(mask) fnv(prob)` u64; then the last mask and
//!   probability image.
//! - skin: the model (`bands` u8, `bands · 1024` × `prob_q16` u16), `gamma` f32, `min_frames` u32, `w h` u16, `n` u32, then per
//!   frame the YUYV frame, a foreground mask and the kept-skin mask; output per frame
//!   `fnv(skin probability)`, then the last probability image and the blended table.
//! - blobs: `t_low t_high` u8, `min_area` u32, `w h` u16, `n` u32, `n` probability images;
//!   output per image `blobs dropped rejected` u32, each blob, `fnv(labels)`.
//! - frontend: background params, skin model and params, blob params, `grace` u16, `scale` f32,
//!   `support_at_rest` u8 (0 or 1), `merge_after_frames` u16, `min_support_px` f32,
//!   `recapture` f32, `w h` u16, `n` u32, `n` YUYV frames;
//!   output per frame the counts and hashes of every stage and every hypothesis (its mean
//!   chroma too).

use super::{Reader, VectorError, Work, Writer};
use crate::background::{BackgroundModel, BackgroundParams, BoardBackground};
use crate::blobs::{self, Blob, BlobParams, Blobs};
use crate::hypotheses::{TrackParams, Tracker};
use crate::image::{LabelMapMut, Mask, MaskMut, YuyvFrame};
use crate::skin::{BAND_BINS, MAX_BANDS, SkinDetector, SkinModel, SkinParams};

/// Largest frame of these groups, pixels.
pub const MAX_PIXELS: usize = 160 * 120;
/// Skin adaptation window of the skin and frontend groups, frames.
pub const SKIN_WINDOW: usize = 5;
/// Blob capacity of the blob and frontend groups.
pub const MAX_BLOBS: usize = 16;
/// Hypothesis capacity of the frontend group.
pub const MAX_HYPOTHESES: usize = 8;

/// 64-bit FNV-1a of `bytes`.
pub fn fnv64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn fnv64_u16(vals: &[u16]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &v in vals {
        for b in v.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// Encodes background parameters.
pub fn encode_background_params(
    w: &mut Writer<'_>,
    p: &BackgroundParams,
) -> Result<(), VectorError> {
    w.u32(p.history)?;
    w.u8(p.learning_rate.is_some() as u8)?;
    w.f32(p.learning_rate.unwrap_or(0.0))?;
    w.f32s(&[
        p.var_threshold,
        p.var_threshold_gen,
        p.background_ratio,
        p.var_init,
        p.var_min,
        p.var_max,
        p.complexity_reduction,
        p.shadow_threshold,
    ])?;
    w.u8(p.detect_shadows as u8)
}

fn read_background_params(r: &mut Reader<'_>) -> Result<BackgroundParams, VectorError> {
    let history = r.u32()?;
    let has_rate = r.u8()? != 0;
    let rate = r.f32()?;
    let [
        var_threshold,
        var_threshold_gen,
        background_ratio,
        var_init,
        var_min,
        var_max,
        complexity_reduction,
        shadow_threshold,
    ] = r.f32s::<8>()?;
    Ok(BackgroundParams {
        history,
        learning_rate: has_rate.then_some(rate),
        var_threshold,
        var_threshold_gen,
        background_ratio,
        var_init,
        var_min,
        var_max,
        complexity_reduction,
        detect_shadows: r.u8()? != 0,
        shadow_threshold,
    })
}

fn read_size(r: &mut Reader<'_>) -> Result<(u16, u16, usize), VectorError> {
    let (w, h) = (r.u16()?, r.u16()?);
    let n = w as usize * h as usize;
    if w == 0 || h == 0 || w % 2 != 0 || n > MAX_PIXELS {
        return Err(VectorError::BadInput);
    }
    Ok((w, h, n))
}

/// Encodes a background vector's input.
pub fn encode_background(
    w: &mut Writer<'_>,
    p: &BackgroundParams,
    width: u16,
    height: u16,
    frames: &[&[u8]],
) -> Result<(), VectorError> {
    encode_background_params(w, p)?;
    encode_images(w, width, height, frames)
}

/// `w h` u16, `n` u32, then the `n` images' bytes.
fn encode_images(
    w: &mut Writer<'_>,
    width: u16,
    height: u16,
    images: &[&[u8]],
) -> Result<(), VectorError> {
    w.u16(width)?;
    w.u16(height)?;
    w.u32(images.len() as u32)?;
    images.iter().try_for_each(|i| w.bytes(i))
}

fn split_u8(buf: &mut [u8], n: usize) -> Result<(&mut [u8], &mut [u8]), VectorError> {
    if buf.len() < 2 * n {
        return Err(VectorError::OutputFull);
    }
    let (a, rest) = buf.split_at_mut(n);
    Ok((a, &mut rest[..n]))
}

pub(super) fn compute_background<const K: usize, const C: usize, const L: usize>(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
) -> Result<u32, VectorError> {
    let p = read_background_params(r)?;
    let (width, height, n) = read_size(r)?;
    let frames = r.u32()?;
    let store_len = BackgroundModel::<K, C, L>::storage_len(width, height);
    let store = work
        .u16s
        .get_mut(..store_len)
        .ok_or(VectorError::OutputFull)?;
    let mut model = match BackgroundModel::<K, C, L>::new(store, width, height, &p) {
        Ok(m) => m,
        Err(_) => {
            w.u8(1)?;
            r.rest();
            return Ok(0);
        }
    };
    w.u8(0)?;
    let (mask, prob) = split_u8(work.u8s, n)?;
    for _ in 0..frames {
        let data = r.bytes(2 * n)?;
        let f = YuyvFrame::packed(data, width, height).map_err(|_| VectorError::BadInput)?;
        let mut m =
            MaskMut::new(mask, width, height, width as usize).map_err(|_| VectorError::BadInput)?;
        let mut pm =
            MaskMut::new(prob, width, height, width as usize).map_err(|_| VectorError::BadInput)?;
        let s = model
            .update(&f, &mut m, Some(&mut pm))
            .map_err(|_| VectorError::BadInput)?;
        w.u32(s.foreground)?;
        w.u32(s.shadow)?;
        w.u64(fnv64(mask))?;
        w.u64(fnv64(prob))?;
    }
    w.bytes(mask)?;
    w.bytes(prob)?;
    Ok(frames)
}

/// Encodes a skin vector's input: per frame `(yuyv, foreground, kept skin)`.
pub fn encode_skin(
    w: &mut Writer<'_>,
    model: &SkinModel,
    p: &SkinParams,
    width: u16,
    height: u16,
    frames: &[(&[u8], &[u8], &[u8])],
) -> Result<(), VectorError> {
    encode_skin_model(w, model)?;
    w.f32(p.gamma)?;
    w.u32(p.min_frames)?;
    w.u16(width)?;
    w.u16(height)?;
    w.u32(frames.len() as u32)?;
    for (f, fg, sk) in frames {
        w.bytes(f)?;
        w.bytes(fg)?;
        w.bytes(sk)?;
    }
    Ok(())
}

/// Encodes a skin model: `bands` u8, then `bands · 1024` × `prob_q16` u16.
pub fn encode_skin_model(w: &mut Writer<'_>, m: &SkinModel) -> Result<(), VectorError> {
    w.u8(m.bands())?;
    m.prob_q16().iter().try_for_each(|&v| w.u16(v))
}

/// Reads what [`encode_skin_model`] wrote.
pub(super) fn read_skin_model(r: &mut Reader<'_>) -> Result<SkinModel, VectorError> {
    let bands = r.u8()?;
    if bands as usize > MAX_BANDS {
        return Err(VectorError::BadInput);
    }
    let n = bands as usize * BAND_BINS;
    let mut prob_q16 = [0u16; MAX_BANDS * BAND_BINS];
    for v in prob_q16.iter_mut().take(n) {
        *v = r.u16()?;
    }
    SkinModel::from_q16(bands, prob_q16.get(..n).unwrap_or(&[])).map_err(|_| VectorError::BadInput)
}

fn read_skin(r: &mut Reader<'_>) -> Result<(SkinModel, SkinParams), VectorError> {
    let model = read_skin_model(r)?;
    let gamma = r.f32()?;
    let min_frames = r.u32()?;
    Ok((model, SkinParams { gamma, min_frames }))
}

pub(super) fn compute_skin(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
) -> Result<u32, VectorError> {
    let (model, params) = read_skin(r)?;
    let (width, height, n) = read_size(r)?;
    let frames = r.u32()?;
    let mut det = match SkinDetector::<SKIN_WINDOW>::new(model, &params) {
        Ok(d) => d,
        Err(_) => {
            w.u8(1)?;
            r.rest();
            return Ok(0);
        }
    };
    w.u8(0)?;
    let out = work.u8s.get_mut(..n).ok_or(VectorError::OutputFull)?;
    let bad = |_| VectorError::BadInput;
    for _ in 0..frames {
        let f = YuyvFrame::packed(r.bytes(2 * n)?, width, height).map_err(bad)?;
        let fg = Mask::new(r.bytes(n)?, width, height, width as usize).map_err(bad)?;
        let sk = Mask::new(r.bytes(n)?, width, height, width as usize).map_err(bad)?;
        let mut o = MaskMut::new(out, width, height, width as usize).map_err(bad)?;
        det.classify(&f, &fg, &mut o)
            .map_err(|_| VectorError::BadInput)?;
        det.adapt(&f, &fg, &sk).map_err(|_| VectorError::BadInput)?;
        w.u64(fnv64(out))?;
    }
    w.bytes(out)?;
    w.bytes(det.table_q8())?;
    Ok(frames)
}

/// Encodes blob parameters.
pub fn encode_blob_params(w: &mut Writer<'_>, p: &BlobParams) -> Result<(), VectorError> {
    w.u8(p.t_low)?;
    w.u8(p.t_high)?;
    w.u32(p.min_area)
}

fn read_blob_params(r: &mut Reader<'_>) -> Result<BlobParams, VectorError> {
    Ok(BlobParams {
        t_low: r.u8()?,
        t_high: r.u8()?,
        min_area: r.u32()?,
    })
}

/// Encodes a blob vector's input.
pub fn encode_blobs(
    w: &mut Writer<'_>,
    p: &BlobParams,
    width: u16,
    height: u16,
    images: &[&[u8]],
) -> Result<(), VectorError> {
    encode_blob_params(w, p)?;
    encode_images(w, width, height, images)
}

fn write_blob(w: &mut Writer<'_>, b: &Blob) -> Result<(), VectorError> {
    w.u16(b.label)?;
    w.u32(b.area)?;
    b.bbox.iter().try_for_each(|&v| w.u16(v))?;
    let e = b.ellipse;
    w.f32s(&[e.cx, e.cy, e.cxx, e.cxy, e.cyy])?;
    let (a1, a2) = e.axes();
    w.f32s(&[a1, a2, e.angle_rad()])
}

/// A label map, parent scratch and area scratch.
type LabelWork<'w> = (&'w mut [u16], &'w mut [u16], &'w mut [u32]);

/// Label map, parent scratch and area scratch for an `n`-pixel image out of the work memory.
fn label_work<'w>(
    u16s: &'w mut [u16],
    u32s: &'w mut [u32],
    n: usize,
    width: u16,
    height: u16,
) -> Result<LabelWork<'w>, VectorError> {
    let sl = blobs::scratch_len(width, height);
    if u16s.len() < n + sl || u32s.len() < sl {
        return Err(VectorError::OutputFull);
    }
    let (labels, rest) = u16s.split_at_mut(n);
    Ok((labels, &mut rest[..sl], &mut u32s[..sl]))
}

pub(super) fn compute_blobs(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
) -> Result<u32, VectorError> {
    let p = read_blob_params(r)?;
    let (width, height, n) = read_size(r)?;
    let images = r.u32()?;
    let (labels, parent, area) = label_work(work.u16s, work.u32s, n, width, height)?;
    let mut out = Blobs::<MAX_BLOBS>::default();
    for _ in 0..images {
        let img = Mask::new(r.bytes(n)?, width, height, width as usize)
            .map_err(|_| VectorError::BadInput)?;
        let mut l = LabelMapMut::new(labels, width, height, width as usize)
            .map_err(|_| VectorError::BadInput)?;
        match blobs::label(&img, &p, &mut l, parent, area, &mut out) {
            Ok(()) => {
                w.u8(0)?;
                w.u32(out.list.len() as u32)?;
                w.u32(out.dropped)?;
                w.u32(out.rejected)?;
                out.list.iter().try_for_each(|b| write_blob(w, b))?;
                w.u64(fnv64_u16(labels))?;
            }
            Err(_) => w.u8(1)?,
        }
    }
    Ok(images)
}

/// Everything the frontend group needs besides the frames.
#[derive(Clone, Debug)]
pub struct FrontendConfig {
    /// Board background parameters.
    pub background: BackgroundParams,
    /// Trained skin model.
    pub skin_model: SkinModel,
    /// Skin adaptation.
    pub skin: SkinParams,
    /// Hysteresis labelling.
    pub blobs: BlobParams,
    /// Tracker.
    pub track: TrackParams,
}

/// Encodes a frontend vector's input.
pub fn encode_frontend(
    w: &mut Writer<'_>,
    c: &FrontendConfig,
    width: u16,
    height: u16,
    frames: &[&[u8]],
) -> Result<(), VectorError> {
    encode_background_params(w, &c.background)?;
    encode_skin_model(w, &c.skin_model)?;
    w.f32(c.skin.gamma)?;
    w.u32(c.skin.min_frames)?;
    encode_blob_params(w, &c.blobs)?;
    w.u16(c.track.grace_frames)?;
    w.f32(c.track.ellipse_scale)?;
    w.u8(u8::from(c.track.support_at_rest))?;
    w.u16(c.track.merge_after_frames)?;
    w.f32(c.track.min_support_px)?;
    w.f32(c.track.recapture)?;
    encode_images(w, width, height, frames)
}

pub(super) fn compute_frontend(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
    work: &mut Work<'_>,
) -> Result<u32, VectorError> {
    let bgp = read_background_params(r)?;
    let (model, skp) = read_skin(r)?;
    let blp = read_blob_params(r)?;
    let trp = TrackParams {
        grace_frames: r.u16()?,
        ellipse_scale: r.f32()?,
        support_at_rest: r.bool()?,
        merge_after_frames: r.u16()?,
        min_support_px: r.f32()?,
        recapture: r.f32()?,
    };
    let (width, height, n) = read_size(r)?;
    let frames = r.u32()?;
    let bad = |_| VectorError::BadInput;
    let store_len = BoardBackground::storage_len(width, height);
    let (store, rest16) = work.u16s.split_at_mut(store_len.min(work.u16s.len()));
    let (labels, parent, area) = label_work(rest16, work.u32s, n, width, height)?;
    if work.u8s.len() < 4 * n {
        return Err(VectorError::OutputFull);
    }
    let (mask, rest) = work.u8s.split_at_mut(n);
    let (prob, rest) = rest.split_at_mut(n);
    let (skin, rest) = rest.split_at_mut(n);
    let kept = &mut rest[..n];
    let (Ok(mut bg), Ok(mut det), Ok(mut tr)) = (
        BoardBackground::new(store, width, height, &bgp),
        SkinDetector::<SKIN_WINDOW>::new(model, &skp),
        Tracker::<MAX_HYPOTHESES>::new(trp),
    ) else {
        w.u8(1)?;
        r.rest();
        return Ok(0);
    };
    w.u8(0)?;
    let mut out = Blobs::<MAX_BLOBS>::default();
    let ws = width as usize;
    for _ in 0..frames {
        let f = YuyvFrame::packed(r.bytes(2 * n)?, width, height).map_err(bad)?;
        let s = {
            let mut m = MaskMut::new(mask, width, height, ws).map_err(bad)?;
            let mut pm = MaskMut::new(prob, width, height, ws).map_err(bad)?;
            bg.update(&f, &mut m, Some(&mut pm))
                .map_err(|_| VectorError::BadInput)?
        };
        let fg = Mask::new(mask, width, height, ws).map_err(bad)?;
        {
            let mut so = MaskMut::new(skin, width, height, ws).map_err(bad)?;
            det.classify(&f, &fg, &mut so)
                .map_err(|_| VectorError::BadInput)?;
        }
        let skin_img = Mask::new(skin, width, height, ws).map_err(bad)?;
        let mut l = LabelMapMut::new(labels, width, height, ws).map_err(bad)?;
        blobs::label(&skin_img, &blp, &mut l, parent, area, &mut out)
            .map_err(|_| VectorError::BadInput)?;
        blobs::measure_chroma(&f, &l.as_plane(), &mut out).map_err(bad)?;
        for y in 0..height {
            if let (Some(lr), Some(kr)) = (
                l.as_plane().row(y),
                kept.get_mut(y as usize * ws..(y as usize + 1) * ws),
            ) {
                for (k, &lab) in kr.iter_mut().zip(lr) {
                    *k = if lab != 0 { 255 } else { 0 };
                }
            }
        }
        let kept_mask = Mask::new(kept, width, height, ws).map_err(bad)?;
        det.adapt(&f, &fg, &kept_mask)
            .map_err(|_| VectorError::BadInput)?;
        let ts = tr
            .update(&l.as_plane(), &out)
            .map_err(|_| VectorError::BadInput)?;
        w.u32(s.foreground)?;
        w.u64(fnv64(mask))?;
        w.u64(fnv64(skin))?;
        w.u32(out.list.len() as u32)?;
        w.u64(fnv64_u16(labels))?;
        w.u32(ts.created)?;
        w.u32(ts.removed)?;
        w.u32(tr.hypotheses().len() as u32)?;
        for h in tr.hypotheses() {
            w.u32(h.id)?;
            let e = h.ellipse;
            w.f32s(&[
                e.cx,
                e.cy,
                e.cxx,
                e.cxy,
                e.cyy,
                h.velocity[0],
                h.velocity[1],
            ])?;
            w.u16(h.unsupported)?;
            w.u16(h.blob)?;
            w.bytes(&h.chroma)?;
        }
    }
    Ok(frames)
}
