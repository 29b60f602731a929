//! `chaplygin.track` and `chaplygin.Controller`: closed-loop tracking through
//! `chaplygin_api::track`. `track` runs the whole request (`track::run`, the command
//! line's `chaplygin track`); `Controller` is the same request's law on its own
//! (`track::StepController`), called in a Python loop as `u = controller(t, q)` around
//! any plant.

use crate::errors::{self, Stage};
use crate::results::{Ambient, stack};
use crate::shape;
use chaplygin_api::track::{ControllerKind, Request, StepController, TrackOut, TrackResponse};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1};
use pyo3::prelude::*;

/// A state and controls.
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A request dict read by the api (`track::Request::from_value`).
fn read(py: Python<'_>, request: &Bound<'_, PyAny>) -> PyResult<Request> {
    let value = crate::to_value(request)?;
    py.detach(|| Request::from_value(value))
        .map_err(|e| errors::raise(py, &e, Stage::Request))
}

/// The request's name of a controller kind.
fn kind_name(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Lqr => "lqr",
        ControllerKind::Geometric => "geometric",
        ControllerKind::OpenLoop => "open_loop",
        ControllerKind::Replan => "replan",
    }
}

/// `times`, `states`, `reference_states`, `errors`, `durations`, `controls`.
type Arrays = (
    Py<PyArray1<f64>>,
    Py<PyArray2<f64>>,
    Py<PyArray2<f64>>,
    Py<PyArray2<f64>>,
    Py<PyArray1<f64>>,
    Py<PyArray2<f64>>,
);

fn arrays<S: Ambient>(py: Python<'_>, out: &TrackOut<S>) -> PyResult<Arrays> {
    let d = out.error_names.len();
    let errors = shape::matrix(py, out.errors.concat(), out.errors.len(), d)?;
    let controls: Vec<f64> = out
        .segments
        .iter()
        .flat_map(|s| s.controls.values)
        .collect();
    Ok((
        PyArray1::from_vec(py, out.times.clone()).unbind(),
        stack(py, out.states.iter())?.unbind(),
        stack(py, out.reference_states.iter())?.unbind(),
        errors.unbind(),
        PyArray1::from_vec(py, out.segments.iter().map(|s| s.duration).collect()).unbind(),
        shape::matrix(py, controls, out.segments.len(), 2)?.unbind(),
    ))
}

/// A finished closed-loop run (`chaplygin track`'s response).
///
/// `times` (k,), `states` and `reference_states` (k, n) in the system's ambient order,
/// `errors` (k, d) (`e = local(q_ref, q)`, components `error_names`), the applied
/// controls `controls` (k - 1, 2) held for `durations` (k - 1,); `summary`,
/// `controller`, `gramian_singular_values`, `slips`; `to_dict()` the command line's
/// response.
#[pyclass(module = "chaplygin", name = "Tracking", frozen)]
pub(crate) struct TrackRun {
    response: TrackResponse,
    /// The control instants, shape (k,).
    #[pyo3(get)]
    times: Py<PyArray1<f64>>,
    /// The plant's state at each instant, shape (k, n).
    #[pyo3(get)]
    states: Py<PyArray2<f64>>,
    /// The reference's state at each instant, shape (k, n).
    #[pyo3(get)]
    reference_states: Py<PyArray2<f64>>,
    /// The error in the model's chart at each instant, shape (k, d).
    #[pyo3(get)]
    errors: Py<PyArray2<f64>>,
    /// The length of each control period, shape (k - 1,).
    #[pyo3(get)]
    durations: Py<PyArray1<f64>>,
    /// The controls the plant received in each period, shape (k - 1, 2).
    #[pyo3(get)]
    controls: Py<PyArray2<f64>>,
}

impl TrackRun {
    fn new(py: Python<'_>, run: chaplygin_api::track::Tracking) -> PyResult<Self> {
        let response = run.response;
        let (times, states, reference_states, errors, durations, controls) = match &response {
            TrackResponse::KnifeEdge(out) => arrays(py, out)?,
            TrackResponse::RollingDisk(out) => arrays(py, out)?,
            TrackResponse::RollingSphere(out) => arrays(py, out)?,
            TrackResponse::KnifeEdgeDynamic(out) => arrays(py, out)?,
        };
        Ok(Self {
            response,
            times,
            states,
            reference_states,
            errors,
            durations,
            controls,
        })
    }
}

/// Runs `$body` with `$o` the `TrackOut` of `$response`.
macro_rules! with_out {
    ($response:expr, $o:ident => $body:expr) => {
        match $response {
            TrackResponse::KnifeEdge($o) => $body,
            TrackResponse::RollingDisk($o) => $body,
            TrackResponse::RollingSphere($o) => $body,
            TrackResponse::KnifeEdgeDynamic($o) => $body,
        }
    };
}

#[pymethods]
impl TrackRun {
    /// The response as `chaplygin track` prints it, as Python objects.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.response)
    }

    /// The response as the JSON text `chaplygin track` prints (`--pretty` with
    /// `pretty=True`).
    #[pyo3(signature = (pretty = false))]
    fn to_json(&self, pretty: bool) -> PyResult<String> {
        crate::to_json(&self.response, pretty)
    }

    /// The controller that ran (`"lqr"`, `"geometric"`, `"open_loop"`).
    #[getter]
    fn controller(&self) -> &'static str {
        with_out!(&self.response, o => kind_name(o.controller))
    }

    /// `initial_error`, `final_error`, `rms_error`, `max_error`, `control_effort`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_out!(&self.response, o => crate::to_python(py, &o.summary))
    }

    /// The names of the error components (the columns of `errors`).
    #[getter]
    fn error_names(&self) -> Vec<&'static str> {
        with_out!(&self.response, o => o.error_names.clone())
    }

    /// The plant's start as integrated, shape (n,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, with_out!(&self.response, o => o.start.ambient()))
    }

    /// The applied controls as a `simulate` schedule (`duration`, `controls`).
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_out!(&self.response, o => crate::to_python(py, &o.segments))
    }

    /// The heading kicks `{"t", "angle"}` of the slip disturbance.
    #[getter]
    fn slips<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        with_out!(&self.response, o => crate::to_python(py, &o.slips))
    }

    /// LQR: the singular values of the reachability Gramian (None otherwise).
    #[getter]
    fn gramian_singular_values(&self) -> Option<Vec<f64>> {
        with_out!(&self.response, o => o.gramian_singular_values.clone())
    }

    fn __repr__(&self) -> String {
        with_out!(&self.response, o => format!(
            "Tracking(controller={}, periods={}, final_error={:e})",
            kind_name(o.controller),
            o.segments.len(),
            o.summary.final_error
        ))
    }
}

/// Runs a `track` request (a dict in the format of `chaplygin track`): the reference
/// integrated on the model, the controller built on it, the plant run in closed loop.
/// Raises `RequestError` (with `.field`), `IntegrationError`, `NonFiniteError`. The GIL
/// is released while it runs.
#[pyfunction]
pub(crate) fn track(py: Python<'_>, request: &Bound<'_, PyAny>) -> PyResult<TrackRun> {
    let request = read(py, request)?;
    let run = py
        .detach(|| chaplygin_api::track::run(&request))
        .map_err(|e| errors::raise(py, &e, Stage::Request))?;
    TrackRun::new(py, run)
}

/// The feedback law of a `track` request on its own: `controller(t, q)` returns the
/// controls (2,) to hold from time `t` on, given the measured ambient state `q` (n,).
///
/// Built from the request `chaplygin track` takes (the reference integrated on the
/// model and the law built on it, exactly as `track` builds them); the plant, the
/// disturbance and the loop are the caller's. `start` is the plant's start as `track`
/// integrates it, `control_period` and `horizon` the request's.
#[pyclass(module = "chaplygin")]
pub(crate) struct Controller {
    inner: StepController,
}

#[pymethods]
impl Controller {
    #[new]
    fn new(py: Python<'_>, request: &Bound<'_, PyAny>) -> PyResult<Self> {
        let request = read(py, request)?;
        let inner = py
            .detach(|| StepController::new(&request))
            .map_err(|e| errors::raise(py, &e, Stage::Request))?;
        Ok(Self { inner })
    }

    /// The controls `u` (2,), in the order of `control_names`, to hold from `t` on given
    /// the measured ambient state `q` (n,). Raises `RequestError` for a `t` outside the
    /// reference (`.field` `"t"`), a non-finite `q` (`"q[i]"`) or a failure of the law.
    fn __call__<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = {
            let q = q.as_array();
            match q.as_slice() {
                Some(q) => self.inner.control(t, q),
                None => self.inner.control(t, &q.to_vec()),
            }
        };
        let u = u.map_err(|e| errors::raise(py, &e, Stage::Request))?;
        Ok(PyArray1::from_slice(py, &u))
    }

    /// The reference's state (n,) and controls (2,) at `t`.
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Pair<'py>> {
        let (q, u) = self
            .inner
            .reference(t)
            .map_err(|e| errors::raise(py, &e, Stage::Request))?;
        Ok((PyArray1::from_vec(py, q), PyArray1::from_slice(py, &u)))
    }

    /// The error `e = local(q_ref(t), q)` (d,) in the model's chart, as `track`
    /// reports it (components `error_names`).
    fn error<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = q.as_array().to_vec();
        let e = self
            .inner
            .error(t, &q)
            .map_err(|e| errors::raise(py, &e, Stage::Request))?;
        Ok(PyArray1::from_vec(py, e))
    }

    /// The plant's start as `track` integrates it (projected onto `Q` when the
    /// integrator projects), shape (n,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.start())
    }

    /// The law (`"lqr"`, `"geometric"`, `"open_loop"`).
    #[getter]
    fn kind(&self) -> &'static str {
        kind_name(self.inner.kind())
    }

    /// The request's control period.
    #[getter]
    fn control_period(&self) -> f64 {
        self.inner.control_period()
    }

    /// The request's horizon.
    #[getter]
    fn horizon(&self) -> f64 {
        self.inner.horizon()
    }

    /// The reference's duration (`t` may be asked in `[0, duration]`).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The control names, in the order of `u`.
    #[getter]
    fn control_names(&self) -> Vec<&'static str> {
        self.inner.control_names().to_vec()
    }

    /// The names of the ambient state coordinates, in the order of `q`.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.inner.state_names().to_vec()
    }

    /// The names of the error components.
    #[getter]
    fn error_names(&self) -> Vec<&'static str> {
        self.inner.error_names().to_vec()
    }

    /// LQR: the singular values of the reachability Gramian (None otherwise).
    #[getter]
    fn gramian_singular_values(&self) -> Option<Vec<f64>> {
        self.inner.gramian_singular_values().map(<[f64]>::to_vec)
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller({}, control_period={}, horizon={})",
            kind_name(self.inner.kind()),
            self.inner.control_period(),
            self.inner.horizon()
        )
    }
}
