//! Property tests of the geometry: FK∘IK, projection/back-projection, distortion/undistortion.

use gesticam_core::camera::{Camera, Extrinsics};
use gesticam_core::kinematics::{self, ArmAngles, ArmLengths, JointLimits};
use gesticam_core::math::{Mat3, Vec3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::f32::consts::{FRAC_PI_2, PI};

use gesticam_host::vectors::bouguet_left;

fn lengths() -> impl Strategy<Value = ArmLengths> {
    (200.0f32..400.0, 180.0f32..350.0)
        .prop_map(|(upper_mm, fore_mm)| ArmLengths { upper_mm, fore_mm })
}

fn angles_in(l: JointLimits) -> impl Strategy<Value = ArmAngles> {
    (
        l.min_rad[0]..l.max_rad[0],
        l.min_rad[1]..l.max_rad[1],
        l.min_rad[2]..l.max_rad[2],
        l.min_rad[3]..l.max_rad[3],
    )
        .prop_map(|(a, b, c, d)| ArmAngles {
            theta_rad: [a, b, c, d],
        })
}

/// θ1..θ3 over everything the analytic IK returns, θ4 over the human elbow range (0..160°):
/// a fully folded arm (θ4 → 180°) fixes the elbow as badly as a straight one, and no arm folds so.
const JOINT_RANGE: JointLimits = JointLimits {
    min_rad: [
        JointLimits::ANALYTIC.min_rad[0],
        JointLimits::ANALYTIC.min_rad[1],
        JointLimits::ANALYTIC.min_rad[2],
        JointLimits::HUMAN.min_rad[3],
    ],
    max_rad: [
        JointLimits::ANALYTIC.max_rad[0],
        JointLimits::ANALYTIC.max_rad[1],
        JointLimits::ANALYTIC.max_rad[2],
        JointLimits::HUMAN.max_rad[3],
    ],
};

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(0x6765_7374), ..ProptestConfig::with_cases(2000) })]

    /// FK, swivel of the FK elbow, IK, FK again: the same elbow and wrist, within 1e-4 of the
    /// limb length, over the joint range.
    #[test]
    fn fk_ik_fk_round_trip(l in lengths(), a in angles_in(JOINT_RANGE)) {
        let p = kinematics::forward(&l, &a);
        let phi = kinematics::swivel_angle(p.elbow_mm, p.wrist_mm);
        // a fully folded arm puts the wrist at the shoulder only when L1 = L2
        prop_assume!(p.wrist_mm.norm() > 1.0);
        let phi = phi.unwrap();
        let b = kinematics::inverse(&l, p.wrist_mm, phi).unwrap();
        let q = kinematics::forward(&l, &b);
        let tol = 1e-4 * (l.upper_mm + l.fore_mm);
        // Near full stretch the elbow is fixed by the wrist only as well as f32 fixes the
        // shoulder-wrist distance d: the swivel radius r ≈ sqrt(2·L1·L2·(L1+L2−d)/(L1+L2)) moves
        // by up to its value at (L1+L2−d) = 4 ulp(d). That conditioning term is added to the bound.
        let (l1, l2, d) = (l.upper_mm, l.fore_mm, p.wrist_mm.norm());
        let stretch = (2.0 * l1 * l2 * 4.0 * f32::EPSILON * d / (l1 + l2)).sqrt();
        prop_assert!(
            q.elbow_mm.sub(p.elbow_mm).norm() <= 1e-4 * l1 + stretch,
            "elbow {:?} vs {:?}", q.elbow_mm, p.elbow_mm
        );
        prop_assert!(q.wrist_mm.sub(p.wrist_mm).norm() <= tol, "wrist {:?} vs {:?}", q.wrist_mm, p.wrist_mm);
    }

    /// Any reachable wrist and any swivel: IK puts the wrist there and the elbow on the circle.
    #[test]
    fn ik_reaches_target_for_every_swivel(
        l in lengths(),
        frac in 0.0f32..1.0,
        az in -PI..PI,
        el in -FRAC_PI_2..FRAC_PI_2,
        phi in -PI..PI,
    ) {
        let (lo, hi) = ((l.upper_mm - l.fore_mm).abs(), l.upper_mm + l.fore_mm);
        let r = lo + (hi - lo) * (0.001 + 0.998 * frac);
        let w = Vec3::new(r * el.cos() * az.cos(), r * el.cos() * az.sin(), r * el.sin());
        let a = kinematics::inverse(&l, w, phi).unwrap();
        let q = kinematics::forward(&l, &a);
        let e = kinematics::elbow_on_swivel(&l, w, phi).unwrap();
        let tol = 1e-4 * hi;
        prop_assert!(q.wrist_mm.sub(w).norm() <= tol, "wrist {:?} vs {:?}", q.wrist_mm, w);
        prop_assert!(q.elbow_mm.sub(e).norm() <= tol, "elbow {:?} vs {:?}", q.elbow_mm, e);
        prop_assert!((q.elbow_mm.norm() - l.upper_mm).abs() <= tol);
    }

    /// A world point in front of the camera, projected and back-projected, lies on the ray.
    #[test]
    fn project_then_back_project_returns_the_ray(
        rv in prop::array::uniform3(-0.5f32..0.5),
        t in prop::array::uniform3(-500.0f32..500.0),
        xs in -0.5f32..0.5, ys in -0.35f32..0.35, z in 300.0f32..6000.0,
    ) {
        let ext = Extrinsics { rotation: Mat3::from_rotation_vector(Vec3::from_array(rv)), translation_mm: Vec3::from_array(t) };
        let cam = Camera::new(bouguet_left(), ext).unwrap();
        // a point given in camera coordinates, carried to the world
        let pc = Vec3::new(xs * z, ys * z, z);
        let pw = ext.rotation.transpose_mul_vec(pc.sub(ext.translation_mm));
        let [u, v] = cam.project(pw).unwrap();
        let ray = cam.back_project(u, v).unwrap();
        let d = pw.sub(ray.origin_mm);
        let along = d.dot(ray.direction);
        let off = d.sub(ray.direction.scale(along)).norm();
        prop_assert!(along > 0.0);
        prop_assert!(off <= 2e-5 * d.norm() + 1e-3, "{off} mm off the ray at {} mm", d.norm());
    }

    /// Over the whole image: undistort a pixel, distort it again, get the pixel back within
    /// 0.01 px; and the other way round from an ideal point.
    #[test]
    fn distortion_and_undistortion_invert(u in 0.0f32..640.0, v in 0.0f32..480.0) {
        let cam = Camera::new(bouguet_left(), Extrinsics::IDENTITY).unwrap();
        let k = cam.intrinsics();
        let (x, y) = cam.pixel_to_normalized(u, v).unwrap();
        let (xd, yd) = k.distortion.apply(x, y);
        let [u2, v2] = k.to_pixel(xd, yd);
        prop_assert!((u2 - u).abs() <= 0.01 && (v2 - v).abs() <= 0.01, "({u},{v}) -> ({u2},{v2})");
        // ideal pixel (u, v) → distorted → undistorted
        let (xi, yi) = k.from_pixel(u, v);
        let (xd, yd) = k.distortion.apply(xi, yi);
        let [ud, vd] = k.to_pixel(xd, yd);
        let [u3, v3] = cam.undistort_pixel(ud, vd).unwrap();
        prop_assert!((u3 - u).abs() <= 0.01 && (v3 - v).abs() <= 0.01, "({u},{v}) -> ({u3},{v3})");
    }
}
