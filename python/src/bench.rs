//! `_rust_seconds`: the time of an api call alone, measured in Rust, so that a benchmark
//! can subtract it from the same call made through Python (`python/benchmarks/`): the
//! request read by the api and run, repeated, without Python in the loop.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::time::Instant;

/// The seconds of each of `calls` calls of `command` (`"simulate"` or `"plan"`) on
/// `request` (a dict): `from_value` and `run`, each call timed alone (the request copied
/// before the clock starts); the GIL is released meanwhile.
#[pyfunction]
pub(crate) fn _rust_seconds(
    py: Python<'_>,
    command: &str,
    request: &Bound<'_, PyAny>,
    calls: usize,
) -> PyResult<Vec<f64>> {
    let value = crate::to_value(request)?;
    let once: fn(serde_json::Value) -> Result<(), chaplygin_api::ApiError> = match command {
        "simulate" => |v| {
            let request = chaplygin_api::Request::from_value(v)?;
            chaplygin_api::simulate::run(&request).map(|_| ())
        },
        "plan" => |v| {
            let request = chaplygin_api::plan::Request::from_value(v)?;
            chaplygin_api::plan::run(&request).map(|_| ())
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "command: {other:?} is not \"simulate\" or \"plan\""
            )));
        }
    };
    py.detach(|| {
        (0..calls.max(1))
            .map(|_| {
                let v = value.clone();
                let start = Instant::now();
                once(v)?;
                Ok(start.elapsed().as_secs_f64())
            })
            .collect::<Result<Vec<f64>, _>>()
    })
    .map_err(|e| crate::api_err(py, &e))
}
