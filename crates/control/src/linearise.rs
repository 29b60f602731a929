//! The linearisation of the error dynamics along a reference (docs/control.md,
//! "Linearisation").
//!
//! With `e = local(q_ref, q)` ([`chart::local`](crate::chart::local)), whose derivative
//! on the diagonal is `L(q_ref)` ([`TrackedSystem::chart_rows`]), and
//! `q - q_ref = E_r e + O(|e|^2)` (`E_r` the tangent basis with `L E_r = I`),
//!
//! `edot = (Ldot E_r + L DF E_r) e + L G du + O(|e|^2 + |du|^2)`,
//!
//! where `F(q) = f(q) + G(q) u_ref` is the closed-loop field at the reference controls,
//! `DF` its Jacobian, `G = [g_1 .. g_M]` and `Ldot = dL/dq [F(q_ref)]`, all taken exactly
//! by jets from the system's one [`fields`](chaplygin_systems::ControlAffine::fields).
//! Only `L` on the diagonal enters, so any two charts with the same `L` have the same
//! `A`, `B`. For the orthonormal chart `L = E^T`, `E_r = E`:
//! `A = Edot^T E + E^T DF E`, `B = E^T G`.

use crate::chart::{chart_rows_derivative, frame, tangent_matrix};
use crate::model::TrackedSystem;
use chaplygin_geometry::jet::Jet;
use nalgebra::{SMatrix, SVector};

/// `A` and `B` of `edot = A e + B du` at one reference point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation<const D: usize, const M: usize> {
    /// `A = Ldot E_r + L DF E_r` (`D x D`).
    pub a: SMatrix<f64, D, D>,
    /// `B = L G` (`D x M`).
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
    let (l, l_dot) = chart_rows_derivative(system, q_ref, &velocity);
    let t = tangent_matrix(&frame(system, q_ref));
    // The chart's inverse derivative: the tangent basis with L E_r = I. For the
    // orthonormal chart L = E^T, so L E = I and E_r = E. A singular L E (a chart
    // that is not one) leaves NaN, which every consumer refuses as non-finite.
    let e_r = (l * t)
        .try_inverse()
        .map_or_else(|| SMatrix::from_element(f64::NAN), |inverse| t * inverse);
    let df_e = jacobian_times(system, q_ref, u_ref, &e_r);
    let fields = system.fields(q_ref);
    let g = SMatrix::<f64, N, M>::from_columns(&fields.controls);
    Linearisation {
        a: l_dot * e_r + l * df_e,
        b: l * g,
    }
}
