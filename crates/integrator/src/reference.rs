//! Shared reference problems: the same maneuvers, with their known answers where they
//! have one, used by the tests of this crate, the criterion benches and the examples, so
//! that a figure in `docs/performance.md` and a test assertion speak of the same run.

use crate::schedule::Segment;
use chaplygin_geometry::{GeometryError, Plane, Sphere, Surface, Torus};
use chaplygin_systems::{KnifeEdge, KnifeEdgeState};
use nalgebra::{SVector, Vector2, Vector3};
use std::f64::consts::{FRAC_1_SQRT_2, PI, SQRT_2};

/// A system, a start on its configuration manifold, a control schedule and, where it is
/// known in closed form, the state the schedule ends in.
#[derive(Debug, Clone)]
pub struct Reference<Sys, const N: usize, const M: usize> {
    /// A short name for reports.
    pub name: &'static str,
    /// The system.
    pub system: Sys,
    /// The start `q0` (on `Q`).
    pub start: SVector<f64, N>,
    /// The schedule.
    pub segments: Vec<Segment<M>>,
    /// The exact final state, where known.
    pub known_final: Option<SVector<f64, N>>,
}

/// The knife edge on the torus `R = 5, r = 2` (Section 3.7), starting on the outer
/// equator at `(7, 0, 0)` with heading `(0, 1, 1)/sqrt(2)`, under `V = 1, omega = 0.3` for
/// `duration`: the long-run drift and performance problem (`T = 1000` in the docs). No
/// closed form.
pub fn torus_knife_edge(duration: f64) -> Result<Reference<KnifeEdge<Torus>, 6, 2>, GeometryError> {
    let torus = Torus::new(5.0, 2.0)?;
    let x = Vector3::new(7.0, 0.0, 0.0);
    let n = torus.normal(&x);
    let v = Vector3::new(0.0, 1.0, 1.0);
    let heading = (v - n * n.dot(&v)).normalize();
    Ok(Reference {
        name: "knife edge on the torus (R 5, r 2), V 1, omega 0.3",
        system: KnifeEdge::new(torus),
        start: KnifeEdgeState { x, heading }.to_vector(),
        segments: vec![Segment::new(duration, Vector2::new(1.0, 0.3))],
        known_final: None,
    })
}

/// Example 3.4.2: the knife edge on the plane from `x0 = (2, 2, 0)`, `gamma0 = e2` to the
/// origin heading `e1`, with the controls of the corrected 3.4.1 (`omega = 3 pi / 8`,
/// printed 1.178; `V = sqrt 2`), `t_i = 2 i`.
pub fn example_3_4_2() -> Reference<KnifeEdge<Plane>, 6, 2> {
    let w = 3.0 * PI / 8.0;
    Reference {
        name: "Example 3.4.2 (knife edge, plane)",
        system: KnifeEdge::new(Plane::horizontal()),
        start: KnifeEdgeState {
            x: Vector3::new(2.0, 2.0, 0.0),
            heading: Vector3::y(),
        }
        .to_vector(),
        segments: vec![
            Segment::new(2.0, Vector2::new(0.0, w)),
            Segment::new(2.0, Vector2::new(SQRT_2, 0.0)),
            Segment::new(2.0, Vector2::new(0.0, w)),
        ],
        known_final: Some(
            KnifeEdgeState {
                x: Vector3::zeros(),
                heading: Vector3::x(),
            }
            .to_vector(),
        ),
    }
}

/// Example 3.5.3: the knife edge on the sphere of radius 2 from the pole `(0, 0, 2)`,
/// `gamma0 = e2`, to `(-sqrt 2, sqrt 2, 0)` heading `-(1, 1, 0)/sqrt 2`, with
/// `omega = pi/8`, `V = pi/2`, `omega = pi/4`, `t_i = 2 i`.
pub fn example_3_5_3() -> Result<Reference<KnifeEdge<Sphere>, 6, 2>, GeometryError> {
    Ok(Reference {
        name: "Example 3.5.3 (knife edge, sphere R 2)",
        system: KnifeEdge::new(Sphere::centered(2.0)?),
        start: KnifeEdgeState {
            x: Vector3::new(0.0, 0.0, 2.0),
            heading: Vector3::y(),
        }
        .to_vector(),
        segments: vec![
            Segment::new(2.0, Vector2::new(0.0, PI / 8.0)),
            Segment::new(2.0, Vector2::new(PI / 2.0, 0.0)),
            Segment::new(2.0, Vector2::new(0.0, PI / 4.0)),
        ],
        known_final: Some(
            KnifeEdgeState {
                x: Vector3::new(-SQRT_2, SQRT_2, 0.0),
                heading: Vector3::new(-FRAC_1_SQRT_2, -FRAC_1_SQRT_2, 0.0),
            }
            .to_vector(),
        ),
    })
}
