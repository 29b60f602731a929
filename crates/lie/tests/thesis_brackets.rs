//! The brackets the dissertation prints (3.4, 3.5, 4.4.1, 4.5.1), the Section 2.9
//! examples and identities, and the rank / Sussmann claims of Sections 3.3-3.7, 4.3-4.5
//! and Chapter 5, checked at seeded random points of Q.

// Helpers shared by the tests abort on failure like the tests themselves.
#![allow(
    clippy::indexing_slicing,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::print_stdout
)]

use chaplygin_expr::Expr;
use chaplygin_expr::parse::parse;
use chaplygin_geometry::Real;
use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::basis::bracket_from_text;
use chaplygin_lie::builtin::{BuiltinRequest, SurfaceSpec, build, sample_rng, sample_seed};
use chaplygin_lie::field::{SymbolicSystem, bracket, format_field, format_field_normal};
use chaplygin_lie::rank::RankOptions;
use chaplygin_lie::sussmann::{Verdict, sussmann};
use nalgebra::Vector3;
use num_traits::Zero;
use rand::Rng;

fn request(system: &str, surface: SurfaceSpec) -> BuiltinRequest {
    BuiltinRequest {
        system: system.parse().expect("a built-in system"),
        surface,
        disk_radius: Some(0.5),
        ball_radius: Some(0.5),
        depth: None,
    }
}

fn samples(req: &BuiltinRequest, count: u64) -> (SymbolicSystem, Vec<Vec<f64>>) {
    let built = build(req).expect("built-in system builds");
    let pts = (0..count)
        .filter_map(|i| built.sampler.sample(sample_seed(42, i)))
        .collect::<Vec<_>>();
    assert_eq!(pts.len() as u64, count, "every sample projects onto Q");
    (built.symbolic, pts)
}

fn eval_at(sys: &SymbolicSystem, v: &[Expr], q: &[f64]) -> Vec<f64> {
    v.iter()
        .map(|e| {
            e.eval(&|n| sys.state.iter().position(|s| s == n).map(|i| q[i]))
                .expect("all symbols are states")
        })
        .collect()
}

fn v3(q: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(q[at], q[at + 1], q[at + 2])
}

fn assert_close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        // Exact brackets vs. the printed closed form, evaluated at points of Q that
        // satisfy the constraints to ~1e-15: rounding only.
        assert!((x - y).abs() < 1e-12, "{what}: {a:?} vs {b:?}");
    }
}

#[test]
fn section_2_9_examples() {
    let vars: Vec<String> = ["x", "y"].iter().map(|s| s.to_string()).collect();
    let p = |t: &str| parse(t).expect("parses");
    let b = bracket(&[p("1"), p("0")], &[p("0"), p("x")], &vars);
    assert_eq!(format_field(&b), "(0, 1)");
    // [b, Ax] = A b for constant b and linear Ax.
    let vars3: Vec<String> = ["x1", "x2", "x3"].iter().map(|s| s.to_string()).collect();
    let ax = [p("2*x1 - x3"), p("x2 + 3*x3"), p("-x1 + 5*x2")];
    let bv = [p("1"), p("-2"), p("4")];
    let ab = bracket(&bv, &ax, &vars3);
    assert_eq!(format_field(&ab), "(-2, 10, -11)");
}

#[test]
fn antisymmetry_and_jacobi_on_random_fields() {
    let vars: Vec<String> = ["x", "y", "z"].iter().map(|s| s.to_string()).collect();
    let p = |t: &str| parse(t).expect("parses");
    let f = [p("sin(y)*z"), p("x^2 - z"), p("exp(x*y)")];
    let g = [p("y*z"), p("cos(x)"), p("x + y^3")];
    let h = [p("1 + z^2"), p("x*y*z"), p("atan2(y, 1 + x^2)")];
    let fg = bracket(&f, &g, &vars);
    let gf = bracket(&g, &f, &vars);
    let jac: Vec<Expr> = {
        let a = bracket(&f, &bracket(&g, &h, &vars), &vars);
        let b = bracket(&g, &bracket(&h, &f, &vars), &vars);
        let c = bracket(&h, &bracket(&f, &g, &vars), &vars);
        (0..3)
            .map(|i| a[i].clone() + b[i].clone() + c[i].clone())
            .collect()
    };
    let mut rng = sample_rng(sample_seed(1, 0));
    for _ in 0..20 {
        let q = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        let at = |n: &str| vars.iter().position(|v| v == n).map(|i| q[i]);
        for i in 0..3 {
            let (a, b) = (
                fg[i].eval(&at).unwrap_or(f64::NAN),
                gf[i].eval(&at).unwrap_or(f64::NAN),
            );
            // Same terms with opposite signs: rounding only.
            assert!((a + b).abs() < 1e-12, "[f,g] = -[g,f]: {a} vs {b}");
            let j = jac[i].eval(&at).unwrap_or(f64::NAN);
            // Sum of third derivatives of size ~10 that cancels exactly: rounding only.
            assert!(j.abs() < 1e-10, "Jacobi identity: {j}");
        }
    }
}

#[test]
fn knife_edge_plane_bracket_3_4() {
    let (sys, pts) = samples(&request("knife_edge", SurfaceSpec::plane()), 50);
    let b = bracket_from_text(&sys, "[g1,g2]").expect("bracket");
    // (3.4): [g1, g2] = (-S(e3) gamma, 0), printed simplified.
    assert_eq!(format_field(&b.field), "(heading2, -heading1, 0, 0, 0, 0)");
    for q in &pts {
        let gamma = v3(q, 3);
        let expected = -Vector3::z().cross(&gamma);
        let mut e = expected.as_slice().to_vec();
        e.extend([0.0; 3]);
        assert_close(&eval_at(&sys, &b.field, q), &e, "3.4");
    }
}

#[test]
fn knife_edge_sphere_bracket_3_5() {
    let radius = 2.0;
    let (sys, pts) = samples(&request("knife_edge", SurfaceSpec::sphere(radius)), 50);
    let b = bracket_from_text(&sys, "[g1,g2]").expect("bracket");
    println!("3.5 [g1,g2] = {}", format_field_normal(&b.field));
    // In normal form: (1/R)(-S(x) gamma, 0) exactly (the gamma part cancels symbolically).
    assert_eq!(
        format_field_normal(&b.field),
        "(0.5*(heading2*x3 - heading3*x2), -0.5*(heading1*x3 - heading3*x1), 0.5*(heading1*x2 - heading2*x1), 0, 0, 0)"
    );
    for q in &pts {
        let (x, gamma) = (v3(q, 0), v3(q, 3));
        let expected = -x.cross(&gamma) / radius;
        let mut e = expected.as_slice().to_vec();
        e.extend([0.0; 3]);
        assert_close(&eval_at(&sys, &b.field, q), &e, "3.5");
    }
}

fn disk_brackets(surface: SurfaceSpec, big_r: Option<f64>) {
    let r = 0.5;
    let (sys, pts) = samples(&request("rolling_disk", surface), 50);
    let g1f = bracket_from_text(&sys, "[g1,f]").expect("bracket");
    let g2f = bracket_from_text(&sys, "[g2,f]").expect("bracket");
    let deep = bracket_from_text(&sys, "[g2,[f,[g1,f]]]").expect("bracket");
    for b in [&g1f, &g2f, &deep] {
        println!("{} = {}", b.label, format_field_normal(&b.field));
    }
    for q in &pts {
        let (x, gamma) = (v3(q, 0), v3(q, 3));
        // n and S(n): e3 on the plane, x/R on the sphere.
        let n = big_r.map_or(Vector3::z(), |rr| x / rr);
        let mut e1 = (gamma * r).as_slice().to_vec();
        e1.extend(
            big_r
                .map_or(Vector3::zeros(), |rr| -x * r / (rr * rr))
                .as_slice(),
        );
        e1.extend([0.0, 0.0]);
        assert_close(&eval_at(&sys, &g1f.field, q), &e1, "[g1,f]");
        // (0, S(n) gamma, 0, 0): four blocks (the thesis prints a fifth, stray 0).
        let mut e2 = vec![0.0; 3];
        e2.extend(n.cross(&gamma).as_slice());
        e2.extend([0.0, 0.0]);
        assert_close(&eval_at(&sys, &g2f.field, q), &e2, "[g2,f]");
        let mut e3 = (n.cross(&gamma) * r).as_slice().to_vec();
        e3.extend([0.0; 5]);
        assert_close(&eval_at(&sys, &deep.field, q), &e3, "[g2,[f,[g1,f]]]");
    }
}

#[test]
fn rolling_disk_plane_brackets_4_4_1() {
    disk_brackets(SurfaceSpec::plane(), None);
}

#[test]
fn rolling_disk_sphere_brackets_4_5_1() {
    disk_brackets(SurfaceSpec::sphere(2.0), Some(2.0));
}

#[test]
fn disk_plane_printed_forms() {
    let built = build(&request("rolling_disk", SurfaceSpec::plane())).expect("builds");
    let sys = &built.symbolic;
    let text = |t: &str| format_field(&bracket_from_text(sys, t).expect("bracket").field);
    assert_eq!(
        text("[g1,f]"),
        "(0.5*heading1, 0.5*heading2, 0.5*heading3, 0, 0, 0, 0, 0)"
    );
    assert_eq!(text("[g2,f]"), "(0, 0, 0, -heading2, heading1, 0, 0, 0)");
    assert_eq!(
        text("[g2,[f,[g1,f]]]"),
        "(-0.5*heading2, 0.5*heading1, 0, 0, 0, 0, 0, 0)"
    );
}

#[test]
fn thesis_rank_claims_at_seeded_samples() {
    let opts = RankOptions::default();
    let cases: Vec<(&str, SurfaceSpec, usize)> = vec![
        ("knife_edge", SurfaceSpec::plane(), 3),
        ("knife_edge", SurfaceSpec::sphere(1.0), 3),
        ("knife_edge", SurfaceSpec::Hyperboloid { waist: 1.0 }, 3),
        (
            "knife_edge",
            SurfaceSpec::Torus {
                major_radius: 2.0,
                minor_radius: 1.0,
            },
            3,
        ),
        (
            "knife_edge_sigma",
            SurfaceSpec::Ellipsoid {
                semi_axes: [2.0, 1.0, 0.5],
            },
            3,
        ),
        ("rolling_disk", SurfaceSpec::plane(), 5),
        ("rolling_disk", SurfaceSpec::sphere(1.0), 5),
        (
            "rolling_disk",
            SurfaceSpec::Torus {
                major_radius: 2.0,
                minor_radius: 1.0,
            },
            5,
        ),
        ("rolling_sphere", SurfaceSpec::plane(), 5),
        ("rolling_sphere", SurfaceSpec::sphere(1.0), 5),
    ];
    for (system, surface, dim) in cases {
        let req = request(system, surface);
        let built = build(&req).expect("builds");
        let (sys, pts) = samples(&req, 30);
        let a = Analysis::lyndon(&sys, built.depth).expect("compiles");
        for q in &pts {
            let r = a.rank_at(q, &opts).expect("rank");
            assert_eq!(r.summary.tangent_dimension, dim, "{}", sys.name);
            assert_eq!(
                r.summary.rank, dim,
                "{} at {q:?}: {:?}",
                sys.name, r.singular_values
            );
            // Fields of a system on Q are tangent to Q: normal parts at rounding level.
            assert!(
                r.summary.normal_residual < 1e-12,
                "{}: {}",
                sys.name,
                r.summary.normal_residual
            );
        }
    }
}

#[test]
fn equal_balls_are_not_controllable() {
    // A ball rolling on a fixed ball of the same radius stays the mirror image of the
    // fixed ball in the common tangent plane, so its attitude is a function of the
    // contact point: the distribution is integrable, rank 2 at every sample and depth.
    let mut req = request("rolling_sphere", SurfaceSpec::sphere(1.0));
    req.ball_radius = Some(1.0);
    let (sys, pts) = samples(&req, 20);
    let a = Analysis::lyndon(&sys, 3).expect("compiles");
    for q in &pts {
        let r = a.rank_at(q, &RankOptions::default()).expect("rank");
        assert_eq!(r.summary.rank, 2, "{:?}", r.singular_values);
    }
}

#[test]
fn sussmann_holds_for_the_rolling_disk_at_rest() {
    for surface in [SurfaceSpec::plane(), SurfaceSpec::sphere(2.0)] {
        let (sys, pts) = samples(&request("rolling_disk", surface), 16);
        for q in pts {
            let mut q0 = q.clone();
            q0[6] = 0.0;
            q0[7] = 0.0;
            let r = sussmann(&sys, &q0, 3, &RankOptions::default()).expect("runs");
            assert_eq!(r.verdict, Verdict::Holds, "{}: {}", sys.name, r.explanation);
            assert_eq!(r.spanning_length, Some(4));
        }
    }
}

#[test]
fn sussmann_not_shown_for_x2_dot_x1_squared() {
    let p = |t: &str| parse(t).expect("parses");
    let s = SymbolicSystem {
        name: "x2' = x1^2".into(),
        state: vec!["x1".into(), "x2".into()],
        drift: Some(vec![p("0"), p("x1^2")]),
        controls: vec![vec![p("1"), p("0")]],
        constraints: vec![],
        dimension: 2,
        parameters: vec![],
    };
    for depth in 1..5 {
        let r = sussmann(&s, &[0.0, 0.0], depth, &RankOptions::default()).expect("runs");
        assert_eq!(r.verdict, Verdict::NotShown, "depth {depth}");
    }
    assert!(Expr::zero().is_zero() && Expr::from_f64(1.0).as_const() == Some(1.0));
}
