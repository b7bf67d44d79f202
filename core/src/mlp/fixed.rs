//! The int16 fixed-point path of [`Mlp`]: weights `i16` with a per-layer binary point, inputs
//! Q3.12, hidden activations Q0.15, `i64` accumulators, the same pure-`f32` [`sigmoid`].
//!
//! Memory: `2·(I·H1 + H1·H2 + H2) + 4·(H1 + H2 + 1)` bytes of parameters ([`MlpQ15::BYTES`]),
//! about half of the f32 network, so the whole gesture set fits a 1 MB board.
//!
//! Guarantees:
//! - Inputs are clamped to `[-8, 8]` (the recogniser clamps standardised features to the same
//!   range for both paths). [`MlpQ15::score`] never overflows: a product of two `i16` fits
//!   `i32` and the `i64` accumulator holds 2³³ of them.
//! - **Error bound**: for every input in `[-8, 8]^I`, `|q.score(x) − f.score(x)| ≤
//!   q.bound` where `f` is the f32 network it was quantised from. [`quantize`] computes the
//!   bound by propagating, layer by layer and unit by unit, the weight and bias rounding (known
//!   exactly), the input and activation rounding (2⁻¹² and 2⁻¹⁵), the f32 rounding of the
//!   reference's dot products (`(n+1)·2⁻²⁴·Σ|w x|`), the sigmoid's Lipschitz constant ¼ and its
//!   approximation error (2·[`SIGMOID_MAX_ERROR`] per layer). It is a worst case, so it is loose;
//!   tests check it on real windows and the measured error is reported beside it.
//! - The integer arithmetic and the f32 conversions are exact or IEEE-rounded, so host and board
//!   give bit-identical fixed-point outputs as well.

use super::{Dense, Mlp, Network, SIGMOID_MAX_ERROR, sigmoid};
use core::fmt;

/// Fraction bits of the quantised inputs (Q3.12, range `[-8, 8)`).
pub const INPUT_FRAC_BITS: u32 = 12;
/// Fraction bits of the hidden activations (Q0.15).
pub const ACT_FRAC_BITS: u32 = 15;
/// Inputs are clamped to `±INPUT_RANGE` before quantisation.
pub const INPUT_RANGE: f32 = 8.0;

/// Why a network cannot be quantised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum QuantError {
    /// A weight or bias of this layer (0-based) is NaN or infinite.
    NonFinite {
        /// Layer index.
        layer: u8,
    },
    /// A weight or bias of this layer is too large for the int16 / int32 format.
    Range {
        /// Layer index.
        layer: u8,
    },
}

impl fmt::Display for QuantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            QuantError::NonFinite { layer } => write!(f, "layer {layer} has a non-finite weight"),
            QuantError::Range { layer } => {
                write!(f, "layer {layer} has a weight too large for int16")
            }
        }
    }
}

impl core::error::Error for QuantError {}

/// A quantised layer: `weight_q[i][j] / 2^weight_frac_bits` ≈ the weight from input `i` to
/// output `j` (input-major like [`Dense`]); the bias is stored in the accumulator's scale
/// `2^(weight_frac_bits + input_frac_bits)`. Products of two `i16` fit `i32`; they are summed
/// in an `i64` accumulator (one SMLAL per weight on the Cortex-M4), which no layer of fewer
/// than 2³² inputs can overflow.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseQ<const I: usize, const O: usize> {
    /// Weights, one row per input.
    pub weight_q: [[i16; O]; I],
    /// Biases in the accumulator's scale.
    pub bias_acc: [i32; O],
    /// Fraction bits of the weights.
    pub weight_frac_bits: u8,
}

impl<const I: usize, const O: usize> DenseQ<I, O> {
    /// All zero, 14 fraction bits.
    pub const ZERO: Self = DenseQ {
        weight_q: [[0; O]; I],
        bias_acc: [0; O],
        weight_frac_bits: 14,
    };

    /// Pre-activations as f32, given inputs with `in_frac` fraction bits.
    #[inline]
    fn pre(&self, x: &[i16; I], in_frac: u32, out: &mut [f32; O]) {
        let mut acc: [i64; O] = self.bias_acc.map(i64::from);
        for (xi, row) in x.iter().zip(&self.weight_q) {
            let xi = i32::from(*xi);
            for (a, w) in acc.iter_mut().zip(row) {
                // |product| ≤ 2³⁰, so fewer than 2³³ of them cannot overflow i64
                *a += i64::from(i32::from(*w) * xi);
            }
        }
        let scale = pow2_neg(u32::from(self.weight_frac_bits) + in_frac);
        for (o, a) in out.iter_mut().zip(&acc) {
            *o = *a as f32 * scale;
        }
    }

    fn forward_hidden(&self, x: &[i16; I], in_frac: u32, out: &mut [i16; O]) {
        let mut pre = [0.0f32; O];
        self.pre(x, in_frac, &mut pre);
        for (o, p) in out.iter_mut().zip(&pre) {
            *o = to_q15(sigmoid(*p));
        }
    }
}

/// `2^-e` for `e ≤ 126`, exactly.
fn pow2_neg(e: u32) -> f32 {
    let e = e.min(126);
    f32::from_bits((127 - e) << 23)
}

/// `y ∈ [0, 1]` to Q0.15, rounded, saturating at 32767.
fn to_q15(y: f32) -> i16 {
    let q = (y * 32768.0 + 0.5) as i32;
    q.clamp(0, i16::MAX as i32) as i16
}

/// Quantises one network input: clamp to `±8`, round to Q3.12, saturate.
pub fn quantize_input(z: f32) -> i16 {
    let z = z.clamp(-INPUT_RANGE, INPUT_RANGE);
    let t = z * (1u32 << INPUT_FRAC_BITS) as f32;
    let q = if t >= 0.0 { t + 0.5 } else { t - 0.5 } as i32;
    q.clamp(i16::MIN as i32, i16::MAX as i32) as i16
}

/// The int16 version of [`Mlp<I, H1, H2>`] with its worst-case error bound.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpQ15<const I: usize, const H1: usize, const H2: usize> {
    /// Input to first hidden layer.
    pub l1: DenseQ<I, H1>,
    /// First to second hidden layer.
    pub l2: DenseQ<H1, H2>,
    /// Second hidden layer to the output.
    pub out: DenseQ<H2, 1>,
    /// `|score − f32 score| ≤ bound` for inputs in `[-8, 8]^I` (see the module doc).
    pub bound: f32,
}

impl<const I: usize, const H1: usize, const H2: usize> MlpQ15<I, H1, H2> {
    /// All zero.
    pub const ZERO: Self = MlpQ15 {
        l1: DenseQ::ZERO,
        l2: DenseQ::ZERO,
        out: DenseQ::ZERO,
        bound: 0.0,
    };
    /// Bytes of the parameters: `i16` weights, `i32` biases, one shift byte per layer.
    pub const BYTES: usize = 2 * (I * H1 + H1 * H2 + H2) + 4 * (H1 + H2 + 1) + 3;

    /// The output for one input window (NaN if the input holds NaN).
    pub fn score(&self, x: &[f32; I]) -> f32 {
        if x.iter().any(|v| v.is_nan()) {
            return f32::NAN;
        }
        let xq: [i16; I] = core::array::from_fn(|i| x.get(i).map_or(0, |&v| quantize_input(v)));
        let mut h1 = [0i16; H1];
        let mut h2 = [0i16; H2];
        let mut o = [0.0f32; 1];
        self.l1.forward_hidden(&xq, INPUT_FRAC_BITS, &mut h1);
        self.l2.forward_hidden(&h1, ACT_FRAC_BITS, &mut h2);
        self.out.pre(&h2, ACT_FRAC_BITS, &mut o);
        sigmoid(o[0])
    }
}

impl<const I: usize, const H1: usize, const H2: usize> Network<I> for MlpQ15<I, H1, H2> {
    fn score(&self, x: &[f32; I]) -> f32 {
        MlpQ15::score(self, x)
    }
}

/// Quantises one layer; `in_frac` is the input's fraction bits, `xmax` bounds `|input|`,
/// `e_in` the per-input error already present. Writes the per-output pre-activation error
/// bound into `e_pre`.
fn quantize_layer<const I: usize, const O: usize>(
    d: &Dense<I, O>,
    layer: u8,
    in_frac: u32,
    xmax: f64,
    e_in: &[f64; I],
    q: &mut DenseQ<I, O>,
    e_pre: &mut [f64; O],
) -> Result<(), QuantError> {
    if !d.is_finite() {
        return Err(QuantError::NonFinite { layer });
    }
    let wmax = d
        .weight
        .iter()
        .flatten()
        .fold(0.0f32, |m, w| m.max(w.abs())) as f64;
    // Largest s ≤ 30 with every weight in i16 and every bias in i32.
    let mut s: i32 = 30;
    loop {
        if s < 0 {
            return Err(QuantError::Range { layer });
        }
        let ws = libm::exp2(s as f64);
        let bs = libm::exp2((s + in_frac as i32) as f64);
        let fits = libm::round(wmax * ws) <= 32767.0
            && d.bias
                .iter()
                .all(|&b| libm::round(b as f64 * bs).abs() <= i32::MAX as f64);
        if fits {
            break;
        }
        s -= 1;
    }
    q.weight_frac_bits = s as u8;
    let ws = libm::exp2(s as f64);
    let bs = libm::exp2((s + in_frac as i32) as f64);
    let eps32 = libm::exp2(-24.0);
    let mut err = [0.0f64; O];
    let mut mag = [0.0f64; O];
    for ((row, qrow), &ei) in d.weight.iter().zip(q.weight_q.iter_mut()).zip(e_in) {
        for (j, (&w, wq)) in row.iter().zip(qrow.iter_mut()).enumerate() {
            let wq_i = libm::round(w as f64 * ws).clamp(-32768.0, 32767.0);
            *wq = wq_i as i16;
            let dw = (w as f64 - wq_i / ws).abs();
            if let (Some(e), Some(m)) = (err.get_mut(j), mag.get_mut(j)) {
                *e += (w as f64).abs() * ei + dw * (xmax + ei);
                *m += (w as f64).abs() * xmax;
            }
        }
    }
    for j in 0..O {
        let (Some(&b), Some(qb), Some(ep), Some(&e), Some(&m)) = (
            d.bias.get(j),
            q.bias_acc.get_mut(j),
            e_pre.get_mut(j),
            err.get(j),
            mag.get(j),
        ) else {
            continue;
        };
        let bq = libm::round(b as f64 * bs).clamp(-2_147_483_647.0, 2_147_483_647.0);
        *qb = bq as i32;
        let e = e + (b as f64 - bq / bs).abs();
        let m = m + (b as f64).abs();
        // f32 rounding of the reference's sum (I + 1 roundings) and of the i32 → f32 conversion.
        *ep = e + ((I + 2) as f64) * eps32 * (m + e);
    }
    Ok(())
}

/// Quantises a trained f32 network and computes its error bound.
pub fn quantize<const I: usize, const H1: usize, const H2: usize>(
    m: &Mlp<I, H1, H2>,
    q: &mut MlpQ15<I, H1, H2>,
) -> Result<(), QuantError> {
    let sig = SIGMOID_MAX_ERROR as f64;
    let e_x = [libm::exp2(-(INPUT_FRAC_BITS as f64)); I];
    let mut p1 = [0.0f64; H1];
    quantize_layer(
        &m.l1,
        0,
        INPUT_FRAC_BITS,
        INPUT_RANGE as f64,
        &e_x,
        &mut q.l1,
        &mut p1,
    )?;
    let act_round = libm::exp2(-(ACT_FRAC_BITS as f64));
    let e1: [f64; H1] = core::array::from_fn(|j| 0.25 * p1[j] + 2.0 * sig + act_round);
    let mut p2 = [0.0f64; H2];
    quantize_layer(&m.l2, 1, ACT_FRAC_BITS, 1.0, &e1, &mut q.l2, &mut p2)?;
    let e2: [f64; H2] = core::array::from_fn(|j| 0.25 * p2[j] + 2.0 * sig + act_round);
    let mut p3 = [0.0f64; 1];
    quantize_layer(&m.out, 2, ACT_FRAC_BITS, 1.0, &e2, &mut q.out, &mut p3)?;
    let bound = (0.25 * p3[0] + 2.0 * sig).min(1.0);
    // round the bound up to the next f32
    let b = bound as f32;
    q.bound = if (b as f64) < bound {
        f32::from_bits(b.to_bits() + 1)
    } else {
        b
    };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::{Rng, SeedableRng};
    use rand_pcg::Pcg32;

    fn u(r: &mut Pcg32, a: f32) -> f32 {
        a * ((r.next_u32() >> 8) as f32 / 8_388_608.0 - 1.0)
    }

    fn random_net(seed: u64) -> std::boxed::Box<Mlp<20, 25, 90>> {
        let mut r = Pcg32::seed_from_u64(seed);
        let mut m = std::boxed::Box::new(Mlp::<20, 25, 90>::ZERO);
        m.l1.weight
            .iter_mut()
            .flatten()
            .for_each(|w| *w = u(&mut r, 0.8));
        m.l1.bias.iter_mut().for_each(|w| *w = u(&mut r, 1.0));
        m.l2.weight
            .iter_mut()
            .flatten()
            .for_each(|w| *w = u(&mut r, 0.6));
        m.l2.bias.iter_mut().for_each(|w| *w = u(&mut r, 1.0));
        m.out
            .weight
            .iter_mut()
            .flatten()
            .for_each(|w| *w = u(&mut r, 0.3));
        m.out.bias[0] = 0.2;
        m
    }

    #[test]
    fn fixed_point_within_its_bound() {
        for seed in 0..4 {
            let m = random_net(seed);
            let mut q = std::boxed::Box::new(MlpQ15::ZERO);
            quantize(&m, &mut q).unwrap();
            assert!(q.bound > 0.0 && q.bound < 0.5, "bound {}", q.bound);
            let mut r = Pcg32::seed_from_u64(100 + seed);
            let mut worst = 0.0f32;
            for k in 0..2000 {
                let a = if k % 10 == 0 { 9.0 } else { 2.5 };
                let x: [f32; 20] = core::array::from_fn(|_| u(&mut r, a).clamp(-8.0, 8.0));
                let d = (q.score(&x) - m.score(&x)).abs();
                worst = worst.max(d);
                assert!(d <= q.bound, "error {d} above bound {}", q.bound);
            }
            assert!(worst < 5e-3, "worst {worst}");
        }
    }

    #[test]
    fn quantize_rejects_bad_weights() {
        let mut m = random_net(9);
        let mut q = std::boxed::Box::new(MlpQ15::ZERO);
        m.l2.weight[3][4] = f32::NAN;
        assert_eq!(
            quantize(&m, &mut q),
            Err(QuantError::NonFinite { layer: 1 })
        );
        m.l2.weight[3][4] = 1e6;
        assert_eq!(quantize(&m, &mut q), Err(QuantError::Range { layer: 1 }));
    }

    #[test]
    fn input_quantisation_saturates() {
        assert_eq!(quantize_input(8.0), i16::MAX);
        assert_eq!(quantize_input(-9.0), i16::MIN);
        assert_eq!(quantize_input(0.5), 2048);
        assert_eq!(quantize_input(f32::NAN), 0);
    }
}
