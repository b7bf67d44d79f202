//! Pictures for the calibration report: an image with its detected corners (green circles, corner
//! 0 larger, the first row joined in yellow so the ordering is visible) and the calibrated
//! model's reprojections (red crosses).
//!
//! Guarantees: drawing clips to the image (no out-of-bounds writes) and every failure is an error
//! naming the file.

use image::{Rgb, RgbImage};
use std::path::Path;

fn put(img: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, c);
    }
}

fn circle(img: &mut RgbImage, p: [f64; 2], r: f64, c: Rgb<u8>) {
    let steps = (8.0 * r).ceil().max(8.0) as usize;
    for k in 0..steps {
        let t = k as f64 * std::f64::consts::TAU / steps as f64;
        put(
            img,
            (p[0] + r * t.cos()).round() as i64,
            (p[1] + r * t.sin()).round() as i64,
            c,
        );
    }
}

fn line(img: &mut RgbImage, a: [f64; 2], b: [f64; 2], c: Rgb<u8>) {
    let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).clamp(1, 10_000);
    for k in 0..=n {
        let t = k as f64 / n as f64;
        put(
            img,
            (a[0] + t * (b[0] - a[0])).round() as i64,
            (a[1] + t * (b[1] - a[1])).round() as i64,
            c,
        );
    }
}

/// Draws detected corners and reprojections over the image at `image_path`, written as PNG to
/// `out`. `cols` is the number of corners per row (for the ordering line).
pub fn draw_view(
    image_path: &Path,
    detected: &[[f64; 2]],
    reprojected: &[[f64; 2]],
    cols: usize,
    out: &Path,
) -> Result<(), String> {
    let mut img = crate::image_file::open(image_path)?.to_rgb8();
    let (green, red, yellow) = (Rgb([0, 220, 0]), Rgb([255, 40, 40]), Rgb([255, 220, 0]));
    for w in detected
        .iter()
        .take(cols.max(1))
        .collect::<Vec<_>>()
        .windows(2)
    {
        line(&mut img, *w[0], *w[1], yellow);
    }
    for (i, p) in detected.iter().enumerate() {
        circle(&mut img, *p, if i == 0 { 6.0 } else { 3.5 }, green);
    }
    for p in reprojected {
        line(&mut img, [p[0] - 3.0, p[1]], [p[0] + 3.0, p[1]], red);
        line(&mut img, [p[0], p[1] - 3.0], [p[0], p[1] + 3.0], red);
    }
    img.save(out)
        .map_err(|e| format!("{}: cannot write picture: {e}", out.display()))
}
