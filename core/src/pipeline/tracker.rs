//! The stereo tracker: both cameras' front ends → head and hands located in space → body
//! model → coupled yaw/arm filters → the pose, per stereo frame.
//!
//! Memory: the front ends' buffers and two eroded masks (`w·h` bytes each) are lent by the
//! caller ([`TrackerBuffers`]); the tracker holds the front ends, the locator (about 18 KB of
//! particles), the arm tracker (about 50 KB) and the rig.
//!
//! Guarantees: [`StereoTracker::new`] validates the rig (its image size must be the frames'),
//! every parameter and every buffer once; [`StereoTracker::push`] then refuses only frames of
//! another size. When the head has not been located for [`TrackerParams::lost_frames`] frames
//! the person counts as gone and every filter starts afresh.

use super::frontend::{FrontEnd, FrontEndBuffers, FrontEndError, FrontEndParams, FrontEndStats};
use crate::arm_tracker::{ArmError, ArmInput, ArmParams, ArmTracker, HandSeen, Pose};
use crate::camera::{CameraError, StereoRig};
use crate::image::{ImageError, Mask, YuyvFrame};
use crate::locate::{LocateParams, Located, Locator, Target};
use crate::pose::CameraPose;
use crate::skin::SkinModel;
use core::fmt;
use rand_core::SeedableRng;
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};

/// Every tracker parameter, with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerParams {
    /// Both cameras' front ends.
    pub frontend: FrontEndParams,
    /// Locating head and hands.
    pub locate: LocateParams,
    /// The arm filters.
    pub arms: ArmParams,
    /// Frames without a located head after which the person counts as gone (30).
    pub lost_frames: u32,
    /// Erode the foreground masks (3x3) before the elbow term reads them (true).
    pub erode: bool,
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams {
            frontend: FrontEndParams::default(),
            locate: LocateParams::default(),
            arms: ArmParams::default(),
            lost_frames: 30,
            erode: true,
        }
    }
}

/// Why the tracker failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum TrackerError {
    /// The rig is unusable, or for another image size.
    Rig(CameraError),
    /// The frames are not the rig's size: `(width, height)` of the rig and of the frame.
    FrameSize {
        /// The rig's image size.
        rig: (u16, u16),
        /// The frame's.
        frame: (u16, u16),
    },
    /// A front end failed.
    FrontEnd(FrontEndError),
    /// The arm tracker's parameters.
    Arms(ArmError),
    /// The locator's parameters.
    Locate(crate::locate::BadLocateParameter),
    /// A lent buffer is too small.
    Buffer {
        /// Which.
        what: &'static str,
        /// Values needed.
        needed: usize,
    },
    /// An image view.
    Image(ImageError),
}

impl fmt::Display for TrackerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrackerError::Rig(e) => write!(f, "rig: {e}"),
            TrackerError::FrameSize { rig, frame } => write!(
                f,
                "the rig is for {}x{} images, the frame is {}x{}",
                rig.0, rig.1, frame.0, frame.1
            ),
            TrackerError::FrontEnd(e) => write!(f, "front end: {e}"),
            TrackerError::Arms(e) => write!(f, "{e}"),
            TrackerError::Locate(e) => write!(f, "{e}"),
            TrackerError::Buffer { what, needed } => {
                write!(f, "tracker buffer {what} needs {needed} values")
            }
            TrackerError::Image(e) => write!(f, "tracker image: {e}"),
        }
    }
}

impl core::error::Error for TrackerError {}

/// The frame-sized storage a tracker borrows.
#[derive(Debug)]
pub struct TrackerBuffers<'a> {
    /// The left camera's front end.
    pub left: FrontEndBuffers<'a>,
    /// The right camera's.
    pub right: FrontEndBuffers<'a>,
    /// The eroded foreground masks (`2·w·h` bytes).
    pub eroded: &'a mut [u8],
}

/// What one stereo frame gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerOutput {
    /// Head and hands, per camera and in space.
    pub located: Located,
    /// The pose, once a body is known.
    pub pose: Option<Pose>,
    /// The front ends' counts, left and right.
    pub frontend: [FrontEndStats; 2],
}

impl TrackerOutput {
    /// The frame's pose as the camera features read it ([`crate::pose::CameraPose`]): the
    /// tracked head, yaw and arm angles, and each hand where the locator found it (the arm
    /// filter's hand where it did not). `None` without a pose.
    pub fn camera_pose(&self) -> Option<CameraPose> {
        let p = self.pose?;
        let hand = |t: Target, k: usize| self.located.position(t).unwrap_or(p.hands_mm[k]);
        Some(CameraPose {
            head_mm: p.head_mm,
            yaw_rad: p.yaw_rad,
            angles: p.angles,
            hands_mm: [hand(Target::LeftHand, 0), hand(Target::RightHand, 1)],
        })
    }
}

/// Erodes a mask with a 3x3 square: a pixel stays 255 only when its 8 neighbours are 255 (the
/// image border counts as background).
fn erode(src: &[u8], dst: &mut [u8], w: usize, h: usize) {
    for y in 0..h {
        for x in 0..w {
            let mut all = x > 0 && y > 0 && x + 1 < w && y + 1 < h;
            if all {
                'n: for dy in 0..3 {
                    for dx in 0..3 {
                        if src.get((y + dy - 1) * w + x + dx - 1) != Some(&255) {
                            all = false;
                            break 'n;
                        }
                    }
                }
            }
            if let Some(d) = dst.get_mut(y * w + x) {
                *d = if all { 255 } else { 0 };
            }
        }
    }
}

/// The stereo tracker over front ends of `K` modes, `C` channels, tiles of `L`.
pub struct StereoTracker<'a, const K: usize, const C: usize, const L: usize> {
    rig: StereoRig,
    p: TrackerParams,
    left: FrontEnd<'a, K, C, L>,
    right: FrontEnd<'a, K, C, L>,
    eroded: &'a mut [u8],
    locator: Locator,
    arms: ArmTracker,
    rng: Pcg32,
    absent: u32,
    /// The last pose's yaw (0 before any), the locator's hint.
    yaw: f32,
}

impl<'a, const K: usize, const C: usize, const L: usize> StereoTracker<'a, K, C, L> {
    /// Bytes of [`TrackerBuffers::eroded`] for `w × h`.
    pub const fn eroded_len(width: u16, height: u16) -> usize {
        2 * width as usize * height as usize
    }

    /// A tracker for `rig`'s image size.
    pub fn new(
        rig: StereoRig,
        buf: TrackerBuffers<'a>,
        skin: SkinModel,
        p: &TrackerParams,
    ) -> Result<Self, TrackerError> {
        rig.check().map_err(TrackerError::Rig)?;
        let k = *rig.left.intrinsics();
        let (w, h) = (k.width, k.height);
        let need = Self::eroded_len(w, h);
        if buf.eroded.len() < need {
            return Err(TrackerError::Buffer {
                what: "eroded",
                needed: need,
            });
        }
        let arms = ArmTracker::new(p.arms).map_err(TrackerError::Arms)?;
        p.locate.validate().map_err(TrackerError::Locate)?;
        Ok(StereoTracker {
            rig,
            p: *p,
            left: FrontEnd::new(buf.left, w, h, skin.clone(), &p.frontend)
                .map_err(TrackerError::FrontEnd)?,
            right: FrontEnd::new(buf.right, w, h, skin, &p.frontend)
                .map_err(TrackerError::FrontEnd)?,
            eroded: &mut buf.eroded[..need],
            locator: Locator::new(p.locate),
            arms,
            rng: Pcg32::seed_from_u64(p.arms.seed ^ 0x6c6f_6361_7465),
            absent: 0,
            yaw: 0.0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &TrackerParams {
        &self.p
    }

    /// The rig.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The left and right front ends (their masks and hypotheses of the last frame).
    pub fn front_ends(&self) -> (&FrontEnd<'a, K, C, L>, &FrontEnd<'a, K, C, L>) {
        (&self.left, &self.right)
    }

    /// One stereo frame.
    pub fn push(
        &mut self,
        left: &YuyvFrame<'_>,
        right: &YuyvFrame<'_>,
    ) -> Result<TrackerOutput, TrackerError> {
        let size = self.left.size();
        for f in [left, right] {
            if (f.width(), f.height()) != size {
                return Err(TrackerError::FrameSize {
                    rig: size,
                    frame: (f.width(), f.height()),
                });
            }
        }
        let frontend = [
            self.left.push(left).map_err(TrackerError::FrontEnd)?,
            self.right.push(right).map_err(TrackerError::FrontEnd)?,
        ];
        let skin = [
            self.left
                .skin_probability()
                .map_err(TrackerError::FrontEnd)?,
            self.right
                .skin_probability()
                .map_err(TrackerError::FrontEnd)?,
        ];
        let located = self.locator.update(
            &self.rig,
            self.left.hypotheses(),
            self.right.hypotheses(),
            Some(skin),
            self.yaw,
            &mut self.rng,
        );
        let (w, h) = (size.0 as usize, size.1 as usize);
        let n = w * h;
        if self.p.erode {
            let (el, er) = self.eroded.split_at_mut(n);
            let fl = self.left.foreground().map_err(TrackerError::FrontEnd)?;
            let fr = self.right.foreground().map_err(TrackerError::FrontEnd)?;
            erode(fl.data(), el, w, h);
            erode(fr.data(), er, w, h);
        }
        let pose = match located.position(Target::Head) {
            Some(head) => {
                self.absent = 0;
                let hand = |t: Target| {
                    located.targets[t as usize].map_or(HandSeen::default(), |s| HandSeen {
                        pixels: s.pixels,
                        position_mm: s.position_mm,
                    })
                };
                let (ml, mr) = if self.p.erode {
                    let (el, er) = self.eroded.split_at(n);
                    (
                        Mask::new(el, size.0, size.1, w).map_err(TrackerError::Image)?,
                        Mask::new(er, size.0, size.1, w).map_err(TrackerError::Image)?,
                    )
                } else {
                    (
                        self.left.foreground().map_err(TrackerError::FrontEnd)?,
                        self.right.foreground().map_err(TrackerError::FrontEnd)?,
                    )
                };
                let input = ArmInput {
                    head_mm: head,
                    hands: [hand(Target::LeftHand), hand(Target::RightHand)],
                    foreground: [Some(ml), Some(mr)],
                };
                self.arms.update(&self.rig, &input)
            }
            None => {
                self.absent = self.absent.saturating_add(1);
                if self.absent >= self.p.lost_frames {
                    self.locator.reset();
                    self.arms.reset();
                    self.yaw = 0.0;
                }
                None
            }
        };
        if let Some(p) = &pose {
            self.yaw = p.yaw_rad;
        }
        Ok(TrackerOutput {
            located,
            pose,
            frontend,
        })
    }
}
