//! The step API and the closed-loop simulator built on it (docs/control.md,
//! "Closed loop").
//!
//! A [`Controller`] maps a time and a measured state to typed controls; nothing else of
//! it is seen by the simulator, so the same object runs inside a user's own loop or on
//! hardware. [`simulate_closed_loop`] samples the plant's state every `control_period`,
//! asks the controller, holds the answer constant for the period (sample and hold) and
//! integrates the plant with the integrator's [`simulate`]. The plant is any system
//! with the same state layout: the model's, or one on another surface or with another
//! radius (a mismatch the controller does not know about).
//!
//! A seeded [`Disturbance`] adds, every period, Gaussian noise to the measurement
//! (each ambient coordinate) and to the controls (relative and additive), then
//! saturates them; the segments reported are what the plant received. At the end of a
//! period the plant may slip: with probability `1 - exp(-slip_rate h)` its heading is
//! kicked by a Gaussian angle about the normal ([`Slip`]), and the kick is recorded.
//! The noise is drawn from Xoshiro256++ seeded by `seed` (`rand_xoshiro`), Gaussian by
//! Box-Muller, in a fixed order per period (measurement, relative, additive, slip), so
//! a run is reproducible from its seed.

use crate::chart::local;
use crate::error::ControlError;
use crate::model::{ControlVector, Slip, TrackedSystem};
use crate::reference::Reference;
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::{ConfigurationManifold, ControlAffine};
use nalgebra::SVector;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A feedback law: typed controls from the time and the measured ambient state.
pub trait Controller<const N: usize, const M: usize> {
    /// The typed controls (the planners' control structs).
    type Controls: ControlVector<M>;

    /// The controls to apply from `t` on, given the measured state.
    fn control(
        &mut self,
        t: f64,
        measured: &SVector<f64, N>,
    ) -> Result<Self::Controls, ControlError>;
}

/// Seeded disturbances of a closed-loop run (all off by default).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Disturbance<const M: usize> {
    /// The seed of the noise stream.
    pub seed: u64,
    /// Standard deviation of the Gaussian noise added to each measured ambient
    /// coordinate (the controller sees the state off `Q` by that much).
    pub measurement: f64,
    /// Standard deviation of the relative noise on each control: `u_i (1 + eps_i)`.
    pub control_relative: f64,
    /// Standard deviation of the Gaussian noise added to each control.
    pub control_additive: f64,
    /// `|u_i| <= limit_i` after the noise (`None`: no saturation).
    pub saturation: Option<SVector<f64, M>>,
    /// Heading kicks per unit time (a Poisson rate; at most one kick per period).
    pub slip_rate: f64,
    /// Standard deviation of a kick's angle (radians).
    pub slip_angle: f64,
}

impl<const M: usize> Default for Disturbance<M> {
    fn default() -> Self {
        Self {
            seed: 0,
            measurement: 0.0,
            control_relative: 0.0,
            control_additive: 0.0,
            saturation: None,
            slip_rate: 0.0,
            slip_angle: 0.0,
        }
    }
}

impl<const M: usize> Disturbance<M> {
    fn validate(&self) -> Result<(), ControlError> {
        for (setting, value) in [
            ("disturbance.measurement", self.measurement),
            ("disturbance.control_relative", self.control_relative),
            ("disturbance.control_additive", self.control_additive),
            ("disturbance.slip_rate", self.slip_rate),
            ("disturbance.slip_angle", self.slip_angle),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::InvalidSetting {
                    setting,
                    value,
                    requirement: "must be finite and >= 0",
                });
            }
        }
        if let Some(limits) = &self.saturation {
            if let Some(value) = limits
                .iter()
                .copied()
                .find(|l| !(l.is_finite() && *l > 0.0))
            {
                return Err(ControlError::InvalidSetting {
                    setting: "disturbance.saturation",
                    value,
                    requirement: "every limit must be finite and > 0",
                });
            }
        }
        Ok(())
    }
}

/// A standard Gaussian draw (Box-Muller on two uniforms; `1 - u` in `(0, 1]` keeps the
/// logarithm finite).
fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let (u1, u2) = (rng.random::<f64>(), rng.random::<f64>());
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The settings of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ClosedLoopOptions<const M: usize> {
    /// The sample-and-hold period (finite, > 0, at most the horizon).
    pub control_period: f64,
    /// The run's length (finite, > 0, at most the reference's duration).
    pub horizon: f64,
    /// How the plant is integrated over each period.
    pub integrator: IntegratorConfig,
    /// The disturbances (none by default).
    pub disturbance: Disturbance<M>,
}

impl<const M: usize> ClosedLoopOptions<M> {
    /// `control_period` and `horizon` with the integrator's default configuration and no
    /// disturbance.
    pub fn new(control_period: f64, horizon: f64) -> Self {
        Self {
            control_period,
            horizon,
            integrator: IntegratorConfig::default(),
            disturbance: Disturbance::default(),
        }
    }

    /// Sets [`disturbance`](Self::disturbance).
    #[must_use]
    pub fn with_disturbance(mut self, disturbance: Disturbance<M>) -> Self {
        self.disturbance = disturbance;
        self
    }

    /// Sets [`integrator`](Self::integrator).
    #[must_use]
    pub fn with_integrator(mut self, integrator: IntegratorConfig) -> Self {
        self.integrator = integrator;
        self
    }

    fn validate(&self, reference_duration: f64) -> Result<(), ControlError> {
        if !(self.horizon.is_finite() && self.horizon > 0.0) {
            return Err(ControlError::InvalidSetting {
                setting: "horizon",
                value: self.horizon,
                requirement: "must be finite and > 0",
            });
        }
        // A horizon longer than the reference by rounding is the reference's end.
        if self.horizon > reference_duration * (1.0 + 1e-12) {
            return Err(ControlError::InvalidSetting {
                setting: "horizon",
                value: self.horizon,
                requirement: "must not exceed the reference's duration",
            });
        }
        if !(self.control_period.is_finite() && self.control_period > 0.0) {
            return Err(ControlError::InvalidSetting {
                setting: "control_period",
                value: self.control_period,
                requirement: "must be finite and > 0",
            });
        }
        if self.control_period > self.horizon {
            return Err(ControlError::InvalidSetting {
                setting: "control_period",
                value: self.control_period,
                requirement: "must not exceed the horizon",
            });
        }
        self.disturbance.validate()
    }
}

/// A closed-loop run: one entry per control instant `t_k = k h` and the horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopRun<const N: usize, const M: usize, const D: usize> {
    /// `t_0 = 0, t_1, ..., T`.
    pub times: Vec<f64>,
    /// The plant's state at each time.
    pub states: Vec<SVector<f64, N>>,
    /// `q_ref` at each time.
    pub reference_states: Vec<SVector<f64, N>>,
    /// `e = local(q_ref, q)` in the model's frame at each time.
    pub errors: Vec<SVector<f64, D>>,
    /// What the plant received: one constant segment per control period (the last one
    /// shortened to land on the horizon), in the format `simulate` takes.
    pub segments: Vec<Segment<M>>,
    /// The slips: the time of each kick (a period's end) and its angle. The state
    /// recorded at that time is after the kick.
    pub slips: Vec<(f64, f64)>,
}

impl<const N: usize, const M: usize, const D: usize> ClosedLoopRun<N, M, D> {
    /// `|e|` at each time.
    pub fn error_norms(&self) -> Vec<f64> {
        self.errors.iter().map(|e| e.norm()).collect()
    }

    /// `|e(T)|`.
    pub fn final_error(&self) -> f64 {
        self.errors.last().map_or(0.0, |e| e.norm())
    }
}

/// Runs `controller` in closed loop on `plant` from `q0` (see the module documentation),
/// reporting errors against `reference` in its model's chart.
///
/// Errors: [`ControlError::InvalidSetting`] (period, horizon, disturbance), the
/// controller's errors, and [`ControlError::PlantIntegration`] (the period, the controls
/// held and the integrator's error) where the plant cannot be integrated.
pub fn simulate_closed_loop<Plant, Sys, C, const N: usize, const M: usize, const D: usize>(
    plant: &Plant,
    controller: &mut C,
    reference: &Reference<Sys, N, M>,
    q0: &SVector<f64, N>,
    options: &ClosedLoopOptions<M>,
) -> Result<ClosedLoopRun<N, M, D>, ControlError>
where
    Plant: ControlAffine<N, M> + ConfigurationManifold<N> + Slip<N>,
    Sys: TrackedSystem<N, M, D>,
    C: Controller<N, M>,
{
    options.validate(reference.duration())?;
    let horizon = options.horizon.min(reference.duration());
    let h = options.control_period;
    let mut run = ClosedLoopRun {
        times: Vec::new(),
        states: Vec::new(),
        reference_states: Vec::new(),
        errors: Vec::new(),
        segments: Vec::new(),
        slips: Vec::new(),
    };
    let record = |run: &mut ClosedLoopRun<N, M, D>, t: f64, q: SVector<f64, N>| {
        let (q_ref, _) = reference.at(t)?;
        run.times.push(t);
        run.states.push(q);
        run.reference_states.push(q_ref);
        run.errors.push(local(reference.system(), &q_ref, &q));
        Ok::<(), ControlError>(())
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.disturbance.seed);
    let mut q = *q0;
    let mut k = 0u32;
    let mut t = 0.0;
    record(&mut run, t, q)?;
    // A last period shorter than 1e-9 of a period is rounding of `k h`: absorbed.
    while t < horizon - 1e-9 * h {
        let t_next = (f64::from(k + 1) * h).min(horizon);
        let t_next = if horizon - t_next < 1e-9 * h {
            horizon
        } else {
            t_next
        };
        let noise = &options.disturbance;
        let mut measured = q;
        if noise.measurement > 0.0 {
            measured
                .iter_mut()
                .for_each(|c| *c += noise.measurement * gaussian(&mut rng));
        }
        let mut u = controller.control(t, &measured)?.to_vector();
        if noise.control_relative > 0.0 {
            u.iter_mut()
                .for_each(|c| *c *= 1.0 + noise.control_relative * gaussian(&mut rng));
        }
        if noise.control_additive > 0.0 {
            u.iter_mut()
                .for_each(|c| *c += noise.control_additive * gaussian(&mut rng));
        }
        if let Some(limits) = &noise.saturation {
            u.iter_mut()
                .zip(limits.iter())
                .for_each(|(c, l)| *c = c.clamp(-l, *l));
        }
        let segment = Segment::new(t_next - t, u);
        let trajectory =
            simulate(plant, &q, &[segment], &options.integrator, None).map_err(|source| {
                ControlError::PlantIntegration {
                    t,
                    t_end: t_next,
                    state: q.iter().copied().collect(),
                    controls: u.iter().copied().collect(),
                    source: Box::new(source),
                }
            })?;
        q = trajectory.final_state;
        if noise.slip_rate > 0.0 {
            let kicked = rng.random::<f64>() < 1.0 - (-noise.slip_rate * (t_next - t)).exp();
            if kicked {
                let angle = noise.slip_angle * gaussian(&mut rng);
                q = plant.slip(&q, angle);
                run.slips.push((t_next, angle));
            }
        }
        run.segments.push(segment);
        record(&mut run, t_next, q)?;
        t = t_next;
        k += 1;
    }
    Ok(run)
}

/// The open-loop replay of a reference: `u_ref(t)` whatever the measurement (the
/// baseline a feedback law is compared with). `D = dim Q` names the system's
/// [`TrackedSystem`] impl.
#[derive(Debug, Clone)]
pub struct OpenLoop<Sys, const N: usize, const M: usize, const D: usize> {
    reference: Reference<Sys, N, M>,
}

impl<Sys, const N: usize, const M: usize, const D: usize> OpenLoop<Sys, N, M, D> {
    /// The replay of `reference`.
    pub fn new(reference: Reference<Sys, N, M>) -> Self {
        Self { reference }
    }
}

impl<Sys, const N: usize, const M: usize, const D: usize> Controller<N, M>
    for OpenLoop<Sys, N, M, D>
where
    Sys: TrackedSystem<N, M, D>,
{
    type Controls = Sys::Controls;
    fn control(
        &mut self,
        t: f64,
        _measured: &SVector<f64, N>,
    ) -> Result<Sys::Controls, ControlError> {
        let (_, u) = self.reference.at(t)?;
        Ok(Sys::Controls::from_vector(&u))
    }
}
