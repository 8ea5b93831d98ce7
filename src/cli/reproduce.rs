//! `phorce reproduce [NAME...] [--out DIR]` (and `phorce` without arguments): reproduce the
//! paper's scenarios into `DIR`, print a summary table and write `DIR/summary.json`.

use std::path::PathBuf;

use serde_json::{Map, Value, json};

use super::{CliError, execute, load, scenarios};
use crate::report::summary;
use crate::say;

/// Arguments of `phorce reproduce`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ReproduceArgs {
    /// The scenarios to reproduce (default: the paper's six; `phorce list`): built-in names,
    /// files, or NAME for scenarios/NAME.toml.
    pub names: Vec<String>,
    /// The output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Skip the plots (CSV and JSON only).
    #[arg(long)]
    pub no_plots: bool,
    /// Change one value of every scenario reproduced, e.g. `--set simulation.integrator=imex`
    /// (repeatable; validated as the files; recorded in the summaries as `overrides`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Start a job estimated to take more than 30 minutes.
    #[arg(long)]
    pub yes: bool,
}

impl ReproduceArgs {
    /// The arguments of `phorce` without a subcommand: everything into `out/`.
    pub fn everything() -> Self {
        Self {
            out: PathBuf::from("out"),
            ..Self::default()
        }
    }
}

/// Runs `phorce reproduce`.
///
/// # Errors
/// [`CliError::BadInput`] for an unknown name, an invalid file or `--set`;
/// [`CliError::WriteFailed`] for an unwritable `--out`.
pub fn run(args: &ReproduceArgs) -> Result<(), CliError> {
    let names: Vec<&str> = if args.names.is_empty() {
        scenarios::PAPER.iter().map(|(n, _)| *n).collect()
    } else {
        args.names.iter().map(String::as_str).collect()
    };
    let files = names
        .iter()
        .map(|n| load::scenario(n, &args.set))
        .collect::<Result<Vec<_>, _>>()?;
    say!(
        "reproducing {} scenario(s) into {}",
        files.len(),
        args.out.display()
    );
    let (summaries, wall) = execute::execute(&files, &args.out, !args.no_plots, args.yes)?;
    if !args.no_plots {
        // The figures across scenarios (Fig. 7 (a)/(b)/(c), the release): from `out/`.
        crate::report::plot::write_paper_figures(&args.out).map_err(CliError::WriteFailed)?;
    }
    let mut sc = Map::new();
    for (n, v) in &summaries {
        sc.insert(n.clone(), v.clone());
    }
    let physics_step = files
        .first()
        .map_or(0.0, |f| f.file.simulation.physics_step);
    let mut all = summary::provenance();
    all.extend(
        json!({
            "paper": "Schindlbeck & Haddadin, ICRA 2015",
            "overrides": args.set,
            "wall_time_s": wall,
            "physics_step_s": physics_step,
            "threads": std::thread::available_parallelism().map_or(1, |n| n.get()),
            "scenarios": Value::Object(sc),
        })
        .as_object()
        .cloned()
        .unwrap_or_default(),
    );
    let path = args.out.join("summary.json");
    summary::write_json(&path, &all).map_err(CliError::WriteFailed)?;
    super::output::text(&execute::table(&summaries));
    say!("wall time {wall:.2} s; summary in {}", path.display());
    Ok(())
}
