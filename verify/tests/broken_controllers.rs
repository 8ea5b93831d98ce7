//! The controller side of issue 6: the audits fail on deliberately broken controllers — each
//! with a counterexample — and the unbroken controllers pass the same audits, for the rigid
//! and the flexible-joint lwr3 (`Const<7>`).
//!
//! | defect | how it is built | audit that catches it |
//! |---|---|---|
//! | tank removed | the wiring `Variant::UnifiedWithoutTank` (eq. (9)) | instantaneous, continuous form |
//! | sign error in the damping (`+D_x ẋ`) | the block [`SignFlippedDamper`] in the damper's place | instantaneous |
//! | `γ` switch removed (`γ ≡ 1`) | the block [`AlwaysBypass`] in the derivative switch's place | instantaneous, with the tank full (`β = 0`) |
//! | tank books the force part's energy with the wrong sign | the block [`ReversedBookingTank`] in the tank's place | per-tick discrete balance of a closed-loop run |
//!
//! Each broken controller is the production controller with one block swapped, here in the
//! test (`UnifiedController::with_damper`, `with_derivative_switch`, `with_tank`): the
//! production path has no branch for a defect.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Const, Matrix3, Matrix6, SVector, Vector3, Vector6};
use std::sync::Arc;

use phorce_control::blocks::{Damper, DamperOutput, DerivativeSwitch, LinearDamper, TankBlock};
use phorce_control::{
    ControlledRobot, ControllerBlock, DampingParams, ForceRoute, Measurement, MotorSide, Reference,
    UnifiedController, UnifiedParams, UnifiedState, Variant,
};
use phorce_core::integrators::Rk4;
use phorce_core::simulation::Simulation;
use phorce_dynamics::blocks::{FlexibleJointDiagram, RigidBodyBlock};
use phorce_dynamics::environment::Wall;
use phorce_dynamics::{FlexibleJointModel, RobotModel, urdf};
use phorce_tanks::{DisplacementBound, SampledInput, SampledTank, SampledTankState, TankConfig};
use phorce_verify::Verdict;
use phorce_verify::controller::closed_loop::flexible_closed_loop;
use phorce_verify::controller::{
    ControllerCaseRanges, TankTickRecorder, audit_controller, audit_controller_block,
    audit_tank_ticks, reference_near,
};
use phorce_verify::instantaneous::{InstantaneousAudit, InstantaneousReport, ViolationKind};

type V7 = SVector<f64, 7>;

/// A damper with a sign error: it applies `+D_x ẋ` (eq. (5) has `−D_x ẋ`) while it still
/// reports `ẋᵀD_xẋ` to the tank as dissipated (eq. (12)).
#[derive(Debug)]
struct SignFlippedDamper;

impl Damper for SignFlippedDamper {
    fn name(&self) -> &'static str {
        "sign-flipped"
    }

    fn apply(&self, d_x: &Matrix6<f64>, twist: &Vector6<f64>) -> DamperOutput {
        let honest = LinearDamper.apply(d_x, twist);
        DamperOutput {
            wrench: -honest.wrench,
            ..honest
        }
    }
}

/// The `γ` switch of eq. (16) removed as `γ ≡ 1`: the derivative term `K_d(Ḟ_d − Ḟ_ext)`
/// always bypasses the tank and its power is always offered to the tank as if dissipated,
/// whatever its sign. While the tank accepts (`β = 1`) the tank pays for a negative offer and
/// the block stays passive; when it is full (`β = 0`, eq. (13)) a negative
/// `ẋᵀK_d(Ḟ_d − Ḟ_ext)` is energy created. (`γ ≡ 0` would route the whole derivative term
/// through the tank — more conservative, still passive — so it is not a defect.)
#[derive(Debug)]
struct AlwaysBypass;

impl DerivativeSwitch for AlwaysBypass {
    fn name(&self) -> &'static str {
        "always-one"
    }

    fn gamma(&self, _derivative_power: f64) -> f64 {
        1.0
    }

    fn sampled_gamma(&self, _derivative_power: f64) -> f64 {
        1.0
    }
}

/// A tank that books the force part's delivered energy with the wrong sign: it hands the
/// sampled tank the displacement `−Δθ`, so it books `−w_kᵀΔθ_k` and a force part that drains
/// the tank fills it instead.
#[derive(Debug)]
struct ReversedBookingTank {
    inner: SampledTank<Const<7>>,
}

impl ReversedBookingTank {
    /// The tank `c` was built with (the same limits, bound and reserve), broken.
    fn of(c: &UnifiedController<Const<7>>) -> Self {
        let t = c.params().tank;
        let bound =
            DisplacementBound::from_flow_limits(V7::repeat(t.max_joint_speed), c.period()).unwrap();
        Self {
            inner: SampledTank::try_new(*c.tank_config(), bound, t.reserve_factor).unwrap(),
        }
    }
}

impl TankBlock<Const<7>> for ReversedBookingTank {
    fn name(&self) -> &'static str {
        "reversed-booking"
    }

    fn config(&self) -> &TankConfig {
        self.inner.config()
    }

    fn initial_state(&self) -> SampledTankState<Const<7>> {
        self.inner.initial_state()
    }

    fn tick(
        &self,
        state: &mut SampledTankState<Const<7>>,
        input: &SampledInput<'_, Const<7>>,
        flow: Option<&nalgebra::OVector<f64, Const<7>>>,
    ) -> phorce_tanks::TickReport {
        let flipped = -input.displacement;
        let input = SampledInput {
            displacement: &flipped,
            ..*input
        };
        match flow {
            Some(f) => self.inner.tick_with_flow(state, &input, f),
            None => self.inner.tick(state, &input),
        }
    }
}

const Q0: [f64; 7] = [0.0, 0.3, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0];
const SEED: u64 = 0x0006_b20c;

fn lwr3() -> RobotModel<Const<7>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf");
    urdf::load_file::<Const<7>>(path).unwrap()
}

fn lwr3_flexible() -> FlexibleJointModel<Const<7>> {
    let json = include_str!("../../models/lwr3_flexible.json");
    FlexibleJointModel::from_json_str(lwr3(), json).unwrap()
}

fn rigid() -> ControlledRobot<Const<7>> {
    ControlledRobot::Rigid(lwr3())
}

fn flexible() -> ControlledRobot<Const<7>> {
    ControlledRobot::Flexible(lwr3_flexible())
}

/// Table I's gains (`K_p = 1`, `K_d = 0.5`, `K_i = 20` on all axes) and tank limits
/// `T_l = 1e-3 J`, `T^u = 10 J`, critical damping, `ρ` on.
fn controller(robot: ControlledRobot<Const<7>>, variant: Variant) -> UnifiedController<Const<7>> {
    let mut p = UnifiedParams {
        variant,
        ..UnifiedParams::default()
    };
    p.force.proportional = Vector6::repeat(1.0);
    p.force.derivative = Vector6::repeat(0.5);
    p.force.integral = Vector6::repeat(20.0);
    p.tank.upper_limit = 10.0;
    UnifiedController::try_new(robot, "lwr3_ee", p).unwrap()
}

fn reference(c: &UnifiedController<Const<7>>) -> Reference {
    // The set-point 15 cm below the end effector at Q0, pushing with 5 N along z (Fig. 7).
    reference_near(
        c,
        &V7::from(Q0),
        Vector3::new(0.0, 0.0, -0.15),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    )
    .unwrap()
}

fn audit(c: &UnifiedController<Const<7>>, ranges: &ControllerCaseRanges) -> InstantaneousReport {
    let r = audit_controller(c, &reference(c), ranges, 128, SEED).unwrap();
    println!("{r}");
    r
}

fn default_ranges(c: &UnifiedController<Const<7>>) -> ControllerCaseRanges {
    ControllerCaseRanges::around(&Q0, c)
}

/// The tank mostly full: `T ∈ [T^u/2, 2T^u]`, half the cases with `β = 0`.
fn full_tank_ranges(c: &UnifiedController<Const<7>>) -> ControllerCaseRanges {
    let u = c.tank_config().upper_limit();
    ControllerCaseRanges {
        tank_energy: (0.5 * u, 2.0 * u),
        ..default_ranges(c)
    }
}

fn assert_violation(r: &InstantaneousReport) {
    assert_eq!(r.verdict, Verdict::Violation, "{r}");
    let c = r.counterexample.as_ref().expect("a counterexample");
    assert_eq!(c.kind, ViolationKind::SupplyRate, "{r}");
    assert!(c.margin < -c.tolerance, "{r}");
}

#[test]
fn the_unbroken_controllers_pass_the_instantaneous_audit() {
    for robot in [rigid, flexible] {
        for variant in [Variant::UnifiedWithTank, Variant::ImpedanceOnly] {
            let c = controller(robot(), variant);
            let r = audit(&c, &default_ranges(&c));
            assert!(r.verdict.is_pass(), "{r}");
            let r = audit(&c, &full_tank_ranges(&c));
            assert!(r.verdict.is_pass(), "{r}");
        }
    }
}

#[test]
fn block_iv_with_the_motor_included_passes_and_fails_without_tank() {
    let c = controller(flexible(), Variant::UnifiedWithTank);
    let reference = reference(&c);
    let ranges = default_ranges(&c);
    let block = ControllerBlock::try_new(c, reference, MotorSide::Included).unwrap();
    let r = audit_controller_block(&block, &ranges, 96, SEED).unwrap();
    println!("{r}");
    assert!(r.verdict.is_pass(), "{r}");
    let c = controller(flexible(), Variant::UnifiedWithoutTank);
    let block = ControllerBlock::try_new(c, reference, MotorSide::Included).unwrap();
    let r = audit_controller_block(&block, &ranges, 96, SEED).unwrap();
    println!("{r}");
    assert_violation(&r);
}

#[test]
fn every_table_ii_wiring_is_built_from_the_blocks_and_audited() {
    // A force part without the tank (eq. (9), and plain force control) is not passive in
    // general (Sec. III-C); impedance alone, and the force part through the tank, are.
    for variant in [
        Variant::ImpedanceOnly,
        Variant::ForceOnly,
        Variant::UnifiedWithoutTank,
        Variant::UnifiedWithTank,
    ] {
        let c = controller(flexible(), variant);
        let w = c.wiring();
        assert_eq!(w, variant.wiring());
        let tank_wired = c.block_names().2.is_some();
        assert_eq!(
            tank_wired,
            w.force == Some(ForceRoute::ThroughTank),
            "{variant:?}"
        );
        let passive = w.force.is_none() || tank_wired;
        let r = audit(&c, &default_ranges(&c));
        if passive {
            assert!(r.verdict.is_pass(), "{variant:?}: {r}");
        } else {
            assert_violation(&r);
        }
    }
}

#[test]
fn tank_removed_is_caught() {
    for robot in [rigid, flexible] {
        let c = controller(robot(), Variant::UnifiedWithoutTank);
        let r = audit(&c, &default_ranges(&c));
        assert_violation(&r);
    }
}

#[test]
fn sign_error_in_the_damping_is_caught() {
    for robot in [rigid, flexible] {
        let c =
            controller(robot(), Variant::UnifiedWithTank).with_damper(Arc::new(SignFlippedDamper));
        let r = audit(&c, &default_ranges(&c));
        assert_violation(&r);
        // The energy created is the damping power, twice (once by the wrong sign, once by
        // the tank still booking it as dissipated) while the tank accepts.
        let ce = r.counterexample.unwrap();
        assert!(ce.hdot > ce.supplied, "{ce:?}");
    }
}

#[test]
fn gamma_switch_removed_is_caught_when_the_tank_is_full() {
    for robot in [rigid, flexible] {
        let c = controller(robot(), Variant::UnifiedWithTank)
            .with_derivative_switch(Arc::new(AlwaysBypass))
            .unwrap();
        let r = audit(&c, &full_tank_ranges(&c));
        assert_violation(&r);
        // β = 0 at the counterexample: the tank is above T^u.
        let ce = r.counterexample.unwrap();
        let x_t = *ce.x.last().unwrap();
        assert!(0.5 * x_t * x_t > c.tank_config().upper_limit(), "{ce:?}");
        // The state is labelled by block and component: the tank's x_t, the PID's integral.
        assert_eq!(ce.state_labels.last().map(String::as_str), Some("tank.x"));
        assert!(
            ce.state_labels.iter().any(|l| l == "pid.integral.z"),
            "{ce:?}"
        );
        // With the tank accepting (β = 1) the same defect is passive: the tank pays for the
        // negative offer. The audit says so rather than crying wolf.
        let mut ranges = default_ranges(&c);
        ranges.tank_energy = (
            2.0 * c.tank_config().lower_limit(),
            0.9 * c.tank_config().upper_limit(),
        );
        let r = audit(&c, &ranges);
        assert!(r.verdict.is_pass(), "{r}");
    }
}

/// Runs the sampled controller at 1 kHz on the plant for `ticks` ticks (twenty RK4
/// steps per tick), free space, and audits the tank's per-tick balance.
fn sampled_run(
    robot: ControlledRobot<Const<7>>,
    broken_tank: bool,
    ticks: usize,
) -> phorce_verify::trajectory::TrajectoryReport {
    let mut c = controller(robot, Variant::UnifiedWithTank);
    if matches!(c.robot(), ControlledRobot::Rigid(_)) {
        // Critical damping designed on M(q) alone is too fast for 1 kHz sampling on the light
        // wrist of the rigid arm (the flexible one adds the rotor inertia B): constant damping.
        // The same for the rotational stiffness: 200 N·m/rad on the wrist's ~1e-3 kg·m² is
        // beyond the sampled spring's stability limit at 1 kHz.
        let mut p = *c.params();
        p.damping = DampingParams::Constant(Matrix6::from_diagonal(&Vector6::new(
            20.0, 20.0, 20.0, 0.05, 0.05, 0.05,
        )));
        p.impedance.translational_stiffness = Matrix3::from_diagonal_element(500.0);
        p.impedance.rotational_stiffness = Matrix3::from_diagonal_element(5.0);
        c = UnifiedController::try_new(rigid(), "lwr3_ee", p).unwrap();
    }
    if broken_tank {
        let broken = Arc::new(ReversedBookingTank::of(&c));
        c = c.with_tank(broken).unwrap();
    }
    let reference = reference(&c);
    let mut s = UnifiedState::new(&c);
    let mut rec = TankTickRecorder::<Const<7>>::new(7, ticks);
    let h = c.period() / 20.0;
    let (plant, x0, theta_at): (phorce_core::diagram::Diagram, Vec<f64>, usize) = match c.robot() {
        ControlledRobot::Flexible(f) => {
            let fj = FlexibleJointDiagram::try_new(f).unwrap();
            let mut x = vec![0.0; 35];
            fj.state_into(&Q0, &[0.0; 7], &Q0, &[0.0; 7], &mut x);
            (fj.diagram, x, 21)
        }
        robot @ (ControlledRobot::Rigid(_) | ControlledRobot::RigidWithArmature(_)) => {
            let mut b = phorce_core::diagram::DiagramBuilder::new();
            let mut body = RigidBodyBlock::new(robot.rigid().clone());
            if let Some(a) = robot.added_inertia() {
                body = body.with_armature(a.as_slice()).unwrap();
            }
            let r = b.add("robot", body);
            b.export("tau", r.port(RigidBodyBlock::JOINT));
            let mut x = vec![0.0; 14];
            x[..7].copy_from_slice(&Q0);
            (b.build().unwrap(), x, 0)
        }
    };
    let mut sim = Simulation::new(plant, Rk4::default(), h, &x0).unwrap();
    let mut tau = V7::zeros();
    for k in 0..ticks {
        let x = sim.state();
        let position = V7::from_column_slice(&x[theta_at..theta_at + 7]);
        let velocity = V7::from_column_slice(&x[theta_at + 7..theta_at + 14]);
        let m = Measurement {
            position: &position,
            velocity: &velocity,
            wrench: &Vector6::zeros(),
        };
        c.tick(&mut s, &m, &reference, &mut tau);
        rec.record(k as f64 * c.period(), &s, &position).unwrap();
        sim.set_input(tau.as_slice()).unwrap();
        for _ in 0..20 {
            sim.step().unwrap();
        }
    }
    let r = audit_tank_ticks("sampled tank", rec.samples()).unwrap();
    println!("{r}");
    r
}

#[test]
fn the_unbroken_sampled_tank_books_exactly_what_the_force_part_delivered() {
    for robot in [rigid, flexible] {
        let r = sampled_run(robot(), false, 150);
        assert!(r.verdict.is_pass(), "{r}");
    }
}

#[test]
fn reversed_booking_is_caught_by_the_per_tick_balance() {
    for robot in [rigid, flexible] {
        let r = sampled_run(robot(), true, 150);
        assert_eq!(r.verdict, Verdict::Violation, "{r}");
        let w = r.worst.expect("the worst violation");
        assert!(w.margin < 0.0, "{r}");
    }
}

#[test]
fn the_flexible_closed_loop_with_a_wall_passes_and_fails_without_tank() {
    let model = lwr3_flexible();
    for (variant, pass) in [
        (Variant::UnifiedWithTank, true),
        (Variant::UnifiedWithoutTank, false),
    ] {
        let c = controller(flexible(), variant);
        let reference = reference(&c);
        let ranges = default_ranges(&c);
        let frame = c.frame();
        // The wall through the end effector at Q0, facing up: about half the cases touch it.
        let p = reference.setpoint.translation.vector + Vector3::new(0.0, 0.0, 0.15);
        let wall = Wall::try_new(p, Vector3::z(), 2.5e3, 20.0).unwrap();
        let cl = flexible_closed_loop(&model, c, reference, wall).unwrap();
        let cases = cl.cases(&model, frame, &ranges, 0.02).unwrap();
        let r = InstantaneousAudit::new(&cl.diagram)
            .with_name(format!("flexible closed loop ({})", variant.name()))
            .with_cases(64)
            .with_max_shrink_iters(128)
            .with_seed(SEED)
            .with_balance(true)
            .run(cases)
            .unwrap();
        println!("{r}");
        if pass {
            assert!(r.verdict.is_pass(), "{r}");
        } else {
            assert_eq!(r.verdict, Verdict::Violation, "{r}");
        }
    }
}
