//! The shipped LWR-III-like model (`models/lwr3.urdf`) and the flexible-joint model on it.

use nalgebra::{
    Const, DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector, SVector, U1, Vector3,
};
use phorce_dynamics::{
    DynamicsError, FixedPointOptions, FlexibleJointModel, JointAllocator, RobotData, RobotModel,
    algorithms as alg, urdf,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn models_dir() -> String {
    format!("{}/../models", env!("CARGO_MANIFEST_DIR"))
}

fn lwr3<D: Dim>() -> RobotModel<D> {
    urdf::load_file(format!("{}/lwr3.urdf", models_dir())).unwrap()
}

fn flexible<D: Dim>() -> FlexibleJointModel<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    let json = std::fs::read_to_string(format!("{}/lwr3_flexible.json", models_dir())).unwrap();
    FlexibleJointModel::from_json_str(lwr3(), &json).unwrap()
}

fn q0() -> SVector<f64, 7> {
    SVector::<f64, 7>::from([0.0, 0.0, 0.0, -90.0, 0.0, 90.0, 0.0]).map(f64::to_radians)
}

#[test]
fn end_effector_is_at_the_papers_p0_at_q0() {
    let model = lwr3::<Const<7>>();
    assert_eq!(model.nv(), 7);
    let names: Vec<&str> = model.joint_names().collect();
    assert_eq!(
        names,
        (1..=7)
            .map(|i| format!("lwr3_joint_{i}"))
            .collect::<Vec<_>>()
    );
    let ee = model.frame_id("lwr3_ee").unwrap();
    let mut data = RobotData::new(&model);
    alg::forward_kinematics(&model, &mut data, &q0()).unwrap();
    let p = data.frame_placement(ee).translation;
    assert!(
        (p - Vector3::new(-0.39, 0.0, 0.71)).norm() < 1e-12,
        "p(q0) = {p}"
    );
    // The flange points down at q0, 0.078 m below the wrist centre.
    let flange = data
        .frame_placement(model.frame_id("lwr3_link_7").unwrap())
        .translation;
    assert!(
        (flange - Vector3::new(-0.39, 0.0, 0.632)).norm() < 1e-12,
        "flange(q0) = {flange}"
    );
    let z = data.frame_placement(ee).rotation.column(2).into_owned();
    assert!((z - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    // Mass of the moving links (the base link is fixed to the world).
    assert!(
        (model.total_mass() - 12.4147).abs() < 1e-3,
        "mass {}",
        model.total_mass()
    );
}

#[test]
fn flexible_parameters_load_and_are_checked() {
    let flex = flexible::<Const<7>>();
    assert_eq!(flex.stiffness()[0], 15000.0);
    assert_eq!(flex.motor_inertia()[6], 0.2);
    assert!(flex.damping().is_some());
    let bad = r#"{"joints": [{"name": "lwr3_joint_1", "stiffness": 1.0, "motor_inertia": 1.0}]}"#;
    let err = FlexibleJointModel::from_json_str(lwr3::<Dyn>(), bad).unwrap_err();
    assert!(
        err.to_string()
            .contains("no parameters for joint `lwr3_joint_2`"),
        "{err}"
    );
    let k = DVector::from_element(7, 1.0e4);
    let mut b = DVector::from_element(7, 0.3);
    b[3] = -1.0;
    let err = FlexibleJointModel::try_new(lwr3::<Dyn>(), k.clone(), b).unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid motor_inertia[3] = -1: must be finite and positive"
    );
    let err =
        FlexibleJointModel::try_new(lwr3::<Dyn>(), k, DVector::from_element(6, 0.3)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "wrong size for motor_inertia: expected nv = 7, got 6"
    );
}

fn check_static_equivalent<D: Dim>(
    flex: &FlexibleJointModel<D>,
    theta: &[f64],
) -> Result<(), TestCaseError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let model = flex.rigid();
    let dim = model.dim();
    let theta = OVector::<f64, D>::from_iterator_generic(dim, U1, theta.iter().copied());
    let mut data = RobotData::new(model);
    let mut q_bar = OVector::<f64, D>::zeros_generic(dim, U1);
    let report = flex
        .static_equivalent(&mut data, &theta, &mut q_bar, FixedPointOptions::default())
        .unwrap();
    prop_assert!(report.iterations < 20, "{report:?}");
    let mut zeta = OVector::<f64, D>::zeros_generic(dim, U1);
    flex.zeta_into(&mut data, &q_bar, &mut zeta).unwrap();
    let residual = (&zeta - &theta).abs().max();
    prop_assert!(residual <= 1e-12, "|ζ(q̄) − θ| = {residual:e}");
    // K(θ − q̄) = g(q̄): the springs hold the links against gravity.
    let mut tau_j = OVector::<f64, D>::zeros_generic(dim, U1);
    flex.joint_torque_into(&q_bar, &theta, &mut tau_j);
    let g = alg::gravity(model, &mut data, &q_bar).unwrap();
    prop_assert!((&tau_j - g).abs().max() < 1e-7);
    // ∂q̄/∂θ against central differences of q̄(θ).
    let mut jac = OMatrix::<f64, D, D>::zeros_generic(dim, dim);
    flex.static_equivalent_jacobian_into(&mut data, &q_bar, &mut jac)
        .unwrap();
    let h = 1e-6;
    for j in 0..model.nv() {
        let (mut tp, mut tm) = (theta.clone(), theta.clone());
        tp[j] += h;
        tm[j] -= h;
        let (mut qp, mut qm) = (q_bar.clone(), q_bar.clone());
        flex.static_equivalent(&mut data, &tp, &mut qp, FixedPointOptions::default())
            .unwrap();
        flex.static_equivalent(&mut data, &tm, &mut qm, FixedPointOptions::default())
            .unwrap();
        let col = (qp - qm) / (2.0 * h);
        for i in 0..model.nv() {
            prop_assert!(
                (jac[(i, j)] - col[i]).abs() < 1e-7,
                "dq̄/dθ[{i},{j}] = {} vs fd {}",
                jac[(i, j)],
                col[i]
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(Config { cases: 64, rng_seed: RngSeed::Fixed(0x1e_3003), ..Config::default() })]

    #[test]
    fn static_equivalent_solves_zeta_to_1e12_const_and_dyn(theta in prop::collection::vec(-2.9..2.9f64, 7)) {
        check_static_equivalent(&flexible::<Const<7>>(), &theta)?;
        check_static_equivalent(&flexible::<Dyn>(), &theta)?;
    }
}

#[test]
fn too_soft_joints_give_a_typed_error() {
    // K = 1 N m/rad cannot hold a 12 kg arm: the map q ← θ − K⁻¹g(q) does not contract.
    let model = lwr3::<Dyn>();
    let flex = FlexibleJointModel::try_new(
        model.clone(),
        DVector::from_element(7, 1.0),
        DVector::from_element(7, 0.3),
    )
    .unwrap();
    let mut data = RobotData::new(&model);
    let theta = DVector::from_column_slice(q0().as_slice()) + DVector::from_element(7, 0.3);
    let mut q_bar = DVector::zeros(7);
    let err = flex
        .static_equivalent(&mut data, &theta, &mut q_bar, FixedPointOptions::default())
        .unwrap_err();
    assert!(
        matches!(
            err,
            DynamicsError::NotContracting { .. } | DynamicsError::NotConverged { .. }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("static equivalent"), "{err}");
    // With the shipped stiffness it converges from the same θ.
    let flex = flexible::<Dyn>();
    let report = flex
        .static_equivalent(&mut data, &theta, &mut q_bar, FixedPointOptions::default())
        .unwrap();
    assert!(report.contraction < 0.05, "{report:?}");
    let mut jac = DMatrix::zeros(7, 7);
    flex.static_equivalent_jacobian_into(&mut data, &q_bar, &mut jac)
        .unwrap();
    assert!((jac - DMatrix::identity(7, 7)).abs().max() < 0.05);
}

#[test]
fn warm_start_needs_fewer_iterations() {
    let flex = flexible::<Const<7>>();
    let mut data = RobotData::new(flex.rigid());
    let theta = q0();
    let mut q_bar = SVector::<f64, 7>::zeros();
    let cold = flex
        .static_equivalent(&mut data, &theta, &mut q_bar, FixedPointOptions::default())
        .unwrap();
    let theta2 = theta + SVector::<f64, 7>::from_element(1e-4);
    let warm_options = FixedPointOptions {
        warm_start: true,
        ..FixedPointOptions::default()
    };
    let warm = flex
        .static_equivalent(&mut data, &theta2, &mut q_bar, warm_options)
        .unwrap();
    assert!(
        warm.iterations < cold.iterations,
        "warm {warm:?} cold {cold:?}"
    );
    let mut check = SVector::<f64, 7>::zeros();
    flex.static_equivalent(&mut data, &theta2, &mut check, FixedPointOptions::default())
        .unwrap();
    assert!((check - q_bar).abs().max() < 1e-13);
}

#[test]
fn spring_and_motor_energy() {
    let flex = flexible::<Const<7>>();
    let q = SVector::<f64, 7>::zeros();
    let theta = SVector::<f64, 7>::from_element(0.01);
    let e = flex.spring_energy(&q, &theta);
    let expected: f64 = flex.stiffness().iter().map(|k| 0.5 * k * 1e-4).sum();
    assert!((e - expected).abs() < 1e-12);
    let t = flex.motor_kinetic_energy(&theta);
    assert!(
        (t - flex
            .motor_inertia()
            .iter()
            .map(|b| 0.5 * b * 1e-4)
            .sum::<f64>())
        .abs()
            < 1e-15
    );
}
