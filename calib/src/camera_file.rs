//! The camera file: one calibrated camera as TOML, the section a rig file holds per camera
//! (`[camera.intrinsics]`, `[camera.extrinsics]`, the identity for a mono calibration). Written by
//! `gesticam calibrate --points … --out camera.toml` (or `--left` images without `--right`).
//!
//! ```toml
//! format = "gesticam-camera"
//! version = 1
//! [camera.intrinsics]
//! fx = 536.07 ...
//! [camera.extrinsics]
//! rotation = { m = [[1.0, 0.0, 0.0], ...] }
//! ```

use crate::rig_file::{RigFileError, check_head};
use gesticam_core::camera::Camera;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The `format` value of a camera file.
pub const FORMAT: &str = "gesticam-camera";
/// The camera file version this build reads and writes.
pub const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlCamera {
    format: String,
    version: u32,
    camera: Camera,
}

/// The camera as TOML text.
pub fn to_toml(camera: &Camera) -> Result<String, String> {
    toml::to_string_pretty(&TomlCamera {
        format: FORMAT.into(),
        version: VERSION,
        camera: *camera,
    })
    .map_err(|e| e.to_string())
}

/// Parses camera TOML text (validating the camera); `path` names the source in errors.
pub fn from_toml(text: &str, path: &Path) -> Result<Camera, RigFileError> {
    check_head(text, path, FORMAT, VERSION)?;
    let c: TomlCamera = toml::from_str(text).map_err(|e| RigFileError::Invalid {
        path: path.to_path_buf(),
        what: e.to_string(),
    })?;
    Ok(c.camera)
}

/// Reads a camera TOML file.
pub fn load_toml(path: &Path) -> Result<Camera, RigFileError> {
    from_toml(&crate::rig_file::read_text(path)?, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        crate::rig_file::tests::rig().left
    }

    #[test]
    fn round_trip_is_exact_and_bad_files_are_named() {
        let text = to_toml(&camera()).unwrap();
        assert!(text.contains("[camera.intrinsics]"), "{text}");
        assert_eq!(from_toml(&text, Path::new("c.toml")).unwrap(), camera());
        let e = from_toml(
            &text.replace("gesticam-camera", "gesticam-rig"),
            Path::new("r.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("r.toml:") && e.contains("format"), "{e}");
        let e = from_toml(
            &text.replacen("fx = 536.", "fx = -536.", 1),
            Path::new("n.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("n.toml:") && e.contains("fx"), "{e}");
        let e = from_toml(&format!("extra = 1\n{text}"), Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("extra"), "{e}");
    }
}
