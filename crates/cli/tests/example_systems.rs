//! The system files shipped in `examples/systems/`: each one loads, reaches full rank at
//! its equilibrium and gets the Sussmann verdict it is shipped to show; and the two
//! transcripts of `docs/brackets.md` are what the binary prints.
#![allow(clippy::indexing_slicing, clippy::expect_used, clippy::unwrap_used)]

mod common;
use common::chaplygin;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ok(args: &[&str]) -> String {
    let run = chaplygin(args, "");
    assert_eq!(run.code, 0, "{args:?}: {}", run.stderr);
    assert!(run.stderr.is_empty(), "{}", run.stderr);
    run.stdout
}

/// Each shipped file with its rank at the equilibrium and whether Sussmann's condition
/// holds there: the Heisenberg system, the unicycle and the car with a trailer are STLC
/// (driftless and full rank), `x2' = x1^2` is not shown to be (its bad bracket
/// `[g1,[g1,f]]` is not neutralised).
const SHIPPED: [(&str, usize, &str); 4] = [
    ("car_one_trailer.json", 4, "sufficient condition holds"),
    ("heisenberg.json", 3, "sufficient condition holds"),
    ("unicycle.json", 3, "sufficient condition holds"),
    ("x2_x1sq.json", 2, "not shown"),
];

#[test]
fn every_shipped_system_file_is_analysed() {
    let dir = root().join("examples/systems");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("examples/systems")
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|name| name.ends_with(".json"))
        .collect();
    files.sort();
    let expected: Vec<&str> = SHIPPED.iter().map(|(name, ..)| *name).collect();
    assert_eq!(files, expected, "a shipped file without an expected result");
    for (name, rank, verdict) in SHIPPED {
        let path = dir.join(name);
        let path = path.to_str().unwrap();
        let brackets: serde_json::Value =
            serde_json::from_str(&ok(&["brackets", path, "--at", "", "--json"])).unwrap();
        assert_eq!(brackets["rank"]["summary"]["rank"], rank, "{name}");
        assert_eq!(brackets["rank"]["full_rank"], true, "{name}");
        let stlc: serde_json::Value = serde_json::from_str(&ok(&["stlc", path, "--json"])).unwrap();
        assert_eq!(stlc["verdict"], verdict, "{name}");
    }
}

#[test]
fn docs_transcripts_are_what_the_binary_prints() {
    let docs = std::fs::read_to_string(root().join("docs/brackets.md")).unwrap();
    let lines: Vec<&str> = docs.lines().collect();
    let mut checked = 0;
    for (i, line) in lines.iter().enumerate() {
        let Some(command) = line.strip_prefix("$ chaplygin ") else {
            continue;
        };
        let command = command.split('#').next().unwrap().trim();
        let args: Vec<String> = command
            .split_whitespace()
            .map(|a| match a.strip_prefix("examples/") {
                Some(rest) => root().join("examples").join(rest).display().to_string(),
                None => a.to_owned(),
            })
            .collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let printed: Vec<&str> = lines[i + 1..]
            .iter()
            .take_while(|l| !l.starts_with("```"))
            .copied()
            .collect();
        assert_eq!(ok(&args).lines().collect::<Vec<_>>(), printed, "{command}");
        checked += 1;
    }
    assert_eq!(checked, 2, "the transcripts of docs/brackets.md");
}
