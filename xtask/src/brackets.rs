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
        // Streamed: each normal form is printed as it is computed.
        Which::Brackets => crate::stdout::report(&brackets(&spec, options)?, options.common.json),
        Which::Stlc => crate::stdout::report(&stlc(&spec, options)?, options.common.json),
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
            assert_eq!(
                (o.depth, o.common.json, o.common.tolerance),
                (Some(2), true, Some(1e-6))
            );
            assert_eq!(o.common.at.as_ref().map(|p| p.0.len()), Some(1));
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
