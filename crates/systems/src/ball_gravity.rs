//! The homogeneous ball rolling under gravity on a surface: no slip, spin about the normal
//! free (the classical ball, not the rubber one), the contact force eliminated, with
//! optional control torques about tangent axes. Derivation in `docs/systems.md`, "The ball
//! under gravity".
//!
//! State `(x, R, Omega)`: the contact point, the attitude and the ball's angular velocity
//! (in space). With `k = I / (m r^2) = 2/5`, `s = Omega . n` the spin and `P = I - n n^T`:
//!
//! - `cdot = r Omega x n` (no slip; `c = x + r n` the centre) and `xdot = (I + r N)^-1 cdot`
//!   on `T_x M`;
//! - `Rdot = S(Omega) R`;
//! - `(1 + k) Omegadot = s N xdot + (n x g) / r + P tau / (m r^2)`.

use crate::SystemKind;
use crate::error::SystemError;
use crate::parts::{positive_radius, put3, put9, vec3};
use crate::rolling_sphere::{RollingSphere, RollingSphereAttitude, RollingSphereAttitudeState};
use crate::traits::{ConfigurationManifold, ControlAffine, Fields, Residuals};
use chaplygin_geometry::vector::hat;
use chaplygin_geometry::{Real, Surface};
use nalgebra::{Matrix3, SVector, Vector3};

/// `I / (m r^2)` of a homogeneous ball.
pub const HOMOGENEOUS_INERTIA_RATIO: f64 = 0.4;

/// The gravity of a request that gives none: `9.81` along `-e3`.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Ambient layout: `x` (0..3), `R` column-major (3..12), `Omega` (12..15).
const OMEGA: usize = 12;

/// A state of [`BallGravity`]: contact point, attitude, angular velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallGravityState {
    /// The contact point `x`.
    pub x: Vector3<f64>,
    /// The attitude `R`.
    pub attitude: Matrix3<f64>,
    /// The angular velocity `Omega` in space.
    pub angular_velocity: Vector3<f64>,
}

impl BallGravityState {
    /// Packs the state into `q in R^15`.
    pub fn to_vector(&self) -> SVector<f64, 15> {
        let mut q = SVector::zeros();
        put3(&mut q, 0, &self.x);
        put9(&mut q, 3, &self.attitude);
        put3(&mut q, OMEGA, &self.angular_velocity);
        q
    }

    /// Unpacks `q`.
    pub fn from_vector(q: &SVector<f64, 15>) -> Self {
        let pose = RollingSphereAttitudeState::from_vector(&q.fixed_rows::<12>(0).into_owned());
        Self {
            x: pose.x,
            attitude: pose.attitude,
            angular_velocity: vec3(q, OMEGA),
        }
    }
}

/// The homogeneous ball of radius `r` and mass `m` rolling under the gravity `g` on `M`
/// (on the side of the normal `n`), controls the world-frame torque `tau` whose tangent
/// part `P tau` acts (three controls, as the tangent axes `(I - n n^T) e_k` of
/// [`RollingSphereAttitude`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BallGravity<M> {
    pose: RollingSphereAttitude<M>,
    mass: f64,
    gravity: Vector3<f64>,
}

impl<M: Surface> BallGravity<M> {
    /// The ball of `radius` and `mass` (finite, > 0) under `gravity` (finite) on `surface`.
    pub fn new(
        surface: M,
        radius: f64,
        mass: f64,
        gravity: Vector3<f64>,
    ) -> Result<Self, SystemError> {
        if let Some(bad) = gravity.iter().find(|g| !g.is_finite()) {
            return Err(SystemError::InvalidParameter {
                parameter: "gravity",
                value: *bad,
                requirement: "must be finite",
            });
        }
        Ok(Self {
            pose: RollingSphereAttitude::new(surface, radius)?,
            mass: positive_radius("mass", mass)?,
            gravity,
        })
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        self.pose.surface()
    }

    /// The ball radius `r`.
    pub fn radius(&self) -> f64 {
        self.pose.radius()
    }

    /// The mass `m`.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The gravity `g`.
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }

    fn rolling(&self) -> &RollingSphere<M> {
        self.pose.rolling()
    }

    /// The state with contact point `x`, attitude `R`, contact velocity `xdot` (tangent)
    /// and spin `s` about the normal: `Omega = S(n) (I + r N) xdot / r + s n`.
    pub fn state(
        &self,
        x: Vector3<f64>,
        attitude: Matrix3<f64>,
        velocity: &Vector3<f64>,
        spin: f64,
    ) -> BallGravityState {
        let n = self.surface().normal(&x);
        BallGravityState {
            x,
            attitude,
            angular_velocity: self.rolling().angular_velocity(&x, velocity) + n * spin,
        }
    }

    /// The contact velocity `xdot = (I + r N)^-1 (r Omega x n)` at `x`.
    pub fn contact_velocity<S: Real>(&self, x: &Vector3<S>, omega: &Vector3<S>) -> Vector3<S> {
        let (n, big_n) = self.surface().normal_and_jacobian(x);
        contact_velocity(&n, &big_n, S::from_f64(self.radius()), omega)
    }

    /// The spin `Omega . n` about the normal.
    pub fn spin(&self, q: &SVector<f64, 15>) -> f64 {
        let s = BallGravityState::from_vector(q);
        s.angular_velocity.dot(&self.surface().normal(&s.x))
    }

    /// The energy `m |cdot|^2 / 2 + I |Omega|^2 / 2 - m g . c`, `c = x + r n`,
    /// `cdot = r Omega x n` (conserved without torques).
    pub fn energy(&self, q: &SVector<f64, 15>) -> f64 {
        let s = BallGravityState::from_vector(q);
        let (r, m) = (self.radius(), self.mass);
        let n = self.surface().normal(&s.x);
        let c = s.x + n * r;
        let cdot = s.angular_velocity.cross(&n) * r;
        0.5 * m * cdot.norm_squared()
            + 0.5 * HOMOGENEOUS_INERTIA_RATIO * m * r * r * s.angular_velocity.norm_squared()
            - m * self.gravity.dot(&c)
    }
}

/// `xdot` solving `(I + r N P) xdot = r Omega x n` (`P = I - n n^T`): the map fixes `n`
/// and maps `T_x M` to itself, so the solution is tangent; solved by the adjugate
/// (`A^-1 b = (b x c, c x a, a x b)^T rhs / det A` for the columns `a, b, c`).
fn contact_velocity<S: Real>(
    n: &Vector3<S>,
    big_n: &Matrix3<S>,
    r: S,
    omega: &Vector3<S>,
) -> Vector3<S> {
    let projector = Matrix3::identity() - n * n.transpose();
    let a = Matrix3::identity() + big_n * projector * r.clone();
    let rhs = omega.cross(n) * r;
    let (c0, c1, c2) = (
        a.column(0).into_owned(),
        a.column(1).into_owned(),
        a.column(2).into_owned(),
    );
    let (r0, r1, r2) = (c1.cross(&c2), c2.cross(&c0), c0.cross(&c1));
    let det = c0.dot(&r0);
    Vector3::new(r0.dot(&rhs), r1.dot(&rhs), r2.dot(&rhs)) / det
}

impl<M: Surface> ControlAffine<15, 3> for BallGravity<M> {
    fn has_drift(&self) -> bool {
        true
    }
    fn control_names(&self) -> [&'static str; 3] {
        SystemKind::BALL_GRAVITY_CONTROLS
    }
    fn state_names(&self) -> [&'static str; 15] {
        let mut names = self
            .pose
            .state_names()
            .into_iter()
            .chain(["Omega1", "Omega2", "Omega3"]);
        std::array::from_fn(|_| names.next().unwrap_or_default())
    }
    /// `f = (xdot, S(Omega) R, (s N xdot + (n x g) / r) / (1 + k))`,
    /// `g_k = (0, 0, (I - n n^T) e_k / (m r^2 (1 + k)))`.
    fn fields<S: Real>(&self, q: &SVector<S, 15>) -> Fields<S, 15, 3> {
        let x = vec3(q, 0);
        let attitude = Matrix3::from_column_slice(q.fixed_rows::<9>(3).as_slice());
        let omega = vec3(q, OMEGA);
        let (n, big_n) = self.surface().normal_and_jacobian(&x);
        let r = S::from_f64(self.radius());
        let scale = S::one() + S::from_f64(HOMOGENEOUS_INERTIA_RATIO);
        let xdot = contact_velocity(&n, &big_n, r.clone(), &omega);
        let spin = omega.dot(&n);
        let g = self.gravity.map(S::from_f64);
        let omegadot = (&big_n * &xdot * spin + n.cross(&g) / r.clone()) / scale.clone();
        let mut drift = SVector::zeros();
        put3(&mut drift, 0, &xdot);
        put9(&mut drift, 3, &(hat(&omega) * attitude));
        put3(&mut drift, OMEGA, &omegadot);
        let torque_scale = S::from_f64(self.mass) * r.clone() * r * scale;
        let controls = std::array::from_fn(|k| {
            let e = Vector3::from_fn(|i, _| if i == k { S::one() } else { S::zero() });
            let axis = &e - &n * n.dot(&e);
            let mut g = SVector::zeros();
            put3(&mut g, OMEGA, &(axis / torque_scale.clone()));
            g
        });
        Fields { drift, controls }
    }
}

impl<M: Surface> ConfigurationManifold<15> for BallGravity<M> {
    /// `dim Q = 8`: `M` (2), `SO(3)` (3) and the angular velocity (3).
    fn dimension(&self) -> usize {
        8
    }
    fn residuals(&self, q: &SVector<f64, 15>) -> Residuals {
        self.pose.residuals(&q.fixed_rows::<12>(0).into_owned())
    }
    fn constraints<S: Real>(&self, q: &SVector<S, 15>) -> Vec<S> {
        self.pose.constraints(&q.fixed_rows::<12>(0).into_owned())
    }
    /// `x` onto `M` and `R` to the nearest rotation; `Omega` is kept.
    fn project(&self, q: &SVector<f64, 15>) -> Result<SVector<f64, 15>, SystemError> {
        let pose = self.pose.project(&q.fixed_rows::<12>(0).into_owned())?;
        let mut p = *q;
        p.fixed_rows_mut::<12>(0).copy_from(&pose);
        Ok(p)
    }
}
