//! The damper of the impedance: the dissipative element `−D_x ẋ` of eq. (5).

use core::fmt::Debug;

use nalgebra::{Matrix6, Vector6};

use crate::Fault;

/// What a [`Damper`] does at one twist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamperOutput {
    /// The wrench it applies to the robot (base frame, linear part first) [N, N·m].
    pub wrench: Vector6<f64>,
    /// The power it reports as dissipated (offered to the tank, eq. (12)) \[W\]. A passive
    /// damper reports exactly `−wrenchᵀẋ`.
    pub dissipated: f64,
    /// A bad-data fault handled (the wrench is then zero).
    pub fault: Option<Fault>,
}

/// The damper role of the unified controller: the Cartesian damping wrench and the power it
/// says it dissipates.
///
/// # Ports
/// One [`Cartesian`](phorce_core::port::Cartesian) port, flow-in: receives the twist `ẋ`,
/// returns the wrench applied to the robot; the power entering the damper is `−wrenchᵀẋ`. A
/// second output, [`DamperOutput::dissipated`], tells the tank what it may book as dissipated
/// (eq. (12)): for a passive damper the two agree.
pub trait Damper: Debug + Send + Sync {
    /// A short name for reports.
    fn name(&self) -> &'static str;

    /// The damper at twist `twist` with the damping `d_x` of this tick.
    fn apply(&self, d_x: &Matrix6<f64>, twist: &Vector6<f64>) -> DamperOutput;
}

/// The linear damper of eq. (5), `F_D = −D_x ẋ`, dissipating `ẋᵀD_xẋ ≥ 0` for a symmetric
/// positive semi-definite `D_x`.
///
/// # Errors (data)
/// No `Err`: a non-finite twist or damping gives a zero wrench and
/// [`Fault::NonFiniteKinematics`]; a finite input that overflows a zero wrench and
/// [`Fault::NonFiniteOutput`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinearDamper;

impl Damper for LinearDamper {
    fn name(&self) -> &'static str {
        "linear"
    }

    fn apply(&self, d_x: &Matrix6<f64>, twist: &Vector6<f64>) -> DamperOutput {
        let (wrench, fault) = crate::CartesianImpedance::damping_checked(d_x, twist);
        DamperOutput {
            wrench,
            dissipated: crate::CartesianImpedance::dissipation(d_x, twist),
            fault,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::all_finite;

    #[test]
    fn the_linear_damper_dissipates_what_its_wrench_absorbs() {
        let d = Matrix6::from_diagonal(&Vector6::new(30.0, 20.0, 10.0, 1.0, 2.0, 3.0));
        let v = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
        let out = LinearDamper.apply(&d, &v);
        // −wrenchᵀẋ by hand: 30·0.01 + 20·0.04 + 10·0.0025 + 1·0.09 + 2·0.01 + 3·0.04.
        let by_hand = 0.3 + 0.8 + 0.025 + 0.09 + 0.02 + 0.12;
        assert!((out.dissipated - by_hand).abs() < 1e-15);
        assert!((-out.wrench.dot(&v) - by_hand).abs() < 1e-15);
        assert_eq!(out.fault, None);
        let bad = LinearDamper.apply(&d, &Vector6::repeat(f64::NAN));
        assert_eq!(bad.wrench, Vector6::zeros());
        assert_eq!(bad.fault, Some(Fault::NonFiniteKinematics));
        assert!(all_finite(bad.wrench.as_slice()));
    }
}
