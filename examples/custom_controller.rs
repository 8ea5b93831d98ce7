//! # Your own controller in a scenario: a variable stiffness guarded by a tank
//!
//! Run with `cargo run --example custom_controller` (CI runs it: a few seconds in the dev
//! profile, which builds the phorce crates optimised; 5.6 s measured on a loaded 2-core
//! machine).
//!
//! phorce's scenario runner does not care which controller it closes the loop with: it
//! asks a [`SampledController`] for a motor torque once per controller period, holds it
//! (zero-order hold) while it integrates the plant of the scenario file, and keeps the
//! energy books from what the controller declares about its torque. The built-in unified
//! controller of the paper goes through the same trait. Here we compose a different one
//! from phorce's blocks and run it on the polishing scenario (`scenarios/polishing.toml`,
//! Fig. 9 of Schindlbeck & Haddadin, ICRA 2015):
//!
//! - the **robot context** ([`RobotContext`]): once per tick, the static equivalent
//!   `q̄(θ)` of the flexible joints, the pose `x`, the Jacobian `J_θ`, the twist `ẋ = J_θθ̇`
//!   and the gravity compensation `g(q̄) = K(θ − q̄)` (Sec. III-A);
//! - a **variable-stiffness spring** ([`VariableStiffness`], Ferraguti, Secchi & Fantuzzi,
//!   ICRA 2013): a Cartesian spring whose stiffness `K(t)` we soften along the table normal as
//!   the measured contact force grows ("softer near contact"), and stiffen again when it
//!   falls. A stiffness change at a held pose error changes the spring's energy by
//!   `ΔS_I = ½p̃ᵀΔK_t p̃ + 2εᵀΔK_r ε`: an increase injects energy — a variable stiffness is not
//!   passive by itself;
//! - a **critical damper** ([`DampingDesign`]) designed each tick for the stiffness in force;
//! - an **energy tank** (a [`TankReserve`] over the limits of the scenario's `[tank]`): the
//!   damper's dissipation fills it; every stiffness increase is paid from it (and refused,
//!   `K` staying, when the tank cannot pay); a decrease returns its energy to it; and it pays
//!   what the zero-order hold of the spring creates between samples,
//!   `e_k = S_I(x_{k+1}, s_{k+1}) − S_I(x_k, s_{k+1}) + τ_el,kᵀΔθ_k` with the stiffness `K_k`
//!   held over the interval (at the set-point `s_{k+1}`, where the runner takes the set-point
//!   work `W_s`, so that the books close to round-off; the runner's informational "sampling
//!   creates" figure takes it at `s_k`, as the built-in tank does, and differs from what this
//!   tank pays by `Σ Δx_kᵀ K Δs_k`, second order in the period, largest while the set-point
//!   moves).
//!
//! The port-based reading: the spring, the damper and the tank exchange energy only through
//! power ports (the spring's and damper's wrench at the twist `ẋ`, the Jacobian transformer
//! `J_θᵀ` to the motors, the tank's store), so the whole controller is passive at its motor
//! port exactly when its books say `Δ(S_I + T) + W_c − W_s ≤ 0`: what it holds grew by no
//! more than the work done on it at its motor port (`−W_c`) and by the moving set-point
//! (`W_s`). The runner keeps those books and the example prints them with the trajectory
//! lines of `phorce audit`, then its verdict; it exits non-zero when not passive.
//!
//! The controller has no force part: it does not regulate the 10 N of the scenario's force
//! phases (3, 4a), it complies with the table. What the run cuts: nothing of the scenario
//! (its four phases, 10.5 s, the plant at 50 µs RK4, the controller at 1 kHz).

mod common;
use common::narrate;

use std::path::Path;

use nalgebra::{Const, Isometry3, Matrix6, SVector, Vector6};
use phorce::audit;
use phorce::control::blocks::{
    DampingDesign, StiffnessUpdate, TankEnergy, TankReserve, VariableStiffness,
    VariableStiffnessParams, VariableStiffnessState,
};
use phorce::control::{
    CartesianImpedance, ControlledRobot, CriticalDamping, DampingParams, DampingScratch, Fault,
    Measurement, Reference, RobotContext, TickReport, VelocityMode, jacobian_transpose_into,
};
use phorce::dynamics::{FixedPointOptions, FrameId};
use phorce::report;
use phorce::runner::{ControllerSetup, RunError, RunSpec, SampledController, run_with};
use phorce::scenario::ScenarioFile;
use phorce::tanks::{ContinuousTankState, Ledger, TankConfig, state_of_energy};

type N7 = Const<7>;
type V7 = SVector<f64, 7>;

/// The composition: which blocks, with which parameters. Immutable; its state is
/// [`VsState`].
struct TankGuardedVariableStiffness {
    robot: ControlledRobot<N7>,
    frame: FrameId,
    velocity: VelocityMode,
    static_equivalent: FixedPointOptions,
    spring: VariableStiffness,
    damping: DampingDesign,
    tank: TankConfig,
    /// The stiffness away from contact (the scenario's `K_x`).
    stiff: Vector6<f64>,
    /// The stiffness at and above `soft_at` of measured normal force.
    soft: Vector6<f64>,
    /// The normal force \[N\] at which the spring is fully softened.
    soft_at: f64,
}

/// The controller's memory between ticks and its workspaces (allocated once).
struct VsState {
    context: RobotContext<N7>,
    scratch: DampingScratch<N7>,
    spring: VariableStiffnessState,
    /// The spring law of the interval that ended at the last tick (before its change).
    previous: CartesianImpedance,
    d_x: Matrix6<f64>,
    tank: ContinuousTankState,
    ledger: Ledger,
    gravity: V7,
    elastic: V7,
    dissipative: V7,
    force: V7,
    /// `θ_k`, `x_k` of the last good tick (the base of the interval being booked).
    theta: V7,
    pose: Isometry3<f64>,
    primed: bool,
    faults: u64,
    last_update: StiffnessUpdate,
}

impl TankGuardedVariableStiffness {
    /// Composes the controller from what the scenario gives (`setup`): its robot and frame,
    /// its stiffness as the stiff end, a fifth of it along z as the soft end, its damping
    /// ratio, and its tank's limits and initial energy.
    fn new(setup: &ControllerSetup<'_, N7>) -> Result<Self, RunError> {
        let p = setup.params;
        let k_t = p.impedance.translational_stiffness.diagonal();
        let k_r = p.impedance.rotational_stiffness.diagonal();
        let stiff = Vector6::new(k_t[0], k_t[1], k_t[2], k_r[0], k_r[1], k_r[2]);
        let mut soft = stiff;
        soft[2] *= 0.2;
        let bad = |e: &dyn std::fmt::Display| RunError::Controller(e.to_string());
        let spring = VariableStiffness::try_new(VariableStiffnessParams {
            min: soft,
            max: stiff,
        })
        .map_err(|e| bad(&e))?;
        let damping = match p.damping {
            DampingParams::Critical(c) => {
                DampingDesign::Critical(CriticalDamping::try_new(c).map_err(|e| bad(&e))?)
            }
            DampingParams::Constant(_) => {
                return Err(RunError::Controller(
                    "this example designs critical damping for K(t)".into(),
                ));
            }
        };
        let t = &p.tank;
        let tank = TankConfig::try_new(t.lower_limit, t.upper_limit, t.initial_energy)
            .map_err(|e| bad(&e))?;
        let frame = setup
            .robot
            .rigid()
            .frame_id(setup.frame)
            .map_err(|e| RunError::Model(e.to_string()))?;
        Ok(Self {
            robot: setup.robot.clone(),
            frame,
            velocity: p.velocity,
            static_equivalent: p.static_equivalent,
            spring,
            damping,
            tank,
            stiff,
            soft,
            soft_at: 10.0,
        })
    }

    /// The stiffness asked for at measured wrench `f`: `K_z` falls linearly from stiff to
    /// soft as the normal force grows to `soft_at`.
    fn target(&self, f: &Vector6<f64>) -> Vector6<f64> {
        let s = (f[2].abs() / self.soft_at).min(1.0);
        let s = if s.is_finite() { s } else { 0.0 };
        self.stiff + (self.soft - self.stiff) * s
    }

    /// Puts `amount ≥ 0` into the tank, booking what it took and what it refused.
    fn deposit(&self, s: &mut VsState, amount: f64) -> f64 {
        let mut reserve = TankReserve {
            config: &self.tank,
            state: &mut s.tank,
        };
        let accepted = reserve.deposit(amount);
        s.ledger.refused_at_upper.add(amount - accepted);
        accepted
    }

    /// Takes `amount ≥ 0` out of the tank for what sampling created; what it cannot pay is
    /// booked as unpaid (the books will show it as generated energy).
    fn charge_sampling(&self, s: &mut VsState, amount: f64) {
        let mut reserve = TankReserve {
            config: &self.tank,
            state: &mut s.tank,
        };
        if reserve.try_withdraw(amount) {
            s.ledger.charged_for_sampling.add(amount);
        } else {
            s.ledger.unpaid_sampling.add(amount);
            s.ledger.unpaid_ticks += 1;
        }
    }

    /// Books the interval `[t_k, t_{k+1})` that just ended, with `θ_{k+1}` and `x_{k+1}`
    /// measured and the set-point `s_{k+1}` of this tick: the damper's held work and the
    /// held spring's excess (with the law of that interval).
    fn book_interval(
        &self,
        s: &mut VsState,
        theta: &V7,
        pose: &Isometry3<f64>,
        sp: &Isometry3<f64>,
    ) {
        let dtheta = theta - s.theta;
        // The held damper did −τ_dᵀΔθ ≥ 0 of dissipation (exact under zero-order hold): into
        // the tank. A negative value is energy the held damper injected: paid like sampling.
        let dissipated = -s.dissipative.dot(&dtheta);
        // The held spring's excess over its port work: the storage it lost less the work its
        // held torque did, at the set-point s_{k+1} the runner's set-point work is taken at.
        // (The law held over the interval is the one in force, K_k: this tick has not changed
        // it yet.)
        let held = s.spring.impedance();
        let excess = held.storage(pose, sp) - held.storage(&s.pose, sp) + s.elastic.dot(&dtheta);
        for e in [-dissipated, excess] {
            if !e.is_finite() {
                continue;
            }
            if e >= 0.0 {
                self.charge_sampling(s, e);
            } else {
                s.ledger.from_dissipation.add(-e);
                self.deposit(s, -e);
            }
        }
    }
}

impl SampledController<N7> for TankGuardedVariableStiffness {
    type State = VsState;

    fn name(&self) -> &str {
        "variable-stiffness+tank"
    }

    fn has_spring(&self) -> bool {
        true
    }

    fn has_tank(&self) -> bool {
        true
    }

    fn new_state(&self) -> VsState {
        let spring = self.spring.initial_state(&self.stiff);
        VsState {
            context: RobotContext::new(&self.robot),
            scratch: DampingScratch::new(Const::<7>),
            previous: *spring.impedance(),
            spring,
            d_x: self.damping.initial(),
            tank: ContinuousTankState {
                x_t: state_of_energy(self.tank.initial_energy()),
            },
            ledger: Ledger::default(),
            gravity: V7::zeros(),
            elastic: V7::zeros(),
            dissipative: V7::zeros(),
            force: V7::zeros(),
            theta: V7::zeros(),
            pose: Isometry3::identity(),
            primed: false,
            faults: 0,
            last_update: StiffnessUpdate::default(),
        }
    }

    fn tick(
        &self,
        s: &mut VsState,
        m: &Measurement<'_, N7>,
        r: &Reference,
        tau: &mut V7,
    ) -> TickReport {
        let mut report = TickReport::default();
        // 1. The shared robot context at θ_{k+1}.
        if let Err(fault) = s.context.update(
            &self.robot,
            self.frame,
            self.velocity,
            self.static_equivalent,
            m.position,
            m.velocity,
        ) {
            // Safe path: hold gravity compensation only; nothing is booked for the interval.
            s.faults += 1;
            tau.copy_from(&s.gravity);
            s.elastic.fill(0.0);
            s.dissipative.fill(0.0);
            s.primed = false;
            report.fault = Some(fault);
            report.pose = s.pose;
            report.tank_energy = s.tank.energy();
            return report;
        }
        let pose = *s.context.pose();
        // 2. The books of the interval that just ended (law K_k, pose x_k → x_{k+1}).
        if s.primed {
            self.book_interval(s, m.position, &pose, &r.setpoint);
        }
        // 3. The stiffness for the next interval, paid from (or returned to) the tank.
        s.previous = *s.spring.impedance();
        let target = self.target(m.wrench);
        let mut reserve = TankReserve {
            config: &self.tank,
            state: &mut s.tank,
        };
        let u = self
            .spring
            .update(&mut s.spring, &target, &pose, &r.setpoint, &mut reserve);
        s.ledger.to_force_part.add(u.drained);
        s.ledger
            .returned_by_force_part
            .add(u.returned + u.dissipated);
        s.ledger.refused_at_upper.add(u.dissipated);
        if u.refused && u.cost > 0.0 {
            s.ledger.withheld_at_lower.add(u.cost);
        }
        s.last_update = u;
        // 4. Critical damping for the stiffness in force.
        let k = Matrix6::from_diagonal(s.spring.stiffness());
        let status =
            self.damping
                .design_into(&self.robot, &mut s.context, &k, &mut s.scratch, &mut s.d_x);
        // 5. τ = g(q̄) + J_θᵀF_K − J_θᵀD_x ẋ.
        let twist = *s.context.twist();
        let f_k = s.spring.impedance().elastic_wrench(&pose, &r.setpoint);
        let f_d = -(s.d_x * twist);
        jacobian_transpose_into(s.context.jacobian(), &f_k, &mut s.elastic);
        jacobian_transpose_into(s.context.jacobian(), &f_d, &mut s.dissipative);
        s.gravity.copy_from(s.context.gravity());
        tau.copy_from(&s.gravity);
        *tau += &s.elastic;
        *tau += &s.dissipative;
        if !tau.iter().all(|v| v.is_finite()) {
            s.faults += 1;
            tau.copy_from(&s.gravity);
            report.fault = Some(Fault::NonFiniteOutput);
        }
        s.theta.copy_from(m.position);
        s.pose = pose;
        s.primed = report.fault.is_none();
        s.ledger.ticks += 1;
        report.pose = pose;
        report.twist = twist;
        report.impedance_storage = s.spring.impedance().storage(&pose, &r.setpoint);
        report.tank_energy = s.tank.energy();
        report.alpha = if u.refused && u.cost > 0.0 { 0.0 } else { 1.0 };
        report.damping = status;
        report
    }

    fn gravity_compensation_into(&self, s: &VsState, _: &Measurement<'_, N7>, g: &mut V7) {
        g.copy_from(&s.gravity);
    }

    fn held_dissipative_torque<'s>(&self, s: &'s VsState) -> &'s V7 {
        &s.dissipative
    }

    fn held_force_torque<'s>(&self, s: &'s VsState) -> &'s V7 {
        &s.force
    }

    fn spring_storage(&self, s: &VsState, pose: &Isometry3<f64>, sp: &Isometry3<f64>) -> f64 {
        s.spring.impedance().storage(pose, sp)
    }

    fn previous_spring_storage(
        &self,
        s: &VsState,
        pose: &Isometry3<f64>,
        sp: &Isometry3<f64>,
    ) -> f64 {
        s.previous.storage(pose, sp)
    }

    fn tank_ledger<'s>(&self, s: &'s VsState) -> Option<&'s Ledger> {
        Some(&s.ledger)
    }

    fn faults(&self, s: &VsState) -> u64 {
        s.faults
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = env!("CARGO_MANIFEST_DIR");
    narrate(
        "The scenario: scenarios/polishing.toml (Fig. 9), the flexible-joint LWR-III approaching a table, pressing into it by impedance, then polishing in circles.",
    );
    let scenario = ScenarioFile::load(Path::new(&format!("{dir}/scenarios/polishing.toml")))?;
    for p in &scenario.phases {
        println!(
            "  phase {:<3} {:>4.1} s  force phase: {}",
            p.name, p.duration, p.force
        );
    }
    narrate(
        "The controller: the robot context, a variable-stiffness spring (K_z from 1500 N/m down to 300 N/m as the measured normal force grows to 10 N), a critical damper for K(t), and a tank that the damper fills and that pays every stiffness increase and what sampling creates. `run_with` builds it from the scenario's robot, gains and tank and runs it on the scenario's plant.",
    );
    let spec = RunSpec {
        name: format!("{}/variable-stiffness", scenario.name),
        ..RunSpec::main(&scenario)
    };
    let out = run_with(&spec, TankGuardedVariableStiffness::new, &mut |_| {})?;
    let m = &out.metrics;
    let c = out.recording.layout();
    let last = out.recording.last().ok_or("empty recording")?;
    println!(
        "\nran {:.1} s: {} recorded rows; end effector at z = {:.4} m (table at {} m), peak contact force {:.2} N",
        m.duration_s,
        out.recording.rows().count(),
        last[c.x + 2],
        scenario.environment.height,
        m.peak_contact_force_n
    );
    let b = &m.books;
    narrate(
        "The controller's books: its storage S_I + T against the work done on it at the motor port (W_c, gravity compensation excluded) and by the moving set-point (W_s).",
    );
    println!(
        "Δ(S_I + T) = {:.6} J, W_c = {:.6} J, W_s = {:.6} J: residual Δ(S_I + T) + W_c − W_s = {:.3e} J",
        b.controller_storage_change_j,
        b.controller_port_work_j,
        b.setpoint_work_j,
        b.controller_residual_j
    );
    if let Some(t) = &m.tank {
        println!(
            "tank: {:.4} J → {:.4} J (min {:.4} J); filled by damping {:.4} J, paid for stiffening {:.4} J, got back from softening {:.4} J, paid for sampling {:.3e} J, refused {:.3e} J at T^u; ledger residual {:.2e} J",
            t.initial_j,
            t.final_j,
            t.min_j,
            t.from_dissipation_j,
            t.to_force_part_j,
            t.returned_by_force_part_j,
            t.charged_for_sampling_j,
            t.refused_at_upper_j,
            t.ledger_residual_j
        );
        println!(
            "stiffening refused (tank too low) for {:.4} J in all; sampling left unpaid {:.3e} J",
            t.withheld_at_lower_j, t.unpaid_sampling_j
        );
    }
    println!(
        "plant: residual {:.3e} J of {:.3e} J turned over",
        b.plant_residual_j, b.plant_scale_j
    );
    narrate("The trajectory lines of `phorce audit`, on this run:");
    let audited = audit::trajectory(&scenario, &out);
    for l in &audited.lines {
        println!(
            "  {:<36} {:<9} {}",
            l.audit,
            if l.verdict.is_pass() {
                "pass"
            } else {
                "VIOLATION"
            },
            l.detail
        );
    }
    let written = report::write_run(
        Path::new(&format!("{dir}/out/custom")),
        &scenario,
        &out,
        false,
    )?;
    println!(
        "\nwrote timeseries.csv and summary.json under {}",
        written.display()
    );
    let closed = b.controller_passive;
    if closed && audited.passive() {
        println!(
            "verdict: passive: books closed, Δ(S_I + T) + W_c − W_s = {:.3e} J ≤ {:.1e} J, tank ledger and plant books closed",
            b.controller_residual_j, audited.figures.controller_books_tolerance_j
        );
        Ok(())
    } else {
        println!(
            "verdict: NOT passive: Δ(S_I + T) + W_c − W_s = {:.3e} J (tolerance {:.1e} J); see the lines above",
            b.controller_residual_j, audited.figures.controller_books_tolerance_j
        );
        std::process::exit(1);
    }
}
