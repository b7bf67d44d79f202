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
//! - [`features`]: pose features of skeletons (IK angles, yaw, hands, legs, velocities) and
//!   labelled sequences; [`recording`]: the plain `.gcrec` format for users' own gestures.
//! - [`train`]: phase labels, window samples, the thesis's and the better optimiser;
//!   [`model`]: model folders, threshold selection, causal runs; [`eval`]: the event-matching
//!   protocol; [`plot`]: loss curves; [`recognize_cmd`]: the `train`, `eval`, `cv`, `bench`
//!   and `export-recording` commands.
//! - [`vectors`]: the generator of the shared test vectors (`gesticam vectors generate`).
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod background_cmd;
pub mod bench_cmd;
pub mod calibrate_cmd;
pub mod color;
pub mod data;
pub mod eval;
pub mod features;
pub mod frames;
pub mod model;
pub mod msrc12;
pub mod plot;
pub mod recognize_cmd;
pub mod recording;
pub mod scene;
pub mod skin_cmd;
pub mod torso;
pub mod train;
pub mod vectors;
