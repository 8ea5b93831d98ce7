//! Audits of the controller side: the unified controller of `phorce-control` (and any
//! [`ControllerBlock`]) through the same audits as every other block.
//!
//! | what | function | inequality |
//! |---|---|---|
//! | continuous form (block IV of the paper, Sec. III-E) | [`audit_controller`], [`controller_cases`], [`controller_corners`] (run first) | `Ṡ ≤ y_jointᵀu_joint` on random states and random signals `F_ext`, `Ḟ_ext` |
//! | sampled form (the tank behind a zero-order hold) | [`TankTickRecorder`], [`audit_tank_ticks`] | `T_{k+1} − T_k ≤ E_k` per tick |
//! | closed loop (robot + springs + motors + controller + environment) | [`closed_loop`] | `Ḣ ≤ 0` on random states |
//!
//! # How `F_ext` is treated
//! The paper's proof (Sec. III-E) treats the measured wrench `F_ext` and its rate as signals:
//! block IV is passive for every signal. [`ControllerBlock`] takes them through ports whose
//! conjugate output is zero, so their power does not count: `yᵀu` is the joint port's power
//! (`−θ̇ᵀτ_m`, or `−θ̇ᵀτ_J` with the motor included), and the audit draws `F_ext`, `Ḟ_ext`
//! at random, independently of the state — a stronger test than any measured trajectory.

pub mod closed_loop;
mod tank_ticks;

pub use tank_ticks::{TankTickRecorder, audit_tank_ticks};

use nalgebra::{DefaultAllocator, Dim, OVector, Vector6};
use phorce_control::unified::UnifiedAllocator;
use phorce_control::{ControllerBlock, MotorSide, Reference, UnifiedController};
use phorce_core::block::Block;
use proptest::prelude::*;

use crate::error::VerifyError;
use crate::instantaneous::{InstantaneousAudit, InstantaneousReport};

/// The ranges of the random cases of a controller audit.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerCaseRanges {
    /// The configuration `θ` the cases are drawn around \[rad\].
    pub nominal: Vec<f64>,
    /// `θ ∈ nominal ± position_spread` \[rad\].
    pub position_spread: f64,
    /// `θ̇ ∈ ±speed` \[rad/s\].
    pub speed: f64,
    /// `h_i ∈ ±integral` \[N·s, N·m·s\].
    pub integral: f64,
    /// The tank energy `T = ½x_t² ∈ tank_energy` \[J\] (log-uniform).
    pub tank_energy: (f64, f64),
    /// `F_ext ∈ ±wrench` \[N, N·m\].
    pub wrench: f64,
    /// `Ḟ_ext ∈ ±wrench_rate` \[N/s, N·m/s\].
    pub wrench_rate: f64,
    /// The input `−τ_J ∈ ±joint_torque` of a block with the motor included \[N·m\].
    pub joint_torque: f64,
}

impl ControllerCaseRanges {
    /// Cases around `nominal` for `controller`: ±0.4 rad, ±0.8 rad/s, `|h_i| ≤ 0.5`, `T` from
    /// `T_l/10` (the tank detached, `α = 0`) to `2 T^u` (full, `β = 0`), `|F_ext| ≤ 30`,
    /// `|Ḟ_ext| ≤ 200`, `|τ_J| ≤ 50 N·m` — the ranges of control/tests/block_iv_passivity.rs,
    /// with the tank's gates both ways.
    pub fn around<D: Dim>(nominal: &[f64], controller: &UnifiedController<D>) -> Self
    where
        DefaultAllocator: UnifiedAllocator<D>,
    {
        let c = controller.tank_config();
        Self {
            nominal: nominal.to_vec(),
            position_spread: 0.4,
            speed: 0.8,
            integral: 0.5,
            tank_energy: (0.1 * c.lower_limit(), 2.0 * c.upper_limit()),
            wrench: 30.0,
            wrench_rate: 200.0,
            joint_torque: 50.0,
        }
    }
}

/// Components within `±r`, uniform mixed with sparse, axis-aligned, extreme and boundary
/// cases ([`crate::strategies::mixed`]).
fn symmetric(n: usize, r: f64) -> impl Strategy<Value = Vec<f64>> + Clone {
    crate::strategies::mixed(n, r)
}

/// Random `(x, u)` of `block` within `ranges` (state by [`ControllerBlock::state_into`], input
/// `(u_joint, F_ext, Ḟ_ext)`).
///
/// # Errors
/// [`VerifyError::WrongSize`] when `ranges.nominal` does not have one value per joint;
/// [`VerifyError::InvalidParameter`] for a non-positive or empty tank-energy range.
pub fn controller_cases<D>(
    block: &ControllerBlock<D>,
    ranges: &ControllerCaseRanges,
) -> Result<impl Strategy<Value = (Vec<f64>, Vec<f64>)> + Clone, VerifyError>
where
    D: Dim,
    DefaultAllocator: UnifiedAllocator<D>,
{
    let n = block.controller().robot().rigid().nv();
    crate::error::check_len("the nominal configuration", n, ranges.nominal.len())?;
    let (lo, hi) = ranges.tank_energy;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Err(VerifyError::InvalidParameter {
            name: "tank_energy".into(),
            requirement: "0 < low < high < inf".into(),
            value: lo,
        });
    }
    let layout = CaseLayout::of(block, ranges);
    let r = ranges.clone();
    let joint_input = if layout.included {
        r.joint_torque
    } else {
        r.speed
    };
    Ok((
        symmetric(n, r.position_spread),
        symmetric(n, r.speed),
        symmetric(6, r.integral),
        0.0..=1.0f64,
        symmetric(n, joint_input),
        symmetric(6, r.wrench),
        symmetric(6, r.wrench_rate),
    )
        .prop_map(move |(dq, qd, hi_, a, uj, w, wr)| {
            layout.assemble(&dq, &qd, &hi_, a, &uj, &w, &wr)
        }))
}

/// How a controller case is laid out (shared by the random cases and the corners).
#[derive(Clone)]
struct CaseLayout {
    n: usize,
    nx: usize,
    included: bool,
    nominal: Vec<f64>,
    tank: (f64, f64),
}

impl CaseLayout {
    fn of<D>(block: &ControllerBlock<D>, ranges: &ControllerCaseRanges) -> Self
    where
        D: Dim,
        DefaultAllocator: UnifiedAllocator<D>,
    {
        Self {
            n: block.controller().robot().rigid().nv(),
            nx: block.state_dim(),
            included: block.motor_side() == MotorSide::Included,
            nominal: ranges.nominal.clone(),
            tank: ranges.tank_energy,
        }
    }

    /// The case for offsets `dq` from the nominal configuration, motor velocities `qd` (with
    /// the motor included), integrals `h_i`, the tank energy at `a ∈ [0, 1]` of its
    /// log-range, and inputs `(u_joint, F_ext, Ḟ_ext)`.
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        &self,
        dq: &[f64],
        qd: &[f64],
        h_i: &[f64],
        a: f64,
        uj: &[f64],
        w: &[f64],
        wr: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let mut x = vec![0.0; self.nx];
        let mut k = 0;
        for i in 0..n {
            x[k] = self.nominal[i] + dq[i];
            k += 1;
        }
        if self.included {
            x[k..k + n].copy_from_slice(qd);
            k += n;
        }
        x[k..k + 6].copy_from_slice(h_i);
        let (lo, hi) = self.tank;
        let energy = lo * (hi / lo).powf(a);
        x[k + 6] = (2.0 * energy).sqrt();
        let mut u = uj.to_vec();
        u.extend_from_slice(w);
        u.extend_from_slice(wr);
        (x, u)
    }
}

/// The deterministic corner cases of a controller audit, run before the random ones: at the
/// nominal configuration with the tank at both ends of its range (detached and full), each
/// joint input alone at `±` its range, each wrench and each wrench-rate component alone at
/// `±` its range against all joints moving at `±` theirs, and the configuration offset by `±position_spread` along each joint with the tank at its middle.
///
/// # Errors
/// As [`controller_cases`].
pub fn controller_corners<D>(
    block: &ControllerBlock<D>,
    ranges: &ControllerCaseRanges,
) -> Result<Vec<crate::instantaneous::Case>, VerifyError>
where
    D: Dim,
    DefaultAllocator: UnifiedAllocator<D>,
{
    // The same checks of the ranges as the random cases.
    let _ = controller_cases(block, ranges)?;
    let l = CaseLayout::of(block, ranges);
    let n = l.n;
    let r = ranges;
    let joint_input = if l.included { r.joint_torque } else { r.speed };
    let z = |k: usize| vec![0.0; k];
    let mut out = Vec::new();
    for a in [0.0, 1.0] {
        // One input axis at a time, each sign; the first of them at rest.
        out.push(l.assemble(&z(n), &z(n), &z(6), a, &z(n), &z(6), &z(6)));
        for sign in [1.0, -1.0] {
            for i in 0..n {
                let mut uj = z(n);
                uj[i] = sign * joint_input;
                out.push(l.assemble(&z(n), &z(n), &z(6), a, &uj, &z(6), &z(6)));
            }
            for i in 0..6 {
                // A force error along one axis against every joint moving, both ways: the
                // force part's power −θ̇ᵀJᵀ(…) has one sign or the other.
                for vsign in [1.0, -1.0] {
                    let uj = vec![vsign * joint_input; n];
                    let mut w = z(6);
                    w[i] = sign * r.wrench;
                    out.push(l.assemble(&z(n), &z(n), &z(6), a, &uj, &w, &z(6)));
                    let mut wr = z(6);
                    wr[i] = sign * r.wrench_rate;
                    out.push(l.assemble(&z(n), &z(n), &z(6), a, &uj, &z(6), &wr));
                }
            }
        }
    }
    for sign in [1.0, -1.0] {
        for i in 0..n {
            let mut dq = z(n);
            dq[i] = sign * r.position_spread;
            let mut uj = z(n);
            uj[i] = sign * joint_input;
            out.push(l.assemble(&dq, &z(n), &z(6), 0.5, &uj, &z(6), &z(6)));
        }
    }
    Ok(out)
}

/// The instantaneous audit of `controller`'s continuous form (a [`ControllerBlock`] with the
/// motors external, tracking `reference`) on `cases` random states and signals within
/// `ranges`, seeded with `seed`, after the deterministic [`controller_corners`] (so no case
/// count lets a non-passive controller pass unchecked); the power balance `Ṡ = yᵀu − d` is
/// checked too.
///
/// The unified controller with tank passes; without tank ([`phorce_control::Variant::UnifiedWithoutTank`],
/// eq. (9)) it fails with a counterexample (Sec. III-C).
///
/// # Errors
/// As [`controller_cases`] and [`InstantaneousAudit::run`]. A violation is a report.
///
/// # Example
/// See `tests/broken_controllers.rs`.
pub fn audit_controller<D>(
    controller: &UnifiedController<D>,
    reference: &Reference,
    ranges: &ControllerCaseRanges,
    cases: u32,
    seed: u64,
) -> Result<InstantaneousReport, VerifyError>
where
    D: Dim,
    DefaultAllocator: UnifiedAllocator<D>,
{
    let block = ControllerBlock::try_new(controller.clone(), *reference, MotorSide::External)?;
    audit_controller_block(&block, ranges, cases, seed)
}

/// [`audit_controller`] for a prepared block (either [`MotorSide`]).
///
/// # Errors
/// As [`audit_controller`].
pub fn audit_controller_block<D>(
    block: &ControllerBlock<D>,
    ranges: &ControllerCaseRanges,
    cases: u32,
    seed: u64,
) -> Result<InstantaneousReport, VerifyError>
where
    D: Dim,
    DefaultAllocator: UnifiedAllocator<D>,
{
    let strategy = controller_cases(block, ranges)?;
    let corners = controller_corners(block, ranges)?;
    let c = block.controller();
    InstantaneousAudit::new(block)
        .with_corners(corners)
        .with_name(format!(
            "unified controller `{}` ({:?} motor)",
            c.variant().name(),
            block.motor_side()
        ))
        .with_cases(cases)
        .with_seed(seed)
        .with_balance(true)
        .run(strategy)
}

/// A reference near the pose of `controller`'s frame at `theta` (rigid: `q`; flexible: at
/// `q̄(θ)`): the set-point `offset` \[m\] away along the base axes, the desired wrench
/// `wrench`.
///
/// # Errors
/// [`VerifyError::Dynamics`] for a `theta` of the wrong size or a static equivalent that does
/// not converge.
pub fn reference_near<D: Dim>(
    controller: &UnifiedController<D>,
    theta: &OVector<f64, D>,
    offset: nalgebra::Vector3<f64>,
    wrench: Vector6<f64>,
) -> Result<Reference, VerifyError>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    let model = controller.robot().rigid();
    let mut data = phorce_dynamics::RobotData::new(model);
    let mut q = theta.clone();
    if let phorce_control::ControlledRobot::Flexible(f) = controller.robot() {
        f.static_equivalent(&mut data, theta, &mut q, Default::default())?;
    }
    let pose = phorce_dynamics::blocks::frame_pose(model, &mut data, &q, controller.frame())?;
    let setpoint =
        nalgebra::Isometry3::from_parts((pose.translation.vector + offset).into(), pose.rotation);
    Ok(Reference::constant(setpoint, wrench))
}
