//! The one error type of the command line: every failure becomes one line on standard
//! error that names the request field and the offending value.

use chaplygin_integrator::IntegratorError;
use thiserror::Error;

/// Why a command failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CliError {
    /// The command line itself is wrong (unknown subcommand, missing argument).
    #[error("{0} (try `chaplygin --help`)")]
    Usage(String),
    /// The request could not be read.
    #[error("cannot read the request from {source_name}: {message}")]
    Read {
        /// The path, or `standard input`.
        source_name: String,
        /// The operating system's message.
        message: String,
    },
    /// A field of the request is malformed or out of range.
    #[error("{field}: {message}")]
    Invalid {
        /// The field, as a path into the request (`segments[2].controls.axis`).
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// The integrator stopped before the end of the schedule.
    #[error("integration failed: {0}")]
    Integration(#[from] IntegratorError),
    /// The integration produced a non-finite number (never printed as a result).
    #[error("integration produced a non-finite value in {what} (t = {t})")]
    NonFinite {
        /// Which part of the response.
        what: String,
        /// The time of the offending state.
        t: f64,
    },
    /// The plot could not be drawn or written (`--plot`).
    #[error("--plot: {0}")]
    Plot(#[from] crate::plot::PlotError),
    /// The response could not be written.
    #[error("cannot write the response: {0}")]
    Output(String),
}

impl CliError {
    /// A [`CliError::Invalid`] for `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The process exit code: 2 for a usage error, 1 for everything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) => 2,
            _ => 1,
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
