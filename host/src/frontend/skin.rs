//! `gesticam skin train|eval|cv`: the Bayes P(skin | Y band, U, V) model from the UCI table or
//! from marked images, its scores, block cross-validation beside the plain 32x32 P(skin | U, V)
//! histogram, and the nested selection of bands, smoothing and threshold.

use crate::frontend::color::rgb_to_yuv;
use anyhow::{Context, Result, bail};
use gesticam_core::skin::{BAND_BINS, BINS, SKIN_BLOB_MAX_BYTES, SkinModel, bin};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One labelled colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sample {
    /// Luma Y.
    pub y: u8,
    /// Chroma U.
    pub u: u8,
    /// Chroma V.
    pub v: u8,
    /// Skin or not.
    pub skin: bool,
}

/// One row of a UCI "Skin Segmentation" table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableRow {
    /// The colour, `[R, G, B]`.
    pub rgb: [u8; 3],
    /// Skin or not.
    pub skin: bool,
}

/// Reads a UCI "Skin Segmentation" table as chroma samples (see [`load_table_rows`]).
pub fn load_table(path: &Path) -> Result<Vec<Sample>> {
    Ok(load_table_rows(path)?
        .into_iter()
        .map(|r| {
            let (y, u, v) = rgb_to_yuv(r.rgb[0], r.rgb[1], r.rgb[2]);
            Sample {
                y,
                u,
                v,
                skin: r.skin,
            }
        })
        .collect())
}

/// Reads a UCI "Skin Segmentation" table: `B<TAB>G<TAB>R<TAB>label` per line (1 = skin,
/// 2 = non-skin), LF or CRLF. Rows keep file order.
pub fn load_table_rows(path: &Path) -> Result<Vec<TableRow>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 4 {
            bail!(
                "{}:{}: {} fields, expected 4 (B G R label)",
                path.display(),
                i + 1,
                f.len()
            );
        }
        let n = |s: &str, what: &str| -> Result<u8> {
            s.parse::<u8>().map_err(|_| {
                anyhow::anyhow!("{}:{}: {what} {s:?} is not 0..255", path.display(), i + 1)
            })
        };
        let (b, g, r) = (n(f[0], "B")?, n(f[1], "G")?, n(f[2], "R")?);
        let skin = match f[3] {
            "1" => true,
            "2" => false,
            other => bail!(
                "{}:{}: label {other:?} is neither 1 (skin) nor 2 (non-skin)",
                path.display(),
                i + 1
            ),
        };
        out.push(TableRow {
            rgb: [r, g, b],
            skin,
        });
    }
    if out.is_empty() {
        bail!("{}: no rows", path.display());
    }
    Ok(out)
}

/// Samples from marked images: for each image in `images`, the PNG of the same stem in `masks`
/// (255 skin, 0 non-skin, 128 unmarked — skipped; any other value is an error).
pub fn load_marked(images: &Path, masks: &Path) -> Result<Vec<Sample>> {
    let mut out = Vec::new();
    for img_path in crate::frontend::frames::image_files(images)? {
        let stem = img_path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mask_path = masks.join(format!("{stem}.png"));
        let img = crate::frontend::frames::load_image_rgb(&img_path)?;
        let mask = crate::frontend::frames::load_image_luma(&mask_path)
            .with_context(|| format!("the mask of {}", img_path.display()))?;
        if img.dimensions() != mask.dimensions() {
            bail!(
                "{}: mask is {:?}, image is {:?}",
                mask_path.display(),
                mask.dimensions(),
                img.dimensions()
            );
        }
        for (p, m) in img.pixels().zip(mask.pixels()) {
            let skin = match m.0[0] {
                255 => true,
                0 => false,
                128 => continue,
                v => bail!(
                    "{}: value {v}; masks hold 255 (skin), 0 (non-skin), 128 (unmarked)",
                    mask_path.display()
                ),
            };
            let (y, u, v) = rgb_to_yuv(p.0[0], p.0[1], p.0[2]);
            out.push(Sample { y, u, v, skin });
        }
    }
    if out.is_empty() {
        bail!("{}: no marked pixels", masks.display());
    }
    Ok(out)
}

/// How a skin model is trained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkinTrain {
    /// Luminance bands, each with its own chroma histogram: 1, 2 or 4. Default 4.
    pub bands: u8,
    /// The counts of each bin are summed over the (2r + 1)² chroma bins around it (same band)
    /// before the ratio, so sparse bins borrow from their neighbours: r in 0..=3. Default 1.
    pub smooth_radius: u8,
}

impl Default for SkinTrain {
    fn default() -> Self {
        SkinTrain::DEFAULT
    }
}

impl SkinTrain {
    /// 4 bands, radius 1: chosen by `gesticam skin cv --select` (nested block CV) in all 5 outer
    /// folds of the UCI dev table. The tracker keeps [`SkinTrain::THESIS`]
    /// (`track_cmd::TRACKER_SKIN`; BENCHMARKS.md, "3D tracking").
    pub const DEFAULT: SkinTrain = SkinTrain {
        bands: 4,
        smooth_radius: 1,
    };

    /// The thesis's (and Argyros–Lourakis's) model: one P(skin | U, V) histogram, no smoothing.
    pub const THESIS: SkinTrain = SkinTrain {
        bands: 1,
        smooth_radius: 0,
    };

    /// Checks the ranges.
    pub fn check(&self) -> Result<()> {
        if ![1, 2, 4].contains(&self.bands) {
            bail!("skin bands {}: expected 1, 2 or 4", self.bands);
        }
        if self.smooth_radius > 3 {
            bail!("skin smooth_radius {}: expected 0..=3", self.smooth_radius);
        }
        Ok(())
    }
}

/// Trains P(skin | band, bin) from samples.
pub fn train(samples: &[Sample], t: &SkinTrain) -> Result<SkinModel> {
    t.check()?;
    let bands = t.bands as usize;
    let n = bands * BAND_BINS;
    let mut skin = vec![0u32; n];
    let mut all = vec![0u32; n];
    for s in samples {
        let b = ((s.y as usize * bands) >> 8) * BAND_BINS + bin(s.u, s.v);
        all[b] += 1;
        skin[b] += s.skin as u32;
    }
    let r = t.smooth_radius as isize;
    if r > 0 {
        let smooth = |c: &[u32]| -> Vec<u32> {
            let mut out = vec![0u32; n];
            for band in 0..bands {
                for iu in 0..BINS as isize {
                    for iv in 0..BINS as isize {
                        let mut sum = 0u32;
                        for du in -r..=r {
                            for dv in -r..=r {
                                let (u, v) = (iu + du, iv + dv);
                                if (0..BINS as isize).contains(&u)
                                    && (0..BINS as isize).contains(&v)
                                {
                                    sum += c[band * BAND_BINS + u as usize * BINS + v as usize];
                                }
                            }
                        }
                        out[band * BAND_BINS + iu as usize * BINS + iv as usize] = sum;
                    }
                }
            }
            out
        };
        skin = smooth(&skin);
        all = smooth(&all);
    }
    SkinModel::from_counts(t.bands, &skin, &all).map_err(|e| anyhow::anyhow!("{e}"))
}

/// Classification scores.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Scores {
    /// (TP + TN) / all.
    pub accuracy: f64,
    /// TP / (TP + FP).
    pub precision: f64,
    /// TP / (TP + FN).
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
}

/// Confusion counts `(tp, fp, tn, fn)` of `model` at `threshold` on `samples`.
pub fn confusion(model: &SkinModel, samples: &[Sample], threshold: f32) -> (u64, u64, u64, u64) {
    let (mut tp, mut fp, mut tn, mut fneg) = (0, 0, 0, 0);
    for s in samples {
        let pred = model.probability(s.y, s.u, s.v) >= threshold;
        match (pred, s.skin) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, false) => tn += 1,
            (false, true) => fneg += 1,
        }
    }
    (tp, fp, tn, fneg)
}

/// Scores from confusion counts.
pub fn scores((tp, fp, tn, fneg): (u64, u64, u64, u64)) -> Scores {
    let p = tp as f64 / (tp + fp).max(1) as f64;
    let r = tp as f64 / (tp + fneg).max(1) as f64;
    Scores {
        accuracy: (tp + tn) as f64 / (tp + fp + tn + fneg).max(1) as f64,
        precision: p,
        recall: r,
        f1: if p + r > 0.0 {
            2.0 * p * r / (p + r)
        } else {
            0.0
        },
    }
}

/// The block folds of `samples`: the skin rows and the non-skin rows are each cut into `folds`
/// consecutive blocks (neighbouring rows are near-duplicates, so blocks keep them together);
/// fold `i` tests on block `i` of both and trains on the rest. Returns `(train, test)` per fold.
pub fn block_folds(samples: &[Sample], folds: usize) -> Result<Vec<(Vec<Sample>, Vec<Sample>)>> {
    if folds < 2 {
        bail!("need at least 2 folds");
    }
    let skin: Vec<Sample> = samples.iter().copied().filter(|s| s.skin).collect();
    let non: Vec<Sample> = samples.iter().copied().filter(|s| !s.skin).collect();
    if skin.len() < folds || non.len() < folds {
        bail!(
            "{} skin and {} non-skin rows cannot make {folds} folds",
            skin.len(),
            non.len()
        );
    }
    let block = |v: &[Sample], i: usize| (v.len() * i / folds, v.len() * (i + 1) / folds);
    Ok((0..folds)
        .map(|i| {
            let (s0, s1) = block(&skin, i);
            let (n0, n1) = block(&non, i);
            let mut tr: Vec<Sample> = skin[..s0].to_vec();
            tr.extend_from_slice(&skin[s1..]);
            tr.extend_from_slice(&non[..n0]);
            tr.extend_from_slice(&non[n1..]);
            let mut te: Vec<Sample> = skin[s0..s1].to_vec();
            te.extend_from_slice(&non[n0..n1]);
            (tr, te)
        })
        .collect())
}

fn add(a: (u64, u64, u64, u64), b: (u64, u64, u64, u64)) -> (u64, u64, u64, u64) {
    (a.0 + b.0, a.1 + b.1, a.2 + b.2, a.3 + b.3)
}

/// Block cross-validation (see [`block_folds`]) of models trained with `t`, classified at
/// `threshold`. Returns per-fold scores and the scores of the pooled confusion counts.
pub fn cross_validate(
    samples: &[Sample],
    folds: usize,
    threshold: f32,
    t: &SkinTrain,
) -> Result<(Vec<Scores>, Scores)> {
    let mut per = Vec::new();
    let mut pooled = (0, 0, 0, 0);
    for (tr, te) in block_folds(samples, folds)? {
        let c = confusion(&train(&tr, t)?, &te, threshold);
        pooled = add(pooled, c);
        per.push(scores(c));
    }
    Ok((per, scores(pooled)))
}

/// The grid [`select`] searches: bands, smoothing radius, threshold.
pub const SELECT_BANDS: [u8; 3] = [1, 2, 4];
/// Smoothing radii [`select`] tries.
pub const SELECT_SMOOTH: [u8; 3] = [0, 1, 2];
/// Thresholds [`select`] tries.
pub const SELECT_THRESHOLDS: [f32; 5] = [0.3, 0.4, 0.5, 0.6, 0.7];

/// What one outer fold of [`select`] chose, and its inner-CV F1.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Selection {
    /// The training settings chosen.
    pub train: SkinTrain,
    /// The threshold chosen.
    pub threshold: f32,
    /// Pooled F1 of the inner folds for that choice.
    pub inner_f1: f64,
}

/// Nested block cross-validation: in each of `folds` outer folds, bands, smoothing and threshold
/// are chosen by `inner`-fold block CV on the outer training rows alone (highest pooled F1; ties
/// go to fewer bands, less smoothing, the threshold nearer 0.5), then scored on the outer test
/// block. Returns per-fold choices and scores, and the pooled outer scores.
pub fn select(
    samples: &[Sample],
    folds: usize,
    inner: usize,
) -> Result<(Vec<(Selection, Scores)>, Scores)> {
    let mut out = Vec::new();
    let mut pooled = (0, 0, 0, 0);
    for (tr, te) in block_folds(samples, folds)? {
        let inner_folds = block_folds(&tr, inner)?;
        let mut best: Option<(f64, Selection)> = None;
        for &bands in &SELECT_BANDS {
            for &smooth_radius in &SELECT_SMOOTH {
                let t = SkinTrain {
                    bands,
                    smooth_radius,
                };
                let mut c = [(0, 0, 0, 0); SELECT_THRESHOLDS.len()];
                for (itr, ite) in &inner_folds {
                    let m = train(itr, &t)?;
                    for (ci, &th) in c.iter_mut().zip(&SELECT_THRESHOLDS) {
                        *ci = add(*ci, confusion(&m, ite, th));
                    }
                }
                let mut order: Vec<usize> = (0..SELECT_THRESHOLDS.len()).collect();
                order.sort_by(|&a, &b| {
                    let d = |i: usize| (SELECT_THRESHOLDS[i] - 0.5).abs();
                    d(a).total_cmp(&d(b))
                });
                for i in order {
                    let f1 = scores(c[i]).f1;
                    if best.as_ref().is_none_or(|(b, _)| f1 > *b) {
                        best = Some((
                            f1,
                            Selection {
                                train: t,
                                threshold: SELECT_THRESHOLDS[i],
                                inner_f1: f1,
                            },
                        ));
                    }
                }
            }
        }
        let (_, sel) = best.ok_or_else(|| anyhow::anyhow!("empty selection grid"))?;
        let c = confusion(&train(&tr, &sel.train)?, &te, sel.threshold);
        pooled = add(pooled, c);
        out.push((sel, scores(c)));
    }
    Ok((out, scores(pooled)))
}

/// Writes a model blob.
pub fn save_model(path: &Path, m: &SkinModel) -> Result<()> {
    let mut buf = [0u8; SKIN_BLOB_MAX_BYTES];
    let n = m
        .to_postcard(&mut buf)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    crate::output::write_atomic(path, &buf[..n])
}

/// Reads a model blob.
pub fn load_model(path: &Path) -> Result<SkinModel> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    SkinModel::from_postcard(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_errors_name_file_and_line() {
        let dir = std::env::temp_dir().join(format!("gesticam-skin-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("t.txt");
        std::fs::write(&p, "74\t85\t123\t1\r\n74\t85\t3\r\n").unwrap();
        let e = load_table(&p).unwrap_err().to_string();
        assert!(e.contains("t.txt:2") && e.contains("3 fields"), "{e}");
        std::fs::write(&p, "74\t85\t123\t7\n").unwrap();
        assert!(load_table(&p).unwrap_err().to_string().contains("label"));
        std::fs::write(&p, "300\t85\t123\t1\n").unwrap();
        assert!(load_table(&p).unwrap_err().to_string().contains("B"));
        std::fs::write(&p, b"GCSK\x01").unwrap();
        assert!(load_model(&p).unwrap_err().to_string().contains("t.txt"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
