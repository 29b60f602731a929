//! `cargo xtask bench-lie`: the bracket + rank throughput of the audit's inner loop
//! beside the whole audit's (sampling included) in the same run (docs/performance.md,
//! docs/lie.md "Measured figures"), and with `--only` the reference systems of
//! `chaplygin_lie::reference` (the car with 6 trailers, the chained form with 10 states).

use anyhow::Result;
use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::audit::{AuditOptions, audit, sample_key};
use chaplygin_lie::builtin::{
    Built, BuiltinRequest, BuiltinSystem, DEFAULT_BALL_RADIUS, DEFAULT_DISK_RADIUS, SurfaceSpec,
    build, sample_seed,
};
use chaplygin_lie::decide::{Decider, PathChoice};
use chaplygin_lie::rank::{RankOptions, RankSummary};
use chaplygin_lie::reference::{car_trailers, chained_10};
use chaplygin_systems::SystemKind;
use clap::ValueEnum;
use std::time::Instant;

/// The bracket + rank throughput of the audit's inner loop.
///
/// Every built-in system: the knife edge, its sigma form and its dynamic extension on the
/// torus (R = 2, r = 1), the rolling disk, the rolling sphere and the framed rolling
/// sphere on the unit sphere, the framed ball with dynamic extension on the plane:
/// the compiled tape alone on one thread, tape + rank on one thread and on the pool, the
/// whole audit (seeded sampling + tape + rank + summary) of the same number of samples on
/// the pool, its ratio to tape + rank and its set-up (the decider built apart: the
/// brackets chosen and compiled, which the audit's time includes), and the single-point
/// path. The reference
/// systems (car_6_trailers at depth 7, chained_10 at depth 8) only with --only: their
/// compile alone takes seconds.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Points per measurement (4096 seeded states, cycled).
    #[arg(
        long,
        value_name = "N",
        default_value_t = 1 << 20,
        value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
    )]
    points: usize,
    /// Worker threads of the parallel measurement (0: rayon's default,
    /// RAYON_NUM_THREADS or one per core).
    #[arg(long, value_name = "T", default_value_t = 0)]
    threads: usize,
    /// Only this system.
    #[arg(long, value_name = "SYSTEM")]
    only: Option<System>,
    /// Evaluate N distinct seeded states in tape + rank, as the audit does, instead of 4096
    /// cycled ones (with them the branch predictor may learn the rank kernel's
    /// state-dependent branches).
    #[arg(long)]
    distinct: bool,
    /// With --only: also write the system (state names, fields as formulas, constraints,
    /// the brackets evaluated) and the audit's first N samples at seed 0 (the states the
    /// audit of N samples evaluates) to FILE as JSON, for the peer harness
    /// (benches/peers/).
    #[arg(long, value_name = "FILE", requires = "only", value_parser = crate::output::file)]
    write_points: Option<std::path::PathBuf>,
}

/// The benchmarked systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
enum System {
    /// On the torus.
    KnifeEdge,
    /// On the torus.
    KnifeEdgeSigma,
    /// On the sphere.
    RollingDisk,
    /// On the sphere (ball radius 0.5).
    RollingSphere,
    /// On the sphere (ball radius 0.5).
    RollingSphereFramed,
    /// On the torus.
    KnifeEdgeDynamic,
    /// On the plane (ball radius 0.5; on a sphere its depth-5 brackets take seconds to
    /// build).
    RollingSphereDynamic,
    /// The car with 6 trailers (crates/lie/systems/car_6_trailers.json).
    #[value(name = "car_6_trailers")]
    Car6Trailers,
    /// The chained form with 10 states (crates/lie/systems/chained_10.json).
    #[value(name = "chained_10")]
    Chained10,
}

impl System {
    /// Whether the default run (no --only) measures it.
    fn in_default_run(self) -> bool {
        !matches!(self, Self::Car6Trailers | Self::Chained10)
    }

    fn built(self) -> Result<Built> {
        let builtin = |system: BuiltinSystem, surface| {
            let (disk, ball) = match system.kind {
                SystemKind::RollingDisk => (Some(DEFAULT_DISK_RADIUS), None),
                SystemKind::RollingSphere
                | SystemKind::RollingSphereDynamic
                | SystemKind::BallGravity => (None, Some(DEFAULT_BALL_RADIUS)),
                SystemKind::KnifeEdge | SystemKind::KnifeEdgeDynamic => (None, None),
            };
            build(&BuiltinRequest {
                system,
                surface,
                disk_radius: disk,
                ball_radius: ball,
                depth: None,
            })
        };
        let torus = SurfaceSpec::Torus {
            major_radius: 2.0,
            minor_radius: 1.0,
        };
        let sphere = SurfaceSpec::sphere(1.0);
        let reference = match self {
            Self::KnifeEdge => return Ok(builtin(BuiltinSystem::KNIFE_EDGE, torus)?),
            Self::KnifeEdgeSigma => return Ok(builtin(BuiltinSystem::KNIFE_EDGE_SIGMA, torus)?),
            Self::RollingDisk => return Ok(builtin(BuiltinSystem::ROLLING_DISK, sphere)?),
            Self::RollingSphere => return Ok(builtin(BuiltinSystem::ROLLING_SPHERE, sphere)?),
            Self::RollingSphereFramed => {
                return Ok(builtin(BuiltinSystem::ROLLING_SPHERE_FRAMED, sphere)?);
            }
            Self::KnifeEdgeDynamic => {
                return Ok(builtin(BuiltinSystem::KNIFE_EDGE_DYNAMIC, torus)?);
            }
            Self::RollingSphereDynamic => {
                return Ok(builtin(
                    BuiltinSystem::ROLLING_SPHERE_DYNAMIC,
                    SurfaceSpec::plane(),
                )?);
            }
            Self::Car6Trailers => car_trailers(6),
            Self::Chained10 => chained_10(),
        };
        reference
            .map(|l| l.built)
            .ok_or_else(|| anyhow::anyhow!("the shipped reference system does not load"))
    }
}

/// `cargo xtask bench-lie`.
pub(crate) fn run(args: &Args) -> Result<()> {
    let count = args.points;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    for system in System::value_variants() {
        let selected = match args.only {
            Some(o) => o == *system,
            None => system.in_default_run(),
        };
        if !selected {
            continue;
        }
        let built = system.built()?;
        let t = Instant::now();
        let analysis = Analysis::lyndon(&built.symbolic, built.depth)?;
        let compile = t.elapsed().as_secs_f64();
        let n = built.symbolic.state.len();
        if let Some(path) = &args.write_points {
            write_points(&built, &analysis, count, path)?;
        }
        // 4096 distinct sampled states, cycled (or `count` with --distinct): the cost
        // measured is the evaluation.
        let distinct = if args.distinct { count } else { 4096 };
        let seeds: Vec<u64> = (0..distinct as u64).map(|i| sample_seed(9, i)).collect();
        let mut base = Vec::with_capacity(distinct * n);
        built
            .sampler
            .sample_chunk(n, &seeds, &mut base, &mut Vec::new());
        let m = base.len() / n;
        let points: Vec<f64> = (0..count)
            .flat_map(|i| base[(i % m) * n..(i % m + 1) * n].iter().copied())
            .collect();
        let options = RankOptions::default();
        let run = |chunk: &[f64]| -> Result<usize> {
            let mut ws = analysis.workspace();
            let mut out: Vec<RankSummary> = Vec::with_capacity(chunk.len() / n);
            analysis.rank_batch(chunk, &options, &mut ws, &mut out)?;
            Ok(out
                .iter()
                .filter(|r| r.rank == built.symbolic.dimension)
                .count())
        };
        // Single thread, evaluation only (tape) and evaluation + rank.
        let tape = analysis.tape();
        let mut scratch = tape.batch_scratch();
        let t = Instant::now();
        let mut acc = 0.0;
        for chunk in points.chunks(n * chaplygin_lie::tape::LANES) {
            let lanes = chunk.len() / n;
            for (i, lane) in tape.batch_inputs(&mut scratch).iter_mut().enumerate() {
                for l in 0..lanes {
                    lane[l] = chunk[l * n + i];
                }
            }
            tape.run_batch(&mut scratch);
            acc += tape.batch_output(&scratch, 0)[0];
        }
        let eval1 = count as f64 / t.elapsed().as_secs_f64();
        let t = Instant::now();
        let full1 = run(&points)?;
        let rank1 = count as f64 / t.elapsed().as_secs_f64();
        let t = Instant::now();
        let per = (count / 64).max(1) * n;
        let fullp: usize = pool.install(|| {
            use rayon::prelude::*;
            points.par_chunks(per).map(run).sum::<Result<usize>>()
        })?;
        let rankp = count as f64 / t.elapsed().as_secs_f64();
        // The audit's set-up (its decider: the brackets chosen and compiled), timed apart
        // as the peers' set-up is; the audit below builds the same one again.
        let t = Instant::now();
        Decider::new(
            &built,
            built.depth,
            PathChoice::Auto,
            &RankOptions::default(),
        )?;
        let setup = t.elapsed().as_secs_f64();
        // The whole audit of as many samples on the same pool.
        let sweep = pool.install(|| {
            audit(
                &built,
                &AuditOptions {
                    samples: count,
                    ..AuditOptions::default()
                },
                &|_| {},
            )
        })?;
        let auditp = sweep.samples as f64 / sweep.seconds;
        // Single-point cost through the scalar tape path.
        let t = Instant::now();
        let single: u32 = 2000;
        for i in 0..single as usize {
            let q = &base[(i % m) * n..(i % m + 1) * n];
            let _ = analysis.rank_at(q, &options)?;
        }
        let single_us = t.elapsed().as_secs_f64() / f64::from(single) * 1e6;
        crate::stdout::line(format!(
            "{} on {}: {} brackets, tape {} instrs / {} regs (compile {:.1} ms); \
             tape only {:.3} M pts/s; tape+rank 1 thread {:.3} M/s, {} threads {:.3} M/s; \
             audit {:.3} M samples/s ({:.2} x tape+rank; set-up {:.2} ms); \
             single point {:.2} us; full rank {}/{} {}/{} [{acc:.1}]",
            built.system,
            built.surface,
            analysis.active().len(),
            tape.len(),
            tape.n_registers(),
            compile * 1e3,
            eval1 / 1e6,
            rank1 / 1e6,
            pool.current_num_threads(),
            rankp / 1e6,
            auditp / 1e6,
            auditp / rankp,
            setup * 1e3,
            single_us,
            full1,
            count,
            fullp,
            count
        ))?;
    }
    Ok(())
}

/// Each expression printed (the syntax of `chaplygin_expr::parse`).
fn formulas<T: ToString>(v: &[T]) -> Vec<String> {
    v.iter().map(ToString::to_string).collect()
}

/// The system and the audit's first `count` samples at seed 0, as JSON: what the peer
/// harness (benches/peers/) evaluates with other tools.
fn write_points(
    built: &Built,
    analysis: &Analysis,
    count: usize,
    path: &std::path::Path,
) -> Result<()> {
    use anyhow::Context;
    let key = sample_key(built, AuditOptions::default().seed);
    let mut points = Vec::with_capacity(count);
    let mut q = Vec::new();
    for i in 0..count as u64 {
        q.clear();
        if built.sampler.sample_into(sample_seed(key, i), &mut q) {
            points.push(q.clone());
        }
    }
    let s = &built.symbolic;
    let letters: Vec<(String, Vec<String>)> = s
        .letters()
        .into_iter()
        .map(|(name, field)| (name, formulas(&field)))
        .collect();
    let json = serde_json::json!({
        "system": built.system,
        "surface": built.surface,
        "state": s.state,
        "dimension": s.dimension,
        "letters": letters,
        "constraints": formulas(&s.constraints),
        "brackets": analysis.active_labels(),
        "points": points,
    });
    std::fs::write(path, serde_json::to_string(&json)?)
        .with_context(|| format!("writing {}", path.display()))?;
    eprintln!("wrote {} samples to {}", points.len(), path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cli, Command};
    use clap::Parser;

    fn parse(argv: &[&str]) -> Result<Args, clap::Error> {
        let argv = ["xtask", "bench-lie"].iter().chain(argv);
        match Cli::try_parse_from(argv)?.command {
            Command::BenchLie(args) => Ok(args),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn options() -> Result<()> {
        let args = parse(&[])?;
        assert_eq!((args.points, args.threads, args.only), (1 << 20, 0, None));
        assert!(!args.distinct && parse(&["--distinct"])?.distinct);
        let args = parse(&[
            "--points",
            "2000",
            "--threads",
            "1",
            "--only",
            "rolling_disk",
        ])?;
        assert_eq!(
            (args.points, args.threads, args.only),
            (2000, 1, Some(System::RollingDisk))
        );
        let args = parse(&["--only", "knife_edge", "--write-points", "p.json"])?;
        assert_eq!(args.write_points, Some("p.json".into()));
        Ok(())
    }

    /// The system names are the library's; a wrong one or zero points is a command-line
    /// error.
    #[test]
    fn names_and_bad_values() -> Result<()> {
        for system in System::value_variants() {
            assert_eq!(
                system.to_possible_value().map(|v| v.get_name().to_owned()),
                Some(system.built()?.system)
            );
        }
        for argv in [
            &["--only", "knife-edge"][..],
            &["--points", "0"],
            &["--write-points", "p.json"],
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
