//! The ball on a stationary sphere at small radius ratios: how often the
//! holonomy-corrected 5.4.1 plan exists, per band of `R_s / r_s`, on seeded random
//! inputs (uniform contact points and attitudes, `r_s` in `[0.1, 2]`, off-centre
//! spheres). Every plan returned must reach its goal.
//!
//! `small_ratio_band` (default run, a few seconds in the test profile) plans 300 cases
//! with `R_s / r_s` in `[1.05, 1.5]`, each also checked by the integrator's DOP853. The
//! ignored `bands` plans 2000 cases in each of `[1.05, 1.5]`, `[1.5, 3]`, `[3, 20]`,
//! asserts that all are planned, and prints the figures quoted in docs/planners.md
//! ("Limits and open items"):
//! `cargo test -p chaplygin-planners --release --test rolling_sphere_bands -- --ignored
//! --nocapture`.
#![allow(clippy::unwrap_used, clippy::panic, clippy::print_stderr)]

mod support;

use chaplygin_geometry::{AnySurface, Sphere};
use chaplygin_planners::rolling_sphere::ball_state;
use chaplygin_planners::{
    PlanError, PlanOptions, Timing, VerifyMode, default_integrator, plan_rolling_sphere,
    verify_rolling_sphere,
};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector4};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};
use support::GOAL_TOL;

/// A uniform random unit vector (rejection from the cube, then normalised).
fn unit_vector(rng: &mut StdRng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

/// A uniform (Haar) random rotation: a uniform unit quaternion, by rejection from the
/// 4-cube.
fn rotation(rng: &mut StdRng) -> Matrix3<f64> {
    loop {
        let v = Vector4::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            let q = Quaternion::new(v.x, v.y, v.z, v.w);
            return UnitQuaternion::from_quaternion(q)
                .to_rotation_matrix()
                .into_inner();
        }
    }
}

/// The tally of one band.
#[derive(Default)]
struct Tally {
    planned: usize,
    twist_not_found: usize,
    no_slip: usize,
    worst_error: f64,
    worst_dop853: f64,
    most_turns: u32,
    largest_twist: f64,
    time_planned: Duration,
    time_failed: Duration,
}

/// Plans `cases` random cases with `R_s / r_s` uniform in `band` (or equal to `band.0`
/// when the band is a single value). Panics on an error
/// other than `TwistNotFound` / `NoSlip` and on a plan that misses its goal (by the
/// exact flow, and by DOP853 when `dop853`).
fn run(band: (f64, f64), cases: usize, seed: u64, dop853: bool) -> Tally {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut t = Tally::default();
    for case in 0..cases {
        let r_s = rng.random_range(0.1..2.0);
        let ratio = if band.0 < band.1 {
            rng.random_range(band.0..band.1)
        } else {
            band.0
        };
        let big_r = r_s * ratio;
        let centre = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let m = Sphere::new(centre, big_r).unwrap();
        let start = ball_state(
            &m,
            centre + unit_vector(&mut rng) * big_r,
            rotation(&mut rng),
        );
        let goal = ball_state(
            &m,
            centre + unit_vector(&mut rng) * big_r,
            rotation(&mut rng),
        );
        let surface = AnySurface::Sphere(m);
        let clock = Instant::now();
        let result = plan_rolling_sphere(
            &surface,
            r_s,
            &start,
            &goal,
            &Timing::StepDuration(1.0),
            &PlanOptions::default(),
        );
        let elapsed = clock.elapsed();
        match result {
            Ok(plan) => {
                t.time_planned += elapsed;
                t.planned += 1;
                let e = plan.verification.as_ref().unwrap().error.max();
                assert!(e < GOAL_TOL, "case {case} (ratio {ratio}): missed by {e}");
                t.worst_error = t.worst_error.max(e);
                t.most_turns = t.most_turns.max(plan.info.slip_turns.unwrap());
                t.largest_twist = t.largest_twist.max(plan.info.twist_angle.unwrap().abs());
                if dop853 {
                    let mode = VerifyMode::Integrate(default_integrator());
                    let v = verify_rolling_sphere(&surface, r_s, &plan, mode)
                        .unwrap()
                        .unwrap();
                    let e = v.error.max();
                    assert!(e < GOAL_TOL, "case {case} (ratio {ratio}): DOP853 {e}");
                    t.worst_dop853 = t.worst_dop853.max(e);
                }
            }
            Err(PlanError::TwistNotFound { .. }) => {
                t.time_failed += elapsed;
                t.twist_not_found += 1;
            }
            Err(PlanError::NoSlip { .. }) => {
                t.time_failed += elapsed;
                t.no_slip += 1;
            }
            Err(other) => panic!("case {case} (ratio {ratio}): undocumented error {other}"),
        }
    }
    let failed = t.twist_not_found + t.no_slip;
    let mean_ms = |d: Duration, k: usize| d.as_secs_f64() * 1e3 / k.max(1) as f64;
    eprintln!(
        "R_s/r_s in [{}, {}]: {cases} cases, planned {} ({:.2} %), TwistNotFound {}, \
         NoSlip {}; worst goal error {:.1e} (DOP853 {:.1e}); most slip turns {}, largest \
         |phi| {:.2}; mean time {:.3} ms planned (with verification), {:.3} ms failed",
        band.0,
        band.1,
        t.planned,
        100.0 * t.planned as f64 / cases as f64,
        t.twist_not_found,
        t.no_slip,
        t.worst_error,
        t.worst_dop853,
        t.most_turns,
        t.largest_twist,
        mean_ms(t.time_planned, t.planned),
        mean_ms(t.time_failed, failed),
    );
    t
}

/// Before the twist equation was solved as a slip condition with both midpoints, 6.2 %
/// of this band failed with `TwistNotFound`; now none of 20,000 cases does.
#[test]
fn small_ratio_band() {
    let t = run((1.05, 1.5), 300, 0x5401, true);
    assert_eq!(
        t.planned, 300,
        "TwistNotFound {}, NoSlip {}",
        t.twist_not_found, t.no_slip
    );
}

/// Exact rationals `R_s / r_s = q / p` leave only `p` contact angles per slip leg: the
/// twist windows beyond `|phi| <= 2 pi` are needed (for 6 % of the cases at 5/4).
/// At 6/5 the angles are multiples of `pi / 3` and some goals have no slip at all: a
/// typed `NoSlip`, never `TwistNotFound`.
#[test]
fn exact_rational_ratios() {
    for (ratio, seed) in [(1.25, 0x5405), (4.0 / 3.0, 0x5406), (1.5, 0x5407)] {
        let t = run((ratio, ratio), 60, seed, false);
        assert_eq!(t.planned, 60, "ratio {ratio}");
    }
    let t = run((1.2, 1.2), 60, 0x5408, false);
    assert_eq!(t.twist_not_found, 0);
    assert!(t.planned >= 55, "planned {} of 60", t.planned);
}

/// Measured: every one of the 2000 seeded cases of each band is planned; the worst goal
/// errors by the exact flow are 1.0e-12, 6.7e-12 and 2.9e-14 (test profile; 9.4e-12 at
/// most in release, docs/planners.md, "Limits and open items"). A `TwistNotFound` or
/// `NoSlip` here is a regression of the twist search; a worst error over 1e-10 (ten
/// times the largest measured, a hundredth of the goal tolerance) one of the plans'
/// accuracy.
#[test]
#[ignore = "2000 cases per band; run with --release --ignored --nocapture"]
fn bands() {
    for (band, seed) in [
        ((1.05, 1.5), 0x5402),
        ((1.5, 3.0), 0x5403),
        ((3.0, 20.0), 0x5404),
    ] {
        let t = run(band, 2000, seed, false);
        assert_eq!(
            (t.planned, t.twist_not_found, t.no_slip),
            (2000, 0, 0),
            "band {band:?}: planned, TwistNotFound, NoSlip"
        );
        assert!(
            t.worst_error < 1e-10,
            "band {band:?}: worst goal error {:e}",
            t.worst_error
        );
    }
}
