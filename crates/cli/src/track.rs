//! `chaplygin track`: read the request, run it through `chaplygin_api::track`, print the
//! response and, with `--plot`, draw it with `chaplygin_plot::TrackPlot`.

use crate::{Failure, json, print, read_input};
use chaplygin_api::track;
use chaplygin_plot::{Format, TrackPlot};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub(crate) struct TrackArgs {
    /// The request: a JSON file, or `-` for standard input.
    #[arg(value_name = "REQUEST.json")]
    request: String,
    /// Indent the response JSON.
    #[arg(long)]
    pretty: bool,
    /// Also draw the run into FILE (SVG, or PNG if it ends in .png): the reference and
    /// the actual path of the contact point, log10 |e| and the error components against
    /// time, and the applied controls. A tracking run has no interactive view (.html).
    #[arg(long, value_name = "FILE", value_parser = figure_path)]
    plot: Option<PathBuf>,
}

/// `--plot`: an SVG or PNG file name (refused before the run, as `--plot` elsewhere).
fn figure_path(text: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(text);
    match Format::of(&path).map_err(|e| e.to_string())? {
        Format::Svg | Format::Png => Ok(path),
        _ => Err(format!(
            "{text:?}: a tracking run is a figure of panels, written as .svg or .png (it has no interactive view)"
        )),
    }
}

pub(crate) fn run(args: &TrackArgs) -> Result<(), Failure> {
    let request = track::Request::from_json_text(&read_input(&args.request)?)?;
    let tracking = track::run(&request)?;
    let text = json(&tracking.response, args.pretty)?;
    if let Some(path) = &args.plot {
        let figure = TrackPlot {
            surface: &request.surface,
            tracking: &tracking,
        }
        .overview();
        chaplygin_plot::write(&figure, path)?;
    }
    print(&text)
}
