//! The equivalence run shared by the emulated board and the host build of firmware-sim: parse a
//! vector file, recompute every vector with `gesticam-core`, compare bit for bit, print one line
//! per group, and decide the exit status; or stream a whole pipeline sequence (`.gcs`,
//! [`gesticam_core::vectors::sequence`]) frame by frame and compare every frame's record.
#![no_std]

use core::fmt;
use gesticam_core::vectors::sequence::{self, CheckBuffers, Source};
use gesticam_core::vectors::{Group, VectorFile, Work, check_all};

/// Every vector identical.
pub const EXIT_IDENTICAL: u32 = 0;
/// A panic (core never panics on input; this means a bug).
pub const EXIT_PANIC: u32 = 1;
/// At least one vector differs or failed to compute.
pub const EXIT_MISMATCH: u32 = 2;
/// A hard fault on the board.
pub const EXIT_FAULT: u32 = 3;
/// The vector file is missing or malformed.
pub const EXIT_BAD_FILE: u32 = 4;

/// How a clock reading converts to what the summary reports.
#[derive(Clone, Copy, Debug)]
pub enum ClockUnit {
    /// SysTick ticks under QEMU `-icount shift=0`: 1 ns of virtual time per instruction, SysTick
    /// at 25 MHz, so one tick is 40 instructions.
    QemuTicks,
    /// Host nanoseconds.
    Nanos,
}

/// Runs every vector in `bytes`, printing through `out`; returns the exit status. `bytes` is
/// exactly one vector file: bytes after the length its header states are refused
/// ([`VectorFile::parse_exact`]), as are a bad checksum and a short file.
pub fn run(
    bytes: &[u8],
    scratch: &mut [u8],
    work: &mut Work<'_>,
    clock: impl FnMut() -> u64,
    unit: ClockUnit,
    mut out: impl FnMut(fmt::Arguments<'_>),
) -> u32 {
    let file = match VectorFile::parse_exact(bytes) {
        Ok(f) => f,
        Err(e) => {
            out(format_args!("vector file rejected: {e}"));
            return EXIT_BAD_FILE;
        }
    };
    let (n, same) = check_all(&file, scratch, work, clock, |r| {
        let g = Group::from_id(r.group);
        let name = g.map_or("unknown", |g| g.name());
        let per = g.map_or("unit", |g| g.unit());
        let verdict = if r.identical == r.vectors {
            "identical"
        } else {
            "MISMATCH"
        };
        let (label, total) = match unit {
            ClockUnit::QemuTicks => ("instructions", r.clock * 40),
            ClockUnit::Nanos => ("host_ns", r.clock),
        };
        out(format_args!(
            "{name:<18} {verdict:<9} vectors {:>3} identical {:>3} errors {} {label} {total} ({} per {per}, {} {per}s)",
            r.vectors,
            r.identical,
            r.errors,
            total / u64::from(r.units.max(1)),
            r.units
        ));
    });
    if n == same && n > 0 {
        out(format_args!("all {n} vectors identical"));
        EXIT_IDENTICAL
    } else {
        out(format_args!("{} of {n} vectors differ", n - same));
        EXIT_MISMATCH
    }
}

/// Streams the `.gcs` sequence `src` reads through the whole pipeline, comparing every frame's
/// record with the stored one; prints one summary line through `out` and returns the exit
/// status ([`EXIT_IDENTICAL`], [`EXIT_MISMATCH`] or [`EXIT_BAD_FILE`]).
pub fn run_sequence(
    src: &mut impl Source,
    bufs: CheckBuffers<'_>,
    work: &mut Work<'_>,
    clock: impl FnMut() -> u64,
    unit: ClockUnit,
    mut out: impl FnMut(fmt::Arguments<'_>),
) -> u32 {
    let c = match sequence::check(src, bufs, work, clock) {
        Ok(c) => c,
        Err(e) => {
            out(format_args!("sequence rejected: {e}"));
            return EXIT_BAD_FILE;
        }
    };
    let (label, total) = match unit {
        ClockUnit::QemuTicks => ("instructions", c.clock * 40),
        ClockUnit::Nanos => ("host_ns", c.clock),
    };
    let verdict = if c.all_identical() {
        "identical"
    } else {
        "MISMATCH"
    };
    out(format_args!(
        "sequence           {verdict:<9} frames {} identical {} status {} events {} {label} {total} ({} per stereo frame)",
        c.frames,
        c.identical,
        if c.status_identical {
            "identical"
        } else {
            "differs"
        },
        c.events,
        total / u64::from(c.frames.max(1)),
    ));
    if let Some(i) = c.first_mismatch {
        out(format_args!("first differing frame: {i}"));
    }
    if c.all_identical() && c.frames > 0 {
        EXIT_IDENTICAL
    } else {
        EXIT_MISMATCH
    }
}
