//! `phorce demo`: the core's composition and energy ledger on the smallest diagram that shows
//! them (the paper's scenarios are `cargo run --release`, i.e. `phorce reproduce`).
//!
//! Two masses joined by a spring (through a 0-junction and a bond: the spring stretches at
//! the difference of their velocities), the first tied to a wall by a spring and a damper
//! and pushed by a force pulse. The same diagram is simulated with each integrator of
//! phorce-core, and the energy ledger of each run is compared: the implicit midpoint rule
//! closes the books to round-off, RK4 and semi-implicit Euler to their orders.

use std::fmt::Write as _;
use std::path::Path;

use crate::core::CoreError;
use crate::core::block::Block;
use crate::core::diagram::{Diagram, DiagramBuilder};
use crate::core::dirac::Sign;
use crate::core::integrators::{ImplicitMidpoint, Integrator, Rk4, SemiImplicitEuler};
use crate::core::primitives::{Bond, Damper, EffortSource, Mass, Spring};
use crate::core::simulation::Simulation;

use super::CliError;

/// The physics step of the demo [s].
const STEP: f64 = 1e-3;
/// The simulated time [s].
const DURATION: f64 = 10.0;

fn two_masses() -> Result<Diagram, CoreError> {
    let mut b = DiagramBuilder::new();
    let m1 = b.add("m1", Mass::scalar(1.0));
    let m2 = b.add("m2", Mass::scalar(0.5));
    let wall = b.add("wall_spring", Spring::scalar(20.0));
    let damper = b.add("wall_damper", Damper::scalar(0.5));
    let coupling = b.add("coupling", Spring::scalar(8.0));
    let bond = b.add("bond", Bond::scalar());
    let push = b.add(
        "push",
        EffortSource::new(1, |t: f64, f: &mut [f64]| {
            f[0] = if t < 0.5 { 4.0 } else { 0.0 }
        }),
    );
    // m1's velocity is shared by the wall spring, the damper, the push and the bond to the
    // coupling (a 1-junction, whose common flow m1 sets)...
    b.one_junction(
        "v1",
        &[
            m1.port(Mass::PORT),
            wall.port(Spring::PORT),
            damper.port(Damper::PORT),
            push.port(EffortSource::PORT),
            bond.port(Bond::A),
        ],
    );
    // ...and the coupling spring's force acts on m1 (through the bond) and on m2, while it
    // stretches at v1 − v2 (a 0-junction, whose common effort the spring sets).
    b.zero_junction_signed(
        "coupling force",
        &[
            (Sign::Minus, coupling.port(Spring::PORT)),
            (Sign::Plus, bond.port(Bond::B)),
            (Sign::Minus, m2.port(Mass::PORT)),
        ],
    );
    b.build()
}

struct Run {
    name: &'static str,
    residual: f64,
    dissipated: f64,
    delivered: f64,
    final_storage: f64,
}

fn simulate<I: Integrator>(integ: I, csv: Option<&mut String>) -> Result<Run, CoreError> {
    let system = two_masses()?;
    let x0 = vec![0.0; system.state_dim()];
    let mut sim = Simulation::new(system, integ, STEP, &x0)?;
    let mut csv = csv;
    let every = (0.01 / STEP).round() as u64;
    while sim.time() < DURATION - 0.5 * STEP {
        if let Some(out) = csv.as_deref_mut()
            && sim.steps() % every == 0
        {
            let x = sim.state();
            let _ = write!(out, "{:.4}", sim.time());
            for v in x {
                let _ = write!(out, ",{v:.9}");
            }
            let _ = writeln!(out, ",{:.9}", sim.ledger().storage());
        }
        sim.step()?;
    }
    let l = sim.ledger();
    let delivered = -l.row("push").map(|r| r.supplied_total()).unwrap_or(0.0);
    Ok(Run {
        name: sim.integrator().name(),
        residual: l.residual(),
        dissipated: l.row("wall_damper").map(|r| r.dissipated).unwrap_or(0.0),
        delivered,
        final_storage: l.storage(),
    })
}

/// Runs the core demo, writing `out/demo/timeseries.csv` and `out/demo/summary.json`.
///
/// # Errors
/// [`CliError::WriteFailed`] when `out/demo` cannot be written (checked before any work);
/// [`CliError::Internal`] when the demo's diagram does not simulate (a defect).
pub fn run(out: &Path) -> Result<(), CliError> {
    let dir = out.join("demo");
    crate::report::ensure_writable(&dir).map_err(CliError::WriteFailed)?;
    crate::say!(
        "phorce demo: running the core demo, the core's diagram and energy ledger on a small \
         example (the paper's scenarios: `cargo run --release`, or `phorce reproduce`)."
    );
    crate::say!(
        "Two masses, two springs, a damper and a force pulse, composed through 0- and \
         1-junctions; {DURATION} s at a {} ms physics step.\n",
        STEP * 1e3
    );
    let failed = |e: CoreError| CliError::Internal(format!("demo simulation failed: {e}"));
    let mut csv = String::from("t_s,p_m1,p_m2,q_wall,q_coupling,storage_J\n");
    let runs = [
        simulate(ImplicitMidpoint::default(), Some(&mut csv)).map_err(failed)?,
        simulate(Rk4::default(), None).map_err(failed)?,
        simulate(SemiImplicitEuler::default(), None).map_err(failed)?,
    ];
    crate::say!(
        "{:<20} {:>14} {:>14} {:>14} {:>16}",
        "integrator",
        "delivered [J]",
        "dissipated [J]",
        "stored [J]",
        "residual [J]"
    );
    for r in &runs {
        crate::say!(
            "{:<20} {:>14.9} {:>14.9} {:>14.9} {:>16.3e}",
            r.name,
            r.delivered,
            r.dissipated,
            r.final_storage,
            r.residual
        );
    }
    let path = dir.join("timeseries.csv");
    std::fs::write(&path, &csv)
        .map_err(|e| CliError::WriteFailed(format!("cannot write {}: {e}", path.display())))?;
    let mut json = crate::report::summary::provenance();
    json.insert(
        "demo".into(),
        serde_json::json!("two masses, junctions, damper, force pulse"),
    );
    json.insert("step_s".into(), serde_json::json!(STEP));
    json.insert("duration_s".into(), serde_json::json!(DURATION));
    json.insert(
        "runs".into(),
        runs.iter()
            .map(|r| {
                serde_json::json!({
                    "integrator": r.name,
                    "delivered_j": r.delivered,
                    "dissipated_j": r.dissipated,
                    "stored_j": r.final_storage,
                    "residual_j": r.residual,
                })
            })
            .collect(),
    );
    crate::report::summary::write_json(&dir.join("summary.json"), &json)
        .map_err(CliError::WriteFailed)?;
    crate::say!("\nwrote {}/timeseries.csv and summary.json", dir.display());
    crate::say!("energy balance residual: {:e} J", runs[0].residual);
    Ok(())
}
