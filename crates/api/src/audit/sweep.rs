//! Parameter sweeps of the audit: `ball_radius=0.25:4:0.05` (a range `start:stop:step`,
//! both ends included) or `sphere_radius=0.5,1,2` (a list), one [`SweepAxis`] per
//! parameter; several axes form a grid ([`SweepGrid`], the first axis slowest). Every
//! selected system that has every swept parameter (a system's own, `disk_radius`,
//! `ball_radius`, a system file's `parameters`, or a number of its surface, named as in
//! its report row: `sphere_radius`, `torus_minor_radius`, `hyperboloid_waist`) is audited
//! at every grid point, one report row each; the others are left out.
//!
//! A sweep shards like an audit: the work is the rows times the samples, cut into `N`
//! contiguous pieces of (row, sample range), so shard `I/N` holds whole rows and pieces
//! of rows, and [`super::merge`] of the shards' reports is the unsharded report.
//!
//! ```
//! use chaplygin_api::audit::{SweepAxis, SweepGrid};
//! let radius: SweepAxis = "ball_radius=0.25:1:0.25".parse().unwrap();
//! assert_eq!(radius.values, [0.25, 0.5, 0.75, 1.0]);
//! let grid = SweepGrid::new(vec![radius, "sphere_radius=1,2".parse().unwrap()]).unwrap();
//! assert_eq!(grid.len(), 8);
//! assert_eq!(grid.point(1), [("ball_radius", 0.25), ("sphere_radius", 2.0)]);
//! assert!("ball_radius=1:0:0.5".parse::<SweepAxis>().unwrap_err().contains("empty range"));
//! ```

use super::{AuditReport, AuditRow, System};
use crate::error::ApiError;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

/// The most values one axis, and the whole grid, may have.
pub const MAX_SWEEP_VALUES: usize = 100_000;

/// One swept parameter and its values, written `name=a,b,c` or `name=start:stop:step`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
#[non_exhaustive]
pub struct SweepAxis {
    /// The parameter, as report rows name it (`ball_radius`, `sphere_radius`).
    pub name: String,
    /// Its values, finite and distinct, in the order given.
    pub values: Vec<f64>,
}

/// `text` as a finite number, or why not (naming `what` and the text).
fn number(text: &str, what: &str) -> Result<f64, String> {
    let t = text.trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{what} `{t}` is not finite")),
        Err(_) => Err(format!("{what} `{t}` is not a number")),
    }
}

/// The decimal places a number literal is written with (`0.05`: 2, `1e-3`: 3, `4`: 0).
fn decimals(text: &str) -> i64 {
    let t = text.trim().to_ascii_lowercase();
    let (mantissa, exponent) = t.split_once('e').unwrap_or((&t, "0"));
    let places = mantissa.split_once('.').map_or(0, |(_, f)| f.len()) as i64;
    places - exponent.parse::<i64>().unwrap_or(0)
}

impl SweepAxis {
    /// `start, start + step, ...` up to `stop` included, each value rounded to the decimal
    /// places of `start` and `step` (so `0.25:4:0.05` holds exactly `1`, written `1`).
    fn range(name: &str, spec: &str) -> Result<Vec<f64>, String> {
        let parts: Vec<&str> = spec.split(':').collect();
        let [a, b, c] = parts.as_slice() else {
            return Err(format!(
                "{name}={spec}: a range is start:stop:step, e.g. {name}=0.25:4:0.05"
            ));
        };
        let (start, stop, step) = (
            number(a, &format!("{name}: start"))?,
            number(b, &format!("{name}: stop"))?,
            number(c, &format!("{name}: step"))?,
        );
        if step <= 0.0 {
            return Err(format!("{name}={spec}: the step {step} must be > 0"));
        }
        if stop < start {
            return Err(format!(
                "{name}={spec}: empty range (stop {stop} is below start {start})"
            ));
        }
        // The tolerance keeps `stop` itself when rounding puts it a hair past the count.
        let steps = ((stop - start) / step * (1.0 + 1e-12) + 1e-9).floor();
        if steps.is_nan() || steps >= MAX_SWEEP_VALUES as f64 {
            return Err(format!(
                "{name}={spec}: more than {MAX_SWEEP_VALUES} values; take a larger step"
            ));
        }
        let places = decimals(a).max(decimals(c));
        let round = |v: f64| match usize::try_from(places) {
            Ok(p) if p <= 15 => format!("{v:.p$}").parse().unwrap_or(v),
            _ => v,
        };
        let values: Vec<f64> = (0..=steps as usize)
            .map(|i| round(start + i as f64 * step))
            .collect();
        Ok(values)
    }

    fn list(name: &str, spec: &str) -> Result<Vec<f64>, String> {
        let mut values: Vec<f64> = Vec::new();
        for item in spec.split(',') {
            if item.trim().is_empty() {
                return Err(format!(
                    "{name}={spec}: an empty value in the list; write {name}=a,b,c"
                ));
            }
            let v = number(item, name)?;
            if values.contains(&v) {
                return Err(format!("{name}={spec}: the value {v} is listed twice"));
            }
            values.push(v);
        }
        if values.len() > MAX_SWEEP_VALUES {
            return Err(format!(
                "{name}={spec}: more than {MAX_SWEEP_VALUES} values"
            ));
        }
        Ok(values)
    }
}

impl FromStr for SweepAxis {
    type Err = String;

    /// `name=a,b,c` or `name=start:stop:step` (`stop` included when reached); the error
    /// is one line naming the part that is wrong.
    fn from_str(text: &str) -> Result<Self, String> {
        let Some((name, spec)) = text.split_once('=') else {
            return Err(format!(
                "`{text}`: expected NAME=VALUES, a list (ball_radius=0.5,1,2) or a range start:stop:step (ball_radius=0.25:4:0.05)"
            ));
        };
        let name = name.trim();
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!(
                "`{name}` is not a parameter name (letters, digits and `_`, as report rows name them: ball_radius, sphere_radius)"
            ));
        }
        let spec = spec.trim();
        if spec.is_empty() {
            return Err(format!("{name}=: no values"));
        }
        let values = if spec.contains(':') {
            Self::range(name, spec)?
        } else {
            Self::list(name, spec)?
        };
        Ok(Self {
            name: name.to_owned(),
            values,
        })
    }
}

impl fmt::Display for SweepAxis {
    /// `name=a,b,c`, every value written out (it parses back to the same axis).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let values: Vec<String> = self.values.iter().map(f64::to_string).collect();
        write!(f, "{}={}", self.name, values.join(","))
    }
}

impl TryFrom<String> for SweepAxis {
    type Error = String;
    fn try_from(text: String) -> Result<Self, String> {
        text.parse()
    }
}

impl From<SweepAxis> for String {
    fn from(a: SweepAxis) -> Self {
        a.to_string()
    }
}

/// The grid of several axes: every combination of their values, the first axis slowest.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct SweepGrid {
    axes: Vec<SweepAxis>,
}

impl SweepGrid {
    /// The grid of `axes`.
    ///
    /// # Errors
    /// No axis, a parameter swept twice, more than [`MAX_SWEEP_VALUES`] points in all
    /// (named `sweep`).
    pub fn new(axes: Vec<SweepAxis>) -> Result<Self, ApiError> {
        if axes.is_empty() {
            return Err(ApiError::invalid("sweep", "no parameter to sweep"));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes.iter().take(i).any(|b| b.name == a.name) {
                return Err(ApiError::invalid(
                    "sweep",
                    format!("{} is swept twice: give each parameter one axis", a.name),
                ));
            }
        }
        let points = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .filter(|&n| n <= MAX_SWEEP_VALUES);
        if points.is_none() {
            return Err(ApiError::invalid(
                "sweep",
                format!("the grid has more than {MAX_SWEEP_VALUES} points"),
            ));
        }
        Ok(Self { axes })
    }

    /// The axes, in order.
    pub fn axes(&self) -> &[SweepAxis] {
        &self.axes
    }

    /// The swept parameters, in order.
    pub fn names(&self) -> Vec<&str> {
        self.axes.iter().map(|a| a.name.as_str()).collect()
    }

    /// The number of grid points.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Whether the grid has no point (never, for a grid made by [`SweepGrid::new`] of
    /// parsed axes).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Grid point `index` (`0..len()`): each axis's name and value, the last axis
    /// fastest.
    pub fn point(&self, index: usize) -> Vec<(&str, f64)> {
        let mut rest = index;
        let mut point: Vec<(&str, f64)> = self
            .axes
            .iter()
            .rev()
            .map(|a| {
                let n = a.values.len().max(1);
                let v = a.values.get(rest % n).copied().unwrap_or(f64::NAN);
                rest /= n;
                (a.name.as_str(), v)
            })
            .collect();
        point.reverse();
        point
    }
}

/// What a system is rebuilt from with other parameters.
#[derive(Debug, Clone)]
pub(super) enum Source {
    /// A built-in system request.
    Builtin(super::BuiltinSystemRequest),
    /// A system file's JSON.
    File(Value),
}

/// A system at one grid point, not built yet: its identity and how to build it.
#[derive(Debug, Clone)]
pub(super) struct Pending {
    source: Source,
    system: String,
    surface: String,
    parameters: BTreeMap<String, Value>,
    spec: Option<String>,
}

impl Pending {
    pub(super) fn same_identity(&self, other: &Self) -> bool {
        self.system == other.system
            && self.surface == other.surface
            && self.parameters == other.parameters
            && self.spec == other.spec
    }

    pub(super) fn label(&self) -> String {
        super::row_label(
            &self.system,
            &self.surface,
            &self.parameters,
            self.spec.as_deref(),
        )
    }

    /// The system, built (traced).
    pub(super) fn build(&self, source: &str) -> Result<System, ApiError> {
        let system = match &self.source {
            Source::Builtin(request) => System::builtin(request, source)?,
            Source::File(value) => System::from_value(value.clone(), source, self.spec.clone())?,
        };
        Ok(System {
            spec: self.spec.clone(),
            ..system
        })
    }
}

/// `at` (`ball_radius=1`) for errors about one grid point.
fn point_text(point: &[(&str, f64)]) -> String {
    let parts: Vec<String> = point.iter().map(|(k, v)| format!("{k}={v}")).collect();
    parts.join(", ")
}

impl System {
    /// This system at `point`, not built yet; `None` when it lacks one of the swept
    /// parameters.
    ///
    /// # Errors
    /// A swept value the system or its surface refuses (named `sweep` and the value).
    pub(super) fn at(&self, point: &[(&str, f64)]) -> Result<Option<Pending>, ApiError> {
        if !point
            .iter()
            .all(|(k, _)| self.parameters.get(*k).is_some_and(Value::is_number))
        {
            return Ok(None);
        }
        let mut parameters = self.parameters.clone();
        for (k, v) in point {
            parameters.insert((*k).to_owned(), Value::from(*v));
        }
        // Named at the point: the system's parameters there, the surface by its kind (its
        // label shows the values before the sweep).
        let at_point = super::row_label(
            &self.system,
            self.surface.split('(').next().unwrap_or(&self.surface),
            &parameters,
            self.spec.as_deref(),
        );
        let bad = |e: ApiError| {
            ApiError::invalid(
                "sweep",
                format!("{}: {at_point}: {}", point_text(point), e.one_line()),
            )
        };
        let (source, surface) = match &self.source {
            Source::File(value) => {
                let mut value = value.clone();
                for (k, v) in point {
                    if let Some(p) = value.get_mut("parameters").and_then(Value::as_object_mut) {
                        p.insert((*k).to_owned(), Value::from(*v));
                    }
                }
                (Source::File(value), self.surface.clone())
            }
            Source::Builtin(request) => {
                let mut request = request.clone();
                let mut surface = serde_json::to_value(&request.surface)
                    .map_err(|e| bad(ApiError::invalid("surface", e.to_string())))?;
                let kind = surface
                    .get("type")
                    .and_then(Value::as_str)
                    .unwrap_or_default()
                    .to_owned();
                for &(k, v) in point {
                    match k {
                        "disk_radius" => request.disk_radius = Some(v),
                        "ball_radius" => request.ball_radius = Some(v),
                        _ => {
                            let field = k
                                .strip_prefix(kind.as_str())
                                .and_then(|f| f.strip_prefix('_'))
                                .unwrap_or(k);
                            if let Some(fields) = surface.as_object_mut() {
                                fields.insert(field.to_owned(), Value::from(v));
                            }
                        }
                    }
                }
                request.surface = crate::surface::spec_from_json(surface, "surface")
                    .map_err(bad)?
                    .0;
                request.checked("system").map_err(bad)?;
                let label = request.surface.label();
                (Source::Builtin(request), label)
            }
        };
        Ok(Some(Pending {
            source,
            system: self.system.clone(),
            surface,
            parameters,
            spec: self.spec.clone(),
        }))
    }
}

/// The rows of every selected system at every grid point, in request order, each
/// system's grid points in order; rows equal to an earlier one are left out.
///
/// # Errors
/// A parameter that no selected system has (naming it, and the parameters they have), a
/// scalar parameter swept where a system has a vector, and a value refused.
pub(super) fn expand(systems: &[System], grid: &SweepGrid) -> Result<Vec<Pending>, ApiError> {
    for name in grid.names() {
        if systems
            .iter()
            .any(|s| s.parameters.get(name).is_some_and(Value::is_number))
        {
            continue;
        }
        if let Some((s, v)) = systems
            .iter()
            .find_map(|s| s.parameters.get(name).map(|v| (s, v)))
        {
            return Err(ApiError::invalid(
                "sweep",
                format!(
                    "{name}: not a number in {} ({}): only numbers are swept",
                    s.label(),
                    super::value_text(v)
                ),
            ));
        }
        let mut known: Vec<&str> = systems
            .iter()
            .flat_map(|s| s.parameters.iter())
            .filter(|(_, v)| v.is_number())
            .map(|(k, _)| k.as_str())
            .collect();
        known.sort_unstable();
        known.dedup();
        return Err(ApiError::invalid(
            "sweep",
            format!(
                "{name}: unknown parameter: no selected system has it (theirs: {})",
                if known.is_empty() {
                    "none".to_owned()
                } else {
                    known.join(", ")
                }
            ),
        ));
    }
    let mut out: Vec<Pending> = Vec::new();
    for system in systems {
        for i in 0..grid.len() {
            if let Some(p) = system.at(&grid.point(i))? {
                if !out.iter().any(|q| q.same_identity(&p)) {
                    out.push(p);
                }
            }
        }
    }
    if out.is_empty() {
        return Err(ApiError::invalid(
            "sweep",
            format!(
                "no selected system has all of {} together",
                grid.names().join(", ")
            ),
        ));
    }
    Ok(out)
}

/// The part of `rows x samples` (row-major) that shard `index` of `count` holds: for each
/// row with samples in it, `(row, [lo, hi))`.
pub(super) fn shard_pieces(
    rows: usize,
    samples: usize,
    (index, count): (usize, usize),
) -> Vec<(usize, [usize; 2])> {
    let total = rows.saturating_mul(samples) as u128;
    let count = count.max(1) as u128;
    let cut = |i: u128| (total * i / count) as usize;
    let (a, b) = (cut(index as u128), cut(index as u128 + 1));
    (0..rows)
        .filter_map(|r| {
            let (r0, r1) = (r * samples, (r + 1) * samples);
            let (lo, hi) = (a.max(r0), b.min(r1));
            (lo < hi).then(|| (r, [lo - r0, hi - r0]))
        })
        .collect()
}

/// The report of each grid point: `(name, report)` with `name` the point's values
/// (`ball_radius=1`, `ball_radius=1,sphere_radius=2`), in order of first appearance; a row
/// without every one of `names` is in none.
pub fn reports_by_point(report: &AuditReport, names: &[&str]) -> Vec<(String, AuditReport)> {
    let mut out: Vec<(String, AuditReport)> = Vec::new();
    for row in &report.rows {
        let Some(parts) = names
            .iter()
            .map(|n| {
                row.parameters
                    .get(*n)
                    .map(|v| format!("{n}={}", super::value_text(v)))
            })
            .collect::<Option<Vec<String>>>()
        else {
            continue;
        };
        let name = parts.join(",");
        match out.iter_mut().find(|(n, _)| *n == name) {
            Some((_, r)) => r.rows.push(row.clone()),
            None => out.push((name, AuditReport::new(vec![row.clone()]))),
        }
    }
    out
}

/// One curve of a sweep: the rows of one system (and the other swept parameters) in the
/// order of `parameter`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SweepSeries {
    /// What the rows share: the row label without `parameter` (`rolling_sphere on sphere
    /// (ball_radius=1)` for a sweep of `sphere_radius`).
    pub label: String,
    /// `(value of parameter, row)`, by increasing value.
    pub rows: Vec<(f64, AuditRow)>,
}

/// The rows of `report` that have the number `parameter`, one [`SweepSeries`] per
/// identity apart from it (in order of first appearance).
pub fn series(report: &AuditReport, parameter: &str) -> Vec<SweepSeries> {
    let mut out: Vec<SweepSeries> = Vec::new();
    for row in &report.rows {
        let Some(x) = row.parameters.get(parameter).and_then(Value::as_f64) else {
            continue;
        };
        let mut rest = row.parameters.clone();
        rest.remove(parameter);
        // A surface's own parameter is in its label: name the surface by its type then.
        let kind = row.surface.split('(').next().unwrap_or(&row.surface);
        let surface = match parameter.strip_prefix(kind) {
            Some(field) if field.starts_with('_') => kind,
            _ => row.surface.as_str(),
        };
        let label = super::row_label(&row.system, surface, &rest, row.spec.as_deref());
        match out.iter_mut().find(|s| s.label == label) {
            Some(s) => s.rows.push((x, row.clone())),
            None => out.push(SweepSeries {
                label,
                rows: vec![(x, row.clone())],
            }),
        }
    }
    for s in &mut out {
        s.rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// The parameter on the horizontal axis of the figure of a sweep's report (merged or
/// not): `given`, which some row must have as a number, or else the one numeric
/// parameter whose value differs between rows.
///
/// # Errors
/// [`ApiError::Option`] (`--plot-parameter`) for a `given` no row has as a number, for a
/// report in which no parameter varies (not a sweep), and for one in which several do
/// (a grid: name the axis), each naming the parameters.
pub fn plot_parameter(report: &AuditReport, given: Option<&str>) -> Result<String, ApiError> {
    let mut values: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for row in &report.rows {
        for (name, value) in &row.parameters {
            if let Some(v) = value.as_f64() {
                let seen = values.entry(name).or_default();
                if !seen.iter().any(|s| s.to_bits() == v.to_bits()) {
                    seen.push(v);
                }
            }
        }
    }
    let varying: Vec<&str> = values
        .iter()
        .filter(|(_, v)| v.len() > 1)
        .map(|(n, _)| *n)
        .collect();
    let option = "--plot-parameter";
    match (given, varying.as_slice()) {
        (Some(name), _) if values.contains_key(name) => Ok(name.to_owned()),
        (Some(name), _) => Err(ApiError::option(
            option,
            format!(
                "`{name}`: no row has it as a number (theirs: {})",
                values.keys().copied().collect::<Vec<_>>().join(", ")
            ),
        )),
        (None, [one]) => Ok((*one).to_owned()),
        (None, []) => Err(ApiError::option(
            option,
            "no parameter differs between the rows: not the report of a sweep",
        )),
        (None, several) => Err(ApiError::option(
            option,
            format!(
                "several parameters differ between the rows ({}): name the one on the horizontal axis",
                several.join(", ")
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;

    fn axis(text: &str) -> Result<SweepAxis, String> {
        text.parse()
    }

    #[test]
    fn ranges_include_stop_and_round_to_the_literals() {
        let a = axis("ball_radius=0.25:4:0.05").unwrap();
        assert_eq!(a.values.len(), 76);
        assert_eq!(a.values[15], 1.0);
        assert_eq!(a.values[75], 4.0);
        assert_eq!(axis("r=1:2:0.3").unwrap().values, [1.0, 1.3, 1.6, 1.9]);
        assert_eq!(axis("r=1e-3:3e-3:1e-3").unwrap().values, [1e-3, 2e-3, 3e-3]);
        assert_eq!(axis("r=2:2:1").unwrap().values, [2.0]);
        assert_eq!(axis(" r = 3, 1,2 ").unwrap().values, [3.0, 1.0, 2.0]);
        let back = axis(&a.to_string()).unwrap();
        assert_eq!(back, a);
    }

    #[test]
    fn bad_axes_name_the_value() {
        for (text, says) in [
            ("ball_radius", "expected NAME=VALUES"),
            ("=1,2", "not a parameter name"),
            ("a-b=1", "`a-b` is not a parameter name"),
            ("r=", "no values"),
            ("r=1:2", "start:stop:step"),
            ("r=1:2:0", "step 0 must be > 0"),
            ("r=1:2:-1", "step -1 must be > 0"),
            ("r=2:1:0.5", "empty range (stop 1 is below start 2)"),
            ("r=1:inf:1", "stop `inf` is not finite"),
            ("r=NaN:1:1", "start `NaN` is not finite"),
            ("r=1,x", "r `x` is not a number"),
            ("r=1,,2", "an empty value"),
            ("r=1,2,1", "the value 1 is listed twice"),
            ("r=0:1:1e-9", "more than 100000 values"),
        ] {
            let err = axis(text).unwrap_err();
            assert!(err.contains(says), "{text}: {err}");
            assert!(!err.contains('\n'), "{text}: {err}");
        }
    }

    #[test]
    fn grid_points_run_last_axis_fastest() {
        let grid =
            SweepGrid::new(vec![axis("a=1,2").unwrap(), axis("b=10,20,30").unwrap()]).unwrap();
        assert_eq!(grid.len(), 6);
        let points: Vec<Vec<(&str, f64)>> = (0..6).map(|i| grid.point(i)).collect();
        assert_eq!(points[0], [("a", 1.0), ("b", 10.0)]);
        assert_eq!(points[2], [("a", 1.0), ("b", 30.0)]);
        assert_eq!(points[5], [("a", 2.0), ("b", 30.0)]);
        let twice = SweepGrid::new(vec![axis("a=1").unwrap(), axis("a=2").unwrap()]);
        assert!(twice.unwrap_err().to_string().contains("a is swept twice"));
        assert!(SweepGrid::new(Vec::new()).is_err());
        let big = SweepGrid::new(vec![axis("a=0:999:1").unwrap(), axis("b=0:999:1").unwrap()]);
        assert!(
            big.unwrap_err()
                .to_string()
                .contains("more than 100000 points")
        );
    }

    /// A value the system refuses is named with the system at that value, not with the
    /// parameters it had before the sweep.
    #[test]
    fn a_refused_value_names_the_system_at_that_value() {
        let ball = System::from_json_text(
            r#"{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 0.5}"#,
            None,
        )
        .unwrap();
        for (point, says) in [
            (
                [("ball_radius", 0.0)],
                "sweep: ball_radius=0: rolling_sphere on sphere (ball_radius=0): ",
            ),
            (
                [("sphere_radius", -1.0)],
                "sweep: sphere_radius=-1: rolling_sphere on sphere (ball_radius=0.5): ",
            ),
        ] {
            let err = ball
                .at(&point)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(err.starts_with(says), "{err}");
            assert!(!err.contains("R=1"), "{err}");
        }
    }

    /// The pieces of every shard tile rows x samples exactly, in order.
    #[test]
    fn shard_pieces_tile_the_work() {
        for (rows, samples, count) in [(3, 10, 1), (3, 10, 4), (5, 7, 35), (2, 3, 6), (4, 100, 3)] {
            let mut next = (0, 0);
            for i in 0..count {
                for (r, [lo, hi]) in shard_pieces(rows, samples, (i, count)) {
                    assert_eq!((r, lo), next, "{rows} {samples} {count}");
                    assert!(hi > lo && hi <= samples);
                    next = if hi == samples { (r + 1, 0) } else { (r, hi) };
                }
            }
            assert_eq!(next, (rows, 0));
        }
    }
}
