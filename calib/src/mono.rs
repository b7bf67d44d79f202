//! Mono calibration of a planar target: a homography per view (normalised DLT), Zhang's
//! closed-form intrinsics from them, poses from the homographies, then Levenberg–Marquardt on
//! intrinsics, distortion and every pose together, minimising reprojection error.
//!
//! Guarantees: [`calibrate`] either returns a calibration whose parameters are all finite with
//! positive focal lengths, or a [`CalibError`] naming the view or the condition that failed — at
//! least [`MIN_VIEWS`] views, at least 4 points per view, planar targets (`Z = 0`), views whose
//! orientations differ enough to determine the intrinsics (Zhang's system well conditioned),
//! and a non-singular final Jacobian (needed for the uncertainties).
//!
//! Figures reported (Bouguet's and OpenCV's definitions): `rms_px` is
//! `sqrt(Σ|e|² / N_points)` (OpenCV's `calibrateCamera` return value); the uncertainties are
//! 3σ with `σ² = σ_px² · diag((JᵀJ)⁻¹)` where `σ_px` is the residual RMS per image coordinate
//! (Bouguet's `std(ex(:))`, i.e. `rms_px / √2` for a zero-mean residual).

use crate::lm::{self, LmParams};
use crate::model::{
    IntrinsicParams, N_INTRINSIC, Pose, project, rotation_from_vector, vector_from_rotation,
};
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::fmt;

/// Fewest views a calibration accepts (Zhang's method needs three general views).
pub const MIN_VIEWS: usize = 3;
/// Fewest points per view (a homography needs four).
pub const MIN_POINTS_PER_VIEW: usize = 4;

/// One view of a planar target: object points (`Z = 0`, any unit) and their pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// A name for messages (the image file, or `view 3` of a CSV).
    pub name: String,
    /// Object points; `Z` must be 0.
    pub object: Vec<[f64; 3]>,
    /// Image points, pixels.
    pub image: Vec<[f64; 2]>,
}

/// What the calibration estimates. [`Default`]: everything but skew, like OpenCV's
/// `calibrateCamera` default flags and Bouguet's default `est_alpha = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibOptions {
    /// Which of `[k1, k2, p1, p2, k3]` are estimated; the others are held at zero.
    /// Default all five.
    pub estimate_distortion: [bool; 5],
    /// Estimate the skew too (else held at zero). Default false.
    pub estimate_skew: bool,
    /// An explicit extra gate, off by default (0): Zhang's system must have `σ_{n−1} / σ_1`
    /// above this (normalised coordinates). Measured: 0.013 for all-parallel synthetic views
    /// with 0.1 px noise, 0.19 for the 13 views of Bouguet's stereo example. Whether views
    /// determine the intrinsics is decided by [`CalibOptions::max_relative_3sigma`].
    pub min_view_diversity: f64,
    /// Refuse the views when the 3σ of fx or fy exceeds this fraction of its value, or the 3σ
    /// of cx or cy this fraction of half the image width or height: the views do not determine
    /// that parameter. Default 0.10 (a focal length known to ±10 % scales every depth by as
    /// much; all-parallel synthetic views, whose focal length only the distortion and the
    /// noise-free perspective constrain, measure 13 %).
    pub max_relative_3sigma: f64,
    /// Calibrate, with a warning naming the parameter, when a 3σ exceeds this fraction (and not
    /// `max_relative_3sigma`). Default 0.03 (Bouguet's 13 views measure below 1 %).
    pub warn_relative_3sigma: f64,
    /// The gates judge the 3σ at no less than this corner noise (σ per axis, pixels): points
    /// that fit better than real corners can (e.g. exact synthetic ones) would otherwise make
    /// any set look determined. Default 0.1.
    pub gate_noise_floor_px: f64,
    /// The optimiser's settings.
    pub lm: LmParams,
}

impl Default for CalibOptions {
    fn default() -> Self {
        CalibOptions {
            estimate_distortion: [true; 5],
            estimate_skew: false,
            min_view_diversity: 0.0,
            max_relative_3sigma: 0.10,
            warn_relative_3sigma: 0.03,
            gate_noise_floor_px: 0.1,
            lm: LmParams::default(),
        }
    }
}

impl CalibOptions {
    /// Checks the gates: finite, `0 ≤ min_view_diversity < 1`,
    /// `0 < warn_relative_3sigma ≤ max_relative_3sigma`.
    pub fn check(&self) -> Result<(), CalibError> {
        let bad = |name: &'static str, value: f64, allowed: &'static str| {
            Err(CalibError::BadOption {
                name,
                value,
                allowed,
            })
        };
        if !(self.min_view_diversity.is_finite() && (0.0..1.0).contains(&self.min_view_diversity)) {
            return bad("min_view_diversity", self.min_view_diversity, "[0, 1)");
        }
        if !(self.max_relative_3sigma.is_finite() && self.max_relative_3sigma > 0.0) {
            return bad("max_relative_3sigma", self.max_relative_3sigma, "(0, ∞)");
        }
        if !(self.warn_relative_3sigma.is_finite()
            && self.warn_relative_3sigma > 0.0
            && self.warn_relative_3sigma <= self.max_relative_3sigma)
        {
            return bad(
                "warn_relative_3sigma",
                self.warn_relative_3sigma,
                "(0, max_relative_3sigma]",
            );
        }
        if !(self.gate_noise_floor_px.is_finite() && self.gate_noise_floor_px >= 0.0) {
            return bad("gate_noise_floor_px", self.gate_noise_floor_px, "[0, ∞)");
        }
        Ok(())
    }

    /// The `fixed` flags of the ten intrinsic parameters.
    pub fn fixed_intrinsics(&self) -> [bool; N_INTRINSIC] {
        let d = self.estimate_distortion;
        [
            false,
            false,
            false,
            false,
            !self.estimate_skew,
            !d[0],
            !d[1],
            !d[2],
            !d[3],
            !d[4],
        ]
    }
}

/// Why a calibration failed.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CalibError {
    /// Too few views.
    TooFewViews {
        /// Views given.
        found: usize,
        /// Views needed.
        needed: usize,
    },
    /// A view has too few points, or object and image counts differ.
    BadView {
        /// The view's name.
        view: String,
        /// What is wrong.
        what: String,
    },
    /// The views do not determine the intrinsics (e.g. all parallel).
    Degenerate(String),
    /// The optimisation ended with non-finite or invalid parameters.
    Diverged(String),
    /// A [`CalibOptions`] value is out of range.
    BadOption {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
}

impl fmt::Display for CalibError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CalibError::TooFewViews { found, needed } => {
                write!(
                    f,
                    "{found} usable views, calibration needs at least {needed}: fewer do not \
                     determine fx, fy, cx and cy"
                )
            }
            CalibError::BadView { view, what } => write!(f, "{view}: {what}"),
            CalibError::Degenerate(w) => write!(f, "degenerate views: {w}"),
            CalibError::Diverged(w) => write!(f, "calibration failed: {w}"),
            CalibError::BadOption {
                name,
                value,
                allowed,
            } => write!(
                f,
                "calibration option {name} = {value} is outside {allowed}"
            ),
        }
    }
}

impl std::error::Error for CalibError {}

/// A mono calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraCalibration {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The intrinsics.
    pub intrinsics: IntrinsicParams,
    /// 3σ of each intrinsic (0 for a fixed one).
    pub uncertainty_3sigma: IntrinsicParams,
    /// `sqrt(Σ|e|² / N_points)`, pixels.
    pub rms_px: f64,
    /// The same per view.
    pub per_view_rms_px: Vec<f64>,
    /// The board pose in each view.
    pub poses: Vec<Pose>,
    /// The options used.
    pub options: CalibOptions,
    /// Optimiser iterations.
    pub iterations: usize,
    /// Parameters the views determine only loosely (3σ above
    /// [`CalibOptions::warn_relative_3sigma`]), one line each.
    pub warnings: Vec<String>,
}

/// The intrinsics the uncertainty gate judges, with the reference each 3σ is a fraction of:
/// `(name, value, 3σ, reference)`.
fn judged(
    k: &IntrinsicParams,
    unc: &IntrinsicParams,
    width: u32,
    height: u32,
) -> [(&'static str, f64, f64, f64); 4] {
    [
        ("fx", k.fx, unc.fx, k.fx.abs()),
        ("fy", k.fy, unc.fy, k.fy.abs()),
        ("cx", k.cx, unc.cx, 0.5 * width as f64),
        ("cy", k.cy, unc.cy, 0.5 * height as f64),
    ]
}

/// The uncertainty gate: `Err` naming every parameter whose 3σ is above
/// `max_relative_3sigma` of its reference, else the warnings for those above
/// `warn_relative_3sigma`. `unc` is the 3σ at the fit's noise `sigma_px`; the gate scales it to
/// [`CalibOptions::gate_noise_floor_px`] when the fit is better than that.
pub fn judge_uncertainty(
    k: &IntrinsicParams,
    unc: &IntrinsicParams,
    sigma_px: f64,
    width: u32,
    height: u32,
    opts: &CalibOptions,
) -> Result<Vec<String>, CalibError> {
    let floor = opts.gate_noise_floor_px;
    let scale = if sigma_px < floor {
        floor / sigma_px.max(1e-300)
    } else {
        1.0
    };
    let at = if scale > 1.0 {
        format!(" at {floor} px corner noise")
    } else {
        String::new()
    };
    let unc = &IntrinsicParams::from_slice(&unc.to_array().map(|u| u * scale)).unwrap_or(*unc);
    let line = |(name, value, u, r): (&str, f64, f64, f64)| {
        format!(
            "{name} = {value:.2} ± {u:.2} px (3σ{at}, {:.1} % of {})",
            100.0 * u / r,
            if name.starts_with('f') {
                "the value".to_string()
            } else {
                format!("half the image, {r:.0} px")
            }
        )
    };
    let j = judged(k, unc, width, height);
    let weak: Vec<String> = j
        .iter()
        .filter(|(_, _, u, r)| !(*u <= opts.max_relative_3sigma * r))
        .map(|&x| line(x))
        .collect();
    if !weak.is_empty() {
        return Err(CalibError::Degenerate(format!(
            "the views do not determine {} (limit {:.0} %); tilt the board differently between \
             views",
            weak.join(", "),
            100.0 * opts.max_relative_3sigma
        )));
    }
    Ok(j.iter()
        .filter(|(_, _, u, r)| *u > opts.warn_relative_3sigma * r)
        .map(|&x| {
            format!(
                "{} is only loosely determined by these views (warning above {:.0} %)",
                line(x),
                100.0 * opts.warn_relative_3sigma
            )
        })
        .collect())
}

/// Checks views: count, sizes, planarity.
pub(crate) fn check_views(views: &[View]) -> Result<(), CalibError> {
    if views.len() < MIN_VIEWS {
        return Err(CalibError::TooFewViews {
            found: views.len(),
            needed: MIN_VIEWS,
        });
    }
    for v in views {
        let bad = |what: String| CalibError::BadView {
            view: v.name.clone(),
            what,
        };
        if v.object.len() != v.image.len() {
            return Err(bad(format!(
                "{} object points but {} image points",
                v.object.len(),
                v.image.len()
            )));
        }
        if v.object.len() < MIN_POINTS_PER_VIEW {
            return Err(bad(format!(
                "{} points, a view needs at least {MIN_POINTS_PER_VIEW}",
                v.object.len()
            )));
        }
        if v.object
            .iter()
            .flatten()
            .chain(v.image.iter().flatten())
            .any(|x| !x.is_finite())
        {
            return Err(bad("a coordinate is not finite".into()));
        }
        if let Some(p) = v.object.iter().find(|p| p[2] != 0.0) {
            return Err(bad(format!(
                "object point ({}, {}, {}) is off the plane Z = 0 (planar targets only)",
                p[0], p[1], p[2]
            )));
        }
    }
    Ok(())
}

/// Similarity normalising points to centroid 0 and mean distance √2 (Hartley).
fn normaliser(pts: impl Iterator<Item = [f64; 2]> + Clone) -> Matrix3<f64> {
    let n = pts.clone().count().max(1) as f64;
    let (sx, sy) = pts
        .clone()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0], b + p[1]));
    let (mx, my) = (sx / n, sy / n);
    let d = pts
        .map(|p| ((p[0] - mx).powi(2) + (p[1] - my).powi(2)).sqrt())
        .sum::<f64>()
        / n;
    let s = if d > 1e-12 {
        std::f64::consts::SQRT_2 / d
    } else {
        1.0
    };
    Matrix3::new(s, 0.0, -s * mx, 0.0, s, -s * my, 0.0, 0.0, 1.0)
}

/// The homography `pixel ~ H · (X, Y, 1)` of one view by the normalised DLT; `None` when the
/// points are degenerate (collinear).
pub fn homography(object: &[[f64; 3]], image: &[[f64; 2]]) -> Option<Matrix3<f64>> {
    let n = object.len().min(image.len());
    if n < 4 {
        return None;
    }
    let to = normaliser(object.iter().map(|p| [p[0], p[1]]));
    let ti = normaliser(image.iter().copied());
    let mut a = DMatrix::<f64>::zeros(2 * n, 9);
    for k in 0..n {
        let o = to * Vector3::new(object[k][0], object[k][1], 1.0);
        let i = ti * Vector3::new(image[k][0], image[k][1], 1.0);
        let (x, y) = (o.x, o.y);
        let (u, v) = (i.x, i.y);
        let r0 = [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u];
        let r1 = [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v];
        for c in 0..9 {
            a[(2 * k, c)] = r0[c];
            a[(2 * k + 1, c)] = r1[c];
        }
    }
    let ata = a.transpose() * a;
    let eig = ata.symmetric_eigen();
    let (imin, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    // The second smallest eigenvalue must be clearly non-zero (rank 8).
    let mut ev: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    if !(ev[1] > 1e-10 * ev[8].max(1e-300)) {
        return None;
    }
    let h = eig.eigenvectors.column(imin);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let h = ti.try_inverse()? * hn * to;
    let s = h[(2, 2)];
    let h = if s.abs() > 1e-300 { h / s } else { h };
    h.iter().all(|v| v.is_finite()).then_some(h)
}

/// Zhang's linear system `V b = 0` in coordinates normalised by the image size: its singular
/// values, largest first, the singular vector of the smallest (`b`, 5 or 6 values), and the
/// normalising matrix.
struct ZhangSystem {
    singular_values: Vec<f64>,
    b: Vec<f64>,
    nrm: Matrix3<f64>,
}

impl ZhangSystem {
    /// `σ_{n−1} / σ_1`.
    fn diversity(&self) -> f64 {
        let n = self.singular_values.len();
        self.singular_values[n - 2] / self.singular_values[0].max(1e-300)
    }
}

fn zhang_system(
    hs: &[Matrix3<f64>],
    width: u32,
    height: u32,
    estimate_skew: bool,
) -> Result<ZhangSystem, CalibError> {
    if hs.len() < MIN_VIEWS {
        return Err(CalibError::TooFewViews {
            found: hs.len(),
            needed: MIN_VIEWS,
        });
    }
    let s = 2.0 / (width as f64 + height as f64).max(1.0);
    let nrm = Matrix3::new(
        s,
        0.0,
        -s * width as f64 * 0.5,
        0.0,
        s,
        -s * height as f64 * 0.5,
        0.0,
        0.0,
        1.0,
    );
    let cols = if estimate_skew { 6 } else { 5 };
    let mut v = DMatrix::<f64>::zeros(2 * hs.len(), cols);
    for (k, h) in hs.iter().enumerate() {
        let h = nrm * h;
        let h = h / h.norm();
        let vij = |i: usize, j: usize| -> [f64; 6] {
            [
                h[(0, i)] * h[(0, j)],
                h[(0, i)] * h[(1, j)] + h[(1, i)] * h[(0, j)],
                h[(1, i)] * h[(1, j)],
                h[(2, i)] * h[(0, j)] + h[(0, i)] * h[(2, j)],
                h[(2, i)] * h[(1, j)] + h[(1, i)] * h[(2, j)],
                h[(2, i)] * h[(2, j)],
            ]
        };
        let v12 = vij(0, 1);
        let v11 = vij(0, 0);
        let v22 = vij(1, 1);
        let pick = |row: [f64; 6]| -> Vec<f64> {
            if estimate_skew {
                row.to_vec()
            } else {
                vec![row[0], row[2], row[3], row[4], row[5]]
            }
        };
        let r0 = pick(v12);
        let r1 = pick([
            v11[0] - v22[0],
            v11[1] - v22[1],
            v11[2] - v22[2],
            v11[3] - v22[3],
            v11[4] - v22[4],
            v11[5] - v22[5],
        ]);
        for c in 0..cols {
            v[(2 * k, c)] = r0[c];
            v[(2 * k + 1, c)] = r1[c];
        }
    }
    let svd = v.svd(false, true);
    let vt = svd
        .v_t
        .ok_or_else(|| CalibError::Degenerate("SVD of Zhang's system failed".into()))?;
    let sv = &svd.singular_values;
    let mut order: Vec<usize> = (0..cols).collect();
    order.sort_by(|&a, &b| sv[b].total_cmp(&sv[a]));
    Ok(ZhangSystem {
        singular_values: order.iter().map(|&i| sv[i]).collect(),
        b: vt.row(order[cols - 1]).iter().copied().collect(),
        nrm,
    })
}

/// How different the board orientations are: `σ_{n−1} / σ_1` of Zhang's system (0 when the
/// views leave the intrinsics undetermined, e.g. all parallel without noise). The
/// [`CalibOptions::min_view_diversity`] gate compares this.
pub fn view_diversity(
    hs: &[Matrix3<f64>],
    width: u32,
    height: u32,
    estimate_skew: bool,
) -> Result<f64, CalibError> {
    Ok(zhang_system(hs, width, height, estimate_skew)?.diversity())
}

/// Zhang's closed-form intrinsics from homographies (computed in coordinates normalised by the
/// image size so the system is well scaled). Zero skew is imposed unless `estimate_skew`.
pub fn zhang_intrinsics(
    hs: &[Matrix3<f64>],
    width: u32,
    height: u32,
    estimate_skew: bool,
    min_view_diversity: f64,
) -> Result<IntrinsicParams, CalibError> {
    let z = zhang_system(hs, width, height, estimate_skew)?;
    let cols = z.singular_values.len();
    let nrm = z.nrm;
    let diversity = z.diversity();
    if !(diversity > min_view_diversity) {
        return Err(CalibError::Degenerate(format!(
            "the board orientations are too alike to determine the intrinsics (Zhang's system \
             σ{}/σ1 = {diversity:.3} ≤ {min_view_diversity}); tilt the board differently \
             between views",
            cols - 1
        )));
    }
    let b = &z.b;
    let mut bb = if estimate_skew {
        [b[0], b[1], b[2], b[3], b[4], b[5]]
    } else {
        [b[0], 0.0, b[1], b[2], b[3], b[4]]
    };
    if bb[0] < 0.0 {
        bb.iter_mut().for_each(|x| *x = -*x);
    }
    let [b11, b12, b22, b13, b23, b33] = bb;
    let den = b11 * b22 - b12 * b12;
    let degenerate = || {
        CalibError::Degenerate(
            "Zhang's closed form has no positive-definite solution (views too alike, e.g. all \
             parallel, or too noisy)"
                .into(),
        )
    };
    if !(den > 0.0 && b11 > 0.0) {
        return Err(degenerate());
    }
    let v0 = (b12 * b13 - b11 * b23) / den;
    let lambda = b33 - (b13 * b13 + v0 * (b12 * b13 - b11 * b23)) / b11;
    let alpha2 = lambda / b11;
    let beta2 = lambda * b11 / den;
    if !(alpha2 > 0.0 && beta2 > 0.0) {
        return Err(degenerate());
    }
    let alpha = alpha2.sqrt();
    let beta = beta2.sqrt();
    let gamma = -b12 * alpha2 * beta / lambda;
    let u0 = gamma * v0 / beta - b13 * alpha2 / lambda;
    // K_pixel = N⁻¹ K_normalised.
    let kn = Matrix3::new(alpha, gamma, u0, 0.0, beta, v0, 0.0, 0.0, 1.0);
    let k = nrm.try_inverse().ok_or_else(degenerate)? * kn;
    let out = IntrinsicParams {
        fx: k[(0, 0)],
        fy: k[(1, 1)],
        cx: k[(0, 2)],
        cy: k[(1, 2)],
        skew: if estimate_skew { k[(0, 1)] } else { 0.0 },
        distortion: [0.0; 5],
    };
    if !(out.fx > 0.0 && out.fy > 0.0 && out.to_array().iter().all(|v| v.is_finite())) {
        return Err(degenerate());
    }
    Ok(out)
}

/// Focal lengths with the principal point held at the image centre (OpenCV's
/// `initIntrinsicParams2D`): per homography, `h1ᵀ A h2 = 0` and `h1ᵀ A h1 = h2ᵀ A h2` with
/// `A = diag(1/fx², 1/fy², 1)`, solved by least squares. `None` when they have no positive
/// solution.
pub fn centred_focal_intrinsics(
    hs: &[Matrix3<f64>],
    width: u32,
    height: u32,
) -> Option<IntrinsicParams> {
    let (cx, cy) = (0.5 * width as f64, 0.5 * height as f64);
    let shift = Matrix3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
    let mut a = DMatrix::<f64>::zeros(2 * hs.len(), 2);
    let mut b = nalgebra::DVector::<f64>::zeros(2 * hs.len());
    for (k, h) in hs.iter().enumerate() {
        let h = shift * h;
        let h = h / h.norm();
        let (h1, h2) = (h.column(0), h.column(1));
        a[(2 * k, 0)] = h1[0] * h2[0];
        a[(2 * k, 1)] = h1[1] * h2[1];
        b[2 * k] = -h1[2] * h2[2];
        a[(2 * k + 1, 0)] = h1[0] * h1[0] - h2[0] * h2[0];
        a[(2 * k + 1, 1)] = h1[1] * h1[1] - h2[1] * h2[1];
        b[2 * k + 1] = -(h1[2] * h1[2] - h2[2] * h2[2]);
    }
    let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
    if !(x[0] > 0.0 && x[1] > 0.0) {
        return None;
    }
    let out = IntrinsicParams {
        fx: 1.0 / x[0].sqrt(),
        fy: 1.0 / x[1].sqrt(),
        cx,
        cy,
        skew: 0.0,
        distortion: [0.0; 5],
    };
    out.to_array().iter().all(|v| v.is_finite()).then_some(out)
}

/// The camera matrix of intrinsics.
pub fn camera_matrix(k: &IntrinsicParams) -> Matrix3<f64> {
    Matrix3::new(k.fx, k.skew, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0)
}

/// The board pose from a homography and the camera matrix (board in front of the camera).
pub fn pose_from_homography(h: &Matrix3<f64>, k: &IntrinsicParams) -> Option<Pose> {
    let kinv = camera_matrix(k).try_inverse()?;
    let m = kinv * h;
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    let n = c0.norm();
    if !(n > 1e-300) {
        return None;
    }
    let mut lam = 1.0 / n;
    if c2[2] * lam < 0.0 {
        lam = -lam;
    }
    let r1 = c0 * lam;
    let r2 = c1 * lam;
    let r3 = r1.cross(&r2);
    let t = c2 * lam;
    let r = Matrix3::from_columns(&[r1, r2, r3]);
    let svd = r.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut rot = u * vt;
    if rot.determinant() < 0.0 {
        let mut u2 = u;
        u2.column_mut(2).neg_mut();
        rot = u2 * vt;
    }
    Some(Pose {
        rotation_vector: vector_from_rotation(&rot),
        translation: [t[0], t[1], t[2]],
    })
}

/// Reprojection residuals `(u_proj − u, v_proj − v)` of one view, appended to `out`. A point
/// behind the camera gives a large residual so the optimiser rejects that step.
pub(crate) fn view_residuals(
    k: &IntrinsicParams,
    rv: [f64; 3],
    t: [f64; 3],
    v: &View,
    out: &mut Vec<f64>,
) {
    let r = rotation_from_vector(rv);
    for (o, i) in v.object.iter().zip(&v.image) {
        match project(k, &r, &t, o) {
            Some(p) => {
                out.push(p[0] - i[0]);
                out.push(p[1] - i[1]);
            }
            None => {
                out.push(1e6);
                out.push(1e6);
            }
        }
    }
}

/// RMS of residual pairs.
pub(crate) fn rms_of(r: &[f64]) -> f64 {
    let n = (r.len() / 2).max(1) as f64;
    (r.iter().map(|x| x * x).sum::<f64>() / n).sqrt()
}

pub(crate) fn pose_slice(p: &[f64]) -> ([f64; 3], [f64; 3]) {
    let g = |i: usize| p.get(i).copied().unwrap_or(0.0);
    ([g(0), g(1), g(2)], [g(3), g(4), g(5)])
}

/// Per-view RMS from the stacked residuals of `views`.
pub(crate) fn per_view_rms(views: &[View], residuals: &[f64]) -> Vec<f64> {
    let mut at = 0;
    views
        .iter()
        .map(|v| {
            let n = 2 * v.object.len();
            let r = residuals.get(at..at + n).unwrap_or(&[]);
            at += n;
            rms_of(r)
        })
        .collect()
}

/// Calibrates one camera from planar views; see the module doc.
pub fn calibrate(
    views: &[View],
    width: u32,
    height: u32,
    opts: &CalibOptions,
) -> Result<CameraCalibration, CalibError> {
    check_views(views)?;
    if width == 0 || height == 0 {
        return Err(CalibError::Degenerate(format!(
            "image size {width}x{height} is empty"
        )));
    }
    let mut hs = Vec::with_capacity(views.len());
    for v in views {
        hs.push(
            homography(&v.object, &v.image).ok_or_else(|| CalibError::BadView {
                view: v.name.clone(),
                what: "points are collinear or degenerate: no homography".into(),
            })?,
        );
    }
    opts.check()?;
    let k0 = match zhang_intrinsics(
        &hs,
        width,
        height,
        opts.estimate_skew,
        opts.min_view_diversity,
    ) {
        Ok(k) => k,
        // Without the explicit gate a failed closed form is not yet a refusal: start from the
        // image centre instead and let the final uncertainty decide.
        Err(CalibError::Degenerate(why)) if opts.min_view_diversity == 0.0 => {
            centred_focal_intrinsics(&hs, width, height).ok_or(CalibError::Degenerate(format!(
                "{why}; with the principal point at the image centre the focal lengths fx, fy \
                 are not determined either"
            )))?
        }
        Err(e) => return Err(e),
    };
    let mut p: Vec<f64> = k0.to_array().to_vec();
    for (h, v) in hs.iter().zip(views) {
        let pose = pose_from_homography(h, &k0).ok_or_else(|| CalibError::BadView {
            view: v.name.clone(),
            what: "no pose from its homography".into(),
        })?;
        p.extend(pose.rotation_vector);
        p.extend(pose.translation);
    }
    let mut fixed = opts.fixed_intrinsics().to_vec();
    fixed.extend(std::iter::repeat_n(false, 6 * views.len()));
    let f = |q: &[f64], out: &mut Vec<f64>| {
        out.clear();
        let Some(k) = IntrinsicParams::from_slice(q) else {
            return;
        };
        for (i, v) in views.iter().enumerate() {
            let (rv, t) = pose_slice(&q[N_INTRINSIC + 6 * i..]);
            view_residuals(&k, rv, t, v, out);
        }
    };
    let res = lm::minimise(f, &p, &fixed, &opts.lm);
    let k = IntrinsicParams::from_slice(&res.params)
        .ok_or_else(|| CalibError::Diverged("parameter vector too short".into()))?;
    if !(k.fx > 0.0 && k.fy > 0.0 && res.params.iter().all(|v| v.is_finite())) {
        return Err(CalibError::Diverged(format!(
            "non-physical intrinsics fx {} fy {}",
            k.fx, k.fy
        )));
    }
    let std = res.unscaled_std().ok_or_else(|| {
        CalibError::Degenerate("the final Jacobian is singular: parameters not determined".into())
    })?;
    let sigma_px = (res.residuals.iter().map(|x| x * x).sum::<f64>()
        / res.residuals.len().max(1) as f64)
        .sqrt();
    let unc: Vec<f64> = std.iter().map(|s| 3.0 * sigma_px * s).collect();
    let uncertainty_3sigma = IntrinsicParams::from_slice(&unc)
        .ok_or_else(|| CalibError::Diverged("uncertainty vector too short".into()))?;
    let warnings = judge_uncertainty(&k, &uncertainty_3sigma, sigma_px, width, height, opts)?;
    let poses = (0..views.len())
        .map(|i| {
            let (rv, t) = pose_slice(&res.params[N_INTRINSIC + 6 * i..]);
            Pose {
                rotation_vector: rv,
                translation: t,
            }
        })
        .collect();
    Ok(CameraCalibration {
        width,
        height,
        intrinsics: k,
        uncertainty_3sigma,
        rms_px: rms_of(&res.residuals),
        per_view_rms_px: per_view_rms(views, &res.residuals),
        poses,
        options: *opts,
        iterations: res.iterations,
        warnings,
    })
}
