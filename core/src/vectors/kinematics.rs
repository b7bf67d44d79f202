//! Vector groups of [`crate::kinematics`].
//!
//! Forward — input: `upper_mm fore_mm` f32, `n` u32, `n × θ1..θ4` f32; output per pose: elbow
//! and wrist (6×f32).
//! Inverse — input: `upper_mm fore_mm` f32, `n` u32, `n × (wrist 3×f32, swivel f32)`; output per
//! target: a status byte ([`ik_error_code`]) and θ1..θ4 (zeros after an error).

use super::{Reader, VectorError, Writer};
use crate::kinematics::{self, ArmAngles, ArmLengths, IkError};
use crate::math::Vec3;

/// A stable byte for each IK error (0 is success).
pub fn ik_error_code(e: &IkError) -> u8 {
    match e {
        IkError::NonFinite => 1,
        IkError::NonPositiveLength => 2,
        IkError::TooFar { .. } => 3,
        IkError::TooClose { .. } => 4,
        IkError::DegenerateElbow => 5,
        IkError::OutOfLimits { .. } => 6,
    }
}

/// Encodes a forward-kinematics vector's input.
pub fn encode_forward(
    w: &mut Writer<'_>,
    l: &ArmLengths,
    poses: &[[f32; 4]],
) -> Result<(), VectorError> {
    w.f32s(&[l.upper_mm, l.fore_mm])?;
    w.u32(poses.len() as u32)?;
    poses.iter().try_for_each(|p| w.f32s(p))
}

/// Encodes an inverse-kinematics vector's input: `(wrist x, y, z, swivel)` per target.
pub fn encode_inverse(
    w: &mut Writer<'_>,
    l: &ArmLengths,
    targets: &[[f32; 4]],
) -> Result<(), VectorError> {
    encode_forward(w, l, targets)
}

fn lengths(r: &mut Reader<'_>) -> Result<ArmLengths, VectorError> {
    let [upper_mm, fore_mm] = r.f32s::<2>()?;
    Ok(ArmLengths { upper_mm, fore_mm })
}

pub(super) fn compute_forward(r: &mut Reader<'_>, w: &mut Writer<'_>) -> Result<u32, VectorError> {
    let l = lengths(r)?;
    let n = r.u32()?;
    for _ in 0..n {
        let a = ArmAngles {
            theta_rad: r.f32s::<4>()?,
        };
        let p = kinematics::forward(&l, &a);
        w.f32s(&p.elbow_mm.to_array())?;
        w.f32s(&p.wrist_mm.to_array())?;
    }
    Ok(n)
}

pub(super) fn compute_inverse(r: &mut Reader<'_>, w: &mut Writer<'_>) -> Result<u32, VectorError> {
    let l = lengths(r)?;
    let n = r.u32()?;
    for _ in 0..n {
        let [x, y, z, phi] = r.f32s::<4>()?;
        match kinematics::inverse(&l, Vec3::new(x, y, z), phi) {
            Ok(a) => {
                w.u8(0)?;
                w.f32s(&a.theta_rad)?;
            }
            Err(e) => {
                w.u8(ik_error_code(&e))?;
                w.f32s(&[0.0; 4])?;
            }
        }
    }
    Ok(n)
}
