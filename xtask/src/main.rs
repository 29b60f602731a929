//! `cargo xtask`: project tasks.
//!
//! - `controllability-audit [SPEC.json ...] [--samples N] [--depth K] [--seed S]
//!   [--threads T] [--shard I/N] [--json OUT] [--tolerance TOL]`
//! - `audit-merge A.json B.json ... [--json OUT]`
//! - `brackets SPEC.json --depth K [--at name=value,...] [--json]` and
//!   `stlc SPEC.json --depth K [--at name=value,...]`: `chaplygin brackets` / `chaplygin
//!   stlc` (the logic is in `chaplygin_cli::brackets`).
//! - `bench-lie [--points N]`: the bracket + rank throughput of the knife edge on the torus
//!   and the rolling disk on the sphere.
//! - `reproduce [--out DIR] [--check]`: the dissertation's worked examples, figures and
//!   `docs/examples.md` (see `reproduce.rs`).
//! - `soak [--steps N] [--only SYSTEM|SURFACE] [--json OUT|-]`: 10^7 projected steps of
//!   every system on the torus and the ellipsoid, residuals below 1e-12 (see `soak.rs`).

// A developer tool, not a library: it indexes its own generated data (sample batches of
// known shape, the three phases of a plan), where a bad index is a bug that fails the run.
#![allow(clippy::indexing_slicing, clippy::print_stdout, clippy::print_stderr)]

use anyhow::{Context, Result, anyhow, bail};
use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::audit::{AuditFile, AuditOptions, audit, markdown_table, merge};
use chaplygin_lie::builtin::{
    Built, BuiltinRequest, SurfaceSpec, build, default_requests, sample_seed,
};
use chaplygin_lie::rank::{RankOptions, RankSummary};
use chaplygin_lie::spec::{Loaded, load_path};
use std::io::IsTerminal;
use std::time::Instant;

mod reproduce;
mod soak;

struct Args {
    positional: Vec<String>,
    flags: Vec<(String, Option<String>)>,
}

impl Args {
    fn parse(raw: &[String], valueless: &[&str]) -> Result<Self> {
        let mut positional = Vec::new();
        let mut flags = Vec::new();
        let mut it = raw.iter();
        while let Some(a) = it.next() {
            if let Some(name) = a.strip_prefix("--") {
                if valueless.contains(&name) {
                    flags.push((name.to_string(), None));
                } else {
                    let v = it.next().ok_or_else(|| anyhow!("--{name} needs a value"))?;
                    flags.push((name.to_string(), Some(v.clone())));
                }
            } else {
                positional.push(a.clone());
            }
        }
        Ok(Self { positional, flags })
    }
    fn get(&self, name: &str) -> Option<&str> {
        self.flags
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| v.as_deref())
    }
    fn has(&self, name: &str) -> bool {
        self.flags.iter().any(|(n, _)| n == name)
    }
    fn number<T: std::str::FromStr>(&self, name: &str) -> Result<Option<T>>
    where
        T::Err: std::fmt::Display,
    {
        self.get(name)
            .map(|v| v.parse::<T>().map_err(|e| anyhow!("--{name} {v}: {e}")))
            .transpose()
    }
    fn check_known(&self, known: &[&str]) -> Result<()> {
        for (n, _) in &self.flags {
            if !known.contains(&n.as_str()) {
                bail!("unknown option --{n} (known: {})", known.join(", "));
            }
        }
        Ok(())
    }
}

const USAGE: &str = "\
cargo xtask <command> [options]

  controllability-audit [SPEC.json ...] [--samples N] [--depth K] [--seed S]
        [--threads T] [--shard I/N] [--json OUT] [--tolerance TOL] [--keep-margins]
      rank sweeps over seeded configurations of every built-in system (or of SPEC.json
      files); Markdown table on stdout, progress on stderr, JSON report with --json
  audit-merge A.json B.json ... [--json OUT]     merge shard reports exactly
  brackets SPEC.json --depth K [--at name=value,...] [--json]
  stlc SPEC.json --depth K [--at name=value,...]  Sussmann's check at the equilibrium
  bench-lie [--points N] [--threads T] [--only SYSTEM]
  reproduce [--out DIR] [--check]                every worked example, figure and docs/examples.md
  soak [--steps N] [--only SYSTEM|SURFACE] [--json OUT|-]   long projected runs

See docs/lie.md, docs/brackets.md and docs/reliability.md.";

fn main() -> Result<()> {
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let wants_help = |a: &String| matches!(a.as_str(), "-h" | "--help" | "help");
    let Some((command, rest)) = raw.split_first() else {
        bail!("{USAGE}");
    };
    if wants_help(command) || rest.iter().any(wants_help) {
        println!("{USAGE}");
        return Ok(());
    }
    match command.as_str() {
        "controllability-audit" => controllability_audit(rest),
        "audit-merge" => audit_merge(rest),
        "brackets" => lie_command(chaplygin_cli::brackets::Which::Brackets, rest),
        "stlc" => lie_command(chaplygin_cli::brackets::Which::Stlc, rest),
        "bench-lie" => bench(rest),
        "reproduce" => reproduce::command(rest),
        "soak" => soak::run(rest),
        other => bail!("unknown command `{other}`"),
    }
}

fn load(path: &str) -> Result<Loaded> {
    load_path(std::path::Path::new(path)).with_context(|| format!("in {path}"))
}

fn controllability_audit(raw: &[String]) -> Result<()> {
    let args = Args::parse(raw, &["keep-margins"])?;
    args.check_known(&[
        "samples",
        "depth",
        "seed",
        "threads",
        "shard",
        "json",
        "tolerance",
        "keep-margins",
    ])?;
    let mut options = AuditOptions::default();
    if let Some(n) = args.number("samples")? {
        options.samples = n;
    }
    options.depth = args.number("depth")?;
    options.seed = args.number("seed")?.unwrap_or(0);
    options.keep_margins = args.has("keep-margins");
    if let Some(t) = args.number("tolerance")? {
        options.rank.tolerance = t;
    }
    if let Some(s) = args.get("shard") {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| anyhow!("--shard expects I/N, found {s}"))?;
        let (i, n): (usize, usize) = (i.parse()?, n.parse()?);
        if n == 0 || i >= n {
            bail!("--shard {s}: need 0 <= I < N");
        }
        options.shard = (i, n);
    }
    let threads: usize = args.number("threads")?.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let systems: Vec<Built> = if args.positional.is_empty() {
        default_requests()
            .iter()
            .map(build)
            .collect::<Result<_, _>>()?
    } else {
        args.positional
            .iter()
            .map(|p| load(p).map(|l| l.built))
            .collect::<Result<_>>()?
    };
    let tty = std::io::stderr().is_terminal();
    let total = options.samples;
    let mut reports = Vec::new();
    let t0 = Instant::now();
    for (k, built) in systems.iter().enumerate() {
        let label = format!(
            "[{}/{}] {} on {}",
            k + 1,
            systems.len(),
            built.system,
            built.surface
        );
        let progress = |done: usize| {
            if tty {
                eprint!("\r{label}: {done}/{total}   ");
            }
        };
        let report = pool.install(|| audit(built, &options, &progress))?;
        if tty {
            eprint!("\r");
        }
        eprintln!(
            "{label}: rank {}..{} of {}, margin min {:.2e}, {:.3e} samples/s",
            report.rank_min,
            report.rank_max,
            report.dimension,
            report.margin_min,
            report.samples_per_second
        );
        reports.push(report);
    }
    eprintln!(
        "audit finished in {:.2} s on {} thread(s)",
        t0.elapsed().as_secs_f64(),
        pool.current_num_threads()
    );
    println!("{}", markdown_table(&reports));
    let file = AuditFile { reports };
    if let Some(path) = args.get("json") {
        std::fs::write(path, serde_json::to_string_pretty(&file)?)
            .with_context(|| format!("writing {path}"))?;
        eprintln!("wrote {path}");
    }
    Ok(())
}

fn audit_merge(raw: &[String]) -> Result<()> {
    let args = Args::parse(raw, &[])?;
    args.check_known(&["json"])?;
    let files = args
        .positional
        .iter()
        .map(|p| -> Result<AuditFile> {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading {p}"))?;
            serde_json::from_str(&text).with_context(|| format!("parsing {p}"))
        })
        .collect::<Result<Vec<_>>>()?;
    let merged = merge(&files)?;
    println!("{}", markdown_table(&merged.reports));
    let text = serde_json::to_string_pretty(&merged)?;
    match args.get("json") {
        Some(path) => std::fs::write(path, text).with_context(|| format!("writing {path}"))?,
        None => println!("{text}"),
    }
    Ok(())
}

/// `cargo xtask brackets` / `cargo xtask stlc`: the `chaplygin brackets` / `chaplygin
/// stlc` commands of the CLI library (`chaplygin_cli::brackets`), same arguments.
fn lie_command(which: chaplygin_cli::brackets::Which, raw: &[String]) -> Result<()> {
    let text = chaplygin_cli::brackets::command(which, raw).map_err(|e| anyhow!(e.one_line()))?;
    print!("{text}");
    Ok(())
}

fn bench(raw: &[String]) -> Result<()> {
    let args = Args::parse(raw, &[])?;
    args.check_known(&["points", "threads", "only"])?;
    let only = args.get("only").map(str::to_owned);
    let count: usize = args.number("points")?.unwrap_or(1 << 20);
    let threads: usize = args.number("threads")?.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let cases = [
        (
            "knife_edge",
            SurfaceSpec::Torus {
                major_radius: 2.0,
                minor_radius: 1.0,
            },
            None,
        ),
        ("rolling_disk", SurfaceSpec::Sphere { radius: 1.0 }, None),
        ("rolling_sphere", SurfaceSpec::Sphere { radius: 1.0 }, None),
    ];
    for (system, surface, depth) in cases {
        if only.as_deref().is_some_and(|o| o != system) {
            continue;
        }
        let built = build(&BuiltinRequest {
            system: system.into(),
            surface,
            disk_radius: None,
            ball_radius: None,
            depth,
        })?;
        let t = Instant::now();
        let analysis = Analysis::lyndon(&built.symbolic, built.depth)?;
        let compile = t.elapsed().as_secs_f64();
        let n = built.symbolic.state.len();
        // 4096 distinct sampled states, cycled: the cost measured is the evaluation.
        let base: Vec<f64> = (0..4096u64)
            .filter_map(|i| (built.sampler)(sample_seed(9, i)))
            .flatten()
            .collect();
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
        // Single-point cost through the scalar tape path.
        let t = Instant::now();
        let single: u32 = 2000;
        for i in 0..single as usize {
            let q = &base[(i % m) * n..(i % m + 1) * n];
            let _ = analysis.rank_at(q, &options)?;
        }
        let single_us = t.elapsed().as_secs_f64() / f64::from(single) * 1e6;
        println!(
            "{system} on {}: {} brackets, tape {} instrs / {} regs (compile {:.1} ms); \
             tape only {:.2} M pts/s; tape+rank 1 thread {:.2} M/s, {} threads {:.2} M/s; \
             single point {:.2} us; full rank {}/{} {}/{} [{acc:.1}]",
            built.surface,
            analysis.active().len(),
            tape.len(),
            tape.n_registers(),
            compile * 1e3,
            eval1 / 1e6,
            rank1 / 1e6,
            pool.current_num_threads(),
            rankp / 1e6,
            single_us,
            full1,
            count,
            fullp,
            count
        );
    }
    Ok(())
}
