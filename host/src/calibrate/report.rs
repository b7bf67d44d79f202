//! What a calibration reports: the Bouguet-style text, the `--json` object, and one picture
//! per view with the detected corners and their reprojections.

use super::Outcome;
use anyhow::{Context, Result, anyhow};
use gesticam_calib::draw;
use gesticam_calib::model::{IntrinsicParams, Pose, project, rotation_from_vector};
use gesticam_calib::mono::{CameraCalibration, View};
use serde_json::json;
use std::path::Path;

fn intr_json(k: &IntrinsicParams) -> serde_json::Value {
    json!({"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy, "skew": k.skew, "distortion": k.distortion})
}

/// The `--json` object: `cameras` (left first: `fx fy cx cy skew distortion rms uncertainty
/// per_view_rms warnings`, plus `views`), `stereo` for a pair (`rotation_vector`, `translation` in the
/// square's unit, `rms`, their 3σ and `per_view_rms`), and `failed` (`file`, `reason`).
pub fn report_json(o: &Outcome) -> serde_json::Value {
    let cams: Vec<serde_json::Value> = o
        .cameras
        .iter()
        .zip(&o.views)
        .map(|(c, v)| {
            let mut j = intr_json(&c.intrinsics);
            j["rms"] = json!(c.rms_px);
            j["uncertainty"] = intr_json(&c.uncertainty_3sigma);
            j["per_view_rms"] = json!(c.per_view_rms_px);
            j["warnings"] = json!(c.warnings);
            j["views"] = json!(v.iter().map(|v| v.name.clone()).collect::<Vec<_>>());
            j["image_size"] = json!([c.width, c.height]);
            j
        })
        .collect();
    let mut out = json!({ "cameras": cams });
    if let Some(s) = &o.stereo {
        out["stereo"] = json!({
            "rotation_vector": s.rotation_vector,
            "translation": s.translation,
            "rms": s.rms_px,
            "uncertainty": {"rotation_vector": s.rotation_vector_3sigma, "translation": s.translation_3sigma},
            "per_view_rms": s.per_view_rms_px,
        });
    }
    out["failed"] = json!(
        o.failures
            .iter()
            .map(|(f, r)| json!({"file": f.display().to_string(), "reason": r}))
            .collect::<Vec<_>>()
    );
    out
}

fn fmt_pair(a: f64, b: f64) -> String {
    format!("[ {a:9.3} {b:9.3} ]")
}

/// The human-readable report (Bouguet-style).
pub fn report_text(o: &Outcome) -> String {
    let mut s = String::new();
    let names = ["left", "right"];
    for (i, (c, v)) in o.cameras.iter().zip(&o.views).enumerate() {
        let k = &c.intrinsics;
        let u = &c.uncertainty_3sigma;
        let n: usize = v.iter().map(|v| v.object.len()).sum();
        let title = if o.stereo.is_some() {
            " (after stereo optimisation)"
        } else {
            ""
        };
        s += &format!(
            "\nCalibration results, {} camera{title}: {} views, {n} points, {}x{} images, uncertainties 3σ\n",
            names.get(i).unwrap_or(&"?"),
            v.len(),
            c.width,
            c.height
        );
        s += &format!(
            "  Focal length:     fc = {} ± {}\n",
            fmt_pair(k.fx, k.fy),
            fmt_pair(u.fx, u.fy)
        );
        s += &format!(
            "  Principal point:  cc = {} ± {}\n",
            fmt_pair(k.cx, k.cy),
            fmt_pair(u.cx, u.cy)
        );
        if c.options.estimate_skew {
            s += &format!("  Skew:             {:9.4} ± {:9.4} px\n", k.skew, u.skew);
        } else {
            s += "  Skew:             0 (fixed)\n";
        }
        let d = k.distortion;
        let du = u.distortion;
        s += &format!(
            "  Distortion:       kc = [ {:9.5} {:9.5} {:9.5} {:9.5} {:9.5} ]  (k1 k2 p1 p2 k3)\n                      ± [ {:9.5} {:9.5} {:9.5} {:9.5} {:9.5} ]\n",
            d[0], d[1], d[2], d[3], d[4], du[0], du[1], du[2], du[3], du[4]
        );
        s += &format!(
            "  Pixel error:      RMS {:.4} px\n  Per view RMS:\n",
            c.rms_px
        );
        for (vv, r) in v.iter().zip(&c.per_view_rms_px) {
            s += &format!("    {:8.4} px  {}\n", r, vv.name);
        }
    }
    if let Some(st) = &o.stereo {
        let t = st.translation;
        let tn = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        let (r, ru, tu) = (
            st.rotation_vector,
            st.rotation_vector_3sigma,
            st.translation_3sigma,
        );
        s += &format!(
            "\nStereo: right camera relative to left, X_right = R X_left + T ({} pairs)\n  Rotation vector:  om = [ {:9.5} {:9.5} {:9.5} ] ± [ {:9.5} {:9.5} {:9.5} ] rad\n  Translation:      T  = [ {:9.3} {:9.3} {:9.3} ] ± [ {:9.3} {:9.3} {:9.3} ] {}\n  Baseline:         |T| = {:.3} {}\n  Pixel error:      RMS {:.4} px (both cameras)\n",
            st.per_view_rms_px.len(),
            r[0],
            r[1],
            r[2],
            ru[0],
            ru[1],
            ru[2],
            t[0],
            t[1],
            t[2],
            tu[0],
            tu[1],
            tu[2],
            o.unit,
            tn,
            o.unit,
            st.rms_px
        );
    }
    if !o.detect_s.is_empty() {
        let mut ms: Vec<f64> = o.detect_s.iter().map(|s| 1e3 * s).collect();
        ms.sort_by(f64::total_cmp);
        let mean = ms.iter().sum::<f64>() / ms.len() as f64;
        s += &format!(
            "\nCorner detection: {} images, mean {mean:.2} ms, median {:.2} ms per image (1 thread)\n",
            ms.len(),
            ms[ms.len() / 2]
        );
    }
    if !o.failures.is_empty() {
        s += &format!("\n{} image(s) left out:\n", o.failures.len());
        for (_, why) in &o.failures {
            s += &format!("  {why}\n");
        }
    }
    s
}

fn reprojections(c: &CameraCalibration, v: &View, pose: &Pose) -> Vec<[f64; 2]> {
    let r = rotation_from_vector(pose.rotation_vector);
    v.object
        .iter()
        .filter_map(|o| project(&c.intrinsics, &r, &pose.translation, o))
        .collect()
}

pub(crate) fn draw_all(o: &Outcome, dir: &Path) -> Result<usize> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut n = 0;
    for (ci, (c, views)) in o.cameras.iter().zip(&o.views).enumerate() {
        for (vi, v) in views.iter().enumerate() {
            let Some(Some(img)) = o.images.get(ci).and_then(|x| x.get(vi)) else {
                continue;
            };
            let Some(pose) = c.poses.get(vi) else {
                continue;
            };
            let stem = img.file_stem().and_then(|s| s.to_str()).unwrap_or("view");
            let out = dir.join(format!("{stem}_corners.png"));
            draw::draw_view(img, &v.image, &reprojections(c, v, pose), o.cols, &out)
                .map_err(|e| anyhow!(e))?;
            n += 1;
        }
    }
    Ok(n)
}
