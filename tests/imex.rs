//! The `imex` integrator (`simulation.integrator = "imex"`: core's Strang splitting
//! `phorce_core::integrators::Imex` with the joint springs and dampers, rotors and link
//! inertia implicit, on the runner's plant diagram) against RK4 on the same diagram.

use nalgebra::Vector3;
use phorce::runner::diagram::{JointState, PlantDiagram, V7};
use phorce::runner::{RunOutput, RunSpec, run, setup, stability};
use phorce::scenario::ScenarioFile;
use phorce::scenario::schema::Integrator;
use phorce_dynamics::environment::{Environment, FreeSpace};

const PAPER_SIM_A: &str = include_str!("../scenarios/paper-sim-a.toml");

fn paper_sim_a(integrator: Integrator, h: f64) -> RunOutput {
    let mut s = ScenarioFile::from_toml_str(PAPER_SIM_A, "paper-sim-a.toml").unwrap();
    s.simulation.integrator = integrator;
    s.simulation.physics_step = h;
    run(&RunSpec::main(&s), &mut |_| {}).unwrap()
}

/// Max over the recording (200 Hz) of `max_i |a − b|` of columns `c..c + 3`.
fn max_diff(a: &RunOutput, b: &RunOutput, c: usize) -> f64 {
    let (ra, rb) = (a.recording.rows(), b.recording.rows());
    assert_eq!(ra.len(), rb.len());
    ra.zip(rb)
        .map(|(x, y)| {
            (0..3)
                .map(|i| (x[c + i] - y[c + i]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// The whole paper-sim-a (4 s: approach, impact, regulation to 5 N) with `imex` at one and at
/// two plant steps per 1 ms controller period against RK4 at the scenario's 50 µs (whose own
/// step-halving error is < 1e-8).
///
/// Tolerances: 10 µm on the end-effector position (the approach is 6 cm, the wall gives 2 cm
/// per 5 N; measured with core's Imex, its linear part reused for the scenario's default 10
/// steps, `f₀` carried from step to step and Heun's kick, 1.84 µm at 1 ms, 0.46 µm at 0.5 ms)
/// and 2.5 mN on the contact force (a fortieth of the 2 % regulation band of 0.1 N; measured
/// 1.01 mN at 1 ms, 0.26 mN at 0.5 ms). The splitting is second order: halving the step must shrink both by at least 3.
#[test]
fn imex_at_one_millisecond_tracks_rk4_at_fifty_microseconds_on_paper_sim_a() {
    let reference = paper_sim_a(Integrator::Rk4, 5e-5);
    assert_eq!(reference.metrics.physics_step_s, 5e-5);
    let mut last = None;
    for h in [1e-3, 5e-4] {
        let o = paper_sim_a(Integrator::Imex, h);
        let m = &o.metrics;
        // No subdivision: the explicit part's limit is far above 1 ms.
        assert_eq!(m.physics_step_s, h);
        assert_eq!(m.diverged_at_s, None);
        let c = o.recording.layout();
        let dx = max_diff(&o, &reference, c.x);
        let df = max_diff(&o, &reference, c.f_ext);
        println!(
            "imex h = {h}: max |Δx| = {dx:.3e} m, max |ΔF| = {df:.3e} N, \
             final error {:.3e} N (rk4 {:.3e} N), plant residual {:.3e} J of {:.3e} J, \
             E_joint {:.6e} J (rk4 {:.6e} J)",
            m.final_force_error_n,
            reference.metrics.final_force_error_n,
            m.books.plant_residual_j,
            m.books.plant_scale_j,
            m.books.joint_dissipation_j,
            reference.metrics.books.joint_dissipation_j,
        );
        assert!(dx < 1e-5, "max |Δx| = {dx} m");
        assert!(df < 2.5e-3, "max |ΔF| = {df} N");
        assert_eq!(m.regulated, Some(true));
        assert_eq!(m.regulated, reference.metrics.regulated);
        assert!((m.final_force_error_n - reference.metrics.final_force_error_n).abs() < 1e-4);
        // The books: the residual is the splitting error (measured −1.75e-5 J at 1 ms,
        // 2.9e-6 J at 0.5 ms, of a scale of 132 J); the joint dissipation is the physical one.
        assert!(
            m.books.plant_residual_j.abs() < 1e-3,
            "{}",
            m.books.plant_residual_j
        );
        let de = m.books.joint_dissipation_j - reference.metrics.books.joint_dissipation_j;
        assert!(
            de.abs() < 1e-3 * reference.metrics.books.joint_dissipation_j,
            "{de}"
        );
        if let Some((dx1, df1)) = last {
            assert!(dx1 > 3.0 * dx && df1 > 3.0 * df, "not second order");
        }
        last = Some((dx, df));
    }
}

/// `simulation.imex_reuse` (10 by default; 0 is refused): paper-sim-a at 1 ms with the
/// linear part formed every 10 steps against forming it at every step. The two runs differ
/// by a tenth of `imex`'s own distance from RK4 at most (bounds 0.2 µm and 0.1 mN against the
/// 1.9 µm and 1.0 mN of the test above; measured 0.04 µm and 0.008 mN), with the same verdict,
/// and the books still close to the splitting's accuracy (the residual, 1.4e-5 J at every
/// step, 1.75e-5 J reused, of 132 J).
#[test]
fn reusing_the_linear_part_for_ten_steps_moves_paper_sim_a_by_a_tenth_of_the_method_s_error() {
    let s = ScenarioFile::from_toml_str(PAPER_SIM_A, "paper-sim-a.toml").unwrap();
    assert_eq!(s.simulation.imex_reuse.get(), 10);
    let zero = PAPER_SIM_A.replace("[simulation]", "[simulation]\nimex_reuse = 0");
    let err = ScenarioFile::from_toml_str(&zero, "zero.toml").unwrap_err();
    assert!(err.to_string().contains("nonzero"), "{err}");
    let reused = paper_sim_a(Integrator::Imex, 1e-3);
    let fresh = {
        let mut s = ScenarioFile::from_toml_str(PAPER_SIM_A, "paper-sim-a.toml").unwrap();
        s.simulation.integrator = Integrator::Imex;
        s.simulation.physics_step = 1e-3;
        s.simulation.imex_reuse = core::num::NonZeroUsize::MIN;
        run(&RunSpec::main(&s), &mut |_| {}).unwrap()
    };
    let c = fresh.recording.layout();
    let dx = max_diff(&reused, &fresh, c.x);
    let df = max_diff(&reused, &fresh, c.f_ext);
    println!(
        "reuse 10 against 1: max |Δx| = {dx:.3e} m, max |ΔF| = {df:.3e} N, residuals {:.3e} J, {:.3e} J",
        reused.metrics.books.plant_residual_j, fresh.metrics.books.plant_residual_j
    );
    assert!(dx > 0.0 && dx < 2e-7, "max |Δx| = {dx} m");
    assert!(df < 1e-4, "max |ΔF| = {df} N");
    assert_eq!(reused.metrics.regulated, fresh.metrics.regulated);
    let residual = reused.metrics.books.plant_residual_j;
    assert!(residual.abs() < 1e-3, "{residual} J");
}

/// The flexible LWR-III's plant diagram in `environment` from `x0` with step `h`.
fn plant(
    integrator: Integrator,
    environment: Box<dyn Environment>,
    x0: &JointState,
    h: f64,
) -> PlantDiagram {
    let (rigid, flexible) = setup::lwr3().unwrap();
    let frame = rigid.frame_id("lwr3_ee").unwrap();
    PlantDiagram::with_integrator(
        rigid,
        Some(&flexible),
        frame,
        environment,
        true,
        x0,
        h,
        integrator,
    )
    .unwrap()
}

/// Paper-sim-a's initial state at rest and the motor torque that holds it.
fn rest() -> (JointState, V7) {
    let (_, flexible) = setup::lwr3().unwrap();
    let s = ScenarioFile::from_toml_str(PAPER_SIM_A, "paper-sim-a.toml").unwrap();
    let x0 = setup::initial_state(&s, &flexible).unwrap();
    // The motors hold the links: τ_m = K(θ − q) = g(q0).
    let tau = flexible.stiffness().component_mul(&(x0.theta - x0.q));
    (x0, tau)
}

/// A static equilibrium stays put under the split step (`A` and `B` each leave it alone up
/// to the round-off of `K(θ − q) − g(q)`, which is not exactly zero in floating point).
#[test]
fn a_static_equilibrium_is_a_fixed_point_of_the_split_step() {
    let (x0, tau) = rest();
    let mut p = plant(Integrator::Imex, Box::new(FreeSpace), &x0, 1e-3);
    for _ in 0..1000 {
        p.step(&tau, &Vector3::zeros()).unwrap();
    }
    let x = p.joints();
    let drift = (x.q - x0.q).amax().max((x.theta - x0.theta).amax());
    assert!(drift < 1e-10, "drift {drift} rad");
    assert!(x.qd.amax() < 1e-9 && x.theta_d.amax() < 1e-9);
}

/// The plant's books from the ledger over a wrist nudge (the stiff mode) and a push: the
/// implicit part books its dissipation exactly, the rest is the splitting's error.
#[test]
fn the_plant_books_close_under_imex() {
    let (mut x0, tau) = rest();
    x0.theta[6] += 1e-3;
    x0.theta[3] += 1e-3;
    let mut p = plant(Integrator::Imex, Box::new(FreeSpace), &x0, 1e-3);
    let h0 = p.energy().total();
    let mut motor_work = 0.0;
    let push = Vector3::new(2.0, 0.0, -3.0);
    let tau = tau + V7::from_element(0.5);
    let mut last = 0.0;
    for _ in 0..500 {
        let before = p.joints().theta;
        p.step(&tau, &push).unwrap();
        motor_work += tau.dot(&(p.joints().theta - before));
        assert!(p.joint_dissipation() >= last, "the joint dissipation fell");
        last = p.joint_dissipation();
    }
    let h1 = p.energy().total();
    let (w_push, e_joint) = (p.push_work(), p.joint_dissipation());
    let residual = (h1 - h0) - (motor_work + w_push - e_joint);
    let scale = h0.abs() + h1.abs() + motor_work.abs() + w_push.abs() + e_joint;
    println!(
        "ΔH = {:.6e} J, W_m = {motor_work:.6e} J, W_push = {w_push:.6e} J, \
         E_joint = {e_joint:.6e} J, residual {residual:.3e} J (scale {scale:.3e} J)",
        h1 - h0,
    );
    assert!(e_joint > 0.0);
    assert!(residual.abs() < 1e-5 * scale, "residual {residual} J");
}

/// The wrist's joint damper makes RK4 unstable at 1 ms; the split step is not, it damps the
/// nudge away and ends where RK4 at 50 µs does.
#[test]
fn imex_is_stable_at_one_millisecond_where_rk4_diverges() {
    let (x0, tau) = rest();
    let nudged = |integrator: Integrator, h: f64| {
        let mut x = x0;
        x.theta[6] += 1e-3;
        x.theta[4] += 1e-3;
        let mut p = plant(integrator, Box::new(FreeSpace), &x, h);
        for _ in 0..(0.2 / h).round() as usize {
            if p.step(&tau, &Vector3::zeros()).is_err() {
                return None;
            }
        }
        Some(p.joints())
    };
    if let Some(x) = nudged(Integrator::Rk4, 1e-3) {
        assert!(
            (x.theta - x.q - (x0.theta - x0.q)).amax() > 1.0,
            "RK4 at 1 ms should diverge"
        );
    }
    let x = nudged(Integrator::Imex, 1e-3).expect("imex stays finite");
    let reference = nudged(Integrator::Rk4, 5e-5).unwrap();
    let left = (x.theta - x.q - (x0.theta - x0.q)).amax();
    let dq = (x.q - reference.q).amax();
    let de = (x.theta - x.q - (reference.theta - reference.q)).amax();
    println!(
        "deflection left {left:.3e} rad; against RK4 at 50 µs: q {dq:.3e} rad, θ − q {de:.3e} rad"
    );
    assert!(
        left < 1e-4,
        "joint deflection left {left} rad (nudge 1e-3 rad)"
    );
    assert!(dq < 1e-5 && de < 1e-7, "q {dq} rad, θ − q {de} rad");
}

/// The step check: for `imex` only the explicit part (the contact mode) limits the step.
#[test]
fn the_step_check_covers_only_the_explicit_part_under_imex() {
    let (rigid, flexible) = setup::lwr3().unwrap();
    let (x0, _) = rest();
    let frame = rigid.frame_id("lwr3_ee").unwrap();
    let limit = |integrator, contact| {
        stability::step_limit_for(
            integrator,
            &rigid,
            Some(&flexible),
            frame,
            &x0.q,
            contact,
            Vector3::z(),
        )
        .unwrap()
    };
    let rk4 = limit(Integrator::Rk4, (250.0, 0.0));
    let same = stability::step_limit(
        &rigid,
        Some(&flexible),
        frame,
        &x0.q,
        (250.0, 0.0),
        Vector3::z(),
    )
    .unwrap();
    assert_eq!(rk4, same);
    assert!(rk4.h_max < 1e-4);
    let imex = limit(Integrator::Imex, (250.0, 0.0));
    println!("rk4 {rk4:?}, imex {imex:?}");
    assert!(imex.h_max > 1e-2);
    assert_eq!(limit(Integrator::Imex, (0.0, 0.0)).h_max, f64::INFINITY);
    // A very stiff wall: the Störmer–Verlet bound hω ≤ 2 (with the margin).
    let stiff = limit(Integrator::Imex, (1e8, 0.0));
    let omega = stiff.fastest.norm();
    assert!((stiff.h_max * omega * stability::MARGIN - 2.0).abs() < 1e-6);
}

/// The explicit part's limit on the coupled plant pressed into a stiff wall (1e7 N/m, the
/// limit is then about 1 ms): stable below it; the joint springs attach the motors and slow
/// the contact mode, and the splitting holds the step-start contact force in its implicit
/// part, so the check is conservative (1.5 times the limit still runs; measured with Heun's
/// kick: 3, 6, 12 and 24 times too, peak |q̇| 1.3, 2.2, 3.6 and 8.6 rad/s, 310 rad/s at 32
/// times; RK4's kick diverged at 12 times), but not vacuous (48 times diverges).
#[test]
fn the_imex_step_limit_holds_on_a_stiff_wall() {
    use phorce_dynamics::environment::Wall;
    let (rigid, flexible) = setup::lwr3().unwrap();
    let (x0, tau) = rest();
    let frame = rigid.frame_id("lwr3_ee").unwrap();
    let k_e = 1e7;
    let limit = stability::step_limit_for(
        Integrator::Imex,
        &rigid,
        Some(&flexible),
        frame,
        &x0.q,
        (k_e, 0.0),
        Vector3::z(),
    )
    .unwrap();
    let edge = limit.h_max * stability::MARGIN;
    let peak = |h: f64| {
        // The end effector starts 0.1 mm deep in the wall.
        let wall = Wall::try_new(Vector3::new(0.0, 0.0, 0.7101), Vector3::z(), k_e, 0.0).unwrap();
        let mut p = plant(Integrator::Imex, Box::new(wall), &x0, h);
        let mut peak: f64 = 0.0;
        for _ in 0..(0.2 / h) as usize {
            if p.step(&tau, &Vector3::zeros()).is_err() {
                return f64::INFINITY;
            }
            let x = p.joints();
            if !x.is_finite() {
                return f64::INFINITY;
            }
            peak = peak.max(x.qd.amax());
        }
        peak
    };
    let (below, beyond, far) = (peak(0.9 * edge), peak(1.5 * edge), peak(48.0 * edge));
    println!("limit {edge:.3e} s: peak |q̇| {below:.3e}, {beyond:.3e}, {far:.3e} rad/s");
    assert!(below < 2.0, "{below}");
    assert!(beyond < 2.0, "{beyond}");
    assert!(far > 1e3, "{far}");
}

/// The kick the runner gives `imex` (`stability::imex_kick`): Heun's on paper-sim-a's wall
/// (no damping in the explicit part), RK4's on the stiff damped wall of
/// `scenarios/faults/stiff-environment.toml`, where Heun's would damp the contact mode too
/// little at 1 ms (its impact's peak force came 7 % below RK4 at 50 µs, 13.14 against
/// 14.16 N). With RK4's kick the peak stays within 1 % of RK4 at 50 µs (measured 0.37 %).
#[test]
fn the_kick_is_rk4_s_where_heun_s_would_misjudge_a_damped_contact() {
    let a = paper_sim_a(Integrator::Imex, 1e-3);
    assert_eq!(a.metrics.physics_step.imex_kick, Some("heun"));
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/faults/stiff-environment.toml");
    let file = ScenarioFile::load(&path).unwrap();
    let reference = run(&RunSpec::main(&file), &mut |_| {}).unwrap();
    assert_eq!(reference.metrics.physics_step.imex_kick, None, "RK4");
    let mut s = file.clone();
    s.simulation.integrator = Integrator::Imex;
    s.simulation.physics_step = 1e-3;
    let o = run(&RunSpec::main(&s), &mut |_| {}).unwrap();
    assert_eq!(o.metrics.physics_step.imex_kick, Some("rk4"));
    let (peak, want) = (
        o.metrics.peak_contact_force_n,
        reference.metrics.peak_contact_force_n,
    );
    println!("peak {peak} N against {want} N");
    assert!((peak - want).abs() < 0.01 * want, "{peak} vs {want}");
}

#[test]
fn the_integrator_is_named_in_kebab_case_and_defaults_to_rk4() {
    let s = ScenarioFile::from_toml_str(PAPER_SIM_A, "paper-sim-a.toml").unwrap();
    assert_eq!(s.simulation.integrator, Integrator::Rk4);
    let text = PAPER_SIM_A.replace(
        "record_rate_hz = 200.0",
        "record_rate_hz = 200.0\nintegrator = \"imex\"",
    );
    let s = ScenarioFile::from_toml_str(&text, "imex.toml").unwrap();
    assert_eq!(s.simulation.integrator, Integrator::Imex);
    let text = PAPER_SIM_A.replace(
        "record_rate_hz = 200.0",
        "record_rate_hz = 200.0\nintegrator = \"euler\"",
    );
    let e = ScenarioFile::from_toml_str(&text, "euler.toml")
        .unwrap_err()
        .to_string();
    let line = text
        .lines()
        .position(|l| l.starts_with("integrator"))
        .unwrap()
        + 1;
    assert!(e.starts_with(&format!("euler.toml:{line}:")), "{e}");
    assert!(e.contains("euler") && e.contains("imex"), "{e}");
}
