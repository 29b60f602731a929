//! A system file (or a built-in system request, as `brackets` reads it) as numbers: its
//! fields, velocity and constraints at `f64` states, compiled once from lie's traced
//! system, with the check and the projection onto `Q = {c(q) = 0}`. The front ends' user
//! systems (the Python module's `UserSystem`) call this; the file is read by
//! [`audit::System::from_value`](crate::audit::System::from_value), as every other
//! front end reads it.

use crate::audit::System;
use crate::error::ApiError;
use crate::json;
use chaplygin_lie::field::jacobian_columns;
use chaplygin_lie::spec::Constraints;
use chaplygin_lie::tape::Tape;
use serde_json::Value;

/// `[a, b, ..]` with each number as [`json::num`] writes it.
fn floats(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| json::num(*x)).collect();
    format!("[{}]", parts.join(", "))
}

/// A loaded system with its fields compiled.
#[derive(Debug, Clone)]
pub struct UserSystem {
    /// The system as `brackets`, `stlc` and the audit read it.
    pub system: System,
    /// The drift (if any), then each control field: `n` outputs each.
    fields: Tape,
    /// The Jacobians of the same fields, in the same order, each `n x n` column by
    /// column (`d v / d x_j` for each `j`): lie's symbolic derivatives.
    jacobians: Tape,
    constraints: Constraints,
    n: usize,
    m: usize,
    has_drift: bool,
}

impl UserSystem {
    /// A system file or built-in system request given as JSON; errors name `source`
    /// (the file, or `spec` for a value given inline) and the field.
    ///
    /// # Errors
    /// Any malformed or out-of-range field, as `brackets` reports it.
    pub fn from_value(value: Value, source: &str) -> Result<Self, ApiError> {
        Self::new(System::from_value(value, source, None)?, source)
    }

    /// A system file or built-in system request read from the file `spec` (which errors
    /// name), as `chaplygin brackets` reads it.
    ///
    /// # Errors
    /// Invalid JSON, or as [`from_value`](Self::from_value).
    pub fn from_json_text(text: &str, spec: &str) -> Result<Self, ApiError> {
        Self::new(System::from_json_text(text, Some(spec))?, spec)
    }

    fn new(system: System, source: &str) -> Result<Self, ApiError> {
        let symbolic = &system.loaded.built.symbolic;
        let n = symbolic.state.len();
        let mut outputs = symbolic.drift.clone().unwrap_or_default();
        outputs.extend(symbolic.controls.iter().flatten().cloned());
        let parameters = symbolic.parameters.clone();
        let value = |name: &str| parameters.iter().find(|(p, _)| p == name).map(|(_, v)| *v);
        let derivatives: Vec<_> = outputs
            .chunks_exact(n.max(1))
            .flat_map(|v| jacobian_columns(v, &symbolic.state).into_iter().flatten())
            .collect();
        let fields = Tape::compile(&outputs, &symbolic.state, &value)
            .map_err(|e| ApiError::invalid(source, e.to_string()))?;
        let jacobians = Tape::compile(&derivatives, &symbolic.state, &value)
            .map_err(|e| ApiError::invalid(source, e.to_string()))?;
        Ok(Self {
            constraints: Constraints::new(symbolic),
            n,
            m: symbolic.controls.len(),
            has_drift: symbolic.drift.is_some(),
            fields,
            jacobians,
            system,
        })
    }

    /// The state names, in the order of `q`.
    pub fn state_names(&self) -> &[String] {
        &self.system.loaded.built.symbolic.state
    }

    /// The number of control fields.
    pub fn controls(&self) -> usize {
        self.m
    }

    /// `dim Q` as the file states it.
    pub fn dimension(&self) -> usize {
        self.system.loaded.built.symbolic.dimension
    }

    /// Whether the system has a drift.
    pub fn has_drift(&self) -> bool {
        self.has_drift
    }

    /// `q` as `n` finite numbers.
    fn state<'q>(&self, q: &'q [f64]) -> Result<&'q [f64], ApiError> {
        if q.len() != self.n {
            return Err(ApiError::invalid(
                "q",
                format!(
                    "expected {} numbers (states {}), got {}",
                    self.n,
                    self.state_names().join(", "),
                    q.len()
                ),
            ));
        }
        match q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            Some((i, v)) => Err(ApiError::invalid(
                format!("q[{i}]"),
                format!("{} is not finite", json::num(*v)),
            )),
            None => Ok(q),
        }
    }

    /// The drift `f(q)` (zeros without one) and the control fields `g_i(q)`, row by row
    /// (`m * n` numbers).
    ///
    /// # Errors
    /// `q` not `n` finite numbers; a field not finite at `q` (a pole of a formula).
    pub fn fields(&self, q: &[f64]) -> Result<(Vec<f64>, Vec<f64>), ApiError> {
        let q = self.state(q)?;
        let mut out = vec![0.0; self.fields.n_outputs()];
        self.fields.eval(q, &mut out, &mut Vec::new());
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            let (which, j) = match (self.has_drift, i / self.n) {
                (true, 0) => ("drift".to_owned(), i),
                (true, k) => (format!("controls[{}]", k - 1), i % self.n),
                (false, k) => (format!("controls[{k}]"), i % self.n),
            };
            return Err(ApiError::invalid(
                "q",
                format!("{which}[{j}] is not finite at q = {}", floats(q)),
            ));
        }
        if self.has_drift {
            let controls = out.split_off(self.n);
            Ok((out, controls))
        } else {
            Ok((vec![0.0; self.n], out))
        }
    }

    /// `qdot = f(q) + sum_i g_i(q) u_i`.
    ///
    /// # Errors
    /// As [`fields`](Self::fields), and `u` not `m` finite numbers.
    pub fn velocity(&self, q: &[f64], u: &[f64]) -> Result<Vec<f64>, ApiError> {
        if u.len() != self.m {
            return Err(ApiError::invalid(
                "u",
                format!(
                    "expected {} numbers (one per control field), got {}",
                    self.m,
                    u.len()
                ),
            ));
        }
        if let Some((i, v)) = u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ApiError::invalid(
                format!("u[{i}]"),
                format!("{} is not finite", json::num(*v)),
            ));
        }
        let (mut qdot, controls) = self.fields(q)?;
        for (g, ui) in controls.chunks_exact(self.n).zip(u) {
            for (v, gi) in qdot.iter_mut().zip(g) {
                *v += gi * ui;
            }
        }
        Ok(qdot)
    }

    /// The linearisation of `qdot = f(q) + G(q) u` at `(q, u)` in the ambient
    /// coordinates: `A = D(f + G u)(q)` (`n x n`, row by row) from the exact symbolic
    /// derivatives of the fields, and `B = G(q)` (`n x m`, row by row).
    ///
    /// # Errors
    /// As [`velocity`](Self::velocity); a derivative not finite at `q`.
    pub fn linearise(&self, q: &[f64], u: &[f64]) -> Result<(Vec<f64>, Vec<f64>), ApiError> {
        let (n, m) = (self.n, self.m);
        self.velocity(q, u)?;
        let (_, controls) = self.fields(q)?;
        let mut d = vec![0.0; self.jacobians.n_outputs()];
        self.jacobians.eval(q, &mut d, &mut Vec::new());
        if d.iter().any(|v| !v.is_finite()) {
            return Err(ApiError::invalid(
                "q",
                format!(
                    "a derivative of the fields is not finite at q = {}",
                    floats(q)
                ),
            ));
        }
        // The weight of each field: 1 for the drift, u_i for g_i.
        let weights: Vec<f64> = self
            .has_drift
            .then_some(1.0)
            .into_iter()
            .chain(u.iter().copied())
            .collect();
        let mut a = vec![0.0; n * n];
        for (block, w) in d.chunks_exact((n * n).max(1)).zip(&weights) {
            // `block` is column by column: entry (i, j) at `j n + i`.
            for (j, column) in block.chunks_exact(n.max(1)).enumerate() {
                for (i, v) in column.iter().enumerate() {
                    if let Some(slot) = a.get_mut(i * n + j) {
                        *slot += w * v;
                    }
                }
            }
        }
        let mut b = vec![0.0; n * m];
        for (k, g) in controls.chunks_exact(n.max(1)).enumerate() {
            for (i, v) in g.iter().enumerate() {
                if let Some(slot) = b.get_mut(i * m + k) {
                    *slot = *v;
                }
            }
        }
        Ok((a, b))
    }

    /// The constraint values `c(q)`.
    ///
    /// # Errors
    /// `q` not `n` finite numbers.
    pub fn residuals(&self, q: &[f64]) -> Result<Vec<f64>, ApiError> {
        let q = self.state(q)?;
        self.constraints
            .values(q)
            .ok_or_else(|| ApiError::invalid("constraints", "do not evaluate"))
    }

    /// Whether `q` lies on `Q`: every `|c_k(q)| <= tolerance max(1, max_i |q_i|)`
    /// (relative to the state's size, the projection's stopping rule).
    ///
    /// # Errors
    /// The first constraint off (field `constraints[k]`), or `q` malformed.
    pub fn check(&self, q: &[f64], tolerance: f64) -> Result<(), ApiError> {
        let values = self.residuals(q)?;
        let scale = q.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
        match values
            .iter()
            .enumerate()
            .find(|(_, c)| c.is_nan() || c.abs() > tolerance * scale)
        {
            None => Ok(()),
            Some((k, c)) => Err(ApiError::invalid(
                format!("constraints[{k}]"),
                format!(
                    "{} at q = {}: |c| / max(1, |q|_inf) = {} > tolerance {}",
                    json::num(*c),
                    floats(q),
                    json::num(c.abs() / scale),
                    json::num(tolerance)
                ),
            )),
        }
    }

    /// The Gauss-Newton projection of `q` onto `Q` (lie's
    /// [`Constraints::project`]); `q` itself without constraints.
    ///
    /// # Errors
    /// `q` malformed, or the projection not converging from `q`.
    pub fn project(&self, q: &[f64]) -> Result<Vec<f64>, ApiError> {
        let q = self.state(q)?;
        self.constraints.project(q.to_vec()).ok_or_else(|| {
            ApiError::invalid(
                "q",
                format!(
                    "{}: Gauss-Newton onto the constraints did not converge in 60 steps",
                    floats(q)
                ),
            )
        })
    }
}
