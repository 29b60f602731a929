//! What the control layer needs of a system beyond its one definition: typed controls,
//! `dim Q` ambient directions that span `T_q Q` once projected onto it, smooth in `q`
//! (the chart of [`chart`](crate::chart) orthonormalises them against the constraint
//! normals), and the slip of a plant ([`Slip`]).

use crate::error::ControlError;
use chaplygin_geometry::{Real, Surface};
use chaplygin_planners::dynamic::KnifeEdgeDynamicControls;
use chaplygin_planners::{DiskControls, KnifeEdgeControls};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, KnifeEdge, KnifeEdgeDynamic, RollingDisk,
};
use nalgebra::{SVector, Vector2, Vector3};

/// A system's controls as a typed struct and as the vector `u` of its
/// [`ControlAffine`] fields.
pub trait ControlVector<const M: usize>: Copy + std::fmt::Debug {
    /// `u`, in the order of the system's `control_names`.
    fn to_vector(&self) -> SVector<f64, M>;
    /// The typed controls of `u`.
    fn from_vector(u: &SVector<f64, M>) -> Self;
}

impl ControlVector<2> for KnifeEdgeControls {
    fn to_vector(&self) -> Vector2<f64> {
        KnifeEdgeControls::to_vector(self)
    }
    fn from_vector(u: &Vector2<f64>) -> Self {
        Self {
            speed: u.x,
            turn_rate: u.y,
        }
    }
}

impl ControlVector<2> for DiskControls {
    fn to_vector(&self) -> Vector2<f64> {
        DiskControls::to_vector(self)
    }
    fn from_vector(u: &Vector2<f64>) -> Self {
        Self {
            roll_accel: u.x,
            steer_accel: u.y,
        }
    }
}

impl ControlVector<2> for KnifeEdgeDynamicControls {
    fn to_vector(&self) -> Vector2<f64> {
        KnifeEdgeDynamicControls::to_vector(self)
    }
    fn from_vector(u: &Vector2<f64>) -> Self {
        Self {
            accel: u.x,
            turn_accel: u.y,
        }
    }
}

/// A system that can be tracked: `qdot = f(q) + G(q) u` on `Q` (`dim Q = D`) with typed
/// controls, and `D` smooth ambient directions spanning `T_q Q` after projection.
pub trait TrackedSystem<const N: usize, const M: usize, const D: usize>:
    ControlAffine<N, M> + ConfigurationManifold<N> + Clone
{
    /// The typed controls (the planners' control structs).
    type Controls: ControlVector<M>;

    /// How many trailing chart coordinates are a gauge: they say how the controls are
    /// expressed (the ball's transported frame), not where the system is. The trackers
    /// re-express the measurement in the reference's gauge
    /// ([`gauge_controls`](Self::gauge_controls)) and stabilise the other `D - GAUGE`.
    const GAUGE: usize = 0;

    /// `D` ambient vectors, smooth in `q`, whose projections onto `T_q Q` are a basis of
    /// it. Written over any [`Real`] so that the chart can be differentiated.
    fn frame_candidates<S: Real>(&self, q: &SVector<S, N>) -> [SVector<S, N>; D];

    /// The rows `L(q)` of the chart's derivative on the diagonal,
    /// `d local(q, .)` at `q` (`D` covectors of `R^N`, applied to tangent vectors):
    /// the orthonormal frame `E(q)^T` unless the system has its own chart. Written over
    /// any [`Real`] so that the linearisation can differentiate it along the reference.
    fn chart_rows<S: Real>(&self, q: &SVector<S, N>) -> [SVector<S, N>; D] {
        crate::chart::frame(self, q).tangent
    }

    /// `e = local(q_ref, q)`: by default `E(q_ref)^T (q - q_ref)`
    /// ([`chart::ambient_local`](crate::chart::ambient_local)).
    fn local(&self, q_ref: &SVector<f64, N>, q: &SVector<f64, N>) -> SVector<f64, D> {
        crate::chart::ambient_local(self, q_ref, q)
    }

    /// The inverse of [`local`](Self::local): by default
    /// [`chart::ambient_retract`](crate::chart::ambient_retract).
    fn retract(
        &self,
        q_ref: &SVector<f64, N>,
        e: &SVector<f64, D>,
    ) -> Result<SVector<f64, N>, ControlError> {
        crate::chart::ambient_retract(self, q_ref, e)
    }

    /// Controls `u` computed for `measured` re-expressed in the gauge of `q_ref`, written
    /// in `measured`'s own gauge (the identity unless [`GAUGE`](Self::GAUGE) > 0).
    fn gauge_controls(
        &self,
        _q_ref: &SVector<f64, N>,
        _measured: &SVector<f64, N>,
        u: SVector<f64, M>,
    ) -> SVector<f64, M> {
        u
    }
}

fn part<S: Real, const N: usize>(q: &SVector<S, N>, offset: usize) -> Vector3<S> {
    q.fixed_rows::<3>(offset).into_owned()
}

fn embed<S: Real, const N: usize>(offset: usize, v: &Vector3<S>) -> SVector<S, N> {
    let mut out = SVector::<S, N>::zeros();
    out.fixed_rows_mut::<3>(offset).copy_from(v);
    out
}

/// `(gamma, 0)`, `(sigma, 0)`, `(0, sigma)` with `sigma = n x gamma`: the along-track,
/// cross-track and heading directions of a unit tangent bundle state `(x, gamma, ...)`.
fn heading_directions<M: Surface, S: Real, const N: usize>(
    surface: &M,
    q: &SVector<S, N>,
) -> [SVector<S, N>; 3] {
    let (x, gamma) = (part(q, 0), part(q, 3));
    let sigma = surface.normal(&x).cross(&gamma);
    [embed(0, &gamma), embed(0, &sigma), embed(3, &sigma)]
}

impl<M: Surface + Clone> TrackedSystem<6, 2, 3> for KnifeEdge<M> {
    type Controls = KnifeEdgeControls;
    fn frame_candidates<S: Real>(&self, q: &SVector<S, 6>) -> [SVector<S, 6>; 3] {
        heading_directions(self.surface(), q)
    }
}

/// The along-track, cross-track and heading directions of `(x, gamma, ..)` and the unit
/// directions of the two rates `q_6`, `q_7` (the disk's and the dynamic knife edge's).
fn heading_and_rates<M: Surface, S: Real>(surface: &M, q: &SVector<S, 8>) -> [SVector<S, 8>; 5] {
    let [along, cross, turn] = heading_directions(surface, q);
    let unit = |k: usize| SVector::from_fn(|i, _| if i == k { S::one() } else { S::zero() });
    [along, cross, turn, unit(6), unit(7)]
}

impl<M: Surface + Clone> TrackedSystem<8, 2, 5> for RollingDisk<M> {
    type Controls = DiskControls;
    fn frame_candidates<S: Real>(&self, q: &SVector<S, 8>) -> [SVector<S, 8>; 5] {
        heading_and_rates(self.surface(), q)
    }
}

/// The knife edge with dynamic extension, `(x, gamma, V, omega)`: the knife edge's
/// along-track, cross-track and heading directions and its two rates.
impl<M: Surface + Clone> TrackedSystem<8, 2, 5> for KnifeEdgeDynamic<M> {
    type Controls = KnifeEdgeDynamicControls;
    fn frame_candidates<S: Real>(&self, q: &SVector<S, 8>) -> [SVector<S, 8>; 5] {
        heading_and_rates(self.surface(), q)
    }
}

/// A plant that can slip: a kick of its heading by an angle about the surface normal,
/// which keeps the state on `Q` (the closed-loop simulator's slip disturbance).
pub trait Slip<const N: usize> {
    /// `q` with its heading `gamma` turned by `angle` about `n(x)`:
    /// `gamma' = cos(angle) gamma + sin(angle) n x gamma`; everything else kept.
    fn slip(&self, q: &SVector<f64, N>, angle: f64) -> SVector<f64, N>;
}

fn turn_heading<M: Surface, const N: usize>(
    surface: &M,
    q: &SVector<f64, N>,
    angle: f64,
) -> SVector<f64, N> {
    let (x, gamma) = (part(q, 0), part(q, 3));
    let sigma = surface.normal(&x).cross(&gamma);
    let mut out = *q;
    out.fixed_rows_mut::<3>(3)
        .copy_from(&(gamma * angle.cos() + sigma * angle.sin()));
    out
}

impl<M: Surface> Slip<6> for KnifeEdge<M> {
    fn slip(&self, q: &SVector<f64, 6>, angle: f64) -> SVector<f64, 6> {
        turn_heading(self.surface(), q, angle)
    }
}

impl<M: Surface> Slip<8> for RollingDisk<M> {
    fn slip(&self, q: &SVector<f64, 8>, angle: f64) -> SVector<f64, 8> {
        turn_heading(self.surface(), q, angle)
    }
}

impl<M: Surface> Slip<8> for KnifeEdgeDynamic<M> {
    fn slip(&self, q: &SVector<f64, 8>, angle: f64) -> SVector<f64, 8> {
        turn_heading(self.surface(), q, angle)
    }
}
