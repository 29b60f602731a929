//! The `"surface"` object of a request: it selects one of the built-in surfaces, or a
//! formula, as an [`AnySurface`].
//!
//! The schema is geometry's [`SurfaceSpec`], the one shared with the lie crate's system
//! files: [`from_json`] dispatches on `"type"` and reads that type's fields as
//! [`checked`](crate::checked) values (so that an error names the field and the value),
//! takes a missing one from [`defaults`], and builds through [`SurfaceSpec::build`].
//!
//! Besides the built-ins, `{"type": "implicit", "phi": "x1^2/4 + x2^2 + x3^2 - 1"}` is a
//! surface `M = {phi = 0}` from a formula in `x1, x2, x3`, compiled once by
//! [`FormulaSurface`](chaplygin_geometry::FormulaSurface) (its `n` and `N` come exactly from jets, like a built-in's).

use crate::checked::{Box3, Finite, Vec3, from_value_at, present};
use crate::error::ApiError;
use crate::json::{self, quote_vector};
use chaplygin_geometry::spec::defaults;
use chaplygin_geometry::{AnySurface, FormulaError, GeometryError, SurfaceSpec, SurfaceSpecError};
use nalgebra::Vector3;
use serde::de::{self, IgnoredAny};
use serde::{Deserialize, Deserializer};
use serde_json::Value;

/// The surface types, by `"type"`.
#[derive(Deserialize)]
#[serde(rename_all = "lowercase")]
enum SurfaceType {
    Plane,
    Sphere,
    Hyperboloid,
    Torus,
    Ellipsoid,
    Cylinder,
    Implicit,
}

/// The fields of each surface type as written; a missing one is taken from
/// [`defaults`], a `null` is refused.
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a plane {\"type\": \"plane\", \"point\"?, \"normal\"?}"
)]
struct PlaneJson {
    #[serde(rename = "type")]
    _type: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    point: Option<Vec3>,
    #[serde(default, deserialize_with = "present")]
    normal: Option<Vec3>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a sphere {\"type\": \"sphere\", \"radius\"?, \"center\"?}"
)]
struct SphereJson {
    #[serde(rename = "type")]
    _type: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    radius: Option<Finite>,
    #[serde(default, deserialize_with = "present")]
    center: Option<Vec3>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a hyperboloid {\"type\": \"hyperboloid\", \"waist\"?}"
)]
struct HyperboloidJson {
    #[serde(rename = "type")]
    _type: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    waist: Option<Finite>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a torus {\"type\": \"torus\", \"major_radius\"?, \"minor_radius\"?}"
)]
struct TorusJson {
    #[serde(rename = "type")]
    _type: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    major_radius: Option<Finite>,
    #[serde(default, deserialize_with = "present")]
    minor_radius: Option<Finite>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an ellipsoid {\"type\": \"ellipsoid\", \"semi_axes\"?}"
)]
struct EllipsoidJson {
    #[serde(rename = "type")]
    _type: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    semi_axes: Option<Vec3>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a cylinder {\"type\": \"cylinder\", \"radius\"?}"
)]
struct CylinderJson {
    #[serde(rename = "type")]
    _type: IgnoredAny,
    #[serde(default, deserialize_with = "present")]
    radius: Option<Finite>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an implicit surface {\"type\": \"implicit\", \"phi\", \"sample_box\"?}"
)]
struct ImplicitJson {
    #[serde(rename = "type")]
    _type: IgnoredAny,
    phi: Formula,
    /// Read after the formula compiles (a bad formula is reported first).
    #[serde(default)]
    sample_box: Option<Value>,
}

/// `"phi"`: a formula as a string.
struct Formula(String);

impl<'de> Deserialize<'de> for Formula {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(s) => Ok(Self(s)),
            other => Err(de::Error::custom(format!(
                "expected a formula in x1, x2, x3 as a string, got {}",
                json::quote(&other)
            ))),
        }
    }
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
///
/// # Errors
/// As [`spec_from_json`].
pub fn from_json(value: Value, field: &str) -> Result<AnySurface, ApiError> {
    spec_from_json(value, field).map(|(_, surface)| surface)
}

/// Reads and validates the surface object found at `field`: the spec as written, every
/// missing field taken from [`defaults`] (an implicit surface keeps its checked
/// `sample_box`), and the surface it builds.
///
/// # Errors
/// [`ApiError::Invalid`] naming the field (`surface.radius`, `surface.phi`) and its
/// value: not an object, an unknown type or field, a parameter out of range, a formula
/// that is not a surface, a malformed `sample_box`.
pub fn spec_from_json(value: Value, field: &str) -> Result<(SurfaceSpec, AnySurface), ApiError> {
    let at = |name: &str| format!("{field}.{name}");
    if !value.is_object() {
        return Err(ApiError::invalid(
            field,
            format!(
                "expected an object {{\"type\": ..}}, got {}",
                json::quote(&value)
            ),
        ));
    }
    let kind: SurfaceType = match value.get("type") {
        Some(t @ Value::String(_)) => from_value_at(t.clone(), &at("type"))?,
        Some(t) => {
            return Err(ApiError::invalid(
                at("type"),
                format!(
                    "expected a surface type as a string (\"plane\", \"sphere\", \"hyperboloid\", \"torus\", \"ellipsoid\", \"cylinder\", \"implicit\"), got {}",
                    json::quote(t)
                ),
            ));
        }
        None => return Err(ApiError::invalid(field, "missing field `type`")),
    };
    let number = |v: Option<Finite>, default: fn() -> f64| v.map_or_else(default, Finite::get);
    let vector = |v: Option<Vec3>, default: fn() -> [f64; 3]| v.map_or_else(default, |v| v.array());
    let mut sample_box = None;
    let mut spec = match kind {
        SurfaceType::Plane => {
            let s: PlaneJson = from_value_at(value, field)?;
            SurfaceSpec::Plane {
                point: vector(s.point, defaults::plane_point),
                normal: vector(s.normal, defaults::plane_normal),
            }
        }
        SurfaceType::Sphere => {
            let s: SphereJson = from_value_at(value, field)?;
            SurfaceSpec::Sphere {
                radius: number(s.radius, defaults::sphere_radius),
                center: vector(s.center, defaults::sphere_center),
            }
        }
        SurfaceType::Hyperboloid => {
            let s: HyperboloidJson = from_value_at(value, field)?;
            SurfaceSpec::Hyperboloid {
                waist: number(s.waist, defaults::hyperboloid_waist),
            }
        }
        SurfaceType::Torus => {
            let s: TorusJson = from_value_at(value, field)?;
            SurfaceSpec::Torus {
                major_radius: number(s.major_radius, defaults::torus_major_radius),
                minor_radius: number(s.minor_radius, defaults::torus_minor_radius),
            }
        }
        SurfaceType::Ellipsoid => {
            let s: EllipsoidJson = from_value_at(value, field)?;
            SurfaceSpec::Ellipsoid {
                semi_axes: vector(s.semi_axes, defaults::ellipsoid_semi_axes),
            }
        }
        SurfaceType::Cylinder => {
            let s: CylinderJson = from_value_at(value, field)?;
            SurfaceSpec::Cylinder {
                radius: number(s.radius, defaults::cylinder_radius),
            }
        }
        SurfaceType::Implicit => {
            let s: ImplicitJson = from_value_at(value, field)?;
            sample_box = s.sample_box;
            SurfaceSpec::Implicit {
                phi: s.phi.0,
                sample_box: None,
            }
        }
    };
    let surface = spec.build().map_err(|e| match e {
        SurfaceSpecError::Geometry(e) => geometry_error(e, field),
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
    // Read after the formula compiles; it bounds the audit's samples, and simulate and
    // plan have no use for it beyond checking it.
    if let (Some(b), SurfaceSpec::Implicit { sample_box, .. }) = (sample_box, &mut spec) {
        *sample_box = Some(from_value_at::<Box3>(b, &at("sample_box"))?.0);
    }
    Ok((spec, surface))
}

/// A constructor's error mapped onto the request field it came from.
fn geometry_error(e: GeometryError, field: &str) -> ApiError {
    match e {
        GeometryError::InvalidParameter {
            parameter,
            value,
            requirement,
            ..
        } => ApiError::invalid(
            format!("{field}.{parameter}"),
            format!("{} {requirement}", json::num(value)),
        ),
        GeometryError::DegenerateVector { what, value } => {
            let name = what.rsplit(' ').next().unwrap_or(what);
            ApiError::invalid(
                format!("{field}.{name}"),
                format!(
                    "{} must be a finite non-zero vector",
                    quote_vector(&Vector3::from(value))
                ),
            )
        }
        other => ApiError::invalid(field, other.to_string()),
    }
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
