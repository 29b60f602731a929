//! A smooth time-varying stabiliser of the knife edge on the plane, the classical
//! baseline of point stabilisation (docs/control.md, "Smooth time-varying
//! stabilisation").
//!
//! In the goal's frame (origin at the goal's contact point, `e_1` its heading,
//! `e_2 = n x e_1`), with the contact point `(x, y)` and the heading angle `theta`, the
//! knife edge (3.1)-(3.2) on the plane is the unicycle `xdot = V cos theta`,
//! `ydot = V sin theta`, `thetadot = omega`. The coordinates
//!
//! `z_1 = theta`, `z_2 = x cos theta + y sin theta`, `z_3 = x sin theta - y cos theta`
//!
//! and the inputs `u_1 = omega`, `u_2 = V - z_3 omega` turn it into the chained form
//! `z_1' = u_1`, `z_2' = u_2`, `z_3' = z_2 u_1`. The law of Teel, Murray and Walsh
//! ("Non-holonomic control systems: from steering to stabilization with sinusoids",
//! Int. J. Control 62, 1995), of the family of Pomet and Samson, is
//!
//! `u_1 = -k z_1 + z_3 cos(w t)`,  `u_2 = -k z_2 + z_3^2 sin(w t)`.
//!
//! It is smooth in the state and periodic in time, and it stabilises the goal. No
//! continuous time-invariant feedback can (Brockett's condition fails). Its convergence
//! is not exponential: averaging over a period gives `z_3' = -z_3^3 / 4` at `k = w = 1`,
//! so `z_3(t)^2 ~ 1 / (1 / z_3(0)^2 + t / 2)` (docs/control.md derives it).

use crate::closed_loop::Controller;
use crate::error::ControlError;
use chaplygin_geometry::{AnySurface, Surface};
use chaplygin_planners::KnifeEdgeControls;
use chaplygin_systems::KnifeEdge;
use nalgebra::{SVector, Vector3};

/// The time-varying stabiliser of the knife edge on the plane to a goal (see the module
/// documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct TimeVaryingStabiliser {
    origin: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    gain: f64,
    frequency: f64,
}

impl TimeVaryingStabiliser {
    /// The stabiliser of `model` to the goal `goal = (x, gamma)` with gain `k` and
    /// frequency `w` (both finite and `> 0`; the derivation takes `k = w = 1`).
    ///
    /// Errors: [`ControlError::InvalidSetting`] for a bad gain or frequency, or a surface
    /// that is not a plane (`value`: NaN); the goal's projection error.
    pub fn new(
        model: &KnifeEdge<AnySurface>,
        goal: &SVector<f64, 6>,
        gain: f64,
        frequency: f64,
    ) -> Result<Self, ControlError> {
        for (setting, value) in [("gain", gain), ("frequency", frequency)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ControlError::InvalidSetting {
                    setting,
                    value,
                    requirement: "must be finite and > 0",
                });
            }
        }
        if !matches!(model.surface(), AnySurface::Plane(_)) {
            return Err(ControlError::InvalidSetting {
                setting: "surface",
                value: f64::NAN,
                requirement: "the time-varying stabiliser is derived on the plane only",
            });
        }
        let goal = chaplygin_systems::ConfigurationManifold::project(model, goal)?;
        let origin: Vector3<f64> = goal.fixed_rows::<3>(0).into_owned();
        let e1: Vector3<f64> = goal.fixed_rows::<3>(3).into_owned();
        let e2 = model.surface().normal(&origin).cross(&e1);
        Ok(Self {
            origin,
            e1,
            e2,
            gain,
            frequency,
        })
    }

    /// The chained-form coordinates `(z_1, z_2, z_3)` of a state (see the module
    /// documentation).
    pub fn chained(&self, q: &SVector<f64, 6>) -> Vector3<f64> {
        let d = q.fixed_rows::<3>(0) - self.origin;
        let gamma = q.fixed_rows::<3>(3);
        let (x, y) = (d.dot(&self.e1), d.dot(&self.e2));
        let theta = gamma.dot(&self.e2).atan2(gamma.dot(&self.e1));
        let (s, c) = theta.sin_cos();
        Vector3::new(theta, x * c + y * s, x * s - y * c)
    }
}

impl Controller<6, 2> for TimeVaryingStabiliser {
    type Controls = KnifeEdgeControls;
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, 6>,
    ) -> Result<KnifeEdgeControls, ControlError> {
        if let Some((index, value)) = measured.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::NonFiniteMeasurement {
                index,
                value: *value,
            });
        }
        let z = self.chained(measured);
        let (s, c) = (self.frequency * t).sin_cos();
        let u1 = -self.gain * z.x + z.z * c;
        let u2 = -self.gain * z.y + z.z * z.z * s;
        Ok(KnifeEdgeControls {
            speed: u2 + z.z * u1,
            turn_rate: u1,
        })
    }
}
