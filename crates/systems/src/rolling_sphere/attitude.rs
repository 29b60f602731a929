//! The rolling sphere on `M x SO(3)`: the contact point and the attitude without the
//! transported frame, for what needs the ball's `Q` of dimension 5 (the controllability
//! audit of `chaplygin-lie`: with the frame, `Q` has a sixth dimension, the frame's angle
//! in `T_x M`, that the rank would have to reach too).

use super::{ATTITUDE, GAMMA, RollingSphere, SIGMA, X};
use crate::error::SystemError;
use crate::parts::{mat3, nearest_rotation, project_contact, put3, put9, rotation_residual, vec3};
use crate::traits::{ConfigurationManifold, ControlAffine, Fields, Residuals};
use chaplygin_geometry::surface::relative_distance;
use chaplygin_geometry::{Real, Surface};
use nalgebra::{Matrix3, SVector, Vector3};

/// A state of [`RollingSphereAttitude`]: contact point and attitude, laid out as the first
/// 12 coordinates of a [`RollingSphereState`](super::RollingSphereState).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingSphereAttitudeState {
    /// The contact point `x`.
    pub x: Vector3<f64>,
    /// The attitude `R` (columns: the body axes in the inertial frame).
    pub attitude: Matrix3<f64>,
}

impl RollingSphereAttitudeState {
    /// Packs the state into `q in R^12`: `x` (0..3), `R` column-major (3..12).
    pub fn to_vector(&self) -> SVector<f64, 12> {
        let mut q = SVector::zeros();
        put3(&mut q, X, &self.x);
        put9(&mut q, ATTITUDE, &self.attitude);
        q
    }

    /// Unpacks `q`.
    pub fn from_vector(q: &SVector<f64, 12>) -> Self {
        Self {
            x: vec3(q, X),
            attitude: mat3(q, ATTITUDE),
        }
    }
}

/// The rolling sphere on `M x SO(3)` (state `x, R` in `R^12`, `dim Q = 5`), with three
/// globally defined spanning fields instead of the transported frame of
/// [`RollingSphere`]: `h_k` = rolling about the tangent axis `chi_k = (I - n n^T) e_k`
/// (`k = 1, 2, 3`), which span the two-dimensional rolling distribution at every point.
///
/// Each `h_k` is [`RollingSphere`]'s first field (5.1)-(5.4) evaluated with the frame
/// `(gamma, sigma) = (chi_k, n x chi_k)` (rolling about `chi_k` at unit reduced rate),
/// its `(x, R)` part: the kinematics exist once.
#[derive(Debug, Clone, PartialEq)]
pub struct RollingSphereAttitude<M> {
    framed: RollingSphere<M>,
}

impl<M: Surface> RollingSphereAttitude<M> {
    /// The ball of `radius` (finite, > 0) on `surface`.
    pub fn new(surface: M, radius: f64) -> Result<Self, SystemError> {
        Ok(Self {
            framed: RollingSphere::new(surface, radius)?,
        })
    }

    /// The surface.
    pub fn surface(&self) -> &M {
        self.framed.surface()
    }

    /// The ball radius `r_s`.
    pub fn radius(&self) -> f64 {
        self.framed.radius()
    }

    /// The framed ball whose fields these are (its kinematics, `Omega` included).
    pub fn rolling(&self) -> &RollingSphere<M> {
        &self.framed
    }

    /// The framed ball's state with `(x, R)` from `q` and the frame `(gamma, sigma)`.
    fn with_frame<S: Real>(
        q: &SVector<S, 12>,
        gamma: &Vector3<S>,
        sigma: &Vector3<S>,
    ) -> SVector<S, 18> {
        let mut full = SVector::<S, 18>::zeros();
        full.fixed_rows_mut::<12>(X).copy_from(q);
        put3(&mut full, GAMMA, gamma);
        put3(&mut full, SIGMA, sigma);
        full
    }
}

impl<M: Surface> ControlAffine<12, 3> for RollingSphereAttitude<M> {
    fn has_drift(&self) -> bool {
        false
    }
    fn control_names(&self) -> [&'static str; 3] {
        ["chi1", "chi2", "chi3"]
    }
    fn state_names(&self) -> [&'static str; 12] {
        // The framed ball's first 12: `x` and `R` column-major.
        let mut names = [""; 12];
        for (name, framed) in names.iter_mut().zip(self.framed.state_names()) {
            *name = framed;
        }
        names
    }
    fn fields<S: Real>(&self, q: &SVector<S, 12>) -> Fields<S, 12, 3> {
        let x = vec3(q, X);
        let n = self.framed.surface().normal(&x);
        let controls = std::array::from_fn(|k| {
            let e = Vector3::from_fn(|i, _| if i == k { S::one() } else { S::zero() });
            let chi = &e - &n * n.dot(&e);
            let sigma = n.cross(&chi);
            let [g, _] = self
                .framed
                .fields(&Self::with_frame(q, &chi, &sigma))
                .controls;
            g.fixed_rows::<12>(X).into_owned()
        });
        Fields {
            drift: SVector::zeros(),
            controls,
        }
    }
}

impl<M: Surface> ConfigurationManifold<12> for RollingSphereAttitude<M> {
    /// `dim Q = 5`: `M` (2) and `SO(3)` (3).
    fn dimension(&self) -> usize {
        5
    }
    /// The contact point's distance to `M` and `||R^T R - I||`, as for [`RollingSphere`].
    fn residuals(&self, q: &SVector<f64, 12>) -> Residuals {
        let s = RollingSphereAttitudeState::from_vector(q);
        let surface = self.framed.surface();
        Residuals {
            surface: surface.phi(&s.x).abs(),
            surface_distance: relative_distance(surface, &s.x),
            rotation: Some(rotation_residual(&s.attitude)),
            ..Residuals::default()
        }
    }
    /// `phi(x)` and the upper triangle of `R^T R - I`: the first seven constraints of
    /// [`RollingSphere`]'s.
    fn constraints<S: Real>(&self, q: &SVector<S, 12>) -> Vec<S> {
        let z = Vector3::zeros();
        let mut c = self.framed.constraints(&Self::with_frame(q, &z, &z));
        c.truncate(7);
        c
    }
    /// `x` onto `M` (Newton along `grad phi`) and `R` to the nearest rotation, as
    /// [`RollingSphere::project`](ConfigurationManifold::project) does; no frame is
    /// involved, so every state whose `x` projects onto `M` and whose `R` has a polar
    /// factor projects.
    fn project(&self, q: &SVector<f64, 12>) -> Result<SVector<f64, 12>, SystemError> {
        let s = RollingSphereAttitudeState::from_vector(q);
        Ok(RollingSphereAttitudeState {
            x: project_contact(self.framed.surface(), &s.x)?,
            attitude: nearest_rotation(&s.attitude)?,
        }
        .to_vector())
    }
}
