//! The rolling sphere's radius estimated from measured states, and the LQR that uses the
//! estimate (docs/control.md, "Estimating the ball's radius").
//!
//! **The estimator.** A ball of radius `rho` under controls `u` held over a period `h`
//! moves from `q_k` to `Phi(q_k; u, rho, h)`, the flow of the system's own fields with
//! that radius. The contact point moves as `xdot = rho (omega2 gamma - omega1 sigma)`,
//! the ball turns at `Omega = n x (I + rho N) xdot / rho`: the radius sets how far the
//! ball turns for the distance it rolls, whatever the controls. So each period's
//! measured end `q_{k+1}` fixes the controls the plant actually received (the noise
//! included) and the radius: Gauss-Newton on `theta = (u_1, u_2, rho)` for the five
//! tracked chart coordinates of `local(q_{k+1}, Phi(q_k; theta, h))` (contact point and
//! attitude), from the commanded controls and the current estimate, the Jacobian by
//! differences of the integrated flow. The period's information on `rho` is the Schur
//! complement `I_k = J_rho^T J_rho - J_rho^T J_u (J_u^T J_u)^-1 J_u^T J_rho` (the
//! inverse variance of `rho` with the controls unknown), and the estimate is the
//! information-weighted mean `sum I_k rho_k / sum I_k`. Control noise does not bias it:
//! the applied controls are fitted, not assumed. A window whose motion carries no
//! information (the ball at rest) is [`ControlError::NotIdentifiable`].
//!
//! **The controller.** [`EstimatedRadiusLqr`] is the sampled-design LQR with the
//! feed-forward against a ball of another radius ([`LqrTracker::with_plant`]): the
//! ball's field is affine in its radius (`xdot`, `N xdot` and `Omega` above are), so the
//! feed-forward designed for the radius `2 r_m` is, scaled by `rho / r_m - 1`, the one
//! for any radius `rho`. Until `window` it tracks without it and feeds the estimator;
//! from then on with the estimate's. After the reference it can hand over to
//! re-planning with a model of the estimated radius.

use crate::ball::BallRates;
use crate::closed_loop::Controller;
use crate::error::ControlError;
use crate::lqr::{BallLqr, LqrOptions, LqrWeights};
use crate::model::{ControlVector, TrackedSystem};
use crate::reference::Reference;
use crate::replan::Replanner;
use chaplygin_geometry::{AnySurface, Surface};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::RollingSphere;
use nalgebra::{SMatrix, SVector, Vector2, Vector3};

/// An estimate of the ball's radius.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct RadiusEstimate {
    /// The information-weighted mean of the periods' radii.
    pub radius: f64,
    /// The periods that carried information.
    pub periods: usize,
    /// `sum I_k r_m^2`: the information on the relative radius (dimensionless; its
    /// inverse square root is the relative standard deviation per unit of residual).
    pub information: f64,
}

/// Gauss-Newton steps per period: the residual is nearly linear in `theta` (one step
/// from the commanded controls leaves the square of a 1 % error), three reach rounding.
const GAUSS_NEWTON_STEPS: usize = 3;

/// Relative difference step of the Jacobian (the flow is integrated to 1e-12, so the
/// Jacobian is exact to about 1e-6 relative; that only slows Gauss-Newton).
const DIFFERENCE_STEP: f64 = 1e-6;

/// A window whose information on the relative radius is below this carries none: its
/// rotation is below 1e-8 rad, at the integration's rounding.
const MIN_INFORMATION: f64 = 1e-16;

/// The radius estimator of a rolling sphere (see the module documentation).
#[derive(Debug, Clone)]
pub struct RadiusEstimator<M> {
    model: RollingSphere<M>,
    config: IntegratorConfig,
    previous: Option<(f64, SVector<f64, 18>, Vector2<f64>)>,
    current: f64,
    weighted: f64,
    information: f64,
    periods: usize,
    recorded: usize,
}

impl<M: Surface + Clone> RadiusEstimator<M> {
    /// The estimator for balls on `model`'s surface, starting from `model`'s radius (the
    /// nominal one); the flows are integrated with the integrator's default.
    pub fn new(model: RollingSphere<M>) -> Self {
        let current = model.radius();
        Self {
            model,
            config: IntegratorConfig::default(),
            previous: None,
            current,
            weighted: 0.0,
            information: 0.0,
            periods: 0,
            recorded: 0,
        }
    }

    /// Records the state measured at `t` and the controls commanded from `t` on (held
    /// until the next record); fits the period that ends at `t`.
    ///
    /// Errors: [`ControlError::NonFiniteMeasurement`]; [`ControlError::InvalidSetting`]
    /// for a non-finite time or controls or a time not after the previous record; the
    /// integrator's errors.
    pub fn record(
        &mut self,
        t: f64,
        measured: &SVector<f64, 18>,
        commanded: &Vector2<f64>,
    ) -> Result<(), ControlError> {
        if let Some((index, value)) = measured.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::NonFiniteMeasurement {
                index,
                value: *value,
            });
        }
        if let Some(value) = commanded.iter().copied().find(|v| !v.is_finite()) {
            return Err(ControlError::InvalidSetting {
                setting: "commanded controls",
                value,
                requirement: "must be finite",
            });
        }
        if !t.is_finite() {
            return Err(ControlError::InvalidSetting {
                setting: "t",
                value: t,
                requirement: "must be finite",
            });
        }
        if let Some((t0, q0, u)) = self.previous {
            if t <= t0 {
                return Err(ControlError::InvalidSetting {
                    setting: "t",
                    value: t,
                    requirement: "must be after the previous record",
                });
            }
            self.fit(t - t0, &q0, &u, measured)?;
        }
        self.previous = Some((t, *measured, *commanded));
        self.recorded += 1;
        Ok(())
    }

    /// The tracked residual `local(q1, Phi(q0; u, rho, h))` (contact point and attitude).
    fn residual(
        &self,
        h: f64,
        q0: &SVector<f64, 18>,
        q1: &SVector<f64, 18>,
        theta: &Vector3<f64>,
    ) -> Result<SVector<f64, 5>, ControlError> {
        let ball = RollingSphere::new(self.model.surface().clone(), theta.z)?;
        let segment = Segment::new(h, Vector2::new(theta.x, theta.y));
        let end = simulate(&ball, q0, &[segment], &self.config, None)?.final_state;
        let e = self.model.local(q1, &end);
        Ok(e.fixed_rows::<5>(0).into_owned())
    }

    /// Gauss-Newton on `(u, rho)` for one period; adds its radius and information.
    fn fit(
        &mut self,
        h: f64,
        q0: &SVector<f64, 18>,
        u: &Vector2<f64>,
        q1: &SVector<f64, 18>,
    ) -> Result<(), ControlError> {
        let mut theta = Vector3::new(u.x, u.y, self.current);
        let mut information = 0.0;
        for _ in 0..GAUSS_NEWTON_STEPS {
            let r = self.residual(h, q0, q1, &theta)?;
            let mut jacobian = SMatrix::<f64, 5, 3>::zeros();
            for j in 0..3 {
                let unit = Vector3::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
                let step = DIFFERENCE_STEP * theta.dot(&unit).abs().max(self.model.radius());
                let shifted = theta + unit * step;
                jacobian.set_column(j, &((self.residual(h, q0, q1, &shifted)? - r) / step));
            }
            let ju = jacobian.fixed_columns::<2>(0).into_owned();
            let jr = jacobian.column(2).into_owned();
            let Some(ju_inv) = (ju.transpose() * ju).try_inverse() else {
                return Ok(());
            };
            let cross = ju.transpose() * jr;
            information = jr.dot(&jr) - (cross.transpose() * ju_inv * cross).x;
            let scale = self.model.radius().powi(2);
            if information.is_nan() || information * scale <= MIN_INFORMATION {
                // No information on the radius (no motion): fit the controls only.
                return Ok(());
            }
            let normal = jacobian.transpose() * jacobian;
            let Some(step) = normal.lu().solve(&(-jacobian.transpose() * r)) else {
                return Ok(());
            };
            theta += step;
        }
        if theta.z.is_finite() && theta.z > 0.0 && information.is_finite() {
            self.weighted += information * theta.z;
            self.information += information;
            self.periods += 1;
            self.current = self.weighted / self.information;
        }
        Ok(())
    }

    /// The estimate from the periods recorded so far.
    ///
    /// Errors: [`ControlError::NotIdentifiable`] when the periods so far carry no
    /// information on the radius (fewer than two records, or no motion).
    pub fn estimate(&self) -> Result<RadiusEstimate, ControlError> {
        let information = self.information * self.model.radius().powi(2);
        if self.periods == 0 || information.is_nan() || information <= MIN_INFORMATION {
            return Err(ControlError::NotIdentifiable {
                parameter: "ball_radius",
                periods: self.recorded.saturating_sub(1),
                information,
            });
        }
        Ok(RadiusEstimate {
            radius: self.current,
            periods: self.periods,
            information,
        })
    }
}

/// The sampled-design LQR of the ball with its radius estimated (see the module
/// documentation): the feed-forward against a ball of radius `2 r_m`, scaled by
/// `rho / r_m - 1` once the estimate is made at `window`.
#[derive(Debug, Clone)]
pub struct EstimatedRadiusLqr {
    lqr: BallLqr<AnySurface>,
    estimator: RadiusEstimator<AnySurface>,
    window: f64,
    estimate: Option<RadiusEstimate>,
    replanning: Option<(SVector<f64, 18>, u32, f64, f64)>,
    replanner: Option<Replanner<RollingSphere<AnySurface>, 18>>,
}

impl EstimatedRadiusLqr {
    /// The tracker of `reference` with `weights`, `options` (which must have the sample
    /// period), the radius estimated over `[0, window]`.
    ///
    /// Errors: [`ControlError::InvalidSetting`] for a window not in `(0, duration]` or no
    /// sample period; the tracker's errors.
    pub fn new(
        reference: Reference<RollingSphere<AnySurface>, 18, 2>,
        weights: LqrWeights<6, 2>,
        options: &LqrOptions,
        window: f64,
    ) -> Result<Self, ControlError> {
        if !(window.is_finite() && window > 0.0 && window <= reference.duration()) {
            return Err(ControlError::InvalidSetting {
                setting: "window",
                value: window,
                requirement: "must be finite, > 0 and at most the reference's duration",
            });
        }
        let model = reference.system().clone();
        let probe = RollingSphere::new(model.surface().clone(), 2.0 * model.radius())?;
        let mut lqr = BallLqr::with_plant(reference, weights, options, &probe)?;
        lqr.set_feedforward_scale(0.0)?;
        Ok(Self {
            lqr,
            estimator: RadiusEstimator::new(model),
            window,
            estimate: None,
            replanning: None,
            replanner: None,
        })
    }

    /// After the reference, re-plans to `goal` with a model of the estimated radius
    /// (a [`Replanner`] for the control `period`, steps of `periods_per_step`, holding
    /// within `hold_tolerance`).
    ///
    /// Errors: the re-planner's setting errors (checked here with the nominal model).
    pub fn with_replanning(
        mut self,
        goal: &SVector<f64, 18>,
        period: f64,
        periods_per_step: u32,
        hold_tolerance: f64,
    ) -> Result<Self, ControlError> {
        let model = self.lqr.reference().system().clone();
        Replanner::new(model, goal, period, periods_per_step)?
            .with_hold_tolerance(hold_tolerance)?;
        self.replanning = Some((*goal, periods_per_step, period, hold_tolerance));
        Ok(self)
    }

    /// Whether it re-plans after the reference.
    pub fn replanning(&self) -> bool {
        self.replanning.is_some()
    }

    /// The estimate, once made (at the first call at or after the window).
    pub fn estimate(&self) -> Option<&RadiusEstimate> {
        self.estimate.as_ref()
    }

    /// The re-planning controller, once handed over to.
    pub fn replanner(&self) -> Option<&Replanner<RollingSphere<AnySurface>, 18>> {
        self.replanner.as_ref()
    }
}

impl Controller<18, 2> for EstimatedRadiusLqr {
    type Controls = BallRates;
    fn control(&mut self, t: f64, measured: &SVector<f64, 18>) -> Result<BallRates, ControlError> {
        // Rounding of k h: a call within 1e-9 of the window or the end is at it.
        let slack = 1e-9 * t.abs().max(1.0);
        let end = self.lqr.reference().duration();
        if let (Some((goal, steps, period, hold)), true) = (&self.replanning, t >= end - slack) {
            if self.replanner.is_none() {
                let radius = self
                    .estimate
                    .map_or(self.estimator.model.radius(), |e| e.radius);
                let model = RollingSphere::new(self.estimator.model.surface().clone(), radius)?;
                self.replanner =
                    Some(Replanner::new(model, goal, *period, *steps)?.with_hold_tolerance(*hold)?);
            }
            if let Some(replanner) = self.replanner.as_mut() {
                return replanner.control(t, measured);
            }
        }
        if self.estimate.is_none() && t >= self.window - slack {
            // The last period of the window ends here; its commanded controls are
            // not used.
            self.estimator.record(t, measured, &Vector2::zeros())?;
            let estimate = self.estimator.estimate()?;
            let nominal = self.estimator.model.radius();
            self.lqr
                .set_feedforward_scale(estimate.radius / nominal - 1.0)?;
            self.estimate = Some(estimate);
        }
        let u = self.lqr.control_vector(t, measured)?;
        if self.estimate.is_none() {
            self.estimator.record(t, measured, &u)?;
        }
        Ok(BallRates::from_vector(&u))
    }
}
