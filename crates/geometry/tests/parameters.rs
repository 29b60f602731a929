//! Surface constructors refuse invalid parameters with typed errors that carry the
//! offending value: zero, negative, NaN and infinite lengths, a torus that is not a ring
//! torus (minor >= major), zero or non-finite plane normals and non-finite points.

use chaplygin_geometry::{Cylinder, Ellipsoid, GeometryError, Hyperboloid, Plane, Sphere, Torus};
use nalgebra::Vector3;

const BAD_LENGTHS: [f64; 6] = [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

/// `e` is `InvalidParameter` for `surface`/`parameter` with `value` (NaN-aware).
fn is_invalid(e: &GeometryError, surface: &str, parameter: &str, value: f64) -> bool {
    match e {
        GeometryError::InvalidParameter {
            surface: s,
            parameter: p,
            value: v,
            ..
        } => *s == surface && *p == parameter && (v.to_bits() == value.to_bits()),
        _ => false,
    }
}

#[test]
fn lengths_must_be_finite_and_positive() {
    for bad in BAD_LENGTHS {
        let e = Sphere::centered(bad).unwrap_err();
        assert!(is_invalid(&e, "sphere", "radius", bad), "{e:?}");
        let e = Sphere::new(Vector3::new(1.0, 2.0, 3.0), bad).unwrap_err();
        assert!(is_invalid(&e, "sphere", "radius", bad), "{e:?}");
        let e = Hyperboloid::new(bad).unwrap_err();
        assert!(is_invalid(&e, "hyperboloid", "waist", bad), "{e:?}");
        let e = Cylinder::new(bad).unwrap_err();
        assert!(is_invalid(&e, "cylinder", "radius", bad), "{e:?}");
        let e = Torus::new(bad, 1.0).unwrap_err();
        assert!(is_invalid(&e, "torus", "major_radius", bad), "{e:?}");
        let e = Torus::new(5.0, bad).unwrap_err();
        assert!(is_invalid(&e, "torus", "minor_radius", bad), "{e:?}");
        for (i, name) in ["semi_axes[0]", "semi_axes[1]", "semi_axes[2]"]
            .iter()
            .enumerate()
        {
            let mut axes = [1.0, 2.0, 3.0];
            axes[i] = bad;
            let e = Ellipsoid::new(axes).unwrap_err();
            assert!(is_invalid(&e, "ellipsoid", name, bad), "{e:?}");
        }
    }
}

#[test]
fn torus_must_be_a_ring_torus() {
    // minor = major is the horn torus (the tube touches the axis, grad phi = 0 there),
    // minor > major the spindle torus (self-intersecting): both refused.
    for minor in [5.0, 5.000_000_1, 7.0] {
        let e = Torus::new(5.0, minor).unwrap_err();
        assert!(is_invalid(&e, "torus", "minor_radius", minor), "{e:?}");
        assert!(e.to_string().contains("< major_radius"), "{e}");
    }
    // Just below is accepted.
    assert!(Torus::new(5.0, 4.999_999_9).is_ok());
}

#[test]
fn plane_normal_must_be_non_zero_and_finite() {
    let p = Vector3::new(1.0, 2.0, 3.0);
    for normal in [
        Vector3::zeros(),
        Vector3::new(-0.0, 0.0, -0.0),
        Vector3::new(f64::NAN, 0.0, 1.0),
        Vector3::new(0.0, f64::INFINITY, 1.0),
    ] {
        match Plane::new(p, normal).unwrap_err() {
            GeometryError::DegenerateVector { what, value } => {
                assert!(what == "plane normal");
                assert!(
                    value
                        .iter()
                        .zip(normal.iter())
                        .all(|(a, b)| a.to_bits() == b.to_bits())
                );
            }
            other => panic!("normal {normal:?}: expected DegenerateVector, got {other:?}"),
        }
    }
    // Finite non-zero normals whose norm would overflow or underflow are fine: they
    // are rescaled before normalising (to an ulp).
    let plane = Plane::new(p, Vector3::new(1e300, 1e300, 0.0)).unwrap();
    let diag = Vector3::new(1.0, 1.0, 0.0).normalize();
    assert!((plane.unit_normal() - diag).norm() <= 2.0 * f64::EPSILON);
    let plane = Plane::new(p, Vector3::new(0.0, 0.0, 1e-300)).unwrap();
    assert!((plane.unit_normal() - Vector3::z()).norm() <= 0.0);
}

#[test]
fn points_and_centres_must_be_finite() {
    let nan = Vector3::new(0.0, f64::NAN, 0.0);
    assert!(matches!(
        Plane::new(nan, Vector3::z()),
        Err(GeometryError::DegenerateVector {
            what: "plane point",
            ..
        })
    ));
    assert!(matches!(
        Sphere::new(nan, 1.0),
        Err(GeometryError::DegenerateVector {
            what: "sphere center",
            ..
        })
    ));
    assert!(matches!(
        Sphere::new(Vector3::new(f64::INFINITY, 0.0, 0.0), 1.0),
        Err(GeometryError::DegenerateVector {
            what: "sphere center",
            ..
        })
    ));
}

#[test]
fn messages_carry_the_numbers() {
    let e = Torus::new(2.0, -0.5).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("torus") && msg.contains("minor_radius") && msg.contains("-0.5"),
        "{msg}"
    );
    let e = Plane::new(Vector3::zeros(), Vector3::zeros()).unwrap_err();
    assert!(e.to_string().contains("[0, 0, 0]"), "{e}");
}

#[test]
fn valid_parameters_are_kept() {
    let t = Torus::new(5.0, 2.0).unwrap();
    assert!(
        t.major_radius().to_bits() == 5f64.to_bits()
            && t.minor_radius().to_bits() == 2f64.to_bits()
    );
    let e = Ellipsoid::new([1.0, 2.0, 3.0]).unwrap();
    assert!((e.semi_axes() - Vector3::new(1.0, 2.0, 3.0)).norm() <= 0.0);
    let p = Plane::new(Vector3::zeros(), Vector3::new(0.0, 3.0, 4.0)).unwrap();
    // Normalised: (0, 0.6, 0.8) to an ulp.
    assert!((p.unit_normal() - Vector3::new(0.0, 0.6, 0.8)).norm() <= 2.0 * f64::EPSILON);
    assert!(Hyperboloid::unit().waist().to_bits() == 1f64.to_bits());
}

/// Lengths outside `[MIN_LENGTH, MAX_LENGTH]` are refused: their squares or cubes would
/// overflow or flush to zero in the closed forms, and `n`, `N` would be silently wrong.
#[test]
fn lengths_must_stay_within_the_float_range() {
    use chaplygin_geometry::surfaces::{MAX_LENGTH, MIN_LENGTH};
    for bad in [
        MAX_LENGTH * 1.000_001,
        1e200,
        MIN_LENGTH / 1.000_001,
        1e-200,
        5e-324,
    ] {
        let e = Sphere::centered(bad).unwrap_err();
        assert!(is_invalid(&e, "sphere", "radius", bad), "{e:?}");
        let e = Torus::new(bad, bad / 2.0).unwrap_err();
        assert!(is_invalid(&e, "torus", "major_radius", bad), "{e:?}");
    }
    assert!(Sphere::centered(MAX_LENGTH).is_ok());
    assert!(Sphere::centered(MIN_LENGTH).is_ok());
}

/// A surface's `x -> (n(x), N(x))`.
type ClosedForm = Box<dyn Fn(&Vector3<f64>) -> (Vector3<f64>, nalgebra::Matrix3<f64>)>;

/// The scaling law at both ends of the length range: the surface scaled by `L` has, at
/// `L p`, the normal it has at `p` and the shape operator `N(p) / L`. Checked for every
/// built-in with a length, at `L = 2 MIN_LENGTH` and `MAX_LENGTH / 2`, to 1e-12 relative
/// (a few roundings of the closed forms; a flushed or overflowed `rho^3` would be off
/// by O(1)).
#[test]
fn closed_forms_scale_at_the_ends_of_the_length_range() {
    use chaplygin_geometry::Surface;
    use chaplygin_geometry::surfaces::{MAX_LENGTH, MIN_LENGTH};
    let at = |l: f64| -> Vec<(ClosedForm, Vector3<f64>)> {
        let sphere = Sphere::centered(l).unwrap();
        let torus = Torus::new(2.0 * l, l).unwrap();
        let hyperboloid = Hyperboloid::new(l).unwrap();
        let ellipsoid = Ellipsoid::new([2.0 * l, l, 0.5 * l]).unwrap();
        let cylinder = Cylinder::new(l).unwrap();
        let (u, v) = (0.7_f64, 2.1_f64);
        let s3 = 1.0 / 3.0_f64.sqrt();
        vec![
            (
                Box::new(move |x| sphere.normal_and_jacobian(x)),
                Vector3::new(s3, s3, s3) * l,
            ),
            (
                Box::new(move |x| torus.normal_and_jacobian(x)),
                Torus::new(2.0, 1.0).unwrap().point(u, v) * l,
            ),
            (
                Box::new(move |x| hyperboloid.normal_and_jacobian(x)),
                Vector3::new(2.0_f64.sqrt() * u.cos(), 2.0_f64.sqrt() * u.sin(), 1.0) * l,
            ),
            (
                Box::new(move |x| ellipsoid.normal_and_jacobian(x)),
                Vector3::new(2.0 * u.cos() * v.sin(), u.sin() * v.sin(), 0.5 * v.cos()) * l,
            ),
            (
                Box::new(move |x| cylinder.normal_and_jacobian(x)),
                Vector3::new(u.cos(), u.sin(), 3.0) * l,
            ),
        ]
    };
    let unit = at(1.0);
    // Every length of every surface (from l / 2 to 2 l) inside the range.
    for l in [2.0 * MIN_LENGTH, MAX_LENGTH / 2.0] {
        let scaled = at(l);
        assert_eq!(scaled.len(), unit.len());
        for ((f1, p1), (fl, pl)) in unit.iter().zip(&scaled) {
            let (n1, big_n1) = f1(p1);
            let (nl, big_nl) = fl(pl);
            assert!((nl - n1).norm() <= 1e-12, "L = {l:e}: n {nl} vs {n1}");
            let scale = big_n1.norm();
            assert!(
                (big_nl * l - big_n1).norm() <= 1e-12 * scale,
                "L = {l:e}: N L {} vs {big_n1}",
                big_nl * l
            );
        }
    }
}
