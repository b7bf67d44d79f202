//! What a loader leaves out or reads other than as it stands — a duplicate sequence, a
//! sequence without its tags, a file named like no data set — said once, naming the file.
//!
//! By default a note is a warning on standard error and the command goes on; with the global
//! `--strict` flag ([`set_strict`]) the first note is an error instead. Every loader that can
//! leave something out reports what it read and what it skipped through [`Tally`], so the
//! command's summary carries the counts.

use anyhow::{Result, bail};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static STRICT: AtomicBool = AtomicBool::new(false);
static WARNED: AtomicUsize = AtomicUsize::new(0);

/// Makes every later [`note`] an error (`gesticam --strict`).
pub fn set_strict(strict: bool) {
    STRICT.store(strict, Ordering::Relaxed);
}

/// Whether notes are errors.
pub fn strict() -> bool {
    STRICT.load(Ordering::Relaxed)
}

/// Says `what` (which names the file): a warning on standard error, or with `--strict` an
/// error.
pub fn note(what: impl std::fmt::Display) -> Result<()> {
    if strict() {
        bail!("{what} (--strict makes this an error)");
    }
    WARNED.fetch_add(1, Ordering::Relaxed);
    eprintln!("warning: {what}");
    Ok(())
}

/// Warnings said so far by this process.
pub fn warned() -> usize {
    WARNED.load(Ordering::Relaxed)
}

/// Counts of what one loader read and what it skipped, by reason, for the command's summary.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// What was read (sequences, images, …).
    pub read: usize,
    /// `(reason, count)` of what was left out, in the order first seen.
    pub skipped: Vec<(String, usize)>,
}

impl Tally {
    /// Counts one item left out for `reason`.
    pub fn skip(&mut self, reason: &str) {
        match self.skipped.iter_mut().find(|(r, _)| r == reason) {
            Some((_, n)) => *n += 1,
            None => self.skipped.push((reason.to_string(), 1)),
        }
    }

    /// Items left out, all reasons.
    pub fn skipped_total(&self) -> usize {
        self.skipped.iter().map(|(_, n)| n).sum()
    }

    /// One line: `read 12 sequences; skipped 2 (1 duplicate, 1 not named _pNN)`.
    pub fn summary(&self, what: &str) -> String {
        let mut s = format!("read {} {what}", self.read);
        if self.skipped.is_empty() {
            s.push_str("; skipped none");
        } else {
            let parts: Vec<String> = self
                .skipped
                .iter()
                .map(|(r, n)| format!("{n} {r}"))
                .collect();
            s.push_str(&format!(
                "; skipped {} ({})",
                self.skipped_total(),
                parts.join(", ")
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tally_counts_by_reason_in_first_seen_order() {
        let mut t = Tally {
            read: 3,
            ..Default::default()
        };
        assert_eq!(t.summary("sequences"), "read 3 sequences; skipped none");
        t.skip("duplicate");
        t.skip("without tags");
        t.skip("duplicate");
        assert_eq!(t.skipped_total(), 3);
        assert_eq!(
            t.summary("sequences"),
            "read 3 sequences; skipped 3 (2 duplicate, 1 without tags)"
        );
    }
}
