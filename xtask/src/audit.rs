//! `cargo xtask controllability-audit`: the audit of `chaplygin_api::audit` over every
//! built-in system (or the given system files), with a Markdown table on stdout, one
//! summary line per system and a progress bar on stderr, and the JSON report with
//! `--json`.

use crate::progress::Progress as Bars;
use anyhow::{Context, Result};
use chaplygin_api::audit::{
    CommandOptions, Progress, System, deficient_rows, reports_by_point, run_with_progress,
};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Rank sweeps over seeded configurations of every built-in system, or of system files.
///
/// Chow's rank condition or the accessibility rank at each sample: the rank, the margin
/// (smallest over largest singular value) and the worst sample. Markdown table on stdout;
/// a progress bar and one line per system on stderr; the JSON report with --json. Every
/// number is reproducible from the seed and the sample index alone, whatever the threads
/// and shards.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// System files or built-in system requests (docs/lie.md, "System files") to audit
    /// instead of every built-in system on every built-in surface.
    #[arg(value_name = "SPEC.json")]
    specs: Vec<PathBuf>,
    /// Write the JSON report to OUT (a file name; `-` is refused: the table is on stdout).
    #[arg(long, value_name = "OUT", value_parser = crate::output::file)]
    json: Option<PathBuf>,
    #[command(flatten)]
    options: CommandOptions,
}

impl Args {
    /// The systems: the spec files, or the default set.
    fn systems(&self) -> Result<Vec<System>> {
        if self.specs.is_empty() {
            return Ok(System::defaults()?);
        }
        self.specs
            .iter()
            .map(|p| {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("cannot read {}", p.display()))?;
                Ok(System::from_json_text(
                    &text,
                    Some(&p.display().to_string()),
                )?)
            })
            .collect()
    }
}

/// `cargo xtask controllability-audit`.
pub(crate) fn run(args: &Args, bars: Bars) -> Result<()> {
    let request = args.options.request(args.systems()?)?;
    if let Some(path) = &args.options.plot {
        chaplygin_plot::check_sweep_path(path)?;
    }
    let rows = request.shard_rows()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.options.threads)
        .build()?;
    let total: usize = rows.iter().map(|r| r.1).sum();
    let bar = bars.bar(total as u64, "samples")?;
    // The samples done are reported from the worker threads and so possibly out of
    // order: the bar shows the largest count seen for the running row, after the
    // samples of the rows before it.
    let done = AtomicUsize::new(0);
    let before = AtomicUsize::new(0);
    let t0 = Instant::now();
    let report = pool.install(|| {
        run_with_progress(&request, &|p| match p {
            Progress::Started {
                index,
                count,
                label,
                ..
            } => {
                done.store(0, Ordering::Relaxed);
                let base: usize = rows.iter().take(index).map(|r| r.1).sum();
                before.store(base, Ordering::Relaxed);
                bar.set_message(format!("[{}/{count}] {label}", index + 1));
                bar.set_position(base as u64);
            }
            Progress::Samples { done: so_far, .. } => {
                let high = done.fetch_max(so_far, Ordering::Relaxed).max(so_far);
                bar.set_position((before.load(Ordering::Relaxed) + high) as u64);
            }
            Progress::Finished { index, row } => {
                let label = rows.get(index).map_or("", |r| r.0.as_str());
                let margin = row
                    .margin_min
                    .map_or_else(|| "-".to_owned(), |m| format!("{m:.2e}"));
                bar.suspend(|| {
                    eprintln!(
                        "[{}/{}] {label}: rank {}..{} of {}, margin min {margin}, {:.3e} samples/s",
                        index + 1,
                        rows.len(),
                        row.rank_min,
                        row.rank_max,
                        row.dimension,
                        row.samples_per_second
                    );
                });
            }
            _ => {}
        })
    })?;
    bar.finish_and_clear();
    eprintln!(
        "audit finished in {:.2} s on {} thread(s)",
        t0.elapsed().as_secs_f64(),
        pool.current_num_threads()
    );
    crate::stdout::line(&report)?;
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(grid) = &request.sweep {
        if let Some(dir) = &args.options.sweep_reports {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let points = reports_by_point(&report, &grid.names());
            for (name, point) in &points {
                let path = dir.join(format!("{name}.json"));
                std::fs::write(&path, serde_json::to_string_pretty(point)?)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            eprintln!("wrote {} reports into {}", points.len(), dir.display());
        }
        if let (Some(path), Some(first)) = (&args.options.plot, grid.names().first()) {
            chaplygin_plot::write_sweep(&report, first, path)?;
            eprintln!("wrote {}", path.display());
        }
    }
    if args.options.fail_on_deficient {
        if let Some(rows) = deficient_rows(&report) {
            anyhow::bail!("--fail-on-deficient: {rows}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cli, Command};
    use chaplygin_api::audit::{AuditOptions, Shard};
    use clap::Parser;
    use clap::error::ErrorKind;

    fn parse(argv: &[&str]) -> Result<Args, clap::Error> {
        let argv = ["xtask", "controllability-audit"].iter().chain(argv);
        match Cli::try_parse_from(argv)?.command {
            Command::ControllabilityAudit(args) => Ok(args),
            other => panic!("parsed as {other:?}"),
        }
    }

    /// The defaults are the library's.
    #[test]
    fn defaults() -> Result<()> {
        let args = parse(&[])?;
        assert_eq!(args.options.options(), AuditOptions::default());
        assert!(args.specs.is_empty() && args.json.is_none() && args.options.threads == 0);
        Ok(())
    }

    /// Every option, in any order, with positional system files among them.
    #[test]
    fn every_option() -> Result<()> {
        let args = parse(&[
            "a.json",
            "--samples",
            "5000",
            "--depth",
            "3",
            "--seed",
            "7",
            "--threads",
            "2",
            "b.json",
            "--shard",
            "1/3",
            "--json",
            "out.json",
            "--tolerance",
            "1e-6",
            "--keep-margins",
        ])?;
        assert_eq!(
            args.specs,
            [PathBuf::from("a.json"), PathBuf::from("b.json")]
        );
        assert_eq!(args.options.threads, 2);
        assert_eq!(args.json, Some(PathBuf::from("out.json")));
        let o = args.options.options();
        assert_eq!(
            (o.samples, o.depth, o.seed, o.shard, o.keep_margins),
            (5000, Some(3), 7, Shard { index: 1, count: 3 }, true)
        );
        assert_eq!(o.tolerance, 1e-6);
        Ok(())
    }

    /// A malformed or out-of-range `--shard` is a command-line error (exit 2) that says
    /// what is valid; so is a value that does not parse.
    #[test]
    fn bad_values_are_command_line_errors() {
        for (argv, says) in [
            (
                &["--shard", "3/3"][..],
                "out of range for 3 shard(s): I is 0-based, from 0 to 2",
            ),
            (&["--shard", "1/1"], "from 0 to 0"),
            (&["--shard", "0/0"], "at least 1"),
            (&["--shard", "2"], "expected I/N"),
            (&["--shard", "a/2"], "shard index `a`"),
            (&["--shard=-1/2"], "shard index `-1`"),
            (&["--samples", "many"], "many"),
            (&["--samples"], "--samples"),
            (&["--tolerance", "0"], "in (0, 1)"),
            (&["--tolerance", "NaN"], "in (0, 1)"),
            (&["--tolerance", "-1"], "in (0, 1)"),
            (&["--tolerance", "2"], "in (0, 1)"),
            (&["--dept", "2"], "--depth"),
        ] {
            let err = parse(argv).err();
            let err = err.unwrap_or_else(|| panic!("{argv:?} accepted"));
            assert_eq!(err.exit_code(), 2, "{argv:?}");
            assert!(err.to_string().contains(says), "{argv:?}: {err}");
            assert_ne!(err.kind(), ErrorKind::DisplayHelp);
        }
    }

    /// The help states the library's default tolerance.
    #[test]
    fn help_states_the_default_tolerance() {
        use clap::CommandFactory;
        let help = Cli::command()
            .find_subcommand_mut("controllability-audit")
            .map(|c| c.render_help().to_string())
            .unwrap_or_default();
        let default = format!("[default: {:e}]", AuditOptions::default().tolerance);
        assert!(help.contains(&default), "{help}");
    }

    /// `--sweep` given twice is a grid; a bad one is a command-line error naming it.
    #[test]
    fn sweeps() -> Result<()> {
        let args = parse(&[
            "--sweep",
            "ball_radius=0.5:1:0.25",
            "--sweep=sphere_radius=1,2",
            "--plot",
            "m.svg",
        ])?;
        let names: Vec<&str> = args.options.sweep.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["ball_radius", "sphere_radius"]);
        assert_eq!(args.options.sweep[0].values, [0.5, 0.75, 1.0]);
        assert_eq!(args.options.plot, Some(PathBuf::from("m.svg")));
        for (argv, says) in [
            (&["--sweep", "ball_radius=1:0:1"][..], "empty range"),
            (&["--sweep", "ball_radius=0:1:0"], "step 0 must be > 0"),
            (&["--sweep", "ball_radius"], "expected NAME=VALUES"),
            (&["--plot", "-"], "`-` is not accepted"),
        ] {
            let err = parse(argv).err();
            let err = err.unwrap_or_else(|| panic!("{argv:?} accepted"));
            assert_eq!(err.exit_code(), 2, "{argv:?}");
            assert!(err.to_string().contains(says), "{argv:?}: {err}");
        }
        Ok(())
    }

    /// The last shard, and spaces around the numbers.
    #[test]
    fn shards() {
        let shard = |index, count| Ok(Shard { index, count });
        assert_eq!("2/3".parse(), shard(2, 3));
        assert_eq!("0/1".parse(), shard(0, 1));
        assert_eq!(" 1 / 2 ".parse(), shard(1, 2));
    }
}
