//! The typed errors of the planners: every variant says why, with the numbers involved.

use crate::geodesic::GeodesicError;
use chaplygin_geometry::Num;
use chaplygin_integrator::IntegratorError;
use chaplygin_systems::SystemError;
use thiserror::Error;

/// Why a plan could not be made (or verified). Never a NaN plan: impossible inputs end here.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The timing does not fit the planner (wrong number of switching times, a negative or
    /// non-finite duration, decreasing switching times).
    #[error("invalid timing: {reason} (index {index}, value {})", Num(*.value))]
    InvalidTiming {
        /// What is wrong.
        reason: &'static str,
        /// Which switching time (0-based), or 0 for `step_duration`.
        index: usize,
        /// The offending number.
        value: f64,
    },
    /// The number of explicit switching times differs from the planner's number of steps.
    #[error("{planner} needs {expected} switching times t1..tf, got {got}")]
    WrongStepCount {
        /// The planner.
        planner: &'static str,
        /// Steps (or phases) it has.
        expected: usize,
        /// Switching times given.
        got: usize,
    },
    /// A step that must move (turn or travel by `amount`) was given zero time.
    #[error(
        "step {step} ({label}) must cover {} but its time slot has zero duration",
        Num(*.amount)
    )]
    ZeroDurationStep {
        /// The 1-based step.
        step: usize,
        /// Its label.
        label: &'static str,
        /// The angle or distance the step must cover.
        amount: f64,
    },
    /// The start or the goal is off the configuration manifold by more than the tolerance
    /// (and `project_onto_manifold` is off).
    #[error("{which} state is off the configuration manifold: {source}")]
    OffManifold {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// The residual, from the systems layer.
        source: SystemError,
    },
    /// Projecting the start or the goal onto the configuration manifold failed.
    #[error("projecting the {which} state onto the configuration manifold failed: {source}")]
    Projection {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// The cause.
        source: SystemError,
    },
    /// Rolling disk: the planner is rest to rest, and this state is not at rest.
    #[error(
        "the rolling-disk planner is rest to rest: the {which} state has max(|omega_r|, |omega_s|) = {}",
        Num(*.rate)
    )]
    NotAtRest {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// Its largest rate.
        rate: f64,
    },
    /// A dynamic extension: the time-scaled plans are rest to rest, and this state moves.
    #[error(
        "the {planner} planner is rest to rest: the {which} state has a rate of {} (largest |rate|)",
        Num(*.rate)
    )]
    MovingEndpoint {
        /// The planner.
        planner: &'static str,
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// Its largest rate.
        rate: f64,
    },
    /// A request option or field is invalid (e.g. `ruling_family` not 1 or 2).
    #[error("invalid `{option}` = {}: {requirement}", Num(*.value))]
    InvalidOption {
        /// Which option.
        option: &'static str,
        /// Its value (NaN when not a number).
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A system parameter (radius) is invalid.
    #[error("invalid system: {0}")]
    System(#[from] SystemError),
    /// The planner does not exist for this surface ("... on a torus", "... on an
    /// ellipsoid", "... on an implicit surface").
    #[error(
        "the {planner} planner is not available on {} {surface}",
        indefinite_article(surface)
    )]
    UnsupportedSurface {
        /// The planner.
        planner: &'static str,
        /// The surface kind.
        surface: &'static str,
    },
    /// Rolling sphere: no two-leg slip of `l` full ball turns per leg connects the two
    /// contact points (Section 5.4.1, corrected existence condition; see docs/planners.md).
    #[error(
        "no slip exists for a ball of radius {} on a sphere of radius {} (ratio R_s/r_s = {}): contact angle to cover {} rad, searched l = 1..={max_turns}: {reason}",
        Num(*.ball_radius),
        Num(*.surface_radius),
        Num(*.ratio),
        Num(*.delta)
    )]
    NoSlip {
        /// `r_s`.
        ball_radius: f64,
        /// `R_s`.
        surface_radius: f64,
        /// `R_s / r_s`.
        ratio: f64,
        /// The angle between the slip's end points, seen from the centre.
        delta: f64,
        /// The largest number of turns tried.
        max_turns: u32,
        /// Why.
        reason: &'static str,
    },
    /// Rolling sphere on a sphere: the holonomy-corrected twist equation had no root.
    #[error(
        "no twist angle closes the sphere-on-sphere plan (ratio R_s/r_s = {}); smallest residual twist {} rad",
        Num(*.ratio),
        Num(*.best_residual)
    )]
    TwistNotFound {
        /// `R_s / r_s`.
        ratio: f64,
        /// The smallest |residual twist| seen on the search grid.
        best_residual: f64,
    },
    /// A computed control or state was not finite (a bug guard: never returned as NaN).
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Where.
        what: &'static str,
    },
    /// Integrating the plan for verification failed.
    #[error("verification failed: {0}")]
    Verification(#[from] IntegratorError),
    /// The planners on any surface: no geodesic joins the contact points within the
    /// solver's limits (the best residual is in the source).
    #[error("no geodesic from the start to the goal: {0}")]
    Geodesic(#[from] GeodesicError),
    /// The rolling sphere on any surface: the Levenberg-Marquardt solve for the segment
    /// rates did not reach the goal within its limits.
    #[error(
        "the rolling-sphere rate solve did not converge: best residual {best_residual:e} > tolerance {tolerance:e} after {iterations} iterations from {guesses} initial guess(es)"
    )]
    BallNotConverged {
        /// The smallest `max(|x - x^f| / r_s, |log(R^T R^f)|)` reached.
        best_residual: f64,
        /// The tolerance it had to reach.
        tolerance: f64,
        /// Iterations over all guesses.
        iterations: usize,
        /// Initial guesses tried.
        guesses: usize,
    },
}

/// "an" before a word that starts with a vowel letter ("an ellipsoid", "an implicit
/// surface"), else "a" ("a torus", "a cylinder"). The letter rule is right for every
/// surface name (`AnySurface::name`); it is not English's sound rule ("a unit", "an hour").
pub(crate) fn indefinite_article(word: &str) -> &'static str {
    match word.chars().next().map(|c| c.to_ascii_lowercase()) {
        Some('a' | 'e' | 'i' | 'o' | 'u') => "an",
        _ => "a",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsupported_surface_reads_with_the_right_article() {
        for (surface, phrase) in [
            ("torus", "a torus"),
            ("ellipsoid", "an ellipsoid"),
            ("cylinder", "a cylinder"),
            ("implicit surface", "an implicit surface"),
        ] {
            let e = PlanError::UnsupportedSurface {
                planner: "rolling disk",
                surface,
            };
            assert_eq!(
                e.to_string(),
                format!("the rolling disk planner is not available on {phrase}")
            );
        }
        assert_eq!(indefinite_article(""), "a");
        assert_eq!(indefinite_article("Ellipsoid"), "an");
    }
}
