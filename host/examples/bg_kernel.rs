//! Probe of the background update on real frames: 120 frames from `BG_FIRST` (default 0), the
//! wall time per pixel of all 120 updates, and the modes in use afterwards (per pixel, and per
//! 8-pixel tile by its busiest pixel). Under
//! `valgrind --tool=callgrind --toggle-collect=*steady_updates*` (a build without AVX-512, which
//! valgrind cannot decode) it counts instructions per pixel of the steady state (20 frames after
//! 100 frames of learning).
//! Arguments: a CDnet `input` folder, `host`, `host5` or `board`, optionally `static` (the first frame
//! again and again: every pixel settles to one mode, the fast path) or any other word, and
//! optionally `pixel` (the host configuration pixel by pixel, `L = 1`, instead of its tiles).
use gesticam_core::background::{BackgroundModel, BackgroundParams};
use gesticam_core::image::{MaskMut, YuyvFrame};
use gesticam_host::frontend::frames::YuyvImage;

fn update_all<const K: usize, const C: usize, const L: usize>(
    frames: &[YuyvImage],
    store: &mut [u16],
    mask: &mut [u8],
    seen: u32,
) -> u32 {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut m = BackgroundModel::<K, C, L>::resume(store, w, h, &BackgroundParams::default(), seen)
        .unwrap();
    let mut fg = 0;
    for f in frames {
        let yf = YuyvFrame::packed(&f.data, w, h).unwrap();
        let mut mm = MaskMut::new(mask, w, h, w as usize).unwrap();
        fg += m.update(&yf, &mut mm, None).unwrap().foreground;
    }
    fg
}

#[inline(never)]
fn steady_updates<const K: usize, const C: usize, const L: usize>(
    frames: &[YuyvImage],
    store: &mut [u16],
    mask: &mut [u8],
) -> u32 {
    update_all::<K, C, L>(frames, store, mask, 100)
}

fn run<const K: usize, const C: usize, const L: usize>(frames: &[YuyvImage]) {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut store = vec![0u16; BackgroundModel::<K, C, L>::storage_len(w, h)];
    let mut mask = vec![0u8; w as usize * h as usize];
    let t0 = std::time::Instant::now();
    update_all::<K, C, L>(&frames[..100], &mut store, &mut mask, 0);
    let fg = steady_updates::<K, C, L>(&frames[100..120], &mut store, &mut mask);
    let ns = t0.elapsed().as_nanos() as f64 / (120.0 * w as f64 * h as f64);
    println!("{ns:.2} ns per pixel and frame over the 120 updates (K {K}, C {C}, L {L})");
    let m = BackgroundModel::<K, C, L>::resume(&mut store, w, h, &BackgroundParams::default(), 120)
        .unwrap();
    let mut hist = vec![0usize; K + 1];
    for y in 0..h {
        for x in 0..w {
            hist[m.modes_at(x, y).count()] += 1;
        }
    }
    println!("modes in use: {hist:?}");
    // tiles of 8 pixels by the most modes any of their pixels uses
    let mut tiles = vec![0usize; K + 1];
    for y in 0..h {
        for x0 in (0..w).step_by(8) {
            let most = (x0..(x0 + 8).min(w))
                .map(|x| m.modes_at(x, y).count())
                .max()
                .unwrap_or(0);
            tiles[most] += 1;
        }
    }
    println!("tiles of 8 by their most modes: {tiles:?}");
    println!(
        "{} pixels x 20 frames, foreground {fg}",
        w as usize * h as usize
    );
}

fn main() {
    let dir = std::env::args().nth(1).expect("input folder");
    let kind = std::env::args().nth(2).unwrap_or_default();
    let files = gesticam_host::frontend::frames::image_files(std::path::Path::new(&dir)).unwrap();
    // BG_FIRST: the first frame to load (default 0); 120 frames from there
    let first: usize = std::env::var("BG_FIRST")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut frames: Vec<_> = files[first..first + 120]
        .iter()
        .map(|p| gesticam_host::frontend::frames::load_image(p).unwrap())
        .collect();
    if std::env::args().nth(3).as_deref() == Some("static") {
        let first = frames[0].clone();
        frames.iter_mut().for_each(|f| *f = first.clone());
    }
    // the configurations' layouts (HostBackground, HostBackground5, BoardBackground); `pixel`
    // as a fourth argument runs a host configuration pixel by pixel (L = 1)
    let pixel = std::env::args().nth(4).as_deref() == Some("pixel");
    match (kind.as_str(), pixel) {
        ("host", false) => run::<3, 3, 8>(&frames),
        ("host", true) => run::<3, 3, 1>(&frames),
        ("host5", false) => run::<5, 3, 8>(&frames),
        ("host5", true) => run::<5, 3, 1>(&frames),
        ("board", _) => run::<2, 1, 1>(&frames),
        _ => panic!("the second argument is host, host5 or board"),
    }
}
