//! `phorce run FILE.toml [--out DIR]`: run one scenario file.

use std::path::PathBuf;

use super::{CliError, execute};
use crate::scenario::ScenarioFile;

/// Arguments of `phorce run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML; see scenarios/ for examples).
    pub file: PathBuf,
    /// The output directory (the run writes DIR/NAME/, NAME being the scenario's name).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Skip the plots (CSV and JSON only).
    #[arg(long)]
    pub no_plots: bool,
}

/// Runs `phorce run`.
///
/// # Errors
/// [`CliError::BadInput`] for an unreadable or invalid file or an unwritable `--out`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let s = ScenarioFile::load(&args.file).map_err(|e| CliError::BadInput(e.to_string()))?;
    let (summaries, wall) = execute::execute(std::slice::from_ref(&s), &args.out, !args.no_plots)?;
    print!("{}", execute::table(&summaries));
    println!("wrote {} in {wall:.2} s", args.out.join(&s.name).display());
    Ok(())
}
