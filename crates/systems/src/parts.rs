//! Reading and writing the named 3-vector and 3x3 parts of an ambient state vector, and
//! the projections shared by every configuration manifold.

use crate::error::SystemError;
use chaplygin_geometry::project::{ProjectionOptions, project_point, project_to_tangent};
/// The attitude's projection onto SO(3) (a reflection or a singular matrix is refused).
pub(crate) use chaplygin_geometry::so3::nearest_rotation;
use chaplygin_geometry::{GeometryError, Real, Surface};
use nalgebra::{Matrix3, SVector, Vector3};

/// The 3-vector stored at `offset..offset + 3`.
pub(crate) fn vec3<S: Real, const N: usize>(q: &SVector<S, N>, offset: usize) -> Vector3<S> {
    q.fixed_rows::<3>(offset).into_owned()
}

/// The 3x3 matrix stored column-major at `offset..offset + 9`.
pub(crate) fn mat3<S: Real, const N: usize>(q: &SVector<S, N>, offset: usize) -> Matrix3<S> {
    Matrix3::from_column_slice(q.fixed_rows::<9>(offset).as_slice())
}

/// Writes `v` at `offset..offset + 3`.
pub(crate) fn put3<S: Real, const N: usize>(q: &mut SVector<S, N>, offset: usize, v: &Vector3<S>) {
    q.fixed_rows_mut::<3>(offset).copy_from(v);
}

/// Writes `m` column-major at `offset..offset + 9`.
pub(crate) fn put9<S: Real, const N: usize>(q: &mut SVector<S, N>, offset: usize, m: &Matrix3<S>) {
    q.fixed_rows_mut::<9>(offset).copy_from_slice(m.as_slice());
}

/// The contact point projected onto `M` (Newton along `grad phi`).
pub(crate) fn project_contact<M: Surface>(
    surface: &M,
    x: &Vector3<f64>,
) -> Result<Vector3<f64>, SystemError> {
    Ok(project_point(surface, x, &ProjectionOptions::default())?)
}

/// `v` projected onto the tangent plane with unit normal `n` and normalised.
pub(crate) fn project_direction(
    what: &'static str,
    n: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Result<Vector3<f64>, SystemError> {
    let t = project_to_tangent(n, v);
    let len = t.norm();
    // A direction within rounding of the normal has no tangent part to keep.
    let keeps_direction = len > 1e-12 * v.norm().max(f64::MIN_POSITIVE);
    if !keeps_direction || !len.is_finite() {
        return Err(SystemError::Projection(GeometryError::DegenerateVector {
            what,
            value: [v.x, v.y, v.z],
        }));
    }
    Ok(t / len)
}

/// `||R^T R - I||_F`, with a reflection (`det R < 0`) counted as far from SO(3).
pub(crate) fn rotation_residual(r: &Matrix3<f64>) -> f64 {
    let orth = (r.transpose() * r - Matrix3::identity()).norm();
    if r.determinant() < 0.0 {
        orth.max(2.0)
    } else {
        orth
    }
}

/// `radius` if finite and positive, else the typed error naming `parameter`.
pub(crate) fn positive_radius(parameter: &'static str, radius: f64) -> Result<f64, SystemError> {
    if radius.is_finite() && radius > 0.0 {
        Ok(radius)
    } else {
        Err(SystemError::InvalidParameter {
            parameter,
            value: radius,
            requirement: "must be finite and > 0",
        })
    }
}
