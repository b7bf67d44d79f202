//! Chessboard inner-corner detection on photographs.
//!
//! Pipeline, each step a function below:
//! 1. Gaussian blur (σ = [`DetectParams::blur_sigma_px`]) and the Hessian of the blurred image;
//!    the saddle response `S = Ixy² − Ixx·Iyy` is positive only at X-junctions (an edge has a
//!    rank-one Hessian, `S = 0`; a blob has `S < 0`).
//! 2. Candidates: local maxima of `S` above [`DetectParams::min_response_rel`] × the image's
//!    largest response, kept only when a ring of radius [`DetectParams::ring_radius_px`] around
//!    them reads dark/bright/dark/bright with opposite samples alike (a true X-junction).
//! 3. Grid growth: from a seed, its four neighbours along the two edge directions (closed form from
//!    the Hessian's eigen-decomposition), then every further lattice node predicted from its found
//!    neighbours (quadratic extrapolation along rows and columns, parallelogram completion) and
//!    matched to the nearest unused candidate within [`DetectParams::match_radius_rel`] of the
//!    local spacing.
//! 4. Ordering: a grid of exactly the pattern's size is ordered row by row, `pattern.cols` corners
//!    per row; the column axis × row axis is right-handed in the image (the board is seen from its
//!    printed side), and — when `cols + rows` is odd, so the board is not 180°-symmetric — corner 0
//!    is the one whose square towards the board's inside is dark. The same physical corner is thus
//!    corner 0 in every view of either camera. (For a 180°-symmetric board corner 0 is the one
//!    nearest the image's top-left.)
//! 5. Sub-pixel refinement by [`crate::subpix::refine`] (cornerSubPix's gradient orthogonality)
//!    on the full-resolution image. For a board found on a downscaled image (scale `s > 1`) the
//!    window is `s` times larger, and a refined corner that moved further than its coarse
//!    position can be off (`1 + s` px) keeps the coarse position.
//!
//! Steps 1–4 run at full resolution first; when they find no board (or part of one) they run
//! again on the image averaged over 2x2 blocks, then 4x4, … up to
//! [`DetectParams::max_downscale`], so large or soft images, whose corners are wider than the
//! fixed kernels, are found too. The error reported is the full-resolution one.
//!
//! Guarantees: [`detect`] never panics on any image (all sampling is bounds-checked or clamped),
//! returns either all `cols × rows` corners or a [`DetectError`] saying why, and is deterministic.

use crate::subpix::{self, SubPixParams};
use std::fmt;

/// A board's inner-corner counts: `cols` corners per row, `rows` rows (OpenCV's `patternSize`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pattern {
    /// Inner corners per row.
    pub cols: usize,
    /// Rows of inner corners.
    pub rows: usize,
}

impl Pattern {
    /// Parses `"9x6"`; both counts must be at least 2.
    pub fn parse(s: &str) -> Result<Pattern, String> {
        let (a, b) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("pattern {s:?} is not COLSxROWS, e.g. 9x6"))?;
        let cols: usize = a
            .trim()
            .parse()
            .map_err(|_| format!("pattern {s:?}: {a:?} is not a count"))?;
        let rows: usize = b
            .trim()
            .parse()
            .map_err(|_| format!("pattern {s:?}: {b:?} is not a count"))?;
        if cols < 2 || rows < 2 {
            return Err(format!("pattern {s:?}: need at least 2x2 inner corners"));
        }
        Ok(Pattern { cols, rows })
    }
    /// Number of inner corners.
    pub fn len(&self) -> usize {
        self.cols * self.rows
    }
    /// Always false (a pattern has at least 2x2 corners); for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Object points `(col · square, row · square, 0)` in corner order.
    pub fn object_points(&self, square: f64) -> Vec<[f64; 3]> {
        (0..self.rows)
            .flat_map(|r| (0..self.cols).map(move |c| [c as f64 * square, r as f64 * square, 0.0]))
            .collect()
    }
}

impl fmt::Display for Pattern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.cols, self.rows)
    }
}

/// Detection parameters. [`Default`] gives the values documented on each field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectParams {
    /// Gaussian blur before the Hessian, pixels. Default 1.5.
    pub blur_sigma_px: f32,
    /// Non-maximum suppression radius for candidates, pixels. Default 3.
    pub nms_radius_px: usize,
    /// Candidates need a saddle response above this fraction of the image's largest. Default 0.01.
    pub min_response_rel: f32,
    /// Radius of the X-junction ring test, pixels. Default 4.0.
    pub ring_radius_px: f32,
    /// Smallest grey-level difference between the ring's dark and bright samples (0–255).
    /// Default 20.
    pub min_contrast: f32,
    /// A predicted lattice node accepts the nearest candidate within this fraction of the local
    /// corner spacing. Default 0.35.
    pub match_radius_rel: f32,
    /// A candidate joins the grid only if its Hessian edge directions are within this angle of
    /// the grid's axes there, degrees. Default 30.
    pub max_edge_angle_deg: f32,
    /// When the board is not found at full resolution, try again on images averaged over 2x2,
    /// 4x4, … blocks up to this factor (large or soft images), then refine at full resolution.
    /// Default 8.
    pub max_downscale: usize,
    /// Sub-pixel refinement (cornerSubPix). Default: 11x11 window, 30 iterations, 0.01 px.
    pub subpix: SubPixParams,
}

impl DetectParams {
    /// Checks every field against its range, so that no setting costs unbounded time or
    /// memory: blur σ in (0, 20] px, NMS radius 1–50 px, response fraction in [0, 1), ring
    /// radius in [1, 50] px, contrast in [0, 255], match radius in (0, 1], edge angle in
    /// (0, 90]°, downscale 1–64, sub-pixel half window 1–50 px, 1–1000 iterations, a positive
    /// finite step.
    pub fn check(&self) -> Result<(), DetectError> {
        let bad = |name, value: f64, allowed| {
            Err(DetectError::BadParameter {
                name,
                value,
                allowed,
            })
        };
        let f = |x: f32| f64::from(x);
        let s = &self.subpix;
        if !(self.blur_sigma_px > 0.0 && self.blur_sigma_px <= 20.0) {
            return bad("blur_sigma_px", f(self.blur_sigma_px), "(0, 20]");
        }
        if !(1..=50).contains(&self.nms_radius_px) {
            return bad("nms_radius_px", self.nms_radius_px as f64, "1..=50");
        }
        if !(self.min_response_rel >= 0.0 && self.min_response_rel < 1.0) {
            return bad("min_response_rel", f(self.min_response_rel), "[0, 1)");
        }
        if !(self.ring_radius_px >= 1.0 && self.ring_radius_px <= 50.0) {
            return bad("ring_radius_px", f(self.ring_radius_px), "[1, 50]");
        }
        if !(self.min_contrast >= 0.0 && self.min_contrast <= 255.0) {
            return bad("min_contrast", f(self.min_contrast), "[0, 255]");
        }
        if !(self.match_radius_rel > 0.0 && self.match_radius_rel <= 1.0) {
            return bad("match_radius_rel", f(self.match_radius_rel), "(0, 1]");
        }
        if !(self.max_edge_angle_deg > 0.0 && self.max_edge_angle_deg <= 90.0) {
            return bad("max_edge_angle_deg", f(self.max_edge_angle_deg), "(0, 90]");
        }
        if !(1..=64).contains(&self.max_downscale) {
            return bad("max_downscale", self.max_downscale as f64, "1..=64");
        }
        if !(1..=50).contains(&s.half_window) {
            return bad("subpix.half_window", s.half_window as f64, "1..=50");
        }
        if !(1..=1000).contains(&s.max_iterations) {
            return bad(
                "subpix.max_iterations",
                f64::from(s.max_iterations),
                "1..=1000",
            );
        }
        if !(s.epsilon_px > 0.0 && s.epsilon_px.is_finite()) {
            return bad(
                "subpix.epsilon_px",
                f(s.epsilon_px),
                "a positive finite step",
            );
        }
        Ok(())
    }
}

impl Default for DetectParams {
    fn default() -> Self {
        DetectParams {
            blur_sigma_px: 1.5,
            nms_radius_px: 3,
            min_response_rel: 0.01,
            ring_radius_px: 4.0,
            min_contrast: 20.0,
            match_radius_rel: 0.35,
            max_edge_angle_deg: 30.0,
            max_downscale: 8,
            subpix: SubPixParams::default(),
        }
    }
}

/// Why no board was found.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum DetectError {
    /// The image is too small to hold a board.
    TooSmall {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// The pattern has fewer than 2 corners per row or column.
    InvalidPattern(Pattern),
    /// No X-junction candidates at all (blank or low-contrast image).
    NoCorners,
    /// Candidates were found but no chessboard grid larger than `largest` corners.
    NoBoard {
        /// X-junction candidates seen.
        candidates: usize,
        /// Corners in the largest grid grown.
        largest: usize,
    },
    /// A complete grid of another size was found (a board of another pattern, or the wrong
    /// `--pattern`).
    WrongSize {
        /// The largest complete grid found, in the pattern's orientation.
        found: Pattern,
        /// The pattern asked for.
        expected: Pattern,
    },
    /// A partial grid: part of the board is outside the image, occluded or too blurred.
    Partial {
        /// Corners found.
        found: usize,
        /// Corners expected.
        expected: usize,
    },
    /// A detection parameter outside its range ([`DetectParams::check`]).
    BadParameter {
        /// The field (`subpix.half_window` for the sub-pixel window).
        name: &'static str,
        /// Its value.
        value: f64,
        /// The range it must lie in.
        allowed: &'static str,
    },
}

impl fmt::Display for DetectError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DetectError::TooSmall { width, height } => {
                write!(f, "image {width}x{height} is too small for a chessboard")
            }
            DetectError::InvalidPattern(p) => {
                write!(f, "pattern {p} needs at least 2x2 inner corners")
            }
            DetectError::NoCorners => write!(f, "no chessboard corners found"),
            DetectError::NoBoard {
                candidates,
                largest,
            } => write!(
                f,
                "no chessboard found ({candidates} corner candidates, largest grid {largest})"
            ),
            DetectError::WrongSize { found, expected } => write!(
                f,
                "found a complete grid of {found} inner corners, expected {expected} \
                 (wrong --pattern, or the board is cut off)"
            ),
            DetectError::Partial { found, expected } => write!(
                f,
                "only {found} of {expected} corners found (board cut off, occluded or blurred)"
            ),
            DetectError::BadParameter {
                name,
                value,
                allowed,
            } => write!(
                f,
                "detection parameter {name} = {value} is outside {allowed}"
            ),
        }
    }
}

impl std::error::Error for DetectError {}

/// A greyscale image of `f32` grey levels (0–255), row-major.
#[derive(Clone, Debug)]
pub struct Gray {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width × height` grey levels.
    pub data: Vec<f32>,
}

impl Gray {
    /// From 8-bit grey levels; `None` if `data.len() != width × height`.
    pub fn from_u8(width: usize, height: usize, data: &[u8]) -> Option<Gray> {
        if data.len() != width.checked_mul(height)? {
            return None;
        }
        Some(Gray {
            width,
            height,
            data: data.iter().map(|&v| v as f32).collect(),
        })
    }
    /// The pixel at `(x, y)` clamped to the image.
    #[inline]
    pub fn at_clamped(&self, x: isize, y: isize) -> f32 {
        if self.width == 0 || self.height == 0 {
            return 0.0;
        }
        let xc = x.clamp(0, self.width as isize - 1) as usize;
        let yc = y.clamp(0, self.height as isize - 1) as usize;
        self.data.get(yc * self.width + xc).copied().unwrap_or(0.0)
    }
    /// Bilinear sample at `(x, y)`, clamped at the border.
    #[inline]
    pub fn bilinear(&self, x: f32, y: f32) -> f32 {
        if !(x.is_finite() && y.is_finite()) || self.width == 0 || self.height == 0 {
            return 0.0;
        }
        let x = x.clamp(0.0, (self.width - 1) as f32);
        let y = y.clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor() as isize, y.floor() as isize);
        let (ax, ay) = (x - x0 as f32, y - y0 as f32);
        let p00 = self.at_clamped(x0, y0);
        let p10 = self.at_clamped(x0 + 1, y0);
        let p01 = self.at_clamped(x0, y0 + 1);
        let p11 = self.at_clamped(x0 + 1, y0 + 1);
        (p00 * (1.0 - ax) + p10 * ax) * (1.0 - ay) + (p01 * (1.0 - ax) + p11 * ax) * ay
    }
}

/// Separable Gaussian blur with clamped borders (radius `⌈3σ⌉`).
pub fn gaussian_blur(img: &Gray, sigma: f32) -> Gray {
    if !(sigma > 0.0) {
        return img.clone();
    }
    let r = (3.0 * sigma).ceil() as isize;
    let mut k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
        .collect();
    let s: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    let (w, h) = (img.width, img.height);
    let mut tmp = vec![0.0f32; w * h];
    let ru = r as usize;
    for y in 0..h {
        let row = &img.data[y * w..(y + 1) * w];
        let out = &mut tmp[y * w..(y + 1) * w];
        for x in 0..w {
            if x >= ru && x + ru < w {
                // Interior: no clamping.
                let win = &row[x - ru..=x + ru];
                out[x] = win.iter().zip(&k).map(|(a, b)| a * b).sum();
            } else {
                let mut acc = 0.0;
                for (i, kv) in k.iter().enumerate() {
                    let xx = (x as isize + i as isize - r).clamp(0, w as isize - 1) as usize;
                    acc += kv * row[xx];
                }
                out[x] = acc;
            }
        }
    }
    let mut out = vec![0.0f32; w * h];
    for y in 0..h {
        for (i, kv) in k.iter().enumerate() {
            let yy = (y as isize + i as isize - r).clamp(0, h as isize - 1) as usize;
            let src = &tmp[yy * w..(yy + 1) * w];
            let dst = &mut out[y * w..(y + 1) * w];
            for (d, s) in dst.iter_mut().zip(src) {
                *d += kv * s;
            }
        }
    }
    Gray {
        width: w,
        height: h,
        data: out,
    }
}

/// An X-junction candidate.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    x: f32,
    y: f32,
    response: f32,
    /// The two edge directions (unit vectors) from the Hessian.
    edges: [[f32; 2]; 2],
    /// Hessian `(Ixx, Ixy, Iyy)` of the blurred image.
    h: (f32, f32, f32),
}

/// Hessian entries at an interior pixel of the blurred image.
fn hessian(b: &Gray, x: usize, y: usize) -> (f32, f32, f32) {
    let w = b.width;
    let i = y * w + x;
    let d = &b.data;
    let c = d[i];
    let ixx = d[i + 1] - 2.0 * c + d[i - 1];
    let iyy = d[i + w] - 2.0 * c + d[i - w];
    let ixy = 0.25 * (d[i + w + 1] - d[i + w - 1] - d[i - w + 1] + d[i - w - 1]);
    (ixx, iyy, ixy)
}

/// Edge directions of an X-junction from its Hessian `[[a, b], [b, c]]`. For
/// `I = k (n1·x)(n2·x)` the Hessian is `k (n1 n2ᵀ + n2 n1ᵀ)`, whose eigenvectors are `n1 ± n2`
/// and whose eigenvalues `k (n1·n2 ± 1)` give `n1·n2`; the edges are perpendicular to `n1`, `n2`.
fn edge_directions(a: f32, b: f32, c: f32) -> [[f32; 2]; 2] {
    let half_tr = 0.5 * (a + c);
    let disc = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (l1, l2) = (half_tr + disc, half_tr - disc);
    // Eigenvector of l1.
    let e1 = if b.abs() > 1e-12 {
        let v = [l1 - c, b];
        let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
        [v[0] / n, v[1] / n]
    } else if a >= c {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    };
    let e2 = [-e1[1], e1[0]];
    // n1·n2 = (l1 + l2) / (l1 − l2); l1 > 0 > l2 at a saddle.
    let denom = l1 - l2;
    let cos = if denom > 1e-12 {
        ((l1 + l2) / denom).clamp(-0.95, 0.95)
    } else {
        0.0
    };
    let (p, q) = ((1.0 + cos).sqrt(), (1.0 - cos).sqrt());
    let n1 = [p * e1[0] + q * e2[0], p * e1[1] + q * e2[1]];
    let n2 = [p * e1[0] - q * e2[0], p * e1[1] - q * e2[1]];
    let unit_perp = |n: [f32; 2]| {
        let l = (n[0] * n[0] + n[1] * n[1]).sqrt().max(1e-12);
        [-n[1] / l, n[0] / l]
    };
    [unit_perp(n1), unit_perp(n2)]
}

/// True when the ring around `(x, y)` reads as an X-junction: four dark/bright runs, opposite
/// samples alike, contrast at least `min_contrast`.
fn ring_is_x_junction(b: &Gray, x: f32, y: f32, radius: f32, min_contrast: f32) -> bool {
    const N: usize = 24;
    let mut v = [0.0f32; N];
    for (k, s) in v.iter_mut().enumerate() {
        let t = k as f32 * std::f32::consts::TAU / N as f32;
        *s = b.bilinear(x + radius * t.cos(), y + radius * t.sin());
    }
    let (lo, hi) = v
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), &s| {
            (l.min(s), h.max(s))
        });
    if !(hi - lo >= min_contrast) {
        return false;
    }
    let mid = 0.5 * (lo + hi);
    let bright: Vec<bool> = v.iter().map(|&s| s > mid).collect();
    let transitions = (0..N).filter(|&k| bright[k] != bright[(k + 1) % N]).count();
    let mismatched = (0..N / 2)
        .filter(|&k| bright[k] != bright[k + N / 2])
        .count();
    transitions == 4 && mismatched <= 2
}

fn candidates(img: &Gray, p: &DetectParams) -> (Gray, Vec<Candidate>) {
    let b = gaussian_blur(img, p.blur_sigma_px);
    let (w, h) = (b.width, b.height);
    let mut resp = vec![0.0f32; w * h];
    let mut max_r = 0.0f32;
    for y in 1..h - 1 {
        let (up, mid, down) = (
            &b.data[(y - 1) * w..y * w],
            &b.data[y * w..(y + 1) * w],
            &b.data[(y + 1) * w..(y + 2) * w],
        );
        let out = &mut resp[y * w..(y + 1) * w];
        for x in 1..w - 1 {
            let c = mid[x];
            let ixx = mid[x + 1] - 2.0 * c + mid[x - 1];
            let iyy = down[x] - 2.0 * c + up[x];
            let ixy = 0.25 * (down[x + 1] - down[x - 1] - up[x + 1] + up[x - 1]);
            out[x] = (ixy * ixy - ixx * iyy).max(0.0);
        }
        max_r = out.iter().fold(max_r, |m, &v| m.max(v));
    }
    let mut out = Vec::new();
    if !(max_r > 0.0) {
        return (b, out);
    }
    let thr = max_r * p.min_response_rel;
    let r = p.nms_radius_px.max(1);
    let margin = r.max(p.ring_radius_px.ceil() as usize + 1);
    for y in margin..h.saturating_sub(margin) {
        for x in margin..w.saturating_sub(margin) {
            let s = resp[y * w + x];
            if s <= thr {
                continue;
            }
            // Cheap 3x3 test first; most above-threshold pixels fail it.
            let i = y * w + x;
            if resp[i - 1] > s
                || resp[i + 1] > s
                || resp[i - w] > s
                || resp[i + w] > s
                || resp[i - w - 1] > s
                || resp[i - w + 1] > s
                || resp[i + w - 1] > s
                || resp[i + w + 1] > s
            {
                continue;
            }
            let mut is_max = true;
            'win: for yy in y - r..=y + r {
                for xx in x - r..=x + r {
                    let o = resp[yy * w + xx];
                    // Ties broken by raster order so plateaus give one candidate.
                    if o > s || (o == s && (yy, xx) < (y, x)) {
                        is_max = false;
                        break 'win;
                    }
                }
            }
            if !is_max {
                continue;
            }
            // Sub-pixel peak by a separable quadratic fit, for better seed geometry.
            let fit = |m: f32, c: f32, pl: f32| {
                let d = m - 2.0 * c + pl;
                if d < -1e-12 {
                    (0.5 * (m - pl) / d).clamp(-0.5, 0.5)
                } else {
                    0.0
                }
            };
            let dx = fit(resp[y * w + x - 1], s, resp[y * w + x + 1]);
            let dy = fit(resp[(y - 1) * w + x], s, resp[(y + 1) * w + x]);
            let (fx, fy) = (x as f32 + dx, y as f32 + dy);
            if !ring_is_x_junction(&b, fx, fy, p.ring_radius_px, p.min_contrast) {
                continue;
            }
            let (ixx, iyy, ixy) = hessian(&b, x, y);
            out.push(Candidate {
                x: fx,
                y: fy,
                response: s,
                edges: edge_directions(ixx, ixy, iyy),
                h: (ixx, ixy, iyy),
            });
        }
    }
    (b, out)
}

/// A uniform-cell spatial index over candidate positions.
struct Index {
    cell: f32,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<usize>>,
}

impl Index {
    fn new(c: &[Candidate], width: usize, height: usize, cell: f32) -> Index {
        let cols = (width as f32 / cell).ceil() as usize + 1;
        let rows = (height as f32 / cell).ceil() as usize + 1;
        let mut cells = vec![Vec::new(); cols * rows];
        for (i, k) in c.iter().enumerate() {
            let cx = ((k.x / cell) as usize).min(cols - 1);
            let cy = ((k.y / cell) as usize).min(rows - 1);
            cells[cy * cols + cx].push(i);
        }
        Index {
            cell,
            cols,
            rows,
            cells,
        }
    }
    /// Nearest candidate within `radius` of `(x, y)` passing `ok`.
    fn nearest(
        &self,
        c: &[Candidate],
        x: f32,
        y: f32,
        radius: f32,
        ok: impl Fn(usize) -> bool,
    ) -> Option<usize> {
        if !(x.is_finite() && y.is_finite() && radius.is_finite()) {
            return None;
        }
        let lo_x = ((x - radius) / self.cell).floor().max(0.0) as usize;
        let lo_y = ((y - radius) / self.cell).floor().max(0.0) as usize;
        let hi_x = (((x + radius) / self.cell).floor().max(0.0) as usize).min(self.cols - 1);
        let hi_y = (((y + radius) / self.cell).floor().max(0.0) as usize).min(self.rows - 1);
        let mut best: Option<(f32, usize)> = None;
        for cy in lo_y..=hi_y {
            for cx in lo_x..=hi_x {
                for &i in &self.cells[cy * self.cols + cx] {
                    let d2 = (c[i].x - x).powi(2) + (c[i].y - y).powi(2);
                    if d2 <= radius * radius && ok(i) && best.is_none_or(|(b, _)| d2 < b) {
                        best = Some((d2, i));
                    }
                }
            }
        }
        best.map(|(_, i)| i)
    }
}

type Node = (i32, i32);

/// A grown lattice: node → candidate index.
struct Lattice {
    nodes: std::collections::BTreeMap<Node, usize>,
}

impl Lattice {
    fn pos(&self, c: &[Candidate], n: Node) -> Option<[f32; 2]> {
        self.nodes.get(&n).map(|&i| [c[i].x, c[i].y])
    }
    fn bounds(&self) -> (i32, i32, i32, i32) {
        let mut b = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
        for &(i, j) in self.nodes.keys() {
            b = (b.0.min(i), b.1.max(i), b.2.min(j), b.3.max(j));
        }
        b
    }
}

/// Predicts node `n` from found neighbours; returns the position and the local spacing.
fn predict(l: &Lattice, c: &[Candidate], n: Node) -> Option<([f32; 2], f32)> {
    let (i, j) = n;
    let mut sum = [0.0f32; 2];
    let mut spacing = 0.0f32;
    let mut count = 0.0f32;
    let dirs: [(i32, i32); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];
    for (di, dj) in dirs {
        let p1 = l.pos(c, (i - di, j - dj));
        let p2 = l.pos(c, (i - 2 * di, j - 2 * dj));
        let p3 = l.pos(c, (i - 3 * di, j - 3 * dj));
        let pred = match (p1, p2, p3) {
            (Some(a), Some(b), Some(cc)) => Some((
                [
                    3.0 * a[0] - 3.0 * b[0] + cc[0],
                    3.0 * a[1] - 3.0 * b[1] + cc[1],
                ],
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt(),
            )),
            (Some(a), Some(b), None) => Some((
                [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]],
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt(),
            )),
            _ => None,
        };
        if let Some((p, s)) = pred {
            sum[0] += p[0];
            sum[1] += p[1];
            spacing += s;
            count += 1.0;
        }
    }
    // Parallelogram completions from the four diagonal quadrants.
    for (di, dj) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
        let a = l.pos(c, (i - di, j));
        let b = l.pos(c, (i, j - dj));
        let d = l.pos(c, (i - di, j - dj));
        if let (Some(a), Some(b), Some(d)) = (a, b, d) {
            sum[0] += a[0] + b[0] - d[0];
            sum[1] += a[1] + b[1] - d[1];
            let s1 = ((a[0] - d[0]).powi(2) + (a[1] - d[1]).powi(2)).sqrt();
            let s2 = ((b[0] - d[0]).powi(2) + (b[1] - d[1]).powi(2)).sqrt();
            spacing += 0.5 * (s1 + s2);
            count += 1.0;
        }
    }
    if count == 0.0 {
        return None;
    }
    Some(([sum[0] / count, sum[1] / count], spacing / count))
}

/// The lattice direction along `axis` ((1, 0) or (0, 1)) near node `n`, taking candidate `cand`
/// as placed at `n`.
fn axis_dir(l: &Lattice, c: &[Candidate], n: Node, cand: usize, axis: Node) -> Option<[f32; 2]> {
    let at = |m: Node| {
        if m == n {
            Some([c[cand].x, c[cand].y])
        } else {
            l.pos(c, m)
        }
    };
    let (ai, aj) = axis;
    // Pairs (m, m + axis) closest to n first.
    let offsets: [(i32, i32); 10] = [
        (0, 0),
        (-1, 0),
        (0, -1),
        (1, 0),
        (0, 1),
        (-1, -1),
        (1, 1),
        (-1, 1),
        (1, -1),
        (-2, 0),
    ];
    for (oi, oj) in offsets {
        for back in [false, true] {
            let m = if back {
                (n.0 + oi - ai, n.1 + oj - aj)
            } else {
                (n.0 + oi, n.1 + oj)
            };
            if let (Some(a), Some(b)) = (at(m), at((m.0 + ai, m.1 + aj))) {
                let d = [b[0] - a[0], b[1] - a[1]];
                let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
                if len > 1e-3 {
                    return Some([d[0] / len, d[1] / len]);
                }
            }
        }
    }
    None
}

/// The sign of the second derivative along the bisector of the lattice axes at node `n` with
/// candidate `i` there: which pair of opposite squares is bright.
fn polarity(l: &Lattice, c: &[Candidate], n: Node, i: usize) -> Option<bool> {
    let di = axis_dir(l, c, n, i, (1, 0))?;
    let dj = axis_dir(l, c, n, i, (0, 1))?;
    let q = [di[0] + dj[0], di[1] + dj[1]];
    let (hxx, hxy, hyy) = c[i].h;
    let v = q[0] * q[0] * hxx + 2.0 * q[0] * q[1] * hxy + q[1] * q[1] * hyy;
    Some(v > 0.0)
}

/// True when candidate `i` may sit at node `n`: its edge directions agree with the lattice axes
/// (within [`DetectParams::max_edge_angle_deg`]) and its polarity alternates with the seed's.
fn fits(
    l: &Lattice,
    c: &[Candidate],
    n: Node,
    i: usize,
    seed_polarity: bool,
    cos_max: f32,
) -> bool {
    let (Some(di), Some(dj)) = (axis_dir(l, c, n, i, (1, 0)), axis_dir(l, c, n, i, (0, 1))) else {
        return false;
    };
    let along = |e: [f32; 2], d: [f32; 2]| (e[0] * d[0] + e[1] * d[1]).abs() >= cos_max;
    let [e1, e2] = c[i].edges;
    let aligned = (along(e1, di) && along(e2, dj)) || (along(e1, dj) && along(e2, di));
    if !aligned {
        return false;
    }
    let q = [di[0] + dj[0], di[1] + dj[1]];
    let (hxx, hxy, hyy) = c[i].h;
    let v = q[0] * q[0] * hxx + 2.0 * q[0] * q[1] * hxy + q[1] * q[1] * hyy;
    let expected = seed_polarity == ((n.0 + n.1).rem_euclid(2) == 0);
    (v > 0.0) == expected
}

fn grow(c: &[Candidate], idx: &Index, seed: usize, p: &DetectParams, max_nodes: usize) -> Lattice {
    let mut l = Lattice {
        nodes: std::collections::BTreeMap::new(),
    };
    l.nodes.insert((0, 0), seed);
    let s = c[seed];
    // Spacing from the nearest other candidate.
    let d0 = c
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != seed)
        .map(|(_, k)| ((k.x - s.x).powi(2) + (k.y - s.y).powi(2)).sqrt())
        .fold(f32::INFINITY, f32::min);
    if !d0.is_finite() {
        return l;
    }
    // The four neighbours along ±edge directions: nearest within a 25° cone, up to 2.5 d0.
    let cos_cone = 25f32.to_radians().cos();
    let neighbour = |dir: [f32; 2], used: &Lattice| -> Option<usize> {
        let mut best: Option<(f32, usize)> = None;
        for (i, k) in c.iter().enumerate() {
            if i == seed || used.nodes.values().any(|&u| u == i) {
                continue;
            }
            let (dx, dy) = (k.x - s.x, k.y - s.y);
            let d = (dx * dx + dy * dy).sqrt();
            if !(d > 0.5 * d0 && d < 2.5 * d0) {
                continue;
            }
            if (dx * dir[0] + dy * dir[1]) / d >= cos_cone && best.is_none_or(|(b, _)| d < b) {
                best = Some((d, i));
            }
        }
        best.map(|(_, i)| i)
    };
    let [e1, e2] = s.edges;
    let starts = [
        ((1, 0), e1),
        ((-1, 0), [-e1[0], -e1[1]]),
        ((0, 1), e2),
        ((0, -1), [-e2[0], -e2[1]]),
    ];
    for (node, dir) in starts {
        if let Some(i) = neighbour(dir, &l) {
            l.nodes.insert(node, i);
        }
    }
    if l.nodes.len() < 3 {
        return l;
    }
    let cos_max = p.max_edge_angle_deg.to_radians().cos();
    let Some(seed_polarity) = polarity(&l, c, (0, 0), seed) else {
        return l;
    };
    // The start neighbours must alternate in polarity too.
    let bad: Vec<Node> = l
        .nodes
        .iter()
        .filter(|&(&n, &i)| n != (0, 0) && !fits(&l, c, n, i, seed_polarity, cos_max))
        .map(|(&n, _)| n)
        .collect();
    for n in bad {
        l.nodes.remove(&n);
    }
    if l.nodes.len() < 3 {
        return l;
    }
    let mut used: Vec<bool> = vec![false; c.len()];
    for &i in l.nodes.values() {
        used[i] = true;
    }
    loop {
        let mut added = false;
        let frontier: std::collections::BTreeSet<Node> = l
            .nodes
            .keys()
            .flat_map(|&(i, j)| [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)])
            .filter(|n| !l.nodes.contains_key(n))
            .collect();
        for n in frontier {
            if l.nodes.contains_key(&n) {
                continue;
            }
            let Some((pos, spacing)) = predict(&l, c, n) else {
                continue;
            };
            let radius = p.match_radius_rel * spacing;
            if let Some(i) = idx.nearest(c, pos[0], pos[1], radius, |i| {
                !used[i] && fits(&l, c, n, i, seed_polarity, cos_max)
            }) {
                used[i] = true;
                l.nodes.insert(n, i);
                added = true;
            }
        }
        if !added || l.nodes.len() > max_nodes {
            break;
        }
    }
    l
}

/// Largest complete rectangle of a lattice's bounding box: `(cols, rows)` of its extent when
/// every node inside is present.
fn complete_extent(l: &Lattice) -> Option<(usize, usize)> {
    let (i0, i1, j0, j1) = l.bounds();
    let (w, h) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
    (l.nodes.len() == w * h).then_some((w, h))
}

/// The complete pattern-sized window of a lattice with the largest summed response (false nodes
/// beyond the board's edge respond weaker than the board's own corners).
fn best_window(l: &Lattice, c: &[Candidate], pat: Pattern) -> Option<Lattice> {
    if l.nodes.len() < pat.len() {
        return None;
    }
    let (i0, i1, j0, j1) = l.bounds();
    let mut best: Option<(f32, Node, (i32, i32))> = None;
    for (w, h) in [(pat.cols, pat.rows), (pat.rows, pat.cols)] {
        let (w, h) = (w as i32, h as i32);
        for a in i0..=i1 - w + 1 {
            for b in j0..=j1 - h + 1 {
                let mut sum = 0.0f32;
                let mut full = true;
                'n: for i in a..a + w {
                    for j in b..b + h {
                        match l.nodes.get(&(i, j)) {
                            Some(&k) => sum += c[k].response,
                            None => {
                                full = false;
                                break 'n;
                            }
                        }
                    }
                }
                if full && best.is_none_or(|(s, _, _)| sum > s) {
                    best = Some((sum, (a, b), (w, h)));
                }
            }
        }
    }
    let (_, (a, b), (w, h)) = best?;
    Some(Lattice {
        nodes: l
            .nodes
            .iter()
            .filter(|&(&(i, j), _)| i >= a && i < a + w && j >= b && j < b + h)
            .map(|(&n, &k)| (n, k))
            .collect(),
    })
}

/// Grows a complete window by whole rows or columns of the lattice while it can; the size
/// reached. A board larger than the pattern shows up as a window that extends.
fn extend(l: &Lattice, win: &Lattice) -> (usize, usize) {
    let (mut a0, mut a1, mut b0, mut b1) = win.bounds();
    let full_col = |i: i32, b0: i32, b1: i32| (b0..=b1).all(|j| l.nodes.contains_key(&(i, j)));
    let full_row = |j: i32, a0: i32, a1: i32| (a0..=a1).all(|i| l.nodes.contains_key(&(i, j)));
    loop {
        if full_col(a0 - 1, b0, b1) {
            a0 -= 1;
        } else if full_col(a1 + 1, b0, b1) {
            a1 += 1;
        } else if full_row(b0 - 1, a0, a1) {
            b0 -= 1;
        } else if full_row(b1 + 1, a0, a1) {
            b1 += 1;
        } else {
            break;
        }
    }
    ((a1 - a0 + 1) as usize, (b1 - b0 + 1) as usize)
}

/// Orders a complete lattice of the pattern's size; see the module doc, step 4.
fn order(l: &Lattice, c: &[Candidate], blurred: &Gray, pat: Pattern) -> Option<Vec<[f32; 2]>> {
    let (i0, i1, j0, j1) = l.bounds();
    let (w, h) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
    let mut best: Option<(f32, Vec<[f32; 2]>)> = None;
    // Every map (col, row) → lattice node that is one of the 8 symmetries of the lattice.
    for transpose in [false, true] {
        let (cw, ch) = if transpose { (h, w) } else { (w, h) };
        if (cw, ch) != (pat.cols, pat.rows) {
            continue;
        }
        for flip_c in [false, true] {
            for flip_r in [false, true] {
                let node = |col: usize, row: usize| -> Node {
                    let col = if flip_c { cw - 1 - col } else { col } as i32;
                    let row = if flip_r { ch - 1 - row } else { row } as i32;
                    if transpose {
                        (i0 + row, j0 + col)
                    } else {
                        (i0 + col, j0 + row)
                    }
                };
                let mut pts = Vec::with_capacity(pat.len());
                for row in 0..pat.rows {
                    for col in 0..pat.cols {
                        pts.push(l.pos(c, node(col, row))?);
                    }
                }
                let at = |col: usize, row: usize| pts[row * pat.cols + col];
                let o = at(0, 0);
                let a = at(pat.cols - 1, 0);
                let b = at(0, pat.rows - 1);
                let cross = (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
                if cross <= 0.0 {
                    continue;
                }
                // Score: lower is better.
                let score = if (pat.cols + pat.rows) % 2 == 1 {
                    // The square inside corner 0 should be dark: compare it with its neighbour.
                    let p11 = at(1, 1);
                    let p10 = at(1, 0);
                    let p21 = at(2.min(pat.cols - 1), 1);
                    let inner = blurred.bilinear(0.5 * (o[0] + p11[0]), 0.5 * (o[1] + p11[1]));
                    let other = if pat.cols > 2 {
                        blurred.bilinear(0.5 * (p10[0] + p21[0]), 0.5 * (p10[1] + p21[1]))
                    } else {
                        let p01 = at(0, 1);
                        let p12 = at(1, 2.min(pat.rows - 1));
                        blurred.bilinear(0.5 * (p01[0] + p12[0]), 0.5 * (p01[1] + p12[1]))
                    };
                    inner - other
                } else {
                    o[0] + o[1]
                };
                if best.as_ref().is_none_or(|(s, _)| score < *s) {
                    best = Some((score, pts));
                }
            }
        }
    }
    best.map(|(_, p)| p)
}

/// Finds the `pattern`'s inner corners in `img`, ordered as the module doc says and refined to
/// sub-pixel accuracy.
pub fn detect(
    img: &Gray,
    pattern: Pattern,
    p: &DetectParams,
) -> Result<Vec<[f32; 2]>, DetectError> {
    if pattern.cols < 2 || pattern.rows < 2 {
        return Err(DetectError::InvalidPattern(pattern));
    }
    p.check()?;
    if img.data.len() != img.width.saturating_mul(img.height) {
        return Err(DetectError::TooSmall {
            width: img.width,
            height: img.height,
        });
    }
    let mut first_error = None;
    let mut scale = 1usize;
    while scale <= p.max_downscale.max(1) {
        let found = if scale == 1 {
            detect_unrefined(img, pattern, p)
        } else {
            let small = downscale(img, scale);
            detect_unrefined(&small, pattern, p).map(|pts| {
                let s = scale as f32;
                // Centre of the block of pixels a coarse pixel averaged.
                pts.into_iter()
                    .map(|q| [q[0] * s + 0.5 * (s - 1.0), q[1] * s + 0.5 * (s - 1.0)])
                    .collect()
            })
        };
        match found {
            Ok(pts) => {
                // Corners found at scale s > 1 are about s times wider: so is the window, and a
                // refined point that moved further than the coarse point can be off is not
                // trusted. At full scale this is exactly cornerSubPix.
                let sp = SubPixParams {
                    half_window: p.subpix.half_window * scale,
                    ..p.subpix
                };
                let max_move = 1.0 + scale as f32;
                return Ok(pts
                    .into_iter()
                    .map(|q| {
                        let r = subpix::refine(img, q, &sp);
                        let moved = ((r[0] - q[0]).powi(2) + (r[1] - q[1]).powi(2)).sqrt();
                        if scale == 1 || moved <= max_move {
                            r
                        } else {
                            q
                        }
                    })
                    .collect());
            }
            // A complete grid larger than the pattern is a board of another size at any scale;
            // a smaller one may be a fragment that another scale completes.
            Err(DetectError::WrongSize { found, expected })
                if found.cols > expected.cols || found.rows > expected.rows =>
            {
                return Err(DetectError::WrongSize { found, expected });
            }
            Err(DetectError::TooSmall { .. }) if first_error.is_some() => break,
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
        scale *= 2;
    }
    Err(first_error.unwrap_or(DetectError::NoCorners))
}

/// `img` averaged over `s × s` blocks (the last partial blocks dropped).
pub fn downscale(img: &Gray, s: usize) -> Gray {
    let s = s.max(1);
    let (w, h) = (img.width / s, img.height / s);
    let mut data = vec![0.0f32; w * h];
    let norm = 1.0 / (s * s) as f32;
    for y in 0..h {
        for x in 0..w {
            let mut acc = 0.0;
            for yy in y * s..(y + 1) * s {
                let row = &img.data[yy * img.width + x * s..yy * img.width + (x + 1) * s];
                acc += row.iter().sum::<f32>();
            }
            data[y * w + x] = acc * norm;
        }
    }
    Gray {
        width: w,
        height: h,
        data,
    }
}

/// One detection pass at the image's own scale, without sub-pixel refinement.
fn detect_unrefined(
    img: &Gray,
    pattern: Pattern,
    p: &DetectParams,
) -> Result<Vec<[f32; 2]>, DetectError> {
    let min_side = 2 * (p.ring_radius_px.ceil() as usize + p.nms_radius_px + 2);
    if img.width < min_side || img.height < min_side || img.data.len() != img.width * img.height {
        return Err(DetectError::TooSmall {
            width: img.width,
            height: img.height,
        });
    }
    let (blurred, mut cand) = candidates(img, p);
    if cand.is_empty() {
        return Err(DetectError::NoCorners);
    }
    // Strongest first; ties by position so the order is deterministic.
    cand.sort_by(|a, b| {
        b.response
            .total_cmp(&a.response)
            .then(a.y.total_cmp(&b.y))
            .then(a.x.total_cmp(&b.x))
    });
    let idx = Index::new(&cand, img.width, img.height, 16.0);
    let mut tried = vec![false; cand.len()];
    let mut largest = 0usize;
    // The largest complete grid of another size: (corners, its size).
    let mut other: Option<(usize, Pattern)> = None;
    let max_nodes = 4 * pattern.len() + 16;
    for seed in 0..cand.len() {
        if tried[seed] {
            continue;
        }
        let l = grow(&cand, &idx, seed, p, max_nodes);
        if l.nodes.len() >= 9 {
            for &i in l.nodes.values() {
                tried[i] = true;
            }
        }
        largest = largest.max(l.nodes.len());
        if let Some(win) = best_window(&l, &cand, pattern) {
            let (cw, ch) = extend(&l, &win);
            if (cw, ch) != (pattern.cols, pattern.rows) && (ch, cw) != (pattern.cols, pattern.rows)
            {
                let (cols, rows) = if (cw >= ch) == (pattern.cols >= pattern.rows) {
                    (cw, ch)
                } else {
                    (ch, cw)
                };
                return Err(DetectError::WrongSize {
                    found: Pattern { cols, rows },
                    expected: pattern,
                });
            }
            if let Some(pts) = order(&win, &cand, &blurred, pattern) {
                return Ok(pts);
            }
        }
        let Some((w, h)) = complete_extent(&l) else {
            continue;
        };
        if w >= 3 && h >= 3 && other.is_none_or(|(n, _)| w * h > n) {
            // Report it in the pattern's orientation (the longer side where the pattern has it).
            let (cols, rows) = if (w >= h) == (pattern.cols >= pattern.rows) {
                (w, h)
            } else {
                (h, w)
            };
            other = Some((w * h, Pattern { cols, rows }));
        }
    }
    if let Some((_, found)) = other {
        return Err(DetectError::WrongSize {
            found,
            expected: pattern,
        });
    }
    if largest >= pattern.len() / 2 {
        return Err(DetectError::Partial {
            found: largest.min(pattern.len() - 1),
            expected: pattern.len(),
        });
    }
    Err(DetectError::NoBoard {
        candidates: cand.len(),
        largest,
    })
}

/// Reads an image file as grey levels; the error names the file and the cause.
pub fn load_gray(path: &std::path::Path) -> Result<Gray, String> {
    let img = crate::image_file::open(path)?.to_luma8();
    Gray::from_u8(img.width() as usize, img.height() as usize, img.as_raw())
        .ok_or_else(|| format!("{}: image buffer has the wrong size", path.display()))
}

/// Corners in pattern order and the image size `(width, height)`.
pub type Detection = (Vec<[f32; 2]>, (usize, usize));

/// Reads an image and detects the pattern; the error names the file and the reason.
pub fn detect_file(
    path: &std::path::Path,
    pattern: Pattern,
    p: &DetectParams,
) -> Result<Detection, String> {
    let g = load_gray(path)?;
    detect(&g, pattern, p)
        .map(|c| (c, (g.width, g.height)))
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_parameters_outside_their_range_are_refused_before_any_work() {
        let img = Gray {
            width: 64,
            height: 48,
            data: vec![128.0; 64 * 48],
        };
        let pat = Pattern { cols: 9, rows: 6 };
        let mut p = DetectParams::default();
        assert!(p.check().is_ok());
        p.subpix.half_window = 100_000;
        let e = detect(&img, pat, &p).unwrap_err();
        assert!(
            matches!(
                e,
                DetectError::BadParameter {
                    name: "subpix.half_window",
                    ..
                }
            ),
            "{e}"
        );
        let mut p = DetectParams::default();
        for sigma in [1e9, 0.0, f32::NAN] {
            p.blur_sigma_px = sigma;
            let e = p.check().unwrap_err().to_string();
            assert!(e.contains("blur_sigma_px") && e.contains("(0, 20]"), "{e}");
        }
    }
}
