//! Shared inputs for the criterion benches in `benches/benches/`: the same states and
//! angles every bench uses, so figures from one run compare like with like.

use chaplygin_geometry::Torus;
use chaplygin_systems::{
    BallGravity, KnifeEdge, KnifeEdgeDynamic, KnifeEdgeDynamicState, KnifeEdgeState, RollingDisk,
    RollingDiskState, RollingSphere, RollingSphereDynamic, RollingSphereDynamicState,
    RollingSphereState,
};
use nalgebra::{Matrix3, SVector, Vector3};

/// Rotation vectors at the angles where SO(3) maps change branch: tiny, small,
/// moderate and near `pi`.
pub fn angles() -> [(&'static str, Vector3<f64>); 4] {
    let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
    [
        ("1e-8", axis * 1e-8),
        ("0.1", axis * 0.1),
        ("1.0", axis * 1.0),
        ("pi-1e-6", axis * (std::f64::consts::PI - 1e-6)),
    ]
}

/// The systems on the torus `R = 5, r = 2` with a state on `Q` each.
pub struct TorusStates {
    /// The knife edge.
    pub knife: KnifeEdge<Torus>,
    /// A knife-edge state on the outer equator, heading along it.
    pub knife_q: SVector<f64, 6>,
    /// The rolling disk, radius 0.2.
    pub disk: RollingDisk<Torus>,
    /// A moving disk state.
    pub disk_q: SVector<f64, 8>,
    /// The rolling sphere, radius 0.5.
    pub ball: RollingSphere<Torus>,
    /// A ball state.
    pub ball_q: SVector<f64, 18>,
    /// The knife edge with dynamic extension.
    pub knife_dynamic: KnifeEdgeDynamic<Torus>,
    /// The knife-edge state, moving at `V = 1, omega = 0.3`.
    pub knife_dynamic_q: SVector<f64, 8>,
    /// The rolling sphere (radius 0.5) with dynamic extension.
    pub ball_dynamic: RollingSphereDynamic<Torus>,
    /// The ball state, rolling at `(omega1, omega2) = (1, 0.3)`.
    pub ball_dynamic_q: SVector<f64, 20>,
    /// The ball (radius 0.5, mass 1) under the default gravity.
    pub ball_gravity: BallGravity<Torus>,
    /// The ball state at the contact velocity `(0, 1, 0)`, spin 0.2.
    pub ball_gravity_q: SVector<f64, 15>,
}

/// The reference states of [`TorusStates`].
pub fn torus_states() -> TorusStates {
    let torus = Torus::new(5.0, 2.0).unwrap_or_else(|e| unreachable!("valid torus: {e}"));
    let x = Vector3::new(7.0, 0.0, 0.0);
    let heading = Vector3::y();
    let disk = RollingDisk::new(torus.clone(), 0.2).unwrap_or_else(|e| unreachable!("{e}"));
    let ball = RollingSphere::new(torus.clone(), 0.5).unwrap_or_else(|e| unreachable!("{e}"));
    let ball_state = RollingSphereState {
        x,
        attitude: Matrix3::identity(),
        gamma: heading,
        sigma: Vector3::z(),
    };
    let ball_dynamic =
        RollingSphereDynamic::new(torus.clone(), 0.5).unwrap_or_else(|e| unreachable!("{e}"));
    let ball_gravity = BallGravity::new(
        torus.clone(),
        0.5,
        1.0,
        Vector3::from(chaplygin_systems::ball_gravity::DEFAULT_GRAVITY),
    )
    .unwrap_or_else(|e| unreachable!("{e}"));
    let ball_gravity_q = ball_gravity
        .state(x, Matrix3::identity(), &heading, 0.2)
        .to_vector();
    TorusStates {
        knife_dynamic: KnifeEdgeDynamic::new(torus.clone()),
        knife_dynamic_q: KnifeEdgeDynamicState {
            x,
            heading,
            speed: 1.0,
            turn_rate: 0.3,
        }
        .to_vector(),
        ball_dynamic,
        ball_dynamic_q: RollingSphereDynamicState {
            x,
            attitude: ball_state.attitude,
            gamma: ball_state.gamma,
            sigma: ball_state.sigma,
            omega1: 1.0,
            omega2: 0.3,
        }
        .to_vector(),
        ball_gravity,
        ball_gravity_q,
        knife: KnifeEdge::new(torus),
        knife_q: KnifeEdgeState { x, heading }.to_vector(),
        disk,
        disk_q: RollingDiskState {
            x,
            heading,
            roll_rate: 1.0,
            steer_rate: 0.3,
        }
        .to_vector(),
        ball,
        ball_q: ball_state.to_vector(),
    }
}
