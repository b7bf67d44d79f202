//! Training the gesture networks on the host, one file per step: [`config`] (what a run
//! depends on) and [`presets`] (the built-in configurations), [`samples`] (the windows the
//! recogniser would score, with their targets), [`optim`] (the networks and the thesis's and
//! Adam's optimisers); this module trains every network of every role and ensemble member.
//!
//! Guarantees: every random choice comes from a `Pcg32` seeded by [`TrainConfig::seed`] and
//! the network's index, so a run is reproducible bit for bit; the training inputs are made by
//! `gesticam_core::gestures::GatedWindow` exactly as the recogniser makes them at run time;
//! the test subjects of a cross-validation fold are never seen (neither for training, early
//! stopping, nor the decision settings).

pub mod config;
pub mod optim;
pub mod presets;
pub mod samples;

pub use config::{FeatureSet, MAX_ENSEMBLE, Optimizer, TrainConfig, fixed_rate, motion_gate};
pub use optim::{Curve, TrainNet, train_one};
pub use samples::{Samples, fit_norm, project, windows};

use crate::recognition::features::{FULL, GESTURES, THESIS};
use gesticam_core::gestures::{HandRule, Role};
use indicatif::{ProgressBar, ProgressStyle};

/// Poses in a network's window (compile-time: the core network types depend on it).
pub const WINDOW: usize = 5;
/// First hidden layer (the thesis's 25).
pub const H1: usize = 25;
/// Second hidden layer (the thesis's 90).
pub const H2: usize = 90;
/// Network input with the thesis's nine features.
pub const I_THESIS: usize = THESIS * WINDOW;
/// Network input with all features.
pub const I_FULL: usize = FULL * WINDOW;
/// Network input with the camera feature set.
pub const I_CAMERA: usize = gesticam_core::pose::CAMERA_FEATURES * WINDOW;

/// The network roles a configuration trains: one whole-body network per gesture, then the
/// preparation and retraction networks when [`TrainConfig::phase_networks`] is set.
pub fn roles(cfg: &TrainConfig) -> Vec<Role> {
    let mut r: Vec<Role> = (0..GESTURES as u8)
        .map(|g| Role::Gesture {
            gesture: g,
            hand: gesticam_core::gestures::Hand::Body,
        })
        .collect();
    if cfg.phase_networks {
        r.push(Role::Preparation);
        r.push(Role::Retraction);
    }
    r
}

/// A short name of a network role.
pub fn role_name(r: &Role) -> String {
    match r {
        Role::Gesture { gesture, hand } => format!("g{:02}_{hand:?}", gesture + 1).to_lowercase(),
        Role::Preparation => "preparation".into(),
        Role::Retraction => "retraction".into(),
    }
}

/// Network index of ensemble member `member` of the `k`-th role (seeds its random choices).
pub fn member_index(k: usize, member: usize) -> u64 {
    (k + 64 * member) as u64
}

/// Trains every network of every ensemble member, role-major: entry `r·E + m` is member `m`
/// of role `r` (`E` = [`TrainConfig::ensemble`], at least 1); `progress` shows a bar when
/// true; `epochs` (in the same order) fixes each network's epoch count (refitting) instead of
/// early stopping.
pub fn train_all(
    train: &Samples,
    val: &Samples,
    cfg: &TrainConfig,
    progress: bool,
    epochs: Option<&[usize]>,
) -> Vec<(Role, TrainNet, Curve)> {
    let rs = roles(cfg);
    let members = cfg.ensemble.max(1);
    let bar = if progress {
        ProgressBar::new((rs.len() * members) as u64)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(st) =
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} networks {msg} ({elapsed})")
    {
        bar.set_style(st.progress_chars("=> "));
    }
    bar.set_prefix(format!("training {}", cfg.name));
    let name_of = |r: &Role, m: usize| {
        if members > 1 {
            format!("{}.m{m}", role_name(r))
        } else {
            role_name(r)
        }
    };
    let mut out = Vec::new();
    for (k, r) in rs.iter().enumerate() {
        for m in 0..members {
            let name = name_of(r, m);
            bar.set_message(name.clone());
            let fixed = epochs.and_then(|e| e.get(k * members + m).copied());
            let (net, curve) = train_one(train, val, *r, cfg, member_index(k, m), &name, fixed);
            out.push((*r, net, curve));
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    out
}

/// Default hand rules: every MSRC-12 network watches the whole body.
pub fn default_rules() -> [HandRule; GESTURES] {
    [HandRule::Either; GESTURES]
}

#[cfg(test)]
mod tests {
    use super::optim::TrainNet;
    use super::samples::pick;
    use super::*;
    use crate::recognition::features::PositionUnit;
    use crate::recognition::sequence::{Sequence, TagFrame};
    use gesticam_core::mlp::Mlp;
    use rand_core::{Rng, SeedableRng};
    use rand_pcg::Pcg32;

    fn toy_seq() -> Sequence {
        // hands at rest, then a movement of frames 20..40 with a tag at 30
        let frames = (0..60)
            .map(|t| {
                let mut f = [0f32; FULL];
                let moving = (20..40).contains(&t);
                let x = if moving {
                    (t - 20) as f32 * 0.05
                } else if t >= 40 {
                    1.0 - (t.min(50) - 40) as f32 * 0.1
                } else {
                    0.0
                };
                f[9] = x;
                f[25] = if moving {
                    0.05
                } else if (40..50).contains(&t) {
                    -0.1
                } else {
                    0.0
                };
                Some(f)
            })
            .collect();
        Sequence {
            name: "toy".into(),
            subject: 1,
            frames,
            tags: vec![TagFrame {
                frame: 30,
                gesture: 2,
            }],
            unit: PositionUnit::ArmLength,
            kind: Default::default(),
            body_scale: Vec::new(),
        }
    }

    /// A network that records every window it scores.
    struct Recorder(std::cell::RefCell<Vec<Vec<f32>>>);
    impl gesticam_core::mlp::Network<I_FULL> for Recorder {
        fn score(&self, x: &[f32; I_FULL]) -> f32 {
            self.0.borrow_mut().push(x.to_vec());
            0.0
        }
    }

    #[test]
    fn training_windows_are_the_windows_the_recogniser_scores() {
        // the training windows are the recogniser's (both run the core's GatedWindows, the
        // host with its own standardisation and projection): over a sequence with 20 leading
        // gap frames, a 12-frame gap and a 1-frame gap, both produce the same windows in the
        // same order, for the fixed-rate and the motion gate
        use gesticam_core::gestures::{DeciderConfig, Recognizer};
        let mut seq = toy_seq();
        seq.frames.splice(0..0, std::iter::repeat_n(None, 20));
        seq.frames.extend(toy_seq().frames);
        for t in 70..82 {
            seq.frames[t] = None;
        }
        seq.frames[100] = None;
        let norm = fit_norm::<FULL>(std::slice::from_ref(&seq));
        for gate in [fixed_rate(9), fixed_rate(6), motion_gate()] {
            let cfg = TrainConfig {
                gate,
                ..TrainConfig::better()
            };
            let s = windows::<FULL, I_FULL>(std::slice::from_ref(&seq), &norm, gate, &cfg).unwrap();
            let nets = [Recorder(std::cell::RefCell::new(Vec::new()))];
            let roles = [Role::Preparation];
            let decider = DeciderConfig {
                threshold: [1.0; GESTURES],
                refractory_frames: 0,
                use_phase: false,
                rule: default_rules(),
                delay_frames: 0,
                gesture_refractory_frames: [0; GESTURES],
                gesture_early_frames: [0; GESTURES],
                smoothing: 0.0,
            };
            let mut r = Recognizer::<FULL, WINDOW, I_FULL, GESTURES, 1, Recorder>::new(
                norm, gate, &nets, &roles, decider,
            )
            .unwrap();
            for f in &seq.frames {
                r.push(f.as_ref());
            }
            let scored = nets[0].0.borrow();
            let host: Vec<Vec<f32>> = (0..s.len()).map(|i| s.row(i).to_vec()).collect();
            assert!(!host.is_empty());
            assert_eq!(host, *scored, "gate {gate:?}");
        }
    }

    #[test]
    fn pick_takes_every_positive_and_hard_negative_then_fills_with_rest() {
        // 10 positives (gesture 0), 100 hard negatives (gesture 1), 1000 rest samples
        let mut s = Samples {
            dim: 1,
            ..Samples::default()
        };
        for k in 0..1110 {
            s.x.push(0.0);
            s.stroke.push(match k {
                0..10 => Some(0),
                10..110 => Some(1),
                _ => None,
            });
            s.preparation.push(false);
            s.retraction.push(false);
        }
        let role = Role::Gesture {
            gesture: 0,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let count = |idx: &[usize]| {
            let hard = idx.iter().filter(|&&i| s.stroke[i] == Some(1)).count();
            let rest = idx.iter().filter(|&&i| s.stroke[i].is_none()).count();
            (hard, rest)
        };
        let mut rng = Pcg32::seed_from_u64(1);
        // every hard negative, rest up to 150 negatives in all, no index twice
        let all = pick(&s, role, 150, &mut rng);
        assert_eq!(count(&all), (100, 50));
        assert!((0..10).all(|i| all.contains(&i)));
        assert!(all.windows(2).all(|w| w[0] < w[1]));
        // a budget above the samples takes everything
        assert_eq!(pick(&s, role, 5000, &mut rng).len(), 1110);
        // a shifted gesture (own labels): its network's positives are the own ones, and its
        // stroke samples outside them are its hard negatives; another network still sees
        // every stroke sample of gesture 0 as a hard negative
        s.own = (0..1110)
            .map(|k| match k {
                5..15 => Some(0),
                15..110 => Some(1),
                _ => None,
            })
            .collect();
        s.stroke[10..15].fill(None);
        let idx = pick(&s, role, 0, &mut rng);
        let pos: Vec<usize> = (0..1110).filter(|&i| s.target(i, role)).collect();
        assert_eq!(pos, (5..15).collect::<Vec<_>>());
        assert!(
            (0..5).all(|i| idx.contains(&i)),
            "not-yet windows are hard negatives"
        );
        let other = Role::Gesture {
            gesture: 1,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let idx = pick(&s, other, 0, &mut rng);
        assert!((0..10).all(|i| idx.contains(&i) && !s.target(i, other)));
    }

    #[test]
    fn training_is_deterministic_and_learns_a_toy_problem() {
        let mut s = Samples {
            dim: 3,
            ..Samples::default()
        };
        let mut rng = Pcg32::seed_from_u64(1);
        for k in 0..600 {
            let a = (rng.next_u32() % 1000) as f32 / 500.0 - 1.0;
            let b = (rng.next_u32() % 1000) as f32 / 500.0 - 1.0;
            s.x.extend([a, b, 0.3]);
            s.stroke.push((a * b > 0.1).then_some(0));
            s.preparation.push(k % 2 == 0);
            s.retraction.push(false);
        }
        let role = Role::Gesture {
            gesture: 0,
            hand: gesticam_core::gestures::Hand::Body,
        };
        let cfg = TrainConfig {
            optimizer: Optimizer::Adam {
                lr: 0.01,
                batch: 16,
                max_epochs: 60,
                patience: 10,
                weight_decay: 0.0,
            },
            label_smoothing: 0.0,
            ..TrainConfig::better()
        };
        let (n1, c1) = train_one(&s, &s, role, &cfg, 0, "x", None);
        let (n2, _) = train_one(&s, &s, role, &cfg, 0, "x", None);
        assert_eq!(n1.p, n2.p);
        assert!(c1.validation.last().unwrap() < &c1.validation[0]);
        let mut sc = TrainNet::scratch();
        let acc = (0..s.len())
            .filter(|&i| (n1.forward(s.row(i), &mut sc) > 0.5) == s.target(i, role))
            .count();
        assert!(acc > 500, "accuracy {acc}/600");
        let thesis = presets::thesis();
        let (_, c) = train_one(&s, &s, role, &thesis, 0, "x", None);
        assert!(!c.train.is_empty());
        // label smoothing: still learns, and the outputs stay off 0 and 1
        let ls = TrainConfig {
            label_smoothing: 0.1,
            ..cfg.clone()
        };
        let (l1, cl) = train_one(&s, &s, role, &ls, 0, "x", None);
        assert_ne!(l1.p, n1.p);
        assert!(cl.validation.last().unwrap() < &cl.validation[0]);
        let ys = |n: &TrainNet| -> Vec<f32> {
            let mut sc = TrainNet::scratch();
            (0..s.len()).map(|i| n.forward(s.row(i), &mut sc)).collect()
        };
        let (yl, yn) = (ys(&l1), ys(&n1));
        let acc = (0..s.len())
            .filter(|&i| (yl[i] > 0.5) == s.target(i, role))
            .count();
        assert!(acc > 500, "smoothed accuracy {acc}/600");
        let extreme = |y: &[f32]| y.iter().filter(|&&v| !(0.02..=0.98).contains(&v)).count();
        assert!(
            extreme(&yl) * 10 < extreme(&yn),
            "outputs beyond 0.02 / 0.98: smoothed {}, plain {}",
            extreme(&yl),
            extreme(&yn)
        );
    }

    #[test]
    fn host_training_to_blob_to_core_inference() {
        let mut rng = Pcg32::seed_from_u64(3);
        let net = TrainNet::new(I_THESIS, &mut rng);
        let mut m = Box::new(Mlp::<I_THESIS, H1, H2>::ZERO);
        net.to_core(&mut m).unwrap();
        let mut buf = vec![0u8; 1 << 16];
        let n = gesticam_core::mlp::blob::write_f32(
            &m,
            gesticam_core::mlp::blob::BlobId::UNSPECIFIED,
            &mut buf,
        )
        .unwrap();
        let mut back = Box::new(Mlp::<I_THESIS, H1, H2>::ZERO);
        gesticam_core::mlp::blob::load_f32(&buf[..n], &mut back).unwrap();
        assert_eq!(back, m);
        let mut sc = TrainNet::scratch();
        for k in 0..50 {
            let x: [f32; I_THESIS] =
                core::array::from_fn(|i| ((i * 7 + k * 13) as f32 * 0.37).sin() * 2.0);
            let host = net.forward(&x, &mut sc);
            let core = back.score(&x);
            // same sigmoid, different summation order
            assert!((host - core).abs() < 1e-5, "{host} vs {core}");
        }
        let mut small = Box::new(Mlp::<I_FULL, H1, H2>::ZERO);
        assert!(net.to_core(&mut small).is_err());
    }
}
