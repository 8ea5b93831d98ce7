//! The crate's one recoverable error type, returned when a configuration is refused.
//!
//! Configuration is validated once, at construction (`try_new`); after that the laws trust
//! their parameters and the control path never returns an error (bad *data* on the control
//! path is handled by a documented safe path and counted, see [`crate::faults`]).

use thiserror::Error;

/// A refused configuration of a control law.
///
/// Every variant names the offending parameter by its path (`field`, e.g.
/// `"impedance.translational_stiffness"`) and carries the data that made it invalid, so the
/// message can be shown to a user as is.
///
/// # Example
///
/// ```
/// use nalgebra::Matrix3;
/// use phorce_control::{CartesianImpedance, CartesianImpedanceParams, ControlError};
///
/// let params = CartesianImpedanceParams {
///     translational_stiffness: Matrix3::from_diagonal_element(-3.0),
///     ..Default::default()
/// };
/// let err = CartesianImpedance::try_new(params).unwrap_err();
/// assert!(matches!(err, ControlError::NotPositiveDefinite { .. }));
/// assert_eq!(
///     err.to_string(),
///     "impedance.translational_stiffness must be symmetric positive definite \
///      (smallest eigenvalue -3)"
/// );
/// ```
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// A parameter contains NaN or ±Inf where a finite number is required.
    #[error("{field} must be finite (component {index} is {value})")]
    NonFinite {
        /// Path of the parameter.
        field: &'static str,
        /// Index of the first offending component, in column-major order (0 for a scalar).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A matrix that must be symmetric is not (beyond a relative tolerance of 1e-9).
    #[error("{field} must be symmetric (largest |a_ij - a_ji| is {asymmetry})")]
    NotSymmetric {
        /// Path of the parameter.
        field: &'static str,
        /// The largest absolute difference between mirrored entries.
        asymmetry: f64,
    },
    /// A matrix that must be symmetric positive definite has a non-positive eigenvalue.
    #[error("{field} must be symmetric positive definite (smallest eigenvalue {min_eigenvalue})")]
    NotPositiveDefinite {
        /// Path of the parameter.
        field: &'static str,
        /// The smallest eigenvalue of the (symmetric) matrix.
        min_eigenvalue: f64,
    },
    /// A matrix that must be symmetric positive semi-definite has a negative eigenvalue.
    #[error(
        "{field} must be symmetric positive semi-definite (smallest eigenvalue {min_eigenvalue})"
    )]
    NotPositiveSemiDefinite {
        /// Path of the parameter.
        field: &'static str,
        /// The smallest eigenvalue of the (symmetric) matrix.
        min_eigenvalue: f64,
    },
    /// A diagonal gain (stored as the vector of its diagonal) has a negative entry.
    #[error("{field} must be non-negative (component {index} is {value})")]
    Negative {
        /// Path of the parameter.
        field: &'static str,
        /// Index of the first negative component.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A scalar parameter lies outside its admissible range.
    #[error("{field} must be in {expected} (got {value})")]
    OutOfRange {
        /// Path of the parameter.
        field: &'static str,
        /// The admissible range, in interval notation (e.g. `"(0, pi]"`).
        expected: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The robot model refused something (e.g. an unknown frame; the message lists the valid
    /// ones).
    #[error("robot: {0}")]
    Robot(#[from] phorce_dynamics::DynamicsError),
    /// Something that needs a flexible-joint robot was asked of a controller of a rigid one.
    #[error("{what} needs a flexible-joint robot (the controller drives a rigid one)")]
    NotFlexible {
        /// What was asked.
        what: &'static str,
    },
    /// A block was offered to a controller whose wiring has no place for it.
    #[error("{what} has no place in the wiring of the {wiring} controller")]
    NotWired {
        /// The block offered.
        what: &'static str,
        /// The controller's variant.
        wiring: &'static str,
    },
    /// The tank's configuration is invalid.
    #[error("tank: {0}")]
    Tank(#[from] phorce_tanks::TankError),
}
