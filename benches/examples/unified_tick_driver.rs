//! A fixed-work driver of the unified flexible-joint tick for instruction counts
//! (`valgrind --tool=callgrind`): the same fixture as the criterion bench
//! `control/unified_tick_flexible/<robot>/const` (Table I's default parameters, a smooth 1 kHz
//! trajectory, a measured wrench near the desired 5 N), run for a fixed number of ticks on the
//! Panda and the LWR-III with `Const<7>`.
//!
//! ```text
//! cargo build --release -p phorce-benches --example unified_tick_driver
//! valgrind --tool=callgrind target/release/examples/unified_tick_driver 20000
//! ```
//!
//! Instruction counts are repeatable under load (same binary, same inputs, same count), so the
//! ratio of two commits' counts is the comparison the loaded machine allows; the fixture set-up
//! is a fixed cost, measured by running with 0 ticks and subtracted.

use nalgebra::{Const, Vector6};
use phorce_benches::{Cycle, Robot, SEED, SplitMix64, Trajectory};
use phorce_control::unified::{
    ControlledRobot, Measurement, Reference, UnifiedController, UnifiedParams, UnifiedState,
};
use phorce_dynamics::{RobotData, algorithms};
use std::hint::black_box;

fn run(robot: Robot, ticks: usize) -> f64 {
    let flexible = robot.flexible_model::<Const<7>>();
    let model = flexible.rigid().clone();
    let trajectory = Trajectory::new(&model, SEED ^ 0x7e4a);
    let mut rng = SplitMix64::new(SEED ^ 0xf0ce);
    let wrenches: Vec<Vector6<f64>> = (0..64)
        .map(|_| {
            Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
                + Vector6::from_fn(|_, _| rng.uniform(-2.0, 2.0))
        })
        .collect();
    let mut data = RobotData::new(&model);
    let frame = model.frame_id(robot.ee_frame()).expect("fixture frame");
    algorithms::forward_kinematics(&model, &mut data, &trajectory.position[0]).unwrap();
    let mut setpoint = phorce_benches::tick::isometry(data.frame_placement(frame));
    setpoint.translation.vector.z -= 0.05;
    let reference = Reference::constant(setpoint, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    let ctrl = UnifiedController::try_new(
        ControlledRobot::Flexible(flexible),
        robot.ee_frame(),
        UnifiedParams::default(),
    )
    .expect("default unified parameters are valid");
    let mut state = UnifiedState::new(&ctrl);
    let mut tau = trajectory.position[0];
    let mut k = Cycle::default();
    let mut acc = 0.0;
    for _ in 0..ticks {
        let i = k.next_index();
        let m = Measurement {
            position: black_box(&trajectory.position[i]),
            velocity: &trajectory.velocity[i],
            wrench: &wrenches[i & 63],
        };
        let report = ctrl.tick(&mut state, &m, &reference, &mut tau);
        acc += black_box(tau[0] + report.tank_energy);
    }
    acc
}

fn main() {
    let ticks: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("the number of ticks"))
        .unwrap_or(20_000);
    let lwr3 = run(Robot::Lwr3, ticks);
    let panda = run(Robot::Panda, ticks);
    println!("{ticks} ticks: lwr3 {lwr3:.6e}, panda {panda:.6e}");
}
