//! `cargo xtask brackets` and `cargo xtask stlc`: `chaplygin brackets` / `chaplygin
//! stlc` (`chaplygin_api::brackets`), with the same options, parsed by the same
//! definition (`chaplygin_api::brackets::Options`).

use anyhow::{Context, Result};
use chaplygin_api::brackets::{FORMAT, Options, brackets, load, stlc};
use std::io::Read;

pub(crate) use chaplygin_api::brackets::Which;

/// The spec and the options of `brackets` and `stlc`.
#[derive(Debug, clap::Args)]
#[command(after_help = FORMAT.trim_end())]
pub(crate) struct Args {
    /// A system file or a built-in system request, or - for standard input.
    #[arg(value_name = "SPEC.json")]
    spec: String,
    #[command(flatten)]
    options: Options,
}

/// `cargo xtask brackets` / `cargo xtask stlc`.
pub(crate) fn run(which: Which, args: &Args) -> Result<()> {
    let (text, source) = if args.spec == "-" {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .context("reading standard input")?;
        (text, "standard input")
    } else {
        let text = std::fs::read_to_string(&args.spec)
            .with_context(|| format!("reading {}", args.spec))?;
        (text, args.spec.as_str())
    };
    let spec = load(&text, source)?;
    let options = &args.options;
    match which {
        Which::Brackets => print(&brackets(&spec, options)?, options.json),
        Which::Stlc => print(&stlc(&spec, options)?, options.json),
    }
}

/// The report as pretty JSON or as text.
fn print<R: serde::Serialize + std::fmt::Display>(report: &R, json: bool) -> Result<()> {
    if json {
        crate::stdout::line(serde_json::to_string_pretty(report)?)
    } else {
        crate::stdout::line(report.to_string().trim_end_matches('\n'))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cli, Command};
    use clap::Parser;

    fn parse(argv: &[&str]) -> Result<Args, clap::Error> {
        match Cli::try_parse_from(["xtask"].iter().chain(argv))?.command {
            Command::Brackets(args) | Command::Stlc(args) => Ok(args),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn options() -> Result<()> {
        for command in ["brackets", "stlc"] {
            let args = parse(&[
                command,
                "s.json",
                "--depth",
                "2",
                "--at",
                "x=1",
                "--json",
                "--tolerance",
                "1e-6",
            ])?;
            assert_eq!(args.spec, "s.json");
            let o = &args.options;
            assert_eq!((o.depth, o.json, o.tolerance), (Some(2), true, Some(1e-6)));
            assert_eq!(o.at.as_ref().map(|p| p.0.len()), Some(1));
            let args = parse(&[command, "-"])?;
            assert_eq!(args.spec, "-");
            assert_eq!(args.options, Options::default());
        }
        Ok(())
    }

    #[test]
    fn bad_command_lines() {
        for argv in [
            &["brackets", "s.json", "--depth"][..],
            &["brackets", "s.json", "--depth", "-1"],
            &["stlc", "s.json", "--tolerance", "0"],
            &["stlc", "s.json", "--at", "x"],
            &["stlc", "s.json", "--deep", "2"],
            &["brackets", "a.json", "b.json"],
            &["brackets"],
        ] {
            assert_eq!(
                parse(argv).err().map(|e| e.exit_code()),
                Some(2),
                "{argv:?}"
            );
        }
    }
}
