//! `brackets` and `stlc`: the api's `brackets::load` and `brackets::brackets` /
//! `brackets::stlc` with `brackets::Options`, their reports kept as they are (`to_dict()`
//! the command line's `--json`, `str()` its text).

use chaplygin_api::brackets::{self as api, Options, Point, Spec};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The spec: a dict (a system file or a built-in system request, inline), or the path
/// of a JSON file; errors name the path, or `spec` for a dict.
fn load(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<Spec> {
    let (text, source) = if crate::is_dict(spec) {
        let value = crate::to_value(spec)?;
        (crate::to_json(&value, false)?, "spec".to_owned())
    } else {
        let path: PathBuf = spec.extract()?;
        (std::fs::read_to_string(&path)?, path.display().to_string())
    };
    py.detach(|| api::load(&text, &source))
        .map_err(|e| crate::api_err(py, &e))
}

/// `at` as the command line's `--at name=value,...`: a dict `{name: value}` or that text.
fn point(py: Python<'_>, at: &Bound<'_, PyAny>) -> PyResult<Point> {
    let text = match at.cast::<PyDict>() {
        Ok(dict) => {
            let mut parts = Vec::new();
            for (name, value) in dict.iter() {
                parts.push(format!("{}={}", name.str()?, value.extract::<f64>()?));
            }
            parts.join(",")
        }
        Err(_) => at.extract::<String>()?,
    };
    text.parse::<Point>()
        .map_err(|message| crate::errors::request(py, format!("at: {message}"), "at"))
}

/// The options after the spec.
fn options(
    py: Python<'_>,
    depth: Option<usize>,
    at: Option<&Bound<'_, PyAny>>,
    tolerance: Option<f64>,
) -> PyResult<Options> {
    let mut options = Options::default();
    options.depth = depth;
    options.common.at = at.map(|a| point(py, a)).transpose()?;
    options.common.tolerance = tolerance
        .map(|t| {
            api::parse_tolerance(&t.to_string()).map_err(|message| {
                crate::errors::request(py, format!("tolerance: {message}"), "tolerance")
            })
        })
        .transpose()?;
    Ok(options)
}

/// Every bracket of the Lyndon basis up to `depth` (default: the spec's, else the
/// system's) and, at the point `at` (`{"x1": 0.5}` or `"x1=0.5,..."`: the spec's
/// equilibrium, else its first seeded sample, with those states set), their values and
/// the rank of their span in `T_q Q` with the margin and singular values.
///
/// `spec` is a system file or built-in system request: a dict, or the path of a JSON
/// file (docs/lie.md, "System files"). `tolerance` is the relative rank tolerance in
/// (0, 1) (default 1e-8). The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (spec, *, depth = None, at = None, tolerance = None))]
pub(crate) fn brackets(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    depth: Option<usize>,
    at: Option<&Bound<'_, PyAny>>,
    tolerance: Option<f64>,
) -> PyResult<BracketsReport> {
    let spec = load(py, spec)?;
    let options = options(py, depth, at, tolerance)?;
    let report = py
        .detach(|| api::brackets(&spec, &options))
        .map_err(|e| crate::api_err(py, &e))?;
    Ok(BracketsReport { report })
}

/// Sussmann's sufficient condition for small-time local controllability at the
/// equilibrium (the spec's `"equilibrium"`, changed by `at`), with brackets up to
/// `depth`: the bad brackets, whether each is neutralised, and the verdict. Arguments as
/// for `brackets`. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (spec, *, depth = None, at = None, tolerance = None))]
pub(crate) fn stlc(
    py: Python<'_>,
    spec: &Bound<'_, PyAny>,
    depth: Option<usize>,
    at: Option<&Bound<'_, PyAny>>,
    tolerance: Option<f64>,
) -> PyResult<StlcReport> {
    let spec = load(py, spec)?;
    let options = options(py, depth, at, tolerance)?;
    let report = py
        .detach(|| api::stlc(&spec, &options))
        .map_err(|e| crate::api_err(py, &e))?;
    Ok(StlcReport { report })
}

/// What `brackets` reports: `to_dict()` is `chaplygin brackets --json`, `str()` its
/// text; `rank` (None without a point), `full_rank`, `margin`, `singular_values`.
#[pyclass(module = "chaplygin", frozen)]
pub(crate) struct BracketsReport {
    report: api::BracketsReport,
}

#[pymethods]
impl BracketsReport {
    /// The report as `chaplygin brackets --json` prints it, as Python objects.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.report)
    }

    /// The report as the JSON text of `chaplygin brackets --json` (which is pretty;
    /// `pretty=False` for one line).
    #[pyo3(signature = (pretty = true))]
    fn to_json(&self, pretty: bool) -> PyResult<String> {
        crate::to_json(&self.report, pretty)
    }

    /// The system's name.
    #[getter]
    fn system(&self) -> String {
        self.report.system.clone()
    }

    /// The depth.
    #[getter]
    fn depth(&self) -> usize {
        self.report.depth
    }

    /// The rank of the brackets' span in `T_q Q` at the point (None without one).
    #[getter]
    fn rank(&self) -> Option<usize> {
        self.report.rank.as_ref().map(|r| r.summary.rank)
    }

    /// Whether the rank is `dim Q` (None without a point).
    #[getter]
    fn full_rank(&self) -> Option<bool> {
        self.report.rank.as_ref().map(|r| r.full_rank)
    }

    /// The smallest over the largest singular value in `T_q Q` (None without a point).
    #[getter]
    fn margin(&self) -> Option<f64> {
        self.report.rank.as_ref().map(|r| r.summary.margin)
    }

    /// The singular values, descending (None without a point).
    #[getter]
    fn singular_values(&self) -> Option<Vec<f64>> {
        self.report.rank.as_ref().map(|r| r.singular_values.clone())
    }

    fn __str__(&self) -> String {
        self.report.to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "BracketsReport(system={:?}, depth={}, brackets={})",
            self.report.system,
            self.report.depth,
            self.report.brackets.len()
        )
    }
}

/// What `stlc` reports: `to_dict()` is `chaplygin stlc --json`, `str()` its text;
/// `verdict`, `accessibility_rank`, `good_rank`, `dimension`.
#[pyclass(module = "chaplygin", frozen)]
pub(crate) struct StlcReport {
    report: api::StlcReport,
}

#[pymethods]
impl StlcReport {
    /// The report as `chaplygin stlc --json` prints it, as Python objects.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.report)
    }

    /// The report as the JSON text of `chaplygin stlc --json` (which is pretty;
    /// `pretty=False` for one line).
    #[pyo3(signature = (pretty = true))]
    fn to_json(&self, pretty: bool) -> PyResult<String> {
        crate::to_json(&self.report, pretty)
    }

    /// The verdict, as the JSON report writes it.
    #[getter]
    fn verdict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.report.check.verdict)
    }

    /// The rank of all brackets up to the depth at the point.
    #[getter]
    fn accessibility_rank(&self) -> usize {
        self.report.check.accessibility_rank
    }

    /// The rank of the good brackets up to the depth.
    #[getter]
    fn good_rank(&self) -> usize {
        self.report.check.good_rank
    }

    /// `dim Q`.
    #[getter]
    fn dimension(&self) -> usize {
        self.report.check.dimension
    }

    /// The point.
    #[getter]
    fn at(&self) -> Vec<f64> {
        self.report.at.clone()
    }

    fn __str__(&self) -> String {
        self.report.to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "StlcReport(system={:?}, depth={})",
            self.report.system, self.report.depth
        )
    }
}
