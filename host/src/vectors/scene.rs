//! A small synthetic scene for test vectors and tests: a textured, noisy background and, from
//! `person_from` on, a person — a dark torso, a skin-coloured head and two skin-coloured hands
//! that sweep towards each other and cross. Deterministic for a seed; any even size.

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

/// Chroma of the synthetic skin (typical of the UCI table's skin rows).
pub const SKIN_UV: (u8, u8) = (108, 158);

/// One rendered frame.
pub struct SceneFrame {
    /// Packed YUYV.
    pub yuyv: Vec<u8>,
    /// 255 where the person is.
    pub person: Vec<u8>,
    /// 255 where the person's skin is.
    pub skin: Vec<u8>,
}

/// Renders frame `t` of the scene at `width`x`height`; noise from `seed` and `t`.
pub fn render(width: u16, height: u16, t: u32, person_from: u32, seed: u64) -> SceneFrame {
    let (w, h) = (width as usize, height as usize);
    let mut rng = Pcg32::seed_from_u64(seed ^ (t as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let mut yuyv = vec![0u8; 2 * w * h];
    let mut person = vec![0u8; w * h];
    let mut skin = vec![0u8; w * h];
    let s = width as f32 / 160.0;
    let present = t >= person_from;
    let k = t.saturating_sub(person_from) as f32;
    let head = (0.5 * w as f32, 0.25 * h as f32, 9.0 * s);
    let torso = (0.5 * w as f32, 0.62 * h as f32, 18.0 * s, 28.0 * s);
    let hand_a = ((0.2 + 0.05 * k) * w as f32, 0.55 * h as f32, 5.0 * s);
    let hand_b = ((0.8 - 0.05 * k) * w as f32, 0.58 * h as f32, 5.0 * s);
    let inside =
        |x: f32, y: f32, c: (f32, f32, f32)| (x - c.0).powi(2) + (y - c.1).powi(2) <= c.2 * c.2;
    for y in 0..h {
        for x in (0..w).step_by(2) {
            let mut px = [(0u8, 128u8, 128u8); 2];
            for (j, p) in px.iter_mut().enumerate() {
                let (xf, yf) = ((x + j) as f32, y as f32);
                // background: gradient plus a checker texture plus noise
                let tex = if ((x + j) / 8 + y / 8) % 2 == 0 {
                    12
                } else {
                    0
                };
                let noise = (rng.next_u32() % 7) as i32 - 3;
                let luma = (60 + (x + j) * 100 / w + y * 40 / h + tex) as i32 + noise;
                *p = (luma.clamp(0, 255) as u8, 125, 131);
                if present {
                    let i = y * w + x + j;
                    let is_skin =
                        inside(xf, yf, head) || inside(xf, yf, hand_a) || inside(xf, yf, hand_b);
                    let in_torso = ((xf - torso.0) / torso.2).abs() <= 1.0
                        && ((yf - torso.1) / torso.3).abs() <= 1.0;
                    if is_skin {
                        *p = ((170 + noise).clamp(0, 255) as u8, SKIN_UV.0, SKIN_UV.1);
                        skin[i] = 255;
                        person[i] = 255;
                    } else if in_torso {
                        *p = ((40 + noise).clamp(0, 255) as u8, 140, 120);
                        person[i] = 255;
                    }
                }
            }
            let i = 2 * (y * w + x);
            let u = ((px[0].1 as u16 + px[1].1 as u16) / 2) as u8;
            let v = ((px[0].2 as u16 + px[1].2 as u16) / 2) as u8;
            yuyv[i..i + 4].copy_from_slice(&[px[0].0, u, px[1].0, v]);
        }
    }
    SceneFrame { yuyv, person, skin }
}
