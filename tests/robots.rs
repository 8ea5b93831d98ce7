//! `[robot]` on any robot: a URDF and an end-effector frame, rigid or flexible joints, joint
//! data inline or from a file, the armature of rigid drives; and bad robot input refused with
//! exit code 2, naming the file and the field, before anything runs.

use std::path::{Path, PathBuf};
use std::process::Command;

use phorce::scenario::ScenarioFile;
use phorce::scenario::schema::Joints;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("phorce-robots-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `scenarios/robots/panda-fig7.toml` with its `[robot]` table replaced by `robot`, written
/// into `dir` (its paths then name files relative to `dir`).
fn with_robot(dir: &Path, robot: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/robots/panda-fig7.toml")).unwrap();
    let start = text.find("[robot]").unwrap();
    let end = text.find("[controller]").unwrap();
    let out = format!("{}{robot}\n\n{}", &text[..start], &text[end..]);
    let path = dir.join("scenario.toml");
    std::fs::write(&path, out).unwrap();
    path
}

fn models(name: &str) -> String {
    root().join("models").join(name).display().to_string()
}

#[test]
fn robot_paths_are_relative_to_the_scenario_and_data_comes_from_files_or_inline() {
    let s = ScenarioFile::load(&root().join("scenarios/robots/panda-fig7.toml")).unwrap();
    let r = s.robot.resolved.as_ref().unwrap();
    assert_eq!(r.joints, 7);
    assert!(
        r.urdf_name.ends_with("models/panda.urdf"),
        "{}",
        r.urdf_name
    );
    assert_eq!(r.armature.as_deref(), Some(&[0.1; 7][..]));
    assert_eq!(s.robot.joints, Joints::Rigid);
    // The UR5: six joints, armature by joint name.
    let s = ScenarioFile::load(&root().join("scenarios/robots/ur5-fig7.toml")).unwrap();
    assert_eq!(s.robot.resolved.as_ref().unwrap().joints, 6);
    // The default robot is the shipped LWR-III with its flexible-joint file; `kind` is
    // accepted as the old name of `joints`.
    let s = ScenarioFile::load(&root().join("scenarios/paper-sim-a.toml")).unwrap();
    let r = s.robot.resolved.as_ref().unwrap();
    assert_eq!((r.joints, s.robot.joints), (7, Joints::Flexible));
    assert!(r.flexible.is_some() && r.armature.is_none());
    // Inline flexible data on a URDF: the same model as the file gives.
    let dir = tmp("inline");
    let path = with_robot(
        &dir,
        &format!(
            "[robot]\nurdf = \"{}\"\njoints = \"flexible\"\nframe = \"lwr3_ee\"\n\
             q0_deg = [0.0, 0.0, 0.0, -90.0, 0.0, 90.0, 0.0]\n\
             flexible = {{ stiffness = [15000.0, 15000.0, 10000.0, 10000.0, 5000.0, 5000.0, 5000.0], \
             motor_inertia = [0.4, 0.4, 0.3, 0.3, 0.2, 0.2, 0.2], damping = [10.0, 10.0, 7.0, 7.0, 4.0, 4.0, 4.0] }}",
            models("lwr3.urdf")
        ),
    );
    let inline = ScenarioFile::load(&path).unwrap();
    let rigid = inline
        .robot
        .resolved
        .as_ref()
        .unwrap()
        .rigid::<nalgebra::Dyn>()
        .unwrap();
    let a = inline
        .robot
        .resolved
        .as_ref()
        .unwrap()
        .flexible(&rigid)
        .unwrap()
        .unwrap();
    let b = phorce_dynamics::FlexibleJointModel::from_json_str(
        rigid.clone(),
        include_str!("../models/lwr3_flexible.json"),
    )
    .unwrap();
    assert_eq!(a.stiffness(), b.stiffness());
    assert_eq!(a.motor_inertia(), b.motor_inertia());
    assert_eq!(a.damping(), b.damping());
}

/// Every kind of bad robot input: exit code 2, before any run, with the scenario file, the
/// field and the robot file in the message.
#[test]
fn bad_robot_input_is_refused_naming_the_file_and_the_field() {
    let dir = tmp("bad");
    let panda = std::fs::read_to_string(models("panda.urdf")).unwrap();
    let nan = dir.join("nan.urdf");
    std::fs::write(&nan, panda.replacen("ixx=\"0.00315\"", "ixx=\"NaN\"", 1)).unwrap();
    let not_pd = dir.join("not-pd.urdf");
    // A principal moment larger than the sum of the other two (triangle inequality).
    std::fs::write(&not_pd, panda.replacen("ixx=\"0.00315\"", "ixx=\"0.5\"", 1)).unwrap();
    let short_armature = dir.join("armature.json");
    std::fs::write(
        &short_armature,
        r#"{"joints": [{"name": "panda_joint1", "armature": 0.1}]}"#,
    )
    .unwrap();
    let q7 = "q0_deg = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]";
    let urdf = models("panda.urdf");
    let cases = [
        (
            format!(
                "[robot]\nurdf = \"{urdf}\"\njoints = \"rigid\"\nframe = \"no_such_frame\"\n{q7}"
            ),
            vec![
                "robot.frame",
                "panda.urdf",
                "no_such_frame",
                "panda_hand_tcp",
            ],
        ),
        (
            format!(
                "[robot]\nurdf = \"{urdf}\"\njoints = \"rigid\"\nframe = \"panda_hand_tcp\"\n\
                 q0_deg = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0]"
            ),
            vec!["robot.q0_deg", "must have 7 entries", "panda.urdf", "got 6"],
        ),
        (
            format!(
                "[robot]\nurdf = \"{}\"\njoints = \"rigid\"\nframe = \"panda_hand_tcp\"\n{q7}",
                nan.display()
            ),
            vec!["robot.urdf", "nan.urdf", "panda_link0"],
        ),
        (
            format!(
                "[robot]\nurdf = \"{}\"\njoints = \"rigid\"\nframe = \"panda_hand_tcp\"\n{q7}",
                not_pd.display()
            ),
            vec!["robot.urdf", "not-pd.urdf", "panda_link0"],
        ),
        (
            format!(
                "[robot]\nurdf = \"{urdf}\"\njoints = \"rigid\"\nframe = \"panda_hand_tcp\"\n{q7}\n\
                 armature = {{ file = \"armature.json\" }}"
            ),
            vec!["robot.armature.file", "armature.json", "panda_joint2"],
        ),
        (
            format!(
                "[robot]\nurdf = \"{urdf}\"\njoints = \"rigid\"\nframe = \"panda_hand_tcp\"\n{q7}\n\
                 armature = {{ values = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, -1.0] }}"
            ),
            vec!["robot.armature.values", "armature[6] = -1"],
        ),
        (
            format!(
                "[robot]\nurdf = \"{urdf}\"\njoints = \"flexible\"\nframe = \"panda_hand_tcp\"\n{q7}"
            ),
            vec![
                "robot.flexible",
                "panda.urdf",
                "stiffness and motor inertia",
            ],
        ),
        (
            format!(
                "[robot]\nurdf = \"{urdf}\"\njoints = \"flexible\"\nframe = \"panda_hand_tcp\"\n{q7}\n\
                 flexible = {{ stiffness = [1e4, 1e4, 1e4, 1e4, 1e4, 1e4], motor_inertia = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1] }}"
            ),
            vec!["robot.flexible", "stiffness has 6 entries", "7 joints"],
        ),
        (
            format!(
                "[robot]\nurdf = \"{}\"\njoints = \"rigid\"\nframe = \"panda_hand_tcp\"\n{q7}",
                dir.join("missing.urdf").display()
            ),
            vec!["robot.urdf", "cannot read", "missing.urdf"],
        ),
        (
            format!(
                "[robot]\nurdf = \"{urdf}\"\njoints = \"stiff\"\nframe = \"panda_hand_tcp\"\n{q7}"
            ),
            vec!["unknown variant `stiff`", "rigid", "flexible"],
        ),
    ];
    for (robot, expected) in cases {
        let path = with_robot(&dir, &robot);
        let o = Command::new(env!("CARGO_BIN_EXE_phorce"))
            .args(["run", "--no-plots", "--out"])
            .arg(dir.join("out"))
            .arg(&path)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{robot}: {e}");
        assert!(e.contains("scenario.toml"), "{robot}: {e}");
        for what in expected {
            assert!(e.contains(what), "{robot}: `{what}` not in: {e}");
        }
        assert!(
            !dir.join("out/panda-fig7").exists(),
            "{robot}: something ran"
        );
    }
}

/// The rigid LWR-III without its drives' armature: a 8.7e-5 kg·m² wrist under Table I's
/// gains at 1 kHz, whose sampled loop is unstable (it diverged before the check): refused
/// before it runs, naming the rate and the remedy; with the armature it is accepted.
#[test]
fn a_sampled_loop_that_would_diverge_is_refused() {
    use phorce::runner::{RunError, RunSpec, run};
    let path = root().join("scenarios/robots/lwr3-rigid-fig7.toml");
    let mut s = ScenarioFile::load(&path).unwrap();
    s.robot.armature = None;
    s.robot.resolved = None;
    s.phases[0].duration = 0.01;
    match run(&RunSpec::main(&s), &mut |_| {}) {
        Err(e @ RunError::SampledLoop { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("controller.rate_hz = 1000 Hz")
                    && m.contains("D h/m")
                    && m.contains("robot.armature"),
                "{m}"
            );
        }
        other => panic!("not refused: {:?}", other.map(|o| o.metrics.diverged_at_s)),
    }
    let s = ScenarioFile::load(&path).unwrap();
    let mut short = s.clone();
    short.phases[0].duration = 0.01;
    let out = run(&RunSpec::main(&short), &mut |_| {}).unwrap();
    // The accepted run reports its loop in the summary (`physics_step`): stable, so a
    // spectral radius below 1, and a discrete damping below the necessary bound 2.
    let step = &out.metrics.physics_step;
    let (radius, damping) = (
        step.sampled_loop_spectral_radius.unwrap(),
        step.sampled_loop_discrete_damping.unwrap(),
    );
    assert!(radius > 0.0 && radius <= 1.0 + 1e-9, "{radius}");
    assert!(damping > 0.0 && damping < 2.0, "{damping}");
    // A controller without a spring (force control) has no sampled impedance loop to report.
    let mut force = short.clone();
    force.controller.variant = "force".into();
    let out = run(&RunSpec::main(&force), &mut |_| {}).unwrap();
    assert_eq!(out.metrics.physics_step.sampled_loop_spectral_radius, None);
}
