//! A shortened `paper-sim-a` (Fig. 7(a)): the force is regulated and the energy books close.

use std::sync::Arc;

use nalgebra::Const;
use phorce::control::UnifiedController;
use phorce::control::blocks::{DerivativeSwitch, PassivitySwitch};
use phorce::runner::{RunError, RunSpec, run, run_with};
use phorce::scenario::ScenarioFile;

#[test]
fn shortened_paper_sim_a_regulates_and_closes_the_passivity_ledger() {
    let text = include_str!("../scenarios/paper-sim-a.toml");
    let mut s = ScenarioFile::from_toml_str(text, "paper-sim-a.toml").unwrap();
    // 2.2 s instead of 4 s (the test must be fast in debug, ~45 s): the error enters the
    // 2 % band (0.1 N) at about 1.8 s (Fig. 7(a)); check it over the last 0.25 s.
    s.phases[0].duration = 2.2;
    let out = run(&RunSpec::main(&s), &mut |_| {}).unwrap();
    let m = &out.metrics;
    assert_eq!(m.diverged_at_s, None);
    let band = 0.02 * 5.0;
    let c = out.recording.layout();
    let worst = out
        .recording
        .rows()
        .filter(|r| r[c.t] >= 1.95)
        .map(|r| r[c.f_err + 2].abs())
        .fold(0.0, f64::max);
    assert!(
        worst < band,
        "max |f_z - f_d,z| over [1.95, 2.2] s = {worst} N"
    );
    assert!(
        m.final_force_error_n.abs() < 0.05,
        "{}",
        m.final_force_error_n
    );
    // Before regulation the error was large (the run does regulate, it does not start there).
    assert!(m.phases[0].rms_force_error_n > 1.0);
    // p0 is the paper's start position.
    let p0 = m.p0_m;
    assert!((p0[0] + 0.39).abs() < 1e-9 && p0[1].abs() < 1e-9 && (p0[2] - 0.71).abs() < 1e-9);

    // The tank: filled by the movement, drained by the force part, its ledger closes.
    let tank = m.tank.as_ref().unwrap();
    assert!(
        tank.from_dissipation_j > 10.0,
        "{}",
        tank.from_dissipation_j
    );
    // The proportional and integral parts drain it (8.84 J over the full 4 s); the
    // derivative term, through the tank under zero-order hold, returns what it absorbs
    // (−8.12 J over 4 s).
    let pi = tank.drain_without_derivative_j.unwrap();
    let d = tank.derivative_work_j.unwrap();
    assert!(pi > 4.0, "{pi}");
    assert!(d < -1.0, "{d}");
    assert!(
        tank.ledger_residual_j.abs() < 1e-9,
        "{}",
        tank.ledger_residual_j
    );
    assert!(tank.min_j >= s.tank.lower_limit - 1e-12);

    // The passivity ledger of the controller side: Δ(S_I + T) + W_c − W_s ≤ round-off, with
    // no allowance: the tank pays what sampling creates.
    let b = &m.books;
    assert!(b.controller_passive, "{b:?}");
    assert!(
        b.controller_residual_j <= 1e-6 * (b.controller_port_work_j.abs() + 1.0),
        "{b:?}"
    );
    // The plant's books close to the integrator's accuracy.
    assert!(b.plant_residual_j.abs() < 1e-6 * b.plant_scale_j, "{b:?}");
}

/// Eq. (16)'s switch evaluated at the tick and held: the sampled law this crate shipped before
/// issue 16's decision (`sampled_gamma` = eq. (16)'s `γ` at `t_k`), which routes the derivative
/// term around the tank whenever its power at the tick is dissipative.
#[derive(Debug)]
struct Eq16AtTheTick;

impl DerivativeSwitch for Eq16AtTheTick {
    fn name(&self) -> &'static str {
        "eq16-at-the-tick"
    }
    fn gamma(&self, derivative_power: f64) -> f64 {
        PassivitySwitch.gamma(derivative_power)
    }
    fn sampled_gamma(&self, derivative_power: f64) -> f64 {
        PassivitySwitch.gamma(derivative_power)
    }
}

/// Table II's free-motion/unified run (issue 16). With the shipped law (the derivative through
/// the tank in the sampled tick) the tank pays all that sampling creates and the controller
/// side is passive. With eq. (16) held from the tick, the same run is not passive, and its
/// summary says why: the controller side's residual, from the runner's recording, equals what
/// the tank's ledger booked as unpaid sampling, and the explanation names that figure.
#[test]
fn table_ii_free_motion_unified_pays_for_sampling_and_eq16_held_from_the_tick_does_not() {
    let text = include_str!("../scenarios/table-ii.toml");
    let s = ScenarioFile::from_toml_str(text, "table-ii.toml").unwrap();
    let spec = phorce::runner::suite::specs(&s)
        .into_iter()
        .find(|r| r.name == "table-ii/free-motion/unified")
        .unwrap();
    let m = run(&spec, &mut |_| {}).unwrap().metrics;
    assert!(m.books.controller_passive, "{:?}", m.books);
    assert_eq!(m.tank.as_ref().unwrap().unpaid_sampling_j, 0.0);
    assert!(m.books.sampling_explained.is_none());

    let held = run_with::<Const<7>, _, _>(
        &spec,
        |setup| {
            UnifiedController::try_new(setup.robot.clone(), setup.frame, *setup.params)
                .and_then(|c| c.with_derivative_switch(Arc::new(Eq16AtTheTick)))
                .map_err(|e| RunError::Controller(e.to_string()))
        },
        &mut |_| {},
    )
    .unwrap()
    .metrics;
    let b = &held.books;
    let unpaid = held.tank.as_ref().unwrap().unpaid_sampling_j;
    assert!(!b.controller_passive, "{b:?}");
    // Measured 1.0975 J on one tick (docs/reproduction.md, Table II).
    assert!(unpaid > 1.0, "{unpaid}");
    // Two sums: the recording's Δ(S_I + T) + W_c − W_s against the ledger's unpaid charge;
    // everything else the tank books is balanced, so they agree to round-off (sums of 4000
    // per-interval terms of at most a few J: ~1e-12 J; 1e-9 J per joule leaves room).
    assert!(
        (b.controller_residual_j - unpaid).abs() <= 1e-9 * (1.0 + unpaid),
        "residual {} J, unpaid {unpaid} J",
        b.controller_residual_j
    );
    let why = b.sampling_explained.as_deref().unwrap();
    assert!(
        why.contains(&format!("could not pay {unpaid:.4e} J")) && why.contains("not passive"),
        "{why}"
    );
}
