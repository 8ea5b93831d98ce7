//! The instantaneous audit of a sampled law: `S(x⁺) − S(x) ≤ E_k` for random states, inputs
//! and exchanged energies.
//!
//! # Math
//! A [`DiscreteBlock`] behind a zero-order hold ([`phorce_core::sampled::Sampled`]) receives,
//! at each sampling instant, the energy `E_k` that entered through its ports over the last
//! period — exactly, whatever the plant did in between. It is passive with storage `S` when
//! every update satisfies
//!
//! ```text
//! S(x_{k+1}) − S(x_k) ≤ E_k
//! ```
//!
//! (the discrete-time dissipation inequality with the exact ZOH supply; cf. Stramigioli,
//! Secchi, van der Schaft & Fantuzzi, "Sampled data systems passivity and discrete port-
//! Hamiltonian systems", IEEE T-RO 21, 2005). Since `E_k` depends on the plant, the audit
//! draws it independently of `(x, u)`: a law must be passive for every `E_k` it can be
//! handed. The margin is `E_k − (S(x⁺) − S(x))`; the tolerance
//! `relative · (|S(x⁺)| + |S(x)| + |E_k|) + absolute` (default `1e-10`, `1e-15 J`) covers the
//! rounding of the update (see [`Tolerance`]).

use core::cell::{Cell, RefCell};
use core::fmt;

use phorce_core::block::port_values_len;
use phorce_core::sampled::DiscreteBlock;
use proptest::strategy::Strategy;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestCaseError, TestError, TestRunner};

use crate::error::{VerifyError, check_len};
use crate::instantaneous::DEFAULT_SEED;
use crate::verdict::{Tolerance, Verdict};

/// One audited update.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteCase {
    /// The state before the update.
    pub x: Vec<f64>,
    /// The input at the sampling instant.
    pub u: Vec<f64>,
    /// The exchanged energy `E_k` handed to the law \[J\].
    pub exchanged: f64,
    /// `S(x)` \[J\].
    pub storage_before: f64,
    /// `S(x⁺)` \[J\].
    pub storage_after: f64,
    /// `E_k − (S(x⁺) − S(x))` \[J\].
    pub margin: f64,
    /// The tolerance of the case \[J\].
    pub tolerance: f64,
}

/// The outcome of a [`DiscreteAudit`].
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteReport {
    /// The law's name.
    pub name: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The number of generated cases evaluated (up to the first failure).
    pub cases: u32,
    /// The seed.
    pub seed: u64,
    /// The smallest margin among all evaluated cases \[J\].
    pub min_margin: f64,
    /// The shrunk failing update, for a violation.
    pub counterexample: Option<DiscreteCase>,
}

impl fmt::Display for DiscreteReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "discrete audit of `{}`: {} ({} cases, seed {:#x}); smallest margin E_k − ΔS = {:.6e} J",
            self.name, self.verdict, self.cases, self.seed, self.min_margin
        )?;
        if let Some(c) = &self.counterexample {
            write!(
                f,
                "\n  counterexample (shrunk): S(x) = {:.6e} J → S(x⁺) = {:.6e} J with E_k = {:.6e} J: margin {:.6e} J (tolerance {:.3e} J)\n    x = {:?}\n    u = {:?}",
                c.storage_before, c.storage_after, c.exchanged, c.margin, c.tolerance, c.x, c.u
            )?;
        }
        Ok(())
    }
}

/// An audit of a sampled law's update (see the [module docs](self)).
pub struct DiscreteAudit<'a> {
    law: &'a dyn DiscreteBlock,
    name: String,
    cases: u32,
    seed: u64,
    time: f64,
    tolerance: Tolerance,
}

impl<'a> DiscreteAudit<'a> {
    /// An audit of `law`: 256 cases, the default seed, `t = 0`, tolerance `1e-10 · scale +
    /// 1e-15 J`.
    pub fn new(law: &'a dyn DiscreteBlock) -> Self {
        Self {
            law,
            name: "law".into(),
            cases: 256,
            seed: DEFAULT_SEED,
            time: 0.0,
            tolerance: Tolerance::new(1e-10, 1e-15),
        }
    }

    /// Names the law in the report.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The number of random cases.
    pub fn with_cases(mut self, cases: u32) -> Self {
        self.cases = cases;
        self
    }

    /// The seed of the random cases.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The sampling instant `t` passed to the update.
    pub fn with_time(mut self, t: f64) -> Self {
        self.time = t;
        self
    }

    /// The tolerance.
    pub fn with_tolerance(mut self, tolerance: Tolerance) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Evaluates one update.
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] for `x` or `u` of the wrong size.
    pub fn evaluate(
        &self,
        x: &[f64],
        u: &[f64],
        exchanged: f64,
    ) -> Result<DiscreteCase, VerifyError> {
        check_len("the discrete state x", self.law.state_dim(), x.len())?;
        let ny = port_values_len(self.law.ports());
        check_len("the input u", ny, u.len())?;
        let before = self.law.storage(x);
        let mut xn = x.to_vec();
        let mut y = vec![0.0; ny];
        self.law.update(self.time, &mut xn, u, exchanged, &mut y);
        let after = self.law.storage(&xn);
        let margin = exchanged - (after - before);
        Ok(DiscreteCase {
            x: x.to_vec(),
            u: u.to_vec(),
            exchanged,
            storage_before: before,
            storage_after: after,
            margin,
            tolerance: self
                .tolerance
                .at(after.abs() + before.abs() + exchanged.abs()),
        })
    }

    /// Runs the audit on random `(x, u, E_k)` from `strategy`.
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] for cases of the wrong size, [`VerifyError::InvalidParameter`]
    /// for a bad tolerance, [`VerifyError::Aborted`] when the strategy rejects too many
    /// cases. A violation is a report, not an error.
    pub fn run<S>(&self, strategy: S) -> Result<DiscreteReport, VerifyError>
    where
        S: Strategy<Value = (Vec<f64>, Vec<f64>, f64)>,
    {
        self.tolerance.check()?;
        let mut runner = TestRunner::new(Config {
            cases: self.cases,
            rng_seed: RngSeed::Fixed(self.seed),
            rng_algorithm: RngAlgorithm::ChaCha,
            failure_persistence: None,
            ..Config::default()
        });
        let error = RefCell::new(None);
        let evaluated = Cell::new(0u32);
        let failed_at = Cell::new(None::<u32>);
        let min_margin = Cell::new(f64::INFINITY);
        let fails = |c: &DiscreteCase| c.margin.is_nan() || c.margin < -c.tolerance;
        let result = runner.run(&strategy, |(x, u, e)| {
            if failed_at.get().is_none() {
                evaluated.set(evaluated.get() + 1);
            }
            match self.evaluate(&x, &u, e) {
                Ok(c) => {
                    min_margin.set(min_margin.get().min(c.margin));
                    if fails(&c) {
                        if failed_at.get().is_none() {
                            failed_at.set(Some(evaluated.get()));
                        }
                        Err(TestCaseError::fail("S(x⁺) − S(x) > E_k"))
                    } else {
                        Ok(())
                    }
                }
                Err(err) => {
                    *error.borrow_mut() = Some(err);
                    Err(TestCaseError::fail("bad case size"))
                }
            }
        });
        if let Some(err) = error.into_inner() {
            return Err(err);
        }
        let mut report = DiscreteReport {
            name: self.name.clone(),
            verdict: Verdict::Pass,
            cases: failed_at.get().unwrap_or(evaluated.get()),
            seed: self.seed,
            min_margin: min_margin.get(),
            counterexample: None,
        };
        match result {
            Ok(()) => Ok(report),
            Err(TestError::Abort(reason)) => Err(VerifyError::Aborted {
                reason: reason.to_string(),
            }),
            Err(TestError::Fail(_, (x, u, e))) => {
                report.verdict = Verdict::Violation;
                report.counterexample = Some(self.evaluate(&x, &u, e)?);
                Ok(report)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use phorce_core::port::{Causality, PortSpec, Scalar};
    use proptest::prelude::*;

    /// A sampled energy store `S = x`: books what it receives, minus a share `loss` it burns,
    /// plus `leak` it invents.
    struct Store {
        loss: f64,
        leak: f64,
        ports: Vec<PortSpec>,
    }

    impl DiscreteBlock for Store {
        fn ports(&self) -> &[PortSpec] {
            &self.ports
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn storage(&self, x: &[f64]) -> f64 {
            x[0]
        }
        fn update(&self, _t: f64, x: &mut [f64], u: &[f64], e: f64, y: &mut [f64]) {
            x[0] += e - self.loss * e.abs() + self.leak * u[0].abs();
            y[0] = u[0];
        }
    }

    fn store(loss: f64, leak: f64) -> Store {
        Store {
            loss,
            leak,
            ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
        }
    }

    fn cases() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, f64)> {
        (
            prop::collection::vec(0.0..10.0f64, 1),
            prop::collection::vec(-1.0..1.0f64, 1),
            -1.0..1.0f64,
        )
    }

    #[test]
    fn lossy_store_passes_leaky_store_fails() {
        let r = DiscreteAudit::new(&store(0.1, 0.0)).run(cases()).unwrap();
        assert!(r.verdict.is_pass(), "{r}");
        let r = DiscreteAudit::new(&store(0.0, 1e-3)).run(cases()).unwrap();
        assert_eq!(r.verdict, Verdict::Violation, "{r}");
        let c = r.counterexample.unwrap();
        assert!((c.margin + 1e-3 * c.u[0].abs()).abs() < 1e-12, "{c:?}");
        assert!(
            DiscreteAudit::new(&store(0.0, 0.0))
                .evaluate(&[1.0, 2.0], &[0.0], 0.0)
                .is_err()
        );
    }
}
