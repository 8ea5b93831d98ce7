//! Task energy against an independent numeric integration of the quasi-static path, and the
//! tank initialisation from either estimate.
//!
//! The numeric path does not use the closed form: it steps the force part's push `λ` along the
//! normal, solves each static equilibrium with an LU factorisation, integrates the work of the
//! holding force it *recomputes from the position*, `f_F(p) = K_I(p − p_s) + K_W(p − p_w0)`,
//! over the displacement (trapezoid rule), and finds the end of the path by bisection on the
//! measured normal contact force.

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3};
use phorce_tanks::{ContactStatics, TankConfig, TankError, TaskEnergy, TaskEnergyMethod};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

fn table_one() -> ContactStatics {
    ContactStatics::try_new(
        Matrix3::from_diagonal_element(1500.0),
        Matrix3::from_diagonal_element(250.0),
        Vector3::new(-0.39, 0.0, 0.5),
        Vector3::new(0.0, 0.0, 0.65),
    )
    .unwrap()
}

/// The static equilibrium under a push `λ n`, by LU (not Cholesky, not the closed form).
fn equilibrium(s: &ContactStatics, n: &Vector3<f64>, lambda: f64) -> Vector3<f64> {
    let k = s.impedance_stiffness() + s.environment_stiffness();
    let rhs = s.impedance_stiffness() * s.setpoint()
        + s.environment_stiffness() * s.environment_rest()
        + n * lambda;
    k.lu().solve(&rhs).unwrap()
}

/// Numeric quasi-static work from the impedance-only state to the state where the normal
/// contact force equals `|f_d|`.
fn numeric_work(s: &ContactStatics, f_d: &Vector3<f64>, steps: usize) -> (f64, Vector3<f64>) {
    let n = f_d.normalize();
    let normal_force = |lambda: f64| n.dot(&s.contact_force(&equilibrium(s, &n, lambda)));
    // Bracket a sign change of the force error (in either direction), then bisect.
    let target = f_d.norm();
    let g = |lambda: f64| normal_force(lambda) - target;
    let side = g(0.0) > 0.0;
    let mut hi = 1.0;
    loop {
        if (g(hi) > 0.0) != side {
            break;
        }
        if (g(-hi) > 0.0) != side {
            hi = -hi;
            break;
        }
        hi *= 2.0;
        assert!(hi < 1e12, "no end point");
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (g(mid) > 0.0) == side {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let lambda_end = 0.5 * (lo + hi);
    // Trapezoid rule on ∫ f_F(p)ᵀ dp along the path.
    let mut work = 0.0;
    let mut p_prev = equilibrium(s, &n, 0.0);
    let mut f_prev = s.holding_force(&p_prev);
    for j in 1..=steps {
        let p = equilibrium(s, &n, lambda_end * j as f64 / steps as f64);
        let f = s.holding_force(&p);
        work += 0.5 * (f + f_prev).dot(&(p - p_prev));
        p_prev = p;
        f_prev = f;
    }
    (work, p_prev)
}

#[test]
fn table_one_numbers() {
    let s = table_one();
    let f_d = Vector3::new(0.0, 0.0, 5.0);
    let paper = TaskEnergy::paper_eq25(&s, &f_d).unwrap();
    let physical = TaskEnergy::physical_estimate(&s, &f_d).unwrap();
    assert_eq!(format!("{:.3}", paper.energy()), "4.232");
    assert_relative_eq!(paper.energy(), 4.232, epsilon = 1e-12);
    assert_relative_eq!(physical.energy(), 10.3142857142857, epsilon = 1e-9);
    let (numeric, p_end) = numeric_work(&s, &f_d, 1000);
    assert_relative_eq!(physical.energy(), numeric, max_relative = 1e-9);
    assert_relative_eq!(*physical.regulated_position(), p_end, epsilon = 1e-9);
    // The paper's estimate is well below the work the force part must do.
    assert!(paper.energy() < 0.5 * physical.energy());
}

fn spd() -> impl Strategy<Value = Matrix3<f64>> {
    (
        proptest::array::uniform9(-1.0..1.0f64),
        10.0..3000.0f64,
        0.05..1.0f64,
    )
        .prop_map(|(l, scale, floor)| {
            let l = Matrix3::from_row_slice(&l);
            (l * l.transpose() + Matrix3::identity() * floor) * scale
        })
}

#[test]
fn physical_estimate_matches_numeric_quasi_static_work() {
    let mut runner = TestRunner::new(Config {
        cases: 128,
        rng_seed: RngSeed::Fixed(0x7A5C_E7E7),
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        spd(),
        spd(),
        proptest::array::uniform3(-0.5..0.5f64),
        proptest::array::uniform3(-0.5..0.5f64),
        proptest::array::uniform3(-1.0..1.0f64),
        0.5..50.0f64,
    );
    let tested = std::cell::Cell::new(0);
    runner
        .run(&strategy, |(ki, kw, ps, pw0, dir, f)| {
            let s = ContactStatics::try_new(ki, kw, ps.into(), pw0.into()).unwrap();
            let dir = Vector3::from(dir);
            prop_assume!(dir.norm() > 0.1);
            let f_d = dir.normalize() * f;
            match TaskEnergy::physical_estimate(&s, &f_d) {
                Ok(t) => {
                    prop_assert_eq!(t.method(), TaskEnergyMethod::QuasiStaticWork);
                    let (numeric, p_end) = numeric_work(&s, &f_d, 400);
                    let scale = 1e-8 * (1.0 + t.energy());
                    prop_assert!(
                        (t.energy() - numeric).abs() <= scale,
                        "closed form {} vs numeric {}",
                        t.energy(),
                        numeric
                    );
                    prop_assert!((t.regulated_position() - p_end).norm() <= 1e-8);
                    // The regulated state regulates: the normal contact force is |f_d|.
                    let n = f_d.normalize();
                    let fn_end = n.dot(&s.contact_force(t.regulated_position()));
                    prop_assert!((fn_end - f).abs() <= 1e-9 * (1.0 + f));
                    prop_assert!(t.energy() >= 0.0);
                    tested.set(tested.get() + 1);
                }
                Err(TankError::NoImpedanceContact { normal_force }) => {
                    prop_assert!(normal_force <= 0.0);
                }
                Err(e) => return Err(TestCaseError::fail(format!("unexpected: {e}"))),
            }
            Ok(())
        })
        .unwrap();
    assert!(
        tested.get() >= 32,
        "only {} cases were in contact",
        tested.get()
    );
}

#[test]
fn tank_initialisation_from_either_estimate() {
    let s = table_one();
    let f_d = Vector3::new(0.0, 0.0, 5.0);
    let paper = TaskEnergy::paper_eq25(&s, &f_d).unwrap();
    let physical = TaskEnergy::physical_estimate(&s, &f_d).unwrap();
    // Table I: T_l = 1e-3 J, T^u = 20 J.
    let a = TankConfig::from_task_energy(1e-3, 20.0, &paper, 1.0).unwrap();
    assert_relative_eq!(a.initial_energy(), 1e-3 + 4.232, epsilon = 1e-12);
    let b = TankConfig::from_task_energy(1e-3, 20.0, &physical, 1.5).unwrap();
    assert_relative_eq!(
        b.initial_energy(),
        1e-3 + 1.5 * physical.energy(),
        epsilon = 1e-12
    );
    // Refusals name the field.
    assert_eq!(
        TankConfig::from_task_energy(1e-3, 20.0, &physical, 0.9)
            .unwrap_err()
            .to_string(),
        "tank.task_energy_margin must be >= 1, got 0.9"
    );
    assert!(matches!(
        TankConfig::from_task_energy(1e-3, 20.0, &physical, f64::NAN),
        Err(TankError::NonFinite {
            field: "tank.task_energy_margin",
            ..
        })
    ));
    let e = TankConfig::from_task_energy(1e-3, 20.0, &physical, 2.0).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("tank.initial_energy (T_l + margin * E_T) must be in"),
        "{e}"
    );
    assert!(TankConfig::from_task_energy(-1.0, 20.0, &paper, 1.0).is_err());
}
