//! `cargo xtask audit-merge`: shard reports of `controllability-audit --shard I/N` merged
//! exactly (`chaplygin_api::audit::merge`).

use anyhow::{Context, Result};
use chaplygin_api::audit::{AuditReport, merge, plot_parameter};
use std::path::PathBuf;

/// Merge the JSON reports of audit shards exactly.
///
/// The reports of `controllability-audit --shard I/N --json OUT` carry a sketch of their
/// margins (exact count, minimum and maximum; quantiles within 0.5%), which merges
/// exactly: the merged report equals the unsharded one. Rows are matched by system, surface, every parameter
/// and spec file; overlapping or missing shards, and shards that disagree on the sweep,
/// are an error; a report that already covers every sample is taken as it is. Markdown
/// table on stdout, then the merged JSON report (on stdout, or in OUT with --json); with
/// --plot the figure of a merged sweep.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The shard reports.
    #[arg(value_name = "A.json", required = true)]
    reports: Vec<PathBuf>,
    /// Write the merged JSON report to OUT instead of stdout (a file name; `-` is
    /// refused: without --json the report is on stdout).
    #[arg(long, value_name = "OUT", value_parser = crate::output::file)]
    json: Option<PathBuf>,
    /// Draw the merged sweep to OUT.svg or OUT.png, as `controllability-audit --sweep
    /// ... --plot` draws it: the margins (minimum, p01, median; log scale) against a
    /// swept parameter, one panel per system and the other parameters, rank-deficient
    /// values marked.
    #[arg(long, value_name = "OUT.svg|OUT.png", value_parser = crate::output::file)]
    plot: Option<PathBuf>,
    /// With --plot: the parameter on the horizontal axis [default: the one parameter
    /// whose value differs between the rows; needed for a grid, where several do].
    #[arg(long, value_name = "NAME", requires = "plot")]
    plot_parameter: Option<String>,
}

/// `cargo xtask audit-merge`.
pub(crate) fn run(args: &Args) -> Result<()> {
    if let Some(path) = &args.plot {
        chaplygin_plot::check_sweep_path(path)?;
    }
    let files = args
        .reports
        .iter()
        .map(|p| -> Result<AuditReport> {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            // The api's reader: a sketch of another mapping is its typed refusal, named by
            // the file and the row's field.
            Ok(AuditReport::from_json_text(
                &text,
                &p.display().to_string(),
            )?)
        })
        .collect::<Result<Vec<_>>>()?;
    let merged = merge(&files).map_err(|e| {
        // `reports[i]` is the i-th file.
        let named = args
            .reports
            .iter()
            .enumerate()
            .fold(e.to_string(), |s, (i, p)| {
                s.replace(&format!("reports[{i}]"), &p.display().to_string())
            });
        anyhow::anyhow!(named)
    })?;
    // The figure's axis is checked before anything is written.
    let parameter = match &args.plot {
        Some(_) => Some(plot_parameter(&merged, args.plot_parameter.as_deref())?),
        None => None,
    };
    crate::stdout::line(&merged)?;
    let text = serde_json::to_string_pretty(&merged)?;
    match &args.json {
        Some(path) => {
            std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        }
        None => crate::stdout::line(text)?,
    }
    if let (Some(path), Some(parameter)) = (&args.plot, parameter) {
        chaplygin_plot::write_sweep(&merged, &parameter, path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cli, Command};
    use clap::Parser;

    fn parse(argv: &[&str]) -> Result<Args, clap::Error> {
        let argv = ["xtask", "audit-merge"].iter().chain(argv);
        match Cli::try_parse_from(argv)?.command {
            Command::AuditMerge(args) => Ok(args),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn reports_and_output() -> Result<()> {
        let args = parse(&["a.json", "b.json", "--json", "m.json", "c.json"])?;
        assert_eq!(
            args.reports,
            ["a.json", "b.json", "c.json"].map(PathBuf::from)
        );
        assert_eq!(args.json, Some(PathBuf::from("m.json")));
        assert_eq!(parse(&["a.json"])?.json, None);
        let args = parse(&[
            "a.json",
            "--plot",
            "m.svg",
            "--plot-parameter",
            "ball_radius",
        ])?;
        assert_eq!(args.plot, Some(PathBuf::from("m.svg")));
        assert_eq!(args.plot_parameter.as_deref(), Some("ball_radius"));
        Ok(())
    }

    /// --plot-parameter without --plot, and `-` as the plot, are command-line errors.
    #[test]
    fn plot_options() {
        for argv in [
            &["a.json", "--plot-parameter", "ball_radius"][..],
            &["a.json", "--plot", "-"],
        ] {
            let err = parse(argv).err();
            assert_eq!(err.map(|e| e.exit_code()), Some(2), "{argv:?}");
        }
    }

    /// A report whose sketch has another bucket mapping is refused with the api's typed
    /// error, named by the file and the row's field.
    #[test]
    fn a_sketch_of_another_mapping_is_the_typed_refusal() -> Result<()> {
        let dir = std::env::temp_dir().join(format!("chaplygin-merge-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let ball = chaplygin_api::audit::System::from_json_text(
            r#"{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 0.5}"#,
            None,
        )?;
        let mut options = chaplygin_api::audit::AuditOptions::default();
        options.samples = 8;
        let report = chaplygin_api::audit::run(&chaplygin_api::audit::AuditRequest::new(
            vec![ball],
            options,
        ))?;
        let good = serde_json::to_string(&report)?;
        assert!(good.contains(r#""mapping":"cubic-log2""#));
        let bad = dir.join("old.json");
        std::fs::write(
            &bad,
            good.replace(r#""mapping":"cubic-log2""#, r#""mapping":"log""#),
        )?;
        let args = parse(&[bad.to_str().unwrap_or_default()])?;
        let err = run(&args)
            .err()
            .map(|e| e.downcast::<chaplygin_api::ApiError>());
        std::fs::remove_dir_all(&dir)?;
        let Some(Ok(chaplygin_api::ApiError::Sketch { field, .. })) = &err else {
            panic!("not the typed refusal: {err:?}");
        };
        assert_eq!(field, "rows[0].margin_sketch.mapping");
        Ok(())
    }

    /// Nothing to merge is a command-line error.
    #[test]
    fn needs_a_report() {
        let err = parse(&["--json", "m.json"]).err();
        assert_eq!(err.map(|e| e.exit_code()), Some(2));
    }
}
