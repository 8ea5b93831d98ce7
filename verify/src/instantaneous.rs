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
//!   the storage along `ẋ` with a computed error bound `e_Ḣ` ([`crate::rate`]);
//! - the margin `m = yᵀu − Ḣ` and the tolerance
//!   `tol = relative · (|Ḣ| + Σᵢ|yᵢuᵢ| + |d| + Σᵢ|∂ᵢH ẋᵢ|) + absolute + e_Ḣ`
//!   (the last sum only with an exact gradient): the rounding of each sum is proportional to
//!   the magnitudes of its terms (see [`Tolerance`]), and `e_Ḣ` covers the finite difference.
//!
//! The case passes when `m ≥ −tol`. With [`InstantaneousAudit::with_balance`] it must also
//! satisfy the block's own power balance `|Ḣ − (yᵀu − d)| ≤ tol` with `d ≥ −tol`: this catches
//! a block whose declared dissipation is wrong even where the inequality happens to hold.
//!
//! The cases come from a proptest strategy run by a [`TestRunner`] with a fixed seed, so an
//! audit is reproducible; on failure proptest shrinks the case to a simple counterexample.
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
use crate::rate::storage_rate;
use crate::verdict::{Tolerance, Verdict};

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
    /// `Ḣ > yᵀu + tol`: the block creates energy.
    SupplyRate,
    /// `d < −tol`: the block declares a negative dissipation.
    NegativeDissipation,
    /// `|Ḣ − (yᵀu − d)| > tol`: the declared power balance does not hold.
    Balance,
    /// `Ḣ`, `yᵀu` or `d` is not finite.
    NonFinite,
}

impl fmt::Display for ViolationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ViolationKind::SupplyRate => "Ḣ > yᵀu: the block creates energy",
            ViolationKind::NegativeDissipation => "d < 0: the block declares negative dissipation",
            ViolationKind::Balance => "Ḣ ≠ yᵀu − d: the declared power balance does not hold",
            ViolationKind::NonFinite => "a non-finite Ḣ, yᵀu or d",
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
}

/// The outcome of an instantaneous audit.
#[derive(Clone, Debug, PartialEq)]
pub struct InstantaneousReport {
    /// The audited block's name.
    pub name: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The number of generated cases evaluated (up to the first failure).
    pub cases: u32,
    /// The seed of the random cases.
    pub seed: u64,
    /// Whether the balance `Ḣ = yᵀu − d` was checked too.
    pub balance_checked: bool,
    /// The smallest margin `yᵀu − Ḣ` among all evaluated cases (shrinking included) \[W\].
    pub min_margin: f64,
    /// The largest `|Ḣ − (yᵀu − d)|` among all evaluated cases \[W\].
    pub max_balance_residual: f64,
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
        if let Some(c) = &self.counterexample {
            writeln!(f, "  counterexample (shrunk): {}", c.kind)?;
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
                    .enumerate()
                    .map(|(i, v)| format!("u[{i}] = {v:.6e}"))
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

    fn work(&self) -> Work {
        let nx = self.block.state_dim();
        let nu = port_values_len(self.block.ports());
        Work {
            y: vec![0.0; nu],
            dx: vec![0.0; nx],
            grad: vec![0.0; nx],
            probe: vec![0.0; nx],
            scratch: vec![0.0; self.block.scratch_len()],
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
        b.derivative(t, x, u, &mut w.dx, &mut w.scratch);
        b.output(t, x, u, &mut w.y, &mut w.scratch);
        let d = b.dissipation(t, x, u, &mut w.scratch);
        let (supplied, supplied_abs) =
            w.y.iter()
                .zip(u)
                .fold((0.0, 0.0), |(s, a), (y, u)| (s + y * u, a + (y * u).abs()));
        let (hdot, hdot_error, grad_abs) = match self.gradient {
            Gradient::FiniteDifference => {
                let r = storage_rate(b, x, &w.dx, &mut w.probe);
                (r.value, r.error, 0.0)
            }
            Gradient::PortHamiltonian(p) => {
                p.gradient(x, DVectorViewMut::from_slice(&mut w.grad, x.len()));
                dot_abs(&w.grad, &w.dx)
            }
            Gradient::Function(g) => {
                g(x, &mut w.grad);
                dot_abs(&w.grad, &w.dx)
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
        })
    }

    /// The inequality that `e` breaks, if any.
    pub fn judge(&self, e: &CaseEvaluation) -> Option<ViolationKind> {
        if !(e.hdot.is_finite() && e.supplied.is_finite() && e.dissipation.is_finite()) {
            return Some(ViolationKind::NonFinite);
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
        let config = Config {
            cases: self.cases,
            rng_seed: RngSeed::Fixed(self.seed),
            rng_algorithm: RngAlgorithm::ChaCha,
            failure_persistence: None,
            max_shrink_iters: self.max_shrink_iters,
            ..Config::default()
        };
        let mut runner = TestRunner::new(config);
        let work = RefCell::new(self.work());
        let error: RefCell<Option<VerifyError>> = RefCell::new(None);
        let evaluated = Cell::new(0u32);
        let first_failure = Cell::new(None::<u32>);
        let min_margin = Cell::new(f64::INFINITY);
        let max_residual = Cell::new(0.0_f64);
        let result = runner.run(&strategy, |(x, u)| {
            if first_failure.get().is_none() {
                evaluated.set(evaluated.get() + 1);
            }
            let e = match self.evaluate_in(&x, &u, &mut work.borrow_mut()) {
                Ok(e) => e,
                Err(err) => {
                    *error.borrow_mut() = Some(err);
                    return Err(TestCaseError::fail("bad case size"));
                }
            };
            min_margin.set(min_margin.get().min(e.margin));
            max_residual.set(max_residual.get().max(e.balance_residual.abs()));
            match self.judge(&e) {
                None => Ok(()),
                Some(kind) => {
                    if first_failure.get().is_none() {
                        first_failure.set(Some(evaluated.get()));
                    }
                    Err(TestCaseError::fail(kind.to_string()))
                }
            }
        });
        if let Some(err) = error.into_inner() {
            return Err(err);
        }
        let mut report = InstantaneousReport {
            name: self.name.clone(),
            verdict: Verdict::Pass,
            cases: first_failure.get().unwrap_or(evaluated.get()),
            seed: self.seed,
            balance_checked: self.balance,
            min_margin: min_margin.get(),
            max_balance_residual: max_residual.get(),
            counterexample: None,
        };
        match result {
            Ok(()) => Ok(report),
            Err(TestError::Abort(reason)) => Err(VerifyError::Aborted {
                reason: reason.to_string(),
            }),
            Err(TestError::Fail(_, (x, u))) => {
                let e = self.evaluate_in(&x, &u, &mut work.borrow_mut())?;
                let kind = self.judge(&e).unwrap_or(ViolationKind::SupplyRate);
                report.verdict = Verdict::Violation;
                report.counterexample = Some(Counterexample {
                    state_labels: (0..x.len()).map(|i| self.block.state_label(i)).collect(),
                    x,
                    u,
                    kind,
                    hdot: e.hdot,
                    supplied: e.supplied,
                    dissipation: e.dissipation,
                    margin: e.margin,
                    balance_residual: e.balance_residual,
                    tolerance: e.tolerance,
                });
                Ok(report)
            }
        }
    }
}

/// `(Σ aᵢbᵢ, 0, Σ|aᵢbᵢ|)`.
fn dot_abs(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let (s, m) = a
        .iter()
        .zip(b)
        .fold((0.0, 0.0), |(s, m), (a, b)| (s + a * b, m + (a * b).abs()));
    (s, 0.0, m)
}
