//! OpenCV FileStorage YAML (`%YAML:1.0`, `!!opencv-matrix`) for stereo calibrations: the camera
//! matrices `M1`, `M2`, distortions `D1`, `D2`, and `R`, `T`, as OpenCV's `stereo_calib` sample
//! writes them (its `intrinsics.yml` and `extrinsics.yml` may be given separately or merged).
//!
//! Guarantees: [`parse`] accepts exactly the FileStorage subset these files use (top-level
//! scalars and `!!opencv-matrix` maps with `rows`, `cols`, `dt`, `data: [...]` over one or more
//! lines) and returns an error naming the file, the line or key and what is wrong for anything
//! else; it never panics. [`to_yaml`] writes every number with 17 significant digits, so export →
//! import is exact.

use crate::model::IntrinsicParams;
use gesticam_core::camera::{Camera, CameraError, Distortion, Extrinsics, Intrinsics, StereoRig};
use gesticam_core::math::{Mat3, Vec3};
use std::collections::BTreeMap;
use std::path::Path;

/// A matrix entry of a FileStorage file.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Element type code (`d`, `f`, `i`, `u`, ...).
    pub dt: String,
    /// Row-major elements.
    pub data: Vec<f64>,
}

/// Top-level entries of a FileStorage file: matrices and scalars (kept as text).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FileStorage {
    /// `!!opencv-matrix` entries by key.
    pub matrices: BTreeMap<String, Matrix>,
    /// Scalar entries by key.
    pub scalars: BTreeMap<String, String>,
}

/// A stereo calibration as OpenCV stores it (`X_2 = R · X_1 + T`).
#[derive(Clone, Debug, PartialEq)]
pub struct OpenCvStereo {
    /// Left camera matrix, row-major.
    pub m1: [[f64; 3]; 3],
    /// Left distortion `[k1, k2, p1, p2, k3]`.
    pub d1: [f64; 5],
    /// Right camera matrix.
    pub m2: [[f64; 3]; 3],
    /// Right distortion.
    pub d2: [f64; 5],
    /// Rotation left → right.
    pub r: [[f64; 3]; 3],
    /// Translation left → right (the calibration's unit).
    pub t: [f64; 3],
}

/// Parses FileStorage YAML text; `path` names the source in errors.
pub fn parse(text: &str, path: &Path) -> Result<FileStorage, String> {
    let p = path.display();
    let mut lines = text.lines().enumerate().peekable();
    match lines.next() {
        Some((_, l)) if l.trim_start().starts_with("%YAML") => {}
        _ => {
            return Err(format!(
                "{p}:1: not OpenCV FileStorage YAML (no %YAML:1.0 header)"
            ));
        }
    }
    let mut fs = FileStorage::default();
    while let Some((i, raw)) = lines.next() {
        let n = i + 1;
        let line = raw.trim_end();
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') || t == "---" || t == "..." {
            continue;
        }
        if line.starts_with(' ') {
            return Err(format!("{p}:{n}: unexpected indented line {t:?}"));
        }
        let (key, val) = t
            .split_once(':')
            .ok_or_else(|| format!("{p}:{n}: expected `key: value`, found {t:?}"))?;
        let (key, val) = (key.trim().to_string(), val.trim());
        if val == "!!opencv-matrix" {
            let mut rows = None;
            let mut cols = None;
            let mut dt = None;
            let mut data: Option<Vec<f64>> = None;
            while let Some(&(j, l)) = lines.peek() {
                if !l.starts_with(' ') || l.trim().is_empty() {
                    break;
                }
                lines.next();
                let m = j + 1;
                let (k, v) = l
                    .trim()
                    .split_once(':')
                    .ok_or_else(|| format!("{p}:{m}: {key}: expected `field: value`"))?;
                let v = v.trim();
                match k.trim() {
                    "rows" => {
                        rows =
                            Some(v.parse::<usize>().map_err(|_| {
                                format!("{p}:{m}: {key}: rows {v:?} is not a count")
                            })?)
                    }
                    "cols" => {
                        cols =
                            Some(v.parse::<usize>().map_err(|_| {
                                format!("{p}:{m}: {key}: cols {v:?} is not a count")
                            })?)
                    }
                    "dt" => dt = Some(v.to_string()),
                    "data" => {
                        let mut s = v.to_string();
                        while !s.contains(']') {
                            let Some((_, more)) = lines.next() else {
                                return Err(format!("{p}: {key}: data list is not closed with ]"));
                            };
                            s.push(' ');
                            s.push_str(more.trim());
                        }
                        let inner = s
                            .trim()
                            .strip_prefix('[')
                            .and_then(|s| s.strip_suffix(']'))
                            .ok_or_else(|| format!("{p}:{m}: {key}: data is not a [ ... ] list"))?;
                        let mut vals = Vec::new();
                        for x in inner.split(',').map(str::trim).filter(|x| !x.is_empty()) {
                            let v: f64 = x
                                .parse()
                                .map_err(|_| format!("{p}:{m}: {key}: {x:?} is not a number"))?;
                            vals.push(v);
                        }
                        data = Some(vals);
                    }
                    other => return Err(format!("{p}:{m}: {key}: unknown matrix field {other:?}")),
                }
            }
            let (Some(rows), Some(cols), Some(dt), Some(data)) = (rows, cols, dt, data) else {
                return Err(format!(
                    "{p}:{n}: {key}: matrix needs rows, cols, dt and data"
                ));
            };
            if data.len() != rows * cols {
                return Err(format!(
                    "{p}:{n}: {key}: {rows}x{cols} matrix has {} elements",
                    data.len()
                ));
            }
            fs.matrices.insert(
                key,
                Matrix {
                    rows,
                    cols,
                    dt,
                    data,
                },
            );
        } else if val.is_empty() {
            return Err(format!(
                "{p}:{n}: {key}: nested maps other than !!opencv-matrix are not supported"
            ));
        } else {
            fs.scalars.insert(key, val.trim_matches('"').to_string());
        }
    }
    Ok(fs)
}

fn mat3(fs: &FileStorage, key: &str, p: &str) -> Result<[[f64; 3]; 3], String> {
    let m = fs
        .matrices
        .get(key)
        .ok_or_else(|| format!("{p}: no matrix {key}"))?;
    if (m.rows, m.cols) != (3, 3) {
        return Err(format!("{p}: {key} is {}x{}, expected 3x3", m.rows, m.cols));
    }
    let d = &m.data;
    Ok([[d[0], d[1], d[2]], [d[3], d[4], d[5]], [d[6], d[7], d[8]]])
}

fn dist(fs: &FileStorage, key: &str, p: &str) -> Result<[f64; 5], String> {
    let m = fs
        .matrices
        .get(key)
        .ok_or_else(|| format!("{p}: no matrix {key}"))?;
    let d = &m.data;
    if m.rows.min(m.cols) != 1 || !matches!(d.len(), 4 | 5 | 8 | 12 | 14) {
        return Err(format!(
            "{p}: {key} is {}x{}, expected a 1x5 (or 1x4/8/12/14) vector",
            m.rows, m.cols
        ));
    }
    if let Some(x) = d.iter().skip(5).find(|x| **x != 0.0) {
        return Err(format!(
            "{p}: {key} uses the rational/prism/tilt model (coefficient {x} beyond k3); gesticam \
             supports k1, k2, p1, p2, k3 only"
        ));
    }
    Ok([d[0], d[1], d[2], d[3], d.get(4).copied().unwrap_or(0.0)])
}

impl OpenCvStereo {
    /// Extracts `M1, D1, M2, D2, R, T` from one or more parsed files (later files win).
    pub fn from_files(files: &[(FileStorage, &Path)]) -> Result<OpenCvStereo, String> {
        let mut all = FileStorage::default();
        for (f, _) in files {
            all.matrices.extend(f.matrices.clone());
            all.scalars.extend(f.scalars.clone());
        }
        let names: Vec<String> = files.iter().map(|(_, p)| p.display().to_string()).collect();
        let p = names.join(" + ");
        let t = all
            .matrices
            .get("T")
            .ok_or_else(|| format!("{p}: no matrix T"))?;
        if t.data.len() != 3 {
            return Err(format!("{p}: T has {} elements, expected 3", t.data.len()));
        }
        Ok(OpenCvStereo {
            m1: mat3(&all, "M1", &p)?,
            d1: dist(&all, "D1", &p)?,
            m2: mat3(&all, "M2", &p)?,
            d2: dist(&all, "D2", &p)?,
            r: mat3(&all, "R", &p)?,
            t: [t.data[0], t.data[1], t.data[2]],
        })
    }

    /// Reads one or more files (e.g. `intrinsics.yml extrinsics.yml`).
    pub fn load(paths: &[&Path]) -> Result<OpenCvStereo, String> {
        let mut files = Vec::new();
        for &path in paths {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            files.push((parse(&text, path)?, path));
        }
        OpenCvStereo::from_files(&files)
    }
}

impl OpenCvStereo {
    /// The rig of an OpenCV calibration whose `T` is in mm, for images of `width × height`.
    /// The world frame is the left camera's, as in [`crate::rig_file::rig_from_stereo`].
    pub fn to_rig(
        &self,
        width: u16,
        height: u16,
        left_height_above_floor_mm: f32,
    ) -> Result<StereoRig, CameraError> {
        let k = |m: &[[f64; 3]; 3], d: &[f64; 5]| Intrinsics {
            fx: m[0][0] as f32,
            fy: m[1][1] as f32,
            cx: m[0][2] as f32,
            cy: m[1][2] as f32,
            skew: m[0][1] as f32,
            distortion: Distortion::from_array(d.map(|x| x as f32)),
            width,
            height,
        };
        let mut r = [[0.0f32; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.r[i][j] as f32;
            }
        }
        if !left_height_above_floor_mm.is_finite() {
            return Err(CameraError::NonFinite("left_height_above_floor_mm"));
        }
        Ok(StereoRig {
            left: Camera::new(k(&self.m1, &self.d1), Extrinsics::IDENTITY)?,
            right: Camera::new(
                k(&self.m2, &self.d2),
                Extrinsics {
                    rotation: Mat3 { m: r },
                    translation_mm: Vec3::new(self.t[0] as f32, self.t[1] as f32, self.t[2] as f32),
                },
            )?,
            left_height_above_floor_mm,
        })
    }

    /// OpenCV's form of a rig: the right camera relative to the left (`T` in mm).
    pub fn from_rig(rig: &StereoRig) -> OpenCvStereo {
        let km = |c: &Camera| {
            let k = c.intrinsics();
            [
                [k.fx as f64, k.skew as f64, k.cx as f64],
                [0.0, k.fy as f64, k.cy as f64],
                [0.0, 0.0, 1.0],
            ]
        };
        let kd = |c: &Camera| c.intrinsics().distortion.to_array().map(|x| x as f64);
        // Relative pose: X_r = R_r R_lᵀ X_l + (T_r − R_r R_lᵀ T_l).
        let (el, er) = (rig.left.extrinsics(), rig.right.extrinsics());
        let m64 = |m: &Mat3| nalgebra::Matrix3::from_fn(|i, j| m.m[i][j] as f64);
        let v64 = |v: &Vec3| nalgebra::Vector3::new(v.x as f64, v.y as f64, v.z as f64);
        let rel = m64(&er.rotation) * m64(&el.rotation).transpose();
        let t = v64(&er.translation_mm) - rel * v64(&el.translation_mm);
        OpenCvStereo {
            m1: km(&rig.left),
            d1: kd(&rig.left),
            m2: km(&rig.right),
            d2: kd(&rig.right),
            r: [0, 1, 2].map(|i| [0, 1, 2].map(|j| rel[(i, j)])),
            t: [t[0], t[1], t[2]],
        }
    }
}

/// A number as C's `%.16e` (what OpenCV writes).
fn c_exp(x: f64) -> String {
    let s = format!("{x:.16e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let (sign, digits) = match e.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', e),
            };
            format!("{m}e{sign}{digits:0>2}")
        }
        None => s,
    }
}

fn write_matrix(out: &mut String, key: &str, rows: usize, cols: usize, data: &[f64]) {
    out.push_str(&format!(
        "{key}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ "
    ));
    let items: Vec<String> = data.iter().map(|&x| c_exp(x)).collect();
    for (i, chunk) in items.chunks(2).enumerate() {
        if i > 0 {
            out.push_str(",\n       ");
        }
        out.push_str(&chunk.join(", "));
    }
    out.push_str(" ]\n");
}

/// The stereo calibration as FileStorage YAML (`M1, D1, M2, D2, R, T`, doubles).
pub fn to_yaml(s: &OpenCvStereo) -> String {
    let mut out = String::from("%YAML:1.0\n---\n");
    let flat = |m: &[[f64; 3]; 3]| m.iter().flatten().copied().collect::<Vec<f64>>();
    write_matrix(&mut out, "M1", 3, 3, &flat(&s.m1));
    write_matrix(&mut out, "D1", 1, 5, &s.d1);
    write_matrix(&mut out, "M2", 3, 3, &flat(&s.m2));
    write_matrix(&mut out, "D2", 1, 5, &s.d2);
    write_matrix(&mut out, "R", 3, 3, &flat(&s.r));
    write_matrix(&mut out, "T", 3, 1, &s.t);
    out
}

/// One camera's calibration as FileStorage YAML with the keys of OpenCV's `calibration` sample
/// (`image_width`, `image_height`, `camera_matrix`, `distortion_coefficients`,
/// `avg_reprojection_error`).
pub fn to_yaml_camera(width: u32, height: u32, k: &IntrinsicParams, rms_px: f64) -> String {
    let mut out = format!("%YAML:1.0\n---\nimage_width: {width}\nimage_height: {height}\n");
    write_matrix(
        &mut out,
        "camera_matrix",
        3,
        3,
        &[k.fx, k.skew, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
    );
    write_matrix(&mut out, "distortion_coefficients", 1, 5, &k.distortion);
    out.push_str(&format!("avg_reprojection_error: {}\n", c_exp(rms_px)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "%YAML:1.0\n---\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 5.3606537522950304e+02, 0., 3.4237039758300085e+02, 0.,\n       5.36e+02, 2.35e+02, 0., 0., 1. ]\nD1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -2.6e-01, -4.6e-02, 1.8e-03, -3.1e-04, 2.5e-01 ]\nM2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 542., 0., 328., 0., 541., 246., 0., 0., 1. ]\nD2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.28, 0.1, 0., 0.001, 0. ]\nnframes: 13\nR: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\nT: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -100.14, 1.16, -0.01 ]\n";

    #[test]
    fn import_export_import_is_exact() {
        let fs = parse(SAMPLE, Path::new("s.yml")).unwrap();
        assert_eq!(fs.scalars["nframes"], "13");
        let s = OpenCvStereo::from_files(&[(fs, Path::new("s.yml"))]).unwrap();
        assert_eq!(s.m1[0][0], 536.065_375_229_503);
        assert_eq!(s.t, [-100.14, 1.16, -0.01]);
        let text = to_yaml(&s);
        let back = OpenCvStereo::from_files(&[(
            parse(&text, Path::new("o.yml")).unwrap(),
            Path::new("o.yml"),
        )])
        .unwrap();
        assert_eq!(back, s);
        assert_eq!(to_yaml(&back), text);
        assert!(
            text.contains("   data: [ 5.36065375229503")
                && text.contains("e+02, 0.0000000000000000e+00,"),
            "{text}"
        );
    }

    #[test]
    fn malformed_yaml_names_file_and_problem() {
        let cases = [
            ("M1: 3\n", "no %YAML"),
            (
                "%YAML:1.0\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1, 2 ]\n",
                "3x3 matrix has 2 elements",
            ),
            (
                "%YAML:1.0\nM1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1, 2,\n",
                "not closed",
            ),
            ("%YAML:1.0\nM1: !!opencv-matrix\n   rows: x\n", "rows \"x\""),
            (
                "%YAML:1.0\nM1: !!opencv-matrix\n   rows: 1\n   cols: 1\n   dt: d\n   data: [ q ]\n",
                "\"q\" is not a number",
            ),
            ("%YAML:1.0\njust text\n", "expected `key: value`"),
        ];
        for (t, want) in cases {
            let e = parse(t, Path::new("bad.yml")).unwrap_err();
            assert!(
                e.starts_with("bad.yml") && e.contains(want),
                "{e} (wanted {want})"
            );
        }
        let only_m1 = parse(&SAMPLE.replace("T:", "X:"), Path::new("c.yml")).unwrap();
        let e = OpenCvStereo::from_files(&[(only_m1, Path::new("c.yml"))]).unwrap_err();
        assert!(e.contains("c.yml") && e.contains("no matrix T"), "{e}");
    }
}
