//! Linearisation of core diagrams, the KYP certificate from the storage Hessian, and the
//! positive-real test on linearised blocks (the independent reference is in
//! `lti_reference.rs`).

mod common;

use common::{HandDamper, environment};
use faer::mat;
use phorce_core::block::PortHamiltonian;
use phorce_core::port::{Causality, PortSpec, Scalar};
use phorce_verify::lti::{
    LinearSystem, PositiveRealOptions, kyp_certificate, linearise, positive_real, storage_hessian,
};
use phorce_verify::{Verdict, VerifyError};

#[test]
fn a_mass_spring_damper_diagram_linearises_to_its_textbook_matrices() {
    let (m, k, c) = (2.0, 50.0, 0.7);
    let env = environment(m, k, HandDamper::correct(c));
    let lin = linearise(&env, &[0.0, 0.0], &[0.0], 0.0).unwrap();
    assert_eq!(lin.equilibrium_residual, 0.0);
    let s = &lin.system;
    // State (p, q): ṗ = F − kq − c p/m, q̇ = p/m; y = p/m.
    let expected = [
        (s.a[(0, 0)], -c / m),
        (s.a[(0, 1)], -k),
        (s.a[(1, 0)], 1.0 / m),
        (s.a[(1, 1)], 0.0),
        (s.b[(0, 0)], 1.0),
        (s.b[(1, 0)], 0.0),
        (s.c[(0, 0)], 1.0 / m),
        (s.c[(0, 1)], 0.0),
        (s.d[(0, 0)], 0.0),
    ];
    for (i, (got, want)) in expected.iter().enumerate() {
        // Round-off of a 4th-order difference with h = 1e-3 on a linear map: ~ε·|f|/h.
        assert!(
            (got - want).abs() < 1e-11 * (1.0 + want.abs()),
            "entry {i}: {got} vs {want}"
        );
    }
    // The storage Hessian is diag(1/m, k), and it certifies passivity (KYP).
    let p = storage_hessian(&env, &[0.0, 0.0]).unwrap();
    assert!((p[(0, 0)] - 1.0 / m).abs() < 1e-7 && (p[(1, 1)] - k).abs() < 1e-7 * k);
    let kyp = kyp_certificate(s, &p).unwrap();
    assert!(kyp.verdict.is_pass(), "{kyp}");
    // −2QRQ: the damper's −2c/m² on the momentum.
    assert!(kyp.max_eigenvalue.abs() < 1e-6, "{kyp}");
    let pr = positive_real(s, &PositiveRealOptions::default()).unwrap();
    assert!(pr.verdict.is_pass(), "{pr}");
}

/// A spring behind a 2:1 lever: `H = ½kq²`, `q̇ = 2u`, `y = 2kq` (a correct PH block).
struct GearedSpring {
    ports: Vec<PortSpec>,
}

impl PortHamiltonian for GearedSpring {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn hamiltonian(&self, x: &[f64]) -> f64 {
        0.5 * 10.0 * x[0] * x[0]
    }
    fn gradient(&self, x: &[f64], mut dh: nalgebra::DVectorViewMut<'_, f64>) {
        dh[0] = 10.0 * x[0];
    }
    fn structure(&self, _x: &[f64], mut j: nalgebra::DMatrixViewMut<'_, f64>) {
        j.fill(0.0);
    }
    fn dissipation_matrix(&self, _x: &[f64], mut r: nalgebra::DMatrixViewMut<'_, f64>) {
        r.fill(0.0);
    }
    fn input_matrix(&self, _x: &[f64], mut g: nalgebra::DMatrixViewMut<'_, f64>) {
        g[(0, 0)] = 2.0;
    }
}

#[test]
fn the_kyp_certificate_rejects_a_storage_that_does_not_match_the_outputs() {
    // The block is fine: its own storage Hessian P = k certifies G = 4k/s, while a storage
    // of the wrong scale, P = 2k, does not — the certificate tests the storage, not only G.
    let s = GearedSpring {
        ports: vec![PortSpec::of::<Scalar>("q", 1, Causality::FlowIn)],
    };
    let lin = linearise(&s, &[0.0], &[0.0], 0.0).unwrap();
    let p = storage_hessian(&s, &[0.0]).unwrap();
    assert!(kyp_certificate(&lin.system, &p).unwrap().verdict.is_pass());
    let wrong = mat![[20.0]];
    let r = kyp_certificate(&lin.system, &wrong).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    // G = 4k/s is positive real whatever P one tries: the frequency test says so.
    let pr = positive_real(&lin.system, &PositiveRealOptions::default()).unwrap();
    assert!(pr.verdict.is_pass(), "{pr}");
}

#[test]
fn static_gains_and_bad_sizes() {
    let e =
        LinearSystem::new(mat![[-1.0, 0.0]], mat![[1.0]], mat![[1.0]], mat![[0.0]]).unwrap_err();
    assert!(matches!(
        e,
        VerifyError::NotSquare {
            rows: 1,
            cols: 2,
            ..
        }
    ));
    let empty = faer::Mat::<f64>::zeros(0, 0);
    let g = LinearSystem::new(
        empty.clone(),
        faer::Mat::zeros(0, 2),
        faer::Mat::zeros(2, 0),
        mat![[1.0, 3.0], [-1.0, 2.0]],
    )
    .unwrap();
    // D + Dᵀ = [[2, 2], [2, 4]]: eigenvalues 3 ± √5, the index is (3 − √5)/2.
    let r = positive_real(&g, &PositiveRealOptions::default()).unwrap();
    assert!(
        r.verdict.is_pass() && (r.index - (3.0 - 5f64.sqrt()) / 2.0).abs() < 1e-12,
        "{r}"
    );
    let skew = LinearSystem::new(
        empty,
        faer::Mat::zeros(0, 2),
        faer::Mat::zeros(2, 0),
        mat![[-0.1, 3.0], [-3.0, -0.1]],
    )
    .unwrap();
    let r = positive_real(&skew, &PositiveRealOptions::default()).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let nonsquare = LinearSystem::new(
        mat![[-1.0]],
        mat![[1.0, 0.0]],
        mat![[1.0]],
        mat![[0.0, 0.0]],
    )
    .unwrap();
    assert!(matches!(
        positive_real(&nonsquare, &PositiveRealOptions::default()),
        Err(VerifyError::WrongSize { .. })
    ));
    // An unstable system is a verdict with the mode, not an error.
    let unstable = LinearSystem::new(mat![[0.5]], mat![[1.0]], mat![[1.0]], mat![[1.0]]).unwrap();
    let r = positive_real(&unstable, &PositiveRealOptions::default()).unwrap();
    assert_eq!(r.verdict, Verdict::Violation);
    assert!(
        matches!(r.violation, Some(phorce_verify::lti::LtiViolation::UnstableMode { re, .. }) if re == 0.5)
    );
}

#[test]
fn a_lossless_mimo_system_with_a_non_hermitian_residue_is_caught() {
    // Two integrators with a cross-coupled output: G(s) = [[0, 1], [−1, 0]]/s + [[0, 1], [0, 0]]/s
    // has the residue [[0, 2], [−1, 0]], whose Hermitian part is indefinite: not positive real,
    // and the violation lives at the pole (s = 0), which only the shift makes testable.
    let sys = LinearSystem::new(
        mat![[0.0, 0.0], [0.0, 0.0]],
        mat![[1.0, 0.0], [0.0, 1.0]],
        mat![[0.0, 2.0], [-1.0, 0.0]],
        mat![[0.0, 0.0], [0.0, 0.0]],
    )
    .unwrap();
    let r = positive_real(&sys, &PositiveRealOptions::default()).unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    assert!(r.shift > 0.0 && r.index < -1.0, "{r}");
    // With the symmetric positive definite residue [[2, 1], [1, 1]] (two coupled springs,
    // lossless) it is positive real.
    let ok = LinearSystem::new(
        mat![[0.0, 0.0], [0.0, 0.0]],
        mat![[1.0, 0.0], [0.0, 1.0]],
        mat![[2.0, 1.0], [1.0, 1.0]],
        mat![[0.0, 0.0], [0.0, 0.0]],
    )
    .unwrap();
    let r = positive_real(&ok, &PositiveRealOptions::default()).unwrap();
    assert_eq!(r.verdict, Verdict::Pass, "{r}");
}
