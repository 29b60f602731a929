//! `simulate --csv` and `--npy`: the trajectory of the JSON response, sample by sample and
//! number by number, in a CSV file and a NumPy `.npy` file (format 1.0, read back here by
//! the format's own rules).
#![allow(
    clippy::indexing_slicing,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic
)]

mod common;
use common::{chaplygin, example, parse_response};
use serde_json::Value;

/// The numbers of a trajectory sample in the order of the JSON (t, then the state).
fn numbers(sample: &Value, out: &mut Vec<f64>) {
    match sample {
        Value::Number(n) => out.push(n.as_f64().unwrap()),
        Value::Array(items) => items.iter().for_each(|v| numbers(v, out)),
        _ => panic!("not a number: {sample}"),
    }
}

/// A sample's numbers: `t`, `x`, then the system's fields in their documented order.
fn row(sample: &Value) -> Vec<f64> {
    let mut out = vec![sample["t"].as_f64().unwrap()];
    for field in ["x", "heading", "roll_rate", "steer_rate", "attitude"] {
        if let Some(v) = sample.get(field) {
            numbers(v, &mut out);
        }
    }
    if let Some(frame) = sample.get("frame") {
        numbers(&frame["gamma"], &mut out);
        numbers(&frame["sigma"], &mut out);
    }
    out
}

/// A `.npy` file of float64: its shape and values.
fn read_npy(bytes: &[u8]) -> ((usize, usize), Vec<f64>) {
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    assert_eq!((10 + len) % 64, 0, "the header pads the data to 64 bytes");
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    assert!(header.contains("'descr': '<f8'") && header.contains("'fortran_order': False"));
    let shape = header.split("'shape': (").nth(1).unwrap();
    let dims: Vec<usize> = shape
        .split(')')
        .next()
        .unwrap()
        .split(',')
        .map(|d| d.trim().parse().unwrap())
        .collect();
    let values: Vec<f64> = bytes[10 + len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    ((dims[0], dims[1]), values)
}

#[test]
fn csv_and_npy_hold_the_json_trajectory() {
    let dir = std::env::temp_dir().join(format!("chaplygin-tables-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, columns) in [
        ("knife_edge_plane.json", 7),
        ("rolling_disk_plane.json", 9),
        ("rolling_sphere_sphere.json", 19),
    ] {
        let (csv, npy) = (
            dir.join(format!("{name}.csv")),
            dir.join(format!("{name}.npy")),
        );
        let path = example(name);
        let run = chaplygin(
            &[
                "simulate",
                path.to_str().unwrap(),
                "--csv",
                csv.to_str().unwrap(),
                "--npy",
                npy.to_str().unwrap(),
            ],
            "",
        );
        assert_eq!(run.code, 0, "{name}: {}", run.stderr);
        let response = parse_response(&run.stdout);
        let expected: Vec<Vec<f64>> = response["trajectory"]
            .as_array()
            .unwrap()
            .iter()
            .map(row)
            .collect();
        assert!(expected.len() > 1, "{name}: a trajectory of samples");
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), columns, "{name}: {header:?}");
        assert_eq!(header[..2], ["t", "x1"]);
        let parsed: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        // Shortest round-trip numbers: the CSV reads back to the very same doubles.
        assert_eq!(parsed, expected, "{name}: CSV");
        let ((rows, cols), values) = read_npy(&std::fs::read(&npy).unwrap());
        assert_eq!((rows, cols), (expected.len(), columns), "{name}: npy shape");
        assert_eq!(values, expected.concat(), "{name}: npy values");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unwritable_table_is_one_line_and_exit_1() {
    let path = example("knife_edge_plane.json");
    let run = chaplygin(
        &[
            "simulate",
            path.to_str().unwrap(),
            "--csv",
            "/nonexistent-dir/t.csv",
        ],
        "",
    );
    assert_eq!(run.code, 1);
    assert!(run.stdout.is_empty());
    assert_eq!(run.stderr.lines().count(), 1);
    assert!(
        run.stderr
            .starts_with("error: --csv: cannot write /nonexistent-dir/t.csv"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_dash_or_an_empty_name_is_refused_for_every_output_file() {
    let path = example("knife_edge_plane.json");
    let path = path.to_str().unwrap();
    for args in [
        vec!["simulate", path, "--csv", "-"],
        vec!["simulate", path, "--npy", "-"],
        vec!["simulate", path, "--csv", ""],
        vec!["audit", "--samples", "10", "--json", "-"],
    ] {
        let run = chaplygin(&args, "");
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        assert!(run.stdout.is_empty(), "{args:?}");
        assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
        assert!(
            run.stderr.contains("is not accepted") || run.stderr.contains("is empty"),
            "{args:?}: {}",
            run.stderr
        );
    }
}
