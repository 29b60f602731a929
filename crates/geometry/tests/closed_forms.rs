//! The closed forms of `n` and `N = dn/dx` that the built-ins override (the thesis's
//! (3.18)-(3.19) and (3.24)-(3.25), `x / R` and `I / R` for the sphere, ...) against the
//! generic derivation from `phi` alone, `N = (I - n n^T) Hess(phi) / |grad phi|`
//! (`normal_and_jacobian_from_derivatives` on the jet-derived gradient and Hessian).
//!
//! As ERRATA ("N = dn/dx") explains, a closed form is the exact Jacobian of its *own*
//! extension of `n` off `M`, so the two `N` may differ along `n`; what must agree is `n`
//! itself and `N t` for tangent `t`, which is all the dynamics on Q use. Both halves of
//! that statement are tested: agreement on the tangent plane, and each `N` being the
//! finite-difference Jacobian of its own normal field in *every* direction.
//!
//! Tolerances are per point, from the two error sources: rounding (a few ulps of the
//! entries, `|n| = 1`, `|N| ~ 1 / scale`) and the sample point lying on `M` only to
//! rounding (`|phi(x)| ~ 1e-15`): off `M` the two extensions differ by `O(|phi| /
//! |grad phi|)` relative, which is below `|phi| / scale^2` for these quadratic `phi`.

#![allow(clippy::unwrap_used)] // checks in generic helpers outside #[test] fns

mod common;

use chaplygin_geometry::jet::value_gradient_hessian;
use chaplygin_geometry::s2::any_perpendicular;
use chaplygin_geometry::sample::SampleSurface;
use chaplygin_geometry::surface::normal_and_jacobian_from_derivatives;
use chaplygin_geometry::{Hyperboloid, Real, Sphere, Surface, Torus};
use common::Scale;
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const EPS: f64 = f64::EPSILON;

/// `(n, N)` from `phi` alone: jets, then the projector formula.
fn generic<M: Surface>(surface: &M, x: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let (_, g, h) = value_gradient_hessian(|y| surface.phi(y), x);
    normal_and_jacobian_from_derivatives(&g, &h)
}

/// An orthonormal basis of the tangent plane with unit normal `n`.
fn tangent_basis(n: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let t1 = any_perpendicular(n);
    [t1, n.cross(&t1)]
}

/// 4th-order central difference of a vector field along `d`.
fn directional_derivative<F: Fn(&Vector3<f64>) -> Vector3<f64>>(
    f: F,
    x: &Vector3<f64>,
    d: &Vector3<f64>,
    h: f64,
) -> Vector3<f64> {
    let at = |s: f64| f(&(x + d * s));
    (-at(2.0 * h) + at(h) * 8.0 - at(-h) * 8.0 + at(-2.0 * h)) / (12.0 * h)
}

/// The local length scale at a point: the surface's smallest global length, or less
/// where the normal turns faster (`1 / |N|`, Frobenius norm, an upper bound of the
/// curvatures).
fn local_length(scale: f64, big_n: &Matrix3<f64>) -> f64 {
    scale.min(1.0 / big_n.norm())
}

/// The worst errors seen, for the summary printed with `--nocapture`.
#[derive(Default)]
struct Worst {
    normal: f64,
    tangent: f64,
}

fn check_closed_form<M: SampleSurface + Scale>(name: &str, surface: &M) -> Worst {
    let mut rng = StdRng::seed_from_u64(0xC105_0001);
    let scale = surface.scale();
    let mut worst = Worst::default();
    for _ in 0..1000 {
        let x = surface.sample_point(&mut rng);
        let off = surface.phi(&x).abs() / (scale * scale);
        let (nc, big_nc) = surface.normal_and_jacobian(&x);
        let (ng, big_ng) = generic(surface, &x);

        // The default gradient/Hessian are the jets' (nothing overridden there).
        let (_, g, h) = value_gradient_hessian(|y| surface.phi(y), &x);
        assert!((surface.gradient(&x) - g).norm() <= 0.0);
        assert!((surface.hessian(&x) - h).norm() <= 0.0);

        // n: both unit to ~2 ulps; the closed form's extension has |n| = 1 + O(off).
        let en = (nc - ng).norm();
        let tol_n = 8.0 * EPS + off;
        assert!(
            en <= tol_n,
            "{name}: |n_closed - n_generic| = {en:e} > {tol_n:e} at {x:?}"
        );
        worst.normal = worst.normal.max(en);

        // N on the tangent plane: N t agrees, to a few tens of ulps of the size of N
        // (each product and projection costs a few ulps). The size is measured by the
        // local length `ell = min(scale, 1/|N|)`: near the inner equator of a fat torus
        // |N| ~ R / (rho r) is far above 1/r.
        let ell = local_length(scale, &big_ng);
        for t in tangent_basis(&ng) {
            let (a, b) = (big_nc * t, big_ng * t);
            let e = (a - b).norm() * ell;
            let tol = 32.0 * EPS + 4.0 * off;
            assert!(
                e <= tol,
                "{name}: |N_c t - N_g t| ell = {e:e} > {tol:e} at {x:?}"
            );
            worst.tangent = worst.tangent.max(e);
            // N t is tangent (the derivative of a unit field along M) for both forms.
            assert!(
                ng.dot(&a).abs() * ell <= tol,
                "{name}: n . N_c t = {:e}",
                ng.dot(&a)
            );
            assert!(
                ng.dot(&b).abs() * ell <= tol,
                "{name}: n . N_g t = {:e}",
                ng.dot(&b)
            );
        }
        // The shape operator is self-adjoint on T_x M.
        let [t1, t2] = tangent_basis(&ng);
        for big_n in [big_nc, big_ng] {
            let asym = (t1.dot(&(big_n * t2)) - t2.dot(&(big_n * t1))).abs() * ell;
            assert!(asym <= 32.0 * EPS + 4.0 * off, "{name}: asymmetry {asym:e}");
        }
    }
    worst
}

#[test]
fn closed_forms_agree_with_the_generic_derivation_on_the_tangent_plane() {
    fn run<M: SampleSurface + Scale>(name: &str, surface: &M) {
        let w = check_closed_form(name, surface);
        println!(
            "{name:12} scale {:5.2}: max |n_c - n_g| = {:.1e}, max |N_c t - N_g t| * ell = {:.1e}",
            surface.scale(),
            w.normal,
            w.tangent
        );
        // The brief's target, ~1e-13, for every built-in (the per-point bounds above are
        // tighter; this is the headline figure in docs/geometry.md).
        assert!(w.normal <= 1e-13 && w.tangent <= 1e-13);
    }
    for_each_builtin!(run);
}

/// Each N is the exact Jacobian of its own normal field, in every direction (including
/// off M along n): the closed form of the closed-form `n`, the generic one of
/// `grad phi / |grad phi|`.
fn check_jacobians_of_own_extension<M: SampleSurface + Scale>(name: &str, surface: &M) {
    let mut rng = StdRng::seed_from_u64(0xC105_0002);
    let scale = surface.scale();
    for _ in 0..200 {
        let x = surface.sample_point(&mut rng);
        let (_, big_nc) = surface.normal_and_jacobian(&x);
        let (n, big_ng) = generic(surface, &x);
        // n varies on the local length ell, so its k-th derivatives are ~ ell^-k. With
        // h = 1e-3 ell: truncation h^4 / 30 * ell^-5 = 3e-14 / ell, rounding
        // 18 / (12 h) * 2 eps = 7e-13 / ell; 1e-11 / ell leaves a 14x margin.
        let ell = local_length(scale, &big_ng);
        let h = 1e-3 * ell;
        let tol = 1e-11 / ell;
        let [t1, t2] = tangent_basis(&n);
        for d in [t1, t2, n, (t1 + n).normalize()] {
            let fdc = directional_derivative(|y| surface.normal(y), &x, &d, h);
            let fdg = directional_derivative(|y| generic(surface, y).0, &x, &d, h);
            let ec = (fdc - big_nc * d).norm();
            let eg = (fdg - big_ng * d).norm();
            assert!(
                ec <= tol,
                "{name}: closed N vs d(closed n): {ec:e} at {x:?} along {d:?}"
            );
            assert!(
                eg <= tol,
                "{name}: generic N vs d(grad/|grad|): {eg:e} at {x:?}"
            );
        }
    }
}

#[test]
fn each_n_is_the_jacobian_of_its_own_extension() {
    for_each_builtin!(check_jacobians_of_own_extension);
}

/// Where they differ: along n. On the sphere N_closed n = n / R (the extension (x-c)/R
/// grows off M) while N_generic n = 0 (grad phi / |grad phi| is constant along rays).
#[test]
fn the_two_forms_differ_only_along_the_normal() {
    let s = Sphere::new(Vector3::new(0.5, 0.0, -1.0), 2.0).unwrap();
    let mut rng = StdRng::seed_from_u64(0xC105_0003);
    for _ in 0..100 {
        let x = s.sample_point(&mut rng);
        let (n, big_nc) = s.normal_and_jacobian(&x);
        let (_, big_ng) = generic(&s, &x);
        // I/R applied to a unit vector: exact up to one rounding of 1/R.
        assert!((big_nc * n - n / 2.0).norm() <= 4.0 * EPS);
        // P H / |g| with H = 2I: P n is a few ulps.
        assert!((big_ng * n).norm() <= 8.0 * EPS);
        // The difference is rank one, (n/R) n^T: it vanishes on the tangent plane.
        let p = Matrix3::identity() - n * n.transpose();
        assert!(((big_nc - big_ng) * p).amax() <= 8.0 * EPS);
    }
}

/// The printed formulas, typed in from the thesis, against the built-ins.
#[test]
fn printed_thesis_formulas() {
    let mut rng = StdRng::seed_from_u64(0xC105_0004);
    // (3.18)-(3.19), the unit hyperboloid.
    let hyp = Hyperboloid::unit();
    for _ in 0..200 {
        let x = hyp.sample_point(&mut rng);
        let (x1, x2, x3) = (x[0], x[1], x[2]);
        let w2 = 1.0 + 2.0 * x3 * x3;
        let w = w2.sqrt();
        let n = Vector3::new(x1, x2, -x3) / w;
        #[rustfmt::skip]
        let big_n = Matrix3::new(
            1.0, 0.0, -2.0 * x1 * x3 / w2,
            0.0, 1.0, -2.0 * x2 * x3 / w2,
            0.0, 0.0, -1.0 / w2,
        ) / w;
        let (nc, big_nc) = hyp.normal_and_jacobian(&x);
        // Same arithmetic up to ordering: a few ulps of entries <= 3 (|x3| <= 2).
        assert!((nc - n).norm() <= 8.0 * EPS);
        assert!((big_nc - big_n).amax() <= 16.0 * EPS, "(3.19) at {x:?}");
    }
    // (3.24)-(3.25), the torus of Section 3.7's example (R = 5, r = 2).
    let torus = Torus::new(5.0, 2.0).unwrap();
    for _ in 0..200 {
        let x = torus.sample_point(&mut rng);
        let (x1, x2, x3) = (x[0], x[1], x[2]);
        let (big_r, r) = (5.0, 2.0);
        let rho = (x1 * x1 + x2 * x2).sqrt();
        let n = Vector3::new(x1 * (rho - big_r), x2 * (rho - big_r), x3 * rho) / (r * rho);
        let k = big_r / rho.powi(3);
        #[rustfmt::skip]
        let big_n = Matrix3::new(
            1.0 - k * x2 * x2, k * x1 * x2, 0.0,
            k * x1 * x2, 1.0 - k * x1 * x1, 0.0,
            0.0, 0.0, 1.0,
        ) / r;
        let (nc, big_nc) = torus.normal_and_jacobian(&x);
        assert!((nc - n).norm() <= 8.0 * EPS);
        assert!((big_nc - big_n).amax() <= 16.0 * EPS, "(3.25) at {x:?}");
    }
}

/// The paraboloid `x3 = x1^2 + x2^2`, with nothing but `phi`.
#[derive(Debug)]
struct Paraboloid;
impl Surface for Paraboloid {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        x[0].clone().square() + x[1].clone().square() - x[2].clone()
    }
}

/// The wavy sheet `x3 = 0.3 sin(x1) cos(x2)`, with nothing but `phi`.
#[derive(Debug)]
struct Wavy;
impl Wavy {
    fn height(x1: f64, x2: f64) -> f64 {
        0.3 * x1.sin() * x2.cos()
    }
    fn slope(x1: f64, x2: f64) -> (f64, f64) {
        (0.3 * x1.cos() * x2.cos(), -0.3 * x1.sin() * x2.sin())
    }
}
impl Surface for Wavy {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        S::from_f64(0.3) * x[0].clone().sin() * x[1].clone().cos() - x[2].clone()
    }
}

/// The unit normal of a graph `x3 = f(x1, x2)` oriented like `grad (f - x3)`: an
/// extension constant in `x3`, different from `grad phi / |grad phi|` off M.
fn graph_normal(fx: f64, fy: f64) -> Vector3<f64> {
    Vector3::new(fx, fy, -1.0) / (1.0 + fx * fx + fy * fy).sqrt()
}

#[test]
fn user_defined_surfaces_with_default_methods_only() {
    let mut rng = StdRng::seed_from_u64(0xC105_0005);
    for _ in 0..500 {
        let (x1, x2): (f64, f64) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));

        // Paraboloid: n, and the Gaussian curvature K = det(shape operator on T_x M) =
        // 4 / (1 + 4 rho^2)^2.
        let x = Vector3::new(x1, x2, x1 * x1 + x2 * x2);
        let (n, big_n) = Paraboloid.normal_and_jacobian(&x);
        // n: a few ulps (|grad phi| <= 6 here).
        assert!((n - graph_normal(2.0 * x1, 2.0 * x2)).norm() <= 8.0 * EPS);
        let [t1, t2] = tangent_basis(&n);
        let shape = [
            [t1.dot(&(big_n * t1)), t1.dot(&(big_n * t2))],
            [t2.dot(&(big_n * t1)), t2.dot(&(big_n * t2))],
        ];
        let k = shape[0][0] * shape[1][1] - shape[0][1] * shape[1][0];
        let rho2 = x1 * x1 + x2 * x2;
        let exact = 4.0 / (1.0 + 4.0 * rho2).powi(2);
        // A determinant of entries ~2 with a few ulps each, relative to K >= 4/33^2:
        // |K| >= 3.7e-3, so 1e-13 relative is ~500 ulps of the entries' products.
        assert!(
            (k - exact).abs() <= 1e-13 * exact.max(1.0) + 32.0 * EPS,
            "K = {k} vs {exact}"
        );

        // Wavy sheet: N t equals the derivative of the graph normal along tangent t
        // (a different extension: only tangent directions can agree).
        let x = Vector3::new(x1, x2, Wavy::height(x1, x2));
        let (n, big_n) = Wavy.normal_and_jacobian(&x);
        let (fx, fy) = Wavy::slope(x1, x2);
        assert!((n - graph_normal(fx, fy)).norm() <= 8.0 * EPS);
        for t in tangent_basis(&n) {
            let field = |y: &Vector3<f64>| {
                let (fx, fy) = Wavy::slope(y[0], y[1]);
                graph_normal(fx, fy)
            };
            // Steps 1e-3 on a surface of curvature <= ~0.6: the same FD budget as above.
            let fd = directional_derivative(field, &x, &t, 1e-3);
            let e = (fd - big_n * t).norm();
            assert!(e <= 1e-11, "wavy: |N t - d n_graph(t)| = {e:e} at {x:?}");
        }
        // The generic N from the default method equals the explicit projector formula.
        let (ng, big_ng) = generic(&Wavy, &x);
        assert!((ng - n).norm() <= 0.0 && (big_ng - big_n).amax() <= 0.0);
    }
    // At the vertex of the paraboloid the shape operator is 2 I on T_x M (principal
    // curvatures 2, 2) and n = -e3.
    let (n, big_n) = Paraboloid.normal_and_jacobian(&Vector3::zeros());
    assert!((n + Vector3::z()).norm() <= 0.0);
    assert!((big_n - Matrix3::from_diagonal(&Vector3::new(2.0, 2.0, 0.0))).amax() <= 0.0);
}

proptest! {
    #![proptest_config(common::proptest_config(0xC105))]

    /// Random tori and hyperboloids (the two closed forms the thesis prints), random
    /// points from their parametrisations.
    #[test]
    fn closed_forms_proptest(
        big_r in 0.5f64..10.0, ratio in 0.05f64..0.95, waist in 0.1f64..5.0,
        u in 0.0f64..std::f64::consts::TAU, v in 0.0f64..std::f64::consts::TAU,
        z in -3.0f64..3.0,
    ) {
        let torus = Torus::new(big_r, ratio * big_r).unwrap();
        let r = ratio * big_r;
        let rho = big_r + r * v.cos();
        let x = Vector3::new(rho * u.cos(), rho * u.sin(), r * v.sin());
        let off = torus.phi(&x).abs() / (r * r);
        let (nc, big_nc) = torus.normal_and_jacobian(&x);
        let (ng, big_ng) = generic(&torus, &x);
        prop_assert!((nc - ng).norm() <= 8.0 * EPS + off);
        // As in check_closed_form: measured in the local length (near the inner equator,
        // rho = R - r down to 0.05 R, |N| grows like R / (rho r)).
        let ell = local_length(r, &big_ng);
        for t in tangent_basis(&ng) {
            prop_assert!(((big_nc - big_ng) * t).norm() * ell <= 32.0 * EPS + 4.0 * off);
        }

        let hyp = Hyperboloid::new(waist).unwrap();
        // |N| <= 1 / waist everywhere on the hyperboloid: ell = waist.
        let zz = z * waist;
        let rho = (waist * waist + zz * zz).sqrt();
        let x = Vector3::new(rho * u.cos(), rho * u.sin(), zz);
        let off = hyp.phi(&x).abs() / (waist * waist);
        let (nc, big_nc) = hyp.normal_and_jacobian(&x);
        let (ng, big_ng) = generic(&hyp, &x);
        prop_assert!((nc - ng).norm() <= 8.0 * EPS + off);
        for t in tangent_basis(&ng) {
            prop_assert!(((big_nc - big_ng) * t).norm() * waist <= 32.0 * EPS + 4.0 * off);
        }
    }
}

/// `UnitNormal` is the generic derivation (the normalised gradient): equal to it
/// everywhere and unit off `M`, where the torus's closed form (3.24) is not.
#[test]
fn unit_normal_is_the_normalised_gradient_everywhere() {
    use chaplygin_geometry::surface::UnitNormal;
    fn check<M: Surface>(name: &str, surface: &M, x: &Vector3<f64>) {
        let (n, big_n) = UnitNormal(surface).normal_and_jacobian(x);
        // The same operations as the generic derivation: equal to the last bit.
        assert_eq!((n, big_n), generic(surface, x), "{name} at {x:?}");
        assert!(
            (n.norm() - 1.0).abs() < 4.0 * EPS,
            "{name}: |n| = {}",
            n.norm()
        );
    }
    let mut rng = StdRng::seed_from_u64(0xC10_0007);
    let torus = Torus::new(5.0, 2.0).unwrap();
    let hyperboloid = Hyperboloid::unit();
    for _ in 0..200 {
        let x = Vector3::new(
            rng.random_range(-7.0..7.0),
            rng.random_range(-7.0..7.0),
            rng.random_range(-3.0..3.0),
        );
        check("torus", &torus, &x);
        check("hyperboloid", &hyperboloid, &x);
    }
    // 0.5 outside the tube the closed form has |n| = 2.5 / 2.
    assert!((torus.normal(&Vector3::new(7.5, 0.0, 0.0)).norm() - 1.25).abs() < 1e-15);
}
