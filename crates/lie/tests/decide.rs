//! The two evaluation paths of the audit (`chaplygin_lie::decide`): which one each
//! reference system gets, and that both give the same verdicts.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::indexing_slicing)]

use chaplygin_lie::builtin::{
    Built, BuiltinRequest, BuiltinSystem, SurfaceSpec, build, sample_seed,
};
use chaplygin_lie::decide::{Decider, Path, PathChoice};
use chaplygin_lie::rank::{RankOptions, RankVerdict};
use chaplygin_lie::reference::{car_trailers, chained_10};

/// `count` seeded samples of `built` (seed 11) and their indices.
fn samples(built: &Built, count: u64) -> (Vec<f64>, Vec<usize>) {
    let mut points = Vec::new();
    let mut index = Vec::new();
    for i in 0..count {
        if built.sampler.sample_into(sample_seed(11, i), &mut points) {
            index.push(i as usize);
        }
    }
    (points, index)
}

#[test]
fn the_choice_follows_the_size_of_the_symbolic_graph() {
    let options = RankOptions::default();
    // The cars with 4-6 trailers at their depth: the Lyndon graph grows ~5x a depth, the
    // numeric chains are chosen and the Lyndon basis is not compiled.
    for n in 4..=6 {
        let built = car_trailers(n).unwrap().built;
        let decider = Decider::new(&built, built.depth, PathChoice::Auto, &options).unwrap();
        let basis = decider.numeric().expect("numeric path");
        // g1, g2 and ad_g1^k g2 for k = 1..n+1 (n + 3 = dim Q words), and a word more
        // where a selection point needed it.
        let words = basis.words().len();
        assert!(
            (n + 3..=n + 5).contains(&words),
            "{n}: {:?}",
            basis.labels()
        );
        assert_eq!(basis.labels()[2], "[g1,g2]", "{n}");
        assert!(!decider.lyndon_compiled(), "{n}");
    }
    // The chained form (polynomial fields: 11 nodes at every depth) keeps the tape, and so
    // do the built-in systems (constraints).
    let built = chained_10().unwrap().built;
    let decider = Decider::new(&built, built.depth, PathChoice::Auto, &options).unwrap();
    assert!(decider.numeric().is_none());
    assert!(decider.lyndon_compiled());
    let built = build(&BuiltinRequest {
        system: BuiltinSystem::ROLLING_DISK,
        surface: SurfaceSpec::sphere(1.0),
        disk_radius: Some(0.25),
        ball_radius: None,
        depth: None,
    })
    .unwrap();
    let decider = Decider::new(&built, built.depth, PathChoice::Auto, &options).unwrap();
    assert!(decider.numeric().is_none());
}

#[test]
fn both_paths_give_the_same_ranks_on_the_reference_systems() {
    // 300 seeded samples of the cars with 1-4 trailers and of the chained form, each
    // decided on the numeric words first and on the Lyndon tape alone: the same rank and
    // verdict at every sample (the numeric words lie in the Lyndon span, so a sample
    // full on them is full on the tape; the converse held at every sample here).
    let options = RankOptions::default();
    let mut systems: Vec<_> = (1..=4).map(|n| car_trailers(n).unwrap()).collect();
    systems.push(chained_10().unwrap());
    for loaded in systems {
        let built = loaded.built;
        let (points, index) = samples(&built, 300);
        assert_eq!(index.len(), 300, "{}", built.system);
        let run = |choice| {
            let decider = Decider::new(&built, built.depth, choice, &options).unwrap();
            let mut out = Vec::new();
            decider.decide(&points, &index, &options, &mut out).unwrap();
            out
        };
        let numeric = run(PathChoice::Numeric);
        let tape = run(PathChoice::Tape);
        assert_eq!((numeric.len(), tape.len()), (300, 300), "{}", built.system);
        let mut by_numeric = 0;
        for (a, b) in numeric.iter().zip(&tape) {
            assert_eq!(b.path, Path::Tape);
            assert_eq!(a.last.rank, b.last.rank, "{}", built.system);
            assert_eq!(a.last.verdict, b.last.verdict, "{}", built.system);
            if a.path != Path::Tape {
                by_numeric += 1;
                assert_eq!(a.last.verdict, RankVerdict::Full);
            } else {
                assert_eq!(a, b, "{}", built.system);
            }
        }
        // The numeric words decide almost every sample (the rest lie near the singular
        // set, where the tape decides them).
        assert!(by_numeric >= 295, "{}: {by_numeric} of 300", built.system);
    }
}
