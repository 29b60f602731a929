//! Small generic vector helpers: the hat map S(v) of Section 2.3, its inverse, and the
//! norm written over any [`Real`].

use crate::Real;
use nalgebra::{Matrix3, Vector3};

/// The hat map `S(v)`: the skew-symmetric matrix with `S(v) y = v x y` (Section 2.3).
///
/// ```
/// use chaplygin_geometry::vector::hat;
/// use nalgebra::Vector3;
/// let (v, y) = (Vector3::new(1.0, 2.0, 3.0), Vector3::new(-1.0, 0.5, 2.0));
/// assert_eq!(hat(&v) * y, v.cross(&y));
/// ```
pub fn hat<S: Real>(v: &Vector3<S>) -> Matrix3<S> {
    let z = S::zero();
    let (a, b, c) = (v[0].clone(), v[1].clone(), v[2].clone());
    Matrix3::new(
        z.clone(),
        -c.clone(),
        b.clone(),
        c,
        z.clone(),
        -a.clone(),
        -b,
        a,
        z,
    )
}

/// The inverse of [`hat`] on skew matrices; of a general matrix it returns the vee of
/// its skew part `(M - M^T) / 2`.
pub fn vee<S: Real>(m: &Matrix3<S>) -> Vector3<S> {
    let half = S::from_f64(0.5);
    Vector3::new(
        half.clone() * (m[(2, 1)].clone() - m[(1, 2)].clone()),
        half.clone() * (m[(0, 2)].clone() - m[(2, 0)].clone()),
        half * (m[(1, 0)].clone() - m[(0, 1)].clone()),
    )
}

/// The Euclidean norm over any [`Real`] (nalgebra's `norm` needs a `RealField`).
pub fn norm<S: Real>(v: &Vector3<S>) -> S {
    v.dot(v).sqrt()
}

/// `v / |v|` over any [`Real`]; the caller guarantees `v != 0`.
pub fn normalized<S: Real>(v: &Vector3<S>) -> Vector3<S> {
    let n = norm(v);
    v / n
}

/// The outer product `a b^T`.
pub fn outer<S: Real>(a: &Vector3<S>, b: &Vector3<S>) -> Matrix3<S> {
    Matrix3::from_fn(|i, j| a[i].clone() * b[j].clone())
}
