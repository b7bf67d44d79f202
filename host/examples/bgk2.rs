use gesticam_core::background::{BackgroundModel, BackgroundParams};
use gesticam_core::image::{MaskMut, YuyvFrame};

#[inline(never)]
fn steady_updates<const K: usize, const C: usize>(
    frames: &[gesticam_host::frames::YuyvImage],
    store: &mut [u16],
    mask: &mut [u8],
) -> u32 {
    let (w, h) = (frames[0].width, frames[0].height);
    let p = BackgroundParams::default();
    let mut fg = 0;
    let mut m = BackgroundModel::<K, C>::resume(store, w, h, &p, 100).unwrap();
    for f in frames {
        let yf = YuyvFrame::packed(&f.data, w, h).unwrap();
        let mut mm = MaskMut::new(mask, w, h, w as usize).unwrap();
        fg += m.update(&yf, &mut mm, None).unwrap().foreground;
    }
    fg
}

fn run<const K: usize, const C: usize>(frames: &[gesticam_host::frames::YuyvImage]) {
    let (w, h) = (frames[0].width, frames[0].height);
    let mut store = vec![0u16; BackgroundModel::<K, C>::storage_len(w, h)];
    let mut mask = vec![0u8; w as usize * h as usize];
    let p = BackgroundParams::default();
    {
        let mut m = BackgroundModel::<K, C>::new(&mut store, w, h, &p).unwrap();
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
    let fg = steady_updates::<K, C>(&frames[100..120], &mut store, &mut mask);
    println!("K{K} C{C} fg {fg}");
}

fn main() {
    let dir = std::env::args().nth(1).expect("input folder");
    let which: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let files = gesticam_host::frames::image_files(std::path::Path::new(&dir)).unwrap();
    let frames: Vec<_> = files[..120]
        .iter()
        .map(|p| gesticam_host::frames::load_image(p).unwrap())
        .collect();
    match which {
        1 => run::<1, 3>(&frames),
        2 => run::<2, 3>(&frames),
        3 => run::<3, 3>(&frames),
        5 => run::<5, 3>(&frames),
        _ => run::<2, 1>(&frames),
    }
}
