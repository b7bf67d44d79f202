//! The networks being trained and their optimisers: the thesis's online backpropagation with
//! momentum on the squared error, and mini-batch Adam on class-balanced cross-entropy with
//! early stopping on held-out subjects.
//!
//! Guarantees: a network's training is a pure function of its samples, its role, the
//! configuration and its network index (every random choice from one `Pcg32` seeded by
//! both); the host's forward pass computes each dot product in one fixed order, so a run is
//! reproducible bit for bit on any x86-64 build.

use super::TrainConfig;
use super::config::Optimizer;
use super::samples::{Samples, pick, shuffle};
use super::{H1, H2};
use anyhow::{Result, bail};
use gesticam_core::gestures::Role;
use gesticam_core::mlp::{Mlp, sigmoid};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};

/// A trainable network of the thesis's shape with runtime sizes; parameters flat in the order
/// `w1 (H1×I) | b1 | w2 (H2×H1) | b2 | w3 (H2) | b3`.
#[derive(Clone, Debug)]
pub struct TrainNet {
    /// Inputs.
    pub inputs: usize,
    /// Parameters.
    pub p: Vec<f32>,
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut t: f32 = acc.iter().sum();
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

/// Four [`dot`]s of `w`'s rows with the same `x`, each summed exactly as `dot` sums it (eight
/// lanes, then the lanes in order, then the remainder in order), interleaved so that the four
/// chains of additions overlap: the same bits, without waiting on one chain at a time.
fn dot4(w: [&[f32]; 4], x: &[f32]) -> [f32; 4] {
    let mut acc = [[0f32; 8]; 4];
    let rows = w[0]
        .chunks_exact(8)
        .zip(w[1].chunks_exact(8))
        .zip(w[2].chunks_exact(8).zip(w[3].chunks_exact(8)));
    for (((a, b), (c, d)), xc) in rows.zip(x.chunks_exact(8)) {
        for k in 0..8 {
            acc[0][k] += a[k] * xc[k];
            acc[1][k] += b[k] * xc[k];
            acc[2][k] += c[k] * xc[k];
            acc[3][k] += d[k] * xc[k];
        }
    }
    let n = x.len() / 8 * 8;
    core::array::from_fn(|q| {
        let mut t: f32 = acc[q].iter().sum();
        for (a, b) in w[q][n..].iter().zip(&x[n..]) {
            t += a * b;
        }
        t
    })
}

/// A sigmoid layer: `out[j] = sigmoid(dot(w row j, x) + b[j])`, rows of `x.len()` weights, with
/// the same bits as computing each output alone.
fn layer(w: &[f32], b: &[f32], x: &[f32], out: &mut [f32]) {
    let n = x.len();
    let mut j = 0;
    while j + 4 <= out.len() {
        let r = |q: usize| &w[(j + q) * n..(j + q + 1) * n];
        let z = dot4([r(0), r(1), r(2), r(3)], x);
        out[j..j + 4].copy_from_slice(&z);
        j += 4;
    }
    for (jj, o) in out.iter_mut().enumerate().skip(j) {
        *o = dot(&w[jj * n..(jj + 1) * n], x);
    }
    // the logistic function over the whole layer at once (vectorised)
    for (o, bj) in out.iter_mut().zip(b) {
        *o = sigmoid(*o + bj);
    }
}

fn axpy(y: &mut [f32], a: f32, x: &[f32]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Activations and deltas of one forward and backward pass, reused across samples.
pub(crate) struct Scratch {
    a1: Vec<f32>,
    a2: Vec<f32>,
    d1: Vec<f32>,
    d2: Vec<f32>,
}

impl TrainNet {
    /// Weights uniform in `±2.4/(fan-in+1)` (the thesis's initialisation), biases likewise.
    pub fn new(inputs: usize, rng: &mut Pcg32) -> Self {
        let mut p = Vec::with_capacity(Mlp::<1, H1, H2>::PARAMS + (inputs - 1) * H1);
        let mut layer = |fan_in: usize, count: usize, p: &mut Vec<f32>| {
            let a = 2.4 / (fan_in as f32 + 1.0);
            for _ in 0..count {
                let u = (rng.next_u32() >> 8) as f32 / 16_777_216.0;
                p.push(a * (2.0 * u - 1.0));
            }
        };
        layer(inputs, H1 * inputs + H1, &mut p);
        layer(H1, H2 * H1 + H2, &mut p);
        layer(H2, H2 + 1, &mut p);
        TrainNet { inputs, p }
    }

    fn offsets(&self) -> [usize; 6] {
        let i = self.inputs;
        let w1 = 0;
        let b1 = w1 + H1 * i;
        let w2 = b1 + H1;
        let b2 = w2 + H2 * H1;
        let w3 = b2 + H2;
        let b3 = w3 + H2;
        [w1, b1, w2, b2, w3, b3]
    }

    pub(crate) fn scratch() -> Scratch {
        Scratch {
            a1: vec![0.0; H1],
            a2: vec![0.0; H2],
            d1: vec![0.0; H1],
            d2: vec![0.0; H2],
        }
    }

    /// The network's output for input `x` (`s` is reusable scratch from [`TrainNet::scratch`]).
    pub(crate) fn forward(&self, x: &[f32], s: &mut Scratch) -> f32 {
        sigmoid(self.forward_logit(x, s))
    }

    /// The output's pre-activation (the logit of [`TrainNet::forward`]).
    fn forward_logit(&self, x: &[f32], s: &mut Scratch) -> f32 {
        let [w1, b1, w2, b2, w3, b3] = self.offsets();
        let i = self.inputs;
        layer(&self.p[w1..w1 + H1 * i], &self.p[b1..b1 + H1], x, &mut s.a1);
        layer(
            &self.p[w2..w2 + H2 * H1],
            &self.p[b2..b2 + H2],
            &s.a1,
            &mut s.a2,
        );
        dot(&self.p[w3..w3 + H2], &s.a2) + self.p[b3]
    }

    /// Adds the gradient of the loss for one sample (with `dz3` the derivative at the output's
    /// pre-activation) into `g`.
    fn backward(&self, x: &[f32], s: &mut Scratch, dz3: f32, g: &mut [f32]) {
        let [w1, b1, w2, b2, w3, b3] = self.offsets();
        let i = self.inputs;
        g[b3] += dz3;
        axpy(&mut g[w3..w3 + H2], dz3, &s.a2);
        for j in 0..H2 {
            s.d2[j] = dz3 * self.p[w3 + j] * s.a2[j] * (1.0 - s.a2[j]);
        }
        s.d1.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..H2 {
            let d = s.d2[j];
            g[b2 + j] += d;
            axpy(&mut g[w2 + j * H1..w2 + (j + 1) * H1], d, &s.a1);
            axpy(&mut s.d1, d, &self.p[w2 + j * H1..w2 + (j + 1) * H1]);
        }
        for j in 0..H1 {
            let d = s.d1[j] * s.a1[j] * (1.0 - s.a1[j]);
            g[b1 + j] += d;
            axpy(&mut g[w1 + j * i..w1 + (j + 1) * i], d, x);
        }
    }

    /// Copies the parameters into a core network of matching shape.
    pub fn to_core<const I: usize>(&self, m: &mut Mlp<I, H1, H2>) -> Result<()> {
        if self.inputs != I {
            bail!("network has {} inputs, the model type {I}", self.inputs);
        }
        let [w1, b1, w2, b2, w3, b3] = self.offsets();
        // core layers are input-major: weight[i][j]
        for j in 0..H1 {
            for i in 0..I {
                m.l1.weight[i][j] = self.p[w1 + j * I + i];
            }
            m.l1.bias[j] = self.p[b1 + j];
        }
        for j in 0..H2 {
            for i in 0..H1 {
                m.l2.weight[i][j] = self.p[w2 + j * H1 + i];
            }
            m.l2.bias[j] = self.p[b2 + j];
            m.out.weight[j][0] = self.p[w3 + j];
        }
        m.out.bias[0] = self.p[b3];
        Ok(())
    }
}

/// The loss history of one network.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// The network's name.
    pub name: String,
    /// Training loss per epoch.
    pub train: Vec<f32>,
    /// Validation loss per epoch (empty for the thesis optimiser).
    pub validation: Vec<f32>,
    /// Epoch whose weights were kept.
    pub kept_epoch: usize,
}

/// Mean loss over `idx` (cross-entropy weighted by `w_pos` for Adam, squared error for the
/// thesis optimiser).
fn mean_loss(net: &TrainNet, s: &Samples, idx: &[usize], role: Role, ce: bool, w_pos: f32) -> f32 {
    let mut sc = TrainNet::scratch();
    let (mut tot, mut wsum) = (0f64, 0f64);
    for &i in idx {
        let y = net.forward(s.row(i), &mut sc);
        let t = s.target(i, role);
        if ce {
            let w = if t { w_pos } else { 1.0 };
            let p = if t { y } else { 1.0 - y };
            tot += (w * -(p.max(1e-7)).ln()) as f64;
            wsum += w as f64;
        } else {
            let d = y - if t { 1.0 } else { 0.0 };
            tot += (d * d) as f64;
            wsum += 1.0;
        }
    }
    (tot / wsum.max(1.0)) as f32
}

/// Cross-entropy of output `y` against target `t` in [0, 1].
fn cross_entropy(y: f32, t: f32) -> f32 {
    -(t * y.max(1e-7).ln() + (1.0 - t) * (1.0 - y).max(1e-7).ln())
}

/// Trains one network for `role` on `train`, validating on `val`.
pub fn train_one(
    train: &Samples,
    val: &Samples,
    role: Role,
    cfg: &TrainConfig,
    index: u64,
    name: &str,
    fixed_epochs: Option<usize>,
) -> (TrainNet, Curve) {
    let mut rng = Pcg32::seed_from_u64(cfg.seed.wrapping_mul(1_000_003).wrapping_add(index));
    let mut net = TrainNet::new(train.dim, &mut rng);
    let mut idx = pick(train, role, cfg.negatives, &mut rng);
    if cfg.oversample_positives {
        let pos: Vec<usize> = idx
            .iter()
            .copied()
            .filter(|&i| train.target(i, role))
            .collect();
        let neg = idx.len() - pos.len();
        if !pos.is_empty() {
            let extra = neg.saturating_sub(pos.len());
            idx.extend(pos.iter().cycle().take(extra));
        }
    }
    let vidx = pick(val, role, cfg.negatives / 3, &mut rng);
    let npos = idx
        .iter()
        .filter(|&&i| train.target(i, role))
        .count()
        .max(1);
    // class balancing, softened: the square root of the negative/positive ratio
    let w_pos = ((idx.len() - npos.min(idx.len())) as f32 / npos as f32)
        .sqrt()
        .clamp(1.0, 10.0);
    let ls = cfg.label_smoothing;
    let mut curve = Curve {
        name: name.to_string(),
        ..Curve::default()
    };
    let mut sc = TrainNet::scratch();
    let mut g = vec![0f32; net.p.len()];
    match cfg.optimizer {
        Optimizer::Thesis {
            lr,
            momentum,
            target_mse,
            max_epochs,
        } => {
            let mut v = vec![0f32; net.p.len()];
            for epoch in 0..max_epochs {
                shuffle(&mut idx, &mut rng);
                let mut sse = 0f64;
                for &i in &idx {
                    g.iter_mut().for_each(|x| *x = 0.0);
                    let x = train.row(i);
                    let y = net.forward(x, &mut sc);
                    let t = if train.target(i, role) { 1.0 } else { 0.0 };
                    sse += ((y - t) * (y - t)) as f64;
                    net.backward(x, &mut sc, (y - t) * y * (1.0 - y), &mut g);
                    for ((p, vi), gi) in net.p.iter_mut().zip(v.iter_mut()).zip(&g) {
                        *vi = momentum * *vi - lr * gi;
                        *p += *vi;
                    }
                }
                let mse = (sse / idx.len().max(1) as f64) as f32;
                curve.train.push(mse);
                curve.kept_epoch = epoch;
                if mse < target_mse {
                    break;
                }
            }
        }
        Optimizer::Adam {
            lr,
            batch,
            max_epochs,
            patience,
            weight_decay,
        } => {
            let mut m = vec![0f32; net.p.len()];
            let mut v2 = vec![0f32; net.p.len()];
            let mut step = 0i32;
            let mut best = (f32::INFINITY, net.p.clone(), 0usize);
            let max_epochs = fixed_epochs.unwrap_or(max_epochs);
            for epoch in 0..max_epochs {
                shuffle(&mut idx, &mut rng);
                let mut tot = 0f64;
                let mut wsum = 0f64;
                for chunk in idx.chunks(batch.max(1)) {
                    g.iter_mut().for_each(|x| *x = 0.0);
                    let mut bw = 0f32;
                    for &i in chunk {
                        let x = train.row(i);
                        let y = net.forward(x, &mut sc);
                        let t = train.target(i, role);
                        let w = if t { w_pos } else { 1.0 };
                        let tv = if t { 1.0 - ls } else { ls };
                        tot += (w * cross_entropy(y, tv)) as f64;
                        wsum += w as f64;
                        bw += w;
                        net.backward(x, &mut sc, w * (y - tv), &mut g);
                    }
                    step += 1;
                    adam_step(&mut net.p, &g, &mut m, &mut v2, step, lr, weight_decay, bw);
                }
                curve.train.push((tot / wsum.max(1.0)) as f32);
                let vl = if vidx.is_empty() {
                    curve.train[epoch]
                } else {
                    mean_loss(&net, val, &vidx, role, true, w_pos)
                };
                curve.validation.push(vl);
                // with a fixed epoch count the last epoch is kept
                if fixed_epochs.is_some() || vl < best.0 {
                    best = (vl, net.p.clone(), epoch);
                } else if epoch >= best.2 + patience {
                    break;
                }
            }
            net.p = best.1;
            curve.kept_epoch = best.2;
        }
    }
    (net, curve)
}

/// One Adam step on `p` with the summed gradient `g` of a batch of weight `bw`.
#[allow(clippy::too_many_arguments)]
fn adam_step(
    p: &mut [f32],
    g: &[f32],
    m: &mut [f32],
    v: &mut [f32],
    step: i32,
    lr: f32,
    weight_decay: f32,
    bw: f32,
) {
    let (b1, b2, eps) = (0.9f32, 0.999f32, 1e-8f32);
    let (c1, c2) = (1.0 - b1.powi(step), 1.0 - b2.powi(step));
    let inv = 1.0 / bw.max(1e-6);
    for k in 0..p.len() {
        let gk = g[k] * inv + weight_decay * p[k];
        m[k] = b1 * m[k] + (1.0 - b1) * gk;
        v[k] = b2 * v[k] + (1.0 - b2) * gk * gk;
        p[k] -= lr * (m[k] / c1) / ((v[k] / c2).sqrt() + eps);
    }
}
