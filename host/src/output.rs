//! Writing a command's output files without costing the user data: a file is written whole
//! or not at all ([`write_atomic`]: into a sibling that takes its place once complete), and a
//! command refuses outputs that name one of its inputs or each other ([`refuse_clashes`])
//! before it writes anything.

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` whole or not at all: into `<path>.writing`, then renamed over
/// `path`. A failed write leaves an existing `path` as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".writing");
    let tmp = path.with_file_name(name);
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))
}

/// Writes several files all or none: every file goes to its `<path>.writing` sibling first,
/// and only when all are written do they replace their paths. A failed write leaves every
/// existing path as it was.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    let tmp = |p: &Path| {
        let mut name = p.file_name().unwrap_or_default().to_os_string();
        name.push(".writing");
        p.with_file_name(name)
    };
    for (k, (p, bytes)) in files.iter().enumerate() {
        if let Err(e) = std::fs::write(tmp(p), bytes) {
            for (q, _) in &files[..=k] {
                let _ = std::fs::remove_file(tmp(q));
            }
            return Err(e)
                .with_context(|| format!("cannot write {} (no output was changed)", p.display()));
        }
    }
    for (p, _) in files {
        std::fs::rename(tmp(p), p).with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(())
}

/// The path as the file system resolves it (its folder canonicalised when the file does not
/// exist yet), for comparing two names of one file.
fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = p.canonicalize() {
        return c;
    }
    let parent = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match (parent.canonicalize(), p.file_name()) {
        (Ok(d), Some(f)) => d.join(f),
        _ => p.to_path_buf(),
    }
}

/// Refuses a command whose outputs name one of its inputs, or one file twice: `(flag, path)`
/// pairs, e.g. `("--out", out)`. Nothing is written when it refuses.
pub fn refuse_clashes(outputs: &[(&str, &Path)], inputs: &[(&str, &Path)]) -> Result<()> {
    for (i, (flag, out)) in outputs.iter().enumerate() {
        let r = resolved(out);
        for (other, inp) in inputs {
            if resolved(inp) == r {
                bail!(
                    "{flag} {} is the input {other}: writing it would destroy the input",
                    out.display()
                );
            }
        }
        for (other, o) in &outputs[..i] {
            if resolved(o) == r {
                bail!(
                    "{other} and {flag} both name {}: give each output its own file",
                    out.display()
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gesticam-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn an_output_naming_an_input_or_another_output_is_refused() {
        let d = tmp("clash");
        let table = d.join("t.txt");
        std::fs::write(&table, b"rows").unwrap();
        // the same file by another name
        let again = d.join(".").join("t.txt");
        let e = refuse_clashes(&[("--out", &again)], &[("--table", &table)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--out") && e.contains("--table"), "{e}");
        let (a, b) = (d.join("e.csv"), d.join("e.csv"));
        let e = refuse_clashes(&[("--events", &a), ("--scores", &b)], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--events and --scores"), "{e}");
        refuse_clashes(&[("--out", &d.join("m.bin"))], &[("--table", &table)]).unwrap();
        assert_eq!(std::fs::read(&table).unwrap(), b"rows");
    }

    #[test]
    fn several_files_are_written_all_or_none() {
        let d = tmp("all");
        let (a, b) = (d.join("rig.toml"), d.join("rig.bin"));
        write_all_atomic(&[(&a, b"old a"), (&b, b"old b")]).unwrap();
        // the second cannot be written: the first is not replaced either
        std::fs::create_dir_all(d.join("rig.bin.writing")).unwrap();
        let e = format!(
            "{:#}",
            write_all_atomic(&[(&a, b"new a"), (&b, b"new b")]).unwrap_err()
        );
        assert!(
            e.contains("rig.bin") && e.contains("no output was changed"),
            "{e}"
        );
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        assert_eq!(std::fs::read(&b).unwrap(), b"old b");
        assert!(!d.join("rig.toml.writing").exists());
    }

    #[test]
    fn a_failed_write_leaves_the_old_file() {
        let d = tmp("atomic");
        let p = d.join("skin.bin");
        write_atomic(&p, b"old").unwrap();
        // the sibling cannot be written: a folder stands in its place
        std::fs::create_dir_all(d.join("skin.bin.writing")).unwrap();
        assert!(write_atomic(&p, b"new").is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        std::fs::remove_dir_all(d.join("skin.bin.writing")).unwrap();
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert!(!d.join("skin.bin.writing").exists());
    }
}
