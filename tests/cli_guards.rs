//! The command line's contract (`phorce --help`, the README): exit codes, `--out` checked
//! before any work, a closed stdout ending quietly, names and `--set` wherever a file goes,
//! the step policy saying when it subdivides, and what the JSON outputs record.

use std::io::Read as _;
use std::path::PathBuf;
use std::process::{Command, Stdio};

fn phorce() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_phorce"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("phorce-guards-{}-{name}", std::process::id()))
}

/// `paper-sim-a` cut to 50 ms and no variants: a real run of the built-in scenario by name.
const SHORT: [&str; 4] = ["--set", "phases[0].duration=0.05", "--set", "variants=[]"];

#[test]
fn help_states_the_exit_code_contract() {
    for args in [
        vec!["--help"],
        vec!["run", "--help"],
        vec!["reproduce", "--help"],
        vec!["audit", "--help"],
    ] {
        let out = phorce().args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(
            s.contains("Exit codes: 0 success") && s.contains("2 bad input or a failed write"),
            "{args:?}: {s}"
        );
    }
    // A usage error is bad input.
    let out = phorce().args(["run", "--no-such-flag"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_run_by_name_with_set_records_the_settings_and_the_provenance() {
    let out = tmp("named");
    let o = phorce()
        .args(["run", "paper-sim-a", "--no-plots", "--out"])
        .arg(&out)
        .args(SHORT)
        .args(["--set", "tank.upper_limit=25.0"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    // The progress display without a terminal ends with one closing line; the table is on
    // stdout, starting on its own line.
    assert!(
        stderr.contains("finished 1 run(s): 0.05 s simulated"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.starts_with("scenario "), "{stdout}");
    let run: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("paper-sim-a/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(run["phorce_version"], env!("CARGO_PKG_VERSION"));
    assert!(run.get("git_commit").is_some());
    assert_eq!(run["scenario_source"], "builtin:paper-sim-a");
    assert!(
        run["scenario_hash"]
            .as_str()
            .unwrap()
            .starts_with("fnv1a64:")
    );
    assert_eq!(
        run["overrides"],
        serde_json::json!([
            "phases[0].duration=0.05",
            "variants=[]",
            "tank.upper_limit=25.0"
        ])
    );
    assert!(
        run["command_line"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a == "tank.upper_limit=25.0")
    );
    assert_eq!(run["duration_s"], 0.05);
    // 50 ms cannot regulate: the reason is given beside the verdict.
    assert_eq!(run["regulated"], false);
    assert!(
        run["regulated_reason"]
            .as_str()
            .unwrap()
            .contains("outside the 2 % band of |f_d| (0.1000 N)"),
        "{}",
        run["regulated_reason"]
    );
    assert!(
        stdout.contains("not regulated: max |F_z - F_d,z|"),
        "{stdout}"
    );
    // The scenario's summary carries the same keys, in the same convention.
    let sc: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("paper-sim-a/scenario.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(sc["scenario_hash"], run["scenario_hash"]);
    assert_eq!(sc["final_force_error_n"], run["final_force_error_n"]);
    assert_eq!(sc["min_tank_energy_j"], run["min_tank_energy_j"]);
    for key in keys(&sc).into_iter().chain(keys(&run)) {
        assert_eq!(
            key,
            key.to_lowercase(),
            "a key not in the convention: {key}"
        );
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// Every key of `v`, at every depth (those of `overrides`-like arrays of strings excluded).
fn keys(v: &serde_json::Value) -> Vec<String> {
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            // Phase names (`4a`) and run names are data, not keys of the schema.
            .filter(|(k, _)| k.as_str() != "rms_force_error_by_phase_n" && k.as_str() != "runs")
            .flat_map(|(k, x)| std::iter::once(k.clone()).chain(keys(x)))
            .collect(),
        serde_json::Value::Array(a) => a.iter().flat_map(keys).collect(),
        _ => Vec::new(),
    }
}

#[test]
fn the_step_policy_says_when_it_subdivides() {
    let out = tmp("subdivide");
    let o = phorce()
        .args(["run", "paper-sim-a", "--no-plots", "--out"])
        .arg(&out)
        .args(SHORT)
        .args(["--set", "simulation.physics_step=1e-3"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(
            "note: paper-sim-a: simulation.physics_step = 0.001 s is beyond the rk4 stability limit"
        ) && stdout.contains("simulation.step_policy = \"subdivide\""),
        "{stdout}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_settings_and_unknown_names_exit_2() {
    for (args, why) in [
        (
            vec!["run", "paper-sim-a", "--set", "tank.lower_limit"],
            "expected section.key=value",
        ),
        (
            vec!["run", "paper-sim-a", "--set", "tank.lower_limit=-1"],
            "with --set tank.lower_limit=-1: tank.lower_limit must be > 0",
        ),
        (
            vec!["audit", "paper-sim-a", "--set", "tank.no_such=1"],
            "unknown field `no_such`",
        ),
        (
            vec!["reproduce", "paper-sim-a", "--set", "phases[9].duration=1"],
            "phases has 1 entries, there is no [9]",
        ),
        (vec!["run", "paper-sim-z"], "known: paper-sim-a"),
        (vec!["audit", "paper-sim-z"], "known: paper-sim-a"),
    ] {
        let o = phorce().args(&args).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.starts_with("error: ") && e.contains(why), "{args:?}: {e}");
    }
}

#[test]
fn every_out_is_checked_before_any_work() {
    let file = tmp("not-a-dir");
    std::fs::write(&file, "x").unwrap();
    for cmd in [
        vec!["run", "paper-sim-a"],
        vec!["reproduce", "paper-sim-a"],
        vec!["audit", "paper-sim-a"],
        vec!["demo"],
    ] {
        let o = phorce()
            .args(&cmd)
            .arg("--out")
            .arg(&file)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}: {e}");
        assert!(e.starts_with("error: cannot create "), "{cmd:?}: {e}");
        // Nothing ran: no audit table, no demo table, no progress.
        let s = String::from_utf8_lossy(&o.stdout);
        assert!(
            !s.contains("verdict") && !s.contains("integrator"),
            "{cmd:?}: {s}"
        );
        assert!(!e.contains("finished"), "{cmd:?}: {e}");
    }
    std::fs::remove_file(&file).unwrap();
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    // 400 samples print about 1 MB of JSON, far more than a pipe holds: the reader reads a
    // little and goes away, as `| head -1` does.
    let sample = r#"{"q": [0.1,0.2,0.3,0.4,0.5,0.6,0.7], "qd": [0,0,0,0,0,0,0], "qdd": [0,0,0,0,0,0,0], "tau": [0,0,0,0,0,0,0]}"#;
    let samples = tmp("samples.json");
    std::fs::write(&samples, format!("[{}]", vec![sample; 400].join(","))).unwrap();
    let mut child = phorce()
        .args(["model", "models/lwr3.urdf", "--samples"])
        .arg(&samples)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0_u8; 16];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take());
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
    std::fs::remove_file(&samples).unwrap();
}

#[test]
fn list_gives_whole_first_sentences_and_the_simulated_time_of_all_runs() {
    let o = phorce().arg("list").output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(!s.contains("  Fig\n"), "{s}");
    assert!(s.contains("Fig. 7(a): flexible-joint LWR-III"), "{s}");
    // table-ii: 5 situations x 3 controllers, not the 1 s of its top-level phases.
    let line = s.lines().find(|l| l.starts_with("table-ii:")).unwrap();
    let secs: f64 = line
        .split(", ")
        .nth(1)
        .and_then(|x| x.strip_suffix(" s simulated"))
        .unwrap()
        .parse()
        .unwrap();
    assert!(secs > 10.0, "{line}");
}
