//! The thesis's 4-DoF arm (after Tsetserukou et al.) as a Denavit-Hartenberg chain, its forward
//! kinematics, and the analytic inverse parameterised by the elbow swivel angle.
//!
//! Craig's (modified) convention, one row per joint, `ⁱ⁻¹ᵢT = RotX(α_{i−1})·TransX(a_{i−1})·
//! RotZ(θ_i)·TransZ(d_i)`:
//!
//! | i | α_{i−1} | a_{i−1} | d_i | θ_i |
//! |---|---|---|---|---|
//! | 1 | 90° | 0 | 0 | θ1 − 90° |
//! | 2 | −90° | 0 | 0 | θ2 + 90° |
//! | 3 | 90° | 0 | L1 | θ3 + 90° |
//! | 4 | −90° | 0 | 0 | θ4 − 90° |
//! | 5 | 0 | L2 | 0 | 0 |
//!
//! The elbow is the origin of ⁰₃T, the wrist the origin of ⁰₅T. Expanded, the elbow is
//! `L1·(sin θ1 cos θ2, sin θ2, −cos θ1 cos θ2)`: with all angles zero the arm hangs along −z.
//! The base frame sits at the shoulder with **x forward, y lateral (away from the body), z up**;
//! a right arm is expressed in the mirror image of that frame, so the same angles and the same
//! [`JointLimits`] mean the same movement for either arm. θ4 is the elbow flexion (0 = straight).
//!
//! Guarantees: [`forward`] is total (finite angles in, finite points out); [`inverse`] and
//! [`angles_from_points`] validate their input and return [`IkError`] for targets outside the
//! reachable shell `|L1 − L2| ≤ |W| ≤ L1 + L2` (with a relative rounding allowance of
//! [`REACH_TOLERANCE`]) instead of producing NaN.

use crate::math::{Mat3, Vec3};
use core::f32::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_4, PI};
use core::fmt;
use serde::{Deserialize, Serialize};

/// Relative allowance on the reach limits for rounding: a wrist up to `(L1+L2)·(1+REACH_TOLERANCE)`
/// away is treated as at full stretch.
pub const REACH_TOLERANCE: f32 = 1e-5;

/// One row of a (modified) Denavit-Hartenberg table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DhRow {
    /// Twist α_{i−1} about the previous x axis, radians.
    pub alpha_prev_rad: f32,
    /// Length a_{i−1} along the previous x axis, mm.
    pub a_prev_mm: f32,
    /// Offset d_i along the new z axis, mm.
    pub d_mm: f32,
    /// Constant added to the joint variable: θ_i = joint + offset, radians.
    pub theta_offset_rad: f32,
}

/// A rigid transform `p ↦ rotation·p + translation_mm`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Transform {
    /// Rotation part.
    pub rotation: Mat3,
    /// Translation part, mm.
    pub translation_mm: Vec3,
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Transform = Transform {
        rotation: Mat3::IDENTITY,
        translation_mm: Vec3::ZERO,
    };
    /// `self ∘ next`: first `next`, then `self` (matrix product `self · next`).
    pub fn then(&self, next: &Transform) -> Transform {
        Transform {
            rotation: self.rotation.mul(&next.rotation),
            translation_mm: self
                .rotation
                .mul_vec(next.translation_mm)
                .add(self.translation_mm),
        }
    }
}

impl DhRow {
    /// `ⁱ⁻¹ᵢT` for joint value `joint_rad` (the offset is added here).
    pub fn transform(&self, joint_rad: f32) -> Transform {
        let (st, ct) = libm::sincosf(joint_rad + self.theta_offset_rad);
        let (sa, ca) = libm::sincosf(self.alpha_prev_rad);
        Transform {
            rotation: Mat3 {
                m: [
                    [ct, -st, 0.0],
                    [st * ca, ct * ca, -sa],
                    [st * sa, ct * sa, ca],
                ],
            },
            translation_mm: Vec3::new(self.a_prev_mm, -sa * self.d_mm, ca * self.d_mm),
        }
    }
}

/// Upper-arm and forearm lengths.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ArmLengths {
    /// Shoulder to elbow, L1, mm.
    pub upper_mm: f32,
    /// Elbow to wrist, L2, mm.
    pub fore_mm: f32,
}

impl ArmLengths {
    /// The arm's DH table.
    pub fn dh_table(&self) -> [DhRow; 5] {
        let row = |alpha: f32, a: f32, d: f32, off: f32| DhRow {
            alpha_prev_rad: alpha,
            a_prev_mm: a,
            d_mm: d,
            theta_offset_rad: off,
        };
        [
            row(FRAC_PI_2, 0.0, 0.0, -FRAC_PI_2),
            row(-FRAC_PI_2, 0.0, 0.0, FRAC_PI_2),
            row(FRAC_PI_2, 0.0, self.upper_mm, FRAC_PI_2),
            row(-FRAC_PI_2, 0.0, 0.0, -FRAC_PI_2),
            row(0.0, self.fore_mm, 0.0, 0.0),
        ]
    }

    fn validate(&self) -> Result<(), IkError> {
        if !(self.upper_mm.is_finite() && self.fore_mm.is_finite()) {
            return Err(IkError::NonFinite);
        }
        if !(self.upper_mm > 0.0 && self.fore_mm > 0.0) {
            return Err(IkError::NonPositiveLength);
        }
        Ok(())
    }
}

/// The four joint angles of one arm, radians: θ1, θ2 (shoulder), θ3 (upper-arm rotation),
/// θ4 (elbow flexion).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ArmAngles {
    /// θ1..θ4 in radians.
    pub theta_rad: [f32; 4],
}

/// Elbow and wrist positions relative to the shoulder, mm, in the arm's base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ArmPoints {
    /// Elbow, mm.
    pub elbow_mm: Vec3,
    /// Wrist, mm.
    pub wrist_mm: Vec3,
}

/// Forward kinematics through the DH chain: the elbow from ⁰₃T, the wrist from ⁰₅T.
pub fn forward(lengths: &ArmLengths, angles: &ArmAngles) -> ArmPoints {
    let table = lengths.dh_table();
    let joints = [
        angles.theta_rad[0],
        angles.theta_rad[1],
        angles.theta_rad[2],
        angles.theta_rad[3],
        0.0,
    ];
    let mut t = Transform::IDENTITY;
    let mut elbow = Vec3::ZERO;
    for (i, (row, q)) in table.iter().zip(joints).enumerate() {
        t = t.then(&row.transform(q));
        if i == 2 {
            elbow = t.translation_mm;
        }
    }
    ArmPoints {
        elbow_mm: elbow,
        wrist_mm: t.translation_mm,
    }
}

/// Why an arm target has no inverse.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum IkError {
    /// A length, point or angle is NaN or infinite.
    NonFinite,
    /// A limb length is zero or negative.
    NonPositiveLength,
    /// The wrist is farther than `L1 + L2`.
    TooFar {
        /// Shoulder-wrist distance, mm.
        distance_mm: f32,
        /// `L1 + L2`, mm.
        reach_mm: f32,
    },
    /// The wrist is closer than `|L1 − L2|` (or at the shoulder).
    TooClose {
        /// Shoulder-wrist distance, mm.
        distance_mm: f32,
        /// `|L1 − L2|`, mm.
        min_mm: f32,
    },
    /// The elbow given lies at the shoulder or the wrist, so its direction is undefined.
    DegenerateElbow,
    /// A joint is outside its [`JointLimits`].
    OutOfLimits {
        /// Joint index 0..4 (θ1..θ4).
        joint: u8,
        /// The angle found, radians.
        angle_rad: f32,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            IkError::NonFinite => write!(f, "arm input is not finite"),
            IkError::NonPositiveLength => write!(f, "limb lengths must be > 0"),
            IkError::TooFar {
                distance_mm,
                reach_mm,
            } => write!(
                f,
                "wrist {distance_mm} mm from the shoulder is beyond reach {reach_mm} mm"
            ),
            IkError::TooClose {
                distance_mm,
                min_mm,
            } => write!(
                f,
                "wrist {distance_mm} mm from the shoulder is closer than {min_mm} mm"
            ),
            IkError::DegenerateElbow => write!(f, "elbow coincides with shoulder or wrist"),
            IkError::OutOfLimits { joint, angle_rad } => {
                write!(
                    f,
                    "joint θ{} = {angle_rad} rad is outside its limits",
                    joint + 1
                )
            }
        }
    }
}

impl core::error::Error for IkError {}

/// Per-joint ranges, radians, as data.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct JointLimits {
    /// Lower bound of θ1..θ4.
    pub min_rad: [f32; 4],
    /// Upper bound of θ1..θ4.
    pub max_rad: [f32; 4],
}

impl JointLimits {
    /// Everything the analytic inverse can return: θ1, θ3 ∈ [−π, π], θ2 ∈ [−π/2, π/2],
    /// θ4 ∈ [0, π].
    pub const ANALYTIC: JointLimits = JointLimits {
        min_rad: [-PI, -FRAC_PI_2, -PI, 0.0],
        max_rad: [PI, FRAC_PI_2, PI, PI],
    };

    /// A human range to start from (degrees: flexion θ1 −60..180, elevation θ2 −45..135 is
    /// clipped by the analytic range to −45..90, rotation θ3 −100..100, elbow θ4 0..160).
    pub const HUMAN: JointLimits = JointLimits {
        min_rad: [-FRAC_PI_3, -FRAC_PI_4, -1.745_329_3, 0.0],
        max_rad: [PI, FRAC_PI_2, 1.745_329_3, 2.792_526_8],
    };

    /// `Ok` when every angle lies within its bounds; otherwise the first joint outside.
    pub fn check(&self, angles: &ArmAngles) -> Result<(), IkError> {
        for (j, &a) in angles.theta_rad.iter().enumerate() {
            let (lo, hi) = (self.min_rad[j], self.max_rad[j]);
            if !(a >= lo && a <= hi) {
                return Err(IkError::OutOfLimits {
                    joint: j as u8,
                    angle_rad: a,
                });
            }
        }
        Ok(())
    }
}

/// The swivel circle's basis for a wrist direction `n`: `u` points as far down (−z) as the
/// circle allows, `v = n × u`. When the wrist is straight up or down, `u` is taken along +x
/// (forward) instead. φ = 0 is therefore the lowest elbow, the natural one.
fn swivel_basis(n: Vec3) -> (Vec3, Vec3) {
    let down = Vec3::new(0.0, 0.0, -1.0);
    let u = down
        .sub(n.scale(down.dot(n)))
        .normalized()
        .filter(|_| libm::fabsf(n.z) < 0.9999)
        .or_else(|| {
            let fwd = Vec3::new(1.0, 0.0, 0.0);
            fwd.sub(n.scale(fwd.dot(n))).normalized()
        })
        .unwrap_or(Vec3::new(0.0, 1.0, 0.0));
    (u, n.cross(u))
}

fn reach_check(lengths: &ArmLengths, wrist_mm: Vec3) -> Result<f32, IkError> {
    lengths.validate()?;
    if !wrist_mm.is_finite() {
        return Err(IkError::NonFinite);
    }
    let d = wrist_mm.norm();
    let reach = lengths.upper_mm + lengths.fore_mm;
    let min = libm::fabsf(lengths.upper_mm - lengths.fore_mm);
    if d > reach * (1.0 + REACH_TOLERANCE) {
        return Err(IkError::TooFar {
            distance_mm: d,
            reach_mm: reach,
        });
    }
    if d < min * (1.0 - REACH_TOLERANCE) || !(d > 1e-6 * reach) {
        return Err(IkError::TooClose {
            distance_mm: d,
            min_mm: min,
        });
    }
    Ok(d)
}

/// Area of a triangle with sides `a`, `b`, `c` by Kahan's stable formula (0 for a degenerate or,
/// within rounding, impossible triangle).
fn triangle_area(a: f32, b: f32, c: f32) -> f32 {
    let (mut x, mut y, mut z) = (a, b, c);
    if x < y {
        core::mem::swap(&mut x, &mut y);
    }
    if y < z {
        core::mem::swap(&mut y, &mut z);
    }
    if x < y {
        core::mem::swap(&mut x, &mut y);
    }
    let p = (x + (y + z)) * (z - (x - y)) * (z + (x - y)) * (x + (y - z));
    if p > 0.0 { 0.25 * libm::sqrtf(p) } else { 0.0 }
}

/// The swivel angle φ of `elbow_mm` about the shoulder-wrist axis (see [`elbow_on_swivel`] for
/// its zero). Errors for a wrist at the shoulder or non-finite input.
pub fn swivel_angle(elbow_mm: Vec3, wrist_mm: Vec3) -> Result<f32, IkError> {
    if !(elbow_mm.is_finite() && wrist_mm.is_finite()) {
        return Err(IkError::NonFinite);
    }
    let n = wrist_mm.normalized().ok_or(IkError::TooClose {
        distance_mm: 0.0,
        min_mm: 0.0,
    })?;
    let (u, v) = swivel_basis(n);
    Ok(libm::atan2f(elbow_mm.dot(v), elbow_mm.dot(u)))
}

/// The elbow on the swivel circle: centre `L1·cos α·n`, radius `L1·sin α`, where α is the
/// shoulder angle of the shoulder-elbow-wrist triangle (cosine rule) and `n` the unit
/// shoulder-wrist direction; φ = 0 is the lowest point of the circle.
pub fn elbow_on_swivel(
    lengths: &ArmLengths,
    wrist_mm: Vec3,
    swivel_rad: f32,
) -> Result<Vec3, IkError> {
    let d = reach_check(lengths, wrist_mm)?;
    if !swivel_rad.is_finite() {
        return Err(IkError::NonFinite);
    }
    let (l1, l2) = (lengths.upper_mm, lengths.fore_mm);
    let n = wrist_mm.scale(1.0 / d);
    let cos_a = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)).clamp(-1.0, 1.0);
    // sin α from the triangle's area by Kahan's cancellation-free form of Heron's formula:
    // `sqrt(1 − cos²α)` loses half its digits near full stretch and full fold.
    let sin_a = (2.0 * triangle_area(l1, l2, d) / (l1 * d)).min(1.0);
    let (u, v) = swivel_basis(n);
    let (s, c) = libm::sincosf(swivel_rad);
    Ok(n.scale(l1 * cos_a)
        .add(u.scale(l1 * sin_a * c))
        .add(v.scale(l1 * sin_a * s)))
}

/// Joint angles that put the elbow along `elbow_mm` and the forearm towards `wrist_mm`
/// (θ1, θ2 from the elbow direction, θ3 and θ4 from the forearm direction in the upper arm's
/// frame). FK of the result with lengths `|E|`, `|W − E|` reproduces both points.
pub fn angles_from_points(elbow_mm: Vec3, wrist_mm: Vec3) -> Result<ArmAngles, IkError> {
    if !(elbow_mm.is_finite() && wrist_mm.is_finite()) {
        return Err(IkError::NonFinite);
    }
    let e = elbow_mm.normalized().ok_or(IkError::DegenerateElbow)?;
    let f = wrist_mm
        .sub(elbow_mm)
        .normalized()
        .ok_or(IkError::DegenerateElbow)?;
    let t2 = libm::atan2f(e.y, libm::sqrtf(e.x * e.x + e.z * e.z));
    let t1 = libm::atan2f(e.x, -e.z);
    let (s1, c1) = libm::sincosf(t1);
    let (s2, c2) = libm::sincosf(t2);
    let a = Vec3::new(c1, 0.0, s1);
    let b = Vec3::new(s1 * s2, -c2, -s2 * c1);
    let (fa, fb) = (f.dot(a), f.dot(b));
    let t3 = libm::atan2f(fb, fa);
    let t4 = libm::atan2f(libm::sqrtf(fa * fa + fb * fb), f.dot(e));
    Ok(ArmAngles {
        theta_rad: [t1, t2, t3, t4],
    })
}

/// Analytic inverse kinematics: the wrist target and the swivel angle fix the elbow
/// ([`elbow_on_swivel`]), then [`angles_from_points`] gives θ1..θ4. The elbow angle equals the
/// cosine-rule value `acos((|W|² − L1² − L2²)/(2 L1 L2))`.
pub fn inverse(
    lengths: &ArmLengths,
    wrist_mm: Vec3,
    swivel_rad: f32,
) -> Result<ArmAngles, IkError> {
    let elbow = elbow_on_swivel(lengths, wrist_mm, swivel_rad)?;
    angles_from_points(elbow, wrist_mm)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ARM: ArmLengths = ArmLengths {
        upper_mm: 300.0,
        fore_mm: 250.0,
    };

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        a.sub(b).norm() <= tol
    }

    #[test]
    fn zero_pose_hangs_down() {
        let p = forward(&ARM, &ArmAngles::default());
        assert!(close(p.elbow_mm, Vec3::new(0.0, 0.0, -300.0), 1e-3));
        assert!(close(p.wrist_mm, Vec3::new(0.0, 0.0, -550.0), 1e-3));
    }

    #[test]
    fn closed_form_elbow_matches_dh_chain() {
        let a = ArmAngles {
            theta_rad: [0.3, -0.7, 1.1, 0.9],
        };
        let p = forward(&ARM, &a);
        let (s1, c1) = (0.3f32.sin(), 0.3f32.cos());
        let (s2, c2) = ((-0.7f32).sin(), (-0.7f32).cos());
        let want = Vec3::new(300.0 * s1 * c2, 300.0 * s2, -300.0 * c1 * c2);
        assert!(
            close(p.elbow_mm, want, 1e-3),
            "{:?} vs {:?}",
            p.elbow_mm,
            want
        );
    }

    #[test]
    fn ik_round_trip_and_cosine_rule() {
        let a = ArmAngles {
            theta_rad: [0.4, 0.2, -0.5, 1.2],
        };
        let p = forward(&ARM, &a);
        let phi = swivel_angle(p.elbow_mm, p.wrist_mm).unwrap();
        let b = inverse(&ARM, p.wrist_mm, phi).unwrap();
        let q = forward(&ARM, &b);
        assert!(close(q.elbow_mm, p.elbow_mm, 1e-3));
        assert!(close(q.wrist_mm, p.wrist_mm, 1e-3));
        for (x, y) in a.theta_rad.iter().zip(b.theta_rad) {
            assert!((x - y).abs() < 1e-4, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn unreachable_targets_are_errors() {
        assert!(matches!(
            inverse(&ARM, Vec3::new(0.0, 0.0, -600.0), 0.0),
            Err(IkError::TooFar { .. })
        ));
        assert!(matches!(
            inverse(&ARM, Vec3::new(0.0, 0.0, -10.0), 0.0),
            Err(IkError::TooClose { .. })
        ));
        assert!(matches!(
            inverse(&ARM, Vec3::ZERO, 0.0),
            Err(IkError::TooClose { .. })
        ));
        assert_eq!(
            inverse(&ARM, Vec3::new(f32::NAN, 0.0, 0.0), 0.0),
            Err(IkError::NonFinite)
        );
        let bad = ArmLengths {
            upper_mm: -1.0,
            fore_mm: 2.0,
        };
        assert_eq!(
            inverse(&bad, Vec3::new(0.0, 0.0, -1.0), 0.0),
            Err(IkError::NonPositiveLength)
        );
        assert_eq!(
            angles_from_points(Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0)),
            Err(IkError::DegenerateElbow)
        );
    }

    #[test]
    fn limits_name_the_joint() {
        let a = ArmAngles {
            theta_rad: [0.0, 0.0, 0.0, -0.1],
        };
        assert_eq!(
            JointLimits::HUMAN.check(&a),
            Err(IkError::OutOfLimits {
                joint: 3,
                angle_rad: -0.1
            })
        );
        assert!(JointLimits::ANALYTIC.check(&ArmAngles::default()).is_ok());
    }
}
