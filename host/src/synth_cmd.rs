//! `gesticam synth`: renders stereo scenes with ground truth from real motion
//! ([`crate::synth`]). Every setting is a flag; `--from DIR/scene.toml` renders a written scene
//! again, byte for byte.

use crate::synth::settings::{
    BackgroundSource, DropMode, MotionSource, SceneSettings, Sleeves, parse_drops,
    parse_light_steps, parse_triple,
};
use crate::synth::{BUNDLED_RIG, render_scene};
use anyhow::{Result, bail};
use std::path::PathBuf;

/// `gesticam synth`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Render the scene a `scene.toml` describes (every other scene flag is then refused).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Output folder (created; files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write side-by-side pictures of every frame with the true skeleton, and one contact
    /// sheet per sequence, into this folder.
    #[arg(long)]
    pub draw: Option<PathBuf>,
    /// MSRC-12 folder to take motion from.
    #[arg(long, conflicts_with = "motion")]
    pub msrc12: Option<PathBuf>,
    /// MSRC-12 subjects.
    #[arg(long, default_value = "1-10")]
    pub subjects: String,
    /// At most this many MSRC-12 sequences of each gesture, from the subjects in order (0 = all).
    #[arg(long, default_value_t = 0)]
    pub per_gesture: u32,
    /// Only these MSRC-12 gestures, comma-separated numbers 1 to 12 (default: all).
    #[arg(long, value_delimiter = ',')]
    pub gestures: Vec<u8>,
    /// Generated motion instead: comma-separated gestures of pointing, hello, attention.
    #[arg(long)]
    pub motion: Option<String>,
    /// Generated sequences.
    #[arg(long, default_value_t = 3)]
    pub count: u32,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A rig TOML from `gesticam calibrate` (default: the bundled rig, calibrated from
    /// Bouguet's stereo chessboards; write `bundled` for it explicitly).
    #[arg(long, default_value = BUNDLED_RIG)]
    pub rig: PathBuf,
    /// Image size (the rig's intrinsics scale to it).
    #[arg(long, default_value = "320x240")]
    pub size: String,
    /// The left camera's offset from the Kinect, mm, in the Kinect's axes (x towards the
    /// Kinect's left, y up, z towards the person).
    #[arg(long, default_value = "0,0,0")]
    pub camera_offset_mm: String,
    /// The left camera's yaw (to its left), pitch (down) and roll, degrees.
    #[arg(long, default_value = "0,0,0")]
    pub camera_rotation_deg: String,
    /// Background: `room` (generated) or an image file or folder of frames (looped).
    #[arg(long, default_value = "room")]
    pub background: String,
    /// Distance of an image background's backdrop from the camera, mm.
    #[arg(long, default_value_t = 4000.0)]
    pub background_distance_mm: f32,
    /// Width of an image background's backdrop, mm.
    #[arg(long, default_value_t = 6000.0)]
    pub background_width_mm: f32,
    /// A UCI-format skin table whose skin rows give the skin colours (default: the shared
    /// data's, `$GESTICAM_DATA/skin/uci-skin-nonskin-dev.txt`).
    #[arg(long)]
    pub skin_table: Option<PathBuf>,
    /// Sleeves.
    #[arg(long, value_enum, default_value = "mixed")]
    pub sleeves: Sleeves,
    /// Sensor noise, grey levels (standard deviation on Y).
    #[arg(long, default_value_t = 2.0)]
    pub noise: f32,
    /// Illumination drift: relative amplitude of a 300-frame sinusoid.
    #[arg(long, default_value_t = 0.03)]
    pub drift: f32,
    /// Illumination steps, FRAME:GAIN,… (every pixel times GAIN from FRAME on).
    #[arg(long, default_value = "")]
    pub light_step: String,
    /// The right camera's exposure relative to the left's.
    #[arg(long, default_value_t = 0.95)]
    pub exposure_right: f32,
    /// Dropped frames, START:COUNT,…
    #[arg(long, default_value = "")]
    pub drop: String,
    /// What a dropped frame shows.
    #[arg(long, value_enum, default_value = "repeat")]
    pub drop_mode: DropMode,
    /// The rig moved after calibration: the right camera rendered turned by this many degrees.
    #[arg(long, default_value_t = 0.0)]
    pub rig_error_deg: f32,
    /// The right camera this many frames behind the left.
    #[arg(long, default_value_t = 0)]
    pub sync_offset: u32,
    /// At most this many frames per sequence (0 = all), not counting the lead-in.
    #[arg(long, default_value_t = 0)]
    pub max_frames: u32,
    /// Frames of the empty room before each sequence's motion.
    #[arg(long, default_value_t = 30)]
    pub lead_in: u32,
}

impl Args {
    /// The scene these flags describe.
    pub fn settings(&self) -> Result<SceneSettings> {
        let motion = match (&self.msrc12, &self.motion) {
            (Some(dir), None) => MotionSource::Msrc12 {
                dir: dir.clone(),
                subjects: self.subjects.clone(),
                per_gesture: self.per_gesture,
                gestures: self.gestures.clone(),
            },
            (None, Some(m)) => MotionSource::Generated {
                gestures: m.split(',').map(|g| g.trim().to_string()).collect(),
                count: self.count,
            },
            _ => bail!("give --msrc12 DIR (recorded motion) or --motion pointing,hello,attention"),
        };
        let background = if self.background == "room" {
            BackgroundSource::Room
        } else {
            BackgroundSource::Image {
                path: PathBuf::from(&self.background),
                distance_mm: self.background_distance_mm,
                width_mm: self.background_width_mm,
            }
        };
        let s = SceneSettings {
            motion,
            rig: self.rig.clone(),
            size: crate::cli::parse_size("--size", &self.size)?,
            camera_offset_mm: parse_triple(&self.camera_offset_mm, "--camera-offset-mm")?,
            camera_rotation_deg: parse_triple(&self.camera_rotation_deg, "--camera-rotation-deg")?,
            background,
            skin_table: self
                .skin_table
                .clone()
                .unwrap_or_else(|| crate::data::data_root().join("skin/uci-skin-nonskin-dev.txt")),
            sleeves: self.sleeves,
            noise: self.noise,
            drift: self.drift,
            light_steps: parse_light_steps(&self.light_step)?,
            exposure_right: self.exposure_right,
            seed: self.seed,
            drop: parse_drops(&self.drop)?,
            drop_mode: self.drop_mode,
            rig_error_deg: self.rig_error_deg,
            sync_offset_frames: self.sync_offset,
            max_frames: self.max_frames,
            lead_in_frames: self.lead_in,
        };
        s.validate()?;
        Ok(s)
    }
}

/// Runs `gesticam synth`.
pub fn handle(a: &Args) -> Result<()> {
    let s = match &a.from {
        Some(p) => {
            if a.msrc12.is_some() || a.motion.is_some() {
                bail!(
                    "--from {} holds every setting: give no --msrc12 or --motion with it",
                    p.display()
                );
            }
            SceneSettings::load(p)?
        }
        None => a.settings()?,
    };
    let sum = render_scene(&s, &a.out, a.draw.as_deref(), true)?;
    println!(
        "rendered {} sequences, {} stereo {}x{} frames in {:.1} s ({:.0} stereo frames per second, one thread); camera {:.0} mm above the floor",
        sum.sequences,
        sum.frames,
        s.size[0],
        s.size[1],
        sum.seconds,
        sum.frames_per_second,
        sum.camera_height_mm
    );
    println!(
        "wrote {} (NAME.left.y4m, NAME.right.y4m, NAME.truth.jsonl, NAME.gcrec per sequence; rig.toml, scene.toml)",
        a.out.display()
    );
    if let Some(d) = &a.draw {
        println!(
            "pictures in {} (NAME.sheet.png: one contact sheet per sequence)",
            d.display()
        );
    }
    Ok(())
}
