//! The `phorce` command line: each subcommand lives in its own module.

pub mod audit;
pub mod demo;
pub mod execute;
pub mod list;
pub mod model;
pub mod reproduce;
pub mod run;
pub mod scenarios;

/// An error of the command line, with the process exit code it maps to.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The user's input (a file, a flag, a value) is wrong: exit code 2.
    #[error("{0}")]
    BadInput(String),
    /// Something failed while running: exit code 1.
    #[error("{0}")]
    Failed(String),
}

impl CliError {
    /// The process exit code for this error (2 for bad input, 1 otherwise).
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Failed(_) => 1,
        }
    }
}
