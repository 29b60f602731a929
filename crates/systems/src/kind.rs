//! [`SystemKind`]: which of the built-in systems, as every front end names it.

use std::fmt;

/// One of the built-in systems, by the name requests, reports and command lines use
/// (`"knife_edge"`, `"rolling_disk"`, `"rolling_sphere"`).
///
/// ```
/// use chaplygin_systems::SystemKind;
/// assert_eq!(SystemKind::RollingDisk.as_str(), "rolling_disk");
/// assert_eq!(SystemKind::ALL.map(SystemKind::state_dimension), [6, 8, 18]);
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
}

impl SystemKind {
    /// Every kind, in the order of the dissertation.
    pub const ALL: [Self; 3] = [Self::KnifeEdge, Self::RollingDisk, Self::RollingSphere];

    /// The name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::KnifeEdge => "knife_edge",
            Self::RollingDisk => "rolling_disk",
            Self::RollingSphere => "rolling_sphere",
        }
    }

    /// The dimension of the ambient state vector (`(x, gamma)`; with the two rates;
    /// `(x, R, gamma, sigma)`).
    pub fn state_dimension(self) -> usize {
        match self {
            Self::KnifeEdge => 6,
            Self::RollingDisk => 8,
            Self::RollingSphere => 18,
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
        use crate::{KnifeEdgeState, RollingDiskState, RollingSphereState};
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
        assert_eq!(
            SystemKind::ALL.map(SystemKind::state_dimension),
            [knife, disk, ball]
        );
    }
}
