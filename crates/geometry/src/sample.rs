//! Seeded random sampling of points on the built-in surfaces, of unit tangent vectors,
//! of directions on S^2 and of rotations; for tests, benchmarks and randomised planners.
//!
//! Every sampler takes the generator as `&mut R` with `R: Rng + ?Sized`, so a seeded
//! `StdRng` (reproducible) or a `&mut dyn RngCore` both work. The distributions are
//! exact (uniform with respect to surface area, by inversion or rejection), and the
//! points lie on the surface to rounding: `|phi(x)| <= 1e-12` for surfaces of size
//! `O(1)`-`O(10)` (`tests/sample.rs` checks this).
//!
//! No sampler calls a trigonometric function: an angle uniform on `[0, 2 pi)` is drawn as
//! its point `(cos t, sin t)` of the unit circle ([`sample_unit_circle`], by rejection),
//! which gives the same distribution at a fraction of the cost of `sin_cos`.
//!
//! The plane, cylinder and hyperboloid are unbounded; [`SampleSurface::sample_point`]
//! uses a stated default region for them ([`DEFAULT_PLANE_HALF_WIDTH`],
//! [`DEFAULT_HEIGHT_FACTOR`]) and [`sample_plane_point`], [`sample_cylinder_point`],
//! [`sample_hyperboloid_point`] take the region explicitly.
//!
//! [`PointSampler`] draws from any surface a request names (a [`SurfaceSpec`]): the
//! closed forms above on every built-in, Newton projection of box samples only for a
//! formula surface (whose distribution it documents). [`sample_seed`] and [`sample_rng`]
//! make a sample a function of `(seed, index)` alone, for sweeps that must not depend on
//! threads or shards.
//!
//! Many samples at once, each from its own generator ([`PointSampler::points`],
//! [`PointSampler::points_and_tangents`], [`sample_unit_circles`]): every generator is
//! advanced, and every value drawn, exactly as the one-sample function on that generator
//! alone would (bit for bit), but the rejection steps run in rounds over the samples
//! still rejecting, with no branch on the data inside a round, and the divisions and
//! square roots of the accepted draws in straight loops: the samples' arithmetic
//! overlaps instead of waiting on one sample's data-dependent branch after another.
//!
//! ```
//! use chaplygin_geometry::sample::{SampleSurface, sample_unit_tangent};
//! use chaplygin_geometry::{Surface, Torus};
//! use rand::{SeedableRng, rngs::StdRng};
//! use approx::assert_relative_eq;
//!
//! let torus = Torus::new(5.0, 2.0).unwrap();
//! let mut rng = StdRng::seed_from_u64(7);
//! let x = torus.sample_point(&mut rng);
//! assert!(torus.phi(&x).abs() <= 1e-12);
//! let t = sample_unit_tangent(&torus, &x, &mut rng).unwrap();
//! assert_relative_eq!(t.norm(), 1.0, epsilon = 1e-15);
//! assert!(torus.normal(&x).dot(&t).abs() <= 1e-15);
//! ```

use crate::any::AnySurface;
use crate::error::GeometryError;
use crate::project::{ProjectionOptions, project_point};
use crate::s2::any_perpendicular;
use crate::spec::{SurfaceSpec, SurfaceSpecError};
use crate::surface::Surface;
use crate::surfaces::{Cylinder, Ellipsoid, Hyperboloid, Plane, Sphere, Torus, length};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;
use thiserror::Error;

/// The half-width of the square (about [`Plane::point`], sides along
/// [`any_perpendicular`]`(n)` and `n x` that) that [`SampleSurface::sample_point`] samples
/// a [`Plane`] on. The plane has no length scale of its own, so this is a unit square
/// `[-1, 1]^2`; use [`sample_plane_point`] for another extent.
pub const DEFAULT_PLANE_HALF_WIDTH: f64 = 1.0;

/// [`SampleSurface::sample_point`] samples a [`Cylinder`] of radius `r` on
/// `|x3| <= DEFAULT_HEIGHT_FACTOR * r` and a [`Hyperboloid`] of waist `a` on
/// `|x3| <= DEFAULT_HEIGHT_FACTOR * a`. Use [`sample_cylinder_point`],
/// [`sample_hyperboloid_point`] for another height.
pub const DEFAULT_HEIGHT_FACTOR: f64 = 2.0;

/// Rejection loops give up after this many proposals and return the last one. Every
/// acceptance probability here is bounded below (by `min a_i / max a_i` for the
/// ellipsoid, `(pi / 4) (R - r)/(R + r)` for the torus, `a / sqrt(a^2 + 2 h^2)` for the
/// hyperboloid), so for any sane parameters the cap is never reached (the chance is
/// below `(1 - p)^10000`); it only keeps the loop bounded.
const MAX_REJECTIONS: usize = 10_000;

/// A surface that seeded random points can be drawn from.
pub trait SampleSurface: Surface {
    /// A random point of the surface (`|phi| <= 1e-12` at sizes `O(1)`-`O(10)`), uniform
    /// with respect to surface area on the region stated by each implementation.
    fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> Vector3<f64>;
}

/// A uniform random point `(cos t, sin t)` of the unit circle, `t` uniform on
/// `[0, 2 pi)`, without trigonometry (von Neumann 1951): `(u, v)` uniform on `[-1, 1)^2`
/// is accepted inside the unit disk (probability `pi / 4`), where its angle is uniform,
/// and mapped to the doubled angle `((u^2 - v^2) / s, 2 u v / s)`, `s = u^2 + v^2`
/// (doubling an angle uniform on the circle keeps it uniform). Unit to rounding.
///
/// ```
/// use chaplygin_geometry::sample::sample_unit_circle;
/// use rand::{SeedableRng, rngs::StdRng};
/// let [c, s] = sample_unit_circle(&mut StdRng::seed_from_u64(1));
/// assert!((c.hypot(s) - 1.0).abs() <= 1e-15);
/// ```
pub fn sample_unit_circle<R: Rng + ?Sized>(rng: &mut R) -> [f64; 2] {
    for _ in 0..MAX_REJECTIONS {
        let (accepted, uv) = circle_trial(rng);
        if accepted {
            return doubled_angle(uv);
        }
    }
    [1.0, 0.0]
}

/// One proposal of [`sample_unit_circle`]: `(u, v)` uniform on `[-1, 1)^2` and whether it
/// is accepted (inside the unit disk, not the origin).
#[inline(always)]
fn circle_trial<R: Rng + ?Sized>(rng: &mut R) -> (bool, [f64; 2]) {
    let u = 2.0 * rng.random::<f64>() - 1.0;
    let v = 2.0 * rng.random::<f64>() - 1.0;
    let s = u * u + v * v;
    ((s < 1.0) & (s > 0.0), [u, v])
}

/// The point of the unit circle at twice the angle of the accepted `(u, v)`.
#[inline(always)]
fn doubled_angle([u, v]: [f64; 2]) -> [f64; 2] {
    let s = u * u + v * v;
    [(u * u - v * v) / s, 2.0 * u * v / s]
}

/// Runs `trial` on every generator of `rngs`, each until it accepts (at most
/// [`MAX_REJECTIONS`] proposals, then `fallback`), and leaves in `found[i]` (the vector
/// overwritten) the accepted proposal of `rngs[i]`: each generator advanced, and each
/// value found, exactly as a loop over that generator's own proposals would. The proposals
/// run in rounds, the first over every generator in order (pushing every proposal), the
/// next ones over those still rejecting; no branch on the data within a round (a rejected
/// proposal is written too, and overwritten by the generator's next one). `pending` is
/// scratch: the list of the generators still rejecting is kept in it, overwritten, so one
/// list (of [`pending_list`]) serves every call on a chunk of generators; only the first
/// `min(rngs.len(), pending.len())` generators are drawn from.
#[allow(
    clippy::indexing_slicing,
    reason = "`kept <= i < m <= pending.len()` in the first round, `kept <= j < len <= m` \
              in the others, and every pending index is below `m = found.len()`"
)]
fn rounds<R: Rng, T: Copy>(
    rngs: &mut [R],
    pending: &mut [usize],
    found: &mut Vec<T>,
    fallback: T,
    trial: impl Fn(&mut R) -> (bool, T),
) {
    let m = rngs.len().min(pending.len());
    found.clear();
    found.reserve_exact(m);
    let mut kept = 0;
    // An exact-size iterator: the pushes need no capacity check.
    found.extend(rngs.iter_mut().take(m).enumerate().map(|(i, rng)| {
        let (accepted, t) = trial(rng);
        pending[kept] = i;
        kept += usize::from(!accepted);
        t
    }));
    let mut len = kept;
    for _ in 1..MAX_REJECTIONS {
        if len == 0 {
            return;
        }
        let mut kept = 0;
        for j in 0..len {
            let i = pending[j];
            let (accepted, t) = trial(&mut rngs[i]);
            found[i] = t;
            pending[kept] = i;
            kept += usize::from(!accepted);
        }
        len = kept;
    }
    for &i in &pending[..len] {
        found[i] = fallback;
    }
}

/// The scratch list of [`rounds`] for `m` generators (its content is never read before
/// it is written).
fn pending_list(m: usize) -> Vec<usize> {
    (0..m).collect()
}

/// The accepted proposals of [`sample_unit_circle`] on every generator of `rngs`, in
/// rounds, into `out` (overwritten; their [`doubled_angle`]s are the circle points),
/// `pending` as in [`rounds`].
fn circle_proposals<R: Rng>(rngs: &mut [R], pending: &mut [usize], out: &mut Vec<[f64; 2]>) {
    // `(1, 0)`, the fallback, is where `doubled_angle` maps to `sample_unit_circle`'s
    // `[1, 0]`.
    rounds(rngs, pending, out, [1.0, 0.0], |rng| circle_trial(rng));
}

/// [`sample_unit_circle`] on every generator of `rngs`, in rounds, into `out` (overwritten),
/// `pending` as in [`rounds`].
fn unit_circles<R: Rng>(rngs: &mut [R], pending: &mut [usize], out: &mut Vec<[f64; 2]>) {
    circle_proposals(rngs, pending, out);
    for o in out.iter_mut() {
        *o = doubled_angle(*o);
    }
}

/// [`sample_unit_circle`] on every generator of `rngs`, in rounds (see the module
/// documentation): `out[i]` is, bit for bit, `sample_unit_circle(&mut rngs[i])`, and
/// `rngs[i]` is advanced as far. Pairs past the shorter of the two slices are left
/// alone.
///
/// ```
/// use chaplygin_geometry::sample::{sample_rng, sample_unit_circle, sample_unit_circles};
/// let mut rngs: Vec<_> = (0..100).map(sample_rng).collect();
/// let mut alone = rngs.clone();
/// let mut out = vec![[0.0; 2]; 100];
/// sample_unit_circles(&mut rngs, &mut out);
/// for (o, rng) in out.iter().zip(&mut alone) {
///     assert_eq!(*o, sample_unit_circle(rng));
/// }
/// assert_eq!(rngs, alone);
/// ```
pub fn sample_unit_circles<R: Rng>(rngs: &mut [R], out: &mut [[f64; 2]]) {
    let mut found = Vec::new();
    unit_circles(rngs, &mut pending_list(out.len()), &mut found);
    for (o, f) in out.iter_mut().zip(found) {
        *o = f;
    }
}

/// A uniform random point of the unit sphere S^2 (Archimedes: `x3` uniform in
/// `[-1, 1]`, longitude uniform).
///
/// ```
/// use chaplygin_geometry::sample::sample_unit_vector;
/// use rand::{SeedableRng, rngs::StdRng};
/// let u = sample_unit_vector(&mut StdRng::seed_from_u64(1));
/// assert!((u.norm() - 1.0).abs() <= 1e-15);
/// ```
pub fn sample_unit_vector<R: Rng + ?Sized>(rng: &mut R) -> Vector3<f64> {
    let z: f64 = rng.random_range(-1.0..=1.0);
    unit_vector(z, sample_unit_circle(rng))
}

/// The point of S^2 at height `z` and longitude `(c, s)`.
#[inline(always)]
fn unit_vector(z: f64, [c, s]: [f64; 2]) -> Vector3<f64> {
    let rho = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(rho * c, rho * s, z)
}

/// A uniform (Haar) random rotation, by Shoemake's uniform unit quaternion (its two
/// angles drawn as points of the unit circle, [`sample_unit_circle`]).
///
/// ```
/// use chaplygin_geometry::sample::sample_rotation;
/// use approx::assert_relative_eq;
/// use nalgebra::Matrix3;
/// use rand::{SeedableRng, rngs::StdRng};
/// let r = sample_rotation(&mut StdRng::seed_from_u64(2));
/// assert_relative_eq!(r.transpose() * r, Matrix3::identity(), epsilon = 1e-15);
/// ```
pub fn sample_rotation<R: Rng + ?Sized>(rng: &mut R) -> Matrix3<f64> {
    let u1: f64 = rng.random();
    let [cos_a, sin_a] = sample_unit_circle(rng);
    let [cos_b, sin_b] = sample_unit_circle(rng);
    let (s1, s2) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = nalgebra::Quaternion::new(s2 * cos_b, s1 * sin_a, s1 * cos_a, s2 * sin_b);
    UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner()
}

/// A unit tangent vector at `x` of the level set of `phi` through `x` (the tangent
/// plane of `M` when `x` is on `M`), uniform on the unit circle of that plane: `c a + s b`
/// for `(c, s)` uniform on the unit circle ([`sample_unit_circle`]) and the orthonormal
/// basis `(a, b)` of `n^perp` of [`tangent_basis`], `n` the unit normal (the surface's
/// closed form, [`Surface::normal`], normalised: its direction is that of `grad phi` on
/// every level set).
///
/// # Errors
/// [`GeometryError::SingularPoint`] where `grad phi` vanishes or is not finite.
pub fn sample_unit_tangent<M: Surface, R: Rng + ?Sized>(
    surface: &M,
    x: &Vector3<f64>,
    rng: &mut R,
) -> Result<Vector3<f64>, GeometryError> {
    let n = unit_normal(surface, x)?;
    Ok(unit_tangent_at(&n, rng))
}

/// The unit normal at `x` of the level set through `x`, or the singular point (inlined
/// into the samplers' loops, the error built out of line).
#[inline(always)]
fn unit_normal<M: Surface>(surface: &M, x: &Vector3<f64>) -> Result<Vector3<f64>, GeometryError> {
    let n = surface.normal(x);
    let len = n.norm();
    if len.is_finite() && len > 0.0 {
        Ok(n / len)
    } else {
        Err(singular_point(surface, x))
    }
}

/// The error of [`unit_normal`] at a singular point.
#[cold]
#[inline(never)]
fn singular_point<M: Surface>(surface: &M, x: &Vector3<f64>) -> GeometryError {
    GeometryError::SingularPoint {
        point: [x.x, x.y, x.z],
        gradient_norm: surface.gradient(x).norm(),
    }
}

/// `c a + s b` for `(c, s)` uniform on the unit circle and `(a, b)` = [`tangent_basis`]`(n)`.
fn unit_tangent_at<R: Rng + ?Sized>(n: &Vector3<f64>, rng: &mut R) -> Vector3<f64> {
    tangent_at(n, sample_unit_circle(rng))
}

/// `c a + s b` for `(a, b)` = [`tangent_basis`]`(n)`.
#[inline(always)]
fn tangent_at(n: &Vector3<f64>, [c, s]: [f64; 2]) -> Vector3<f64> {
    let (a, b) = tangent_basis(n);
    a * c + b * s
}

/// An orthonormal basis `(a, b)` of the plane perpendicular to the unit vector `n`, with
/// `a x b = n`, continuous except across `n3 = 0`, without a square root or a branch on
/// the data but the sign of `n3` (Duff, Burgess, Christensen, Hery, Kensler, Liani &
/// Villemin, "Building an orthonormal basis, revisited", JCGT 6(1), 2017, Listing 3).
///
/// ```
/// use chaplygin_geometry::sample::tangent_basis;
/// use approx::assert_relative_eq;
/// use nalgebra::Vector3;
/// let n = Vector3::new(0.36, 0.48, -0.8);
/// let (a, b) = tangent_basis(&n);
/// assert_relative_eq!(a.norm(), 1.0, epsilon = 1e-15);
/// assert_relative_eq!(b.norm(), 1.0, epsilon = 1e-15);
/// assert!(a.dot(&n).abs() <= 1e-16 && b.dot(&n).abs() <= 1e-16 && a.dot(&b).abs() <= 1e-16);
/// assert_relative_eq!(a.cross(&b), n, epsilon = 1e-15);
/// ```
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let sign = 1.0_f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vector3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vector3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// A point of `plane`, uniform on the square of half-width `half_width` about
/// [`Plane::point`] with sides along `a = any_perpendicular(n)` and `n x a`.
///
/// # Errors
/// [`GeometryError::InvalidParameter`] unless `half_width` is a length in
/// `[MIN_LENGTH, MAX_LENGTH]` ([`crate::surfaces::MIN_LENGTH`]).
pub fn sample_plane_point<R: Rng + ?Sized>(
    plane: &Plane,
    half_width: f64,
    rng: &mut R,
) -> Result<Vector3<f64>, GeometryError> {
    let h = length("plane", "half_width", half_width)?;
    Ok(plane_square(plane, h, rng))
}

fn plane_square<R: Rng + ?Sized>(plane: &Plane, h: f64, rng: &mut R) -> Vector3<f64> {
    let n = plane.unit_normal();
    let a = any_perpendicular(n);
    let b = n.cross(&a);
    let (u, v): (f64, f64) = (rng.random_range(-h..=h), rng.random_range(-h..=h));
    plane.point() + a * u + b * v
}

/// A point of `cylinder`, uniform in area on `|x3| <= half_height` (longitude and `x3`
/// uniform).
///
/// # Errors
/// [`GeometryError::InvalidParameter`] unless `half_height` is a length in
/// `[MIN_LENGTH, MAX_LENGTH]` ([`crate::surfaces::MIN_LENGTH`]).
pub fn sample_cylinder_point<R: Rng + ?Sized>(
    cylinder: &Cylinder,
    half_height: f64,
    rng: &mut R,
) -> Result<Vector3<f64>, GeometryError> {
    let h = length("cylinder", "half_height", half_height)?;
    Ok(cylinder_band(cylinder, h, rng))
}

fn cylinder_band<R: Rng + ?Sized>(cylinder: &Cylinder, h: f64, rng: &mut R) -> Vector3<f64> {
    let [c, s] = sample_unit_circle(rng);
    let z: f64 = rng.random_range(-h..=h);
    let r = cylinder.radius();
    Vector3::new(r * c, r * s, z)
}

/// A point of `hyperboloid`, uniform in area on `|x3| <= half_height`: longitude
/// uniform, `x3` by rejection with density proportional to the area element
/// `sqrt(a^2 + 2 x3^2)` of the parametrisation
/// `(sqrt(a^2 + x3^2) cos u, sqrt(a^2 + x3^2) sin u, x3)` of (3.17).
///
/// # Errors
/// [`GeometryError::InvalidParameter`] unless `half_height` is a length in
/// `[MIN_LENGTH, MAX_LENGTH]` ([`crate::surfaces::MIN_LENGTH`]).
pub fn sample_hyperboloid_point<R: Rng + ?Sized>(
    hyperboloid: &Hyperboloid,
    half_height: f64,
    rng: &mut R,
) -> Result<Vector3<f64>, GeometryError> {
    let h = length("hyperboloid", "half_height", half_height)?;
    Ok(hyperboloid_band(hyperboloid, h, rng))
}

fn hyperboloid_band<R: Rng + ?Sized>(
    hyperboloid: &Hyperboloid,
    h: f64,
    rng: &mut R,
) -> Vector3<f64> {
    let a2 = hyperboloid.waist() * hyperboloid.waist();
    let max_density = (a2 + 2.0 * h * h).sqrt();
    let mut z = 0.0;
    for _ in 0..MAX_REJECTIONS {
        z = rng.random_range(-h..=h);
        let accept: f64 = rng.random();
        if accept * max_density <= (a2 + 2.0 * z * z).sqrt() {
            break;
        }
    }
    let [c, s] = sample_unit_circle(rng);
    let rho = (a2 + z * z).sqrt();
    Vector3::new(rho * c, rho * s, z)
}

impl SampleSurface for Plane {
    /// Uniform on the square of half-width [`DEFAULT_PLANE_HALF_WIDTH`] about
    /// [`Plane::point`] (see [`sample_plane_point`]).
    fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> Vector3<f64> {
        plane_square(self, DEFAULT_PLANE_HALF_WIDTH, rng)
    }
}

impl SampleSurface for Sphere {
    /// Uniform in area on the whole sphere.
    fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> Vector3<f64> {
        self.center() + sample_unit_vector(rng) * self.radius()
    }
}

impl SampleSurface for Cylinder {
    /// Uniform in area on `|x3| <= DEFAULT_HEIGHT_FACTOR * radius`.
    fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> Vector3<f64> {
        cylinder_band(self, DEFAULT_HEIGHT_FACTOR * self.radius(), rng)
    }
}

impl SampleSurface for Hyperboloid {
    /// Uniform in area on `|x3| <= DEFAULT_HEIGHT_FACTOR * waist` (see
    /// [`sample_hyperboloid_point`]).
    fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> Vector3<f64> {
        hyperboloid_band(self, DEFAULT_HEIGHT_FACTOR * self.waist(), rng)
    }
}

impl SampleSurface for Torus {
    /// Uniform in area on the whole torus: longitude uniform, the angle `v` around the
    /// tube by rejection with density proportional to `R + r cos v`. The point `(u, w)`
    /// uniform in the unit disk that gives `v` (as in [`sample_unit_circle`]: `v` twice
    /// its angle) also gives the acceptance variate: `s = u^2 + w^2` is uniform on
    /// `(0, 1)` and independent of the angle, so `(cos v, sin v)` is accepted when
    /// `s (R + r) <= R + r cos v`, two uniforms a trial.
    fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> Vector3<f64> {
        let mut tube = TUBE_FALLBACK;
        for _ in 0..MAX_REJECTIONS {
            let (accepted, t) = tube_trial(self, rng);
            if accepted {
                tube = t;
                break;
            }
        }
        torus_point(self, tube, sample_unit_circle(rng))
    }
}

/// What [`tube_trial`] leaves when no proposal was accepted: `v = 0`.
const TUBE_FALLBACK: [f64; 3] = [1.0, 0.0, 1.0];

/// One proposal of the torus's tube angle ([`Torus::sample_point`]): whether it is
/// accepted, and `[cos v, 2 u w, s]` (`sin v = 2 u w / s`, computed once accepted).
#[inline(always)]
fn tube_trial<R: Rng + ?Sized>(torus: &Torus, rng: &mut R) -> (bool, [f64; 3]) {
    let (big_r, r) = (torus.major_radius(), torus.minor_radius());
    let u = 2.0 * rng.random::<f64>() - 1.0;
    let w = 2.0 * rng.random::<f64>() - 1.0;
    let s = u * u + w * w;
    let cos_v = (u * u - w * w) / s;
    let accepted = (s < 1.0) & (s > 0.0) & (s * (big_r + r) <= big_r + r * cos_v);
    (accepted, [cos_v, 2.0 * u * w, s])
}

/// [`torus_point`] and the orthonormal tangent frame there from the same draws: the
/// longitude's direction `e_u = (-s, c, 0)` and the tube's `e_v = (-sin v c, -sin v s,
/// cos v)`, with `e_u x e_v` the outward normal `(cos v c, cos v s, sin v)` (unit and
/// orthogonal to rounding: `c^2 + s^2 = cos^2 v + sin^2 v = 1` as drawn).
#[inline(always)]
fn torus_point_and_frame(
    torus: &Torus,
    tube: [f64; 3],
    longitude: [f64; 2],
) -> (Vector3<f64>, [Vector3<f64>; 2]) {
    let ([cos_v, two_uw, s], [c, sin_u]) = (tube, longitude);
    let sin_v = two_uw / s;
    let e_u = Vector3::new(-sin_u, c, 0.0);
    let e_v = Vector3::new(-sin_v * c, -sin_v * sin_u, cos_v);
    (torus_point(torus, tube, longitude), [e_u, e_v])
}

/// The point of the torus at the accepted tube proposal and the longitude `(c, s)`.
#[inline(always)]
fn torus_point(torus: &Torus, [cos_v, two_uw, s]: [f64; 3], [c, sin_u]: [f64; 2]) -> Vector3<f64> {
    let (big_r, r) = (torus.major_radius(), torus.minor_radius());
    let rho = big_r + r * cos_v;
    Vector3::new(rho * c, rho * sin_u, r * (two_uw / s))
}

impl SampleSurface for Ellipsoid {
    /// Uniform in area on the whole ellipsoid: `x = D u` for `u` uniform on S^2,
    /// `D = diag(a, b, c)`, accepted with probability `min(a) |D^-1 u|` (the area
    /// element of `u -> D u` relative to the sphere is `abc |D^-1 u|`).
    fn sample_point<R: Rng + ?Sized>(&self, rng: &mut R) -> Vector3<f64> {
        let d = self.semi_axes();
        let min_axis = d.min();
        let mut u = Vector3::z();
        for _ in 0..MAX_REJECTIONS {
            u = sample_unit_vector(rng);
            let scaled = u.component_div(d);
            let accept: f64 = rng.random();
            if accept <= min_axis * scaled.norm() {
                break;
            }
        }
        u.component_mul(d)
    }
}

/// The seed of sample `index` of the sweep seeded `seed`: the SplitMix64 finaliser
/// (Steele, Lea & Flood 2014) of `seed`, combined with `index` and finalised again, so
/// neighbouring `(seed, index)` give unrelated seeds.
///
/// ```
/// use chaplygin_geometry::sample::sample_seed;
/// assert_ne!(sample_seed(0, 1), sample_seed(1, 0));
/// assert_eq!(sample_seed(3, 7), sample_seed(3, 7));
/// ```
pub fn sample_seed(seed: u64, index: u64) -> u64 {
    SampleSeeds::new(seed).of(index)
}

/// The SplitMix64 finaliser.
fn mix(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// [`sample_seed`] of one sweep seed, its first finalisation done once.
///
/// ```
/// use chaplygin_geometry::sample::{SampleSeeds, sample_seed};
/// assert_eq!(SampleSeeds::new(3).of(7), sample_seed(3, 7));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct SampleSeeds {
    key: u64,
}

impl SampleSeeds {
    /// The seeds of the sweep seeded `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            key: mix(seed.wrapping_add(0x9e37_79b9_7f4a_7c15)),
        }
    }

    /// [`sample_seed`]`(seed, index)`.
    pub fn of(self, index: u64) -> u64 {
        mix(self.key ^ index.wrapping_mul(0xd1b5_4a32_d192_ed03))
    }
}

/// The generator of one sample ([`sample_rng`]).
pub type SampleRng = SplitMix64;

/// The generator of one sample, for the per-sample `seed` ([`sample_seed`]): SplitMix64
/// (Steele, Lea & Flood 2014; `rand_xoshiro`'s, whose stream is fixed across versions)
/// started at `seed`. A sample draws a few dozen numbers at most, and the per-sample
/// seeds are themselves finalised hashes of `(seed, index)`, so the streams of two
/// samples overlap only if their seeds differ by fewer than that many steps of the
/// generator's increment (probability ~`1e-17`); the generator needs no state to be
/// filled (Xoshiro256++, used before, spent ~86 instructions a sample on that).
#[inline]
pub fn sample_rng(seed: u64) -> SampleRng {
    SplitMix64::seed_from_u64(seed)
}

/// Why a [`PointSampler`] cannot be made.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SamplerError {
    /// The spec is not a surface.
    #[error(transparent)]
    Spec(#[from] SurfaceSpecError),
    /// A formula surface without the box its points are drawn from.
    #[error(
        "surface.sample_box: missing; an implicit surface needs [[lo, hi], [lo, hi], [lo, hi]], the box sampled points are drawn from before projection onto M"
    )]
    NoSampleBox,
}

/// The surfaces whose points [`PointSampler`] draws in rounds.
enum LaneSurface<'a> {
    Torus(&'a Torus),
    Sphere(&'a Sphere),
}

/// The draws of a chunk's points: the torus's tube proposals or the sphere's heights
/// (first entry), and the longitudes' accepted circle proposals ([`circle_proposals`],
/// doubled where used); and the scratch list of their rounds, for the rounds drawn after
/// them.
struct Lanes<'a> {
    surface: LaneSurface<'a>,
    first: Vec<[f64; 3]>,
    longitude: Vec<[f64; 2]>,
    pending: Vec<usize>,
}

impl Lanes<'_> {
    /// Hands every point with its unit tangent `c a + s b` ([`tangent_at`]) for the circle
    /// point of its proposal in `circle` to `each`, in order, `surface` the lanes' surface;
    /// `None` where its normal is singular.
    #[inline(always)]
    fn with_tangents<M: Surface>(
        &self,
        surface: &M,
        circle: &[[f64; 2]],
        mut each: impl FnMut(usize, Option<[Vector3<f64>; 2]>),
    ) {
        for (i, c) in circle.iter().enumerate() {
            let x = self.point(i);
            let drawn = unit_normal(surface, &x)
                .ok()
                .map(|n| [x, tangent_at(&n, doubled_angle(*c))]);
            each(i, drawn);
        }
    }

    /// [`with_tangents`](Self::with_tangents) in the frame of the draws: on the torus the
    /// frame of the drawn angles ([`torus_point_and_frame`]), on the sphere the basis
    /// perpendicular to the drawn unit vector. The points are [`point`](Self::point)'s bit
    /// for bit.
    #[inline(always)]
    fn with_tangents_from_draws(
        &self,
        circle: &[[f64; 2]],
        mut each: impl FnMut(usize, Option<[Vector3<f64>; 2]>),
    ) {
        let draws = self
            .first
            .iter()
            .zip(&self.longitude)
            .zip(circle)
            .enumerate();
        match self.surface {
            LaneSurface::Torus(torus) => {
                for (i, ((first, longitude), c)) in draws {
                    let (x, [e_u, e_v]) =
                        torus_point_and_frame(torus, *first, doubled_angle(*longitude));
                    let [cos_t, sin_t] = doubled_angle(*c);
                    each(i, Some([x, e_u * cos_t + e_v * sin_t]));
                }
            }
            LaneSurface::Sphere(sphere) => {
                for (i, ((first, longitude), c)) in draws {
                    let u = unit_vector(first[0], doubled_angle(*longitude));
                    let x = sphere.center() + u * sphere.radius();
                    each(i, Some([x, tangent_at(&u, doubled_angle(*c))]));
                }
            }
        }
    }

    /// Point `i` (the origin for an index out of range).
    #[inline(always)]
    fn point(&self, i: usize) -> Vector3<f64> {
        let (Some(first), Some(longitude)) = (self.first.get(i), self.longitude.get(i)) else {
            return Vector3::zeros();
        };
        match self.surface {
            LaneSurface::Torus(torus) => torus_point(torus, *first, doubled_angle(*longitude)),
            LaneSurface::Sphere(sphere) => {
                sphere.center() + unit_vector(first[0], doubled_angle(*longitude)) * sphere.radius()
            }
        }
    }
}

/// Seeded points of any surface a request names.
///
/// The distribution, by surface:
/// - plane: uniform on the square of half-width [`DEFAULT_PLANE_HALF_WIDTH`] about its
///   point ([`sample_plane_point`]);
/// - sphere, torus, ellipsoid: uniform in area on the whole surface;
/// - hyperboloid and cylinder: uniform in area on `|x3| <= DEFAULT_HEIGHT_FACTOR` times
///   the waist or the radius;
/// - formula (`implicit`): a point uniform in `sample_box`, moved onto `M` by Newton's
///   projection ([`project_point`]), retried up to 16 times when Newton does not
///   converge. This is not area-uniform: to first order Newton moves a point along the
///   normal to its foot point, so a point of `M` is drawn with density proportional to
///   the length of the normal chord through it inside the box (and its neighbourhood's
///   share of the box's volume): parts of `M` that cross the box near its faces, or
///   where the box is thin along the normal, are drawn less often. It covers every part
///   of `M` inside the box.
///
/// ```
/// use chaplygin_geometry::sample::{PointSampler, sample_rng};
/// use chaplygin_geometry::{Surface, SurfaceSpec};
/// let torus = SurfaceSpec::Torus { major_radius: 2.0, minor_radius: 1.0 };
/// let sampler = PointSampler::new(&torus).unwrap();
/// let x = sampler.point(&mut sample_rng(7)).unwrap();
/// assert!(sampler.surface().phi(&x).abs() <= 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct PointSampler {
    surface: AnySurface,
    sample_box: Option<[[f64; 2]; 3]>,
}

impl PointSampler {
    /// The sampler of `spec`'s surface.
    ///
    /// # Errors
    /// [`SamplerError::Spec`] for a spec that is not a surface,
    /// [`SamplerError::NoSampleBox`] for an implicit surface without `sample_box`.
    pub fn new(spec: &SurfaceSpec) -> Result<Self, SamplerError> {
        let surface = spec.build()?;
        let sample_box = match spec {
            SurfaceSpec::Implicit { sample_box, .. } => {
                Some(sample_box.ok_or(SamplerError::NoSampleBox)?)
            }
            _ => None,
        };
        Ok(Self {
            surface,
            sample_box,
        })
    }

    /// The surface sampled.
    pub fn surface(&self) -> &AnySurface {
        &self.surface
    }

    /// [`point`](Self::point) on every generator of `rngs`, in rounds (see the module
    /// documentation): entry `i` is, bit for bit, `self.point(&mut rngs[i])`, and
    /// `rngs[i]` is advanced as far. The torus and the sphere draw lane by lane; the
    /// other surfaces one sample after another.
    ///
    /// ```
    /// use chaplygin_geometry::sample::{PointSampler, sample_rng};
    /// use chaplygin_geometry::SurfaceSpec;
    /// let torus = SurfaceSpec::Torus { major_radius: 2.0, minor_radius: 1.0 };
    /// let sampler = PointSampler::new(&torus).unwrap();
    /// let mut rngs: Vec<_> = (0..100).map(sample_rng).collect();
    /// let mut alone = rngs.clone();
    /// let xs = sampler.points(&mut rngs);
    /// for (x, rng) in xs.iter().zip(&mut alone) {
    ///     assert_eq!(*x, sampler.point(rng));
    /// }
    /// assert_eq!(rngs, alone);
    /// ```
    pub fn points<R: Rng>(&self, rngs: &mut [R]) -> Vec<Option<Vector3<f64>>> {
        match self.lanes(rngs) {
            Some(lanes) => (0..rngs.len()).map(|i| Some(lanes.point(i))).collect(),
            None => rngs.iter_mut().map(|rng| self.point(rng)).collect(),
        }
    }

    /// [`points`](Self::points) and a unit tangent at each: entry `i` is, bit for bit,
    /// `self.point(&mut rngs[i])` and then [`sample_unit_tangent`] at it from the same
    /// generator, and `rngs[i]` is advanced as far, wherever both are drawn (`None`
    /// where either is not: the generator is then left anywhere). The torus and the sphere
    /// draw the tangents' circle points in rounds with their points' and compute the
    /// points, normals and tangents in one straight pass.
    ///
    /// ```
    /// use chaplygin_geometry::sample::{PointSampler, sample_rng, sample_unit_tangent};
    /// use chaplygin_geometry::SurfaceSpec;
    /// let torus = SurfaceSpec::Torus { major_radius: 2.0, minor_radius: 1.0 };
    /// let sampler = PointSampler::new(&torus).unwrap();
    /// let mut rngs: Vec<_> = (0..100).map(sample_rng).collect();
    /// let mut alone = rngs.clone();
    /// let both = sampler.points_and_tangents(&mut rngs);
    /// for (b, rng) in both.iter().zip(&mut alone) {
    ///     let x = sampler.point(rng).unwrap();
    ///     let t = sample_unit_tangent(sampler.surface(), &x, rng).unwrap();
    ///     assert_eq!(*b, Some([x, t]));
    /// }
    /// assert_eq!(rngs, alone);
    /// ```
    pub fn points_and_tangents<R: Rng>(&self, rngs: &mut [R]) -> Vec<Option<[Vector3<f64>; 2]>> {
        let mut out = Vec::with_capacity(rngs.len());
        self.for_points_and_tangents(rngs, |_, drawn| out.push(drawn));
        out
    }

    /// [`points_and_tangents`](Self::points_and_tangents) handed to `each` instead of
    /// collected: `each(i, entry)` for every `i` of `rngs`, in order, with entry `i` of
    /// [`points_and_tangents`](Self::points_and_tangents) (bit for bit, the generators
    /// advanced as far), so that a caller writes the samples where it wants them without
    /// a vector of them in between.
    ///
    /// ```
    /// use chaplygin_geometry::sample::{PointSampler, sample_rng};
    /// use chaplygin_geometry::SurfaceSpec;
    /// let torus = SurfaceSpec::Torus { major_radius: 2.0, minor_radius: 1.0 };
    /// let sampler = PointSampler::new(&torus).unwrap();
    /// let mut rngs: Vec<_> = (0..100).map(sample_rng).collect();
    /// let mut again = rngs.clone();
    /// let mut rows = Vec::new();
    /// sampler.for_points_and_tangents(&mut rngs, |i, drawn| {
    ///     assert_eq!(i, rows.len());
    ///     rows.push(drawn);
    /// });
    /// assert_eq!(rows, sampler.points_and_tangents(&mut again));
    /// assert_eq!(rngs, again);
    /// ```
    #[inline]
    pub fn for_points_and_tangents<R: Rng>(
        &self,
        rngs: &mut [R],
        mut each: impl FnMut(usize, Option<[Vector3<f64>; 2]>),
    ) {
        let Some(mut lanes) = self.lanes(rngs) else {
            for (i, rng) in rngs.iter_mut().enumerate() {
                let drawn = self.point(rng).and_then(|x| {
                    let t = sample_unit_tangent(&self.surface, &x, rng).ok()?;
                    Some([x, t])
                });
                each(i, drawn);
            }
            return;
        };
        let mut circle = Vec::new();
        circle_proposals(rngs, &mut lanes.pending, &mut circle);
        // The normal of the lanes' own surface (the same function as through
        // `AnySurface`, without its match at every sample).
        match lanes.surface {
            LaneSurface::Torus(torus) => lanes.with_tangents(torus, &circle, each),
            LaneSurface::Sphere(sphere) => lanes.with_tangents(sphere, &circle, each),
        }
    }

    /// [`for_points_and_tangents`](Self::for_points_and_tangents) with the tangent frame
    /// taken from the draws rather than from the point: on the sphere perpendicular to the
    /// drawn unit vector (the normal), on the torus in the orthonormal frame of the drawn
    /// angles, `gamma = cos(theta) e_u + sin(theta) e_v` with the longitude's direction
    /// `e_u = (-s, c, 0)` and the tube's `e_v = (-sin v c, -sin v s, cos v)` (longitude
    /// `(c, s)`, tube angle `v`), without the square roots and divisions of the normalised
    /// [`Surface::normal`] at the point or a basis built from it. The points and the
    /// generators' states are [`for_points_and_tangents`](Self::for_points_and_tangents)'s
    /// bit for bit, and so is the heading's distribution (uniform on the tangent circle,
    /// `theta` uniform and independent of the point); on the sphere the tangents differ
    /// from its tangents by a few ulps, on the torus they are other tangents (the same
    /// angle from another axis). The other surfaces draw exactly as
    /// [`for_points_and_tangents`](Self::for_points_and_tangents).
    ///
    /// ```
    /// use chaplygin_geometry::sample::{PointSampler, sample_rng};
    /// use chaplygin_geometry::{Surface, SurfaceSpec};
    /// let torus = SurfaceSpec::Torus { major_radius: 2.0, minor_radius: 1.0 };
    /// let sampler = PointSampler::new(&torus).unwrap();
    /// let mut rngs: Vec<_> = (0..100).map(sample_rng).collect();
    /// let mut again = rngs.clone();
    /// let exact = sampler.points_and_tangents(&mut again);
    /// let mut i = 0;
    /// sampler.for_points_and_tangents_from_draws(&mut rngs, |j, drawn| {
    ///     let ([x, t], Some([x_exact, _])) = (drawn.unwrap(), exact[j]) else { panic!() };
    ///     assert_eq!((i, x), (j, x_exact));
    ///     assert!((t.norm() - 1.0).abs() <= 1e-15);
    ///     assert!(sampler.surface().normal(&x).normalize().dot(&t).abs() <= 1e-15);
    ///     i += 1;
    /// });
    /// assert_eq!(rngs, again);
    /// ```
    #[inline]
    pub fn for_points_and_tangents_from_draws<R: Rng>(
        &self,
        rngs: &mut [R],
        each: impl FnMut(usize, Option<[Vector3<f64>; 2]>),
    ) {
        let Some(mut lanes) = self.lanes(rngs) else {
            return self.for_points_and_tangents(rngs, each);
        };
        let mut circle = Vec::new();
        circle_proposals(rngs, &mut lanes.pending, &mut circle);
        lanes.with_tangents_from_draws(&circle, each);
    }

    /// The draws of the torus's and the sphere's points in rounds; `None` for the other
    /// surfaces (drawn one sample after another).
    fn lanes<R: Rng>(&self, rngs: &mut [R]) -> Option<Lanes<'_>> {
        let m = rngs.len();
        let mut pending = match &self.surface {
            AnySurface::Torus(_) | AnySurface::Sphere(_) => pending_list(m),
            _ => return None,
        };
        let mut first = Vec::new();
        let surface = match &self.surface {
            AnySurface::Torus(torus) => {
                rounds(rngs, &mut pending, &mut first, TUBE_FALLBACK, |rng| {
                    tube_trial(torus, rng)
                });
                LaneSurface::Torus(torus)
            }
            AnySurface::Sphere(sphere) => {
                first.extend(
                    rngs.iter_mut()
                        .map(|rng| [rng.random_range(-1.0..=1.0), 0.0, 0.0]),
                );
                LaneSurface::Sphere(sphere)
            }
            _ => return None,
        };
        let mut longitude = Vec::new();
        circle_proposals(rngs, &mut pending, &mut longitude);
        Some(Lanes {
            surface,
            first,
            longitude,
            pending,
        })
    }

    /// A point of the surface, drawn as the type documents; `None` only for a formula
    /// surface on which 16 Newton projections in a row failed.
    pub fn point<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Vector3<f64>> {
        match &self.surface {
            AnySurface::Plane(s) => Some(s.sample_point(rng)),
            AnySurface::Sphere(s) => Some(s.sample_point(rng)),
            AnySurface::Hyperboloid(s) => Some(s.sample_point(rng)),
            AnySurface::Torus(s) => Some(s.sample_point(rng)),
            AnySurface::Ellipsoid(s) => Some(s.sample_point(rng)),
            AnySurface::Cylinder(s) => Some(s.sample_point(rng)),
            AnySurface::Formula(s) => {
                let b = self.sample_box?;
                let options = ProjectionOptions::default();
                // 16 attempts: Newton fails only near a critical point of phi, a set of
                // small measure.
                (0..16).find_map(|_| {
                    let x = Vector3::from(b.map(|[lo, hi]| lo + (hi - lo) * rng.random::<f64>()));
                    project_point(s, &x, &options).ok()
                })
            }
        }
    }
}

/// A unit tangent frame `(gamma, n x gamma)` at `x` of `surface`, `gamma` uniform on the
/// unit circle of `T_x M` ([`sample_unit_tangent`]).
///
/// # Errors
/// [`GeometryError::SingularPoint`] where `grad phi` vanishes or is not finite.
pub fn sample_tangent_frame<M: Surface, R: Rng + ?Sized>(
    surface: &M,
    x: &Vector3<f64>,
    rng: &mut R,
) -> Result<[Vector3<f64>; 2], GeometryError> {
    let n = unit_normal(surface, x)?;
    let gamma = unit_tangent_at(&n, rng);
    Ok([gamma, n.cross(&gamma)])
}
