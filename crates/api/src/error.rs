//! The one error type of the contract: every failure is one line that names the request
//! field and the offending value. How a front end reports it (an exit code, a Python
//! exception) is the front end's business.

use chaplygin_integrator::IntegratorError;
use chaplygin_lie::sketch::StoredSketchError;
use thiserror::Error;

/// Why a request failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ApiError {
    /// A field of the request is malformed or out of range.
    #[error("{field}: {message}")]
    Invalid {
        /// The field, as a path into the request (`segments[2].controls.axis`).
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// An option given beside the request (a command-line flag such as `--at`) does not
    /// fit the request.
    #[error("{option}: {message}")]
    Option {
        /// The option (`--at`).
        option: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// The integrator stopped before the end of the schedule.
    #[error("integration failed: {0}")]
    Integration(#[from] IntegratorError),
    /// A stored report's margin sketch that this build does not read: another bucket
    /// mapping, or none (the logarithmic mapping of earlier builds), or fields that do not
    /// fit ([`StoredSketchError`], which names the stored value and this build's).
    #[error("{report}: {field}: {error}")]
    Sketch {
        /// Where the report was read from (a file name).
        report: String,
        /// The refused field, as a path into the report (`rows[1].margin_sketch.mapping`).
        field: String,
        /// Why.
        #[source]
        error: StoredSketchError,
    },
    /// The integration produced a non-finite number (never returned as a result).
    #[error("integration produced a non-finite value in {what} (t = {})", crate::json::num(*t))]
    NonFinite {
        /// Which part of the response.
        what: String,
        /// The time of the offending state.
        t: f64,
    },
}

impl ApiError {
    /// An [`ApiError::Invalid`] for `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// An [`ApiError::Option`] for `option`.
    pub fn option(option: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Option {
            option: option.into(),
            message: message.into(),
        }
    }

    /// The request field (or the stored report's field) the error concerns, if it
    /// concerns one.
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Invalid { field, .. } | Self::Sketch { field, .. } => Some(field),
            _ => None,
        }
    }

    /// The message on one line (any line break a dependency put in is replaced).
    pub fn one_line(&self) -> String {
        self.to_string()
            .split(['\n', '\r'])
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
    }
}
