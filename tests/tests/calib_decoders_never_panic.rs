//! The calibration decoders and the detector on arbitrary input: an error or a value, never a
//! panic (property-based fuzzing, fixed seed; proptest shrinks any failure).

use gesticam_calib::chessboard::{DetectParams, Gray, Pattern, detect};
use gesticam_calib::opencv_yaml::{self, OpenCvStereo};
use gesticam_calib::points_csv;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::path::Path;

const YAML: &str = "%YAML:1.0\n---\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 5.3e+02, 0., 3.4e+02, 0.,\n       5.3e+02, 2.3e+02, 0., 0., 1. ]\nD1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.28, 0.03, 0.001, 0., 0.1 ]\nT: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -99.8, 1.1, -0.1 ]\n";
const CSV: &str = "view,X,Y,Z,u,v\n0,0,0,0,10.5,20\n0,30,0,0,40.1,21\n1,0,30,0,11,50\n";

fn mutate(base: &str, edits: &[(usize, u8)]) -> String {
    let mut b = base.as_bytes().to_vec();
    for &(i, v) in edits {
        if b.is_empty() {
            break;
        }
        let i = i % b.len();
        match v % 3 {
            0 => b[i] = v,
            1 => {
                b.remove(i);
            }
            _ => b.insert(i, v),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(0x6361_6c69), ..ProptestConfig::with_cases(2000) })]

    #[test]
    fn csv_and_yaml_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..300), edits in prop::collection::vec((any::<usize>(), any::<u8>()), 0..12)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = points_csv::parse(&text, Path::new("fuzz.csv"));
        let _ = opencv_yaml::parse(&text, Path::new("fuzz.yml"));
        let _ = points_csv::parse(&mutate(CSV, &edits), Path::new("m.csv"));
        if let Ok(fs) = opencv_yaml::parse(&mutate(YAML, &edits), Path::new("m.yml")) {
            let _ = OpenCvStereo::from_files(&[(fs, Path::new("m.yml"))]);
        }
    }

    #[test]
    fn detector_never_panics(w in 0usize..48, h in 0usize..48, seed in any::<u32>(), cols in 0usize..6, rows in 0usize..6) {
        let mut s = seed;
        let data: Vec<f32> = (0..w * h).map(|_| { s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223); (s >> 24) as f32 }).collect();
        let img = Gray { width: w, height: h, data };
        let _ = detect(&img, Pattern { cols, rows }, &DetectParams::default());
    }
}
