//! Task energy (section III-G): how much the force part must spend, estimated before the task
//! runs, so that the tank can be initialised with it ([`TankConfig::from_task_energy`]).
//!
//! Two estimates on the same statics ([`ContactStatics`]: translational impedance stiffness
//! `K_I`, set-point `p_s`, environment stiffness `K_W`, environment rest position `p_w0`, all
//! in the base frame):
//!
//! - [`TaskEnergy::paper_eq25`], eqs. (24)-(25) exactly as written;
//! - [`TaskEnergy::physical_estimate`], the quasi-static work of the force part between the
//!   impedance-only and the regulated contact equilibria.
//!
//! On Table I's simulation values they give 4.232 J and 10.31 J (see the tests); the DESIGN
//! note asks that both be reported against the drain measured in simulation.
//!
//! [`TankConfig::from_task_energy`]: crate::TankConfig::from_task_energy

use nalgebra::{Matrix3, Vector3};

use crate::config::finite;
use crate::error::TankError;

/// The linear contact statics of section III-G, translational part.
///
/// # Math
///
/// Impedance force on the robot `−K_I (p − p_s)`; environment force on the robot (the
/// measured `f_ext`) `K_W (p_w0 − p)`, the paper's "simple virtual wall" modelled as a linear
/// spring, without damping. `K_I` must be symmetric positive definite, `K_W` symmetric positive
/// semidefinite (a wall that only resists along its normal, `k_w n nᵀ`, is allowed).
///
/// # Frames
///
/// All vectors and matrices in the base frame.
///
/// # Units
///
/// N/m, m.
///
/// # Errors
///
/// [`ContactStatics::try_new`]: a non-finite entry; `K_I` not symmetric positive definite
/// (field `"task_energy.impedance_stiffness"`); `K_W` not symmetric positive semidefinite
/// (field `"task_energy.environment_stiffness"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactStatics {
    impedance_stiffness: Matrix3<f64>,
    environment_stiffness: Matrix3<f64>,
    setpoint: Vector3<f64>,
    environment_rest: Vector3<f64>,
}

/// Which estimate a [`TaskEnergy`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TaskEnergyMethod {
    /// Eqs. (24)-(25) as written ([`TaskEnergy::paper_eq25`]).
    PaperEq25,
    /// Quasi-static work of the force part ([`TaskEnergy::physical_estimate`]).
    QuasiStaticWork,
}

/// A task-energy estimate `E_T` \[J\] and the equilibria it was computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskEnergy {
    energy: f64,
    method: TaskEnergyMethod,
    start: Vector3<f64>,
    regulated: Vector3<f64>,
}

fn check_symmetric(
    field: &'static str,
    kind: &'static str,
    m: &Matrix3<f64>,
) -> Result<(), TankError> {
    for &v in m.iter() {
        finite(field, v)?;
    }
    let scale = m.abs().max().max(f64::MIN_POSITIVE);
    if (m - m.transpose()).abs().max() > 1e-12 * scale {
        return Err(TankError::NotPositiveDefinite {
            field,
            kind,
            reason: "not symmetric",
        });
    }
    Ok(())
}

impl ContactStatics {
    /// Validate the statics.
    ///
    /// # Errors
    ///
    /// See the type's `# Errors`.
    pub fn try_new(
        impedance_stiffness: Matrix3<f64>,
        environment_stiffness: Matrix3<f64>,
        setpoint: Vector3<f64>,
        environment_rest: Vector3<f64>,
    ) -> Result<Self, TankError> {
        const KI: &str = "task_energy.impedance_stiffness";
        const KW: &str = "task_energy.environment_stiffness";
        check_symmetric(KI, "definite", &impedance_stiffness)?;
        check_symmetric(KW, "semidefinite", &environment_stiffness)?;
        if impedance_stiffness.cholesky().is_none() {
            return Err(TankError::NotPositiveDefinite {
                field: KI,
                kind: "definite",
                reason: "a non-positive pivot in its Cholesky factorisation",
            });
        }
        let sym = environment_stiffness.symmetric_eigenvalues();
        let scale = environment_stiffness.abs().max().max(f64::MIN_POSITIVE);
        if sym.min() < -1e-12 * scale {
            return Err(TankError::NotPositiveDefinite {
                field: KW,
                kind: "semidefinite",
                reason: "a negative eigenvalue",
            });
        }
        for &v in setpoint.iter() {
            finite("task_energy.setpoint", v)?;
        }
        for &v in environment_rest.iter() {
            finite("task_energy.environment_rest", v)?;
        }
        Ok(Self {
            impedance_stiffness,
            environment_stiffness,
            setpoint,
            environment_rest,
        })
    }

    /// `K_I` (`K_x,t` in the paper) \[N/m\].
    pub fn impedance_stiffness(&self) -> &Matrix3<f64> {
        &self.impedance_stiffness
    }

    /// `K_W` (`K_w,t` in the paper) \[N/m\].
    pub fn environment_stiffness(&self) -> &Matrix3<f64> {
        &self.environment_stiffness
    }

    /// The impedance set-point `p_s` \[m\].
    pub fn setpoint(&self) -> &Vector3<f64> {
        &self.setpoint
    }

    /// The environment's rest position `p_w0` \[m\].
    pub fn environment_rest(&self) -> &Vector3<f64> {
        &self.environment_rest
    }

    /// The force on the robot from the environment at `p`, `f_ext = K_W (p_w0 − p)` \[N\].
    pub fn contact_force(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.environment_stiffness * (self.environment_rest - p)
    }

    /// The force the force part must apply to hold the robot still at `p`:
    /// `f_F = K_I (p − p_s) + K_W (p − p_w0)` \[N\].
    pub fn holding_force(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.impedance_stiffness * (p - self.setpoint)
            + self.environment_stiffness * (p - self.environment_rest)
    }

    /// The impedance-only equilibrium `p_0 = K⁻¹ (K_I p_s + K_W p_w0)`, `K = K_I + K_W` \[m\].
    pub fn impedance_equilibrium(&self) -> Vector3<f64> {
        let k = self.impedance_stiffness + self.environment_stiffness;
        let rhs = self.impedance_stiffness * self.setpoint
            + self.environment_stiffness * self.environment_rest;
        // K_I ≻ 0 and K_W ⪰ 0 (validated), so K ≻ 0 and Cholesky succeeds.
        match k.cholesky() {
            Some(c) => c.solve(&rhs),
            None => Vector3::repeat(f64::NAN),
        }
    }
}

/// The contact normal `n = f_d / ‖f_d‖` and `‖f_d‖`.
fn normal_of(desired_force: &Vector3<f64>) -> Result<(Vector3<f64>, f64), TankError> {
    for &v in desired_force.iter() {
        finite("task_energy.desired_force", v)?;
    }
    let f = desired_force.norm();
    if f.is_nan() || f <= 0.0 {
        return Err(TankError::NotPositive {
            field: "task_energy.desired_force (norm)",
            value: f,
        });
    }
    Ok((desired_force / f, f))
}

/// The normal components of eq. (24) along `n`: `(k_I, k_W, s, w_0, k_I − k_W)`.
///
/// # Errors
///
/// `k_I = k_W` (no unique `p_w`).
fn normal_balance(
    statics: &ContactStatics,
    n: &Vector3<f64>,
) -> Result<(f64, f64, f64, f64, f64), TankError> {
    let k_i = n.dot(&(statics.impedance_stiffness * n));
    let k_w = n.dot(&(statics.environment_stiffness * n));
    let den = k_i - k_w;
    if den.is_nan() || den.abs() <= 1e-12 * (k_i.abs() + k_w.abs()) {
        return Err(TankError::Singular {
            field: "task_energy: nᵀK_I n − nᵀK_W n",
            reason: "eq. (24) has no unique wall position p_w",
        });
    }
    Ok((
        k_i,
        k_w,
        n.dot(&statics.setpoint),
        n.dot(&statics.environment_rest),
        den,
    ))
}

impl TaskEnergy {
    /// Eqs. (24)-(25) as written, for a constant desired force `f_d`, along the contact normal.
    ///
    /// # Math
    ///
    /// Eq. (24) `f_I|_{p = p_w} + f_d = f_W` with, *as the paper defines them*,
    /// `f_I = K_I (p − p_s)` and `f_W = K_W (p_w − p_w0)`, is a force balance along the contact
    /// normal `n = f_d / ‖f_d‖` (the paper's example is 1-D, along `z`). With the normal
    /// components `k_I = nᵀK_I n`, `k_W = nᵀK_W n`, `s = nᵀp_s`, `w_0 = nᵀp_w0`,
    /// `f = ‖f_d‖`:
    ///
    /// ```text
    /// k_I (p_w − s) + f = k_W (p_w − w_0)
    /// ⇒ p_w = (k_I s − k_W w_0 − f) / (k_I − k_W),
    /// E_T = ½ k_W (p_w − w_0)²                         (25), constant f_d
    /// ```
    ///
    /// **Sign convention that yields 4.232 J.** Both `f_I` and `f_W` are taken as the
    /// springs' *extension* forces `k(p − p_rest)` (not the forces they apply to the robot),
    /// and `f_d` enters with the sign of the desired external force (`f_d = (0, 0, 5)` N in
    /// Table I, so `f = +5` N along `n = +z`). With Table I (`K_I = 1500 I`, `K_W = 250 I`
    /// N/m, `p_s,z = 0.5`, `p_w0,z = 0.65` m): `1250 p_w = 750 − 162.5 − 5`, `p_w = 0.466` m,
    /// `E_T = ½ · 250 · 0.184² = 4.232` J, the paper's value. Read as a full 3-D balance with
    /// the isotropic `K_W` of Table I, (24)-(25) would also count the tangential set-point
    /// offset `p_s,x = −0.39` m as wall compression and give 31.61 J; the paper's number is the
    /// normal component. Physically this `p_w` lies beyond the set-point (below `p_s = 0.5`
    /// m) and the task does not start from the wall's rest position but from the
    /// impedance-only contact (≈ 32 N), so this is not the work the force part does; see
    /// [`TaskEnergy::physical_estimate`]. The time integral of (25) for a time-varying `f_d`
    /// (an energy integrated over time, J·s, as printed) is
    /// [`TaskEnergy::paper_eq25_integral`]; for constant `f_d` the paper itself uses the
    /// terminal value, as here.
    ///
    /// [`TaskEnergy::regulated_position`] is `p_w0 + (p_w − w_0) n`, the wall point displaced
    /// along the normal.
    ///
    /// # Errors
    ///
    /// `task_energy.desired_force` non-finite or zero; `k_I = k_W` (no unique `p_w`).
    pub fn paper_eq25(
        statics: &ContactStatics,
        desired_force: &Vector3<f64>,
    ) -> Result<Self, TankError> {
        let (n, f) = normal_of(desired_force)?;
        let (k_i, k_w, s, w0, den) = normal_balance(statics, &n)?;
        let p_w = (k_i * s - k_w * w0 - f) / den;
        let e = p_w - w0;
        Ok(Self {
            energy: 0.5 * k_w * e * e,
            method: TaskEnergyMethod::PaperEq25,
            start: statics.environment_rest,
            regulated: statics.environment_rest + n * e,
        })
    }

    /// Eq. (25) as printed, with its time integral, for a time-varying desired force:
    /// `E_T(t) = ∫₀ᵗ ½ (p_w(σ) − p_w0)ᵀ K_W (p_w(σ) − p_w0) dσ`, with `p_w(σ)` from eq. (24)
    /// for `f_d(σ)` \[J·s\].
    ///
    /// # Math
    ///
    /// Along the contact normal `n = f_d(t)/‖f_d(t)‖` (fixed: the direction at the end),
    /// eq. (24) gives `p_w(σ) − w_0 = (k_I (s − w_0) − f(σ)) / (k_I − k_W)` with
    /// `f(σ) = nᵀ f_d(σ)` (as in [`TaskEnergy::paper_eq25`]); the integrand
    /// `½ k_W (p_w(σ) − w_0)²` is integrated by composite Simpson's rule over `intervals`
    /// (rounded up to even) sub-intervals, exact when `f_d` is affine in time. For a constant
    /// `f_d` it is `t · E_T` of the terminal formula. Note the unit: as printed, (25) integrates
    /// an energy over time; the paper's own number (4.232 J) is the terminal energy.
    ///
    /// # Errors
    ///
    /// `task_energy.duration` non-finite or `<= 0`, `task_energy.intervals` zero; `f_d(t)`
    /// zero or non-finite; a non-finite `f_d(σ)` (`task_energy.desired_force(t)`); `k_I = k_W`.
    pub fn paper_eq25_integral(
        statics: &ContactStatics,
        desired_force: &dyn Fn(f64) -> Vector3<f64>,
        duration: f64,
        intervals: usize,
    ) -> Result<f64, TankError> {
        let t = crate::config::positive("task_energy.duration", duration)?;
        if intervals == 0 {
            return Err(TankError::BelowMinimum {
                field: "task_energy.intervals",
                min: 1.0,
                value: 0.0,
            });
        }
        let (n, _) = normal_of(&desired_force(t))?;
        let (k_i, k_w, s, w0, den) = normal_balance(statics, &n)?;
        let m = intervals + intervals % 2;
        let h = t / m as f64;
        let mut sum = 0.0;
        for j in 0..=m {
            let sigma = j as f64 * h;
            let f = crate::config::finite(
                "task_energy.desired_force(t)",
                n.dot(&desired_force(sigma)),
            )?;
            let e = (k_i * (s - w0) - f) / den;
            let weight = if j == 0 || j == m {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += weight * 0.5 * k_w * e * e;
        }
        Ok(sum * h / 3.0)
    }

    /// The quasi-static work the force part must do to bring the contact force along the
    /// contact normal from its impedance-only value to the desired one.
    ///
    /// # Math
    ///
    /// Let `n = f_d / ‖f_d‖` be the contact normal (the direction of the desired external
    /// force `f_d`, Table I: `(0, 0, 5)` N) and `f_n = ‖f_d‖` the desired normal force. The
    /// force part pushes along `n`: `f_F = λ n`. A quasi-static equilibrium balances the
    /// impedance spring, the environment and the force part:
    ///
    /// ```text
    /// −K_I (p − p_s) + K_W (p_w0 − p) + λ n = 0
    /// ⇒ p(λ) = p_0 + λ K⁻¹ n,   K = K_I + K_W ≻ 0,   p_0 = K⁻¹ (K_I p_s + K_W p_w0),
    /// ```
    ///
    /// `p_0` being the impedance-only contact state (`λ = 0`). The normal contact force along
    /// the path is `nᵀ f_ext(p(λ)) = nᵀ K_W (p_w0 − p_0) − λ nᵀ K_W K⁻¹ n`, affine in `λ`; it
    /// reaches `f_n` at
    ///
    /// ```text
    /// λ* = (nᵀ K_W (p_w0 − p_0) − f_n) / (nᵀ K_W K⁻¹ n).
    /// ```
    ///
    /// The work of the force part along the path (it is the only source that changes; the
    /// impedance spring and the environment are conservative here) is
    ///
    /// ```text
    /// W = ∫_0^{λ*} f_Fᵀ dp = ∫_0^{λ*} λ nᵀ K⁻¹ n dλ = ½ λ*² nᵀ K⁻¹ n
    ///   = ½ (p* − p_0)ᵀ K (p* − p_0),   p* = p(λ*),
    /// ```
    ///
    /// i.e. the increase of the total spring energy
    /// `V(p) = ½(p−p_s)ᵀK_I(p−p_s) + ½(p−p_w0)ᵀK_W(p−p_w0)` between the two equilibria (the
    /// holding force is `∇V = K(p − p_0)`, and `∇V(p_0) = 0`). `W ≥ 0` whichever way the force
    /// must change (pushing harder or, as in Table I, pulling back). It is independent of the path for any
    /// symmetric `K` (the holding force `K(p − p_0)` is a gradient). In 1-D it reduces to
    /// `W = ½ (f_0 − f_n)² (k_I + k_W) / k_W²` with `f_0` the impedance-only contact force. On
    /// Table I: `p_0 = 0.5214` m, `f_0 = 32.14` N, `p* = 0.63` m, `λ* = 190` N,
    /// `W = 10.31` J.
    ///
    /// This is a lower bound on what the force part must spend: damping, PID overshoot and the
    /// robot's own motion add to it (use the margin of
    /// [`TankConfig::from_task_energy`](crate::TankConfig::from_task_energy)).
    ///
    /// # Errors
    ///
    /// `task_energy.desired_force` non-finite or zero; `|nᵀ K_W K⁻¹ n| ≤ 10⁻¹²` (the environment
    /// does not resist along `n`: no force can be regulated); the impedance-only state is not in
    /// contact (`nᵀ f_ext(p_0) ≤ 0`).
    pub fn physical_estimate(
        statics: &ContactStatics,
        desired_force: &Vector3<f64>,
    ) -> Result<Self, TankError> {
        let (n, f_n) = normal_of(desired_force)?;
        let k = statics.impedance_stiffness + statics.environment_stiffness;
        let Some(chol) = k.cholesky() else {
            return Err(TankError::Singular {
                field: "task_energy: K_I + K_W",
                reason: "not positive definite",
            });
        };
        let p0 = statics.impedance_equilibrium();
        let f0 = n.dot(&statics.contact_force(&p0));
        if f0.is_nan() || f0 <= 0.0 {
            return Err(TankError::NoImpedanceContact { normal_force: f0 });
        }
        let kinv_n = chol.solve(&n);
        let compliance = n.dot(&kinv_n);
        let gain = n.dot(&(statics.environment_stiffness * kinv_n));
        if gain.is_nan() || gain.abs() <= 1e-12 {
            return Err(TankError::Singular {
                field: "task_energy: nᵀ K_W K⁻¹ n",
                reason: "the environment does not resist along the contact normal",
            });
        }
        let lambda = (f0 - f_n) / gain;
        Ok(Self {
            energy: 0.5 * lambda * lambda * compliance,
            method: TaskEnergyMethod::QuasiStaticWork,
            start: p0,
            regulated: p0 + kinv_n * lambda,
        })
    }

    /// `E_T` \[J\].
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// Which estimate this is.
    pub fn method(&self) -> TaskEnergyMethod {
        self.method
    }

    /// Where the estimate starts: the impedance-only equilibrium `p_0` (quasi-static work), or
    /// the wall rest position `p_w0` (eq. (25)) \[m\].
    pub fn start_position(&self) -> &Vector3<f64> {
        &self.start
    }

    /// The regulated position: `p*` (quasi-static work) or `p_w` of eq. (24) \[m\].
    pub fn regulated_position(&self) -> &Vector3<f64> {
        &self.regulated
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Table I, simulation (translational part).
    pub(crate) fn table_one() -> ContactStatics {
        ContactStatics::try_new(
            Matrix3::from_diagonal_element(1500.0),
            Matrix3::from_diagonal_element(250.0),
            Vector3::new(-0.39, 0.0, 0.5),
            Vector3::new(0.0, 0.0, 0.65),
        )
        .unwrap()
    }

    const F_D: Vector3<f64> = Vector3::new(0.0, 0.0, 5.0);

    #[test]
    fn paper_formula_gives_4_232_joules_on_table_one() {
        let t = TaskEnergy::paper_eq25(&table_one(), &F_D).unwrap();
        assert_eq!(t.method(), TaskEnergyMethod::PaperEq25);
        assert_relative_eq!(t.regulated_position().z, 0.466, epsilon = 1e-12);
        assert_relative_eq!(t.energy(), 4.232, epsilon = 1e-12);
        // Printed to the paper's precision.
        assert_eq!(format!("{:.3}", t.energy()), "4.232");
    }

    #[test]
    fn eq25_integral_matches_closed_forms() {
        let st = table_one();
        // Constant f_d: t · E_T (4.232 J over 2 s: 8.464 J·s), for any number of intervals.
        for n in [1, 2, 7, 100] {
            let v = TaskEnergy::paper_eq25_integral(&st, &|_| F_D, 2.0, n).unwrap();
            assert_relative_eq!(v, 2.0 * 4.232, epsilon = 1e-12);
        }
        // A ramp f_d(σ) = 5 σ / t N: e(σ) = a + b σ with a = (k_I (s − w0)) / (k_I − k_W)
        // = −0.18 m and b = −5 / (1250 t); ∫ ½ k_W e² = ½ k_W ((a + b t)³ − a³) / (3 b).
        let t = 2.0;
        let v = TaskEnergy::paper_eq25_integral(&st, &|sg| F_D * (sg / t), t, 4).unwrap();
        let (a, b) = (1500.0 * (0.5 - 0.65) / 1250.0, -5.0 / (1250.0 * t));
        let closed = 0.5 * 250.0 * ((a + b * t).powi(3) - a.powi(3)) / (3.0 * b);
        assert_relative_eq!(v, closed, epsilon = 1e-12);
        // Refusals name the field.
        let e = TaskEnergy::paper_eq25_integral(&st, &|_| F_D, 0.0, 4).unwrap_err();
        assert_eq!(e.to_string(), "task_energy.duration must be > 0, got 0");
        assert!(TaskEnergy::paper_eq25_integral(&st, &|_| F_D, 1.0, 0).is_err());
        assert!(TaskEnergy::paper_eq25_integral(&st, &|_| Vector3::zeros(), 1.0, 4).is_err());
        let nan = |sg: f64| {
            if sg > 0.5 {
                Vector3::new(0.0, 0.0, f64::NAN)
            } else {
                F_D
            }
        };
        assert!(
            TaskEnergy::paper_eq25_integral(
                &st,
                &|sg| if sg < 1.0 { nan(sg) } else { F_D },
                1.0,
                4
            )
            .is_err()
        );
    }

    #[test]
    fn physical_estimate_is_10_3_joules_on_table_one() {
        let s = table_one();
        let t = TaskEnergy::physical_estimate(&s, &F_D).unwrap();
        assert_eq!(t.method(), TaskEnergyMethod::QuasiStaticWork);
        let p0 = t.start_position();
        assert_relative_eq!(p0.z, (750.0 + 162.5) / 1750.0, epsilon = 1e-12);
        assert_relative_eq!(s.contact_force(p0).z, 32.142857142857, epsilon = 1e-9);
        assert_relative_eq!(t.regulated_position().z, 0.63, epsilon = 1e-12);
        assert_relative_eq!(
            s.contact_force(t.regulated_position()).z,
            5.0,
            epsilon = 1e-9
        );
        // ½ (f_0 − f_n)² (k_I + k_W) / k_W² = ½ · (27.142857)² · 1750 / 62500.
        let p0z = 912.5 / 1750.0;
        let closed = 0.5 * (250.0 * (0.65 - p0z) - 5.0_f64).powi(2) * 1750.0 / 250.0_f64.powi(2);
        assert_relative_eq!(t.energy(), closed, epsilon = 1e-12);
        assert_eq!(format!("{:.2}", t.energy()), "10.31");
    }

    #[test]
    fn work_is_the_spring_energy_difference() {
        let s = table_one();
        let t = TaskEnergy::physical_estimate(&s, &F_D).unwrap();
        let v = |p: &Vector3<f64>| {
            let a = p - s.setpoint();
            let b = p - s.environment_rest();
            0.5 * a.dot(&(s.impedance_stiffness() * a))
                + 0.5 * b.dot(&(s.environment_stiffness() * b))
        };
        assert_relative_eq!(
            t.energy(),
            v(t.regulated_position()) - v(t.start_position()),
            epsilon = 1e-9
        );
    }

    #[test]
    fn rank_one_wall_is_allowed() {
        let n = Vector3::new(0.0, 0.0, 1.0);
        let s = ContactStatics::try_new(
            Matrix3::from_diagonal_element(1500.0),
            n * n.transpose() * 250.0,
            Vector3::new(-0.39, 0.0, 0.5),
            Vector3::new(0.0, 0.0, 0.65),
        )
        .unwrap();
        let t = TaskEnergy::physical_estimate(&s, &F_D).unwrap();
        assert_relative_eq!(t.energy(), 10.314285714285714, epsilon = 1e-9);
        // Eq. (24) along the normal does not see the tangential stiffness: same 4.232 J.
        let p = TaskEnergy::paper_eq25(&s, &F_D).unwrap();
        assert_relative_eq!(p.energy(), 4.232, epsilon = 1e-12);
    }

    #[test]
    fn refusals_name_the_field() {
        let eye = Matrix3::<f64>::identity();
        let z = Vector3::zeros();
        let e = ContactStatics::try_new(-eye, eye, z, z).unwrap_err();
        assert!(
            e.to_string().contains("task_energy.impedance_stiffness"),
            "{e}"
        );
        let mut asym = eye;
        asym[(0, 1)] = 0.5;
        let e = ContactStatics::try_new(eye, asym, z, z).unwrap_err();
        assert!(e.to_string().contains("not symmetric"), "{e}");
        let e = ContactStatics::try_new(eye, -eye, z, z).unwrap_err();
        assert!(e.to_string().contains("environment_stiffness"), "{e}");
        let e = ContactStatics::try_new(eye, eye, Vector3::repeat(f64::NAN), z).unwrap_err();
        assert_eq!(
            e.to_string(),
            "task_energy.setpoint must be finite, got NaN"
        );

        let s = table_one();
        let e = TaskEnergy::physical_estimate(&s, &Vector3::zeros()).unwrap_err();
        assert!(e.to_string().contains("task_energy.desired_force"), "{e}");
        // Set-point above the wall: the impedance-only state is not in contact.
        let free = ContactStatics::try_new(
            *s.impedance_stiffness(),
            *s.environment_stiffness(),
            Vector3::new(0.0, 0.0, 0.8),
            Vector3::new(0.0, 0.0, 0.65),
        )
        .unwrap();
        assert!(matches!(
            TaskEnergy::physical_estimate(&free, &F_D),
            Err(TankError::NoImpedanceContact { .. })
        ));
        // k_I = k_W along the normal: eq. (24) has no unique solution.
        let same = ContactStatics::try_new(eye, eye, z, z).unwrap();
        assert!(matches!(
            TaskEnergy::paper_eq25(&same, &F_D),
            Err(TankError::Singular { .. })
        ));
    }
}
