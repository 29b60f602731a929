//! # chaplygin-api
//!
//! The one contract of chaplygin: the JSON requests and responses of `simulate`, `plan`,
//! `brackets` and `stlc`, and the orchestration behind them (which planner runs, the
//! comparison of both planners, path lengths, the ball's axis segments, which surfaces
//! have closed-form flows). The `chaplygin` command line, `cargo xtask`, the fuzz
//! harnesses and any other front end read requests and write responses through this
//! crate and nothing else; it does no I/O beyond what it is handed and returns typed
//! results, never JSON text.
//!
//! - [`request`], [`surface`], [`state`]: the `simulate` request and the formats shared
//!   by every command (system, surface, states, segments, integrator);
//! - [`simulate`] and its response ([`output`]); [`plan`]; [`track`] (closed-loop
//!   tracking over `chaplygin-control`); [`brackets`] (Lie brackets, rank at a point,
//!   Sussmann's check); [`growth`] (growth vector, degree of nonholonomy, regular
//!   points); [`audit`] (the controllability audit: its request, report and the merge of
//!   shard reports).
//!
//! Every failure is an [`ApiError`] that prints as one line naming the field and the
//! value.
//!
//! ```
//! use chaplygin_api::{Request, simulate};
//! let request = Request::from_json_text(r#"{
//!     "system": "knife_edge", "surface": {"type": "plane"},
//!     "start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
//!     "segments": [{"duration": 2, "controls": {"speed": 1, "turn_rate": 0}}]
//! }"#)?;
//! let run = simulate::run(&request)?;
//! let json = serde_json::to_value(&run.response)?;
//! approx::assert_relative_eq!(json["final"]["x"][0].as_f64().unwrap_or(f64::NAN), 2.0, epsilon = 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod audit;
pub mod brackets;
pub mod checked;
pub mod error;
pub mod growth;
pub mod json;
pub mod output;
pub mod plan;
pub mod request;
pub mod simulate;
pub mod state;
pub mod surface;
pub mod table;
pub mod track;
pub mod user;

pub use error::ApiError;
pub use request::Request;
