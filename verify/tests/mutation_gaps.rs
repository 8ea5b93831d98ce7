//! The audits' own arithmetic pinned to hand-worked values: the gaps `cargo mutants` found in
//! `instantaneous.rs`, `trajectory.rs` and `discrete.rs` (docs/mutation.md). Every expected
//! number below is worked out by hand in the comment beside it from the formulas in the
//! modules' docs, never taken from the audit under test; the values are chosen so that each
//! term of every sum is non-zero and distinct (a dropped or sign-flipped term changes the
//! result), and ties and boundaries are placed where the docs say which way they go.

use nalgebra::{DMatrixViewMut, DVectorViewMut};
use phorce_core::block::{Block, PortHamiltonian};
use phorce_core::ledger::LedgerRow;
use phorce_core::port::{Cartesian, Causality, PortSpec, Scalar};
use phorce_core::sampled::DiscreteBlock;
use phorce_verify::discrete::{DiscreteAudit, held_runs};
use phorce_verify::instantaneous::{InstantaneousAudit, ViolationKind, input_label};
use phorce_verify::trajectory::{
    DiscreteSample, EnergySample, EnergySeries, audit_discrete, audit_series, discrete_samples,
};
use phorce_verify::{Tolerance, Verdict, VerifyError};
use proptest::prelude::*;

/// `|a − b| ≤ 1e-12 (1 + |b|)`: the hand values below are sums of a few doubles of order 1–20,
/// exact to a few ulps; a mutant changes them by 0.01 or more.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

fn sample(t: f64, storage: f64, supplied: f64, dissipated: f64) -> EnergySample {
    EnergySample {
        t,
        storage,
        supplied,
        dissipated,
    }
}

// ---------------------------------------------------------------------------------------
// trajectory.rs
// ---------------------------------------------------------------------------------------

#[test]
fn a_series_with_non_zero_books_at_its_start_is_judged_sample_by_sample() {
    // tol = 0.1·(|H| + |H₀| + |ΔE_s| + |ΔE_d|) + 0.01; first sample H₀ = 2, E_s = 3, E_d = 5.
    //   t  H  E_s  E_d | ΔH  ΔE_s  ΔE_d  margin  scale  tol    -margin-tol
    //   1  4  3.5   6  |  2  0.5    1    -1.5    7.5   0.76   0.74  (violation)
    //   2  3  4    15  |  1  1     10     0     16     1.61  -1.61
    //   3  6  4.5  16  |  4  1.5   11    -2.5   20.5   2.06   0.44  (violation)
    //   4  2  5    16  |  0  2     11     2     15     1.51  -3.51
    let series = EnergySeries {
        name: "late".into(),
        samples: vec![
            sample(0.0, 2.0, 3.0, 5.0),
            sample(1.0, 4.0, 3.5, 6.0),
            sample(2.0, 3.0, 4.0, 15.0),
            sample(3.0, 6.0, 4.5, 16.0),
            sample(4.0, 2.0, 5.0, 16.0),
        ],
    };
    let r = audit_series(&series, Tolerance::new(0.1, 0.01)).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    assert_eq!((r.samples, r.violations), (5, 2), "{r}");
    let w = r.worst.unwrap();
    assert_eq!(w.t, 1.0, "{r}");
    assert!(close(w.amount, 0.74) && close(w.margin, -1.5), "{r}");
    assert_eq!(r.min_margin.0, 3.0, "{r}");
    assert!(close(r.min_margin.1, -2.5), "{r}");
    assert!(close(r.final_margin, 2.0), "{r}");
    let text = r.to_string();
    assert!(
        text.contains("trajectory audit of `late`")
            && text.contains("2 violating samples, worst at t = 1.000000 s"),
        "{text}"
    );
}

#[test]
fn ties_go_to_the_first_sample_and_the_tolerance_boundary_passes() {
    // tol = 0.5 J (relative 0). Margins 0, −0.5 (exactly −tol: passes, m ≥ −tol), −0.5 again:
    // the smallest margin is reported at its first time.
    let rows = [(0.0, 0.0, 0.0), (1.0, 0.5, 0.0), (2.0, 1.0, 0.5)];
    let r = audit_series(
        &EnergySeries::from_triples("edge", &rows),
        Tolerance::new(0.0, 0.5),
    )
    .unwrap();
    assert!(r.verdict.is_pass() && r.violations == 0, "{r}");
    assert_eq!(r.min_margin, (1.0, -0.5), "{r}");
    // Two equal violations of 1 J beyond a 0.5 J tolerance: the worst is the first.
    let rows = [(0.0, 0.0, 0.0), (1.0, 1.5, 0.0), (2.0, 2.5, 1.0)];
    let r = audit_series(
        &EnergySeries::from_triples("twice", &rows),
        Tolerance::new(0.0, 0.5),
    )
    .unwrap();
    assert_eq!(r.violations, 2, "{r}");
    assert_eq!(r.worst.unwrap().t, 1.0, "{r}");
    assert_eq!(r.worst.unwrap().amount, 1.0, "{r}");
}

#[test]
fn a_nan_in_the_books_is_a_violation_of_infinite_amount() {
    let rows = [(0.0, 1.0, 0.0), (1.0, f64::NAN, 0.0), (2.0, 1.0, 0.0)];
    let r = audit_series(
        &EnergySeries::from_triples("nan", &rows),
        Tolerance::new(0.0, 0.5),
    )
    .unwrap();
    assert_eq!((r.verdict, r.violations), (Verdict::Violation, 1), "{r}");
    let w = r.worst.unwrap();
    assert!(
        w.t == 1.0 && w.amount == f64::INFINITY && w.margin.is_nan(),
        "{r}"
    );
    assert!(r.min_margin.0 == 1.0 && r.min_margin.1.is_nan(), "{r}");
}

#[test]
fn a_group_sums_storage_supply_and_dissipation_of_every_member() {
    // Three members, so the sum runs over more than one further member.
    let a = EnergySeries {
        name: "a".into(),
        samples: vec![sample(0.0, 1.0, 2.0, 3.0), sample(1.0, 4.0, 5.0, 6.0)],
    };
    let b = EnergySeries {
        name: "b".into(),
        samples: vec![sample(0.0, 0.5, 0.25, 0.125), sample(1.0, 2.0, 3.0, 0.75)],
    };
    let c = EnergySeries {
        name: "c".into(),
        samples: vec![sample(0.0, 8.0, -1.0, 1.0), sample(1.0, 0.5, 7.0, 2.0)],
    };
    let g = EnergySeries::sum("abc", &[&a, &b, &c]).unwrap();
    assert_eq!(g.name, "abc");
    assert_eq!(
        g.samples,
        vec![sample(0.0, 9.5, 1.25, 4.125), sample(1.0, 6.5, 15.0, 8.75),]
    );
    // Mismatched lengths name both members.
    let short = EnergySeries {
        name: "short".into(),
        samples: vec![sample(0.0, 0.0, 0.0, 0.0)],
    };
    match EnergySeries::sum("g", &[&a, &short]) {
        Err(VerifyError::InvalidRecord { what, reason }) => {
            assert_eq!(what, "g");
            assert!(
                reason.contains("`a` has 2") && reason.contains("`short` has 1"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(EnergySeries::sum("none", &[]).is_err());
}

#[test]
fn a_sample_from_a_ledger_row_takes_the_row_s_books() {
    let row = LedgerRow {
        name: "tank".into(),
        port_names: vec!["a".into(), "b".into()],
        supplied: vec![1.5, -0.25],
        dissipated: 0.75,
        storage_initial: 3.0,
        storage: 4.0,
    };
    assert_eq!(
        EnergySample::from_row(2.5, &row),
        sample(2.5, 4.0, 1.25, 0.75)
    );
}

#[test]
fn the_discrete_balance_is_judged_per_interval_and_summed() {
    // tol = 0.1·(|S_k| + |S_{k+1}| + |E_k|) (absolute 0).
    //   k  t  S_k  E_k | S_{k+1}  margin = E_k − ΔS   scale  tol    −margin − tol
    //   0  0  1    0.5 |   2       −0.5               3.5    0.35   0.15 (violation)
    //   1  1  2    0.25|   1.5      0.75              3.75   0.375 −1.125
    //   2  2  1.5  1   |   3       −0.5               5.5    0.55  −0.05
    // (the last sample's E = 7 is not used). Σ E_k = 1.75, S_3 − S_0 = 2: final margin −0.25.
    let s = |t, storage, exchanged| DiscreteSample {
        t,
        storage,
        exchanged,
    };
    let samples = [
        s(0.0, 1.0, 0.5),
        s(1.0, 2.0, 0.25),
        s(2.0, 1.5, 1.0),
        s(3.0, 3.0, 7.0),
    ];
    let r = audit_discrete("tank", &samples, Tolerance::new(0.1, 0.0)).unwrap();
    assert_eq!((r.samples, r.violations), (3, 1), "{r}");
    let w = r.worst.unwrap();
    assert_eq!(w.t, 0.0);
    assert!(close(w.amount, 0.15) && close(w.margin, -0.5), "{r}");
    // Two intervals at −0.5: the first is the smallest.
    assert_eq!(r.min_margin, (0.0, -0.5), "{r}");
    assert!(close(r.final_margin, -0.25), "{r}");
    // Exactly two samples are enough; one is not.
    let r = audit_discrete("two", &samples[..2], Tolerance::new(0.1, 0.0)).unwrap();
    assert_eq!(r.samples, 1);
    match audit_discrete("one", &samples[..1], Tolerance::new(0.1, 0.0)) {
        Err(VerifyError::InvalidRecord { what, reason }) => {
            assert_eq!(what, "one");
            assert!(reason.contains("got 1"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn discrete_samples_take_every_stride_th_sample_and_the_supply_between() {
    // Supplies 10, 11, 13, 16, 20 at t = 0..4: stride 2 picks t = 0, 2, 4 with
    // E = 13 − 10 = 3, 20 − 13 = 7, and 0 for the last.
    let rows: Vec<(f64, f64, f64)> = [10.0, 11.0, 13.0, 16.0, 20.0]
        .iter()
        .enumerate()
        .map(|(k, &e)| (k as f64, 0.5 * k as f64, e))
        .collect();
    let series = EnergySeries::from_triples("s", &rows);
    let picked = discrete_samples(&series, 2).unwrap();
    let expect = [(0.0, 0.0, 3.0), (2.0, 1.0, 7.0), (4.0, 2.0, 0.0)];
    assert_eq!(picked.len(), 3);
    for (p, &(t, storage, exchanged)) in picked.iter().zip(&expect) {
        assert_eq!((p.t, p.storage, p.exchanged), (t, storage, exchanged));
    }
    // Stride 1 is every sample; stride 0 is refused.
    let all = discrete_samples(&series, 1).unwrap();
    assert_eq!(all.len(), 5);
    assert_eq!(all[3].exchanged, 4.0);
    assert!(matches!(
        discrete_samples(&series, 0),
        Err(VerifyError::InvalidParameter { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// discrete.rs
// ---------------------------------------------------------------------------------------

/// A scripted law for the discrete audit: storage `S = x₀`, the update adds the first input
/// component to it (energy from nowhere, or lost, as scripted) and holds `y = gain·u`; with
/// `clock` it instead sets `x₀ = −t` (a storage that records when it was updated).
struct Script {
    gain: f64,
    clock: bool,
    ports: Vec<PortSpec>,
}

impl Script {
    fn new(dim: usize, gain: f64) -> Self {
        Self {
            gain,
            clock: false,
            ports: match dim {
                0 => Vec::new(),
                d => vec![PortSpec::of::<Scalar>("v", d, Causality::FlowIn)],
            },
        }
    }
}

impl DiscreteBlock for Script {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        x[0]
    }
    fn update(&self, t: f64, x: &mut [f64], u: &[f64], _e: f64, y: &mut [f64]) {
        if self.clock {
            x[0] = -t;
        } else if let Some(u0) = u.first() {
            x[0] += u0;
        }
        for (y, u) in y.iter_mut().zip(u) {
            *y = self.gain * u;
        }
    }
}

#[test]
fn a_discrete_run_books_the_held_output_against_the_next_samples() {
    // Two-component port, y_k = 0.5·u_k held over [t_k, t_k + T), T = 0.5; the storage
    // x₀ += u_k[0]; tol = 0.1·(|S⁺| + |S| + |E|) + 0.125.
    // u = (0, 2), (3, 4), (−4, 1) from S = 1:
    //   update 0: E_{−1} = 0, S 1 → 1, margin 0, tol 0.1·2 + 0.125 = 0.325: passes;
    //   E_0 = T·y_0ᵀu_1 = 0.5·(0·3 + 1·4) = 2;
    //   update 1: S 1 → 4, margin 2 − 3 = −1, tol 0.1·(4 + 1 + 2) + 0.125 = 0.825: fails.
    let law = Script::new(2, 0.5);
    let audit = DiscreteAudit::new(&law)
        .with_period(0.5)
        .with_tolerance(Tolerance::new(0.1, 0.125));
    let u = [0.0, 2.0, 3.0, 4.0, -4.0, 1.0];
    let c = audit.evaluate(&[1.0], &u).unwrap();
    assert_eq!(c.update, 1, "{c:?}");
    assert_eq!(
        (c.exchanged, c.storage_before, c.storage_after),
        (2.0, 1.0, 4.0)
    );
    assert!(close(c.margin, -1.0) && close(c.tolerance, 0.825), "{c:?}");
    assert_eq!((c.x.as_slice(), c.u.as_slice()), (&[1.0][..], &u[..]));
    // u = (1, 2), (3, 4), (−4, 1) from S = 2, tol = 0.1·(…) + 1:
    //   update 0: S 2 → 3, margin −1, tol 0.1·5 + 1 = 1.5 (margin + tol = 0.5);
    //   E_0 = 0.5·(0.5·3 + 1·4) = 2.75; update 1: S 3 → 6, margin −0.25,
    //   tol 0.1·(6 + 3 + 2.75) + 1 = 2.175 (1.925);
    //   E_1 = 0.5·(1.5·(−4) + 2·1) = −2; update 2: S 6 → 2, margin 2, tol 2.0 (4).
    // Nothing fails; the worst is update 0.
    let audit = audit.with_tolerance(Tolerance::new(0.1, 1.0));
    let c = audit
        .evaluate(&[2.0], &[1.0, 2.0, 3.0, 4.0, -4.0, 1.0])
        .unwrap();
    assert_eq!(c.update, 0, "{c:?}");
    assert!(close(c.margin, -1.0) && close(c.tolerance, 1.5), "{c:?}");
}

#[test]
fn the_worst_update_is_the_first_smallest_margin_plus_tolerance() {
    // A constant tolerance of 2 J, E = 0 (gain 0): margin_k = −u_k and the worst is the first
    // update with the smallest margin.
    let law = Script::new(1, 0.0);
    let audit = DiscreteAudit::new(&law).with_tolerance(Tolerance::new(0.0, 2.0));
    for (u, worst) in [
        (vec![-1.0, -1.25], 0), // margins 1, 1.25
        (vec![-1.0, -0.5], 1),  // margins 1, 0.5
        (vec![-1.0, -1.0], 0),  // a tie: the first
    ] {
        let c = audit.evaluate(&[0.0], &u).unwrap();
        assert_eq!(c.update, worst, "{u:?}: {c:?}");
        assert_eq!(c.margin, -u[worst], "{u:?}: {c:?}");
    }
}

#[test]
fn a_failing_update_ends_the_run_at_the_tolerance_boundary_and_at_a_nan() {
    // tol = 0.25 J; margins 1, −0.25 (exactly −tol: not failing), −1 (failing).
    let law = Script::new(1, 0.0);
    let audit = DiscreteAudit::new(&law).with_tolerance(Tolerance::new(0.0, 0.25));
    let c = audit.evaluate(&[0.0], &[-1.0, 0.25, 1.0]).unwrap();
    assert_eq!(c.update, 2, "{c:?}");
    assert_eq!(c.margin, -1.0);
    // A NaN storage fails where it appears (not where the margin is smallest).
    let c = audit.evaluate(&[0.0], &[-1.0, 0.25, f64::NAN]).unwrap();
    assert!(c.update == 2 && c.margin.is_nan(), "{c:?}");
    // The same audit over runs: margins −0.25 at the boundary pass, a NaN fails.
    let boundary = held_runs(Just(vec![0.0]), Just(vec![0.25]), 3);
    let r = audit.run(boundary).unwrap();
    assert!(r.verdict.is_pass() && r.min_margin == -0.25, "{r}");
    let nan = held_runs(Just(vec![0.0]), Just(vec![f64::NAN]), 2);
    let r = audit.with_name("nan").run(nan).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    assert_eq!(r.cases, 1, "{r}");
    let text = r.to_string();
    assert!(
        text.contains("discrete audit of `nan`: ")
            && text.contains("counterexample (shrunk): update 0"),
        "{text}"
    );
}

#[test]
fn each_update_runs_at_its_own_sampling_instant() {
    // The clock law sets S = −t_k at update k, t_k = t₀ + kT = 2 + 0.5k: S = 0 → −2 → −2.5 → −3,
    // margins 2, 0.5, 0.5 (tolerance 0): the worst is update 1, from −2 to −2.5.
    let mut law = Script::new(1, 0.0);
    law.clock = true;
    let audit = DiscreteAudit::new(&law)
        .with_time(2.0)
        .with_period(0.5)
        .with_tolerance(Tolerance::new(0.0, 0.0));
    let c = audit.evaluate(&[0.0], &[0.0, 0.0, 0.0]).unwrap();
    assert_eq!(c.update, 1, "{c:?}");
    assert_eq!((c.storage_before, c.storage_after), (-2.0, -2.5));
}

#[test]
fn bad_sizes_and_periods_are_named() {
    let two = Script::new(2, 1.0);
    let audit = DiscreteAudit::new(&two);
    // Seven values are not a whole number of two-component samples: three samples would need 6.
    match audit.evaluate(&[0.0], &[0.0; 7]) {
        Err(VerifyError::WrongSize {
            what,
            expected,
            found,
        }) => {
            assert!(what.contains("a multiple of the port size"), "{what}");
            assert_eq!((expected, found), (6, 7));
        }
        other => panic!("{other:?}"),
    }
    assert!(audit.evaluate(&[0.0], &[0.0; 3]).is_err());
    assert!(audit.evaluate(&[0.0], &[0.0; 4]).is_ok());
    // No input sample at all: named the same way.
    match audit.evaluate(&[0.0], &[]) {
        Err(VerifyError::WrongSize { what, found, .. }) => {
            assert!(
                what.contains("a multiple of the port size") && found == 0,
                "{what}"
            );
        }
        other => panic!("{other:?}"),
    }
    // A law without ports runs one update on an empty input and refuses any other.
    let none = Script::new(0, 1.0);
    let c = DiscreteAudit::new(&none).evaluate(&[3.0], &[]).unwrap();
    assert_eq!((c.update, c.storage_before, c.storage_after), (0, 3.0, 3.0));
    assert!(DiscreteAudit::new(&none).evaluate(&[3.0], &[1.0]).is_err());
    let one = Script::new(1, 1.0);
    assert!(
        DiscreteAudit::new(&one)
            .evaluate(&[0.0], &[1.0, 2.0])
            .is_ok()
    );
    for period in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        match DiscreteAudit::new(&one)
            .with_period(period)
            .evaluate(&[0.0], &[1.0])
        {
            Err(VerifyError::InvalidParameter { name, .. }) => assert_eq!(name, "period"),
            other => panic!("{period}: {other:?}"),
        }
    }
}

#[test]
fn the_discrete_audit_runs_the_cases_and_seed_it_is_given() {
    let law = Script::new(1, 0.0);
    // Storage falls by |u| each update: every case passes; the smallest margin is the
    // smallest |u| drawn, which depends on the seed, and is reproduced by the same seed.
    let runs = || {
        held_runs(
            Just(vec![0.0]),
            prop::collection::vec(-1.0..-0.001f64, 1),
            2,
        )
    };
    let audit = |seed| DiscreteAudit::new(&law).with_cases(5).with_seed(seed);
    let a = audit(7).run(runs()).unwrap();
    assert!(a.verdict.is_pass() && a.cases == 5 && a.seed == 7, "{a}");
    assert!(a.min_margin > 0.0, "{a}");
    let b = audit(7).run(runs()).unwrap();
    assert_eq!(a, b);
    let c = audit(8).run(runs()).unwrap();
    assert_ne!(a.min_margin, c.min_margin, "{a} / {c}");
    // Regression: zero cases evaluated nothing and reported a pass; now no evidence, no pass.
    let none = DiscreteAudit::new(&law).with_cases(0).run(runs()).unwrap();
    assert_eq!(
        (none.cases, none.verdict),
        (0, Verdict::Inconclusive),
        "{none}"
    );
}

// ---------------------------------------------------------------------------------------
// instantaneous.rs
// ---------------------------------------------------------------------------------------

/// A spring on port `a` and a resistor on port `b`: state `q`, `H = ½kq²`, `q̇ = u_a`,
/// `y_a = kq`, `y_b = c·u_b`, declared dissipation `declared·u_b²` (correct: `declared = c`).
/// With `k = 0` it stores nothing, so `Ḣ = 0` exactly and the finite difference has no error.
struct Lumped {
    k: f64,
    c: f64,
    declared: f64,
    ports: Vec<PortSpec>,
}

impl Lumped {
    fn new(k: f64, c: f64, declared: f64) -> Self {
        Self {
            k,
            c,
            declared,
            ports: vec![
                PortSpec::of::<Scalar>("a", 1, Causality::FlowIn),
                PortSpec::of::<Scalar>("b", 1, Causality::FlowIn),
            ],
        }
    }
}

impl Block for Lumped {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * self.k * x[0] * x[0]
    }
    fn output(&self, _: f64, x: &[f64], u: &[f64], y: &mut [f64], _: &mut [f64]) {
        y[0] = self.k * x[0];
        y[1] = self.c * u[1];
    }
    fn derivative(&self, _: f64, _: &[f64], u: &[f64], dx: &mut [f64], _: &mut [f64]) {
        dx[0] = u[0];
    }
    fn dissipation(&self, _: f64, _: &[f64], u: &[f64], _: &mut [f64]) -> f64 {
        self.declared * u[1] * u[1]
    }
}

#[test]
fn the_case_tolerance_is_the_documented_sum_of_magnitudes() {
    // k = 2, c = 1 at q = 1, u = (−1.5, 0.5): y_a u_a = 2·(−1.5) = −3, y_b u_b = 0.25, so
    // yᵀu = −2.75 and Σ|yᵢuᵢ| = 3.25; Ḣ = ∇Hᵀẋ = kq·u_a = −3 (Σ|∂ᵢH ẋᵢ| = 3); d = 0.25.
    // margin = −2.75 + 3 = 0.25; balance residual = −3 − (−2.75 − 0.25) = 0.
    let block = Lumped::new(2.0, 1.0, 1.0);
    let tol = Tolerance::new(1e-3, 1e-6);
    let gradient = |x: &[f64], g: &mut [f64]| g[0] = 2.0 * x[0];
    let (x, u) = ([1.0], [-1.5, 0.5]);
    let exact = InstantaneousAudit::new(&block)
        .with_gradient(&gradient)
        .with_tolerance(tol)
        .evaluate(&x, &u)
        .unwrap();
    let fd = InstantaneousAudit::new(&block)
        .with_tolerance(tol)
        .evaluate(&x, &u)
        .unwrap();
    assert_eq!(
        (exact.hdot, exact.supplied, exact.dissipation),
        (-3.0, -2.75, 0.25)
    );
    assert_eq!((exact.margin, exact.balance_residual), (0.25, 0.0));
    // With the exact gradient: tol = 1e-3·(3 + 3.25 + 0.25 + 3) + 1e-6, no difference error.
    assert_eq!(exact.hdot_error, 0.0);
    assert!(close(exact.tolerance, 1e-3 * 9.5 + 1e-6), "{exact:?}");
    // Finite differences: the same without the gradient's sum, plus the difference's bound.
    assert!(fd.hdot_error > 0.0 && close(fd.hdot, -3.0), "{fd:?}");
    assert!(
        close(
            fd.tolerance,
            1e-3 * (fd.hdot.abs() + 3.5) + 1e-6 + fd.hdot_error
        ),
        "{fd:?}"
    );
    assert_eq!(
        (fd.consistency_residual, fd.consistency_tolerance),
        (0.0, 0.0)
    );
    // The declared gradient is checked against that difference: residual ∇Hᵀẋ − dH/dt and
    // tolerance 1e-3·(Σ|∂ᵢH ẋᵢ| + |dH/dt|) + 1e-6 + e_FD.
    assert_eq!(exact.consistency_residual, -3.0 - fd.hdot);
    assert!(
        close(
            exact.consistency_tolerance,
            1e-3 * (3.0 + fd.hdot.abs()) + 1e-6 + fd.hdot_error
        ),
        "{exact:?}"
    );
    assert!(!exact.kink && !fd.kink);
}

fn evaluation(hdot: f64, supplied: f64, dissipation: f64, tolerance: f64) -> CaseEvaluation {
    CaseEvaluation {
        hdot,
        supplied,
        dissipation,
        margin: supplied - hdot,
        balance_residual: hdot - (supplied - dissipation),
        tolerance,
        hdot_error: 0.0,
        consistency_residual: 0.0,
        consistency_tolerance: 0.0,
        kink: false,
    }
}

use phorce_verify::instantaneous::CaseEvaluation;

#[test]
fn each_verdict_of_judge_at_its_boundary() {
    let block = Lumped::new(0.0, 1.0, 1.0);
    let plain = InstantaneousAudit::new(&block);
    let balanced = InstantaneousAudit::new(&block).with_balance(true);
    // m = yᵀu − Ḣ = −0.25 = −tol passes (m ≥ −tol); a hair below fails.
    assert_eq!(plain.judge(&evaluation(0.25, 0.0, 0.0, 0.25)), None);
    assert_eq!(
        plain.judge(&evaluation(0.25 + 1e-15, 0.0, 0.0, 0.25)),
        Some(ViolationKind::SupplyRate)
    );
    // |Ḣ − (yᵀu − d)| = tol passes the balance; d = −tol is not negative dissipation (the
    // balance then fails: 0 − (0.25 + 0.25) = −0.5).
    assert_eq!(balanced.judge(&evaluation(0.0, 0.25, 0.0, 0.25)), None);
    assert_eq!(
        balanced.judge(&evaluation(0.0, 0.25, -0.25, 0.25)),
        Some(ViolationKind::Balance)
    );
    assert_eq!(
        balanced.judge(&evaluation(0.0, 0.25, -0.5, 0.25)),
        Some(ViolationKind::NegativeDissipation)
    );
    // Without the balance check neither is looked at.
    assert_eq!(plain.judge(&evaluation(0.0, 0.25, -0.5, 0.25)), None);
    // Each non-finite quantity on its own.
    for e in [
        evaluation(f64::NAN, 0.25, 0.0, 0.25),
        evaluation(0.0, f64::INFINITY, 0.0, 0.25),
        evaluation(0.0, 0.25, f64::NAN, 0.25),
    ] {
        assert_eq!(plain.judge(&e), Some(ViolationKind::NonFinite), "{e:?}");
    }
    // The consistency residual at its tolerance passes; beyond it, or NaN (a kink: skipped).
    let mut e = evaluation(0.0, 0.0, 0.0, 0.25);
    e.consistency_tolerance = 0.5;
    e.consistency_residual = -0.5;
    assert_eq!(plain.judge(&e), None);
    e.consistency_residual = 0.5 + 1e-15;
    assert_eq!(plain.judge(&e), Some(ViolationKind::InconsistentStorage));
    e.consistency_residual = f64::NAN;
    assert_eq!(plain.judge(&e), None);
}

#[test]
fn blocks_at_the_boundaries_are_judged_as_the_docs_say() {
    // No storage, tol = 0.25 J exactly (relative 0, no difference error).
    let tol = Tolerance::new(0.0, 0.25);
    let x = [0.0];
    // y_b = −u_b at u_b = 0.5: m = −0.25 = −tol passes; at u_b = 0.75 (−0.5625) it fails.
    let negative = Lumped::new(0.0, -1.0, -1.0);
    let audit = InstantaneousAudit::new(&negative).with_tolerance(tol);
    let e = audit.evaluate(&x, &[3.0, 0.5]).unwrap();
    assert_eq!((e.margin, e.tolerance), (-0.25, 0.25));
    assert_eq!(audit.judge(&e), None);
    let e = audit.evaluate(&x, &[3.0, 0.75]).unwrap();
    assert_eq!(audit.judge(&e), Some(ViolationKind::SupplyRate));
    // A resistor that declares −u² (it dissipates u²): passive, but its declared dissipation
    // is negative. At d = −tol only the balance fails (its residual is twice d).
    let liar = Lumped::new(0.0, 1.0, -1.0);
    let audit = InstantaneousAudit::new(&liar)
        .with_balance(true)
        .with_tolerance(tol);
    let e = audit.evaluate(&x, &[0.0, 0.5]).unwrap();
    assert_eq!((e.dissipation, e.balance_residual), (-0.25, -0.5));
    assert_eq!(audit.judge(&e), Some(ViolationKind::Balance));
    // Beyond it: d = −0.5625 < −0.25 is named before the balance (residual −1.125).
    let e = audit.evaluate(&x, &[0.0, 0.75]).unwrap();
    assert_eq!(audit.judge(&e), Some(ViolationKind::NegativeDissipation));
}

#[test]
fn input_labels_follow_the_ports_in_order() {
    let ports = [
        PortSpec::of::<Scalar>("f", 1, Causality::EffortIn),
        PortSpec::of::<Cartesian>("w", 6, Causality::FlowIn),
        PortSpec::of::<Scalar>("q", 3, Causality::FlowIn),
    ];
    let labels: Vec<String> = (0..11).map(|i| input_label(&ports, i)).collect();
    assert_eq!(
        labels,
        [
            "f", "w.x", "w.y", "w.z", "w.rx", "w.ry", "w.rz", "q[0]", "q[1]", "q[2]", "u[10]"
        ]
    );
}

/// A one-sided contact spring `H = ½k·max(q, 0)²` (`C¹`, with a kink of `ψ''` at `q = 0`),
/// `q̇ = u`, `y = k·max(q, 0)`: passive and lossless.
struct Contact {
    ports: Vec<PortSpec>,
}

const K_CONTACT: f64 = 50.0;

impl Contact {
    fn new() -> Self {
        Self {
            ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
        }
    }
}

impl Block for Contact {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * K_CONTACT * x[0].max(0.0).powi(2)
    }
    fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64], _: &mut [f64]) {
        y[0] = K_CONTACT * x[0].max(0.0);
    }
    fn derivative(&self, _: f64, _: &[f64], u: &[f64], dx: &mut [f64], _: &mut [f64]) {
        dx[0] = u[0];
    }
    fn dissipation(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> f64 {
        0.0
    }
}

#[test]
fn cases_at_a_kink_are_counted_unjudged_and_only_kinks_are_inconclusive() {
    let contact = Contact::new();
    // Three corners at the kink (q = 0, moving), then 8 random cases in contact, q ∈ [1, 2],
    // where the stencil (±8h|u| = ±8·ε^0.2·q ≈ ±0.006 q) stays on the smooth side.
    let corners = vec![
        (vec![0.0], vec![1.0]),
        (vec![0.0], vec![-1.0]),
        (vec![0.0], vec![0.5]),
    ];
    let inside = || {
        (
            prop::collection::vec(1.0..2.0f64, 1),
            prop::collection::vec(-1.0..1.0f64, 1),
        )
    };
    let r = InstantaneousAudit::new(&contact)
        .with_corners(corners.clone())
        .with_cases(8)
        .run(inside())
        .unwrap();
    assert_eq!(
        (r.verdict, r.cases, r.unjudged),
        (Verdict::Pass, 11, 3),
        "{r}"
    );
    assert!(r.to_string().contains("3 case(s) at a kink"), "{r}");
    // With the exact gradient nothing is left unjudged: the rate does not need the difference.
    let gradient = |x: &[f64], g: &mut [f64]| g[0] = K_CONTACT * x[0].max(0.0);
    let audit = InstantaneousAudit::new(&contact).with_gradient(&gradient);
    let e = audit.evaluate(&[0.0], &[1.0]).unwrap();
    assert!(
        !e.kink && e.consistency_residual.is_nan() && e.hdot == 0.0,
        "{e:?}"
    );
    let r = audit
        .with_corners(corners)
        .with_cases(8)
        .run(inside())
        .unwrap();
    assert_eq!(
        (r.verdict, r.cases, r.unjudged),
        (Verdict::Pass, 11, 0),
        "{r}"
    );
    assert!(!r.to_string().contains("kink"), "{r}");
    let fd = InstantaneousAudit::new(&contact);
    assert!(fd.evaluate(&[0.0], &[1.0]).unwrap().kink);
    // Every case at the kink: nothing judged, so no pass.
    let at_kink = (Just(vec![0.0]), prop::collection::vec(0.5..1.0f64, 1));
    let r = fd.with_cases(5).run(at_kink).unwrap();
    assert_eq!(
        (r.verdict, r.cases, r.unjudged),
        (Verdict::Inconclusive, 5, 5),
        "{r}"
    );
    // A wrong declared gradient (twice the spring's) is named with its residual line.
    let wrong = |x: &[f64], g: &mut [f64]| g[0] = 2.0 * K_CONTACT * x[0].max(0.0);
    let r = InstantaneousAudit::new(&contact)
        .with_gradient(&wrong)
        .run(inside())
        .unwrap();
    assert_eq!(
        r.counterexample.as_ref().map(|c| c.kind),
        Some(ViolationKind::InconsistentStorage),
        "{r}"
    );
    assert!(r.to_string().contains("∇Hᵀẋ − dH/dt = "), "{r}");
}

/// An oscillator `H = 9q²/2 + p²/4` in port-Hamiltonian form with `J = [[0, 1], [−1 + e(q), 0]]`
/// and `R = diag(0, r)`: `e(q) = 0.3` where `q > 1` when `local`, everywhere otherwise.
struct Oscillator {
    e: f64,
    local: bool,
    r: f64,
    ports: Vec<PortSpec>,
}

impl Oscillator {
    fn new(e: f64, local: bool, r: f64) -> Self {
        Self {
            e,
            local,
            r,
            ports: vec![PortSpec::of::<Scalar>("force", 1, Causality::EffortIn)],
        }
    }
}

impl PortHamiltonian for Oscillator {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        2
    }
    fn hamiltonian(&self, x: &[f64]) -> f64 {
        0.5 * 9.0 * x[0] * x[0] + x[1] * x[1] / 4.0
    }
    fn gradient(&self, x: &[f64], mut dh: DVectorViewMut<'_, f64>) {
        dh[0] = 9.0 * x[0];
        dh[1] = x[1] / 2.0;
    }
    fn structure(&self, x: &[f64], mut j: DMatrixViewMut<'_, f64>) {
        j.fill(0.0);
        j[(0, 1)] = 1.0;
        j[(1, 0)] = -1.0
            + if !self.local || x[0] > 1.0 {
                self.e
            } else {
                0.0
            };
    }
    fn dissipation_matrix(&self, _x: &[f64], mut r: DMatrixViewMut<'_, f64>) {
        r.fill(0.0);
        r[(1, 1)] = self.r;
    }
    fn input_matrix(&self, _x: &[f64], mut g: DMatrixViewMut<'_, f64>) {
        g.fill(0.0);
        g[(1, 0)] = 1.0;
    }
}

#[test]
fn the_structure_is_checked_on_the_first_cases_for_j_and_r_alike() {
    let near = || {
        (
            prop::collection::vec(-0.5..0.5f64, 2),
            prop::collection::vec(-5.0..5.0f64, 1),
        )
    };
    // R = diag(0, −0.2) with a skew J: named a structure violation on the first case. The
    // forces are drawn from [1, 5] (proptest shrinks them to 1, not to 0).
    let bad_r = Oscillator::new(0.0, false, -0.2);
    let r = InstantaneousAudit::for_port_hamiltonian(&bad_r)
        .run((
            prop::collection::vec(-0.5..0.5f64, 2),
            prop::collection::vec(1.0..5.0f64, 1),
        ))
        .unwrap();
    assert_eq!(r.cases, 1, "{r}");
    let c = r.counterexample.as_ref().expect("caught");
    assert_eq!(c.kind, ViolationKind::Structure, "{r}");
    // R does not depend on the input: the final bisection (with the structure check) takes
    // the force to zero.
    assert_eq!(c.u, [0.0], "{r}");
    assert!(!r.to_string().contains("∇Hᵀẋ"), "{r}");
    // J non-skew only where q > 1, at a state with p = 0 (so it creates no energy there:
    // Ḣ − yᵀu = e·∂_qH·∂_pH = 0). Found on the first case when that is the first corner…
    let bad_j = Oscillator::new(0.3, true, 0.1);
    let far = (vec![2.0, 0.0], vec![1.0]);
    let r = InstantaneousAudit::for_port_hamiltonian(&bad_j)
        .with_corners(vec![far.clone()])
        .with_cases(4)
        .run(near())
        .unwrap();
    assert_eq!((r.verdict, r.cases), (Verdict::Violation, 1), "{r}");
    assert_eq!(r.counterexample.unwrap().kind, ViolationKind::Structure);
    // …and not looked for after the first STRUCTURE_CASES = 16 cases (the 17th here).
    let mut corners = vec![(vec![0.0, 0.0], vec![1.0]); 16];
    corners.push(far);
    let r = InstantaneousAudit::for_port_hamiltonian(&bad_j)
        .with_corners(corners)
        .with_cases(4)
        .run(near())
        .unwrap();
    assert_eq!((r.verdict, r.cases), (Verdict::Pass, 21), "{r}");
}

#[test]
fn the_random_cases_follow_the_seed_and_the_case_count() {
    // A resistor y_b = u_b: margin u_b², so the smallest margin is the smallest u_b² drawn.
    let block = Lumped::new(0.0, 1.0, 1.0);
    let cases = || (Just(vec![0.0]), prop::collection::vec(-1.0..1.0f64, 2));
    let audit = |seed| {
        InstantaneousAudit::new(&block)
            .with_seed(seed)
            .with_cases(64)
            .with_corners(vec![
                (vec![0.0], vec![1.0, 1.0]),
                (vec![0.0], vec![2.0, 2.0]),
            ])
    };
    let a = audit(3).run(cases()).unwrap();
    assert_eq!((a.verdict, a.cases, a.seed), (Verdict::Pass, 66, 3), "{a}");
    assert_eq!(a, audit(3).run(cases()).unwrap());
    assert_ne!(a.min_margin, audit(4).run(cases()).unwrap().min_margin);
}

/// Creates energy `Ḣ − yᵀu = u²` wherever its (still) state `s > 1`; lossless elsewhere.
struct Region {
    ports: Vec<PortSpec>,
}

impl Block for Region {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, _x: &[f64]) -> f64 {
        0.0
    }
    fn output(&self, _: f64, x: &[f64], u: &[f64], y: &mut [f64], _: &mut [f64]) {
        y[0] = if x[0] > 1.0 { -u[0] } else { 0.0 };
    }
    fn derivative(&self, _: f64, _: &[f64], _: &[f64], dx: &mut [f64], _: &mut [f64]) {
        dx[0] = 0.0;
    }
    fn dissipation(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> f64 {
        0.0
    }
}

#[test]
fn the_shrink_budget_is_the_one_given() {
    // In the region (s = 2) every input u ∈ [1, 2) creates u²: proptest shrinks a float drawn
    // from a range toward the range's start, u = 1, and the final bisection halves it toward 0
    // (where the margin is 0, a pass) a fixed number of times: a power of two, exactly. With
    // no shrinking allowed the drawn u ∈ (1, 2) is halved instead: not a power of two.
    let block = Region {
        ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
    };
    let cases = || (Just(vec![2.0]), prop::collection::vec(1.0..2.0f64, 1));
    let shrunk = InstantaneousAudit::new(&block).run(cases()).unwrap();
    let u = shrunk.counterexample.expect("caught").u[0];
    assert!(u > 0.0 && u.log2().fract() == 0.0, "{u}");
    let raw = InstantaneousAudit::new(&block)
        .with_max_shrink_iters(0)
        .run(cases())
        .unwrap();
    let u = raw.counterexample.expect("caught").u[0];
    assert!(u > 0.0 && u.log2().fract() != 0.0, "{u}");
}

#[test]
fn the_final_bisection_walks_each_component_to_its_threshold_in_two_passes() {
    // `Region` with the tolerance 0·scale + 0.09 W: Ḣ = 0 exactly (a still state, so the
    // finite difference has no reach), yᵀu = −u², so the case fails iff x > 1 and u² > 0.09,
    // i.e. u > 0.3. From (x, u) = (3, 1), with the nominal state 0, the documented shrink
    // (module docs: each component toward its target, 10 halvings, two passes) goes, by hand:
    // pass 1, u: the target 0 passes; mids 1/2 F, 1/4 p, 3/8 F, 5/16 F, 9/32 p, 19/64 p,
    //   39/128 F, 77/256 F, 153/512 p, 307/1024 p (F fails: bad = mid; p: good = mid) → 77/256;
    // pass 1, x: the target 0 passes (outside the region); mids 3/2 F, 3/4 p, 9/8 F, 15/16 p,
    //   33/32 F, 63/64 p, 129/128 F, 255/256 p, 513/512 F, 1023/1024 p → 513/512;
    // pass 2, u from 77/256 toward 0: the first eight mids 77/512 … 19635/65536 all pass (each
    //   below 0.3), 39347/131072 fails (0.300194²), 78617/262144 passes → 39347/131072;
    // pass 2, x from 513/512 toward 0: nine mids below 1 pass, the tenth, 524799/524288 (the
    //   mean of 513/512 and 262143/262144), fails → 524799/524288.
    // Every mid is a dyadic rational of a few bits, so the float arithmetic is exact and the
    // values are compared with ==; no u² lies within 1e-3 relative of 0.09.
    let block = Region {
        ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
    };
    let case = || (Just(vec![3.0]), Just(vec![1.0]));
    let audit = || InstantaneousAudit::new(&block).with_tolerance(Tolerance::new(0.0, 0.09));
    let report = audit().with_nominal_state(vec![0.0]).run(case()).unwrap();
    let c = report
        .counterexample
        .as_ref()
        .expect("the first case fails");
    assert_eq!(c.kind, ViolationKind::SupplyRate);
    assert_eq!(c.u, vec![39347.0 / 131072.0], "{report}");
    assert_eq!(c.x, vec![524799.0 / 524288.0], "{report}");
    // The reported case is the bisected one: yᵀu = −u², margin −u², tolerance 0.09.
    let u2 = (39347.0_f64 / 131072.0).powi(2);
    assert_eq!((c.hdot, c.supplied, c.margin), (0.0, -u2, -u2));
    assert_eq!(c.tolerance, 0.09);
    // Without a nominal state only the input is bisected (module docs): x stays at 3, and u
    // takes the same two passes (whether the case fails depends on x only through x > 1).
    let report = audit().run(case()).unwrap();
    let c = report
        .counterexample
        .as_ref()
        .expect("the first case fails");
    assert_eq!(
        (&c.x, &c.u),
        (&vec![3.0], &vec![39347.0 / 131072.0]),
        "{report}"
    );
}

/// The smallest margins of a discrete and an instantaneous audit over random cases (both
/// depend on every case drawn).
fn seeded_margins() -> String {
    let law = Script::new(1, 0.0);
    let discrete = DiscreteAudit::new(&law)
        .with_cases(16)
        .run(held_runs(
            Just(vec![0.0]),
            prop::collection::vec(-1.0..-0.001f64, 1),
            2,
        ))
        .unwrap();
    let block = Lumped::new(0.0, 1.0, 1.0);
    let instantaneous = InstantaneousAudit::new(&block)
        .with_cases(16)
        .run((Just(vec![0.0]), prop::collection::vec(-1.0..1.0f64, 2)))
        .unwrap();
    format!(
        "margins {:?} {:?}",
        discrete.min_margin, instantaneous.min_margin
    )
}

#[test]
#[ignore = "the child process of the_cases_do_not_depend_on_proptest_s_environment"]
fn child_prints_seeded_margins() {
    println!("{}", seeded_margins());
}

#[test]
fn the_cases_do_not_depend_on_proptest_s_environment() {
    // The audits promise the same cases for the same seed on every machine: they fix the
    // generator (ChaCha) rather than take proptest's default, which follows
    // PROPTEST_RNG_ALGORITHM. A child process with XorShift asked for must draw the same.
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new(exe)
        .args([
            "--exact",
            "child_prints_seeded_margins",
            "--ignored",
            "--nocapture",
        ])
        .env("PROPTEST_RNG_ALGORITHM", "xs")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains(&seeded_margins()), "{stdout}");
}

#[test]
fn an_audit_of_no_case_is_inconclusive_never_a_pass() {
    // Regression (found by the mutation run of issue 20): `with_cases(0)` and no corner cases
    // evaluated nothing and reported `Pass`. The same block with one case of an active input
    // fails, so the block is not passive and a pass on zero cases is a false pass.
    let active = Lumped::new(0.0, -1.0, -1.0);
    let inputs = || (Just(vec![0.0]), Just(vec![0.0, 1.0]));
    let none = InstantaneousAudit::new(&active)
        .with_cases(0)
        .run(inputs())
        .unwrap();
    assert_eq!((none.cases, none.verdict), (0, Verdict::Inconclusive));
    let one = InstantaneousAudit::new(&active)
        .with_cases(1)
        .run(inputs())
        .unwrap();
    assert_eq!(one.verdict, Verdict::Violation);
}
