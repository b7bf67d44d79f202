//! The arm model on real skeletons: every frame of every MSRC-12 sequence, both arms, in the
//! torso frame, with that frame's own limb lengths — IK (from the wrist and the observed swivel
//! angle) then FK must reproduce elbow and wrist: median below 0.1 mm, no frame above 1 mm.

use gesticam_core::kinematics::{self, ArmLengths, IkError};
use gesticam_host::recognition::msrc12;
use gesticam_host::recognition::torso::{Side, arm_in_torso};

#[test]
fn ik_then_fk_reproduces_msrc12_arms() {
    let Some(dir) = gesticam_host::data::find("msrc12", "msrc12_kinematics").unwrap() else {
        return;
    };
    let seqs = msrc12::list_sequences(&dir).unwrap().sequences;
    let mut errors: Vec<f32> = Vec::new();
    let (mut frames, mut gaps, mut degenerate_torso) = (0usize, 0usize, 0usize);
    let mut unreachable: std::collections::BTreeMap<String, usize> = Default::default();
    for (csv, _) in &seqs {
        for f in msrc12::load_csv(csv).unwrap() {
            frames += 1;
            let Some(s) = f.skeleton else {
                gaps += 1;
                continue;
            };
            for side in [Side::Left, Side::Right] {
                let Some(arm) = arm_in_torso(&s, side) else {
                    degenerate_torso += 1;
                    continue;
                };
                let l = ArmLengths {
                    upper_mm: arm.elbow_mm.norm(),
                    fore_mm: arm.wrist_mm.sub(arm.elbow_mm).norm(),
                };
                let res = kinematics::swivel_angle(arm.elbow_mm, arm.wrist_mm)
                    .and_then(|phi| kinematics::inverse(&l, arm.wrist_mm, phi));
                match res {
                    Ok(a) => {
                        let p = kinematics::forward(&l, &a);
                        let e = p.elbow_mm.sub(arm.elbow_mm).norm();
                        let w = p.wrist_mm.sub(arm.wrist_mm).norm();
                        errors.push(e.max(w));
                    }
                    Err(e) => {
                        let why = match e {
                            IkError::NonPositiveLength => "a limb of zero length (joints coincide)",
                            IkError::TooClose { .. } => "wrist at the shoulder",
                            IkError::TooFar { .. } => "beyond reach (rounding)",
                            _ => "other",
                        };
                        *unreachable.entry(why.to_string()).or_default() += 1;
                    }
                }
            }
        }
    }
    errors.sort_by(f32::total_cmp);
    let median = errors[errors.len() / 2];
    let p99 = errors[errors.len() * 99 / 100];
    let worst = *errors.last().unwrap();
    println!(
        "{} sequences, {frames} frames ({gaps} without skeleton), {} arms solved; \
         error (max of elbow, wrist): median {median:.2e} mm, p99 {p99:.2e} mm, worst {worst:.2e} mm; \
         degenerate torso {degenerate_torso}; unreachable {unreachable:?}",
        seqs.len(),
        errors.len()
    );
    assert!(errors.len() > 100_000, "too few arms: {}", errors.len());
    assert!(median < 0.1, "median {median} mm");
    assert!(worst < 1.0, "worst {worst} mm");
}
