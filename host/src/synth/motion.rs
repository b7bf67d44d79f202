//! Motion for the simulator: Kinect v1 skeletons (20 joints, metres, the Kinect's axes) per
//! frame with tagged action points — from MSRC-12 recordings, or from a generator of the
//! thesis's three gestures.
//!
//! Kinect axes: `x` towards the Kinect's left (a person facing it has it on their right), `y`
//! up, `z` from the Kinect towards the person.
//!
//! The generator (thesis §6): **pointing** — one arm raised towards a target and held;
//! **hello** — the forearm raised and waved 2–4 times; **attention** — both hands waving above
//! the head. Each generated sequence is one gesture made three times by one person (sized at
//! random, 1.50–1.90 m head height above the floor 1.4–1.75 m), with rest poses of 1–3 s between, speed
//! 0.6–1.5× and the amplitude varied per repetition, left or right arm, and a tag at each action
//! point: the arm reaching its target, or the middle of the waving.

use super::settings::MotionSource;
use crate::recognition::dataset::{parse_subjects, subject_of};
use crate::recognition::msrc12::{self, JOINTS, joint};
use anyhow::{Context, Result, bail};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

/// A skeleton: 20 joints `[x, y, z]` in metres, Kinect axes.
pub type Skeleton = [[f32; 3]; JOINTS];

/// A tagged action point.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MotionTag {
    /// Frame index.
    pub frame: usize,
    /// Gesture: `G1`…`G12` for MSRC-12, `pointing`, `hello` or `attention` for the generator.
    pub gesture: String,
}

/// One motion sequence.
#[derive(Clone, Debug)]
pub struct Motion {
    /// Name (the recording's stem or `genNNNN_gesture`).
    pub name: String,
    /// Subject number (MSRC-12 `pNN`; 100 + the sequence number for generated motion).
    pub subject: u32,
    /// The skeleton per frame (`None`: nobody in view).
    pub frames: Vec<Option<Skeleton>>,
    /// Action points.
    pub tags: Vec<MotionTag>,
}

/// The gestures the generator makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Generated {
    /// One arm raised towards a target and held.
    Pointing,
    /// The forearm raised and waved.
    Hello,
    /// Both hands waving above the head.
    Attention,
}

impl Generated {
    /// Every generated gesture.
    pub const ALL: [Generated; 3] = [Generated::Pointing, Generated::Hello, Generated::Attention];
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Generated::Pointing => "pointing",
            Generated::Hello => "hello",
            Generated::Attention => "attention",
        }
    }
    /// The gesture called `s`.
    pub fn from_name(s: &str) -> Option<Generated> {
        Self::ALL.into_iter().find(|g| g.name() == s)
    }
}

/// The MSRC-12 gesture of a file name `P<a>_<b>_<g>[A]_p<s>.csv[.gz]`.
fn gesture_of(path: &std::path::Path) -> Option<u8> {
    let name = path.file_name()?.to_str()?;
    let g = name.split('_').nth(2)?;
    g.trim_end_matches('A').parse().ok()
}

/// Loads the motion a source names. `seed` drives the generator; `max_frames` (0 = all) cuts
/// each sequence.
pub fn load(src: &MotionSource, seed: u64, max_frames: u32) -> Result<Vec<Motion>> {
    let mut out = match src {
        MotionSource::Msrc12 {
            dir,
            subjects,
            per_gesture,
            gestures,
        } => load_msrc12(dir, &parse_subjects(subjects)?, *per_gesture, gestures)?,
        MotionSource::Generated { gestures, count } => {
            let kinds = gestures
                .iter()
                .map(|g| {
                    Generated::from_name(g).with_context(|| {
                        format!("unknown motion {g:?}: the generator makes pointing, hello and attention")
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            (0..*count)
                .map(|k| generate(kinds[k as usize % kinds.len()], k, seed))
                .collect()
        }
    };
    if max_frames > 0 {
        for m in &mut out {
            m.frames.truncate(max_frames as usize);
            m.tags.retain(|t| t.frame < max_frames as usize);
        }
    }
    Ok(out)
}

/// MSRC-12 sequences of `subjects` (in name order), at most `per_gesture` of each gesture
/// (0 = all), of `only` these gestures (empty = all).
fn load_msrc12(
    dir: &std::path::Path,
    subjects: &[u32],
    per_gesture: u32,
    only: &[u8],
) -> Result<Vec<Motion>> {
    let list = msrc12::list_sequences(dir)?.sequences;
    let mut taken = [0u32; 13];
    let mut out = Vec::new();
    for (csv, _) in list.iter().filter(|(c, _)| subject_of(c).is_none()) {
        crate::notes::note(format!(
            "{}: no _pNN subject in the name; left out",
            csv.display()
        ))?;
    }
    for s in subjects {
        for (csv, tags) in list.iter().filter(|(c, _)| subject_of(c) == Some(*s)) {
            let g = gesture_of(csv)
                .filter(|g| (1..=12).contains(g))
                .with_context(|| format!("{}: no gesture number in the name", csv.display()))?;
            if (per_gesture > 0 && taken[g as usize] >= per_gesture)
                || (!only.is_empty() && !only.contains(&g))
            {
                continue;
            }
            taken[g as usize] += 1;
            let frames = msrc12::load_csv(csv)?;
            let mut mt = Vec::new();
            if let Some(t) = tags {
                for (frame, g) in msrc12::load_tag_frames(&frames, t)? {
                    mt.push(MotionTag {
                        frame,
                        gesture: format!("G{g}"),
                    });
                }
            }
            let name = csv
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("?")
                .trim_end_matches(".gz")
                .trim_end_matches(".csv")
                .to_string();
            out.push(Motion {
                name,
                subject: *s,
                frames: frames.into_iter().map(|f| f.skeleton).collect(),
                tags: mt,
            });
        }
    }
    if out.is_empty() {
        bail!("{}: no sequences of subjects {subjects:?}", dir.display());
    }
    Ok(out)
}

fn uniform(rng: &mut Pcg32, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * ((rng.next_u32() >> 8) as f32 / 16_777_216.0)
}

fn smooth(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

type V3 = [f32; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn unit(a: V3) -> V3 {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt().max(1e-9);
    scale(a, 1.0 / n)
}
fn lerp(a: V3, b: V3, t: f32) -> V3 {
    add(scale(a, 1.0 - t), scale(b, t))
}

/// An arm's pose as the unit directions of the upper arm and the forearm in its base frame
/// `(forward, outward, up)`.
#[derive(Clone, Copy, Debug)]
struct ArmPose {
    upper: V3,
    fore: V3,
}

impl ArmPose {
    fn rest() -> ArmPose {
        ArmPose {
            upper: unit([0.05, 0.12, -1.0]),
            fore: unit([0.25, 0.08, -1.0]),
        }
    }
    fn mix(a: ArmPose, b: ArmPose, t: f32) -> ArmPose {
        let t = smooth(t);
        ArmPose {
            upper: unit(lerp(a.upper, b.upper, t)),
            fore: unit(lerp(a.fore, b.fore, t)),
        }
    }
}

/// A generated person: head height, position and the body's proportions (the measured
/// MSRC-12 ratios of `gesticam_core::body::BodyRatios::MEASURED`).
struct Person {
    head: f32,
    x: f32,
    z: f32,
    floor: f32,
}

impl Person {
    /// The skeleton with the given arm poses (left, right), Kinect axes, facing the Kinect.
    fn skeleton(&self, arms: [ArmPose; 2], sway: f32) -> Skeleton {
        let r = gesticam_core::body::BodyRatios::MEASURED;
        let h = self.head;
        // the person faces the Kinect: forward = −z, their left = −x, up = +y
        let (fwd, left, up) = ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let at = |lat: f32, height: f32, ahead: f32| -> V3 {
            add(
                add(
                    add(
                        [self.x, self.floor, self.z],
                        scale(left, lat + sway * height / h),
                    ),
                    scale(up, height),
                ),
                scale(fwd, ahead),
            )
        };
        let mut s = [[0f32; 3]; JOINTS];
        s[joint::HEAD] = at(0.0, h, 0.0);
        s[joint::SHOULDER_CENTER] = at(0.0, h - 0.108 * h, 0.0);
        s[joint::SPINE] = at(0.0, h - 0.36 * h, 0.01 * h);
        s[joint::HIP_CENTER] = at(0.0, h - 0.45 * h, 0.0);
        let sh_h = h - r.shoulder_drop * h;
        let half = r.shoulder_half_width * h;
        for (k, side) in [1.0f32, -1.0].into_iter().enumerate() {
            let (sh, el, wr, ha) = if k == 0 {
                (
                    joint::SHOULDER_L,
                    joint::ELBOW_L,
                    joint::WRIST_L,
                    joint::HAND_L,
                )
            } else {
                (
                    joint::SHOULDER_R,
                    joint::ELBOW_R,
                    joint::WRIST_R,
                    joint::HAND_R,
                )
            };
            let shoulder = at(side * half, sh_h, 0.0);
            let out = scale(left, side);
            let to_k = |d: V3| add(add(scale(fwd, d[0]), scale(out, d[1])), scale(up, d[2]));
            let a = arms[k];
            let elbow = add(shoulder, scale(to_k(a.upper), r.upper_arm * h));
            let wrist = add(elbow, scale(to_k(a.fore), r.forearm * h));
            let hand = add(wrist, scale(to_k(a.fore), r.hand * h));
            s[sh] = shoulder;
            s[el] = elbow;
            s[wr] = wrist;
            s[ha] = hand;
            // hips, knees, ankles, feet (12..16 left, 16..20 right)
            let base = if k == 0 { 12 } else { 16 };
            s[base] = at(side * 0.06 * h, h - 0.47 * h, 0.0);
            s[base + 1] = at(side * 0.065 * h, 0.28 * h, 0.01 * h);
            s[base + 2] = at(side * 0.07 * h, 0.05 * h, 0.0);
            s[base + 3] = at(side * 0.075 * h, 0.02 * h, 0.06 * h);
        }
        s
    }
}

/// Generated sequence `k` of gesture `g` (deterministic for `seed` and `k`).
pub fn generate(g: Generated, k: u32, seed: u64) -> Motion {
    let mut rng = Pcg32::seed_from_u64(seed ^ 0x6765_6e65_7261_7465 ^ (u64::from(k) << 20));
    let p = Person {
        head: uniform(&mut rng, 1.5, 1.9),
        x: uniform(&mut rng, -0.3, 0.3),
        z: uniform(&mut rng, 2.2, 3.0),
        floor: -uniform(&mut rng, 0.8, 1.1),
    };
    let right = rng.next_u32() & 1 == 1;
    let mut frames: Vec<Option<Skeleton>> = Vec::new();
    let mut tags = Vec::new();
    let rest = [ArmPose::rest(), ArmPose::rest()];
    // the person walks in: a few frames without a skeleton first
    let empty = 10 + (rng.next_u32() % 20) as usize;
    frames.extend(std::iter::repeat_n(None, empty));
    let hold_rest = |frames: &mut Vec<Option<Skeleton>>, rng: &mut Pcg32, n: usize| {
        for t in 0..n {
            let sway = 0.004 * (t as f32 * 0.05).sin();
            frames.push(Some(p.skeleton(rest, sway)));
            let _ = rng.next_u32();
        }
    };
    let first_rest = 30 + (rng.next_u32() % 30) as usize;
    hold_rest(&mut frames, &mut rng, first_rest);
    for _rep in 0..3 {
        let speed = uniform(&mut rng, 0.6, 1.5);
        let amp = uniform(&mut rng, 0.8, 1.2);
        let frames_of = |secs: f32| ((secs * 30.0 / speed).round() as usize).max(2);
        let (target, waves) = match g {
            Generated::Pointing => {
                let e = uniform(&mut rng, -0.15, 0.6) * amp;
                let a = uniform(&mut rng, 0.0, 1.0) * amp;
                let d = unit([e.cos() * a.cos(), e.cos() * a.sin(), e.sin()]);
                (ArmPose { upper: d, fore: d }, 0)
            }
            Generated::Hello => (
                ArmPose {
                    upper: unit([0.3, 0.85, -0.15 * amp]),
                    fore: unit([0.2, 0.1, 1.0]),
                },
                2 + (rng.next_u32() % 3) as usize,
            ),
            Generated::Attention => (
                ArmPose {
                    upper: unit([0.2, 0.5, 0.85 * amp]),
                    fore: unit([0.1, -0.25, 1.0]),
                },
                2 + (rng.next_u32() % 3) as usize,
            ),
        };
        let arms_at = |pose: ArmPose| -> [ArmPose; 2] {
            match (g, right) {
                (Generated::Attention, _) => [pose, pose],
                (_, false) => [pose, ArmPose::rest()],
                (_, true) => [ArmPose::rest(), pose],
            }
        };
        let raise = frames_of(0.7);
        for t in 0..raise {
            let pose = ArmPose::mix(ArmPose::rest(), target, t as f32 / (raise - 1) as f32);
            frames.push(Some(p.skeleton(arms_at(pose), 0.0)));
        }
        if waves == 0 {
            // pointing: the action point is the arm reaching its target; held 1–2 s
            tags.push(MotionTag {
                frame: frames.len() - 1,
                gesture: g.name().into(),
            });
            let hold = frames_of(uniform(&mut rng, 1.0, 2.0));
            for _ in 0..hold {
                frames.push(Some(p.skeleton(arms_at(target), 0.0)));
            }
        } else {
            // waving: the forearm swings about the upper arm's outward axis, ~2 waves a second
            let period = frames_of(0.5);
            let n = waves * period;
            for t in 0..n {
                let ph = (t as f32 / period as f32) * std::f32::consts::TAU;
                let swing = 0.55 * amp * ph.sin();
                let fore = unit(add(target.fore, [0.0, swing, 0.0]));
                frames.push(Some(p.skeleton(
                    arms_at(ArmPose {
                        upper: target.upper,
                        fore,
                    }),
                    0.0,
                )));
                if t == n / 2 {
                    tags.push(MotionTag {
                        frame: frames.len() - 1,
                        gesture: g.name().into(),
                    });
                }
            }
        }
        let lower = frames_of(0.7);
        for t in 0..lower {
            let pose = ArmPose::mix(target, ArmPose::rest(), t as f32 / (lower - 1) as f32);
            frames.push(Some(p.skeleton(arms_at(pose), 0.0)));
        }
        let pause = (uniform(&mut rng, 1.0, 3.0) * 30.0) as usize;
        hold_rest(&mut frames, &mut rng, pause);
    }
    Motion {
        name: format!("gen{k:04}_{}", g.name()),
        subject: 100 + k,
        frames,
        tags,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_gestures_are_deterministic_tagged_and_sized() {
        for g in Generated::ALL {
            let a = generate(g, 3, 7);
            let b = generate(g, 3, 7);
            assert_eq!(a.frames, b.frames);
            assert_eq!(a.tags, b.tags);
            assert_eq!(a.tags.len(), 3, "{g:?}");
            assert!(a.tags.iter().all(|t| t.gesture == g.name()));
            assert!(a.frames[0].is_none(), "the person walks in");
            let s = a.frames.iter().flatten().next().unwrap();
            // upper arm 0.152 of the head's height above the floor
            let up = (0..3)
                .map(|k| (s[joint::ELBOW_L][k] - s[joint::SHOULDER_L][k]).powi(2))
                .sum::<f32>()
                .sqrt();
            // the feet sit 0.02 of the head height above the floor
            let h = (s[joint::HEAD][1] - s[15][1].min(s[19][1])) / 0.98;
            assert!((up / h - 0.152).abs() < 0.01, "{} / {h}", up);
            // the left shoulder at −x: a person facing the Kinect
            assert!(s[joint::SHOULDER_L][0] < s[joint::SHOULDER_R][0]);
        }
        assert_ne!(
            generate(Generated::Hello, 1, 7).frames,
            generate(Generated::Hello, 2, 7).frames
        );
    }

    #[test]
    fn attention_raises_both_hands_above_the_head() {
        let m = generate(Generated::Attention, 0, 1);
        let t = m.tags[0].frame;
        let s = m.frames[t].unwrap();
        assert!(s[joint::HAND_L][1] > s[joint::HEAD][1]);
        assert!(s[joint::HAND_R][1] > s[joint::HEAD][1]);
        let p = generate(Generated::Pointing, 0, 1);
        let s = p.frames[p.tags[0].frame].unwrap();
        let raised = s[joint::HAND_L][1].max(s[joint::HAND_R][1]);
        assert!(raised > s[joint::SPINE][1], "a pointing hand is raised");
    }

    #[test]
    fn msrc12_gesture_numbers_come_from_the_file_name() {
        use std::path::Path;
        assert_eq!(gesture_of(Path::new("P3_1_10A_p01.csv.gz")), Some(10));
        assert_eq!(gesture_of(Path::new("P1_2_5_p04.csv")), Some(5));
        assert_eq!(gesture_of(Path::new("x.csv")), None);
    }
}
