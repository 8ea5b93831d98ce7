//! Audits that neither excuse nor cry wolf: blocks of each class that a new user might write,
//! broken and correct. Every broken one is caught with a shrunk, labelled counterexample of the
//! right kind; no correct one is flagged.

use nalgebra::{DMatrixViewMut, DVectorViewMut};
use phorce_core::block::{Block, PortHamiltonian};
use phorce_core::port::{Cartesian, Causality, PortSpec, Scalar};
use phorce_verify::Verdict;
use phorce_verify::instantaneous::{InstantaneousAudit, ViolationKind};
use phorce_verify::strategies::{mixed, twist};
use phorce_verify::trajectory::{DEFAULT_TOLERANCE, EnergySeries, audit_series};
use proptest::prelude::*;

/// A spring `H = ½kq²` in port-Hamiltonian form whose declared gradient is `factor·kq`
/// (`factor = 1`: correct). Its dynamics follow the gradient, its storage does not.
struct PhSpring {
    k: f64,
    factor: f64,
    ports: Vec<PortSpec>,
}

impl PhSpring {
    fn new(k: f64, factor: f64) -> Self {
        Self {
            k,
            factor,
            ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
        }
    }
}

impl PortHamiltonian for PhSpring {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn hamiltonian(&self, x: &[f64]) -> f64 {
        0.5 * self.k * x[0] * x[0]
    }
    fn gradient(&self, x: &[f64], mut dh: DVectorViewMut<'_, f64>) {
        dh[0] = self.factor * self.k * x[0];
    }
    fn structure(&self, _x: &[f64], mut j: DMatrixViewMut<'_, f64>) {
        j.fill(0.0);
    }
    fn dissipation_matrix(&self, _x: &[f64], mut r: DMatrixViewMut<'_, f64>) {
        r.fill(0.0);
    }
    fn input_matrix(&self, _x: &[f64], mut g: DMatrixViewMut<'_, f64>) {
        g[(0, 0)] = 1.0;
    }
}

fn spring_cases() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (mixed(1, 2.0), mixed(1, 5.0))
}

#[test]
fn a_gradient_that_disagrees_with_the_storage_fails_for_port_hamiltonian() {
    // factor 2: ẋ = u, y = 2kq, so yᵀu = 2kqu = the gradient's Ḣ: margin 0, the old false
    // pass. The storage's own rate is kqu: half the declared one.
    let bad = PhSpring::new(40.0, 2.0);
    let r = InstantaneousAudit::for_port_hamiltonian(&bad)
        .with_balance(true)
        .run(spring_cases())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let c = r.counterexample.as_ref().unwrap();
    assert_eq!(c.kind, ViolationKind::InconsistentStorage, "{r}");
    // ∇Hᵀẋ − dH/dt = 2kqu − kqu = kqu at the counterexample.
    let expected = 40.0 * c.x[0] * c.u[0];
    assert!(
        (c.consistency_residual - expected).abs() < 1e-6 * (1.0 + expected.abs()),
        "{c:?}"
    );
    assert!(
        r.to_string().contains("declared storage inconsistent"),
        "{r}"
    );
    assert!(!r.to_string().contains("creates energy"), "{r}");
    assert_eq!(c.input_labels, ["v"]);
    // The correct spring passes the same audit, balance included.
    let good = PhSpring::new(40.0, 1.0);
    let r = InstantaneousAudit::for_port_hamiltonian(&good)
        .with_balance(true)
        .run(spring_cases())
        .unwrap();
    assert!(r.verdict.is_pass() && r.unjudged == 0, "{r}");
}

/// A rotational impedance with a far set-point component: state `(θ, p, s)`,
/// `H = k(1 − cos θ) + p²/2 + ½κ(s − s₀)²` with `s` still (`ṡ = 0`) at `s₀ + 1` far from the
/// origin, `θ̇ = p`, `ṗ = −k sin θ − c p + u`, `y = p`: passive with `d = c p²` (`c < 0`: not).
struct FarSetpoint {
    c: f64,
    ports: Vec<PortSpec>,
}

const S0: f64 = 1e6;

impl Block for FarSetpoint {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        3
    }
    fn storage(&self, x: &[f64]) -> f64 {
        30.0 * (1.0 - x[0].cos()) + 0.5 * x[1] * x[1] + 0.5 * 2.0 * (x[2] - S0).powi(2)
    }
    fn output(&self, _: f64, x: &[f64], _: &[f64], y: &mut [f64], _: &mut [f64]) {
        y[0] = x[1];
    }
    fn derivative(&self, _: f64, x: &[f64], u: &[f64], dx: &mut [f64], _: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -30.0 * x[0].sin() - self.c * x[1] + u[0];
        dx[2] = 0.0;
    }
    fn dissipation(&self, _: f64, x: &[f64], _: &[f64], _: &mut [f64]) -> f64 {
        self.c * x[1] * x[1]
    }
    fn state_label(&self, index: usize) -> String {
        ["theta", "p", "setpoint"][index].into()
    }
}

#[test]
fn a_far_set_point_is_no_false_alarm_and_a_negative_damping_still_fails() {
    let cases = (
        (-3.0..3.0f64, -4.0..4.0f64, -1.0..1.0f64).prop_map(|(a, b, s)| vec![a, b, S0 + s]),
        mixed(1, 10.0),
    );
    let good = FarSetpoint {
        c: 0.5,
        ports: vec![PortSpec::of::<Scalar>("force", 1, Causality::EffortIn)],
    };
    let r = InstantaneousAudit::new(&good)
        .with_balance(true)
        .with_cases(512)
        .run(cases.clone())
        .unwrap();
    assert!(r.verdict.is_pass() && r.unjudged == 0, "{r}");
    let bad = FarSetpoint {
        c: -0.5,
        ports: good.ports.clone(),
    };
    let r = InstantaneousAudit::new(&bad)
        .with_nominal_state(vec![0.0, 0.0, S0])
        .run(cases)
        .unwrap();
    let c = r.counterexample.as_ref().expect("caught");
    assert_eq!(c.kind, ViolationKind::SupplyRate, "{r}");
    // Shrunk toward the nominal state and zero force: the angle and the set-point go to their
    // nominal values, the momentum stays (it is what −c p² needs), the force goes to zero.
    assert_eq!((c.x[0], c.x[2], c.u[0]), (0.0, S0, 0.0), "{r}");
    assert!(
        (c.margin + 0.5 * c.x[1] * c.x[1]).abs() < 1e-6 * (1.0 + c.x[1] * c.x[1]),
        "{r}"
    );
    assert!(r.to_string().contains("theta = 0"), "{r}");
}

/// A Cartesian PD `y = Kq + Dv` on its deflection `q` (`q̇ = v`), `H = ½qᵀKq`: the margin is
/// `vᵀDv`; one damping axis slightly negative.
struct CartesianPd {
    d: [f64; 6],
    ports: Vec<PortSpec>,
}

impl Block for CartesianPd {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        6
    }
    fn storage(&self, x: &[f64]) -> f64 {
        x.iter().map(|q| 0.5 * 800.0 * q * q).sum()
    }
    fn output(&self, _: f64, x: &[f64], u: &[f64], y: &mut [f64], _: &mut [f64]) {
        for i in 0..6 {
            y[i] = 800.0 * x[i] + self.d[i] * u[i];
        }
    }
    fn derivative(&self, _: f64, _: &[f64], u: &[f64], dx: &mut [f64], _: &mut [f64]) {
        dx.copy_from_slice(u);
    }
    fn dissipation(&self, _: f64, _: &[f64], u: &[f64], _: &mut [f64]) -> f64 {
        (0..6).map(|i| self.d[i] * u[i] * u[i]).sum()
    }
}

#[test]
fn a_thin_violation_escapes_uniform_cases_and_is_caught_by_the_default_strategy() {
    let bad = CartesianPd {
        d: [40.0, 40.0, 40.0, 5.0, 5.0, -0.01],
        ports: vec![PortSpec::of::<Cartesian>("twist", 6, Causality::FlowIn)],
    };
    let state = || prop::collection::vec(-0.1..0.1f64, 6);
    // 20 000 uniform cases: vᵀDv < 0 needs v_rz to dominate 5 (v_rx² + v_ry²) + 40 |v_lin|²
    // by a factor 500 — a set of probability ~1e-9 in the box.
    let uniform = (state(), prop::collection::vec(-1.0..1.0f64, 6));
    let r = InstantaneousAudit::new(&bad)
        .with_cases(20_000)
        .run(uniform)
        .unwrap();
    assert!(r.verdict.is_pass(), "uniform cases miss it: {r}");
    // The default twist strategy (mixed) isolates the axis.
    let default = (
        state(),
        twist(1.0, 1.0)
            .unwrap()
            .prop_map(|t| t.into_vector().as_slice().to_vec()),
    );
    let r = InstantaneousAudit::new(&bad).run(default).unwrap();
    let c = r.counterexample.as_ref().expect("caught");
    assert_eq!(c.kind, ViolationKind::SupplyRate, "{r}");
    // Shrunk to the one axis, labelled by port and component.
    assert_eq!(&c.u[..5], &[0.0; 5], "{r}");
    assert!(c.u[5] != 0.0 && c.input_labels[5] == "twist.rz", "{r}");
    assert!(r.to_string().contains("twist.rz = "), "{r}");
    assert!((c.margin + 0.01 * c.u[5] * c.u[5]).abs() < 1e-9, "{r}");
    // The correct PD passes the same strategy.
    let good = CartesianPd {
        d: [40.0, 40.0, 40.0, 5.0, 5.0, 0.01],
        ports: bad.ports.clone(),
    };
    let default = (
        state(),
        twist(1.0, 1.0)
            .unwrap()
            .prop_map(|t| t.into_vector().as_slice().to_vec()),
    );
    let r = InstantaneousAudit::new(&good)
        .with_balance(true)
        .run(default)
        .unwrap();
    assert!(r.verdict.is_pass(), "{r}");
}

/// A memoryless element `y = c(u)·u` with no storage: a resistor for `u ≤ threshold`, a
/// negative one above; NaN above `nan_above`; its declared dissipation is `scale·c u²`.
struct Resistor {
    threshold: f64,
    nan_above: f64,
    declared_scale: f64,
    ports: Vec<PortSpec>,
}

impl Resistor {
    fn new(threshold: f64) -> Self {
        Self {
            threshold,
            nan_above: f64::INFINITY,
            declared_scale: 1.0,
            ports: vec![PortSpec::of::<Scalar>("i", 1, Causality::FlowIn)],
        }
    }
    fn c(&self, u: f64) -> f64 {
        if u > self.threshold { -1.0 } else { 1.0 }
    }
}

impl Block for Resistor {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        0
    }
    fn storage(&self, _: &[f64]) -> f64 {
        0.0
    }
    fn output(&self, _: f64, _: &[f64], u: &[f64], y: &mut [f64], _: &mut [f64]) {
        y[0] = if u[0] > self.nan_above {
            f64::NAN
        } else {
            self.c(u[0]) * u[0]
        };
    }
    fn derivative(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64], _: &mut [f64]) {}
    fn dissipation(&self, _: f64, _: &[f64], u: &[f64], _: &mut [f64]) -> f64 {
        self.declared_scale * self.c(u[0]) * u[0] * u[0]
    }
}

fn currents() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (Just(Vec::new()), prop::collection::vec(-3.0..3.0f64, 1))
}

#[test]
fn a_violation_beyond_a_threshold_shrinks_to_the_threshold() {
    let r = InstantaneousAudit::new(&Resistor::new(0.5))
        .run(currents())
        .unwrap();
    let c = r.counterexample.as_ref().expect("caught");
    assert_eq!(c.kind, ViolationKind::SupplyRate, "{r}");
    // Bisected toward 0 to 2⁻¹⁰ of its distance (at most 3): just above the threshold.
    assert!(c.u[0] > 0.5 && c.u[0] <= 0.5 + 3.0 / 1024.0, "{r}");
    assert!((c.margin + c.u[0] * c.u[0]).abs() < 1e-12, "{r}");
    // Below the threshold everywhere: a correct resistor.
    let r = InstantaneousAudit::new(&Resistor::new(10.0))
        .with_balance(true)
        .run(currents())
        .unwrap();
    assert!(r.verdict.is_pass(), "{r}");
}

#[test]
fn non_finite_outputs_and_a_wrong_declared_dissipation_are_named() {
    // NaN for u > 1: NonFinite (the NaN path of judge), shrunk toward 1.
    let mut nan = Resistor::new(10.0);
    nan.nan_above = 1.0;
    let r = InstantaneousAudit::new(&nan).run(currents()).unwrap();
    let c = r.counterexample.as_ref().expect("caught");
    assert_eq!(c.kind, ViolationKind::NonFinite, "{r}");
    assert!(c.u[0] > 1.0 && c.u[0] <= 1.0 + 3.0 / 1024.0, "{r}");
    // Declares twice the dissipation it has: passive (yᵀu = u² ≥ 0 = Ḣ), but the balance
    // Ḣ = yᵀu − d fails by u² — only with the balance checked.
    let mut liar = Resistor::new(10.0);
    liar.declared_scale = 2.0;
    let r = InstantaneousAudit::new(&liar).run(currents()).unwrap();
    assert!(r.verdict.is_pass(), "{r}");
    let r = InstantaneousAudit::new(&liar)
        .with_balance(true)
        .run(currents())
        .unwrap();
    let c = r.counterexample.as_ref().expect("caught");
    assert_eq!(c.kind, ViolationKind::Balance, "{r}");
    // Ḣ − (yᵀu − d) = 0 − (u² − 2u²) = u².
    assert!((c.balance_residual - c.u[0] * c.u[0]).abs() < 1e-12, "{r}");
}

#[test]
fn corner_cases_run_first_whatever_the_case_count() {
    // Fails only beyond 2.99: a single random case in ±3 almost never finds it.
    let edge = Resistor::new(2.99);
    let r = InstantaneousAudit::new(&edge)
        .with_cases(1)
        .run(currents())
        .unwrap();
    assert!(r.verdict.is_pass(), "{r}");
    let r = InstantaneousAudit::new(&edge)
        .with_cases(1)
        .with_corners(vec![(vec![], vec![-3.0]), (vec![], vec![3.0])])
        .run(currents())
        .unwrap();
    let c = r.counterexample.as_ref().expect("caught");
    assert!(c.corner && r.cases == 2, "{r}");
    assert!(r.to_string().contains("corner case"), "{r}");
}

#[test]
fn a_window_starting_mid_run_and_a_group_of_opposite_storages() {
    // The run's books start at 100 J supplied and 50 J stored: the window's margin is
    // ΔE_s − ΔH from its first sample, not the cumulative values.
    let rows = [(1.0, 50.0, 100.0), (2.0, 51.0, 101.0), (3.0, 52.5, 101.0)];
    let r = audit_series(
        &EnergySeries::from_triples("late", &rows),
        DEFAULT_TOLERANCE,
    )
    .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let w = r.worst.unwrap();
    assert_eq!(w.t, 3.0);
    assert!((w.margin + 1.5).abs() < 1e-12, "{r}");
    // Two members exchanging 1 J through an internal bond: storages add (2 → 2), the group
    // passes; were one subtracted (0 → 2) it would not.
    let a = EnergySeries::from_triples("a", &[(0.0, 1.0, 0.0), (1.0, 2.0, 1.0)]);
    let b = EnergySeries::from_triples("b", &[(0.0, 1.0, 0.0), (1.0, 0.0, -1.0)]);
    let g = EnergySeries::sum("ab", &[&a, &b]).unwrap();
    assert_eq!((g.samples[0].storage, g.samples[1].storage), (2.0, 2.0));
    let r = audit_series(&g, DEFAULT_TOLERANCE).unwrap();
    assert!(r.verdict.is_pass() && r.final_margin == 0.0, "{r}");
}
