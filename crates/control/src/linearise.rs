//! The linearisation of the error dynamics along a reference (docs/control.md,
//! "Linearisation").
//!
//! With `e = E(q_ref)^T (q - q_ref)` ([`chart::local`](crate::chart::local)) and
//! `q - q_ref = E e + O(|e|^2)` (both points on `Q`),
//!
//! `edot = (Edot^T E + E^T DF E) e + E^T G du + O(|e|^2 + |du|^2)`,
//!
//! where `F(q) = f(q) + G(q) u_ref` is the closed-loop field at the reference controls,
//! `DF` its Jacobian, `G = [g_1 .. g_M]` and `Edot = dE/dq [F(q_ref)]`, all taken exactly
//! by jets from the system's one [`fields`](chaplygin_systems::ControlAffine::fields).

use crate::chart::frame_derivative;
use crate::model::TrackedSystem;
use chaplygin_geometry::jet::Jet;
use nalgebra::{SMatrix, SVector};

/// `A` and `B` of `edot = A e + B du` at one reference point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation<const D: usize, const M: usize> {
    /// `A = Edot^T E + E^T DF E` (`D x D`).
    pub a: SMatrix<f64, D, D>,
    /// `B = E^T G` (`D x M`).
    pub b: SMatrix<f64, D, M>,
}

/// `DF(q) W` for the columns of `W` (three at a time on jets).
fn jacobian_times<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q: &SVector<f64, N>,
    u: &SVector<f64, M>,
    w: &SMatrix<f64, N, D>,
) -> SMatrix<f64, N, D>
where
    Sys: TrackedSystem<N, M, D>,
{
    let mut out = SMatrix::<f64, N, D>::zeros();
    for block in (0..D).step_by(3) {
        let seeded = SVector::<Jet<f64>, N>::from_fn(|i, _| {
            let mut j = Jet::constant(q[i]);
            for (slot, g) in j.g.iter_mut().enumerate() {
                if block + slot < D {
                    *g = w[(i, block + slot)];
                }
            }
            j
        });
        let fields = system.fields(&seeded);
        let velocity = fields
            .controls
            .iter()
            .zip(u.iter())
            .fold(fields.drift, |acc, (g, ui)| acc + g * Jet::constant(*ui));
        for (i, v) in velocity.iter().enumerate() {
            for (slot, d) in v.g.iter().enumerate() {
                if let Some(entry) = out.get_mut((i, block + slot)) {
                    *entry = *d;
                }
            }
        }
    }
    out
}

/// `A`, `B` of the error dynamics at the reference point `(q_ref, u_ref)`.
///
/// ```
/// use chaplygin_control::linearise;
/// use chaplygin_geometry::Plane;
/// use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
/// use nalgebra::{Vector2, Vector3};
/// use approx::assert_relative_eq;
/// let knife = KnifeEdge::new(Plane::horizontal());
/// let q = KnifeEdgeState { x: Vector3::zeros(), heading: Vector3::x() }.to_vector();
/// // Straight at speed 1: the cross-track error grows with the heading error,
/// // e_cross' = V e_heading, and the controls act on along-track and heading.
/// let lin = linearise(&knife, &q, &Vector2::new(1.0, 0.0));
/// assert_relative_eq!(lin.a[(1, 2)], 1.0, epsilon = 1e-14);
/// assert_relative_eq!(lin.b, nalgebra::Matrix3x2::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0), epsilon = 1e-14);
/// ```
pub fn linearise<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q_ref: &SVector<f64, N>,
    u_ref: &SVector<f64, M>,
) -> Linearisation<D, M>
where
    Sys: TrackedSystem<N, M, D>,
{
    let velocity = system.velocity(q_ref, u_ref);
    let (e, e_dot) = frame_derivative(system, q_ref, &velocity);
    let df_e = jacobian_times(system, q_ref, u_ref, &e);
    let fields = system.fields(q_ref);
    let g = SMatrix::<f64, N, M>::from_columns(&fields.controls);
    Linearisation {
        a: e_dot.transpose() * e + e.transpose() * df_e,
        b: e.transpose() * g,
    }
}
