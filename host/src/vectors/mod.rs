//! The generator of the shared test vectors (`gesticam vectors generate`).
//!
//! Inputs are drawn from a fixed seed (plus hand-picked edge cases: invalid cameras, points
//! behind the camera, NaN, unreachable arm targets, zero and NaN weights); expected outputs are
//! computed by this host build of `gesticam-core`. The file is therefore *generated*: regenerate
//! it after changing a stage, and commit it, so that core tests, host tests and the emulated board
//! all compare against the same bytes.

pub mod scene;
pub mod sequence;

use gesticam_core::background::BackgroundParams;
use gesticam_core::blobs::BlobParams;
use gesticam_core::camera::StereoRig;
use gesticam_core::camera::{Distortion, Intrinsics};
use gesticam_core::gate::GateConfig;
use gesticam_core::gestures::{DeciderConfig, Hand, HandRule, PoseNorm, Role};
use gesticam_core::hypotheses::TrackParams;
use gesticam_core::kinematics::ArmLengths;
use gesticam_core::locate::{LocateParams, Method};
use gesticam_core::mlp::blob;
use gesticam_core::mlp::fixed::quantize;
use gesticam_core::pipeline::tracker::TrackerParams;
use gesticam_core::pose::CAMERA_FEATURES;
use gesticam_core::skin::{BINS, SkinModel, SkinParams};
use gesticam_core::vectors::{
    self, Group, HEADER_LEN, VectorError, Work, Writer, camera, frontend, kinematics, particles,
    recog,
};
use gesticam_core::vectors::{pipeline, tracker};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use std::f32::consts::PI;

/// Seed of every generated input.
pub const SEED: u64 = 0x6765_7374_6963_616d; // "gesticam"

/// Scratch size for one vector's output.
const SCRATCH: usize = 1 << 20;
/// Largest input of one vector: a recogniser with 42 f32 networks (1.2 MB) and its frames
/// fits; the board reads inputs in place from its 16 MB vector window.
const INPUT_SCRATCH: usize = 4 << 20;

fn uniform(rng: &mut Pcg32, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * ((rng.next_u32() >> 8) as f32 / 16_777_216.0)
}

/// Owned working memory of the sizes every vector group fits in ([`WorkBuffers::work`] lends
/// it to [`vectors::compute`] and [`vectors::check_all`]).
pub struct WorkBuffers {
    u8s: Vec<u8>,
    u16s: Vec<u16>,
    u32s: Vec<u32>,
    nets: Vec<recog::BoardNet>,
    nets_q: Vec<recog::BoardNetQ>,
    camera_nets: Vec<recog::CameraNet>,
}

impl Default for WorkBuffers {
    fn default() -> Self {
        WorkBuffers {
            u8s: vec![0; vectors::WORK_U8],
            u16s: vec![0; vectors::WORK_U16],
            u32s: vec![0; vectors::WORK_U32],
            nets: vec![recog::BoardNet::ZERO; recog::MAX_NETWORKS],
            nets_q: vec![recog::BoardNetQ::ZERO; recog::MAX_NETWORKS],
            camera_nets: vec![recog::CameraNet::ZERO; recog::MAX_NETWORKS],
        }
    }
}

impl WorkBuffers {
    /// The buffers as the core's [`Work`].
    pub fn work(&mut self) -> Work<'_> {
        Work {
            u8s: &mut self.u8s,
            u16s: &mut self.u16s,
            u32s: &mut self.u32s,
            nets: &mut self.nets,
            nets_q: &mut self.nets_q,
            camera_nets: &mut self.camera_nets,
        }
    }
}

/// A synthetic skin model: P(skin) falls off with the chroma distance from the scene's skin.
pub fn synthetic_skin_model() -> SkinModel {
    let mut prob_q16 = [0u16; BINS * BINS];
    let (su, sv) = (scene::SKIN_UV.0 as f32 / 8.0, scene::SKIN_UV.1 as f32 / 8.0);
    for (i, p) in prob_q16.iter_mut().enumerate() {
        let (bu, bv) = ((i / BINS) as f32 + 0.5, (i % BINS) as f32 + 0.5);
        let d2 = (bu - su).powi(2) + (bv - sv).powi(2);
        *p = (65535.0 * (1.0 - d2 / 6.0).max(0.0)) as u16;
    }
    SkinModel::uv(&prob_q16)
}

/// Collects records and writes the file.
struct Builder {
    records: Vec<(u16, Vec<u8>, Vec<u8>)>,
    work: WorkBuffers,
}

impl Builder {
    fn add(
        &mut self,
        group: Group,
        encode: impl FnOnce(&mut Writer<'_>) -> Result<(), VectorError>,
    ) -> Result<(), VectorError> {
        let mut inb = vec![0u8; INPUT_SCRATCH];
        let mut w = Writer::new(&mut inb);
        encode(&mut w)?;
        let n = w.len();
        inb.truncate(n);
        let mut out = vec![0u8; SCRATCH];
        let m = vectors::compute(group.id(), &inb, &mut out, &mut self.work.work()).inspect_err(
            |e| {
                eprintln!(
                    "vector {} of group {} failed: {e}",
                    self.records.len(),
                    group.name()
                )
            },
        )?;
        out.truncate(m.bytes);
        self.records.push((group.id(), inb, out));
        Ok(())
    }

    fn finish(self) -> Result<Vec<u8>, VectorError> {
        let body: usize = self
            .records
            .iter()
            .map(|(_, i, o)| vectors::RECORD_HEADER_LEN + i.len() + o.len())
            .sum();
        let total = HEADER_LEN + body;
        let mut buf = vec![0u8; total];
        let mut w = Writer::new(&mut buf);
        let total32 = u32::try_from(total).map_err(|_| VectorError::OutputFull)?;
        vectors::write_header(&mut w, total32, self.records.len() as u32, 0)?;
        for (g, i, o) in &self.records {
            vectors::write_record(&mut w, *g, i, o)?;
        }
        // the checksum of everything after the header, in its field
        let crc = gesticam_core::vectors::file_crc(&buf);
        buf[HEADER_LEN - 4..HEADER_LEN].copy_from_slice(&crc.to_le_bytes());
        Ok(buf)
    }
}

/// OpenCV's figures for Bouguet's left camera (../shared/README.md), the base of the camera
/// vectors.
pub fn bouguet_left() -> Intrinsics {
    Intrinsics {
        fx: 536.07,
        fy: 536.02,
        cx: 342.37,
        cy: 235.54,
        skew: 0.0,
        distortion: Distortion::from_array([-0.2651, -0.0467, 0.00183, -0.00031, 0.2523]),
        width: 640,
        height: 480,
    }
}

fn camera_cases() -> Vec<(Intrinsics, [f32; 3], [f32; 3])> {
    let base = bouguet_left();
    let mut skewed = base;
    skewed.skew = 1.5;
    skewed.distortion = Distortion::from_array([0.08, -0.2, -0.001, 0.002, 0.05]);
    let mut zero_focal = base;
    zero_focal.fx = 0.0;
    let mut nan_k1 = base;
    nan_k1.distortion.k1 = f32::NAN;
    vec![
        (base, [0.0; 3], [0.0; 3]),
        (base, [0.00456, 0.00315, -0.00382], [-100.14, 1.16, -0.01]),
        (skewed, [0.3, -0.2, 0.1], [50.0, -20.0, 400.0]),
        (zero_focal, [0.0; 3], [0.0; 3]),
        (nan_k1, [0.0; 3], [0.0; 3]),
        (base, [f32::NAN, 0.0, 0.0], [0.0; 3]),
    ]
}

/// Builds the whole vector file.
pub fn generate() -> anyhow::Result<Vec<u8>> {
    let mut rng = Pcg32::seed_from_u64(SEED);
    let mut b = Builder {
        records: Vec::new(),
        work: WorkBuffers::default(),
    };

    for (k, rv, t) in camera_cases() {
        let mut pts: Vec<[f32; 3]> = (0..200)
            .map(|_| {
                let z = uniform(&mut rng, 300.0, 5000.0);
                [
                    uniform(&mut rng, -0.7, 0.7) * z,
                    uniform(&mut rng, -0.5, 0.5) * z,
                    z,
                ]
            })
            .collect();
        pts.extend([
            [0.0, 0.0, -100.0],
            [0.0, 0.0, 0.0],
            [f32::NAN, 1.0, 1.0],
            [1e30, 1e30, 1e-3],
        ]);
        b.add(Group::CameraProject, |w| {
            camera::encode_project(w, &k, rv, t, &pts)
        })?;

        let mut px: Vec<[f32; 2]> = Vec::new();
        for gy in 0..=12 {
            for gx in 0..=16 {
                px.push([gx as f32 * 40.0, gy as f32 * 40.0]);
            }
        }
        px.extend([[-5000.0, -5000.0], [f32::INFINITY, 0.0], [320.5, 240.25]]);
        b.add(Group::CameraUnproject, |w| {
            camera::encode_unproject(w, &k, rv, t, &px)
        })?;
    }

    for l in [
        ArmLengths {
            upper_mm: 300.0,
            fore_mm: 250.0,
        },
        ArmLengths {
            upper_mm: 262.5,
            fore_mm: 281.0,
        },
    ] {
        let poses: Vec<[f32; 4]> = (0..300)
            .map(|_| {
                [
                    uniform(&mut rng, -3.2, 3.2),
                    uniform(&mut rng, -1.6, 1.6),
                    uniform(&mut rng, -3.2, 3.2),
                    uniform(&mut rng, 0.0, 3.1),
                ]
            })
            .collect();
        b.add(Group::KinematicsForward, |w| {
            kinematics::encode_forward(w, &l, &poses)
        })?;
        let reach = l.upper_mm + l.fore_mm;
        let mut targets: Vec<[f32; 4]> = (0..300)
            .map(|_| {
                let r = uniform(&mut rng, 0.0, 1.15) * reach;
                let (a, e) = (uniform(&mut rng, -PI, PI), uniform(&mut rng, -1.5, 1.5));
                [
                    r * e.cos() * a.cos(),
                    r * e.cos() * a.sin(),
                    r * e.sin(),
                    uniform(&mut rng, -PI, PI),
                ]
            })
            .collect();
        targets.extend([
            [0.0, 0.0, -reach, 0.0],
            [0.0, 0.0, reach * 0.5, 1.0],
            [0.0, 0.0, 0.0, 0.0],
            [f32::NAN, 0.0, 0.0, 0.0],
            [100.0, 100.0, 100.0, f32::INFINITY],
        ]);
        b.add(Group::KinematicsInverse, |w| {
            kinematics::encode_inverse(w, &l, &targets)
        })?;
    }
    let bad_lengths = ArmLengths {
        upper_mm: 0.0,
        fore_mm: 250.0,
    };
    b.add(Group::KinematicsInverse, |w| {
        kinematics::encode_inverse(w, &bad_lengths, &[[0.0, 0.0, -200.0, 0.0]])
    })?;

    for (i, n) in [1usize, 17, 128, 256].into_iter().enumerate() {
        let ps: Vec<([f32; 3], f32)> = (0..n)
            .map(|_| {
                (
                    [
                        uniform(&mut rng, -1.0, 1.0),
                        uniform(&mut rng, 0.0, 2000.0),
                        uniform(&mut rng, -3.0, 3.0),
                    ],
                    uniform(&mut rng, 0.0, 1.0).powi(3),
                )
            })
            .collect();
        for multinomial in [false, true] {
            b.add(Group::Particles, |w| {
                particles::encode(w, SEED + i as u64, &ps, [0.05, 10.0, 0.1], multinomial)
            })?;
        }
    }
    let zero = [([1.0, 2.0, 3.0], 0.0f32); 4];
    b.add(Group::Particles, |w| {
        particles::encode(w, 1, &zero, [0.1; 3], false)
    })?;
    let nan = [([1.0, 2.0, 3.0], 1.0f32), ([1.0, 2.0, 3.0], f32::NAN)];
    b.add(Group::Particles, |w| {
        particles::encode(w, 1, &nan, [0.1; 3], false)
    })?;
    let ok = [([1.0, 2.0, 3.0], 1.0f32); 3];
    b.add(Group::Particles, |w| {
        particles::encode(w, 1, &ok, [0.1, -1.0, 0.1], true)
    })?;
    b.add(Group::Particles, |w| {
        particles::encode(w, 1, &[], [0.1; 3], true)
    })?;

    image_stages(&mut b)?;
    let scene = tracker_scene()?;
    tracker_stage(&mut b, &scene)?;
    recog_synthetic(&mut b, &mut rng)?;
    pipeline_stage(&mut b, &scene)?;

    Ok(b.finish()?)
}

/// One stereo frame: the left and right YUYV images.
pub type StereoFrame = (Vec<u8>, Vec<u8>);

/// A deterministic UCI-format skin table (`B G R label`): skin rows spread around the usual
/// skin tones, non-skin rows over the whole cube, so the tracker vector needs no data set.
fn synthetic_skin_table() -> String {
    let mut rng = Pcg32::seed_from_u64(SEED ^ 0x736b_696e);
    let mut text = String::new();
    for _ in 0..3000 {
        let r = 150 + rng.next_u32() % 80;
        let g = (r * 62 / 100 + rng.next_u32() % 30).min(255);
        let b = (r * 48 / 100 + rng.next_u32() % 30).min(255);
        text.push_str(&format!("{b} {g} {r} 1\n"));
    }
    for _ in 0..6000 {
        let c = rng.next_u32();
        text.push_str(&format!(
            "{} {} {} 2\n",
            c & 0xff,
            (c >> 8) & 0xff,
            (c >> 16) & 0xff
        ));
    }
    text
}

/// The stereo scene of the tracker vectors: the motion generator's pointing gesture rendered
/// at 160x120 through the bundled rig, a person 800 mm nearer than the default so the hands
/// are blobs at that size; two frames of the empty room, then twelve frames from the moment
/// the person is in view. Rendered into a temporary folder that is removed afterwards.
pub fn tracker_scene() -> anyhow::Result<(StereoRig, SkinModel, Vec<StereoFrame>)> {
    use crate::synth::settings::{
        BackgroundSource, DropMode, MotionSource, SceneSettings, Sleeves,
    };
    use anyhow::Context;
    // one folder per call: tests render it concurrently
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("gesticam-vectors-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let result = (|| {
        let table = dir.join("skin.txt");
        std::fs::write(&table, synthetic_skin_table())
            .with_context(|| format!("cannot write {}", table.display()))?;
        let s = SceneSettings {
            motion: MotionSource::Generated {
                gestures: vec!["pointing".into()],
                count: 1,
            },
            rig: "bundled".into(),
            size: [160, 120],
            camera_offset_mm: [0.0, 0.0, 800.0],
            camera_rotation_deg: [0.0; 3],
            background: BackgroundSource::Room,
            skin_table: table.clone(),
            sleeves: Sleeves::Mixed,
            noise: 2.0,
            drift: 0.0,
            light_steps: Vec::new(),
            exposure_right: 0.95,
            seed: 3,
            drop: Vec::new(),
            drop_mode: DropMode::Repeat,
            rig_error_deg: 0.0,
            sync_offset_frames: 0,
            max_frames: 40,
            lead_in_frames: 4,
        };
        let scene = dir.join("scene");
        let summary = crate::synth::render_scene(&s, &scene, None, false)?;
        let name = summary.names.first().context("the scene has no sequence")?;
        let truth = crate::synth::read_truth(&scene, name)?;
        let entry = truth
            .iter()
            .position(|t| t.joints_mm.is_some())
            .context("the person never appears")?;
        let mut left =
            crate::frontend::frames::Y4mReader::open(&scene.join(format!("{name}.left.y4m")))?;
        let mut right =
            crate::frontend::frames::Y4mReader::open(&scene.join(format!("{name}.right.y4m")))?;
        let mut frames = Vec::new();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut t = 0;
        while left.next_into(&mut a)? && right.next_into(&mut b)? {
            if t < 2 || (entry..entry + 12).contains(&t) {
                frames.push((a.clone(), b.clone()));
            }
            t += 1;
        }
        let rig = crate::synth::scene_rig(&scene)?;
        let skin = crate::frontend::skin::train(
            &crate::frontend::skin::load_table(&table)?,
            &crate::track_cmd::TRACKER_SKIN,
        )?;
        Ok((rig, skin, frames))
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// A rendered stereo scene: its rig, skin model and stereo frames.
type StereoScene = (StereoRig, SkinModel, Vec<StereoFrame>);

fn tracker_stage(b: &mut Builder, (rig, skin, frames): &StereoScene) -> anyhow::Result<()> {
    let (rig, skin) = (*rig, skin.clone());
    let (w, h) = (rig.left.intrinsics().width, rig.left.intrinsics().height);
    let refs: Vec<(&[u8], &[u8])> = frames
        .iter()
        .map(|(l, r)| (l.as_slice(), r.as_slice()))
        .collect();
    let params = TrackerParams::default();
    b.add(Group::Tracker, |wr| {
        tracker::encode_tracker(wr, &rig, &params, &skin, w, h, &refs)
    })?;
    // the same with the thesis's particles in space
    let particles = TrackerParams {
        locate: LocateParams {
            method: Method::Particles,
            ..LocateParams::default()
        },
        ..params
    };
    b.add(Group::Tracker, |wr| {
        tracker::encode_tracker(wr, &rig, &particles, &skin, w, h, &refs[..8])
    })?;
    // the measured options that are not defaults: support ellipses of at least 6 px, the
    // hand's end of an elongated skin object triangulated from both ends, recapture, pairs of
    // like size, a looser step limit on the head without its memory, the hands' colour; and
    // the thesis's pairing (no depth gate), hands never shared and never at the head
    let mut options = params;
    options.frontend.track.min_support_px = 6.0;
    options.frontend.track.recapture = 1.5;
    options.locate.hand_extremity = 1.5;
    options.locate.hand_extremity_triangulated = true;
    options.locate.hand_chroma_max = 12.0;
    options.locate.max_area_ratio = 2.0;
    options.locate.head_max_step_mm = 100.0;
    options.locate.head_memory_frames = 0;
    options.locate.max_depth_from_head_mm = 0.0;
    options.locate.share_hands_mm = 0.0;
    options.locate.hand_at_head_mm = 0.0;
    b.add(Group::Tracker, |wr| {
        tracker::encode_tracker(wr, &rig, &options, &skin, w, h, &refs[..8])
    })?;
    // refusals: a rig for another size, parameters the tracker refuses
    let other = rig.scaled_to(64, 48)?;
    b.add(Group::Tracker, |wr| {
        tracker::encode_tracker(wr, &other, &params, &skin, w, h, &refs[..1])
    })?;
    let mut bad = params;
    bad.frontend.blobs.t_low = 0;
    b.add(Group::Tracker, |wr| {
        tracker::encode_tracker(wr, &rig, &bad, &skin, w, h, &refs[..1])
    })?;
    Ok(())
}

/// The roles of the seeded networks of the `gestures` and `pipeline` vectors: a body gesture,
/// a left-hand gesture, preparation.
pub const SEEDED_ROLES: [Role; 3] = [
    Role::Gesture {
        gesture: 0,
        hand: Hand::Body,
    },
    Role::Gesture {
        gesture: 4,
        hand: Hand::Left,
    },
    Role::Preparation,
];

/// The seeded networks of the `pipeline` vectors, one per [`SEEDED_ROLES`].
pub fn pipeline_nets() -> Vec<Box<recog::CameraNet>> {
    let mut rng = Pcg32::seed_from_u64(30);
    SEEDED_ROLES
        .iter()
        .map(|_| random_net::<{ recog::CAMERA_INPUT }>(&mut rng))
        .collect()
}

/// Decision rules with one threshold and refractory period for every gesture and nothing
/// else: no phase, either hand, no delay, no per-gesture periods, no smoothing.
fn plain_decider(threshold: f32, refractory_frames: u32) -> DeciderConfig<{ recog::GESTURES }> {
    DeciderConfig {
        threshold: [threshold; recog::GESTURES],
        refractory_frames,
        use_phase: false,
        rule: [HandRule::Either; recog::GESTURES],
        delay_frames: 0,
        gesture_refractory_frames: [0; recog::GESTURES],
        gesture_early_frames: [0; recog::GESTURES],
        smoothing: 0.0,
    }
}

/// The settings of the `pipeline` vectors: windows every frame (so the tracker scene's frames
/// fill them), low thresholds so the seeded networks fire.
pub fn pipeline_settings() -> recog::RecogSettings<CAMERA_FEATURES> {
    recog::RecogSettings {
        fixed: false,
        gate: GateConfig {
            lower: 0.0,
            upper: f32::MAX,
            idle_frames: 1,
            min_interval_frames: 1,
        },
        norm: PoseNorm::IDENTITY,
        decider: plain_decider(0.2, 2),
        ensemble: 1,
    }
}

/// The `pipeline` group: the tracker scene through the whole pipeline with seeded camera
/// networks (a body gesture, a left-hand gesture, preparation); then refusals: a truncated
/// blob, a rig for another size.
fn pipeline_stage(b: &mut Builder, (rig, skin, frames): &StereoScene) -> anyhow::Result<()> {
    let (w, h) = (rig.left.intrinsics().width, rig.left.intrinsics().height);
    let refs: Vec<(&[u8], &[u8])> = frames
        .iter()
        .map(|(l, r)| (l.as_slice(), r.as_slice()))
        .collect();
    let mut buf = vec![0u8; 1 << 16];
    let mut blobs = Vec::new();
    for n in pipeline_nets() {
        let n = blob::write_f32(&*n, blob::BlobId::UNSPECIFIED, &mut buf)
            .map_err(|_| VectorError::OutputFull)?;
        blobs.push(buf[..n].to_vec());
    }
    let nets: Vec<(Role, &[u8])> = SEEDED_ROLES
        .iter()
        .zip(&blobs)
        .map(|(r, b)| (*r, b.as_slice()))
        .collect();
    let s = pipeline_settings();
    let params = TrackerParams::default();
    b.add(Group::Pipeline, |wr| {
        pipeline::encode_pipeline(wr, &s, &nets, rig, &params, skin, (w, h), &refs)
    })?;
    let truncated = &blobs[0][..blobs[0].len() / 2];
    let mut bad = nets.clone();
    bad[0].1 = truncated;
    b.add(Group::Pipeline, |wr| {
        pipeline::encode_pipeline(wr, &s, &bad, rig, &params, skin, (w, h), &refs[..1])
    })?;
    let other = rig.scaled_to(64, 48)?;
    b.add(Group::Pipeline, |wr| {
        pipeline::encode_pipeline(wr, &s, &nets, &other, &params, skin, (w, h), &refs[..1])
    })?;
    // A trained model: the bundled model's first ensemble member (one network per role).
    let (ts, trained) = bundled_member_nets()?;
    let tnets: Vec<(Role, &[u8])> = trained.iter().map(|(r, b)| (*r, b.as_slice())).collect();
    b.add(Group::Pipeline, |wr| {
        pipeline::encode_pipeline(wr, &ts, &tnets, rig, &params, skin, (w, h), &refs)
    })?;
    Ok(())
}

/// Networks as `(role, f32 blob)`.
pub type RoleBlobs = Vec<(Role, Vec<u8>)>;

/// The bundled model (`host/config/model`), its first ensemble member only: one trained
/// camera-feature network per role as f32 blobs, and the model's gate, normalisation and
/// decision settings (with an ensemble of 1). What the `pipeline` group's trained vector runs.
pub fn bundled_member_nets() -> anyhow::Result<(recog::RecogSettings<CAMERA_FEATURES>, RoleBlobs)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/model");
    let model = crate::recognition::model::Model::load(&dir)?;
    sequence::camera_model_nets(&model, &dir, true)
}

/// A seeded random board network of `I` inputs (weights uniform in ±2.4/(fan-in+1), the
/// thesis's initialisation, scaled up so outputs spread over (0, 1)).
fn random_net<const I: usize>(rng: &mut Pcg32) -> Box<gesticam_core::mlp::Mlp<I, 25, 90>> {
    let mut m = Box::new(gesticam_core::mlp::Mlp::<I, 25, 90>::ZERO);
    let a1 = 3.0 * 2.4 / (I as f32 + 1.0);
    m.l1.weight
        .iter_mut()
        .flatten()
        .chain(m.l1.bias.iter_mut())
        .for_each(|w| *w = uniform(rng, -a1, a1) * 4.0);
    m.l2.weight
        .iter_mut()
        .flatten()
        .chain(m.l2.bias.iter_mut())
        .for_each(|w| *w = uniform(rng, -0.4, 0.4));
    m.out
        .weight
        .iter_mut()
        .flatten()
        .chain(m.out.bias.iter_mut())
        .for_each(|w| *w = uniform(rng, -0.5, 0.5));
    m
}

fn blobs_of(m: &recog::BoardNet) -> Result<(Vec<u8>, Vec<u8>), VectorError> {
    let mut q = Box::new(recog::BoardNetQ::ZERO);
    quantize(m, &mut q).map_err(|_| VectorError::BadInput)?;
    let mut buf = vec![0u8; 1 << 16];
    let n = blob::write_f32(m, blob::BlobId::UNSPECIFIED, &mut buf)
        .map_err(|_| VectorError::OutputFull)?;
    let f = buf[..n].to_vec();
    let n = blob::write_q15(&q, blob::BlobId::UNSPECIFIED, &mut buf)
        .map_err(|_| VectorError::OutputFull)?;
    Ok((f, buf[..n].to_vec()))
}

/// Synthetic vectors of the recognition groups: seeded random networks, random and extreme
/// windows, a synthetic pose sequence with gaps and NaN, and refused blobs (another shape,
/// another version, truncated, a damaged parameter).
fn recog_synthetic(b: &mut Builder, rng: &mut Pcg32) -> Result<(), VectorError> {
    let nets: Vec<Box<recog::BoardNet>> = (0..3)
        .map(|_| random_net::<{ recog::INPUT }>(rng))
        .collect();
    let mut windows: Vec<[f32; recog::INPUT]> = (0..24)
        .map(|_| std::array::from_fn(|_| uniform(rng, -3.0, 3.0)))
        .collect();
    windows.push([8.0; recog::INPUT]);
    windows.push([-8.0; recog::INPUT]);
    windows.push([0.0; recog::INPUT]);
    let mut nan = [0.5f32; recog::INPUT];
    nan[7] = f32::NAN;
    windows.push(nan);
    let blobs: Vec<(Vec<u8>, Vec<u8>)> =
        nets.iter().map(|n| blobs_of(n)).collect::<Result<_, _>>()?;
    for (f, q) in &blobs {
        b.add(Group::MlpF32, |w| recog::encode_f32(w, f, &windows))?;
        b.add(Group::MlpInt16, |w| recog::encode_q15(w, f, q, &windows))?;
    }
    // refused blobs: another shape, another version, truncated, int16 given as f32
    let mut small = gesticam_core::mlp::Mlp::<10, 25, 90>::ZERO;
    small.l1.bias[0] = 1.0;
    let mut buf = vec![0u8; 1 << 16];
    let n = blob::write_f32(&small, blob::BlobId::UNSPECIFIED, &mut buf)
        .map_err(|_| VectorError::OutputFull)?;
    let other_shape = buf[..n].to_vec();
    let mut other_version = blobs[0].0.clone();
    other_version[4] = 3;
    let truncated = blobs[0].0[..blobs[0].0.len() / 2].to_vec();
    // one parameter byte changed: its CRC-32 no longer matches the header's
    let mut damaged = blobs[0].0.clone();
    if let Some(x) = damaged.last_mut() {
        *x ^= 0x01;
    }
    for bad in [
        &other_shape,
        &other_version,
        &truncated,
        &blobs[0].1,
        &damaged,
    ] {
        b.add(Group::MlpF32, |w| recog::encode_f32(w, bad, &windows[..2]))?;
    }
    // a synthetic pose sequence: slow and fast sinusoids, a gap, a NaN pose, a jump
    let frames: Vec<Option<[f32; recog::FEATURES]>> = (0..160)
        .map(|t| {
            if (60..64).contains(&t) {
                return None;
            }
            let speed = if t < 80 { 0.05 } else { 0.15 };
            let mut f: [f32; recog::FEATURES] =
                std::array::from_fn(|k| ((t as f32) * speed + k as f32 * 0.4).sin() * 2.0);
            if t == 100 {
                f[3] = f32::NAN;
            }
            if t == 120 {
                f[0] = 40.0;
            }
            Some(f)
        })
        .collect();
    let roles = SEEDED_ROLES;
    // the motion gate of the synthetic sequences
    let gate = GateConfig {
        lower: 0.3,
        upper: 6.0,
        idle_frames: 10,
        min_interval_frames: 1,
    };
    for fixed in [false, true] {
        let settings = recog::RecogSettings {
            fixed,
            gate,
            norm: PoseNorm::IDENTITY,
            decider: DeciderConfig {
                threshold: [0.6; recog::GESTURES],
                refractory_frames: 5,
                use_phase: fixed,
                rule: [HandRule::Either; recog::GESTURES],
                delay_frames: if fixed { 4 } else { 0 },
                gesture_refractory_frames: core::array::from_fn(|g| {
                    if fixed { 0 } else { 3 * g as u32 }
                }),
                // the fixed-point run has a delay to take from: gestures 1 and 10 go out 2
                // and 5 frames sooner
                gesture_early_frames: core::array::from_fn(|g| match (fixed, g) {
                    (true, 1) => 2,
                    (true, 10) => 5,
                    _ => 0,
                }),
                smoothing: if fixed { 0.0 } else { 0.5 },
            },
            ensemble: 1,
        };
        let nb: Vec<(Role, &[u8])> = roles
            .iter()
            .zip(&blobs)
            .map(|(r, (f, q))| (*r, if fixed { &q[..] } else { &f[..] }))
            .collect();
        b.add(Group::Gestures, |w| {
            recog::encode_gestures(w, &settings, &nb, &frames)
        })?;
    }
    // a role naming a gesture out of range is refused by the recogniser
    let settings = recog::RecogSettings {
        fixed: false,
        gate: GateConfig::default(),
        norm: PoseNorm::IDENTITY,
        decider: plain_decider(0.5, 5),
        ensemble: 1,
    };
    let bad_role = [(
        Role::Gesture {
            gesture: 40,
            hand: Hand::Body,
        },
        &blobs[0].0[..],
    )];
    b.add(Group::Gestures, |w| {
        recog::encode_gestures(w, &settings, &bad_role, &frames[..10])
    })?;
    // ensembles of two (each role the mean of two networks), in both formats
    let g0 = Role::Gesture {
        gesture: 0,
        hand: Hand::Body,
    };
    let g4 = Role::Gesture {
        gesture: 4,
        hand: Hand::Left,
    };
    for fixed in [false, true] {
        let pick = |k: usize| -> &[u8] { if fixed { &blobs[k].1 } else { &blobs[k].0 } };
        let pairs = [(g0, pick(0)), (g0, pick(1)), (g4, pick(2)), (g4, pick(0))];
        let s = recog::RecogSettings {
            fixed,
            ensemble: 2,
            // the single f32 networks' gate: the core test compares their outputs
            gate,
            ..settings
        };
        b.add(Group::Gestures, |w| {
            recog::encode_gestures(w, &s, &pairs, &frames)
        })?;
    }
    // refused ensembles: three networks in ensembles of two; a pair naming two roles
    let s2 = recog::RecogSettings {
        ensemble: 2,
        ..settings
    };
    let odd = [
        (g0, &blobs[0].0[..]),
        (g0, &blobs[1].0[..]),
        (g4, &blobs[2].0[..]),
    ];
    b.add(Group::Gestures, |w| {
        recog::encode_gestures(w, &s2, &odd, &frames[..10])
    })?;
    let mixed = [(g0, &blobs[0].0[..]), (g4, &blobs[1].0[..])];
    b.add(Group::Gestures, |w| {
        recog::encode_gestures(w, &s2, &mixed, &frames[..10])
    })
}

/// Vectors of a trained model over recorded sequences (not committed: they depend on the
/// model and on MSRC-12 data): for every network `mlp.f32` and `mlp.int16` on `windows`
/// windows, and the whole recogniser in each of `formats` (false f32, true int16) on each
/// sequence. The model must use all features (the board configuration).
pub fn generate_trained(
    nets: &[(Role, &recog::BoardNet, &recog::BoardNetQ)],
    settings: recog::RecogSettings,
    windows: &[[f32; recog::INPUT]],
    sequences: &[Vec<Option<[f32; recog::FEATURES]>>],
    formats: &[bool],
) -> Result<Vec<u8>, VectorError> {
    let mut b = Builder {
        records: Vec::new(),
        work: WorkBuffers::default(),
    };
    let mut blobs = Vec::new();
    let mut buf = vec![0u8; 1 << 16];
    for (_, f, q) in nets {
        let n = blob::write_f32(*f, blob::BlobId::UNSPECIFIED, &mut buf)
            .map_err(|_| VectorError::OutputFull)?;
        let fb = buf[..n].to_vec();
        let n = blob::write_q15(*q, blob::BlobId::UNSPECIFIED, &mut buf)
            .map_err(|_| VectorError::OutputFull)?;
        blobs.push((fb, buf[..n].to_vec()));
    }
    for (fb, qb) in &blobs {
        b.add(Group::MlpF32, |w| recog::encode_f32(w, fb, windows))?;
        b.add(Group::MlpInt16, |w| recog::encode_q15(w, fb, qb, windows))?;
    }
    for &fixed in formats {
        let s = recog::RecogSettings { fixed, ..settings };
        let nb: Vec<(Role, &[u8])> = nets
            .iter()
            .zip(&blobs)
            .map(|((r, _, _), (f, q))| (*r, if fixed { &q[..] } else { &f[..] }))
            .collect();
        for seq in sequences {
            b.add(Group::Gestures, |w| recog::encode_gestures(w, &s, &nb, seq))?;
        }
    }
    b.finish()
}

fn image_stages(b: &mut Builder) -> Result<(), VectorError> {
    let (w, h) = (160u16, 120u16);
    let seq: Vec<scene::SceneFrame> = (0..12).map(|t| scene::render(w, h, t, 5, SEED)).collect();
    let frames: Vec<&[u8]> = seq.iter().map(|f| f.yuyv.as_slice()).collect();
    let bgp = BackgroundParams::default();
    b.add(Group::BackgroundBoard, |wr| {
        frontend::encode_background(wr, &bgp, w, h, &frames[..8])
    })?;
    let bad = BackgroundParams {
        var_min: 90.0,
        ..bgp
    };
    b.add(Group::BackgroundBoard, |wr| {
        frontend::encode_background(wr, &bad, w, h, &frames[..1])
    })?;
    let small: Vec<scene::SceneFrame> = (0..8)
        .map(|t| scene::render(64, 48, t, 4, SEED + 1))
        .collect();
    let sf: Vec<&[u8]> = small.iter().map(|f| f.yuyv.as_slice()).collect();
    b.add(Group::BackgroundHost, |wr| {
        frontend::encode_background(wr, &bgp, 64, 48, &sf)
    })?;
    let shadows = BackgroundParams {
        detect_shadows: true,
        learning_rate: Some(0.01),
        ..bgp
    };
    b.add(Group::BackgroundHost, |wr| {
        frontend::encode_background(wr, &shadows, 64, 48, &sf)
    })?;

    let model = synthetic_skin_model();
    let skin_in: Vec<(&[u8], &[u8], &[u8])> = seq[5..8]
        .iter()
        .map(|f| (f.yuyv.as_slice(), f.person.as_slice(), f.skin.as_slice()))
        .collect();
    for (gamma, n) in [(0.8f32, 3), (0.3, 1)] {
        let p = SkinParams {
            gamma,
            min_frames: 1,
        };
        b.add(Group::Skin, |wr| {
            frontend::encode_skin(wr, &model, &p, w, h, &skin_in[..n])
        })?;
    }
    // Four luminance bands: band k keeps (k + 1)/4 of the one-band probability.
    let uv = model.prob_q16();
    let banded: Vec<u16> = (0..4)
        .flat_map(|k| uv.iter().map(move |&p| (p as u32 * (k + 1) / 4) as u16))
        .collect();
    let banded = SkinModel::from_q16(4, &banded).map_err(|_| VectorError::BadInput)?;
    let p = SkinParams::default();
    b.add(Group::Skin, |wr| {
        frontend::encode_skin(wr, &banded, &p, w, h, &skin_in[..3])
    })?;

    let n = w as usize * h as usize;
    let skin_prob: Vec<u8> = seq[8]
        .skin
        .iter()
        .zip(&seq[8].person)
        .map(|(&s, &p)| {
            if s != 0 {
                200
            } else if p != 0 {
                90
            } else {
                0
            }
        })
        .collect();
    let zeros = vec![0u8; n];
    let full = vec![255u8; n];
    let mut rng = Pcg32::seed_from_u64(SEED + 2);
    let speckle: Vec<u8> = (0..n)
        .map(|_| if rng.next_u32() % 5 == 0 { 255 } else { 0 })
        .collect();
    let images: [&[u8]; 4] = [&skin_prob, &zeros, &full, &speckle];
    b.add(Group::Blobs, |wr| {
        frontend::encode_blobs(wr, &BlobParams::default(), w, h, &images)
    })?;
    let loose = BlobParams {
        t_low: 100,
        t_high: 250,
        min_area: 1,
    };
    b.add(Group::Blobs, |wr| {
        frontend::encode_blobs(wr, &loose, w, h, &images)
    })?;

    let cfg = frontend::FrontendConfig {
        background: bgp,
        skin_model: model,
        skin: SkinParams::default(),
        blobs: BlobParams::default(),
        track: TrackParams::default(),
    };
    b.add(Group::Frontend, |wr| {
        frontend::encode_frontend(wr, &cfg, w, h, &frames[..10])
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracker_scene_converges_and_gives_features() {
        use gesticam_core::pipeline::frontend::{FrontEnd, FrontEndBuffers};
        use gesticam_core::pipeline::tracker::{StereoTracker, TrackerBuffers};
        use gesticam_core::pose::PoseFeatures;
        let (rig, skin, frames) = tracker_scene().unwrap();
        assert_eq!(frames.len(), 14);
        let (w, h) = (rig.left.intrinsics().width, rig.left.intrinsics().height);
        let (nm, nb, nl, ns) = FrontEnd::<2, 1, 1>::lens(w, h);
        let mut m = [vec![0u16; nm], vec![0u16; nm]];
        let mut k = [vec![0u8; nb], vec![0u8; nb]];
        let mut l = [vec![0u16; nl], vec![0u16; nl]];
        let mut p = [vec![0u16; ns], vec![0u16; ns]];
        let mut a = [vec![0u32; ns], vec![0u32; ns]];
        let mut e = vec![0u8; StereoTracker::<2, 1, 1>::eroded_len(w, h)];
        let [m0, m1] = &mut m;
        let [k0, k1] = &mut k;
        let [l0, l1] = &mut l;
        let [p0, p1] = &mut p;
        let [a0, a1] = &mut a;
        let buf = TrackerBuffers {
            left: FrontEndBuffers {
                model: m0,
                masks: k0,
                labels: l0,
                parent: p0,
                area: a0,
            },
            right: FrontEndBuffers {
                model: m1,
                masks: k1,
                labels: l1,
                parent: p1,
                area: a1,
            },
            eroded: &mut e,
        };
        let params = TrackerParams::default();
        let mut tr = StereoTracker::<2, 1, 1>::new(rig, buf, skin, &params).unwrap();
        let mut pf = PoseFeatures::new(rig.left_height_above_floor_mm, params.arms.ratios);
        let (mut converged, mut with_features, mut both_hands) = (0, 0, 0);
        for (left, right) in &frames {
            let o = tr
                .push(
                    &gesticam_core::image::YuyvFrame::packed(left, w, h).unwrap(),
                    &gesticam_core::image::YuyvFrame::packed(right, w, h).unwrap(),
                )
                .unwrap();
            converged += usize::from(o.pose.is_some_and(|p| p.converged));
            both_hands += usize::from(o.located.targets.iter().all(|t| t.is_some()));
            with_features += usize::from(pf.push_tracked(o.camera_pose().as_ref()).is_some());
        }
        // the vector exercises every stage: the head and both hands located, the filters
        // converged, features made
        assert!(
            both_hands >= 6,
            "head and hands located in {both_hands} frames"
        );
        assert!(converged >= 6, "converged in {converged} frames");
        assert!(with_features >= 6, "features in {with_features} frames");
    }

    #[test]
    fn the_pipeline_vectors_scene_gives_features_and_events() {
        use crate::tracker::eval::{packed, with_tracker};
        use gesticam_core::gestures::Recognizer;
        use gesticam_core::mlp::Mean;
        use gesticam_core::pipeline::gestures::GesturePipeline;
        let (rig, skin, frames) = tracker_scene().unwrap();
        let (w, h) = (rig.left.intrinsics().width, rig.left.intrinsics().height);
        let nets: Vec<recog::CameraNet> = pipeline_nets().into_iter().map(|n| *n).collect();
        let means: Vec<Mean<'_, recog::CameraNet>> =
            nets.chunks(1).map(|c| Mean::new(c).unwrap()).collect();
        let s = pipeline_settings();
        let rec = Recognizer::<
            CAMERA_FEATURES,
            { recog::WINDOW },
            { recog::CAMERA_INPUT },
            { recog::GESTURES },
            { recog::MAX_NETS },
            Mean<'_, recog::CameraNet>,
        >::new(s.norm, s.gate, &means, &SEEDED_ROLES, s.decider)
        .unwrap();
        let (features, events) =
            with_tracker::<2, 1, 1, _>(&rig, (w, h), &skin, &TrackerParams::default(), |tr| {
                let mut p = GesturePipeline::new(tr, rec);
                let (mut features, mut events) = (0, 0);
                for (t, (l, r)) in frames.iter().enumerate() {
                    let o = p
                        .push(&packed(l, (w, h), t)?, &packed(r, (w, h), t)?)
                        .map_err(|e| anyhow::anyhow!("{e}"))?;
                    features += usize::from(o.features.is_some());
                    events += usize::from(o.recognition.event.is_some());
                }
                Ok((features, events))
            })
            .unwrap();
        // the vector exercises the recogniser too: features reach it and events fire
        assert!(features >= 6, "features in {features} frames");
        assert!(events >= 1, "{events} events");
    }

    #[test]
    fn generation_is_deterministic_and_covers_every_group() {
        let a = generate().unwrap();
        let b = generate().unwrap();
        assert_eq!(a, b);
        let f = vectors::VectorFile::parse(&a).unwrap();
        for g in Group::ALL {
            assert!(
                f.records().any(|r| r.group == g.id()),
                "{g:?} has no vector"
            );
        }
    }
}
