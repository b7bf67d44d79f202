//! Recognition on the host: from labelled recordings to a trained model and its scores.
//!
//! Data flows one way through the files of this folder:
//!
//! | step | module | what it is |
//! |---|---|---|
//! | skeletons | [`msrc12`] | the one loader of MSRC-12 Kinect recordings |
//! | arm frames | [`torso`] | a skeleton's arm points in each arm's kinematic base frame |
//! | features | [`features`], [`camera`] | pose features of a skeleton frame, their units; the camera feature set of a skeleton |
//! | sequences | [`sequence`], [`recording`], [`dataset`] | labelled feature sequences, the `.gcrec` format, folders by subject |
//! | labels | [`labels`] | stroke, preparation and retraction targets from the action points |
//! | training | [`train`] | configuration and presets, window samples, optimisers, networks |
//! | models | [`model`] | manifest and blobs on disk, fitting, decision settings, causal runs |
//! | scores | [`eval`], [`cv`] | the event-matching protocol; leave-subjects-out cross-validation |
//! | pictures | [`plot`] | loss curves |

pub mod camera;
pub mod cv;
pub mod dataset;
pub mod eval;
pub mod features;
pub mod labels;
pub mod model;
pub mod msrc12;
pub mod plot;
pub mod recording;
pub mod sequence;
pub mod torso;
pub mod train;
