//! The LTI positive-real test against the independent reference of `tools/lti_reference.py`
//! (numpy/scipy dense frequency sweep; python-control's KYP LMI as a second opinion).

use phorce_verify::Verdict;
use phorce_verify::lti::{LinearSystem, PositiveRealOptions, positive_real};
use serde_json::Value;

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

#[test]
fn verdicts_and_indices_match_the_reference() {
    let text = include_str!("fixtures/lti_reference.json");
    let doc: Value = serde_json::from_str(text).unwrap();
    let systems = doc["systems"].as_array().unwrap();
    assert!(systems.len() >= 5);
    for s in systems {
        let name = s["name"].as_str().unwrap();
        let sys = LinearSystem::from_rows(
            &rows(&s["A"]),
            &rows(&s["B"]),
            &rows(&s["C"]),
            &rows(&s["D"]),
        )
        .unwrap();
        let r = positive_real(&sys, &PositiveRealOptions::default()).unwrap();
        println!("{name}: {r}");
        let pr = s["positive_real"].as_bool().unwrap();
        let expected = if pr {
            Verdict::Pass
        } else {
            Verdict::Violation
        };
        assert_eq!(r.verdict, expected, "{name}: {r}");
        // The independent LMI agrees on every verdict.
        assert_eq!(
            s["lmi_ispassive"].as_bool(),
            Some(pr),
            "{name}: the fixture's two methods disagree"
        );
        // The index: the reference sweep is accurate to ~1e-12 at its minimiser; ours is an
        // upper bound within the tolerance of the level-set test (certified to `tol`).
        let nu = s["index"].as_f64().unwrap();
        assert!(
            (r.index - nu).abs() <= 1e-6 * nu.abs().max(1.0) + 2.0 * r.tolerance,
            "{name}: ν = {} vs reference {nu}: {r}",
            r.index
        );
        if !pr {
            // The minimum is flat (quadratic), so its location is known to ~√tol.
            let w = s["worst_frequency"].as_f64().unwrap();
            assert!(
                (r.worst_frequency - w).abs() <= 1e-2 * w,
                "{name}: ω {} vs {w}",
                r.worst_frequency
            );
        } else {
            assert!(r.certified_lower_bound.is_some(), "{name}: {r}");
        }
        let alpha = s["spectral_abscissa"].as_f64().unwrap();
        assert!(
            (r.spectral_abscissa - alpha).abs() <= 1e-9 * alpha.abs().max(1.0),
            "{name}"
        );
    }
}
