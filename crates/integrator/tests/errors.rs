//! Every error variant from a bad input; never a NaN inside an Ok.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use chaplygin_geometry::{Plane, Torus};
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, solve_adaptive};
use chaplygin_integrator::{
    IntegratorConfig, IntegratorError, Method, Segment, simulate, simulate_rolling_sphere,
};
use chaplygin_systems::{KnifeEdge, KnifeEdgeState, RollingSphere, RollingSphereState};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

fn knife() -> KnifeEdge<Plane> {
    KnifeEdge::new(Plane::horizontal())
}

fn q0() -> SVector<f64, 6> {
    KnifeEdgeState {
        x: Vector3::zeros(),
        heading: Vector3::x(),
    }
    .to_vector()
}

fn seg(duration: f64, v: f64, w: f64) -> Segment<2> {
    Segment::new(duration, Vector2::new(v, w))
}

fn run(segments: &[Segment<2>], config: &IntegratorConfig) -> Result<(), IntegratorError> {
    simulate(&knife(), &q0(), segments, config, None).map(|_| ())
}

#[test]
fn invalid_segments_name_index_and_value() {
    let config = IntegratorConfig::default();
    let ok = seg(1.0, 1.0, 0.0);
    for (bad, reason) in [
        (seg(-1.0, 1.0, 0.0), "duration is negative"),
        (seg(f64::NAN, 1.0, 0.0), "duration is NaN"),
        (seg(f64::INFINITY, 1.0, 0.0), "duration is infinite"),
        (seg(1.0, f64::NAN, 0.0), "a control is not finite"),
        (seg(1.0, 0.0, f64::NEG_INFINITY), "a control is not finite"),
    ] {
        match run(&[ok, bad], &config) {
            Err(IntegratorError::InvalidSegment {
                index: 1,
                reason: r,
                value,
            }) => {
                assert_eq!(r, reason);
                assert!(!value.is_finite() || value == -1.0);
            }
            other => panic!("{reason}: {other:?}"),
        }
    }
}

#[test]
fn non_finite_initial_state() {
    let mut q = q0();
    q[4] = f64::NAN;
    let err = simulate(
        &knife(),
        &q,
        &[seg(1.0, 1.0, 0.0)],
        &IntegratorConfig::default(),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(err, IntegratorError::InvalidInitialState { index: 4, value } if value.is_nan())
    );
    assert!(err.to_string().contains("component 4"));
}

#[test]
fn invalid_config_values() {
    let base = IntegratorConfig::default();
    for (config, setting) in [
        (base.with_rtol(0.0), "rtol"),
        (base.with_rtol(f64::NAN), "rtol"),
        (base.with_atol(-1.0), "atol"),
        (base.with_max_steps(0), "max_steps"),
        (base.with_min_step(f64::NAN), "min_step"),
        (base.with_initial_step(Some(-0.1)), "initial_step"),
        (base.with_method(Method::Rk4 { dt: 0.0 }), "dt"),
        (base.with_method(Method::Rk4 { dt: f64::INFINITY }), "dt"),
        (base.with_method(Method::Dopri5).with_atol(0.0), "atol"),
    ] {
        match run(&[seg(1.0, 1.0, 0.0)], &config) {
            Err(IntegratorError::InvalidConfig { setting: s, .. }) => assert_eq!(s, setting),
            other => panic!("{setting}: {other:?}"),
        }
    }
    for dt in [0.0, -1.0, f64::NAN, 1e-9] {
        let err = simulate(&knife(), &q0(), &[seg(1.0, 1.0, 0.0)], &base, Some(dt)).unwrap_err();
        assert!(
            matches!(
                err,
                IntegratorError::InvalidConfig {
                    setting: "sample_dt",
                    ..
                }
            ),
            "{dt}: {err}"
        );
    }
    let rkmk = base.with_method(Method::Rkmk4 { dt: -1.0 });
    let ball = RollingSphere::new(Plane::horizontal(), 1.0).unwrap();
    let q = RollingSphereState::with_default_frame(
        ball.surface(),
        Vector3::zeros(),
        Matrix3::identity(),
    )
    .to_vector();
    let err = simulate_rolling_sphere(&ball, &q, &[seg(1.0, 1.0, 0.0)], &rkmk, None).unwrap_err();
    assert!(matches!(
        err,
        IntegratorError::InvalidConfig { setting: "dt", .. }
    ));
}

#[test]
fn numbers_in_messages_are_short_and_exact() {
    let base = IntegratorConfig::default();
    let err = run(&[seg(1.0, 1.0, 0.0)], &base.with_rtol(1e-300)).unwrap_err();
    assert!(
        err.to_string().contains("`rtol` = 1e-300:"),
        "{err} ({} chars)",
        err.to_string().len()
    );
    let err = run(&[seg(-1e300, 1.0, 0.0)], &base).unwrap_err();
    assert!(err.to_string().ends_with("(got -1e300)"), "{err}");
}

#[test]
fn max_steps_stops_every_method() {
    for method in [Method::Rk4 { dt: 0.01 }, Method::Dopri5, Method::Dop853] {
        let config = IntegratorConfig::default()
            .with_method(method)
            .with_max_steps(5);
        match run(&[seg(10.0, 1.0, 2.0)], &config) {
            Err(IntegratorError::MaxSteps {
                steps: 5,
                max_steps: 5,
                t,
                t_end,
            }) => {
                assert!(t < t_end && t_end == 10.0);
            }
            other => panic!("{method:?}: {other:?}"),
        }
    }
    // The budget covers the whole schedule, not each segment.
    let config = IntegratorConfig::default()
        .with_method(Method::Rk4 { dt: 0.1 })
        .with_max_steps(15);
    assert!(run(&[seg(1.0, 1.0, 0.0)], &config).is_ok());
    assert!(matches!(
        run(&[seg(1.0, 1.0, 0.0), seg(1.0, 1.0, 0.0)], &config),
        Err(IntegratorError::MaxSteps { .. })
    ));
}

#[test]
fn step_too_small_at_a_blow_up() {
    // y' = y^2 from y(0) = 1 blows up at t = 1: the controller shrinks the step until it
    // falls below min_step.
    let f = |_t: f64, y: &SVector<f64, 1>| SVector::from([y[0] * y[0]]);
    let mut options = AdaptiveOptions::new(AdaptiveScheme::Dop853, 1e-10, 1e-10);
    options.min_step = 1e-8;
    let err = solve_adaptive(
        AdaptiveScheme::Dop853,
        f,
        0.0,
        SVector::from([1.0]),
        2.0,
        &options,
        None,
    )
    .unwrap_err();
    match err {
        IntegratorError::StepTooSmall { step, min_step, t } => {
            assert!(step < min_step && (t - 1.0).abs() < 1e-3, "{err}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_finite_field() {
    // On the torus axis the normal (3.24) divides by rho = 0.
    let knife = KnifeEdge::new(Torus::new(5.0, 2.0).unwrap());
    let q = KnifeEdgeState {
        x: Vector3::zeros(),
        heading: Vector3::x(),
    }
    .to_vector();
    let config = IntegratorConfig::default().with_project(false);
    let err = simulate(&knife, &q, &[seg(1.0, 1.0, 0.0)], &config, None).unwrap_err();
    assert!(
        matches!(err, IntegratorError::NonFinite { t: 0.0, .. }),
        "{err}"
    );
    // A field that is NaN at the start (sqrt of a negative number), low-level API.
    let options = AdaptiveOptions::new(AdaptiveScheme::Dopri5, 1e-8, 1e-8);
    let g = |_t: f64, y: &SVector<f64, 1>| SVector::from([(y[0] - 1.0).sqrt()]);
    let err = solve_adaptive(
        AdaptiveScheme::Dopri5,
        g,
        0.0,
        SVector::from([0.0]),
        5.0,
        &options,
        None,
    )
    .unwrap_err();
    assert!(
        matches!(err, IntegratorError::NonFinite { index: 0, .. }),
        "{err}"
    );
}

#[test]
fn method_not_applicable() {
    let config = IntegratorConfig::default().with_method(Method::Rkmk4 { dt: 0.1 });
    assert!(matches!(
        run(&[seg(1.0, 1.0, 0.0)], &config),
        Err(IntegratorError::MethodNotApplicable {
            method: "rkmk4",
            ..
        })
    ));
    let config = IntegratorConfig::default().with_method(Method::Exact);
    let ball = RollingSphere::new(Plane::horizontal(), 1.0).unwrap();
    let q = RollingSphereState::with_default_frame(
        ball.surface(),
        Vector3::zeros(),
        Matrix3::identity(),
    )
    .to_vector();
    assert!(matches!(
        simulate_rolling_sphere(&ball, &q, &[seg(1.0, 1.0, 0.0)], &config, None),
        Err(IntegratorError::MethodNotApplicable {
            method: "exact",
            ..
        })
    ));
}

#[test]
fn projection_failure() {
    // A heading along the normal has no tangent part to project onto.
    let q = KnifeEdgeState {
        x: Vector3::zeros(),
        heading: Vector3::z(),
    }
    .to_vector();
    let err = simulate(
        &knife(),
        &q,
        &[seg(1.0, 1.0, 0.5)],
        &IntegratorConfig::default(),
        None,
    )
    .unwrap_err();
    assert!(matches!(err, IntegratorError::Projection { .. }), "{err}");
}
