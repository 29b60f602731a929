//! Reference problems beyond the built-in systems, shipped as system files in
//! `crates/lie/systems/` so that the tests, the benches and `cargo xtask bench-lie` read
//! the same definitions a user passes to the audit (`controllability-audit
//! crates/lie/systems/car_6_trailers.json`).
//!
//! * The car with `n` trailers, unit hitches on the axles (Laumond 1993; Sørdalen 1993),
//!   state `(x, y, theta_0, .., theta_n)` of the car's axle midpoint and the headings:
//!   `g1 = (cos theta_0, sin theta_0, 0, v_1, .., v_n)` with
//!   `v_i = sin(theta_{i-1} - theta_i) prod_{j<i} cos(theta_{j-1} - theta_j)` (the speed
//!   of trailer `i - 1` times the sine of its hitch angle), `g2 = e_{theta_0}`. Its degree
//!   of nonholonomy is `n + 2` at regular points, so the file's depth is `n + 1`; it is
//!   controllable everywhere, and the degree grows where a hitch angle is `+-pi/2`.
//! * The chained form with 10 states: `g1 = (1, 0, x2, .., x9)`, `g2 = e_2`, degree 9
//!   everywhere (depth 8).
//!
//! ```
//! use chaplygin_lie::reference::{CAR_TRAILERS_MAX, car_trailers};
//! let loaded = car_trailers(3).unwrap();
//! assert_eq!(loaded.built.symbolic.state.len(), 6);
//! assert_eq!(loaded.built.depth, 4);
//! assert!(car_trailers(CAR_TRAILERS_MAX + 1).is_none());
//! ```

use crate::spec::{Loaded, load_str};

/// The largest number of trailers shipped.
pub const CAR_TRAILERS_MAX: usize = 6;

const CAR_TRAILERS: [&str; CAR_TRAILERS_MAX] = [
    include_str!("../systems/car_1_trailers.json"),
    include_str!("../systems/car_2_trailers.json"),
    include_str!("../systems/car_3_trailers.json"),
    include_str!("../systems/car_4_trailers.json"),
    include_str!("../systems/car_5_trailers.json"),
    include_str!("../systems/car_6_trailers.json"),
];

/// The text of the chained form with 10 states (`systems/chained_10.json`).
pub const CHAINED_10: &str = include_str!("../systems/chained_10.json");

/// The text of the car with `trailers` trailers (`systems/car_N_trailers.json`), for
/// `1 <= trailers <= CAR_TRAILERS_MAX`.
pub fn car_trailers_text(trailers: usize) -> Option<&'static str> {
    CAR_TRAILERS.get(trailers.checked_sub(1)?).copied()
}

/// The car with `trailers` trailers, loaded (`None` outside `1..=CAR_TRAILERS_MAX`).
pub fn car_trailers(trailers: usize) -> Option<Loaded> {
    load_str(car_trailers_text(trailers)?).ok()
}

/// The chained form with 10 states, loaded.
pub fn chained_10() -> Option<Loaded> {
    load_str(CHAINED_10).ok()
}
