//! The geometric tracker: Kanayama's unicycle law written intrinsically on the surface
//! (docs/control.md, "Geometric tracker"), closed form, no Riccati.
//!
//! At the measured contact point `x` with heading `gamma` and `sigma = n(x) x gamma`, the
//! errors to the reference `(x_r, gamma_r)` are read in the moving frame
//! `(gamma, sigma, n)`:
//!
//! - along track `x_e = gamma . (x_r - x)`;
//! - cross track `y_e = sigma . (x_r - x)`;
//! - heading `theta_e`, the signed angle about `n(x)` from `gamma` to the reference
//!   heading transported to `T_x M` (the rotation taking `n(x_r)` to `n(x)`:
//!   [`s2::parallel_transport`]).
//!
//! With the reference speed `V_r > 0` and turn rate `omega_r`, Kanayama's law with
//! integral action on the along-track and the cross-track errors is
//!
//! `V = V_r cos theta_e + k_x x_e + k_i z`,  `zdot = x_e`,
//! `omega = omega_r + V_r (k_y y_e + k_theta sin theta_e + k_iy w)`,  `wdot = y_e`.
//!
//! The cross-track integral supplies the steady turn rate that a plant whose paths
//! curve differently from the model's needs (a torus or an ellipsoid scaled by `1 + eps`
//! is not a normal offset of the model); on the plane, linearised, the cross-track loop
//! is `s^3 + V_r k_theta s^2 + V_r^2 k_y s + V_r^2 k_iy`, stable for
//! `k_iy < V_r k_theta k_y`.
//!
//! With `k_i = k_iy = 0` it is Kanayama's law, which on the plane makes
//! `(x_e^2 + y_e^2) / 2 + (1 - cos theta_e) / k_y` a Lyapunov function (docs/control.md
//! proves it). The integral removes the steady along-track offset `-eps V_r / k_x` of a
//! plant whose speed is `1 + eps` times the commanded one (a wheel or a surface `eps`
//! larger than the model's); `z` and `w` are accumulated between control calls by the
//! rectangle rule and restart when a call's time is not after the previous one. The rolling disk follows the same desired speed
//! and turn rate through its rates: `u = u_r + k_rate (w_d - w)`, `w = (omega_r, omega_s)`,
//! `w_d = (V / r, omega)`; the dynamic knife edge the same with `w = (V, omega)`,
//! `w_d = (V, omega)` of the law.

use crate::closed_loop::Controller;
use crate::error::ControlError;
use crate::model::ControlVector;
use crate::reference::Reference;
use chaplygin_geometry::{Surface, s2};
use chaplygin_planners::dynamic::KnifeEdgeDynamicControls;
use chaplygin_planners::{DiskControls, KnifeEdgeControls};
use chaplygin_systems::{KnifeEdge, KnifeEdgeDynamic, RollingDisk, RollingDiskState};
use nalgebra::{SVector, Vector2, Vector3};

/// The gains of the geometric tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct KanayamaGains {
    /// `k_x` (1/s): along-track gain.
    pub along: f64,
    /// `k_y` (1/length^2): cross-track gain.
    pub cross: f64,
    /// `k_theta` (1/length): heading gain.
    pub heading: f64,
    /// `k_rate` (1/s): the rate loop of the disk and the dynamic knife edge.
    pub rate: f64,
    /// `k_i` (1/s^2): integral action on the along-track error (`>= 0`; 0 turns it off).
    pub integral: f64,
    /// `k_iy` (1/s^2 at unit speed): integral action on the cross-track error (`>= 0`;
    /// 0 turns it off).
    pub cross_integral: f64,
    /// The smallest reference speed accepted (the law needs `V_r > 0`).
    pub min_speed: f64,
}

impl KanayamaGains {
    /// `k_x`, `k_y`, `k_theta` and the disk's `k_rate`, with no integral action and
    /// `min_speed = 1e-6`.
    pub fn new(along: f64, cross: f64, heading: f64, rate: f64) -> Self {
        Self {
            along,
            cross,
            heading,
            rate,
            integral: 0.0,
            cross_integral: 0.0,
            min_speed: 1e-6,
        }
    }

    /// Sets [`integral`](Self::integral).
    #[must_use]
    pub fn with_integral(mut self, integral: f64) -> Self {
        self.integral = integral;
        self
    }

    /// Sets [`cross_integral`](Self::cross_integral).
    #[must_use]
    pub fn with_cross_integral(mut self, cross_integral: f64) -> Self {
        self.cross_integral = cross_integral;
        self
    }

    /// Checks that every gain is finite and > 0, naming the first that is not.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (setting, value) in [
            ("gains.along", self.along),
            ("gains.cross", self.cross),
            ("gains.heading", self.heading),
            ("gains.rate", self.rate),
            ("gains.min_speed", self.min_speed),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ControlError::InvalidSetting {
                    setting,
                    value,
                    requirement: "must be finite and > 0",
                });
            }
        }
        for (setting, value) in [
            ("gains.integral", self.integral),
            ("gains.cross_integral", self.cross_integral),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::InvalidSetting {
                    setting,
                    value,
                    requirement: "must be finite and >= 0",
                });
            }
        }
        Ok(())
    }
}

impl Default for KanayamaGains {
    /// `k_x = 2`, `k_y = 4`, `k_theta = 4`, `k_rate = 10`: at unit reference speed the
    /// heading / cross-track pair is critically damped (`s^2 + 4 s + 4`, double root at
    /// -2), the along-track error decays at 2/s, and the disk's rate loop is five times
    /// faster.
    fn default() -> Self {
        Self::new(2.0, 4.0, 4.0, 10.0)
    }
}

/// `(x_e, y_e, theta_e)`: the reference's offset and heading in the frame of the
/// measured `(x, gamma)` (see the module documentation).
///
/// ```
/// use chaplygin_control::geometric::frame_errors;
/// use chaplygin_geometry::Plane;
/// use nalgebra::Vector3;
/// use approx::assert_relative_eq;
/// // At the origin heading e1; the reference 1 ahead, 2 to the left, heading e2.
/// let (x_e, y_e, theta_e) = frame_errors(
///     &Plane::horizontal(),
///     &Vector3::zeros(),
///     &Vector3::x(),
///     &Vector3::new(1.0, 2.0, 0.0),
///     &Vector3::y(),
/// );
/// assert_relative_eq!(x_e, 1.0);
/// assert_relative_eq!(y_e, 2.0);
/// assert_relative_eq!(theta_e, std::f64::consts::FRAC_PI_2);
/// ```
pub fn frame_errors<S: Surface>(
    surface: &S,
    x: &Vector3<f64>,
    gamma: &Vector3<f64>,
    x_ref: &Vector3<f64>,
    gamma_ref: &Vector3<f64>,
) -> (f64, f64, f64) {
    let n = surface.normal(x);
    let sigma = n.cross(gamma);
    let d = x_ref - x;
    let transported = s2::parallel_transport(&surface.normal(x_ref), &n, gamma_ref);
    let theta = sigma.dot(&transported).atan2(gamma.dot(&transported));
    (gamma.dot(&d), sigma.dot(&d), theta)
}

/// The geometric tracker of a reference of the knife edge or the rolling disk.
#[derive(Debug, Clone)]
pub struct GeometricTracker<Sys, const N: usize, const M: usize> {
    reference: Reference<Sys, N, M>,
    gains: KanayamaGains,
    integral: AlongIntegral,
}

/// `(z, w) = int (x_e, y_e) dt`, and the time and `(x_e, y_e)` of the last call.
#[derive(Debug, Clone, Copy, Default)]
struct AlongIntegral {
    z: Vector2<f64>,
    last: Option<(f64, Vector2<f64>)>,
}

impl AlongIntegral {
    /// `(z, w)(t)` by the rectangle rule from the last call; restarts at 0 when `t` is
    /// not after the last call's time.
    fn advance(&mut self, t: f64, e: Vector2<f64>) -> Vector2<f64> {
        self.z = match self.last {
            Some((t_last, e_last)) if t > t_last => self.z + e_last * (t - t_last),
            _ => Vector2::zeros(),
        };
        self.last = Some((t, e));
        self.z
    }
}

impl<Sys, const N: usize, const M: usize> GeometricTracker<Sys, N, M> {
    /// The tracker of `reference` with `gains` (checked).
    pub fn new(
        reference: Reference<Sys, N, M>,
        gains: KanayamaGains,
    ) -> Result<Self, ControlError> {
        gains.validate()?;
        Ok(Self {
            reference,
            gains,
            integral: AlongIntegral::default(),
        })
    }

    /// The reference tracked.
    pub fn reference(&self) -> &Reference<Sys, N, M> {
        &self.reference
    }

    /// Kanayama's `(V, omega)` from the measured `(x, gamma)` and the reference's
    /// `(x_r, gamma_r, V_r, omega_r)`.
    #[allow(clippy::too_many_arguments)]
    fn law<S: Surface>(
        gains: &KanayamaGains,
        integral: &mut AlongIntegral,
        surface: &S,
        t: f64,
        measured: &SVector<f64, N>,
        q_ref: &SVector<f64, N>,
        speed: f64,
        turn_rate: f64,
    ) -> Result<(f64, f64), ControlError> {
        if let Some((index, value)) = measured.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::NonFiniteMeasurement {
                index,
                value: *value,
            });
        }
        if speed.is_nan() || speed < gains.min_speed {
            return Err(ControlError::ReferenceAtRest {
                speed,
                min_speed: gains.min_speed,
                t,
            });
        }
        let part = |q: &SVector<f64, N>, offset: usize| -> Vector3<f64> {
            q.fixed_rows::<3>(offset).into_owned()
        };
        let (x_e, y_e, theta_e) = frame_errors(
            surface,
            &part(measured, 0),
            &part(measured, 3),
            &part(q_ref, 0),
            &part(q_ref, 3),
        );
        let z = integral.advance(t, Vector2::new(x_e, y_e));
        let g = gains;
        Ok((
            speed * theta_e.cos() + g.along * x_e + g.integral * z.x,
            turn_rate
                + speed * (g.cross * y_e + g.heading * theta_e.sin() + g.cross_integral * z.y),
        ))
    }
}

impl<S: Surface + Clone> Controller<6, 2> for GeometricTracker<KnifeEdge<S>, 6, 2> {
    type Controls = KnifeEdgeControls;
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, 6>,
    ) -> Result<KnifeEdgeControls, ControlError> {
        let (q_ref, u_ref) = self.reference.at(t)?;
        let (speed, turn_rate) = Self::law(
            &self.gains,
            &mut self.integral,
            self.reference.system().surface(),
            t,
            measured,
            &q_ref,
            u_ref.x,
            u_ref.y,
        )?;
        Ok(KnifeEdgeControls { speed, turn_rate })
    }
}

impl<S: Surface + Clone> Controller<8, 2> for GeometricTracker<RollingDisk<S>, 8, 2> {
    type Controls = DiskControls;
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, 8>,
    ) -> Result<DiskControls, ControlError> {
        let (q_ref, u_ref) = self.reference.at(t)?;
        let disk = self.reference.system();
        let r = disk.radius();
        let reference = RollingDiskState::from_vector(&q_ref);
        let (speed, turn_rate) = Self::law(
            &self.gains,
            &mut self.integral,
            disk.surface(),
            t,
            measured,
            &q_ref,
            r * reference.roll_rate,
            reference.steer_rate,
        )?;
        let desired = Vector2::new(speed / r, turn_rate);
        let state = RollingDiskState::from_vector(measured);
        let rates = Vector2::new(state.roll_rate, state.steer_rate);
        let u = u_ref + (desired - rates) * self.gains.rate;
        Ok(DiskControls::from_vector(&u))
    }
}

impl<S: Surface + Clone> Controller<8, 2> for GeometricTracker<KnifeEdgeDynamic<S>, 8, 2> {
    type Controls = KnifeEdgeDynamicControls;
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, 8>,
    ) -> Result<KnifeEdgeDynamicControls, ControlError> {
        let (q_ref, u_ref) = self.reference.at(t)?;
        let reference = KnifeEdgeDynamic::<S>::rates(&q_ref);
        let (speed, turn_rate) = Self::law(
            &self.gains,
            &mut self.integral,
            self.reference.system().surface(),
            t,
            measured,
            &q_ref,
            reference.x,
            reference.y,
        )?;
        let desired = Vector2::new(speed, turn_rate);
        let u = u_ref + (desired - KnifeEdgeDynamic::<S>::rates(measured)) * self.gains.rate;
        Ok(KnifeEdgeDynamicControls::from_vector(&u))
    }
}
