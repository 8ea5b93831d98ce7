//! The shared per-tick robot context: what several blocks of a controller need at one
//! configuration, computed once per tick into a workspace the caller owns (in the spirit of
//! Pinocchio's `Data` and Drake's cache).
//!
//! # Math
//! For a flexible-joint robot (eqs. (2)-(4)) the controller sees the motor positions `θ`; the
//! link-side quantities are taken at the static equivalent `q̄(θ)`, the solution of
//! `K(θ − q̄) = g(q̄)` (Sec. III-A), solved by Newton's method from the first-order predictor
//! `q̄(θ⁻) + ∂q̄/∂θ (θ − θ⁻)` (Ott, *Cartesian Impedance Control of Redundant and
//! Flexible-Joint Robots*, Springer 2008, ch. 4), with `∂q̄/∂θ = (I + K⁻¹ ∂g/∂q)⁻¹`. Then
//!
//! ```text
//! x = f(q̄),   J_θ = J(q̄) ∂q̄/∂θ  (VelocityMode::Exact) or J(q̄) (the paper's eq. (7)),
//! ẋ = J_θ θ̇,  g(q̄) = K(θ − q̄)  (at the fixed point, no further gravity pass),
//! Λ-design inertia  M(q̄) + B   (the motor-side controller moves link and rotor together)
//! ```
//!
//! For a rigid robot `θ ≡ q`, `q̄ = q`, `J_θ = J(q)`, the gravity `g(q)` and the inertia
//! `M(q)`, or `M(q) + diag(a)` when its drives' armature `a` is given
//! ([`ControlledRobot::RigidWithArmature`]: the plant's inertia, eq. (1) with the drives'
//! reflected rotor inertia).
//!
//! # Allocation
//! [`RobotContext::new`] allocates once; [`RobotContext::update`] and
//! [`RobotContext::inertia`] allocate nothing.

use nalgebra::Vector6;
use nalgebra::{DefaultAllocator, Dim, Isometry3, OMatrix, OVector, Rotation3, U6, UnitQuaternion};
use phorce_dynamics::algorithms::{
    ReferenceFrame, crba_from_placements, frame_jacobian, frame_jacobian_into, gravity,
    update_frame_placement,
};
use phorce_dynamics::{FixedPointOptions, FrameId, RobotData};

use crate::Fault;
use crate::faults::all_finite;
use crate::unified::{ControlledRobot, UnifiedAllocator, VelocityMode};

/// How [`RobotContext::update`] went.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ContextUpdate {
    /// Gravity passes of the static-equivalent solve (Newton's, plus the contraction's if it
    /// fell back; 0 for a rigid robot).
    pub iterations: usize,
    /// The solve failed and the previous static equivalent was kept (the documented safe
    /// path); the caller counts it as a kinematics fault.
    pub kept_previous: bool,
}

/// The robot quantities of one tick at one configuration, shared by the blocks of a controller
/// (see the [module docs](self)). Owned by the caller (inside
/// [`crate::UnifiedState`] for the unified controller); blocks read it, they do not hide it.
#[derive(Clone, Debug)]
pub struct RobotContext<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    pub(crate) data: RobotData<D>,
    pub(crate) q_bar: OVector<f64, D>,
    pub(crate) q_bar_prev: OVector<f64, D>,
    /// The `θ` at which `q_bar` was solved (the predictor's base point).
    pub(crate) q_bar_theta: OVector<f64, D>,
    /// Whether `dqbar` holds `∂q̄/∂θ` at `q_bar`.
    pub(crate) dqbar_valid: bool,
    pub(crate) jac_link: OMatrix<f64, U6, D>,
    pub(crate) dqbar: OMatrix<f64, D, D>,
    pub(crate) jacobian: OMatrix<f64, U6, D>,
    pub(crate) inertia: OMatrix<f64, D, D>,
    /// Whether `inertia` is that of this tick's configuration.
    pub(crate) inertia_valid: bool,
    /// The lower Cholesky factor `L` of `inertia` (`L Lᵀ = M`).
    pub(crate) cholesky: OMatrix<f64, D, D>,
    /// Whether `cholesky` is this tick's factor (`Some(false)`: the factorisation failed).
    pub(crate) cholesky_valid: Option<bool>,
    pub(crate) gravity: OVector<f64, D>,
    pub(crate) pose: Isometry3<f64>,
    pub(crate) twist: Vector6<f64>,
    /// Whether a previous tick left a usable static equivalent.
    pub(crate) primed: bool,
}

impl<D: Dim> RobotContext<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// A context for `robot` (allocates its buffers once).
    pub fn new(robot: &ControlledRobot<D>) -> Self {
        let model = robot.rigid();
        let n = model.dim();
        let zeros = || OVector::<f64, D>::zeros_generic(n, nalgebra::U1);
        Self {
            data: RobotData::new(model),
            q_bar: zeros(),
            q_bar_prev: zeros(),
            q_bar_theta: zeros(),
            dqbar_valid: false,
            jac_link: OMatrix::<f64, U6, D>::zeros_generic(U6, n),
            dqbar: OMatrix::<f64, D, D>::identity_generic(n, n),
            jacobian: OMatrix::<f64, U6, D>::zeros_generic(U6, n),
            inertia: OMatrix::<f64, D, D>::identity_generic(n, n),
            inertia_valid: false,
            cholesky: OMatrix::<f64, D, D>::identity_generic(n, n),
            cholesky_valid: None,
            gravity: zeros(),
            pose: Isometry3::identity(),
            twist: Vector6::zeros(),
            primed: false,
        }
    }

    /// The static equivalent `q̄(θ)` (the measured `q` for a rigid robot).
    pub fn static_equivalent(&self) -> &OVector<f64, D> {
        &self.q_bar
    }

    /// The task Jacobian `J_θ` of the regulated frame (base-aligned, linear rows first).
    pub fn jacobian(&self) -> &OMatrix<f64, U6, D> {
        &self.jacobian
    }

    /// The link Jacobian `J(q̄)`.
    pub fn link_jacobian(&self) -> &OMatrix<f64, U6, D> {
        &self.jac_link
    }

    /// `∂q̄/∂θ` at `q̄` (identity for a rigid robot).
    pub fn static_equivalent_jacobian(&self) -> &OMatrix<f64, D, D> {
        &self.dqbar
    }

    /// The gravity compensation `g(q̄(θ))` \[N·m\].
    pub fn gravity(&self) -> &OVector<f64, D> {
        &self.gravity
    }

    /// The pose `x(θ)` of the regulated frame.
    pub fn pose(&self) -> &Isometry3<f64> {
        &self.pose
    }

    /// Its twist `ẋ = J_θ θ̇` (base frame, linear part first).
    pub fn twist(&self) -> &Vector6<f64> {
        &self.twist
    }

    /// The robot data (body placements at `q̄` after [`RobotContext::update`]).
    pub fn data(&self) -> &RobotData<D> {
        &self.data
    }

    /// The inertia the motor-side controller moves, `M(q̄) + B` (flexible joints), `M(q) +
    /// diag(a)` (rigid joints with the drives' armature `a`) or `M(q)` (bare rigid links), from
    /// this tick's body placements: computed on the first call of a tick, read back after.
    ///
    /// # Allocation
    /// None.
    pub fn inertia(&mut self, robot: &ControlledRobot<D>) -> &OMatrix<f64, D, D> {
        if !self.inertia_valid {
            let model = robot.rigid();
            self.inertia
                .copy_from(crba_from_placements(model, &mut self.data));
            // For a flexible-joint robot the motor-side controller moves link and rotor
            // inertia together at low frequency: M(q̄) + B; rigid drives add their
            // armature: M(q) + diag(a).
            if let Some(added) = robot.added_inertia() {
                for (i, b) in added.iter().enumerate() {
                    self.inertia[(i, i)] += b;
                }
            }
            self.inertia_valid = true;
        }
        &self.inertia
    }

    /// The lower Cholesky factor `L` of [`RobotContext::inertia`] (`L Lᵀ = M(q̄) + B`, or the
    /// rigid robot's inertia),
    /// computed on the first call of a tick; `None` when a pivot is not positive (a
    /// non-finite or degenerate inertia).
    ///
    /// # Allocation
    /// None.
    pub fn inertia_cholesky(&mut self, robot: &ControlledRobot<D>) -> Option<&OMatrix<f64, D, D>> {
        if self.cholesky_valid.is_none() {
            self.inertia(robot);
            let n = self.inertia.nrows();
            let mut ok = true;
            // The Cholesky–Banachiewicz recurrence on the lower triangle, in place.
            for i in 0..n {
                for j in 0..=i {
                    let mut sum = self.inertia[(i, j)];
                    for k in 0..j {
                        sum -= self.cholesky[(i, k)] * self.cholesky[(j, k)];
                    }
                    if i == j {
                        if !(sum > 0.0 && sum.is_finite()) {
                            ok = false;
                            break;
                        }
                        self.cholesky[(i, i)] = sum.sqrt();
                    } else {
                        self.cholesky[(i, j)] = sum / self.cholesky[(j, j)];
                        self.cholesky[(j, i)] = 0.0;
                    }
                }
                if !ok {
                    break;
                }
            }
            self.cholesky_valid = Some(ok);
        }
        if self.cholesky_valid == Some(true) {
            Some(&self.cholesky)
        } else {
            None
        }
    }

    /// Computes `q̄(θ)`, the pose, `J_θ`, the twist `J_θ θ̇` and the gravity compensation of
    /// `position`, `velocity` for the regulated `frame`. On `Ok` the body placements in the
    /// robot data are those at `q̄` (every path ends with a kinematics pass there), which
    /// [`RobotContext::inertia`] reuses.
    ///
    /// # Errors
    /// [`Fault::NonFiniteKinematics`] when no usable kinematics result (no previous static
    /// equivalent to keep, or a non-finite pose, twist or gravity).
    ///
    /// # Allocation
    /// None.
    pub fn update(
        &mut self,
        robot: &ControlledRobot<D>,
        frame: FrameId,
        velocity_mode: VelocityMode,
        options: FixedPointOptions,
        position: &OVector<f64, D>,
        velocity: &OVector<f64, D>,
    ) -> Result<ContextUpdate, Fault> {
        let model = robot.rigid();
        let mut report = ContextUpdate::default();
        self.inertia_valid = false;
        self.cholesky_valid = None;
        // Whether the gravity compensation can be read off the converged fixed point.
        let mut from_fixed_point = false;
        // Whether the body placements are those at the new q̄.
        let mut placements_at_q_bar = false;
        match robot {
            ControlledRobot::Rigid(_) | ControlledRobot::RigidWithArmature(_) => {
                self.q_bar.copy_from(position);
            }
            ControlledRobot::Flexible(f) => {
                self.q_bar_prev.copy_from(&self.q_bar);
                if !self.primed {
                    // No previous q̄ to warm-start from: start at θ.
                    self.q_bar.copy_from(position);
                } else if self.dqbar_valid {
                    // First-order predictor q̄(θ) ≈ q̄(θ⁻) + ∂q̄/∂θ (θ − θ⁻), from the last
                    // solve (Ott 2008): Newton then needs one or two gravity passes.
                    self.gravity.copy_from(position);
                    self.gravity -= &self.q_bar_theta;
                    let n = self.q_bar.nrows();
                    for c in 0..n {
                        let dt = self.gravity[c];
                        for r in 0..n {
                            self.q_bar[r] += self.dqbar[(r, c)] * dt;
                        }
                    }
                }
                // With the previous ∂q̄/∂θ at hand, its chord step replaces the first Newton
                // step (one gravity pass without ∂g/∂q).
                let tracking = self.primed && self.dqbar_valid;
                self.dqbar_valid = false;
                let newton = if tracking {
                    f.static_equivalent_tracking(
                        &mut self.data,
                        position,
                        &mut self.q_bar,
                        &mut self.dqbar,
                        options,
                    )
                } else {
                    f.static_equivalent_newton(
                        &mut self.data,
                        position,
                        &mut self.q_bar,
                        &mut self.dqbar,
                        options,
                    )
                };
                let solved = match newton {
                    Ok(r) => {
                        self.dqbar_valid = true;
                        placements_at_q_bar = true;
                        Ok(r)
                    }
                    Err(_) => {
                        // Newton and its contraction fallback failed (possibly only for
                        // ∂q̄/∂θ): the plain contraction as before, from the previous q̄.
                        self.q_bar.copy_from(&self.q_bar_prev);
                        if !self.primed {
                            self.q_bar.copy_from(position);
                        }
                        f.static_equivalent(&mut self.data, position, &mut self.q_bar, options)
                    }
                };
                match solved {
                    Ok(r) => {
                        report.iterations = r.iterations;
                        from_fixed_point = true;
                        self.q_bar_theta.copy_from(position);
                    }
                    Err(_) if self.primed => {
                        // Keep the previous static equivalent (documented safe path).
                        self.q_bar.copy_from(&self.q_bar_prev);
                        report.kept_previous = true;
                    }
                    Err(_) => return Err(Fault::NonFiniteKinematics),
                }
            }
        }
        if placements_at_q_bar {
            // The Newton solve's last gravity pass left the body placements at q̄: only the
            // end-effector frame remains (one kinematics pass per tick shared by g, ∂g/∂q, the
            // pose, J and M).
            update_frame_placement(model, &mut self.data, frame)
                .map_err(|_| Fault::NonFiniteKinematics)?;
            frame_jacobian_into(
                model,
                &self.data,
                frame,
                ReferenceFrame::WorldAligned,
                &mut self.jac_link,
            )
            .map_err(|_| Fault::NonFiniteKinematics)?;
        } else {
            let jac = frame_jacobian(
                model,
                &mut self.data,
                &self.q_bar,
                frame,
                ReferenceFrame::WorldAligned,
            )
            .map_err(|_| Fault::NonFiniteKinematics)?;
            self.jac_link.copy_from(jac);
        }
        let x_we = *self.data.frame_placement(frame);
        match robot {
            ControlledRobot::Flexible(f) if velocity_mode == VelocityMode::Exact => {
                // J_θ = J(q̄) ∂q̄/∂θ (∂q̄/∂θ from the Newton solve at this q̄).
                if !self.dqbar_valid {
                    f.static_equivalent_jacobian_into(&mut self.data, &self.q_bar, &mut self.dqbar)
                        .map_err(|_| Fault::NonFiniteKinematics)?;
                    self.dqbar_valid = true;
                }
                // An explicit product: nalgebra's `mul_to` may allocate packing buffers for
                // dynamic sizes, and this loop is as fast for 6×7·7×7.
                let n = self.dqbar.nrows();
                for c in 0..n {
                    for r in 0..6 {
                        let mut acc = 0.0;
                        for k in 0..n {
                            acc += self.jac_link[(r, k)] * self.dqbar[(k, c)];
                        }
                        self.jacobian[(r, c)] = acc;
                    }
                }
            }
            _ => self.jacobian.copy_from(&self.jac_link),
        }
        self.twist = &self.jacobian * velocity;
        match robot {
            ControlledRobot::Flexible(f) if from_fixed_point => {
                // At the fixed point q̄ = θ − K⁻¹g(q̄) (Sec. III-A), so g(q̄) = K(θ − q̄):
                // exactly the gravity the iteration evaluated last (its step is below the
                // tolerance), without another gravity pass.
                self.gravity.copy_from(position);
                self.gravity -= &self.q_bar;
                self.gravity.component_mul_assign(f.stiffness());
            }
            _ => {
                let g = gravity(model, &mut self.data, &self.q_bar)
                    .map_err(|_| Fault::NonFiniteKinematics)?;
                self.gravity.copy_from(g);
            }
        }
        let rotation =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(x_we.rotation));
        self.pose = Isometry3::from_parts(x_we.translation.into(), rotation);
        if !(all_finite(self.twist.as_slice()) && all_finite(self.gravity.as_slice())) {
            return Err(Fault::NonFiniteKinematics);
        }
        Ok(report)
    }

    /// Marks that a tick completed on this context (the next solve may warm-start).
    pub(crate) fn prime(&mut self) {
        self.primed = true;
    }
}
