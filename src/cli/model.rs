//! `phorce model URDF [--ee FRAME] [--samples FILE]`: summary of a robot model, or its
//! dynamics quantities at given samples as JSON.

use super::CliError;
use std::path::PathBuf;

/// Arguments of `phorce model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// The URDF file of the robot.
    pub urdf: PathBuf,
    /// The frame whose pose and Jacobian are reported (a link or fixed-joint frame).
    #[arg(long)]
    pub ee: Option<String>,
    /// A JSON array of samples `{"q": [...], "qd": [...], "qdd": [...], "tau": [...]}`.
    #[arg(long)]
    pub samples: Option<PathBuf>,
}

/// Runs `phorce model`.
pub fn run(args: &ModelArgs) -> Result<(), CliError> {
    Err(CliError::Failed(format!(
        "`phorce model {}` is not available yet: phorce-dynamics is being written",
        args.urdf.display()
    )))
}
