//! Progress bars: what is done, the rate and the time left, drawn on stderr by indicatif,
//! which draws nothing when stderr is not a terminal; `--quiet` turns them off. Lines
//! printed while a bar is up go through [`ProgressBar::suspend`], so the bar is redrawn
//! below them.

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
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

    /// A bar of `len` steps counted in `unit`s, with the rate and the time left. The bar
    /// is redrawn at most 20 times a second, whatever the rate of updates.
    pub(crate) fn bar(self, len: u64, unit: &str) -> Result<ProgressBar> {
        if self.quiet {
            return Ok(ProgressBar::hidden());
        }
        let style = ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:30}}] {{human_pos}}/{{human_len}} {unit} ({{per_sec}}, {{eta}} left)"
        ))?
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
            "{{msg}} [{{bar:30}}] {{pos}}/{{len}} {unit} ({{elapsed}}, {{eta}} left)"
        ))?
        .progress_chars("=> ");
        let bar = ProgressBar::new(len).with_style(style);
        bar.enable_steady_tick(Duration::from_secs(1));
        Ok(bar)
    }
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
