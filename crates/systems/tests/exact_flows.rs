//! The closed-form flows: they start with the system's velocity, stay on `Q`, and
//! compose (flow for s then t = flow for s + t).

#![allow(clippy::indexing_slicing, clippy::unwrap_used, clippy::panic)] // test helpers outside #[test] fns

mod common;

use approx::assert_relative_eq;
use chaplygin_geometry::{Plane, Sphere};
use chaplygin_systems::{
    ConfigurationManifold, ControlAffine, ExactFlow, KnifeEdge, KnifeEdgeState, RollingDisk,
    RollingDiskState, RollingSphere, RollingSphereState,
};
use common::{Parametrised, point_and_heading, rng, rotation};
use nalgebra::{SVector, Vector2, Vector3};

fn check_flow<Sys, const N: usize>(system: &Sys, q: &SVector<f64, N>, u: &Vector2<f64>)
where
    Sys: ExactFlow<N, 2> + ControlAffine<N, 2> + ConfigurationManifold<N>,
{
    let h = 1e-5;
    let fwd = system.exact_flow(q, u, h).unwrap();
    let back = system.exact_flow(q, u, -h).unwrap();
    // Central difference: truncation h^2 |q'''| ~ 1e-10, rounding 1e-16 / h ~ 1e-11.
    assert_relative_eq!(
        (fwd - back) / (2.0 * h),
        system.velocity(q, u),
        epsilon = 1e-8
    );
    let (s, t) = (0.7, 1.9);
    let composed = system
        .exact_flow(&system.exact_flow(q, u, s).unwrap(), u, t)
        .unwrap();
    let direct = system.exact_flow(q, u, s + t).unwrap();
    // Two products of a few rotations of O(1) entries: ~1e-15 each, summed over x ~ 5.
    assert_relative_eq!(composed, direct, epsilon = 1e-12);
    system.check(&direct, 1e-12).unwrap();
}

fn flows_on<M: Parametrised + Clone>(surface: M, seed: u64)
where
    KnifeEdge<M>: ExactFlow<6, 2>,
    RollingDisk<M>: ExactFlow<8, 2>,
    RollingSphere<M>: ExactFlow<18, 2>,
{
    let mut r = rng(seed);
    for _ in 0..20 {
        let (x, heading) = point_and_heading(&surface, &mut r);
        let u = Vector2::new(
            rand::Rng::random::<f64>(&mut r) * 2.0 - 0.5,
            rand::Rng::random::<f64>(&mut r) - 0.5,
        );
        check_flow(
            &KnifeEdge::new(surface.clone()),
            &KnifeEdgeState { x, heading }.to_vector(),
            &u,
        );

        let disk = RollingDisk::new(surface.clone(), 0.3).unwrap();
        let rolling = RollingDiskState {
            x,
            heading,
            roll_rate: 1.5,
            steer_rate: 0.0,
        };
        check_flow(&disk, &rolling.to_vector(), &Vector2::new(u[0], 0.0));
        let turning = RollingDiskState {
            roll_rate: 0.0,
            steer_rate: 0.4,
            ..rolling
        };
        check_flow(&disk, &turning.to_vector(), &Vector2::new(0.0, u[1]));
        let cruising = RollingDiskState {
            roll_rate: 1.5,
            steer_rate: 0.4,
            ..rolling
        };
        check_flow(&disk, &cruising.to_vector(), &Vector2::zeros());
        // Both rates varying: no closed form.
        assert!(
            disk.exact_flow(&cruising.to_vector(), &Vector2::new(0.1, 0.1), 1.0)
                .is_none()
        );

        let ball = RollingSphere::new(surface.clone(), 0.6).unwrap();
        let n = surface.normal(&x);
        let q = RollingSphereState {
            x,
            attitude: rotation(&mut r),
            gamma: heading,
            sigma: n.cross(&heading),
        };
        check_flow(&ball, &q.to_vector(), &u);
    }
}

#[test]
fn flows_on_the_plane() {
    flows_on(
        Plane::new(Vector3::new(0.0, 1.0, -2.0), Vector3::new(1.0, 1.0, 1.0)).unwrap(),
        1,
    );
}

#[test]
fn flows_on_the_sphere() {
    flows_on(Sphere::new(Vector3::new(1.0, -0.5, 2.0), 2.0).unwrap(), 2);
}
