//! # A mass, a spring, a damper and a force: port-based modelling in five blocks
//!
//! Run with `cargo run --release --example mass_spring_damper`.
//!
//! In port-based modelling a system is not written as one differential equation. It is a
//! set of *blocks*, each of which stores, dissipates or supplies energy, wired together by
//! *power-conserving interconnections* (Dirac structures). Every block talks to the world
//! through *ports*: a pair of an effort (here a force, in N) and a flow (a velocity, in m/s)
//! whose product is the power that enters the block.
//!
//! Here the classic mass-spring-damper, pushed by a force:
//!
//! ```text
//!            ┌──────── mass m      (stores kinetic energy   p²/2m)
//!  force ────┤ 1 ───── spring k    (stores potential energy ½kq²)
//!  F(t)      └──────── damper c    (dissipates              c v²)
//! ```
//!
//! All four share one velocity, which is what a **1-junction** says: a common flow, and
//! efforts that sum to zero (Newton's law for the mass). The mass *sets* the velocity (it
//! receives a force and answers with a velocity); the others receive the velocity and answer
//! with a force.
//!
//! Because the junction stores and dissipates nothing, the energy of the whole system obeys
//! a simple balance: what the source supplies is stored in the mass and spring or dissipated
//! in the damper. The last line prints how well the simulation honours it.

mod common;
use common::narrate;

use phorce::core::block::Block;
use phorce::core::diagram::DiagramBuilder;
use phorce::core::integrators::ImplicitMidpoint;
use phorce::core::primitives::{Damper, EffortSource, Mass, Spring};
use phorce::core::simulation::Simulation;

fn main() -> Result<(), phorce::core::CoreError> {
    narrate("1. The blocks. Each knows its storage and its port, nothing of the others.");
    let mut b = DiagramBuilder::new();
    let mass = b.add("mass", Mass::scalar(1.0)); // 1 kg
    let spring = b.add("spring", Spring::scalar(25.0)); // 25 N/m
    let damper = b.add("damper", Damper::scalar(0.8)); // 0.8 N·s/m
    // A force of 2 N for the first 3 s, then nothing: the system settles back.
    let source = b.add(
        "force",
        EffortSource::new(1, |t: f64, f: &mut [f64]| {
            f[0] = if t < 3.0 { 2.0 } else { 0.0 }
        }),
    );

    narrate(
        "2. The interconnection: one velocity shared by all four ports. Wiring a force port to a port of another space (say a wrench) would not compile.",
    );
    b.one_junction(
        "common velocity",
        &[
            mass.port(Mass::PORT),
            spring.port(Spring::PORT),
            damper.port(Damper::PORT),
            source.port(EffortSource::PORT),
        ],
    );

    narrate(
        "3. Build: the builder checks the wiring (every port used once, one port setting the velocity, no algebraic loop, power conserved) and returns a block like any other.",
    );
    let system = b.build()?;
    println!(
        "composed {} blocks, state dimension {} (momentum of the mass, elongation of the spring)",
        system.block_names().count(),
        system.state_dim()
    );

    narrate("4. Simulate with the energy-consistent integrator (implicit midpoint), 1 ms steps.");
    let mut sim = Simulation::new(system, ImplicitMidpoint::default(), 1e-3, &[0.0, 0.0])?;
    println!(
        "{:>6} {:>10} {:>10} {:>12}",
        "t [s]", "x [m]", "v [m/s]", "stored [J]"
    );
    for _ in 0..12 {
        sim.run_for(0.5)?;
        let x = sim.state();
        let stored = sim.ledger().storage();
        println!(
            "{:>6.2} {:>10.5} {:>10.5} {:>12.6}",
            sim.time(),
            x[1],
            x[0] / 1.0,
            stored
        );
    }

    narrate(
        "5. The energy balance, from the ledger: per block, what entered through its port, what it dissipated, what it stores.",
    );
    let ledger = sim.ledger();
    println!(
        "\n{:<8} {:>12} {:>12} {:>12}",
        "block", "supplied [J]", "dissipated", "stored now"
    );
    for row in ledger.rows() {
        println!(
            "{:<8} {:>12.6} {:>12.6} {:>12.6}",
            row.name,
            row.supplied_total(),
            row.dissipated,
            row.storage
        );
    }
    // The source's port takes in minus what it delivers.
    let supplied = -ledger
        .row("force")
        .map(|r| r.supplied_total())
        .unwrap_or(0.0);
    let dissipated = ledger.row("damper").map(|r| r.dissipated).unwrap_or(0.0);
    let stored = ledger
        .row("mass")
        .map(|r| r.storage - r.storage_initial)
        .unwrap_or(0.0)
        + ledger
            .row("spring")
            .map(|r| r.storage - r.storage_initial)
            .unwrap_or(0.0);
    println!(
        "\nthe force supplied {supplied:.6} J; the damper dissipated {dissipated:.6} J; \
         mass and spring store {stored:.6} J"
    );
    println!(
        "energy balance residual: {:e} J",
        stored + dissipated - supplied
    );
    Ok(())
}
