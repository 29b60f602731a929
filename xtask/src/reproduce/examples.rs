//! The eight worked examples: inputs as printed, plans, integrated runs, figures, and
//! the markdown of `docs/examples.md`.

use anyhow::{Result, anyhow};
use chaplygin_geometry::AnySurface;
use chaplygin_integrator::{Sample, Segment, simulate, simulate_exact};
use chaplygin_planners::thesis as worked;
use chaplygin_planners::{
    BallPlan, DiskPlan, FlagKind, KnifeEdgePlan, Plan, VerifiedBy, VerifyMode, default_integrator,
    plan_knife_edge, plan_rolling_disk, plan_rolling_sphere, verify_knife_edge,
    verify_rolling_disk, verify_rolling_sphere,
};
use chaplygin_plot::{Figure, Panel, PathChart, RunPlot, Samples, TimeChart};
use chaplygin_systems::{
    KnifeEdge, KnifeEdgeState, RollingDisk, RollingDiskState, RollingSphere, RollingSphereState,
};
use nalgebra::Vector3;
use std::f64::consts::PI;
use std::fmt::Write as _;

/// The sampling interval of every figure (300 to 1000 samples per run).
const SAMPLE_DT: f64 = 0.02;
/// Panel sizes: a time chart alone, one of two stacked, a path.
const ONE: (u32, u32) = (760, 400);
const TWO: (u32, u32) = (760, 320);
const PATH: (u32, u32) = (760, 600);

/// One figure of an example.
pub(crate) struct FigureSpec {
    /// The file name without extension (`fig-3-2`, `ex-3-4-2-path`).
    pub(crate) stem: String,
    /// The thesis's figure number, if the thesis shows it.
    pub(crate) number: Option<&'static str>,
    /// The caption (the thesis's, for its figures).
    pub(crate) caption: String,
    /// What to draw.
    pub(crate) figure: Figure,
}

/// One worked example, reproduced.
pub(crate) struct Example {
    pub(crate) id: &'static str,
    pub(crate) title: &'static str,
    /// Start and goal as printed, and what was done with them.
    pub(crate) inputs: String,
    /// The controls computed, in one table cell.
    pub(crate) controls: String,
    /// Every segment: step, label, duration, controls.
    pub(crate) segments: Vec<[String; 4]>,
    /// What the thesis prints for the controls, and whether it agrees.
    pub(crate) printed: String,
    /// The terminal error of the plan's own verification, and how it was verified.
    pub(crate) error: f64,
    pub(crate) error_method: &'static str,
    /// The terminal error with DOP853 at rtol = atol = 1e-13 and projection.
    pub(crate) dop853_error: f64,
    /// Flags and planner results (slip turns, twist angle, projections).
    pub(crate) notes: Vec<String>,
    /// The errata the example exercises.
    pub(crate) errata: &'static str,
    pub(crate) figures: Vec<FigureSpec>,
}

/// Fixed four-decimal formatting (no `-0.0000`).
pub(crate) fn f4(x: f64) -> String {
    let s = format!("{x:.4}");
    if s == "-0.0000" {
        "0.0000".to_owned()
    } else {
        s
    }
}

/// Errors in scientific notation with two digits (projection distances).
fn sci(x: f64) -> String {
    format!("{x:.1e}")
}

/// A terminal error as the next power of ten above it (`4.5e-12` -> `< 1e-11`): the
/// table states what the run guarantees, and does not change with the last bits of a
/// library function (an error at rounding level moves by ulps between builds).
pub(crate) fn bound(x: f64) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    // The smallest integer k with x < 10^k.
    let mut k = x.log10().floor() as i32 + 1;
    while 10f64.powi(k - 1) > x {
        k -= 1;
    }
    format!("< 1e{k}")
}

fn v3(v: &Vector3<f64>) -> String {
    format!("({}, {}, {})", f4(v.x), f4(v.y), f4(v.z))
}

fn method(by: &VerifiedBy) -> &'static str {
    match by {
        VerifiedBy::ExactFlow => "exact flow",
        VerifiedBy::Integrator(_) => "DOP853",
    }
}

fn notes<S, C>(plan: &Plan<S, C>) -> Vec<String> {
    let mut out: Vec<String> = plan
        .flags
        .iter()
        .map(|f| match &f.kind {
            FlagKind::Projected { which, distance } => {
                format!(
                    "{which} as printed projected onto Q (distance {})",
                    sci(*distance)
                )
            }
            _ => f.to_string(),
        })
        .collect();
    if let Some(l) = plan.info.slip_turns {
        out.push(format!("slip turns l = {l}"));
    }
    if let Some(phi) = plan.info.twist_angle {
        out.push(format!("twist angle = {}", f4(phi)));
    }
    out
}

pub(crate) fn time_figure(
    stem: &str,
    number: Option<&'static str>,
    caption: &str,
    charts: Vec<TimeChart>,
) -> FigureSpec {
    let size = if charts.len() == 1 { ONE } else { TWO };
    FigureSpec {
        stem: stem.to_owned(),
        number,
        caption: caption.to_owned(),
        figure: Figure::column(charts.into_iter().map(Panel::Time).collect(), size),
    }
}

pub(crate) fn path_figure(
    stem: &str,
    number: Option<&'static str>,
    caption: &str,
    path: PathChart,
) -> FigureSpec {
    FigureSpec {
        stem: stem.to_owned(),
        number,
        caption: caption.to_owned(),
        figure: Figure::column(vec![Panel::Path(path)], PATH),
    }
}

/// `fig-3-2` for Figure 3.2.
fn stem(number: &str) -> String {
    format!("fig-{}", number.replace('.', "-"))
}

fn thesis(number: &'static str, caption: &str) -> (String, Option<&'static str>, String) {
    (
        stem(number),
        Some(number),
        format!("Figure {number}: {caption}"),
    )
}

fn schedule<S, C>(
    plan: &Plan<S, C>,
    to_vector: impl Fn(&C) -> nalgebra::Vector2<f64>,
) -> Vec<Segment<2>> {
    plan.segments
        .iter()
        .map(|s| Segment::new(s.duration, to_vector(&s.controls)))
        .collect()
}

fn samples_of<const N: usize>(
    run: Result<chaplygin_integrator::Trajectory<N>, chaplygin_integrator::IntegratorError>,
) -> Result<Vec<Sample<N>>> {
    Ok(run.map_err(|e| anyhow!("integration: {e}"))?.samples)
}

// ---------------------------------------------------------------- knife edge

fn knife_samples(surface: &AnySurface, plan: &KnifeEdgePlan) -> Result<Vec<Sample<6>>> {
    let q0 = plan.start.to_vector();
    let segs = schedule(plan, |c| c.to_vector());
    let dt = Some(SAMPLE_DT);
    match surface {
        AnySurface::Plane(m) => {
            samples_of(simulate_exact(&KnifeEdge::new(m.clone()), &q0, &segs, dt))
        }
        AnySurface::Sphere(m) => {
            samples_of(simulate_exact(&KnifeEdge::new(m.clone()), &q0, &segs, dt))
        }
        AnySurface::Hyperboloid(m) => samples_of(simulate(
            &KnifeEdge::new(m.clone()),
            &q0,
            &segs,
            &default_integrator(),
            dt,
        )),
        AnySurface::Torus(m) => samples_of(simulate(
            &KnifeEdge::new(m.clone()),
            &q0,
            &segs,
            &default_integrator(),
            dt,
        )),
        AnySurface::Ellipsoid(_) | AnySurface::Cylinder(_) | AnySurface::Formula(_) => Err(
            anyhow!("no worked example of the knife edge on this surface"),
        ),
    }
}

fn knife_controls(plan: &KnifeEdgePlan) -> String {
    plan.segments
        .iter()
        .map(|s| {
            let c = s.controls;
            if c.speed != 0.0 {
                format!("V = {}", f4(c.speed))
            } else if c.turn_rate != 0.0 {
                format!("ω = {}", f4(c.turn_rate))
            } else {
                "null".to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The knife-edge figures by kind.
enum KnifeFig {
    Position,
    Gamma,
    GammaSigma,
    Controls,
    Path,
}

struct KnifeCase {
    /// The inputs, shared with the planners' tests and the benches.
    example: worked::Example<KnifeEdgeState>,
    title: &'static str,
    inputs: &'static str,
    printed: Option<(&'static str, [(f64, f64); 3])>,
    errata: &'static str,
    figures: Vec<(KnifeFig, Option<&'static str>, &'static str)>,
}

fn knife(case: KnifeCase) -> Result<Example> {
    let e = &case.example;
    let plan = plan_knife_edge(&e.surface, &e.start, &e.goal, &e.timing, &e.options)?;
    let verification = plan
        .verification
        .as_ref()
        .ok_or_else(|| anyhow!("{}: no verification", e.number))?;
    let dop = verify_knife_edge(
        &e.surface,
        &plan,
        VerifyMode::Integrate(default_integrator()),
    )?
    .ok_or_else(|| anyhow!("{}: no DOP853 verification", e.number))?;
    let samples = knife_samples(&e.surface, &plan)?;
    let surface = e.surface.clone();
    let segs = schedule(&plan, |c| c.to_vector());
    let run = RunPlot {
        surface: &surface,
        samples: Samples::KnifeEdge(&samples),
        segments: &segs,
        goal: Some([plan.goal.x.x, plan.goal.x.y, plan.goal.x.z]),
    };
    let figures = case
        .figures
        .iter()
        .map(|(kind, number, caption)| {
            let (stem_name, number, caption) = match number {
                Some(n) => thesis(n, caption),
                None => (
                    format!("ex-{}-path", e.number.replace('.', "-")),
                    None,
                    (*caption).to_owned(),
                ),
            };
            match kind {
                KnifeFig::Position => time_figure(
                    &stem_name,
                    number,
                    &caption,
                    vec![run.position("Position x")],
                ),
                KnifeFig::Gamma => {
                    time_figure(&stem_name, number, &caption, vec![run.gamma("Heading γ")])
                }
                KnifeFig::GammaSigma => time_figure(
                    &stem_name,
                    number,
                    &caption,
                    vec![run.gamma("Heading γ"), run.sigma("σ = ν × γ")],
                ),
                KnifeFig::Controls => time_figure(
                    &stem_name,
                    number,
                    &caption,
                    run.controls(&["Speed V", "Turn rate ω"]),
                ),
                KnifeFig::Path => path_figure(
                    &stem_name,
                    number,
                    &caption,
                    run.path("Knife-edge trajectory"),
                ),
            }
        })
        .collect();
    let printed = match case.printed {
        None => "figures only".to_owned(),
        Some((text, values)) => {
            // Printed to three decimals (or as exact multiples of pi, which are also
            // within 5e-4 of their three-digit values).
            let agrees = plan.segments.iter().zip(values).all(|(s, (v, w))| {
                (s.controls.speed - v).abs() < 5e-4 && (s.controls.turn_rate - w).abs() < 5e-4
            });
            format!("{text} ({})", if agrees { "agrees" } else { "DIFFERS" })
        }
    };
    Ok(Example {
        id: e.number,
        title: case.title,
        inputs: format!(
            "{} Planned from x⁰ = {}, γ⁰ = {} to xᶠ = {}, γᶠ = {}.",
            case.inputs,
            v3(&plan.start.x),
            v3(&plan.start.heading),
            v3(&plan.goal.x),
            v3(&plan.goal.heading)
        ),
        controls: knife_controls(&plan),
        segments: plan
            .segments
            .iter()
            .map(|s| {
                [
                    s.step.to_string(),
                    s.label.to_owned(),
                    f4(s.duration),
                    format!(
                        "V = {}, ω = {}",
                        f4(s.controls.speed),
                        f4(s.controls.turn_rate)
                    ),
                ]
            })
            .collect(),
        printed,
        error: verification.error.max(),
        error_method: method(&verification.method),
        dop853_error: dop.error.max(),
        notes: notes(&plan),
        errata: case.errata,
        figures,
    })
}

// ---------------------------------------------------------------- rolling disk

#[allow(clippy::too_many_arguments)] // one per column of the example's description
fn disk_example(
    example: worked::Example<RollingDiskState>,
    title: &'static str,
    inputs: &'static str,
    errata: &'static str,
    numbers: [&'static str; 3],
    extra_path: &'static str,
) -> Result<Example> {
    let worked::Example {
        number: id,
        surface,
        radius,
        start,
        goal,
        timing,
        options,
    } = example;
    let r = radius.ok_or_else(|| anyhow!("{id}: no disk radius"))?;
    let plan: DiskPlan = plan_rolling_disk(&surface, r, &start, &goal, &timing, &options)?;
    let verification = plan
        .verification
        .as_ref()
        .ok_or_else(|| anyhow!("{id}: no verification"))?;
    let dop = verify_rolling_disk(
        &surface,
        r,
        &plan,
        VerifyMode::Integrate(default_integrator()),
    )?
    .ok_or_else(|| anyhow!("{id}: no DOP853 verification"))?;
    let q0 = plan.start.to_vector();
    let segs = schedule(&plan, |c| c.to_vector());
    let dt = Some(SAMPLE_DT);
    let samples = match &surface {
        AnySurface::Plane(m) => samples_of(simulate_exact(
            &RollingDisk::new(m.clone(), r)?,
            &q0,
            &segs,
            dt,
        ))?,
        AnySurface::Sphere(m) => samples_of(simulate_exact(
            &RollingDisk::new(m.clone(), r)?,
            &q0,
            &segs,
            dt,
        ))?,
        _ => {
            return Err(anyhow!(
                "{id}: the disk examples are on the plane and the sphere"
            ));
        }
    };
    let run = RunPlot {
        surface: &surface,
        samples: Samples::RollingDisk(&samples),
        segments: &segs,
        goal: Some([plan.goal.x.x, plan.goal.x.y, plan.goal.x.z]),
    };
    let where_ = if matches!(surface, AnySurface::Plane(_)) {
        "flat surface case"
    } else {
        "spherical surface case"
    };
    let (s0, n0, c0) = thesis(numbers[0], &format!("Position x ({where_})."));
    let (s1, n1, c1) = thesis(numbers[1], &format!("Vectors γ and σ ({where_})."));
    let (s2, n2, c2) = thesis(
        numbers[2],
        &format!("Controls (u₁, u₂) and angular velocities (ω_r, ω_s) ({where_})."),
    );
    let figures = vec![
        time_figure(&s0, n0, &c0, vec![run.position("Position x")]),
        time_figure(
            &s1,
            n1,
            &c1,
            vec![run.gamma("Heading γ"), run.sigma("σ = n × γ")],
        ),
        time_figure(
            &s2,
            n2,
            &c2,
            run.controls(&[
                "Controls u₁ (roll), u₂ (steer)",
                "Angular velocities ω_r, ω_s",
            ]),
        ),
        path_figure(
            &format!("ex-{}-path", id.replace('.', "-")),
            None,
            extra_path,
            run.path("Path of the contact point"),
        ),
    ];
    // Each phase is +-2 w*/T for T/2 then the opposite: the peak rate w* is the first
    // half's acceleration times its duration.
    let peaks: Vec<String> = plan
        .segments
        .chunks(2)
        .enumerate()
        .map(|(i, pair)| {
            let s = &pair[0];
            let (name, a) = if s.controls.roll_accel != 0.0 {
                ("ω_r", s.controls.roll_accel)
            } else {
                ("ω_s", s.controls.steer_accel)
            };
            format!(
                "{name}{} = {}",
                ["¹", "²", "³"][i.min(2)],
                f4(a * s.duration)
            )
        })
        .collect();
    Ok(Example {
        id,
        title,
        inputs: format!(
            "{inputs} Planned from x⁰ = {}, γ⁰ = {} to xᶠ = {}, γᶠ = {}, at rest at both ends; r = 0.2, T = 2.",
            v3(&plan.start.x),
            v3(&plan.start.heading),
            v3(&plan.goal.x),
            v3(&plan.goal.heading)
        ),
        controls: format!("peak rates {} (u = ±2ω*/T)", peaks.join(", ")),
        segments: plan
            .segments
            .iter()
            .map(|s| {
                [
                    s.step.to_string(),
                    s.label.to_owned(),
                    f4(s.duration),
                    format!(
                        "u₁ = {}, u₂ = {}",
                        f4(s.controls.roll_accel),
                        f4(s.controls.steer_accel)
                    ),
                ]
            })
            .collect(),
        printed: "figures only".to_owned(),
        error: verification.error.max(),
        error_method: method(&verification.method),
        dop853_error: dop.error.max(),
        notes: notes(&plan),
        errata,
        figures,
    })
}

// ---------------------------------------------------------------- rolling sphere

#[allow(clippy::too_many_arguments)]
fn ball_example(
    example: worked::Example<RollingSphereState>,
    title: &'static str,
    inputs: &'static str,
    errata: &'static str,
    figures: Vec<(&'static str, &'static str, BallFig)>,
) -> Result<Example> {
    let worked::Example {
        number: id,
        surface,
        radius,
        start,
        goal,
        timing,
        options,
    } = example;
    let r_s = radius.ok_or_else(|| anyhow!("{id}: no ball radius"))?;
    let plan: BallPlan = plan_rolling_sphere(&surface, r_s, &start, &goal, &timing, &options)?;
    let verification = plan
        .verification
        .as_ref()
        .ok_or_else(|| anyhow!("{id}: no verification"))?;
    let dop = verify_rolling_sphere(
        &surface,
        r_s,
        &plan,
        VerifyMode::Integrate(default_integrator()),
    )?
    .ok_or_else(|| anyhow!("{id}: no DOP853 verification"))?;
    let q0 = plan.start.to_vector();
    let segs = schedule(&plan, |c| c.to_vector());
    let dt = Some(SAMPLE_DT);
    let samples = match &surface {
        AnySurface::Plane(m) => samples_of(simulate_exact(
            &RollingSphere::new(m.clone(), r_s)?,
            &q0,
            &segs,
            dt,
        ))?,
        AnySurface::Sphere(m) => samples_of(simulate_exact(
            &RollingSphere::new(m.clone(), r_s)?,
            &q0,
            &segs,
            dt,
        ))?,
        _ => {
            return Err(anyhow!(
                "{id}: the ball examples are on the plane and the sphere"
            ));
        }
    };
    let run = RunPlot {
        surface: &surface,
        samples: Samples::RollingSphere(&samples),
        segments: &segs,
        goal: Some([plan.goal.x.x, plan.goal.x.y, plan.goal.x.z]),
    };
    let figures = figures
        .into_iter()
        .map(|(number, caption, kind)| {
            let (s, n, c) = thesis(number, caption);
            match kind {
                BallFig::Position => time_figure(&s, n, &c, vec![run.position("Position x")]),
                BallFig::Frame => time_figure(
                    &s,
                    n,
                    &c,
                    vec![run.gamma("Basis vector γ"), run.sigma("Basis vector σ")],
                ),
                BallFig::Controls => time_figure(&s, n, &c, run.controls(&["Controls ω₁, ω₂"])),
                BallFig::Path => path_figure(
                    &s,
                    n,
                    &c,
                    run.path("Path of the contact point, body axes at the switches"),
                ),
            }
        })
        .collect();
    let info = match (plan.info.slip_turns, plan.info.twist_angle) {
        (Some(l), Some(phi)) => format!("; slip l = {l}, twist {}", f4(phi)),
        _ => String::new(),
    };
    Ok(Example {
        id,
        title,
        inputs: format!(
            "{inputs} Planned from x⁰ = {} to xᶠ = {}; r_s = 2, T = 2.",
            v3(&plan.start.x),
            v3(&plan.goal.x)
        ),
        controls: format!(
            "{} rolls (ω₁, ω₂ per step below){info}",
            plan.segments.len()
        ),
        segments: plan
            .segments
            .iter()
            .map(|s| {
                [
                    s.step.to_string(),
                    s.label.to_owned(),
                    f4(s.duration),
                    format!(
                        "ω₁ = {}, ω₂ = {}",
                        f4(s.controls.omega.x),
                        f4(s.controls.omega.y)
                    ),
                ]
            })
            .collect(),
        printed: "figures only".to_owned(),
        error: verification.error.max(),
        error_method: method(&verification.method),
        dop853_error: dop.error.max(),
        notes: notes(&plan),
        errata,
        figures,
    })
}

/// The rolling-sphere figures by kind.
enum BallFig {
    Position,
    Frame,
    Controls,
    Path,
}

// ---------------------------------------------------------------- the eight examples

/// Every worked example, in the thesis's order.
pub(crate) fn all() -> Result<Vec<Example>> {
    let [k342, k353, k362, k372] = worked::knife_edge()?;
    let [d443, d453] = worked::rolling_disk()?;
    let [b532, b542] = worked::rolling_sphere()?;
    Ok(vec![
        knife(KnifeCase {
            example: k342,
            title: "Knife edge on the plane",
            inputs: "As printed (t = 2, 4, 6).",
            printed: Some((
                "V = 0, 1.414, 0; ω = 1.178, 0, 1.178",
                [(0.0, 1.178), (1.414, 0.0), (0.0, 1.178)],
            )),
            errata: "every turn by atan2 (plain atan gives ω₁ = −0.3927 and misses by 5.66); the denominators γ⁰·γ¹, γ¹·γᶠ",
            figures: vec![
                (
                    KnifeFig::Position,
                    Some("3.2"),
                    "Position of the knife edge moving on a flat surface.",
                ),
                (
                    KnifeFig::GammaSigma,
                    Some("3.3"),
                    "Direction of the knife edge moving on a flat surface.",
                ),
                (
                    KnifeFig::Controls,
                    Some("3.4"),
                    "Control effort for the knife edge moving on a flat surface.",
                ),
                (
                    KnifeFig::Path,
                    None,
                    "Path in the plane (not a figure of the thesis).",
                ),
            ],
        })?,
        knife(KnifeCase {
            example: k353,
            title: "Knife edge on the sphere",
            inputs: "As printed (R = 2, T = 2).",
            printed: Some((
                "V = 0, π/2, 0; ω = π/8, 0, π/4",
                [(0.0, PI / 8.0), (PI / 2.0, 0.0), (0.0, PI / 4.0)],
            )),
            errata: "V₂ = R atan2(|n⁰×nᶠ|, n⁰·nᶠ)/(t₂−t₁) (the printed ratio divides by x⁰·xᶠ = 0 here); ω₁, ω₃ as turn angles between headings; γ¹ undefined in the text, step 3 starts from γ²",
            figures: vec![
                (
                    KnifeFig::Position,
                    Some("3.5"),
                    "Position of the knife edge moving on a flat surface (so captioned in the thesis; the surface is the sphere).",
                ),
                (
                    KnifeFig::GammaSigma,
                    Some("3.6"),
                    "Direction of the knife edge moving on a flat surface (sic: the sphere).",
                ),
                (
                    KnifeFig::Controls,
                    Some("3.7"),
                    "Control effort for the knife edge moving on a flat surface (sic: the sphere).",
                ),
                (
                    KnifeFig::Path,
                    None,
                    "Path on the sphere (not a figure of the thesis).",
                ),
            ],
        })?,
        knife(KnifeCase {
            example: k362,
            title: "Knife edge on the hyperboloid",
            inputs: "As printed, x⁰ = (2.828, 3, 4) and xᶠ = (2.828, −3, −4) are off the surface (φ = −0.0024; 2.828 stands for 2√2) and are projected onto Q; t = 2, 4, …, 14; first family of rulings.",
            printed: None,
            errata: "x⁰ off the surface as printed; rulings x₃ = a v (the printed ±v give one family); waist point by atan2; γ¹ from the ruling (0/0 on the waist); V₄ by atan2, signed; step 5 turns from S(e₃)ν², sets ω₅; step 1 \"go to Step 3\" is Step 2",
            figures: vec![
                (KnifeFig::Path, Some("3.9"), "Knife-edge trajectory."),
                (KnifeFig::Position, Some("3.10"), "Time response of x."),
                (KnifeFig::Gamma, Some("3.11"), "Time response of γ."),
                (
                    KnifeFig::Controls,
                    Some("3.12"),
                    "Time responses of V and ω.",
                ),
            ],
        })?,
        knife(KnifeCase {
            example: k372,
            title: "Knife edge on the torus",
            inputs: "As printed (R = 5, r = 2, t = 2, 4, …, 14); the heading (0.7071, −0.7071, 0) is unit only to 1e-5 and is projected onto Q.",
            printed: None,
            errata: "u⁰, uᶠ and (3.35), (3.37), (3.39) by atan2; σ¹, σ⁵, σ⁶ not unit as printed (|S(ν⁰)ν¹| = |sin v⁰|); worked in the surface parameters (u, v), exact on the equators and for u⁰ = uᶠ, uᶠ ± π",
            figures: vec![
                (
                    KnifeFig::Path,
                    Some("3.13"),
                    "The trajectory of the knife edge.",
                ),
                (KnifeFig::Position, Some("3.14"), "Position x."),
                (
                    KnifeFig::GammaSigma,
                    Some("3.15"),
                    "Direction vectors γ and σ.",
                ),
                (KnifeFig::Controls, Some("3.16"), "Speed V and turn rate ω."),
            ],
        })?,
        disk_example(
            d443,
            "Rolling disk on the plane",
            "As printed.",
            "ω_s¹, ω_r², ω_s³ by atan2; (4.9) right as printed; the [g₂, f] bracket of 4.4.1 has one 0 too many (typesetting)",
            ["4.4", "4.5", "4.6"],
            "Path in the plane (not a figure of the thesis).",
        )?,
        disk_example(
            d453,
            "Rolling disk on the sphere",
            "As printed (R = 2).",
            "atan2 for ω_s¹, ω_r², ω_s³; σ¹ = S(n⁰)nᶠ normalised (printed unnormalised: γ¹ of length sin(arc))",
            ["4.8", "4.9", "4.10"],
            "Path on the sphere (not a figure of the thesis).",
        )?,
        ball_example(
            b532,
            "Rolling sphere on the plane",
            "As printed (R⁰, Rᶠ as printed).",
            "atan2 everywhere (plain atan leaves the final attitude π off); (5.11)-(5.12) underdetermined, closed form for x³; step 6's x⁵ is x⁶",
            vec![
                ("5.4", "Position x (flat surface case).", BallFig::Position),
                (
                    "5.5",
                    "Controls ω₁ and ω₂ (flat surface case).",
                    BallFig::Controls,
                ),
                (
                    "5.6",
                    "The path of the contact point of the rolling sphere (flat surface case).",
                    BallFig::Path,
                ),
            ],
        )?,
        ball_example(
            b542,
            "Rolling sphere on the sphere",
            "As printed (R_s = 10).",
            "the printed twist (steps 5-9) does not close on the sphere (the printed plan ends 0.034 from xᶠ, 0.064 rad off): twist at x², slip, Brent on the twist angle; the slip rotates the attitude; x³ exists under a condition other than (5.19); norms where dot products are printed",
            vec![
                (
                    "5.8",
                    "Position x (spherical surface case).",
                    BallFig::Position,
                ),
                (
                    "5.9",
                    "Basis vectors of the actuation plane (spherical surface case).",
                    BallFig::Frame,
                ),
                (
                    "5.10",
                    "Controls ω₁ and ω₂ (spherical surface case).",
                    BallFig::Controls,
                ),
                (
                    "5.11",
                    "The path of the contact point of the rolling sphere (spherical surface case).",
                    BallFig::Path,
                ),
            ],
        )?,
    ])
}

/// Text for a markdown table cell (`|` escaped).
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// `3.4.2` -> `example-342` (a stable anchor).
fn anchor(id: &str) -> String {
    format!("example-{}", id.replace('.', ""))
}

/// The text of `docs/examples.md`.
pub(crate) fn markdown(examples: &[Example]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# The dissertation's worked examples, reproduced\n");
    let _ = writeln!(
        s,
        "Generated by `cargo xtask reproduce` — do not edit by hand. Every number below is computed: \
         each example is planned by `chaplygin-planners` from the inputs the thesis prints, the plan is \
         integrated by `chaplygin-integrator`, and the figures are drawn by the plot module of \
         `chaplygin-cli` (the same code as `chaplygin simulate --plot`). `cargo xtask reproduce --check` \
         (also run by `cargo test -p xtask`) fails when this file or a figure under `docs/figures/` is out \
         of date. The corrections are derived in [planners.md](planners.md); the list of known errata is \
         `shared/ERRATA.md`.\n"
    );
    let _ = writeln!(
        s,
        "Terminal error: the largest of `|x − xᶠ|`, the heading or attitude angle and (disk) the final \
         rates, by the plan's own verification (closed-form flows on the plane and the sphere, DOP853 on \
         the hyperboloid and the torus) and, independently, by DOP853 at rtol = atol = 1e-13 with projection.\n"
    );
    let _ = writeln!(
        s,
        "| example | controls computed | printed in the thesis | terminal error | errata exercised |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for e in examples {
        let _ = writeln!(
            s,
            "| [{} {}](#{}) | {} | {} | {} ({}); DOP853 {} | {} |",
            e.id,
            e.title.to_lowercase(),
            anchor(e.id),
            cell(&e.controls),
            cell(&e.printed),
            bound(e.error),
            e.error_method,
            bound(e.dop853_error),
            cell(e.errata)
        );
    }
    let figures: usize = examples.iter().map(|e| e.figures.len()).sum();
    let thesis = examples
        .iter()
        .flat_map(|e| &e.figures)
        .filter(|f| f.number.is_some())
        .count();
    let _ = writeln!(
        s,
        "\n{figures} figures ({thesis} of the thesis, {} paths it does not show), each as SVG and PNG in \
         [figures/](figures/).\n",
        figures - thesis
    );
    for e in examples {
        let _ = writeln!(
            s,
            "<a id=\"{}\"></a>\n\n## Example {}: {}\n",
            anchor(e.id),
            e.id,
            e.title.to_lowercase()
        );
        let _ = writeln!(s, "{}\n", e.inputs);
        let _ = writeln!(s, "| step | thesis step | duration | controls |");
        let _ = writeln!(s, "|---|---|---|---|");
        for [step, label, duration, controls] in &e.segments {
            let _ = writeln!(s, "| {step} | {} | {duration} | {controls} |", cell(label));
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "Terminal error {} ({}), DOP853 {}. Errata exercised: {}.\n",
            bound(e.error),
            e.error_method,
            bound(e.dop853_error),
            e.errata
        );
        if !e.notes.is_empty() {
            let _ = writeln!(s, "Notes: {}.\n", e.notes.join("; "));
        }
        for f in &e.figures {
            let _ = writeln!(
                s,
                "![{}](figures/{}.svg)\n\n*{}*\n",
                f.caption, f.stem, f.caption
            );
        }
    }
    s
}
