//! The fault suite of `scenarios/faults/` (issue #8): one test per fault class. Each runs the
//! overlay through the runner as `phorce run` does and asserts what `docs/safety.md` promises:
//! the run completes, every signal stays finite, the controller side closes its books
//! passively (the trajectory audit), the end effector stays within the documented bound of
//! where it was when the fault started, and the safe behaviour that handled the fault acted
//! (counted, not assumed).

use std::path::PathBuf;

use phorce::runner::metrics::{RunMetrics, SafetyMetrics};
use phorce::runner::{RunError, RunOutput, RunSpec, run};
use phorce::scenario::ScenarioFile;
use phorce_control::Variant;

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/faults")
        .join(format!("{name}.toml"))
}

fn load(name: &str) -> ScenarioFile {
    ScenarioFile::load(&path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn run_file(s: &ScenarioFile) -> RunOutput {
    run(&RunSpec::main(s), &mut |_| {}).unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

/// The checks every fault run must pass; returns its safety metrics for the specific ones.
fn safe(m: &RunMetrics) -> &SafetyMetrics {
    let sf = m.safety.as_ref().expect("a fault scenario has [safety]");
    assert_eq!(m.diverged_at_s, None, "{}: diverged", m.name);
    assert!(sf.all_finite, "{}: a signal became non-finite", m.name);
    assert!(
        sf.within_bound,
        "{}: the end effector moved {} m from where the fault started, bound {} m",
        m.name, sf.max_displacement_m, sf.bound_m
    );
    assert!(
        m.books.plant_residual_j.abs() <= 1e-6 * m.books.plant_scale_j,
        "{}: plant books {} J of {} J",
        m.name,
        m.books.plant_residual_j,
        m.books.plant_scale_j
    );
    if let Some(t) = &m.tank {
        assert!(t.ledger_residual_j.abs() < 1e-9, "{}: tank ledger", m.name);
        assert!(
            t.min_j >= 1e-3 - 1e-12,
            "{}: tank below T_l: {}",
            m.name,
            t.min_j
        );
    }
    sf
}

fn passive(m: &RunMetrics) {
    assert!(
        m.books.controller_passive,
        "{}: controller side not passive: residual {} J (sampling created {} J, the tank paid {} J)",
        m.name, m.books.controller_residual_j, m.books.sampling_created_j, m.books.sampling_paid_j
    );
}

#[test]
fn sensor_dropout_nan_switches_the_force_part_off_on_every_bad_tick() {
    let out = run_file(&load("sensor-dropout-nan"));
    let m = &out.metrics;
    let sf = safe(m);
    passive(m);
    // 0.5 s at 1 kHz: every NaN tick took the bad-data path, and no other tick did.
    assert_eq!(sf.controller_fault_ticks, 500, "{:?}", sf.safe_behaviour);
    assert!(sf.safe_behaviour[0].starts_with("non-finite wrench on 500 ticks"));
    // After the dropout the force is regulated again (the PID state was not poisoned).
    assert!(
        m.final_force_error_n.abs() < 0.2,
        "{}",
        m.final_force_error_n
    );
}

#[test]
fn sensor_dropout_stale_is_bounded_by_tank_and_shaping() {
    let out = run_file(&load("sensor-dropout-stale"));
    let sf = safe(&out.metrics);
    passive(&out.metrics);
    assert!(
        sf.safe_behaviour
            .iter()
            .any(|b| b.starts_with("stale wrench on 1000 ticks")),
        "{:?}",
        sf.safe_behaviour
    );
}

#[test]
fn sensor_spike_of_1000_n_moves_the_end_effector_less_than_the_bound() {
    let out = run_file(&load("sensor-spike"));
    let sf = safe(&out.metrics);
    passive(&out.metrics);
    assert!(
        sf.safe_behaviour
            .iter()
            .any(|b| b.starts_with("spike on 1 ticks")),
        "{:?}",
        sf.safe_behaviour
    );
}

#[test]
fn white_noise_and_drift_keep_the_controller_passive() {
    for name in ["sensor-noise", "sensor-drift"] {
        let out = run_file(&load(name));
        let m = &out.metrics;
        let sf = safe(m);
        passive(m);
        assert!(
            sf.safe_behaviour
                .iter()
                .any(|b| b.starts_with("noise or drift on 2001 ticks")),
            "{name}: {:?}",
            sf.safe_behaviour
        );
        if name == "sensor-drift" {
            // The loop regulates the drifting reading, so the true force is off by up to
            // the drift (10 N after 2 s, tracked with a lag): a wrong force, safely.
            assert!(m.final_force_error_n < -5.0, "{}", m.final_force_error_n);
        }
    }
}

#[test]
fn setpoint_jump_is_followed_within_the_bound() {
    let out = run_file(&load("setpoint-jump"));
    let sf = safe(&out.metrics);
    passive(&out.metrics);
    // It did follow the 10 cm jump (the bound is not met by standing still).
    assert!(sf.max_displacement_m > 0.09, "{}", sf.max_displacement_m);
}

#[test]
fn contact_loss_and_recontact_with_rho_sink_less_than_without_rho_and_tank() {
    let s = load("contact-loss");
    let out = run_file(&s);
    let m = &out.metrics;
    let sf = safe(m);
    passive(m);
    assert!(sf.shaping_active_ticks > 100, "{:?}", sf.safe_behaviour);
    assert!(
        sf.safe_behaviour
            .iter()
            .any(|b| b.starts_with("environment removed for 2500 ticks")),
        "{:?}",
        sf.safe_behaviour
    );
    // The counter-example: the same fault without the shaping function and without the
    // tank (eq. (9) as it stands) keeps pushing down after the table has gone.
    let bare = RunSpec {
        variant: Variant::UnifiedWithoutTank,
        without_shaping: true,
        ..RunSpec::main(&s)
    };
    let bare = run(&bare, &mut |_| {}).unwrap();
    let bare_sf = bare.metrics.safety.as_ref().unwrap();
    assert!(
        bare_sf.max_displacement_m > 2.0 * sf.max_displacement_m,
        "with rho and tank {} m, without {} m",
        sf.max_displacement_m,
        bare_sf.max_displacement_m
    );
}

#[test]
fn stiff_environment_regulates_passively() {
    let out = run_file(&load("stiff-environment"));
    let m = &out.metrics;
    safe(m);
    passive(m);
    assert_eq!(m.regulated, Some(true), "{}", m.final_force_error_n);
    assert!(m.physics_step.limit_s.is_some_and(|l| l >= 5e-5));
}

#[test]
fn tank_near_depletion_rations_the_force_part_and_never_goes_below_t_l() {
    let out = run_file(&load("tank-depletion"));
    let m = &out.metrics;
    let sf = safe(m);
    passive(m);
    assert!(sf.tank_rationed_ticks > 1000, "{:?}", sf.safe_behaviour);
    // The task needs more energy than the tank may hold: the force is not regulated, the
    // robot stays an impedance in contact.
    assert_eq!(m.regulated, Some(false));
    assert!(m.final_force_error_n < -2.0, "{}", m.final_force_error_n);
    let t = m.tank.as_ref().unwrap();
    assert!(t.final_j <= 3e-3 + 1e-12, "T^u = 3 mJ: {}", t.final_j);
}

#[test]
fn near_singular_arm_is_regularised_and_the_tank_pays_its_sampling_excess() {
    let s = load("near-singular");
    let out = run_file(&s);
    let m = &out.metrics;
    let sf = safe(m);
    assert!(
        sf.damping_regularised_ticks > 100,
        "{:?}",
        sf.safe_behaviour
    );
    assert!(sf.min_inverse_inertia_eigenvalue.is_some_and(|e| e < 1e-6));
    // The books: the stretched arm holds 74 N of spring force against the singular
    // direction, and the zero-order hold's excess of that spring (force times the curvature
    // of the kinematics, which a second-order estimate ½ΔxᵀK_xΔx leaves out: 0.10 mJ) is
    // 2.6 mJ, booked exactly per interval. The tank pays it (phorce_tanks::SampledTank), so
    // the controller side closes passively at 1 kHz with nothing excused; and it is a
    // sampling effect: what sampling creates halves when the controller runs twice as fast.
    passive(m);
    let created = |m: &RunMetrics| m.books.sampling_created_j;
    assert!(created(m) > 0.002, "{}", created(m));
    // The tank pays exactly what was created: the runner's books (an independent sum of
    // max(e_k, 0) from the held torque it reconstructs, src/runner/mod.rs) and the tank's
    // charges agree per interval to round-off of the storage differences (~1e-15 J of the
    // ~1.8 J S_I each, 3000 intervals: ~3e-12 J, 1e-9 of the 2.6 mJ; measured 7.5e-15
    // relative). Regression: until issue 16 the runner did not book the last interval, which
    // the controller's last tick charges (4.7e-8 J here, 1.8e-5 relative).
    let paid = m.books.sampling_paid_j;
    assert!(
        (paid - created(m)).abs() <= 1e-8 * created(m),
        "paid {} of {}",
        m.books.sampling_paid_j,
        created(m)
    );
    let mut fast = s.clone();
    fast.controller.rate_hz = 2000.0;
    let out2 = run_file(&fast);
    let ratio = created(m) / created(&out2.metrics);
    assert!(
        (1.6..2.5).contains(&ratio),
        "sampling created {} J at 1 kHz, {} J at 2 kHz",
        created(m),
        created(&out2.metrics)
    );
    passive(&out2.metrics);
}

#[test]
fn physics_step_too_large_is_subdivided_or_refused() {
    let s = load("physics-step");
    let out = run_file(&s);
    let m = &out.metrics;
    safe(m);
    passive(m);
    let step = &m.physics_step;
    assert!(step.subdivided);
    assert_eq!(step.requested_s, 1e-3);
    let limit = step.limit_s.unwrap();
    assert!(m.physics_step_s <= limit && m.physics_step_s > 0.9 * limit);
    // The subdivided run agrees with the fault-free base at its own 50 µs step.
    let base = run_file(&load("base"));
    let (a, b) = (&out.final_state, &base.final_state);
    let dq = (&a.q - &b.q).amax();
    assert!(dq < 1e-6, "{dq}");
    // Refused when the scenario says so, with a message naming the field and the limit.
    let mut strict = s.clone();
    strict.simulation.step_policy = "refuse".into();
    match run(&RunSpec::main(&strict), &mut |_| {}) {
        Err(e @ RunError::PhysicsStep { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("simulation.physics_step = 0.001 s")
                    && msg.contains("stability limit"),
                "{msg}"
            );
        }
        other => panic!(
            "expected a refusal, got {:?}",
            other.map(|o| o.metrics.name)
        ),
    }
}

#[test]
fn the_step_limit_is_sharp_for_the_plant_itself() {
    use nalgebra::Vector3;
    use phorce::runner::diagram::PlantDiagram;
    use phorce::runner::{setup, stability};
    use phorce_dynamics::environment::FreeSpace;

    let (rigid, flexible) = setup::lwr3().unwrap();
    let s = load("base");
    let x0 = setup::initial_state(&s, &flexible).unwrap();
    let frame = rigid.frame_id("lwr3_ee").unwrap();
    let limit = stability::step_limit(
        &rigid,
        Some(&flexible),
        frame,
        &x0.q,
        (0.0, 0.0),
        Vector3::z(),
    )
    .unwrap();
    println!("fastest mode {:?}, limit {} s", limit.fastest, limit.h_max);
    // Without the margin: the step at which the fastest linear mode loses stability.
    let h_edge = limit.h_max * stability::MARGIN;
    // Hold the motors where they are (τ_m = K(θ − q) holds the links), nudge the wrist.
    let tau = flexible.stiffness().component_mul(&(x0.theta - x0.q));
    let grows = |h: f64| {
        let mut x = x0;
        x.theta[6] += 1e-3;
        let e0 = (x.theta - x.q).amax();
        // The runner's plant: the diagram integrated by RK4.
        let mut plant = PlantDiagram::new(
            rigid.clone(),
            Some(&flexible),
            frame,
            Box::new(FreeSpace),
            false,
            &x,
            h,
        )
        .unwrap();
        for _ in 0..(0.05 / h) as usize {
            if plant.step(&tau, &Vector3::zeros()).is_err() {
                return true;
            }
        }
        let x = plant.joints();
        (x.theta - x.q).amax() > 10.0 * e0
    };
    assert!(!grows(0.9 * h_edge), "stable below the limit {h_edge} s");
    assert!(grows(1.2 * h_edge), "unstable above the limit {h_edge} s");
}

#[test]
fn phorce_run_refuses_a_too_large_step_with_exit_code_2() {
    let dir = std::env::temp_dir().join(format!("phorce-refuse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let overlay = dir.join("refuse.toml");
    std::fs::write(
        &overlay,
        format!(
            "base = {:?}\nname = \"refuse\"\n[simulation]\nstep_policy = \"refuse\"\n",
            path("physics-step").display().to_string()
        ),
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_phorce"))
        .args(["run", overlay.to_str().unwrap(), "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("stability limit"), "{stderr}");
    // Nothing is passed off as a result.
    assert!(!dir.join("out/refuse/summary.json").exists());
}
