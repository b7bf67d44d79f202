//! Locating the shared data sets.
//!
//! Tests and commands find real data through the `GESTICAM_DATA` environment variable, by
//! default `../shared/data` beside the checkout. A test whose data is missing prints that it was
//! skipped and why — unless `GESTICAM_REQUIRE_DATA=1` (set by `.ci/run`), when a missing file is
//! a failure.

use std::path::{Path, PathBuf};

/// The data root: `$GESTICAM_DATA`, else `<workspace>/../shared/data`.
pub fn data_root() -> PathBuf {
    match std::env::var_os("GESTICAM_DATA") {
        Some(p) => PathBuf::from(p),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"),
    }
}

/// True when `GESTICAM_REQUIRE_DATA=1`.
pub fn data_required() -> bool {
    std::env::var("GESTICAM_REQUIRE_DATA").is_ok_and(|v| v == "1")
}

/// The path of `rel` under the data root when it exists. When it does not, prints a skip line
/// naming the path and returns `None` — or returns an error when data is required.
pub fn find(rel: &str, who: &str) -> Result<Option<PathBuf>, String> {
    let p = data_root().join(rel);
    if p.exists() {
        return Ok(Some(p));
    }
    let msg = format!(
        "{who}: data {} not found (set GESTICAM_DATA to the shared data folder)",
        p.display()
    );
    if data_required() {
        Err(format!(
            "{msg}; GESTICAM_REQUIRE_DATA=1, so this is a failure"
        ))
    } else {
        eprintln!("skipped: {msg}");
        Ok(None)
    }
}
