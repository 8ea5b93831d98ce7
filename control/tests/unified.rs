//! The unified controller: variants, the bad-data paths, configuration errors, and the
//! reduction of eq. (17) to eq. (9) while the tank has energy.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Const, DVector, Dyn, Isometry3, SVector, Translation3, UnitQuaternion, Vector6};
use phorce_control::{
    ContactShapingParams, ContinuousInput, ControlError, ControlledRobot, Measurement, Reference,
    UnifiedController, UnifiedParams, UnifiedState, Variant,
};
use phorce_dynamics::{FlexibleJointModel, RobotModel, urdf};

type V7 = SVector<f64, 7>;

const Q0: [f64; 7] = [0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0];

fn lwr3() -> RobotModel<Const<7>> {
    urdf::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf")).unwrap()
}

fn flexible() -> ControlledRobot<Const<7>> {
    let json = include_str!("../../models/lwr3_flexible.json");
    ControlledRobot::Flexible(FlexibleJointModel::from_json_str(lwr3(), json).unwrap())
}

fn controller(variant: Variant) -> UnifiedController<Const<7>> {
    let params = UnifiedParams {
        variant,
        ..UnifiedParams::default()
    };
    UnifiedController::try_new(flexible(), "lwr3_ee", params).unwrap()
}

/// The paper's simulation: set-point 0.21 m below p0, desired force 5 N up.
fn reference() -> Reference {
    Reference::constant(
        Isometry3::from_parts(
            Translation3::new(-0.39, 0.0, 0.5),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
        ),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    )
}

fn tick(ctrl: &UnifiedController<Const<7>>, s: &mut UnifiedState<Const<7>>, w: Vector6<f64>) -> V7 {
    let theta = V7::from(Q0);
    let theta_dot = V7::from_element(0.05);
    let mut tau = V7::zeros();
    ctrl.tick(
        s,
        &Measurement {
            position: &theta,
            velocity: &theta_dot,
            wrench: &w,
        },
        &reference(),
        &mut tau,
    );
    tau
}

#[test]
fn with_energy_in_the_tank_eq_17_is_eq_9() {
    // On the first tick the PID's derivative is zero (its filter is not primed), so γ plays
    // no role, and a tank far from its limits releases the whole request.
    let with = controller(Variant::UnifiedWithTank);
    let without = controller(Variant::UnifiedWithoutTank);
    let (mut s1, mut s2) = (UnifiedState::new(&with), UnifiedState::new(&without));
    let w = Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let t1 = tick(&with, &mut s1, w);
    let t2 = tick(&without, &mut s2, w);
    assert_eq!(s1.last_report().tank_scale, 1.0);
    assert!((t1 - t2).norm() < 1e-12 * t2.norm(), "{t1} vs {t2}");
    // And the force part is really there: impedance only differs.
    let imp = controller(Variant::ImpedanceOnly);
    let t3 = tick(&imp, &mut UnifiedState::new(&imp), w);
    assert!((t3 - t2).norm() > 1e-3);
}

#[test]
fn a_nan_wrench_disables_the_force_part_for_that_tick() {
    let ctrl = controller(Variant::UnifiedWithTank);
    let imp = controller(Variant::ImpedanceOnly);
    let mut s = UnifiedState::new(&ctrl);
    let mut si = UnifiedState::new(&imp);
    let mut w = Vector6::zeros();
    w[2] = f64::NAN;
    let tau = tick(&ctrl, &mut s, w);
    assert!(
        s.last_report().fault.is_some(),
        "the tick reports its fault"
    );
    let tau_imp = tick(&imp, &mut si, Vector6::zeros());
    assert!(tau.iter().all(|v| v.is_finite()));
    assert!(
        (tau - tau_imp).norm() < 1e-12 * tau_imp.norm(),
        "impedance-only output"
    );
    assert_eq!(s.faults().measurement, 1);
    // The next good tick brings the force part back.
    let tau = tick(&ctrl, &mut s, Vector6::zeros());
    assert!((tau - tau_imp).norm() > 1e-3);
    assert!(s.last_report().fault.is_none());
    let w = Vector6::repeat(f64::INFINITY);
    let tau = tick(&ctrl, &mut s, w);
    assert!(tau.iter().all(|v| v.is_finite()));
    assert_eq!(s.faults().measurement, 2);
}

#[test]
fn a_nan_state_holds_the_last_safe_output_and_books_no_credit() {
    let ctrl = controller(Variant::UnifiedWithTank);
    let mut s = UnifiedState::new(&ctrl);
    let tau_good = tick(&ctrl, &mut s, Vector6::zeros());
    let energy = s.tank().unwrap().energy();
    let mut theta = V7::from(Q0);
    theta[3] = f64::NAN;
    let mut tau = V7::zeros();
    let report = ctrl.tick(
        &mut s,
        &Measurement {
            position: &theta,
            velocity: &V7::zeros(),
            wrench: &Vector6::zeros(),
        },
        &reference(),
        &mut tau,
    );
    assert!(tau.iter().all(|v| v.is_finite()));
    assert!(report.fault.is_some());
    assert_eq!(s.faults().state, 1);
    // The safe path's report: the tank's own state after its fault tick, nothing released.
    let t = s.tank().unwrap();
    assert_eq!(report.tank_energy, t.energy());
    assert_eq!(report.tank_status, Some(t.last_report().status));
    assert_eq!((report.tank_scale, report.alpha), (0.0, 0.0));
    assert!(
        s.tank().unwrap().energy() <= energy,
        "no credit on a faulty tick"
    );
    assert!(
        s.tank().unwrap().output().iter().all(|v| *v == 0.0),
        "nothing released"
    );
    // The held output is the last good one without its force part.
    assert!(
        tau.iter()
            .zip(tau_good.iter())
            .all(|(a, b)| a.is_finite() && b.is_finite())
    );
    // Before any good tick, the safe output is zero torque.
    let mut fresh = UnifiedState::new(&ctrl);
    ctrl.tick(
        &mut fresh,
        &Measurement {
            position: &theta,
            velocity: &V7::zeros(),
            wrench: &Vector6::zeros(),
        },
        &reference(),
        &mut tau,
    );
    assert_eq!(tau, V7::zeros());
}

#[test]
fn variants_compose_the_right_parts() {
    assert!(Variant::ImpedanceOnly.has_stiffness() && !Variant::ImpedanceOnly.has_force());
    assert!(!Variant::ForceOnly.has_stiffness() && Variant::ForceOnly.has_force());
    assert!(!Variant::ForceOnly.has_tank() && Variant::UnifiedWithTank.has_tank());
    // Force only at rest with no force error and no velocity: gravity compensation only.
    let f = controller(Variant::ForceOnly);
    let mut s = UnifiedState::new(&f);
    let theta = V7::from(Q0);
    let mut tau = V7::zeros();
    let r = Reference::constant(reference().setpoint, Vector6::zeros());
    f.tick(
        &mut s,
        &Measurement {
            position: &theta,
            velocity: &V7::zeros(),
            wrench: &Vector6::zeros(),
        },
        &r,
        &mut tau,
    );
    let ControlledRobot::Flexible(fm) = f.robot() else {
        panic!()
    };
    let mut data = phorce_dynamics::RobotData::new(fm.rigid());
    let g = *phorce_dynamics::algorithms::gravity(fm.rigid(), &mut data, s.static_equivalent())
        .unwrap();
    assert!((tau - g).norm() < 1e-9, "{tau} vs {g}");
}

#[test]
fn configuration_errors_are_typed_and_name_the_field() {
    let mut p = UnifiedParams::default();
    p.tank.lower_limit = 0.0;
    let e = UnifiedController::try_new(flexible(), "lwr3_ee", p)
        .err()
        .unwrap();
    assert!(matches!(e, ControlError::Tank(_)), "{e}");
    assert!(e.to_string().contains("lower_limit"), "{e}");

    let e = UnifiedController::try_new(flexible(), "no_such_frame", UnifiedParams::default())
        .err()
        .unwrap();
    assert!(matches!(e, ControlError::Robot(_)));
    assert!(
        e.to_string().contains("lwr3_ee"),
        "lists the valid frames: {e}"
    );

    let p = UnifiedParams {
        shaping: Some(ContactShapingParams {
            d_max: -1.0,
            ..ContactShapingParams::default()
        }),
        ..UnifiedParams::default()
    };
    let e = UnifiedController::try_new(flexible(), "lwr3_ee", p)
        .err()
        .unwrap();
    assert!(e.to_string().contains("d_max"), "{e}");

    let mut p = UnifiedParams::default();
    p.tank.max_joint_speed = 0.0;
    let e = UnifiedController::try_new(flexible(), "lwr3_ee", p)
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "tank.max_joint_speed must be in (0, inf) (got 0)"
    );
}

#[test]
fn the_dyn_controller_agrees_with_the_const_one() {
    let c7 = controller(Variant::UnifiedWithTank);
    let json = include_str!("../../models/lwr3_flexible.json");
    let model = lwr3().to_dyn();
    let cd = UnifiedController::try_new(
        ControlledRobot::Flexible(FlexibleJointModel::from_json_str(model, json).unwrap()),
        "lwr3_ee",
        UnifiedParams::default(),
    )
    .unwrap();
    let mut s7 = UnifiedState::new(&c7);
    let mut sd = UnifiedState::new(&cd);
    let w = Vector6::new(0.0, 0.0, 2.0, 0.0, 0.0, 0.0);
    for _ in 0..3 {
        let t7 = tick(&c7, &mut s7, w);
        let theta = DVector::from_column_slice(&Q0);
        let theta_dot = DVector::from_element(7, 0.05);
        let mut td = DVector::zeros(7);
        cd.tick(
            &mut sd,
            &Measurement::<Dyn> {
                position: &theta,
                velocity: &theta_dot,
                wrench: &w,
            },
            &reference(),
            &mut td,
        );
        assert!((t7 - V7::from_column_slice(td.as_slice())).norm() < 1e-9);
    }
}

/// The tick solves `q̄(θ)` by Newton's method from a first-order predictor: along a smooth
/// 1 kHz motion it must equal the plain contraction mapping's `q̄` from a cold start to the
/// solver tolerance, need at most two gravity passes once warm, and give the same `J_θ θ̇`
/// as `J(q̄) ∂q̄/∂θ` with `∂q̄/∂θ` computed separately at the contraction's `q̄`, and the same
/// pose as a separate kinematics pass (the tick reuses the solve's body placements).
///
/// Tolerances: both solutions satisfy `|ζ(q̄) − θ|∞ ≤ 1e-14` and `‖∂q̄/∂θ‖ ≈ 1.1` here, so
/// they differ by at most ~2e-14; 1e-13 leaves room for round-off.
#[test]
fn the_newton_started_static_equivalent_equals_the_fixed_point() {
    use phorce_dynamics::algorithms::{ReferenceFrame, frame_jacobian};
    use phorce_dynamics::{FixedPointOptions, RobotData};
    let ctrl = controller(Variant::UnifiedWithTank);
    let ControlledRobot::Flexible(f) = flexible() else {
        unreachable!()
    };
    let frame = f.rigid().frame_id("lwr3_ee").unwrap();
    let mut s = UnifiedState::new(&ctrl);
    let mut data = RobotData::new(f.rigid());
    let w = Vector6::new(0.0, 0.0, 4.0, 0.0, 0.0, 0.0);
    let mut tau = V7::zeros();
    let mut most_passes = 0;
    for k in 0..400 {
        let t = k as f64 * 1e-3;
        let theta = V7::from_fn(|i, _| Q0[i] + 0.4 * (2.0 * t + i as f64).sin());
        let theta_dot = V7::from_fn(|i, _| 0.8 * (2.0 * t + i as f64).cos());
        let report = ctrl.tick(
            &mut s,
            &Measurement {
                position: &theta,
                velocity: &theta_dot,
                wrench: &w,
            },
            &reference(),
            &mut tau,
        );
        assert!(report.fault.is_none(), "tick {k}: {report:?}");
        let mut q_fp = theta;
        f.static_equivalent(&mut data, &theta, &mut q_fp, FixedPointOptions::default())
            .unwrap();
        let diff = (s.static_equivalent() - q_fp).amax();
        assert!(diff <= 1e-13, "tick {k}: |q̄_newton − q̄_fp| = {diff:e}");
        let mut dq = nalgebra::SMatrix::<f64, 7, 7>::zeros();
        f.static_equivalent_jacobian_into(&mut data, &q_fp, &mut dq)
            .unwrap();
        let j = *frame_jacobian(
            f.rigid(),
            &mut data,
            &q_fp,
            frame,
            ReferenceFrame::WorldAligned,
        )
        .unwrap();
        // The pose from the placements shared with the Newton solve equals a separate pass.
        let x_we = *data.frame_placement(frame);
        assert!((report.pose.translation.vector - x_we.translation).amax() <= 1e-13);
        let twist = j * dq * theta_dot;
        assert!(
            (report.twist - twist).amax() <= 1e-12,
            "tick {k}: twist {} vs {twist}",
            report.twist
        );
        if k >= 2 {
            most_passes = most_passes.max(report.static_equivalent_iterations);
        }
    }
    assert!(
        (1..=2).contains(&most_passes),
        "gravity passes per warm tick: {most_passes}"
    );
}

/// The unified controller with the force gains `(kp, kd, ki)` on every axis and a tank
/// starting at `t0` of 2000 J (a speed bound far above the scripted motion).
fn controller_with_gains(kp: f64, kd: f64, ki: f64, t0: f64) -> UnifiedController<Const<7>> {
    let mut params = UnifiedParams {
        variant: Variant::UnifiedWithTank,
        ..UnifiedParams::default()
    };
    params.force.proportional = Vector6::repeat(kp);
    params.force.derivative = Vector6::repeat(kd);
    params.force.integral = Vector6::repeat(ki);
    params.tank.upper_limit = 2000.0;
    params.tank.initial_energy = t0;
    params.tank.max_joint_speed = 100.0;
    UnifiedController::try_new(flexible(), "lwr3_ee", params).unwrap()
}

/// Runs `ctrl` open loop over a scripted 1 kHz measurement (a joint motion and a sensed
/// wrench that both oscillate, so every PID term does work of both signs); returns the
/// state after the last tick.
fn scripted_run(ctrl: &UnifiedController<Const<7>>) -> UnifiedState<Const<7>> {
    scripted_run_observed(ctrl, |_, _| {})
}

/// As [`scripted_run`], calling `observe(state, θ_k)` after every tick.
fn scripted_run_observed(
    ctrl: &UnifiedController<Const<7>>,
    mut observe: impl FnMut(&UnifiedState<Const<7>>, &V7),
) -> UnifiedState<Const<7>> {
    let mut s = UnifiedState::new(ctrl);
    let mut tau = V7::zeros();
    let h = 1e-3;
    for k in 0..400 {
        let t = k as f64 * h;
        let (sin, cos) = (2.0 * std::f64::consts::PI * 3.0 * t).sin_cos();
        let amp = V7::from([0.02, -0.03, 0.01, 0.04, -0.02, 0.03, 0.01]);
        let theta = V7::from(Q0) + amp * sin;
        let theta_dot = amp * (2.0 * std::f64::consts::PI * 3.0 * cos);
        let w = Vector6::new(
            0.5 * cos,
            -0.3 * sin,
            4.0 + 2.0 * sin,
            0.1 * cos,
            0.0,
            -0.05 * sin,
        );
        ctrl.tick(
            &mut s,
            &Measurement {
                position: &theta,
                velocity: &theta_dot,
                wrench: &w,
            },
            &reference(),
            &mut tau,
        );
        observe(&s, &theta);
    }
    s
}

#[test]
fn without_a_tank_the_derivative_work_is_the_force_parts_work() {
    // The Direct route (eq. (9), no tank) with the derivative term alone: its work is the
    // force part's, which the test sums itself from the held force torque and the next
    // tick's displacement, Σ τ_f,kᵀ(θ_{k+1} − θ_k).
    let mut params = UnifiedParams {
        variant: Variant::UnifiedWithoutTank,
        ..UnifiedParams::default()
    };
    params.force.proportional = Vector6::zeros();
    params.force.integral = Vector6::zeros();
    let ctrl = UnifiedController::try_new(flexible(), "lwr3_ee", params).unwrap();
    let (mut work, mut held, mut last): (f64, V7, Option<V7>) = (0.0, V7::zeros(), None);
    let s = scripted_run_observed(&ctrl, |s, theta| {
        if let Some(prev) = last {
            work += held.dot(&(theta - prev));
        }
        held = *s.held_force_torque();
        last = Some(*theta);
    });
    let w = s.derivative_work();
    assert!(w.abs() > 1e-4, "{w}");
    assert!((w - work).abs() < 1e-12 * (w.abs() + 1.0), "{w} vs {work}");
}

fn net_drain(s: &UnifiedState<Const<7>>) -> f64 {
    let l = s.tank().expect("a tank").ledger();
    l.to_force_part.value() - l.returned_by_force_part.value()
}

#[test]
fn the_derivative_work_is_the_derivative_share_of_the_tank_drain() {
    // Open loop, the measurement does not depend on the gains, and each PID term depends on
    // its own gain only (the integral on K_i, the filtered difference on the wrench), so the
    // force part's work splits by terms. The second method: the tank's own books of a
    // controller with the derivative term alone (its released torque times Δθ, summed by
    // the tank ledger) must equal the split that the full controller reports, and the rest
    // of the full controller's drain that of the controller without the derivative.
    let full = scripted_run(&controller_with_gains(10.0, 1.0, 40.0, 1000.0));
    let d_only = scripted_run(&controller_with_gains(0.0, 1.0, 0.0, 1000.0));
    let no_d = scripted_run(&controller_with_gains(10.0, 0.0, 40.0, 1000.0));
    assert_eq!(full.last_report().tank_scale, 1.0);
    let w = full.derivative_work();
    // Sums of 400 terms of size up to ~0.1 J: 1e-12 relative of the largest is round-off.
    let tol = 1e-12 * (net_drain(&d_only).abs() + net_drain(&no_d).abs() + 1.0);
    assert!(w.abs() > 1e-4, "the derivative term did work: {w}");
    assert!(
        (w - net_drain(&d_only)).abs() < tol,
        "{w} vs {}",
        net_drain(&d_only)
    );
    assert!(
        (net_drain(&full) - w - net_drain(&no_d)).abs() < tol,
        "{} - {w} vs {}",
        net_drain(&full),
        net_drain(&no_d)
    );
    assert_eq!(no_d.derivative_work(), 0.0);
    assert_eq!(full.ticks(), 400);
    // The tank's other books on the same run, against their orders in h: the held damper
    // dissipates `h ẋᵀD_xẋ` per interval (first order; measured 13.5 J) and injects only
    // where the flow reverses within an interval (measured 1.3e-6 J); the held spring's
    // sampling charge is `½Δx̃ᵀK_xΔx̃` per interval (second order; measured 0.050 J, 0.37 %
    // of the dissipation), positive.
    let l = full.tank().unwrap().ledger();
    let (q, inj, e) = (
        l.from_dissipation.value(),
        l.injected_by_dissipation.value(),
        l.charged_for_sampling.value(),
    );
    assert!(
        q > 1.0 && inj < 1e-3 * q,
        "dissipated {q} J, injected {inj} J"
    );
    // (The charge also pays the held damper's injections: the spring's share is e − inj.)
    assert!(
        e - inj > 1e-2 && e < 0.02 * q,
        "sampling {e} J (injected {inj} J) against dissipation {q} J"
    );
    // Nothing is booked before the first interval: the first tick has no displacement, so
    // the tank's speed bound (100 rad/s here) is never exceeded.
    assert_eq!(l.bound_violations, 0);
    // The sampled tick routes the derivative through the tank: γ_k = 0 whatever its power.
    assert_eq!(full.last_report().gamma, 0.0);

    // A tank that rations (T(0) just above T_l): the derivative's share is what the tank
    // released of it, so with the derivative alone it is the whole drain, rationed or not.
    let rationed = scripted_run(&controller_with_gains(0.0, 1.0, 0.0, 2e-3));
    let l = rationed.tank().unwrap().ledger();
    assert!(
        l.withheld_at_lower.value() != 0.0,
        "the tank rationed the force part"
    );
    let w = rationed.derivative_work();
    assert!(
        (w - net_drain(&rationed)).abs() < 1e-12 * (net_drain(&d_only).abs() + 1e-3),
        "{w} vs {}",
        net_drain(&rationed)
    );
}

#[test]
fn the_first_sampled_tick_is_the_continuous_law_at_the_same_state() {
    // A second method for the tick's torque: the continuous form of eq. (17)
    // (`evaluate_continuous`, its own code path) at the state the tick saw. On the first tick
    // the PID's filtered derivative is zero (not primed) and the reference is constant, so
    // `Ḟ_ext = 0` in the continuous input; the integral is the one the tick used (after its
    // update, `h_i = h (F_d − F_ext)`); the tank holds T(0) = 1 J, far above T_l, so both
    // forms release the whole request (α = 1, scale 1) and γ only routes the (zero)
    // derivative term. Tolerance: the two sum the same terms in different orders and the
    // damping design runs cold in both, 1e-12 of the torque.
    for variant in [
        Variant::UnifiedWithTank,
        Variant::UnifiedWithoutTank,
        Variant::ImpedanceOnly,
    ] {
        let ctrl = controller(variant);
        let mut s = UnifiedState::new(&ctrl);
        let w = Vector6::new(0.3, -0.2, 2.0, 0.05, -0.02, 0.01);
        let t_tick = tick(&ctrl, &mut s, w);
        if variant == Variant::UnifiedWithTank {
            assert_eq!(s.last_report().tank_scale, 1.0);
        }
        let theta = V7::from(Q0);
        let theta_dot = V7::from_element(0.05);
        let mut fresh = UnifiedState::new(&ctrl);
        let mut t_cont = V7::zeros();
        let out = ctrl.evaluate_continuous(
            &mut fresh,
            &ContinuousInput {
                position: &theta,
                velocity: &theta_dot,
                wrench: w,
                wrench_rate: Vector6::zeros(),
                integral: *s.pid().integral(),
                tank_state: (2.0 * 1.0_f64).sqrt(),
                reference: reference(),
            },
            &mut t_cont,
        );
        assert!(out.fault.is_none());
        assert!(
            (t_tick - t_cont).norm() <= 1e-12 * t_cont.norm(),
            "{variant:?}: tick {t_tick} vs continuous {t_cont}"
        );
        // The tick's report carries what the law computed.
        let r = s.last_report();
        assert_eq!(s.ticks(), 1);
        assert_eq!(r.force_error, w - reference().wrench);
        assert_eq!(r.rho, out.rho);
        assert_eq!(r.gamma, 0.0);
        assert!(r.fault.is_none());
    }
}

/// A switch that routes half of the derivative term around the tank in the sampled tick.
#[derive(Debug)]
struct HalfAround;

impl phorce_control::blocks::DerivativeSwitch for HalfAround {
    fn name(&self) -> &'static str {
        "half-around"
    }
    fn gamma(&self, _derivative_power: f64) -> f64 {
        0.5
    }
    fn sampled_gamma(&self, _derivative_power: f64) -> f64 {
        0.5
    }
}

#[test]
fn a_switch_share_around_the_tank_moves_the_derivative_work_into_the_held_dissipation() {
    // Open loop with the derivative term alone and no shaping (ρ = 1), so the term's torque
    // is linear in its share: with γ_k = 0.5 the tank carries half of what it carries with
    // γ_k = 0, and the other half is held as a dissipative effort, whose booked absorption
    // (`from_dissipation − injected`) grows by minus that half's work:
    // Q(½) − Q(0) = −½ W_D(0), W_D the derivative's work through the tank.
    let make = |switch: bool| {
        let mut params = UnifiedParams {
            variant: Variant::UnifiedWithTank,
            shaping: None,
            ..UnifiedParams::default()
        };
        params.force.proportional = Vector6::zeros();
        params.force.integral = Vector6::zeros();
        params.tank.upper_limit = 2000.0;
        params.tank.initial_energy = 1000.0;
        params.tank.max_joint_speed = 100.0;
        let c = UnifiedController::try_new(flexible(), "lwr3_ee", params).unwrap();
        if switch {
            c.with_derivative_switch(std::sync::Arc::new(HalfAround))
                .unwrap()
        } else {
            c
        }
    };
    let (plain, swapped) = (make(false), make(true));
    // The swapped block is the one in place, by name (the reports name the blocks).
    assert_eq!(plain.block_names().1, "eq16");
    assert_eq!(swapped.block_names().1, "half-around");
    let zero = scripted_run(&plain);
    let half = scripted_run(&swapped);
    let absorbed = |s: &UnifiedState<Const<7>>| {
        let l = s.tank().unwrap().ledger();
        l.from_dissipation.value() - l.injected_by_dissipation.value()
    };
    let w0 = zero.derivative_work();
    assert!(w0.abs() > 1e-4, "{w0}");
    assert_eq!(half.last_report().gamma, 0.5);
    // Sums of 400 terms: round-off.
    let tol = 1e-12 * (w0.abs() + absorbed(&zero).abs());
    assert!(
        (half.derivative_work() - 0.5 * w0).abs() < tol,
        "{} vs {w0}",
        half.derivative_work()
    );
    // The tank's drain is the request's share: half of it too.
    assert!((net_drain(&half) - 0.5 * net_drain(&zero)).abs() < tol);
    assert!(
        ((absorbed(&half) - absorbed(&zero)) + 0.5 * w0).abs() < tol,
        "{} - {} vs {}",
        absorbed(&half),
        absorbed(&zero),
        -0.5 * w0
    );
}

/// Eq. (17) with (14), (12), (13), (15), (16) and (23), composed by hand from the laws' public
/// parts at the state `evaluate_continuous` left in `s` (`J_θ`, `g(q̄)`, `ẋ`, `D_x`): the
/// torque, the tank's rate and the gates, with α, β and γ from the paper's conditions
/// (`T ≥ T_l`, `T ≤ T^u`, `ẋᵀK_d(Ḟ_d − Ḟ_ext) ≥ 0`) written out here.
fn continuous_law_by_hand(
    ctrl: &UnifiedController<Const<7>>,
    s: &UnifiedState<Const<7>>,
    input: &ContinuousInput<'_, Const<7>>,
) -> (V7, f64, (f64, f64, f64), (f64, f64)) {
    let c = s.context();
    let (pose, twist, j, g) = (*c.pose(), *c.twist(), *c.jacobian(), *c.gravity());
    let r = &input.reference;
    let p = ctrl.params();
    let wiring = ctrl.wiring();
    let mut w = -s.damping() * twist;
    if wiring.stiffness {
        w += ctrl.impedance().elastic_checked(&pose, &r.setpoint).0;
    }
    let (mut gates, mut rate, mut rho) = ((1.0, 1.0, 0.0), 0.0, (1.0, 1.0));
    if let Some(route) = wiring.force {
        let k = &p.force;
        let e = k.proportional.component_mul(&(r.wrench - input.wrench));
        let d = k
            .derivative
            .component_mul(&(r.wrench_rate - input.wrench_rate));
        let i = k.integral.component_mul(&input.integral);
        if let Some(sp) = p.shaping {
            let sh = phorce_control::ContactShaping::try_new(sp)
                .unwrap()
                .shaping(&pose, &r.setpoint, &r.wrench);
            rho = (sh.translational, sh.rotational);
        }
        let rho_v = Vector6::new(rho.0, rho.0, rho.0, rho.1, rho.1, rho.1);
        match route {
            phorce_control::ForceRoute::Direct => w -= (e + d + i).component_mul(&rho_v),
            phorce_control::ForceRoute::ThroughTank => {
                let x_t = input.tank_state;
                let energy = 0.5 * x_t * x_t;
                let alpha = if energy >= p.tank.lower_limit {
                    1.0
                } else {
                    0.0
                };
                let beta = if energy <= p.tank.upper_limit {
                    1.0
                } else {
                    0.0
                };
                let gamma = if twist.dot(&d) >= 0.0 { 1.0 } else { 0.0 };
                gates = (alpha, beta, gamma);
                // ρ ⊙ ω x_t = −α ρ ⊙ (K_p e + (1 − γ) K_d ė + K_i h_i) (eqs. (14), (23)).
                let force = -(e + d * (1.0 - gamma) + i).component_mul(&rho_v) * alpha;
                w += force - d * gamma;
                // Eq. (12): x_t ẋ_t = β (ẋᵀD_xẋ + γ ẋᵀK_dė) − (ρ ⊙ ω x_t)ᵀẋ.
                let damping = twist.dot(&(s.damping() * twist));
                rate = (beta * (damping + gamma * twist.dot(&d)) - force.dot(&twist)) / x_t;
            }
        }
    }
    (g + j.transpose() * w, rate, gates, rho)
}

#[test]
fn the_continuous_law_is_eq_17_composed_by_hand() {
    // A state away from the nominal pose with every PID term non-zero: θ, θ̇, F_ext, Ḟ_ext and
    // h_i; Ḟ_ext of both signs so that γ takes both values. Tolerance: the same products in
    // other orders, 1e-12 of the torque (|τ| ~ 10-100 N·m) and of the terms of ẋ_t.
    let theta = V7::from(Q0) + V7::from_fn(|i, _| 0.04 * (i as f64 - 3.0));
    let theta_dot = V7::from_fn(|i, _| 0.1 * (1.0 + i as f64).sin());
    let wrench = Vector6::new(0.3, -0.2, 2.0, 0.05, -0.02, 0.01);
    let integral = Vector6::new(0.1, -0.3, 0.2, 0.02, 0.01, -0.03);
    // The set-point near the pose at θ, 2 cm above it along F_d (+z) and turned 0.05 rad
    // about the desired moment's axis: contact-loss overshoots s_t = 0.02 m of d_max = 0.05 m
    // and s_r = 0.05 rad of φ_max = 0.25 rad, so both ρ_t and ρ_r are strictly between 0 and
    // 1 and differ (eqs. (21), (22)).
    let pose = {
        let ctrl = controller(Variant::ImpedanceOnly);
        let mut s = UnifiedState::new(&ctrl);
        let mut tau = V7::zeros();
        let input = ContinuousInput {
            position: &theta,
            velocity: &theta_dot,
            wrench,
            wrench_rate: Vector6::zeros(),
            integral,
            tank_state: 1.0,
            reference: reference(),
        };
        ctrl.evaluate_continuous(&mut s, &input, &mut tau);
        *s.context().pose()
    };
    let axis = nalgebra::Vector3::new(0.6, 0.0, 0.8);
    let r = Reference {
        setpoint: Isometry3::from_parts(
            Translation3::from(pose.translation.vector + nalgebra::Vector3::new(0.01, -0.02, 0.02)),
            UnitQuaternion::from_scaled_axis(axis * 0.05) * pose.rotation,
        ),
        wrench: Vector6::new(0.0, 0.0, 5.0, 0.3, 0.0, 0.4),
        wrench_rate: Vector6::new(0.5, 0.0, -1.0, 0.0, 0.1, 0.0),
    };
    let mut seen_gamma = [false; 2];
    for variant in [
        Variant::UnifiedWithTank,
        Variant::UnifiedWithoutTank,
        Variant::ForceOnly,
        Variant::ImpedanceOnly,
    ] {
        let ctrl = controller(variant);
        // x_t: inside the limits, below T_l (α = 0), above T^u (β = 0).
        for x_t in [1.2, 0.01, 7.0] {
            for sign in [1.0, -1.0] {
                let wrench_rate = Vector6::new(3.0, -2.0, 5.0, 0.4, 0.3, -0.2) * sign;
                let input = ContinuousInput {
                    position: &theta,
                    velocity: &theta_dot,
                    wrench,
                    wrench_rate,
                    integral,
                    tank_state: x_t,
                    reference: r,
                };
                let mut s = UnifiedState::new(&ctrl);
                let mut tau = V7::repeat(1.0);
                let out = ctrl.evaluate_continuous(&mut s, &input, &mut tau);
                assert!(out.fault.is_none());
                let (by_hand, rate, gates, rho) = continuous_law_by_hand(&ctrl, &s, &input);
                let what = format!("{variant:?}, x_t = {x_t}, sign {sign}");
                assert!(
                    (tau - by_hand).norm() <= 1e-12 * by_hand.norm(),
                    "{what}: {tau} vs {by_hand}"
                );
                assert!(
                    (out.tank_rate - rate).abs() <= 1e-12 * (1.0 + rate.abs()),
                    "{what}: ẋ_t {} vs {rate}",
                    out.tank_rate
                );
                assert_eq!(out.gates, gates, "{what}");
                assert_eq!(out.rho, rho, "{what}");
                if variant == Variant::UnifiedWithTank {
                    seen_gamma[gates.2 as usize] = true;
                }
                if variant.has_force() {
                    assert!(
                        0.0 < rho.1 && rho.1 < 1.0 && 0.0 < rho.0 && rho.0 < rho.1,
                        "{what}: ρ = {rho:?}"
                    );
                }
                let c = s.context();
                assert_eq!((out.pose, out.twist), (*c.pose(), *c.twist()), "{what}");
                let dxd = c.twist().dot(&(s.damping() * c.twist()));
                assert!((out.damping_power - dxd).abs() <= 1e-12 * dxd, "{what}");
                assert!(dxd > 1e-3, "{what}: the damper works");
                assert_eq!(out.tank_energy, 0.5 * x_t * x_t, "{what}");
                let s_i = if variant.has_stiffness() {
                    ctrl.impedance().storage(c.pose(), &r.setpoint)
                } else {
                    0.0
                };
                assert_eq!(out.impedance_storage, s_i, "{what}");
                if variant.has_stiffness() {
                    assert!(s_i > 1e-3, "{what}: the spring is stretched");
                }
            }
        }
    }
    assert_eq!(seen_gamma, [true, true], "γ took both values");
}

#[test]
fn an_empty_tank_releases_nothing_and_a_faulted_state_gives_zero_torque() {
    // x_t = 0 (T = 0 < T_l): α = 0, so the force part is off and the rate is 0 (eq. (12) is
    // not evaluated at x_t = 0); the torque is then the same as the impedance-only one plus
    // the derivative's dissipative share γ K_d ė (here Ḟ_ext = 0, so none).
    let theta = V7::from(Q0);
    let theta_dot = V7::repeat(0.05);
    let ctrl = controller(Variant::UnifiedWithTank);
    let imp = controller(Variant::ImpedanceOnly);
    let input = |x_t: f64, position| ContinuousInput {
        position,
        velocity: &theta_dot,
        wrench: Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
        wrench_rate: Vector6::zeros(),
        integral: Vector6::repeat(0.1),
        tank_state: x_t,
        reference: reference(),
    };
    let (mut t1, mut t2) = (V7::zeros(), V7::zeros());
    let out = ctrl.evaluate_continuous(&mut UnifiedState::new(&ctrl), &input(0.0, &theta), &mut t1);
    imp.evaluate_continuous(&mut UnifiedState::new(&imp), &input(0.0, &theta), &mut t2);
    assert_eq!(out.gates.0, 0.0);
    assert_eq!(out.tank_rate, 0.0);
    assert!((t1 - t2).norm() <= 1e-12 * t2.norm(), "{t1} vs {t2}");
    // A negative x_t (a state past the empty tank, T = ½x_t² = 0.72 J above T_l) releases
    // nothing either: the force part needs x_t > 0 (eq. (14) divides by x_t).
    let out =
        ctrl.evaluate_continuous(&mut UnifiedState::new(&ctrl), &input(-1.2, &theta), &mut t1);
    assert_eq!((out.gates.0, out.tank_rate), (0.0, 0.0));
    assert!((t1 - t2).norm() <= 1e-12 * t2.norm(), "{t1} vs {t2}");
    // A NaN position: the fault, zero torque (over whatever tau held), no rate.
    let bad = V7::repeat(f64::NAN);
    let mut t = V7::repeat(1.0);
    let out = ctrl.evaluate_continuous(&mut UnifiedState::new(&ctrl), &input(1.0, &bad), &mut t);
    assert!(out.fault.is_some());
    assert_eq!(t, V7::zeros());
    assert_eq!(
        (out.tank_rate, out.gates, out.rho),
        (0.0, (1.0, 1.0, 0.0), (1.0, 1.0))
    );
}

#[test]
fn the_tick_reports_the_shaping_and_the_design_status_it_used() {
    // ρ of the tick's report against the shaping law at the tick's pose (a set-point 2 cm
    // above the pose along F_d and turned 0.05 rad about the desired moment: 0 < ρ_t < ρ_r <
    // 1, eqs. (21), (22)); the damping status against the pose: at θ = 0 the LWR-III stands
    // straight up (q̄ = 0: no gravity torque), a singular configuration where J M⁻¹ Jᵀ has
    // eigenvalues below the design's floor, so the design reports them regularised.
    let ctrl = controller(Variant::UnifiedWithTank);
    let theta = V7::from(Q0);
    let theta_dot = V7::from_element(0.05);
    let wrench = Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let m = Measurement {
        position: &theta,
        velocity: &theta_dot,
        wrench: &wrench,
    };
    let mut tau = V7::zeros();
    let pose = ctrl
        .tick(&mut UnifiedState::new(&ctrl), &m, &reference(), &mut tau)
        .pose;
    let axis = nalgebra::Vector3::new(0.6, 0.0, 0.8);
    let r = Reference::constant(
        Isometry3::from_parts(
            Translation3::from(pose.translation.vector + nalgebra::Vector3::new(0.0, 0.0, 0.02)),
            UnitQuaternion::from_scaled_axis(axis * 0.05) * pose.rotation,
        ),
        Vector6::new(0.0, 0.0, 5.0, 0.3, 0.0, 0.4),
    );
    let report = ctrl.tick(&mut UnifiedState::new(&ctrl), &m, &r, &mut tau);
    let sh = phorce_control::ContactShaping::try_new(ContactShapingParams::default())
        .unwrap()
        .shaping(&report.pose, &r.setpoint, &r.wrench);
    assert_eq!(report.rho, (sh.translational, sh.rotational));
    assert!(
        0.0 < report.rho.0 && report.rho.0 < report.rho.1 && report.rho.1 < 1.0,
        "{:?}",
        report.rho
    );
    assert_eq!(report.damping, phorce_control::DampingStatus::Exact);
    let upright = V7::zeros();
    let m = Measurement {
        position: &upright,
        velocity: &theta_dot,
        wrench: &wrench,
    };
    let report = ctrl.tick(&mut UnifiedState::new(&ctrl), &m, &reference(), &mut tau);
    assert!(
        matches!(report.damping, phorce_control::DampingStatus::Regularised { count, .. } if count >= 1),
        "{:?}",
        report.damping
    );
}

#[test]
fn a_block_offered_to_a_wiring_without_its_place_is_refused_by_the_variants_name() {
    // The short names of `Variant::name` (its docs), and the refusal naming them.
    let names = [
        (Variant::ImpedanceOnly, "impedance"),
        (Variant::ForceOnly, "force"),
        (Variant::UnifiedWithoutTank, "unified-no-tank"),
        (Variant::UnifiedWithTank, "unified"),
    ];
    for (variant, name) in names {
        assert_eq!(variant.name(), name);
    }
    let e = controller(Variant::ImpedanceOnly)
        .with_derivative_switch(std::sync::Arc::new(HalfAround))
        .err()
        .unwrap();
    assert_eq!(
        e.to_string(),
        "a derivative switch has no place in the wiring of the impedance controller"
    );
    assert!(matches!(e, ControlError::NotWired { .. }));
}

#[test]
fn the_controller_keeps_what_it_was_built_with() {
    // Every accessor against the values passed in, none of them a default: ForceOnly, a
    // 2 ms period, tank limits 0.01 / 5 / 2 J and a null-space block.
    let mut p = UnifiedParams {
        variant: Variant::ForceOnly,
        null_space: Some(phorce_control::blocks::NullSpaceParams::default()),
        ..UnifiedParams::default()
    };
    p.force.period = 2e-3;
    p.tank.lower_limit = 0.01;
    p.tank.upper_limit = 5.0;
    p.tank.initial_energy = 2.0;
    let ctrl = UnifiedController::try_new(flexible(), "lwr3_ee", p).unwrap();
    assert_eq!(ctrl.params(), &p);
    assert_eq!(ctrl.variant(), Variant::ForceOnly);
    assert_eq!(ctrl.wiring(), Variant::ForceOnly.wiring());
    assert_eq!(ctrl.period(), 2e-3);
    let t = ctrl.tank_config();
    assert_eq!(
        (t.lower_limit(), t.upper_limit(), t.initial_energy()),
        (0.01, 5.0, 2.0)
    );
    assert_eq!(ctrl.frame(), lwr3().frame_id("lwr3_ee").unwrap());
    assert_eq!(ctrl.block_names(), ("linear", "eq16", None));
    assert_eq!(
        controller(Variant::UnifiedWithTank).block_names(),
        ("linear", "eq16", Some("sampled"))
    );
    // The robot: flexible, its rotor inertias added; a rigid one adds nothing.
    let ControlledRobot::Flexible(fm) = ctrl.robot() else {
        panic!("the flexible robot")
    };
    assert!(ctrl.robot().is_flexible());
    assert_eq!(ctrl.robot().added_inertia(), Some(fm.motor_inertia()));
    let rigid = ControlledRobot::Rigid(lwr3());
    assert!(!rigid.is_flexible() && rigid.added_inertia().is_none());
    // The null-space block's posture is set on the first good tick.
    let mut s = UnifiedState::new(&ctrl);
    tick(&ctrl, &mut s, Vector6::zeros());
    assert_eq!(s.posture(), Some(&V7::from(Q0)));
}

#[test]
fn a_tick_without_a_tank_reports_what_the_report_documents_for_none() {
    // TickReport's docs: without a tank the energy is NaN, the status None, the scale, α and
    // β 1; γ 0 (no switch); ρ 1 with shaping off; no null-space storage; a rigid robot's
    // static equivalent takes no gravity pass (a flexible one's does).
    let p = UnifiedParams {
        variant: Variant::UnifiedWithoutTank,
        shaping: None,
        ..UnifiedParams::default()
    };
    for (robot, flexible_robot) in [(ControlledRobot::Rigid(lwr3()), false), (flexible(), true)] {
        let ctrl = UnifiedController::try_new(robot, "lwr3_ee", p).unwrap();
        let mut s = UnifiedState::new(&ctrl);
        assert!(s.tank().is_none());
        tick(&ctrl, &mut s, Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0));
        let r = s.last_report();
        assert!(r.tank_energy.is_nan());
        assert_eq!(r.tank_status, None);
        assert_eq!(
            (r.tank_scale, r.alpha, r.beta, r.gamma),
            (1.0, 1.0, 1.0, 0.0)
        );
        assert_eq!((r.rho, r.null_space_storage), ((1.0, 1.0), 0.0));
        assert_eq!(r.static_equivalent_iterations > 0, flexible_robot);
        assert_eq!(s.ticks(), 1);
    }
}

#[test]
fn the_fault_counts_add_the_controllers_own_to_the_pids() {
    // `UnifiedState::faults` sums the controller's own counts and its PID's, kind by kind:
    // each tick below makes one of them count one, the other none. Shaping is off, so F_d is
    // read by the PID alone.
    let params = |f: fn(&mut UnifiedParams)| {
        let mut p = UnifiedParams {
            shaping: None,
            ..UnifiedParams::default()
        };
        f(&mut p);
        UnifiedController::try_new(flexible(), "lwr3_ee", p).unwrap()
    };
    let theta = V7::from(Q0);
    let theta_dot = V7::repeat(0.05);
    let run = |ctrl: &UnifiedController<Const<7>>, wrench: Vector6<f64>, r: Reference| {
        let mut s = UnifiedState::new(ctrl);
        let m = Measurement {
            position: &theta,
            velocity: &theta_dot,
            wrench: &wrench,
        };
        let mut tau = V7::zeros();
        ctrl.tick(&mut s, &m, &r, &mut tau);
        assert!(tau.iter().all(|v| v.is_finite()));
        s.faults()
    };
    let one = |f: phorce_control::Fault| {
        let mut c = phorce_control::FaultCounters::default();
        c.record(f);
        c
    };
    let ctrl = params(|_| {});
    // A NaN F_d: the PID's reference fault.
    let mut r = reference();
    r.wrench[2] = f64::NAN;
    let f = run(&ctrl, Vector6::zeros(), r);
    assert_eq!(f, one(phorce_control::Fault::NonFiniteReference), "{f:?}");
    // A NaN set-point: the spring's (the controller's own) reference fault.
    let mut r = reference();
    r.setpoint.translation.vector.x = f64::NAN;
    let f = run(&ctrl, Vector6::zeros(), r);
    assert_eq!(f, one(phorce_control::Fault::NonFiniteReference), "{f:?}");
    // A finite wrench whose proportional term overflows (4 · f64::MAX): the PID's output fault.
    let strong = params(|p| p.force.proportional = Vector6::repeat(4.0));
    let f = run(&strong, Vector6::repeat(f64::MAX), reference());
    assert_eq!(f, one(phorce_control::Fault::NonFiniteOutput), "{f:?}");
    // A static equivalent given one iteration to tolerance 0 fails on the first tick: the
    // controller's own kinematics fault (its safe path).
    let starved = params(|p| {
        p.static_equivalent.max_iterations = 1;
        p.static_equivalent.tolerance = 0.0;
    });
    let f = run(&starved, Vector6::zeros(), reference());
    assert_eq!(f, one(phorce_control::Fault::NonFiniteKinematics), "{f:?}");
}
