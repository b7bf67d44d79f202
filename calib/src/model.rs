//! The camera model in `f64` for estimation: the same pinhole + `(k1, k2, p1, p2, k3)` model as
//! `gesticam_core::camera` (OpenCV's), with rotation vectors (Rodrigues) for poses.
//!
//! Guarantees: [`project`] never divides by zero (a point at or behind the camera plane gives
//! `None`); [`rotation_from_vector`] and [`vector_from_rotation`] are inverse to each other for
//! rotation angles in `[0, π]` and finite inputs.

pub use nalgebra::{Matrix3, Vector3};

/// Intrinsic parameters in estimation order: `fx, fy, cx, cy, skew, k1, k2, p1, p2, k3`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntrinsicParams {
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point u, pixels.
    pub cx: f64,
    /// Principal point v, pixels.
    pub cy: f64,
    /// Skew `K[0][1]`, pixels.
    pub skew: f64,
    /// `[k1, k2, p1, p2, k3]`.
    pub distortion: [f64; 5],
}

/// Number of intrinsic parameters.
pub const N_INTRINSIC: usize = 10;

/// Names of the intrinsic parameters in [`IntrinsicParams::to_array`] order.
pub const INTRINSIC_NAMES: [&str; N_INTRINSIC] =
    ["fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3"];

impl IntrinsicParams {
    /// As `[fx, fy, cx, cy, skew, k1, k2, p1, p2, k3]`.
    pub fn to_array(&self) -> [f64; N_INTRINSIC] {
        let d = self.distortion;
        [
            self.fx, self.fy, self.cx, self.cy, self.skew, d[0], d[1], d[2], d[3], d[4],
        ]
    }
    /// From the first ten entries of `a` in [`IntrinsicParams::to_array`] order.
    pub fn from_slice(a: &[f64]) -> Option<IntrinsicParams> {
        let a: &[f64; N_INTRINSIC] = a.get(..N_INTRINSIC)?.try_into().ok()?;
        Some(IntrinsicParams {
            fx: a[0],
            fy: a[1],
            cx: a[2],
            cy: a[3],
            skew: a[4],
            distortion: [a[5], a[6], a[7], a[8], a[9]],
        })
    }
}

/// A board pose: `X_cam = R(rotation_vector) · X_board + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation vector (axis × angle, radians).
    pub rotation_vector: [f64; 3],
    /// Translation, in the object points' unit.
    pub translation: [f64; 3],
}

/// Rotation matrix of a rotation vector (Rodrigues).
pub fn rotation_from_vector(r: [f64; 3]) -> Matrix3<f64> {
    let v = Vector3::new(r[0], r[1], r[2]);
    let theta = v.norm();
    let k = v.cross_matrix();
    if theta < 1e-12 {
        return Matrix3::identity() + k;
    }
    let (s, c) = theta.sin_cos();
    Matrix3::identity() + k * (s / theta) + k * k * ((1.0 - c) / (theta * theta))
}

/// Rotation vector of a rotation matrix (inverse Rodrigues), angle in `[0, π]`.
pub fn vector_from_rotation(m: &Matrix3<f64>) -> [f64; 3] {
    let cos = ((m.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let theta = cos.acos();
    let w = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    if theta < 1e-9 {
        return [0.5 * w.x, 0.5 * w.y, 0.5 * w.z];
    }
    if std::f64::consts::PI - theta > 1e-4 {
        let s = theta / (2.0 * theta.sin());
        return [w.x * s, w.y * s, w.z * s];
    }
    // Near π: the axis from the largest diagonal of (R + I) / 2 = k kᵀ.
    let b = (m + Matrix3::identity()) * 0.5;
    let i = (0..3)
        .max_by(|&a, &c| b[(a, a)].total_cmp(&b[(c, c)]))
        .unwrap_or(0);
    let mut k = Vector3::new(b[(0, i)], b[(1, i)], b[(2, i)]);
    let n = k.norm();
    if n > 0.0 {
        k /= n;
    }
    // Sign so that the small antisymmetric part agrees.
    if k.dot(&w) < 0.0 {
        k = -k;
    }
    [k.x * theta, k.y * theta, k.z * theta]
}

/// Projects a board point through a pose and intrinsics; `None` at or behind the camera plane.
#[inline]
pub fn project(
    k: &IntrinsicParams,
    r: &Matrix3<f64>,
    t: &[f64; 3],
    x: &[f64; 3],
) -> Option<[f64; 2]> {
    let xc = r[(0, 0)] * x[0] + r[(0, 1)] * x[1] + r[(0, 2)] * x[2] + t[0];
    let yc = r[(1, 0)] * x[0] + r[(1, 1)] * x[1] + r[(1, 2)] * x[2] + t[1];
    let zc = r[(2, 0)] * x[0] + r[(2, 1)] * x[1] + r[(2, 2)] * x[2] + t[2];
    if !(zc > 1e-9) {
        return None;
    }
    let (x, y) = (xc / zc, yc / zc);
    let [k1, k2, p1, p2, k3] = k.distortion;
    let r2 = x * x + y * y;
    let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    Some([k.fx * xd + k.skew * yd + k.cx, k.fy * yd + k.cy])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rodrigues_round_trips_including_near_pi() {
        for r in [
            [0.0, 0.0, 0.0],
            [1e-10, -2e-10, 0.0],
            [0.3, -0.2, 1.1],
            [0.0, 0.0, std::f64::consts::PI - 1e-5],
            [2.0, -2.0, 1.0],
        ] {
            let back = vector_from_rotation(&rotation_from_vector(r));
            let d: f64 = (0..3).map(|i| (back[i] - r[i]).abs()).sum();
            assert!(d < 1e-6, "{r:?} → {back:?}");
        }
    }

    #[test]
    fn projection_matches_core_camera() {
        use gesticam_core::camera::{Camera, Distortion, Extrinsics, Intrinsics};
        use gesticam_core::math::{Mat3, Vec3};
        let k = IntrinsicParams {
            fx: 536.07,
            fy: 536.02,
            cx: 342.37,
            cy: 235.54,
            skew: 0.0,
            distortion: [-0.2651, -0.0467, 0.00183, -0.00031, 0.2523],
        };
        let rv = [0.1, -0.2, 0.05];
        let t = [-50.0, 20.0, 400.0];
        let cam = Camera::new(
            Intrinsics {
                fx: 536.07,
                fy: 536.02,
                cx: 342.37,
                cy: 235.54,
                skew: 0.0,
                distortion: Distortion::from_array([-0.2651, -0.0467, 0.00183, -0.00031, 0.2523]),
                width: 640,
                height: 480,
            },
            Extrinsics {
                rotation: Mat3::from_rotation_vector(Vec3::new(0.1, -0.2, 0.05)),
                translation_mm: Vec3::new(-50.0, 20.0, 400.0),
            },
        )
        .unwrap();
        let p = project(&k, &rotation_from_vector(rv), &t, &[60.0, 90.0, 0.0]).unwrap();
        let q = cam.project(Vec3::new(60.0, 90.0, 0.0)).unwrap();
        assert!((p[0] - q[0] as f64).abs() < 1e-3 && (p[1] - q[1] as f64).abs() < 1e-3);
    }
}
