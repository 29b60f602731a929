//! `audit` and `merge`: the api's controllability audit (`chaplygin_api::audit::run` on
//! an `AuditRequest`) and its exact merge of shard reports (`audit::merge`); the report
//! kept as it is (`to_dict()` / `to_json()` the JSON report of `cargo xtask
//! controllability-audit --json`, `str()` its Markdown table), and picklable through that
//! JSON (exact: serde_json's `float_roundtrip`), so that shards can travel between
//! processes.

use chaplygin_api::audit::{self as api, AuditOptions, AuditRequest, System};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};
use std::path::PathBuf;

/// One system: a dict (a built-in system request or a system file, inline; errors name
/// `systems[i]`), or the path of a JSON file (the row's `spec`, as for xtask).
fn system(py: Python<'_>, i: usize, item: &Bound<'_, PyAny>) -> PyResult<System> {
    let built = if item.cast::<PyDict>().is_ok() {
        let value = crate::to_value(item)?;
        System::from_value(value, &format!("systems[{i}]"), None)
    } else {
        let path: PathBuf = item.extract()?;
        let text = std::fs::read_to_string(&path)?;
        let name = path.display().to_string();
        System::from_json_text(&text, Some(&name))
    };
    built.map_err(|e| crate::api_err(py, &e))
}

/// Sweeps Chow's rank condition (or the accessibility rank) over seeded configurations
/// of each system: `specs` a list of dicts (built-in system requests, system files) or
/// paths of JSON files, None for every built-in system on every built-in surface;
/// `options` the audit's options (`{"samples", "depth", "seed", "shard": "I/N",
/// "tolerance", "keep_margins"}`, each optional); `threads` the worker threads (0: one
/// per core). Every number is reproducible from the seed and the sample index alone,
/// whatever the threads and shards. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (specs = None, options = None, threads = 0))]
pub(crate) fn audit(
    py: Python<'_>,
    specs: Option<&Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyAny>>,
    threads: usize,
) -> PyResult<AuditReport> {
    let systems = match specs {
        None => System::defaults().map_err(|e| crate::api_err(py, &e))?,
        Some(list) => list
            .try_iter()?
            .enumerate()
            .map(|(i, item)| system(py, i, &item?))
            .collect::<PyResult<_>>()?,
    };
    let options: AuditOptions = match options {
        None => AuditOptions::default(),
        Some(o) => chaplygin_api::checked::from_value_at(crate::to_value(o)?, "options")
            .map_err(|e| crate::api_err(py, &e))?,
    };
    let request = AuditRequest::new(systems, options);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    let report = py
        .detach(|| pool.install(|| api::run(&request)))
        .map_err(|e| crate::api_err(py, &e))?;
    Ok(AuditReport { report })
}

/// The exact merge of the reports of an audit's shards (any order): the report of the
/// unsharded run, timings summed. Raises `RequestError` for shards that disagree,
/// overlap or leave gaps (`.field` `reports[1].rows[0]`).
#[pyfunction]
pub(crate) fn merge(py: Python<'_>, reports: Vec<PyRef<'_, AuditReport>>) -> PyResult<AuditReport> {
    let reports: Vec<api::AuditReport> = reports.iter().map(|r| r.report.clone()).collect();
    let report = py
        .detach(|| api::merge(&reports))
        .map_err(|e| crate::api_err(py, &e))?;
    Ok(AuditReport { report })
}

/// What the audit reports: one row per system (`rows`, as dicts), `to_dict()` /
/// `to_json()` the JSON report, `str()` the Markdown table.
#[pyclass(module = "chaplygin", frozen)]
pub(crate) struct AuditReport {
    report: api::AuditReport,
}

#[pymethods]
impl AuditReport {
    /// The report read back from its JSON (`to_json()`, or `--json` of `cargo xtask
    /// controllability-audit`).
    #[classmethod]
    fn from_json(_cls: &Bound<'_, PyType>, py: Python<'_>, text: &str) -> PyResult<Self> {
        let report = serde_json::from_str(text)
            .map_err(|e| crate::errors::request(py, format!("report: {e}"), "report"))?;
        Ok(Self { report })
    }

    /// The JSON report, as Python objects.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.report)
    }

    /// The JSON report (`pretty=True` indented).
    #[pyo3(signature = (pretty = false))]
    fn to_json(&self, pretty: bool) -> PyResult<String> {
        crate::to_json(&self.report, pretty)
    }

    /// The rows, one per system, as dicts.
    #[getter]
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.report.rows)
    }

    /// Whether every sample of every system had full rank.
    #[getter]
    fn all_full_rank(&self) -> bool {
        self.report.all_full_rank()
    }

    fn __str__(&self) -> String {
        self.report.to_string()
    }

    fn __repr__(&self) -> String {
        format!("AuditReport(rows={})", self.report.rows.len())
    }

    /// Pickled as its JSON (exact), so that a shard's report crosses processes.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from_json = slf.get_type().getattr("from_json")?;
        Ok((from_json, (slf.get().to_json(false)?,)))
    }
}
