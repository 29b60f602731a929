//! `AnySurface` is exactly the surface it holds: every `Surface` method and the
//! projection agree bit for bit with the inner surface's, on and off `M`, for every
//! built-in of the example set and for formula surfaces; and the laws every surface obeys
//! hold through it.

#![allow(clippy::unwrap_used)] // checks in generic helpers outside #[test] fns

mod common;

use chaplygin_geometry::project::{ProjectionOptions, project_point};
use chaplygin_geometry::sample::{SampleSurface, sample_unit_vector};
use chaplygin_geometry::surface::relative_distance;
use chaplygin_geometry::{AnySurface, FormulaSurface, Surface};
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;

/// Every method of `any` equals the one of `inner` at `x`, exactly.
fn agrees_at<M: Surface>(name: &str, inner: &M, any: &AnySurface, x: &Vector3<f64>) {
    let what = format!("{name} at {x:?}");
    assert_eq!(any.phi(x).to_bits(), inner.phi(x).to_bits(), "phi: {what}");
    assert_eq!(any.gradient(x), inner.gradient(x), "gradient: {what}");
    assert_eq!(any.hessian(x), inner.hessian(x), "hessian: {what}");
    assert_eq!(any.normal(x), inner.normal(x), "normal: {what}");
    assert_eq!(
        any.normal_jacobian(x),
        inner.normal_jacobian(x),
        "N: {what}"
    );
    assert_eq!(
        any.normal_and_jacobian(x),
        inner.normal_and_jacobian(x),
        "normal_and_jacobian: {what}"
    );
    let options = ProjectionOptions::default();
    assert_eq!(
        project_point(any, x, &options),
        project_point(inner, x, &options),
        "projection: {what}"
    );
}

/// Sampled points of `surface` and points off it by 1e-3..1 times its length scale.
fn points<M: SampleSurface>(surface: &M, seed: u64) -> Vec<Vector3<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let scale = surface.length_scale();
    let mut out = Vec::new();
    for _ in 0..50 {
        let x = surface.sample_point(&mut rng);
        out.push(x);
        for offset in [1e-3, 1e-1, 1.0] {
            out.push(x + sample_unit_vector(&mut rng) * (offset * scale));
        }
    }
    out
}

fn check_builtin<M: SampleSurface + Clone + Into<AnySurface>>(name: &str, surface: &M) {
    let any: AnySurface = surface.clone().into();
    assert_eq!(any.name(), name);
    assert_eq!(
        any.length_scale().to_bits(),
        surface.length_scale().to_bits()
    );
    for x in points(surface, 0xA11_0001) {
        agrees_at(name, surface, &any, &x);
    }
    let on: Vec<_> = (0..50)
        .map(|i| surface.sample_point(&mut StdRng::seed_from_u64(i)))
        .collect();
    laws(name, &any, &on);
}

#[test]
fn every_builtin_agrees_exactly() {
    for_each_builtin!(check_builtin);
}

/// The formula surfaces of the requests' examples: a graph, an ellipsoid, a torus.
fn formulas() -> Vec<(FormulaSurface, Vec<Vector3<f64>>)> {
    let graph = FormulaSurface::new("x3 - 0.3*sin(x1)*cos(x2)").unwrap();
    let ellipsoid = FormulaSurface::new("x1^2/4 + x2^2 + x3^2 - 1").unwrap();
    let torus = FormulaSurface::new("(5 - sqrt(x1^2 + x2^2))^2 + x3^2 - 4").unwrap();
    let grid = |f: &dyn Fn(f64, f64) -> Vector3<f64>| -> Vec<Vector3<f64>> {
        (0..7)
            .flat_map(|i| (0..7).map(move |j| (f64::from(i) - 3.0, f64::from(j) - 3.0)))
            .map(|(u, v)| f(u * 0.5, v * 0.5))
            .collect()
    };
    vec![
        (
            graph,
            grid(&|u, v| Vector3::new(u, v, 0.3 * u.sin() * v.cos())),
        ),
        (
            ellipsoid,
            grid(&|u, v| Vector3::new(2.0 * u.cos() * v.cos(), u.sin() * v.cos(), v.sin())),
        ),
        (
            torus,
            grid(&|u, v| {
                let rho = 5.0 + 2.0 * v.cos();
                Vector3::new(rho * u.cos(), rho * u.sin(), 2.0 * v.sin())
            }),
        ),
    ]
}

#[test]
fn formula_surfaces_agree_exactly() {
    for (formula, on) in formulas() {
        let name = formula.formula().to_owned();
        let any = AnySurface::from(formula.clone());
        assert_eq!(any.name(), "implicit surface");
        assert_eq!(any.length_scale(), formula.length_scale());
        let mut rng = StdRng::seed_from_u64(0xA11_0002);
        for x in &on {
            agrees_at(&name, &formula, &any, x);
            agrees_at(
                &name,
                &formula,
                &any,
                &(x + sample_unit_vector(&mut rng) * 0.1),
            );
        }
        laws(&name, &any, &on);
    }
}

/// The laws of `Surface` at points `on` M, checked through `AnySurface`: on M (relative
/// distance at rounding), `n` the unit normalised gradient, `N = dn/dx` on the tangent
/// plane `P = I - n n^T` tangent (`n^T N P = 0`: `n` stays unit along M) and symmetric
/// (`P N P`, the shape operator), and a point pushed off M projects back onto it. A
/// closed form may extend `n` differently off M, so `N n` is not constrained. The
/// tolerances are rounding of O(1) quantities (1e-13, about 450 eps), far below any
/// violation of a law.
fn laws(name: &str, surface: &AnySurface, on: &[Vector3<f64>]) {
    let mut rng = StdRng::seed_from_u64(0xA11_0003);
    for x in on {
        let what = format!("{name} at {x:?}");
        // A parametrisation evaluated in floating point: phi at rounding of its terms.
        assert!(relative_distance(surface, x) <= 1e-13, "off M: {what}");
        let (n, big_n) = surface.normal_and_jacobian(x);
        let g = surface.gradient(x);
        assert!((n.norm() - 1.0).abs() <= 1e-13, "|n|: {what}");
        assert!((n - g / g.norm()).norm() <= 1e-13, "n: {what}");
        let size = big_n.norm().max(1.0);
        let p = Matrix3::identity() - n * n.transpose();
        assert!(
            (n.transpose() * big_n * p).norm() <= 1e-13 * size,
            "n^T N P: {what}"
        );
        let shape = p * big_n * p;
        assert!(
            (shape - shape.transpose()).norm() <= 1e-13 * size,
            "shape operator: {what}"
        );
        let off = x + sample_unit_vector(&mut rng) * (1e-2 * surface.length_scale());
        let back = project_point(surface, &off, &ProjectionOptions::default()).unwrap();
        assert!(
            relative_distance(surface, &back) <= 1e-13,
            "projection: {what}"
        );
    }
}
