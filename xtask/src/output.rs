//! Options naming an output file (`--json OUT`): a file name, never `-`. Standard output
//! carries each command's report, so `-` there is refused rather than read as a file
//! named `-` or mixed into the report (the same rule as `chaplygin --plot`).

use std::path::PathBuf;

/// The value parser of an output-file option.
pub(crate) fn file(text: &str) -> Result<PathBuf, String> {
    match text {
        "-" => Err(
            "`-` is not accepted: the report is on standard output; give a file name".to_owned(),
        ),
        "" => Err("the file name is empty".to_owned()),
        _ => Ok(PathBuf::from(text)),
    }
}
