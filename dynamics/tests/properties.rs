//! Internal cross-checks of the algorithms as property tests (fixed seeds):
//! RNEA = M q̈ + C q̇ + g, ABA inverts RNEA, J equals finite differences of forward kinematics,
//! `J̇q̇` equals the finite difference of `J q̇`, `½q̇ᵀMq̇` equals the kinetic energy,
//! `Ṁ = C + Cᵀ` (so `Ṁ − 2C` is skew), M symmetric positive definite, `g = ∂V/∂q`,
//! `∂g/∂q` equals finite differences of `g`.
//!
//! Each property runs on the Panda as `Const<7>` and on the branching tree (revolute,
//! continuous, prismatic, fixed joints, two branches) as `Dyn`.

use nalgebra::{Const, DefaultAllocator, Dim, Dyn, Matrix3, OMatrix, OVector, U1, Vector3};
use phorce_dynamics::{
    JointAllocator, RobotData, RobotModel, algorithms as alg, algorithms::ReferenceFrame,
    cholesky_in_place, urdf,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::sync::LazyLock;

fn fixture(name: &str) -> String {
    format!("{}/tests/fixtures/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
}

static PANDA: LazyLock<RobotModel<Const<7>>> =
    LazyLock::new(|| urdf::load_file(fixture("panda_arm_fingers_fixed.urdf")).unwrap());
static BRANCHING: LazyLock<RobotModel<Dyn>> =
    LazyLock::new(|| urdf::load_file(fixture("branching.urdf")).unwrap());

const PANDA_TCP: &str = "panda_hand_tcp";
const BRANCHING_TCP: &str = "tcp";

fn vec_of<D: Dim>(model: &RobotModel<D>, x: &[f64]) -> OVector<f64, D>
where
    DefaultAllocator: JointAllocator<D>,
{
    OVector::<f64, D>::from_iterator_generic(model.dim(), U1, x.iter().copied().take(model.nv()))
}

fn config() -> Config {
    Config {
        cases: 128,
        rng_seed: RngSeed::Fixed(0x5eed_0003),
        ..Config::default()
    }
}

fn scale<D: Dim>(m: &OMatrix<f64, D, D>) -> f64
where
    DefaultAllocator: JointAllocator<D>,
{
    m.abs().max().max(1.0)
}

fn rnea_matches_mass_coriolis_gravity<D: Dim>(
    model: &RobotModel<D>,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<(), TestCaseError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let (q, v, a) = (vec_of(model, q), vec_of(model, v), vec_of(model, a));
    let mut data = RobotData::new(model);
    let tau = alg::rnea(model, &mut data, &q, &v, &a).unwrap().clone();
    let m = alg::crba(model, &mut data, &q).unwrap().clone();
    let c = alg::coriolis_matrix(model, &mut data, &q, &v)
        .unwrap()
        .clone();
    let g = alg::gravity(model, &mut data, &q).unwrap().clone();
    let nle = alg::nonlinear_effects(model, &mut data, &q, &v)
        .unwrap()
        .clone();
    let rebuilt = &m * &a + &c * &v + &g;
    let tol = 1e-10 * tau.abs().max().max(1.0);
    prop_assert!(
        (&rebuilt - &tau).abs().max() < tol,
        "M a + C v + g = {rebuilt}, rnea = {tau}"
    );
    prop_assert!((&nle - (&c * &v + &g)).abs().max() < tol);
    Ok(())
}

fn aba_inverts_rnea<D: Dim>(
    model: &RobotModel<D>,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<(), TestCaseError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let (q, v, a) = (vec_of(model, q), vec_of(model, v), vec_of(model, a));
    let mut data = RobotData::new(model);
    let tau = alg::rnea(model, &mut data, &q, &v, &a).unwrap().clone();
    let ddq = alg::aba(model, &mut data, &q, &v, &tau).unwrap().clone();
    prop_assert!(
        (&ddq - &a).abs().max() < 1e-8 * a.abs().max().max(1.0),
        "aba(rnea(a)) = {ddq}, a = {a}"
    );
    // And through the mass matrix: M ddq = tau - nle.
    let m = alg::crba(model, &mut data, &q).unwrap().clone();
    let nle = alg::nonlinear_effects(model, &mut data, &q, &v)
        .unwrap()
        .clone();
    prop_assert!((&m * &ddq - (&tau - &nle)).abs().max() < 1e-9 * tau.abs().max().max(1.0));
    Ok(())
}

/// Rotation vector of a small rotation: `vee((R − Rᵀ)/2)` (error O(|θ|³)).
fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5
}

fn jacobian_matches_finite_differences<D: Dim>(
    model: &RobotModel<D>,
    frame: &str,
    q: &[f64],
) -> Result<(), TestCaseError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let fid = model.frame_id(frame).unwrap();
    let q = vec_of(model, q);
    let mut data = RobotData::new(model);
    let j = alg::frame_jacobian(model, &mut data, &q, fid, ReferenceFrame::WorldAligned)
        .unwrap()
        .clone();
    let jl = alg::frame_jacobian(model, &mut data, &q, fid, ReferenceFrame::Local)
        .unwrap()
        .clone();
    alg::forward_kinematics(model, &mut data, &q).unwrap();
    let rt = data.frame_placement(fid).rotation.transpose();
    let h = 1e-6;
    for i in 0..model.nv() {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += h;
        qm[i] -= h;
        alg::forward_kinematics(model, &mut data, &qp).unwrap();
        let xp = *data.frame_placement(fid);
        alg::forward_kinematics(model, &mut data, &qm).unwrap();
        let xm = *data.frame_placement(fid);
        let lin = (xp.translation - xm.translation) / (2.0 * h);
        let ang = rotation_log(&(xp.rotation * xm.rotation.transpose())) / (2.0 * h);
        for r in 0..3 {
            prop_assert!(
                (j[(r, i)] - lin[r]).abs() < 1e-7,
                "J lin [{r},{i}] {} vs fd {}",
                j[(r, i)],
                lin[r]
            );
            prop_assert!(
                (j[(r + 3, i)] - ang[r]).abs() < 1e-7,
                "J ang [{r},{i}] {} vs fd {}",
                j[(r + 3, i)],
                ang[r]
            );
        }
        let col_lin = rt * Vector3::new(j[(0, i)], j[(1, i)], j[(2, i)]);
        let col_ang = rt * Vector3::new(j[(3, i)], j[(4, i)], j[(5, i)]);
        for r in 0..3 {
            prop_assert!((jl[(r, i)] - col_lin[r]).abs() < 1e-12);
            prop_assert!((jl[(r + 3, i)] - col_ang[r]).abs() < 1e-12);
        }
    }
    Ok(())
}

fn jdot_v_matches_finite_differences<D: Dim>(
    model: &RobotModel<D>,
    frame: &str,
    q: &[f64],
    v: &[f64],
) -> Result<(), TestCaseError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let fid = model.frame_id(frame).unwrap();
    let (q, v) = (vec_of(model, q), vec_of(model, v));
    let mut data = RobotData::new(model);
    let h = 1e-6;
    for rf in [ReferenceFrame::WorldAligned, ReferenceFrame::Local] {
        let jdv = alg::frame_jacobian_time_variation(model, &mut data, &q, &v, fid, rf).unwrap();
        let jp = alg::frame_jacobian(model, &mut data, &(&q + &v * h), fid, rf)
            .unwrap()
            .clone();
        let jm = alg::frame_jacobian(model, &mut data, &(&q - &v * h), fid, rf)
            .unwrap()
            .clone();
        let fd = (jp - jm) / (2.0 * h) * &v;
        let tol = 1e-6 * fd.abs().max().max(1.0);
        prop_assert!(
            (jdv - fd).abs().max() < tol,
            "{rf:?}: Jdot v = {jdv}, fd = {fd}"
        );
    }
    Ok(())
}

fn energy_mass_and_skew<D: Dim>(
    model: &RobotModel<D>,
    q: &[f64],
    v: &[f64],
) -> Result<(), TestCaseError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let (q, v) = (vec_of(model, q), vec_of(model, v));
    let mut data = RobotData::new(model);
    let m = alg::crba(model, &mut data, &q).unwrap().clone();
    // Symmetric positive definite.
    prop_assert_eq!(&m, &m.transpose());
    let mut l = m.clone();
    prop_assert!(
        cholesky_in_place(&mut l).is_ok(),
        "M not positive definite: {}",
        m
    );
    // Kinetic energy.
    let t = alg::kinetic_energy(model, &mut data, &q, &v).unwrap();
    let quad = 0.5 * v.dot(&(&m * &v));
    prop_assert!(
        (t - quad).abs() < 1e-11 * quad.abs().max(1.0),
        "T = {t}, ½vᵀMv = {quad}"
    );
    // Ṁ = C + Cᵀ, by central differences along v.
    let h = 1e-6;
    let mp = alg::crba(model, &mut data, &(&q + &v * h)).unwrap().clone();
    let mm = alg::crba(model, &mut data, &(&q - &v * h)).unwrap().clone();
    let mdot = (mp - mm) / (2.0 * h);
    let c = alg::coriolis_matrix(model, &mut data, &q, &v)
        .unwrap()
        .clone();
    let tol = 1e-6 * scale(&mdot);
    let skew = &mdot - &c * 2.0;
    prop_assert!(
        (&skew + skew.transpose()).abs().max() < 2.0 * tol,
        "Mdot - 2C not skew"
    );
    prop_assert!((&mdot - &c - c.transpose()).abs().max() < tol);
    Ok(())
}

fn gravity_is_potential_gradient<D: Dim>(
    model: &RobotModel<D>,
    q: &[f64],
) -> Result<(), TestCaseError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let q = vec_of(model, q);
    let mut data = RobotData::new(model);
    let g = alg::gravity(model, &mut data, &q).unwrap().clone();
    let dg = alg::gravity_derivative(model, &mut data, &q)
        .unwrap()
        .clone();
    prop_assert!((&dg - dg.transpose()).abs().max() < 1e-12 * scale(&dg));
    let h = 1e-6;
    for i in 0..model.nv() {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += h;
        qm[i] -= h;
        let vp = alg::potential_energy(model, &mut data, &qp).unwrap();
        let vm = alg::potential_energy(model, &mut data, &qm).unwrap();
        let fd = (vp - vm) / (2.0 * h);
        prop_assert!(
            (g[i] - fd).abs() < 1e-6 * g.abs().max().max(1.0),
            "g[{i}] = {} vs dV/dq {fd}",
            g[i]
        );
        let gp = alg::gravity(model, &mut data, &qp).unwrap().clone();
        let gm = alg::gravity(model, &mut data, &qm).unwrap().clone();
        let col = (gp - gm) / (2.0 * h);
        for r in 0..model.nv() {
            prop_assert!(
                (dg[(r, i)] - col[r]).abs() < 1e-6 * scale(&dg),
                "dg/dq[{r},{i}] = {} vs fd {}",
                dg[(r, i)],
                col[r]
            );
        }
    }
    Ok(())
}

fn angles(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-3.0..3.0f64, n)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn rnea_equals_m_qdd_plus_c_qd_plus_g(q in angles(7), v in angles(7), a in angles(7)) {
        rnea_matches_mass_coriolis_gravity(&*PANDA, &q, &v, &a)?;
        rnea_matches_mass_coriolis_gravity(&*BRANCHING, &q, &v, &a)?;
    }

    #[test]
    fn aba_inverts_rnea_on_both_models(q in angles(7), v in angles(7), a in angles(7)) {
        aba_inverts_rnea(&*PANDA, &q, &v, &a)?;
        aba_inverts_rnea(&*BRANCHING, &q, &v, &a)?;
    }

    #[test]
    fn jacobian_equals_fk_finite_differences(q in angles(7)) {
        jacobian_matches_finite_differences(&*PANDA, PANDA_TCP, &q)?;
        jacobian_matches_finite_differences(&*BRANCHING, BRANCHING_TCP, &q)?;
        jacobian_matches_finite_differences(&*BRANCHING, "link3b", &q)?;
    }

    #[test]
    fn jdot_v_equals_finite_differences(q in angles(7), v in angles(7)) {
        jdot_v_matches_finite_differences(&*PANDA, PANDA_TCP, &q, &v)?;
        jdot_v_matches_finite_differences(&*BRANCHING, BRANCHING_TCP, &q, &v)?;
    }

    #[test]
    fn kinetic_energy_mass_matrix_spd_and_mdot_minus_2c_skew(q in angles(7), v in angles(7)) {
        energy_mass_and_skew(&*PANDA, &q, &v)?;
        energy_mass_and_skew(&*BRANCHING, &q, &v)?;
    }

    #[test]
    fn gravity_is_gradient_of_potential_and_its_derivative_matches(q in angles(7)) {
        gravity_is_potential_gradient(&*PANDA, &q)?;
        gravity_is_potential_gradient(&*BRANCHING, &q)?;
    }
}

#[test]
fn const_and_dyn_give_identical_results() {
    let dyn_model = PANDA.to_dyn();
    let mut dc = RobotData::new(&*PANDA);
    let mut dd = RobotData::new(&dyn_model);
    let x = [0.3, -0.7, 1.1, -1.9, 0.4, 1.3, -0.2];
    let (qc, qd) = (vec_of(&*PANDA, &x), vec_of(&dyn_model, &x));
    let mc = *alg::crba(&*PANDA, &mut dc, &qc).unwrap();
    let md = alg::crba(&dyn_model, &mut dd, &qd).unwrap().clone();
    assert_eq!(mc.as_slice(), md.as_slice());
    let cc = *alg::coriolis_matrix(&*PANDA, &mut dc, &qc, &qc).unwrap();
    let cd = alg::coriolis_matrix(&dyn_model, &mut dd, &qd, &qd)
        .unwrap()
        .clone();
    assert_eq!(cc.as_slice(), cd.as_slice());
}

#[test]
fn unactuated_robot_conserves_energy() {
    // RK4 on q̈ = ABA(q, q̇, 0): T + V must stay constant (no damping, no input).
    let model = &*PANDA;
    let mut data = RobotData::new(model);
    let mut q = vec_of(model, &[0.3, -0.5, 0.8, -1.9, 0.2, 1.4, -0.6]);
    let mut v = vec_of(model, &[0.5, -0.3, 0.2, 0.4, -0.6, 0.3, 0.8]);
    let zero = vec_of(model, &[0.0; 7]);
    let energy = |q: &OVector<f64, Const<7>>,
                  v: &OVector<f64, Const<7>>,
                  d: &mut RobotData<Const<7>>| {
        alg::kinetic_energy(model, d, q, v).unwrap() + alg::potential_energy(model, d, q).unwrap()
    };
    let e0 = energy(&q, &v, &mut data);
    let dt = 2.5e-4;
    for _ in 0..2000 {
        let mut acc = |q: &OVector<f64, Const<7>>, v: &OVector<f64, Const<7>>| {
            *alg::aba(model, &mut data, q, v, &zero).unwrap()
        };
        let (k1q, k1v) = (v, acc(&q, &v));
        let (k2q, k2v) = (
            v + k1v * (dt / 2.0),
            acc(&(q + k1q * (dt / 2.0)), &(v + k1v * (dt / 2.0))),
        );
        let (k3q, k3v) = (
            v + k2v * (dt / 2.0),
            acc(&(q + k2q * (dt / 2.0)), &(v + k2v * (dt / 2.0))),
        );
        let (k4q, k4v) = (v + k3v * dt, acc(&(q + k3q * dt), &(v + k3v * dt)));
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
    }
    let e1 = energy(&q, &v, &mut data);
    assert!(
        (e1 - e0).abs() < 1e-8 * e0.abs().max(1.0),
        "energy drift {e0} -> {e1}"
    );
}

#[test]
fn models_and_data_are_send_sync_clone() {
    fn check<T: Send + Sync + Clone>() {}
    check::<RobotModel<Const<7>>>();
    check::<RobotModel<Dyn>>();
    check::<RobotData<Const<7>>>();
    check::<RobotData<Dyn>>();
    check::<phorce_dynamics::FlexibleJointModel<Dyn>>();
}
