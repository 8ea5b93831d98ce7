//! The null-space posture block (Ott 2008, ch. 3): its torque does not accelerate the task, its
//! Cholesky factor is that of `M(q̄) + B`, and wired into the unified controller it pulls a
//! displaced elbow back while the tank pays for its work.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Const, SMatrix, SVector, Vector6};
use phorce_control::blocks::{NullSpaceParams, NullSpacePosture, NullSpaceScratch};
use phorce_control::{
    ControlledRobot, Measurement, Reference, RobotContext, UnifiedController, UnifiedParams,
    UnifiedState, Variant, VelocityMode,
};
use phorce_dynamics::{FixedPointOptions, FlexibleJointModel, RobotModel, urdf};

type V7 = SVector<f64, 7>;
const Q0: [f64; 7] = [0.1, 0.4, -0.2, -FRAC_PI_2, 0.3, FRAC_PI_2, 0.2];

fn lwr3() -> RobotModel<Const<7>> {
    urdf::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf")).unwrap()
}

fn flexible() -> ControlledRobot<Const<7>> {
    let json = include_str!("../../models/lwr3_flexible.json");
    ControlledRobot::Flexible(FlexibleJointModel::from_json_str(lwr3(), json).unwrap())
}

fn context(robot: &ControlledRobot<Const<7>>, theta: &V7) -> RobotContext<Const<7>> {
    let frame = robot.rigid().frame_id("lwr3_ee").unwrap();
    let mut c = RobotContext::new(robot);
    c.update(
        robot,
        frame,
        VelocityMode::Exact,
        FixedPointOptions::default(),
        theta,
        &V7::repeat(0.1),
    )
    .unwrap();
    c
}

#[test]
fn the_cholesky_factor_reproduces_the_inertia() {
    for robot in [ControlledRobot::Rigid(lwr3()), flexible()] {
        let mut c = context(&robot, &V7::from(Q0));
        let m: SMatrix<f64, 7, 7> = *c.inertia(&robot);
        let l = *c.inertia_cholesky(&robot).unwrap();
        let err = (l * l.transpose() - m).amax();
        assert!(err <= 1e-12 * m.amax(), "|L Lᵀ − M| = {err:e}");
        // Lower triangular.
        for i in 0..7 {
            for j in i + 1..7 {
                assert_eq!(l[(i, j)], 0.0);
            }
        }
    }
}

#[test]
fn the_projected_torque_does_not_accelerate_the_task() {
    // With ε → 0, J M⁻¹ τ_n = 0 (the dynamically consistent projector); M⁻¹ here by nalgebra's
    // LU inverse, independent of the block's Cholesky solves.
    let block = NullSpacePosture::try_new(NullSpaceParams {
        stiffness: 30.0,
        damping: 5.0,
        regularisation: 1e-12,
    })
    .unwrap();
    for robot in [ControlledRobot::Rigid(lwr3()), flexible()] {
        let theta = V7::from(Q0);
        let mut c = context(&robot, &theta);
        let posture = theta + V7::from_fn(|i, _| 0.05 * (i as f64 - 3.0));
        let velocity = V7::from_fn(|i, _| 0.2 * (i as f64).cos());
        let mut scratch = NullSpaceScratch::new(Const::<7>);
        let mut tau = V7::zeros();
        let fault = block.torque_into(
            &robot,
            &mut c,
            &mut scratch,
            &posture,
            &theta,
            &velocity,
            &mut tau,
        );
        assert_eq!(fault, None);
        let m_inv = c.inertia(&robot).try_inverse().unwrap();
        let j = *c.jacobian();
        let task = j * m_inv * tau;
        let tau0 = (posture - theta) * 30.0 - velocity * 5.0;
        let unprojected = j * m_inv * tau0;
        assert!(
            unprojected.amax() > 1.0,
            "the test needs a task component to remove"
        );
        assert!(
            task.amax() <= 1e-9 * unprojected.amax(),
            "J M⁻¹ τ_n = {task:?} (unprojected {unprojected:?})"
        );
        // The projection keeps the null-space part: τ_n ≠ 0.
        assert!(tau.amax() > 1e-3 * tau0.amax());
        // The storage ½K_n‖θ − θ₀‖² by hand: 0.05²·(9+4+1+0+1+4+9)/2 · 30.
        let by_hand = 0.5 * 30.0 * 0.0025 * 28.0;
        assert!((block.storage(&posture, &theta) - by_hand).abs() < 1e-12);
    }
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let e = NullSpacePosture::try_new(NullSpaceParams {
        stiffness: -1.0,
        ..NullSpaceParams::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("null_space.stiffness"), "{e}");
    let e = NullSpacePosture::try_new(NullSpaceParams {
        regularisation: 0.0,
        ..NullSpaceParams::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("null_space.regularisation"), "{e}");
}

/// Wired into the impedance-only controller (no tank: the block then acts directly), the
/// block's torque is the difference from the same controller without it, is held with the
/// force part's port, and restores a displaced joint.
#[test]
fn the_null_space_torque_joins_the_force_parts_port_and_restores_the_posture() {
    let reference = |c: &UnifiedController<Const<7>>| {
        let mut ctx = context(c.robot(), &V7::from(Q0));
        let pose = *ctx.pose();
        let _ = ctx.inertia(c.robot());
        Reference::constant(pose, Vector6::zeros())
    };
    let params = |null_space| UnifiedParams {
        variant: Variant::ImpedanceOnly,
        null_space,
        ..UnifiedParams::default()
    };
    let with = UnifiedController::try_new(
        flexible(),
        "lwr3_ee",
        params(Some(NullSpaceParams::default())),
    )
    .unwrap();
    let without = UnifiedController::try_new(flexible(), "lwr3_ee", params(None)).unwrap();
    let r = reference(&with);
    let mut s_with = UnifiedState::new(&with);
    let mut s_without = UnifiedState::new(&without);
    let (mut t_with, mut t_without) = (V7::zeros(), V7::zeros());
    let zero = Vector6::zeros();
    // First tick at Q0 sets the posture; the second displaces the elbow (joint 3).
    let mut theta = V7::from(Q0);
    for k in 0..2 {
        if k == 1 {
            theta[2] += 0.1;
        }
        let m = Measurement {
            position: &theta,
            velocity: &V7::zeros(),
            wrench: &zero,
        };
        let rep = with.tick(&mut s_with, &m, &r, &mut t_with);
        without.tick(&mut s_without, &m, &r, &mut t_without);
        if k == 1 {
            // ½ K_n (0.1)² with K_n = 20.
            assert!((rep.null_space_storage - 0.1).abs() < 1e-12);
        }
    }
    assert_eq!(s_with.posture().unwrap(), &V7::from(Q0));
    // Without a tank in the wiring the block acts directly: the torques differ by τ_n, which
    // pulls joint 3 back (a restoring component) and is held with the force part.
    let diff = t_with - t_without;
    let held = s_with.held_force_torque();
    assert!(
        (diff - held).amax() <= 1e-12 * held.amax(),
        "{diff:?} vs {held:?}"
    );
    assert!(diff[2] < 0.0, "{diff:?}");
}

#[test]
fn the_torque_is_the_regularised_projector_by_dense_inverses() {
    // τ_n = (I − Jᵀ (J M⁻¹ Jᵀ + εI)⁻¹ J M⁻¹) τ₀, τ₀ = −K_n(θ − θ₀) − D_n θ̇, with M⁻¹ and the
    // 6×6 inverse by nalgebra's LU (a second method beside the block's Cholesky solves), at
    // the default ε = 1e-3 (large enough that a wrong sign or a missing ε shows: it moves τ_n
    // by ~ε‖Λ‖ of the task component). Tolerance: two well-conditioned solves
    // (cond(M) ~ 1e3 here), 1e-10 of |τ₀|.
    let params = NullSpaceParams {
        stiffness: 30.0,
        damping: 5.0,
        regularisation: 1e-3,
    };
    let block = NullSpacePosture::try_new(params).unwrap();
    assert_eq!(block.params(), &params);
    for robot in [ControlledRobot::Rigid(lwr3()), flexible()] {
        let theta = V7::from(Q0);
        let mut c = context(&robot, &theta);
        let posture = theta + V7::from_fn(|i, _| 0.05 * (i as f64 - 3.0));
        let velocity = V7::from_fn(|i, _| 0.2 * (i as f64).cos());
        let mut scratch = NullSpaceScratch::new(Const::<7>);
        let mut tau = V7::zeros();
        let fault = block.torque_into(
            &robot,
            &mut c,
            &mut scratch,
            &posture,
            &theta,
            &velocity,
            &mut tau,
        );
        assert_eq!(fault, None);
        let m_inv = c.inertia(&robot).try_inverse().unwrap();
        let j = *c.jacobian();
        let a = j * m_inv * j.transpose() + SMatrix::<f64, 6, 6>::identity() * 1e-3;
        let tau0 = (posture - theta) * 30.0 - velocity * 5.0;
        let by_hand = tau0 - j.transpose() * a.try_inverse().unwrap() * j * m_inv * tau0;
        assert!(
            (tau - by_hand).amax() <= 1e-10 * tau0.amax(),
            "{tau:?} vs {by_hand:?}"
        );
        // ε = 1e-3 leaves a task component a missing regularisation would remove.
        let unregularised = tau0
            - j.transpose() * (j * m_inv * j.transpose()).try_inverse().unwrap() * j * m_inv * tau0;
        assert!((by_hand - unregularised).amax() > 1e-6 * tau0.amax());
    }
}
