//! Beyond the dissertation: Examples 3.4.2 and 5.4.2 executed rest to rest by the
//! dynamic extensions (accelerations as controls, the bang-bang time scaling of the
//! kinematic plans), and the homogeneous ball rolling under gravity in a bowl, with its
//! energy.

use super::examples::{FigureSpec, bound, f4, path_figure, time_figure};
use anyhow::{Result, anyhow};
use chaplygin_geometry::{AnySurface, FormulaSurface};
use chaplygin_integrator::{IntegratorConfig, Sample, Segment, simulate, simulate_exact};
use chaplygin_planners::dynamic::{self, DynamicPlan, Phase};
use chaplygin_planners::thesis as worked;
use chaplygin_planners::{VerifyMode, default_integrator, plan_knife_edge, plan_rolling_sphere};
use chaplygin_plot::{Panel, RunPlot, Samples, Series, TimeChart};
use chaplygin_systems::ball_gravity::DEFAULT_GRAVITY;
use chaplygin_systems::{BallGravity, KnifeEdgeDynamic, RollingSphereDynamic};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};
use std::fmt::Write as _;

/// The acceleration bound of both rest-to-rest examples.
const MAX_ACCEL: f64 = 1.0;
/// The sampling interval of the figures.
const SAMPLE_DT: f64 = 0.02;

/// One example beyond the dissertation, reproduced.
pub(crate) struct Worked {
    /// The anchor and figure stem (`3-4-2-rest`).
    pub(crate) id: &'static str,
    pub(crate) title: &'static str,
    /// The paragraphs of its section.
    pub(crate) text: Vec<String>,
    /// Every segment: step, part, label, duration, controls (empty for none).
    pub(crate) segments: Vec<[String; 5]>,
    pub(crate) figures: Vec<FigureSpec>,
}

fn schedule<S, C>(
    plan: &chaplygin_planners::Plan<S, C>,
    to_vector: impl Fn(&C) -> Vector2<f64>,
) -> Vec<Segment<2>> {
    plan.segments
        .iter()
        .map(|s| Segment::new(s.duration, to_vector(&s.controls)))
        .collect()
}

/// The largest distance of `states` (the plan integrated, one per segment) from the
/// planned waypoints, by `distance`.
fn waypoint_gap<S>(planned: &[S], reached: &[S], distance: impl Fn(&S, &S) -> f64) -> f64 {
    planned
        .iter()
        .zip(reached)
        .map(|(a, b)| distance(a, b))
        .fold(0.0, f64::max)
}

/// The state after each segment, by DOP853 (1e-13, projection) one segment at a time.
fn integrate_each<D, const N: usize>(
    system: &D,
    z0: &SVector<f64, N>,
    segments: &[Segment<2>],
) -> Result<Vec<SVector<f64, N>>>
where
    D: chaplygin_systems::ControlAffine<N, 2> + chaplygin_systems::ConfigurationManifold<N>,
{
    let mut z = *z0;
    segments
        .iter()
        .map(|s| {
            z = simulate(system, &z, &[*s], &default_integrator(), None)
                .map_err(|e| anyhow!("integration: {e}"))?
                .final_state;
            Ok(z)
        })
        .collect()
}

fn parts<S, C, KS, KC>(
    plan: &DynamicPlan<S, C, KS, KC>,
    controls: impl Fn(&C) -> String,
) -> Vec<[String; 5]> {
    plan.plan
        .segments
        .iter()
        .zip(&plan.phases)
        .map(|(s, from)| {
            [
                s.step.to_string(),
                from.phase.as_str().to_owned(),
                s.label.to_owned(),
                f4(s.duration),
                controls(&s.controls),
            ]
        })
        .collect()
}

/// How many kinematic segments were scaled to a triangle (no coast) and to a trapezoid.
fn shapes<S, C, KS, KC>(plan: &DynamicPlan<S, C, KS, KC>) -> (usize, usize) {
    let moving = plan
        .phases
        .iter()
        .filter(|p| p.phase == Phase::Decelerate)
        .count();
    let coasting = plan
        .phases
        .iter()
        .filter(|p| p.phase == Phase::Coast)
        .count();
    (moving - coasting, coasting)
}

fn knife_rest_to_rest() -> Result<Worked> {
    let [e, ..] = worked::knife_edge()?;
    let kinematic = plan_knife_edge(
        &e.surface,
        &e.start,
        &e.goal,
        &e.timing,
        &e.options.with_verify(VerifyMode::None),
    )?;
    let plan = dynamic::knife_edge(&e.surface, kinematic.clone(), MAX_ACCEL, VerifyMode::Auto)?;
    let dop = dynamic::knife_edge(
        &e.surface,
        kinematic,
        MAX_ACCEL,
        VerifyMode::Integrate(default_integrator()),
    )?;
    let (exact, dop) = match (&plan.plan.verification, &dop.plan.verification) {
        (Some(a), Some(b)) => (a.error, b.error),
        _ => return Err(anyhow!("3.4.2 rest to rest: no verification")),
    };
    let AnySurface::Plane(plane) = &e.surface else {
        return Err(anyhow!("3.4.2 is on the plane"));
    };
    let system = KnifeEdgeDynamic::new(plane.clone());
    let segs = schedule(&plan.plan, |c| c.to_vector());
    let z0 = plan.plan.start.to_vector();
    let samples = simulate_exact(&system, &z0, &segs, Some(SAMPLE_DT))
        .map_err(|err| anyhow!("3.4.2 rest to rest: {err}"))?
        .samples;
    let reached = integrate_each(&system, &z0, &segs)?;
    let gap = waypoint_gap(
        &plan
            .plan
            .waypoints
            .iter()
            .map(|w| w.to_vector())
            .collect::<Vec<_>>(),
        &reached,
        |a, b| (a - b).amax(),
    );
    let kinematic_path = kinematic_path(plane, &plan)?;
    let run = RunPlot {
        surface: &e.surface,
        samples: Samples::KnifeEdgeDynamic(&samples),
        segments: &segs,
        goal: Some(arr(&plan.plan.goal.x)),
    };
    let mut path = run.path("Knife-edge path, rest to rest (the kinematic path under it)");
    path.reference = kinematic_path;
    let (triangles, trapezoids) = shapes(&plan);
    let text = vec![
        format!(
            "Example 3.4.2's plan (3 steps of T = 2: turn by ω = {}, travel at V = {}, turn by ω = {}) \
             executed by the knife edge with dynamic extension, state (x, γ, V, ω), controls the \
             accelerations (a, α) = (V′, ω′) with |a|, |α| ≤ {MAX_ACCEL}: each step accelerates, \
             coasts at the kinematic rate and decelerates ({trapezoids} trapezoids, {triangles} \
             triangles), from rest to rest, along the same path (docs/planners.md, \"Dynamic \
             extensions, rest to rest\"). Duration {} (kinematic {}).",
            f4(plan.kinematic.segments[0].controls.turn_rate),
            f4(plan.kinematic.segments[1].controls.speed),
            f4(plan.kinematic.segments[2].controls.turn_rate),
            f4(plan.plan.duration()),
            f4(plan.kinematic.duration()),
        ),
        format!(
            "Terminal error {} (exact flow), DOP853 {}; at rest to {} (exact flow: the rates return \
             to exactly 0). The accelerations integrated by DOP853 segment by segment meet every \
             planned waypoint to {}.",
            bound(exact.max()),
            bound(dop.max()),
            bound(exact.rest.unwrap_or(f64::NAN)),
            bound(gap)
        ),
    ];
    let stem = |what: &str| format!("ex-3-4-2-rest-{what}");
    let figures = vec![
        time_figure(
            &stem("controls"),
            None,
            "Example 3.4.2 rest to rest: the accelerations (a, α) and the rates (V, ω) they drive.",
            run.controls(&[]),
        ),
        time_figure(
            &stem("state"),
            None,
            "Example 3.4.2 rest to rest: position x and heading γ.",
            vec![run.position("Position x"), run.gamma("Heading γ")],
        ),
        path_figure(
            &stem("path"),
            None,
            "Example 3.4.2 rest to rest: the path in the plane, on the kinematic plan's.",
            path,
        ),
    ];
    Ok(Worked {
        id: "3-4-2-rest",
        title: "Knife edge with dynamic extension on the plane (Example 3.4.2 rest to rest)",
        text,
        segments: parts(&plan, |c| {
            format!("a = {}, α = {}", f4(c.accel), f4(c.turn_accel))
        }),
        figures,
    })
}

/// The kinematic plan's path on `plane`, by its closed-form flow at the figures'
/// sampling interval.
fn kinematic_path(
    plane: &chaplygin_geometry::Plane,
    plan: &dynamic::KnifeEdgeDynamicPlan,
) -> Result<Vec<[f64; 3]>> {
    let system = chaplygin_systems::KnifeEdge::new(plane.clone());
    let segs = schedule(&plan.kinematic, |c| c.to_vector());
    let run = simulate_exact(
        &system,
        &plan.kinematic.start.to_vector(),
        &segs,
        Some(SAMPLE_DT),
    )
    .map_err(|e| anyhow!("kinematic 3.4.2: {e}"))?;
    Ok(run
        .samples
        .iter()
        .map(|s| [s.state[0], s.state[1], s.state[2]])
        .collect())
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn ball_rest_to_rest() -> Result<Worked> {
    let [_, e] = worked::rolling_sphere()?;
    let r_s = e.radius.ok_or_else(|| anyhow!("5.4.2: no ball radius"))?;
    let kinematic = plan_rolling_sphere(
        &e.surface,
        r_s,
        &e.start,
        &e.goal,
        &e.timing,
        &e.options.with_verify(VerifyMode::None),
    )?;
    let plan = dynamic::rolling_sphere(
        &e.surface,
        r_s,
        kinematic.clone(),
        MAX_ACCEL,
        VerifyMode::Auto,
    )?;
    let dop = dynamic::rolling_sphere(
        &e.surface,
        r_s,
        kinematic,
        MAX_ACCEL,
        VerifyMode::Integrate(default_integrator()),
    )?;
    let (exact, dop) = match (&plan.plan.verification, &dop.plan.verification) {
        (Some(a), Some(b)) => (a.error, b.error),
        _ => return Err(anyhow!("5.4.2 rest to rest: no verification")),
    };
    let AnySurface::Sphere(sphere) = &e.surface else {
        return Err(anyhow!("5.4.2 is on the sphere"));
    };
    let system = RollingSphereDynamic::new(sphere.clone(), r_s)?;
    let segs = schedule(&plan.plan, |c| c.to_vector());
    let z0 = plan.plan.start.to_vector();
    let samples = simulate_exact(&system, &z0, &segs, Some(SAMPLE_DT))
        .map_err(|err| anyhow!("5.4.2 rest to rest: {err}"))?
        .samples;
    let reached = integrate_each(&system, &z0, &segs)?;
    let gap = waypoint_gap(
        &plan
            .plan
            .waypoints
            .iter()
            .map(|w| w.to_vector())
            .collect::<Vec<_>>(),
        &reached,
        |a, b| (a - b).amax(),
    );
    let run = RunPlot {
        surface: &e.surface,
        samples: Samples::RollingSphereDynamic(&samples),
        segments: &segs,
        goal: Some(arr(&plan.plan.goal.x)),
    };
    // Body axes where the ball is at rest: the start and the kinematic waypoints.
    let mut path = run.path("Path of the contact point, rest to rest, body axes at rest");
    let at_rest: Vec<Vector3<f64>> = std::iter::once(plan.plan.start.x)
        .chain(plan.kinematic.waypoints.iter().map(|w| w.x))
        .collect();
    path.body_axes.retain(|b| {
        at_rest
            .iter()
            .any(|x| (Vector3::from(b.at) - x).norm() <= 1e-9 * x.norm().max(1.0))
    });
    let (triangles, trapezoids) = shapes(&plan);
    let nulls = plan
        .phases
        .iter()
        .filter(|p| p.phase == Phase::Rest)
        .count();
    let text = vec![
        format!(
            "Example 5.4.2's plan ({} rolls on the sphere R_s = 10, r_s = 2, T = 2{}) executed by the \
             rolling sphere with dynamic extension, state (x, R, γ, σ, ω₁, ω₂), controls the angular \
             accelerations (α₁, α₂) = (ω₁′, ω₂′) with |α₁|, |α₂| ≤ {MAX_ACCEL}: {trapezoids} \
             trapezoids, {triangles} triangles, {nulls} null step(s) at rest. Duration {} \
             (kinematic {}).",
            plan.kinematic.segments.len(),
            match plan.kinematic.info.slip_turns {
                Some(l) => format!(", slip l = {l}"),
                None => String::new(),
            },
            f4(plan.plan.duration()),
            f4(plan.kinematic.duration()),
        ),
        format!(
            "Terminal error {} (exact flow), DOP853 {}; at rest to {}. The accelerations integrated \
             by DOP853 segment by segment meet every planned waypoint to {}.",
            bound(exact.max()),
            bound(dop.max()),
            bound(exact.rest.unwrap_or(f64::NAN)),
            bound(gap)
        ),
    ];
    let stem = |what: &str| format!("ex-5-4-2-rest-{what}");
    let figures = vec![
        time_figure(
            &stem("controls"),
            None,
            "Example 5.4.2 rest to rest: the accelerations (α₁, α₂) and the rates (ω₁, ω₂).",
            run.controls(&[]),
        ),
        time_figure(
            &stem("position"),
            None,
            "Example 5.4.2 rest to rest: position x.",
            vec![run.position("Position x")],
        ),
        path_figure(
            &stem("path"),
            None,
            "Example 5.4.2 rest to rest: the path of the contact point, body axes where the ball is at rest.",
            path,
        ),
    ];
    Ok(Worked {
        id: "5-4-2-rest",
        title: "Rolling sphere with dynamic extension on the sphere (Example 5.4.2 rest to rest)",
        text,
        segments: parts(&plan, |c| {
            format!("α₁ = {}, α₂ = {}", f4(c.alpha.x), f4(c.alpha.y))
        }),
        figures,
    })
}

/// The bowl `|x| = 2` seen from inside (`phi = 4 - |x|^2`: the normal points inwards).
const BOWL: &str = "4 - x1^2 - x2^2 - x3^2";
/// Ball radius, mass, release angle from the bottom, initial contact speed, duration.
const BALL: (f64, f64, f64, f64, f64) = (0.5, 1.0, 0.6, 1.2, 20.0);

fn ball_gravity() -> Result<Worked> {
    let (r, m, angle, speed, duration) = BALL;
    let bowl = FormulaSurface::new(BOWL)?;
    let gravity = Vector3::from(DEFAULT_GRAVITY);
    let ball = BallGravity::new(bowl.clone(), r, m, gravity)?;
    let x0 = Vector3::new(2.0 * angle.sin(), 0.0, -2.0 * angle.cos());
    let q0 = ball
        .state(x0, Matrix3::identity(), &Vector3::new(0.0, speed, 0.0), 0.0)
        .to_vector();
    let config = IntegratorConfig::default();
    let run = simulate(
        &ball,
        &q0,
        &[Segment::new(duration, SVector::<f64, 3>::zeros())],
        &config,
        Some(SAMPLE_DT),
    )
    .map_err(|e| anyhow!("ball under gravity: {e}"))?;
    let e0 = ball.energy(&q0);
    let worst = run
        .samples
        .iter()
        .map(|s: &Sample<15>| ((ball.energy(&s.state) - e0) / e0.abs()).abs())
        .fold(0.0, f64::max);
    let surface = AnySurface::Formula(bowl.clone());
    let chart = |title: &str, y_label: &str, series: Vec<Series>| TimeChart {
        title: title.to_owned(),
        y_label: y_label.to_owned(),
        series,
        switch_times: Vec::new(),
    };
    let component = |k: usize, label: &str| Series {
        label: label.to_owned(),
        points: run.samples.iter().map(|s| (s.t, s.state[k])).collect(),
    };
    // The kinetic energy is the energy of the same ball without gravity (one formula).
    let free = BallGravity::new(bowl, r, m, Vector3::zeros())?;
    let energy_series = |label: &str, f: &dyn Fn(&SVector<f64, 15>) -> f64| Series {
        label: label.to_owned(),
        points: run.samples.iter().map(|s| (s.t, f(&s.state))).collect(),
    };
    let energy = chart(
        "Energy: kinetic T, potential V = E − T, total E",
        "energy",
        vec![
            energy_series("T", &|q| free.energy(q)),
            energy_series("V", &|q| ball.energy(q) - free.energy(q)),
            energy_series("E", &|q| ball.energy(q)),
        ],
    );
    let position = chart(
        "Contact point x",
        "position x",
        vec![component(0, "x₁"), component(1, "x₂"), component(2, "x₃")],
    );
    let path: Vec<[f64; 3]> = run
        .samples
        .iter()
        .map(|s| [s.state[0], s.state[1], s.state[2]])
        .collect();
    let end = path.last().copied().unwrap_or_default();
    let path_chart = chaplygin_plot::PathChart {
        title: "The contact point in the bowl".to_owned(),
        surface,
        start: arr(&x0),
        goal: end,
        goal_label: "end".to_owned(),
        path,
        reference: Vec::new(),
        switches: Vec::new(),
        body_axes: Vec::new(),
    };
    let text = vec![
        format!(
            "The homogeneous ball (r = {r}, m = {m}, I = 2/5 m r²) rolling without slipping under \
             gravity g = (0, 0, −9.81) inside the bowl |x| = 2 (the surface φ = {BOWL}, whose \
             normal points inwards), released {angle} rad from the bottom with the contact \
             velocity (0, {speed}, 0) and no spin, for T = {duration} without torques (DOP853 at \
             rtol = atol = 1e-12 with projection, {} steps). The energy m|ċ|²/2 + I|Ω|²/2 − m g·c \
             (c = x + r n) is conserved: the largest relative error over the run is {}.",
            run.steps,
            bound(worst)
        ),
        "Small oscillations have the period 2π √((1 + 2/5)(R − r)/g) of the linearisation \
         (derived in docs/systems.md, checked by `crates/integrator/tests/ball_gravity.rs`); at \
         this amplitude the contact point precesses around the bottom."
            .to_owned(),
    ];
    let figures = vec![
        FigureSpec {
            stem: "ex-ball-gravity-energy".to_owned(),
            number: None,
            caption: "The ball under gravity in a bowl: kinetic, potential and total energy, and the contact point, against time.".to_owned(),
            figure: chaplygin_plot::Figure::column(
                vec![Panel::Time(energy), Panel::Time(position)],
                (760, 320),
            ),
        },
        path_figure(
            "ex-ball-gravity-path",
            None,
            "The ball under gravity in a bowl: the path of the contact point.",
            path_chart,
        ),
    ];
    Ok(Worked {
        id: "ball-gravity",
        title: "The ball rolling under gravity in a bowl",
        text,
        segments: Vec::new(),
        figures,
    })
}

/// Every example beyond the dissertation.
pub(crate) fn all() -> Result<Vec<Worked>> {
    Ok(vec![
        knife_rest_to_rest()?,
        ball_rest_to_rest()?,
        ball_gravity()?,
    ])
}

/// The markdown section of `docs/examples.md` for `worked`.
pub(crate) fn markdown(worked: &[Worked]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## Beyond the dissertation: dynamics\n\nThe thesis names the dynamic extensions of the \
         knife edge (3.8) and the rolling sphere (5.5) as future work; here two of its examples \
         are executed rest to rest by them (the kinematic plan time-scaled by \
         `chaplygin_planners::dynamic`), and the ball is driven by gravity instead of by its \
         velocities.\n"
    );
    for w in worked {
        let _ = writeln!(s, "<a id=\"example-{}\"></a>\n\n### {}\n", w.id, w.title);
        for p in &w.text {
            let _ = writeln!(s, "{p}\n");
        }
        if !w.segments.is_empty() {
            let _ = writeln!(s, "| step | part | thesis step | duration | controls |");
            let _ = writeln!(s, "|---|---|---|---|---|");
            for [step, part, label, duration, controls] in &w.segments {
                let _ = writeln!(
                    s,
                    "| {step} | {part} | {} | {duration} | {controls} |",
                    label.replace('|', "\\|")
                );
            }
            let _ = writeln!(s);
        }
        for f in &w.figures {
            let _ = writeln!(
                s,
                "![{}](figures/{}.svg)\n\n*{}*\n",
                f.caption, f.stem, f.caption
            );
        }
    }
    s
}
