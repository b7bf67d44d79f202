//! Locating the head and the hands in space (thesis §4.1) from the two cameras' skin-object
//! hypotheses.
//!
//! **Assignment in the images.** Once at least [`LocateParams::min_hypotheses`] hypotheses in
//! a camera have lived [`LocateParams::min_age`] frames (t_h), the highest of them (smallest
//! `v`: the user enters standing) is the head; of the others, the two largest are the hands,
//! the one on the image's right the person's left (they face the cameras) — until they are
//! found again by their hypotheses' ids, which follow them while they cross. The same in both
//! cameras.
//!
//! **In space**, two ways ([`Method`]):
//! - [`Method::Stereo`] (the default): the two cameras' hypotheses of one target are
//!   triangulated ([`crate::camera::StereoRig::triangulate`]); the pair is refused when the rays
//!   miss each other by more than [`LocateParams::max_ray_gap_mm`] or the point lies outside the
//!   room volume. A chosen target's match is then refined to a fraction of a pixel by comparing
//!   its skin-probability patch along the epipolar line ([`LocateParams::refine_px`]): on
//!   scenes rendered from MSRC-12 p01 this took the located hands' median error from 128 to
//!   84 mm (BENCHMARKS.md).
//! - [`Method::Particles`] (the thesis's eq. 47): particles spread uniformly through the room
//!   volume, each projected into both cameras and weighted `w = Π_cam max((T_W − d)/T_W, 0)`
//!   against the target's centroid there (`d` its distance in pixels); particles below `W_min`
//!   are drawn again uniformly, the rest resampled and jittered; the target is located (the
//!   weighted mean) once the best weight reaches `W_max`, and then the set shrinks to
//!   [`LocateParams::particles_converged`].
//!
//! The room volume: depth [`LocateParams::min_depth_mm`]..[`LocateParams::max_depth_mm`] ahead
//! of the left camera, from the floor up to [`LocateParams::ceiling_mm`] above it, within the
//! left camera's view.
//!
//! Guarantees: fixed capacity ([`MAX_LOCATE_PARTICLES`] per target); every random choice from
//! the caller's generator; a target that cannot be located is `None`, never a NaN position.

use crate::camera::StereoRig;
use crate::hypotheses::Hypothesis;
use crate::image::Mask;
use crate::math::Vec3;
use crate::particles::{ParticleSet, uniform01};
use rand_core::Rng;
use serde::{Deserialize, Serialize};

/// Most particles per located target.
pub const MAX_LOCATE_PARTICLES: usize = 512;

/// How targets are put in space.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Method {
    /// Triangulate the two cameras' hypotheses of each target.
    Stereo,
    /// The thesis's particles in space (eq. 47).
    Particles,
}

/// Locator parameters, with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LocateParams {
    /// How targets are put in space (stereo).
    pub method: Method,
    /// t_h: frames a hypothesis must have lived to count (1).
    pub min_age: u32,
    /// Hypotheses (of age t_h) each camera needs before the head is assigned (2).
    pub min_hypotheses: u32,
    /// Largest miss of a target's two rays, mm (60).
    pub max_ray_gap_mm: f32,
    /// Nearest depth of the room volume, mm (600).
    pub min_depth_mm: f32,
    /// Farthest depth of the room volume, mm (6000).
    pub max_depth_mm: f32,
    /// Height of the room volume above the floor, mm (2600).
    pub ceiling_mm: f32,
    /// Particles per target while searching (400).
    pub particles: u32,
    /// Particles per target once located (100).
    pub particles_converged: u32,
    /// T_W: the distance from a centroid at which a particle's weight reaches 0, pixels (20).
    pub t_w_px: f32,
    /// W_min: particles below are drawn again (0.05).
    pub w_min: f32,
    /// W_max: the best weight at which a target counts as located (0.6).
    pub w_max: f32,
    /// Standard deviation of the particles' jitter, mm (25).
    pub jitter_mm: f32,
    /// Smoothing of a target's depth along the left camera's ray, `d ← a·d + (1 − a)·d_new`
    /// (0.7; 0 = off): a pixel of disparity is 10 % of the depth at 3 m with a 10 cm baseline
    /// at 320 px, so a target's depth is far noisier than its direction.
    pub depth_smoothing: f32,
    /// The same for the head, which moves slower than the hands (0.9).
    pub head_depth_smoothing: f32,
    /// A measured depth this far from the smoothed one is ignored for up to 5 frames, mm (250).
    pub depth_jump_mm: f32,
    /// How far behind its skin's triangulated centroid (the face) the head's centre lies, along
    /// the ray, mm (40). Not the face's surface: the two images' skin outlines run along the
    /// hairline, jaw and cheeks, about as deep as the head's centre, so the match lies well
    /// behind the nose (docs/tracker-experiments.md has the measurement).
    pub head_offset_mm: f32,
    /// How far behind its skin's centroid a hand's centre lies, mm (20).
    pub hand_offset_mm: f32,
    /// A skin object nearer the head than this across the head's ray (beside it as the left
    /// camera sees it, whatever its depth) is taken for part of the head, not for a hand, mm
    /// (200): eyes, hair and shadows split a face's skin into small blobs whose depths are far
    /// noisier than their directions.
    pub min_hand_head_mm: f32,
    /// The right hand this far to the left of the left hand (along the body's left) swaps the
    /// two, mm (150).
    pub swap_margin_mm: f32,
    /// Sub-pixel stereo matching ([`Method::Stereo`]): how far along the epipolar line the
    /// target's skin-probability patch of the left image is searched in the right image, on
    /// either side of the centroids' match, pixels (4; 0 = off, the centroids alone). Two blobs'
    /// centroids disagree by about a pixel (their outlines are segmented independently), and a
    /// pixel of disparity is 10 % of the depth at 3 m with a 10 cm baseline at 320 px.
    pub refine_px: u32,
    /// The hand's end of an elongated skin object ([`Method::Stereo`]): a hand's object whose
    /// ellipse is at least [`LocateParams::hand_extremity_min_ratio`] times longer than wide —
    /// a bare forearm and its hand in one blob — is taken not at its centroid but this many
    /// `(σ_major − σ_minor)` along its major axis, away from the shoulder (1.0; 0 = off, the
    /// thesis: the centroid). Where in space: [`LocateParams::hand_extremity_triangulated`];
    /// the arm filters then weigh their hands against that end's pixels.
    pub hand_extremity: f32,
    /// How elongated (σ_major / σ_minor) a hand's object must be for
    /// [`LocateParams::hand_extremity`] (2.5): a hand alone is about 2:1.
    pub hand_extremity_min_ratio: f32,
    /// Where [`LocateParams::hand_extremity`] puts the hand: on the left camera's ray through
    /// the left object's end, at the object's (matched) depth (`false`), or triangulated from
    /// both objects' ends (`true`, which carries both outlines' noise into the depth).
    pub hand_extremity_triangulated: bool,
    /// Hands together ([`Method::Stereo`]): a hand located last frame that finds no object of
    /// its own takes the other hand's object when that lies within this distance of where it
    /// was, mm (250; 0 = off, the thesis, which gives the object to one hand only). Two hands
    /// held together, clapped or crossing are one skin object in both cameras.
    pub share_hands_mm: f32,
    /// Most frames in a row a hand shares the other's object ([`LocateParams::share_hands_mm`])
    /// before it counts as lost (30): a hand that went behind the body beside the other must
    /// not follow it for ever.
    pub share_max_frames: u32,
    /// Depth gate of the stereo pairing ([`Method::Stereo`]): once the head is located, a left
    /// and a right hypothesis are paired only when their point lies within this distance of the
    /// head's depth (along the left camera's axis), mm (900, beyond an arm's reach; 0 = off,
    /// the thesis: the room volume alone). On a
    /// nearly rectified rig every pair of objects on one image row meets within the ray gap, so
    /// two skin objects side by side (a hand beside a skin-coloured sleeve or trouser leg) can
    /// be crossed into a point a metre before or behind the person.
    pub max_depth_from_head_mm: f32,
    /// Frames in a row the head must have been located before the depth gate
    /// ([`LocateParams::max_depth_from_head_mm`]) applies (10): a head just found has an
    /// unsettled depth, and gating the hands around it slowed the first convergence.
    pub depth_gate_after_frames: u32,
    /// Size gate of the stereo pairing ([`Method::Stereo`]): a left and a right hypothesis are
    /// paired only when their ellipses' areas differ by at most this factor (0 = off). The two
    /// cameras see one object at nearly the same size.
    pub max_area_ratio: f32,
    /// Farthest the head moves across the left camera's ray in one frame, mm (60, 1.8 m/s at
    /// 30 frames per second; 0 = off, the thesis). A head object that moved farther is not the
    /// head (a hypothesis that left the face with a hand passing it, a pairing with another
    /// object): the head is chosen again, by nearness to its last place, among the objects
    /// within the limit (the limit grows by itself for each frame the head was missed).
    pub head_max_step_mm: f32,
    /// Frames the head's last place is remembered after the head is lost ([`Method::Stereo`];
    /// 30; 0 = off, the thesis). Without it a head missed for one frame (a hypothesis that left
    /// its blob, a pairing that failed) is chosen afresh as the highest object, which is often
    /// a raised hand; while remembered, the head is taken back only by nearness to its last
    /// place (and within [`LocateParams::head_max_step_mm`] per frame missed, when that is on).
    /// A head is remembered for no more frames than it had been located in a row before it was
    /// lost: a head just found may be wrong, and must not keep the right one out for long.
    pub head_memory_frames: u32,
    /// Colour of the hands ([`Method::Stereo`]): an object whose mean chroma (`U`, `V`, both
    /// cameras' blobs) lies farther than this from the head's is not taken or kept as a hand,
    /// in chroma units of 0–255 (0 = off, the thesis). The skin model, trained on everybody's
    /// skin, passes skin-coloured clothes; one person's hands and face have one colour.
    pub hand_chroma_max: f32,
    /// A hand at the head ([`Method::Stereo`]): a hand that finds no object of its own while
    /// its last place lies within this distance of the head's object takes the head's object,
    /// mm (400; 0 = off, the thesis, which loses it). A hand held to the face (goggles, hands
    /// on the head) or before it is one skin object with the face in both cameras. While the
    /// head itself is missed but remembered ([`LocateParams::head_memory_frames`]), a hand that
    /// was at it keeps its last place, unlocated, to take the head's object again; and while a
    /// hand is at the head, the head's depth does not follow a jump of more than
    /// [`LocateParams::depth_jump_mm`] toward the camera (the hands before the face moved, not
    /// the face).
    pub hand_at_head_mm: f32,
    /// Most frames in a row a hand takes the head's object ([`LocateParams::hand_at_head_mm`])
    /// before it counts as lost (90): a hand that went behind the head must not stay on it for
    /// ever.
    pub hand_at_head_max_frames: u32,
    /// How far in front of the head's skin (its triangulated object, toward the camera) a hand
    /// at the head ([`LocateParams::hand_at_head_mm`]) is put, mm (80): a hand held to the face
    /// lies before it.
    pub hand_at_head_front_mm: f32,
}

/// A locator parameter outside its range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct BadLocateParameter {
    /// The field.
    pub name: &'static str,
    /// Its allowed values.
    pub range: &'static str,
}

impl core::fmt::Display for BadLocateParameter {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "locate parameter {} must be {}", self.name, self.range)
    }
}

impl core::error::Error for BadLocateParameter {}

impl LocateParams {
    /// Checks every field's range (NaN is never in range).
    pub fn validate(&self) -> Result<(), BadLocateParameter> {
        let fin = |v: f32, lo: f32, hi: f32| v.is_finite() && v >= lo && v <= hi;
        let checks: [(bool, &'static str, &'static str); 31] = [
            (self.min_age <= 1000, "min_age", "0..=1000"),
            (self.min_hypotheses <= 64, "min_hypotheses", "0..=64"),
            (
                fin(self.max_ray_gap_mm, 1e-3, 1e4),
                "max_ray_gap_mm",
                "in (0, 10000] mm",
            ),
            (
                fin(self.min_depth_mm, 0.0, 1e5),
                "min_depth_mm",
                "in [0, 100000] mm",
            ),
            (
                fin(self.max_depth_mm, 0.0, 1e5) && self.max_depth_mm > self.min_depth_mm,
                "max_depth_mm",
                "above min_depth_mm, at most 100000 mm",
            ),
            (
                fin(self.ceiling_mm, 1.0, 1e5),
                "ceiling_mm",
                "in [1, 100000] mm",
            ),
            (
                (1..=MAX_LOCATE_PARTICLES as u32).contains(&self.particles),
                "particles",
                "1..=512",
            ),
            (
                (1..=MAX_LOCATE_PARTICLES as u32).contains(&self.particles_converged),
                "particles_converged",
                "1..=512",
            ),
            (fin(self.t_w_px, 1e-3, 1e4), "t_w_px", "in (0, 10000] px"),
            (fin(self.w_min, 0.0, 1.0), "w_min", "in [0, 1]"),
            (fin(self.w_max, 1e-6, 1.0), "w_max", "in (0, 1]"),
            (
                fin(self.jitter_mm, 0.0, 1e4),
                "jitter_mm",
                "in [0, 10000] mm",
            ),
            (
                fin(self.depth_smoothing, 0.0, 0.99),
                "depth_smoothing",
                "in [0, 0.99]",
            ),
            (
                fin(self.head_depth_smoothing, 0.0, 0.99),
                "head_depth_smoothing",
                "in [0, 0.99]",
            ),
            (
                fin(self.depth_jump_mm, 1e-3, 1e5),
                "depth_jump_mm",
                "in (0, 100000] mm",
            ),
            (
                fin(self.head_offset_mm, -1e3, 1e3) && fin(self.hand_offset_mm, -1e3, 1e3),
                "head_offset_mm/hand_offset_mm",
                "in [-1000, 1000] mm",
            ),
            (
                fin(self.min_hand_head_mm, 0.0, 1e4) && fin(self.swap_margin_mm, 0.0, 1e4),
                "min_hand_head_mm/swap_margin_mm",
                "in [0, 10000] mm",
            ),
            (self.refine_px <= 16, "refine_px", "0..=16"),
            (
                fin(self.hand_extremity, 0.0, 5.0),
                "hand_extremity",
                "in [0, 5]",
            ),
            (
                fin(self.hand_extremity_min_ratio, 1.0, 100.0),
                "hand_extremity_min_ratio",
                "in [1, 100]",
            ),
            (
                fin(self.share_hands_mm, 0.0, 1e4),
                "share_hands_mm",
                "in [0, 10000] mm",
            ),
            (
                self.share_max_frames <= 100_000,
                "share_max_frames",
                "0..=100000",
            ),
            (
                fin(self.max_depth_from_head_mm, 0.0, 1e5),
                "max_depth_from_head_mm",
                "in [0, 100000] mm",
            ),
            (
                self.depth_gate_after_frames <= 100_000,
                "depth_gate_after_frames",
                "0..=100000",
            ),
            (
                self.max_area_ratio == 0.0 || fin(self.max_area_ratio, 1.0, 1e4),
                "max_area_ratio",
                "0 (off) or in [1, 10000]",
            ),
            (
                fin(self.head_max_step_mm, 0.0, 1e5),
                "head_max_step_mm",
                "in [0, 100000] mm",
            ),
            (
                self.head_memory_frames <= 100_000,
                "head_memory_frames",
                "0..=100000",
            ),
            (
                fin(self.hand_chroma_max, 0.0, 255.0),
                "hand_chroma_max",
                "in [0, 255] chroma units",
            ),
            (
                fin(self.hand_at_head_mm, 0.0, 1e4),
                "hand_at_head_mm",
                "in [0, 10000] mm",
            ),
            (
                self.hand_at_head_max_frames <= 100_000,
                "hand_at_head_max_frames",
                "0..=100000",
            ),
            (
                fin(self.hand_at_head_front_mm, -1e3, 1e3),
                "hand_at_head_front_mm",
                "in [-1000, 1000] mm",
            ),
        ];
        match checks.iter().find(|c| !c.0) {
            Some(&(_, name, range)) => Err(BadLocateParameter { name, range }),
            None => Ok(()),
        }
    }

    /// A hypothesis counts once it has lived [`LocateParams::min_age`] frames and is supported
    /// this frame.
    fn ripe(&self, h: &Hypothesis) -> bool {
        h.age >= self.min_age && h.unsupported == 0
    }
}

impl Default for LocateParams {
    fn default() -> Self {
        LocateParams {
            method: Method::Stereo,
            min_age: 1,
            min_hypotheses: 2,
            max_ray_gap_mm: 60.0,
            min_depth_mm: 600.0,
            max_depth_mm: 6000.0,
            ceiling_mm: 2600.0,
            particles: 400,
            particles_converged: 100,
            t_w_px: 20.0,
            w_min: 0.05,
            w_max: 0.6,
            jitter_mm: 25.0,
            depth_smoothing: 0.7,
            head_depth_smoothing: 0.9,
            depth_jump_mm: 250.0,
            head_offset_mm: 40.0,
            hand_offset_mm: 20.0,
            min_hand_head_mm: 200.0,
            swap_margin_mm: 150.0,
            refine_px: 4,
            hand_extremity: 1.0,
            hand_extremity_min_ratio: 2.5,
            hand_extremity_triangulated: false,
            share_hands_mm: 250.0,
            share_max_frames: 30,
            max_depth_from_head_mm: 900.0,
            depth_gate_after_frames: 10,
            max_area_ratio: 0.0,
            head_max_step_mm: 60.0,
            head_memory_frames: 30,
            hand_chroma_max: 0.0,
            hand_at_head_mm: 400.0,
            hand_at_head_max_frames: 90,
            hand_at_head_front_mm: 80.0,
        }
    }
}

/// Which target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Target {
    /// The head.
    Head = 0,
    /// The person's left hand.
    LeftHand = 1,
    /// The person's right hand.
    RightHand = 2,
}

impl Target {
    /// Head, left hand, right hand.
    pub const ALL: [Target; 3] = [Target::Head, Target::LeftHand, Target::RightHand];
}

/// A target seen by the cameras.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Seen {
    /// Its hypothesis in each camera (`[left, right]` ids; 0 = not seen there).
    pub ids: [u32; 2],
    /// Its centroid in each camera (`None`: not seen there).
    pub pixels: [Option<[f32; 2]>; 2],
    /// Where it is, mm (`None`: not located).
    pub position_mm: Option<Vec3>,
    /// The rays' miss (stereo) or the best particle weight (particles).
    pub quality: f32,
}

/// What the locator found in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Located {
    /// Head, left hand, right hand.
    pub targets: [Option<Seen>; 3],
}

impl Located {
    /// The target's position, if located.
    pub fn position(&self, t: Target) -> Option<Vec3> {
        self.targets[t as usize].and_then(|s| s.position_mm)
    }
}

/// The locator's state: the targets' hypothesis ids per camera, and the particle sets.
#[derive(Clone, Debug)]
pub struct Locator {
    params: LocateParams,
    ids: [[u32; 2]; 3],
    sets: [ParticleSet<MAX_LOCATE_PARTICLES, 3>; 3],
    converged: [bool; 3],
    /// Each target's smoothed depth along the left camera's ray, mm.
    depth: [Option<f32>; 3],
    /// Frames in a row each target's measured depth jumped away from the smoothed one.
    jumps: [u32; 3],
    /// Each target's last position, mm.
    last: [Option<Vec3>; 3],
    /// Frames in a row each hand has shared the other hand's object.
    shared: [u32; 3],
    /// Frames in a row each hand has taken the head's object.
    at_head: [u32; 3],
    /// Frames in a row the head has been located.
    head_frames: u32,
    /// The head's mean chroma (`U`, `V`) where it was last located.
    head_chroma: Option<[f32; 2]>,
    /// Where the head was last located, the frames since, and the frames in a row it had been
    /// located then ([`LocateParams::head_memory_frames`]).
    head_memory: Option<(Vec3, u32, u32)>,
}

/// The hypotheses of one camera assigned to head, left hand, right hand (by id, or freshly).
fn assign(hyps: &[Hypothesis], prev: [u32; 3], p: &LocateParams) -> [Option<Hypothesis>; 3] {
    let mut out: [Option<Hypothesis>; 3] = [None; 3];
    let by_id = |id: u32| {
        hyps.iter()
            .find(|h| h.id == id && h.unsupported == 0)
            .copied()
    };
    for (o, &id) in out.iter_mut().zip(&prev) {
        if id != 0 {
            *o = by_id(id);
        }
    }
    let ripe = |h: &&Hypothesis| p.ripe(h);
    if out[0].is_none() {
        // a new head: the highest ripe hypothesis, once there are enough of them
        if hyps.iter().filter(ripe).count() < p.min_hypotheses as usize {
            return [None; 3];
        }
        out[0] = hyps
            .iter()
            .filter(ripe)
            .min_by(|a, b| a.ellipse.cy.total_cmp(&b.ellipse.cy))
            .copied();
        out[1] = None;
        out[2] = None;
    }
    let head = out[0].map_or(0, |h| h.id);
    let taken = |h: &Hypothesis, out: &[Option<Hypothesis>; 3]| {
        h.id == head || out.iter().flatten().any(|o| o.id == h.id)
    };
    // new hands: the largest ripe free hypotheses, the right one in the image the left hand
    for _ in 0..2 {
        if out[1].is_some() && out[2].is_some() {
            break;
        }
        let free = hyps
            .iter()
            .filter(ripe)
            .filter(|h| !taken(h, &out))
            .max_by(|a, b| area(a).total_cmp(&area(b)))
            .copied();
        let Some(h) = free else { break };
        let slot = match (out[1], out[2]) {
            (None, None) => {
                // the other free one decides which side this is
                let other = hyps
                    .iter()
                    .filter(ripe)
                    .filter(|o| !taken(o, &out) && o.id != h.id)
                    .max_by(|a, b| area(a).total_cmp(&area(b)));
                match other {
                    Some(o) if o.ellipse.cx > h.ellipse.cx => 2,
                    Some(_) => 1,
                    None => {
                        let hx = out[0].map_or(h.ellipse.cx, |hd| hd.ellipse.cx);
                        if h.ellipse.cx >= hx { 1 } else { 2 }
                    }
                }
            }
            (Some(_), None) => 2,
            _ => 1,
        };
        out[slot] = Some(h);
    }
    out
}

/// Added to `σ1·σ2` before the size gate's ratio, px² (a one-pixel object is not infinitely
/// smaller than a two-pixel one).
const COV_AREA_FLOOR: f32 = 0.25;

fn area(h: &Hypothesis) -> f32 {
    h.ellipse.cxx * h.ellipse.cyy - h.ellipse.cxy * h.ellipse.cxy
}

/// A mask's value at a sub-pixel position, bilinearly (`None` outside).
fn sample(m: &Mask<'_>, x: f32, y: f32) -> Option<f32> {
    if !(x >= 0.0 && y >= 0.0) {
        return None;
    }
    let (x0, y0) = (x as usize, y as usize);
    let (w, h) = (m.width() as usize, m.height() as usize);
    if x0 + 1 >= w || y0 + 1 >= h {
        return None;
    }
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let d = m.data();
    let s = m.stride();
    let at = |xx: usize, yy: usize| f32::from(d[yy * s + xx]);
    let top = at(x0, y0) + fx * (at(x0 + 1, y0) - at(x0, y0));
    let bottom = at(x0, y0 + 1) + fx * (at(x0 + 1, y0 + 1) - at(x0, y0 + 1));
    Some(top + fy * (bottom - top))
}

/// Sub-pixel stereo match of one target ([`LocateParams::refine_px`]): the left hypothesis's
/// skin-probability patch (its half size twice the blob's larger standard deviation, 3–12 px)
/// compared by the sum of absolute differences with the right image's along the epipolar line
/// of the left centroid, at whole-pixel shifts of up to `radius` either side of the point `x`
/// the centroids triangulated to; the best shift refined by a parabola through its neighbours,
/// the left centroid triangulated again with the matched point. `None` (keep `x`): the patch
/// or the search leaves an image, the patch is empty, or the best shift is at the search's
/// edge.
fn refine_match(
    rig: &StereoRig,
    skin: &[Mask<'_>; 2],
    a: &Hypothesis,
    x: Vec3,
    radius: u32,
) -> Option<Vec3> {
    const MAX_RADIUS: usize = 16;
    let radius = (radius as usize).min(MAX_RADIUS);
    let [ml, mr] = skin;
    let pl = [a.ellipse.cx, a.ellipse.cy];
    // the epipolar line of the left centroid, through the projection of `x` on its ray
    let o = rig.left.centre_mm();
    let ray = x.sub(o);
    let q0 = rig.right.project(x).ok()?;
    let q1 = rig.right.project(o.add(ray.scale(1.02))).ok()?;
    let e = [q1[0] - q0[0], q1[1] - q0[1]];
    let len = libm::sqrtf(e[0] * e[0] + e[1] * e[1]);
    if !(len > 1e-3) {
        return None;
    }
    let e = [e[0] / len, e[1] / len];
    let sd = libm::sqrtf(a.ellipse.cxx.max(a.ellipse.cyy));
    let half = ((2.0 * sd) as i32).clamp(3, 12);
    let (cx, cy) = (libm::roundf(pl[0]) as i32, libm::roundf(pl[1]) as i32);
    if cx - half < 0
        || cy - half < 0
        || cx + half >= i32::from(ml.width())
        || cy + half >= i32::from(ml.height())
    {
        return None;
    }
    let mut cost = [0.0f32; 2 * MAX_RADIUS + 1];
    let mut mass = 0u32;
    for (k, c) in cost.iter_mut().enumerate().take(2 * radius + 1) {
        let s = k as f32 - radius as f32;
        let (ox, oy) = (q0[0] - pl[0] + s * e[0], q0[1] - pl[1] + s * e[1]);
        let mut sum = 0.0;
        for y in cy - half..=cy + half {
            let row = ml.row(y as u16)?;
            for xx in cx - half..=cx + half {
                let l = row[xx as usize];
                if k == 0 {
                    mass += u32::from(l);
                }
                let r = sample(mr, xx as f32 + ox, y as f32 + oy)?;
                sum += libm::fabsf(f32::from(l) - r);
            }
        }
        *c = sum;
    }
    if mass == 0 {
        return None;
    }
    let cost = &cost[..2 * radius + 1];
    let (best, _) = cost.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))?;
    if best == 0 || best == 2 * radius {
        return None;
    }
    let (cm, c0, cp) = (cost[best - 1], cost[best], cost[best + 1]);
    let curv = cm - 2.0 * c0 + cp;
    let delta = if curv > 0.0 {
        (0.5 * (cm - cp) / curv).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let s = best as f32 - radius as f32 + delta;
    let pr = [q0[0] + s * e[0], q0[1] + s * e[1]];
    rig.triangulate(pl, pr).ok().map(|(x, _)| x)
}

/// Where a shoulder is guessed from the head's skin centroid, for the direction of a hand's
/// extremity ([`LocateParams::hand_extremity`]): this far below it, mm …
pub const SHOULDER_GUESS_DROP_MM: f32 = 250.0;
/// … and this far to its side, mm.
pub const SHOULDER_GUESS_SIDE_MM: f32 = 180.0;

/// The point `k·(σ_major − σ_minor)` from the ellipse's centre along its major axis, on the side
/// away from `from` (pixels), when the ellipse is at least `min_ratio` times longer than wide.
fn extremity(
    e: &crate::blobs::Ellipse,
    from: [f32; 2],
    k: f32,
    min_ratio: f32,
) -> Option<[f32; 2]> {
    let (a, b, c) = (e.cxx, e.cxy, e.cyy);
    let mid = 0.5 * (a + c);
    let r = libm::sqrtf(0.25 * (a - c) * (a - c) + b * b);
    let (l1, l2) = (mid + r, (mid - r).max(0.0));
    let (s1, s2) = (libm::sqrtf(l1), libm::sqrtf(l2));
    if !(s1 > 0.0) || s1 < min_ratio * s2 {
        return None;
    }
    // the major axis: (b, l1 − a) or, when that vanishes, (l1 − c, b)
    let (mut ux, mut uy) = if libm::fabsf(b) + libm::fabsf(l1 - a) > libm::fabsf(l1 - c) {
        (b, l1 - a)
    } else {
        (l1 - c, b)
    };
    let n = libm::sqrtf(ux * ux + uy * uy);
    if !(n > 1e-6) {
        return None;
    }
    (ux, uy) = (ux / n, uy / n);
    if (e.cx - from[0]) * ux + (e.cy - from[1]) * uy < 0.0 {
        (ux, uy) = (-ux, -uy);
    }
    let d = k * (s1 - s2);
    Some([e.cx + d * ux, e.cy + d * uy])
}

/// How far `x` lies from the left camera's ray through `head`, mm.
fn beside(rig: &StereoRig, head: Vec3, x: Vec3) -> f32 {
    let d = x.sub(head);
    match head.sub(rig.left.centre_mm()).normalized() {
        Some(u) => d.sub(u.scale(d.dot(u))).norm(),
        None => d.norm(),
    }
}

/// How far behind its located skin a target's centre lies along the ray, mm.
fn target_offset(p: &LocateParams, t: usize) -> f32 {
    if t == Target::Head as usize {
        p.head_offset_mm
    } else {
        p.hand_offset_mm
    }
}

/// Whether a world point lies in the room volume.
fn in_room(rig: &StereoRig, p: &LocateParams, x: Vec3) -> bool {
    let floor = rig.left_height_above_floor_mm;
    let c = rig.left.to_camera(x);
    c.z >= p.min_depth_mm && c.z <= p.max_depth_mm && x.y <= floor && x.y >= floor - p.ceiling_mm
}

impl Locator {
    /// A locator with nothing assigned.
    pub fn new(params: LocateParams) -> Locator {
        Locator {
            params,
            ids: [[0; 2]; 3],
            sets: [ParticleSet::new(), ParticleSet::new(), ParticleSet::new()],
            converged: [false; 3],
            depth: [None; 3],
            jumps: [0; 3],
            last: [None; 3],
            shared: [0; 3],
            at_head: [0; 3],
            head_frames: 0,
            head_chroma: None,
            head_memory: None,
        }
    }

    /// Forgets every target (the person left).
    pub fn reset(&mut self) {
        self.ids = [[0; 2]; 3];
        for s in &mut self.sets {
            s.clear();
        }
        self.converged = [false; 3];
        self.depth = [None; 3];
        self.last = [None; 3];
        self.shared = [0; 3];
        self.at_head = [0; 3];
        self.head_frames = 0;
        self.head_chroma = None;
        self.head_memory = None;
    }

    /// The parameters.
    pub fn params(&self) -> &LocateParams {
        &self.params
    }

    /// One frame: the hypotheses of the left and right cameras; `skin` the two cameras' skin
    /// probability images of the frame (`[left, right]`, for the sub-pixel match, see
    /// [`LocateParams::refine_px`]; `None`: centroids only); `yaw_hint_rad` is the body's yaw
    /// as last tracked (0 before: the person faces the cameras), which decides which side a
    /// newly found hand is on.
    pub fn update<R: Rng + ?Sized>(
        &mut self,
        rig: &StereoRig,
        left: &[Hypothesis],
        right: &[Hypothesis],
        skin: Option<[Mask<'_>; 2]>,
        yaw_hint_rad: f32,
        rng: &mut R,
    ) -> Located {
        match self.params.method {
            Method::Stereo => self.update_stereo(rig, left, right, skin, yaw_hint_rad),
            Method::Particles => self.update_particles(rig, left, right, rng),
        }
    }

    /// [`Method::Stereo`]: every ripe left hypothesis paired with the ripe right one whose ray
    /// it meets best (one to one, nearest first, within the gap and the room), then the head
    /// and hands chosen among these objects in space: the previous ones by their hypotheses or,
    /// failing that, nearest to where they were; a new head is the highest object, a new hand
    /// one of the others, its side by where it is beside the head.
    #[allow(clippy::needless_range_loop)] // the targets index several parallel arrays
    fn update_stereo(
        &mut self,
        rig: &StereoRig,
        left: &[Hypothesis],
        right: &[Hypothesis],
        skin: Option<[Mask<'_>; 2]>,
        yaw_hint_rad: f32,
    ) -> Located {
        let p = self.params;
        let ripe = |h: &&Hypothesis| p.ripe(h);
        // candidate pairs, nearest rays first
        let mut pairs: heapless::Vec<(f32, usize, usize, Vec3), 64> = heapless::Vec::new();
        let head_depth = self.last[0]
            .filter(|_| {
                p.max_depth_from_head_mm > 0.0 && self.head_frames >= p.depth_gate_after_frames
            })
            .map(|h| rig.left.to_camera(h).z);
        let near_head = |x: Vec3| {
            head_depth.is_none_or(|z| {
                libm::fabsf(rig.left.to_camera(x).z - z) <= p.max_depth_from_head_mm
            })
        };
        let alike = |a: &Hypothesis, b: &Hypothesis| {
            let (sa, sb) = (
                libm::sqrtf(area(a).max(0.0)) + COV_AREA_FLOOR,
                libm::sqrtf(area(b).max(0.0)) + COV_AREA_FLOOR,
            );
            p.max_area_ratio == 0.0 || sa.max(sb) <= p.max_area_ratio * sa.min(sb)
        };
        for (i, a) in left.iter().enumerate().filter(|(_, h)| ripe(h)) {
            for (j, b) in right.iter().enumerate().filter(|(_, h)| ripe(h)) {
                if let Ok((x, gap)) =
                    rig.triangulate([a.ellipse.cx, a.ellipse.cy], [b.ellipse.cx, b.ellipse.cy])
                    && gap <= p.max_ray_gap_mm
                    && in_room(rig, &p, x)
                    && near_head(x)
                    && alike(a, b)
                {
                    let _ = pairs.push((gap, i, j, x));
                }
            }
        }
        pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut objects: heapless::Vec<(usize, usize, Vec3, f32), 8> = heapless::Vec::new();
        let (mut ul, mut ur) = (0u64, 0u64);
        for &(gap, i, j, x) in &pairs {
            if ul & (1 << i) == 0 && ur & (1 << j) == 0 {
                ul |= 1 << i;
                ur |= 1 << j;
                let _ = objects.push((i, j, x, gap));
            }
        }
        // an object's mean chroma, both cameras' blobs
        let chroma = |k: usize| -> Option<[f32; 2]> {
            let o = objects.get(k)?;
            let (a, b) = (left.get(o.0)?.chroma, right.get(o.1)?.chroma);
            Some([
                0.5 * (f32::from(a[0]) + f32::from(b[0])),
                0.5 * (f32::from(a[1]) + f32::from(b[1])),
            ])
        };
        let head_chroma = self.head_chroma;
        // an object of the head's colour, or the colour test off
        let hand_coloured = |k: usize| {
            p.hand_chroma_max <= 0.0
                || match (head_chroma, chroma(k)) {
                    (Some(h), Some(c)) => {
                        let (du, dv) = (c[0] - h[0], c[1] - h[1]);
                        du * du + dv * dv <= p.hand_chroma_max * p.hand_chroma_max
                    }
                    _ => true,
                }
        };
        let mut used = [false; 8];
        let mut chosen: [Option<usize>; 3] = [None; 3];
        // targets kept by their hypotheses, then by nearness to their last place
        let last: [Option<Vec3>; 3] = core::array::from_fn(|t| self.last[t]);
        for (t, (((c, &[il, ir]), &shared), &at_head)) in chosen
            .iter_mut()
            .zip(&self.ids)
            .zip(&self.shared)
            .zip(&self.at_head)
            .enumerate()
        {
            // a hand sharing the other's object or the head's does not claim it by its ids
            if il == 0 || shared > 0 || at_head > 0 {
                continue;
            }
            if let Some(k) = objects.iter().position(|o| {
                left.get(o.0).map(|h| h.id) == Some(il) && right.get(o.1).map(|h| h.id) == Some(ir)
            }) && !used[k]
                && (t == Target::Head as usize || hand_coloured(k))
            {
                used[k] = true;
                *c = Some(k);
            }
        }
        // where the head was: last frame, or while remembered (the memory is dropped once
        // it runs out), when it was last located
        let (head_prev, missed) = match (last[0], self.head_memory) {
            (Some(x), _) => (Some(x), 0),
            (None, Some((x, m, _))) => (Some(x), m),
            _ => (None, 0),
        };
        // a head does not fly: one that moved farther across the camera's ray than a head moves
        // in a frame is a raised hand taken for the head; the head is chosen again among the
        // other objects
        let max_step = p.head_max_step_mm * (1 + missed) as f32;
        let flew = |k: usize, prev: Vec3| {
            p.head_max_step_mm > 0.0
                && objects
                    .get(k)
                    .is_some_and(|o| beside(rig, prev, o.2) > max_step)
        };
        let mut not_head = None;
        if let (Some(k), Some(prev)) = (chosen[0], head_prev)
            && flew(k, prev)
        {
            used[k] = false;
            chosen[0] = None;
            not_head = Some(k);
        }
        // the head by nearness to its last place
        if chosen[0].is_none()
            && let Some(prev) = head_prev
            && let Some((_, k)) = objects
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k] && Some(*k) != not_head && !flew(*k, prev))
                .map(|(k, o)| (o.2.sub(prev).norm(), k))
                .filter(|(d, _)| *d <= 300.0)
                .min_by(|a, b| a.0.total_cmp(&b.0))
        {
            used[k] = true;
            chosen[0] = Some(k);
        }
        let head_now = chosen[0].and_then(|k| objects.get(k)).map(|o| o.2);
        // objects this near the head are more of the head (hair, an ear), not a hand
        let hand_like = |x: Vec3| head_now.is_none_or(|h| beside(rig, h, x) >= p.min_hand_head_mm);
        // the hands by nearness to their last places, the two together (the pairing with the
        // smaller total distance, so crossing hands do not swap)
        let free: heapless::Vec<usize, 8> = (0..objects.len())
            .filter(|&k| !used[k] && hand_like(objects[k].2) && hand_coloured(k))
            .collect();
        let cost = |t: usize, k: Option<usize>| -> f32 {
            match (last[t], k.and_then(|k| objects.get(k))) {
                (Some(prev), Some(o)) => {
                    let d = o.2.sub(prev).norm();
                    if d <= 400.0 { d } else { f32::INFINITY }
                }
                (Some(_), None) | (None, Some(_)) => 400.0,
                (None, None) => 0.0,
            }
        };
        let opened = [
            false,
            chosen[1].is_none() && last[1].is_some(),
            chosen[2].is_none() && last[2].is_some(),
        ];
        let open = |t: usize| opened[t];
        if open(1) || open(2) {
            let mut best = (f32::INFINITY, None, None);
            let options = core::iter::once(None).chain(free.iter().map(|&k| Some(k)));
            for a in options.clone() {
                for b in options.clone() {
                    if a.is_some() && a == b {
                        continue;
                    }
                    let (a2, b2) = (
                        if open(1) { a } else { None },
                        if open(2) { b } else { None },
                    );
                    let c = if open(1) { cost(1, a2) } else { 0.0 }
                        + if open(2) { cost(2, b2) } else { 0.0 };
                    if c < best.0 {
                        best = (c, a2, b2);
                    }
                }
            }
            for (t, k) in [(1, best.1), (2, best.2)] {
                if let Some(k) = k.filter(|_| open(t) && best.0.is_finite()) {
                    used[k] = true;
                    chosen[t] = Some(k);
                }
            }
        }
        // a new head: the highest free object, once enough objects are seen (never while the
        // head's last place is remembered)
        if chosen[0].is_none()
            && head_prev.is_none()
            && objects.len() >= p.min_hypotheses as usize
            && let Some((k, _)) = objects
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k] && Some(*k) != not_head)
                .min_by(|a, b| a.1.2.y.total_cmp(&b.1.2.y))
        {
            used[k] = true;
            chosen[0] = Some(k);
        }
        // new hands: free objects within reach of the head, by their side of it
        if let Some(h) = chosen[0].and_then(|k| objects.get(k)).map(|o| o.2) {
            let left_dir = crate::body::BodyFrame::new(yaw_hint_rad).left;
            for k in 0..objects.len() {
                if used[k] {
                    continue;
                }
                let x = objects[k].2;
                let d = x.sub(h).norm();
                if d > 1500.0 || beside(rig, h, x) < p.min_hand_head_mm || !hand_coloured(k) {
                    continue;
                }
                let side = if x.sub(h).dot(left_dir) >= 0.0 { 1 } else { 2 };
                let slot = if chosen[side].is_none() {
                    side
                } else if chosen[3 - side].is_none() {
                    3 - side
                } else {
                    continue;
                };
                used[k] = true;
                chosen[slot] = Some(k);
            }
        }
        // hands kept by their hypotheses must not have merged into the head, and the two hands
        // stay on their sides of the body: labels that contradict their places by more than
        // `swap_margin_mm` are swapped
        if let Some(h) = chosen[0].and_then(|k| objects.get(k)).map(|o| o.2) {
            for c in chosen.iter_mut().skip(1) {
                if c.is_some_and(|k| beside(rig, h, objects[k].2) < p.min_hand_head_mm) {
                    *c = None;
                }
            }
            if let (Some(a), Some(b)) = (chosen[1], chosen[2]) {
                let yaw =
                    yaw_hint_rad.clamp(-core::f32::consts::FRAC_PI_4, core::f32::consts::FRAC_PI_4);
                let left_dir = crate::body::BodyFrame::new(yaw).left;
                if objects[b].2.sub(objects[a].2).dot(left_dir) > p.swap_margin_mm {
                    chosen.swap(1, 2);
                }
            }
        }
        // hands together: a hand without an object of its own shares the other's when that is
        // where the hand was
        let mut sharing = [false; 3];
        if p.share_hands_mm > 0.0 {
            for t in [1, 2] {
                if chosen[t].is_none()
                    && self.shared[t] < p.share_max_frames
                    && let (Some(prev), Some(k)) = (last[t], chosen[3 - t])
                    && !sharing[3 - t]
                    && objects[k].2.sub(prev).norm() <= p.share_hands_mm
                {
                    chosen[t] = Some(k);
                    sharing[t] = true;
                }
            }
        }
        for t in [1, 2] {
            self.shared[t] = if sharing[t] { self.shared[t] + 1 } else { 0 };
        }
        // a hand at the head: a hand still without an object whose last place lies near the
        // head takes the head's object, its skin merged with the face's (`at_head`); while the
        // head itself is missed but remembered, a hand that was at it keeps its last place
        // unlocated (`held`), to take the head's object again
        let mut at_head = [false; 3];
        let mut held = [false; 3];
        if p.hand_at_head_mm > 0.0 {
            for t in [1, 2] {
                if chosen[t].is_some() || self.at_head[t] >= p.hand_at_head_max_frames {
                    continue;
                }
                match chosen[0] {
                    Some(kh) => {
                        if last[t]
                            .is_some_and(|prev| prev.sub(objects[kh].2).norm() <= p.hand_at_head_mm)
                        {
                            chosen[t] = Some(kh);
                            at_head[t] = true;
                        }
                    }
                    None => held[t] = self.at_head[t] > 0 && self.head_memory.is_some(),
                }
            }
        }
        for t in [1, 2] {
            self.at_head[t] = if at_head[t] || held[t] {
                self.at_head[t] + 1
            } else {
                0
            };
        }
        if let Some(c) = chosen[0].and_then(chroma) {
            self.head_chroma = Some(c);
        }
        self.head_frames = if chosen[0].is_some() {
            self.head_frames.saturating_add(1)
        } else {
            0
        };
        if chosen[0].is_none() {
            self.head_memory = self.head_memory.and_then(|(x, m, seen)| {
                (m < p.head_memory_frames.min(seen)).then_some((x, m.saturating_add(1), seen))
            });
        }
        let mut out = Located::default();
        for t in 0..3 {
            let Some(k) = chosen[t] else {
                self.ids[t] = [0; 2];
                if !held[t] {
                    self.last[t] = None;
                }
                self.depth[t] = None;
                continue;
            };
            let (i, j, x, gap) = objects[k];
            let (a, b) = (left[i], right[j]);
            let ids = [a.id, b.id];
            if ids != self.ids[t] {
                self.depth[t] = None;
            }
            self.ids[t] = ids;
            // a hand's elongated object (a bare forearm with it): its end away from the shoulder,
            // in the left image
            let end = (t != Target::Head as usize && p.hand_extremity > 0.0)
                .then_some(head_now)
                .flatten()
                .and_then(|h| {
                    let left_dir = crate::body::BodyFrame::new(yaw_hint_rad).left;
                    let side = if t == Target::LeftHand as usize {
                        1.0
                    } else {
                        -1.0
                    };
                    let shoulder = h
                        .add(Vec3::new(0.0, SHOULDER_GUESS_DROP_MM, 0.0))
                        .add(left_dir.scale(side * SHOULDER_GUESS_SIDE_MM));
                    let (k, q) = (p.hand_extremity, p.hand_extremity_min_ratio);
                    let el = extremity(&a.ellipse, rig.left.project(shoulder).ok()?, k, q)?;
                    Some((el, shoulder))
                });
            // the end triangulated with the right image's end (no sub-pixel match needed) …
            let triangulated =
                end.filter(|_| p.hand_extremity_triangulated)
                    .and_then(|(el, shoulder)| {
                        let (k, q) = (p.hand_extremity, p.hand_extremity_min_ratio);
                        let er = extremity(&b.ellipse, rig.right.project(shoulder).ok()?, k, q)?;
                        let (x, gap) = rig.triangulate(el, er).ok()?;
                        (gap <= p.max_ray_gap_mm && in_room(rig, &p, x)).then_some((x, [el, er]))
                    });
            // … or on the left camera's ray through it at the object's matched depth; the arm
            // filters weigh the hand's projection against where the hand is seen
            let (x, pixels) = match triangulated {
                Some(v) => v,
                None => {
                    let x = match &skin {
                        Some(m) if p.refine_px > 0 => {
                            refine_match(rig, m, &a, x, p.refine_px).unwrap_or(x)
                        }
                        _ => x,
                    };
                    let at_depth =
                        end.filter(|_| !p.hand_extremity_triangulated)
                            .and_then(|(el, _)| {
                                let ray = rig.left.back_project(el[0], el[1]).ok()?;
                                let tip = ray
                                    .origin_mm
                                    .add(ray.direction.scale(x.sub(ray.origin_mm).norm()));
                                let er = rig.right.project(tip).ok()?;
                                in_room(rig, &p, tip).then_some((tip, [el, er]))
                            });
                    at_depth.unwrap_or((
                        x,
                        [[a.ellipse.cx, a.ellipse.cy], [b.ellipse.cx, b.ellipse.cy]],
                    ))
                }
            };
            let x = if at_head[t] {
                self.settle_at(t, rig, x, -p.hand_at_head_front_mm, false)
            } else {
                self.settle_at(
                    t,
                    rig,
                    x,
                    target_offset(&p, t),
                    t == 0 && at_head[1..].contains(&true),
                )
            };
            self.last[t] = Some(x);
            if t == Target::Head as usize {
                // remembered for as long as it was seen in a row, at most head_memory_frames:
                // a head just found may be wrong, and must not keep the right one out for long
                self.head_memory = Some((x, 0, self.head_frames));
            }
            out.targets[t] = Some(Seen {
                ids,
                pixels: [Some(pixels[0]), Some(pixels[1])],
                position_mm: Some(x),
                quality: gap,
            });
        }
        out
    }

    /// [`Method::Particles`]: the head and hands assigned in each camera's image, then each
    /// target searched in space by particles.
    fn update_particles<R: Rng + ?Sized>(
        &mut self,
        rig: &StereoRig,
        left: &[Hypothesis],
        right: &[Hypothesis],
        rng: &mut R,
    ) -> Located {
        let p = self.params;
        let prev = |cam: usize| [self.ids[0][cam], self.ids[1][cam], self.ids[2][cam]];
        let (al, ar) = (assign(left, prev(0), &p), assign(right, prev(1), &p));
        let mut out = Located::default();
        for t in 0..3 {
            let (l, r) = (al[t], ar[t]);
            let ids = [l.map_or(0, |h| h.id), r.map_or(0, |h| h.id)];
            if ids != self.ids[t] {
                // a new target (or a new hypothesis for it): search afresh
                self.sets[t].clear();
                self.converged[t] = false;
                self.depth[t] = None;
            }
            self.ids[t] = ids;
            if l.is_none() && r.is_none() {
                continue;
            }
            let pixels = [
                l.map(|h| [h.ellipse.cx, h.ellipse.cy]),
                r.map(|h| [h.ellipse.cx, h.ellipse.cy]),
            ];
            let (position_mm, quality) = match pixels {
                [Some(a), Some(b)] => self.particles(t, rig, a, b, rng),
                _ => (None, f32::INFINITY),
            };
            let offset = target_offset(&p, t);
            let position_mm = position_mm.map(|x| self.settle_at(t, rig, x, offset, false));
            out.targets[t] = Some(Seen {
                ids,
                pixels,
                position_mm,
                quality,
            });
        }
        out
    }

    /// A located point moved `offset` mm back along the left camera's ray (to the target's
    /// centre), its depth along the ray smoothed over the frames; a jump of more than
    /// [`LocateParams::depth_jump_mm`] is held off for 5 frames, and with `hold_nearer` one
    /// toward the camera for as long as it is set.
    fn settle_at(
        &mut self,
        t: usize,
        rig: &StereoRig,
        x: Vec3,
        offset: f32,
        hold_nearer: bool,
    ) -> Vec3 {
        let p = self.params;
        let o = rig.left.centre_mm();
        let Some(dir) = x.sub(o).normalized() else {
            return x;
        };
        let d = x.sub(o).norm() + offset;
        let a = if t == Target::Head as usize {
            p.head_depth_smoothing
        } else {
            p.depth_smoothing
        }
        .clamp(0.0, 0.99);
        let d = match self.depth[t] {
            // a jump (a hand merging into the face's blob shifts its centroid differently in
            // the two images) is held off for a few frames before it is believed
            Some(prev) if libm::fabsf(d - prev) > p.depth_jump_mm && self.jumps[t] < 5 => {
                self.jumps[t] += 1;
                prev
            }
            // … and one toward the camera not at all while a hand is before the face
            Some(prev) if hold_nearer && prev - d > p.depth_jump_mm => prev,
            Some(prev) => {
                self.jumps[t] = 0;
                a * prev + (1.0 - a) * d
            }
            None => d,
        };
        self.depth[t] = Some(d);
        o.add(dir.scale(d))
    }

    /// A point drawn uniformly in the room volume (within the left camera's view).
    fn draw<R: Rng + ?Sized>(&self, rig: &StereoRig, rng: &mut R) -> [f32; 3] {
        let p = &self.params;
        let k = rig.left.intrinsics();
        let z = p.min_depth_mm + (p.max_depth_mm - p.min_depth_mm) * uniform01(rng);
        let (u, v) = (
            uniform01(rng) * f32::from(k.width),
            uniform01(rng) * f32::from(k.height),
        );
        let (x, y) = k.from_pixel(u, v);
        let c = Vec3::new(x * z, y * z, z);
        let r = rig.left.extrinsics();
        let w = r.rotation.transpose_mul_vec(c.sub(r.translation_mm));
        w.to_array()
    }

    /// The thesis's particle search for target `t` seen at `a` (left) and `b` (right).
    fn particles<R: Rng + ?Sized>(
        &mut self,
        t: usize,
        rig: &StereoRig,
        a: [f32; 2],
        b: [f32; 2],
        rng: &mut R,
    ) -> (Option<Vec3>, f32) {
        let p = self.params;
        let n = if self.converged[t] {
            p.particles_converged
        } else {
            p.particles
        }
        .clamp(1, MAX_LOCATE_PARTICLES as u32) as usize;
        // fill up to n with particles drawn uniformly in the room
        while self.sets[t].len() < n {
            let s = self.draw(rig, rng);
            if self.sets[t].push(s).is_err() {
                break;
            }
        }
        let weight = |s: &[f32; 3]| -> f32 {
            let x = Vec3::from_array(*s);
            let mut w = 1.0;
            for (cam, c) in [(&rig.left, a), (&rig.right, b)] {
                let d = match cam.project(x) {
                    Ok(q) => {
                        libm::sqrtf((q[0] - c[0]) * (q[0] - c[0]) + (q[1] - c[1]) * (q[1] - c[1]))
                    }
                    Err(_) => f32::INFINITY,
                };
                w *= ((p.t_w_px - d) / p.t_w_px).max(0.0);
            }
            w
        };
        let set = &mut self.sets[t];
        let (mut best, mut sum, mut acc, mut alive) = (0.0f32, 0.0f32, Vec3::ZERO, 0usize);
        set.assign_weights(|s| {
            let w = weight(s);
            best = best.max(w);
            if w >= p.w_min {
                alive += 1;
                sum += w;
                acc = acc.add(Vec3::from_array(*s).scale(w));
                w
            } else {
                0.0
            }
        });
        if best >= p.w_max {
            self.converged[t] = true;
        }
        let n_next = if self.converged[t] {
            p.particles_converged
        } else {
            p.particles
        }
        .clamp(1, MAX_LOCATE_PARTICLES as u32) as usize;
        if sum > 0.0 {
            // as many particles as reached W_min, resampled by weight and jittered; the culled
            // ones are drawn again uniformly at the next frame
            if set.resample_to(rng, alive.min(n_next)).is_ok() {
                let _ = set.jitter(rng, &[p.jitter_mm; 3]);
            }
        } else {
            set.clear();
        }
        let position = (sum > 0.0 && self.converged[t]).then(|| acc.scale(1.0 / sum));
        (position, best)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blobs::Ellipse;
    use crate::body::BodyFrame;
    use rand_core::SeedableRng;

    const W: u16 = 320;
    const H: u16 = 240;

    fn rig() -> StereoRig {
        crate::camera::parallel_test_rig(1100.0)
    }

    fn hyp(id: u32, px: [f32; 2], sd: f32) -> Hypothesis {
        Hypothesis {
            id,
            ellipse: Ellipse {
                cx: px[0],
                cy: px[1],
                cxx: sd * sd,
                cxy: 0.0,
                cyy: sd * sd,
            },
            velocity: [0.0; 2],
            unsupported: 0,
            age: 10,
            blob: 1,
            chroma: [0, 0],
            merging: 0,
        }
    }

    /// Head and hands of a person 2.5 m away facing the cameras: skin-surface points.
    fn person() -> [Vec3; 3] {
        let head = Vec3::new(50.0, -600.0, 2500.0);
        let left = BodyFrame::new(0.0).left;
        [
            head,
            head.add(left.scale(350.0))
                .add(Vec3::new(0.0, 500.0, -200.0)),
            head.add(left.scale(-350.0))
                .add(Vec3::new(0.0, 450.0, -150.0)),
        ]
    }

    /// Where the locator puts a target whose skin is at `x`: behind it along the left ray.
    fn expected(rig: &StereoRig, x: Vec3, offset: f32) -> Vec3 {
        let o = rig.left.centre_mm();
        o.add(
            x.sub(o)
                .normalized()
                .unwrap()
                .scale(x.sub(o).norm() + offset),
        )
    }

    fn hyps(
        rig: &StereoRig,
        pts: &[Vec3; 3],
        right_shift: f32,
    ) -> ([Hypothesis; 3], [Hypothesis; 3]) {
        let l = core::array::from_fn(|k| hyp(k as u32 + 1, rig.left.project(pts[k]).unwrap(), 3.0));
        let r = core::array::from_fn(|k| {
            let p = rig.right.project(pts[k]).unwrap();
            hyp(k as u32 + 11, [p[0] + right_shift, p[1]], 3.0)
        });
        (l, r)
    }

    #[test]
    fn stereo_puts_head_and_hands_where_they_are() {
        let rig = rig();
        let pts = person();
        let (l, r) = hyps(&rig, &pts, 0.0);
        let mut loc = Locator::new(LocateParams::default());
        let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
        let out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
        let p = LocateParams::default();
        for (t, offset) in [
            (Target::Head, p.head_offset_mm),
            (Target::LeftHand, p.hand_offset_mm),
            (Target::RightHand, p.hand_offset_mm),
        ] {
            let x = out.position(t).unwrap();
            let e = x.sub(expected(&rig, pts[t as usize], offset)).norm();
            assert!(e < 2.0, "{t:?} is {e} mm off");
            let seen = out.targets[t as usize].unwrap();
            assert_eq!(
                seen.ids,
                [t as u32 + 1, t as u32 + 11],
                "{t:?} matched the wrong blobs"
            );
        }
    }

    /// A locator after one frame of the targets at `pts`, its generator, and that frame's
    /// hypotheses to change for the next.
    fn after_first_frame(
        rig: &StereoRig,
        pts: &[Vec3; 3],
        p: LocateParams,
    ) -> (
        Locator,
        rand_pcg::Pcg32,
        std::vec::Vec<Hypothesis>,
        std::vec::Vec<Hypothesis>,
    ) {
        let mut loc = Locator::new(p);
        let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
        let (l, r) = hyps(rig, pts, 0.0);
        loc.update(rig, &l, &r, None, 0.0, &mut rng);
        (loc, rng, l.to_vec(), r.to_vec())
    }

    #[test]
    fn the_depth_gate_refuses_a_pair_crossed_between_two_objects_on_one_row() {
        let rig = rig();
        let pts = person();
        // a skin-coloured distractor 250 mm beside the left hand, at its height and depth
        let d = pts[1].add(BodyFrame::new(0.0).left.scale(250.0));
        let run = |max_depth_from_head_mm: f32| {
            let p = LocateParams {
                max_depth_from_head_mm,
                depth_gate_after_frames: 1,
                ..Default::default()
            };
            let (mut loc, mut rng, mut l, mut r) = after_first_frame(&rig, &pts, p);
            // the next frame: the distractor appears; the hand's right-camera centroid and the
            // distractor's left one lie 0.7 px low, so the two crossed pairs (the same row)
            // meet better than the true ones
            r[1].ellipse.cy += 0.7;
            let (dl, dr) = (rig.left.project(d).unwrap(), rig.right.project(d).unwrap());
            l.push(hyp(4, [dl[0], dl[1] + 0.7], 3.0));
            r.push(hyp(14, dr, 3.0));
            let out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            out.position(Target::LeftHand)
                .map(|x| x.sub(expected(&rig, pts[1], p.hand_offset_mm)).norm())
        };
        // off: the crossed pair takes both hypotheses, at about 0.7 m from the cameras
        assert!(run(0.0).is_none_or(|e| e > 300.0), "{:?}", run(0.0));
        let e = run(900.0).expect("the left hand is located with the gate");
        assert!(e < 20.0, "{e} mm off");
    }

    #[test]
    fn a_hand_without_an_object_shares_the_other_hands_when_they_are_together() {
        let rig = rig();
        let head = Vec3::new(50.0, -600.0, 2500.0);
        let left = BodyFrame::new(0.0).left;
        // the two hands on different image rows (one row would let their pairs cross)
        let below =
            |side: f32, drop: f32| head.add(left.scale(side)).add(Vec3::new(0.0, drop, -150.0));
        let run = |share_hands_mm: f32, frames: usize| {
            let p = LocateParams {
                share_hands_mm,
                share_max_frames: 3,
                ..Default::default()
            };
            let mut loc = Locator::new(p);
            let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
            let (l, r) = hyps(
                &rig,
                &[head, below(100.0, 560.0), below(-100.0, 440.0)],
                0.0,
            );
            loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            // the hands meet: one object between them, on the right hand's hypotheses
            let (l2, r2) = hyps(&rig, &[head, below(0.0, 500.0), below(0.0, 500.0)], 0.0);
            let (l, r) = ([l2[0], l2[2]], [r2[0], r2[2]]);
            let mut out = Located::default();
            for _ in 0..frames {
                out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            }
            (
                out.position(Target::LeftHand),
                out.position(Target::RightHand),
            )
        };
        let (lh, rh) = run(250.0, 1);
        let (lh, rh) = (
            lh.expect("shared"),
            rh.expect("the right hand keeps its own"),
        );
        // at the one object (each hand's depth smoothed on its own)
        assert!(lh.sub(rh).norm() < 10.0, "{lh:?} {rh:?}");
        // off (the thesis): the object is the right hand's only
        assert_eq!(run(0.0, 1).0, None);
        // shared for at most share_max_frames frames in a row
        assert!(run(250.0, 3).0.is_some());
        assert_eq!(run(250.0, 4).0, None);
    }

    /// A head, the left hand 250 mm beside the face and 100 mm before it, and the right hand
    /// away from both.
    fn hand_by_the_face() -> [Vec3; 3] {
        let head = Vec3::new(50.0, -600.0, 2500.0);
        let left = BodyFrame::new(0.0).left;
        [
            head,
            head.add(left.scale(250.0)).add(Vec3::new(0.0, 0.0, -100.0)),
            head.add(left.scale(-350.0))
                .add(Vec3::new(0.0, 450.0, -150.0)),
        ]
    }

    #[test]
    fn a_hand_held_to_the_face_takes_the_heads_object_in_front_of_it() {
        let rig = rig();
        // the left hand by the face, then in the face's blob
        let [head, hand, far] = hand_by_the_face();
        let run = |hand_at_head_mm: f32, frames: usize, head_missed: bool| {
            let p = LocateParams {
                hand_at_head_mm,
                hand_at_head_max_frames: 4,
                hand_at_head_front_mm: 80.0,
                min_hand_head_mm: 200.0,
                ..Default::default()
            };
            let mut loc = Locator::new(p);
            let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
            let (l, r) = hyps(&rig, &[head, hand, far], 0.0);
            let first = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            assert!(first.position(Target::LeftHand).is_some());
            // the hand's skin joins the face's: the head's and the right hand's objects are left
            let (l, r) = ([l[0], l[2]], [r[0], r[2]]);
            let mut out = Located::default();
            for f in 0..frames {
                out = if head_missed && f == 1 {
                    // a frame without the head's object: the hand waits for it
                    loc.update(&rig, &l[1..], &r[1..], None, 0.0, &mut rng)
                } else {
                    loc.update(&rig, &l, &r, None, 0.0, &mut rng)
                };
            }
            (out.position(Target::Head), out.position(Target::LeftHand))
        };
        let (h, lh) = run(400.0, 1, false);
        let (h, lh) = (h.expect("the head"), lh.expect("the hand at the head"));
        // on the head's ray, 80 mm before the face's skin (the head's centre is 40 behind it)
        let o = rig.left.centre_mm();
        let front = expected(&rig, head, -80.0);
        assert!(lh.sub(front).norm() < 1.0, "{lh:?} {front:?}");
        assert!(
            (h.sub(o).norm() - lh.sub(o).norm() - 120.0).abs() < 1.0,
            "{h:?} {lh:?}"
        );
        // off (the thesis): the hand is lost
        assert_eq!(run(0.0, 1, false).1, None);
        // a hand whose last place is farther from the head than hand_at_head_mm is lost
        assert_eq!(run(200.0, 1, false).1, None);
        // at the head for at most hand_at_head_max_frames frames in a row
        assert!(run(400.0, 4, false).1.is_some());
        assert_eq!(run(400.0, 5, false).1, None);
        // a frame without the head (remembered): the hand is not located that frame, and
        // takes the head's object again when the head is back
        assert_eq!(run(400.0, 2, true).1, None);
        assert!(run(400.0, 3, true).1.is_some());
    }

    #[test]
    fn the_heads_depth_holds_while_a_hand_is_before_the_face() {
        let rig = rig();
        let [head, hand, far] = hand_by_the_face();
        // the hand joins the face's object, which then lies 300 mm nearer (the hand before the
        // face) for 8 frames, beyond the 5 frames a depth jump is held off
        let head_depth = |hand_at_head_mm: f32| {
            let p = LocateParams {
                hand_at_head_mm,
                ..Default::default()
            };
            let mut loc = Locator::new(p);
            let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
            let (l, r) = hyps(&rig, &[head, hand, far], 0.0);
            loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            // along the left camera's ray: the face's place in the left image is unchanged
            let near = expected(&rig, head, -300.0);
            let (l, r) = hyps(&rig, &[near, hand, far], 0.0);
            // the head keeps its hypotheses' ids
            let (l, r) = ([l[0], l[2]], [r[0], r[2]]);
            let mut out = Located::default();
            for _ in 0..8 {
                out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            }
            let o = rig.left.centre_mm();
            out.position(Target::Head).expect("the head").sub(o).norm()
        };
        let o = rig.left.centre_mm();
        let at = expected(&rig, head, 40.0).sub(o).norm();
        assert!(
            (head_depth(400.0) - at).abs() < 1.0,
            "{} {at}",
            head_depth(400.0)
        );
        // without a hand at the head the jump is believed after 5 frames: one smoothed step
        // (a tenth of the 300 mm) before it is held off again
        assert!(head_depth(0.0) < at - 20.0, "{} {at}", head_depth(0.0));
    }

    #[test]
    fn an_object_not_of_the_heads_colour_is_neither_taken_nor_kept_as_a_hand() {
        let rig = rig();
        let pts = person();
        const FACE: [u8; 2] = [110, 152];
        const CLOTH: [u8; 2] = [138, 170];
        // the right hand's place, taken by a skin-coloured piece of clothing
        let run = |hand_chroma_max: f32| {
            let p = LocateParams {
                hand_chroma_max,
                ..Default::default()
            };
            let mut loc = Locator::new(p);
            let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
            let (mut l, mut r) = hyps(&rig, &pts, 0.0);
            for h in l.iter_mut().chain(r.iter_mut()) {
                h.chroma = FACE;
            }
            // the first frame: the head and the left hand, of one colour
            loc.update(&rig, &l[..2], &r[..2], None, 0.0, &mut rng);
            // the second: the cloth where the right hand would be
            l[2].chroma = CLOTH;
            r[2].chroma = CLOTH;
            let new = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            // the third: the left hand's blob turns the cloth's colour (it merged with it)
            l[1].chroma = CLOTH;
            r[1].chroma = CLOTH;
            let kept = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            (
                new.position(Target::RightHand).is_some(),
                kept.position(Target::LeftHand).is_some(),
                kept.position(Target::Head).is_some(),
            )
        };
        assert_eq!(run(0.0), (true, true, true), "off: colour is not looked at");
        // 28 chroma units apart in U and 18 in V: far beyond 12
        assert_eq!(run(12.0), (false, false, true));
        assert_eq!(run(40.0), (true, true, true), "within 40 units");
    }

    #[test]
    fn an_elongated_hands_object_is_located_at_its_end_at_the_objects_depth() {
        let rig = rig();
        let pts = person();
        let (mut l, mut r) = hyps(&rig, &pts, 0.0);
        // the left hand's object: a bare forearm with the hand, 3 times longer than wide,
        // upright in both images (the shoulder above it)
        for h in [&mut l[1], &mut r[1]] {
            h.ellipse.cyy = 81.0;
        }
        let p = LocateParams {
            hand_extremity: 1.0,
            ..Default::default()
        };
        let mut loc = Locator::new(p);
        let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
        // the shoulder is guessed from the head kept from the frame before (the tip at the same
        // depth as the centroid, so the depth smoothing does not move it)
        loc.update(&rig, &l, &r, None, 0.0, &mut rng);
        let out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
        let seen = out.targets[Target::LeftHand as usize].unwrap();
        // the end: (σ_major − σ_minor) = 6 px below the centroid, away from the shoulder
        let c = [l[1].ellipse.cx, l[1].ellipse.cy];
        let tip = seen.pixels[0].unwrap();
        assert!((tip[0] - c[0]).abs() < 1e-3 && (tip[1] - (c[1] + 6.0)).abs() < 1e-3);
        // on the ray through it, at the centroids' depth (and the hand's offset behind it)
        let o = rig.left.centre_mm();
        let depth = expected(&rig, pts[1], p.hand_offset_mm).sub(o).norm();
        let ray = rig.left.back_project(tip[0], tip[1]).unwrap();
        let want = o.add(ray.direction.scale(depth));
        let x = out.position(Target::LeftHand).unwrap();
        assert!(x.sub(want).norm() < 2.0, "{x:?} vs {want:?}");
        // the arm filters see the hand where it was put, in the right image too
        let q = rig
            .right
            .project(x.sub(ray.direction.scale(p.hand_offset_mm)))
            .unwrap();
        let rp = seen.pixels[1].unwrap();
        assert!(
            (q[0] - rp[0]).abs() < 0.05 && (q[1] - rp[1]).abs() < 0.05,
            "{q:?} vs {rp:?}"
        );
        // a round object stays at its centroid
        let rh = out.targets[Target::RightHand as usize].unwrap();
        assert_eq!(rh.pixels[0], Some([l[2].ellipse.cx, l[2].ellipse.cy]));
    }

    #[test]
    fn a_head_that_flies_is_chosen_again_among_the_other_objects() {
        let rig = rig();
        let pts = person();
        // the head's object moves 300 mm sideways and 400 mm down in one frame (a raised hand
        // that was taken for the head, coming down); a face appears where the head was
        let moved = pts[0].add(Vec3::new(300.0, 400.0, 0.0));
        let face = pts[0].add(Vec3::new(0.0, 30.0, 0.0));
        let run = |head_max_step_mm: f32| {
            let p = LocateParams {
                head_max_step_mm,
                ..Default::default()
            };
            let (mut loc, mut rng, mut l, mut r) = after_first_frame(&rig, &pts, p);
            let (ml, mr) = (
                rig.left.project(moved).unwrap(),
                rig.right.project(moved).unwrap(),
            );
            (l[0].ellipse.cx, l[0].ellipse.cy) = (ml[0], ml[1]);
            (r[0].ellipse.cx, r[0].ellipse.cy) = (mr[0], mr[1]);
            let (fl, fr) = (
                rig.left.project(face).unwrap(),
                rig.right.project(face).unwrap(),
            );
            l.push(hyp(4, fl, 3.0));
            r.push(hyp(14, fr, 3.0));
            let out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
            out.targets[Target::Head as usize].unwrap().ids
        };
        assert_eq!(run(0.0), [1, 11], "off: the head follows its hypotheses");
        assert_eq!(run(100.0), [4, 14], "on: the face is the head");
    }

    #[test]
    fn a_lost_head_is_taken_back_near_its_last_place_not_as_the_highest_object() {
        let rig = rig();
        let pts = person();
        // a raised right hand, higher than the head and beside it
        let raised = pts[0].add(Vec3::new(-250.0, -350.0, -100.0));
        // the head seen `seen` frames in a row, then missed `missed` frames
        let run = |head_memory_frames: u32, seen: usize, missed: usize| {
            let p = LocateParams {
                head_memory_frames,
                ..Default::default()
            };
            let mut loc = Locator::new(p);
            let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
            let (l, r) = hyps(&rig, &pts, 0.0);
            // the head and the left hand
            for _ in 0..seen {
                loc.update(&rig, &l[..2], &r[..2], None, 0.0, &mut rng);
            }
            // the head's hypotheses are gone for `missed` frames
            for _ in 0..missed {
                loc.update(&rig, &l[1..2], &r[1..2], None, 0.0, &mut rng);
            }
            // the face comes back on new hypotheses, and the raised hand appears
            let (rl, rr) = (
                rig.left.project(raised).unwrap(),
                rig.right.project(raised).unwrap(),
            );
            let mut head_l = l[0];
            let mut head_r = r[0];
            head_l.id = 5;
            head_r.id = 15;
            let ls = [head_l, l[1], hyp(6, rl, 3.0)];
            let rs = [head_r, r[1], hyp(16, rr, 3.0)];
            let out = loc.update(&rig, &ls, &rs, None, 0.0, &mut rng);
            out.targets[Target::Head as usize].unwrap().ids
        };
        assert_eq!(
            run(0, 10, 1),
            [6, 16],
            "off: the highest object, the raised hand"
        );
        assert_eq!(
            run(5, 10, 1),
            [5, 15],
            "remembered: the face near the head's last place"
        );
        assert_eq!(run(5, 10, 5), [5, 15], "remembered for 5 frames");
        assert_eq!(run(5, 10, 6), [6, 16], "forgotten after 5 frames");
        // a head located two frames in a row is remembered for two frames, not three
        assert_eq!(run(5, 2, 2), [5, 15]);
        assert_eq!(run(5, 2, 3), [6, 16]);
    }

    /// Two skin-probability images with discs at the targets' true (sub-pixel) projections.
    fn skin_images(rig: &StereoRig, pts: &[Vec3; 3]) -> [std::vec::Vec<u8>; 2] {
        let cams = [&rig.left, &rig.right];
        core::array::from_fn(|c| {
            let mut img = std::vec![0u8; W as usize * H as usize];
            for x in pts {
                let p = cams[c].project(*x).unwrap();
                for y in 0..H as usize {
                    for u in 0..W as usize {
                        // a disc of radius 5 px with a one-pixel soft edge
                        let d = libm::hypotf(u as f32 - p[0], y as f32 - p[1]);
                        let v = (5.5 - d).clamp(0.0, 1.0) * 255.0;
                        img[y * W as usize + u] = img[y * W as usize + u].max(v as u8);
                    }
                }
            }
            img
        })
    }

    #[test]
    fn the_sub_pixel_match_recovers_a_centroid_error() {
        let rig = rig();
        let pts = person();
        // the right blobs' centroids 0.8 px off (their outlines segmented differently): about
        // 270 mm of depth at 2.5 m
        let (l, r) = hyps(&rig, &pts, 0.8);
        let imgs = skin_images(&rig, &pts);
        let masks = [
            Mask::new(&imgs[0], W, H, W as usize).unwrap(),
            Mask::new(&imgs[1], W, H, W as usize).unwrap(),
        ];
        let p = LocateParams {
            depth_smoothing: 0.0,
            head_depth_smoothing: 0.0,
            ..LocateParams::default()
        };
        let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
        let plain = Locator::new(p).update(&rig, &l, &r, None, 0.0, &mut rng);
        let refined = Locator::new(p).update(&rig, &l, &r, Some(masks), 0.0, &mut rng);
        for t in [Target::LeftHand, Target::RightHand] {
            let want = expected(&rig, pts[t as usize], p.hand_offset_mm);
            let e0 = plain.position(t).unwrap().sub(want).norm();
            let e1 = refined.position(t).unwrap().sub(want).norm();
            assert!(
                e0 > 150.0,
                "{t:?}: the centroids alone are only {e0} mm off"
            );
            assert!(e1 < 25.0, "{t:?}: refined {e1} mm off (centroids {e0})");
        }
        // off: the centroids' answer
        let off = LocateParams { refine_px: 0, ..p };
        let o = Locator::new(off).update(&rig, &l, &r, Some(masks), 0.0, &mut rng);
        assert_eq!(
            o.position(Target::LeftHand),
            plain.position(Target::LeftHand)
        );
    }

    #[test]
    fn young_or_missing_hypotheses_locate_nothing_and_nan_never_escapes() {
        let rig = rig();
        let pts = person();
        let (mut l, r) = hyps(&rig, &pts, 0.0);
        let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
        let mut loc = Locator::new(LocateParams::default());
        assert_eq!(
            loc.update(&rig, &[], &[], None, 0.0, &mut rng),
            Located::default()
        );
        for h in &mut l {
            h.age = LocateParams::default().min_age - 1;
        }
        assert_eq!(
            loc.update(&rig, &l, &r, None, 0.0, &mut rng),
            Located::default()
        );
        for h in &mut l {
            h.age = 10;
            h.ellipse.cx = f32::NAN;
        }
        for m in [Method::Stereo, Method::Particles] {
            let mut loc = Locator::new(LocateParams {
                method: m,
                ..LocateParams::default()
            });
            for _ in 0..5 {
                let out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
                for t in out.targets.iter().flatten() {
                    assert!(t.position_mm.is_none_or(|x| x.is_finite()), "{m:?}: {t:?}");
                }
            }
        }
    }

    #[test]
    fn the_thesis_particles_put_each_target_on_its_centroids() {
        // eq. 47's cone of T_W = 20 px is wider than the disparity of a 10 cm baseline at
        // 320 px (11 px at 2.5 m), so every depth from about 1.4 m on weighs about the same:
        // the particles find the ray of each target (in tests here its depth was about 1 m off:
        // the stereo match is the default)
        let rig = rig();
        let pts = person();
        let (l, r) = hyps(&rig, &pts, 0.0);
        let p = LocateParams {
            method: Method::Particles,
            ..LocateParams::default()
        };
        let mut loc = Locator::new(p);
        let mut rng = rand_pcg::Pcg32::seed_from_u64(7);
        let mut out = Located::default();
        for _ in 0..15 {
            out = loc.update(&rig, &l, &r, None, 0.0, &mut rng);
        }
        for t in Target::ALL {
            let x = out
                .position(t)
                .unwrap_or_else(|| panic!("{t:?} not located"));
            // its projection within half the cone of the target's centroids in both images
            for (cam, h) in [(&rig.left, &l[t as usize]), (&rig.right, &r[t as usize])] {
                let q = cam.project(x).unwrap();
                let d = libm::hypotf(q[0] - h.ellipse.cx, q[1] - h.ellipse.cy);
                assert!(
                    d < 0.5 * p.t_w_px,
                    "{t:?} projects {d} px from its centroid"
                );
            }
            assert!(in_room(&rig, &p, x), "{t:?} at {x:?} outside the room");
        }
    }

    #[test]
    fn validation_names_the_field_out_of_range() {
        assert_eq!(LocateParams::default().validate(), Ok(()));
        let with = |f: fn(&mut LocateParams)| {
            let mut p = LocateParams::default();
            f(&mut p);
            p
        };
        for (p, name) in [
            (with(|p| p.max_ray_gap_mm = f32::NAN), "max_ray_gap_mm"),
            (with(|p| p.refine_px = 17), "refine_px"),
            (with(|p| p.depth_smoothing = 1.0), "depth_smoothing"),
            (with(|p| p.hand_extremity = -0.5), "hand_extremity"),
            (with(|p| p.max_depth_mm = 500.0), "max_depth_mm"),
            (with(|p| p.hand_chroma_max = 256.0), "hand_chroma_max"),
            (with(|p| p.hand_chroma_max = f32::NAN), "hand_chroma_max"),
        ] {
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name);
            assert!(std::format!("{e}").contains(name));
        }
    }

    #[test]
    fn the_extremity_of_an_elongated_ellipse_lies_away_from_the_shoulder() {
        let bar = Ellipse {
            cx: 100.0,
            cy: 50.0,
            cxx: 100.0,
            cxy: 0.0,
            cyy: 4.0,
        };
        // σ 10 and 2 px: 1.0 · (10 − 2) px along x, on the far side from the shoulder
        assert_eq!(extremity(&bar, [80.0, 40.0], 1.0, 2.5), Some([108.0, 50.0]));
        assert_eq!(extremity(&bar, [130.0, 60.0], 1.0, 2.5), Some([92.0, 50.0]));
        // turned 90°: along y
        let up = Ellipse {
            cxx: 4.0,
            cyy: 100.0,
            ..bar
        };
        let q = extremity(&up, [100.0, 90.0], 1.5, 2.5).unwrap();
        assert!(
            (q[0] - 100.0).abs() < 1e-4 && (q[1] - 38.0).abs() < 1e-4,
            "{q:?}"
        );
        // a diagonal bar: along (1, 1)/√2
        let diag = Ellipse {
            cxx: 52.0,
            cxy: 48.0,
            cyy: 52.0,
            ..bar
        };
        let q = extremity(&diag, [90.0, 40.0], 1.0, 2.5).unwrap();
        let d = 8.0 / core::f32::consts::SQRT_2;
        assert!(
            (q[0] - 100.0 - d).abs() < 1e-3 && (q[1] - 50.0 - d).abs() < 1e-3,
            "{q:?}"
        );
        // a hand alone (2:1) or a round blob: the centroid stays
        let hand = Ellipse { cxx: 16.0, ..bar };
        assert_eq!(extremity(&hand, [80.0, 40.0], 1.0, 2.5), None);
        let round = Ellipse { cxx: 4.0, ..bar };
        assert_eq!(extremity(&round, [80.0, 40.0], 1.0, 2.5), None);
    }
}
