//! The laws composed in small closed loops, the way the unified controller will use them
//! (without the tank, which lives in `phorce-tanks`): signs and units must agree end to end.

use nalgebra::{Isometry3, Matrix6, Translation3, U6, UnitQuaternion, Vector3, Vector6};
use phorce_control::{
    CartesianImpedance, CartesianImpedanceParams, ContactShaping, ContactShapingParams,
    CriticalDamping, CriticalDampingParams, DampingScratch, ForcePid, ForcePidParams,
    ForcePidState,
};

/// A free rigid body with mass `m` and isotropic inertia `i` (no gyroscopic term), driven by
/// a wrench in the base frame; symplectic Euler with step `h`. "Joints" = the 6 Cartesian
/// coordinates, so `J = I` and `M = Λ = diag(m, m, m, i, i, i)`.
struct Body {
    x: Isometry3<f64>,
    twist: Vector6<f64>,
    m: f64,
    i: f64,
}

impl Body {
    fn step(&mut self, wrench: &Vector6<f64>, h: f64) {
        for k in 0..3 {
            self.twist[k] += h * wrench[k] / self.m;
            self.twist[k + 3] += h * wrench[k + 3] / self.i;
        }
        let v = self.twist.fixed_rows::<3>(0).into_owned();
        let w = self.twist.fixed_rows::<3>(3).into_owned();
        self.x = Isometry3::from_parts(
            Translation3::from(self.x.translation.vector + v * h),
            UnitQuaternion::from_scaled_axis(w * h) * self.x.rotation,
        );
    }

    fn mass_matrix(&self) -> Matrix6<f64> {
        Matrix6::from_diagonal(&Vector6::new(
            self.m, self.m, self.m, self.i, self.i, self.i,
        ))
    }

    fn kinetic(&self) -> f64 {
        0.5 * self.twist.dot(&(self.mass_matrix() * self.twist))
    }
}

fn impedance() -> CartesianImpedance {
    CartesianImpedance::try_new(CartesianImpedanceParams::default()).unwrap()
}

fn critical(zeta: f64) -> CriticalDamping {
    CriticalDamping::try_new(CriticalDampingParams {
        damping_ratio: zeta,
        ..Default::default()
    })
    .unwrap()
}

/// Impedance + critical damping on a rigid body: the total energy `T + S_I` decays (the
/// impedance law is passive) and the pose converges to the set-point from a large rotation.
#[test]
fn impedance_with_critical_damping_dissipates_and_converges() {
    let law = impedance();
    let design = critical(1.0);
    let setpoint = Isometry3::from_parts(
        Translation3::new(-0.39, 0.0, 0.5),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.3, 0.0)),
    );
    let mut body = Body {
        x: Isometry3::from_parts(
            Translation3::new(-0.3, 0.1, 0.71),
            UnitQuaternion::from_scaled_axis(Vector3::new(2.0, -1.0, 0.5)),
        ),
        twist: Vector6::new(0.2, 0.0, -0.1, 1.0, 0.0, -0.5),
        m: 4.0,
        i: 0.05,
    };
    let (h, mut d, mut scratch) = (1e-4, Matrix6::zeros(), DampingScratch::new(U6));
    let energy = |b: &Body| b.kinetic() + law.storage(&b.x, &setpoint);
    let e0 = energy(&body);
    let mut e_max_rise: f64 = 0.0;
    let mut e_prev = e0;
    // Continuous controller (evaluated at every plant step); D redesigned every 10 steps.
    for step in 0..40_000 {
        if step % 10 == 0 {
            let status = design.design_into(
                &law.stiffness(),
                &Matrix6::identity(),
                &body.mass_matrix(),
                &mut scratch,
                &mut d,
            );
            assert!(status.is_designed());
        }
        let w = law.wrench(&body.x, &setpoint, &body.twist, &d);
        assert!(w.fault.is_none());
        body.step(&w.total(), h);
        let e = energy(&body);
        e_max_rise = e_max_rise.max(e - e_prev);
        e_prev = e;
    }
    eprintln!("E0 = {e0}, E(4 s) = {e_prev}, largest one-step rise {e_max_rise}");
    // Symplectic Euler does not conserve energy exactly: per step the energy can rise by
    // O(h²·ω_n²·E) ≈ 1e-8·(200/0.05)·E ≈ 4e-5·E at the stiffest rotational mode; allow 1e-4·E0.
    assert!(
        e_max_rise <= 1e-4 * e0,
        "energy rose by {e_max_rise} in one step (E0 = {e0})"
    );
    assert!(
        e_prev < 1e-9 * e0,
        "energy left after 4 s: {e_prev} of {e0}"
    );
    assert!(law.storage(&body.x, &setpoint) < 1e-9);
}

/// Along one axis, ζ = 1 approaches the set-point without overshoot; ζ = 0.3 overshoots (so
/// the check can fail).
#[test]
fn critical_damping_does_not_overshoot() {
    let law = impedance();
    let setpoint = Isometry3::identity();
    let run = |zeta: f64| {
        let design = critical(zeta);
        let mut body = Body {
            x: Isometry3::translation(0.1, 0.0, 0.0),
            twist: Vector6::zeros(),
            m: 4.0,
            i: 0.05,
        };
        let (mut d, mut scratch) = (Matrix6::zeros(), DampingScratch::new(U6));
        let mut min_x = f64::INFINITY;
        // Constant inertia: one design serves the whole run.
        design.design_into(
            &law.stiffness(),
            &Matrix6::identity(),
            &body.mass_matrix(),
            &mut scratch,
            &mut d,
        );
        for _ in 0..20_000 {
            let w = law.wrench(&body.x, &setpoint, &body.twist, &d);
            body.step(&w.total(), 1e-4);
            min_x = min_x.min(body.x.translation.x);
        }
        eprintln!("zeta = {zeta}: min x = {min_x}");
        min_x
    };
    // Critically damped: x(t) = x0 (1 + ω t) e^{−ω t} > 0; the discrete solution may dip by
    // O(h ω_n) relative → allow −1e-6 m.
    assert!(run(1.0) > -1e-6);
    assert!(run(0.3) < -1e-3);
}

/// The paper's simulation along z (Table I): point mass, impedance set-point 0.5 m, one-sided
/// wall of 250 N/m at 0.65 m. Impedance alone presses with ≈ 32 N; adding the force PID
/// (defaults = Table I) regulates `F_ext` to `F_d = 5 N`. Controller at 1 kHz (ZOH), plant at
/// 0.1 ms.
#[test]
fn force_pid_regulates_the_wall_force_of_the_paper() {
    let run = |with_force: bool| {
        let law = impedance();
        let pid = ForcePid::try_new(ForcePidParams::default()).unwrap();
        let mut state = ForcePidState::new();
        let setpoint = Isometry3::translation(-0.39, 0.0, 0.5);
        let f_d = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
        let (m, k) = (4.0f64, 1500.0f64);
        let d = Matrix6::from_diagonal_element(2.0 * (k * m).sqrt());
        let (mut z, mut vz) = (0.71f64, 0.0f64);
        let wall = |z: f64| if z < 0.65 { 250.0 * (0.65 - z) } else { 0.0 };
        for _tick in 0..15_000 {
            let pose = Isometry3::translation(-0.39, 0.0, z);
            let twist = Vector6::new(0.0, 0.0, vz, 0.0, 0.0, 0.0);
            let f_ext = Vector6::new(0.0, 0.0, wall(z), 0.0, 0.0, 0.0);
            let mut command = law.wrench(&pose, &setpoint, &twist, &d).total();
            if with_force {
                command += pid
                    .update(&mut state, &f_ext, &f_d, &Vector6::zeros())
                    .wrench();
            }
            for _ in 0..10 {
                vz += 1e-4 * (command[2] + wall(z)) / m;
                z += 1e-4 * vz;
            }
        }
        eprintln!("with_force = {with_force}: F_ext = {} N", wall(z));
        wall(z)
    };
    let impedance_only = run(false);
    assert!(
        (impedance_only - 32.14).abs() < 0.05,
        "impedance only: {impedance_only} N"
    );
    let regulated = run(true);
    assert!(
        (regulated - 5.0).abs() < 1e-3,
        "with force PID: {regulated} N"
    );
}

/// Contact loss (Fig. 10): the wall disappears while the force PID is active. With `ρ ⊙` on the
/// force part the end effector stays within `d_max` past the set-point; without it, it sinks
/// far below (so the check can fail).
#[test]
fn shaping_bounds_the_motion_after_contact_loss() {
    let run = |shaped: bool| {
        let law = impedance();
        let pid = ForcePid::try_new(ForcePidParams::default()).unwrap();
        let rho = ContactShaping::try_new(ContactShapingParams::default()).unwrap();
        let mut state = ForcePidState::new();
        let setpoint = Isometry3::translation(0.0, 0.0, 0.5);
        let f_d = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
        let (m, k) = (4.0f64, 1500.0f64);
        let d = Matrix6::from_diagonal_element(2.0 * (k * m).sqrt());
        let (mut z, mut vz) = (0.63f64, 0.0f64);
        let mut min_z = z;
        for tick in 0..8_000 {
            let present = tick < 3_000;
            let wall = |z: f64| {
                if present && z < 0.65 {
                    250.0 * (0.65 - z)
                } else {
                    0.0
                }
            };
            let pose = Isometry3::translation(0.0, 0.0, z);
            let twist = Vector6::new(0.0, 0.0, vz, 0.0, 0.0, 0.0);
            let f_ext = Vector6::new(0.0, 0.0, wall(z), 0.0, 0.0, 0.0);
            let force = pid
                .update(&mut state, &f_ext, &f_d, &Vector6::zeros())
                .wrench();
            let force = if shaped {
                rho.shaping(&pose, &setpoint, &f_d).apply(&force)
            } else {
                force
            };
            let command = law.wrench(&pose, &setpoint, &twist, &d).total() + force;
            for _ in 0..10 {
                vz += 1e-4 * (command[2] + wall(z)) / m;
                z += 1e-4 * vz;
            }
            min_z = min_z.min(z);
        }
        eprintln!("shaped = {shaped}: lowest z = {min_z}");
        min_z
    };
    let d_max = ContactShapingParams::default().d_max;
    let shaped = run(true);
    assert!(shaped >= 0.5 - d_max, "with ρ: lowest z = {shaped}");
    let unshaped = run(false);
    assert!(
        unshaped < 0.5 - 2.0 * d_max,
        "without ρ: lowest z = {unshaped}"
    );
}
