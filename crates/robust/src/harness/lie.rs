//! The `lie_commands` harness: `brackets`, `stlc`, `growth` and the audit as their
//! command lines run them, on any spec and any option values.
//!
//! An input is text: its first line is the command line after `chaplygin`
//! (`stlc --depth 3 --at x=0.1 --at y=2`, split at white space and read by the same
//! clap definitions as the binary's), the rest is the spec (a system file or a built-in
//! system request). The property: clap refuses the command line, or the spec or an
//! option is refused with a one-line error, or the report is not empty, serialises, and
//! its text holds no non-finite number (`NaN`, `inf`: the JSON cannot tell a NaN from an
//! absent value, both are `null`, so the text is what is checked).

use super::check_error;
use crate::Violation;
use chaplygin_api::audit::{self, AuditRequest, CommandOptions, System};
use chaplygin_api::brackets::{self, Options};
use chaplygin_api::growth;
use clap::Parser;
use serde::Serialize;

const T: &str = "lie_commands";

/// The work bound of one input, part 1: the most brackets a depth may give (the
/// commands' own limit, lowered from 100 000, so that the Witt-count refusal is what a
/// deep request meets and every analysis ends in milliseconds).
pub const LIE_MAX_BRACKETS: u64 = 400;
/// Part 2: the most samples of an audit or a growth run (more are lowered to this).
pub const LIE_MAX_SAMPLES: usize = 16;

/// The command lines of the four commands, as the binary defines them.
#[derive(Debug, Parser)]
#[command(name = "chaplygin", no_binary_name = true)]
enum Command {
    Brackets(Lie),
    Stlc(Lie),
    Growth {
        #[command(flatten)]
        options: growth::Options,
    },
    Audit {
        #[command(flatten)]
        options: CommandOptions,
    },
}

#[derive(Debug, clap::Args)]
struct Lie {
    #[command(flatten)]
    options: Options,
}

/// The limit `given` lowered to the work bound.
fn bounded(given: Option<u64>) -> Option<u64> {
    Some(given.map_or(LIE_MAX_BRACKETS, |n| n.min(LIE_MAX_BRACKETS)))
}

/// Whether `text` holds `NaN`, `inf` or `-inf` as a word (how Rust prints a non-finite
/// `f64`).
fn non_finite_word(text: &str) -> bool {
    text.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .any(|word| word == "NaN" || word == "inf")
}

/// A report that serialises, with a text that is not empty and holds no non-finite
/// number.
fn check_report<R: Serialize + std::fmt::Display>(
    input: &str,
    report: &R,
) -> Result<(), Violation> {
    serde_json::to_string(report)
        .map_err(|e| Violation::new(T, format!("report does not serialise ({e}) for {input:?}")))?;
    let text = report.to_string();
    if text.trim().is_empty() || non_finite_word(&text) {
        return Err(Violation::new(
            T,
            format!("report text {text:.300?} for {input:?}"),
        ));
    }
    Ok(())
}

/// The harness.
pub fn lie_commands(data: &[u8]) -> Result<(), Violation> {
    let Ok(input) = std::str::from_utf8(data) else {
        return Ok(());
    };
    let (line, spec_text) = input.split_once('\n').unwrap_or((input, ""));
    let Ok(command) = Command::try_parse_from(line.split_whitespace()) else {
        return Ok(());
    };
    let outcome = match command {
        Command::Brackets(Lie { mut options }) | Command::Stlc(Lie { mut options }) => {
            let stlc = line.split_whitespace().next() == Some("stlc");
            options.common.max_brackets = bounded(options.common.max_brackets);
            brackets::load(spec_text, "fuzz").and_then(|spec| {
                if stlc {
                    brackets::stlc(&spec, &options).map(|r| check_report(input, &r))
                } else {
                    brackets::brackets(&spec, &options).map(|r| {
                        if r.brackets.is_empty() {
                            return Err(Violation::new(T, format!("no brackets for {input:?}")));
                        }
                        check_report(input, &r)
                    })
                }
            })
        }
        Command::Growth { mut options } => {
            options.common.max_brackets = bounded(options.common.max_brackets);
            options.samples = Some(
                options
                    .samples
                    .map_or(LIE_MAX_SAMPLES, |n| n.min(LIE_MAX_SAMPLES)),
            );
            brackets::load(spec_text, "fuzz")
                .and_then(|spec| growth::growth(&spec, &options))
                .map(|r| check_report(input, &r))
        }
        Command::Audit { mut options } => {
            options.max_brackets = bounded(options.max_brackets);
            options.samples = options.samples.min(LIE_MAX_SAMPLES);
            System::from_json_text(spec_text, Some("fuzz")).and_then(|system| {
                let request = AuditRequest::new(vec![system], options.options());
                audit::run(&request).map(|report| {
                    if let Some(row) = report.rows.iter().find(|r| r.samples == 0) {
                        return Err(Violation::new(
                            T,
                            format!("row {} with no samples for {input:?}", row.label()),
                        ));
                    }
                    if report.rows.is_empty() {
                        return Err(Violation::new(T, format!("no rows for {input:?}")));
                    }
                    check_report(input, &report)
                })
            })
        }
    };
    match outcome {
        Ok(checked) => checked,
        Err(e) => check_error(T, input, &e),
    }
}
