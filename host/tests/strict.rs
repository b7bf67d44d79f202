//! `gesticam --strict`: what a loader would leave out or read other than as it stands is a
//! warning naming the file (and counted in the summary line), and with `--strict` an error that
//! writes nothing.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gesticam-strict-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A short MSRC-12 skeleton file: 30 frames of 20 joints, a person standing 2.5 m away.
fn csv() -> String {
    (0..30)
        .map(|t| {
            let mut r = format!("{}", 1000 + t * 33_000);
            for j in 0..20 {
                let (x, y, z) = (0.01 * j as f32, 0.05 * j as f32 - 0.5, 2.5);
                r.push_str(&format!(" {x} {y} {z} 1"));
            }
            r + "\n"
        })
        .collect()
}

fn gesticam(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gesticam"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    println!("{args:?}: {err}");
    (out.status.code().unwrap_or(-1), err)
}

fn write_gz(p: &Path, text: &str) {
    use std::io::Write;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(text.as_bytes()).unwrap();
    std::fs::write(p, gz.finish().unwrap()).unwrap();
}

#[test]
fn msrc12_duplicates_and_untagged_sequences_warn_and_strict_refuses() {
    let d = tmp("msrc");
    let seq = csv();
    // P1_1_1_p01 twice (.csv and .csv.gz) with its tags; P1_1_2_p01 without tags; a
    // tagstream with no sequence
    std::fs::write(d.join("P1_1_1_p01.csv"), &seq).unwrap();
    write_gz(&d.join("P1_1_1_p01.csv.gz"), &seq);
    std::fs::write(d.join("P1_1_1_p01.tagstream"), "XQPCTick;Tag\n").unwrap();
    std::fs::write(d.join("P1_1_2_p01.csv"), &seq).unwrap();
    std::fs::write(d.join("P1_1_3_p01.tagstream"), "XQPCTick;Tag\n").unwrap();
    let out = d.join("out");
    let (dir, o) = (d.display().to_string(), out.display().to_string());
    let args = [
        "export-recording",
        "--msrc12",
        &dir,
        "--subjects",
        "1",
        "--out",
        &o,
    ];
    let (code, err) = gesticam(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: ")
            && err.contains("P1_1_1_p01.csv: the same sequence as")
            && err.contains("P1_1_2_p01.csv: no P1_1_2_p01.tagstream")
            && err.contains("P1_1_3_p01.tagstream: no P1_1_3_p01.csv"),
        "{err}"
    );
    assert!(
        err.contains("read 2 sequences (1 without tags; 2 listed in the folder); skipped 2 (1 duplicate, 1 tagstream without its sequence)"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 2);
    std::fs::remove_dir_all(&out).unwrap();
    let mut strict = args.to_vec();
    strict.push("--strict");
    let (code, err) = gesticam(&strict);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("error: ")
            && err.contains("P1_1_1_p01.csv: the same sequence as")
            && err.contains("--strict"),
        "{err}"
    );
    assert!(!out.exists(), "a refused load wrote {}", out.display());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_non_image_in_a_frame_folder_warns_and_strict_refuses() {
    let d = tmp("frames");
    let frames = d.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    for k in 0..3u8 {
        image::RgbImage::from_pixel(16, 8, image::Rgb([40 * k, 90, 120]))
            .save(frames.join(format!("f{k}.png")))
            .unwrap();
    }
    std::fs::write(frames.join("notes.txt"), "not a frame").unwrap();
    let out = d.join("masks");
    let (f, o) = (frames.display().to_string(), out.display().to_string());
    let args = ["background", "run", "--input", &f, "--output", &o];
    let (code, err) = gesticam(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: ")
            && err.contains("1 file(s) that are not images left out, first")
            && err.contains("notes.txt"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&out);
    let mut strict = args.to_vec();
    strict.insert(0, "--strict");
    let (code, err) = gesticam(&strict);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("notes.txt") && err.contains("--strict"),
        "{err}"
    );
    std::fs::remove_dir_all(&d).ok();
}
