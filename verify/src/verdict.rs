//! Verdicts and tolerances shared by every audit.

use core::fmt;

/// The outcome of an audit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// Every checked case satisfied the inequality within its tolerance.
    Pass,
    /// At least one case violated it by more than its tolerance; the report says where.
    Violation,
    /// Neither a witness of a violation nor a certificate of passivity was found: the LTI
    /// test's level-set iteration did not settle, an instantaneous audit judged no case
    /// (every case at a kink of the storage, or none evaluated), or a discrete audit
    /// evaluated none.
    Inconclusive,
}

impl Verdict {
    /// True for [`Verdict::Pass`].
    pub fn is_pass(self) -> bool {
        self == Verdict::Pass
    }

    /// True for [`Verdict::Violation`].
    pub fn is_violation(self) -> bool {
        self == Verdict::Violation
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Pass => "PASS",
            Verdict::Violation => "VIOLATION",
            Verdict::Inconclusive => "INCONCLUSIVE",
        })
    }
}

/// A tolerance `relative · scale + absolute`, where each audit documents its `scale` (the
/// magnitudes of the terms it compares).
///
/// # Math
/// Comparing two computed sums `a ≤ b` in floating point is only meaningful up to their
/// rounding error, which is proportional to the magnitudes of the summed terms, not to
/// `|a − b|`: a sum of `n` terms `tᵢ` has an error below `n·ε·Σ|tᵢ|` (Higham, *Accuracy and
/// Stability of Numerical Algorithms*, 2nd ed., 2002, eq. (4.4)), with `ε ≈ 1.1e-16`. So the
/// tolerance scales with the magnitudes involved, and `absolute` only guards exact zeros.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// The factor on the scale of the compared terms.
    pub relative: f64,
    /// A floor, in the unit of the compared quantity (W for rates, J for energies).
    pub absolute: f64,
}

impl Tolerance {
    /// A tolerance `relative · scale + absolute`.
    pub const fn new(relative: f64, absolute: f64) -> Self {
        Self { relative, absolute }
    }

    /// The tolerance for terms of magnitude `scale`.
    pub fn at(&self, scale: f64) -> f64 {
        self.relative * scale.abs() + self.absolute
    }

    pub(crate) fn check(&self) -> Result<(), crate::VerifyError> {
        for (name, v) in [
            ("tolerance.relative", self.relative),
            ("tolerance.absolute", self.absolute),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(crate::VerifyError::InvalidParameter {
                    name: name.into(),
                    requirement: "must be finite and >= 0".into(),
                    value: v,
                });
            }
        }
        Ok(())
    }
}
