//! Long-run drift off Q: the knife edge on the torus R = 5, r = 2, V = 1, omega = 0.3,
//! T = 1000.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use chaplygin_geometry::Torus;
use chaplygin_integrator::reference::torus_knife_edge;
use chaplygin_integrator::{IntegratorConfig, IntegratorError, Method, Segment, simulate};
use chaplygin_systems::KnifeEdge;
use nalgebra::{SVector, Vector2};

fn setup() -> (KnifeEdge<Torus>, SVector<f64, 6>) {
    let r = torus_knife_edge(1000.0).unwrap();
    (r.system, r.start)
}

fn run(
    config: &IntegratorConfig,
    t: f64,
) -> Result<chaplygin_integrator::Trajectory<6>, IntegratorError> {
    let (knife, q0) = setup();
    simulate(
        &knife,
        &q0,
        &[Segment::new(t, Vector2::new(1.0, 0.3))],
        config,
        Some(10.0),
    )
}

#[test]
fn projection_keeps_every_residual_below_1e_12() {
    for method in [Method::Dop853, Method::Dopri5, Method::Rk4 { dt: 0.01 }] {
        let config = IntegratorConfig::default().with_method(method);
        let traj = run(&config, 1000.0).unwrap();
        let m = traj.max_residuals;
        // The brief's bound. Newton projection leaves |phi| at a few ulps of |x|^2 ~ 50
        // (measured 2.7e-14) and the heading exactly unit and tangent to ~2e-16.
        assert!(m.max() < 1e-12, "{method:?}: {m:?}");
        assert!(traj.residuals.max() < 1e-12);
        // Samples are projected too.
        let knife = setup().0;
        for s in &traj.samples {
            use chaplygin_systems::ConfigurationManifold;
            assert!(
                knife.residuals(&s.state).max() < 1e-12,
                "{method:?} at {}",
                s.t
            );
        }
    }
}

#[test]
fn plain_rk4_drifts_off_q() {
    // Q is not attracting for the ambient equations: off M the closed-form normal (3.24)
    // is not unit, n . gamma then grows, which pushes x further off M. Without projection
    // the local errors grow exponentially (measured: x10 every ~25 time units with
    // DOP853 at 1e-12) until the field blows up near the torus axis.
    let projected = run(
        &IntegratorConfig::default().with_method(Method::Rk4 { dt: 0.01 }),
        100.0,
    )
    .unwrap()
    .max_residuals
    .max();
    let plain_config = IntegratorConfig::default()
        .with_method(Method::Rk4 { dt: 0.01 })
        .with_project(false);
    let plain = run(&plain_config, 100.0).unwrap().max_residuals.max();
    println!("T = 100: projected {projected:e}, plain {plain:e}");
    // Over T = 100 plain RK4 is already 10^4 times further off Q than projected RK4
    // (measured: ~1e-13 vs ~1e-8).
    assert!(
        plain > 1e4 * projected,
        "plain {plain:e}, projected {projected:e}"
    );
    assert!(plain > 1e-10);
    // Over the full T = 1000 the unprojected run does not survive: a typed error, not NaN.
    match run(&plain_config, 1000.0) {
        Err(IntegratorError::NonFinite { t, .. }) => assert!(t > 100.0 && t < 1000.0),
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn dop853_without_projection_drifts_more_than_with() {
    let (knife, q0) = setup();
    let segments = [Segment::new(100.0, Vector2::new(1.0, 0.3))];
    let with = simulate(&knife, &q0, &segments, &IntegratorConfig::default(), None).unwrap();
    let without = simulate(
        &knife,
        &q0,
        &segments,
        &IntegratorConfig::default().with_project(false),
        None,
    )
    .unwrap();
    println!(
        "DOP853 T = 100: {:e} vs {:e}",
        with.max_residuals.max(),
        without.max_residuals.max()
    );
    // Measured ~3e-14 vs ~4e-10.
    assert!(without.max_residuals.max() > 100.0 * with.max_residuals.max());
}

#[test]
fn the_unit_normal_extension_keeps_an_unprojected_run_near_q() {
    // With n = grad phi / |grad phi| off M (UnitNormal), phi, |gamma|^2 - 1 and n . gamma
    // are first integrals of the ambient knife-edge equations, so an unprojected run only
    // accumulates its truncation error; with the torus's closed form (3.24), not unit off
    // M, the same run is amplified until it fails. Measured (T = 1000, DOP853 1e-12, no
    // projection): closed form StepTooSmall at t = 700.7 (x10 per ~25 time units before);
    // UnitNormal max residual 6.7e-9, surface distance 3.6e-9. RK4 dt = 0.01: closed form
    // NonFinite at t = 569.7; UnitNormal 3.2e-7. The bounds below leave 15x and 30x for
    // platform differences in the last bits of the accumulated error.
    use chaplygin_geometry::surface::UnitNormal;
    let (knife, q0) = setup();
    let unit = KnifeEdge::new(UnitNormal(knife.surface().clone()));
    let controls = [Segment::new(1000.0, Vector2::new(1.0, 0.3))];
    for (method, bound) in [(Method::Dop853, 1e-7), (Method::Rk4 { dt: 0.01 }, 1e-5)] {
        let config = IntegratorConfig::default()
            .with_method(method)
            .with_project(false);
        let closed = simulate(&knife, &q0, &controls, &config, Some(10.0));
        assert!(
            closed
                .as_ref()
                .map_or(true, |t| t.max_residuals.max() > 1e-3),
            "{method:?}: the closed form was expected to drift away: {:?}",
            closed.map(|t| t.max_residuals)
        );
        let m = simulate(&unit, &q0, &controls, &config, Some(10.0))
            .unwrap()
            .max_residuals;
        assert!(m.max() < bound, "{method:?}: {m:?}");
    }
}
