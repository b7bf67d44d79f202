//! The scene simulator: its truth agrees with the rig it writes (projection, triangulation,
//! joint angles), the same settings render the same bytes, rendered skin follows the skin
//! table, and bad settings are refused with one clear line.

use gesticam_core::body::{BodyFrame, Side};
use gesticam_core::kinematics::angles_from_points;
use gesticam_core::math::Vec3;
use gesticam_host::synth::output::{JOINT_NAMES, TruthFrame};
use gesticam_host::synth::settings::{
    BackgroundSource, DropMode, MotionSource, SceneSettings, Sleeves,
};
use gesticam_host::synth::{BUNDLED_RIG, read_truth, render_scene, scene_rig};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gesticam-synth-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small UCI-format table: skin rows of a few real-looking skin tones, non-skin greys and
/// blues.
fn table(dir: &Path) -> PathBuf {
    let mut t = String::new();
    for (b, g, r) in [
        (120, 150, 200),
        (100, 130, 180),
        (90, 110, 150),
        (140, 170, 220),
    ] {
        for k in 0..20 {
            t.push_str(&format!("{}\t{}\t{}\t1\r\n", b + k, g + k, r + k));
        }
    }
    for k in 0..200u32 {
        t.push_str(&format!(
            "{}\t{}\t{}\t2\r\n",
            40 + k,
            40 + k / 2,
            40 + k / 3
        ));
    }
    let p = dir.join("skin.txt");
    std::fs::write(&p, t).unwrap();
    p
}

fn settings(dir: &Path) -> SceneSettings {
    SceneSettings {
        motion: MotionSource::Generated {
            gestures: vec!["pointing".into(), "hello".into(), "attention".into()],
            count: 3,
        },
        rig: PathBuf::from(BUNDLED_RIG),
        size: [160, 120],
        camera_offset_mm: [0.0; 3],
        camera_rotation_deg: [0.0; 3],
        background: BackgroundSource::Room,
        skin_table: table(dir),
        sleeves: Sleeves::Mixed,
        noise: 2.0,
        drift: 0.03,
        light_steps: Vec::new(),
        exposure_right: 0.95,
        seed: 3,
        drop: vec![[40, 5]],
        drop_mode: DropMode::Repeat,
        rig_error_deg: 0.0,
        sync_offset_frames: 0,
        max_frames: 120,
        lead_in_frames: 10,
    }
}

fn joint(t: &TruthFrame, name: &str) -> Option<Vec3> {
    t.joints_mm
        .as_ref()
        .and_then(|j| j.get(name))
        .map(|p| Vec3::from_array(*p))
}

#[test]
fn truth_agrees_with_the_written_rig_and_renders_deterministically() {
    let dir = tmp("consistency");
    let s = settings(&dir);
    let out = dir.join("a");
    let sum = render_scene(&s, &out, None, false).unwrap();
    assert_eq!(sum.sequences, 3);
    let rig = scene_rig(&out).unwrap();
    let (mut checked, mut angles) = (0, 0);
    for name in &sum.names {
        let truth = read_truth(&out, name).unwrap();
        assert_eq!(truth.len(), 120 + 10, "lead-in plus frames");
        assert!(
            truth[..10].iter().all(|t| t.joints_mm.is_none()),
            "the empty room first"
        );
        assert!(truth[40..45].iter().all(|t| t.dropped) && !truth[45].dropped);
        for t in truth.iter().filter(|t| t.joints_mm.is_some()) {
            let px = t.pixels.as_ref().unwrap();
            for j in JOINT_NAMES {
                let p = joint(t, j).unwrap();
                let (l, r) = (px.left[j], px.right[j]);
                let (pl, pr) = (rig.left.project(p).unwrap(), rig.right.project(p).unwrap());
                for (a, b) in [(l, pl), (r, pr)] {
                    assert!(
                        (a[0] - b[0]).abs() < 0.01 && (a[1] - b[1]).abs() < 0.01,
                        "{name} frame {} {j}: {a:?} vs {b:?}",
                        t.frame
                    );
                }
                let (q, _) = rig.triangulate(l, r).unwrap();
                assert!(q.sub(p).norm() < 1.0, "{j}: {q:?} vs {p:?}");
                checked += 1;
            }
            // the angles are the core's IK in the arm frames of the truth yaw
            let yaw = t.yaw_rad.unwrap();
            let f = BodyFrame::new(yaw);
            let sh = |s: &str| joint(t, s).unwrap();
            let want = |side, s: &str, e: &str, w: &str| {
                angles_from_points(f.to_arm(side, sh(s), sh(e)), f.to_arm(side, sh(s), sh(w)))
                    .ok()
                    .map(|a| a.theta_rad)
            };
            let a = t.angles_rad.as_ref().unwrap();
            assert_eq!(
                a.left,
                want(Side::Left, "shoulder_left", "elbow_left", "wrist_left")
            );
            assert_eq!(
                a.right,
                want(Side::Right, "shoulder_right", "elbow_right", "wrist_right")
            );
            assert!(
                (BodyFrame::yaw_of_shoulders(sh("shoulder_left"), sh("shoulder_right")) - yaw)
                    .abs()
                    < 1e-6
            );
            angles += 1;
        }
    }
    assert!(
        checked > 1000 && angles > 100,
        "{checked} joints, {angles} frames"
    );
    // the scene file renders the same bytes again
    let again = dir.join("b");
    let s2 = SceneSettings::load(&out.join("scene.toml")).unwrap();
    assert_eq!(s2, s);
    render_scene(&s2, &again, None, false).unwrap();
    for name in &sum.names {
        for f in ["left.y4m", "right.y4m", "truth.jsonl", "gcrec"] {
            let (a, b) = (
                std::fs::read(out.join(format!("{name}.{f}"))).unwrap(),
                std::fs::read(again.join(format!("{name}.{f}"))).unwrap(),
            );
            assert!(
                a == b,
                "{name}.{f} differs between two renders of one scene"
            );
        }
    }
    // a dropped frame repeats the last delivered one
    let v = std::fs::read(out.join(format!("{}.left.y4m", sum.names[0]))).unwrap();
    let frame = 160 * 120 * 2 + 6;
    let start = v.iter().position(|&b| b == b'\n').unwrap() + 1;
    let at = |k: usize| &v[start + k * frame..start + (k + 1) * frame];
    assert_eq!(at(39), at(42), "frames 40-44 repeat frame 39");
    assert_ne!(at(45), at(39));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_settings_are_refused_with_one_line_naming_the_problem() {
    let dir = tmp("bad");
    let good = settings(&dir);
    let out = dir.join("out");
    let refused = |s: SceneSettings, what: &str| {
        let e = format!("{:#}", render_scene(&s, &out, None, false).unwrap_err());
        assert!(e.contains(what), "{what}: {e}");
        assert!(!e.contains('\n'), "one line: {e}");
    };
    refused(
        SceneSettings {
            motion: MotionSource::Generated {
                gestures: vec!["wave".into()],
                count: 1,
            },
            ..good.clone()
        },
        "unknown motion \"wave\"",
    );
    refused(
        SceneSettings {
            camera_rotation_deg: [80.0, 0.0, 0.0],
            ..good.clone()
        },
        "out of the left camera's view",
    );
    let not_rig = dir.join("not-rig.toml");
    std::fs::write(&not_rig, "name = \"better\"\n").unwrap();
    refused(
        SceneSettings {
            rig: not_rig.clone(),
            ..good.clone()
        },
        "not-rig.toml",
    );
    refused(
        SceneSettings {
            background: BackgroundSource::Image {
                path: dir.join("missing.png"),
                distance_mm: 4000.0,
                width_mm: 6000.0,
            },
            ..good.clone()
        },
        "missing.png",
    );
    let garbage = dir.join("garbage.png");
    std::fs::write(&garbage, b"this is not a PNG").unwrap();
    refused(
        SceneSettings {
            background: BackgroundSource::Image {
                path: garbage,
                distance_mm: 4000.0,
                width_mm: 6000.0,
            },
            ..good.clone()
        },
        "garbage.png",
    );
    let no_skin = dir.join("no-skin.txt");
    std::fs::write(&no_skin, "10\t20\t30\t2\n").unwrap();
    refused(
        SceneSettings {
            skin_table: no_skin,
            ..good.clone()
        },
        "no skin rows",
    );
    refused(
        SceneSettings {
            noise: f32::NAN,
            ..good.clone()
        },
        "noise NaN",
    );
    refused(
        SceneSettings {
            size: [161, 120],
            ..good.clone()
        },
        "size 161x120",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
