//! Trajectory audits: the integral dissipation inequality along a recorded run.
//!
//! # Math
//! Integrating `Ḣ ≤ yᵀu` over `[0, t]` gives the dissipation inequality in integral form
//! (Willems 1972; van der Schaft 2017, def. 3.1.2)
//!
//! ```text
//! H(t) − H(0) ≤ E_s(t) − E_s(0),    E_s(t) = ∫₀ᵗ yᵀu dτ,
//! ```
//!
//! checked at every sample of an [`EnergySeries`] (per block, or for a group of blocks such
//! as "the controller side": storages and supplies add, and the internal port energies
//! cancel in pairs because the Dirac structures between the members are lossless). The
//! margin is `m(t) = E_s(t) − E_s(0) − (H(t) − H(0))`; a sample violates when
//! `m(t) < −tol(t)` with `tol(t) = relative · (|H(t)| + |H(0)| + |ΔE_s(t)| + |ΔE_d(t)|) +
//! absolute`: the ledger's energies carry the integrator's error, which grows with the
//! energies exchanged, so the default relative tolerance `1e-6` must be chosen against the
//! integrator and the step (the ledger residual `ΔH + ΔE_d − ΔE_s` of a correct run measures
//! that error; pass [`Tolerance`] explicitly for coarse runs).
//!
//! For a sampled controller under zero-order hold the balance is exact per sample
//! ([`phorce_core::sampled`]): with the storage `S_k` at `t_k` and the energy `E_k` that
//! entered through the ports over `[t_k, t_{k+1})`, passivity is
//! `S_{k+1} − S_k ≤ E_k` for every `k` ([`audit_discrete`]), with no integration error to
//! allow for beyond round-off (default relative tolerance `1e-12`).

use core::fmt;

use crate::error::VerifyError;
use crate::verdict::{Tolerance, Verdict};

/// One sample of a block's energy account.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergySample {
    /// Time \[s\].
    pub t: f64,
    /// Storage `H(t)` \[J\].
    pub storage: f64,
    /// Cumulative energy supplied through the ports, `∫ yᵀu` \[J\].
    pub supplied: f64,
    /// Cumulative dissipated energy `∫ d` \[J\] (only for the report: the audit needs none).
    pub dissipated: f64,
}

impl EnergySample {
    /// A sample from a ledger row of [`phorce_core::ledger::EnergyLedger`] at time `t` (a
    /// snapshot of a run; the [`crate::recorder::Recorder`] takes them at every step).
    pub fn from_row(t: f64, row: &phorce_core::ledger::LedgerRow) -> Self {
        Self {
            t,
            storage: row.storage,
            supplied: row.supplied_total(),
            dissipated: row.dissipated,
        }
    }
}

/// The energy account of one block or group along a run.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergySeries {
    /// The block's or group's name.
    pub name: String,
    /// The samples, in time order.
    pub samples: Vec<EnergySample>,
}

impl EnergySeries {
    /// A series from `(t, H, E_supplied)` triples (dissipation unknown, set to 0).
    pub fn from_triples(name: impl Into<String>, rows: &[(f64, f64, f64)]) -> Self {
        Self {
            name: name.into(),
            samples: rows
                .iter()
                .map(|&(t, storage, supplied)| EnergySample {
                    t,
                    storage,
                    supplied,
                    dissipated: 0.0,
                })
                .collect(),
        }
    }

    /// The sum of several series sampled at the same times (a group of blocks).
    ///
    /// # Errors
    /// [`VerifyError::InvalidRecord`] when the series are empty or have different lengths.
    pub fn sum(name: impl Into<String>, parts: &[&EnergySeries]) -> Result<Self, VerifyError> {
        let name = name.into();
        let Some(first) = parts.first() else {
            return Err(VerifyError::InvalidRecord {
                what: name,
                reason: "a group needs at least one member".into(),
            });
        };
        let mut samples = first.samples.clone();
        for p in &parts[1..] {
            if p.samples.len() != samples.len() {
                return Err(VerifyError::InvalidRecord {
                    what: name,
                    reason: format!(
                        "`{}` has {} samples, `{}` has {}",
                        first.name,
                        samples.len(),
                        p.name,
                        p.samples.len()
                    ),
                });
            }
            for (s, o) in samples.iter_mut().zip(&p.samples) {
                s.storage += o.storage;
                s.supplied += o.supplied;
                s.dissipated += o.dissipated;
            }
        }
        Ok(Self { name, samples })
    }
}

/// The worst violation of an audit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorstViolation {
    /// Time of the sample (or the start of the sample interval) \[s\].
    pub t: f64,
    /// By how much the inequality fails beyond its tolerance \[J\] (positive).
    pub amount: f64,
    /// The margin there \[J\] (negative).
    pub margin: f64,
}

/// The outcome of a trajectory audit.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryReport {
    /// The block or group.
    pub name: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The number of samples (or sample intervals, for the discrete audit) checked.
    pub samples: usize,
    /// The smallest margin \[J\] and when.
    pub min_margin: (f64, f64),
    /// The margin at the last sample \[J\] (for the discrete audit: of the summed balance).
    pub final_margin: f64,
    /// The largest violation beyond the tolerance, if any.
    pub worst: Option<WorstViolation>,
    /// The number of samples that violate.
    pub violations: usize,
}

impl fmt::Display for TrajectoryReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "trajectory audit of `{}`: {} over {} samples; smallest margin {:.6e} J at t = {:.6} s, final margin {:.6e} J",
            self.name,
            self.verdict,
            self.samples,
            self.min_margin.1,
            self.min_margin.0,
            self.final_margin
        )?;
        if let Some(w) = &self.worst {
            write!(
                f,
                "; {} violating samples, worst at t = {:.6} s by {:.6e} J (margin {:.6e} J)",
                self.violations, w.t, w.amount, w.margin
            )?;
        }
        Ok(())
    }
}

/// The default tolerance of [`audit_series`]: `1e-6 · scale + 1e-9 J`.
pub const DEFAULT_TOLERANCE: Tolerance = Tolerance::new(1e-6, 1e-9);

/// The default tolerance of [`audit_discrete`]: `1e-12 · scale + 1e-15 J` (round-off only).
pub const DEFAULT_DISCRETE_TOLERANCE: Tolerance = Tolerance::new(1e-12, 1e-15);

struct Tally {
    min: (f64, f64),
    worst: Option<WorstViolation>,
    violations: usize,
}

impl Tally {
    fn new() -> Self {
        Self {
            min: (f64::NAN, f64::INFINITY),
            worst: None,
            violations: 0,
        }
    }

    fn add(&mut self, t: f64, margin: f64, tol: f64) {
        if margin < self.min.1 || margin.is_nan() {
            self.min = (t, margin);
        }
        let amount = -margin - tol;
        if amount > 0.0 || margin.is_nan() {
            self.violations += 1;
            let amount = if margin.is_nan() {
                f64::INFINITY
            } else {
                amount
            };
            if self.worst.is_none_or(|w| amount > w.amount) {
                self.worst = Some(WorstViolation { t, amount, margin });
            }
        }
    }

    fn report(self, name: &str, samples: usize, final_margin: f64) -> TrajectoryReport {
        TrajectoryReport {
            name: name.into(),
            verdict: if self.violations == 0 {
                Verdict::Pass
            } else {
                Verdict::Violation
            },
            samples,
            min_margin: self.min,
            final_margin,
            worst: self.worst,
            violations: self.violations,
        }
    }
}

/// Audits `H(t) − H(0) ≤ E_s(t) − E_s(0) + tol(t)` at every sample (see the
/// [module docs](self)).
///
/// # Errors
/// [`VerifyError::InvalidRecord`] for an empty series, [`VerifyError::InvalidParameter`] for
/// a bad tolerance.
pub fn audit_series(
    series: &EnergySeries,
    tolerance: Tolerance,
) -> Result<TrajectoryReport, VerifyError> {
    tolerance.check()?;
    let Some(first) = series.samples.first() else {
        return Err(VerifyError::InvalidRecord {
            what: series.name.clone(),
            reason: "no samples".into(),
        });
    };
    let mut tally = Tally::new();
    let mut last = 0.0;
    for s in &series.samples {
        let dh = s.storage - first.storage;
        let ds = s.supplied - first.supplied;
        let dd = s.dissipated - first.dissipated;
        let margin = ds - dh;
        let scale = s.storage.abs() + first.storage.abs() + ds.abs() + dd.abs();
        tally.add(s.t, margin, tolerance.at(scale));
        last = margin;
    }
    Ok(tally.report(&series.name, series.samples.len(), last))
}

/// One sample interval of a sampled (ZOH) block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteSample {
    /// The sampling instant `t_k` \[s\].
    pub t: f64,
    /// The storage `S_k` at `t_k` \[J\].
    pub storage: f64,
    /// The energy `E_k` that entered through the ports over `[t_k, t_{k+1})` \[J\].
    pub exchanged: f64,
}

/// Audits the exact discrete balance `S_{k+1} − S_k ≤ E_k + tol` for every interval (the last
/// sample's `exchanged` is not used), with
/// `tol = relative · (|S_{k+1}| + |S_k| + |E_k|) + absolute`. The final margin is that of the
/// summed balance `S_N − S_0 ≤ Σ E_k`.
///
/// # Errors
/// [`VerifyError::InvalidRecord`] for fewer than two samples, [`VerifyError::InvalidParameter`]
/// for a bad tolerance.
pub fn audit_discrete(
    name: &str,
    samples: &[DiscreteSample],
    tolerance: Tolerance,
) -> Result<TrajectoryReport, VerifyError> {
    tolerance.check()?;
    if samples.len() < 2 {
        return Err(VerifyError::InvalidRecord {
            what: name.into(),
            reason: format!("needs at least two samples, got {}", samples.len()),
        });
    }
    let mut tally = Tally::new();
    let mut total = 0.0;
    for w in samples.windows(2) {
        let (a, b) = (w[0], w[1]);
        let margin = a.exchanged - (b.storage - a.storage);
        total += a.exchanged;
        let scale = a.storage.abs() + b.storage.abs() + a.exchanged.abs();
        tally.add(a.t, margin, tolerance.at(scale));
    }
    let last = samples.len() - 1;
    let final_margin = total - (samples[last].storage - samples[0].storage);
    Ok(tally.report(name, last, final_margin))
}

/// The discrete samples of a series taken every `stride` samples: `S_k` is the storage at the
/// sample and `E_k` the supply between it and the next one.
///
/// # Errors
/// [`VerifyError::InvalidParameter`] for `stride = 0`.
pub fn discrete_samples(
    series: &EnergySeries,
    stride: usize,
) -> Result<Vec<DiscreteSample>, VerifyError> {
    if stride == 0 {
        return Err(VerifyError::InvalidParameter {
            name: "stride".into(),
            requirement: "must be >= 1".into(),
            value: 0.0,
        });
    }
    let picked: Vec<&EnergySample> = series.samples.iter().step_by(stride).collect();
    Ok(picked
        .iter()
        .enumerate()
        .map(|(k, s)| DiscreteSample {
            t: s.t,
            storage: s.storage,
            exchanged: picked.get(k + 1).map_or(0.0, |n| n.supplied - s.supplied),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_series_that_creates_energy_fails_where_it_does() {
        // Storage grows by 1 J at t = 2 without any supply.
        let rows = [
            (0.0, 1.0, 0.0),
            (1.0, 1.5, 0.5),
            (2.0, 2.5, 0.5),
            (3.0, 2.5, 1.5),
        ];
        let r = audit_series(&EnergySeries::from_triples("b", &rows), DEFAULT_TOLERANCE).unwrap();
        assert_eq!(r.verdict, Verdict::Violation, "{r}");
        let w = r.worst.unwrap();
        assert_eq!(w.t, 2.0);
        assert!((w.margin + 1.0).abs() < 1e-12);
        assert_eq!(r.violations, 1);
        assert_eq!(r.final_margin, 0.0);
        let ok = [(0.0, 1.0, 0.0), (1.0, 1.2, 0.5)];
        let r = audit_series(&EnergySeries::from_triples("b", &ok), DEFAULT_TOLERANCE).unwrap();
        assert!(
            r.verdict.is_pass() && (r.min_margin.1 - 0.0).abs() < 1e-15,
            "{r}"
        );
    }

    #[test]
    fn discrete_balance() {
        let s = |t, storage, exchanged| DiscreteSample {
            t,
            storage,
            exchanged,
        };
        let ok = [s(0.0, 1.0, 0.5), s(1e-3, 1.5, -0.2), s(2e-3, 1.2, 0.0)];
        let r = audit_discrete("tank", &ok, DEFAULT_DISCRETE_TOLERANCE).unwrap();
        assert!(r.verdict.is_pass(), "{r}");
        let bad = [s(0.0, 1.0, 0.5), s(1e-3, 1.5 + 1e-9, 0.0)];
        let r = audit_discrete("tank", &bad, DEFAULT_DISCRETE_TOLERANCE).unwrap();
        assert!(r.verdict.is_violation(), "{r}");
        assert!(audit_discrete("tank", &bad[..1], DEFAULT_DISCRETE_TOLERANCE).is_err());
    }

    #[test]
    fn groups_sum() {
        let a = EnergySeries::from_triples("a", &[(0.0, 1.0, 0.0), (1.0, 2.0, 1.0)]);
        let b = EnergySeries::from_triples("b", &[(0.0, 1.0, 0.0), (1.0, 0.0, -1.0)]);
        let g = EnergySeries::sum("ab", &[&a, &b]).unwrap();
        assert_eq!(g.samples[1].storage, 2.0);
        assert_eq!(g.samples[1].supplied, 0.0);
        let c = EnergySeries::from_triples("c", &[(0.0, 1.0, 0.0)]);
        assert!(EnergySeries::sum("ac", &[&a, &c]).is_err());
    }
}
