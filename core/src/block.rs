//! Blocks: the port-Hamiltonian form, and the general passive-block interface.
//!
//! # Math
//! An input-state-output port-Hamiltonian system (van der Schaft & Jeltsema, *Port-Hamiltonian
//! Systems Theory: An Introductory Overview*, 2014, eq. (2.53)) is
//!
//! ```text
//! ẋ = (J(x) − R(x)) ∂H/∂x + G(x) u,     y = G(x)ᵀ ∂H/∂x,     J = −Jᵀ,  R = Rᵀ ⪰ 0,
//! ```
//!
//! with the power balance `Ḣ = yᵀu − (∂H/∂x)ᵀ R (∂H/∂x) ≤ yᵀu`. [`PortHamiltonian`] is that
//! form. Blocks that are not in it (a damper with direct feedthrough, a controller, a
//! composite, a sampled block) implement the general interface [`Block`]: a storage `H(x)`,
//! dynamics, outputs and a dissipation rate `d(x, u)`, so that
//!
//! ```text
//! Ḣ = yᵀu − d(x, u)
//! ```
//!
//! holds for every correct block; the block is passive when `d ≥ 0` and `H` is bounded below.
//! Every [`PortHamiltonian`] is a [`Block`] (blanket implementation).
//!
//! # Ports
//! A block's inputs `u` and outputs `y` are the stacked values of its ports, in the order of
//! [`Block::ports`]; at a port with causality [`Causality::EffortIn`] the input is the effort
//! and the output the flow, and the reverse for [`Causality::FlowIn`]. So `yᵀu` is the total
//! power entering the block.
//!
//! # Allocation
//! Every evaluation takes a caller-owned `scratch` slice of at least [`Block::scratch_len`]
//! values and the caller's workspace (below), so that no evaluation allocates.
//!
//! # Workspaces
//! A block whose evaluation needs more than `f64` scratch (a robot's kinematics buffers, a
//! factorisation) declares a typed [`Workspace`] ([`Block::workspace`]), created once and
//! owned by the caller, in the spirit of Pinocchio's `Data` and Drake's `Context` cache: the
//! caller passes it `&mut` to the `*_in` methods ([`Block::output_in`],
//! [`Block::derivative_in`], …) and to [`Block::linear_part`], so the block itself stays an
//! immutable description (`Clone + Send + Sync`, `&self` methods, no lock, no cache on its
//! inputs). Blocks without one need nothing: the default workspace is [`Workspace::none`]
//! and every `*_in` method defaults to its plain form. A [`crate::diagram::Diagram`]'s
//! workspace holds one workspace per part and one per modulation that declares one
//! ([`crate::diagram::Modulation::modulated_with`]); a modulation may instead share a part's
//! ([`crate::diagram::Modulation::modulated_in_part`]).
//!
//! [`crate::simulation::Simulation`] creates the system's workspace once and passes it to
//! every evaluation: each integrator step ([`crate::integrators::Integrator::step`] takes
//! it), the sampled parts' events and the ledger's storages. A block that has a workspace
//! and is evaluated through a plain method (without one) must still be correct; it says in
//! its docs what that costs (the robot blocks of `phorce-dynamics` build a temporary one:
//! an allocation per call).

use core::any::Any;
use core::fmt;

use nalgebra::{DMatrixView, DMatrixViewMut, DVectorView, DVectorViewMut};

use crate::port::{Causality, PortSpec};

/// How a state component behaves in a semi-implicit (symplectic) Euler step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateKind {
    /// A momentum-like energy variable (of an inertia): updated first.
    Momentum,
    /// A displacement-like energy variable (of a spring, a tank, a position): updated second,
    /// with the new momenta.
    Displacement,
}

/// The general interface of a block with ports, storage and dissipation.
///
/// See the [module documentation](self) for the power balance every block must satisfy.
pub trait Block: Send + Sync {
    /// The block's ports, in the order in which their values are stacked in `u` and `y`.
    fn ports(&self) -> &[PortSpec];

    /// The dimension of the state `x`.
    fn state_dim(&self) -> usize;

    /// The length of the scratch slice every evaluation needs.
    fn scratch_len(&self) -> usize {
        0
    }

    /// True when the output depends directly on the input (a damper, a static gain). Such
    /// blocks may form algebraic loops, which diagrams refuse.
    fn has_feedthrough(&self) -> bool {
        false
    }

    /// The storage (energy) `H(x)` \[J\].
    fn storage(&self, x: &[f64]) -> f64;

    /// Writes the output `y` for state `x` and input `u` at time `t`.
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64], scratch: &mut [f64]);

    /// Writes the state derivative `ẋ` for state `x` and input `u` at time `t`.
    fn derivative(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64], scratch: &mut [f64]);

    /// The dissipation rate `d(x, u)` \[W\] in the power balance `Ḣ = yᵀu − d`.
    fn dissipation(&self, t: f64, x: &[f64], u: &[f64], scratch: &mut [f64]) -> f64;

    /// The kinds of the state components, for the semi-implicit Euler integrator. The default
    /// calls every component a momentum (which makes semi-implicit Euler explicit Euler).
    fn state_kinds(&self, kinds: &mut [StateKind]) {
        kinds.fill(StateKind::Momentum);
    }

    /// A discrete event at a physics-step boundary: `step` is the number of physics steps of
    /// length `h` taken so far. Sampled blocks update their discrete state here when `step`
    /// falls on their sampling instant. An event takes no time, so no energy enters through
    /// the ports during it: whatever storage it removes is dissipated (and whatever it adds
    /// is generated), which is how [`crate::simulation::Simulation`] books it. The default
    /// does nothing.
    fn sample(&self, _step: u64, _h: f64, _x: &mut [f64], _u: &[f64], _scratch: &mut [f64]) {}

    /// The sampling periods of the block's sampled parts \[s\] (empty for continuous blocks).
    /// Simulations check that each is an integer multiple of the physics step.
    fn sample_periods(&self, _periods: &mut Vec<(String, f64)>) {}

    /// A label for state component `index` (for error messages).
    fn state_label(&self, index: usize) -> String {
        format!("x[{index}]")
    }

    /// The block's energy-ledger rows (one per leaf block; composites list their parts).
    fn ledger_rows(&self, prefix: &str, rows: &mut Vec<crate::ledger::LedgerRowSpec>) {
        rows.push(crate::ledger::LedgerRowSpec {
            name: prefix.to_string(),
            ports: self.ports().to_vec(),
        });
    }

    /// Writes the storage of each ledger row (see [`Block::ledger_rows`]) into `out`, starting
    /// at `out[0]`; returns the number of rows written.
    fn storages(&self, x: &[f64], out: &mut [f64]) -> usize {
        out[0] = self.storage(x);
        1
    }

    /// Adds `weight ×` (per-port power, dissipation rate) at `(t, x, u)` into `rows`, starting
    /// at row `first`, in the order of [`Block::ledger_rows`]. Integrators call it at their
    /// quadrature points, so that the ledger integrates the supplied and dissipated energies
    /// with the integrator's own weights. Returns the number of rows written.
    fn observe(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [crate::ledger::LedgerRow],
        first: usize,
    ) -> usize {
        let ny: usize = self.ports().iter().map(|p| p.dim).sum();
        let (y, rest) = scratch.split_at_mut(ny);
        self.output(t, x, u, y, rest);
        self.observe_outputs(t, x, u, y, weight, rest, rows, first)
    }

    /// As [`Block::observe`], with the block's outputs `y` at `(t, x, u)` already known (a
    /// diagram has them from resolving its interconnection): books `weight ×` the per-port
    /// power `yₚᵀuₚ` and the dissipation rate without evaluating the outputs again. A block
    /// that overrides [`Block::observe`] overrides this too (the diagram does, and observes
    /// its parts). Returns the number of rows written.
    fn observe_outputs(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        y: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [crate::ledger::LedgerRow],
        first: usize,
    ) -> usize {
        book_port_powers(self.ports(), u, y, weight, &mut rows[first]);
        rows[first].dissipated += weight * self.dissipation(t, x, u, scratch);
        1
    }

    /// Whether the block declares a stiff linear part ([`Block::linear_part`]); `false` (the
    /// default) means "none": an IMEX integrator ([`crate::integrators::Imex`]) then treats
    /// the whole block explicitly.
    fn has_linear_part(&self) -> bool {
        false
    }

    /// The length of the scratch slice [`Block::linear_part`] needs (0 by default).
    fn linear_scratch_len(&self) -> usize {
        0
    }

    /// Writes the block's stiff linear part at `(t, x)` into `part` (whose matrices the caller
    /// has zeroed): the Jacobians of the part of its dynamics and outputs that an IMEX
    /// integrator takes implicitly, and the Hessian of its storage in which that part is
    /// passive (see [`LinearPart`]). Called only when [`Block::has_linear_part`] is true; the
    /// default writes nothing. `scratch` holds at least [`Block::linear_scratch_len`] values.
    ///
    /// A block that declares a linear part declares all of its dissipation in it: an IMEX
    /// integrator books that block's dissipation from the implicit substeps.
    ///
    /// `ws` is the caller's workspace from [`Block::workspace`] (a block that needs none
    /// ignores it; one given a workspace that is not its own evaluates in a temporary one).
    fn linear_part(
        &self,
        _t: f64,
        _x: &[f64],
        _part: LinearPart<'_>,
        _scratch: &mut [f64],
        _ws: &mut Workspace,
    ) {
    }

    /// [`Block::linear_part`] for a caller that reads only `A` and `Q` (a linearisation that
    /// needs no input columns; [`crate::integrators::Imex`] reads `B` too, and calls
    /// [`Block::linear_part`]): writes `A` and `Q` (zeroed by the caller) as
    /// [`Block::linear_part`] does, and uses `B`, `C` and `D` as scratch (their values on
    /// entry and on return are unspecified). The default zeroes `B`, `C`, `D` and writes the
    /// whole part; a diagram skips the columns of its exported inputs, which only `B` and `D`
    /// need, and leaves `B`, `C`, `D` untouched.
    fn linear_state_part(
        &self,
        t: f64,
        x: &[f64],
        part: LinearPart<'_>,
        scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        part.b.fill(0.0);
        part.c.fill(0.0);
        part.d.fill(0.0);
        self.linear_part(t, x, part, scratch, ws);
    }

    /// Marks, for each of the block's ledger rows ([`Block::ledger_rows`]) from `flags[0]`,
    /// whether it belongs to a block that declares a linear part; returns the number of rows
    /// written. The default marks its one row with [`Block::has_linear_part`]; a diagram
    /// marks its parts' rows.
    fn linear_rows(&self, flags: &mut [bool]) -> usize {
        flags[0] = self.has_linear_part();
        1
    }

    /// Sets `rows[i]` to `true` for each state `i` whose rate the declared linear part gives
    /// exactly, for every state and input: `ẋ_i = (A x)_i` with row `i` of `B` zero (a
    /// position whose rate is a velocity of the same block, `q̇ = v`); leaves the other
    /// entries as they are. The default marks none, which is always correct.
    ///
    /// # Math
    /// In a diagram such a row stays exact (its rate reads no input), so the remainder
    /// `f_B = f − f₀ − L(x − x₀)` of an IMEX splitting ([`crate::integrators::Imex`]) is zero
    /// in it identically. The integrator's explicit kick then holds the row instead of
    /// integrating the round-off of that difference: positions stay the same to the bit over
    /// the kick's stages, which is what lets a workspace reuse what it computed at them
    /// (a robot's placements and articulated inertias).
    fn exact_linear_rows(&self, _rows: &mut [bool]) {}

    /// Whether the declared linear part ([`Block::linear_part`]) is the same at every
    /// `(t, x)` (a spring, a damper, a rotor); `false` (the default) is always correct.
    ///
    /// A diagram keeps, from one composition of its linear part to the next, the unit
    /// columns whose propagation meets only parts with constant outputs
    /// ([`Block::linear_output_is_constant`]) and no two-port element between declaring parts
    /// (a transformer or gyrator, whose modulus may depend on the state; see
    /// [`crate::diagram::Diagram`]), and with them the rows of such a column that the parts
    /// with a constant linear part write; the result is the same bit for bit.
    fn linear_part_is_constant(&self) -> bool {
        false
    }

    /// Whether the outputs of the declared linear part, its `C` and `D`
    /// ([`Block::linear_part`]), are the same at every `(t, x)`, while `A`, `B` and `Q` may
    /// change (a rigid body: `δy = δv` at its ports, `δv̇ = M(q)⁻¹ δτ`). The default is
    /// [`Block::linear_part_is_constant`], which is always correct.
    ///
    /// A unit column's propagation through a diagram reads its parts' `C` and `D` only, so
    /// a column that meets only parts with constant outputs (and no two-port element
    /// between declaring parts) propagates to the same inputs at every `(t, x)`: the
    /// diagram keeps them, and recomputes only the `A e + B u` of the parts whose linear
    /// part is not constant. The result is the same bit for bit.
    fn linear_output_is_constant(&self) -> bool {
        self.linear_part_is_constant()
    }

    /// [`Block::derivative`] and [`Block::observe`] at the same `(t, x, u)` in one call, for
    /// integrators that book the ledger at their stages: the same values as the two calls
    /// one after the other (the default), but a composite evaluates its interconnection
    /// (moduli, block inputs) once instead of twice. `scratch` holds at least
    /// [`observe_scratch_len`] values. Returns the number of rows written.
    fn derivative_observed(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [crate::ledger::LedgerRow],
        first: usize,
    ) -> usize {
        self.derivative(t, x, u, dx, scratch);
        self.observe(t, x, u, weight, scratch, rows, first)
    }

    /// The block's workspace for the `*_in` methods, created once per caller (see the
    /// [module docs](self#workspaces)). The default, for blocks that need none, is
    /// [`Workspace::none`] (which allocates nothing).
    ///
    /// # Allocation
    /// Allocates the workspace; call it once, outside the hot loop.
    fn workspace(&self) -> Workspace {
        Workspace::none()
    }

    /// [`Block::storage`] with the caller's workspace `ws` (from [`Block::workspace`]).
    /// Defaults to [`Block::storage`].
    fn storage_in(&self, x: &[f64], _ws: &mut Workspace) -> f64 {
        self.storage(x)
    }

    /// [`Block::output`] with the caller's workspace. Defaults to [`Block::output`].
    fn output_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        y: &mut [f64],
        scratch: &mut [f64],
        _ws: &mut Workspace,
    ) {
        self.output(t, x, u, y, scratch);
    }

    /// [`Block::derivative`] with the caller's workspace. Defaults to [`Block::derivative`].
    fn derivative_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        scratch: &mut [f64],
        _ws: &mut Workspace,
    ) {
        self.derivative(t, x, u, dx, scratch);
    }

    /// [`Block::dissipation`] with the caller's workspace. Defaults to
    /// [`Block::dissipation`].
    fn dissipation_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        scratch: &mut [f64],
        _ws: &mut Workspace,
    ) -> f64 {
        self.dissipation(t, x, u, scratch)
    }

    /// [`Block::sample`] with the caller's workspace. Defaults to [`Block::sample`].
    fn sample_in(
        &self,
        step: u64,
        h: f64,
        x: &mut [f64],
        u: &[f64],
        scratch: &mut [f64],
        _ws: &mut Workspace,
    ) {
        self.sample(step, h, x, u, scratch);
    }

    /// [`Block::storages`] with the caller's workspace. Without one ([`Workspace::is_none`])
    /// this is [`Block::storages`]; with one, the single row [`Block::storage_in`] (a block
    /// with a workspace and several rows overrides this).
    fn storages_in(&self, x: &[f64], out: &mut [f64], ws: &mut Workspace) -> usize {
        if ws.is_none() {
            return self.storages(x, out);
        }
        out[0] = self.storage_in(x, ws);
        1
    }

    /// [`Block::observe_outputs`] with the caller's workspace. Without one this is
    /// [`Block::observe_outputs`]; with one, the same per-port booking with
    /// [`Block::dissipation_in`].
    fn observe_outputs_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        y: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [crate::ledger::LedgerRow],
        first: usize,
        ws: &mut Workspace,
    ) -> usize {
        if ws.is_none() {
            return self.observe_outputs(t, x, u, y, weight, scratch, rows, first);
        }
        book_port_powers(self.ports(), u, y, weight, &mut rows[first]);
        rows[first].dissipated += weight * self.dissipation_in(t, x, u, scratch, ws);
        1
    }

    /// [`Block::observe`] with the caller's workspace. Without one this is
    /// [`Block::observe`]; with one, [`Block::output_in`] then
    /// [`Block::observe_outputs_in`].
    fn observe_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [crate::ledger::LedgerRow],
        first: usize,
        ws: &mut Workspace,
    ) -> usize {
        if ws.is_none() {
            return self.observe(t, x, u, weight, scratch, rows, first);
        }
        let ny = port_values_len(self.ports());
        let (y, rest) = scratch.split_at_mut(ny);
        self.output_in(t, x, u, y, rest, ws);
        self.observe_outputs_in(t, x, u, y, weight, rest, rows, first, ws)
    }

    /// [`Block::derivative_observed`] with the caller's workspace. Without one this is
    /// [`Block::derivative_observed`]; with one, [`Block::derivative_in`] then
    /// [`Block::observe_in`].
    fn derivative_observed_in(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        weight: f64,
        scratch: &mut [f64],
        rows: &mut [crate::ledger::LedgerRow],
        first: usize,
        ws: &mut Workspace,
    ) -> usize {
        if ws.is_none() {
            return self.derivative_observed(t, x, u, dx, weight, scratch, rows, first);
        }
        self.derivative_in(t, x, u, dx, scratch, ws);
        self.observe_in(t, x, u, weight, scratch, rows, first, ws)
    }
}

/// Adds `weight ×` each port's power `yₚᵀuₚ` into `row.supplied` (ports in the order of
/// `ports`).
fn book_port_powers(
    ports: &[PortSpec],
    u: &[f64],
    y: &[f64],
    weight: f64,
    row: &mut crate::ledger::LedgerRow,
) {
    for (k, (off, p)) in port_offsets(ports).enumerate() {
        let pw: f64 = (off..off + p.dim).map(|i| y[i] * u[i]).sum();
        row.supplied[k] += weight * pw;
    }
}

/// A block's typed workspace (see the [module docs](self#workspaces)): what one evaluation of
/// the block needs beyond `f64` scratch, created once by [`Block::workspace`] and owned by the
/// caller, who passes it `&mut` to the block's `*_in` methods. One workspace per caller (per
/// thread, per simulation): a block shared by two simulations has two workspaces.
///
/// It is `Send` (it can move to the thread that evaluates) and needs no `Sync`: it is only
/// ever used through `&mut`. The block recovers its own type with [`Workspace::get_mut`]; a block given a workspace
/// that is not its own (another block's, or [`Workspace::none`]) must still evaluate
/// correctly (for example in a temporary workspace of its own) and documents what that costs.
#[derive(Default)]
pub struct Workspace(Option<Box<dyn Any + Send>>);

impl Workspace {
    /// No workspace (the default of [`Block::workspace`]); allocates nothing.
    pub const fn none() -> Self {
        Self(None)
    }

    /// A workspace holding `data`.
    pub fn new<T: Any + Send>(data: T) -> Self {
        Self(Some(Box::new(data)))
    }

    /// True when the workspace holds nothing.
    pub fn is_none(&self) -> bool {
        self.0.is_none()
    }

    /// The data, when it has type `T`.
    pub fn get_mut<T: Any>(&mut self) -> Option<&mut T> {
        self.0.as_mut().and_then(|b| b.downcast_mut::<T>())
    }
}

impl fmt::Debug for Workspace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            None => f.write_str("Workspace(none)"),
            Some(_) => f.write_str("Workspace(..)"),
        }
    }
}

/// The number of values of all ports of a list (the length of `u` and of `y`).
pub fn port_values_len(ports: &[PortSpec]) -> usize {
    ports.iter().map(|p| p.dim).sum()
}

/// The scratch a block needs for [`Block::observe`] in addition to its own scratch.
pub fn observe_scratch_len(block: &dyn Block) -> usize {
    port_values_len(block.ports()) + block.scratch_len()
}

/// A block's stiff linear part, written by [`Block::linear_part`] into caller-owned,
/// column-major, zeroed storage (`nx` the block's state dimension, `nu` the number of its
/// port values).
///
/// # Math
/// Near the state `x₀` at which it is declared, the stiff part of the block reads
///
/// ```text
/// δẋ = A δx + B δu,     δy = C δx + D δu,
/// ```
///
/// the Jacobians of the block's derivative and output restricted to what it calls stiff (a
/// rigid body declares its inertia with `M(q₀)` frozen and leaves gravity and Coriolis
/// terms out, a joint spring its stiffness and damping). `Q` is the Hessian of a quadratic
/// storage `½xᵀQx` in which that linear part is passive (`Ḣ ≤ yᵀu`): for a linear
/// port-Hamiltonian block `A = (J − R)Q`, `B = G`, `C = GᵀQ` (van der Schaft & Jeltsema
/// 2014, eq. (2.53)); a resistive block has `nx = 0` and only `D`. The IMEX integrator
/// composes the parts of a diagram through its (frozen) Dirac structure into the closed-loop
/// `L` and books the dissipation of the implicit substeps in that storage.
pub struct LinearPart<'a> {
    /// `A` (`nx × nx`).
    pub a: &'a mut [f64],
    /// `B` (`nx × nu`).
    pub b: &'a mut [f64],
    /// `C` (`nu × nx`).
    pub c: &'a mut [f64],
    /// `D` (`nu × nu`).
    pub d: &'a mut [f64],
    /// `Q` (`nx × nx`), symmetric positive semi-definite.
    pub q: &'a mut [f64],
}

impl LinearPart<'_> {
    /// The number of values a linear part of a block with `nx` states and `nu` port values
    /// takes: `2nx² + 2 nx nu + nu²`.
    pub fn len(nx: usize, nu: usize) -> usize {
        2 * nx * nx + 2 * nx * nu + nu * nu
    }

    /// Splits `buf` (at least [`LinearPart::len`] values) into the five matrices.
    pub fn split(buf: &mut [f64], nx: usize, nu: usize) -> LinearPart<'_> {
        let (a, rest) = buf.split_at_mut(nx * nx);
        let (b, rest) = rest.split_at_mut(nx * nu);
        let (c, rest) = rest.split_at_mut(nu * nx);
        let (d, rest) = rest.split_at_mut(nu * nu);
        let (q, _) = rest.split_at_mut(nx * nx);
        LinearPart { a, b, c, d, q }
    }
}

/// A block in input-state-output port-Hamiltonian form (see the [module docs](self)).
///
/// Matrices are written into caller-owned column-major views: `J` and `R` are
/// `state_dim × state_dim`, `G` is `state_dim × input_dim`, where `input_dim` is the sum of
/// the port dimensions.
///
/// # Example
/// A harmonic oscillator with mass `m` and stiffness `k`, state `(q, p)`,
/// `H = p²/2m + kq²/2`, driven by a force:
///
/// ```
/// use nalgebra::{DMatrixViewMut, DVectorViewMut, DVectorView};
/// use phorce_core::block::{Block, PortHamiltonian};
/// use phorce_core::port::{Causality, PortSpec, Scalar};
///
/// struct Oscillator { m: f64, k: f64, ports: Vec<PortSpec> }
/// impl PortHamiltonian for Oscillator {
///     fn ports(&self) -> &[PortSpec] { &self.ports }
///     fn state_dim(&self) -> usize { 2 }
///     fn hamiltonian(&self, x: &[f64]) -> f64 { x[1] * x[1] / (2.0 * self.m) + 0.5 * self.k * x[0] * x[0] }
///     fn gradient(&self, x: &[f64], mut dh: DVectorViewMut<'_, f64>) {
///         dh[0] = self.k * x[0];
///         dh[1] = x[1] / self.m;
///     }
///     fn structure(&self, _x: &[f64], mut j: DMatrixViewMut<'_, f64>) {
///         j.fill(0.0); j[(0, 1)] = 1.0; j[(1, 0)] = -1.0;
///     }
///     fn dissipation_matrix(&self, _x: &[f64], mut r: DMatrixViewMut<'_, f64>) { r.fill(0.0); }
///     fn input_matrix(&self, _x: &[f64], mut g: DMatrixViewMut<'_, f64>) {
///         g.fill(0.0); g[(1, 0)] = 1.0;
///     }
/// }
/// let osc = Oscillator { m: 2.0, k: 8.0, ports: vec![PortSpec::of::<Scalar>("force", 1, Causality::EffortIn)] };
/// let mut scratch = vec![0.0; osc.scratch_len()];
/// let mut dx = [0.0; 2];
/// osc.derivative(0.0, &[0.5, 1.0], &[3.0], &mut dx, &mut scratch);
/// assert_eq!(dx, [0.5, -4.0 + 3.0]);
/// ```
pub trait PortHamiltonian: Send + Sync {
    /// The block's ports (see [`Block::ports`]).
    fn ports(&self) -> &[PortSpec];

    /// The dimension of the state `x`.
    fn state_dim(&self) -> usize;

    /// The Hamiltonian `H(x)` \[J\].
    fn hamiltonian(&self, x: &[f64]) -> f64;

    /// Writes `∂H/∂x` into `dh`.
    fn gradient(&self, x: &[f64], dh: DVectorViewMut<'_, f64>);

    /// Writes the skew-symmetric interconnection matrix `J(x)`.
    fn structure(&self, x: &[f64], j: DMatrixViewMut<'_, f64>);

    /// Writes the symmetric positive semi-definite dissipation matrix `R(x)`.
    fn dissipation_matrix(&self, x: &[f64], r: DMatrixViewMut<'_, f64>);

    /// Writes the input matrix `G(x)`.
    fn input_matrix(&self, x: &[f64], g: DMatrixViewMut<'_, f64>);

    /// The kinds of the state components (see [`Block::state_kinds`]).
    fn state_kinds(&self, kinds: &mut [StateKind]) {
        kinds.fill(StateKind::Momentum);
    }

    /// Whether the block is linear (constant `J`, `R`, `G` and a quadratic `H = ½xᵀQx`), so
    /// that its whole dynamics is a stiff linear part an IMEX integrator may take implicitly
    /// ([`Block::linear_part`]). `false` by default.
    fn is_linear(&self) -> bool {
        false
    }

    /// Writes the Hessian `Q` of the storage (used when [`PortHamiltonian::is_linear`]);
    /// the default writes zeros.
    fn hessian(&self, _x: &[f64], mut q: DMatrixViewMut<'_, f64>) {
        q.fill(0.0);
    }
}

/// Splits a port-Hamiltonian block's scratch into `∇H`, `J`, `R`, `G`.
fn ph_parts(nx: usize, nu: usize, scratch: &mut [f64]) -> PhParts<'_> {
    let (dh, rest) = scratch.split_at_mut(nx);
    let (j, rest) = rest.split_at_mut(nx * nx);
    let (r, rest) = rest.split_at_mut(nx * nx);
    let (g, _) = rest.split_at_mut(nx * nu);
    PhParts { dh, j, r, g }
}

struct PhParts<'a> {
    dh: &'a mut [f64],
    j: &'a mut [f64],
    r: &'a mut [f64],
    g: &'a mut [f64],
}

fn ph_input_dim<P: PortHamiltonian + ?Sized>(p: &P) -> usize {
    port_values_len(p.ports())
}

impl<P: PortHamiltonian> Block for P {
    fn ports(&self) -> &[PortSpec] {
        PortHamiltonian::ports(self)
    }

    fn state_dim(&self) -> usize {
        PortHamiltonian::state_dim(self)
    }

    fn scratch_len(&self) -> usize {
        let nx = PortHamiltonian::state_dim(self);
        let nu = ph_input_dim(self);
        nx + 2 * nx * nx + nx * nu
    }

    fn storage(&self, x: &[f64]) -> f64 {
        self.hamiltonian(x)
    }

    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        let nx = PortHamiltonian::state_dim(self);
        let nu = ph_input_dim(self);
        let s = ph_parts(nx, nu, scratch);
        self.gradient(x, DVectorViewMut::from_slice(s.dh, nx));
        self.input_matrix(x, DMatrixViewMut::from_slice(s.g, nx, nu));
        let g = DMatrixView::from_slice(s.g, nx, nu);
        let dh = DVectorView::from_slice(s.dh, nx);
        let mut yv = DVectorViewMut::from_slice(y, nu);
        // y = Gᵀ ∂H/∂x
        yv.gemv_tr(1.0, &g, &dh, 0.0);
    }

    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64], scratch: &mut [f64]) {
        let nx = PortHamiltonian::state_dim(self);
        let nu = ph_input_dim(self);
        let s = ph_parts(nx, nu, scratch);
        self.gradient(x, DVectorViewMut::from_slice(s.dh, nx));
        self.structure(x, DMatrixViewMut::from_slice(s.j, nx, nx));
        self.dissipation_matrix(x, DMatrixViewMut::from_slice(s.r, nx, nx));
        self.input_matrix(x, DMatrixViewMut::from_slice(s.g, nx, nu));
        // J − R, in place in the J buffer.
        for (jv, rv) in s.j.iter_mut().zip(s.r.iter()) {
            *jv -= *rv;
        }
        let a = DMatrixView::from_slice(s.j, nx, nx);
        let g = DMatrixView::from_slice(s.g, nx, nu);
        let dh = DVectorView::from_slice(s.dh, nx);
        let uv = DVectorView::from_slice(u, nu);
        let mut dxv = DVectorViewMut::from_slice(dx, nx);
        // ẋ = (J − R) ∂H/∂x + G u
        dxv.gemv(1.0, &a, &dh, 0.0);
        dxv.gemv(1.0, &g, &uv, 1.0);
    }

    fn dissipation(&self, _t: f64, x: &[f64], _u: &[f64], scratch: &mut [f64]) -> f64 {
        let nx = PortHamiltonian::state_dim(self);
        let nu = ph_input_dim(self);
        let s = ph_parts(nx, nu, scratch);
        self.gradient(x, DVectorViewMut::from_slice(s.dh, nx));
        self.dissipation_matrix(x, DMatrixViewMut::from_slice(s.r, nx, nx));
        let r = DMatrixView::from_slice(s.r, nx, nx);
        let dh = DVectorView::from_slice(s.dh, nx);
        // (∂H/∂x)ᵀ R (∂H/∂x)
        let mut acc = 0.0;
        for jc in 0..nx {
            let mut col = 0.0;
            for i in 0..nx {
                col += r[(i, jc)] * dh[i];
            }
            acc += dh[jc] * col;
        }
        acc
    }

    fn state_kinds(&self, kinds: &mut [StateKind]) {
        PortHamiltonian::state_kinds(self, kinds);
    }

    fn has_linear_part(&self) -> bool {
        self.is_linear()
    }

    fn linear_scratch_len(&self) -> usize {
        Block::scratch_len(self)
    }

    fn linear_part(
        &self,
        _t: f64,
        x: &[f64],
        part: LinearPart<'_>,
        scratch: &mut [f64],
        _ws: &mut Workspace,
    ) {
        let nx = PortHamiltonian::state_dim(self);
        let nu = ph_input_dim(self);
        let s = ph_parts(nx, nu, scratch);
        self.hessian(x, DMatrixViewMut::from_slice(part.q, nx, nx));
        self.structure(x, DMatrixViewMut::from_slice(s.j, nx, nx));
        self.dissipation_matrix(x, DMatrixViewMut::from_slice(s.r, nx, nx));
        self.input_matrix(x, DMatrixViewMut::from_slice(part.b, nx, nu));
        for (jv, rv) in s.j.iter_mut().zip(s.r.iter()) {
            *jv -= *rv;
        }
        // A = (J − R)Q, C = GᵀQ (B = G is written above, D = 0), column-major, by loops:
        // nalgebra's dynamic-size `gemm` packs its operands into a heap buffer.
        for c in 0..nx {
            let qc = &part.q[c * nx..(c + 1) * nx];
            for r in 0..nx {
                part.a[c * nx + r] = (0..nx).map(|k| s.j[k * nx + r] * qc[k]).sum();
            }
            for r in 0..nu {
                part.c[c * nu + r] = (0..nx).map(|k| part.b[r * nx + k] * qc[k]).sum();
            }
        }
    }
}

/// The offsets of each port's values in the stacked `u`/`y` vectors.
pub fn port_offsets(ports: &[PortSpec]) -> impl Iterator<Item = (usize, &PortSpec)> + '_ {
    ports.iter().scan(0usize, |off, p| {
        let start = *off;
        *off += p.dim;
        Some((start, p))
    })
}

/// Describes a block's ports for error messages: `name (space, dim, causality)`.
pub fn describe_ports(ports: &[PortSpec]) -> String {
    if ports.is_empty() {
        return "none".into();
    }
    ports
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let c = match p.causality {
                Causality::EffortIn => "effort in",
                Causality::FlowIn => "flow in",
            };
            format!("#{i} `{}` ({}, {}, {c})", p.name, p.space, p.dim)
        })
        .collect::<Vec<_>>()
        .join(", ")
}
