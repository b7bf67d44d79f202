//! Instruction-count probe of the background update on real frames: run under
//! `valgrind --tool=callgrind --toggle-collect=*steady_updates*` to count instructions per pixel
//! of the steady state (after 100 frames of learning). Argument: a CDnet `input` folder.
use gesticam_core::background::{BackgroundParams, BoardBackground, HostBackground};
use gesticam_core::image::{MaskMut, YuyvFrame};

#[inline(never)]
fn steady_updates(
    frames: &[gesticam_host::frames::YuyvImage],
    host: bool,
    store: &mut [u16],
    mask: &mut [u8],
) -> u32 {
    let (w, h) = (frames[0].width, frames[0].height);
    let p = BackgroundParams::default();
    let mut fg = 0;
    macro_rules! go {
        ($t:ty) => {{
            let mut m = <$t>::resume(store, w, h, &p, 100).unwrap();
            for f in frames {
                let yf = YuyvFrame::packed(&f.data, w, h).unwrap();
                let mut mm = MaskMut::new(mask, w, h, w as usize).unwrap();
                fg += m.update(&yf, &mut mm, None).unwrap().foreground;
            }
        }};
    }
    if host {
        go!(HostBackground)
    } else {
        go!(BoardBackground)
    }
    fg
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
        // the first frame again and again: every pixel settles to one mode (the fast path)
        let first = frames[0].clone();
        frames.iter_mut().for_each(|f| *f = first.clone());
    }
    let (w, h) = (frames[0].width, frames[0].height);
    let len = if host {
        HostBackground::storage_len(w, h)
    } else {
        BoardBackground::storage_len(w, h)
    };
    let mut store = vec![0u16; len];
    let mut mask = vec![0u8; w as usize * h as usize];
    // learn on the first 100 frames (not counted), then 20 counted frames
    let p = BackgroundParams::default();
    if host {
        let mut m = HostBackground::new(&mut store, w, h, &p).unwrap();
        for f in &frames[..100] {
            let yf = YuyvFrame::packed(&f.data, w, h).unwrap();
            m.update(
                &yf,
                &mut MaskMut::new(&mut mask, w, h, w as usize).unwrap(),
                None,
            )
            .unwrap();
        }
    } else {
        let mut m = BoardBackground::new(&mut store, w, h, &p).unwrap();
        for f in &frames[..100] {
            let yf = YuyvFrame::packed(&f.data, w, h).unwrap();
            m.update(
                &yf,
                &mut MaskMut::new(&mut mask, w, h, w as usize).unwrap(),
                None,
            )
            .unwrap();
        }
    }
    let fg = steady_updates(&frames[100..120], host, &mut store, &mut mask);
    if host {
        let m = HostBackground::resume(&mut store, w, h, &p, 120).unwrap();
        let mut hist = [0usize; 6];
        for y in 0..h {
            for x in 0..w {
                hist[m.modes_at(x, y).count()] += 1;
            }
        }
        println!("modes in use: {hist:?}");
    }
    println!(
        "{} pixels x 20 frames, foreground {fg}",
        w as usize * h as usize
    );
}
