//! `phorce reproduce [NAME...] [--out DIR]` (and `phorce` without arguments): reproduce the
//! paper's scenarios into `DIR`, print a summary table and write `DIR/summary.json`.

use std::path::PathBuf;

use serde_json::{Map, Value, json};

use super::{CliError, execute, scenarios};
use crate::report::summary;
use crate::scenario::ScenarioFile;

/// Arguments of `phorce reproduce`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReproduceArgs {
    /// The scenarios to reproduce (default: all; see `phorce list`).
    pub names: Vec<String>,
    /// The output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Skip the plots (CSV and JSON only).
    #[arg(long)]
    pub no_plots: bool,
}

impl Default for ReproduceArgs {
    fn default() -> Self {
        Self {
            names: Vec::new(),
            out: PathBuf::from("out"),
            no_plots: false,
        }
    }
}

/// Runs `phorce reproduce`.
///
/// # Errors
/// [`CliError::BadInput`] for an unknown name or an unwritable `--out`.
pub fn run(args: &ReproduceArgs) -> Result<(), CliError> {
    let names: Vec<&str> = if args.names.is_empty() {
        scenarios::PAPER.iter().map(|(n, _)| *n).collect()
    } else {
        args.names.iter().map(String::as_str).collect()
    };
    let mut files = Vec::new();
    for n in &names {
        let text = scenarios::find(n).ok_or_else(|| {
            let known: Vec<&str> = scenarios::PAPER.iter().map(|(n, _)| *n).collect();
            CliError::BadInput(format!(
                "unknown scenario `{n}`; known: {}",
                known.join(", ")
            ))
        })?;
        files.push(
            ScenarioFile::from_toml_str(text, n).map_err(|e| CliError::Failed(e.to_string()))?,
        );
    }
    println!(
        "reproducing {} scenario(s) into {}",
        files.len(),
        args.out.display()
    );
    let (summaries, wall) = execute::execute(&files, &args.out, !args.no_plots)?;
    if !args.no_plots {
        // The figures across scenarios (Fig. 7 (a)/(b)/(c), the release): from `out/`.
        crate::report::plot::write_paper_figures(&args.out).map_err(CliError::Failed)?;
    }
    let mut sc = Map::new();
    for (n, v) in &summaries {
        sc.insert(n.clone(), v.clone());
    }
    let physics_step = files.first().map_or(0.0, |f| f.simulation.physics_step);
    let all = json!({
        "paper": "Schindlbeck & Haddadin, ICRA 2015",
        "wall_time_s": wall,
        "physics_step_s": physics_step,
        "threads": std::thread::available_parallelism().map_or(1, |n| n.get()),
        "scenarios": Value::Object(sc),
    });
    summary::write_json(&args.out.join("summary.json"), &all).map_err(CliError::Failed)?;
    print!("{}", execute::table(&summaries));
    println!(
        "wall time {wall:.2} s; summary in {}",
        args.out.join("summary.json").display()
    );
    Ok(())
}
