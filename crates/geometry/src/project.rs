//! Projection of points onto a surface and of vectors onto its tangent planes.

use crate::error::GeometryError;
use crate::surface::Surface;
use nalgebra::Vector3;

/// Limits for [`project_point`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionOptions {
    /// Stop once the Newton step `|phi| / |grad phi|` (a distance) is at most
    /// `relative_tolerance * max(1, |p|)`, `p` the current iterate.
    pub relative_tolerance: f64,
    /// Give up (with [`GeometryError::ProjectionNotConverged`]) after this many steps.
    pub max_iterations: usize,
}

impl Default for ProjectionOptions {
    fn default() -> Self {
        // 1e-15 relative is 4.5 ulps of |p|: Newton converges quadratically, so the
        // last step is already at rounding level when this is reached. For the
        // built-ins the rounding floor of the step is about eps |p| / 2 (the terms of
        // phi are ~|p|^2 or ~r^2, |grad phi| ~ 2|p| or 2r), 9x below this.
        Self {
            relative_tolerance: 1e-15,
            max_iterations: 50,
        }
    }
}

/// A point of `M` near `x`, by Newton's method along `grad phi`:
/// `x <- x - phi(x) grad phi(x) / |grad phi(x)|^2`.
///
/// The tolerance is relative to the current iterate (it was relative to the start
/// `x` before, which asked for less than rounding allows when `|x| < |p|`, e.g. from
/// near the centre of a large sphere, and failed with `ProjectionNotConverged`).
///
/// # Errors
/// [`GeometryError::SingularPoint`] where `grad phi` vanishes or `phi`, `grad phi` are
/// not finite (including a non-finite `x`); [`GeometryError::ProjectionNotConverged`]
/// after `max_iterations` steps, with the last step and the tolerance.
///
/// ```
/// use chaplygin_geometry::{project::{project_point, ProjectionOptions}, Sphere, Surface};
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// let s = Sphere::centered(2.0).unwrap();
/// let p = project_point(&s, &Vector3::new(0.0, 0.0, 2.1), &ProjectionOptions::default()).unwrap();
/// assert_relative_eq!(p, Vector3::new(0.0, 0.0, 2.0), epsilon = 1e-15);
/// ```
pub fn project_point<M: Surface>(
    surface: &M,
    x: &Vector3<f64>,
    options: &ProjectionOptions,
) -> Result<Vector3<f64>, GeometryError> {
    let mut p = *x;
    let mut step = f64::INFINITY;
    let mut tolerance = options.relative_tolerance * x.norm().max(1.0);
    for _ in 0..options.max_iterations {
        let phi = surface.phi(&p);
        let g = surface.gradient(&p);
        let g2 = g.norm_squared();
        if !(g2.is_finite() && g2 > 0.0 && phi.is_finite()) {
            return Err(GeometryError::SingularPoint {
                point: [p.x, p.y, p.z],
                gradient_norm: g2.sqrt(),
            });
        }
        step = phi.abs() / g2.sqrt();
        tolerance = options.relative_tolerance * p.norm().max(1.0);
        if step <= tolerance {
            return Ok(p);
        }
        p -= g * (phi / g2);
    }
    Err(GeometryError::ProjectionNotConverged {
        iterations: options.max_iterations,
        residual: step,
        tolerance,
    })
}

/// The component of `v` in the tangent plane with unit normal `n`: `v - (n . v) n`.
pub fn project_to_tangent(n: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    v - n * n.dot(v)
}
