//! Brackets evaluated numerically from Taylor series along the flows
//! (`chaplygin_lie::numeric`) against the symbolic brackets compiled to a tape, at seeded
//! samples of the reference systems and of built-in systems.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::indexing_slicing)]

use chaplygin_lie::basis::bracket_from_text;
use chaplygin_lie::builtin::{
    Built, BuiltinRequest, BuiltinSystem, SurfaceSpec, build, sample_seed,
};
use chaplygin_lie::double_double::DoubleDouble;
use chaplygin_lie::numeric::{NumericFields, Word};
use chaplygin_lie::reference::{car_trailers, chained_10};
use chaplygin_lie::tape::Tape;

/// Every chain `ad_a^k b` (`a != b`, `k <= max_k`) and cross `[c, ad_a^k b]`
/// (`k < max_k`) of the letters.
fn words(letters: usize, max_k: usize) -> Vec<Word> {
    let mut out = Vec::new();
    for a in 0..letters {
        for b in (0..letters).filter(|&b| b != a) {
            for k in 0..=max_k {
                out.push(Word::Chain { a, b, k });
            }
            for c in 0..letters {
                for k in 0..max_k {
                    out.push(Word::Cross { c, a, b, k });
                }
            }
        }
    }
    out
}

/// The largest deviation of the numeric brackets from the symbolic ones over `samples`
/// seeded samples, relative to the largest component of each bracket (at least 1).
fn largest_deviation(built: &Built, max_k: usize, samples: u64) -> f64 {
    let system = &built.symbolic;
    let fields = NumericFields::new(system).unwrap();
    let n = fields.n();
    let names = fields.names().to_vec();
    let words = words(fields.letter_count(), max_k);
    let parameter = |name: &str| system.parameter(name);
    let symbolic: Vec<Tape> = words
        .iter()
        .map(|w| {
            let term = bracket_from_text(system, &w.label(&names)).unwrap();
            Tape::compile(&term.field, &system.state, &parameter).unwrap()
        })
        .collect();
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for i in 0..samples {
        let q = built.sampler.sample(sample_seed(3, i)).expect("samples");
        for (w, tape) in words.iter().zip(&symbolic) {
            let mut expected = vec![0.0; n];
            tape.eval(&q, &mut expected, &mut Vec::new());
            let got = match *w {
                Word::Chain { a, b, k } => {
                    let mut out = vec![0.0; (k + 1) * n];
                    fields.chains(a, b, &q, k, &mut out);
                    out[k * n..].to_vec()
                }
                Word::Cross { c, a, b, k } => {
                    let mut chain = vec![0.0; (k + 1) * n];
                    let mut cross = vec![0.0; (k + 1) * n];
                    fields.crosses((c, a, b), &q, k, &mut chain, &mut cross);
                    cross[k * n..].to_vec()
                }
            };
            let scale = expected.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
            for (g, e) in got.iter().zip(&expected) {
                worst = worst.max((g - e).abs() / scale);
                compared += 1;
            }
        }
    }
    assert!(compared > 0, "{}: nothing compared", built.system);
    worst
}

#[test]
fn numeric_brackets_equal_the_symbolic_ones_on_the_reference_systems() {
    // Chains up to ad^(n+1) (the car's generic degree n + 2) and crosses one shorter.
    // Tolerance 1e-12 of the bracket's size: both are f64 evaluations of the same
    // derivatives in different orders (the symbolic ones of brackets of up to 6 letters,
    // tens of thousands of instructions); measured: at most 3.1e-15 (the car with 4 trailers).
    for n in 1..=4 {
        let built = car_trailers(n).unwrap().built;
        let worst = largest_deviation(&built, n + 1, 5);
        assert!(worst < 1e-12, "car with {n} trailers: {worst:e}");
    }
    let built = chained_10().unwrap().built;
    let worst = largest_deviation(&built, 8, 5);
    assert!(worst < 1e-12, "chained form: {worst:e}");
}

#[test]
fn numeric_brackets_equal_the_symbolic_ones_on_built_in_systems() {
    // The rolling disk on the sphere (a drift, the letters g1, g2, f: chains such as
    // ad_f^2 g1, whose cross [g2, ad_f^2 g1] is the thesis's [g2,[f,[g1,f]]] up to sign)
    // and the knife edge on the torus, at 10 seeded samples each, to 1e-12 as above (measured 1.9e-15).
    for (system, surface, disk_radius) in [
        (
            BuiltinSystem::ROLLING_DISK,
            SurfaceSpec::sphere(1.0),
            Some(0.25),
        ),
        (
            BuiltinSystem::KNIFE_EDGE,
            SurfaceSpec::Torus {
                major_radius: 2.0,
                minor_radius: 1.0,
            },
            None,
        ),
    ] {
        let built = build(&BuiltinRequest {
            system,
            surface,
            disk_radius,
            ball_radius: None,
            depth: None,
        })
        .unwrap();
        let worst = largest_deviation(&built, 3, 10);
        assert!(worst < 1e-12, "{}: {worst:e}", built.system);
    }
}

#[test]
fn numeric_brackets_in_double_double_refine_the_f64_ones() {
    // The same code on DoubleDouble: within f64 rounding of the f64 values (1e-12 of the
    // largest component, the f64 evaluation's own error), at a seeded sample of the car
    // with 3 trailers, chains ad_g1^k g2 up to k = 4.
    let built = car_trailers(3).unwrap().built;
    let fields = NumericFields::new(&built.symbolic).unwrap();
    let n = fields.n();
    let q = built.sampler.sample(sample_seed(3, 0)).unwrap();
    let qd: Vec<DoubleDouble> = q.iter().map(|&x| DoubleDouble::from(x)).collect();
    let mut f = vec![0.0; 5 * n];
    let mut d = vec![DoubleDouble::from(0.0); 5 * n];
    fields.chains(0, 1, &q, 4, &mut f);
    fields.chains(0, 1, &qd, 4, &mut d);
    let scale = f.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    for (x, y) in f.iter().zip(&d) {
        assert!((x - y.hi()).abs() <= 1e-12 * scale, "{x} {}", y.hi());
    }
}
