//! No heap allocation when evaluating the robot blocks, the environments and their
//! compositions, or when stepping a simulation of them, after construction.
//!
//! phorce-core's counting allocator counts allocations of the current thread only while
//! `allocations` runs, so tests running in parallel do not disturb each other.

use nalgebra::{Const, DVector, Dyn, Isometry3, Vector3, Vector6};
use phorce_core::block::{Block, observe_scratch_len};
use phorce_core::diagram::DiagramBuilder;
use phorce_core::integrators::{ImplicitMidpoint, Rk4};
use phorce_core::simulation::Simulation;
use phorce_core::testing::{CountingAllocator, allocations};
use phorce_dynamics::blocks::{
    FlexibleJointDiagram, JointSpringBlock, MotorBlock, RigidBodyBlock, add_flexible_joint_robot,
    frame_pose, wire_environment,
};
use phorce_dynamics::environment::{
    Environment, EnvironmentBlock, EnvironmentSum, SpringDamper, Table, TableParams,
    TangentialFriction, Wall,
};
use phorce_dynamics::{FlexibleJointModel, RobotData, RobotModel, urdf};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn models_dir() -> String {
    format!("{}/../models", env!("CARGO_MANIFEST_DIR"))
}

fn lwr3<D: nalgebra::Dim>() -> RobotModel<D> {
    urdf::load_file(format!("{}/lwr3.urdf", models_dir())).unwrap()
}

const Q0: [f64; 7] = [0.0, 0.3, 0.0, -1.5, 0.0, 1.5, 0.0];

/// Evaluates every method of the block's hot path once, with the block's workspace
/// ([`Block::workspace`], created outside the count as a simulation creates it once).
fn exercise(block: &dyn Block, x: &[f64], u: &[f64]) -> usize {
    let mut scratch = vec![0.0; observe_scratch_len(block)];
    let mut dx = vec![0.0; x.len()];
    let mut y = vec![0.0; u.len()];
    let mut ws = block.workspace();
    allocations(|| {
        let h = block.storage_in(x, &mut ws);
        block.output_in(0.0, x, u, &mut y, &mut scratch, &mut ws);
        block.derivative_in(0.0, x, u, &mut dx, &mut scratch, &mut ws);
        let d = block.dissipation_in(0.0, x, u, &mut scratch, &mut ws);
        std::hint::black_box((h, d));
    })
}

/// The same evaluations through the plain methods (no workspace).
fn exercise_plain(block: &dyn Block, x: &[f64], u: &[f64]) -> usize {
    let mut scratch = vec![0.0; observe_scratch_len(block)];
    let mut dx = vec![0.0; x.len()];
    let mut y = vec![0.0; u.len()];
    allocations(|| {
        let h = block.storage(x);
        block.output(0.0, x, u, &mut y, &mut scratch);
        block.derivative(0.0, x, u, &mut dx, &mut scratch);
        let d = block.dissipation(0.0, x, u, &mut scratch);
        std::hint::black_box((h, d));
    })
}

#[test]
fn robot_blocks_do_not_allocate() {
    let mut x = vec![0.0; 14];
    x[..7].copy_from_slice(&Q0);
    x[7..].fill(0.3);
    let tau = [1.0; 14];
    let rigid = RigidBodyBlock::new(lwr3::<Dyn>()).with_external_port();
    assert_eq!(exercise(&rigid, &x, &tau), 0, "RigidBodyBlock<Dyn>");
    let rigid = RigidBodyBlock::new(lwr3::<Const<7>>());
    assert_eq!(
        exercise(&rigid, &x, &tau[..7]),
        0,
        "RigidBodyBlock<Const<7>>"
    );
    // Without its workspace the rigid body evaluates in a temporary one (its documented
    // cost: allocations on every call); the blocks without a workspace allocate nothing
    // either way.
    assert!(
        exercise_plain(&rigid, &x, &tau[..7]) > 0,
        "the plain path's temporary"
    );
    let motor = MotorBlock::<Dyn>::try_new(&[0.3; 7]).unwrap();
    assert_eq!(exercise(&motor, &x, &tau), 0, "MotorBlock");
    assert_eq!(exercise_plain(&motor, &x, &tau), 0, "MotorBlock, plain");
    let spring = JointSpringBlock::<Dyn>::try_new(&[1e4; 7])
        .unwrap()
        .with_damping(&[5.0; 7])
        .unwrap();
    assert_eq!(exercise(&spring, &x[..7], &tau), 0, "JointSpringBlock");
}

#[test]
fn environments_do_not_allocate() {
    let floor = Wall::try_new(Vector3::zeros(), Vector3::z(), 1e4, 20.0).unwrap();
    let table = Table::try_new(TableParams::default()).unwrap();
    let env = EnvironmentSum::new()
        .with(TangentialFriction::try_new(floor, 0.3, 1e-3, 1.0).unwrap())
        .with(TangentialFriction::try_new(table, 0.3, 1e-3, 1.0).unwrap())
        .with(SpringDamper::isotropic(Isometry3::identity(), 100.0, 3.0, 2.0, 0.1).unwrap());
    let pose = Isometry3::translation(-0.001, 0.0, -0.001);
    let twist = Vector6::new(0.1, 0.2, -0.1, 0.3, -0.2, 0.1);
    let n = allocations(|| {
        std::hint::black_box(env.contact(&pose, &twist));
    });
    assert_eq!(n, 0, "Environment::contact");
    let block = EnvironmentBlock::new(env);
    let mut x = [0.0; 7];
    EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x);
    assert_eq!(
        exercise(&block, &x, twist.as_slice()),
        0,
        "EnvironmentBlock"
    );
}

#[test]
fn composed_robots_and_simulation_steps_do_not_allocate() {
    let json = std::fs::read_to_string(format!("{}/lwr3_flexible.json", models_dir())).unwrap();
    let fjm = FlexibleJointModel::<Dyn>::from_json_str(lwr3(), &json).unwrap();

    // The flexible-joint diagram.
    let fj = FlexibleJointDiagram::try_new(&fjm).unwrap();
    let mut x = vec![0.0; 35];
    fj.state_into(&Q0, &[0.2; 7], &Q0.map(|q| q + 1e-3), &[0.0; 7], &mut x);
    assert_eq!(
        exercise(&fj.diagram, &x, &[1.0; 7]),
        0,
        "flexible-joint diagram"
    );
    let mut sim = Simulation::new(fj.diagram, ImplicitMidpoint::default(), 1e-4, &x).unwrap();
    sim.set_input(&[1.0; 7]).unwrap();
    sim.step().unwrap();
    assert_eq!(
        allocations(|| sim.step().unwrap()),
        0,
        "flexible-joint midpoint step"
    );

    // The flexible-joint robot with a table on its external port, through J(q).
    let model = fjm.rigid().clone();
    let ee = model.frame_id("lwr3_ee").unwrap();
    let mut data = RobotData::new(&model);
    let pose = frame_pose(&model, &mut data, &DVector::from_row_slice(&Q0), ee).unwrap();
    let mut b = DiagramBuilder::new();
    let h = add_flexible_joint_robot(&mut b, "", &fjm, true).unwrap();
    b.export("tau_m", h.motor.port(MotorBlock::DRIVE));
    let table = Table::try_new(TableParams {
        height: pose.translation.z + 1e-3,
        edge_point: nalgebra::Vector2::new(pose.translation.x + 0.1, 0.0),
        ..TableParams::default()
    })
    .unwrap();
    let env = TangentialFriction::try_new(table, 0.3, 1e-3, 1.0).unwrap();
    wire_environment(
        &mut b,
        "table",
        EnvironmentBlock::new(env),
        h.link,
        RigidBodyBlock::EXTERNAL,
        &model,
        ee,
    )
    .unwrap();
    let d = b.build().unwrap();
    let mut x = vec![0.0; 42];
    x[..7].copy_from_slice(&Q0);
    x[21..28].copy_from_slice(&Q0);
    EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x[35..]);
    assert_eq!(exercise(&d, &x, &[1.0; 7]), 0, "robot + table diagram");
    let mut sim = Simulation::new(d, Rk4::default(), 1e-4, &x).unwrap();
    sim.step().unwrap();
    assert_eq!(
        allocations(|| sim.step().unwrap()),
        0,
        "robot + table RK4 step"
    );
}

/// The counter works (so the zeros above mean something).
#[test]
fn the_counter_sees_allocations() {
    let n = allocations(|| {
        let v = std::hint::black_box(vec![1u8; 16]);
        drop(v);
    });
    assert_eq!(n, 1);
}
