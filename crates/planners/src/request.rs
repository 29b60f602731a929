//! Plain structs mirroring the request and response JSON of `chaplygin plan` (issue 4),
//! so that the CLI only (de)serialises: [`plan`] does the rest. Serde-free.

use crate::error::PlanError;
use crate::plan::{Flag, Plan, PlanInfo, PlanOptions, PlanSegment, RulingFamily, TerminalError};
use crate::timing::Timing;
use crate::{plan_knife_edge, plan_rolling_disk, plan_rolling_sphere};
use chaplygin_geometry::{AnySurface, Surface};
use chaplygin_systems::{KnifeEdgeState, RollingDiskState, RollingSphereState, default_frame};
use nalgebra::{Matrix3, Vector3};

/// `"system"` with its radius (`"disk_radius"`, `"ball_radius"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SystemSpec {
    /// `"knife_edge"`.
    KnifeEdge,
    /// `"rolling_disk"` with `"disk_radius"`.
    RollingDisk {
        /// `r`.
        disk_radius: f64,
    },
    /// `"rolling_sphere"` with `"ball_radius"`.
    RollingSphere {
        /// `r_s`.
        ball_radius: f64,
    },
}

/// A state, in the formats of `chaplygin simulate` (docs/simulate.md), as plain arrays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StateSpec {
    /// Knife edge `(x, gamma)`.
    KnifeEdge {
        /// `x`.
        x: [f64; 3],
        /// `gamma`.
        heading: [f64; 3],
    },
    /// Rolling disk `(x, gamma, omega_r, omega_s)`.
    RollingDisk {
        /// `x`.
        x: [f64; 3],
        /// `gamma`.
        heading: [f64; 3],
        /// `omega_r`.
        roll_rate: f64,
        /// `omega_s`.
        steer_rate: f64,
    },
    /// Rolling sphere `(x, R)` and optionally the transported frame.
    RollingSphere {
        /// `x`.
        x: [f64; 3],
        /// `R`, row by row.
        attitude: [[f64; 3]; 3],
        /// `(gamma, sigma)`; `None`: the systems' `default_frame` at `x`.
        frame: Option<([f64; 3], [f64; 3])>,
    },
}

/// The request of `chaplygin plan`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The system and its radius.
    pub system: SystemSpec,
    /// The surface.
    pub surface: AnySurface,
    /// The start state.
    pub start: StateSpec,
    /// `"goal"`.
    pub goal: StateSpec,
    /// `"step_duration"` or `"switch_times"`.
    pub timing: Timing,
    /// `"options"` (`ruling_family`, `project_onto_manifold`); verification defaults to
    /// [`VerifyMode::Auto`](crate::VerifyMode::Auto).
    pub options: PlanOptions,
}

/// A control value: a number, or the ball's axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlValue {
    /// A scalar control.
    Scalar(f64),
    /// A vector (the rolling sphere's `axis`).
    Vector([f64; 3]),
}

/// The constant controls of one segment, typed per system (the fields of
/// `chaplygin simulate`'s `"controls"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentControls {
    /// `{"speed", "turn_rate"}`.
    KnifeEdge {
        /// `V`.
        speed: f64,
        /// `omega`.
        turn_rate: f64,
    },
    /// `{"roll_accel", "steer_accel"}`.
    RollingDisk {
        /// `u1`.
        roll_accel: f64,
        /// `u2`.
        steer_accel: f64,
    },
    /// `{"axis", "rate"}`: a unit tangent axis at the segment's start and the rate about it
    /// (`[0, 0, 0]` and 0 for a null roll).
    RollingSphere {
        /// The axis.
        axis: [f64; 3],
        /// The rate.
        rate: f64,
    },
}

impl SegmentControls {
    /// Each control's name and value, in the order of `chaplygin simulate`.
    pub fn named(&self) -> [(&'static str, ControlValue); 2] {
        match *self {
            Self::KnifeEdge { speed, turn_rate } => [
                ("speed", ControlValue::Scalar(speed)),
                ("turn_rate", ControlValue::Scalar(turn_rate)),
            ],
            Self::RollingDisk {
                roll_accel,
                steer_accel,
            } => [
                ("roll_accel", ControlValue::Scalar(roll_accel)),
                ("steer_accel", ControlValue::Scalar(steer_accel)),
            ],
            Self::RollingSphere { axis, rate } => [
                ("axis", ControlValue::Vector(axis)),
                ("rate", ControlValue::Scalar(rate)),
            ],
        }
    }
}

/// One response segment.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseSegment {
    /// `"duration"`.
    pub duration: f64,
    /// `"controls"`.
    pub controls: SegmentControls,
    /// `"label"`.
    pub label: String,
}

/// The response of `chaplygin plan`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResponse {
    /// `"segments"`.
    pub segments: Vec<ResponseSegment>,
    /// `"waypoints"`.
    pub waypoints: Vec<StateSpec>,
    /// `"final"`: the state reached by integrating the segments (None if not verified).
    pub final_state: Option<StateSpec>,
    /// `"error"` (None if not verified).
    pub error: Option<TerminalError>,
    /// `"flags"`.
    pub flags: Vec<String>,
    /// The start actually planned from (projected onto `Q` if that was asked for).
    pub start: StateSpec,
    /// The goal actually planned to (projected onto `Q` if that was asked for).
    pub goal: StateSpec,
    /// Slip turns, twist angle, ruling family.
    pub info: PlanInfo,
}

impl RulingFamily {
    /// `1` -> `First`, `2` -> `Second` (the JSON's `"ruling_family"`).
    pub fn from_index(index: i64) -> Result<Self, PlanError> {
        match index {
            1 => Ok(Self::First),
            2 => Ok(Self::Second),
            other => Err(PlanError::InvalidOption {
                option: "ruling_family",
                value: other as f64,
                requirement: "must be 1 or 2",
            }),
        }
    }
}

/// A state of the wrong system: the planned system's state has dimension `expected`.
fn mismatch(given: &StateSpec, expected: usize) -> PlanError {
    let given = match given {
        StateSpec::KnifeEdge { .. } => 6,
        StateSpec::RollingDisk { .. } => 8,
        StateSpec::RollingSphere { .. } => 18,
    };
    PlanError::WrongSystemState { expected, given }
}

fn knife(s: &StateSpec) -> Result<KnifeEdgeState, PlanError> {
    match s {
        StateSpec::KnifeEdge { x, heading } => Ok(KnifeEdgeState {
            x: Vector3::from(*x),
            heading: Vector3::from(*heading),
        }),
        _ => Err(mismatch(s, 6)),
    }
}

fn disk(s: &StateSpec) -> Result<RollingDiskState, PlanError> {
    match s {
        StateSpec::RollingDisk {
            x,
            heading,
            roll_rate,
            steer_rate,
        } => Ok(RollingDiskState {
            x: Vector3::from(*x),
            heading: Vector3::from(*heading),
            roll_rate: *roll_rate,
            steer_rate: *steer_rate,
        }),
        _ => Err(mismatch(s, 8)),
    }
}

fn ball(surface: &AnySurface, s: &StateSpec) -> Result<RollingSphereState, PlanError> {
    match s {
        StateSpec::RollingSphere { x, attitude, frame } => {
            let x = Vector3::from(*x);
            let a = attitude;
            let attitude = Matrix3::new(
                a[0][0], a[0][1], a[0][2], a[1][0], a[1][1], a[1][2], a[2][0], a[2][1], a[2][2],
            );
            let (gamma, sigma) = match frame {
                Some((g, s)) => (Vector3::from(*g), Vector3::from(*s)),
                None => default_frame(&surface.normal(&x)),
            };
            Ok(RollingSphereState {
                x,
                attitude,
                gamma,
                sigma,
            })
        }
        _ => Err(mismatch(s, 18)),
    }
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn knife_out(s: &KnifeEdgeState) -> StateSpec {
    StateSpec::KnifeEdge {
        x: arr(&s.x),
        heading: arr(&s.heading),
    }
}

fn disk_out(s: &RollingDiskState) -> StateSpec {
    StateSpec::RollingDisk {
        x: arr(&s.x),
        heading: arr(&s.heading),
        roll_rate: s.roll_rate,
        steer_rate: s.steer_rate,
    }
}

fn ball_out(s: &RollingSphereState) -> StateSpec {
    let r = &s.attitude;
    StateSpec::RollingSphere {
        x: arr(&s.x),
        attitude: [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
        ],
        frame: Some((arr(&s.gamma), arr(&s.sigma))),
    }
}

fn respond<S, C>(
    plan: &Plan<S, C>,
    state: fn(&S) -> StateSpec,
    controls: fn(&C) -> SegmentControls,
) -> PlanResponse {
    let segment = |s: &PlanSegment<C>| ResponseSegment {
        duration: s.duration,
        controls: controls(&s.controls),
        label: s.label.to_owned(),
    };
    PlanResponse {
        segments: plan.segments.iter().map(segment).collect(),
        waypoints: plan.waypoints.iter().map(state).collect(),
        final_state: plan.verification.as_ref().map(|v| state(&v.final_state)),
        error: plan.verification.as_ref().map(|v| v.error),
        flags: plan.flags.iter().map(Flag::to_string).collect(),
        start: state(&plan.start),
        goal: state(&plan.goal),
        info: plan.info.clone(),
    }
}

/// Plans the request: the library side of `chaplygin plan`.
///
/// ```
/// use chaplygin_planners::request::{plan, PlanRequest, SegmentControls, StateSpec, SystemSpec};
/// use chaplygin_planners::{PlanOptions, Timing};
/// use chaplygin_geometry::{AnySurface, Plane};
/// let response = plan(&PlanRequest {
///     system: SystemSpec::KnifeEdge,
///     surface: AnySurface::Plane(Plane::horizontal()),
///     start: StateSpec::KnifeEdge { x: [2.0, 2.0, 0.0], heading: [0.0, 1.0, 0.0] },
///     goal: StateSpec::KnifeEdge { x: [0.0, 0.0, 0.0], heading: [1.0, 0.0, 0.0] },
///     timing: Timing::StepDuration(2.0),
///     options: PlanOptions::default(),
/// }).unwrap();
/// assert_eq!(response.segments.len(), 3);
/// assert!(matches!(response.segments[0].controls, SegmentControls::KnifeEdge { speed, .. } if speed == 0.0));
/// assert!(response.error.unwrap().position < 1e-12);
/// ```
pub fn plan(request: &PlanRequest) -> Result<PlanResponse, PlanError> {
    let (surface, timing, options) = (&request.surface, &request.timing, &request.options);
    match request.system {
        SystemSpec::KnifeEdge => {
            let (s, g) = (knife(&request.start)?, knife(&request.goal)?);
            let p = plan_knife_edge(surface, &s, &g, timing, options)?;
            Ok(respond(&p, knife_out, |c| SegmentControls::KnifeEdge {
                speed: c.speed,
                turn_rate: c.turn_rate,
            }))
        }
        SystemSpec::RollingDisk { disk_radius } => {
            let (s, g) = (disk(&request.start)?, disk(&request.goal)?);
            let p = plan_rolling_disk(surface, disk_radius, &s, &g, timing, options)?;
            Ok(respond(&p, disk_out, |c| SegmentControls::RollingDisk {
                roll_accel: c.roll_accel,
                steer_accel: c.steer_accel,
            }))
        }
        SystemSpec::RollingSphere { ball_radius } => {
            let (s, g) = (
                ball(surface, &request.start)?,
                ball(surface, &request.goal)?,
            );
            let p = plan_rolling_sphere(surface, ball_radius, &s, &g, timing, options)?;
            Ok(respond(&p, ball_out, |c| SegmentControls::RollingSphere {
                axis: arr(&c.axis),
                rate: c.rate,
            }))
        }
    }
}

/// Plans on any surface `M` with the planners of [`general`](crate::general) (three-step
/// geodesic plans for the knife edge and the disk, 11 solved rolls for the ball): the
/// library side of `chaplygin plan` with `"surface": {"type": "implicit", ...}` or a
/// built-in without a thesis planner. `system`, `start`, `goal`, `timing` and `options`
/// as in [`PlanRequest`] (a ball state without a frame gets `default_frame(n(x))`).
///
/// ```
/// use chaplygin_planners::request::{plan_on_surface, StateSpec, SystemSpec};
/// use chaplygin_planners::{GeneralOptions, PlanOptions, Timing};
/// use chaplygin_geometry::Ellipsoid;
/// let e = Ellipsoid::new([2.0, 1.5, 1.0]).unwrap();
/// let response = plan_on_surface(
///     &e,
///     &SystemSpec::KnifeEdge,
///     &StateSpec::KnifeEdge { x: [2.0, 0.0, 0.0], heading: [0.0, 0.0, 1.0] },
///     &StateSpec::KnifeEdge { x: [0.0, 0.0, 1.0], heading: [0.0, 1.0, 0.0] },
///     &Timing::StepDuration(1.0),
///     &PlanOptions::default(),
///     &GeneralOptions::default(),
/// ).unwrap();
/// assert_eq!(response.segments.len(), 3);
/// assert!(response.error.unwrap().position < 1e-8);
/// ```
pub fn plan_on_surface<M: Surface + Clone>(
    surface: &M,
    system: &SystemSpec,
    start: &StateSpec,
    goal: &StateSpec,
    timing: &Timing,
    options: &PlanOptions,
    general: &crate::general::GeneralOptions,
) -> Result<PlanResponse, PlanError> {
    match *system {
        SystemSpec::KnifeEdge => {
            let (s, g) = (knife(start)?, knife(goal)?);
            let p = crate::general::knife_edge(surface, &s, &g, timing, options, general)?;
            Ok(respond(&p.plan, knife_out, |c| {
                SegmentControls::KnifeEdge {
                    speed: c.speed,
                    turn_rate: c.turn_rate,
                }
            }))
        }
        SystemSpec::RollingDisk { disk_radius } => {
            let (s, g) = (disk(start)?, disk(goal)?);
            let p = crate::general::rolling_disk(
                surface,
                disk_radius,
                &s,
                &g,
                timing,
                options,
                general,
            )?;
            Ok(respond(&p.plan, disk_out, |c| {
                SegmentControls::RollingDisk {
                    roll_accel: c.roll_accel,
                    steer_accel: c.steer_accel,
                }
            }))
        }
        SystemSpec::RollingSphere { ball_radius } => {
            // The ball state as `ball` reads it, with the default frame from this surface.
            let on = |s: &StateSpec| match s {
                StateSpec::RollingSphere {
                    x,
                    frame: None,
                    attitude,
                } => {
                    let x = Vector3::from(*x);
                    let (g, sg) = default_frame(&surface.normal(&x));
                    StateSpec::RollingSphere {
                        x: arr(&x),
                        attitude: *attitude,
                        frame: Some((arr(&g), arr(&sg))),
                    }
                }
                other => *other,
            };
            let plane = AnySurface::Plane(chaplygin_geometry::Plane::horizontal());
            // Every frame is explicit now, so `ball` never consults the surface.
            let (s, g) = (ball(&plane, &on(start))?, ball(&plane, &on(goal))?);
            let p = crate::general::rolling_sphere(
                surface,
                ball_radius,
                &s,
                &g,
                timing,
                options,
                general,
            )?;
            Ok(respond(&p.plan, ball_out, |c| {
                SegmentControls::RollingSphere {
                    axis: arr(&c.axis),
                    rate: c.rate,
                }
            }))
        }
    }
}
