//! # gesticam-core
//!
//! The part of gesticam that runs on the camera board: `#![no_std]`, no allocator, fixed
//! capacities, and the same bits on a Cortex-M4F as on the x86 host.
//!
//! The modules follow the thesis pipeline, one stage each; data flows one way, and only the
//! pipeline wires stages together:
//!
//! | stage | module | what it guarantees |
//! |---|---|---|
//! | frames | [`image`] | a view that passed `new` never indexes out of bounds |
//! | cameras | [`camera`] | projection and back-projection of a validated rig never divide by zero |
//! | body model | [`body`] | limb lengths from the head's height; body frames of a yaw; arm frames |
//! | head and hands in space | [`locate`] | a target that cannot be located is `None`, never NaN |
//! | arm model | [`kinematics`] | FK is total; IK returns a typed error for unreachable targets |
//! | arm tracker | [`arm_tracker`] | coupled yaw/arm filters; angles stay within the joint limits |
//! | particles | [`particles`] | weights are finite, non-negative and sum to one after `normalize` |
//! | pose output | [`pose`] | the camera feature set of a tracked pose; causal; never NaN |
//! | output gate | [`gate`] | O(F) per pose, NaN poses are gaps, first pose always emitted |
//! | networks | [`mlp`] | fixed-size inference, bit-identical host/board, int16 path within its bound |
//! | gestures | [`gestures`] | causal; gaps and NaN never fire; re-arming and refractory period |
//! | wiring | [`pipeline`] | one camera's front end; (the whole pipeline) |
//! | test vectors | `vectors` (feature `vectors`) | one wire format read by core tests, the host and the board |
//!
//! ## Numbers
//! Geometry, particles and networks are `f32`. Every transcendental function is called through
//! [`libm`] explicitly (never `std`'s, which links glibc on the host and would make host and board
//! disagree), so a result computed on the host is bit-identical to the board's. `+ − × ÷` and
//! `sqrt` are IEEE-754 exact on both. Fixed-point values say their format in their names
//! (`weight_q16`), lengths their unit (`len_mm`), angles theirs (`angle_rad`).
//!
//! ## Features
//! - `defmt`: derives `defmt::Format` on the error types, for firmware logging.
//! - `vectors`: the shared test-vector format and its `compute` for every group (what the
//!   host's generator, the integration tests and the emulated board run). A firmware that only
//!   recognises gestures leaves it off and links no test code.
//!
//! ## Errors
//! Every operation that can fail on input returns a small error enum of its own, with `Display`,
//! `core::error::Error` and (feature `defmt`) `defmt::Format`. Nothing in this crate panics on
//! input: `unwrap`, `expect` and `panic!` are denied outside tests.
#![no_std]
// `!(x > 0.0)` is the NaN-rejecting form of a bound check, used on purpose throughout.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

#[cfg(test)]
extern crate std;

pub mod arm_tracker;
pub mod background;
pub mod blobs;
pub mod body;
pub mod camera;
pub mod crc;
pub mod gate;
pub mod gestures;
pub mod hypotheses;
pub mod image;
pub mod kinematics;
pub mod locate;
pub mod math;
pub mod mlp;
pub mod particles;
pub mod pipeline;
pub mod pose;
pub mod skin;
#[cfg(any(test, feature = "vectors"))]
pub mod vectors;
