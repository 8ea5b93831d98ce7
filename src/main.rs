//! The `phorce` command.

use clap::{Parser, Subcommand};
use phorce::cli::{self, CliError};

/// phorce: passivity-based robot interaction control as typed port-Hamiltonian blocks.
///
/// Without a subcommand, runs the main job into `out/` (until the paper's scenarios exist:
/// the core demo, a mechanical system composed from port-Hamiltonian blocks).
#[derive(Debug, Parser)]
#[command(name = "phorce", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the core demo: two masses, springs, a damper and a force, and their energy ledger.
    Demo {
        /// The output directory (the demo writes DIR/demo/).
        #[arg(long, default_value = "out")]
        out: std::path::PathBuf,
    },
    /// Summarise a robot model, or evaluate its dynamics at samples (JSON).
    Model(cli::model::ModelArgs),
}

fn main() {
    let cli = Cli::parse();
    let result: Result<(), CliError> = match &cli.command {
        None => cli::demo::run(std::path::Path::new("out")),
        Some(Command::Demo { out }) => cli::demo::run(out),
        Some(Command::Model(args)) => cli::model::run(args),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
