//! `chaplygin._chaplygin`: the compiled half of the Python package `chaplygin`, a thin
//! layer over the one contract, `chaplygin-api`.
//!
//! A request comes in as a Python dict, becomes a `serde_json::Value` ([`to_value`]) and is
//! handed to the api's own entry points (`Request::from_value` and `simulate::run`,
//! `plan::Request::from_value` and `plan::run`, `brackets::load` with `brackets` /
//! `stlc`); nothing is checked here that the api does not check. Responses come back
//! through their `Serialize` impls (`to_dict()`, `to_json()`: the command line's JSON) and
//! as numpy arrays. Every [`ApiError`] becomes a `chaplygin.Error` subclass carrying the
//! api's one-line message and its field path. Long calls release the GIL.

mod audit;
mod bench;
mod errors;
mod reports;
mod results;
mod shape;
mod surface;
mod system;
mod track;
mod user;

use chaplygin_api::ApiError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

/// A Python object (dict with str keys, list, tuple, str, int, float, bool, None) as
/// JSON; anything else is a `TypeError` (the Python half turns numpy values, surfaces
/// and systems into these first). A non-finite float is `null`, as serde_json writes
/// it. Written out rather than through pythonize, whose checks against the
/// `collections.abc` classes cost about 2 us per value on every request.
fn to_value(object: &Bound<'_, PyAny>) -> PyResult<Value> {
    use pyo3::exceptions::PyTypeError;
    use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};
    if object.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = object.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(i) = object.cast::<PyInt>() {
        if let Ok(v) = i.extract::<i64>() {
            return Ok(Value::from(v));
        }
        return i.extract::<u64>().map(Value::from).map_err(|_| {
            PyTypeError::new_err(format!(
                "not a JSON-like object: the integer {i} is out of range"
            ))
        });
    }
    if let Ok(f) = object.cast::<PyFloat>() {
        return Ok(serde_json::Number::from_f64(f.value()).map_or(Value::Null, Value::Number));
    }
    if let Ok(s) = object.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = object.cast::<PyDict>() {
        let mut map = serde_json::Map::with_capacity(d.len());
        for (k, v) in d.iter() {
            let key = k.cast::<PyString>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "not a JSON-like object: a key {} that is not a str",
                    k.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string())
                ))
            })?;
            map.insert(key.to_str()?.to_owned(), to_value(&v)?);
        }
        return Ok(Value::Object(map));
    }
    if let Ok(l) = object.cast::<PyList>() {
        return l
            .iter()
            .map(|v| to_value(&v))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array);
    }
    if let Ok(t) = object.cast::<PyTuple>() {
        return t
            .iter()
            .map(|v| to_value(&v))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array);
    }
    let kind = object
        .get_type()
        .name()
        .map_or_else(|_| "?".to_owned(), |n| n.to_string());
    Err(PyTypeError::new_err(format!(
        "not a JSON-like object: a {kind}"
    )))
}

/// A `Serialize` value as a Python object: what `json.loads` of the command line's JSON
/// text gives (through `serde_json::Value`, so that arrays are lists, as in JSON).
fn to_python<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(value)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    pythonize::pythonize(py, &value).map_err(|e| {
        pyo3::exceptions::PyValueError::new_err(format!("cannot convert the response: {e}"))
    })
}

/// A `Serialize` value as the JSON text the command line prints (`--pretty` or not).
fn to_json<T: serde::Serialize>(value: &T, pretty: bool) -> PyResult<String> {
    let text = if pretty {
        serde_json::to_string_pretty(value)
    } else {
        serde_json::to_string(value)
    };
    text.map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}

/// Runs a `simulate` request (a dict in the format of `chaplygin simulate`).
///
/// Returns a `Simulation`: `t` of shape (k,), `states` of shape (k, n) in the system's
/// ambient order (`state_names` of its system class), and `to_dict()` / `to_json()`, the
/// command line's response. Raises `RequestError` (with `.field`) for a bad request,
/// `IntegrationError`, `NonFiniteError`. The GIL is released while it runs.
#[pyfunction]
fn simulate(py: Python<'_>, request: &Bound<'_, PyAny>) -> PyResult<results::Simulation> {
    let value = to_value(request)?;
    let run = py
        .detach(|| {
            let request = chaplygin_api::Request::from_value(value)?;
            chaplygin_api::simulate::run(&request)
        })
        .map_err(|e| errors::raise(py, &e, errors::Stage::Request))?;
    results::Simulation::new(py, run.response)
}

/// Plans a maneuver from a `plan` request (a dict in the format of `chaplygin plan`).
///
/// Returns a `Plan` (segments, waypoints and endpoints as numpy arrays, `to_dict()` /
/// `to_json()`, the command line's response). Raises `RequestError` for a malformed
/// request and `PlanError` (a `RequestError`) when the planner refuses or fails. The GIL
/// is released while it runs.
#[pyfunction]
fn plan(py: Python<'_>, request: &Bound<'_, PyAny>) -> PyResult<results::Plan> {
    let value = to_value(request)?;
    let request = py
        .detach(|| chaplygin_api::plan::Request::from_value(value))
        .map_err(|e| errors::raise(py, &e, errors::Stage::Request))?;
    let out = py
        .detach(|| chaplygin_api::plan::run(&request))
        .map_err(|e| errors::raise(py, &e, errors::Stage::Plan))?;
    results::Plan::new(py, out)
}

/// Whether `object` is a dict (a request or spec given inline) rather than a path.
fn is_dict(object: &Bound<'_, PyAny>) -> bool {
    object.cast::<PyDict>().is_ok()
}

/// The api's error for a value the api read, raised as its Python exception.
fn api_err(py: Python<'_>, e: &ApiError) -> PyErr {
    errors::raise(py, e, errors::Stage::Request)
}

/// The module.
#[pymodule]
fn _chaplygin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(reports::brackets, m)?)?;
    m.add_function(wrap_pyfunction!(reports::stlc, m)?)?;
    m.add_function(wrap_pyfunction!(audit::audit, m)?)?;
    m.add_function(wrap_pyfunction!(audit::merge, m)?)?;
    m.add_function(wrap_pyfunction!(track::track, m)?)?;
    m.add_function(wrap_pyfunction!(bench::_rust_seconds, m)?)?;
    m.add_class::<track::TrackRun>()?;
    m.add_class::<track::Controller>()?;
    m.add_class::<audit::AuditReport>()?;
    m.add_class::<results::Simulation>()?;
    m.add_class::<results::Plan>()?;
    m.add_class::<reports::BracketsReport>()?;
    m.add_class::<reports::StlcReport>()?;
    m.add_class::<surface::Surface>()?;
    system::register(m)?;
    Ok(())
}
