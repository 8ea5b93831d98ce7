//! API properties the composing code relies on: every law and state is `Clone + Send + Sync`
//! (and `Copy`), parameters have documented defaults, and wrong sizes fail with a message
//! that names the argument.

use nalgebra::{DMatrix, DVector, Dyn, Matrix6, OMatrix, U6};
use phorce_control::{
    CartesianImpedance, CartesianImpedanceParams, ConstantDamping, ContactShaping,
    ContactShapingParams, ControlError, CriticalDamping, CriticalDampingParams, DampingScratch,
    ForcePid, ForcePidParams, ForcePidState, ForcePidTerms, ImpedanceWrench, Shaping,
    jacobian_transpose_into,
};

fn assert_block<T: Clone + Send + Sync + 'static>() {}
fn assert_copy<T: Copy>() {}

#[test]
fn laws_and_states_are_clone_send_sync() {
    assert_block::<CartesianImpedance>();
    assert_block::<ConstantDamping>();
    assert_block::<CriticalDamping>();
    assert_block::<ForcePid>();
    assert_block::<ForcePidState>();
    assert_block::<ContactShaping>();
    assert_block::<DampingScratch<Dyn>>();
    assert_block::<DampingScratch<nalgebra::U7>>();
    assert_block::<ControlError>();
    assert_copy::<CartesianImpedanceParams>();
    assert_copy::<CriticalDampingParams>();
    assert_copy::<ForcePidParams>();
    assert_copy::<ContactShapingParams>();
    assert_copy::<ImpedanceWrench>();
    assert_copy::<ForcePidTerms>();
    assert_copy::<Shaping>();
}

#[test]
fn defaults_validate() {
    assert!(CartesianImpedance::try_new(CartesianImpedanceParams::default()).is_ok());
    assert!(CriticalDamping::try_new(CriticalDampingParams::default()).is_ok());
    assert!(ForcePid::try_new(ForcePidParams::default()).is_ok());
    assert!(ContactShaping::try_new(ContactShapingParams::default()).is_ok());
}

#[test]
#[should_panic(expected = "wrong size for mass: expected n = 7 (columns of the Jacobian), got 6")]
fn design_refuses_mismatched_mass() {
    let j = OMatrix::<f64, U6, Dyn>::zeros_generic(U6, Dyn(7));
    let m = DMatrix::<f64>::identity(6, 6);
    let mut scratch = DampingScratch::new(Dyn(7));
    let design = CriticalDamping::try_new(CriticalDampingParams::default()).unwrap();
    let _ = design.design_into(
        &Matrix6::identity(),
        &j,
        &m,
        &mut scratch,
        &mut Matrix6::zeros(),
    );
}

#[test]
#[should_panic(expected = "wrong size for scratch: expected n = 7, got 5")]
fn design_refuses_mismatched_scratch() {
    let j = OMatrix::<f64, U6, Dyn>::zeros_generic(U6, Dyn(7));
    let m = DMatrix::<f64>::identity(7, 7);
    let mut scratch = DampingScratch::new(Dyn(5));
    let design = CriticalDamping::try_new(CriticalDampingParams::default()).unwrap();
    let _ = design.design_into(
        &Matrix6::identity(),
        &j,
        &m,
        &mut scratch,
        &mut Matrix6::zeros(),
    );
}

#[test]
#[should_panic(expected = "wrong size for out: expected n = 7 (columns of the Jacobian), got 3")]
fn torque_map_refuses_mismatched_output() {
    let j = OMatrix::<f64, U6, Dyn>::zeros_generic(U6, Dyn(7));
    let mut tau = DVector::zeros(3);
    jacobian_transpose_into(&j, &nalgebra::Vector6::zeros(), &mut tau);
}
