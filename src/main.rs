//! The `phorce` command.

use clap::{Parser, Subcommand};
use phorce::cli::{self, CliError};

/// phorce: passivity-based robot interaction control as typed port-Hamiltonian blocks.
///
/// Without a subcommand, runs the main job (until the paper's scenarios exist: the core
/// demo, a mass-spring-damper composed from port-Hamiltonian blocks).
#[derive(Debug, Parser)]
#[command(name = "phorce", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the core demo: a mass-spring-damper and its energy balance.
    Demo,
    /// Summarise a robot model, or evaluate its dynamics at samples (JSON).
    Model(cli::model::ModelArgs),
}

fn main() {
    let cli = Cli::parse();
    let result: Result<(), CliError> = match &cli.command {
        None | Some(Command::Demo) => cli::demo::run(),
        Some(Command::Model(args)) => cli::model::run(args),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
