//! One sampled tick of the unified controller (zero-order hold at the controller period).

use nalgebra::{DefaultAllocator, Dim, Isometry3, OVector, Rotation3, UnitQuaternion, Vector6};
use phorce_dynamics::algorithms::{
    ReferenceFrame, crba_from_placements, frame_jacobian, frame_jacobian_into, gravity,
    update_frame_placement,
};
use phorce_tanks::{SampledInput, TankCoupling, TankStatus};

use super::state::{Measurement, Reference, TickReport, UnifiedState};
use super::{ControlledRobot, Damping, UnifiedAllocator, UnifiedController, VelocityMode};
use crate::faults::all_finite;
use crate::{DampingStatus, Fault, jacobian_transpose_into};

/// The kinematic quantities of one evaluation.
pub(crate) struct Kinematics {
    pub pose: Isometry3<f64>,
    pub twist: Vector6<f64>,
    pub iterations: usize,
}

impl<D: Dim> UnifiedController<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// Computes `q̄(θ)`, the pose, `J_θ` (into `s.jacobian`), the twist `J_θ θ̇` and the
    /// gravity compensation (into `s.tau_work`). On `Ok`, the body placements in `s.data` are
    /// those at `q̄` (every path ends with a kinematics pass there), which
    /// [`Self::design_damping`] reuses.
    pub(crate) fn kinematics(
        &self,
        s: &mut UnifiedState<D>,
        position: &OVector<f64, D>,
        velocity: &OVector<f64, D>,
    ) -> Result<Kinematics, Fault> {
        let model = self.robot.rigid();
        let mut iterations = 0;
        // Whether the gravity compensation can be read off the converged fixed point.
        let mut from_fixed_point = false;
        // Whether the body placements in `s.data` are those at the new q̄.
        let mut placements_at_q_bar = false;
        match &self.robot {
            ControlledRobot::Rigid(_) => s.q_bar.copy_from(position),
            ControlledRobot::Flexible(f) => {
                s.q_bar_prev.copy_from(&s.q_bar);
                if !s.primed {
                    // No previous q̄ to warm-start from: start at θ.
                    s.q_bar.copy_from(position);
                } else if s.dqbar_valid {
                    // First-order predictor q̄(θ) ≈ q̄(θ⁻) + ∂q̄/∂θ (θ − θ⁻), from the last
                    // solve (Ott 2008): Newton then needs one or two gravity passes.
                    s.tau_work.copy_from(position);
                    s.tau_work -= &s.q_bar_theta;
                    let n = s.q_bar.nrows();
                    for c in 0..n {
                        let dt = s.tau_work[c];
                        for r in 0..n {
                            s.q_bar[r] += s.dqbar[(r, c)] * dt;
                        }
                    }
                }
                // With the previous ∂q̄/∂θ at hand, its chord step replaces the first Newton
                // step (one gravity pass without ∂g/∂q).
                let tracking = s.primed && s.dqbar_valid;
                s.dqbar_valid = false;
                let options = self.params.static_equivalent;
                let newton = if tracking {
                    f.static_equivalent_tracking(
                        &mut s.data,
                        position,
                        &mut s.q_bar,
                        &mut s.dqbar,
                        options,
                    )
                } else {
                    f.static_equivalent_newton(
                        &mut s.data,
                        position,
                        &mut s.q_bar,
                        &mut s.dqbar,
                        options,
                    )
                };
                let solved = match newton {
                    Ok(r) => {
                        s.dqbar_valid = true;
                        placements_at_q_bar = true;
                        Ok(r)
                    }
                    Err(_) => {
                        // Newton and its contraction fallback failed (possibly only for
                        // ∂q̄/∂θ): the plain contraction as before, from the previous q̄.
                        s.q_bar.copy_from(&s.q_bar_prev);
                        if !s.primed {
                            s.q_bar.copy_from(position);
                        }
                        f.static_equivalent(&mut s.data, position, &mut s.q_bar, options)
                    }
                };
                match solved {
                    Ok(r) => {
                        iterations = r.iterations;
                        from_fixed_point = true;
                        s.q_bar_theta.copy_from(position);
                    }
                    Err(_) if s.primed => {
                        // Keep the previous static equivalent (documented safe path).
                        s.q_bar.copy_from(&s.q_bar_prev);
                        s.faults.record(Fault::NonFiniteKinematics);
                    }
                    Err(_) => return Err(Fault::NonFiniteKinematics),
                }
            }
        }
        if placements_at_q_bar {
            // The Newton solve's last gravity pass left the body placements at q̄: only the
            // end-effector frame remains (one kinematics pass per tick shared by g, ∂g/∂q, the
            // pose, J and M).
            update_frame_placement(model, &mut s.data, self.frame)
                .map_err(|_| Fault::NonFiniteKinematics)?;
            frame_jacobian_into(
                model,
                &s.data,
                self.frame,
                ReferenceFrame::WorldAligned,
                &mut s.jac_link,
            )
            .map_err(|_| Fault::NonFiniteKinematics)?;
        } else {
            let jac = frame_jacobian(
                model,
                &mut s.data,
                &s.q_bar,
                self.frame,
                ReferenceFrame::WorldAligned,
            )
            .map_err(|_| Fault::NonFiniteKinematics)?;
            s.jac_link.copy_from(jac);
        }
        let x_we = *s.data.frame_placement(self.frame);
        match &self.robot {
            ControlledRobot::Flexible(f) if self.params.velocity == VelocityMode::Exact => {
                // J_θ = J(q̄) ∂q̄/∂θ (∂q̄/∂θ from the Newton solve at this q̄).
                if !s.dqbar_valid {
                    f.static_equivalent_jacobian_into(&mut s.data, &s.q_bar, &mut s.dqbar)
                        .map_err(|_| Fault::NonFiniteKinematics)?;
                    s.dqbar_valid = true;
                }
                // An explicit product: nalgebra's `mul_to` may allocate packing buffers for
                // dynamic sizes, and this loop is as fast for 6×7·7×7.
                let n = s.dqbar.nrows();
                for c in 0..n {
                    for r in 0..6 {
                        let mut acc = 0.0;
                        for k in 0..n {
                            acc += s.jac_link[(r, k)] * s.dqbar[(k, c)];
                        }
                        s.jacobian[(r, c)] = acc;
                    }
                }
            }
            _ => s.jacobian.copy_from(&s.jac_link),
        }
        let twist = &s.jacobian * velocity;
        match &self.robot {
            ControlledRobot::Flexible(f) if from_fixed_point => {
                // At the fixed point q̄ = θ − K⁻¹g(q̄) (Sec. III-A), so g(q̄) = K(θ − q̄):
                // exactly the gravity the iteration evaluated last (its step is below the
                // tolerance), without another gravity pass.
                s.tau_work.copy_from(position);
                s.tau_work -= &s.q_bar;
                s.tau_work.component_mul_assign(f.stiffness());
            }
            _ => {
                let g = gravity(model, &mut s.data, &s.q_bar)
                    .map_err(|_| Fault::NonFiniteKinematics)?;
                s.tau_work.copy_from(g);
            }
        }
        let rotation =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(x_we.rotation));
        let pose = Isometry3::from_parts(x_we.translation.into(), rotation);
        if !(all_finite(twist.as_slice()) && all_finite(s.tau_work.as_slice())) {
            return Err(Fault::NonFiniteKinematics);
        }
        Ok(Kinematics {
            pose,
            twist,
            iterations,
        })
    }

    /// Designs `D_x` for this tick into `s.d_x`, after [`Self::kinematics`] (whose body
    /// placements at `q̄` the mass matrix reuses).
    pub(crate) fn design_damping(&self, s: &mut UnifiedState<D>) -> DampingStatus {
        match &self.damping {
            Damping::Constant(c) => {
                s.d_x = *c.matrix();
                DampingStatus::Exact
            }
            Damping::Critical(c) => {
                let model = self.robot.rigid();
                s.mass.copy_from(crba_from_placements(model, &mut s.data));
                // For a flexible-joint robot the motor-side controller moves link and rotor
                // inertia together at low frequency: design for M(q̄) + B.
                if let ControlledRobot::Flexible(f) = &self.robot {
                    for (i, b) in f.motor_inertia().iter().enumerate() {
                        s.mass[(i, i)] += b;
                    }
                }
                let k = self.impedance.stiffness();
                c.design_into(&k, &s.jacobian, &s.mass, &mut s.damping_scratch, &mut s.d_x)
            }
        }
    }

    /// One controller tick: reads the measurement and the reference, writes the motor torque
    /// `τ_m` into `tau` (held by the caller for one period), and returns the tick's report.
    ///
    /// # Panics
    /// When the sizes of the measurement or `tau` differ from the robot's (a programmer
    /// error, possible only for `Dyn`).
    ///
    /// # Allocation
    /// None.
    pub fn tick(
        &self,
        s: &mut UnifiedState<D>,
        m: &Measurement<'_, D>,
        r: &Reference,
        tau: &mut OVector<f64, D>,
    ) -> TickReport {
        let n = self.robot.rigid().nv();
        assert!(
            m.position.len() == n && m.velocity.len() == n && tau.len() == n,
            "wrong size for the measurement or the torque: expected nv = {n}, got position {}, velocity {}, tau {}",
            m.position.len(),
            m.velocity.len(),
            tau.len()
        );
        s.ticks += 1;
        let state_ok = all_finite(m.position.as_slice()) && all_finite(m.velocity.as_slice());
        let kin = if state_ok {
            self.kinematics(s, m.position, m.velocity)
        } else {
            Err(Fault::NonFiniteState)
        };
        let kin = match kin {
            Ok(k) => k,
            Err(fault) => return self.hold_safe(s, fault, tau),
        };

        // Book the interval that just ended (the tank needs Δθ and the held dissipation).
        if s.primed && !s.skip_booking {
            s.displacement.copy_from(m.position);
            s.displacement -= &s.prev_position;
        } else {
            s.displacement.fill(0.0);
        }
        let dissipated = -s.held_dissipative.dot(&s.displacement);
        s.skip_booking = false;

        let damping = self.design_damping(s);
        let iw = self
            .impedance
            .wrench(&kin.pose, &r.setpoint, &kin.twist, &s.d_x);
        let elastic = if self.params.variant.has_stiffness() {
            iw.elastic
        } else {
            Vector6::zeros()
        };
        // Faults of the impedance and shaping laws are counted here; the PID counts its own.
        let mut own_fault = iw.fault;
        let mut fault = iw.fault;

        // The force part (eq. (8)), shaped (eq. (23)) and split by γ (eqs. (14), (16)).
        let mut gamma = 0.0;
        let mut rho = (1.0, 1.0);
        let mut dissipative = self.damping_wrench(iw.damping);
        let mut routed = Vector6::zeros();
        if self.params.variant.has_force() {
            let terms = self
                .pid
                .update(&mut s.pid, m.wrench, &r.wrench, &r.wrench_rate);
            fault = fault.or(terms.fault);
            if let Some(shaping) = &self.shaping {
                let sh = shaping.shaping(&kin.pose, &r.setpoint, &r.wrench);
                fault = fault.or(sh.fault);
                own_fault = own_fault.or(sh.fault);
                rho = (sh.translational, sh.rotational);
            }
            let rho_v = Vector6::new(rho.0, rho.0, rho.0, rho.1, rho.1, rho.1);
            if self.params.variant.has_tank() {
                // Fig. 4 caption: a detached tank (Detach::PaperFig4) has γ = 0 as well.
                let detached = s.tank.as_ref().is_some_and(|t| t.detached());
                gamma = if detached {
                    0.0
                } else {
                    self.gamma_of(terms.derivative_power(&kin.twist))
                };
                dissipative -= terms.derivative * gamma;
                routed = -(terms.proportional + terms.derivative * (1.0 - gamma) + terms.integral)
                    .component_mul(&rho_v);
            } else {
                routed = -terms.sum().component_mul(&rho_v);
            }
        }

        // Joint torques: request of the force part, held dissipative part, impedance + gravity.
        jacobian_transpose_into(&s.jacobian, &routed, &mut s.tau_request);
        let mut report = TickReport {
            pose: kin.pose,
            twist: kin.twist,
            force_error: m.wrench - r.wrench,
            impedance_storage: self.impedance.storage(&kin.pose, &r.setpoint),
            rho,
            gamma,
            damping,
            static_equivalent_iterations: kin.iterations,
            fault,
            ..TickReport::default()
        };
        if let (Some(tank), Some(ts)) = (&self.tank, s.tank.as_mut()) {
            let tr = tank.tick_with_flow(
                ts,
                &SampledInput {
                    displacement: &s.displacement,
                    dissipated,
                    request: &s.tau_request,
                },
                m.velocity,
            );
            // The force part receives its effort only through the gyrator of eq. (18):
            // u_fi = ω_k x_t,k with the tank's modulus ω_k.
            let coupling = TankCoupling::<phorce_core::port::Joint<D>>::new();
            coupling.sampled_modulus_into(ts, &mut s.omega);
            s.flow.as_vector_mut().copy_from(m.velocity);
            coupling.efforts_into(&s.omega, &s.flow, ts.x_t(), &mut s.u_fi, &mut s.u_t);
            s.tau_request.copy_from(s.u_fi.as_vector());
            report.tank_energy = tr.energy;
            report.tank_status = Some(tr.status);
            report.tank_scale = tr.scale;
            report.alpha = if matches!(tr.status, TankStatus::Depleted | TankStatus::Detached) {
                0.0
            } else {
                1.0
            };
            report.beta = if tr.full { 0.0 } else { 1.0 };
        }

        // τ_m = g(q̄) + J_θᵀ F_K + J_θᵀ(−D_x ẋ − γ K_d(Ḟ_d − Ḟ_ext)) + τ_f.
        jacobian_transpose_into(&s.jacobian, &dissipative, &mut s.held_dissipative);
        jacobian_transpose_into(&s.jacobian, &elastic, tau);
        *tau += &s.tau_work;
        *tau += &s.held_dissipative;
        s.last_safe.copy_from(tau);
        *tau += &s.tau_request;
        if !all_finite(tau.as_slice()) {
            // Drop the force part; if even the impedance part is not finite, hold the last
            // safe output.
            report.fault = Some(Fault::NonFiniteOutput);
            s.faults.record(Fault::NonFiniteOutput);
            if all_finite(s.last_safe.as_slice()) {
                tau.copy_from(&s.last_safe);
            } else {
                tau.fill(0.0);
                s.last_safe.fill(0.0);
                s.held_dissipative.fill(0.0);
            }
        } else if let Some(f) = own_fault {
            s.faults.record(f);
        }
        s.prev_position.copy_from(m.position);
        s.primed = true;
        s.report = report;
        report
    }

    /// The safe path for a tick without usable kinematics: hold the last impedance-only
    /// torque, release nothing from the tank, book no credit.
    fn hold_safe(
        &self,
        s: &mut UnifiedState<D>,
        fault: Fault,
        tau: &mut OVector<f64, D>,
    ) -> TickReport {
        s.faults.record(fault);
        if let (Some(tank), Some(ts)) = (&self.tank, s.tank.as_mut()) {
            // A non-finite displacement takes the tank's own safe path: it charges the
            // reservation, credits nothing and releases nothing for the next interval.
            s.displacement.fill(f64::NAN);
            s.tau_request.fill(0.0);
            tank.tick(
                ts,
                &SampledInput {
                    displacement: &s.displacement,
                    dissipated: 0.0,
                    request: &s.tau_request,
                },
            );
        }
        if s.primed {
            tau.copy_from(&s.last_safe);
        } else {
            tau.fill(0.0);
        }
        s.skip_booking = true;
        s.held_dissipative.fill(0.0);
        let report = TickReport {
            fault: Some(fault),
            tank_energy: s.tank.as_ref().map_or(f64::NAN, |t| t.energy()),
            tank_status: s.tank.as_ref().map(|t| t.last_report().status),
            tank_scale: 0.0,
            alpha: 0.0,
            ..s.report
        };
        s.report = report;
        report
    }
}
