//! Gesture recognition end to end: bad input is refused with a clear error (never a panic),
//! a trained model survives the blob round trip, and — on real MSRC-12 data when present — a
//! small model trained on four subjects recognises a fifth, unseen one.

use gesticam_core::gestures::{Hand, Role};
use gesticam_host::recognition::dataset;
use gesticam_host::recognition::features::{FULL, PositionUnit};
use gesticam_host::recognition::model::{self, Model};
use gesticam_host::recognition::sequence::{Sequence, TagFrame};
use gesticam_host::recognition::train::{Optimizer, TrainConfig, fixed_rate};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gesticam-recog-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A synthetic sequence: a rest pose with a bump of gesture `g` every 60 frames.
fn synthetic(subject: u32, g: u8, frames: usize) -> Sequence {
    let mut tags = Vec::new();
    let f = (0..frames)
        .map(|t| {
            let phase = t % 60;
            if phase == 40 && t > 0 {
                tags.push(TagFrame {
                    frame: t,
                    gesture: g,
                });
            }
            let bump = if (25..45).contains(&phase) {
                ((phase - 25) as f32 / 20.0 * std::f32::consts::PI).sin()
            } else {
                0.0
            };
            let mut v = [0f32; FULL];
            for (k, x) in v.iter_mut().enumerate() {
                let active = k % 12 == g as usize;
                *x = 0.05 * ((t + k) as f32 * 0.3).sin() + if active { 2.0 * bump } else { 0.0 };
            }
            v[25] = bump * 0.1;
            Some(v)
        })
        .collect();
    Sequence {
        name: format!("syn{subject}_{g}"),
        subject,
        frames: f,
        tags,
        // synthetic positions in "shoulder widths", and limb lengths of one such unit (so
        // every position unit gives the same positions)
        unit: PositionUnit::ShoulderWidth,
        kind: Default::default(),
        body_scale: vec![[1.0; 2]; frames],
    }
}

/// The default configuration made quick for the synthetic sequences: one network set on
/// windows scored every 3rd frame, two validation subjects, a fast Adam.
fn quick_config() -> TrainConfig {
    TrainConfig {
        gate: fixed_rate(3),
        ensemble: 1,
        validation_subjects: 2,
        negatives: 4_000,
        optimizer: Optimizer::Adam {
            lr: 0.005,
            batch: 16,
            max_epochs: 20,
            patience: 4,
            weight_decay: 1e-4,
        },
        ..TrainConfig::default()
    }
}

/// Adds untagged bumps of gesture `g`, `amplitude` times the size of a tagged one, halfway
/// between the tagged ones (a user's restless movements).
fn with_decoys(mut s: Sequence, g: u8, amplitude: f32) -> Sequence {
    for (t, f) in s.frames.iter_mut().enumerate() {
        let phase = t % 60;
        if let (Some(v), true) = (f.as_mut(), phase < 20) {
            let bump = amplitude * (phase as f32 / 20.0 * std::f32::consts::PI).sin();
            for (k, x) in v.iter_mut().enumerate() {
                if k % 12 == g as usize {
                    *x += 2.0 * bump;
                }
            }
        }
    }
    s
}

fn synthetic_model() -> (Model, Vec<Sequence>) {
    let seqs: Vec<Sequence> = (1..=4)
        .flat_map(|s| (0..3).map(move |g| synthetic(s, g, 1800)))
        .collect();
    let m = model::train_on(&seqs, &[1, 2, 3, 4], &quick_config(), false).unwrap();
    (m, seqs)
}

#[test]
fn model_round_trip_and_refusals() {
    let (m, seqs) = synthetic_model();
    assert_eq!(m.manifest.nets.len(), 14);
    let dir = tmp("model");
    m.save(&dir).unwrap();
    assert!(dir.join("loss.png").exists());
    let back = Model::load(&dir).unwrap();
    for s in &seqs[..3] {
        assert_eq!(back.run(s, false).unwrap(), m.run(s, false).unwrap());
        assert_eq!(back.run(s, true).unwrap(), m.run(s, true).unwrap());
    }
    // the synthetic gestures are learnt
    let (c, _) = back.evaluate(&seqs, false).unwrap();
    let tp: u32 = c.tp.iter().sum();
    let tags: usize = seqs.iter().map(|s| s.tags.len()).sum();
    assert!(tp as usize * 2 > tags, "{tp} of {tags} tags found");

    // every blob's CRC-32 is in the manifest: two swapped blobs, or an int16 blob from
    // another model, are refused naming the file; a version-2 manifest (no checksums) loads,
    // and there the blobs' own roles (GCNN version 2) refuse the swap
    {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("model.json")).unwrap())
                .unwrap();
        assert_eq!(j["version"], 3);
        assert!(j["nets"][0]["f32_crc32"].is_u64(), "{}", j["nets"][0]);
        let swapped = tmp("model-swapped");
        m.save(&swapped).unwrap();
        let (a, b) = (
            swapped.join(&m.manifest.nets[0].f32_file),
            swapped.join(&m.manifest.nets[1].f32_file),
        );
        let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        std::fs::write(&a, &bb).unwrap();
        std::fs::write(&b, &ba).unwrap();
        let e = format!("{:#}", Model::load(&swapped).err().unwrap());
        assert!(
            e.contains(&m.manifest.nets[0].f32_file) && e.contains("CRC-32"),
            "{e}"
        );
        std::fs::write(&a, &ba).unwrap();
        std::fs::write(&b, &bb).unwrap();
        Model::load(&swapped).unwrap();
        // an int16 blob of another model (trained on other subjects)
        let other = model::train_on(&seqs[3..], &[2, 3, 4], &quick_config(), false).unwrap();
        let od = tmp("model-other");
        other.save(&od).unwrap();
        let q = &m.manifest.nets[2].q15_file;
        std::fs::copy(od.join(&other.manifest.nets[2].q15_file), swapped.join(q)).unwrap();
        let e = format!("{:#}", Model::load(&swapped).err().unwrap());
        assert!(e.contains(q.as_str()) && e.contains("CRC-32"), "{e}");
        // the same folder as a version-2 manifest: no checksums to check
        let mut j = j.clone();
        j["version"] = serde_json::json!(2);
        for n in j["nets"].as_array_mut().unwrap() {
            n.as_object_mut().unwrap().remove("f32_crc32");
            n.as_object_mut().unwrap().remove("q15_crc32");
        }
        std::fs::write(swapped.join("model.json"), j.to_string()).unwrap();
        Model::load(&swapped).unwrap();
        // without checksums in the manifest, each blob's own role still refuses a swap
        std::fs::write(&a, &bb).unwrap();
        std::fs::write(&b, &ba).unwrap();
        let e = format!("{:#}", Model::load(&swapped).err().unwrap());
        assert!(
            e.contains(&m.manifest.nets[0].f32_file)
                && e.contains("holds the network of")
                && e.contains("model.json puts"),
            "{e}"
        );
        std::fs::remove_dir_all(&swapped).ok();
        std::fs::remove_dir_all(&od).ok();
    }

    // decision settings outside their range are refused, naming the manifest; a manifest
    // without the newer fields (an older model) loads with them off
    let mj = dir.join("model.json");
    let good = std::fs::read_to_string(&mj).unwrap();
    let mut j: serde_json::Value = serde_json::from_str(&good).unwrap();
    j["smoothing"] = serde_json::json!(1.5);
    std::fs::write(&mj, j.to_string()).unwrap();
    let e = format!("{:#}", Model::load(&dir).err().unwrap());
    assert!(e.contains("model.json") && e.contains("smoothing"), "{e}");
    j["smoothing"] = serde_json::json!(0.0);
    j["gesture_refractory_frames"] = serde_json::json!([1, 2, 3]);
    std::fs::write(&mj, j.to_string()).unwrap();
    let e = format!("{:#}", Model::load(&dir).err().unwrap());
    assert!(e.contains("gesture_refractory_frames"), "{e}");
    let o = j.as_object_mut().unwrap();
    o.remove("gesture_refractory_frames");
    o.remove("smoothing");
    o["config"]["label_smoothing"] = serde_json::json!(0.05);
    std::fs::write(&mj, j.to_string()).unwrap();
    assert_eq!(
        Model::load(&dir).unwrap().manifest.config.label_smoothing,
        0.05
    );
    // a model from before label smoothing was trained on hard targets
    j.as_object_mut().unwrap()["config"]
        .as_object_mut()
        .unwrap()
        .remove("label_smoothing");
    // and, from before round 12, on positions in shoulder widths; from before round 15, with
    // every gesture's labels at its action point (so no gesture's delay is shortened)
    for field in ["position_unit", "stroke_shift"] {
        j.as_object_mut().unwrap()["config"]
            .as_object_mut()
            .unwrap()
            .remove(field);
    }
    std::fs::write(&mj, j.to_string()).unwrap();
    let old = Model::load(&dir).unwrap();
    assert_eq!(old.manifest.config.label_smoothing, 0.0);
    assert_eq!(
        old.manifest.config.position_unit,
        PositionUnit::ShoulderWidth
    );
    assert!(old.manifest.config.stroke_shift.is_empty());
    assert_eq!(
        old.manifest.decider().unwrap().gesture_early_frames,
        [0; 12]
    );
    let mut shift = vec![0; 12];
    shift[10] = 5;
    j["config"]["stroke_shift"] = serde_json::json!(shift);
    std::fs::write(&mj, j.to_string()).unwrap();
    let shifted = Model::load(&dir).unwrap();
    assert_eq!(
        shifted.manifest.decider().unwrap().gesture_early_frames[10],
        5,
        "a shifted gesture's delay is shortened by its shift"
    );
    j.as_object_mut().unwrap()["config"]
        .as_object_mut()
        .unwrap()
        .remove("stroke_shift");
    std::fs::write(&mj, j.to_string()).unwrap();
    // a model trained in arm lengths converts skeleton sequences on the way in, and refuses a
    // sequence without limb lengths (a recording in shoulder widths), naming it
    j["config"]["position_unit"] = serde_json::json!("arm-length");
    std::fs::write(&mj, j.to_string()).unwrap();
    let arm = Model::load(&dir).unwrap();
    assert!(arm.run(&seqs[0], false).is_ok());
    let rec = Sequence {
        body_scale: Vec::new(),
        ..seqs[0].clone()
    };
    let e = format!("{:#}", arm.run(&rec, false).unwrap_err());
    assert!(
        e.contains(&rec.name) && e.contains("shoulder-width") && e.contains("arm-length"),
        "{e}"
    );
    assert_eq!(old.manifest.smoothing, 0.0);
    assert_eq!(
        old.manifest.decider().unwrap().gesture_refractory_frames,
        [0; 12]
    );
    // decision settings out of range, blobs outside the folder and features this build does
    // not have: refused, naming the manifest and the field
    let base: serde_json::Value = serde_json::from_str(&good).unwrap();
    for (field, value, what) in [
        ("thresholds", serde_json::json!(vec![2.0; 12]), "G1 is 2"),
        ("thresholds", serde_json::json!(vec![-1.0; 12]), "G1 is -1"),
        (
            "delay_frames",
            serde_json::json!(1_000_000_000u32),
            "delay_frames 1000000000",
        ),
        (
            "peak_frames",
            serde_json::json!(5),
            "peak picking of 5 frames",
        ),
    ] {
        let mut v = base.clone();
        v[field] = value;
        std::fs::write(&mj, v.to_string()).unwrap();
        let e = format!("{:#}", Model::load(&dir).err().unwrap());
        assert!(e.contains("model.json") && e.contains(what), "{field}: {e}");
    }
    let mut v = base.clone();
    v["gate"]["interleave"] = serde_json::json!(3);
    std::fs::write(&mj, v.to_string()).unwrap();
    let e = format!("{:#}", Model::load(&dir).err().unwrap());
    assert!(e.contains("3 staggered gate copies"), "{e}");
    for outside in ["/etc/passwd", "../../../etc/passwd", "sub/x.gcnn", ".."] {
        let mut v = base.clone();
        v["nets"][0]["f32_file"] = serde_json::json!(outside);
        std::fs::write(&mj, v.to_string()).unwrap();
        let e = format!("{:#}", Model::load(&dir).err().unwrap());
        assert!(
            e.contains("model.json") && e.contains("not a file name inside the model folder"),
            "{outside}: {e}"
        );
    }
    // The blob decoder's own checks, behind a version-2 manifest (no checksums to stop the
    // damaged blobs first).
    let unchecked = |text: &str| {
        let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
        v["version"] = serde_json::json!(2);
        for n in v["nets"].as_array_mut().unwrap() {
            n.as_object_mut().unwrap().remove("f32_crc32");
            n.as_object_mut().unwrap().remove("q15_crc32");
        }
        v.to_string()
    };
    std::fs::write(&mj, unchecked(&good)).unwrap();

    // a blob of another version
    let f = dir.join(&back.manifest.nets[0].f32_file);
    let mut bytes = std::fs::read(&f).unwrap();
    bytes[4] = 9;
    std::fs::write(&f, &bytes).unwrap();
    let e = Model::load(&dir).err().unwrap().to_string();
    assert!(
        e.contains("g01_body.f32.gcnn") && e.contains("version 9"),
        "{e}"
    );
    // a blob of another shape (a thesis-feature network where an all-feature one belongs)
    let thesis = TrainConfig {
        features: gesticam_host::recognition::train::FeatureSet::Thesis,
        ..quick_config()
    };
    let small = model::train_on(&seqs, &[1, 2, 3, 4], &thesis, false).unwrap();
    let dir2 = tmp("small");
    small.save(&dir2).unwrap();
    std::fs::copy(dir2.join("g01_body.f32.gcnn"), &f).unwrap();
    let e = Model::load(&dir).err().unwrap().to_string();
    assert!(
        e.contains("layer 0")
            && e.contains("45x25")
            && e.contains(&format!("{}x25", gesticam_host::recognition::train::I_FULL)),
        "{e}"
    );
    // a truncated int16 blob
    std::fs::copy(dir2.join("g01_body.f32.gcnn"), dir2.join("keep")).unwrap();
    let mj2 = dir2.join("model.json");
    let t2 = std::fs::read_to_string(&mj2).unwrap();
    std::fs::write(&mj2, unchecked(&t2)).unwrap();
    let q = dir2.join("g02_body.q15.gcnn");
    let b = std::fs::read(&q).unwrap();
    std::fs::write(&q, &b[..b.len() - 3]).unwrap();
    let e = Model::load(&dir2).err().unwrap().to_string();
    assert!(
        e.contains("g02_body.q15.gcnn") && e.contains("parameter bytes"),
        "{e}"
    );
    // a manifest of another version
    let mj = dir2.join("model.json");
    let text = std::fs::read_to_string(&mj)
        .unwrap()
        .replace("\"version\":2", "\"version\":7");
    std::fs::write(&mj, text).unwrap();
    let e = Model::load(&dir2).err().unwrap().to_string();
    assert!(e.contains("version 7"), "{e}");
}

#[test]
fn ensembles_average_seeded_sets_and_bad_layouts_are_refused() {
    let seqs: Vec<Sequence> = (1..=4)
        .flat_map(|s| (0..3).map(move |g| synthetic(s, g, 1800)))
        .collect();
    let stride = TrainConfig {
        gate: gesticam_host::recognition::train::fixed_rate(6),
        negatives: 2000,
        ..quick_config()
    };
    let single = model::train_on(&seqs, &[1, 2, 3, 4], &stride, false).unwrap();
    let cfg = TrainConfig {
        ensemble: 2,
        ..stride.clone()
    };
    let m = model::train_on(&seqs, &[1, 2, 3, 4], &cfg, false).unwrap();
    assert_eq!(m.manifest.ensemble, 2);
    assert_eq!(m.manifest.nets.len(), 28);
    assert_eq!(m.manifest.nets[1].f32_file, "g01_body.m1.f32.gcnn");
    // member 0 of each role is the single set's network, member 1 another one
    let (
        gesticam_host::recognition::model::Nets::Full(a),
        gesticam_host::recognition::model::Nets::Full(b),
    ) = (&single.nets, &m.nets)
    else {
        panic!("all-feature models expected");
    };
    assert_eq!(a.f32[0], b.f32[0]);
    assert_eq!(a.f32[13], b.f32[26]);
    assert_ne!(b.f32[0], b.f32[1]);
    // the ensemble still learns the synthetic gestures and survives the round trip
    let (c, _) = m.evaluate(&seqs, false).unwrap();
    let tp: u32 = c.tp.iter().sum();
    let tags: usize = seqs.iter().map(|s| s.tags.len()).sum();
    assert!(tp as usize * 2 > tags, "{tp} of {tags} tags found");
    let dir = tmp("ensemble");
    m.save(&dir).unwrap();
    let back = Model::load(&dir).unwrap();
    for s in &seqs[..3] {
        assert_eq!(back.run(s, false).unwrap(), m.run(s, false).unwrap());
        assert_eq!(back.run(s, true).unwrap(), m.run(s, true).unwrap());
    }
    // bad layouts name the manifest and what is wrong
    let mj = dir.join("model.json");
    let good = std::fs::read_to_string(&mj).unwrap();
    let j: serde_json::Value = serde_json::from_str(&good).unwrap();
    let refused = |v: &serde_json::Value, what: &str| {
        std::fs::write(&mj, v.to_string()).unwrap();
        let e = format!("{:#}", Model::load(&dir).err().unwrap());
        assert!(e.contains("model.json") && e.contains(what), "{e}");
    };
    for (e, what) in [(0, "ensemble 0"), (9, "ensemble 9"), (3, "whole number")] {
        let mut v = j.clone();
        v["ensemble"] = serde_json::json!(e);
        refused(&v, what);
    }
    let mut v = j.clone();
    let nets = v["nets"].as_array_mut().unwrap();
    nets.swap(1, 2);
    refused(&v, "mixes roles");
    let mut v = j.clone();
    v["nets"].as_array_mut().unwrap().truncate(0);
    refused(&v, "whole number");
    // a version 1 manifest (no ensemble field) is a single set
    let sdir = tmp("single-v1");
    single.save(&sdir).unwrap();
    let sj = sdir.join("model.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sj).unwrap()).unwrap();
    v["version"] = serde_json::json!(1);
    v.as_object_mut().unwrap().remove("ensemble");
    std::fs::write(&sj, v.to_string()).unwrap();
    let old = Model::load(&sdir).unwrap();
    assert_eq!(old.manifest.ensemble, 1);
    assert_eq!(
        old.run(&seqs[0], false).unwrap(),
        single.run(&seqs[0], false).unwrap()
    );
}

#[test]
fn tuning_rechooses_decision_settings_on_a_new_user_and_leaves_the_networks() {
    let (m, _) = synthetic_model();
    let dir = tmp("tune-before");
    m.save(&dir).unwrap();
    // a new user who performs gestures 0 and 1 only, with restless half-size movements of
    // the same kind between them, on which the trained thresholds fire
    let user: Vec<Sequence> = (0..2)
        .map(|g| with_decoys(synthetic(5, g, 1800), g, 0.5))
        .collect();
    let mut tuned = Model::load(&dir).unwrap();
    let t = model::tune(&mut tuned, &user, &[5]).unwrap();
    assert!(t.kept && t.chosen > t.before, "{t:?}");
    let (old, new) = (&m.manifest, &tuned.manifest);
    // the decoys are answered by higher thresholds for the user's gestures
    for g in 0..2 {
        assert!(
            new.thresholds[g] > old.thresholds[g],
            "gesture {g}: {} -> {}",
            old.thresholds[g],
            new.thresholds[g]
        );
    }
    assert_eq!(new.tuned_subjects, vec![5]);
    let (c, _) = tuned.evaluate(&user, false).unwrap();
    assert_eq!(
        new.validation_macro_f1,
        gesticam_host::recognition::eval::present_macro_f1(&c)
    );
    assert_eq!(new.validation_macro_f1, t.chosen);
    // the gestures without a tag in the tuning set keep their threshold and refractory period
    for g in 2..12 {
        assert_eq!(new.thresholds[g], old.thresholds[g], "gesture {g}");
        assert_eq!(
            new.gesture_refractory_frames[g], old.gesture_refractory_frames[g],
            "gesture {g}"
        );
    }
    // the networks are byte for byte the trained ones
    let out = tmp("tune-after");
    tuned.save(&out).unwrap();
    for e in &new.nets {
        for f in [&e.f32_file, &e.q15_file] {
            assert_eq!(
                std::fs::read(dir.join(f)).unwrap(),
                std::fs::read(out.join(f)).unwrap(),
                "{f}"
            );
        }
    }
    // a manifest from before `tune` existed loads with no tuned subjects
    let mj = out.join("model.json");
    let mut j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&mj).unwrap()).unwrap();
    j.as_object_mut().unwrap().remove("tuned_subjects");
    std::fs::write(&mj, j.to_string()).unwrap();
    assert!(
        Model::load(&out)
            .unwrap()
            .manifest
            .tuned_subjects
            .is_empty()
    );

    // other search settings (`tune --grids`): one common threshold for the user's gestures;
    // the model's recorded training configuration stays as it was
    let common = old
        .config
        .overlaid("per_gesture_thresholds = false")
        .unwrap();
    let mut c = Model::load(&dir).unwrap();
    let t = model::tune_with(&mut c, &user, &[5], &common).unwrap();
    assert!(t.kept, "{t:?}");
    assert_eq!(c.manifest.thresholds[0], c.manifest.thresholds[1]);
    assert_eq!(c.manifest.thresholds[2..], old.thresholds[2..]);
    assert_eq!(c.manifest.config, old.config);

    // nothing to tune on: clear errors, the model unchanged
    let mut again = Model::load(&dir).unwrap();
    let e = model::tune(&mut again, &[], &[5]).unwrap_err().to_string();
    assert!(e.contains("no sequences"), "{e}");
    let mut untagged = user[0].clone();
    untagged.tags.clear();
    let e = model::tune(&mut again, &[untagged], &[5])
        .unwrap_err()
        .to_string();
    assert!(e.contains("no tags"), "{e}");
    assert_eq!(again.manifest.thresholds, old.thresholds);
    assert!(again.manifest.tuned_subjects.is_empty());
}

#[test]
fn nan_and_gaps_in_features_are_defined() {
    let (m, seqs) = synthetic_model();
    let mut s = seqs[0].clone();
    for t in (0..s.frames.len()).step_by(7) {
        if let Some(f) = s.frames[t].as_mut() {
            f[3] = f32::NAN;
        }
    }
    for t in 100..130 {
        s.frames[t] = None;
    }
    for fixed in [false, true] {
        let ev = m.run(&s, fixed).unwrap();
        assert!(
            ev.iter()
                .all(|(f, _)| *f % 7 != 0 && !(100..130).contains(f)),
            "an event on a NaN or missing frame: {ev:?}"
        );
    }
    // the scores the decider sees: one entry per frame, none on a missing pose
    let sc = m.scores(&s, false).unwrap();
    assert_eq!(sc.len(), s.frames.len());
    assert!(sc[100..130].iter().all(Option::is_none));
    assert!(
        sc.iter()
            .flatten()
            .all(|(g, p, r)| { g.iter().chain([p, r]).all(|x| (0.0..=1.0).contains(x)) })
    );
    // a sequence of NaN only never fires
    let mut all_nan = seqs[0].clone();
    all_nan
        .frames
        .iter_mut()
        .flatten()
        .for_each(|f| f[0] = f32::NAN);
    assert!(m.run(&all_nan, false).unwrap().is_empty());
}

#[test]
fn bad_files_are_refused_with_file_and_line() {
    let dir = tmp("bad");
    let good: String = (0..3)
        .map(|t| {
            let mut r = format!("{}", 1000 + t * 33000);
            for k in 0..80 {
                r.push_str(&format!(" {}", 0.1 + k as f32 * 0.01));
            }
            r + "\n"
        })
        .collect();
    let csv = dir.join("P1_1_1_p03.csv");
    std::fs::write(&csv, format!("{good}123 0.1 0.2 0.3\n")).unwrap();
    let e = dataset::load_msrc12_sequence(&csv, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("P1_1_1_p03.csv:4") && e.contains("truncated"),
        "{e}"
    );
    std::fs::write(&csv, &good).unwrap();
    let tags = dir.join("P1_1_1_p03.tagstream");
    std::fs::write(&tags, "139167732109;G10 Change weapon\n").unwrap();
    let e = dataset::load_msrc12_sequence(&csv, Some(&tags))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("P1_1_1_p03.tagstream:1") && e.contains("header"),
        "{e}"
    );
    std::fs::write(&tags, "XQPCTick;Tag\n").unwrap();
    assert!(dataset::load_msrc12_sequence(&csv, Some(&tags)).is_ok());
    // a recording with a truncated frame line
    let rec = dir.join("r.gcrec");
    std::fs::write(
        &rec,
        "gesticam-recording 1\nsubject 1\nfeatures 9\nf 1 2 3 4 5 6 7 8\n",
    )
    .unwrap();
    let e = dataset::load_dir(&dir, &[1]).unwrap_err().to_string();
    // the folder holds a CSV, so it is read as MSRC-12 (and has no sequence of subject 1); a
    // recordings-only folder reads .gcrec
    assert!(
        e.contains(&dir.display().to_string()) && e.contains("no sequences of subjects [1]"),
        "{e}"
    );
    let d2 = tmp("rec");
    std::fs::copy(&rec, d2.join("r.gcrec")).unwrap();
    let e = dataset::load_dir(&d2, &[1]).unwrap_err().to_string();
    assert!(e.contains("r.gcrec:4") && e.contains("truncated"), "{e}");
}

#[test]
fn roles_are_one_per_gesture_plus_phases() {
    let r = gesticam_host::recognition::train::roles(&TrainConfig::better());
    assert_eq!(r.len(), 14);
    assert_eq!(
        r[0],
        Role::Gesture {
            gesture: 0,
            hand: Hand::Body
        }
    );
    assert_eq!(r[13], Role::Retraction);
}

/// Real data: four subjects for training (two of them for validation), a fifth unseen.
#[test]
fn msrc12_unseen_subject() {
    let Some(dir) = gesticam_host::data::find("msrc12", "recognition").unwrap() else {
        return;
    };
    let seqs = dataset::load_msrc12(&dir, &[1, 2, 3, 4, 5]).unwrap();
    let cfg = TrainConfig {
        ensemble: 1,
        negatives: 6000,
        validation_subjects: 2,
        ..TrainConfig::default()
    };
    let m = model::train_on(&seqs, &[1, 2, 3, 4], &cfg, false).unwrap();
    let test: Vec<Sequence> = seqs.into_iter().filter(|s| s.subject == 5).collect();
    let (c, ns) = m.evaluate(&test, false).unwrap();
    let s = gesticam_host::recognition::eval::scores(&c);
    println!(
        "train p01-p04 (p03-p04 validation), test p05: macro-F1 {:.3}, arms {:.3}, {:.1} µs/frame",
        s.macro_f1,
        s.arms_macro_f1,
        ns / 1e3
    );
    assert!(s.macro_f1 > 0.3, "macro-F1 {}", s.macro_f1);
    // instance accuracy: every tag counted once, far above chance (1 in 12)
    let tags: usize = test.iter().map(|q| q.tags.len()).sum();
    assert_eq!(c.instances as usize, tags);
    assert!(
        s.instance_accuracy > 0.4 && s.instance_accuracy_peak > 0.4,
        "instance accuracy {} (mean) {} (peak)",
        s.instance_accuracy,
        s.instance_accuracy_peak
    );
    let (cq, _) = m.evaluate(&test, true).unwrap();
    let sq = gesticam_host::recognition::eval::scores(&cq);
    assert!(
        (sq.macro_f1 - s.macro_f1).abs() < 0.1,
        "int16 {} vs f32 {}",
        sq.macro_f1,
        s.macro_f1
    );
}

#[test]
fn cv_pools_the_folds_and_reports_their_counts() {
    use gesticam_host::recognition::cv::cv_rows;
    use gesticam_host::recognition::train::presets;
    let dir = tmp("cv");
    let rec = dir.join("rec");
    std::fs::create_dir_all(&rec).unwrap();
    let mut tags = [0u32; 12];
    for s in 1..=3 {
        for g in 0..3u8 {
            let seq = synthetic(s, g, 1800);
            tags[g as usize] += seq.tags.len() as u32;
            let text = gesticam_host::recognition::recording::to_text(&seq, FULL);
            std::fs::write(rec.join(format!("syn_{g}_p{s:02}.gcrec")), text).unwrap();
        }
    }
    let cfg = dir.join("quick.toml");
    std::fs::write(
        &cfg,
        "name = \"quick\"\nposition_unit = \"shoulder-width\"\nensemble = 1\nnegatives = 2000\n\
         validation_subjects = 1\n[optimizer]\nkind = \"adam\"\nlr = 0.005\nbatch = 16\n\
         max_epochs = 20\npatience = 4\nweight_decay = 0.0001\n",
    )
    .unwrap();
    let quick = presets::named_or_file(&cfg.display().to_string()).unwrap();
    let rows = cv_rows(&rec, &[1, 2, 3], 1, std::slice::from_ref(&quick)).unwrap();
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    assert_eq!(r.config, "quick");
    // three folds of one test subject each, every figure per fold
    assert_eq!(r.fold_macro_f1.len(), 3);
    assert_eq!(r.fold_arms_macro_f1.len(), 3);
    assert_eq!(r.train_seconds_per_fold.len(), 3);
    // the pooled counts hold every tag of every fold once, and agree with the other figures
    assert_eq!(r.per_gesture.len(), 12);
    for (g, &t) in tags.iter().enumerate() {
        let p = &r.per_gesture[g];
        assert_eq!(p.tags, t, "G{}", g + 1);
        assert!(p.matched <= p.tags.min(p.events), "G{}", g + 1);
        assert_eq!(p.f1, r.per_gesture_f1[g]);
        assert_eq!(p.stray, r.per_gesture_stray[g]);
        assert_eq!(r.confusion[g].len(), 13);
        assert_eq!(
            r.confusion[g].iter().sum::<u32>(),
            tags[g],
            "G{} confusion row",
            g + 1
        );
    }
    // the synthetic gestures are learnt on two subjects and found on the third
    let matched: u32 = r.per_gesture.iter().map(|p| p.matched).sum();
    assert!(matched * 2 > tags.iter().sum::<u32>(), "{matched} matched");
    // bad input is refused by name
    let e = format!("{:#}", cv_rows(&rec, &[1, 2, 3], 3, &[quick]).unwrap_err());
    assert!(
        e.contains("3 subjects in folds of 3") && e.contains("--fold-size"),
        "{e}"
    );
    let e = format!(
        "{:#}",
        presets::named_or_file("no-such-config").unwrap_err()
    );
    assert!(
        e.contains("\"no-such-config\"") && e.contains("better"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_stereo_pipeline_refuses_a_model_of_skeleton_features() {
    let (m, _) = synthetic_model();
    let e = m.with_camera_recognizer(|_| ()).err().unwrap().to_string();
    assert!(
        e.contains("which no camera gives") && e.contains("--features camera"),
        "{e}"
    );
    let dir = tmp("skeleton-for-run");
    m.save(&dir).unwrap();
    let e = format!(
        "{:#}",
        gesticam_host::run_cmd::camera_model(&dir).err().unwrap()
    );
    assert!(
        e.starts_with(&dir.display().to_string()) && e.contains("which no camera gives"),
        "{e}"
    );
}

#[test]
fn saving_replaces_a_model_whole_or_not_at_all() {
    let (m, seqs) = synthetic_model();
    let dir = tmp("atomic").join("model");
    m.save(&dir).unwrap();
    let before = Model::load(&dir).unwrap().run(&seqs[0], false).unwrap();
    let manifest = std::fs::read(dir.join("model.json")).unwrap();
    // a save that cannot finish (its working folder cannot be made) leaves the model as it was
    let blocker = dir.with_file_name("model.writing");
    std::fs::write(&blocker, b"not a folder").unwrap();
    let e = format!("{:#}", m.save(&dir).err().unwrap());
    assert!(e.contains("model.writing"), "{e}");
    assert_eq!(std::fs::read(dir.join("model.json")).unwrap(), manifest);
    assert_eq!(
        Model::load(&dir).unwrap().run(&seqs[0], false).unwrap(),
        before
    );
    std::fs::remove_file(&blocker).unwrap();
    // a folder of something else is refused and left alone
    let other = tmp("atomic-other");
    std::fs::write(other.join("notes.txt"), b"mine").unwrap();
    let e = m.save(&other).err().unwrap().to_string();
    assert!(e.contains("holds no model"), "{e}");
    assert_eq!(std::fs::read(other.join("notes.txt")).unwrap(), b"mine");
    // replacing a model folder whole: files of the old one do not survive beside the new one
    std::fs::write(dir.join("g99_body.f32.gcnn"), b"stale").unwrap();
    m.save(&dir).unwrap();
    assert!(!dir.join("g99_body.f32.gcnn").exists());
    assert!(!dir.with_file_name("model.replaced").exists());
    assert_eq!(
        Model::load(&dir).unwrap().run(&seqs[0], false).unwrap(),
        before
    );
}
