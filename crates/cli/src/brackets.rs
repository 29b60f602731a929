//! `chaplygin brackets` and `chaplygin stlc`: the Lie brackets of a system up to a depth
//! (printed symbolically and, at a point, evaluated with the rank of their span in
//! `T_q Q`, the singular values and the margin), and Sussmann's sufficient condition for
//! small-time local controllability at an equilibrium (Section 4.3).
//!
//! `SPEC.json` is a system file or a built-in system request, read by
//! [`chaplygin_lie::spec::load_str`] (docs/lie.md, "System files"); the analysis is
//! [`Analysis::lyndon`] with [`Analysis::rank_at`] and [`sussmann`]. `cargo xtask
//! brackets` / `cargo xtask stlc` call [`run`] too.

use crate::error::CliError;
use crate::simulate::read_input;
use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::builtin::SplitMix;
use chaplygin_lie::field::format_field_normal;
use chaplygin_lie::rank::RankOptions;
use chaplygin_lie::spec::{Loaded, load_str};
use chaplygin_lie::sussmann::sussmann;
use serde_json::json;
use std::fmt::Write as _;

/// The text of `chaplygin help brackets` (and of `stlc`).
pub const HELP: &str = "\
chaplygin brackets SPEC.json | - [--depth K] [--at name=value,...] [--json] [--tolerance TOL]
chaplygin stlc SPEC.json | - [--depth K] [--at name=value,...] [--json] [--tolerance TOL]

SPEC.json: a system file {\"name\", \"state\", \"parameters\"?, \"drift\"?, \"controls\",
\"constraints\"?, \"sample\"?, \"equilibrium\"?, \"depth\"?} or a built-in system request
{\"system\": \"knife_edge\" | \"knife_edge_sigma\" | \"rolling_disk\" | \"rolling_sphere\" |
\"rolling_sphere_framed\", \"surface\": {..}, \"disk_radius\"?, \"ball_radius\"?, \"depth\"?}
(surfaces as for `chaplygin simulate`, and {\"type\": \"implicit\", \"phi\": \"..\",
\"sample_box\": [[lo, hi], [lo, hi], [lo, hi]]}); see docs/lie.md, \"System files\".

brackets: every bracket of the Lyndon basis up to depth K (default: the file's \"depth\",
  else the system's), tagged with its degrees in f and each g_i, printed simplified.
  With --at: each bracket's value at that point, the rank of their span in T_q Q, its
  dimension, the margin (smallest over largest singular value) and the singular values.
stlc: Sussmann's sufficient condition at the equilibrium (the file's \"equilibrium\",
  changed by --at): the bad brackets (odd degree in f, even in each g_i), whether each
  is neutralised by good brackets of lower degree, and the verdict.

--at name=value,...  states set at the point: the others are the file's equilibrium or,
                     without one, the first seeded sample of Q
--json               print JSON instead of text
--tolerance TOL      relative rank tolerance (default 1e-8: a singular value counts
                     when above TOL times the largest)
";

/// Which command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// `brackets`.
    Brackets,
    /// `stlc`.
    Stlc,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Self::Brackets => "brackets",
            Self::Stlc => "stlc",
        }
    }
}

/// The command line after `brackets` / `stlc`.
#[derive(Debug, Clone, PartialEq)]
pub struct Args {
    /// The spec file, or `-` for standard input.
    pub input: String,
    /// `--depth K`.
    pub depth: Option<usize>,
    /// `--at name=value,...`, as given.
    pub at: Option<String>,
    /// `--json`.
    pub json: bool,
    /// `--tolerance TOL`.
    pub tolerance: Option<f64>,
}

/// What the arguments ask for: help, or a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Parsed {
    /// `--help`.
    Help,
    /// A run.
    Run(Args),
}

/// Reads the arguments after `brackets` / `stlc`.
pub fn parse_args(which: Which, args: &[String]) -> Result<Parsed, CliError> {
    let name = which.name();
    let usage = |m: String| CliError::Usage(format!("{name}: {m}"));
    let mut input = None;
    let mut depth = None;
    let mut at = None;
    let mut json = false;
    let mut tolerance = None;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let mut value = |flag: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| usage(format!("{flag} needs a value")))
        };
        match arg.as_str() {
            "-h" | "--help" => return Ok(Parsed::Help),
            "--json" => json = true,
            "--depth" => {
                let v = value("--depth")?;
                let k = v
                    .parse::<usize>()
                    .map_err(|_| usage(format!("--depth {v}: expected an integer >= 0")))?;
                depth = Some(k);
            }
            "--at" => at = Some(value("--at")?),
            "--tolerance" => {
                let v = value("--tolerance")?;
                let t = v
                    .parse::<f64>()
                    .ok()
                    .filter(|t| t.is_finite() && *t > 0.0)
                    .ok_or_else(|| usage(format!("--tolerance {v}: expected a number > 0")))?;
                tolerance = Some(t);
            }
            flag if flag.starts_with("--") => {
                return Err(usage(format!(
                    "unknown option `{flag}` (known: --depth, --at, --json, --tolerance)"
                )));
            }
            path => {
                if input.replace(path.to_owned()).is_some() {
                    return Err(usage("give exactly one SPEC.json (or -)".into()));
                }
            }
        }
    }
    let input = input.ok_or_else(|| usage("missing SPEC.json (or - for standard input)".into()))?;
    Ok(Parsed::Run(Args {
        input,
        depth,
        at,
        json,
        tolerance,
    }))
}

/// The point `--at` asks for: the file's equilibrium (else the first seeded sample of
/// `Q`, else the origin) with the named states set; `None` without `--at` and without an
/// equilibrium.
pub fn point(loaded: &Loaded, at: Option<&str>) -> Result<Option<Vec<f64>>, CliError> {
    let Some(at) = at else {
        return Ok(loaded.equilibrium.clone());
    };
    let state = &loaded.built.symbolic.state;
    let mut q = loaded
        .equilibrium
        .clone()
        .or_else(|| (loaded.built.sampler)(SplitMix::for_sample(0, 0).next_u64()))
        .unwrap_or_else(|| vec![0.0; state.len()]);
    for part in at.split(',').filter(|p| !p.trim().is_empty()) {
        let (name, value) = part
            .split_once('=')
            .ok_or_else(|| CliError::Usage(format!("--at: expected name=value, found `{part}`")))?;
        let i = state.iter().position(|s| s == name.trim()).ok_or_else(|| {
            CliError::Usage(format!(
                "--at: `{}` is not a state (states: {})",
                name.trim(),
                state.join(", ")
            ))
        })?;
        let v = value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                CliError::Usage(format!(
                    "--at {}: `{}` is not a finite number",
                    name.trim(),
                    value.trim()
                ))
            })?;
        if let Some(slot) = q.get_mut(i) {
            *slot = v;
        }
    }
    Ok(Some(q))
}

/// Loads the spec at `input` (a path, or `-`): an error names the file and the field.
pub fn load(input: &str) -> Result<Loaded, CliError> {
    let text = read_input(input)?;
    let name = if input == "-" {
        "standard input"
    } else {
        input
    };
    load_str(&text).map_err(|e| CliError::invalid(name, e.to_string()))
}

fn analysis_error(input: &str, e: impl std::fmt::Display) -> CliError {
    let name = if input == "-" {
        "standard input"
    } else {
        input
    };
    CliError::invalid(name, e.to_string())
}

fn to_text(value: &serde_json::Value) -> Result<String, CliError> {
    serde_json::to_string_pretty(value).map_err(|e| CliError::Output(e.to_string()))
}

/// Runs `brackets` or `stlc` with `args` and returns the text to print.
pub fn run(which: Which, args: &Args) -> Result<String, CliError> {
    let loaded = load(&args.input)?;
    let depth = args.depth.unwrap_or(loaded.built.depth);
    let mut options = RankOptions::default();
    if let Some(t) = args.tolerance {
        options.tolerance = t;
    }
    let system = &loaded.built.symbolic;
    match which {
        Which::Brackets => {
            let analysis =
                Analysis::lyndon(system, depth).map_err(|e| analysis_error(&args.input, e))?;
            let at = match &args.at {
                Some(at) => point(&loaded, Some(at))?,
                None => None,
            };
            // At the point: the rank report and the value of every evaluated bracket.
            let evaluated = match &at {
                Some(q) => {
                    // On Q to 1e-9 (a configuration typed with ~10 significant digits):
                    // a rank in T_q Q means nothing off Q.
                    analysis
                        .check_on_manifold(q, 1e-9)
                        .map_err(|e| CliError::invalid("--at", e.to_string()))?;
                    let rank = analysis
                        .rank_at(q, &options)
                        .map_err(|e| CliError::invalid("--at", e.to_string()))?;
                    let (fields, _, _) = analysis
                        .evaluate(q)
                        .map_err(|e| CliError::invalid("--at", e.to_string()))?;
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
                    return Err(CliError::invalid(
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
            if args.json {
                let listed: Vec<serde_json::Value> = analysis
                    .brackets()
                    .iter()
                    .map(|b| {
                        let mut item = json!({
                            "bracket": b.label,
                            "drift_degree": b.drift_degree,
                            "control_degrees": b.control_degrees,
                            "bad": b.is_bad(),
                            "field": format_field_normal(&b.field),
                        });
                        if let (Some(v), Some(map)) = (value_of(&b.label), item.as_object_mut()) {
                            map.insert("value".into(), json!(v));
                        }
                        item
                    })
                    .collect();
                let rank = evaluated.as_ref().map(|(r, _)| r);
                return to_text(&json!({
                    "system": system.name,
                    "depth": depth,
                    "brackets": listed,
                    "at": at,
                    "rank": rank,
                }));
            }
            let mut out = String::new();
            let _ = writeln!(
                out,
                "{} (state {}), depth {depth}",
                system.name,
                system.state.join(", ")
            );
            for b in analysis.brackets() {
                let _ = writeln!(out, "{:<24} = {}", b.label, format_field_normal(&b.field));
                if let Some(v) = value_of(&b.label) {
                    let _ = writeln!(out, "{:<24}   at q: {v:?}", "");
                }
            }
            if let (Some((r, _)), Some(q)) = (&evaluated, &at) {
                let _ = writeln!(
                    out,
                    "at {q:?}: rank {} of {} (T_qQ dim {}), margin {:.3e}, singular values {:?}",
                    r.summary.rank,
                    r.dimension,
                    r.summary.tangent_dimension,
                    r.summary.margin,
                    r.singular_values
                );
            }
            Ok(out)
        }
        Which::Stlc => {
            let q0 = point(&loaded, args.at.as_deref())?.ok_or_else(|| {
                CliError::invalid(
                    if args.input == "-" {
                        "standard input"
                    } else {
                        &args.input
                    },
                    "no equilibrium: give \"equilibrium\" in the file or --at name=value,...",
                )
            })?;
            let r = sussmann(system, &q0, depth, &options)
                .map_err(|e| CliError::invalid("equilibrium", e.to_string()))?;
            if args.json {
                return serde_json::to_string_pretty(&r)
                    .map_err(|e| CliError::Output(e.to_string()));
            }
            let mut out = String::new();
            let _ = writeln!(out, "{} at {q0:?}, depth {depth}", system.name);
            let _ = writeln!(
                out,
                "accessibility rank {} of {}; good brackets span {}",
                r.accessibility_rank, r.dimension, r.good_rank
            );
            for b in &r.bad {
                let _ = writeln!(
                    out,
                    "  bad {:<24} |B| = {:.3e}  residual {:.3e}  {}",
                    b.label, b.norm, b.residual, b.reason
                );
            }
            let _ = writeln!(out, "verdict: {} ({})", r.verdict, r.explanation);
            Ok(out)
        }
    }
}

/// `brackets ARGS` / `stlc ARGS`: the text to print (the help text for `--help`).
pub fn command(which: Which, args: &[String]) -> Result<String, CliError> {
    match parse_args(which, args)? {
        Parsed::Help => Ok(HELP.to_owned()),
        Parsed::Run(a) => run(which, &a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn arguments() {
        let parsed = parse_args(
            Which::Brackets,
            &strings(&["s.json", "--depth", "2", "--at", "x=1", "--json"]),
        );
        assert_eq!(
            parsed,
            Ok(Parsed::Run(Args {
                input: "s.json".into(),
                depth: Some(2),
                at: Some("x=1".into()),
                json: true,
                tolerance: None,
            }))
        );
        for bad in [
            &["s.json", "--depth"][..],
            &["s.json", "--depth", "-1"],
            &["s.json", "--tolerance", "0"],
            &["s.json", "--deep", "2"],
            &["a.json", "b.json"],
            &[],
        ] {
            assert!(
                matches!(
                    parse_args(Which::Stlc, &strings(bad)),
                    Err(CliError::Usage(_))
                ),
                "{bad:?}"
            );
        }
    }
}
