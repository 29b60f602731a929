//! The dissertation's eight worked examples as data: surface, radius, start, goal and
//! timing exactly as printed (with the projection the printed inputs need). One source for
//! the tests, `cargo xtask reproduce` and the criterion benches.

use crate::plan::PlanOptions;
use crate::rolling_sphere::ball_state;
use crate::timing::Timing;
use chaplygin_geometry::{AnySurface, GeometryError, Hyperboloid, Plane, Sphere, Torus};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, RollingSphereState};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};

/// A worked example: what to plan, between which states, with which timing.
#[derive(Debug, Clone, PartialEq)]
pub struct Example<S> {
    /// The example's number in the thesis (`"3.4.2"`).
    pub number: &'static str,
    /// The surface.
    pub surface: AnySurface,
    /// The disk or ball radius (`None` for the knife edge).
    pub radius: Option<f64>,
    /// The start state, as printed.
    pub start: S,
    /// The goal state, as printed.
    pub goal: S,
    /// The switching times.
    pub timing: Timing,
    /// Planner options (projection where the printed inputs are off `Q`).
    pub options: PlanOptions,
}

fn knife(x: [f64; 3], heading: [f64; 3]) -> KnifeEdgeState {
    KnifeEdgeState {
        x: Vector3::from(x),
        heading: Vector3::from(heading),
    }
}

fn disk(x: [f64; 3], heading: [f64; 3]) -> RollingDiskState {
    RollingDiskState {
        x: Vector3::from(x),
        heading: Vector3::from(heading),
        roll_rate: 0.0,
        steer_rate: 0.0,
    }
}

fn seven_steps() -> Timing {
    Timing::SwitchTimes((1..=7).map(|i| 2.0 * f64::from(i)).collect())
}

fn projected() -> PlanOptions {
    PlanOptions {
        project_onto_manifold: true,
        ..PlanOptions::default()
    }
}

/// Examples 3.4.2 (plane), 3.5.3 (sphere R = 2), 3.6.2 (hyperboloid (3.17); its printed
/// `x0 = (2.828, 3, 4)` is off the surface, so it is projected) and 3.7.2 (torus R = 5,
/// r = 2; the printed heading `(0.7071, -0.7071, 0)` is unit only to 1e-5, projected).
pub fn knife_edge() -> Result<[Example<KnifeEdgeState>; 4], GeometryError> {
    let h = FRAC_1_SQRT_2;
    #[allow(clippy::approx_constant)] // the printed digits, on purpose
    let printed_heading = [0.7071, -0.7071, 0.0];
    Ok([
        Example {
            number: "3.4.2",
            surface: AnySurface::Plane(Plane::horizontal()),
            radius: None,
            start: knife([2.0, 2.0, 0.0], [0.0, 1.0, 0.0]),
            goal: knife([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            timing: Timing::SwitchTimes(vec![2.0, 4.0, 6.0]),
            options: PlanOptions::default(),
        },
        Example {
            number: "3.5.3",
            surface: AnySurface::Sphere(Sphere::centered(2.0)?),
            radius: None,
            start: knife([0.0, 0.0, 2.0], [0.0, 1.0, 0.0]),
            goal: knife([-SQRT_2, SQRT_2, 0.0], [-h, -h, 0.0]),
            timing: Timing::StepDuration(2.0),
            options: PlanOptions::default(),
        },
        Example {
            number: "3.6.2",
            surface: AnySurface::Hyperboloid(Hyperboloid::unit()),
            radius: None,
            start: knife([2.828, 3.0, 4.0], [0.0, 0.8, 0.6]),
            goal: knife([2.828, -3.0, -4.0], [0.0, 0.8, 0.6]),
            timing: seven_steps(),
            options: projected(),
        },
        Example {
            number: "3.7.2",
            surface: AnySurface::Torus(Torus::new(5.0, 2.0)?),
            radius: None,
            start: knife([-3.0, 4.0, 2.0], printed_heading),
            goal: knife([5.0, 0.0, 2.0], printed_heading),
            timing: seven_steps(),
            options: projected(),
        },
    ])
}

/// Examples 4.4.3 (plane) and 4.5.3 (sphere R = 2), disk radius 0.2, `T = 2`, rest to rest.
pub fn rolling_disk() -> Result<[Example<RollingDiskState>; 2], GeometryError> {
    let h = FRAC_1_SQRT_2;
    Ok([
        Example {
            number: "4.4.3",
            surface: AnySurface::Plane(Plane::horizontal()),
            radius: Some(0.2),
            start: disk([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            goal: disk([5.0, 10.0, 0.0], [1.0, 0.0, 0.0]),
            timing: Timing::StepDuration(2.0),
            options: PlanOptions::default(),
        },
        Example {
            number: "4.5.3",
            surface: AnySurface::Sphere(Sphere::centered(2.0)?),
            radius: Some(0.2),
            start: disk([0.0, 0.0, 2.0], [1.0, 0.0, 0.0]),
            goal: disk([SQRT_2, -SQRT_2, 0.0], [h, h, 0.0]),
            timing: Timing::StepDuration(2.0),
            options: PlanOptions::default(),
        },
    ])
}

/// Examples 5.3.2 (plane) and 5.4.2 (stationary sphere R_s = 10), ball radius 2, `T = 2`;
/// the start's transported frame is the systems' default frame.
pub fn rolling_sphere() -> Result<[Example<RollingSphereState>; 2], GeometryError> {
    let h = FRAC_1_SQRT_2;
    let plane = Plane::horizontal();
    let sphere = Sphere::centered(10.0)?;
    let xf = 10.0 / 3f64.sqrt();
    Ok([
        Example {
            number: "5.3.2",
            radius: Some(2.0),
            start: ball_state(
                &plane,
                Vector3::zeros(),
                Matrix3::new(0.0, h, h, 0.0, h, -h, -1.0, 0.0, 0.0),
            ),
            goal: ball_state(
                &plane,
                Vector3::new(5.0, 8.0, 0.0),
                Matrix3::new(-h, 0.0, h, -h, 0.0, -h, 0.0, -1.0, 0.0),
            ),
            surface: AnySurface::Plane(plane),
            timing: Timing::StepDuration(2.0),
            options: PlanOptions::default(),
        },
        Example {
            number: "5.4.2",
            radius: Some(2.0),
            start: ball_state(
                &sphere,
                Vector3::new(10.0, 0.0, 0.0),
                Matrix3::new(h, h, 0.0, -h, h, 0.0, 0.0, 0.0, 1.0),
            ),
            goal: ball_state(&sphere, Vector3::new(xf, xf, xf), Matrix3::identity()),
            surface: AnySurface::Sphere(sphere),
            timing: Timing::StepDuration(2.0),
            options: PlanOptions::default(),
        },
    ])
}
