//! Small fixed-size linear algebra in plain `f32`.
//!
//! Everything here is `+ − × ÷`, `libm::sqrtf` and, where named, `libm` trigonometry, so results
//! are bit-identical on the host and the board. No function divides by a value it has not
//! checked: [`Vec3::normalized`] returns `None` for a (near) zero vector.

use serde::{Deserialize, Serialize};

/// A 3-vector of `f32` (unit chosen by the caller and named at the use site).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Vec3 {
    /// x component.
    pub x: f32,
    /// y component.
    pub y: f32,
    /// z component.
    pub z: f32,
}

impl Vec3 {
    /// The zero vector.
    pub const ZERO: Vec3 = Vec3::new(0.0, 0.0, 0.0);

    /// A vector from its components.
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Vec3 { x, y, z }
    }
    /// From an array `[x, y, z]`.
    pub const fn from_array(a: [f32; 3]) -> Self {
        Vec3::new(a[0], a[1], a[2])
    }
    /// As an array `[x, y, z]`.
    pub const fn to_array(self) -> [f32; 3] {
        [self.x, self.y, self.z]
    }
    /// Component-wise sum (also `+`).
    #[allow(clippy::should_implement_trait)]
    pub fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
    /// Component-wise difference `self − o` (also `-`).
    #[allow(clippy::should_implement_trait)]
    pub fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
    /// Scaled by `s`.
    pub fn scale(self, s: f32) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
    /// Dot product.
    pub fn dot(self, o: Vec3) -> f32 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Cross product `self × o`.
    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    /// Euclidean length.
    pub fn norm(self) -> f32 {
        libm::sqrtf(self.dot(self))
    }
    /// The unit vector along `self`, or `None` when the length is below `1e-12` or not finite.
    pub fn normalized(self) -> Option<Vec3> {
        let n = self.norm();
        if n.is_finite() && n > 1e-12 {
            Some(self.scale(1.0 / n))
        } else {
            None
        }
    }
    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

impl core::ops::Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::add(self, o)
    }
}

impl core::ops::Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::sub(self, o)
    }
}

/// A 3x3 matrix of `f32`, row-major: `m[row][col]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Mat3 {
    /// Rows of the matrix.
    pub m: [[f32; 3]; 3],
}

impl Mat3 {
    /// The identity.
    pub const IDENTITY: Mat3 = Mat3 {
        m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };

    /// A matrix whose rows are `r0`, `r1`, `r2`.
    pub const fn from_rows(r0: Vec3, r1: Vec3, r2: Vec3) -> Mat3 {
        Mat3 {
            m: [r0.to_array(), r1.to_array(), r2.to_array()],
        }
    }
    /// Row `i` (0..3) as a vector.
    pub fn row(&self, i: usize) -> Vec3 {
        match i {
            0 => Vec3::from_array(self.m[0]),
            1 => Vec3::from_array(self.m[1]),
            _ => Vec3::from_array(self.m[2]),
        }
    }
    /// `self · v`.
    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        Vec3::new(self.row(0).dot(v), self.row(1).dot(v), self.row(2).dot(v))
    }
    /// `selfᵀ · v`.
    pub fn transpose_mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.m;
        Vec3::new(
            m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z,
            m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z,
            m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z,
        )
    }
    /// The transpose.
    pub fn transpose(&self) -> Mat3 {
        let m = &self.m;
        Mat3 {
            m: [
                [m[0][0], m[1][0], m[2][0]],
                [m[0][1], m[1][1], m[2][1]],
                [m[0][2], m[1][2], m[2][2]],
            ],
        }
    }
    /// The product `self · o`.
    pub fn mul(&self, o: &Mat3) -> Mat3 {
        let mut r = [[0.0f32; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell =
                    self.m[i][0] * o.m[0][j] + self.m[i][1] * o.m[1][j] + self.m[i][2] * o.m[2][j];
            }
        }
        Mat3 { m: r }
    }
    /// Rotation matrix of a rotation vector (axis × angle in radians), by Rodrigues' formula with
    /// `libm` trigonometry. A vector shorter than `1e-12` gives the identity.
    pub fn from_rotation_vector(rv: Vec3) -> Mat3 {
        let theta = rv.norm();
        if !(theta > 1e-12) {
            return Mat3::IDENTITY;
        }
        let k = rv.scale(1.0 / theta);
        let (s, c) = libm::sincosf(theta);
        let v = 1.0 - c;
        Mat3 {
            m: [
                [
                    c + k.x * k.x * v,
                    k.x * k.y * v - k.z * s,
                    k.x * k.z * v + k.y * s,
                ],
                [
                    k.y * k.x * v + k.z * s,
                    c + k.y * k.y * v,
                    k.y * k.z * v - k.x * s,
                ],
                [
                    k.z * k.x * v - k.y * s,
                    k.z * k.y * v + k.x * s,
                    c + k.z * k.z * v,
                ],
            ],
        }
    }
    /// The largest `|RᵀR − I|` entry: how far `self` is from a rotation's orthonormality.
    pub fn orthonormality_error(&self) -> f32 {
        let p = self.transpose().mul(self);
        let mut worst = 0.0f32;
        for (i, row) in p.m.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                let d = libm::fabsf(x - want);
                if !(d <= worst) {
                    worst = d;
                }
            }
        }
        worst
    }
    /// The determinant.
    pub fn det(&self) -> f32 {
        self.row(0).dot(self.row(1).cross(self.row(2)))
    }
    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.m.iter().flatten().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rodrigues_is_orthonormal_and_rotates() {
        let r = Mat3::from_rotation_vector(Vec3::new(0.0, 0.0, core::f32::consts::FRAC_PI_2));
        let v = r.mul_vec(Vec3::new(1.0, 0.0, 0.0));
        assert!((v.x).abs() < 1e-6 && (v.y - 1.0).abs() < 1e-6);
        assert!(r.orthonormality_error() < 1e-6);
        assert!((r.det() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn zero_vector_does_not_normalize() {
        assert!(Vec3::ZERO.normalized().is_none());
        assert!(Vec3::new(f32::NAN, 0.0, 0.0).normalized().is_none());
    }
}
