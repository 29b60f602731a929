//! The `"surface"` object of a request and the enum of built-in surfaces it selects.
//!
//! [`Surface`](chaplygin_geometry::Surface) has generic methods and is not
//! dyn-compatible, so a request's surface is a [`BuiltinSurface`] and code that needs
//! the concrete type is written once as a generic function and called through
//! [`with_surface!`](crate::with_surface), which monomorphises it per built-in.

use crate::error::CliError;
use crate::json::{self, quote_vector};
use chaplygin_geometry::{Cylinder, Ellipsoid, GeometryError, Hyperboloid, Plane, Sphere, Torus};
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
}

/// Calls `$body` with `$s` bound to the concrete surface inside a [`BuiltinSurface`]
/// (by value), so that generic code is monomorphised per built-in.
///
/// ```
/// use chaplygin_cli::{surface::BuiltinSurface, with_surface};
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
        }
    }

    /// Whether constant controls have a closed-form flow here (`"method": "exact"`).
    pub fn has_closed_form(&self) -> bool {
        matches!(self, Self::Plane(_) | Self::Sphere(_))
    }

    /// Reads and validates the surface object found at `field` (usually `"surface"`).
    pub fn from_json(value: Value, field: &str) -> Result<Self, CliError> {
        let raw: RawSurface = json::parse(value, field)?;
        let at = |name: &str| format!("{field}.{name}");
        // Maps a constructor's error onto the request field it came from.
        let geometry = |e: GeometryError| -> CliError {
            match e {
                GeometryError::InvalidParameter {
                    parameter,
                    value,
                    requirement,
                    ..
                } => {
                    CliError::invalid(at(parameter), format!("{} {requirement}", json::num(value)))
                }
                GeometryError::DegenerateVector { what, value } => {
                    let name = what.rsplit(' ').next().unwrap_or(what);
                    CliError::invalid(
                        at(name),
                        format!(
                            "{} must be a finite non-zero vector",
                            quote_vector(&Vector3::from(value))
                        ),
                    )
                }
                other => CliError::invalid(field, other.to_string()),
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
        })
    }
}
