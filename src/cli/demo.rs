//! The core demo that `phorce` runs until the paper's scenarios exist.

use super::CliError;

/// Runs the core demo.
pub fn run() -> Result<(), CliError> {
    println!("phorce: the paper's scenarios do not exist yet; running the core demo.");
    Ok(())
}
