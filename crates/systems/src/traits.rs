//! The two small traits every system implements: its equations as a control-affine
//! system, and its configuration manifold `Q`.

use crate::error::{Constraint, SystemError};
use chaplygin_geometry::Real;
use nalgebra::SVector;

/// The drift and control vector fields of `qdot = f(q) + sum_i g_i(q) u_i` (Eq. (2.1))
/// at one state, in ambient coordinates `q in R^N`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fields<S: Real, const N: usize, const M: usize> {
    /// The drift `f(q)` (zero for a driftless system).
    pub drift: SVector<S, N>,
    /// The control fields `g_1(q), ..., g_M(q)`.
    pub controls: [SVector<S, N>; M],
}

/// A control-affine system on an ambient `R^N` with `M` controls, written once over
/// any [`Real`].
///
/// The same [`fields`](ControlAffine::fields) is evaluated at `f64` by the integrator,
/// at jets for exact Jacobians, and at symbolic expressions for Lie brackets; there is no
/// second copy of any equation.
pub trait ControlAffine<const N: usize, const M: usize> {
    /// Whether the system has a drift (the rolling disk) or not (knife edge, sphere).
    fn has_drift(&self) -> bool;

    /// The control names, in the order of `u` (`["speed", "turn_rate"]`, ...).
    fn control_names(&self) -> [&'static str; M];

    /// The names of the `N` ambient state coordinates (`"x1"`, `"heading2"`, `"R12"`...):
    /// where a request's JSON names the number, its field name (`heading2` is
    /// `heading[1]`, `roll_rate`), so that `--at`, the columns of `simulate --csv` and
    /// the errors of the integrator use one vocabulary.
    fn state_names(&self) -> [&'static str; N];

    /// The drift and control fields at `q`.
    fn fields<S: Real>(&self, q: &SVector<S, N>) -> Fields<S, N, M>;

    /// `qdot = f(q) + sum_i g_i(q) u_i`.
    fn velocity(&self, q: &SVector<f64, N>, u: &SVector<f64, M>) -> SVector<f64, N> {
        let fields = self.fields(q);
        fields
            .controls
            .iter()
            .zip(u.iter())
            .fold(fields.drift, |acc, (g, ui)| acc + g * *ui)
    }
}

/// The constraint residuals of a state, each `None` where the system has no such part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Residuals {
    /// `|phi(x)|`, in the units of `phi` (reported, not checked: its size depends on how
    /// `phi` is written and grows with the square of the scale for a sphere).
    pub surface: f64,
    /// The relative distance of the contact point to `M`,
    /// `|phi| / (|grad phi| max(|x|, L))` with `L` the surface's
    /// [`length_scale`](chaplygin_geometry::Surface::length_scale)
    /// ([`relative_distance`](chaplygin_geometry::surface::relative_distance)): what
    /// [`check`](Residuals::check) compares, scale-free like the other residuals.
    pub surface_distance: f64,
    /// `max ||v| - 1|` over the heading or frame vectors.
    pub unit: Option<f64>,
    /// `max |n(x) . v|` over the heading or frame vectors.
    pub tangent: Option<f64>,
    /// `max(|gamma . sigma|, |gamma x sigma - n|)` for a tangent frame: orthogonal and
    /// right-handed.
    pub frame: Option<f64>,
    /// `||R^T R - I||_F` for an attitude.
    pub rotation: Option<f64>,
}

impl Residuals {
    /// The largest of the checked (scale-free) residuals: `surface_distance` and the rest.
    pub fn max(&self) -> f64 {
        [self.unit, self.tangent, self.frame, self.rotation]
            .into_iter()
            .flatten()
            .fold(self.surface_distance, f64::max)
    }

    /// `Ok` when every residual is at most `tolerance`, else the first one over it.
    pub fn check(&self, tolerance: f64) -> Result<(), SystemError> {
        let parts = [
            (Some(self.surface_distance), Constraint::OnSurface, "x"),
            (self.unit, Constraint::UnitVector, "heading"),
            (self.tangent, Constraint::Tangent, "heading"),
            (self.frame, Constraint::FrameOrthogonal, "frame"),
            (self.rotation, Constraint::Rotation, "attitude"),
        ];
        for (value, constraint, part) in parts {
            if let Some(residual) = value {
                let within = residual <= tolerance; // false for NaN
                if !within {
                    let constraint = if residual.is_nan() {
                        Constraint::Finite
                    } else {
                        constraint
                    };
                    return Err(SystemError::OffManifold {
                        constraint,
                        part,
                        residual,
                        tolerance,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The configuration manifold `Q` of a system, embedded in its ambient `R^N`.
pub trait ConfigurationManifold<const N: usize> {
    /// `dim Q` (3 for the knife edge, 5 for the rolling disk, ...).
    fn dimension(&self) -> usize;

    /// The constraint residuals of `q`.
    fn residuals(&self, q: &SVector<f64, N>) -> Residuals;

    /// The constraints `c(q) = 0` that cut `Q` out of `R^N`, written over any scalar (so
    /// that their Jacobian, whose kernel is `T_q Q`, can be taken exactly).
    fn constraints<S: Real>(&self, q: &SVector<S, N>) -> Vec<S>;

    /// The nearest point of `Q` (in the sense documented by each system): the contact
    /// point by Newton onto `M`, heading and frame vectors by projection onto `T_x M`
    /// and normalisation, the attitude by polar decomposition.
    fn project(&self, q: &SVector<f64, N>) -> Result<SVector<f64, N>, SystemError>;

    /// `Ok` when `q` lies on `Q` to `tolerance`, else which constraint fails and by how much.
    fn check(&self, q: &SVector<f64, N>, tolerance: f64) -> Result<(), SystemError> {
        if q.iter().any(|c| !c.is_finite()) {
            return Err(SystemError::OffManifold {
                constraint: Constraint::Finite,
                part: "state",
                residual: f64::NAN,
                tolerance,
            });
        }
        self.residuals(q).check(tolerance)
    }
}

/// The closed-form flow of a system under constant controls, where one exists (the
/// plane and the sphere: the flows are rotations). `None` where there is no closed form.
pub trait ExactFlow<const N: usize, const M: usize> {
    /// The state reached from `q` after time `t` under constant controls `u`.
    fn exact_flow(
        &self,
        q: &SVector<f64, N>,
        u: &SVector<f64, M>,
        t: f64,
    ) -> Option<SVector<f64, N>>;
}

/// Whether every system's [`ExactFlow`] on `surface` has closed forms: on the plane and
/// the sphere (their impls on [`AnySurface`](chaplygin_geometry::AnySurface) return `None`
/// on every other surface).
pub fn has_exact_flow(surface: &chaplygin_geometry::AnySurface) -> bool {
    use chaplygin_geometry::AnySurface;
    matches!(surface, AnySurface::Plane(_) | AnySurface::Sphere(_))
}
