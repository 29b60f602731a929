//! Newton projection onto M: convergence from offsets 1e-3..1 (in units of each
//! surface's smallest length) along random directions for every built-in, the typed
//! errors, and tangent projection.

#![allow(clippy::unwrap_used)] // checks in generic helpers outside #[test] fns

mod common;

use chaplygin_geometry::project::{ProjectionOptions, project_point, project_to_tangent};
use chaplygin_geometry::sample::{SampleSurface, sample_unit_vector};
use chaplygin_geometry::{Cylinder, GeometryError, Hyperboloid, Sphere, Surface, Torus};
use common::Scale;
use nalgebra::Vector3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;

const EPS: f64 = f64::EPSILON;

/// The tight stopping rule of `project_point`: the Newton step `|phi| / |grad phi|` at
/// the returned point is at most `relative_tolerance * max(|p|, length_scale)`;
/// re-evaluating it at the result checks exactly that rule (the built-ins never need
/// the looser rule for a stalled iteration).
fn converged<M: Surface>(surface: &M, p: &Vector3<f64>) -> bool {
    let o = ProjectionOptions::default();
    let step = surface.phi(p).abs() / surface.gradient(p).norm();
    step <= o.relative_tolerance * p.norm().max(surface.length_scale())
}

fn check_projection<M: SampleSurface + Scale>(name: &str, surface: &M) {
    let mut rng = StdRng::seed_from_u64(0x9E0_0001);
    let scale = surface.scale();
    let options = ProjectionOptions::default();
    for _ in 0..200 {
        let x0 = surface.sample_point(&mut rng);
        for offset in [1e-3, 1e-2, 1e-1, 0.5, 1.0] {
            let d = sample_unit_vector(&mut rng);
            let start = x0 + d * (offset * scale);
            let p = project_point(surface, &start, &options);
            assert!(
                p.is_ok(),
                "{name} {surface:?}: offset {offset} from {x0:?}: {p:?}"
            );
            let p = p.unwrap();
            assert!(
                converged(surface, &p),
                "{name}: not on M: phi = {:e}",
                surface.phi(&p)
            );
            // The brief's bound on points of M (|phi| is the step times |grad phi| <=
            // 2 * 10 here).
            assert!(
                surface.phi(&p).abs() <= 1e-12 * scale.max(1.0),
                "{name}: phi = {:e}",
                surface.phi(&p)
            );
            // Newton moves along the gradient and lands near the foot point: for small
            // offsets the projection is within 2 delta of x0 (the closest point is, and
            // Newton's limit differs from it by O(delta^2 curvature)).
            if offset <= 1e-2 {
                let moved = (p - x0).norm();
                assert!(
                    moved <= 2.0 * offset * scale,
                    "{name}: moved {moved} from offset {offset}"
                );
            }
        }
    }
}

#[test]
fn converges_from_offsets_along_random_directions_on_every_builtin() {
    for_each_builtin!(check_projection);
}

/// A point already on M is returned unchanged, and a point off M along the normal comes
/// back to its foot exactly where the foot is known (sphere: radial).
#[test]
fn fixed_points_and_radial_projection() {
    let mut rng = StdRng::seed_from_u64(0x9E0_0002);
    let s = Sphere::new(Vector3::new(1.0, 2.0, -1.0), 2.0).unwrap();
    let o = ProjectionOptions::default();
    for _ in 0..200 {
        let x = s.sample_point(&mut rng);
        let p = project_point(&s, &x, &o).unwrap();
        // phi(x) is already at rounding level, below the tolerance: no step at all.
        assert!((p - x).norm() <= 0.0);
        let n = s.normal(&x);
        for t in [-0.9, -0.3, 0.01, 0.5, 3.0] {
            let p = project_point(&s, &(x + n * t), &o).unwrap();
            // Newton along the radial gradient stays on the ray: the foot is x itself up
            // to a few ulps of |x| <= 5.
            assert!(
                (p - x).norm() <= 16.0 * EPS * 5.0,
                "t = {t}: {:e}",
                (p - x).norm()
            );
        }
    }
}

#[test]
fn singular_points_are_typed_errors() {
    let o = ProjectionOptions::default();
    // On the torus axis grad phi contains x / |x_12| = 0 / 0.
    let torus = Torus::new(5.0, 2.0).unwrap();
    for z in [0.0, 1.0, -3.0] {
        match project_point(&torus, &Vector3::new(0.0, 0.0, z), &o) {
            Err(GeometryError::SingularPoint {
                point,
                gradient_norm,
            }) => {
                assert!(point == [0.0, 0.0, z]);
                assert!(!gradient_norm.is_finite() || gradient_norm == 0.0);
            }
            other => panic!("torus axis: expected SingularPoint, got {other:?}"),
        }
    }
    // grad phi = 0: sphere centre, hyperboloid origin (the cone's apex), cylinder axis.
    let cases: [(&str, Result<Vector3<f64>, GeometryError>); 3] = [
        (
            "sphere",
            project_point(&Sphere::centered(1.0).unwrap(), &Vector3::zeros(), &o),
        ),
        (
            "hyperboloid",
            project_point(&Hyperboloid::unit(), &Vector3::zeros(), &o),
        ),
        (
            "cylinder",
            project_point(
                &Cylinder::new(1.0).unwrap(),
                &Vector3::new(0.0, 0.0, 4.0),
                &o,
            ),
        ),
    ];
    for (name, r) in cases {
        match r {
            Err(GeometryError::SingularPoint { gradient_norm, .. }) => {
                assert!(gradient_norm == 0.0, "{name}: |grad| = {gradient_norm}");
            }
            other => panic!("{name}: expected SingularPoint, got {other:?}"),
        }
    }
    // The message carries the numbers.
    let e = project_point(&Sphere::centered(1.0).unwrap(), &Vector3::zeros(), &o).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("[0, 0, 0]") && msg.contains("|grad phi| = 0"),
        "{msg}"
    );
    // A non-finite start is refused, not iterated on.
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        project_point(&Sphere::centered(1.0).unwrap(), &nan, &o),
        Err(GeometryError::SingularPoint { .. })
    ));
}

#[test]
fn too_few_iterations_is_a_typed_error() {
    let s = Sphere::centered(1.0).unwrap();
    let start = Vector3::new(0.0, 0.0, 1.5);
    for max_iterations in [0, 1, 2] {
        let o = ProjectionOptions::default().with_max_iterations(max_iterations);
        match project_point(&s, &start, &o) {
            Err(GeometryError::ProjectionNotConverged {
                iterations,
                residual,
                tolerance,
            }) => {
                assert!(iterations == max_iterations);
                assert!(
                    residual > tolerance,
                    "residual {residual:e} vs {tolerance:e}"
                );
                // tolerance = relative_tolerance * max(1, |p|) at the last iterate
                // checked, which lies between the sphere (|p| = 1) and the start (1.5).
                // (1e-15 * 1.5 rounds to 1.5e-15 + 1 ulp.)
                let range = 1e-15..=1.5e-15 * (1.0 + EPS);
                assert!(range.contains(&tolerance), "tolerance {tolerance:e}");
                let msg = GeometryError::ProjectionNotConverged {
                    iterations,
                    residual,
                    tolerance,
                }
                .to_string();
                assert!(
                    msg.contains(&format!("{max_iterations} iterations")),
                    "{msg}"
                );
            }
            other => {
                panic!("max_iterations {max_iterations}: expected not converged, got {other:?}")
            }
        }
    }
    // Newton's quadratic convergence: from 0.5 off the unit sphere, a handful of steps
    // suffice (0.5, 0.1, 5e-3, 1e-5, 5e-11, 1e-21 in distance); 7 are enough.
    let o = ProjectionOptions::default().with_max_iterations(7);
    assert!(project_point(&s, &start, &o).is_ok());
}

/// planners-2 (fuzz/regressions/planners): near the hole of a fat torus the rounding
/// floor of the step is `~ eps R` (`R - rho` carries the rounding of `R`), above
/// `1e-15 |p|`; the tolerance used to scale with `|p|` only and Newton stalled at
/// `2.7e-15 > 1.2e-15` (`R = 22.5, r = 21.3`) and `3.3e-13 > 3.2e-13`
/// (`R = 5985, r = 5686`). With `length_scale = R + r` both converge by the tight rule.
#[test]
fn fat_torus_near_the_hole_converges() {
    let mut rng = StdRng::seed_from_u64(0x9E0_0004);
    for (big_r, r) in [(22.5, 21.3), (5985.0, 5686.0), (1.0, 1.0 - 1e-9)] {
        let torus = Torus::new(big_r, r).unwrap();
        let o = ProjectionOptions::default();
        for _ in 0..200 {
            // A point of the inner half (rho <= R) at a random angle about the tube,
            // moved off M by up to 1e-3 r.
            let (u, v) = (
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(0.5..1.5) * std::f64::consts::PI,
            );
            let rho = big_r + r * v.cos();
            let on = Vector3::new(rho * u.cos(), rho * u.sin(), r * v.sin());
            let start = on + sample_unit_vector(&mut rng) * (1e-3 * r);
            let p = project_point(&torus, &start, &o);
            let p = p.unwrap_or_else(|e| panic!("R {big_r}, r {r}, from {start:?}: {e}"));
            assert!(
                converged(&torus, &p),
                "R {big_r}, r {r}: phi {:e}",
                torus.phi(&p)
            );
        }
    }
}

/// The fat torus of planners-2 as a user would write it (only `phi`, so the default
/// `length_scale` of 1): near the hole the tight tolerance `1e-15 max(|p|, 1)` is below
/// the rounding floor `~ eps R` of the step, and Newton stalls a few ulps above it. The
/// stagnation rule accepts the best iterate, within `stagnation_tolerance` of `M`.
#[test]
fn stalled_newton_at_rounding_is_accepted() {
    #[derive(Debug)]
    struct FormulaTorus;
    impl Surface for FormulaTorus {
        fn phi<S: chaplygin_geometry::Real>(&self, x: &Vector3<S>) -> S {
            let rho = (x[0].clone().square() + x[1].clone().square()).sqrt();
            (S::from_f64(22.5) - rho).square() + x[2].clone().square() - S::from_f64(21.3 * 21.3)
        }
    }
    let mut rng = StdRng::seed_from_u64(0x9E0_0005);
    let o = ProjectionOptions::default();
    let mut stalled = 0;
    for _ in 0..400 {
        let u = rng.random_range(0.0..std::f64::consts::TAU);
        let v = std::f64::consts::PI + rng.random_range(-0.2..0.2);
        let rho = 22.5 + 21.3 * v.cos();
        let on = Vector3::new(rho * u.cos(), rho * u.sin(), 21.3 * v.sin());
        let start = on + sample_unit_vector(&mut rng) * 1e-3;
        let p = project_point(&FormulaTorus, &start, &o);
        let p = p.unwrap_or_else(|e| panic!("from {start:?}: {e}"));
        let step = FormulaTorus.phi(&p).abs() / FormulaTorus.gradient(&p).norm();
        assert!(
            step <= o.stagnation_tolerance * p.norm().max(1.0),
            "{step:e}"
        );
        stalled += usize::from(!converged(&FormulaTorus, &p));
    }
    // The point of the test: some starts do end by the stagnation rule (each of these
    // was a `ProjectionNotConverged` before it).
    assert!(stalled > 0, "none of 400 stalled");
    eprintln!("{stalled} of 400 ended by the stagnation rule");
}

#[test]
fn tangent_projection() {
    let mut rng = StdRng::seed_from_u64(0x9E0_0003);
    for _ in 0..500 {
        let n = sample_unit_vector(&mut rng);
        let v = sample_unit_vector(&mut rng) * 3.0;
        let t = project_to_tangent(&n, &v);
        // v - (n . v) n: a few ulps of |v| = 3 off the tangent plane; idempotent to the
        // same accuracy; the removed part is along n.
        assert!(t.dot(&n).abs() <= 8.0 * EPS * 3.0);
        assert!((project_to_tangent(&n, &t) - t).norm() <= 8.0 * EPS * 3.0);
        assert!((v - t).cross(&n).norm() <= 8.0 * EPS * 3.0);
    }
}

proptest! {
    #![proptest_config(common::proptest_config(0x9E0))]

    /// From anywhere in a box around a torus (avoiding its axis), Newton lands on it.
    #[test]
    fn torus_projection_proptest(
        x in -8.0f64..8.0, y in -8.0f64..8.0, z in -3.0f64..3.0,
        big_r in 2.0f64..6.0, ratio in 0.1f64..0.9,
    ) {
        let torus = Torus::new(big_r, ratio * big_r).unwrap();
        let start = Vector3::new(x, y, z);
        prop_assume!((x * x + y * y).sqrt() > 0.1);
        let p = project_point(&torus, &start, &ProjectionOptions::default());
        prop_assert!(p.is_ok(), "{p:?}");
        let p = p.unwrap();
        prop_assert!(converged(&torus, &p));
    }

    /// Sphere and ellipsoid: every start except the centre converges.
    #[test]
    fn closed_surfaces_projection_proptest(
        x in -5.0f64..5.0, y in -5.0f64..5.0, z in -5.0f64..5.0,
        a in 0.5f64..3.0, b in 0.5f64..3.0, c in 0.5f64..3.0,
    ) {
        let start = Vector3::new(x, y, z);
        prop_assume!(start.norm() > 1e-2);
        let e = chaplygin_geometry::Ellipsoid::new([a, b, c]).unwrap();
        let p = project_point(&e, &start, &ProjectionOptions::default());
        prop_assert!(p.is_ok(), "{p:?}");
        prop_assert!(converged(&e, &p.unwrap()));
        let s = Sphere::centered(a).unwrap();
        let p = project_point(&s, &start, &ProjectionOptions::default()).unwrap();
        // Radial: p = a start / |start|, to the stopping tolerance 1e-15 max(1, a)
        // (the distance left is at most the last step) plus a few ulps of a.
        prop_assert!((p - start * (a / start.norm())).norm() <= 1e-15 * a.max(1.0) + 16.0 * EPS * a);
    }
}

/// The stopping tolerance is relative to the iterate, not to the start: from near the
/// centre of a large sphere the iterates reach |p| = 100, where the rounding floor of
/// the step |phi| / |grad phi| is ~eps * 100 / 2 = 1e-14, above 1e-15 * max(1, |start|).
#[test]
fn tolerance_follows_the_iterate_not_the_start() {
    let s = Sphere::centered(100.0).unwrap();
    let mut rng = StdRng::seed_from_u64(0x9E0_0004);
    for _ in 0..100 {
        let start = sample_unit_vector(&mut rng) * 0.5;
        let p = project_point(&s, &start, &ProjectionOptions::default());
        let p = match p {
            Ok(p) => p,
            Err(e) => panic!("from {start:?}: {e}"),
        };
        // Radial: p = 100 start / |start|, to the tolerance 1e-15 * 100 plus rounding.
        let e = (p - start * (100.0 / start.norm())).norm();
        assert!(e <= 1e-13, "{e:e}");
    }
}
