//! The robot blocks and their compositions: energy conservation of the rigid robot under the
//! core integrators, the power balance of the flexible-joint diagram, and an environment wired
//! to the robot through the frame Jacobian.

use nalgebra::{Const, DVector, Dyn, Isometry3, SVector, Vector3};
use phorce_core::block::{Block, observe_scratch_len};
use phorce_core::diagram::DiagramBuilder;
use phorce_core::integrators::{ImplicitMidpoint, Integrator, Rk4};
use phorce_core::simulation::Simulation;
use phorce_dynamics::blocks::{
    FlexibleJointDiagram, RigidBodyBlock, add_flexible_joint_robot, frame_jacobian_in, frame_pose,
    wire_environment,
};
use phorce_dynamics::environment::{
    Environment, EnvironmentBlock, EnvironmentSum, SpringDamper, TangentialFriction, Wall,
};
use phorce_dynamics::{FlexibleJointModel, RobotData, RobotModel, urdf};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn models_dir() -> String {
    format!("{}/../models", env!("CARGO_MANIFEST_DIR"))
}

fn lwr3<D: nalgebra::Dim>() -> RobotModel<D> {
    urdf::load_file(format!("{}/lwr3.urdf", models_dir())).unwrap()
}

fn flexible() -> FlexibleJointModel<Dyn> {
    let json = std::fs::read_to_string(format!("{}/lwr3_flexible.json", models_dir())).unwrap();
    FlexibleJointModel::from_json_str(lwr3(), &json).unwrap()
}

/// The paper's initial configuration (Table I) [rad].
fn q0() -> [f64; 7] {
    [0.0, 0.0, 0.0, -90.0, 0.0, 90.0, 0.0].map(f64::to_radians)
}

const QD0: [f64; 7] = [0.4, -0.3, 0.5, 0.6, -0.8, 0.7, 1.0];

/// max |H(t) − H(0)| of the unactuated, undamped rigid robot over `duration` with step `h`.
fn max_energy_error<I: Integrator>(integrator: I, h: f64, duration: f64) -> (f64, f64) {
    let robot = RigidBodyBlock::new(lwr3::<Dyn>());
    let mut x = vec![0.0; 14];
    robot.state_into(&q0(), &QD0, &mut x);
    let h0 = robot.storage(&x);
    let mut sim = Simulation::new(robot, integrator, h, &x).unwrap();
    let mut worst = 0.0_f64;
    for _ in 0..(duration / h).round() as usize {
        sim.step().unwrap();
        let x = sim.state().to_vec();
        let (system, ws) = sim.system_with_workspace();
        let e = system.storage_in(&x, ws);
        worst = worst.max((e - h0).abs());
        // The ledger books nothing in (no input, no dissipation): its residual is the drift.
        assert!((sim.ledger().residual() - (e - h0)).abs() <= 1e-12 * (1.0 + h0.abs()));
    }
    (worst, h0)
}

/// The unactuated, undamped robot conserves `½q̇ᵀMq̇ + V_g` up to the integrator's error.
///
/// The implicit midpoint rule is symmetric and of order 2; for this non-quadratic storage it
/// does not conserve `H` exactly, and over a fixed interval the energy error is `C·h²`. The
/// test asserts the order (halving `h` divides the worst error by `≈ 4`: asserted in
/// [3, 5]) and a bound `|ΔH| ≤ 4·10⁻⁴·H(0)·(h/1 ms)²` over 1 s, with `C` measured on this
/// motion (the robot falls from the paper's pose with `|q̇| ≈ 1.6 rad/s`, measured
/// `3.0·10⁻⁴·H(0)` at 1 ms) and 30 % margin: a first-order integrator, a wrong `q̈`, or an
/// inconsistent storage (all of which give `O(h)` or `O(1)` drift) fail it. RK4 is of order
/// 4: halving `h` divides the error by `≈ 16` (asserted in [10, 24]), bound
/// `3·10⁻⁵·H(0)` at 2 ms (measured `2.1·10⁻⁵·H(0)`).
#[test]
fn unactuated_rigid_robot_conserves_energy() {
    let duration = 1.0;
    let (e1, h0) = max_energy_error(ImplicitMidpoint::default(), 2e-3, duration);
    let (e2, _) = max_energy_error(ImplicitMidpoint::default(), 1e-3, duration);
    let ratio = e1 / e2;
    eprintln!(
        "midpoint: H0 = {h0:.6} J, max|ΔH| = {e1:.3e} (h = 2 ms), {e2:.3e} (h = 1 ms), ratio {ratio:.2}"
    );
    assert!(
        (3.0..=5.0).contains(&ratio),
        "midpoint energy error ratio {ratio}"
    );
    assert!(
        e2 <= 4e-4 * h0,
        "midpoint energy error {e2:e} J at h = 1 ms"
    );

    let (r1, _) = max_energy_error(Rk4::default(), 4e-3, duration);
    let (r2, _) = max_energy_error(Rk4::default(), 2e-3, duration);
    let ratio = r1 / r2;
    eprintln!("rk4: max|ΔH| = {r1:.3e} (h = 4 ms), {r2:.3e} (h = 2 ms), ratio {ratio:.2}");
    assert!(
        (10.0..=24.0).contains(&ratio),
        "RK4 energy error ratio {ratio}"
    );
    // Measured 2.1·10⁻⁵·H(0) at 2 ms; bound with 40 % margin.
    assert!(r2 <= 3e-5 * h0, "RK4 energy error {r2:e} J at h = 2 ms");
}

/// No secular drift: over 10 s the worst energy error of the implicit midpoint rule stays
/// within 3× the worst of the first second (measured: 2.1×; a drift linear in time would give
/// ≈ 10×). The scheme is not symplectic in `(q, q̇)`, but it is symmetric, and for this
/// reversible system the energy error stays bounded.
#[test]
fn midpoint_energy_error_does_not_grow() {
    let (first, _) = max_energy_error(ImplicitMidpoint::default(), 2e-3, 1.0);
    let (all, _) = max_energy_error(ImplicitMidpoint::default(), 2e-3, 10.0);
    eprintln!("midpoint drift: 1 s {first:.3e}, 10 s {all:.3e}");
    assert!(
        all <= 3.0 * first,
        "energy error grows: {first:e} over 1 s, {all:e} over 10 s"
    );
}

/// `Const<7>` and `Dyn` blocks agree.
#[test]
fn const_and_dyn_rigid_blocks_agree() {
    let d = RigidBodyBlock::new(lwr3::<Dyn>());
    let c = RigidBodyBlock::new(lwr3::<Const<7>>());
    let mut x = vec![0.0; 14];
    d.state_into(&q0(), &QD0, &mut x);
    let tau = [1.0, -2.0, 0.5, 0.3, -0.1, 0.2, 0.05];
    let (mut dx_d, mut dx_c) = (vec![0.0; 14], vec![0.0; 14]);
    d.derivative(0.0, &x, &tau, &mut dx_d, &mut []);
    c.derivative(0.0, &x, &tau, &mut dx_c, &mut []);
    assert_eq!(dx_d, dx_c);
    assert_eq!(d.storage(&x), c.storage(&x));
    assert_eq!(d.state_label(9), "qd[lwr3_joint_3]");
}

/// `Ḣ` by central differences along `ẋ = f(x, u)` against `yᵀu − d`, with a tolerance of
/// `|Ḧ|·ε_fd` estimated from the same differences plus rounding.
fn check_balance(block: &dyn Block, x: &[f64], u: &[f64]) -> Result<(), TestCaseError> {
    let n = x.len();
    let mut scratch = vec![0.0; observe_scratch_len(block)];
    let mut dx = vec![0.0; n];
    block.derivative(0.0, x, u, &mut dx, &mut scratch);
    let mut y = vec![0.0; u.len()];
    block.output(0.0, x, u, &mut y, &mut scratch);
    let supplied: f64 = y.iter().zip(u).map(|(a, b)| a * b).sum();
    let d = block.dissipation(0.0, x, u, &mut scratch);
    let along = |eps: f64| -> f64 {
        let xp: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + eps * b).collect();
        let xm: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a - eps * b).collect();
        (block.storage(&xp) - block.storage(&xm)) / (2.0 * eps)
    };
    let (eps, fd, fd2) = (1e-6, along(1e-6), along(2e-6));
    // Central differences err by ≈ c·eps², so |fd − fd2| ≈ 3c·eps² estimates the error; the
    // storage rounds at ~ε|H|, amplified by 1/eps.
    let tol = 2.0 * (fd - fd2).abs()
        + 1e3 * f64::EPSILON * (1.0 + block.storage(x).abs()) / eps
        + 1e-9 * (supplied.abs() + d.abs());
    prop_assert!(d >= 0.0);
    prop_assert!(
        (fd - (supplied - d)).abs() <= tol,
        "Ḣ = {fd:e}, yᵀu − d = {:e} (yᵀu = {supplied:e}, d = {d:e}), tolerance {tol:e}",
        supplied - d
    );
    Ok(())
}

fn random_joint(range: f64) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-range..range, 7)
}

proptest! {
    #![proptest_config(Config { cases: 64, rng_seed: RngSeed::Fixed(0xf1e7), ..Config::default() })]

    /// The flexible-joint diagram (damped): `Ḣ = θ̇ᵀτ_m − φ̇ᵀDφ̇` on random states and motor
    /// torques; each block alone satisfies its own balance too.
    #[test]
    fn flexible_joint_diagram_power_balance(
        q in random_joint(2.5), qd in random_joint(2.0), defl in random_joint(0.01),
        thd in random_joint(2.0), tau in random_joint(50.0),
    ) {
        let fj = FlexibleJointDiagram::try_new(&flexible()).unwrap();
        let theta: Vec<f64> = q.iter().zip(&defl).map(|(a, b)| a + b).collect();
        let mut x = vec![0.0; 35];
        fj.state_into(&q, &qd, &theta, &thd, &mut x);
        check_balance(&fj.diagram, &x, &tau)?;
        // Rigid block alone, with a random torque.
        let rigid = RigidBodyBlock::new(lwr3::<Dyn>());
        check_balance(&rigid, &x[..14], &tau)?;
    }
}

/// A short run of the damped flexible-joint robot under a constant motor torque: the ledger
/// closes per block. Spring and motor have quadratic storage, so the implicit midpoint rule
/// books them to round-off; the links' storage is not quadratic, so their residual is the
/// integration error, `O(h²)` over the run (asserted for `h` and `h/2`).
#[test]
fn flexible_joint_ledger_closes() {
    let residuals: Vec<(f64, f64, f64)> = [2e-4, 1e-4]
        .iter()
        .map(|&h| {
            let fj = FlexibleJointDiagram::try_new(&flexible()).unwrap();
            let mut x = vec![0.0; 35];
            let theta: Vec<f64> = q0().iter().map(|q| q + 0.002).collect();
            fj.state_into(&q0(), &QD0, &theta, &[0.0; 7], &mut x);
            let mut sim = Simulation::new(fj.diagram, ImplicitMidpoint::default(), h, &x).unwrap();
            sim.set_input(&[5.0, -3.0, 2.0, 1.0, -0.5, 0.3, 0.2])
                .unwrap();
            sim.run_for(0.05).unwrap();
            let l = sim.ledger();
            let row = |name: &str| l.row(name).unwrap().residual().abs();
            let supplied_outside = l.row("motor").unwrap().supplied[0];
            // Internal bonds cancel: total supplied = what the motor torque put in.
            assert!(
                (l.supplied() - supplied_outside).abs() <= 1e-12 * (1.0 + supplied_outside.abs())
            );
            assert!(l.dissipated() > 0.0);
            assert!(row("spring") <= 1e-9 && row("motor") <= 1e-9, "{l:?}");
            // φ − (θ − q) is a linear invariant: preserved to round-off.
            let s = sim.state();
            for i in 0..7 {
                assert!((s[14 + i] - (s[21 + i] - s[i])).abs() < 1e-12);
            }
            (row("link"), l.residual().abs(), l.storage_initial())
        })
        .collect();
    let (l1, t1, h0) = residuals[0];
    let (l2, t2, _) = residuals[1];
    eprintln!(
        "flexible ledger: link residual {l1:.3e} → {l2:.3e}, total {t1:.3e} → {t2:.3e}, H0 = {h0:.3}"
    );
    assert!(t2 <= 1e-6 * (1.0 + h0.abs()), "total residual {t2:e}");
    assert!(
        l1 / l2 >= 3.0,
        "link residual must shrink at second order: {l1:e} → {l2:e}"
    );
}

/// An environment wired to the rigid robot through the modulated transformer `J(q)`: the
/// interconnection conserves power (the energies supplied through all ports sum to zero at
/// every quadrature point, so the ledger's total supply is round-off), the closed system's
/// energy decreases exactly by what the environment dissipates, and the environment's pose
/// (integrated from the twist) tracks the forward kinematics.
#[test]
fn environment_through_the_jacobian_conserves_power() {
    let model = lwr3::<Dyn>();
    let ee = model.frame_id("lwr3_ee").unwrap();
    let mut data = RobotData::new(&model);
    let q = DVector::from_row_slice(&q0());
    let pose0 = frame_pose(&model, &mut data, &q, ee).unwrap();
    let p0 = pose0.translation.vector;
    // A damped spring to a point 2 cm below, a floor 1 cm below with friction.
    let spring = SpringDamper::isotropic(
        Isometry3::from_parts((p0 - Vector3::new(0.0, 0.0, 0.02)).into(), pose0.rotation),
        300.0,
        5.0,
        5.0,
        0.2,
    )
    .unwrap();
    let floor = Wall::try_new(p0 - Vector3::new(0.0, 0.0, 0.01), Vector3::z(), 2e3, 10.0).unwrap();
    let env = EnvironmentSum::new()
        .with(spring)
        .with(TangentialFriction::try_new(floor, 0.3, 1e-3, 0.5).unwrap());

    let diagram = rigid_on(env, &model, ee);
    assert_eq!(diagram.ports().len(), 0);
    let mut x = vec![0.0; 21];
    x[..7].copy_from_slice(&q0());
    x[7..14].copy_from_slice(&[0.1, -0.2, 0.1, 0.3, 0.0, -0.2, 0.1]);
    EnvironmentBlock::<Wall>::state_from_pose(&pose0, &mut x[14..]);

    // Instantaneous: Ḣ = −d for the closed system on the initial state.
    check_balance(&diagram, &x, &[]).unwrap();

    let mut sim = Simulation::new(diagram, ImplicitMidpoint::default(), 5e-4, &x).unwrap();
    sim.run_for(0.5).unwrap();
    let l = sim.ledger();
    let robot_in = l.row("robot").unwrap().supplied_total();
    let env_in = l.row("env").unwrap().supplied_total();
    eprintln!(
        "robot ← {robot_in:.6} J, env ← {env_in:.6} J, dissipated {:.6} J, residual {:.3e}",
        l.dissipated(),
        l.residual()
    );
    assert!(
        robot_in.abs() > 1e-3,
        "the environment must act on the robot"
    );
    assert!(
        (robot_in + env_in).abs() <= 1e-12 * (1.0 + robot_in.abs()),
        "transformer not power-conserving"
    );
    assert!(l.dissipated() > 0.0);
    assert!(l.residual().abs() <= 1e-5 * (1.0 + l.storage_initial().abs()));
    // The environment's integrated pose tracks FK(q) to integration accuracy.
    let s = sim.state();
    let q_end = DVector::from_row_slice(&s[..7]);
    let fk = frame_pose(&model, &mut data, &q_end, ee).unwrap();
    let integrated = EnvironmentBlock::<Wall>::pose_from_state(&s[14..]);
    let dp = (fk.translation.vector - integrated.translation.vector).norm();
    let dr = fk.rotation.angle_to(&integrated.rotation);
    assert!(dp < 1e-5 && dr < 1e-5, "pose drift {dp:e} m, {dr:e} rad");
}

/// The rigid `model` (block `robot`) with `env` (block `env`) on its joint port through the
/// frame Jacobian of `ee`.
fn rigid_on<E: phorce_dynamics::environment::Environment + 'static>(
    env: E,
    model: &RobotModel<Dyn>,
    ee: phorce_dynamics::FrameId,
) -> phorce_core::diagram::Diagram {
    let mut b = DiagramBuilder::new();
    let robot = b.add("robot", RigidBodyBlock::new(model.clone()));
    wire_environment(
        &mut b,
        "env",
        EnvironmentBlock::new(env),
        robot,
        RigidBodyBlock::JOINT,
        model,
        ee,
    )
    .unwrap();
    b.build().unwrap()
}

/// The flexible LWR III with a damped wall (5 kN/m, 20 N·s/m) at its frame's height in the
/// initial configuration, on the links' `external` port; its model and frame.
fn flexible_on_a_wall() -> (
    phorce_core::diagram::Diagram,
    RobotModel<Dyn>,
    phorce_dynamics::FrameId,
) {
    let fjm = flexible();
    let model = fjm.rigid().clone();
    let ee = model.frame_id("lwr3_ee").unwrap();
    let mut data = RobotData::new(&model);
    let pose0 = frame_pose(&model, &mut data, &DVector::from_row_slice(&q0()), ee).unwrap();
    let mut b = DiagramBuilder::new();
    let h = add_flexible_joint_robot(&mut b, "robot/", &fjm, true).unwrap();
    b.export(
        "tau_m",
        h.motor.port(phorce_dynamics::blocks::MotorBlock::DRIVE),
    );
    let floor = Wall::try_new(pose0.translation.vector, Vector3::z(), 5e3, 20.0).unwrap();
    wire_environment(
        &mut b,
        "floor",
        EnvironmentBlock::new(floor),
        h.link,
        RigidBodyBlock::EXTERNAL,
        &model,
        ee,
    )
    .unwrap();
    let d = b.build().unwrap();
    (d, model, ee)
}

/// The flexible-joint robot with an environment on the links' `external` port.
#[test]
fn flexible_robot_with_environment_composes() {
    let (d, model, ee) = flexible_on_a_wall();
    let pose0 = frame_pose(
        &model,
        &mut RobotData::new(&model),
        &DVector::from_row_slice(&q0()),
        ee,
    )
    .unwrap();
    assert_eq!(d.state_dim(), 35 + 7);
    let mut x = vec![0.0; 42];
    x[..7].copy_from_slice(&q0());
    x[7..14].copy_from_slice(&QD0);
    x[21..28].copy_from_slice(&q0());
    EnvironmentBlock::<Wall>::state_from_pose(&pose0, &mut x[35..]);
    let tau: Vec<f64> = (0..7).map(|i| i as f64 - 3.0).collect();
    check_balance(&d, &x, &tau).unwrap();
    let _ = SVector::<f64, 3>::zeros();
}

/// The flexible-joint diagram is generic: `Const<7>` and `Dyn` give the same dynamics.
#[test]
fn const_and_dyn_flexible_diagrams_agree() {
    let json = std::fs::read_to_string(format!("{}/lwr3_flexible.json", models_dir())).unwrap();
    let fc = FlexibleJointModel::<Const<7>>::from_json_str(lwr3(), &json).unwrap();
    let c = FlexibleJointDiagram::try_new(&fc).unwrap();
    let d = FlexibleJointDiagram::try_new(&flexible()).unwrap();
    let mut x = vec![0.0; 35];
    d.state_into(&q0(), &QD0, &q0().map(|q| q + 0.01), &[0.1; 7], &mut x);
    let tau = [3.0, -2.0, 1.0, 0.0, 0.5, -0.5, 0.1];
    let (mut dc, mut dd) = (vec![0.0; 35], vec![0.0; 35]);
    let mut scratch =
        vec![0.0; observe_scratch_len(&d.diagram).max(observe_scratch_len(&c.diagram))];
    c.diagram.derivative(0.0, &x, &tau, &mut dc, &mut scratch);
    d.diagram.derivative(0.0, &x, &tau, &mut dd, &mut scratch);
    assert_eq!(dc, dd);
    assert_eq!(c.joints(), 7);
}

/// The core builder's checks apply: a flexible robot whose `external` port is left unwired is
/// refused with a message naming the port.
#[test]
fn unwired_external_port_is_refused() {
    let mut b = DiagramBuilder::new();
    let h = add_flexible_joint_robot(&mut b, "arm/", &flexible(), true).unwrap();
    b.export(
        "tau_m",
        h.motor.port(phorce_dynamics::blocks::MotorBlock::DRIVE),
    );
    let Err(e) = b.build() else {
        panic!("an unwired port must be refused")
    };
    let e = e.to_string();
    assert!(e.contains("arm/link") && e.contains("external"), "{e}");
}

proptest! {
    #![proptest_config(Config { cases: 48, rng_seed: RngSeed::Fixed(0x7a5f), ..Config::default() })]

    /// At random robot states (environment pose consistent with `FK(q)`, a floor just below
    /// and a spring-damper): the powers entering the robot and the environment through the
    /// transformer cancel to round-off, and the closed system's `Ḣ = −d`.
    #[test]
    fn jacobian_transformer_conserves_power_instantaneously(
        q in random_joint(2.5), qd in random_joint(2.0), depth in 0.0..0.005_f64,
    ) {
        use phorce_core::ledger::EnergyLedger;
        let model = lwr3::<Dyn>();
        let ee = model.frame_id("lwr3_ee").unwrap();
        let mut data = RobotData::new(&model);
        let pose = frame_pose(&model, &mut data, &DVector::from_row_slice(&q), ee).unwrap();
        let p = pose.translation.vector;
        let floor = Wall::try_new(p + Vector3::new(0.0, 0.0, depth), Vector3::z(), 5e3, 30.0).unwrap();
        let spring = SpringDamper::isotropic(Isometry3::identity(), 50.0, 2.0, 3.0, 0.1).unwrap();
        let env = EnvironmentSum::new().with(TangentialFriction::try_new(floor, 0.4, 1e-3, 1.0).unwrap()).with(spring);
        let mut b = DiagramBuilder::new();
        let robot = b.add("robot", RigidBodyBlock::new(model.clone()));
        wire_environment(&mut b, "env", EnvironmentBlock::new(env), robot, RigidBodyBlock::JOINT, &model, ee).unwrap();
        let d = b.build().unwrap();
        let mut x = vec![0.0; 21];
        x[..7].copy_from_slice(&q);
        x[7..14].copy_from_slice(&qd);
        EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x[14..]);
        let mut specs = Vec::new();
        d.ledger_rows("", &mut specs);
        let mut ledger = EnergyLedger::new(&specs);
        let mut scratch = vec![0.0; observe_scratch_len(&d)];
        d.observe(0.0, &x, &[], 1.0, &mut scratch, ledger.rows_mut(), 0);
        let robot_in = ledger.row("robot").unwrap().supplied_total();
        let env_in = ledger.row("env").unwrap().supplied_total();
        prop_assert!((robot_in + env_in).abs() <= 1e-12 * (1.0 + robot_in.abs()), "robot ← {robot_in}, env ← {env_in}");
        prop_assert!(ledger.dissipated() >= 0.0);
        check_balance(&d, &x, &[])?;
    }
}

/// The rigid-body block with an armature `B` solves `(M(q) + B)q̈ = τ − (Cq̇ + g)`, stores
/// `½q̇ᵀ(M + B)q̇ + V_g` and keeps its power balance. Independent values: `M` from the CRBA
/// and the bias from the RNEA at `q̈ = 0`, multiplied back (not solved), the storage as the
/// quadratic form of that `M`. Tolerance 1e-10 relative: one Cholesky solve of a 7×7 matrix
/// with condition number ~1e3.
#[test]
fn armature_adds_to_the_mass_matrix_diagonal() {
    use phorce_dynamics::algorithms::{crba, potential_energy, rnea};
    let model = lwr3::<Dyn>();
    let a = [0.4, 0.4, 0.3, 0.3, 0.2, 0.2, 0.2];
    let robot = RigidBodyBlock::new(model.clone())
        .with_armature(&a)
        .unwrap();
    assert_eq!(robot.armature().unwrap().as_slice(), &a);
    let mut x = vec![0.0; 14];
    robot.state_into(&q0(), &QD0, &mut x);
    let tau = [1.0, -2.0, 0.5, 0.3, -0.1, 0.2, 0.05];
    let mut dx = vec![0.0; 14];
    robot.derivative(0.0, &x, &tau, &mut dx, &mut []);
    let (q, qd) = (
        DVector::from_row_slice(&q0()),
        DVector::from_row_slice(&QD0),
    );
    let ddq = DVector::from_row_slice(&dx[7..]);
    let mut data = RobotData::new(&model);
    let m = crba(&model, &mut data, &q).unwrap().clone()
        + nalgebra::DMatrix::from_diagonal(&DVector::from_row_slice(&a));
    let bias = rnea(&model, &mut data, &q, &qd, &DVector::zeros(7))
        .unwrap()
        .clone();
    let residual = &m * &ddq + &bias - DVector::from_row_slice(&tau);
    assert!(residual.amax() < 1e-10 * (1.0 + bias.amax()), "{residual}");
    let h = 0.5 * qd.dot(&(&m * &qd)) + potential_energy(&model, &mut data, &q).unwrap();
    assert!((robot.storage(&x) - h).abs() < 1e-12 * h.abs());
    check_balance(&robot, &x, &tau).unwrap();
    // Without the armature the block is the links alone: another q̈.
    let mut bare = vec![0.0; 14];
    RigidBodyBlock::new(model.clone()).derivative(0.0, &x, &tau, &mut bare, &mut []);
    assert!((bare[13] - dx[13]).abs() > 1e-3);
    // Bad armature: wrong length, negative, NaN.
    for (bad, what) in [
        (
            vec![0.1; 6],
            "wrong size for armature: expected nv = 7, got 6",
        ),
        (
            vec![0.1, -0.1, 0.1, 0.1, 0.1, 0.1, 0.1],
            "invalid armature[1] = -0.1",
        ),
        (
            vec![0.1, 0.1, f64::NAN, 0.1, 0.1, 0.1, 0.1],
            "invalid armature[2] = NaN",
        ),
    ] {
        let e = RigidBodyBlock::new(model.clone())
            .with_armature(&bad)
            .unwrap_err();
        assert!(e.to_string().contains(what), "{e}");
    }
}

/// The flexible-joint robot's declared linear part (links with `M(q₀)` frozen, joint springs
/// and dampers, rotors, composed by the diagram) against central differences of the
/// diagram's own derivative at rest (`q̇ = θ̇ = 0`, where the Coriolis terms have no
/// first-order part): the columns of `φ`, `q̇`, `θ`, `θ̇` agree, and the `q` columns of the
/// linear part are zero (gravity and `∂M/∂q` are left to the explicit part).
#[test]
fn the_flexible_robot_declares_its_joint_springs_and_inertias() {
    use phorce_core::block::LinearPart;
    let f = FlexibleJointDiagram::<Dyn>::try_new(&flexible()).unwrap();
    let d = &f.diagram;
    assert!(d.has_linear_part());
    let n = 7;
    let mut x = vec![0.0; 5 * n];
    let theta: Vec<f64> = q0().iter().map(|q| q + 1e-3).collect();
    f.state_into(&q0(), &[0.0; 7], &theta, &[0.0; 7], &mut x);
    let (nx, nu) = (5 * n, n);
    let mut buf = vec![0.0; LinearPart::len(nx, nu)];
    // NaN: a composition that read scratch it did not write would show it.
    let mut scratch = vec![f64::NAN; d.linear_scratch_len()];
    d.linear_part(
        0.0,
        &x,
        LinearPart::split(&mut buf, nx, nu),
        &mut scratch,
        &mut d.workspace(),
    );
    let a = buf[..nx * nx].to_vec();
    let mut sc = vec![0.0; observe_scratch_len(d)];
    let u = [0.0; 7];
    let mut worst = 0.0_f64;
    for j in n..nx {
        let eps = 1e-6;
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[j] += eps;
        xm[j] -= eps;
        let (mut fp, mut fm) = (vec![0.0; nx], vec![0.0; nx]);
        d.derivative(0.0, &xp, &u, &mut fp, &mut sc);
        d.derivative(0.0, &xm, &u, &mut fm, &mut sc);
        for i in 0..nx {
            let fd = (fp[i] - fm[i]) / (2.0 * eps);
            let l = a[j * nx + i];
            // Central differences of a field linear in these directions: round-off of
            // ε·|f| / eps, with |f| up to ~1e5 (the stiff wrist): 1e-4 relative.
            worst = worst.max((fd - l).abs() / fd.abs().max(1.0));
        }
    }
    assert!(worst < 1e-4, "worst relative difference {worst:e}");
    for j in 0..n {
        assert!(
            a[j * nx..(j + 1) * nx].iter().all(|v| *v == 0.0),
            "q column {j}"
        );
    }
}

/// The rigid body keeps nothing between evaluations and needs its own workspace only for
/// speed: with a fresh workspace of its own, with one that an evaluation at another state
/// left behind, with a 1-joint pendulum's (whose sizes do not fit: a temporary one is used)
/// and with none (the plain path) its storage, derivative and linear part are the same bit
/// for bit. Against independent values: the storage is `½q̇ᵀ(M + diag a)q̇ + V_g` from CRBA
/// and the potential energy (agreement to round-off, 1e-12 relative), and the acceleration
/// satisfies inverse dynamics, `RNEA(q, q̇, q̈) + a∘q̈ = τ` (to 1e-9 relative to `|τ|`: one
/// Cholesky solve of a matrix with condition number ~1e3).
#[test]
fn rigid_body_evaluates_the_same_with_any_workspace() {
    use nalgebra::Matrix3;
    use phorce_core::block::{LinearPart, Workspace};
    use phorce_dynamics::ModelBuilder;
    use phorce_dynamics::algorithms::{crba, potential_energy, rnea};
    use phorce_dynamics::spatial::{Inertia, Se3};
    let armature = [0.3, 0.25, 0.2, 0.2, 0.1, 0.1, 0.05];
    let model = lwr3::<Dyn>();
    let robot = RigidBodyBlock::new(model.clone())
        .with_armature(&armature)
        .unwrap();
    let rod = Inertia::new(
        1.0,
        Vector3::new(0.0, 0.0, -0.25),
        Matrix3::identity() * 0.01,
    );
    let pendulum = RigidBodyBlock::new(
        ModelBuilder::new("pendulum")
            .link("base", Inertia::zero())
            .link("rod", rod)
            .revolute("hinge", "base", "rod", Se3::identity(), Vector3::y())
            .build::<Dyn>()
            .unwrap(),
    );
    let mut x = vec![0.0; 14];
    robot.state_into(&q0(), &QD0, &mut x);
    let tau = [3.0, -20.0, 1.5, 8.0, -0.5, 1.0, 0.2];
    let (nx, nu) = (14, 7);
    let eval = |ws: &mut Workspace| {
        let mut dx = vec![0.0; nx];
        robot.derivative_in(0.0, &x, &tau, &mut dx, &mut [], ws);
        let h = robot.storage_in(&x, ws);
        let mut part = vec![0.0; LinearPart::len(nx, nu)];
        robot.linear_part(0.0, &x, LinearPart::split(&mut part, nx, nu), &mut [], ws);
        (h, dx, part)
    };
    let fresh = eval(&mut robot.workspace());
    let mut dirty = robot.workspace();
    let mut other = x.clone();
    other[3] += 0.7;
    other[10] -= 2.0;
    robot.derivative_in(0.0, &other, &[0.0; 7], &mut [0.0; 14], &mut [], &mut dirty);
    assert_eq!(eval(&mut dirty), fresh, "a used workspace");
    assert_eq!(
        eval(&mut pendulum.workspace()),
        fresh,
        "another robot's workspace"
    );
    assert_eq!(eval(&mut Workspace::none()), fresh, "no workspace");
    let mut plain = vec![0.0; nx];
    robot.derivative(0.0, &x, &tau, &mut plain, &mut []);
    assert_eq!((robot.storage(&x), plain), (fresh.0, fresh.1.clone()));
    // Independent values.
    let mut data = RobotData::new(&model);
    let q = DVector::from_column_slice(&x[..7]);
    let qd = DVector::from_column_slice(&x[7..]);
    let m = crba(&model, &mut data, &q).unwrap().clone();
    let mut kinetic = 0.5 * qd.dot(&(&m * &qd));
    for i in 0..7 {
        kinetic += 0.5 * armature[i] * qd[i] * qd[i];
    }
    let h = kinetic + potential_energy(&model, &mut data, &q).unwrap();
    assert!((fresh.0 - h).abs() <= 1e-12 * h.abs(), "{} vs {h}", fresh.0);
    let qdd = DVector::from_column_slice(&fresh.1[7..]);
    let inverse = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
    let scale = tau.iter().fold(0.0_f64, |a, t| a.max(t.abs()));
    for i in 0..7 {
        let r = inverse[i] + armature[i] * qdd[i] - tau[i];
        assert!(r.abs() <= 1e-9 * scale, "joint {i}: residual {r}");
    }
}

/// The robot's workspace reuses what it computed at a configuration (the articulated
/// inertias, the placements, the contact Jacobian) when it is evaluated there again, as an
/// integrator's stages at frozen positions do, and gives what a fresh workspace gives, bit
/// for bit: derivatives at one `q` with other velocities, the linear part there, after a
/// storage evaluation at another `q` (which drops the reuse), and at a `q` one ulp away.
/// Through a diagram with an environment on the frame Jacobian, so the modulation's own
/// workspace is exercised too. Against an independent value: the links' accelerations of a
/// reused evaluation satisfy inverse dynamics with the spring's wrench, `RNEA(q, q̇, q̈) =
/// J(q)ᵀF` up to 1e-9 relative (one ABA against one RNEA, both to round-off).
#[test]
fn a_repeated_configuration_reuses_the_workspace_bit_for_bit() {
    use phorce_core::block::{LinearPart, Workspace};
    let model = lwr3::<Dyn>();
    let ee = model.frame_id("lwr3_ee").unwrap();
    let mut data = RobotData::new(&model);
    let q = DVector::from_row_slice(&q0());
    let pose0 = frame_pose(&model, &mut data, &q, ee).unwrap();
    // A spring pulling the frame 2 cm down: a wrench at every state.
    let spring = SpringDamper::isotropic(
        Isometry3::from_parts(
            (pose0.translation.vector - Vector3::new(0.0, 0.0, 0.02)).into(),
            pose0.rotation,
        ),
        300.0,
        5.0,
        5.0,
        0.2,
    )
    .unwrap();
    let diagram = rigid_on(spring, &model, ee);
    let nx = diagram.state_dim();
    let state = |qd: [f64; 7], dq: f64| {
        let mut x = vec![0.0; nx];
        x[..7].copy_from_slice(&q0());
        x[1] += dq;
        x[7..14].copy_from_slice(&qd);
        EnvironmentBlock::<SpringDamper>::state_from_pose(&pose0, &mut x[14..]);
        x
    };
    let scratch_len = diagram.scratch_len();
    let derivative = |x: &[f64], ws: &mut Workspace| {
        let mut dx = vec![0.0; nx];
        diagram.derivative_in(0.0, x, &[], &mut dx, &mut vec![0.0; scratch_len], ws);
        dx
    };
    let linear = |x: &[f64], ws: &mut Workspace| {
        let mut part = vec![0.0; LinearPart::len(nx, 0)];
        let mut scratch = vec![0.0; diagram.linear_scratch_len()];
        diagram.linear_state_part(
            0.0,
            x,
            LinearPart::split(&mut part, nx, 0),
            &mut scratch,
            ws,
        );
        part[..2 * nx * nx].to_vec()
    };
    let fresh = |x: &[f64]| derivative(x, &mut diagram.workspace());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut ws = diagram.workspace();
    let a = state([0.1, -0.2, 0.1, 0.3, 0.0, -0.2, 0.1], 0.0);
    let b = state([-0.4, 0.3, 0.2, -0.1, 0.5, 0.1, -0.3], 0.0);
    let c = state([0.0, 0.0, 0.7, 0.0, -0.6, 0.0, 0.2], 0.0);
    assert_eq!(bits(&derivative(&a, &mut ws)), bits(&fresh(&a)));
    assert_eq!(bits(&derivative(&b, &mut ws)), bits(&fresh(&b)), "same q");
    assert_eq!(
        bits(&linear(&b, &mut ws)),
        bits(&linear(&b, &mut diagram.workspace())),
        "the linear part at the same q"
    );
    assert_eq!(bits(&derivative(&c, &mut ws)), bits(&fresh(&c)), "after it");
    // Another configuration's storage in between, then the first again.
    let far = state([0.1; 7], 0.3);
    let _ = diagram.storage_in(&far, &mut ws);
    assert_eq!(
        bits(&derivative(&b, &mut ws)),
        bits(&fresh(&b)),
        "after a storage"
    );
    let mut near = b.clone();
    near[3] = f64::from_bits(near[3].to_bits() + 1);
    assert_eq!(
        bits(&derivative(&near, &mut ws)),
        bits(&fresh(&near)),
        "one ulp"
    );
    assert_eq!(bits(&derivative(&b, &mut ws)), bits(&fresh(&b)), "and back");
    // Inverse dynamics at the reused evaluation: M q̈ + C q̇ + g = Jᵀ F.
    let dx = derivative(&c, &mut ws);
    let (qc, qdc) = (
        DVector::from_row_slice(&c[..7]),
        DVector::from_row_slice(&c[7..14]),
    );
    let qdd = DVector::from_row_slice(&dx[7..14]);
    let tau = phorce_dynamics::algorithms::rnea(&model, &mut data, &qc, &qdc, &qdd)
        .unwrap()
        .clone();
    let jac = phorce_dynamics::algorithms::frame_jacobian(
        &model,
        &mut data,
        &qc,
        ee,
        phorce_dynamics::algorithms::ReferenceFrame::WorldAligned,
    )
    .unwrap()
    .clone();
    let twist = &jac * &qdc;
    let pose = EnvironmentBlock::<SpringDamper>::pose_from_state(&c[14..]);
    let wrench = spring.contact(&pose, &twist).wrench;
    let residual = (&tau - jac.transpose() * wrench).amax();
    assert!(
        residual <= 1e-9 * tau.amax().max(1.0),
        "RNEA(q, q̇, q̈) is not J(q)ᵀF: residual {residual}"
    );
}

/// The composed linear part of the flexible robot on a wall, with a workspace that keeps the
/// unit columns whose propagation meets only parts with constant outputs (the springs', the
/// rotors' and the links': [`Block::linear_output_is_constant`]; every column here, the
/// contact Jacobian maps onto the wall, which declares no linear part) from one composition
/// to the next, is the one a fresh workspace composes, bit for bit, at states that differ in
/// every coordinate (so the links' `M(q)⁻¹`, whose rows are recomputed from the kept inputs,
/// and the contact Jacobian change); with and without the exported input's columns (`A` and
/// `Q`, then the whole part, whose input columns are kept too); and the input's columns
/// (`B`, `C`, `D`) against their closed forms.
#[test]
fn the_kept_linear_columns_give_a_fresh_composition_bit_for_bit() {
    use phorce_core::block::{LinearPart, Workspace};
    let (d, model, ee) = flexible_on_a_wall();
    let (nx, nu) = (d.state_dim(), 7);
    let state = |s: f64| {
        let mut x = vec![0.0; nx];
        for i in 0..7 {
            x[i] = q0()[i] + s * (0.1 + 0.05 * i as f64);
            x[7 + i] = QD0[i] * (1.0 + s);
            x[14 + i] = 1e-3 * s * (i as f64 - 3.0);
            x[21 + i] = x[i] + x[14 + i];
            x[28 + i] = -QD0[i] * s;
        }
        let q = DVector::from_row_slice(&x[..7]);
        let pose = frame_pose(&model, &mut RobotData::new(&model), &q, ee).unwrap();
        EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x[35..]);
        x
    };
    let compose = |x: &[f64], ws: &mut Workspace, inputs: bool| {
        let mut part = vec![0.0; LinearPart::len(nx, nu)];
        // NaN: a composition that read scratch it did not write would show it.
        let mut scratch = vec![f64::NAN; d.linear_scratch_len()];
        let lp = LinearPart::split(&mut part, nx, nu);
        if inputs {
            d.linear_part(0.0, x, lp, &mut scratch, ws);
        } else {
            d.linear_state_part(0.0, x, lp, &mut scratch, ws);
            // A and Q (B, C and D are its scratch).
            let q = part.split_off(part.len() - nx * nx);
            part.truncate(nx * nx);
            part.extend(q);
        }
        part.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    let mut kept = d.workspace();
    for (k, s) in [0.0, 0.3, -0.5, 0.8].into_iter().enumerate() {
        let x = state(s);
        for inputs in [false, true] {
            assert_eq!(
                compose(&x, &mut kept, inputs),
                compose(&x, &mut d.workspace(), inputs),
                "state {k}, inputs {inputs}"
            );
        }
    }
    // The exported input's columns, from the kept workspace and from a fresh one, against
    // their closed forms: the motor torque drives only the rotors, `∂θ̈/∂τ_m = B_m⁻¹`
    // (`B`), the port returns the rotors' velocities (`C`), no feedthrough (`D = 0`).
    let inertia = flexible().motor_inertia().clone();
    for ws in [&mut kept, &mut d.workspace()] {
        let bits = compose(&state(0.3), ws, true);
        let part: Vec<f64> = bits.iter().map(|b| f64::from_bits(*b)).collect();
        let (b, rest) = part[nx * nx..].split_at(nx * nu);
        let (c, rest) = rest.split_at(nu * nx);
        let dm = &rest[..nu * nu];
        for j in 0..nu {
            for i in 0..nx {
                let want = if i == 28 + j { 1.0 / inertia[j] } else { 0.0 };
                assert_eq!(b[j * nx + i], want, "B[{i}, {j}]");
            }
        }
        for j in 0..nx {
            for i in 0..nu {
                let want = if j == 28 + i { 1.0 } else { 0.0 };
                assert_eq!(c[j * nu + i], want, "C[{i}, {j}]");
            }
        }
        assert!(dm.iter().all(|v| *v == 0.0), "D = 0");
    }
}

/// What the robot blocks declare to the IMEX integrator and the diagram: exact rows are the
/// positions of the links and the rotor angles (their rates are their velocities, `q̇ = v`,
/// `θ̇ = w`), nothing else; the joint springs and the rotors have constant linear parts, the
/// links do not (`M(q)`), but their outputs are constant (`δy = δq̇`).
#[test]
fn the_robot_blocks_declare_their_exact_rows_and_constant_parts() {
    let (d, _, _) = flexible_on_a_wall();
    let nx = d.state_dim();
    let mut rows = vec![false; nx];
    d.exact_linear_rows(&mut rows);
    // (q, q̇) of the links, φ of the springs, (θ, θ̇) of the rotors, then the wall's pose.
    let want: Vec<bool> = (0..nx).map(|i| i < 7 || (21..28).contains(&i)).collect();
    assert_eq!(rows, want);
    let fjm = flexible();
    let spring =
        phorce_dynamics::blocks::JointSpringBlock::<Dyn>::try_new(fjm.stiffness().as_slice())
            .unwrap();
    let motor = phorce_dynamics::blocks::MotorBlock::<Dyn>::try_new(fjm.motor_inertia().as_slice())
        .unwrap();
    assert!(spring.linear_part_is_constant() && motor.linear_part_is_constant());
    let links = RigidBodyBlock::new(fjm.rigid().clone());
    assert!(!links.linear_part_is_constant(), "M(q)");
    assert!(
        links.linear_output_is_constant(),
        "the links' outputs are their velocities"
    );
    assert!(
        !d.linear_part_is_constant(),
        "the links' M(q) and the contact Jacobian"
    );
}

/// Two contacts on one robot (a wall at the end effector on the links' joint port, another at
/// the fourth link on their external port), each through a frame Jacobian computed in the
/// robot's workspace: the second frame's Jacobian does not pass for the first's. The
/// derivative with the diagram's workspace, repeated at one state (an integrator's stages at
/// frozen positions), at another and at `q = 0`, is the plain evaluation's (temporary
/// workspaces, every quantity fresh) bit for bit, and the contacts push (it is not the free
/// robot's).
#[test]
fn two_contact_frames_share_the_robot_s_workspace() {
    let model: RobotModel<Dyn> = lwr3();
    let (ee, mid) = (
        model.frame_id("lwr3_ee").unwrap(),
        model.frame_id("lwr3_link_4").unwrap(),
    );
    let q = DVector::from_row_slice(&q0());
    let wall_at = |frame| {
        let p = frame_pose(&model, &mut RobotData::new(&model), &q, frame).unwrap();
        // 5 mm into the wall along its normal.
        Wall::try_new(
            p.translation.vector + Vector3::new(0.0, 0.0, 0.005),
            Vector3::z(),
            5e3,
            20.0,
        )
        .unwrap()
    };
    let mut b = DiagramBuilder::new();
    let robot = b.add(
        "robot",
        RigidBodyBlock::new(model.clone()).with_external_port(),
    );
    for (name, frame, port) in [
        ("tip", ee, RigidBodyBlock::JOINT),
        ("elbow", mid, RigidBodyBlock::EXTERNAL),
    ] {
        let wall = EnvironmentBlock::new(wall_at(frame));
        wire_environment(&mut b, name, wall, robot, port, &model, frame).unwrap();
    }
    let d = b.build().unwrap();
    let nx = d.state_dim();
    let state = |s: f64| {
        let mut x = vec![0.0; nx];
        for i in 0..7 {
            x[i] = q0()[i] + s * 0.01 * (i as f64 - 3.0);
            x[7 + i] = QD0[i] * (1.0 + s);
        }
        for (k, frame) in [ee, mid].into_iter().enumerate() {
            let qs = DVector::from_row_slice(&x[..7]);
            let pose = frame_pose(&model, &mut RobotData::new(&model), &qs, frame).unwrap();
            let off = 14 + 7 * k;
            EnvironmentBlock::<Wall>::state_from_pose(&pose, &mut x[off..off + 7]);
        }
        x
    };
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut ws = d.workspace();
    let mut scratch = vec![0.0; d.scratch_len()];
    for s in [0.0, 0.0, 1.0, 1.0, 0.0] {
        let x = state(s);
        let (mut with, mut plain) = (vec![0.0; nx], vec![0.0; nx]);
        d.derivative_in(0.0, &x, &[], &mut with, &mut scratch, &mut ws);
        d.derivative(0.0, &x, &[], &mut plain, &mut scratch);
        assert_eq!(bits(&with), bits(&plain), "s = {s}");
        let mut free = vec![0.0; 14];
        RigidBodyBlock::new(model.clone()).derivative(0.0, &x[..14], &[0.0; 7], &mut free, &mut []);
        assert!(
            (0..7).any(|i| (with[7 + i] - free[7 + i]).abs() > 1e-6),
            "s = {s}: the walls push"
        );
    }
    // And at `q = 0` (a workspace's initial memo configuration): the frames' twists, which
    // the walls' states integrate, are those of `J(0)`.
    let mut x = state(0.0);
    x[..7].fill(0.0);
    let (mut with, mut plain) = (vec![0.0; nx], vec![0.0; nx]);
    d.derivative_in(0.0, &x, &[], &mut with, &mut scratch, &mut ws);
    d.derivative(0.0, &x, &[], &mut plain, &mut scratch);
    assert_eq!(bits(&with), bits(&plain), "q = 0");
    // The links alone (no modulation evaluated before them), from another configuration to
    // `q = 0`: what the workspace holds is that configuration's, not the initial memo's.
    let links = RigidBodyBlock::new(model.clone());
    let mut lw = links.workspace();
    for q in [q0().to_vec(), vec![0.0; 7]] {
        let x: Vec<f64> = q.iter().chain(QD0.iter()).copied().collect();
        let (mut with, mut plain) = (vec![0.0; 14], vec![0.0; 14]);
        links.derivative_in(0.0, &x, &[0.0; 7], &mut with, &mut [], &mut lw);
        links.derivative(0.0, &x, &[0.0; 7], &mut plain, &mut []);
        assert_eq!(bits(&with), bits(&plain), "links alone at {q:?}");
    }
}

/// `frame_jacobian_in` in the robot's part of a diagram's workspace
/// (`Diagram::part_workspace`): the pose and Jacobian of `frame_jacobian` bit for bit, before
/// and after the diagram's own evaluations at that configuration and at another (the memo
/// reused and dropped); the diagram's derivative after it is the one without any workspace,
/// bit for bit; a workspace of another diagram is no part's, and a wrong `q` is a typed error.
#[test]
fn the_contact_frame_read_in_the_robot_s_workspace_is_the_fresh_one() {
    let model: RobotModel<Dyn> = lwr3();
    let ee = model.frame_id("lwr3_ee").unwrap();
    let mut b = DiagramBuilder::new();
    let robot = b.add("robot", RigidBodyBlock::new(model.clone()));
    b.export("tau", robot.port(RigidBodyBlock::JOINT));
    let d = b.build().unwrap();
    let nx = d.state_dim();
    let x_at = |s: f64| {
        let mut x = vec![0.0; nx];
        for i in 0..7 {
            x[i] = q0()[i] + s * 0.02 * (i as f64 - 2.0);
            x[7 + i] = QD0[i];
        }
        x
    };
    let fresh = |x: &[f64]| {
        let mut data = RobotData::new(&model);
        let q = DVector::from_row_slice(&x[..7]);
        let j = phorce_dynamics::algorithms::frame_jacobian(
            &model,
            &mut data,
            &q,
            ee,
            phorce_dynamics::algorithms::ReferenceFrame::WorldAligned,
        )
        .unwrap()
        .clone();
        (*data.frame_placement(ee), j)
    };
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut ws = d.workspace();
    let mut scratch = vec![0.0; d.scratch_len()];
    let mut jac = nalgebra::OMatrix::<f64, nalgebra::U6, Dyn>::zeros(7);
    // Before any evaluation, twice at one configuration, after a derivative there, after
    // one at another configuration.
    for (s, derive_at) in [(0.0, None), (0.0, Some(0.0)), (0.0, Some(1.0)), (1.0, None)] {
        let x = x_at(s);
        if let Some(sd) = derive_at {
            let mut dx = vec![0.0; nx];
            d.derivative_in(0.0, &x_at(sd), &[0.0; 7], &mut dx, &mut scratch, &mut ws);
        }
        let wp = d
            .part_workspace(robot, &mut ws)
            .expect("the robot's workspace");
        let pose = frame_jacobian_in(&model, &x[..7], ee, wp, &mut jac).unwrap();
        let (want_pose, want_j) = fresh(&x);
        assert_eq!(pose, want_pose, "s = {s}, derivative at {derive_at:?}");
        assert_eq!(bits(jac.as_slice()), bits(want_j.as_slice()), "s = {s}");
        // The links' dynamics at this configuration, with what the view left in the
        // workspace, are those of a fresh evaluation.
        let (mut with, mut plain) = (vec![0.0; nx], vec![0.0; nx]);
        d.derivative_in(0.0, &x, &[0.0; 7], &mut with, &mut scratch, &mut ws);
        d.derivative(0.0, &x, &[0.0; 7], &mut plain, &mut scratch);
        assert_eq!(bits(&with), bits(&plain), "s = {s}");
    }
    // A workspace that is not this diagram's has no part for the robot.
    let mut other = DiagramBuilder::new();
    for name in ["a", "b"] {
        let h = other.add(name, RigidBodyBlock::new(model.clone()));
        other.export(name, h.port(RigidBodyBlock::JOINT));
    }
    let other = other.build().unwrap();
    assert!(d.part_workspace(robot, &mut other.workspace()).is_none());
    assert!(
        d.part_workspace(robot, &mut phorce_core::block::Workspace::none())
            .is_none()
    );
    // Bad input: a configuration of the wrong size.
    let wp = d.part_workspace(robot, &mut ws).unwrap();
    let err = frame_jacobian_in(&model, &[0.0; 6], ee, wp, &mut jac).unwrap_err();
    assert!(err.to_string().contains("nq = 7"), "{err}");
}
