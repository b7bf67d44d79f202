//! Vector group of [`crate::particles`]: a full filter step on a seeded set.
//!
//! Input: `seed` u64, `n` u32 (≤ [`CAPACITY`]), `n × (state 3×f32, weight f32)`, jitter sigma
//! 3×f32, and a method byte (0 systematic, 1 multinomial).
//! Output: a status byte (0, or [`particle_error_code`] of the first failing step), the effective
//! sample size before resampling (f32), the weighted mean before resampling (3×f32), then the `n`
//! states after resampling and jitter (3×f32 each).

use super::{Reader, VectorError, Writer};
use crate::particles::{ParticleError, ParticleSet};
use rand_core::SeedableRng;
use rand_pcg::Pcg32;

/// Most particles in one vector.
pub const CAPACITY: usize = 256;

/// A stable byte for each particle error (0 is success).
pub fn particle_error_code(e: &ParticleError) -> u8 {
    match e {
        ParticleError::Empty => 1,
        ParticleError::NonFiniteWeight { .. } => 2,
        ParticleError::NegativeWeight { .. } => 3,
        ParticleError::ZeroTotalWeight => 4,
        ParticleError::BadSigma { .. } => 5,
    }
}

/// Encodes a particle vector's input.
pub fn encode(
    w: &mut Writer<'_>,
    seed: u64,
    particles: &[([f32; 3], f32)],
    sigma: [f32; 3],
    multinomial: bool,
) -> Result<(), VectorError> {
    w.u64(seed)?;
    w.u32(particles.len() as u32)?;
    for (s, wt) in particles {
        w.f32s(s)?;
        w.f32(*wt)?;
    }
    w.f32s(&sigma)?;
    w.u8(multinomial as u8)
}

pub(super) fn compute(r: &mut Reader<'_>, w: &mut Writer<'_>) -> Result<u32, VectorError> {
    let seed = r.u64()?;
    let n = r.u32()? as usize;
    if n > CAPACITY {
        return Err(VectorError::BadInput);
    }
    let mut set = ParticleSet::<CAPACITY, 3>::new();
    let mut weights = [0.0f32; CAPACITY];
    for wt in weights.iter_mut().take(n) {
        let s = r.f32s::<3>()?;
        *wt = r.f32()?;
        set.push(s).map_err(|_| VectorError::BadInput)?;
    }
    let sigma = r.f32s::<3>()?;
    let method = r.u8()?;
    let mut i = 0usize;
    set.reweight(|_| {
        let x = weights.get(i).copied().unwrap_or(0.0);
        i += 1;
        x
    });
    let mut rng = Pcg32::seed_from_u64(seed);
    let result = set.normalize().and_then(|()| {
        let ess = set.effective_sample_size();
        let mean = set.mean();
        match method {
            0 => set.resample_systematic(&mut rng)?,
            _ => set.resample_multinomial(&mut rng)?,
        }
        set.jitter(&mut rng, &sigma)?;
        Ok((ess, mean))
    });
    match result {
        Ok((ess, mean)) => {
            w.u8(0)?;
            w.f32(ess)?;
            w.f32s(&mean)?;
            set.states().iter().try_for_each(|s| w.f32s(s))?;
        }
        Err(e) => w.u8(particle_error_code(&e))?,
    }
    Ok(1)
}
