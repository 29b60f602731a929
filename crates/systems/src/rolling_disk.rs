//! The rolling disk (Chapter 4): the knife-edge kinematics with speed `r omega_r` and a
//! dynamic extension (4.4)-(4.7), a system with drift whose controls are the rolling and
//! steering accelerations `u1`, `u2`.

use crate::SystemKind;
use crate::error::SystemError;
use crate::knife_edge::{
    heading_constraints, heading_residuals, plane_flow, project_heading, sphere_flow,
};
use crate::parts::{positive_radius, put3, vec3};
use crate::traits::{ConfigurationManifold, ControlAffine, ExactFlow, Fields, Residuals};
use chaplygin_geometry::{AnySurface, Plane, Real, Sphere, Surface};
use nalgebra::{SVector, Vector2, Vector3};

/// A rolling-disk state `z = (x, gamma, omega_r, omega_s)` (Section 4.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingDiskState {
    /// The contact point `x`.
    pub x: Vector3<f64>,
    /// The heading `gamma`.
    pub heading: Vector3<f64>,
    /// The rolling rate `omega_r` about the disk axis `sigma`.
    pub roll_rate: f64,
    /// The steering rate `omega_s` about the normal.
    pub steer_rate: f64,
}

impl RollingDiskState {
    /// Packs the state into `z in R^8`.
    pub fn to_vector(&self) -> SVector<f64, 8> {
        let mut q = SVector::<f64, 8>::zeros();
        put3(&mut q, 0, &self.x);
        put3(&mut q, 3, &self.heading);
        q.fixed_rows_mut::<2>(6)
            .copy_from(&Vector2::new(self.roll_rate, self.steer_rate));
        q
    }

    /// Unpacks `z`.
    pub fn from_vector(q: &SVector<f64, 8>) -> Self {
        Self {
            x: vec3(q, 0),
            heading: vec3(q, 3),
            roll_rate: q[6],
            steer_rate: q[7],
        }
    }
}

/// The rolling disk of radius `r` on a surface `M`, (4.4)-(4.7):
/// `xdot = r omega_r gamma`, `gammadot = omega_s S(n) gamma - r omega_r (gamma^T N gamma) n`,
/// `omega_r' = u1`, `omega_s' = u2`.
#[derive(Debug, Clone, PartialEq)]
pub struct RollingDisk<M> {
    surface: M,
    radius: f64,
}

impl<M: Surface> RollingDisk<M> {
    /// The disk of `radius` (finite, > 0) on `surface`.
    pub fn new(surface: M, radius: f64) -> Result<Self, SystemError> {
        Ok(Self {
            surface,
            radius: positive_radius("disk_radius", radius)?,
        })
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        &self.surface
    }

    /// The disk radius `r`.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl<M: Surface> ControlAffine<8, 2> for RollingDisk<M> {
    fn has_drift(&self) -> bool {
        true
    }
    fn control_names(&self) -> [&'static str; 2] {
        SystemKind::ROLLING_DISK_CONTROLS
    }
    fn state_names(&self) -> [&'static str; 8] {
        [
            "x1",
            "x2",
            "x3",
            "heading1",
            "heading2",
            "heading3",
            "roll_rate",
            "steer_rate",
        ]
    }
    /// `f = (r omega_r gamma, omega_s S(n) gamma - r omega_r (gamma^T N gamma) n, 0, 0)`,
    /// `g1 = e7`, `g2 = e8` (4.8).
    fn fields<S: Real>(&self, q: &SVector<S, 8>) -> Fields<S, 8, 2> {
        let (x, gamma) = (vec3(q, 0), vec3(q, 3));
        let (roll, steer) = (q[6].clone(), q[7].clone());
        let (n, big_n) = self.surface.normal_and_jacobian(&x);
        let speed = S::from_f64(self.radius) * roll;
        let curvature = gamma.dot(&(&big_n * &gamma));
        let mut drift = SVector::zeros();
        put3(&mut drift, 0, &(&gamma * speed.clone()));
        put3(
            &mut drift,
            3,
            &(n.cross(&gamma) * steer - &n * (speed * curvature)),
        );
        let unit = |k: usize| SVector::from_fn(|i, _| if i == k { S::one() } else { S::zero() });
        let (g1, g2) = (unit(6), unit(7));
        Fields {
            drift,
            controls: [g1, g2],
        }
    }
}

impl<M: Surface> ConfigurationManifold<8> for RollingDisk<M> {
    fn dimension(&self) -> usize {
        5
    }
    fn residuals(&self, q: &SVector<f64, 8>) -> Residuals {
        heading_residuals(&self.surface, &vec3(q, 0), &vec3(q, 3))
    }
    fn constraints<S: Real>(&self, q: &SVector<S, 8>) -> Vec<S> {
        heading_constraints(&self.surface, &vec3(q, 0), &vec3(q, 3))
    }
    fn project(&self, q: &SVector<f64, 8>) -> Result<SVector<f64, 8>, SystemError> {
        let s = RollingDiskState::from_vector(q);
        let (x, heading) = project_heading(&self.surface, &s.x, &s.heading)?;
        Ok(RollingDiskState { x, heading, ..s }.to_vector())
    }
}

/// Distance rolled and angle steered over `t` from rates `(w_r, w_s)` under constant
/// accelerations `u`, when at most one of the two rates is non-zero during the segment
/// (or both are constant): then the motion is a turn on the spot or a geodesic roll (or,
/// both constant, the knife-edge motion), which have closed forms.
fn disk_segment(r: f64, s: &RollingDiskState, u: &Vector2<f64>, t: f64) -> Option<(f64, f64)> {
    let rolls = s.roll_rate != 0.0 || u[0] != 0.0;
    let steers = s.steer_rate != 0.0 || u[1] != 0.0;
    let constant = u[0] == 0.0 && u[1] == 0.0;
    if rolls && steers && !constant {
        return None;
    }
    let distance = r * (s.roll_rate * t + 0.5 * u[0] * t * t);
    let angle = s.steer_rate * t + 0.5 * u[1] * t * t;
    Some((distance, angle))
}

fn advance(
    s: &RollingDiskState,
    u: &Vector2<f64>,
    t: f64,
    x: Vector3<f64>,
    heading: Vector3<f64>,
) -> SVector<f64, 8> {
    RollingDiskState {
        x,
        heading,
        roll_rate: s.roll_rate + u[0] * t,
        steer_rate: s.steer_rate + u[1] * t,
    }
    .to_vector()
}

impl ExactFlow<8, 2> for RollingDisk<Plane> {
    fn exact_flow(&self, q: &SVector<f64, 8>, u: &Vector2<f64>, t: f64) -> Option<SVector<f64, 8>> {
        let s = RollingDiskState::from_vector(q);
        let (distance, angle) = disk_segment(self.radius, &s, u, t)?;
        let (x, heading) = plane_flow(
            self.surface.unit_normal(),
            &s.x,
            &s.heading,
            distance,
            angle,
        );
        Some(advance(&s, u, t, x, heading))
    }
}

impl ExactFlow<8, 2> for RollingDisk<Sphere> {
    fn exact_flow(&self, q: &SVector<f64, 8>, u: &Vector2<f64>, t: f64) -> Option<SVector<f64, 8>> {
        let s = RollingDiskState::from_vector(q);
        let (distance, angle) = disk_segment(self.radius, &s, u, t)?;
        let (x, heading) = sphere_flow(&self.surface, &s.x, &s.heading, distance, angle);
        Some(advance(&s, u, t, x, heading))
    }
}

/// The closed form of the surface inside: the plane's and the sphere's, none elsewhere.
impl ExactFlow<8, 2> for RollingDisk<AnySurface> {
    fn exact_flow(&self, q: &SVector<f64, 8>, u: &Vector2<f64>, t: f64) -> Option<SVector<f64, 8>> {
        match &self.surface {
            AnySurface::Plane(plane) => RollingDisk {
                surface: plane.clone(),
                radius: self.radius,
            }
            .exact_flow(q, u, t),
            AnySurface::Sphere(sphere) => RollingDisk {
                surface: sphere.clone(),
                radius: self.radius,
            }
            .exact_flow(q, u, t),
            _ => None,
        }
    }
}
