//! `cargo xtask control-bench`: the closed-loop figures of `docs/control.md` for the
//! knife edge, the rolling disk and the rolling sphere (its rows: a turning loop as the
//! moving reference, its 10-step or general roll plans, a 1 % larger ball; errors over
//! the five tracked coordinates, the frame angle a gauge) on the plane, the unit sphere, the torus (2, 0.7), the
//! ellipsoid (2, 1.5, 1) and a formula surface, each from seeded runs of
//! `chaplygin-control`:
//!
//! - `moving`: constant controls held for the horizon (a circle of the knife edge,
//!   constant rates of the disk), start `retract(q_ref(0), e0)` with `|e0| = 1e-2` in a
//!   seeded random direction, no disturbance; the worst and median `|e(T)| / |e0|` (target
//!   1e-6) and the decay rate `-ln(|e(T)| / |e0|) / T`, LQR and geometric;
//! - `rest_to_rest`: a planned rest-to-rest maneuver as the reference (the dissertation's
//!   planner where it has one, else turn-geodesic-turn), same perturbation, LQR; the
//!   ratio at the plan's end (target 1e-2);
//! - `mismatch`: 1 % relative control noise and a plant 1 % larger than the model (the
//!   surface scaled by 1.01 for the knife edge, the disk's radius 0.303 against 0.3),
//!   one seed per run; the median final error of the open-loop replay of the same
//!   reference under the same seed over the closed loop's (`open_closed_ratio`, target 20).
//!   The error is the pose (contact point and heading: the first three chart coordinates);
//!   `open_closed_ratio_full_state` includes the disk's rates, which a 1 % larger wheel
//!   must turn 1 % slower to keep to the path;
//! - `replan`: point stabilisation by re-planning alone (period 0.1, plan steps of one
//!   period for the knife edge, two for the disk), from seeded starts 0.1 off the
//!   rest-to-rest goal (the contact point and heading only: the disk starts at rest);
//!   the worst goal error after 10 periods (target 1e-9) and the periods it took;
//! - `replan_noise`: the same with 1 % relative and 1e-3 additive control noise, steps
//!   of 10 periods, five plans; the worst and median pose error at the plans' ends;
//! - `rest_to_rest_replan`: the LQR of `rest_to_rest`, then re-planning from the plan's
//!   end (steps of 10 periods of 0.01), the goal error 1 s after the plan's end (target
//!   1e-9);
//! - `cost`: one control call (reference lookup, gain, law), timed over many calls; for
//!   re-planning, one call that plans (the planner's cost).
//!
//! Control period 0.01 with sample and hold, the plant DOP853 at 1e-12 (the integrator's
//! default).

use crate::progress::Progress;
use anyhow::{Context, Result, anyhow};
use chaplygin_control::ball::loop_segments;
use chaplygin_control::chart::retract;
use chaplygin_control::{
    BallLqr, ClosedLoopOptions, ClosedLoopRun, ControlVector, Controller, DiskLqr, Disturbance,
    EstimatedRadiusLqr, GeometricTracker, Handover, KanayamaGains, KnifeEdgeDynamicLqr,
    KnifeEdgeLqr, LqrOptions, LqrWeights, OpenLoop, PointToPoint, Reference, Replanner, Slip,
    TrackedSystem, simulate_closed_loop,
};
use chaplygin_geometry::{AnySurface, Ellipsoid, FormulaSurface, Plane, Sphere, Torus, so3};
use chaplygin_integrator::{IntegratorConfig, Segment};
use chaplygin_planners::any::{self, AnyPlan, Endpoints};
use chaplygin_planners::{GeneralOptions, PlanOptions, Timing};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, KnifeEdge, KnifeEdgeDynamic, KnifeEdgeState, RollingDisk,
    RollingDiskState, RollingSphere, RollingSphereState,
};
use nalgebra::{SMatrix, SVector, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// The closed-loop benchmark: tracking, rest-to-rest references, noise with a 1 %
/// mismatch against the open-loop replay, and the cost of a control call.
///
/// Prints a Markdown table, one row per figure, system, surface and controller.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Seeded runs per case (the figure is 100).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    runs: u32,
    /// Only the surfaces whose name contains this (plane, sphere, torus, ellipsoid,
    /// formula).
    #[arg(long)]
    surface: Option<String>,
    /// Only this system (knife_edge, rolling_disk, rolling_sphere or knife_edge_dynamic).
    #[arg(long, value_parser = ["knife_edge", "rolling_disk", "rolling_sphere", "knife_edge_dynamic"])]
    system: Option<String>,
    /// Also write the rows as JSON to this file.
    #[arg(long, value_name = "OUT.json", value_parser = crate::output::file)]
    json: Option<PathBuf>,
}

/// One figure of one system on one surface with one controller.
#[derive(Debug, Clone, Serialize)]
struct Row {
    figure: &'static str,
    system: &'static str,
    surface: &'static str,
    controller: &'static str,
    runs: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    detail: Option<String>,
    /// Worst `|e(T)| / |e0|` (moving, rest_to_rest) or worst closed-loop final error
    /// (mismatch).
    #[serde(skip_serializing_if = "Option::is_none")]
    worst: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    median: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    decay_rate: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    target: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pass: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    open_median: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    open_closed_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    open_closed_ratio_full_state: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ns_per_call: Option<f64>,
}

impl Row {
    fn new(
        figure: &'static str,
        system: &'static str,
        surface: &'static str,
        controller: &'static str,
        runs: usize,
    ) -> Self {
        Self {
            figure,
            system,
            surface,
            controller,
            runs,
            detail: None,
            worst: None,
            median: None,
            decay_rate: None,
            target: None,
            pass: None,
            open_median: None,
            open_closed_ratio: None,
            open_closed_ratio_full_state: None,
            ns_per_call: None,
        }
    }

    /// The final/initial ratios of `moving` and `rest_to_rest` over a horizon.
    fn ratios(mut self, ratios: &[f64], horizon: f64, target: f64) -> Self {
        let worst = ratios.iter().copied().fold(0.0, f64::max);
        let median = median(ratios);
        self.worst = Some(worst);
        self.median = Some(median);
        self.decay_rate = Some(-median.ln() / horizon);
        self.target = Some(target);
        self.pass = Some(worst <= target);
        self
    }

    fn markdown(&self) -> String {
        let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.2e}"));
        let ratio = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.1}"));
        format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            self.figure,
            self.system,
            self.surface,
            self.controller,
            self.runs,
            num(self.worst),
            num(self.median),
            self.decay_rate.map_or(String::new(), |v| format!("{v:.2}")),
            self.pass
                .map_or(String::new(), |p| if p { "yes" } else { "no" }.to_owned()),
            ratio(self.open_closed_ratio),
            ratio(self.open_closed_ratio_full_state),
            self.ns_per_call
                .map_or(String::new(), |v| format!("{v:.0}")),
            self.detail.as_deref().unwrap_or(""),
        )
    }
}

const HEADER: &str = "| figure | system | surface | controller | runs | worst | median | decay (1/s) | target met | open/closed | open/closed (full state) | ns/call | detail |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|";

/// The median of a non-empty list (NaN for an empty one).
fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The surfaces: name, the model, the model scaled by 1.01 (the knife edge's mismatched
/// plant), and a start guess `(x, heading)`.
/// A surface of the benchmark: name, model, scaled plant, start guess.
type BenchSurface = (&'static str, AnySurface, AnySurface, [Vector3<f64>; 2]);

fn surfaces() -> Result<Vec<BenchSurface>> {
    let quartic = |s: f64| {
        let v = |i: usize| format!("(x{i}/{s})");
        format!(
            "{x}^2 + 2*{y}^2 + {z}^2 + 0.2*{x}^2*{z}^2 - 1",
            x = v(1),
            y = v(2),
            z = v(3)
        )
    };
    let sphere_guess = [Vector3::new(0.6, 0.3, 0.6), Vector3::new(0.1, 1.0, -0.2)];
    Ok(vec![
        (
            "plane",
            Plane::horizontal().into(),
            Plane::horizontal().into(),
            [Vector3::new(0.3, -0.2, 0.0), Vector3::new(1.0, 0.4, 0.0)],
        ),
        (
            "sphere",
            Sphere::centered(1.0)?.into(),
            Sphere::centered(1.01)?.into(),
            sphere_guess,
        ),
        (
            "torus",
            Torus::new(2.0, 0.7)?.into(),
            Torus::new(2.02, 0.707)?.into(),
            [Vector3::new(2.5, 0.3, 0.3), Vector3::new(0.2, 1.0, 0.1)],
        ),
        (
            "ellipsoid",
            Ellipsoid::new([2.0, 1.5, 1.0])?.into(),
            Ellipsoid::new([2.02, 1.515, 1.01])?.into(),
            [Vector3::new(1.2, 0.6, 0.6), Vector3::new(0.1, 1.0, -0.2)],
        ),
        (
            "formula",
            FormulaSurface::new(&quartic(1.0))?.into(),
            FormulaSurface::new(&quartic(1.01))?.into(),
            sphere_guess,
        ),
    ])
}

/// A seeded direction of `R^D` with norm `size`.
fn direction<const D: usize>(seed: u64, size: f64) -> SVector<f64, D> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut gaussian = || {
        let (u1, u2) = (rng.random::<f64>(), rng.random::<f64>());
        (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    SVector::<f64, D>::from_fn(|_, _| gaussian()).normalize() * size
}

const PERIOD: f64 = 0.01;
const PERTURBATION: f64 = 1e-2;

fn closed_loop<P, Sys, C, const N: usize, const D: usize>(
    plant: &P,
    controller: &mut C,
    reference: &Reference<Sys, N, 2>,
    start: &SVector<f64, N>,
    horizon: f64,
    disturbance: Disturbance<2>,
) -> Result<ClosedLoopRun<N, 2, D>>
where
    P: ControlAffine<N, 2> + ConfigurationManifold<N> + Slip<N>,
    Sys: TrackedSystem<N, 2, D>,
    C: Controller<N, 2>,
{
    let options = ClosedLoopOptions::new(PERIOD, horizon).with_disturbance(disturbance);
    Ok(simulate_closed_loop(
        plant, controller, reference, start, &options,
    )?)
}

/// `|e(T)| / |e0|` of `runs` seeded perturbed starts, no disturbance.
fn perturbed<Sys, C, const N: usize, const D: usize>(
    system: &Sys,
    reference: &Reference<Sys, N, 2>,
    controller: &C,
    horizon: f64,
    runs: usize,
) -> Result<Vec<f64>>
where
    Sys: TrackedSystem<N, 2, D> + Slip<N> + Sync,
    C: Controller<N, 2> + Clone + Sync + Send,
{
    let q0 = reference
        .states()
        .first()
        .copied()
        .ok_or_else(|| anyhow!("empty reference"))?;
    (0..runs)
        .into_par_iter()
        .map(|seed| {
            let one = || -> Result<_> {
                let e0 = direction::<D>(seed as u64, PERTURBATION);
                let start = retract(system, &q0, &e0)?;
                let mut c = controller.clone();
                let run = closed_loop(
                    system,
                    &mut c,
                    reference,
                    &start,
                    horizon,
                    Disturbance::default(),
                )?;
                Ok(tracked_final(&run, Sys::GAUGE) / tracked(&e0, Sys::GAUGE))
            };
            one().with_context(|| format!("perturbed start, run {seed}"))
        })
        .collect()
}

/// `|e|` over the tracked coordinates: all but the last `gauge` (the ball's frame angle).
fn tracked<const D: usize>(e: &SVector<f64, D>, gauge: usize) -> f64 {
    e.rows(0, D - gauge).norm()
}

/// [`tracked`] at the end of a run.
fn tracked_final<const N: usize, const D: usize>(
    run: &ClosedLoopRun<N, 2, D>,
    gauge: usize,
) -> f64 {
    run.errors.last().map_or(f64::NAN, |e| tracked(e, gauge))
}

/// The pose error (the first `pose` chart coordinates) and the tracked error (all but the
/// gauge) at the end.
fn final_errors<const N: usize, const D: usize>(
    run: &ClosedLoopRun<N, 2, D>,
    pose: usize,
    gauge: usize,
) -> (f64, f64) {
    run.errors.last().map_or((f64::NAN, f64::NAN), |e| {
        (e.rows(0, pose).norm(), tracked(e, gauge))
    })
}

/// The pose of a system's chart: the contact point and the heading (knife edge, disk),
/// the contact point and the attitude (the ball: all but its frame).
fn pose_dimension<const D: usize>(gauge: usize) -> usize {
    if gauge > 0 { D - gauge } else { 3 }
}

/// Closed loop against the open-loop replay under the same seeds: 1 % relative control
/// noise on the mismatched `plant` from the model's start projected onto it.
fn mismatch<P, Sys, C, const N: usize, const D: usize>(
    plant: &P,
    reference: &Reference<Sys, N, 2>,
    controller: &C,
    runs: usize,
    mut row: Row,
) -> Result<Row>
where
    P: ControlAffine<N, 2> + ConfigurationManifold<N> + Slip<N> + Sync,
    Sys: TrackedSystem<N, 2, D> + Sync,
    C: Controller<N, 2> + Clone + Sync + Send,
{
    let q0 = reference
        .states()
        .first()
        .copied()
        .ok_or_else(|| anyhow!("empty reference"))?;
    let start = plant.project(&q0)?;
    let horizon = reference.duration();
    // (closed (pose, full), open (pose, full)) per seed.
    type Pair = ((f64, f64), (f64, f64));
    let pairs: Vec<Pair> = (0..runs)
        .into_par_iter()
        .map(|seed| {
            let one = || -> Result<_> {
                let mut noise = Disturbance::default();
                noise.seed = seed as u64;
                noise.control_relative = 0.01;
                let mut c = controller.clone();
                let closed = closed_loop(plant, &mut c, reference, &start, horizon, noise)?;
                let mut replay = OpenLoop::<Sys, N, 2, D>::new(reference.clone());
                let open = closed_loop(plant, &mut replay, reference, &start, horizon, noise)?;
                let pose = pose_dimension::<D>(Sys::GAUGE);
                Ok((
                    final_errors(&closed, pose, Sys::GAUGE),
                    final_errors(&open, pose, Sys::GAUGE),
                ))
            };
            one().with_context(|| format!("mismatch, run {seed}"))
        })
        .collect::<Result<_>>()?;
    let pick = |f: fn(&Pair) -> f64| pairs.iter().map(f).collect::<Vec<_>>();
    let (closed_pose, open_pose) = (pick(|p| p.0.0), pick(|p| p.1.0));
    let (closed_full, open_full) = (pick(|p| p.0.1), pick(|p| p.1.1));
    row.worst = Some(closed_pose.iter().copied().fold(0.0, f64::max));
    row.median = Some(median(&closed_pose));
    row.open_median = Some(median(&open_pose));
    row.open_closed_ratio = Some(median(&open_pose) / median(&closed_pose));
    row.open_closed_ratio_full_state = Some(median(&open_full) / median(&closed_full));
    row.target = Some(20.0);
    row.pass = row.open_closed_ratio.map(|r| r >= 20.0);
    Ok(row)
}

/// Nanoseconds per control call, over calls spread along the reference.
fn cost<C: Controller<N, 2>, const N: usize>(
    controller: &mut C,
    measured: &SVector<f64, N>,
    horizon: f64,
) -> Result<f64> {
    let calls = 200_000u32;
    let mut sink = 0.0;
    let started = Instant::now();
    for k in 0..calls {
        let t = horizon * f64::from(k) / f64::from(calls);
        sink += controller
            .control(t, std::hint::black_box(measured))?
            .to_vector()
            .x;
    }
    let ns = started.elapsed().as_secs_f64() * 1e9 / f64::from(calls);
    std::hint::black_box(sink);
    Ok(ns)
}

/// The `cost` rows of the LQR and the geometric law, at `measured`.
fn cost_rows<const N: usize>(
    lqr: &mut impl Controller<N, 2>,
    geometric: &mut impl Controller<N, 2>,
    measured: &SVector<f64, N>,
    horizon: f64,
    row: impl Fn(&'static str, &'static str) -> Row,
) -> Result<[Row; 2]> {
    let mut lqr_row = row("cost", "lqr");
    lqr_row.ns_per_call = Some(cost(lqr, measured, horizon)?);
    let mut geometric_row = row("cost", "geometric");
    geometric_row.ns_per_call = Some(cost(geometric, measured, horizon)?);
    Ok([lqr_row, geometric_row])
}

const REPLAN_PERIOD: f64 = 0.1;

/// `replan`, `replan_noise` and the planner's cost: re-planning alone to `goal` from
/// `runs` seeded starts `0.1` off it in the pose (contact point and heading) directions.
fn replan_rows<Sys, const N: usize, const D: usize>(
    system: &Sys,
    goal: &SVector<f64, N>,
    fast_steps: u32,
    runs: usize,
    row: impl Fn(&'static str, &'static str) -> Row,
) -> Result<Vec<Row>>
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + Slip<N> + Sync,
{
    let config = IntegratorConfig::default();
    let kept = pose_dimension::<D>(Sys::GAUGE);
    let pose_offset = |seed: usize| {
        if kept == 3 {
            let pose = direction::<3>(seed as u64, 0.1);
            SVector::<f64, D>::from_fn(|i, _| pose.get(i).copied().unwrap_or(0.0))
        } else {
            let pose = direction::<D>(seed as u64, 0.1);
            let o = SVector::<f64, D>::from_fn(|i, _| {
                if i < kept {
                    pose.get(i).copied().unwrap_or(0.0)
                } else {
                    0.0
                }
            });
            o * (0.1 / o.norm())
        }
    };
    let starts = (0..runs)
        .map(|seed| Ok(retract(system, goal, &pose_offset(seed))?))
        .collect::<Result<Vec<_>>>()?;
    let run = |start: &SVector<f64, N>, steps: u32, horizon: f64, noise: Disturbance<2>| {
        let mut c = Replanner::new(system.clone(), goal, REPLAN_PERIOD, steps)?;
        let at_goal = Reference::from_segments(
            system,
            c.goal(),
            &[Segment::new(horizon, Vector2::zeros())],
            &config,
            1e-2,
        )?;
        let options = ClosedLoopOptions::new(REPLAN_PERIOD, horizon).with_disturbance(noise);
        let r: ClosedLoopRun<N, 2, D> =
            simulate_closed_loop(system, &mut c, &at_goal, start, &options)?;
        Ok::<_, anyhow::Error>((r, c.replans().to_vec()))
    };
    // Without disturbance: the error after 10 periods, and the periods to 1e-9.
    let clean: Vec<(f64, usize, usize)> = starts
        .par_iter()
        .enumerate()
        .map(|(seed, start)| {
            let one = || -> Result<_> {
                let (r, plans) = run(
                    start,
                    fast_steps,
                    12.0 * REPLAN_PERIOD,
                    Disturbance::default(),
                )?;
                let norms: Vec<f64> = r.errors.iter().map(|e| tracked(e, Sys::GAUGE)).collect();
                let reached = norms.iter().rposition(|&e| e >= 1e-9).map_or(0, |k| k + 1);
                Ok((
                    norms.get(10).copied().unwrap_or(f64::NAN),
                    reached,
                    plans.len(),
                ))
            };
            one().with_context(|| format!("replan, run {seed}"))
        })
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    let mut r = row("replan", "replan");
    let errors: Vec<f64> = clean.iter().map(|c| c.0).collect();
    r.worst = Some(errors.iter().copied().fold(0.0, f64::max));
    r.median = Some(median(&errors));
    r.target = Some(1e-9);
    r.pass = r.worst.map(|w| w < 1e-9);
    r.detail = Some(format!(
        "goal error after 10 periods of {REPLAN_PERIOD}, steps of {fast_steps}; periods to 1e-9: at most {}; plans per run: at most {}",
        clean.iter().map(|c| c.1).max().unwrap_or(0),
        clean.iter().map(|c| c.2).max().unwrap_or(0)
    ));
    rows.push(r);
    // With noise: the pose error at the ends of five plans of steps of 10 periods (the
    // states at the re-planning times after the first; a plan has at most 7 steps).
    let steps = 10;
    let plans = 5;
    let noisy: Vec<Vec<f64>> = starts
        .par_iter()
        .enumerate()
        .map(|(seed, start)| {
            let one = || -> Result<_> {
                let mut noise = Disturbance::default();
                noise.seed = seed as u64;
                noise.control_relative = 0.01;
                noise.control_additive = 1e-3;
                let horizon = f64::from(plans * 7 * steps) * REPLAN_PERIOD;
                let (r, times) = run(start, steps, horizon, noise)?;
                Ok(times
                    .iter()
                    .skip(1)
                    .take(plans as usize)
                    .filter_map(|t| r.errors.get((t / REPLAN_PERIOD).round() as usize))
                    .map(|e| e.rows(0, pose_dimension::<D>(Sys::GAUGE)).norm())
                    .collect())
            };
            one().with_context(|| format!("replan_noise, run {seed}"))
        })
        .collect::<Result<_>>()?;
    let ends: Vec<f64> = noisy.iter().flatten().copied().collect();
    if ends.is_empty() {
        return Err(anyhow!("replan_noise: no plan ended within the horizon"));
    }
    let mut r = row("replan_noise", "replan");
    r.worst = Some(ends.iter().copied().fold(0.0, f64::max));
    r.median = Some(median(&ends));
    r.detail = Some(format!(
        "1 % relative + 1e-3 additive control noise; pose error at the ends of {} plans (steps of {steps} periods of {REPLAN_PERIOD}) from 0.1 off",
        ends.len()
    ));
    rows.push(r);
    // The planner's cost: one call that plans, from a fresh controller each time.
    let calls = 20u32;
    let mut sink = 0.0;
    let started = Instant::now();
    for k in 0..calls {
        let start = starts
            .get(k as usize % starts.len())
            .ok_or_else(|| anyhow!("no start"))?;
        let mut c = Replanner::new(system.clone(), goal, REPLAN_PERIOD, fast_steps)?;
        sink += c.control(0.0, std::hint::black_box(start))?.to_vector().x;
    }
    std::hint::black_box(sink);
    let mut r = row("cost", "replan");
    r.ns_per_call = Some(started.elapsed().as_secs_f64() * 1e9 / f64::from(calls));
    r.detail = Some(
        "one call that plans (the planner's cost); the calls between plans are a lookup".to_owned(),
    );
    rows.push(r);
    Ok(rows)
}

/// One system's rest-to-rest plan on one surface and its LQR tracker, with what the
/// re-planning rows need: the goal, how long after the plan's end its error is read
/// (`hold`), and the fast-contraction steps of [`replan_rows`].
struct PlanCase<'a, Sys, const N: usize, const D: usize, const DD: usize> {
    reference: &'a Reference<Sys, N, 2>,
    lqr: &'a LqrTrackerOf<Sys, N, D, DD>,
    goal: SVector<f64, N>,
    segments: &'a [Segment<2>],
    hold: f64,
    fast_steps: u32,
}

/// The rest-to-rest rows of a plan: `rest_to_rest` (the LQR from perturbed starts, end
/// error within 1e-2), `rest_to_rest_replan` and the re-planning rows; `replanning` is
/// called before the re-planning rows run (a progress message).
fn rest_to_rest_rows<Sys, const N: usize, const D: usize, const DD: usize>(
    system: &Sys,
    plan: &PlanCase<'_, Sys, N, D, DD>,
    planner: &impl std::fmt::Display,
    runs: usize,
    row: impl Fn(&'static str, &'static str) -> Row + Copy,
    replanning: impl FnOnce(),
) -> Result<Vec<Row>>
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + Slip<N> + Sync,
    LqrTrackerOf<Sys, N, D, DD>: Controller<N, 2> + Clone + Sync + Send,
{
    let duration = plan.reference.duration();
    let mut r = row("rest_to_rest", "lqr").ratios(
        &perturbed(system, plan.reference, plan.lqr, duration, runs)?,
        duration,
        1e-2,
    );
    r.detail = Some(format!(
        "{planner}, {} segments, T = {duration}",
        plan.segments.len()
    ));
    let mut rows = vec![r];
    replanning();
    rows.push(rest_to_rest_replan(
        system,
        plan.reference,
        plan.lqr,
        &plan.goal,
        plan.segments,
        plan.hold,
        runs,
        row("rest_to_rest_replan", "lqr_then_replan"),
    )?);
    rows.extend(replan_rows::<_, N, D>(
        system,
        &plan.goal,
        plan.fast_steps,
        runs,
        row,
    )?);
    Ok(rows)
}

/// `rest_to_rest_replan`: the LQR of `rest_to_rest` from the same perturbed starts, then
/// re-planning from the plan's end (steps of 10 periods); the goal error `hold` later.
#[allow(clippy::too_many_arguments)]
fn rest_to_rest_replan<Sys, const N: usize, const D: usize, const DD: usize>(
    system: &Sys,
    plan_ref: &Reference<Sys, N, 2>,
    lqr: &LqrTrackerOf<Sys, N, D, DD>,
    goal: &SVector<f64, N>,
    segments: &[Segment<2>],
    hold: f64,
    runs: usize,
    mut row: Row,
) -> Result<Row>
where
    Sys: TrackedSystem<N, 2, D> + PointToPoint<N> + Slip<N> + Sync,
{
    let q0 = plan_ref
        .states()
        .first()
        .copied()
        .ok_or_else(|| anyhow!("empty reference"))?;
    let duration = plan_ref.duration();
    let mut extended = segments.to_vec();
    extended.push(Segment::new(hold, Vector2::zeros()));
    let reference =
        Reference::from_segments(system, &q0, &extended, &IntegratorConfig::default(), 5e-3)?;
    let finals: Vec<(f64, usize)> = (0..runs)
        .into_par_iter()
        .map(|seed| {
            let one = || -> Result<_> {
                let e0 = direction::<D>(seed as u64, PERTURBATION);
                let start = retract(system, &q0, &e0)?;
                let replanner = Replanner::new(system.clone(), goal, PERIOD, 10)?;
                let mut c = Handover::new(lqr.clone(), replanner, duration)?;
                let run = closed_loop(
                    system,
                    &mut c,
                    &reference,
                    &start,
                    duration + hold,
                    Disturbance::default(),
                )?;
                Ok((
                    tracked_final(&run, Sys::GAUGE),
                    c.replanner().replans().len(),
                ))
            };
            one().with_context(|| format!("rest_to_rest_replan, run {seed}"))
        })
        .collect::<Result<_>>()?;
    let errors: Vec<f64> = finals.iter().map(|f| f.0).collect();
    row.worst = Some(errors.iter().copied().fold(0.0, f64::max));
    row.median = Some(median(&errors));
    row.target = Some(1e-9);
    row.pass = row.worst.map(|w| w < 1e-9);
    row.detail = Some(format!(
        "goal error {hold} s after the plan's end (T = {duration}), plan steps of 10 periods; plans per run: at most {}",
        finals.iter().map(|f| f.1).max().unwrap_or(0)
    ));
    Ok(row)
}

type LqrTrackerOf<Sys, const N: usize, const D: usize, const DD: usize> =
    chaplygin_control::LqrTracker<Sys, N, 2, D, DD>;

fn plan_segments<C: Copy>(
    segments: &[chaplygin_planners::PlanSegment<C>],
    to: impl Fn(&C) -> Vector2<f64>,
) -> Vec<Segment<2>> {
    segments
        .iter()
        .map(|s| Segment::new(s.duration, to(&s.controls)))
        .collect()
}

/// The dissertation's plan where it has one, else turn-geodesic-turn, one second a step.
fn rest_to_rest_plan(
    surface: &AnySurface,
    endpoints: &Endpoints,
) -> Result<(AnyPlan, &'static str)> {
    let timing = Timing::StepDuration(1.0);
    match any::plan(surface, endpoints, &timing, &PlanOptions::default()) {
        Ok(plan) => Ok((plan, "dissertation plan")),
        Err(_) => Ok((
            any::plan_on_surface(
                surface,
                endpoints,
                &timing,
                &PlanOptions::default(),
                &GeneralOptions::default(),
            )?,
            "turn-geodesic-turn plan",
        )),
    }
}

/// Kanayama's law with integral action on the along-track and the cross-track errors:
/// along `s^2 + 4 s + 4`, cross and heading `s^3 + 6 s^2 + 12 s + 8` at unit speed (every
/// pole at -2; docs/control.md).
fn both_integrals() -> KanayamaGains {
    KanayamaGains::new(4.0, 12.0, 6.0, 10.0)
        .with_integral(4.0)
        .with_cross_integral(8.0)
}

struct Case<'a> {
    name: &'static str,
    model: &'a AnySurface,
    scaled: &'a AnySurface,
    guess: &'a [Vector3<f64>; 2],
    runs: usize,
}

impl Case<'_> {
    /// The knife edges' mismatch: noise, and on a curved surface the scaled plant.
    fn mismatch_detail(&self) -> &'static str {
        if self.name == "plane" {
            "1 % control noise (a plane has no radius)"
        } else {
            "1 % control noise, plant surface scaled by 1.01"
        }
    }
}

fn knife_rows(case: &Case<'_>, bar: &indicatif::ProgressBar) -> Result<Vec<Row>> {
    let knife = KnifeEdge::new(case.model.clone());
    let guess = KnifeEdgeState {
        x: case.guess[0],
        heading: case.guess[1],
    };
    let q0 = knife.project(&guess.to_vector())?;
    let config = IntegratorConfig::default();
    let horizon = 12.0;
    let u = Vector2::new(1.0, 0.5);
    let reference =
        Reference::from_segments(&knife, &q0, &[Segment::new(horizon, u)], &config, 5e-3)?;
    // `Q_f = 10 I`: with `Q_f = I`, below the Riccati solution along the circle, the gains
    // fall off over the last second and the worst of 100 runs on the plane is 1.03e-6
    // (`R = 0.03 I` does not help: 1.26e-6); `10 I` gives 2.0e-7 (docs/control.md).
    let weights = LqrWeights::diagonal(1.0, 0.05, 10.0);
    let mut lqr = KnifeEdgeLqr::new(reference.clone(), weights, &LqrOptions::default())?;
    let mut geometric = GeometricTracker::new(reference.clone(), KanayamaGains::default())?;
    let mut rows = Vec::new();
    let row = |figure, controller| Row::new(figure, "knife_edge", case.name, controller, case.runs);
    bar.set_message(format!("knife edge on the {}: moving", case.name));
    rows.push(row("moving", "lqr").ratios(
        &perturbed(&knife, &reference, &lqr, horizon, case.runs)?,
        horizon,
        1e-6,
    ));
    rows.push(row("moving", "geometric").ratios(
        &perturbed(&knife, &reference, &geometric, horizon, case.runs)?,
        horizon,
        1e-6,
    ));
    bar.set_message(format!("knife edge on the {}: rest to rest", case.name));
    let goal_q = reference.at(1.5)?.0;
    let endpoints = Endpoints::KnifeEdge {
        start: KnifeEdgeState::from_vector(&q0),
        goal: KnifeEdgeState::from_vector(&goal_q),
    };
    let (plan, planner) = rest_to_rest_plan(case.model, &endpoints)?;
    let AnyPlan::KnifeEdge(plan) = plan else {
        return Err(anyhow!("not a knife-edge plan"));
    };
    let segments = plan_segments(&plan.segments, |c| c.to_vector());
    let plan_ref =
        Reference::from_segments(&knife, &plan.start.to_vector(), &segments, &config, 5e-3)?;
    // The plan ends with a turn on the spot, during which the cross-track error cannot
    // be corrected: a terminal weight 1000 times Q makes the straight step correct it.
    // High gains (`R = 1e-4 I`) under sample and hold need the sampled design: on the
    // scaled torus the continuous design gives 8.6x of the open loop with `R = 0.05 I`,
    // `Q_f = 100 Q`, and 7.5x / 2.7x with `R = 0.002 I` and `Q_f = 100 Q` / `1000 Q`;
    // the sampled design with `R = 1e-4 I`, `Q_f = 1000 Q` gives 35x (docs/control.md).
    let plan_weights = LqrWeights::diagonal(1.0, 1e-4, 1000.0);
    let plan_lqr = KnifeEdgeLqr::new(
        plan_ref.clone(),
        plan_weights,
        &LqrOptions::default().with_sample_period(PERIOD),
    )?;
    let plan_case = PlanCase {
        reference: &plan_ref,
        lqr: &plan_lqr,
        goal: plan.goal.to_vector(),
        segments: &segments,
        hold: 1.0,
        fast_steps: 1,
    };
    rows.extend(rest_to_rest_rows(
        &knife,
        &plan_case,
        &planner,
        case.runs,
        row,
        || {
            bar.set_message(format!("knife edge on the {}: re-planning", case.name));
        },
    )?);
    bar.set_message(format!("knife edge on the {}: mismatch", case.name));
    let plant = KnifeEdge::new(case.scaled.clone());
    let detail = case.mismatch_detail();
    let mut r = mismatch(
        &plant,
        &plan_ref,
        &plan_lqr,
        case.runs,
        row("mismatch_plan", "lqr"),
    )?;
    r.detail = Some(format!("{detail}; the rest-to-rest {planner}"));
    rows.push(r);
    let integral = GeometricTracker::new(
        reference.clone(),
        KanayamaGains::new(4.0, 4.0, 4.0, 10.0).with_integral(4.0),
    )?;
    let both = GeometricTracker::new(reference.clone(), both_integrals())?;
    for (name, row_result) in [
        (
            "geometric",
            mismatch(
                &plant,
                &reference,
                &geometric,
                case.runs,
                row("mismatch", "geometric"),
            ),
        ),
        (
            "geometric_integral",
            mismatch(
                &plant,
                &reference,
                &integral,
                case.runs,
                row("mismatch", "geometric_integral"),
            ),
        ),
        (
            "geometric_pi",
            mismatch(
                &plant,
                &reference,
                &both,
                case.runs,
                row("mismatch", "geometric_pi"),
            ),
        ),
        (
            "lqr",
            mismatch(&plant, &reference, &lqr, case.runs, row("mismatch", "lqr")),
        ),
    ] {
        let mut r = row_result.with_context(|| format!("mismatch, {name}"))?;
        r.detail = Some(detail.to_owned());
        rows.push(r);
    }
    let measured = retract(&knife, &q0, &direction::<3>(0, PERTURBATION))?;
    rows.extend(cost_rows(
        &mut lqr,
        &mut geometric,
        &measured,
        horizon,
        row,
    )?);
    Ok(rows)
}

fn disk_rows(case: &Case<'_>, bar: &indicatif::ProgressBar) -> Result<Vec<Row>> {
    let radius = 0.3;
    let disk = RollingDisk::new(case.model.clone(), radius)?;
    let moving = RollingDiskState {
        x: case.guess[0],
        heading: case.guess[1],
        roll_rate: 3.0,
        steer_rate: 0.5,
    };
    let q0 = disk.project(&moving.to_vector())?;
    let config = IntegratorConfig::default();
    // The LQR's slowest mode decays at about 1.1/s (docs/control.md): 16 s for 1e-6.
    let horizon = 16.0;
    let reference = Reference::from_segments(
        &disk,
        &q0,
        &[Segment::new(horizon, Vector2::zeros())],
        &config,
        5e-3,
    )?;
    let q = SMatrix::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0]));
    let weights = LqrWeights::new(q, SMatrix::identity() * 0.002, q);
    let mut lqr = DiskLqr::new(reference.clone(), weights, &LqrOptions::default())?;
    let mut geometric = GeometricTracker::new(reference.clone(), KanayamaGains::default())?;
    let mut rows = Vec::new();
    let row =
        |figure, controller| Row::new(figure, "rolling_disk", case.name, controller, case.runs);
    bar.set_message(format!("disk on the {}: moving", case.name));
    rows.push(row("moving", "lqr").ratios(
        &perturbed(&disk, &reference, &lqr, horizon, case.runs)?,
        horizon,
        1e-6,
    ));
    rows.push(row("moving", "geometric").ratios(
        &perturbed(&disk, &reference, &geometric, horizon, case.runs)?,
        horizon,
        1e-6,
    ));
    bar.set_message(format!("disk on the {}: rest to rest", case.name));
    let at_rest = |q: &SVector<f64, 8>| RollingDiskState {
        roll_rate: 0.0,
        steer_rate: 0.0,
        ..RollingDiskState::from_vector(q)
    };
    let goal_q = reference.at(1.5)?.0;
    let endpoints = Endpoints::RollingDisk {
        disk_radius: radius,
        start: at_rest(&q0),
        goal: at_rest(&goal_q),
    };
    let (plan, planner) = rest_to_rest_plan(case.model, &endpoints)?;
    let AnyPlan::RollingDisk(plan) = plan else {
        return Err(anyhow!("not a disk plan"));
    };
    let segments = plan_segments(&plan.segments, |c| c.to_vector());
    let plan_ref =
        Reference::from_segments(&disk, &plan.start.to_vector(), &segments, &config, 5e-3)?;
    // As for the knife edge: the last steer phase cannot correct the cross-track error.
    // `Q_f = 100 Q` leaves 1.35e-2 at worst of 100 runs on the plane (raising only the
    // rates' terminal weight: 1.31e-2); `1000 Q` gives 2.5e-3 (docs/control.md).
    let plan_weights = LqrWeights::new(q, SMatrix::identity() * 0.002, q * 1000.0);
    let plan_lqr = DiskLqr::new(plan_ref.clone(), plan_weights, &LqrOptions::default())?;
    let plan_case = PlanCase {
        reference: &plan_ref,
        lqr: &plan_lqr,
        goal: plan.goal.to_vector(),
        segments: &segments,
        hold: 1.0,
        fast_steps: 2,
    };
    rows.extend(rest_to_rest_rows(
        &disk,
        &plan_case,
        &planner,
        case.runs,
        row,
        || {
            bar.set_message(format!("disk on the {}: re-planning", case.name));
        },
    )?);
    bar.set_message(format!("disk on the {}: mismatch", case.name));
    let plant = RollingDisk::new(case.model.clone(), 1.01 * radius)?;
    let short = Reference::from_segments(
        &disk,
        &q0,
        &[Segment::new(12.0, Vector2::new(0.05, 0.0))],
        &config,
        5e-3,
    )?;
    let geometric_short = GeometricTracker::new(short.clone(), KanayamaGains::default())?;
    let integral = GeometricTracker::new(
        short.clone(),
        KanayamaGains::new(4.0, 4.0, 4.0, 10.0).with_integral(4.0),
    )?;
    let both = GeometricTracker::new(short.clone(), both_integrals())?;
    let lqr_short = DiskLqr::new(short.clone(), weights, &LqrOptions::default())?;
    let detail = "1 % control noise, plant disk radius 0.303 (model 0.3)".to_owned();
    let mut r = mismatch(
        &plant,
        &plan_ref,
        &plan_lqr,
        case.runs,
        row("mismatch_plan", "lqr"),
    )?;
    r.detail = Some(format!("{detail}; the rest-to-rest {planner}"));
    rows.push(r);
    for (name, row_result) in [
        (
            "geometric",
            mismatch(
                &plant,
                &short,
                &geometric_short,
                case.runs,
                row("mismatch", "geometric"),
            ),
        ),
        (
            "geometric_integral",
            mismatch(
                &plant,
                &short,
                &integral,
                case.runs,
                row("mismatch", "geometric_integral"),
            ),
        ),
        (
            "geometric_pi",
            mismatch(
                &plant,
                &short,
                &both,
                case.runs,
                row("mismatch", "geometric_pi"),
            ),
        ),
        (
            "lqr",
            mismatch(
                &plant,
                &short,
                &lqr_short,
                case.runs,
                row("mismatch", "lqr"),
            ),
        ),
    ] {
        let mut r = row_result.with_context(|| format!("mismatch, {name}"))?;
        r.detail = Some(detail.to_owned());
        rows.push(r);
    }
    let measured = retract(&disk, &q0, &direction::<5>(0, PERTURBATION))?;
    rows.extend(cost_rows(
        &mut lqr,
        &mut geometric,
        &measured,
        horizon,
        row,
    )?);
    Ok(rows)
}

/// The knife edge with dynamic extension (3.8): a circle held at `V = 1`, `omega = 0.5`
/// (zero accelerations) as the moving reference; the knife edge's rest-to-rest plan flown
/// with each step as two triangle phases (`PointToPoint::schedule`); the plant on the
/// surface scaled by 1.01 for the mismatch.
fn dynamic_rows(case: &Case<'_>, bar: &indicatif::ProgressBar) -> Result<Vec<Row>> {
    let system = KnifeEdgeDynamic::new(case.model.clone());
    let knife = KnifeEdge::new(case.model.clone());
    let pose = knife.project(
        &KnifeEdgeState {
            x: case.guess[0],
            heading: case.guess[1],
        }
        .to_vector(),
    )?;
    let q0 = system.project(&KnifeEdgeDynamic::<AnySurface>::join(
        &pose,
        &Vector2::new(1.0, 0.5),
    ))?;
    let config = IntegratorConfig::default();
    let horizon = 16.0;
    let reference = Reference::from_segments(
        &system,
        &q0,
        &[Segment::new(horizon, Vector2::zeros())],
        &config,
        5e-3,
    )?;
    // The disk's weights (the same structure: pose, then two rates), `Q_f = 10 Q`.
    let q = SMatrix::from_diagonal(&SVector::from([100.0, 100.0, 100.0, 1.0, 1.0]));
    let weights = LqrWeights::new(q, SMatrix::identity() * 0.002, q * 10.0);
    let mut lqr = KnifeEdgeDynamicLqr::new(reference.clone(), weights, &LqrOptions::default())?;
    let mut geometric = GeometricTracker::new(reference.clone(), KanayamaGains::default())?;
    let mut rows = Vec::new();
    let row = |figure, controller| {
        Row::new(
            figure,
            "knife_edge_dynamic",
            case.name,
            controller,
            case.runs,
        )
    };
    bar.set_message(format!("dynamic knife edge on the {}: moving", case.name));
    rows.push(row("moving", "lqr").ratios(
        &perturbed(&system, &reference, &lqr, horizon, case.runs)?,
        horizon,
        1e-6,
    ));
    rows.push(row("moving", "geometric").ratios(
        &perturbed(&system, &reference, &geometric, horizon, case.runs)?,
        horizon,
        1e-6,
    ));
    bar.set_message(format!(
        "dynamic knife edge on the {}: rest to rest",
        case.name
    ));
    let rest = KnifeEdgeDynamic::<AnySurface>::join(&pose, &Vector2::zeros());
    let goal_pose = Reference::from_segments(
        &knife,
        &pose,
        &[Segment::new(1.5, Vector2::new(1.0, 0.5))],
        &config,
        5e-3,
    )?
    .at(1.5)?
    .0;
    let goal = system.project(&KnifeEdgeDynamic::<AnySurface>::join(
        &goal_pose,
        &Vector2::zeros(),
    ))?;
    let (plan, planner) = rest_to_rest_plan(case.model, &system.endpoints(&rest, &goal))?;
    let segments = system.schedule(&plan);
    let start = system.project(&rest)?;
    let plan_ref = Reference::from_segments(&system, &start, &segments, &config, 5e-3)?;
    let plan_weights = LqrWeights::new(q, SMatrix::identity() * 0.002, q * 1000.0);
    let plan_lqr =
        KnifeEdgeDynamicLqr::new(plan_ref.clone(), plan_weights, &LqrOptions::default())?;
    let plan_case = PlanCase {
        reference: &plan_ref,
        lqr: &plan_lqr,
        goal,
        segments: &segments,
        hold: 1.0,
        fast_steps: 2,
    };
    rows.extend(rest_to_rest_rows(
        &system,
        &plan_case,
        &planner,
        case.runs,
        row,
        || {
            bar.set_message(format!(
                "dynamic knife edge on the {}: re-planning",
                case.name
            ));
        },
    )?);
    bar.set_message(format!("dynamic knife edge on the {}: mismatch", case.name));
    let plant = KnifeEdgeDynamic::new(case.scaled.clone());
    let detail = case.mismatch_detail();
    let mut r = mismatch(
        &plant,
        &plan_ref,
        &plan_lqr,
        case.runs,
        row("mismatch_plan", "lqr"),
    )?;
    r.detail = Some(format!(
        "{detail}; the rest-to-rest {planner}, triangle phases"
    ));
    rows.push(r);
    // Relative noise needs non-zero controls: a slow acceleration along the circle.
    let short = Reference::from_segments(
        &system,
        &q0,
        &[Segment::new(12.0, Vector2::new(0.05, 0.0))],
        &config,
        5e-3,
    )?;
    let lqr_short = KnifeEdgeDynamicLqr::new(short.clone(), weights, &LqrOptions::default())?;
    let integral = GeometricTracker::new(
        short.clone(),
        KanayamaGains::new(4.0, 4.0, 4.0, 10.0).with_integral(4.0),
    )?;
    for (name, row_result) in [
        (
            "lqr",
            mismatch(
                &plant,
                &short,
                &lqr_short,
                case.runs,
                row("mismatch", "lqr"),
            ),
        ),
        (
            "geometric_integral",
            mismatch(
                &plant,
                &short,
                &integral,
                case.runs,
                row("mismatch", "geometric_integral"),
            ),
        ),
    ] {
        let mut r = row_result.with_context(|| format!("mismatch, {name}"))?;
        r.detail = Some(detail.to_owned());
        rows.push(r);
    }
    let measured = retract(&system, &q0, &direction::<5>(0, PERTURBATION))?;
    rows.extend(cost_rows(
        &mut lqr,
        &mut geometric,
        &measured,
        horizon,
        row,
    )?);
    Ok(rows)
}

/// The ball's radius, below every radius of curvature of the surfaces (torus tube 0.7,
/// ellipsoid 0.5).
const BALL_RADIUS: f64 = 0.3;

/// The estimation window on the loop: 0.2 s (20 periods, as on the plans).
const LOOP_WINDOW: f64 = 0.2;

fn ball_rows(case: &Case<'_>, bar: &indicatif::ProgressBar) -> Result<Vec<Row>> {
    let ball = RollingSphere::new(case.model.clone(), BALL_RADIUS)?;
    let x = case.guess[0];
    let n = chaplygin_geometry::Surface::normal(case.model, &x);
    let start = RollingSphereState {
        x,
        attitude: so3::exp(&Vector3::new(0.3, -0.2, 0.5)),
        gamma: case.guess[1],
        sigma: n.cross(&case.guess[1]),
    };
    let q0 = ball.project(&start.to_vector())?;
    let config = IntegratorConfig::default();
    // A loop whose rolling direction turns (constant controls reach 4 of the 5 tracked
    // directions: docs/control.md, "The rolling sphere").
    let horizon = 16.0;
    let segments = loop_segments(10.0, 2.0, horizon, 320);
    let reference = Reference::from_segments(&ball, &q0, &segments, &config, 5e-3)?;
    let q = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([1.0, 1.0, 1.0, 1.0, 1.0, 0.0]));
    let weights = LqrWeights::new(q, SMatrix::identity() * 0.001, q * 10.0);
    let mut lqr = BallLqr::new(reference.clone(), weights, &LqrOptions::default())?;
    let mut rows = Vec::new();
    let row =
        |figure, controller| Row::new(figure, "rolling_sphere", case.name, controller, case.runs);
    bar.set_message(format!("ball on the {}: moving", case.name));
    let mut r = row("moving", "lqr").ratios(
        &perturbed(&ball, &reference, &lqr, horizon, case.runs)?,
        horizon,
        1e-6,
    );
    r.detail = Some("loop: rate 10 about a direction turning at 2 rad/s, 320 segments".to_owned());
    rows.push(r);
    bar.set_message(format!("ball on the {}: rest to rest", case.name));
    let goal_q = retract(
        &ball,
        &q0,
        &SVector::<f64, 6>::from([0.3, 0.2, 0.3, -0.2, 0.4, 0.0]),
    )?;
    let endpoints = Endpoints::RollingSphere {
        ball_radius: BALL_RADIUS,
        start: RollingSphereState::from_vector(&q0),
        goal: RollingSphereState::from_vector(&goal_q),
    };
    let timing = Timing::StepDuration(0.2);
    let (plan, planner) = match any::plan(case.model, &endpoints, &timing, &PlanOptions::default())
    {
        Ok(plan) => (plan, "dissertation 10-step plan"),
        Err(_) => (
            any::plan_on_surface(
                case.model,
                &endpoints,
                &timing,
                &PlanOptions::default(),
                &GeneralOptions::default(),
            )?,
            "general roll plan",
        ),
    };
    let AnyPlan::RollingSphere(plan) = plan else {
        return Err(anyhow!("not a ball plan"));
    };
    let plan_segments = plan_segments(&plan.segments, |c| c.to_vector());
    let plan_ref = Reference::from_segments(&ball, &q0, &plan_segments, &config, 5e-3)?;
    // The sampled-data design for the control period: the continuous gains near the
    // plan's end are too high for sample and hold (docs/control.md, "The sampled design").
    let plan_weights = LqrWeights::new(q, SMatrix::identity() * 1e-4, q * 1000.0);
    let plan_lqr = BallLqr::new(
        plan_ref.clone(),
        plan_weights,
        &LqrOptions::default().with_sample_period(PERIOD),
    )?;
    let plan_case = PlanCase {
        reference: &plan_ref,
        lqr: &plan_lqr,
        goal: goal_q,
        segments: &plan_segments,
        // The re-planner's general roll plan has 10 rolls (1 s at 10 periods of 0.01 a
        // step), 11 if the ten-roll solve fails.
        hold: 1.5,
        fast_steps: 1,
    };
    rows.extend(rest_to_rest_rows(
        &ball,
        &plan_case,
        &planner,
        case.runs,
        row,
        || {
            bar.set_message(format!("ball on the {}: re-planning", case.name));
        },
    )?);
    bar.set_message(format!("ball on the {}: mismatch", case.name));
    let plant = RollingSphere::new(case.model.clone(), 1.01 * BALL_RADIUS)?;
    let detail = "1 % control noise, plant ball radius 0.303 (model 0.3)".to_owned();
    let mut r = mismatch(
        &plant,
        &plan_ref,
        &plan_lqr,
        case.runs,
        row("mismatch_plan", "lqr"),
    )?;
    r.detail = Some(format!("{detail}; the rest-to-rest {planner}"));
    rows.push(r);
    // The radius estimated over the first step (20 periods), then the feed-forward of
    // the estimate (docs/control.md, "Estimating the ball's radius").
    let sampled = LqrOptions::default().with_sample_period(PERIOD);
    let estimated = EstimatedRadiusLqr::new(plan_ref.clone(), plan_weights, &sampled, 0.2)?;
    let mut r = mismatch(
        &plant,
        &plan_ref,
        &estimated,
        case.runs,
        row("mismatch_plan", "lqr_estimated_radius"),
    )?;
    r.detail = Some(format!(
        "{detail}; the rest-to-rest {planner}; radius estimated over [0, 0.2], then its feed-forward"
    ));
    rows.push(r);
    let mut r = mismatch(&plant, &reference, &lqr, case.runs, row("mismatch", "lqr"))?;
    r.detail = Some(format!("{detail}; the loop, T = {horizon}"));
    rows.push(r);
    // The terminal weight 1000 Q: the feed-forward anticipates the larger ball's drift
    // to the horizon, and a heavy terminal weight makes it remove it by then.
    let loop_weights = LqrWeights::new(q, SMatrix::identity() * 0.001, q * 1000.0);
    let estimated =
        EstimatedRadiusLqr::new(reference.clone(), loop_weights, &sampled, LOOP_WINDOW)?;
    let mut r = mismatch(
        &plant,
        &reference,
        &estimated,
        case.runs,
        row("mismatch", "lqr_estimated_radius"),
    )?;
    r.detail = Some(format!(
        "{detail}; the loop, T = {horizon}, sampled design, Q_f = 1000 Q; radius estimated over [0, {LOOP_WINDOW}], then its feed-forward"
    ));
    rows.push(r);
    let measured = retract(&ball, &q0, &direction::<6>(0, PERTURBATION))?;
    let mut r = row("cost", "lqr");
    r.ns_per_call = Some(cost(&mut lqr, &measured, horizon)?);
    rows.push(r);
    Ok(rows)
}

/// `cargo xtask control-bench`.
pub(crate) fn run(args: &Args, progress: Progress) -> Result<()> {
    let surfaces: Vec<_> = surfaces()?
        .into_iter()
        .filter(|s| {
            args.surface
                .as_ref()
                .is_none_or(|f| s.0.contains(f.as_str()))
        })
        .collect();
    if surfaces.is_empty() {
        return Err(anyhow!(
            "--surface {:?} matches none of plane, sphere, torus, ellipsoid, formula",
            args.surface.as_deref().unwrap_or("")
        ));
    }
    let systems = if args.system.is_some() { 1 } else { 4 };
    let bar = progress.steps(systems * surfaces.len() as u64, "cases")?;
    let mut rows = Vec::new();
    crate::stdout::line(HEADER)?;
    for (name, model, scaled, guess) in &surfaces {
        let case = Case {
            name,
            model,
            scaled,
            guess,
            runs: args.runs as usize,
        };
        for system in [
            "knife_edge",
            "rolling_disk",
            "rolling_sphere",
            "knife_edge_dynamic",
        ] {
            if args.system.as_deref().is_some_and(|s| s != system) {
                continue;
            }
            let started = Instant::now();
            let new = match system {
                "knife_edge" => knife_rows(&case, &bar),
                "rolling_disk" => disk_rows(&case, &bar),
                "rolling_sphere" => ball_rows(&case, &bar),
                _ => dynamic_rows(&case, &bar),
            }
            .with_context(|| format!("{system} on the {name}"))?;
            bar.suspend(|| {
                for r in &new {
                    crate::stdout::line(r.markdown())?;
                }
                crate::stdout::line(format!(
                    "<!-- {system} on the {name}: {:.1} s -->",
                    started.elapsed().as_secs_f64()
                ))
            })?;
            rows.extend(new);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&rows)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cli, Command};
    use clap::Parser;

    fn parse(argv: &[&str]) -> Result<Args, clap::Error> {
        match Cli::try_parse_from(["xtask", "control-bench"].iter().chain(argv))?.command {
            Command::ControlBench(args) => Ok(args),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn options() -> Result<()> {
        let a = parse(&[])?;
        assert_eq!(
            (a.runs, a.surface, a.json, a.system),
            (10, None, None, None)
        );
        let a = parse(&["--system", "rolling_disk"])?;
        assert_eq!(a.system.as_deref(), Some("rolling_disk"));
        let a = parse(&["--runs", "100", "--surface", "torus", "--json", "o.json"])?;
        assert_eq!(a.runs, 100);
        assert_eq!(a.surface.as_deref(), Some("torus"));
        for bad in [
            &["--runs", "0"][..],
            &["--json", "-"],
            &["--runs", "x"],
            &["--system", "ball"],
        ] {
            assert_eq!(parse(bad).err().map(|e| e.exit_code()), Some(2), "{bad:?}");
        }
        Ok(())
    }

    #[test]
    fn directions_are_seeded_and_sized() {
        let a = direction::<5>(3, 1e-2);
        assert_eq!(a, direction::<5>(3, 1e-2));
        assert_ne!(a, direction::<5>(4, 1e-2));
        assert!((a.norm() - 1e-2).abs() <= 1e-15);
    }
}
