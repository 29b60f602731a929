//! The knife edge (Chapter 3): contact point `x in M`, heading `gamma in T_x M`, controls
//! speed `V` and turn rate `omega`, in the heading form (3.1)-(3.2) and the equivalent
//! sigma form (3.4)-(3.5), on any surface.

use crate::SystemKind;
use crate::error::SystemError;
use crate::parts::{project_contact, project_direction, put3, vec3};
use crate::traits::{ConfigurationManifold, ControlAffine, ExactFlow, Fields, Residuals};
use chaplygin_geometry::surface::relative_distance;
use chaplygin_geometry::{AnySurface, Plane, Real, Sphere, Surface, so3};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

/// A knife-edge state `(x, gamma)` in `Q = {x in M, |gamma| = 1, gamma in T_x M}` (3.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnifeEdgeState {
    /// The contact point `x`.
    pub x: Vector3<f64>,
    /// The heading `gamma`.
    pub heading: Vector3<f64>,
}

impl KnifeEdgeState {
    /// Packs `(x, gamma)` into the ambient state `q in R^6`.
    pub fn to_vector(&self) -> SVector<f64, 6> {
        let mut q = SVector::zeros();
        put3(&mut q, 0, &self.x);
        put3(&mut q, 3, &self.heading);
        q
    }

    /// Unpacks an ambient state.
    pub fn from_vector(q: &SVector<f64, 6>) -> Self {
        Self {
            x: vec3(q, 0),
            heading: vec3(q, 3),
        }
    }

    /// `sigma = n(x) x gamma`, the third attitude vector (Section 3.2).
    pub fn sigma<M: Surface>(&self, surface: &M) -> Vector3<f64> {
        surface.normal(&self.x).cross(&self.heading)
    }
}

/// The knife edge on a surface `M`, heading form (3.1)-(3.2):
/// `xdot = V gamma`, `gammadot = omega S(n) gamma - V (gamma^T N gamma) n`.
///
/// ```
/// use chaplygin_systems::{ControlAffine, KnifeEdge, KnifeEdgeState};
/// use chaplygin_geometry::Plane;
/// use nalgebra::{Vector2, Vector3};
/// use approx::assert_relative_eq;
/// let k = KnifeEdge::new(Plane::horizontal());
/// let q = KnifeEdgeState { x: Vector3::zeros(), heading: Vector3::x() }.to_vector();
/// let qdot = k.velocity(&q, &Vector2::new(2.0, 1.0));
/// // Moves along gamma at speed 2 and turns gamma towards e2 at rate 1.
/// assert_relative_eq!(qdot, nalgebra::SVector::<f64, 6>::from([2.0, 0.0, 0.0, 0.0, 1.0, 0.0]));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct KnifeEdge<M> {
    surface: M,
}

impl<M: Surface> KnifeEdge<M> {
    /// The knife edge on `surface`.
    pub fn new(surface: M) -> Self {
        Self { surface }
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        &self.surface
    }
}

impl<M: Surface> ControlAffine<6, 2> for KnifeEdge<M> {
    fn has_drift(&self) -> bool {
        false
    }
    fn control_names(&self) -> [&'static str; 2] {
        SystemKind::KNIFE_EDGE_CONTROLS
    }
    fn state_names(&self) -> [&'static str; 6] {
        ["x1", "x2", "x3", "heading1", "heading2", "heading3"]
    }
    /// `g1 = (gamma, -(gamma^T N gamma) n)`, `g2 = (0, S(n) gamma)` (Section 3.3).
    fn fields<S: Real>(&self, q: &SVector<S, 6>) -> Fields<S, 6, 2> {
        let (x, gamma) = (vec3(q, 0), vec3(q, 3));
        let (n, big_n) = self.surface.normal_and_jacobian(&x);
        let curvature = gamma.dot(&(&big_n * &gamma));
        let mut g1 = SVector::zeros();
        put3(&mut g1, 0, &gamma);
        put3(&mut g1, 3, &(&n * -curvature));
        let mut g2 = SVector::zeros();
        put3(&mut g2, 3, &n.cross(&gamma));
        Fields {
            drift: SVector::zeros(),
            controls: [g1, g2],
        }
    }
}

/// Residuals shared by the heading and sigma forms: `x` on `M`, `v` unit and tangent.
pub(crate) fn heading_residuals<M: Surface>(
    surface: &M,
    x: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Residuals {
    Residuals {
        surface: surface.phi(x).abs(),
        surface_distance: relative_distance(surface, x),
        unit: Some((v.norm() - 1.0).abs()),
        tangent: Some(surface.normal(x).dot(v).abs()),
        ..Residuals::default()
    }
}

/// Constraints of `Q` for `(x, v)`: `phi(x)`, `|v|^2 - 1`, `grad phi(x) . v`.
pub(crate) fn heading_constraints<M: Surface, S: Real>(
    surface: &M,
    x: &Vector3<S>,
    v: &Vector3<S>,
) -> Vec<S> {
    vec![
        surface.phi(x),
        v.dot(v) - S::one(),
        surface.gradient(x).dot(v),
    ]
}

/// Projects `(x, v)`: `x` onto `M`, then `v` onto `T_x M` and normalised.
pub(crate) fn project_heading<M: Surface>(
    surface: &M,
    x: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Result<(Vector3<f64>, Vector3<f64>), SystemError> {
    let x = project_contact(surface, x)?;
    let v = project_direction("heading", &surface.normal(&x), v)?;
    Ok((x, v))
}

/// `Q = {(x, v): x in M, |v| = 1, v in T_x M}`: the same manifold for the heading form
/// (`v = gamma`, (3.3)) and the sigma form (`v = sigma`).
macro_rules! unit_tangent_manifold {
    ($system:ident) => {
        impl<M: Surface> ConfigurationManifold<6> for $system<M> {
            fn dimension(&self) -> usize {
                3
            }
            fn residuals(&self, q: &SVector<f64, 6>) -> Residuals {
                heading_residuals(&self.surface, &vec3(q, 0), &vec3(q, 3))
            }
            fn constraints<S: Real>(&self, q: &SVector<S, 6>) -> Vec<S> {
                heading_constraints(&self.surface, &vec3(q, 0), &vec3(q, 3))
            }
            fn project(&self, q: &SVector<f64, 6>) -> Result<SVector<f64, 6>, SystemError> {
                let (x, heading) = project_heading(&self.surface, &vec3(q, 0), &vec3(q, 3))?;
                Ok(KnifeEdgeState { x, heading }.to_vector())
            }
        }
    };
}
unit_tangent_manifold!(KnifeEdge);

/// The knife edge in the sigma form (3.4)-(3.5), state `(x, sigma)` with
/// `sigma = n x gamma`: `xdot = -V S(n) sigma`,
/// `sigmadot = omega S(n) sigma + V (sigma^T N S(n) sigma) n`.
#[derive(Debug, Clone, PartialEq)]
pub struct KnifeEdgeSigma<M> {
    surface: M,
}

impl<M: Surface> KnifeEdgeSigma<M> {
    /// The knife edge, sigma form, on `surface`.
    pub fn new(surface: M) -> Self {
        Self { surface }
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        &self.surface
    }
}

impl<M: Surface> ControlAffine<6, 2> for KnifeEdgeSigma<M> {
    fn has_drift(&self) -> bool {
        false
    }
    fn control_names(&self) -> [&'static str; 2] {
        SystemKind::KNIFE_EDGE_CONTROLS
    }
    fn state_names(&self) -> [&'static str; 6] {
        ["x1", "x2", "x3", "sigma1", "sigma2", "sigma3"]
    }
    /// `g1 = (-S(n) sigma, (sigma^T N S(n) sigma) n)`, `g2 = (0, S(n) sigma)` (Section 3.3).
    fn fields<S: Real>(&self, q: &SVector<S, 6>) -> Fields<S, 6, 2> {
        let (x, sigma) = (vec3(q, 0), vec3(q, 3));
        let (n, big_n) = self.surface.normal_and_jacobian(&x);
        let n_cross_sigma = n.cross(&sigma);
        let coefficient = sigma.dot(&(&big_n * &n_cross_sigma));
        let mut g1 = SVector::zeros();
        put3(&mut g1, 0, &-n_cross_sigma.clone());
        put3(&mut g1, 3, &(&n * coefficient));
        let mut g2 = SVector::zeros();
        put3(&mut g2, 3, &n_cross_sigma);
        Fields {
            drift: SVector::zeros(),
            controls: [g1, g2],
        }
    }
}

unit_tangent_manifold!(KnifeEdgeSigma);

/// On a plane with unit normal `n`: after travelling `distance` while turning by `angle`
/// at constant rates, `gamma = exp(angle n) gamma0` and
/// `x = x0 + distance Jl(angle n) gamma0` (`Jl` the left Jacobian: the mean of the
/// rotation over the segment).
pub(crate) fn plane_flow(
    n: &Vector3<f64>,
    x: &Vector3<f64>,
    gamma: &Vector3<f64>,
    distance: f64,
    angle: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let w = n * angle;
    (
        x + so3::left_jacobian(&w) * gamma * distance,
        so3::exp(&w) * gamma,
    )
}

/// On a sphere: the frame `F = [gamma, sigma, nu]` turns as `F exp(S(w))` with body
/// rotation `w = (0, distance / R, angle)`, and `x = c + R nu`.
pub(crate) fn sphere_flow(
    sphere: &Sphere,
    x: &Vector3<f64>,
    gamma: &Vector3<f64>,
    distance: f64,
    angle: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let nu = (x - sphere.center()) / sphere.radius();
    let frame = Matrix3::from_columns(&[*gamma, nu.cross(gamma), nu]);
    let turned = frame * so3::exp(&Vector3::new(0.0, distance / sphere.radius(), angle));
    (
        sphere.center() + turned.column(2) * sphere.radius(),
        turned.column(0).into_owned(),
    )
}

impl ExactFlow<6, 2> for KnifeEdge<Plane> {
    fn exact_flow(&self, q: &SVector<f64, 6>, u: &Vector2<f64>, t: f64) -> Option<SVector<f64, 6>> {
        let s = KnifeEdgeState::from_vector(q);
        let (x, heading) = plane_flow(
            self.surface.unit_normal(),
            &s.x,
            &s.heading,
            u[0] * t,
            u[1] * t,
        );
        Some(KnifeEdgeState { x, heading }.to_vector())
    }
}

impl ExactFlow<6, 2> for KnifeEdge<Sphere> {
    fn exact_flow(&self, q: &SVector<f64, 6>, u: &Vector2<f64>, t: f64) -> Option<SVector<f64, 6>> {
        let s = KnifeEdgeState::from_vector(q);
        let (x, heading) = sphere_flow(&self.surface, &s.x, &s.heading, u[0] * t, u[1] * t);
        Some(KnifeEdgeState { x, heading }.to_vector())
    }
}

/// The closed form of the surface inside: the plane's and the sphere's, none elsewhere.
impl ExactFlow<6, 2> for KnifeEdge<AnySurface> {
    fn exact_flow(&self, q: &SVector<f64, 6>, u: &Vector2<f64>, t: f64) -> Option<SVector<f64, 6>> {
        match &self.surface {
            AnySurface::Plane(plane) => KnifeEdge {
                surface: plane.clone(),
            }
            .exact_flow(q, u, t),
            AnySurface::Sphere(sphere) => KnifeEdge {
                surface: sphere.clone(),
            }
            .exact_flow(q, u, t),
            _ => None,
        }
    }
}
