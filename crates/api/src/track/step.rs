//! A `track` request's controller on its own, stepped by the caller: the reference
//! integrated and the law built exactly as [`run`](super::run) builds them, then
//! `control(t, measured)` whenever the caller asks (the Python module's `Controller`,
//! closing the loop around any plant). The disturbance, the plant and the horizon of the
//! request are the caller's business; the plant's start is checked and reported as
//! `run` reports it.

use super::{
    BALL_ERRORS, DISK_ERRORS, DYNAMIC_ERRORS, GeometricLaw, KNIFE_ERRORS, Law, Request, Tracked,
    control_error, knife_edge_dynamic_setup, knife_edge_dynamic_weights, knife_edge_setup,
    knife_edge_weights, rolling_disk_setup, rolling_disk_weights, rolling_sphere_setup,
    rolling_sphere_weights,
};
use super::{ControllerKind, Setup};
use crate::error::ApiError;
use chaplygin_control::TrackedSystem;
use chaplygin_control::chart::local;
use chaplygin_control::{ControlError, ControlVector, Controller, PointToPoint, Reference};
use chaplygin_geometry::AnySurface;
use chaplygin_systems::{ControlAffine, KnifeEdge, KnifeEdgeDynamic, RollingDisk, RollingSphere};
use nalgebra::SVector;

/// The law of one system with its reference and the plant's start.
struct Step<Sys: GeometricLaw<N>, const N: usize, const D: usize, const DD: usize> {
    reference: Reference<Sys, N, 2>,
    law: Law<Sys, N, D, DD>,
    gramian: Option<Vec<f64>>,
    start: SVector<f64, N>,
}

impl<Sys, const N: usize, const D: usize, const DD: usize> Step<Sys, N, D, DD>
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + GeometricLaw<N>,
{
    fn build(
        setup: Setup<Sys, N>,
        segments: &[chaplygin_integrator::Segment<2>],
        request: &Request,
        default_weights: chaplygin_control::LqrWeights<D, 2>,
    ) -> Result<Self, ApiError> {
        let reference = Reference::from_segments(
            &setup.model,
            &setup.q_ref0,
            segments,
            &request.integrator.config,
            request.reference_dt,
        )
        .map_err(control_error)?;
        let (law, gramian) = Law::build(
            &reference,
            &request.controller,
            default_weights,
            setup.goal.as_ref(),
            request.control_period,
        )?;
        Ok(Self {
            reference,
            law,
            gramian,
            start: setup.q0,
        })
    }

    fn control(&mut self, t: f64, measured: &[f64]) -> Result<[f64; 2], ApiError> {
        let q = measured_state::<N>(measured)?;
        let u = self.law.control(t, &q).map_err(step_error)?.to_vector();
        Ok([u.x, u.y])
    }

    fn reference_at(&self, t: f64) -> Result<(Vec<f64>, [f64; 2]), ApiError> {
        let (q, u) = self.reference.at(t).map_err(step_error)?;
        Ok((q.as_slice().to_vec(), [u.x, u.y]))
    }

    fn error(&self, t: f64, measured: &[f64]) -> Result<Vec<f64>, ApiError> {
        let q = measured_state::<N>(measured)?;
        let (q_ref, _) = self.reference.at(t).map_err(step_error)?;
        Ok(local(self.reference.system(), &q_ref, &q)
            .as_slice()
            .to_vec())
    }
}

/// `measured` as an ambient state of `N` finite numbers (the argument `q`).
fn measured_state<const N: usize>(measured: &[f64]) -> Result<SVector<f64, N>, ApiError> {
    if measured.len() != N {
        return Err(ApiError::invalid(
            "q",
            format!(
                "expected the ambient state, {N} numbers, got {}",
                measured.len()
            ),
        ));
    }
    if let Some((i, v)) = measured.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ApiError::invalid(
            format!("q[{i}]"),
            format!("{v} is not finite"),
        ));
    }
    Ok(SVector::from_column_slice(measured))
}

/// A control-layer error of one step as the argument it concerns (`t` outside the
/// reference), else as [`run`](super::run) reports it.
fn step_error(error: ControlError) -> ApiError {
    match error {
        e @ ControlError::OutsideReference { .. } => ApiError::invalid("t", e.to_string()),
        other => control_error(other),
    }
}

enum Stepper {
    KnifeEdge(Step<KnifeEdge<AnySurface>, 6, 3, 9>),
    RollingDisk(Step<RollingDisk<AnySurface>, 8, 5, 25>),
    RollingSphere(Box<Step<RollingSphere<AnySurface>, 18, 6, 36>>),
    KnifeEdgeDynamic(Step<KnifeEdgeDynamic<AnySurface>, 8, 5, 25>),
}

/// Runs `$body` with `$s` the [`Step`] of `$stepper`.
macro_rules! with_step {
    ($stepper:expr, $s:ident => $body:expr) => {
        match $stepper {
            Stepper::KnifeEdge($s) => $body,
            Stepper::RollingDisk($s) => $body,
            Stepper::RollingSphere($s) => $body,
            Stepper::KnifeEdgeDynamic($s) => $body,
        }
    };
}

/// The controller of a `track` request, built as [`run`](super::run) builds it, for a
/// caller's own loop: `control(t, q)` gives the controls to hold from `t` on.
pub struct StepController {
    stepper: Stepper,
    kind: ControllerKind,
    control_period: f64,
    horizon: f64,
    control_names: [&'static str; 2],
    state_names: Vec<&'static str>,
    error_names: &'static [&'static str],
}

impl StepController {
    /// The controller of a validated request: the plant's and the reference's starts
    /// checked (and projected) as [`run`](super::run) checks them, the reference
    /// integrated, the law built.
    pub fn new(request: &Request) -> Result<Self, ApiError> {
        let (stepper, control_names, state_names, error_names): (_, _, _, &[&str]) =
            match &request.system {
                Tracked::KnifeEdge {
                    start,
                    reference_start,
                    segments,
                    goal,
                } => {
                    let setup = knife_edge_setup(request, start, reference_start, goal.as_ref())?;
                    let names = (setup.model.control_names(), setup.model.state_names());
                    let step = Step::build(setup, segments, request, knife_edge_weights())?;
                    (
                        Stepper::KnifeEdge(step),
                        names.0,
                        names.1.to_vec(),
                        &KNIFE_ERRORS,
                    )
                }
                Tracked::RollingDisk {
                    disk_radius,
                    plant_radius,
                    start,
                    reference_start,
                    segments,
                    goal,
                } => {
                    let setup = rolling_disk_setup(
                        request,
                        *disk_radius,
                        *plant_radius,
                        start,
                        reference_start,
                        goal.as_ref(),
                    )?;
                    let names = (setup.model.control_names(), setup.model.state_names());
                    let step = Step::build(setup, segments, request, rolling_disk_weights())?;
                    (
                        Stepper::RollingDisk(step),
                        names.0,
                        names.1.to_vec(),
                        &DISK_ERRORS,
                    )
                }
                Tracked::KnifeEdgeDynamic {
                    start,
                    reference_start,
                    segments,
                    goal,
                } => {
                    let setup =
                        knife_edge_dynamic_setup(request, start, reference_start, goal.as_ref())?;
                    let names = (setup.model.control_names(), setup.model.state_names());
                    let step = Step::build(setup, segments, request, knife_edge_dynamic_weights())?;
                    (
                        Stepper::KnifeEdgeDynamic(step),
                        names.0,
                        names.1.to_vec(),
                        &DYNAMIC_ERRORS,
                    )
                }
                Tracked::RollingSphere {
                    ball_radius,
                    plant_radius,
                    start,
                    reference_start,
                    segments,
                    goal,
                } => {
                    let (setup, resolved) = rolling_sphere_setup(
                        request,
                        *ball_radius,
                        *plant_radius,
                        start,
                        reference_start,
                        goal.as_deref(),
                        segments,
                    )?;
                    let names = (setup.model.control_names(), setup.model.state_names());
                    let step = Step::build(setup, &resolved, request, rolling_sphere_weights())?;
                    (
                        Stepper::RollingSphere(Box::new(step)),
                        names.0,
                        names.1.to_vec(),
                        &BALL_ERRORS,
                    )
                }
            };
        Ok(Self {
            stepper,
            kind: request.controller.kind(),
            control_period: request.control_period,
            horizon: request.horizon,
            control_names,
            state_names,
            error_names,
        })
    }

    /// The controls `u` (in the order of [`control_names`](Self::control_names)) to
    /// hold from `t` on, given the measured ambient state `q`. Errors: `q` not `N`
    /// finite numbers, `t` outside the reference, the law's own failures.
    pub fn control(&mut self, t: f64, q: &[f64]) -> Result<[f64; 2], ApiError> {
        with_step!(&mut self.stepper, s => s.control(t, q))
    }

    /// The reference's state and controls at `t`.
    pub fn reference(&self, t: f64) -> Result<(Vec<f64>, [f64; 2]), ApiError> {
        with_step!(&self.stepper, s => s.reference_at(t))
    }

    /// The error `e = local(q_ref(t), q)` in the model's chart, as `track` reports it.
    pub fn error(&self, t: f64, q: &[f64]) -> Result<Vec<f64>, ApiError> {
        with_step!(&self.stepper, s => s.error(t, q))
    }

    /// The plant's start as `track` integrates it (projected onto `Q` when the
    /// integrator projects).
    pub fn start(&self) -> Vec<f64> {
        with_step!(&self.stepper, s => s.start.as_slice().to_vec())
    }

    /// LQR: the singular values of the reachability Gramian over the reference.
    pub fn gramian_singular_values(&self) -> Option<&[f64]> {
        with_step!(&self.stepper, s => s.gramian.as_deref())
    }

    /// The reference's duration.
    pub fn duration(&self) -> f64 {
        with_step!(&self.stepper, s => s.reference.duration())
    }

    /// The kind of law.
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// The request's control period.
    pub fn control_period(&self) -> f64 {
        self.control_period
    }

    /// The request's horizon.
    pub fn horizon(&self) -> f64 {
        self.horizon
    }

    /// The system's control names.
    pub fn control_names(&self) -> [&'static str; 2] {
        self.control_names
    }

    /// The names of the ambient state coordinates, in the order of `q`.
    pub fn state_names(&self) -> &[&'static str] {
        &self.state_names
    }

    /// The names of the error components.
    pub fn error_names(&self) -> &'static [&'static str] {
        self.error_names
    }
}
