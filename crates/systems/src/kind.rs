//! [`SystemKind`]: which of the built-in systems, as every front end names it.

use std::fmt;

/// One of the built-in systems, by the name requests, reports and command lines use
/// (`"knife_edge"`, `"rolling_disk"`, `"rolling_sphere"`, `"knife_edge_dynamic"`,
/// `"rolling_sphere_dynamic"`, `"ball_gravity"`).
///
/// ```
/// use chaplygin_systems::SystemKind;
/// assert_eq!(SystemKind::RollingDisk.as_str(), "rolling_disk");
/// assert_eq!(SystemKind::ALL.map(SystemKind::state_dimension), [6, 8, 18, 8, 20, 15]);
/// assert_eq!(SystemKind::KnifeEdgeDynamic.extends(), Some(SystemKind::KnifeEdge));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum SystemKind {
    /// The knife edge (Chapter 3): [`KnifeEdge`](crate::KnifeEdge).
    KnifeEdge,
    /// The rolling disk with its dynamic extension (Chapter 4):
    /// [`RollingDisk`](crate::RollingDisk).
    RollingDisk,
    /// The rolling sphere (Chapter 5): [`RollingSphere`](crate::RollingSphere).
    RollingSphere,
    /// The knife edge with dynamic extension:
    /// [`KnifeEdgeDynamic`](crate::KnifeEdgeDynamic).
    KnifeEdgeDynamic,
    /// The rolling sphere with dynamic extension:
    /// [`RollingSphereDynamic`](crate::RollingSphereDynamic).
    RollingSphereDynamic,
    /// The homogeneous ball rolling under gravity: [`BallGravity`](crate::BallGravity).
    BallGravity,
}

impl SystemKind {
    /// Every kind: the dissertation's three in its order, then the dynamic models.
    pub const ALL: [Self; 6] = [
        Self::KnifeEdge,
        Self::RollingDisk,
        Self::RollingSphere,
        Self::KnifeEdgeDynamic,
        Self::RollingSphereDynamic,
        Self::BallGravity,
    ];

    /// The name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::KnifeEdge => "knife_edge",
            Self::RollingDisk => "rolling_disk",
            Self::RollingSphere => "rolling_sphere",
            Self::KnifeEdgeDynamic => "knife_edge_dynamic",
            Self::RollingSphereDynamic => "rolling_sphere_dynamic",
            Self::BallGravity => "ball_gravity",
        }
    }

    /// The dimension of the ambient state vector (`(x, gamma)`; with the two rates;
    /// `(x, R, gamma, sigma)`; `(x, gamma, V, omega)`; `(x, R, gamma, sigma, omega1,
    /// omega2)`; `(x, R, Omega)`).
    pub fn state_dimension(self) -> usize {
        match self {
            Self::KnifeEdge => 6,
            Self::RollingDisk | Self::KnifeEdgeDynamic => 8,
            Self::RollingSphere => 18,
            Self::RollingSphereDynamic => 20,
            Self::BallGravity => 15,
        }
    }

    /// The knife edge's controls (both its forms).
    pub const KNIFE_EDGE_CONTROLS: [&'static str; 2] = ["speed", "turn_rate"];
    /// The rolling disk's controls: the accelerations of its two rates.
    pub const ROLLING_DISK_CONTROLS: [&'static str; 2] = ["roll_accel", "steer_accel"];
    /// The rolling sphere's controls: the rates about the transported frame.
    pub const ROLLING_SPHERE_CONTROLS: [&'static str; 2] = ["omega1", "omega2"];
    /// The dynamic knife edge's controls: the accelerations of speed and turn rate.
    pub const KNIFE_EDGE_DYNAMIC_CONTROLS: [&'static str; 2] = ["accel", "turn_accel"];
    /// The dynamic ball's controls: the accelerations of its two rates.
    pub const ROLLING_SPHERE_DYNAMIC_CONTROLS: [&'static str; 2] = ["alpha1", "alpha2"];
    /// The ball under gravity's controls: a torque in space.
    pub const BALL_GRAVITY_CONTROLS: [&'static str; 3] = ["torque1", "torque2", "torque3"];

    /// The control names, in the order of `u`: what each system's
    /// [`control_names`](crate::ControlAffine::control_names) returns and what a request's
    /// `controls` object holds.
    pub fn control_names(self) -> &'static [&'static str] {
        match self {
            Self::KnifeEdge => &Self::KNIFE_EDGE_CONTROLS,
            Self::RollingDisk => &Self::ROLLING_DISK_CONTROLS,
            Self::RollingSphere => &Self::ROLLING_SPHERE_CONTROLS,
            Self::KnifeEdgeDynamic => &Self::KNIFE_EDGE_DYNAMIC_CONTROLS,
            Self::RollingSphereDynamic => &Self::ROLLING_SPHERE_DYNAMIC_CONTROLS,
            Self::BallGravity => &Self::BALL_GRAVITY_CONTROLS,
        }
    }

    /// The driftless system whose dynamic extension this is (`None` for the others).
    pub fn extends(self) -> Option<Self> {
        match self {
            Self::KnifeEdgeDynamic => Some(Self::KnifeEdge),
            Self::RollingSphereDynamic => Some(Self::RollingSphere),
            Self::KnifeEdge | Self::RollingDisk | Self::RollingSphere | Self::BallGravity => None,
        }
    }
}

impl fmt::Display for SystemKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dimensions are those of the systems' state vectors.
    #[test]
    fn dimensions_match_the_states() {
        use crate::{
            BallGravityState, KnifeEdgeDynamicState, KnifeEdgeState, RollingDiskState,
            RollingSphereDynamicState, RollingSphereState,
        };
        use nalgebra::{Matrix3, Vector3};
        let z = Vector3::zeros();
        let knife = KnifeEdgeState { x: z, heading: z }.to_vector().len();
        let disk = RollingDiskState {
            x: z,
            heading: z,
            roll_rate: 0.0,
            steer_rate: 0.0,
        }
        .to_vector()
        .len();
        let ball = RollingSphereState {
            x: z,
            attitude: Matrix3::identity(),
            gamma: z,
            sigma: z,
        }
        .to_vector()
        .len();
        let knife_dynamic = KnifeEdgeDynamicState {
            x: z,
            heading: z,
            speed: 0.0,
            turn_rate: 0.0,
        }
        .to_vector()
        .len();
        let ball_dynamic = RollingSphereDynamicState {
            x: z,
            attitude: Matrix3::identity(),
            gamma: z,
            sigma: z,
            omega1: 0.0,
            omega2: 0.0,
        }
        .to_vector()
        .len();
        let gravity = BallGravityState {
            x: z,
            attitude: Matrix3::identity(),
            angular_velocity: z,
        }
        .to_vector()
        .len();
        assert_eq!(
            SystemKind::ALL.map(SystemKind::state_dimension),
            [knife, disk, ball, knife_dynamic, ball_dynamic, gravity]
        );
    }

    /// The names are those the systems' `control_names` return, and there are `M` of them.
    #[test]
    fn control_names_are_the_systems() -> Result<(), crate::SystemError> {
        use crate::{
            BallGravity, ControlAffine, KnifeEdge, KnifeEdgeDynamic, KnifeEdgeSigma, RollingDisk,
            RollingSphere, RollingSphereDynamic,
        };
        use chaplygin_geometry::Plane;
        let plane = Plane::horizontal;
        let names: [&[&str]; 6] = [
            &KnifeEdge::new(plane()).control_names(),
            &RollingDisk::new(plane(), 1.0)?.control_names(),
            &RollingSphere::new(plane(), 1.0)?.control_names(),
            &KnifeEdgeDynamic::new(plane()).control_names(),
            &RollingSphereDynamic::new(plane(), 1.0)?.control_names(),
            &BallGravity::new(plane(), 1.0, 1.0, nalgebra::Vector3::new(0.0, 0.0, -9.81))?
                .control_names(),
        ];
        assert_eq!(SystemKind::ALL.map(SystemKind::control_names), names);
        assert_eq!(
            KnifeEdgeSigma::new(plane()).control_names(),
            SystemKind::KNIFE_EDGE_CONTROLS
        );
        Ok(())
    }
}
