//! The exceptions: one base class `chaplygin.Error`, a subclass per kind of failure, each
//! carrying the api's one-line message (what the command line prints) and, as `.field`,
//! the request field it names (`segments[2].controls.axis`) or `None`.

use chaplygin_api::ApiError;
use chaplygin_systems::SystemError;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    chaplygin,
    Error,
    PyException,
    "Every failure of chaplygin: the message is the command line's one line; `.field` names the request field (or is None)."
);
create_exception!(
    chaplygin,
    RequestError,
    Error,
    "A request (or a surface, system or option) has a malformed or out-of-range field."
);
create_exception!(
    chaplygin,
    PlanError,
    RequestError,
    "The planner refused the request or failed (no planner for it, the goal unreachable)."
);
create_exception!(
    chaplygin,
    IntegrationError,
    Error,
    "The integrator stopped before the end of the schedule."
);
create_exception!(
    chaplygin,
    NonFiniteError,
    Error,
    "The integration produced a non-finite number."
);
create_exception!(
    chaplygin,
    ManifoldError,
    Error,
    "A state is off its configuration manifold, or its projection onto it failed."
);

/// Where an [`ApiError`] came from: reading the request, or planning it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stage {
    /// `from_value`, `simulate::run`, `brackets::load`, ...
    Request,
    /// `plan::run`.
    Plan,
}

/// The exception of `message` with `field` set on it.
fn with_field(py: Python<'_>, error: PyErr, field: Option<&str>) -> PyErr {
    match error.value(py).setattr("field", field) {
        Ok(()) => error,
        Err(e) => e,
    }
}

/// The Python exception of an api error.
pub(crate) fn raise(py: Python<'_>, e: &ApiError, stage: Stage) -> PyErr {
    let message = e.one_line();
    let error = match e {
        ApiError::Invalid { .. } if stage == Stage::Plan => PlanError::new_err(message),
        ApiError::Integration(_) => IntegrationError::new_err(message),
        ApiError::NonFinite { .. } => NonFiniteError::new_err(message),
        ApiError::Invalid { .. } | ApiError::Option { .. } => RequestError::new_err(message),
        _ => Error::new_err(message),
    };
    with_field(py, error, e.field())
}

/// The Python exception of a systems error: a parameter out of range is a
/// `RequestError` naming it; a state off `Q` or a failed projection a `ManifoldError`
/// naming the part of the state (`x`, `heading`, `attitude`, ...).
pub(crate) fn system(py: Python<'_>, e: &SystemError) -> PyErr {
    let message = e.to_string();
    match e {
        SystemError::InvalidParameter { parameter, .. } => {
            with_field(py, RequestError::new_err(message), Some(parameter))
        }
        SystemError::OffManifold { part, .. } => {
            with_field(py, ManifoldError::new_err(message), Some(part))
        }
        _ => with_field(py, ManifoldError::new_err(message), None),
    }
}

/// A `RequestError` for an argument beside the request (`at`, `tolerance`) with the
/// api's message about it.
pub(crate) fn request(py: Python<'_>, message: String, field: &str) -> PyErr {
    with_field(py, RequestError::new_err(message), Some(field))
}

/// A `ManifoldError` with a message of the layer below (geometry's projection).
pub(crate) fn manifold(py: Python<'_>, message: String, field: Option<&str>) -> PyErr {
    with_field(py, ManifoldError::new_err(message), field)
}

/// Adds the exception classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("RequestError", py.get_type::<RequestError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    m.add("IntegrationError", py.get_type::<IntegrationError>())?;
    m.add("NonFiniteError", py.get_type::<NonFiniteError>())?;
    m.add("ManifoldError", py.get_type::<ManifoldError>())?;
    Ok(())
}
