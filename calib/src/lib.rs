//! # gesticam-calib
//!
//! Calibration on the host. It produces the rig type that `gesticam-core` defines
//! ([`gesticam_core::camera::StereoRig`]) and writes it in the two forms the rest reads:
//!
//! - [`rig_file`]: the human-readable rig file (TOML), and the postcard blob the board loads.
#![deny(clippy::unwrap_used, clippy::expect_used)]
// `!(x > 0.0)` is deliberate: it is also true for NaN, so every such guard rejects NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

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
