//! Bad data on the control path: detection, the safe path, and the counters.
//!
//! The control path never returns an `Err` and never panics on data. When a measurement, a
//! reference, an input pose/Jacobian or a law's own state is NaN or ±Inf, the law takes a
//! documented safe path for that tick and reports a [`Fault`]; stateful laws also count it in
//! their [`FaultCounters`]. The safe paths are:
//!
//! - [`crate::ForcePid`]: the force part outputs zero for the tick (the unified controller then
//!   runs impedance-only); a corrupted state is reset.
//! - [`crate::CartesianImpedance`]: a wrench term whose inputs are not finite is zero.
//! - [`crate::CriticalDamping`]: the caller's output matrix keeps the previous tick's design.
//! - [`crate::ContactShaping`]: a non-finite input gives `ρ = 0` for the affected part (the
//!   force part is switched off rather than trusted).

/// Why a law took its safe path on one tick.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fault {
    /// The measured wrench `F_ext` contains NaN or ±Inf.
    NonFiniteMeasurement,
    /// The reference (desired wrench `F_d`, its rate, a set-point) contains NaN or ±Inf.
    NonFiniteReference,
    /// The law's own state (e.g. the PID integral) contains NaN or ±Inf; it has been reset.
    NonFiniteState,
    /// Kinematic inputs (pose, twist, Jacobian, mass matrix) contain NaN or ±Inf.
    NonFiniteKinematics,
    /// Finite inputs produced a non-finite result (overflow); the output was zeroed.
    NonFiniteOutput,
}

/// Per-kind counts of the ticks on which a law took its safe path.
///
/// Counters saturate at `u64::MAX` instead of wrapping.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct FaultCounters {
    /// Ticks with a non-finite measured wrench.
    pub measurement: u64,
    /// Ticks with a non-finite reference.
    pub reference: u64,
    /// Ticks on which the state was found non-finite (and reset).
    pub state: u64,
    /// Ticks with non-finite kinematic inputs.
    pub kinematics: u64,
    /// Ticks on which finite inputs overflowed to a non-finite result.
    pub output: u64,
}

impl FaultCounters {
    /// Counts one occurrence of `fault`.
    pub fn record(&mut self, fault: Fault) {
        let c = match fault {
            Fault::NonFiniteMeasurement => &mut self.measurement,
            Fault::NonFiniteReference => &mut self.reference,
            Fault::NonFiniteState => &mut self.state,
            Fault::NonFiniteKinematics => &mut self.kinematics,
            Fault::NonFiniteOutput => &mut self.output,
        };
        *c = c.saturating_add(1);
    }

    /// The total number of faulty ticks of all kinds.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.measurement
            .saturating_add(self.reference)
            .saturating_add(self.state)
            .saturating_add(self.kinematics)
            .saturating_add(self.output)
    }
}

/// `true` when every entry of `values` is finite (neither NaN nor ±Inf).
///
/// # Allocation
///
/// None.
#[must_use]
#[inline]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_count_per_kind_and_saturate() {
        let mut c = FaultCounters::default();
        c.record(Fault::NonFiniteMeasurement);
        c.record(Fault::NonFiniteMeasurement);
        c.record(Fault::NonFiniteState);
        assert_eq!(c.measurement, 2);
        assert_eq!(c.state, 1);
        assert_eq!(c.total(), 3);
        c.output = u64::MAX;
        c.record(Fault::NonFiniteOutput);
        assert_eq!(c.output, u64::MAX);
        assert_eq!(c.total(), u64::MAX);
    }

    #[test]
    fn finiteness() {
        assert!(all_finite(&[0.0, -1e308, 1e308]));
        assert!(!all_finite(&[0.0, f64::NAN]));
        assert!(!all_finite(&[f64::NEG_INFINITY]));
        assert!(all_finite(&[]));
    }
}
