//! gesticam-core on an emulated Cortex-M4F board (QEMU `mps2-an386`), checking the shared test
//! vectors bit for bit against the host build.
//!
//! On the board the runner (`qemu-run.sh`, wired as the cargo runner of the thumb target) writes
//! the vector file's length to [`board::VECTORS_LEN_ADDR`], loads the file into RAM at
//! [`board::VECTORS_ADDR`] and boots this firmware; it exits through
//! semihosting with the status of [`gesticam_firmware_sim::run`]. Built for the host, the same
//! program reads the file from disk (first argument, default `tests/vectors/core.gcv`).
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(target_os = "none")]
mod board;

#[cfg(not(target_os = "none"))]
fn main() {
    use gesticam_firmware_sim::{ClockUnit, EXIT_BAD_FILE, run};
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/vectors/core.gcv").to_string()
    });
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("cannot read {path}: {e}");
            std::process::exit(EXIT_BAD_FILE as i32);
        }
    };
    let mut scratch = vec![0u8; 1 << 20];
    let mut a = vec![0u8; gesticam_core::vectors::WORK_U8];
    let mut b = vec![0u16; gesticam_core::vectors::WORK_U16];
    let mut c = vec![0u32; gesticam_core::vectors::WORK_U32];
    let mut nets = vec![
        gesticam_core::vectors::recog::BoardNet::ZERO;
        gesticam_core::vectors::recog::MAX_NETWORKS
    ];
    let mut nets_q = vec![
        gesticam_core::vectors::recog::BoardNetQ::ZERO;
        gesticam_core::vectors::recog::MAX_NETWORKS
    ];
    let mut camera_nets = vec![
        gesticam_core::vectors::recog::CameraNet::ZERO;
        gesticam_core::vectors::recog::MAX_NETS
    ];
    let mut work = gesticam_core::vectors::Work {
        u8s: &mut a,
        u16s: &mut b,
        u32s: &mut c,
        nets: &mut nets,
        nets_q: &mut nets_q,
        camera_nets: &mut camera_nets,
    };
    let t0 = std::time::Instant::now();
    let code = run(
        &bytes,
        &mut scratch,
        &mut work,
        || t0.elapsed().as_nanos() as u64,
        ClockUnit::Nanos,
        |a| println!("{a}"),
    );
    std::process::exit(code as i32);
}
