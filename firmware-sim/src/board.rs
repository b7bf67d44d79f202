//! The board side: reset entry, SysTick instruction clock, semihosting output, file reads
//! and exit.
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::{SCB, SYST, syst::SystClkSource};
use cortex_m_rt::{ExceptionFrame, entry, exception};
use cortex_m_semihosting::hprintln;
use gesticam_core::vectors::VectorError;
use gesticam_core::vectors::recog::{BoardNet, BoardNetQ, CameraNet, MAX_NETWORKS};
use gesticam_core::vectors::sequence::{CheckBuffers, MAX_RECORD, Source};
use gesticam_core::vectors::tracker::MAX_TRACKER_PIXELS;
use gesticam_core::vectors::{WORK_U8, WORK_U16, WORK_U32, Work};
use gesticam_firmware_sim::{ClockUnit, EXIT_BAD_FILE, EXIT_FAULT, EXIT_PANIC, run, run_sequence};

/// Where the runner writes the vector file's length in bytes, a little-endian `u32`
/// (`-device loader,addr=0x21000000,data=LEN,data-len=4`): the start of the MPS2 board's 16 MB
/// PSRAM, so the vectors never compete with the program for SRAM.
pub const VECTORS_LEN_ADDR: usize = 0x2100_0000;
/// Where the runner places the vector file (`-device loader,file=…,addr=0x21000010`).
pub const VECTORS_ADDR: usize = 0x2100_0010;
/// The most bytes the window after [`VECTORS_ADDR`] holds (the lower half of the PSRAM; the
/// upper half is memory.x's `PSRAM` region, the network weights).
pub const VECTORS_MAX: usize = 0x0080_0000 - 0x10;
/// In sequence mode the vector window holds the sequence's header (the model's networks) in
/// its first [`SEQUENCE_HEADER_MAX`] bytes and one stereo frame after it.
pub const SEQUENCE_HEADER_MAX: usize = 4 << 20;
/// Where a sequence's stereo frame is read to.
pub const SEQUENCE_FRAME_ADDR: usize = VECTORS_ADDR + SEQUENCE_HEADER_MAX;
const _: () = assert!(
    SEQUENCE_HEADER_MAX + 4 * MAX_TRACKER_PIXELS <= VECTORS_MAX,
    "a sequence's header and frame outgrow the vector window"
);
/// Output scratch for one vector.
const SCRATCH: usize = 64 * 1024;

static WRAPS: AtomicU32 = AtomicU32::new(0);

/// The upper half of the PSRAM (outside memory.x's RAM, beyond the vector file's window): the
/// networks a vector lends the recogniser. Weights are the bulk of the board's data and would
/// otherwise leave too little SRAM for the stack.
pub const WEIGHTS_ADDR: usize = 0x2180_0000;
/// Bytes of the weights window.
pub const WEIGHTS_MAX: usize = 0x0080_0000;

const fn align8(n: usize) -> usize {
    (n + 7) & !7
}
const NETS_BYTES: usize = align8(MAX_NETWORKS * core::mem::size_of::<BoardNet>());
const NETS_Q_BYTES: usize = align8(MAX_NETWORKS * core::mem::size_of::<BoardNetQ>());
const CAMERA_NETS_BYTES: usize = align8(MAX_NETWORKS * core::mem::size_of::<CameraNet>());
/// Bytes of network weights in the PSRAM.
pub const WEIGHTS_BYTES: usize = NETS_BYTES + NETS_Q_BYTES + CAMERA_NETS_BYTES;
const _: () = assert!(
    WEIGHTS_BYTES <= WEIGHTS_MAX,
    "the networks outgrow the PSRAM window"
);

/// Zeroes `n` networks at `addr` in the weights window, element by element, and lends them for
/// the rest of the program.
macro_rules! weights {
    ($addr:expr, $t:ty, $n:expr) => {{
        // SAFETY: the three arrays are disjoint, inside the PSRAM window that nothing else
        // uses, 8-byte aligned, and made once, in `main`; every element is written before the
        // reference is made.
        unsafe {
            let p = ($addr) as *mut $t;
            for i in 0..$n {
                p.add(i).write(<$t>::ZERO);
            }
            core::slice::from_raw_parts_mut(p, $n)
        }
    }};
}

/// Semihosting `SYS_EXIT_EXTENDED`: QEMU exits with `code`.
fn exit(code: u32) -> ! {
    let block: [usize; 2] = [0x20026, code as usize]; // ADP_Stopped_ApplicationExit
    loop {
        // SAFETY: a semihosting call with a valid parameter block.
        unsafe {
            cortex_m_semihosting::syscall(0x20, &block);
        }
    }
}

/// Semihosting `SYS_GET_CMDLINE` into `buf`: the command line QEMU passes
/// (`-semihosting-config arg=…`, the arguments joined by spaces), or `None`.
fn cmdline(buf: &mut [u8]) -> Option<&[u8]> {
    let mut block: [usize; 2] = [buf.as_mut_ptr() as usize, buf.len()];
    // SAFETY: a semihosting call whose block names a writable buffer of its length; the host
    // writes the line into it and its length into the block.
    let r = unsafe { cortex_m_semihosting::syscall1(0x15, block.as_mut_ptr() as usize) };
    // SAFETY: the block is a live local the host may have written.
    let n = unsafe { core::ptr::read_volatile(&block[1]) };
    if r != 0 {
        return None;
    }
    buf.get(..n)
}

/// The path after the word `sequence` on the command line, if any.
fn sequence_path(line: &[u8]) -> Option<&[u8]> {
    let mut words = line
        .split(|&b| b == b' ' || b == 0)
        .filter(|w| !w.is_empty());
    words.find(|w| *w == b"sequence")?;
    words.next()
}

/// A host file read through semihosting (`SYS_OPEN` "rb", `SYS_READ`).
struct HostFile(usize);

impl HostFile {
    fn open(path: &[u8], name: &mut [u8]) -> Option<HostFile> {
        // the name must end in a NUL byte
        let z = name.get_mut(..path.len() + 1)?;
        z[..path.len()].copy_from_slice(path);
        z[path.len()] = 0;
        let block: [usize; 3] = [z.as_ptr() as usize, 1, path.len()];
        // SAFETY: a semihosting call with a NUL-terminated name of the stated length.
        let h = unsafe { cortex_m_semihosting::syscall(0x01, &block) };
        (h != usize::MAX).then_some(HostFile(h))
    }
}

impl Source for HostFile {
    fn read_exact(&mut self, buf: &mut [u8]) -> Result<(), VectorError> {
        let block: [usize; 3] = [self.0, buf.as_mut_ptr() as usize, buf.len()];
        // SAFETY: a semihosting read into a writable buffer of the stated length; it returns
        // the bytes not read.
        let left = unsafe { cortex_m_semihosting::syscall(0x06, &block) };
        if left == 0 {
            Ok(())
        } else {
            Err(VectorError::Truncated)
        }
    }
}

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    hprintln!("hard fault at pc {:#010x}", ef.pc());
    exit(EXIT_FAULT)
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    hprintln!("panic: {}", info);
    exit(EXIT_PANIC)
}

/// SysTick ticks since start, 24-bit counter extended by the wrap count.
fn ticks() -> u64 {
    cortex_m::interrupt::free(|_| {
        let mut wraps = WRAPS.load(Ordering::Relaxed) as u64;
        let cvr = SYST::get_current();
        // A wrap whose interrupt is still pending (we are in a critical section): the counter
        // has just reloaded, so count it.
        if SCB::is_pendst_pending() && cvr > 0x80_0000 {
            wraps += 1;
        }
        (wraps << 24) | u64::from(0xFF_FFFF - cvr)
    })
}

#[entry]
fn main() -> ! {
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        exit(EXIT_PANIC)
    };
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0xFF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();

    let (Some(scratch), Some(w8), Some(w16), Some(w32)) = (
        cortex_m::singleton!(: [u8; SCRATCH] = [0; SCRATCH]),
        cortex_m::singleton!(: [u8; WORK_U8] = [0; WORK_U8]),
        cortex_m::singleton!(: [u16; WORK_U16] = [0; WORK_U16]),
        cortex_m::singleton!(: [u32; WORK_U32] = [0; WORK_U32]),
    ) else {
        exit(EXIT_PANIC)
    };
    hprintln!(
        "network weights: {} bytes in PSRAM at {:#010x}",
        WEIGHTS_BYTES,
        WEIGHTS_ADDR
    );
    let nets = weights!(WEIGHTS_ADDR, BoardNet, MAX_NETWORKS);
    let nets_q = weights!(WEIGHTS_ADDR + NETS_BYTES, BoardNetQ, MAX_NETWORKS);
    let camera_nets = weights!(
        WEIGHTS_ADDR + NETS_BYTES + NETS_Q_BYTES,
        CameraNet,
        MAX_NETWORKS
    );
    let mut work = Work {
        u8s: w8,
        u16s: w16,
        u32s: w32,
        nets,
        nets_q,
        camera_nets,
    };
    let mut line = [0u8; 512];
    if let Some(path) = cmdline(&mut line).and_then(sequence_path) {
        let mut name = [0u8; 512];
        let Some(mut file) = HostFile::open(path, &mut name) else {
            hprintln!("cannot open the sequence file");
            exit(EXIT_BAD_FILE)
        };
        // SAFETY: in sequence mode nothing is loaded into the vector window; these two
        // disjoint slices of it are made once and are the only references to it.
        let (header, frame) = unsafe {
            (
                core::slice::from_raw_parts_mut(VECTORS_ADDR as *mut u8, SEQUENCE_HEADER_MAX),
                core::slice::from_raw_parts_mut(
                    SEQUENCE_FRAME_ADDR as *mut u8,
                    4 * MAX_TRACKER_PIXELS,
                ),
            )
        };
        let (out, rest) = scratch.split_at_mut(MAX_RECORD);
        let bufs = CheckBuffers {
            header,
            frame,
            out,
            expected: &mut rest[..MAX_RECORD],
        };
        let code = run_sequence(
            &mut file,
            bufs,
            &mut work,
            ticks,
            ClockUnit::QemuTicks,
            |a| hprintln!("{}", a),
        );
        exit(code)
    }
    // SAFETY: the runner writes the file's length and loads the file into this RAM window,
    // which memory.x keeps out of the program's RAM; nothing writes it. A length beyond the
    // window is cut to it (the file is then refused as truncated).
    let len = unsafe { core::ptr::read_volatile(VECTORS_LEN_ADDR as *const u32) } as usize;
    let bytes =
        unsafe { core::slice::from_raw_parts(VECTORS_ADDR as *const u8, len.min(VECTORS_MAX)) };
    let code = run(
        bytes,
        scratch,
        &mut work,
        ticks,
        ClockUnit::QemuTicks,
        |a| hprintln!("{}", a),
    );
    exit(code)
}
