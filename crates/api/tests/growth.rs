//! `growth`: the growth vector at a point, the degree of nonholonomy and whether the
//! point is regular, on the car with trailers (generic degree n + 2, one more at a hitch
//! at a right angle) and the chained form (regular everywhere); and the growth in the
//! audit, merged exactly across shards.

#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use chaplygin_api::audit::{AuditOptions, AuditRequest, Shard, System, merge, run};
use chaplygin_api::brackets::load;
use chaplygin_api::growth::{Options, growth};
use chaplygin_lie::reference::{CHAINED_10, car_trailers_text};

fn options(at: Option<&str>, samples: usize) -> Options {
    let mut o = Options::default();
    o.common.at = at.map(|a| a.parse().expect("point"));
    o.samples = Some(samples);
    o.seed = 3;
    o
}

#[test]
fn the_car_with_n_trailers_has_degree_n_plus_2_at_a_regular_point() {
    for n in 1..=4 {
        let spec = load(car_trailers_text(n).unwrap(), "car.json").expect("loads");
        // Every hitch angle 0.2: far from the singular set |hitch| = pi/2.
        let at: Vec<String> = (0..=n)
            .map(|i| format!("theta{i}={}", 0.2 * i as f64))
            .collect();
        let report = growth(&spec, &options(Some(&at.join(",")), 30)).expect("runs");
        let expected: Vec<usize> = (2..=n + 3).collect();
        assert_eq!(report.growth.ranks, expected, "{n}: {report}");
        assert_eq!(report.growth.degree, Some(n + 2));
        assert_eq!(report.generic.generic, expected);
        assert_eq!(report.generic.generic_degree, Some(n + 2));
        assert!(report.regular, "{report}");
        let text = report.to_string();
        assert!(
            text.contains(&format!("degree of nonholonomy {}", n + 2)),
            "{text}"
        );
        assert!(text.contains("regular point"), "{text}");
    }
}

#[test]
fn a_hitch_at_a_right_angle_is_not_regular() {
    let spec = load(car_trailers_text(2).unwrap(), "car_2.json").expect("loads");
    let mut o = options(Some("theta0=0.3,theta1=-1.2707963267948966,theta2=0.1"), 30);
    o.max_depth = Some(4);
    let report = growth(&spec, &o).expect("runs");
    assert_eq!(report.growth.ranks, vec![2, 3, 4, 4, 5]);
    assert_eq!(report.growth.degree, Some(5));
    assert_eq!(report.generic.generic, vec![2, 3, 4, 5, 5]);
    assert!(!report.regular);
    let text = report.to_string();
    assert!(
        text.contains("not a regular point: the generic growth vector is (2, 3, 4, 5, 5)"),
        "{text}"
    );
    let json = serde_json::to_value(&report).expect("ser");
    assert_eq!(json["growth"]["degree"], 5);
    assert_eq!(json["regular"], false);
    assert_eq!(json["generic"]["generic_degree"], 4);
}

#[test]
fn the_chained_form_is_regular_with_degree_9() {
    let spec = load(CHAINED_10, "chained_10.json").expect("loads");
    let report = growth(&spec, &options(None, 20)).expect("runs");
    assert_eq!(report.growth.ranks, (2..=10).collect::<Vec<_>>());
    assert_eq!(report.growth.degree, Some(9));
    assert!(report.regular);
    assert_eq!(report.generic.non_generic_count, 0);
}

#[test]
fn bad_options_name_the_option() {
    let spec = load(car_trailers_text(1).unwrap(), "car.json").expect("loads");
    let err = growth(&spec, &options(Some("phi=1"), 5)).unwrap_err();
    assert!(err.to_string().contains("`phi` is not a state"), "{err}");
    let err = growth(&spec, &options(None, 0)).unwrap_err();
    assert!(err.to_string().contains("--samples"), "{err}");
    let mut o = options(None, 5);
    o.max_depth = Some(40);
    let err = growth(&spec, &o).unwrap_err().to_string();
    assert!(err.contains("--max-depth") && err.contains("Witt"), "{err}");
}

#[test]
fn the_audit_growth_histogram_merges_exactly() {
    // The car with 3 trailers: generic degree 5; the non-generic samples are listed by
    // their seeded index, and three shards merge to the unsharded run.
    let system =
        System::from_json_text(car_trailers_text(3).unwrap(), Some("car_3.json")).expect("builds");
    let opts = |shard: (usize, usize)| {
        let mut o = AuditOptions::default();
        o.samples = 600;
        o.seed = 5;
        o.growth = true;
        o.shard = Shard {
            index: shard.0,
            count: shard.1,
        };
        o
    };
    let whole = run(&AuditRequest::new(vec![system.clone()], opts((0, 1)))).expect("runs");
    let g = whole.rows[0].growth.clone().expect("growth asked for");
    assert_eq!(g.generic, vec![2, 3, 4, 5, 6]);
    assert_eq!(g.generic_degree, Some(5));
    assert_eq!(g.samples, 600);
    let histogram: usize = g.degrees.iter().map(|(_, c)| c).sum();
    assert_eq!(histogram, 600);
    assert!(g.non_generic.len() <= g.non_generic_count);
    assert!(
        whole
            .to_string()
            .contains("generic growth vector (2, 3, 4, 5, 6)")
    );
    let shards: Vec<_> = (0..3)
        .map(|i| {
            let r = run(&AuditRequest::new(vec![system.clone()], opts((i, 3)))).expect("shard");
            serde_json::from_str(&serde_json::to_string(&r).expect("ser")).expect("de")
        })
        .collect();
    let merged = merge(&shards).expect("merges");
    assert_eq!(merged.rows[0].growth, whole.rows[0].growth);
    // Without the option there is no growth in the row, nor in its JSON.
    let mut plain = opts((0, 1));
    plain.growth = false;
    let report = run(&AuditRequest::new(vec![system], plain)).expect("runs");
    assert!(report.rows[0].growth.is_none());
    let json = serde_json::to_value(&report).expect("ser");
    assert!(json["rows"][0].get("growth").is_none());
}
