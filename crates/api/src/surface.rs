//! The `"surface"` object of a request: it selects one of the built-in surfaces, or a
//! formula, as an [`AnySurface`].
//!
//! Besides the built-ins, `{"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1"}` is a
//! surface `M = {phi = 0}` from a formula in `x1, x2, x3`, compiled once by
//! [`FormulaSurface`] (its `n` and `N` come exactly from jets, like a built-in's).

use crate::error::ApiError;
use crate::json::{self, quote_vector};
use chaplygin_geometry::{
    AnySurface, Cylinder, Ellipsoid, GeometryError, Hyperboloid, Plane, Sphere, Torus,
};
use chaplygin_geometry::{FormulaError, FormulaSurface};
use nalgebra::Vector3;
use serde::Deserialize;
use serde_json::Value;

/// The JSON form, with every number kept raw so that errors can name the field.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum RawSurface {
    Plane {
        #[serde(default)]
        point: Option<Value>,
        #[serde(default)]
        normal: Option<Value>,
    },
    Sphere {
        radius: Value,
        #[serde(default)]
        center: Option<Value>,
    },
    Hyperboloid {
        #[serde(default)]
        waist: Option<Value>,
    },
    Torus {
        major_radius: Value,
        minor_radius: Value,
    },
    Ellipsoid {
        semi_axes: Value,
    },
    Cylinder {
        radius: Value,
    },
    Implicit {
        phi: Value,
        #[serde(default)]
        sample_box: Option<Value>,
    },
}

/// Whether constant controls have a closed-form flow on `surface` (`"method":
/// "exact"`): the systems' [`ExactFlow`](chaplygin_systems::ExactFlow) on an
/// [`AnySurface`] has one on the plane and the sphere.
pub fn has_closed_form(surface: &AnySurface) -> bool {
    matches!(surface, AnySurface::Plane(_) | AnySurface::Sphere(_))
}

/// Reads and validates the surface object found at `field` (usually `"surface"`).
pub fn from_json(value: Value, field: &str) -> Result<AnySurface, ApiError> {
    let raw: RawSurface = json::parse(value, field)?;
    let at = |name: &str| format!("{field}.{name}");
    // Maps a constructor's error onto the request field it came from.
    let geometry = |e: GeometryError| -> ApiError {
        match e {
            GeometryError::InvalidParameter {
                parameter,
                value,
                requirement,
                ..
            } => ApiError::invalid(at(parameter), format!("{} {requirement}", json::num(value))),
            GeometryError::DegenerateVector { what, value } => {
                let name = what.rsplit(' ').next().unwrap_or(what);
                ApiError::invalid(
                    at(name),
                    format!(
                        "{} must be a finite non-zero vector",
                        quote_vector(&Vector3::from(value))
                    ),
                )
            }
            other => ApiError::invalid(field, other.to_string()),
        }
    };
    Ok(match raw {
        RawSurface::Plane { point, normal } => {
            let point = match point {
                Some(v) => json::vector3(&v, &at("point"))?,
                None => Vector3::zeros(),
            };
            let normal = match normal {
                Some(v) => json::vector3(&v, &at("normal"))?,
                None => Vector3::z(),
            };
            AnySurface::Plane(Plane::new(point, normal).map_err(geometry)?)
        }
        RawSurface::Sphere { radius, center } => {
            let radius = json::number(&radius, &at("radius"))?;
            let center = match center {
                Some(v) => json::vector3(&v, &at("center"))?,
                None => Vector3::zeros(),
            };
            AnySurface::Sphere(Sphere::new(center, radius).map_err(geometry)?)
        }
        RawSurface::Hyperboloid { waist } => {
            let waist = match waist {
                Some(v) => json::number(&v, &at("waist"))?,
                None => 1.0,
            };
            AnySurface::Hyperboloid(Hyperboloid::new(waist).map_err(geometry)?)
        }
        RawSurface::Torus {
            major_radius,
            minor_radius,
        } => {
            let major = json::number(&major_radius, &at("major_radius"))?;
            let minor = json::number(&minor_radius, &at("minor_radius"))?;
            AnySurface::Torus(Torus::new(major, minor).map_err(geometry)?)
        }
        RawSurface::Ellipsoid { semi_axes } => {
            let a = json::vector3(&semi_axes, &at("semi_axes"))?;
            AnySurface::Ellipsoid(Ellipsoid::new([a.x, a.y, a.z]).map_err(geometry)?)
        }
        RawSurface::Cylinder { radius } => {
            let radius = json::number(&radius, &at("radius"))?;
            AnySurface::Cylinder(Cylinder::new(radius).map_err(geometry)?)
        }
        RawSurface::Implicit { phi, sample_box } => {
            let text = phi.as_str().ok_or_else(|| {
                ApiError::invalid(
                    at("phi"),
                    format!(
                        "expected a formula in x1, x2, x3 as a string, got {}",
                        json::quote(&phi)
                    ),
                )
            })?;
            let surface = FormulaSurface::new(text).map_err(|e| match e {
                // "at position P: expected ..., found ..." (P: 0-based character offset).
                FormulaError::Parse(p) => {
                    ApiError::invalid(at("phi"), format!("{} in {}", p, json::quote(&phi)))
                }
                other => ApiError::invalid(at("phi"), other.to_string()),
            })?;
            // Accepted as in the lie crate's system files, where it bounds the audit's
            // samples; simulate and plan have no use for it beyond checking it.
            if let Some(v) = sample_box {
                parse_box(&v, &at("sample_box"))?;
            }
            AnySurface::Formula(surface)
        }
    })
}

/// `[[lo, hi], [lo, hi], [lo, hi]]`, finite with `lo < hi` on every axis.
fn parse_box(value: &Value, field: &str) -> Result<[[f64; 2]; 3], ApiError> {
    let wrong = || {
        ApiError::invalid(
            field,
            format!(
                "expected [[lo, hi], [lo, hi], [lo, hi]] (one interval per axis), got {}",
                json::quote(value)
            ),
        )
    };
    let rows = json::array(value, field)?;
    if rows.len() != 3 {
        return Err(wrong());
    }
    let mut out = [[0.0; 2]; 3];
    for (i, (slot, row)) in out.iter_mut().zip(rows).enumerate() {
        let here = format!("{field}[{i}]");
        let pair = json::array(row, &here)?;
        let [lo, hi] = pair else {
            return Err(wrong());
        };
        let (lo, hi) = (
            json::number(lo, &format!("{here}[0]"))?,
            json::number(hi, &format!("{here}[1]"))?,
        );
        if lo >= hi {
            return Err(ApiError::invalid(
                here,
                format!(
                    "[{}, {}] is not an interval (need lo < hi)",
                    json::num(lo),
                    json::num(hi)
                ),
            ));
        }
        *slot = [lo, hi];
    }
    Ok(out)
}
