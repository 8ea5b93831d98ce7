//! Benchmarks of `phorce-dynamics` on both 7-DOF arms, `Const<7>` against `Dyn`:
//! `dynamics/<algorithm>/<lwr3|panda>/<const|dyn>`.
//!
//! Each closure cycles through 1024 seeded inputs (as the Pinocchio benchmark does) and
//! returns one number of the result through `black_box`.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Const, DefaultAllocator, Dim, Dyn};
use phorce_benches::tick::{TickAllocator, TickWorkspace, impedance_tick};
use phorce_benches::{Cycle, Inputs, Robot, SEED};
use phorce_dynamics::algorithms::{self, ReferenceFrame};
use phorce_dynamics::{FixedPointOptions, RobotData};
use std::hint::black_box;

fn robot_benches<D: Dim>(c: &mut Criterion, robot: Robot, tag: &str)
where
    DefaultAllocator: TickAllocator<D>,
{
    let model = robot.model::<D>();
    let flexible = robot.flexible_model::<D>();
    let mut data = RobotData::new(&model);
    let inputs = Inputs::new(&model, SEED);
    let frame = model.frame_id(robot.ee_frame()).expect("fixture frame");
    let name = |what: &str| format!("dynamics/{what}/{}/{tag}", robot.name());
    let (q, v, a, tau) = (&inputs.q, &inputs.v, &inputs.a, &inputs.tau);
    let mut k = Cycle::default();

    c.bench_function(&name("forward_kinematics"), |b| {
        b.iter(|| {
            let i = k.next_index();
            algorithms::forward_kinematics(&model, &mut data, black_box(&q[i])).unwrap();
            black_box(data.frame_placement(frame).translation.x)
        })
    });
    // Pinocchio's `forwardKinematics`: the bodies only, no frame.
    let last_body = model.nv() - 1;
    c.bench_function(&name("forward_kinematics_joints"), |b| {
        b.iter(|| {
            let i = k.next_index();
            algorithms::forward_kinematics_joints(&model, &mut data, black_box(&q[i])).unwrap();
            black_box(data.body_placement(last_body).translation.x)
        })
    });
    c.bench_function(&name("frame_jacobian"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let j = algorithms::frame_jacobian(
                &model,
                &mut data,
                black_box(&q[i]),
                frame,
                ReferenceFrame::WorldAligned,
            )
            .unwrap();
            black_box(j[(0, 0)])
        })
    });
    c.bench_function(&name("rnea"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let t = algorithms::rnea(&model, &mut data, black_box(&q[i]), &v[i], &a[i]).unwrap();
            black_box(t[0])
        })
    });
    c.bench_function(&name("gravity"), |b| {
        b.iter(|| {
            let i = k.next_index();
            black_box(algorithms::gravity(&model, &mut data, black_box(&q[i])).unwrap()[0])
        })
    });
    c.bench_function(&name("nonlinear_effects"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let n =
                algorithms::nonlinear_effects(&model, &mut data, black_box(&q[i]), &v[i]).unwrap();
            black_box(n[0])
        })
    });
    c.bench_function(&name("crba"), |b| {
        b.iter(|| {
            let i = k.next_index();
            black_box(algorithms::crba(&model, &mut data, black_box(&q[i])).unwrap()[(6, 0)])
        })
    });
    c.bench_function(&name("coriolis_matrix"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let m =
                algorithms::coriolis_matrix(&model, &mut data, black_box(&q[i]), &v[i]).unwrap();
            black_box(m[(0, 1)])
        })
    });
    c.bench_function(&name("aba"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let qdd = algorithms::aba(&model, &mut data, black_box(&q[i]), &v[i], &tau[i]).unwrap();
            black_box(qdd[0])
        })
    });
    let mut ws = TickWorkspace::<D>::new(&model);
    c.bench_function(&name("impedance_tick"), |b| {
        b.iter(|| {
            let i = k.next_index();
            black_box(impedance_tick(&model, &mut data, frame, black_box(&q[i]), &mut ws).unwrap())
        })
    });
    // q̄(θ) from θ (the fixed-point iteration starts at θ), tolerance 1e-14 rad.
    let mut q_bar = q[0].clone();
    let options = FixedPointOptions::default();
    c.bench_function(&name("static_equivalent"), |b| {
        b.iter(|| {
            let i = k.next_index();
            let report = flexible
                .static_equivalent(&mut data, black_box(&q[i]), &mut q_bar, options)
                .unwrap();
            black_box((q_bar[0], report.iterations))
        })
    });
}

fn dynamics(c: &mut Criterion) {
    for robot in Robot::ALL {
        robot_benches::<Const<7>>(c, robot, "const");
        robot_benches::<Dyn>(c, robot, "dyn");
    }
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = dynamics
}
criterion_main!(benches);
