//! The response of `chaplygin simulate`:
//! `{"final", "segment_ends", "trajectory", "residuals", "max_residuals", "steps",
//! "rejected_steps", "evaluations"}`, with every state in its system's JSON format
//! ([`crate::state`]) and no non-finite number anywhere.

use crate::error::ApiError;
use crate::state::StateJson;
use chaplygin_integrator::{Sample, Trajectory};
use chaplygin_systems::Residuals;
use nalgebra::SVector;
use serde::Serialize;

/// The constraint residuals, by name; a residual that does not apply is left out.
///
/// - `phi`: `|phi(x)|`, the contact point on the surface, in the units of `phi`;
/// - `surface_distance`: the same as a relative distance,
///   `|phi| / (|grad phi| max(|x|, L))` (what the on-`Q` check compares);
/// - `heading_norm`, `heading_tangent`: `||gamma| - 1|`, `|n(x) . gamma|` (knife edge,
///   rolling disk);
/// - `frame_norm`, `frame_tangent`: the largest of `||gamma| - 1|`, `||sigma| - 1|`, and
///   of `|n . gamma|`, `|n . sigma|` (rolling sphere);
/// - `frame_orthogonality`: `|gamma . sigma|` (rolling sphere);
/// - `rotation`: `||R^T R - I||_F` (rolling sphere; at least 2 for a reflection).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResidualsJson {
    /// `|phi(x)|`.
    pub phi: f64,
    /// `|phi| / (|grad phi| max(|x|, L))`.
    pub surface_distance: f64,
    /// `||gamma| - 1|`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_norm: Option<f64>,
    /// `|n . gamma|`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_tangent: Option<f64>,
    /// `max(||gamma| - 1|, ||sigma| - 1|)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_norm: Option<f64>,
    /// `max(|n . gamma|, |n . sigma|)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_tangent: Option<f64>,
    /// `|gamma . sigma|`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_orthogonality: Option<f64>,
    /// `||R^T R - I||_F`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation: Option<f64>,
}

impl ResidualsJson {
    /// Names the residuals of a system with a heading (`has_frame = false`) or a frame.
    pub fn new(r: &Residuals, has_frame: bool) -> Self {
        let (heading, frame) = if has_frame {
            ((None, None), (r.unit, r.tangent))
        } else {
            ((r.unit, r.tangent), (None, None))
        };
        Self {
            phi: r.surface,
            surface_distance: r.surface_distance,
            heading_norm: heading.0,
            heading_tangent: heading.1,
            frame_norm: frame.0,
            frame_tangent: frame.1,
            frame_orthogonality: r.frame,
            rotation: r.rotation,
        }
    }

    fn values(&self) -> impl Iterator<Item = f64> {
        [
            Some(self.phi),
            Some(self.surface_distance),
            self.heading_norm,
            self.heading_tangent,
            self.frame_norm,
            self.frame_tangent,
            self.frame_orthogonality,
            self.rotation,
        ]
        .into_iter()
        .flatten()
    }
}

/// A trajectory sample: the time and the state's fields side by side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point<S> {
    /// The time.
    pub t: f64,
    /// The state.
    #[serde(flatten)]
    pub state: S,
}

/// The whole response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Response<S> {
    /// The state at the end of the schedule.
    #[serde(rename = "final")]
    pub final_state: S,
    /// The state at the end of each segment.
    pub segment_ends: Vec<S>,
    /// The samples (every `sample_dt` plus every segment end; without `sample_dt`, the
    /// start and every segment end).
    pub trajectory: Vec<Point<S>>,
    /// The residuals of the final state.
    pub residuals: ResidualsJson,
    /// The largest residual of each kind at any step.
    pub max_residuals: ResidualsJson,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (adaptive methods).
    pub rejected_steps: usize,
    /// Vector-field evaluations.
    pub evaluations: usize,
}

fn finite<const N: usize>(q: &SVector<f64, N>, what: &str, t: f64) -> Result<(), ApiError> {
    if q.iter().all(|c| c.is_finite()) && t.is_finite() {
        Ok(())
    } else {
        Err(ApiError::NonFinite {
            what: what.to_owned(),
            t,
        })
    }
}

/// Builds the response from a trajectory that started at `q0`; `segment_times` are the
/// times at which the segments end (for the trajectory when nothing was sampled).
pub fn response<S: StateJson<N>, const N: usize>(
    trajectory: &Trajectory<N>,
    q0: &SVector<f64, N>,
    segment_times: &[f64],
    has_frame: bool,
) -> Result<Response<S>, ApiError> {
    let t_end = segment_times.last().copied().unwrap_or(0.0);
    finite(&trajectory.final_state, "final", t_end)?;
    for (i, (q, t)) in trajectory
        .segment_ends
        .iter()
        .zip(segment_times)
        .enumerate()
    {
        finite(q, &format!("segment_ends[{i}]"), *t)?;
    }
    let samples: Vec<Sample<N>> = if trajectory.samples.is_empty() {
        std::iter::once(Sample { t: 0.0, state: *q0 })
            .chain(
                trajectory
                    .segment_ends
                    .iter()
                    .zip(segment_times)
                    .map(|(q, t)| Sample { t: *t, state: *q }),
            )
            .collect()
    } else {
        trajectory.samples.clone()
    };
    for (i, s) in samples.iter().enumerate() {
        finite(&s.state, &format!("trajectory[{i}]"), s.t)?;
    }
    let residuals = ResidualsJson::new(&trajectory.residuals, has_frame);
    let max_residuals = ResidualsJson::new(&trajectory.max_residuals, has_frame);
    if residuals
        .values()
        .chain(max_residuals.values())
        .any(|r| !r.is_finite())
    {
        return Err(ApiError::NonFinite {
            what: "residuals".to_owned(),
            t: t_end,
        });
    }
    Ok(Response {
        final_state: S::from_state(&trajectory.final_state),
        segment_ends: trajectory.segment_ends.iter().map(S::from_state).collect(),
        trajectory: samples
            .iter()
            .map(|s| Point {
                t: s.t,
                state: S::from_state(&s.state),
            })
            .collect(),
        residuals,
        max_residuals,
        steps: trajectory.steps,
        rejected_steps: trajectory.rejected_steps,
        evaluations: trajectory.evaluations,
    })
}
