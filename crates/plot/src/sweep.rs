//! The figure of an audit sweep: for each system of the sweep, the smallest, the 1% and
//! the median margin against the swept parameter on a log scale, the values where a
//! sample was rank deficient marked.

use crate::{Figure, Format, LogChart, Panel, PlotError, Series, write};
use chaplygin_api::audit::{AuditReport, series};
use std::path::Path;

/// One panel per system of `report` ([`series`]) that has `parameter`: the margins
/// (minimum, p01, median) against it, log scale, rank-deficient values marked.
///
/// # Errors
/// [`PlotError::Empty`] when no row has `parameter`.
pub fn sweep_figure(report: &AuditReport, parameter: &str) -> Result<Figure, PlotError> {
    let curves = series(report, parameter);
    if curves.is_empty() {
        return Err(PlotError::Empty(format!(
            "no row of the report has the parameter {parameter}"
        )));
    }
    let panels = curves
        .iter()
        .map(|c| {
            // A margin of 0 is drawn a decade below the smallest positive one.
            let floor = c
                .rows
                .iter()
                .filter_map(|(_, r)| r.margin_min)
                .filter(|m| *m > 0.0)
                .fold(1.0, f64::min)
                / 10.0;
            let curve =
                |label: &str, pick: fn(&chaplygin_api::audit::AuditRow) -> Option<f64>| Series {
                    label: label.to_owned(),
                    points: c
                        .rows
                        .iter()
                        .filter_map(|(x, r)| pick(r).map(|m| (*x, m)))
                        .collect(),
                };
            Panel::Log(LogChart {
                title: c.label.clone(),
                x_label: parameter.to_owned(),
                y_label: "margin s_min / s_max".to_owned(),
                series: vec![
                    curve("min", |r| r.margin_min),
                    curve("p01", |r| r.margin_p01),
                    curve("median", |r| r.margin_median),
                ],
                floor,
                marked: c
                    .rows
                    .iter()
                    .filter(|(_, r)| r.samples == 0 || r.verdicts.deficient > 0)
                    .map(|(x, _)| *x)
                    .collect(),
                marked_label: "deficient".to_owned(),
            })
        })
        .collect();
    Ok(Figure::column(panels, (900, 380)))
}

/// Whether [`write_sweep`] can write to `path`: a name ending in `.svg` or `.png` (to
/// check before a long sweep runs).
///
/// # Errors
/// [`PlotError::Format`] for any other name.
pub fn check_sweep_path(path: &Path) -> Result<(), PlotError> {
    match Format::of(path)? {
        Format::Svg | Format::Png => Ok(()),
        _ => Err(PlotError::Format {
            path: path.display().to_string(),
            hint: " (a sweep is drawn as a figure, .svg or .png)",
        }),
    }
}

/// Writes [`sweep_figure`] to `path` (`.svg` or `.png`).
///
/// # Errors
/// As [`sweep_figure`] and [`write`].
pub fn write_sweep(report: &AuditReport, parameter: &str, path: &Path) -> Result<(), PlotError> {
    write(&sweep_figure(report, parameter)?, path)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::render_svg;
    use chaplygin_api::audit::{AuditOptions, AuditRequest, SweepGrid, System, run};

    /// The ball's radius swept on the unit sphere: one panel, three curves, the equal
    /// radius marked.
    #[test]
    fn the_sweep_figure_marks_the_deficient_value() {
        let ball = System::from_json_text(
            r#"{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 1}"#,
            None,
        )
        .expect("system");
        let mut options = AuditOptions::default();
        options.samples = 20;
        let mut request = AuditRequest::new(vec![ball], options);
        let axis = "ball_radius=0.5,1,2".parse().expect("axis");
        request.sweep = Some(SweepGrid::new(vec![axis]).expect("grid"));
        let report = run(&request).expect("runs");
        let figure = sweep_figure(&report, "ball_radius").expect("figure");
        assert_eq!(figure.panels.len(), 1);
        let Panel::Log(chart) = &figure.panels[0] else {
            panic!("not a log chart");
        };
        assert_eq!(chart.marked, [1.0]);
        assert_eq!(chart.series.len(), 3);
        assert!(chart.series.iter().all(|s| s.points.len() == 3));
        let svg = render_svg(&figure).expect("renders");
        assert!(svg.contains("deficient") && svg.contains("ball_radius"));
        assert!(sweep_figure(&report, "disk_radius").is_err());
        assert!(check_sweep_path(Path::new("a.html")).is_err());
        assert!(check_sweep_path(Path::new("a.PNG")).is_ok());
    }
}
