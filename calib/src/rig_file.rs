//! The rig file: a [`StereoRig`] as TOML for people, and as the versioned postcard blob the
//! board loads. One loader per format; both validate every camera on the way in.
//!
//! TOML layout (`format` and `version` first, then the rig as core serialises it):
//! ```toml
//! format = "gesticam-rig"
//! version = 1
//! left_height_above_floor_mm = 1500.0
//! [left.intrinsics]
//! fx = 536.07 ...
//! [left.extrinsics]
//! rotation = { m = [[1.0, 0.0, 0.0], ...] }
//! translation_mm = { x = 0.0, y = 0.0, z = 0.0 }
//! ```

use crate::model::IntrinsicParams;
use crate::stereo::StereoCalibration;
use gesticam_core::camera::{
    Camera, CameraError, Distortion, Extrinsics, Intrinsics, RIG_BLOB_MAX_BYTES, RigBlobError,
    StereoRig,
};
use gesticam_core::math::{Mat3, Vec3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` value of a rig file.
pub const FORMAT: &str = "gesticam-rig";
/// The rig file version this build reads and writes.
pub const VERSION: u32 = 1;

/// A rig file problem, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum RigFileError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The TOML is malformed or a camera is invalid.
    #[error("{path}: {what}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// The postcard blob was rejected.
    #[error("{path}: {source}")]
    Blob {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: RigBlobError,
    },
}

#[derive(Serialize, Deserialize)]
struct TomlRig {
    format: String,
    version: u32,
    #[serde(flatten)]
    rig: StereoRig,
}

/// Core intrinsics (f32) of estimated `f64` intrinsics.
pub fn core_intrinsics(
    k: &IntrinsicParams,
    width: u32,
    height: u32,
) -> Result<Intrinsics, CameraError> {
    let narrow = |w: u32| u16::try_from(w).map_err(|_| CameraError::EmptyImage);
    let d = k.distortion;
    let out = Intrinsics {
        fx: k.fx as f32,
        fy: k.fy as f32,
        cx: k.cx as f32,
        cy: k.cy as f32,
        skew: k.skew as f32,
        distortion: Distortion::from_array([
            d[0] as f32,
            d[1] as f32,
            d[2] as f32,
            d[3] as f32,
            d[4] as f32,
        ]),
        width: narrow(width)?,
        height: narrow(height)?,
    };
    out.validate()?;
    Ok(out)
}

/// The rig of a stereo calibration. The world frame is the left camera's (left extrinsics are
/// the identity); the right camera's pose is `X_right = R · X_left + T`, with `T` converted to mm
/// by `unit_mm` (mm per unit of the object points: 1 when the board was given in mm).
pub fn rig_from_stereo(
    s: &StereoCalibration,
    unit_mm: f64,
    left_height_above_floor_mm: f32,
) -> Result<StereoRig, CameraError> {
    let r = crate::model::rotation_from_vector(s.rotation_vector);
    let mut m = [[0.0f32; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = r[(i, j)] as f32;
        }
    }
    let t = s.translation.map(|x| (x * unit_mm) as f32);
    let left = Camera::new(
        core_intrinsics(&s.left.intrinsics, s.left.width, s.left.height)?,
        Extrinsics::IDENTITY,
    )?;
    let right = Camera::new(
        core_intrinsics(&s.right.intrinsics, s.right.width, s.right.height)?,
        Extrinsics {
            rotation: Mat3 { m },
            translation_mm: Vec3::new(t[0], t[1], t[2]),
        },
    )?;
    if !left_height_above_floor_mm.is_finite() {
        return Err(CameraError::NonFinite("left_height_above_floor_mm"));
    }
    Ok(StereoRig {
        left,
        right,
        left_height_above_floor_mm,
    })
}

/// The rig as TOML text.
pub fn to_toml(rig: &StereoRig) -> Result<String, String> {
    toml::to_string_pretty(&TomlRig {
        format: FORMAT.into(),
        version: VERSION,
        rig: *rig,
    })
    .map_err(|e| e.to_string())
}

/// Checks a gesticam TOML file's `format` and `version` before the rest is read.
pub(crate) fn check_head(
    text: &str,
    path: &Path,
    format: &str,
    version: u32,
) -> Result<(), RigFileError> {
    let invalid = |what: String| RigFileError::Invalid {
        path: path.to_path_buf(),
        what,
    };
    #[derive(Deserialize)]
    struct Head {
        format: Option<String>,
        version: Option<u32>,
    }
    let head: Head = toml::from_str(text).map_err(|e| invalid(e.to_string()))?;
    if head.format.as_deref() != Some(format) {
        return Err(invalid(format!(
            "format is {:?}, expected \"{format}\"",
            head.format
        )));
    }
    if head.version != Some(version) {
        return Err(invalid(format!(
            "version {:?}, this build reads {version}",
            head.version
        )));
    }
    Ok(())
}

/// Parses rig TOML text; `path` names the source in errors.
pub fn from_toml(text: &str, path: &Path) -> Result<StereoRig, RigFileError> {
    let invalid = |what: String| RigFileError::Invalid {
        path: path.to_path_buf(),
        what,
    };
    check_head(text, path, FORMAT, VERSION)?;
    let r: TomlRig = toml::from_str(text).map_err(|e| invalid(e.to_string()))?;
    if !r.rig.left_height_above_floor_mm.is_finite() {
        return Err(invalid("left_height_above_floor_mm is not finite".into()));
    }
    Ok(r.rig)
}

/// Reads a rig TOML file.
pub fn load_toml(path: &Path) -> Result<StereoRig, RigFileError> {
    from_toml(&read_text(path)?, path)
}

/// A TOML file's text, or the I/O error naming it.
pub(crate) fn read_text(path: &Path) -> Result<String, RigFileError> {
    std::fs::read_to_string(path).map_err(|source| RigFileError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes a rig TOML file.
pub fn save_toml(path: &Path, rig: &StereoRig) -> Result<(), RigFileError> {
    let text = to_toml(rig).map_err(|what| RigFileError::Invalid {
        path: path.to_path_buf(),
        what,
    })?;
    std::fs::write(path, text).map_err(|source| RigFileError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The board's postcard blob of a rig.
pub fn to_blob(rig: &StereoRig) -> Result<Vec<u8>, RigBlobError> {
    let mut buf = [0u8; RIG_BLOB_MAX_BYTES];
    let n = rig.to_postcard(&mut buf)?;
    Ok(buf[..n].to_vec())
}

/// Writes the postcard blob.
pub fn save_blob(path: &Path, rig: &StereoRig) -> Result<(), RigFileError> {
    let blob = to_blob(rig).map_err(|source| RigFileError::Blob {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::write(path, blob).map_err(|source| RigFileError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a postcard blob.
pub fn load_blob(path: &Path) -> Result<StereoRig, RigFileError> {
    let bytes = std::fs::read(path).map_err(|source| RigFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    StereoRig::from_postcard(&bytes).map_err(|source| RigFileError::Blob {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use gesticam_core::camera::{Camera, Distortion, Extrinsics, Intrinsics};
    use gesticam_core::math::{Mat3, Vec3};

    /// Bouguet's left camera (OpenCV's stereo_calib figures) and a right one 100 mm beside it.
    pub(crate) fn rig() -> StereoRig {
        let k = Intrinsics {
            fx: 536.07,
            fy: 536.02,
            cx: 342.37,
            cy: 235.54,
            skew: 0.0,
            distortion: Distortion::from_array([-0.2651, -0.0467, 0.00183, -0.00031, 0.2523]),
            width: 640,
            height: 480,
        };
        let right = Extrinsics {
            rotation: Mat3::from_rotation_vector(Vec3::new(0.00456, 0.00315, -0.00382)),
            translation_mm: Vec3::new(-100.14, 1.16, -0.01),
        };
        StereoRig {
            left: Camera::new(k, Extrinsics::IDENTITY).unwrap(),
            right: Camera::new(k, right).unwrap(),
            left_height_above_floor_mm: 1432.5,
        }
    }

    #[test]
    fn toml_to_postcard_to_core_is_exact() {
        let r = rig();
        let text = to_toml(&r).unwrap();
        let back = from_toml(&text, Path::new("rig.toml")).unwrap();
        assert_eq!(back, r);
        let blob = to_blob(&back).unwrap();
        assert_eq!(StereoRig::from_postcard(&blob).unwrap(), r);
    }

    #[test]
    fn bad_toml_names_the_file_and_problem() {
        let text = to_toml(&rig()).unwrap();
        let e = from_toml(
            &text.replace("version = 1", "version = 7"),
            Path::new("a.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("a.toml:") && e.contains("version"), "{e}");
        let e = from_toml("format = 3", Path::new("b.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("b.toml:"), "{e}");
        let bad_focal = text.replacen("fx = 536.", "fx = -536.", 1);
        let e = from_toml(&bad_focal, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("fx"), "{e}");
        let e = load_toml(Path::new("/nonexistent/rig.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/rig.toml"), "{e}");
    }
}
