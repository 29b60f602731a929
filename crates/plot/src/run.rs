//! The panels of a run, built from its samples and its piecewise-constant controls.

use super::{BodyAxes, Figure, Panel, PathChart, Scene, Series, TimeChart};
use chaplygin_api::simulate::RunSamples;
use chaplygin_geometry::AnySurface;
use chaplygin_geometry::Surface;
use chaplygin_integrator::{Sample, Segment};
use chaplygin_systems::{
    BallGravityState, KnifeEdgeDynamicState, KnifeEdgeState, RollingDiskState,
    RollingSphereDynamicState, RollingSphereState,
};
use nalgebra::Vector3;

/// The samples of a run, by system (`Trajectory::samples`, or any list of states in
/// time order).
#[derive(Debug, Clone, Copy)]
pub enum Samples<'a> {
    /// Knife-edge states `(x, gamma)`.
    KnifeEdge(&'a [Sample<6>]),
    /// Rolling-disk states `(x, gamma, omega_r, omega_s)`.
    RollingDisk(&'a [Sample<8>]),
    /// Rolling-sphere states `(x, R, gamma, sigma)`.
    RollingSphere(&'a [Sample<18>]),
    /// Knife-edge states with dynamic extension `(x, gamma, V, omega)`.
    KnifeEdgeDynamic(&'a [Sample<8>]),
    /// Rolling-sphere states with dynamic extension `(x, R, gamma, sigma, omega1, omega2)`.
    RollingSphereDynamic(&'a [Sample<20>]),
    /// The ball under gravity: states `(x, R, Omega)`, the torques of its segments and its
    /// energy at each sample.
    BallGravity {
        /// The states.
        samples: &'a [Sample<15>],
        /// The torques `(tau1, tau2, tau3)` of each segment.
        torques: &'a [Segment<3>],
        /// The energy at each sample.
        energy: &'a [f64],
    },
}

impl<'a> Samples<'a> {
    /// The samples of a finished `simulate` run.
    pub fn of(samples: &'a RunSamples) -> Self {
        match samples {
            RunSamples::KnifeEdge(s) => Self::KnifeEdge(s),
            RunSamples::RollingDisk(s) => Self::RollingDisk(s),
            RunSamples::RollingSphere(s) => Self::RollingSphere(s),
            RunSamples::KnifeEdgeDynamic(s) => Self::KnifeEdgeDynamic(s),
            RunSamples::RollingSphereDynamic(s) => Self::RollingSphereDynamic(s),
            RunSamples::BallGravity {
                samples,
                torques,
                energy,
            } => Self::BallGravity {
                samples,
                torques,
                energy,
            },
        }
    }
}

/// A run to plot: the samples, the constant controls of each segment (in the system's
/// control order: `(V, omega)`, `(u1, u2)`, `(omega1, omega2)`, `(a, alpha)`,
/// `(alpha1, alpha2)`), and the goal of a plan.
#[derive(Debug, Clone, Copy)]
pub struct RunPlot<'a> {
    /// The surface.
    pub surface: &'a AnySurface,
    /// The states, in time order, starting at `t = 0`.
    pub samples: Samples<'a>,
    /// The schedule the samples follow.
    pub segments: &'a [Segment<2>],
    /// The goal's contact point (a plan); `None` marks the last sample as the end.
    pub goal: Option<[f64; 3]>,
}

/// One sample in common terms.
struct Row {
    t: f64,
    x: Vector3<f64>,
    gamma: Vector3<f64>,
    sigma: Vector3<f64>,
    rates: Option<[f64; 2]>,
    attitude: Option<[[f64; 3]; 3]>,
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// `count` series named `names` from `f(row)`.
fn series<const K: usize>(
    rows: &[Row],
    names: [&str; K],
    f: impl Fn(&Row) -> [f64; K],
) -> Vec<Series> {
    let mut out: Vec<Series> = names
        .iter()
        .map(|name| Series {
            label: (*name).to_owned(),
            points: Vec::with_capacity(rows.len()),
        })
        .collect();
    for r in rows {
        for (series, value) in out.iter_mut().zip(f(r)) {
            series.points.push((r.t, value));
        }
    }
    out
}

/// The row of a system whose pose is a contact point and a heading: the frame
/// `(gamma, sigma = n x gamma)` of [`KnifeEdgeState::sigma`], and the system's two rates.
fn heading_row(surface: &AnySurface, t: f64, pose: KnifeEdgeState, rates: Option<[f64; 2]>) -> Row {
    Row {
        t,
        sigma: pose.sigma(surface),
        x: pose.x,
        gamma: pose.heading,
        rates,
        attitude: None,
    }
}

impl RunPlot<'_> {
    fn rows(&self) -> Vec<Row> {
        let surface = self.surface;
        match self.samples {
            Samples::KnifeEdge(samples) => samples
                .iter()
                .map(|s| heading_row(surface, s.t, KnifeEdgeState::from_vector(&s.state), None))
                .collect(),
            Samples::RollingDisk(samples) => samples
                .iter()
                .map(|s| {
                    let q = RollingDiskState::from_vector(&s.state);
                    let pose = KnifeEdgeState {
                        x: q.x,
                        heading: q.heading,
                    };
                    heading_row(surface, s.t, pose, Some([q.roll_rate, q.steer_rate]))
                })
                .collect(),
            Samples::RollingSphere(samples) => samples
                .iter()
                .map(|s| {
                    let q = RollingSphereState::from_vector(&s.state);
                    // Column-major: the three columns of `R`.
                    let columns: [[f64; 3]; 3] = q.attitude.into();
                    Row {
                        t: s.t,
                        x: q.x,
                        gamma: q.gamma,
                        sigma: q.sigma,
                        rates: None,
                        attitude: Some(columns),
                    }
                })
                .collect(),
            Samples::KnifeEdgeDynamic(samples) => samples
                .iter()
                .map(|s| {
                    let q = KnifeEdgeDynamicState::from_vector(&s.state);
                    let pose = KnifeEdgeState {
                        x: q.x,
                        heading: q.heading,
                    };
                    heading_row(surface, s.t, pose, Some([q.speed, q.turn_rate]))
                })
                .collect(),
            Samples::RollingSphereDynamic(samples) => samples
                .iter()
                .map(|s| {
                    let q = RollingSphereDynamicState::from_vector(&s.state);
                    let columns: [[f64; 3]; 3] = q.attitude.into();
                    Row {
                        t: s.t,
                        x: q.x,
                        gamma: q.gamma,
                        sigma: q.sigma,
                        rates: Some([q.omega1, q.omega2]),
                        attitude: Some(columns),
                    }
                })
                .collect(),
            // No frame: `gamma` and `sigma` are the body axes `b1`, `b2`.
            Samples::BallGravity { samples, .. } => samples
                .iter()
                .map(|s| {
                    let q = BallGravityState::from_vector(&s.state);
                    let columns: [[f64; 3]; 3] = q.attitude.into();
                    Row {
                        t: s.t,
                        x: q.x,
                        gamma: q.attitude.column(0).into_owned(),
                        sigma: q.attitude.column(1).into_owned(),
                        rates: None,
                        attitude: Some(columns),
                    }
                })
                .collect(),
        }
    }

    /// The ball under gravity: its angular velocity `Omega` and its energy against time
    /// (nothing for the other systems).
    fn gravity_charts(&self) -> Vec<TimeChart> {
        let Samples::BallGravity {
            samples, energy, ..
        } = self.samples
        else {
            return Vec::new();
        };
        let omega = ["Ω₁", "Ω₂", "Ω₃"]
            .iter()
            .enumerate()
            .map(|(k, name)| Series {
                label: (*name).to_owned(),
                points: samples
                    .iter()
                    .map(|s| (s.t, s.state.get(12 + k).copied().unwrap_or(f64::NAN)))
                    .collect(),
            });
        vec![
            TimeChart {
                title: "Angular velocity Ω".to_owned(),
                y_label: "angular velocity".to_owned(),
                series: omega.collect(),
                switch_times: self.switch_times(),
            },
            TimeChart {
                title: "Energy".to_owned(),
                y_label: "energy".to_owned(),
                series: vec![Series {
                    label: "E".to_owned(),
                    points: samples
                        .iter()
                        .map(|s| s.t)
                        .zip(energy.iter().copied())
                        .collect(),
                }],
                switch_times: self.switch_times(),
            },
        ]
    }

    /// The rates of a system with accelerations as controls, from the samples.
    fn rates(&self, title: String, y_label: &str, names: [&str; 2]) -> TimeChart {
        TimeChart {
            title,
            y_label: y_label.to_owned(),
            series: series(&self.rows(), names, |r| r.rates.unwrap_or([0.0; 2])),
            switch_times: self.switch_times(),
        }
    }

    /// The times at which the controls switch (every segment end but the last).
    pub fn switch_times(&self) -> Vec<f64> {
        let mut t = 0.0;
        let mut out: Vec<f64> = self
            .segments
            .iter()
            .map(|s| {
                t += s.duration;
                t
            })
            .collect();
        out.pop();
        out
    }

    /// The components of the contact point `x` against time.
    pub fn position(&self, title: &str) -> TimeChart {
        TimeChart {
            title: title.to_owned(),
            y_label: "position x".to_owned(),
            series: series(&self.rows(), ["x₁", "x₂", "x₃"], |r| arr(&r.x)),
            switch_times: self.switch_times(),
        }
    }

    /// The components of the heading (or the frame's first vector) `gamma`.
    pub fn gamma(&self, title: &str) -> TimeChart {
        TimeChart {
            title: title.to_owned(),
            y_label: "direction γ".to_owned(),
            series: series(&self.rows(), ["γ₁", "γ₂", "γ₃"], |r| arr(&r.gamma)),
            switch_times: self.switch_times(),
        }
    }

    /// The components of `sigma = n x gamma` (the frame's second vector).
    pub fn sigma(&self, title: &str) -> TimeChart {
        TimeChart {
            title: title.to_owned(),
            y_label: "direction σ".to_owned(),
            series: series(&self.rows(), ["σ₁", "σ₂", "σ₃"], |r| arr(&r.sigma)),
            switch_times: self.switch_times(),
        }
    }

    /// A constant-per-segment control as a step curve.
    fn control(&self, k: usize, label: &str) -> Series {
        let mut t = 0.0;
        let mut points = Vec::with_capacity(2 * self.segments.len());
        for s in self.segments {
            // NaN (not drawn) for a control the system does not have.
            let value = s.controls.get(k).copied().unwrap_or(f64::NAN);
            points.push((t, value));
            t += s.duration;
            points.push((t, value));
        }
        Series {
            label: label.to_owned(),
            points,
        }
    }

    /// The controls against time: the knife edge's speed `V` and turn rate `omega` (two
    /// charts), the disk's accelerations `u1, u2` and its rates `omega_r, omega_s` (two
    /// charts), the ball's `omega1, omega2` (one chart); with dynamic extension, the
    /// accelerations and the rates (two charts each). `titles` are used in order (missing
    /// ones are defaults).
    pub fn controls(&self, titles: &[&str]) -> Vec<TimeChart> {
        let title = |i: usize, default: &str| titles.get(i).copied().unwrap_or(default).to_owned();
        let switch_times = self.switch_times();
        match self.samples {
            Samples::KnifeEdge(_) => vec![
                TimeChart {
                    title: title(0, "Speed V"),
                    y_label: "speed V".to_owned(),
                    series: vec![self.control(0, "V")],
                    switch_times: switch_times.clone(),
                },
                TimeChart {
                    title: title(1, "Turn rate ω"),
                    y_label: "turn rate ω".to_owned(),
                    series: vec![self.control(1, "ω")],
                    switch_times,
                },
            ],
            Samples::RollingDisk(_) => vec![
                TimeChart {
                    title: title(0, "Controls u₁, u₂"),
                    y_label: "acceleration".to_owned(),
                    series: vec![self.control(0, "u₁"), self.control(1, "u₂")],
                    switch_times,
                },
                self.rates(
                    title(1, "Angular velocities ω_r, ω_s"),
                    "angular velocity",
                    ["ω_r", "ω_s"],
                ),
            ],
            Samples::KnifeEdgeDynamic(_) => vec![
                TimeChart {
                    title: title(0, "Accelerations a = V′, α = ω′"),
                    y_label: "acceleration".to_owned(),
                    series: vec![self.control(0, "a"), self.control(1, "α")],
                    switch_times,
                },
                self.rates(title(1, "Speed V and turn rate ω"), "rate", ["V", "ω"]),
            ],
            Samples::RollingSphereDynamic(_) => vec![
                TimeChart {
                    title: title(0, "Accelerations α₁ = ω₁′, α₂ = ω₂′"),
                    y_label: "acceleration".to_owned(),
                    series: vec![self.control(0, "α₁"), self.control(1, "α₂")],
                    switch_times,
                },
                self.rates(title(1, "Rates ω₁, ω₂"), "rate", ["ω₁", "ω₂"]),
            ],
            Samples::RollingSphere(_) => vec![TimeChart {
                title: title(0, "Controls ω₁, ω₂"),
                y_label: "rate".to_owned(),
                series: vec![self.control(0, "ω₁"), self.control(1, "ω₂")],
                switch_times,
            }],
            Samples::BallGravity { torques, .. } => {
                let torque = |k: usize, label: &str| {
                    let mut t = 0.0;
                    let mut points = Vec::with_capacity(2 * torques.len());
                    for s in torques {
                        let value = s.controls.get(k).copied().unwrap_or(f64::NAN);
                        points.push((t, value));
                        t += s.duration;
                        points.push((t, value));
                    }
                    Series {
                        label: label.to_owned(),
                        points,
                    }
                };
                vec![TimeChart {
                    title: title(0, "Torques τ₁, τ₂, τ₃"),
                    y_label: "torque".to_owned(),
                    series: vec![torque(0, "τ₁"), torque(1, "τ₂"), torque(2, "τ₃")],
                    switch_times,
                }]
            }
        }
    }

    /// The path of the contact point, with the start, the goal (or end), the contact at
    /// each switching time and, for the rolling sphere, its body axes at the start, at
    /// each switching time and at the end.
    pub fn path(&self, title: &str) -> PathChart {
        let rows = self.rows();
        let path: Vec<[f64; 3]> = rows.iter().map(|r| arr(&r.x)).collect();
        let start = path.first().copied().unwrap_or_default();
        let end = path.last().copied().unwrap_or_default();
        // The sample nearest each switching time (the samples include every segment end).
        let nearest = |t: f64| {
            rows.iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        };
        let switch_rows: Vec<&Row> = self
            .switch_times()
            .into_iter()
            .filter_map(nearest)
            .collect();
        let body_axes = if rows.iter().any(|r| r.attitude.is_some()) {
            rows.first()
                .into_iter()
                .chain(switch_rows.iter().copied())
                .chain(rows.last())
                .filter_map(|r| {
                    r.attitude.map(|axes| BodyAxes {
                        at: arr(&r.x),
                        axes,
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        PathChart {
            title: title.to_owned(),
            surface: self.surface.clone(),
            switches: switch_rows.iter().map(|r| arr(&r.x)).collect(),
            start,
            goal: self.goal.unwrap_or(end),
            goal_label: if self.goal.is_some() { "goal" } else { "end" }.to_owned(),
            path,
            reference: Vec::new(),
            body_axes,
        }
    }

    /// The system and the surface, as a caption: `knife edge on the torus`.
    pub fn caption(&self) -> String {
        let system = match self.samples {
            Samples::KnifeEdge(_) => "knife edge",
            Samples::RollingDisk(_) => "rolling disk",
            Samples::RollingSphere(_) => "rolling sphere",
            Samples::KnifeEdgeDynamic(_) => "knife edge with dynamic extension",
            Samples::RollingSphereDynamic(_) => "rolling sphere with dynamic extension",
            Samples::BallGravity { .. } => "ball under gravity",
        };
        format!("{system} on the {}", self.surface.name())
    }

    /// The interactive view: every sample's contact point and frame (the ball's body
    /// axes `b₁, b₂, b₃`, the columns of `R`; otherwise the heading `γ`, `σ = n × γ` and
    /// the normal `n`), with the markers of [`RunPlot::path`].
    pub fn scene(&self) -> Scene {
        let rows = self.rows();
        let chart = self.path("");
        let ball = rows.iter().any(|r| r.attitude.is_some());
        let frames = rows
            .iter()
            .map(|r| {
                r.attitude.unwrap_or_else(|| {
                    let n = self.surface.normal(&r.x);
                    [arr(&r.gamma), arr(&r.sigma), arr(&n)]
                })
            })
            .collect();
        let labels = if ball {
            ["b₁", "b₂", "b₃"]
        } else {
            ["γ", "σ", "n"]
        };
        Scene {
            title: self.caption(),
            surface: self.surface.clone(),
            times: rows.iter().map(|r| r.t).collect(),
            path: chart.path,
            frames,
            frame_labels: labels.map(str::to_owned),
            start: chart.start,
            goal: chart.goal,
            goal_label: chart.goal_label,
            switches: chart.switches,
        }
    }

    /// Every panel of the run in one figure, two columns: position, the path, direction
    /// vectors (the ball under gravity: its angular velocity and energy), controls.
    pub fn overview(&self) -> Figure {
        let mut panels = vec![
            Panel::Time(self.position("Position x")),
            Panel::Path(self.path("Path of the contact point")),
        ];
        let gravity = self.gravity_charts();
        if gravity.is_empty() {
            panels.push(Panel::Time(self.gamma("Direction γ")));
            panels.push(Panel::Time(self.sigma("Direction σ")));
        }
        panels.extend(gravity.into_iter().map(Panel::Time));
        panels.extend(self.controls(&[]).into_iter().map(Panel::Time));
        Figure {
            panels,
            columns: 2,
            panel_size: (640, 420),
        }
    }
}
