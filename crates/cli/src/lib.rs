//! # chaplygin-cli
//!
//! The library behind the `chaplygin` command: the request format shared by its
//! subcommands ([`request`], [`surface`], [`state`]), the `simulate` command
//! ([`simulate`]) and its response ([`output`]), `plan` ([`plan`]), the plots of both
//! ([`plot`]), and `brackets` / `stlc` ([`brackets`]). Every failure is a [`CliError`]
//! that prints as one line naming the field and the value.

pub mod brackets;
pub mod error;
pub mod json;
pub mod output;
pub mod plan;
pub mod plot;
pub mod request;
pub mod simulate;
pub mod state;
pub mod surface;

pub use error::CliError;
pub use request::Request;
pub use surface::BuiltinSurface;
