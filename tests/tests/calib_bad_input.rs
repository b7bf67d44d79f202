//! Bad input to `gesticam calibrate`: each case is an error (never a panic) that names the file
//! and says what is wrong.

use gesticam_calib::chessboard::Pattern;
use gesticam_calib::model::{IntrinsicParams, project, rotation_from_vector, vector_from_rotation};
use gesticam_calib::mono::View;
use gesticam_calib::points_csv;
use gesticam_host::calibrate::{CalibrateArgs, execute};
use std::path::{Path, PathBuf};

use gesticam_tests::Tmp;

/// `gesticam calibrate ARGS`, where `--strict` (a global flag of `gesticam`) sets the
/// arguments' `strict`.
fn parse(args: &[&str]) -> CalibrateArgs {
    let mut v = vec!["calibrate"];
    v.extend(args.iter().filter(|a| **a != "--strict"));
    let mut a = CalibrateArgs::try_parse_from(v).unwrap();
    a.strict = args.contains(&"--strict");
    a
}

fn err(args: &[&str]) -> String {
    let a = parse(args);
    let e = format!("{:#}", execute(&a).unwrap_err());
    println!("{e}");
    e
}

fn real(dir: &Path, names: &[&str]) -> Vec<String> {
    names
        .iter()
        .map(|n| dir.join(n).display().to_string())
        .collect()
}

fn data() -> Option<PathBuf> {
    gesticam_host::data::find("calib/opencv-stereo", "calib_bad_input").unwrap()
}

/// A noise image with no board.
fn noise_png(t: &Tmp) -> String {
    let mut img = image::GrayImage::new(640, 480);
    let mut s = 12345u32;
    for p in img.pixels_mut() {
        s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        p.0 = [100 + (s >> 26) as u8];
    }
    let p = t.0.join("noise.png");
    img.save(&p).unwrap();
    p.display().to_string()
}

#[test]
fn image_without_a_board() {
    let Some(d) = data() else { return };
    let t = Tmp::new("bad-noboard");
    let noise = noise_png(&t);
    let mut left = real(&d, &["left01.jpg", "left02.jpg", "left03.jpg"]);
    left.push(noise.clone());
    let mut args = vec!["--left"];
    args.extend(left.iter().map(String::as_str));
    args.push("--strict");
    let e = err(&args);
    assert!(e.contains(&noise) && e.contains("no chessboard"), "{e}");
    // Without --strict the view is reported and left out, and calibration goes on.
    let a = CalibrateArgs::try_parse_from(
        ["calibrate", "--left"]
            .into_iter()
            .chain(left.iter().map(String::as_str)),
    )
    .unwrap();
    let out = execute(&a).unwrap().unwrap();
    assert_eq!(out.failures.len(), 1);
    assert!(out.failures[0].1.contains(&noise));
    assert_eq!(out.views[0].len(), 3);
}

#[test]
fn board_of_the_wrong_size() {
    let Some(d) = data() else { return };
    let left = real(&d, &["left01.jpg", "left02.jpg", "left03.jpg"]);
    for pat in ["7x5", "10x7", "8x6"] {
        let mut args = vec!["--pattern", pat, "--left"];
        args.extend(left.iter().map(String::as_str));
        args.push("--strict");
        let e = err(&args);
        assert!(
            e.contains(&left[0]) && e.contains("9x6") && e.contains(&format!("expected {pat}")),
            "{e}"
        );
    }
}

#[test]
fn fewer_than_three_views() {
    let Some(d) = data() else { return };
    let left = real(&d, &["left01.jpg", "left02.jpg"]);
    let e = err(&["--left", &left[0], &left[1]]);
    assert!(
        e.contains(&left[0]) && e.contains("2 of 2 images") && e.contains("at least 3"),
        "{e}"
    );
    let t = Tmp::new("bad-few");
    let csv = t.file("two.csv", b"view,X,Y,Z,u,v\n0,0,0,0,1,1\n0,1,0,0,2,1\n0,0,1,0,1,2\n0,1,1,0,2,2\n1,0,0,0,1,1\n1,1,0,0,2,1\n1,0,1,0,1,2\n1,1,1,0,2,2\n");
    let e = err(&["--points", &csv, "--image-size", "640x480"]);
    assert!(
        e.contains(&csv) && e.contains("2 usable views") && e.contains("at least 3"),
        "{e}"
    );
}

#[test]
fn unreadable_files() {
    let t = Tmp::new("bad-unreadable");
    let fake = t.file("fake.jpg", b"this is not a jpeg");
    let e = err(&["--left", &fake]);
    assert!(e.contains(&fake) && e.contains("cannot read image"), "{e}");
    let missing = t.0.join("missing.png").display().to_string();
    let e = err(&["--left", &missing]);
    assert!(
        e.contains(&missing) && e.contains("cannot read image"),
        "{e}"
    );
    let glob = t.0.join("none*.jpg").display().to_string();
    let e = err(&["--left", &glob]);
    assert!(e.contains(&glob) && e.contains("no file matches"), "{e}");
    let e = err(&["--points", &missing, "--image-size", "640x480"]);
    assert!(e.contains(&missing), "{e}");
    let e = err(&["--import-opencv", &missing, "--image-size", "640x480"]);
    assert!(e.contains(&missing), "{e}");
}

#[test]
fn degenerate_all_parallel_views() {
    // Parallel board planes (one tilt, in-plane turns and distances differ), exact projections.
    let k = IntrinsicParams {
        fx: 540.0,
        fy: 535.0,
        cx: 320.0,
        cy: 240.0,
        skew: 0.0,
        distortion: [-0.2, 0.05, 0.0, 0.0, 0.0],
    };
    let obj = Pattern { cols: 9, rows: 6 }.object_points(30.0);
    let base = rotation_from_vector([0.25, -0.15, 0.0]);
    let views: Vec<View> = (0..6)
        .map(|i| {
            let r = base * rotation_from_vector([0.0, 0.0, 0.15 * i as f64]);
            let off = r * gesticam_calib::model::Vector3::new(120.0, 75.0, 0.0);
            let t = [-off[0], -off[1], 450.0 + 25.0 * i as f64 - off[2]];
            let rr = rotation_from_vector(vector_from_rotation(&r));
            View {
                name: format!("v{i}"),
                object: obj.clone(),
                image: obj
                    .iter()
                    .map(|o| project(&k, &rr, &t, o).unwrap())
                    .collect(),
            }
        })
        .collect();
    let t = Tmp::new("bad-parallel");
    let csv = t.file("parallel.csv", points_csv::to_csv(&views).as_bytes());
    let e = err(&["--points", &csv, "--image-size", "640x480"]);
    assert!(
        e.contains(&csv) && e.contains("degenerate") && e.contains("do not determine fx"),
        "{e}"
    );
}

#[test]
fn malformed_csv_yaml_toml() {
    let t = Tmp::new("bad-malformed");
    let csv = t.file("bad.csv", b"view,X,Y,Z,u,v\n0,1,2,0,4\n");
    let e = err(&["--points", &csv, "--image-size", "640x480"]);
    assert!(
        e.contains(&format!("{csv}:2")) && e.contains("5 fields"),
        "{e}"
    );
    let hdr = t.file("hdr.csv", b"X,Y,u,v\n");
    let e = err(&["--points", &hdr, "--image-size", "640x480"]);
    assert!(e.contains(&hdr) && e.contains("header"), "{e}");
    let offplane = t.file("z.csv", b"view,X,Y,Z,u,v\n0,0,0,5,1,1\n0,1,0,0,2,1\n0,0,1,0,1,2\n0,1,1,0,2,2\n1,0,0,0,1,1\n1,1,0,0,2,1\n1,0,1,0,1,2\n1,1,1,0,2,2\n2,0,0,0,1,1\n2,1,0,0,2,1\n2,0,1,0,1,2\n2,1,1,0,2,2\n");
    let e = err(&["--points", &offplane, "--image-size", "640x480"]);
    assert!(e.contains(&offplane) && e.contains("Z = 0"), "{e}");
    let yml = t.file("bad.yml", b"%YAML:1.0\n---\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 2. ]\n");
    let e = err(&["--import-opencv", &yml, "--image-size", "640x480"]);
    assert!(
        e.contains(&yml) && e.contains("3x3 matrix has 2 elements"),
        "{e}"
    );
    let noheader = t.file("nohdr.yml", b"M1: 3\n");
    let e = err(&["--import-opencv", &noheader, "--image-size", "640x480"]);
    assert!(e.contains(&noheader) && e.contains("%YAML"), "{e}");
    let toml = t.file(
        "bad.toml",
        b"format = \"gesticam-rig\"\nversion = 1\nleft_height_above_floor_mm = [\n",
    );
    let e = gesticam_calib::rig_file::load_toml(Path::new(&toml))
        .unwrap_err()
        .to_string();
    println!("{e}");
    assert!(e.starts_with(&toml), "{e}");
    let e = err(&["--pattern", "9by6", "--left", &csv]);
    assert!(e.contains("--pattern") && e.contains("9by6"), "{e}");
    let e = err(&["--points", &csv]);
    assert!(e.contains("--image-size"), "{e}");
    let e = err(&[
        "--distortion",
        "k1,k9",
        "--points",
        &csv,
        "--image-size",
        "640x480",
    ]);
    assert!(e.contains("k9"), "{e}");
}

#[test]
fn left_and_right_counts_must_match() {
    let Some(d) = data() else { return };
    let l = real(&d, &["left01.jpg", "left02.jpg", "left03.jpg"]);
    let r = real(&d, &["right01.jpg", "right02.jpg"]);
    let e = err(&["--left", &l[0], &l[1], &l[2], "--right", &r[0], &r[1]]);
    assert!(e.contains("3 images") && e.contains("--right 2"), "{e}");
}
