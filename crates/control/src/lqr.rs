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
//! For a loop that holds each control for a period `h` (`LqrOptions::sample_period`) the
//! gains can instead be those of the sampled-data problem: over each period
//! `[t_k, t_{k+1}]` the error obeys `e_{k+1} = Phi_k e_k + Gamma_k du_k` (the
//! linearisation's transition and control map under a held control), and the discrete
//! Riccati recursion `S = h_k R + Gamma^T P Gamma`, `K_k = S^-1 Gamma^T P Phi`,
//! `P_k = h_k Q + Phi^T P (Phi - Gamma K_k)` runs backward from `P_K = Q_f`; one gain per
//! period. The continuous gains near the horizon, `R^-1 B^T Q_f`, overshoot when held for
//! a period once `Q_f / R` is large; the sampled gains do not (docs/control.md, "The
//! sampled design").
//!
//! Before the Riccati sweep the reachability Gramian
//! `Wdot = A W + W A^T + B B^T`, `W(0) = 0`, is integrated over the horizon; a numerical
//! rank below `dim Q` is [`ControlError::Uncontrollable`].
//!
//! The const parameter `DD` is `D * D`, the length of the Riccati state (stable Rust
//! cannot write `D * D` in a type); it is checked at compile time. Use the aliases
//! [`KnifeEdgeLqr`], [`DiskLqr`], [`KnifeEdgeDynamicLqr`] and [`BallLqr`].

use crate::closed_loop::Controller;
use crate::error::ControlError;
use crate::linearise::{Linearisation, linearise};
use crate::model::{ControlVector, TrackedSystem};
use crate::reference::Reference;
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver};
use chaplygin_systems::{KnifeEdge, KnifeEdgeDynamic, RollingDisk, RollingSphere};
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
    /// The control period `h` of the sample-and-hold loop the tracker runs in: when
    /// given, the gains are those of the sampled-data problem (one per period, from the
    /// discrete Riccati recursion over the periods; see the module documentation);
    /// `None`: the continuous Riccati equation.
    pub sample_period: Option<f64>,
}

impl LqrOptions {
    /// Sets [`sample_period`](Self::sample_period).
    #[must_use]
    pub fn with_sample_period(mut self, period: f64) -> Self {
        self.sample_period = Some(period);
        self
    }
}

impl Default for LqrOptions {
    /// `rtol = 1e-9`, `atol = 1e-12`, `max_riccati_norm = 1e12`,
    /// `gramian_tolerance = 1e-10`, the continuous design.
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
            sample_period: None,
        }
    }
}

/// The time-varying LQR tracker of a reference (see the module documentation).
#[derive(Debug, Clone)]
pub struct LqrTracker<Sys, const N: usize, const M: usize, const D: usize, const DD: usize> {
    reference: Reference<Sys, N, M>,
    weights: LqrWeights<D, M>,
    /// `K L` at every reference sample (continuous design) or control instant (sampled).
    gains: Vec<SMatrix<f64, M, N>>,
    /// `P` at the same times.
    riccati: Vec<SMatrix<f64, D, D>>,
    gramian_singular_values: Vec<f64>,
    /// The sampled design's control period.
    period: Option<f64>,
    /// The feed-forward `v_k` per period against a known plant (empty without one).
    feedforward: Vec<SMatrix<f64, M, 1>>,
    /// The factor `v_k` is applied with.
    feedforward_scale: f64,
}

/// The knife edge's tracker (`N = 6`, `M = 2`, `dim Q = 3`).
pub type KnifeEdgeLqr<S> = LqrTracker<KnifeEdge<S>, 6, 2, 3, 9>;
/// The rolling disk's tracker (`N = 8`, `M = 2`, `dim Q = 5`).
pub type DiskLqr<S> = LqrTracker<RollingDisk<S>, 8, 2, 5, 25>;
/// The dynamic knife edge's tracker (`N = 8`, `M = 2`, `dim Q = 5`: the pose and the
/// rates `V`, `omega`).
pub type KnifeEdgeDynamicLqr<S> = LqrTracker<KnifeEdgeDynamic<S>, 8, 2, 5, 25>;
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

/// Ambient gains `K L` and Riccati solutions at every reference sample.
type Gains<const M: usize, const N: usize, const D: usize> =
    (Vec<SMatrix<f64, M, N>>, Vec<SMatrix<f64, D, D>>);

/// The sampled design's gains, Riccati solutions and feed-forward.
type SampledGains<const M: usize, const N: usize, const D: usize> = (
    Vec<SMatrix<f64, M, N>>,
    Vec<SMatrix<f64, D, D>>,
    Vec<SMatrix<f64, M, 1>>,
);

/// The continuous design: `-Pdot = A^T P + P A - P B R^-1 B^T P + Q` backward from
/// `P(T) = Q_f` by DOP853, `K = R^-1 B^T P` at every reference sample.
fn continuous<Sys, const N: usize, const M: usize, const D: usize, const DD: usize>(
    reference: &Reference<Sys, N, M>,
    weights: &LqrWeights<D, M>,
    r_inv: &SMatrix<f64, M, M>,
    options: &LqrOptions,
) -> Result<Gains<M, N, D>, ControlError>
where
    Sys: TrackedSystem<N, M, D>,
{
    let r_inv = *r_inv;
    let samples = reference.times().len();
    let mut riccati = vec![SMatrix::<f64, D, D>::zeros(); samples];
    let q_weight = weight_without_gauge(&weights.state, Sys::GAUGE);
    let limit = options.max_riccati_norm;
    sweep(
        reference,
        options,
        true,
        to_vector(&weight_without_gauge(&weights.terminal, Sys::GAUGE)),
        |lin, p| {
            let lin = without_gauge(lin, Sys::GAUGE);
            let p: SMatrix<f64, D, D> = to_matrix(p);
            let pb = p * lin.b;
            to_vector(&(lin.a.transpose() * p + p * lin.a - pb * r_inv * pb.transpose() + q_weight))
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
            let l =
                SMatrix::<f64, D, N>::from_rows(&system.chart_rows(q).map(|row| row.transpose()));
            let g = SMatrix::<f64, N, M>::from_columns(&system.fields(q).controls);
            let b = l * g;
            r_inv * b.transpose() * p * l
        })
        .collect();
    Ok((gains, riccati))
}

/// The longest RK4 step of the sampled design's period maps (the reference's own
/// samples are 5e-3 apart by default; a step of `2.5e-3` at the ball's fastest plan
/// rates, about 30 rad/s, has `|A| dt < 0.1`, a relative error per step near 1e-7).
const MAX_STEP: f64 = 2.5e-3;

/// The control instants `0 = t_0 < t_1 < .. < t_K = T` of a sample-and-hold loop of
/// period `h` over `[0, T]`: `t_k = k h`, the last period shortened to land on `T`, one
/// shorter than `1e-9 h` absorbed (the closed-loop simulator's rule).
fn control_instants(h: f64, horizon: f64) -> Vec<f64> {
    let mut instants = vec![0.0];
    let mut k = 0u32;
    let mut t = 0.0;
    while t < horizon - 1e-9 * h {
        let next = (f64::from(k + 1) * h).min(horizon);
        t = if horizon - next < 1e-9 * h {
            horizon
        } else {
            next
        };
        instants.push(t);
        k += 1;
    }
    instants
}

/// The sampled design (see the module documentation): for each period
/// `[t_k, t_{k+1}]` the transition `Phi_k` and the control map `Gamma_k` of the
/// linearisation (gauge cut) under a control held over the period, by RK4 on pieces that
/// end at every reference sample and control instant (so no piece straddles a switch);
/// then the discrete Riccati recursion backward from `P_K = Q_f`:
///
/// `S = R h_k + Gamma^T P Gamma`, `K_k = S^-1 Gamma^T P Phi`,
/// `P_k = Q h_k + Phi^T P (Phi - Gamma K_k)`.
///
/// With a known `plant`, the error also obeys `e_{k+1} = .. + delta_k`, `delta_k` the
/// period's response to `d = L (F_plant - F)(q_ref, u_ref)` (`z' = A z + d`, `z(t_k) = 0`,
/// by the same RK4), and the affine recursion `w = P_{k+1} delta_k + s_{k+1}`,
/// `v_k = S^-1 Gamma^T w`, `s_k = (Phi - Gamma K_k)^T w`, `s_K = 0` gives the feed-forward
/// `v_k` (docs/control.md, "Feed-forward of a known plant").
fn sampled<Sys, const N: usize, const M: usize, const D: usize>(
    reference: &Reference<Sys, N, M>,
    weights: &LqrWeights<D, M>,
    period: f64,
    options: &LqrOptions,
    plant: Option<&Sys>,
) -> Result<SampledGains<M, N, D>, ControlError>
where
    Sys: TrackedSystem<N, M, D>,
{
    let system = reference.system();
    let times = reference.times();
    let instants = control_instants(period, reference.duration());
    let kept = D.saturating_sub(Sys::GAUGE);
    let derivative = |at, x: &SMatrix<f64, D, D>, y: &SMatrix<f64, D, M>, z: &SVector<f64, D>| {
        let (q, u) = reference.at_located(at);
        let lin = without_gauge(&linearise(system, &q, &u), Sys::GAUGE);
        let d = plant.map_or(SVector::<f64, D>::zeros(), |p| {
            let l = SMatrix::<f64, D, N>::from_rows(&system.chart_rows(&q).map(|r| r.transpose()));
            let mut d = l * (p.velocity(&q, &u) - system.velocity(&q, &u));
            d.rows_mut(kept, D - kept).fill(0.0);
            d
        });
        (lin.a * x, lin.a * y + lin.b, lin.a * z + d)
    };
    type Map<const D: usize, const M: usize> =
        (SMatrix<f64, D, D>, SMatrix<f64, D, M>, SVector<f64, D>);
    let mut maps: Vec<Map<D, M>> = Vec::with_capacity(instants.len());
    let (mut x, mut y, mut z) = (
        SMatrix::<f64, D, D>::identity(),
        SMatrix::<f64, D, M>::zeros(),
        SVector::<f64, D>::zeros(),
    );
    let mut next = instants.iter().skip(1).copied().peekable();
    let tolerance = |t: f64| 1e-12 * t.abs().max(1.0);
    for (i, window) in times.windows(2).enumerate() {
        let &[ta, tb] = window else {
            continue;
        };
        let range = i..i + 1;
        let at = |t: f64| reference.locate_in(t, &range);
        let mut s = ta;
        loop {
            // The piece ends at the next control instant inside the interval, or at its
            // end (an instant within rounding of the end closes the period there).
            let (e, closes) = match next.peek().copied() {
                Some(c) if c < tb - tolerance(tb) => (c, true),
                Some(c) if c <= tb + tolerance(tb) => (tb, true),
                _ => (tb, false),
            };
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let steps = ((e - s) / MAX_STEP).ceil().max(1.0) as u32;
            let dt = (e - s) / f64::from(steps);
            let half = dt / 2.0;
            for j in 0..steps {
                let t0 = s + dt * f64::from(j);
                let (k1x, k1y, k1z) = derivative(at(t0), &x, &y, &z);
                let (k2x, k2y, k2z) = derivative(
                    at(t0 + half),
                    &(x + k1x * half),
                    &(y + k1y * half),
                    &(z + k1z * half),
                );
                let (k3x, k3y, k3z) = derivative(
                    at(t0 + half),
                    &(x + k2x * half),
                    &(y + k2y * half),
                    &(z + k2z * half),
                );
                let (k4x, k4y, k4z) = derivative(
                    at(t0 + dt),
                    &(x + k3x * dt),
                    &(y + k3y * dt),
                    &(z + k3z * dt),
                );
                x += (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (dt / 6.0);
                y += (k1y + k2y * 2.0 + k3y * 2.0 + k4y) * (dt / 6.0);
                z += (k1z + k2z * 2.0 + k3z * 2.0 + k4z) * (dt / 6.0);
            }
            if closes {
                maps.push((x, y, z));
                x = SMatrix::identity();
                y = SMatrix::zeros();
                z = SVector::zeros();
                next.next();
            }
            if e >= tb {
                break;
            }
            s = e;
        }
    }
    let q_weight = weight_without_gauge(&weights.state, Sys::GAUGE);
    let mut p = weight_without_gauge(&weights.terminal, Sys::GAUGE);
    let limit = options.max_riccati_norm;
    let count = maps.len();
    let mut gains = vec![SMatrix::<f64, M, N>::zeros(); count];
    let mut riccati = vec![SMatrix::<f64, D, D>::zeros(); count];
    let mut feedforward =
        vec![SMatrix::<f64, M, 1>::zeros(); if plant.is_some() { count } else { 0 }];
    let mut affine = SVector::<f64, D>::zeros();
    for (k, (phi, gamma, delta)) in maps.iter().enumerate().rev() {
        let (Some(&t0), Some(&t1)) = (instants.get(k), instants.get(k + 1)) else {
            continue;
        };
        let dt = t1 - t0;
        let s_matrix = weights.control * dt + gamma.transpose() * p * gamma;
        let s_inv = s_matrix.try_inverse().ok_or(ControlError::RiccatiBlowUp {
            t: t0,
            norm: f64::INFINITY,
            limit,
        })?;
        let gain = s_inv * gamma.transpose() * p * phi;
        if let Some(v) = feedforward.get_mut(k) {
            let w = p * delta + affine;
            *v = s_inv * gamma.transpose() * w;
            affine = (phi - gamma * gain).transpose() * w;
        }
        p = (q_weight * dt + phi.transpose() * p * (phi - gamma * gain)).symmetric_part();
        let norm = p.norm();
        if !(norm.is_finite() && norm <= limit) {
            return Err(ControlError::RiccatiBlowUp { t: t0, norm, limit });
        }
        let (q, _) = reference.at(t0)?;
        let l = SMatrix::<f64, D, N>::from_rows(&system.chart_rows(&q).map(|row| row.transpose()));
        if let (Some(g), Some(r)) = (gains.get_mut(k), riccati.get_mut(k)) {
            *g = gain * l;
            *r = p;
        }
    }
    Ok((gains, riccati, feedforward))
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
        Self::build(reference, weights, options, None)
    }

    /// The sampled-design tracker of `reference` with a feed-forward against a known
    /// `plant` (the model with another parameter): the plant's error dynamics carry the
    /// known term `d = L (F_plant - F)(q_ref, u_ref)`, and the law minimising the same
    /// cost adds `-v_k` ([`set_feedforward_scale`](Self::set_feedforward_scale) scales it;
    /// 1 after construction; docs/control.md, "Feed-forward of a known plant").
    ///
    /// Errors: those of [`new`](Self::new), and [`ControlError::InvalidSetting`] when
    /// `options` has no sample period (the feed-forward is of the sampled design).
    pub fn with_plant(
        reference: Reference<Sys, N, M>,
        weights: LqrWeights<D, M>,
        options: &LqrOptions,
        plant: &Sys,
    ) -> Result<Self, ControlError> {
        if options.sample_period.is_none() {
            return Err(ControlError::InvalidSetting {
                setting: "sample_period",
                value: f64::NAN,
                requirement: "the feed-forward against a known plant needs the sampled design (a sample period)",
            });
        }
        Self::build(reference, weights, options, Some(plant))
    }

    fn build(
        reference: Reference<Sys, N, M>,
        weights: LqrWeights<D, M>,
        options: &LqrOptions,
        plant: Option<&Sys>,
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
        if let Some(period) = options.sample_period {
            if !(period.is_finite() && period > 0.0) {
                return Err(ControlError::InvalidSetting {
                    setting: "sample_period",
                    value: period,
                    requirement: "must be finite and > 0",
                });
            }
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
        let (gains, riccati, feedforward) = match options.sample_period {
            Some(period) => sampled::<Sys, N, M, D>(&reference, &weights, period, options, plant)?,
            None => {
                let (gains, riccati) =
                    continuous::<Sys, N, M, D, DD>(&reference, &weights, &r_inv, options)?;
                (gains, riccati, Vec::new())
            }
        };
        Ok(Self {
            reference,
            weights,
            gains,
            riccati,
            gramian_singular_values: singular_values,
            period: options.sample_period,
            feedforward,
            feedforward_scale: 1.0,
        })
    }

    /// Scales the feed-forward of [`with_plant`](Self::with_plant): `v_k` is linear in
    /// `d`, so for a plant whose field differs from the model's by `scale` times the
    /// designed plant's difference (a system affine in a parameter: the ball's field in
    /// its radius) the law with `scale v_k` is that plant's. 0 turns it off.
    ///
    /// Errors: [`ControlError::InvalidSetting`] for a non-finite scale.
    pub fn set_feedforward_scale(&mut self, scale: f64) -> Result<(), ControlError> {
        if !scale.is_finite() {
            return Err(ControlError::InvalidSetting {
                setting: "feedforward_scale",
                value: scale,
                requirement: "must be finite",
            });
        }
        self.feedforward_scale = scale;
        Ok(())
    }

    /// The factor the feed-forward is applied with.
    pub fn feedforward_scale(&self) -> f64 {
        self.feedforward_scale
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
        let outside = || ControlError::OutsideReference {
            t,
            start: 0.0,
            end: self.reference.duration(),
        };
        let mut feedforward = SVector::<f64, M>::zeros();
        let gain = match self.period {
            // The period containing `t` (an instant `k h` within rounding is period k).
            Some(h) => {
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let k = ((t / h) * (1.0 + 1e-12) + 1e-9).floor() as usize;
                let last = self.gains.len().saturating_sub(1);
                if let Some(v) = self.feedforward.get(k.min(last)) {
                    feedforward = v * self.feedforward_scale;
                }
                *self.gains.get(k.min(last)).ok_or_else(outside)?
            }
            None => {
                let s = at.fraction();
                let (Some(ka), Some(kb)) =
                    (self.gains.get(at.index()), self.gains.get(at.index() + 1))
                else {
                    return Err(outside());
                };
                ka * (1.0 - s) + kb * s
            }
        };
        let u = u_ref - gain * (measured - q_ref) - feedforward;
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
