//! The IMEX Strang splitting: the stiff linear part implicit (L-stable SDIRK2), the rest by an
//! explicit kick ([`Kick`]: Heun's method by default, or RK4).

use crate::block::{Block, LinearPart, Workspace, port_values_len};
use crate::error::CoreError;
use crate::ledger::{EnergyLedger, LedgerRow};

use core::num::NonZeroUsize;

use super::sparse_lu::SparseLu;
use super::structure::{RowPlan, Structure};
use super::{Integrator, Kick, Rk4};

/// `γ = 1 − 1/√2` of the two-stage L-stable SDIRK (Alexander 1977).
const GAMMA: f64 = 1.0 - core::f64::consts::FRAC_1_SQRT_2;

/// A Strang splitting `A(h/2) B(h) A(h/2)` of a block's vector field into the stiff linear
/// part its blocks declare ([`Block::linear_part`]) and the rest.
///
/// # Math
/// At the step's start `x₀` the system's declared linear part gives the closed-loop Jacobian
/// `L` (for a diagram, its parts' declarations composed through its Dirac structure frozen at
/// `x₀`, see [`crate::diagram::Diagram`]) and the storage Hessian `Q`; with `f₀ ≈ f(x₀)`
/// (below) the field is split exactly, `f = f_A + f_B`,
///
/// ```text
/// f_A(x) = f₀ + L(x − x₀),     f_B(x) = f(x) − f₀ − L(x − x₀),
/// ```
///
/// both frozen over the step. The split is exact for any `f₀`: `f₀ = f(x₀)` at the first
/// step (and whenever a step does not start where the last one ended, or has another size);
/// otherwise it is carried from the last step's kick, whose final stage evaluated the field
/// at `x_lin` (that stage's state: the step's positions, the velocities of the kick's
/// previous slope) with the inputs `u'` it was given: `f₀ = f(x_lin, u') + L(x₀ − x_lin) + B(u − u')`, the field's
/// first-order expansion about that point with the linear part's `B` for the new inputs
/// (exact for inputs that enter linearly, as a motor's torque does), which saves the
/// step's one evaluation at a new configuration. `f_B` keeps its Jacobian `∂f − L`, so the
/// kick's stability does not change; its value grows by the expansion's remainder,
/// `O(|x₀ − x_lin|²)` (paper-sim-a at 1 ms with the RK4 kick, `tests/imex.rs`: 1.846 µm and
/// 1.016 mN from RK4 at 50 µs against 1.851 µm and 1.018 mN with `f(x₀)` evaluated).
///
/// `A` is affine: the stiff linear dynamics driven by everything else held at its value at
/// `x₀` (`f₀`; for the flexible-joint robot: joint springs and dampers
/// between rotors and links with `M(q₀)` frozen, driven by the held motor torque and the
/// links' gravity, Coriolis and contact torques at `x₀`); it is solved by the two-stage,
/// stiffly accurate, L-stable SDIRK of order 2 (Alexander, "Diagonally implicit Runge–Kutta
/// methods for stiff O.D.E.'s", *SIAM J. Numer. Anal.* 14, 1977; Hairer & Wanner, *Solving
/// ODEs II*, sec. IV.6), `γ = 1 − 1/√2`, whose two stages share one LU factorisation of
/// `I − (h/2)γL`, used by both half-steps. `B` is the
/// remainder, small where `L` is the true stiff Jacobian (the change of the non-stiff forces
/// over the step); it is integrated by one step of an explicit Runge–Kutta method, the kick
/// ([`Kick`]: Heun's second-order method by default, two field evaluations; classical RK4,
/// four, with [`Imex::with_kick`]). Strang splitting is
/// second order (Strang, "On the construction and comparison of difference schemes", *SIAM
/// J. Numer. Anal.* 5, 1968; Hairer, Lubich & Wanner, *Geometric Numerical Integration*,
/// 2006, sec. II.5), and so is the step.
///
/// In the rows that the blocks declare exact ([`Block::exact_linear_rows`]: positions whose
/// rate is a velocity, `q̇ = v`), `f_B` is zero identically; the kick holds them rather than
/// integrate the round-off of `f − f₀ − Lδ`, so its stages see one configuration, bit
/// for bit, and a workspace keyed on it reuses what it computed at the first stage (a
/// robot's placements, articulated inertias and contact Jacobian).
///
/// A static equilibrium (`f(x₀) = 0`) is an exact fixed point: every increment is computed
/// relative to `x₀`, `A`'s right-hand sides vanish and `B`'s stages see `f(x₀) − f₀ = 0`, so
/// the step returns `x₀` bit for bit (and its last stage is `x₀`, so the carried `f₀` is
/// `f(x₀)` again). For a linear system whose whole field is declared,
/// `f_B = 0` and the step is SDIRK2 with steps `h/2`: L-stable (`R(z) → 0` as `z → −∞`).
///
/// # Books
/// `A` is passive in `S(x) = ½xᵀQx` and is driven by the constant `c = f₀ − Lx₀`, whose
/// work over a substep is booked by the method's own quadrature `W = Δt Σᵢ bᵢ Yᵢᵀ Q c`
/// (`b = (1 − γ, γ)`, the stages `Yᵢ`). The substep's dissipation is booked as
/// `W − ΔS`, exact to round-off: the physical dissipation of the linear part plus the
/// method's numerical dissipation, which is not negative because SDIRK2 with `γ ≥ 1/4` is
/// algebraically stable (Burrage & Butcher, *SIAM J. Numer. Anal.* 16, 1979). It goes to the
/// ledger rows of the blocks that declare a linear part, in proportion to the dissipation
/// their rows show at the kick's stages (all to the first such row when those are zero).
/// The ports' supplied powers and the dissipation of the other blocks are booked at the
/// kick's stages with the kick's weights (the stages sit at the step's midpoint positions:
/// a quadrature of second order at least). The ledger's residual is then the splitting
/// error, not the implicit part's. A step that starts where the last one ended, with the
/// same `Q`, takes its starting storage from that step's end (the same sum, bit for bit).
///
/// A system that declares no linear part is integrated by [`Rk4`].
///
/// By default `L`, `Q` and the factorisation are formed at every step; [`Imex::with_reuse`]
/// forms them every `k` steps and reuses them in between (the split stays exact, see there).
///
/// # Sparsity
/// The structure of `L` (and of `Q`) is the union of the nonzeros seen at the steps so far:
/// an entry that is zero at one state (a coupling of `M(q)⁻¹` at a symmetric pose) stays in
/// it. The LU is sparse over that structure (see `sparse_lu.rs`: a Markowitz order chosen
/// once per structure, static pivots that pass a threshold test, the dense partial-pivoting
/// LU when one does not); for the flexible-joint robot it eliminates the positions, rotor
/// angles, spring deflections and rotor velocities without fill and leaves a dense block on
/// the link velocities. The kick's `L δ`, `c = f₀ − L x₀`, `Q c` and the storages run over
/// the structures' nonzeros. The field is read through [`Block::linear_part`], whose `B`
/// moves a carried `f₀` to the step's inputs (`C` and `D` are scratch).
///
/// # Errors
/// [`CoreError::SingularMatrix`] when `I − (h/2)γL` is singular (a declared part that is not
/// passive).
///
/// # Allocation
/// Buffers are sized by [`Integrator::prepare`]; the system's workspace is the caller's
/// ([`Integrator::step`]), passed to the derivatives, the kick's observations and the linear
/// part; a step allocates nothing.
///
/// # Example
/// A stiff spring (`k = 10⁸`) with a damper, at a step two thousand times its period: the
/// step stays stable and the books close.
/// ```
/// use phorce_core::diagram::DiagramBuilder;
/// use phorce_core::integrators::Imex;
/// use phorce_core::primitives::{Damper, Mass, Spring};
/// use phorce_core::simulation::Simulation;
///
/// let mut b = DiagramBuilder::new();
/// let m = b.add("mass", Mass::scalar(1.0));
/// let k = b.add("spring", Spring::scalar(1e8));
/// let d = b.add("damper", Damper::scalar(10.0));
/// b.one_junction("j", &[m.port(Mass::PORT), k.port(Spring::PORT), d.port(Damper::PORT)]);
/// let mut sim = Simulation::new(b.build()?, Imex::default(), 1.0, &[1.0, 0.0])?;
/// sim.run_for(10.0)?;
/// assert!(sim.state().iter().all(|v| v.abs() < 1e-6));
/// assert!(sim.ledger().residual().abs() < 1e-12);
/// # Ok::<(), phorce_core::CoreError>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct Imex {
    x0: Vec<f64>,
    f0: Vec<f64>,
    fx: Vec<f64>,
    delta: Vec<f64>,
    z: Vec<f64>,
    y1: Vec<f64>,
    base: Vec<f64>,
    k: Vec<f64>,
    acc: Vec<f64>,
    qc: Vec<f64>,
    /// `x₀ + δ` for the storages and the forcing's power.
    xs: Vec<f64>,
    /// The kick's last stage, `x_lin` and `f(x_lin)`, and the state the step returned: the
    /// next step's `f₀` when it starts from that state (`carried`, see the type's docs).
    lin_x: Vec<f64>,
    lin_f: Vec<f64>,
    x_end: Vec<f64>,
    u_end: Vec<f64>,
    carried: bool,
    /// The storage `½xᵀQx` at the end of the last step that booked (`None` when `Q` has
    /// been formed since).
    s_end: Option<f64>,
    /// The nonzeros of the linear part's `B` (`(i, j, B_ij)`), formed with `L`.
    b_nz: Vec<(u32, u32, f64)>,
    part: Vec<f64>,
    lin_scratch: Vec<f64>,
    /// The structural nonzeros of `L` and of `Q` seen so far: the union over the steps, so
    /// a value that is zero at one state stays in the structure. The rows of `Q`'s are the
    /// states with storage.
    l: Structure,
    q: Structure,
    /// The states whose rate the linear part gives exactly ([`Block::exact_linear_rows`]):
    /// `f_B` is zero there, and the kick holds them.
    exact: Vec<bool>,
    /// `L δ` over the rows of `L`'s structure that are not exact (where the kick subtracts
    /// it).
    kick_plan: RowPlan,
    /// The products' scratch (`2n`).
    gathered: Vec<f64>,
    q_off: usize,
    /// `I − (h/2)γL`, factored over `L`'s structure.
    lu: SparseLu,
    kick: Option<EnergyLedger>,
    linear_rows: Vec<bool>,
    explicit: Rk4,
    /// The kick's method.
    kick_method: Kick,
    /// Every how many steps the linear part is formed and factored.
    reuse: Reuse,
    /// The steps the current linear part and factorisation have served, and the step they
    /// were factored for (`None`: none is current, the next step forms one).
    age: usize,
    formed_for: Option<f64>,
}

/// The period of [`Imex::with_reuse`] (1 by default: every step).
#[derive(Clone, Copy, Debug)]
struct Reuse(NonZeroUsize);

impl Default for Reuse {
    fn default() -> Self {
        Self(NonZeroUsize::MIN)
    }
}

impl Imex {
    /// Forms the linear part (`L`, `Q`) and its factorisation every `steps` steps instead of
    /// at every step, and reuses them in between (a lagged Jacobian, as the Jacobian reuse
    /// of implicit integrators: Hairer & Wanner, *Solving ODEs II*, sec. IV.7 on
    /// W-methods, and Drake's `ImplicitIntegrator::set_reuse`).
    ///
    /// # Math
    /// The split `f = f_A + f_B` is exact for any `L` (and any `f₀`, see the type's docs), so
    /// the method stays second order and a static equilibrium stays an exact fixed point; what a lagged `L` changes is the size of `f_B`, which now also holds
    /// `(L(x₀) − L_lag) δ`, the change of the stiff Jacobian since it was formed. That term
    /// enters the kick, whose stability and error it must not dominate: for a
    /// mechanical diagram `L` changes with the configuration (`M(q)⁻¹`), by a relative
    /// `O(|q̇| h · steps)` over the reuse. `L` and `Q` are lagged together, so each implicit
    /// substep is still passive in the storage it books, and the books stay exact to
    /// round-off. A step of another size forms anew.
    ///
    /// # Example
    /// ```
    /// use core::num::NonZeroUsize;
    /// use phorce_core::integrators::Imex;
    /// let imex = Imex::default().with_reuse(NonZeroUsize::new(4).unwrap());
    /// assert_eq!(imex.reuse(), 4);
    /// ```
    #[must_use]
    pub fn with_reuse(mut self, steps: NonZeroUsize) -> Self {
        self.set_reuse(steps);
        self
    }

    /// As [`Self::with_reuse`], on a prepared integrator: the current linear part serves
    /// until it has served `steps` steps.
    pub fn set_reuse(&mut self, steps: NonZeroUsize) {
        self.reuse = Reuse(steps);
    }

    /// Every how many steps the linear part is formed ([`Self::with_reuse`]; 1 by default).
    pub fn reuse(&self) -> usize {
        self.reuse.0.get()
    }

    /// Integrates the kick `B(h)` by `kick` ([`Kick::Heun`] by default).
    ///
    /// # Example
    /// ```
    /// use phorce_core::integrators::{Imex, Kick};
    /// let imex = Imex::default().with_kick(Kick::Rk4);
    /// assert_eq!(imex.kick(), Kick::Rk4);
    /// ```
    #[must_use]
    pub fn with_kick(mut self, kick: Kick) -> Self {
        self.kick_method = kick;
        self
    }

    /// As [`Self::with_kick`], on a prepared integrator (the next step's kick).
    pub fn set_kick(&mut self, kick: Kick) {
        self.kick_method = kick;
    }

    /// Tells the integrator that the system's field changed other than through its state
    /// and inputs (a surface taken away, a force written into a source between steps): the
    /// next step evaluates `f₀ = f(x₀)` instead of carrying it from the last kick (the split
    /// stays exact either way; a carried `f₀` would hold the old field in the implicit
    /// substeps, leaving the kick to correct it).
    pub fn field_changed(&mut self) {
        self.carried = false;
    }

    /// The kick's method ([`Self::with_kick`]).
    pub fn kick(&self) -> Kick {
        self.kick_method
    }

    /// Forms the linear part at `(t, x)` into `part` (`L` and `Q`), grows their structures
    /// by what it shows and factors `I − hγL` (`hg = hγ`).
    #[allow(clippy::too_many_arguments)]
    fn form(
        &mut self,
        system: &dyn Block,
        t: f64,
        x: &[f64],
        n: usize,
        nu: usize,
        hg: f64,
        ws: &mut Workspace,
    ) -> Result<(), CoreError> {
        let q_off = self.q_off;
        // The part's `A` and `Q` are zero but for the structures' entries of the last linear
        // part (all zero after `prepare`): every nonzero a formation writes lies in the
        // structures once they have grown by it, below.
        self.l.clear(&mut self.part);
        self.q.clear(&mut self.part[q_off..]);
        self.formed_for = None;
        {
            // The whole part: `B` moves a carried `f₀` to the step's inputs.
            let part = LinearPart::split(&mut self.part, n, nu);
            part.b.fill(0.0);
            part.c.fill(0.0);
            part.d.fill(0.0);
            system.linear_part(t, x, part, &mut self.lin_scratch, ws);
        }
        self.b_nz.clear();
        for (pos, &v) in self.part[n * n..n * n + n * nu].iter().enumerate() {
            if v != 0.0 {
                self.b_nz.push(((pos % n) as u32, (pos / n) as u32, v));
            }
        }
        // The structures of L and Q (grown by what this state shows), and L's symbolic
        // factorisation when L's changed.
        if self.l.grow(&self.part[..n * n], n) || !self.lu.is_analysed() {
            self.lu.analyse(&self.l.pattern);
            let exact = &self.exact;
            self.kick_plan.plan(&self.l, |i| !exact[i]);
        }
        self.q.grow(&self.part[q_off..q_off + n * n], n);
        // Every nonzero of A and Q now lies in the structures (B, C, D are scratch); their
        // values serve the products and storages until the next formation.
        self.l.gather(&self.part[..n * n]);
        self.kick_plan.gather(&self.part[..n * n]);
        self.q.gather(&self.part[q_off..q_off + n * n]);
        // One LU of I − (h/2)γL, for both half-steps.
        let part = &self.part;
        self.lu
            .factor_with(|pos, diagonal| {
                let id = if diagonal { 1.0 } else { 0.0 };
                id - hg * part[pos]
            })
            .map_err(|pivot| CoreError::SingularMatrix {
                integrator: "imex",
                time: t,
                pivot,
            })
    }

    /// `x₀ + δ` into `self.xs`.
    fn state_of(&mut self, delta: &[f64]) {
        for ((x, x0), d) in self.xs.iter_mut().zip(&self.x0).zip(delta) {
            *x = x0 + d;
        }
    }

    /// `½xᵀQx` over `Q`'s structure for `x` in `self.xs` ([`Self::state_of`]).
    fn storage(&self) -> f64 {
        0.5 * self.q.quadratic(&self.xs)
    }

    /// `xᵀ Q c` over the states with storage, for `x` in `self.xs`.
    fn forcing_power(&self) -> f64 {
        self.q
            .rows
            .iter()
            .map(|&(i, ..)| self.xs[i] * self.qc[i])
            .sum()
    }

    /// Subsystem `A` over `dt` by SDIRK2 on the increment `δ = x − x₀` in `self.delta`;
    /// returns its booked dissipation `W − ΔS` (0 unless `book`), the storage at its end in
    /// `self.s_end`. `start` is the storage at its start when known (the last step's
    /// `s_end`, for a step that starts where it ended with the same `Q`).
    fn half(&mut self, dt: f64, book: bool, start: Option<f64>) -> f64 {
        let hg = GAMMA * dt;
        let before = match (book, start) {
            (false, _) => 0.0,
            (true, Some(s)) => s,
            (true, None) => {
                let delta = core::mem::take(&mut self.delta);
                self.state_of(&delta);
                self.delta = delta;
                self.storage()
            }
        };
        // Stage 1: (I − hγL)(Y₁ − x₀) = (Z − x₀) + hγ f₀, with Z the substep's start.
        self.z.copy_from_slice(&self.delta);
        let mut y1 = core::mem::take(&mut self.y1);
        for ((y, z), f0) in y1.iter_mut().zip(&self.z).zip(&self.f0) {
            *y = z + hg * f0;
        }
        self.lu.solve(&mut y1);
        // Stage 2 from Z₂ = Z + (1 − γ)/γ (Y₁ − Z).
        let c = (1.0 - GAMMA) / GAMMA;
        let mut y2 = core::mem::take(&mut self.delta);
        for (((y, z), f0), y1) in y2.iter_mut().zip(&self.z).zip(&self.f0).zip(&y1) {
            *y = z + c * (y1 - z) + hg * f0;
        }
        self.lu.solve(&mut y2);
        let booked = if book {
            self.state_of(&y1);
            let p1 = self.forcing_power();
            self.state_of(&y2);
            let w = dt * ((1.0 - GAMMA) * p1 + GAMMA * self.forcing_power());
            let after = self.storage();
            self.s_end = Some(after);
            w - (after - before)
        } else {
            0.0
        };
        self.delta = y2;
        self.y1 = y1;
        booked
    }
}

impl Integrator for Imex {
    fn prepare(&mut self, system: &dyn Block) {
        let n = system.state_dim();
        let nu = port_values_len(system.ports());
        for v in [
            &mut self.x0,
            &mut self.f0,
            &mut self.fx,
            &mut self.delta,
            &mut self.z,
            &mut self.y1,
            &mut self.base,
            &mut self.k,
            &mut self.acc,
            &mut self.qc,
            &mut self.xs,
            &mut self.lin_x,
            &mut self.lin_f,
            &mut self.x_end,
        ] {
            *v = vec![0.0; n];
        }
        self.part = vec![0.0; LinearPart::len(n, nu)];
        self.q_off = n * n + 2 * n * nu + nu * nu;
        self.lin_scratch = vec![0.0; system.linear_scratch_len()];
        self.l = Structure::new(n);
        self.q = Structure::new(n);
        self.exact = vec![false; n];
        self.kick_plan = RowPlan::with_capacity(n);
        self.gathered = vec![0.0; 2 * n];
        if system.has_linear_part() {
            system.exact_linear_rows(&mut self.exact);
        }
        self.lu = SparseLu::with_capacity(n);
        self.age = 0;
        self.formed_for = None;
        self.carried = false;
        self.u_end = vec![0.0; nu];
        self.b_nz = Vec::with_capacity(n * nu);
        let mut specs = Vec::new();
        system.ledger_rows("", &mut specs);
        self.linear_rows = vec![false; specs.len()];
        system.linear_rows(&mut self.linear_rows);
        self.kick = Some(EnergyLedger::new(&specs));
        self.explicit.prepare(system);
    }

    fn step(
        &mut self,
        system: &dyn Block,
        t: f64,
        h: f64,
        x: &mut [f64],
        u: &[f64],
        scratch: &mut [f64],
        rows: Option<&mut [LedgerRow]>,
        ws: &mut Workspace,
    ) -> Result<(), CoreError> {
        if !system.has_linear_part() {
            return self.explicit.step(system, t, h, x, u, scratch, rows, ws);
        }
        let n = x.len();
        let nu = port_values_len(system.ports());
        self.x0.copy_from_slice(x);
        // f₀ carried from the last step's kick when this step starts where that one ended
        // (the field at its last stage, moved by `L` to `x₀`), else evaluated at `x₀`.
        let carry = self.carried
            && self.formed_for == Some(h)
            && x.iter()
                .zip(&self.x_end)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        self.carried = false;
        let (dt, hg) = (0.5 * h, 0.5 * h * GAMMA);
        let formed = self.formed_for != Some(h) || self.age >= self.reuse.0.get();
        // The storage at the start is the last step's at its end when this step starts
        // there with the same `Q` (bit for bit the same sum).
        let start = self.s_end.take().filter(|_| carry && !formed);
        if formed {
            self.form(system, t, x, n, nu, hg, ws)?;
            self.formed_for = Some(h);
            self.age = 0;
        }
        self.age += 1;
        if carry {
            // f₀ = f(x_lin) + L(x₀ − x_lin).
            for ((d, xl), x0) in self.acc.iter_mut().zip(&self.lin_x).zip(&self.x0) {
                *d = xl - x0;
            }
            self.f0.copy_from_slice(&self.lin_f);
            self.l.sub_mul(&self.acc, &mut self.f0, &mut self.gathered);
            // + B (u − u_end): the inputs of this step.
            for &(i, j, b) in &self.b_nz {
                let j = j as usize;
                self.f0[i as usize] += b * (u[j] - self.u_end[j]);
            }
        } else {
            system.derivative_in(t, x, u, &mut self.f0, scratch, ws);
        }
        let book = rows.is_some();
        if book {
            // Q c with c = f₀ − L x₀.
            self.acc.copy_from_slice(&self.f0);
            self.l.sub_mul(&self.x0, &mut self.acc, &mut self.gathered);
            self.q.mul(&self.acc, &mut self.qc);
        }
        self.delta.fill(0.0);
        let mut implicit = self.half(dt, book, start);
        // The kick on f_B from the half-step's state: stage s at base + c_s h k_{s−1}.
        let (c, w) = self.kick_method.tableau();
        let last = c.len() - 1;
        self.base.copy_from_slice(&self.delta);
        self.acc.fill(0.0);
        let mut kick = self.kick.take();
        for s in 0..=last {
            let ch = c[s] * h;
            // The stage's state; from the second stage on, the last stage's slope enters
            // the weighted sum (`acc`, in the order of the stages).
            let prev = s.checked_sub(1).map(|p| w[p]);
            for (((d, z), b), ((k, x0), a)) in self
                .delta
                .iter_mut()
                .zip(self.z.iter_mut())
                .zip(&self.base)
                .zip(self.k.iter().zip(&self.x0).zip(self.acc.iter_mut()))
            {
                if let Some(w) = prev {
                    *a += w * k;
                }
                *d = b + ch * k;
                *z = x0 + *d;
            }
            let ts = t + c[s] * h;
            match (book, kick.as_mut()) {
                (true, Some(l)) => {
                    system.derivative_observed_in(
                        ts,
                        &self.z,
                        u,
                        &mut self.fx,
                        w[s] * h,
                        scratch,
                        l.rows_mut(),
                        0,
                        ws,
                    );
                }
                _ => system.derivative_in(ts, &self.z, u, &mut self.fx, scratch, ws),
            }
            // f_B is zero in the exact rows: hold them (not their round-off); `L δ` is
            // subtracted in the others.
            for ((k, fx), (f0, e)) in self
                .k
                .iter_mut()
                .zip(&self.fx)
                .zip(self.f0.iter().zip(&self.exact))
            {
                *k = if *e { 0.0 } else { fx - f0 };
            }
            self.kick_plan
                .sub_mul(&self.delta, &mut self.k, &mut self.gathered);
        }
        self.lin_x.copy_from_slice(&self.z);
        self.lin_f.copy_from_slice(&self.fx);
        // The last slope, the increment of the kick, and `k` zero for the next step's first
        // stage.
        for ((d, b), (a, k)) in self
            .delta
            .iter_mut()
            .zip(&self.base)
            .zip(self.acc.iter_mut().zip(self.k.iter_mut()))
        {
            *a += w[last] * *k;
            *d = b + h * *a;
            *k = 0.0;
        }
        implicit += self.half(dt, book, None);
        for ((xi, x0), d) in x.iter_mut().zip(&self.x0).zip(&self.delta) {
            *xi = x0 + d;
        }
        self.x_end.copy_from_slice(x);
        self.u_end.copy_from_slice(u);
        self.carried = true;
        if let (Some(rows), Some(l)) = (rows, kick.as_mut()) {
            merge(l.rows_mut(), rows, &self.linear_rows, implicit);
        }
        self.kick = kick;
        Ok(())
    }

    fn name(&self) -> &'static str {
        "imex"
    }
}

/// Adds the kick's quadrature (`kick`) into `rows`, the implicit substeps' dissipation
/// `implicit` to the rows of the blocks that declare a linear part (`linear`) in proportion
/// to the dissipation the kick saw in them, and clears `kick`.
fn merge(kick: &mut [LedgerRow], rows: &mut [LedgerRow], linear: &[bool], implicit: f64) {
    let weight: f64 = kick
        .iter()
        .zip(linear)
        .filter(|(_, l)| **l)
        .map(|(r, _)| r.dissipated)
        .sum();
    let proportional = weight > 0.0 && weight.is_finite();
    let first = linear.iter().position(|l| *l);
    for (i, (k, r)) in kick.iter_mut().zip(rows.iter_mut()).enumerate() {
        for (s, ks) in r.supplied.iter_mut().zip(k.supplied.iter_mut()) {
            *s += *ks;
            *ks = 0.0;
        }
        if linear[i] {
            if proportional {
                r.dissipated += implicit * (k.dissipated / weight);
            } else if Some(i) == first {
                r.dissipated += implicit;
            }
        } else {
            r.dissipated += k.dissipated;
        }
        k.dissipated = 0.0;
    }
}
