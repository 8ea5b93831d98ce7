//! The `phorce` command.

use clap::{Parser, Subcommand};
use phorce::cli::{self, CliError};

/// phorce: passivity-based robot interaction control as typed port-Hamiltonian blocks.
///
/// Without a subcommand, reproduces every scenario of Schindlbeck & Haddadin (ICRA 2015)
/// into `out/` (same as `phorce reproduce`): time series, plots, and `out/summary.json`.
#[derive(Debug, Parser)]
#[command(name = "phorce", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the paper's scenarios (all, or those named) into DIR.
    Reproduce(cli::reproduce::ReproduceArgs),
    /// Run one scenario file (TOML) into DIR/<name>/.
    Run(cli::run::RunArgs),
    /// List the paper scenarios that `reproduce` knows.
    List,
    /// Audit a scenario's controller and run for passivity (exit 0 passive, 1 violation).
    Audit(cli::audit::AuditArgs),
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
        None => cli::reproduce::run(&cli::reproduce::ReproduceArgs::default()),
        Some(Command::Reproduce(args)) => cli::reproduce::run(args),
        Some(Command::Run(args)) => cli::run::run(args),
        Some(Command::List) => cli::list::run(),
        Some(Command::Demo { out }) => cli::demo::run(out),
        Some(Command::Model(args)) => cli::model::run(args),
        Some(Command::Audit(args)) => match cli::audit::run(args) {
            Ok(true) => Ok(()),
            // A failed audit is an outcome, reported above: exit 1 without an error line.
            Ok(false) => std::process::exit(1),
            Err(e) => Err(e),
        },
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
