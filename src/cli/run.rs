//! `phorce run FILE.toml | NAME [--set KEY=VALUE]... [--out DIR]`: run one scenario.

use std::path::PathBuf;

use super::{CliError, execute, load};
use crate::say;

/// Arguments of `phorce run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scenario: a file (TOML; see scenarios/), a built-in name (`phorce list`), or
    /// NAME for scenarios/NAME.toml (e.g. faults/sensor-spike).
    pub scenario: String,
    /// The output directory (the run writes DIR/NAME/, NAME being the scenario's name).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Skip the plots (CSV and JSON only).
    #[arg(long)]
    pub no_plots: bool,
    /// Change one value of the scenario, e.g. `--set tank.lower_limit=0.5` or
    /// `--set phases[0].duration=2` (repeatable; validated as the file; recorded in
    /// summary.json as `overrides`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Start a run estimated to take more than 30 minutes.
    #[arg(long)]
    pub yes: bool,
}

/// Runs `phorce run`.
///
/// # Errors
/// [`CliError::BadInput`] for an unknown name, an invalid file or `--set`, or a job too long
/// without `--yes`; [`CliError::WriteFailed`] for an unwritable `--out`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let s = load::scenario(&args.scenario, &args.set)?;
    let name = s.file.name.clone();
    let (summaries, wall) = execute::execute(
        std::slice::from_ref(&s),
        &args.out,
        !args.no_plots,
        args.yes,
    )?;
    super::output::text(&execute::table(&summaries));
    say!("wrote {} in {wall:.2} s", args.out.join(&name).display());
    Ok(())
}
