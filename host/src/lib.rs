//! # gesticam-host
//!
//! The host side of gesticam: the `gesticam` command and the library behind it. It reads files,
//! keeps clocks and threads, and feeds [`gesticam_core`] — which knows none of these — with
//! validated data.
//!
//! - [`calibrate_cmd`]: `gesticam calibrate`, chessboard images or correspondences to a rig.
//! - [`data`]: where the shared real data sets are (`GESTICAM_DATA`) and how tests skip or fail
//!   when they are missing.
//! - [`msrc12`]: the one loader of MSRC-12 Kinect recordings (`.csv`, `.csv.gz`, `.tagstream`).
//! - [`torso`]: arm points of a skeleton in the kinematic base frame of each arm.
//! - [`vectors`]: the generator of the shared test vectors (`gesticam vectors generate`).
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod background_cmd;
pub mod bench_cmd;
pub mod calibrate_cmd;
pub mod color;
pub mod data;
pub mod frames;
pub mod msrc12;
pub mod scene;
pub mod skin_cmd;
pub mod torso;
pub mod vectors;
