//! Sign errors in a hand-written damper: each is caught with a counterexample; the correct
//! damper passes the same audits.

mod common;

use common::{HandDamper, environment, environment_cases};
use phorce_verify::Verdict;
use phorce_verify::instantaneous::{InstantaneousAudit, ViolationKind};
use proptest::prelude::*;

fn velocities() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (Just(Vec::new()), prop::collection::vec(-3.0..3.0f64, 1))
}

#[test]
fn output_sign_error_creates_energy() {
    // y = −c v instead of c v: the "damper" pushes along the velocity.
    let bad = HandDamper::new(-0.8, 0.8);
    let r = InstantaneousAudit::new(&bad)
        .with_name("damper")
        .run(velocities())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let c = r.counterexample.unwrap();
    assert_eq!(c.kind, ViolationKind::SupplyRate);
    assert_eq!(c.hdot, 0.0);
    assert!((c.supplied + 0.8 * c.u[0] * c.u[0]).abs() < 1e-15);
    // Inside a diagram, the whole environment is caught too.
    let env = environment(1.0, 50.0, bad);
    let r = InstantaneousAudit::new(&env)
        .run(environment_cases())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
}

#[test]
fn declared_dissipation_sign_error_is_caught_by_the_balance() {
    // The output is right but the declared dissipation has the wrong sign: Ḣ ≤ yᵀu holds, so
    // only the balance check Ḣ = yᵀu − d, d ≥ 0 can see it.
    let bad = HandDamper::new(0.8, -0.8);
    let plain = InstantaneousAudit::new(&bad).run(velocities()).unwrap();
    assert_eq!(plain.verdict, Verdict::Pass, "{plain}");
    let r = InstantaneousAudit::new(&bad)
        .with_balance(true)
        .run(velocities())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let c = r.counterexample.unwrap();
    assert_eq!(c.kind, ViolationKind::NegativeDissipation);
    assert!(c.dissipation < 0.0 && c.u[0] != 0.0);
}

#[test]
fn the_correct_damper_passes_both() {
    let good = HandDamper::correct(0.8);
    let r = InstantaneousAudit::new(&good)
        .with_balance(true)
        .run(velocities())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Pass, "{r}");
    assert_eq!(r.cases, 256);
    let env = environment(1.0, 50.0, good);
    let r = InstantaneousAudit::new(&env)
        .with_balance(true)
        .run(environment_cases())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Pass, "{r}");
}
