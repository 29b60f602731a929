//! The shipped reference systems (the car with n trailers, the chained form with 10
//! states): the audit's verdicts at their generic degree and their growth vectors.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::indexing_slicing)]

use chaplygin_lie::audit::{AuditOptions, audit};
use chaplygin_lie::reference::{car_trailers, chained_10};

/// The smallest `|cos|` of a hitch angle at a car state `(x, y, theta_0, .., theta_n)`:
/// near 0 the configuration is near the singular set (a hitch at a right angle).
fn min_hitch_cosine(q: &[f64]) -> f64 {
    q[2..]
        .windows(2)
        .map(|w| (w[0] - w[1]).cos().abs())
        .fold(1.0, f64::min)
}

#[test]
fn car_with_up_to_four_trailers_is_full_rank_after_the_recheck() {
    // 1000 seeded samples each (the 5 and 6 trailer cars are measured by
    // `cargo xtask bench-lie`, too slow for a debug test).
    for n in 1..=4 {
        let built = car_trailers(n).expect("ships").built;
        let options = AuditOptions {
            samples: 1000,
            ..AuditOptions::default()
        };
        let report = audit(&built, &options, &|_| {}).expect("runs");
        let v = &report.verdicts;
        assert_eq!(v.full + v.ambiguous + v.deficient, 1000, "{n}");
        assert_eq!(v.full_f64 + v.ambiguous_f64 + v.deficient_f64, 1000, "{n}");
        assert_eq!(v.rechecked, v.ambiguous_f64 + v.deficient_f64, "{n}");
        assert!(v.full >= 990, "{n}: {v:?}");
        assert_eq!(report.full_rank_count, v.full, "{n}");
        // Deficient samples of this controllable system lie near the singular set.
        for s in &v.deficient_samples {
            assert!(min_hitch_cosine(&s.state) < 0.05, "{n}: {s:?}");
        }
    }
}

#[test]
fn chained_form_is_full_rank_everywhere_in_f64() {
    let built = chained_10().expect("ships").built;
    let options = AuditOptions {
        samples: 300,
        ..AuditOptions::default()
    };
    let report = audit(&built, &options, &|_| {}).expect("runs");
    assert_eq!(report.depth, 8);
    assert_eq!(
        (report.verdicts.full_f64, report.verdicts.rechecked),
        (300, 0)
    );
}

#[test]
fn a_dependent_bracket_set_on_a_constrained_q_stays_deficient() {
    // Equal radii: the ball's attitude is a function of the contact point, rank 2 of 5 at
    // every sample. f64 samples are on Q only to rounding and off Q the brackets are not
    // dependent. The audit rechecks the constrained samples f64 finds ambiguous, not
    // these (deficient); the double-double evaluation projects a sample onto Q first,
    // and there the rank stays deficient.
    use chaplygin_lie::builtin::{BuiltinRequest, BuiltinSystem, SurfaceSpec, build};
    let built = build(&BuiltinRequest {
        system: BuiltinSystem::ROLLING_SPHERE,
        surface: SurfaceSpec::sphere(1.0),
        disk_radius: None,
        ball_radius: Some(1.0),
        depth: None,
    })
    .expect("builds");
    let options = AuditOptions {
        samples: 40,
        ..AuditOptions::default()
    };
    let sweep = audit(&built, &options, &|_| {}).expect("runs");
    assert!(sweep.rank_max < sweep.dimension);
    assert_eq!(
        (
            sweep.verdicts.rechecked,
            sweep.verdicts.full,
            sweep.verdicts.deficient
        ),
        (0, 0, 40)
    );
    let analysis =
        chaplygin_lie::analysis::Analysis::lyndon(&built.symbolic, built.depth).expect("analysis");
    let q = built
        .sampler
        .sample(chaplygin_lie::builtin::sample_seed(0, 0))
        .expect("a sample");
    let wide = analysis
        .rank_at_double_double(&q, &chaplygin_lie::rank::RankOptions::default())
        .expect("rank");
    assert!(wide.rank < sweep.dimension, "{wide:?}");
    assert_eq!(
        sweep.verdicts.deficient_f64 + sweep.verdicts.ambiguous_f64,
        40
    );
}

#[test]
fn a_constrained_sample_that_f64_finds_ambiguous_is_rechecked_in_the_sweep() {
    // Two fields tangent to the cylinder x^2 + y^2 = 1 at an angle of about 1e-10: the
    // equilibrated margin is ~1e-10, between the ambiguity floor 1e-14 and the tolerance
    // 1e-8, so f64 leaves every sample ambiguous; projected onto Q and evaluated in
    // double-double the pair is independent (margin far above 1e-8 * 2^-52).
    let text = r#"{"name": "slanted", "state": ["x", "y", "z"],
        "controls": [["-y", "x", "0"], ["-y", "x", "0.0000000001"]],
        "constraints": ["x^2 + y^2 - 1"], "depth": 0}"#;
    let built = chaplygin_lie::spec::load_str(text).expect("loads").built;
    let options = AuditOptions {
        samples: 20,
        ..AuditOptions::default()
    };
    let v = audit(&built, &options, &|_| {}).expect("runs").verdicts;
    assert_eq!(
        (v.ambiguous_f64, v.rechecked, v.full),
        (20, 20, 20),
        "{v:?}"
    );
}

#[test]
fn double_double_rechecks_in_groups_equal_each_point_alone() {
    use chaplygin_lie::analysis::{Analysis, WIDE_LANES};
    use chaplygin_lie::builtin::{BuiltinRequest, BuiltinSystem, SurfaceSpec, build, sample_seed};
    use chaplygin_lie::rank::RankOptions;
    let options = RankOptions::default();
    // The car with 3 trailers (no constraints: groups of WIDE_LANES, then a partial
    // group) and the knife edge on a sphere (constraints: each point projected alone).
    let sphere = build(&BuiltinRequest {
        system: BuiltinSystem::KNIFE_EDGE,
        surface: SurfaceSpec::sphere(1.0),
        disk_radius: None,
        ball_radius: None,
        depth: None,
    })
    .expect("builds");
    for built in [car_trailers(3).expect("ships").built, sphere] {
        let analysis = Analysis::lyndon(&built.symbolic, built.depth).expect("compiles");
        let points: Vec<Vec<f64>> = (0..2 * WIDE_LANES as u64 + 3)
            .map(|i| built.sampler.sample(sample_seed(17, i)).expect("samples"))
            .collect();
        let refs: Vec<&[f64]> = points.iter().map(Vec::as_slice).collect();
        let many = analysis.rank_many_double_double(&refs, &options);
        assert_eq!(many.len(), refs.len(), "{}", built.system);
        for (q, r) in refs.iter().zip(&many) {
            let alone = analysis.rank_at_double_double(q, &options);
            assert_eq!(r, &alone, "{} at {q:?}", built.system);
            assert!(alone.is_ok());
        }
    }
}
