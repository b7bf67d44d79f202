//! Stereo calibration on real photographs: Bouguet's 13 stereo pairs as shipped with OpenCV
//! (`calib/opencv-stereo` in the shared data; 9x6 inner corners, 30 mm squares).
//!
//! Two configurations, each against the reference measured with it:
//! - sub-pixel half window 11 (a 23x23 window: OpenCV's stereo_calib sample passes
//!   `winSize = Size(11, 11)`, a half size) against the OpenCV 5.1 figures in shared/README.md;
//! - the default half window 5 (11x11) against Bouguet's published results for these images.

use gesticam_calib::rig_file;
use gesticam_core::camera::StereoRig;
use gesticam_host::calibrate::{CalibrateArgs, Outcome, execute, report_json};
use std::path::{Path, PathBuf};

fn data() -> Option<PathBuf> {
    gesticam_host::data::find("calib/opencv-stereo", "calib_opencv_stereo").unwrap()
}

fn run(dir: &Path, extra: &[&str]) -> Outcome {
    let left = dir.join("left*.jpg").display().to_string();
    let right = dir.join("right*.jpg").display().to_string();
    let mut args = vec![
        "calibrate",
        "--pattern",
        "9x6",
        "--square-mm",
        "30",
        "--left",
        &left,
        "--right",
        &right,
    ];
    args.extend_from_slice(extra);
    let mut a = CalibrateArgs::try_parse_from(args).unwrap();
    a.strict = true;
    execute(&a).unwrap().unwrap()
}

fn within(what: &str, got: f64, want: f64, rel: f64) {
    let e = (got - want).abs() / want.abs();
    println!(
        "{what:<14} {got:>10.4}  reference {want:>10.4}  off {:.3} %",
        100.0 * e
    );
    assert!(
        e <= rel,
        "{what}: {got} is {:.3} % from {want}, bound {} %",
        100.0 * e,
        100.0 * rel
    );
}

fn norm(t: [f64; 3]) -> f64 {
    (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
}

#[test]
fn matches_opencv_reference_with_its_window() {
    let Some(dir) = data() else { return };
    // Mono calibrations (as OpenCV's calibrateCamera per camera).
    let out = run(&dir, &["--subpix-half-window", "11"]);
    assert!(out.failures.is_empty(), "{:?}", out.failures);
    assert_eq!(out.views[0].len(), 13, "every view's corners found");
    // The mono figures: recompute mono on all 13 views of each camera.
    let mono: Vec<_> = ["left", "right"]
        .iter()
        .map(|side| {
            let p = dir.join(format!("{side}*.jpg")).display().to_string();
            let mut a = CalibrateArgs::try_parse_from([
                "calibrate",
                "--left",
                &p,
                "--subpix-half-window",
                "11",
            ])
            .unwrap();
            a.strict = true;
            execute(&a).unwrap().unwrap().cameras.remove(0)
        })
        .collect();
    let (l, r) = (&mono[0], &mono[1]);
    println!("OpenCV figures from shared/README.md (findChessboardCorners + cornerSubPix(11,11))");
    within("left RMS", l.rms_px, 0.409, 0.05);
    within("left fx", l.intrinsics.fx, 536.07, 0.005);
    within("left fy", l.intrinsics.fy, 536.02, 0.005);
    within("left cx", l.intrinsics.cx, 342.37, 0.005);
    within("left cy", l.intrinsics.cy, 235.54, 0.005);
    within("right RMS", r.rms_px, 0.459, 0.05);
    within("right fx", r.intrinsics.fx, 542.36, 0.005);
    within("right fy", r.intrinsics.fy, 541.62, 0.005);
    within("right cx", r.intrinsics.cx, 328.32, 0.005);
    within("right cy", r.intrinsics.cy, 246.95, 0.005);
    let s = out.stereo.as_ref().unwrap();
    within("stereo |T| mm", norm(s.translation), 100.14, 0.005);
    within("stereo RMS", s.rms_px, 0.445, 0.05);
    // The rig reprojects with the same RMS: project through the f32 core rig.
    let rig = out.rig.unwrap();
    let rms = rig_rms(&rig, &out);
    within("rig RMS", rms, 0.445, 0.05);
}

/// RMS of the core rig's reprojection over both cameras, with the left board poses of the
/// stereo calibration (world frame = left camera).
fn rig_rms(rig: &StereoRig, out: &Outcome) -> f64 {
    use gesticam_core::math::Vec3;
    let s = out.stereo.as_ref().unwrap();
    let mut sum = 0.0;
    let mut n = 0usize;
    for (i, pose) in s.left.poses.iter().enumerate() {
        let r = gesticam_calib::model::rotation_from_vector(pose.rotation_vector);
        for (cam, views) in [(&rig.left, &out.views[0]), (&rig.right, &out.views[1])] {
            let v = &views[i];
            for (o, px) in v.object.iter().zip(&v.image) {
                let x = r * nalgebra_vec(o) + nalgebra_vec(&pose.translation);
                let p = cam
                    .project(Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32))
                    .unwrap();
                sum += (p[0] as f64 - px[0]).powi(2) + (p[1] as f64 - px[1]).powi(2);
                n += 1;
            }
        }
    }
    (sum / n as f64).sqrt()
}

fn nalgebra_vec(a: &[f64; 3]) -> gesticam_calib::model::Vector3<f64> {
    gesticam_calib::model::Vector3::new(a[0], a[1], a[2])
}

#[test]
fn default_window_matches_bouguets_published_results() {
    let Some(dir) = data() else { return };
    let out = run(&dir, &[]);
    assert!(out.failures.is_empty(), "{:?}", out.failures);
    let s = out.stereo.as_ref().unwrap();
    let (l, r) = (&s.left.intrinsics, &s.right.intrinsics);
    println!("Bouguet's published stereo results for these images");
    within("left fx", l.fx, 533.00, 0.005);
    within("left fy", l.fy, 533.15, 0.005);
    within("left cx", l.cx, 341.59, 0.005);
    within("left cy", l.cy, 234.26, 0.005);
    within("right fx", r.fx, 536.98, 0.005);
    within("right fy", r.fy, 536.57, 0.005);
    within("right cx", r.cx, 326.47, 0.005);
    within("right cy", r.cy, 249.33, 0.005);
    within("|T| mm", norm(s.translation), 99.85, 0.005);
    println!(
        "stereo RMS {:.4} px, left {:.4}, right {:.4}",
        s.rms_px, s.left.rms_px, s.right.rms_px
    );
    // The --json object has the keys the issue names.
    let j = report_json(&out);
    let cams = j["cameras"].as_array().unwrap();
    assert_eq!(cams.len(), 2);
    for c in cams {
        for k in ["fx", "fy", "cx", "cy", "skew", "rms"] {
            assert!(c[k].is_number(), "{k}");
            assert!(
                c["uncertainty"][k].is_number() || k == "rms",
                "uncertainty.{k}"
            );
        }
        assert_eq!(c["distortion"].as_array().unwrap().len(), 5);
        assert_eq!(c["uncertainty"]["distortion"].as_array().unwrap().len(), 5);
        assert_eq!(c["per_view_rms"].as_array().unwrap().len(), 13);
    }
    assert_eq!(j["stereo"]["rotation_vector"].as_array().unwrap().len(), 3);
    assert_eq!(j["stereo"]["translation"].as_array().unwrap().len(), 3);
    assert!(j["stereo"]["rms"].is_number());
    assert_eq!(cams[0]["fx"].as_f64(), Some(l.fx));
}

#[test]
fn calibrated_rig_round_trips_toml_postcard_core_exactly() {
    let Some(dir) = data() else { return };
    let tmp = std::env::temp_dir().join(format!("gesticam-calib-rt-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let toml = tmp.join("rig.toml");
    let blob = tmp.join("rig.bin");
    let yml = tmp.join("rig.yml");
    let out = run(
        &dir,
        &[
            "--out",
            toml.to_str().unwrap(),
            "--blob",
            blob.to_str().unwrap(),
            "--export-opencv",
            yml.to_str().unwrap(),
            "--height-mm",
            "1432.5",
        ],
    );
    let rig = out.rig.unwrap();
    let from_toml = rig_file::load_toml(&toml).unwrap();
    assert_eq!(from_toml, rig);
    assert_eq!(rig_file::load_blob(&blob).unwrap(), rig);
    let again = StereoRig::from_postcard(&rig_file::to_blob(&from_toml).unwrap()).unwrap();
    assert_eq!(again, rig);
    assert_eq!(rig.left_height_above_floor_mm, 1432.5);
    // Our OpenCV export imports back to the same rig.
    let imported = tmp.join("imported.toml");
    let a = CalibrateArgs::try_parse_from([
        "calibrate",
        "--import-opencv",
        yml.to_str().unwrap(),
        "--image-size",
        "640x480",
        "--height-mm",
        "1432.5",
        "--out",
        imported.to_str().unwrap(),
    ])
    .unwrap();
    assert!(execute(&a).unwrap().is_none());
    assert_eq!(rig_file::load_toml(&imported).unwrap(), rig);
    std::fs::remove_dir_all(&tmp).unwrap();
}
