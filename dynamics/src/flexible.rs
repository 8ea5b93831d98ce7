//! The flexible-joint robot model of the paper's eqs. (2)-(4).

use crate::algorithms::{gravity, gravity_derivative};
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::model::RobotModel;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector, Storage, StorageMut, U1, Vector};

/// A flexible-joint robot (reduced model of Spong, as in the paper's eqs. (2)-(4)):
///
/// ```text
/// M(q)q̈ + C(q, q̇)q̇ + g(q) = τ_J + τ_ext      (2)  link side
/// B θ̈ + τ_J = τ_m                              (3)  motor side
/// τ_J = K(θ − q) [+ D(θ̇ − q̇)]                 (4)  joint spring (optional damping)
/// ```
///
/// with link positions `q`, motor positions `θ` (reflected through the gear, so `θ = q` for
/// an unloaded spring), diagonal joint stiffness `K`, diagonal motor inertia `B` and an optional
/// diagonal joint damping `D`. The rigid link dynamics are the wrapped [`RobotModel`].
///
/// # Units
///
/// `K` in N·m/rad (N/m for prismatic joints), `B` in kg·m² (kg), `D` in N·m·s/rad.
#[derive(Debug, Clone)]
pub struct FlexibleJointModel<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    rigid: RobotModel<D>,
    stiffness: OVector<f64, D>,
    stiffness_inv: OVector<f64, D>,
    motor_inertia: OVector<f64, D>,
    damping: Option<OVector<f64, D>>,
}

/// Options of the fixed-point iteration for the static equivalent `q̄(θ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedPointOptions {
    /// Convergence when the max-norm of the step `|q_{k+1} − q_k|∞` (= the residual
    /// `|ζ(q_k) − θ|∞`) is at most this, rad.
    pub tolerance: f64,
    /// Iteration budget.
    pub max_iterations: usize,
    /// Start from the content of `q_bar` (e.g. the previous tick's `q̄`) instead of `θ`.
    pub warm_start: bool,
}

impl Default for FixedPointOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-14,
            max_iterations: 200,
            warm_start: false,
        }
    }
}

/// The outcome of a converged fixed-point iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedPointReport {
    /// Iterations done.
    pub iterations: usize,
    /// Max-norm of the last step, rad (bounds `|ζ(q̄) − θ|∞` up to the contraction factor).
    pub step: f64,
    /// Observed contraction factor (ratio of the last two step sizes; 0 if undefined).
    pub contraction: f64,
}

fn check_positive<D: Dim>(
    name: &'static str,
    v: &OVector<f64, D>,
    allow_zero: bool,
) -> Result<(), DynamicsError>
where
    DefaultAllocator: JointAllocator<D>,
{
    for (index, &value) in v.iter().enumerate() {
        let ok = value.is_finite() && (value > 0.0 || (allow_zero && value == 0.0));
        if !ok {
            return Err(DynamicsError::InvalidParameter {
                name,
                index,
                value,
                reason: if allow_zero {
                    "must be finite and non-negative"
                } else {
                    "must be finite and positive"
                },
            });
        }
    }
    Ok(())
}

impl<D: Dim> FlexibleJointModel<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// A flexible-joint model from the rigid link model, the diagonal of `K` and of `B`.
    ///
    /// # Errors
    ///
    /// [`DynamicsError::WrongSize`] if a vector is not `nv` long,
    /// [`DynamicsError::InvalidParameter`] if an entry is not finite and positive.
    pub fn try_new(
        rigid: RobotModel<D>,
        stiffness: OVector<f64, D>,
        motor_inertia: OVector<f64, D>,
    ) -> Result<Self, DynamicsError> {
        rigid.check("stiffness", "nv", stiffness.nrows())?;
        rigid.check("motor_inertia", "nv", motor_inertia.nrows())?;
        check_positive("stiffness", &stiffness, false)?;
        check_positive("motor_inertia", &motor_inertia, false)?;
        let stiffness_inv = stiffness.map(|k| 1.0 / k);
        Ok(Self {
            rigid,
            stiffness,
            stiffness_inv,
            motor_inertia,
            damping: None,
        })
    }

    /// The same model with diagonal joint damping `D` (N·m·s/rad, non-negative).
    ///
    /// # Errors
    ///
    /// [`DynamicsError::WrongSize`], [`DynamicsError::InvalidParameter`].
    pub fn with_damping(mut self, damping: OVector<f64, D>) -> Result<Self, DynamicsError> {
        self.rigid.check("damping", "nv", damping.nrows())?;
        check_positive("damping", &damping, true)?;
        self.damping = Some(damping);
        Ok(self)
    }

    /// A flexible-joint model with parameters from JSON:
    /// `{"joints": [{"name": "...", "stiffness": K, "motor_inertia": B, "damping": D}, ...]}`
    /// (`damping` optional; joints matched by name, every movable joint must appear; other
    /// top-level keys such as `"source"` are ignored). This is the format of
    /// `models/lwr3_flexible.json`.
    ///
    /// # Errors
    ///
    /// [`DynamicsError::FlexibleParameters`] if the JSON is malformed, a joint is missing or
    /// unknown; [`DynamicsError::InvalidParameter`] for a non-positive or non-finite value.
    pub fn from_json_str(rigid: RobotModel<D>, json: &str) -> Result<Self, DynamicsError> {
        #[derive(serde::Deserialize)]
        struct Entry {
            name: String,
            stiffness: f64,
            motor_inertia: f64,
            #[serde(default)]
            damping: Option<f64>,
        }
        #[derive(serde::Deserialize)]
        struct File {
            joints: Vec<Entry>,
        }
        let bad = |message: String| DynamicsError::FlexibleParameters { message };
        let file: File = serde_json::from_str(json).map_err(|e| bad(e.to_string()))?;
        let dim = rigid.dim();
        let mut k = OVector::<f64, D>::zeros_generic(dim, U1);
        let mut b = OVector::<f64, D>::zeros_generic(dim, U1);
        let mut d = OVector::<f64, D>::zeros_generic(dim, U1);
        let mut any_damping = false;
        for (i, name) in rigid.joint_names().enumerate() {
            let e = file
                .joints
                .iter()
                .find(|e| e.name == name)
                .ok_or_else(|| bad(format!("no parameters for joint `{name}`")))?;
            k[i] = e.stiffness;
            b[i] = e.motor_inertia;
            if let Some(di) = e.damping {
                d[i] = di;
                any_damping = true;
            }
        }
        for e in &file.joints {
            if rigid.joint_index(&e.name).is_none() {
                let valid: Vec<&str> = rigid.joint_names().collect();
                return Err(bad(format!(
                    "unknown joint `{}`; valid joints: {}",
                    e.name,
                    valid.join(", ")
                )));
            }
        }
        let model = Self::try_new(rigid, k, b)?;
        if any_damping {
            model.with_damping(d)
        } else {
            Ok(model)
        }
    }

    /// The rigid link-side model of eq. (2).
    pub fn rigid(&self) -> &RobotModel<D> {
        &self.rigid
    }

    /// Diagonal of the joint stiffness `K`.
    pub fn stiffness(&self) -> &OVector<f64, D> {
        &self.stiffness
    }

    /// Diagonal of the motor inertia `B`.
    pub fn motor_inertia(&self) -> &OVector<f64, D> {
        &self.motor_inertia
    }

    /// Diagonal of the joint damping, if any.
    pub fn damping(&self) -> Option<&OVector<f64, D>> {
        self.damping.as_ref()
    }

    /// The elastic joint torque `τ_J = K(θ − q)` of eq. (4), into `out`.
    ///
    /// # Panics
    ///
    /// If a vector is not `nv` long (programmer error; with `Const<N>` it cannot happen).
    pub fn joint_torque_into<S1, S2, S3>(
        &self,
        q: &Vector<f64, D, S1>,
        theta: &Vector<f64, D, S2>,
        out: &mut Vector<f64, D, S3>,
    ) where
        S1: Storage<f64, D>,
        S2: Storage<f64, D>,
        S3: StorageMut<f64, D>,
    {
        let n = self.stiffness.nrows();
        debug_assert!(
            q.nrows() == n && theta.nrows() == n && out.nrows() == n,
            "joint_torque_into: sizes"
        );
        for i in 0..n {
            out[i] = self.stiffness[i] * (theta[i] - q[i]);
        }
    }

    /// The joint torque with damping, `τ_J = K(θ − q) + D(θ̇ − q̇)` (no damping term if the
    /// model has none), into `out`.
    ///
    /// # Panics
    ///
    /// If a vector is not `nv` long.
    pub fn joint_torque_damped_into<S1, S2, S3, S4, S5>(
        &self,
        q: &Vector<f64, D, S1>,
        qd: &Vector<f64, D, S2>,
        theta: &Vector<f64, D, S3>,
        theta_d: &Vector<f64, D, S4>,
        out: &mut Vector<f64, D, S5>,
    ) where
        S1: Storage<f64, D>,
        S2: Storage<f64, D>,
        S3: Storage<f64, D>,
        S4: Storage<f64, D>,
        S5: StorageMut<f64, D>,
    {
        self.joint_torque_into(q, theta, out);
        if let Some(d) = &self.damping {
            for i in 0..d.nrows() {
                out[i] += d[i] * (theta_d[i] - qd[i]);
            }
        }
    }

    /// Potential energy of the joint springs `½(θ − q)ᵀK(θ − q)` (J).
    ///
    /// # Panics
    ///
    /// If a vector is not `nv` long.
    pub fn spring_energy<S1, S2>(&self, q: &Vector<f64, D, S1>, theta: &Vector<f64, D, S2>) -> f64
    where
        S1: Storage<f64, D>,
        S2: Storage<f64, D>,
    {
        (0..self.stiffness.nrows())
            .map(|i| 0.5 * self.stiffness[i] * (theta[i] - q[i]).powi(2))
            .sum()
    }

    /// Kinetic energy of the motors `½θ̇ᵀBθ̇` (J).
    ///
    /// # Panics
    ///
    /// If `theta_d` is not `nv` long.
    pub fn motor_kinetic_energy<S: Storage<f64, D>>(&self, theta_d: &Vector<f64, D, S>) -> f64 {
        (0..self.motor_inertia.nrows())
            .map(|i| 0.5 * self.motor_inertia[i] * theta_d[i].powi(2))
            .sum()
    }

    /// `ζ(q) = q + K⁻¹g(q)` (paper sec. III-A), into `out`: the motor position that holds the
    /// links still at `q` against gravity.
    ///
    /// # Errors
    ///
    /// [`DynamicsError::WrongSize`] for `q` or `out`.
    pub fn zeta_into<S1, S2>(
        &self,
        data: &mut RobotData<D>,
        q: &Vector<f64, D, S1>,
        out: &mut Vector<f64, D, S2>,
    ) -> Result<(), DynamicsError>
    where
        S1: Storage<f64, D>,
        S2: StorageMut<f64, D>,
    {
        self.rigid.check("out", "nv", out.nrows())?;
        let g = gravity(&self.rigid, data, q)?;
        for i in 0..g.nrows() {
            out[i] = q[i] + self.stiffness_inv[i] * g[i];
        }
        Ok(())
    }

    /// The static equivalent `q̄(θ) = ζ⁻¹(θ)`: the link position at which the joint springs
    /// balance gravity, `K(θ − q̄) = g(q̄)`, by the contraction mapping
    /// `q_{k+1} = θ − K⁻¹g(q_k)` from `q_0 = θ`, or from the given `q_bar` with
    /// [`FixedPointOptions::warm_start`] (paper sec. III-A; Ott 2008). The result is written
    /// into `q_bar`.
    ///
    /// The map contracts when `‖K⁻¹ ∂g/∂q‖ < 1`, i.e. when the joints are stiff compared
    /// with the gravity load; the convergence test is `|q_{k+1} − q_k|∞ ≤ tolerance`.
    ///
    /// # Errors
    ///
    /// [`DynamicsError::WrongSize`] for `theta`, `q_bar`; [`DynamicsError::NotContracting`] if
    /// the step stops shrinking (three successive steps not smaller than their predecessors);
    /// [`DynamicsError::NotConverged`] if the iteration budget runs out.
    ///
    /// # Allocation
    ///
    /// None.
    pub fn static_equivalent<S1, S2>(
        &self,
        data: &mut RobotData<D>,
        theta: &Vector<f64, D, S1>,
        q_bar: &mut Vector<f64, D, S2>,
        options: FixedPointOptions,
    ) -> Result<FixedPointReport, DynamicsError>
    where
        S1: Storage<f64, D>,
        S2: StorageMut<f64, D>,
    {
        self.rigid.check("theta", "nq", theta.nrows())?;
        self.rigid.check("q_bar", "nq", q_bar.nrows())?;
        if !options.warm_start || !q_bar.iter().all(|x| x.is_finite()) {
            q_bar.copy_from(theta);
        }
        let mut last_step = f64::INFINITY;
        let mut growing = 0usize;
        let mut ratio = 0.0;
        for it in 1..=options.max_iterations {
            let g = gravity(&self.rigid, data, q_bar)?;
            let mut step: f64 = 0.0;
            for i in 0..g.nrows() {
                let next = theta[i] - self.stiffness_inv[i] * g[i];
                step = step.max((next - q_bar[i]).abs());
                q_bar[i] = next;
            }
            if !step.is_finite() {
                return Err(DynamicsError::NotContracting {
                    iterations: it,
                    ratio: f64::INFINITY,
                    step,
                });
            }
            if last_step.is_finite() && last_step > 0.0 {
                ratio = step / last_step;
            }
            if step <= options.tolerance {
                return Ok(FixedPointReport {
                    iterations: it,
                    step,
                    contraction: ratio,
                });
            }
            // Near round-off the ratio is noise; only judge contraction on meaningful steps.
            if step >= last_step && step > 100.0 * options.tolerance {
                growing += 1;
                if growing >= 3 {
                    return Err(DynamicsError::NotContracting {
                        iterations: it,
                        ratio,
                        step,
                    });
                }
            } else {
                growing = 0;
            }
            last_step = step;
        }
        Err(DynamicsError::NotConverged {
            iterations: options.max_iterations,
            step: last_step,
        })
    }

    /// The static equivalent `q̄(θ)` by Newton's method on `ζ(q) = θ`, with the contraction
    /// mapping of [`Self::static_equivalent`] as the fallback; writes `q̄` into `q_bar` and
    /// `∂q̄/∂θ` at `q̄` into `jacobian`.
    ///
    /// # Math
    ///
    /// `ζ(q) = q + K⁻¹g(q)` has the derivative `I + K⁻¹∂g/∂q`, whose inverse is `∂q̄/∂θ`
    /// (Ott 2008, sec. 3.2; DESIGN.md), so Newton's step from `q_k` is
    ///
    /// ```text
    /// r_k = ζ(q_k) − θ,    q_{k+1} = q_k − (K + ∂g/∂q(q_k))⁻¹ K r_k,
    /// ```
    ///
    /// with `g` and `∂g/∂q` from one pass over the tree ([`gravity_derivative`]) and one
    /// Cholesky factorisation of `K + ∂g/∂q` per iterate. It converges quadratically: from the
    /// previous tick's `q̄`, extrapolated with its `∂q̄/∂θ` (a first-order predictor), one or
    /// two gravity passes suffice at 1 kHz where the contraction needs five or six (its rate
    /// is `‖K⁻¹∂g/∂q‖`, about 0.1 on a light-weight arm).
    ///
    /// The convergence test is that of [`Self::static_equivalent`], `|ζ(q) − θ|∞ ≤ tolerance`,
    /// here evaluated at the returned `q̄` itself, so that `∂g/∂q`, `g(q̄)`
    /// ([`RobotData::gravity_torques`]) and the body placements in `data` all belong to the
    /// returned `q̄`. [`FixedPointReport::iterations`] counts gravity passes (both methods),
    /// [`FixedPointReport::step`] is the final residual and [`FixedPointReport::contraction`]
    /// the ratio of the last two residuals.
    ///
    /// # Fallback
    ///
    /// If an iterate is not finite, `K + ∂g/∂q` is not positive definite, the residual does not
    /// shrink, or 8 Newton steps (at most `max_iterations`) do not converge, the contraction
    /// mapping restarts from `θ` with the rest of the budget, and `∂q̄/∂θ` is computed at its
    /// result as in [`Self::static_equivalent_jacobian_into`].
    ///
    /// # Errors
    ///
    /// As [`Self::static_equivalent`] (from the fallback) and
    /// [`Self::static_equivalent_jacobian_into`]; [`DynamicsError::WrongSize`] for `jacobian`.
    ///
    /// # Allocation
    ///
    /// None (the Newton step uses the first column of `jacobian` as workspace).
    pub fn static_equivalent_newton<S1, S2>(
        &self,
        data: &mut RobotData<D>,
        theta: &Vector<f64, D, S1>,
        q_bar: &mut Vector<f64, D, S2>,
        jacobian: &mut OMatrix<f64, D, D>,
        options: FixedPointOptions,
    ) -> Result<FixedPointReport, DynamicsError>
    where
        S1: Storage<f64, D>,
        S2: StorageMut<f64, D>,
    {
        self.newton(data, theta, q_bar, jacobian, options, false)
    }

    /// [`Self::static_equivalent_newton`] for a `q̄` tracked along a trajectory: `q_bar` holds
    /// the start (the previous `q̄`, or a predictor from it) and `jacobian` the previous
    /// solve's `∂q̄/∂θ`, and the first correction is a chord step with that derivative
    /// instead of a Newton step, so that the first pass over the tree computes `g` alone.
    ///
    /// # Math
    ///
    /// With `P = ∂q̄/∂θ = (K + ∂g/∂q)⁻¹ K` from a nearby solve, the chord step
    /// `q₁ = q₀ − P r₀` (`r₀ = ζ(q₀) − θ`) is a Newton step with a stale derivative:
    /// it contracts the residual by `‖(K + ∂g/∂q)⁻¹ Δ(∂g/∂q)‖`, about `‖∂²g‖ |Δq| / K`
    /// (Ortega & Rheinboldt, *Iterative Solution of Nonlinear Equations*, 1970, sec. 10.1;
    /// Kelley, *Iterative Methods for Linear and Nonlinear Equations*, 1995, sec. 5.4),
    /// small at 1 kHz (with `‖∂²g‖` of tens of N·m and `K` of 1e4 N·m/rad, `|Δq| ≈ 1e-3` rad
    /// per tick gives a few 1e-6), after a first-order predictor that leaves `r₀` of order
    /// `|Δθ|²`. So one gravity pass, one matrix-vector product, then the one
    /// pass with `∂g/∂q` that confirms convergence at the returned `q̄` (as Newton does) and
    /// gives `∂q̄/∂θ` there. Otherwise Newton continues from `q₁`, and the result is that of
    /// [`Self::static_equivalent_newton`] to the tolerance. A non-finite `jacobian` or start
    /// skips the chord step.
    ///
    /// # Errors
    ///
    /// As [`Self::static_equivalent_newton`].
    ///
    /// # Allocation
    ///
    /// None.
    pub fn static_equivalent_tracking<S1, S2>(
        &self,
        data: &mut RobotData<D>,
        theta: &Vector<f64, D, S1>,
        q_bar: &mut Vector<f64, D, S2>,
        jacobian: &mut OMatrix<f64, D, D>,
        options: FixedPointOptions,
    ) -> Result<FixedPointReport, DynamicsError>
    where
        S1: Storage<f64, D>,
        S2: StorageMut<f64, D>,
    {
        self.newton(data, theta, q_bar, jacobian, options, true)
    }

    /// The Newton iteration of [`Self::static_equivalent_newton`], with an optional chord
    /// step first ([`Self::static_equivalent_tracking`]).
    fn newton<S1, S2>(
        &self,
        data: &mut RobotData<D>,
        theta: &Vector<f64, D, S1>,
        q_bar: &mut Vector<f64, D, S2>,
        jacobian: &mut OMatrix<f64, D, D>,
        options: FixedPointOptions,
        chord: bool,
    ) -> Result<FixedPointReport, DynamicsError>
    where
        S1: Storage<f64, D>,
        S2: StorageMut<f64, D>,
    {
        /// Newton steps before the contraction takes over.
        const NEWTON_BUDGET: usize = 8;
        self.rigid.check("theta", "nq", theta.nrows())?;
        self.rigid.check("q_bar", "nq", q_bar.nrows())?;
        self.rigid.check("jacobian rows", "nv", jacobian.nrows())?;
        self.rigid
            .check("jacobian columns", "nv", jacobian.ncols())?;
        if !options.warm_start || !q_bar.iter().all(|x| x.is_finite()) {
            q_bar.copy_from(theta);
        }
        let n = self.stiffness.nrows();
        let mut last = f64::INFINITY;
        let mut passes = 0;
        if chord && options.max_iterations > 1 && jacobian.iter().all(|x| x.is_finite()) {
            passes += 1;
            gravity(&self.rigid, data, q_bar)?;
            // r₀ into the data's scratch column (the Newton loop overwrites it), then the
            // chord step q₁ = q₀ − (∂q̄/∂θ)⁻ r₀.
            let mut residual: f64 = 0.0;
            let mut r = data.scratch.column_mut(0);
            for i in 0..n {
                r[i] = q_bar[i] + self.stiffness_inv[i] * data.g[i] - theta[i];
                residual = residual.max(r[i].abs());
            }
            if residual.is_finite() {
                for c in 0..n {
                    let rc = data.scratch[(c, 0)];
                    for i in 0..n {
                        q_bar[i] -= jacobian[(i, c)] * rc;
                    }
                }
                last = residual;
            }
        }
        while passes < NEWTON_BUDGET.min(options.max_iterations) {
            passes += 1;
            gravity_derivative(&self.rigid, data, q_bar)?;
            let mut residual: f64 = 0.0;
            for i in 0..n {
                let r = q_bar[i] + self.stiffness_inv[i] * data.g[i] - theta[i];
                residual = residual.max(r.abs());
            }
            if !residual.is_finite() || (residual >= last && residual > 100.0 * options.tolerance) {
                break;
            }
            data.scratch.copy_from(&data.gravity_derivative);
            for i in 0..n {
                data.scratch[(i, i)] += self.stiffness[i];
            }
            if cholesky_in_place(&mut data.scratch).is_err() {
                break;
            }
            let ratio = if last.is_finite() && last > 0.0 {
                residual / last
            } else {
                0.0
            };
            if residual <= options.tolerance {
                self.solve_static_equivalent_jacobian(data, jacobian);
                return Ok(FixedPointReport {
                    iterations: passes,
                    step: residual,
                    contraction: ratio,
                });
            }
            // K r = K(q − θ) + g(q), solved with the factor of K + ∂g/∂q.
            let mut step = jacobian.column_mut(0);
            for i in 0..n {
                step[i] = self.stiffness[i] * (q_bar[i] - theta[i]) + data.g[i];
            }
            cholesky_solve_in_place(&data.scratch, &mut step);
            for i in 0..n {
                q_bar[i] -= step[i];
            }
            last = residual;
        }
        let report = self.static_equivalent(
            data,
            theta,
            q_bar,
            FixedPointOptions {
                warm_start: false,
                max_iterations: options.max_iterations.saturating_sub(passes).max(1),
                ..options
            },
        )?;
        self.static_equivalent_jacobian_into(data, q_bar, jacobian)?;
        Ok(FixedPointReport {
            iterations: passes + report.iterations,
            ..report
        })
    }

    /// `∂q̄/∂θ = (K + ∂g/∂q)⁻¹ K = L⁻ᵀ L⁻¹ K` into `out` from the Cholesky factor `L` of
    /// `K + ∂g/∂q` in `data.scratch` (lower triangle, strict upper triangle zero), which is
    /// overwritten by `L⁻¹`: one triangular inversion with `n` divisions instead of `n`
    /// two-sided solves with `2n` divisions each (the divisions are the latency chain).
    fn solve_static_equivalent_jacobian(
        &self,
        data: &mut RobotData<D>,
        out: &mut OMatrix<f64, D, D>,
    ) {
        let n = self.stiffness.nrows();
        let l = &mut data.scratch;
        // The reciprocals of the pivots first (independent divisions), kept on the diagonal
        // of `out` until the product below overwrites it.
        for i in 0..n {
            out[(i, i)] = 1.0 / l[(i, i)];
        }
        // L⁻¹ in place, column by column (forward substitution on e_j): column j of L⁻¹ is
        // zero above row j; while column j is computed, the columns k > j still hold L and
        // the rows k < i of column j already hold L⁻¹.
        for j in 0..n {
            l[(j, j)] = out[(j, j)];
            for i in j + 1..n {
                let mut acc = 0.0;
                for k in j..i {
                    acc += l[(i, k)] * l[(k, j)];
                }
                l[(i, j)] = -acc * out[(i, i)];
            }
        }
        // (K + ∂g/∂q)⁻¹ = L⁻ᵀ L⁻¹ (symmetric), then times K from the right.
        for j in 0..n {
            for i in j..n {
                let mut acc = 0.0;
                for k in i..n {
                    acc += l[(k, i)] * l[(k, j)];
                }
                out[(i, j)] = acc * self.stiffness[j];
                out[(j, i)] = acc * self.stiffness[i];
            }
        }
    }

    /// `∂q̄/∂θ = (I + K⁻¹ ∂g/∂q)⁻¹ = (K + ∂g/∂q)⁻¹ K` evaluated at `q_bar` (the static
    /// equivalent), written into `out`. Used for the exact `θ`-gradient of a potential
    /// evaluated at `q̄(θ)`: `∇_θ V(q̄(θ)) = (∂q̄/∂θ)ᵀ ∇_q V` (DESIGN.md, Ott 2008).
    ///
    /// # Errors
    ///
    /// [`DynamicsError::WrongSize`] for `q_bar` or `out`;
    /// [`DynamicsError::NotPositiveDefinite`] if `K + ∂g/∂q` is not positive definite (the
    /// static equivalent is then not a local contraction).
    ///
    /// # Allocation
    ///
    /// None (uses the data's scratch matrix).
    pub fn static_equivalent_jacobian_into<S>(
        &self,
        data: &mut RobotData<D>,
        q_bar: &Vector<f64, D, S>,
        out: &mut OMatrix<f64, D, D>,
    ) -> Result<(), DynamicsError>
    where
        S: Storage<f64, D>,
    {
        self.rigid.check("out rows", "nv", out.nrows())?;
        self.rigid.check("out columns", "nv", out.ncols())?;
        gravity_derivative(&self.rigid, data, q_bar)?;
        let n = self.stiffness.nrows();
        data.scratch.copy_from(&data.gravity_derivative);
        for i in 0..n {
            data.scratch[(i, i)] += self.stiffness[i];
        }
        cholesky_in_place(&mut data.scratch)?;
        self.solve_static_equivalent_jacobian(data, out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf;
    use nalgebra::{Const, DVector, Dyn, SMatrix, SVector};

    type V7 = SVector<f64, 7>;

    fn flexible<D: Dim>() -> FlexibleJointModel<D>
    where
        DefaultAllocator: JointAllocator<D>,
    {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../models");
        let rigid = urdf::load_file(format!("{dir}/lwr3.urdf")).unwrap();
        let json = std::fs::read_to_string(format!("{dir}/lwr3_flexible.json")).unwrap();
        FlexibleJointModel::from_json_str(rigid, &json).unwrap()
    }

    /// Newton from `θ` (cold) and from a predictor (warm) reaches the contraction mapping's
    /// `q̄` to the tolerance, in fewer gravity passes, with the same `∂q̄/∂θ`, and leaves
    /// `g(q̄)` in the data. Tolerance: both satisfy `|ζ(q̄) − θ|∞ ≤ 1e-14` with
    /// `‖∂q̄/∂θ‖ ≈ 1.1`, so they differ by ~2e-14.
    #[test]
    fn newton_equals_the_contraction_mapping() {
        let f = flexible::<Const<7>>();
        let mut data = RobotData::new(f.rigid());
        let options = FixedPointOptions::default();
        for k in 0..50 {
            let theta = V7::from_fn(|i, _| 1.3 * ((k * 7 + i) as f64 * 0.61).sin());
            let mut q_fp = theta;
            let fp = f
                .static_equivalent(&mut data, &theta, &mut q_fp, options)
                .unwrap();
            let mut dq_fp = SMatrix::<f64, 7, 7>::zeros();
            f.static_equivalent_jacobian_into(&mut data, &q_fp, &mut dq_fp)
                .unwrap();
            let mut q = V7::zeros();
            let mut dq = SMatrix::<f64, 7, 7>::zeros();
            let cold = f
                .static_equivalent_newton(&mut data, &theta, &mut q, &mut dq, options)
                .unwrap();
            assert!((q - q_fp).amax() <= 1e-13, "{k}: {:e}", (q - q_fp).amax());
            assert!((dq - dq_fp).amax() <= 1e-12);
            assert!(cold.step <= options.tolerance);
            assert!(cold.iterations < fp.iterations, "{cold:?} vs {fp:?}");
            let g = crate::algorithms::gravity(f.rigid(), &mut RobotData::new(f.rigid()), &q)
                .unwrap()
                .clone_owned();
            assert!((data.gravity_torques() - g).amax() <= 1e-12);
            // Warm: a 1 ms step at 1 rad/s from the solved point, with the predictor.
            let theta2 = theta.add_scalar(1e-3);
            let mut q2 = q + dq * V7::from_element(1e-3);
            let warm = f
                .static_equivalent_newton(
                    &mut data,
                    &theta2,
                    &mut q2,
                    &mut dq,
                    FixedPointOptions {
                        warm_start: true,
                        ..options
                    },
                )
                .unwrap();
            let mut q2_fp = theta2;
            f.static_equivalent(&mut data, &theta2, &mut q2_fp, options)
                .unwrap();
            assert!((q2 - q2_fp).amax() <= 1e-13);
            assert!(warm.iterations <= 2, "{warm:?}");
        }
    }

    /// Tracking along a 1 kHz trajectory (every joint at up to 1 rad/s): the chord start gives
    /// the Newton result to the tolerance, with `∂q̄/∂θ` at the returned `q̄`, in two passes
    /// (one without `∂g/∂q`); a useless derivative (zero: no step; NaN: skipped) costs a
    /// pass, not the result. Tolerance: both sides satisfy `|ζ(q̄) − θ|∞ ≤ 1e-14` and
    /// `‖∂q̄/∂θ‖ ≈ 1.1`, so `q̄` agrees to ~2e-14; `∂q̄/∂θ` is evaluated at points 2e-14 apart.
    #[test]
    fn tracking_equals_newton_in_two_passes() {
        let f = flexible::<Const<7>>();
        let mut data = RobotData::new(f.rigid());
        let options = FixedPointOptions {
            warm_start: true,
            ..FixedPointOptions::default()
        };
        let at = |k: usize| {
            V7::from_fn(|i, _| 0.8 * ((k as f64 * 1e-3) * (1.0 + 0.1 * i as f64) + i as f64).sin())
        };
        let mut q = V7::zeros();
        let mut dq = SMatrix::<f64, 7, 7>::zeros();
        f.static_equivalent_newton(&mut data, &at(0), &mut q, &mut dq, options)
            .unwrap();
        for k in 1..400 {
            let (theta, prev) = (at(k), at(k - 1));
            let mut q_track = q + dq * (theta - prev);
            let report = f
                .static_equivalent_tracking(&mut data, &theta, &mut q_track, &mut dq, options)
                .unwrap();
            assert_eq!(report.iterations, 2, "tick {k}: {report:?}");
            assert!(report.step <= options.tolerance);
            let (mut q_newton, mut dq_newton) = (q, SMatrix::<f64, 7, 7>::zeros());
            f.static_equivalent_newton(&mut data, &theta, &mut q_newton, &mut dq_newton, options)
                .unwrap();
            assert!((q_track - q_newton).amax() <= 1e-13, "tick {k}");
            assert!((dq - dq_newton).amax() <= 1e-12, "tick {k}");
            q = q_track;
        }
        for bad in [0.0, f64::NAN] {
            let theta = at(500);
            let mut q_bad = q;
            let mut dq_bad = SMatrix::<f64, 7, 7>::from_element(bad);
            f.static_equivalent_tracking(&mut data, &theta, &mut q_bad, &mut dq_bad, options)
                .unwrap();
            let mut q_newton = q;
            f.static_equivalent_newton(&mut data, &theta, &mut q_newton, &mut dq, options)
                .unwrap();
            assert!((q_bad - q_newton).amax() <= 1e-13, "derivative {bad}");
            assert!((dq_bad - dq).amax() <= 1e-12, "derivative {bad}");
        }
    }

    /// `Dyn` agrees with `Const`, and joints too soft to hold the arm give the contraction's
    /// typed error through the fallback (Newton alone could find a solution that is not a
    /// contraction's fixed point; the documented behaviour is kept).
    #[test]
    fn newton_dyn_agrees_and_soft_joints_keep_the_typed_error() {
        let f7 = flexible::<Const<7>>();
        let fd = flexible::<Dyn>();
        let theta = V7::from_fn(|i, _| 0.3 * i as f64 - 0.9);
        let (mut q7, mut dq7) = (V7::zeros(), SMatrix::<f64, 7, 7>::zeros());
        f7.static_equivalent_newton(
            &mut RobotData::new(f7.rigid()),
            &theta,
            &mut q7,
            &mut dq7,
            FixedPointOptions::default(),
        )
        .unwrap();
        let thetad = DVector::from_column_slice(theta.as_slice());
        let (mut qd, mut dqd) = (DVector::zeros(7), nalgebra::DMatrix::zeros(7, 7));
        fd.static_equivalent_newton(
            &mut RobotData::new(fd.rigid()),
            &thetad,
            &mut qd,
            &mut dqd,
            FixedPointOptions::default(),
        )
        .unwrap();
        assert!((qd - DVector::from_column_slice(q7.as_slice())).amax() <= 1e-15);

        let soft = FlexibleJointModel::try_new(
            fd.rigid().clone(),
            DVector::from_element(7, 1.0),
            DVector::from_element(7, 0.3),
        )
        .unwrap();
        let theta = thetad.add_scalar(0.3);
        let err = soft
            .static_equivalent_newton(
                &mut RobotData::new(soft.rigid()),
                &theta,
                &mut DVector::zeros(7),
                &mut nalgebra::DMatrix::zeros(7, 7),
                FixedPointOptions::default(),
            )
            .unwrap_err();
        let expected = soft
            .static_equivalent(
                &mut RobotData::new(soft.rigid()),
                &theta,
                &mut DVector::zeros(7),
                FixedPointOptions::default(),
            )
            .unwrap_err();
        assert!(
            matches!(err, DynamicsError::NotContracting { .. }),
            "{err:?}"
        );
        assert_eq!(
            std::mem::discriminant(&err),
            std::mem::discriminant(&expected)
        );
    }
}
