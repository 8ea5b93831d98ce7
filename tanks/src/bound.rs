//! The caller's bound on the port displacement per interval, and the energy of a held effort.
//!
//! Both are what make the sampled tank exact (see [`SampledTank`](crate::SampledTank)): under
//! zero-order hold a held effort `w` exchanges exactly `wᵀΔx` over an interval, and a bound
//! `|Δxᵢ| ≤ δᵢ` bounds that exchange before the interval starts.

use nalgebra::{DefaultAllocator, Dim, OVector, allocator::Allocator};

use crate::config::{non_negative, positive};
use crate::error::TankError;

/// The energy a held effort exchanges over a displacement, `eᵀ Δx` \[J\].
///
/// Under zero-order hold this is the exact integral of the port power over the interval
/// (effort held, flow integrated). Use it to compute the dissipated energy passed to
/// [`SampledTank::tick`](crate::SampledTank::tick): `dissipated = −held_work(&d_k, &Δx)` for a dissipative effort `d_k`
/// applied to the robot.
pub fn held_work<D: Dim>(effort: &OVector<f64, D>, displacement: &OVector<f64, D>) -> f64
where
    DefaultAllocator: Allocator<D>,
{
    effort.dot(displacement)
}

/// A bound on the port displacement over one interval, `|Δxᵢ| ≤ δᵢ` per axis.
///
/// # Math
///
/// `|wᵀΔx| ≤ Σᵢ |wᵢ| δᵢ` for every admissible `Δx`: the worst-case energy a held effort `w` can
/// deliver over one interval ([`DisplacementBound::worst_case_energy`]).
///
/// # Units
///
/// Those of the port's displacement: m and rad for a Cartesian port (linear part first), rad
/// for a joint port.
///
/// # Errors
///
/// A component that is non-finite or negative (field `"tank.displacement_bound"`,
/// `"tank.max_flow"`, `"tank.period"`).
#[derive(Debug, Clone, PartialEq)]
pub struct DisplacementBound<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    per_axis: OVector<f64, D>,
}

impl<D: Dim> DisplacementBound<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// A bound from per-axis maxima `δᵢ ≥ 0`.
    ///
    /// # Errors
    ///
    /// See the type's `# Errors`.
    pub fn try_new(per_axis: OVector<f64, D>) -> Result<Self, TankError> {
        for &d in per_axis.iter() {
            non_negative("tank.displacement_bound", d)?;
        }
        Ok(Self { per_axis })
    }

    /// A bound from flow limits over one period: `δᵢ = |ẋ_max,ᵢ| · h`.
    ///
    /// # Errors
    ///
    /// `period` non-finite or `<= 0`; a flow limit non-finite or negative.
    pub fn from_flow_limits(max_flow: OVector<f64, D>, period: f64) -> Result<Self, TankError> {
        let h = positive("tank.period", period)?;
        for &v in max_flow.iter() {
            non_negative("tank.max_flow", v)?;
        }
        Ok(Self {
            per_axis: max_flow * h,
        })
    }

    /// The per-axis maxima `δ`.
    pub fn per_axis(&self) -> &OVector<f64, D> {
        &self.per_axis
    }

    /// `Σᵢ |wᵢ| δᵢ`: the most energy `w`, held over one interval, can deliver \[J\].
    pub fn worst_case_energy(&self, effort: &OVector<f64, D>) -> f64 {
        effort
            .iter()
            .zip(self.per_axis.iter())
            .map(|(w, d)| w.abs() * d)
            .sum()
    }

    /// Whether `|Δxᵢ| ≤ δᵢ` for every axis.
    pub fn admits(&self, displacement: &OVector<f64, D>) -> bool {
        displacement
            .iter()
            .zip(self.per_axis.iter())
            .all(|(x, d)| x.abs() <= *d)
    }

    /// Copy `other`'s maxima into `self` (same dimension; no allocation).
    pub(crate) fn copy_from(&mut self, other: &Self) {
        if self.per_axis.len() == other.per_axis.len() {
            self.per_axis.copy_from(&other.per_axis);
        }
    }

    /// `maxᵢ |Δxᵢ| / δᵢ`: how much of the bound the displacement used (`> 1` when it is
    /// violated; `∞` for a non-zero displacement on an axis with `δᵢ = 0`, `0/0` counts as 0).
    pub fn ratio(&self, displacement: &OVector<f64, D>) -> f64 {
        displacement
            .iter()
            .zip(self.per_axis.iter())
            .map(|(x, d)| {
                if x.abs() == 0.0 {
                    0.0
                } else if *d == 0.0 {
                    f64::INFINITY
                } else {
                    x.abs() / d
                }
            })
            .fold(0.0, f64::max)
    }
}

/// A bound on the port's acceleration, from which the sampled tank derives each interval's
/// displacement bound from the flow it measures at the tick.
///
/// # Math
///
/// If `|ẍᵢ(t)| ≤ aᵢ` over `[t_k, t_k + h]` then, exactly,
///
/// ```text
/// |Δxᵢ| = |ẋᵢ(t_k) h + ∫_{t_k}^{t_k+h} (t_k + h − σ) ẍᵢ(σ) dσ| ≤ |ẋᵢ(t_k)| h + ½ aᵢ h² =: δᵢ,k,
/// ```
///
/// so the reservation `Σᵢ |wᵢ| δᵢ,k` of [`SampledTank`](crate::SampledTank) follows the
/// motion the tick measures instead of a worst-case speed: at rest it shrinks to the
/// acceleration term, and a speed above any fixed limit is covered as soon as it is measured.
/// The assumption left is the acceleration bound `aᵢ`; a displacement that exceeds `δᵢ,k` is
/// still detected and booked as a violation.
///
/// # Units
///
/// Those of the port's flow per second (rad/s² for a joint port); the period in s.
///
/// # Errors
///
/// A bound non-finite or negative (`"tank.max_acceleration"`), a period non-finite or
/// `<= 0` (`"tank.period"`).
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationBound<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// `½ aᵢ h²` per axis.
    curvature: OVector<f64, D>,
    period: f64,
}

impl<D: Dim> AccelerationBound<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// The bound `|ẍᵢ| ≤ aᵢ` for intervals of length `period`.
    ///
    /// # Errors
    ///
    /// See the type's `# Errors`.
    pub fn try_new(max_acceleration: OVector<f64, D>, period: f64) -> Result<Self, TankError> {
        let h = positive("tank.period", period)?;
        for &a in max_acceleration.iter() {
            non_negative("tank.max_acceleration", a)?;
        }
        Ok(Self {
            curvature: max_acceleration * (0.5 * h * h),
            period: h,
        })
    }

    /// The interval length `h` \[s\].
    pub fn period(&self) -> f64 {
        self.period
    }

    /// `½ aᵢ h²`, the displacement bound at rest.
    pub fn at_rest(&self) -> &OVector<f64, D> {
        &self.curvature
    }

    /// Write `δᵢ,k = |ẋᵢ| h + ½ aᵢ h²` into `out`; `false` (and `out` untouched) when `flow`
    /// is mis-sized or not finite.
    ///
    /// # Allocation
    ///
    /// None.
    pub fn displacement_bound_into(
        &self,
        flow: &OVector<f64, D>,
        out: &mut DisplacementBound<D>,
    ) -> bool {
        let n = self.curvature.len();
        if flow.len() != n || out.per_axis.len() != n || !flow.iter().all(|v| v.is_finite()) {
            return false;
        }
        for i in 0..n {
            out.per_axis[i] = flow[i].abs() * self.period + self.curvature[i];
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{U6, Vector1, Vector6};

    #[test]
    fn worst_case_bounds_every_admissible_exchange() {
        let b = DisplacementBound::try_new(Vector6::new(1e-3, 2e-3, 0.0, 1e-2, 0.0, 5e-3)).unwrap();
        let w = Vector6::new(10.0, -20.0, 1e6, 0.5, -3.0, 2.0);
        let worst = b.worst_case_energy(&w);
        assert!((worst - (0.01 + 0.04 + 0.005 + 0.01)).abs() < 1e-15);
        // The extreme displacement aligned with w attains it; it is admitted.
        let dx = b.per_axis().component_mul(&w.map(f64::signum));
        assert!(b.admits(&dx));
        assert!((held_work(&w, &dx) - worst).abs() < 1e-15);
        let mut out = dx;
        out[0] *= 1.0 + 1e-12;
        assert!(!b.admits(&out));
        assert!(!b.admits(&Vector6::repeat(f64::NAN)));
        let one = DisplacementBound::try_new(Vector1::new(0.5)).unwrap();
        assert!(one.admits(&Vector1::new(-0.5)));
    }

    #[test]
    fn acceleration_bound_covers_every_motion_within_it() {
        // Closed form: from speed v with constant acceleration ±a the displacement over h is
        // v h ± ½ a h², the extremes of every motion with |ẍ| <= a.
        let (h, a, v) = (1e-3, 200.0, -1.5);
        let acc = AccelerationBound::try_new(Vector1::new(a), h).unwrap();
        let mut b = DisplacementBound::try_new(Vector1::new(0.0)).unwrap();
        assert!(acc.displacement_bound_into(&Vector1::new(v), &mut b));
        let expected = v.abs() * h + 0.5 * a * h * h;
        assert!((b.per_axis()[0] - expected).abs() < 1e-18);
        for sign in [-1.0, 1.0] {
            let dx = v * h + sign * 0.5 * a * h * h;
            assert!(b.admits(&Vector1::new(dx * (1.0 - 1e-12))));
        }
        // A motion twice as fast as measured is outside it, and its ratio says by how much.
        let dx = Vector1::new(2.0 * v * h);
        assert!(!b.admits(&dx));
        assert!((b.ratio(&dx) - 2.0 * v.abs() * h / expected).abs() < 1e-12);
        // At rest the bound is the acceleration term alone.
        assert!(acc.displacement_bound_into(&Vector1::new(0.0), &mut b));
        assert_eq!(b.per_axis()[0], acc.at_rest()[0]);
        // A non-finite flow leaves the bound untouched.
        assert!(!acc.displacement_bound_into(&Vector1::new(f64::NAN), &mut b));
        assert_eq!(b.per_axis()[0], acc.at_rest()[0]);
        assert_eq!(
            AccelerationBound::<U6>::try_new(Vector6::repeat(-1.0), 1e-3)
                .unwrap_err()
                .to_string(),
            "tank.max_acceleration must be >= 0, got -1"
        );
        let zero = DisplacementBound::try_new(Vector1::new(0.0)).unwrap();
        assert_eq!(zero.ratio(&Vector1::new(0.0)), 0.0);
        assert_eq!(zero.ratio(&Vector1::new(1e-9)), f64::INFINITY);
    }

    #[test]
    fn refusals_name_the_field() {
        let mut d = Vector6::repeat(1e-3);
        d[2] = -1.0;
        assert_eq!(
            DisplacementBound::<U6>::try_new(d).unwrap_err().to_string(),
            "tank.displacement_bound must be >= 0, got -1"
        );
        assert_eq!(
            DisplacementBound::<U6>::from_flow_limits(Vector6::repeat(1.0), 0.0)
                .unwrap_err()
                .to_string(),
            "tank.period must be > 0, got 0"
        );
        let b = DisplacementBound::<U6>::from_flow_limits(Vector6::repeat(2.0), 1e-3).unwrap();
        assert_eq!(b.per_axis()[0], 2e-3);
        assert_eq!(
            DisplacementBound::<U6>::from_flow_limits(Vector6::repeat(-1.0), 1e-3)
                .unwrap_err()
                .to_string(),
            "tank.max_flow must be >= 0, got -1"
        );
    }
}
