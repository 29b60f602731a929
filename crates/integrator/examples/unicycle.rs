//! A system of your own: the unicycle, implemented against `ControlAffine` and
//! `ConfigurationManifold` and integrated by chaplygin-integrator like the built-in
//! systems.
//!
//! The unicycle on the plane with a unit heading vector instead of an angle: the state is
//! `q = (x, y, c, s)` in `R^4` with `c^2 + s^2 = 1`, so `Q = R^2 x S^1` (`dim Q = 3`),
//! and the controls are the speed `v` and the turn rate `omega`:
//!
//! ```text
//! qdot = g1(q) v + g2(q) omega,   g1 = (c, s, 0, 0),   g2 = (0, 0, -s, c).
//! ```
//!
//! The example writes the fields once over any `Real`, evaluates them at `f64`
//! (`velocity`) and at jets (the exact Lie bracket `[g1, g2] = (s, -c, 0, 0)`, the
//! sideways direction that makes the unicycle controllable), checks and projects states,
//! and integrates constant controls with DOP853, asserting that the state stays on `Q`
//! and follows the closed-form circle of radius `v / omega`.
//!
//! `cargo run -p chaplygin-integrator --example unicycle` (its `#[test]` runs the same
//! checks under `cargo test -p chaplygin-integrator`).

#![allow(clippy::print_stdout)] // an example reports on stdout

use approx::assert_relative_eq;
use chaplygin_geometry::Real;
use chaplygin_geometry::jet::Jet;
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::{
    ConfigurationManifold, Constraint, ControlAffine, Fields, Residuals, SystemError,
};
use nalgebra::{SVector, Vector2, Vector4};
use std::f64::consts::PI;

/// The unicycle `(x, y, c, s)` with controls `(v, omega)`.
struct Unicycle;

impl ControlAffine<4, 2> for Unicycle {
    fn has_drift(&self) -> bool {
        false
    }

    fn control_names(&self) -> [&'static str; 2] {
        ["speed", "turn_rate"]
    }

    fn state_names(&self) -> [&'static str; 4] {
        ["x", "y", "c", "s"]
    }

    /// The one definition of the equations, over any scalar: `f64` for the integrator,
    /// jets for exact derivatives (and symbolic expressions for chaplygin-lie).
    fn fields<S: Real>(&self, q: &SVector<S, 4>) -> Fields<S, 4, 2> {
        let (c, s) = (q.z.clone(), q.w.clone()); // (x, y, c, s) = (q.x, q.y, q.z, q.w)
        Fields {
            drift: SVector::zeros(),
            controls: [
                Vector4::new(c.clone(), s.clone(), S::zero(), S::zero()),
                Vector4::new(S::zero(), S::zero(), -s, c),
            ],
        }
    }
}

impl ConfigurationManifold<4> for Unicycle {
    fn dimension(&self) -> usize {
        3
    }

    /// No surface here (the plane is all of `R^2`): only the heading is checked.
    fn residuals(&self, q: &SVector<f64, 4>) -> Residuals {
        Residuals {
            unit: Some((q.z.hypot(q.w) - 1.0).abs()),
            ..Residuals::default()
        }
    }

    fn constraints<S: Real>(&self, q: &SVector<S, 4>) -> Vec<S> {
        vec![q.z.clone().square() + q.w.clone().square() - S::one()]
    }

    /// The nearest point of `Q`: the heading normalised (refused when it is zero).
    fn project(&self, q: &SVector<f64, 4>) -> Result<SVector<f64, 4>, SystemError> {
        let norm = q.z.hypot(q.w);
        if !(norm.is_finite() && norm > 0.0) {
            return Err(SystemError::OffManifold {
                constraint: Constraint::UnitVector,
                part: "heading",
                residual: (norm - 1.0).abs(),
                tolerance: 0.0,
            });
        }
        Ok(Vector4::new(q.x, q.y, q.z / norm, q.w / norm))
    }
}

/// `D g(q) w`: the derivative of the map `g` at `q` along `w`, exact, by evaluating
/// `g(q + t w)` on jets in the one seed variable `t` (at `t = 0`).
fn derivative_along<const K: usize>(
    g: impl Fn(&SVector<Jet<f64>, 4>) -> SVector<Jet<f64>, K>,
    q: &SVector<f64, 4>,
    w: &SVector<f64, 4>,
) -> SVector<f64, K> {
    let t = Jet::variable(0.0, 0);
    let line = q.zip_map(w, |qi, wi| Jet::constant(qi) + Jet::constant(wi) * t);
    g(&line).map(|gi| gi.g[0])
}

/// The Lie bracket `[g1, g2] = D g2 g1 - D g1 g2` of the two control fields at `q`.
fn bracket(system: &Unicycle, q: &SVector<f64, 4>) -> SVector<f64, 4> {
    let [g1, g2] = system.fields(q).controls;
    let d_g1 = |p: &SVector<Jet<f64>, 4>| {
        let [g1, _] = system.fields(p).controls;
        g1
    };
    let d_g2 = |p: &SVector<Jet<f64>, 4>| {
        let [_, g2] = system.fields(p).controls;
        g2
    };
    derivative_along(d_g2, q, &g1) - derivative_along(d_g1, q, &g2)
}

/// The unicycle's closed-form flow under constant `(v, omega != 0)`: a circle of radius
/// `v / omega` through the start.
fn circle(q0: &SVector<f64, 4>, v: f64, omega: f64, t: f64) -> SVector<f64, 4> {
    let theta0 = q0.w.atan2(q0.z);
    let theta = theta0 + omega * t;
    let r = v / omega;
    Vector4::new(
        q0.x + r * (theta.sin() - theta0.sin()),
        q0.y - r * (theta.cos() - theta0.cos()),
        theta.cos(),
        theta.sin(),
    )
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let unicycle = Unicycle;
    // At the origin, heading at 30 degrees.
    let (c0, s0) = ((PI / 6.0).cos(), (PI / 6.0).sin());
    let q0 = Vector4::new(0.0, 0.0, c0, s0);
    unicycle.check(&q0, 1e-12)?;

    // The fields at f64: qdot = g1 v + g2 omega.
    let qdot = unicycle.velocity(&q0, &Vector2::new(2.0, 0.5));
    assert_relative_eq!(qdot, Vector4::new(2.0 * c0, 2.0 * s0, -0.5 * s0, 0.5 * c0));
    println!(
        "qdot at q0 with (v, omega) = (2, 0.5): {:?}",
        qdot.as_slice()
    );

    // The same fields at jets: both are tangent to Q (the constraint does not change
    // along them), and their bracket is the sideways direction (s, -c, 0, 0), so
    // g1, g2 and [g1, g2] span the 3-dimensional T_q Q (Chow's condition).
    let fields = unicycle.fields(&q0);
    for g in &fields.controls {
        let constraint = |p: &SVector<Jet<f64>, 4>| {
            SVector::<Jet<f64>, 1>::from_iterator(unicycle.constraints(p))
        };
        let along = derivative_along(constraint, &q0, g);
        assert_relative_eq!(along.x, 0.0, epsilon = 1e-15);
    }
    let g12 = bracket(&unicycle, &q0);
    assert_relative_eq!(g12, Vector4::new(s0, -c0, 0.0, 0.0), epsilon = 1e-15);
    let [g1, g2] = fields.controls;
    let span = nalgebra::Matrix4x3::from_columns(&[g1, g2, g12]);
    let rank = span.rank(1e-12);
    assert_eq!(rank, unicycle.dimension());
    println!(
        "[g1, g2] at q0: {:?}; rank of (g1, g2, [g1, g2]) = {rank} = dim Q",
        g12.as_slice()
    );

    // check names the failing constraint; project puts the heading back on the circle.
    let off = Vector4::new(1.0, 2.0, 0.6, 0.6);
    let refused = unicycle
        .check(&off, 1e-12)
        .err()
        .ok_or("an off-manifold state passed the check")?;
    assert!(matches!(
        refused,
        SystemError::OffManifold {
            constraint: Constraint::UnitVector,
            part: "heading",
            ..
        }
    ));
    println!("check({:?}): {refused}", off.as_slice());
    let on = unicycle.project(&off)?;
    unicycle.check(&on, 1e-15)?;
    assert_relative_eq!(
        on,
        Vector4::new(1.0, 2.0, 0.5f64.sqrt(), 0.5f64.sqrt()),
        epsilon = 1e-15
    );

    // Integrate constant controls for one full turn and a quarter (DOP853 at 1e-12, the
    // default, projecting onto Q after every step through `project`), then turn on the
    // spot, then drive straight.
    let (v, omega) = (2.0, 0.5);
    let turn = 2.5 * PI / omega;
    let segments = [
        Segment::new(turn, Vector2::new(v, omega)),
        Segment::new(1.0, Vector2::new(0.0, -PI / 2.0)),
        Segment::new(3.0, Vector2::new(1.0, 0.0)),
    ];
    let traj = simulate(
        &unicycle,
        &q0,
        &segments,
        &IntegratorConfig::default(),
        Some(0.5),
    )?;
    assert!(
        traj.max_residuals.max() <= 1e-12,
        "{:?}",
        traj.max_residuals
    );
    for sample in traj.samples.iter().filter(|s| s.t <= turn) {
        assert_relative_eq!(
            sample.state,
            circle(&q0, v, omega, sample.t),
            epsilon = 1e-10
        );
    }
    let after_turn = circle(&q0, v, omega, turn);
    let first_end = traj.segment_ends.first().ok_or("no segment end")?;
    assert_relative_eq!(*first_end, after_turn, epsilon = 1e-10);
    // A quarter turn clockwise on the spot, then 3 along the new heading.
    let (c, s) = (after_turn.w, -after_turn.z);
    let expected = Vector4::new(after_turn.x + 3.0 * c, after_turn.y + 3.0 * s, c, s);
    assert_relative_eq!(traj.final_state, expected, epsilon = 1e-10);
    println!(
        "integrated {} steps ({} samples): final {:?}, max unit residual {:.1e}",
        traj.steps,
        traj.samples.len(),
        traj.final_state.as_slice(),
        traj.max_residuals.unit.unwrap_or(0.0)
    );

    // Without projection the heading leaves the circle only by the integrator's own
    // error (about 1e-13 at the step ends over the 5 pi radians turned; the dense-output
    // samples, not asked for here, are off by more), and the end is the same.
    let free = IntegratorConfig::default().with_project(false);
    let unprojected = simulate(&unicycle, &q0, &segments, &free, None)?;
    assert!(unprojected.max_residuals.max() <= 1e-10);
    assert_relative_eq!(unprojected.final_state, expected, epsilon = 1e-10);
    println!(
        "without projection: max unit residual {:.1e}",
        unprojected.max_residuals.unit.unwrap_or(0.0)
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run()
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_example_runs() {
        assert!(super::run().is_ok());
    }
}
