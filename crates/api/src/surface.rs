//! The `"surface"` object of a request and the enum of built-in surfaces it selects.
//!
//! [`Surface`](chaplygin_geometry::Surface) has generic methods and is not
//! dyn-compatible, so a request's surface is a [`BuiltinSurface`] and code that needs
//! the concrete type is written once as a generic function and called through
//! [`with_surface!`](crate::with_surface), which monomorphises it per built-in.
//!
//! Besides the built-ins, `{"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1"}` is a
//! surface `M = {phi = 0}` from a formula in `x1, x2, x3`, compiled once by
//! [`FormulaSurface`] (its `n` and `N` come exactly from jets, like a built-in's).

use crate::error::ApiError;
use crate::json::{self, quote_vector};
use chaplygin_geometry::{Cylinder, Ellipsoid, GeometryError, Hyperboloid, Plane, Sphere, Torus};
use chaplygin_geometry::{FormulaError, FormulaSurface};
use nalgebra::Vector3;
use serde::Deserialize;
use serde_json::Value;

/// One of the built-in surfaces, validated.
#[derive(Debug, Clone, PartialEq)]
pub enum BuiltinSurface {
    /// `{"type": "plane", "point": [..], "normal": [..]}` (default: `x3 = 0`).
    Plane(Plane),
    /// `{"type": "sphere", "radius": R, "center": [..]}` (default centre: the origin).
    Sphere(Sphere),
    /// `{"type": "hyperboloid", "waist": a}` (default `a = 1`, the surface (3.17)).
    Hyperboloid(Hyperboloid),
    /// `{"type": "torus", "major_radius": R, "minor_radius": r}`, `0 < r < R`.
    Torus(Torus),
    /// `{"type": "ellipsoid", "semi_axes": [a, b, c]}`.
    Ellipsoid(Ellipsoid),
    /// `{"type": "cylinder", "radius": r}` about `e3`.
    Cylinder(Cylinder),
    /// `{"type": "implicit", "phi": "...", "sample_box"?: [[lo, hi], [lo, hi], [lo, hi]]}`:
    /// `M = {phi = 0}` for a formula in `x1, x2, x3`.
    Implicit {
        /// The compiled formula.
        surface: FormulaSurface,
        /// A box `[lo_i, hi_i]` per axis (accepted as in the lie crate's system files;
        /// the plot samples its point cloud of the surface there).
        sample_box: Option<[[f64; 2]; 3]>,
    },
}

/// Calls `$body` with `$s` bound to the concrete surface inside a [`BuiltinSurface`]
/// (by value), so that generic code is monomorphised per built-in.
///
/// ```
/// use chaplygin_api::{surface::BuiltinSurface, with_surface};
/// use chaplygin_geometry::{Surface, Sphere};
/// use nalgebra::Vector3;
/// let s = BuiltinSurface::Sphere(Sphere::centered(2.0).unwrap());
/// let phi = with_surface!(s, |m| m.phi(&Vector3::new(0.0, 0.0, 2.0)));
/// assert!(phi.abs() < 1e-15);
/// ```
#[macro_export]
macro_rules! with_surface {
    ($surface:expr, |$s:ident| $body:expr) => {
        match $surface {
            $crate::surface::BuiltinSurface::Plane($s) => $body,
            $crate::surface::BuiltinSurface::Sphere($s) => $body,
            $crate::surface::BuiltinSurface::Hyperboloid($s) => $body,
            $crate::surface::BuiltinSurface::Torus($s) => $body,
            $crate::surface::BuiltinSurface::Ellipsoid($s) => $body,
            $crate::surface::BuiltinSurface::Cylinder($s) => $body,
            $crate::surface::BuiltinSurface::Implicit { surface: $s, .. } => $body,
        }
    };
}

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

impl BuiltinSurface {
    /// The `"type"` name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Plane(_) => "plane",
            Self::Sphere(_) => "sphere",
            Self::Hyperboloid(_) => "hyperboloid",
            Self::Torus(_) => "torus",
            Self::Ellipsoid(_) => "ellipsoid",
            Self::Cylinder(_) => "cylinder",
            Self::Implicit { .. } => "implicit surface",
        }
    }

    /// Whether constant controls have a closed-form flow here (`"method": "exact"`).
    pub fn has_closed_form(&self) -> bool {
        matches!(self, Self::Plane(_) | Self::Sphere(_))
    }

    /// Reads and validates the surface object found at `field` (usually `"surface"`).
    pub fn from_json(value: Value, field: &str) -> Result<Self, ApiError> {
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
                } => {
                    ApiError::invalid(at(parameter), format!("{} {requirement}", json::num(value)))
                }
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
                Self::Plane(Plane::new(point, normal).map_err(geometry)?)
            }
            RawSurface::Sphere { radius, center } => {
                let radius = json::number(&radius, &at("radius"))?;
                let center = match center {
                    Some(v) => json::vector3(&v, &at("center"))?,
                    None => Vector3::zeros(),
                };
                Self::Sphere(Sphere::new(center, radius).map_err(geometry)?)
            }
            RawSurface::Hyperboloid { waist } => {
                let waist = match waist {
                    Some(v) => json::number(&v, &at("waist"))?,
                    None => 1.0,
                };
                Self::Hyperboloid(Hyperboloid::new(waist).map_err(geometry)?)
            }
            RawSurface::Torus {
                major_radius,
                minor_radius,
            } => {
                let major = json::number(&major_radius, &at("major_radius"))?;
                let minor = json::number(&minor_radius, &at("minor_radius"))?;
                Self::Torus(Torus::new(major, minor).map_err(geometry)?)
            }
            RawSurface::Ellipsoid { semi_axes } => {
                let a = json::vector3(&semi_axes, &at("semi_axes"))?;
                Self::Ellipsoid(Ellipsoid::new([a.x, a.y, a.z]).map_err(geometry)?)
            }
            RawSurface::Cylinder { radius } => {
                let radius = json::number(&radius, &at("radius"))?;
                Self::Cylinder(Cylinder::new(radius).map_err(geometry)?)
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
                let sample_box = sample_box
                    .map(|v| parse_box(&v, &at("sample_box")))
                    .transpose()?;
                Self::Implicit {
                    surface,
                    sample_box,
                }
            }
        })
    }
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
