//! The `chaplygin` command-line tool: a thin dispatcher over its subcommands.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use chaplygin_cli::CliError;
use std::io::Write;
use std::process::ExitCode;

const HELP: &str = "\
chaplygin: nonholonomic systems (knife edge, rolling disk, rolling sphere) on surfaces

Usage:
  chaplygin simulate [--pretty] REQUEST.json   integrate a request, print the response JSON
  chaplygin simulate [--pretty] -              read the request from standard input
  chaplygin simulate ... --plot OUT.svg        also draw position, directions, controls
                                               and the path (OUT.png: a PNG)
  chaplygin plan [--pretty] REQUEST.json | -   plan from start to goal, print the plan JSON
  chaplygin plan ... --plot OUT.svg            also draw the integrated plan, goal marked
  chaplygin brackets SPEC.json [--depth K] [--at name=value,...] [--json]
                                               Lie brackets, and their rank at a point
  chaplygin stlc SPEC.json [--depth K] [--at name=value,...] [--json]
                                               Sussmann's check at the equilibrium
  chaplygin help [simulate|plan|brackets|stlc] this text, or a command's format
  chaplygin --version

Exit status: 0 on success, 1 for a bad request or a failed integration (one line on
standard error naming the field and the value), 2 for a bad command line.
";

const SIMULATE_HELP: &str = "\
chaplygin simulate [--pretty] [--plot OUT.svg|OUT.png] REQUEST.json | -

--plot FILE: also draw the run into FILE (SVG, or PNG if it ends in .png): the
position x, the direction vectors gamma and sigma, the controls against time (for the
disk also its rates omega_r, omega_s), and the path of the contact point: in the plane,
or in 3D on a wire-frame of the surface with the start, the end and the switching points
marked (the rolling sphere's body axes b1, b2, b3 at each). Without \"sample_dt\" the plot
samples the run 600 times; the response is unchanged.

Request (JSON object; unknown fields are refused):
  \"system\":   \"knife_edge\" | \"rolling_disk\" | \"rolling_sphere\"
  \"surface\":  {\"type\": \"plane\", \"point\"?: [..], \"normal\"?: [..]}
            | {\"type\": \"sphere\", \"radius\": R, \"center\"?: [..]}
            | {\"type\": \"hyperboloid\", \"waist\"?: a}          (default a = 1)
            | {\"type\": \"torus\", \"major_radius\": R, \"minor_radius\": r}   (0 < r < R)
            | {\"type\": \"ellipsoid\", \"semi_axes\": [a, b, c]}
            | {\"type\": \"cylinder\", \"radius\": r}
  \"disk_radius\": r                                 (rolling_disk only, required)
  \"ball_radius\": r                                 (rolling_sphere only, required)
  \"start\":    knife_edge:     {\"x\": [..], \"heading\": [..]}
              rolling_disk:   {\"x\", \"heading\", \"roll_rate\", \"steer_rate\"}
              rolling_sphere: {\"x\", \"attitude\": [[R11,R12,R13],[..],[..]] (rows),
                               \"frame\"?: {\"gamma\": [..], \"sigma\": [..]}}
            on Q to 1e-9 (x on the surface, unit tangent heading/frame, R in SO(3),
            gamma x sigma = n)
  \"segments\": [{\"duration\": T >= 0, \"controls\": {..}}, ..]  (at least one)
              knife_edge:     {\"speed\": V, \"turn_rate\": omega}
              rolling_disk:   {\"roll_accel\": u1, \"steer_accel\": u2}
              rolling_sphere: {\"omega1\": w1, \"omega2\": w2}
                            | {\"axis\": [..] (unit, tangent at the segment start), \"rate\": w}
  \"sample_dt\"?: dt      samples every dt plus every segment end
  \"integrator\"?: {\"method\"?: \"dop853\" (default) | \"dopri5\" | \"rk4\" | \"exact\" | \"rkmk4\",
                  \"rtol\"?: 1e-12, \"atol\"?: 1e-12, \"dt\"?: 1e-3 (rk4, rkmk4),
                  \"project\"?: true, \"max_steps\"?: 10000000}
              exact: plane and sphere only; rkmk4: rolling_sphere only

Response: {\"final\", \"segment_ends\", \"trajectory\": [{\"t\", ..state}], \"residuals\",
           \"max_residuals\", \"steps\", \"rejected_steps\", \"evaluations\"}
See docs/simulate.md for the full description.
";

/// What the command line asks for.
enum Command {
    Help(&'static str),
    Version,
    Simulate {
        input: String,
        pretty: bool,
        plot: Option<String>,
    },
    Plan {
        input: String,
        pretty: bool,
        plot: Option<String>,
    },
    Lie(chaplygin_cli::brackets::Which, Vec<String>),
}

fn parse_args(args: &[String]) -> Result<Command, CliError> {
    let Some((sub, rest)) = args.split_first() else {
        return Ok(Command::Help(HELP));
    };
    match sub.as_str() {
        "-h" | "--help" => Ok(Command::Help(HELP)),
        "help" => match rest.first().map(String::as_str) {
            None => Ok(Command::Help(HELP)),
            Some("simulate") => Ok(Command::Help(SIMULATE_HELP)),
            Some("plan") => Ok(Command::Help(chaplygin_cli::plan::HELP)),
            Some("brackets" | "stlc") => Ok(Command::Help(chaplygin_cli::brackets::HELP)),
            Some(other) => Err(CliError::Usage(format!("no help for `{other}`"))),
        },
        "-V" | "--version" => Ok(Command::Version),
        "simulate" => {
            let mut pretty = false;
            let mut input = None;
            let mut plot = None;
            let mut args = rest.iter();
            while let Some(arg) = args.next() {
                match arg.as_str() {
                    "-h" | "--help" => return Ok(Command::Help(SIMULATE_HELP)),
                    "--pretty" => pretty = true,
                    "--plot" => {
                        let out = args.next().ok_or_else(|| {
                            CliError::Usage("simulate: --plot needs a file name (OUT.svg)".into())
                        })?;
                        if plot.replace(out.clone()).is_some() {
                            return Err(CliError::Usage("simulate: give --plot once".into()));
                        }
                    }
                    flag if flag.starts_with("--") => {
                        return Err(CliError::Usage(format!(
                            "simulate: unknown option `{flag}`"
                        )));
                    }
                    path => {
                        if input.replace(path.to_owned()).is_some() {
                            return Err(CliError::Usage(
                                "simulate: give exactly one REQUEST.json (or -)".to_owned(),
                            ));
                        }
                    }
                }
            }
            let input = input.ok_or_else(|| {
                CliError::Usage("simulate: missing REQUEST.json (or - for standard input)".into())
            })?;
            Ok(Command::Simulate {
                input,
                pretty,
                plot,
            })
        }
        "plan" => Ok(match chaplygin_cli::plan::parse_args(rest)? {
            chaplygin_cli::plan::Args::Help => Command::Help(chaplygin_cli::plan::HELP),
            chaplygin_cli::plan::Args::Run {
                input,
                pretty,
                plot,
            } => Command::Plan {
                input,
                pretty,
                plot,
            },
        }),
        "brackets" => Ok(Command::Lie(
            chaplygin_cli::brackets::Which::Brackets,
            rest.to_vec(),
        )),
        "stlc" => Ok(Command::Lie(
            chaplygin_cli::brackets::Which::Stlc,
            rest.to_vec(),
        )),
        other => Err(CliError::Usage(format!("unknown command `{other}`"))),
    }
}

fn print(text: &str) -> Result<(), CliError> {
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
            _ => Err(CliError::Output(e.to_string())),
        })
}

fn run(args: &[String]) -> Result<(), CliError> {
    match parse_args(args)? {
        Command::Help(text) => print(text),
        Command::Version => print(concat!("chaplygin ", env!("CARGO_PKG_VERSION"))),
        Command::Simulate {
            input,
            pretty,
            plot,
        } => print(&chaplygin_cli::simulate::command_with_plot(
            &input,
            pretty,
            plot.as_deref().map(std::path::Path::new),
        )?),
        Command::Plan {
            input,
            pretty,
            plot,
        } => print(&chaplygin_cli::plan::command_with_plot(
            &input,
            pretty,
            plot.as_deref().map(std::path::Path::new),
        )?),
        Command::Lie(which, args) => print(&chaplygin_cli::brackets::command(which, &args)?),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.one_line());
            ExitCode::from(e.exit_code())
        }
    }
}
