//! Ray casting one camera's image: the background (a generated room, or a real image or video
//! on a backdrop plane) traced once per camera, then per frame the body's parts, nearest first
//! by a depth buffer, shaded by one light; the sensor's gain, noise and the YUYV 4:2:2 packing.
//!
//! Every pixel's ray is the core camera's back-projection of its centre (distortion removed),
//! so what the image shows is what `gesticam_core::camera` projects: a point's pixel in the
//! truth is where the point renders. A part is only traced inside its bounding sphere's image
//! box (with a margin for the distortion), which keeps the cost near the person's area.
//!
//! Guarantees: deterministic (noise from a `Pcg32` seeded per frame and camera); no pixel is
//! left unwritten; colours are clamped to the sensor's 0–255 range, as a sensor clips.

use super::body::{Appearance, Hand, Material, Part, Shape};
use crate::frontend::color::rgb_to_yuyv;
use anyhow::{Result, bail};
use gesticam_core::camera::Camera;
use gesticam_core::math::Vec3;
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

/// One camera's fixed view: its pixels' rays and its background.
pub struct View {
    /// The camera (world → camera) the frames are rendered with.
    pub camera: Camera,
    /// Width, height.
    pub size: (usize, usize),
    /// Unit ray direction per pixel, camera coordinates.
    rays: Vec<Vec3>,
    /// The background's colour per pixel, linear RGB in [0, 1].
    pub background: Vec<[f32; 3]>,
    /// For a video backdrop: the backdrop texel each pixel sees, `u32::MAX` where the ray
    /// misses it.
    pub backdrop: Vec<u32>,
}

impl View {
    /// The rays of every pixel of `camera`; errors when more than 0.5 % of the pixels cannot be
    /// undistorted (a distortion model not invertible over the image).
    pub fn new(camera: Camera) -> Result<View> {
        let k = camera.intrinsics();
        let (w, h) = (k.width as usize, k.height as usize);
        let mut rays = Vec::with_capacity(w * h);
        let mut failed = 0usize;
        for v in 0..h {
            for u in 0..w {
                let (x, y) = match camera.pixel_to_normalized(u as f32, v as f32) {
                    Ok(p) => p,
                    Err(_) => {
                        failed += 1;
                        k.from_pixel(u as f32, v as f32)
                    }
                };
                rays.push(
                    Vec3::new(x, y, 1.0)
                        .normalized()
                        .unwrap_or(Vec3::new(0.0, 0.0, 1.0)),
                );
            }
        }
        if failed * 200 > w * h {
            bail!(
                "the rig's distortion cannot be inverted at {failed} of {} pixels of a {w}x{h} image",
                w * h
            );
        }
        Ok(View {
            camera,
            size: (w, h),
            rays,
            background: vec![[0.0; 3]; w * h],
            backdrop: Vec::new(),
        })
    }

    /// The world ray (origin, unit direction) of pixel `i`.
    pub fn world_ray(&self, i: usize) -> (Vec3, Vec3) {
        let r = self.camera.extrinsics().rotation;
        (self.camera.centre_mm(), r.transpose_mul_vec(self.rays[i]))
    }
}

/// Where the ray `o + t·d` (|d| = 1) first enters a shape: `t` and the outward unit normal.
fn hit(shape: &Shape, o: Vec3, d: Vec3) -> Option<(f32, Vec3)> {
    match *shape {
        Shape::Capsule { a, b, radius } => capsule(o, d, a, b, radius),
        Shape::Ellipsoid { c, axes, radii } => {
            // into the unit sphere's space
            let oc = o.sub(c);
            let lo = Vec3::new(
                oc.dot(axes[0]) / radii[0],
                oc.dot(axes[1]) / radii[1],
                oc.dot(axes[2]) / radii[2],
            );
            let ld = Vec3::new(
                d.dot(axes[0]) / radii[0],
                d.dot(axes[1]) / radii[1],
                d.dot(axes[2]) / radii[2],
            );
            let (qa, qb, qc) = (ld.dot(ld), lo.dot(ld), lo.dot(lo) - 1.0);
            let disc = qb * qb - qa * qc;
            if disc < 0.0 {
                return None;
            }
            let t = (-qb - disc.sqrt()) / qa;
            if t <= 0.0 {
                return None;
            }
            let p = lo.add(ld.scale(t));
            let n = axes[0]
                .scale(p.x / radii[0])
                .add(axes[1].scale(p.y / radii[1]))
                .add(axes[2].scale(p.z / radii[2]))
                .normalized()?;
            Some((t, n))
        }
    }
}

/// Ray–capsule intersection (the capsule: points within `r` of the segment `a`–`b`).
fn capsule(o: Vec3, d: Vec3, a: Vec3, b: Vec3, r: f32) -> Option<(f32, Vec3)> {
    let ba = b.sub(a);
    let oa = o.sub(a);
    let baba = ba.dot(ba);
    let bard = ba.dot(d);
    let baoa = ba.dot(oa);
    let rdoa = d.dot(oa);
    let oaoa = oa.dot(oa);
    let qa = baba - bard * bard;
    let qb = baba * rdoa - baoa * bard;
    let qc = baba * oaoa - baoa * baoa - r * r * baba;
    let h = qb * qb - qa * qc;
    if h >= 0.0 && qa > 1e-9 {
        let t = (-qb - h.sqrt()) / qa;
        let y = baoa + t * bard;
        if y > 0.0 && y < baba && t > 0.0 {
            let p = o.add(d.scale(t));
            let axis = a.add(ba.scale(y / baba));
            return Some((t, p.sub(axis).scale(1.0 / r)));
        }
    }
    // the end caps
    let mut best: Option<(f32, Vec3)> = None;
    for c in [a, b] {
        let oc = o.sub(c);
        let bq = d.dot(oc);
        let cq = oc.dot(oc) - r * r;
        let hq = bq * bq - cq;
        if hq >= 0.0 {
            let t = -bq - hq.sqrt();
            if t > 0.0 && best.is_none_or(|(bt, _)| t < bt) {
                let n = o.add(d.scale(t)).sub(c).scale(1.0 / r);
                best = Some((t, n));
            }
        }
    }
    best
}

/// What one rendered frame of one camera holds besides its image.
pub struct Layers {
    /// Linear RGB per pixel (before gain and noise).
    pub rgb: Vec<[f32; 3]>,
    /// Depth along the ray per pixel (`f32::INFINITY` for background), mm.
    pub depth: Vec<f32>,
    /// Per pixel what it shows: one of the `LABEL_*` values.
    pub label: Vec<u8>,
}

/// [`Layers::label`]: the background.
pub const LABEL_BACKGROUND: u8 = 0;
/// [`Layers::label`]: skin of the neck and bare arms.
pub const LABEL_SKIN: u8 = 1;
/// [`Layers::label`]: the face's skin.
pub const LABEL_FACE: u8 = 2;
/// [`Layers::label`]: the left hand.
pub const LABEL_HAND_LEFT: u8 = 3;
/// [`Layers::label`]: the right hand.
pub const LABEL_HAND_RIGHT: u8 = 4;
/// [`Layers::label`]: clothes and hair.
pub const LABEL_BODY: u8 = 5;

/// The light: a direction towards it (from above, in front) and the ambient share.
const LIGHT: [f32; 3] = [0.25, -0.8, -0.55];
const AMBIENT: f32 = 0.7;

fn shade(n: Vec3) -> f32 {
    let l = Vec3::new(LIGHT[0], LIGHT[1], LIGHT[2])
        .normalized()
        .unwrap_or(Vec3::new(0.0, -1.0, 0.0));
    AMBIENT + (1.0 - AMBIENT) * n.dot(l).max(0.0)
}

/// Renders `parts` over `background` into `out`.
pub fn render(
    view: &View,
    background: &[[f32; 3]],
    parts: &[Part],
    look: &Appearance,
    out: &mut Layers,
) {
    let (w, h) = view.size;
    out.rgb.clear();
    out.rgb.extend_from_slice(background);
    out.depth.clear();
    out.depth.resize(w * h, f32::INFINITY);
    out.label.clear();
    out.label.resize(w * h, LABEL_BACKGROUND);
    let cam = &view.camera;
    let rot = cam.extrinsics().rotation;
    let k = cam.intrinsics();
    let f = k.fx.max(k.fy);
    for part in parts {
        let (c, radius) = part.shape.bounds();
        let cc = cam.to_camera(c);
        // the image box of the bounding sphere (whole image when the camera is inside it)
        let (u0, u1, v0, v1) = if cc.z - radius > 10.0 {
            let Ok([u, v]) = cam.project(c) else {
                continue;
            };
            let r = 1.3 * f * radius / (cc.z - radius) + 3.0;
            (u - r, u + r, v - r, v + r)
        } else if cc.z + radius <= 0.0 {
            continue;
        } else {
            (0.0, w as f32, 0.0, h as f32)
        };
        let clip = |lo: f32, hi: f32, n: usize| -> (usize, usize) {
            (
                lo.max(0.0).floor() as usize,
                (hi.ceil().max(0.0) as usize).min(n),
            )
        };
        let ((ua, ub), (va, vb)) = (clip(u0, u1, w), clip(v0, v1, h));
        if ua >= ub || va >= vb {
            continue;
        }
        // the shape in camera coordinates (the rays start at the origin)
        let local = match part.shape {
            Shape::Capsule { a, b, radius } => Shape::Capsule {
                a: cam.to_camera(a),
                b: cam.to_camera(b),
                radius,
            },
            Shape::Ellipsoid { c, axes, radii } => Shape::Ellipsoid {
                c: cam.to_camera(c),
                axes: axes.map(|a| rot.mul_vec(a)),
                radii,
            },
        };
        for v in va..vb {
            for u in ua..ub {
                let i = v * w + u;
                let d = view.rays[i];
                let Some((t, n_cam)) = hit(&local, Vec3::ZERO, d) else {
                    continue;
                };
                if t >= out.depth[i] {
                    continue;
                }
                out.depth[i] = t;
                let n = rot.transpose_mul_vec(n_cam);
                let (base, label) = match part.material {
                    Material::Skin => (
                        look.skin,
                        match part.hand {
                            Hand::Left => LABEL_HAND_LEFT,
                            Hand::Right => LABEL_HAND_RIGHT,
                            Hand::No => LABEL_SKIN,
                        },
                    ),
                    Material::Shirt => (look.shirt, LABEL_BODY),
                    Material::Trousers => (look.trousers, LABEL_BODY),
                    Material::Shoes => (look.shoes, LABEL_BODY),
                    Material::Head => match part.shape {
                        // hair on the top and the back: by the hit point's place on the head
                        Shape::Ellipsoid { c, axes, radii } => {
                            let p = cam.centre_mm().add(rot.transpose_mul_vec(d).scale(t));
                            let q = p.sub(c);
                            let (up, fwd) = (q.dot(axes[1]) / radii[1], q.dot(axes[2]) / radii[2]);
                            if up > 0.35 || fwd < -0.25 {
                                (look.hair, LABEL_BODY)
                            } else {
                                (look.skin, LABEL_FACE)
                            }
                        }
                        Shape::Capsule { .. } => (look.skin, LABEL_FACE),
                    },
                };
                let s = shade(n);
                out.rgb[i] = base.map(|x| x * s);
                out.label[i] = label;
            }
        }
    }
}

/// A table of 4096 standard-normal values, the same on every run (a seeded Box–Muller).
pub fn noise_table() -> Vec<f32> {
    let mut rng = Pcg32::seed_from_u64(0x006e_6f69_7365);
    (0..4096)
        .map(|_| gesticam_core::particles::standard_normal(&mut rng))
        .collect()
}

/// One exposure of the sensor.
#[derive(Clone, Copy, Debug)]
pub struct Exposure {
    /// Brightness factor (illumination and the camera's exposure).
    pub gain: f32,
    /// Noise on Y, grey levels (half of it on U and V).
    pub sigma: f32,
    /// Seed of the noise.
    pub seed: u64,
}

/// The sensor: `rgb` times the gain, clipped to 0–255, packed to YUYV, then Gaussian noise of
/// `sigma` grey levels on Y and `sigma / 2` on U and V (from the exposure's seed and `table`,
/// [`noise_table`]), clipped again.
pub fn sensor(
    rgb: &[[f32; 3]],
    size: (usize, usize),
    e: Exposure,
    table: &[f32],
    scratch: &mut Vec<u8>,
    out: &mut Vec<u8>,
) {
    let Exposure { gain, sigma, seed } = e;
    scratch.clear();
    scratch.extend(
        rgb.iter()
            .flat_map(|c| c.map(|x| (x * gain * 255.0 + 0.5).clamp(0.0, 255.0) as u8)),
    );
    rgb_to_yuyv(scratch, size.0, size.1, out);
    if sigma <= 0.0 {
        return;
    }
    let mut rng = Pcg32::seed_from_u64(seed);
    let mask = table.len() - 1;
    let mut bits = 0u32;
    for (k, b) in out.iter_mut().enumerate() {
        if k % 2 == 0 {
            bits = rng.next_u32();
        }
        let n = table[(bits >> (16 * (k % 2))) as usize & mask];
        let s = if k % 2 == 0 { sigma } else { 0.5 * sigma };
        *b = (f32::from(*b) + s * n + 0.5).clamp(0.0, 255.0) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_hit_capsules_and_ellipsoids_where_they_are() {
        let o = Vec3::ZERO;
        let d = Vec3::new(0.0, 0.0, 1.0);
        // a capsule across the ray at z = 1000, radius 50: entered at 950
        let (t, n) = capsule(
            o,
            d,
            Vec3::new(-100.0, 0.0, 1000.0),
            Vec3::new(100.0, 0.0, 1000.0),
            50.0,
        )
        .unwrap();
        assert!(
            (t - 950.0).abs() < 1e-2 && (n.z + 1.0).abs() < 1e-4,
            "{t} {n:?}"
        );
        // along its axis: the end cap
        let (t, _) = capsule(
            o,
            d,
            Vec3::new(0.0, 0.0, 1000.0),
            Vec3::new(0.0, 0.0, 1200.0),
            30.0,
        )
        .unwrap();
        assert!((t - 970.0).abs() < 1e-2, "{t}");
        assert!(
            capsule(
                o,
                d,
                Vec3::new(200.0, 0.0, 900.0),
                Vec3::new(200.0, 0.0, 1100.0),
                50.0
            )
            .is_none()
        );
        let e = Shape::Ellipsoid {
            c: Vec3::new(0.0, 0.0, 2000.0),
            axes: [
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
            ],
            radii: [50.0, 80.0, 100.0],
        };
        let (t, n) = hit(&e, o, d).unwrap();
        assert!((t - 1900.0).abs() < 1e-2 && (n.z + 1.0).abs() < 1e-4);
        assert!(hit(&e, Vec3::new(60.0, 0.0, 0.0), d).is_none());
    }

    #[test]
    fn the_sensor_adds_noise_of_the_asked_spread() {
        let table = noise_table();
        let (w, h) = (64, 64);
        let grey = vec![[0.5f32; 3]; w * h];
        let (mut s, mut out) = (Vec::new(), Vec::new());
        let e = |sigma| Exposure {
            gain: 1.0,
            sigma,
            seed: 1,
        };
        sensor(&grey, (w, h), e(0.0), &table, &mut s, &mut out);
        assert!(out.iter().step_by(2).all(|&y| y == 128));
        sensor(&grey, (w, h), e(4.0), &table, &mut s, &mut out);
        let ys: Vec<f32> = out.iter().step_by(2).map(|&y| f32::from(y)).collect();
        let m = ys.iter().sum::<f32>() / ys.len() as f32;
        let sd = (ys.iter().map(|y| (y - m).powi(2)).sum::<f32>() / ys.len() as f32).sqrt();
        assert!(
            (m - 128.0).abs() < 0.3 && (sd - 4.0).abs() < 0.3,
            "{m} {sd}"
        );
        let mut again = Vec::new();
        sensor(&grey, (w, h), e(4.0), &table, &mut s, &mut again);
        assert_eq!(out, again);
    }
}
