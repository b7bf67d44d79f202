//! The coupled yaw/arm particle filters (thesis §4.3, eq. 48–50).
//!
//! The body's yaw is a particle set of its own: each yaw particle puts the shoulders beside the
//! located head ([`crate::body::Body::shoulders`]), and under each yaw particle both arms have
//! particle sets of 4 Denavit–Hartenberg angles ([`crate::kinematics`]). Per frame:
//!
//! 1. **seed** — an arm without particles (the start, or its hand found again after it was
//!    lost for [`ArmParams::lost_frames`]) is seeded under every yaw by the analytic inverse
//!    kinematics towards its located hand, one particle per swivel angle of a fan;
//! 2. **predict** — Gaussian jitter of the angles (σ [`ArmParams::jitter_rad`]) within the
//!    joint limits, of the yaws (σ [`ArmParams::yaw_jitter_rad`]); with
//!    [`MotionModel::ConstantVelocity`] the last pose change is added first;
//! 3. **weigh** (eq. 48) — `w = h·W + e·E_F`, `h + e = 1`: `W` compares the arm's hand, projected
//!    into both cameras, with its hand's skin centroid there (`max((T_W − d)/T_W, 0)` per
//!    camera, multiplied), `E_F` is the share of the cameras whose (eroded) foreground holds
//!    the projected elbow;
//! 4. **yaw weight** (eq. 49) — the mean of its arms' accepted particle weights (those ≥
//!    [`ArmParams::w_accept`]);
//! 5. **pose** — the dominant yaw's best arm particles, weight-averaged;
//! 6. **coupled resampling** (eq. 50) — an arm particle's expected copies are the total times its
//!    yaw's share of the yaw weight times its share of its yaw's arm weight
//!    ([`coupled_counts`]); after convergence the sets shrink to their `_converged` sizes.
//!
//! Memory: [`ArmTracker`] holds [`MAX_YAWS`] yaw particles and two pools of
//! [`MAX_ARM_PARTICLES`] arm particles (about 50 KB), nothing frame-sized.
//!
//! Guarantees: every angle stays within [`ArmParams::limits`]; all randomness comes from the
//! tracker's seeded `Pcg32`; no input makes a weight NaN (a non-finite observation counts as
//! unseen).

use crate::body::{Body, BodyFrame, BodyRatios, Side};
use crate::camera::StereoRig;
use crate::image::Mask;
use crate::kinematics::{self, ArmAngles, ArmLengths, JointLimits};
use crate::math::Vec3;
use crate::particles::{ParticleSet, standard_normal, uniform01};
use core::fmt;
use rand_core::SeedableRng;
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};

/// Most yaw particles.
pub const MAX_YAWS: usize = 24;
/// Most arm particles per arm, over all yaws.
pub const MAX_ARM_PARTICLES: usize = 512;
/// Arm particles averaged into the pose lie this close to the best one in every angle,
/// radians.
pub const POSE_CLUSTER_RAD: f32 = 0.3;

/// How the arm particles move between frames before the jitter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MotionModel {
    /// They stay (the thesis's random walk).
    Static,
    /// They move by the last change of the output pose.
    ConstantVelocity,
}

/// Arm tracker parameters, with documented defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmParams {
    /// Yaw particles while searching (18).
    pub yaws: u32,
    /// Yaw particles once converged (9).
    pub yaws_converged: u32,
    /// The first yaws spread evenly over ±this, radians (π/2: facing the cameras, or turned
    /// up to a quarter either way).
    pub yaw_range_rad: f32,
    /// Jitter of the yaws, radians (0.05).
    pub yaw_jitter_rad: f32,
    /// Arm particles per arm, over all yaws, while searching (400).
    pub arm_particles: u32,
    /// Arm particles per arm once converged (100).
    pub arm_particles_converged: u32,
    /// Jitter of θ1..θ4, radians (0.08, 0.08, 0.08, 0.05).
    pub jitter_rad: [f32; 4],
    /// h: the hand term's share of an arm particle's weight; the elbow term's `e = 1 − h`
    /// (0.8).
    pub hand_weight: f32,
    /// T_W: the hand's distance from its centroid at which `W` reaches 0, pixels (20).
    pub t_w_px: f32,
    /// T_3D: with a located (triangulated) hand, the particle's hand this far from it weighs 0
    /// (`max((T_3D − d)/T_3D, 0)`, multiplied with `W`), mm (200; 0 = off, the thesis's
    /// image-only `W`).
    pub hand_3d_mm: f32,
    /// Standard deviation of the prior on the yaw around facing the cameras, radians (0.7;
    /// 0 = no prior): a person gesturing to a camera mostly faces it.
    pub yaw_prior_sd_rad: f32,
    /// Arm particles below this weight do not count for their yaw (0.05).
    pub w_accept: f32,
    /// The tracker is converged when each seen hand's best particle weighs this much (0.5).
    pub w_converged: f32,
    /// Arm particles of the dominant yaw averaged into the pose (8).
    pub best_particles: u32,
    /// Swivel angles of the inverse-kinematics fan an arm is seeded with, per yaw (8).
    pub swivel_seeds: u32,
    /// Share of each arm's particles replaced every frame by inverse-kinematics particles
    /// towards its located hand (random swivel angles), so the filter cannot lose a hand it
    /// sees (0.3; 0 = off, the thesis: seeded once).
    pub ik_share: f32,
    /// Frames without its hand after which an arm is seeded again (10).
    pub lost_frames: u32,
    /// The motion model (static).
    pub motion: MotionModel,
    /// Joint limits.
    pub limits: JointLimits,
    /// Body proportions.
    pub ratios: BodyRatios,
    /// Seed of the tracker's random numbers (1).
    pub seed: u64,
}

impl Default for ArmParams {
    fn default() -> Self {
        ArmParams {
            yaws: 18,
            yaws_converged: 9,
            yaw_range_rad: core::f32::consts::FRAC_PI_2,
            yaw_jitter_rad: 0.05,
            arm_particles: 400,
            arm_particles_converged: 100,
            jitter_rad: [0.08, 0.08, 0.08, 0.05],
            hand_weight: 0.8,
            t_w_px: 20.0,
            hand_3d_mm: 200.0,
            yaw_prior_sd_rad: 0.7,
            w_accept: 0.05,
            w_converged: 0.5,
            best_particles: 8,
            swivel_seeds: 8,
            ik_share: 0.3,
            lost_frames: 10,
            motion: MotionModel::Static,
            limits: JointLimits::HUMAN,
            ratios: BodyRatios::MEASURED,
            seed: 1,
        }
    }
}

/// Why an arm tracker cannot be made.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ArmError {
    /// A parameter is out of range; names which.
    Parameter(&'static str),
}

impl fmt::Display for ArmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArmError::Parameter(p) => write!(f, "arm tracker parameter {p} is out of range"),
        }
    }
}

impl core::error::Error for ArmError {}

impl ArmParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ArmError> {
        let e = ArmError::Parameter;
        let within = |v: u32, hi: usize| v >= 1 && v as usize <= hi;
        if !within(self.yaws, MAX_YAWS) || !within(self.yaws_converged, MAX_YAWS) {
            return Err(e("yaws"));
        }
        if !within(self.arm_particles, MAX_ARM_PARTICLES)
            || !within(self.arm_particles_converged, MAX_ARM_PARTICLES)
            || self.arm_particles < self.yaws
            || self.arm_particles_converged < self.yaws_converged
        {
            return Err(e("arm_particles"));
        }
        let pos = |v: f32| v.is_finite() && v >= 0.0;
        if !(pos(self.yaw_range_rad) && self.yaw_range_rad <= core::f32::consts::PI) {
            return Err(e("yaw_range_rad"));
        }
        if !pos(self.yaw_jitter_rad) || !self.jitter_rad.iter().all(|&j| pos(j)) {
            return Err(e("jitter_rad"));
        }
        if !(self.ik_share.is_finite() && (0.0..=1.0).contains(&self.ik_share)) {
            return Err(e("ik_share"));
        }
        if !(self.hand_weight.is_finite() && (0.0..=1.0).contains(&self.hand_weight)) {
            return Err(e("hand_weight"));
        }
        if !(self.t_w_px.is_finite() && self.t_w_px > 0.0) {
            return Err(e("t_w_px"));
        }
        if !(pos(self.hand_3d_mm) && pos(self.yaw_prior_sd_rad)) {
            return Err(e("hand_3d_mm"));
        }
        if !(pos(self.w_accept) && pos(self.w_converged)) {
            return Err(e("w_accept"));
        }
        if self.best_particles == 0 || self.swivel_seeds == 0 {
            return Err(e("best_particles"));
        }
        for j in 0..4 {
            let (lo, hi) = (self.limits.min_rad[j], self.limits.max_rad[j]);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(e("limits"));
            }
        }
        Body::from_head_height(1.0, &self.ratios).map_err(|_| e("ratios"))?;
        Ok(())
    }
}

/// What the tracker sees of one hand this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HandSeen {
    /// Its skin centroid in each camera (`None`: not seen there).
    pub pixels: [Option<[f32; 2]>; 2],
    /// Its located position, mm.
    pub position_mm: Option<Vec3>,
}

/// One frame's input.
#[derive(Clone, Copy, Debug)]
pub struct ArmInput<'a> {
    /// The head's located centre, mm.
    pub head_mm: Vec3,
    /// The left and the right hand.
    pub hands: [HandSeen; 2],
    /// Each camera's eroded foreground mask (255 = foreground), if any.
    pub foreground: [Option<Mask<'a>>; 2],
}

/// The tracker's estimate of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Pose {
    /// Body yaw, radians.
    pub yaw_rad: f32,
    /// The body model it was fitted with.
    pub body: Body,
    /// The head's centre, mm.
    pub head_mm: Vec3,
    /// Shoulders `[left, right]`, mm.
    pub shoulders_mm: [Vec3; 2],
    /// The arms' angles.
    pub angles: [ArmAngles; 2],
    /// Elbows, mm.
    pub elbows_mm: [Vec3; 2],
    /// Wrists, mm.
    pub wrists_mm: [Vec3; 2],
    /// Hands' centres, mm.
    pub hands_mm: [Vec3; 2],
    /// Each arm's best particle weight.
    pub weight: [f32; 2],
    /// True once the filters have converged (and until the person is lost).
    pub converged: bool,
}

/// Expected copies of each arm particle in coupled resampling: `total · (yaw share of its
/// slot) · (its share of its slot's arm weight)`. `slots[j]` is particle `j`'s yaw slot,
/// `yaw_w` the slots' weights, `arm_w` the particles'. Slots with no arm weight give their
/// copies to nobody (the caller reseeds). Writes into `out` (same length as `arm_w`).
pub fn coupled_counts(total: f32, yaw_w: &[f32], slots: &[u8], arm_w: &[f32], out: &mut [f32]) {
    let yaw_sum: f32 = yaw_w.iter().sum();
    let mut slot_sum = [0.0f32; MAX_YAWS];
    for (&s, &w) in slots.iter().zip(arm_w) {
        if let Some(x) = slot_sum.get_mut(usize::from(s)) {
            *x += w;
        }
    }
    for ((o, &s), &w) in out.iter_mut().zip(slots).zip(arm_w) {
        let s = usize::from(s);
        let (ys, ss) = (
            yaw_w.get(s).copied().unwrap_or(0.0),
            slot_sum.get(s).copied().unwrap_or(0.0),
        );
        *o = if yaw_sum > 0.0 && ss > 0.0 {
            total * (ys / yaw_sum) * (w / ss)
        } else {
            0.0
        };
    }
}

/// The arm tracker.
pub struct ArmTracker {
    p: ArmParams,
    yaws: ParticleSet<MAX_YAWS, 1>,
    /// Per arm: `[yaw slot, θ1, θ2, θ3, θ4]`.
    arms: [ParticleSet<MAX_ARM_PARTICLES, 5>; 2],
    body: Option<Body>,
    heights: (f32, u32),
    converged: bool,
    lost: [u32; 2],
    last: Option<[ArmAngles; 2]>,
    velocity: [[f32; 4]; 2],
    rng: Pcg32,
}

/// Positions of an arm in the world for one yaw frame and shoulder.
struct ArmWorld {
    elbow: Vec3,
    wrist: Vec3,
    hand: Vec3,
}

fn arm_world(
    f: &BodyFrame,
    side: Side,
    shoulder: Vec3,
    arm: &ArmLengths,
    hand_mm: f32,
    a: &ArmAngles,
) -> ArmWorld {
    let pts = kinematics::forward(arm, a);
    let dir = pts
        .wrist_mm
        .sub(pts.elbow_mm)
        .normalized()
        .unwrap_or(Vec3::new(0.0, 0.0, -1.0));
    let hand = pts.wrist_mm.add(dir.scale(hand_mm));
    ArmWorld {
        elbow: f.from_arm(side, shoulder, pts.elbow_mm),
        wrist: f.from_arm(side, shoulder, pts.wrist_mm),
        hand: f.from_arm(side, shoulder, hand),
    }
}

impl ArmTracker {
    /// A tracker with no person yet.
    pub fn new(p: ArmParams) -> Result<ArmTracker, ArmError> {
        p.validate()?;
        Ok(ArmTracker {
            p,
            yaws: ParticleSet::new(),
            arms: [ParticleSet::new(), ParticleSet::new()],
            body: None,
            heights: (0.0, 0),
            converged: false,
            lost: [0; 2],
            last: None,
            velocity: [[0.0; 4]; 2],
            rng: Pcg32::seed_from_u64(p.seed),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ArmParams {
        &self.p
    }

    /// Forgets the person.
    pub fn reset(&mut self) {
        self.yaws.clear();
        for a in &mut self.arms {
            a.clear();
        }
        self.body = None;
        self.heights = (0.0, 0);
        self.converged = false;
        self.lost = [0; 2];
        self.last = None;
        self.velocity = [[0.0; 4]; 2];
    }

    /// True once converged.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// The body model so far (the mean of the heads' heights above the floor).
    pub fn body(&self) -> Option<&Body> {
        self.body.as_ref()
    }

    fn clamp(&self, t: &mut [f32]) {
        for (j, x) in t.iter_mut().enumerate().take(4) {
            *x = x.clamp(self.p.limits.min_rad[j], self.p.limits.max_rad[j]);
        }
    }

    /// Seeds arm `k` under every yaw slot: the inverse kinematics towards its hand over a fan
    /// of swivel angles, or (without a located hand) the resting arm with some spread.
    /// The inverse kinematics of `side`'s arm under yaw `yaw` towards a hand at `hand` (its
    /// wrist the hand's length short of it, towards the shoulder), at swivel angle `phi`.
    fn ik_angles(body: &Body, head: Vec3, yaw: f32, side: Side, hand: Vec3, phi: f32) -> [f32; 4] {
        let f = BodyFrame::new(yaw);
        let shoulder = body.shoulders(head, yaw)[side.index()];
        let a = f.to_arm(side, shoulder, hand);
        let d = a.norm().max(1.0);
        let reach = body.arm.upper_mm + body.arm.fore_mm;
        let min = libm::fabsf(body.arm.upper_mm - body.arm.fore_mm) * 1.05;
        let wd = (d - body.hand_mm).clamp(min, reach * 0.999);
        kinematics::inverse(&body.arm, a.scale(wd / d), phi)
            .map(|x| x.theta_rad)
            .unwrap_or([0.0, 0.1, 0.0, 0.2])
    }

    /// Replaces a share [`ArmParams::ik_share`] of arm `k`'s particles, chosen at random, by
    /// inverse-kinematics particles towards its located hand under their own yaws.
    fn inject(&mut self, k: usize, side: Side, body: &Body, head: Vec3, hand: Vec3) {
        let n = self.arms[k].len();
        let m = (self.p.ik_share * n as f32) as usize;
        let yaws: heapless::Vec<f32, MAX_YAWS> = self.yaws.states().iter().map(|s| s[0]).collect();
        for _ in 0..m {
            let j = (uniform01(&mut self.rng) * n as f32) as usize;
            let Some(slot) = self.arms[k].states().get(j.min(n - 1)).map(|s| s[0]) else {
                continue;
            };
            let yaw = yaws.get(slot as usize).copied().unwrap_or(0.0);
            let phi = -0.6 + 2.4 * uniform01(&mut self.rng);
            let mut t = Self::ik_angles(body, head, yaw, side, hand, phi);
            self.clamp(&mut t);
            if let Some(s) = self.arms[k].states_mut().get_mut(j.min(n - 1)) {
                s[1..5].copy_from_slice(&t);
            }
        }
    }

    fn seed(&mut self, k: usize, side: Side, body: &Body, head: Vec3, hand: Option<Vec3>) {
        let n = self.yaws.len();
        let per = (self.target_arms() / n.max(1)).max(1);
        self.arms[k].clear();
        for slot in 0..n {
            let yaw = self.yaws.states().get(slot).map_or(0.0, |s| s[0]);
            for i in 0..per {
                let phi = -0.6
                    + 2.4 * (i % self.p.swivel_seeds as usize) as f32 / self.p.swivel_seeds as f32;
                let mut t = match hand {
                    Some(h) => Self::ik_angles(body, head, yaw, side, h, phi),
                    None => [0.0, 0.1, 0.0, 0.2],
                };
                for (x, s) in t.iter_mut().zip(self.p.jitter_rad) {
                    *x += s * standard_normal(&mut self.rng);
                }
                self.clamp(&mut t);
                let _ = self.arms[k].push([slot as f32, t[0], t[1], t[2], t[3]]);
            }
        }
    }

    fn target_arms(&self) -> usize {
        if self.converged {
            self.p.arm_particles_converged as usize
        } else {
            self.p.arm_particles as usize
        }
    }

    fn target_yaws(&self) -> usize {
        if self.converged {
            self.p.yaws_converged as usize
        } else {
            self.p.yaws as usize
        }
    }

    /// One frame. Returns the pose once a body is known.
    pub fn update(&mut self, rig: &StereoRig, input: &ArmInput<'_>) -> Option<Pose> {
        let p = self.p;
        let head = input.head_mm;
        if !head.is_finite() {
            return None;
        }
        // 1. the body: from the mean height of the head above the floor so far
        let h = rig.left_height_above_floor_mm - head.y;
        if h.is_finite() && h > 300.0 {
            self.heights = (self.heights.0 + h, self.heights.1 + 1);
        }
        if self.heights.1 == 0 {
            return None;
        }
        let body =
            Body::from_head_height(self.heights.0 / self.heights.1 as f32, &p.ratios).ok()?;
        self.body = Some(body);
        // 2. yaws: the first frame spreads them over the range
        if self.yaws.is_empty() {
            let n = p.yaws as usize;
            for i in 0..n {
                let y = if n == 1 {
                    0.0
                } else {
                    -p.yaw_range_rad + 2.0 * p.yaw_range_rad * i as f32 / (n - 1) as f32
                };
                let _ = self.yaws.push([y]);
            }
        } else {
            let _ = self.yaws.jitter(&mut self.rng, &[p.yaw_jitter_rad]);
            for s in self.yaws.states_mut() {
                s[0] = s[0].clamp(-core::f32::consts::PI, core::f32::consts::PI);
            }
        }
        let hands: [HandSeen; 2] = input.hands.map(|mut h| {
            h.pixels = h
                .pixels
                .map(|q| q.filter(|q| q[0].is_finite() && q[1].is_finite()));
            h.position_mm = h.position_mm.filter(|x| x.is_finite());
            h
        });
        // 3. seed or predict each arm
        for (k, side) in Side::BOTH.into_iter().enumerate() {
            let seen = hands[k].pixels.iter().any(Option::is_some);
            self.lost[k] = if seen {
                0
            } else {
                self.lost[k].saturating_add(1)
            };
            if self.lost[k] >= p.lost_frames {
                self.arms[k].clear();
            }
            if self.arms[k].is_empty() {
                if seen || self.lost[k] >= p.lost_frames {
                    self.seed(k, side, &body, head, hands[k].position_mm);
                }
                continue;
            }
            if let Some(h) = hands[k].position_mm
                && p.ik_share > 0.0
            {
                self.inject(k, side, &body, head, h);
            }
            let v = self.velocity[k];
            let cv = p.motion == MotionModel::ConstantVelocity;
            let limits = p.limits;
            for s in self.arms[k].states_mut() {
                for j in 0..4 {
                    let mut x = s[j + 1];
                    if cv {
                        x += v[j];
                    }
                    x += p.jitter_rad[j] * standard_normal(&mut self.rng);
                    s[j + 1] = x.clamp(limits.min_rad[j], limits.max_rad[j]);
                }
            }
        }
        // 4. weigh the arm particles
        let yaw_states: heapless::Vec<f32, MAX_YAWS> =
            self.yaws.states().iter().map(|s| s[0]).collect();
        let mut frames: heapless::Vec<(BodyFrame, [Vec3; 2]), MAX_YAWS> = heapless::Vec::new();
        for &y in &yaw_states {
            let _ = frames.push((BodyFrame::new(y), body.shoulders(head, y)));
        }
        let cams = [&rig.left, &rig.right];
        let mut best = [0.0f32; 2];
        for (k, side) in Side::BOTH.into_iter().enumerate() {
            let obs = hands[k];
            let fg = input.foreground;
            let mut top = 0.0f32;
            self.arms[k].assign_weights(|s| {
                let Some((f, sh)) = frames.get(s[0] as usize) else {
                    return 0.0;
                };
                let a = ArmAngles {
                    theta_rad: [s[1], s[2], s[3], s[4]],
                };
                let w = arm_world(f, side, sh[side.index()], &body.arm, body.hand_mm, &a);
                let mut hw = 1.0f32;
                let mut any = false;
                for (c, px) in cams.iter().zip(obs.pixels) {
                    if let Some(t) = px {
                        any = true;
                        let d = match c.project(w.hand) {
                            Ok(q) => libm::sqrtf(
                                (q[0] - t[0]) * (q[0] - t[0]) + (q[1] - t[1]) * (q[1] - t[1]),
                            ),
                            Err(_) => f32::INFINITY,
                        };
                        hw *= ((p.t_w_px - d) / p.t_w_px).max(0.0);
                    }
                }
                if !any {
                    hw = 0.5;
                }
                if let (Some(x), true) = (obs.position_mm, p.hand_3d_mm > 0.0) {
                    let d = w.hand.sub(x).norm();
                    hw *= ((p.hand_3d_mm - d) / p.hand_3d_mm).max(0.0);
                }
                let (mut on, mut n) = (0u32, 0u32);
                for (c, m) in cams.iter().zip(fg.iter()) {
                    if let Some(m) = m {
                        n += 1;
                        if let Ok(q) = c.project(w.elbow)
                            && q[0] >= 0.0
                            && q[1] >= 0.0
                            && m.get(q[0] as u16, q[1] as u16) == Some(255)
                        {
                            on += 1;
                        }
                    }
                }
                let ef = if n > 0 { on as f32 / n as f32 } else { 0.5 };
                let wt = p.hand_weight * hw + (1.0 - p.hand_weight) * ef;
                top = top.max(wt);
                wt
            });
            best[k] = top;
        }
        // 5. yaw weights: the mean accepted arm weight of both arms under each yaw
        let ny = yaw_states.len();
        let mut yw = [0.0f32; MAX_YAWS];
        let mut yn = [0u32; MAX_YAWS];
        for arm in &self.arms {
            for (s, &w) in arm.states().iter().zip(arm.weights()) {
                let i = s[0] as usize;
                if w >= p.w_accept && i < ny {
                    yw[i] += w;
                    yn[i] += 1;
                }
            }
        }
        for i in 0..ny {
            yw[i] = if yn[i] > 0 {
                yw[i] / yn[i] as f32
            } else {
                1e-3
            };
            if p.yaw_prior_sd_rad > 0.0 {
                let z = yaw_states.get(i).copied().unwrap_or(0.0) / p.yaw_prior_sd_rad;
                yw[i] *= libm::expf(-0.5 * z * z);
            }
        }
        let dominant = (0..ny)
            .max_by(|&a, &b| yw[a].total_cmp(&yw[b]))
            .unwrap_or(0);
        // 6. the pose: the dominant yaw's best particles per arm
        let yaw = yaw_states.get(dominant).copied().unwrap_or(0.0);
        let f = BodyFrame::new(yaw);
        let shoulders = body.shoulders(head, yaw);
        let mut angles = [ArmAngles::default(); 2];
        for (k, arm) in self.arms.iter().enumerate() {
            // the best particle of the dominant yaw and the others of the best few near it
            // (within `POSE_CLUSTER_RAD` in every angle): one mode, not an average of several
            let mut picks: heapless::Vec<(f32, usize), 32> = heapless::Vec::new();
            for (j, (s, &w)) in arm.states().iter().zip(arm.weights()).enumerate() {
                if s[0] as usize != dominant {
                    continue;
                }
                if picks.len() < (p.best_particles as usize).min(32) {
                    let _ = picks.push((w, j));
                } else if let Some(m) = picks
                    .iter_mut()
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .filter(|m| m.0 < w)
                {
                    *m = (w, j);
                }
            }
            let top = picks
                .iter()
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .and_then(|&(_, j)| arm.states().get(j))
                .copied();
            let mut t = [0.0f32; 4];
            if let Some(b) = top {
                let (mut sum, mut acc) = (0.0f32, [0.0f32; 4]);
                for &(w, j) in &picks {
                    let Some(s) = arm.states().get(j) else {
                        continue;
                    };
                    if (0..4).all(|q| libm::fabsf(s[q + 1] - b[q + 1]) <= POSE_CLUSTER_RAD) {
                        sum += w;
                        for q in 0..4 {
                            acc[q] += w * s[q + 1];
                        }
                    }
                }
                for q in 0..4 {
                    t[q] = if sum > 0.0 { acc[q] / sum } else { b[q + 1] };
                }
            }
            angles[k] = ArmAngles { theta_rad: t };
        }
        if let Some(prev) = self.last {
            for k in 0..2 {
                for q in 0..4 {
                    self.velocity[k][q] = angles[k].theta_rad[q] - prev[k].theta_rad[q];
                }
            }
        }
        self.last = Some(angles);
        let seen_ok = (0..2)
            .all(|k| !hands[k].pixels.iter().any(Option::is_some) || best[k] >= p.w_converged);
        self.converged = self.converged || seen_ok && best.iter().any(|&b| b >= p.w_converged);
        // 7. coupled resampling
        self.resample(&yw[..ny]);
        let aw: [ArmWorld; 2] = core::array::from_fn(|k| {
            let side = Side::BOTH[k];
            arm_world(&f, side, shoulders[k], &body.arm, body.hand_mm, &angles[k])
        });
        Some(Pose {
            yaw_rad: yaw,
            body,
            head_mm: head,
            shoulders_mm: shoulders,
            angles,
            elbows_mm: [aw[0].elbow, aw[1].elbow],
            wrists_mm: [aw[0].wrist, aw[1].wrist],
            hands_mm: [aw[0].hand, aw[1].hand],
            weight: best,
            converged: self.converged,
        })
    }

    /// Coupled resampling: yaws by their weights (systematic, to the yaw count of the state),
    /// then under each new yaw slot its parent's arm particles by their weights, so that an arm
    /// particle's expected copies are [`coupled_counts`]'.
    fn resample(&mut self, yw: &[f32]) {
        let ny = yw.len();
        let (m_y, m_a) = (self.target_yaws().min(MAX_YAWS), self.target_arms());
        // yaw parents by systematic resampling
        let total: f32 = yw.iter().sum();
        if !(total > 0.0) || ny == 0 {
            return;
        }
        let mut parents = [0u8; MAX_YAWS];
        let step = total / m_y as f32;
        let mut ptr = uniform01(&mut self.rng) * step;
        let (mut j, mut cdf) = (0usize, yw[0]);
        for pa in parents.iter_mut().take(m_y) {
            while ptr > cdf && j + 1 < ny {
                j += 1;
                cdf += yw[j];
            }
            *pa = j as u8;
            ptr += step;
        }
        let old: heapless::Vec<f32, MAX_YAWS> = self.yaws.states().iter().map(|s| s[0]).collect();
        self.yaws.clear();
        for &pa in parents.iter().take(m_y) {
            let _ = self
                .yaws
                .push([old.get(usize::from(pa)).copied().unwrap_or(0.0)]);
        }
        // arm particles: per new slot, m_a / m_y draws from its parent's particles
        let per = (m_a / m_y).max(1);
        for k in 0..2 {
            if self.arms[k].is_empty() {
                continue;
            }
            let arm = &self.arms[k];
            let mut next: heapless::Vec<[f32; 5], MAX_ARM_PARTICLES> = heapless::Vec::new();
            for (slot, &pa) in parents.iter().take(m_y).enumerate() {
                let members = arm
                    .states()
                    .iter()
                    .zip(arm.weights())
                    .filter(|(s, _)| s[0] as u8 == pa);
                let sum: f32 = members.clone().map(|(_, &w)| w).sum();
                if !(sum > 0.0) {
                    // no weight under this yaw: its parent's particles as they are
                    for (s, _) in members.take(per) {
                        let mut c = *s;
                        c[0] = slot as f32;
                        let _ = next.push(c);
                    }
                    continue;
                }
                let step = sum / per as f32;
                let mut ptr = uniform01(&mut self.rng) * step;
                let mut it = members.clone();
                let mut cur = it.next();
                let mut cdf = cur.map_or(0.0, |(_, &w)| w);
                for _ in 0..per {
                    while ptr > cdf {
                        match it.next() {
                            Some(n) => {
                                cdf += *n.1;
                                cur = Some(n);
                            }
                            None => break,
                        }
                    }
                    if let Some((s, _)) = cur {
                        let mut c = *s;
                        c[0] = slot as f32;
                        let _ = next.push(c);
                    }
                    ptr += step;
                }
            }
            let arm = &mut self.arms[k];
            arm.clear();
            for s in next {
                let _ = arm.push(s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coupled_resampling_gives_yaw_share_times_arm_share() {
        // the thesis's example: 400 arm particles; a yaw holding a fifth of the yaw weight gets
        // 80 of them, and an arm particle holding half of that yaw's arm weight gets 40
        let yaw_w = [1.0, 1.0, 1.0, 1.0, 1.0];
        let mut slots = [0u8; 10];
        let mut arm_w = [1.0f32; 10];
        for (j, s) in slots.iter_mut().enumerate() {
            *s = (j / 2) as u8;
        }
        arm_w[0] = 3.0; // slot 0: 3 and 1, so particle 0 holds 3/4, particle 1 1/4
        arm_w[1] = 1.0;
        arm_w[2] = 1.0; // slot 1: 1 and 1: each half
        let mut out = [0.0f32; 10];
        coupled_counts(400.0, &yaw_w, &slots, &arm_w, &mut out);
        assert!((out[2] - 40.0).abs() < 1e-3 && (out[3] - 40.0).abs() < 1e-3);
        assert!((out[0] - 60.0).abs() < 1e-3 && (out[1] - 20.0).abs() < 1e-3);
        let per_slot: f32 = out[..2].iter().sum();
        assert!((per_slot - 80.0).abs() < 1e-3);
        assert!((out.iter().sum::<f32>() - 400.0).abs() < 1e-2);
        // a yaw with no weight gets nothing
        let yaw_w = [0.0, 1.0, 1.0, 1.0, 1.0];
        coupled_counts(400.0, &yaw_w, &slots, &arm_w, &mut out);
        assert_eq!(out[0] + out[1], 0.0);
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        let p = ArmParams {
            yaws: 0,
            ..ArmParams::default()
        };
        assert_eq!(ArmTracker::new(p).err(), Some(ArmError::Parameter("yaws")));
        let p = ArmParams {
            hand_weight: f32::NAN,
            ..ArmParams::default()
        };
        assert_eq!(
            ArmTracker::new(p).err(),
            Some(ArmError::Parameter("hand_weight"))
        );
        let p = ArmParams {
            arm_particles: 10_000,
            ..ArmParams::default()
        };
        assert_eq!(
            ArmTracker::new(p).err(),
            Some(ArmError::Parameter("arm_particles"))
        );
    }
}

#[cfg(test)]
mod fit_tests {
    use super::*;

    fn rig() -> StereoRig {
        crate::camera::parallel_test_rig(1000.0)
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn the_filter_finds_arms_whose_hands_it_sees() {
        let rig = rig();
        let head = Vec3::new(0.0, -600.0, 2500.0);
        let body = Body::from_head_height(1600.0, &BodyRatios::MEASURED).unwrap();
        let yaw = 0.2f32;
        let f = BodyFrame::new(yaw);
        let sh = body.shoulders(head, yaw);
        // true arms: left raised forward, right hanging, elbows bent
        let truth = [
            ArmAngles {
                theta_rad: [1.2, 0.3, 0.2, 0.6],
            },
            ArmAngles {
                theta_rad: [0.1, 0.15, 0.0, 0.3],
            },
        ];
        let world: [ArmWorld; 2] = core::array::from_fn(|k| {
            arm_world(&f, Side::BOTH[k], sh[k], &body.arm, body.hand_mm, &truth[k])
        });
        let hands: [HandSeen; 2] = core::array::from_fn(|k| HandSeen {
            pixels: [
                rig.left.project(world[k].hand).ok(),
                rig.right.project(world[k].hand).ok(),
            ],
            position_mm: Some(world[k].hand),
        });
        let mut t = ArmTracker::new(ArmParams::default()).unwrap();
        let input = ArmInput {
            head_mm: head,
            hands,
            foreground: [None, None],
        };
        let mut pose = None;
        for _ in 0..30 {
            pose = t.update(&rig, &input);
        }
        let pose = pose.unwrap();
        for k in 0..2 {
            let e = pose.hands_mm[k].sub(world[k].hand).norm();
            assert!(
                e < 40.0,
                "arm {k}: hand {e} mm off ({:?} vs {:?})",
                pose.hands_mm[k],
                world[k].hand
            );
        }
        assert!(pose.converged);
    }
}
