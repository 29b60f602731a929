//! Geodesics between two points of any surface: a boundary-value solver by shooting on the
//! initial heading angle `theta` and the length `L`, with Levenberg-Marquardt steps on
//! exact sensitivities.
//!
//! With `omega = 0` the knife edge (3.2) is the geodesic equation: at unit speed,
//! `x' = gamma`, `gamma' = -(gamma^T N gamma) n`. The end point `x(L; theta)` of the
//! geodesic from `x^0` with heading `h(theta) = cos(theta) e1 + sin(theta) e2` has
//!
//! - `dx/dL = gamma(L)`;
//! - `dx/dtheta = J(L)`, the Jacobi field with `J(0) = 0`, `J'(0) = n0 x h`. On a surface
//!   it stays normal to the geodesic, `J = j(s) sigma(s)` with `sigma = n x gamma`
//!   (parallel along the geodesic), and `j'' + K j = 0`, `j(0) = 0`, `j'(0) = 1`, where
//!   `K = (gamma^T N gamma)(sigma^T N sigma) - (gamma^T N sigma)(sigma^T N gamma)` is the
//!   Gaussian curvature (the determinant of the shape operator on `T_x M`).
//!
//! So the sensitivities need only `n` and `N` (second derivatives of `phi`, exact from
//! jets); they are integrated together with the geodesic as one ODE in `R^8` by the
//! integrator's DOP853 ([`AdaptiveSolver`]). The solver (see [`solve_geodesic`]):
//!
//! 1. the chord guess: the heading of `x^f - x^0` projected onto `T_{x^0} M`, length
//!    `|x^f - x^0|`;
//! 2. a fan of `fan_headings` geodesics from `x^0` (loose tolerance), each scanned by its
//!    dense output for the local minima of `|x(s) - x^f|`: every minimum is a guess
//!    `(theta, s)`;
//! 3. Levenberg-Marquardt on the residual `x(L; theta) - x^f` from the chord guess and
//!    the `max_starts - 1` closest fan guesses; of the converged geodesics the shortest
//!    is returned, or [`GeodesicError::NotConverged`] with the best residual seen.
//!
//! The shortest *converged* geodesic is the minimiser whenever one of the guesses lies in
//! its basin; the solver does not prove global minimality (on a torus, say, it could
//! in principle miss a shorter geodesic no fan ray came near).

use crate::lm::{self, LmOptions, Stop};
use chaplygin_geometry::Surface;
use chaplygin_geometry::surface::{relative_distance, scale_at};
use chaplygin_integrator::IntegratorError;
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver, solve_adaptive};
use chaplygin_systems::default_frame;
use nalgebra::{DMatrix, DVector, SVector, Vector3};
use std::f64::consts::TAU;
use thiserror::Error;

/// Limits and tolerances of the geodesic solver.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct GeodesicOptions {
    /// Converged when `|x(L) - x^f| <= tolerance * max(|x^0|, |x^f|, length_scale)`
    /// (relative at every scale; general-2). Default `1e-11`:
    /// two orders above the integration error of a geodesic at `rtol = 1e-13`, three
    /// under the planners' `1e-8` goal tolerance.
    pub tolerance: f64,
    /// Relative and absolute tolerance of the shooting integration (DOP853). Default
    /// `1e-13`.
    pub integration_tolerance: f64,
    /// Number of fan rays from `x^0` used for initial guesses (default 16).
    pub fan_headings: usize,
    /// Fan rays are integrated to `fan_length_factor * |x^f - x^0|` (default 3.5: on the
    /// built-in surfaces the geodesic distance is at most `pi/2` times the chord), but
    /// no further than a converged geodesic already found.
    pub fan_length_factor: f64,
    /// How many guesses Levenberg-Marquardt is started from (default 8).
    pub max_starts: usize,
    /// Levenberg-Marquardt iterations per start (default 40).
    pub max_iterations: usize,
    /// The most integrator steps per integration (default 200,000).
    pub max_steps: usize,
}

impl GeodesicOptions {
    /// Sets [`tolerance`](Self::tolerance).
    #[must_use]
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Sets [`integration_tolerance`](Self::integration_tolerance).
    #[must_use]
    pub fn with_integration_tolerance(mut self, integration_tolerance: f64) -> Self {
        self.integration_tolerance = integration_tolerance;
        self
    }

    /// Sets [`fan_headings`](Self::fan_headings).
    #[must_use]
    pub fn with_fan_headings(mut self, fan_headings: usize) -> Self {
        self.fan_headings = fan_headings;
        self
    }

    /// Sets [`fan_length_factor`](Self::fan_length_factor).
    #[must_use]
    pub fn with_fan_length_factor(mut self, fan_length_factor: f64) -> Self {
        self.fan_length_factor = fan_length_factor;
        self
    }

    /// Sets [`max_starts`](Self::max_starts).
    #[must_use]
    pub fn with_max_starts(mut self, max_starts: usize) -> Self {
        self.max_starts = max_starts;
        self
    }

    /// Sets [`max_iterations`](Self::max_iterations).
    #[must_use]
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }

    /// Sets [`max_steps`](Self::max_steps).
    #[must_use]
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
        self
    }
}

impl Default for GeodesicOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-11,
            integration_tolerance: 1e-13,
            fan_headings: 16,
            fan_length_factor: 3.5,
            max_starts: 8,
            max_iterations: 40,
            max_steps: 200_000,
        }
    }
}

impl GeodesicOptions {
    fn validate(&self) -> Result<(), GeodesicError> {
        let bad = |option, value: f64, requirement| {
            Err(GeodesicError::InvalidOption {
                option,
                value,
                requirement,
            })
        };
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad("tolerance", self.tolerance, "must be finite and > 0");
        }
        if !(self.integration_tolerance.is_finite()
            && self.integration_tolerance > 10.0 * f64::EPSILON)
        {
            return bad(
                "integration_tolerance",
                self.integration_tolerance,
                "must be finite and > 10 eps",
            );
        }
        if !(self.fan_length_factor.is_finite() && self.fan_length_factor >= 1.0) {
            return bad(
                "fan_length_factor",
                self.fan_length_factor,
                "must be finite and >= 1",
            );
        }
        if self.max_starts == 0 {
            return bad("max_starts", 0.0, "must be >= 1");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "must be >= 1");
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "must be >= 1");
        }
        Ok(())
    }
}

/// A geodesic from `start` to `goal` (unit speed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodesic {
    /// `x^0`.
    pub start: Vector3<f64>,
    /// `x^f`.
    pub goal: Vector3<f64>,
    /// Its length `L` (0 when `x^0 = x^f`).
    pub length: f64,
    /// The unit heading at `x^0`.
    pub heading_start: Vector3<f64>,
    /// The unit heading at the end (the tangent transported along the geodesic).
    pub heading_end: Vector3<f64>,
    /// `|x(L) - x^f|` of the returned geodesic.
    pub residual: f64,
    /// Levenberg-Marquardt iterations over all starts.
    pub iterations: usize,
    /// How many starts converged (to possibly different geodesics).
    pub converged_starts: usize,
}

/// Why no geodesic was returned.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeodesicError {
    /// No start converged within the limits.
    #[error(
        "no geodesic found from {starts} start(s) in {iterations} Levenberg-Marquardt iterations: best residual {best_residual:e} > tolerance {tolerance:e}"
    )]
    NotConverged {
        /// The smallest `|x(L) - x^f|` reached.
        best_residual: f64,
        /// The tolerance it had to reach (already scaled).
        tolerance: f64,
        /// Starts tried.
        starts: usize,
        /// Iterations over all starts.
        iterations: usize,
    },
    /// An end point is not on the surface (relative distance
    /// `|phi| / (|grad phi| max(|x|, L))` above `1e-9`) or has no normal.
    #[error(
        "the {which} point is off the surface: relative distance {residual:e} > tolerance 1e-9"
    )]
    OffSurface {
        /// `"start"` or `"goal"`.
        which: &'static str,
        /// The relative distance (NaN when the normal is not defined).
        residual: f64,
    },
    /// An option is out of range.
    #[error("invalid geodesic option `{option}` = {value}: {requirement}")]
    InvalidOption {
        /// Which.
        option: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// Integrating a geodesic failed (only when no start could be integrated at all, or
    /// in [`geodesic_flow`]).
    #[error("geodesic integration failed: {0}")]
    Integration(#[from] IntegratorError),
}

/// The unit-speed geodesic field with the Jacobi equation: `y = (x, gamma, j, j')`.
fn shooting_field<M: Surface>(surface: &M, y: &SVector<f64, 8>) -> SVector<f64, 8> {
    let x = Vector3::new(y[0], y[1], y[2]);
    let gamma = Vector3::new(y[3], y[4], y[5]);
    let (n, big_n) = surface.normal_and_jacobian(&x);
    let sigma = n.cross(&gamma);
    let ng = big_n * gamma;
    let ns = big_n * sigma;
    let kappa = gamma.dot(&ng);
    let gauss = kappa * sigma.dot(&ns) - sigma.dot(&ng) * gamma.dot(&ns);
    let a = n * -kappa;
    SVector::from([
        gamma.x,
        gamma.y,
        gamma.z,
        a.x,
        a.y,
        a.z,
        y[7],
        -gauss * y[6],
    ])
}

fn geodesic_field<M: Surface>(surface: &M, y: &SVector<f64, 6>) -> SVector<f64, 6> {
    let x = Vector3::new(y[0], y[1], y[2]);
    let gamma = Vector3::new(y[3], y[4], y[5]);
    let (n, big_n) = surface.normal_and_jacobian(&x);
    let a = n * -gamma.dot(&(big_n * gamma));
    SVector::from([gamma.x, gamma.y, gamma.z, a.x, a.y, a.z])
}

/// DOP853 at `rtol = tolerance` and `atol = tolerance * min(1, length)`: the state mixes
/// the point (of size `length`, the problem's scale) and the unit heading, so below unit
/// size an absolute `tolerance` on the point would be a relative `tolerance / length`
/// (general-2: plans at scale `1e-3` missed their goals by up to `5e-7`).
fn adaptive(tolerance: f64, length: f64, max_steps: usize) -> AdaptiveOptions {
    let atol = tolerance * length.min(1.0);
    AdaptiveOptions::new(AdaptiveScheme::Dop853, tolerance, atol).with_max_steps(max_steps)
}

/// The point and unit heading reached by the geodesic from `x` with heading `heading`
/// (unit, tangent) after arclength `length >= 0` (the knife edge at `V = 1`,
/// `omega = 0`), integrated by DOP853 at `rtol = tolerance`, `atol = tolerance` times
/// the problem's scale `max(|x|, length_scale)` where that is below 1.
///
/// ```
/// use chaplygin_planners::geodesic::geodesic_flow;
/// use chaplygin_geometry::Sphere;
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// let sphere = Sphere::centered(2.0).unwrap();
/// // A quarter of a great circle from the north pole.
/// let (x, h) = geodesic_flow(&sphere, &Vector3::new(0.0, 0.0, 2.0), &Vector3::x(),
///     std::f64::consts::PI, 1e-13, 100_000).unwrap();
/// assert_relative_eq!(x, Vector3::new(2.0, 0.0, 0.0), epsilon = 1e-11);
/// assert_relative_eq!(h, -Vector3::z(), epsilon = 1e-11);
/// ```
pub fn geodesic_flow<M: Surface>(
    surface: &M,
    x: &Vector3<f64>,
    heading: &Vector3<f64>,
    length: f64,
    tolerance: f64,
    max_steps: usize,
) -> Result<(Vector3<f64>, Vector3<f64>), GeodesicError> {
    if !(length.is_finite() && length >= 0.0) {
        return Err(GeodesicError::InvalidOption {
            option: "length",
            value: length,
            requirement: "must be finite and >= 0",
        });
    }
    if length == 0.0 {
        return Ok((*x, *heading));
    }
    let y0 = SVector::from([x[0], x[1], x[2], heading[0], heading[1], heading[2]]);
    let f = |_t: f64, y: &SVector<f64, 6>| geodesic_field(surface, y);
    let sol = solve_adaptive(
        AdaptiveScheme::Dop853,
        f,
        0.0,
        y0,
        length,
        &adaptive(tolerance, scale_at(surface, x), max_steps),
        None,
    )?;
    let y = sol.y;
    Ok((
        y.fixed_rows::<3>(0).into_owned(),
        y.fixed_rows::<3>(3).into_owned(),
    ))
}

/// One shot: end point, end heading and the Jacobian `[dx/dtheta, dx/dL]`.
struct Shot {
    x: Vector3<f64>,
    heading: Vector3<f64>,
    jacobian: [Vector3<f64>; 2],
}

/// A converged `(theta, L, shot, residual)`, or the best residual.
type Refined = Result<(f64, f64, Shot, f64), f64>;

/// The solver's fixed data: the surface, the ends, the tangent basis at the start.
struct Problem<'a, M> {
    surface: &'a M,
    x0: Vector3<f64>,
    xf: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    options: GeodesicOptions,
}

impl<M: Surface> Problem<'_, M> {
    fn heading(&self, theta: f64) -> Vector3<f64> {
        self.e1 * theta.cos() + self.e2 * theta.sin()
    }

    fn shoot(&self, theta: f64, length: f64) -> Result<Shot, IntegratorError> {
        let h = self.heading(theta);
        let x0 = self.x0;
        let y0 = SVector::from([x0.x, x0.y, x0.z, h.x, h.y, h.z, 0.0, 1.0]);
        let f = |_t: f64, y: &SVector<f64, 8>| shooting_field(self.surface, y);
        let options = adaptive(
            self.options.integration_tolerance,
            scale_at(self.surface, &self.x0),
            self.options.max_steps,
        );
        let y = solve_adaptive(AdaptiveScheme::Dop853, f, 0.0, y0, length, &options, None)?.y;
        // (x, heading, the Jacobi field's length J and its rate J').
        let [x1, x2, x3, h1, h2, h3, jacobi, _] = y.data.0[0];
        let (x, heading) = (Vector3::new(x1, x2, x3), Vector3::new(h1, h2, h3));
        let sigma = self.surface.normal(&x).cross(&heading);
        Ok(Shot {
            x,
            heading,
            jacobian: [sigma * jacobi, heading],
        })
    }

    /// The local minima of `|x(s) - x^f|` along the fan ray of heading `theta` up to
    /// `max_length`, as guesses `(distance, theta, s)`.
    fn scan(
        &self,
        theta: f64,
        max_length: f64,
        out: &mut Vec<(f64, f64, f64)>,
    ) -> Result<(), IntegratorError> {
        let h = self.heading(theta);
        let x0 = self.x0;
        let y0 = SVector::from([x0.x, x0.y, x0.z, h.x, h.y, h.z]);
        let f = |_t: f64, y: &SVector<f64, 6>| geodesic_field(self.surface, y);
        // Guesses only: a loose tolerance is enough (LM refines at the tight one).
        let options = adaptive(
            1e-8,
            scale_at(self.surface, &self.x0),
            self.options.max_steps,
        );
        let mut solver = AdaptiveSolver::new(AdaptiveScheme::Dop853, f, 0.0, y0, options)?;
        let distance = |y: &SVector<f64, 6>| (Vector3::new(y[0], y[1], y[2]) - self.xf).norm();
        // (s, d) of the last two samples.
        let mut before = (0.0, f64::INFINITY);
        let mut last = (0.0, distance(&y0));
        // Sample the dense output 8 times per step (at most 1/8 of a step between
        // samples, so that a close pass is not stepped over).
        const SUB: usize = 8;
        while solver.t() < max_length {
            let t_old = solver.t();
            let t_new = solver.step(max_length)?;
            let dense = solver.dense_output();
            for k in 1..=SUB {
                let s = t_old + (t_new - t_old) * k as f64 / SUB as f64;
                let d = if k == SUB {
                    distance(solver.y())
                } else {
                    distance(&dense.eval(s))
                };
                if last.1 <= before.1 && last.1 < d {
                    out.push((last.1, theta, last.0));
                }
                before = last;
                last = (s, d);
            }
        }
        if last.1 <= before.1 {
            out.push((last.1, theta, last.0));
        }
        Ok(())
    }

    /// Levenberg-Marquardt (`crate::lm`) from `(theta, length)`: the converged
    /// `(theta, L, shot, residual)` or the best residual, and the iterations used.
    fn refine(&self, theta: f64, length: f64, tolerance: f64) -> (Refined, usize) {
        let shooting = Shooting {
            problem: self,
            tolerance,
        };
        let p0 = DVector::from_vec(vec![theta, length.max(tolerance)]);
        let options = LmOptions::with_max_iterations(self.options.max_iterations);
        let Some(report) = lm::minimize(&shooting, p0, &options) else {
            return (Err(f64::INFINITY), 0);
        };
        let res = report.r.norm();
        match (report.stop, report.p.as_slice()) {
            (Stop::Converged, &[theta, length]) => {
                (Ok((theta, length, report.eval, res)), report.iterations)
            }
            _ => (Err(res), report.iterations),
        }
    }
}

/// The shooting residual `x(L; theta) - x^f` on `p = (theta, L)` for [`lm::minimize`],
/// with the exact sensitivities `(J(L), gamma(L))` as its Jacobian; `L` is kept positive
/// (a step to `L <= 0` halves `L` instead).
struct Shooting<'p, 'a, M> {
    problem: &'p Problem<'a, M>,
    tolerance: f64,
}

impl<M: Surface> lm::Problem for Shooting<'_, '_, M> {
    type Eval = Shot;

    fn evaluate(&self, p: &DVector<f64>) -> Option<(DVector<f64>, Shot)> {
        let &[theta, length] = p.as_slice() else {
            return None;
        };
        let shot = self.problem.shoot(theta, length).ok()?;
        let r = shot.x - self.problem.xf;
        Some((DVector::from_column_slice(r.as_slice()), shot))
    }

    fn jacobian(&self, _: &DVector<f64>, _: &DVector<f64>, shot: &Shot) -> Option<DMatrix<f64>> {
        let [a, b] = shot.jacobian;
        Some(DMatrix::from_column_slice(
            3,
            2,
            &[a.x, a.y, a.z, b.x, b.y, b.z],
        ))
    }

    fn converged(&self, r: &DVector<f64>, _: &Shot) -> bool {
        r.norm() <= self.tolerance
    }

    fn constrain(&self, from: &DVector<f64>, to: &mut DVector<f64>) {
        if let (Some(&before), Some(length)) = (from.get(1), to.get_mut(1))
            && *length <= 0.0
        {
            *length = 0.5 * before;
        }
    }
}

fn surface_residual<M: Surface>(
    surface: &M,
    x: &Vector3<f64>,
    which: &'static str,
) -> Result<Vector3<f64>, GeodesicError> {
    let residual = relative_distance(surface, x);
    let n = surface.normal(x);
    // The planners refuse states off Q by more than 1e-9 (the systems' relative check);
    // the same bound here (general-1: an absolute |phi| refused exact points at 1e3).
    if residual.is_nan() || residual > 1e-9 || n.iter().any(|c| !c.is_finite()) {
        return Err(GeodesicError::OffSurface {
            which,
            residual: if residual.is_finite() {
                residual
            } else {
                f64::NAN
            },
        });
    }
    Ok(n)
}

/// The shortest geodesic from `x0` to `xf` (both on `surface` to a relative 1e-9) that the
/// shooting solver converges to from its starts (module docs).
///
/// ```
/// use chaplygin_planners::geodesic::{solve_geodesic, GeodesicOptions};
/// use chaplygin_geometry::Sphere;
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// let sphere = Sphere::centered(1.0).unwrap();
/// let g = solve_geodesic(&sphere, &Vector3::z(), &Vector3::x(), &GeodesicOptions::default()).unwrap();
/// assert_relative_eq!(g.length, std::f64::consts::FRAC_PI_2, epsilon = 1e-10);
/// assert_relative_eq!(g.heading_start, Vector3::x(), epsilon = 1e-10);
/// assert_relative_eq!(g.heading_end, -Vector3::z(), epsilon = 1e-10);
/// ```
///
/// # Errors
///
/// [`GeodesicError::OffSurface`], [`GeodesicError::InvalidOption`], and
/// [`GeodesicError::NotConverged`] with the best residual when no start converged.
pub fn solve_geodesic<M: Surface>(
    surface: &M,
    x0: &Vector3<f64>,
    xf: &Vector3<f64>,
    options: &GeodesicOptions,
) -> Result<Geodesic, GeodesicError> {
    options.validate()?;
    let n0 = surface_residual(surface, x0, "start")?;
    surface_residual(surface, xf, "goal")?;
    let (e1, e2) = default_frame(&n0);
    let chord = xf - x0;
    let scale = scale_at(surface, x0).max(xf.norm());
    let tolerance = options.tolerance * scale;
    if chord.norm() <= tolerance {
        // x0 = xf: the null geodesic; its heading is left to the caller (e1 here).
        return Ok(Geodesic {
            start: *x0,
            goal: *xf,
            length: 0.0,
            heading_start: e1,
            heading_end: e1,
            residual: chord.norm(),
            iterations: 0,
            converged_starts: 1,
        });
    }
    let problem = Problem {
        surface,
        x0: *x0,
        xf: *xf,
        e1,
        e2,
        options: *options,
    };
    let theta_chord = chord.dot(&e2).atan2(chord.dot(&e1));
    let mut search = Search {
        best: None,
        best_residual: f64::INFINITY,
        iterations: 0,
        starts: 0,
        converged: 0,
    };
    // 1. The chord guess.
    search.run(&problem, theta_chord, chord.norm(), tolerance);
    // 2. The fan, no longer than the best geodesic found so far (a guess beyond it would
    //    converge to a longer geodesic, if the guess is any good).
    let fan_length = search
        .best
        .as_ref()
        .map_or(options.fan_length_factor * chord.norm(), |b| 1.05 * b.1);
    let mut guesses = Vec::new();
    let mut last_error = None;
    for k in 0..options.fan_headings {
        let theta = theta_chord + TAU * k as f64 / options.fan_headings as f64;
        if let Err(e) = problem.scan(theta, fan_length, &mut guesses) {
            last_error = Some(e);
        }
    }
    guesses.sort_by(|a, b| a.0.total_cmp(&b.0));
    for &(_, theta, s) in guesses.iter().take(options.max_starts.saturating_sub(1)) {
        if search.best.as_ref().is_some_and(|b| s > 1.05 * b.1) {
            continue;
        }
        search.run(&problem, theta, s, tolerance);
    }
    match search.best {
        Some((theta, length, shot, residual)) => Ok(Geodesic {
            start: *x0,
            goal: *xf,
            length,
            heading_start: problem.heading(theta),
            heading_end: shot.heading.normalize(),
            residual,
            iterations: search.iterations,
            converged_starts: search.converged,
        }),
        None => match (search.best_residual.is_finite(), last_error) {
            (false, Some(e)) => Err(GeodesicError::Integration(e)),
            _ => Err(GeodesicError::NotConverged {
                best_residual: search.best_residual,
                tolerance,
                starts: search.starts,
                iterations: search.iterations,
            }),
        },
    }
}

/// The bookkeeping of the multi-start search.
struct Search {
    best: Option<(f64, f64, Shot, f64)>,
    best_residual: f64,
    iterations: usize,
    starts: usize,
    converged: usize,
}

impl Search {
    fn run<M: Surface>(
        &mut self,
        problem: &Problem<'_, M>,
        theta: f64,
        length: f64,
        tolerance: f64,
    ) {
        self.starts += 1;
        let (outcome, used) = problem.refine(theta, length, tolerance);
        self.iterations += used;
        match outcome {
            Ok(found) => {
                self.converged += 1;
                self.best_residual = self.best_residual.min(found.3);
                if self.best.as_ref().is_none_or(|b| found.1 < b.1) {
                    self.best = Some(found);
                }
            }
            Err(res) => self.best_residual = self.best_residual.min(res),
        }
    }
}
