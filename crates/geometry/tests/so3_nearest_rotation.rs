//! `so3::nearest_rotation`: the orthogonal polar factor, against the SVD's `U V^T`, near
//! and far from SO(3); typed errors for reflections and singular or non-finite input.

#![allow(clippy::panic)] // test helpers outside #[test] fns
use chaplygin_geometry::GeometryError;
use chaplygin_geometry::so3::{self, nearest_rotation};
use nalgebra::{Matrix3, Vector3};

/// `U V^T` from nalgebra's SVD (an independent method; `det > 0` inputs only).
fn svd_polar(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        panic!("SVD of {m}");
    };
    u * v_t
}

fn assert_rotation(q: &Matrix3<f64>) {
    assert!(
        (q.transpose() * q - Matrix3::identity()).norm() <= 1e-15,
        "{q}"
    );
    assert!((q.determinant() - 1.0).abs() <= 1e-15, "{q}");
}

#[test]
fn a_rotation_and_a_nearby_matrix() {
    let r = so3::exp(&Vector3::new(0.3, -1.2, 0.4));
    let q = nearest_rotation(&r).expect("a rotation");
    assert!((q - r).norm() <= 4e-16, "{}", (q - r).norm());
    let e = Matrix3::new(0.3, -0.7, 0.1, 0.9, 0.2, -0.4, -0.5, 0.6, 0.8);
    for size in [1e-12, 1e-8, 1e-4, 1e-1] {
        let m = r + e * size;
        let q = nearest_rotation(&m).expect("near a rotation");
        assert_rotation(&q);
        assert!((q - svd_polar(&m)).norm() <= 1e-15, "{size}");
        // The nearest: no small rotation of it is nearer.
        let d = (m - q).norm();
        for w in [Vector3::x(), Vector3::y(), Vector3::z()] {
            for s in [1e-6, -1e-6] {
                assert!((m - so3::exp(&(w * s)) * q).norm() >= d);
            }
        }
    }
}

#[test]
fn far_from_rotations_the_polar_factor() {
    // m = A diag(s) B^T with rotations A, B has the nearest rotation A B^T exactly,
    // however far the singular values are from 1 (and at any overall scale).
    let a = so3::exp(&Vector3::new(-2.0, 0.5, 1.0));
    let b = so3::exp(&Vector3::new(0.1, 2.9, -0.3));
    let expected = a * b.transpose();
    for s in [
        [5.0, 1e-3, 2.0],
        [1.0, 1.0, 1e-12],
        [1e8, 1.0, 1e-8],
        [7.0, 7.0, 7.0],
    ] {
        for scale in [1.0, 1e300, 1e-300] {
            let m = a * Matrix3::from_diagonal(&Vector3::from(s)) * b.transpose() * scale;
            let q = nearest_rotation(&m).expect("det > 0");
            assert_rotation(&q);
            // The polar factor's condition number is ~1 / (s_2 + s_3) relative to m.
            let bound = 1e-14 * (s[0] / (s[1] + s[2]).min(s[0] + s[1])).max(1.0);
            assert!((q - expected).norm() <= bound, "{s:?} x {scale:e}: {q}");
        }
    }
}

#[test]
fn reflections_and_singular_matrices_are_typed_errors() {
    let flip = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    let r = so3::exp(&Vector3::new(0.3, -1.2, 0.4));
    for (m, det) in [
        (flip, -1.0),
        (r * flip * 2.0, -8.0),
        (-Matrix3::identity(), -1.0),
    ] {
        match nearest_rotation(&m) {
            Err(GeometryError::Reflection { determinant }) => {
                assert!((determinant - det).abs() <= 1e-14, "{determinant}");
            }
            other => panic!("{m}: {other:?}"),
        }
    }
    let rank_two = Matrix3::new(1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0, 1.0);
    let mut nan = Matrix3::identity();
    nan[(1, 2)] = f64::NAN;
    let mut inf = Matrix3::identity();
    inf[(0, 0)] = f64::INFINITY;
    for m in [Matrix3::zeros(), rank_two, nan, inf] {
        assert!(
            matches!(
                nearest_rotation(&m),
                Err(GeometryError::SingularMatrix { .. })
            ),
            "{m}"
        );
    }
}
