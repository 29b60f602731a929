//! A `simulate` trajectory as a table: one row per sample, `t` then every number of the
//! state in the order the JSON writes it, named after its field (`x1 x2 x3`, `heading1`
//! .. `heading3`, `roll_rate`, `attitude11` .. `attitude33`, `frame.gamma1` ..). Written
//! as CSV ([`Table::csv`]: a header line, shortest round-trip numbers) or as a NumPy
//! `.npy` file ([`Table::npy`]: format 1.0, little-endian `f64`, shape `(rows, columns)`,
//! columns in the order of the CSV header).
//!
//! ```
//! use chaplygin_api::{Request, simulate, table::Table};
//! let request = Request::from_json_text(r#"{"system": "knife_edge", "surface": {"type": "plane"},
//!     "start": {"x": [0, 0, 0], "heading": [1, 0, 0]},
//!     "segments": [{"duration": 1, "controls": {"speed": 1, "turn_rate": 0}}], "sample_dt": 0.5}"#)?;
//! let table = Table::of(&simulate::run(&request)?.response);
//! assert_eq!(table.columns[..4], ["t", "x1", "x2", "x3"]);
//! assert_eq!(table.rows.len(), 3);
//! approx::assert_abs_diff_eq!(table.rows[2][1], 1.0, epsilon = 1e-12);
//! assert!(table.csv().starts_with("t,x1,x2,x3,heading1,heading2,heading3\n0,0,0,0,1,0,0\n"));
//! # Ok::<(), chaplygin_api::ApiError>(())
//! ```

use crate::output::Response;
use crate::simulate::SimulateResponse;
use crate::state::{
    BallGravityJson, KnifeEdgeDynamicJson, KnifeEdgeJson, RollingDiskJson,
    RollingSphereDynamicJson, RollingSphereJson,
};

/// The samples of a trajectory as named columns of numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The column names: `t`, then the state's numbers.
    pub columns: Vec<String>,
    /// One row per sample, as long as `columns`.
    pub rows: Vec<Vec<f64>>,
}

/// A state written as a row: its numbers in the order of its JSON, and their names.
trait Row {
    /// The names, in order.
    fn names() -> Vec<String>;
    /// The numbers, in the order of [`Row::names`].
    fn numbers(&self) -> Vec<f64>;
}

/// `name1 name2 name3`.
fn three(name: &str) -> impl Iterator<Item = String> + '_ {
    (1..=3).map(move |i| format!("{name}{i}"))
}

impl Row for KnifeEdgeJson {
    fn names() -> Vec<String> {
        three("x").chain(three("heading")).collect()
    }
    fn numbers(&self) -> Vec<f64> {
        self.x.iter().chain(&self.heading).copied().collect()
    }
}

impl Row for RollingDiskJson {
    fn names() -> Vec<String> {
        three("x")
            .chain(three("heading"))
            .chain(["roll_rate".to_owned(), "steer_rate".to_owned()])
            .collect()
    }
    fn numbers(&self) -> Vec<f64> {
        self.x
            .iter()
            .chain(&self.heading)
            .copied()
            .chain([self.roll_rate, self.steer_rate])
            .collect()
    }
}

impl Row for RollingSphereJson {
    fn names() -> Vec<String> {
        let attitude = (1..=3).flat_map(|i| (1..=3).map(move |j| format!("attitude{i}{j}")));
        three("x")
            .chain(attitude)
            .chain(three("frame.gamma"))
            .chain(three("frame.sigma"))
            .collect()
    }
    fn numbers(&self) -> Vec<f64> {
        self.x
            .iter()
            .chain(self.attitude.iter().flatten())
            .chain(&self.frame.gamma)
            .chain(&self.frame.sigma)
            .copied()
            .collect()
    }
}

impl Row for KnifeEdgeDynamicJson {
    fn names() -> Vec<String> {
        three("x")
            .chain(three("heading"))
            .chain(["speed".to_owned(), "turn_rate".to_owned()])
            .collect()
    }
    fn numbers(&self) -> Vec<f64> {
        self.x
            .iter()
            .chain(&self.heading)
            .copied()
            .chain([self.speed, self.turn_rate])
            .collect()
    }
}

impl Row for RollingSphereDynamicJson {
    fn names() -> Vec<String> {
        RollingSphereJson::names()
            .into_iter()
            .chain(["omega1".to_owned(), "omega2".to_owned()])
            .collect()
    }
    fn numbers(&self) -> Vec<f64> {
        let mut numbers = self.ball.numbers();
        numbers.extend([self.omega1, self.omega2]);
        numbers
    }
}

impl Row for BallGravityJson {
    fn names() -> Vec<String> {
        let attitude = (1..=3).flat_map(|i| (1..=3).map(move |j| format!("attitude{i}{j}")));
        three("x")
            .chain(attitude)
            .chain(three("angular_velocity"))
            .collect()
    }
    fn numbers(&self) -> Vec<f64> {
        self.x
            .iter()
            .chain(self.attitude.iter().flatten())
            .chain(&self.angular_velocity)
            .copied()
            .collect()
    }
}

fn table<S: Row>(response: &Response<S>) -> Table {
    let columns = std::iter::once("t".to_owned()).chain(S::names()).collect();
    let rows = response
        .trajectory
        .iter()
        .map(|p| std::iter::once(p.t).chain(p.state.numbers()).collect())
        .collect();
    Table { columns, rows }
}

impl Table {
    /// The trajectory of `response` (its `"trajectory"` samples).
    pub fn of(response: &SimulateResponse) -> Self {
        match response {
            SimulateResponse::KnifeEdge(r) => table(r),
            SimulateResponse::RollingDisk(r) => table(r),
            SimulateResponse::RollingSphere(r) => table(r),
            SimulateResponse::KnifeEdgeDynamic(r) => table(r),
            SimulateResponse::RollingSphereDynamic(r) => table(r),
            SimulateResponse::BallGravity(r) => table(&r.run),
        }
    }

    /// CSV: the header, then one line per row (numbers in their shortest round-trip
    /// form).
    pub fn csv(&self) -> String {
        let mut out = self.columns.join(",");
        out.push('\n');
        for row in &self.rows {
            let line: Vec<String> = row.iter().map(f64::to_string).collect();
            out.push_str(&line.join(","));
            out.push('\n');
        }
        out
    }

    /// A NumPy `.npy` file (format 1.0): `numpy.load` gives an array of shape
    /// `(rows, columns)` of `float64`.
    pub fn npy(&self) -> Vec<u8> {
        let mut header = format!(
            "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {}), }}",
            self.rows.len(),
            self.columns.len()
        );
        // Magic (6), version (2), header length (2), header ending in '\n': a multiple
        // of 64 bytes in all, as the format asks.
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out =
            Vec::with_capacity(10 + header.len() + 8 * self.columns.len() * self.rows.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(
            &u16::try_from(header.len())
                .unwrap_or(u16::MAX)
                .to_le_bytes(),
        );
        out.extend_from_slice(header.as_bytes());
        for v in self.rows.iter().flatten() {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }
}
