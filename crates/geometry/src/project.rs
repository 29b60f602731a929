//! Projection of points onto a surface and of vectors onto its tangent planes.

use crate::error::GeometryError;
use crate::surface::{Surface, scale_at};
use nalgebra::Vector3;

/// Limits for [`project_point`].
///
/// Distances are judged relative to the scale `L = max(|p|, surface.length_scale())`
/// at the current iterate `p` (see [`Surface::length_scale`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ProjectionOptions {
    /// Stop once the Newton step `|phi| / |grad phi|` (a distance) is at most
    /// `relative_tolerance * L`.
    pub relative_tolerance: f64,
    /// Also stop once the steps have stopped shrinking (a step more than half the one
    /// before: Newton has reached the rounding floor of `phi`) and the step is at most
    /// `stagnation_tolerance * L`; the iterate with the smallest step is returned. This
    /// serves surfaces whose rounding floor is above `relative_tolerance` (a formula
    /// surface whose terms are far larger than `L`).
    pub stagnation_tolerance: f64,
    /// Give up (with [`GeometryError::ProjectionNotConverged`]) after this many steps.
    pub max_iterations: usize,
}

impl ProjectionOptions {
    /// Sets [`relative_tolerance`](Self::relative_tolerance).
    #[must_use]
    pub fn with_relative_tolerance(mut self, relative_tolerance: f64) -> Self {
        self.relative_tolerance = relative_tolerance;
        self
    }

    /// Sets [`stagnation_tolerance`](Self::stagnation_tolerance).
    #[must_use]
    pub fn with_stagnation_tolerance(mut self, stagnation_tolerance: f64) -> Self {
        self.stagnation_tolerance = stagnation_tolerance;
        self
    }

    /// Sets [`max_iterations`](Self::max_iterations).
    #[must_use]
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }
}

impl Default for ProjectionOptions {
    fn default() -> Self {
        // 1e-15 relative is 4.5 ulps of L: Newton converges quadratically, so the last
        // step is already at rounding level when this is reached. For the built-ins the
        // rounding floor of the step is a few eps times their largest length (the
        // coordinates, a radius, R for the torus near its hole), which `length_scale`
        // makes part of L. 1e-12 for a stalled iteration is 4500 ulps: far below any
        // tolerance a caller checks (1e-9), far above the rounding of a sane formula.
        Self {
            relative_tolerance: 1e-15,
            stagnation_tolerance: 1e-12,
            max_iterations: 50,
        }
    }
}

/// A point of `M` near `x`, by Newton's method along `grad phi`:
/// `x <- x - phi(x) grad phi(x) / |grad phi(x)|^2`.
///
/// The tolerance is relative to `L = max(|p|, surface.length_scale())` at the current
/// iterate: relative to `|p|` alone it asked for less than rounding allows near the
/// hole of a fat torus (`R = 22.5`, `r = 21.3` at `|x| = 1.2`: floor `~ eps R`), and
/// relative to the start `x` it failed from near the centre of a large sphere. A stalled
/// iteration at rounding level is accepted too ([`ProjectionOptions`]).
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
    let mut tolerance = options.relative_tolerance * scale_at(surface, x);
    let mut best = (f64::INFINITY, p);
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
        let previous = step;
        step = phi.abs() / g2.sqrt();
        let scale = scale_at(surface, &p);
        tolerance = options.relative_tolerance * scale;
        if step < best.0 {
            best = (step, p);
        }
        if step <= tolerance {
            return Ok(p);
        }
        let stalled = step > 0.5 * previous;
        if stalled && best.0 <= options.stagnation_tolerance * scale {
            return Ok(best.1);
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
