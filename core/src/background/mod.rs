//! Per-pixel adaptive Gaussian mixture background model (Zivkovic 2004/2006, after
//! Stauffer–Grimson; the thesis's equations 4–8), in integer fixed point, on YUYV directly.
//!
//! Each pixel keeps up to `K` modes, sorted by weight, each with one variance shared by its `C`
//! channels (`C = 3`: Y, U, V of the pixel — U and V are the pair's shared chroma; `C = 1`:
//! luminance only). Per frame, with learning rate α = 1/min(2·frames, history) (or a fixed rate):
//!
//! - every weight: `π ← π + α(o − π) − α·c_T` (o = 1 for the owning mode, else 0; `c_T` the
//!   complexity-reduction prior), a mode whose weight falls below zero is dropped;
//! - the owning mode — the first (heaviest) within `T_g` squared Mahalanobis distance — moves:
//!   `ρ = α/π`, `μ ← μ + ρ(x − μ)`, `σ² ← σ² + ρ(|x − μ|² − σ²)`, clamped to `[σ²_min, σ²_max]`,
//!   and bubbles up to keep the modes sorted;
//! - no owner: a new mode `π = α, μ = x, σ² = σ²_0` replaces the lightest when all `K` are used;
//! - weights are renormalised to sum to one;
//! - the pixel is background when it lies within `T_b` of one of the heaviest modes whose
//!   weights sum to at most `1 − c_f` (the background ratio).
//!
//! ## Fixed-point formats
//! Storage is a flat `[u16]` lent by the caller, `K·(2 + C)` values per pixel:
//! `weight_q16` (weight · 65535, 0 = unused slot), `var_q8` (σ² · 256), `mean_q8[C]` (μ · 256).
//! The values are laid out in tiles of `L` horizontally adjacent pixels (a row's last tile
//! padded): within a tile, field `f` of mode `k` of the tile's pixel `l` is value
//! `(k·(2 + C) + f)·L + l`, so each field of `L` pixels is contiguous. `L = 1` is plain
//! pixel-major order, which the board uses ([`BoardBackground`]); the host uses `L = 8`
//! ([`HostBackground`], [`HostBackground5`]) for the lane kernel (`lanes.rs`): a tile whose pixels use at most one
//! mode takes the fast path on all lanes at once, any other tile the whole update for all
//! lanes at once, over only as many modes as its pixels use plus one — both bit-identical to the
//! per-pixel update, which stays the reference and handles what the lanes cannot.
//! Squared distances are `d2_q8` (·256), thresholds `*_q4` (·16), rates `*_q16` (·65536).
//! Every product that can exceed 32 bits is computed in 64 bits (or split exactly into 32-bit
//! halves in the lane kernel). ρ = α/π is one f32 division of exact integers, correctly rounded
//! on every target, so the same bits on the host and the board (`rho_q16`); the renormalisation
//! is a first-order scale while the weight sum is within 256 LSB of one, a division by the sum
//! otherwise. Every divisor is a weight sum or weight ≥ 1 or a variance ≥ σ²_min > 0, so none
//! is zero. The update is O(K) per pixel.
//!
//! Memory: `2·K·(2 + C)` bytes per pixel: [`HostBackground`] 30 B, [`HostBackground5`] 50 B,
//! [`BoardBackground`] 12 B (a stereo 160x120 pair: 461 KB).
//!
//! Guarantees: after [`BackgroundModel::new`] returns `Ok`, [`BackgroundModel::update`] either
//! rejects a frame or mask of another size with [`BackgroundError::SizeMismatch`] or processes
//! every pixel without panicking, indexing out of bounds or overflowing.

use crate::image::{ImageError, MaskMut, YuyvFrame};
use core::fmt;
use serde::{Deserialize, Serialize};

mod lanes;

/// Mask value of a background pixel.
pub const MASK_BACKGROUND: u8 = 0;
/// Mask value of a shadow pixel (only with shadow detection on).
pub const MASK_SHADOW: u8 = 127;
/// Mask value of a foreground pixel.
pub const MASK_FOREGROUND: u8 = 255;

/// The host configuration: 3 modes over Y, U, V (Stauffer and Grimson's mixture size), 30
/// bytes/pixel, state in tiles of 8 pixels for the lane kernel.
pub type HostBackground<'a> = BackgroundModel<'a, 3, 3, 8>;
/// The host configuration with OpenCV MOG2's mixture size, 5 modes over Y, U, V: 50
/// bytes/pixel, for scenes with more background modes than 3 (BENCHMARKS.md compares the two).
pub type HostBackground5<'a> = BackgroundModel<'a, 5, 3, 8>;
/// The board configuration: 2 luminance modes, 12 bytes/pixel (a 160x120 stereo pair: 461 KB),
/// state pixel by pixel for the per-pixel kernel.
pub type BoardBackground<'a> = BackgroundModel<'a, 2, 1, 1>;

/// Parameters, with OpenCV MOG2's defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackgroundParams {
    /// Frames of history: α = 1/min(2·frames, history). Default 500.
    pub history: u32,
    /// A fixed learning rate in (0, 1] instead of the automatic one; `None` (default): automatic.
    pub learning_rate: Option<f32>,
    /// T_b: squared Mahalanobis distance within which a pixel matches a background mode.
    /// Default 16.
    pub var_threshold: f32,
    /// T_g: squared Mahalanobis distance within which a pixel is owned by (updates) a mode;
    /// otherwise a new mode is made. Default 9.
    pub var_threshold_gen: f32,
    /// 1 − c_f: the weight of the modes that make up the background. Default 0.9.
    pub background_ratio: f32,
    /// σ²_0 of a new mode (grey levels²). Default 15.
    pub var_init: f32,
    /// Lower clamp of σ². Default 4.
    pub var_min: f32,
    /// Upper clamp of σ² (at most 255). Default 75.
    pub var_max: f32,
    /// c_T, the complexity-reduction prior that prunes unsupported modes. Default 0.05.
    pub complexity_reduction: f32,
    /// Mark shadows (value 127) instead of foreground. Default off.
    pub detect_shadows: bool,
    /// τ: a shadow is a darkening by a factor in [τ, 1) of a background mode. Default 0.5.
    pub shadow_threshold: f32,
}

impl Default for BackgroundParams {
    fn default() -> Self {
        BackgroundParams {
            history: 500,
            learning_rate: None,
            var_threshold: 16.0,
            var_threshold_gen: 9.0,
            background_ratio: 0.9,
            var_init: 15.0,
            var_min: 4.0,
            var_max: 75.0,
            complexity_reduction: 0.05,
            detect_shadows: false,
            shadow_threshold: 0.5,
        }
    }
}

/// Why a background model cannot be made or updated.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum BackgroundError {
    /// A parameter is out of its range; names which.
    BadParameter(&'static str),
    /// The storage lent is too small: `needed` u16 values.
    StorageTooSmall {
        /// Values given.
        len: usize,
        /// Values needed.
        needed: usize,
    },
    /// A frame or mask has another size than the model.
    SizeMismatch(ImageError),
    /// Zero width or height.
    Empty,
}

impl fmt::Display for BackgroundError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BackgroundError::BadParameter(p) => {
                write!(f, "background parameter {p} is out of range")
            }
            BackgroundError::StorageTooSmall { len, needed } => write!(
                f,
                "background storage holds {len} u16 values, the model needs {needed}"
            ),
            BackgroundError::SizeMismatch(e) => write!(f, "background: {e}"),
            BackgroundError::Empty => write!(f, "background model of zero size"),
        }
    }
}

impl core::error::Error for BackgroundError {}

/// Counts of one update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct FrameStats {
    /// Pixels marked foreground.
    pub foreground: u32,
    /// Pixels marked shadow.
    pub shadow: u32,
}

/// Parameters in the fixed-point formats the kernel uses.
#[derive(Clone, Copy, Debug)]
struct Fixed {
    tb_q4: u32,
    tg_q4: u32,
    tb_weight_q16: u32,
    var_init_q8: u16,
    var_min_q8: u32,
    var_max_q8: u32,
    ct_q16: u32,
    tau_q8: u32,
    fixed_alpha_q16: Option<u32>,
}

fn q(v: f32, scale: f32) -> u32 {
    // all inputs validated finite and in range, so the cast is exact up to rounding
    (v * scale + 0.5) as u32
}

impl BackgroundParams {
    fn fixed(&self) -> Result<Fixed, BackgroundError> {
        let p = self;
        let ok = |v: f32, lo: f32, hi: f32| v.is_finite() && v >= lo && v <= hi;
        if p.history == 0 {
            return Err(BackgroundError::BadParameter("history"));
        }
        if let Some(a) = p.learning_rate
            && !(a.is_finite() && a > 0.0 && a <= 1.0)
        {
            return Err(BackgroundError::BadParameter("learning_rate"));
        }
        if !ok(p.var_threshold, 0.0625, 1000.0) {
            return Err(BackgroundError::BadParameter("var_threshold"));
        }
        if !ok(p.var_threshold_gen, 0.0625, 1000.0) {
            return Err(BackgroundError::BadParameter("var_threshold_gen"));
        }
        if !(p.background_ratio.is_finite()
            && p.background_ratio > 0.0
            && p.background_ratio <= 1.0)
        {
            return Err(BackgroundError::BadParameter("background_ratio"));
        }
        if !ok(p.var_min, 0.01, 255.0) {
            return Err(BackgroundError::BadParameter("var_min"));
        }
        if !ok(p.var_max, p.var_min, 255.0) {
            return Err(BackgroundError::BadParameter("var_max"));
        }
        if !ok(p.var_init, p.var_min, p.var_max) {
            return Err(BackgroundError::BadParameter("var_init"));
        }
        if !ok(p.complexity_reduction, 0.0, 0.99) {
            return Err(BackgroundError::BadParameter("complexity_reduction"));
        }
        if !ok(p.shadow_threshold, 0.0, 1.0) {
            return Err(BackgroundError::BadParameter("shadow_threshold"));
        }
        Ok(Fixed {
            tb_q4: q(p.var_threshold, 16.0),
            tg_q4: q(p.var_threshold_gen, 16.0),
            // at least one LSB, so that the heaviest mode always takes part in the background
            // test (a ratio below 1/65535 would otherwise make every pixel foreground)
            tb_weight_q16: q(p.background_ratio, 65535.0).max(1),
            var_init_q8: q(p.var_init, 256.0).min(65535) as u16,
            var_min_q8: q(p.var_min, 256.0).max(1),
            var_max_q8: q(p.var_max, 256.0).min(65535),
            ct_q16: q(p.complexity_reduction, 65536.0),
            tau_q8: q(p.shadow_threshold, 256.0),
            fixed_alpha_q16: p.learning_rate.map(|a| q(a, 65536.0).max(1)),
        })
    }
}

/// The foreground-probability lookup: entry `i` is 255·F(i/4), F the χ² CDF with `C` degrees of
/// freedom, so a pixel at squared Mahalanobis distance m from its best background mode gets
/// probability F(m) of not being drawn from it.
fn chi2_cdf_lut(dof: usize) -> [u8; 256] {
    let mut lut = [0u8; 256];
    for (i, v) in lut.iter_mut().enumerate() {
        let m = i as f32 * 0.25;
        let s = libm::sqrtf(0.5 * m);
        let cdf = match dof {
            1 => libm::erff(s),
            2 => 1.0 - libm::expf(-0.5 * m),
            _ => {
                libm::erff(s) - libm::sqrtf(2.0 * m / core::f32::consts::PI) * libm::expf(-0.5 * m)
            }
        };
        *v = (cdf.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    }
    lut
}

/// The background model over caller-lent storage of [`BackgroundModel::storage_len`] values:
/// `K` modes per pixel over `C` channels (1: Y; 3: Y, U, V), the state laid out in tiles of `L`
/// pixels (see the module doc; `L = 1` is pixel by pixel).
pub struct BackgroundModel<'a, const K: usize, const C: usize, const L: usize = 1> {
    modes: &'a mut [u16],
    width: u16,
    height: u16,
    frames: u32,
    history: u32,
    fx: Fixed,
    detect_shadows: bool,
    /// The χ² CDF table, built on the first update that asks for a probability image (256
    /// libm calls), so a model re-attached with `resume` every frame pays nothing for it.
    prob_lut: Option<[u8; 256]>,
}

impl<'a, const K: usize, const C: usize, const L: usize> BackgroundModel<'a, K, C, L> {
    const CHECK: () = assert!(
        K >= 1
            && K <= 8
            && (C == 1 || C == 3)
            && L >= 1
            && L <= 64
            && (L == 1 || L.is_multiple_of(2)),
        "K in 1..=8, C is 1 or 3, L is 1 or even and at most 64"
    );
    /// u16 values per mode.
    pub const MODE_LEN: usize = 2 + C;
    /// u16 values per pixel.
    pub const PIXEL_LEN: usize = K * (2 + C);
    /// Bytes of state per pixel.
    pub const BYTES_PER_PIXEL: usize = 2 * K * (2 + C);

    /// Tiles of `L` pixels per row (the last one partly unused when `L` does not divide the
    /// width).
    const fn tiles_per_row(width: u16) -> usize {
        (width as usize).div_ceil(L)
    }

    /// u16 values of storage needed for a `width`x`height` model (`width·height·PIXEL_LEN`
    /// when `L` divides the width).
    pub const fn storage_len(width: u16, height: u16) -> usize {
        height as usize * Self::tiles_per_row(width) * L * Self::PIXEL_LEN
    }

    /// Index in the storage of field `f` of mode `k` of pixel `(x, y)`.
    fn index(&self, x: u16, y: u16, k: usize, f: usize) -> usize {
        let (x, y) = (x as usize, y as usize);
        let tile = y * Self::tiles_per_row(self.width) + x / L;
        (tile * K * Self::MODE_LEN + k * Self::MODE_LEN + f) * L + x % L
    }

    /// A model over `storage` (cleared here), for frames of `width`x`height`.
    pub fn new(
        storage: &'a mut [u16],
        width: u16,
        height: u16,
        params: &BackgroundParams,
    ) -> Result<Self, BackgroundError> {
        let needed = Self::storage_len(width, height);
        if let Some(m) = storage.get_mut(..needed) {
            m.fill(0);
        }
        Self::resume(storage, width, height, params, 0)
    }

    /// Re-attaches a model to `storage` that holds the state of an earlier model of the same
    /// size and configuration (kept across a reset, or between calls on the host), which had
    /// seen `frames` frames. Any storage content is safe: updates never fail or panic on it,
    /// though garbage state classifies like garbage until it is relearnt.
    pub fn resume(
        storage: &'a mut [u16],
        width: u16,
        height: u16,
        params: &BackgroundParams,
        frames: u32,
    ) -> Result<Self, BackgroundError> {
        let () = Self::CHECK;
        if width == 0 || height == 0 {
            return Err(BackgroundError::Empty);
        }
        let fx = params.fixed()?;
        let needed = Self::storage_len(width, height);
        let len = storage.len();
        let modes = storage
            .get_mut(..needed)
            .ok_or(BackgroundError::StorageTooSmall { len, needed })?;
        Ok(BackgroundModel {
            modes,
            width,
            height,
            frames,
            history: params.history,
            fx,
            detect_shadows: params.detect_shadows,
            prob_lut: None,
        })
    }

    /// Frames seen so far.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// The learning rate of the next update, Q16.
    fn alpha_q16(&self) -> u32 {
        match self.fx.fixed_alpha_q16 {
            Some(a) if self.frames > 0 => a,
            _ => {
                let n = (2 * (self.frames as u64 + 1))
                    .min(self.history as u64)
                    .max(1);
                ((65536 + n / 2) / n) as u32
            }
        }
    }

    /// The modes of pixel `(x, y)` as `(weight, variance, mean[C])` in real units, heaviest
    /// first (for inspection and tests).
    pub fn modes_at(&self, x: u16, y: u16) -> impl Iterator<Item = (f32, f32, [f32; C])> + '_ {
        let inside = x < self.width && y < self.height;
        let get = move |k: usize, f: usize| {
            self.modes
                .get(self.index(x, y, k, f))
                .copied()
                .filter(|_| inside)
                .unwrap_or(0)
        };
        (0..K).take_while(move |&k| get(k, 0) > 0).map(move |k| {
            let mut mean = [0.0f32; C];
            for (c, v) in mean.iter_mut().enumerate() {
                *v = get(k, 2 + c) as f32 / 256.0;
            }
            (get(k, 0) as f32 / 65535.0, get(k, 1) as f32 / 256.0, mean)
        })
    }

    /// Learns `frame` and classifies it into `mask` (0 background, 255 foreground, 127 shadow);
    /// when `prob` is given, writes the foreground probability (0..=255) there too.
    pub fn update(
        &mut self,
        frame: &YuyvFrame<'_>,
        mask: &mut MaskMut<'_>,
        prob: Option<&mut MaskMut<'_>>,
    ) -> Result<FrameStats, BackgroundError> {
        let size = (self.width, self.height);
        let check = |w: u16, h: u16| {
            if (w, h) == size {
                Ok(())
            } else {
                Err(BackgroundError::SizeMismatch(ImageError::SizeMismatch {
                    expected: size,
                    found: (w, h),
                }))
            }
        };
        check(frame.width(), frame.height())?;
        check(mask.width(), mask.height())?;
        if let Some(p) = prob.as_deref() {
            check(p.width(), p.height())?;
        }
        let alpha = self.alpha_q16();
        self.frames = self.frames.saturating_add(1);
        const NO_LUT: [u8; 256] = [0; 256];
        let lut = match (&prob, &mut self.prob_lut) {
            (Some(_), slot) => &*slot.get_or_insert_with(|| chi2_cdf_lut(C)),
            (None, _) => &NO_LUT,
        };
        let k = Kernel::new(self.fx, alpha, self.detect_shadows, lut);
        // C is 1 or 3 (checked at compile time): mode arrays of 3 or 5 u16.
        Ok(match C {
            1 => k.frame::<K, 1, 3, L>(self.modes, self.width, frame, mask, prob),
            _ => k.frame::<K, 3, 5, L>(self.modes, self.width, frame, mask, prob),
        })
    }
}

/// The pixel's feature in Q8: `[Y]` or `[Y, U, V]`.
#[inline(always)]
fn feature<const C: usize>(y: u8, u: u8, v: u8) -> [u32; C] {
    let mut x = [(y as u32) << 8; C];
    if let Some(e) = x.get_mut(1) {
        *e = (u as u32) << 8;
    }
    if let Some(e) = x.get_mut(2) {
        *e = (v as u32) << 8;
    }
    x
}

struct Kernel<'l> {
    fx: Fixed,
    alpha_q16: u32,
    prune_q16: u32,
    detect_shadows: bool,
    lut: &'l [u8; 256],
    /// The lone mode of weight 65535 that owns its pixel: its ρ and its weight after the update
    /// and renormalisation — the same for every such pixel of a frame, so computed once.
    single_rho: i64,
    single_weight: u16,
}

/// The owner's weight after decay, pruning and its gain α (before the 65535 cap).
#[inline(always)]
fn owner_weight(w: u32, alpha: u32, prune: u32) -> u32 {
    (w - ((w * alpha + 32768) >> 16)).saturating_sub(prune) + alpha
}

/// `w + w·deficit/65535` (the first-order renormalisation of a weight whose pixel's weights sum
/// to `65535 − deficit`), clamped to 1..=65535; `|deficit| ≤ 256` keeps the product in i32.
#[inline(always)]
fn first_order_scale(w: u32, deficit: i32) -> u32 {
    let wv = w as i32;
    (wv + ((wv * deficit + 32767) >> 16)).clamp(1, 65535) as u32
}

/// One weight of a pixel whose modes sum to `total`, renormalised to a sum of 65535. After an
/// ordinary update the sum is short only by the pruning terms (a few LSB per mode), where the
/// first-order scale `w + w·(65535 − total)/65535` is exact to well below one LSB and needs no
/// division.
#[inline(always)]
fn renormalised(w: u16, total: u32) -> u16 {
    if total == 65535 || total == 0 {
        return w;
    }
    let deficit = 65535 - total as i32;
    if deficit.unsigned_abs() <= 256 {
        first_order_scale(w as u32, deficit) as u16
    } else {
        let scale = (0xFFFF_0000u32 / total) as u64;
        ((w as u64 * scale + 32768) >> 16).clamp(1, 65535) as u16
    }
}

impl<'l> Kernel<'l> {
    fn new(fx: Fixed, alpha_q16: u32, detect_shadows: bool, lut: &'l [u8; 256]) -> Self {
        let prune_q16 = ((alpha_q16 as u64 * fx.ct_q16 as u64 + 32768) >> 16) as u32;
        let w = owner_weight(65535, alpha_q16, prune_q16);
        let capped = w.min(65535);
        Kernel {
            fx,
            alpha_q16,
            prune_q16,
            detect_shadows,
            lut,
            single_rho: rho_q16(alpha_q16, w) as i64,
            single_weight: renormalised(capped as u16, capped),
        }
    }
}

impl Kernel<'_> {
    /// Every pixel of a frame; `modes` holds the state of `width·height` pixels, `K` modes of
    /// `M = 2 + C` values each, in tiles of `L` pixels.
    fn frame<const K: usize, const C: usize, const M: usize, const L: usize>(
        &self,
        modes: &mut [u16],
        width: u16,
        frame: &YuyvFrame<'_>,
        mask: &mut MaskMut<'_>,
        prob: Option<&mut MaskMut<'_>>,
    ) -> FrameStats {
        match (prob, L) {
            (Some(p), 1) => self.frame_impl::<K, C, M, true>(modes, width, frame, mask, Some(p)),
            (None, 1) => self.frame_impl::<K, C, M, false>(modes, width, frame, mask, None),
            (Some(p), _) => {
                self.frame_tiles::<K, C, M, L, true>(modes, width, frame, mask, Some(p))
            }
            (None, _) => self.frame_tiles::<K, C, M, L, false>(modes, width, frame, mask, None),
        }
    }

    /// [`Kernel::frame`] over tiles of `L > 1` pixels: a full tile through the lane kernel, the
    /// pixels of a row's last, partial tile one by one.
    #[allow(clippy::needless_range_loop)] // l indexes the lanes of several arrays
    fn frame_tiles<
        const K: usize,
        const C: usize,
        const M: usize,
        const L: usize,
        const PROB: bool,
    >(
        &self,
        modes: &mut [u16],
        width: u16,
        frame: &YuyvFrame<'_>,
        mask: &mut MaskMut<'_>,
        mut prob: Option<&mut MaskMut<'_>>,
    ) -> FrameStats {
        let mut stats = FrameStats::default();
        let w = width as usize;
        let (lanes, _) = modes.as_chunks_mut::<L>();
        let (fields, _) = lanes.as_chunks_mut::<M>();
        let (tiles, _) = fields.as_chunks_mut::<K>();
        let mut no_prob = [0u8; L];
        for (y, row_tiles) in tiles.chunks_exact_mut(w.div_ceil(L)).enumerate() {
            let y = y as u16;
            let (Some(src), Some(dst)) = (frame.row(y), mask.row_mut(y)) else {
                break;
            };
            let mut prow = prob.as_deref_mut().and_then(|p| p.row_mut(y));
            let (pairs, _) = src.as_chunks::<2>(); // [Y, U] or [Y, V] per pixel
            for (t, tile) in row_tiles.iter_mut().enumerate() {
                let x0 = t * L;
                let full = (
                    pairs
                        .get(x0..x0 + L)
                        .and_then(|p| <&[[u8; 2]; L]>::try_from(p).ok()),
                    dst.get_mut(x0..x0 + L)
                        .and_then(|d| <&mut [u8; L]>::try_from(d).ok()),
                );
                if let (Some(px), Some(out)) = full {
                    let mut x = [[0u32; L]; C];
                    for l in 0..L {
                        x[0][l] = (px[l][0] as u32) << 8;
                        if let Some(u) = x.get_mut(1) {
                            u[l] = (px[l & !1][1] as u32) << 8;
                        }
                        if let Some(v) = x.get_mut(2) {
                            v[l] = (px[l | 1][1] as u32) << 8;
                        }
                    }
                    let pout = prow
                        .as_deref_mut()
                        .and_then(|r| r.get_mut(x0..x0 + L))
                        .and_then(|r| <&mut [u8; L]>::try_from(r).ok())
                        .unwrap_or(&mut no_prob);
                    // modes that no lane of the tile uses are skipped (`tile_prefix`)
                    let used = tile
                        .iter()
                        .take_while(|m| m[0].iter().any(|&w| w != 0))
                        .count();
                    let done = match used + 1 {
                        1 | 2 => self.tile_single::<K, C, M, L, PROB>(tile, &x, out, pout),
                        3 => self
                            .tile_pair::<K, C, M, L, PROB>(tile, &x, out, pout)
                            .or_else(|| {
                                self.tile_prefix::<3, K, C, M, L, PROB>(tile, &x, out, pout)
                            }),
                        4 => self.tile_prefix::<4, K, C, M, L, PROB>(tile, &x, out, pout),
                        _ => None,
                    };
                    if done.is_none() {
                        self.tile::<K, C, M, L, PROB>(tile, &x, out, pout);
                    }
                    continue;
                }
                // the partial tile at the end of the row
                for l in 0..L.min(w.saturating_sub(x0)) {
                    let xi = x0 + l;
                    let (Some(&[yv, _]), Some(&[_, u]), Some(&[_, v])) =
                        (pairs.get(xi), pairs.get(xi & !1), pairs.get(xi | 1))
                    else {
                        break;
                    };
                    let mut px = lanes::gather(tile, l);
                    let (m, p) = self.pixel::<K, C, M, PROB>(&mut px, &feature::<C>(yv, u, v));
                    lanes::scatter(tile, l, &px);
                    if let Some(d) = dst.get_mut(xi) {
                        *d = m;
                    }
                    if let Some(d) = prow.as_deref_mut().and_then(|r| r.get_mut(xi)) {
                        *d = p;
                    }
                }
            }
            stats.foreground += dst.iter().filter(|&&l| l == MASK_FOREGROUND).count() as u32;
            if self.detect_shadows {
                stats.shadow += dst.iter().filter(|&&l| l == MASK_SHADOW).count() as u32;
            }
        }
        stats
    }

    fn frame_impl<const K: usize, const C: usize, const M: usize, const PROB: bool>(
        &self,
        modes: &mut [u16],
        width: u16,
        frame: &YuyvFrame<'_>,
        mask: &mut MaskMut<'_>,
        mut prob: Option<&mut MaskMut<'_>>,
    ) -> FrameStats {
        let mut stats = FrameStats::default();
        let (modes, _) = modes.as_chunks_mut::<M>();
        let w = width as usize;
        let mut dummy = [0u8; 2];
        for (y, model_row) in modes.chunks_exact_mut(w * K).enumerate() {
            let y = y as u16;
            let (Some(src), Some(dst)) = (frame.row(y), mask.row_mut(y)) else {
                break;
            };
            let mut prow = prob.as_deref_mut().and_then(|p| p.row_mut(y));
            for (pi, ((px2, src4), dst2)) in model_row
                .chunks_exact_mut(2 * K)
                .zip(src.chunks_exact(4))
                .zip(dst.chunks_exact_mut(2))
                .enumerate()
            {
                let (pa, pb) = px2.split_at_mut(K);
                let (Ok(pa), Ok(pb)) = (
                    <&mut [[u16; M]; K]>::try_from(pa),
                    <&mut [[u16; M]; K]>::try_from(pb),
                ) else {
                    break;
                };
                let (y0, u, y1, v) = (src4[0], src4[1], src4[2], src4[3]);
                let (l0, p0) = self.pixel::<K, C, M, PROB>(pa, &feature::<C>(y0, u, v));
                let (l1, p1) = self.pixel::<K, C, M, PROB>(pb, &feature::<C>(y1, u, v));
                dst2[0] = l0;
                dst2[1] = l1;
                if PROB {
                    let out = prow
                        .as_deref_mut()
                        .and_then(|r| r.get_mut(2 * pi..2 * pi + 2))
                        .unwrap_or(&mut dummy);
                    out[0] = p0;
                    out[1] = p1;
                }
            }
            // counted per row afterwards: a vectorisable pass instead of work per pixel
            stats.foreground += dst.iter().filter(|&&l| l == MASK_FOREGROUND).count() as u32;
            if self.detect_shadows {
                stats.shadow += dst.iter().filter(|&&l| l == MASK_SHADOW).count() as u32;
            }
        }
        stats
    }

    /// One pixel: update its modes in place, return (mask value, foreground probability).
    ///
    /// The modes are sorted by weight and the decay `π ← π − απ − αc_T` keeps that order, so
    /// only the owner (which gains α) can move up, and the pruned modes are a suffix: no
    /// compaction is needed.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // k indexes modes and is compared with the owner
    fn pixel<const K: usize, const C: usize, const M: usize, const PROB: bool>(
        &self,
        modes: &mut [[u16; M]; K],
        x: &[u32; C],
    ) -> (u8, u8) {
        // Fast path, bit-identical to the general one below: a pixel with one mode of weight
        // 65535 that owns it (most pixels of a static scene). Its weight after the update is
        // the frame's constant `single_weight`, its ρ the frame's `single_rho`.
        if modes[0][0] == 65535 && (K == 1 || modes.get(1).is_some_and(|m| m[0] == 0)) {
            let m = &mut modes[0];
            let var = m[1] as u32;
            let mut d2_q8: u32 = 0;
            for c in 0..C {
                let a = (x[c] as i32 - m[2 + c] as i32).unsigned_abs() >> 4;
                d2_q8 += a * a;
            }
            let d2_q12 = d2_q8 << 4;
            if d2_q12 < self.fx.tg_q4 * var {
                let background = d2_q12 < self.fx.tb_q4 * var;
                let rho = self.single_rho;
                for c in 0..C {
                    let mu = m[2 + c] as i64;
                    m[2 + c] = (mu + ((rho * (x[c] as i64 - mu) + 32768) >> 16)) as u16;
                }
                let v = var as i64;
                let nv = v + ((rho * (d2_q8 as i64 - v) + 32768) >> 16);
                m[1] = nv
                    .max(self.fx.var_min_q8 as i64)
                    .min(self.fx.var_max_q8 as i64) as u16;
                m[0] = self.single_weight;
                let prob = if PROB {
                    let m_q4 = d2_q12 / var.max(1);
                    self.lut
                        .get((m_q4 >> 2).min(255) as usize)
                        .copied()
                        .unwrap_or(255)
                } else {
                    0
                };
                if background {
                    return (MASK_BACKGROUND, prob);
                }
                if self.detect_shadows && self.is_shadow::<K, C, M>(modes, 1, x) {
                    return (MASK_SHADOW, prob);
                }
                return (MASK_FOREGROUND, prob);
            }
        }
        self.general::<K, C, M, PROB>(modes, x)
    }

    /// The general update of one pixel (any number of modes, any owner or none).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // k indexes modes and is compared with the owner
    fn general<const K: usize, const C: usize, const M: usize, const PROB: bool>(
        &self,
        modes: &mut [[u16; M]; K],
        x: &[u32; C],
    ) -> (u8, u8) {
        let alpha = self.alpha_q16;
        let prune = self.prune_q16;
        let decay = |w: u32| w - ((w * alpha + 32768) >> 16);
        // pass 1: the owner (first mode within T_g), the background test over the modes before
        // it (cumulative updated weight below 1 − c_f), and the number of modes in use
        let mut owner = K;
        let mut background = false;
        let mut cum: u32 = 0;
        let mut best_m_q4 = u32::MAX;
        let mut n = K;
        let mut d2_owner: u32 = 0;
        for k in 0..K {
            let w = modes[k][0] as u32;
            if w == 0 {
                n = k;
                break;
            }
            if owner == K {
                let var = modes[k][1] as u32;
                let mut d2_q8: u32 = 0;
                for c in 0..C {
                    let a = (x[c] as i32 - modes[k][2 + c] as i32).unsigned_abs() >> 4;
                    d2_q8 += a * a;
                }
                let d2_q12 = d2_q8 << 4;
                if cum < self.fx.tb_weight_q16 {
                    background |= d2_q12 < self.fx.tb_q4 * var;
                    if PROB {
                        best_m_q4 = best_m_q4.min(d2_q12 / var.max(1));
                    }
                }
                if d2_q12 < self.fx.tg_q4 * var {
                    owner = k;
                    d2_owner = d2_q8;
                }
                cum += (decay(w) + if owner == k { alpha } else { 0 }).saturating_sub(prune);
            }
        }
        // pass 2: weights; the owner also moves its mean and variance
        let mut total: u32 = 0;
        for (k, m) in modes.iter_mut().enumerate().take(n) {
            let mut w = decay(m[0] as u32).saturating_sub(prune);
            if k == owner {
                w = owner_weight(m[0] as u32, alpha, prune);
                let rho = rho_q16(alpha, w) as i64;
                for c in 0..C {
                    let mu = m[2 + c] as i64;
                    // |ρ(x − μ)| ≤ |x − μ|: the mean stays between μ and x, inside u16
                    m[2 + c] = (mu + ((rho * (x[c] as i64 - mu) + 32768) >> 16)) as u16;
                }
                let var = m[1] as i64;
                let nv = var + ((rho * (d2_owner as i64 - var) + 32768) >> 16);
                m[1] = nv
                    .max(self.fx.var_min_q8 as i64)
                    .min(self.fx.var_max_q8 as i64) as u16;
            }
            let w = w.min(65535);
            m[0] = w as u16;
            total += w;
        }
        // prune the suffix of modes whose weight fell below α·c_T (never the owner: ≥ α)
        while n > 0 && n - 1 != owner && (modes[n - 1][0] as u32) < prune.max(1) {
            total -= modes[n - 1][0] as u32;
            modes[n - 1][0] = 0;
            n -= 1;
        }
        let mut top = owner;
        if owner == K {
            // no owner: a new mode replaces the lightest when all are used
            let slot = if n == K { K - 1 } else { n };
            if n == K {
                total -= modes[slot][0] as u32;
            } else {
                n += 1;
            }
            let w_new = if n == 1 { 65535 } else { alpha.min(65535) };
            modes[slot][0] = w_new as u16;
            modes[slot][1] = self.fx.var_init_q8;
            for c in 0..C {
                modes[slot][2 + c] = x[c] as u16;
            }
            total += w_new;
            top = slot;
        }
        // the owner (or the new mode) bubbles up to keep the modes sorted
        while top > 0 && top < K && modes[top - 1][0] < modes[top][0] {
            modes.swap(top - 1, top);
            top -= 1;
        }
        // renormalise to a sum of 65535: w · 65535/total. After an ordinary update the sum is
        // short only by the pruning terms (a few LSB per mode), where the first-order scale
        // w + w·(65535 − total)/65535 is exact to well below one LSB and needs no division.
        if total != 65535 && total > 0 {
            for m in modes.iter_mut().take(n) {
                m[0] = renormalised(m[0], total);
            }
        }
        let prob = if PROB {
            self.lut
                .get((best_m_q4 >> 2).min(255) as usize)
                .copied()
                .unwrap_or(255)
        } else {
            0
        };
        if background {
            return (MASK_BACKGROUND, prob);
        }
        if self.detect_shadows && self.is_shadow::<K, C, M>(modes, n, x) {
            return (MASK_SHADOW, prob);
        }
        (MASK_FOREGROUND, prob)
    }

    /// OpenCV's shadow test in YUV: the pixel is a darkening `a·μ` (chroma centred on 128) of a
    /// background mode with τ ≤ a < 1, within T_b·σ²·a².
    fn is_shadow<const K: usize, const C: usize, const M: usize>(
        &self,
        modes: &[[u16; M]; K],
        n: usize,
        x: &[u32; C],
    ) -> bool {
        let mut cum: u32 = 0;
        let centre = |c: usize, v: i64| if c == 0 { v } else { v - (128 << 8) };
        for m in modes.iter().take(n) {
            if cum >= self.fx.tb_weight_q16 {
                break;
            }
            cum += m[0] as u32;
            let var = m[1] as i64;
            let (mut xm, mut mm) = (0i64, 0i64);
            for c in 0..C {
                let xv = centre(c, x[c] as i64) >> 4;
                let mv = centre(c, m[2 + c] as i64) >> 4;
                xm += xv * mv;
                mm += mv * mv;
            }
            if mm <= 0 {
                continue;
            }
            let a_q8 = (xm << 8) / mm; // brightness ratio a in Q8
            if a_q8 < self.fx.tau_q8 as i64 || a_q8 >= 256 {
                continue;
            }
            let mut dist_q8 = 0i64; // |a·μ − x|² in Q8
            for c in 0..C {
                let xv = centre(c, x[c] as i64) >> 4;
                let mv = centre(c, m[2 + c] as i64) >> 4;
                let d = ((a_q8 * mv) >> 8) - xv;
                dist_q8 += d * d;
            }
            // dist < T_b · σ² · a²
            if dist_q8 < (self.fx.tb_q4 as i64 * var * a_q8 * a_q8) >> 20 {
                return true;
            }
        }
        false
    }
}

/// ρ = α/π in Q16 (both Q16, π ≥ 1), truncated, never above 65536: one f32 division. Both
/// operands are integers below 2^24 (α·2^16 a power-of-two multiple of one), so they are exact
/// in f32, and IEEE 754 rounds the quotient correctly on every target (x86 SSE/AVX, the M4F's
/// VDIV, soft float on an FPU-less core): the same bits everywhere, within 2⁻²⁴ relative of the
/// exact quotient before the truncation; the lane kernel computes it the same way, eight lanes at
/// a time.
#[inline(always)]
fn rho_q16(alpha_q16: u32, weight_q16: u32) -> u32 {
    let r = (alpha_q16.min(65536) as f32 * 65536.0) / weight_q16.max(1) as f32;
    (r as u32).min(65536)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;

    fn frame_of(w: u16, h: u16, f: impl Fn(u16, u16) -> (u8, u8, u8)) -> std::vec::Vec<u8> {
        let mut buf = vec![0u8; 2 * w as usize * h as usize];
        for y in 0..h {
            for x in (0..w).step_by(2) {
                let (y0, u, v) = f(x, y);
                let (y1, _, _) = f(x + 1, y);
                let i = 2 * (y as usize * w as usize + x as usize);
                buf[i..i + 4].copy_from_slice(&[y0, u, y1, v]);
            }
        }
        buf
    }

    #[test]
    fn learns_a_static_scene_and_flags_a_new_object() {
        let (w, h) = (16u16, 8u16);
        let mut store = vec![0u16; HostBackground::storage_len(w, h)];
        let mut bg = HostBackground::new(&mut store, w, h, &BackgroundParams::default()).unwrap();
        let mut mask = vec![0u8; w as usize * h as usize];
        let mut prob = vec![0u8; w as usize * h as usize];
        let scene = frame_of(w, h, |x, y| ((40 + 5 * x + 3 * y) as u8, 120, 130));
        for _ in 0..50 {
            let f = YuyvFrame::packed(&scene, w, h).unwrap();
            let mut m = MaskMut::new(&mut mask, w, h, w as usize).unwrap();
            bg.update(&f, &mut m, None).unwrap();
        }
        assert!(mask.iter().all(|&v| v == 0), "static scene is background");
        let (wt, var, mean) = bg.modes_at(3, 2).next().unwrap();
        assert!(wt > 0.99 && (4.0..=15.0).contains(&var), "{wt} {var}");
        assert!((mean[0] - 61.0).abs() < 0.01, "{mean:?}");
        let obj = frame_of(w, h, |x, y| {
            if (4..8).contains(&x) && (2..6).contains(&y) {
                (220, 90, 170)
            } else {
                ((40 + 5 * x + 3 * y) as u8, 120, 130)
            }
        });
        let f = YuyvFrame::packed(&obj, w, h).unwrap();
        let mut m = MaskMut::new(&mut mask, w, h, w as usize).unwrap();
        let mut p = MaskMut::new(&mut prob, w, h, w as usize).unwrap();
        let s = bg.update(&f, &mut m, Some(&mut p)).unwrap();
        assert_eq!(s.foreground, 16);
        assert_eq!(mask[2 * 16 + 5], 255);
        assert_eq!(prob[2 * 16 + 5], 255);
        assert!(
            prob[0] < 128,
            "background pixel has low foreground probability"
        );
    }

    #[test]
    fn weights_stay_sorted_and_normalised() {
        let (w, h) = (2u16, 1u16);
        let mut store = vec![0u16; HostBackground::storage_len(w, h)];
        let mut bg = HostBackground::new(&mut store, w, h, &BackgroundParams::default()).unwrap();
        let mut mask = [0u8; 2];
        for i in 0..400u32 {
            let luma = [30u8, 90, 150, 210][(i % 7 % 4) as usize];
            let fr = [luma, 128, luma, 128];
            let f = YuyvFrame::packed(&fr, w, h).unwrap();
            let mut m = MaskMut::new(&mut mask, w, h, 2).unwrap();
            bg.update(&f, &mut m, None).unwrap();
            let ws: std::vec::Vec<f32> = bg.modes_at(0, 0).map(|m| m.0).collect();
            assert!(ws.windows(2).all(|p| p[0] >= p[1]), "{ws:?}");
            let s: f32 = ws.iter().sum();
            assert!((s - 1.0).abs() < 1e-3, "sum {s}");
            assert!(ws.len() <= 5);
        }
    }

    #[test]
    fn rho_is_the_truncated_quotient() {
        for alpha in [1u32, 7, 131, 655, 4096, 32768, 65536] {
            for w in (1..=65535 + alpha).step_by(13) {
                let exact = alpha as u64 * 65536 / w as u64; // floor
                let got = rho_q16(alpha, w) as u64;
                // the f32 quotient is within 2^-24 relative (2^-8 absolute here) of the exact
                // one, so its truncation is the floor or, just below an integer, one above it
                let e = exact.min(65536);
                assert!(
                    got == e || (got == e + 1 && got <= 65536),
                    "α {alpha} π {w}: {got} vs {exact}"
                );
            }
        }
        assert_eq!(
            rho_q16(131, 0),
            65536,
            "π = 0 is read as 1, no division by zero"
        );
    }

    #[test]
    fn bad_sizes_and_parameters_are_errors() {
        let mut store = vec![0u16; 10];
        assert!(matches!(
            BoardBackground::new(&mut store, 4, 4, &BackgroundParams::default()),
            Err(BackgroundError::StorageTooSmall { needed: 96, .. })
        ));
        let mut store = vec![0u16; BoardBackground::storage_len(4, 4)];
        let mut p = BackgroundParams {
            var_min: 80.0,
            ..Default::default()
        };
        assert_eq!(
            BoardBackground::new(&mut store, 4, 4, &p).err(),
            Some(BackgroundError::BadParameter("var_max"))
        );
        p = BackgroundParams {
            learning_rate: Some(f32::NAN),
            ..Default::default()
        };
        assert_eq!(
            BoardBackground::new(&mut store, 4, 4, &p).err(),
            Some(BackgroundError::BadParameter("learning_rate"))
        );
        let mut bg = BoardBackground::new(&mut store, 4, 4, &BackgroundParams::default()).unwrap();
        let fr = [0u8; 2 * 4 * 2];
        let f = YuyvFrame::packed(&fr, 4, 2).unwrap();
        let mut mask = [0u8; 16];
        let mut m = MaskMut::new(&mut mask, 4, 4, 4).unwrap();
        assert!(matches!(
            bg.update(&f, &mut m, None),
            Err(BackgroundError::SizeMismatch(_))
        ));
    }

    #[test]
    fn all_foreground_and_empty_frames_are_defined() {
        let (w, h) = (4u16, 2u16);
        let mut store = vec![0u16; BoardBackground::storage_len(w, h)];
        let mut bg = BoardBackground::new(&mut store, w, h, &BackgroundParams::default()).unwrap();
        let mut mask = [0u8; 8];
        // first frame: everything is new, hence foreground; then a constant frame is learnt
        for (i, luma) in [0u8, 255, 255, 255].into_iter().enumerate() {
            let fr = [luma; 16];
            let f = YuyvFrame::packed(&fr, w, h).unwrap();
            let mut m = MaskMut::new(&mut mask, w, h, 4).unwrap();
            let s = bg.update(&f, &mut m, None).unwrap();
            if i == 1 {
                assert_eq!(s.foreground, 8);
            }
        }
        assert!(mask.iter().all(|&v| v == 0));
    }

    #[test]
    fn shadows_are_marked_when_asked() {
        let (w, h) = (4u16, 2u16);
        let p = BackgroundParams {
            detect_shadows: true,
            ..Default::default()
        };
        let mut store = vec![0u16; HostBackground::storage_len(w, h)];
        let mut bg = HostBackground::new(&mut store, w, h, &p).unwrap();
        let mut mask = [0u8; 8];
        let lit = [
            160u8, 150, 160, 100, 160, 150, 160, 100, 160, 150, 160, 100, 160, 150, 160, 100,
        ];
        for _ in 0..30 {
            let f = YuyvFrame::packed(&lit, w, h).unwrap();
            let mut m = MaskMut::new(&mut mask, w, h, 4).unwrap();
            bg.update(&f, &mut m, None).unwrap();
        }
        // darken by 0.7, chroma towards 128 by the same factor
        let d = |v: u8, c: bool| {
            if c {
                (128.0 + (v as f32 - 128.0) * 0.7) as u8
            } else {
                (v as f32 * 0.7) as u8
            }
        };
        let dark: std::vec::Vec<u8> = lit
            .iter()
            .enumerate()
            .map(|(i, &v)| d(v, i % 2 == 1))
            .collect();
        let f = YuyvFrame::packed(&dark, w, h).unwrap();
        let mut m = MaskMut::new(&mut mask, w, h, 4).unwrap();
        let s = bg.update(&f, &mut m, None).unwrap();
        assert_eq!((s.shadow, s.foreground), (8, 0), "{mask:?}");
    }

    /// The fast path gives exactly what the general update gives, on plausible and on garbage
    /// states.
    fn fast_path_equals_general<const K: usize, const C: usize, const M: usize>(seed: u64) {
        use rand_core::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg32::seed_from_u64(seed);
        let lut = chi2_cdf_lut(C);
        let mut fast = 0usize;
        for trial in 0..20000u32 {
            let p = BackgroundParams {
                detect_shadows: trial % 2 == 0,
                background_ratio: if trial % 97 == 0 { 1e-7 } else { 0.9 },
                ..Default::default()
            };
            let fx = p.fixed().unwrap();
            let alpha = [131u32, 655, 4096, 16384, 40000, 65536][(trial % 6) as usize];
            let k = Kernel::new(fx, alpha, p.detect_shadows, &lut);
            let mut modes = [[0u16; M]; K];
            let n = 1 + rng.next_u32() as usize % K;
            for (j, m) in modes.iter_mut().enumerate().take(n) {
                for (f, v) in m.iter_mut().enumerate() {
                    *v = rng.next_u32() as u16;
                    if f == 0 && rng.next_u32() % 3 != 0 {
                        // plausible: a heavy first mode, light others
                        *v = if j == 0 {
                            65535 - (rng.next_u32() % 2000) as u16
                        } else {
                            1 + (rng.next_u32() % 3000) as u16
                        };
                    }
                }
            }
            if n == 1 && rng.next_u32() % 2 == 0 {
                modes[0][0] = 65535;
            }
            let mut x = [0u32; C];
            for (c, v) in x.iter_mut().enumerate() {
                let near = modes[0][2 + c] as i32 + (rng.next_u32() % 3000) as i32 - 1500;
                *v = if rng.next_u32() % 4 == 0 {
                    rng.next_u32() % 256
                } else {
                    (near.clamp(0, 65280) >> 8) as u32
                } << 8;
            }
            let (mut a, mut b) = (modes, modes);
            let ra = k.pixel::<K, C, M, true>(&mut a, &x);
            let rb = k.general::<K, C, M, true>(&mut b, &x);
            assert_eq!((ra, a), (rb, b), "trial {trial}: {modes:?} x {x:?}");
            if modes[0][0] == 65535 && modes.get(1).is_none_or(|m| m[0] == 0) {
                fast += 1;
            }
        }
        assert!(fast > 1000, "fast-path cases {fast}");
    }

    /// A random pixel state: plausible (a heavy first mode, light others) or garbage.
    fn random_modes<const K: usize, const M: usize>(
        rng: &mut impl rand_core::Rng,
    ) -> [[u16; M]; K] {
        let mut modes = [[0u16; M]; K];
        let n = rng.next_u32() as usize % (K + 1);
        let garbage = rng.next_u32().is_multiple_of(5);
        for (j, m) in modes.iter_mut().enumerate() {
            if j >= n && !garbage {
                break;
            }
            for (f, v) in m.iter_mut().enumerate() {
                *v = rng.next_u32() as u16;
                if f == 0 && !garbage {
                    *v = if j == 0 {
                        65535 - (rng.next_u32() % 3000) as u16
                    } else {
                        1 + (rng.next_u32() % 4000) as u16
                    };
                }
                if f == 1 && !garbage {
                    *v = 1024 + (rng.next_u32() % 18000) as u16;
                }
            }
        }
        if n == 1 && rng.next_u32().is_multiple_of(2) {
            modes[0][0] = 65535;
        }
        modes
    }

    /// One way of updating a tile (the lane kernel or one of its views).
    type TileRun<const K: usize, const C: usize, const M: usize, const L: usize> =
        fn(
            &Kernel<'_>,
            &mut [[[u16; L]; M]; K],
            &[[u32; L]; C],
            &mut [u8; L],
            &mut [u8; L],
        ) -> Option<u32>;

    /// The lane kernel (all modes, and every prefix view it can take) gives, lane by lane,
    /// what the per-pixel update gives, on plausible and on garbage states.
    fn lanes_equal_per_pixel<const K: usize, const C: usize, const M: usize>(seed: u64) {
        use rand_core::{Rng, SeedableRng};
        const L: usize = 8;
        let mut rng = rand_pcg::Pcg32::seed_from_u64(seed);
        let lut = chi2_cdf_lut(C);
        let mut rare = 0u32;
        let mut ran = [0u32; 6];
        for trial in 0..3000u32 {
            let p = BackgroundParams {
                detect_shadows: trial % 2 == 0,
                background_ratio: if trial % 97 == 0 { 1e-7 } else { 0.9 },
                var_threshold_gen: if trial % 5 == 0 { 1000.0 } else { 9.0 },
                ..Default::default()
            };
            let fx = p.fixed().unwrap();
            let alpha = [131u32, 655, 4096, 16384, 40000, 65536][(trial % 6) as usize];
            let k = Kernel::new(fx, alpha, p.detect_shadows, &lut);
            // a tile whose lanes use at most `cap` modes, so that prefix views apply too
            let cap = 1 + rng.next_u32() as usize % K;
            let mut px = [[[0u16; M]; K]; L];
            let mut x = [[0u32; L]; C];
            for l in 0..L {
                px[l] = random_modes::<K, M>(&mut rng);
                if trial % 3 == 0 {
                    for m in px[l].iter_mut().skip(cap) {
                        m[0] = 0;
                    }
                }
                // a calm tile: a heavy mode 0 that owns every pixel, a fading mode 1 or none
                let calm = trial % 4 == 1;
                if calm {
                    // weights summing to about one, as the update leaves them
                    px[l] = [[0u16; M]; K];
                    let w1 = if K > 1 && rng.next_u32().is_multiple_of(2) {
                        1 + (rng.next_u32() % 3000) as u16
                    } else {
                        0
                    };
                    px[l][0][0] = 65535 - w1 - (rng.next_u32() % 100) as u16;
                    if w1 > 0 {
                        px[l][1] = [w1; M];
                        px[l][1][1] = 1024 + (rng.next_u32() % 8000) as u16;
                    }
                    px[l][0][1] = 2048 + (rng.next_u32() % 8000) as u16;
                    for c in 0..C {
                        px[l][0][2 + c] = (rng.next_u32() % 65280) as u16;
                    }
                }
                for c in 0..C {
                    let spread = if calm { 600 } else { 3000 };
                    let near = px[l][0][2 + c] as i32 + (rng.next_u32() % spread) as i32
                        - spread as i32 / 2;
                    x[c][l] = if !calm && rng.next_u32() % 4 == 0 {
                        rng.next_u32() % 256
                    } else {
                        (near.clamp(0, 65280) >> 8) as u32
                    } << 8;
                }
            }
            let mut tile = [[[0u16; L]; M]; K];
            for l in 0..L {
                for kk in 0..K {
                    for f in 0..M {
                        tile[kk][f][l] = px[l][kk][f];
                    }
                }
            }
            let mut expect = px;
            let mut expect_out = [(0u8, 0u8); L];
            for l in 0..L {
                let mut xl = [0u32; C];
                for c in 0..C {
                    xl[c] = x[c][l];
                }
                expect_out[l] = k.general::<K, C, M, true>(&mut expect[l], &xl);
            }
            let views: [TileRun<K, C, M, L>; 6] = [
                |k, t, x, m, p| Some(k.tile::<K, C, M, L, true>(t, x, m, p)),
                |k, t, x, m, p| k.tile_single::<K, C, M, L, true>(t, x, m, p),
                |k, t, x, m, p| k.tile_prefix::<2, K, C, M, L, true>(t, x, m, p),
                |k, t, x, m, p| k.tile_pair::<K, C, M, L, true>(t, x, m, p),
                |k, t, x, m, p| k.tile_prefix::<3, K, C, M, L, true>(t, x, m, p),
                |k, t, x, m, p| k.tile_prefix::<4, K, C, M, L, true>(t, x, m, p),
            ];
            let max_n = (0..L)
                .map(|l| px[l].iter().take_while(|m| m[0] != 0).count())
                .max()
                .unwrap_or(0);
            let garbage = (0..L).any(|l| px[l].iter().skip_while(|m| m[0] != 0).any(|m| m[0] != 0));
            for (v, run) in views.iter().enumerate() {
                // a view of J modes (v ≥ 1) applies when every lane uses fewer than J
                let j = [K, 2, 2, 3, 3, 4][v];
                if v > 0 && (max_n >= j || garbage) {
                    continue;
                }
                let mut t = tile;
                let (mut m, mut pr) = ([0u8; L], [0u8; L]);
                let Some(r) = run(&k, &mut t, &x, &mut m, &mut pr) else {
                    continue;
                };
                rare += r;
                ran[v] += 1;
                for l in 0..L {
                    let mut got = [[0u16; M]; K];
                    for kk in 0..K {
                        for f in 0..M {
                            got[kk][f] = t[kk][f][l];
                        }
                    }
                    assert_eq!(
                        ((m[l], pr[l]), got),
                        (expect_out[l], expect[l]),
                        "trial {trial} view {v} lane {l}: {:?} x {:?}",
                        px[l],
                        (0..C).map(|c| x[c][l]).collect::<std::vec::Vec<_>>()
                    );
                }
            }
        }
        assert!(rare > 0, "the per-pixel fallback was exercised");
        // every view that exists for this K ran on some tiles
        for (v, &r) in ran.iter().enumerate() {
            let j = [K, 2, 2, 3, 3, 4][v];
            assert!(j > K || r > 50, "view {v} ran on {r} tiles");
        }
    }

    #[test]
    fn lane_kernel_is_the_per_pixel_update() {
        lanes_equal_per_pixel::<5, 3, 5>(21);
        lanes_equal_per_pixel::<2, 1, 3>(22);
        lanes_equal_per_pixel::<3, 3, 5>(23);
        lanes_equal_per_pixel::<1, 1, 3>(24);
    }

    /// Whole models: tiles of 8 pixels (the lane kernel, partial tiles at the end of rows)
    /// and pixel by pixel give the same masks, probabilities and modes on a changing scene.
    #[test]
    fn tiled_model_equals_pixel_model() {
        for (w, h, shadows) in [(64u16, 6u16, false), (44, 5, true), (6, 3, false)] {
            let p = BackgroundParams {
                detect_shadows: shadows,
                ..Default::default()
            };
            let mut sa = vec![0u16; BackgroundModel::<5, 3, 8>::storage_len(w, h)];
            let mut sb = vec![0u16; BackgroundModel::<5, 3, 1>::storage_len(w, h)];
            let mut a = BackgroundModel::<5, 3, 8>::new(&mut sa, w, h, &p).unwrap();
            let mut b = BackgroundModel::<5, 3, 1>::new(&mut sb, w, h, &p).unwrap();
            let n = w as usize * h as usize;
            let (mut ma, mut mb, mut pa, mut pb) =
                (vec![0u8; n], vec![0u8; n], vec![0u8; n], vec![0u8; n]);
            for t in 0..160u32 {
                // a textured background, a moving bright box, flicker on some pixels
                let f = frame_of(w, h, |x, y| {
                    let (x, y) = (x as u32, y as u32);
                    let inside = (x + 40 - (t % 40)) % 40 < 6 && y % 4 != 0;
                    let flicker = (x * 7 + y * 3) % 5 == 0 && (t / 3) % 2 == 0;
                    let base = (50 + 3 * x + 11 * y + if flicker { 60 } else { 0 }) as u8;
                    if inside {
                        (230, 60, 200)
                    } else {
                        (base, 120 + (y as u8), 128)
                    }
                });
                let fr = YuyvFrame::packed(&f, w, h).unwrap();
                let with_prob = t % 3 == 0;
                let mut m = MaskMut::new(&mut ma, w, h, w as usize).unwrap();
                let mut pm = MaskMut::new(&mut pa, w, h, w as usize).unwrap();
                let ra = a
                    .update(&fr, &mut m, if with_prob { Some(&mut pm) } else { None })
                    .unwrap();
                let mut m = MaskMut::new(&mut mb, w, h, w as usize).unwrap();
                let mut pm = MaskMut::new(&mut pb, w, h, w as usize).unwrap();
                let rb = b
                    .update(&fr, &mut m, if with_prob { Some(&mut pm) } else { None })
                    .unwrap();
                assert_eq!((ra, &ma, &pa), (rb, &mb, &pb), "{w}x{h} frame {t}");
            }
            for y in 0..h {
                for x in 0..w {
                    let ea: std::vec::Vec<_> = a.modes_at(x, y).collect();
                    let eb: std::vec::Vec<_> = b.modes_at(x, y).collect();
                    assert_eq!(ea, eb, "{w}x{h} pixel {x},{y}");
                }
            }
            assert!(a.modes_at(0, 0).count() >= 1 && a.modes_at(w, 0).count() == 0);
        }
    }

    #[test]
    fn fast_path_is_the_general_update() {
        fast_path_equals_general::<2, 1, 3>(11);
        fast_path_equals_general::<5, 3, 5>(12);
        fast_path_equals_general::<3, 3, 5>(13);
        fast_path_equals_general::<1, 1, 3>(14);
    }
}
