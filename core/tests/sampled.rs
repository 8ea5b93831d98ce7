//! Sampled blocks under zero-order hold: the ledger books exactly what crosses the port
//! over each sample, so a sampled law's passivity is decided by its discrete update.

use phorce_core::CoreError;
use phorce_core::diagram::DiagramBuilder;
use phorce_core::integrators::ImplicitMidpoint;
use phorce_core::port::{Causality, PortDef, PortSpec, Scalar};
use phorce_core::primitives::Mass;
use phorce_core::sampled::{DiscreteBlock, Sampled};
use phorce_core::simulation::Simulation;

/// A digital damper: at each sample it reads the velocity and holds the force `c·v`.
struct DigitalDamper {
    c: f64,
    ports: Vec<PortSpec>,
}

impl DigitalDamper {
    const PORT: PortDef<Sampled<DigitalDamper>, Scalar> = PortDef::new(0);
    fn new(c: f64) -> Self {
        Self {
            c,
            ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
        }
    }
}

impl DiscreteBlock for DigitalDamper {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        0
    }
    fn storage(&self, _x: &[f64]) -> f64 {
        0.0
    }
    fn update(&self, _t: f64, _x: &mut [f64], u: &[f64], _exchanged: f64, y: &mut [f64]) {
        y[0] = self.c * u[0];
    }
}

/// A 1 kg mass braked by a digital damper `c`, sampled every `period`; returns the final
/// kinetic energy, the energy the damper took (booked dissipation plus what it holds since
/// its last sample) and the ledger residual.
fn brake(c: f64, period: f64) -> (f64, f64, f64) {
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(1.0));
    let law = Sampled::try_new(DigitalDamper::new(c), period).unwrap();
    let x_law = law.initial_state(&[]);
    let d = b.add("brake", law);
    b.feedback("contact", m.port(Mass::PORT), d.port(DigitalDamper::PORT));
    let mut x0 = vec![1.0];
    x0.extend(x_law);
    let mut sim =
        Simulation::new(b.build().unwrap(), ImplicitMidpoint::default(), 1e-4, &x0).unwrap();
    sim.run_for(2.0).unwrap();
    let l = sim.ledger();
    let p = sim.state()[0];
    // Energy exchanged since the last sample is still held (the hold's storage): count it.
    let brake = l.row("brake").unwrap();
    (0.5 * p * p, brake.dissipated + brake.storage, l.residual())
}

#[test]
fn a_well_sampled_digital_damper_dissipates_and_the_books_close() {
    // c·T/m = 0.02: the sampled damper behaves like a damper.
    let (kinetic, dissipated, residual) = brake(2.0, 1e-2);
    assert!(kinetic < 0.5 * 0.03, "the mass is braked: {kinetic}");
    assert!((dissipated - (0.5 - kinetic)).abs() < 1e-12, "{dissipated}");
    // The ledger closes to round-off: the hold integrates exactly what crosses the port.
    assert!(residual.abs() < 1e-12, "{residual:e}");
}

#[test]
fn a_badly_sampled_digital_damper_generates_energy_and_the_books_show_it() {
    // c·T/m = 2.5 > 2: the sampled "damper" overshoots every sample and pumps energy in.
    let (kinetic, dissipated, residual) = brake(50.0, 5e-2);
    assert!(kinetic > 0.5, "energy grows: {kinetic}");
    assert!(
        dissipated < 0.0,
        "negative dissipation booked: {dissipated}"
    );
    assert!(residual.abs() < 1e-9 * kinetic.max(1.0), "{residual:e}");
}

#[test]
fn a_sample_period_that_is_not_a_multiple_of_the_step_is_refused() {
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(1.0));
    let law = Sampled::try_new(DigitalDamper::new(1.0), 1.5e-3).unwrap();
    let x_law = law.initial_state(&[]);
    let d = b.add("brake", law);
    b.feedback("contact", m.port(Mass::PORT), d.port(DigitalDamper::PORT));
    let mut x0 = vec![1.0];
    x0.extend(x_law);
    let e = Simulation::new(b.build().unwrap(), ImplicitMidpoint::default(), 1e-3, &x0)
        .err()
        .unwrap();
    assert!(matches!(e, CoreError::SamplePeriodMismatch { .. }));
    assert_eq!(
        e.to_string(),
        "sample period 0.0015 s of `brake` is not an integer multiple of the step 0.001 s"
    );
}
