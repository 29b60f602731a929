//! Writing results to standard output: a reader that goes away (`| head`) ends the
//! output quietly instead of a panic of `println!`.

use std::io::Write;

/// Writes `text` and a newline to standard output; a closed pipe is not an error.
pub(crate) fn line(text: impl std::fmt::Display) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}
