//! # gesticam-host
//!
//! The host side of gesticam: the `gesticam` command and the library behind it. It reads files,
//! keeps clocks and threads, and feeds [`gesticam_core`] — which knows none of these — with
//! validated data. The folders follow the pipeline, as core's modules do:
//!
//! | stage | module | what |
//! |---|---|---|
//! | calibration | [`calibrate`] | chessboard images, correspondences or OpenCV YAML → a rig |
//! | front end | [`frontend`] | frames from files; background and skin stages, scored; beside OpenCV |
//! | recognition | [`recognition`] | MSRC-12 and recordings → features → training → models → scores |
//! | scenes | [`synth`] | stereo video with ground truth, rendered from real motion through a rig |
//! | test vectors | [`vectors`] | the generator of the shared vectors core, host and board check |
//!
//! Each subcommand of `gesticam` is one `*_cmd` module (its arguments and `handle`);
//! [`cli`] holds what they share and [`data`] finds the shared real data sets for tests.
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod calibrate;
pub mod cli;
pub mod data;
pub mod frontend;
pub mod notes;
pub mod output;
pub mod recognition;
pub mod synth;
pub mod tracker;
pub mod vectors;

pub mod background_cmd;
pub mod bench_cmd;
pub mod calibrate_cmd;
pub mod config_cmd;
pub mod cv_cmd;
pub mod eval_cmd;
pub mod export_cmd;
pub mod run_cmd;
pub mod skin_cmd;
pub mod synth_cmd;
pub mod track_cmd;
pub mod train_cmd;
pub mod tune_cmd;
pub mod vectors_cmd;
