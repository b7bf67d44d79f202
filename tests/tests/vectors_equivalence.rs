//! The shared vectors: fresh (the committed file is what the generator makes now), identical on
//! the host and on the emulated board — every group line parsed, every group present — and
//! damage caught: a changed expected output in any group is a mismatch of that group (on the
//! host and on the board), and a damaged file (flipped bits, trailing bytes, a doubled or cut
//! file) is refused before anything runs. A streamed sequence (the whole pipeline with the
//! whole bundled model) is identical on the board, and a changed record or a cut file is
//! caught there.

use gesticam_core::vectors::{Group, VectorFile};
use gesticam_firmware_sim::{ClockUnit, EXIT_BAD_FILE, EXIT_IDENTICAL, EXIT_MISMATCH, run};
use gesticam_tests::{GroupLine, group_lines, vector_file};
use rand_core::{Rng, SeedableRng};
use std::path::PathBuf;
use std::process::Command;

fn committed() -> Vec<u8> {
    std::fs::read(gesticam_tests::vectors_dir().join("core.gcv")).unwrap()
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

/// Asserts that every group of `Group::ALL` has one line, identical with no errors, and that
/// the summary counts every record.
fn assert_all_identical(text: &str, records: u32) {
    let lines = group_lines(text);
    let names: Vec<&str> = lines.iter().map(|l| l.name.as_str()).collect();
    let all: Vec<&str> = Group::ALL.iter().map(|g| g.name()).collect();
    assert_eq!(names, all, "one line per group, in order:\n{text}");
    for l in &lines {
        assert_eq!(
            (l.verdict.as_str(), l.identical, l.errors),
            ("identical", l.vectors, 0),
            "{l:?}\n{text}"
        );
    }
    assert_eq!(lines.iter().map(|l| l.vectors).sum::<u32>(), records);
    assert!(
        text.contains(&format!("all {records} vectors identical")),
        "{text}"
    );
}

/// Per group, a file of that group's committed records with the middle byte of the first
/// record's expected output flipped (and the checksum made right again, so the file is whole
/// and only the output is wrong).
fn corrupted_per_group() -> Vec<(Group, Vec<u8>)> {
    let bytes = committed();
    let f = VectorFile::parse_exact(&bytes).unwrap();
    Group::ALL
        .iter()
        .map(|&g| {
            let recs: Vec<_> = f.records().filter(|r| r.group == g.id()).collect();
            assert!(!recs.is_empty(), "no vector of group {}", g.name());
            let mut first = recs[0].expected.to_vec();
            let mid = first.len() / 2;
            first[mid] ^= 0x10;
            let mut list: Vec<(u16, &[u8], &[u8])> = vec![(g.id(), recs[0].input, &first[..])];
            list.extend(recs[1..].iter().map(|r| (r.group, r.input, r.expected)));
            (g, vector_file(&list))
        })
        .collect()
}

/// The one group line of a single-group run, which must be a mismatch of exactly one vector.
fn assert_one_mismatch(g: Group, text: &str) {
    let lines = group_lines(text);
    assert_eq!(lines.len(), 1, "{text}");
    let GroupLine {
        name,
        verdict,
        vectors,
        identical,
        ..
    } = &lines[0];
    assert_eq!(
        (name.as_str(), verdict.as_str(), *identical),
        (g.name(), "MISMATCH", vectors - 1),
        "{text}"
    );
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
fn host_run_is_identical_in_every_group() {
    let bytes = committed();
    let records = VectorFile::parse_exact(&bytes).unwrap().len();
    let (code, text) = host_run(&bytes);
    assert_eq!(code, EXIT_IDENTICAL, "{text}");
    assert_all_identical(&text, records);
}

#[test]
fn host_run_catches_a_changed_output_in_every_group() {
    for (g, file) in corrupted_per_group() {
        let (code, text) = host_run(&file);
        assert_eq!(code, EXIT_MISMATCH, "{}: {text}", g.name());
        assert_one_mismatch(g, &text);
    }
}

#[test]
fn a_damaged_file_is_refused_before_anything_runs() {
    let c = committed();
    // 20 random single-bit flips anywhere in the file: each one is refused (checksum, magic,
    // version or lengths), never computed
    let mut rng = rand_pcg::Pcg32::seed_from_u64(25);
    for _ in 0..20 {
        let mut v = c.clone();
        let bit = (rng.next_u64() % (8 * v.len() as u64)) as usize;
        v[bit / 8] ^= 1 << (bit % 8);
        let (code, text) = host_run(&v);
        assert_eq!(code, EXIT_BAD_FILE, "bit {bit}: {text}");
        assert!(text.contains("vector file rejected"), "{text}");
    }
    let (code, text) = host_run(&[c.as_slice(), b"x"].concat());
    assert_eq!(code, EXIT_BAD_FILE, "{text}");
    assert!(text.contains("1 bytes after the end"), "{text}");
    let (code, text) = host_run(&[c.as_slice(), c.as_slice()].concat());
    assert_eq!(code, EXIT_BAD_FILE, "{text}");
    assert!(
        text.contains(&format!("{} bytes after the end", c.len())),
        "{text}"
    );
    assert_eq!(host_run(&c[..c.len() / 2]).0, EXIT_BAD_FILE);
    assert_eq!(host_run(&[]).0, EXIT_BAD_FILE);
}

fn firmware_elf() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| gesticam_tests::workspace_root().join("target"));
    target.join("thumbv7em-none-eabihf/release/gesticam-firmware-sim")
}

/// The board firmware, when it and QEMU are there; `None` when either is missing (a failure
/// under `GESTICAM_REQUIRE_QEMU=1`, which `.ci/run` sets after building it).
fn board() -> Option<PathBuf> {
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
    Some(elf)
}

/// Boots the board firmware on QEMU with the runner's environment variable `var` naming
/// `file` (`GESTICAM_VECTORS`, `GESTICAM_SEQUENCE`): exit code and output, or `None` without
/// the board ([`board`]).
fn qemu_with(var: &str, file: &std::path::Path) -> Option<(i32, String)> {
    let elf = board()?;
    let out = Command::new(gesticam_tests::workspace_root().join("firmware-sim/qemu-run.sh"))
        .arg(&elf)
        .env(var, file)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    Some((out.status.code().unwrap_or(-1), text))
}

/// Boots the board firmware on QEMU with a vector file.
fn qemu_run(vectors: &std::path::Path) -> Option<(i32, String)> {
    qemu_with("GESTICAM_VECTORS", vectors)
}

#[test]
fn emulated_board_is_identical_and_catches_damage_in_every_group() {
    let good = gesticam_tests::vectors_dir().join("core.gcv");
    let Some((code, text)) = qemu_run(&good) else {
        return;
    };
    assert_eq!(code, 0, "{text}");
    let records = VectorFile::parse_exact(&committed()).unwrap().len();
    assert_all_identical(&text, records);
    assert!(text.contains("instructions"), "{text}");
    let dir = std::env::temp_dir().join(format!("gesticam-vec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (g, file) in corrupted_per_group() {
        let p = dir.join(format!("{}.gcv", g.name()));
        std::fs::write(&p, file).unwrap();
        let (code, text) = qemu_run(&p).unwrap();
        assert_eq!(code, EXIT_MISMATCH as i32, "{}: {text}", g.name());
        assert_one_mismatch(g, &text);
    }
    // a flipped bit and a trailing byte: refused by the board's checksum and length checks
    let mut flipped = committed();
    flipped[1000] ^= 0x04;
    let p = dir.join("flipped.gcv");
    std::fs::write(&p, flipped).unwrap();
    let (code, text) = qemu_run(&p).unwrap();
    assert_eq!(code, EXIT_BAD_FILE as i32, "{text}");
    assert!(text.contains("damaged"), "{text}");
    let p = dir.join("trailing.gcv");
    std::fs::write(&p, [committed().as_slice(), b"x"].concat()).unwrap();
    let (code, text) = qemu_run(&p).unwrap();
    assert_eq!(code, EXIT_BAD_FILE as i32, "{text}");
    assert!(text.contains("bytes after the end"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Boots the board firmware on QEMU streaming the `.gcs` sequence at `file`.
fn qemu_sequence(file: &std::path::Path) -> Option<(i32, String)> {
    qemu_with("GESTICAM_SEQUENCE", file)
}

#[test]
fn emulated_board_streams_a_sequence_with_the_whole_model_and_catches_damage() {
    let (file, written, frame_bytes) =
        gesticam_host::vectors::sequence::tracker_scene_sequence().unwrap();
    let dir = std::env::temp_dir().join(format!("gesticam-seq-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("scene.gcs");
    std::fs::write(&good, &file).unwrap();
    let Some((code, text)) = qemu_sequence(&good) else {
        return;
    };
    assert_eq!(code, EXIT_IDENTICAL as i32, "{text}");
    let want = format!(
        "identical frames 14 identical 14 status identical events {} instructions",
        written.events.len()
    );
    assert!(text.contains(&want), "{want}\n{text}");
    // frame 3's stored record changed: the board names that frame
    let at = gesticam_host::vectors::sequence::record_offset(&file, frame_bytes, 3).unwrap();
    let mut changed = file.clone();
    changed[at] ^= 0x10;
    let p = dir.join("changed.gcs");
    std::fs::write(&p, changed).unwrap();
    let (code, text) = qemu_sequence(&p).unwrap();
    assert_eq!(code, EXIT_MISMATCH as i32, "{text}");
    assert!(
        text.contains("identical 13 ") && text.contains("first differing frame: 3"),
        "{text}"
    );
    // cut inside a frame: refused as truncated
    let p = dir.join("cut.gcs");
    std::fs::write(&p, &file[..file.len() / 2]).unwrap();
    let (code, text) = qemu_sequence(&p).unwrap();
    assert_eq!(code, EXIT_BAD_FILE as i32, "{text}");
    assert!(
        text.contains("sequence rejected: vector file or input truncated"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
