//! Point stabilisation by sampled re-planning (docs/control.md, "Point stabilisation").
//!
//! The controller plans from the measured state to the goal with the existing planners
//! (the dissertation's where it has one for the surface, else turn-geodesic-turn), and
//! applies the plan as it stands. Each of the plan's three steps lasts a whole number
//! `k` of control periods (`Timing::StepDuration(k h)`), so every switch falls on a
//! control instant and sample and hold applies the plan exactly. The controller re-plans
//! from the measured state only when the plan has ended, after `3 k` periods.
//!
//! Re-planning every period from the first step would never leave it. A turn-go-turn
//! plan begins with a turn, and after one period of it a new plan begins with the rest of
//! that turn, again over a whole step. Re-planning at the plan's end avoids that. Without
//! a disturbance the first plan reaches the goal to the planner's verification error, in
//! `3 k` periods. With a disturbance each plan starts from the measured state, so the
//! error at the end of a plan is what the disturbance adds during it, whatever the error
//! before. The error is bounded by the noise level and does not accumulate.
//!
//! Turn-geodesic-turn drives forwards or backwards, whichever faces the geodesic within
//! `pi / 2` ([`GeneralOptions::with_reverse`]), so its first turn is at most `pi / 2`.
//! Near the goal a turn-go-turn plan is still discontinuous: an offset of `eps` across
//! the heading is planned as a turn of up to `pi / 2` (`pi` for the dissertation's
//! planners, which drive forwards), a roll of `eps` and a turn back. So a
//! measured state within `hold_tolerance` of the goal (default 1e-10, below the 1e-9 the
//! controller is measured against; the largest ambient difference relative to
//! `max(|x|, 1)`) is not planned from: the controller holds, braking the disk's rates to
//! zero over one period.
//!
//! Where the dissertation has no planner for the surface the general planner plans with
//! each of the system's [`PointToPoint::general_timings`] in turn. The ball's first is
//! the general roll plan with its first roll of zero length: ten rolls, like the
//! dissertation's 10-step plan, so one plan of steps of one period ends after 10
//! periods; if its solve does not converge, the eleven-roll plan.
//!
//! The rolling disk's plans go from rest to rest. Each step has two phases of `k h / 2`
//! (`k` must be even). A measured state with non-zero rates `w` is planned from at rest.
//! The first phase's accelerations get `-w / (k h / 2)`, which brings the rates to the
//! plan's at the phase's end.

use crate::ball::BallRates;
use crate::closed_loop::Controller;
use crate::error::ControlError;
use crate::model::ControlVector;
use chaplygin_geometry::AnySurface;
use chaplygin_integrator::Segment;
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::dynamic::KnifeEdgeDynamicControls;
use chaplygin_planners::{
    DiskControls, GeneralOptions, KnifeEdgeControls, PlanError, PlanOptions, Timing,
};
use chaplygin_systems::{
    ConfigurationManifold, KnifeEdge, KnifeEdgeDynamic, KnifeEdgeState, RollingDisk,
    RollingDiskState, RollingSphere, RollingSphereState,
};
use nalgebra::{SVector, Vector2};

/// A system the re-planning controller can plan for: its endpoints, its plan's schedule
/// and the rates it must be at rest in.
pub trait PointToPoint<const N: usize>: ConfigurationManifold<N> {
    /// The typed controls.
    type Controls: ControlVector<2>;
    /// The surface the planners plan on.
    fn plan_surface(&self) -> &AnySurface;
    /// The endpoints from `from` (at rest) to `goal`.
    fn endpoints(&self, from: &SVector<f64, N>, goal: &SVector<f64, N>) -> Endpoints;
    /// The plan's constant-control segments.
    fn schedule(&self, plan: &AnyPlan) -> Vec<Segment<2>>;
    /// The rates of `q` that a rest-to-rest plan needs at zero (none for the knife edge).
    fn rates(&self, q: &SVector<f64, N>) -> Vector2<f64>;
    /// Segments per step (the disk's step has two phases).
    fn phases(&self) -> u32;
    /// The largest ambient difference between `q` and `goal` in the coordinates the goal
    /// fixes (all of them unless a system's goal leaves a gauge free).
    fn goal_offset(&self, q: &SVector<f64, N>, goal: &SVector<f64, N>) -> f64 {
        (q - goal).amax()
    }
    /// Whether to plan with the general planner only, skipping the dissertation's (by
    /// default the dissertation's planner is used where it has one for the surface).
    fn general_only(&self) -> bool {
        false
    }
    /// The timings the general planner is tried with, in order, for steps of `step`
    /// (the first that plans is applied): by default one, every step `step` long.
    fn general_timings(&self, step: f64) -> Vec<Timing> {
        vec![Timing::StepDuration(step)]
    }
}

impl PointToPoint<6> for KnifeEdge<AnySurface> {
    type Controls = KnifeEdgeControls;
    fn plan_surface(&self) -> &AnySurface {
        self.surface()
    }
    fn endpoints(&self, from: &SVector<f64, 6>, goal: &SVector<f64, 6>) -> Endpoints {
        Endpoints::KnifeEdge {
            start: KnifeEdgeState::from_vector(from),
            goal: KnifeEdgeState::from_vector(goal),
        }
    }
    fn schedule(&self, plan: &AnyPlan) -> Vec<Segment<2>> {
        match plan {
            AnyPlan::KnifeEdge(p) => p
                .segments
                .iter()
                .map(|s| Segment::new(s.duration, s.controls.to_vector()))
                .collect(),
            _ => Vec::new(),
        }
    }
    fn rates(&self, _q: &SVector<f64, 6>) -> Vector2<f64> {
        Vector2::zeros()
    }
    fn phases(&self) -> u32 {
        1
    }
}

impl PointToPoint<8> for RollingDisk<AnySurface> {
    type Controls = DiskControls;
    fn plan_surface(&self) -> &AnySurface {
        self.surface()
    }
    fn endpoints(&self, from: &SVector<f64, 8>, goal: &SVector<f64, 8>) -> Endpoints {
        let rest = |q: &SVector<f64, 8>| RollingDiskState {
            roll_rate: 0.0,
            steer_rate: 0.0,
            ..RollingDiskState::from_vector(q)
        };
        Endpoints::RollingDisk {
            disk_radius: self.radius(),
            start: rest(from),
            goal: rest(goal),
        }
    }
    fn schedule(&self, plan: &AnyPlan) -> Vec<Segment<2>> {
        match plan {
            AnyPlan::RollingDisk(p) => p
                .segments
                .iter()
                .map(|s| Segment::new(s.duration, s.controls.to_vector()))
                .collect(),
            _ => Vec::new(),
        }
    }
    fn rates(&self, q: &SVector<f64, 8>) -> Vector2<f64> {
        let s = RollingDiskState::from_vector(q);
        Vector2::new(s.roll_rate, s.steer_rate)
    }
    fn phases(&self) -> u32 {
        2
    }
}

/// The dynamic knife edge plans its configuration with the knife edge's general planner
/// (turn-geodesic-turn, three steps on every surface) and
/// drives each kinematic step `(T, u)` as two phases of `T / 2` at the accelerations
/// `4 u / T` and `-4 u / T`: the rates rise from rest to `2 u` and fall back, so the
/// configuration follows the field `u . g` reparametrised in time (the time scaling
/// (4.9) with a triangle profile) and ends the step where the kinematic one ends, at rest.
impl PointToPoint<8> for KnifeEdgeDynamic<AnySurface> {
    type Controls = KnifeEdgeDynamicControls;
    fn plan_surface(&self) -> &AnySurface {
        self.surface()
    }
    fn endpoints(&self, from: &SVector<f64, 8>, goal: &SVector<f64, 8>) -> Endpoints {
        let pose = |q: &SVector<f64, 8>| KnifeEdgeState::from_vector(&Self::configuration(q));
        Endpoints::KnifeEdge {
            start: pose(from),
            goal: pose(goal),
        }
    }
    fn schedule(&self, plan: &AnyPlan) -> Vec<Segment<2>> {
        match plan {
            AnyPlan::KnifeEdge(p) => p
                .segments
                .iter()
                .filter(|s| s.duration > 0.0)
                .flat_map(|s| {
                    let accel = s.controls.to_vector() * (4.0 / s.duration);
                    [
                        Segment::new(s.duration / 2.0, accel),
                        Segment::new(s.duration / 2.0, -accel),
                    ]
                })
                .collect(),
            _ => Vec::new(),
        }
    }
    fn rates(&self, q: &SVector<f64, 8>) -> Vector2<f64> {
        Self::rates(q)
    }
    fn phases(&self) -> u32 {
        2
    }
    /// Turn-geodesic-turn everywhere: three steps, six phases (the dissertation's torus
    /// plan has seven steps, fourteen phases).
    fn general_only(&self) -> bool {
        true
    }
}

/// The ball plans with the dissertation's 10-step plan on the plane and the sphere and the
/// LM-solved roll plan elsewhere; its goal is `(x, R)`, the frame a gauge (the planners
/// do not take the goal's frame as a goal either).
impl PointToPoint<18> for RollingSphere<AnySurface> {
    type Controls = BallRates;
    fn plan_surface(&self) -> &AnySurface {
        self.surface()
    }
    fn endpoints(&self, from: &SVector<f64, 18>, goal: &SVector<f64, 18>) -> Endpoints {
        Endpoints::RollingSphere {
            ball_radius: self.radius(),
            start: RollingSphereState::from_vector(from),
            goal: RollingSphereState::from_vector(goal),
        }
    }
    fn schedule(&self, plan: &AnyPlan) -> Vec<Segment<2>> {
        match plan {
            AnyPlan::RollingSphere(p) => p
                .segments
                .iter()
                .map(|s| Segment::new(s.duration, s.controls.to_vector()))
                .collect(),
            _ => Vec::new(),
        }
    }
    fn rates(&self, _q: &SVector<f64, 18>) -> Vector2<f64> {
        Vector2::zeros()
    }
    fn phases(&self) -> u32 {
        1
    }
    /// The contact point and the attitude (the first 12 coordinates).
    fn goal_offset(&self, q: &SVector<f64, 18>, goal: &SVector<f64, 18>) -> f64 {
        (q - goal).fixed_rows::<12>(0).amax()
    }
    /// The general roll plan with its first roll of zero length (ten rolls, as many as
    /// the dissertation's plan), then, if that does not converge, all eleven.
    fn general_timings(&self, step: f64) -> Vec<Timing> {
        let ten = (0..=10).map(|k| f64::from(k) * step).collect();
        vec![Timing::SwitchTimes(ten), Timing::StepDuration(step)]
    }
}

/// The re-planning controller (see the module documentation).
#[derive(Debug, Clone)]
pub struct Replanner<Sys, const N: usize> {
    model: Sys,
    goal: SVector<f64, N>,
    period: f64,
    periods_per_step: u32,
    plan: Vec<Segment<2>>,
    plan_start: f64,
    replans: Vec<f64>,
    hold_tolerance: f64,
}

impl<Sys: PointToPoint<N>, const N: usize> Replanner<Sys, N> {
    /// The controller of `model` to `goal` (projected onto `Q`), for the control
    /// `period`, each plan step lasting `periods_per_step` periods.
    ///
    /// Errors: [`ControlError::InvalidSetting`] for a non-positive or non-finite period,
    /// zero periods per step, or an odd number for the disk (its steps have two phases);
    /// the goal's projection error.
    pub fn new(
        model: Sys,
        goal: &SVector<f64, N>,
        period: f64,
        periods_per_step: u32,
    ) -> Result<Self, ControlError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(ControlError::InvalidSetting {
                setting: "control_period",
                value: period,
                requirement: "must be finite and > 0",
            });
        }
        if periods_per_step == 0 || periods_per_step % model.phases() != 0 {
            return Err(ControlError::InvalidSetting {
                setting: "periods_per_step",
                value: f64::from(periods_per_step),
                requirement: "must be a positive multiple of the segments per step (1 for the knife edge and the ball, 2 for the rolling disk and the dynamic knife edge)",
            });
        }
        let goal = model.project(goal)?;
        Ok(Self {
            model,
            goal,
            period,
            periods_per_step,
            plan: Vec::new(),
            plan_start: 0.0,
            replans: Vec::new(),
            hold_tolerance: 1e-10,
        })
    }

    /// Sets the distance to the goal under which the controller holds instead of
    /// planning (finite, `>= 0`; see the module documentation).
    ///
    /// Errors: [`ControlError::InvalidSetting`] for a negative or non-finite value.
    pub fn with_hold_tolerance(mut self, tolerance: f64) -> Result<Self, ControlError> {
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(ControlError::InvalidSetting {
                setting: "hold_tolerance",
                value: tolerance,
                requirement: "must be finite and >= 0",
            });
        }
        self.hold_tolerance = tolerance;
        Ok(self)
    }

    /// The goal (on `Q`).
    pub fn goal(&self) -> &SVector<f64, N> {
        &self.goal
    }

    /// The times at which a plan was made.
    pub fn replans(&self) -> &[f64] {
        &self.replans
    }

    /// The duration of the current plan (every step `periods_per_step` periods; three
    /// steps, or more where the dissertation's plan has more).
    pub fn plan_duration(&self) -> f64 {
        self.plan.iter().map(|s| s.duration).sum()
    }

    /// The general planner with each of the model's [`general_timings`](PointToPoint::general_timings)
    /// in turn: the first plan, or the last refusal.
    fn plan_general(&self, endpoints: &Endpoints, step: f64) -> Result<AnyPlan, PlanError> {
        let surface = self.model.plan_surface();
        let general = |timing: &Timing| {
            any::plan_on_surface(
                surface,
                endpoints,
                timing,
                &PlanOptions::default(),
                &GeneralOptions::default().with_reverse(true),
            )
        };
        let mut outcome = None;
        for timing in self.model.general_timings(step) {
            let planned = general(&timing);
            let done = planned.is_ok();
            outcome = Some(planned);
            if done {
                break;
            }
        }
        outcome.unwrap_or_else(|| general(&Timing::StepDuration(step)))
    }

    fn replan(&mut self, t: f64, measured: &SVector<f64, N>) -> Result<(), ControlError> {
        let from = self.model.project(measured)?;
        let scale = from.fixed_rows::<3>(0).norm().max(1.0);
        if self.model.goal_offset(&from, &self.goal) <= self.hold_tolerance * scale {
            let brake = -self.model.rates(&from) / self.period;
            self.plan = vec![Segment::new(self.period, brake)];
            self.plan_start = t;
            return Ok(());
        }
        let step = f64::from(self.periods_per_step) * self.period;
        let timing = Timing::StepDuration(step);
        let endpoints = self.model.endpoints(&from, &self.goal);
        let surface = self.model.plan_surface();
        let plan = if self.model.general_only() {
            self.plan_general(&endpoints, step)
        } else {
            any::plan(surface, &endpoints, &timing, &PlanOptions::default())
        };
        let plan = match plan {
            Err(PlanError::UnsupportedSurface { .. }) => self.plan_general(&endpoints, step),
            other => other,
        }?;
        let mut schedule = self.model.schedule(&plan);
        if let Some(first) = schedule.first_mut() {
            if first.duration > 0.0 {
                first.controls -= self.model.rates(&from) / first.duration;
            }
        }
        self.plan = schedule;
        self.plan_start = t;
        self.replans.push(t);
        Ok(())
    }
}

impl<Sys: PointToPoint<N>, const N: usize> Controller<N, 2> for Replanner<Sys, N> {
    type Controls = Sys::Controls;
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, N>,
    ) -> Result<Sys::Controls, ControlError> {
        if let Some((index, value)) = measured.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ControlError::NonFiniteMeasurement {
                index,
                value: *value,
            });
        }
        // A time within 1e-9 of a period of the plan's end is that end (rounding of k h).
        let slack = 1e-9 * self.period;
        let elapsed = t - self.plan_start;
        if self.plan.is_empty() || elapsed < -slack || elapsed >= self.plan_duration() - slack {
            self.replan(t, measured)?;
        }
        let elapsed = t - self.plan_start;
        let mut end = 0.0;
        let mut controls = Vector2::zeros();
        for s in &self.plan {
            end += s.duration;
            if elapsed < end - slack {
                controls = s.controls;
                break;
            }
        }
        Ok(Sys::Controls::from_vector(&controls))
    }
}

/// A tracker handing over to point stabilisation: `tracker` until `switch_time` (the end
/// of a rest-to-rest reference), then `replanner` to the reference's goal from the
/// measured state (docs/control.md, "Re-planning after a tracked plan").
#[derive(Debug, Clone)]
pub struct Handover<T, R> {
    tracker: T,
    replanner: R,
    switch_time: f64,
}

impl<T, R> Handover<T, R> {
    /// `tracker` for `t < switch_time`, `replanner` from then on.
    ///
    /// Errors: [`ControlError::InvalidSetting`] for a negative or non-finite switch time.
    pub fn new(tracker: T, replanner: R, switch_time: f64) -> Result<Self, ControlError> {
        if !(switch_time.is_finite() && switch_time >= 0.0) {
            return Err(ControlError::InvalidSetting {
                setting: "switch_time",
                value: switch_time,
                requirement: "must be finite and >= 0",
            });
        }
        Ok(Self {
            tracker,
            replanner,
            switch_time,
        })
    }

    /// The re-planning controller (its plan times).
    pub fn replanner(&self) -> &R {
        &self.replanner
    }

    /// The time of the handover.
    pub fn switch_time(&self) -> f64 {
        self.switch_time
    }
}

impl<T, R, const N: usize> Controller<N, 2> for Handover<T, R>
where
    T: Controller<N, 2>,
    R: Controller<N, 2>,
{
    type Controls = R::Controls;
    fn control(&mut self, t: f64, measured: &SVector<f64, N>) -> Result<R::Controls, ControlError> {
        // A call within 1e-9 of the switch time is at it (rounding of k h).
        if t < self.switch_time - 1e-9 * self.switch_time.max(1.0) {
            let u = self.tracker.control(t, measured)?.to_vector();
            Ok(R::Controls::from_vector(&u))
        } else {
            self.replanner.control(t, measured)
        }
    }
}
