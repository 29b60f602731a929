//! The rolling sphere (5.1)-(5.4) as a tracked system: its chart of
//! `Q = {(x, R, gamma, sigma)}` (`M x SO(3)` and the angle of the transported frame in
//! `T_x M`, `dim Q = 6`), the frame as a gauge, and its slip (docs/control.md, "The
//! rolling sphere").
//!
//! For a reference point `q_r = (x_r, R_r, gamma_r, sigma_r)` and a point `q` of `Q`:
//!
//! * `e_1 = gamma_r . (x - x_r)`, `e_2 = sigma_r . (x - x_r)` (the contact point);
//! * `(e_3, e_4, e_5) = log(R R_r^T)` (the attitude, spatial rotation vector);
//! * `e_6 = atan2(gamma . sigma', gamma . gamma')`, the angle of the frame from the
//!   reference's `gamma_r` projected onto `T_x M` (`gamma'`, `sigma' = n(x) x gamma'`).
//!
//! The inverse puts the contact point at `x_r + e_1 gamma_r + e_2 sigma_r + lambda n(x_r)`
//! with `phi = 0` (Newton on `lambda`, the projection onto `M` along the reference's
//! normal), `R = exp(e_3..5) R_r` and `gamma = cos e_6 gamma' + sin e_6 sigma'`,
//! `sigma = n x gamma`, so `local(q_r, retract(q_r, e)) = e` to rounding for
//! `|(e_3, e_4, e_5)| < pi`, `|e_6| <= pi`. On the diagonal the chart's derivative is
//! `L = (gamma . dx, sigma . dx, sum_j R_j x dR_j / 2, sigma . dgamma)` (`R_j` the
//! columns of `R`): for `dR = S(w) R` the middle rows give `w`.
//!
//! The frame says in which tangent directions the controls act; the ball is the same
//! ball whichever frame it carries. So `e_6` is a gauge ([`TrackedSystem::GAUGE`] = 1):
//! a tracker turns the controls it computes for the reference's frame into the plant's
//! frame ([`TrackedSystem::gauge_controls`]), and stabilises the other five coordinates.
//! On the plane the frame never turns (the audit's rank 5 of 6), so `e_6` could not be
//! stabilised anyway.

use crate::error::ControlError;
use crate::model::{ControlVector, Slip, TrackedSystem};
use chaplygin_geometry::surface::relative_distance;
use chaplygin_geometry::{Real, Surface, so3};
use chaplygin_integrator::Segment;
use chaplygin_systems::{RollingSphere, RollingSphereState};
use nalgebra::{SVector, Vector2, Vector3};

/// The rolling sphere's controls `(omega1, omega2)`: the reduced rolling rates about the
/// frame vectors `gamma`, `sigma` of the state they are applied at (the controls of
/// [`RollingSphere`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallRates {
    /// The rate about `gamma`.
    pub omega1: f64,
    /// The rate about `sigma`.
    pub omega2: f64,
}

impl ControlVector<2> for BallRates {
    fn to_vector(&self) -> Vector2<f64> {
        Vector2::new(self.omega1, self.omega2)
    }
    fn from_vector(u: &Vector2<f64>) -> Self {
        Self {
            omega1: u.x,
            omega2: u.y,
        }
    }
}

/// A loop of the ball: constant segments of `horizon / count` that roll at the reduced
/// rate `rate` in a direction of the frame turning at `turn_rate`,
/// `u_k = rate (-sin a_k, cos a_k)` with `a_k = turn_rate (k + 1/2) horizon / count`
/// (`a = 0` rolls along `gamma`: `xdot = r_s rate gamma`). On the plane the contact point
/// runs round a polygon close to a circle of radius `r_s rate / turn_rate`.
///
/// The moving reference of the ball's tracker: constant controls are not enough, since
/// along the integral curve of one field `F = u1 g1 + u2 g2` the linearisation only
/// reaches `g`, `[F, g]`, `[F, [F, g]]` and `F` (4 of the 5 directions of the (2,3,5)
/// distribution; measured rank 4 on every surface), so the turning direction is what
/// makes it controllable.
///
/// ```
/// use chaplygin_control::ball::loop_segments;
/// use approx::assert_relative_eq;
/// let segments = loop_segments(2.0, 0.5, 12.0, 120);
/// assert_eq!(segments.len(), 120);
/// assert_relative_eq!(segments[0].controls.norm(), 2.0, epsilon = 1e-15);
/// assert_relative_eq!(segments.iter().map(|s| s.duration).sum::<f64>(), 12.0, epsilon = 1e-12);
/// ```
pub fn loop_segments(rate: f64, turn_rate: f64, horizon: f64, count: usize) -> Vec<Segment<2>> {
    let h = horizon / count as f64;
    (0..count)
        .map(|k| {
            let (sin, cos) = (turn_rate * (k as f64 + 0.5) * h).sin_cos();
            Segment::new(h, Vector2::new(-sin, cos) * rate)
        })
        .collect()
}

fn part<S: Real>(q: &SVector<S, 18>, offset: usize) -> Vector3<S> {
    q.fixed_rows::<3>(offset).into_owned()
}

fn embed<S: Real>(pieces: &[(usize, Vector3<S>)]) -> SVector<S, 18> {
    let mut out = SVector::<S, 18>::zeros();
    for (offset, v) in pieces {
        out.fixed_rows_mut::<3>(*offset).copy_from(v);
    }
    out
}

/// The attitude's columns `R_j` (`q` is column-major at 3..12).
fn columns<S: Real>(q: &SVector<S, 18>) -> [Vector3<S>; 3] {
    [part(q, 3), part(q, 6), part(q, 9)]
}

/// `gamma'`, the reference heading `gamma_r` projected onto the plane normal to `n` and
/// normalised, and `sigma' = n x gamma'`.
fn projected_frame(n: &Vector3<f64>, gamma_r: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let g = (gamma_r - n * n.dot(gamma_r)).normalize();
    (g, n.cross(&g))
}

/// Newton steps allowed to the contact point's projection along the reference normal:
/// quadratic from `lambda = 0` (the offset is `O(|e|^2)`), 3-5 steps for `|e| <= 0.1`.
const MAX_NEWTON: usize = 30;

impl<M: Surface + Clone> TrackedSystem<18, 2, 6> for RollingSphere<M> {
    type Controls = BallRates;
    const GAUGE: usize = 1;

    /// `(gamma, 0..)`, `(sigma, 0..)`, the attitude turned about each axis
    /// `(0, S(e_k) R, 0)`, and the frame turned about `n`: `(0, 0, sigma, -gamma)`.
    fn frame_candidates<S: Real>(&self, q: &SVector<S, 18>) -> [SVector<S, 18>; 6] {
        let (gamma, sigma) = (part(q, 12), part(q, 15));
        let r = columns(q);
        let turn = |k: usize| {
            let axis = Vector3::from_fn(|i, _| if i == k { S::one() } else { S::zero() });
            let [a, b, c] = r.clone().map(|column| axis.cross(&column));
            embed(&[(3, a), (6, b), (9, c)])
        };
        [
            embed(&[(0, gamma.clone())]),
            embed(&[(0, sigma.clone())]),
            turn(0),
            turn(1),
            turn(2),
            embed(&[(12, sigma), (15, -gamma)]),
        ]
    }

    fn chart_rows<S: Real>(&self, q: &SVector<S, 18>) -> [SVector<S, 18>; 6] {
        let (gamma, sigma) = (part(q, 12), part(q, 15));
        let r = columns(q);
        let half = S::from_f64(0.5);
        // w_k = sum_j (e_k x R_j) . dR_j / 2.
        let attitude = |k: usize| {
            let axis = Vector3::from_fn(|i, _| if i == k { half.clone() } else { S::zero() });
            let [a, b, c] = r.clone().map(|column| axis.cross(&column));
            embed(&[(3, a), (6, b), (9, c)])
        };
        [
            embed(&[(0, gamma)]),
            embed(&[(0, sigma.clone())]),
            attitude(0),
            attitude(1),
            attitude(2),
            embed(&[(12, sigma)]),
        ]
    }

    fn local(&self, q_ref: &SVector<f64, 18>, q: &SVector<f64, 18>) -> SVector<f64, 6> {
        let (r, s) = (
            RollingSphereState::from_vector(q_ref),
            RollingSphereState::from_vector(q),
        );
        let d = s.x - r.x;
        let w = so3::log(&(s.attitude * r.attitude.transpose()));
        let (g, h) = projected_frame(&self.surface().normal(&s.x), &r.gamma);
        let angle = s.gamma.dot(&h).atan2(s.gamma.dot(&g));
        SVector::<f64, 6>::from([r.gamma.dot(&d), r.sigma.dot(&d), w.x, w.y, w.z, angle])
    }

    /// Errors: [`ControlError::InvalidSetting`] for a non-finite `e`, an attitude error
    /// of norm `>= pi` or a frame angle beyond `pi` (outside the chart);
    /// [`ControlError::ChartNotConverged`] when the contact point's Newton fails.
    fn retract(
        &self,
        q_ref: &SVector<f64, 18>,
        e: &SVector<f64, 6>,
    ) -> Result<SVector<f64, 18>, ControlError> {
        if let Some(value) = e.iter().copied().find(|v| !v.is_finite()) {
            return Err(ControlError::InvalidSetting {
                setting: "error",
                value,
                requirement: "every component must be finite",
            });
        }
        let [e1, e2, w1, w2, w3, angle]: [f64; 6] = (*e).into();
        let w = Vector3::new(w1, w2, w3);
        if w.norm() >= std::f64::consts::PI {
            return Err(ControlError::InvalidSetting {
                setting: "error (attitude)",
                value: w.norm(),
                requirement: "the attitude error's norm must be < pi (the chart of log)",
            });
        }
        if angle.abs() > std::f64::consts::PI {
            return Err(ControlError::InvalidSetting {
                setting: "error (frame angle)",
                value: angle,
                requirement: "the frame angle must be in [-pi, pi]",
            });
        }
        let r = RollingSphereState::from_vector(q_ref);
        let surface = self.surface();
        let normal = surface.normal(&r.x);
        let base = r.x + r.gamma * e1 + r.sigma * e2;
        let scale = r.x.norm().max(surface.length_scale());
        let mut lambda = 0.0;
        let mut x = None;
        for _ in 0..MAX_NEWTON {
            let p = base + normal * lambda;
            let step = surface.phi(&p) / surface.gradient(&p).dot(&normal);
            if !step.is_finite() {
                break;
            }
            lambda -= step;
            // Converged when the step is at rounding level of the point.
            if step.abs() <= 4.0 * f64::EPSILON * scale {
                x = Some(base + normal * lambda);
                break;
            }
        }
        let Some(x) = x else {
            return Err(ControlError::ChartNotConverged {
                residual: relative_distance(surface, &(base + normal * lambda)),
                iterations: MAX_NEWTON,
            });
        };
        let n = surface.normal(&x);
        let (g, h) = projected_frame(&n, &r.gamma);
        let (sin, cos) = angle.sin_cos();
        let gamma = g * cos + h * sin;
        Ok(RollingSphereState {
            x,
            attitude: so3::exp(&w) * r.attitude,
            gamma,
            sigma: n.cross(&gamma),
        }
        .to_vector())
    }

    /// The frame of `measured` is `(gamma, sigma)` with normal `n = gamma x sigma`; the
    /// reference's gauge there is `(gamma', sigma')` (`gamma_r` projected, as in the
    /// chart). Controls act as `xdot = r_s (omega2 gamma - omega1 sigma)` with the ball's
    /// angular velocity a function of `xdot` (no twist), so `u'` in the gauge
    /// `(gamma', sigma')` is the same motion as `u = Rot u'` in `(gamma, sigma)`, with
    /// `cos = gamma . gamma'`, `sin = gamma . sigma'`:
    /// `omega1 = cos omega1' + sin omega2'`, `omega2 = -sin omega1' + cos omega2'`
    /// (checked against the fields in `tests/ball.rs`).
    fn gauge_controls(
        &self,
        q_ref: &SVector<f64, 18>,
        measured: &SVector<f64, 18>,
        u: Vector2<f64>,
    ) -> Vector2<f64> {
        let (gamma, sigma) = (part(measured, 12), part(measured, 15));
        let n = gamma.cross(&sigma);
        let (g, h) = projected_frame(&n, &part(q_ref, 12));
        let (cos, sin) = (gamma.dot(&g), gamma.dot(&h));
        Vector2::new(cos * u.x + sin * u.y, -sin * u.x + cos * u.y)
    }
}

/// The ball's slip: its attitude kicked by `angle` about the surface normal at the
/// contact point (a spin the no-twist condition forbids), `R' = exp(angle n) R`; the
/// contact point and the frame are kept, so the state stays on `Q`.
impl<M: Surface> Slip<18> for RollingSphere<M> {
    fn slip(&self, q: &SVector<f64, 18>, angle: f64) -> SVector<f64, 18> {
        let s = RollingSphereState::from_vector(q);
        let n = self.surface().normal(&s.x);
        RollingSphereState {
            attitude: so3::exp(&(n * angle)) * s.attitude,
            ..s
        }
        .to_vector()
    }
}
