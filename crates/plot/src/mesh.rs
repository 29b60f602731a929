//! Wire-frames of the built-in surfaces (parameter lines) and the box they fill.

use chaplygin_geometry::AnySurface;
use std::f64::consts::{PI, TAU};

/// Points along each parameter line.
const POINTS: usize = 97;

/// `count` lines of `f(s, t)`: `s` fixed per line over `s_range` (ends included unless
/// `periodic`), `t` running over `t_range`.
fn lines(
    count: usize,
    s_range: (f64, f64),
    periodic: bool,
    t_range: (f64, f64),
    f: &dyn Fn(f64, f64) -> [f64; 3],
) -> Vec<Vec<[f64; 3]>> {
    let denominator = if periodic {
        count
    } else {
        count.saturating_sub(1).max(1)
    };
    (0..count)
        .map(|i| {
            let s = s_range.0 + (s_range.1 - s_range.0) * i as f64 / denominator as f64;
            (0..POINTS)
                .map(|k| {
                    let t = t_range.0 + (t_range.1 - t_range.0) * k as f64 / (POINTS - 1) as f64;
                    f(s, t)
                })
                .collect()
        })
        .collect()
}

/// The largest `|x3 - c3|` along the path (for the unbounded surfaces).
fn height(path: &[[f64; 3]], c3: f64) -> f64 {
    path.iter().map(|p| (p[2] - c3).abs()).fold(0.0, f64::max)
}

/// The wire-frame of `surface` (empty for a plane, drawn in 2D, and for a surface from a
/// formula, which has no parametrisation to draw lines of), covering `path`.
pub(crate) fn wireframe(surface: &AnySurface, path: &[[f64; 3]]) -> Vec<Vec<[f64; 3]>> {
    match surface {
        AnySurface::Plane(_) | AnySurface::Formula(_) => Vec::new(),
        AnySurface::Sphere(s) => {
            let (c, r) = (*s.center(), s.radius());
            let f = move |theta: f64, phi: f64| {
                [
                    c.x + r * theta.sin() * phi.cos(),
                    c.y + r * theta.sin() * phi.sin(),
                    c.z + r * theta.cos(),
                ]
            };
            // Parallels every 22.5 degrees (poles left out), meridians every 22.5 degrees.
            let mut out = lines(7, (PI / 8.0, 7.0 * PI / 8.0), false, (0.0, TAU), &f);
            out.extend(lines(16, (0.0, TAU), true, (0.0, PI), &|phi, theta| {
                f(theta, phi)
            }));
            out
        }
        AnySurface::Ellipsoid(e) => {
            let a = *e.semi_axes();
            let f = move |theta: f64, phi: f64| {
                [
                    a.x * theta.sin() * phi.cos(),
                    a.y * theta.sin() * phi.sin(),
                    a.z * theta.cos(),
                ]
            };
            let mut out = lines(7, (PI / 8.0, 7.0 * PI / 8.0), false, (0.0, TAU), &f);
            out.extend(lines(16, (0.0, TAU), true, (0.0, PI), &|phi, theta| {
                f(theta, phi)
            }));
            out
        }
        AnySurface::Hyperboloid(h) => {
            let a = h.waist();
            // Up to a little past the path's height, at least to |x3| = a.
            let v_max = (height(path, 0.0) / a).max(1.0) * 1.1;
            let f = move |v: f64, t: f64| {
                let rho = a * (1.0 + v * v).sqrt();
                [rho * t.cos(), rho * t.sin(), a * v]
            };
            let mut out = lines(9, (-v_max, v_max), false, (0.0, TAU), &f);
            out.extend(lines(24, (0.0, TAU), true, (-v_max, v_max), &|t, v| {
                f(v, t)
            }));
            out
        }
        AnySurface::Torus(t) => {
            let (big, small) = (t.major_radius(), t.minor_radius());
            let f = move |u: f64, v: f64| {
                let rho = big + small * v.cos();
                [rho * u.cos(), rho * u.sin(), small * v.sin()]
            };
            // Meridians (u fixed) and parallels (v fixed).
            let mut out = lines(24, (0.0, TAU), true, (0.0, TAU), &f);
            out.extend(lines(12, (0.0, TAU), true, (0.0, TAU), &|v, u| f(u, v)));
            out
        }
        AnySurface::Cylinder(c) => {
            let r = c.radius();
            let z_max = height(path, 0.0).max(r) * 1.1;
            let f = move |z: f64, t: f64| [r * t.cos(), r * t.sin(), z];
            let mut out = lines(7, (-z_max, z_max), false, (0.0, TAU), &f);
            out.extend(lines(16, (0.0, TAU), true, (-z_max, z_max), &|t, z| {
                f(z, t)
            }));
            out
        }
    }
}

/// A cube (equal ranges on every axis, so that shapes are not distorted) around the
/// wire-frame and the path: `(centre, half side)`.
pub(crate) fn cube(wire: &[Vec<[f64; 3]>], path: &[[f64; 3]]) -> ([f64; 3], f64) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in wire.iter().flatten().chain(path) {
        for ((lo, hi), &x) in lo.iter_mut().zip(hi.iter_mut()).zip(p) {
            if x.is_finite() {
                *lo = lo.min(x);
                *hi = hi.max(x);
            }
        }
    }
    let mut centre = [0.0; 3];
    let mut half: f64 = 0.0;
    for ((centre, lo), hi) in centre.iter_mut().zip(lo).zip(hi) {
        if lo <= hi {
            *centre = 0.5 * (lo + hi);
            half = half.max(0.5 * (hi - lo));
        }
    }
    if !(half > 0.0 && half.is_finite()) {
        half = 1.0;
    }
    (centre, half * 1.05)
}
