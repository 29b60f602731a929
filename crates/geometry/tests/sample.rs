//! Seeded sampling: points lie on their surface, are reproducible, follow the documented
//! (area-uniform) distribution; tangent vectors are unit, tangent and uniform on the
//! circle; rotations are Haar-distributed.
//!
//! Distribution checks compare a sample mean with its exact value within 5 standard
//! errors (the standard deviation estimated from the same sample). With fixed seeds the
//! outcome is deterministic; 5 standard errors would be exceeded by chance with
//! probability 6e-7, while the biases the checks are aimed at (e.g. sampling the torus
//! uniformly in its angles instead of in area) are 20-40 standard errors.

#![allow(clippy::unwrap_used)] // checks in generic helpers outside #[test] fns

mod common;

use chaplygin_geometry::sample::{
    DEFAULT_HEIGHT_FACTOR, DEFAULT_PLANE_HALF_WIDTH, SampleSurface, sample_cylinder_point,
    sample_hyperboloid_point, sample_plane_point, sample_rotation, sample_unit_circle,
    sample_unit_tangent, sample_unit_vector, tangent_basis,
};
use chaplygin_geometry::{
    Cylinder, Ellipsoid, GeometryError, Hyperboloid, Plane, Sphere, Surface, Torus,
};
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand::rngs::StdRng;
use std::f64::consts::PI;

const EPS: f64 = f64::EPSILON;
const N: usize = 20_000;

/// Mean and standard error of `f` over a sample.
fn mean_and_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn assert_mean(what: &str, values: &[f64], exact: f64) {
    let (mean, se) = mean_and_se(values);
    // 5 standard errors: see the module comment. The floor 1e-12 covers a zero variance.
    assert!(
        (mean - exact).abs() <= 5.0 * se + 1e-12,
        "{what}: sample mean {mean} vs exact {exact} ({} standard errors)",
        (mean - exact).abs() / se
    );
}

/// Points are on the surface: |phi| <= 1e-12, the brief's bound. The samplers evaluate a
/// parametrisation, so phi is at rounding level: a few ulps of the terms of phi, which
/// are of size (scale)^2 <= 25 here, i.e. <= 1e-14.
fn check_points_on_surface<M: SampleSurface>(name: &str, surface: &M) {
    let mut rng = StdRng::seed_from_u64(0x5A3F_0001);
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        let x = surface.sample_point(&mut rng);
        worst = worst.max(surface.phi(&x).abs());
    }
    assert!(worst <= 1e-12, "{name} {surface:?}: max |phi| = {worst:e}");
    // Reproducible: the same seed gives the same points, bit for bit.
    let (mut r1, mut r2) = (StdRng::seed_from_u64(9), StdRng::seed_from_u64(9));
    for _ in 0..10 {
        let (p, q) = (surface.sample_point(&mut r1), surface.sample_point(&mut r2));
        assert!((p - q).norm() <= 0.0);
    }
}

#[test]
fn points_lie_on_every_builtin() {
    for_each_builtin!(check_points_on_surface);
}

/// Tangent samples are unit and tangent (to a few ulps: an orthonormal frame of the
/// normal combined with cos and sin), at sampled points of every surface.
fn check_unit_tangents<M: SampleSurface>(name: &str, surface: &M) {
    let mut rng = StdRng::seed_from_u64(0x5A3F_0002);
    for _ in 0..500 {
        let x = surface.sample_point(&mut rng);
        let t = sample_unit_tangent(surface, &x, &mut rng).unwrap();
        let n = surface.normal(&x);
        assert!(
            (t.norm() - 1.0).abs() <= 4.0 * EPS,
            "{name}: |t| = {}",
            t.norm()
        );
        assert!(
            t.dot(&n).abs() <= 4.0 * EPS,
            "{name}: t . n = {:e}",
            t.dot(&n)
        );
    }
}

#[test]
fn unit_tangents_on_every_builtin() {
    for_each_builtin!(check_unit_tangents);
}

/// At a fixed point the tangent direction is uniform on the unit circle of T_x M:
/// E[t] = 0 and E[t t^T] = (I - n n^T) / 2.
#[test]
fn unit_tangents_are_uniform_on_the_circle() {
    let torus = Torus::new(5.0, 2.0).unwrap();
    let x = Vector3::new(5.0 + 2.0 * 0.6, 0.0, 2.0 * 0.8);
    let n = torus.normal(&x);
    let mut rng = StdRng::seed_from_u64(0x5A3F_0003);
    let ts: Vec<Vector3<f64>> = (0..N)
        .map(|_| sample_unit_tangent(&torus, &x, &mut rng).unwrap())
        .collect();
    let expected = (Matrix3::identity() - n * n.transpose()) * 0.5;
    for i in 0..3 {
        let ti: Vec<f64> = ts.iter().map(|t| t[i]).collect();
        assert_mean("E[t_i]", &ti, 0.0);
        for j in 0..3 {
            let tij: Vec<f64> = ts.iter().map(|t| t[i] * t[j]).collect();
            assert_mean("E[t_i t_j]", &tij, expected[(i, j)]);
        }
    }
}

#[test]
fn unit_tangent_at_a_singular_point_is_an_error() {
    let mut rng = StdRng::seed_from_u64(1);
    // The torus axis: grad phi involves x / |x_12| = 0/0.
    let torus = Torus::new(5.0, 2.0).unwrap();
    let e = sample_unit_tangent(&torus, &Vector3::new(0.0, 0.0, 1.0), &mut rng).unwrap_err();
    assert!(matches!(e, GeometryError::SingularPoint { point, .. } if point == [0.0, 0.0, 1.0]));
    // The sphere centre: grad phi = 0.
    let sphere = Sphere::centered(1.0).unwrap();
    let e = sample_unit_tangent(&sphere, &Vector3::zeros(), &mut rng).unwrap_err();
    assert!(
        matches!(e, GeometryError::SingularPoint { gradient_norm, .. } if gradient_norm == 0.0)
    );
}

/// The angle of a circle point is uniform: its first four trigonometric moments are
/// those of the uniform angle (`E[cos k t] = E[sin k t] = 0` for `k = 1, 2`), and the
/// points are unit to rounding (a quotient of sums of two squares: a few ulps).
#[test]
fn circle_points_are_uniform_and_unit() {
    let mut rng = StdRng::seed_from_u64(0x5A3F_0005);
    let cs: Vec<[f64; 2]> = (0..N).map(|_| sample_unit_circle(&mut rng)).collect();
    for [c, s] in &cs {
        assert!((c.hypot(*s) - 1.0).abs() <= 4.0 * EPS, "{c} {s}");
    }
    let moment =
        |f: &dyn Fn(f64, f64) -> f64| cs.iter().map(|[c, s]| f(*c, *s)).collect::<Vec<_>>();
    assert_mean("E[cos t]", &moment(&|c, _| c), 0.0);
    assert_mean("E[sin t]", &moment(&|_, s| s), 0.0);
    assert_mean("E[cos 2t]", &moment(&|c, s| c * c - s * s), 0.0);
    assert_mean("E[sin 2t]", &moment(&|c, s| 2.0 * c * s), 0.0);
    // The quadrants are equally likely (a doubled angle that missed one would not be).
    for q in 0..4 {
        let hits: Vec<f64> = moment(&|c, s| {
            let quadrant = usize::from(s < 0.0) * 2 + usize::from((c < 0.0) != (s < 0.0));
            f64::from(u8::from(quadrant == q))
        });
        assert_mean("P[quadrant]", &hits, 0.25);
    }
}

/// The tangent basis is orthonormal and right-handed about `n` everywhere, the poles and
/// the equator (`n3 = +0, -0`) included: every entry within a few ulps.
#[test]
fn tangent_bases_are_orthonormal() {
    let mut rng = StdRng::seed_from_u64(0x5A3F_0006);
    let mut normals: Vec<Vector3<f64>> = (0..N).map(|_| sample_unit_vector(&mut rng)).collect();
    normals.extend([
        Vector3::z(),
        -Vector3::z(),
        Vector3::x(),
        Vector3::new(0.0, 1.0, -0.0),
        Vector3::new(0.6, 0.8, 0.0),
        Vector3::new(0.6, -0.8, -0.0),
        Vector3::new(1e-9, 0.0, -1.0).normalize(),
    ]);
    for n in &normals {
        let (a, b) = tangent_basis(n);
        let frame = Matrix3::from_columns(&[a, b, *n]);
        assert!(
            (frame.transpose() * frame - Matrix3::identity()).amax() <= 8.0 * EPS,
            "n = {n:?}"
        );
        assert!((a.cross(&b) - n).amax() <= 8.0 * EPS, "n = {n:?}");
    }
}

#[test]
fn unit_vectors_and_rotations_are_uniform() {
    let mut rng = StdRng::seed_from_u64(0x5A3F_0004);
    let us: Vec<Vector3<f64>> = (0..N).map(|_| sample_unit_vector(&mut rng)).collect();
    for u in &us {
        // sqrt(1 - z^2) cos, sin, z: a few ulps from unit.
        assert!((u.norm() - 1.0).abs() <= 4.0 * EPS);
    }
    for i in 0..3 {
        assert_mean("E[u_i]", &us.iter().map(|u| u[i]).collect::<Vec<_>>(), 0.0);
        assert_mean(
            "E[u_i^2]",
            &us.iter().map(|u| u[i] * u[i]).collect::<Vec<_>>(),
            1.0 / 3.0,
        );
    }
    // Haar measure on SO(3): E[R_ij] = 0, E[R_ij^2] = 1/3, E[tr R] = 0,
    // E[(tr R)^2] = 1 (the trace is the character of the 3-dim representation).
    let rs: Vec<Matrix3<f64>> = (0..N).map(|_| sample_rotation(&mut rng)).collect();
    for r in &rs {
        // Quaternion to matrix: entries within a few ulps; R^T R sums three products.
        assert!((r.transpose() * r - Matrix3::identity()).amax() <= 8.0 * EPS);
        assert!((r.determinant() - 1.0).abs() <= 8.0 * EPS);
    }
    for i in 0..3 {
        for j in 0..3 {
            let rij: Vec<f64> = rs.iter().map(|r| r[(i, j)]).collect();
            assert_mean("E[R_ij]", &rij, 0.0);
            let rij2: Vec<f64> = rs.iter().map(|r| r[(i, j)].powi(2)).collect();
            assert_mean("E[R_ij^2]", &rij2, 1.0 / 3.0);
        }
    }
    let tr: Vec<f64> = rs.iter().map(|r| r.trace()).collect();
    assert_mean("E[tr R]", &tr, 0.0);
    assert_mean(
        "E[tr R^2]",
        &tr.iter().map(|t| t * t).collect::<Vec<_>>(),
        1.0,
    );
}

/// Composite midpoint rule on [a, b] with `m` cells (error O((b-a)^3 f'' / m^2), far
/// below the statistical tolerances for the smooth integrands used here).
fn midpoint<F: Fn(f64) -> f64>(f: F, a: f64, b: f64, m: usize) -> f64 {
    let h = (b - a) / m as f64;
    (0..m).map(|k| f(a + (k as f64 + 0.5) * h)).sum::<f64>() * h
}

/// Area-uniform distributions, each checked through a statistic that the naive
/// parametric sampling gets wrong.
#[test]
fn points_are_uniform_in_area() {
    let mut rng = StdRng::seed_from_u64(0x5A3F_0005);

    // Torus: E[x . n] = 3 V / A = 3 (2 pi^2 R r^2) / (4 pi^2 R r) = 3 r / 2 by the
    // divergence theorem; uniform angles would give r.
    for torus in common::tori() {
        let xs: Vec<f64> = (0..N)
            .map(|_| {
                let x = torus.sample_point(&mut rng);
                x.dot(&torus.normal(&x))
            })
            .collect();
        assert_mean("torus E[x . n]", &xs, 1.5 * torus.minor_radius());
    }

    // Ellipsoid: E[x . n] = 3 V / A, A by quadrature over (longitude, colatitude) of
    // |d x / d lon  x  d x / d colat|; uniform sampling of the sphere would be biased
    // towards the long axes.
    for e in common::ellipsoids() {
        let d = *e.semi_axes();
        let area_element = |lon: f64, col: f64| {
            let (sl, cl, sc, cc) = (lon.sin(), lon.cos(), col.sin(), col.cos());
            let xu = Vector3::new(-d[0] * sc * sl, d[1] * sc * cl, 0.0);
            let xv = Vector3::new(d[0] * cc * cl, d[1] * cc * sl, -d[2] * sc);
            xu.cross(&xv).norm()
        };
        let area = midpoint(
            |lon| midpoint(|col| area_element(lon, col), 0.0, PI, 400),
            0.0,
            2.0 * PI,
            400,
        );
        let volume = 4.0 / 3.0 * PI * d[0] * d[1] * d[2];
        let xs: Vec<f64> = (0..N)
            .map(|_| {
                let x = e.sample_point(&mut rng);
                x.dot(&e.normal(&x))
            })
            .collect();
        assert_mean("ellipsoid E[x . n]", &xs, 3.0 * volume / area);
    }

    // Sphere: E[(x3 - c3)^2] = R^2 / 3.
    for s in common::spheres() {
        let zs: Vec<f64> = (0..N)
            .map(|_| (s.sample_point(&mut rng)[2] - s.center()[2]).powi(2))
            .collect();
        assert_mean("sphere E[z^2]", &zs, s.radius().powi(2) / 3.0);
    }

    // Hyperboloid on |x3| <= h: x3 has density proportional to sqrt(a^2 + 2 x3^2), so
    // E[x3^2] is a ratio of two quadratures; uniform x3 would give h^2 / 3.
    for hyp in common::hyperboloids() {
        let a2 = hyp.waist().powi(2);
        let h = DEFAULT_HEIGHT_FACTOR * hyp.waist();
        let dens = |z: f64| (a2 + 2.0 * z * z).sqrt();
        let exact = midpoint(|z| z * z * dens(z), -h, h, 20_000) / midpoint(dens, -h, h, 20_000);
        let zs: Vec<f64> = (0..N)
            .map(|_| hyp.sample_point(&mut rng)[2].powi(2))
            .collect();
        assert_mean("hyperboloid E[z^2]", &zs, exact);
        // Everything within the stated band.
        assert!(zs.iter().all(|z2| z2.sqrt() <= h));
    }

    // Cylinder on |x3| <= 2 r: x3 uniform, E[x3^2] = h^2 / 3.
    for c in common::cylinders() {
        let h = DEFAULT_HEIGHT_FACTOR * c.radius();
        let zs: Vec<f64> = (0..N)
            .map(|_| c.sample_point(&mut rng)[2].powi(2))
            .collect();
        assert_mean("cylinder E[z^2]", &zs, h * h / 3.0);
    }

    // Plane: uniform on the square of half-width 1 about its point: each in-plane
    // coordinate has E[u^2] = 1/3, and |x - p| <= sqrt(2).
    for p in common::planes() {
        let ds: Vec<f64> = (0..N)
            .map(|_| (p.sample_point(&mut rng) - p.point()).norm_squared())
            .collect();
        assert_mean(
            "plane E[|x - p|^2]",
            &ds,
            2.0 * DEFAULT_PLANE_HALF_WIDTH.powi(2) / 3.0,
        );
        assert!(
            ds.iter()
                .all(|d| d.sqrt() <= 2f64.sqrt() * (1.0 + 4.0 * EPS))
        );
    }
}

#[test]
fn explicit_extents() {
    let mut rng = StdRng::seed_from_u64(0x5A3F_0006);
    let plane = Plane::new(Vector3::new(0.0, 0.0, 1.0), Vector3::new(1.0, 1.0, 1.0)).unwrap();
    let cyl = Cylinder::new(0.5).unwrap();
    let hyp = Hyperboloid::unit();
    for _ in 0..1000 {
        let x = sample_plane_point(&plane, 10.0, &mut rng).unwrap();
        // phi = n . (x - p) with |x - p| <= 10 sqrt 2: a few ulps of 14.
        assert!(plane.phi(&x).abs() <= 1e-13);
        assert!((x - plane.point()).norm() <= 10.0 * 2f64.sqrt() * (1.0 + 1e-15));
        let x = sample_cylinder_point(&cyl, 7.0, &mut rng).unwrap();
        assert!(cyl.phi(&x).abs() <= 1e-15 && x[2].abs() <= 7.0);
        let x = sample_hyperboloid_point(&hyp, 3.0, &mut rng).unwrap();
        // Terms of phi up to 1 + 9 = 10: a few ulps of 10.
        assert!(hyp.phi(&x).abs() <= 1e-14 && x[2].abs() <= 3.0);
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            sample_plane_point(&plane, bad, &mut rng),
            Err(GeometryError::InvalidParameter {
                parameter: "half_width",
                ..
            })
        ));
        assert!(matches!(
            sample_cylinder_point(&cyl, bad, &mut rng),
            Err(GeometryError::InvalidParameter {
                parameter: "half_height",
                ..
            })
        ));
        assert!(matches!(
            sample_hyperboloid_point(&hyp, bad, &mut rng),
            Err(GeometryError::InvalidParameter {
                parameter: "half_height",
                ..
            })
        ));
    }
}

/// The samplers also work through `&mut dyn RngCore` (the `?Sized` bound).
#[test]
fn samplers_accept_unsized_generators() {
    let mut rng = StdRng::seed_from_u64(3);
    let dynamic: &mut dyn rand::RngCore = &mut rng;
    let e = Ellipsoid::new([1.0, 2.0, 3.0]).unwrap();
    let x = e.sample_point(dynamic);
    assert!(e.phi(&x).abs() <= 1e-12);
}
