//! gesticam-core's projection against OpenCV's `cv2.projectPoints`, computed independently by
//! `tests/scripts/opencv_project_points.py` (f64) and committed as a vector.

use gesticam_core::camera::{Camera, Distortion, Extrinsics, Intrinsics};
use gesticam_core::math::{Mat3, Vec3};

/// OpenCV computes in f64, gesticam in f32: the stated bound, in pixels.
const TOLERANCE_PX: f64 = 2e-3;

#[test]
fn projection_matches_opencv_project_points() {
    let path = gesticam_tests::vectors_dir().join("opencv_project_points.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut worst = 0.0f64;
    let mut n = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        assert_eq!(f.len(), 21, "{line}");
        let g = |i: usize| f[i] as f32;
        let k = Intrinsics {
            fx: g(1),
            fy: g(2),
            cx: g(3),
            cy: g(4),
            skew: 0.0,
            distortion: Distortion::from_array([g(5), g(6), g(7), g(8), g(9)]),
            width: 640,
            height: 480,
        };
        let e = Extrinsics {
            rotation: Mat3::from_rotation_vector(Vec3::new(g(10), g(11), g(12))),
            translation_mm: Vec3::new(g(13), g(14), g(15)),
        };
        let cam = Camera::new(k, e).unwrap();
        let [u, v] = cam.project(Vec3::new(g(16), g(17), g(18))).unwrap();
        let err = (u as f64 - f[19]).abs().max((v as f64 - f[20]).abs());
        worst = worst.max(err);
        n += 1;
    }
    assert!(n >= 450, "only {n} reference points");
    println!("{n} points, worst difference from OpenCV {worst:.2e} px");
    assert!(worst <= TOLERANCE_PX, "worst {worst} px");
}
