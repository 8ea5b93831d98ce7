//! Sweeps (issue 19): the same table from one worker and many, resume after a real kill,
//! overlays as parameters equal to the loader's own merge, failing runs written out and
//! rerunnable, and the sweep file's refusals naming their field; the campaign's Panda axis
//! against the Panda's own scenario, robot files found from any directory, the audit's
//! verdict as a figure against `phorce audit`, and per-run noise seeds.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use phorce::cli::load::scenario_hash;
use phorce::scenario::ScenarioFile;
use phorce::sweep::{Plan, Status, Store, SweepError, SweepFile, run_batch};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("phorce-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small sweep on Fig. 7(a) cut to `duration` seconds: 2 stiffnesses x 2 gains x
/// `samples` random low-pass frequencies.
fn small(duration: f64, samples: usize, require: &str) -> String {
    format!(
        r#"
name = "small"
base = "{base}"
seed = 3
samples = {samples}

[[parameters]]
kind = "list"
key = "environment.stiffness"
values = [250.0, 1e4]

[[parameters]]
kind = "grid"
key = "controller.force.kp"
from = 5.0
to = 15.0
steps = 2

[[parameters]]
kind = "log-uniform"
key = "controller.force.derivative_cutoff_hz"
low = 10.0
high = 100.0

[[parameters]]
kind = "list"
key = "phases[0].duration"
values = [{duration}]

[collect]
figures = ["duration_s", "regulated", "books.controller_passive", "tank.min_j", "safety.within_bound"]
require = [{require}]
"#,
        base = root().join("scenarios/paper-sim-a.toml").display()
    )
}

fn plan_of(text: &str) -> Plan {
    let file = SweepFile::from_toml_str(text, "small.toml").unwrap();
    Plan::resolve(&file, &root(), "small.toml").unwrap()
}

fn run_local(plan: &Plan, dir: &Path, jobs: usize) -> String {
    let store = Store::open(dir, plan).unwrap();
    let pending = store.pending(plan).unwrap();
    run_batch(plan, &pending, jobs, &|_, _| {}, &|r| store.write(&r)).unwrap();
    let out = store.finish(plan, "small.toml").unwrap();
    std::fs::read_to_string(out.table).unwrap()
}

#[test]
fn the_same_table_from_one_worker_and_from_three() {
    let plan = plan_of(&small(0.03, 2, ""));
    assert_eq!(plan.len(), 8);
    let one = run_local(&plan, &tmp("one"), 1);
    let three = run_local(&plan, &tmp("three"), 3);
    assert_eq!(one, three);
    let lines: Vec<&str> = one.lines().collect();
    assert_eq!(lines.len(), 9, "{one}");
    assert_eq!(
        lines[0],
        "index,name,environment.stiffness,controller.force.kp,\
         controller.force.derivative_cutoff_hz,phases[0].duration,status,duration_s,regulated,\
         books.controller_passive,tank.min_j,safety.within_bound,scenario_hash,reason"
    );
    // Index order, the last grid axis fastest, `samples` draws per point.
    for (i, l) in lines[1..].iter().enumerate() {
        let c: Vec<&str> = l.split(',').collect();
        assert_eq!(c[0], i.to_string());
        assert_eq!(c[1], format!("small-{i:06}"));
        assert_eq!(c[2], if i < 4 { "250.0" } else { "10000.0" });
        assert_eq!(c[3], if (i / 2) % 2 == 0 { "5.0" } else { "15.0" });
        let cutoff: f64 = c[4].parse().unwrap();
        assert!((10.0..100.0).contains(&cutoff), "{cutoff}");
        assert_eq!(c[6], "pass");
        // The run took the duration set (0.03 s, to the controller period).
        let d: f64 = c[7].parse().unwrap();
        assert!((d - 0.03).abs() < 1.5e-3, "{d}");
        // A run without a fault has no safety figures: empty, not an error.
        assert_eq!(c[11], "");
    }
    // Two draws at the same grid point differ.
    assert_ne!(lines[1].split(',').nth(4), lines[2].split(',').nth(4));
}

#[test]
fn a_row_is_the_scenario_phorce_run_would_load_with_its_settings() {
    // The plan's scenario of a run is the base file loaded with the run's settings, by the
    // CLI's own loader (a second path to the same scenario).
    let plan = plan_of(&small(0.03, 1, ""));
    for i in [0, 3] {
        let point = plan.point(i);
        let loaded = phorce::cli::load::scenario(
            root().join("scenarios/paper-sim-a.toml").to_str().unwrap(),
            &point.sets,
        )
        .unwrap();
        assert_eq!(scenario_hash(&plan.scenario(i).unwrap()), loaded.hash());
        assert_eq!(loaded.file.name, format!("small-{i:06}"));
        assert!(loaded.file.variants.is_empty());
    }
}

#[test]
fn an_overlay_parameter_gives_the_scenario_of_the_overlay_file() {
    // The fault files are overlays on scenarios/faults/base.toml; as a sweep parameter on that
    // base they must give the scenario the loader's own merge gives (the second method).
    let dir = root().join("scenarios/faults");
    let text = r#"
name = "faults"
base = "base.toml"
[[parameters]]
kind = "overlay"
name = "fault"
none = true
files = ["contact-loss.toml", "sensor-noise.toml", "stiff-environment.toml", "sensor-dropout-nan.toml"]
[collect]
figures = ["regulated"]
"#;
    let file = SweepFile::from_toml_str(text, "faults.toml").unwrap();
    let plan = Plan::resolve(&file, &dir, "faults.toml").unwrap();
    assert_eq!(plan.len(), 5);
    assert_eq!(plan.point(0).parameters[0], "none");
    for (i, f) in [
        "contact-loss",
        "sensor-noise",
        "stiff-environment",
        "sensor-dropout-nan",
    ]
    .iter()
    .enumerate()
    {
        let merged = ScenarioFile::load(&dir.join(format!("{f}.toml"))).unwrap();
        let mut sets = plan.point(i + 1).sets;
        // The run's name and the variants are the sweep's; compare with the overlay's own.
        sets.retain(|s| !s.starts_with("name=") && s != "variants=[]");
        sets.push(format!("name=\"{}\"", merged.name));
        sets.push(format!(
            "description={}",
            toml::Value::String(merged.description.clone())
        ));
        let mine = plan.scenario_with(&sets).unwrap();
        assert_eq!(scenario_hash(&mine), scenario_hash(&merged), "{f}");
    }
}

#[test]
fn failing_runs_are_written_out_and_rerun_alone() {
    // Fig. 7(a) cut to 0.03 s has not regulated its force: every run fails `regulated`.
    let plan = plan_of(&small(0.03, 1, "\"regulated\""));
    let dir = tmp("failing");
    let store = Store::open(&dir, &plan).unwrap();
    run_batch(&plan, &store.pending(&plan).unwrap(), 2, &|_, _| {}, &|r| {
        store.write(&r)
    })
    .unwrap();
    let out = store.finish(&plan, "small.toml").unwrap();
    assert_eq!((out.pass, out.fail, out.error), (0, 4, 0));
    assert_eq!(out.failing.len(), 4);
    for (r, path) in store.records().unwrap().iter().zip(&out.failing) {
        assert_eq!(r.status, Status::Fail);
        assert!(
            r.reason
                .as_deref()
                .unwrap()
                .starts_with("regulated = false"),
            "{:?}",
            r.reason
        );
        // The file loads alone (as `phorce run FILE` would) into the scenario that ran.
        let again = ScenarioFile::load(path).unwrap();
        assert_eq!(Some(scenario_hash(&again)), r.scenario_hash);
        assert_eq!(again.name, r.name);
    }
}

#[test]
fn a_level_the_scenario_refuses_is_refused_before_any_run() {
    // kp < 0 is refused by the scenario's validation, for the grid's second level only.
    let text = small(0.03, 1, "").replace("from = 5.0\nto = 15.0", "from = 5.0\nto = -5.0");
    let file = SweepFile::from_toml_str(&text, "small.toml").unwrap();
    let e = Plan::resolve(&file, &root(), "small.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("parameters[1], level 1") && e.contains("controller.force.kp"),
        "{e}"
    );
}

#[test]
fn a_draw_the_scenario_refuses_is_a_row_with_its_reason() {
    // Random draws are checked per run: a refused one is an `error` row, the sweep goes on.
    let text = small(0.03, 1, "")
        .replace("kind = \"log-uniform\"", "kind = \"uniform\"")
        .replace("low = 10.0\nhigh = 100.0", "low = -100.0\nhigh = -10.0");
    let plan = plan_of(&text);
    let dir = tmp("refused");
    let store = Store::open(&dir, &plan).unwrap();
    run_batch(&plan, &store.pending(&plan).unwrap(), 2, &|_, _| {}, &|r| {
        store.write(&r)
    })
    .unwrap();
    let out = store.finish(&plan, "small.toml").unwrap();
    assert_eq!((out.pass, out.fail, out.error), (0, 0, 4));
    // Nothing to rerun: the scenario never loaded.
    assert!(out.failing.is_empty());
    for r in store.records().unwrap() {
        let why = r.reason.unwrap();
        assert!(why.contains("derivative_cutoff_hz"), "{why}");
        assert_eq!(r.scenario_hash, None);
    }
}

#[test]
fn the_sweep_file_is_refused_naming_the_field() {
    let good = small(0.03, 1, "");
    for (from, to, why) in [
        (
            "kind = \"grid\"",
            "kind = \"grod\"",
            "unknown variant `grod`",
        ),
        (
            "steps = 2",
            "steps = 0",
            "parameters[1].steps must be at least 1",
        ),
        (
            "seed = 3",
            "seed = 3\nsampels = 2",
            "unknown field `sampels`",
        ),
        ("samples = 1", "samples = 0", "samples must be at least 1"),
        (
            "seed = 3",
            "seed = 3\nfault_seed = \"per-rum\"",
            "unknown variant `per-rum`",
        ),
        (
            "low = 10.0",
            "low = -1.0",
            "parameters[2].low must be > 0 for log-uniform",
        ),
        (
            "high = 100.0",
            "high = 1.0",
            "parameters[2].high must be > low",
        ),
        (
            "require = []",
            "require = [\"passive\"]",
            "collect.require[0] `passive` must be one of collect.figures",
        ),
        (
            "key = \"controller.force.kp\"",
            "key = \"environment.stiffness\"",
            "parameters[1].key `environment.stiffness` is already a parameter",
        ),
        (
            "key = \"phases[0].duration\"",
            "key = \"phases[0].durashun\"",
            "parameters[3], level 0",
        ),
    ] {
        assert!(good.contains(from), "{from}");
        let text = good.replace(from, to);
        let e = SweepFile::from_toml_str(&text, "small.toml")
            .and_then(|f| Plan::resolve(&f, &root(), "small.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(why) && e.contains("small.toml"), "{to}: {e}");
    }
}

#[test]
fn an_unknown_figure_stops_the_sweep_naming_it() {
    let text = small(0.03, 1, "").replace("\"tank.min_j\"", "\"tank.minimum_j\"");
    let plan = plan_of(&text);
    let dir = tmp("figure");
    let store = Store::open(&dir, &plan).unwrap();
    let e = run_batch(&plan, &[0], 1, &|_, _| {}, &|r| store.write(&r)).unwrap_err();
    assert!(matches!(e, SweepError::Figure { .. }), "{e}");
    let e = e.to_string();
    assert!(
        e.contains("`tank.minimum_j`") && e.contains("regulated"),
        "{e}"
    );
}

#[test]
fn a_directory_of_another_sweep_is_refused() {
    let dir = tmp("changed");
    Store::open(&dir, &plan_of(&small(0.03, 1, ""))).unwrap();
    let e = Store::open(&dir, &plan_of(&small(0.04, 1, "")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("holds the results of another sweep"), "{e}");
}

fn phorce() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phorce"))
}

#[test]
fn a_killed_sweep_resumes_keeping_what_it_wrote_and_gives_the_same_table() {
    let dir = tmp("kill");
    let file = dir.join("small.toml");
    // 16 runs of 0.4 s on one worker: long enough to be killed in the middle.
    let text = small(0.4, 4, "");
    std::fs::write(&file, &text).unwrap();
    let out = dir.join("out");
    let mut child = phorce()
        .args(["sweep", file.to_str().unwrap(), "--jobs", "1", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let runs = out.join("small/runs");
    let count = || {
        std::fs::read_dir(&runs).map_or(0, |d| {
            d.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".json"))
            })
            .count()
        })
    };
    let start = Instant::now();
    while count() < 2 {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no records after 300 s"
        );
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&runs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    assert!(
        kept.len() >= 2 && kept.len() < 16,
        "killed with {} of 16 runs done",
        kept.len()
    );
    assert!(!out.join("small/results.csv").exists());
    let second = phorce()
        .args(["sweep", file.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&second.stdout);
    assert!(second.status.success(), "{said}");
    assert!(
        said.contains(&format!("{} of 16 runs already done", kept.len())),
        "{said}"
    );
    for (p, b) in &kept {
        assert_eq!(&std::fs::read(p).unwrap(), b, "{} rewritten", p.display());
    }
    // The same table as an uninterrupted sweep (two workers, the library's path).
    let resumed = std::fs::read_to_string(out.join("small/results.csv")).unwrap();
    let fresh = run_local(&plan_of(&text), &tmp("kill-fresh"), 2);
    assert_eq!(resumed, fresh);
}

/// The shipped campaign's plan.
fn campaign() -> Plan {
    Plan::load(&root().join("scenarios/sweeps/wall-stiffness.toml")).unwrap()
}

#[test]
fn the_campaign_puts_the_same_situation_on_the_panda_under_every_fault() {
    // The Panda's robot, physics step, table and set-points are panda-polishing.toml's (a
    // second source: the scenario of the Panda's own polishing task), composed with every
    // fault overlay: contact-loss's longer hold and sensor-noise's fault survive the case.
    let plan = campaign();
    assert_eq!(plan.len(), 90);
    assert_eq!(
        plan.columns,
        ["environment.stiffness", "robot", "fault", "tank"]
    );
    let panda = ScenarioFile::load(&root().join("scenarios/robots/panda-polishing.toml")).unwrap();
    let base = ScenarioFile::load(&root().join("scenarios/faults/base.toml")).unwrap();
    let loss = ScenarioFile::load(&root().join("scenarios/faults/contact-loss.toml")).unwrap();
    let noise = ScenarioFile::load(&root().join("scenarios/faults/sensor-noise.toml")).unwrap();
    let mut seen = 0;
    for i in 0..plan.len() {
        let p = plan.point(i);
        let s = plan.scenario(i).unwrap();
        let fault = p.parameters[2].as_str().unwrap();
        let want = match fault {
            "none" => &base,
            "contact-loss" => &loss,
            "sensor-noise" => &noise,
            other => panic!("{other}"),
        };
        // The fault's own phases' durations and faults (kinds and starts), on either robot.
        let durations = |s: &ScenarioFile| s.phases.iter().map(|p| p.duration).collect::<Vec<_>>();
        assert_eq!(durations(&s), durations(want), "run {i}");
        assert_eq!(s.faults.len(), want.faults.len(), "run {i}");
        for (a, b) in s.faults.iter().zip(&want.faults) {
            assert_eq!(
                (&a.kind, a.start, a.duration),
                (&b.kind, b.start, b.duration)
            );
        }
        assert_eq!(s.environment.stiffness, p.parameters[0].as_f64().unwrap());
        if p.parameters[1] == "panda" {
            seen += 1;
            assert!(s.robot.urdf.is_some());
            for (mine, theirs) in [
                (&s.robot.urdf, &panda.robot.urdf),
                (
                    &s.robot.armature.as_ref().and_then(|a| a.file.clone()),
                    &panda.robot.armature.as_ref().and_then(|a| a.file.clone()),
                ),
            ] {
                // The same file, named from another directory.
                let a = std::fs::canonicalize(mine.as_ref().unwrap()).unwrap();
                let b = std::fs::canonicalize(theirs.as_ref().unwrap()).unwrap();
                assert_eq!(a, b, "run {i}");
            }
            assert_eq!(s.robot.joints, panda.robot.joints);
            assert_eq!(s.robot.frame, panda.robot.frame);
            assert_eq!(s.robot.q0_deg, panda.robot.q0_deg);
            assert_eq!(s.simulation.physics_step, panda.simulation.physics_step);
            assert_eq!(s.environment.height, panda.environment.height);
            assert_eq!(s.environment.edge_x, panda.environment.edge_x);
            for k in 0..2 {
                assert_eq!(
                    s.phases[k].setpoint_to, panda.phases[k].setpoint_to,
                    "run {i}"
                );
            }
        } else {
            assert_eq!(s.robot.urdf, None);
            assert_eq!(s.simulation.physics_step, base.simulation.physics_step);
            assert_eq!(s.environment.height, base.environment.height);
            for k in 0..2 {
                assert_eq!(
                    s.phases[k].setpoint_to, base.phases[k].setpoint_to,
                    "run {i}"
                );
            }
        }
    }
    assert_eq!(seen, 45);
}

/// Copies the Panda's model files into `d/models/` and writes `d/sweeps/panda.toml`: the
/// Panda (named relative to the sweep file) on Fig. 7(a)'s task cut to 0.02 s.
fn panda_sweep(d: &Path) -> PathBuf {
    std::fs::create_dir_all(d.join("models")).unwrap();
    std::fs::create_dir_all(d.join("sweeps")).unwrap();
    for f in ["panda.urdf", "panda_armature.json"] {
        std::fs::copy(root().join("models").join(f), d.join("models").join(f)).unwrap();
    }
    let file = d.join("sweeps/panda.toml");
    std::fs::write(
        &file,
        format!(
            r#"
name = "panda"
base = "{base}"
[[parameters]]
kind = "cases"
name = "robot"
cases = [
  {{ name = "panda", set = {{ robot = {{ urdf = "../models/panda.urdf", joints = "rigid", frame = "panda_hand_tcp", armature = {{ file = "../models/panda_armature.json" }}, q0_deg = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0] }}, "simulation.physics_step" = 1e-4, "phases[0].duration" = 0.02 }} }},
]
[collect]
figures = ["regulated", "books.controller_passive"]
require = ["regulated"]
"#,
            base = root().join("scenarios/paper-sim-a.toml").display()
        ),
    )
    .unwrap();
    file
}

#[test]
fn a_case_names_the_robot_files_relative_to_the_sweep_file_from_any_directory() {
    let d = tmp("anywhere");
    let file = panda_sweep(&d);
    // From a directory at another depth (`../models` from it is not the models' folder),
    // the sweep file named relatively.
    let elsewhere = d.join("a/b");
    std::fs::create_dir_all(&elsewhere).unwrap();
    assert!(file.is_file() && !elsewhere.join("../models").exists());
    let out = phorce()
        .current_dir(&elsewhere)
        .args([
            "sweep",
            "../../sweeps/panda.toml",
            "--jobs",
            "1",
            "--out",
            "out",
        ])
        .output()
        .unwrap();
    let said =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    // 0.02 s does not regulate: the run fails (exit 1), it does not error.
    assert_eq!(out.status.code(), Some(1), "{said}");
    let table = std::fs::read_to_string(elsewhere.join("out/panda/results.csv")).unwrap();
    let row = table.lines().nth(1).unwrap();
    assert!(row.contains(",fail,false,true,"), "{table}");
    // The failing run's file reruns alone from yet another directory.
    let failing = elsewhere.join("out/panda/failing/panda-000000.toml");
    let rerun = phorce()
        .current_dir(std::env::temp_dir())
        .args(["run", failing.to_str().unwrap(), "--out"])
        .arg(d.join("rerun"))
        .output()
        .unwrap();
    assert!(
        rerun.status.success(),
        "{}",
        String::from_utf8_lossy(&rerun.stderr)
    );
    let again = ScenarioFile::load(&failing).unwrap();
    assert_eq!(
        std::fs::canonicalize(again.robot.urdf.unwrap()).unwrap(),
        std::fs::canonicalize(d.join("models/panda.urdf")).unwrap()
    );
}

#[test]
fn collect_audit_gives_the_verdict_phorce_audit_gives() {
    // Fig. 7(a) cut to 0.05 s with the unified controller (passive, tests/cli_audit.rs) and
    // without its tank (eq. (9): not passive); the second method is `phorce audit` on each
    // run's scenario (exit 0 passive, 1 not).
    let text = format!(
        r#"
name = "audited"
base = "{base}"
[[parameters]]
kind = "list"
key = "controller.variant"
values = ["unified", "unified-no-tank"]
[[parameters]]
kind = "list"
key = "phases[0].duration"
values = [0.05]
[collect]
figures = ["books.controller_passive", "audit.verdict", "audit.passive", "audit.failed"]
audit = true
"#,
        base = root().join("scenarios/paper-sim-a.toml").display()
    );
    let plan = plan_of(&text);
    let d = tmp("audit");
    let table = run_local(&plan, &d.join("out"), 2);
    let rows: Vec<Vec<String>> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(
        table.lines().next().unwrap(),
        "index,name,controller.variant,phases[0].duration,status,books.controller_passive,\
         audit.verdict,audit.passive,audit.failed,scenario_hash,reason"
    );
    assert_eq!(rows[0][6], "passive", "{table}");
    assert_eq!(rows[0][7], "true");
    assert_eq!(rows[1][6], "violation", "{table}");
    assert_eq!(rows[1][7], "false");
    assert!(
        rows[1][8].contains("instantaneous (controller block)"),
        "{table}"
    );
    for (i, row) in rows.iter().enumerate() {
        let file = d.join(format!("run{i}.toml"));
        std::fs::write(&file, toml::to_string(&plan.scenario(i).unwrap()).unwrap()).unwrap();
        let out = phorce()
            .args(["audit", file.to_str().unwrap(), "--out"])
            .arg(d.join("audit"))
            .output()
            .unwrap();
        let code = if row[6] == "passive" { 0 } else { 1 };
        assert_eq!(
            out.status.code(),
            Some(code),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
    // Without collect.audit, an audit figure is refused naming it.
    let e = SweepFile::from_toml_str(&text.replace("audit = true", ""), "audited.toml")
        .and_then(|f| Plan::resolve(&f, &root(), "audited.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("collect.figures[1]") && e.contains("collect.audit = true"),
        "{e}"
    );
}

#[test]
fn per_run_fault_seeds_give_each_run_its_noise_and_the_same_table_from_any_worker_count() {
    // Fig. 7(a) cut to 0.1 s with white wrench noise from t = 0 (seed 42 in the file), two
    // draws at the one grid point: with the file's seed they are the same run, with per-run
    // seeds they differ in the noise and so in the force error.
    let text = |fault_seed: &str| {
        format!(
            r#"
name = "noisy"
base = "{base}"
seed = 5
samples = 2
fault_seed = "{fault_seed}"
[[parameters]]
kind = "cases"
name = "noise"
cases = [
  {{ name = "white", set = {{ faults = [{{ kind = "sensor-noise", start = 0.0, noise_std = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1], seed = 42 }}], "phases[0].duration" = 0.1 }} }},
]
[collect]
figures = ["phases[0].rms_force_error_n"]
"#,
            base = root().join("scenarios/paper-sim-a.toml").display()
        )
    };
    let figure = |table: &str| -> Vec<String> {
        table
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(4).unwrap().to_owned())
            .collect()
    };
    let same = run_local(&plan_of(&text("file")), &tmp("seed-file"), 1);
    let f = figure(&same);
    assert_eq!(f[0], f[1], "{same}");
    let plan = plan_of(&text("per-run"));
    let seeds: Vec<u64> = (0..2)
        .map(|i| plan.scenario(i).unwrap().faults[0].seed)
        .collect();
    // Not the file's seed, and one per run.
    assert!(
        seeds[0] != 42 && seeds[1] != 42 && seeds[0] != seeds[1],
        "{seeds:?}"
    );
    let one = run_local(&plan, &tmp("seed-one"), 1);
    let two = run_local(&plan, &tmp("seed-two"), 2);
    assert_eq!(one, two);
    let f = figure(&one);
    assert_ne!(f[0], f[1], "{one}");
}

/// The Panda sweep of [`panda_sweep`] resolved in `d` (its plan holds the robot's files by
/// absolute paths under `d`).
fn panda_plan(d: &Path) -> Plan {
    let file = panda_sweep(d);
    let text = std::fs::read_to_string(&file).unwrap();
    let sweep = SweepFile::from_toml_str(&text, "panda.toml").unwrap();
    Plan::resolve(&sweep, file.parent().unwrap(), "panda.toml").unwrap()
}

/// Issue 19's follow-up: the same sweep in two checkouts at different paths (a moved checkout)
/// has the same plan hash, so its output directory resumes, and its runs the same
/// `scenario_hash`: the robot's files enter by their contents. Another URDF content changes
/// both (the hash still names the robot).
#[test]
fn two_checkouts_at_different_paths_give_the_same_hashes() {
    let (a, b) = (tmp("checkout-a"), tmp("checkout-b").join("deeper/than/a"));
    let (pa, pb) = (panda_plan(&a), panda_plan(&b));
    // The plans do name their own checkouts' files.
    let sa = pa.scenario(0).unwrap();
    let sb = pb.scenario(0).unwrap();
    let (ua, ub) = (
        sa.robot.urdf.clone().unwrap(),
        sb.robot.urdf.clone().unwrap(),
    );
    assert!(ua.starts_with(&*a.to_string_lossy()), "{ua}");
    assert!(ub.starts_with(&*b.to_string_lossy()), "{ub}");
    assert_ne!(ua, ub);
    assert_eq!(pa.hash(), pb.hash());
    assert_eq!(scenario_hash(&sa), scenario_hash(&sb));
    // The output directory made in one checkout resumes in the other.
    let out = tmp("checkout-out");
    Store::open(&out, &pa).unwrap();
    Store::open(&out, &pb).unwrap();

    // One byte more in b's URDF: another robot, other hashes.
    let urdf = b.join("models/panda.urdf");
    let mut text = std::fs::read_to_string(&urdf).unwrap();
    text.push('\n');
    std::fs::write(&urdf, text).unwrap();
    let pb = Plan::resolve(
        &SweepFile::from_toml_str(
            &std::fs::read_to_string(b.join("sweeps/panda.toml")).unwrap(),
            "panda.toml",
        )
        .unwrap(),
        &b.join("sweeps"),
        "panda.toml",
    )
    .unwrap();
    assert_ne!(pa.hash(), pb.hash());
    assert_ne!(scenario_hash(&sa), scenario_hash(&pb.scenario(0).unwrap()));
    for d in [&a, &b, &out] {
        let _ = std::fs::remove_dir_all(d);
    }
}
