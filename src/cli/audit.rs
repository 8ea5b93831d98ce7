//! `phorce audit FILE.toml | NAME`: audit a scenario's controller and run for passivity.
//!
//! The audits are the library's ([`crate::audit`]: instantaneous, structural, the plant's
//! blocks, trajectory); this command loads the scenario, prints their table and writes
//! `audit.json`.
//!
//! **A controller of your own** ([`crate::runner::run_with`], any
//! [`SampledController`](crate::runner::SampledController)) gets audit 4 as `phorce audit`
//! runs it, from [`crate::audit::trajectory`] on its run: the controller side's books (the
//! same `books.controller_passive`, tolerance and figures), sampling, the plant's books and,
//! when it reports a ledger, its tank's. It does not get audit 1: the instantaneous audit
//! needs the controller's continuous form as a port-Hamiltonian block, which the runner's
//! interface does not ask for (audit it yourself with `phorce_verify`'s
//! `InstantaneousAudit`, as `examples/audit_your_controller.rs` does); audits 2 and 3 are
//! the plant's and do not depend on the controller (`phorce audit` on the scenario runs them).
//!
//! `--cases` below [`MIN_CASES`] is refused (exit 2). The output is written to stdout as one
//! block; a closed stdout (`phorce audit … | head`) ends the output quietly, the exit code
//! unchanged.
//!
//! Exit code 0 when every audit passes, 1 when one finds a violation or judged no case
//! (inconclusive), 2 on bad input.

use std::fmt::Write as _;
use std::path::PathBuf;

use phorce_verify::Verdict;
use serde_json::json;

use super::{CliError, load};
use crate::audit::{self, AuditError, AuditOptions, AuditVerdict};
use crate::report;
use crate::say;

pub use crate::audit::{CONTROLLER_BOOKS_TOLERANCE, MIN_CASES};

/// Arguments of `phorce audit`.
#[derive(Debug, clap::Args)]
pub struct AuditArgs {
    /// The scenario: a file (TOML), a built-in name (`phorce list`), or NAME for
    /// scenarios/NAME.toml.
    pub scenario: String,
    /// Change one value of the scenario, e.g. `--set tank.lower_limit=0.5` (repeatable;
    /// validated as the file; recorded in audit.json as `overrides`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The output directory (the audit writes DIR/NAME/audit.json, NAME being the scenario's name).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Random cases of the instantaneous audit (at least 64; the corner cases run first).
    #[arg(long, default_value_t = 256)]
    pub cases: u32,
    /// Seed of the random cases.
    #[arg(long, default_value_t = 0x5eed)]
    pub seed: u64,
}

/// Runs `phorce audit`; returns whether every audit passed.
///
/// # Errors
/// [`CliError::BadInput`] for an unknown scenario, an invalid file or `--set`, or a scenario
/// that cannot be set up; [`CliError::WriteFailed`] for an unwritable `--out` (checked
/// before any work).
pub fn run(args: &AuditArgs) -> Result<bool, CliError> {
    if args.cases < MIN_CASES {
        return Err(CliError::BadInput(
            AuditError::TooFewCases(args.cases).to_string(),
        ));
    }
    let loaded = load::scenario(&args.scenario, &args.set)?;
    let dir = args.out.join(&loaded.file.name);
    report::ensure_writable(&dir).map_err(CliError::WriteFailed)?;
    let s = &loaded.file;
    let opts = AuditOptions {
        cases: args.cases,
        seed: args.seed,
    };
    let a = audit::audit(s, &opts, None)
        .map_err(|e| CliError::BadInput(format!("{}: {e}", loaded.shown)))?;

    // Report.
    let passive = a.verdict == AuditVerdict::Passive;
    let mut table = format!(
        "audit of `{}` (controller `{}`)\n",
        a.scenario, a.controller
    );
    for l in &a.lines {
        let _ = writeln!(
            table,
            "  {:<34} {:<9} {}",
            l.audit,
            match l.verdict {
                Verdict::Pass => "pass",
                Verdict::Violation => "VIOLATION",
                Verdict::Inconclusive => "INCONCLUSIVE",
            },
            l.detail
        );
    }
    let _ = writeln!(
        table,
        "verdict: {}",
        match a.verdict {
            AuditVerdict::Passive => "passive",
            AuditVerdict::Violation => "NOT passive",
            AuditVerdict::Inconclusive =>
                "inconclusive (no violation found, not every audit judged a case)",
        }
    );
    super::output::text(&table);
    for r in [&a.instantaneous, &a.robot, &a.environment] {
        if r.counterexample.is_some() {
            say!("\n{r}");
        }
    }
    let inst = &a.instantaneous;
    let trajectory = a.trajectory.as_ref();
    let mut json = report::summary::scenario_provenance(&loaded);
    json.extend(
        json!({
            "scenario": a.scenario,
            "controller": a.controller,
            "passive": passive,
            "verdict": a.verdict.as_str(),
            "audits": a.lines.iter().map(|l| json!({
                "audit": l.audit, "pass": l.verdict.is_pass(), "verdict": l.verdict.to_string(),
                "detail": l.detail
            })).collect::<Vec<_>>(),
            "instantaneous": {
                "verdict": inst.verdict.to_string(),
                "cases": inst.cases,
                "seed": inst.seed,
                "min_margin_w": inst.min_margin,
                "counterexample": inst.counterexample.as_ref().map(|c| json!({
                    "kind": c.kind.to_string(), "corner_case": c.corner,
                    "x": c.x, "state_labels": c.state_labels,
                    "u": c.u, "input_labels": c.input_labels,
                    "hdot_w": c.hdot, "supplied_w": c.supplied,
                    "dissipation_w": c.dissipation, "margin_w": c.margin,
                    "tolerance_w": c.tolerance,
                })),
            },
            "books": trajectory.map(|t| &t.books),
            "controller_books_tolerance_j": trajectory.map(|t| t.controller_books_tolerance_j),
            "sampling_created_j": trajectory.map(|t| t.sampling_created_j),
            "sampling_paid_j": trajectory.map(|t| t.sampling_paid_j),
        })
        .as_object()
        .cloned()
        .unwrap_or_default(),
    );
    let path = dir.join("audit.json");
    report::summary::write_json(&path, &json).map_err(CliError::WriteFailed)?;
    say!("wrote {}", path.display());
    Ok(passive)
}
