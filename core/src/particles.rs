//! A bounded particle set for the body-yaw and arm filters: states, normalised weights,
//! effective sample size, resampling with replacement and Gaussian jitter.
//!
//! Memory: `ParticleSet<N, D>` holds two `N × D` state buffers (current and resampling scratch)
//! and `N` weights: `8·N·D + 4·N + 8` bytes, with no allocation; put a large one in a `static`.
//!
//! Guarantees: after [`ParticleSet::normalize`] returns `Ok`, every weight is finite, ≥ 0, and
//! they sum to one within rounding; resampling never indexes outside the live particles and
//! leaves uniform weights; all randomness comes from the caller's seeded [`Rng`], so a run is
//! reproducible bit for bit on host and board.

use core::fmt;
use rand_core::Rng;

/// Why a particle operation failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ParticleError {
    /// The set has no particles.
    Empty,
    /// A weight is NaN or infinite.
    NonFiniteWeight {
        /// Which particle.
        index: usize,
    },
    /// A weight is negative.
    NegativeWeight {
        /// Which particle.
        index: usize,
    },
    /// All weights are zero: no particle explains the observation.
    ZeroTotalWeight,
    /// A jitter sigma is negative or not finite.
    BadSigma {
        /// Which dimension.
        dim: usize,
    },
}

impl fmt::Display for ParticleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParticleError::Empty => write!(f, "particle set is empty"),
            ParticleError::NonFiniteWeight { index } => {
                write!(f, "weight of particle {index} is not finite")
            }
            ParticleError::NegativeWeight { index } => {
                write!(f, "weight of particle {index} is negative")
            }
            ParticleError::ZeroTotalWeight => write!(f, "all particle weights are zero"),
            ParticleError::BadSigma { dim } => {
                write!(
                    f,
                    "jitter sigma of dimension {dim} is negative or not finite"
                )
            }
        }
    }
}

impl core::error::Error for ParticleError {}

/// A uniform `f32` in `[0, 1)` with 24 random bits.
pub fn uniform01<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A standard normal `f32` by the Box–Muller transform (`libm` logarithm and cosine, so the same
/// bits on every target). Consumes two `u32` draws.
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    // u1 ∈ (0, 1]: never ln(0).
    let u1 = ((rng.next_u32() >> 8) + 1) as f32 * (1.0 / 16_777_216.0);
    let u2 = uniform01(rng);
    libm::sqrtf(-2.0 * libm::logf(u1)) * libm::cosf(2.0 * core::f32::consts::PI * u2)
}

/// Up to `N` particles of dimension `D` with weights.
#[derive(Clone, Debug)]
pub struct ParticleSet<const N: usize, const D: usize> {
    states: [[f32; D]; N],
    scratch: [[f32; D]; N],
    weights: [f32; N],
    len: usize,
}

impl<const N: usize, const D: usize> Default for ParticleSet<N, D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize, const D: usize> ParticleSet<N, D> {
    const CHECK: () = assert!(N > 0 && D > 0, "a particle set needs N > 0 and D > 0");

    /// An empty set.
    pub const fn new() -> Self {
        let () = Self::CHECK;
        ParticleSet {
            states: [[0.0; D]; N],
            scratch: [[0.0; D]; N],
            weights: [0.0; N],
            len: 0,
        }
    }
    /// Number of live particles.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Capacity `N`.
    pub const fn capacity(&self) -> usize {
        N
    }
    /// Removes every particle.
    pub fn clear(&mut self) {
        self.len = 0;
    }
    /// Adds a particle with weight 1 (before normalisation); when full, gives the state back.
    pub fn push(&mut self, state: [f32; D]) -> Result<(), [f32; D]> {
        match (
            self.states.get_mut(self.len),
            self.weights.get_mut(self.len),
        ) {
            (Some(s), Some(w)) => {
                *s = state;
                *w = 1.0;
                self.len += 1;
                Ok(())
            }
            _ => Err(state),
        }
    }
    /// The live states.
    pub fn states(&self) -> &[[f32; D]] {
        self.states.get(..self.len).unwrap_or(&[])
    }
    /// The live states, writable (for a motion model).
    pub fn states_mut(&mut self) -> &mut [[f32; D]] {
        self.states.get_mut(..self.len).unwrap_or(&mut [])
    }
    /// The live weights.
    pub fn weights(&self) -> &[f32] {
        self.weights.get(..self.len).unwrap_or(&[])
    }
    /// Sets each weight to `weight(state)` (replacing the old weights); call
    /// [`ParticleSet::normalize`] after.
    pub fn assign_weights(&mut self, mut weight: impl FnMut(&[f32; D]) -> f32) {
        let n = self.len;
        for (s, w) in self.states.iter().zip(self.weights.iter_mut()).take(n) {
            *w = weight(s);
        }
    }
    /// Multiplies each weight by `likelihood(state)`; call [`ParticleSet::normalize`] after.
    pub fn reweight(&mut self, mut likelihood: impl FnMut(&[f32; D]) -> f32) {
        let n = self.len;
        for (s, w) in self.states.iter().zip(self.weights.iter_mut()).take(n) {
            *w *= likelihood(s);
        }
    }
    /// Scales the weights to sum to one. Errors name the first bad particle.
    pub fn normalize(&mut self) -> Result<(), ParticleError> {
        let w = self.weights.get_mut(..self.len).unwrap_or(&mut []);
        if w.is_empty() {
            return Err(ParticleError::Empty);
        }
        let mut sum = 0.0f32;
        for (index, &x) in w.iter().enumerate() {
            if !x.is_finite() {
                return Err(ParticleError::NonFiniteWeight { index });
            }
            if x < 0.0 {
                return Err(ParticleError::NegativeWeight { index });
            }
            sum += x;
        }
        if !(sum > 0.0) || !sum.is_finite() {
            return Err(ParticleError::ZeroTotalWeight);
        }
        let inv = 1.0 / sum;
        for x in w.iter_mut() {
            *x *= inv;
        }
        Ok(())
    }
    /// Effective sample size `1 / Σ wᵢ²` of normalised weights (0 for an empty set).
    pub fn effective_sample_size(&self) -> f32 {
        let s: f32 = self.weights().iter().map(|w| w * w).sum();
        if s > 0.0 { 1.0 / s } else { 0.0 }
    }
    /// Weighted mean state (normalised weights assumed).
    pub fn mean(&self) -> [f32; D] {
        let mut m = [0.0f32; D];
        for (s, &w) in self.states().iter().zip(self.weights()) {
            for (acc, &x) in m.iter_mut().zip(s) {
                *acc += w * x;
            }
        }
        m
    }
    /// Index of the heaviest particle (the first among equals); `None` when empty.
    pub fn best(&self) -> Option<usize> {
        let mut best: Option<(usize, f32)> = None;
        for (i, &w) in self.weights().iter().enumerate() {
            if best.is_none_or(|(_, bw)| w > bw) {
                best = Some((i, w));
            }
        }
        best.map(|(i, _)| i)
    }

    /// Copies `scratch` (the chosen states) back, with uniform weights.
    fn commit_scratch(&mut self) {
        let n = self.len;
        self.states
            .iter_mut()
            .zip(self.scratch.iter())
            .take(n)
            .for_each(|(d, s)| *d = *s);
        let u = 1.0 / n as f32;
        self.weights.iter_mut().take(n).for_each(|w| *w = u);
    }

    /// Systematic resampling: one uniform offset, `N` evenly spaced pointers through the CDF.
    /// Normalises first; low variance, O(N).
    pub fn resample_systematic<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
    ) -> Result<(), ParticleError> {
        let n = self.len;
        self.resample_to(rng, n)
    }

    /// Systematic resampling to `m` particles (at most the capacity `N`; fewer or more than
    /// now): particle `i` gets `m·wᵢ` copies, rounded by one uniform offset. Normalises first.
    pub fn resample_to<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        m: usize,
    ) -> Result<(), ParticleError> {
        self.normalize()?;
        let n = self.len;
        let m = m.clamp(1, N);
        let step = 1.0 / m as f32;
        let mut pointer = uniform01(rng) * step;
        let mut cdf = self.weights.first().copied().unwrap_or(0.0);
        let mut j = 0usize;
        for i in 0..m {
            while pointer > cdf && j + 1 < n {
                j += 1;
                cdf += self.weights.get(j).copied().unwrap_or(0.0);
            }
            if let (Some(dst), Some(src)) = (self.scratch.get_mut(i), self.states.get(j)) {
                *dst = *src;
            }
            pointer += step;
        }
        self.len = m;
        self.commit_scratch();
        Ok(())
    }

    /// Multinomial resampling: `N` independent draws from the weights (binary search in the
    /// CDF), O(N log N). Normalises first.
    pub fn resample_multinomial<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
    ) -> Result<(), ParticleError> {
        self.normalize()?;
        let n = self.len;
        // The weights become the CDF in place; they are reset to uniform afterwards.
        let mut acc = 0.0f32;
        for w in self.weights.iter_mut().take(n) {
            acc += *w;
            *w = acc;
        }
        let cdf = self.weights.get(..n).unwrap_or(&[]);
        for i in 0..n {
            let u = uniform01(rng) * acc;
            let j = cdf.partition_point(|&c| c <= u).min(n - 1);
            if let (Some(dst), Some(src)) = (self.scratch.get_mut(i), self.states.get(j)) {
                *dst = *src;
            }
        }
        self.commit_scratch();
        Ok(())
    }

    /// Adds independent Gaussian noise of standard deviation `sigma[d]` to dimension `d` of every
    /// particle (the diffusion step).
    pub fn jitter<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        sigma: &[f32; D],
    ) -> Result<(), ParticleError> {
        if let Some(dim) = sigma.iter().position(|s| !(s.is_finite() && *s >= 0.0)) {
            return Err(ParticleError::BadSigma { dim });
        }
        let n = self.len;
        for s in self.states.iter_mut().take(n) {
            for (x, &sd) in s.iter_mut().zip(sigma) {
                *x += sd * standard_normal(rng);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::{Rng, SeedableRng};
    use rand_pcg::Pcg32;

    #[test]
    fn normalize_rejects_bad_weights() {
        let mut p = ParticleSet::<4, 1>::new();
        assert_eq!(p.normalize(), Err(ParticleError::Empty));
        p.push([0.0]).unwrap();
        p.push([1.0]).unwrap();
        p.reweight(|_| 0.0);
        assert_eq!(p.normalize(), Err(ParticleError::ZeroTotalWeight));
        p.reweight(|s| if s[0] > 0.5 { f32::NAN } else { 1.0 });
        assert_eq!(
            p.normalize(),
            Err(ParticleError::NonFiniteWeight { index: 1 })
        );
    }

    #[test]
    fn full_set_gives_the_state_back() {
        let mut p = ParticleSet::<2, 2>::new();
        p.push([1.0, 2.0]).unwrap();
        p.push([3.0, 4.0]).unwrap();
        assert_eq!(p.push([5.0, 6.0]), Err([5.0, 6.0]));
        assert_eq!(p.len(), 2);
    }

    #[test]
    fn resampling_follows_the_weights() {
        let mut rng = Pcg32::seed_from_u64(7);
        for systematic in [true, false] {
            let mut p = ParticleSet::<1000, 1>::new();
            let mut ones_before = 0;
            for _ in 0..1000 {
                let one = rng.next_u32() & 1 == 1;
                ones_before += one as usize;
                p.push([one as u8 as f32]).unwrap();
            }
            // particles with state 1 are three times as likely
            p.reweight(|s| if s[0] > 0.5 { 3.0 } else { 1.0 });
            p.normalize().unwrap();
            let (k, m) = (ones_before as f32, (1000 - ones_before) as f32);
            let ess = (3.0 * k + m).powi(2) / (9.0 * k + m);
            assert!((p.effective_sample_size() - ess).abs() < 0.5);
            let want = 1000.0 * 3.0 * k / (3.0 * k + m);
            if systematic {
                p.resample_systematic(&mut rng).unwrap();
            } else {
                p.resample_multinomial(&mut rng).unwrap();
            }
            let ones = p.states().iter().filter(|s| s[0] > 0.5).count();
            assert!(
                (ones as f32 - want).abs() < 50.0,
                "{ones} ones, want {want}, systematic {systematic}"
            );
            assert!((p.effective_sample_size() - 1000.0).abs() < 0.5);
        }
    }

    #[test]
    fn jitter_has_the_asked_spread() {
        let mut rng = Pcg32::seed_from_u64(1);
        let mut p = ParticleSet::<4000, 2>::new();
        while p.push([0.0, 5.0]).is_ok() {}
        p.jitter(&mut rng, &[2.0, 0.0]).unwrap();
        let n = p.len() as f32;
        let mean = p.states().iter().map(|s| s[0]).sum::<f32>() / n;
        let var = p
            .states()
            .iter()
            .map(|s| (s[0] - mean).powi(2))
            .sum::<f32>()
            / n;
        assert!(
            mean.abs() < 0.1 && (var.sqrt() - 2.0).abs() < 0.1,
            "{mean} {var}"
        );
        assert!(p.states().iter().all(|s| s[1] == 5.0));
        assert_eq!(
            p.jitter(&mut rng, &[1.0, -1.0]),
            Err(ParticleError::BadSigma { dim: 1 })
        );
    }
}
