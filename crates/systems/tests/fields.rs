//! The vector fields of every system on every built-in surface: tangent to `Q`, equal
//! to the thesis's specialised forms on the plane and the sphere, and (for the ball)
//! rolling without slip or twist.

#![allow(clippy::indexing_slicing, clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

mod common;

use approx::assert_relative_eq;
use chaplygin_geometry::jet::Jet;
use chaplygin_geometry::{Plane, Sphere, vector::hat};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, KnifeEdge, KnifeEdgeSigma, KnifeEdgeState, RollingDisk,
    RollingDiskState, RollingSphere, RollingSphereAttitude, RollingSphereAttitudeState,
    RollingSphereState,
};
use common::{Parametrised, point_and_heading, rng, rotation, surfaces};
use nalgebra::{SVector, Vector2, Vector3};

/// The derivative of every constraint of `Q` along `v` at `q`, exactly (a jet in one
/// variable `t`, evaluated at `q + t v`).
fn constraint_rates<Sys: ConfigurationManifold<N>, const N: usize>(
    system: &Sys,
    q: &SVector<f64, N>,
    v: &SVector<f64, N>,
) -> Vec<f64> {
    let t = Jet::variable(0.0, 0);
    let line =
        SVector::<Jet<f64>, N>::from_fn(|i, _| Jet::constant(q[i]) + Jet::constant(v[i]) * t);
    system.constraints(&line).iter().map(|c| c.g[0]).collect()
}

/// Every field of `system` is tangent to `Q` at `q` (each constraint rate ~ 0).
fn assert_tangent<Sys, const N: usize, const M: usize>(system: &Sys, q: &SVector<f64, N>)
where
    Sys: ConfigurationManifold<N> + ControlAffine<N, M>,
{
    let fields = system.fields(q);
    for g in std::iter::once(&fields.drift).chain(fields.controls.iter()) {
        for rate in constraint_rates(system, q, g) {
            // The fields are O(1-10) and the constraints exact at q up to rounding of the
            // sampled state (~1e-15 relative): 1e-12 leaves two orders for cancellation.
            assert!(
                rate.abs() < 1e-12,
                "constraint rate {rate:e} along a field at {q}"
            );
        }
    }
}

fn tangency_on<M: Parametrised + Clone>(surface: M, seed: u64) {
    let mut r = rng(seed);
    for _ in 0..50 {
        let (x, heading) = point_and_heading(&surface, &mut r);
        let knife = KnifeEdge::new(surface.clone());
        let q = KnifeEdgeState { x, heading }.to_vector();
        knife.check(&q, 1e-12).unwrap();
        assert_tangent(&knife, &q);

        let sigma_form = KnifeEdgeSigma::new(surface.clone());
        let qs = KnifeEdgeState {
            x,
            heading: surface.normal(&x).cross(&heading),
        }
        .to_vector();
        assert_tangent(&sigma_form, &qs);

        let disk = RollingDisk::new(surface.clone(), 0.3).unwrap();
        let qd = RollingDiskState {
            x,
            heading,
            roll_rate: 0.7,
            steer_rate: -1.2,
        }
        .to_vector();
        disk.check(&qd, 1e-12).unwrap();
        assert_tangent(&disk, &qd);

        let ball = RollingSphere::new(surface.clone(), 0.4).unwrap();
        let sigma = surface.normal(&x).cross(&heading);
        let qb = RollingSphereState {
            x,
            attitude: rotation(&mut r),
            gamma: heading,
            sigma,
        }
        .to_vector();
        ball.check(&qb, 1e-12).unwrap();
        assert_tangent(&ball, &qb);

        let unframed = RollingSphereAttitude::new(surface.clone(), 0.4).unwrap();
        let s = RollingSphereState::from_vector(&qb);
        let qa = RollingSphereAttitudeState {
            x: s.x,
            attitude: s.attitude,
        }
        .to_vector();
        unframed.check(&qa, 1e-12).unwrap();
        assert_tangent(&unframed, &qa);
    }
}

#[test]
fn every_field_is_tangent_to_q_on_every_surface() {
    let (plane, sphere, torus, hyperboloid, ellipsoid, cylinder) = surfaces();
    tangency_on(plane, 1);
    tangency_on(sphere, 2);
    tangency_on(torus, 3);
    tangency_on(hyperboloid, 4);
    tangency_on(ellipsoid, 5);
    tangency_on(cylinder, 6);
}

/// The heading and sigma forms describe the same motion: `xdot` agrees, and
/// `sigmadot = d/dt (n x gamma) = (N xdot) x gamma + n x gammadot`.
fn forms_agree_on<M: Parametrised + Clone>(surface: M, seed: u64) {
    let mut r = rng(seed);
    let (gamma_form, sigma_form) = (
        KnifeEdge::new(surface.clone()),
        KnifeEdgeSigma::new(surface.clone()),
    );
    for _ in 0..50 {
        let (x, gamma) = point_and_heading(&surface, &mut r);
        let u = Vector2::new(2.0 * r_f(&mut r) - 1.0, 4.0 * r_f(&mut r) - 2.0);
        let (n, big_n) = surface.normal_and_jacobian(&x);
        let sigma = n.cross(&gamma);
        let qg = KnifeEdgeState { x, heading: gamma }.to_vector();
        let qs = KnifeEdgeState { x, heading: sigma }.to_vector();
        let (vg, vs) = (gamma_form.velocity(&qg, &u), sigma_form.velocity(&qs, &u));
        let xdot = vg.fixed_rows::<3>(0).into_owned();
        let gammadot = vg.fixed_rows::<3>(3).into_owned();
        // O(1) quantities computed along two algebraically different routes.
        assert_relative_eq!(vs.fixed_rows::<3>(0).into_owned(), xdot, epsilon = 1e-13);
        let sigmadot = (big_n * xdot).cross(&gamma) + n.cross(&gammadot);
        assert_relative_eq!(
            vs.fixed_rows::<3>(3).into_owned(),
            sigmadot,
            epsilon = 1e-12
        );
    }
}

fn r_f(r: &mut rand::rngs::StdRng) -> f64 {
    rand::Rng::random::<f64>(r)
}

#[test]
fn heading_and_sigma_forms_agree_on_every_surface() {
    let (plane, sphere, torus, hyperboloid, ellipsoid, cylinder) = surfaces();
    forms_agree_on(plane, 11);
    forms_agree_on(sphere, 12);
    forms_agree_on(torus, 13);
    forms_agree_on(hyperboloid, 14);
    forms_agree_on(ellipsoid, 15);
    forms_agree_on(cylinder, 16);
}

#[test]
fn knife_edge_on_the_plane_is_3_7_to_3_10() {
    let knife = KnifeEdge::new(Plane::horizontal());
    let theta = 0.4_f64;
    let q = KnifeEdgeState {
        x: Vector3::new(1.0, 2.0, 0.0),
        heading: Vector3::new(theta.cos(), theta.sin(), 0.0),
    }
    .to_vector();
    let v = knife.velocity(&q, &Vector2::new(1.5, 0.25));
    // (3.7)-(3.8): x1' = V cos(theta), x2' = V sin(theta), theta' = omega.
    let expected = [
        1.5 * theta.cos(),
        1.5 * theta.sin(),
        0.0,
        -0.25 * theta.sin(),
        0.25 * theta.cos(),
        0.0,
    ];
    assert_relative_eq!(v, SVector::from(expected), epsilon = 1e-15);
}

#[test]
fn knife_edge_on_the_sphere_is_3_13_to_3_16() {
    let radius = 2.0;
    let sphere = Sphere::centered(radius).unwrap();
    let (knife, sigma_form) = (
        KnifeEdge::new(sphere.clone()),
        KnifeEdgeSigma::new(sphere.clone()),
    );
    let mut r = rng(21);
    for _ in 0..20 {
        let (x, gamma) = point_and_heading(&sphere, &mut r);
        let (speed, turn) = (r_f(&mut r) * 3.0, r_f(&mut r) * 2.0 - 1.0);
        let u = Vector2::new(speed, turn);
        let v = knife.velocity(&KnifeEdgeState { x, heading: gamma }.to_vector(), &u);
        // (3.14): gamma' = omega S(x/R) gamma - V x / R^2.
        let gammadot = hat(&(x / radius)) * gamma * turn - x * (speed / (radius * radius));
        assert_relative_eq!(
            v.fixed_rows::<3>(0).into_owned(),
            gamma * speed,
            epsilon = 1e-14
        );
        assert_relative_eq!(v.fixed_rows::<3>(3).into_owned(), gammadot, epsilon = 1e-14);
        // (3.15)-(3.16): x' = -V S(x/R) sigma, sigma' = omega S(x/R) sigma.
        let sigma = (x / radius).cross(&gamma);
        let vs = sigma_form.velocity(&KnifeEdgeState { x, heading: sigma }.to_vector(), &u);
        assert_relative_eq!(
            vs.fixed_rows::<3>(0).into_owned(),
            -hat(&(x / radius)) * sigma * speed,
            epsilon = 1e-14
        );
        assert_relative_eq!(
            vs.fixed_rows::<3>(3).into_owned(),
            hat(&(x / radius)) * sigma * turn,
            epsilon = 1e-14
        );
    }
}

#[test]
fn rolling_disk_drift_and_controls_are_4_8() {
    let disk = RollingDisk::new(Sphere::centered(3.0).unwrap(), 0.5).unwrap();
    let x = Vector3::new(0.0, 0.0, 3.0);
    let q = RollingDiskState {
        x,
        heading: Vector3::x(),
        roll_rate: 2.0,
        steer_rate: 0.5,
    }
    .to_vector();
    let f = disk.fields(&q);
    // f = (r w_r gamma, w_s S(n) gamma - r w_r (gamma^T N gamma) n, 0, 0): speed 1,
    // gamma^T N gamma = 1/3, n = e3.
    let expected = [1.0, 0.0, 0.0, 0.0, 0.5, -1.0 / 3.0, 0.0, 0.0];
    assert_relative_eq!(f.drift, SVector::from(expected), epsilon = 1e-15);
    assert_eq!(
        f.controls[0],
        SVector::<f64, 8>::from([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    );
    assert_eq!(
        f.controls[1],
        SVector::<f64, 8>::from([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    );
    // At an equilibrium (rates zero) the drift vanishes.
    let rest = RollingDiskState {
        x,
        heading: Vector3::x(),
        roll_rate: 0.0,
        steer_rate: 0.0,
    }
    .to_vector();
    assert_eq!(disk.fields(&rest).drift, SVector::<f64, 8>::zeros());
}

/// No slip: the ball's material point at the contact has zero velocity,
/// `cdot + Omega x (x - c) = 0` with `c = x + r_s n(x)`, `cdot = (I + r_s N) xdot`;
/// no twist: `Omega . n = 0`.
fn ball_rolls_without_slip_or_twist_on<M: Parametrised + Clone>(surface: M, seed: u64) {
    let mut r = rng(seed);
    let r_s = 0.4;
    let ball = RollingSphere::new(surface.clone(), r_s).unwrap();
    for _ in 0..50 {
        let (x, gamma) = point_and_heading(&surface, &mut r);
        let (n, big_n) = surface.normal_and_jacobian(&x);
        let state = RollingSphereState {
            x,
            attitude: rotation(&mut r),
            gamma,
            sigma: n.cross(&gamma),
        };
        let u = Vector2::new(r_f(&mut r) * 2.0 - 1.0, r_f(&mut r) * 2.0 - 1.0);
        let v = ball.velocity(&state.to_vector(), &u);
        let xdot = v.fixed_rows::<3>(0).into_owned();
        // (5.1)
        assert_relative_eq!(
            xdot,
            (gamma * u[1] - state.sigma * u[0]) * r_s,
            epsilon = 1e-15
        );
        let omega = ball.angular_velocity(&x, &xdot);
        let cdot = xdot + big_n * xdot * r_s;
        let slip = cdot + omega.cross(&(-n * r_s));
        // O(1) terms cancelling exactly in exact arithmetic.
        assert!(slip.norm() < 1e-14, "slip velocity {slip}");
        assert!(omega.dot(&n).abs() < 1e-14, "twist rate {}", omega.dot(&n));
        // (5.2): the attitude part of the field is S(Omega) R.
        let rdot = nalgebra::Matrix3::from_column_slice(v.fixed_rows::<9>(3).as_slice());
        assert_relative_eq!(rdot, hat(&omega) * state.attitude, epsilon = 1e-14);
    }
}

#[test]
fn the_ball_rolls_without_slip_or_twist_on_every_surface() {
    let (plane, sphere, torus, hyperboloid, ellipsoid, cylinder) = surfaces();
    ball_rolls_without_slip_or_twist_on(plane, 31);
    ball_rolls_without_slip_or_twist_on(sphere, 32);
    ball_rolls_without_slip_or_twist_on(torus, 33);
    ball_rolls_without_slip_or_twist_on(hyperboloid, 34);
    ball_rolls_without_slip_or_twist_on(ellipsoid, 35);
    ball_rolls_without_slip_or_twist_on(cylinder, 36);
}

#[test]
fn ball_angular_velocity_is_5_9_on_the_plane_and_5_18_on_the_sphere() {
    let (r_s, big_r) = (0.5, 2.0);
    let (w1, w2) = (0.3, -1.1);
    let x = Vector3::new(0.0, 0.0, 2.0);
    let (gamma, sigma) = (Vector3::x(), Vector3::y());
    let xdot = (gamma * w2 - sigma * w1) * r_s;
    let on_plane = RollingSphere::new(Plane::new(x, Vector3::z()).unwrap(), r_s).unwrap();
    assert_relative_eq!(
        on_plane.angular_velocity(&x, &xdot),
        gamma * w1 + sigma * w2,
        epsilon = 1e-15
    );
    let on_sphere = RollingSphere::new(Sphere::centered(big_r).unwrap(), r_s).unwrap();
    let expected = (gamma * w1 + sigma * w2) * (1.0 + r_s / big_r);
    assert_relative_eq!(
        on_sphere.angular_velocity(&x, &xdot),
        expected,
        epsilon = 1e-15
    );
}

/// The fields are one generic definition: evaluated on jets they give the same values
/// as on `f64` (the value part), so symbolic and numeric use cannot diverge.
#[test]
fn fields_on_jets_carry_the_f64_values() {
    let torus = chaplygin_geometry::Torus::new(5.0, 2.0).unwrap();
    let mut r = rng(41);
    let (x, heading) = point_and_heading(&torus, &mut r);
    let knife = KnifeEdge::new(torus);
    let q = KnifeEdgeState { x, heading }.to_vector();
    let qj = q.map(Jet::constant);
    let (fj, f) = (knife.fields(&qj), knife.fields(&q));
    for (gj, g) in fj.controls.iter().zip(f.controls.iter()) {
        assert_eq!(gj.map(|c| c.v), *g);
    }
}
