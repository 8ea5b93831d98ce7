//! Benchmarks of the closed loop's pieces, on the plant the scenario runner simulates (the
//! diagram of `phorce-dynamics` blocks integrated by core's RK4 through `Simulation`,
//! `phorce::runner::diagram::PlantDiagram`, here in free space), with the controllers of
//! `phorce-control` and the benches' own impedance tick:
//!
//! - `simulation/flexible_plant_step/<robot>/<const|dyn>`: one RK4 step (four diagram
//!   evaluations with their ledger bookings: four ABA, four `J(q)`) of the flexible-joint plant,
//!   eqs. (2)-(4), after putting the plant at one of 64 seeded states (one forward-kinematics
//!   pass for the environment's pose);
//! - `simulation/rigid_plant_step/<robot>/<const|dyn>`: the same for the rigid plant, eq. (1);
//! - `simulation/impedance_period_<flexible|rigid>/<robot>/<const|dyn>`: one 1 ms controller
//!   period of the closed loop: one impedance tick (critical damping designed, gravity
//!   compensated; for the flexible robot at `q̄(θ)`), then the plant steps of the period with
//!   the torque held (zero-order hold);
//! - `simulation/impedance_second_<flexible|rigid>/<robot>/<const|dyn>`: one simulated second
//!   of that loop (1000 periods) from rest, 5 cm from the set-point.
//!
//! Physics steps: the flexible LWR III needs RK4 steps of 50 µs (20 per period): its last link
//! has 8.7e-5 kg·m² about its axis, so the joint damping of `models/lwr3_flexible.json`
//! (4 N·m·s/rad) gives an eigenvalue near −4/8.7e-5 ≈ −4.6e4 1/s, and explicit RK4 is stable
//! only for `h < 2.8/4.6e4 ≈ 60 µs`. The Panda runs at one step per period. The rigid LWR III
//! is not run in closed loop: with that wrist inertia, critical damping sampled at 1 kHz is
//! unstable (velocity feedback `d` on an inertia `m` under zero-order hold needs
//! `d h / m < 2`); see `benches/README.md`.
//!
//! - `simulation/unified_period_<flexible|rigid>/<robot>/<const|dyn>` and
//!   `simulation/unified_second_<flexible|rigid>/<robot>/<const|dyn>`: the same with
//!   `phorce-control`'s unified controller (eq. (17), tank, `ρ`, critical damping; default
//!   parameters), in free space (`F_ext = 0`, `F_d = 5 N`: the force part pushes until `ρ` or
//!   the tank stops it).

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Const, DefaultAllocator, Dim, Dyn, OVector, U1};
use nalgebra::{Vector3, Vector6};
use phorce::runner::diagram::{JointState as FlexibleState, PlantDiagram};
use phorce_benches::tick::{ImpedanceController, TickAllocator};
use phorce_benches::{Cycle, Inputs, Robot, SEED};
use phorce_control::unified::{
    ControlledRobot, Measurement, Reference, UnifiedController, UnifiedParams, UnifiedState,
};
use phorce_dynamics::environment::FreeSpace;
use phorce_dynamics::{RobotData, algorithms};
use std::hint::black_box;
use std::time::Duration;

/// Controller period [s].
const H: f64 = 1e-3;

/// Plant steps per controller period of the flexible-joint loop (see the module docs).
fn flexible_substeps(robot: Robot) -> usize {
    match robot {
        Robot::Lwr3 => 20,
        Robot::Panda => 1,
    }
}

fn robot_benches<D: Dim>(c: &mut Criterion, robot: Robot, tag: &str)
where
    DefaultAllocator: TickAllocator<D>,
{
    let flexible = robot.flexible_model::<D>();
    let model = flexible.rigid().clone();
    let n = model.dim();
    let inputs = Inputs::new(&model, SEED);
    let frame = model.frame_id(robot.ee_frame()).expect("fixture frame");
    let name = |what: &str| format!("simulation/{what}/{}/{tag}", robot.name());
    let mut k = Cycle::default();

    // Plant steps from 64 seeded states near static equilibrium (motors holding the links).
    let mut data = RobotData::new(&model);
    let starts: Vec<(FlexibleState<D>, OVector<f64, D>)> = (0..64)
        .map(|i| {
            let q = inputs.q[i].clone();
            let g = algorithms::gravity(&model, &mut data, &q)
                .unwrap()
                .clone_owned();
            let mut x = FlexibleState::zeros(n);
            x.theta = &q + g.component_div(flexible.stiffness());
            x.q = q;
            x.qd = inputs.v[i].clone() * 0.1;
            x.theta_d = inputs.v[i].clone() * 0.1;
            (x, g)
        })
        .collect();
    let substeps = flexible_substeps(robot);
    let h_flex = H / substeps as f64;
    let zero = Vector3::zeros();
    let plant_of = |flexible_joints: bool, x0: &FlexibleState<D>, h: f64| {
        PlantDiagram::new(
            model.clone(),
            flexible_joints.then_some(&flexible),
            frame,
            Box::new(FreeSpace),
            false,
            x0,
            h,
        )
        .expect("the plant diagram builds")
    };
    let mut plant = plant_of(true, &starts[0].0, h_flex);
    c.bench_function(&name("flexible_plant_step"), |b| {
        b.iter(|| {
            let (x0, tau) = &starts[k.next_index() & 63];
            plant.set_joints(x0);
            plant.step(black_box(tau), &zero).unwrap();
            black_box(plant.simulation().state()[0])
        })
    });
    let mut rigid = plant_of(false, &starts[0].0, H);
    c.bench_function(&name("rigid_plant_step"), |b| {
        b.iter(|| {
            let (x0, tau) = &starts[k.next_index() & 63];
            rigid.set_joints(x0);
            rigid.step(black_box(tau), &zero).unwrap();
            black_box(rigid.simulation().state()[0])
        })
    });

    // Closed loops, from rest; the set-point 5 cm below (and 0.1 rad from) the pose at rest.
    let controller = ImpedanceController::new(&model, frame, &starts[0].0.q);
    let mut ws = controller.workspace(&model);
    let rest = FlexibleState {
        qd: OVector::zeros_generic(n, U1),
        theta_d: OVector::zeros_generic(n, U1),
        ..starts[0].0.clone()
    };
    let mut tau = OVector::<f64, D>::zeros_generic(n, U1);
    // One period: read the plant's joint state, tick, hold the torque over the plant steps.
    let mut flexible_period = |plant: &mut PlantDiagram<D>, x: &mut FlexibleState<D>| {
        plant.joints_into(x);
        controller
            .flexible_tick(&flexible, &mut ws, &x.theta, &x.theta_d)
            .unwrap();
        tau.copy_from(ws.tau());
        for _ in 0..substeps {
            plant.step(&tau, &zero).unwrap();
        }
    };
    let mut x = rest.clone();
    plant.set_joints(&rest);
    for _ in 0..1000 {
        flexible_period(&mut plant, &mut x);
    }
    plant.joints_into(&mut x);
    assert_settles("flexible", robot, &x.qd);
    plant.set_joints(&rest);
    c.bench_function(&name("impedance_period_flexible"), |b| {
        b.iter(|| {
            flexible_period(&mut plant, &mut x);
            black_box(x.q[0])
        })
    });
    let mut slow = c.benchmark_group("simulation");
    slow.sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    slow.bench_function(
        format!("impedance_second_flexible/{}/{tag}", robot.name()),
        |b| {
            b.iter(|| {
                plant.set_joints(&rest);
                for _ in 0..1000 {
                    flexible_period(&mut plant, &mut x);
                }
                black_box(x.q[0])
            })
        },
    );
    slow.finish();

    // The unified controller in the same loop.
    let reference = Reference::constant(
        *controller.setpoint(),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    );
    let no_wrench = Vector6::zeros();
    let unified = UnifiedController::try_new(
        ControlledRobot::Flexible(flexible.clone()),
        robot.ee_frame(),
        UnifiedParams::default(),
    )
    .expect("default unified parameters are valid");
    let mut state = UnifiedState::new(&unified);
    let mut unified_period =
        |plant: &mut PlantDiagram<D>, x: &mut FlexibleState<D>, state: &mut UnifiedState<D>| {
            plant.joints_into(x);
            let m = Measurement {
                position: &x.theta,
                velocity: &x.theta_d,
                wrench: &no_wrench,
            };
            unified.tick(state, &m, &reference, &mut tau);
            for _ in 0..substeps {
                plant.step(&tau, &zero).unwrap();
            }
        };
    plant.set_joints(&rest);
    for _ in 0..1000 {
        unified_period(&mut plant, &mut x, &mut state);
    }
    plant.joints_into(&mut x);
    assert_settles("unified flexible", robot, &x.qd);
    c.bench_function(&name("unified_period_flexible"), |b| {
        b.iter(|| {
            unified_period(&mut plant, &mut x, &mut state);
            black_box(x.q[0])
        })
    });
    let mut slow = c.benchmark_group("simulation");
    slow.sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    slow.bench_function(
        format!("unified_second_flexible/{}/{tag}", robot.name()),
        |b| {
            b.iter(|| {
                plant.set_joints(&rest);
                // A fresh state per simulated second (allocates once for `Dyn`, outside the ticks).
                state = UnifiedState::new(&unified);
                for _ in 0..1000 {
                    unified_period(&mut plant, &mut x, &mut state);
                }
                black_box(x.q[0])
            })
        },
    );
    slow.finish();

    if robot == Robot::Lwr3 {
        return;
    }
    let mut ws = controller.workspace(&model);
    let rigid_rest = FlexibleState {
        theta: rest.q.clone(),
        ..rest.clone()
    };
    let mut rigid_period = |rigid: &mut PlantDiagram<D>, x: &mut FlexibleState<D>| {
        rigid.joints_into(x);
        controller.rigid_tick(&model, &mut ws, &x.q, &x.qd).unwrap();
        tau.copy_from(ws.tau());
        rigid.step(&tau, &zero).unwrap();
    };
    rigid.set_joints(&rigid_rest);
    for _ in 0..1000 {
        rigid_period(&mut rigid, &mut x);
    }
    rigid.joints_into(&mut x);
    assert_settles("rigid", robot, &x.qd);
    c.bench_function(&name("impedance_period_rigid"), |b| {
        b.iter(|| {
            rigid_period(&mut rigid, &mut x);
            black_box(x.q[0])
        })
    });
    let mut slow = c.benchmark_group("simulation");
    slow.sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    slow.bench_function(
        format!("impedance_second_rigid/{}/{tag}", robot.name()),
        |b| {
            b.iter(|| {
                rigid.set_joints(&rigid_rest);
                for _ in 0..1000 {
                    rigid_period(&mut rigid, &mut x);
                }
                black_box(x.q[0])
            })
        },
    );
    slow.finish();

    let unified = UnifiedController::try_new(
        ControlledRobot::Rigid(model.clone()),
        robot.ee_frame(),
        UnifiedParams::default(),
    )
    .expect("default unified parameters are valid");
    let mut state = UnifiedState::new(&unified);
    let mut unified_period =
        |rigid: &mut PlantDiagram<D>, x: &mut FlexibleState<D>, state: &mut UnifiedState<D>| {
            rigid.joints_into(x);
            let m = Measurement {
                position: &x.q,
                velocity: &x.qd,
                wrench: &no_wrench,
            };
            unified.tick(state, &m, &reference, &mut tau);
            rigid.step(&tau, &zero).unwrap();
        };
    rigid.set_joints(&rigid_rest);
    for _ in 0..1000 {
        unified_period(&mut rigid, &mut x, &mut state);
    }
    rigid.joints_into(&mut x);
    assert_settles("unified rigid", robot, &x.qd);
    c.bench_function(&name("unified_period_rigid"), |b| {
        b.iter(|| {
            unified_period(&mut rigid, &mut x, &mut state);
            black_box(x.q[0])
        })
    });
    let mut slow = c.benchmark_group("simulation");
    slow.sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    slow.bench_function(
        format!("unified_second_rigid/{}/{tag}", robot.name()),
        |b| {
            b.iter(|| {
                rigid.set_joints(&rigid_rest);
                // A fresh state per simulated second (allocates once for `Dyn`, outside the ticks).
                state = UnifiedState::new(&unified);
                for _ in 0..1000 {
                    unified_period(&mut rigid, &mut x, &mut state);
                }
                black_box(x.q[0])
            })
        },
    );
    slow.finish();
}

/// The loop must be well behaved for its timing to mean anything: after one second, finite
/// and slow (joint speeds below 1 rad/s; the impedance loops settle, the unified ones in free
/// space still move a little while the force part pushes).
fn assert_settles<D: Dim>(kind: &str, robot: Robot, qd: &OVector<f64, D>)
where
    DefaultAllocator: TickAllocator<D>,
{
    assert!(
        qd.iter().all(|v| v.is_finite() && v.abs() < 1.0),
        "{kind} closed loop of {} misbehaves: qd = {:?}",
        robot.name(),
        qd.as_slice()
    );
}

fn simulation(c: &mut Criterion) {
    for robot in Robot::ALL {
        robot_benches::<Const<7>>(c, robot, "const");
        robot_benches::<Dyn>(c, robot, "dyn");
    }
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = simulation
}
criterion_main!(benches);
