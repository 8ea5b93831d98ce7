//! The soak (issue #8): ten minutes of simulated polishing, 600,000 control ticks.
//!
//! Ignored by default (3 minutes in release, more in the test profile); run it with
//! `cargo test --release --test soak -- --ignored --nocapture`, or the scenario alone with
//! `phorce run scenarios/faults/soak.toml`. docs/safety.md has the measured figures.

use std::path::PathBuf;

use phorce::runner::{RunSpec, run};
use phorce::scenario::ScenarioFile;
use phorce_core::testing::{CountingAllocator, allocations};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

fn soak() -> ScenarioFile {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/faults/soak.toml");
    ScenarioFile::load(&p).unwrap()
}

#[test]
#[ignore = "10 simulated minutes: run with --ignored (docs/safety.md)"]
fn ten_minutes_of_polishing_keep_the_books_and_the_memory_flat() {
    let full = soak();
    assert_eq!(
        (full.duration() * full.controller.rate_hz).round() as u64,
        600_000
    );
    // The same scenario cut to one minute: what allocates per tick would show up 540,000
    // times in the difference; collecting the results grows a few vectors by doubling
    // (logarithmically in the length), nothing else may.
    let mut short = full.clone();
    short.phases.last_mut().unwrap().duration = 54.0;
    let mut out_short = None;
    let n_short = allocations(|| out_short = Some(run(&RunSpec::main(&short), &mut |_| {})));
    let mut out_full = None;
    let n_full = allocations(|| out_full = Some(run(&RunSpec::main(&full), &mut |_| {})));
    let out = out_full.unwrap().unwrap();
    let c = out.recording.layout().clone();
    let _ = out_short.unwrap().unwrap();
    let m = &out.metrics;
    println!("allocations: 60 s run {n_short}, 600 s run {n_full}");
    assert!(
        n_full.saturating_sub(n_short) <= 64,
        "allocations grow with the run: {n_short} for 60 s, {n_full} for 600 s"
    );

    assert_eq!(m.diverged_at_s, None);
    assert!((m.duration_s - 600.0).abs() < 1e-9);
    let b = &m.books;
    println!(
        "plant residual {:.3e} J of {:.3e} J; controller residual {:.3e} J (sampling created {:.3e} J, the tank paid {:.3e} J)",
        b.plant_residual_j,
        b.plant_scale_j,
        b.controller_residual_j,
        b.sampling_created_j,
        b.sampling_paid_j
    );
    // The plant's books close to RK4's accuracy over 12 million steps.
    assert!(b.plant_residual_j.abs() <= 1e-8 * b.plant_scale_j);
    assert!(b.controller_passive);
    let t = m.tank.as_ref().unwrap();
    println!(
        "tank: final {:.6} J, in {:.6} J, out {:.6} J, ledger residual {:.3e} J",
        t.final_j, t.from_dissipation_j, t.to_force_part_j, t.ledger_residual_j
    );
    // The tank's bookkeeping does not drift: after 600,000 updates the ledger still balances
    // to round-off of the energies it adds (a few ulps of ~10 J per tick).
    let turnover = t.from_dissipation_j + t.to_force_part_j + t.returned_by_force_part_j;
    assert!(
        t.ledger_residual_j.abs() <= 1e-12 * turnover.max(1.0) * 600_000f64.sqrt(),
        "{}",
        t.ledger_residual_j
    );
    assert!(t.min_j >= 1e-3 - 1e-12);
    // Polishing keeps working to the end: the force error of the last minute is no worse
    // than that of the first minute of circles (measured: 0.44 N against 1.45 N; the arm's
    // null space drifts meanwhile, see docs/safety.md, so the configuration is another).
    let rms = |from: f64, to: f64| {
        let e: Vec<f64> = out
            .recording
            .rows()
            .filter(|r| r[c.t] >= from && r[c.t] < to)
            .map(|r| r[c.f_err + 2])
            .collect();
        (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
    };
    let (first, last) = (rms(6.0, 66.0), rms(540.0, 600.0));
    println!("RMS force error: first minute of 4a {first:.4} N, last minute {last:.4} N");
    assert!(last <= first && last < 1.0, "{first} {last}");

    // The null-space posture block (`[controller.null_space]`, issue 14) holds the elbow. The
    // mean posture over the first and the last minute of circles (the circles move the joints
    // alike in both minutes) differ by Δq; its null-space part `(I − J⁺J)Δq`, with `J = J(q̄)`
    // of the first minute's mean posture and `J⁺ = Jᵀ(JJᵀ)⁻¹`, is the drift through the null
    // space; `JΔq` is the task's own drift. Without the block `q3` drifted by 1.33 rad.
    let mean_q = |from: f64, to: f64| {
        let rows: Vec<_> = out
            .recording
            .rows()
            .filter(|r| r[c.t] >= from && r[c.t] < to)
            .collect();
        let mut q = nalgebra::SVector::<f64, 7>::zeros();
        for r in &rows {
            for i in 0..7 {
                q[i] += r[c.q + i];
            }
        }
        q / rows.len() as f64
    };
    let (q_a, q_b) = (mean_q(6.0, 66.0), mean_q(540.0, 600.0));
    let (rigid, _) = phorce::runner::setup::lwr3().unwrap();
    let frame = rigid.frame_id(&full.robot.frame).unwrap();
    let mut data = phorce_dynamics::RobotData::new(&rigid);
    let j = *phorce_dynamics::algorithms::frame_jacobian(
        &rigid,
        &mut data,
        &q_a,
        frame,
        phorce_dynamics::algorithms::ReferenceFrame::WorldAligned,
    )
    .unwrap();
    let jjt_inv = (j * j.transpose()).try_inverse().unwrap();
    let dq = q_b - q_a;
    let null = dq - j.transpose() * (jjt_inv * (j * dq));
    println!(
        "mean posture change, last minute - first minute of 4a [rad]: {:.4?}",
        dq.as_slice()
    );
    println!(
        "  its null-space part (I - J+J) dq [rad]: {:.4?}",
        null.as_slice()
    );
    println!("  its task part J dq [m, rad]: {:.4?}", (j * dq).as_slice());
    assert!(null.amax() < 0.05, "{null:?}");
    // Cartesian tracking: the tangential distance to the set-point over the last minute, for
    // the record (docs/safety.md; no run without the block measured it the same way).
    let track: Vec<f64> = out
        .recording
        .rows()
        .filter(|r| r[c.t] >= 540.0)
        .map(|r| (r[c.x] - r[c.setpoint]).hypot(r[c.x + 1] - r[c.setpoint + 1]))
        .collect();
    let worst = track.iter().copied().fold(0.0, f64::max);
    println!("tangential distance to the set-point, last minute: max {worst:.4} m");
}
