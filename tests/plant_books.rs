//! The runner's plant diagram closes its books in contact, for every robot it runs: the
//! flexible and the rigid LWR-III (`models/`), at `Const<7>` and at `Dyn`, and the rigid Panda
//! of the benches' fixture (`Dyn`), each started 1 mm into a wall and driven with a push.
//!
//! The check is independent of the ledger's storages: the plant's energy `H` is recomputed
//! from the joint state by the dynamics algorithms (`½q̇ᵀMq̇ + V_g`, `½(θ−q)ᵀK(θ−q)`,
//! `½θ̇ᵀBθ̇`, the wall's `½kδ²`), the motor work is `Σ τᵀΔθ` (exact under zero-order hold),
//! and `H(t) − H(0) − (W_motor + W_push − E_joint − E_env)` must vanish to RK4's accuracy.
//! Tolerance: 10⁻⁶ of the energy turned over (`phorce audit`'s bound for RK4, see
//! `docs/reproduction.md`).

use nalgebra::{DefaultAllocator, Dim, Dyn, OVector, Vector3};
use phorce::runner::diagram::{JointState, PlantDiagram};
use phorce::runner::setup;
use phorce_dynamics::algorithms::{gravity, kinetic_energy, potential_energy};
use phorce_dynamics::blocks::frame_pose;
use phorce_dynamics::environment::{Environment, Wall};
use phorce_dynamics::{FlexibleJointModel, JointAllocator, RobotData, RobotModel, urdf};

/// Drives `rigid` (flexible when `flexible` is given) from rest at `q0`, 1 mm into a wall,
/// for 0.3 s and returns (books residual, energy turned over, whether it touched the wall).
fn books<D>(
    rigid: &RobotModel<D>,
    flexible: Option<&FlexibleJointModel<D>>,
    frame: &str,
    q0: &OVector<f64, D>,
    h: f64,
) -> (f64, f64, bool)
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    let frame = rigid.frame_id(frame).unwrap();
    let mut data = RobotData::new(rigid);
    let g = gravity(rigid, &mut data, q0).unwrap().clone_owned();
    let mut x0 = JointState::zeros(q0.shape_generic().0);
    x0.q.copy_from(q0);
    x0.theta.copy_from(q0);
    if let Some(f) = flexible {
        // Motors at ζ(q0): the springs hold the links against gravity.
        x0.theta += g.component_div(f.stiffness());
    }
    let p = frame_pose(rigid, &mut data, q0, frame)
        .unwrap()
        .translation
        .vector;
    let wall = Wall::try_new(
        Vector3::new(0.0, 0.0, p.z + 1e-3),
        Vector3::new(0.0, 0.0, 1.0),
        2000.0,
        20.0,
    )
    .unwrap();
    let mut plant =
        PlantDiagram::new(rigid.clone(), flexible, frame, Box::new(wall), true, &x0, h).unwrap();
    // Gravity compensation at q0 and 2 N·m more on the shoulder pitch: the arm swings into
    // the wall and bounces; a 3 N sideways push in the middle.
    let mut tau = g.clone();
    tau[1] += 2.0;
    let energy = |j: &JointState<D>, data: &mut RobotData<D>| {
        let mut h = kinetic_energy(rigid, data, &j.q, &j.qd).unwrap()
            + potential_energy(rigid, data, &j.q).unwrap();
        if let Some(f) = flexible {
            h += f.spring_energy(&j.q, &j.theta) + f.motor_kinetic_energy(&j.theta_d);
        }
        let pose = frame_pose(rigid, data, &j.q, frame).unwrap();
        h + wall.contact(&pose, &nalgebra::Vector6::zeros()).storage
    };
    let mut j = plant.joints();
    let h0 = energy(&j, &mut data);
    let (mut motor_work, mut turnover) = (0.0, 0.0);
    let mut touched = false;
    let steps = (0.3 / h).round() as usize;
    for k in 0..steps {
        let push = if k > steps / 3 && k < steps / 2 {
            Vector3::new(0.0, 3.0, 0.0)
        } else {
            Vector3::zeros()
        };
        let theta = j.theta.clone();
        plant.step(&tau, &push).unwrap();
        plant.joints_into(&mut j);
        let w = tau.dot(&(&j.theta - &theta));
        motor_work += w;
        turnover += w.abs();
        touched |= plant.view().contact.in_contact;
    }
    let h1 = energy(&j, &mut data);
    let residual = h1
        - h0
        - (motor_work + plant.push_work()
            - plant.joint_dissipation()
            - plant.environment_dissipation());
    turnover +=
        plant.push_work().abs() + plant.joint_dissipation() + plant.environment_dissipation();
    (residual, turnover, touched)
}

fn check(name: &str, (residual, turnover, touched): (f64, f64, bool)) {
    println!("{name}: residual {residual:.3e} J of {turnover:.3e} J turned over");
    assert!(touched, "{name}: the wall was never touched");
    assert!(turnover > 0.1, "{name}: nothing happened ({turnover} J)");
    assert!(
        residual.abs() < 1e-6 * turnover,
        "{name}: books residual {residual:e} J of {turnover:e} J"
    );
}

fn lwr3_q0() -> [f64; 7] {
    [0.0, 0.3, 0.0, -1.4, 0.0, 1.2, 0.0]
}

#[test]
fn the_lwr3_plants_close_their_books_in_contact_const_and_dyn() {
    let (rigid, flexible) = setup::lwr3().unwrap();
    let q0 = nalgebra::SVector::<f64, 7>::from(lwr3_q0());
    check(
        "flexible LWR-III (Const<7>)",
        books(&rigid, Some(&flexible), "lwr3_ee", &q0, 5e-5),
    );
    check(
        "rigid LWR-III (Const<7>)",
        books(&rigid, None, "lwr3_ee", &q0, 5e-5),
    );
    let rigid_d =
        urdf::parse_str::<Dyn>(include_str!("../models/lwr3.urdf"), "models/lwr3.urdf").unwrap();
    let flexible_d = FlexibleJointModel::from_json_str(
        rigid_d.clone(),
        include_str!("../models/lwr3_flexible.json"),
    )
    .unwrap();
    let q0_d = OVector::<f64, Dyn>::from_row_slice(&lwr3_q0());
    check(
        "flexible LWR-III (Dyn)",
        books(&rigid_d, Some(&flexible_d), "lwr3_ee", &q0_d, 5e-5),
    );
}

#[test]
fn the_rigid_panda_closes_its_books_in_contact() {
    let panda = urdf::parse_str::<Dyn>(
        include_str!("../benches/fixtures/panda_arm_fingers_fixed.urdf"),
        "benches/fixtures/panda_arm_fingers_fixed.urdf",
    )
    .unwrap();
    let q0 = OVector::<f64, Dyn>::from_row_slice(&[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]);
    check(
        "rigid Panda (Dyn)",
        books(&panda, None, "panda_hand_tcp", &q0, 1e-4),
    );
}

/// A shipped scenario with contact, cut to `duration` seconds, run by the runner: its plant
/// books (`books.plant_residual_j`, recomputed from the recorded storages against the motor
/// work `Σ τᵀΔθ`, the pushes' work and the ledger's dissipations) close to RK4's accuracy,
/// 10⁻⁶ of the energy turned over (`books.plant_scale_j`), and the end effector touched.
fn scenario_books(file: &str, duration: f64) -> phorce::runner::RunMetrics {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let mut s = phorce::scenario::ScenarioFile::load(&path).unwrap();
    s.variants.clear();
    let mut left = duration;
    for p in &mut s.phases {
        p.duration = p.duration.min(left);
        left -= p.duration;
    }
    s.phases.retain(|p| p.duration > 0.0);
    let out = phorce::runner::run(&phorce::runner::RunSpec::main(&s), &mut |_| {}).unwrap();
    let m = out.metrics;
    let b = &m.books;
    println!(
        "{file}: plant residual {:.3e} J of {:.3e} J, first contact {:?} s",
        b.plant_residual_j, b.plant_scale_j, m.first_contact_s
    );
    assert_eq!(m.diverged_at_s, None, "{file}");
    assert!(m.first_contact_s.is_some(), "{file}: no contact");
    assert!(
        b.plant_residual_j.abs() < 1e-6 * b.plant_scale_j,
        "{file}: books residual {:e} J of {:e} J",
        b.plant_residual_j,
        b.plant_scale_j
    );
    m
}

/// One test per robot the runner ships a scenario for, each run through `[robot]`: the
/// flexible LWR-III (Fig. 7(a)), the rigid LWR-III with its armature, the rigid Panda with
/// its armature (`Const<7>`) and the 6-joint UR5 (`Dyn`), 0.6 s each (contact is made at
/// 0.1-0.3 s).
#[test]
fn every_robot_closes_its_books_in_a_scenario_with_contact() {
    scenario_books("scenarios/paper-sim-a.toml", 0.6);
    scenario_books("scenarios/robots/lwr3-rigid-fig7.toml", 0.6);
    scenario_books("scenarios/robots/panda-fig7.toml", 0.6);
    scenario_books("scenarios/robots/ur5-fig7.toml", 0.6);
}
