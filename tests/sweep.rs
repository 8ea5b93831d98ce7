//! Sweeps (issue 19): the same table from one worker and many, resume after a real kill,
//! overlays as parameters equal to the loader's own merge, failing runs written out and
//! rerunnable, and the sweep file's refusals naming their field.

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
