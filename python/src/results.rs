//! The results of `simulate` and `plan`: the api's typed responses, kept as they are (for
//! `to_dict()` / `to_json()`), with their states as numpy arrays in the systems' ambient
//! order (`KnifeEdgeState::to_vector` and its siblings).

use crate::shape;
use chaplygin_api::output::Response;
use chaplygin_api::plan::{PlanOut, StateOut};
use chaplygin_api::simulate::SimulateResponse;
use chaplygin_api::state::{
    BallGravityJson, KnifeEdgeDynamicJson, KnifeEdgeJson, RollingDiskJson,
    RollingSphereDynamicJson, RollingSphereJson,
};
use chaplygin_systems::{
    BallGravityState, KnifeEdgeDynamicState, KnifeEdgeState, RollingDiskState,
    RollingSphereDynamicState, RollingSphereState,
};
use nalgebra::{Matrix3, RowVector3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

/// A response state as the system's ambient state vector.
pub(crate) trait Ambient {
    /// The components, in the order of the system's `state_names`.
    fn ambient(&self) -> Vec<f64>;
}

impl Ambient for KnifeEdgeJson {
    fn ambient(&self) -> Vec<f64> {
        KnifeEdgeState {
            x: Vector3::from(self.x),
            heading: Vector3::from(self.heading),
        }
        .to_vector()
        .as_slice()
        .to_vec()
    }
}

impl Ambient for RollingDiskJson {
    fn ambient(&self) -> Vec<f64> {
        RollingDiskState {
            x: Vector3::from(self.x),
            heading: Vector3::from(self.heading),
            roll_rate: self.roll_rate,
            steer_rate: self.steer_rate,
        }
        .to_vector()
        .as_slice()
        .to_vec()
    }
}

impl Ambient for RollingSphereJson {
    fn ambient(&self) -> Vec<f64> {
        let rows = self.attitude.map(RowVector3::from);
        RollingSphereState {
            x: Vector3::from(self.x),
            attitude: Matrix3::from_rows(&rows),
            gamma: Vector3::from(self.frame.gamma),
            sigma: Vector3::from(self.frame.sigma),
        }
        .to_vector()
        .as_slice()
        .to_vec()
    }
}

impl Ambient for KnifeEdgeDynamicJson {
    fn ambient(&self) -> Vec<f64> {
        KnifeEdgeDynamicState {
            x: Vector3::from(self.x),
            heading: Vector3::from(self.heading),
            speed: self.speed,
            turn_rate: self.turn_rate,
        }
        .to_vector()
        .as_slice()
        .to_vec()
    }
}

impl Ambient for RollingSphereDynamicJson {
    fn ambient(&self) -> Vec<f64> {
        let ball = &self.ball;
        let rows = ball.attitude.map(RowVector3::from);
        RollingSphereDynamicState {
            x: Vector3::from(ball.x),
            attitude: Matrix3::from_rows(&rows),
            gamma: Vector3::from(ball.frame.gamma),
            sigma: Vector3::from(ball.frame.sigma),
            omega1: self.omega1,
            omega2: self.omega2,
        }
        .to_vector()
        .as_slice()
        .to_vec()
    }
}

impl Ambient for BallGravityJson {
    fn ambient(&self) -> Vec<f64> {
        let rows = self.attitude.map(RowVector3::from);
        BallGravityState {
            x: Vector3::from(self.x),
            attitude: Matrix3::from_rows(&rows),
            angular_velocity: Vector3::from(self.angular_velocity),
        }
        .to_vector()
        .as_slice()
        .to_vec()
    }
}

impl Ambient for StateOut {
    fn ambient(&self) -> Vec<f64> {
        match self {
            Self::KnifeEdge(s) => s.ambient(),
            Self::RollingDisk(s) => s.ambient(),
            Self::RollingSphere(s) => s.ambient(),
            Self::KnifeEdgeDynamic(s) => s.ambient(),
            Self::RollingSphereDynamic(s) => s.ambient(),
        }
    }
}

/// States as a (k, n) array.
pub(crate) fn stack<'py, 'a, S: Ambient + 'a>(
    py: Python<'py>,
    states: impl Iterator<Item = &'a S>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = states.map(Ambient::ambient).collect();
    let n = rows.first().map_or(0, Vec::len);
    shape::matrix(py, rows.concat(), rows.len(), n)
}

/// `t`, `states` and `segment_ends` of a response.
type Arrays = (Py<PyArray1<f64>>, Py<PyArray2<f64>>, Py<PyArray2<f64>>);

/// The arrays of one system's response.
fn arrays<S: Ambient>(py: Python<'_>, r: &Response<S>) -> PyResult<Arrays> {
    let t: Vec<f64> = r.trajectory.iter().map(|p| p.t).collect();
    let states = stack(py, r.trajectory.iter().map(|p| &p.state))?;
    let ends = stack(py, r.segment_ends.iter())?;
    Ok((
        PyArray1::from_vec(py, t).unbind(),
        states.unbind(),
        ends.unbind(),
    ))
}

/// A finished `simulate` run.
///
/// `t` (k,) and `states` (k, n) are the response's trajectory (every `sample_dt` plus
/// every segment end; without `sample_dt`, the start and every segment end), `states`
/// in the system's ambient order; `segment_ends` (m, n); `steps`, `rejected_steps`,
/// `evaluations`; `to_dict()` the command line's response.
#[pyclass(module = "chaplygin", frozen)]
pub(crate) struct Simulation {
    response: SimulateResponse,
    /// The sample times, shape (k,).
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// The sampled states, shape (k, n).
    #[pyo3(get)]
    states: Py<PyArray2<f64>>,
    /// The state at the end of each segment, shape (m, n).
    #[pyo3(get)]
    segment_ends: Py<PyArray2<f64>>,
}

impl Simulation {
    /// The arrays of `response`.
    pub(crate) fn new(py: Python<'_>, response: SimulateResponse) -> PyResult<Self> {
        let (t, states, segment_ends) = match &response {
            SimulateResponse::KnifeEdge(r) => arrays(py, r)?,
            SimulateResponse::RollingDisk(r) => arrays(py, r)?,
            SimulateResponse::RollingSphere(r) => arrays(py, r)?,
            SimulateResponse::KnifeEdgeDynamic(r) => arrays(py, r)?,
            SimulateResponse::RollingSphereDynamic(r) => arrays(py, r)?,
            SimulateResponse::BallGravity(r) => arrays(py, &r.run)?,
        };
        Ok(Self {
            response,
            t,
            states,
            segment_ends,
        })
    }

    /// The counters of the run.
    fn counts(&self) -> (usize, usize, usize) {
        match &self.response {
            SimulateResponse::KnifeEdge(r) => (r.steps, r.rejected_steps, r.evaluations),
            SimulateResponse::RollingDisk(r) => (r.steps, r.rejected_steps, r.evaluations),
            SimulateResponse::RollingSphere(r) => (r.steps, r.rejected_steps, r.evaluations),
            SimulateResponse::KnifeEdgeDynamic(r) => (r.steps, r.rejected_steps, r.evaluations),
            SimulateResponse::RollingSphereDynamic(r) => (r.steps, r.rejected_steps, r.evaluations),
            SimulateResponse::BallGravity(r) => {
                (r.run.steps, r.run.rejected_steps, r.run.evaluations)
            }
        }
    }
}

#[pymethods]
impl Simulation {
    /// The response as `chaplygin simulate` prints it, as Python objects.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.response)
    }

    /// The response as the JSON text `chaplygin simulate` prints (`--pretty` with
    /// `pretty=True`).
    #[pyo3(signature = (pretty = false))]
    fn to_json(&self, pretty: bool) -> PyResult<String> {
        crate::to_json(&self.response, pretty)
    }

    /// The final state, shape (n,).
    #[getter]
    fn final_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(
            py,
            match &self.response {
                SimulateResponse::KnifeEdge(r) => r.final_state.ambient(),
                SimulateResponse::RollingDisk(r) => r.final_state.ambient(),
                SimulateResponse::RollingSphere(r) => r.final_state.ambient(),
                SimulateResponse::KnifeEdgeDynamic(r) => r.final_state.ambient(),
                SimulateResponse::RollingSphereDynamic(r) => r.final_state.ambient(),
                SimulateResponse::BallGravity(r) => r.run.final_state.ambient(),
            },
        )
    }

    /// Accepted steps.
    #[getter]
    fn steps(&self) -> usize {
        self.counts().0
    }

    /// Rejected steps (adaptive methods).
    #[getter]
    fn rejected_steps(&self) -> usize {
        self.counts().1
    }

    /// Vector-field evaluations.
    #[getter]
    fn evaluations(&self) -> usize {
        self.counts().2
    }

    /// The ball under gravity's energy `(start, final, max_change)` (as the response's
    /// `"energy"`); `None` for the other systems, which have no energy.
    #[getter]
    fn energy(&self) -> Option<(f64, f64, f64)> {
        match &self.response {
            SimulateResponse::BallGravity(r) => {
                Some((r.energy.start, r.energy.final_energy, r.energy.max_change))
            }
            _ => None,
        }
    }

    fn __repr__(&self) -> String {
        let (steps, _, _) = self.counts();
        format!("Simulation(samples={}, steps={steps})", self.sample_count())
    }
}

impl Simulation {
    fn sample_count(&self) -> usize {
        match &self.response {
            SimulateResponse::KnifeEdge(r) => r.trajectory.len(),
            SimulateResponse::RollingDisk(r) => r.trajectory.len(),
            SimulateResponse::RollingSphere(r) => r.trajectory.len(),
            SimulateResponse::KnifeEdgeDynamic(r) => r.trajectory.len(),
            SimulateResponse::RollingSphereDynamic(r) => r.trajectory.len(),
            SimulateResponse::BallGravity(r) => r.run.trajectory.len(),
        }
    }
}

/// A planned maneuver (`chaplygin plan`'s response).
///
/// `durations` (m,), `waypoints` (m, n) (the state after each segment), `final_state`,
/// `start`, `goal` (n,) as numpy arrays in the system's ambient order; `segments`,
/// `error`, `flags`, `info` as the command line writes them; `to_dict()` the whole
/// response.
#[pyclass(module = "chaplygin", frozen)]
pub(crate) struct Plan {
    out: PlanOut,
    /// The segment durations, shape (m,).
    #[pyo3(get)]
    durations: Py<PyArray1<f64>>,
    /// The state after each segment, shape (m, n).
    #[pyo3(get)]
    waypoints: Py<PyArray2<f64>>,
}

impl Plan {
    /// The arrays of `out`.
    pub(crate) fn new(py: Python<'_>, out: PlanOut) -> PyResult<Self> {
        let durations = out.segments.iter().map(|s| s.duration).collect();
        let waypoints = stack(py, out.waypoints.iter())?.unbind();
        Ok(Self {
            durations: PyArray1::from_vec(py, durations).unbind(),
            waypoints,
            out,
        })
    }
}

#[pymethods]
impl Plan {
    /// The response as `chaplygin plan` prints it, as Python objects.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.out)
    }

    /// The response as the JSON text `chaplygin plan` prints (`--pretty` with
    /// `pretty=True`).
    #[pyo3(signature = (pretty = false))]
    fn to_json(&self, pretty: bool) -> PyResult<String> {
        crate::to_json(&self.out, pretty)
    }

    /// The segments (`duration`, `controls`, `label`), a `simulate` schedule as it is.
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.out.segments)
    }

    /// The state reached by integrating the segments from `start`, shape (n,).
    #[getter]
    fn final_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.out.final_state.ambient())
    }

    /// The start planned from (after any projection), shape (n,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.out.start.ambient())
    }

    /// The goal planned to (after any projection), shape (n,).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.out.goal.ambient())
    }

    /// The terminal error of the integrated plan (`position`, and `heading`,
    /// `attitude` or `rest` where they apply).
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.out.error)
    }

    /// Null steps, choices, projections.
    #[getter]
    fn flags(&self) -> Vec<String> {
        self.out.flags.clone()
    }

    /// The planner used, the path length, the ball's slip turns and twist angle, the
    /// hyperboloid's ruling family, the other planner's route.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.out.info)
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan(segments={}, position_error={:e})",
            self.out.segments.len(),
            self.out.error.position
        )
    }
}
