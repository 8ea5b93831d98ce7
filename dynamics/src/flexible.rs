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
        out.fill(0.0);
        for j in 0..n {
            out[(j, j)] = self.stiffness[j];
            let mut col = out.column_mut(j);
            cholesky_solve_in_place(&data.scratch, &mut col);
        }
        Ok(())
    }
}
