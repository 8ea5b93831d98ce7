//! The instantaneous audit on core blocks: exact and finite-difference `Ḣ` agree, audits are
//! reproducible, composites and sampled blocks pass, bad inputs are errors.

mod common;

use common::{HandDamper, environment, environment_cases};
use phorce_core::block::Block;
use phorce_core::port::{Causality, PortSpec, Scalar};
use phorce_core::primitives::{Mass, Spring};
use phorce_core::sampled::{DiscreteBlock, Sampled};
use phorce_verify::instantaneous::InstantaneousAudit;
use phorce_verify::{Tolerance, Verdict, VerifyError};
use proptest::prelude::*;

#[test]
fn exact_and_finite_difference_rates_agree() {
    let k = Spring::<phorce_core::port::Cartesian>::new(300.0);
    let exact = InstantaneousAudit::for_port_hamiltonian(&k);
    let fd = InstantaneousAudit::new(&k);
    let (x, u) = (
        [0.1, -0.2, 0.05, 0.3, 0.0, -0.1],
        [1.0, 2.0, -3.0, 0.5, 0.1, -0.7],
    );
    let a = exact.evaluate(&x, &u).unwrap();
    let b = fd.evaluate(&x, &u).unwrap();
    assert_eq!(a.hdot_error, 0.0);
    assert!((a.hdot - b.hdot).abs() <= b.hdot_error, "{a:?} vs {b:?}");
    // A spring stores all it receives: Ḣ = yᵀu exactly.
    assert!((a.hdot - a.supplied).abs() < 1e-12 * a.supplied.abs());
}

#[test]
fn audits_are_reproducible_and_count_their_cases() {
    let env = environment(1.5, 200.0, HandDamper::correct(-2.0));
    let run = |seed| {
        InstantaneousAudit::new(&env)
            .with_seed(seed)
            .run(environment_cases())
            .unwrap()
    };
    assert_eq!(run(3), run(3));
    let good = environment(1.5, 200.0, HandDamper::correct(2.0));
    let r = InstantaneousAudit::new(&good)
        .with_cases(100)
        .with_balance(true)
        .run(environment_cases())
        .unwrap();
    assert_eq!((r.verdict, r.cases), (Verdict::Pass, 100));
    // Dissipation 2v² ≥ 0 makes the margin non-negative; it is 0 when the mass is at rest.
    assert!(r.min_margin >= -1e-9, "{r}");
    // The residual is the finite difference's round-off: storages up to ½·200·10² = 1e4 J
    // (ε H ≈ 2e-12 J) differenced with steps of ε^{1/5}·max(|xᵢ|, 1)/|ẋᵢ| ≈ 7.4e-4/2000 s
    // (per component, see phorce_verify::rate) give 1.65 ε H/h ≈ 1e-5 W.
    assert!(r.max_balance_residual < 2e-5, "{r}");
}

#[test]
fn wrong_sizes_are_errors_not_verdicts() {
    let m = Mass::scalar(1.0);
    let bad = (
        prop::collection::vec(-1.0..1.0f64, 2),
        prop::collection::vec(-1.0..1.0f64, 1),
    );
    let e = InstantaneousAudit::new(&m).run(bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "wrong size for the state x: expected 1, got 2"
    );
    assert!(matches!(
        InstantaneousAudit::new(&m).evaluate(&[1.0], &[]),
        Err(VerifyError::WrongSize {
            expected: 1,
            found: 0,
            ..
        })
    ));
    let tol = InstantaneousAudit::new(&m).with_tolerance(Tolerance::new(-1.0, 0.0));
    assert!(matches!(
        tol.run((
            prop::collection::vec(-1.0..1.0f64, 1),
            prop::collection::vec(-1.0..1.0f64, 1)
        )),
        Err(VerifyError::InvalidParameter { .. })
    ));
}

/// A sampled law that books the exchanged energy into its storage and returns a damping
/// force `−b u` held over the period; `leak` adds energy at every update (broken for > 0).
struct Accumulator {
    b: f64,
    leak: f64,
    ports: Vec<PortSpec>,
}

impl DiscreteBlock for Accumulator {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        x[0]
    }
    fn update(&self, _t: f64, x: &mut [f64], u: &[f64], exchanged: f64, y: &mut [f64]) {
        x[0] += exchanged + self.leak;
        y[0] = self.b * u[0];
    }
}

fn accumulator(leak: f64) -> Sampled<Accumulator> {
    let law = Accumulator {
        b: 0.5,
        leak,
        ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
    };
    Sampled::try_new(law, 1e-2).unwrap()
}

#[test]
fn a_sampled_block_passes_between_samples() {
    // Between samples the hold stores exactly what enters: Ḣ = yᵀu, d = 0.
    let s = accumulator(0.0);
    assert_eq!(s.state_dim(), 3);
    let r = InstantaneousAudit::new(&s)
        .with_balance(true)
        .run((
            prop::collection::vec(-2.0..2.0f64, 3),
            prop::collection::vec(-2.0..2.0f64, 1),
        ))
        .unwrap();
    assert!(r.verdict.is_pass(), "{r}");
}

#[test]
fn a_cartesian_environment_from_the_strategy_passes() {
    use phorce_verify::strategies::EnvironmentParams;
    let p = EnvironmentParams {
        mass: 3.0,
        stiffness: 2e4,
        damping: 40.0,
    };
    let env = p.build::<phorce_core::port::Cartesian>(6).unwrap();
    assert_eq!(env.state_dim(), 12);
    let r = InstantaneousAudit::new(&env)
        .with_cases(64)
        .with_balance(true)
        .run((
            prop::collection::vec(-1.0..1.0f64, 12),
            prop::collection::vec(-100.0..100.0f64, 6),
        ))
        .unwrap();
    assert!(r.verdict.is_pass(), "{r}");
    // A negative damping is refused when the environment is built (it is not a passive
    // environment at all); broken environments need a custom block (see broken_environment.rs).
    let bad = EnvironmentParams { damping: -1.0, ..p };
    assert!(bad.build::<phorce_core::port::Scalar>(1).is_err());
}

/// A rough throughput figure (run in release: `cargo test -p phorce-verify --release --test
/// instantaneous -- --ignored --nocapture throughput`); the criterion bench on the 7-DOF
/// flexible-joint closed loop belongs to the issue that adds that controller.
#[test]
#[ignore = "timing; run in release by hand"]
fn throughput_on_a_cartesian_environment() {
    use phorce_verify::strategies::EnvironmentParams;
    let env = EnvironmentParams {
        mass: 3.0,
        stiffness: 2e4,
        damping: 40.0,
    }
    .build::<phorce_core::port::Cartesian>(6)
    .unwrap();
    let cases = (
        prop::collection::vec(-1.0..1.0f64, 12),
        prop::collection::vec(-100.0..100.0f64, 6),
    );
    for (label, balance) in [("inequality", false), ("with balance", true)] {
        let n = 20_000;
        let t0 = std::time::Instant::now();
        let r = InstantaneousAudit::new(&env)
            .with_cases(n)
            .with_balance(balance)
            .run(cases.clone())
            .unwrap();
        let dt = t0.elapsed().as_secs_f64();
        assert!(r.verdict.is_pass());
        println!(
            "{label}: {n} cases in {dt:.3} s = {:.0} cases/s (12 states, 6 inputs, finite-difference Ḣ)",
            n as f64 / dt
        );
    }
}
