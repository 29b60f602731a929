//! `chaplygin.Surface`: a request's `"surface"` object, read and built by the api
//! (`chaplygin_api::surface::from_json`, through geometry's `SurfaceSpec`, with its
//! defaults and its field-named errors), and geometry's `phi`, `normal`, `N(x) = dn/dx`
//! and projection, vectorised over (k, 3) arrays. `Plane`, `Sphere`, ... in Python are
//! its subclasses that only write the dict.

use crate::shape::{ArrayArg, Rows, vectors};
use chaplygin_geometry::project::{ProjectionOptions, project_point};
use chaplygin_geometry::{AnySurface, Surface as _};
use nalgebra::{Matrix3, Vector3};
use pyo3::prelude::*;
use serde_json::Value;

/// A smooth surface `M = {phi(x) = 0}` in `R^3`, from a request's surface object
/// (`{"type": "torus", "major_radius": 2, "minor_radius": 1}`; missing fields take the
/// api's defaults). Bad fields raise `RequestError` with `.field` (`surface.radius`).
#[pyclass(module = "chaplygin", subclass, frozen)]
pub(crate) struct Surface {
    spec: Value,
    pub(crate) surface: AnySurface,
}

/// Rows of 3 numbers as points.
fn points(x: &ArrayArg<'_>) -> PyResult<(Rows, Vec<Vector3<f64>>)> {
    let rows = Rows::read(x, 3, "x")?;
    let v = vectors::<3>(&rows);
    Ok((rows, v))
}

/// A matrix's entries row by row.
fn row_major(m: &Matrix3<f64>) -> [f64; 9] {
    let t = m.transpose();
    let mut out = [0.0; 9];
    out.copy_from_slice(t.as_slice());
    out
}

impl Surface {
    /// The surface of a request's surface object.
    pub(crate) fn from_spec(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        let spec = crate::to_value(spec)?;
        let surface = chaplygin_api::surface::from_json(spec.clone(), "surface")
            .map_err(|e| crate::api_err(py, &e))?;
        Ok(Self { spec, surface })
    }

    /// The surface object as given.
    pub(crate) fn spec(&self) -> &Value {
        &self.spec
    }
}

#[pymethods]
impl Surface {
    #[new]
    fn new(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_spec(py, spec)
    }

    /// The surface object as given (the request's `"surface"` field).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::to_python(py, &self.spec)
    }

    /// `"plane"`, `"sphere"`, ..., `"implicit surface"`.
    #[getter]
    fn name(&self) -> &'static str {
        self.surface.name()
    }

    /// `phi(x)` at a point (3,) or at each row of (k, 3): a float or shape (k,).
    fn phi<'py>(&self, py: Python<'py>, x: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (rows, p) = points(&x)?;
        let s = &self.surface;
        let out = py.detach(|| p.iter().map(|x| s.phi(x)).collect());
        rows.shaped(py, out, &[])
    }

    /// The unit normal `n(x) = grad phi / |grad phi|`: shape (3,) or (k, 3).
    fn normal<'py>(&self, py: Python<'py>, x: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (rows, p) = points(&x)?;
        let s = &self.surface;
        let out = py.detach(|| p.iter().flat_map(|x| s.normal(x).data.0[0]).collect());
        rows.shaped(py, out, &[3])
    }

    /// The shape operator `N(x) = dn/dx` (rows `dn_i/dx`): shape (3, 3) or (k, 3, 3).
    fn shape_operator<'py>(
        &self,
        py: Python<'py>,
        x: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (rows, p) = points(&x)?;
        let s = &self.surface;
        let out = py.detach(|| {
            p.iter()
                .flat_map(|x| row_major(&s.normal_jacobian(x)))
                .collect()
        });
        rows.shaped(py, out, &[3, 3])
    }

    /// The nearest point of `M` by Newton's method along `grad phi` (geometry's
    /// `project_point` with its default tolerances): shape (3,) or (k, 3). Raises
    /// `ManifoldError` (`.field` `x` or `x[i]`) where it does not converge.
    fn project<'py>(&self, py: Python<'py>, x: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (rows, p) = points(&x)?;
        let s = &self.surface;
        let options = ProjectionOptions::default();
        let projected = py.detach(|| {
            p.iter()
                .enumerate()
                .map(|(i, x)| project_point(s, x, &options).map_err(|e| (i, e.to_string())))
                .collect::<Result<Vec<_>, _>>()
        });
        let projected = projected.map_err(|(i, message)| {
            let field = match rows.batch {
                Some(_) => format!("x[{i}]"),
                None => "x".to_owned(),
            };
            crate::errors::manifold(py, message, Some(&field))
        })?;
        let out = projected.iter().flat_map(|x| x.data.0[0]).collect();
        rows.shaped(py, out, &[3])
    }

    fn __repr__(&self) -> String {
        format!("Surface({})", self.spec)
    }
}
