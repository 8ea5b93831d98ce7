//! `phorce audit`: exit code 0 for a passive scenario, 1 when a violation is found, 2 on bad
//! input; `audit.json` written.

use std::path::PathBuf;
use std::process::Command;

fn phorce() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phorce"))
}

/// A shortened copy of a shipped scenario (0.3 s of force control) in a temp dir.
fn short(name: &str) -> (PathBuf, PathBuf) {
    let text = std::fs::read_to_string(format!(
        "{}/scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("duration = 4.0", "duration = 0.3");
    let dir = std::env::temp_dir().join(format!("phorce-audit-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    (dir, file)
}

fn audit(file: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    phorce()
        .arg("audit")
        .arg(file)
        .args(["--cases", "48", "--out"])
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_passive_scenario_passes_with_exit_code_0() {
    let (dir, file) = short("paper-sim-a");
    let out = audit(&file, &dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("verdict: passive"), "{stdout}");
    let json = std::fs::read_to_string(dir.join("paper-sim-a/audit.json")).unwrap();
    assert!(json.contains("\"passive\": true"), "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_unified_controller_without_tank_fails_with_exit_code_1() {
    let (dir, file) = short("unified-no-tank");
    let out = audit(&file, &dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("VIOLATION") && stdout.contains("counterexample"),
        "{stdout}"
    );
    assert!(stdout.contains("verdict: NOT passive"));
    let json = std::fs::read_to_string(dir.join("unified-no-tank/audit.json")).unwrap();
    assert!(json.contains("\"passive\": false"));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_exits_with_2() {
    let out = phorce()
        .args(["audit", "no-such-scenario"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("known: paper-sim-a"), "{stderr}");

    let dir = std::env::temp_dir().join(format!("phorce-audit-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("broken.toml");
    std::fs::write(&file, "name = \"x\"\n[robot\nmodel = 1\n").unwrap();
    let out = phorce().arg("audit").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("line 2") || stderr.contains(":2:"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
    std::fs::remove_dir_all(&dir).unwrap();
}
