//! Instruction-count probe of the background update on real frames: run under
//! `valgrind --tool=callgrind --toggle-collect=*steady_updates*` to count instructions per pixel
//! of the steady state (20 frames after 100 frames of learning).
//! Arguments: a CDnet `input` folder, `host` or `board`, and optionally `static` (the first frame
//! again and again: every pixel settles to one mode, the fast path).
use gesticam_core::background::{BackgroundModel, BackgroundParams};
use gesticam_core::image::{MaskMut, YuyvFrame};
use gesticam_host::frames::YuyvImage;

fn update_all<const K: usize, const C: usize>(
    frames: &[YuyvImage],
    store: &mut [u16],
    mask: &mut [u8],
    seen: u32,
) -> u32 {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut m =
        BackgroundModel::<K, C>::resume(store, w, h, &BackgroundParams::default(), seen).unwrap();
    let mut fg = 0;
    for f in frames {
        let yf = YuyvFrame::packed(&f.data, w, h).unwrap();
        let mut mm = MaskMut::new(mask, w, h, w as usize).unwrap();
        fg += m.update(&yf, &mut mm, None).unwrap().foreground;
    }
    fg
}

#[inline(never)]
fn steady_updates<const K: usize, const C: usize>(
    frames: &[YuyvImage],
    store: &mut [u16],
    mask: &mut [u8],
) -> u32 {
    update_all::<K, C>(frames, store, mask, 100)
}

fn run<const K: usize, const C: usize>(frames: &[YuyvImage]) {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut store = vec![0u16; BackgroundModel::<K, C>::storage_len(w, h)];
    let mut mask = vec![0u8; w as usize * h as usize];
    update_all::<K, C>(&frames[..100], &mut store, &mut mask, 0);
    let fg = steady_updates::<K, C>(&frames[100..120], &mut store, &mut mask);
    let m = BackgroundModel::<K, C>::resume(&mut store, w, h, &BackgroundParams::default(), 120)
        .unwrap();
    let mut hist = vec![0usize; K + 1];
    for y in 0..h {
        for x in 0..w {
            hist[m.modes_at(x, y).count()] += 1;
        }
    }
    println!("modes in use: {hist:?}");
    println!(
        "{} pixels x 20 frames, foreground {fg}",
        w as usize * h as usize
    );
}

fn main() {
    let dir = std::env::args().nth(1).expect("input folder");
    let host = std::env::args().nth(2).as_deref() != Some("board");
    let files = gesticam_host::frames::image_files(std::path::Path::new(&dir)).unwrap();
    let mut frames: Vec<_> = files[..120]
        .iter()
        .map(|p| gesticam_host::frames::load_image(p).unwrap())
        .collect();
    if std::env::args().nth(3).as_deref() == Some("static") {
        let first = frames[0].clone();
        frames.iter_mut().for_each(|f| *f = first.clone());
    }
    if host {
        run::<5, 3>(&frames)
    } else {
        run::<2, 1>(&frames)
    }
}
