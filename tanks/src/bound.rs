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
