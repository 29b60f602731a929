//! [`AnySurface`]: one value for "the surface of this request", whichever it is.
//!
//! [`Surface`] has generic methods and is not dyn-compatible, so code that takes the
//! surface at run time (a request, a planner selecting the thesis's maneuver, the fuzz
//! harnesses) holds an [`AnySurface`]: every built-in and the [`FormulaSurface`], with
//! [`Surface`] implemented by forwarding every method to the inner surface (its closed
//! forms and its length scale included), so it is exactly the surface it holds.
//!
//! ```
//! use chaplygin_geometry::{AnySurface, Surface, Torus};
//! use nalgebra::Vector3;
//! use approx::assert_relative_eq;
//! let torus = Torus::new(2.0, 1.0).unwrap();
//! let any = AnySurface::from(torus.clone());
//! assert_eq!(any.name(), "torus");
//! let x = Vector3::new(3.0, 0.0, 0.0);
//! assert_relative_eq!(any.normal(&x), Vector3::x());
//! assert_eq!(any.normal_and_jacobian(&x), torus.normal_and_jacobian(&x));
//! assert_relative_eq!(any.length_scale(), 3.0);
//! ```

use crate::{
    Cylinder, Ellipsoid, FormulaSurface, Hyperboloid, Plane, Real, Sphere, Surface, Torus,
};
use nalgebra::{Matrix3, Vector3};

/// Every surface chaplygin knows by name: the built-ins and a formula.
#[derive(Debug, Clone, PartialEq)]
pub enum AnySurface {
    /// A plane (thesis 3.4, 4.4, 5.3).
    Plane(Plane),
    /// A sphere (3.5, 4.5, 5.4).
    Sphere(Sphere),
    /// A one-sheet circular hyperboloid (3.17).
    Hyperboloid(Hyperboloid),
    /// A ring torus (3.23).
    Torus(Torus),
    /// An ellipsoid.
    Ellipsoid(Ellipsoid),
    /// A circular cylinder about `e3`.
    Cylinder(Cylinder),
    /// `M = {phi(x) = 0}` for a formula in `x1, x2, x3`.
    Formula(FormulaSurface),
}

/// `$body` with `$s` bound to the surface inside `$any`.
macro_rules! each {
    ($any:expr, |$s:ident| $body:expr) => {
        match $any {
            AnySurface::Plane($s) => $body,
            AnySurface::Sphere($s) => $body,
            AnySurface::Hyperboloid($s) => $body,
            AnySurface::Torus($s) => $body,
            AnySurface::Ellipsoid($s) => $body,
            AnySurface::Cylinder($s) => $body,
            AnySurface::Formula($s) => $body,
        }
    };
}

impl AnySurface {
    /// `"plane"`, `"sphere"`, `"hyperboloid"`, `"torus"`, `"ellipsoid"`, `"cylinder"` or
    /// `"implicit surface"` (a formula): the surface as messages name it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Plane(_) => "plane",
            Self::Sphere(_) => "sphere",
            Self::Hyperboloid(_) => "hyperboloid",
            Self::Torus(_) => "torus",
            Self::Ellipsoid(_) => "ellipsoid",
            Self::Cylinder(_) => "cylinder",
            Self::Formula(_) => "implicit surface",
        }
    }
}

/// Generic code run on the concrete surface inside an [`AnySurface`]
/// ([`AnySurface::visit`]).
///
/// Every call through [`AnySurface`]'s own [`Surface`] impl matches on the variant. That
/// is free for a call now and then, but in a hot loop (an integration, a planner's
/// shooting) the seven inlined arms keep the compiler from inlining the surface into the
/// vector field. A visitor matches once and runs the whole computation on the concrete
/// type, monomorphised per surface.
pub trait SurfaceVisitor {
    /// What the computation returns.
    type Output;
    /// Runs the computation on `surface`.
    fn visit<M: Surface + Clone + 'static>(self, surface: &M) -> Self::Output;
}

impl AnySurface {
    /// Runs `visitor` on the concrete surface inside.
    ///
    /// ```
    /// use chaplygin_geometry::{AnySurface, Sphere, Surface, SurfaceVisitor};
    /// use nalgebra::Vector3;
    /// struct Phi(Vector3<f64>);
    /// impl SurfaceVisitor for Phi {
    ///     type Output = f64;
    ///     fn visit<M: Surface + Clone + 'static>(self, surface: &M) -> f64 {
    ///         surface.phi(&self.0)
    ///     }
    /// }
    /// let any = AnySurface::from(Sphere::centered(2.0).unwrap());
    /// assert_eq!(any.visit(Phi(Vector3::new(0.0, 0.0, 2.0))), 0.0);
    /// ```
    pub fn visit<V: SurfaceVisitor>(&self, visitor: V) -> V::Output {
        each!(self, |m| visitor.visit(m))
    }
}

impl Surface for AnySurface {
    fn phi<S: Real>(&self, x: &Vector3<S>) -> S {
        each!(self, |m| m.phi(x))
    }
    fn gradient<S: Real>(&self, x: &Vector3<S>) -> Vector3<S> {
        each!(self, |m| m.gradient(x))
    }
    fn hessian<S: Real>(&self, x: &Vector3<S>) -> Matrix3<S> {
        each!(self, |m| m.hessian(x))
    }
    fn normal_and_jacobian<S: Real>(&self, x: &Vector3<S>) -> (Vector3<S>, Matrix3<S>) {
        each!(self, |m| m.normal_and_jacobian(x))
    }
    fn normal<S: Real>(&self, x: &Vector3<S>) -> Vector3<S> {
        each!(self, |m| m.normal(x))
    }
    fn normal_jacobian<S: Real>(&self, x: &Vector3<S>) -> Matrix3<S> {
        each!(self, |m| m.normal_jacobian(x))
    }
    fn length_scale(&self) -> f64 {
        each!(self, |m| m.length_scale())
    }
}

macro_rules! from_surface {
    ($($variant:ident($t:ty)),*) => {$(
        impl From<$t> for AnySurface {
            fn from(surface: $t) -> Self {
                Self::$variant(surface)
            }
        }
    )*};
}

from_surface!(
    Plane(Plane),
    Sphere(Sphere),
    Hyperboloid(Hyperboloid),
    Torus(Torus),
    Ellipsoid(Ellipsoid),
    Cylinder(Cylinder),
    Formula(FormulaSurface)
);
