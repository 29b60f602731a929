//! The error chart of `Q` around a reference point: an orthonormal frame of `T_q Q`
//! smooth in `q`, the error `e = local(q_ref, q)` and its exact inverse
//! `q = retract(q_ref, e)` (docs/control.md, "The error chart").
//!
//! The normal space at `q` is spanned by the constraint gradients `grad c_j(q)`, taken
//! exactly by jets from the system's one
//! [`constraints`](chaplygin_systems::ConfigurationManifold::constraints) and
//! orthonormalised (Gram-Schmidt). The tangent frame `E(q)` (`N x D`) is the system's
//! [`frame_candidates`](crate::TrackedSystem::frame_candidates) with their normal parts
//! removed, orthonormalised in order. Everything is written over any [`Real`], so
//! `dE/dq` comes from the same code evaluated at jets.
//!
//! * `local(q_ref, q) = E(q_ref)^T (q - q_ref)`;
//! * `retract(q_ref, e) = q_ref + E(q_ref) e + N(q_ref) lambda` with `lambda` solving
//!   `c(q) = 0` by Newton, so that `local(q_ref, retract(q_ref, e)) = e` exactly (to
//!   rounding) and `retract(q_ref, local(q_ref, q)) = q` for `q` on `Q` near `q_ref`.

use crate::error::ControlError;
use crate::model::TrackedSystem;
use chaplygin_geometry::Real;
use chaplygin_geometry::jet::Jet;
use nalgebra::{DMatrix, DVector, SVector};

/// An orthonormal frame at a point of `Q`: `D` tangent vectors and the orthonormalised
/// constraint normals.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame<S: Real, const N: usize, const D: usize> {
    /// The orthonormal basis `E = [e_1 .. e_D]` of `T_q Q`.
    pub tangent: [SVector<S, N>; D],
    /// An orthonormal basis of the normal space (one vector per constraint).
    pub normal: Vec<SVector<S, N>>,
}

/// The gradients `grad c_j(q)` of the system's constraints, exact (jets seeded three
/// coordinates at a time).
pub fn constraint_gradients<Sys, S, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q: &SVector<S, N>,
) -> Vec<SVector<S, N>>
where
    Sys: TrackedSystem<N, M, D>,
    S: Real,
{
    let mut gradients: Vec<SVector<S, N>> = Vec::new();
    for block in (0..N).step_by(3) {
        let seeded = SVector::<Jet<S>, N>::from_fn(|i, _| match i.checked_sub(block) {
            Some(slot) if slot < 3 => Jet::variable(q[i].clone(), slot),
            _ => Jet::constant(q[i].clone()),
        });
        let values = system.constraints(&seeded);
        if gradients.is_empty() {
            gradients = vec![SVector::zeros(); values.len()];
        }
        for (gradient, value) in gradients.iter_mut().zip(&values) {
            for (slot, d) in value.g.iter().enumerate() {
                if let Some(entry) = gradient.get_mut(block + slot) {
                    *entry = d.clone();
                }
            }
        }
    }
    gradients
}

/// `v` minus its components along the orthonormal `basis`, then normalised.
fn orthonormalise<S: Real, const N: usize>(
    v: &SVector<S, N>,
    basis: &[SVector<S, N>],
) -> SVector<S, N> {
    let mut w = v.clone();
    // Twice (Kahan's "twice is enough"): orthogonal to rounding whatever the angles.
    for _ in 0..2 {
        for b in basis {
            let c = b.dot(&w);
            w -= b * c;
        }
    }
    let norm = w.dot(&w).sqrt();
    w / norm
}

/// The orthonormal frame of `Q` at `q` (see the module documentation).
pub fn frame<Sys, S, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q: &SVector<S, N>,
) -> Frame<S, N, D>
where
    Sys: TrackedSystem<N, M, D>,
    S: Real,
{
    let mut normal: Vec<SVector<S, N>> = Vec::new();
    for g in constraint_gradients(system, q) {
        let n = orthonormalise(&g, &normal);
        normal.push(n);
    }
    let mut basis = normal.clone();
    let candidates = system.frame_candidates(q);
    let tangent = candidates.map(|c| {
        let e = orthonormalise(&c, &basis);
        basis.push(e.clone());
        e
    });
    Frame { tangent, normal }
}

/// The frame's tangent vectors as the columns of `E` (`N x D`).
pub fn tangent_matrix<const N: usize, const D: usize>(
    frame: &Frame<f64, N, D>,
) -> nalgebra::SMatrix<f64, N, D> {
    nalgebra::SMatrix::from_columns(&frame.tangent)
}

/// `E(q)` and its derivative `dE/dq [v]` along `v` (forward mode: the frame evaluated at
/// jets seeded with `v`).
pub fn frame_derivative<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q: &SVector<f64, N>,
    v: &SVector<f64, N>,
) -> (nalgebra::SMatrix<f64, N, D>, nalgebra::SMatrix<f64, N, D>)
where
    Sys: TrackedSystem<N, M, D>,
{
    let seeded = SVector::<Jet<f64>, N>::from_fn(|i, _| {
        let mut j = Jet::constant(q[i]);
        j.g[0] = v[i];
        j
    });
    let f = frame(system, &seeded);
    let value =
        nalgebra::SMatrix::<f64, N, D>::from_fn(|i, k| f.tangent.get(k).map_or(0.0, |e| e[i].v));
    let derivative =
        nalgebra::SMatrix::<f64, N, D>::from_fn(|i, k| f.tangent.get(k).map_or(0.0, |e| e[i].g[0]));
    (value, derivative)
}

/// `e = local(q_ref, q)`, the error of `q` in the system's chart at `q_ref`
/// ([`TrackedSystem::local`]; by default [`ambient_local`]).
pub fn local<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q_ref: &SVector<f64, N>,
    q: &SVector<f64, N>,
) -> SVector<f64, D>
where
    Sys: TrackedSystem<N, M, D>,
{
    system.local(q_ref, q)
}

/// `q = retract(q_ref, e)`, the inverse of [`local`] ([`TrackedSystem::retract`]; by
/// default [`ambient_retract`]).
pub fn retract<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q_ref: &SVector<f64, N>,
    e: &SVector<f64, D>,
) -> Result<SVector<f64, N>, ControlError>
where
    Sys: TrackedSystem<N, M, D>,
{
    system.retract(q_ref, e)
}

/// The rows `L(q)` of the chart's derivative ([`TrackedSystem::chart_rows`], `D x N`)
/// and their derivative `dL/dq [v]` along `v` (the rows evaluated at jets seeded with `v`).
pub fn chart_rows_derivative<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q: &SVector<f64, N>,
    v: &SVector<f64, N>,
) -> (nalgebra::SMatrix<f64, D, N>, nalgebra::SMatrix<f64, D, N>)
where
    Sys: TrackedSystem<N, M, D>,
{
    let seeded = SVector::<Jet<f64>, N>::from_fn(|i, _| {
        let mut j = Jet::constant(q[i]);
        j.g[0] = v[i];
        j
    });
    let rows = system.chart_rows(&seeded);
    let value = nalgebra::SMatrix::<f64, D, N>::from_fn(|k, i| rows.get(k).map_or(0.0, |r| r[i].v));
    let derivative =
        nalgebra::SMatrix::<f64, D, N>::from_fn(|k, i| rows.get(k).map_or(0.0, |r| r[i].g[0]));
    (value, derivative)
}

/// `e = E(q_ref)^T (q - q_ref)`, the error of `q` in the orthonormal frame at `q_ref`.
pub fn ambient_local<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q_ref: &SVector<f64, N>,
    q: &SVector<f64, N>,
) -> SVector<f64, D>
where
    Sys: TrackedSystem<N, M, D>,
{
    let f = frame(system, q_ref);
    tangent_matrix(&f).transpose() * (q - q_ref)
}

/// Newton steps allowed to the chart inverse: it converges quadratically from
/// `lambda = 0` (the normal offset is `O(|e|^2)`), 4-6 steps for `|e| <= 0.1`.
const MAX_NEWTON: usize = 30;

/// `q = retract(q_ref, e)`: the point of `Q` with `ambient_local(q_ref, q) = e` (see the
/// module documentation). Errors: [`ControlError::ChartNotConverged`] when Newton does not reach
/// `Q` (`e` too large for the chart), [`ControlError::InvalidSetting`] for a non-finite `e`.
pub fn ambient_retract<Sys, const N: usize, const M: usize, const D: usize>(
    system: &Sys,
    q_ref: &SVector<f64, N>,
    e: &SVector<f64, D>,
) -> Result<SVector<f64, N>, ControlError>
where
    Sys: TrackedSystem<N, M, D>,
{
    if let Some(value) = e.iter().copied().find(|v| !v.is_finite()) {
        return Err(ControlError::InvalidSetting {
            setting: "error",
            value,
            requirement: "every component must be finite",
        });
    }
    let f = frame(system, q_ref);
    let k = f.normal.len();
    let base = q_ref + tangent_matrix(&f) * e;
    let normals = DMatrix::from_fn(N, k, |i, j| f.normal.get(j).map_or(0.0, |n| n[i]));
    let mut lambda = DVector::<f64>::zeros(k);
    let scale = q_ref.norm().max(1.0);
    let mut residual = f64::INFINITY;
    for iteration in 0..MAX_NEWTON {
        let q = base + SVector::<f64, N>::from_iterator((&normals * &lambda).iter().copied());
        let c = DVector::from_vec(system.constraints(&q));
        residual = c.amax();
        let gradients = constraint_gradients(system, &q);
        let jacobian = DMatrix::from_fn(k, N, |j, i| gradients.get(j).map_or(0.0, |g| g[i]));
        let Some(step) = (jacobian * &normals).lu().solve(&c) else {
            break;
        };
        lambda -= &step;
        if !residual.is_finite() {
            break;
        }
        // Converged when the step is at rounding level of the state.
        if step.amax() <= 4.0 * f64::EPSILON * scale {
            let q = base + SVector::<f64, N>::from_iterator((&normals * &lambda).iter().copied());
            return Ok(q);
        }
        if iteration + 1 == MAX_NEWTON {
            break;
        }
    }
    Err(ControlError::ChartNotConverged {
        residual,
        iterations: MAX_NEWTON,
    })
}
