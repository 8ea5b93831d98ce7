//! [`Imex::with_reuse`]: the linear part formed every `k` steps and reused in between (a
//! lagged Jacobian). When it is formed, that a constant linear part reused changes nothing,
//! that a lagged state-dependent one keeps the method second order and close to the fresh
//! one, and that a static equilibrium stays a bit-exact fixed point.

mod common;

use common::position_mass_on_spring;
use core::num::NonZeroUsize;
use std::sync::atomic::Ordering;

use phorce_core::block::{Block, Workspace, observe_scratch_len, port_values_len};
use phorce_core::diagram::{Diagram, DiagramBuilder};
use phorce_core::integrators::{Imex, Integrator, Rk4};
use phorce_core::port::{PortDef, Scalar};
use phorce_core::primitives::{Damper, EffortSource, Mass, Spring};
use phorce_core::simulation::Simulation;

fn reuse(k: usize) -> NonZeroUsize {
    NonZeroUsize::new(k).expect("positive")
}

/// One step of `imex` at `(t, h)` on `d`, outside a simulation (so that `h` can change).
fn step(imex: &mut Imex, d: &Diagram, t: f64, h: f64, x: &mut [f64], ws: &mut Workspace) {
    let u = vec![0.0; port_values_len(d.ports())];
    let mut scratch = vec![0.0; observe_scratch_len(d)];
    imex.step(d, t, h, x, &u, &mut scratch, None, ws)
        .expect("the step succeeds");
}

/// With a reuse of 3 the linear part is formed at steps 0, 3 and 6 of seven; a step of
/// another size forms it anew, and so does the first step back at the old size.
#[test]
fn the_linear_part_is_formed_every_k_steps_and_for_each_new_step_size() {
    let (d, formed) = position_mass_on_spring(4.0, 0.3, |t| t.sin());
    let mut imex = Imex::default().with_reuse(reuse(3));
    imex.prepare(&d);
    let mut ws = d.workspace();
    // The mass's position and velocity, the spring's deflection.
    let mut x = [0.3, -0.2, 0.1];
    let h = 1e-2;
    for s in 0..7 {
        step(&mut imex, &d, s as f64 * h, h, &mut x, &mut ws);
    }
    assert_eq!(formed.load(Ordering::Relaxed), 3, "steps 0, 3 and 6");
    step(&mut imex, &d, 0.07, 0.5 * h, &mut x, &mut ws);
    assert_eq!(formed.load(Ordering::Relaxed), 4, "a new step size");
    step(&mut imex, &d, 0.075, 0.5 * h, &mut x, &mut ws);
    assert_eq!(formed.load(Ordering::Relaxed), 4, "reused at that size");
    step(&mut imex, &d, 0.08, h, &mut x, &mut ws);
    assert_eq!(formed.load(Ordering::Relaxed), 5, "back at the first size");
    // A new `prepare` forgets the formed part.
    imex.prepare(&d);
    step(&mut imex, &d, 0.09, h, &mut x, &mut ws);
    assert_eq!(formed.load(Ordering::Relaxed), 6, "after prepare");
    assert_eq!(imex.reuse(), 3);
}

/// A mass-spring-damper whose linear part is constant, pushed by a force in the kick:
/// reusing its linear part for 7 steps gives the states and the books of forming it at
/// every step, bit for bit (the reused values are the ones a formation would give).
#[test]
fn a_constant_linear_part_reused_changes_nothing() {
    let run = |k: usize| {
        let mut b = DiagramBuilder::new();
        let mass = b.add("mass", Mass::scalar(2.0));
        let spring = b.add("spring", Spring::scalar(50.0));
        let damper = b.add("damper", Damper::scalar(0.7));
        let force = b.add(
            "force",
            EffortSource::<Scalar, _>::new(1, |t, y: &mut [f64]| y[0] = (3.0 * t).cos()),
        );
        b.one_junction(
            "j",
            &[
                mass.port(Mass::PORT),
                spring.port(Spring::PORT),
                damper.port(Damper::PORT),
                force.port(PortDef::<_, Scalar>::new(0)),
            ],
        );
        let d = b.build().unwrap();
        let mut sim =
            Simulation::new(d, Imex::default().with_reuse(reuse(k)), 1e-2, &[0.4, 0.1]).unwrap();
        sim.run_for(2.0).unwrap();
        let books: Vec<(f64, f64)> = sim
            .ledger()
            .rows()
            .iter()
            .map(|r| (r.dissipated, r.supplied.iter().sum()))
            .collect();
        (sim.state().to_vec(), books)
    };
    let (fresh, reused) = (run(1), run(7));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&fresh.0), bits(&reused.0));
    assert_eq!(fresh.1, reused.1);
}

/// The position mass on a spring and a damper, driven by `sin t`, from `x = 0.6` with the
/// spring deflected by 0.2 (so that
/// `μ` changes by a factor of up to 1.4 along the run): at `t = 4 s` against RK4 at a step
/// 64 times smaller (an independent method whose own error is some 10⁻¹⁰ here), `imex`
/// reusing its linear part for 4 steps
/// - stays second order: halving the step divides the error by 3.5 to 4.5;
/// - is as accurate as forming it at every step, to within 2 % of that error (measured:
///   0.4 %, 0.03 %, 0.07 %; the lag moves only the error constant, since the split
///   `f = f_A + f_B` is exact for any `L`), and not identical to it (the lag is exercised).
#[test]
fn a_lagged_linear_part_keeps_second_order_and_the_fresh_accuracy() {
    let (k, c) = (9.0, 0.4);
    let x0 = [0.6, 0.0, 0.2];
    let reference = {
        let (d, _) = position_mass_on_spring(k, c, f64::sin);
        let mut sim = Simulation::new(d, Rk4::default(), 0.05 / 64.0, &x0).unwrap();
        sim.run_for(4.0).unwrap();
        sim.state().to_vec()
    };
    let error = |h: f64, k_reuse: usize| {
        let (d, _) = position_mass_on_spring(k, c, f64::sin);
        let mut sim =
            Simulation::new(d, Imex::default().with_reuse(reuse(k_reuse)), h, &x0).unwrap();
        sim.run_for(4.0).unwrap();
        common::max_abs_diff(sim.state(), &reference)
    };
    let lagged: Vec<f64> = [0.05, 0.025, 0.0125].iter().map(|&h| error(h, 4)).collect();
    for w in lagged.windows(2) {
        let ratio = w[0] / w[1];
        assert!((3.5..4.5).contains(&ratio), "errors {lagged:?}");
    }
    for (&h, &e) in [0.05, 0.025, 0.0125].iter().zip(&lagged) {
        let fresh = error(h, 1);
        assert!(
            e != fresh && (e - fresh).abs() < 0.02 * fresh,
            "h = {h}: lagged {e:e}, fresh {fresh:e}"
        );
    }
}

/// The position mass at rest where the spring holds a constant force exactly in floating
/// point (`k s = F` with `k = 4`, `F = 2`, the deflection `s = 0.5`): with the linear part
/// reused for 5 steps,
/// a thousand stiff steps leave the state bit for bit where it was.
#[test]
fn a_static_equilibrium_stays_put_under_reuse() {
    let (d, formed) = position_mass_on_spring(4.0, 0.5, |_| 2.0);
    let x0 = [0.3, 0.0, 0.5];
    let mut sim = Simulation::new(d, Imex::default().with_reuse(reuse(5)), 10.0, &x0).unwrap();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    assert_eq!(sim.state(), &x0);
    assert_eq!(formed.load(Ordering::Relaxed), 200);
}

/// A stiff position mass (`k = 10⁸`, `ω h ≈ 10³` at `h = 0.1`, with a damper) reusing its
/// linear part for 4 steps: the stiff spring stays in the implicit part, so 200 steps stay
/// bounded by the initial energy and come to rest at the equilibrium (the force `F = 2`
/// over `k`), where an explicit treatment of the spring (RK4's limit `ω h < 2.8`) diverges
/// within a few steps.
#[test]
fn a_reused_stiff_linear_part_stays_implicit() {
    let k = 1e8;
    let (d, _) = position_mass_on_spring(k, 50.0, |_| 2.0);
    let x0 = [0.2, 0.0, 1e-6];
    let mut sim = Simulation::new(d, Imex::default().with_reuse(reuse(4)), 0.1, &x0).unwrap();
    for _ in 0..200 {
        sim.step().unwrap();
        let [x, v, s] = [sim.state()[0], sim.state()[1], sim.state()[2]];
        assert!(
            x.abs() < 1.0 && v.abs() < 1.0 && s.abs() < 1e-5,
            "t = {}: {x} {v} {s}",
            sim.time()
        );
    }
    let s = sim.state()[2];
    assert!(
        (s - 2.0 / k).abs() < 1e-12,
        "deflection {s}, want {}",
        2.0 / k
    );
}

/// A step that does not start where the last one ended (the state set between steps) books
/// the implicit part's dissipation from the storage at its own start, not at the last
/// step's end: with the linear part reused (constant here), its books are those of a fresh
/// integrator's first step from that state, bit for bit.
#[test]
fn a_step_from_elsewhere_books_from_its_own_start() {
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(2.0));
    let k = b.add("spring", Spring::scalar(50.0));
    let c = b.add("damper", Damper::scalar(3.0));
    b.one_junction(
        "j",
        &[
            m.port(Mass::PORT),
            k.port(Spring::PORT),
            c.port(Damper::PORT),
        ],
    );
    let d = b.build().unwrap();
    let mut specs = Vec::new();
    d.ledger_rows("", &mut specs);
    let u = vec![0.0; port_values_len(d.ports())];
    let mut scratch = vec![0.0; observe_scratch_len(&d)];
    let h = 1e-2;
    // One step with books into fresh rows; the rows' dissipations.
    let mut booked = |imex: &mut Imex, x: &mut [f64], ws: &mut Workspace| {
        let mut ledger = phorce_core::ledger::EnergyLedger::new(&specs);
        imex.step(&d, 0.0, h, x, &u, &mut scratch, Some(ledger.rows_mut()), ws)
            .expect("the step succeeds");
        ledger
            .rows()
            .iter()
            .map(|r| r.dissipated.to_bits())
            .collect::<Vec<_>>()
    };
    let mut imex = Imex::default().with_reuse(reuse(10));
    imex.prepare(&d);
    let mut ws = d.workspace();
    let mut x = [0.4, 0.0];
    booked(&mut imex, &mut x, &mut ws);
    let mut elsewhere = [-0.1, 1.5];
    let reused = booked(&mut imex, &mut elsewhere, &mut ws);
    let mut fresh = Imex::default().with_reuse(reuse(10));
    fresh.prepare(&d);
    let mut x_fresh = [-0.1, 1.5];
    let first = booked(&mut fresh, &mut x_fresh, &mut d.workspace());
    assert_eq!(reused, first);
    assert_eq!(elsewhere.map(f64::to_bits), x_fresh.map(f64::to_bits));
}
