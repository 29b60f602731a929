//! `chaplygin.UserSystem`: a system file (the lie system-file schema, docs/brackets.md)
//! or a built-in system request as numbers, through `chaplygin_api::user::UserSystem`:
//! `fields(q)`, `velocity(q, u)`, `check(q)`, `project(q)`, `residuals(q)`, vectorised
//! over (k, n) states. `System.from_dict` / `System.from_file` make one; `brackets`,
//! `stlc` and `audit` take it as the spec it was read from.

use crate::errors;
use crate::shape::{ArrayArg, Rows};
use chaplygin_api::ApiError;
use chaplygin_api::user;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde_json::Value;
use std::path::PathBuf;

/// The default tolerance of `check`: the one `simulate` checks a start to.
const CHECK_TOLERANCE: f64 = chaplygin_api::state::START_TOLERANCE;

/// A user system: a system file (or a built-in system request) read by the api as
/// `brackets` reads it, its formulas compiled once. States are (n,) or (k, n) in the
/// order of `state_names`; controls (m,) or (k, m).
#[pyclass(module = "chaplygin", frozen)]
pub(crate) struct UserSystem {
    inner: user::UserSystem,
    /// The dict given, or the file's path.
    source: Source,
}

enum Source {
    Dict(Value),
    File(PathBuf),
}

/// The exception of a state-level error of row `i` (`q[3].constraints[0]` in a batch):
/// a state off `Q` or a failed projection is a `ManifoldError`, a malformed state a
/// `RequestError`.
fn row_error(py: Python<'_>, rows: &Rows, i: usize, e: &ApiError, manifold: bool) -> PyErr {
    let field = e.field().map(|f| match rows.batch {
        Some(_) if f == "q" || f.starts_with("q[") => {
            format!("q[{i}]{}", f.strip_prefix('q').unwrap_or(f))
        }
        Some(_) => format!("q[{i}].{f}"),
        None => f.to_owned(),
    });
    let err = if manifold {
        errors::manifold(py, e.one_line(), None)
    } else {
        errors::raise(py, e, errors::Stage::Request)
    };
    match err.value(py).setattr("field", field) {
        Ok(()) => err,
        Err(e) => e,
    }
}

impl UserSystem {
    /// Each row of `q` through `f`, the results concatenated; the first failure raised.
    fn rows<'py>(
        &self,
        py: Python<'py>,
        q: &ArrayArg<'py>,
        manifold: bool,
        f: impl Fn(&user::UserSystem, &[f64]) -> Result<Vec<f64>, ApiError> + Sync,
    ) -> PyResult<(Rows, Vec<f64>)> {
        let n = self.inner.state_names().len();
        let rows = Rows::read(q, n, "q")?;
        let out = py.detach(|| {
            let mut out = Vec::with_capacity(rows.data.len());
            for (i, q) in rows.chunks(n).enumerate() {
                out.extend(f(&self.inner, q).map_err(|e| (i, e))?);
            }
            Ok::<_, (usize, ApiError)>(out)
        });
        match out {
            Ok(out) => Ok((rows, out)),
            Err((i, e)) => Err(row_error(py, &rows, i, &e, manifold)),
        }
    }
}

#[pymethods]
impl UserSystem {
    /// The system file's `name` (or the built-in system's).
    #[getter]
    fn name(&self) -> String {
        self.inner.system.system.clone()
    }

    /// The state names, in the order of every state array.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names().to_vec()
    }

    /// `u1, ..., um`: one control per control field, in their order.
    #[getter]
    fn control_names(&self) -> Vec<String> {
        (1..=self.inner.controls())
            .map(|i| format!("u{i}"))
            .collect()
    }

    /// `dim Q` (the file's `dimension`, else states minus constraints).
    #[getter]
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }

    /// Whether the system has a drift.
    #[getter]
    fn has_drift(&self) -> bool {
        self.inner.has_drift()
    }

    /// The parameters with the values used, by name.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.inner.system.parameters)
    }

    /// The drift `f(q)` (zeros without one) and the control fields `g_i(q)` of
    /// `qdot = f(q) + sum_i g_i(q) u_i`: shapes (n,) and (m, n), or (k, n) and (k, m, n).
    fn fields<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (n, m) = (self.inner.state_names().len(), self.inner.controls());
        let (rows, out) = self.rows(py, &q, false, |s, q| {
            let (f, g) = s.fields(q)?;
            Ok([f, g].concat())
        })?;
        let (drift, controls): (Vec<f64>, Vec<f64>) = {
            let mut drift = Vec::new();
            let mut controls = Vec::new();
            for row in out.chunks_exact(n + m * n) {
                let (f, g) = row.split_at(n);
                drift.extend_from_slice(f);
                controls.extend_from_slice(g);
            }
            (drift, controls)
        };
        Ok((
            rows.shaped(py, drift, &[n])?,
            rows.shaped(py, controls, &[m, n])?,
        ))
    }

    /// `qdot = f(q) + sum_i g_i(q) u_i`: q (n,) or (k, n), u (m,) or (k, m) (one of
    /// either is used for every row of the other); shape (n,) or (k, n).
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        u: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (n, m) = (self.inner.state_names().len(), self.inner.controls());
        let q_rows = Rows::read(&q, n, "q")?;
        let u_rows = Rows::read(&u, m, "u")?;
        let batch = match (q_rows.batch, u_rows.batch) {
            (Some(a), Some(b)) if a != b => {
                return Err(PyValueError::new_err(format!(
                    "q has {a} rows and u has {b}: give as many, or one of either"
                )));
            }
            (a, b) => a.or(b),
        };
        let qs: Vec<&[f64]> = q_rows.chunks(n).collect();
        let us: Vec<&[f64]> = u_rows.chunks(m).collect();
        let out = py.detach(|| {
            let mut out = Vec::with_capacity(batch.unwrap_or(1) * n);
            for i in 0..batch.unwrap_or(1) {
                let (Some(q), Some(u)) = (qs.get(i).or(qs.first()), us.get(i).or(us.first()))
                else {
                    break;
                };
                out.extend(self.inner.velocity(q, u).map_err(|e| (i, e))?);
            }
            Ok::<_, (usize, ApiError)>(out)
        });
        let shape = Rows {
            data: Vec::new(),
            batch,
        };
        match out {
            Ok(out) => shape.shaped(py, out, &[n]),
            Err((i, e)) => Err(row_error(py, &shape, i, &e, false)),
        }
    }

    /// The linearisation of `qdot = f(q) + G(q) u` at one state `q` (n,) and control
    /// `u` (m,), in the ambient coordinates: `(A, B)` with `A = D(f + G u)(q)` (n, n)
    /// from the exact symbolic derivatives of the fields and `B = G(q)` (n, m).
    fn linearise<'py>(
        &self,
        py: Python<'py>,
        q: numpy::PyArrayLike1<'py, f64, numpy::AllowTypeChange>,
        u: numpy::PyArrayLike1<'py, f64, numpy::AllowTypeChange>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (n, m) = (self.inner.state_names().len(), self.inner.controls());
        let (q, u) = (q.as_array().to_vec(), u.as_array().to_vec());
        let (a, b) = py
            .detach(|| self.inner.linearise(&q, &u))
            .map_err(|e| crate::api_err(py, &e))?;
        Ok((
            crate::shape::matrix(py, a, n, n)?.into_any(),
            crate::shape::matrix(py, b, n, m)?.into_any(),
        ))
    }

    /// The constraint values `c(q)`: shape (c,) or (k, c).
    fn residuals<'py>(&self, py: Python<'py>, q: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let c = self.inner.system.loaded.built.symbolic.constraints.len();
        let (rows, out) = self.rows(py, &q, false, user::UserSystem::residuals)?;
        rows.shaped(py, out, &[c])
    }

    /// Returns None when every state lies on `Q`: each `|c_k(q)| <= tolerance
    /// max(1, |q|_inf)` (default: the tolerance `simulate` checks a start to); else
    /// raises `ManifoldError` naming the first state and constraint that fails
    /// (`.field` `constraints[1]`, or `q[3].constraints[1]`).
    #[pyo3(signature = (q, tolerance = CHECK_TOLERANCE))]
    fn check(&self, py: Python<'_>, q: ArrayArg<'_>, tolerance: f64) -> PyResult<()> {
        self.rows(py, &q, true, |s, q| {
            s.check(q, tolerance).map(|()| Vec::new())
        })
        .map(|_| ())
    }

    /// The projection onto `Q = {c(q) = 0}` by Gauss-Newton with minimum-norm steps
    /// (the system-file sampler's): shape (n,) or (k, n); `q` itself without
    /// constraints. Raises `ManifoldError` where it does not converge.
    fn project<'py>(&self, py: Python<'py>, q: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.state_names().len();
        let (rows, out) = self.rows(py, &q, true, user::UserSystem::project)?;
        rows.shaped(py, out, &[n])
    }

    /// The spec as `brackets`, `stlc` and `audit` take it: the dict given, or the
    /// file's path.
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.source {
            Source::Dict(value) => crate::to_python(py, value),
            Source::File(path) => Ok(path.clone().into_pyobject(py)?.into_any()),
        }
    }

    /// The system file as a dict (read back from the file for `from_file`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.source {
            Source::Dict(value) => crate::to_python(py, value),
            Source::File(path) => {
                let text = std::fs::read_to_string(path)?;
                let value: Value = serde_json::from_str(&text)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                crate::to_python(py, &value)
            }
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "UserSystem({}, states={})",
            self.inner.system.system,
            self.inner.state_names().join(", ")
        )
    }
}

/// `System.from_dict`: errors name `spec` and the field, as `brackets` names them.
pub(crate) fn from_dict(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<UserSystem> {
    let value = crate::to_value(spec)?;
    let kept = value.clone();
    let inner = py
        .detach(|| user::UserSystem::from_value(value, "spec"))
        .map_err(|e| crate::api_err(py, &e))?;
    Ok(UserSystem {
        inner,
        source: Source::Dict(kept),
    })
}

/// `System.from_file`: errors name the path and the field, as the command line names
/// them.
pub(crate) fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<UserSystem> {
    let text = std::fs::read_to_string(&path)?;
    let source = path.display().to_string();
    let inner = py
        .detach(|| user::UserSystem::from_json_text(&text, &source))
        .map_err(|e| crate::api_err(py, &e))?;
    Ok(UserSystem {
        inner,
        source: Source::File(path),
    })
}
