//! The continuous-time form of the unified law, with the tank state `x_t` of eq. (12): for
//! analysis, linearisation and the passivity property tests of block IV.

use nalgebra::{DefaultAllocator, Dim, Isometry3, OVector, Vector6};
use phorce_core::port::{Cartesian, Flow};
use phorce_tanks::TankCoupling;

use super::state::{Reference, UnifiedState};
use super::{ForceRoute, UnifiedAllocator, UnifiedController};
use crate::Fault;

/// The continuous-time input of the law: the state of block IV (motor side, PID integral,
/// tank) and the measured wrench with its rate.
#[derive(Clone, Copy, Debug)]
pub struct ContinuousInput<'a, D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// Motor positions `θ` (flexible) or joint positions `q` (rigid) \[rad\].
    pub position: &'a OVector<f64, D>,
    /// Their velocities [rad/s].
    pub velocity: &'a OVector<f64, D>,
    /// The wrench `F_ext` the environment exerts on the robot.
    pub wrench: Vector6<f64>,
    /// Its rate `Ḟ_ext`.
    pub wrench_rate: Vector6<f64>,
    /// The PID integral `h_i = ∫(F_d − F_ext)` (eq. (8)).
    pub integral: Vector6<f64>,
    /// The tank state `x_t` (`T = ½x_t²`, eq. (12)).
    pub tank_state: f64,
    /// The reference.
    pub reference: Reference,
}

/// The continuous-time output of the law at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuousOutput {
    /// The pose `x(θ)`.
    pub pose: Isometry3<f64>,
    /// The twist `ẋ = J_θ θ̇`.
    pub twist: Vector6<f64>,
    /// The impedance storage `S_I` \[J\].
    pub impedance_storage: f64,
    /// `ẋᵀ D_x ẋ` \[W\].
    pub damping_power: f64,
    /// The tank energy `T = ½x_t²` \[J\].
    pub tank_energy: f64,
    /// `ẋ_t` (eq. (12)); zero without a tank.
    pub tank_rate: f64,
    /// `α`, `β`, `γ` of eqs. (15), (13), (16).
    pub gates: (f64, f64, f64),
    /// `ρ_t`, `ρ_r`.
    pub rho: (f64, f64),
    /// A kinematics fault (the torque is then zero).
    pub fault: Option<Fault>,
}

impl<D: Dim> UnifiedController<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// The continuous-time law at one state: writes `τ_m` into `tau` and returns the tank's
    /// rate `ẋ_t` and the storages (see the [module docs](super) for the equations). The PID
    /// terms come from the given integral and wrench rate (eq. (8)) rather than from the
    /// sampled PID's filter, and the tank is the continuous one of eqs. (12)-(16), coupled
    /// through the gyrator of eq. (18) in Cartesian space with `ω_ρ = ρ ⊙ ω` (eq. (23)).
    ///
    /// `s` is used as workspace only (its PID and sampled tank are not touched).
    ///
    /// # Panics
    /// When the sizes differ from the robot's (`Dyn` only).
    pub fn evaluate_continuous(
        &self,
        s: &mut UnifiedState<D>,
        input: &ContinuousInput<'_, D>,
        tau: &mut OVector<f64, D>,
    ) -> ContinuousOutput {
        let r = &input.reference;
        let x_t = input.tank_state;
        let mut out = ContinuousOutput {
            pose: Isometry3::identity(),
            twist: Vector6::zeros(),
            impedance_storage: 0.0,
            damping_power: 0.0,
            tank_energy: 0.5 * x_t * x_t,
            tank_rate: 0.0,
            gates: (1.0, 1.0, 0.0),
            rho: (1.0, 1.0),
            fault: None,
        };
        if let Err(f) = self.update_context(s, input.position, input.velocity) {
            tau.fill(0.0);
            out.fault = Some(f);
            return out;
        }
        self.design_damping(s);
        let (pose, twist) = (s.context.pose, s.context.twist);
        out.pose = pose;
        out.twist = twist;
        let (elastic, _) = self.impedance.elastic_checked(&pose, &r.setpoint);
        // The damper's wrench and the power it offers the tank as dissipated.
        let damper = self.damper.apply(&s.d_x, &twist);
        out.damping_power = damper.dissipated;
        let mut w = damper.wrench;
        if self.wiring.stiffness {
            w += elastic;
            out.impedance_storage = self.impedance.storage(&pose, &r.setpoint);
        }
        if let Some(route) = self.wiring.force {
            let g = &self.params.force;
            let p = g.proportional.component_mul(&(r.wrench - input.wrench));
            let d = g
                .derivative
                .component_mul(&(r.wrench_rate - input.wrench_rate));
            let i = g.integral.component_mul(&input.integral);
            if let Some(shaping) = &self.shaping {
                let sh = shaping.shaping(&pose, &r.setpoint, &r.wrench);
                out.rho = (sh.translational, sh.rotational);
            }
            let (rt, rr) = out.rho;
            let rho = Vector6::new(rt, rt, rt, rr, rr, rr);
            match route {
                ForceRoute::ThroughTank => {
                    let tank = phorce_tanks::ContinuousTank::new(self.tank_config);
                    let energy = out.tank_energy;
                    let alpha = if x_t > 0.0 && x_t.is_finite() {
                        tank.alpha(energy)
                    } else {
                        0.0
                    };
                    let beta = tank.beta(energy);
                    let gamma = self.switch.gamma(twist.dot(&d));
                    out.gates = (alpha, beta, gamma);
                    // ω_ρ (eqs. (14), (23)), then the gyrator of eq. (18).
                    let omega = if alpha > 0.0 {
                        -(p + d * (1.0 - gamma) + i).component_mul(&rho) / x_t
                    } else {
                        Vector6::zeros()
                    };
                    let (u_fi, u_t) = cartesian_gyrator(&omega, &twist, x_t);
                    w += u_fi - d * gamma;
                    // Eq. (12): ẋ_t = β/x_t (ẋᵀD_xẋ + γ ẋᵀK_d(Ḟ_d − Ḟ_ext)) + u_t.
                    let offered = out.damping_power + gamma * twist.dot(&d);
                    out.tank_rate = if x_t > 0.0 {
                        beta * offered / x_t + u_t
                    } else {
                        0.0
                    };
                }
                ForceRoute::Direct => w -= (p + d + i).component_mul(&rho),
            }
        }
        self.transformer.torque_into(&s.context, &w, tau);
        *tau += &s.context.gravity;
        out
    }
}

/// Eq. (18) through core's gyrator: `(u_fi, u_t) = (ω x_t, −ωᵀẋ)`. (Outside the generic impl
/// so that the Cartesian dimension is not confused with the joint dimension `D`.)
fn cartesian_gyrator(omega: &Vector6<f64>, twist: &Vector6<f64>, x_t: f64) -> (Vector6<f64>, f64) {
    let coupling = TankCoupling::<Cartesian>::new();
    let (u_fi, u_t) = coupling.efforts(omega, &Flow::new(*twist), x_t);
    (*u_fi.as_vector(), u_t.value())
}
