//! A port-Hamiltonian block with a non-skew `J` (and one with an indefinite `R`) fails the
//! structural and the instantaneous audits; the correct block passes both.

use nalgebra::{DMatrix, DMatrixViewMut, DVectorViewMut};
use phorce_core::block::PortHamiltonian;
use phorce_core::port::{Causality, PortSpec, Scalar};
use phorce_verify::Verdict;
use phorce_verify::instantaneous::{InstantaneousAudit, ViolationKind};
use phorce_verify::structural::{port_hamiltonian_structure, sweep};
use proptest::prelude::*;

/// An oscillator `H = q²k/2 + p²/2m` with `J = [[0, 1], [−1 + e, 0]]` (`e = 0`: correct) and
/// `R = diag(0, r)`, driven by a force.
struct Oscillator {
    e: f64,
    r: f64,
    ports: Vec<PortSpec>,
}

impl Oscillator {
    fn new(e: f64, r: f64) -> Self {
        Self {
            e,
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
        0.5 * 9.0 * x[0] * x[0] + x[1] * x[1] / (2.0 * 2.0)
    }
    fn gradient(&self, x: &[f64], mut dh: DVectorViewMut<'_, f64>) {
        dh[0] = 9.0 * x[0];
        dh[1] = x[1] / 2.0;
    }
    fn structure(&self, _x: &[f64], mut j: DMatrixViewMut<'_, f64>) {
        j.fill(0.0);
        j[(0, 1)] = 1.0;
        j[(1, 0)] = -1.0 + self.e;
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

fn cases() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-2.0..2.0f64, 2),
        prop::collection::vec(-5.0..5.0f64, 1),
    )
}

fn states() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-2.0..2.0f64, 2)
}

#[test]
fn non_skew_j_is_caught_structurally_and_instantaneously() {
    let bad = Oscillator::new(0.3, 0.1);
    let s = sweep(states(), 16, 1, |x| {
        Ok(port_hamiltonian_structure(&bad, x)?.structure)
    })
    .unwrap();
    assert_eq!(s.verdict, Verdict::Violation, "{s}");
    let (_, rep) = s.counterexample.unwrap();
    assert!((rep.asymmetry - 0.3).abs() < 1e-15, "{rep}");
    // The port-Hamiltonian audit checks J and R on its first cases by default and names the
    // structure; its shrunk state still shows J + Jᵀ ≠ 0 (any state does).
    let r = InstantaneousAudit::for_port_hamiltonian(&bad)
        .with_seed(2)
        .run(cases())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    assert_eq!(r.cases, 1, "{r}");
    let c = r.counterexample.clone().unwrap();
    assert_eq!(c.kind, ViolationKind::Structure, "{r}");
    assert!(
        !port_hamiltonian_structure(&bad, &c.x)
            .unwrap()
            .structure
            .verdict
            .is_pass()
    );
    // Ḣ = ∇Hᵀ(J − R)∇H + yᵀu = e·∂₀H·∂₁H − r(∂₁H)² + yᵀu: positive for some states. Finite
    // differences and a declared gradient without the structure check find it as energy.
    let gradient = |x: &[f64], g: &mut [f64]| {
        g[0] = 9.0 * x[0];
        g[1] = x[1] / 2.0;
    };
    for audit in [
        InstantaneousAudit::new(&bad).with_gradient(&gradient),
        InstantaneousAudit::new(&bad),
    ] {
        let r = audit.with_seed(2).run(cases()).unwrap();
        assert_eq!(r.verdict, Verdict::Violation, "{r}");
        let c = r.counterexample.unwrap();
        assert_eq!(c.kind, ViolationKind::SupplyRate);
        let (g0, g1) = (9.0 * c.x[0], c.x[1] / 2.0);
        let created = 0.3 * g0 * g1 - 0.1 * g1 * g1;
        assert!(
            (c.hdot - c.supplied - created).abs() < 1e-9 * (1.0 + c.hdot.abs()),
            "{c:?}"
        );
    }
}

#[test]
fn indefinite_r_is_caught() {
    let bad = Oscillator::new(0.0, -0.2);
    let s = sweep(states(), 16, 3, |x| {
        Ok(port_hamiltonian_structure(&bad, x)?.dissipation)
    })
    .unwrap();
    assert_eq!(s.verdict, Verdict::Violation, "{s}");
    assert!((s.counterexample.unwrap().1.min_eigenvalue + 0.2).abs() < 1e-12);
    let r = InstantaneousAudit::for_port_hamiltonian(&bad)
        .run(cases())
        .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
}

#[test]
fn the_correct_block_passes_the_same_audits() {
    let good = Oscillator::new(0.0, 0.1);
    let s = sweep(states(), 16, 1, |x| {
        let r = port_hamiltonian_structure(&good, x)?;
        assert!(r.verdict().is_pass(), "{r}");
        Ok(r.structure)
    })
    .unwrap();
    assert!(s.verdict.is_pass(), "{s}");
    for audit in [
        InstantaneousAudit::for_port_hamiltonian(&good),
        InstantaneousAudit::new(&good),
    ] {
        let r = audit.with_seed(2).with_balance(true).run(cases()).unwrap();
        assert!(r.verdict.is_pass(), "{r}");
    }
    // The reports agree with the matrices.
    let mut j = DMatrix::zeros(2, 2);
    good.structure(&[0.0, 0.0], DMatrixViewMut::from(&mut j));
    assert_eq!(j, -j.transpose());
}
