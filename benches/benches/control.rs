//! Benchmarks of the control pieces (`phorce-control`) and the sampled tank (`phorce-tanks`):
//!
//! - `control/impedance_tick_rigid/<robot>/<const|dyn>`: one tick of the Cartesian impedance
//!   controller with critical damping designed from `(K_x, J, M)` and gravity compensation;
//! - `control/impedance_tick_flexible/<robot>/<const|dyn>`: the same for the flexible-joint
//!   robot, at the static link position `q̄(θ)`;
//! - `control/critical_damping/<robot>/<const|dyn>`: the damping design alone, from `J`, `M`;
//! - `control/impedance_wrench/6d/const`, `control/force_pid/6d/const`,
//!   `control/contact_shaping/6d/const` (ρ): the 6-D laws (fixed-size by construction);
//! - `tanks/sampled_tick/6d/<const|dyn>`: one tick of the sampled tank on a wrench port;
//! - `control/unified_tick_<rigid|flexible>/<robot>/<const|dyn>`: one tick of
//!   `phorce-control`'s unified controller (eq. (17): impedance, PID force part through the
//!   sampled tank, `ρ`, critical damping designed each tick; for the flexible robot `q̄(θ)`
//!   warm-started and the exact `J(q̄) ∂q̄/∂θ`), with its default parameters (Table I), along
//!   a smooth 1 kHz trajectory with a measured wrench near the desired 5 N;
//! - the blocks of the composed flexible tick on their own: `control/context_update/...` (the
//!   shared `RobotContext`: `q̄(θ)`, `J_θ`, `ẋ`, `g(q̄)`), `control/context_cholesky/...` (the
//!   same plus the Cholesky of `M(q̄) + B`), `control/null_space/...` (the null-space posture
//!   block on one context).
//!
//! `6d` in the robot slot marks a Cartesian-only piece that does not depend on the robot.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{
    Const, DefaultAllocator, Dim, Dyn, Isometry3, Matrix6, OMatrix, OVector, Translation3, U1, U6,
    UnitQuaternion, Vector3, Vector6,
};
use phorce_benches::tick::{ImpedanceController, TickAllocator};
use phorce_benches::{Cycle, Inputs, Robot, SEED, SplitMix64, Trajectory};
use phorce_control::blocks::{NullSpaceParams, NullSpacePosture, NullSpaceScratch};
use phorce_control::unified::{
    ControlledRobot, Measurement, Reference, UnifiedController, UnifiedParams, UnifiedState,
};
use phorce_control::{
    CartesianImpedance, CartesianImpedanceParams, ContactShaping, ContactShapingParams,
    CriticalDamping, CriticalDampingParams, DampingScratch, ForcePid, ForcePidParams,
    ForcePidState,
};
use phorce_control::{RobotContext, VelocityMode};
use phorce_dynamics::{RobotData, algorithms};
use phorce_tanks::{DisplacementBound, SampledInput, SampledTank, TankConfig};
use std::hint::black_box;

/// Small input sets (64 samples) for the 6-D pieces.
const SMALL: usize = 64;

/// A frame Jacobian and the mass matrix at one configuration.
type JacobianAndMass<D> = (OMatrix<f64, U6, D>, OMatrix<f64, D, D>);

fn vec6(rng: &mut SplitMix64, r: f64) -> Vector6<f64> {
    Vector6::from_fn(|_, _| rng.uniform(-r, r))
}

fn pose(rng: &mut SplitMix64) -> Isometry3<f64> {
    let p = Vector3::from_fn(|_, _| rng.uniform(-0.5, 0.5));
    let r = Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0));
    Isometry3::from_parts(Translation3::from(p), UnitQuaternion::from_scaled_axis(r))
}

fn robot_benches<D: Dim>(c: &mut Criterion, robot: Robot, tag: &str)
where
    DefaultAllocator: TickAllocator<D>,
{
    let flexible = robot.flexible_model::<D>();
    let model = flexible.rigid();
    let inputs = Inputs::new(model, SEED);
    let frame = model.frame_id(robot.ee_frame()).expect("fixture frame");
    let name = |what: &str| format!("control/{what}/{}/{tag}", robot.name());
    let mut k = Cycle::default();

    // The controller ticks see the smooth 1 kHz trajectory (their warm starts of q̄ and of the
    // damping design depend on continuity, as on a robot); the damping design alone is timed
    // both along it and on unrelated configurations (cold).
    let trajectory = Trajectory::new(model, SEED ^ 0x7e4a);
    let controller = ImpedanceController::new(model, frame, &trajectory.position[0]);
    let mut ws = controller.workspace(model);
    c.bench_function(&name("impedance_tick_rigid"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let status = controller
                .rigid_tick(
                    model,
                    &mut ws,
                    black_box(&trajectory.position[i]),
                    &trajectory.velocity[i],
                )
                .unwrap();
            black_box((ws.tau()[0], status))
        })
    });
    c.bench_function(&name("impedance_tick_flexible"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let status = controller
                .flexible_tick(
                    &flexible,
                    &mut ws,
                    black_box(&trajectory.position[i]),
                    &trajectory.velocity[i],
                )
                .unwrap();
            black_box((ws.tau()[0], status))
        })
    });

    // The damping design alone, on (J, M) precomputed at 64 configurations.
    let pairs = jacobians_and_masses(model, frame, &inputs.q[..SMALL]);
    let design = CriticalDamping::try_new(CriticalDampingParams::default()).unwrap();
    let stiffness = CartesianImpedance::try_new(CartesianImpedanceParams::default())
        .unwrap()
        .stiffness();
    let mut scratch = DampingScratch::new(model.dim());
    let mut d = Matrix6::zeros();
    c.bench_function(&name("critical_damping"), |b| {
        b.iter(|| {
            let (j, m) = &pairs[k.next_index() & (SMALL - 1)];
            let status = design.design_into(&stiffness, black_box(j), m, &mut scratch, &mut d);
            black_box((d[(0, 0)], status))
        })
    });
    // Along the trajectory, one scratch carried: the warm-started design of a controller tick.
    let path = jacobians_and_masses(model, frame, &trajectory.position);
    let mut scratch = DampingScratch::new(model.dim());
    c.bench_function(&name("critical_damping_tracking"), |b| {
        b.iter(|| {
            let (j, m) = &path[k.next_index()];
            let status = design.design_into(&stiffness, black_box(j), m, &mut scratch, &mut d);
            black_box((d[(0, 0)], status))
        })
    });
}

/// `(J(q), M(q))` (world-aligned frame Jacobian, mass matrix) at each of `qs`.
fn jacobians_and_masses<D: Dim>(
    model: &phorce_dynamics::RobotModel<D>,
    frame: phorce_dynamics::FrameId,
    qs: &[OVector<f64, D>],
) -> Vec<JacobianAndMass<D>>
where
    DefaultAllocator: TickAllocator<D>,
{
    let mut data = RobotData::new(model);
    qs.iter()
        .map(|q| {
            let j = algorithms::frame_jacobian(
                model,
                &mut data,
                q,
                frame,
                algorithms::ReferenceFrame::WorldAligned,
            )
            .unwrap()
            .clone();
            (j, algorithms::crba(model, &mut data, q).unwrap().clone())
        })
        .collect()
}

fn unified_benches<D: Dim>(c: &mut Criterion, robot: Robot, tag: &str)
where
    DefaultAllocator: TickAllocator<D>,
{
    let flexible = robot.flexible_model::<D>();
    let model = flexible.rigid().clone();
    let trajectory = Trajectory::new(&model, SEED ^ 0x7e4a);
    let mut rng = SplitMix64::new(SEED ^ 0xf0ce);
    let wrenches: Vec<Vector6<f64>> = (0..SMALL)
        .map(|_| Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0) + vec6(&mut rng, 2.0))
        .collect();
    // Set-point 5 cm below the start pose: the impedance pushes, the force part regulates.
    let mut data = RobotData::new(&model);
    let frame = model.frame_id(robot.ee_frame()).expect("fixture frame");
    algorithms::forward_kinematics(&model, &mut data, &trajectory.position[0]).unwrap();
    let mut setpoint = phorce_benches::tick::isometry(data.frame_placement(frame));
    setpoint.translation.vector.z -= 0.05;
    let reference = Reference::constant(setpoint, Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0));
    let robots = [
        ("unified_tick_rigid", ControlledRobot::Rigid(model.clone())),
        ("unified_tick_flexible", ControlledRobot::Flexible(flexible)),
    ];
    for (what, controlled) in robots {
        let ctrl =
            UnifiedController::try_new(controlled, robot.ee_frame(), UnifiedParams::default())
                .expect("default unified parameters are valid");
        let mut state = UnifiedState::new(&ctrl);
        let mut tau = trajectory.position[0].clone();
        let mut k = Cycle::default();
        c.bench_function(&format!("control/{what}/{}/{tag}", robot.name()), |b| {
            b.iter(|| {
                let i = k.next_index();
                let m = Measurement {
                    position: black_box(&trajectory.position[i]),
                    velocity: &trajectory.velocity[i],
                    wrench: &wrenches[i & (SMALL - 1)],
                };
                let report = ctrl.tick(&mut state, &m, &reference, &mut tau);
                black_box((tau[0], report.tank_energy))
            })
        });
    }
    block_benches::<D>(c, robot, tag, &trajectory);
}

/// The blocks of the composed flexible-joint tick, each on its own: the shared robot context
/// (`q̄(θ)`, `J_θ`, `ẋ`, `g(q̄)`), the context's Cholesky of `M(q̄) + B`, the null-space posture
/// block, and the whole tick with the null-space block wired in.
fn block_benches<D: Dim>(c: &mut Criterion, robot: Robot, tag: &str, trajectory: &Trajectory<D>)
where
    DefaultAllocator: TickAllocator<D>,
{
    let flexible = ControlledRobot::Flexible(robot.flexible_model::<D>());
    let frame = flexible
        .rigid()
        .frame_id(robot.ee_frame())
        .expect("fixture frame");
    let options = UnifiedParams::default().static_equivalent;
    let mut context = RobotContext::new(&flexible);
    let mut k = Cycle::default();
    c.bench_function(
        &format!("control/context_update/{}/{tag}", robot.name()),
        |b| {
            b.iter(|| {
                let i = k.next_index();
                let r = context.update(
                    &flexible,
                    frame,
                    VelocityMode::Exact,
                    options,
                    black_box(&trajectory.position[i]),
                    &trajectory.velocity[i],
                );
                black_box((r.is_ok(), context.twist()[0]))
            })
        },
    );
    let mut k = Cycle::default();
    c.bench_function(
        &format!("control/context_cholesky/{}/{tag}", robot.name()),
        |b| {
            b.iter(|| {
                let i = k.next_index();
                let _ = context.update(
                    &flexible,
                    frame,
                    VelocityMode::Exact,
                    options,
                    &trajectory.position[i],
                    &trajectory.velocity[i],
                );
                black_box(context.inertia_cholesky(&flexible).map(|l| l[(0, 0)]))
            })
        },
    );
    let block = NullSpacePosture::try_new(NullSpaceParams::default()).expect("valid defaults");
    let mut scratch = NullSpaceScratch::new(D::from_usize(trajectory.position[0].len()));
    let posture = trajectory.position[0].clone();
    let mut tau = posture.clone();
    let _ = context.inertia_cholesky(&flexible);
    c.bench_function(&format!("control/null_space/{}/{tag}", robot.name()), |b| {
        b.iter(|| {
            // The block on the context of one configuration (its Cholesky already computed).
            let f = block.torque_into(
                &flexible,
                &mut context,
                &mut scratch,
                &posture,
                black_box(&trajectory.position[1]),
                &trajectory.velocity[1],
                &mut tau,
            );
            black_box((f, tau[0]))
        })
    });
}

fn cartesian_benches(c: &mut Criterion) {
    let mut rng = SplitMix64::new(SEED ^ 0xca57);
    let mut k = Cycle::default();
    let poses: Vec<_> = (0..SMALL).map(|_| pose(&mut rng)).collect();
    let twists: Vec<_> = (0..SMALL).map(|_| vec6(&mut rng, 1.0)).collect();
    let wrenches: Vec<_> = (0..SMALL).map(|_| vec6(&mut rng, 40.0)).collect();
    let setpoint = pose(&mut rng);

    let law = CartesianImpedance::try_new(CartesianImpedanceParams::default()).unwrap();
    let damping = Matrix6::from_diagonal_element(60.0);
    c.bench_function("control/impedance_wrench/6d/const", |b| {
        b.iter(|| {
            let i = k.next_index() & (SMALL - 1);
            let w = law.wrench(black_box(&poses[i]), &setpoint, &twists[i], &damping);
            black_box(w.total())
        })
    });

    let pid = ForcePid::try_new(ForcePidParams::default()).unwrap();
    let mut state = ForcePidState::new();
    let desired = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
    c.bench_function("control/force_pid/6d/const", |b| {
        b.iter(|| {
            let i = k.next_index() & (SMALL - 1);
            let terms = pid.update(
                &mut state,
                black_box(&wrenches[i]),
                &desired,
                &Vector6::zeros(),
            );
            black_box(terms.sum())
        })
    });

    let rho = ContactShaping::try_new(ContactShapingParams::default()).unwrap();
    let desired = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.3, 0.0);
    c.bench_function("control/contact_shaping/6d/const", |b| {
        b.iter(|| {
            let i = k.next_index() & (SMALL - 1);
            let s = rho.shaping(black_box(&poses[i]), &setpoint, &desired);
            black_box(s.vector())
        })
    });
}

fn tank_bench<D: Dim>(c: &mut Criterion, dim: D, tag: &str)
where
    DefaultAllocator: nalgebra::allocator::Allocator<D>,
{
    let mut rng = SplitMix64::new(SEED ^ 0x7a4c);
    let mut k = Cycle::default();
    let max_flow =
        OVector::<f64, D>::from_iterator_generic(dim, U1, [0.5, 0.5, 0.5, 1.0, 1.0, 1.0]);
    let h = 1e-3;
    let displacements: Vec<OVector<f64, D>> = (0..SMALL)
        .map(|_| max_flow.map(|m| rng.uniform(-m, m) * h))
        .collect();
    let requests: Vec<OVector<f64, D>> = (0..SMALL)
        .map(|_| {
            OVector::from_iterator_generic(dim, U1, (0..6).map(|_| rng.uniform(-200.0, 200.0)))
        })
        .collect();
    let dissipated: Vec<f64> = (0..SMALL).map(|_| rng.uniform(0.0, 0.05)).collect();
    let bound = DisplacementBound::from_flow_limits(max_flow, h).unwrap();
    let tank =
        SampledTank::try_new(TankConfig::try_new(1e-3, 20.0, 4.232).unwrap(), bound, 2.0).unwrap();
    let mut state = tank.initial_state();
    c.bench_function(&format!("tanks/sampled_tick/6d/{tag}"), |b| {
        b.iter(|| {
            let i = k.next_index() & (SMALL - 1);
            let input = SampledInput {
                displacement: black_box(&displacements[i]),
                dissipated: dissipated[i],
                sampling: 0.0,
                request: &requests[i],
            };
            black_box(tank.tick(&mut state, &input))
        })
    });
}

fn control(c: &mut Criterion) {
    for robot in Robot::ALL {
        robot_benches::<Const<7>>(c, robot, "const");
        robot_benches::<Dyn>(c, robot, "dyn");
        unified_benches::<Const<7>>(c, robot, "const");
        unified_benches::<Dyn>(c, robot, "dyn");
    }
    cartesian_benches(c);
    tank_bench(c, U6, "const");
    tank_bench(c, Dyn(6), "dyn");
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = control
}
criterion_main!(benches);
