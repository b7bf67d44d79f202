//! The pipeline: the one place that wires the stages together (STYLE.md: data flows one way,
//! no stage reaches back into an earlier one).
//!
//! - [`frontend`]: one camera's background → skin → blobs → hypotheses.
//! - [`tracker`]: both front ends → head and hands in space → body → arm filters → pose.
//! - [`gestures`]: the tracker → camera features → the gesture recogniser: events.

pub mod frontend;
pub mod gestures;
pub mod tracker;
