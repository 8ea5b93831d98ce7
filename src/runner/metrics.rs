//! The measured numbers of a run: regulation, tank, phases, contact, and the energy books.

use nalgebra::Vector3;
use phorce_tanks::{Ledger, TaskEnergy};
use serde::Serialize;

use super::RunSpec;
use super::record::Recording;
use super::schedule::Schedule;

/// The regulation band: `|F_ext,z − F_d,z| ≤ 2 % |f_d|` over the final second of force
/// control.
pub const REGULATION_BAND: f64 = 0.02;

/// The controller side's books must close to `relative · scale + absolute` \[J\], `scale =
/// |Δ(S_I + T)| + |W_c| + |W_s|`: the books are sums of per-interval products of held torques
/// and sampled displacements, exact up to round-off (`1e-6` relative leaves room for the
/// 10⁴–10⁶ intervals of a run), and the absolute `1 µJ` guards a run without motion. No
/// allowance for sampling: what it creates is generated energy unless the controller pays it
/// (the tank, `phorce_tanks::SampledTank`) or absorbs more (its damping). `phorce audit` and
/// [`BooksMetrics::controller_passive`] both judge with this tolerance.
pub const CONTROLLER_BOOKS_TOLERANCE: phorce_verify::Tolerance =
    phorce_verify::Tolerance::new(1e-6, 1e-6);

/// Inputs of the energy books that are not in the recording.
#[derive(Clone, Debug)]
pub(crate) struct Books {
    /// The controller's name (`SampledController::name`).
    pub controller: String,
    /// Whether its tank's energy enters the controller's storage.
    pub has_tank: bool,
    pub plant_initial: f64,
    pub controller_initial: f64,
    pub zoh_error: f64,
    pub tank_initial: f64,
    pub tank_ledger: Option<Ledger>,
    /// `SampledController::derivative_work` at the end of the run.
    pub derivative_work: Option<f64>,
    /// The ledger's depleted ticks with the force part switched on.
    pub depleted_in_force: u64,
    pub faults: u64,
    pub safety: Option<SafetyMetrics>,
    pub step: StepCheck,
}

/// The physics step against the integrator's stability limit for the plant (see
/// `runner::stability`: RK4's on the whole plant, or that of `imex`'s explicit part).
#[derive(Clone, Debug, Serialize)]
pub struct StepCheck {
    /// The integrator that ran (`rk4` or `imex`).
    pub integrator: &'static str,
    /// Under `imex`, the kick's method (`heun` or `rk4`, `runner::stability::imex_kick`);
    /// `None` under RK4.
    pub imex_kick: Option<&'static str>,
    /// The step the scenario asked for \[s\].
    pub requested_s: f64,
    /// The largest stable step at `q0`, with the 10 % margin \[s\] (`None` if it could
    /// not be computed).
    pub limit_s: Option<f64>,
    /// Modulus of the plant's fastest eigenvalue at `q0` [1/s].
    pub fastest_mode_per_s: Option<f64>,
    /// Whether the runner subdivided the requested step (it then ran at `physics_step_s`).
    pub subdivided: bool,
    /// The sampled impedance loop's spectral radius over one controller period at `q0`
    /// (`stability::sampled_loop`; the run is refused above 1); `None` for a controller
    /// without a spring or when it could not be computed.
    pub sampled_loop_spectral_radius: Option<f64>,
    /// That loop's largest discrete damping `D h / m` (`< 2` is necessary); `None` as above.
    pub sampled_loop_discrete_damping: Option<f64>,
}

/// What a fault scenario measured against what it promises (`[safety]`).
#[derive(Clone, Debug, Default, Serialize)]
pub struct SafetyMetrics {
    /// The fault class.
    pub fault: String,
    /// When it started \[s\].
    pub start_s: f64,
    /// The end effector's position then \[m\].
    pub start_position_m: [f64; 3],
    /// The documented bound on the displacement from there \[m\].
    pub bound_m: f64,
    /// The largest displacement from there over the rest of the run, every tick \[m\].
    pub max_displacement_m: f64,
    /// `max_displacement_m ≤ bound_m`.
    pub within_bound: bool,
    /// Every state, torque and recorded signal stayed finite.
    pub all_finite: bool,
    /// The controller side's trajectory audit (`books.controller_passive`).
    pub controller_passive: bool,
    /// The safe behaviours that acted, each with its measured count.
    pub safe_behaviour: Vec<String>,
    /// Ticks on which the controller took a bad-data safe path (`phorce_control::Fault`).
    pub controller_fault_ticks: u64,
    /// Ticks with the force part detached by the tank (`α = 0`, eq. (15)).
    pub tank_detached_ticks: u64,
    /// Ticks on which the tank scaled the force part's request down (it could not cover the
    /// worst case of the coming interval, Sec. III-D and `phorce_tanks::SampledTank`).
    pub tank_rationed_ticks: u64,
    /// Ticks with `ρ_t < 0.999` in force control (eqs. (21)-(23)).
    pub shaping_active_ticks: u64,
    /// Ticks on which the damping design regularised a near-singular `J M⁻¹ Jᵀ`.
    pub damping_regularised_ticks: u64,
    /// Ticks on which the damping design kept the previous `D_x` (bad data).
    pub damping_kept_ticks: u64,
    /// The smallest eigenvalue of `J M⁻¹ Jᵀ` seen by a regularised design [1/kg].
    pub min_inverse_inertia_eigenvalue: Option<f64>,
}

/// One phase's numbers.
#[derive(Clone, Debug, Serialize)]
pub struct PhaseMetrics {
    /// Its name.
    pub name: String,
    /// Start \[s\].
    pub start_s: f64,
    /// End \[s\].
    pub end_s: f64,
    /// Whether the force loop was closed.
    pub force: bool,
    /// RMS of the measured normal force error `F_z − F_d,z` (task `f_d` while the loop is
    /// open) \[N\].
    pub rms_force_error_n: f64,
    /// Its mean \[N\].
    pub mean_force_error_n: f64,
    /// Minimum end-effector height \[m\].
    pub min_z_m: f64,
}

/// Why the bound violations of a run did or did not matter, from its ledger.
fn explain_violations(l: &phorce_tanks::Ledger) -> Option<String> {
    if l.bound_violations == 0 {
        return None;
    }
    let over = l.overdraft.value();
    let verdict = if over == 0.0 {
        "no delivery exceeded its reservation (overdraft 0 J): on those intervals the \
         released effort times the actual motion stayed within what was reserved, so the \
         tank's guarantee T >= T_l held anyway"
            .to_owned()
    } else {
        format!(
            "the deliveries exceeded their reservations by {over:.3e} J in total (booked as \
             overdraft; T may then dip below T_l, which detaches the force part at the next tick)"
        )
    };
    Some(format!(
        "{} of {} intervals moved a joint by more than the bound assumed (at most {:.2}x); {verdict}",
        l.bound_violations, l.ticks, l.max_bound_ratio
    ))
}

/// What sampling created that the tank could not pay, from the run's books (`None` when the
/// tank paid all of it). `spring` is the held spring's excess (`Books::zoh_error`).
fn explain_sampling(l: &phorce_tanks::Ledger, spring: f64) -> Option<String> {
    let unpaid = l.unpaid_sampling.value();
    if unpaid <= 0.0 {
        return None;
    }
    let injected = l.injected_by_dissipation.value();
    let paid = l.charged_for_sampling.value();
    Some(format!(
        "sampling created {:.4e} J: {spring:.4e} J by the held impedance spring (its excess \
         over its port work) and {injected:.4e} J injected by held dissipative efforts (D_x \
         xdot, and a share gamma K_d(Fdot_d - Fdot_ext) that a derivative switch routes around \
         the tank: the sign of their power at the tick does not bound the sign of their work \
         over the held interval); the tank paid {paid:.4e} J and could not pay {unpaid:.4e} J on {} \
         ticks (it paid all it held, down to T = 0); that energy was generated by the sampled \
         controller, it is not excused: the controller side is not passive on this run",
        spring + injected,
        l.unpaid_ticks
    ))
}

/// The tank's books.
#[derive(Clone, Debug, Serialize)]
pub struct TankMetrics {
    /// The reading below `T_l`: `eq12` or `paper-fig4` (`phorce_tanks::Detach`).
    pub detach: String,
    /// The release near `T_l`: `graded` or `hard-switch` (`phorce_tanks::Release`).
    pub release: String,
    /// `T_l` \[J\].
    pub lower_limit_j: f64,
    /// `T^u` \[J\].
    pub upper_limit_j: f64,
    /// `T(0)` \[J\].
    pub initial_j: f64,
    /// Final `T` \[J\].
    pub final_j: f64,
    /// Minimum `T` over the run \[J\].
    pub min_j: f64,
    /// Energy fed in by the dissipative terms (β channel) \[J\].
    pub from_dissipation_j: f64,
    /// Energy delivered to the robot by the force part \[J\].
    pub to_force_part_j: f64,
    /// Energy the force part returned \[J\].
    pub returned_by_force_part_j: f64,
    /// Inflow refused at `T^u` \[J\].
    pub refused_at_upper_j: f64,
    /// Energy requested but withheld at `T_l` \[J\].
    pub withheld_at_lower_j: f64,
    /// The measured drain: `to_force_part − returned_by_force_part` \[J\].
    pub net_drain_by_force_part_j: f64,
    /// The part of that drain done by the force part's derivative term (negative: what it
    /// absorbed and returned to the tank), when the controller reports it
    /// (`SampledController::derivative_work`) \[J\].
    pub derivative_work_j: Option<f64>,
    /// The drain of the force part's other terms (proportional, integral and a null-space
    /// block's): `net_drain_by_force_part − derivative_work`, what eqs. (24)-(25) estimate
    /// \[J\].
    pub drain_without_derivative_j: Option<f64>,
    /// Ticks with `α = 0` (the tank at `T_l`, attached, no fault), over the whole run.
    pub depleted_ticks: u64,
    /// Those of [`TankMetrics::depleted_ticks`] while the force part was switched on (a phase
    /// with `force = true`): the ticks on which the empty tank withheld the force part. The
    /// others are outside force control, e.g. the first ticks of a run with `T(0) = T_l`.
    pub depleted_in_force_control_ticks: u64,
    /// Ticks with the tank detached (`paper-fig4` below `T_l`): no output, no inflow.
    pub detached_ticks: u64,
    /// Inflow refused while detached \[J\].
    pub refused_detached_j: f64,
    /// Ticks on which the force part was switched on or off (`0 <-> > 0` scale): the hard
    /// switch's chattering.
    pub switches: u64,
    /// Energy injected into the robot by held dissipative efforts (paid by the tank, within
    /// `charged_for_sampling_j`) \[J\].
    pub injected_by_dissipation_j: f64,
    /// What the tank paid for sampling: the held spring's excess over its port work and the
    /// held damping's injections (`phorce_tanks::Ledger::charged_for_sampling`) \[J\].
    pub charged_for_sampling_j: f64,
    /// What sampling created that the empty tank could not pay: generated energy \[J\].
    pub unpaid_sampling_j: f64,
    /// Delivery beyond the reservation when the speed bound was violated \[J\].
    pub overdraft_j: f64,
    /// Intervals whose joint displacement exceeded the reservation's bound (`bound`).
    pub bound_violations: u64,
    /// What the reservation's displacement bound assumed: a fixed speed, or the measured
    /// speeds and an acceleration bound.
    pub bound: String,
    /// The largest `|Δθᵢ| / δᵢ` over the run (`> 1` exactly when the bound was violated).
    pub max_bound_ratio: f64,
    /// What the violations cost, in words from the numbers (`null` without violations).
    pub bound_violations_explained: Option<String>,
    /// `T_final − (T_0 + in − out − refused)` \[J\] (round-off).
    pub ledger_residual_j: f64,
}

/// The energy books of a run.
#[derive(Clone, Debug, Serialize)]
pub struct BooksMetrics {
    /// Plant: `ΔH − (W_motor + W_push − E_joint − E_env)` \[J\] (integration error).
    pub plant_residual_j: f64,
    /// The scale of the plant's books (`Σ|terms|`) \[J\].
    pub plant_scale_j: f64,
    /// Motor work `Σ τ_mᵀΔθ` \[J\].
    pub motor_work_j: f64,
    /// Dissipated in the joints \[J\].
    pub joint_dissipation_j: f64,
    /// Dissipated in the environment \[J\].
    pub environment_dissipation_j: f64,
    /// Controller side: `Δ(S_I + T)` \[J\].
    pub controller_storage_change_j: f64,
    /// Controller side: work delivered at the port besides gravity compensation, `W_c` \[J\].
    pub controller_port_work_j: f64,
    /// Work of the moving set-point on the impedance spring, `W_s` \[J\] (an external source).
    pub setpoint_work_j: f64,
    /// `Δ(S_I + T) + W_c − W_s` \[J\]: passivity asks `≤ 0` (to round-off, with no
    /// allowance for sampling).
    pub controller_residual_j: f64,
    /// What sampling created over the run (informational, not excused: it is inside the
    /// residual unless the tank paid it): the zero-order-hold excess of the held spring,
    /// booked exactly per interval, every interval including the last
    /// (`e_k = S_I(x_{k+1}, s_k) − S_I(x_k, s_k) + τ_el,kᵀΔθ_k`, summed as `max(e_k, 0)`: an
    /// interval where the held spring absorbed energy is not netted against the others, as the
    /// tank does not credit it; `½ΔxᵀK_xΔx` after a safe path), plus the energy held
    /// dissipative efforts injected (the tank's `injected_by_dissipation`) \[J\].
    pub sampling_created_j: f64,
    /// The part of it the tank paid (`Ledger::charged_for_sampling`; 0 without a tank) \[J\].
    pub sampling_paid_j: f64,
    /// What sampling created and the tank could not pay, in words from the numbers (`null`
    /// when the tank paid everything, or without a tank): how much, from which held efforts,
    /// on how many ticks, and that it is generated energy, not excused.
    pub sampling_explained: Option<String>,
    /// Whether the controller side closed its books passively, as `phorce audit` judges:
    /// `residual ≤` [`CONTROLLER_BOOKS_TOLERANCE`] at `scale = |Δ(S_I + T)| + |W_c| + |W_s|`.
    pub controller_passive: bool,
}

/// Everything measured in one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunMetrics {
    /// The run.
    pub name: String,
    /// The controller.
    pub controller: String,
    /// Whether `ρ` was on.
    pub shaping: bool,
    /// The physics step \[s\].
    pub physics_step_s: f64,
    /// Simulated time \[s\].
    pub duration_s: f64,
    /// When the run stopped because the state diverged or left the workspace \[s\].
    pub diverged_at_s: Option<f64>,
    /// End-effector position at `t = 0` \[m\].
    pub p0_m: [f64; 3],
    /// Force error within 2 % of `|f_d|` over the final second of force control (`None`
    /// without force control).
    pub regulated: Option<bool>,
    /// The normal force error at the end of the last force phase \[N\].
    pub final_force_error_n: f64,
    /// Max `|F_z − F_d,z|` over that final second \[N\].
    pub max_force_error_final_second_n: f64,
    /// The minimum tank energy \[J\] (`None` without a tank).
    pub min_tank_energy_j: Option<f64>,
    /// The tank's books.
    pub tank: Option<TankMetrics>,
    /// Task energy estimates for this contact, `paper_eq25` and `physical_estimate` \[J\].
    pub task_energy_j: Option<[f64; 2]>,
    /// Per phase.
    pub phases: Vec<PhaseMetrics>,
    /// Max depth of the end effector below the surface height \[m\] (`None` in free space).
    pub max_drop_below_surface_m: Option<f64>,
    /// Max distance from the set-point \[m\].
    pub max_setpoint_deviation_m: f64,
    /// Max end-effector speed [m/s].
    pub max_speed_m_s: f64,
    /// Speed over the last recorded interval [m/s].
    pub final_speed_m_s: f64,
    /// First contact \[s\].
    pub first_contact_s: Option<f64>,
    /// Contact losses after the first contact.
    pub contact_losses: u32,
    /// Peak normal contact force \[N\].
    pub peak_contact_force_n: f64,
    /// Energy books.
    pub books: BooksMetrics,
    /// Bad-data ticks handled by the controller.
    pub controller_faults: u64,
    /// The physics step against the plant's stability limit.
    pub physics_step: StepCheck,
    /// The fault scenario's measurements (`None` without `[safety]`).
    pub safety: Option<SafetyMetrics>,
}

#[allow(clippy::too_many_lines)]
pub(crate) fn compute(
    rec: &Recording,
    schedule: &Schedule,
    spec: &RunSpec<'_>,
    p0: Vector3<f64>,
    energies: Option<(TaskEnergy, TaskEnergy)>,
    books: &Books,
    diverged_at: Option<f64>,
    h: f64,
) -> RunMetrics {
    let c = rec.layout();
    let pos = |r: &[f64]| Vector3::new(r[c.x], r[c.x + 1], r[c.x + 2]);
    let zeros = vec![0.0; c.len()];
    let last = rec.last().unwrap_or(&zeros);
    let t_end = last[c.t];
    let f_d = schedule.desired()[2];
    // The final second of force control.
    let force_end = (0..schedule.len())
        .rev()
        .map(|i| schedule.span(i))
        .find(|s| s.2)
        .map(|s| s.1.min(t_end));
    let (regulated, final_err, max_err) = match force_end {
        Some(end) => {
            let window: Vec<f64> = rec
                .rows()
                .filter(|r| r[c.t] >= end - 1.0 - 1e-9 && r[c.t] <= end + 1e-9)
                .map(|r| r[c.f_err + 2])
                .collect();
            let max = window.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
            let fin = window.last().copied().unwrap_or(f64::NAN);
            let ok = diverged_at.is_none() && max.is_finite() && max <= REGULATION_BAND * f_d.abs();
            (Some(ok), fin, max)
        }
        None => (None, last[c.f_err + 2], f64::NAN),
    };
    let has_tank = books.has_tank;
    let min_tank = rec.rows().map(|r| r[c.tank]).fold(f64::INFINITY, f64::min);
    let t = spec.tank;
    let tank = books.tank_ledger.map(|l| TankMetrics {
        detach: t.detach.clone(),
        release: t.release.clone(),
        lower_limit_j: t.lower_limit,
        upper_limit_j: t.upper_limit,
        initial_j: books.tank_initial,
        final_j: last[c.tank],
        min_j: min_tank,
        from_dissipation_j: l.from_dissipation.value(),
        to_force_part_j: l.to_force_part.value(),
        returned_by_force_part_j: l.returned_by_force_part.value(),
        refused_at_upper_j: l.refused_at_upper.value(),
        withheld_at_lower_j: l.withheld_at_lower.value(),
        net_drain_by_force_part_j: l.to_force_part.value() - l.returned_by_force_part.value(),
        derivative_work_j: books.derivative_work,
        drain_without_derivative_j: books
            .derivative_work
            .map(|w| l.to_force_part.value() - l.returned_by_force_part.value() - w),
        depleted_ticks: l.depleted_ticks,
        depleted_in_force_control_ticks: books.depleted_in_force,
        detached_ticks: l.detached_ticks,
        refused_detached_j: l.refused_detached.value(),
        switches: l.switches,
        injected_by_dissipation_j: l.injected_by_dissipation.value(),
        charged_for_sampling_j: l.charged_for_sampling.value(),
        unpaid_sampling_j: l.unpaid_sampling.value(),
        overdraft_j: l.overdraft.value(),
        bound_violations: l.bound_violations,
        bound: t.max_joint_acceleration.map_or_else(
            || {
                format!(
                    "|dtheta_i| <= {} rad/s * h (tank.max_joint_speed)",
                    t.max_joint_speed
                )
            },
            |a| {
                format!(
                    "|dtheta_i| <= |thetadot_i(t_k)| h + a h^2 / 2, a = {a} rad/s^2 \
                     (tank.max_joint_acceleration)"
                )
            },
        ),
        max_bound_ratio: l.max_bound_ratio,
        bound_violations_explained: explain_violations(&l),
        ledger_residual_j: last[c.tank] - l.balance(books.tank_initial),
    });
    let phases = (0..schedule.len())
        .map(|i| {
            let (start, end, force) = schedule.span(i);
            let e: Vec<f64> = rec
                .rows()
                .filter(|r| r[c.phase] as usize == i)
                .map(|r| r[c.f_err + 2])
                .collect();
            let n = e.len().max(1) as f64;
            let min_z = rec
                .rows()
                .filter(|r| r[c.phase] as usize == i)
                .map(|r| r[c.x + 2])
                .fold(f64::INFINITY, f64::min);
            PhaseMetrics {
                name: schedule.names().nth(i).unwrap_or("").to_owned(),
                start_s: start,
                end_s: end,
                force,
                rms_force_error_n: (e.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
                mean_force_error_n: e.iter().sum::<f64>() / n,
                min_z_m: min_z,
            }
        })
        .collect();
    let surface = spec.environment.kind != "free";
    let height = spec.environment.height;
    let max_drop = surface.then(|| {
        rec.rows()
            .map(|r| height - r[c.x + 2])
            .fold(f64::NEG_INFINITY, f64::max)
    });
    let max_dev = rec
        .rows()
        .map(|r| {
            (pos(r) - Vector3::new(r[c.setpoint], r[c.setpoint + 1], r[c.setpoint + 2])).norm()
        })
        .fold(0.0, f64::max);
    let speeds: Vec<f64> = rec
        .pairs()
        .map(|(a, b)| (pos(b) - pos(a)).norm() / (b[c.t] - a[c.t]).max(1e-12))
        .collect();
    let max_speed = speeds.iter().copied().fold(0.0, f64::max);
    let final_speed = speeds.last().copied().unwrap_or(0.0);
    let first_contact = rec.rows().find(|r| r[c.contact] > 0.5).map(|r| r[c.t]);
    let contact_losses = rec
        .pairs()
        .filter(|(a, b)| a[c.contact] > 0.5 && b[c.contact] < 0.5)
        .count() as u32;
    let peak = rec.rows().map(|r| r[c.f_ext + 2]).fold(0.0, f64::max);

    let storage_end: f64 = c.storages().map(|i| last[i]).sum();
    let w_m = last[c.motor_work];
    let w_p = last[c.push_work];
    let e_j = c.joint_dissipation.map_or(0.0, |i| last[i]);
    let e_e = last[c.environment_dissipation];
    let plant_residual = (storage_end - books.plant_initial) - (w_m + w_p - e_j - e_e);
    let plant_scale =
        books.plant_initial.abs() + storage_end.abs() + w_m.abs() + w_p.abs() + e_j + e_e;
    let ctrl_end = last[c.s_i] + if has_tank { last[c.tank] } else { 0.0 };
    let d_ctrl = ctrl_end - books.controller_initial;
    let w_c = last[c.port_work];
    let w_s = last[c.setpoint_work];
    let residual = d_ctrl + w_c - w_s;
    let created = books.zoh_error
        + books
            .tank_ledger
            .map_or(0.0, |l| l.injected_by_dissipation.value());
    let paid = books
        .tank_ledger
        .map_or(0.0, |l| l.charged_for_sampling.value());
    let passive = residual <= CONTROLLER_BOOKS_TOLERANCE.at(d_ctrl.abs() + w_c.abs() + w_s.abs());
    RunMetrics {
        name: spec.name.clone(),
        controller: books.controller.clone(),
        shaping: !spec.without_shaping && spec.scenario.controller.shaping.is_some(),
        physics_step_s: h,
        duration_s: t_end,
        diverged_at_s: diverged_at,
        p0_m: [p0.x, p0.y, p0.z],
        regulated,
        final_force_error_n: final_err,
        max_force_error_final_second_n: max_err,
        min_tank_energy_j: has_tank.then_some(min_tank),
        tank,
        task_energy_j: energies.map(|(a, b)| [a.energy(), b.energy()]),
        phases,
        max_drop_below_surface_m: max_drop,
        max_setpoint_deviation_m: max_dev,
        max_speed_m_s: max_speed,
        final_speed_m_s: final_speed,
        first_contact_s: first_contact,
        contact_losses,
        peak_contact_force_n: peak,
        books: BooksMetrics {
            plant_residual_j: plant_residual,
            plant_scale_j: plant_scale,
            motor_work_j: w_m,
            joint_dissipation_j: e_j,
            environment_dissipation_j: e_e,
            controller_storage_change_j: d_ctrl,
            controller_port_work_j: w_c,
            setpoint_work_j: w_s,
            controller_residual_j: residual,
            sampling_created_j: created,
            sampling_paid_j: paid,
            sampling_explained: books
                .tank_ledger
                .as_ref()
                .and_then(|l| explain_sampling(l, books.zoh_error)),
            controller_passive: passive,
        },
        controller_faults: books.faults,
        physics_step: books.step.clone(),
        safety: books.safety.clone().map(|mut sf| {
            sf.controller_passive = passive;
            sf
        }),
    }
}
