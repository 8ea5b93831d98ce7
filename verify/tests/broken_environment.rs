//! A deliberately broken environment — negative damping — is caught by the instantaneous, the
//! trajectory and the LTI audits; the passive one passes the same audits.

mod common;

use common::{HandDamper, environment, environment_cases};
use phorce_core::integrators::ImplicitMidpoint;
use phorce_core::port::Scalar;
use phorce_core::simulation::Simulation;
use phorce_verify::Verdict;
use phorce_verify::instantaneous::{InstantaneousAudit, ViolationKind};
use phorce_verify::lti::{PositiveRealOptions, linearise, positive_real};
use phorce_verify::recorder::Recorder;
use phorce_verify::strategies::{EnvironmentRanges, passive_environment};
use phorce_verify::trajectory::DEFAULT_TOLERANCE;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

#[test]
fn negative_damping_fails_the_instantaneous_audit_with_a_counterexample() {
    // −2 N·s/m: the "damper" pushes along the motion, and says so honestly (d = −2v² < 0).
    let env = environment(1.5, 200.0, HandDamper::correct(-2.0));
    let r = InstantaneousAudit::new(&env)
        .with_name("negative-damping environment")
        .with_seed(11)
        .run(environment_cases())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let c = r.counterexample.as_ref().unwrap();
    assert_eq!(c.kind, ViolationKind::SupplyRate);
    // Ḣ − yᵀu = −d = 2 v² with v = p/m: the counterexample is exactly that much off.
    let v = c.x[0] / 1.5;
    assert!(
        (c.hdot - c.supplied - 2.0 * v * v).abs() < 1e-9 * (1.0 + c.hdot.abs()),
        "{r}"
    );
    // Shrinking leaves a moving mass (v ≠ 0) and otherwise simple values.
    assert!(c.x[0] != 0.0);
    let text = r.to_string();
    assert!(
        text.contains("VIOLATION") && text.contains("mass.x[0]") && text.contains("Ḣ"),
        "{text}"
    );
}

#[test]
fn random_passive_environments_pass_the_same_audit() {
    let params = passive_environment(EnvironmentRanges::default()).unwrap();
    let mut runner = TestRunner::new(Config {
        cases: 12,
        rng_seed: RngSeed::Fixed(5),
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&params, |p| {
            let env = p.build::<Scalar>(1).unwrap();
            let r = InstantaneousAudit::new(&env)
                .with_cases(64)
                .with_balance(true)
                .run(environment_cases())
                .unwrap();
            prop_assert!(r.verdict.is_pass(), "{:?}: {}", p, r);
            Ok(())
        })
        .unwrap();
}

fn run_free(damping: f64) -> Recorder<phorce_core::diagram::Diagram, ImplicitMidpoint> {
    let env = environment(1.0, 100.0, HandDamper::correct(damping));
    let sim = Simulation::new(env, ImplicitMidpoint::default(), 1e-3, &[0.5, 0.01]).unwrap();
    let mut rec = Recorder::new(sim, 2001);
    rec.run_for(2.0).unwrap();
    rec
}

#[test]
fn negative_damping_fails_the_trajectory_audit() {
    // No input: the storage must not grow. With negative damping it does.
    let rec = run_free(-0.5);
    let r = rec
        .audit_group(
            "environment",
            &["mass", "spring", "damper", "contact"],
            DEFAULT_TOLERANCE,
        )
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let w = r.worst.unwrap();
    assert!(w.t > 0.0 && w.amount > 0.0, "{r}");
    // The damper row itself: it stores nothing and takes in negative energy (it delivers
    // energy), so ΔH = 0 > E_s: a violation, found on the culprit's own row.
    let d =
        phorce_verify::trajectory::audit_series(&rec.series("damper").unwrap(), DEFAULT_TOLERANCE)
            .unwrap();
    assert_eq!(d.verdict, Verdict::Violation, "{d}");
    // The mass and the spring are fine on their own: the audit points at the culprit.
    for ok in ["mass", "spring"] {
        let s =
            phorce_verify::trajectory::audit_series(&rec.series(ok).unwrap(), DEFAULT_TOLERANCE)
                .unwrap();
        assert!(s.verdict.is_pass(), "{s}");
    }

    let rec = run_free(0.5);
    assert!(
        rec.all_pass(
            &[("environment", &["mass", "spring", "damper", "contact"])],
            DEFAULT_TOLERANCE
        )
        .unwrap()
    );
}

#[test]
fn negative_damping_fails_the_lti_audit() {
    let opts = PositiveRealOptions::default();
    let bad = environment(1.0, 100.0, HandDamper::correct(-0.5));
    let lin = linearise(&bad, &[0.0, 0.0], &[0.0], 0.0).unwrap();
    let r = positive_real(&lin.system, &opts).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let good = environment(1.0, 100.0, HandDamper::correct(0.5));
    let lin = linearise(&good, &[0.0, 0.0], &[0.0], 0.0).unwrap();
    let r = positive_real(&lin.system, &opts).unwrap();
    assert_eq!(r.verdict, Verdict::Pass, "{r}");
}

#[test]
fn a_barely_negative_damping_is_still_caught() {
    // −1e-5 N·s/m next to a 200 N/m spring: the energy created, 1e-5 v², is ~10⁻⁷ of the
    // power flowing through the spring, far above the audit's 1e-9 relative tolerance.
    let env = environment(1.5, 200.0, HandDamper::correct(-1e-5));
    let r = InstantaneousAudit::new(&env)
        .run(environment_cases())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let c = r.counterexample.unwrap();
    assert!(-c.margin > c.tolerance, "{c:?}");
}
