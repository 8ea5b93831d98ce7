//! `phorce sweep FILE [--out DIR] [--jobs N]`: run a parameter sweep (see `phorce::sweep`)
//! into `DIR/NAME/` on local threads, with one progress display; resumes an interrupted one.
//!
//! Exit code 0 when every run passed, 1 when a run failed a requirement or did not run (the
//! table and `failing/` say which), 2 on bad input.

use std::path::PathBuf;

use super::CliError;
use super::progress::{Job, Progress};
use crate::say;
use crate::sweep::{Plan, Store, SweepError, run_batch};

/// Arguments of `phorce sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The sweep file (TOML; see scenarios/sweeps/).
    pub file: PathBuf,
    /// The output directory (the sweep writes DIR/NAME/, NAME being the sweep's name; an
    /// existing one of the same sweep is resumed).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
}

fn bad(e: SweepError) -> CliError {
    match e {
        SweepError::Io { .. } | SweepError::Changed { .. } => CliError::WriteFailed(e.to_string()),
        SweepError::Internal(m) => CliError::Internal(m),
        other => CliError::BadInput(other.to_string()),
    }
}

/// Runs `phorce sweep`; returns whether every run passed.
///
/// # Errors
/// [`CliError::BadInput`] for a sweep file that does not load, or a figure that the runs do
/// not report; [`CliError::WriteFailed`] for an output that cannot be written or that holds
/// another sweep.
pub fn run(args: &SweepArgs) -> Result<bool, CliError> {
    if args.jobs == Some(0) {
        return Err(CliError::BadInput("--jobs 0: at least one worker".into()));
    }
    let plan = Plan::load(&args.file).map_err(bad)?;
    let dir = args.out.join(&plan.name);
    crate::report::ensure_writable(&dir).map_err(CliError::WriteFailed)?;
    let store = Store::open(&dir, &plan).map_err(bad)?;
    let pending = store.pending(&plan).map_err(bad)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()));
    let done = plan.len() - pending.len();
    if done > 0 {
        say!(
            "resuming {}: {done} of {} runs already done",
            dir.display(),
            plan.len()
        );
    } else {
        say!(
            "sweep {}: {} runs on {jobs} thread(s) into {}",
            plan.name,
            plan.len(),
            dir.display()
        );
    }
    let progress = Progress::new(
        pending
            .iter()
            .map(|&i| Job {
                name: plan.run_name(i),
                duration: plan.scenario(i).map_or(0.0, |s| s.duration()),
            })
            .collect(),
    );
    let result = run_batch(&plan, &pending, jobs, &|k, f| progress.update(k, f), &|r| {
        store.write(&r)
    });
    progress.finish(result.is_ok());
    result.map_err(bad)?;
    let shown = args.file.display().to_string();
    let outcome = store.finish(&plan, &shown).map_err(bad)?;
    say!(
        "{} runs: {} pass, {} fail, {} did not run; table {}",
        plan.len(),
        outcome.pass,
        outcome.fail,
        outcome.error,
        outcome.table.display()
    );
    if !outcome.failing.is_empty() {
        say!(
            "the failing runs' scenarios are in {} (each reruns alone with phorce run FILE)",
            dir.join("failing").display()
        );
    }
    Ok(outcome.fail == 0 && outcome.error == 0)
}
