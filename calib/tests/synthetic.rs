//! Synthetic calibrations: a 9x6 board of 30 mm squares projected through known cameras with
//! distortion, 0.1 px Gaussian noise (seeded Pcg32), parameters recovered within their reported
//! 3σ; and the degenerate inputs (all-parallel views, too few views) refused.

use gesticam_calib::chessboard::Pattern;
use gesticam_calib::model::{INTRINSIC_NAMES, IntrinsicParams, project, rotation_from_vector};
use gesticam_calib::mono::{self, CalibError, CalibOptions, View};
use gesticam_calib::stereo::{self, StereoOptions};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

const NOISE_PX: f64 = 0.1;

fn gauss(rng: &mut Pcg32) -> f64 {
    let u1 = ((rng.next_u32() >> 8) as f64 + 1.0) / 16_777_217.0;
    let u2 = (rng.next_u32() >> 8) as f64 / 16_777_216.0;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn left_truth() -> IntrinsicParams {
    IntrinsicParams {
        fx: 540.0,
        fy: 535.0,
        cx: 330.0,
        cy: 245.0,
        skew: 0.0,
        distortion: [-0.28, 0.12, 0.0012, -0.0008, -0.03],
    }
}

fn right_truth() -> IntrinsicParams {
    IntrinsicParams {
        fx: 545.0,
        fy: 544.0,
        cx: 318.0,
        cy: 251.0,
        skew: 0.0,
        distortion: [-0.3, 0.15, -0.0006, 0.0004, -0.06],
    }
}

/// Board poses: tilts up to ~35°, in-plane rotations, 380–560 mm away, board centred-ish.
fn poses() -> Vec<([f64; 3], [f64; 3])> {
    poses_at(0.0)
}

/// [`poses`] with the board centres moved `shift_x` mm along the camera's x.
fn poses_at(shift_x: f64) -> Vec<([f64; 3], [f64; 3])> {
    let tilts = [
        [0.0, 0.0, 0.0],
        [0.5, 0.0, 0.1],
        [-0.5, 0.1, -0.1],
        [0.0, 0.55, 0.2],
        [0.1, -0.55, -0.2],
        [0.4, 0.4, 1.4],
        [-0.4, 0.35, -1.5],
        [0.3, -0.4, 0.05],
        [-0.3, -0.3, 0.3],
        [0.2, 0.2, -0.3],
        [0.6, -0.1, 0.0],
        [-0.1, 0.6, 0.0],
    ];
    tilts
        .iter()
        .enumerate()
        .map(|(i, &r)| {
            // Put the board's centre (120, 75, 0) at a chosen point in front of the camera.
            let c = [
                shift_x - 20.0 + 10.0 * (i % 5) as f64,
                -15.0 + 8.0 * (i % 4) as f64,
                380.0 + 15.0 * i as f64,
            ];
            let m = rotation_from_vector(r);
            let off = m * nalgebra::Vector3::new(120.0, 75.0, 0.0);
            (r, [c[0] - off[0], c[1] - off[1], c[2] - off[2]])
        })
        .collect()
}

fn views(
    k: &IntrinsicParams,
    poses: &[([f64; 3], [f64; 3])],
    rng: &mut Pcg32,
    name: &str,
) -> Vec<View> {
    let pat = Pattern { cols: 9, rows: 6 };
    let obj = pat.object_points(30.0);
    poses
        .iter()
        .enumerate()
        .map(|(i, (rv, t))| {
            let r = rotation_from_vector(*rv);
            let image = obj
                .iter()
                .map(|o| {
                    let p = project(k, &r, t, o).unwrap();
                    assert!(
                        p[0] > 0.0 && p[0] < 640.0 && p[1] > 0.0 && p[1] < 480.0,
                        "{name} {i} {p:?}"
                    );
                    [p[0] + NOISE_PX * gauss(rng), p[1] + NOISE_PX * gauss(rng)]
                })
                .collect();
            View {
                name: format!("{name} {i}"),
                object: obj.clone(),
                image,
            }
        })
        .collect()
}

fn assert_within_3sigma(
    what: &str,
    est: &IntrinsicParams,
    unc: &IntrinsicParams,
    truth: &IntrinsicParams,
    fixed: &[bool],
) {
    let (e, u, t) = (est.to_array(), unc.to_array(), truth.to_array());
    for i in 0..e.len() {
        if fixed[i] {
            assert_eq!(e[i], t[i], "{what} {} fixed", INTRINSIC_NAMES[i]);
            continue;
        }
        let err = (e[i] - t[i]).abs();
        println!(
            "{what} {:>4}: true {:>10.5} est {:>10.5} err {:.2e} 3σ {:.2e}",
            INTRINSIC_NAMES[i], t[i], e[i], err, u[i]
        );
        assert!(u[i] > 0.0, "{what} {}: no uncertainty", INTRINSIC_NAMES[i]);
        assert!(
            err <= u[i],
            "{what} {}: error {err} beyond 3σ {}",
            INTRINSIC_NAMES[i],
            u[i]
        );
    }
}

#[test]
fn mono_recovers_parameters_within_reported_3_sigma() {
    let mut rng = Pcg32::seed_from_u64(4);
    let truth = left_truth();
    let v = views(&truth, &poses(), &mut rng, "left");
    let c = mono::calibrate(&v, 640, 480, &CalibOptions::default()).unwrap();
    let fixed = CalibOptions::default().fixed_intrinsics();
    assert_within_3sigma("mono", &c.intrinsics, &c.uncertainty_3sigma, &truth, &fixed);
    // The uncertainties are informative (tight), not vacuous.
    assert!(
        c.uncertainty_3sigma.fx < 2.0 && c.uncertainty_3sigma.cx < 2.0,
        "{:?}",
        c.uncertainty_3sigma
    );
    // RMS of 2-D Gaussian noise of σ per axis is σ√2 (less the fitted degrees of freedom).
    let expect = NOISE_PX * std::f64::consts::SQRT_2;
    assert!((c.rms_px - expect).abs() < 0.1 * expect, "rms {}", c.rms_px);
    assert_eq!(c.per_view_rms_px.len(), v.len());
}

#[test]
fn fixed_distortion_terms_stay_zero() {
    let mut rng = Pcg32::seed_from_u64(5);
    let mut truth = left_truth();
    truth.distortion = [-0.25, 0.08, 0.0, 0.0, 0.0];
    let v = views(&truth, &poses(), &mut rng, "left");
    let opts = CalibOptions {
        estimate_distortion: [true, true, false, false, false],
        ..Default::default()
    };
    let c = mono::calibrate(&v, 640, 480, &opts).unwrap();
    assert_within_3sigma(
        "k1k2",
        &c.intrinsics,
        &c.uncertainty_3sigma,
        &truth,
        &opts.fixed_intrinsics(),
    );
}

#[test]
fn stereo_recovers_rotation_and_translation_within_3_sigma() {
    let mut rng = Pcg32::seed_from_u64(6);
    let (kl, kr) = (left_truth(), right_truth());
    let rs = [0.01, -0.02, 0.005];
    let ts = [-100.0, 1.5, 2.0];
    let r = rotation_from_vector(rs);
    // Between the two cameras (the right one sits 100 mm to the left's +x).
    let pl = poses_at(50.0);
    let pr: Vec<([f64; 3], [f64; 3])> = pl
        .iter()
        .map(|(rv, t)| {
            let rr = r * rotation_from_vector(*rv);
            let tr = r * nalgebra::Vector3::from(*t) + nalgebra::Vector3::from(ts);
            (
                gesticam_calib::model::vector_from_rotation(&rr),
                [tr[0], tr[1], tr[2]],
            )
        })
        .collect();
    let vl = views(&kl, &pl, &mut rng, "left");
    let vr = views(&kr, &pr, &mut rng, "right");
    let opts = CalibOptions::default();
    let cl = mono::calibrate(&vl, 640, 480, &opts).unwrap();
    let cr = mono::calibrate(&vr, 640, 480, &opts).unwrap();
    let s = stereo::calibrate(&vl, &vr, &cl, &cr, &StereoOptions::default()).unwrap();
    for i in 0..3 {
        let (er, et) = (
            (s.rotation_vector[i] - rs[i]).abs(),
            (s.translation[i] - ts[i]).abs(),
        );
        println!(
            "om[{i}] err {er:.2e} 3σ {:.2e}; T[{i}] err {et:.3} 3σ {:.3}",
            s.rotation_vector_3sigma[i], s.translation_3sigma[i]
        );
        assert!(er <= s.rotation_vector_3sigma[i], "om[{i}]");
        assert!(et <= s.translation_3sigma[i], "T[{i}]");
    }
    let fixed = opts.fixed_intrinsics();
    assert_within_3sigma(
        "stereo left",
        &s.left.intrinsics,
        &s.left.uncertainty_3sigma,
        &kl,
        &fixed,
    );
    assert_within_3sigma(
        "stereo right",
        &s.right.intrinsics,
        &s.right.uncertainty_3sigma,
        &kr,
        &fixed,
    );
    let fixed_k = stereo::calibrate(
        &vl,
        &vr,
        &cl,
        &cr,
        &StereoOptions {
            fix_intrinsics: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(fixed_k.left.intrinsics, cl.intrinsics);
    assert!(fixed_k.rms_px >= s.rms_px - 1e-12);
}

#[test]
fn all_parallel_views_are_degenerate() {
    let mut rng = Pcg32::seed_from_u64(7);
    // The same tilt, different distances, offsets and in-plane turns: every board plane parallel.
    let base = rotation_from_vector([0.3, 0.2, 0.0]);
    let p: Vec<([f64; 3], [f64; 3])> = (0..8)
        .map(|i| {
            let spin = rotation_from_vector([0.0, 0.0, 0.2 * i as f64]);
            let rv = gesticam_calib::model::vector_from_rotation(&(base * spin));
            (
                rv,
                [-110.0 + 4.0 * i as f64, -70.0, 420.0 + 20.0 * i as f64],
            )
        })
        .collect();
    let v = views(&left_truth(), &p, &mut rng, "parallel");
    let e = mono::calibrate(&v, 640, 480, &CalibOptions::default()).unwrap_err();
    assert!(matches!(e, CalibError::Degenerate(_)), "{e}");
    // The weak parameter is named: parallel planes leave the focal length undetermined.
    assert!(e.to_string().contains("fx"), "{e}");
    println!("{e}");
}

#[test]
fn fewer_than_three_views_are_refused() {
    let mut rng = Pcg32::seed_from_u64(8);
    let v = views(&left_truth(), &poses()[..2], &mut rng, "two");
    let e = mono::calibrate(&v, 640, 480, &CalibOptions::default()).unwrap_err();
    assert_eq!(
        e,
        CalibError::TooFewViews {
            found: 2,
            needed: 3
        }
    );
    assert!(e.to_string().contains("at least 3"), "{e}");
    // one view: the parameters it cannot determine are named
    let one = views(&left_truth(), &poses()[..1], &mut rng, "one");
    let e = mono::calibrate(&one, 640, 480, &CalibOptions::default()).unwrap_err();
    assert!(e.to_string().contains("fx, fy, cx and cy"), "{e}");
}

/// Five views of a 16x16-point grid (15 mm pitch, 256 points) 600 mm away: one frontal, four
/// tilted by `tilt_deg` about the camera's x and y axes (the shape of a published five-view
/// set), `noise_px` Gaussian noise.
fn five_tilted_views(
    truth: &IntrinsicParams,
    tilt_deg: f64,
    noise_px: f64,
    seed: u64,
) -> Vec<View> {
    let mut rng = Pcg32::seed_from_u64(seed);
    let t = tilt_deg.to_radians();
    let obj: Vec<[f64; 3]> = (0..256)
        .map(|i| [15.0 * (i % 16) as f64, 15.0 * (i / 16) as f64, 0.0])
        .collect();
    [
        [0.0, 0.0, 0.0],
        [t, 0.0, 0.0],
        [-t, 0.0, 0.0],
        [0.0, t, 0.0],
        [0.0, -t, 0.0],
    ]
    .iter()
    .enumerate()
    .map(|(i, &rv)| {
        let r = rotation_from_vector(rv);
        let off = r * nalgebra::Vector3::new(112.5, 112.5, 0.0);
        let tr = [-off[0], -off[1], 600.0 - off[2]];
        let image = obj
            .iter()
            .map(|o| {
                let p = project(truth, &r, &tr, o).unwrap();
                [
                    p[0] + noise_px * gauss(&mut rng),
                    p[1] + noise_px * gauss(&mut rng),
                ]
            })
            .collect();
        View {
            name: format!("tilt {tilt_deg}° view {i}"),
            object: obj.clone(),
            image,
        }
    })
    .collect()
}

/// Measured (seed 11, 0.3 px noise): diversity 0.0004 at 0.5°, 0.0011 at 2°, 0.0023 at 3°,
/// 0.0156 at 8°, 0.035 at 12°, 0.096 at 20°; the old fixed gate (0.03) refused everything below
/// ~11°. 3σ of fx: 119 % at 0.5°, 40 % at 2°, 21 % at 3°, 13 % at 4°, 6.4 % at 6°, 4.0 % at
/// 8°, 2.1 % at 12°.
#[test]
fn uncertainty_gate_decides_on_both_sides_of_the_old_boundary() {
    let truth = left_truth();
    let fixed = CalibOptions::default().fixed_intrinsics();
    let mut below_old_gate = 0;
    for tilt in [6.0, 8.0, 10.0, 12.0, 20.0] {
        let v = five_tilted_views(&truth, tilt, 0.3, 11);
        let hs: Vec<_> = v
            .iter()
            .map(|x| mono::homography(&x.object, &x.image).unwrap())
            .collect();
        let d = mono::view_diversity(&hs, 640, 480, false).unwrap();
        below_old_gate += (d <= 0.03) as usize;
        let c = mono::calibrate(&v, 640, 480, &CalibOptions::default())
            .unwrap_or_else(|e| panic!("tilt {tilt}° (diversity {d:.4}): {e}"));
        println!("tilt {tilt}°: diversity {d:.4}, warnings {:?}", c.warnings);
        assert_within_3sigma(
            &format!("tilt {tilt}°"),
            &c.intrinsics,
            &c.uncertainty_3sigma,
            &truth,
            &fixed,
        );
        let loose = c.uncertainty_3sigma.fx > 0.03 * c.intrinsics.fx;
        assert_eq!(
            c.warnings.iter().any(|w| w.starts_with("fx")),
            loose,
            "tilt {tilt}°: {:?}",
            c.warnings
        );
        // The explicit override still refuses what the old default refused.
        let old = CalibOptions {
            min_view_diversity: 0.03,
            ..Default::default()
        };
        assert_eq!(
            mono::calibrate(&v, 640, 480, &old).is_err(),
            d <= 0.03,
            "tilt {tilt}°"
        );
    }
    assert_eq!(
        below_old_gate, 3,
        "sets the old gate refused and this one calibrates"
    );
    for tilt in [0.5, 1.0, 2.0, 3.0, 4.0] {
        let v = five_tilted_views(&truth, tilt, 0.3, 11);
        let e = mono::calibrate(&v, 640, 480, &CalibOptions::default()).unwrap_err();
        let t = e.to_string();
        assert!(
            matches!(e, CalibError::Degenerate(_)) && t.contains("do not determine fx"),
            "tilt {tilt}°: {t}"
        );
    }
}

#[test]
fn bad_gate_options_are_refused() {
    let v = five_tilted_views(&left_truth(), 20.0, 0.3, 11);
    for opts in [
        CalibOptions {
            min_view_diversity: f64::NAN,
            ..Default::default()
        },
        CalibOptions {
            max_relative_3sigma: 0.0,
            ..Default::default()
        },
        CalibOptions {
            warn_relative_3sigma: 0.5,
            ..Default::default()
        },
    ] {
        let e = mono::calibrate(&v, 640, 480, &opts).unwrap_err();
        assert!(matches!(e, CalibError::BadOption { .. }), "{e}");
    }
}
