//! The `phorce` command's main job (the core demo until the paper's scenarios exist).

use std::process::Command;

fn phorce() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phorce"))
}

#[test]
fn the_demo_runs_writes_its_outputs_and_closes_the_energy_books() {
    let dir = std::env::temp_dir().join(format!("phorce-demo-{}", std::process::id()));
    let out = phorce().args(["demo", "--out"]).arg(&dir).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("running the core demo"), "{stdout}");
    let last = stdout.lines().last().unwrap();
    let value: f64 = last
        .strip_prefix("energy balance residual: ")
        .and_then(|v| v.strip_suffix(" J"))
        .unwrap_or_else(|| panic!("last line: {last}"))
        .parse()
        .unwrap();
    assert!(value.abs() < 1e-12, "{value}");
    let csv = std::fs::read_to_string(dir.join("demo/timeseries.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 1000, "header + 10 s at 100 Hz");
    let summary = std::fs::read_to_string(dir.join("demo/summary.json")).unwrap();
    assert!(summary.contains("\"integrator\": \"implicit-midpoint\""));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unwritable_output_directory_is_bad_input() {
    let file = std::env::temp_dir().join(format!("phorce-demo-file-{}", std::process::id()));
    std::fs::write(&file, "not a directory").unwrap();
    let out = phorce()
        .args(["demo", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.starts_with("error: cannot create "), "{stderr}");
    assert!(!stderr.contains("panicked"));
    std::fs::remove_file(&file).unwrap();
}
