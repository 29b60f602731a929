//! # chaplygin-geometry
//!
//! The bottom layer of chaplygin: the geometry that the nonholonomic systems of the
//! dissertation live on, written without local coordinates.
//!
//! - [`Real`]: the scalar every equation is written over (`f64`, [`jet::Jet`], or a
//!   symbolic expression of `chaplygin-expr`, which defines the trait).
//! - [`Surface`]: `M = {phi(x) = 0}` with its normal `n(x)` and `N(x) = dn/dx`
//!   (Eq. (3.2)); built-ins in [`surfaces`], a surface from a formula in [`formula`],
//!   and [`AnySurface`] ([`any`]), the one enum of all of them.
//! - [`SurfaceSpec`] ([`spec`]): a surface as a request writes it, with its one table of
//!   defaults; `Serialize` with the `serde` feature.
//! - [`so3`]: the hat map, exp/log and their Jacobians; [`s2`]: unit-sphere helpers.
//! - [`Num`] ([`num`]): how every layer writes a number in a message.
//! - [`project`]: Newton projection onto `M`; [`sample`]: seeded random points, tangent
//!   vectors and rotations.
//!
//! This crate knows nothing of systems, controls or planners.

pub mod any;
pub mod error;
pub mod formula;
pub mod jet;
pub mod num;
pub mod project;
pub mod s2;
pub mod sample;
pub mod so3;
pub mod spec;
pub mod surface;
pub mod surfaces;
pub mod vector;

pub use any::{AnySurface, SurfaceVisitor};
pub use chaplygin_expr::Real;
pub use error::GeometryError;
pub use formula::{FormulaError, FormulaSurface};
pub use num::Num;
pub use spec::{SurfaceSpec, SurfaceSpecError};
pub use surface::Surface;
pub use surfaces::{Cylinder, Ellipsoid, Hyperboloid, Plane, Sphere, Torus};
