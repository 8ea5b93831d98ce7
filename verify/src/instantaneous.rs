//! The instantaneous audit: `Ḣ(x, u) ≤ yᵀu` on random states and inputs (proptest).
//!
//! # Math
//! A block with storage `H` is passive when `Ḣ = ∇H(x)·ẋ(x, u) ≤ yᵀu` for every state and
//! input (Willems, "Dissipative dynamical systems", Arch. Rational Mech. Anal. 45, 1972;
//! van der Schaft, *L2-Gain and Passivity Techniques in Nonlinear Control*, 3rd ed., 2017,
//! def. 3.1.2 with supply rate `s = yᵀu`). For each case the audit computes
//!
//! - `ẋ` from [`Block::derivative`], `y` from [`Block::output`], `d` from
//!   [`Block::dissipation`];
//! - `Ḣ` from an exact gradient when one is given ([`InstantaneousAudit::for_port_hamiltonian`],
//!   [`InstantaneousAudit::with_gradient`]), otherwise by a high-order central difference of
//!   the storage along `ẋ`, with steps scaled per component and a computed error bound `e_Ḣ`
//!   ([`crate::rate`]);
//! - the margin `m = yᵀu − Ḣ` and the tolerance
//!   `tol = relative · (|Ḣ| + Σᵢ|yᵢuᵢ| + |d| + Σᵢ|∂ᵢH ẋᵢ|) + absolute + e_Ḣ`
//!   (the last sum only with an exact gradient): the rounding of each sum is proportional to
//!   the magnitudes of its terms (see [`Tolerance`]), and `e_Ḣ` covers the finite difference.
//!
//! The case passes when `m ≥ −tol`. With [`InstantaneousAudit::with_balance`] it must also
//! satisfy the block's own power balance `|Ḣ − (yᵀu − d)| ≤ tol` with `d ≥ −tol`: this catches
//! a block whose declared dissipation is wrong even where the inequality happens to hold.
//!
//! # A declared gradient is checked, not trusted
//! With an exact gradient (a port-Hamiltonian block's, or [`InstantaneousAudit::with_gradient`])
//! every case also differences the storage along `ẋ` ([`crate::rate`]) and requires
//! `|∇Hᵀẋ − dH/dt| ≤ tol + e_FD`: a gradient that disagrees with the storage is reported as
//! [`ViolationKind::InconsistentStorage`] ("declared storage inconsistent"), not as a block
//! that creates energy, and not passed with the gradient's own (wrong) `Ḣ`. Where the
//! storage has a kink the difference has no useful bound and the check is skipped. A
//! port-Hamiltonian block's `J(x) = −Jᵀ` and `R(x) ⪰ 0` are checked on the first
//! [`STRUCTURE_CASES`] cases ([`ViolationKind::Structure`]).
//!
//! # Cases and counterexamples
//! The deterministic corner cases of [`InstantaneousAudit::with_corners`] run first, then the
//! random cases from a proptest strategy run by a [`TestRunner`] with a fixed seed, so an
//! audit is reproducible. A failing case is shrunk by proptest, then each input component is
//! bisected toward zero (and each state component toward
//! [`InstantaneousAudit::with_nominal_state`], if given) while the same violation holds, to
//! `2⁻¹⁰` of its distance, so a case that fails for `u > 0.5` drawn at `u = 2.5` is reported
//! at `u ≤ 0.502`; the counterexample carries the
//! margin at the result and labels by state component ([`Block::state_label`]) and by port
//! and component ([`input_label`]). Finite-difference cases at a kink of the storage that do
//! not fail beyond the kink bound are counted as unjudged
//! ([`InstantaneousReport::unjudged`]); an audit whose every case is unjudged, or that
//! evaluated no case at all (`with_cases(0)` and no corner cases), is
//! [`Verdict::Inconclusive`]: zero evidence is never a pass.
//!
//! # Example
//! ```
//! use phorce_core::diagram::DiagramBuilder;
//! use phorce_core::primitives::{Damper, Mass, Spring};
//! use phorce_verify::instantaneous::InstantaneousAudit;
//! use proptest::prelude::*;
//!
//! // A mass on a spring and a damper, driven through an exported force port.
//! let mut b = DiagramBuilder::new();
//! let (m, k, c) = (b.add("m", Mass::scalar(1.0)), b.add("k", Spring::scalar(9.0)), b.add("c", Damper::scalar(0.5)));
//! let drive = b.add("drive", phorce_core::primitives::Bond::scalar());
//! b.one_junction("v", &[m.port(Mass::PORT), k.port(Spring::PORT), c.port(Damper::PORT), drive.port(phorce_core::primitives::Bond::A)]);
//! b.export("force", drive.port(phorce_core::primitives::Bond::B));
//! let d = b.build().unwrap();
//!
//! let cases = (prop::collection::vec(-5.0..5.0, 2), prop::collection::vec(-10.0..10.0, 1));
//! let report = InstantaneousAudit::new(&d).with_cases(64).with_balance(true).run(cases).unwrap();
//! assert!(report.verdict.is_pass(), "{report}");
//! ```

use core::cell::{Cell, RefCell};
use core::fmt;

use nalgebra::DVectorViewMut;
use phorce_core::block::{Block, PortHamiltonian, port_values_len};
use proptest::strategy::Strategy;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestCaseError, TestError, TestRunner};

use crate::error::{VerifyError, check_len};
use crate::rate::storage_rate_of;
use crate::verdict::{Tolerance, Verdict};

/// The number of cases (corners first) on which a port-Hamiltonian block's structure
/// `J = −Jᵀ`, `R ⪰ 0` is also checked ([`crate::structural::port_hamiltonian_structure`]).
pub const STRUCTURE_CASES: u32 = 16;

/// The bisection steps per component of the final shrink: each component ends within
/// `2⁻¹⁰` of its distance from the target of the edge where the violation stops. Bisecting
/// to the last bit would end where the margin equals the tolerance — a counterexample that
/// only the tolerance floor keeps failing (a controller that injects energy linearly in the
/// velocity fails at any velocity) — while ten steps leave a margin of about a thousandth
/// of the original one beyond it.
const BISECTION_STEPS: u32 = 10;

/// One audited case: a state `x` and an input `u`.
pub type Case = (Vec<f64>, Vec<f64>);

/// The default seed of the audits' random cases.
pub const DEFAULT_SEED: u64 = 0x5048_4f52_4345; // "PHORCE"

/// Where `∇H` comes from.
#[derive(Clone, Copy)]
enum Gradient<'a> {
    FiniteDifference,
    PortHamiltonian(&'a dyn PortHamiltonian),
    Function(&'a (dyn Fn(&[f64], &mut [f64]) + Sync)),
}

/// Which inequality a counterexample breaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViolationKind {
    /// `Ḣ > yᵀu + tol`: the block creates energy (with respect to its declared storage).
    SupplyRate,
    /// The declared gradient disagrees with finite differences of the declared storage
    /// along `ẋ`: `|∇Hᵀẋ − dH/dt| > tol + e_FD`. The storage and the gradient cannot both be
    /// right, so no statement about energy is made.
    InconsistentStorage,
    /// `d < −tol`: the block declares a negative dissipation.
    NegativeDissipation,
    /// `|Ḣ − (yᵀu − d)| > tol`: the declared power balance does not hold.
    Balance,
    /// `Ḣ`, `yᵀu` or `d` is not finite.
    NonFinite,
    /// A port-Hamiltonian block's `J(x)` is not skew-symmetric or its `R(x)` not positive
    /// semi-definite at the case's state (checked on the first [`STRUCTURE_CASES`] cases).
    Structure,
}

impl fmt::Display for ViolationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ViolationKind::SupplyRate => {
                "Ḣ > yᵀu: the block creates energy (with respect to its declared storage)"
            }
            ViolationKind::InconsistentStorage => {
                "declared storage inconsistent: its gradient disagrees with finite differences of the storage along ẋ"
            }
            ViolationKind::NegativeDissipation => "d < 0: the block declares negative dissipation",
            ViolationKind::Balance => "Ḣ ≠ yᵀu − d: the declared power balance does not hold",
            ViolationKind::NonFinite => "a non-finite Ḣ, yᵀu or d",
            ViolationKind::Structure => "J(x) not skew-symmetric or R(x) not positive semi-definite",
        })
    }
}

/// The numbers of one audited case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaseEvaluation {
    /// `Ḣ = ∇H·ẋ` \[W\].
    pub hdot: f64,
    /// The supplied power `yᵀu` \[W\].
    pub supplied: f64,
    /// The declared dissipation `d` \[W\].
    pub dissipation: f64,
    /// `yᵀu − Ḣ` \[W\]; negative beyond the tolerance is a violation.
    pub margin: f64,
    /// `Ḣ − (yᵀu − d)` \[W\], the balance residual.
    pub balance_residual: f64,
    /// The tolerance of this case \[W\] (see the [module docs](self)).
    pub tolerance: f64,
    /// The part of the tolerance that bounds the finite-difference error of `Ḣ` \[W\].
    pub hdot_error: f64,
    /// With a declared gradient: `∇Hᵀẋ − dH/dt` (finite differences of the storage) \[W\],
    /// `NaN` where the difference is at a kink; `0` without a declared gradient.
    pub consistency_residual: f64,
    /// The tolerance of the consistency check (round-off plus the difference's error) \[W\].
    pub consistency_tolerance: f64,
    /// The finite-difference rate was at a kink of the storage (see [`crate::rate`]): the
    /// case is judged only if it fails beyond the wide kink bound.
    pub kink: bool,
}

/// The shrunk case on which an audit failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Counterexample {
    /// The state.
    pub x: Vec<f64>,
    /// The input.
    pub u: Vec<f64>,
    /// Labels of the state components (from [`Block::state_label`]).
    pub state_labels: Vec<String>,
    /// Labels of the input components by port and component ([`input_label`]).
    pub input_labels: Vec<String>,
    /// Which inequality fails.
    pub kind: ViolationKind,
    /// `Ḣ` \[W\].
    pub hdot: f64,
    /// `yᵀu` \[W\].
    pub supplied: f64,
    /// `d` \[W\].
    pub dissipation: f64,
    /// `yᵀu − Ḣ` \[W\].
    pub margin: f64,
    /// `Ḣ − (yᵀu − d)` \[W\].
    pub balance_residual: f64,
    /// The tolerance of the case \[W\].
    pub tolerance: f64,
    /// `∇Hᵀẋ − dH/dt` of a declared gradient against the storage (0 without one) \[W\].
    pub consistency_residual: f64,
    /// Whether the case is one of the deterministic corner cases.
    pub corner: bool,
}

/// The label of component `index` of the stacked input of a block with `ports`: `name` for a
/// one-component port, `name.x`, `name.y`, `name.z`, `name.rx`, `name.ry`, `name.rz` for a
/// Cartesian one (linear part first), `name[i]` otherwise.
pub fn input_label(ports: &[phorce_core::port::PortSpec], index: usize) -> String {
    let mut k = index;
    for p in ports {
        if k < p.dim {
            return match (p.space, p.dim) {
                (_, 1) => p.name.clone(),
                (phorce_core::port::SpaceKind::Cartesian, 6) => {
                    format!("{}.{}", p.name, ["x", "y", "z", "rx", "ry", "rz"][k])
                }
                _ => format!("{}[{k}]", p.name),
            };
        }
        k -= p.dim;
    }
    format!("u[{index}]")
}

/// The outcome of an instantaneous audit.
#[derive(Clone, Debug, PartialEq)]
pub struct InstantaneousReport {
    /// The audited block's name.
    pub name: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The number of cases evaluated (corner cases first, then random ones, up to and
    /// including the first failure; shrinking not counted).
    pub cases: u32,
    /// The seed of the random cases.
    pub seed: u64,
    /// Whether the balance `Ḣ = yᵀu − d` was checked too.
    pub balance_checked: bool,
    /// The smallest margin `yᵀu − Ḣ` among all evaluated cases (shrinking included) \[W\].
    pub min_margin: f64,
    /// The largest `|Ḣ − (yᵀu − d)|` among all evaluated cases \[W\].
    pub max_balance_residual: f64,
    /// Generated cases at a kink of the storage that did not fail beyond the wide kink bound
    /// of the finite difference (see [`crate::rate`]): not judged, not passed.
    pub unjudged: u32,
    /// The shrunk counterexample, for a violation.
    pub counterexample: Option<Counterexample>,
}

impl fmt::Display for InstantaneousReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "instantaneous audit of `{}`: {} ({} case{}, seed {:#x}{})",
            self.name,
            self.verdict,
            self.cases,
            if self.cases == 1 { "" } else { "s" },
            self.seed,
            if self.balance_checked {
                ", balance checked"
            } else {
                ""
            }
        )?;
        writeln!(
            f,
            "  smallest margin yᵀu − Ḣ = {:.6e} W, largest balance residual = {:.3e} W",
            self.min_margin, self.max_balance_residual
        )?;
        if self.unjudged > 0 {
            writeln!(
                f,
                "  {} case(s) at a kink of the storage not judged (finite-difference bound too wide; give an exact gradient)",
                self.unjudged
            )?;
        }
        if let Some(c) = &self.counterexample {
            writeln!(
                f,
                "  counterexample ({}, shrunk): {}",
                if c.corner {
                    "corner case"
                } else {
                    "random case"
                },
                c.kind
            )?;
            if c.kind == ViolationKind::InconsistentStorage {
                writeln!(
                    f,
                    "    ∇Hᵀẋ − dH/dt = {:.6e} W (the declared gradient against the storage)",
                    c.consistency_residual
                )?;
            }
            writeln!(
                f,
                "    Ḣ = {:.6e} W, yᵀu = {:.6e} W, d = {:.6e} W",
                c.hdot, c.supplied, c.dissipation
            )?;
            writeln!(
                f,
                "    margin yᵀu − Ḣ = {:.6e} W, balance residual = {:.6e} W, tolerance = {:.3e} W",
                c.margin, c.balance_residual, c.tolerance
            )?;
            let xs: Vec<String> =
                c.x.iter()
                    .zip(&c.state_labels)
                    .map(|(v, l)| format!("{l} = {v:.6e}"))
                    .collect();
            writeln!(f, "    state: {}", xs.join(", "))?;
            let us: Vec<String> =
                c.u.iter()
                    .zip(&c.input_labels)
                    .map(|(v, l)| format!("{l} = {v:.6e}"))
                    .collect();
            write!(f, "    input: {}", us.join(", "))?;
        }
        Ok(())
    }
}

/// Scratch for evaluating cases without allocating.
struct Work {
    y: Vec<f64>,
    dx: Vec<f64>,
    grad: Vec<f64>,
    probe: Vec<f64>,
    scratch: Vec<f64>,
    /// The block's own workspace (`Block::workspace`), created once per run.
    ws: phorce_core::block::Workspace,
}

/// An instantaneous passivity audit of one block (see the [module docs](self)).
///
/// Build it with [`new`](Self::new) (finite-difference `Ḣ`),
/// [`for_port_hamiltonian`](Self::for_port_hamiltonian) (exact `∇H`) or
/// [`with_gradient`](Self::with_gradient), set the options, then [`run`](Self::run) it on a
/// strategy of `(x, u)` pairs.
pub struct InstantaneousAudit<'a> {
    block: &'a dyn Block,
    name: String,
    gradient: Gradient<'a>,
    cases: u32,
    seed: u64,
    time: f64,
    balance: bool,
    tolerance: Tolerance,
    max_shrink_iters: u32,
    corners: Vec<Case>,
    nominal_state: Option<Vec<f64>>,
}

impl<'a> InstantaneousAudit<'a> {
    /// An audit of `block` with `Ḣ` by finite differences of its storage; 256 cases, the
    /// [`DEFAULT_SEED`], tolerance `1e-9 · scale + 1e-12 W`, balance not checked, `t = 0`.
    ///
    /// The relative tolerance `1e-9` is about `10⁷ ε`: it admits the rounding of blocks that
    /// solve linear systems with condition numbers up to about `10⁶`, and nothing that is
    /// wrong by design (a sign or a factor is wrong by `O(1)` of the scale).
    pub fn new(block: &'a dyn Block) -> Self {
        Self {
            block,
            name: "block".into(),
            gradient: Gradient::FiniteDifference,
            cases: 256,
            seed: DEFAULT_SEED,
            time: 0.0,
            balance: false,
            tolerance: Tolerance::new(1e-9, 1e-12),
            max_shrink_iters: 1024,
            corners: Vec::new(),
            nominal_state: None,
        }
    }

    /// An audit of a port-Hamiltonian block with its exact gradient `∂H/∂x`.
    pub fn for_port_hamiltonian<P: PortHamiltonian>(block: &'a P) -> Self {
        let mut a = Self::new(block);
        a.gradient = Gradient::PortHamiltonian(block);
        a
    }

    /// Uses `gradient(x, out)` (writing `∂H/∂x` into `out`) instead of finite differences.
    pub fn with_gradient(mut self, gradient: &'a (dyn Fn(&[f64], &mut [f64]) + Sync)) -> Self {
        self.gradient = Gradient::Function(gradient);
        self
    }

    /// Names the block in the report.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The number of random cases.
    pub fn with_cases(mut self, cases: u32) -> Self {
        self.cases = cases;
        self
    }

    /// The seed of the random cases (ChaCha generator: the same seed gives the same cases on
    /// every machine).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The time `t` at which the block is evaluated.
    pub fn with_time(mut self, t: f64) -> Self {
        self.time = t;
        self
    }

    /// Also checks the power balance `Ḣ = yᵀu − d` with `d ≥ 0`.
    pub fn with_balance(mut self, check: bool) -> Self {
        self.balance = check;
        self
    }

    /// The tolerance (see the [module docs](self) for its scale).
    pub fn with_tolerance(mut self, tolerance: Tolerance) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// The largest number of shrinking steps after a failure (default 1024).
    pub fn with_max_shrink_iters(mut self, iters: u32) -> Self {
        self.max_shrink_iters = iters;
        self
    }

    /// Deterministic cases `(x, u)` evaluated before the random ones, in order, whatever the
    /// number of random cases (so no case count lets them pass unchecked).
    pub fn with_corners(mut self, corners: Vec<Case>) -> Self {
        self.corners = corners;
        self
    }

    /// The state that the final shrink bisects each state component toward (without one,
    /// only the input is bisected, toward zero: a state may have to stay on a manifold — a
    /// unit quaternion, joint limits — that only its strategy knows).
    pub fn with_nominal_state(mut self, x: Vec<f64>) -> Self {
        self.nominal_state = Some(x);
        self
    }

    fn work(&self) -> Work {
        let nx = self.block.state_dim();
        let nu = port_values_len(self.block.ports());
        Work {
            y: vec![0.0; nu],
            dx: vec![0.0; nx],
            grad: vec![0.0; nx],
            probe: vec![0.0; nx],
            scratch: vec![0.0; self.block.scratch_len()],
            ws: self.block.workspace(),
        }
    }

    /// Evaluates one case `(x, u)`.
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] when `x` or `u` does not fit the block.
    pub fn evaluate(&self, x: &[f64], u: &[f64]) -> Result<CaseEvaluation, VerifyError> {
        self.evaluate_in(x, u, &mut self.work())
    }

    fn evaluate_in(
        &self,
        x: &[f64],
        u: &[f64],
        w: &mut Work,
    ) -> Result<CaseEvaluation, VerifyError> {
        let b = self.block;
        check_len("the state x", b.state_dim(), x.len())?;
        check_len("the input u", w.y.len(), u.len())?;
        let t = self.time;
        b.derivative_in(t, x, u, &mut w.dx, &mut w.scratch, &mut w.ws);
        b.output_in(t, x, u, &mut w.y, &mut w.scratch, &mut w.ws);
        let d = b.dissipation_in(t, x, u, &mut w.scratch, &mut w.ws);
        let (supplied, supplied_abs) =
            w.y.iter()
                .zip(u)
                .fold((0.0, 0.0), |(s, a), (y, u)| (s + y * u, a + (y * u).abs()));
        let exact = match self.gradient {
            Gradient::FiniteDifference => None,
            Gradient::PortHamiltonian(p) => {
                p.gradient(x, DVectorViewMut::from_slice(&mut w.grad, x.len()));
                Some(dot_abs(&w.grad, &w.dx))
            }
            Gradient::Function(g) => {
                g(x, &mut w.grad);
                Some(dot_abs(&w.grad, &w.dx))
            }
        };
        // `storage_rate_of` takes a `Fn`; the workspace is borrowed mutably per probe.
        let ws = RefCell::new(&mut w.ws);
        let fd = storage_rate_of(
            &|x: &[f64]| b.storage_in(x, &mut ws.borrow_mut()),
            x,
            &w.dx,
            &mut w.probe,
        );
        let (hdot, hdot_error, grad_abs, consistency_residual, consistency_tolerance) = match exact
        {
            None => (fd.value, fd.error, 0.0, 0.0, 0.0),
            Some((g, g_abs)) => {
                let residual = if fd.kink { f64::NAN } else { g - fd.value };
                let tol = self.tolerance.at(g_abs + fd.value.abs()) + fd.error;
                (g, 0.0, g_abs, residual, tol)
            }
        };
        let scale = hdot.abs() + supplied_abs + d.abs() + grad_abs;
        let tolerance = self.tolerance.at(scale) + hdot_error;
        Ok(CaseEvaluation {
            hdot,
            supplied,
            dissipation: d,
            margin: supplied - hdot,
            balance_residual: hdot - (supplied - d),
            tolerance,
            hdot_error,
            consistency_residual,
            consistency_tolerance,
            kink: fd.kink && exact.is_none(),
        })
    }

    /// The inequality that `e` breaks, if any.
    pub fn judge(&self, e: &CaseEvaluation) -> Option<ViolationKind> {
        if !(e.hdot.is_finite() && e.supplied.is_finite() && e.dissipation.is_finite()) {
            return Some(ViolationKind::NonFinite);
        }
        if e.consistency_residual.abs() > e.consistency_tolerance {
            return Some(ViolationKind::InconsistentStorage);
        }
        if e.margin < -e.tolerance {
            return Some(ViolationKind::SupplyRate);
        }
        if self.balance {
            if e.dissipation < -e.tolerance {
                return Some(ViolationKind::NegativeDissipation);
            }
            if e.balance_residual.abs() > e.tolerance {
                return Some(ViolationKind::Balance);
            }
        }
        None
    }

    /// The structure check of a port-Hamiltonian block at `x` (`None` for other blocks, or
    /// when it holds).
    fn structure_violation(&self, x: &[f64]) -> Option<ViolationKind> {
        let Gradient::PortHamiltonian(p) = self.gradient else {
            return None;
        };
        match crate::structural::port_hamiltonian_structure(p, x) {
            Ok(r) if !(r.structure.verdict.is_pass() && r.dissipation.verdict.is_pass()) => {
                Some(ViolationKind::Structure)
            }
            _ => None,
        }
    }

    /// `judge`, with the structure check when `structure` is set.
    fn judge_case(&self, x: &[f64], e: &CaseEvaluation, structure: bool) -> Option<ViolationKind> {
        self.judge(e).or_else(|| {
            if structure {
                self.structure_violation(x)
            } else {
                None
            }
        })
    }

    /// Bisects each input component toward 0 (and each state component toward the nominal
    /// state, if given) while the case still fails with the same kind; two passes.
    fn bisect(
        &self,
        x: &mut [f64],
        u: &mut [f64],
        kind: ViolationKind,
        w: &mut Work,
    ) -> Result<(), VerifyError> {
        let structure = kind == ViolationKind::Structure;
        let fails = |x: &[f64], u: &[f64], w: &mut Work| -> Result<bool, VerifyError> {
            let e = self.evaluate_in(x, u, w)?;
            Ok(self.judge_case(x, &e, structure) == Some(kind))
        };
        for _pass in 0..2 {
            for i in 0..u.len() + self.nominal_state.as_ref().map_or(0, |n| n.len()) {
                let (target, in_u) = if i < u.len() {
                    (0.0, true)
                } else {
                    let n = self.nominal_state.as_ref().map_or(0.0, |n| n[i - u.len()]);
                    (n, false)
                };
                let j = if in_u { i } else { i - u.len() };
                let current = if in_u { u[j] } else { x[j] };
                if current == target {
                    continue;
                }
                let set = |x: &mut [f64], u: &mut [f64], v: f64| {
                    if in_u { u[j] = v } else { x[j] = v }
                };
                set(x, u, target);
                if fails(x, u, w)? {
                    continue;
                }
                // Failing at `bad`, passing at `good`: bisect toward the passing end.
                let (mut bad, mut good) = (current, target);
                for _ in 0..BISECTION_STEPS {
                    let mid = 0.5 * (bad + good);
                    if mid == bad || mid == good {
                        break;
                    }
                    set(x, u, mid);
                    if fails(x, u, w)? {
                        bad = mid;
                    } else {
                        good = mid;
                    }
                }
                set(x, u, bad);
            }
        }
        Ok(())
    }

    /// Runs the audit on random `(x, u)` from `strategy`.
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] when the strategy produces states or inputs of the wrong
    /// size, [`VerifyError::InvalidParameter`] for a bad tolerance,
    /// [`VerifyError::Aborted`] when the strategy rejects too many cases. A violation is
    /// **not** an error: it is a report with [`Verdict::Violation`].
    pub fn run<S>(&self, strategy: S) -> Result<InstantaneousReport, VerifyError>
    where
        S: Strategy<Value = (Vec<f64>, Vec<f64>)>,
    {
        self.tolerance.check()?;
        let work = RefCell::new(self.work());
        let evaluated = Cell::new(0u32);
        let min_margin = Cell::new(f64::INFINITY);
        let max_residual = Cell::new(0.0_f64);
        let unjudged = Cell::new(0u32);
        // Once a case fails the structure check, every later (shrinking) case is checked too.
        let structure_failed = Cell::new(false);
        // Evaluates and judges one case; counts it while `counting`.
        let check =
            |x: &[f64], u: &[f64], counting: bool| -> Result<Option<ViolationKind>, VerifyError> {
                let e = self.evaluate_in(x, u, &mut work.borrow_mut())?;
                if counting {
                    evaluated.set(evaluated.get() + 1);
                }
                min_margin.set(min_margin.get().min(e.margin));
                max_residual.set(max_residual.get().max(e.balance_residual.abs()));
                let structure = structure_failed.get() || evaluated.get() <= STRUCTURE_CASES;
                let verdict = self.judge_case(x, &e, structure);
                if verdict == Some(ViolationKind::Structure) {
                    structure_failed.set(true);
                }
                if verdict.is_none() && e.kink && counting {
                    unjudged.set(unjudged.get() + 1);
                }
                Ok(verdict)
            };
        // 1. The corner cases, in order.
        let mut failing: Option<(Vec<f64>, Vec<f64>, bool)> = None;
        for (x, u) in &self.corners {
            if check(x, u, true)?.is_some() {
                failing = Some((x.clone(), u.clone(), true));
                break;
            }
        }
        // 2. The random cases (proptest, shrunk on failure).
        if failing.is_none() {
            let config = Config {
                cases: self.cases,
                rng_seed: RngSeed::Fixed(self.seed),
                rng_algorithm: RngAlgorithm::ChaCha,
                failure_persistence: None,
                max_shrink_iters: self.max_shrink_iters,
                ..Config::default()
            };
            let mut runner = TestRunner::new(config);
            let error: RefCell<Option<VerifyError>> = RefCell::new(None);
            let failed = Cell::new(false);
            let result = runner.run(&strategy, |(x, u)| match check(&x, &u, !failed.get()) {
                Ok(None) => Ok(()),
                Ok(Some(kind)) => {
                    failed.set(true);
                    Err(TestCaseError::fail(kind.to_string()))
                }
                Err(err) => {
                    *error.borrow_mut() = Some(err);
                    Err(TestCaseError::fail("bad case size"))
                }
            });
            if let Some(err) = error.into_inner() {
                return Err(err);
            }
            match result {
                Ok(()) => {}
                Err(TestError::Abort(reason)) => {
                    return Err(VerifyError::Aborted {
                        reason: reason.to_string(),
                    });
                }
                Err(TestError::Fail(_, (x, u))) => failing = Some((x, u, false)),
            }
        }
        let cases = evaluated.get();
        let mut report = InstantaneousReport {
            name: self.name.clone(),
            // Every evaluated case unjudged, or none evaluated (0 >= 0): no evidence, no pass.
            verdict: if unjudged.get() >= cases {
                Verdict::Inconclusive
            } else {
                Verdict::Pass
            },
            unjudged: unjudged.get(),
            cases,
            seed: self.seed,
            balance_checked: self.balance,
            min_margin: min_margin.get(),
            max_balance_residual: max_residual.get(),
            counterexample: None,
        };
        let Some((mut x, mut u, corner)) = failing else {
            return Ok(report);
        };
        // 3. Bisect each component toward zero (the input) or the nominal state.
        let w = &mut *work.borrow_mut();
        let e = self.evaluate_in(&x, &u, w)?;
        let kind = self
            .judge_case(&x, &e, true)
            .unwrap_or(ViolationKind::SupplyRate);
        self.bisect(&mut x, &mut u, kind, w)?;
        let e = self.evaluate_in(&x, &u, w)?;
        min_margin.set(min_margin.get().min(e.margin));
        report.min_margin = min_margin.get();
        report.verdict = Verdict::Violation;
        let ports = self.block.ports();
        report.counterexample = Some(Counterexample {
            state_labels: (0..x.len()).map(|i| self.block.state_label(i)).collect(),
            input_labels: (0..u.len()).map(|i| input_label(ports, i)).collect(),
            x,
            u,
            kind,
            hdot: e.hdot,
            supplied: e.supplied,
            dissipation: e.dissipation,
            margin: e.margin,
            balance_residual: e.balance_residual,
            tolerance: e.tolerance,
            consistency_residual: e.consistency_residual,
            corner,
        });
        Ok(report)
    }
}

/// `(Σ aᵢbᵢ, Σ|aᵢbᵢ|)`.
fn dot_abs(a: &[f64], b: &[f64]) -> (f64, f64) {
    a.iter()
        .zip(b)
        .fold((0.0, 0.0), |(s, m), (a, b)| (s + a * b, m + (a * b).abs()))
}
