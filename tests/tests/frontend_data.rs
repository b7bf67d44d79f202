//! The image front end on real data: CDnet highway (background), the UCI skin table (skin), and
//! CDnet ground-truth masks (blobs, against an independent flood fill).

use gesticam_core::background::BackgroundParams;
use gesticam_core::blobs::{self, BlobParams, Blobs};
use gesticam_core::image::{LabelMapMut, Mask};
use gesticam_host::data;
use gesticam_host::frontend::background::{ModelKind, eval};
use gesticam_host::frontend::skin;

/// OpenCV MOG2's F-measure with its defaults on frames 470–1000 (shared/README.md).
const MOG2_F: f64 = 0.670;

#[test]
fn background_beats_mog2_on_cdnet_highway() {
    let Some(dir) = data::find("background/cdnet-highway", "background_beats_mog2").unwrap() else {
        return;
    };
    for kind in [ModelKind::Host, ModelKind::Host5, ModelKind::Board] {
        let r = eval(
            &dir.join("input"),
            &dir.join("groundtruth"),
            (470, 1000),
            kind,
            BackgroundParams::default(),
            true,
        )
        .unwrap();
        println!(
            "{kind:?}: precision {:.3} recall {:.3} F {:.3}",
            r.precision, r.recall, r.f_measure
        );
        assert!(
            r.f_measure >= MOG2_F,
            "{kind:?}: F {} below MOG2's {MOG2_F}",
            r.f_measure
        );
    }
}

/// The default model (4 luminance bands, smoothing 1) beats the plain 32x32 P(skin | U, V)
/// histogram (the reference of ../shared/README.md) under the same block folds, and nested
/// selection picks it on the outer training rows alone.
#[test]
fn skin_block_cross_validation_beats_the_uv_histogram() {
    let Some(table) = data::find("skin/uci-skin-nonskin-dev.txt", "skin_block_cv").unwrap() else {
        return;
    };
    let samples = skin::load_table(&table).unwrap();
    assert_eq!(samples.len(), 122_529);
    let (_, reference) = skin::cross_validate(&samples, 5, 0.5, &skin::SkinTrain::THESIS).unwrap();
    let (folds, pooled) =
        skin::cross_validate(&samples, 5, 0.5, &skin::SkinTrain::default()).unwrap();
    println!(
        "reference pooled F1 {:.4}; default pooled F1 {:.4}, folds {:?}",
        reference.f1,
        pooled.f1,
        folds.iter().map(|f| f.f1).collect::<Vec<_>>()
    );
    assert!(reference.f1 >= 0.96, "reference pooled F1 {}", reference.f1);
    assert!(
        pooled.f1 > reference.f1,
        "default {} vs reference {}",
        pooled.f1,
        reference.f1
    );
    let (per, selected) = skin::select(&samples, 5, 4).unwrap();
    for (sel, _) in &per {
        assert_eq!(sel.train, skin::SkinTrain::default(), "{sel:?}");
    }
    assert!(
        selected.f1 > reference.f1,
        "{} vs {}",
        selected.f1,
        reference.f1
    );
}

/// Components by breadth-first flood fill (8-connected): an independent reference.
fn flood_components(m: &[u8], w: usize, h: usize) -> Vec<u32> {
    let mut seen = vec![false; m.len()];
    let mut areas = Vec::new();
    let mut queue = std::collections::VecDeque::new();
    for start in 0..m.len() {
        if m[start] == 0 || seen[start] {
            continue;
        }
        seen[start] = true;
        queue.push_back(start);
        let mut area = 0;
        while let Some(i) = queue.pop_front() {
            area += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if m[j] != 0 && !seen[j] {
                        seen[j] = true;
                        queue.push_back(j);
                    }
                }
            }
        }
        areas.push(area);
    }
    areas.sort_unstable();
    areas
}

#[test]
fn blobs_match_a_flood_fill_on_cdnet_masks() {
    let Some(dir) = data::find(
        "background/cdnet-highway/groundtruth",
        "blobs_match_flood_fill",
    )
    .unwrap() else {
        return;
    };
    let mut checked = 0;
    for n in (470..=1000).step_by(25) {
        let img = image::open(dir.join(format!("gt{n:06}.png")))
            .unwrap()
            .to_luma8();
        let (w, h) = img.dimensions();
        let m: Vec<u8> = img
            .as_raw()
            .iter()
            .map(|&v| if v == 255 { 255 } else { 0 })
            .collect();
        let (wu, hu) = (w as u16, h as u16);
        let mut labels = vec![0u16; m.len()];
        let mut parent = vec![0u16; blobs::scratch_len(wu, hu)];
        let mut area = vec![0u32; blobs::scratch_len(wu, hu)];
        let mut out = Blobs::<64>::default();
        let mut l = LabelMapMut::new(&mut labels, wu, hu, w as usize).unwrap();
        let p = BlobParams {
            t_low: 1,
            t_high: 1,
            min_area: 1,
        };
        blobs::label(
            &Mask::new(&m, wu, hu, w as usize).unwrap(),
            &p,
            &mut l,
            &mut parent,
            &mut area,
            &mut out,
        )
        .unwrap();
        let mut ours: Vec<u32> = out.list.iter().map(|b| b.area).collect();
        ours.sort_unstable();
        assert_eq!(out.dropped, 0);
        assert_eq!(
            ours,
            flood_components(&m, w as usize, h as usize),
            "frame {n}"
        );
        // every labelled pixel is set, every set pixel labelled
        assert!(labels.iter().zip(&m).all(|(&l, &v)| (l != 0) == (v != 0)));
        checked += 1;
    }
    assert!(checked >= 20);
}

#[test]
fn truncated_and_missing_images_name_the_file() {
    let dir = std::env::temp_dir().join(format!("gesticam-bad-img-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("in000001.jpg");
    std::fs::write(&p, b"\xff\xd8\xff\xe0 not really a jpeg").unwrap();
    let e = format!(
        "{:#}",
        gesticam_host::frontend::frames::load_image(&p).unwrap_err()
    );
    assert!(e.contains("in000001.jpg"), "{e}");
    let e = format!(
        "{:#}",
        gesticam_host::frontend::frames::load_input(&dir.join("nope")).unwrap_err()
    );
    assert!(e.contains("nope"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn skin_trains_from_marked_images() {
    let dir = std::env::temp_dir().join(format!("gesticam-marked-{}", std::process::id()));
    let (imgs, masks) = (dir.join("images"), dir.join("masks"));
    std::fs::create_dir_all(&imgs).unwrap();
    std::fs::create_dir_all(&masks).unwrap();
    // left half skin-coloured and marked skin, right half grey and marked non-skin, a band unmarked
    let img = image::RgbImage::from_fn(8, 4, |x, _| {
        if x < 4 {
            image::Rgb([224, 172, 140])
        } else {
            image::Rgb([90, 90, 90])
        }
    });
    let mask = image::GrayImage::from_fn(8, 4, |x, y| {
        image::Luma([if y == 3 {
            128
        } else if x < 4 {
            255
        } else {
            0
        }])
    });
    img.save(imgs.join("a.png")).unwrap();
    mask.save(masks.join("a.png")).unwrap();
    let samples = skin::load_marked(&imgs, &masks).unwrap();
    assert_eq!(samples.len(), 24, "the unmarked row is skipped");
    let m = skin::train(&samples, &skin::SkinTrain::THESIS).unwrap();
    let (y, u, v) = gesticam_host::frontend::color::rgb_to_yuv(224, 172, 140);
    assert_eq!(m.probability(y, u, v), 1.0);
    assert_eq!(m.probability(90, 128, 128), 0.0);
    // Four bands: the colour's own band knows it, a band it never showed in does not.
    let m4 = skin::train(
        &samples,
        &skin::SkinTrain {
            bands: 4,
            smooth_radius: 0,
        },
    )
    .unwrap();
    assert_eq!(m4.probability(y, u, v), 1.0);
    assert_eq!(m4.probability(y ^ 0x80, u, v), 0.0);
    assert!(
        skin::train(
            &samples,
            &skin::SkinTrain {
                bands: 3,
                smooth_radius: 0
            }
        )
        .is_err()
    );
    assert!(
        skin::train(
            &samples,
            &skin::SkinTrain {
                bands: 4,
                smooth_radius: 9
            }
        )
        .is_err()
    );
    // a mask with a value that is not 0/128/255 is an error naming the file
    image::GrayImage::from_pixel(8, 4, image::Luma([7]))
        .save(masks.join("a.png"))
        .unwrap();
    let e = format!("{:#}", skin::load_marked(&imgs, &masks).unwrap_err());
    assert!(e.contains("a.png") && e.contains("value 7"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
