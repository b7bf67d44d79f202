//! Levenberg–Marquardt least squares with a numerical (central-difference) Jacobian, and the
//! parameter covariance from the final Jacobian.
//!
//! Guarantees: [`minimise`] never increases the cost (a step is taken only when it lowers it),
//! keeps fixed parameters exactly at their start values, stops after
//! [`LmParams::max_iterations`], and reports a singular normal matrix as `None` covariance
//! instead of dividing by zero.

use nalgebra::{DMatrix, DVector};

/// Solver parameters. [`Default`] gives the documented values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LmParams {
    /// Most iterations. Default 200.
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction. Default 1e-12.
    pub relative_tolerance: f64,
    /// Initial damping relative to the normal matrix's diagonal. Default 1e-3.
    pub initial_damping: f64,
}

impl Default for LmParams {
    fn default() -> Self {
        LmParams {
            max_iterations: 200,
            relative_tolerance: 1e-12,
            initial_damping: 1e-3,
        }
    }
}

/// The outcome of [`minimise`].
#[derive(Clone, Debug)]
pub struct LmResult {
    /// Final parameters (fixed ones unchanged).
    pub params: Vec<f64>,
    /// Final residuals.
    pub residuals: Vec<f64>,
    /// `(JᵀJ)⁻¹` over the free parameters at the solution, `None` when singular. Index `i`
    /// is the `i`-th free parameter.
    pub covariance_unscaled: Option<DMatrix<f64>>,
    /// Indices of the free parameters, in covariance order.
    pub free: Vec<usize>,
    /// Iterations run.
    pub iterations: usize,
}

impl LmResult {
    /// Square root of the diagonal of `(JᵀJ)⁻¹` for every parameter (0 for fixed ones), or
    /// `None` when the normal matrix was singular.
    pub fn unscaled_std(&self) -> Option<Vec<f64>> {
        let cov = self.covariance_unscaled.as_ref()?;
        let mut out = vec![0.0; self.params.len()];
        for (k, &i) in self.free.iter().enumerate() {
            out[i] = cov[(k, k)].max(0.0).sqrt();
        }
        Some(out)
    }
}

fn cost(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

fn jacobian(
    f: &impl Fn(&[f64], &mut Vec<f64>),
    p: &[f64],
    free: &[usize],
    m: usize,
    scratch: &mut Vec<f64>,
) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(m, free.len());
    let mut q = p.to_vec();
    let mut plus = Vec::with_capacity(m);
    for (col, &i) in free.iter().enumerate() {
        let h = 1e-6 * (1.0 + p[i].abs());
        q[i] = p[i] + h;
        f(&q, &mut plus);
        q[i] = p[i] - h;
        f(&q, scratch);
        q[i] = p[i];
        for row in 0..m.min(plus.len()).min(scratch.len()) {
            j[(row, col)] = (plus[row] - scratch[row]) / (2.0 * h);
        }
    }
    j
}

/// Minimises `Σ r(p)²` over the parameters whose `fixed` flag is false. `f` writes the residuals
/// (always the same count) for a parameter vector; non-finite residuals make a step fail.
pub fn minimise(
    f: impl Fn(&[f64], &mut Vec<f64>),
    start: &[f64],
    fixed: &[bool],
    opts: &LmParams,
) -> LmResult {
    let free: Vec<usize> = (0..start.len())
        .filter(|&i| !fixed.get(i).copied().unwrap_or(false))
        .collect();
    let mut p = start.to_vec();
    let mut r = Vec::new();
    f(&p, &mut r);
    let m = r.len();
    let mut c = cost(&r);
    let mut lambda = opts.initial_damping;
    let mut scratch = Vec::with_capacity(m);
    let mut iterations = 0;
    let mut trial = p.clone();
    let mut r_trial = Vec::with_capacity(m);
    while iterations < opts.max_iterations && !free.is_empty() && c.is_finite() {
        iterations += 1;
        let j = jacobian(&f, &p, &free, m, &mut scratch);
        let jtj = j.transpose() * &j;
        let jtr = j.transpose() * DVector::from_column_slice(&r);
        let mut improved = false;
        let mut converged = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for k in 0..free.len() {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(ch) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let delta = ch.solve(&(-&jtr));
            trial.copy_from_slice(&p);
            for (k, &i) in free.iter().enumerate() {
                trial[i] += delta[k];
            }
            f(&trial, &mut r_trial);
            let ct = cost(&r_trial);
            if ct.is_finite() && ct < c && r_trial.len() == m {
                converged = (c - ct) <= opts.relative_tolerance * c;
                p.copy_from_slice(&trial);
                std::mem::swap(&mut r, &mut r_trial);
                c = ct;
                lambda = (lambda * 0.1).max(1e-15);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved || converged {
            break;
        }
    }
    let covariance_unscaled = if free.is_empty() {
        None
    } else {
        let j = jacobian(&f, &p, &free, m, &mut scratch);
        let jtj = j.transpose() * &j;
        // Cholesky refuses a singular or indefinite matrix instead of dividing by zero.
        jtj.cholesky().map(|ch| ch.inverse())
    };
    LmResult {
        params: p,
        residuals: r,
        covariance_unscaled,
        free,
        iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_an_exponential_and_keeps_fixed_parameters() {
        let xs: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 2.5 * (-1.3 * x).exp() + 0.7).collect();
        let f = |p: &[f64], out: &mut Vec<f64>| {
            out.clear();
            out.extend(
                xs.iter()
                    .zip(&ys)
                    .map(|(x, y)| p[0] * (p[1] * x).exp() + p[2] - y),
            );
        };
        let r = minimise(
            f,
            &[1.0, -0.5, 0.7],
            &[false, false, true],
            &LmParams::default(),
        );
        assert!((r.params[0] - 2.5).abs() < 1e-6 && (r.params[1] + 1.3).abs() < 1e-6);
        assert_eq!(r.params[2], 0.7);
        assert!(r.covariance_unscaled.is_some());
        assert_eq!(r.unscaled_std().unwrap()[2], 0.0);
    }
}
