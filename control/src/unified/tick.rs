//! One sampled tick of the unified controller (zero-order hold at the controller period): the
//! blocks of [`crate::blocks`] evaluated in the order of their wiring on the shared
//! [`RobotContext`](crate::RobotContext) of the tick.

use nalgebra::{DefaultAllocator, Dim, OVector, Vector6};
use phorce_core::port::Joint;
use phorce_tanks::{SampledInput, TankCoupling, TankStatus};

use super::state::{Measurement, Reference, TickReport, UnifiedState};
use super::{ForceRoute, UnifiedAllocator, UnifiedController};
use crate::blocks::TankBlock;
use crate::context::ContextUpdate;
use crate::faults::all_finite;
use crate::{DampingStatus, Fault};

impl<D: Dim> UnifiedController<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// Updates the shared robot context for `position`, `velocity` (see
    /// [`RobotContext::update`](crate::RobotContext::update)).
    pub(crate) fn update_context(
        &self,
        s: &mut UnifiedState<D>,
        position: &OVector<f64, D>,
        velocity: &OVector<f64, D>,
    ) -> Result<ContextUpdate, Fault> {
        s.context.update(
            &self.robot,
            self.frame,
            self.params.velocity,
            self.params.static_equivalent,
            position,
            velocity,
        )
    }

    /// Designs `D_x` for this tick into `s.d_x` (the damping design block on the context).
    pub(crate) fn design_damping(&self, s: &mut UnifiedState<D>) -> DampingStatus {
        let k = self.impedance.stiffness();
        self.design.design_into(
            &self.robot,
            &mut s.context,
            &k,
            &mut s.damping_scratch,
            &mut s.d_x,
        )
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
        let update = if state_ok {
            self.update_context(s, m.position, m.velocity)
        } else {
            Err(Fault::NonFiniteState)
        };
        let update = match update {
            Ok(u) => u,
            Err(fault) => return self.hold_safe(s, fault, tau),
        };
        if update.kept_previous {
            s.faults.record(Fault::NonFiniteKinematics);
        }
        let pose = s.context.pose;
        let twist = s.context.twist;

        // Book the interval that just ended (the tank needs Δθ and the held dissipation).
        if s.primed && !s.skip_booking {
            s.displacement.copy_from(m.position);
            s.displacement -= &s.prev_position;
        } else {
            s.displacement.fill(0.0);
        }
        let dissipated = -s.held_dissipative.dot(&s.displacement);
        // The derivative's share of the force part's work over that interval (exact: the held
        // force torque is linear in the PID's terms); zero displacement when nothing is booked.
        s.derivative_work
            .add(s.held_derivative.dot(&s.displacement));
        // What the held spring created over that interval beyond its port work, paid by the
        // tank (phorce_tanks::SampledTank, "What sampling creates"): the storage it lost at
        // the held set-point less the work of its held torque τ_el,k = J_θᵀF_K,
        // e_k = S_I(x_{k+1}, s_k) − S_I(x_k, s_k) + τ_el,kᵀΔθ_k (½Δx̃ᵀK_xΔx̃ to second order).
        // Unknown after a safe path (the held torque was not the law's): 0.
        let sampling = if s.primed && !s.skip_booking && self.wiring.stiffness && s.tank.is_some() {
            self.impedance.storage(&pose, &s.held_setpoint) - s.report.impedance_storage
                + s.held_elastic.dot(&s.displacement)
        } else {
            0.0
        };
        s.skip_booking = false;

        // The damping design, the spring (eq. (5)) and the damper.
        let damping = self.design_damping(s);
        let (mut elastic, elastic_fault) = self.impedance.elastic_checked(&pose, &r.setpoint);
        if !self.wiring.stiffness {
            elastic = Vector6::zeros();
        }
        let damper = self.damper.apply(&s.d_x, &twist);
        // Faults of the impedance and shaping laws are counted here; the PID counts its own.
        let mut own_fault = elastic_fault.or(damper.fault);
        let mut fault = own_fault;

        // The force part (eq. (8)), shaped (eq. (23)) and, through the tank, split by γ
        // (eqs. (14), (16)).
        let mut gamma = 0.0;
        let mut rho = (1.0, 1.0);
        let mut dissipative = damper.wrench;
        let mut routed = Vector6::zeros();
        let mut derivative_wrench = Vector6::zeros();
        if let Some(route) = self.wiring.force {
            let terms = self
                .pid
                .update(&mut s.pid, m.wrench, &r.wrench, &r.wrench_rate);
            fault = fault.or(terms.fault);
            if let Some(shaping) = &self.shaping {
                let sh = shaping.shaping(&pose, &r.setpoint, &r.wrench);
                fault = fault.or(sh.fault);
                own_fault = own_fault.or(sh.fault);
                rho = (sh.translational, sh.rotational);
            }
            let rho_v = Vector6::new(rho.0, rho.0, rho.0, rho.1, rho.1, rho.1);
            routed = match route {
                ForceRoute::ThroughTank => {
                    // Fig. 4 caption: a detached tank (Detach::PaperFig4) has γ = 0 as well.
                    // Otherwise the switch's sampled γ_k, by default 0: under zero-order hold
                    // eq. (16)'s sign at t_k does not bound the held term's work over the
                    // interval, so the derivative goes through the tank, whose reservation
                    // covers it (DerivativeSwitch::sampled_gamma).
                    let detached = s.tank.as_ref().is_some_and(|t| t.detached());
                    gamma = if detached {
                        0.0
                    } else {
                        self.switch.sampled_gamma(terms.derivative_power(&twist))
                    };
                    dissipative -= terms.derivative * gamma;
                    derivative_wrench = -(terms.derivative * (1.0 - gamma)).component_mul(&rho_v);
                    -(terms.proportional + terms.derivative * (1.0 - gamma) + terms.integral)
                        .component_mul(&rho_v)
                }
                ForceRoute::Direct => {
                    derivative_wrench = -terms.derivative.component_mul(&rho_v);
                    -terms.sum().component_mul(&rho_v)
                }
            };
        }

        // The force part's request in joint space, through the transformer J_θᵀ.
        self.transformer
            .torque_into(&s.context, &routed, &mut s.tau_request);
        // The null-space posture block joins the force part's port: through the tank when the
        // wiring has one (the tank pays for its work), else straight to the robot.
        let mut null_space_storage = 0.0;
        if let (Some(ns), Some(posture)) = (&self.null_space, s.posture.as_mut()) {
            if !s.primed {
                posture.copy_from(m.position);
            }
            let f = ns.torque_into(
                &self.robot,
                &mut s.context,
                &mut s.null_space,
                posture,
                m.position,
                m.velocity,
                &mut s.tau_null,
            );
            own_fault = own_fault.or(f);
            fault = fault.or(f);
            s.tau_request += &s.tau_null;
            null_space_storage = ns.storage(posture, m.position);
        }
        let mut report = TickReport {
            pose,
            twist,
            force_error: m.wrench - r.wrench,
            impedance_storage: self.impedance.storage(&pose, &r.setpoint),
            rho,
            gamma,
            damping,
            static_equivalent_iterations: update.iterations,
            fault,
            null_space_storage,
            ..TickReport::default()
        };
        if let (Some(tank), Some(ts)) = (&self.tank, s.tank.as_mut()) {
            // The tank books the interval that just ended and grants the share s_k of the
            // request it can pay for.
            let tr = tank.tick(
                ts,
                &SampledInput {
                    displacement: &s.displacement,
                    dissipated,
                    sampling,
                    request: &s.tau_request,
                },
                Some(m.velocity),
            );
            // The force part receives its effort only through the gyrator of eq. (18), whose
            // modulus carries the granted power: ω_k = s_k w_req / x_t,k, u_fi = ω_k x_t,k.
            let coupling = TankCoupling::<Joint<D>>::new();
            let x_t = ts.x_t();
            coupling.granted_modulus_into(&s.tau_request, tr.scale, x_t, &mut s.omega);
            s.flow.as_vector_mut().copy_from(m.velocity);
            coupling.efforts_into(&s.omega, &s.flow, x_t, &mut s.u_fi, &mut s.u_t);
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

        // The derivative's share of what the force part holds: the same transformer, scaled
        // by the tank's grant s_k (1 without a tank).
        if self.wiring.force.is_some() {
            self.transformer
                .torque_into(&s.context, &derivative_wrench, &mut s.held_derivative);
            s.held_derivative *= report.tank_scale;
        }

        // τ_m = g(q̄) + J_θᵀ F_K + J_θᵀ(−D_x ẋ − γ K_d(Ḟ_d − Ḟ_ext)) + τ_f.
        self.transformer
            .torque_into(&s.context, &dissipative, &mut s.held_dissipative);
        self.transformer.torque_into(&s.context, &elastic, tau);
        s.held_elastic.copy_from(tau);
        *tau += &s.context.gravity;
        *tau += &s.held_dissipative;
        s.last_safe.copy_from(tau);
        *tau += &s.tau_request;
        if !all_finite(tau.as_slice()) {
            // Drop the force part; if even the impedance part is not finite, hold the last
            // safe output.
            report.fault = Some(Fault::NonFiniteOutput);
            s.faults.record(Fault::NonFiniteOutput);
            s.held_derivative.fill(0.0);
            if all_finite(s.last_safe.as_slice()) {
                tau.copy_from(&s.last_safe);
            } else {
                tau.fill(0.0);
                s.last_safe.fill(0.0);
                s.held_dissipative.fill(0.0);
                s.held_elastic.fill(0.0);
            }
        } else if let Some(f) = own_fault {
            s.faults.record(f);
        }
        s.prev_position.copy_from(m.position);
        s.held_setpoint = r.setpoint;
        s.primed = true;
        s.context.prime();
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
                    sampling: 0.0,
                    request: &s.tau_request,
                },
                None,
            );
        }
        if s.primed {
            tau.copy_from(&s.last_safe);
        } else {
            tau.fill(0.0);
        }
        s.skip_booking = true;
        s.held_dissipative.fill(0.0);
        s.held_derivative.fill(0.0);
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
