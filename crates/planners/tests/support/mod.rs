//! Test support: an independent fixed-step RK4 cross-check (with projection onto Q after
//! every step) used alongside the project's integrator (an independent check of both), and shared tolerances.
#![allow(dead_code)]

use chaplygin_systems::{ConfigurationManifold, ControlAffine};
use nalgebra::SVector;

/// The goal tolerance of issue 4.
pub(crate) const GOAL_TOL: f64 = 1e-9;

/// Classical RK4 with step at most `h`, landing on every switching time, projecting onto
/// Q after each step. Global error O(h^4): with h = 2e-3 and the O(1) rates of the
/// thesis's examples it is ~1e-11, well under the 1e-9 goal tolerance.
pub(crate) fn rk4<Sys, const N: usize, const M: usize>(
    system: &Sys,
    q0: &SVector<f64, N>,
    segments: &[(f64, SVector<f64, M>)],
    h: f64,
) -> SVector<f64, N>
where
    Sys: ControlAffine<N, M> + ConfigurationManifold<N>,
{
    let mut q = *q0;
    for (duration, u) in segments {
        if *duration == 0.0 {
            continue;
        }
        let steps = (duration / h).ceil().max(1.0) as usize;
        let dt = duration / steps as f64;
        for _ in 0..steps {
            let k1 = system.velocity(&q, u);
            let k2 = system.velocity(&(q + k1 * (dt / 2.0)), u);
            let k3 = system.velocity(&(q + k2 * (dt / 2.0)), u);
            let k4 = system.velocity(&(q + k3 * dt), u);
            q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
            q = system.project(&q).unwrap_or(q);
        }
    }
    q
}
