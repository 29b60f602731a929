//! Shared pieces: input validation/projection and small angle helpers (always `atan2`,
//! see `docs/planners.md`).

use crate::error::PlanError;
use crate::plan::{Flag, FlagKind, NULL_TOLERANCE, PlanOptions};
use chaplygin_systems::ConfigurationManifold;
use nalgebra::{SVector, Vector3};

/// Checks `q` against `Q`; off by more than the tolerance, projects it when the options
/// allow (recording the distance in `flags`), else refuses with the residual.
pub(crate) fn prepare<Sys: ConfigurationManifold<N>, const N: usize>(
    system: &Sys,
    q: &SVector<f64, N>,
    which: &'static str,
    options: &PlanOptions,
    flags: &mut Vec<Flag>,
) -> Result<SVector<f64, N>, PlanError> {
    let tolerance = options.manifold_tolerance;
    match system.check(q, tolerance) {
        Ok(()) => Ok(*q),
        Err(source) if !options.project_onto_manifold || q.iter().any(|c| !c.is_finite()) => {
            Err(PlanError::OffManifold { which, source })
        }
        Err(_) => {
            let p = system
                .project(q)
                .map_err(|source| PlanError::Projection { which, source })?;
            system
                .check(&p, tolerance)
                .map_err(|source| PlanError::OffManifold { which, source })?;
            flags.push(Flag {
                step: None,
                kind: FlagKind::Projected {
                    which,
                    distance: (p - q).norm(),
                },
            });
            Ok(p)
        }
    }
}

/// The signed turn about the unit `axis` taking `a` to `b` (both perpendicular to it),
/// `atan2(axis . (a x b), a . b)`; below [`NULL_TOLERANCE`] it is exactly 0.
pub(crate) fn turn_angle(a: &Vector3<f64>, b: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    let angle = chaplygin_geometry::s2::signed_angle(a, b, axis);
    if angle.abs() <= NULL_TOLERANCE {
        0.0
    } else {
        angle
    }
}

/// `+1` for `v >= 0`, `-1` otherwise.
pub(crate) fn sign(v: f64) -> f64 {
    if v >= 0.0 { 1.0 } else { -1.0 }
}
