//! Every image reader takes PNG, JPEG, BMP, PNM and TIFF, grey or colour, 8- or 16-bit; broken
//! images are an error naming the file; and `background eval` on a BMP copy of CDnet frames
//! scores exactly what it scores on the originals.

use gesticam_core::background::BackgroundParams;
use gesticam_host::data;
use gesticam_host::frontend::background::{ModelKind, eval};
use gesticam_host::frontend::frames::{load_image, load_image_rgb};
use std::path::Path;

use gesticam_tests::Tmp;

fn colour() -> image::RgbImage {
    image::RgbImage::from_fn(16, 8, |x, y| {
        image::Rgb([(x * 15) as u8, (y * 30) as u8, (200 - x * 5 - y * 7) as u8])
    })
}

#[test]
fn every_format_decodes_to_the_same_pixels() {
    let t = Tmp::new("fmt-same");
    let rgb = colour();
    let grey = image::DynamicImage::ImageRgb8(rgb.clone()).to_luma8();
    let grey_rgb = image::DynamicImage::ImageLuma8(grey.clone()).to_rgb8();
    for ext in ["png", "bmp", "tif", "ppm"] {
        let p = t.0.join(format!("c.{ext}"));
        rgb.save(&p).unwrap();
        assert_eq!(load_image_rgb(&p).unwrap(), rgb, "colour {ext}");
    }
    for ext in ["png", "bmp", "tif", "pgm"] {
        let p = t.0.join(format!("g.{ext}"));
        grey.save(&p).unwrap();
        assert_eq!(load_image_rgb(&p).unwrap(), grey_rgb, "grey {ext}");
    }
    // JPEG is lossy: close, not equal.
    let p = t.0.join("c.jpg");
    rgb.save(&p).unwrap();
    let j = load_image_rgb(&p).unwrap();
    let mad: f64 = j
        .as_raw()
        .iter()
        .zip(rgb.as_raw())
        .map(|(&a, &b)| (a as f64 - b as f64).abs())
        .sum::<f64>()
        / rgb.as_raw().len() as f64;
    assert!(mad < 8.0, "JPEG mean absolute difference {mad}");
    // 16-bit channels keep their top 8 bits.
    let wide = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_fn(16, 8, |x, y| {
        let p = rgb.get_pixel(x, y).0;
        image::Rgb(p.map(|c| c as u16 * 257))
    });
    let p = t.0.join("w.png");
    wide.save(&p).unwrap();
    assert_eq!(load_image_rgb(&p).unwrap(), rgb, "16-bit PNG");
    // The YUYV path agrees across lossless formats too.
    let a = load_image(&t.0.join("c.png")).unwrap();
    let b = load_image(&t.0.join("c.bmp")).unwrap();
    assert_eq!((a.width, a.height, &a.data), (b.width, b.height, &b.data));
}

fn err_of(p: &Path) -> String {
    let e = format!("{:#}", load_image_rgb(p).unwrap_err());
    println!("{e}");
    assert!(e.contains(&p.display().to_string()), "{e}");
    e
}

#[test]
fn broken_images_name_the_file() {
    let t = Tmp::new("fmt-broken");
    let rgb = colour();
    for ext in ["bmp", "tif", "png", "jpg"] {
        let whole = t.0.join(format!("whole.{ext}"));
        rgb.save(&whole).unwrap();
        let bytes = std::fs::read(&whole).unwrap();
        let cut = t.0.join(format!("cut.{ext}"));
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let e = err_of(&cut);
        if ext == "jpg" {
            // the decoder itself reads it without an error
            assert!(e.contains("no end-of-image marker"), "{e}");
            load_image_rgb(&whole).unwrap();
        }
    }
    // A BMP whose header says 0 x 0 pixels.
    let mut bmp = Vec::new();
    bmp.extend_from_slice(b"BM");
    bmp.extend_from_slice(&54u32.to_le_bytes()); // file size
    bmp.extend_from_slice(&0u32.to_le_bytes()); // reserved
    bmp.extend_from_slice(&54u32.to_le_bytes()); // pixel data offset
    bmp.extend_from_slice(&40u32.to_le_bytes()); // BITMAPINFOHEADER
    bmp.extend_from_slice(&0i32.to_le_bytes()); // width
    bmp.extend_from_slice(&0i32.to_le_bytes()); // height
    bmp.extend_from_slice(&1u16.to_le_bytes()); // planes
    bmp.extend_from_slice(&24u16.to_le_bytes()); // bits per pixel
    bmp.extend_from_slice(&[0u8; 24]); // compression .. important colours
    let empty = t.0.join("empty.bmp");
    std::fs::write(&empty, &bmp).unwrap();
    err_of(&empty);
    let not_image = t.0.join("text.png");
    std::fs::write(&not_image, b"not an image").unwrap();
    err_of(&not_image);
}

/// The first 520 CDnet highway frames and masks, converted to BMP, scored on 470..520.
#[test]
fn background_eval_on_bmp_equals_the_originals() {
    let Some(dir) = data::find("background/cdnet-highway", "bmp_background_eval").unwrap() else {
        return;
    };
    let t = Tmp::new("fmt-cdnet-bmp");
    let (inp, gt) = (t.0.join("input"), t.0.join("groundtruth"));
    std::fs::create_dir_all(&inp).unwrap();
    std::fs::create_dir_all(&gt).unwrap();
    for n in 1..=520 {
        let f = image::open(dir.join(format!("input/in{n:06}.jpg"))).unwrap();
        f.to_rgb8().save(inp.join(format!("in{n:06}.bmp"))).unwrap();
        let g = image::open(dir.join(format!("groundtruth/gt{n:06}.png"))).unwrap();
        g.to_luma8().save(gt.join(format!("gt{n:06}.bmp"))).unwrap();
    }
    // The originals, cut to the same 520 frames.
    let orig = t.0.join("orig");
    std::fs::create_dir_all(orig.join("input")).unwrap();
    for n in 1..=520 {
        let name = format!("in{n:06}.jpg");
        std::fs::copy(
            dir.join("input").join(&name),
            orig.join("input").join(&name),
        )
        .unwrap();
    }
    let run = |input: &Path, groundtruth: &Path| {
        eval(
            input,
            groundtruth,
            (470, 520),
            ModelKind::Host,
            BackgroundParams::default(),
            true,
        )
        .unwrap()
    };
    let a = run(&orig.join("input"), &dir.join("groundtruth"));
    let b = run(&inp, &gt);
    println!(
        "JPEG + PNG: F {:.4}; BMP: F {:.4}",
        a.f_measure, b.f_measure
    );
    assert_eq!(a.frames_scored, 51);
    assert_eq!(a.f_measure, b.f_measure);
    assert_eq!((a.precision, a.recall), (b.precision, b.recall));
}

/// `background run` reads frames one at a time: one mask per frame, and a frame of another size
/// is an error naming it.
#[test]
fn background_run_streams_frames_and_names_a_misfit() {
    let t = Tmp::new("fmt-bgrun");
    let (inp, out) = (t.0.join("in"), t.0.join("out"));
    std::fs::create_dir_all(&inp).unwrap();
    for k in 0..5u32 {
        image::RgbImage::from_fn(16, 8, |x, y| {
            image::Rgb([(x * 9 + k) as u8, (y * 20) as u8, 90])
        })
        .save(inp.join(format!("f{k}.bmp")))
        .unwrap();
    }
    let run = || {
        gesticam_host::frontend::background::run(
            &inp,
            &out,
            ModelKind::Host,
            BackgroundParams::default(),
            None,
        )
    };
    run().unwrap();
    let masks = std::fs::read_dir(&out).unwrap().count();
    assert_eq!(masks, 5);
    image::RgbImage::new(18, 8)
        .save(inp.join("f9.png"))
        .unwrap();
    let e = format!("{:#}", run().unwrap_err());
    assert!(e.contains("f9.png") && e.contains("18x8"), "{e}");
}
