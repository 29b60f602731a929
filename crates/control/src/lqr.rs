//! The time-varying LQR tracker (docs/control.md, "Time-varying LQR").
//!
//! Along the reference the error obeys `edot = A(t) e + B(t) du` ([`linearise`]). The
//! tracker minimises `e(T)^T Q_f e(T) + int_0^T (e^T Q e + du^T R du) dt`: the Riccati
//! equation
//!
//! `-Pdot = A^T P + P A - P B R^-1 B^T P + Q`, `P(T) = Q_f`,
//!
//! is integrated backward segment by segment with DOP853 (the integrator's
//! [`AdaptiveSolver`]) and read from its dense output at every reference sample; the
//! feedback `du = -K e`, `K = R^-1 B^T P`, is stored per sample as the ambient gain
//! `K L` (`M x N`, `L` the chart's derivative, `E^T` for the orthonormal chart), so one control call is a bucket lookup, a linear interpolation of
//! the gain, the Hermite reference point and a matrix-vector product:
//!
//! `u = u_ref(t) - K(t) L(t) (q - q_ref(t))`.
//!
//! A system with gauge coordinates ([`TrackedSystem::GAUGE`], the ball's frame angle)
//! has them cut out of `A`, `B`, `Q`, `Q_f` (zero rows and columns), the Gramian's rank
//! counted on the others, and the controls turned into the measured state's gauge
//! ([`TrackedSystem::gauge_controls`]).
//!
//! Before the Riccati sweep the reachability Gramian
//! `Wdot = A W + W A^T + B B^T`, `W(0) = 0`, is integrated over the horizon; a numerical
//! rank below `dim Q` is [`ControlError::Uncontrollable`].
//!
//! The const parameter `DD` is `D * D`, the length of the Riccati state (stable Rust
//! cannot write `D * D` in a type); it is checked at compile time. Use the aliases
//! [`KnifeEdgeLqr`] and [`DiskLqr`].

use crate::closed_loop::Controller;
use crate::error::ControlError;
use crate::linearise::{Linearisation, linearise};
use crate::model::{ControlVector, TrackedSystem};
use crate::reference::Reference;
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver};
use chaplygin_systems::{KnifeEdge, RollingDisk, RollingSphere};
use nalgebra::{SMatrix, SVector};

/// The weights `Q`, `R`, `Q_f` of the tracking cost.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LqrWeights<const D: usize, const M: usize> {
    /// `Q` on the error `e` (symmetric positive semi-definite).
    pub state: SMatrix<f64, D, D>,
    /// `R` on the control correction `du` (symmetric positive definite).
    pub control: SMatrix<f64, M, M>,
    /// `Q_f` on the terminal error (symmetric positive semi-definite).
    pub terminal: SMatrix<f64, D, D>,
}

impl<const D: usize, const M: usize> LqrWeights<D, M> {
    /// The weights `Q`, `R`, `Q_f`.
    pub fn new(
        state: SMatrix<f64, D, D>,
        control: SMatrix<f64, M, M>,
        terminal: SMatrix<f64, D, D>,
    ) -> Self {
        Self {
            state,
            control,
            terminal,
        }
    }

    /// `Q = q I`, `R = r I`, `Q_f = q_f I`.
    pub fn diagonal(q: f64, r: f64, q_f: f64) -> Self {
        Self::new(
            SMatrix::identity() * q,
            SMatrix::identity() * r,
            SMatrix::identity() * q_f,
        )
    }

    /// Checks symmetry and (semi-)definiteness, naming the weight and its smallest
    /// eigenvalue (or its asymmetry).
    pub fn validate(&self) -> Result<(), ControlError> {
        check_weight("weights.state", &self.state, false)?;
        check_weight("weights.control", &self.control, true)?;
        check_weight("weights.terminal", &self.terminal, false)
    }
}

impl<const D: usize, const M: usize> Default for LqrWeights<D, M> {
    /// `Q = I`, `R = I`, `Q_f = I`.
    fn default() -> Self {
        Self::diagonal(1.0, 1.0, 1.0)
    }
}

fn check_weight<const K: usize>(
    setting: &'static str,
    w: &SMatrix<f64, K, K>,
    definite: bool,
) -> Result<(), ControlError> {
    if let Some(value) = w.iter().copied().find(|v| !v.is_finite()) {
        return Err(ControlError::InvalidSetting {
            setting,
            value,
            requirement: "every entry must be finite",
        });
    }
    let asymmetry = (w - w.transpose()).amax();
    // Symmetric to rounding of its largest entry.
    if asymmetry > 1e-12 * w.amax() {
        return Err(ControlError::InvalidSetting {
            setting,
            value: asymmetry,
            requirement: "must be symmetric (value: the largest |W - W^T| entry)",
        });
    }
    let dynamic = nalgebra::DMatrix::from_column_slice(K, K, w.as_slice());
    let smallest = dynamic.symmetric_eigenvalues().min();
    let ok = if definite {
        smallest > 0.0
    } else {
        // Semi-definite up to rounding of the largest entry.
        smallest >= -1e-12 * w.amax()
    };
    if ok {
        Ok(())
    } else {
        Err(ControlError::InvalidSetting {
            setting,
            value: smallest,
            requirement: if definite {
                "must be positive definite (value: its smallest eigenvalue)"
            } else {
                "must be positive semi-definite (value: its smallest eigenvalue)"
            },
        })
    }
}

/// Tolerances and limits of the Riccati and Gramian integrations.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LqrOptions {
    /// Relative tolerance of DOP853 on `P` and `W`.
    pub rtol: f64,
    /// Absolute tolerance of DOP853 on `P` and `W`.
    pub atol: f64,
    /// `||P||_F` beyond this is a [`ControlError::RiccatiBlowUp`].
    pub max_riccati_norm: f64,
    /// A Gramian singular value counts towards the rank when it exceeds this times the
    /// largest one.
    pub gramian_tolerance: f64,
}

impl Default for LqrOptions {
    /// `rtol = 1e-9`, `atol = 1e-12`, `max_riccati_norm = 1e12`,
    /// `gramian_tolerance = 1e-10`.
    fn default() -> Self {
        // 1e-9: the gains are then exact far beyond what the closed loop can feel (a
        // relative gain error changes the decay rate, never the fixed point e = 0).
        // 1e-10: an uncontrollable direction has a Gramian singular value at rounding
        // (~1e-16 relative), a controllable one of a built-in reference >= 1e-6.
        Self {
            rtol: 1e-9,
            atol: 1e-12,
            max_riccati_norm: 1e12,
            gramian_tolerance: 1e-10,
        }
    }
}

/// The time-varying LQR tracker of a reference (see the module documentation).
#[derive(Debug, Clone)]
pub struct LqrTracker<Sys, const N: usize, const M: usize, const D: usize, const DD: usize> {
    reference: Reference<Sys, N, M>,
    weights: LqrWeights<D, M>,
    /// `K L` at every reference sample.
    gains: Vec<SMatrix<f64, M, N>>,
    /// `P` at every reference sample.
    riccati: Vec<SMatrix<f64, D, D>>,
    gramian_singular_values: Vec<f64>,
}

/// The knife edge's tracker (`N = 6`, `M = 2`, `dim Q = 3`).
pub type KnifeEdgeLqr<S> = LqrTracker<KnifeEdge<S>, 6, 2, 3, 9>;
/// The rolling disk's tracker (`N = 8`, `M = 2`, `dim Q = 5`).
pub type DiskLqr<S> = LqrTracker<RollingDisk<S>, 8, 2, 5, 25>;
/// The rolling sphere's tracker (`N = 18`, `M = 2`, `dim Q = 6`, the last coordinate the
/// frame's gauge: the Riccati equation acts on the other five).
pub type BallLqr<S> = LqrTracker<RollingSphere<S>, 18, 2, 6, 36>;

/// `A`, `B` with the gauge coordinates (the last `gauge`) cut off: their rows and
/// columns of `A` and rows of `B` set to zero, so they neither move nor act.
fn without_gauge<const D: usize, const M: usize>(
    lin: &Linearisation<D, M>,
    gauge: usize,
) -> Linearisation<D, M> {
    let kept = D.saturating_sub(gauge);
    let mut out = *lin;
    for i in kept..D {
        out.a.row_mut(i).fill(0.0);
        out.a.column_mut(i).fill(0.0);
        out.b.row_mut(i).fill(0.0);
    }
    out
}

/// `W` with the gauge rows and columns set to zero.
fn weight_without_gauge<const D: usize>(
    w: &SMatrix<f64, D, D>,
    gauge: usize,
) -> SMatrix<f64, D, D> {
    let kept = D.saturating_sub(gauge);
    SMatrix::from_fn(|i, j| if i < kept && j < kept { w[(i, j)] } else { 0.0 })
}

fn to_matrix<const D: usize, const DD: usize>(v: &SVector<f64, DD>) -> SMatrix<f64, D, D> {
    SMatrix::from_column_slice(v.as_slice())
}

fn to_vector<const D: usize, const DD: usize>(m: &SMatrix<f64, D, D>) -> SVector<f64, DD> {
    SVector::from_column_slice(m.as_slice())
}

/// Integrates `ydot = rhs(t, y)` over every segment of the reference, forward or backward,
/// from `y0`, calling `visit(sample index, y)` at every reference sample (from the dense
/// output) and `check(t, y)` after every step.
fn sweep<Sys, F, V, C, const N: usize, const M: usize, const D: usize, const K: usize>(
    reference: &Reference<Sys, N, M>,
    options: &LqrOptions,
    backward: bool,
    y0: SVector<f64, K>,
    mut rhs: F,
    mut visit: V,
    mut check: C,
) -> Result<SVector<f64, K>, ControlError>
where
    Sys: TrackedSystem<N, M, D>,
    F: FnMut(&Linearisation<D, M>, &SVector<f64, K>) -> SVector<f64, K>,
    V: FnMut(usize, &SVector<f64, K>),
    C: FnMut(f64, &SVector<f64, K>) -> Result<(), ControlError>,
{
    let adaptive = AdaptiveOptions::new(AdaptiveScheme::Dop853, options.rtol, options.atol);
    let times = reference.times();
    let ranges = reference.segment_intervals();
    let horizon = reference.duration();
    let order: Vec<_> = if backward {
        ranges.into_iter().rev().collect()
    } else {
        ranges
    };
    let mut y = y0;
    for range in order.iter().filter(|r| !r.is_empty()) {
        let (ta, tb) = (
            times.get(range.start).copied().unwrap_or(0.0),
            times.get(range.end).copied().unwrap_or(horizon),
        );
        // The solver's time runs forward: s = t forward, s = T - t backward.
        let to_t = |s: f64| if backward { horizon - s } else { s };
        let (s0, s1) = if backward {
            (horizon - tb, horizon - ta)
        } else {
            (ta, tb)
        };
        let f = |s: f64, yv: &SVector<f64, K>| {
            let at = reference.locate_in(to_t(s), range);
            let (q, u) = reference.at_located(at);
            let lin = linearise(reference.system(), &q, &u);
            rhs(&lin, yv)
        };
        let first = if backward { range.end } else { range.start };
        visit(first, &y);
        let mut solver = AdaptiveSolver::new(AdaptiveScheme::Dop853, f, s0, y, adaptive)?;
        // The next sample to visit, in solver time order.
        let mut samples: Vec<usize> = (range.start..=range.end).collect();
        if backward {
            samples.reverse();
        }
        let mut next = samples.iter().skip(1).peekable();
        while solver.t() < s1 {
            let s_new = solver.step(s1).map_err(|e| match e {
                chaplygin_integrator::IntegratorError::NonFinite { t, .. } => {
                    ControlError::RiccatiBlowUp {
                        t: to_t(t),
                        norm: f64::INFINITY,
                        limit: options.max_riccati_norm,
                    }
                }
                other => ControlError::Integrator(other),
            })?;
            check(to_t(s_new), solver.y())?;
            while let Some(&&i) = next.peek() {
                let ts = times.get(i).copied().unwrap_or(tb);
                let si = if backward { horizon - ts } else { ts };
                if si > s_new {
                    break;
                }
                let yi = if si >= s1 {
                    *solver.y()
                } else {
                    solver.dense_output().eval(si)
                };
                visit(i, &yi);
                next.next();
            }
        }
        y = *solver.y();
    }
    Ok(y)
}

impl<Sys, const N: usize, const M: usize, const D: usize, const DD: usize>
    LqrTracker<Sys, N, M, D, DD>
where
    Sys: TrackedSystem<N, M, D>,
{
    /// The tracker of `reference` with `weights`: checks the weights, the
    /// controllability of the linearisation over the horizon, and solves the Riccati
    /// equation.
    ///
    /// Errors: [`ControlError::InvalidSetting`] (weights, options),
    /// [`ControlError::Uncontrollable`], [`ControlError::RiccatiBlowUp`].
    pub fn new(
        reference: Reference<Sys, N, M>,
        weights: LqrWeights<D, M>,
        options: &LqrOptions,
    ) -> Result<Self, ControlError> {
        const { assert!(DD == D * D, "DD must be D * D") };
        weights.validate()?;
        if !(options.max_riccati_norm.is_finite() && options.max_riccati_norm > 0.0) {
            return Err(ControlError::InvalidSetting {
                setting: "max_riccati_norm",
                value: options.max_riccati_norm,
                requirement: "must be finite and > 0",
            });
        }
        if !(options.gramian_tolerance > 0.0 && options.gramian_tolerance < 1.0) {
            return Err(ControlError::InvalidSetting {
                setting: "gramian_tolerance",
                value: options.gramian_tolerance,
                requirement: "must be in (0, 1)",
            });
        }
        let gramian = sweep(
            &reference,
            options,
            false,
            SVector::<f64, DD>::zeros(),
            |lin, w| {
                let lin = without_gauge(lin, Sys::GAUGE);
                let w: SMatrix<f64, D, D> = to_matrix(w);
                to_vector(&(lin.a * w + w * lin.a.transpose() + lin.b * lin.b.transpose()))
            },
            |_, _| {},
            |_, _| Ok(()),
        )?;
        let gramian: SMatrix<f64, D, D> = to_matrix(&gramian);
        let kept = D.saturating_sub(Sys::GAUGE);
        let mut singular_values: Vec<f64> =
            nalgebra::DMatrix::from_column_slice(D, D, gramian.symmetric_part().as_slice())
                .view((0, 0), (kept, kept))
                .singular_values()
                .iter()
                .copied()
                .collect();
        singular_values.sort_by(|a, b| b.total_cmp(a));
        let s_max = singular_values.first().copied().unwrap_or(0.0);
        let rank = singular_values
            .iter()
            .filter(|&&s| s > options.gramian_tolerance * s_max)
            .count();
        if rank < kept {
            return Err(ControlError::Uncontrollable {
                rank,
                dimension: kept,
                horizon: reference.duration(),
                singular_values,
            });
        }
        let r_inv = weights
            .control
            .try_inverse()
            .ok_or(ControlError::InvalidSetting {
                setting: "weights.control",
                value: nalgebra::DMatrix::from_column_slice(M, M, weights.control.as_slice())
                    .determinant(),
                requirement: "must be invertible (value: its determinant)",
            })?;
        let samples = reference.times().len();
        let mut riccati = vec![SMatrix::<f64, D, D>::zeros(); samples];
        let q_weight = weight_without_gauge(&weights.state, Sys::GAUGE);
        let limit = options.max_riccati_norm;
        sweep(
            &reference,
            options,
            true,
            to_vector(&weight_without_gauge(&weights.terminal, Sys::GAUGE)),
            |lin, p| {
                let lin = without_gauge(lin, Sys::GAUGE);
                let p: SMatrix<f64, D, D> = to_matrix(p);
                let pb = p * lin.b;
                to_vector(
                    &(lin.a.transpose() * p + p * lin.a - pb * r_inv * pb.transpose() + q_weight),
                )
            },
            |i, p| {
                if let Some(slot) = riccati.get_mut(i) {
                    *slot = to_matrix::<D, DD>(p).symmetric_part();
                }
            },
            |t, p| {
                let norm = p.norm();
                if norm.is_finite() && norm <= limit {
                    Ok(())
                } else {
                    Err(ControlError::RiccatiBlowUp { t, norm, limit })
                }
            },
        )?;
        let system = reference.system();
        let gains = reference
            .states()
            .iter()
            .zip(&riccati)
            .map(|(q, p)| {
                let l = SMatrix::<f64, D, N>::from_rows(
                    &system.chart_rows(q).map(|row| row.transpose()),
                );
                let g = SMatrix::<f64, N, M>::from_columns(&system.fields(q).controls);
                let b = l * g;
                r_inv * b.transpose() * p * l
            })
            .collect();
        Ok(Self {
            reference,
            weights,
            gains,
            riccati,
            gramian_singular_values: singular_values,
        })
    }

    /// The reference tracked.
    pub fn reference(&self) -> &Reference<Sys, N, M> {
        &self.reference
    }

    /// The weights.
    pub fn weights(&self) -> &LqrWeights<D, M> {
        &self.weights
    }

    /// The singular values of the reachability Gramian over the horizon, descending.
    pub fn gramian_singular_values(&self) -> &[f64] {
        &self.gramian_singular_values
    }

    /// `P` at every reference sample.
    pub fn riccati(&self) -> &[SMatrix<f64, D, D>] {
        &self.riccati
    }

    /// `u(t, q) = u_ref(t) - K(t) L(t) (q - q_ref(t))` as a vector, in the measured
    /// state's gauge.
    pub fn control_vector(
        &self,
        t: f64,
        measured: &SVector<f64, N>,
    ) -> Result<SVector<f64, M>, ControlError> {
        if let Some((index, value)) = measured.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::NonFiniteMeasurement {
                index,
                value: *value,
            });
        }
        let at = self.reference.locate(t)?;
        let (q_ref, u_ref) = self.reference.at_located(at);
        let s = at.fraction();
        let (Some(ka), Some(kb)) = (self.gains.get(at.index()), self.gains.get(at.index() + 1))
        else {
            return Err(ControlError::OutsideReference {
                t,
                start: 0.0,
                end: self.reference.duration(),
            });
        };
        let gain = ka * (1.0 - s) + kb * s;
        let u = u_ref - gain * (measured - q_ref);
        Ok(self.reference.system().gauge_controls(&q_ref, measured, u))
    }
}

impl<Sys, const N: usize, const M: usize, const D: usize, const DD: usize> Controller<N, M>
    for LqrTracker<Sys, N, M, D, DD>
where
    Sys: TrackedSystem<N, M, D>,
{
    type Controls = Sys::Controls;
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, N>,
    ) -> Result<Sys::Controls, ControlError> {
        Ok(Sys::Controls::from_vector(
            &self.control_vector(t, measured)?,
        ))
    }
}
