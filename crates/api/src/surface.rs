//! The `"surface"` object of a request: it selects one of the built-in surfaces, or a
//! formula, as an [`AnySurface`].
//!
//! The schema is geometry's [`SurfaceSpec`], the one shared with the lie crate's system
//! files: [`from_json`] reads each field itself (so that an error names the field and the
//! value), takes a missing one from [`defaults`], and builds through
//! [`SurfaceSpec::build`].
//!
//! Besides the built-ins, `{"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1"}` is a
//! surface `M = {phi = 0}` from a formula in `x1, x2, x3`, compiled once by
//! [`FormulaSurface`](chaplygin_geometry::FormulaSurface) (its `n` and `N` come exactly from jets, like a built-in's).

use crate::error::ApiError;
use crate::json::{self, quote_vector};
use chaplygin_geometry::spec::defaults;
use chaplygin_geometry::{AnySurface, FormulaError, GeometryError, SurfaceSpec, SurfaceSpecError};
use nalgebra::Vector3;
use serde::{Deserialize, Deserializer};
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
        #[serde(default, deserialize_with = "present")]
        radius: Option<Value>,
        #[serde(default)]
        center: Option<Value>,
    },
    Hyperboloid {
        #[serde(default)]
        waist: Option<Value>,
    },
    Torus {
        #[serde(default, deserialize_with = "present")]
        major_radius: Option<Value>,
        #[serde(default, deserialize_with = "present")]
        minor_radius: Option<Value>,
    },
    Ellipsoid {
        #[serde(default, deserialize_with = "present")]
        semi_axes: Option<Value>,
    },
    Cylinder {
        #[serde(default, deserialize_with = "present")]
        radius: Option<Value>,
    },
    Implicit {
        phi: Value,
        #[serde(default)]
        sample_box: Option<Value>,
    },
}

/// A field that is there, `null` included (so that `null` is refused as a number, as it
/// was when the field was required); an absent one is `None` by `default`.
fn present<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Value>, D::Error> {
    Value::deserialize(d).map(Some)
}

/// The `"surface"` schema as the help of `simulate`, `plan`, `brackets` and `stlc` shows
/// it, with the defaults of [`chaplygin_geometry::spec::defaults`] (a test checks them).
macro_rules! surface_format {
    () => {
        "  \"surface\":  {\"type\": \"plane\", \"point\"?: [0, 0, 0], \"normal\"?: [0, 0, 1]}
            | {\"type\": \"sphere\", \"radius\"?: 1, \"center\"?: [0, 0, 0]}
            | {\"type\": \"hyperboloid\", \"waist\"?: 1}
            | {\"type\": \"torus\", \"major_radius\"?: 2, \"minor_radius\"?: 1}   (0 < r < R)
            | {\"type\": \"ellipsoid\", \"semi_axes\"?: [2, 1, 0.5]}
            | {\"type\": \"cylinder\", \"radius\"?: 1}
            | {\"type\": \"implicit\", \"phi\": \"x1^2/4 + x2^2 + x3^2 - 1\",
               \"sample_box\"?: [[lo, hi], [lo, hi], [lo, hi]]}   (M = {phi = 0})
"
    };
}
pub(crate) use surface_format;

/// Whether constant controls have a closed-form flow on `surface` (`"method":
/// "exact"`): the systems' [`ExactFlow`](chaplygin_systems::ExactFlow) on an
/// [`AnySurface`] has one on the plane and the sphere.
pub fn has_closed_form(surface: &AnySurface) -> bool {
    chaplygin_systems::has_exact_flow(surface)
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
    // A field given is read (its error names it); a missing one is the shared default.
    let number = |v: Option<Value>, name: &str, default: fn() -> f64| match v {
        Some(v) => json::number(&v, &at(name)),
        None => Ok(default()),
    };
    let vector = |v: Option<Value>, name: &str, default: fn() -> [f64; 3]| match v {
        Some(v) => json::vector3(&v, &at(name)).map(|a| [a.x, a.y, a.z]),
        None => Ok(default()),
    };
    // The sample box is checked after the formula compiles (a bad formula is reported
    // first), so its reading is held until then.
    let mut held_box = Ok(());
    let spec = match raw {
        RawSurface::Plane { point, normal } => SurfaceSpec::Plane {
            point: vector(point, "point", defaults::plane_point)?,
            normal: vector(normal, "normal", defaults::plane_normal)?,
        },
        RawSurface::Sphere { radius, center } => SurfaceSpec::Sphere {
            radius: number(radius, "radius", defaults::sphere_radius)?,
            center: vector(center, "center", defaults::sphere_center)?,
        },
        RawSurface::Hyperboloid { waist } => SurfaceSpec::Hyperboloid {
            waist: number(waist, "waist", defaults::hyperboloid_waist)?,
        },
        RawSurface::Torus {
            major_radius,
            minor_radius,
        } => SurfaceSpec::Torus {
            major_radius: number(major_radius, "major_radius", defaults::torus_major_radius)?,
            minor_radius: number(minor_radius, "minor_radius", defaults::torus_minor_radius)?,
        },
        RawSurface::Ellipsoid { semi_axes } => SurfaceSpec::Ellipsoid {
            semi_axes: vector(semi_axes, "semi_axes", defaults::ellipsoid_semi_axes)?,
        },
        RawSurface::Cylinder { radius } => SurfaceSpec::Cylinder {
            radius: number(radius, "radius", defaults::cylinder_radius)?,
        },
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
            // Kept as in the lie crate's system files, where it bounds the audit's
            // samples; simulate and plan have no use for it beyond checking it.
            let sample_box = match sample_box.map(|v| parse_box(&v, &at("sample_box"))) {
                Some(Ok(b)) => Some(b),
                Some(Err(e)) => {
                    held_box = Err(e);
                    None
                }
                None => None,
            };
            SurfaceSpec::Implicit {
                phi: text.to_string(),
                sample_box,
            }
        }
    };
    let surface = spec.build().map_err(|e| match e {
        SurfaceSpecError::Geometry(e) => geometry(e),
        // "at position P: expected ..., found ..." (P: 0-based character offset).
        SurfaceSpecError::Phi(FormulaError::Parse(p)) => {
            let phi = match &spec {
                SurfaceSpec::Implicit { phi, .. } => Value::from(phi.as_str()),
                _ => Value::Null,
            };
            ApiError::invalid(at("phi"), format!("{} in {}", p, json::quote(&phi)))
        }
        SurfaceSpecError::Phi(other) => ApiError::invalid(at("phi"), other.to_string()),
    })?;
    held_box?;
    Ok(surface)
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

#[cfg(test)]
mod tests {
    use chaplygin_geometry::spec::defaults;

    fn vector(v: [f64; 3]) -> String {
        format!("[{}, {}, {}]", v[0], v[1], v[2])
    }

    /// The help shows the defaults the parsers use.
    #[test]
    fn the_help_shows_the_defaults_of_the_one_table() {
        let text = surface_format!();
        for shown in [
            format!("\"point\"?: {}", vector(defaults::plane_point())),
            format!("\"normal\"?: {}", vector(defaults::plane_normal())),
            format!("\"radius\"?: {}, ", defaults::sphere_radius()),
            format!("\"center\"?: {}", vector(defaults::sphere_center())),
            format!("\"waist\"?: {}", defaults::hyperboloid_waist()),
            format!("\"major_radius\"?: {}", defaults::torus_major_radius()),
            format!("\"minor_radius\"?: {}", defaults::torus_minor_radius()),
            format!(
                "\"semi_axes\"?: {}",
                vector(defaults::ellipsoid_semi_axes())
            ),
            format!("\"cylinder\", \"radius\"?: {}", defaults::cylinder_radius()),
        ] {
            assert!(text.contains(&shown), "the help lacks {shown}");
        }
        for format in [crate::simulate::FORMAT, crate::brackets::FORMAT] {
            assert!(format.contains(text));
        }
    }
}
