//! The figure of a closed-loop run (`chaplygin track --plot`): the reference and the
//! actual path of the contact point, the error against time and the applied controls.

use super::{Figure, Panel, PathChart, Series, TimeChart};
use chaplygin_api::track::Tracking;
use chaplygin_geometry::AnySurface;

/// A closed-loop run to plot, on the model's surface.
#[derive(Debug, Clone, Copy)]
pub struct TrackPlot<'a> {
    /// The model's surface (the wire-frame drawn under the paths).
    pub surface: &'a AnySurface,
    /// The run.
    pub tracking: &'a Tracking,
}

impl TrackPlot<'_> {
    /// The actual path over the reference's, with the start and the end marked.
    pub fn path(&self) -> PathChart {
        let t = self.tracking;
        PathChart {
            title: "Reference and actual path".to_owned(),
            surface: self.surface.clone(),
            start: t.actual_path.first().copied().unwrap_or_default(),
            goal: t.actual_path.last().copied().unwrap_or_default(),
            goal_label: "end".to_owned(),
            path: t.actual_path.clone(),
            reference: t.reference_path.clone(),
            switches: Vec::new(),
            body_axes: Vec::new(),
        }
    }

    /// `log10 |e|` over the tracked components (the summary's norm: the ball's frame
    /// angle, a gauge, left out) against time (a zero error is not drawn).
    pub fn error_norm(&self) -> TimeChart {
        let t = self.tracking;
        let points = t
            .times
            .iter()
            .zip(&t.error_norms)
            .map(|(t, e)| (*t, e.log10()))
            .collect();
        TimeChart {
            title: "Tracking error".to_owned(),
            y_label: "log₁₀ |e|".to_owned(),
            series: vec![Series {
                label: "|e|".to_owned(),
                points,
            }],
            switch_times: Vec::new(),
        }
    }

    /// The components of `e` against time.
    pub fn error_components(&self) -> TimeChart {
        let t = self.tracking;
        let series = t
            .error_names
            .iter()
            .enumerate()
            .map(|(k, name)| Series {
                label: (*name).replace('_', " "),
                points: t
                    .times
                    .iter()
                    .zip(&t.errors)
                    .map(|(t, e)| (*t, e.get(k).copied().unwrap_or(f64::NAN)))
                    .collect(),
            })
            .collect();
        TimeChart {
            title: "Error components".to_owned(),
            y_label: "e".to_owned(),
            series,
            switch_times: Vec::new(),
        }
    }

    /// The applied controls as step curves.
    pub fn controls(&self) -> TimeChart {
        let t = self.tracking;
        let series = t
            .control_names
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let mut time = 0.0;
                let mut points = Vec::with_capacity(2 * t.schedule.len());
                for s in &t.schedule {
                    let value = s.controls.get(k).copied().unwrap_or(f64::NAN);
                    points.push((time, value));
                    time += s.duration;
                    points.push((time, value));
                }
                Series {
                    label: (*name).replace('_', " "),
                    points,
                }
            })
            .collect();
        TimeChart {
            title: "Applied controls".to_owned(),
            y_label: "u".to_owned(),
            series,
            switch_times: Vec::new(),
        }
    }

    /// The four panels, two columns.
    pub fn overview(&self) -> Figure {
        Figure {
            panels: vec![
                Panel::Path(self.path()),
                Panel::Time(self.error_norm()),
                Panel::Time(self.error_components()),
                Panel::Time(self.controls()),
            ],
            columns: 2,
            panel_size: (640, 420),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use chaplygin_api::track::{Request, run};

    /// The error panel draws the norm the summary reports: for the ball, without its
    /// frame angle (which grows to about 0.1 on this loop while the tracked error ends
    /// near 1e-3).
    #[test]
    fn the_error_panel_is_the_summarys_norm() -> Result<(), Box<dyn std::error::Error>> {
        let text = include_str!("../../../examples/track_rolling_sphere_radius.json");
        let tracking = run(&Request::from_json_text(text)?)?;
        let surface = AnySurface::from(chaplygin_geometry::Sphere::centered(1.0)?);
        let chart = TrackPlot {
            surface: &surface,
            tracking: &tracking,
        }
        .error_norm();
        let drawn = chart.series.first().and_then(|s| s.points.last()).copied();
        let last = tracking.errors.last().ok_or("no errors")?;
        let full = last.iter().map(|c| c * c).sum::<f64>().sqrt();
        let chaplygin_api::track::TrackResponse::RollingSphere(out) = &tracking.response else {
            return Err("not a ball's run".into());
        };
        let final_error = out.summary.final_error;
        assert_eq!(drawn.map(|(_, y)| y), Some(final_error.log10()));
        // The gauge is what the norm leaves out: the full error is far larger here.
        assert!(full > 10.0 * final_error, "{full:e} vs {final_error:e}");
        Ok(())
    }
}
