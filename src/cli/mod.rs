//! The `phorce` command line: each subcommand lives in its own module.
//!
//! # Exit codes (every command)
//! - `0`: success (for `audit`: every audit passed, the scenario is passive);
//! - `1`: a violation found (`audit`: an audit found one; `sweep`: a run failed a requirement
//!   or did not run);
//! - `2`: bad input (a file, a name, a flag, a value, a run too long to start without
//!   `--yes`) or a failed write (an `--out` that cannot be written, checked before any work);
//! - `3`: an internal error, a defect of phorce (a panic included): please report it.
//!
//! A closed standard output (`phorce model ... | head -1`) is not an error: the rest of the
//! output is dropped quietly and the command ends with its own exit code (see
//! [`output`]): the reader has what it asked for, and an audit's verdict survives.

pub mod audit;
pub mod demo;
pub mod execute;
pub mod list;
pub mod load;
pub mod model;
pub mod output;
pub mod progress;
pub mod reproduce;
pub mod run;
pub mod scenarios;
pub mod sweep;

/// The exit code of a violation found (`phorce audit` on a scenario that is not passive).
pub const EXIT_VIOLATION: i32 = 1;
/// The exit code of bad input or a failed write.
pub const EXIT_BAD_INPUT: i32 = 2;
/// The exit code of an internal error (a defect of phorce).
pub const EXIT_INTERNAL: i32 = 3;

/// The exit-code contract as `--help` prints it.
pub const EXIT_CODES_HELP: &str = "Exit codes: 0 success (audit: passive; sweep: every run passed); 1 a violation found \
(audit; sweep: a failed run); 2 bad input or a failed write (every --out is checked before any work); 3 an internal \
error (a phorce defect: please report it). A closed stdout (e.g. `| head`) is not an error: the rest of the output is dropped and the \
exit code is the command's own.";

/// An error of the command line, with the process exit code it maps to.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The user's input (a file, a flag, a value) is wrong: exit code 2.
    #[error("{0}")]
    BadInput(String),
    /// An output could not be written: exit code 2.
    #[error("{0}")]
    WriteFailed(String),
    /// A defect of phorce (e.g. an embedded scenario that does not load): exit code 3.
    #[error("internal error (a phorce defect, please report it): {0}")]
    Internal(String),
}

impl CliError {
    /// The process exit code for this error (see the module docs).
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::BadInput(_) | CliError::WriteFailed(_) => EXIT_BAD_INPUT,
            CliError::Internal(_) => EXIT_INTERNAL,
        }
    }

    /// The same error with `what: ` before its message.
    pub fn prefixed(self, what: &str) -> Self {
        match self {
            CliError::BadInput(m) => CliError::BadInput(format!("{what}: {m}")),
            CliError::WriteFailed(m) => CliError::WriteFailed(format!("{what}: {m}")),
            CliError::Internal(m) => CliError::Internal(format!("{what}: {m}")),
        }
    }
}
