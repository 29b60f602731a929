//! The controllability audit as a contract: which systems to sweep ([`System`], from a
//! built-in system request or a system file), how ([`AuditOptions`]), the typed report
//! with one [`AuditRow`] per system ([`AuditReport`]: `Serialize`, and a Markdown table
//! by `Display`), and the exact merge of shard reports ([`merge`]).
//!
//! The sweep itself (seeded sampling on `Q`, brackets and rank in parallel on the current
//! rayon pool) is [`chaplygin_lie::audit::audit`]; this module checks the request, names
//! every row by its identity (system, surface, every parameter of both, spec file) and
//! does no I/O: `cargo xtask controllability-audit`, `cargo xtask audit-merge` and any
//! other front end read the files and print the results.
//!
//! ```
//! use chaplygin_api::audit::{AuditOptions, AuditRequest, System, run};
//! let system = System::from_json_text(
//!     r#"{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 1}"#,
//!     None,
//! )?;
//! let mut options = AuditOptions::default();
//! options.samples = 200;
//! let report = run(&AuditRequest::new(vec![system], options))?;
//! let row = &report.rows[0];
//! // The equal-radius ball on the sphere: never full rank.
//! assert!(row.rank_max < row.dimension);
//! assert_eq!(row.parameters["ball_radius"], 1.0);
//! assert_eq!(row.parameters["sphere_radius"], 1.0);
//! assert!(report.to_string().contains("| rolling_sphere | sphere(R=1) | ball_radius=1 |"));
//! # Ok::<(), chaplygin_api::ApiError>(())
//! ```

use crate::brackets::check_size;
use crate::checked::{Positive, present};
use crate::error::ApiError;
use chaplygin_geometry::SurfaceSpec;
use chaplygin_lie::audit::{self as engine, Sweep, VerdictCounts, Worst, shard_range};
use chaplygin_lie::builtin::{BuiltinRequest, build, default_requests};
use chaplygin_lie::growth::GrowthSweep;
use chaplygin_lie::rank::RankOptions;
use chaplygin_lie::sketch::{QuantileSketch, RELATIVE_ERROR, StoredSketch};
use chaplygin_lie::spec::{Loaded, load_value};
use chaplygin_systems::SystemKind;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

mod sweep;
pub use sweep::{
    MAX_SWEEP_VALUES, SweepAxis, SweepGrid, SweepSeries, plot_parameter, reports_by_point, series,
};
use sweep::{Pending, Source};

/// `value` as `T` through the contract's one reader ([`crate::checked::from_value_at`]);
/// an error names `source`, then the field inside the value (`surface.radius: ..`).
fn typed<T: DeserializeOwned>(value: Value, source: &str) -> Result<T, ApiError> {
    crate::checked::from_value_at(value, "").map_err(|e| within(e, source))
}

/// An error about a field of the value read from `source`, named `source` then the
/// field inside the value.
fn within(e: ApiError, source: &str) -> ApiError {
    match e {
        ApiError::Invalid { field, message } if field == "request" => {
            ApiError::invalid(source, message)
        }
        ApiError::Invalid { field, message } => {
            ApiError::invalid(source, format!("{field}: {message}"))
        }
        other => other,
    }
}

/// `text` as JSON; a syntax error names `source`.
fn json_value(text: &str, source: &str) -> Result<Value, ApiError> {
    serde_json::from_str(text.trim_start_matches('\u{feff}'))
        .map_err(|e| ApiError::invalid(source, format!("invalid JSON: {e}")))
}

pub use chaplygin_lie::builtin::{BuiltinSystem, Formulation};

/// A built-in system request:
/// `{"system": "rolling_disk", "surface": {"type": "sphere", "radius": 2}, "disk_radius": 0.5}`.
///
/// `"system"` is a [`BuiltinSystem`] name; `"surface"` is read by the api's one surface
/// reader ([`crate::surface::spec_from_json`]: the defaults and errors of `simulate`
/// and `plan`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct BuiltinSystemRequest {
    /// The system.
    pub system: BuiltinSystem,
    /// The surface (default: the plane `x3 = 0`).
    pub surface: SurfaceSpec,
    /// The disk radius `r`: required for the rolling disk, refused for the others (as
    /// in `simulate`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disk_radius: Option<f64>,
    /// The ball radius `r_s`: required for the rolling spheres, refused for the others.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ball_radius: Option<f64>,
    /// Bracket depth (default: 1 knife edge, 3 disk and framed sphere, 2 sphere).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<usize>,
}

/// A built-in system request as written; the surface is read by the surface reader.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BuiltinSystemJson {
    system: BuiltinSystem,
    #[serde(default, deserialize_with = "present")]
    surface: Option<Value>,
    #[serde(default, deserialize_with = "present")]
    disk_radius: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    ball_radius: Option<Positive>,
    #[serde(default, deserialize_with = "present")]
    depth: Option<usize>,
}

impl BuiltinSystemRequest {
    /// `system` on `surface` with the default parameters.
    pub fn new(system: BuiltinSystem, surface: SurfaceSpec) -> Self {
        Self {
            system,
            surface,
            disk_radius: None,
            ball_radius: None,
            depth: None,
        }
    }

    /// Reads a built-in system request; errors name `source` and the field inside it
    /// (`systems[1]: surface.radius: -1 must be ...`).
    ///
    /// # Errors
    /// An unknown system or field, a value of the wrong type, a surface the surface
    /// reader refuses, a radius that is not a finite number > 0.
    pub fn from_value(value: Value, source: &str) -> Result<Self, ApiError> {
        // The system first: the fields another system takes are no news beside it.
        if let Some(system) = value.get("system") {
            crate::checked::from_value_at::<BuiltinSystem>(system.clone(), "system")
                .map_err(|e| within(e, source))?;
        }
        let raw: BuiltinSystemJson = typed(value, source)?;
        let surface = match raw.surface {
            None => SurfaceSpec::plane(),
            Some(v) => {
                crate::surface::spec_from_json(v, "surface")
                    .map_err(|e| within(e, source))?
                    .0
            }
        };
        Ok(Self {
            system: raw.system,
            surface,
            disk_radius: raw.disk_radius.map(Positive::get),
            ball_radius: raw.ball_radius.map(Positive::get),
            depth: raw.depth,
        })
    }

    /// The request the lie crate builds from, after the checks a JSON value cannot
    /// express: a radius is finite and positive, and given only to the system it belongs
    /// to.
    fn checked(&self, source: &str) -> Result<BuiltinRequest, ApiError> {
        let name = self.system.name();
        let radius = |field: &str, value: Option<f64>, owner: SystemKind| {
            let Some(v) = value else {
                return match self.system.kind == owner {
                    true => Err(ApiError::invalid(
                        source,
                        format!("{field}: missing (required for {name})"),
                    )),
                    false => Ok(()),
                };
            };
            if self.system.kind != owner {
                let owners: Vec<&str> = BuiltinSystem::all()
                    .into_iter()
                    .filter(|s| s.kind == owner)
                    .map(BuiltinSystem::name)
                    .collect();
                return Err(ApiError::invalid(
                    source,
                    format!(
                        "{field}: only {} take {field}, not {name}",
                        owners.join(" and ")
                    ),
                ));
            }
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ApiError::invalid(
                    source,
                    format!("{field}: expected a finite number > 0, got {v}"),
                ))
            }
        };
        radius("disk_radius", self.disk_radius, SystemKind::RollingDisk)?;
        radius("ball_radius", self.ball_radius, SystemKind::RollingSphere)?;
        Ok(BuiltinRequest {
            system: self.system,
            surface: self.surface.clone(),
            disk_radius: self.disk_radius,
            ball_radius: self.ball_radius,
            depth: self.depth,
        })
    }
}

/// Every parameter of a surface as data, named `<type>_<field>` (`sphere_radius`,
/// `sphere_center`, `implicit_phi`, `implicit_sample_box`).
fn surface_parameters(
    surface: &SurfaceSpec,
    source: &str,
) -> Result<BTreeMap<String, Value>, ApiError> {
    let value = serde_json::to_value(surface)
        .map_err(|e| ApiError::invalid(source, format!("surface: {e}")))?;
    let Value::Object(fields) = value else {
        return Err(ApiError::invalid(source, "surface: not an object"));
    };
    let kind = fields
        .get("type")
        .and_then(Value::as_str)
        .unwrap_or("surface")
        .to_owned();
    Ok(fields
        .into_iter()
        .filter(|(k, _)| k != "type")
        .map(|(k, v)| (format!("{kind}_{k}"), v))
        .collect())
}

/// A system ready to audit or analyse: built (traced, with its sampler) and named by
/// what identifies its report row.
#[derive(Debug, Clone)]
pub struct System {
    /// The traced system, its sampler and equilibrium.
    pub loaded: Loaded,
    /// The system's name (`rolling_disk`, a system file's `name`).
    pub system: String,
    /// The surface label (`sphere(R=1)`; `-` for a system file).
    pub surface: String,
    /// Every parameter of the system and of its surface, as data.
    pub parameters: BTreeMap<String, Value>,
    /// The spec file it was read from, if any.
    pub spec: Option<String>,
    /// What it is rebuilt from at another point of a sweep.
    source: Source,
}

impl System {
    /// A built-in system.
    ///
    /// # Errors
    /// A radius out of range or given to the wrong system, a surface that does not build,
    /// an implicit surface without `sample_box`; each names `source` and the field.
    pub fn builtin(request: &BuiltinSystemRequest, source: &str) -> Result<Self, ApiError> {
        let request = request.checked(source)?;
        Self::from_lie_request(&request, source, None)
    }

    fn from_lie_request(
        request: &BuiltinRequest,
        source: &str,
        spec: Option<String>,
    ) -> Result<Self, ApiError> {
        let origin = Source::Builtin(BuiltinSystemRequest {
            system: request.system,
            surface: request.surface.clone(),
            disk_radius: request.disk_radius,
            ball_radius: request.ball_radius,
            depth: request.depth,
        });
        let built = build(request).map_err(|e| ApiError::invalid(source, e.to_string()))?;
        let mut parameters = surface_parameters(&request.surface, source)?;
        parameters.extend(
            built
                .parameters
                .iter()
                .map(|(k, v)| (k.clone(), Value::from(*v))),
        );
        Ok(Self {
            system: built.system.clone(),
            surface: built.surface.clone(),
            loaded: Loaded {
                built,
                equilibrium: None,
            },
            parameters,
            spec,
            source: origin,
        })
    }

    /// A system from a JSON value: a built-in system request (an object with a
    /// `"system"` key, [`BuiltinSystemRequest`]) or a system file
    /// ([`chaplygin_lie::spec`]). Errors name `source` (the file, `standard input`,
    /// `systems[2]`) and the field inside the value.
    ///
    /// # Errors
    /// Any malformed or out-of-range field.
    pub fn from_value(value: Value, source: &str, spec: Option<String>) -> Result<Self, ApiError> {
        if value.get("system").is_some() {
            let request = BuiltinSystemRequest::from_value(value, source)?.checked(source)?;
            return Self::from_lie_request(&request, source, spec);
        }
        let origin = Source::File(value.clone());
        let loaded = load_value(value).map_err(|e| ApiError::invalid(source, e.to_string()))?;
        let parameters = loaded
            .built
            .parameters
            .iter()
            .map(|(k, v)| (k.clone(), Value::from(*v)))
            .collect();
        Ok(Self {
            system: loaded.built.system.clone(),
            surface: loaded.built.surface.clone(),
            loaded,
            parameters,
            spec,
            source: origin,
        })
    }

    /// A system from JSON text, read from the spec file `spec` (which errors name; else
    /// `system`).
    ///
    /// # Errors
    /// Invalid JSON, or as [`System::from_value`].
    pub fn from_json_text(text: &str, spec: Option<&str>) -> Result<Self, ApiError> {
        let source = spec.unwrap_or("system");
        Self::from_value(json_value(text, source)?, source, spec.map(str::to_owned))
    }

    /// The default audit set: the knife edge and the rolling disk on the plane, sphere,
    /// hyperboloid, torus and ellipsoid; the rolling sphere on the plane and on spheres
    /// with radius ratios 2 and 1 (equal radii: not controllable, which the audit must
    /// show).
    ///
    /// # Errors
    /// None for the built-in set (a failure would be a bug reported as an error).
    pub fn defaults() -> Result<Vec<Self>, ApiError> {
        default_requests()
            .iter()
            .map(|r| Self::from_lie_request(r, "default audit set", None))
            .collect()
    }

    /// How reports and errors name the row: `rolling_disk on sphere(R=1)
    /// (disk_radius=0.25)`, with the spec file when there is one.
    pub fn label(&self) -> String {
        row_label(
            &self.system,
            &self.surface,
            &self.parameters,
            self.spec.as_deref(),
        )
    }
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), |f| f.to_string()),
        Value::String(s) => s.clone(),
        Value::Array(items) => {
            let parts: Vec<String> = items.iter().map(value_text).collect();
            format!("[{}]", parts.join(", "))
        }
        other => other.to_string(),
    }
}

/// The parameters a surface label does not show: the system's own, and an implicit
/// surface's sampling box (`k=v, ..`; `-` for none).
fn shown_parameters(surface: &str, parameters: &BTreeMap<String, Value>) -> String {
    let kind = surface.split('(').next().unwrap_or(surface);
    let of_surface = |k: &str| {
        surface != "-"
            && k.strip_prefix(kind)
                .is_some_and(|rest| rest.starts_with('_') && rest != "_sample_box")
    };
    let parts: Vec<String> = parameters
        .iter()
        .filter(|(k, _)| !of_surface(k))
        .map(|(k, v)| format!("{k}={}", value_text(v)))
        .collect();
    if parts.is_empty() {
        "-".to_owned()
    } else {
        parts.join(", ")
    }
}

fn row_label(
    system: &str,
    surface: &str,
    parameters: &BTreeMap<String, Value>,
    spec: Option<&str>,
) -> String {
    let mut s = format!("{system} on {surface}");
    let shown = shown_parameters(surface, parameters);
    if shown != "-" {
        s.push_str(&format!(" ({shown})"));
    }
    if let Some(spec) = spec {
        s.push_str(&format!(" [{spec}]"));
    }
    s
}

/// A shard: the `index`-th (0-based) of `count` contiguous slices of the samples, written
/// `I/N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Shard {
    /// `I`, from 0 to `count - 1`.
    pub index: usize,
    /// `N`, at least 1.
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl FromStr for Shard {
    type Err = String;

    /// `I/N` with `0 <= I < N`.
    fn from_str(text: &str) -> Result<Self, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| "expected I/N, e.g. 0/4 for the first of four shards".to_owned())?;
        let count = |s: &str, what: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| format!("{what} `{s}` is not an integer >= 0"))
        };
        let (index, count) = (count(i, "shard index")?, count(n, "shard count")?);
        match count {
            0 => Err("the shard count N must be at least 1".to_owned()),
            _ if index >= count => Err(format!(
                "shard index {index} is out of range for {count} shard(s): I is 0-based, from 0 to {}",
                count - 1
            )),
            _ => Ok(Self { index, count }),
        }
    }
}

impl TryFrom<String> for Shard {
    type Error = String;
    fn try_from(text: String) -> Result<Self, String> {
        text.parse()
    }
}

impl From<Shard> for String {
    fn from(s: Shard) -> Self {
        s.to_string()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// How the audit sweeps: `{"samples": 100000, "depth": 2, "seed": 0, "shard": "0/1",
/// "tolerance": 1e-8, "keep_margins": false, "growth": false}` (every field optional).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct AuditOptions {
    /// Samples per system in the whole (unsharded) sweep, at least 1.
    pub samples: usize,
    /// Bracket depth for every system (`None`: each system's own).
    pub depth: Option<usize>,
    /// The seed of the sampled configurations.
    pub seed: u64,
    /// The shard to run.
    pub shard: Shard,
    /// Relative rank tolerance in `(0, 1)`: a singular value counts when above it times
    /// the largest.
    pub tolerance: f64,
    /// Keep every margin, sorted, in every row (the report then grows with the samples;
    /// the quantiles and the merge need only the sketch).
    pub keep_margins: bool,
    /// Also the growth vector at every sample: the generic one, the histogram of the
    /// degrees of nonholonomy and the indices of the samples that are not regular.
    pub growth: bool,
    /// The most brackets a system's depth may give (Witt's formula, counted before
    /// anything is built; `None`:
    /// [`DEFAULT_MAX_BRACKETS`](crate::brackets::DEFAULT_MAX_BRACKETS), the limit of
    /// `brackets`).
    pub max_brackets: Option<u64>,
}

impl Default for AuditOptions {
    fn default() -> Self {
        let engine = engine::AuditOptions::default();
        Self {
            samples: engine.samples,
            depth: engine.depth,
            seed: engine.seed,
            shard: Shard::default(),
            tolerance: engine.rank.tolerance,
            keep_margins: false,
            growth: false,
            max_brackets: None,
        }
    }
}

impl AuditOptions {
    /// Checks what the types cannot: at least one sample, a tolerance in `(0, 1)`, a
    /// shard that holds samples.
    ///
    /// # Errors
    /// [`ApiError::Invalid`] naming the option and its value.
    pub fn check(&self) -> Result<(), ApiError> {
        self.check_holding(self.samples, "samples")
    }

    /// [`AuditOptions::check`] with the shard cut from `work` units (`what`: the samples,
    /// or a sweep's rows times samples).
    fn check_holding(&self, work: usize, what: &str) -> Result<(), ApiError> {
        if self.samples == 0 {
            return Err(ApiError::invalid(
                "samples",
                "0: the audit needs at least 1 sample",
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(ApiError::invalid(
                "tolerance",
                format!("expected a number in (0, 1), got {}", self.tolerance),
            ));
        }
        let Shard { index, count } = self.shard;
        if count == 0 || index >= count {
            return Err(ApiError::invalid(
                "shard",
                format!("{}: I must be in 0..N and N at least 1", self.shard),
            ));
        }
        let [lo, hi] = shard_range(work, (index, count));
        if lo == hi {
            return Err(ApiError::invalid(
                "shard",
                format!(
                    "{} of {work} {what} holds no samples: at most {work} shards",
                    self.shard
                ),
            ));
        }
        Ok(())
    }

    fn engine(&self) -> engine::AuditOptions {
        engine::AuditOptions {
            samples: self.samples,
            depth: self.depth,
            seed: self.seed,
            shard: (self.shard.index, self.shard.count),
            rank: RankOptions {
                tolerance: self.tolerance,
                ..RankOptions::default()
            },
            keep_margins: self.keep_margins,
            growth: self.growth,
        }
    }
}

/// The audit's options as a command line gives them: `chaplygin audit` and `cargo xtask
/// controllability-audit` take this one definition (its doc comments are their help).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[non_exhaustive]
pub struct CommandOptions {
    /// Samples per system in the whole (unsharded) sweep, at least 1.
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t = AuditOptions::default().samples))]
    pub samples: usize,
    /// Bracket depth for every system [default: each system's own: 1 for the knife
    /// edge, 3 for the disk and the framed ball, 2 for the ball; a system file's
    /// "depth"].
    #[cfg_attr(feature = "clap", arg(long, value_name = "K"))]
    pub depth: Option<usize>,
    /// The seed of the sampled configurations.
    #[cfg_attr(feature = "clap", arg(long, value_name = "S", default_value_t = 0))]
    pub seed: u64,
    /// Worker threads (0: rayon's default, RAYON_NUM_THREADS or one per core).
    #[cfg_attr(feature = "clap", arg(long, value_name = "T", default_value_t = 0))]
    pub threads: usize,
    /// Run only shard I of N. 0-based: I from 0 to N-1 (`--shard 0/4` .. `--shard 3/4`);
    /// shard I holds the samples [floor(samples I / N), floor(samples (I+1) / N)). Merge
    /// the shards' JSON reports with `cargo xtask audit-merge`.
    #[cfg_attr(feature = "clap", arg(long, value_name = "I/N", default_value = "0/1"))]
    pub shard: Shard,
    /// Relative rank tolerance in (0, 1): a singular value counts when above TOL times
    /// the largest [default: 1e-8].
    #[cfg_attr(feature = "clap", arg(long, value_name = "TOL", allow_hyphen_values = true, value_parser = crate::brackets::parse_tolerance))]
    pub tolerance: Option<f64>,
    /// Keep every margin, sorted, in the JSON report [default: off: the report keeps a
    /// constant-size margin sketch, enough for the percentiles and for merging; with
    /// this the memory and the report grow with the samples].
    #[cfg_attr(feature = "clap", arg(long))]
    pub keep_margins: bool,
    /// Also the growth vector at every sample: the generic one, the histogram of the
    /// degrees of nonholonomy and the seeded indices of the samples that are not regular
    /// (after the table, and in the JSON report as "growth") [default: off].
    #[cfg_attr(feature = "clap", arg(long))]
    pub growth: bool,
    /// Exit with status 1 when a row is not of full rank at every sample (for CI)
    /// [default: off: the table reports it and the exit status is 0].
    #[cfg_attr(feature = "clap", arg(long))]
    pub fail_on_deficient: bool,
    /// Audit every value of a parameter: NAME=a,b,c or NAME=start:stop:step (stop
    /// included), NAME as the report rows name it (ball_radius, disk_radius,
    /// sphere_radius, torus_major_radius, torus_minor_radius, hyperboloid_waist, a system
    /// file's parameter). Given again, the sweeps form a grid. Only the selected systems
    /// that have every swept parameter are audited, one row per grid point; --shard
    /// splits the rows times the samples [default: no sweep].
    #[cfg_attr(feature = "clap", arg(long = "sweep", value_name = "NAME=VALUES"))]
    pub sweep: Vec<SweepAxis>,
    /// With --sweep: draw the margins (minimum, p01, median; log scale) against the
    /// first swept parameter, one panel per system, rank-deficient values marked, to
    /// OUT.svg or OUT.png.
    #[cfg_attr(feature = "clap", arg(long, value_name = "OUT.svg|OUT.png", value_parser = file_name))]
    pub plot: Option<std::path::PathBuf>,
    /// With --sweep: write one JSON report per grid point into the directory DIR
    /// (created if missing), named by the point (ball_radius=1.json).
    #[cfg_attr(feature = "clap", arg(long, value_name = "DIR", value_parser = file_name))]
    pub sweep_reports: Option<std::path::PathBuf>,
    /// The most brackets a system's depth may give (Witt's formula, counted before
    /// anything is built) [default: 100000].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", allow_hyphen_values = true, value_parser = clap::value_parser!(u64).range(1..))
    )]
    pub max_brackets: Option<u64>,
}

/// The value parser of a file or directory option: a name, never `-` (standard output
/// carries the table) or empty.
///
/// # Errors
/// `-` and the empty name.
pub fn file_name(text: &str) -> Result<std::path::PathBuf, String> {
    match text {
        "-" => {
            Err("`-` is not accepted: the table is on standard output; give a file name".to_owned())
        }
        "" => Err("the file name is empty".to_owned()),
        _ => Ok(std::path::PathBuf::from(text)),
    }
}

impl Default for CommandOptions {
    fn default() -> Self {
        let o = AuditOptions::default();
        Self {
            samples: o.samples,
            depth: o.depth,
            seed: o.seed,
            threads: 0,
            shard: o.shard,
            tolerance: None,
            keep_margins: o.keep_margins,
            growth: o.growth,
            fail_on_deficient: false,
            sweep: Vec::new(),
            plot: None,
            sweep_reports: None,
            max_brackets: o.max_brackets,
        }
    }
}

impl CommandOptions {
    /// The sweep these options ask for.
    pub fn options(&self) -> AuditOptions {
        let defaults = AuditOptions::default();
        AuditOptions {
            samples: self.samples,
            depth: self.depth,
            seed: self.seed,
            shard: self.shard,
            tolerance: self.tolerance.unwrap_or(defaults.tolerance),
            keep_margins: self.keep_margins,
            growth: self.growth,
            max_brackets: self.max_brackets,
        }
    }

    /// The request for `systems` with these options and sweeps.
    ///
    /// # Errors
    /// A parameter swept twice or too large a grid (named `sweep`); `--plot` or
    /// `--sweep-reports` without `--sweep`.
    pub fn request(&self, systems: Vec<System>) -> Result<AuditRequest, ApiError> {
        let mut request = AuditRequest::new(systems, self.options());
        if self.sweep.is_empty() {
            for (given, option) in [
                (self.plot.is_some(), "--plot"),
                (self.sweep_reports.is_some(), "--sweep-reports"),
            ] {
                if given {
                    return Err(ApiError::option(
                        option,
                        "draws or splits a sweep: give --sweep NAME=VALUES too",
                    ));
                }
            }
        } else {
            request.sweep = Some(SweepGrid::new(self.sweep.clone())?);
        }
        Ok(request)
    }
}

/// The rows of `report` that are not of full rank at every sample, as one line for a
/// command that fails on them (`--fail-on-deficient`); `None` when every row is.
pub fn deficient_rows(report: &AuditReport) -> Option<String> {
    let rows: Vec<String> = report
        .rows
        .iter()
        .filter(|r| r.samples == 0 || r.rank_min < r.dimension)
        .map(|r| {
            format!(
                "{} (rank {}..{} of {})",
                r.label(),
                r.rank_min,
                r.rank_max,
                r.dimension
            )
        })
        .collect();
    (!rows.is_empty()).then(|| format!("not of full rank at every sample: {}", rows.join("; ")))
}

/// What to audit and how.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct AuditRequest {
    /// The systems, one report row each.
    pub systems: Vec<System>,
    /// The sweep.
    pub options: AuditOptions,
    /// The parameter grid: every system that has its parameters, at every point
    /// (`None`: each system once, as given).
    pub sweep: Option<SweepGrid>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRequest {
    #[serde(default)]
    systems: Option<Vec<Value>>,
    #[serde(default)]
    options: AuditOptions,
    #[serde(default)]
    sweep: Option<Vec<SweepAxis>>,
}

/// A row to run in this shard: a system of the request or one at a grid point, and its
/// samples.
struct Job<'a> {
    system: JobSystem<'a>,
    range: [usize; 2],
}

enum JobSystem<'a> {
    Given(&'a System),
    Swept(Box<Pending>),
}

impl Job<'_> {
    fn label(&self) -> String {
        match &self.system {
            JobSystem::Given(s) => s.label(),
            JobSystem::Swept(p) => p.label(),
        }
    }
}

impl AuditRequest {
    /// `systems` swept with `options`.
    pub fn new(systems: Vec<System>, options: AuditOptions) -> Self {
        Self {
            systems,
            options,
            sweep: None,
        }
    }

    /// The rows of this shard and their samples.
    fn jobs(&self) -> Result<Vec<Job<'_>>, ApiError> {
        let options = &self.options;
        let shard = (options.shard.index, options.shard.count);
        let Some(grid) = &self.sweep else {
            options.check()?;
            for (i, a) in self.systems.iter().enumerate() {
                if let Some(j) = self.systems.iter().take(i).position(|b| {
                    a.system == b.system
                        && a.surface == b.surface
                        && a.parameters == b.parameters
                        && a.spec == b.spec
                }) {
                    return Err(ApiError::invalid(
                        format!("systems[{i}]"),
                        format!(
                            "{} is systems[{j}] again: every row of a report is a different system",
                            a.label()
                        ),
                    ));
                }
            }
            let range = shard_range(options.samples, shard);
            return Ok(self
                .systems
                .iter()
                .map(|s| Job {
                    system: JobSystem::Given(s),
                    range,
                })
                .collect());
        };
        let rows = sweep::expand(&self.systems, grid)?;
        options.check_holding(
            rows.len().saturating_mul(options.samples),
            &format!("samples of {} rows", rows.len()),
        )?;
        let pieces = sweep::shard_pieces(rows.len(), options.samples, shard);
        let mut rows: Vec<Option<Pending>> = rows.into_iter().map(Some).collect();
        Ok(pieces
            .into_iter()
            .filter_map(|(r, range)| {
                let p = rows.get_mut(r)?.take()?;
                Some(Job {
                    system: JobSystem::Swept(Box::new(p)),
                    range,
                })
            })
            .collect())
    }

    /// Checks the options and the sweep without running anything.
    ///
    /// # Errors
    /// As [`run_with_progress`] before it starts.
    pub fn check(&self) -> Result<(), ApiError> {
        self.jobs().map(|_| ())
    }

    /// The rows this shard runs, by label, with their sample counts (for a progress
    /// display).
    ///
    /// # Errors
    /// As [`AuditRequest::check`].
    pub fn shard_rows(&self) -> Result<Vec<(String, usize)>, ApiError> {
        Ok(self
            .jobs()?
            .iter()
            .map(|j| (j.label(), j.range[1] - j.range[0]))
            .collect())
    }

    /// `{"systems": [..], "options": {..}, "sweep": ["ball_radius=0.25:4:0.05"]}`: each
    /// system a built-in system request or a system file; without `systems`, the default
    /// set ([`System::defaults`]); `sweep` optional ([`SweepAxis`]).
    ///
    /// # Errors
    /// Invalid JSON, an unknown field, a bad sweep, or a bad system (named `systems[i]`).
    pub fn from_json_text(text: &str) -> Result<Self, ApiError> {
        let raw: RawRequest = typed(json_value(text, "request")?, "request")?;
        let sweep = raw.sweep.map(SweepGrid::new).transpose()?;
        let systems = match raw.systems {
            None => System::defaults()?,
            Some(values) => values
                .into_iter()
                .enumerate()
                .map(|(i, v)| System::from_value(v, &format!("systems[{i}]"), None))
                .collect::<Result<_, _>>()?,
        };
        Ok(Self {
            sweep,
            ..Self::new(systems, raw.options)
        })
    }
}

/// The sample with the smallest margin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorstSample {
    /// Its index in the sweep.
    pub index: usize,
    /// Its state.
    pub state: Vec<f64>,
    /// Its margin.
    pub margin: f64,
    /// Its rank.
    pub rank: usize,
}

impl From<Worst> for WorstSample {
    fn from(w: Worst) -> Self {
        Self {
            index: w.index,
            state: w.state,
            margin: w.margin,
            rank: w.rank,
        }
    }
}

impl From<WorstSample> for Worst {
    fn from(w: WorstSample) -> Self {
        Self {
            index: w.index,
            state: w.state,
            margin: w.margin,
            rank: w.rank,
        }
    }
}

/// One system's audit. The first four fields are the row's identity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct AuditRow {
    /// The system (`rolling_disk`, a system file's `name`).
    pub system: String,
    /// The surface label (`sphere(R=1)`; `-` for a system file).
    pub surface: String,
    /// Every parameter of the system and the surface
    /// (`{"ball_radius": 1, "sphere_center": [0, 0, 0], "sphere_radius": 1}`).
    pub parameters: BTreeMap<String, Value>,
    /// The spec file the system was read from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spec: Option<String>,
    /// `dim Q`.
    pub dimension: usize,
    /// Bracket depth.
    pub depth: usize,
    /// The seed.
    pub seed: u64,
    /// The relative rank tolerance.
    pub tolerance: f64,
    /// Samples in the whole sweep.
    pub total_samples: usize,
    /// The sample indices `[start, end)` covered by this row.
    pub sample_range: [usize; 2],
    /// Samples evaluated (projection onto `Q` succeeded).
    pub samples: usize,
    /// Samples whose projection onto `Q` failed (not evaluated).
    pub failed_samples: usize,
    /// Smallest rank (0 when no sample was evaluated).
    pub rank_min: usize,
    /// Largest rank.
    pub rank_max: usize,
    /// Samples of full rank.
    pub full_rank_count: usize,
    /// `full_rank_count / samples` (0 for no samples).
    pub full_rank_fraction: f64,
    /// Smallest margin `s_min / s_max`, exact (`None`: no sample evaluated).
    pub margin_min: Option<f64>,
    /// The 1% quantile of the margin (lower nearest rank), within relative error
    /// `margin_quantile_error` of the exact one.
    pub margin_p01: Option<f64>,
    /// The median margin (lower nearest rank), within relative error
    /// `margin_quantile_error`.
    pub margin_median: Option<f64>,
    /// The relative error bound of the quantiles from the sketch
    /// ([`chaplygin_lie::sketch::RELATIVE_ERROR`]).
    pub margin_quantile_error: f64,
    /// The sketch of every margin: constant size, merged exactly by [`merge`].
    pub margin_sketch: QuantileSketch,
    /// Largest normal residual of the fields (0 for fields tangent to `Q`).
    pub normal_residual_max: f64,
    /// Samples where `dim T_q Q` from the constraints differs from `dimension`.
    pub tangent_dimension_mismatches: usize,
    /// The worst sample.
    pub worst: Option<WorstSample>,
    /// The brackets evaluated.
    pub brackets: Vec<String>,
    /// Wall-clock seconds (sampling + brackets + rank).
    pub seconds: f64,
    /// `samples / seconds`.
    pub samples_per_second: f64,
    /// Seconds in the bracket + rank evaluation alone (summed over threads).
    pub eval_seconds: f64,
    /// Every margin, sorted (with `keep_margins`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margins: Option<Vec<f64>>,
    /// The rank verdicts: full, ambiguous and deficient in `f64`, how many the
    /// double-double recheck decided, and the counts after it.
    pub verdicts: VerdictCounts,
    /// The growth vectors (with `growth`), merged exactly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub growth: Option<GrowthSweep>,
}

impl AuditRow {
    /// How reports and errors name the row (as [`System::label`]).
    pub fn label(&self) -> String {
        row_label(
            &self.system,
            &self.surface,
            &self.parameters,
            self.spec.as_deref(),
        )
    }

    fn same_identity(&self, other: &Self) -> bool {
        self.system == other.system
            && self.surface == other.surface
            && self.parameters == other.parameters
            && self.spec == other.spec
    }

    /// The row of `sweep`.
    fn new(system: &System, options: &AuditOptions, sweep: Sweep) -> Self {
        let sketch = sweep.sketch;
        let samples = sweep.samples;
        Self {
            system: system.system.clone(),
            surface: system.surface.clone(),
            parameters: system.parameters.clone(),
            spec: system.spec.clone(),
            dimension: sweep.dimension,
            depth: sweep.depth,
            seed: options.seed,
            tolerance: options.tolerance,
            total_samples: options.samples,
            sample_range: sweep.sample_range,
            samples,
            failed_samples: sweep.failed_samples,
            rank_min: sweep.rank_min,
            rank_max: sweep.rank_max,
            full_rank_count: sweep.full_rank_count,
            full_rank_fraction: fraction(sweep.full_rank_count, samples),
            margin_min: sketch.min(),
            margin_p01: sketch.quantile(0.01),
            margin_median: sketch.quantile(0.5),
            margin_quantile_error: RELATIVE_ERROR,
            margin_sketch: sketch,
            normal_residual_max: sweep.normal_residual_max,
            tangent_dimension_mismatches: sweep.tangent_dimension_mismatches,
            worst: sweep.worst.map(WorstSample::from),
            brackets: sweep.brackets,
            seconds: sweep.seconds,
            samples_per_second: samples as f64 / sweep.seconds.max(1e-12),
            eval_seconds: sweep.eval_seconds,
            margins: sweep.margins,
            verdicts: sweep.verdicts,
            growth: sweep.growth,
        }
    }
}

fn fraction(part: usize, whole: usize) -> f64 {
    if whole == 0 {
        0.0
    } else {
        part as f64 / whole as f64
    }
}

/// The audit's report: one row per system. `Display` writes the Markdown table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct AuditReport {
    /// The rows, in the order of the request's systems.
    pub rows: Vec<AuditRow>,
}

impl AuditReport {
    /// A report of `rows`.
    pub fn new(rows: Vec<AuditRow>) -> Self {
        Self { rows }
    }

    /// Reads a report as the audit writes it (`--json`) from `text`, read from `source`
    /// (a file name, for the errors). A row's margin sketch that this build does not read
    /// (another bucket mapping, or none: the logarithmic mapping of earlier builds; fields
    /// that do not fit) is [`ApiError::Sketch`], with the row's field and the typed
    /// reason ([`chaplygin_lie::sketch::StoredSketchError`]: the stored value and this
    /// build's); anything else malformed is [`ApiError::Invalid`] naming `source` and the
    /// field.
    ///
    /// # Errors
    /// As above; invalid JSON is [`ApiError::Invalid`].
    pub fn from_json_text(text: &str, source: &str) -> Result<Self, ApiError> {
        let value = json_value(text, source)?;
        check_sketches(&value, source)?;
        typed(value, source)
    }

    /// Whether every evaluated sample of every row is of full rank.
    pub fn all_full_rank(&self) -> bool {
        self.rows
            .iter()
            .all(|r| r.samples > 0 && r.rank_min == r.dimension)
    }
}

/// The margin sketches of a stored report's rows, read as [`StoredSketch`]s and checked
/// by the sketch's own reading (`QuantileSketch: TryFrom<StoredSketch>`, which its
/// `Deserialize` runs too), so that a refusal comes typed; a sketch of another shape is
/// left to the report's reader.
fn check_sketches(value: &Value, source: &str) -> Result<(), ApiError> {
    let rows = value.get("rows").and_then(Value::as_array);
    for (i, row) in rows.into_iter().flatten().enumerate() {
        let Some(stored) = row
            .get("margin_sketch")
            .and_then(|s| StoredSketch::deserialize(s).ok())
        else {
            continue;
        };
        if let Err(error) = QuantileSketch::try_from(stored) {
            return Err(ApiError::Sketch {
                report: source.to_owned(),
                field: format!("rows[{i}].margin_sketch.{}", error.field()),
                error,
            });
        }
    }
    Ok(())
}

fn sci(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$e}"))
}

impl fmt::Display for AuditReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let err = 100.0 * RELATIVE_ERROR;
        writeln!(
            f,
            "| system | surface | parameters | dim | depth | samples | rank min..max | full rank | f64 full / ambiguous / deficient | decided in double-double | still ambiguous | margin min | p01 (±{err}%) | median (±{err}%) | samples/s |"
        )?;
        writeln!(
            f,
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        )?;
        let mut notes = Vec::new();
        for r in &self.rows {
            let system = match &r.spec {
                Some(spec) => format!("{} ({spec})", r.system),
                None => r.system.clone(),
            };
            let failed = if r.failed_samples > 0 {
                format!(" ({} failed)", r.failed_samples)
            } else {
                String::new()
            };
            let v = &r.verdicts;
            // Samples neither full nor deficient are not evidence of a rank drop.
            let flag = if r.samples == 0 || v.deficient > 0 {
                match expected_deficiency(r) {
                    Some(why) => {
                        notes.push((r.label(), why));
                        format!(" **NOT FULL** (expected: note {})", notes.len())
                    }
                    None => " **NOT FULL**".to_owned(),
                }
            } else if r.rank_min < r.dimension {
                " (ambiguous)".to_owned()
            } else {
                String::new()
            };
            writeln!(
                f,
                "| {system} | {} | {} | {} | {} | {}{failed} | {}..{}{flag} | {:.2}% | {} / {} / {} | {} of {} | {} | {} | {} | {} | {:.3e} |",
                r.surface,
                shown_parameters(&r.surface, &r.parameters),
                r.dimension,
                r.depth,
                r.samples,
                r.rank_min,
                r.rank_max,
                100.0 * r.full_rank_fraction,
                v.full_f64,
                v.ambiguous_f64,
                v.deficient_f64,
                v.decided_by_recheck,
                v.rechecked,
                v.ambiguous,
                sci(r.margin_min, 2),
                sci(r.margin_p01, 2),
                sci(r.margin_median, 2),
                r.samples_per_second,
            )?;
        }
        for (i, (label, why)) in notes.iter().enumerate() {
            write!(f, "\nNote {}: {label}: {why}.", i + 1)?;
        }
        for r in &self.rows {
            if let Some(g) = &r.growth {
                write!(f, "\n{}: {g}", r.label())?;
            }
        }
        Ok(())
    }
}

/// Why a built-in row is rank deficient when that is the known, correct answer (the
/// table keeps the verdict and adds the reason as a note).
fn expected_deficiency(r: &AuditRow) -> Option<&'static str> {
    if r.spec.is_some() {
        return None;
    }
    let parameter = |name: &str| r.parameters.get(name).and_then(Value::as_f64);
    match (r.system.as_str(), r.surface.as_str()) {
        ("rolling_sphere_dynamic" | "rolling_sphere_framed", "plane") => Some(
            "the verdict is correct: on the plane the transported frame angle is a first \
             integral (N = 0 in (5.3)-(5.4)), so the reachable sets have one dimension less \
             than Q (docs/systems.md)",
        ),
        ("rolling_sphere" | "rolling_sphere_framed" | "rolling_sphere_dynamic", surface)
            if surface.starts_with("sphere")
                && parameter("ball_radius").is_some()
                && parameter("ball_radius") == parameter("sphere_radius") =>
        {
            Some(
                "the verdict is correct: a ball as large as the sphere it rolls on is not \
                 controllable (docs/audit.md)",
            )
        }
        _ => None,
    }
}

/// Where a sweep is, for a progress display.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum Progress<'a> {
    /// System `index` of `count` starts: `samples` to draw in this shard.
    Started {
        /// Its position in the request.
        index: usize,
        /// Systems in the request.
        count: usize,
        /// Its label ([`System::label`]).
        label: &'a str,
        /// Samples in this shard.
        samples: usize,
    },
    /// `done` samples of system `index` are finished (reported from the worker threads,
    /// so possibly out of order).
    Samples {
        /// Its position in the request.
        index: usize,
        /// Samples finished so far.
        done: usize,
    },
    /// System `index` is finished.
    Finished {
        /// Its position in the request.
        index: usize,
        /// Its row.
        row: &'a AuditRow,
    },
}

/// Runs the audit on a pool of `threads` worker threads (0: rayon's default,
/// `RAYON_NUM_THREADS` or one per core), as [`run_with_progress`].
///
/// # Errors
/// A pool that cannot be made (named `threads`), and as [`run_with_progress`].
pub fn run_on_threads(
    request: &AuditRequest,
    threads: usize,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<AuditReport, ApiError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ApiError::option("--threads", format!("{threads}: {e}")))?;
    pool.install(|| run_with_progress(request, progress))
}

/// Runs the audit (see [`run_with_progress`]).
///
/// # Errors
/// As [`run_with_progress`].
pub fn run(request: &AuditRequest) -> Result<AuditReport, ApiError> {
    run_with_progress(request, &|_| {})
}

/// Sweeps every system of the request on the current rayon pool (with a parameter
/// grid: every system that has its parameters, at every grid point, one row each),
/// reporting to `progress` as it goes.
///
/// # Errors
/// Bad options ([`AuditOptions::check`]), two systems with one identity, a bad sweep
/// (a parameter no system has, a value refused; named `sweep`), and an analysis that
/// fails (a tape that does not compile, a rank that does not converge at a sample: the
/// lowest such sample index), named `systems[i]` (`sweep` for a row of the grid).
pub fn run_with_progress(
    request: &AuditRequest,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<AuditReport, ApiError> {
    let options = &request.options;
    let jobs = request.jobs()?;
    let engine_options = options.engine();
    let count = jobs.len();
    let mut rows = Vec::with_capacity(count);
    for (index, job) in jobs.into_iter().enumerate() {
        let label = job.label();
        progress(Progress::Started {
            index,
            count,
            label: &label,
            samples: job.range[1] - job.range[0],
        });
        let built;
        let (system, at) = match &job.system {
            JobSystem::Given(s) => (*s, format!("systems[{index}]")),
            JobSystem::Swept(p) => {
                built = p.build("sweep")?;
                (&built, "sweep".to_owned())
            }
        };
        let depth = options.depth.unwrap_or(system.loaded.built.depth);
        check_size(
            &system.loaded.built.symbolic,
            depth,
            options.max_brackets,
            "--depth",
        )
        .map_err(|e| match e {
            ApiError::Option { option, message } => {
                ApiError::option(option, format!("{label}: {message}"))
            }
            other => other,
        })?;
        let sweep =
            engine::audit_range(&system.loaded.built, &engine_options, job.range, &|done| {
                progress(Progress::Samples { index, done });
            })
            .map_err(|e| ApiError::invalid(at.clone(), format!("{label}: {e}")))?;
        let row = AuditRow::new(system, options, sweep);
        progress(Progress::Finished { index, row: &row });
        rows.push(row);
    }
    Ok(AuditReport::new(rows))
}

/// Merges the reports of the shards of one audit (any number of reports, rows in any
/// order) into the report of the unsharded run: the same rows, in order of first
/// appearance, with the same numbers (timings are summed): the margin sketches are added,
/// and the exact margins concatenated when every shard kept them. Rows are matched by identity
/// (system, surface, parameters, spec file); a row alone that covers every sample is
/// taken as it is.
///
/// # Errors
/// No reports; shards of one row that disagree on the sweep (dimension, depth, seed,
/// tolerance, quantile error, samples, brackets); shards that overlap or leave gaps (and,
/// if that is because a row's parameters differ between reports, says so). Each names
/// the report and row (`reports[1].rows[0]`).
pub fn merge(reports: &[AuditReport]) -> Result<AuditReport, ApiError> {
    if reports.is_empty() {
        return Err(ApiError::invalid(
            "reports",
            "nothing to merge: no report given",
        ));
    }
    // (report, row) positions of each identity, in order of first appearance.
    let mut groups: Vec<Vec<(usize, usize, &AuditRow)>> = Vec::new();
    for (i, report) in reports.iter().enumerate() {
        for (j, row) in report.rows.iter().enumerate() {
            match groups
                .iter_mut()
                .find(|g| g.first().is_some_and(|(_, _, r)| r.same_identity(row)))
            {
                Some(g) => g.push((i, j, row)),
                None => groups.push(vec![(i, j, row)]),
            }
        }
    }
    if groups.is_empty() {
        return Err(ApiError::invalid(
            "reports",
            "nothing to merge: the reports have no rows",
        ));
    }
    let at = |i: usize, j: usize| format!("reports[{i}].rows[{j}]");
    let mut rows = Vec::with_capacity(groups.len());
    for group in &groups {
        let Some(&(i0, j0, first)) = group.first() else {
            continue;
        };
        for &(i, j, r) in group {
            let differs = [
                (
                    "dimension",
                    r.dimension != first.dimension,
                    r.dimension.to_string(),
                    first.dimension.to_string(),
                ),
                (
                    "depth",
                    r.depth != first.depth,
                    r.depth.to_string(),
                    first.depth.to_string(),
                ),
                (
                    "seed",
                    r.seed != first.seed,
                    r.seed.to_string(),
                    first.seed.to_string(),
                ),
                (
                    "tolerance",
                    r.tolerance.total_cmp(&first.tolerance).is_ne(),
                    r.tolerance.to_string(),
                    first.tolerance.to_string(),
                ),
                (
                    "margin_quantile_error",
                    r.margin_quantile_error
                        .total_cmp(&first.margin_quantile_error)
                        .is_ne(),
                    r.margin_quantile_error.to_string(),
                    first.margin_quantile_error.to_string(),
                ),
                (
                    "total_samples",
                    r.total_samples != first.total_samples,
                    r.total_samples.to_string(),
                    first.total_samples.to_string(),
                ),
                (
                    "brackets",
                    r.brackets != first.brackets,
                    r.brackets.join(" "),
                    first.brackets.join(" "),
                ),
            ];
            if let Some((field, _, v, v0)) = differs.into_iter().find(|d| d.1) {
                return Err(ApiError::invalid(
                    format!("{}.{field}", at(i, j)),
                    format!(
                        "{}: {v} where {} has {v0}; shards of one audit share it",
                        r.label(),
                        at(i0, j0)
                    ),
                ));
            }
        }
        let mut sorted: Vec<(usize, usize, &AuditRow)> = group.clone();
        sorted.sort_by_key(|(_, _, r)| r.sample_range);
        let total = first.total_samples;
        let mut next = 0;
        let mut gap = None;
        for &(i, j, r) in &sorted {
            if r.sample_range[0] != next {
                gap = Some(format!(
                    "{} covers {}..{} where a shard starting at {next} was expected",
                    at(i, j),
                    r.sample_range[0],
                    r.sample_range[1]
                ));
                break;
            }
            next = r.sample_range[1];
        }
        if gap.is_none() && next != total {
            gap = Some(format!("the shards cover only 0..{next}"));
        }
        if let Some(gap) = gap {
            let other = groups.iter().filter_map(|g| g.first()).find(|(_, _, r)| {
                r.system == first.system
                    && r.surface == first.surface
                    && r.spec == first.spec
                    && r.parameters != first.parameters
            });
            let hint = match other {
                Some(&(i, j, r)) => format!(
                    "; its parameters differ from those of {} ({}), which is not merged with it",
                    at(i, j),
                    r.label()
                ),
                None => String::new(),
            };
            return Err(ApiError::invalid(
                at(i0, j0),
                format!(
                    "{}: the shards do not tile 0..{total}: {gap}{hint}",
                    first.label()
                ),
            ));
        }
        if let [(_, _, only)] = sorted.as_slice() {
            rows.push((*only).clone());
            continue;
        }
        let mut sketch = QuantileSketch::new();
        for (_, _, r) in &sorted {
            sketch.merge(&r.margin_sketch);
        }
        let margins = sorted
            .iter()
            .map(|(_, _, r)| r.margins.clone())
            .collect::<Option<Vec<Vec<f64>>>>()
            .map(|parts| {
                let mut m: Vec<f64> = parts.into_iter().flatten().collect();
                m.sort_by(f64::total_cmp);
                m
            });
        let part = |f: fn(&AuditRow) -> usize| sorted.iter().map(|(_, _, r)| f(r)).sum::<usize>();
        let samples = part(|r| r.samples);
        let full = part(|r| r.full_rank_count);
        let seconds: f64 = sorted.iter().map(|(_, _, r)| r.seconds).sum();
        let worst = sorted
            .iter()
            .map(|(_, _, r)| r.worst.clone().map(Worst::from))
            .fold(None, Worst::worse)
            .map(WorstSample::from);
        rows.push(AuditRow {
            sample_range: [0, total],
            samples,
            failed_samples: part(|r| r.failed_samples),
            rank_min: sorted
                .iter()
                .filter(|(_, _, r)| r.samples > 0)
                .map(|(_, _, r)| r.rank_min)
                .min()
                .unwrap_or(0),
            rank_max: sorted.iter().map(|(_, _, r)| r.rank_max).max().unwrap_or(0),
            full_rank_count: full,
            full_rank_fraction: fraction(full, samples),
            margin_min: sketch.min(),
            margin_p01: sketch.quantile(0.01),
            margin_median: sketch.quantile(0.5),
            margin_sketch: sketch,
            normal_residual_max: sorted
                .iter()
                .map(|(_, _, r)| r.normal_residual_max)
                .fold(0.0, f64::max),
            tangent_dimension_mismatches: part(|r| r.tangent_dimension_mismatches),
            worst,
            seconds,
            samples_per_second: samples as f64 / seconds.max(1e-12),
            eval_seconds: sorted.iter().map(|(_, _, r)| r.eval_seconds).sum(),
            margins,
            verdicts: sorted
                .iter()
                .map(|(_, _, r)| r.verdicts.clone())
                .fold(VerdictCounts::default(), VerdictCounts::join),
            growth: sorted
                .iter()
                .map(|(_, _, r)| r.growth.clone())
                .collect::<Option<Vec<GrowthSweep>>>()
                .map(|parts| {
                    parts
                        .into_iter()
                        .fold(GrowthSweep::new(first.dimension), GrowthSweep::join)
                }),
            ..first.clone()
        });
    }
    Ok(AuditReport::new(rows))
}
