//! Every setting of a rendered scene: what `gesticam synth` takes on its command line and writes
//! to `scene.toml`, so `gesticam synth --from scene.toml` renders the same bytes again.
//!
//! Guarantees: [`SceneSettings::validate`] checks every field against its stated range and
//! names the field and the value; nothing is clamped.

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Where the motion comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum MotionSource {
    /// MSRC-12 Kinect recordings.
    Msrc12 {
        /// The folder of `.csv[.gz]` and `.tagstream` files.
        dir: PathBuf,
        /// Subjects, e.g. `1-10` or `1,3`.
        subjects: String,
        /// At most this many sequences of each gesture, taken from the subjects in order
        /// (0 = all).
        per_gesture: u32,
        /// Only these gestures (MSRC-12 numbers 1..=12; empty = all).
        #[serde(default)]
        gestures: Vec<u8>,
    },
    /// The motion generator of the thesis's three gestures ([`super::motion::generate`]).
    Generated {
        /// Gestures to draw from: `pointing`, `hello`, `attention`.
        gestures: Vec<String>,
        /// Sequences to generate.
        count: u32,
    },
}

/// Sleeves of the people's clothes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Sleeves {
    /// Long sleeves: only hands, neck and face show skin.
    Long,
    /// Short sleeves: the forearms and the lower half of the upper arms show skin.
    Short,
    /// Long or short, drawn per person.
    Mixed,
}

/// What a dropped frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum DropMode {
    /// The last delivered frame again (a driver that repeats its buffer).
    Repeat,
    /// A black frame (Y 16, U and V 128).
    Black,
}

/// The background behind the person.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum BackgroundSource {
    /// A generated room: textured floor, back wall and side walls.
    Room,
    /// A still image or a folder of frames (real video, looped) on a backdrop plane.
    Image {
        /// The image file or folder of images.
        path: PathBuf,
        /// The backdrop's distance from the left camera along its forward axis, mm.
        distance_mm: f32,
        /// The backdrop's width, mm (its height follows the image's aspect ratio).
        width_mm: f32,
    },
}

/// A step of the illumination at a frame: every pixel's brightness times `gain` from then on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightStep {
    /// First frame of the new illumination.
    pub frame: u32,
    /// Brightness factor, 0.1 to 4.
    pub gain: f32,
}

/// Every setting of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSettings {
    /// The motion.
    pub motion: MotionSource,
    /// A rig TOML from `gesticam calibrate` (its intrinsics scale to `size`).
    pub rig: PathBuf,
    /// Image size `[width, height]`, even width, 16 to 4096.
    pub size: [u16; 2],
    /// The left camera's position relative to the Kinect's, in the Kinect's axes (x towards the
    /// Kinect's left — a person facing it has it on their right —, y up, z towards the
    /// person), mm.
    pub camera_offset_mm: [f32; 3],
    /// The left camera's orientation relative to the Kinect's, degrees: yaw (turned to the
    /// camera's left, about the vertical), pitch (looking down), roll (about the optical axis,
    /// clockwise as the camera sees), each −90 to 90.
    pub camera_rotation_deg: [f32; 3],
    /// The background.
    pub background: BackgroundSource,
    /// A UCI-format skin table (`B G R label`); skin colours are drawn from its skin rows.
    pub skin_table: PathBuf,
    /// Sleeves.
    pub sleeves: Sleeves,
    /// Sensor noise: standard deviation of the Gaussian added to Y, in grey levels, 0 to 30
    /// (half of it to U and V).
    pub noise: f32,
    /// Slow illumination drift: a sinusoid of this relative amplitude with a period of 300
    /// frames, 0 to 0.5.
    pub drift: f32,
    /// Illumination steps.
    pub light_steps: Vec<LightStep>,
    /// The right camera's exposure relative to the left one's, 0.5 to 2.
    pub exposure_right: f32,
    /// Seed of every random choice (skin colours, clothes, noise, generated motion).
    pub seed: u64,
    /// Dropped frames: `[start, count]` runs (0-based frames).
    pub drop: Vec<[u32; 2]>,
    /// What a dropped frame shows.
    pub drop_mode: DropMode,
    /// A rig that moved after calibration: the right camera is rendered turned by this many
    /// degrees about its vertical axis, while the written rig stays the calibrated one, −10 to
    /// 10.
    pub rig_error_deg: f32,
    /// The right camera sees the motion this many frames late (0 to 10).
    pub sync_offset_frames: u32,
    /// At most this many frames per sequence (0 = all), counted before the lead-in.
    pub max_frames: u32,
    /// Frames of the empty room before each sequence's motion begins (0 to 3000): the cameras
    /// see the room before the person walks in, as an installed camera does.
    pub lead_in_frames: u32,
}

impl SceneSettings {
    /// Checks every field; errors name the field, the value and the range.
    pub fn validate(&self) -> Result<()> {
        let [w, h] = self.size;
        if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) || w % 2 != 0 {
            bail!("size {w}x{h}: expected an even width and both 16 to 4096 pixels");
        }
        let finite_in = |name: &str, v: f32, lo: f32, hi: f32| -> Result<()> {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                bail!("{name} {v}: expected a number from {lo} to {hi}");
            }
            Ok(())
        };
        for (k, &v) in self.camera_offset_mm.iter().enumerate() {
            finite_in(&format!("camera_offset_mm[{k}]"), v, -10_000.0, 10_000.0)?;
        }
        for (k, &v) in self.camera_rotation_deg.iter().enumerate() {
            finite_in(&format!("camera_rotation_deg[{k}]"), v, -90.0, 90.0)?;
        }
        finite_in("noise", self.noise, 0.0, 30.0)?;
        finite_in("drift", self.drift, 0.0, 0.5)?;
        finite_in("exposure_right", self.exposure_right, 0.5, 2.0)?;
        finite_in("rig_error_deg", self.rig_error_deg, -10.0, 10.0)?;
        for s in &self.light_steps {
            finite_in("light_steps gain", s.gain, 0.1, 4.0)?;
        }
        if self.lead_in_frames > 3000 {
            bail!("lead_in_frames {}: expected 0 to 3000", self.lead_in_frames);
        }
        if self.sync_offset_frames > 10 {
            bail!(
                "sync_offset_frames {}: expected 0 to 10",
                self.sync_offset_frames
            );
        }
        if let Some(d) = self.drop.iter().find(|d| d[1] == 0) {
            bail!(
                "drop {}:{}: a run of dropped frames needs a count of at least 1",
                d[0],
                d[1]
            );
        }
        match &self.motion {
            MotionSource::Generated { gestures, count } => {
                if *count == 0 || *count > 10_000 {
                    bail!("motion count {count}: expected 1 to 10000 sequences");
                }
                if gestures.is_empty() {
                    bail!("motion gestures: name at least one of pointing, hello, attention");
                }
                for g in gestures {
                    if super::motion::Generated::from_name(g).is_none() {
                        bail!(
                            "unknown motion {g:?}: the generator makes pointing, hello and attention"
                        );
                    }
                }
            }
            MotionSource::Msrc12 {
                subjects, gestures, ..
            } => {
                crate::recognition::dataset::parse_subjects(subjects)?;
                if let Some(g) = gestures.iter().find(|g| !(1..=12).contains(*g)) {
                    bail!("gesture {g}: MSRC-12 gestures are 1 to 12");
                }
            }
        }
        if let BackgroundSource::Image {
            distance_mm,
            width_mm,
            ..
        } = &self.background
        {
            finite_in("background distance_mm", *distance_mm, 500.0, 100_000.0)?;
            finite_in("background width_mm", *width_mm, 100.0, 200_000.0)?;
        }
        Ok(())
    }

    /// Reads a `scene.toml`.
    pub fn load(path: &Path) -> Result<SceneSettings> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let s: SceneSettings = toml::from_str(&text)
            .with_context(|| format!("{}: not a scene file", path.display()))?;
        s.validate()
            .with_context(|| format!("{}: bad scene setting", path.display()))?;
        Ok(s)
    }
}

/// Parses `A,B,C` into three numbers (`what` names the flag in errors).
pub fn parse_triple(s: &str, what: &str) -> Result<[f32; 3]> {
    let v: Vec<&str> = s.split(',').map(str::trim).collect();
    if v.len() != 3 {
        bail!("{what} {s:?}: expected three comma-separated numbers");
    }
    let mut out = [0f32; 3];
    for (o, t) in out.iter_mut().zip(&v) {
        *o = t
            .parse()
            .with_context(|| format!("{what} {s:?}: {t:?} is not a number"))?;
    }
    Ok(out)
}

/// Parses `START:COUNT,START:COUNT,…`.
pub fn parse_drops(s: &str) -> Result<Vec<[u32; 2]>> {
    s.split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (a, b) = p
                .split_once(':')
                .with_context(|| format!("--drop {p:?}: expected START:COUNT"))?;
            Ok([
                a.trim()
                    .parse()
                    .with_context(|| format!("--drop {p:?}: start"))?,
                b.trim()
                    .parse()
                    .with_context(|| format!("--drop {p:?}: count"))?,
            ])
        })
        .collect()
}

/// Parses `FRAME:GAIN,…`.
pub fn parse_light_steps(s: &str) -> Result<Vec<LightStep>> {
    s.split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (a, b) = p
                .split_once(':')
                .with_context(|| format!("--light-step {p:?}: expected FRAME:GAIN"))?;
            Ok(LightStep {
                frame: a
                    .trim()
                    .parse()
                    .with_context(|| format!("--light-step {p:?}: frame"))?,
                gain: b
                    .trim()
                    .parse()
                    .with_context(|| format!("--light-step {p:?}: gain"))?,
            })
        })
        .collect()
}
