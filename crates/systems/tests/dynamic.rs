//! The dynamic extensions: their drift is the kinematic system's velocity at the same
//! rates, their controls move the rates only, their `Q` is the kinematic one times `R^2`,
//! and their closed-form flows start with their velocity, stay on `Q` and compose.

#![allow(clippy::indexing_slicing, clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

mod common;

use approx::assert_relative_eq;
use chaplygin_geometry::{AnySurface, Plane, Sphere, Torus};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, ExactFlow, KnifeEdge, KnifeEdgeDynamic,
    KnifeEdgeDynamicState, RollingSphere, RollingSphereDynamic, RollingSphereDynamicState,
};
use common::{Parametrised, point_and_heading, rng, rotation, surfaces};
use nalgebra::{SVector, Vector2};
use rand::Rng;

fn knife_state<M: Parametrised>(surface: &M, seed: u64) -> KnifeEdgeDynamicState {
    let mut r = rng(seed);
    let (x, heading) = point_and_heading(surface, &mut r);
    KnifeEdgeDynamicState {
        x,
        heading,
        speed: r.random_range(-2.0..2.0),
        turn_rate: r.random_range(-2.0..2.0),
    }
}

fn ball_state<M: Parametrised>(surface: &M, seed: u64) -> RollingSphereDynamicState {
    let mut r = rng(seed);
    let (x, gamma) = point_and_heading(surface, &mut r);
    RollingSphereDynamicState {
        x,
        attitude: rotation(&mut r),
        gamma,
        sigma: surface.normal(&x).cross(&gamma),
        omega1: r.random_range(-2.0..2.0),
        omega2: r.random_range(-2.0..2.0),
    }
}

/// `zdot = (qdot_kinematic(q, v), u)` bit for bit in the configuration part (the same
/// `fields`, weighted the same way as `velocity` weighs them), and `Q` is the kinematic
/// one: residuals, constraints and projection of the configuration part.
fn extends<K, D, const N: usize, const NM: usize>(
    kinematic: &K,
    dynamic: &D,
    q: &SVector<f64, N>,
    v: Vector2<f64>,
) where
    K: ControlAffine<N, 2> + ConfigurationManifold<N>,
    D: ControlAffine<NM, 2> + ConfigurationManifold<NM>,
{
    let mut z = SVector::<f64, NM>::zeros();
    z.fixed_rows_mut::<N>(0).copy_from(q);
    z.fixed_rows_mut::<2>(N).copy_from(&v);
    let u = Vector2::new(0.3, -1.1);
    let zdot = dynamic.velocity(&z, &u);
    assert_eq!(
        zdot.fixed_rows::<N>(0).into_owned(),
        kinematic.velocity(q, &v)
    );
    assert_eq!(zdot.fixed_rows::<2>(N).into_owned(), u);
    assert_eq!(dynamic.fields(&z).controls[0][N], 1.0);
    assert_eq!(dynamic.dimension(), kinematic.dimension() + 2);
    assert_eq!(dynamic.residuals(&z), kinematic.residuals(q));
    assert_eq!(dynamic.constraints(&z), kinematic.constraints(q));
    let names = dynamic.state_names();
    assert_eq!(&names[N..], &kinematic.control_names());
    // Projection moves the configuration as the kinematic one does and keeps the rates.
    let off = z.map(|c| c * 1.01);
    let p = dynamic.project(&off).unwrap();
    let pk = kinematic
        .project(&off.fixed_rows::<N>(0).into_owned())
        .unwrap();
    assert_eq!(p.fixed_rows::<N>(0).into_owned(), pk);
    assert_eq!(
        p.fixed_rows::<2>(N).into_owned(),
        off.fixed_rows::<2>(N).into_owned()
    );
}

fn extends_on<M: Parametrised + Clone>(surface: M, seed: u64) {
    let s = knife_state(&surface, seed);
    extends(
        &KnifeEdge::new(surface.clone()),
        &KnifeEdgeDynamic::new(surface.clone()),
        &s.kinematic(),
        Vector2::new(s.speed, s.turn_rate),
    );
    let b = ball_state(&surface, seed + 1);
    extends(
        &RollingSphere::new(surface.clone(), 0.4).unwrap(),
        &RollingSphereDynamic::new(surface, 0.4).unwrap(),
        &b.kinematic().to_vector(),
        Vector2::new(b.omega1, b.omega2),
    );
}

#[test]
fn the_drift_is_the_kinematic_velocity_on_every_surface() {
    let (plane, sphere, torus, hyperboloid, ellipsoid, cylinder) = surfaces();
    extends_on(plane, 1);
    extends_on(sphere, 2);
    extends_on(torus, 3);
    extends_on(hyperboloid, 4);
    extends_on(ellipsoid, 5);
    extends_on(cylinder, 6);
}

#[test]
fn states_round_trip() {
    let (_, sphere, ..) = surfaces();
    let k = knife_state(&sphere, 7);
    assert_eq!(KnifeEdgeDynamicState::from_vector(&k.to_vector()), k);
    assert_eq!(k.to_vector()[6], k.speed);
    assert_eq!(k.to_vector()[7], k.turn_rate);
    let b = ball_state(&sphere, 8);
    assert_eq!(RollingSphereDynamicState::from_vector(&b.to_vector()), b);
    assert_eq!(b.to_vector()[19], b.omega2);
    let d = KnifeEdgeDynamic::new(sphere);
    assert_eq!(d.control_names(), ["accel", "turn_accel"]);
    assert_eq!(d.state_names()[6..], ["speed", "turn_rate"]);
}

fn check_flow<Sys, const N: usize>(system: &Sys, z: &SVector<f64, N>, u: &Vector2<f64>)
where
    Sys: ExactFlow<N, 2> + ControlAffine<N, 2> + ConfigurationManifold<N>,
{
    let h = 1e-5;
    let fwd = system.exact_flow(z, u, h).unwrap();
    let back = system.exact_flow(z, u, -h).unwrap();
    // Central difference: truncation h^2 |z'''| ~ 1e-10, rounding 1e-16 / h ~ 1e-11.
    assert_relative_eq!(
        (fwd - back) / (2.0 * h),
        system.velocity(z, u),
        epsilon = 1e-8
    );
    let (s, t) = (0.7, 1.9);
    let composed = system
        .exact_flow(&system.exact_flow(z, u, s).unwrap(), u, t)
        .unwrap();
    let direct = system.exact_flow(z, u, s + t).unwrap();
    // A few products of rotations with O(1) entries, rates O(1): ~1e-15 each.
    assert_relative_eq!(composed, direct, epsilon = 1e-12);
    system.check(&direct, 1e-12).unwrap();
}

fn flows_on<M: Parametrised + Clone>(surface: M, seed: u64)
where
    KnifeEdge<M>: ExactFlow<6, 2>,
    RollingSphere<M>: ExactFlow<18, 2>,
{
    let knife = KnifeEdgeDynamic::new(surface.clone());
    let k = knife_state(&surface, seed);
    let v = Vector2::new(k.speed, k.turn_rate);
    // Accelerating along the current rates, decelerating, coasting, starting from rest.
    check_flow(&knife, &k.to_vector(), &(v * 0.5));
    check_flow(&knife, &k.to_vector(), &(v * -0.3));
    check_flow(&knife, &k.to_vector(), &Vector2::zeros());
    let rest = KnifeEdgeDynamicState {
        speed: 0.0,
        turn_rate: 0.0,
        ..k
    };
    check_flow(&knife, &rest.to_vector(), &Vector2::new(0.4, -0.9));
    // Rates turning their direction: no closed form.
    assert!(
        knife
            .exact_flow(&k.to_vector(), &Vector2::new(v.y, -v.x), 1.0)
            .is_none()
    );

    let ball = RollingSphereDynamic::new(surface.clone(), 0.6).unwrap();
    let b = ball_state(&surface, seed + 10);
    let w = Vector2::new(b.omega1, b.omega2);
    check_flow(&ball, &b.to_vector(), &(w * 0.8));
    check_flow(&ball, &b.to_vector(), &Vector2::zeros());
    assert!(
        ball.exact_flow(&b.to_vector(), &Vector2::new(w.y, -w.x), 1.0)
            .is_none()
    );
}

#[test]
fn flows_on_the_plane() {
    flows_on(
        Plane::new(
            nalgebra::Vector3::new(0.0, 1.0, -2.0),
            nalgebra::Vector3::new(1.0, 1.0, 1.0),
        )
        .unwrap(),
        11,
    );
}

#[test]
fn flows_on_the_sphere() {
    flows_on(
        Sphere::new(nalgebra::Vector3::new(1.0, -0.5, 2.0), 2.0).unwrap(),
        12,
    );
}

/// Through `AnySurface`: the inner surface's closed form, none on the torus.
#[test]
fn flows_through_any_surface() {
    let sphere = Sphere::new(nalgebra::Vector3::new(1.0, -0.5, 2.0), 2.0).unwrap();
    let k = knife_state(&sphere, 13);
    let u = Vector2::new(k.speed, k.turn_rate) * 0.5;
    assert_eq!(
        KnifeEdgeDynamic::new(AnySurface::from(sphere.clone())).exact_flow(&k.to_vector(), &u, 1.3),
        KnifeEdgeDynamic::new(sphere).exact_flow(&k.to_vector(), &u, 1.3)
    );
    let torus = Torus::new(5.0, 2.0).unwrap();
    assert!(
        KnifeEdgeDynamic::new(AnySurface::from(torus))
            .exact_flow(&k.to_vector(), &u, 1.0)
            .is_none()
    );
}
