//! `cargo xtask soak [--steps N] [--only SYSTEM|SURFACE] [--json OUT]`: long runs of every
//! system (knife edge, rolling disk, rolling sphere) on the torus `R = 5, r = 2` and the
//! ellipsoid `(2, 1.5, 1)`, `N = 10^7` fixed steps each (RK4; RKMK4 for the ball) with
//! projection onto `Q` after every step. Every residual the integrator records (at the
//! start and after every step) must stay below [`TOLERANCE`]; the run prints its
//! throughput as a table and, with `--json`, as JSON in a file.
//!
//! The controls change every `N / 100` steps (seeded by the segment index, no RNG), so the
//! paths wander over the surfaces; the disk's accelerations alternate in sign, so its
//! rates stay bounded. The step is `2^-7` (exact in binary, so every segment is a whole
//! number of steps and the step count is exactly `N`).

use crate::progress::Progress;
use anyhow::{Context, Result, bail};
use chaplygin_geometry::{Ellipsoid, Surface, Torus};
use chaplygin_integrator::{IntegratorConfig, Method, Segment, simulate, simulate_rolling_sphere};
use chaplygin_systems::{
    KnifeEdge, KnifeEdgeState, Residuals, RollingDisk, RollingDiskState, RollingSphere,
    RollingSphereState,
};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};
use std::time::Instant;

/// The bound on every residual (`|phi|`, unit and tangent headings / frames, `R^T R - I`):
/// the projection restores `Q` to rounding after every step (a few `1e-15` on these
/// surfaces of size 1-7), so `1e-12` leaves three orders for accumulation over 10^7 steps
/// and would catch any drift of the projection.
pub(crate) const TOLERANCE: f64 = 1e-12;

/// The fixed step (exact in binary).
const DT: f64 = 1.0 / 128.0;

/// Segments per run.
const SEGMENTS: usize = 100;

/// The systems and the surfaces of the runs: what `--only` selects.
const ONLY: [&str; 5] = [
    "knife_edge",
    "rolling_disk",
    "rolling_sphere",
    "torus",
    "ellipsoid",
];

/// Long projected runs of every system; every residual must stay below 1e-12.
///
/// The knife edge, the rolling disk and the rolling sphere on the torus R = 5, r = 2 and
/// the ellipsoid (2, 1.5, 1): N fixed steps of 2^-7 each (RK4; RKMK4 for the ball) with
/// projection onto Q after every step and 100 segments of varying controls. Every
/// residual (|phi|, unit and tangent headings and frames, R^T R - I) must stay below
/// 1e-12 at the start and after every step; fails otherwise. Prints a table of the runs
/// (steps/s, max residual) and, with --json, the same as JSON. A progress bar on stderr
/// counts the runs done.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Steps per run.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 10_000_000,
        value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
    )]
    steps: usize,
    /// Only the runs of this system, or only those on this surface.
    #[arg(
        long,
        value_name = "SYSTEM|SURFACE",
        value_parser = clap::builder::PossibleValuesParser::new(ONLY)
    )]
    only: Option<String>,
    /// Write the JSON report to OUT (a file name; `-` is refused: the table is on stdout).
    #[arg(long, value_name = "OUT", value_parser = crate::output::file)]
    json: Option<std::path::PathBuf>,
}

struct Outcome {
    system: &'static str,
    surface: &'static str,
    method: &'static str,
    steps: usize,
    evaluations: usize,
    seconds: f64,
    max: Residuals,
}

impl Outcome {
    fn steps_per_second(&self) -> f64 {
        self.steps as f64 / self.seconds
    }
    fn passes(&self) -> bool {
        self.max.max() < TOLERANCE
    }
}

fn config(method: Method, steps: usize) -> IntegratorConfig {
    IntegratorConfig::default()
        .with_method(method)
        .with_project(true)
        .with_max_steps(steps + SEGMENTS)
}

/// `SEGMENTS` segments of `steps / SEGMENTS` steps each, controls `u(k)`.
fn schedule(steps: usize, u: impl Fn(f64) -> Vector2<f64>) -> Vec<Segment<2>> {
    let per = (steps / SEGMENTS).max(1);
    (0..steps.div_ceil(per))
        .map(|k| Segment {
            duration: per.min(steps - k * per) as f64 * DT,
            controls: u(k as f64),
        })
        .collect()
}

fn knife_edge<M: Surface + Clone>(
    m: &M,
    x: Vector3<f64>,
    heading: Vector3<f64>,
    steps: usize,
) -> Result<(Residuals, usize, usize, f64)> {
    let sys = KnifeEdge::new(m.clone());
    let q0 = KnifeEdgeState { x, heading }.to_vector();
    let segs = schedule(steps, |k| Vector2::new(1.0, 0.3 * (1.7 * k).cos()));
    timed(|| {
        simulate(
            &sys,
            &q0,
            &segs,
            &config(Method::Rk4 { dt: DT }, steps),
            None,
        )
    })
}

fn rolling_disk<M: Surface + Clone>(
    m: &M,
    x: Vector3<f64>,
    heading: Vector3<f64>,
    steps: usize,
) -> Result<(Residuals, usize, usize, f64)> {
    let sys = RollingDisk::new(m.clone(), 0.2)?;
    let q0 = RollingDiskState {
        x,
        heading,
        roll_rate: 5.0,
        steer_rate: 0.2,
    }
    .to_vector();
    // Alternating accelerations: over a segment of ~780 s the roll rate moves by
    // +-0.5 and back, the steering rate by at most 0.4.
    let segs = schedule(steps, |k| {
        let sign = if (k as usize) % 2 == 0 { 1.0 } else { -1.0 };
        Vector2::new(sign * 6.4e-4, sign * 5e-4 * (0.9 * k).cos())
    });
    timed(|| {
        simulate(
            &sys,
            &q0,
            &segs,
            &config(Method::Rk4 { dt: DT }, steps),
            None,
        )
    })
}

fn rolling_sphere<M: Surface + Clone>(
    m: &M,
    x: Vector3<f64>,
    steps: usize,
) -> Result<(Residuals, usize, usize, f64)> {
    let sys = RollingSphere::new(m.clone(), 0.3)?;
    let q0 = RollingSphereState::with_default_frame(m, x, Matrix3::identity()).to_vector();
    let segs = schedule(steps, |k| {
        Vector2::new(0.5 * (1.3 * k).cos(), 1.0 + 0.3 * (0.7 * k).sin())
    });
    timed(|| {
        simulate_rolling_sphere(
            &sys,
            &q0,
            &segs,
            &config(Method::Rkmk4 { dt: DT }, steps),
            None,
        )
    })
}

fn timed<const N: usize>(
    run: impl FnOnce() -> Result<
        chaplygin_integrator::Trajectory<N>,
        chaplygin_integrator::IntegratorError,
    >,
) -> Result<(Residuals, usize, usize, f64)> {
    let t = Instant::now();
    let traj = run()?;
    let seconds = t.elapsed().as_secs_f64();
    let _: SVector<f64, N> = traj.final_state;
    Ok((traj.max_residuals, traj.steps, traj.evaluations, seconds))
}

fn json_number(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

fn residuals_json(r: &Residuals) -> serde_json::Value {
    let mut o = serde_json::Map::new();
    o.insert("phi".into(), json_number(r.surface));
    for (name, v) in [
        ("unit", r.unit),
        ("tangent", r.tangent),
        ("frame", r.frame),
        ("rotation", r.rotation),
    ] {
        if let Some(v) = v {
            o.insert(name.into(), json_number(v));
        }
    }
    serde_json::Value::Object(o)
}

/// One run: system, surface, method, and the run (max residuals, steps, evaluations,
/// seconds).
type Job<'a> = (
    &'static str,
    &'static str,
    &'static str,
    Box<dyn Fn() -> Result<(Residuals, usize, usize, f64)> + 'a>,
);

/// Every run, `steps` steps each.
fn jobs<'a>(torus: &'a Torus, ellipsoid: &'a Ellipsoid, steps: usize) -> Vec<Job<'a>> {
    // Starts: on the outer equator of the torus / the tip of the ellipsoid's long axis,
    // heading tilted out of the horizontal (both normals are e1 there).
    let (xt, xe) = (Vector3::new(7.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0));
    let heading = Vector3::new(0.0, 0.6, 0.8);
    vec![
        (
            "knife_edge",
            "torus",
            "rk4",
            Box::new(move || knife_edge(torus, xt, heading, steps)),
        ),
        (
            "knife_edge",
            "ellipsoid",
            "rk4",
            Box::new(move || knife_edge(ellipsoid, xe, heading, steps)),
        ),
        (
            "rolling_disk",
            "torus",
            "rk4",
            Box::new(move || rolling_disk(torus, xt, heading, steps)),
        ),
        (
            "rolling_disk",
            "ellipsoid",
            "rk4",
            Box::new(move || rolling_disk(ellipsoid, xe, heading, steps)),
        ),
        (
            "rolling_sphere",
            "torus",
            "rkmk4",
            Box::new(move || rolling_sphere(torus, xt, steps)),
        ),
        (
            "rolling_sphere",
            "ellipsoid",
            "rkmk4",
            Box::new(move || rolling_sphere(ellipsoid, xe, steps)),
        ),
    ]
}

/// `cargo xtask soak`.
pub(crate) fn run(args: &Args, progress: Progress) -> Result<()> {
    let steps = args.steps;
    let only = args.only.as_deref();
    let torus = Torus::new(5.0, 2.0)?;
    let ellipsoid = Ellipsoid::new([2.0, 1.5, 1.0])?;
    let jobs = jobs(&torus, &ellipsoid, steps);
    crate::stdout::line(format!(
        "soak: {steps} steps per run, dt = 2^-7, projection after every step, tolerance {TOLERANCE:e}"
    ))?;
    crate::stdout::line(
        "| system | surface | method | steps | seconds | steps/s | max residual | worst kind | pass |",
    )?;
    crate::stdout::line("|---|---|---|---|---|---|---|---|---|")?;
    let jobs: Vec<Job<'_>> = jobs
        .into_iter()
        .filter(|(system, surface, _, _)| only.is_none_or(|o| o == *system || o == *surface))
        .collect();
    let bar = progress.steps(jobs.len() as u64, "runs")?;
    let mut outcomes = Vec::new();
    for (system, surface, method, job) in &jobs {
        bar.set_message(format!("{system} on the {surface}"));
        let (max, steps_done, evaluations, seconds) = job()?;
        bar.inc(1);
        let o = Outcome {
            system,
            surface,
            method,
            steps: steps_done,
            evaluations,
            seconds,
            max,
        };
        let kinds = [
            ("phi", Some(o.max.surface)),
            ("unit", o.max.unit),
            ("tangent", o.max.tangent),
            ("frame", o.max.frame),
            ("rotation", o.max.rotation),
        ];
        let worst = kinds.iter().filter_map(|(n, v)| v.map(|v| (*n, v))).fold(
            ("phi", f64::NEG_INFINITY),
            |a, b| if b.1 > a.1 { b } else { a },
        );
        bar.suspend(|| {
            crate::stdout::line(format!(
                "| {} | {} | {} | {} | {:.2} | {:.3e} | {:.2e} | {} | {} |",
                o.system,
                o.surface,
                o.method,
                o.steps,
                o.seconds,
                o.steps_per_second(),
                o.max.max(),
                worst.0,
                if o.passes() { "yes" } else { "NO" }
            ))
        })?;
        outcomes.push(o);
    }
    bar.finish_and_clear();
    let report = serde_json::json!({
        "steps_requested": steps,
        "dt": DT,
        "tolerance": TOLERANCE,
        "runs": outcomes.iter().map(|o| serde_json::json!({
            "system": o.system,
            "surface": o.surface,
            "method": o.method,
            "steps": o.steps,
            "evaluations": o.evaluations,
            "seconds": json_number(o.seconds),
            "steps_per_second": json_number(o.steps_per_second()),
            "max_residual": json_number(o.max.max()),
            "max_residuals": residuals_json(&o.max),
            "pass": o.passes(),
        })).collect::<Vec<_>>(),
    });
    if let Some(path) = &args.json {
        std::fs::write(path, format!("{report:#}\n"))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let failed: Vec<String> = outcomes
        .iter()
        .filter(|o| !o.passes() || o.steps != steps)
        .map(|o| {
            format!(
                "{} on the {}: max residual {:e}, {} steps",
                o.system,
                o.surface,
                o.max.max(),
                o.steps
            )
        })
        .collect();
    if !failed.is_empty() {
        bail!("soak failed: {}", failed.join("; "));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cli, Command};
    use clap::Parser;

    fn parse(argv: &[&str]) -> Result<Args, clap::Error> {
        let argv = ["xtask", "soak"].iter().chain(argv);
        match Cli::try_parse_from(argv)?.command {
            Command::Soak(args) => Ok(args),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn options() -> Result<()> {
        let args = parse(&[])?;
        assert_eq!((args.steps, args.only, args.json), (10_000_000, None, None));
        let args = parse(&["--steps", "1000", "--only", "torus", "--json", "s.json"])?;
        assert_eq!(args.steps, 1000);
        assert_eq!(args.only.as_deref(), Some("torus"));
        assert_eq!(args.json, Some(std::path::PathBuf::from("s.json")));
        assert!(parse(&["--json", "-"]).is_err());
        Ok(())
    }

    /// `--only` takes exactly the systems and surfaces of the runs; zero steps or an
    /// unknown name is a command-line error.
    #[test]
    fn only_and_bad_values() -> Result<()> {
        let (torus, ellipsoid) = (Torus::new(5.0, 2.0)?, Ellipsoid::new([2.0, 1.5, 1.0])?);
        let mut names: Vec<&str> = jobs(&torus, &ellipsoid, 1)
            .iter()
            .flat_map(|(system, surface, _, _)| [*system, *surface])
            .collect();
        names.sort_unstable();
        names.dedup();
        let mut only = ONLY.to_vec();
        only.sort_unstable();
        assert_eq!(names, only);
        for argv in [
            &["--steps", "0"][..],
            &["--only", "sphere"],
            &["--steps", "1e7"],
        ] {
            assert_eq!(
                parse(argv).err().map(|e| e.exit_code()),
                Some(2),
                "{argv:?}"
            );
        }
        Ok(())
    }
}
