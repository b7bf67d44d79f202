//! # gesticam-calib
//!
//! Calibration on the host. It turns photographs of a chessboard (or correspondences from another
//! detector) into the rig type that `gesticam-core` defines ([`gesticam_core::camera::StereoRig`]),
//! with the uncertainties a calibration report needs. The stages, in pipeline order:
//!
//! - [`chessboard`]: inner-corner detection on real images (saddle response, X-junction test,
//!   lattice growth, physical ordering) with per-image failure reasons ([`chessboard::DetectError`]).
//! - [`subpix`]: sub-pixel refinement by gradient orthogonality (OpenCV's `cornerSubPix`).
//! - [`points_csv`]: pre-detected correspondences, `view,X,Y,Z,u,v`.
//! - [`model`]: the `f64` camera model used for estimation (the same model as core's camera).
//! - [`lm`]: Levenberg–Marquardt with the covariance `(JᵀJ)⁻¹` at the solution.
//! - [`mono`]: homographies, Zhang's closed form, joint refinement of intrinsics, distortion
//!   (each term optionally fixed) and poses; RMS, per-view RMS, 3σ uncertainties.
//! - [`stereo`]: the right camera relative to the left, initialised from per-view poses and
//!   refined jointly with (optionally fixed) intrinsics.
//! - [`rig_file`]: the rig as TOML for people and as the postcard blob the board loads; the rig
//!   of a stereo calibration (world frame = left camera).
//! - [`opencv_yaml`]: OpenCV FileStorage YAML import and export (`M1 D1 M2 D2 R T`).
//! - [`draw`]: report pictures of corners and reprojections.
//!
//! Guarantees: nothing here panics on input (`unwrap`/`expect` are denied outside tests); every
//! failure is a typed error or a message naming the file and what is wrong; every computation is
//! deterministic.
#![deny(clippy::unwrap_used, clippy::expect_used)]
// `!(x > 0.0)` is deliberate: it is also true for NaN, so every such guard rejects NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod camera_file;
pub mod chessboard;
pub mod draw;
pub mod image_file;
pub mod lm;
pub mod model;
pub mod mono;
pub mod opencv_yaml;
pub mod points_csv;
pub mod rig_file;
pub mod stereo;
pub mod subpix;
