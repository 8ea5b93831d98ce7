//! `phorce audit`: exit code 0 for a passive scenario, 1 when a violation is found (a stiff,
//! lightly damped sampled impedance fails by the energy its sampling creates), 2 on bad input
//! (too few cases among it); `audit.json` written; a closed stdout ends the output quietly.

use std::path::PathBuf;
use std::process::Command;

fn phorce() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phorce"))
}

/// A shortened copy of a shipped scenario (0.3 s of force control) in a temp dir.
fn short(name: &str) -> (PathBuf, PathBuf) {
    edited(name, name, &[])
}

/// A copy of a shipped scenario, 0.3 s long, with the text replacements `edits`, as `tag`.
fn edited(name: &str, tag: &str, edits: &[(&str, &str)]) -> (PathBuf, PathBuf) {
    let mut text = std::fs::read_to_string(format!(
        "{}/scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("duration = 4.0", "duration = 0.3");
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let dir = std::env::temp_dir().join(format!("phorce-audit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    (dir, file)
}

fn audit(file: &std::path::Path, out: &std::path::Path) -> std::process::Output {
    phorce()
        .arg("audit")
        .arg(file)
        .args(["--cases", "64", "--out"])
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
    // Sampling's energy is its own figure, not an allowance.
    assert!(stdout.contains("sampling creates"), "{stdout}");
    assert!(!stdout.contains("allowance"), "{stdout}");
    let json = std::fs::read_to_string(dir.join("paper-sim-a/audit.json")).unwrap();
    assert!(json.contains("\"passive\": true"), "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Table II's run (T(0) = T_l, 1 s): below `T^u` its tank keeps all the damping absorbs, so
/// the controller absorbs nothing and the held spring's sampling energy (22.9 mJ) would show
/// as generated; the tank pays it, and the books close to round-off with nothing excused.
#[test]
fn table_ii_passes_with_nothing_excused() {
    let dir = std::env::temp_dir().join(format!("phorce-audit-table-ii-{}", std::process::id()));
    let out = phorce()
        .args(["audit", "table-ii", "--cases", "64", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.contains("trajectory (sampling, informational)"))
        .unwrap();
    assert!(line.contains("the tank pays"), "{line}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("table-ii/audit.json")).unwrap())
            .unwrap();
    let created = json["sampling_created_j"].as_f64().unwrap();
    let paid = json["sampling_paid_j"].as_f64().unwrap();
    // What sampling created is real (tens of mJ) and paid to round-off of the run's books.
    assert!(created > 1e-2, "{created}");
    assert!(
        (created - paid).abs() <= 1e-6 * created,
        "{created} vs {paid}"
    );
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

#[test]
fn a_stiff_lightly_damped_sampled_impedance_fails_and_names_sampling() {
    // K_x = 1e5 N/m, no damping, 1 kHz: the held spring creates ½K(Δx)² per tick and
    // nothing in the controller absorbs it (KT/2 = 50 N·s/m against D_x = 0).
    let (dir, file) = edited(
        "paper-sim-a",
        "stiff",
        &[
            ("variant = \"unified\"", "variant = \"impedance\""),
            (
                "translational_stiffness = [1500.0, 1500.0, 1500.0]",
                "translational_stiffness = [100000.0, 100000.0, 100000.0]",
            ),
            ("damping_ratio = 1.0", "damping_ratio = 0.0"),
        ],
    );
    let out = audit(&file, &dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.contains("trajectory (controller side)"))
        .unwrap();
    assert!(
        line.contains("VIOLATION") && line.contains("sampling creates"),
        "{line}"
    );
    assert!(stdout.contains("verdict: NOT passive"), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn too_few_cases_are_refused_with_exit_code_2() {
    for cases in ["0", "1", "63"] {
        let out = phorce()
            .args(["audit", "unified-no-tank", "--cases", cases])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "--cases {cases}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("at least 64"), "{stderr}");
    }
}

#[test]
fn a_closed_stdout_ends_the_output_quietly() {
    let (dir, file) = short("unified-no-tank");
    let mut child = phorce()
        .arg("audit")
        .arg(&file)
        .args(["--cases", "64", "--out"])
        .arg(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // `| head -0`: the reader goes away before anything is written.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("panicked") && !stderr.contains("Broken pipe"),
        "{stderr}"
    );
    // The verdict is still the exit code.
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A copy of the shipped robot scenario `scenarios/robots/{name}.toml` in a temp dir as `tag`:
/// its robot files (`../../models/...`) resolved to the checkout's `models/`, every phase
/// 0.2 s long, with the text replacements `edits`.
fn robot_copy(name: &str, tag: &str, edits: &[(&str, &str)]) -> (PathBuf, PathBuf) {
    let root = env!("CARGO_MANIFEST_DIR");
    let shipped = std::fs::read_to_string(format!("{root}/scenarios/robots/{name}.toml")).unwrap();
    assert!(
        shipped.contains("\"../../models/"),
        "{name}: its robot files moved"
    );
    let mut text: String = shipped
        .replace("\"../../models/", &format!("\"{root}/models/"))
        .lines()
        .map(|l| {
            if l.starts_with("duration = ") {
                "duration = 0.2".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let dir = std::env::temp_dir().join(format!("phorce-audit-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    (dir, file)
}

/// Every robot scenario that ships (`scenarios/robots/*.toml`: the rigid Panda, the UR5e, the
/// rigid LWR-III, ...) is audited as the runner simulates it (its URDF, its joint count, its
/// rigid joints with their armature) and passes: the unified controller with tank is passive
/// on any robot (Sec. III-F), and these runs are the ones `docs/robots.md` reports stable.
#[test]
fn every_shipped_robot_scenario_is_audited_and_passes() {
    let dir = format!("{}/scenarios/robots", env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    names.sort();
    assert!(names.len() >= 4, "{names:?}");
    for name in &names {
        let (tmp, file) = robot_copy(name, name, &[]);
        let out = audit(&file, &tmp);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{name}: {stdout}\n{stderr}");
        assert!(stdout.contains("verdict: passive"), "{name}: {stdout}");
        // The plant's audit is the robot's: rigid joints audited as the rigid plant.
        assert!(stdout.contains("instantaneous (robot plant)"), "{stdout}");
        let json = std::fs::read_to_string(tmp.join(format!("{name}/audit.json"))).unwrap();
        assert!(json.contains("\"passive\": true"), "{name}: {json}");
        std::fs::remove_dir_all(&tmp).unwrap();
    }
}

/// The no-tank wiring (eq. (9)) on the Panda (a URDF robot, rigid joints with armature) is
/// not passive, as on the LWR-III (Sec. III-C): the controller audit finds a counterexample
/// and `phorce audit` exits 1.
#[test]
fn the_no_tank_wiring_on_the_panda_fails_with_exit_code_1() {
    let (tmp, file) = robot_copy(
        "panda-fig7",
        "panda-no-tank",
        &[("variant = \"unified\"", "variant = \"unified-no-tank\"")],
    );
    let out = audit(&file, &tmp);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.contains("instantaneous (controller block)"))
        .unwrap();
    assert!(
        line.contains("VIOLATION") && line.contains("counterexample"),
        "{line}"
    );
    assert!(stdout.contains("verdict: NOT passive"), "{stdout}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_dir_all(&tmp).unwrap();
}
