//! A law-checking suite for `so3` (in the style of sophus-rs): one function,
//! [`check_so3_laws`], states every identity exp/log/Jacobians must satisfy at a rotation
//! vector `w`, and is run over an example set (angles at and around every branch switch,
//! near 0 and near pi, along coordinate and random axes), over seeded random vectors and
//! under proptest.
//!
//! # Jacobian convention (derived here, checked by finite differences below)
//! For a small `d`, `exp(w + d) = exp(Jl(w) d) exp(w) + O(|d|^2) = exp(w) exp(Jr(w) d)
//! + O(|d|^2)`. Differentiating `s -> exp(w + s v)` at `s = 0` therefore gives
//!
//!   d/ds exp(w + s v) = S(Jl(w) v) exp(w) = exp(w) S(Jr(w) v).
//!
//! Since `exp(w) S(u) exp(w)^T = S(exp(w) u)`, the two agree iff `Jl(w) = exp(w) Jr(w)`;
//! `Jr(w) = Jl(-w)` follows from `exp(-w) = exp(w)^T`. The inverse of the left Jacobian
//! is the derivative of `log` under left perturbation:
//! `log(exp(s u) exp(w)) = w + s Jl(w)^-1 u + O(s^2)` for `|w| < pi`.

use chaplygin_geometry::sample::sample_unit_vector;
use chaplygin_geometry::so3::{self, LOG_SYMMETRIC_COS, SERIES_ANGLE, hat, vee};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, RngSeed};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

const EPS: f64 = f64::EPSILON;

/// Largest absolute entry of a matrix.
fn max_abs(m: &Matrix3<f64>) -> f64 {
    m.amax()
}

/// 4th-order central difference of `s -> f(s)` at 0 with step `h`:
/// `(-f(2h) + 8 f(h) - 8 f(-h) + f(-2h)) / (12 h)`. Truncation `h^4 |f^(5)| / 30`,
/// rounding `(18 / 12h) * (rounding of f)`.
fn central_difference<F: Fn(f64) -> Matrix3<f64>>(f: F, h: f64) -> Matrix3<f64> {
    (-f(2.0 * h) + f(h) * 8.0 - f(-h) * 8.0 + f(-2.0 * h)) / (12.0 * h)
}

/// The same for a vector-valued `f`.
fn central_difference_vec<F: Fn(f64) -> Vector3<f64>>(f: F, h: f64) -> Vector3<f64> {
    (-f(2.0 * h) + f(h) * 8.0 - f(-h) * 8.0 + f(-2.0 * h)) / (12.0 * h)
}

/// Finite-difference step: with `h = 1e-3` the truncation `h^4/30 |f^(5)|` is `3e-14`
/// times the fifth derivative (of size `|v|^5 <= 1` up to small factors), and the
/// rounding `18/(12 h) * 4e-16 = 6e-13`; see [`FD_TOLERANCE`].
const FD_STEP: f64 = 1e-3;

/// Twice the rounding bound `6e-13` of [`central_difference`] at [`FD_STEP`] (entries of
/// exp are at most 1 and carry about 2 ulps), plus the `3e-14`-sized truncation.
const FD_TOLERANCE: f64 = 1.5e-12;

/// Every law of exp/log/Jacobians at `w`, with the error of each printed on failure.
fn check_so3_laws(w: &Vector3<f64>) {
    let t = w.norm();
    let r = so3::exp(w);
    let id = Matrix3::identity();

    // exp lands in SO(3). Each entry of R is within 2 ulps (4.4e-16) of the exact value
    // (tests/so3_reference.rs); an entry of R^T R sums three products, so its error is at
    // most 2 * 4.4e-16 * sum_k |R_kj| <= 2 * 4.4e-16 * sqrt(3) = 1.5e-15 plus the rounding
    // of the product itself (~2 ulps): 8 eps = 1.8e-15. det R likewise.
    let orth = max_abs(&(r.transpose() * r - id));
    assert!(orth <= 8.0 * EPS, "|R^T R - I| = {orth:e} at w = {w:?}");
    let det = (r.determinant() - 1.0).abs();
    assert!(det <= 8.0 * EPS, "|det R - 1| = {det:e} at w = {w:?}");

    // exp(w) fixes its axis: R w = w (entries of R are <= 1 and accurate to ~2 ulps, so
    // the error is a few ulps of |w|).
    let fix = (r * w - w).norm();
    assert!(
        fix <= 8.0 * EPS * t.max(f64::MIN_POSITIVE),
        "|R w - w| = {fix:e} at {w:?}"
    );

    // hat/vee and the adjoint identity exp(R u) = R exp(u) R^T for a fixed u.
    let u = Vector3::new(0.3, -0.2, 0.7);
    assert!(
        (vee(&hat(w)) - w).norm() <= 0.0,
        "vee(hat(w)) != w at {w:?}"
    );
    let adj = max_abs(&(so3::exp(&(r * u)) - r * so3::exp(&u) * r.transpose()));
    // Two products of three rotations (entries <= 1): ~10 ulps.
    assert!(
        adj <= 16.0 * EPS,
        "|exp(Ru) - R exp(u) R^T| = {adj:e} at {w:?}"
    );

    // exp(-w) = exp(w)^T bit for bit: the S(w)^2 and a a^T parts are formed entry by
    // entry from commutative products, and only the sign of the S(w) part flips.
    assert!(max_abs(&(so3::exp(&-w) - r.transpose())) <= 0.0);

    // log(exp(w)) = w. Away from pi the relative error is at most 1e-14 (the brief's
    // target; measured at most ~1e-15, see `measured_accuracy`). Within 1e-3 of pi the
    // same absolute bound 1e-14 * pi holds; at pi itself (|w| within rounding of pi) the
    // sign of the axis is arbitrary, so w and w - 2 pi w/|w| are both accepted.
    let l = so3::log(&r);
    if t <= PI {
        let err = (l - w).norm();
        let err_antipode = if t > 0.0 {
            (l - (w - w * (2.0 * PI / t))).norm()
        } else {
            err
        };
        if t <= PI - 1e-3 {
            assert!(
                err <= 1e-14 * t,
                "|log(exp(w)) - w| = {err:e} = {:e} relative at |w| = {t}",
                err / t
            );
        } else {
            assert!(
                err.min(err_antipode) <= 1e-14 * PI,
                "|log(exp(w)) - w| = {err:e} (antipode {err_antipode:e}) at |w| = {t}"
            );
        }
    }
    assert!(
        l.norm() <= PI * (1.0 + 2.0 * EPS),
        "|log| = {} > pi",
        l.norm()
    );
    // exp(log(R)) = R for every angle, including |w| > pi.
    let back = max_abs(&(so3::exp(&l) - r));
    assert!(
        back <= 8.0 * EPS,
        "|exp(log R) - R| = {back:e} at |w| = {t}"
    );

    // Jacobians: Jr(w) = Jl(-w) = Jl(w)^T; Jl(w) = exp(w) Jr(w); Jl w = w.
    let jl = so3::left_jacobian(w);
    let jr = so3::right_jacobian(w);
    assert!(max_abs(&(jr - so3::left_jacobian(&-w))) <= 0.0);
    // Jl^T differs from Jl(-w) only by the sign of the S(w) term: bit-for-bit.
    assert!(max_abs(&(jr - jl.transpose())) <= 0.0);
    // R Jr: products of entries <= 1 (|Jr| entries <= 1 + t/2 + t^2/6 < 4 at t <= pi).
    let lr = max_abs(&(jl - r * jr));
    assert!(
        lr <= 16.0 * EPS * (1.0 + t * t),
        "|Jl - R Jr| = {lr:e} at |w| = {t}"
    );
    let jw = (jl * w - w).norm();
    assert!(
        jw <= 8.0 * EPS * t.max(f64::MIN_POSITIVE),
        "|Jl w - w| = {jw:e}"
    );

    // Inverses (valid for |w| < 2 pi; the example set stays below 2 pi - 0.5, where
    // |Jl^-1| <= ~10): Jl Jl^-1 = I, Jr Jr^-1 = I, to ~10 ulps times the size of the
    // entries (<= 1 + t/2 + t^2 D(t)).
    if t < 2.0 * PI - 0.5 {
        let jli = so3::left_jacobian_inverse(w);
        let jri = so3::right_jacobian_inverse(w);
        let size = 1.0 + t * t;
        let e1 = max_abs(&(jl * jli - id));
        let e2 = max_abs(&(jr * jri - id));
        let e3 = max_abs(&(jli * jl - id));
        assert!(
            e1 <= 16.0 * EPS * size,
            "|Jl Jl^-1 - I| = {e1:e} at |w| = {t}"
        );
        assert!(
            e2 <= 16.0 * EPS * size,
            "|Jr Jr^-1 - I| = {e2:e} at |w| = {t}"
        );
        assert!(
            e3 <= 16.0 * EPS * size,
            "|Jl^-1 Jl - I| = {e3:e} at |w| = {t}"
        );
        assert!(max_abs(&(jri - so3::left_jacobian_inverse(&-w))) <= 0.0);
    }

    // Finite differences of exp along each basis direction v:
    // d/ds exp(w + s v) = S(Jl v) exp(w) = exp(w) S(Jr v).
    for i in 0..3 {
        let v = Vector3::ith(i, 1.0);
        let fd = central_difference(|s| so3::exp(&(w + v * s)), FD_STEP);
        let left = hat(&(jl * v)) * r;
        let right = r * hat(&(jr * v));
        let el = max_abs(&(fd - left));
        let er = max_abs(&(fd - right));
        assert!(
            el <= FD_TOLERANCE,
            "d exp vs S(Jl v) R: {el:e} at w = {w:?}, v = e{i}"
        );
        assert!(
            er <= FD_TOLERANCE,
            "d exp vs R S(Jr v): {er:e} at w = {w:?}, v = e{i}"
        );
    }

    // Finite differences of log under left and right perturbation give the inverses:
    // log(exp(s v) R) = w + s Jl^-1 v, log(R exp(s v)) = w + s Jr^-1 v. The stencil
    // reaches |w| + 2h, so this needs |w| + 2h < pi (log jumps at pi).
    if t + 2.0 * FD_STEP < PI - 1e-3 {
        let jli = so3::left_jacobian_inverse(w);
        let jri = so3::right_jacobian_inverse(w);
        for i in 0..3 {
            let v = Vector3::ith(i, 1.0);
            let fdl = central_difference_vec(|s| so3::log(&(so3::exp(&(v * s)) * r)), FD_STEP);
            let fdr = central_difference_vec(|s| so3::log(&(r * so3::exp(&(v * s)))), FD_STEP);
            // log is accurate to ~1e-15 |w| (see above), and its derivatives grow like
            // 1/sin(t/2)-ish towards pi; 4e-12 is the same rounding budget as
            // FD_TOLERANCE with log's extra ~2x rounding, bounded here by t < pi - 3e-3.
            let el = (fdl - jli * v).norm();
            let er = (fdr - jri * v).norm();
            let tol = 4.0 * FD_TOLERANCE * (1.0 + t);
            assert!(
                el <= tol,
                "d log (left) vs Jl^-1 v: {el:e} at w = {w:?}, v = e{i}"
            );
            assert!(
                er <= tol,
                "d log (right) vs Jr^-1 v: {er:e} at w = {w:?}, v = e{i}"
            );
        }
    }
}

/// The angles every example axis is tried at: 0, the Taylor range, both sides of the
/// series switch at 0.5 (and of the sinc(t/2) switch at 1), pi/2, both sides of the log
/// branch switch at 2 pi / 3, and the approach to pi.
fn example_angles() -> Vec<f64> {
    let log_switch = LOG_SYMMETRIC_COS.acos(); // 2 pi / 3
    vec![
        0.0,
        1e-300,
        1e-100,
        1e-12,
        1e-8,
        1e-4,
        0.1,
        SERIES_ANGLE * (1.0 - 1e-12),
        SERIES_ANGLE,
        SERIES_ANGLE * (1.0 + 1e-12),
        0.7,
        1.0 - 1e-12,
        1.0,
        1.0 + 1e-12,
        PI / 2.0,
        log_switch * (1.0 - 1e-12),
        log_switch,
        log_switch * (1.0 + 1e-12),
        2.5,
        3.0,
        PI - 1e-3,
        PI - 1e-4,
        PI - 1e-8,
        PI - 1e-12,
        PI,
        // Beyond pi, for exp, exp(log) and the Jacobians.
        4.0,
        5.5,
        8.0,
    ]
}

fn example_axes() -> Vec<Vector3<f64>> {
    let mut axes = vec![
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
        Vector3::new(1.0, 1.0, 1.0).normalize(),
        Vector3::new(1.0, -2.0, 3.0).normalize(),
        Vector3::new(1e-9, 1.0, -1e-9).normalize(),
    ];
    let mut rng = StdRng::seed_from_u64(0x5033_0001);
    axes.extend((0..5).map(|_| sample_unit_vector(&mut rng)));
    axes
}

#[test]
fn so3_laws_on_the_example_set() {
    for axis in example_axes() {
        for t in example_angles() {
            check_so3_laws(&(axis * t));
        }
    }
}

#[test]
fn so3_laws_on_seeded_random_vectors() {
    let mut rng = StdRng::seed_from_u64(0x5033_0002);
    for _ in 0..500 {
        let t: f64 = rng.random_range(0.0..PI);
        check_so3_laws(&(sample_unit_vector(&mut rng) * t));
    }
    // Non-unit-direction generation: components uniform in a cube (|w| up to 3.4 > pi).
    for _ in 0..500 {
        let w = Vector3::from_fn(|_, _| rng.random_range(-2.0..2.0));
        check_so3_laws(&w);
    }
}

/// Both sides of every branch switch give the same value of every map, to the accuracy of
/// the maps themselves: crossing t = 0.5 (series of sinc, (t - sin)/t^3 and the inverse
/// coefficient; exp's switch to the unit-axis form), t = 1 (sinc(t/2)) and t = 2 pi / 3
/// (log). The two sides are `|w| = t (1 -+ 4 eps)`: the rounding of `axis * t` moves
/// `|w|` by at most ~2 eps relative, so each really lies on its side (asserted).
#[test]
fn branch_switches_are_continuous() {
    let mut rng = StdRng::seed_from_u64(0x5033_0003);
    let sides = |axis: &Vector3<f64>, t: f64| {
        let (lo, hi) = (
            axis * (t * (1.0 - 4.0 * EPS)),
            axis * (t * (1.0 + 4.0 * EPS)),
        );
        assert!(lo.norm() < t && hi.norm() > t, "not across {t}");
        (lo, hi)
    };
    for _ in 0..200 {
        let axis = sample_unit_vector(&mut rng);
        for t in [SERIES_ANGLE, 2.0 * SERIES_ANGLE] {
            let (lo, hi) = sides(&axis, t);
            let dt = hi.norm() - lo.norm();
            for (name, f) in [
                ("exp", so3::exp as fn(&Vector3<f64>) -> Matrix3<f64>),
                ("Jl", so3::left_jacobian),
                ("Jr", so3::right_jacobian),
                ("Jl^-1", so3::left_jacobian_inverse),
                ("Jr^-1", so3::right_jacobian_inverse),
            ] {
                // Every entry of these maps changes by at most 1 per unit of |w| along a
                // ray at t <= 1 (d/dt of cos, sin, t B(t), t^2 C(t), t/2, t^2 D(t)), so
                // the true change is <= dt; each side adds its own rounding of <= 2 ulps
                // of entries <= 2 (4 eps each).
                let d = max_abs(&(f(&lo) - f(&hi)));
                let tol = dt + 8.0 * EPS;
                assert!(d <= tol, "{name} jumps by {d:e} > {tol:e} at t = {t}");
            }
        }
        let t = LOG_SYMMETRIC_COS.acos();
        let (lo, hi) = sides(&axis, t);
        let (rlo, rhi) = (so3::exp(&lo), so3::exp(&hi));
        // Make sure the two rotations really fall on the two sides of log's switch.
        assert!(0.5 * (rlo.trace() - 1.0) > LOG_SYMMETRIC_COS);
        assert!(0.5 * (rhi.trace() - 1.0) <= LOG_SYMMETRIC_COS);
        // log is the identity along the ray, so the true change is |hi - lo| = dt; each
        // side's error is <= 7e-16 relative (`measured_accuracy`), i.e. <= 1.5e-15 at
        // |w| = 2.09.
        let d = (so3::log(&rlo) - so3::log(&rhi)).norm();
        let tol = (hi - lo).norm() + 3e-15;
        assert!(d <= tol, "log jumps by {d:e} > {tol:e} at 2 pi / 3");
    }
}

/// Measured accuracy of log(exp(w)) (printed with `--nocapture`), asserted at the figures
/// quoted in `docs/geometry.md`.
#[test]
fn measured_accuracy() {
    let mut rng = StdRng::seed_from_u64(0x5033_0004);
    let bands: [(f64, f64); 5] = [
        (1e-10, 1e-4),
        (1e-4, SERIES_ANGLE),
        (SERIES_ANGLE, 2.0),
        (2.0, PI - 1e-3),
        (PI - 1e-3, PI - 1e-12),
    ];
    for (lo, hi) in bands {
        let mut worst_rel: f64 = 0.0;
        let mut worst_exp: f64 = 0.0;
        for _ in 0..20_000 {
            // Log-uniform angles in the band, so both ends are exercised.
            let t = if lo > 0.0 && hi / lo > 10.0 {
                (lo.ln() + rng.random::<f64>() * (hi.ln() - lo.ln())).exp()
            } else {
                rng.random_range(lo..hi)
            };
            let w = sample_unit_vector(&mut rng) * t;
            let r = so3::exp(&w);
            worst_rel = worst_rel.max((so3::log(&r) - w).norm() / t);
            worst_exp = worst_exp.max(max_abs(&(r - *Rotation3::new(w).matrix())));
        }
        println!(
            "|w| in [{lo:e}, {hi:e}]: max |log(exp w) - w| / |w| = {worst_rel:.2e}, \
             max |exp(w) - nalgebra| = {worst_exp:.2e}"
        );
        // docs/geometry.md quotes the measured maxima (<= 7e-16 in every band, 5.6e-16
        // against nalgebra); asserted at 1e-15 (4.5 ulps), the figure the docs promise.
        assert!(worst_rel <= 1e-15, "band [{lo}, {hi}]: {worst_rel:e}");
    }
}

/// Against nalgebra's independent implementation: `Rotation3::new(w)` (Rodrigues with
/// sin and cos of the angle) and `scaled_axis()` (acos of the trace, axis from the skew
/// part).
#[test]
fn agrees_with_nalgebra() {
    let mut rng = StdRng::seed_from_u64(0x5033_0005);
    for _ in 0..2000 {
        let t: f64 = rng.random_range(0.0..4.0 * PI);
        let w = sample_unit_vector(&mut rng) * t;
        let ours = so3::exp(&w);
        let theirs = *Rotation3::new(w).matrix();
        // Both are Rodrigues evaluations with entries <= 1 and a handful of roundings
        // each (nalgebra forms 1 - cos t, we form sinc(t/2)^2/2): a few ulps apart.
        let d = max_abs(&(ours - theirs));
        assert!(d <= 4.0 * EPS, "exp vs Rotation3::new: {d:e} at |w| = {t}");
    }
    for _ in 0..2000 {
        let t: f64 = rng.random_range(0.1..3.0);
        let w = sample_unit_vector(&mut rng) * t;
        let r = Rotation3::new(w);
        let ours = so3::log(r.matrix());
        let theirs = r.scaled_axis();
        // nalgebra's angle is acos((tr R - 1)/2): an error of ~2 ulps in the trace becomes
        // 2 eps / sin(t) in the angle; its axis, from the skew part alone, is off by
        // ~eps / sin(t) too. Ours is ~1e-16 relative. 8 eps / sin t covers both.
        let tol = 8.0 * EPS / t.sin() * t.max(1.0);
        let d = (ours - theirs).norm();
        assert!(d <= tol, "log vs scaled_axis: {d:e} > {tol:e} at |w| = {t}");
    }
}

/// At exactly the antipodal case: log of a half-turn returns a vector of length pi along
/// the axis (either sign), never NaN, and exp of it gives the matrix back.
#[test]
fn half_turns() {
    for axis in example_axes() {
        // The exact half-turn matrix 2 a a^T - I (no rounding of pi involved).
        let r = axis * axis.transpose() * 2.0 - Matrix3::identity();
        let l = so3::log(&r);
        assert!(l.iter().all(|c| c.is_finite()));
        // |l| = atan2(|vee R|, -1 + O(eps)) = pi to an ulp.
        assert!((l.norm() - PI).abs() <= 4.0 * EPS, "|log| = {}", l.norm());
        // The axis comes from the symmetric part, accurate to a few ulps.
        let along = l.normalize().dot(&axis).abs();
        assert!(
            (along - 1.0).abs() <= 4.0 * EPS,
            "axis off by {}",
            1.0 - along
        );
        let back = max_abs(&(so3::exp(&l) - r));
        assert!(back <= 8.0 * EPS, "|exp(log R) - R| = {back:e}");
    }
}

fn proptest_config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5033),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(proptest_config())]

    /// The laws at arbitrary rotation vectors of length up to pi (log's range) and a bit
    /// beyond (exp, Jacobians).
    #[test]
    fn so3_laws_proptest(
        x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, t in 0.0f64..3.5,
    ) {
        let w = Vector3::new(x, y, z);
        prop_assume!(w.norm() > 1e-3);
        check_so3_laws(&(w.normalize() * t));
    }

    /// Small angles, log-uniform down to 1e-12, where the Taylor branches are in use.
    #[test]
    fn so3_laws_small_angles(
        x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, e in -12.0f64..0.0,
    ) {
        let w = Vector3::new(x, y, z);
        prop_assume!(w.norm() > 1e-3);
        check_so3_laws(&(w.normalize() * 10f64.powf(e)));
    }
}
