//! Passivity of the paper's block IV (motor + force/impedance controller + tank, Sec. III-E)
//! for random states, wrenches and gains on the flexible-joint `lwr3`, and of its rigid
//! analogue with respect to the robot port; and the failure of the same check without the
//! tank (Sec. III-C): proptest must find a counterexample.
//!
//! # The inequality
//! With the motor dynamics `B θ̈ = τ_m − τ_J` (eq. (3)), the storage of block IV is
//! `S = ½θ̇ᵀBθ̇ + S_I(x(θ)) + T(x_t) − U(θ)`, where `∇U = g(q̄(θ))` is the potential of the
//! gravity compensation (which combines with the plant's gravity and joint-spring potentials
//! into a function bounded below; Ott 2008). Then
//!
//! ```text
//! Ṡ + θ̇ᵀτ_J = θ̇ᵀ(τ_m − g(q̄)) + dS_I/dt + x_t ẋ_t  ≤  0        (eq. (20))
//! ```
//!
//! is what the test checks, with `dS_I/dt` by a central difference of the impedance storage
//! along `θ̇` — independent of the controller's own gradient, so the exactness of
//! `J_θ = J(q̄) ∂q̄/∂θ` is tested too. For the rigid robot `θ ≡ q` and `U = V_g(q)`.
//!
//! # Tolerance
//! The central difference with step `ε = 1e-6` has truncation error `≈ ε² |d³S_I/dε³| / 6`
//! (below 1e-9 W here) and round-off `≈ 1e-16 |S_I| / ε` (below 1e-8 W for `S_I < 50 J`);
//! the static equivalent converges to 1e-14 rad. The check allows `1e-6 (1 + Σ|terms|)` W.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Const, Isometry3, SVector, Translation3, UnitQuaternion, Vector3, Vector6};
use phorce_control::{
    ContinuousInput, ControlledRobot, CriticalDampingParams, DampingParams, ForcePidParams,
    Reference, UnifiedController, UnifiedParams, UnifiedState, Variant, VelocityMode,
};
use phorce_dynamics::{FlexibleJointModel, RobotData, RobotModel, algorithms, urdf};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestError, TestRunner};

type V7 = SVector<f64, 7>;

fn lwr3() -> RobotModel<Const<7>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf");
    urdf::load_file::<Const<7>>(path).expect("models/lwr3.urdf loads")
}

fn lwr3_flexible() -> FlexibleJointModel<Const<7>> {
    let json = include_str!("../../models/lwr3_flexible.json");
    FlexibleJointModel::from_json_str(lwr3(), json).expect("lwr3_flexible.json loads")
}

const Q0: [f64; 7] = [0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0];

/// A random case: state of block IV, measurement, reference and gains.
#[derive(Clone, Debug)]
struct Case {
    theta: V7,
    theta_dot: V7,
    wrench: Vector6<f64>,
    wrench_rate: Vector6<f64>,
    integral: Vector6<f64>,
    x_t: f64,
    setpoint_offset: Vector3<f64>,
    setpoint_rotation: Vector3<f64>,
    desired: Vector6<f64>,
    gains: (f64, f64, f64),
    stiffness: (f64, f64),
}

fn v7(scale: f64) -> impl Strategy<Value = V7> {
    prop::array::uniform7(-scale..scale).prop_map(V7::from)
}

fn v6(scale: f64) -> impl Strategy<Value = Vector6<f64>> {
    prop::array::uniform6(-scale..scale).prop_map(Vector6::from)
}

fn v3(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-scale..scale).prop_map(Vector3::from)
}

fn case() -> impl Strategy<Value = Case> {
    (
        (v7(0.4), v7(0.8), v6(30.0), v6(200.0), v6(0.5), 0.02..4.0f64),
        (v3(0.2), v3(0.5), v6(15.0)),
        ((0.0..10.0f64), (0.0..1.0f64), (0.0..40.0f64)),
        ((100.0..3000.0f64), (10.0..300.0f64)),
    )
        .prop_map(
            |((t, td, w, wr, hi, xt), (so, sr, fd), gains, stiffness)| Case {
                theta: V7::from(Q0) + t,
                theta_dot: td,
                wrench: w,
                wrench_rate: wr,
                integral: hi,
                x_t: xt,
                setpoint_offset: so,
                setpoint_rotation: sr,
                desired: fd,
                gains,
                stiffness,
            },
        )
}

fn controller(
    robot: ControlledRobot<Const<7>>,
    variant: Variant,
    c: &Case,
) -> UnifiedController<Const<7>> {
    let mut p = UnifiedParams {
        variant,
        damping: DampingParams::Critical(CriticalDampingParams::default()),
        velocity: VelocityMode::Exact,
        force: ForcePidParams {
            proportional: Vector6::repeat(c.gains.0),
            derivative: Vector6::repeat(c.gains.1),
            integral: Vector6::repeat(c.gains.2),
            ..ForcePidParams::default()
        },
        ..UnifiedParams::default()
    };
    p.impedance.translational_stiffness = nalgebra::Matrix3::from_diagonal_element(c.stiffness.0);
    p.impedance.rotational_stiffness = nalgebra::Matrix3::from_diagonal_element(c.stiffness.1);
    p.tank.upper_limit = 10.0;
    p.tank.initial_energy = 1.0;
    UnifiedController::try_new(robot, "lwr3_ee", p).expect("valid parameters")
}

/// `θ̇ᵀ(τ_m − g(q̄)) + dS_I/dt + x_t ẋ_t` and the sum of the magnitudes of its terms.
fn block_iv_balance(ctrl: &UnifiedController<Const<7>>, c: &Case) -> (f64, f64) {
    let mut ws = UnifiedState::new(ctrl);
    // The set-point: near the end effector's pose at θ.
    let model = ctrl.robot().rigid();
    let mut data = RobotData::new(model);
    algorithms::forward_kinematics(model, &mut data, &c.theta).unwrap();
    let x = data.frame_placement(ctrl.frame());
    let setpoint = Isometry3::from_parts(
        Translation3::from(x.translation + c.setpoint_offset),
        UnitQuaternion::from_scaled_axis(c.setpoint_rotation)
            * UnitQuaternion::from_matrix(&x.rotation),
    );
    let reference = Reference::constant(setpoint, c.desired);
    let eval = |ws: &mut UnifiedState<Const<7>>, theta: &V7, tau: &mut V7| {
        ctrl.evaluate_continuous(
            ws,
            &ContinuousInput {
                position: theta,
                velocity: &c.theta_dot,
                wrench: c.wrench,
                wrench_rate: c.wrench_rate,
                integral: c.integral,
                tank_state: c.x_t,
                reference,
            },
            tau,
        )
    };
    let mut tau = V7::zeros();
    let out = eval(&mut ws, &c.theta, &mut tau);
    assert!(out.fault.is_none(), "{:?}", out.fault);
    // g(q̄(θ)) from the dynamics crate directly.
    let g = match ctrl.robot() {
        ControlledRobot::Flexible(f) => {
            let mut q_bar = V7::zeros();
            f.static_equivalent(&mut data, &c.theta, &mut q_bar, Default::default())
                .unwrap();
            *algorithms::gravity(model, &mut data, &q_bar).unwrap()
        }
        ControlledRobot::Rigid(_) | ControlledRobot::RigidWithArmature(_) => {
            *algorithms::gravity(model, &mut data, &c.theta).unwrap()
        }
    };
    let eps = 1e-6;
    let mut tmp = V7::zeros();
    let s_plus = eval(&mut ws, &(c.theta + c.theta_dot * eps), &mut tmp).impedance_storage;
    let s_minus = eval(&mut ws, &(c.theta - c.theta_dot * eps), &mut tmp).impedance_storage;
    let s_i_dot = (s_plus - s_minus) / (2.0 * eps);
    let motor = c.theta_dot.dot(&(tau - g));
    let tank = c.x_t * out.tank_rate;
    let scale = motor.abs() + s_i_dot.abs() + tank.abs() + out.damping_power;
    (motor + s_i_dot + tank, scale)
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        rng_seed: RngSeed::Fixed(0x000b_10c4),
        failure_persistence: None,
        ..Config::default()
    })
}

#[allow(clippy::result_large_err)]
fn passivity_check(
    robot: fn() -> ControlledRobot<Const<7>>,
    variant: Variant,
    cases: u32,
) -> Result<(), TestError<Case>> {
    runner(cases).run(&case(), |c| {
        let ctrl = controller(robot(), variant, &c);
        let (balance, scale) = block_iv_balance(&ctrl, &c);
        if balance > 1e-6 * (1.0 + scale) {
            return Err(TestCaseError::fail(format!(
                "Ṡ + θ̇ᵀτ_J = {balance:e} W > 0 (terms {scale:e})"
            )));
        }
        Ok(())
    })
}

fn flexible() -> ControlledRobot<Const<7>> {
    ControlledRobot::Flexible(lwr3_flexible())
}

fn rigid() -> ControlledRobot<Const<7>> {
    ControlledRobot::Rigid(lwr3())
}

#[test]
fn block_iv_with_tank_is_passive_flexible_joint() {
    if let Err(e) = passivity_check(flexible, Variant::UnifiedWithTank, 96) {
        panic!("{e}");
    }
}

#[test]
fn block_iv_with_tank_is_passive_rigid() {
    if let Err(e) = passivity_check(rigid, Variant::UnifiedWithTank, 96) {
        panic!("{e}");
    }
}

#[test]
fn impedance_only_is_passive() {
    if let Err(e) = passivity_check(flexible, Variant::ImpedanceOnly, 48) {
        panic!("{e}");
    }
}

#[test]
fn without_the_tank_proptest_finds_a_counterexample() {
    match passivity_check(flexible, Variant::UnifiedWithoutTank, 96) {
        Err(TestError::Fail(reason, case)) => {
            assert!(reason.message().contains("> 0"), "{reason}");
            // The shrunk counterexample really violates the inequality.
            let ctrl = controller(flexible(), Variant::UnifiedWithoutTank, &case);
            let (balance, _) = block_iv_balance(&ctrl, &case);
            assert!(balance > 0.0, "{balance}");
        }
        other => panic!("expected a counterexample, got {other:?}"),
    }
    match passivity_check(rigid, Variant::UnifiedWithoutTank, 96) {
        Err(TestError::Fail(..)) => {}
        other => panic!("expected a counterexample for the rigid robot, got {other:?}"),
    }
}

#[test]
fn the_papers_velocity_approximation_is_not_exactly_passive() {
    // With ẋ ≈ J(q̄)θ̇ (below eq. (7)) the impedance torque is not the exact θ-gradient of
    // S_I(x(q̄(θ))): the error is O(‖K⁻¹∂g/∂q‖), small for stiff joints, but the exact
    // inequality fails — which is why VelocityMode::Exact is the default.
    let approx = |c: &Case| {
        let mut ctrl = controller(flexible(), Variant::UnifiedWithTank, c);
        let mut p = *ctrl.params();
        p.velocity = VelocityMode::PaperApproximation;
        ctrl = UnifiedController::try_new(flexible(), "lwr3_ee", p).unwrap();
        block_iv_balance(&ctrl, c)
    };
    let result = runner(96).run(&case(), |c| {
        let (balance, scale) = approx(&c);
        if balance > 1e-6 * (1.0 + scale) {
            return Err(TestCaseError::fail(format!("{balance:e}")));
        }
        Ok(())
    });
    assert!(matches!(result, Err(TestError::Fail(..))), "{result:?}");
}
