//! Benchmarks of `phorce-core`: evaluating and stepping a composite.
//!
//! - `core/diagram_derivative/<msd|nested>/dyn`: one evaluation of the composite's state
//!   derivative (every block, the junction solve, the interconnection);
//! - `core/simulation_step_rk4/<msd|nested>/dyn`: one RK4 step of `Simulation` (four
//!   evaluations, the energy ledger).
//!
//! `msd` is a mass, spring, damper and force source on a 1-junction; `nested` puts that
//! diagram inside another one with a 3-DOF joint-space inertia and a Cartesian spring joined
//! by a configuration-modulated transformer (the shape of `J(q)ᵀ` between spaces). Diagrams
//! are sized at run time (slices), so there is only a `dyn` variant.

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use phorce_core::block::Block;
use phorce_core::diagram::{Diagram, DiagramBuilder, Modulation};
use phorce_core::integrators::Rk4;
use phorce_core::port::{Cartesian, Joint};
use phorce_core::primitives::{Damper, EffortSource, Inertia, Mass, Spring};
use phorce_core::simulation::Simulation;
use std::hint::black_box;

fn msd() -> Diagram {
    let mut b = DiagramBuilder::new();
    let m = b.add("m", Mass::scalar(1.0));
    let c = b.add("c", Damper::scalar(0.3));
    let k = b.add("k", Spring::scalar(9.0));
    let f = b.add(
        "f",
        EffortSource::new(1, |t: f64, f: &mut [f64]| f[0] = t.sin()),
    );
    b.one_junction(
        "v",
        &[
            m.port(Mass::PORT),
            c.port(Damper::PORT),
            k.port(Spring::PORT),
            f.port(EffortSource::PORT),
        ],
    );
    b.build().expect("msd diagram is valid")
}

fn nested() -> Diagram {
    let mut b = DiagramBuilder::new();
    let _osc = b.add("oscillator", msd());
    let arm = b.add(
        "arm",
        Inertia::<Joint>::new(&(DMatrix::identity(3, 3) * 2.0)),
    );
    let wall = b.add("wall", Spring::<Cartesian>::new(100.0));
    b.transformer(
        "jacobian",
        wall.port(Spring::PORT),
        arm.port(Inertia::PORT),
        Modulation::modulated(move |ctx, mut t| {
            let p = ctx.state(arm);
            for i in 0..6 {
                for j in 0..3 {
                    t[(i, j)] = (0.2 * (i + j) as f64 + 0.1 * p[j]).cos();
                }
            }
        }),
    );
    b.build().expect("nested diagram is valid")
}

fn composite_benches(c: &mut Criterion, name: &str, diagram: Diagram) {
    let nx = diagram.state_dim();
    let x0: Vec<f64> = (0..nx).map(|i| 0.1 * i as f64).collect();
    let mut scratch = vec![0.0; diagram.scratch_len()];
    let mut dx = vec![0.0; nx];
    let mut t = 0.0;
    c.bench_function(&format!("core/diagram_derivative/{name}/dyn"), |b| {
        b.iter(|| {
            t += 1e-3;
            diagram.derivative(black_box(t), black_box(&x0), &[], &mut dx, &mut scratch);
            black_box(dx[0])
        })
    });
    let mut sim = Simulation::new(diagram, Rk4::default(), 1e-3, &x0).expect("simulation");
    c.bench_function(&format!("core/simulation_step_rk4/{name}/dyn"), |b| {
        b.iter(|| {
            sim.step().expect("step");
            black_box(sim.state()[0])
        })
    });
}

fn core(c: &mut Criterion) {
    composite_benches(c, "msd", msd());
    composite_benches(c, "nested", nested());
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = core
}
criterion_main!(benches);
