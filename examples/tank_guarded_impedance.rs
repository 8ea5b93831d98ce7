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
//! The last lines check the tank's books: initial energy plus what it received, minus what
//! it gave and refused, is what it holds.

mod common;
use common::narrate;

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Const, Isometry3, SVector, Translation3, UnitQuaternion, Vector6};
use phorce::control::{
    ControlledRobot, Measurement, Reference, UnifiedController, UnifiedParams, UnifiedState,
    Variant,
};
use phorce::dynamics::algorithms::{ReferenceFrame, aba, frame_jacobian, gravity};
use phorce::dynamics::{FlexibleJointModel, RobotData, urdf};

type V7 = SVector<f64, 7>;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    narrate("The robot and the controller (Table I's simulation gains; a small tank).");
    let dir = env!("CARGO_MANIFEST_DIR");
    let model = urdf::load_file::<Const<7>>(format!("{dir}/models/lwr3.urdf"))?;
    let json = std::fs::read_to_string(format!("{dir}/models/lwr3_flexible.json"))?;
    let robot = FlexibleJointModel::from_json_str(model.clone(), &json)?;
    let (k, b, d) = (
        *robot.stiffness(),
        *robot.motor_inertia(),
        *robot.damping().unwrap(),
    );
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
    let ctrl = UnifiedController::try_new(ControlledRobot::Flexible(robot), "lwr3_ee", params)?;
    let mut approach_state = UnifiedState::new(&approach);
    let mut state = UnifiedState::new(&ctrl);
    let ee = ctrl.frame();

    narrate(
        "The wall: a spring of 250 N/m below z = 0.65 m that only pushes (the paper's Sec. IV).",
    );
    let wall = |z: f64, vz: f64| -> f64 {
        let depth = 0.65 - z;
        if depth > 0.0 {
            (250.0 * depth - 5.0 * vz).max(0.0)
        } else {
            0.0
        }
    };
    narrate(
        "The plant: links (rigid-body dynamics), joint springs and motors (eqs. (2)-(4)), integrated by semi-implicit Euler at 10 µs (the light wrist links on stiff, damped joints need it: explicit damping is stable only for d·h/I < 2); the controller runs at 1 kHz with zero-order hold and sees only the motors.",
    );
    let (h, substeps) = (1e-5, 100);
    let mut data = RobotData::new(&model);
    let mut q = V7::from([0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0]);
    let mut qd = V7::zeros();
    narrate(
        "Start at rest in static equilibrium: the springs hold the links against gravity, K(θ − q) = g(q).",
    );
    let g0 = *gravity(&model, &mut data, &q)?;
    narrate(
        "The set-point: 0.21 m below the start, keeping the start's orientation, and the desired wrench: 5 N from the wall on the robot (F_d; Sec. IV).",
    );
    frame_jacobian(&model, &mut data, &q, ee, ReferenceFrame::WorldAligned)?;
    let x0 = *data.frame_placement(ee);
    let reference = Reference::constant(
        Isometry3::from_parts(
            Translation3::new(-0.39, 0.0, 0.5),
            UnitQuaternion::from_matrix(&x0.rotation),
        ),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    );
    let mut theta = q + g0.component_div(&k);
    let mut theta_d = V7::zeros();
    let mut data = RobotData::new(&model);
    let mut f_ext = Vector6::zeros();
    let mut tau = V7::zeros();
    println!(
        "{:>6} {:>10} {:>9} {:>8} {:>9}  tank",
        "t [s]", "F_ext,z", "error", "T [J]", "scale"
    );
    for tick in 0..7000 {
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
        for _ in 0..substeps {
            let jac = *frame_jacobian(&model, &mut data, &q, ee, ReferenceFrame::WorldAligned)?;
            let p = data.frame_placement(ee).translation;
            let v = jac * qd;
            f_ext = Vector6::new(0.0, 0.0, wall(p.z, v[2]), 0.0, 0.0, 0.0);
            // τ_J = K(θ − q) + D(θ̇ − q̇) drives the links; the motors feel −τ_J.
            let tau_j = k.component_mul(&(theta - q)) + d.component_mul(&(theta_d - qd));
            let qdd = *aba(
                &model,
                &mut data,
                &q,
                &qd,
                &(tau_j + jac.transpose() * f_ext),
            )?;
            qd += qdd * h;
            q += qd * h;
            theta_d += (tau - tau_j).component_div(&b) * h;
            theta += theta_d * h;
        }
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
    Ok(())
}
