//! The `chaplygin` command: argument parsing and I/O over `chaplygin-api` (the requests,
//! the runs and their responses) and `chaplygin-plot` (the figures).
//!
//! Exit status: 0 on success, 1 for a bad request or a failed run (one line on standard
//! error naming the field and the value), 2 for a bad command line.
#![allow(clippy::print_stdout, clippy::print_stderr)]

mod audit;
mod track;

use chaplygin_api::brackets::{self, Which};
use chaplygin_api::simulate::PlotSamples;
use chaplygin_api::table::Table;
use chaplygin_api::{ApiError, Request, plan, simulate};
use chaplygin_plot::{PlotError, RunPlot, Samples};
use clap::{CommandFactory, Parser, Subcommand};
use serde::Serialize;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod growth;

const EXAMPLES: &str = "\
Examples:
  chaplygin simulate examples/knife_edge_torus.json --plot run.svg
  chaplygin plan examples/plan_rolling_sphere_sphere.json --pretty
  chaplygin track examples/track_knife_edge_torus.json --plot track.svg
  chaplygin brackets SPEC.json --depth 3 --at x=0.3,y=-0.1
  chaplygin stlc SPEC.json --depth 3
  chaplygin growth SPEC.json --max-depth 4 --at theta1=1.5
  chaplygin audit --samples 20000 --fail-on-deficient SPEC.json
  chaplygin completions bash > /etc/bash_completion.d/chaplygin

Exit status: 0 on success, 1 for a bad request or a failed run (one line on standard
error naming the field and the value), 2 for a bad command line.";

/// chaplygin: nonholonomic systems (knife edge, rolling disk, rolling sphere) on surfaces.
#[derive(Debug, Parser)]
#[command(name = "chaplygin", bin_name = "chaplygin", version, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Integrate a request and print the response JSON.
    #[command(after_help = simulate::FORMAT)]
    Simulate(SimulateArgs),
    /// Plan a motion from "start" to "goal", verify it by integration, print the plan JSON.
    ///
    /// Planners: the dissertation's (corrected, see docs/planners.md) where it has one,
    /// otherwise the geodesic planner, which plans on any surface (turn, geodesic, turn
    /// for the knife edge and the disk; eleven rolls with solved rates for the ball).
    #[command(after_help = plan::FORMAT)]
    Plan(PlanArgs),
    /// Track a reference in closed loop (LQR, geometric or open loop) on a plant under
    /// seeded disturbances, and print the run JSON.
    #[command(after_help = chaplygin_api::track::FORMAT)]
    Track(track::TrackArgs),
    /// Lie brackets of a system up to a depth, and their rank at a point.
    #[command(after_help = brackets::FORMAT)]
    Brackets(LieArgs),
    /// Sussmann's sufficient condition for small-time local controllability at the
    /// equilibrium.
    #[command(after_help = brackets::FORMAT)]
    Stlc(LieArgs),
    /// The growth vector at a point, its degree of nonholonomy, and whether the point is
    /// regular.
    #[command(after_help = chaplygin_api::growth::FORMAT)]
    Growth(growth::Args),
    /// Rank sweeps over seeded configurations (the controllability audit): every
    /// built-in system on every built-in surface, or the given system files.
    ///
    /// Chow's rank condition or the accessibility rank at each sample: the rank, the
    /// margin (smallest over largest singular value) and the worst sample, one row per
    /// system (the Markdown table on standard output). Every number is reproducible from
    /// the seed and the sample index alone, whatever the threads and shards. The same
    /// code and options as `cargo xtask controllability-audit`.
    Audit(audit::Args),
    /// Print a shell completion script.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    /// The request: a JSON file, or `-` for standard input.
    #[arg(value_name = "REQUEST.json")]
    request: String,
    /// Indent the response JSON.
    #[arg(long)]
    pretty: bool,
    /// Also draw the run into FILE, in the format its name ends in: .svg or .png, a
    /// figure of the position x, the direction vectors gamma and sigma, the controls
    /// against time (for the disk also its rates) and the path of the contact point in
    /// the plane or on a wire-frame of the surface, with the start, the end (a plan: the
    /// goal) and the switching points marked; .html, an interactive 3D view of the same
    /// path on the surface with the frame it carries (the ball's body axes), rotatable,
    /// with a time slider (one self-contained page: nothing is fetched when it is
    /// opened). Any other name, `-` included, is refused. The run is drawn from
    /// --plot-samples samples whatever "sample_dt" is; the response is unchanged.
    #[arg(long, value_name = "FILE", value_parser = plot_path)]
    plot: Option<PathBuf>,
    /// The size of the --plot output in pixels, WIDTHxHEIGHT (each 200..=8192): the
    /// whole figure for .svg and .png [default: 1280 wide, 420 per row of two panels],
    /// the 3D view for .html [default: 960x720].
    #[arg(long, value_name = "WxH", requires = "plot")]
    plot_size: Option<chaplygin_plot::Size>,
    /// The number of samples the --plot figure draws the run from, 2..=1000000 (the
    /// response is unchanged).
    #[arg(long, value_name = "N", requires = "plot", allow_hyphen_values = true, default_value_t = PlotSamples::default())]
    plot_samples: PlotSamples,
}

#[derive(Debug, clap::Args)]
struct SimulateArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Also write the trajectory samples to FILE as CSV: a header `t,x1,x2,x3,...` (the
    /// state's numbers in the order of the JSON), one line per sample.
    #[arg(long, value_name = "FILE", value_parser = output_file)]
    csv: Option<PathBuf>,
    /// Also write the trajectory samples to FILE as a NumPy `.npy` array of float64, of
    /// shape (samples, columns), the columns those of --csv.
    #[arg(long, value_name = "FILE", value_parser = output_file)]
    npy: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
struct PlanArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Print, instead of the plan, the `simulate` request that replays it: "system",
    /// "surface" and the radius as given, the start planned from and the plan's
    /// segments (`chaplygin plan R.json --simulate-request | chaplygin simulate -`).
    #[arg(long)]
    simulate_request: bool,
}

#[derive(Debug, clap::Args)]
struct LieArgs {
    /// The spec: a system file or a built-in system request, or `-` for standard input.
    #[arg(value_name = "SPEC.json")]
    spec: String,
    #[command(flatten)]
    options: brackets::Options,
}

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
enum Failure {
    /// The request or an option does not fit.
    #[error(transparent)]
    Api(#[from] ApiError),
    /// The input could not be read.
    #[error("cannot read the request from {source_name}: {message}")]
    Read {
        source_name: String,
        message: String,
    },
    /// The figure could not be drawn or written.
    #[error("--plot: {0}")]
    Plot(#[from] PlotError),
    /// A file asked for could not be written.
    #[error("{option}: cannot write {path}: {message}")]
    Write {
        option: &'static str,
        path: String,
        message: String,
    },
    /// The response could not be written.
    #[error("cannot write the response: {0}")]
    Output(String),
}

impl Failure {
    fn exit_code(&self) -> u8 {
        match self {
            Self::Api(ApiError::Option { .. }) => 2,
            _ => 1,
        }
    }
}

/// The text at `input`: a file, or standard input for `-`.
fn read_input(input: &str) -> Result<String, Failure> {
    let read = |r: std::io::Result<String>, source_name: &str| {
        r.map_err(|e| Failure::Read {
            source_name: source_name.to_owned(),
            message: e.to_string(),
        })
    };
    if input == "-" {
        let mut text = String::new();
        let r = std::io::stdin().read_to_string(&mut text).map(|_| text);
        read(r, "standard input")
    } else {
        read(std::fs::read_to_string(input), input)
    }
}

fn print(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| {
            if text.ends_with('\n') {
                Ok(())
            } else {
                out.write_all(b"\n")
            }
        })
        .and_then(|()| out.flush())
        .or_else(|e| match e.kind() {
            // The reader went away (`| head`): nothing more to say.
            std::io::ErrorKind::BrokenPipe => Ok(()),
            _ => Err(Failure::Output(e.to_string())),
        })
}

/// Writes to standard output as `write` goes (a closed pipe ends it quietly, as
/// [`print`]).
fn stream(write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), Failure> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    write(&mut out)
        .and_then(|()| out.flush())
        .or_else(|e| match e.kind() {
            std::io::ErrorKind::BrokenPipe => Ok(()),
            _ => Err(Failure::Output(e.to_string())),
        })
}

fn json<T: Serialize>(value: &T, pretty: bool) -> Result<String, Failure> {
    let text = if pretty {
        serde_json::to_string_pretty(value)
    } else {
        serde_json::to_string(value)
    };
    text.map_err(|e| Failure::Output(e.to_string()))
}

/// `--plot`: a file name whose extension names a format.
fn plot_path(text: &str) -> Result<PathBuf, PlotError> {
    let path = PathBuf::from(text);
    chaplygin_plot::Format::of(&path)?;
    Ok(path)
}

/// An option naming an output file: a file name, never `-` (standard output carries the
/// command's response or report, as for `--plot`).
pub(crate) fn output_file(text: &str) -> Result<PathBuf, String> {
    match text {
        "-" => Err(
            "`-` is not accepted: the response is on standard output; give a file name".to_owned(),
        ),
        "" => Err("the file name is empty".to_owned()),
        _ => Ok(PathBuf::from(text)),
    }
}

/// Writes `bytes` to the file `path` that `option` names.
fn write_file(option: &'static str, path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    std::fs::write(path, bytes).map_err(|e| Failure::Write {
        option,
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Runs `request` with the samples a figure needs and draws it into `args.plot`.
fn draw(request: &Request, goal: Option<[f64; 3]>, args: &RunArgs) -> Result<(), Failure> {
    let Some(path) = &args.plot else {
        return Ok(());
    };
    let (run, samples) = simulate::run_with_samples(request, args.plot_samples)?;
    let plot = RunPlot {
        surface: &request.surface,
        samples: Samples::of(&samples),
        segments: &run.schedule,
        goal,
    };
    Ok(chaplygin_plot::write_run(&plot, path, args.plot_size)?)
}

fn run(command: Command) -> Result<(), Failure> {
    match command {
        Command::Simulate(SimulateArgs {
            run: args,
            csv,
            npy,
        }) => {
            let request = Request::from_json_text(&read_input(&args.request)?)?;
            let simulation = simulate::run(&request)?;
            let text = json(&simulation.response, args.pretty)?;
            let table = Table::of(&simulation.response);
            if let Some(path) = &csv {
                write_file("--csv", path, table.csv().as_bytes())?;
            }
            if let Some(path) = &npy {
                write_file("--npy", path, &table.npy())?;
            }
            draw(&request, None, &args)?;
            print(&text)
        }
        Command::Plan(PlanArgs {
            run: args,
            simulate_request,
        }) => {
            let value = chaplygin_api::json::parse_text(&read_input(&args.request)?)?;
            let request = plan::Request::from_value(value.clone())?;
            let out = plan::run(&request)?;
            let text = if simulate_request {
                json(&plan::simulate_request(&value, &out)?, args.pretty)?
            } else {
                json(&out, args.pretty)?
            };
            if args.plot.is_some() {
                let (replay, goal) = plan::replay_request(&request, &out, args.plot_samples)?;
                draw(&replay, Some(goal), &args)?;
            }
            print(&text)
        }
        Command::Track(args) => track::run(&args),
        Command::Brackets(args) => lie(Which::Brackets, &args),
        Command::Stlc(args) => lie(Which::Stlc, &args),
        Command::Growth(args) => growth::run(&args),
        Command::Audit(args) => audit::run(&args),
        Command::Completions { shell } => {
            let mut out = std::io::stdout().lock();
            clap_complete::generate(shell, &mut Cli::command(), "chaplygin", &mut out);
            Ok(())
        }
    }
}

/// `brackets` / `stlc`: the text report, or JSON with `--json`.
fn lie(which: Which, args: &LieArgs) -> Result<(), Failure> {
    let text = read_input(&args.spec)?;
    let source = if args.spec == "-" {
        "standard input"
    } else {
        &args.spec
    };
    let spec = brackets::load(&text, source)?;
    let options = &args.options;
    let out = match which {
        // Streamed: each normal form is printed as it is computed.
        Which::Brackets => {
            let report = brackets::brackets(&spec, options)?;
            return stream(|out| {
                if options.common.json {
                    serde_json::to_writer_pretty(&mut *out, &report)
                        .map_err(std::io::Error::from)?;
                    writeln!(out)
                } else {
                    write!(out, "{report}")
                }
            });
        }
        Which::Stlc => {
            let report = brackets::stlc(&spec, options)?;
            if options.common.json {
                json(&report, true)?
            } else {
                report.to_string()
            }
        }
    };
    print(&out)
}

/// A command-line error as one line: clap's message with its tips, without the usage
/// block.
fn usage_line(error: &clap::Error) -> String {
    let rendered = error.render().to_string();
    let message: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    format!("{} (try `chaplygin --help`)", message.join(" "))
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            return if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                // Help and version go to standard output.
                let _ = e.print();
                ExitCode::SUCCESS
            } else {
                eprintln!("{}", usage_line(&e));
                ExitCode::from(2)
            };
        }
    };
    let Some(command) = cli.command else {
        let _ = print(&Cli::command().render_help().to_string());
        return ExitCode::SUCCESS;
    };
    match run(command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let line = match &e {
                Failure::Api(api) => api.one_line(),
                other => other.to_string(),
            };
            eprintln!("error: {line}");
            ExitCode::from(e.exit_code())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_definition_is_consistent() {
        Cli::command().debug_assert();
    }
}
