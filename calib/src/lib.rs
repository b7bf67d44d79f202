//! # gesticam-calib
//!
//! Calibration on the host. It produces the rig type that `gesticam-core` defines
//! ([`gesticam_core::camera::StereoRig`]) and writes it in the two forms the rest reads:
//!
//! - [`rig_file`]: the human-readable rig file (TOML), and the postcard blob the board loads.
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod chessboard;
pub mod draw;
pub mod lm;
pub mod model;
pub mod mono;
pub mod opencv_yaml;
pub mod points_csv;
pub mod rig_file;
pub mod stereo;
pub mod subpix;
