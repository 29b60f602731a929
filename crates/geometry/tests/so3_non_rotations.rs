//! `so3::log` on matrices that are not rotations (fuzz finding so3-1, docs/reliability.md):
//! every finite input gives a finite rotation vector with `|w| <= pi`.

use chaplygin_geometry::so3;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

fn assert_valid(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = so3::log(r);
    assert!(
        w.iter().all(|x| x.is_finite()) && w.norm() <= PI * (1.0 + 4.0 * f64::EPSILON),
        "log({r}) = {w}"
    );
    w
}

/// Finding so3-1: entries of 1e300 overflowed the trace and the symmetric part: NaN.
#[test]
fn huge_entries_give_a_finite_log() {
    let r = Matrix3::new(1e300, 2.0, 5.0, -1e300, 3.0, 6.0, 1.0, 4.0, 7.0);
    assert_valid(&r);
    // a rotation scaled by 1e300 is that rotation (the nearest rotation ignores scale)
    let w0 = Vector3::new(0.3, -1.2, 0.4);
    let w = assert_valid(&(so3::exp(&w0) * 1e300));
    // 1e-15: the SVD of a rotation returns it to a few ulps
    assert!((w - w0).norm() <= 1e-15 * 4.0, "{w} vs {w0}");
}

/// `|vee R| > 1` (the asin branch would be NaN) and other matrices far from SO(3).
#[test]
fn far_from_rotations_the_log_is_finite() {
    let cases = [
        Matrix3::zeros(),
        Matrix3::identity() * 5.0 + so3::hat(&Vector3::new(3.0, 0.0, 0.0)),
        Matrix3::identity() * -7.0,
        Matrix3::from_element(1.0),
        Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-300),
        Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
        Matrix3::new(
            1e308, 1e308, -1e308, 1e308, -1e308, 1e308, -1e308, 1e308, 1e308,
        ),
        Matrix3::new(f64::MIN_POSITIVE, 0.0, 0.0, 0.0, 5e-324, 0.0, 0.0, 0.0, 1.0),
    ];
    for r in &cases {
        assert_valid(r);
    }
    // deterministic pseudo-random matrices over 600 decades of scale
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..10_000 {
        let e = (next() * 600.0 - 300.0).round() as i32;
        let r = Matrix3::from_fn(|_, _| (2.0 * next() - 1.0) * 10f64.powi(e));
        assert_valid(&r);
    }
}

/// Non-finite input stays non-finite (it is not silently turned into a rotation).
#[test]
fn non_finite_input_is_not_hidden() {
    let mut r = Matrix3::identity();
    r[(1, 2)] = f64::NAN;
    assert!(so3::log(&r).iter().any(|x| !x.is_finite()));
}
