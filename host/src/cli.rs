//! What every `gesticam` subcommand shares: how the process ends on a closed pipe, and the
//! parsing of values several flags take.

/// Exit status when the reader of our standard output went away (128 + SIGPIPE, as a shell
/// reports a command ended by a broken pipe).
pub const BROKEN_PIPE_EXIT: i32 = 141;

/// `println!` panics when standard output is a pipe whose reader has gone (`gesticam … |
/// head`). Without `unsafe` the signal cannot be restored, so that one panic ends the program
/// quietly with [`BROKEN_PIPE_EXIT`], as other command-line tools end; every other panic is
/// reported as before.
pub fn quiet_on_broken_pipe() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(BROKEN_PIPE_EXIT);
        }
        report(info)
    }));
}

/// Parses a `WIDTHxHEIGHT` image size given to `flag` (sides 1 to 65535).
pub fn parse_size(flag: &str, s: &str) -> anyhow::Result<[u16; 2]> {
    use anyhow::Context;
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("{flag} {s:?} is not WIDTHxHEIGHT, e.g. 320x240"))?;
    let side = |v: &str, what: &str| -> anyhow::Result<u16> {
        let n: u16 = v
            .trim()
            .parse()
            .with_context(|| format!("{flag} {s:?}: the {what} is not a number 1..=65535"))?;
        if n == 0 {
            anyhow::bail!("{flag} {s:?}: sides must be 1..=65535");
        }
        Ok(n)
    };
    Ok([side(w, "width")?, side(h, "height")?])
}
