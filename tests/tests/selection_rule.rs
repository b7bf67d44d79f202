//! `tools/paired_test.py`, the selection rule the tuning rounds (docs/rounds/) apply to candidate
//! configurations, on made-up `gesticam cv --json` files: a clear gain passes, a gain on one
//! figure only or a screening loss does not, and bad input is refused with status 2. It needs
//! `python3`; without it the test says it was skipped, unless `GESTICAM_REQUIRE_TOOLS=1`
//! (set by `scripts/test`, so CI runs it), when a missing `python3` fails.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("gesticam-rule-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `name-{seed}.json` as `gesticam cv --json` would (the fields the rule reads).
fn cv_files(d: &Path, name: &str, figures: &[(u32, f64, f64)]) {
    for &(seed, macro_f1, arms) in figures {
        let v = serde_json::json!([{
            "config": format!("{name}-{seed}"),
            "macro_f1": macro_f1,
            "arms_macro_f1": arms,
            "micro_f1": macro_f1,
        }]);
        std::fs::write(d.join(format!("{name}-{seed}.json")), v.to_string()).unwrap();
    }
}

/// Runs the script; `None` when there is no `python3` to run it with.
fn rule(d: &Path, cand: &str, seeds: &str) -> Option<(i32, String)> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tools/paired_test.py");
    let out = Command::new("python3")
        .arg(script)
        .arg("--baseline")
        .arg(d.join("base-{seed}.json"))
        .arg("--candidate")
        .arg(d.join(format!("{cand}-{{seed}}.json")))
        .arg("--seeds")
        .arg(seeds)
        .output()
        .ok()?;
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    Some((out.status.code().unwrap_or(-1), text))
}

#[test]
fn the_selection_rule_passes_clear_gains_only() {
    let d = dir();
    cv_files(
        &d,
        "base",
        &[
            (5, 0.75, 0.72),
            (6, 0.74, 0.70),
            (7, 0.75, 0.72),
            (8, 0.745, 0.715),
        ],
    );
    // about +0.02 on both figures, steady from seed to seed: well above 2 SE
    cv_files(
        &d,
        "gain",
        &[
            (5, 0.77, 0.74),
            (6, 0.765, 0.715),
            (7, 0.765, 0.745),
            (8, 0.77, 0.73),
        ],
    );
    // the same macro gain, arms-only up and down
    cv_files(
        &d,
        "mixed",
        &[
            (5, 0.77, 0.73),
            (6, 0.765, 0.69),
            (7, 0.765, 0.74),
            (8, 0.77, 0.705),
        ],
    );
    // a large gain on later seeds, a loss on the screening seed
    cv_files(
        &d,
        "late",
        &[
            (5, 0.745, 0.725),
            (6, 0.78, 0.75),
            (7, 0.79, 0.76),
            (8, 0.78, 0.75),
        ],
    );
    let Some((code, out)) = rule(&d, "gain", "5-8") else {
        assert!(
            std::env::var("GESTICAM_REQUIRE_TOOLS").is_err(),
            "GESTICAM_REQUIRE_TOOLS=1 but there is no python3 to run tools/paired_test.py with"
        );
        eprintln!("skipped: no python3 to run tools/paired_test.py with");
        return;
    };
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("screening (seed 5): passed"), "{out}");
    assert!(out.contains("arms-only: mean difference +0.0188"), "{out}");
    assert!(out.trim_end().ends_with("verdict: yes"), "{out}");
    let (code, out) = rule(&d, "mixed", "5-8").unwrap();
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("macro: mean difference +0.0213 (SE 0.0024, n = 4): above 2 SE"),
        "{out}"
    );
    assert!(
        out.contains("arms-only") && out.contains("not above 2 SE"),
        "{out}"
    );
    assert!(out.trim_end().ends_with("verdict: no"), "{out}");
    let (_, out) = rule(&d, "late", "5-8").unwrap();
    assert!(out.contains("screening (seed 5): failed"), "{out}");
    assert!(out.trim_end().ends_with("verdict: no"), "{out}");
    // a candidate stopped after screening: the missing seeds are named and left out
    std::fs::remove_file(d.join("gain-8.json")).unwrap();
    let (_, out) = rule(&d, "gain", "5-8").unwrap();
    assert!(out.contains("seed 8: no candidate file"), "{out}");
    assert!(out.contains("n = 3"), "{out}");
    // bad input: status 2 and the reason
    let (code, out) = rule(&d, "nothing", "5-8").unwrap();
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("no seed has both files"), "{out}");
    let (code, out) = rule(&d, "gain", "8-5").unwrap();
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("runs backwards"), "{out}");
    std::fs::write(
        d.join("bad-5.json"),
        "[{\"config\": \"x\", \"macro_f1\": 0.7}]",
    )
    .unwrap();
    let (code, out) = rule(&d, "bad", "5").unwrap();
    assert_eq!(code, 2, "{out}");
    assert!(
        out.contains("bad-5.json") && out.contains("arms_macro_f1"),
        "{out}"
    );
    std::fs::write(d.join("trunc-5.json"), "[{\"config\": ").unwrap();
    let (code, out) = rule(&d, "trunc", "5").unwrap();
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("trunc-5.json: not JSON"), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}
