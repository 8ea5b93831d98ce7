//! The `phorce` command.

use std::io::Write as _;

use clap::{Parser, Subcommand};
use phorce::cli::{self, CliError};

/// phorce: passivity-based robot interaction control as typed port-Hamiltonian blocks.
///
/// Without a subcommand, reproduces every scenario of Schindlbeck & Haddadin (ICRA 2015)
/// into `out/` (same as `phorce reproduce`): time series, plots, and `out/summary.json`.
#[derive(Debug, Parser)]
#[command(name = "phorce", version, about, long_about, after_help = cli::EXIT_CODES_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the paper's scenarios (all, or those named) into DIR.
    #[command(after_help = cli::EXIT_CODES_HELP)]
    Reproduce(cli::reproduce::ReproduceArgs),
    /// Run one scenario (a file or a name) into DIR/<name>/.
    #[command(after_help = cli::EXIT_CODES_HELP)]
    Run(cli::run::RunArgs),
    /// List the built-in scenarios.
    List,
    /// Audit a scenario's controller and run for passivity (exit 0 passive, 1 violation).
    #[command(after_help = cli::EXIT_CODES_HELP)]
    Audit(cli::audit::AuditArgs),
    /// Run the core demo: two masses, springs, a damper and a force, and their energy ledger.
    #[command(after_help = cli::EXIT_CODES_HELP)]
    Demo {
        /// The output directory (the demo writes DIR/demo/).
        #[arg(long, default_value = "out")]
        out: std::path::PathBuf,
    },
    /// Run a parameter sweep (a sweep file) on every core into DIR/<name>/; resumes.
    #[command(after_help = cli::EXIT_CODES_HELP)]
    Sweep(cli::sweep::SweepArgs),
    /// Summarise a robot model, or evaluate its dynamics at samples (JSON).
    #[command(after_help = cli::EXIT_CODES_HELP)]
    Model(cli::model::ModelArgs),
}

fn main() {
    // A panic is a defect of phorce: say so and exit with the contract's code 3, not 101.
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(
            std::io::stderr(),
            "internal error (a phorce defect, please report it): {info}"
        );
        std::process::exit(cli::EXIT_INTERNAL);
    }));
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        // clap's own exit code for a usage error is 2, for --help and --version 0; its
        // printing must not panic on a closed stdout either.
        Err(e) => {
            let code = if e.use_stderr() {
                cli::EXIT_BAD_INPUT
            } else {
                0
            };
            let text = e.render().to_string();
            if e.use_stderr() {
                let _ = write!(std::io::stderr(), "{text}");
            } else {
                cli::output::text(&text);
            }
            std::process::exit(code);
        }
    };
    let result: Result<(), CliError> = match &cli.command {
        None => cli::reproduce::run(&cli::reproduce::ReproduceArgs::everything()),
        Some(Command::Reproduce(args)) => cli::reproduce::run(args),
        Some(Command::Run(args)) => cli::run::run(args),
        Some(Command::List) => cli::list::run(),
        Some(Command::Demo { out }) => cli::demo::run(out),
        Some(Command::Model(args)) => cli::model::run(args),
        Some(Command::Sweep(args)) => match cli::sweep::run(args) {
            Ok(true) => Ok(()),
            // Failed runs are an outcome, in the table: exit 1 without an error line.
            Ok(false) => std::process::exit(cli::EXIT_VIOLATION),
            Err(e) => Err(e),
        },
        Some(Command::Audit(args)) => match cli::audit::run(args) {
            Ok(true) => Ok(()),
            // A failed audit is an outcome, reported above: exit 1 without an error line.
            Ok(false) => std::process::exit(cli::EXIT_VIOLATION),
            Err(e) => Err(e),
        },
    };
    if let Err(e) = result {
        let _ = writeln!(std::io::stderr(), "error: {e}");
        std::process::exit(e.exit_code());
    }
}
