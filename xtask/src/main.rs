//! `cargo xtask`: project tasks, one module per command. Each command's options are a
//! `clap::Args` struct in its module whose doc comments are the help (`cargo xtask
//! --help`, `cargo xtask COMMAND --help`). Exit codes: 0 on success, 1 when the task
//! fails, 2 for a bad command line.

// A developer tool, not a library: it indexes its own generated data (sample batches of
// known shape, the three phases of a plan), where a bad index is a bug that fails the run.
#![allow(clippy::indexing_slicing, clippy::print_stdout, clippy::print_stderr)]

use anyhow::Result;
use clap::{Parser, Subcommand};

mod audit;
mod audit_merge;
mod bench_lie;
mod brackets;
mod control_bench;
mod output;
mod progress;
mod reproduce;
mod soak;
mod stdout;

use progress::Progress;

/// Project tasks for chaplygin: the controllability audit, Lie brackets, benchmarks, long
/// runs, and the dissertation's worked examples and figures.
#[derive(Debug, Parser)]
#[command(
    name = "xtask",
    bin_name = "cargo xtask",
    arg_required_else_help = true,
    after_help = "See docs/lie.md, docs/brackets.md, docs/reliability.md and docs/examples.md."
)]
struct Cli {
    /// No progress bars (they are drawn on stderr, and only when it is a terminal).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    ControllabilityAudit(audit::Args),
    AuditMerge(audit_merge::Args),
    /// Lie brackets of a system up to a depth, and their rank at a point.
    ///
    /// Every bracket of the Lyndon basis, printed simplified; with --at, evaluated at a
    /// point with the rank of their span in T_q Q, the margin and the singular values.
    /// Same as `chaplygin brackets`.
    Brackets(brackets::Args),
    /// Sussmann's sufficient condition for small-time local controllability.
    ///
    /// At the equilibrium (changed by --at): the bad brackets, whether each is
    /// neutralised by good brackets of lower degree, and the verdict. Same as `chaplygin
    /// stlc`.
    Stlc(brackets::Args),
    BenchLie(bench_lie::Args),
    ControlBench(control_bench::Args),
    Reproduce(reproduce::Args),
    Soak(soak::Args),
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let progress = Progress::new(cli.quiet);
    match &cli.command {
        Command::ControllabilityAudit(args) => audit::run(args, progress),
        Command::AuditMerge(args) => audit_merge::run(args),
        Command::Brackets(args) => brackets::run(brackets::Which::Brackets, args),
        Command::Stlc(args) => brackets::run(brackets::Which::Stlc, args),
        Command::BenchLie(args) => bench_lie::run(args),
        Command::ControlBench(args) => control_bench::run(args, progress),
        Command::Reproduce(args) => reproduce::run(args, progress),
        Command::Soak(args) => soak::run(args, progress),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use clap::error::ErrorKind;

    /// The clap definition is consistent (no clashing names, valid defaults).
    #[test]
    fn definition_is_consistent() {
        Cli::command().debug_assert();
    }

    /// `--help` on the tool and on every command is a successful exit, not an error.
    #[test]
    fn help_is_a_successful_exit() {
        let commands: Vec<String> = Cli::command()
            .get_subcommands()
            .map(|c| c.get_name().to_owned())
            .collect();
        assert!(commands.len() >= 7, "{commands:?}");
        let mut argvs = vec![vec!["xtask".to_owned(), "--help".to_owned()]];
        for c in &commands {
            argvs.push(vec!["xtask".to_owned(), c.clone(), "--help".to_owned()]);
            argvs.push(vec!["xtask".to_owned(), "help".to_owned(), c.clone()]);
        }
        for argv in argvs {
            let err = Cli::try_parse_from(&argv).map(|_| ()).err();
            let err = err.unwrap_or_else(|| panic!("{argv:?} parsed as a run"));
            assert_eq!(err.kind(), ErrorKind::DisplayHelp, "{argv:?}");
            assert_eq!(err.exit_code(), 0, "{argv:?}");
        }
    }

    /// A mistyped command is a command-line error (exit 2) that suggests the right one.
    #[test]
    fn mistyped_command_suggests() {
        let err = Cli::try_parse_from(["xtask", "controlability-audit"]).err();
        let err = err.unwrap_or_else(|| panic!("accepted a mistyped command"));
        assert_eq!(err.kind(), ErrorKind::InvalidSubcommand);
        assert_eq!(err.exit_code(), 2);
        assert!(err.to_string().contains("controllability-audit"), "{err}");
        let err = Cli::try_parse_from(["xtask", "reproduce", "--chek"]).err();
        let err = err.unwrap_or_else(|| panic!("accepted a mistyped flag"));
        assert_eq!(err.kind(), ErrorKind::UnknownArgument);
        assert!(err.to_string().contains("--check"), "{err}");
    }

    /// No command: the help, as a command-line error.
    #[test]
    fn no_command_is_an_error() {
        let err = Cli::try_parse_from(["xtask"]).err();
        let err = err.unwrap_or_else(|| panic!("accepted no command"));
        assert_eq!(err.exit_code(), 2);
    }

    /// `--quiet` is global: before or after the command.
    #[test]
    fn quiet_is_global() -> Result<()> {
        for argv in [
            &["xtask", "--quiet", "soak"][..],
            &["xtask", "soak", "-q"],
            &[
                "xtask",
                "controllability-audit",
                "--quiet",
                "--samples",
                "10",
            ],
        ] {
            assert!(Cli::try_parse_from(argv)?.quiet, "{argv:?}");
        }
        assert!(!Cli::try_parse_from(["xtask", "soak"])?.quiet);
        Ok(())
    }
}
