//! Fixed-size multilayer perceptrons: the thesis's gesture networks (a window of poses in, two
//! sigmoid hidden layers, one sigmoid output).
//!
//! Guarantees:
//! - Sizes are const generics ([`Dense<I, O>`], [`Mlp<I, H1, H2>`]); no inference code indexes
//!   out of bounds and nothing allocates. [`Mlp::score`] is total: finite inputs give an output
//!   in `[0, 1]`; a NaN input gives NaN (the recogniser treats NaN as "no vote", never a winner).
//! - Every operation is `+ − ×` in a fixed order plus [`sigmoid`], a pure-`f32` approximation
//!   (no `libm`, no `f64`), so the host and the Cortex-M4F give **bit-identical** outputs.
//!   [`sigmoid`] is within [`SIGMOID_MAX_ERROR`] of the exact logistic function (tested on a
//!   dense grid against `f64`).
//! - Each output's sum runs over the inputs in order; the loops are laid out (input-major
//!   weights, branch-free sigmoid) so that the host compiler vectorises across outputs and the
//!   board runs them scalar — the same operations in the same order either way.
//!
//! Inference knows no serialisation: weight blobs are read and written only by [`blob`]; the
//! int16 fixed-point path with its error bound is [`fixed`].

pub mod blob;
pub mod fixed;

/// Largest absolute difference between [`sigmoid`] and the exact logistic function over all
/// finite `f32` inputs (measured maximum on a 4·10⁶-point grid is below 2·10⁻⁷; the bound leaves
/// a margin).
pub const SIGMOID_MAX_ERROR: f32 = 1.0e-6;

/// Relative error bound of [`exp_approx`] on `[-87, 88]` (degree-6 polynomial after a
/// Cody–Waite reduction; measured maximum below 3·10⁻⁷).
pub const EXP_MAX_REL_ERROR: f32 = 1.0e-6;

/// `e^x` in pure `f32`: `x = n·ln2 + r` with `|r| ≤ ln2/2`, a degree-6 Taylor polynomial for
/// `e^r`, and `2^n` assembled from its bits. Inputs are clamped to `[-87, 88]`; NaN gives NaN.
/// Branch-free (rounding by the `1.5·2²³` trick), so the host compiler vectorises it.
pub fn exp_approx(x: f32) -> f32 {
    const LOG2E: f32 = core::f32::consts::LOG2_E;
    // ln 2 split so that n·LN2_HI is exact for |n| ≤ 128.
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    // Adding 1.5·2²³ rounds |t| < 2²² to the nearest integer, which then sits in the low
    // mantissa bits: bits = 0x4B40_0000 + n.
    const ROUND: f32 = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let shifted = x * LOG2E + ROUND;
    let nf = shifted - ROUND;
    let r = (x - nf * LN2_HI) - nf * LN2_LO;
    // e^r ≈ 1 + r + r²/2 + … + r⁶/720 (Horner).
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    // 2^n from the exponent bits; the clamp above keeps n in [-126, 127].
    let n = shifted.to_bits().wrapping_sub(0x4B40_0000) as i32;
    let e = (n + 127).clamp(1, 254) as u32;
    p * f32::from_bits(e << 23)
}

/// The logistic function `1 / (1 + e^{−x})` in pure `f32`, within [`SIGMOID_MAX_ERROR`] of the
/// exact value; `x` is clamped to `[-30, 30]` (beyond, the exact value is within 10⁻¹³ of 0 or
/// 1). NaN gives NaN.
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp_approx(-x.clamp(-30.0, 30.0)))
}

/// A fully connected layer: `out_j = bias[j] + Σ_i weight[i][j]·x_i`, summed in order of `i`.
/// Weights are stored input-major (one row of `O` weights per input), so the inner loop runs
/// over independent outputs: the host vectorises it without reordering any sum.
#[derive(Clone, Debug, PartialEq)]
pub struct Dense<const I: usize, const O: usize> {
    /// Weights, one row per input: `weight[i][j]` connects input `i` to output `j`.
    pub weight: [[f32; O]; I],
    /// Biases.
    pub bias: [f32; O],
}

impl<const I: usize, const O: usize> Dense<I, O> {
    /// All-zero weights and biases.
    pub const ZERO: Self = Dense {
        weight: [[0.0; O]; I],
        bias: [0.0; O],
    };

    /// `sigmoid(b + Σ_i W[i]·x_i)` into `out`.
    #[inline]
    pub fn forward_sigmoid(&self, x: &[f32; I], out: &mut [f32; O]) {
        *out = self.bias;
        for (xi, row) in x.iter().zip(&self.weight) {
            for (o, w) in out.iter_mut().zip(row) {
                *o += w * xi;
            }
        }
        for o in out.iter_mut() {
            *o = sigmoid(*o);
        }
    }

    /// True when every weight and bias is finite.
    pub fn is_finite(&self) -> bool {
        self.weight.iter().flatten().all(|w| w.is_finite())
            && self.bias.iter().all(|b| b.is_finite())
    }
}

/// Sizes of one layer, `(inputs, outputs)`.
pub type Shape = (usize, usize);

/// The thesis's network: `I` inputs, sigmoid hidden layers of `H1` and `H2` units, one sigmoid
/// output. Memory: `4·(I·H1 + H1 + H1·H2 + H2 + H2 + 1)` bytes ([`Mlp::BYTES`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp<const I: usize, const H1: usize, const H2: usize> {
    /// Input to first hidden layer.
    pub l1: Dense<I, H1>,
    /// First to second hidden layer.
    pub l2: Dense<H1, H2>,
    /// Second hidden layer to the output.
    pub out: Dense<H2, 1>,
}

impl<const I: usize, const H1: usize, const H2: usize> Mlp<I, H1, H2> {
    /// All-zero network (outputs 0.5 for every input).
    pub const ZERO: Self = Mlp {
        l1: Dense::ZERO,
        l2: Dense::ZERO,
        out: Dense::ZERO,
    };
    /// The layer shapes, input side first.
    pub const SHAPES: [Shape; 3] = [(I, H1), (H1, H2), (H2, 1)];
    /// Parameters (weights and biases).
    pub const PARAMS: usize = I * H1 + H1 + H1 * H2 + H2 + H2 + 1;
    /// Bytes of the parameters as `f32`.
    pub const BYTES: usize = 4 * Self::PARAMS;

    /// The output for one input window, in `[0, 1]` (NaN if the input holds NaN).
    pub fn score(&self, x: &[f32; I]) -> f32 {
        let mut h1 = [0.0f32; H1];
        let mut h2 = [0.0f32; H2];
        let mut o = [0.0f32; 1];
        self.l1.forward_sigmoid(x, &mut h1);
        self.l2.forward_sigmoid(&h1, &mut h2);
        self.out.forward_sigmoid(&h2, &mut o);
        o[0]
    }

    /// True when every parameter is finite.
    pub fn is_finite(&self) -> bool {
        self.l1.is_finite() && self.l2.is_finite() && self.out.is_finite()
    }
}

/// Anything that scores an input window of `I` values: the f32 [`Mlp`] and the fixed-point
/// [`fixed::MlpQ15`]. Outputs lie in `[0, 1]`; NaN means "no vote".
pub trait Network<const I: usize> {
    /// The output for one input window.
    fn score(&self, x: &[f32; I]) -> f32;
}

impl<const I: usize, T: Network<I> + ?Sized> Network<I> for &T {
    fn score(&self, x: &[f32; I]) -> f32 {
        (**self).score(x)
    }
}

impl<const I: usize, const H1: usize, const H2: usize> Network<I> for Mlp<I, H1, H2> {
    fn score(&self, x: &[f32; I]) -> f32 {
        Mlp::score(self, x)
    }
}

/// An ensemble: the mean of its members' outputs, summed in member order and divided by the
/// member count, so the host and the board agree bit for bit. Independently seeded networks of
/// one role average away part of their seed-to-seed variance.
///
/// Guarantees: [`Mean::new`] refuses an empty member list, so [`Mean::score`] never divides by
/// zero; with members' outputs in `[0, 1]` the mean lies in `[0, 1]`; a NaN from any member
/// gives NaN ("no vote").
#[derive(Clone, Copy, Debug)]
pub struct Mean<'a, N> {
    members: &'a [N],
}

/// [`Mean::new`] was given no members.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct EmptyEnsemble;

impl core::fmt::Display for EmptyEnsemble {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("an ensemble needs at least one network")
    }
}

impl core::error::Error for EmptyEnsemble {}

impl<'a, N> Mean<'a, N> {
    /// The ensemble of `members` (at least one).
    pub fn new(members: &'a [N]) -> Result<Self, EmptyEnsemble> {
        if members.is_empty() {
            return Err(EmptyEnsemble);
        }
        Ok(Mean { members })
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// Always false: an ensemble has at least one member.
    pub fn is_empty(&self) -> bool {
        false
    }
}

impl<const I: usize, N: Network<I>> Network<I> for Mean<'_, N> {
    fn score(&self, x: &[f32; I]) -> f32 {
        let mut sum = 0.0f32;
        for m in self.members {
            sum += m.score(x);
        }
        sum / self.members.len() as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_and_sigmoid_within_stated_bounds() {
        let (mut worst_exp, mut worst_sig) = (0.0f64, 0.0f64);
        let n = 4_000_000;
        for i in 0..=n {
            let x = -87.0 + 175.0 * (i as f64 / n as f64);
            let xf = x as f32;
            let e = exp_approx(xf) as f64;
            let exact = (xf as f64).exp();
            worst_exp = worst_exp.max(((e - exact) / exact).abs());
            let s = sigmoid(xf) as f64;
            let exact_s = 1.0 / (1.0 + (-(xf as f64)).exp());
            worst_sig = worst_sig.max((s - exact_s).abs());
        }
        assert!(worst_exp < EXP_MAX_REL_ERROR as f64, "exp {worst_exp:e}");
        assert!(
            worst_sig < SIGMOID_MAX_ERROR as f64,
            "sigmoid {worst_sig:e}"
        );
        // the measured figures quoted in the docs
        assert!(worst_exp < 3e-7, "exp {worst_exp:e}");
        assert!(worst_sig < 2e-7, "sigmoid {worst_sig:e}");
        assert!(sigmoid(f32::NAN).is_nan());
        assert_eq!(sigmoid(f32::INFINITY), 1.0);
        assert!(sigmoid(f32::NEG_INFINITY) < 1e-12);
        assert!((0.0..=1.0).contains(&sigmoid(1e30)));
    }

    #[test]
    fn zero_network_outputs_one_half_and_nan_propagates() {
        let m = Mlp::<4, 3, 2>::ZERO;
        assert_eq!(m.score(&[1.0, 2.0, 3.0, 4.0]), 0.5);
        let mut m2 = m.clone();
        m2.l1.weight[0][0] = 1.0;
        m2.l2.weight[0][0] = 1.0;
        m2.out.weight[0][0] = 1.0;
        assert!(m2.score(&[f32::NAN, 0.0, 0.0, 0.0]).is_nan());
        assert_eq!(Mlp::<4, 3, 2>::PARAMS, 4 * 3 + 3 + 3 * 2 + 2 + 2 + 1);
    }

    #[test]
    fn mean_averages_members_in_order_and_refuses_none() {
        let empty: [Mlp<4, 3, 2>; 0] = [];
        assert_eq!(Mean::new(&empty[..]).map(|m| m.len()), Err(EmptyEnsemble));
        let mut a = Mlp::<4, 3, 2>::ZERO;
        a.out.bias[0] = 2.0;
        let mut b = Mlp::<4, 3, 2>::ZERO;
        b.out.bias[0] = -1.0;
        let x = [0.3, -0.2, 1.0, 0.0];
        let members = [a.clone(), b.clone()];
        let m = Mean::new(&members[..]).unwrap();
        assert_eq!(m.len(), 2);
        assert!(!m.is_empty());
        let expect = (a.score(&x) + b.score(&x)) / 2.0;
        assert_eq!(Network::score(&m, &x), expect);
        // one member is that member, bit for bit
        let one = Mean::new(&members[..1]).unwrap();
        assert_eq!(Network::score(&one, &x), a.score(&x));
        // a NaN from any member is no vote
        let mut c = a.clone();
        c.l1.weight[0][0] = 1.0;
        c.l2.weight[0][0] = 1.0;
        c.out.weight[0][0] = 1.0;
        let with_nan = [b, c];
        let n = Mean::new(&with_nan[..]).unwrap();
        assert!(Network::score(&n, &[f32::NAN, 0.0, 0.0, 0.0]).is_nan());
    }
}
