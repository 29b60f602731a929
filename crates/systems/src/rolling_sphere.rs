//! The rolling sphere (Chapter 5): contact point `x in M`, attitude `R in SO(3)`, and the
//! transported tangent frame `(gamma, sigma)` the controls are expressed in, rolling
//! without slip or twist on any surface.
//!
//! The chapter states the ball's angular velocity only for the plane (5.9) and the
//! sphere (5.18). On any surface, with the ball centre `c = x + r_s n(x)`, no slip
//! (`cdot + Omega x (x - c) = 0`) and no twist (`Omega . n = 0`) give
//! `Omega = S(n) (I + r_s N) xdot / r_s` (derivation in `docs/systems.md`).

use crate::SystemKind;
use crate::error::SystemError;
use crate::parts::{
    mat3, nearest_rotation, positive_radius, project_contact, project_direction, put3, put9,
    rotation_residual, vec3,
};
use crate::traits::{ConfigurationManifold, ControlAffine, ExactFlow, Fields, Residuals};
use chaplygin_geometry::surface::relative_distance;
use chaplygin_geometry::vector::hat;
use chaplygin_geometry::{AnySurface, Plane, Real, Sphere, Surface, s2, so3};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

mod attitude;

pub use attitude::{RollingSphereAttitude, RollingSphereAttitudeState};

/// Ambient layout of a rolling-sphere state: `x` (3), `R` column-major (9), `gamma` (3),
/// `sigma` (3). Other crates go through [`RollingSphereState`], [`split`] and [`join`].
const X: usize = 0;
const ATTITUDE: usize = 3;
const GAMMA: usize = 12;
const SIGMA: usize = 15;

/// The rolling-sphere state `q in R^18` as a point of `R^9 x SO(3)`, the form a Lie-group
/// integrator steps: the Euclidean part `z = (x, gamma, sigma)` and the attitude `R`.
/// Inverse of [`join`].
pub fn split(q: &SVector<f64, 18>) -> (SVector<f64, 9>, Matrix3<f64>) {
    let s = RollingSphereState::from_vector(q);
    let mut z = SVector::zeros();
    put3(&mut z, 0, &s.x);
    put3(&mut z, 3, &s.gamma);
    put3(&mut z, 6, &s.sigma);
    (z, s.attitude)
}

/// The rolling-sphere state with Euclidean part `z = (x, gamma, sigma)` and attitude `R`.
/// Inverse of [`split`].
pub fn join(z: &SVector<f64, 9>, attitude: &Matrix3<f64>) -> SVector<f64, 18> {
    RollingSphereState {
        x: vec3(z, 0),
        attitude: *attitude,
        gamma: vec3(z, 3),
        sigma: vec3(z, 6),
    }
    .to_vector()
}

/// A rolling-sphere state: contact point, attitude and the tangent frame `(gamma, sigma)`
/// with `n = gamma x sigma` in which the controls `(omega1, omega2)` of (5.1) act.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingSphereState {
    /// The contact point `x`.
    pub x: Vector3<f64>,
    /// The attitude `R` (columns: the body axes `b1, b2, b3` in the inertial frame).
    pub attitude: Matrix3<f64>,
    /// The first frame vector `gamma`.
    pub gamma: Vector3<f64>,
    /// The second frame vector `sigma = n x gamma`.
    pub sigma: Vector3<f64>,
}

impl RollingSphereState {
    /// A state with the default tangent frame at `x` (see [`default_frame`]).
    pub fn with_default_frame<M: Surface>(
        surface: &M,
        x: Vector3<f64>,
        attitude: Matrix3<f64>,
    ) -> Self {
        let (gamma, sigma) = default_frame(&surface.normal(&x));
        Self {
            x,
            attitude,
            gamma,
            sigma,
        }
    }

    /// Packs the state into `q in R^18`.
    pub fn to_vector(&self) -> SVector<f64, 18> {
        let mut q = SVector::zeros();
        put3(&mut q, X, &self.x);
        put9(&mut q, ATTITUDE, &self.attitude);
        put3(&mut q, GAMMA, &self.gamma);
        put3(&mut q, SIGMA, &self.sigma);
        q
    }

    /// Unpacks `q`.
    pub fn from_vector(q: &SVector<f64, 18>) -> Self {
        Self {
            x: vec3(q, X),
            attitude: mat3(q, ATTITUDE),
            gamma: vec3(q, GAMMA),
            sigma: vec3(q, SIGMA),
        }
    }
}

/// The tangent frame `(gamma, sigma)` at a point with unit normal `n`, `n = gamma x sigma`,
/// chosen by the one rule [`s2::any_perpendicular`](chaplygin_geometry::s2::any_perpendicular)
/// (`n x e_k` normalised, `e_k` the standard basis vector least aligned with `n`):
/// `sigma = any_perpendicular(n)` and `gamma = sigma x n`, which is the tangent projection
/// of `e_k` normalised. Total and deterministic: every unit `n` has a frame.
pub fn default_frame(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let sigma = s2::any_perpendicular(n);
    (sigma.cross(n), sigma)
}

/// The sphere of radius `r_s` rolling on `M`, (5.1)-(5.4) with
/// `Omega = S(n) (I + r_s N) xdot / r_s`. Controls `(omega1, omega2)`: the reduced
/// rolling rates about `gamma` and `sigma`, so that `xdot = r_s (omega2 gamma - omega1 sigma)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RollingSphere<M> {
    surface: M,
    radius: f64,
}

impl<M: Surface> RollingSphere<M> {
    /// The ball of `radius` (finite, > 0) on `surface`.
    pub fn new(surface: M, radius: f64) -> Result<Self, SystemError> {
        Ok(Self {
            surface,
            radius: positive_radius("ball_radius", radius)?,
        })
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        &self.surface
    }

    /// The ball radius `r_s`.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The ball's angular velocity `Omega = S(n) (I + r_s N) xdot / r_s` for a contact
    /// velocity `xdot` at `x`.
    pub fn angular_velocity<S: Real>(&self, x: &Vector3<S>, xdot: &Vector3<S>) -> Vector3<S> {
        let (n, big_n) = self.surface.normal_and_jacobian(x);
        angular_velocity(&n, &big_n, S::from_f64(self.radius), xdot)
    }

    /// The equations on `R^9 x SO(3)` (see [`split`]) under controls `u`: `(zdot, Omega)`
    /// with `zdot` the Euclidean part of [`velocity`](ControlAffine::velocity) and
    /// `Rdot = S(Omega) R`, `Omega` from [`angular_velocity`](Self::angular_velocity).
    pub fn group_velocity(
        &self,
        z: &SVector<f64, 9>,
        attitude: &Matrix3<f64>,
        u: &Vector2<f64>,
    ) -> (SVector<f64, 9>, Vector3<f64>) {
        let q = join(z, attitude);
        let qdot = self.velocity(&q, u);
        let omega = self.angular_velocity(&vec3(&q, X), &vec3(&qdot, X));
        (split(&qdot).0, omega)
    }

    /// The field of one control: contact velocity `xdot`, then (5.2)-(5.4).
    fn field<S: Real>(
        &self,
        n: &Vector3<S>,
        big_n: &Matrix3<S>,
        r: &Matrix3<S>,
        frame: (&Vector3<S>, &Vector3<S>),
        xdot: &Vector3<S>,
    ) -> SVector<S, 18> {
        let omega = angular_velocity(n, big_n, S::from_f64(self.radius), xdot);
        let n_xdot = big_n * xdot;
        let mut g = SVector::zeros();
        put3(&mut g, X, xdot);
        put9(&mut g, ATTITUDE, &(hat(&omega) * r));
        put3(&mut g, GAMMA, &(n * -frame.0.dot(&n_xdot)));
        put3(&mut g, SIGMA, &(n * -frame.1.dot(&n_xdot)));
        g
    }
}

fn angular_velocity<S: Real>(
    n: &Vector3<S>,
    big_n: &Matrix3<S>,
    r_s: S,
    xdot: &Vector3<S>,
) -> Vector3<S> {
    let w = xdot + big_n * xdot * r_s.clone();
    n.cross(&w) / r_s
}

impl<M: Surface> ControlAffine<18, 2> for RollingSphere<M> {
    fn has_drift(&self) -> bool {
        false
    }
    fn control_names(&self) -> [&'static str; 2] {
        SystemKind::ROLLING_SPHERE_CONTROLS
    }
    fn state_names(&self) -> [&'static str; 18] {
        [
            "x1", "x2", "x3", "R11", "R21", "R31", "R12", "R22", "R32", "R13", "R23", "R33",
            "gamma1", "gamma2", "gamma3", "sigma1", "sigma2", "sigma3",
        ]
    }
    /// `g1`: `xdot = -r_s sigma`; `g2`: `xdot = r_s gamma`; each with `Rdot = S(Omega) R`
    /// and the no-twist transport (5.3)-(5.4) of the frame.
    fn fields<S: Real>(&self, q: &SVector<S, 18>) -> Fields<S, 18, 2> {
        let x = vec3(q, X);
        let r = mat3(q, ATTITUDE);
        let (gamma, sigma) = (vec3(q, GAMMA), vec3(q, SIGMA));
        let (n, big_n) = self.surface.normal_and_jacobian(&x);
        let r_s = S::from_f64(self.radius);
        let g1 = self.field(&n, &big_n, &r, (&gamma, &sigma), &(&sigma * -r_s.clone()));
        let g2 = self.field(&n, &big_n, &r, (&gamma, &sigma), &(&gamma * r_s));
        Fields {
            drift: SVector::zeros(),
            controls: [g1, g2],
        }
    }
}

impl<M: Surface> ConfigurationManifold<18> for RollingSphere<M> {
    /// `dim Q = 6`: `M` (2), `SO(3)` (3) and the angle of the frame in `T_x M` (1).
    fn dimension(&self) -> usize {
        6
    }
    fn residuals(&self, q: &SVector<f64, 18>) -> Residuals {
        let s = RollingSphereState::from_vector(q);
        let n = self.surface.normal(&s.x);
        Residuals {
            surface: self.surface.phi(&s.x).abs(),
            surface_distance: relative_distance(&self.surface, &s.x),
            unit: Some(
                (s.gamma.norm() - 1.0)
                    .abs()
                    .max((s.sigma.norm() - 1.0).abs()),
            ),
            tangent: Some(n.dot(&s.gamma).abs().max(n.dot(&s.sigma).abs())),
            // Orthogonal and right-handed: gamma x sigma = n.
            frame: Some(
                s.gamma
                    .dot(&s.sigma)
                    .abs()
                    .max((s.gamma.cross(&s.sigma) - n).norm()),
            ),
            rotation: Some(rotation_residual(&s.attitude)),
        }
    }
    fn constraints<S: Real>(&self, q: &SVector<S, 18>) -> Vec<S> {
        let x = vec3(q, X);
        let r = mat3(q, ATTITUDE);
        let (gamma, sigma) = (vec3(q, GAMMA), vec3(q, SIGMA));
        let g = self.surface.gradient(&x);
        let rtr = r.transpose() * &r;
        let mut c = vec![self.surface.phi(&x)];
        // The upper triangle of R^T R - I, row by row.
        for i in 0..3 {
            for (j, e) in rtr.row(i).iter().enumerate().skip(i) {
                let delta = if i == j { S::one() } else { S::zero() };
                c.push(e.clone() - delta);
            }
        }
        c.extend([
            gamma.dot(&gamma) - S::one(),
            sigma.dot(&sigma) - S::one(),
            gamma.dot(&sigma),
            g.dot(&gamma),
            g.dot(&sigma),
        ]);
        c
    }
    /// `x` onto `M`; `gamma` onto `T_x M`, normalised; `sigma = n x gamma`; `R` to the
    /// nearest rotation.
    fn project(&self, q: &SVector<f64, 18>) -> Result<SVector<f64, 18>, SystemError> {
        let s = RollingSphereState::from_vector(q);
        let x = project_contact(&self.surface, &s.x)?;
        let n = self.surface.normal(&x);
        let gamma = project_direction("gamma", &n, &s.gamma)?;
        Ok(RollingSphereState {
            x,
            attitude: nearest_rotation(&s.attitude)?,
            gamma,
            sigma: n.cross(&gamma),
        }
        .to_vector())
    }
}

impl ExactFlow<18, 2> for RollingSphere<Plane> {
    /// Constant `(omega1, omega2)` on a plane: the frame is fixed, `x` moves on a line
    /// and `Omega = omega1 gamma + omega2 sigma` is constant, so `R(t) = exp(t Omega) R0`.
    fn exact_flow(
        &self,
        q: &SVector<f64, 18>,
        u: &Vector2<f64>,
        t: f64,
    ) -> Option<SVector<f64, 18>> {
        let s = RollingSphereState::from_vector(q);
        let omega = s.gamma * u[0] + s.sigma * u[1];
        let xdot = (s.gamma * u[1] - s.sigma * u[0]) * self.radius;
        Some(
            RollingSphereState {
                x: s.x + xdot * t,
                attitude: so3::exp(&(omega * t)) * s.attitude,
                ..s
            }
            .to_vector(),
        )
    }
}

impl ExactFlow<18, 2> for RollingSphere<Sphere> {
    /// Constant `(omega1, omega2)` on a sphere of radius `R_s`: with the reduced rate
    /// vector `w = omega1 gamma + omega2 sigma` (constant in space), the contact point and
    /// the frame turn about `w` at rate `r_s / R_s` and the ball at `1 + r_s / R_s` (5.18).
    fn exact_flow(
        &self,
        q: &SVector<f64, 18>,
        u: &Vector2<f64>,
        t: f64,
    ) -> Option<SVector<f64, 18>> {
        let s = RollingSphereState::from_vector(q);
        let w = s.gamma * u[0] + s.sigma * u[1];
        let ratio = self.radius / self.surface.radius();
        let turn = so3::exp(&(w * (ratio * t)));
        let c = self.surface.center();
        Some(
            RollingSphereState {
                x: c + turn * (s.x - c),
                attitude: so3::exp(&(w * ((1.0 + ratio) * t))) * s.attitude,
                gamma: turn * s.gamma,
                sigma: turn * s.sigma,
            }
            .to_vector(),
        )
    }
}

/// The closed form of the surface inside: the plane's and the sphere's, none elsewhere.
impl ExactFlow<18, 2> for RollingSphere<AnySurface> {
    fn exact_flow(
        &self,
        q: &SVector<f64, 18>,
        u: &Vector2<f64>,
        t: f64,
    ) -> Option<SVector<f64, 18>> {
        match &self.surface {
            AnySurface::Plane(plane) => RollingSphere {
                surface: plane.clone(),
                radius: self.radius,
            }
            .exact_flow(q, u, t),
            AnySurface::Sphere(sphere) => RollingSphere {
                surface: sphere.clone(),
                radius: self.radius,
            }
            .exact_flow(q, u, t),
            _ => None,
        }
    }
}
