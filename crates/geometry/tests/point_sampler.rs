//! The sampler of a request's surface (`PointSampler`, seeded per sample by
//! `sample_seed` / `sample_rng`): area-uniform on every built-in, checked by a chi-square
//! test of equal-area cells, and reproducible from `(seed, index)`.
//!
//! Each check bins N = 40 000 points into 12 cells of known area fraction (in closed
//! form, or by a 2000-point midpoint rule whose error, below 1e-6 per cell, is far under
//! the statistic's resolution) and compares the chi-square statistic (11 degrees of
//! freedom) with 45: a correct sampler exceeds it with probability below 1e-6, so the
//! seeded test is deterministic in practice; a sampler that is uniform in its
//! parameters instead of in area gives hundreds to thousands (the negative controls
//! below show that the statistic does fail).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use chaplygin_geometry::sample::{PointSampler, sample_rng, sample_seed};
use chaplygin_geometry::{Surface, SurfaceSpec};
use nalgebra::Vector3;
use std::f64::consts::PI;

const N: u64 = 40_000;
const CELLS: usize = 12;
/// The chi-square bound for 11 degrees of freedom at p = 1e-6 is 44.6.
const BOUND: f64 = 45.0;

fn points(spec: &SurfaceSpec, seed: u64) -> Vec<Vector3<f64>> {
    let sampler = PointSampler::new(spec).unwrap();
    (0..N)
        .map(|i| {
            let x = sampler
                .point(&mut sample_rng(sample_seed(seed, i)))
                .unwrap();
            assert!(sampler.surface().phi(&x).abs() <= 1e-12, "{spec:?}: {x}");
            x
        })
        .collect()
}

/// Chi-square of the counts of `cell(x)` against the fractions `p` (summing to 1).
fn chi_square(xs: &[Vector3<f64>], cell: impl Fn(&Vector3<f64>) -> usize, p: &[f64]) -> f64 {
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    let mut counts = vec![0usize; p.len()];
    for x in xs {
        counts[cell(x).min(p.len() - 1)] += 1;
    }
    let n = xs.len() as f64;
    counts
        .iter()
        .zip(p)
        .map(|(&c, &p)| (c as f64 - n * p).powi(2) / (n * p))
        .sum()
}

/// The fractions of `density` on `CELLS` equal intervals of `[a, b]`.
fn fractions(density: impl Fn(f64) -> f64, a: f64, b: f64) -> Vec<f64> {
    let m = 2000;
    let w = (b - a) / CELLS as f64;
    let mass: Vec<f64> = (0..CELLS)
        .map(|k| {
            let lo = a + k as f64 * w;
            (0..m)
                .map(|j| density(lo + (j as f64 + 0.5) * w / m as f64))
                .sum::<f64>()
                * w
                / m as f64
        })
        .collect();
    let total: f64 = mass.iter().sum();
    mass.iter().map(|m| m / total).collect()
}

fn bin(t: f64, a: f64, b: f64) -> usize {
    (((t - a) / (b - a)) * CELLS as f64).floor().max(0.0) as usize
}

/// Per surface: a coordinate of the point and its area density.
fn cases() -> Vec<(SurfaceSpec, f64)> {
    let (big, r) = (2.0, 1.0);
    let torus = SurfaceSpec::Torus {
        major_radius: big,
        minor_radius: r,
    };
    let sphere = SurfaceSpec::Sphere {
        radius: 2.0,
        center: [1.0, -1.0, 0.5],
    };
    let xs = points(&torus, 1);
    // Torus: the angle v around the tube, area density R + r cos v.
    let v = |x: &Vector3<f64>| {
        let rho = (x.x * x.x + x.y * x.y).sqrt();
        x.z.atan2(rho - big).rem_euclid(2.0 * PI)
    };
    let torus_chi = chi_square(
        &xs,
        |x| bin(v(x), 0.0, 2.0 * PI),
        &fractions(|v| big + r * v.cos(), 0.0, 2.0 * PI),
    );
    // Sphere: the height uniform (Archimedes).
    let ys = points(&sphere, 2);
    let sphere_chi = chi_square(
        &ys,
        |x| bin(x.z - 0.5, -2.0, 2.0),
        &fractions(|_| 1.0, -2.0, 2.0),
    );
    vec![(torus, torus_chi), (sphere, sphere_chi)]
}

#[test]
fn torus_and_sphere_are_area_uniform() {
    for (spec, chi) in cases() {
        assert!(chi < BOUND, "{spec:?}: chi-square {chi}");
    }
}

#[test]
fn hyperboloid_cylinder_plane_are_area_uniform_on_their_regions() {
    // Hyperboloid of waist a on |x3| <= 2a: x3 with density sqrt(a^2 + 2 x3^2).
    let a = 0.75;
    let xs = points(&SurfaceSpec::Hyperboloid { waist: a }, 3);
    let chi = chi_square(
        &xs,
        |x| bin(x.z, -2.0 * a, 2.0 * a),
        &fractions(|z| (a * a + 2.0 * z * z).sqrt(), -2.0 * a, 2.0 * a),
    );
    assert!(chi < BOUND, "hyperboloid: {chi}");
    // Cylinder: longitude uniform.
    let xs = points(&SurfaceSpec::Cylinder { radius: 1.5 }, 4);
    let chi = chi_square(
        &xs,
        |x| bin(x.y.atan2(x.x), -PI, PI),
        &fractions(|_| 1.0, -PI, PI),
    );
    assert!(chi < BOUND, "cylinder: {chi}");
    // Plane x3 = 0: x1 uniform on [-1, 1].
    let xs = points(&SurfaceSpec::plane(), 5);
    let chi = chi_square(&xs, |x| bin(x.x, -1.0, 1.0), &fractions(|_| 1.0, -1.0, 1.0));
    assert!(chi < BOUND, "plane: {chi}");
}

#[test]
fn ellipsoid_is_area_uniform() {
    // Cells in the polar angle theta of x = (a sin t cos f, b sin t sin f, c cos t); the
    // area density in theta is the integral over f of |x_t x x_f|.
    let [a, b, c] = [2.0, 1.0, 0.5];
    let xs = points(
        &SurfaceSpec::Ellipsoid {
            semi_axes: [a, b, c],
        },
        6,
    );
    let density = |t: f64| {
        let m = 400;
        (0..m)
            .map(|k| {
                let f = (k as f64 + 0.5) * 2.0 * PI / m as f64;
                let xt = Vector3::new(a * t.cos() * f.cos(), b * t.cos() * f.sin(), -c * t.sin());
                let xf = Vector3::new(-a * t.sin() * f.sin(), b * t.sin() * f.cos(), 0.0);
                xt.cross(&xf).norm()
            })
            .sum::<f64>()
    };
    let chi = chi_square(
        &xs,
        |x| bin((x.z / c).clamp(-1.0, 1.0).acos(), 0.0, PI),
        &fractions(density, 0.0, PI),
    );
    assert!(chi < BOUND, "ellipsoid: {chi}");
}

/// The statistic fails samplers that are not area-uniform: the torus sampled uniformly
/// in its angles, and the Newton projection of box points (a formula surface's
/// sampler, documented as not area-uniform).
#[test]
fn the_statistic_fails_samplers_that_are_not_area_uniform() {
    let (big, r) = (2.0, 1.0);
    let p = fractions(|v| big + r * v.cos(), 0.0, 2.0 * PI);
    let cell = |x: &Vector3<f64>| {
        let rho = (x.x * x.x + x.y * x.y).sqrt();
        bin(x.z.atan2(rho - big).rem_euclid(2.0 * PI), 0.0, 2.0 * PI)
    };
    use rand::Rng;
    let angles: Vec<Vector3<f64>> = (0..N)
        .map(|i| {
            let mut rng = sample_rng(sample_seed(7, i));
            let (u, v): (f64, f64) = (
                rng.random_range(0.0..2.0 * PI),
                rng.random_range(0.0..2.0 * PI),
            );
            let rho = big + r * v.cos();
            Vector3::new(rho * u.cos(), rho * u.sin(), r * v.sin())
        })
        .collect();
    let chi = chi_square(&angles, cell, &p);
    assert!(chi > 10.0 * BOUND, "uniform angles: {chi}");
    let formula = SurfaceSpec::Implicit {
        phi: "(x1^2 + x2^2 + x3^2 + 3)^2 - 16*(x1^2 + x2^2)".into(),
        sample_box: Some([[-3.0, 3.0], [-3.0, 3.0], [-1.0, 1.0]]),
    };
    let sampler = PointSampler::new(&formula).unwrap();
    let newton: Vec<Vector3<f64>> = (0..N)
        .filter_map(|i| sampler.point(&mut sample_rng(sample_seed(8, i))))
        .collect();
    let chi = chi_square(&newton, cell, &p);
    assert!(chi > BOUND, "Newton from the box: {chi}");
}

/// A sample is a function of `(seed, index)`: drawn twice, in any order, it is the same.
#[test]
fn samples_depend_on_seed_and_index_alone() {
    let spec = SurfaceSpec::Torus {
        major_radius: 3.0,
        minor_radius: 1.0,
    };
    let sampler = PointSampler::new(&spec).unwrap();
    let at = |seed, i| {
        sampler
            .point(&mut sample_rng(sample_seed(seed, i)))
            .unwrap()
    };
    let forward: Vec<_> = (0..50).map(|i| at(3, i)).collect();
    let backward: Vec<_> = (0..50).rev().map(|i| at(3, i)).collect();
    assert!(forward.iter().eq(backward.iter().rev()));
    assert_ne!(at(3, 0), at(4, 0));
    assert_ne!(at(3, 0), at(3, 1));
    let missing = SurfaceSpec::Implicit {
        phi: "x3".into(),
        sample_box: None,
    };
    assert!(PointSampler::new(&missing).is_err());
}

/// A generator that always returns the same word: with 0 every circle and tube proposal is
/// `(-1, -1)`, rejected, so the rejection loops run to their cap.
#[derive(Debug, Clone, PartialEq)]
struct Stuck(u64);

impl rand::RngCore for Stuck {
    fn next_u32(&mut self) -> u32 {
        self.0 as u32
    }
    fn next_u64(&mut self) -> u64 {
        self.0
    }
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        dest.fill(0);
    }
}

/// One spec of every surface kind the sampler draws from (the tori thin, fat and by
/// default, the spheres at the origin and off it), for the tests that run on all of them.
fn every_surface() -> Vec<SurfaceSpec> {
    vec![
        SurfaceSpec::plane(),
        SurfaceSpec::sphere(1.0),
        SurfaceSpec::Sphere {
            radius: 2.0,
            center: [1.0, -1.0, 0.5],
        },
        SurfaceSpec::Hyperboloid { waist: 1.0 },
        SurfaceSpec::Torus {
            major_radius: 2.0,
            minor_radius: 1.0,
        },
        SurfaceSpec::Torus {
            major_radius: 1.0,
            minor_radius: 0.999,
        },
        SurfaceSpec::Torus {
            major_radius: 10.0,
            minor_radius: 0.01,
        },
        SurfaceSpec::Ellipsoid {
            semi_axes: [2.0, 1.0, 0.5],
        },
        SurfaceSpec::Cylinder { radius: 0.7 },
        SurfaceSpec::Implicit {
            phi: "x1^2 + 2*x2^2 + x3^4 - 1".into(),
            sample_box: Some([[-1.5, 1.5], [-1.5, 1.5], [-1.5, 1.5]]),
        },
    ]
}

/// Many samples at once (`points`, `points_and_tangents`, `sample_unit_circles`) are,
/// bit for bit, the samples drawn one at a time from the same generators, which end in
/// the same states: on every built-in surface (the torus also with a thin tube, whose
/// tube angle is rejected often, and a fat one), a formula surface, and with generators
/// that never accept (the caps' fallbacks).
#[test]
fn many_at_once_equal_one_at_a_time() {
    use chaplygin_geometry::sample::{
        sample_unit_circle, sample_unit_circles, sample_unit_tangent,
    };
    let specs = every_surface();
    for spec in &specs {
        let sampler = PointSampler::new(spec).unwrap();
        let seeds = |s| -> Vec<_> { (0..3000).map(|i| sample_rng(sample_seed(s, i))).collect() };
        let mut rngs = seeds(11);
        let mut alone = rngs.clone();
        let xs = sampler.points(&mut rngs);
        let one: Vec<_> = alone.iter_mut().map(|r| sampler.point(r)).collect();
        assert_eq!(xs, one, "{spec:?}");
        assert_eq!(rngs, alone, "{spec:?}");
        let mut rngs = seeds(12);
        let mut alone = rngs.clone();
        let both = sampler.points_and_tangents(&mut rngs);
        let surface = sampler.surface();
        for ((b, r), a) in both.iter().zip(&rngs).zip(&mut alone) {
            let x = sampler.point(a).unwrap();
            let t = sample_unit_tangent(surface, &x, a).unwrap();
            assert_eq!(*b, Some([x, t]), "{spec:?}");
            assert_eq!(r, a, "{spec:?}");
        }
    }
    let mut circles = vec![[0.0; 2]; 3];
    let mut stuck = vec![Stuck(0), Stuck(u64::MAX), Stuck(1 << 62)];
    let mut alone = stuck.clone();
    sample_unit_circles(&mut stuck, &mut circles);
    let one: Vec<_> = alone.iter_mut().map(sample_unit_circle).collect();
    assert_eq!(circles, one);
    assert_eq!(circles[0], [1.0, 0.0]);
    for spec in [
        SurfaceSpec::Torus {
            major_radius: 2.0,
            minor_radius: 1.0,
        },
        SurfaceSpec::sphere(1.0),
    ] {
        let sampler = PointSampler::new(&spec).unwrap();
        let mut stuck = vec![Stuck(0); 2];
        let mut alone = stuck.clone();
        let both = sampler.points_and_tangents(&mut stuck);
        for (b, a) in both.iter().zip(&mut alone) {
            let x = sampler.point(a).unwrap();
            assert_eq!(
                *b,
                Some([x, sample_unit_tangent(sampler.surface(), &x, a).unwrap()])
            );
        }
        assert_eq!(stuck, alone);
    }
    // The torus at v = 0 and the longitude (1, 0): the outer equator's point (R + r, 0, 0).
    let torus = PointSampler::new(&SurfaceSpec::Torus {
        major_radius: 2.0,
        minor_radius: 1.0,
    })
    .unwrap();
    assert_eq!(
        torus.points(&mut [Stuck(0)]),
        [Some(Vector3::new(3.0, 0.0, 0.0))]
    );
}

/// The tangents in the frame of the draws (`for_points_and_tangents_from_draws`): the
/// points and the generators' states are `points_and_tangents`'s bit for bit; the
/// tangents unit and perpendicular to the surface's normal at the point to rounding, on
/// the torus (thin, fat and the default tube), on spheres (off the origin too), and the
/// generators that never accept; on the spheres within 4 ulps of `points_and_tangents`'s
/// tangents, on the tori uniform on the tangent circle (another axis: other tangents);
/// the other surfaces draw exactly `points_and_tangents`.
#[test]
fn tangents_from_the_draws_equal_the_exact_ones_to_rounding() {
    let specs = every_surface();
    let eps = f64::EPSILON;
    for spec in &specs {
        let sampler = PointSampler::new(spec).unwrap();
        let lanes = matches!(spec, SurfaceSpec::Torus { .. } | SurfaceSpec::Sphere { .. });
        let mut rngs: Vec<_> = (0..3000).map(|i| sample_rng(sample_seed(13, i))).collect();
        let mut again = rngs.clone();
        let exact = sampler.points_and_tangents(&mut again);
        let mut drawn = Vec::new();
        sampler.for_points_and_tangents_from_draws(&mut rngs, |i, d| {
            assert_eq!(i, drawn.len());
            drawn.push(d);
        });
        assert_eq!(rngs, again, "{spec:?}");
        assert_eq!(drawn.len(), exact.len());
        if !lanes {
            assert_eq!(drawn, exact, "{spec:?}");
            continue;
        }
        // The normal at the point loses `log10(R / r)` digits to the cancellation in
        // `|(x1, x2)| - R` on a thin torus (the normal of the draws does not): the exact
        // tangents are that far from the drawn ones.
        let conditioning = match spec {
            SurfaceSpec::Torus {
                major_radius,
                minor_radius,
            } => 1.0 + major_radius / minor_radius,
            _ => 1.0,
        };
        let torus = matches!(spec, SurfaceSpec::Torus { .. });
        // On a torus: the heading's cosine and sine against the longitude's direction at
        // the point, whose moments uniform on the circle are E[cos] = E[sin cos] = 0 and
        // E[cos^2] = 1/2.
        let mut moments = [0.0; 3];
        for (d, e) in drawn.iter().zip(&exact) {
            let ([x, t], Some([x_exact, t_exact])) = (d.unwrap(), *e) else {
                panic!("{spec:?}: not drawn");
            };
            assert_eq!(x, x_exact, "{spec:?}");
            if torus {
                let along = Vector3::new(-x.y, x.x, 0.0).normalize();
                let n = sampler.surface().normal(&x).normalize();
                let (cos, sin) = (t.dot(&along), t.dot(&n.cross(&along)));
                for (m, v) in moments.iter_mut().zip([cos, sin * cos, cos * cos]) {
                    *m += v / drawn.len() as f64;
                }
            } else {
                assert!(
                    (t - t_exact).amax() <= 4.0 * eps * conditioning,
                    "{spec:?}: {t} vs {t_exact}"
                );
            }
            assert!((t.norm() - 1.0).abs() <= 4.0 * eps, "{spec:?}: {t}");
            let n = sampler.surface().normal(&x).normalize();
            assert!(
                n.dot(&t).abs() <= 4.0 * eps * conditioning,
                "{spec:?}: {t} at {x}"
            );
        }
        if torus {
            // 3000 samples: the standard errors are sqrt(1/2 / 3000) = 0.013 for E[cos]
            // and sqrt(1/8 / 3000) = 0.0065 for the others; five of them (seeded, so the
            // test is deterministic; a heading tied to the point's frame would miss).
            let [c, sc, cc] = moments;
            assert!(c.abs() <= 0.065, "{spec:?}: E[cos] = {c}");
            assert!(sc.abs() <= 0.033, "{spec:?}: E[sin cos] = {sc}");
            assert!((cc - 0.5).abs() <= 0.033, "{spec:?}: E[cos^2] = {cc}");
        }
    }
    for spec in [
        SurfaceSpec::Torus {
            major_radius: 2.0,
            minor_radius: 1.0,
        },
        SurfaceSpec::sphere(1.0),
    ] {
        let sampler = PointSampler::new(&spec).unwrap();
        let mut stuck = vec![Stuck(0); 2];
        let mut again = stuck.clone();
        let exact = sampler.points_and_tangents(&mut again);
        let mut drawn = Vec::new();
        sampler.for_points_and_tangents_from_draws(&mut stuck, |_, d| drawn.push(d));
        assert_eq!(stuck, again);
        for (d, e) in drawn.iter().zip(&exact) {
            let ([x, t], Some([x_exact, t_exact])) = (d.unwrap(), *e) else {
                panic!("{spec:?}: not drawn");
            };
            assert_eq!(x, x_exact);
            if matches!(spec, SurfaceSpec::Torus { .. }) {
                let n = sampler.surface().normal(&x).normalize();
                assert!((t.norm() - 1.0).abs() <= 4.0 * eps && n.dot(&t).abs() <= 4.0 * eps);
            } else {
                assert!((t - t_exact).amax() <= 4.0 * eps, "{t} vs {t_exact}");
            }
        }
    }
}
