//! Progress bars: what is done, the rate and the time left, drawn on stderr by indicatif,
//! which draws nothing when stderr is not a terminal; `--quiet` turns them off. Lines
//! printed while a bar is up go through [`ProgressBar::suspend`], so the bar is redrawn
//! below them.

use anyhow::Result;
use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use std::time::Duration;

/// Whether bars are drawn (on stderr, when it is a terminal) or never (`--quiet`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Progress {
    quiet: bool,
}

impl Progress {
    pub(crate) fn new(quiet: bool) -> Self {
        Self { quiet }
    }

    /// A bar of `len` steps counted in `unit`s, with the rate and the time left, then the
    /// message (cut to the terminal's width). The bar is redrawn at most 20 times a
    /// second, whatever the rate of updates.
    pub(crate) fn bar(self, len: u64, unit: &str) -> Result<ProgressBar> {
        if self.quiet {
            return Ok(ProgressBar::hidden());
        }
        let style = ProgressStyle::with_template(&format!(
            "[{{bar:20}}] {{human_pos}}/{{human_len}} {unit} ({{rate}}, {{eta}} left) {{wide_msg}}"
        ))?
        .with_key("rate", rate)
        .progress_chars("=> ");
        Ok(ProgressBar::new(len).with_style(style))
    }

    /// Like [`Progress::bar`], for a few long steps: the elapsed time instead of the rate,
    /// redrawn every second while a step runs.
    pub(crate) fn steps(self, len: u64, unit: &str) -> Result<ProgressBar> {
        if self.quiet {
            return Ok(ProgressBar::hidden());
        }
        let style = ProgressStyle::with_template(&format!(
            "[{{bar:20}}] {{pos}}/{{len}} {unit} ({{elapsed}}, {{eta}} left) {{wide_msg}}"
        ))?
        .progress_chars("=> ");
        let bar = ProgressBar::new(len).with_style(style);
        bar.enable_steady_tick(Duration::from_secs(1));
        Ok(bar)
    }
}

/// Steps per second, short: `512/s`, `57.7k/s`, `1.23M/s`.
fn rate(state: &ProgressState, out: &mut dyn std::fmt::Write) {
    let r = state.per_sec();
    let _ = match r {
        r if r >= 1e6 => write!(out, "{:.2}M/s", r / 1e6),
        r if r >= 1e3 => write!(out, "{:.1}k/s", r / 1e3),
        r => write!(out, "{r:.0}/s"),
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The templates parse; `--quiet` gives hidden bars.
    #[test]
    fn bars() -> Result<()> {
        for quiet in [false, true] {
            let p = Progress::new(quiet);
            for bar in [p.bar(10, "samples")?, p.steps(3, "runs")?] {
                bar.inc(1);
                bar.finish_and_clear();
                if quiet {
                    assert!(bar.is_hidden());
                }
            }
        }
        Ok(())
    }
}
