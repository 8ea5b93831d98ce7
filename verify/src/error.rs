//! The crate's error type: wrong inputs, never audit outcomes.

use thiserror::Error;

/// What can go wrong when an audit is *set up or fed* incorrectly.
///
/// A failed audit is not an error: it is a report with [`crate::Verdict::Violation`].
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// A vector or matrix has the wrong size.
    #[error("wrong size for {what}: expected {expected}, got {found}")]
    WrongSize {
        /// What was passed.
        what: String,
        /// The size the audit needs.
        expected: usize,
        /// The size it received.
        found: usize,
    },
    /// A matrix that must be square is not.
    #[error("{what} must be square, got {rows}×{cols}")]
    NotSquare {
        /// Which matrix.
        what: String,
        /// Its number of rows.
        rows: usize,
        /// Its number of columns.
        cols: usize,
    },
    /// A parameter of an audit or a strategy is out of its range.
    #[error("invalid parameter {name}: {requirement}, got {value}")]
    InvalidParameter {
        /// The parameter.
        name: String,
        /// What it must satisfy.
        requirement: String,
        /// The value received.
        value: f64,
    },
    /// A recorded series is empty or inconsistent.
    #[error("invalid record {what}: {reason}")]
    InvalidRecord {
        /// Which series.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A block named in a group is not in the ledger.
    #[error("no ledger row `{name}`; the rows are: {known}")]
    UnknownBlock {
        /// The requested name.
        name: String,
        /// The rows that exist, comma-separated.
        known: String,
    },
    /// The recorder's preallocated capacity is exhausted.
    #[error("the recorder is full ({capacity} samples): make it with a larger capacity")]
    RecorderFull {
        /// The capacity it was made with.
        capacity: usize,
    },
    /// A dense linear-algebra kernel (faer) did not converge.
    #[error("numerical failure in {what}")]
    Numerical {
        /// Which computation.
        what: String,
    },
    /// The proptest runner gave up (too many rejected cases) before reaching a verdict.
    #[error("the property runner aborted: {reason}")]
    Aborted {
        /// proptest's reason.
        reason: String,
    },
    /// An error of the simulated system (phorce-core).
    #[error(transparent)]
    Core(#[from] phorce_core::CoreError),
    /// An error of the robot dynamics (phorce-dynamics).
    #[error(transparent)]
    Dynamics(#[from] phorce_dynamics::DynamicsError),
    /// An error of a controller's configuration (phorce-control).
    #[error(transparent)]
    Control(#[from] phorce_control::ControlError),
}

/// Checks a length.
pub(crate) fn check_len(what: &str, expected: usize, found: usize) -> Result<(), VerifyError> {
    if expected == found {
        Ok(())
    } else {
        Err(VerifyError::WrongSize {
            what: what.into(),
            expected,
            found,
        })
    }
}
