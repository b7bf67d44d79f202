//! gesticam-core on an emulated Cortex-M4F board (QEMU `mps2-an386`), checking the shared test
//! vectors bit for bit against the host build.
//!
//! On the board the runner (`qemu-run.sh`, wired as the cargo runner of the thumb target) writes
//! the vector file's length to [`board::VECTORS_LEN_ADDR`], loads the file into RAM at
//! [`board::VECTORS_ADDR`] and boots this firmware; it exits through
//! semihosting with the status of [`gesticam_firmware_sim::run`]. With a semihosting command
//! line `sequence PATH` (the runner passes it when `GESTICAM_SEQUENCE` is set) it streams the
//! `.gcs` sequence at PATH through semihosting file reads instead
//! ([`gesticam_firmware_sim::run_sequence`]). Built for the host, the same program reads the
//! file from disk (first argument, default `tests/vectors/core.gcv`; `--sequence PATH` for a
//! sequence).
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(target_os = "none")]
mod board;

#[cfg(not(target_os = "none"))]
fn main() {
    use gesticam_firmware_sim::{ClockUnit, EXIT_BAD_FILE, run, run_sequence};
    let args: Vec<String> = std::env::args().skip(1).collect();
    let sequence = match args.as_slice() {
        [flag, path] if flag == "--sequence" => Some(path.clone()),
        _ => None,
    };
    let path = args.first().cloned().unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/vectors/core.gcv").to_string()
    });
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
        gesticam_core::vectors::recog::MAX_NETWORKS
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
    if let Some(path) = sequence {
        let file = match std::fs::File::open(&path) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("cannot read {path}: {e}");
                std::process::exit(EXIT_BAD_FILE as i32);
            }
        };
        let mut src = FileSource(std::io::BufReader::new(file));
        let mut header = vec![0u8; SEQUENCE_HEADER_MAX];
        let mut frame = vec![0u8; 4 * gesticam_core::vectors::tracker::MAX_TRACKER_PIXELS];
        let (out, expected) = scratch.split_at_mut(gesticam_core::vectors::sequence::MAX_RECORD);
        let bufs = gesticam_core::vectors::sequence::CheckBuffers {
            header: &mut header,
            frame: &mut frame,
            out,
            expected,
        };
        let code = run_sequence(
            &mut src,
            bufs,
            &mut work,
            || t0.elapsed().as_nanos() as u64,
            ClockUnit::Nanos,
            |a| println!("{a}"),
        );
        std::process::exit(code as i32);
    }
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("cannot read {path}: {e}");
            std::process::exit(EXIT_BAD_FILE as i32);
        }
    };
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

/// Most bytes of a sequence's header the host build reads (the board's window is the same).
#[cfg(not(target_os = "none"))]
const SEQUENCE_HEADER_MAX: usize = 4 << 20;

/// A `.gcs` file read from disk.
#[cfg(not(target_os = "none"))]
struct FileSource<R>(R);

#[cfg(not(target_os = "none"))]
impl<R: std::io::Read> gesticam_core::vectors::sequence::Source for FileSource<R> {
    fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), gesticam_core::vectors::VectorError> {
        self.0
            .read_exact(buf)
            .map_err(|_| gesticam_core::vectors::VectorError::Truncated)
    }
}
