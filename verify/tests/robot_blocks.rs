//! Cross-crate audits: phorce-dynamics' robot blocks (the 7-DOF LWR-III-like arm, rigid and
//! flexible-joint) pass the instantaneous audit on random states within the joint limits.
//! These are the plant side of the paper's closed loop; the controller side comes with the
//! unified controller.

use nalgebra::Dyn;
use phorce_dynamics::blocks::{FlexibleJointDiagram, RigidBodyBlock};
use phorce_dynamics::{FlexibleJointModel, RobotModel, urdf};
use phorce_verify::instantaneous::InstantaneousAudit;
use phorce_verify::proptest::prelude::*;
use phorce_verify::strategies::{JointLimits, JointState, joint_state};

fn models_dir() -> String {
    format!("{}/../models", env!("CARGO_MANIFEST_DIR"))
}

fn lwr3() -> RobotModel<Dyn> {
    urdf::load_file(format!("{}/lwr3.urdf", models_dir())).unwrap()
}

fn flexible() -> FlexibleJointModel<Dyn> {
    let json = std::fs::read_to_string(format!("{}/lwr3_flexible.json", models_dir())).unwrap();
    FlexibleJointModel::from_json_str(lwr3(), &json).unwrap()
}

/// Link states within the limits, spring deflections within ±0.02 rad, motor velocities within
/// ±2 rad/s, motor torques within ±100 N·m.
fn flexible_cases(
    fj: &FlexibleJointDiagram<Dyn>,
    limits: &JointLimits,
) -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    let n = fj.joints();
    let layout = FlexibleJointDiagram::<Dyn>::try_new(&flexible()).unwrap();
    (
        joint_state(limits),
        prop::collection::vec(-0.02..0.02f64, n),
        prop::collection::vec(-2.0..2.0f64, n),
        prop::collection::vec(-100.0..100.0f64, n),
    )
        .prop_map(
            move |(s, phi, thd, tau): (JointState, Vec<f64>, Vec<f64>, Vec<f64>)| {
                let theta: Vec<f64> = s.q.iter().zip(&phi).map(|(q, p)| q + p).collect();
                let mut x = vec![0.0; 5 * n];
                layout.state_into(s.q.as_slice(), s.v.as_slice(), &theta, &thd, &mut x);
                (x, tau)
            },
        )
}

#[test]
fn the_flexible_joint_lwr3_passes_the_instantaneous_audit() {
    let fj = FlexibleJointDiagram::try_new(&flexible()).unwrap();
    let limits = JointLimits::from_model(&lwr3(), core::f64::consts::PI, 2.0).unwrap();
    let r = InstantaneousAudit::new(&fj.diagram)
        .with_name("flexible-joint lwr3")
        .with_cases(48)
        .with_balance(true)
        .run(flexible_cases(&fj, &limits))
        .unwrap();
    assert!(r.verdict.is_pass(), "{r}");
}

#[test]
fn the_rigid_lwr3_passes_the_instantaneous_audit() {
    let robot = RigidBodyBlock::new(lwr3());
    let limits = JointLimits::from_model(robot.model(), core::f64::consts::PI, 2.0).unwrap();
    let cases = (
        joint_state(&limits),
        prop::collection::vec(-100.0..100.0f64, 7),
    )
        .prop_map(|(s, tau)| (s.stacked(), tau));
    let r = InstantaneousAudit::new(&robot)
        .with_cases(48)
        .with_balance(true)
        .run(cases)
        .unwrap();
    assert!(r.verdict.is_pass(), "{r}");
}

/// A preview of the throughput target (≥ 10⁴ cases/s for the 7-DOF flexible-joint *closed
/// loop*): the plant alone, in release: `cargo test -p phorce-verify --release --test
/// robot_blocks -- --ignored --nocapture`.
#[test]
#[ignore = "timing; run in release by hand"]
fn throughput_on_the_flexible_joint_lwr3() {
    let fj = FlexibleJointDiagram::try_new(&flexible()).unwrap();
    let limits = JointLimits::from_model(&lwr3(), core::f64::consts::PI, 2.0).unwrap();
    let n = 20_000;
    let t0 = std::time::Instant::now();
    let r = InstantaneousAudit::new(&fj.diagram)
        .with_cases(n)
        .run(flexible_cases(&fj, &limits))
        .unwrap();
    let dt = t0.elapsed().as_secs_f64();
    assert!(r.verdict.is_pass(), "{r}");
    println!(
        "flexible-joint lwr3 (35 states, 7 inputs): {n} cases in {dt:.3} s = {:.0} cases/s",
        n as f64 / dt
    );
}
