//! [`SurfaceSpec`]: the `"surface"` object of every request, as data, with its one table
//! of defaults ([`defaults`]), the surface it builds ([`SurfaceSpec::build`]) and its
//! report label; its points are drawn by [`crate::sample::PointSampler`].
//!
//! It is read from JSON by one reader, `chaplygin_api::surface::spec_from_json`, which
//! names the field of a bad value, takes every missing field from [`defaults`] and builds
//! through [`SurfaceSpec::build`]. With the `serde` feature it serialises (for reports)
//! as the JSON object `{"type": "torus", "major_radius": 2, "minor_radius": 1}` (tag
//! `type`, lowercase), which that reader reads back as the same spec.
//!
//! ```
//! use chaplygin_geometry::{AnySurface, SurfaceSpec};
//! let torus = SurfaceSpec::Torus { major_radius: 2.0, minor_radius: 1.0 };
//! assert_eq!(torus.label(), "torus(R=2, r=1)");
//! assert!(matches!(torus.build(), Ok(AnySurface::Torus(_))));
//! assert_eq!(SurfaceSpec::sphere(1.0).label(), "sphere(R=1)");
//! ```

use crate::{
    AnySurface, Cylinder, Ellipsoid, FormulaError, FormulaSurface, GeometryError, Hyperboloid,
    Plane, Sphere, Torus,
};
use nalgebra::Vector3;
use thiserror::Error;

/// The default of every optional field of a [`SurfaceSpec`], one function per field.
pub mod defaults {
    /// The plane's `point`: the origin.
    pub fn plane_point() -> [f64; 3] {
        [0.0; 3]
    }
    /// The plane's `normal`: `e3` (the plane `x3 = 0`).
    pub fn plane_normal() -> [f64; 3] {
        [0.0, 0.0, 1.0]
    }
    /// The sphere's `radius`: 1.
    pub fn sphere_radius() -> f64 {
        1.0
    }
    /// The sphere's `center`: the origin.
    pub fn sphere_center() -> [f64; 3] {
        [0.0; 3]
    }
    /// The hyperboloid's `waist`: 1.
    pub fn hyperboloid_waist() -> f64 {
        1.0
    }
    /// The torus's `major_radius` `R`: 2.
    pub fn torus_major_radius() -> f64 {
        2.0
    }
    /// The torus's `minor_radius` `r`: 1.
    pub fn torus_minor_radius() -> f64 {
        1.0
    }
    /// The ellipsoid's `semi_axes`: `(2, 1, 0.5)`.
    pub fn ellipsoid_semi_axes() -> [f64; 3] {
        [2.0, 1.0, 0.5]
    }
    /// The cylinder's `radius`: 1.
    pub fn cylinder_radius() -> f64 {
        1.0
    }
}

/// A surface as a request writes it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize),
    serde(tag = "type", rename_all = "lowercase")
)]
pub enum SurfaceSpec {
    /// The plane through `point` normal to `normal`.
    Plane {
        /// A point of the plane (default the origin).
        point: [f64; 3],
        /// The normal, any finite non-zero vector (default `e3`).
        normal: [f64; 3],
    },
    /// The sphere of `radius` about `center`.
    Sphere {
        /// Radius (default 1).
        radius: f64,
        /// Centre (default the origin).
        center: [f64; 3],
    },
    /// The one-sheet hyperboloid (3.17) with waist radius `waist`.
    Hyperboloid {
        /// Waist radius (default 1).
        waist: f64,
    },
    /// The torus (3.23).
    Torus {
        /// Major radius `R` (default 2).
        major_radius: f64,
        /// Minor radius `r` (default 1).
        minor_radius: f64,
    },
    /// The ellipsoid with semi-axes `(a, b, c)`.
    Ellipsoid {
        /// Semi-axes (default `(2, 1, 0.5)`).
        semi_axes: [f64; 3],
    },
    /// The cylinder about `e3`.
    Cylinder {
        /// Radius (default 1).
        radius: f64,
    },
    /// `M = {phi(x) = 0}` from a formula in `x1, x2, x3`.
    Implicit {
        /// The formula.
        phi: String,
        /// The box `[[lo, hi]; 3]` that sampled points are drawn from (then projected
        /// onto `M`, [`crate::sample::PointSampler`]); needed only where points are
        /// sampled.
        #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
        sample_box: Option<[[f64; 2]; 3]>,
    },
}

/// Why a [`SurfaceSpec`] is not a surface: one of the two errors a surface's construction
/// has (a closed set, matched exhaustively by the front ends that map them onto fields).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SurfaceSpecError {
    /// A parameter of a built-in is out of range (the constructor's error).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// The implicit surface's formula is not a surface.
    #[error(transparent)]
    Phi(#[from] FormulaError),
}

/// `[a, b, c]` with each number as `f64`'s `Display` writes it.
fn vector_label(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", v[0], v[1], v[2])
}

impl SurfaceSpec {
    /// The plane `x3 = 0`: every field at its default.
    pub fn plane() -> Self {
        Self::Plane {
            point: defaults::plane_point(),
            normal: defaults::plane_normal(),
        }
    }

    /// The sphere of `radius` about the origin.
    pub fn sphere(radius: f64) -> Self {
        Self::Sphere {
            radius,
            center: defaults::sphere_center(),
        }
    }

    /// The surface: the built-in's constructor, or [`FormulaSurface::new`].
    ///
    /// # Errors
    /// [`SurfaceSpecError::Geometry`] with the constructor's error for a parameter out of
    /// range; [`SurfaceSpecError::Phi`] for a formula that is not a surface.
    pub fn build(&self) -> Result<AnySurface, SurfaceSpecError> {
        Ok(match self {
            Self::Plane { point, normal } => {
                Plane::new(Vector3::from(*point), Vector3::from(*normal))?.into()
            }
            Self::Sphere { radius, center } => Sphere::new(Vector3::from(*center), *radius)?.into(),
            Self::Hyperboloid { waist } => Hyperboloid::new(*waist)?.into(),
            Self::Torus {
                major_radius,
                minor_radius,
            } => Torus::new(*major_radius, *minor_radius)?.into(),
            Self::Ellipsoid { semi_axes } => Ellipsoid::new(*semi_axes)?.into(),
            Self::Cylinder { radius } => Cylinder::new(*radius)?.into(),
            Self::Implicit { phi, .. } => FormulaSurface::new(phi)?.into(),
        })
    }

    /// A short name for reports: `plane`, `sphere(R=1)`, `hyperboloid(a=1)`,
    /// `torus(R=2, r=1)`, `ellipsoid(2, 1, 0.5)`, `cylinder(r=1)`, `implicit(<phi>)`; a
    /// plane's `point` / `normal` and a sphere's `center` are added only when not the
    /// default (`plane(point=[0, 0, 1])`, `sphere(R=1, center=[1, 0, 0])`).
    pub fn label(&self) -> String {
        match self {
            Self::Plane { point, normal } => {
                let mut parts = Vec::new();
                if *point != defaults::plane_point() {
                    parts.push(format!("point={}", vector_label(point)));
                }
                if *normal != defaults::plane_normal() {
                    parts.push(format!("normal={}", vector_label(normal)));
                }
                if parts.is_empty() {
                    "plane".into()
                } else {
                    format!("plane({})", parts.join(", "))
                }
            }
            Self::Sphere { radius, center } => {
                if *center == defaults::sphere_center() {
                    format!("sphere(R={radius})")
                } else {
                    format!("sphere(R={radius}, center={})", vector_label(center))
                }
            }
            Self::Hyperboloid { waist } => format!("hyperboloid(a={waist})"),
            Self::Torus {
                major_radius,
                minor_radius,
            } => format!("torus(R={major_radius}, r={minor_radius})"),
            Self::Ellipsoid {
                semi_axes: [a, b, c],
            } => format!("ellipsoid({a}, {b}, {c})"),
            Self::Cylinder { radius } => format!("cylinder(r={radius})"),
            Self::Implicit { phi, .. } => format!("implicit({phi})"),
        }
    }
}
