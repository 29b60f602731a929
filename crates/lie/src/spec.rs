//! System files: a user-defined system in JSON.
//!
//! ```json
//! { "name": "heisenberg",
//!   "state": ["x", "y", "z"],
//!   "parameters": {"a": 1.0},
//!   "drift": ["0", "0", "0"],
//!   "controls": [["1", "0", "-a*y/2"], ["0", "1", "a*x/2"]],
//!   "constraints": [],
//!   "sample": {"box": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}},
//!   "equilibrium": {"x": 0, "y": 0, "z": 0},
//!   "depth": 1 }
//! ```
//!
//! `drift`, `constraints`, `parameters`, `equilibrium`, `sample` and `depth` are optional.
//! Errors name the field and, for formulas, the position in it. A front end that also
//! takes built-in system requests (`{"system": "rolling_disk", ..}`) tells the two apart
//! itself and builds those with [`crate::builtin::build`].
//!
//! ```
//! use chaplygin_lie::spec::{load_str, SpecError};
//! let text = r#"{"name": "h", "state": ["x", "y", "z"],
//!   "controls": [["1", "0", "-y/2"], ["0", "1", "x/2 + w"]]}"#;
//! let err = load_str(text).unwrap_err();
//! assert!(err.to_string().starts_with("controls[1][2]: at position 6: unknown symbol `w`"), "{err}");
//! ```

use crate::builtin::{Built, Sampler, sample_rng};
use crate::field::SymbolicSystem;
use crate::tape::Tape;
use chaplygin_expr::Expr;
use chaplygin_expr::parse::{ParseError, parse_with};
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use serde::Deserialize;
use std::collections::BTreeMap;
use thiserror::Error;

/// Errors in a system file.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SpecError {
    /// Not valid JSON, or a field of the wrong type.
    #[error("{0}")]
    Json(String),
    /// A formula that does not parse (field path, then position in the formula).
    #[error("{field}: {source}")]
    Parse {
        /// `controls[1][2]`.
        field: String,
        /// The parse error with its position.
        source: ParseError,
    },
    /// A vector of the wrong length.
    #[error("{field}: expected {expected} components (one per state), found {found}")]
    Dimension {
        /// The field.
        field: String,
        /// The state dimension.
        expected: usize,
        /// What was given.
        found: usize,
    },
    /// A name in `sample.box` or `equilibrium` that is not a state.
    #[error("{field}: `{name}` is not a state (states: {states})")]
    UnknownState {
        /// The field.
        field: String,
        /// The name.
        name: String,
        /// The states.
        states: String,
    },
    /// A state name repeated, or also a parameter.
    #[error("{field}: duplicate name `{name}`")]
    Duplicate {
        /// The field.
        field: String,
        /// The name.
        name: String,
    },
    /// `state` or `controls` with nothing in it.
    #[error("{field}: [] is empty: a system needs at least one {what}")]
    Empty {
        /// `state` or `controls`.
        field: &'static str,
        /// `state` or `control field`.
        what: &'static str,
    },
    /// The sample box is empty or inverted.
    #[error("sample.box.{name}: [{lo}, {hi}] is not an interval")]
    Interval {
        /// The state.
        name: String,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct UserFile {
    name: String,
    state: Vec<String>,
    #[serde(default)]
    parameters: BTreeMap<String, f64>,
    #[serde(default)]
    drift: Option<Vec<String>>,
    controls: Vec<Vec<String>>,
    #[serde(default)]
    constraints: Vec<String>,
    #[serde(default)]
    sample: Option<SampleSpec>,
    #[serde(default)]
    equilibrium: Option<BTreeMap<String, f64>>,
    #[serde(default)]
    depth: Option<usize>,
    #[serde(default)]
    dimension: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SampleSpec {
    #[serde(rename = "box")]
    bounds: BTreeMap<String, [f64; 2]>,
}

/// A loaded system file.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The system with its sampler and default depth.
    pub built: Built,
    /// The equilibrium for Sussmann's check, when given.
    pub equilibrium: Option<Vec<f64>>,
}

/// Loads a system file's text.
pub fn load_str(text: &str) -> Result<Loaded, SpecError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| SpecError::Json(format!("invalid JSON: {e}")))?;
    load_value(value)
}

/// Loads a system file already read as JSON.
pub fn load_value(value: serde_json::Value) -> Result<Loaded, SpecError> {
    let file: UserFile = serde_path_to_error::deserialize(value).map_err(|e| {
        let message = e.inner().to_string();
        // An unknown field is named in the message: the path is its object's.
        let path: Vec<String> = e.path().iter().map(ToString::to_string).collect();
        let keep = if message.starts_with("unknown field") {
            path.len().saturating_sub(1)
        } else {
            path.len()
        };
        let field = path
            .iter()
            .take(keep)
            .fold(String::new(), |mut at, segment| {
                if !(at.is_empty() || segment.starts_with('[')) {
                    at.push('.');
                }
                at.push_str(segment);
                at
            });
        if field.is_empty() {
            SpecError::Json(format!("system file: {message}"))
        } else {
            SpecError::Json(format!("system file: {field}: {message}"))
        }
    })?;
    user_system(file)
}

fn user_system(file: UserFile) -> Result<Loaded, SpecError> {
    let n = file.state.len();
    if n == 0 {
        return Err(SpecError::Empty {
            field: "state",
            what: "state",
        });
    }
    if file.controls.is_empty() {
        return Err(SpecError::Empty {
            field: "controls",
            what: "control field",
        });
    }
    for (i, s) in file.state.iter().enumerate() {
        if file.state.iter().take(i).any(|t| t == s) || file.parameters.contains_key(s) {
            return Err(SpecError::Duplicate {
                field: format!("state[{i}]"),
                name: s.clone(),
            });
        }
    }
    let known_names = {
        let mut k: Vec<String> = file.state.clone();
        k.extend(file.parameters.keys().cloned());
        k.join(", ")
    };
    let resolve = |name: &str| {
        (file.state.iter().any(|s| s == name) || file.parameters.contains_key(name))
            .then(|| Expr::symbol(name))
    };
    let known = || known_names.clone();
    let formula = |field: String, text: &str| {
        parse_with(text, &resolve, &known).map_err(|source| SpecError::Parse { field, source })
    };
    let vector = |field: &str, texts: &[String]| -> Result<Vec<Expr>, SpecError> {
        if texts.len() != n {
            return Err(SpecError::Dimension {
                field: field.into(),
                expected: n,
                found: texts.len(),
            });
        }
        texts
            .iter()
            .enumerate()
            .map(|(i, t)| formula(format!("{field}[{i}]"), t))
            .collect()
    };
    let drift = file
        .drift
        .as_ref()
        .map(|d| vector("drift", d))
        .transpose()?;
    let controls = file
        .controls
        .iter()
        .enumerate()
        .map(|(i, g)| vector(&format!("controls[{i}]"), g))
        .collect::<Result<Vec<_>, _>>()?;
    let constraints = file
        .constraints
        .iter()
        .enumerate()
        .map(|(i, c)| formula(format!("constraints[{i}]"), c))
        .collect::<Result<Vec<_>, _>>()?;
    // The entry of `per_state` (one per state) for the state `name`.
    fn slot<'v, T>(
        per_state: &'v mut [T],
        states: &[String],
        field: &str,
        name: &str,
    ) -> Result<&'v mut T, SpecError> {
        states
            .iter()
            .position(|s| s == name)
            .and_then(|i| per_state.get_mut(i))
            .ok_or_else(|| SpecError::UnknownState {
                field: field.into(),
                name: name.into(),
                states: states.join(", "),
            })
    }
    let mut bounds = vec![[-1.0, 1.0]; n];
    if let Some(sample) = &file.sample {
        for (name, b) in &sample.bounds {
            let entry = slot(&mut bounds, &file.state, "sample.box", name)?;
            let [lo, hi] = *b;
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(SpecError::Interval {
                    name: name.clone(),
                    lo,
                    hi,
                });
            }
            *entry = *b;
        }
    }
    let equilibrium = match &file.equilibrium {
        None => None,
        Some(map) => {
            let mut q = vec![0.0; n];
            for (name, v) in map {
                *slot(&mut q, &file.state, "equilibrium", name)? = *v;
            }
            Some(q)
        }
    };
    let symbolic = SymbolicSystem {
        name: file.name.clone(),
        state: file.state.clone(),
        drift,
        controls,
        constraints,
        dimension: file
            .dimension
            .unwrap_or(n.saturating_sub(file.constraints.len())),
        parameters: file
            .parameters
            .iter()
            .map(|(k, v)| (k.clone(), *v))
            .collect(),
    };
    let sampler = constraint_sampler(&symbolic, bounds);
    Ok(Loaded {
        built: Built {
            system: file.name.clone(),
            surface: "-".into(),
            parameters: file
                .parameters
                .iter()
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
            depth: file.depth.unwrap_or(2),
            symbolic,
            sampler,
        },
        equilibrium,
    })
}

/// The constraints `c(q) = 0` of a system compiled with their Jacobian: their values,
/// and the Gauss-Newton projection onto them with minimum-norm steps
/// `dq = -J^T (J J^T)^+ c` (what the sampler of a system file does after its uniform
/// draw, and what front ends call `project`).
#[derive(Debug, Clone)]
pub struct Constraints {
    tape: Option<Tape>,
    k: usize,
    n: usize,
}

impl Constraints {
    /// The constraints of `system` (a tape that does not compile, which a loaded system
    /// never has, leaves every projection failing).
    pub fn new(system: &SymbolicSystem) -> Self {
        let mut outputs = system.constraints.clone();
        outputs.extend(system.constraint_jacobian().into_iter().flatten());
        let params = system.parameters.clone();
        let tape = Tape::compile(&outputs, &system.state, &|name| {
            params.iter().find(|(p, _)| p == name).map(|(_, v)| *v)
        });
        Self {
            tape: tape.ok(),
            k: system.constraints.len(),
            n: system.state.len(),
        }
    }

    /// `c(q)` (one value per constraint), `None` if `q` is not `n` numbers.
    pub fn values(&self, q: &[f64]) -> Option<Vec<f64>> {
        let tape = self.tape.as_ref()?;
        if q.len() != self.n {
            return None;
        }
        let mut out = vec![0.0; tape.n_outputs()];
        tape.eval(q, &mut out, &mut Vec::new());
        out.truncate(self.k);
        Some(out)
    }

    /// At most 60 Gauss-Newton steps from `q` onto `c(q) = 0`, stopping when
    /// `max |c| <= 1e-13 max(1, max |q_i|)` (a few ulps of the state's size); `None`
    /// when it does not converge (a singular Jacobian, a non-finite step).
    pub fn project(&self, q: Vec<f64>) -> Option<Vec<f64>> {
        let (k, n) = (self.k, self.n);
        let mut q = q;
        if q.len() != n {
            return None;
        }
        if k == 0 {
            return Some(q);
        }
        let tape = self.tape.as_ref()?;
        let mut out = vec![0.0; tape.n_outputs()];
        let mut scratch = Vec::new();
        for _ in 0..60 {
            tape.eval(&q, &mut out, &mut scratch);
            // `out` is `c` (k values), then `grad c` (k rows of n).
            let (c, grad) = out.split_at_checked(k)?;
            let c = DVector::from_column_slice(c);
            let scale = q.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
            if c.amax() <= 1e-13 * scale {
                return Some(q);
            }
            let j = DMatrix::from_row_slice(k, n, grad.get(..k * n)?);
            let jjt = &j * j.transpose();
            let step = jjt.pseudo_inverse(1e-14).ok()?;
            let dq = j.transpose() * (step * c);
            for (qi, d) in q.iter_mut().zip(dq.iter()) {
                *qi -= d;
            }
            if q.iter().any(|x| !x.is_finite()) {
                return None;
            }
        }
        None
    }
}

/// Uniform in the box, then (if there are constraints) [`Constraints::project`].
fn constraint_sampler(system: &SymbolicSystem, bounds: Vec<[f64; 2]>) -> Sampler {
    let constraints = Constraints::new(system);
    Sampler::new(move |seed, out| {
        let mut rng = sample_rng(seed);
        if constraints.tape.is_none() {
            return false;
        }
        // 16 restarts of 60 Gauss-Newton steps: quadratic convergence needs ~6 from a
        // good start; restarts cover starts near singular points of the constraints.
        for _ in 0..16 {
            let q: Vec<f64> = bounds
                .iter()
                .map(|b| b[0] + (b[1] - b[0]) * rng.random::<f64>())
                .collect();
            if let Some(q) = constraints.project(q) {
                out.extend(q);
                return true;
            }
        }
        false
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json_error(text: &str) -> String {
        match load_str(text) {
            Err(SpecError::Json(message)) => message,
            other => format!("not a JSON error: {other:?}"),
        }
    }

    #[test]
    fn json_errors_name_the_field() {
        let wrong_type = json_error(r#"{"name": "h", "state": ["x"], "controls": [["1"], [2]]}"#);
        assert!(
            wrong_type.starts_with("system file: controls[1][0]: invalid type: integer `2`"),
            "{wrong_type}"
        );
        let unknown = json_error(
            r#"{"name": "h", "state": ["x"], "controls": [["1"]], "sample": {"bx": {}}}"#,
        );
        assert!(
            unknown.starts_with("system file: sample: unknown field `bx`"),
            "{unknown}"
        );
        let top = json_error(r#"{"name": "h", "states": ["x"], "controls": [["1"]]}"#);
        let empty = load_str(r#"{"name": "h", "state": [], "controls": []}"#).map(|_| ());
        assert_eq!(
            empty.map_err(|e| e.to_string()),
            Err("state: [] is empty: a system needs at least one state".to_owned())
        );
        let none = load_str(r#"{"name": "h", "state": ["x"], "controls": []}"#).map(|_| ());
        assert_eq!(
            none.map_err(|e| e.to_string()),
            Err("controls: [] is empty: a system needs at least one control field".to_owned())
        );
        assert!(
            top.starts_with("system file: unknown field `states`"),
            "{top}"
        );
    }
}
