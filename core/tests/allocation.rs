//! Evaluating and stepping a composite allocates nothing after construction.

use nalgebra::DMatrix;
use phorce_core::block::Block;
use phorce_core::diagram::{DiagramBuilder, Modulation};
use phorce_core::integrators::{Imex, ImplicitMidpoint, Integrator, Rk4, SemiImplicitEuler};
use phorce_core::port::{Cartesian, Joint};
use phorce_core::primitives::{Damper, EffortSource, Inertia, Mass, Spring};
use phorce_core::simulation::Simulation;
use phorce_core::testing::{CountingAllocator, allocations};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

/// A composite with a junction, a feedthrough damper, a source, a modulated transformer
/// between spaces, and a nested diagram.
fn composite() -> phorce_core::diagram::Diagram {
    let mut inner = DiagramBuilder::new();
    let m = inner.add("m", Mass::scalar(1.0));
    let c = inner.add("c", Damper::scalar(0.3));
    let k = inner.add("k", Spring::scalar(9.0));
    let f = inner.add(
        "f",
        EffortSource::new(1, |t: f64, f: &mut [f64]| f[0] = t.sin()),
    );
    inner.one_junction(
        "v",
        &[
            m.port(Mass::PORT),
            c.port(Damper::PORT),
            k.port(Spring::PORT),
            f.port(EffortSource::PORT),
        ],
    );
    let inner = inner.build().unwrap();

    let mut b = DiagramBuilder::new();
    let _osc = b.add("oscillator", inner);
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
    b.build().unwrap()
}

fn check<I: Integrator>(integ: I) {
    let d = composite();
    let nx = d.state_dim();
    let x0: Vec<f64> = (0..nx).map(|i| 0.1 * i as f64).collect();
    let mut scratch = vec![0.0; d.scratch_len()];
    let mut dx = vec![0.0; nx];
    let n = allocations(|| {
        d.derivative(0.0, &x0, &[], &mut dx, &mut scratch);
        let _ = d.dissipation(0.0, &x0, &[], &mut scratch);
        let _ = d.storage(&x0);
    });
    assert_eq!(n, 0, "evaluating the composite allocated {n} times");
    let mut sim = Simulation::new(d, integ, 1e-3, &x0).unwrap();
    sim.step().unwrap();
    let name = sim.integrator().name();
    let n = allocations(|| {
        for _ in 0..1000 {
            sim.step().unwrap();
        }
    });
    assert_eq!(n, 0, "1000 steps with {name} allocated {n} times");
}

#[test]
fn stepping_a_composite_allocates_nothing() {
    check(Rk4::default());
    check(SemiImplicitEuler::default());
    check(ImplicitMidpoint::default());
    check(Imex::default());
}

/// A mass and a spring coupled through a transformer whose modulus is the time: the
/// coupling in `L` is zero at the first step and appears at the second, so `Imex` grows its
/// structure and analyses it again inside the counted steps.
#[test]
fn imex_grows_its_structure_without_allocating() {
    let mut b = DiagramBuilder::new();
    let m = b.add("m", Mass::scalar(1.0));
    let k = b.add("k", Spring::scalar(1e4));
    let c = b.add("c", Damper::scalar(0.5));
    b.one_junction(
        "v",
        &[
            m.port(Mass::PORT),
            k.port(Spring::PORT),
            c.port(Damper::PORT),
        ],
    );
    let m2 = b.add("m2", Mass::scalar(2.0));
    let k2 = b.add("k2", Spring::scalar(1e4));
    b.transformer(
        "t",
        k2.port(Spring::PORT),
        m2.port(Mass::PORT),
        Modulation::modulated(|ctx, mut t| t[(0, 0)] = ctx.t),
    );
    let d = b.build().unwrap();
    let x0 = [0.3, 0.01, -0.2, 0.02];
    let mut sim = Simulation::new(d, Imex::default(), 1e-3, &x0).unwrap();
    sim.step().unwrap();
    let n = allocations(|| {
        for _ in 0..100 {
            sim.step().unwrap();
        }
    });
    assert_eq!(n, 0, "100 imex steps allocated {n} times");
    assert!(sim.state().iter().all(|v| v.is_finite()));
}

#[test]
fn the_counter_counts() {
    let n = allocations(|| {
        let v = vec![1.0f64; 16];
        std::hint::black_box(&v);
    });
    assert_eq!(n, 1);
}
