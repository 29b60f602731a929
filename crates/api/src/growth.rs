//! `chaplygin growth`: the growth vector of a system's distribution at a point (the rank
//! of the brackets of length at most `L`, `L = 1, 2, ..`), its degree of nonholonomy
//! (the smallest `L` of full rank) and whether the point is regular (its growth vector is
//! the generic one, found over seeded samples of `Q`).
//!
//! The spec is read as `brackets` reads it ([`crate::brackets::load`]); the engine is
//! [`chaplygin_lie::growth`]: [`growth_at`] at the point, [`growth_sweep_of`] over the
//! samples the audit draws with the same seed, both on one compiled [`Analysis`].
//!
//! ```
//! use chaplygin_api::brackets::load;
//! use chaplygin_api::growth::{Options, growth};
//! let text = chaplygin_lie::reference::car_trailers_text(2).unwrap();
//! let spec = load(text, "car_2_trailers.json")?;
//! let mut options = Options::default();
//! options.common.at = Some("theta0=0.3,theta1=-1.2707963267948966,theta2=0.1".parse().unwrap());
//! options.samples = Some(40);
//! let report = growth(&spec, &options)?;
//! // The first hitch at a right angle: one bracket direction is lost at length 4.
//! assert_eq!(report.growth.ranks, vec![2, 3, 4, 4]);
//! assert_eq!(report.generic.generic, vec![2, 3, 4, 5]);
//! assert!(!report.regular);
//! # Ok::<(), chaplygin_api::ApiError>(())
//! ```

use crate::brackets::{Common, Spec, check_size, point};
use crate::error::ApiError;
use chaplygin_lie::analysis::{Analysis, AnalysisError};
use chaplygin_lie::growth::{Growth, GrowthSweep, growth_at, growth_sweep_of};
use serde::Serialize;
use std::fmt;

/// What `growth` prints, as the command line's help shows it.
pub const FORMAT: &str = "\
SPEC.json: a system file or a built-in system request, as for `brackets`.

growth: at the point (the spec's equilibrium or, without one, the first seeded sample of
  Q, changed by --at), the rank of the brackets of length at most L for L = 1 .. K + 1
  (the growth vector), the smallest such L of full rank (the degree of nonholonomy), and
  whether the point is regular: its growth vector equals the generic one, the largest
  rank at each length over --samples seeded samples of Q (the samples
  `controllability-audit --seed S` draws). Ranks are decided on equilibrated brackets;
  a rank that f64 cannot decide is re-decided in double-double.
";

/// The default of [`Options::samples`].
pub const DEFAULT_SAMPLES: usize = 200;

/// What to analyse and how.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[non_exhaustive]
pub struct Options {
    /// Bracket depth K: brackets of length up to K + 1 (default: the spec's "depth",
    /// else the system's).
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "K", allow_hyphen_values = true)
    )]
    pub max_depth: Option<usize>,
    /// The point, the tolerance, the size limit, JSON (as for `brackets`).
    #[cfg_attr(feature = "clap", command(flatten))]
    pub common: Common,
    /// Seeded samples of Q over which the generic growth vector is found [default: 200].
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "N", allow_hyphen_values = true, value_parser = parse_samples)
    )]
    pub samples: Option<usize>,
    /// The seed of the samples (the audit's).
    #[cfg_attr(feature = "clap", arg(long, value_name = "S", default_value_t = 0))]
    pub seed: u64,
}

/// A number of samples: a whole number, at least 1.
pub fn parse_samples(text: &str) -> Result<usize, String> {
    text.parse::<usize>()
        .ok()
        .filter(|n| *n > 0)
        .ok_or_else(|| format!("expected a whole number of at least 1, got `{text}`"))
}

/// What `growth` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GrowthReport {
    /// The system's name.
    pub system: String,
    /// The state names.
    pub state: Vec<String>,
    /// The bracket depth (lengths up to `depth + 1`).
    pub depth: usize,
    /// The point.
    pub at: Vec<f64>,
    /// The growth vector at the point.
    pub growth: Growth,
    /// Whether the point is regular: its growth vector is at least the generic one at
    /// every length (so equal to it, up to the samples having missed the generic one).
    pub regular: bool,
    /// The growth vectors over the seeded samples.
    pub generic: GrowthSweep,
    /// The seed of the samples.
    pub seed: u64,
}

impl fmt::Display for GrowthReport {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            out,
            "{} (state {}), brackets of length up to {} (depth {})",
            self.system,
            self.state.join(", "),
            self.depth + 1,
            self.depth
        )?;
        writeln!(out, "at {:?}: {}", self.at, self.growth)?;
        let generic: Vec<String> = self
            .generic
            .generic
            .iter()
            .map(ToString::to_string)
            .collect();
        if self.regular {
            writeln!(out, "regular point (the generic growth vector)")?;
        } else {
            writeln!(
                out,
                "not a regular point: the generic growth vector is ({})",
                generic.join(", ")
            )?;
        }
        write!(out, "seed {}: {}", self.seed, self.generic)
    }
}

/// An analysis error at a sample or the point, as the api reports it.
fn invalid(field: &str, e: AnalysisError) -> ApiError {
    ApiError::invalid(field, e.to_string())
}

/// `growth`: the growth vector at the point, the generic one over the samples, and
/// whether the point is regular.
///
/// # Errors
/// A depth over `--max-brackets`, a point off `Q` (to `1e-9`) or with a state that is not
/// the system's, a bracket set that does not compile, a rank that does not converge.
pub fn growth(spec: &Spec, options: &Options) -> Result<GrowthReport, ApiError> {
    let loaded = &spec.loaded;
    let depth = options.max_depth.unwrap_or(loaded.built.depth);
    let system = &loaded.built.symbolic;
    check_size(system, depth, options.common.max_brackets, "--max-depth")?;
    let samples = options.samples.unwrap_or(DEFAULT_SAMPLES);
    if samples == 0 {
        return Err(ApiError::option(
            "--samples",
            "0: the generic growth vector needs at least 1 sample",
        ));
    }
    let at = point(
        loaded,
        Some(options.common.at.clone().unwrap_or_default()).as_ref(),
    )?
    .ok_or_else(|| ApiError::invalid(&spec.source, "no point: give --at name=value,..."))?;
    let analysis = Analysis::lyndon(system, depth).map_err(|e| invalid(&spec.source, e))?;
    analysis
        .check_on_manifold(&at, 1e-9)
        .map_err(|e| invalid("--at", e))?;
    let rank = options.common.rank_options();
    let here = growth_at(&analysis, &at, &rank).map_err(|e| invalid("--at", e))?;
    let generic = growth_sweep_of(&analysis, &loaded.built, 0..samples, options.seed, &rank)
        .map_err(|e| invalid("--samples", e))?;
    let regular = here.ranks.len() == generic.generic.len()
        && here.ranks.iter().zip(&generic.generic).all(|(r, g)| r >= g);
    Ok(GrowthReport {
        system: system.name.clone(),
        state: system.state.clone(),
        depth,
        at,
        growth: here,
        regular,
        generic,
        seed: options.seed,
    })
}
