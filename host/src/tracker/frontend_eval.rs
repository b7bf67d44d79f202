//! The front end on rendered scenes: does each camera find the head and both hands as separate
//! skin hypotheses in the frames where they show and are apart?
//!
//! A region (the face, each hand) *shows* in a camera when at least `min_pixels` of its skin
//! are in the image (0.015 % of the image, at least 6: 12 pixels at 320x240); three regions are
//! *apart* when every pair's skin centroids are at least `apart` (0.06 of the image width)
//! apart. Such a frame is *found* when three distinct hypotheses have their centres within
//! `apart` of the three centroids (matched greedily, nearest first). Dropped frames and frames
//! without a person are not counted.

use super::scenes::{Scene, StereoSequence};
use crate::frontend::background::ModelKind;
use crate::synth::output::SKIN_REGIONS;
use anyhow::{Context, Result};
use gesticam_core::hypotheses::Hypothesis;
use gesticam_core::image::YuyvFrame;
use gesticam_core::pipeline::frontend::{FrontEnd, FrontEndBuffers, FrontEndParams};
use gesticam_core::skin::SkinModel;
use serde::Serialize;

/// Lent buffers of one camera's front end, owned.
pub struct OwnedBuffers {
    model: Vec<u16>,
    masks: Vec<u8>,
    labels: Vec<u16>,
    parent: Vec<u16>,
    area: Vec<u32>,
}

impl OwnedBuffers {
    /// Buffers for a front end of `K` modes, `C` channels, tiles of `L` at `w × h`.
    pub fn new<const K: usize, const C: usize, const L: usize>(w: u16, h: u16) -> OwnedBuffers {
        let (m, b, l, s) = FrontEnd::<K, C, L>::lens(w, h);
        OwnedBuffers {
            model: vec![0; m],
            masks: vec![0; b],
            labels: vec![0; l],
            parent: vec![0; s],
            area: vec![0; s],
        }
    }

    /// The buffers lent.
    pub fn lend(&mut self) -> FrontEndBuffers<'_> {
        FrontEndBuffers {
            model: &mut self.model,
            masks: &mut self.masks,
            labels: &mut self.labels,
            parent: &mut self.parent,
            area: &mut self.area,
        }
    }
}

/// The front end's score on a scene.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FrontEndReport {
    /// Camera frames where head and both hands show and are apart.
    pub counted: u64,
    /// Of those, the frames where three distinct hypotheses sit on them.
    pub found: u64,
    /// `found / counted`.
    pub found_share: f64,
    /// Camera frames with a person, not dropped.
    pub frames: u64,
    /// Per region: camera frames it showed in, and in how many a hypothesis sat on it.
    pub per_region: Vec<(String, u64, u64)>,
    /// Milliseconds per stereo frame of the two front ends (one thread).
    pub ms_per_stereo_frame: f64,
    /// Per region: the median distance (mm) from its joint (head, hand) of the point its two
    /// skin centroids triangulate to — what locating by blob centroids can reach at best.
    pub centroid_triangulation_mm: Vec<(String, f64)>,
    /// The same with the hypotheses matched to the regions in both cameras.
    pub hypothesis_triangulation_mm: Vec<(String, f64)>,
}

/// Greedy one-to-one matching of targets to hypothesis centres within `radius`: which targets
/// got one.
pub fn match_targets(targets: &[[f32; 2]], hyps: &[Hypothesis], radius: f32) -> Vec<bool> {
    let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
    for (i, t) in targets.iter().enumerate() {
        for (j, h) in hyps.iter().enumerate() {
            let d = ((h.ellipse.cx - t[0]).powi(2) + (h.ellipse.cy - t[1]).powi(2)).sqrt();
            if d <= radius {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut ti, mut hj) = (vec![false; targets.len()], vec![false; hyps.len()]);
    for (_, i, j) in pairs {
        if !ti[i] && !hj[j] {
            ti[i] = true;
            hj[j] = true;
        }
    }
    ti
}

/// The left camera's frame with the front end's view drawn on it: foreground tinted blue, skin
/// probability in red, each hypothesis a yellow cross and its ellipse's box, each shown skin
/// region's true centroid a green cross.
fn draw_frontend<const K: usize, const C: usize, const L: usize>(
    yuyv: &[u8],
    fe: &FrontEnd<'_, K, C, L>,
    truth: &crate::synth::output::TruthFrame,
) -> Result<image::RgbImage> {
    let (w, h) = fe.size();
    let (w, h) = (w as usize, h as usize);
    let mut img = crate::synth::output::yuyv_to_rgb(yuyv, w, h);
    let fg = fe.foreground().map_err(|e| anyhow::anyhow!("{e}"))?;
    let sp = fe.skin_probability().map_err(|e| anyhow::anyhow!("{e}"))?;
    for y in 0..h {
        for x in 0..w {
            let (f, p) = (
                fg.get(x as u16, y as u16).unwrap_or(0),
                sp.get(x as u16, y as u16).unwrap_or(0),
            );
            let px = img.get_pixel_mut(x as u32, y as u32);
            if f == 255 {
                px.0[2] = px.0[2].saturating_add(60);
            }
            if p >= 64 {
                px.0[0] = px.0[0].max(p);
            }
        }
    }
    let cross = |img: &mut image::RgbImage, c: [f32; 2], r: f32, col: [u8; 3]| {
        crate::synth::output::line(img, [c[0] - r, c[1]], [c[0] + r, c[1]], col);
        crate::synth::output::line(img, [c[0], c[1] - r], [c[0], c[1] + r], col);
    };
    for hy in fe.hypotheses() {
        let e = hy.ellipse;
        cross(&mut img, [e.cx, e.cy], 4.0, [255, 255, 0]);
        let (sx, sy) = (2.0 * e.cxx.max(0.0).sqrt(), 2.0 * e.cyy.max(0.0).sqrt());
        let (a, b) = ([e.cx - sx, e.cy - sy], [e.cx + sx, e.cy + sy]);
        for (p, q) in [
            (a, [b[0], a[1]]),
            ([b[0], a[1]], b),
            (b, [a[0], b[1]]),
            ([a[0], b[1]], a),
        ] {
            crate::synth::output::line(&mut img, p, q, [255, 255, 0]);
        }
    }
    if let Some(r) = &truth.skin_regions {
        for reg in r.left.values() {
            if let Some(c) = reg.centroid {
                cross(&mut img, c, 3.0, [0, 255, 0]);
            }
        }
    }
    Ok(img)
}

#[allow(clippy::too_many_arguments)]
fn run_sequence<const K: usize, const C: usize, const L: usize>(
    rig: &gesticam_core::camera::StereoRig,
    tri_truth: &mut [Vec<f64>; 3],
    tri_hyp: &mut [Vec<f64>; 3],
    seq: &mut StereoSequence,
    skin: &SkinModel,
    params: &FrontEndParams,
    rep: &mut FrontEndReport,
    seconds: &mut f64,
    draw: Option<&std::path::Path>,
) -> Result<usize> {
    let (w, h) = seq.left.size();
    let mut bl = OwnedBuffers::new::<K, C, L>(w, h);
    let mut br = OwnedBuffers::new::<K, C, L>(w, h);
    let mut fl = FrontEnd::<K, C, L>::new(bl.lend(), w, h, skin.clone(), params)
        .map_err(|e| anyhow::anyhow!("front end: {e}"))?;
    let mut fr = FrontEnd::<K, C, L>::new(br.lend(), w, h, skin.clone(), params)
        .map_err(|e| anyhow::anyhow!("front end: {e}"))?;
    let min_pixels = ((w as f32 * h as f32 * 0.00015) as u32).max(6);
    let apart = 0.06 * w as f32;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut t = 0usize;
    let name = seq.name.clone();
    while seq.left.next_into(&mut a)? {
        if !seq.right.next_into(&mut b)? {
            anyhow::bail!("{name}: the right stream ends at frame {t}, the left goes on");
        }
        let t0 = std::time::Instant::now();
        let yl = YuyvFrame::packed(&a, w, h).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        let yr = YuyvFrame::packed(&b, w, h).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        fl.push(&yl)
            .map_err(|e| anyhow::anyhow!("{name}: frame {t}: {e}"))?;
        fr.push(&yr)
            .map_err(|e| anyhow::anyhow!("{name}: frame {t}: {e}"))?;
        *seconds += t0.elapsed().as_secs_f64();
        let truth = seq
            .truth
            .get(t)
            .with_context(|| format!("{name}: no truth for frame {t}"))?;
        if let Some(d) = draw.filter(|_| t.is_multiple_of(10)) {
            let p = d.join(format!("{name}.{t:05}.png"));
            draw_frontend(&a, &fl, truth)?
                .save(&p)
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
        if let (false, Some(_), Some(regions)) =
            (truth.dropped, &truth.joints_mm, &truth.skin_regions)
        {
            let joints = truth.joints_mm.as_ref();
            for (k, r) in SKIN_REGIONS.iter().enumerate() {
                let (Some(a), Some(b), Some(j)) = (
                    regions
                        .left
                        .get(*r)
                        .filter(|g| g.pixels >= min_pixels)
                        .and_then(|g| g.centroid),
                    regions
                        .right
                        .get(*r)
                        .filter(|g| g.pixels >= min_pixels)
                        .and_then(|g| g.centroid),
                    joints.and_then(|j| j.get(*r)),
                ) else {
                    continue;
                };
                let jv = gesticam_core::math::Vec3::from_array(*j);
                if let Ok((p, _)) = rig.triangulate(a, b) {
                    tri_truth[k].push(f64::from(p.sub(jv).norm()));
                }
                let near = |hs: &[Hypothesis], c: [f32; 2]| {
                    hs.iter()
                        .map(|h| {
                            (
                                ((h.ellipse.cx - c[0]).powi(2) + (h.ellipse.cy - c[1]).powi(2))
                                    .sqrt(),
                                h,
                            )
                        })
                        .filter(|(d, _)| *d <= apart)
                        .min_by(|x, y| x.0.total_cmp(&y.0))
                        .map(|(_, h)| [h.ellipse.cx, h.ellipse.cy])
                };
                if let (Some(ha), Some(hb)) = (near(fl.hypotheses(), a), near(fr.hypotheses(), b))
                    && let Ok((p, _)) = rig.triangulate(ha, hb)
                {
                    tri_hyp[k].push(f64::from(p.sub(jv).norm()));
                }
            }
            for (cam, fe) in [(&regions.left, &fl), (&regions.right, &fr)] {
                rep.frames += 1;
                let shown: Vec<(usize, [f32; 2])> = SKIN_REGIONS
                    .iter()
                    .enumerate()
                    .filter_map(|(k, r)| {
                        let reg = cam.get(*r)?;
                        (reg.pixels >= min_pixels).then_some((k, reg.centroid?))
                    })
                    .collect();
                let hyps = fe.hypotheses();
                let hit =
                    match_targets(&shown.iter().map(|s| s.1).collect::<Vec<_>>(), hyps, apart);
                for ((k, _), &ok) in shown.iter().zip(&hit) {
                    rep.per_region[*k].1 += 1;
                    rep.per_region[*k].2 += u64::from(ok);
                }
                let separate = shown.len() == 3
                    && (0..3).all(|i| {
                        (i + 1..3).all(|j| {
                            let (p, q) = (shown[i].1, shown[j].1);
                            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= apart
                        })
                    });
                if separate {
                    rep.counted += 1;
                    rep.found += u64::from(hit.iter().all(|&x| x));
                }
            }
        }
        t += 1;
    }
    seq.check_frames(t)?;
    Ok(t)
}

/// Runs both cameras' front ends over every sequence of `scene`.
pub fn eval(
    scene: &Scene,
    kind: ModelKind,
    skin: &SkinModel,
    params: &FrontEndParams,
    progress: bool,
    draw: Option<&std::path::Path>,
) -> Result<FrontEndReport> {
    if let Some(d) = draw {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let mut rep = FrontEndReport {
        per_region: SKIN_REGIONS.iter().map(|r| (r.to_string(), 0, 0)).collect(),
        ..FrontEndReport::default()
    };
    let bar = if progress {
        indicatif::ProgressBar::new(scene.names.len() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let (mut seconds, mut frames) = (0.0, 0usize);
    let (mut tt, mut th): ([Vec<f64>; 3], [Vec<f64>; 3]) = Default::default();
    for name in &scene.names {
        let mut seq = scene.sequence(name)?;
        frames += match kind {
            ModelKind::Host => run_sequence::<3, 3, 8>(
                &scene.rig,
                &mut tt,
                &mut th,
                &mut seq,
                skin,
                params,
                &mut rep,
                &mut seconds,
                draw,
            )?,
            ModelKind::Host5 => run_sequence::<5, 3, 8>(
                &scene.rig,
                &mut tt,
                &mut th,
                &mut seq,
                skin,
                params,
                &mut rep,
                &mut seconds,
                draw,
            )?,
            ModelKind::Board => run_sequence::<2, 1, 1>(
                &scene.rig,
                &mut tt,
                &mut th,
                &mut seq,
                skin,
                params,
                &mut rep,
                &mut seconds,
                draw,
            )?,
        };
        bar.inc(1);
    }
    bar.finish_and_clear();
    rep.found_share = rep.found as f64 / rep.counted.max(1) as f64;
    rep.ms_per_stereo_frame = 1e3 * seconds / frames.max(1) as f64;
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    for (k, r) in SKIN_REGIONS.iter().enumerate() {
        rep.centroid_triangulation_mm
            .push((r.to_string(), med(&mut tt[k])));
        rep.hypothesis_triangulation_mm
            .push((r.to_string(), med(&mut th[k])));
    }
    Ok(rep)
}
