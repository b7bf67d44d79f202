//! The stereo scene simulator (`gesticam synth`): real recorded motion rendered through a
//! calibrated rig, with ground truth.
//!
//! MSRC-12 motion capture (real people moving) or the generator's thesis gestures drive an
//! articulated body sized from each skeleton's own limbs ([`body`]); skin colours come from the
//! skin rows of a UCI-format table (real skin); the person stands where the Kinect saw them
//! with the rig's left camera at the Kinect ([`placement`]); the background is a generated room
//! or real frames on a backdrop ([`room`]); every pixel is ray-cast through the core camera
//! model, distortion included ([`mod@render`]); and each sequence becomes two Y4M videos, a truth
//! file and a tagged recording ([`output`]). All randomness comes from the scene's seed.
//!
//! Per sequence `NAME` in the output folder: `NAME.left.y4m`, `NAME.right.y4m`,
//! `NAME.truth.jsonl` (one [`output::TruthFrame`] per line), `NAME.gcrec` (the skeleton's 42
//! features in body lengths with the tags, the recording format); and once `rig.toml` (the
//! rig as placed, its height above the floor included) and `scene.toml` (every setting).
//!
//! Guarantees: the same settings give byte-identical files; a joint's truth pixels are the
//! written rig's projection of its truth position; every failure is one line naming the file
//! or setting.

pub mod body;
pub mod motion;
pub mod output;
pub mod placement;
pub mod render;
pub mod room;
pub mod settings;

use self::body::{Appearance, draw_appearance, head_height, parts};
use self::motion::{Motion, Skeleton};
use self::output::{
    JOINT_NAMES, Sides, SkinRegion, TruthFrame, Y4mWriter, contact_sheet, side_by_side,
    skin_regions,
};
use self::placement::{Placement, Rigs, place_rig};
use self::render::{Exposure, Layers, View, noise_table, render, sensor};
use self::room::{Backdrop, Room, trace_room};
use self::settings::{BackgroundSource, DropMode, SceneSettings};
use crate::frontend::skin;
use crate::recognition::features::{FULL, PositionUnit, gesture_index, skeleton_features};
use crate::recognition::msrc12::{self, joint};
use crate::recognition::recording;
use crate::recognition::sequence::{Sequence, TagFrame};
use anyhow::{Context, Result, bail};
use gesticam_core::body::BodyFrame;
use gesticam_core::camera::StereoRig;
use gesticam_core::kinematics::{angles_from_points, swivel_angle};
use gesticam_core::math::Vec3;
use gesticam_core::skin::SkinModel;
use rand_core::SeedableRng;
use rand_pcg::Pcg32;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The Kinect joints the truth files carry, in [`output::JOINT_NAMES`]' order.
const TRUTH_KINECT: [usize; 9] = joint::TRACKED;

/// The `--rig` value naming the bundled rig: `host/config/rig.toml`, calibrated by `gesticam
/// calibrate` from Bouguet's 13 stereo chessboard pairs (../shared/data/calib/opencv-stereo,
/// 640x480, 30 mm squares), compiled into the binary.
pub const BUNDLED_RIG: &str = "bundled";

/// The bundled rig's TOML.
pub const BUNDLED_RIG_TOML: &str = include_str!("../../config/rig.toml");

/// The rig a settings' `rig` names: the bundled one, or a rig TOML file.
pub fn load_rig(path: &Path) -> Result<StereoRig> {
    if path == Path::new(BUNDLED_RIG) {
        return Ok(gesticam_calib::rig_file::from_toml(
            BUNDLED_RIG_TOML,
            Path::new("host/config/rig.toml"),
        )?);
    }
    gesticam_calib::rig_file::load_toml(path).map_err(|e| {
        anyhow::anyhow!("{e} (the rig must be a rig TOML from `gesticam calibrate --out`)")
    })
}

/// What a render produced.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    /// Sequences rendered.
    pub sequences: usize,
    /// Stereo frames rendered.
    pub frames: usize,
    /// Wall-clock seconds of rendering and writing (one thread).
    pub seconds: f64,
    /// Stereo frames per second.
    pub frames_per_second: f64,
    /// The names of the sequences.
    pub names: Vec<String>,
    /// The left camera's height above the floor, mm.
    pub camera_height_mm: f32,
}

/// Everything fixed for a scene: the rigs, the views with their backgrounds, the people.
struct Stage {
    rigs: Rigs,
    views: [View; 2],
    backdrop: Option<Backdrop>,
    place: Placement,
    /// Vertical shift per sequence putting its floor at the scene's floor, mm.
    shift: Vec<f32>,
    skin_rows: Vec<[u8; 3]>,
    skin_model: SkinModel,
}

/// The world position of a Kinect joint of sequence `k`.
fn world(place: &Placement, shift: f32, p: [f32; 3]) -> Vec3 {
    place.to_world(p).add(Vec3::new(0.0, shift, 0.0))
}

/// A skeleton shifted so that its floor is the scene's (the Kinect's `y` is up: a world shift
/// of `shift` mm down is `−shift / 1000` m in Kinect `y`).
fn shifted(s: &Skeleton, shift: f32) -> Skeleton {
    let mut out = *s;
    for j in out.iter_mut() {
        j[1] -= shift / 1000.0;
    }
    out
}

fn build_stage(s: &SceneSettings, motions: &[Motion]) -> Result<Stage> {
    let calibrated = load_rig(&s.rig)?;
    calibrated
        .check()
        .with_context(|| format!("{}: not a usable stereo rig", s.rig.display()))?;
    let sized = calibrated
        .scaled_to(s.size[0], s.size[1])
        .with_context(|| {
            format!(
                "{}: cannot scale to {}x{}",
                s.rig.display(),
                s.size[0],
                s.size[1]
            )
        })?;
    let place = Placement::new(s.camera_offset_mm, s.camera_rotation_deg);
    let floors: Vec<Option<f32>> = motions.iter().map(|m| place.floor_mm(&m.frames)).collect();
    let mut known: Vec<f32> = floors.iter().flatten().copied().collect();
    if known.is_empty() {
        bail!("no sequence has a skeleton to place");
    }
    known.sort_by(f32::total_cmp);
    let floor = known[known.len() / 2];
    let shift = floors
        .iter()
        .map(|f| f.map_or(0.0, |f| floor - f))
        .collect();
    let rigs = place_rig(&sized, &place, floor, s.rig_error_deg)?;
    let mut views = [View::new(rigs.render.left)?, View::new(rigs.render.right)?];
    let backdrop = match &s.background {
        BackgroundSource::Room => {
            let room = Room::new(floor, s.seed);
            for v in &mut views {
                trace_room(v, &room);
            }
            None
        }
        BackgroundSource::Image {
            path,
            distance_mm,
            width_mm,
        } => {
            let b = Backdrop::load(path, *distance_mm, *width_mm)?;
            for v in &mut views {
                b.map(v, floor);
            }
            Some(b)
        }
    };
    let table = skin::load_table_rows(&s.skin_table)?;
    let skin_rows: Vec<[u8; 3]> = table.iter().filter(|r| r.skin).map(|r| r.rgb).collect();
    if skin_rows.is_empty() {
        bail!(
            "{}: no skin rows (label 1) to draw skin colours from",
            s.skin_table.display()
        );
    }
    let samples = skin::load_table(&s.skin_table)?;
    // The clothes check: chroma never skin at any luminance (the one-band model).
    let skin_model = skin::train(&samples, &skin::SkinTrain::THESIS)?;
    Ok(Stage {
        rigs,
        views,
        backdrop,
        place,
        shift,
        skin_rows,
        skin_model,
    })
}

/// Share of a sequence's frames with a person in which the head or a shoulder may be out of
/// view (a recorded person who steps aside for a moment) before the placement is refused.
pub const MAX_OUT_OF_VIEW: f64 = 0.05;

/// Refuses a placement that leaves the person out of view: the head or a shoulder outside an
/// image (or behind a camera) in more than [`MAX_OUT_OF_VIEW`] of a sequence's frames. Hands
/// and elbows may leave the image, as raised arms do. The error names every joint and sequence
/// that left, with the first frames; shorter absences are printed as a note.
fn check_in_view(stage: &Stage, motions: &[Motion]) -> Result<()> {
    let rig = &stage.rigs.written;
    let mut missing: BTreeMap<(String, &str, &str), Vec<usize>> = BTreeMap::new();
    for (k, m) in motions.iter().enumerate() {
        for (t, s) in m.frames.iter().enumerate() {
            let Some(s) = s else { continue };
            for (name, j) in [
                ("head", joint::HEAD),
                ("shoulder_left", joint::SHOULDER_L),
                ("shoulder_right", joint::SHOULDER_R),
            ] {
                let p = world(&stage.place, stage.shift[k], s[j]);
                for (cam, c) in [("left", &rig.left), ("right", &rig.right)] {
                    let inside = c.project(p).is_ok_and(|[u, v]| {
                        let i = c.intrinsics();
                        u >= 0.0 && v >= 0.0 && u < f32::from(i.width) && v < f32::from(i.height)
                    });
                    if !inside {
                        missing
                            .entry((m.name.clone(), name, cam))
                            .or_default()
                            .push(t);
                    }
                }
            }
        }
    }
    let present: BTreeMap<&str, usize> = motions
        .iter()
        .map(|m| (m.name.as_str(), m.frames.iter().flatten().count()))
        .collect();
    let too_many = |seq: &str, n: usize| n as f64 > MAX_OUT_OF_VIEW * present[seq] as f64;
    for ((seq, j, cam), frames) in missing
        .iter()
        .filter(|((s, _, _), f)| !too_many(s, f.len()))
    {
        eprintln!(
            "note: {seq}: {j} out of the {cam} camera's view in {} of {} frames (from frame {})",
            frames.len(),
            present[seq.as_str()],
            frames[0]
        );
    }
    missing.retain(|(s, _, _), f| too_many(s, f.len()));
    if missing.is_empty() {
        return Ok(());
    }
    let lines: Vec<String> = missing
        .iter()
        .take(8)
        .map(|((seq, j, cam), frames)| {
            let first: Vec<String> = frames.iter().take(5).map(|f| f.to_string()).collect();
            format!(
                "{seq}: {j} out of the {cam} camera's view in {} frames ({}{})",
                frames.len(),
                first.join(", "),
                if frames.len() > 5 { ", …" } else { "" }
            )
        })
        .collect();
    bail!(
        "the placement leaves the person out of view: {}{}",
        lines.join("; "),
        if missing.len() > 8 {
            format!("; and {} more", missing.len() - 8)
        } else {
            String::new()
        }
    )
}

/// The truth of one frame of a skeleton already on the scene's floor ([`shifted`]);
/// `regions`: what each camera showed of the skin regions.
fn truth(
    stage: &Stage,
    t: usize,
    s: Option<&Skeleton>,
    regions: [BTreeMap<String, SkinRegion>; 2],
    dropped: bool,
    tag: Option<String>,
) -> TruthFrame {
    let [rl, rr] = regions;
    let none = TruthFrame {
        frame: t,
        dropped,
        joints_mm: None,
        pixels: None,
        angles_rad: None,
        swivel_rad: None,
        yaw_rad: None,
        skin_regions: Some(Sides {
            left: rl,
            right: rr,
        }),
        tag: tag.clone(),
    };
    let Some(s) = s else { return none };
    // `s` is already shifted to the scene's floor
    let pts: Vec<Vec3> = TRUTH_KINECT
        .iter()
        .map(|&j| stage.place.to_world(s[j]))
        .collect();
    let rig = &stage.rigs.written;
    let mut joints = BTreeMap::new();
    let (mut pl, mut pr) = (BTreeMap::new(), BTreeMap::new());
    for (name, p) in JOINT_NAMES.iter().zip(&pts) {
        joints.insert(name.to_string(), p.to_array());
        if let Ok(px) = rig.left.project(*p) {
            pl.insert(name.to_string(), px);
        }
        if let Ok(px) = rig.right.project(*p) {
            pr.insert(name.to_string(), px);
        }
    }
    let yaw = BodyFrame::yaw_of_shoulders(pts[1], pts[2]);
    let f = BodyFrame::new(yaw);
    let arm = |side: gesticam_core::body::Side, sh: usize, el: usize, wr: usize| {
        let e = f.to_arm(side, pts[sh], pts[el]);
        let w = f.to_arm(side, pts[sh], pts[wr]);
        (
            angles_from_points(e, w).ok().map(|a| a.theta_rad),
            swivel_angle(e, w).ok(),
        )
    };
    use gesticam_core::body::Side;
    let (al, sl) = arm(Side::Left, 1, 3, 5);
    let (ar, sr) = arm(Side::Right, 2, 4, 6);
    TruthFrame {
        joints_mm: Some(joints),
        pixels: Some(Sides {
            left: pl,
            right: pr,
        }),
        angles_rad: Some(Sides {
            left: al,
            right: ar,
        }),
        swivel_rad: Some(Sides {
            left: sl,
            right: sr,
        }),
        yaw_rad: Some(yaw),
        ..none
    }
}

/// The illumination gain of frame `t`: the drift's sinusoid times every step reached.
fn gain(s: &SceneSettings, t: usize) -> f32 {
    let drift = 1.0 + s.drift * (std::f32::consts::TAU * t as f32 / 300.0).sin();
    s.light_steps
        .iter()
        .filter(|l| t >= l.frame as usize)
        .fold(drift, |g, l| g * l.gain)
}

fn dropped(s: &SceneSettings, t: usize) -> bool {
    s.drop
        .iter()
        .any(|&[a, n]| (a as usize..(a + n) as usize).contains(&t))
}

/// Where a render goes: the output folder, the pictures' folder, the progress bar.
struct Sink<'a> {
    out: &'a Path,
    draw: Option<&'a Path>,
    bar: &'a indicatif::ProgressBar,
}

/// Renders sequence `k` into the sink.
fn render_sequence(
    s: &SceneSettings,
    stage: &Stage,
    k: usize,
    m: &Motion,
    look: &Appearance,
    sink: &Sink<'_>,
) -> Result<usize> {
    let (out, draw, bar) = (sink.out, sink.draw, sink.bar);
    let (w, h) = (s.size[0] as usize, s.size[1] as usize);
    let path = |suffix: &str| out.join(format!("{}.{suffix}", m.name));
    let mut videos = [
        Y4mWriter::create(&path("left.y4m"), w, h)?,
        Y4mWriter::create(&path("right.y4m"), w, h)?,
    ];
    let truth_path = path("truth.jsonl");
    let mut truth_file = std::io::BufWriter::new(
        std::fs::File::create(&truth_path)
            .with_context(|| format!("cannot create {}", truth_path.display()))?,
    );
    let table = noise_table();
    let mut layers = Layers {
        rgb: Vec::new(),
        depth: Vec::new(),
        label: Vec::new(),
    };
    let (mut scratch, mut bg) = (Vec::new(), Vec::new());
    let mut frames_out: [Vec<u8>; 2] = [Vec::new(), Vec::new()];
    let mut regions: [BTreeMap<String, SkinRegion>; 2] = [BTreeMap::new(), BTreeMap::new()];
    let mut delivered: [Vec<u8>; 2] = [Vec::new(), Vec::new()];
    let tags: BTreeMap<usize, &str> = m
        .tags
        .iter()
        .map(|t| (t.frame, t.gesture.as_str()))
        .collect();
    let floor_y = stage.rigs.written.left_height_above_floor_mm;
    let sheet_every = (m.frames.len() / 12).max(1);
    let mut tiles = Vec::new();
    for t in 0..m.frames.len() {
        let drop = dropped(s, t);
        for cam in 0..2 {
            let st = if cam == 1 {
                t.saturating_sub(s.sync_offset_frames as usize)
            } else {
                t
            };
            let view = &stage.views[cam];
            let background: &[[f32; 3]] = match &stage.backdrop {
                Some(b) => {
                    b.frame(view, t, &mut bg);
                    &bg
                }
                None => &view.background,
            };
            let body = match &m.frames[st] {
                Some(sk) => {
                    let sk = shifted(sk, stage.shift[k]);
                    let hh = head_height(&sk, &stage.place, floor_y);
                    parts(&sk, &stage.place, hh, look)
                }
                None => Vec::new(),
            };
            render(view, background, &body, look, &mut layers);
            regions[cam] = skin_regions(&layers.label, w);
            let exposure = Exposure {
                gain: gain(s, t) * if cam == 1 { s.exposure_right } else { 1.0 },
                sigma: s.noise,
                seed: s.seed ^ ((k as u64) << 40) ^ ((t as u64) << 2) ^ cam as u64,
            };
            sensor(
                &layers.rgb,
                (w, h),
                exposure,
                &table,
                &mut scratch,
                &mut frames_out[cam],
            );
            if drop {
                match s.drop_mode {
                    DropMode::Repeat if !delivered[cam].is_empty() => {
                        frames_out[cam].clone_from(&delivered[cam]);
                    }
                    _ => {
                        for (i, b) in frames_out[cam].iter_mut().enumerate() {
                            *b = if i % 2 == 0 { 16 } else { 128 };
                        }
                    }
                }
            } else {
                delivered[cam].clone_from(&frames_out[cam]);
            }
            videos[cam].frame(&frames_out[cam])?;
        }
        let sk = m.frames[t].map(|sk| shifted(&sk, stage.shift[k]));
        let tr = truth(
            stage,
            t,
            sk.as_ref(),
            std::mem::take(&mut regions),
            drop,
            tags.get(&t).map(|g| g.to_string()),
        );
        serde_json::to_writer(&mut truth_file, &tr)?;
        std::io::Write::write_all(&mut truth_file, b"\n")?;
        if let Some(d) = draw {
            let pic = side_by_side(&frames_out[0], &frames_out[1], (w, h), &tr);
            if t.is_multiple_of(sheet_every) && tiles.len() < 12 {
                tiles.push(pic.clone());
            }
            let p = d.join(format!("{}.{t:05}.png", m.name));
            pic.save(&p)
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
        bar.inc(1);
    }
    for v in videos {
        v.finish()?;
    }
    std::io::Write::flush(&mut truth_file)?;
    if let (Some(d), Some(sheet)) = (draw, contact_sheet(&tiles)) {
        let p = d.join(format!("{}.sheet.png", m.name));
        sheet
            .save(&p)
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    write_recording(stage, k, m, &path("gcrec"))?;
    Ok(m.frames.len())
}

/// `NAME.gcrec`: the skeleton's 42 features (body lengths) and the tags.
fn write_recording(stage: &Stage, k: usize, m: &Motion, p: &Path) -> Result<()> {
    let frames: Vec<msrc12::Frame> = m
        .frames
        .iter()
        .enumerate()
        .map(|(t, s)| msrc12::Frame {
            time: t as u64 * 33_333,
            skeleton: s.map(|s| shifted(&s, stage.shift[k])),
        })
        .collect();
    let (feats, body_scale) = skeleton_features(&frames);
    let tags = m
        .tags
        .iter()
        .map(|t| {
            Ok(TagFrame {
                frame: t.frame,
                gesture: gesture_index(&t.gesture)
                    .with_context(|| format!("{}: unknown gesture {}", m.name, t.gesture))?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let seq = Sequence {
        name: m.name.clone(),
        subject: m.subject,
        frames: feats,
        tags,
        unit: PositionUnit::ShoulderWidth,
        kind: Default::default(),
        body_scale,
    };
    let seq = seq.in_unit(PositionUnit::BodyLengths)?;
    std::fs::write(p, recording::to_text(&seq, FULL))
        .with_context(|| format!("cannot write {}", p.display()))
}

/// Renders every sequence of a scene into `out` (created; files of the same names are
/// replaced), its pictures into `draw`; writes `rig.toml` and `scene.toml`.
pub fn render_scene(
    s: &SceneSettings,
    out: &Path,
    draw: Option<&Path>,
    progress: bool,
) -> Result<Summary> {
    s.validate()?;
    let t0 = Instant::now();
    let mut motions = motion::load(&s.motion, s.seed, s.max_frames)?;
    let lead = s.lead_in_frames as usize;
    for m in &mut motions {
        m.frames.splice(0..0, std::iter::repeat_n(None, lead));
        for t in &mut m.tags {
            t.frame += lead;
        }
    }
    let stage = build_stage(s, &motions)?;
    check_in_view(&stage, &motions)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    if let Some(d) = draw {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let total: usize = motions.iter().map(|m| m.frames.len()).sum();
    let bar = if progress {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    if let Ok(st) = indicatif::ProgressStyle::with_template(
        "rendering [{bar:30}] {pos}/{len} stereo frames ({per_sec}, {eta} left)",
    ) {
        bar.set_style(st.progress_chars("=> "));
    }
    let mut frames = 0;
    let uv_skin = |c: [f32; 3]| {
        let q = c.map(|x| (x * 255.0).clamp(0.0, 255.0) as u8);
        let (_, u, v) = crate::frontend::color::rgb_to_yuv(q[0], q[1], q[2]);
        stage.skin_model.probability(128, u, v) > 0.2
    };
    for (k, m) in motions.iter().enumerate() {
        // one look per person: the same subject keeps their skin and clothes
        let mut rng = Pcg32::seed_from_u64(s.seed ^ (u64::from(m.subject) << 16) ^ 0x6c6f_6f6b);
        let look = draw_appearance(&mut rng, &stage.skin_rows, s.sleeves, uv_skin);
        let sink = Sink {
            out,
            draw,
            bar: &bar,
        };
        frames += render_sequence(s, &stage, k, m, &look, &sink)?;
    }
    bar.finish_and_clear();
    gesticam_calib::rig_file::save_toml(&out.join("rig.toml"), &stage.rigs.written)?;
    let scene = out.join("scene.toml");
    std::fs::write(&scene, toml::to_string(s)?)
        .with_context(|| format!("cannot write {}", scene.display()))?;
    let seconds = t0.elapsed().as_secs_f64();
    Ok(Summary {
        sequences: motions.len(),
        frames,
        seconds,
        frames_per_second: frames as f64 / seconds.max(1e-9),
        names: motions.iter().map(|m| m.name.clone()).collect(),
        camera_height_mm: stage.rigs.written.left_height_above_floor_mm,
    })
}

/// The written rig of a scene folder (`DIR/rig.toml`).
pub fn scene_rig(dir: &Path) -> Result<StereoRig> {
    Ok(gesticam_calib::rig_file::load_toml(&dir.join("rig.toml"))?)
}

/// The sequences of a scene folder: the `NAME` of every `NAME.truth.jsonl`, sorted.
pub fn scene_sequences(dir: &Path) -> Result<Vec<String>> {
    let mut v = Vec::new();
    let mut streams = Vec::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let e = e.with_context(|| format!("cannot list {}", dir.display()))?;
        let name = e.file_name().to_string_lossy().to_string();
        if let Some(n) = name.strip_suffix(".truth.jsonl") {
            v.push(n.to_string());
        } else if let Some(n) = name.strip_suffix(".left.y4m") {
            streams.push(n.to_string());
        }
    }
    v.sort();
    streams.sort();
    for s in streams.iter().filter(|s| !v.contains(s)) {
        crate::notes::note(format!(
            "{}: no {s}.truth.jsonl beside it; left out",
            dir.join(format!("{s}.left.y4m")).display()
        ))?;
    }
    if v.is_empty() {
        bail!(
            "{}: no rendered sequences (NAME.truth.jsonl)",
            dir.display()
        );
    }
    Ok(v)
}

/// Reads `DIR/NAME.truth.jsonl`.
pub fn read_truth(dir: &Path, name: &str) -> Result<Vec<TruthFrame>> {
    let p: PathBuf = dir.join(format!("{name}.truth.jsonl"));
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    let frames: Vec<TruthFrame> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l)
                .with_context(|| format!("{}:{}: not a truth frame", p.display(), i + 1))
        })
        .collect::<Result<_>>()?;
    if frames.is_empty() {
        bail!("{}: no truth frames (empty)", p.display());
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::settings::{SceneSettings, Sleeves};
    use super::*;
    use crate::synth::render::{LABEL_FACE, LABEL_HAND_LEFT, LABEL_HAND_RIGHT, LABEL_SKIN};

    fn scene(table: PathBuf, count: u32, frames: u32) -> SceneSettings {
        SceneSettings {
            motion: settings::MotionSource::Generated {
                gestures: vec!["pointing".into(), "hello".into(), "attention".into()],
                count,
            },
            rig: PathBuf::from(BUNDLED_RIG),
            size: [320, 240],
            camera_offset_mm: [0.0; 3],
            camera_rotation_deg: [0.0; 3],
            background: BackgroundSource::Room,
            skin_table: table,
            sleeves: Sleeves::Short,
            noise: 0.0,
            drift: 0.0,
            light_steps: Vec::new(),
            exposure_right: 1.0,
            seed: 9,
            drop: Vec::new(),
            drop_mode: DropMode::Repeat,
            rig_error_deg: 0.0,
            sync_offset_frames: 0,
            max_frames: frames,
            lead_in_frames: 0,
        }
    }

    /// Renders the left view of every frame with a person: `(label map, truth)` per frame.
    fn left_frames(s: &SceneSettings) -> Vec<(Vec<u8>, Vec<[f32; 3]>, TruthFrame)> {
        let motions = motion::load(&s.motion, s.seed, s.max_frames).unwrap();
        let stage = build_stage(s, &motions).unwrap();
        let mut out = Vec::new();
        let mut layers = Layers {
            rgb: Vec::new(),
            depth: Vec::new(),
            label: Vec::new(),
        };
        for (k, m) in motions.iter().enumerate() {
            let mut rng = Pcg32::seed_from_u64(u64::from(m.subject));
            let look = draw_appearance(&mut rng, &stage.skin_rows, s.sleeves, |_| false);
            for (t, f) in m.frames.iter().enumerate() {
                let Some(sk) = f else { continue };
                let sk = shifted(sk, stage.shift[k]);
                let floor = stage.rigs.written.left_height_above_floor_mm;
                let hh = head_height(&sk, &stage.place, floor);
                let body = parts(&sk, &stage.place, hh, &look);
                render(
                    &stage.views[0],
                    &stage.views[0].background,
                    &body,
                    &look,
                    &mut layers,
                );
                let regions = [skin_regions(&layers.label, 320), BTreeMap::new()];
                let tr = truth(&stage, t, Some(&sk), regions, false, None);
                out.push((layers.label.clone(), layers.rgb.clone(), tr));
            }
        }
        out
    }

    fn small_table() -> PathBuf {
        let d = std::env::temp_dir().join(format!("gesticam-synth-unit-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("skin.txt");
        let mut t = String::new();
        for k in 0..30 {
            t.push_str(&format!("{}\t{}\t{}\t1\n", 110 + k, 140 + k, 190 + k));
            t.push_str(&format!(
                "{}\t{}\t{}\t2\n",
                60 + 3 * k,
                60 + 3 * k,
                60 + 3 * k
            ));
        }
        std::fs::write(&p, t).unwrap();
        p
    }

    #[test]
    fn rendered_hands_surround_their_projected_hand_points() {
        let s = scene(small_table(), 3, 150);
        let (mut seen, mut on) = (0, 0);
        for (label, _, tr) in left_frames(&s) {
            let px = &tr.pixels.as_ref().unwrap().left;
            let regions = &tr.skin_regions.as_ref().unwrap().left;
            for (name, lab) in [
                ("hand_left", LABEL_HAND_LEFT),
                ("hand_right", LABEL_HAND_RIGHT),
            ] {
                let reg = regions[name];
                if reg.pixels < 30 {
                    continue; // hidden behind the body, or out of the image
                }
                seen += 1;
                let [u, v] = px[name];
                // the hand's pixels lie around the projected hand joint: one within 2 px of it,
                // and their centroid within 8 px (the hand is about 20 px long here)
                let near = (-2i32..=2).any(|dy| {
                    (-2i32..=2).any(|dx| {
                        let (x, y) = (u as i32 + dx, v as i32 + dy);
                        (0..320).contains(&x)
                            && (0..240).contains(&y)
                            && label[(y * 320 + x) as usize] == lab
                    })
                });
                let c = reg.centroid.unwrap();
                let d = ((c[0] - u).powi(2) + (c[1] - v).powi(2)).sqrt();
                if near && d < 8.0 {
                    on += 1;
                }
            }
        }
        assert!(seen > 200, "{seen} visible hands");
        // a hand held behind the other is counted as seen but may be hit elsewhere: 98 %
        assert!(
            on * 100 >= seen * 98,
            "{on} of {seen} hands around their joint"
        );
    }

    #[test]
    fn rendered_skin_chroma_follows_the_tables_skin_rows() {
        let Some(table) = crate::data::find("skin/uci-skin-nonskin-dev.txt", "synth skin").unwrap()
        else {
            return;
        };
        // 40 people, one frame each: the pooled chroma of every skin pixel against the
        // table's skin rows, 32x32 bins of (U, V); Bhattacharyya coefficient
        let s = scene(table.clone(), 40, 60);
        let mut rendered = vec![0f64; 1024];
        for (label, rgb, _) in left_frames(&s) {
            for (l, c) in label.iter().zip(&rgb) {
                if [LABEL_SKIN, LABEL_FACE, LABEL_HAND_LEFT, LABEL_HAND_RIGHT].contains(l) {
                    let q = c.map(|x| (x * 255.0 + 0.5).clamp(0.0, 255.0) as u8);
                    let (_, u, v) = crate::frontend::color::rgb_to_yuv(q[0], q[1], q[2]);
                    rendered[gesticam_core::skin::bin(u, v)] += 1.0;
                }
            }
        }
        let mut rows = vec![0f64; 1024];
        for r in crate::frontend::skin::load_table(&table).unwrap() {
            if r.skin {
                rows[gesticam_core::skin::bin(r.u, r.v)] += 1.0;
            }
        }
        let (sa, sb) = (rendered.iter().sum::<f64>(), rows.iter().sum::<f64>());
        let bc: f64 = rendered
            .iter()
            .zip(&rows)
            .map(|(a, b)| (a / sa * b / sb).sqrt())
            .sum();
        println!("Bhattacharyya coefficient of rendered skin and the table's skin rows: {bc:.3}");
        assert!(bc >= BC_BOUND, "{bc}");
    }

    /// The bound of the skin-chroma test: 40 people of one skin colour each (a row drawn from
    /// the table's skin rows) shaded by the light measured 0.855 on the dev table; the rows of
    /// one person's colour vary only by shading, so the pooled histogram is patchier than the
    /// table's.
    const BC_BOUND: f64 = 0.80;
}
