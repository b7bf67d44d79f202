//! The board side: reset entry, SysTick instruction clock, semihosting output and exit.
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::{SCB, SYST, syst::SystClkSource};
use cortex_m_rt::{ExceptionFrame, entry, exception};
use cortex_m_semihosting::hprintln;
use gesticam_core::vectors::recog::{BoardNet, BoardNetQ, CameraNet, MAX_NETS, MAX_NETWORKS};
use gesticam_core::vectors::{WORK_U8, WORK_U16, WORK_U32, Work};
use gesticam_firmware_sim::{ClockUnit, EXIT_FAULT, EXIT_PANIC, run};

/// Where the runner writes the vector file's length in bytes, a little-endian `u32`
/// (`-device loader,addr=0x21000000,data=LEN,data-len=4`): the start of the MPS2 board's 16 MB
/// PSRAM, so the vectors never compete with the program for SRAM.
pub const VECTORS_LEN_ADDR: usize = 0x2100_0000;
/// Where the runner places the vector file (`-device loader,file=…,addr=0x21000010`).
pub const VECTORS_ADDR: usize = 0x2100_0010;
/// The most bytes the window after [`VECTORS_ADDR`] holds (the lower half of the PSRAM; the
/// upper half is memory.x's `PSRAM` region, the network weights).
pub const VECTORS_MAX: usize = 0x0080_0000 - 0x10;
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
const CAMERA_NETS_BYTES: usize = align8(MAX_NETS * core::mem::size_of::<CameraNet>());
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

    // SAFETY: the runner writes the file's length and loads the file into this RAM window,
    // which memory.x keeps out of the program's RAM; nothing writes it. A length beyond the
    // window is cut to it (the file is then refused as truncated).
    let len = unsafe { core::ptr::read_volatile(VECTORS_LEN_ADDR as *const u32) } as usize;
    let bytes =
        unsafe { core::slice::from_raw_parts(VECTORS_ADDR as *const u8, len.min(VECTORS_MAX)) };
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
        MAX_NETS
    );
    let mut work = Work {
        u8s: w8,
        u16s: w16,
        u32s: w32,
        nets,
        nets_q,
        camera_nets,
    };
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
