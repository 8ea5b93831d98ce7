//! The scenario command line: help, list, validation errors, unwritable output.

use std::process::Command;

fn phorce() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phorce"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("phorce-cli-{}-{name}", std::process::id()))
}

#[test]
fn help_is_available_for_every_subcommand() {
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["reproduce", "--help"],
        vec!["list", "--help"],
    ] {
        let out = phorce().args(&args).output().unwrap();
        assert!(out.status.success(), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{args:?}"
        );
    }
}

#[test]
fn list_names_the_paper_scenarios() {
    let out = phorce().arg("list").output().unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for n in [
        "paper-sim-a",
        "paper-sim-b",
        "paper-sim-c",
        "polishing",
        "contact-loss",
        "table-ii",
    ] {
        assert!(s.contains(n), "{s}");
    }
}

#[test]
fn a_toml_syntax_error_reports_line_and_column() {
    let f = tmp("syntax.toml");
    std::fs::write(&f, "name = \"x\"\n[robot\nmodel = \"lwr3\"\n").unwrap();
    let out = phorce().arg("run").arg(&f).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains(":2:"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    std::fs::remove_file(&f).unwrap();
}

#[test]
fn a_semantic_error_names_the_field() {
    let text = include_str!("../scenarios/paper-sim-a.toml")
        .replace("lower_limit = 1e-3", "lower_limit = -1.0");
    let f = tmp("semantic.toml");
    std::fs::write(&f, text).unwrap();
    let out = phorce().arg("run").arg(&f).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("tank.lower_limit must be > 0"), "{e}");
    std::fs::remove_file(&f).unwrap();
}

#[test]
fn an_unknown_key_is_a_syntax_error_with_its_position() {
    let text = include_str!("../scenarios/paper-sim-a.toml").replace("kp = 10.0", "kpp = 10.0");
    let f = tmp("unknown.toml");
    std::fs::write(&f, text).unwrap();
    let out = phorce().arg("run").arg(&f).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("kpp"), "{e}");
    std::fs::remove_file(&f).unwrap();
}

#[test]
fn an_unwritable_output_directory_is_bad_input() {
    let file = tmp("not-a-dir");
    std::fs::write(&file, "x").unwrap();
    let out = phorce()
        .args(["reproduce", "paper-sim-a", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.starts_with("error: cannot create "), "{e}");
    std::fs::remove_file(&file).unwrap();
}

#[test]
fn an_unknown_scenario_name_is_bad_input() {
    let out = phorce().args(["reproduce", "no-such"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("known: paper-sim-a"));
}
