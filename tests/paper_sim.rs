//! A shortened `paper-sim-a` (Fig. 7(a)): the force is regulated and the energy books close.

use phorce::runner::{RunSpec, run};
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
    assert!(
        tank.net_drain_by_force_part_j > 4.0,
        "{}",
        tank.net_drain_by_force_part_j
    );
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

/// Table II's free-motion/unified run is not passive, and its summary says why (issue 16):
/// the controller side's residual, from the runner's recording, equals what the tank's ledger
/// booked as unpaid sampling, and the explanation names that figure. With `K_d = 0` the same
/// run pays all sampling and is passive: the held derivative term is the cause.
#[test]
fn table_ii_free_motion_unified_is_not_passive_and_the_summary_says_why() {
    let text = include_str!("../scenarios/table-ii.toml");
    let s = ScenarioFile::from_toml_str(text, "table-ii.toml").unwrap();
    let run_of = |s: &ScenarioFile| {
        let spec = phorce::runner::suite::specs(s)
            .into_iter()
            .find(|r| r.name == "table-ii/free-motion/unified")
            .unwrap();
        run(&spec, &mut |_| {}).unwrap().metrics
    };
    let m = run_of(&s);
    let b = &m.books;
    let unpaid = m.tank.as_ref().unwrap().unpaid_sampling_j;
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
    let mut no_kd = s.clone();
    no_kd.controller.force.kd = 0.0;
    let m = run_of(&no_kd);
    assert!(m.books.controller_passive, "{:?}", m.books);
    assert_eq!(m.tank.as_ref().unwrap().unpaid_sampling_j, 0.0);
    assert!(m.books.sampling_explained.is_none());
}
