//! Impedance gains within validated ranges.

use nalgebra::{DMatrix, Matrix3};
use proptest::prelude::*;

use super::{check_range, spd_matrix};
use crate::error::VerifyError;

/// Cartesian impedance gains.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpedanceGains {
    /// Translational stiffness, symmetric positive definite \[N/m\].
    pub translational: Matrix3<f64>,
    /// Rotational stiffness, symmetric positive definite \[N·m/rad\].
    pub rotational: Matrix3<f64>,
    /// The damping ratio of the damping design (1 = critical).
    pub damping_ratio: f64,
}

/// The ranges of [`impedance_gains`]: the eigenvalues of each stiffness and the damping ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainRanges {
    /// Eigenvalue range of the translational stiffness \[N/m\].
    pub translational: (f64, f64),
    /// Eigenvalue range of the rotational stiffness \[N·m/rad\].
    pub rotational: (f64, f64),
    /// Damping ratio range.
    pub damping_ratio: (f64, f64),
}

impl Default for GainRanges {
    /// 50-5000 N/m, 5-300 N·m/rad, damping ratio 0.3-1.5: the range of stiffnesses a
    /// torque-controlled arm renders stably at 1 kHz (the paper's Table I uses 1000-2000 N/m
    /// and about 100 N·m/rad) and damping ratios from under- to over-damped.
    fn default() -> Self {
        Self {
            translational: (50.0, 5000.0),
            rotational: (5.0, 300.0),
            damping_ratio: (0.3, 1.5),
        }
    }
}

/// Random gains within `ranges`: stiffnesses are rotated diagonals (non-diagonal SPD
/// matrices) with eigenvalues log-uniform in their ranges.
///
/// # Errors
/// [`VerifyError::InvalidParameter`] for an empty or non-positive range.
pub fn impedance_gains(
    ranges: GainRanges,
) -> Result<impl Strategy<Value = ImpedanceGains> + Clone, VerifyError> {
    let (t, r, z) = (
        ranges.translational,
        ranges.rotational,
        ranges.damping_ratio,
    );
    check_range("damping ratio", z.0, z.1, false)?;
    let fixed = |m: DMatrix<f64>| Matrix3::from_fn(|i, j| m[(i, j)]);
    Ok((
        spd_matrix(3, t.0, t.1)?,
        spd_matrix(3, r.0, r.1)?,
        z.0..=z.1,
    )
        .prop_map(move |(kt, kr, zeta)| ImpedanceGains {
            translational: fixed(kt),
            rotational: fixed(kr),
            damping_ratio: zeta,
        }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::test_runner::{Config, RngSeed, TestRunner};

    #[test]
    fn gains_stay_in_their_ranges() {
        let ranges = GainRanges::default();
        let mut r = TestRunner::new(Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(4),
            failure_persistence: None,
            ..Config::default()
        });
        r.run(&impedance_gains(ranges).unwrap(), |g| {
            let e = g.translational.symmetric_eigenvalues();
            // Rotation round-off: a few ulps of the largest eigenvalue.
            prop_assert!(e.min() >= 50.0 - 1e-9 && e.max() <= 5000.0 * (1.0 + 1e-12));
            let e = g.rotational.symmetric_eigenvalues();
            prop_assert!(e.min() >= 5.0 - 1e-10 && e.max() <= 300.0 * (1.0 + 1e-12));
            prop_assert!((0.3..=1.5).contains(&g.damping_ratio));
            Ok(())
        })
        .unwrap();
        let bad = GainRanges {
            damping_ratio: (0.0, 1.0),
            ..ranges
        };
        assert!(impedance_gains(bad).is_err());
    }
}
