//! The surface as a triangle mesh, extracted from `phi` alone (so every surface, a
//! formula's too, has one), its wire-frame (sections of the mesh by planes), and the box
//! they fill.
//!
//! The mesh is the zero set of `phi` sampled on a grid over a box around the surface and
//! the path, by marching tetrahedra: each grid cell is cut into the six tetrahedra of
//! its Kuhn triangulation (along the diagonal from its lowest to its highest corner, so
//! neighbouring cells share faces and the mesh has no cracks), and each tetrahedron
//! whose corners differ in the sign of `phi` contributes the one or two triangles that
//! interpolate `phi = 0` linearly along its edges. Vertices carry the surface's unit
//! normal `n(x)`.

use chaplygin_geometry::{AnySurface, Surface};
use nalgebra::Vector3;
use std::collections::HashMap;

/// Grid cells along the longest side of the box.
pub(crate) const CELLS: usize = 40;

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub(crate) lo: [f64; 3],
    pub(crate) hi: [f64; 3],
}

impl Bounds {
    fn around(centre: [f64; 3], half: [f64; 3]) -> Self {
        Self {
            lo: [
                centre[0] - half[0],
                centre[1] - half[1],
                centre[2] - half[2],
            ],
            hi: [
                centre[0] + half[0],
                centre[1] + half[1],
                centre[2] + half[2],
            ],
        }
    }

    /// The smallest box holding every finite point, if any.
    fn of(points: &[[f64; 3]]) -> Option<Self> {
        let mut out: Option<Self> = None;
        for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            let b = out.get_or_insert(Self { lo: *p, hi: *p });
            for ((lo, hi), &c) in b.lo.iter_mut().zip(b.hi.iter_mut()).zip(p) {
                *lo = lo.min(c);
                *hi = hi.max(c);
            }
        }
        out
    }

    fn union(self, other: Self) -> Self {
        let mut out = self;
        for ((lo, hi), (olo, ohi)) in out
            .lo
            .iter_mut()
            .zip(out.hi.iter_mut())
            .zip(other.lo.iter().zip(&other.hi))
        {
            *lo = lo.min(*olo);
            *hi = hi.max(*ohi);
        }
        out
    }

    /// The box grown by `fraction` of its largest side on every side.
    fn padded(self, fraction: f64) -> Self {
        let d = fraction * self.sides().iter().fold(0.0, |m: f64, &s| m.max(s));
        Self {
            lo: self.lo.map(|c| c - d),
            hi: self.hi.map(|c| c + d),
        }
    }

    fn sides(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        for ((s, lo), hi) in out.iter_mut().zip(&self.lo).zip(&self.hi) {
            *s = hi - lo;
        }
        out
    }

    pub(crate) fn centre(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        for ((c, lo), hi) in out.iter_mut().zip(&self.lo).zip(&self.hi) {
            *c = 0.5 * (lo + hi);
        }
        out
    }
}

/// The largest `|x3 - c3|` along the path (for the unbounded surfaces).
fn height(path: &[[f64; 3]], c3: f64) -> f64 {
    path.iter().map(|p| (p[2] - c3).abs()).fold(0.0, f64::max)
}

/// The part of space to mesh: a closed built-in whole; the hyperboloid and the cylinder
/// up to a little past the path's height; a plane or a formula surface in a cube around
/// the path. Always holds the path.
pub(crate) fn bounds(surface: &AnySurface, path: &[[f64; 3]]) -> Bounds {
    let of_path = Bounds::of(path);
    let around_path = || {
        let b = of_path.unwrap_or(Bounds {
            lo: [-1.0; 3],
            hi: [1.0; 3],
        });
        let c = b.centre();
        let extent = b.sides().iter().fold(0.0, |m: f64, &s| m.max(s));
        let scale = c
            .iter()
            .fold(surface.length_scale(), |m: f64, x| m.max(x.abs()));
        let half = if extent > 1e-9 * scale {
            0.7 * extent
        } else {
            0.5 * scale
        };
        Bounds::around(c, [half; 3])
    };
    let surface_box = match surface {
        AnySurface::Plane(_) | AnySurface::Formula(_) => around_path(),
        AnySurface::Sphere(s) => {
            let c = s.center();
            Bounds::around([c.x, c.y, c.z], [s.radius(); 3])
        }
        AnySurface::Ellipsoid(e) => {
            let a = e.semi_axes();
            Bounds::around([0.0; 3], [a.x, a.y, a.z])
        }
        AnySurface::Torus(t) => {
            let (big, small) = (t.major_radius(), t.minor_radius());
            Bounds::around([0.0; 3], [big + small, big + small, small])
        }
        AnySurface::Hyperboloid(h) => {
            let a = h.waist();
            let v = (height(path, 0.0) / a).max(1.0) * 1.1;
            let rho = a * (1.0 + v * v).sqrt();
            Bounds::around([0.0; 3], [rho, rho, a * v])
        }
        AnySurface::Cylinder(c) => {
            let r = c.radius();
            Bounds::around([0.0; 3], [r, r, height(path, 0.0).max(r) * 1.1])
        }
    };
    let out = match of_path {
        Some(p) => surface_box.union(p),
        None => surface_box,
    };
    out.padded(0.03)
}

/// Triangles with a unit normal at every vertex.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Mesh {
    pub(crate) vertices: Vec<[f64; 3]>,
    pub(crate) normals: Vec<[f64; 3]>,
    /// Counter-clockwise seen from the side the normals point to.
    pub(crate) triangles: Vec<[u32; 3]>,
}

/// The six tetrahedra of a cube: the axes in the order each one steps along.
const KUHN: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

/// The grid: `n` cells per axis over `bounds`, `phi` at every node.
struct Grid {
    lo: [f64; 3],
    step: [f64; 3],
    nodes: [usize; 3],
    phi: Vec<f64>,
}

impl Grid {
    fn new(surface: &AnySurface, bounds: &Bounds, cells: usize) -> Self {
        let sides = bounds.sides();
        let longest = sides.iter().fold(0.0, |m: f64, &s| m.max(s));
        let h = longest / cells.max(1) as f64;
        let count = sides.map(|s| {
            let n = if h > 0.0 { (s / h).ceil() } else { 1.0 };
            (n as usize).clamp(1, cells.max(1))
        });
        let mut step = [0.0; 3];
        for ((st, s), n) in step.iter_mut().zip(sides).zip(count) {
            *st = s / n as f64;
        }
        let nodes = count.map(|n| n + 1);
        let mut grid = Self {
            lo: bounds.lo,
            step,
            nodes,
            phi: Vec::with_capacity(nodes.iter().product()),
        };
        for k in 0..nodes[2] {
            for j in 0..nodes[1] {
                for i in 0..nodes[0] {
                    let p = grid.point([i, j, k]);
                    let value = surface.phi(&Vector3::from(p));
                    grid.phi.push(value);
                }
            }
        }
        grid
    }

    fn point(&self, g: [usize; 3]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (((o, lo), st), gi) in out.iter_mut().zip(&self.lo).zip(&self.step).zip(g) {
            *o = lo + st * gi as f64;
        }
        out
    }

    fn flat(&self, g: [usize; 3]) -> usize {
        g[0] + self.nodes[0] * (g[1] + self.nodes[1] * g[2])
    }

    fn value(&self, g: [usize; 3]) -> f64 {
        self.phi.get(self.flat(g)).copied().unwrap_or(f64::NAN)
    }
}

/// Builds the mesh, one vertex per crossed grid edge.
struct Builder<'a> {
    surface: &'a AnySurface,
    grid: &'a Grid,
    edges: HashMap<(usize, usize), u32>,
    mesh: Mesh,
}

impl Builder<'_> {
    /// The vertex where `phi = 0` on the grid edge `a-b` (`phi` of opposite signs).
    fn crossing(&mut self, a: [usize; 3], b: [usize; 3]) -> u32 {
        let (ia, ib) = (self.grid.flat(a), self.grid.flat(b));
        let key = (ia.min(ib), ia.max(ib));
        if let Some(&v) = self.edges.get(&key) {
            return v;
        }
        let (va, vb) = (self.grid.value(a), self.grid.value(b));
        let t = va / (va - vb);
        let (pa, pb) = (self.grid.point(a), self.grid.point(b));
        let mut p = [0.0; 3];
        for ((p, a), b) in p.iter_mut().zip(pa).zip(pb) {
            *p = a + t * (b - a);
        }
        // A closed-form normal need not be unit off `M`.
        let n = self
            .surface
            .normal(&Vector3::from(p))
            .try_normalize(0.0)
            .unwrap_or_else(|| Vector3::repeat(f64::NAN));
        let v = self.mesh.vertices.len() as u32;
        self.mesh.vertices.push(p);
        self.mesh.normals.push([n.x, n.y, n.z]);
        self.edges.insert(key, v);
        v
    }

    fn tetrahedron(&mut self, corners: [[usize; 3]; 4]) {
        let values = corners.map(|c| self.grid.value(c));
        if values.iter().any(|v| !v.is_finite()) {
            return;
        }
        let inside = values.map(|v| v < 0.0);
        let (ins, outs): (Vec<usize>, Vec<usize>) =
            (0..4).partition(|&i| inside.get(i).copied().unwrap_or(false));
        let c = |i: &usize| corners.get(*i).copied().unwrap_or_default();
        match (ins.as_slice(), outs.as_slice()) {
            ([one], [a, b, d]) | ([a, b, d], [one]) => {
                let t = [
                    self.crossing(c(one), c(a)),
                    self.crossing(c(one), c(b)),
                    self.crossing(c(one), c(d)),
                ];
                self.triangle(t);
            }
            ([a, b], [p, q]) => {
                let ap = self.crossing(c(a), c(p));
                let aq = self.crossing(c(a), c(q));
                let bq = self.crossing(c(b), c(q));
                let bp = self.crossing(c(b), c(p));
                self.triangle([ap, aq, bq]);
                self.triangle([ap, bq, bp]);
            }
            _ => {}
        }
    }

    /// Adds a triangle turned to face along its vertices' normals; a degenerate one is
    /// left out.
    fn triangle(&mut self, t: [u32; 3]) {
        let at = |i: u32| -> Vector3<f64> {
            Vector3::from(
                self.mesh
                    .vertices
                    .get(i as usize)
                    .copied()
                    .unwrap_or_default(),
            )
        };
        let normal = |i: u32| -> Vector3<f64> {
            let n = Vector3::from(
                self.mesh
                    .normals
                    .get(i as usize)
                    .copied()
                    .unwrap_or_default(),
            );
            if n.iter().all(|c| c.is_finite()) {
                n
            } else {
                Vector3::zeros()
            }
        };
        let [a, b, c] = t;
        let face = (at(b) - at(a)).cross(&(at(c) - at(a)));
        if face.norm() == 0.0 || face.norm().is_nan() {
            return;
        }
        let reference = normal(a) + normal(b) + normal(c);
        self.mesh.triangles.push(if face.dot(&reference) < 0.0 {
            [a, c, b]
        } else {
            t
        });
    }
}

/// The mesh of `{phi = 0}` inside `bounds`, `cells` grid cells along its longest side.
/// Where `phi` is not finite at a corner, that tetrahedron is left out; where `n` is not
/// defined (`grad phi = 0`), the vertex gets the mean of its triangles' normals.
pub(crate) fn isosurface(surface: &AnySurface, bounds: &Bounds, cells: usize) -> Mesh {
    let grid = Grid::new(surface, bounds, cells);
    let mut builder = Builder {
        surface,
        grid: &grid,
        edges: HashMap::new(),
        mesh: Mesh::default(),
    };
    let [nx, ny, nz] = grid.nodes.map(|n| n - 1);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for axes in KUHN {
                    let mut g = [i, j, k];
                    let mut corners = [g; 4];
                    for (corner, axis) in corners.iter_mut().skip(1).zip(axes) {
                        if let Some(c) = g.get_mut(axis) {
                            *c += 1;
                        }
                        *corner = g;
                    }
                    builder.tetrahedron(corners);
                }
            }
        }
    }
    let mut mesh = builder.mesh;
    repair_normals(&mut mesh);
    mesh
}

/// Replaces the non-finite normals by the mean of the adjacent faces' normals.
fn repair_normals(mesh: &mut Mesh) {
    if mesh.normals.iter().flatten().all(|c| c.is_finite()) {
        return;
    }
    let mut sum = vec![Vector3::<f64>::zeros(); mesh.vertices.len()];
    let at = |i: u32| Vector3::from(mesh.vertices.get(i as usize).copied().unwrap_or_default());
    for &[a, b, c] in &mesh.triangles {
        let face = (at(b) - at(a)).cross(&(at(c) - at(a)));
        for v in [a, b, c] {
            if let Some(s) = sum.get_mut(v as usize) {
                *s += face;
            }
        }
    }
    for (n, s) in mesh.normals.iter_mut().zip(sum) {
        if !n.iter().all(|c| c.is_finite()) {
            let s = s.try_normalize(0.0).unwrap_or_else(Vector3::z);
            *n = [s.x, s.y, s.z];
        }
    }
}

/// The curves where the plane `{x : u . x = offset}` cuts the mesh, as polylines (a
/// closed curve repeats its first point at the end).
pub(crate) fn section(mesh: &Mesh, u: [f64; 3], offset: f64) -> Vec<Vec<[f64; 3]>> {
    let u = Vector3::from(u);
    let d: Vec<f64> = mesh
        .vertices
        .iter()
        .map(|v| u.dot(&Vector3::from(*v)) - offset)
        .collect();
    let side = |i: u32| d.get(i as usize).is_some_and(|&x| x < 0.0);
    let mut next: HashMap<(u32, u32), Vec<(u32, u32)>> = HashMap::new();
    for &[a, b, c] in &mesh.triangles {
        let cut: Vec<(u32, u32)> = [(a, b), (b, c), (c, a)]
            .into_iter()
            .filter(|&(p, q)| side(p) != side(q))
            .map(|(p, q)| (p.min(q), p.max(q)))
            .collect();
        if let [p, q] = cut.as_slice() {
            next.entry(*p).or_default().push(*q);
            next.entry(*q).or_default().push(*p);
        }
    }
    let point = |(p, q): (u32, u32)| -> [f64; 3] {
        let (dp, dq) = (
            d.get(p as usize).copied().unwrap_or(0.0),
            d.get(q as usize).copied().unwrap_or(0.0),
        );
        let t = dp / (dp - dq);
        let (vp, vq) = (
            Vector3::from(mesh.vertices.get(p as usize).copied().unwrap_or_default()),
            Vector3::from(mesh.vertices.get(q as usize).copied().unwrap_or_default()),
        );
        let x = vp + (vq - vp) * t;
        [x.x, x.y, x.z]
    };
    // Open curves from their ends first, then the closed ones; in a fixed order.
    let mut keys: Vec<(u32, u32)> = next.keys().copied().collect();
    keys.sort_unstable_by_key(|k| (next.get(k).map_or(0, Vec::len) != 1, *k));
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for start in keys {
        if !seen.insert(start) {
            continue;
        }
        let mut line = vec![point(start)];
        let mut current = start;
        loop {
            let step = next
                .get(&current)
                .and_then(|ns| ns.iter().find(|n| !seen.contains(*n)).copied());
            match step {
                Some(n) => {
                    seen.insert(n);
                    line.push(point(n));
                    current = n;
                }
                None => {
                    if next.get(&current).is_some_and(|ns| ns.contains(&start)) && line.len() > 2 {
                        line.push(point(start));
                    }
                    break;
                }
            }
        }
        if line.len() > 1 {
            out.push(line);
        }
    }
    out
}

/// Sections by 9 evenly spaced planes of each of two families: for the built-in
/// surfaces (spheres, ellipsoids, tori, hyperboloids, cylinders, all about the `x3`
/// axis) parallels (`x3 = c`) and meridians (planes through the vertical axis of the
/// box's centre, every 20 degrees); for a plane or a formula surface, whose shape is not
/// known, the planes `x1 = c` and `x2 = c` (a graph `x3 = f(x1, x2)` gets its grid lines).
pub(crate) fn wireframe(surface: &AnySurface, mesh: &Mesh, bounds: &Bounds) -> Vec<Vec<[f64; 3]>> {
    let c = bounds.centre();
    let level = |axis: usize, i: u32| {
        let lo = bounds.lo.get(axis).copied().unwrap_or(0.0);
        let hi = bounds.hi.get(axis).copied().unwrap_or(0.0);
        lo + (hi - lo) * f64::from(i) / 10.0
    };
    let mut out = Vec::new();
    if matches!(surface, AnySurface::Plane(_) | AnySurface::Formula(_)) {
        for i in 1..=9 {
            out.extend(section(mesh, [1.0, 0.0, 0.0], level(0, i)));
        }
        for i in 1..=9 {
            out.extend(section(mesh, [0.0, 1.0, 0.0], level(1, i)));
        }
        return out;
    }
    for i in 1..=9 {
        out.extend(section(mesh, [0.0, 0.0, 1.0], level(2, i)));
    }
    for i in 0..9 {
        let angle = std::f64::consts::PI * f64::from(i) / 9.0;
        let u = [-angle.sin(), angle.cos(), 0.0];
        out.extend(section(mesh, u, u[0] * c[0] + u[1] * c[1]));
    }
    out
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use chaplygin_geometry::{FormulaSurface, Sphere, Torus};

    /// Every vertex lies on the sphere to the interpolation error along a cell's edge
    /// (of length at most its diagonal `h`; the linear root of `phi` is off by at most
    /// `h^2 / (4 r)`, twice a chord's sagitta), the normals are the radial unit vectors,
    /// the triangles face outwards, and the mesh is closed: every edge is shared by two
    /// triangles.
    #[test]
    fn a_sphere_is_a_closed_mesh_on_the_sphere() {
        let s: AnySurface = Sphere::centered(2.0).unwrap().into();
        let b = bounds(&s, &[[2.0, 0.0, 0.0]]);
        let mesh = isosurface(&s, &b, 24);
        assert!(mesh.triangles.len() > 1000, "{}", mesh.triangles.len());
        let h = 2.0 * 2.0 * 1.06 / 24.0 * 3f64.sqrt();
        for (v, n) in mesh.vertices.iter().zip(&mesh.normals) {
            let x = Vector3::from(*v);
            assert!((x.norm() - 2.0).abs() < h * h / 8.0, "{}", x.norm());
            assert!((Vector3::from(*n) - x.normalize()).norm() < 1e-12);
        }
        let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
        for &[a, b, c] in &mesh.triangles {
            let (pa, pb, pc) = (
                Vector3::from(mesh.vertices[a as usize]),
                Vector3::from(mesh.vertices[b as usize]),
                Vector3::from(mesh.vertices[c as usize]),
            );
            assert!((pb - pa).cross(&(pc - pa)).dot(&(pa + pb + pc)) > 0.0);
            for (p, q) in [(a, b), (b, c), (c, a)] {
                *edges.entry((p.min(q), p.max(q))).or_default() += 1;
            }
        }
        assert!(edges.values().all(|&k| k == 2));
    }

    /// A formula surface gets a mesh too, and its sections are curves on it: the
    /// paraboloid `x3 = x1^2 + x2^2` cut by `x3 = 1` is the unit circle.
    #[test]
    fn a_formula_surface_has_a_mesh_and_sections() {
        let s: AnySurface = FormulaSurface::new("x3 - x1^2 - x2^2").unwrap().into();
        let path = [[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 0.0, 0.0]];
        let b = bounds(&s, &path);
        let mesh = isosurface(&s, &b, 40);
        assert!(!mesh.triangles.is_empty());
        let circle = section(&mesh, [0.0, 0.0, 1.0], 1.0);
        assert_eq!(circle.len(), 1);
        let line = &circle[0];
        assert_eq!(line.first(), line.last(), "closed");
        for p in line {
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            assert!((r - 1.0).abs() < 0.02, "{r}");
            assert!((p[2] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn the_torus_wireframe_has_parallels_and_meridians() {
        let s: AnySurface = Torus::new(5.0, 2.0).unwrap().into();
        let b = bounds(&s, &[[7.0, 0.0, 0.0]]);
        let mesh = isosurface(&s, &b, CELLS);
        let wire = wireframe(&s, &mesh, &b);
        // Two circles per parallel, two tube sections per meridian plane.
        assert_eq!(wire.len(), 9 * 2 + 9 * 2);
    }
}
