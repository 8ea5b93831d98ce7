//! `phorce model`: summary, samples JSON (checked against the Pinocchio fixture end to end),
//! and clean failures on bad input (non-zero exit, message, no panic).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn lwr3() -> PathBuf {
    root().join("models/lwr3.urdf")
}

fn phorce(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_phorce"))
        .args(args)
        .output()
        .expect("run phorce")
}

fn temp_file(name: &str, contents: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("phorce-cli-model-{}-{name}", std::process::id()));
    std::fs::write(&path, contents).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn assert_clean_failure(out: &Output, code: i32, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {stderr}");
    assert!(
        stderr.contains(needle),
        "stderr does not contain {needle:?}: {stderr}"
    );
    assert!(
        !stderr.contains("panicked") && !stderr.contains("backtrace"),
        "{stderr}"
    );
}

#[test]
fn summary_lists_dof_joints_frames_and_mass() {
    let out = phorce(&["model", s(&lwr3())]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("degrees of freedom: 7"), "{text}");
    for i in 1..=7 {
        assert!(text.contains(&format!("lwr3_joint_{i}")), "{text}");
    }
    assert!(text.contains("lwr3_ee"), "{text}");
    assert!(text.contains("total mass: 12.41"), "{text}");
    let j1 = text.find("lwr3_joint_1").unwrap();
    let j7 = text.find("lwr3_joint_7").unwrap();
    assert!(j1 < j7);
}

fn flat(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(a) => a.iter().for_each(|x| flat(x, out)),
        Value::Number(n) => out.push(n.as_f64().unwrap()),
        other => panic!("unexpected {other}"),
    }
}

#[test]
fn samples_match_the_pinocchio_fixture() {
    let fixture: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("dynamics/tests/fixtures/panda.json")).unwrap(),
    )
    .unwrap();
    let urdf = root()
        .join("dynamics/tests/fixtures")
        .join(fixture["urdf"].as_str().unwrap());
    let frame = fixture["frame"].as_str().unwrap();
    let samples = fixture["samples"].as_array().unwrap();
    let inputs: Vec<Value> = samples.iter().map(|s| s["input"].clone()).collect();
    let input_file = temp_file(
        "panda-samples.json",
        &serde_json::to_string(&inputs).unwrap(),
    );
    let out = phorce(&[
        "model",
        s(&urdf),
        "--ee",
        frame,
        "--samples",
        s(&input_file),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Value = serde_json::from_slice(&out.stdout).unwrap();
    let got = got.as_array().unwrap();
    assert_eq!(got.len(), samples.len());
    // The Panda fixture's joint order is ours (a serial chain), so entries compare directly.
    for (k, (g, e)) in got.iter().zip(samples).enumerate() {
        for key in ["M", "g", "c", "C", "tau", "qdd", "p", "R", "J"] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            flat(&g[key], &mut a);
            flat(&e["expected"][key], &mut b);
            assert_eq!(a.len(), b.len(), "sample {k} {key}");
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x - y).abs() <= 1e-9 * y.abs().max(1.0),
                    "sample {k} {key}: {x} vs {y}"
                );
            }
        }
    }
    let _ = std::fs::remove_file(input_file);
}

#[test]
fn samples_give_p0_at_q0_on_lwr3() {
    let q0 = [
        0.0,
        0.0,
        0.0,
        -90.0f64.to_radians(),
        0.0,
        90.0f64.to_radians(),
        0.0,
    ];
    let z7 = vec![0.0; 7];
    let sample = serde_json::json!([{"q": q0, "qd": z7, "qdd": z7, "tau": z7}]);
    let file = temp_file("lwr3-q0.json", &sample.to_string());
    let out = phorce(&[
        "model",
        s(&lwr3()),
        "--ee",
        "lwr3_ee",
        "--samples",
        s(&file),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let p: Vec<f64> = v[0]["p"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (p[0] + 0.39).abs() < 1e-12 && p[1].abs() < 1e-12 && (p[2] - 0.71).abs() < 1e-12,
        "{p:?}"
    );
    assert_eq!(v[0]["M"].as_array().unwrap().len(), 7);
    assert_eq!(v[0]["J"].as_array().unwrap().len(), 6);
    assert_eq!(v[0]["J"][0].as_array().unwrap().len(), 7);
    let _ = std::fs::remove_file(file);
}

#[test]
fn unknown_ee_frame_lists_the_valid_frames() {
    let out = phorce(&["model", s(&lwr3()), "--ee", "no_such_frame"]);
    assert_clean_failure(&out, 2, "unknown frame `no_such_frame`");
    assert_clean_failure(&out, 2, "lwr3_ee");
    assert_clean_failure(&out, 2, "lwr3_link_3");
}

#[test]
fn wrong_sample_sizes_report_expected_and_found() {
    let (z7, z6) = (vec![0.0; 7], vec![0.0; 6]);
    let sample = serde_json::json!([
        {"q": z7, "qd": z7, "qdd": z7, "tau": z7},
        {"q": z7, "qd": z6, "qdd": z7, "tau": z7}
    ]);
    let file = temp_file("wrong-size.json", &sample.to_string());
    let out = phorce(&["model", s(&lwr3()), "--samples", s(&file)]);
    assert_clean_failure(
        &out,
        2,
        "sample 1: wrong size for qd: expected nv = 7, got 6",
    );
    let file2 = temp_file("not-json.json", "[{\"q\": [1, 2");
    let out = phorce(&["model", s(&lwr3()), "--samples", s(&file2)]);
    assert_clean_failure(&out, 2, "expected a JSON array");
    let _ = std::fs::remove_file(file);
    let _ = std::fs::remove_file(file2);
}

#[test]
fn malformed_or_unsupported_urdf_fails_cleanly() {
    let broken = temp_file("broken.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
    let out = phorce(&["model", s(&broken)]);
    assert_clean_failure(&out, 2, "cannot read URDF");
    assert_clean_failure(&out, 2, "does not close <link name=\"a\">");
    let no_parent = temp_file(
        "no-parent.urdf",
        "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j1\" type=\"fixed\"><child link=\"b\"/></joint></robot>",
    );
    let out = phorce(&["model", s(&no_parent)]);
    assert_clean_failure(
        &out,
        2,
        "line 2: <joint name=\"j1\"> has no <parent link=...>",
    );
    let _ = std::fs::remove_file(no_parent);
    let floating = temp_file(
        "floating.urdf",
        r#"<robot name="f"><link name="a"/><link name="b"/>
           <joint name="free_flyer" type="floating"><parent link="a"/><child link="b"/></joint></robot>"#,
    );
    let out = phorce(&["model", s(&floating)]);
    assert_clean_failure(&out, 2, "<joint name=\"free_flyer\">");
    let dangling = temp_file(
        "dangling.urdf",
        r#"<robot name="d"><link name="a"/>
           <joint name="j" type="revolute"><parent link="a"/><child link="ghost"/><axis xyz="0 0 1"/>
           <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
    );
    let out = phorce(&["model", s(&dangling)]);
    assert_clean_failure(
        &out,
        2,
        "<joint name=\"j\"> refers to unknown child link `ghost`",
    );
    let out = phorce(&["model", "/nonexistent/robot.urdf"]);
    assert_clean_failure(&out, 2, "/nonexistent/robot.urdf");
    for f in [broken, floating, dangling] {
        let _ = std::fs::remove_file(f);
    }
}
