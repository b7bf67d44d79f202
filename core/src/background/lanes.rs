//! The lane kernel: the `L` pixels of a tile updated together.
//!
//! [`Kernel::lane`] is one pixel's whole update written without branches (every choice a
//! select, the two products that exceed 32 bits split exactly into 32-bit halves), so a loop of
//! it over the lanes of a tile has a straight-line body that the compiler turns into SIMD code
//! (AVX2 / AVX-512 with the native host build): a pixel with five modes costs what its tile's
//! other pixels cost, with no branch on the number of modes, the owner or the sort order.
//! [`Kernel::tile_single`] does the same for the per-pixel fast path on tiles whose pixels use
//! at most one mode, [`Kernel::tile_pair`] for tiles of two-mode pixels owned by their first
//! mode, and [`Kernel::tile_prefix`] runs the update on only as many modes as a tile's pixels
//! use, plus one.
//!
//! Guarantee: after any of them every lane holds exactly the state, mask value and probability
//! that the per-pixel update [`Kernel::pixel`] gives for that pixel, on any stored state (tests
//! compare them on plausible and on garbage states). A lane that would need the per-pixel
//! update's one integer division — the renormalisation of a weight sum more than 256 LSB away
//! from one — or that leaves the fast path is recomputed by the per-pixel update from its state
//! before the tile's update. Shadows are tested lane by
//! lane on foreground lanes; the probability image's divisions are lane by lane.

use super::{
    Fixed, Kernel, MASK_BACKGROUND, MASK_FOREGROUND, MASK_SHADOW, first_order_scale, rho_q16,
};

/// What [`Kernel::lane`] gives for one pixel.
struct Lane<const K: usize, const M: usize> {
    /// The updated modes.
    modes: [[u16; M]; K],
    /// Within `T_b` of a background mode.
    background: bool,
    /// The renormalisation needs the per-pixel update's division: `modes` is not valid, the
    /// caller redoes the pixel with [`Kernel::general`].
    rare: bool,
    /// Modes in use after the update.
    n: u32,
    /// The squared Mahalanobis distance (Q4) to the nearest background mode (with `PROB`).
    best_m_q4: u32,
}

/// `(ρ·d + 2^15) >> 16` (floor) for `ρ ≤ 2^16` and `|d| < 2^26`, exactly as in 64 bits but in
/// 32-bit lanes: `d = dh·2^16 + dl` makes `ρ·dh` exact and `(ρ·dl + 2^15) >> 16` fit in 32 bits;
/// a negative `d` is `−((ρ·|d| + 2^15 − 1) >> 16)` (|d| < 2^16 there: a mean difference, or a
/// variance above the squared distance). The result is exact when it fits i32, which the
/// callers' ranges give (a mean step below 2^16, a variance step below 2^26).
#[inline(always)]
fn scale_q16(rho: u32, d: i32) -> i32 {
    let a = d.unsigned_abs();
    let (dh, dl) = (a >> 16, a & 0xFFFF);
    let pos = (rho.wrapping_mul(dh)).wrapping_add((rho * dl + 32768) >> 16);
    let neg = rho.wrapping_mul(a).wrapping_add(32767) >> 16;
    if d >= 0 {
        pos as i32
    } else {
        (neg as i32).wrapping_neg()
    }
}

/// Lane `l` of a tile (or of a view of its first `J` modes) as one pixel's modes.
#[inline(always)]
pub(super) fn gather<const J: usize, const M: usize, const L: usize>(
    tile: &[[[u16; L]; M]; J],
    l: usize,
) -> [[u16; M]; J] {
    // l < L at every caller (a lane index)
    core::array::from_fn(|k| core::array::from_fn(|f| tile[k][f][l]))
}

/// Writes one pixel's modes back into lane `l` of a tile.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // k, f index both arrays
pub(super) fn scatter<const J: usize, const M: usize, const L: usize>(
    tile: &mut [[[u16; L]; M]; J],
    l: usize,
    px: &[[u16; M]; J],
) {
    for k in 0..J {
        for f in 0..M {
            tile[k][f][l] = px[k][f];
        }
    }
}

/// Lane `l`'s feature.
#[inline(always)]
fn feature_of<const C: usize, const L: usize>(x: &[[u32; L]; C], l: usize) -> [u32; C] {
    core::array::from_fn(|c| x[c][l])
}

/// The owner's mean channel moved by ρ towards the feature `x` (both Q8).
#[inline(always)]
fn moved_mean(rho: u32, mean: u32, x: u32) -> u32 {
    (mean as i32 + scale_q16(rho, x as i32 - mean as i32)) as u16 as u32
}

/// The owner's variance moved by ρ towards the squared distance `d2_q8`, clamped.
#[inline(always)]
fn moved_var(fx: &Fixed, rho: u32, var: u32, d2_q8: u32) -> u32 {
    let nv = var as i32 + scale_q16(rho, d2_q8 as i32 - var as i32);
    nv.max(fx.var_min_q8 as i32).min(fx.var_max_q8 as i32) as u32
}

impl Kernel<'_> {
    /// One pixel's whole update ([`Kernel::general`]'s steps in its order) written without
    /// branches: every choice a select over all `K` modes, so that a loop of it over the lanes
    /// of a tile has a straight-line body.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // k indexes modes and is compared with the owner
    fn lane<const K: usize, const C: usize, const M: usize, const PROB: bool>(
        &self,
        modes: [[u16; M]; K],
        x: [u32; C],
    ) -> Lane<K, M> {
        let fx = self.fx;
        let alpha = self.alpha_q16;
        let prune = self.prune_q16;
        let kk = K as u32;
        let mut w = [0u32; K];
        let mut var = [0u32; K];
        let mut mean = [[0u32; C]; K];
        for k in 0..K {
            w[k] = modes[k][0] as u32;
            var[k] = modes[k][1] as u32;
            for c in 0..C {
                mean[k][c] = modes[k][2 + c] as u32;
            }
        }
        let decay = |w: u32| w - ((w * alpha + 32768) >> 16);

        // pass 1: the modes in use (a prefix ending at the first zero weight), the owner (the
        // first within T_g), the background test over the modes up to the owner while their
        // cumulative updated weight is below 1 − c_f
        let mut owner = kk;
        let mut background = false;
        let mut cum = 0u32;
        let mut n = 0u32;
        let mut alive = true;
        let mut d2_owner = 0u32;
        let mut best_m_q4 = u32::MAX;
        for k in 0..K {
            alive &= w[k] != 0;
            n += alive as u32;
            let searching = alive & (owner == kk);
            let mut d2_q8 = 0u32;
            for c in 0..C {
                let d = x[c].abs_diff(mean[k][c]) >> 4;
                d2_q8 += d * d;
            }
            let d2_q12 = d2_q8 << 4;
            let candidate = searching & (cum < fx.tb_weight_q16);
            background |= candidate & (d2_q12 < fx.tb_q4 * var[k]);
            if PROB && candidate {
                best_m_q4 = best_m_q4.min(d2_q12 / var[k].max(1));
            }
            let own = searching & (d2_q12 < fx.tg_q4 * var[k]);
            owner = if own { k as u32 } else { owner };
            d2_owner = if own { d2_q8 } else { d2_owner };
            let gained = (decay(w[k]) + if own { alpha } else { 0 }).saturating_sub(prune);
            cum += if searching { gained } else { 0 };
        }

        // pass 2: every weight in use decays and is pruned, the owner gains α and moves its
        // mean and variance by ρ = α/π
        let mut total = 0u32;
        let mut owner_w = 0u32;
        for k in 0..K {
            let decayed = decay(w[k]).saturating_sub(prune);
            let is_owner = owner == k as u32;
            let nw = if is_owner { decayed + alpha } else { decayed };
            owner_w = if is_owner { nw } else { owner_w };
            let used = (k as u32) < n;
            w[k] = if used { nw.min(65535) } else { w[k] };
            total += if used { nw.min(65535) } else { 0 };
        }
        let mut o_var = 0u32;
        let mut o_mean = [0u32; C];
        for k in 0..K {
            let s = owner == k as u32;
            o_var = if s { var[k] } else { o_var };
            for c in 0..C {
                o_mean[c] = if s { mean[k][c] } else { o_mean[c] };
            }
        }
        let rho = rho_q16(alpha, owner_w);
        let mut rare = false;
        for c in 0..C {
            o_mean[c] = moved_mean(rho, o_mean[c], x[c]);
        }
        o_var = moved_var(&fx, rho, o_var, d2_owner);
        for k in 0..K {
            let s = owner == k as u32;
            var[k] = if s { o_var } else { var[k] };
            for c in 0..C {
                mean[k][c] = if s { o_mean[c] } else { mean[k][c] };
            }
        }

        // prune the suffix of modes whose weight fell below α·c_T (never the owner)
        let prune_min = prune.max(1);
        for k in (0..K).rev() {
            let cut = (n == k as u32 + 1) & (owner != k as u32) & (w[k] < prune_min);
            total -= if cut { w[k] } else { 0 };
            w[k] = if cut { 0 } else { w[k] };
            n = if cut { k as u32 } else { n };
        }

        // no owner: a new mode, in the lightest slot when all K are used
        let fresh = owner == kk;
        let full = n == kk;
        let slot = if full { kk - 1 } else { n };
        let kept = if full { total - w[K - 1] } else { total };
        let n2 = if full { n } else { n + 1 };
        let w_new = if n2 == 1 { 65535 } else { alpha.min(65535) };
        total = if fresh { kept + w_new } else { total };
        n = if fresh { n2 } else { n };
        let mut top = if fresh { slot } else { owner };
        for k in 0..K {
            let s = fresh & (top == k as u32);
            w[k] = if s { w_new } else { w[k] };
            var[k] = if s { fx.var_init_q8 as u32 } else { var[k] };
            for c in 0..C {
                mean[k][c] = if s { x[c] } else { mean[k][c] };
            }
        }

        // the owner (or the new mode) bubbles up to keep the modes sorted
        for k in (1..K).rev() {
            let s = (top == k as u32) & (w[k - 1] < w[k]);
            let (a, b) = (w[k - 1], w[k]);
            w[k - 1] = if s { b } else { a };
            w[k] = if s { a } else { b };
            let (a, b) = (var[k - 1], var[k]);
            var[k - 1] = if s { b } else { a };
            var[k] = if s { a } else { b };
            for c in 0..C {
                let (a, b) = (mean[k - 1][c], mean[k][c]);
                mean[k - 1][c] = if s { b } else { a };
                mean[k][c] = if s { a } else { b };
            }
            top = if s { k as u32 - 1 } else { top };
        }

        // renormalise to a sum of 65535 by the first-order scale (`renormalised`); a sum further
        // than 256 LSB from 65535 needs its division: a rare lane
        let needed = (total != 65535) & (total != 0);
        let d = 65535 - total as i32;
        rare |= needed & (d.unsigned_abs() > 256);
        let d = d.clamp(-256, 256);
        for k in 0..K {
            let r = first_order_scale(w[k], d);
            w[k] = if needed & ((k as u32) < n) { r } else { w[k] };
        }

        let mut out = modes;
        for k in 0..K {
            out[k][0] = w[k] as u16;
            out[k][1] = var[k] as u16;
            for c in 0..C {
                out[k][2 + c] = mean[k][c] as u16;
            }
        }
        Lane {
            modes: out,
            background,
            rare,
            n,
            best_m_q4,
        }
    }

    /// [`Kernel::tile`] on the first `J` modes of `tile` only, when no lane uses more than
    /// `J − 1` (`n < J ≤ K`): the modes from `J` on are unused in every lane, and the update
    /// of a lane with `n < J` modes touches modes `0..=n` only and treats `n == K` (all slots
    /// used) as false, which it is — so this is the full update, at the cost of `J` modes.
    /// `None` when `J > K`.
    #[inline(always)]
    pub(super) fn tile_prefix<
        const J: usize,
        const K: usize,
        const C: usize,
        const M: usize,
        const L: usize,
        const PROB: bool,
    >(
        &self,
        tile: &mut [[[u16; L]; M]; K],
        x: &[[u32; L]; C],
        mask: &mut [u8; L],
        prob: &mut [u8; L],
    ) -> Option<u32> {
        let view = tile.first_chunk_mut::<J>()?;
        Some(self.tile::<J, C, M, L, PROB>(view, x, mask, prob))
    }

    /// A tile in which no lane uses more than one mode: the per-pixel update's fast path (a
    /// single mode of weight 65535 that owns its pixel) on every lane at once, the other lanes
    /// (a lighter single mode, an empty pixel, a pixel its mode does not own) through the
    /// per-pixel update on the first two modes — the whole update there, since no lane uses a
    /// second mode (see [`Kernel::tile_prefix`]). `None` when `K < 2`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // l indexes several parallel arrays
    pub(super) fn tile_single<
        const K: usize,
        const C: usize,
        const M: usize,
        const L: usize,
        const PROB: bool,
    >(
        &self,
        tile: &mut [[[u16; L]; M]; K],
        x: &[[u32; L]; C],
        mask: &mut [u8; L],
        prob: &mut [u8; L],
    ) -> Option<u32> {
        let view = tile.first_chunk_mut::<2>()?;
        let fx = self.fx;
        let rho = self.single_rho as u32;
        let mut fast = [false; L];
        for l in 0..L {
            let var = view[0][1][l] as u32;
            let mut d2_q8 = 0u32;
            for c in 0..C {
                let d = x[c][l].abs_diff(view[0][2 + c][l] as u32) >> 4;
                d2_q8 += d * d;
            }
            let d2_q12 = d2_q8 << 4;
            let w0 = view[0][0][l];
            let ok = (w0 == 65535) & (view[1][0][l] == 0) & (d2_q12 < fx.tg_q4 * var);
            fast[l] = ok;
            for c in 0..C {
                let mu = view[0][2 + c][l];
                let moved = moved_mean(rho, mu as u32, x[c][l]) as u16;
                view[0][2 + c][l] = if ok { moved } else { mu };
            }
            let nv = moved_var(&fx, rho, var, d2_q8) as u16;
            view[0][1][l] = if ok { nv } else { var as u16 };
            view[0][0][l] = if ok { self.single_weight } else { w0 };
            mask[l] = if d2_q12 < fx.tb_q4 * var {
                MASK_BACKGROUND
            } else {
                MASK_FOREGROUND
            };
            if PROB {
                let m_q4 = d2_q12 / var.max(1);
                prob[l] = self.lut[(m_q4 >> 2).min(255) as usize];
            }
        }
        let mut slow = 0;
        for l in 0..L {
            if fast[l] && !(self.detect_shadows && mask[l] == MASK_FOREGROUND) {
                continue;
            }
            let mut px = gather(view, l);
            let xl = feature_of(x, l);
            if fast[l] {
                if self.is_shadow::<2, C, M>(&px, 1, &xl) {
                    mask[l] = MASK_SHADOW;
                }
                continue;
            }
            slow += 1;
            let (m, p) = self.pixel::<2, C, M, PROB>(&mut px, &xl);
            scatter(view, l, &px);
            mask[l] = m;
            if PROB {
                prob[l] = p;
            }
        }
        Some(slow)
    }

    /// A tile in which no lane uses more than two modes and every lane's first mode owns its
    /// pixel (the commonest busy tile: a background mode and a fading one): the per-pixel update
    /// for exactly that case on all lanes at once — the owner is mode 0, so nothing is searched,
    /// created or re-sorted; mode 1 decays and may be pruned; the two are renormalised. `None`
    /// (and the tile untouched) when a lane is not such a case or needs the renormalisation's
    /// division, or when `K < 3`; the caller then runs [`Kernel::tile_prefix`].
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // l indexes several parallel arrays
    pub(super) fn tile_pair<
        const K: usize,
        const C: usize,
        const M: usize,
        const L: usize,
        const PROB: bool,
    >(
        &self,
        tile: &mut [[[u16; L]; M]; K],
        x: &[[u32; L]; C],
        mask: &mut [u8; L],
        prob: &mut [u8; L],
    ) -> Option<u32> {
        let view = tile.first_chunk_mut::<3>()?;
        let fx = self.fx;
        let (alpha, prune) = (self.alpha_q16, self.prune_q16);
        let mut out0 = [[0u16; L]; M];
        let mut w1_out = [0u16; L];
        let mut n = [0u8; L];
        let mut all = true;
        for l in 0..L {
            let w0 = view[0][0][l] as u32;
            let w1 = view[1][0][l] as u32;
            let var = view[0][1][l] as u32;
            let mut d2_q8 = 0u32;
            for c in 0..C {
                let d = x[c][l].abs_diff(view[0][2 + c][l] as u32) >> 4;
                d2_q8 += d * d;
            }
            let d2_q12 = d2_q8 << 4;
            let owned = (w0 != 0) & (d2_q12 < fx.tg_q4 * var);
            // the owner's weight, ρ, mean and variance
            let w0n = (w0 - ((w0 * alpha + 32768) >> 16)).saturating_sub(prune) + alpha;
            let rho = rho_q16(alpha, w0n);
            for c in 0..C {
                out0[2 + c][l] = moved_mean(rho, view[0][2 + c][l] as u32, x[c][l]) as u16;
            }
            out0[1][l] = moved_var(&fx, rho, var, d2_q8) as u16;
            // mode 1 decays, and is pruned below α·c_T
            let w0c = w0n.min(65535);
            let w1d = ((w1 - ((w1 * alpha + 32768) >> 16)).saturating_sub(prune)).min(65535);
            let keep1 = (w1 != 0) & (w1d >= prune.max(1));
            let w1n = if keep1 { w1d } else { 0 };
            let total = w0c + w1n;
            let d = 65535 - total as i32;
            let needed = total != 65535;
            let scale = |w: u32| first_order_scale(w, d.clamp(-256, 256));
            out0[0][l] = if needed { scale(w0c) } else { w0c } as u16;
            w1_out[l] = if needed & keep1 { scale(w1n) } else { w1n } as u16;
            n[l] = 1 + keep1 as u8;
            all &= owned & (!needed | (d.unsigned_abs() <= 256));
            mask[l] = if d2_q12 < fx.tb_q4 * var {
                MASK_BACKGROUND
            } else {
                MASK_FOREGROUND
            };
            if PROB {
                prob[l] = self.lut[((d2_q12 / var.max(1)) >> 2).min(255) as usize];
            }
        }
        if !all {
            return None;
        }
        view[0] = out0;
        view[1][0] = w1_out;
        if self.detect_shadows {
            for l in 0..L {
                if mask[l] != MASK_FOREGROUND {
                    continue;
                }
                let px = gather(view, l);
                let xl = feature_of(x, l);
                if self.is_shadow::<3, C, M>(&px, n[l] as usize, &xl) {
                    mask[l] = MASK_SHADOW;
                }
            }
        }
        Some(0)
    }

    /// Updates the `L` pixels of `tile` (mode `k`, field `f`, lane `l` at `tile[k][f][l]`) with
    /// features `x[c][l]`, writes their mask values and (with `PROB`) probabilities, and returns
    /// how many lanes went through the per-pixel update.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // l indexes several parallel arrays
    pub(super) fn tile<
        const K: usize,
        const C: usize,
        const M: usize,
        const L: usize,
        const PROB: bool,
    >(
        &self,
        tile: &mut [[[u16; L]; M]; K],
        x: &[[u32; L]; C],
        mask: &mut [u8; L],
        prob: &mut [u8; L],
    ) -> u32 {
        let mut rare = [false; L];
        let mut n = [0u8; L];
        for l in 0..L {
            // written out, not `gather`: this loop must stay straight-line for the vectoriser
            let mut px = [[0u16; M]; K];
            for k in 0..K {
                for f in 0..M {
                    px[k][f] = tile[k][f][l];
                }
            }
            let mut xl = [0u32; C];
            for c in 0..C {
                xl[c] = x[c][l];
            }
            let r = self.lane::<K, C, M, PROB>(px, xl);
            // a rare lane keeps its state for the per-pixel update below
            for k in 0..K {
                for f in 0..M {
                    tile[k][f][l] = if r.rare { px[k][f] } else { r.modes[k][f] };
                }
            }
            mask[l] = if r.background {
                MASK_BACKGROUND
            } else {
                MASK_FOREGROUND
            };
            if PROB {
                prob[l] = self.lut[(r.best_m_q4 >> 2).min(255) as usize];
            }
            rare[l] = r.rare;
            n[l] = r.n as u8;
        }

        let mut rare_lanes = 0;
        let shadows = self.detect_shadows;
        for l in 0..L {
            if !(rare[l] || shadows && mask[l] == MASK_FOREGROUND) {
                continue;
            }
            let mut px = gather(tile, l);
            let xl = feature_of(x, l);
            if rare[l] {
                // the per-pixel update from the state before this update
                rare_lanes += 1;
                let (m, p) = self.general::<K, C, M, PROB>(&mut px, &xl);
                mask[l] = m;
                if PROB {
                    prob[l] = p;
                }
                scatter(tile, l, &px);
            } else if self.is_shadow::<K, C, M>(&px, n[l] as usize, &xl) {
                mask[l] = MASK_SHADOW;
            }
        }
        rare_lanes
    }
}
