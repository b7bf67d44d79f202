//! The shared vectors: fresh (the committed file is what the generator makes now), identical on
//! the host, and a corrupted vector is caught — by the host run and by the emulated board.

use gesticam_firmware_sim::{ClockUnit, EXIT_BAD_FILE, EXIT_IDENTICAL, EXIT_MISMATCH, run};
use std::path::PathBuf;
use std::process::Command;

fn committed() -> Vec<u8> {
    std::fs::read(gesticam_tests::vectors_dir().join("core.gcv")).unwrap()
}

fn corrupted() -> Vec<u8> {
    let mut v = committed();
    let last = v.len() - 1; // the last byte of the last expected output
    v[last] ^= 0x01;
    v
}

fn host_run(bytes: &[u8]) -> (u32, String) {
    let mut scratch = vec![0u8; 1 << 20];
    let mut buffers = gesticam_host::vectors::WorkBuffers::default();
    let mut work = buffers.work();
    let mut text = String::new();
    let code = run(
        bytes,
        &mut scratch,
        &mut work,
        || 0,
        ClockUnit::Nanos,
        |a| {
            text.push_str(&a.to_string());
            text.push('\n');
        },
    );
    (code, text)
}

#[test]
fn committed_vectors_are_fresh() {
    let now = gesticam_host::vectors::generate().unwrap();
    assert!(
        now == committed(),
        "tests/vectors/core.gcv is stale: run `cargo run -p gesticam-host -- vectors generate`"
    );
}

#[test]
fn host_run_is_identical_and_catches_corruption() {
    let (code, text) = host_run(&committed());
    assert_eq!(code, EXIT_IDENTICAL, "{text}");
    assert!(
        text.lines().filter(|l| l.contains(" identical ")).count() >= 10,
        "{text}"
    );
    let (code, text) = host_run(&corrupted());
    assert_eq!(code, EXIT_MISMATCH, "{text}");
    assert!(text.contains("MISMATCH"), "{text}");
    let c = committed();
    assert_eq!(host_run(&c[..c.len() / 2]).0, EXIT_BAD_FILE);
}

fn firmware_elf() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| gesticam_tests::workspace_root().join("target"));
    target.join("thumbv7em-none-eabihf/release/gesticam-firmware-sim")
}

/// Boots the board firmware on QEMU with a vector file; `None` when the firmware or QEMU is
/// missing (a failure under `GESTICAM_REQUIRE_QEMU=1`, which `.ci/run` sets after building it).
fn qemu_run(vectors: &std::path::Path) -> Option<(i32, String)> {
    let elf = firmware_elf();
    let have_qemu = Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok();
    if !elf.exists() || !have_qemu {
        let why = format!(
            "firmware {} built: {}, qemu-system-arm: {have_qemu} (build it with \
             `cargo build --release -p gesticam-firmware-sim --target thumbv7em-none-eabihf`)",
            elf.display(),
            elf.exists()
        );
        assert!(
            std::env::var("GESTICAM_REQUIRE_QEMU").is_err(),
            "required: {why}"
        );
        eprintln!("skipped: {why}");
        return None;
    }
    let out = Command::new(gesticam_tests::workspace_root().join("firmware-sim/qemu-run.sh"))
        .arg(&elf)
        .env("GESTICAM_VECTORS", vectors)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    Some((out.status.code().unwrap_or(-1), text))
}

#[test]
fn emulated_board_is_identical_and_exits_nonzero_on_a_corrupted_vector() {
    let good = gesticam_tests::vectors_dir().join("core.gcv");
    let Some((code, text)) = qemu_run(&good) else {
        return;
    };
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("all ") && text.contains("instructions"),
        "{text}"
    );
    let dir = std::env::temp_dir().join(format!("gesticam-vec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("corrupted.gcv");
    std::fs::write(&bad, corrupted()).unwrap();
    let (code, text) = qemu_run(&bad).unwrap();
    assert_eq!(code, EXIT_MISMATCH as i32, "{text}");
    assert!(text.contains("MISMATCH"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}
