//! `chaplygin brackets` and `chaplygin stlc`: the Lie brackets of a system up to a depth
//! (printed symbolically and, at a point, evaluated with the rank of their span in
//! `T_q Q`, the singular values and the margin), and Sussmann's sufficient condition for
//! small-time local controllability at an equilibrium (Section 4.3).
//!
//! `SPEC.json` is a system file or a built-in system request, read by
//! [`System::from_json_text`] (docs/lie.md, "System files"); the analysis is
//! [`Analysis::lyndon`] with [`Analysis::rank_at`] and [`sussmann`]. `cargo xtask
//! brackets` / `cargo xtask stlc` call [`brackets`] and [`stlc`] too.

use crate::audit::System;
use crate::error::ApiError;
use chaplygin_lie::Expr;
use chaplygin_lie::SymbolicSystem;
use chaplygin_lie::analysis::{Analysis, RankReport};
use chaplygin_lie::basis::lyndon_count;
use chaplygin_lie::builtin::sample_seed;
use chaplygin_lie::poly::{PrintOptions, Printer};
use chaplygin_lie::rank::RankOptions;
use chaplygin_lie::spec::Loaded;
use chaplygin_lie::sussmann::{SussmannReport, sussmann};
use serde::Serialize;
use std::fmt;

/// The spec format and what `brackets` and `stlc` print, as the command line's help
/// shows it.
pub const FORMAT: &str = concat!(
    "\
SPEC.json: a system file {\"name\", \"state\", \"parameters\"?, \"drift\"?, \"controls\",
\"constraints\"?, \"sample\"?, \"equilibrium\"?, \"depth\"?} or a built-in system request
{\"system\": \"knife_edge\" | \"knife_edge_sigma\" | \"rolling_disk\" | \"rolling_sphere\" |
\"rolling_sphere_framed\" | \"knife_edge_dynamic\" | \"rolling_sphere_dynamic\",
\"surface\": {..}, \"disk_radius\"?, \"ball_radius\"?, \"depth\"?}
with the surface schema of `chaplygin simulate` (same fields, same defaults):
",
    crate::surface::surface_format!(),
    "            (\"field\"?: v: optional, v when left out; \"sample_box\" is needed here
            for an implicit surface: sampled points are drawn in it, then projected)
See docs/lie.md, \"System files\".

brackets: every bracket of the Lyndon basis up to depth K (default: the file's \"depth\",
  else the system's), tagged with its degrees in f and each g_i, printed simplified.
  With --at: each bracket's value at that point, the rank of their span in T_q Q, its
  dimension, the margin (smallest over largest singular value) and the singular values.
stlc: Sussmann's sufficient condition at the equilibrium (the file's \"equilibrium\",
  changed by --at): the bad brackets (odd degree in f, even in each g_i), whether each
  is neutralised by good brackets of lower degree, and the verdict.

"
);

/// Which command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// `brackets`.
    Brackets,
    /// `stlc`.
    Stlc,
}

/// One state set at the point: `name=value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// The state's name.
    pub name: String,
    /// Its value (finite).
    pub value: f64,
}

/// The states `--at name=value,...` sets; an empty list is the file's equilibrium or the
/// first seeded sample of `Q` itself.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Point(pub Vec<Assignment>);

impl std::str::FromStr for Point {
    type Err = String;

    /// `name=value,...` with finite values; empty parts are skipped.
    fn from_str(text: &str) -> Result<Self, String> {
        text.split(',')
            .filter(|p| !p.trim().is_empty())
            .map(|part| {
                let (name, value) = part
                    .split_once('=')
                    .filter(|(name, _)| !name.trim().is_empty())
                    .ok_or_else(|| format!("expected name=value, found `{part}`"))?;
                let v = value
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        format!(
                            "--at {}: `{}` is not a finite number",
                            name.trim(),
                            value.trim()
                        )
                    })?;
                Ok(Assignment {
                    name: name.trim().to_owned(),
                    value: v,
                })
            })
            .collect::<Result<_, _>>()
            .map(Point)
    }
}

/// A relative rank tolerance: a number in `(0, 1)` (a singular value counts when above
/// the tolerance times the largest, so 1 or more would count none).
pub fn parse_tolerance(text: &str) -> Result<f64, String> {
    text.parse::<f64>()
        .ok()
        .filter(|t| *t > 0.0 && *t < 1.0)
        .ok_or_else(|| format!("expected a number in (0, 1), got `{text}`"))
}

/// The options `brackets`, `stlc` and `growth` share: the point, the rank tolerance, the
/// size limit and the output format (one definition, flattened into each command's
/// options).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[non_exhaustive]
pub struct Common {
    /// States set at the point (name=value,...); the others are the spec's equilibrium
    /// or, without one, the first seeded sample of Q.
    #[cfg_attr(feature = "clap", arg(long, value_name = "NAME=VALUE,..."))]
    pub at: Option<Point>,
    /// Print JSON instead of text.
    #[cfg_attr(feature = "clap", arg(long))]
    pub json: bool,
    /// Relative rank tolerance: a singular value counts when above TOL times the largest
    /// [default: 1e-8].
    #[cfg_attr(feature = "clap", arg(long, value_name = "TOL", allow_hyphen_values = true, value_parser = parse_tolerance))]
    pub tolerance: Option<f64>,
    /// The most brackets a depth may give (Witt's formula, counted before anything is
    /// built) [default: 100000].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", allow_hyphen_values = true, value_parser = clap::value_parser!(u64).range(1..))
    )]
    pub max_brackets: Option<u64>,
}

impl Common {
    /// The rank options: the defaults with [`tolerance`](Self::tolerance) if given.
    pub fn rank_options(&self) -> RankOptions {
        let mut rank = RankOptions::default();
        if let Some(t) = self.tolerance {
            rank.tolerance = t;
        }
        rank
    }
}

/// What to analyse and how (the options of `brackets` and `stlc` after the spec).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[non_exhaustive]
pub struct Options {
    /// Bracket depth (default: the spec's "depth", else the system's).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "K", allow_hyphen_values = true)
    )]
    pub depth: Option<usize>,
    /// The point, the tolerance, the size limit, JSON.
    #[cfg_attr(feature = "clap", command(flatten))]
    pub common: Common,
    /// The most terms printed of each component of a bracket; a longer one ends with
    /// `... (+N more terms)` [default: every term].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", allow_hyphen_values = true, value_parser = clap::value_parser!(u64).range(1..))
    )]
    pub max_terms: Option<u64>,
}

/// The default of [`Common::max_brackets`]: about 100 MB and a few seconds of symbolic
/// brackets (measured in docs/brackets.md).
pub const DEFAULT_MAX_BRACKETS: u64 = 100_000;

/// Refuses a depth (given by the option `flag`) whose Lyndon basis has more than
/// `max_brackets` brackets.
pub(crate) fn check_size(
    system: &SymbolicSystem,
    depth: usize,
    max_brackets: Option<u64>,
    flag: &str,
) -> Result<(), ApiError> {
    let letters = system.letters().len();
    let count = lyndon_count(letters, depth.saturating_add(1));
    let limit = max_brackets.unwrap_or(DEFAULT_MAX_BRACKETS);
    if count <= limit as f64 {
        return Ok(());
    }
    let shown = if count.is_finite() {
        format!("{count:.0}")
    } else {
        "more than 1e308".to_owned()
    };
    Err(ApiError::option(
        flag,
        format!(
            "{depth} gives {shown} brackets of {letters} fields (Witt's formula), more than the limit {limit}; give a smaller {flag}, or raise --max-brackets"
        ),
    ))
}

/// The point `at` asks for: the spec's equilibrium (else the first seeded sample of
/// `Q`, else the origin) with the named states set; `None` without `at` and without an
/// equilibrium.
pub fn point(loaded: &Loaded, at: Option<&Point>) -> Result<Option<Vec<f64>>, ApiError> {
    let Some(at) = at else {
        return Ok(loaded.equilibrium.clone());
    };
    let state = &loaded.built.symbolic.state;
    let mut q = loaded
        .equilibrium
        .clone()
        .or_else(|| loaded.built.sampler.sample(sample_seed(0, 0)))
        .unwrap_or_else(|| vec![0.0; state.len()]);
    for Assignment { name, value } in &at.0 {
        let i = state.iter().position(|s| s == name).ok_or_else(|| {
            ApiError::option(
                "--at",
                format!("`{name}` is not a state (states: {})", state.join(", ")),
            )
        })?;
        if let Some(slot) = q.get_mut(i) {
            *slot = *value;
        }
    }
    Ok(Some(q))
}

/// A loaded spec and where it came from (errors about the spec name it).
#[derive(Debug, Clone)]
pub struct Spec {
    /// The system, its sampler and its equilibrium.
    pub loaded: Loaded,
    /// The file, or `standard input`.
    pub source: String,
    /// Whether it is a built-in system request (which has no `"equilibrium"` field).
    pub builtin: bool,
}

/// Reads a spec (a system file or a built-in system request) from `text`; an error
/// names `source` (the file, or `standard input`) and the field.
pub fn load(text: &str, source: &str) -> Result<Spec, ApiError> {
    let system = System::from_json_text(text, Some(source))?;
    Ok(Spec {
        builtin: system.surface != "-",
        loaded: system.loaded,
        source: source.to_owned(),
    })
}

/// One bracket of the basis, with its value at the point if one was given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BracketItem {
    /// Whether it is bad in Sussmann's sense (odd degree in `f`, even in each `g_i`).
    pub bad: bool,
    /// Its label (`[g1,[f,g2]]`).
    pub bracket: String,
    /// Its degree in each control field.
    pub control_degrees: Vec<usize>,
    /// Its degree in the drift.
    pub drift_degree: usize,
    /// The field, printed in normal form when it is displayed or serialised (as a
    /// string), not before.
    pub field: NormalForm,
    /// Its value at the point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<Vec<f64>>,
}

/// A field printed in the polynomial normal form ([`Printer`]) only when it is written:
/// a report holds the expressions, and writing it streams one form after the other.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalForm {
    /// The components.
    pub components: Vec<Expr>,
    /// How it is printed.
    pub print: PrintOptions,
}

impl NormalForm {
    /// Writes the form with `printer` (which shares expansions between forms).
    pub fn write_with(&self, printer: &mut Printer, out: &mut dyn fmt::Write) -> fmt::Result {
        printer.write_field(&self.components, out).map(|_| ())
    }
}

impl fmt::Display for NormalForm {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write_with(&mut Printer::new(self.print), out)
    }
}

impl Serialize for NormalForm {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// What `brackets` reports (JSON keys in alphabetical order, as before).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BracketsReport {
    /// The point, if one was given.
    pub at: Option<Vec<f64>>,
    /// Every bracket of the Lyndon basis up to the depth.
    pub brackets: Vec<BracketItem>,
    /// The depth.
    pub depth: usize,
    /// The rank of their span at the point.
    pub rank: Option<RankReport>,
    /// The system's name.
    pub system: String,
    /// The state names (printed in the text form).
    #[serde(skip)]
    pub state: Vec<String>,
}

impl fmt::Display for BracketsReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            out,
            "{} (state {}), depth {}",
            self.system,
            self.state.join(", "),
            self.depth
        )?;
        // One printer for every bracket: a longer bracket's expansion reuses those of
        // the shorter ones it is built from.
        let mut printer = Printer::new(
            self.brackets
                .first()
                .map_or_else(PrintOptions::default, |b| b.field.print),
        );
        for b in &self.brackets {
            write!(out, "{:<24} = ", b.bracket)?;
            b.field.write_with(&mut printer, out)?;
            writeln!(out)?;
            if let Some(v) = &b.value {
                writeln!(out, "{:<24}   at q: {v:?}", "")?;
            }
        }
        if let (Some(r), Some(q)) = (&self.rank, &self.at) {
            writeln!(
                out,
                "at {q:?}: rank {} of {} (T_qQ dim {}), margin {:.3e}, singular values {:?}",
                r.summary.rank,
                r.dimension,
                r.summary.tangent_dimension,
                r.summary.margin,
                r.singular_values
            )?;
        }
        Ok(())
    }
}

/// What `stlc` reports: Sussmann's check at a point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StlcReport {
    /// The system's name.
    #[serde(skip)]
    pub system: String,
    /// The point.
    #[serde(skip)]
    pub at: Vec<f64>,
    /// The depth.
    #[serde(skip)]
    pub depth: usize,
    /// The check.
    #[serde(flatten)]
    pub check: SussmannReport,
}

impl fmt::Display for StlcReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = &self.check;
        writeln!(
            out,
            "{} at {:?}, depth {}",
            self.system, self.at, self.depth
        )?;
        writeln!(
            out,
            "accessibility rank {} of {}; good brackets span {}",
            r.accessibility_rank, r.dimension, r.good_rank
        )?;
        for b in &r.bad {
            writeln!(
                out,
                "  bad {:<24} |B| = {:.3e}  residual {:.3e}  {}",
                b.label, b.norm, b.residual, b.reason
            )?;
        }
        writeln!(out, "verdict: {} ({})", r.verdict, r.explanation)
    }
}

/// `brackets`: every bracket of the Lyndon basis up to the depth and, at the point
/// `options.common.at`, their values and the rank of their span in `T_q Q`.
pub fn brackets(spec: &Spec, options: &Options) -> Result<BracketsReport, ApiError> {
    let loaded = &spec.loaded;
    let depth = options.depth.unwrap_or(loaded.built.depth);
    let system = &loaded.built.symbolic;
    check_size(system, depth, options.common.max_brackets, "--depth")?;
    let analysis = Analysis::lyndon(system, depth)
        .map_err(|e| ApiError::invalid(&spec.source, e.to_string()))?;
    let at = match &options.common.at {
        Some(at) => point(loaded, Some(at))?,
        None => None,
    };
    // At the point: the rank report and the value of every evaluated bracket.
    let evaluated = match &at {
        Some(q) => {
            // On Q to 1e-9 (a configuration typed with ~10 significant digits):
            // a rank in T_q Q means nothing off Q.
            analysis
                .check_on_manifold(q, 1e-9)
                .map_err(|e| ApiError::invalid("--at", e.to_string()))?;
            let rank = analysis
                .rank_at(q, &options.common.rank_options())
                .map_err(|e| ApiError::invalid("--at", e.to_string()))?;
            let (fields, _, _) = analysis
                .evaluate(q)
                .map_err(|e| ApiError::invalid("--at", e.to_string()))?;
            let n = q.len();
            let values: Vec<(String, Vec<f64>)> = analysis
                .active()
                .iter()
                .enumerate()
                .filter_map(|(k, &i)| {
                    let b = analysis.brackets().get(i)?;
                    let v = fields.get(k * n..(k + 1) * n)?;
                    Some((b.label.clone(), v.to_vec()))
                })
                .collect();
            Some((rank, values))
        }
        None => None,
    };
    if let Some((_, values)) = &evaluated {
        if let Some((label, _)) = values
            .iter()
            .find(|(_, v)| v.iter().any(|x| !x.is_finite()))
        {
            return Err(ApiError::invalid(
                "--at",
                format!("the bracket {label} is not finite at this point"),
            ));
        }
    }
    let value_of = |label: &str| {
        evaluated.as_ref().and_then(|(_, values)| {
            values
                .iter()
                .find(|(l, _)| l == label)
                .map(|(_, v)| v.clone())
        })
    };
    let print = PrintOptions::with_max_terms(
        options
            .max_terms
            .map(|n| usize::try_from(n).unwrap_or(usize::MAX)),
    );
    let brackets = analysis
        .brackets()
        .iter()
        .map(|b| BracketItem {
            bad: b.is_bad(),
            bracket: b.label.clone(),
            control_degrees: b.control_degrees.clone(),
            drift_degree: b.drift_degree,
            field: NormalForm {
                components: b.field.clone(),
                print,
            },
            value: value_of(&b.label),
        })
        .collect();
    Ok(BracketsReport {
        at,
        brackets,
        depth,
        rank: evaluated.map(|(r, _)| r),
        system: system.name.clone(),
        state: system.state.clone(),
    })
}

/// `stlc`: Sussmann's sufficient condition at the equilibrium (changed by `options.common.at`).
pub fn stlc(spec: &Spec, options: &Options) -> Result<StlcReport, ApiError> {
    let loaded = &spec.loaded;
    let depth = options.depth.unwrap_or(loaded.built.depth);
    let system = &loaded.built.symbolic;
    check_size(system, depth, options.common.max_brackets, "--depth")?;
    let q0 = point(loaded, options.common.at.as_ref())?.ok_or_else(|| {
        let message = if spec.builtin {
            format!(
                "no equilibrium: a built-in system has none of its own; give the point with --at name=value,... (states: {})",
                system.state.join(", ")
            )
        } else {
            "no equilibrium: give \"equilibrium\" in the file or --at name=value,...".to_owned()
        };
        ApiError::invalid(&spec.source, message)
    })?;
    let check = sussmann(system, &q0, depth, &options.common.rank_options())
        .map_err(|e| ApiError::invalid("equilibrium", e.to_string()))?;
    Ok(StlcReport {
        system: system.name.clone(),
        at: q0,
        depth,
        check,
    })
}
