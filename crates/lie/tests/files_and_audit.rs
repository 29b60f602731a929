//! User-defined systems from JSON, their errors, and the sweep: the shards of a sweep
//! draw exactly the samples of the unsharded one.

// Helpers shared by the tests abort on failure like the tests themselves.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::print_stdout)]

use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::audit::{AuditOptions, Worst, audit};
use chaplygin_lie::builtin::{BuiltinRequest, BuiltinSystem, SurfaceSpec, build};
use chaplygin_lie::rank::RankOptions;
use chaplygin_lie::spec::{SpecError, load_str};
use chaplygin_lie::sussmann::{Verdict, sussmann};

const HEISENBERG: &str = r#"{ "name": "heisenberg",
  "state": ["x", "y", "z"],
  "parameters": {"a": 1.0},
  "drift": ["0", "0", "0"],
  "controls": [["1", "0", "-a*y/2"], ["0", "1", "a*x/2"]],
  "sample": {"box": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}},
  "equilibrium": {"x": 0, "y": 0, "z": 0} }"#;

#[test]
fn heisenberg_from_json() {
    let loaded = load_str(HEISENBERG).expect("loads");
    let sys = &loaded.built.symbolic;
    let a = Analysis::lyndon(sys, 1).expect("compiles");
    // [g1, g2] = (0, 0, a): the parameter stays symbolic in the formula.
    let g1g2 = a
        .brackets()
        .iter()
        .find(|b| b.label == "[g1,g2]")
        .expect("in the basis");
    assert_eq!(g1g2.field[2].to_string(), "a");
    let r = a
        .rank_at(&[0.3, -0.1, 0.7], &RankOptions::default())
        .expect("rank");
    assert_eq!(r.summary.rank, 3);
    // Zero drift: no bad bracket is non-zero, the condition holds (as Chow gives).
    let q0 = loaded.equilibrium.clone().expect("equilibrium given");
    let s = sussmann(sys, &q0, 1, &RankOptions::default()).expect("runs");
    assert_eq!(s.verdict, Verdict::Holds);
}

#[test]
fn user_system_with_a_constraint_samples_on_q() {
    // The unicycle lifted to the unit circle (c, s) instead of an angle.
    let text = r#"{ "name": "unicycle", "state": ["x", "y", "c", "s"],
      "controls": [["c", "s", "0", "0"], ["0", "0", "-s", "c"]],
      "constraints": ["c^2 + s^2 - 1"],
      "sample": {"box": {"x": [-1, 1], "y": [-1, 1], "c": [-2, 2], "s": [-2, 2]}} }"#;
    let loaded = load_str(text).expect("loads");
    assert_eq!(loaded.built.symbolic.dimension, 3);
    let a = Analysis::lyndon(&loaded.built.symbolic, 1).expect("compiles");
    for i in 0..20 {
        let q = loaded
            .built
            .sampler
            .sample(1000 + i)
            .expect("projects onto Q");
        // Gauss-Newton converged to 1e-13 relative.
        assert!((q[2] * q[2] + q[3] * q[3] - 1.0).abs() < 1e-12);
        let r = a.rank_at(&q, &RankOptions::default()).expect("rank");
        assert_eq!((r.summary.tangent_dimension, r.summary.rank), (3, 3));
    }
}

#[test]
fn file_errors_name_the_field_and_position() {
    let err = |t: &str| load_str(t).err().map(|e| e.to_string()).unwrap_or_default();
    let bad_symbol = HEISENBERG.replace("a*x/2", "a*x/2 + w");
    assert!(
        err(&bad_symbol).starts_with("controls[1][2]: at position 8: unknown symbol `w`"),
        "{}",
        err(&bad_symbol)
    );
    let bad_dim = HEISENBERG.replace(r#"["1", "0", "-a*y/2"]"#, r#"["1", "0"]"#);
    assert!(
        matches!(load_str(&bad_dim), Err(SpecError::Dimension { ref field, expected: 3, found: 2 }) if field == "controls[0]")
    );
    let bad_parse = HEISENBERG.replace("-a*y/2", "-a*(y/2");
    assert!(
        err(&bad_parse).starts_with("controls[0][2]: at position 7: expected ')'"),
        "{}",
        err(&bad_parse)
    );
    let bad_box = HEISENBERG.replace(r#""z": [-1, 1]}"#, r#""w": [-1, 1]}"#);
    assert!(
        err(&bad_box).starts_with("sample.box: `w` is not a state"),
        "{}",
        err(&bad_box)
    );
    assert!(err("{ nope").starts_with("invalid JSON"));
}

#[test]
fn implicit_surface_matches_the_built_in_ellipsoid() {
    let implicit = build(&BuiltinRequest {
        system: BuiltinSystem::KNIFE_EDGE,
        surface: SurfaceSpec::Implicit {
            phi: "x1^2/4 + x2^2 + x3^2/0.25 - 1".into(),
            sample_box: Some([[-2.0, 2.0], [-1.0, 1.0], [-0.5, 0.5]]),
        },
        disk_radius: None,
        ball_radius: None,
        depth: None,
    })
    .expect("builds");
    let built = build(&BuiltinRequest {
        system: BuiltinSystem::KNIFE_EDGE,
        surface: SurfaceSpec::Ellipsoid {
            semi_axes: [2.0, 1.0, 0.5],
        },
        disk_radius: None,
        ball_radius: None,
        depth: None,
    })
    .expect("builds");
    let a = Analysis::lyndon(&implicit.symbolic, 1).expect("compiles");
    let b = Analysis::lyndon(&built.symbolic, 1).expect("compiles");
    for i in 0..20 {
        let q = built.sampler.sample(i).expect("sample");
        let (ra, rb) = (
            a.rank_at(&q, &RankOptions::default()),
            b.rank_at(&q, &RankOptions::default()),
        );
        let (ra, rb) = (ra.expect("rank"), rb.expect("rank"));
        for (x, y) in ra.singular_values.iter().zip(&rb.singular_values) {
            // Same phi, differentiated by the same jets in a different association.
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
    }
}

#[test]
fn shards_merged_equal_one_unsharded_run() {
    for (system, surface) in [
        (
            "knife_edge",
            SurfaceSpec::Torus {
                major_radius: 2.0,
                minor_radius: 1.0,
            },
        ),
        ("rolling_disk", SurfaceSpec::sphere(1.0)),
    ] {
        let built = build(&BuiltinRequest {
            system: system.parse().expect("a built-in system"),
            surface,
            disk_radius: None,
            ball_radius: None,
            depth: None,
        })
        .expect("builds");
        let base = AuditOptions {
            samples: 5000,
            seed: 11,
            ..AuditOptions::default()
        };
        let whole = audit(&built, &base, &|_| {}).expect("audit");
        assert_eq!(whole.samples + whole.failed_samples, 5000);
        assert_eq!(whole.rank_min, whole.dimension);
        let shards: Vec<_> = (0..3)
            .map(|i| {
                let options = AuditOptions {
                    shard: (i, 3),
                    ..base
                };
                audit(&built, &options, &|_| {}).expect("shard")
            })
            .collect();
        let mut next = 0;
        for s in &shards {
            assert_eq!(s.sample_range[0], next);
            next = s.sample_range[1];
        }
        assert_eq!(next, 5000);
        let sum =
            |f: fn(&chaplygin_lie::audit::Sweep) -> usize| shards.iter().map(f).sum::<usize>();
        assert_eq!(sum(|s| s.samples), whole.samples);
        assert_eq!(sum(|s| s.failed_samples), whole.failed_samples);
        assert_eq!(sum(|s| s.full_rank_count), whole.full_rank_count);
        let mut sketch = chaplygin_lie::sketch::QuantileSketch::new();
        for s in &shards {
            sketch.merge(&s.sketch);
        }
        assert_eq!(sketch, whole.sketch);
        assert_eq!(whole.margins, None);
        let worst = shards
            .iter()
            .map(|s| s.worst.clone())
            .fold(None, Worst::worse);
        assert_eq!(worst, whole.worst);
    }
}
