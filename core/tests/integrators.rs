//! Integrators on an undamped oscillator: the energy-consistent scheme keeps `H` to
//! round-off over 10⁶ steps, RK4 drifts exactly as its stability function predicts, and
//! semi-implicit Euler oscillates without drift. Plus the discrete energy balance of a
//! damped, driven system and the typed integration errors.

use phorce_core::CoreError;
use phorce_core::block::Block;
use phorce_core::diagram::{Diagram, DiagramBuilder};
use phorce_core::integrators::{ImplicitMidpoint, Integrator, Rk4, SemiImplicitEuler};
use phorce_core::port::{Causality, PortSpec, Scalar};
use phorce_core::primitives::{Damper, EffortSource, Mass, Spring};
use phorce_core::simulation::Simulation;

/// Mass 1 kg and spring 1 N/m (ω = 1 rad/s) in feedback; state (p, q).
fn oscillator() -> Diagram {
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(1.0));
    let k = b.add("spring", Spring::scalar(1.0));
    b.feedback("bond", m.port(Mass::PORT), k.port(Spring::PORT));
    b.build().unwrap()
}

fn run<I: Integrator>(integ: I, h: f64, steps: u64) -> (f64, f64, f64) {
    let mut sim = Simulation::new(oscillator(), integ, h, &[0.0, 1.0]).unwrap();
    let h0 = sim.ledger().storage();
    let mut max_dev: f64 = 0.0;
    for _ in 0..steps {
        sim.step().unwrap();
        max_dev = max_dev.max((sim.ledger().storage() - h0).abs());
    }
    (h0, sim.ledger().storage(), max_dev)
}

#[test]
fn implicit_midpoint_keeps_quadratic_energy_to_round_off_over_a_million_steps() {
    let (h0, h1, max_dev) = run(ImplicitMidpoint::default(), 0.1, 1_000_000);
    // Each step conserves the quadratic invariant up to the Newton tolerance (a few ulps of
    // the state); a random walk of 10⁶ such errors stays below ~1e3 · 1e-16 relative.
    assert!(
        max_dev / h0 < 1e-11,
        "midpoint energy deviation {max_dev:e} J of {h0} J (final {h1})"
    );
}

#[test]
fn rk4_drifts_at_its_order() {
    // For ẍ = −ω²x, one RK4 step multiplies the energy by |R(iωh)|², with
    // R(z) = 1 + z + z²/2 + z³/6 + z⁴/24: |R|² = 1 − (ωh)⁶/72 + (ωh)⁸/576.
    let factor = |wh: f64| 1.0 - wh.powi(6) / 72.0 + wh.powi(8) / 576.0;
    let n = 1_000_000u64;
    let (h0, h1, _) = run(Rk4::default(), 0.1, n);
    let predicted = h0 * factor(0.1).powf(n as f64);
    assert!(
        ((h1 - predicted) / (h0 - predicted)).abs() < 1e-4,
        "rk4 energy {h1}, predicted {predicted} (drift {})",
        h0 - h1
    );
    let drift_fine = (h0 - h1) / h0;
    assert!(
        drift_fine > 1e-3,
        "rk4 must visibly drift over 1e6 steps: {drift_fine:e}"
    );
    // Over the same simulated time, twice the step loses 2⁵ = 32 times more energy in the
    // log (h⁶ per step, T/h steps: order 5 in log-energy, i.e. order 4 in the state); the
    // (ωh)⁸ term of |R|² makes the exact ratio 31.88.
    let (g0, g1, _) = run(Rk4::default(), 0.2, n / 2);
    let ratio = (g1 / g0).ln() / (h1 / h0).ln();
    assert!((ratio - 31.88).abs() < 0.05, "log-drift ratio {ratio}");
}

#[test]
fn semi_implicit_euler_has_bounded_energy_error_without_drift() {
    let h = 0.05;
    let (h0, h1, max_dev) = run(SemiImplicitEuler::default(), h, 200_000);
    // The map conserves the modified energy H̃ = H − (h/2)·p·q exactly (ω = 1), and
    // |p·q| ≤ H, so |H − H0| ≤ (h/2)·H ≤ (h/2)·H0 / (1 − h/2): bounded, no drift. The bound is
    // attained, so it is asserted with round-off slack only.
    let bound = 0.5 * h * h0 / (1.0 - 0.5 * h);
    assert!(
        max_dev <= bound * (1.0 + 1e-9),
        "max deviation {max_dev} > {bound}"
    );
    assert!(
        max_dev > 0.9 * bound,
        "the O(h) oscillation is there: {max_dev}"
    );
    assert!((h1 - h0).abs() <= bound * (1.0 + 1e-9));
}

#[test]
fn discrete_energy_balance_of_a_damped_driven_system_closes_to_round_off() {
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(0.7));
    let k = b.add("spring", Spring::scalar(30.0));
    let c = b.add("damper", Damper::scalar(0.4));
    let f = b.add(
        "force",
        EffortSource::new(1, |t: f64, f: &mut [f64]| f[0] = (3.0 * t).sin() * 2.0),
    );
    b.one_junction(
        "v",
        &[
            m.port(Mass::PORT),
            k.port(Spring::PORT),
            c.port(Damper::PORT),
            f.port(EffortSource::PORT),
        ],
    );
    let mut sim = Simulation::new(
        b.build().unwrap(),
        ImplicitMidpoint::default(),
        1e-3,
        &[0.2, 0.0],
    )
    .unwrap();
    sim.run_for(10.0).unwrap();
    let l = sim.ledger();
    let scale = l.dissipated().abs() + l.storage().abs();
    for row in l.rows() {
        assert!(
            row.residual().abs() < 1e-12 * (1.0 + scale),
            "{}: {}",
            row.name,
            row.residual()
        );
    }
    let damper = l.row("damper").unwrap().dissipated;
    assert!(damper > 0.01, "the damper dissipates: {damper}");
    // The source delivers what the others store and dissipate.
    let delivered = -l.row("force").unwrap().supplied_total();
    assert!(
        (delivered - damper - (l.storage() - l.storage_initial())).abs() < 1e-12 * (1.0 + scale)
    );
    // The internal port energies cancel (the junction is lossless): the system's total
    // supplied energy is zero up to round-off, as it has no exported port.
    assert!(l.supplied().abs() < 1e-12 * (1.0 + scale));
    // RK4 books at its stages: the residual is its (small, non-zero) integration error.
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(0.7));
    let k = b.add("spring", Spring::scalar(30.0));
    b.feedback("bond", m.port(Mass::PORT), k.port(Spring::PORT));
    let mut sim = Simulation::new(b.build().unwrap(), Rk4::default(), 1e-2, &[0.2, 0.0]).unwrap();
    sim.run_for(10.0).unwrap();
    let r = sim.ledger().residual();
    assert!(r.abs() > 1e-12 && r.abs() < 1e-5, "rk4 residual {r:e}");
}

/// A block whose derivative is NaN once its state passes 1.
struct Blowup {
    ports: Vec<PortSpec>,
}

impl Block for Blowup {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        x[0] * x[0]
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64], _s: &mut [f64]) {
        y.fill(0.0);
    }
    fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        dx[0] = if x[0] > 1.0 { f64::NAN } else { 1.0 };
    }
    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
        0.0
    }
}

#[test]
fn a_non_finite_state_is_a_typed_error_naming_the_component() {
    let mut b = DiagramBuilder::new();
    let _ = b.add("runaway", Blowup { ports: vec![] });
    let mut sim = Simulation::new(b.build().unwrap(), Rk4::default(), 0.5, &[0.0]).unwrap();
    sim.step().unwrap();
    sim.step().unwrap();
    let err = sim.step().unwrap_err();
    assert!(matches!(err, CoreError::NonFiniteState { index: 0, .. }));
    assert_eq!(
        err.to_string(),
        "non-finite state at t = 1.5 s: component 0 (runaway.x[0]) is NaN"
    );
    // A non-finite initial state is refused up front.
    let err = Simulation::new(oscillator(), Rk4::default(), 0.1, &[f64::INFINITY, 0.0])
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "non-finite state at t = 0 s: component 0 (mass.x[0]) is inf"
    );
    let err = Simulation::new(oscillator(), Rk4::default(), 0.1, &[0.0])
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "wrong size for the initial state: expected 2, got 1"
    );
    let err = Simulation::new(oscillator(), Rk4::default(), 0.0, &[0.0, 0.0])
        .err()
        .unwrap();
    assert_eq!(
        err.to_string(),
        "physics step must be finite and > 0, got 0"
    );
}

#[test]
fn midpoint_reports_a_singular_newton_matrix() {
    // ẋ = (2/h)·x makes I − h/2·∂f/∂x singular.
    struct Bad(Vec<PortSpec>);
    impl Block for Bad {
        fn ports(&self) -> &[PortSpec] {
            &self.0
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn storage(&self, _x: &[f64]) -> f64 {
            0.0
        }
        fn output(&self, _t: f64, _x: &[f64], _u: &[f64], y: &mut [f64], _s: &mut [f64]) {
            y.fill(0.0);
        }
        fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
            dx[0] = 20.0 * x[0];
        }
        fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
            0.0
        }
    }
    let bad = Bad(vec![PortSpec::of::<Scalar>("u", 1, Causality::EffortIn)]);
    let mut sim = Simulation::new(bad, ImplicitMidpoint::default(), 0.1, &[1.0]).unwrap();
    let err = sim.step().unwrap_err();
    assert!(
        matches!(
            err,
            CoreError::SingularMatrix {
                integrator: "implicit-midpoint",
                pivot: 0,
                ..
            }
        ),
        "{err}"
    );
    // The message names the integrator (Imex raises the same error for its own solve).
    assert!(
        err.to_string()
            .starts_with("singular matrix in the implicit-midpoint integrator's implicit solve"),
        "{err}"
    );
}
