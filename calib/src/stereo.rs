//! Stereo calibration: the pose of the right camera relative to the left,
//! `X_right = R · X_left + T`, from views of the same board seen by both cameras.
//!
//! `R`, `T` start from the per-view mono poses (`R_i = R_r,i R_l,iᵀ`, `T_i = t_r,i − R_i t_l,i`,
//! the component-wise median over views, as OpenCV does) and are refined by Levenberg–Marquardt
//! together with the left board poses and — unless [`StereoOptions::fix_intrinsics`] — both
//! cameras' intrinsics, minimising the reprojection error in both images.
//!
//! Guarantees: [`calibrate`] returns finite parameters with positive focal lengths or a
//! [`CalibError`]; `rms_px` is `sqrt(Σ|e|² / N)` over the points of both cameras (OpenCV's
//! `stereoCalibrate` return value); uncertainties are 3σ as in [`crate::mono`].

use crate::lm::{self, LmParams};
use crate::model::{IntrinsicParams, N_INTRINSIC, rotation_from_vector, vector_from_rotation};
use crate::mono::{
    CalibError, CameraCalibration, MIN_VIEWS, View, check_views, per_view_rms, pose_slice, rms_of,
    view_residuals,
};

/// Stereo options. [`Default`]: intrinsics refined jointly (as the OpenCV reference).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StereoOptions {
    /// Keep both cameras' intrinsics at their mono values. Default false.
    pub fix_intrinsics: bool,
    /// The optimiser's settings.
    pub lm: LmParams,
}

/// A stereo calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct StereoCalibration {
    /// The left camera after joint refinement (its `poses` are the board poses of the pairs).
    pub left: CameraCalibration,
    /// The right camera after joint refinement (its `poses` follow from the left and `R`, `T`).
    pub right: CameraCalibration,
    /// Rotation vector of `R` (left → right).
    pub rotation_vector: [f64; 3],
    /// `T`, in the object points' unit.
    pub translation: [f64; 3],
    /// 3σ of the rotation vector's components.
    pub rotation_vector_3sigma: [f64; 3],
    /// 3σ of `T`'s components.
    pub translation_3sigma: [f64; 3],
    /// `sqrt(Σ|e|² / N)` over both cameras' points, pixels.
    pub rms_px: f64,
    /// Per pair, over both cameras' points.
    pub per_view_rms_px: Vec<f64>,
    /// Optimiser iterations.
    pub iterations: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Calibrates the pair. `left_views[i]` and `right_views[i]` are the same board pose;
/// `left_mono`, `right_mono` are mono calibrations whose `poses[i]` belong to those views.
pub fn calibrate(
    left_views: &[View],
    right_views: &[View],
    left_mono: &CameraCalibration,
    right_mono: &CameraCalibration,
    opts: &StereoOptions,
) -> Result<StereoCalibration, CalibError> {
    let n = left_views.len();
    if right_views.len() != n {
        return Err(CalibError::BadView {
            view: "stereo".into(),
            what: format!(
                "{n} left views but {} right views: views must come in pairs",
                right_views.len()
            ),
        });
    }
    if n < MIN_VIEWS {
        return Err(CalibError::TooFewViews {
            found: n,
            needed: MIN_VIEWS,
        });
    }
    check_views(left_views)?;
    check_views(right_views)?;
    if left_mono.poses.len() < n || right_mono.poses.len() < n {
        return Err(CalibError::Diverged(
            "mono calibrations have fewer poses than views".into(),
        ));
    }
    // Initial R, T: medians over the views.
    let mut rvs = [Vec::new(), Vec::new(), Vec::new()];
    let mut ts = [Vec::new(), Vec::new(), Vec::new()];
    for i in 0..n {
        let (l, r) = (&left_mono.poses[i], &right_mono.poses[i]);
        let rl = rotation_from_vector(l.rotation_vector);
        let rr = rotation_from_vector(r.rotation_vector);
        let ri = rr * rl.transpose();
        let tl = nalgebra::Vector3::from(l.translation);
        let tr = nalgebra::Vector3::from(r.translation);
        let ti = tr - ri * tl;
        let rv = vector_from_rotation(&ri);
        for c in 0..3 {
            rvs[c].push(rv[c]);
            ts[c].push(ti[c]);
        }
    }
    let rv0: [f64; 3] = [0, 1, 2].map(|c| median(rvs[c].clone()));
    let t0: [f64; 3] = [0, 1, 2].map(|c| median(ts[c].clone()));
    // Layout: left intrinsics, right intrinsics, R, T, left pose per view.
    let mut p: Vec<f64> = left_mono.intrinsics.to_array().to_vec();
    p.extend(right_mono.intrinsics.to_array());
    p.extend(rv0);
    p.extend(t0);
    for pose in &left_mono.poses[..n] {
        p.extend(pose.rotation_vector);
        p.extend(pose.translation);
    }
    let mut fixed = Vec::with_capacity(p.len());
    for mono in [left_mono, right_mono] {
        let f = mono.options.fixed_intrinsics();
        fixed.extend(f.iter().map(|&x| x || opts.fix_intrinsics));
    }
    fixed.extend(std::iter::repeat_n(false, 6 + 6 * n));
    let base = 2 * N_INTRINSIC + 6;
    let f = |q: &[f64], out: &mut Vec<f64>| {
        out.clear();
        let (Some(kl), Some(kr)) = (
            IntrinsicParams::from_slice(q),
            IntrinsicParams::from_slice(&q[N_INTRINSIC..]),
        ) else {
            return;
        };
        let (rs, ts) = pose_slice(&q[2 * N_INTRINSIC..]);
        let r = rotation_from_vector(rs);
        let tv = nalgebra::Vector3::from(ts);
        for i in 0..n {
            let (rv, t) = pose_slice(&q[base + 6 * i..]);
            view_residuals(&kl, rv, t, &left_views[i], out);
            let rl = rotation_from_vector(rv);
            let rr = r * rl;
            let tr = r * nalgebra::Vector3::from(t) + tv;
            view_residuals(
                &kr,
                vector_from_rotation(&rr),
                [tr[0], tr[1], tr[2]],
                &right_views[i],
                out,
            );
        }
    };
    let res = lm::minimise(f, &p, &fixed, &opts.lm);
    let q = &res.params;
    let (Some(kl), Some(kr)) = (
        IntrinsicParams::from_slice(q),
        IntrinsicParams::from_slice(&q[N_INTRINSIC..]),
    ) else {
        return Err(CalibError::Diverged("parameter vector too short".into()));
    };
    if !(kl.fx > 0.0
        && kl.fy > 0.0
        && kr.fx > 0.0
        && kr.fy > 0.0
        && q.iter().all(|v| v.is_finite()))
    {
        return Err(CalibError::Diverged(
            "non-physical stereo parameters".into(),
        ));
    }
    let std = res.unscaled_std().ok_or_else(|| {
        CalibError::Degenerate("the stereo Jacobian is singular: R, T not determined".into())
    })?;
    let sigma_px = (res.residuals.iter().map(|x| x * x).sum::<f64>()
        / res.residuals.len().max(1) as f64)
        .sqrt();
    let unc: Vec<f64> = std.iter().map(|s| 3.0 * sigma_px * s).collect();
    // Split residuals per camera and per pair.
    let mut lres = Vec::new();
    let mut rres = Vec::new();
    let mut pair_rms = Vec::with_capacity(n);
    let mut at = 0;
    for i in 0..n {
        let nl = 2 * left_views[i].object.len();
        let nr = 2 * right_views[i].object.len();
        let l = res.residuals.get(at..at + nl).unwrap_or(&[]);
        let r = res.residuals.get(at + nl..at + nl + nr).unwrap_or(&[]);
        lres.extend_from_slice(l);
        rres.extend_from_slice(r);
        let both: Vec<f64> = l.iter().chain(r).copied().collect();
        pair_rms.push(rms_of(&both));
        at += nl + nr;
    }
    let (rs, ts) = pose_slice(&q[2 * N_INTRINSIC..]);
    let r = rotation_from_vector(rs);
    let tv = nalgebra::Vector3::from(ts);
    let left_poses: Vec<crate::model::Pose> = (0..n)
        .map(|i| {
            let (rv, t) = pose_slice(&q[base + 6 * i..]);
            crate::model::Pose {
                rotation_vector: rv,
                translation: t,
            }
        })
        .collect();
    let right_poses = left_poses
        .iter()
        .map(|pl| {
            let rr = r * rotation_from_vector(pl.rotation_vector);
            let tr = r * nalgebra::Vector3::from(pl.translation) + tv;
            crate::model::Pose {
                rotation_vector: vector_from_rotation(&rr),
                translation: [tr[0], tr[1], tr[2]],
            }
        })
        .collect();
    let unc_l = IntrinsicParams::from_slice(&unc)
        .ok_or_else(|| CalibError::Diverged("uncertainty vector too short".into()))?;
    let unc_r = IntrinsicParams::from_slice(&unc[N_INTRINSIC..])
        .ok_or_else(|| CalibError::Diverged("uncertainty vector too short".into()))?;
    let g = |i: usize| unc.get(2 * N_INTRINSIC + i).copied().unwrap_or(0.0);
    let (lm, rm) = (&left_mono.options, &right_mono.options);
    let judge = crate::mono::judge_uncertainty;
    let warn_l = judge(&kl, &unc_l, sigma_px, left_mono.width, left_mono.height, lm)?;
    let warn_r = judge(
        &kr,
        &unc_r,
        sigma_px,
        right_mono.width,
        right_mono.height,
        rm,
    )?;
    Ok(StereoCalibration {
        left: CameraCalibration {
            intrinsics: kl,
            uncertainty_3sigma: unc_l,
            rms_px: rms_of(&lres),
            per_view_rms_px: per_view_rms(left_views, &lres),
            poses: left_poses,
            warnings: warn_l,
            ..left_mono.clone()
        },
        right: CameraCalibration {
            intrinsics: kr,
            uncertainty_3sigma: unc_r,
            rms_px: rms_of(&rres),
            per_view_rms_px: per_view_rms(right_views, &rres),
            poses: right_poses,
            warnings: warn_r,
            ..right_mono.clone()
        },
        rotation_vector: rs,
        translation: ts,
        rotation_vector_3sigma: [g(0), g(1), g(2)],
        translation_3sigma: [g(3), g(4), g(5)],
        rms_px: rms_of(&res.residuals),
        per_view_rms_px: pair_rms,
        iterations: res.iterations,
    })
}
