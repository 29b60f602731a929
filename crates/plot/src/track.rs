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

    /// `log10 |e|` against time (a zero error is not drawn).
    pub fn error_norm(&self) -> TimeChart {
        let t = self.tracking;
        let points = t
            .times
            .iter()
            .zip(&t.errors)
            .map(|(t, e)| (*t, e.iter().map(|c| c * c).sum::<f64>().sqrt().log10()))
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
