//! S^2 helpers: angles, perpendiculars, great-circle arcs, rotations between directions,
//! geodesic lengths and parallel transport, including the degenerate inputs the thesis
//! glosses over (ERRATA "Everywhere"): equal, antipodal and nearly antipodal directions.

use chaplygin_geometry::s2::{
    GreatCircleArc, angle_between, any_perpendicular, geodesic_length, parallel_transport,
    rotation_between, signed_angle,
};
use chaplygin_geometry::sample::sample_unit_vector;
use chaplygin_geometry::so3;
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::{FRAC_PI_2, PI};

const EPS: f64 = f64::EPSILON;

/// A unit vector at angle `delta` from `-a` (so `pi - delta` from `a`), in a seeded
/// random direction.
fn nearly_antipodal(a: &Vector3<f64>, delta: f64, rng: &mut StdRng) -> Vector3<f64> {
    let p = any_perpendicular(a);
    let q = a.cross(&p);
    let phi: f64 = rng.random_range(0.0..2.0 * PI);
    let dir = p * phi.cos() + q * phi.sin();
    so3::exp(&(dir * delta)) * -a
}

#[test]
fn angles_at_the_exact_degenerate_cases() {
    let a = Vector3::new(0.3, -0.4, 0.5).normalize();
    // Equal: |a x a| = 0 exactly, so atan2(0, 1) = 0 exactly.
    assert!(angle_between(&a, &a).abs() <= 0.0);
    // Antipodal: a x (-a) = 0 exactly, atan2(0, -1) = pi exactly.
    assert!((angle_between(&a, &-a) - PI).abs() <= 0.0);
    // Lengths do not matter.
    assert!((angle_between(&(a * 7.0), &(-a * 1e-3)) - PI).abs() <= 0.0);
    // Perpendicular: pi/2 to an ulp.
    let p = any_perpendicular(&a);
    assert!((angle_between(&a, &p) - FRAC_PI_2).abs() <= 2.0 * EPS);
}

/// atan2 keeps full relative accuracy at tiny angles and at pi - tiny, where
/// acos(a . b) loses everything (acos(1 - 1e-24) = 0).
#[test]
fn angles_near_zero_and_pi_are_accurate() {
    let mut rng = StdRng::seed_from_u64(0x5200_0001);
    for _ in 0..200 {
        let a = sample_unit_vector(&mut rng);
        for delta in [1e-12, 1e-8, 1e-4] {
            let b = nearly_antipodal(&a, delta, &mut rng);
            // b is -a rotated by delta; its rounding moves it by ~eps, so the angle
            // pi - delta is recovered to a few eps absolute.
            let e = (PI - angle_between(&a, &b) - delta).abs();
            assert!(e <= 4.0 * EPS, "pi - {delta}: error {e:e}");
            let c = so3::exp(&(any_perpendicular(&a) * delta)) * a;
            // Near 0 the cross product carries the angle with relative accuracy: the
            // error is a few eps relative to delta plus ~eps absolute from rounding c.
            let e = (angle_between(&a, &c) - delta).abs();
            assert!(e <= 4.0 * EPS * delta + 2.0 * EPS, "{delta}: error {e:e}");
        }
    }
}

#[test]
fn signed_angle_has_the_sign_of_the_turn() {
    let mut rng = StdRng::seed_from_u64(0x5200_0002);
    for _ in 0..500 {
        let axis = sample_unit_vector(&mut rng);
        let a = any_perpendicular(&axis);
        // Every turn in (-pi, pi), including the > 90 degree turns plain atan gets wrong.
        let turn: f64 = rng.random_range(-PI + 1e-9..PI);
        let b = so3::exp(&(axis * turn)) * a;
        // exp is accurate to 2 ulps per entry, so b is off by ~1e-15; the angle by as much.
        let e = (signed_angle(&a, &b, &axis) - turn).abs();
        assert!(e <= 8.0 * EPS, "turn {turn}: error {e:e}");
        // Reversing the axis or swapping a and b flips the sign.
        let e = (signed_angle(&a, &b, &-axis) + turn).abs();
        assert!(e <= 8.0 * EPS);
        let e = (signed_angle(&b, &a, &axis) + turn).abs();
        assert!(e <= 8.0 * EPS);
    }
    // Exactly opposite headings: (+)pi, never NaN.
    let a = Vector3::x();
    assert!((signed_angle(&a, &-a, &Vector3::z()) - PI).abs() <= 0.0);
}

#[test]
fn any_perpendicular_is_unit_and_perpendicular() {
    let mut rng = StdRng::seed_from_u64(0x5200_0003);
    let mut vs: Vec<Vector3<f64>> = vec![
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(1e-300, 0.0, 0.0),
        Vector3::new(1e300, -1e300, 0.0),
        Vector3::new(1.0, 1e-17, -1e-17),
    ];
    vs.extend((0..500).map(|_| sample_unit_vector(&mut rng) * rng.random_range(1e-3..1e3)));
    for v in vs {
        let p = any_perpendicular(&v);
        // Unit to rounding (one normalisation: ~1 ulp).
        assert!(
            (p.norm() - 1.0).abs() <= 2.0 * EPS,
            "|p| = {} for {v:?}",
            p.norm()
        );
        // The least-aligned basis vector e has |v . e| <= |v| / sqrt(3), so |v x e| >=
        // sqrt(2/3) |v|: no cancellation; the cosine is a few eps.
        // (v rescaled so that |v| neither underflows nor overflows in the check itself.)
        let u = v / v.amax();
        let c = p.dot(&u) / u.norm();
        assert!(c.abs() <= 4.0 * EPS, "cos = {c:e} for {v:?}");
        // Deterministic.
        assert!((any_perpendicular(&v) - p).norm() <= 0.0);
    }
    // Every vector is perpendicular to 0: a fixed unit vector, never NaN.
    assert!((any_perpendicular(&Vector3::zeros()) - Vector3::x()).norm() <= 0.0);
}

/// `rotation_between(a, b)` is a rotation with `R a = b`, about an axis perpendicular to
/// both (so it moves along the great circle through them).
fn check_rotation_between(a: &Vector3<f64>, b: &Vector3<f64>) {
    let r = rotation_between(a, b);
    // exp: 2 ulps per entry; R^T R sums three products: 8 eps (see so3_laws).
    assert!((r.transpose() * r - Matrix3::identity()).amax() <= 8.0 * EPS);
    let e = (r * a - b).norm();
    // R a: the rotation's 2-ulp entries times a unit vector, plus a's and b's own
    // rounding: 8 eps. For nearly antipodal inputs this needs the axis to be
    // perpendicular to a to rounding, see `GreatCircleArc::between`.
    assert!(
        e <= 8.0 * EPS,
        "|R a - b| = {e:e}, angle {}",
        angle_between(a, b)
    );
    let arc = GreatCircleArc::between(a, b);
    assert!((arc.axis.norm() - 1.0).abs() <= 2.0 * EPS);
    assert!(
        arc.axis.dot(a).abs() <= 4.0 * EPS,
        "axis . a = {:e}",
        arc.axis.dot(a)
    );
    assert!((0.0..=PI).contains(&arc.angle));
    // The arc's end point is b, its midpoint is equidistant and on the unit sphere.
    assert!((arc.point(a, 1.0) - b).norm() <= 8.0 * EPS);
    let m = arc.point(a, 0.5);
    assert!((m.norm() - 1.0).abs() <= 8.0 * EPS);
    let (da, db) = (angle_between(a, &m), angle_between(&m, b));
    assert!((da - db).abs() <= 1e-14 * PI, "midpoint {da} vs {db}");
    assert!((arc.length(2.0) - 2.0 * arc.angle).abs() <= 0.0);
}

#[test]
fn rotation_between_generic_and_degenerate_directions() {
    let mut rng = StdRng::seed_from_u64(0x5200_0004);
    for _ in 0..300 {
        let a = sample_unit_vector(&mut rng);
        check_rotation_between(&a, &sample_unit_vector(&mut rng));
        // Equal: the identity, angle 0.
        check_rotation_between(&a, &a);
        assert!((rotation_between(&a, &a) - Matrix3::identity()).amax() <= 0.0);
        // Exactly antipodal: a half turn about a perpendicular axis.
        check_rotation_between(&a, &-a);
        assert!((GreatCircleArc::between(&a, &-a).angle - PI).abs() <= 0.0);
        // Nearly antipodal and nearly equal, down to 1e-12 off.
        for delta in [1e-4, 1e-8, 1e-12, 1e-15] {
            check_rotation_between(&a, &nearly_antipodal(&a, delta, &mut rng));
            let p = any_perpendicular(&a);
            check_rotation_between(&a, &(so3::exp(&(p * delta)) * a));
        }
    }
}

#[test]
fn geodesic_length_on_spheres_of_any_radius() {
    let mut rng = StdRng::seed_from_u64(0x5200_0005);
    for _ in 0..200 {
        let (a, b) = (sample_unit_vector(&mut rng), sample_unit_vector(&mut rng));
        let r: f64 = rng.random_range(0.1..10.0);
        let l = geodesic_length(&(a * r), &(b * r), r);
        // Exactly angle * radius, whatever the lengths of the arguments.
        assert!((l - angle_between(&a, &b) * r).abs() <= 4.0 * EPS * l.max(1.0));
        // Symmetric, at most pi r.
        assert!((l - geodesic_length(&b, &a, r)).abs() <= 4.0 * EPS * l.max(1.0));
        assert!(l <= PI * r * (1.0 + 2.0 * EPS));
    }
    // Antipodal points: half a great circle.
    assert!((geodesic_length(&Vector3::z(), &-Vector3::z(), 2.0) - 2.0 * PI).abs() <= 0.0);
}

/// Parallel transport along the shortest great circle: the tangent vector stays tangent
/// (at b), keeps its length and its angle with the direction of travel, and transport
/// back returns it; transporting the arc's own initial velocity gives its final velocity.
fn check_parallel_transport(a: &Vector3<f64>, b: &Vector3<f64>, v: &Vector3<f64>) {
    let w = parallel_transport(a, b, v);
    // Rotations preserve lengths and inner products: a few ulps of |v|.
    assert!((w.norm() - v.norm()).abs() <= 8.0 * EPS * v.norm());
    let tangency = w.dot(b).abs();
    assert!(
        tangency <= 16.0 * EPS * v.norm(),
        "w . b = {tangency:e}, angle {}",
        angle_between(a, b)
    );
    let arc = GreatCircleArc::between(a, b);
    let start = arc.axis.cross(a);
    let end = arc.axis.cross(b);
    // Transport of the initial velocity is the final velocity, and the angle to it is
    // kept (the great circle is a geodesic).
    assert!((parallel_transport(a, b, &start) - end).norm() <= 16.0 * EPS);
    assert!((w.dot(&end) - v.dot(&start)).abs() <= 16.0 * EPS * v.norm());
    let back = parallel_transport(b, a, &w);
    if angle_between(a, b) < PI - 1e-6 {
        // Back along the same arc (the reverse arc has the reverse axis): identity. Near
        // pi the shortest arc back may be a different great circle, so not checked there.
        assert!(
            (back - v).norm() <= 32.0 * EPS * v.norm(),
            "{:e}",
            (back - v).norm()
        );
    }
}

#[test]
fn parallel_transport_preserves_length_and_tangency() {
    let mut rng = StdRng::seed_from_u64(0x5200_0006);
    for _ in 0..300 {
        let a = sample_unit_vector(&mut rng);
        let p = any_perpendicular(&a);
        let q = a.cross(&p);
        let phi: f64 = rng.random_range(0.0..2.0 * PI);
        let v = (p * phi.cos() + q * phi.sin()) * rng.random_range(0.1..3.0);
        check_parallel_transport(&a, &sample_unit_vector(&mut rng), &v);
        check_parallel_transport(&a, &a, &v);
        assert!((parallel_transport(&a, &a, &v) - v).norm() <= 0.0);
        check_parallel_transport(&a, &-a, &v);
        for delta in [1e-4, 1e-8, 1e-12] {
            check_parallel_transport(&a, &nearly_antipodal(&a, delta, &mut rng), &v);
        }
    }
}

/// Holonomy: transporting around a geodesic triangle rotates a tangent vector by the
/// enclosed area (Gauss-Bonnet on the unit sphere). The octant triangle e1 -> e2 -> e3
/// encloses pi/2.
#[test]
fn holonomy_of_the_octant_triangle_is_its_area() {
    let (e1, e2, e3) = (Vector3::x(), Vector3::y(), Vector3::z());
    let v = e2;
    let w = parallel_transport(
        &e3,
        &e1,
        &parallel_transport(&e2, &e3, &parallel_transport(&e1, &e2, &v)),
    );
    // Back at e1, tangent, rotated about e1 by the area pi/2 (counter-clockwise).
    let turn = signed_angle(&v, &w, &e1);
    assert!((turn.abs() - FRAC_PI_2).abs() <= 8.0 * EPS, "turn {turn}");
}

fn proptest_config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5202),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn rotation_between_proptest(
        ax in -1.0f64..1.0, ay in -1.0f64..1.0, az in -1.0f64..1.0,
        bx in -1.0f64..1.0, by in -1.0f64..1.0, bz in -1.0f64..1.0,
    ) {
        let (a, b) = (Vector3::new(ax, ay, az), Vector3::new(bx, by, bz));
        prop_assume!(a.norm() > 1e-3 && b.norm() > 1e-3);
        let (a, b) = (a.normalize(), b.normalize());
        check_rotation_between(&a, &b);
        check_rotation_between(&a, &-a);
        let v = a.cross(&b);
        prop_assume!(v.norm() > 1e-6);
        check_parallel_transport(&a, &b, &v);
    }
}
