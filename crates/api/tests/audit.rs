//! The audit's contract: every row names its system, surface and parameters; the shards
//! of every built-in row merge to the unsharded run bit for bit (apart from timing); the
//! merge refuses what does not tile or does not belong together; bad requests and
//! options are one-line errors that name the field and the value.

#![allow(
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use chaplygin_api::audit::{
    AuditOptions, AuditReport, AuditRequest, AuditRow, Shard, SweepGrid, System, merge,
    plot_parameter, reports_by_point, run, series,
};
use serde_json::{Value, json};

fn options(samples: usize, shard: (usize, usize)) -> AuditOptions {
    let mut o = AuditOptions::default();
    o.samples = samples;
    o.seed = 11;
    o.shard = Shard {
        index: shard.0,
        count: shard.1,
    };
    o
}

/// The report as JSON text with the timings zeroed: equal text is equal bits
/// (serde_json writes the shortest round-trip form of every float).
fn without_timing(report: &AuditReport) -> String {
    let mut v = serde_json::to_value(report).expect("serialises");
    for row in v["rows"].as_array_mut().expect("rows") {
        for key in ["seconds", "samples_per_second", "eval_seconds"] {
            row[key] = json!(0);
        }
    }
    v.to_string()
}

/// Through JSON text, as the files are.
fn round_trip(report: &AuditReport) -> AuditReport {
    serde_json::from_str(&serde_json::to_string(report).expect("ser")).expect("de")
}

#[test]
fn shards_of_every_builtin_row_merge_to_the_unsharded_run() {
    let systems = System::defaults().expect("the default set builds");
    assert_eq!(systems.len(), 19);
    // 600 samples: every system draws full chunks and a partial one in every shard.
    let whole = run(&AuditRequest::new(systems.clone(), options(600, (0, 1)))).expect("runs");
    assert_eq!(whole.rows.len(), systems.len());
    let shards: Vec<AuditReport> = (0..3)
        .map(|i| {
            round_trip(
                &run(&AuditRequest::new(systems.clone(), options(600, (i, 3)))).expect("shard"),
            )
        })
        .collect();
    // Given in any order.
    let shuffled = [shards[2].clone(), shards[0].clone(), shards[1].clone()];
    let merged = merge(&shuffled).expect("merges");
    assert_eq!(without_timing(&merged), without_timing(&whole));
    // An unsharded report, and a single 0/1 shard, merge to themselves.
    assert_eq!(merge(&[round_trip(&whole)]).expect("merges"), whole);
    let mut kept = options(600, (0, 1));
    kept.keep_margins = true;
    let single = run(&AuditRequest::new(systems.clone(), kept)).expect("runs");
    assert_eq!(
        without_timing(&merge(std::slice::from_ref(&single)).expect("merges")),
        without_timing(&single)
    );
    // Shards that keep their margins merge to the margins of the whole run.
    let kept_shards: Vec<AuditReport> = (0..3)
        .map(|i| {
            let mut o = options(600, (i, 3));
            o.keep_margins = true;
            run(&AuditRequest::new(systems.clone(), o)).expect("shard")
        })
        .collect();
    assert_eq!(
        without_timing(&merge(&kept_shards).expect("merges")),
        without_timing(&single)
    );
    // A missing shard is an error, not a silent partial report.
    let err = merge(&shards[..2]).unwrap_err().to_string();
    assert!(err.contains("do not tile 0..600"), "{err}");
    // A shard given twice overlaps.
    let twice = [
        shards[0].clone(),
        shards[0].clone(),
        shards[1].clone(),
        shards[2].clone(),
    ];
    let err = merge(&twice).unwrap_err().to_string();
    assert!(err.contains("covers 0..200"), "{err}");
}

#[test]
fn every_row_carries_its_parameters_and_no_two_default_rows_read_alike() {
    let report = run(&AuditRequest::new(
        System::defaults().expect("builds"),
        options(40, (0, 1)),
    ))
    .expect("runs");
    let sphere_rows: Vec<&AuditRow> = report
        .rows
        .iter()
        .filter(|r| r.system == "rolling_sphere" && r.surface == "sphere(R=1)")
        .collect();
    assert_eq!(sphere_rows.len(), 2);
    for (row, ball) in sphere_rows.iter().zip([0.5, 1.0]) {
        assert_eq!(row.parameters["ball_radius"], json!(ball));
        assert_eq!(row.parameters["sphere_radius"], json!(1.0));
        assert_eq!(row.parameters["sphere_center"], json!([0.0, 0.0, 0.0]));
    }
    // The equal-radius ball is the one that is not full rank.
    assert_eq!(sphere_rows[0].rank_min, sphere_rows[0].dimension);
    assert!(sphere_rows[1].rank_max < sphere_rows[1].dimension);
    let disk = report
        .rows
        .iter()
        .find(|r| r.system == "rolling_disk")
        .expect("a disk row");
    assert_eq!(disk.parameters["disk_radius"], json!(0.25));
    let table = report.to_string();
    let lines: Vec<&str> = table
        .lines()
        .skip(2)
        .filter(|l| l.starts_with('|'))
        .collect();
    assert_eq!(lines.len(), report.rows.len());
    // The two rows that are rank deficient by the mathematics keep their verdict and
    // say why, in a note under the table; no other row has one.
    for (row, note) in [
        ("| rolling_sphere_dynamic | plane |", "first integral"),
        (
            "| rolling_sphere | sphere(R=1) | ball_radius=1 |",
            "as large as the sphere",
        ),
    ] {
        let line = lines.iter().find(|l| l.starts_with(row)).expect(row);
        let n = line
            .split("**NOT FULL** (expected: note ")
            .nth(1)
            .and_then(|t| t.split(')').next())
            .expect(row);
        let text = table
            .lines()
            .find(|l| l.starts_with(&format!("Note {n}: ")))
            .expect("the note");
        assert!(text.contains(note), "{text}");
    }
    assert_eq!(table.matches("(expected: note").count(), 2, "{table}");
    for (i, a) in lines.iter().enumerate() {
        // The row without its measured numbers (dim onwards).
        let name = |l: &str| l.split('|').take(4).collect::<Vec<_>>().join("|");
        for b in lines.iter().skip(i + 1) {
            assert_ne!(name(a), name(b), "two rows read alike:\n{table}");
        }
    }
    assert!(
        table.contains("| rolling_sphere | sphere(R=1) | ball_radius=1 |"),
        "{table}"
    );
    assert!(
        table.contains("| knife_edge | torus(R=2, r=1) | - |"),
        "{table}"
    );
}

#[test]
fn a_user_system_and_an_implicit_surface_name_their_parameters() {
    let heisenberg = r#"{"name": "heisenberg", "state": ["x", "y", "z"], "parameters": {"a": 2},
        "controls": [["1", "0", "-a*y/2"], ["0", "1", "a*x/2"]]}"#;
    let user = System::from_json_text(heisenberg, Some("h.json")).expect("loads");
    let implicit = System::from_json_text(
        r#"{"system": "knife_edge", "surface": {"type": "implicit", "phi": "x3 - 0.3*x1^2",
            "sample_box": [[-1, 1], [-1, 1], [-1, 1]]}}"#,
        Some("i.json"),
    )
    .expect("loads");
    let report = run(&AuditRequest::new(
        vec![user, implicit],
        options(64, (0, 1)),
    ))
    .expect("runs");
    let v = serde_json::to_value(&report).expect("ser");
    assert_eq!(v["rows"][0]["parameters"], json!({"a": 2.0}));
    assert_eq!(v["rows"][0]["spec"], json!("h.json"));
    assert_eq!(
        v["rows"][1]["parameters"]["implicit_phi"],
        json!("x3 - 0.3*x1^2")
    );
    assert_eq!(
        v["rows"][1]["parameters"]["implicit_sample_box"],
        json!([[-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0]])
    );
    let table = report.to_string();
    assert!(
        table.contains("| heisenberg (h.json) | - | a=2 |"),
        "{table}"
    );
    assert!(
        table.contains("| knife_edge (i.json) | implicit(x3 - 0.3*x1^2) | implicit_sample_box=[[-1, 1], [-1, 1], [-1, 1]] |"),
        "{table}"
    );
}

#[test]
fn merge_refuses_rows_that_do_not_belong_together() {
    let one = |ball: f64, shard: (usize, usize), seed: u64| {
        let system = System::from_value(
            json!({"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": ball}),
            "spec",
            None,
        )
        .expect("builds");
        let mut o = options(100, shard);
        o.seed = seed;
        run(&AuditRequest::new(vec![system], o)).expect("runs")
    };
    let a = one(1.0, (0, 2), 0);
    // The second half of another ball.
    let err = merge(&[a.clone(), one(0.5, (1, 2), 0)])
        .unwrap_err()
        .to_string();
    assert!(err.contains("do not tile 0..100"), "{err}");
    assert!(err.contains("parameters differ"), "{err}");
    assert!(err.contains("ball_radius=0.5"), "{err}");
    // Another seed.
    let err = merge(&[a.clone(), one(1.0, (1, 2), 3)])
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("reports[1].rows[0].seed: "), "{err}");
    assert!(err.contains("3 where reports[0].rows[0] has 0"), "{err}");
    // The margins themselves only when every shard kept them: the sketch is enough.
    let merged = merge(&[a.clone(), one(1.0, (1, 2), 0)]).expect("merges");
    assert_eq!(merged.rows[0].margins, None);
    assert_eq!(merged.rows[0].margin_sketch.count(), 100);
    // Nothing to merge.
    let err = merge(&[]).unwrap_err().to_string();
    assert!(err.contains("no report"), "{err}");
    let err = merge(&[AuditReport::new(Vec::new())])
        .unwrap_err()
        .to_string();
    assert!(err.contains("no rows"), "{err}");
    // The two halves of one ball merge.
    let merged = merge(&[one(1.0, (1, 2), 0), a]).expect("merges");
    assert_eq!(merged.rows[0].sample_range, [0, 100]);
}

/// A shard whose margin sketch has another bucket mapping (or none: the logarithmic
/// mapping of earlier builds) is refused when read (as `audit-merge` reads its files),
/// naming the field and both values, so that no buckets of two mappings are added.
#[test]
fn reports_of_another_sketch_mapping_are_refused() {
    let system = System::from_value(
        json!({"system": "knife_edge", "surface": {"type": "torus"}}),
        "spec",
        None,
    )
    .expect("builds");
    let report = run(&AuditRequest::new(vec![system], options(50, (0, 2)))).expect("runs");
    let mut v = serde_json::to_value(&report).expect("serialises");
    assert_eq!(
        v["rows"][0]["margin_sketch"]["mapping"],
        json!("cubic-log2")
    );
    let read = |v: &Value| serde_json::from_str::<AuditReport>(&v.to_string());
    assert_eq!(read(&v).expect("reads"), report);
    v["rows"][0]["margin_sketch"]["mapping"] = json!("log");
    let err = read(&v).unwrap_err().to_string();
    assert!(
        err.contains(r#"mapping "log" is not this build's "cubic-log2""#),
        "{err}"
    );
    let sketch = v["rows"][0]["margin_sketch"]
        .as_object_mut()
        .expect("an object");
    sketch.remove("mapping");
    let err = read(&v).unwrap_err().to_string();
    assert!(err.contains("no mapping"), "{err}");
    assert!(err.contains("cubic-log2"), "{err}");
}

/// Read by the api's reader (`AuditReport::from_json_text`), a report whose margin sketch
/// has another mapping, none, or another relative error gives the typed
/// `ApiError::Sketch`: the report, the row's field, and the sketch's refusal with the
/// stored value and this build's; a good report reads back equal.
#[test]
fn reading_a_report_of_another_sketch_mapping_gives_the_typed_error() {
    use chaplygin_api::ApiError;
    use chaplygin_lie::sketch::{MAPPING, RELATIVE_ERROR, StoredSketchError};
    let systems = ["torus", "sphere"].map(|surface| {
        System::from_value(
            json!({"system": "knife_edge", "surface": {"type": surface}}),
            "spec",
            None,
        )
        .expect("builds")
    });
    let report = run(&AuditRequest::new(systems.to_vec(), options(50, (0, 1)))).expect("runs");
    let v = serde_json::to_value(&report).expect("serialises");
    let read = |v: &Value| AuditReport::from_json_text(&v.to_string(), "shard.json");
    assert_eq!(read(&v).expect("reads"), report);
    let mut other = v.clone();
    other["rows"][1]["margin_sketch"]["mapping"] = json!("log");
    let err = read(&other).unwrap_err();
    assert_eq!(
        err,
        ApiError::Sketch {
            report: "shard.json".into(),
            field: "rows[1].margin_sketch.mapping".into(),
            error: StoredSketchError::Mapping {
                found: Some("log".into()),
                expected: MAPPING,
            },
        }
    );
    assert_eq!(err.field(), Some("rows[1].margin_sketch.mapping"));
    assert_eq!(
        err.to_string(),
        r#"shard.json: rows[1].margin_sketch.mapping: mapping "log" is not this build's "cubic-log2": its buckets differ"#
    );
    let mut none = v.clone();
    none["rows"][0]["margin_sketch"]
        .as_object_mut()
        .expect("an object")
        .remove("mapping");
    let err = read(&none).unwrap_err();
    assert!(
        matches!(
            &err,
            ApiError::Sketch {
                field,
                error: StoredSketchError::Mapping { found: None, expected },
                ..
            } if field == "rows[0].margin_sketch.mapping" && *expected == "cubic-log2"
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("no mapping"), "{err}");
    let mut coarse = v.clone();
    coarse["rows"][0]["margin_sketch"]["relative_error"] = json!(0.01);
    assert!(
        matches!(
            read(&coarse),
            Err(ApiError::Sketch {
                error: StoredSketchError::RelativeError { found, expected },
                ..
            }) if found == 0.01 && expected == RELATIVE_ERROR
        ),
        "{:?}",
        read(&coarse)
    );
    // Anything else malformed is the reader's usual error, naming the file and the field.
    let mut bad = v;
    bad["rows"][0]["samples"] = json!("many");
    let err = read(&bad).unwrap_err();
    assert!(matches!(err, ApiError::Invalid { .. }), "{err:?}");
    assert!(err.to_string().starts_with("shard.json: "), "{err}");
}

#[test]
fn bad_systems_name_the_field_and_the_value() {
    let err = |text: &str| {
        System::from_json_text(text, Some("s.json"))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    for (text, says) in [
        (
            r#"{"system": "unicycle"}"#,
            "s.json: system: unknown system `unicycle` (known: knife_edge, knife_edge_dynamic, knife_edge_sigma, rolling_disk, rolling_sphere, rolling_sphere_dynamic, rolling_sphere_framed)",
        ),
        (
            r#"{"system": "ball_gravity", "ball_radius": 1, "mass": 2, "gravity": [0, 0, -1]}"#,
            "s.json: system: `ball_gravity` has no bracket formulation (it can be simulated, not audited; systems with one: knife_edge, knife_edge_dynamic, knife_edge_sigma, rolling_disk, rolling_sphere, rolling_sphere_dynamic, rolling_sphere_framed)",
        ),
        (
            r#"{"system": "unicycle", "wheels": 1}"#,
            "s.json: system: unknown system `unicycle` (known: knife_edge, knife_edge_dynamic, knife_edge_sigma, rolling_disk, rolling_sphere, rolling_sphere_dynamic, rolling_sphere_framed)",
        ),
        (
            r#"{"system": "knife_edge", "ball_radius": 2}"#,
            "s.json: ball_radius: only rolling_sphere and rolling_sphere_dynamic and rolling_sphere_framed take ball_radius, not knife_edge",
        ),
        (
            r#"{"system": "rolling_disk", "disk_radius": -1}"#,
            "s.json: disk_radius: -1 must be > 0",
        ),
        (
            r#"{"system": "rolling_disk", "radius": 1}"#,
            "s.json: unknown field `radius`, expected one of `system`, `surface`",
        ),
        (
            r#"{"system": "rolling_disk", "surface": {"type": "sphere", "radius": "big"}}"#,
            "s.json: surface.radius: expected a finite number, got \"big\"",
        ),
        (
            r#"{"system": "rolling_disk", "surface": {"type": "torus", "major_radius": 1, "minor_radius": 2}}"#,
            "minor_radius",
        ),
        (
            r#"{"system": "knife_edge", "surface": {"type": "implicit", "phi": "x1^2/4 + x2^2 + x4^2 - 1", "sample_box": [[-2,2],[-1,1],[-1,1]]}}"#,
            "s.json: surface.phi: at position 16: unknown symbol `x4`",
        ),
        (
            r#"{"name": "h", "state": ["x"], "controls": [["y"]]}"#,
            "s.json: controls[0][0]: at position 0: unknown symbol `y`",
        ),
        ("{ nope", "s.json: invalid JSON"),
    ] {
        let e = err(text);
        assert!(e.contains(says), "{text}: {e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    // A BOM before the JSON is not an error.
    assert!(System::from_json_text("\u{feff}{\"system\": \"knife_edge\"}", None).is_ok());
}

#[test]
fn bad_options_and_requests_are_refused() {
    let systems =
        vec![System::from_json_text(r#"{"system": "knife_edge"}"#, None).expect("builds")];
    let refused = |o: AuditOptions, says: &str| {
        let e = run(&AuditRequest::new(systems.clone(), o))
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{e}");
    };
    refused(
        options(0, (0, 1)),
        "samples: 0: the audit needs at least 1 sample",
    );
    refused(options(3, (4, 4)), "shard: 4/4: I must be in 0..N");
    refused(
        options(3, (0, 4)),
        "shard: 0/4 of 3 samples holds no samples: at most 3 shards",
    );
    for t in [0.0, 1.0, -1.0, f64::NAN] {
        let mut o = options(10, (0, 1));
        o.tolerance = t;
        refused(o, "tolerance: expected a number in (0, 1)");
    }
    // The same system twice would give two rows of one identity.
    let twice = vec![systems[0].clone(), systems[0].clone()];
    let e = run(&AuditRequest::new(twice, options(10, (0, 1))))
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("systems[1]: knife_edge on plane is systems[0] again"),
        "{e}"
    );
    // The JSON request.
    let request = AuditRequest::from_json_text(
        r#"{"systems": [{"system": "knife_edge"}], "options": {"samples": 50, "shard": "1/2"}}"#,
    )
    .expect("parses");
    assert_eq!(request.options.shard, Shard { index: 1, count: 2 });
    let report = run(&request).expect("runs");
    assert_eq!(report.rows[0].sample_range, [25, 50]);
    for (text, says) in [
        (
            r#"{"options": {"samples": 5, "threads": 2}}"#,
            "request: options: unknown field `threads`, expected one of `samples`",
        ),
        (
            r#"{"options": {"shard": "2/2"}}"#,
            "request: options.shard: shard index 2 is out of range for 2 shard(s)",
        ),
        (
            r#"{"systems": [{"system": "knife_edge", "depth": -1}]}"#,
            "systems[0]: depth: invalid value: integer `-1`",
        ),
    ] {
        let e = AuditRequest::from_json_text(text)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{text}: {e}");
    }
    // Without systems: the default set.
    let request = AuditRequest::from_json_text("{}").expect("parses");
    assert_eq!(request.systems.len(), 19);
    let _: Value = serde_json::to_value(request.options).expect("options serialise");
}

#[test]
fn the_rank_verdicts_are_reported_and_merged_exactly() {
    // The car with 4 trailers at its generic degree: a few samples are ambiguous in
    // f64 and decided in double-double.
    let text = chaplygin_lie::reference::car_trailers_text(4).expect("shipped");
    let system = System::from_json_text(text, Some("car_4_trailers.json")).expect("builds");
    let samples = 3000;
    let whole = run(&AuditRequest::new(
        vec![system.clone()],
        options(samples, (0, 1)),
    ))
    .expect("runs");
    let v = &whole.rows[0].verdicts;
    assert_eq!(v.full_f64 + v.ambiguous_f64 + v.deficient_f64, samples);
    assert_eq!(v.full + v.ambiguous + v.deficient, samples);
    assert!(v.ambiguous_f64 > 0, "{v:?}");
    assert_eq!(v.rechecked, v.ambiguous_f64 + v.deficient_f64);
    assert_eq!(v.decided_by_recheck, v.rechecked - v.ambiguous);
    assert_eq!(v.deficient, 0, "{v:?}");
    assert_eq!(whole.rows[0].full_rank_count, v.full);
    let table = whole.to_string();
    assert!(
        table.contains(
            "| f64 full / ambiguous / deficient | decided in double-double | still ambiguous |"
        ),
        "{table}"
    );
    let cells = format!(
        "| {} / {} / {} | {} of {} | {} |",
        v.full_f64,
        v.ambiguous_f64,
        v.deficient_f64,
        v.decided_by_recheck,
        v.rechecked,
        v.ambiguous
    );
    assert!(table.contains(&cells), "{table}");
    let json = serde_json::to_value(&whole).expect("ser");
    assert_eq!(
        json["rows"][0]["verdicts"]["ambiguous_f64"],
        json!(v.ambiguous_f64)
    );
    // The shards' verdicts add up to the unsharded run's, through JSON.
    let shards: Vec<AuditReport> = (0..3)
        .map(|i| {
            round_trip(
                &run(&AuditRequest::new(
                    vec![system.clone()],
                    options(samples, (i, 3)),
                ))
                .expect("shard"),
            )
        })
        .collect();
    let merged = merge(&shards).expect("merges");
    assert_eq!(merged.rows[0].verdicts, whole.rows[0].verdicts);
    assert_eq!(without_timing(&merged), without_timing(&whole));
}

fn request_with_sweep(
    systems: &[&str],
    samples: usize,
    shard: (usize, usize),
    sweep: &[&str],
) -> AuditRequest {
    let systems = systems
        .iter()
        .map(|t| System::from_json_text(t, None).expect("system"))
        .collect();
    let axes = sweep.iter().map(|s| s.parse().expect("axis")).collect();
    let mut request = AuditRequest::new(systems, options(samples, shard));
    request.sweep = Some(SweepGrid::new(axes).expect("grid"));
    request
}

const BALL_ON_SPHERE: &str =
    r#"{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 0.5}"#;

/// The sweep of the ball's radius on the unit sphere finds the one value where the ball
/// is not controllable: equal radii.
#[test]
fn the_ball_radius_sweep_finds_the_equal_radius_ball() {
    let request = request_with_sweep(&[BALL_ON_SPHERE], 40, (0, 1), &["ball_radius=0.25:2:0.25"]);
    let report = run(&request).expect("runs");
    assert_eq!(report.rows.len(), 8);
    let deficient: Vec<f64> = report
        .rows
        .iter()
        .filter(|r| r.verdicts.deficient > 0)
        .map(|r| r.parameters["ball_radius"].as_f64().expect("number"))
        .collect();
    assert_eq!(deficient, [1.0]);
    for r in &report.rows {
        assert_eq!(r.parameters["sphere_radius"], 1.0);
        assert_eq!(r.sample_range, [0, 40]);
        let full = r.verdicts.deficient == 0;
        assert_eq!(full, r.rank_min == r.dimension, "{}", r.label());
    }
    assert!(report.to_string().contains("| ball_radius=1 |"));
    // The same ball, its sphere swept: deficient where the sphere's radius is the ball's.
    let ball = r#"{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 1}"#;
    let request = request_with_sweep(&[ball], 40, (0, 1), &["sphere_radius=0.5,1,2"]);
    let report = run(&request).expect("runs");
    let surfaces: Vec<(&str, bool)> = report
        .rows
        .iter()
        .map(|r| (r.surface.as_str(), r.verdicts.deficient > 0))
        .collect();
    assert_eq!(
        surfaces,
        [
            ("sphere(R=0.5)", false),
            ("sphere(R=1)", true),
            ("sphere(R=2)", false)
        ]
    );
    // One report per grid point, and one curve per system against the parameter.
    let by_point = reports_by_point(&report, &["sphere_radius"]);
    let names: Vec<&str> = by_point.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["sphere_radius=0.5", "sphere_radius=1", "sphere_radius=2"]
    );
    assert!(by_point.iter().all(|(_, r)| r.rows.len() == 1));
    let curves = series(&report, "sphere_radius");
    assert_eq!(curves.len(), 1);
    assert_eq!(curves[0].rows.len(), 3);
    assert_eq!(curves[0].label, "rolling_sphere on sphere (ball_radius=1)");
    // The figure's axis is the one parameter that varies, or the one named.
    assert_eq!(
        plot_parameter(&report, None).expect("one varies"),
        "sphere_radius"
    );
    assert_eq!(
        plot_parameter(&report, Some("ball_radius")).expect("named"),
        "ball_radius"
    );
    let single = plot_parameter(&by_point[0].1, None)
        .unwrap_err()
        .to_string();
    assert!(
        single.contains("--plot-parameter: no parameter differs"),
        "{single}"
    );
}

/// A grid over two systems, sharded in five (pieces of rows and whole rows), merges to
/// the unsharded sweep; systems without a swept parameter are left out, and rows equal
/// after substitution are run once.
#[test]
fn sharded_sweeps_merge_to_the_unsharded_sweep() {
    let systems = [
        r#"{"system": "rolling_disk", "surface": {"type": "sphere"}, "disk_radius": 0.25}"#,
        r#"{"system": "rolling_disk", "surface": {"type": "sphere"}, "disk_radius": 0.5}"#,
        r#"{"system": "knife_edge", "surface": {"type": "sphere"}}"#,
    ];
    let sweep = ["disk_radius=0.25,0.5", "sphere_radius=1,2"];
    let whole = run(&request_with_sweep(&systems, 30, (0, 1), &sweep)).expect("runs");
    let points: Vec<String> = whole.rows.iter().map(AuditRow::label).collect();
    assert_eq!(
        points,
        [
            "rolling_disk on sphere(R=1) (disk_radius=0.25)",
            "rolling_disk on sphere(R=2) (disk_radius=0.25)",
            "rolling_disk on sphere(R=1) (disk_radius=0.5)",
            "rolling_disk on sphere(R=2) (disk_radius=0.5)",
        ]
    );
    let shards: Vec<AuditReport> = (0..5)
        .map(|i| {
            round_trip(&run(&request_with_sweep(&systems, 30, (i, 5), &sweep)).expect("shard"))
        })
        .collect();
    // 4 rows x 30 samples in 5 shards of 24: rows are cut.
    assert!(
        shards
            .iter()
            .any(|s| s.rows.iter().any(|r| r.sample_range != [0, 30]))
    );
    let merged = merge(&shards).expect("merges");
    assert_eq!(without_timing(&merged), without_timing(&whole));
    // A grid's figure needs its axis named, among the rows' numbers.
    let err = plot_parameter(&merged, None).unwrap_err().to_string();
    assert!(err.contains("(disk_radius, sphere_radius)"), "{err}");
    assert_eq!(
        plot_parameter(&merged, Some("disk_radius")).expect("named"),
        "disk_radius"
    );
    let err = plot_parameter(&merged, Some("radius"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("`radius`: no row has it as a number"), "{err}");
    // As many shards as rows x samples, each one sample.
    let request = request_with_sweep(&systems, 30, (119, 120), &sweep);
    let last = run(&request).expect("runs");
    assert_eq!(last.rows.len(), 1);
    assert_eq!(last.rows[0].sample_range, [29, 30]);
    assert_eq!(request.shard_rows().expect("rows").len(), 1);
    let err = run(&request_with_sweep(&systems, 30, (0, 121), &sweep)).unwrap_err();
    assert!(
        err.to_string()
            .contains("0/121 of 120 samples of 4 rows holds no samples"),
        "{err}"
    );
}

/// Sweeps that cannot run are one-line errors naming the parameter and the value.
#[test]
fn bad_sweeps_name_the_parameter_and_the_value() {
    let ellipsoid = r#"{"system": "knife_edge", "surface": {"type": "ellipsoid"}}"#;
    let torus = r#"{"system": "knife_edge", "surface": {"type": "torus"}}"#;
    for (systems, sweep, says) in [
        (
            &[BALL_ON_SPHERE][..],
            &["radius=1,2"][..],
            "sweep: radius: unknown parameter: no selected system has it (theirs: ball_radius, sphere_radius)",
        ),
        (
            &[BALL_ON_SPHERE],
            &["disk_radius=1,2"],
            "disk_radius: unknown parameter",
        ),
        (
            &[ellipsoid],
            &["ellipsoid_semi_axes=1,2"],
            "ellipsoid_semi_axes: not a number in knife_edge on ellipsoid(2, 1, 0.5) ([2, 1, 0.5]): only numbers are swept",
        ),
        (
            &[BALL_ON_SPHERE],
            &["ball_radius=0,1"],
            "ball_radius=0: rolling_sphere on sphere (ball_radius=0): system: ball_radius: expected a finite number > 0, got 0",
        ),
        (
            &[BALL_ON_SPHERE],
            &["sphere_radius=-1,1"],
            "sphere_radius=-1",
        ),
        (
            &[torus],
            &["torus_minor_radius=1,3"],
            "torus_minor_radius=3",
        ),
        (
            &[BALL_ON_SPHERE, torus],
            &["ball_radius=1", "torus_major_radius=3"],
            "no selected system has all of ball_radius, torus_major_radius together",
        ),
    ] {
        let err = run(&request_with_sweep(systems, 10, (0, 1), sweep)).unwrap_err();
        let line = err.to_string();
        assert!(line.contains(says), "{sweep:?}: {line}");
        assert!(!line.contains('\n'), "{line}");
        assert_eq!(err.field(), Some("sweep"), "{line}");
    }
    // A request's "sweep", read from JSON.
    let request = AuditRequest::from_json_text(
        r#"{"systems": [{"system": "rolling_sphere", "surface": {"type": "sphere"}, "ball_radius": 1}],
            "options": {"samples": 10}, "sweep": ["ball_radius=0.5,1"]}"#,
    )
    .expect("reads");
    assert_eq!(run(&request).expect("runs").rows.len(), 2);
    let err = AuditRequest::from_json_text(r#"{"sweep": ["ball_radius=2:1:1"]}"#).unwrap_err();
    assert!(err.to_string().contains("empty range"), "{err}");
}
