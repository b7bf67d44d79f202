//! Chessboard detection on rendered boards: sub-pixel accuracy against the true corners, and the
//! ordering rule — the same physical corner is corner 0 however the board is turned or tilted.

use gesticam_calib::chessboard::{DetectError, DetectParams, Gray, Pattern, detect, gaussian_blur};
use gesticam_calib::model::{IntrinsicParams, Matrix3, Vector3, project, rotation_from_vector};

const SQUARE_MM: f64 = 30.0;

/// A 640x480 camera magnified `zoom` times (image `640·zoom × 480·zoom`).
fn camera_zoomed(zoom: f64) -> IntrinsicParams {
    IntrinsicParams {
        fx: 520.0 * zoom,
        fy: 520.0 * zoom,
        cx: 320.0 * zoom,
        cy: 240.0 * zoom,
        skew: 0.0,
        distortion: [0.0; 5],
    }
}

fn camera() -> IntrinsicParams {
    camera_zoomed(1.0)
}

/// Renders a board of (cols+1) x (rows+1) squares, a one-square white margin, on grey, seen with
/// rotation vector `rv` and translation `t` (mm), 8x8 supersampled, blurred σ = 0.8 px.
/// Square (a, b) is dark when a + b is even.
fn render(pat: Pattern, rv: [f64; 3], t: [f64; 3]) -> Gray {
    render_zoomed(pat, rv, t, 1, 0.8)
}

/// [`render`] through [`camera_zoomed`], blurred `sigma` px.
fn render_zoomed(pat: Pattern, rv: [f64; 3], t: [f64; 3], zoom: usize, sigma: f32) -> Gray {
    let k = camera_zoomed(zoom as f64);
    let r = rotation_from_vector(rv);
    let km = Matrix3::new(k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
    let h = km * Matrix3::from_columns(&[r.column(0).into(), r.column(1).into(), Vector3::from(t)]);
    let hinv = h.try_inverse().unwrap();
    let (w, hgt) = (640 * zoom, 480 * zoom);
    let (sq_c, sq_r) = ((pat.cols + 1) as f64, (pat.rows + 1) as f64);
    let mut data = vec![0.0f32; w * hgt];
    for y in 0..hgt {
        for x in 0..w {
            let mut acc = 0.0;
            for sy in 0..8 {
                for sx in 0..8 {
                    let u = x as f64 + (sx as f64 + 0.5) / 8.0 - 0.5;
                    let v = y as f64 + (sy as f64 + 0.5) / 8.0 - 0.5;
                    let p = hinv * Vector3::new(u, v, 1.0);
                    // Board coordinates in squares; the board's squares span [0, sq_c] x [0, sq_r].
                    let (bx, by) = (p.x / p.z / SQUARE_MM + 1.0, p.y / p.z / SQUARE_MM + 1.0);
                    acc += if bx >= 0.0 && bx < sq_c && by >= 0.0 && by < sq_r {
                        if (bx.floor() as i64 + by.floor() as i64) % 2 == 0 {
                            35.0
                        } else {
                            215.0
                        }
                    } else if bx >= -1.0 && bx < sq_c + 1.0 && by >= -1.0 && by < sq_r + 1.0 {
                        215.0
                    } else {
                        120.0
                    };
                }
            }
            data[y * w + x] = acc / 64.0;
        }
    }
    gaussian_blur(
        &Gray {
            width: w,
            height: hgt,
            data,
        },
        sigma,
    )
}

/// Inner corner (c, r) sits at board point ((c) · s, (r) · s) relative to the first inner corner,
/// i.e. squares (c + 1, r + 1) from the board's outer corner — matching `render`'s offset of one
/// square.
fn truth(pat: Pattern, rv: [f64; 3], t: [f64; 3]) -> Vec<[f64; 2]> {
    let r = rotation_from_vector(rv);
    pat.object_points(SQUARE_MM)
        .iter()
        .map(|o| project(&camera(), &r, &t, o).unwrap())
        .collect()
}

/// Pose whose board centre lands at `(0, 0, z)` in the camera.
fn pose(pat: Pattern, rv: [f64; 3], z: f64) -> ([f64; 3], [f64; 3]) {
    let r = rotation_from_vector(rv);
    let c = r * Vector3::new(
        (pat.cols - 1) as f64 * SQUARE_MM / 2.0,
        (pat.rows - 1) as f64 * SQUARE_MM / 2.0,
        0.0,
    );
    (rv, [-c.x, -c.y, z - c.z])
}

#[test]
fn rendered_boards_are_found_accurately_and_ordered_by_the_physical_board() {
    let pat = Pattern { cols: 9, rows: 6 };
    // In-plane turns all round the clock, with tilts.
    let cases = [
        [0.0, 0.0, 0.0],
        [0.3, 0.0, 0.4],
        [0.0, -0.4, 1.2],
        [0.2, 0.3, 1.9],
        [-0.3, 0.1, 2.6],
        [0.1, 0.35, 3.1],
        [0.25, -0.2, -2.4],
        [-0.2, -0.3, -1.5],
        [0.4, 0.1, -0.7],
    ];
    for rv in cases {
        let (rv, t) = pose(pat, rv, 620.0);
        let img = render(pat, rv, t);
        let found =
            detect(&img, pat, &DetectParams::default()).unwrap_or_else(|e| panic!("{rv:?}: {e}"));
        let want = truth(pat, rv, t);
        let worst = found
            .iter()
            .zip(&want)
            .map(|(f, w)| ((f[0] as f64 - w[0]).powi(2) + (f[1] as f64 - w[1]).powi(2)).sqrt())
            .fold(0.0, f64::max);
        println!("{rv:?}: worst corner error {worst:.3} px");
        // Corner order is the physical one (a misordering shows as errors of a square, ~20 px).
        assert!(worst < 0.15, "{rv:?}: worst corner error {worst} px");
    }
}

#[test]
fn large_soft_noisy_images_are_found_accurately() {
    let pat = Pattern { cols: 9, rows: 6 };
    let (rv, t) = pose(pat, [0.3, -0.2, 0.8], 620.0);
    // Three times the resolution and a soft lens (σ = 4 px) and noise at full scale.
    let mut img = render_zoomed(pat, rv, t, 3, 4.0);
    // Sensor noise, uniform ±8 grey levels (seeded LCG).
    let mut state = 99u32;
    for v in &mut img.data {
        state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        *v += ((state >> 8) as f32 / 16_777_216.0 - 0.5) * 16.0;
    }
    let r = rotation_from_vector(rv);
    let k = camera_zoomed(3.0);
    let found = detect(&img, pat, &DetectParams::default()).unwrap();
    let worst = found
        .iter()
        .zip(pat.object_points(SQUARE_MM))
        .map(|(f, o)| {
            let w = project(&k, &r, &t, &o).unwrap();
            ((f[0] as f64 - w[0]).powi(2) + (f[1] as f64 - w[1]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    println!("1920x1440, blur 4 px, noise ±8: worst corner error {worst:.3} px");
    // σ = 4 px blur and noise: well under a pixel, where a misplaced corner would be pixels off.
    assert!(worst < 0.5, "{worst}");
}

#[test]
fn wrong_pattern_and_blank_image_are_reported() {
    let pat = Pattern { cols: 9, rows: 6 };
    let (rv, t) = pose(pat, [0.2, 0.1, 0.3], 620.0);
    let img = render(pat, rv, t);
    let e = detect(&img, Pattern { cols: 7, rows: 5 }, &DetectParams::default()).unwrap_err();
    assert_eq!(
        e,
        DetectError::WrongSize {
            found: pat,
            expected: Pattern { cols: 7, rows: 5 }
        }
    );
    let blank = Gray {
        width: 64,
        height: 48,
        data: vec![90.0; 64 * 48],
    };
    assert_eq!(
        detect(&blank, pat, &DetectParams::default()),
        Err(DetectError::NoCorners)
    );
    let tiny = Gray {
        width: 5,
        height: 5,
        data: vec![0.0; 25],
    };
    assert!(matches!(
        detect(&tiny, pat, &DetectParams::default()),
        Err(DetectError::TooSmall { .. })
    ));
    let empty = Gray {
        width: 0,
        height: 0,
        data: vec![],
    };
    assert!(detect(&empty, pat, &DetectParams::default()).is_err());
    assert_eq!(empty.bilinear(1.0, 1.0), 0.0);
    let bad = Pattern { cols: 1, rows: 0 };
    assert_eq!(
        detect(&img, bad, &DetectParams::default()),
        Err(DetectError::InvalidPattern(bad))
    );
    assert!(gesticam_calib::mono::zhang_intrinsics(&[], 640, 480, false, 0.03).is_err());
    let inconsistent = Gray {
        width: 100,
        height: 100,
        data: vec![0.0; 10],
    };
    assert!(detect(&inconsistent, pat, &DetectParams::default()).is_err());
}
