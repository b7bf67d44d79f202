//! Vector groups of [`crate::camera`]: projection, and undistortion with back-projection.
//!
//! Input: a camera (`fx fy cx cy skew k1 k2 p1 p2 k3` f32, `width height` u16, rotation vector
//! 3×f32, translation mm 3×f32), a count `n` u32, then `n` points (3×f32 world mm for
//! projection, 2×f32 pixels for unprojection).
//! Output: a camera status byte (0 = valid, else [`camera_error_code`]); for a valid camera, per
//! point a status byte and the result's f32 bit patterns (zeros after an error).

use super::{Reader, VectorError, Writer};
use crate::camera::{Camera, CameraError, Distortion, Extrinsics, Intrinsics};
use crate::math::{Mat3, Vec3};

/// A stable byte for each camera error (0 is success).
pub fn camera_error_code(e: &CameraError) -> u8 {
    match e {
        CameraError::NonFinite(_) => 1,
        CameraError::NonPositiveFocal(_) => 2,
        CameraError::NotARotation { .. } => 3,
        CameraError::BehindCamera { .. } => 4,
        CameraError::NonFiniteInput => 5,
        CameraError::UndistortDiverged { .. } => 6,
        CameraError::EmptyImage => 7,
        CameraError::SizeMismatch => 8,
        CameraError::NoBaseline => 9,
        CameraError::ParallelRays => 10,
    }
}

/// Encodes a camera as the groups read it.
pub fn encode_camera(
    w: &mut Writer<'_>,
    k: &Intrinsics,
    rotation_vector: [f32; 3],
    translation_mm: [f32; 3],
) -> Result<(), VectorError> {
    w.f32s(&[k.fx, k.fy, k.cx, k.cy, k.skew])?;
    w.f32s(&k.distortion.to_array())?;
    w.u16(k.width)?;
    w.u16(k.height)?;
    w.f32s(&rotation_vector)?;
    w.f32s(&translation_mm)
}

fn decode_camera(r: &mut Reader<'_>) -> Result<Result<Camera, CameraError>, VectorError> {
    let [fx, fy, cx, cy, skew] = r.f32s::<5>()?;
    let distortion = Distortion::from_array(r.f32s::<5>()?);
    let (width, height) = (r.u16()?, r.u16()?);
    let rv = r.f32s::<3>()?;
    let t = r.f32s::<3>()?;
    let k = Intrinsics {
        fx,
        fy,
        cx,
        cy,
        skew,
        distortion,
        width,
        height,
    };
    let e = Extrinsics {
        rotation: Mat3::from_rotation_vector(Vec3::from_array(rv)),
        translation_mm: Vec3::from_array(t),
    };
    Ok(Camera::new(k, e))
}

fn status<T>(w: &mut Writer<'_>, res: &Result<T, CameraError>) -> Result<(), VectorError> {
    w.u8(match res {
        Ok(_) => 0,
        Err(e) => camera_error_code(e),
    })
}

/// Encodes a projection vector's input: camera, then world points (mm).
pub fn encode_project(
    w: &mut Writer<'_>,
    k: &Intrinsics,
    rotation_vector: [f32; 3],
    translation_mm: [f32; 3],
    points_mm: &[[f32; 3]],
) -> Result<(), VectorError> {
    encode_camera(w, k, rotation_vector, translation_mm)?;
    w.u32(points_mm.len() as u32)?;
    points_mm.iter().try_for_each(|p| w.f32s(p))
}

/// Encodes an unprojection vector's input: camera, then pixels.
pub fn encode_unproject(
    w: &mut Writer<'_>,
    k: &Intrinsics,
    rotation_vector: [f32; 3],
    translation_mm: [f32; 3],
    pixels: &[[f32; 2]],
) -> Result<(), VectorError> {
    encode_camera(w, k, rotation_vector, translation_mm)?;
    w.u32(pixels.len() as u32)?;
    pixels.iter().try_for_each(|p| w.f32s(p))
}

pub(super) fn compute_project(r: &mut Reader<'_>, w: &mut Writer<'_>) -> Result<u32, VectorError> {
    let cam = decode_camera(r)?;
    status(w, &cam)?;
    let n = r.u32()?;
    for _ in 0..n {
        let p = Vec3::from_array(r.f32s::<3>()?);
        if let Ok(cam) = &cam {
            let res = cam.project(p);
            status(w, &res)?;
            w.f32s(&res.unwrap_or([0.0; 2]))?;
        }
    }
    Ok(n)
}

pub(super) fn compute_unproject(
    r: &mut Reader<'_>,
    w: &mut Writer<'_>,
) -> Result<u32, VectorError> {
    let cam = decode_camera(r)?;
    status(w, &cam)?;
    let n = r.u32()?;
    for _ in 0..n {
        let [u, v] = r.f32s::<2>()?;
        if let Ok(cam) = &cam {
            let und = cam.undistort_pixel(u, v);
            status(w, &und)?;
            w.f32s(&und.unwrap_or([0.0; 2]))?;
            let ray = cam.back_project(u, v);
            status(w, &ray)?;
            match ray {
                Ok(ray) => {
                    w.f32s(&ray.origin_mm.to_array())?;
                    w.f32s(&ray.direction.to_array())?;
                }
                Err(_) => w.f32s(&[0.0; 6])?,
            }
        }
    }
    Ok(n)
}
