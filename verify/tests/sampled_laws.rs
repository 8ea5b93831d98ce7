//! Sampled linear laws: the discrete positive-real test agrees with closed forms, and with the
//! Colgate–Schenkel condition on both sides of its boundary.

use faer::mat;
use phorce_verify::Verdict;
use phorce_verify::lti::{
    LinearSystem, PositiveRealOptions, colgate_schenkel, discrete_positive_real,
    sampled_spring_damper,
};

#[test]
fn a_first_order_fir_is_positive_real_iff_its_tap_is_at_most_one() {
    // G(z) = 1 + a/z: Re G(e^{jθ}) = 1 + a cos θ, minimum 1 − |a| (at θ = π for a > 0).
    for &a in &[-1.5, -0.9, -0.3, 0.0, 0.5, 0.95, 1.2, 3.0] {
        let g = LinearSystem::new(mat![[0.0]], mat![[1.0]], mat![[a]], mat![[1.0]]).unwrap();
        let r = discrete_positive_real(&g, &PositiveRealOptions::default()).unwrap();
        let want = 1.0 - f64::abs(a);
        // The index comes from a shifted line and a level-set iteration to tolerance 1e-6
        // relative to |G| ~ 1 + |a|.
        assert!(
            (r.index - want).abs() < 1e-5 * (1.0 + a.abs()),
            "a = {a}: {r}"
        );
        let expected = if want > 0.0 {
            Verdict::Pass
        } else {
            Verdict::Violation
        };
        assert_eq!(r.verdict, expected, "a = {a}: {r}");
        if a.abs() > 1e-3 {
            let theta = if a > 0.0 { core::f64::consts::PI } else { 0.0 };
            assert!((r.worst_frequency - theta).abs() < 1e-2, "a = {a}: {r}");
        }
    }
}

#[test]
fn an_unstable_discrete_pole_is_reported_outside_the_circle() {
    // x⁺ = 1.2 x: the pole z = 1.2.
    let g = LinearSystem::new(mat![[1.2]], mat![[1.0]], mat![[1.0]], mat![[5.0]]).unwrap();
    let r = discrete_positive_real(&g, &PositiveRealOptions::default()).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    match r.violation {
        Some(phorce_verify::lti::LtiViolation::UnstableMode { re, im }) => {
            assert!((re - 1.2).abs() < 1e-9 && im.abs() < 1e-9, "{r}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_discrete_test_agrees_with_colgate_schenkel() {
    // Stiffnesses and periods of haptic walls and of sampled impedances (1–10 kHz), virtual
    // dampings of both signs, physical dampings on either side of KT/2 + |B| by 5 %.
    let mut checked = 0;
    for &k in &[100.0, 2.0e3, 3.0e4] {
        for &t in &[1e-4, 1e-3] {
            for &bv in &[0.0, 0.5, -0.3] {
                let bound = 0.5 * k * t + f64::abs(bv);
                for &factor in &[0.5, 0.95, 1.05, 3.0] {
                    let b = factor * bound;
                    let cs = colgate_schenkel(k, bv, b, t).unwrap();
                    let sys = sampled_spring_damper(k, bv, b, t).unwrap();
                    let pr = discrete_positive_real(&sys, &PositiveRealOptions::default()).unwrap();
                    assert_eq!(
                        cs.verdict, pr.verdict,
                        "K {k} T {t} B {bv} b {b}: {cs} / {pr}"
                    );
                    // The index is Colgate's margin b − KT/2 − |B| (Re G = b − KT/2 + B cos θ).
                    // For B > 0 the minimum is at θ = π, found to the test's tolerance; for
                    // B < 0 it is approached at θ → 0, on the integrator's pole z = 1, where
                    // the shifted line Re s = σ (σ = 1e-4, ω = tan θ/2) lifts Re G by the
                    // pole's share (KT/2)σ/ω² while the damper's B(1 − ω²)/(1 + ω²) ≈
                    // B(1 − 2ω²) rises: the line's minimum lies above the circle's by
                    // min_ω [(KT/2)σ/ω² + 2|B|ω²] = 2√(KTσ|B|), allowed here with 50 % to spare.
                    let lift = 2.0 * (k * t * 1e-4 * bv.abs()).sqrt();
                    let slack = 1e-4 * bound + if bv < 0.0 { 1.5 * lift } else { 0.0 };
                    assert!(
                        pr.index >= cs.margin - 1e-4 * bound && pr.index - cs.margin <= slack,
                        "K {k} T {t} B {bv} b {b}: {cs} / {pr}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert_eq!(checked, 72);
}
