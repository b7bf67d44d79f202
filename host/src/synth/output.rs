//! What a scene writes: Y4M video (planar 4:2:2, which is YUYV's samples reordered), one JSON
//! object of truth per frame, and the pictures (side-by-side frames with the true skeleton
//! drawn over them, and a contact sheet per sequence).

use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// A Y4M writer of 4:2:2 frames given as packed YUYV.
pub struct Y4mWriter {
    out: std::io::BufWriter<std::fs::File>,
    size: (usize, usize),
    planes: Vec<u8>,
}

impl Y4mWriter {
    /// Creates `path` with a header for `width × height` at 30 frames per second.
    pub fn create(path: &Path, width: usize, height: usize) -> Result<Y4mWriter> {
        let f = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, f);
        writeln!(out, "YUV4MPEG2 W{width} H{height} F30:1 Ip A1:1 C422")
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(Y4mWriter {
            out,
            size: (width, height),
            planes: Vec::with_capacity(2 * width * height),
        })
    }

    /// Appends one packed YUYV frame.
    pub fn frame(&mut self, yuyv: &[u8]) -> Result<()> {
        let (w, h) = self.size;
        self.planes.clear();
        self.planes.extend(yuyv.iter().step_by(2));
        self.planes.extend(yuyv.iter().skip(1).step_by(4));
        self.planes.extend(yuyv.iter().skip(3).step_by(4));
        debug_assert_eq!(self.planes.len(), 2 * w * h);
        self.out.write_all(b"FRAME\n")?;
        self.out.write_all(&self.planes)?;
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(mut self) -> Result<()> {
        self.out.flush()?;
        Ok(())
    }
}

/// The nine truth joints, in the order of [`JOINT_NAMES`].
pub const TRUTH_JOINTS: usize = 9;
/// Their names in the truth files.
pub const JOINT_NAMES: [&str; TRUTH_JOINTS] = [
    "head",
    "shoulder_left",
    "shoulder_right",
    "elbow_left",
    "elbow_right",
    "wrist_left",
    "wrist_right",
    "hand_left",
    "hand_right",
];

/// Left and right of one quantity.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct Sides<T> {
    /// The left arm's (or camera's).
    pub left: T,
    /// The right arm's (or camera's).
    pub right: T,
}

/// One line of `NAME.truth.jsonl`.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct TruthFrame {
    /// Frame index.
    pub frame: usize,
    /// True when the cameras delivered no new image (the frame repeated or black).
    pub dropped: bool,
    /// The joints in the rig's world frame, mm (`None`: nobody in view).
    pub joints_mm: Option<BTreeMap<String, [f32; 3]>>,
    /// Each joint's pixel in each camera (through the written rig; a joint behind a camera is
    /// left out).
    pub pixels: Option<Sides<BTreeMap<String, [f32; 2]>>>,
    /// The 4 DH angles of each arm (`gesticam_core::kinematics`), in the arm base frames of the
    /// truth yaw (`gesticam_core::body`).
    pub angles_rad: Option<Sides<Option<[f32; 4]>>>,
    /// Each arm's swivel angle.
    pub swivel_rad: Option<Sides<Option<f32>>>,
    /// The body yaw of the shoulder line (0 = facing the cameras).
    pub yaw_rad: Option<f32>,
    /// What each camera shows of the skin a tracker looks for: per region (`head`: the face,
    /// `hand_left`, `hand_right`) its pixels, then the centroid `[u, v]` of those pixels
    /// (`[0, NaN, NaN]` when none show: written as `null`s).
    pub skin_regions: Option<Sides<BTreeMap<String, SkinRegion>>>,
    /// The gesture tagged at this frame, if any (`G1`…`G12`, `pointing`, `hello`,
    /// `attention`).
    pub tag: Option<String>,
}

/// The visible skin of one region in one camera.
#[derive(Clone, Copy, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct SkinRegion {
    /// Pixels showing it.
    pub pixels: u32,
    /// Their centroid `[u, v]` (absent when `pixels` is 0).
    pub centroid: Option<[f32; 2]>,
}

/// The regions of [`TruthFrame::skin_regions`].
pub const SKIN_REGIONS: [&str; 3] = ["head", "hand_left", "hand_right"];

/// The skin regions of a label map (`LABEL_FACE`, `LABEL_HAND_LEFT`, `LABEL_HAND_RIGHT` of
/// `synth::render`).
pub fn skin_regions(label: &[u8], width: usize) -> BTreeMap<String, SkinRegion> {
    use super::render::{LABEL_FACE, LABEL_HAND_LEFT, LABEL_HAND_RIGHT};
    let mut acc = [(0u32, 0f64, 0f64); 3];
    for (i, &l) in label.iter().enumerate() {
        let k = match l {
            LABEL_FACE => 0,
            LABEL_HAND_LEFT => 1,
            LABEL_HAND_RIGHT => 2,
            _ => continue,
        };
        acc[k].0 += 1;
        acc[k].1 += (i % width) as f64;
        acc[k].2 += (i / width) as f64;
    }
    SKIN_REGIONS
        .iter()
        .zip(acc)
        .map(|(name, (n, sx, sy))| {
            (
                name.to_string(),
                SkinRegion {
                    pixels: n,
                    centroid: (n > 0)
                        .then(|| [(sx / f64::from(n)) as f32, (sy / f64::from(n)) as f32]),
                },
            )
        })
        .collect()
}

/// Draws a line of `color` between two points of an RGB image, clipped.
pub fn line(img: &mut image::RgbImage, a: [f32; 2], b: [f32; 2], color: [u8; 3]) {
    let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).clamp(1, 4000);
    for k in 0..=n {
        let t = k as f32 / n as f32;
        let (x, y) = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, image::Rgb(color));
        }
    }
}

/// A packed YUYV frame as an RGB image (BT.601 full range, the inverse of the sensor's
/// conversion).
pub fn yuyv_to_rgb(yuyv: &[u8], width: usize, height: usize) -> image::RgbImage {
    let mut img = image::RgbImage::new(width as u32, height as u32);
    for (i, q) in yuyv.chunks_exact(4).enumerate() {
        let (u, v) = (f32::from(q[1]) - 128.0, f32::from(q[3]) - 128.0);
        for (k, &y) in [q[0], q[2]].iter().enumerate() {
            let y = f32::from(y);
            let rgb = [
                y + 1.402 * v,
                y - 0.344_136 * u - 0.714_136 * v,
                y + 1.772 * u,
            ]
            .map(|c| c.clamp(0.0, 255.0) as u8);
            let p = 2 * i + k;
            img.put_pixel((p % width) as u32, (p / width) as u32, image::Rgb(rgb));
        }
    }
    img
}

/// The bones drawn over a frame, as joint index pairs of [`JOINT_NAMES`].
pub const BONES: [(usize, usize); 7] = [(1, 2), (1, 3), (3, 5), (5, 7), (2, 4), (4, 6), (6, 8)];

/// The left and right frames side by side with the true skeleton of `truth` drawn on each.
pub fn side_by_side(
    left: &[u8],
    right: &[u8],
    size: (usize, usize),
    truth: &TruthFrame,
) -> image::RgbImage {
    let (w, h) = size;
    let mut img = image::RgbImage::new(2 * w as u32, h as u32);
    for (k, frame) in [left, right].into_iter().enumerate() {
        let mut one = yuyv_to_rgb(frame, w, h);
        if let Some(px) = &truth.pixels {
            let m = if k == 0 { &px.left } else { &px.right };
            let at = |j: usize| m.get(JOINT_NAMES[j]).copied();
            for (a, b) in BONES {
                if let (Some(p), Some(q)) = (at(a), at(b)) {
                    line(&mut one, p, q, [255, 40, 40]);
                }
            }
            if let Some(hd) = at(0) {
                for (dx, dy) in [(-3.0, 0.0), (3.0, 0.0), (0.0, -3.0), (0.0, 3.0)] {
                    line(&mut one, hd, [hd[0] + dx, hd[1] + dy], [40, 255, 40]);
                }
            }
        }
        image::imageops::replace(&mut img, &one, (k * w) as i64, 0);
    }
    img
}

/// A contact sheet: `tiles` (side-by-side frames) scaled to half size on a grid 3 wide.
pub fn contact_sheet(tiles: &[image::RgbImage]) -> Option<image::RgbImage> {
    let first = tiles.first()?;
    let (tw, th) = (first.width() / 2, first.height() / 2);
    let cols = 3u32;
    let rows = (tiles.len() as u32).div_ceil(cols);
    let mut sheet = image::RgbImage::from_pixel(cols * tw, rows * th, image::Rgb([255, 255, 255]));
    for (k, t) in tiles.iter().enumerate() {
        let small = image::imageops::resize(t, tw, th, image::imageops::FilterType::Triangle);
        let (c, r) = (k as u32 % cols, k as u32 / cols);
        image::imageops::replace(&mut sheet, &small, i64::from(c * tw), i64::from(r * th));
    }
    Some(sheet)
}
