//! `chaplygin audit`: the controllability audit of `chaplygin_api::audit` (the code
//! behind `cargo xtask controllability-audit`, with the same options), the Markdown
//! table on standard output, the JSON report with `--json`.

use crate::{Failure, print, read_input};
use chaplygin_api::ApiError;
use chaplygin_api::audit::{
    CommandOptions, System, deficient_rows, reports_by_point, run_on_threads,
};
use std::path::PathBuf;

/// The audit's command line.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// System files or built-in system requests (docs/lie.md, "System files"), `-` for
    /// standard input [default: every built-in system on every built-in surface, the
    /// default audit set].
    #[arg(value_name = "SPEC.json")]
    specs: Vec<String>,
    /// Write the JSON report to OUT (a file name; `-` is refused: the table is on
    /// standard output).
    #[arg(long, value_name = "OUT", value_parser = crate::output_file)]
    json: Option<PathBuf>,
    #[command(flatten)]
    options: CommandOptions,
}

/// Runs the audit and prints its table.
pub(crate) fn run(args: &Args) -> Result<(), Failure> {
    let systems = if args.specs.is_empty() {
        System::defaults()?
    } else {
        args.specs
            .iter()
            .map(|spec| {
                let text = read_input(spec)?;
                let source = if spec == "-" { "standard input" } else { spec };
                Ok(System::from_json_text(&text, Some(source))?)
            })
            .collect::<Result<_, Failure>>()?
    };
    let request = args.options.request(systems)?;
    if let Some(path) = &args.options.plot {
        chaplygin_plot::check_sweep_path(path)?;
    }
    request.check()?;
    let report = run_on_threads(&request, args.options.threads, &|_| {})?;
    if let Some(path) = &args.json {
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| Failure::Output(e.to_string()))?;
        std::fs::write(path, text)
            .map_err(|e| Failure::Output(format!("{}: {e}", path.display())))?;
    }
    if let Some(grid) = &request.sweep {
        if let Some(dir) = &args.options.sweep_reports {
            let write = |path: &std::path::Path, bytes: &[u8]| {
                std::fs::write(path, bytes).map_err(|e| Failure::Write {
                    option: "--sweep-reports",
                    path: path.display().to_string(),
                    message: e.to_string(),
                })
            };
            std::fs::create_dir_all(dir).map_err(|e| Failure::Write {
                option: "--sweep-reports",
                path: dir.display().to_string(),
                message: e.to_string(),
            })?;
            for (name, point) in reports_by_point(&report, &grid.names()) {
                let text = serde_json::to_string_pretty(&point)
                    .map_err(|e| Failure::Output(e.to_string()))?;
                write(&dir.join(format!("{name}.json")), text.as_bytes())?;
            }
        }
        if let (Some(path), Some(first)) = (&args.options.plot, grid.names().first()) {
            chaplygin_plot::write_sweep(&report, first, path)?;
        }
    }
    print(&report.to_string())?;
    match deficient_rows(&report) {
        Some(rows) if args.options.fail_on_deficient => {
            Err(Failure::Api(ApiError::invalid("--fail-on-deficient", rows)))
        }
        _ => Ok(()),
    }
}
