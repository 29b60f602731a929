//! The dynamic extensions of the knife edge and the rolling sphere: accessibility rank at
//! seeded samples of `Q` (moving and at rest) and Sussmann's check at rest.

#![allow(
    clippy::indexing_slicing,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::print_stdout,
    clippy::panic
)]

use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::builtin::{BuiltinRequest, SurfaceSpec, build, sample_seed};
use chaplygin_lie::rank::RankOptions;
use chaplygin_lie::sussmann::{Verdict, sussmann};

fn request(system: &str, surface: SurfaceSpec, depth: Option<usize>) -> BuiltinRequest {
    BuiltinRequest {
        system: system.parse().expect("a built-in system"),
        surface,
        disk_radius: None,
        ball_radius: system.starts_with("rolling_sphere").then_some(0.5),
        depth,
    }
}

/// The ranks at `count` seeded samples, split into (moving, at rest).
fn ranks(req: &BuiltinRequest, count: u64) -> (Vec<usize>, Vec<usize>, usize) {
    let built = build(req).expect("built-in system builds");
    let t = std::time::Instant::now();
    let analysis = Analysis::lyndon(&built.symbolic, built.depth).expect("analysis");
    let n = built.symbolic.state.len();
    let (mut moving, mut rest) = (Vec::new(), Vec::new());
    for i in 0..count {
        let q = built.sampler.sample(sample_seed(7, i)).expect("projects");
        let rank = analysis
            .rank_at(&q, &RankOptions::default())
            .expect("rank")
            .summary
            .rank;
        let at_rest = q[n - 2] == 0.0 && q[n - 1] == 0.0;
        if at_rest { &mut rest } else { &mut moving }.push(rank);
    }
    println!(
        "{} on {}: depth {}, {:.2?}",
        built.system,
        built.surface,
        built.depth,
        t.elapsed()
    );
    (moving, rest, n)
}

#[test]
fn knife_edge_dynamic_has_rank_5_everywhere() {
    for surface in [
        SurfaceSpec::plane(),
        SurfaceSpec::sphere(1.0),
        SurfaceSpec::Hyperboloid { waist: 1.0 },
        SurfaceSpec::Torus {
            major_radius: 2.0,
            minor_radius: 1.0,
        },
    ] {
        let (moving, rest, _) = ranks(&request("knife_edge_dynamic", surface, None), 24);
        assert!(!moving.is_empty() && !rest.is_empty());
        assert!(
            moving.iter().chain(&rest).all(|r| *r == 5),
            "{moving:?} {rest:?}"
        );
    }
}

/// The framed ball with its rates: `dim Q = 8`. On the plane the transported frame is
/// constant, so the brackets span the 7 dimensions of `M x SO(3) x R^2` (the frame angle
/// is a first integral); on a sphere of twice the ball's radius the frame's holonomy adds
/// the eighth when the ball moves, while at rest depth 5 reaches 7.
#[test]
fn rolling_sphere_dynamic_has_rank_7_on_the_plane_and_8_moving_on_a_sphere() {
    let (moving, rest, _) = ranks(
        &request("rolling_sphere_dynamic", SurfaceSpec::plane(), None),
        12,
    );
    assert!(!moving.is_empty() && !rest.is_empty());
    assert!(
        moving.iter().chain(&rest).all(|r| *r == 7),
        "{moving:?} {rest:?}"
    );
    let (moving, rest, _) = ranks(
        &request("rolling_sphere_dynamic", SurfaceSpec::sphere(1.0), None),
        12,
    );
    assert!(!moving.is_empty() && !rest.is_empty());
    assert!(moving.iter().all(|r| *r == 8), "{moving:?}");
    assert!(rest.iter().all(|r| *r == 7), "{rest:?}");
}

/// Sussmann's condition at rest (the first seeded sample at rest): it holds for the knife
/// edge with dynamic extension on every surface tried; for the ball on the plane the
/// good brackets reach the 7 dimensions of the frame's leaf only.
#[test]
fn sussmann_at_rest() {
    for (system, surface) in [
        ("knife_edge_dynamic", SurfaceSpec::plane()),
        ("knife_edge_dynamic", SurfaceSpec::sphere(1.0)),
        (
            "knife_edge_dynamic",
            SurfaceSpec::Torus {
                major_radius: 2.0,
                minor_radius: 1.0,
            },
        ),
        ("rolling_sphere_dynamic", SurfaceSpec::plane()),
    ] {
        let built = build(&request(system, surface, None)).expect("builds");
        let n = built.symbolic.state.len();
        let rest = (0..64)
            .filter_map(|i| built.sampler.sample(sample_seed(3, i)))
            .find(|q| q[n - 2] == 0.0 && q[n - 1] == 0.0)
            .expect("one sample in four is at rest");
        let report = sussmann(&built.symbolic, &rest, built.depth, &RankOptions::default())
            .expect("an equilibrium on Q");
        println!(
            "{} on {}: rank {} of {}, good rank {}, {} bad, {}: {}",
            built.system,
            built.surface,
            report.accessibility_rank,
            report.dimension,
            report.good_rank,
            report.bad.len(),
            report.verdict,
            report.explanation
        );
        assert_eq!(report.drift_norm, 0.0);
        if system == "knife_edge_dynamic" {
            assert_eq!(report.verdict, Verdict::Holds, "{}", report.explanation);
        } else {
            // The frame angle is not reached on the plane: nothing to show.
            assert_eq!((report.good_rank, report.verdict), (7, Verdict::NotShown));
        }
    }
}

/// `rank_at` at depth 2 on the unit sphere converges at every sample, moving and at
/// rest (it was seen returning `NotConverged`: exactly dependent brackets left a column
/// of squared norm ~1e-310 whose Jacobi angle overflowed).
#[test]
fn knife_edge_dynamic_depth_2_on_the_sphere_converges() {
    let req = request("knife_edge_dynamic", SurfaceSpec::sphere(1.0), Some(2));
    let built = build(&req).expect("built-in system builds");
    let analysis = Analysis::lyndon(&built.symbolic, 2).expect("analysis");
    let n = built.symbolic.state.len();
    let mut at_rest = 0;
    for i in 0..400 {
        let q = built.sampler.sample(sample_seed(0, i)).expect("projects");
        if q[n - 2] == 0.0 && q[n - 1] == 0.0 {
            at_rest += 1;
        }
        let report = analysis
            .rank_at(&q, &RankOptions::default())
            .unwrap_or_else(|e| panic!("sample {i}: {e}"));
        assert!(report.summary.rank <= 5, "sample {i}");
    }
    assert!(at_rest > 0, "no sample at rest");
}
