//! Structural audits of a real 7-DOF model (the LWR-III-like arm of `models/lwr3.urdf`):
//! `M(q) ≻ 0` and `Ṁ − 2C` skew hold for phorce-dynamics' CRBA and Coriolis matrix on random
//! joint states within the limits; a Coriolis matrix that gives the right Coriolis torque but
//! is not Christoffel-consistent fails with a counterexample.

use nalgebra::{DMatrix, DVector, Dyn};
use phorce_dynamics::{RobotData, RobotModel, algorithms, urdf};
use phorce_verify::Verdict;
use phorce_verify::strategies::{JointLimits, joint_state};
use phorce_verify::structural::{coriolis_skew, mass_matrix, mdot_minus_2c_skew, sweep};
use std::cell::RefCell;

fn lwr3() -> RobotModel<Dyn> {
    urdf::load_file::<Dyn>(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf")).unwrap()
}

fn limits(model: &RobotModel<Dyn>) -> JointLimits {
    JointLimits::from_model(model, core::f64::consts::PI, 2.0).unwrap()
}

#[test]
fn lwr3_mass_matrix_and_coriolis_pass_on_random_states() {
    let model = lwr3();
    let data = RefCell::new(RobotData::new(&model));
    let lim = limits(&model);
    let m = sweep(joint_state(&lim), 24, 9, |s| {
        mass_matrix(&model, &mut data.borrow_mut(), &s.q)
    })
    .unwrap();
    assert!(m.verdict.is_pass(), "{m}");
    let c = sweep(joint_state(&lim), 24, 9, |s| {
        coriolis_skew(&model, &mut data.borrow_mut(), &s.q, &s.v)
    })
    .unwrap();
    assert!(c.verdict.is_pass(), "{c}");
    assert_eq!(c.cases, 24);
}

/// `C_bad = c(q, q̇) q̇ᵀ/‖q̇‖²`: it reproduces the Coriolis torque `C_bad q̇ = C q̇`, so a
/// simulation would not notice, but it is not a factorisation with `Ṁ = C + Cᵀ`.
fn rank_one_coriolis(
    model: &RobotModel<Dyn>,
    data: &mut RobotData<Dyn>,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> DMatrix<f64> {
    let c = algorithms::coriolis_matrix(model, data, q, v)
        .unwrap()
        .clone();
    let cv = &c * v;
    let vv = v.norm_squared().max(f64::MIN_POSITIVE);
    &cv * v.transpose() / vv
}

#[test]
fn a_coriolis_matrix_that_breaks_skew_symmetry_is_caught() {
    let model = lwr3();
    let data = RefCell::new(RobotData::new(&model));
    let lim = limits(&model);
    let r = sweep(joint_state(&lim), 24, 9, |s| {
        let mut d = data.borrow_mut();
        let bad = rank_one_coriolis(&model, &mut d, &s.q, &s.v);
        // Same Coriolis torque as the correct matrix (so only the structural audit sees it).
        let good = algorithms::coriolis_matrix(&model, &mut d, &s.q, &s.v)
            .unwrap()
            .clone();
        assert!((&bad * &s.v - &good * &s.v).amax() <= 1e-9 * (1.0 + (&good * &s.v).amax()));
        mdot_minus_2c_skew(
            |q, out| {
                *out = algorithms::crba(&model, &mut d, q)?.clone();
                Ok(())
            },
            &bad,
            &s.q,
            &s.v,
        )
    })
    .unwrap();
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let (state, rep) = r.counterexample.unwrap();
    assert!(rep.asymmetry > 1e3 * rep.tolerance, "{rep}");
    assert!(lim.contains(state.q.as_slice(), state.v.as_slice()));

    // A perturbation that is just a symmetric matrix proportional to |q̇| is caught too, and
    // the unperturbed matrix passes through the same function.
    let s = phorce_verify::strategies::JointState {
        q: DVector::from_vec(vec![0.1, 0.4, -0.3, -1.2, 0.5, 0.9, -0.2]),
        v: DVector::from_vec(vec![0.5, -1.0, 0.3, 0.8, -0.6, 1.1, 0.2]),
    };
    let mut d = data.borrow_mut();
    let good = algorithms::coriolis_matrix(&model, &mut d, &s.q, &s.v)
        .unwrap()
        .clone();
    let mut mass = |q: &DVector<f64>, out: &mut DMatrix<f64>| {
        *out = algorithms::crba(&model, &mut d, q)?.clone();
        Ok(())
    };
    let ok = mdot_minus_2c_skew(&mut mass, &good, &s.q, &s.v).unwrap();
    assert!(ok.verdict.is_pass(), "{ok}");
    let perturbed = &good + DMatrix::identity(7, 7) * (1e-3 * s.v.norm());
    let bad = mdot_minus_2c_skew(&mut mass, &perturbed, &s.q, &s.v).unwrap();
    assert!(bad.verdict.is_violation(), "{bad}");
    assert!((bad.asymmetry - 4e-3 * s.v.norm()).abs() < 1e-6, "{bad}");
}
