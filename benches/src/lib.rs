//! Shared inputs for the criterion benches in `benches/benches/`: the same states and
//! angles every bench uses, so figures from one run compare like with like.

use chaplygin_geometry::Torus;
use chaplygin_systems::{
    KnifeEdge, KnifeEdgeState, RollingDisk, RollingDiskState, RollingSphere, RollingSphereState,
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

/// The three systems on the torus `R = 5, r = 2` with a state on `Q` each.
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
}

/// The reference states of [`TorusStates`].
pub fn torus_states() -> TorusStates {
    let torus = Torus::new(5.0, 2.0).unwrap_or_else(|e| unreachable!("valid torus: {e}"));
    let x = Vector3::new(7.0, 0.0, 0.0);
    let heading = Vector3::y();
    let disk = RollingDisk::new(torus.clone(), 0.2).unwrap_or_else(|e| unreachable!("{e}"));
    let ball = RollingSphere::new(torus.clone(), 0.5).unwrap_or_else(|e| unreachable!("{e}"));
    TorusStates {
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
        ball_q: RollingSphereState {
            x,
            attitude: Matrix3::identity(),
            gamma: heading,
            sigma: Vector3::z(),
        }
        .to_vector(),
    }
}
