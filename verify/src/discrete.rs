//! The audit of a sampled law: `S(x⁺) − S(x) ≤ E_k` along random short runs, with `E_k` the
//! energy the law's own held output exchanged.
//!
//! # Math
//! A [`DiscreteBlock`] behind a zero-order hold ([`phorce_core::sampled::Sampled`]) holds its
//! output `y_k` over `[t_k, t_{k+1})` and receives, at `t_{k+1}`, the energy `E_k` that entered
//! through its ports over that interval — exactly, whatever the plant did in between. It is
//! passive with storage `S` when every update satisfies
//!
//! ```text
//! S(x_{k+1}) − S(x_k) ≤ E_k
//! ```
//!
//! (the discrete-time dissipation inequality with the exact ZOH supply; cf. Stramigioli,
//! Secchi, van der Schaft & Fantuzzi, "Sampled data systems passivity and discrete port-
//! Hamiltonian systems", IEEE T-RO 21, 2005). `E_k` is not free: it is what the law's own
//! held output exchanged, `E_k = y_kᵀ ∫u dt`. The audit takes the port's input over each
//! interval at the next sample's value, `∫u dt = T u_{k+1}` (the displacement a law that
//! integrates its input sees, so a law is judged against its own picture of the motion), and
//! runs the law over random input sequences `u_0, …, u_N` from a random state, with the
//! output held at zero before the first update (as [`phorce_core::sampled::Sampled`] starts):
//!
//! ```text
//! E_{−1} = 0,   update(x_k, u_k, E_{k−1}) → (x_{k+1}, y_k),   E_k = T y_kᵀu_{k+1}.
//! ```
//!
//! Every update is checked. A held spring `y_k = K q_k`, `q_{k+1} = q_k + T u_{k+1}` then fails
//! by the energy its sampling creates, `½K(T u_{k+1})²` per interval (the `KT/2` of
//! Colgate–Schenkel, see [`crate::lti::colgate_schenkel`]), and a held damper `y_k = c u_k`
//! fails when the flow reverses within the interval (`E_k = T c u_k u_{k+1} < 0`); a law that
//! books what it receives (an energy tank) passes. The margin is `E_k − (S(x_{k+1}) − S(x_k))`,
//! the tolerance `relative · (|S(x_{k+1})| + |S(x_k)| + |E_k|) + absolute` (default `1e-10`,
//! `1e-15 J`) covers the rounding of the update (see [`Tolerance`]).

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
    /// The initial state `x_0`.
    pub x: Vec<f64>,
    /// The input samples `u_0, …, u_N`, stacked.
    pub u: Vec<f64>,
    /// The update `k` that fails (or the worst one, for a passing case).
    pub update: usize,
    /// The exchanged energy `E_{k−1}` handed to that update (from the held output) \[J\].
    pub exchanged: f64,
    /// `S` before that update \[J\].
    pub storage_before: f64,
    /// `S` after it \[J\].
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
                "\n  counterexample (shrunk): update {}: S = {:.6e} J → {:.6e} J with E = {:.6e} J from the held output: margin {:.6e} J (tolerance {:.3e} J)\n    x_0 = {:?}\n    u_0.. = {:?}",
                c.update,
                c.storage_before,
                c.storage_after,
                c.exchanged,
                c.margin,
                c.tolerance,
                c.x,
                c.u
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
    period: f64,
    tolerance: Tolerance,
}

impl<'a> DiscreteAudit<'a> {
    /// An audit of `law`: 256 cases, the default seed, `t_0 = 0`, period `T = 1 ms`,
    /// tolerance `1e-10 · scale + 1e-15 J`.
    pub fn new(law: &'a dyn DiscreteBlock) -> Self {
        Self {
            law,
            name: "law".into(),
            cases: 256,
            seed: DEFAULT_SEED,
            time: 0.0,
            period: 1e-3,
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

    /// The first sampling instant `t_0` (update `k` runs at `t_0 + kT`).
    pub fn with_time(mut self, t: f64) -> Self {
        self.time = t;
        self
    }

    /// The sampling period `T` \[s\] (the interval's displacement is `T u_{k+1}`).
    pub fn with_period(mut self, period: f64) -> Self {
        self.period = period;
        self
    }

    /// The tolerance.
    pub fn with_tolerance(mut self, tolerance: Tolerance) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Evaluates one run from `x` over the stacked input samples `u = (u_0, …, u_N)` (see the
    /// [module docs](self)) and returns its worst update (the first failing one, if any).
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] for an `x` of the wrong size or a `u` that is not `N + 1 ≥ 1`
    /// input samples; [`VerifyError::InvalidParameter`] for a bad period.
    pub fn evaluate(&self, x: &[f64], u: &[f64]) -> Result<DiscreteCase, VerifyError> {
        check_len("the discrete state x", self.law.state_dim(), x.len())?;
        let ny = port_values_len(self.law.ports());
        let samples = u.len().checked_div(ny).unwrap_or(1);
        if samples == 0 || (ny > 0 && !u.len().is_multiple_of(ny)) || (ny == 0 && !u.is_empty()) {
            return Err(VerifyError::WrongSize {
                what: "the input samples u (a multiple of the port size, at least one)".into(),
                expected: ny.max(1) * samples.max(1),
                found: u.len(),
            });
        }
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(VerifyError::InvalidParameter {
                name: "period".into(),
                requirement: "must be finite and > 0".into(),
                value: self.period,
            });
        }
        let mut xk = x.to_vec();
        let mut y = vec![0.0; ny];
        let mut exchanged = 0.0;
        let mut worst: Option<DiscreteCase> = None;
        for k in 0..samples {
            let uk = &u[k * ny..(k + 1) * ny];
            let before = self.law.storage(&xk);
            let t = self.time + k as f64 * self.period;
            self.law.update(t, &mut xk, uk, exchanged, &mut y);
            let after = self.law.storage(&xk);
            let margin = exchanged - (after - before);
            let tolerance = self
                .tolerance
                .at(after.abs() + before.abs() + exchanged.abs());
            let failing = margin.is_nan() || margin < -tolerance;
            let worse = worst
                .as_ref()
                .is_none_or(|w| margin + tolerance < w.margin + w.tolerance);
            if failing || worse {
                worst = Some(DiscreteCase {
                    x: x.to_vec(),
                    u: u.to_vec(),
                    update: k,
                    exchanged,
                    storage_before: before,
                    storage_after: after,
                    margin,
                    tolerance,
                });
            }
            if failing {
                break;
            }
            // The energy the held output exchanges over the next interval.
            exchanged = match u.get((k + 1) * ny..(k + 2) * ny) {
                Some(next) => self.period * y.iter().zip(next).map(|(a, b)| a * b).sum::<f64>(),
                None => 0.0,
            };
        }
        worst.ok_or_else(|| VerifyError::WrongSize {
            what: "the input samples u".into(),
            expected: ny.max(1),
            found: u.len(),
        })
    }

    /// Runs the audit on random `(x_0, (u_0, …, u_N))` from `strategy` (the input samples
    /// stacked; see [`held_runs`] for a strategy).
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] for cases of the wrong size, [`VerifyError::InvalidParameter`]
    /// for a bad tolerance, [`VerifyError::Aborted`] when the strategy rejects too many
    /// cases. A violation is a report, not an error.
    pub fn run<S>(&self, strategy: S) -> Result<DiscreteReport, VerifyError>
    where
        S: Strategy<Value = (Vec<f64>, Vec<f64>)>,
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
        let result = runner.run(&strategy, |(x, u)| {
            if failed_at.get().is_none() {
                evaluated.set(evaluated.get() + 1);
            }
            match self.evaluate(&x, &u) {
                Ok(c) => {
                    min_margin.set(min_margin.get().min(c.margin));
                    if fails(&c) {
                        if failed_at.get().is_none() {
                            failed_at.set(Some(evaluated.get()));
                        }
                        Err(TestCaseError::fail("S(x_{k+1}) − S(x_k) > E_k"))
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
        let cases = failed_at.get().unwrap_or(evaluated.get());
        let mut report = DiscreteReport {
            name: self.name.clone(),
            // No case evaluated (`with_cases(0)`): no evidence, never a pass.
            verdict: if cases == 0 {
                Verdict::Inconclusive
            } else {
                Verdict::Pass
            },
            cases,
            seed: self.seed,
            min_margin: min_margin.get(),
            counterexample: None,
        };
        match result {
            Ok(()) => Ok(report),
            Err(TestError::Abort(reason)) => Err(VerifyError::Aborted {
                reason: reason.to_string(),
            }),
            Err(TestError::Fail(_, (x, u))) => {
                report.verdict = Verdict::Violation;
                report.counterexample = Some(self.evaluate(&x, &u)?);
                Ok(report)
            }
        }
    }
}

/// Runs for [`DiscreteAudit::run`]: a state from `state` and `samples ≥ 1` input samples
/// from `input`, stacked.
pub fn held_runs<X, U>(
    state: X,
    input: U,
    samples: usize,
) -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> + Clone
where
    X: Strategy<Value = Vec<f64>> + Clone,
    U: Strategy<Value = Vec<f64>> + Clone,
{
    (
        state,
        proptest::collection::vec(input, samples.max(1)..=samples.max(1)),
    )
        .prop_map(|(x, us)| (x, us.concat()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use phorce_core::port::{Causality, PortSpec, Scalar};
    use proptest::prelude::*;

    fn ports() -> Vec<PortSpec> {
        vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)]
    }

    /// A sampled energy store `S = x` that holds the effort `y = ½u`: books what it
    /// receives, minus a share `loss` it burns, plus `leak·|u|` it invents.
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
            y[0] = 0.5 * u[0];
        }
    }

    fn store(loss: f64, leak: f64) -> Store {
        Store {
            loss,
            leak,
            ports: ports(),
        }
    }

    /// A held spring: `y_k = K q_k`, `q_{k+1} = q_k + T u_{k+1}`, storage `½Kq²`.
    struct HeldSpring {
        k: f64,
        period: f64,
        ports: Vec<PortSpec>,
    }

    impl DiscreteBlock for HeldSpring {
        fn ports(&self) -> &[PortSpec] {
            &self.ports
        }
        fn state_dim(&self) -> usize {
            1
        }
        fn storage(&self, x: &[f64]) -> f64 {
            0.5 * self.k * x[0] * x[0]
        }
        fn update(&self, _t: f64, x: &mut [f64], u: &[f64], _e: f64, y: &mut [f64]) {
            x[0] += self.period * u[0];
            y[0] = self.k * x[0];
        }
    }

    fn runs() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> + Clone {
        held_runs(
            prop::collection::vec(0.0..10.0f64, 1),
            prop::collection::vec(-1.0..1.0f64, 1),
            4,
        )
    }

    #[test]
    fn lossy_store_passes_leaky_store_fails() {
        let r = DiscreteAudit::new(&store(0.1, 0.0)).run(runs()).unwrap();
        assert!(r.verdict.is_pass(), "{r}");
        let r = DiscreteAudit::new(&store(0.0, 1e-3)).run(runs()).unwrap();
        assert_eq!(r.verdict, Verdict::Violation, "{r}");
        let c = r.counterexample.unwrap();
        // The leak of the failing update: 1e-3 |u_k|.
        assert!(
            (c.margin + 1e-3 * c.u[c.update].abs()).abs() < 1e-12,
            "{c:?}"
        );
        assert!(
            DiscreteAudit::new(&store(0.0, 0.0))
                .evaluate(&[1.0, 2.0], &[0.0])
                .is_err()
        );
        assert!(
            DiscreteAudit::new(&store(0.0, 0.0))
                .evaluate(&[1.0], &[])
                .is_err()
        );
    }

    #[test]
    fn a_held_spring_fails_by_the_energy_its_sampling_creates() {
        let (k, period) = (2.0e4, 1e-3);
        let law = HeldSpring {
            k,
            period,
            ports: ports(),
        };
        let audit = DiscreteAudit::new(&law).with_period(period);
        // One interval by hand: q_0 = 0.1; update 0 with u_0 = 0 holds y_0 = K q_0; u_1 = 0.5
        // moves q by T u_1, E_0 = T K q_0 u_1, ΔS = K q_0 T u_1 + ½K(T u_1)².
        let c = audit.evaluate(&[0.1], &[0.0, 0.5]).unwrap();
        assert_eq!(c.update, 1);
        let created = 0.5 * k * (period * 0.5) * (period * 0.5);
        assert!((c.margin + created).abs() < 1e-12, "{c:?}");
        let r = audit.run(runs()).unwrap();
        assert_eq!(r.verdict, Verdict::Violation, "{r}");
    }

    /// A held damper `y_k = c u_k` without storage.
    struct HeldDamper {
        c: f64,
        ports: Vec<PortSpec>,
    }

    impl DiscreteBlock for HeldDamper {
        fn ports(&self) -> &[PortSpec] {
            &self.ports
        }
        fn state_dim(&self) -> usize {
            0
        }
        fn storage(&self, _x: &[f64]) -> f64 {
            0.0
        }
        fn update(&self, _t: f64, _x: &mut [f64], u: &[f64], _e: f64, y: &mut [f64]) {
            y[0] = self.c * u[0];
        }
    }

    #[test]
    fn a_held_damper_absorbs_at_steady_flow_and_injects_when_it_reverses() {
        let law = HeldDamper {
            c: 3.0,
            ports: ports(),
        };
        let audit = DiscreteAudit::new(&law).with_period(1e-2);
        // Steady flow: E = T c u² > 0 enters and is burnt (S stays 0).
        let c = audit.evaluate(&[], &[0.5, 0.5, 0.5]).unwrap();
        assert!(c.margin >= 0.0, "{c:?}");
        // Reversal: the held c·u_k pushes along −u: E = −T c u² leaves a storage of 0.
        let c = audit.evaluate(&[], &[0.5, -0.5]).unwrap();
        assert_eq!(c.update, 1);
        assert!((c.margin + 1e-2 * 3.0 * 0.25).abs() < 1e-15, "{c:?}");
        let r = audit
            .run(held_runs(
                Just(Vec::new()),
                prop::collection::vec(-1.0..1.0f64, 1),
                3,
            ))
            .unwrap();
        assert_eq!(r.verdict, Verdict::Violation, "{r}");
    }
}
