//! Where the rig stands: Kinect skeletons into the rig's world frame, the floor, and the rig a
//! scene is rendered with and the rig it writes.
//!
//! **Axes.** The Kinect's: `x` towards its left (a person facing it has it on their right),
//! `y` up, `z` towards the person, metres. The rig's world (`gesticam_core::body`): origin at the
//! left camera's centre, `y` down, `x` the camera's horizontal right, `z` horizontal forward,
//! mm. With no offset and no rotation the left camera sits where the Kinect was and looks where
//! it looked, and a Kinect point `(x, y, z)` is the world point `1000·(−x, −y, z)`: a rotation
//! by 180° about the optical axis, so the Kinect's left, where a facing person's right shoulder
//! is, becomes the image's left.
//!
//! **Placement.** `camera_offset_mm` moves the left camera in the Kinect's axes; yaw turns it
//! to its left about the vertical (the world frame turns with it, so its `z` stays the
//! camera's horizontal forward); pitch tilts it down and roll turns it about its optical axis —
//! those two stay in the left camera's extrinsics, so the world stays level and the floor is the
//! plane `y = height`. The floor is the lowest foot joint over the sequence (its 2nd
//! percentile, so a glitch does not sink it); the left camera's height above it goes into the
//! written rig.

use super::motion::Skeleton;
use anyhow::{Result, bail};
use gesticam_core::camera::{Camera, Extrinsics, StereoRig};
use gesticam_core::math::{Mat3, Vec3};

/// The rig's pose relative to the Kinect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// The left camera's position in the Kinect's axes, mm.
    pub offset_mm: [f32; 3],
    /// Yaw, pitch, roll, radians.
    pub yaw: f32,
    /// Pitch (down positive), radians.
    pub pitch: f32,
    /// Roll, radians.
    pub roll: f32,
}

impl Placement {
    /// From the settings' offset (mm) and rotation (degrees).
    pub fn new(offset_mm: [f32; 3], rotation_deg: [f32; 3]) -> Placement {
        let r = rotation_deg.map(f32::to_radians);
        Placement {
            offset_mm,
            yaw: r[0],
            pitch: r[1],
            roll: r[2],
        }
    }

    /// A Kinect point (m) in the rig's world (mm).
    pub fn to_world(&self, k: [f32; 3]) -> Vec3 {
        let o = self.offset_mm;
        // Kinect-aligned, y down, origin at the camera
        let d = Vec3::new(
            -1000.0 * k[0] + o[0],
            -1000.0 * k[1] + o[1],
            1000.0 * k[2] - o[2],
        );
        let (s, c) = self.yaw.sin_cos();
        // the world's axes after the yaw: x = (cos, 0, sin), z = (−sin, 0, cos)
        Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// The left camera's rotation world → camera: pitch about the world's `x`, then roll about
    /// the camera's optical axis.
    pub fn left_rotation(&self) -> Mat3 {
        let (sp, cp) = self.pitch.sin_cos();
        // camera axes in world coordinates when looking down by `pitch`
        let pitch = Mat3::from_rows(
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, cp, -sp),
            Vec3::new(0.0, sp, cp),
        );
        let (sr, cr) = self.roll.sin_cos();
        let roll = Mat3::from_rows(
            Vec3::new(cr, sr, 0.0),
            Vec3::new(-sr, cr, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        );
        roll.mul(&pitch)
    }

    /// The floor's `y` in the world (mm, down positive) from the sequence's skeletons: the 2nd
    /// percentile of the lower foot joint. `None` without a skeleton.
    pub fn floor_mm(&self, frames: &[Option<Skeleton>]) -> Option<f32> {
        let mut ys: Vec<f32> = frames
            .iter()
            .flatten()
            .map(|s| {
                let (l, r) = (self.to_world(s[15]), self.to_world(s[19]));
                l.y.max(r.y)
            })
            .filter(|y| y.is_finite())
            .collect();
        if ys.is_empty() {
            return None;
        }
        ys.sort_by(f32::total_cmp);
        // the lowest feet have the largest y (down): the 98th percentile of y
        Some(ys[(ys.len() - 1) * 98 / 100])
    }
}

/// A rotation about the camera's vertical (its `y`) by `deg` degrees.
fn about_vertical(deg: f32) -> Mat3 {
    let (s, c) = deg.to_radians().sin_cos();
    Mat3::from_rows(
        Vec3::new(c, 0.0, -s),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(s, 0.0, c),
    )
}

/// The rig a scene writes (`written`: the calibrated relative pose, the left camera placed,
/// the floor height) and the one its frames are rendered with (`render`: the same, with the
/// right camera turned by `rig_error_deg` about its vertical).
pub struct Rigs {
    /// The calibrated rig as placed: what `DIR/rig.toml` holds.
    pub written: StereoRig,
    /// What the frames were rendered with.
    pub render: StereoRig,
}

/// Places `calibrated` (already at the scene's image size): the left camera at the world's
/// origin with `placement`'s pitch and roll, the right camera where the calibration puts it
/// relative to the left, `height_mm` above the floor.
pub fn place_rig(
    calibrated: &StereoRig,
    placement: &Placement,
    height_mm: f32,
    rig_error_deg: f32,
) -> Result<Rigs> {
    if !(height_mm.is_finite() && height_mm > 0.0) {
        bail!(
            "the left camera is {height_mm} mm above the floor: the placement puts it at or below the floor"
        );
    }
    let (l, r) = (calibrated.left.extrinsics(), calibrated.right.extrinsics());
    // X_r = R_lr X_l + T_lr, whatever the calibration's world
    let r_lr = r.rotation.mul(&l.rotation.transpose());
    let t_lr = r.translation_mm.sub(r_lr.mul_vec(l.translation_mm));
    let rl = placement.left_rotation();
    let left = Camera::new(
        *calibrated.left.intrinsics(),
        Extrinsics {
            rotation: rl,
            translation_mm: Vec3::ZERO,
        },
    )?;
    let right_at = |err: Mat3| -> Result<Camera> {
        Ok(Camera::new(
            *calibrated.right.intrinsics(),
            Extrinsics {
                rotation: err.mul(&r_lr).mul(&rl),
                translation_mm: err.mul_vec(t_lr),
            },
        )?)
    };
    let written = StereoRig {
        left,
        right: right_at(Mat3::IDENTITY)?,
        left_height_above_floor_mm: height_mm,
    };
    let render = StereoRig {
        right: right_at(about_vertical(rig_error_deg))?,
        ..written
    };
    Ok(Rigs { written, render })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_placement_mirrors_the_kinect_axes() {
        let p = Placement::new([0.0; 3], [0.0; 3]);
        let w = p.to_world([0.2, 0.5, 2.5]);
        assert!(w.sub(Vec3::new(-200.0, -500.0, 2500.0)).norm() < 1e-3);
        // moving the camera up by 1 m puts the person 1 m lower in the world (y down)
        let up = Placement::new([0.0, 1000.0, 0.0], [0.0; 3]);
        assert!((up.to_world([0.2, 0.5, 2.5]).y - 500.0).abs() < 1e-3);
        // turning the camera to its left by 90°: a point straight ahead is now on its right
        let yaw = Placement::new([0.0; 3], [90.0, 0.0, 0.0]);
        let q = yaw.to_world([0.0, 0.0, 2.0]);
        assert!(q.sub(Vec3::new(2000.0, 0.0, 0.0)).norm() < 1e-2, "{q:?}");
        // looking down: a point on the optical axis of the tilted camera
        let down = Placement::new([0.0; 3], [0.0, 30.0, 0.0]);
        let r = down.left_rotation();
        let ahead = Vec3::new(0.0, 30f32.to_radians().sin(), 30f32.to_radians().cos());
        assert!(r.mul_vec(ahead).sub(Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-5);
        assert!(r.orthonormality_error() < 1e-5 && r.det() > 0.0);
    }
}
