//! Colour conversion into the camera's format: RGB → YUV by the BT.601 matrix, full range
//! (JFIF), and RGB rows → YUYV 4:2:2.
//!
//! ```text
//! Y =        0.299    R + 0.587    G + 0.114    B
//! U = 128 − 0.168736 R − 0.331264 G + 0.5      B
//! V = 128 + 0.5      R − 0.418688 G − 0.081312 B
//! ```
//! in 16-bit fixed point with rounding. A YUYV pair's U and V are those of the pair's mean RGB.

/// `(Y, U, V)` of one RGB colour.
pub fn rgb_to_yuv(r: u8, g: u8, b: u8) -> (u8, u8, u8) {
    let (r, g, b) = (r as i32, g as i32, b as i32);
    let y = (19595 * r + 38470 * g + 7471 * b + 32768) >> 16;
    let (u, v) = chroma(r, g, b, 1);
    (y.clamp(0, 255) as u8, u, v)
}

/// U, V of the colour `(r, g, b) / n` (sums of n pixels).
fn chroma(r: i32, g: i32, b: i32, n: i32) -> (u8, u8) {
    let half = 32768 * n;
    let u = ((-11059 * r - 21709 * g + 32768 * b + half).div_euclid(65536 * n)) + 128;
    let v = ((32768 * r - 27439 * g - 5329 * b + half).div_euclid(65536 * n)) + 128;
    (u.clamp(0, 255) as u8, v.clamp(0, 255) as u8)
}

/// Converts a packed RGB8 image of even `width` to packed YUYV.
pub fn rgb_to_yuyv(rgb: &[u8], width: usize, height: usize, out: &mut Vec<u8>) {
    out.clear();
    out.reserve(2 * width * height);
    for row in rgb.chunks_exact(3 * width).take(height) {
        for p in row.chunks_exact(6) {
            let y0 = (19595 * p[0] as i32 + 38470 * p[1] as i32 + 7471 * p[2] as i32 + 32768) >> 16;
            let y1 = (19595 * p[3] as i32 + 38470 * p[4] as i32 + 7471 * p[5] as i32 + 32768) >> 16;
            let (u, v) = chroma(
                p[0] as i32 + p[3] as i32,
                p[1] as i32 + p[4] as i32,
                p[2] as i32 + p[5] as i32,
                2,
            );
            out.extend_from_slice(&[y0.clamp(0, 255) as u8, u, y1.clamp(0, 255) as u8, v]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn greys_have_neutral_chroma_and_primaries_match_bt601() {
        assert_eq!(rgb_to_yuv(0, 0, 0), (0, 128, 128));
        assert_eq!(rgb_to_yuv(255, 255, 255), (255, 128, 128));
        assert_eq!(rgb_to_yuv(128, 128, 128), (128, 128, 128));
        // red: Y = 76.2, U = 84.97, V = 255.5 → clamped
        assert_eq!(rgb_to_yuv(255, 0, 0), (76, 85, 255));
        let mut out = Vec::new();
        rgb_to_yuyv(&[255, 0, 0, 255, 0, 0], 2, 1, &mut out);
        assert_eq!(out, vec![76, 85, 76, 255]);
    }
}
