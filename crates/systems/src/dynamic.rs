//! Dynamic extensions: a driftless system `qdot = sum_i g_i(q) v_i` whose velocities `v`
//! become states and whose accelerations `u = vdot` become the controls,
//! `(q, v)' = (sum_i v_i g_i(q), 0) + sum_i u_i e_{N+i}`, as (4.4)-(4.7) does for the disk.
//!
//! [`DynamicExtension`] is written once over the kinematic system: its drift is the
//! kinematic system's own [`fields`](ControlAffine::fields) weighted by the rates, its
//! configuration manifold is the kinematic `Q` times `R^M`, and where the kinematic system
//! has a closed-form flow, so does the extension whenever the rates keep their direction
//! over the segment. The two built-in extensions:
//!
//! - [`KnifeEdgeDynamic`]: state `(x, gamma, V, omega)`, controls `(a, alpha)`, drift
//!   `V g1 + omega g2` from [`KnifeEdge`];
//! - [`RollingSphereDynamic`]: state `(x, R, gamma, sigma, omega1, omega2)`, controls the
//!   angular accelerations `(alpha1, alpha2)` of the rolling axis in the transported frame,
//!   drift `omega1 g1 + omega2 g2` from [`RollingSphere`].

use crate::SystemKind;
use crate::error::SystemError;
use crate::knife_edge::{KnifeEdge, KnifeEdgeState};
use crate::rolling_sphere::{RollingSphere, RollingSphereState};
use crate::traits::{ConfigurationManifold, ControlAffine, ExactFlow, Fields, Residuals};
use chaplygin_geometry::{Plane, Real, Surface};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

/// The dynamic extension of the driftless system `Sys` on `R^N` with `M` controls, on
/// `R^NM`, `NM = N + M` (checked when the type is used).
///
/// ```
/// use approx::assert_relative_eq;
/// use chaplygin_geometry::Sphere;
/// use chaplygin_systems::{ControlAffine, KnifeEdge, KnifeEdgeDynamic, KnifeEdgeDynamicState};
/// use nalgebra::{Vector2, Vector3};
/// let sphere = Sphere::new(Vector3::zeros(), 2.0).unwrap();
/// let dynamic = KnifeEdgeDynamic::new(sphere.clone());
/// let s = KnifeEdgeDynamicState {
///     x: Vector3::new(2.0, 0.0, 0.0),
///     heading: Vector3::y(),
///     speed: 0.7,
///     turn_rate: -0.2,
/// };
/// let zdot = dynamic.velocity(&s.to_vector(), &Vector2::new(1.0, 3.0));
/// // The configuration moves as the kinematic knife edge at (V, omega); the rates by u.
/// let qdot = KnifeEdge::new(sphere).velocity(&s.kinematic(), &Vector2::new(0.7, -0.2));
/// assert_relative_eq!(zdot.fixed_rows::<6>(0).into_owned(), qdot);
/// assert_relative_eq!(zdot.fixed_rows::<2>(6).into_owned(), Vector2::new(1.0, 3.0));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicExtension<Sys, const N: usize, const M: usize, const NM: usize> {
    kinematic: Sys,
    control_names: [&'static str; M],
}

/// The knife edge with dynamic extension on `M`: `(x, gamma)' = V g1 + omega g2`,
/// `V' = a`, `omega' = alpha`.
pub type KnifeEdgeDynamic<M> = DynamicExtension<KnifeEdge<M>, 6, 2, 8>;

/// The rolling sphere with dynamic extension on `M`:
/// `(x, R, gamma, sigma)' = omega1 g1 + omega2 g2`, `omega1' = alpha1`, `omega2' = alpha2`.
pub type RollingSphereDynamic<M> = DynamicExtension<RollingSphere<M>, 18, 2, 20>;

impl<Sys, const N: usize, const M: usize, const NM: usize> DynamicExtension<Sys, N, M, NM> {
    const LAYOUT: () = assert!(
        NM == N + M,
        "a dynamic extension of R^N with M controls lives on R^(N+M)"
    );

    /// The kinematic system `(x, ...)' = sum_i v_i g_i` whose rates `v` are states here.
    pub fn kinematic(&self) -> &Sys {
        &self.kinematic
    }

    /// The configuration part `q` of an extended state `(q, v)`.
    pub fn configuration<S: Real>(z: &SVector<S, NM>) -> SVector<S, N> {
        let () = Self::LAYOUT;
        z.fixed_rows::<N>(0).into_owned()
    }

    /// The rates `v` of an extended state `(q, v)`.
    pub fn rates<S: Real>(z: &SVector<S, NM>) -> SVector<S, M> {
        let () = Self::LAYOUT;
        z.fixed_rows::<M>(N).into_owned()
    }

    /// The extended state `(q, v)`.
    pub fn join<S: Real>(q: &SVector<S, N>, v: &SVector<S, M>) -> SVector<S, NM> {
        let () = Self::LAYOUT;
        let mut z = SVector::<S, NM>::zeros();
        z.fixed_rows_mut::<N>(0).copy_from(q);
        z.fixed_rows_mut::<M>(N).copy_from(v);
        z
    }
}

impl<M: Surface> KnifeEdgeDynamic<M> {
    /// The knife edge with dynamic extension on `surface`.
    pub fn new(surface: M) -> Self {
        Self {
            kinematic: KnifeEdge::new(surface),
            control_names: SystemKind::KNIFE_EDGE_DYNAMIC_CONTROLS,
        }
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        self.kinematic.surface()
    }
}

impl<M: Surface> RollingSphereDynamic<M> {
    /// The ball of `radius` (finite, > 0) with dynamic extension on `surface`.
    pub fn new(surface: M, radius: f64) -> Result<Self, SystemError> {
        Ok(Self {
            kinematic: RollingSphere::new(surface, radius)?,
            control_names: SystemKind::ROLLING_SPHERE_DYNAMIC_CONTROLS,
        })
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        self.kinematic.surface()
    }

    /// The ball radius `r_s`.
    pub fn radius(&self) -> f64 {
        self.kinematic.radius()
    }
}

impl<Sys, const N: usize, const M: usize, const NM: usize> ControlAffine<NM, M>
    for DynamicExtension<Sys, N, M, NM>
where
    Sys: ControlAffine<N, M>,
{
    fn has_drift(&self) -> bool {
        true
    }
    fn control_names(&self) -> [&'static str; M] {
        self.control_names
    }
    /// The kinematic state names, then the kinematic control names (the rates).
    fn state_names(&self) -> [&'static str; NM] {
        let mut names = self
            .kinematic
            .state_names()
            .into_iter()
            .chain(self.kinematic.control_names());
        std::array::from_fn(|_| names.next().unwrap_or_default())
    }
    /// `f(q, v) = (f_0(q) + sum_i v_i g_i(q), 0)`, `g_i = e_{N+i}`.
    fn fields<S: Real>(&self, z: &SVector<S, NM>) -> Fields<S, NM, M> {
        let kinematic = self.kinematic.fields(&Self::configuration(z));
        let motion = kinematic
            .controls
            .iter()
            .zip(Self::rates(z).iter())
            .fold(kinematic.drift, |acc, (g, v)| acc + g * v.clone());
        let drift = Self::join(&motion, &SVector::zeros());
        let controls = std::array::from_fn(|i| {
            SVector::from_fn(|k, _| if k == N + i { S::one() } else { S::zero() })
        });
        Fields { drift, controls }
    }
}

impl<Sys, const N: usize, const M: usize, const NM: usize> ConfigurationManifold<NM>
    for DynamicExtension<Sys, N, M, NM>
where
    Sys: ConfigurationManifold<N>,
{
    /// `dim Q_kinematic + M`: the rates are free.
    fn dimension(&self) -> usize {
        self.kinematic.dimension() + M
    }
    fn residuals(&self, z: &SVector<f64, NM>) -> Residuals {
        self.kinematic.residuals(&Self::configuration(z))
    }
    fn constraints<S: Real>(&self, z: &SVector<S, NM>) -> Vec<S> {
        self.kinematic.constraints(&Self::configuration(z))
    }
    /// The kinematic projection of `q`; the rates are kept.
    fn project(&self, z: &SVector<f64, NM>) -> Result<SVector<f64, NM>, SystemError> {
        let q = self.kinematic.project(&Self::configuration(z))?;
        Ok(Self::join(&q, &Self::rates(z)))
    }
}

/// `int_0^t v(s) ds = v0 t + u t^2 / 2` when the rates `v(s) = v0 + u s` keep one
/// direction (`v0` and `u` parallel, to rounding), else `None`.
fn integrated_rates<const M: usize>(
    v0: &SVector<f64, M>,
    u: &SVector<f64, M>,
    t: f64,
) -> Option<SVector<f64, M>> {
    // |v0 wedge u|^2 = |v0|^2 |u|^2 - (v0 . u)^2, compared with the rounding of its terms;
    // both sides are homogeneous in v0 and in u, so each is first scaled by a power of two
    // near its largest entry (exact), and the squares neither overflow nor underflow.
    let (p, q) = (unit_scaled(v0), unit_scaled(u));
    let (a, b, c) = (p.norm_squared(), q.norm_squared(), p.dot(&q));
    let wedge = a * b - c * c;
    let parallel = wedge <= 16.0 * f64::EPSILON * a * b;
    parallel.then(|| v0 * t + u * (0.5 * t * t))
}

/// `v` times the power of two that brings its largest entry into `[1, 2)` (`v` itself if
/// it is zero or not finite).
fn unit_scaled<const M: usize>(v: &SVector<f64, M>) -> SVector<f64, M> {
    let top = v.amax();
    if top == 0.0 || !top.is_finite() {
        return *v;
    }
    // The exponent of `top`: |top| in [2^e, 2^(e+1)); 2^-e is exact for |e| <= 1022.
    let e = top.log2().floor().clamp(-1022.0, 1023.0);
    #[allow(clippy::cast_possible_truncation)]
    let scale = 2f64.powi(-(e as i32));
    v * scale
}

impl<Sys, const N: usize, const M: usize, const NM: usize> ExactFlow<NM, M>
    for DynamicExtension<Sys, N, M, NM>
where
    Sys: ExactFlow<N, M>,
{
    /// When `v0` and `u` are parallel (at rest, coasting, or accelerating along the
    /// current rates) the configuration follows the one field `d . g` with `v = s'(t) d`,
    /// reparametrised: the kinematic flow under the constant controls
    /// `int_0^t v = v0 t + u t^2 / 2` for unit time. Otherwise `None`.
    fn exact_flow(
        &self,
        z: &SVector<f64, NM>,
        u: &SVector<f64, M>,
        t: f64,
    ) -> Option<SVector<f64, NM>> {
        let v0 = Self::rates(z);
        let travelled = integrated_rates(&v0, u, t)?;
        let q = self
            .kinematic
            .exact_flow(&Self::configuration(z), &travelled, 1.0)?;
        Some(Self::join(&q, &(v0 + u * t)))
    }
}

/// A state of [`KnifeEdgeDynamic`]: `z = (x, gamma, V, omega) in R^8`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnifeEdgeDynamicState {
    /// The contact point `x`.
    pub x: Vector3<f64>,
    /// The heading `gamma`.
    pub heading: Vector3<f64>,
    /// The speed `V`.
    pub speed: f64,
    /// The turn rate `omega`.
    pub turn_rate: f64,
}

impl KnifeEdgeDynamicState {
    /// Packs the state: `x` (0..3), `gamma` (3..6), `V` (6), `omega` (7).
    pub fn to_vector(&self) -> SVector<f64, 8> {
        KnifeEdgeDynamic::<Plane>::join(
            &self.kinematic(),
            &Vector2::new(self.speed, self.turn_rate),
        )
    }

    /// Unpacks `z`.
    pub fn from_vector(z: &SVector<f64, 8>) -> Self {
        let q = KnifeEdgeState::from_vector(&KnifeEdgeDynamic::<Plane>::configuration(z));
        let v = KnifeEdgeDynamic::<Plane>::rates(z);
        Self {
            x: q.x,
            heading: q.heading,
            speed: v.x,
            turn_rate: v.y,
        }
    }

    /// The kinematic knife-edge state `(x, gamma) in R^6`.
    pub fn kinematic(&self) -> SVector<f64, 6> {
        KnifeEdgeState {
            x: self.x,
            heading: self.heading,
        }
        .to_vector()
    }
}

/// A state of [`RollingSphereDynamic`]: `z = (x, R, gamma, sigma, omega1, omega2) in R^20`,
/// the rolling sphere's state followed by the rates of its controls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingSphereDynamicState {
    /// The contact point `x`.
    pub x: Vector3<f64>,
    /// The attitude `R`.
    pub attitude: Matrix3<f64>,
    /// The first frame vector `gamma`.
    pub gamma: Vector3<f64>,
    /// The second frame vector `sigma = n x gamma`.
    pub sigma: Vector3<f64>,
    /// The reduced rolling rate `omega1` about `gamma`.
    pub omega1: f64,
    /// The reduced rolling rate `omega2` about `sigma`.
    pub omega2: f64,
}

impl RollingSphereDynamicState {
    /// Packs the state: [`RollingSphereState`]'s layout (0..18), then `omega1`, `omega2`.
    pub fn to_vector(&self) -> SVector<f64, 20> {
        RollingSphereDynamic::<Plane>::join(
            &self.kinematic().to_vector(),
            &Vector2::new(self.omega1, self.omega2),
        )
    }

    /// Unpacks `z`.
    pub fn from_vector(z: &SVector<f64, 20>) -> Self {
        let ball =
            RollingSphereState::from_vector(&RollingSphereDynamic::<Plane>::configuration(z));
        let v = RollingSphereDynamic::<Plane>::rates(z);
        Self {
            x: ball.x,
            attitude: ball.attitude,
            gamma: ball.gamma,
            sigma: ball.sigma,
            omega1: v.x,
            omega2: v.y,
        }
    }

    /// The kinematic rolling-sphere state.
    pub fn kinematic(&self) -> RollingSphereState {
        RollingSphereState {
            x: self.x,
            attitude: self.attitude,
            gamma: self.gamma,
            sigma: self.sigma,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::integrated_rates;
    use nalgebra::Vector2;

    /// Parallel rates are recognised at every scale: accelerations near the largest
    /// float and rates near the smallest normal ones square to inf and 0 unscaled.
    #[test]
    fn parallel_rates_at_extreme_scales() {
        for (v0, u) in [
            (Vector2::new(1.0, 2.0), Vector2::new(3.0, 6.0)),
            (Vector2::new(1.0, 2.0), Vector2::new(1e300, 2e300)),
            (Vector2::new(1e-300, 2e-300), Vector2::new(1.0, 2.0)),
            (Vector2::zeros(), Vector2::new(1e308, 0.0)),
        ] {
            let t = 1e-3;
            let moved = integrated_rates(&v0, &u, t).expect("parallel");
            assert_eq!(moved, v0 * t + u * (0.5 * t * t));
        }
        for (v0, u) in [
            (Vector2::new(1.0, 0.0), Vector2::new(0.0, 1e300)),
            (Vector2::new(1e-300, 0.0), Vector2::new(0.0, 1.0)),
        ] {
            assert!(integrated_rates(&v0, &u, 1.0).is_none());
        }
    }
}
