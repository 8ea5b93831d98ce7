//! # Audit a controller you wrote yourself
//!
//! Run with `cargo run --example audit_your_controller`.
//!
//! A passivity-based controller is only as safe as the energy argument behind it, and that
//! argument is easy to break by a sign. `phorce::verify` checks it for *any* block, not only
//! for the ones phorce ships. Here we write a tiny PD controller as a block, audit it, watch
//! the audit catch a sign error with a concrete counterexample, fix it, and audit again.
//!
//! The controller is a virtual spring `k` and damper `d` between the robot and a set-point.
//! As a port-based block it has one port: it **receives the robot's velocity** `v` (a flow)
//! and **returns the force** `F` it resists with (an effort). Its state is the spring's
//! elongation `q` (`q̇ = v`), and its storage is the spring's energy `H = ½kq²`.
//!
//! The power entering the block is `F·v`. A passive controller never gives back more energy
//! than it received: `Ḣ ≤ F·v` at every state and input — that is what the audit checks, on
//! hundreds of random `(q, v)`.

mod common;
use common::narrate;

use phorce::core::block::Block;
use phorce::core::diagram::DiagramBuilder;
use phorce::core::integrators::ImplicitMidpoint;
use phorce::core::port::{Causality, PortDef, PortSpec, Scalar};
use phorce::core::primitives::Mass;
use phorce::core::simulation::Simulation;
use phorce::verify::instantaneous::InstantaneousAudit;
use phorce::verify::lti::{PositiveRealOptions, linearise, positive_real};
use phorce::verify::proptest::prelude::*;
use phorce::verify::recorder::Recorder;
use phorce::verify::trajectory::DEFAULT_TOLERANCE;

/// A PD controller: `F = k q + d v`, written as a block. `damping_sign` is where we slip.
struct Pd {
    k: f64,
    d: f64,
    damping_sign: f64,
    ports: Vec<PortSpec>,
}

impl Pd {
    const PORT: PortDef<Pd, Scalar> = PortDef::new(0);

    fn new(k: f64, d: f64, damping_sign: f64) -> Self {
        Self {
            k,
            d,
            damping_sign,
            ports: vec![PortSpec::of::<Scalar>("robot", 1, Causality::FlowIn)],
        }
    }
}

impl Block for Pd {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1 // the spring elongation q
    }
    fn has_feedthrough(&self) -> bool {
        true // the damping force depends on the velocity directly
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * self.k * x[0] * x[0]
    }
    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        // "Damping opposes motion, so subtract it" — the classic slip: the force we return is
        // the force the controller *resists* with, and resisting motion means +d·v.
        y[0] = self.k * x[0] + self.damping_sign * self.d * u[0];
    }
    fn derivative(&self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64], _scratch: &mut [f64]) {
        dx[0] = u[0];
    }
    fn dissipation(&self, _t: f64, _x: &[f64], u: &[f64], _scratch: &mut [f64]) -> f64 {
        self.d * u[0] * u[0] // what we *believe* it dissipates
    }
    fn state_label(&self, _index: usize) -> String {
        "q (spring elongation)".into() // names the state in audit reports
    }
}

/// Random elongations (±0.5 m) and velocities (±2 m/s): the cases of the audit.
fn cases() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-0.5..0.5f64, 1),
        prop::collection::vec(-2.0..2.0f64, 1),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (k, d) = (400.0, 30.0); // N/m, N·s/m

    narrate(
        "1. Audit the controller as written. The audit computes Ḣ from the storage alone (a finite difference along ẋ, with an error bound), so it needs nothing but the Block we wrote. A failed audit is a report, not an error.",
    );
    println!("== 1. the PD controller as first written ==");
    let broken = Pd::new(k, d, -1.0);
    let report = InstantaneousAudit::new(&broken)
        .with_name("my PD")
        .with_cases(256)
        .run(cases())?;
    println!("{report}\n");
    assert!(report.verdict.is_violation());
    // The counterexample is shrunk: proptest simplified the failing case while it kept
    // failing (here to a relaxed spring, q = 0). Read it: Ḣ = 0, but the power entering is
    // F·v = −d v² < 0 — the block pushes energy *out* while storing nothing. It is an
    // active element, not a damper. (Its declared dissipation d v² makes the balance
    // residual 2 d v²: our belief about the block and the block disagree.)

    // The linear view says the same: linearised, the block is G(s) = k/s − d, and
    // Re G(jω) = −d at every frequency, so its input-feedforward passivity index is −d:
    // it would take d of extra damping to make it passive.
    let lin = linearise(&broken, &[0.0], &[0.0], 0.0)?;
    println!(
        "{}\n",
        positive_real(&lin.system, &PositiveRealOptions::default())?
    );

    narrate(
        "2. Fix the sign and audit again, this time also checking our declared dissipation: Ḣ = F·v − d(x, u) with d ≥ 0.",
    );
    println!("== 2. the fixed controller ==");
    let fixed = Pd::new(k, d, 1.0);
    let report = InstantaneousAudit::new(&fixed)
        .with_name("my PD (fixed)")
        .with_balance(true)
        .run(cases())?;
    println!("{report}");
    assert!(report.verdict.is_pass());
    let lin = linearise(&fixed, &[0.0], &[0.0], 0.0)?;
    // Now ν = +d: strictly input passive, the damping is the margin.
    println!(
        "{}\n",
        positive_real(&lin.system, &PositiveRealOptions::default())?
    );

    narrate(
        "3. Close the loop with a 2 kg \"robot\" (a mass) and check the energy along a run: the controller side must never have given out more than it received.",
    );
    println!("== 3. along a closed-loop run ==");
    let mut b = DiagramBuilder::new();
    let robot = b.add("robot", Mass::scalar(2.0));
    let pd = b.add("pd", fixed);
    b.feedback("coupling", robot.port(Mass::PORT), pd.port(Pd::PORT));
    let lp = b.build()?;
    // The robot starts with 1 N·s of momentum, the controller's spring relaxed.
    let sim = Simulation::new(lp, ImplicitMidpoint::default(), 1e-3, &[1.0, 0.0])?;
    let mut rec = Recorder::new(sim, 3001);
    rec.run_for(3.0)?;
    for r in rec.audit_blocks(DEFAULT_TOLERANCE)? {
        println!("{r}");
    }
    println!(
        "{}",
        rec.audit_group("controller side", &["pd"], DEFAULT_TOLERANCE)?
    );
    Ok(())
}
