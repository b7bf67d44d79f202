//! `gesticam … | head`: when the reader of standard output goes away, the command ends quietly
//! with status 141 (128 + SIGPIPE) instead of printing a panic.

use std::process::{Command, Stdio};

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    // the reader is gone before the command starts, so its first line already meets a
    // broken pipe (no race with how fast it prints)
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_gesticam"))
        .args(["vectors", "check"])
        .current_dir(&root)
        .env("RUST_BACKTRACE", "0")
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "stderr: {err}");
    assert!(!err.contains("panicked"), "stderr: {err}");
}
