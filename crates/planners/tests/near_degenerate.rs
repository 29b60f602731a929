//! Near-degenerate and extreme inputs (issue 7): every thesis planner, each degenerate
//! class it has, offsets `0, 1e-6, 1e-9, 1e-12, 1e-15` from the class, and lengths
//! (positions, surface and disk / ball radii) scaled by `1e-3, 1, 1e3`. Each case must
//! reach its goal to a relative `1e-9` (position error over the problem's length scale;
//! angles and rest rates absolute); every one of these cases has a plan, so a typed error
//! is a failure too. The table of results is printed with `--nocapture` and recorded in
//! docs/reliability.md.
#![allow(clippy::unwrap_used, clippy::panic, clippy::print_stderr)]

use chaplygin_geometry::{AnySurface, Hyperboloid, Plane, Sphere, Surface, Torus, so3};
use chaplygin_planners::{
    PlanError, PlanOptions, TerminalError, Timing, plan_knife_edge, plan_rolling_disk,
    plan_rolling_sphere,
};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, RollingSphereState, default_frame};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// The bar: the goal to a relative 1e-9.
const TOL: f64 = 1e-9;
const OFFSETS: [f64; 5] = [0.0, 1e-6, 1e-9, 1e-12, 1e-15];
const SCALES: [f64; 3] = [1e-3, 1.0, 1e3];

/// The outcome of one case.
enum Outcome {
    Reached(f64),
    Refused(String),
}

/// Worst relative error, cases reached, typed errors by kind.
type Row = (f64, usize, BTreeMap<String, usize>);

#[derive(Default)]
struct Table {
    /// (planner, class) -> (worst relative error, cases reached, typed errors by kind)
    rows: BTreeMap<(String, String), Row>,
    failures: Vec<String>,
}

impl Table {
    fn record(&mut self, planner: &str, class: &str, case: String, outcome: Outcome) {
        let row = self
            .rows
            .entry((planner.to_owned(), class.to_owned()))
            .or_default();
        match outcome {
            Outcome::Reached(e) => {
                row.0 = row.0.max(e);
                row.1 += 1;
                if e.is_nan() || e > TOL {
                    self.failures
                        .push(format!("{planner} / {class}: {case}: relative error {e:e}"));
                }
            }
            Outcome::Refused(kind) => {
                // Every case here has a plan: since the on-Q check became relative to
                // the scale (planners-1), none is refused, and one that is would be a
                // regression.
                self.failures
                    .push(format!("{planner} / {class}: {case}: refused with {kind}"));
                *row.2.entry(kind).or_default() += 1;
            }
        }
    }

    fn print_and_check(&self) {
        eprintln!("| planner | class | reached | worst relative error | typed errors |");
        eprintln!("|---|---|---|---|---|");
        for ((p, c), (worst, n, errors)) in &self.rows {
            let errs: Vec<String> = errors.iter().map(|(k, n)| format!("{k} x{n}")).collect();
            eprintln!(
                "| {p} | {c} | {n} | {worst:.1e} | {} |",
                if errs.is_empty() {
                    "-".to_owned()
                } else {
                    errs.join(", ")
                }
            );
        }
        assert!(
            self.failures.is_empty(),
            "{} cases miss the goal:\n{}",
            self.failures.len(),
            self.failures.join("\n")
        );
    }
}

/// The kind of a typed error (its variant name), for the table.
fn kind(e: &PlanError) -> String {
    let d = format!("{e:?}");
    d.split([' ', '(', '{']).next().unwrap_or("?").to_owned()
}

fn relative(err: &TerminalError, length: f64, rate_scale: f64) -> f64 {
    let angles = [err.heading, err.attitude]
        .into_iter()
        .flatten()
        .fold(0.0, f64::max);
    let rest = err.rest.unwrap_or(0.0) / rate_scale;
    (err.position / length).max(angles).max(rest)
}

fn outcome<P>(
    r: Result<P, PlanError>,
    get: impl Fn(&P) -> TerminalError,
    length: f64,
    rate_scale: f64,
) -> Outcome {
    match r {
        Ok(p) => Outcome::Reached(relative(&get(&p), length, rate_scale)),
        Err(e) => Outcome::Refused(kind(&e)),
    }
}

fn tangent(n: &Vector3<f64>, h: f64) -> Vector3<f64> {
    let (e1, e2) = default_frame(n);
    e1 * h.cos() + e2 * h.sin()
}

/// A surface at scale `s` with its length scale and a point map from two parameters.
struct Case {
    surface: AnySurface,
    length: f64,
}

impl Case {
    fn plane(s: f64) -> Self {
        let n = Vector3::new(0.3, -0.4, 0.866_025_403_784_438_6).normalize();
        let p = Vector3::new(1.0, -2.0, 0.5) * s;
        Self {
            surface: AnySurface::Plane(Plane::new(p, n).unwrap()),
            length: 4.0 * s,
        }
    }
    fn sphere(s: f64) -> Self {
        Self {
            surface: AnySurface::Sphere(
                Sphere::new(Vector3::new(0.5, -1.0, 2.0) * s, 2.0 * s).unwrap(),
            ),
            length: 4.5 * s,
        }
    }
    fn hyperboloid(s: f64) -> Self {
        Self {
            surface: AnySurface::Hyperboloid(Hyperboloid::new(1.5 * s).unwrap()),
            length: 6.0 * s,
        }
    }
    fn torus(s: f64) -> Self {
        Self {
            surface: AnySurface::Torus(Torus::new(5.0 * s, 2.0 * s).unwrap()),
            length: 7.0 * s,
        }
    }
    /// Plane: coordinates `(a, b)` times the length in the plane's default frame;
    /// sphere: longitude, latitude; hyperboloid / torus: `(u, v)`.
    fn point(&self, a: f64, b: f64) -> Vector3<f64> {
        match &self.surface {
            AnySurface::Plane(m) => {
                let (e1, e2) = default_frame(m.unit_normal());
                m.point() + (e1 * a + e2 * b) * self.length
            }
            AnySurface::Sphere(m) => {
                m.center()
                    + Vector3::new(b.cos() * a.cos(), b.cos() * a.sin(), b.sin()) * m.radius()
            }
            AnySurface::Hyperboloid(m) => {
                Vector3::new(a.cos() - b * a.sin(), a.sin() + b * a.cos(), b) * m.waist()
            }
            AnySurface::Torus(m) => {
                let (big, r) = (m.major_radius(), m.minor_radius());
                Vector3::new(
                    (big + r * b.cos()) * a.cos(),
                    (big + r * b.cos()) * a.sin(),
                    r * b.sin(),
                )
            }
            _ => unreachable!(),
        }
    }
    fn normal(&self, x: &Vector3<f64>) -> Vector3<f64> {
        match &self.surface {
            AnySurface::Plane(m) => m.normal(x),
            AnySurface::Sphere(m) => m.normal(x),
            AnySurface::Hyperboloid(m) => m.normal(x),
            AnySurface::Torus(m) => m.normal(x),
            _ => unreachable!(),
        }
    }
}

/// Start and goal parameters `(a0, b0, h0), (af, bf, hf)` of a class at offset `d`.
type Ends = ((f64, f64, f64), (f64, f64, f64));

fn knife_classes(surface: &str, d: f64) -> Vec<(&'static str, Ends)> {
    let generic = ((0.3, -0.2, 0.4), (1.1, 0.5, -2.0));
    match surface {
        "plane" => vec![
            ("generic", generic),
            ("same point", ((0.3, -0.2, 0.4), (0.3 + d, -0.2, -2.0))),
            ("aligned heading", ((0.3, -0.2, 0.4), (1.1, 0.5, 0.4 + d))),
            (
                "same point and heading",
                ((0.3, -0.2, 0.4), (0.3 + d, -0.2 + d, 0.4 + d)),
            ),
        ],
        "sphere" => vec![
            ("generic", generic),
            ("same point", ((0.3, -0.2, 0.4), (0.3 + d, -0.2, -2.0))),
            (
                "antipodal",
                ((0.3, -0.2, 0.4), (0.3 + PI + d, 0.2 + d, -2.0)),
            ),
            (
                "aligned heading",
                ((0.3, -0.2, 0.4), (0.3 + d, -0.2, 0.4 + d)),
            ),
        ],
        "hyperboloid" => vec![
            ("generic", ((0.3, -1.2, 0.4), (2.1, 0.8, -2.0))),
            (
                "start and goal on the waist",
                ((0.3, d, 0.4), (2.1, -d, -2.0)),
            ),
            ("same waist point", ((0.3, -1.2, 0.4), (0.3 + d, 0.8, -2.0))),
            ("same point", ((0.3, -1.2, 0.4), (0.3 + d, -1.2 + d, -2.0))),
        ],
        _ => vec![
            ("generic", ((0.3, 1.2, 0.4), (2.1, -0.8, -2.0))),
            ("outer equator", ((0.3, d, 0.4), (2.1, -d, -2.0))),
            ("inner equator", ((0.3, PI - d, 0.4), (2.1, -PI + d, -2.0))),
            ("same u", ((0.3, 1.2, 0.4), (0.3 + d, -0.8, -2.0))),
            (
                "u differs by pi",
                ((0.3, 1.2, 0.4), (0.3 + PI + d, -0.8, -2.0)),
            ),
            ("same point", ((0.3, 1.2, 0.4), (0.3 + d, 1.2 - d, -2.0))),
        ],
    }
}

fn case_for(surface: &str, s: f64) -> Case {
    match surface {
        "plane" => Case::plane(s),
        "sphere" => Case::sphere(s),
        "hyperboloid" => Case::hyperboloid(s),
        _ => Case::torus(s),
    }
}

#[test]
fn knife_edge_near_degenerate_and_scaled() {
    let mut table = Table::default();
    for surface in ["plane", "sphere", "hyperboloid", "torus"] {
        for s in SCALES {
            let c = case_for(surface, s);
            for d in OFFSETS {
                for (class, ((a0, b0, h0), (af, bf, hf))) in knife_classes(surface, d) {
                    let (x0, xf) = (c.point(a0, b0), c.point(af, bf));
                    let start = KnifeEdgeState {
                        x: x0,
                        heading: tangent(&c.normal(&x0), h0),
                    };
                    let goal = KnifeEdgeState {
                        x: xf,
                        heading: tangent(&c.normal(&xf), hf),
                    };
                    let r = plan_knife_edge(
                        &c.surface,
                        &start,
                        &goal,
                        &Timing::StepDuration(1.0),
                        &PlanOptions::default(),
                    );
                    let o = outcome(r, |p| p.verification.as_ref().unwrap().error, c.length, 1.0);
                    table.record(
                        &format!("knife edge, {surface}"),
                        class,
                        format!("scale {s:e}, offset {d:e}"),
                        o,
                    );
                }
            }
        }
    }
    table.print_and_check();
}

#[test]
fn rolling_disk_near_degenerate_and_scaled() {
    let mut table = Table::default();
    for surface in ["plane", "sphere"] {
        for s in SCALES {
            let c = case_for(surface, s);
            let r = 0.2 * s;
            for d in OFFSETS {
                for (class, ((a0, b0, h0), (af, bf, hf))) in knife_classes(surface, d) {
                    let (x0, xf) = (c.point(a0, b0), c.point(af, bf));
                    let at = |x: Vector3<f64>, h| RollingDiskState {
                        x,
                        heading: tangent(&c.normal(&x), h),
                        roll_rate: 0.0,
                        steer_rate: 0.0,
                    };
                    let res = plan_rolling_disk(
                        &c.surface,
                        r,
                        &at(x0, h0),
                        &at(xf, hf),
                        &Timing::StepDuration(1.0),
                        &PlanOptions::default(),
                    );
                    // rest rates relative to the roll rate of the longest roll, length / r
                    let o = outcome(
                        res,
                        |p| p.verification.as_ref().unwrap().error,
                        c.length,
                        c.length / r,
                    );
                    table.record(
                        &format!("rolling disk, {surface}"),
                        class,
                        format!("scale {s:e}, offset {d:e}"),
                        o,
                    );
                }
            }
        }
    }
    table.print_and_check();
}

/// The attitude with `b3` tilted from the normal `n` by `tilt` and turned about it by
/// `twist`: `[e1 e2 n] exp(tilt e1) exp(twist e3)`.
fn attitude_near_normal(n: &Vector3<f64>, tilt: f64, twist: f64) -> Matrix3<f64> {
    let (e1, e2) = default_frame(n);
    Matrix3::from_columns(&[e1, e2, *n])
        * so3::exp(&Vector3::new(tilt, 0.0, 0.0))
        * so3::exp(&Vector3::new(0.0, 0.0, twist))
}

/// A class name, start point and attitude, goal point and attitude.
type BallCase<'a> = (
    &'a str,
    Vector3<f64>,
    Matrix3<f64>,
    Vector3<f64>,
    Matrix3<f64>,
);

#[test]
fn rolling_sphere_near_degenerate_and_scaled() {
    let mut table = Table::default();
    for surface in ["plane", "sphere"] {
        for s in SCALES {
            // the ball on the sphere of radius 2 s: r_s = 0.3 s (R_s / r_s = 6.67)
            let mut c = case_for(surface, s);
            if surface == "sphere" {
                c.length = 4.5 * s;
            }
            let rs = 0.3 * s;
            for d in OFFSETS {
                let generic_r0 = so3::exp(&Vector3::new(0.3, -1.0, 0.5));
                let generic_rf = so3::exp(&Vector3::new(-1.2, 0.4, 2.0));
                let (p0, pf) = ((0.3, -0.2), (1.1, 0.5));
                let x0 = c.point(p0.0, p0.1);
                let n0 = c.normal(&x0);
                let near = c.point(p0.0 + d, p0.1);
                let nn = c.normal(&near);
                let far = c.point(pf.0, pf.1);
                let nf = c.normal(&far);
                let classes: Vec<BallCase<'_>> = vec![
                    ("generic", x0, generic_r0, far, generic_rf),
                    ("same point", x0, generic_r0, near, generic_rf),
                    (
                        "b3 on the normal (start)",
                        x0,
                        attitude_near_normal(&n0, d, 0.7),
                        far,
                        generic_rf,
                    ),
                    (
                        "b3 on the normal (goal)",
                        x0,
                        generic_r0,
                        far,
                        attitude_near_normal(&nf, d, 0.7),
                    ),
                    (
                        "b3 = -normal (goal)",
                        x0,
                        generic_r0,
                        far,
                        attitude_near_normal(&nf, PI - d, 0.7),
                    ),
                    (
                        "twist 0",
                        x0,
                        attitude_near_normal(&n0, 0.0, 0.7),
                        near,
                        attitude_near_normal(&nn, 0.0, 0.7 + d),
                    ),
                    (
                        "twist pi",
                        x0,
                        attitude_near_normal(&n0, 0.0, 0.7),
                        near,
                        attitude_near_normal(&nn, 0.0, 0.7 + PI + d),
                    ),
                    ("same state", x0, generic_r0, near, generic_r0),
                ];
                for (class, xs, rs0, xg, rg) in classes {
                    let st = |x: Vector3<f64>, r: Matrix3<f64>| match &c.surface {
                        AnySurface::Plane(m) => RollingSphereState::with_default_frame(m, x, r),
                        AnySurface::Sphere(m) => RollingSphereState::with_default_frame(m, x, r),
                        _ => unreachable!(),
                    };
                    let res = plan_rolling_sphere(
                        &c.surface,
                        rs,
                        &st(xs, rs0),
                        &st(xg, rg),
                        &Timing::StepDuration(1.0),
                        &PlanOptions::default(),
                    );
                    let o = outcome(
                        res,
                        |p| p.verification.as_ref().unwrap().error,
                        c.length,
                        1.0,
                    );
                    table.record(
                        &format!("rolling sphere, {surface}"),
                        class,
                        format!("scale {s:e}, offset {d:e}"),
                        o,
                    );
                }
            }
        }
    }
    table.print_and_check();
}

/// Surface parameters at the edge of validity are refused at construction, with the
/// parameter and the value (`GeometryError::InvalidParameter`).
#[test]
fn surfaces_at_the_edge_of_validity_are_refused() {
    use chaplygin_geometry::{Cylinder, Ellipsoid, GeometryError};
    let refused = |r: Result<(), GeometryError>, what: &str| match r {
        Err(GeometryError::InvalidParameter { .. }) => {}
        other => panic!("{what}: {other:?}"),
    };
    for (big, small) in [
        (1.0, 1.0),
        (1.0, 1.0 + f64::EPSILON),
        (2.0, 3.0),
        (1.0, 0.0),
        (1.0, -0.5),
        (0.0, 0.0),
        (-1.0, 0.5),
        (f64::NAN, 0.5),
        (f64::INFINITY, 1.0),
    ] {
        refused(
            Torus::new(big, small).map(|_| ()),
            &format!("torus R = {big}, r = {small}"),
        );
    }
    // r just below R is a valid ring torus
    assert!(Torus::new(1.0, 1.0 - f64::EPSILON).is_ok());
    for r in [0.0, -1.0, -0.0, f64::NAN, f64::INFINITY] {
        refused(
            Sphere::new(Vector3::zeros(), r).map(|_| ()),
            &format!("sphere {r}"),
        );
        refused(Hyperboloid::new(r).map(|_| ()), &format!("hyperboloid {r}"));
        refused(Cylinder::new(r).map(|_| ()), &format!("cylinder {r}"));
        refused(
            Ellipsoid::new([1.0, r, 2.0]).map(|_| ()),
            &format!("ellipsoid {r}"),
        );
    }
    // a plane needs a non-zero finite normal
    assert!(Plane::new(Vector3::zeros(), Vector3::zeros()).is_err());
    assert!(Plane::new(Vector3::zeros(), Vector3::new(f64::NAN, 0.0, 1.0)).is_err());
}
