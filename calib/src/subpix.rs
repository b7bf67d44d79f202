//! Sub-pixel corner refinement by gradient orthogonality (OpenCV's `cornerSubPix`, after
//! Förstner): at the true corner `q`, every image gradient `g_p` in a window is orthogonal to
//! `p − q`, so `q` solves `Σ w_p g_p g_pᵀ (q − p) = 0`, iterated with the window re-centred on
//! the estimate.
//!
//! Guarantees: [`refine`] never panics, samples only through clamped bilinear interpolation,
//! never moves a corner further than the half window from its start (it returns the start
//! instead, as OpenCV does), and stops after [`SubPixParams::max_iterations`] or when a step is
//! shorter than [`SubPixParams::epsilon_px`].

use crate::chessboard::Gray;

/// Refinement parameters. [`Default`] is the OpenCV stereo sample's: an 11x11 window, 30
/// iterations, 0.01 px.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubPixParams {
    /// Half the window side: the window is `(2·half_window + 1)²` pixels. Default 5.
    pub half_window: usize,
    /// Most iterations. Default 30.
    pub max_iterations: u32,
    /// Stop when a step is shorter than this, pixels. Default 0.01.
    pub epsilon_px: f32,
}

impl Default for SubPixParams {
    fn default() -> Self {
        SubPixParams {
            half_window: 5,
            max_iterations: 30,
            epsilon_px: 0.01,
        }
    }
}

/// Refines the corner near `start` (pixel coordinates, `(0, 0)` = centre of the top-left pixel).
pub fn refine(img: &Gray, start: [f32; 2], p: &SubPixParams) -> [f32; 2] {
    let w = p.half_window.max(1) as isize;
    if !(start[0].is_finite() && start[1].is_finite()) || img.width < 3 || img.height < 3 {
        return start;
    }
    let side = (2 * w + 3) as usize;
    // Gaussian weights over the window (OpenCV: exp(-(x/w)²) per axis).
    let weight: Vec<f32> = (-w..=w)
        .map(|i| {
            let t = i as f32 / w as f32;
            (-t * t).exp()
        })
        .collect();
    let mut sub = vec![0.0f32; side * side];
    let mut c = start;
    for _ in 0..p.max_iterations.max(1) {
        // Sample the (2w+3)² patch centred on c.
        for (yy, row) in sub.chunks_mut(side).enumerate() {
            for (xx, v) in row.iter_mut().enumerate() {
                let dx = xx as f32 - (w + 1) as f32;
                let dy = yy as f32 - (w + 1) as f32;
                *v = img.bilinear(c[0] + dx, c[1] + dy);
            }
        }
        let (mut a, mut b, mut cc, mut bb1, mut bb2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in -w..=w {
            let py = i as f64;
            let yy = (i + w + 1) as usize;
            for j in -w..=w {
                let px = j as f64;
                let xx = (j + w + 1) as usize;
                let m = (weight[(i + w) as usize] * weight[(j + w) as usize]) as f64;
                let gx = (sub[yy * side + xx + 1] - sub[yy * side + xx - 1]) as f64;
                let gy = (sub[(yy + 1) * side + xx] - sub[(yy - 1) * side + xx]) as f64;
                let gxx = gx * gx * m;
                let gxy = gx * gy * m;
                let gyy = gy * gy * m;
                a += gxx;
                b += gxy;
                cc += gyy;
                bb1 += gxx * px + gxy * py;
                bb2 += gxy * px + gyy * py;
            }
        }
        let det = a * cc - b * b;
        if !(det.abs() > f64::EPSILON * (a * cc).abs().max(1e-30)) {
            break;
        }
        let s = 1.0 / det;
        let nx = c[0] as f64 + cc * s * bb1 - b * s * bb2;
        let ny = c[1] as f64 - b * s * bb1 + a * s * bb2;
        let step2 = (nx - c[0] as f64).powi(2) + (ny - c[1] as f64).powi(2);
        c = [nx as f32, ny as f32];
        if !(c[0].is_finite() && c[1].is_finite()) {
            return start;
        }
        if step2 <= (p.epsilon_px as f64).powi(2) {
            break;
        }
    }
    if (c[0] - start[0]).abs() > w as f32 || (c[1] - start[1]).abs() > w as f32 {
        return start;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic anti-aliased X-junction at a known sub-pixel position.
    fn corner_image(cx: f32, cy: f32, angle: f32) -> Gray {
        let (w, h) = (48usize, 48usize);
        let mut data = vec![0.0f32; w * h];
        let (s, c) = angle.sin_cos();
        for y in 0..h {
            for x in 0..w {
                // 8x8 supersampling.
                let mut acc = 0.0;
                for sy in 0..8 {
                    for sx in 0..8 {
                        let px = x as f32 + (sx as f32 + 0.5) / 8.0 - 0.5 - cx;
                        let py = y as f32 + (sy as f32 + 0.5) / 8.0 - 0.5 - cy;
                        let u = c * px + s * py;
                        let v = -s * px + c * py;
                        acc += if (u > 0.0) == (v > 0.0) { 220.0 } else { 30.0 };
                    }
                }
                data[y * w + x] = acc / 64.0;
            }
        }
        // A lens blurs: without it the box-filtered edge biases any gradient method.
        crate::chessboard::gaussian_blur(
            &Gray {
                width: w,
                height: h,
                data,
            },
            1.0,
        )
    }

    #[test]
    fn refines_a_blurred_synthetic_corner_to_three_hundredths_of_a_pixel() {
        for (cx, cy, ang) in [(23.3, 24.7, 0.3), (20.81, 26.05, -0.6), (24.5, 22.25, 1.1)] {
            let img = corner_image(cx, cy, ang);
            let fine = SubPixParams {
                epsilon_px: 1e-4,
                max_iterations: 100,
                ..SubPixParams::default()
            };
            let q = refine(&img, [cx.round() + 1.0, cy.round() - 1.0], &fine);
            let err = ((q[0] - cx).powi(2) + (q[1] - cy).powi(2)).sqrt();
            assert!(err < 0.03, "({cx},{cy}) → {q:?}, error {err}");
        }
    }

    #[test]
    fn flat_image_returns_the_start() {
        let img = Gray {
            width: 20,
            height: 20,
            data: vec![7.0; 400],
        };
        assert_eq!(
            refine(&img, [10.0, 10.0], &SubPixParams::default()),
            [10.0, 10.0]
        );
    }
}
