//! `chaplygin growth`: the growth vector, the degree of nonholonomy and whether the point
//! is regular (`chaplygin_api::growth`), as text or JSON.

use crate::{Failure, json, print, read_input};
use chaplygin_api::brackets;
use chaplygin_api::growth::{self, Options};

#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The spec: a system file or a built-in system request, or `-` for standard input.
    #[arg(value_name = "SPEC.json")]
    spec: String,
    #[command(flatten)]
    options: Options,
}

pub(crate) fn run(args: &Args) -> Result<(), Failure> {
    let text = read_input(&args.spec)?;
    let source = if args.spec == "-" {
        "standard input"
    } else {
        &args.spec
    };
    let spec = brackets::load(&text, source)?;
    let report = growth::growth(&spec, &args.options)?;
    let out = if args.options.common.json {
        json(&report, true)?
    } else {
        report.to_string()
    };
    print(&out)
}
