//! Fields far below the tolerances (rates that a controller has braked to 1e-159) are
//! integrated like a zero field: DOP853's error norm stays finite where its squared
//! terms underflow.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use chaplygin_geometry::{AnySurface, Torus};
use chaplygin_integrator::ode::{AdaptiveOptions, AdaptiveScheme, AdaptiveSolver};
use chaplygin_integrator::{IntegratorConfig, Segment, simulate};
use chaplygin_systems::KnifeEdgeDynamic;
use nalgebra::{SVector, Vector2};

/// The state and controls of a closed-loop run that failed: the dynamic knife edge on the
/// torus (2, 0.7) holding at its goal, its rates braked to 1e-159 and 1e-161.
#[test]
fn a_braked_knife_edge_holds_still() {
    let system = KnifeEdgeDynamic::new(AnySurface::from(Torus::new(2.0, 0.7).unwrap()));
    let q = SVector::<f64, 8>::from([
        1.899399863656842,
        1.5728442073516138,
        0.5222718528841347,
        -0.7962387176002996,
        0.5601942726079683,
        0.22844316915035912,
        -1.1130464438046525e-159,
        1.4178769679332545e-161,
    ]);
    let u = Vector2::new(1.1130464438046525e-157, -1.4178769679332545e-159);
    let end = simulate(
        &system,
        &q,
        &[Segment::new(0.01, u)],
        &IntegratorConfig::default(),
        None,
    )
    .unwrap()
    .final_state;
    // The motion is of order 1e-159 * 0.01: the pose is unchanged to rounding, and the
    // rates end at `w + u h` (1e-159 - 1e-159 * 1 = 0 up to rounding of 1e-159).
    assert!((end - q).fixed_rows::<6>(0).amax() <= 1e-15);
    assert!(end.fixed_rows::<2>(6).amax() <= 1e-170);
}

/// `y' = c A y` with `A` a rotation generator and `c` from 1e-150 to 1e-300: every step
/// is accepted and the state does not move beyond rounding.
#[test]
fn dop853_accepts_fields_of_any_small_size() {
    for exponent in [150, 157, 160, 170, 200, 300] {
        let c = 10f64.powi(-exponent);
        let f = move |_t: f64, y: &SVector<f64, 3>| {
            SVector::from([c * y[1], -c * y[0], c * (y[0] + 2.0 * y[2])])
        };
        let y0 = SVector::from([0.8, -0.6, 0.3]);
        let options = AdaptiveOptions::new(AdaptiveScheme::Dop853, 1e-12, 1e-12);
        let mut solver = AdaptiveSolver::new(AdaptiveScheme::Dop853, f, 0.0, y0, options).unwrap();
        while solver.t() < 1.0 {
            solver.step(1.0).unwrap();
        }
        assert!((solver.y() - y0).amax() <= 1e-15, "c = {c:e}");
    }
}
