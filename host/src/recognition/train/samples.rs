//! Training samples: the network inputs the recogniser would score, cut from labelled
//! sequences by the core's own gate and window, with each sample's targets; their
//! standardisation; and the choice of samples each network trains on.
//!
//! Guarantees: a sample's input is bit for bit a window `gesticam_core::gestures::Recognizer`
//! scores on the same sequence (a test runs both); every random choice comes from the caller's
//! seeded `Pcg32`.

use super::{TrainConfig, WINDOW};
use crate::recognition::features::FULL;
use crate::recognition::labels::label;
use crate::recognition::sequence::Sequence;
use anyhow::Result;
use gesticam_core::gate::GateConfig;
use gesticam_core::gestures::{GatedWindow, PoseNorm, Role};
use rand_core::Rng;
use rand_pcg::Pcg32;

/// Means and reciprocal standard deviations of the first `F` features over every valid frame.
pub fn fit_norm<const F: usize>(seqs: &[Sequence]) -> PoseNorm<F> {
    let mut sum = [0f64; F];
    let mut sq = [0f64; F];
    let mut n = 0f64;
    for f in seqs.iter().flat_map(|s| s.frames.iter().flatten()) {
        if f[..F].iter().any(|v| !v.is_finite()) {
            continue;
        }
        n += 1.0;
        for k in 0..F {
            sum[k] += f[k] as f64;
            sq[k] += (f[k] as f64).powi(2);
        }
    }
    let n = n.max(1.0);
    let mean: [f32; F] = core::array::from_fn(|k| (sum[k] / n) as f32);
    let inv_std = core::array::from_fn(|k| {
        let var = (sq[k] / n - (sum[k] / n).powi(2)).max(0.0);
        (1.0 / var.sqrt().max(1e-3)) as f32
    });
    PoseNorm { mean, inv_std }
}

/// The first `F` features of a frame.
pub fn project<const F: usize>(f: &[f32; FULL]) -> [f32; F] {
    core::array::from_fn(|k| f[k])
}

/// Network inputs at every gate emission of a set of sequences, with their labels.
#[derive(Clone, Debug, Default)]
pub struct Samples {
    /// Inputs, `len × dim`, row-major.
    pub x: Vec<f32>,
    /// Input size.
    pub dim: usize,
    /// Stroke gesture per sample.
    pub stroke: Vec<Option<u8>>,
    /// The gesture whose own network takes the sample as a positive ([`Labels::own`](crate::recognition::labels::Labels::own)); empty
    /// when it is the stroke for every sample.
    pub own: Vec<Option<u8>>,
    /// Preparation per sample.
    pub preparation: Vec<bool>,
    /// Retraction per sample.
    pub retraction: Vec<bool>,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.stroke.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.stroke.is_empty()
    }
    /// The input of sample `i`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.x[i * self.dim..(i + 1) * self.dim]
    }
    /// The target of sample `i` for a network of `role`.
    pub fn target(&self, i: usize, role: Role) -> bool {
        match role {
            Role::Gesture { gesture, .. } => {
                self.own.get(i).copied().unwrap_or(self.stroke[i]) == Some(gesture)
            }
            Role::Preparation => self.preparation[i],
            Role::Retraction => self.retraction[i],
        }
    }
}

/// Runs the core's gate and window (`gesticam_core::gestures::GatedWindow`, the code the
/// recogniser runs) over each sequence and collects every window a pose was emitted into, once
/// full, labelled with the frame's targets.
pub fn windows<const F: usize, const I: usize>(
    seqs: &[Sequence],
    norm: &PoseNorm<F>,
    gate: GateConfig,
    cfg: &TrainConfig,
) -> Result<Samples> {
    let mut s = Samples {
        dim: I,
        ..Samples::default()
    };
    for seq in seqs {
        let labels = label(seq, cfg);
        let mut gw =
            GatedWindow::<F, WINDOW>::new(gate).map_err(|e| anyhow::anyhow!("gate: {e}"))?;
        for (t, f) in seq.frames.iter().enumerate() {
            let z = f.as_ref().map(|f| norm.apply(&project::<F>(f)));
            gw.push(z.as_ref(), |x: &[f32; I]| {
                s.x.extend_from_slice(x);
                s.stroke.push(labels.stroke[t]);
                s.own.push(labels.own[t]);
                s.preparation.push(labels.preparation[t]);
                s.retraction.push(labels.retraction[t]);
            });
        }
    }
    Ok(s)
}

/// Indices of the samples a network trains on, in increasing order: every positive, every
/// hard negative (a stroke sample of another gesture, or of its own gesture outside its own
/// labels) and random other negatives up to `negatives` in all.
pub fn pick(s: &Samples, role: Role, negatives: usize, rng: &mut Pcg32) -> Vec<usize> {
    let (mut pos, rest): (Vec<usize>, Vec<usize>) = (0..s.len()).partition(|&i| s.target(i, role));
    let (hard_neg, mut neg): (Vec<usize>, Vec<usize>) =
        rest.into_iter().partition(|&i| s.stroke[i].is_some());
    let negatives = negatives.saturating_sub(hard_neg.len());
    pos.extend(hard_neg);
    partial_shuffle(&mut neg, negatives, rng);
    pos.extend(neg);
    pos.sort_unstable();
    pos
}

/// Keeps a uniformly random `k` of `v` (partial Fisher–Yates); all of it when `k ≥ len`.
fn partial_shuffle(v: &mut Vec<usize>, k: usize, rng: &mut Pcg32) {
    let k = k.min(v.len());
    for a in 0..k {
        let b = a + (rng.next_u64() % (v.len() - a) as u64) as usize;
        v.swap(a, b);
    }
    v.truncate(k);
}

/// A uniform random permutation of `v` (Fisher–Yates from the back).
pub fn shuffle(v: &mut [usize], rng: &mut Pcg32) {
    for a in (1..v.len()).rev() {
        let b = (rng.next_u64() % (a as u64 + 1)) as usize;
        v.swap(a, b);
    }
}
