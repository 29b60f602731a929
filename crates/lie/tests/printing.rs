//! The printed normal forms are true: each component of every bracket, printed by
//! `poly::Printer` and parsed back, evaluates to the compiled bracket at seeded samples
//! of `Q`; and they are short (`sin^2 + cos^2 = 1` applied, no rounding-level terms, no
//! 17-digit coefficients).

#![allow(
    clippy::indexing_slicing,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::print_stdout,
    clippy::panic
)]

use chaplygin_expr::parse::parse;
use chaplygin_lie::analysis::Analysis;
use chaplygin_lie::builtin::{BuiltinRequest, SurfaceSpec, build, sample_seed};
use chaplygin_lie::poly::{PrintOptions, Printer};
use chaplygin_lie::reference::car_trailers;
use chaplygin_lie::spec::load_str;

/// Tolerance of the round trip, relative to the largest component of the bracket at the
/// point (1 when smaller): the printed forms drop terms below `1e-12` of their largest
/// coefficient and round coefficients to 16 units of rounding, and a form sums up to a
/// few hundred terms of size up to ~100 at these samples.
const TOLERANCE: f64 = 1e-8;

/// Checks every bracket of `analysis` at `count` samples; returns the printed text.
fn round_trip(
    name: &str,
    analysis: &Analysis,
    parameters: &[(String, f64)],
    samples: &[Vec<f64>],
) -> String {
    let system = analysis.system();
    let n = system.state.len();
    let mut printer = Printer::new(PrintOptions::default());
    let mut all = String::new();
    let mut checked = 0;
    for (k, &i) in analysis.active().iter().enumerate() {
        let b = &analysis.brackets()[i];
        let parsed: Vec<_> = b
            .field
            .iter()
            .map(|c| {
                let (text, cut) = printer.form_string(c);
                assert_eq!(cut, 0);
                all.push_str(&text);
                all.push('\n');
                (
                    parse(&text).unwrap_or_else(|e| panic!("{name} {}: {text}: {e}", b.label)),
                    text,
                )
            })
            .collect();
        for q in samples {
            let (fields, _, _) = analysis.evaluate(q).expect("evaluates");
            let numeric = &fields[k * n..(k + 1) * n];
            let scale = numeric.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            for ((e, text), want) in parsed.iter().zip(numeric) {
                let value = |s: &str| {
                    system
                        .state
                        .iter()
                        .position(|x| x == s)
                        .map(|j| q[j])
                        .or_else(|| parameters.iter().find(|(p, _)| p == s).map(|(_, v)| *v))
                };
                let got = e.eval(&value).expect("every symbol has a value");
                assert!(
                    (got - want).abs() <= TOLERANCE * scale,
                    "{name} {}: printed {got}, compiled {want} at {q:?}: {text}",
                    b.label
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 0, "{name}: nothing checked");
    println!("{name}: {checked} values, {} bytes printed", all.len());
    all
}

fn builtin(system: &str, surface: SurfaceSpec, disk: Option<f64>, ball: Option<f64>) -> String {
    let request = BuiltinRequest {
        system: system.parse().expect("a built-in system"),
        surface,
        disk_radius: disk,
        ball_radius: ball,
        depth: None,
    };
    let built = build(&request).expect("builds");
    let analysis = Analysis::lyndon(&built.symbolic, built.depth).expect("analysis");
    let samples: Vec<Vec<f64>> = (0..20)
        .map(|i| built.sampler.sample(sample_seed(3, i)).expect("a sample"))
        .collect();
    let name = format!("{system} on {}", built.surface);
    round_trip(&name, &analysis, &built.symbolic.parameters, &samples)
}

/// Coefficients with 16 or more significant digits (`0.16000000000000003`).
fn long_numbers(text: &str) -> Vec<String> {
    text.split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter(|t| t.chars().filter(char::is_ascii_digit).count() >= 16)
        .map(str::to_owned)
        .collect()
}

#[test]
fn cars_with_trailers_round_trip_and_use_pythagoras() {
    for trailers in 1..=3 {
        let loaded = car_trailers(trailers).expect("shipped");
        let analysis =
            Analysis::lyndon(&loaded.built.symbolic, loaded.built.depth + 1).expect("analysis");
        let samples: Vec<Vec<f64>> = (0..20)
            .map(|i| {
                loaded
                    .built
                    .sampler
                    .sample(sample_seed(1, i))
                    .expect("a sample")
            })
            .collect();
        let text = round_trip(
            &format!("car with {trailers} trailers"),
            &analysis,
            &loaded.built.symbolic.parameters,
            &samples,
        );
        // Every pair is rewritten: no line holds both sin(u)^2 and cos(u)^2 of one u
        // in a term count that the identity would shorten; the simplest witness is
        // that `sin(u)^2 + cos(u)^2` never appears.
        assert!(!text.contains("^2 + cos("), "{text}");
        assert!(long_numbers(&text).is_empty(), "{:?}", long_numbers(&text));
    }
    // [g1,[g1,g2]] of the car with one trailer is -(sin^2 + cos^2) = -1.
    let loaded = car_trailers(1).expect("shipped");
    let analysis = Analysis::lyndon(&loaded.built.symbolic, 2).expect("analysis");
    let b = analysis
        .brackets()
        .iter()
        .find(|b| b.label == "[g1,[g1,g2]]")
        .expect("in the basis");
    let mut printer = Printer::default();
    assert_eq!(printer.field_string(&b.field).0, "(0, 0, 0, -1)");
}

#[test]
fn built_in_systems_round_trip_with_short_numbers() {
    let torus = SurfaceSpec::Torus {
        major_radius: 2.0,
        minor_radius: 1.0,
    };
    for (text, what) in [
        (
            builtin("rolling_disk", torus.clone(), Some(0.4), None),
            "rolling disk, torus",
        ),
        (
            builtin("rolling_disk", SurfaceSpec::sphere(1.0), Some(0.4), None),
            "rolling disk, sphere",
        ),
        (
            builtin("rolling_sphere", SurfaceSpec::sphere(1.0), None, Some(0.4)),
            "rolling sphere, sphere",
        ),
        (
            builtin("knife_edge", SurfaceSpec::sphere(1.0), None, None),
            "knife edge, sphere",
        ),
        (
            builtin("knife_edge", torus, None, None),
            "knife edge, torus",
        ),
    ] {
        assert!(
            long_numbers(&text).is_empty(),
            "{what}: {:?}",
            long_numbers(&text)
        );
    }
}

#[test]
fn a_system_file_with_parameters_round_trips() {
    let loaded = load_str(include_str!(
        "../../../examples/systems/car_one_trailer.json"
    ))
    .expect("loads");
    let analysis = Analysis::lyndon(&loaded.built.symbolic, 3).expect("analysis");
    let samples: Vec<Vec<f64>> = (0..20)
        .map(|i| {
            loaded
                .built
                .sampler
                .sample(sample_seed(2, i))
                .expect("a sample")
        })
        .collect();
    round_trip(
        "car_one_trailer",
        &analysis,
        &loaded.built.symbolic.parameters,
        &samples,
    );
}

#[test]
fn a_cut_form_says_how_many_terms_it_left_out() {
    let loaded = car_trailers(3).expect("shipped");
    let analysis = Analysis::lyndon(&loaded.built.symbolic, 5).expect("analysis");
    let mut printer = Printer::new(PrintOptions::with_max_terms(Some(3)));
    let mut one = Printer::new(PrintOptions::with_max_terms(Some(1)));
    let mut cut_forms = 0;
    for b in analysis.brackets() {
        for c in &b.field {
            let (text, cut) = printer.form_string(c);
            let full = Printer::default().form_string(c).0;
            if cut > 0 {
                cut_forms += 1;
                assert!(
                    text.ends_with(&format!(" ... (+{cut} more terms)")),
                    "{text}"
                );
                assert_eq!(one.form_string(c).1, cut + 2, "{full}");
            } else {
                assert_eq!(text, full);
            }
        }
    }
    assert!(cut_forms > 0);
}
