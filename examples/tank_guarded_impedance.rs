//! # An energy tank guards a force controller
//!
//! Run with `cargo run --release --example tank_guarded_impedance`.
//!
//! A 7-DOF arm with elastic joints (the `lwr3` model, eqs. (2)-(4) of the paper) is
//! impedance-controlled toward a set-point below a soft wall, so it presses on the wall — with about 32 N, as in the paper's simulation. We
//! ask for only 5 N. A force controller (PID on the measured wrench) can bring the contact
//! force there, but *it is not passive*: it can inject energy, and in contact with an
//! unknown environment that is how force controllers go unstable (Sec. III-C of Schindlbeck
//! & Haddadin, ICRA 2015).
//!
//! The unified controller routes every joule the force part spends through an **energy
//! tank** (eqs. (12)-(18)): a virtual storage, filled by what the impedance's damping
//! dissipates, emptied by the force part, and joined to it by a power-preserving gyrator. The
//! force part can never spend more than the tank holds.
//!
//! What you will see:
//!
//! 1. for 2 s the arm is impedance-controlled only and settles on the wall, pressing with
//!    about 32 N (27 N too much);
//! 2. at t = 2 s the force part is switched on, with only 0.4 J in the tank — lifting the arm
//!    against its impedance spring to the 5 N contact would cost about 10 J (the task energy
//!    of Sec. III-G);
//! 3. the force error shrinks while the tank pays, and the tank drains;
//! 4. as the available energy approaches what the tank must keep in reserve for the worst
//!    case of the next millisecond, it scales the force part down *smoothly* (the `scale`
//!    column goes from 1 toward 0) — no switching, no chattering, never below `T_l`;
//! 5. the arm stays where the tank left it: a force that does no work costs no energy.
//!
//! The plant is what the runner simulates too: a diagram of phorce blocks (links, joint
//! springs and dampers, motors, the wall through the frame Jacobian `J(q)`), built with
//! `DiagramBuilder` and integrated by core's IMEX splitting through `Simulation` at one step
//! per controller period.
//!
//! The last lines check the tank's books (initial energy plus what it received, minus what
//! it gave and refused, is what it holds) and the plant's, from the simulation's ledger.

mod common;
use common::narrate;

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

use nalgebra::{Const, Isometry3, SVector, Translation3, Vector3, Vector6};
use phorce::control::{
    ControlledRobot, Measurement, Reference, UnifiedController, UnifiedParams, UnifiedState,
    Variant,
};
use phorce::core::block::Block;
use phorce::core::diagram::DiagramBuilder;
use phorce::core::integrators::Imex;
use phorce::core::simulation::Simulation;
use phorce::dynamics::algorithms::{ReferenceFrame, frame_jacobian, gravity};
use phorce::dynamics::blocks::{
    MotorBlock, RigidBodyBlock, add_flexible_joint_robot_with_externals, frame_pose,
    wire_environment,
};
use phorce::dynamics::environment::{Environment, EnvironmentBlock, Wall};
use phorce::dynamics::{FlexibleJointModel, RobotData, urdf};

type V7 = SVector<f64, 7>;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    narrate("The robot and the controller (Table I's simulation gains; a small tank).");
    let dir = env!("CARGO_MANIFEST_DIR");
    let model = urdf::load_file::<Const<7>>(format!("{dir}/models/lwr3.urdf"))?;
    let json = std::fs::read_to_string(format!("{dir}/models/lwr3_flexible.json"))?;
    let robot = FlexibleJointModel::from_json_str(model.clone(), &json)?;
    let k = *robot.stiffness();
    narrate(
        "Phase 1: impedance only, to settle on the wall. Phase 2: the unified controller with a small tank switches the force part on.",
    );
    let approach = UnifiedController::try_new(
        ControlledRobot::Flexible(robot.clone()),
        "lwr3_ee",
        UnifiedParams {
            variant: Variant::ImpedanceOnly,
            ..UnifiedParams::default()
        },
    )?;
    let mut params = UnifiedParams::default();
    params.tank.lower_limit = 0.05; // T_l [J]
    params.tank.initial_energy = 0.4; // T(0) [J]: far less than the task needs
    let ctrl =
        UnifiedController::try_new(ControlledRobot::Flexible(robot.clone()), "lwr3_ee", params)?;
    let mut approach_state = UnifiedState::new(&approach);
    let mut state = UnifiedState::new(&ctrl);
    let ee = ctrl.frame();

    narrate(
        "The wall: a spring of 250 N/m with a damping of 5 N·s/m below z = 0.65 m that only pushes (the paper's Sec. IV), an environment block with a Cartesian port.",
    );
    let wall = Arc::new(Wall::try_new(
        Vector3::new(0.0, 0.0, 0.65),
        Vector3::z(),
        250.0,
        5.0,
    )?);
    narrate(
        "The plant, a diagram of blocks: links (rigid-body dynamics), joint springs with their dampers, and motors (eqs. (2)-(4)), wired by feedback bonds; the wall reaches the links through the power-preserving transformer J(q); the motor torque is the diagram's one exported port.",
    );
    let mut b = DiagramBuilder::new();
    let arm = add_flexible_joint_robot_with_externals(&mut b, "", &robot, 1)?;
    b.export("tau_m", arm.motor.port(MotorBlock::DRIVE));
    let contact = wire_environment(
        &mut b,
        "wall",
        EnvironmentBlock::new(Arc::clone(&wall)),
        arm.link,
        RigidBodyBlock::EXTERNAL,
        &model,
        ee,
    )?;
    let plant = b.build()?;
    narrate(
        "Start at rest in static equilibrium: the springs hold the links against gravity, K(θ − q) = g(q).",
    );
    let mut data = RobotData::new(&model);
    let q = V7::from([0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0]);
    let g0 = *gravity(&model, &mut data, &q)?;
    let theta = q + g0.component_div(&k);
    let x0 = frame_pose(&model, &mut data, &q, ee)?;
    // The diagram's state: links (q, q̇), spring deflections θ − q, motors (θ, θ̇), the
    // wall block's copy of the contact frame's pose.
    let mut x = vec![0.0; plant.state_dim()];
    let (link, motor, env) = (
        plant.state_range(arm.link),
        plant.state_range(arm.motor),
        plant.state_range(contact),
    );
    x[link.start..link.start + 7].copy_from_slice(q.as_slice());
    x[link.end..motor.start].copy_from_slice((theta - q).as_slice());
    x[motor.start..motor.start + 7].copy_from_slice(theta.as_slice());
    EnvironmentBlock::<Arc<Wall>>::state_from_pose(&x0, &mut x[env.clone()]);
    narrate(
        "The controller runs at 1 kHz with zero-order hold and sees only the motors. The plant takes one step per controller period: core's IMEX integrator solves the stiff joint springs and dampers (the light wrist links on stiff, damped joints) implicitly and the rest explicitly, so 1 ms is stable where explicit RK4 needs 50 µs.",
    );
    let mut sim = Simulation::new(plant, Imex::default(), 1e-3, &x)?;
    let h0 = sim.ledger().storage();
    narrate(
        "The set-point: 0.21 m below the start, keeping the start's orientation, and the desired wrench: 5 N from the wall on the robot (F_d; Sec. IV).",
    );
    let reference = Reference::constant(
        Isometry3::from_parts(Translation3::new(-0.39, 0.0, 0.5), x0.rotation),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    );
    let (mut theta, mut theta_d) = (V7::zeros(), V7::zeros());
    let mut tau = V7::zeros();
    let mut motor_work = 0.0;
    println!(
        "{:>6} {:>10} {:>9} {:>8} {:>9}  tank",
        "t [s]", "F_ext,z", "error", "T [J]", "scale"
    );
    for tick in 0..7000 {
        // What the controller measures: motor positions and velocities, and the wall's
        // wrench at the contact frame's pose and twist J(q)q̇.
        let s = sim.state();
        theta.copy_from_slice(&s[motor.start..motor.start + 7]);
        theta_d.copy_from_slice(&s[motor.start + 7..motor.end]);
        let (q, qd) = (
            V7::from_column_slice(&s[link.start..link.start + 7]),
            V7::from_column_slice(&s[link.start + 7..link.end]),
        );
        let twist = *frame_jacobian(&model, &mut data, &q, ee, ReferenceFrame::WorldAligned)? * qd;
        let pose = EnvironmentBlock::<Arc<Wall>>::pose_from_state(&s[env.clone()]);
        let f_ext = wall.contact(&pose, &twist).wrench;
        let m = Measurement {
            position: &theta,
            velocity: &theta_d,
            wrench: &f_ext,
        };
        if tick < 2000 {
            approach.tick(&mut approach_state, &m, &reference, &mut tau);
            if tick % 500 == 0 {
                println!(
                    "{:>6.2} {:>10.3} {:>9.3}        (impedance only)",
                    tick as f64 * 1e-3,
                    f_ext[2],
                    f_ext[2] - 5.0
                );
            }
        } else {
            let report = ctrl.tick(&mut state, &m, &reference, &mut tau);
            if tick % 250 == 0 {
                println!(
                    "{:>6.2} {:>10.3} {:>9.3} {:>8.4} {:>9.4}  {:?}",
                    tick as f64 * 1e-3,
                    f_ext[2],
                    report.force_error[2],
                    report.tank_energy,
                    report.tank_scale,
                    report.tank_status.unwrap()
                );
            }
        }
        // Hold τ_m over the period; its work on the motors is exact under the hold.
        sim.set_input(tau.as_slice())?;
        let before = theta;
        sim.step()?;
        theta.copy_from_slice(&sim.state()[motor.start..motor.start + 7]);
        motor_work += tau.dot(&(theta - before));
    }
    let tank = state.tank().expect("the unified controller has a tank");
    let ledger = tank.ledger();
    println!(
        "\nthe tank received {:.4} J from dissipation and gave {:.4} J to the force part; \
         it refused {:.4} J at its upper limit",
        ledger.total_in(),
        ledger.total_out(),
        ledger.total_refused()
    );
    println!(
        "initial {:.4} J + in − out − refused = {:.4} J = T now ({:.4} J)",
        params.tank.initial_energy,
        params.tank.initial_energy + ledger.total_in()
            - ledger.total_out()
            - ledger.total_refused(),
        tank.energy()
    );
    narrate(
        "The plant's books, from the simulation's energy ledger (per block: links, springs, motors, wall): the change of its storage is the motors' work less what the joint dampers and the wall dissipated, up to the splitting's error.",
    );
    let books = sim.ledger();
    let dissipated = books.dissipated();
    let dh = books.storage() - h0;
    println!(
        "ΔH = {dh:.6} J, motor work {motor_work:.6} J, dissipated {dissipated:.6} J \
         (joint dampers {:.6} J, wall {:.6} J): residual {:.2e} J",
        books.row("spring").map_or(0.0, |r| r.dissipated),
        books.row("wall").map_or(0.0, |r| r.dissipated),
        dh - (motor_work - dissipated)
    );
    Ok(())
}
