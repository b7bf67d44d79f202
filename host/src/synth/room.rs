//! Backgrounds: a generated room (a plank floor, papered walls with pictures and a door, a
//! ceiling) or a real image or video on a backdrop plane, traced through one camera's pixels.
//!
//! Both are geometry in the world, so the two cameras see them with the right disparity. The
//! room's walls stand 2.8 m to each side of the left camera and 5.5 m ahead, the ceiling 2.7 m
//! above the floor; its textures are drawn from the scene's seed.

use super::render::View;
use crate::frontend::frames::{image_files, load_image_rgb};
use anyhow::Result;
use gesticam_core::math::Vec3;
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use std::path::Path;

/// The generated room of one scene.
pub struct Room {
    floor_y: f32,
    seed: u64,
    /// Pictures on the back wall: x range, y range, colour.
    pictures: Vec<([f32; 2], [f32; 2], [f32; 3])>,
    wall: [f32; 3],
    floor: [f32; 3],
}

fn hash(a: i64, b: i64, seed: u64) -> f32 {
    let mut x = (a as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (b as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
        ^ seed;
    x ^= x >> 31;
    x = x.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x ^= x >> 29;
    (x >> 40) as f32 / 16_777_216.0
}

/// Smooth value noise in [0, 1] at `(u, v)` with cells of `cell` mm.
fn value_noise(u: f32, v: f32, cell: f32, seed: u64) -> f32 {
    let (x, y) = (u / cell, v / cell);
    let (xi, yi) = (x.floor() as i64, y.floor() as i64);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let a = hash(xi, yi, seed) * (1.0 - sx) + hash(xi + 1, yi, seed) * sx;
    let b = hash(xi, yi + 1, seed) * (1.0 - sx) + hash(xi + 1, yi + 1, seed) * sx;
    a * (1.0 - sy) + b * sy
}

impl Room {
    /// A room for a floor at world `y = floor_y` (mm), textures from `seed`.
    pub fn new(floor_y: f32, seed: u64) -> Room {
        let mut rng = Pcg32::seed_from_u64(seed ^ 0x726f_6f6d);
        let mut u = || (rng.next_u32() >> 8) as f32 / 16_777_216.0;
        let wall = [0.55 + 0.3 * u(), 0.55 + 0.3 * u(), 0.5 + 0.3 * u()];
        let floor = [0.35 + 0.15 * u(), 0.3 + 0.12 * u(), 0.25 + 0.1 * u()];
        let mut pictures = Vec::new();
        for _ in 0..4 {
            let x0 = -2400.0 + 4000.0 * u();
            let y0 = floor_y - 2200.0 + 700.0 * u();
            let (w, h) = (300.0 + 700.0 * u(), 250.0 + 500.0 * u());
            pictures.push((
                [x0, x0 + w],
                [y0, y0 + h],
                [0.1 + 0.8 * u(), 0.1 + 0.8 * u(), 0.1 + 0.8 * u()],
            ));
        }
        // a door on the right wall is drawn from the floor up
        Room {
            floor_y,
            seed,
            pictures,
            wall,
            floor,
        }
    }

    /// The colour the world ray `o + t·d` sees first.
    pub fn trace(&self, o: Vec3, d: Vec3) -> [f32; 3] {
        const SIDE: f32 = 2800.0;
        const BACK: f32 = 5500.0;
        let ceiling = self.floor_y - 2700.0;
        let mut best = (f32::INFINITY, 0u8);
        let mut try_plane = |t: f32, id: u8| {
            if t > 0.0 && t < best.0 {
                best = (t, id);
            }
        };
        if d.y > 1e-6 {
            try_plane((self.floor_y - o.y) / d.y, 0);
        }
        if d.y < -1e-6 {
            try_plane((ceiling - o.y) / d.y, 1);
        }
        if d.z > 1e-6 {
            try_plane((BACK - o.z) / d.z, 2);
        }
        if d.x > 1e-6 {
            try_plane((SIDE - o.x) / d.x, 3);
        }
        if d.x < -1e-6 {
            try_plane((-SIDE - o.x) / d.x, 4);
        }
        if !best.0.is_finite() {
            return [0.2, 0.2, 0.2];
        }
        let p = o.add(d.scale(best.0));
        let paper = |a: f32, b: f32| -> [f32; 3] {
            let n = 0.85 + 0.15 * value_noise(a, b, 400.0, self.seed);
            let fine = 0.96 + 0.04 * value_noise(a, b, 40.0, self.seed ^ 7);
            self.wall.map(|c| c * n * fine)
        };
        match best.1 {
            0 => {
                // planks 150 mm wide along z, each its own shade, with a faint grain
                let plank = (p.x / 150.0).floor() as i64;
                let k = 0.8 + 0.35 * hash(plank, (p.z / 1200.0).floor() as i64, self.seed);
                let grain = 0.93 + 0.07 * value_noise(p.x * 4.0, p.z * 0.3, 80.0, self.seed ^ 3);
                let seam = if (p.x / 150.0).fract().abs() < 0.03 {
                    0.6
                } else {
                    1.0
                };
                self.floor.map(|c| c * k * grain * seam)
            }
            1 => [0.85, 0.85, 0.83],
            2 => {
                for (xr, yr, c) in &self.pictures {
                    if (xr[0]..xr[1]).contains(&p.x) && (yr[0]..yr[1]).contains(&p.y) {
                        let frame = (p.x - xr[0])
                            .min(xr[1] - p.x)
                            .min(p.y - yr[0])
                            .min(yr[1] - p.y)
                            < 25.0;
                        return if frame {
                            [0.15, 0.12, 0.1]
                        } else {
                            c.map(|v| {
                                v * (0.8 + 0.2 * value_noise(p.x, p.y, 120.0, self.seed ^ 11))
                            })
                        };
                    }
                }
                if p.y > self.floor_y - 100.0 {
                    return [0.9, 0.9, 0.88]; // skirting board
                }
                paper(p.x, p.y)
            }
            3 => {
                // a door in the right wall, 1.2–2.1 m ahead
                if (1200.0..2100.0).contains(&p.z) && p.y > self.floor_y - 2050.0 {
                    let k = 0.9 + 0.1 * value_noise(p.z, p.y, 300.0, self.seed ^ 5);
                    [0.42 * k, 0.3 * k, 0.2 * k]
                } else {
                    paper(p.z, p.y)
                }
            }
            _ => paper(p.z + 10_000.0, p.y),
        }
    }
}

/// Fills `view.background` with the room.
pub fn trace_room(view: &mut View, room: &Room) {
    let n = view.size.0 * view.size.1;
    let bg: Vec<[f32; 3]> = (0..n)
        .map(|i| {
            let (o, d) = view.world_ray(i);
            room.trace(o, d)
        })
        .collect();
    view.background = bg;
}

/// A real image or video on a plane facing the cameras.
pub struct Backdrop {
    /// Frames, RGB in [0, 1], each `width × height`.
    pub frames: Vec<Vec<[f32; 3]>>,
    /// Texture width, height.
    pub size: (usize, usize),
    /// Distance of the plane ahead of the left camera, mm.
    pub distance_mm: f32,
    /// Width of the plane, mm.
    pub width_mm: f32,
}

impl Backdrop {
    /// Reads an image file or every image of a folder (any size; RGB).
    pub fn load(path: &Path, distance_mm: f32, width_mm: f32) -> Result<Backdrop> {
        let files = if path.is_dir() {
            image_files(path)?
        } else {
            vec![path.to_path_buf()]
        };
        let mut frames = Vec::new();
        let mut size = (0, 0);
        for f in &files {
            let img = load_image_rgb(f)?;
            let s = (img.width() as usize, img.height() as usize);
            if frames.is_empty() {
                size = s;
            } else if s != size {
                anyhow::bail!(
                    "{}: {}x{}, the background's first frame is {}x{}",
                    f.display(),
                    s.0,
                    s.1,
                    size.0,
                    size.1
                );
            }
            frames.push(
                img.pixels()
                    .map(|p| p.0.map(|c| f32::from(c) / 255.0))
                    .collect(),
            );
        }
        if frames.is_empty() {
            anyhow::bail!("{}: no background image", path.display());
        }
        Ok(Backdrop {
            frames,
            size,
            distance_mm,
            width_mm,
        })
    }

    /// Fills `view.backdrop` with the texel each pixel sees (the plane `z = distance_mm`,
    /// centred on the left camera's axis; its bottom on the floor at `floor_y`) and
    /// `view.background` with a dark surround for pixels that miss it.
    pub fn map(&self, view: &mut View, floor_y: f32) {
        let n = view.size.0 * view.size.1;
        let height_mm = self.width_mm * self.size.1 as f32 / self.size.0 as f32;
        let top = floor_y - height_mm;
        view.backdrop = (0..n)
            .map(|i| {
                let (o, d) = view.world_ray(i);
                if d.z <= 1e-6 {
                    return u32::MAX;
                }
                let t = (self.distance_mm - o.z) / d.z;
                let p = o.add(d.scale(t));
                let u = (p.x + 0.5 * self.width_mm) / self.width_mm;
                let v = (p.y - top) / height_mm;
                if !(0.0..1.0).contains(&u) || !(0.0..1.0).contains(&v) {
                    return u32::MAX;
                }
                let (x, y) = (
                    (u * self.size.0 as f32) as usize,
                    (v * self.size.1 as f32) as usize,
                );
                (y * self.size.0 + x) as u32
            })
            .collect();
        view.background = vec![[0.12, 0.12, 0.12]; n];
    }

    /// The background of frame `t` (the video looped) as `view` sees it.
    pub fn frame(&self, view: &View, t: usize, out: &mut Vec<[f32; 3]>) {
        let tex = &self.frames[t % self.frames.len()];
        out.clear();
        out.extend(
            view.backdrop
                .iter()
                .zip(&view.background)
                .map(|(&k, &b)| if k == u32::MAX { b } else { tex[k as usize] }),
        );
    }
}
