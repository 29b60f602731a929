//! The command line itself: completions, suggestions, help from the one definition.

mod common;

use common::chaplygin;

#[test]
fn completions_for_every_shell() {
    for (shell, needle) in [
        ("bash", "_chaplygin()"),
        ("zsh", "#compdef chaplygin"),
        ("fish", "complete -c chaplygin"),
    ] {
        let run = chaplygin(&["completions", shell], "");
        assert_eq!(run.code, 0, "{shell}: {}", run.stderr);
        assert!(run.stdout.contains(needle), "{shell} lacks {needle}");
        for sub in ["simulate", "plan", "brackets", "stlc"] {
            assert!(run.stdout.contains(sub), "{shell} completion lacks {sub}");
        }
    }
    let run = chaplygin(&["completions", "tcsh"], "");
    assert_eq!(run.code, 2, "{}", run.stderr);
}

#[test]
fn a_mistyped_command_gets_a_suggestion() {
    let run = chaplygin(&["simulat", "x.json"], "");
    assert_eq!(run.code, 2);
    assert_eq!(run.stderr.lines().count(), 1, "{}", run.stderr);
    assert!(run.stderr.contains("'simulate'"), "{}", run.stderr);
    let run = chaplygin(&["plan", "x.json", "--pretyy"], "");
    assert_eq!(run.code, 2);
    assert!(run.stderr.contains("--pretty"), "{}", run.stderr);
}

#[test]
fn every_subcommand_has_help_naming_the_binary() {
    for sub in ["simulate", "plan", "brackets", "stlc", "completions"] {
        let run = chaplygin(&[sub, "--help"], "");
        assert_eq!(run.code, 0, "{sub}: {}", run.stderr);
        assert!(
            run.stdout.contains(&format!("Usage: chaplygin {sub}")),
            "{sub}: {}",
            run.stdout
        );
    }
}
