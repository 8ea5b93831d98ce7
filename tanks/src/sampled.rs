//! The sampled energy tank: stores `T` directly and books, at each tick, the energy actually
//! exchanged at the port over the interval that just ended, so that a zero-order-hold
//! controller is passive exactly, not only as the period goes to zero.
//!
//! # Math
//!
//! **Exchanges under zero-order hold.** The controller runs at period `h`. At tick `k`
//! (time `t_k`) it commits the force part's effort `w_k` (a wrench, or a joint torque), held
//! constant over `[t_k, t_{k+1})`. The power entering the robot at the port is `w_kᵀ ẋ(t)`, so
//! the energy the force part delivers over the interval is, exactly,
//!
//! ```text
//! E_k = ∫_{t_k}^{t_{k+1}} w_kᵀ ẋ(t) dt = w_kᵀ (x_{k+1} − x_k) = w_kᵀ Δx_k,
//! ```
//!
//! held effort times the displacement of the conjugate flow; it is known at tick `k + 1`. The
//! same holds for the dissipative terms of eq. (12) (`D_x ẋ`, and `K_d(Ḟ_d − Ḟ_ext)` when a
//! switch routes it around the tank, `γ = 1` in eq. (16); the unified controller's sampled
//! tick routes it through the tank, `γ_k = 0`): held at `d_k`, they absorb `Q_k = −d_kᵀ Δx_k` (with `d_k` the effort they
//! apply to the robot), which under zero-order hold can be negative.
//!
//! **What sampling creates.** The efforts the tank does not gate (the impedance spring and
//! damper of eq. (17)) are held too, and holding them creates energy. The held spring
//! `τ_el,k = −∇S_I(θ_k)` does the port work `−∇S_I(θ_k)ᵀΔθ_k` over the interval while its
//! storage changes by `S_I(θ_{k+1}) − S_I(θ_k)`, so it gives out
//!
//! ```text
//! e_k = S_I(θ_{k+1}) − S_I(θ_k) − ∇S_I(θ_k)ᵀ Δθ_k  (= ½ Δx̃ᵀ K_x Δx̃ for the quadratic spring in x)
//! ```
//!
//! more than its storage lost: the Taylor remainder, positive for a convex storage, the
//! energy leak of a sampled spring (Stramigioli, Secchi, van der Schaft, Fantuzzi, "Sampled
//! data systems passivity and discrete port-Hamiltonian systems", IEEE T-RO 21(4), 2005), and
//! the reason behind Colgate & Schenkel's `b > KT/2`. A held damper injects `max(−Q_k, 0)`.
//! The caller books `e_k` in [`SampledInput::sampling`] and the tank pays both, so that the
//! held efforts and the tank together are passive at the sample level, exactly: the idea of
//! the passivity observer/controller (Ryu & Hannaford, "Time-domain passivity control of
//! haptic interfaces", IEEE T-RA 18(1), 2002) and of the energy-tank layer of Franken et al.
//! ("Bilateral telemanipulation with time delays: a two-layer approach combining passivity
//! and transparency", IEEE T-RO 27(4), 2011): the energy a discretised element creates is
//! measured per sample and taken from a store. A negative `e_k` (the held spring absorbed
//! energy, possible where the storage is not convex) is not credited: the tank stores only
//! what its own channels offer, so `T_{k+1} − T_k ≤ max(Q_k, 0) − E_k` stays the bound an
//! independent recorder checks (`phorce_verify::controller::TankTickRecorder`).
//!
//! **Booking.** The tank stores `T` itself (no `x_t`, no `1/x_t`). At tick `k + 1`:
//!
//! ```text
//! inflow_k  = max(Q_k, 0) + max(−E_k, 0)                  (dissipation, energy returned)
//! out_k     = max(E_k, 0)                                 (energy delivered by the force part)
//! owed_k    = max(e_k, 0) + max(−Q_k, 0)                  (what sampling created)
//! T'        = T_k + inflow_k − out_k
//! paid_k    = min(owed_k, max(T', 0)),  unpaid_k = owed_k − paid_k
//! refused_k = max(T' − paid_k − T^u, 0)                   (∈ [0, inflow_k]; eq. (13), β = 0)
//! T_{k+1}   = T' − paid_k − refused_k
//! ```
//!
//! and books each term in the [`Ledger`] (`charged_for_sampling` = `paid_k`). By construction
//! `T_k = T_0 + Σ in − Σ out − Σ refused` (to round-off; the ledger uses compensated sums).
//! A negative `Q_k` (the held damping effort *injected* energy over the interval) is also
//! recorded as `Ledger::injected_by_dissipation`.
//!
//! **When the tank cannot pay.** The spring and the damper are not gated by the tank (the
//! robot stays an impedance whatever the tank holds), so the tank cannot refuse what they
//! create: it pays from what it holds, down to `T = 0`, the floor of a storage. What it
//! pays below `T_l` is a *sampling debt* (`SampledTankState::sampling_debt`, the part of
//! `T_l − T` the charges took and inflow has not yet refilled): the force part is withheld
//! meanwhile (`T − T_l ≤ 0` releases nothing, [`TankStatus::Depleted`]), and under
//! [`Detach::PaperFig4`] the debt does not detach the tank (it detaches when the force
//! part's exchange, before the sampling charge, leaves `T` below `T_l`, or below the lower
//! `T` a debt has left): from rest the held damping is
//! zero over the first interval while the held spring already creates `½Δx̃ᵀK_xΔx̃`, and a
//! tank started at `T_l` must not be detached for the task by a few microjoules that the
//! damping repays within the next interval. What even an empty tank cannot pay is booked as
//! `Ledger::unpaid_sampling` (with `Ledger::unpaid_ticks`, and `TickReport::unpaid_sampling`):
//! energy the sampled impedance generated, never hidden, which a trajectory audit counts as
//! generated. A detached tank stores nothing, so what it is offered pays for sampling first
//! and only the rest is refused (`Ledger::refused_detached`); what that does not cover is
//! paid from `T`.
//!
//! **Why a reservation.** `E_k` is known only at the end of the interval, so an α gate on
//! `T_k` alone (eq. (15)) lets the last interval before depletion overdraw the tank by one
//! interval's delivery. To make the guarantee exact, the caller provides a bound on the
//! displacement per interval, `|Δxᵢ| ≤ δᵢ` (e.g. `δᵢ = ẋ_max,ᵢ · h` from velocity limits, see
//! [`DisplacementBound::from_flow_limits`](crate::DisplacementBound::from_flow_limits)). Then for any admissible motion
//!
//! ```text
//! E_k = w_kᵀ Δx_k ≤ Σᵢ |w_k,ᵢ| δᵢ =: R(w_k),
//! ```
//!
//! a worst case known *before* `w_k` is released. At tick `k`, with the available energy
//! `A_k = T_k − T_l` and the force part's request `w_req`, the tank releases
//!
//! ```text
//! w_k = s_k w_req,   s_k = 0                         if A_k ≤ 0       (Depleted, α = 0)
//!                    s_k = 1                         if κ R(w_req) ≤ A_k   (Nominal)
//!                    s_k = A_k / (κ R(w_req))        otherwise        (Limited)
//! ```
//!
//! with the reserve factor `κ ≥ 1`, and reserves `R(w_k) = s_k R(w_req) ≤ A_k / κ`. (Eq. (15)
//! keeps `α = 1` at `T = T_l` exactly; there `A_k = 0` admits no output anyway.) The scale is
//! continuous (Lipschitz) in `T` and in `w_req`, so the output goes smoothly to zero as `T`
//! approaches `T_l`, with no switching; with `κ > 1` the worst case approaches `T_l`
//! geometrically (`A_{k+1} ≥ (1 − 1/κ) A_k`) instead of reaching it in one interval.
//!
//! **The guarantee.** If every displacement respects the bound, then `out_k ≤ R(w_k) ≤ A_k`
//! when `A_k > 0` and `out_k = 0` otherwise, and since inflow minus refusal is non-negative,
//! the force part never takes `T` below `T_l` (a fault charges the reservation
//! `R(w_k) ≤ A_k`, so the same holds); only sampling charges do, as a debt `d_k`. By
//! induction (`T_0 ≥ T_l` is validated) `T_l − d_k ≤ T_k` for all `k` (to round-off), and
//! `T_k ≥ 0` always; hence, with `out` the force part's deliveries and the charges on fault,
//! and `paid ≥ d_k` what was paid for sampling,
//!
//! ```text
//! Σ_{j<k} out_j = T_0 + Σ in − Σ paid − Σ refused − T_k ≤ T_0 − T_l + Σ in  <  T_0 + Σ in,
//! ```
//!
//! exactly, at every tick, for any period (for [`Release::Graded`]): the force part never delivers more than the tank
//! was given. A displacement that violates the bound is detected (`|Δxᵢ| > δᵢ`), its actual
//! exchange is booked anyway (the ledger stays exact; `T` may then fall below `T_l`, which
//! detaches the force part at the next tick), the excess over the reservation is recorded as
//! `Ledger::overdraft`, and the tick reports [`TankStatus::Overdrawn`]: never a silent clamp.
//!
//! **Measured reserve.** With [`SampledTank::with_measured_reserve`] and
//! [`SampledTank::tick_with_flow`] the bound is not a fixed worst-case speed but is derived at
//! each tick from the flow measured there and a stated acceleration bound,
//! `δᵢ,k = |ẋᵢ(t_k)| h + ½ aᵢ h²` ([`AccelerationBound`]): the guarantee above then holds
//! whenever `|ẍᵢ| ≤ aᵢ` over the interval, whatever the speed, and the reserve kept at rest
//! shrinks to `κ Σᵢ |wᵢ| ½ aᵢ h²`. The largest `|Δxᵢ| / δᵢ` booked is kept in
//! `Ledger::max_bound_ratio`, so a violation says how far it went.
//!
//! **Release.** [`Release::Graded`] is the scale above; [`Release::HardSwitch`] is eq. (15)
//! as printed (`s_k = 1` if `T_k ≥ T_l`, else `0`), which can overdraw by one interval's
//! delivery and chatters at the sample rate near `T_l` (see [`Release`]).
//!
//! **Detach reading.** Under [`Detach::PaperFig4`] (Sec. III-D, Fig. 4 caption, Sec. VI; see
//! [`Detach`]) a tank whose energy is below `T_l` after booking is *detached* for the rest of
//! the task: it releases nothing and stores nothing (the offered inflow is booked as
//! `Ledger::refused_detached`), so `T` stays constant; a tank initialised below `T_l` starts
//! detached. Under [`Detach::Eq12`] (the default) the damping keeps charging below `T_l`.
//!
//! **Upper limit.** Eq. (13) gates only the dissipative inflow, and lets `T` exceed `T^u`
//! through `u_t`. The sampled tank refuses any inflow beyond `T^u` (dissipation and energy
//! returned by the force part alike), storing exactly up to `T^u`: refusing energy never harms
//! passivity, and `T ≤ T^u` becomes an invariant.
//!
//! **Safe path.** A non-finite or mis-sized displacement means the interval's exchange is
//! unknown: the tank charges the worst case it had reserved (`Ledger::charged_on_fault`; by the
//! argument above this is an upper bound when the bound held) and credits nothing, not even
//! a finite dissipation of that interval (it is computed from the displacement that is
//! unknown); what sampling created is still charged. A non-finite
//! dissipation or sampling excess credits and charges nothing. A non-finite or mis-sized
//! request releases zero. In every case
//! the fault is counted, the force part is disabled for the next interval and the tick reports
//! [`TankStatus::Fault`]; `T` is never poisoned.
//!
//! # Ports
//!
//! One port, the force part's (space of dimension `D`: 6 for a Cartesian wrench/twist, `n` for
//! joint torque/velocity), seen from the robot: effort `w` (applied to the robot), flow `ẋ`.
//! Positive `wᵀẋ` is power the tank delivers to the robot.
//!
//! # Allocation
//!
//! [`SampledTank::initial_state`] allocates the held efforts once (for `Dyn`); a tick never
//! allocates and never panics.

use nalgebra::{DefaultAllocator, Dim, OVector, U1, allocator::Allocator};

use crate::bound::{AccelerationBound, DisplacementBound};
use crate::config::{Detach, TankConfig, finite};
use crate::error::TankError;
use crate::ledger::Ledger;
use crate::status::{TankStatus, TickReport};

/// The sampled energy tank law (see the module docs for the argument).
///
/// An immutable description: limits, the displacement bound and the reserve factor `κ`. The
/// state lives in [`SampledTankState`].
///
/// # Ports
///
/// See the module docs.
///
/// # Errors
///
/// [`SampledTank::try_new`]: `tank.reserve_factor` non-finite or `< 1`.
///
/// # Example
///
/// ```
/// use nalgebra::{Vector1, U1};
/// use phorce_tanks::{DisplacementBound, SampledInput, SampledTank, TankConfig, TankStatus};
///
/// let cfg = TankConfig::try_new(1e-3, 20.0, 1.0).unwrap();
/// // 1 kHz, |ẋ| <= 0.5 m/s: |Δx| <= 0.5 mm per interval.
/// let bound = DisplacementBound::from_flow_limits(Vector1::new(0.5), 1e-3).unwrap();
/// let tank = SampledTank::<U1>::try_new(cfg, bound, 2.0).unwrap();
/// let mut state = tank.initial_state();
/// let report = tank.tick(
///     &mut state,
///     &SampledInput { displacement: &Vector1::zeros(), dissipated: 0.0, sampling: 0.0, request: &Vector1::new(10.0) },
/// );
/// assert_eq!(report.status, TankStatus::Nominal);
/// assert_eq!(state.output()[0], 10.0);
/// // Over the next interval the robot moves 0.4 mm along the force: 4 mJ delivered.
/// let report = tank.tick(
///     &mut state,
///     &SampledInput { displacement: &Vector1::new(4e-4), dissipated: 0.0, sampling: 0.0, request: &Vector1::new(10.0) },
/// );
/// assert!((report.delivered - 4e-3).abs() < 1e-15);
/// assert!((state.energy() - (1.0 - 4e-3)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SampledTank<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    config: TankConfig,
    bound: DisplacementBound<D>,
    reserve_factor: f64,
    release: Release,
    measured: Option<AccelerationBound<D>>,
}

/// How the sampled tank releases the force part's request near `T_l`.
///
/// # Math
///
/// [`Release::Graded`] is the scale `s_k` of the module docs: continuous in `T`, it keeps
/// `T_k ≥ T_l` whenever the displacement bound holds. [`Release::HardSwitch`] is eq. (15) as
/// printed, sampled: `s_k = 1` if `T_k ≥ T_l`, else `0`. Its last release before depletion
/// can overdraw the tank by one interval's delivery (the force part's output is cut only
/// after `T` has crossed `T_l`), and under [`Detach::Eq12`](crate::Detach::Eq12) the
/// damping then refills the tank above `T_l` within an interval or two, so the force part
/// switches on and off at the sample rate: the chattering the module's scale removes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Release {
    /// The graded release with the worst-case reservation (the module docs).
    #[default]
    Graded,
    /// Eq. (15)'s switch: everything while `T ≥ T_l`, nothing below.
    HardSwitch,
}

impl Release {
    /// The name used in scenario files: `"graded"` or `"hard-switch"`.
    pub fn name(self) -> &'static str {
        match self {
            Release::Graded => "graded",
            Release::HardSwitch => "hard-switch",
        }
    }

    /// The release named `name` (`"graded"` or `"hard-switch"`), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "graded" => Some(Release::Graded),
            "hard-switch" => Some(Release::HardSwitch),
            _ => None,
        }
    }
}

/// One tick's input to [`SampledTank::tick`].
#[derive(Debug, Clone, Copy)]
pub struct SampledInput<'a, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// `Δx = x_k − x_{k−1}`: the port displacement over the interval that just ended (zeros on
    /// the first tick).
    pub displacement: &'a OVector<f64, D>,
    /// Energy absorbed by the dissipative terms over the interval that just ended \[J\]
    /// (e.g. `−held_work(&d_{k−1}, &Δx)`); may be negative under zero-order hold (the tank
    /// then pays what they injected).
    pub dissipated: f64,
    /// What the held efforts the tank does not gate created over the interval that just ended
    /// beyond their port work \[J\]: for a held spring `e_k = S(θ_{k+1}) − S(θ_k) − ∇S(θ_k)ᵀΔθ`
    /// (module docs), `0` for a continuous law. Charged to the tank (a negative value is not
    /// credited).
    pub sampling: f64,
    /// The force part's unscaled output for the next interval, `w_req` (for the paper's
    /// controller, `ω x_t` of eq. (14) with `α = 1`), as an effort applied to the robot.
    pub request: &'a OVector<f64, D>,
}

/// The state of a [`SampledTank`]: the energy, the effort held over the current interval, the
/// reservation, and the ledger.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledTankState<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    energy: f64,
    released: OVector<f64, D>,
    requested: OVector<f64, D>,
    reserved: f64,
    ledger: Ledger,
    last: TickReport,
    /// Detached ([`Detach::PaperFig4`] below `T_l`), latched until re-initialisation.
    detached: bool,
    /// The tank's `T_l` (for [`SampledTankState::sampling_debt`]).
    lower_limit: f64,
    /// `T_l`, lowered to `T` by sampling charges below `T_l` until inflow lifts `T` back:
    /// the level below which the force part's exchange detaches the tank (module docs).
    floor: f64,
    /// The displacement bound of the current interval (the fixed one, or the one derived from
    /// the measured flow, [`AccelerationBound`]).
    interval_bound: DisplacementBound<D>,
}

impl<D: Dim> SampledTankState<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// The tank energy `T` \[J\].
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// The tank state of the continuous form, `x_t = √(2T)` (`0` if `T ≤ 0` after an overdraw).
    pub fn x_t(&self) -> f64 {
        (2.0 * self.energy.max(0.0)).sqrt()
    }

    /// The force part's effort released for the current interval, `w_k = s_k w_req`.
    pub fn output(&self) -> &OVector<f64, D> {
        &self.released
    }

    /// The force part's request for the current interval, before scaling.
    pub fn request(&self) -> &OVector<f64, D> {
        &self.requested
    }

    /// The worst-case energy reserved for the current interval \[J\].
    pub fn reserved(&self) -> f64 {
        self.reserved
    }

    /// Whether the tank is detached ([`Detach::PaperFig4`] below `T_l`): no output, no
    /// inflow, until a fresh state is made for a new task.
    pub fn detached(&self) -> bool {
        self.detached
    }

    /// The sampling debt \[J\]: `T_l − T` while sampling charges keep `T` below `T_l`, else
    /// 0 (see the module docs, "When the tank cannot pay").
    pub fn sampling_debt(&self) -> f64 {
        if self.floor < self.lower_limit {
            (self.lower_limit - self.energy).max(0.0)
        } else {
            0.0
        }
    }

    /// The displacement bound `δ` the current interval's reservation assumes.
    pub fn interval_bound(&self) -> &DisplacementBound<D> {
        &self.interval_bound
    }

    /// Everything booked so far.
    pub fn ledger(&self) -> &Ledger {
        &self.ledger
    }

    /// The report of the last tick (default before the first).
    pub fn last_report(&self) -> &TickReport {
        &self.last
    }
}

impl<D: Dim> SampledTank<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// A sampled tank with limits `config`, displacement bound `bound` and reserve factor
    /// `κ = reserve_factor ≥ 1` (2 is a good default: the worst case can use at most half of
    /// what is left above `T_l` per interval).
    ///
    /// # Errors
    ///
    /// `tank.reserve_factor` non-finite or `< 1`.
    pub fn try_new(
        config: TankConfig,
        bound: DisplacementBound<D>,
        reserve_factor: f64,
    ) -> Result<Self, TankError> {
        let k = finite("tank.reserve_factor", reserve_factor)?;
        if k < 1.0 {
            return Err(TankError::BelowMinimum {
                field: "tank.reserve_factor",
                min: 1.0,
                value: k,
            });
        }
        Ok(Self {
            config,
            bound,
            reserve_factor: k,
            release: Release::Graded,
            measured: None,
        })
    }

    /// The same tank with the release `release` (default [`Release::Graded`]).
    pub fn with_release(mut self, release: Release) -> Self {
        self.release = release;
        self
    }

    /// The same tank deriving each interval's displacement bound from the flow measured at
    /// the tick and the acceleration bound `acceleration` ([`AccelerationBound`]); used by
    /// [`SampledTank::tick_with_flow`]. The fixed bound stays for [`SampledTank::tick`] and
    /// for the first interval.
    ///
    /// # Errors
    ///
    /// `tank.max_acceleration` with a dimension other than the port's.
    pub fn with_measured_reserve(
        mut self,
        acceleration: AccelerationBound<D>,
    ) -> Result<Self, TankError> {
        if acceleration.at_rest().len() != self.dim() {
            return Err(TankError::BelowMinimum {
                field: "tank.max_acceleration (dimension)",
                min: self.dim() as f64,
                value: acceleration.at_rest().len() as f64,
            });
        }
        self.measured = Some(acceleration);
        Ok(self)
    }

    /// The release near `T_l`.
    pub fn release(&self) -> Release {
        self.release
    }

    /// The acceleration bound of the measured reserve, if any.
    pub fn measured_reserve(&self) -> Option<&AccelerationBound<D>> {
        self.measured.as_ref()
    }

    /// The limits and initial energy.
    pub fn config(&self) -> &TankConfig {
        &self.config
    }

    /// The displacement bound.
    pub fn bound(&self) -> &DisplacementBound<D> {
        &self.bound
    }

    /// The reserve factor `κ`.
    pub fn reserve_factor(&self) -> f64 {
        self.reserve_factor
    }

    /// The dimension of the force part's port.
    pub fn dim(&self) -> usize {
        self.bound.per_axis().len()
    }

    /// A fresh state: `T = T_0`, nothing held, an empty ledger.
    ///
    /// # Allocation
    ///
    /// The held efforts (heap for `Dyn`), once.
    pub fn initial_state(&self) -> SampledTankState<D> {
        let (rows, _) = self.bound.per_axis().shape_generic();
        let detached = self.config.starts_detached();
        SampledTankState {
            energy: self.config.initial_energy(),
            released: OVector::zeros_generic(rows, U1),
            requested: OVector::zeros_generic(rows, U1),
            reserved: 0.0,
            ledger: Ledger::default(),
            last: TickReport {
                energy: self.config.initial_energy(),
                detached,
                status: if detached {
                    TankStatus::Detached
                } else {
                    TankStatus::Nominal
                },
                ..TickReport::default()
            },
            detached,
            lower_limit: self.config.lower_limit(),
            floor: self.config.lower_limit(),
            interval_bound: self.bound.clone(),
        }
    }

    /// One controller tick: book the interval that just ended, then release the force part's
    /// output for the next one (read it with [`SampledTankState::output`]).
    ///
    /// # Math
    ///
    /// See the module docs: booking, reservation, scale `s_k`, the guarantee and the safe path.
    ///
    /// # Allocation
    ///
    /// None. Never panics; mis-sized or non-finite inputs take the safe path.
    pub fn tick(&self, state: &mut SampledTankState<D>, input: &SampledInput<'_, D>) -> TickReport {
        self.tick_inner(state, input, None)
    }

    /// [`SampledTank::tick`] with the port flow `ẋ(t_k)` measured at this tick: with a
    /// measured reserve ([`SampledTank::with_measured_reserve`]) the next interval's
    /// displacement bound is `δᵢ,k = |ẋᵢ(t_k)| h + ½ aᵢ h²` ([`AccelerationBound`]) instead of
    /// the fixed one. Without a measured reserve this is [`SampledTank::tick`].
    ///
    /// # Allocation
    ///
    /// None. A non-finite or mis-sized flow takes the safe path (a fault: zero output).
    pub fn tick_with_flow(
        &self,
        state: &mut SampledTankState<D>,
        input: &SampledInput<'_, D>,
        flow: &OVector<f64, D>,
    ) -> TickReport {
        self.tick_inner(state, input, Some(flow))
    }

    fn tick_inner(
        &self,
        state: &mut SampledTankState<D>,
        input: &SampledInput<'_, D>,
        flow: Option<&OVector<f64, D>>,
    ) -> TickReport {
        let t_u = self.config.upper_limit();
        let t_l = self.config.lower_limit();
        let n = self.dim();
        let mut fault = false;
        let mut report = TickReport::default();

        // --- 1. Book the interval that just ended. -----------------------------------------
        let dx = input.displacement;
        let dx_ok = dx.len() == n && dx.iter().all(|v| v.is_finite());
        let (out, returned, charge) = if dx_ok {
            let e = state.released.dot(dx);
            report.delivered = e;
            let ratio = state.interval_bound.ratio(dx);
            if ratio > state.ledger.max_bound_ratio {
                state.ledger.max_bound_ratio = ratio;
            }
            if !state.interval_bound.admits(dx) {
                report.bound_violated = true;
                state.ledger.bound_violations += 1;
                state.ledger.overdraft.add((e - state.reserved).max(0.0));
            }
            let wanted = state.requested.dot(dx);
            if state.requested != state.released {
                state.ledger.withheld_at_lower.add(wanted - e);
            }
            (e.max(0.0), (-e).max(0.0), 0.0)
        } else {
            fault = true;
            (0.0, 0.0, state.reserved)
        };
        let q = input.dissipated;
        let (dissipation_in, injected) = if q.is_finite() {
            (q.max(0.0), (-q).max(0.0))
        } else {
            fault = true;
            (0.0, 0.0)
        };
        let e = input.sampling;
        let created = if e.is_finite() {
            e.max(0.0)
        } else {
            fault = true;
            0.0
        };
        // A displacement fault credits nothing (the interval's exchanges are unknown); the
        // charges stand.
        let offered = if dx_ok {
            dissipation_in + returned
        } else {
            0.0
        };
        let owed = injected + created;
        // A detached tank (over the whole interval just ended) stores nothing; what it is
        // offered pays for sampling first, the rest is refused.
        let (inflow, covered) = if state.detached {
            (0.0, owed.min(offered))
        } else {
            (offered, 0.0)
        };
        let refused_detached = if state.detached {
            offered - covered
        } else {
            0.0
        };
        let t_pre = state.energy + inflow - out - charge;
        // Paid down to T = 0, below T_l as a debt (module docs, "When the tank cannot pay"); a
        // tank that pays all it holds is at 0 exactly (not `t_pre − t_pre` rounded).
        let want = owed - covered;
        let have = t_pre.max(0.0);
        let (paid_from_t, t_raw) = if want < have {
            (want, t_pre - want)
        } else if have > 0.0 {
            (have, 0.0)
        } else {
            (0.0, t_pre)
        };
        let unpaid = want - paid_from_t;
        let refused = (t_raw - t_u).max(0.0).min(inflow);
        // `t_raw − refused` would round `T^u` away for an inflow beyond ~2⁵² T^u; below the
        // inflow's share `T` is `T^u` exactly.
        state.energy = if t_raw > t_u {
            t_u.max(t_raw - inflow)
        } else {
            t_raw
        };
        if dx_ok {
            state.ledger.from_dissipation.add(dissipation_in);
        }
        if injected > 0.0 {
            state.ledger.injected_by_dissipation.add(injected);
        }
        state.ledger.returned_by_force_part.add(returned);
        state.ledger.to_force_part.add(out);
        state.ledger.charged_on_fault.add(charge);
        state.ledger.charged_for_sampling.add(owed - unpaid);
        if unpaid > 0.0 {
            state.ledger.unpaid_sampling.add(unpaid);
            state.ledger.unpaid_ticks += 1;
        }
        state.ledger.refused_at_upper.add(refused);
        state.ledger.refused_detached.add(refused_detached);
        report.stored = inflow - refused;
        report.refused = refused + refused_detached;
        report.charged_on_fault = charge;
        report.charged_for_sampling = owed - unpaid;
        // Sec. III-D, Fig. 4 caption: a tank the force part's exchange left below T_l (below
        // the floor that sampling debts lowered) is detached for the task. What sampling
        // charges took below T_l lowers the floor instead (a debt, module docs), until
        // inflow lifts T back to T_l; comparing with the floor, not `T + debt` with `T_l`,
        // keeps the decision exact.
        let force_deficit = t_pre < state.floor;
        state.floor = if state.energy >= t_l {
            t_l
        } else {
            state.floor.min(state.energy)
        };
        report.unpaid_sampling = unpaid;
        report.full = refused > 0.0 || state.energy >= t_u;

        // --- 2. Release the output for the next interval. ----------------------------------
        let req = input.request;
        let req_ok = req.len() == n && req.iter().all(|v| v.is_finite());
        fault |= !req_ok;
        // The next interval's displacement bound: measured, or the fixed one.
        match (&self.measured, flow) {
            (Some(acc), Some(f)) => {
                if !acc.displacement_bound_into(f, &mut state.interval_bound) {
                    fault = true;
                    state.interval_bound.copy_from(&self.bound);
                }
            }
            _ => state.interval_bound.copy_from(&self.bound),
        }
        let available = state.energy - t_l;
        if self.config.detach() == Detach::PaperFig4 && force_deficit {
            state.detached = true;
        }
        let scale = if fault || state.detached || available.is_nan() {
            0.0
        } else if self.release == Release::HardSwitch {
            // Eq. (15): α = 1 if T ≥ T_l.
            if available >= 0.0 { 1.0 } else { 0.0 }
        } else if available <= 0.0 {
            0.0
        } else {
            let worst = state.interval_bound.worst_case_energy(req);
            let needed = self.reserve_factor * worst;
            if needed <= available {
                1.0
            } else {
                available / needed
            }
        };
        if req_ok {
            state.requested.copy_from(req);
            state.released.copy_from(req);
            state.released *= scale;
        } else {
            state.requested.fill(0.0);
            state.released.fill(0.0);
        }
        state.reserved = state.interval_bound.worst_case_energy(&state.released);

        // --- 3. Report. ---------------------------------------------------------------------
        let ledger = &mut state.ledger;
        ledger.ticks += 1;
        if fault {
            ledger.faults += 1;
        }
        let detached = state.detached;
        if ledger.ticks > 1 && ((state.last.scale > 0.0) != (scale > 0.0)) {
            ledger.switches += 1;
        }
        let depleted = scale == 0.0 && !fault && !detached;
        let limited = scale > 0.0 && scale < 1.0;
        if depleted {
            ledger.depleted_ticks += 1;
        }
        if detached {
            ledger.detached_ticks += 1;
        }
        if limited {
            ledger.limited_ticks += 1;
        }
        if report.full {
            ledger.full_ticks += 1;
        }
        report.status = if fault {
            TankStatus::Fault
        } else if report.bound_violated {
            TankStatus::Overdrawn
        } else if detached {
            TankStatus::Detached
        } else if depleted {
            TankStatus::Depleted
        } else if limited {
            TankStatus::Limited
        } else if report.full {
            TankStatus::Full
        } else {
            TankStatus::Nominal
        };
        report.energy = state.energy;
        report.detached = detached;
        report.scale = scale;
        report.reserved = state.reserved;
        state.last = report;
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DVector, Dyn, U1, U6, Vector1, Vector6};

    fn tank1(t0: f64, delta: f64, kappa: f64) -> SampledTank<U1> {
        let cfg = TankConfig::try_new(0.1, 2.0, t0).unwrap();
        let bound = DisplacementBound::try_new(Vector1::new(delta)).unwrap();
        SampledTank::try_new(cfg, bound, kappa).unwrap()
    }

    fn tick1(
        tank: &SampledTank<U1>,
        s: &mut SampledTankState<U1>,
        dx: f64,
        q: f64,
        w: f64,
    ) -> TickReport {
        tank.tick(
            s,
            &SampledInput {
                displacement: &Vector1::new(dx),
                dissipated: q,
                sampling: 0.0,
                request: &Vector1::new(w),
            },
        )
    }

    #[test]
    fn books_held_effort_times_displacement() {
        let tank = tank1(1.0, 0.01, 1.0);
        let mut s = tank.initial_state();
        tick1(&tank, &mut s, 0.0, 0.0, 5.0);
        let r = tick1(&tank, &mut s, 0.01, 0.0, 5.0);
        assert_eq!(r.delivered, 0.05);
        assert!((s.energy() - 0.95).abs() < 1e-15);
        // Moving against the held force returns energy to the tank.
        let r = tick1(&tank, &mut s, -0.01, 0.0, 5.0);
        assert_eq!(r.delivered, -0.05);
        assert!((s.energy() - 1.0).abs() < 1e-15);
        assert_eq!(s.ledger().returned_by_force_part.value(), 0.05);
    }

    #[test]
    fn scale_shrinks_to_fit_the_reservation() {
        // T − T_l = 0.9 J, worst case 100 N · 0.01 m = 1 J, κ = 2 → s = 0.9 / 2 = 0.45.
        let tank = tank1(1.0, 0.01, 2.0);
        let mut s = tank.initial_state();
        let r = tick1(&tank, &mut s, 0.0, 0.0, 100.0);
        assert_eq!(r.status, TankStatus::Limited);
        assert!((r.scale - 0.45).abs() < 1e-15);
        assert!((s.output()[0] - 45.0).abs() < 1e-12);
        assert!((r.reserved - 0.45).abs() < 1e-15);
        assert_eq!(s.request()[0], 100.0);
    }

    #[test]
    fn depleted_is_a_status_with_zero_output() {
        let tank = tank1(0.1, 0.01, 1.0);
        let mut s = tank.initial_state();
        let r = tick1(&tank, &mut s, 0.0, 0.0, 100.0);
        assert_eq!(r.status, TankStatus::Depleted);
        assert_eq!(s.output()[0], 0.0);
        assert_eq!(r.scale, 0.0);
        // Refilling by dissipation re-enables the force part.
        let r = tick1(&tank, &mut s, 0.01, 0.5, 10.0);
        assert_eq!(r.status, TankStatus::Nominal);
        assert_eq!(s.output()[0], 10.0);
        assert_eq!(s.ledger().depleted_ticks, 1);
    }

    #[test]
    fn inflow_beyond_upper_limit_is_refused_and_booked() {
        let tank = tank1(1.9, 0.01, 1.0);
        let mut s = tank.initial_state();
        tick1(&tank, &mut s, 0.0, 0.0, 0.0);
        let r = tick1(&tank, &mut s, 0.0, 0.25, 0.0);
        assert_eq!(r.status, TankStatus::Full);
        assert_eq!(s.energy(), 2.0);
        assert!((r.refused - 0.15).abs() < 1e-15);
        assert!((s.ledger().balance(1.9) - 2.0).abs() < 1e-15);
    }

    fn tick_s(
        tank: &SampledTank<U1>,
        s: &mut SampledTankState<U1>,
        (dx, q, e, w): (f64, f64, f64, f64),
    ) -> TickReport {
        tank.tick(
            s,
            &SampledInput {
                displacement: &Vector1::new(dx),
                dissipated: q,
                sampling: e,
                request: &Vector1::new(w),
            },
        )
    }

    #[test]
    fn negative_dissipation_is_recorded_and_paid() {
        let tank = tank1(1.0, 0.01, 1.0);
        let mut s = tank.initial_state();
        let r = tick1(&tank, &mut s, 0.0, -0.25, 0.0);
        assert_eq!(s.energy(), 0.75);
        assert_eq!(r.charged_for_sampling, 0.25);
        assert_eq!(s.ledger().injected_by_dissipation.value(), 0.25);
        assert_eq!(s.ledger().charged_for_sampling.value(), 0.25);
        assert_eq!(s.ledger().balance(1.0), s.energy());
    }

    /// A held spring `F_k = −K x_k` over a run of displacements, its excess over the port work
    /// computed as the controller does (storage difference plus held work) and paid by the
    /// tank: the charge is `½KΔx²` per interval (the closed form), and spring + tank is
    /// exactly passive, `Δ(S + T) = −Σ F_k Δx_k` (no damping, no force part) to round-off.
    #[test]
    fn the_held_spring_is_paid_so_spring_and_tank_are_passive() {
        let k = 2000.0;
        let storage = |x: f64| 0.5 * k * x * x;
        let tank = tank1(1.0, 0.01, 1.0);
        let mut s = tank.initial_state();
        let xs = [0.0, 0.004, 0.009, 0.011, 0.006, -0.002, -0.007, -0.003];
        let mut port_work = 0.0;
        let mut charges = 0.0;
        tick_s(&tank, &mut s, (0.0, 0.0, 0.0, 0.0));
        for w in xs.windows(2) {
            let (x0, x1) = (w[0], w[1]);
            let f = -k * x0;
            let e = storage(x1) - storage(x0) + f * (x1 - x0);
            let want = 0.5 * k * (x1 - x0) * (x1 - x0);
            assert!((e - want).abs() <= 1e-15, "{e} vs {want}");
            let r = tick_s(&tank, &mut s, (x1 - x0, 0.0, e, 0.0));
            assert_eq!((r.charged_for_sampling, r.unpaid_sampling), (e, 0.0));
            port_work += f * (x1 - x0);
            charges += want;
        }
        let d_st = storage(xs[xs.len() - 1]) - storage(xs[0]) + s.energy() - 1.0;
        assert!((d_st + port_work).abs() <= 1e-15, "{d_st} + {port_work}");
        assert!((s.ledger().charged_for_sampling.value() - charges).abs() <= 1e-15);
        assert!((s.ledger().balance(1.0) - s.energy()).abs() <= 1e-15);
        // A negative excess (a held spring that absorbed) is not credited.
        let t = s.energy();
        tick_s(&tank, &mut s, (0.0, 0.0, -0.5, 0.0));
        assert_eq!(s.energy(), t);
    }

    #[test]
    fn an_empty_tank_books_what_it_cannot_pay_and_a_debt_withholds_the_force_part() {
        // T = 0.375 J (T_l = 0.1), w = 1 N held; the interval delivers 1 · 0.0078125 J and
        // sampling created 0.5 J: the tank pays all it holds, 0.3671875 J, down to T = 0, and
        // books the remaining 0.1328125 J as unpaid; below T_l the force part is withheld.
        let tank = tank1(0.375, 0.01, 1.0);
        let mut s = tank.initial_state();
        tick_s(&tank, &mut s, (0.0, 0.0, 0.0, 1.0));
        let r = tick_s(&tank, &mut s, (0.0078125, 0.0, 0.5, 1.0));
        assert_eq!(s.energy(), 0.0);
        assert_eq!(r.charged_for_sampling, 0.3671875);
        assert_eq!(r.unpaid_sampling, 0.1328125);
        assert_eq!(
            (r.status, r.scale, s.output()[0]),
            (TankStatus::Depleted, 0.0, 0.0)
        );
        assert_eq!(s.sampling_debt(), 0.1);
        let l = s.ledger();
        assert_eq!((l.unpaid_sampling.value(), l.unpaid_ticks), (0.1328125, 1));
        assert_eq!(l.balance(0.375), s.energy());
        // Dissipation refills the tank, paying this interval's charge first: T = 0.25 J, the
        // debt is repaid and the force part is back.
        let r = tick_s(&tank, &mut s, (0.0, 0.5, 0.25, 1.0));
        assert_eq!(
            (s.energy(), r.unpaid_sampling, s.sampling_debt()),
            (0.25, 0.0, 0.0)
        );
        assert_eq!((r.status, s.output()[0]), (TankStatus::Nominal, 1.0));
    }

    #[test]
    fn a_sampling_debt_does_not_detach_the_tank() {
        // Detach reading, T(0) = T_l = 0.125 J: sampling takes 0.0625 J (the first interval
        // from rest, no damping yet): T = 0.0625 J < T_l, a debt, not a detachment; the
        // damping repays it and the force part is released again.
        let cfg = TankConfig::try_with_detach(0.125, 2.0, 0.125, Detach::PaperFig4).unwrap();
        let bound = DisplacementBound::try_new(Vector1::new(0.01)).unwrap();
        let tank = SampledTank::try_new(cfg, bound, 1.0).unwrap();
        let mut s = tank.initial_state();
        let r = tick_s(&tank, &mut s, (0.0, 0.0, 0.0625, 1.0));
        assert_eq!((s.energy(), s.sampling_debt()), (0.0625, 0.0625));
        assert_eq!((r.status, s.output()[0]), (TankStatus::Depleted, 0.0));
        assert!(!s.detached());
        let r = tick_s(&tank, &mut s, (0.0, 0.5, 0.0, 1.0));
        assert_eq!((s.energy(), s.sampling_debt()), (0.5625, 0.0));
        assert_eq!((r.status, s.output()[0]), (TankStatus::Nominal, 1.0));
        // A deficit of the force part's making still detaches: 1 N over 0.5 m (50× the
        // bound) delivers 0.5 J, T = 0.0625 J < T_l with no debt.
        tick_s(&tank, &mut s, (0.5, 0.0, 0.0, 1.0));
        assert!(s.detached());
    }

    #[test]
    fn a_detached_tank_pays_sampling_from_what_it_refuses_first() {
        // Detached at T = 0.05 J: of 0.5 J offered by the damping, 0.125 J pays for sampling
        // and 0.375 J is refused; T is untouched. Without inflow the charge comes from T.
        let tank = tank1_with(0.05, Detach::PaperFig4, Release::Graded);
        let mut s = tank.initial_state();
        let r = tick_s(&tank, &mut s, (0.01, 0.5, 0.125, 10.0));
        assert_eq!(
            (s.energy(), r.charged_for_sampling, r.refused),
            (0.05, 0.125, 0.375)
        );
        let r = tick_s(&tank, &mut s, (0.0, 0.0, 0.03125, 10.0));
        assert_eq!((r.charged_for_sampling, r.unpaid_sampling), (0.03125, 0.0));
        assert_eq!(s.energy(), 0.05 - 0.03125);
        let l = s.ledger();
        assert_eq!(l.refused_detached.value(), 0.375);
        assert_eq!(l.charged_for_sampling.value(), 0.15625);
        assert!((l.balance(0.05) - s.energy()).abs() <= 1e-15); // a few ulps of 0.5 J
    }

    /// Regression (found by issue 20's mutation tests): an inflow above ~2⁵² T^u in one tick
    /// left `T = (T + in) − refused = 0` instead of `T^u`.
    #[test]
    fn a_huge_inflow_stores_exactly_the_upper_limit() {
        let tank = tank1(1.0, 0.01, 1.0);
        let mut s = tank.initial_state();
        for q in [1e17, 2e16, f64::MAX / 4.0] {
            let r = tick1(&tank, &mut s, 0.0, q, 0.0);
            assert_eq!(s.energy(), 2.0, "inflow {q}");
            assert!(r.full && r.refused > 0.0);
        }
    }

    #[test]
    fn a_displacement_fault_credits_nothing_and_charges_what_sampling_created() {
        let tank = tank1(1.0, 0.01, 1.0);
        let mut s = tank.initial_state();
        tick1(&tank, &mut s, 0.0, 0.0, 10.0);
        // Reserved 10 · 0.01 = 0.1 J; the fault charges it, the 0.5 J of dissipation is not
        // credited, the 0.125 J sampling created is charged.
        let r = tick_s(&tank, &mut s, (f64::NAN, 0.5, 0.125, 10.0));
        assert_eq!(r.status, TankStatus::Fault);
        assert!((s.energy() - (1.0 - 0.1 - 0.125)).abs() <= 1e-15);
        assert_eq!((r.stored, s.ledger().from_dissipation.value()), (0.0, 0.0));
        // A non-finite sampling excess is a fault that charges and credits nothing of it.
        let t = s.energy();
        let r = tick_s(&tank, &mut s, (0.0, 0.0, f64::INFINITY, 10.0));
        assert_eq!((r.status, s.energy()), (TankStatus::Fault, t));
    }

    #[test]
    fn violation_is_booked_and_reported() {
        let tank = tank1(1.0, 0.01, 1.0);
        let mut s = tank.initial_state();
        tick1(&tank, &mut s, 0.0, 0.0, 10.0);
        // Moved 10 cm instead of at most 1 cm: 1 J delivered, 0.1 J reserved.
        let r = tick1(&tank, &mut s, 0.1, 0.0, 10.0);
        assert_eq!(r.status, TankStatus::Overdrawn);
        assert!(r.bound_violated);
        assert!((s.energy() - 0.0).abs() < 1e-15);
        assert!((s.ledger().overdraft.value() - 0.9).abs() < 1e-15);
        assert_eq!(s.ledger().bound_violations, 1);
        // Below T_l now: the next tick releases nothing.
        let r = tick1(&tank, &mut s, 0.0, 0.0, 10.0);
        assert_eq!(r.status, TankStatus::Depleted);
    }

    #[test]
    fn non_finite_inputs_take_the_safe_path() {
        let tank = tank1(1.0, 0.01, 1.0);
        let mut s = tank.initial_state();
        tick1(&tank, &mut s, 0.0, 0.0, 10.0);
        let reserved = s.reserved();
        assert!((reserved - 0.1).abs() < 1e-15);
        let r = tick1(&tank, &mut s, f64::NAN, 0.0, 10.0);
        assert_eq!(r.status, TankStatus::Fault);
        assert_eq!(r.charged_on_fault, reserved);
        assert!((s.energy() - 0.9).abs() < 1e-15);
        assert_eq!(s.output()[0], 0.0);
        let r = tick1(&tank, &mut s, 0.0, f64::INFINITY, 10.0);
        assert_eq!(r.status, TankStatus::Fault);
        assert!((s.energy() - 0.9).abs() < 1e-15);
        let r = tick1(&tank, &mut s, 0.0, 0.0, f64::NAN);
        assert_eq!(r.status, TankStatus::Fault);
        assert_eq!(s.output()[0], 0.0);
        assert!(s.energy().is_finite());
        assert_eq!(s.ledger().faults, 3);
        let r = tick1(&tank, &mut s, 0.0, 0.0, 10.0);
        assert_eq!(r.status, TankStatus::Nominal);
    }

    #[test]
    fn mis_sized_dyn_input_is_a_fault_not_a_panic() {
        let cfg = TankConfig::try_new(0.1, 2.0, 1.0).unwrap();
        let bound = DisplacementBound::<Dyn>::try_new(DVector::from_element(3, 0.01)).unwrap();
        let tank = SampledTank::try_new(cfg, bound, 2.0).unwrap();
        let mut s = tank.initial_state();
        let r = tank.tick(
            &mut s,
            &SampledInput {
                displacement: &DVector::zeros(2),
                dissipated: 0.0,
                sampling: 0.0,
                request: &DVector::from_element(3, 1.0),
            },
        );
        assert_eq!(r.status, TankStatus::Fault);
        let r = tank.tick(
            &mut s,
            &SampledInput {
                displacement: &DVector::zeros(3),
                dissipated: 0.0,
                sampling: 0.0,
                request: &DVector::from_element(4, 1.0),
            },
        );
        assert_eq!(r.status, TankStatus::Fault);
        assert_eq!(s.output().len(), 3);
        assert!(s.output().iter().all(|v| *v == 0.0));
    }

    fn tank1_with(t0: f64, detach: Detach, release: Release) -> SampledTank<U1> {
        let cfg = TankConfig::try_with_detach(0.1, 2.0, t0, detach).unwrap();
        let bound = DisplacementBound::try_new(Vector1::new(0.01)).unwrap();
        SampledTank::try_new(cfg, bound, 1.0)
            .unwrap()
            .with_release(release)
    }

    #[test]
    fn a_tank_started_below_the_lower_limit_stays_detached() {
        // T(0) = 0.05 J < T_l = 0.1 J under the detach reading: no output, no inflow; every
        // joule offered by the damping is refused, so T stays 0.05 J exactly.
        let tank = tank1_with(0.05, Detach::PaperFig4, Release::Graded);
        let mut s = tank.initial_state();
        assert!(s.detached());
        assert_eq!(s.last_report().status, TankStatus::Detached);
        for _ in 0..10 {
            let r = tick1(&tank, &mut s, 0.01, 0.5, 10.0);
            assert_eq!(r.status, TankStatus::Detached);
            assert!(r.detached);
            assert_eq!(s.output()[0], 0.0);
            assert_eq!(r.stored, 0.0);
        }
        assert_eq!(s.energy(), 0.05);
        let l = s.ledger();
        assert_eq!(l.refused_detached.value(), 5.0);
        assert_eq!(l.from_dissipation.value(), 5.0);
        assert_eq!(l.detached_ticks, 10);
        assert_eq!(l.depleted_ticks, 0);
        assert!((l.balance(0.05) - s.energy()).abs() < 1e-15);
    }

    #[test]
    fn falling_below_the_lower_limit_detaches_under_paper_fig4_only() {
        // T(0) = 1 J, w = 10 N held, then a 0.1 m motion (10x the bound) delivers 1 J: T = 0.
        // Then the damping offers 0.5 J per interval for three intervals.
        let run = |detach| {
            let tank = tank1_with(1.0, detach, Release::Graded);
            let mut s = tank.initial_state();
            tick1(&tank, &mut s, 0.0, 0.0, 10.0);
            let r = tick1(&tank, &mut s, 0.1, 0.0, 10.0);
            assert_eq!(r.status, TankStatus::Overdrawn);
            assert!(s.energy().abs() < 1e-15);
            let mut energies = Vec::new();
            let mut outputs = Vec::new();
            for _ in 0..3 {
                tick1(&tank, &mut s, 0.0, 0.5, 10.0);
                energies.push(s.energy());
                outputs.push(s.output()[0]);
            }
            (energies, outputs, s)
        };
        // Eq. (12): the damping refills the tank (0.5, 1.0, 1.5 J) and the force part comes
        // back in full once the reservation 10 N · 0.01 m = 0.1 J fits in T − T_l.
        let (e, w, _) = run(Detach::Eq12);
        for (got, want) in e.iter().zip([0.5, 1.0, 1.5]) {
            assert!((got - want).abs() < 1e-15);
        }
        assert_eq!(w, vec![10.0, 10.0, 10.0]);
        // The detach reading: detached at T = 0 < T_l, nothing stored, nothing released.
        let (e, w, s) = run(Detach::PaperFig4);
        for got in e {
            assert!(got.abs() < 1e-15);
        }
        assert_eq!(w, vec![0.0, 0.0, 0.0]);
        assert!(s.detached());
        assert!((s.ledger().refused_detached.value() - 1.5).abs() < 1e-15);
        assert!((s.ledger().balance(1.0) - s.energy()).abs() < 1e-15);
    }

    #[test]
    fn hard_switch_overdraws_and_chatters_where_the_graded_release_does_not() {
        // T(0) = T_l = 0.1 J. Eq. (15) keeps α = 1 at T = T_l: the hard switch releases the
        // full 10 N, the robot moves the bound's 0.01 m along it (0.1 J), T = 0 < T_l, α = 0;
        // the damping gives back 0.15 J, T = 0.15 J >= T_l, α = 1 again: on, off, on.
        let tank = tank1_with(0.1, Detach::Eq12, Release::HardSwitch);
        let mut s = tank.initial_state();
        let scales: Vec<f64> = [(0.0, 0.0), (0.01, 0.0), (0.0, 0.15), (0.01, 0.0)]
            .iter()
            .map(|&(dx, q)| tick1(&tank, &mut s, dx, q, 10.0).scale)
            .collect();
        assert_eq!(scales, vec![1.0, 0.0, 1.0, 0.0]);
        assert_eq!(s.ledger().switches, 3);
        assert!((s.energy() - 0.05).abs() < 1e-15);
        // The graded release never goes below T_l on the same motions: at T = T_l it
        // releases nothing, so nothing is delivered.
        let graded = tank1_with(0.1, Detach::Eq12, Release::Graded);
        let mut g = graded.initial_state();
        let r = tick1(&graded, &mut g, 0.0, 0.0, 10.0);
        assert_eq!((r.scale, r.status), (0.0, TankStatus::Depleted));
        tick1(&graded, &mut g, 0.01, 0.0, 10.0);
        assert_eq!(g.energy(), 0.1);
        // Under the detach reading the hard switch's first overdraw detaches for the task.
        let tank = tank1_with(0.1, Detach::PaperFig4, Release::HardSwitch);
        let mut s = tank.initial_state();
        tick1(&tank, &mut s, 0.0, 0.0, 10.0);
        let r = tick1(&tank, &mut s, 0.01, 0.0, 10.0);
        assert_eq!(r.status, TankStatus::Detached);
        let r = tick1(&tank, &mut s, 0.0, 0.15, 10.0);
        assert_eq!((r.scale, r.status), (0.0, TankStatus::Detached));
        assert!(s.energy().abs() < 1e-15);
    }

    #[test]
    fn measured_reserve_follows_the_measured_speed() {
        // h = 1 ms, a = 100 rad/s^2: δ = |v| h + ½ a h² = |v| · 1e-3 + 5e-5.
        let cfg = TankConfig::try_new(0.1, 2.0, 1.0).unwrap();
        let fixed = DisplacementBound::from_flow_limits(Vector1::new(3.0), 1e-3).unwrap();
        let acc = AccelerationBound::try_new(Vector1::new(100.0), 1e-3).unwrap();
        let tank = SampledTank::try_new(cfg, fixed, 2.0)
            .unwrap()
            .with_measured_reserve(acc)
            .unwrap();
        let mut s = tank.initial_state();
        let (dx, w) = (Vector1::zeros(), Vector1::new(100.0));
        let sin = SampledInput {
            displacement: &dx,
            dissipated: 0.0,
            sampling: 0.0,
            request: &w,
        };
        // At rest: reservation 100 · 5e-5 = 5 mJ (the fixed 3 rad/s bound would reserve 0.3 J).
        let r = tank.tick_with_flow(&mut s, &sin, &Vector1::new(0.0));
        assert!((r.reserved - 5e-3).abs() < 1e-15);
        assert_eq!(r.scale, 1.0);
        // At 4 rad/s (beyond the fixed bound): δ = 4.05e-3, reservation 0.405 J; κ = 2 needs
        // 0.81 J <= T − T_l = 0.9 J: released in full.
        let r = tank.tick_with_flow(&mut s, &sin, &Vector1::new(-4.0));
        assert!((s.interval_bound().per_axis()[0] - 4.05e-3).abs() < 1e-18);
        assert!((r.reserved - 0.405).abs() < 1e-12);
        // A 4 mrad step within it is no violation; the fixed bound (3 mrad) would count one.
        let dx = Vector1::new(-4e-3);
        let sin = SampledInput {
            displacement: &dx,
            dissipated: 0.0,
            sampling: 0.0,
            request: &w,
        };
        let r = tank.tick_with_flow(&mut s, &sin, &Vector1::new(0.0));
        assert!(!r.bound_violated);
        assert!((s.ledger().max_bound_ratio - 4e-3 / 4.05e-3).abs() < 1e-12);
        // A non-finite flow is a fault: nothing released.
        let r = tank.tick_with_flow(&mut s, &sin, &Vector1::new(f64::NAN));
        assert_eq!((r.status, r.scale), (TankStatus::Fault, 0.0));
        // An acceleration bound of another dimension is refused (Dyn ports).
        let cfg = TankConfig::try_new(0.1, 2.0, 1.0).unwrap();
        let b3 = DisplacementBound::<Dyn>::try_new(DVector::from_element(3, 0.01)).unwrap();
        let a2 = AccelerationBound::<Dyn>::try_new(DVector::zeros(2), 1e-3).unwrap();
        assert!(
            SampledTank::try_new(cfg, b3, 2.0)
                .unwrap()
                .with_measured_reserve(a2)
                .is_err()
        );
    }

    #[test]
    fn configuration_errors_name_the_field() {
        let cfg = TankConfig::try_new(0.1, 2.0, 1.0).unwrap();
        let b = DisplacementBound::<U6>::try_new(Vector6::repeat(1e-3)).unwrap();
        assert_eq!(
            SampledTank::try_new(cfg, b.clone(), 0.5)
                .unwrap_err()
                .to_string(),
            "tank.reserve_factor must be >= 1, got 0.5"
        );
        assert!(SampledTank::try_new(cfg, b, f64::NAN).is_err());
    }
}
