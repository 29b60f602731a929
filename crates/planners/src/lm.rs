//! The one Levenberg-Marquardt driver of the planners: the geodesic boundary-value solver
//! ([`crate::geodesic`], 2 unknowns, 3 residuals) and the ball's rate solve
//! ([`crate::general`], up to 22 unknowns, 5 residuals) both run it.
//!
//! # The damping rule
//!
//! With `F(p) = |r(p)|^2 / 2`, Jacobian `J` and gradient `g = J^T r`, a step `h` is
//!
//! - `m >= n` (overdetermined or square): `(J^T J + mu D) h = -g` with Marquardt's scaling
//!   `D = diag(J^T J)`;
//! - `m < n` (underdetermined): the minimum-norm step `h = -J^T (J J^T + mu D') ^-1 r` with
//!   `D' = diag(J J^T)`, the same scaling in the space of the residuals (the unknowns stay
//!   near the guess);
//!
//! each diagonal floored at `diagonal_floor * trace` (so that a null column, e.g. a
//! conjugate end point of a geodesic, still gets a damped step). The damping `mu` starts
//! at `initial_damping` (relative to the diagonal, so dimensionless) and follows the
//! gain-ratio rule of Nielsen (K. Madsen, H. B. Nielsen, O. Tingleff, *Methods for
//! non-linear least squares problems*, 2nd ed., IMM DTU 2004, section 3.2, eq. (3.16)):
//! with the gain ratio `rho = (F(p) - F(p + h)) / (L(0) - L(h))`, `L` the linear model
//! `|r + J h|^2 / 2`,
//!
//! - `rho > 0`: accept, `mu *= max(1/3, 1 - (2 rho - 1)^3)`, `nu = 2`;
//! - otherwise (or the step cannot be evaluated or solved): reject, `mu *= nu`, `nu *= 2`.
//!
//! `mu` is kept in `[min_damping, max_damping]`; a rejection beyond `max_damping` is
//! [`Stop::Stalled`]. The predicted decrease is taken of the step actually tried (after
//! [`Problem::constrain`]).

use nalgebra::{DMatrix, DVector};

/// Limits and constants of the driver (one set serves every call site; only the limits
/// differ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LmOptions {
    /// Jacobian evaluations (iterations) at most.
    pub(crate) max_iterations: usize,
    /// The first damping `mu`, relative to the scaling `D`.
    pub(crate) initial_damping: f64,
    /// The smallest `mu` kept after a success.
    pub(crate) min_damping: f64,
    /// A rejection that would raise `mu` beyond this is [`Stop::Stalled`].
    pub(crate) max_damping: f64,
    /// The floor of the scaling's diagonal, relative to its trace.
    pub(crate) diagonal_floor: f64,
}

impl LmOptions {
    /// The rule's constants with `max_iterations` Jacobians at most.
    pub(crate) fn with_max_iterations(max_iterations: usize) -> Self {
        Self {
            max_iterations,
            initial_damping: 1e-4,
            min_damping: 1e-12,
            max_damping: 1e12,
            diagonal_floor: 1e-12,
        }
    }
}

/// Why the driver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stop {
    /// [`Problem::converged`] holds at the point returned.
    Converged,
    /// `max_iterations` Jacobians were used without convergence.
    MaxIterations,
    /// No step decreased `F` up to `max_damping`, or the Jacobian could not be evaluated.
    Stalled,
}

/// A least-squares problem: residual and Jacobian callbacks on a flat parameter vector.
pub(crate) trait Problem {
    /// What one evaluation yields besides the residual (kept for the Jacobian and the
    /// caller).
    type Eval;
    /// The residual `r(p)` and the evaluation's data, or `None` when `p` cannot be
    /// evaluated (the step is then rejected).
    fn evaluate(&self, p: &DVector<f64>) -> Option<(DVector<f64>, Self::Eval)>;
    /// The Jacobian `dr/dp` at `p` (whose evaluation is `eval`, residual `r`).
    fn jacobian(
        &self,
        p: &DVector<f64>,
        r: &DVector<f64>,
        eval: &Self::Eval,
    ) -> Option<DMatrix<f64>>;
    /// Whether the evaluation meets the caller's tolerance.
    fn converged(&self, r: &DVector<f64>, eval: &Self::Eval) -> bool;
    /// Maps a trial point `to` (from `from`) into the domain; the default keeps it.
    fn constrain(&self, _from: &DVector<f64>, _to: &mut DVector<f64>) {}
}

/// The driver's result: the last accepted point and its evaluation.
#[derive(Debug, Clone)]
pub(crate) struct LmReport<E> {
    /// The point.
    pub(crate) p: DVector<f64>,
    /// Its residual.
    pub(crate) r: DVector<f64>,
    /// Its evaluation's data.
    pub(crate) eval: E,
    /// Jacobians evaluated.
    pub(crate) iterations: usize,
    /// Residual evaluations, the start's included.
    pub(crate) evaluations: usize,
    /// Why it stopped.
    pub(crate) stop: Stop,
}

/// The damped step for Jacobian `jac`, residual `r`, damping `mu` (module docs), or
/// `None` when the damped system is singular.
fn step(jac: &DMatrix<f64>, r: &DVector<f64>, mu: f64, floor: f64) -> Option<DVector<f64>> {
    let (m, n) = jac.shape();
    let damped = |mut a: DMatrix<f64>| {
        let bound = (floor * a.trace()).max(f64::MIN_POSITIVE);
        let diagonal = a.diagonal();
        a.set_diagonal(&diagonal.map(|d| d + mu * d.max(bound)));
        a
    };
    if m >= n {
        let a = damped(jac.transpose() * jac);
        a.lu().solve(&-(jac.transpose() * r))
    } else {
        let a = damped(jac * jac.transpose());
        a.lu().solve(&-r).map(|y| jac.transpose() * y)
    }
}

/// Runs the driver from `p0`; `None` when `p0` itself cannot be evaluated.
pub(crate) fn minimize<P: Problem>(
    problem: &P,
    p0: DVector<f64>,
    options: &LmOptions,
) -> Option<LmReport<P::Eval>> {
    let (r0, eval0) = problem.evaluate(&p0)?;
    let mut report = LmReport {
        p: p0,
        r: r0,
        eval: eval0,
        iterations: 0,
        evaluations: 1,
        stop: Stop::MaxIterations,
    };
    let mut mu = options.initial_damping;
    let mut nu = 2.0;
    loop {
        if problem.converged(&report.r, &report.eval) {
            report.stop = Stop::Converged;
            return Some(report);
        }
        if report.iterations >= options.max_iterations {
            report.stop = Stop::MaxIterations;
            return Some(report);
        }
        report.iterations += 1;
        let Some(jac) = problem.jacobian(&report.p, &report.r, &report.eval) else {
            report.stop = Stop::Stalled;
            return Some(report);
        };
        let f = 0.5 * report.r.norm_squared();
        loop {
            let tried = step(&jac, &report.r, mu, options.diagonal_floor).and_then(|h| {
                let mut q = &report.p + h;
                problem.constrain(&report.p, &mut q);
                report.evaluations += 1;
                problem.evaluate(&q).map(|(r, e)| (q, r, e))
            });
            let accepted = tried.and_then(|(q, r_new, e)| {
                let actual = f - 0.5 * r_new.norm_squared();
                if actual.is_nan() || actual <= 0.0 {
                    return None;
                }
                let predicted = f - 0.5 * (&report.r + &jac * (&q - &report.p)).norm_squared();
                let rho = if predicted > 0.0 {
                    actual / predicted
                } else {
                    0.0
                };
                Some((q, r_new, e, rho))
            });
            if let Some((q, r_new, e, rho)) = accepted {
                report.p = q;
                report.r = r_new;
                report.eval = e;
                let t = 2.0 * rho - 1.0;
                mu = (mu * (1.0 - t * t * t).max(1.0 / 3.0)).max(options.min_damping);
                nu = 2.0;
                break;
            }
            mu *= nu;
            nu *= 2.0;
            if mu > options.max_damping {
                report.stop = Stop::Stalled;
                return Some(report);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)] // fixed-size test problems
mod tests {
    use super::*;

    /// Rosenbrock as residuals `(10 (y - x^2), 1 - x)`.
    struct Rosenbrock;

    impl Problem for Rosenbrock {
        type Eval = ();
        fn evaluate(&self, p: &DVector<f64>) -> Option<(DVector<f64>, ())> {
            let (x, y) = (p[0], p[1]);
            Some((DVector::from_vec(vec![10.0 * (y - x * x), 1.0 - x]), ()))
        }
        fn jacobian(&self, p: &DVector<f64>, _: &DVector<f64>, (): &()) -> Option<DMatrix<f64>> {
            Some(DMatrix::from_row_slice(
                2,
                2,
                &[-20.0 * p[0], 10.0, -1.0, 0.0],
            ))
        }
        fn converged(&self, r: &DVector<f64>, (): &()) -> bool {
            r.norm() <= 1e-12
        }
    }

    /// One equation in three unknowns: the minimum-norm branch.
    struct Sphere;

    impl Problem for Sphere {
        type Eval = ();
        fn evaluate(&self, p: &DVector<f64>) -> Option<(DVector<f64>, ())> {
            Some((DVector::from_vec(vec![p.norm_squared() - 4.0]), ()))
        }
        fn jacobian(&self, p: &DVector<f64>, _: &DVector<f64>, (): &()) -> Option<DMatrix<f64>> {
            Some(DMatrix::from_row_slice(1, p.len(), (p * 2.0).as_slice()))
        }
        fn converged(&self, r: &DVector<f64>, (): &()) -> bool {
            r.norm() <= 1e-13
        }
    }

    #[test]
    fn rosenbrock_converges() {
        let report = minimize(
            &Rosenbrock,
            DVector::from_vec(vec![-1.2, 1.0]),
            &LmOptions::with_max_iterations(100),
        );
        let report = report.unwrap_or_else(|| unreachable!());
        assert_eq!(report.stop, Stop::Converged);
        assert!((report.p[0] - 1.0).abs() < 1e-10 && (report.p[1] - 1.0).abs() < 1e-10);
    }

    #[test]
    fn minimum_norm_stays_on_the_ray() {
        let report = minimize(
            &Sphere,
            DVector::from_vec(vec![0.3, 0.4, 0.0]),
            &LmOptions::with_max_iterations(50),
        );
        let report = report.unwrap_or_else(|| unreachable!());
        assert_eq!(report.stop, Stop::Converged);
        // Minimum-norm steps are along the gradient, so the direction is kept.
        assert!((report.p[0] / report.p[1] - 0.75).abs() < 1e-12 && report.p[2] == 0.0);
    }

    #[test]
    fn limits_are_typed() {
        let report = minimize(
            &Rosenbrock,
            DVector::from_vec(vec![-1.2, 1.0]),
            &LmOptions::with_max_iterations(1),
        );
        assert_eq!(report.map(|r| r.stop), Some(Stop::MaxIterations));
    }
}
