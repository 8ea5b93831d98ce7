//! The compositions the benches time allocate nothing per call, `Const<7>` and `Dyn`: the
//! Pinocchio-comparable impedance tick, the rigid and flexible impedance controller ticks, the
//! RK4 steps of the runner's plant diagram (`phorce::runner::diagram::PlantDiagram`, flexible
//! and rigid, against a wall the end effector touches, with a push), its `imex` steps (core's
//! `Imex` on the same diagram, flexible, 1 ms), and closed-loop periods with the unified
//! controller along a moving path (RK4 and `imex` plants). (The pieces have
//! their own counting-allocator tests in `dynamics/tests/allocation.rs`,
//! `control/tests/no_alloc.rs`, `control/tests/unified_no_alloc.rs`,
//! `tanks/tests/no_alloc.rs` and `core/tests/allocation.rs`; the counting allocator is
//! `phorce_core::testing`'s.)

use nalgebra::{Const, DefaultAllocator, Dim, Dyn, OVector, U1, Vector3, Vector6};
use phorce::runner::diagram::{JointState, PlantDiagram};
use phorce::scenario::schema::Integrator;
use phorce_benches::tick::{ImpedanceController, TickAllocator, TickWorkspace, impedance_tick};
use phorce_benches::{Inputs, Robot, SEED, Trajectory};
use phorce_control::unified::{
    ControlledRobot, Measurement, Reference, UnifiedController, UnifiedParams, UnifiedState,
};
use phorce_core::testing::{CountingAllocator, allocations};
use phorce_dynamics::RobotData;
use phorce_dynamics::blocks::frame_pose;
use phorce_dynamics::environment::Wall;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn check<D: Dim>(robot: Robot, tag: &str)
where
    DefaultAllocator: TickAllocator<D>,
{
    let flexible = robot.flexible_model::<D>();
    let model = flexible.rigid().clone();
    let frame = model.frame_id(robot.ee_frame()).unwrap();
    let inputs = Inputs::new(&model, SEED);
    let mut data = RobotData::new(&model);
    let mut ws = TickWorkspace::<D>::new(&model);
    let controller = ImpedanceController::new(&model, frame, &inputs.q[0]);
    let mut cws = controller.workspace(&model);
    let mut x = JointState::zeros(model.dim());
    x.q.copy_from(&inputs.q[0]);
    x.theta.copy_from(&inputs.q[0]);
    x.qd.copy_from(&(inputs.v[0].clone() * 0.1));
    // A wall 1 mm above the end effector's start: the contact path runs from the first step.
    let p = frame_pose(&model, &mut data, &x.q, frame)
        .unwrap()
        .translation
        .vector;
    let wall = || {
        Box::new(
            Wall::try_new(
                Vector3::new(0.0, 0.0, p.z + 1e-3),
                Vector3::new(0.0, 0.0, 1.0),
                250.0,
                10.0,
            )
            .unwrap(),
        )
    };
    let plant_of = |flexible_joints: bool, h: f64| {
        PlantDiagram::new(
            model.clone(),
            flexible_joints.then_some(&flexible),
            frame,
            wall(),
            true,
            &x,
            h,
        )
        .unwrap()
    };
    let mut plant = plant_of(true, 5e-5);
    let mut rigid = plant_of(false, 1e-4);
    let mut imex = PlantDiagram::with_integrator(
        model.clone(),
        Some(&flexible),
        frame,
        wall(),
        true,
        &x,
        1e-3,
        Integrator::Imex,
    )
    .unwrap();
    assert!(plant.view().contact.in_contact && rigid.view().contact.in_contact);
    let push = Vector3::new(0.0, 1.0, 0.0);
    let tau = OVector::<f64, D>::zeros_generic(model.dim(), U1);
    let n = allocations(|| {
        for i in 0..20 {
            impedance_tick(&model, &mut data, frame, &inputs.q[i], &mut ws).unwrap();
            controller
                .rigid_tick(&model, &mut cws, &inputs.q[i], &inputs.v[i])
                .unwrap();
            controller
                .flexible_tick(&flexible, &mut cws, &inputs.q[i], &inputs.v[i])
                .unwrap();
            plant.step(&tau, &push).unwrap();
            rigid.step(&tau, &push).unwrap();
            imex.step(&tau, &push).unwrap();
            plant.joints_into(&mut x);
            imex.joints_into(&mut x);
            let _ = (plant.view(), plant.energy(), rigid.view(), rigid.energy());
            let _ = (imex.view(), imex.energy());
        }
    });
    assert_eq!(
        n,
        0,
        "{} {tag}: the benches' compositions allocated {n} times",
        robot.name()
    );

    // A closed-loop period with the unified controller.
    let unified = UnifiedController::try_new(
        ControlledRobot::Flexible(flexible),
        robot.ee_frame(),
        UnifiedParams::default(),
    )
    .unwrap();
    let mut state = UnifiedState::new(&unified);
    let trajectory = Trajectory::new(&model, SEED);
    let reference = Reference::constant(
        *controller.setpoint(),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    );
    let wrench = Vector6::new(0.0, 0.0, 4.0, 0.0, 0.0, 0.0);
    let mut tau = tau;
    let mut tick = |k: usize, tau: &mut OVector<f64, D>| {
        let m = Measurement {
            position: &trajectory.position[k],
            velocity: &trajectory.velocity[k],
            wrench: &wrench,
        };
        unified.tick(&mut state, &m, &reference, tau);
    };
    tick(0, &mut tau);
    let n = allocations(|| {
        for k in 1..50 {
            tick(k, &mut tau);
            plant.step(&tau, &push).unwrap();
            imex.step(&tau, &push).unwrap();
        }
    });
    assert_eq!(
        n,
        0,
        "{} {tag}: the unified closed loop allocated {n} times",
        robot.name()
    );
}

#[test]
fn benched_compositions_allocate_nothing() {
    for robot in Robot::ALL {
        check::<Const<7>>(robot, "const");
        check::<Dyn>(robot, "dyn");
    }
}

#[test]
fn the_counter_counts() {
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 8]))), 1);
}
