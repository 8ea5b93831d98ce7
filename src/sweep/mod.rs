//! Parameter sweeps and audit campaigns: one base scenario, parameters over any of its keys,
//! every combination run, one row per run in a results table.
//!
//! - [`SweepFile`] is the file (TOML, see [`file`](mod@file)), validated with the paths of its fields;
//! - [`Plan`] is the file resolved: the base scenario as TOML and each parameter's levels as
//!   `--set` arguments, so that every run is the base scenario with settings, loaded and
//!   validated exactly as `phorce run BASE --set ...` would load it (one path), and a run's
//!   scenario depends only on the sweep file and its index ([`plan`], "Indexing");
//! - [`run_one`] / [`run_batch`] run runs by index (the main run of each scenario, through
//!   the runner of `phorce run`), each giving a [`Record`];
//! - [`Store`] is the sweep's directory: a record per run as it completes (an interrupted
//!   sweep resumes), then `results.csv` in index order, the failing runs' scenario files and
//!   a status map (`map.png`, `map.svg`: the first grid axis across, the others down).
//!
//! The same plan gives the same table from one worker, many, or a Ray cluster
//! (`phorce.sweep` in the Python package, which runs batches through [`run_batch`] and
//! writes through the same [`Store`]).
//!
//! # Example
//! ```
//! use std::path::Path;
//! use phorce::sweep::{Plan, Store, SweepFile, run_batch};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
//! let file: SweepFile = toml::from_str(r#"
//!     name = "doc"
//!     base = "paper-sim-a.toml"
//!     [[parameters]]
//!     kind = "list"
//!     key = "phases[0].duration"
//!     values = [0.02, 0.03]
//!     [collect]
//!     figures = ["duration_s", "books.controller_passive"]
//! "#)?;
//! let plan = Plan::resolve(&file, &dir, "doc.toml")?;
//! assert_eq!(plan.len(), 2);
//! let out = std::env::temp_dir().join(format!("phorce-sweep-doc-{}", std::process::id()));
//! let store = Store::open(&out, &plan)?;
//! run_batch(&plan, &store.pending(&plan)?, 2, &|_, _| {}, &|r| store.write(&r))?;
//! let outcome = store.finish(&plan, "doc.toml")?;
//! assert_eq!(outcome.pass, 2);
//! # std::fs::remove_dir_all(&out)?;
//! # Ok(())
//! # }
//! ```

mod exec;
pub mod file;
mod map;
pub mod plan;
mod store;

pub use exec::{Record, Status, lookup, run_batch, run_one};
pub use file::SweepFile;
pub use plan::Plan;
pub use store::{Outcome, RESULTS, Store};

use std::path::Path;

/// Why a sweep could not be loaded or run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A file could not be read or written.
    #[error("cannot access {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The reason.
        message: String,
    },
    /// The sweep file is not valid TOML, or does not match the schema (an unknown key, a
    /// wrong type, an unknown `kind`).
    #[error("{source_name}: {message}")]
    Syntax {
        /// The file.
        source_name: String,
        /// What the parser said, with the line and column.
        message: String,
    },
    /// A value of the sweep file is out of range; `field` is its path.
    #[error("{source_name}: {field} {message}")]
    Invalid {
        /// The file.
        source_name: String,
        /// The field, e.g. `parameters[0].steps`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The base scenario does not load, or cannot be swept.
    #[error("{source_name}: base: {message}")]
    Base {
        /// The sweep file.
        source_name: String,
        /// Why.
        message: String,
    },
    /// A level of a parameter does not fit the base scenario (an unknown key, a wrong type,
    /// a value out of range).
    #[error("{source_name}: {parameter}, level {level}: {message}")]
    Level {
        /// The sweep file.
        source_name: String,
        /// The parameter, e.g. `parameters[1]`.
        parameter: String,
        /// The level's position (0-based).
        level: usize,
        /// The scenario loader's message.
        message: String,
    },
    /// A run's scenario was refused (the loader's message).
    #[error("{0}")]
    Scenario(String),
    /// A figure is not a key of the runs' summaries.
    #[error(
        "collect.figures: `{figure}` is not a key of the run's summary.json (its keys: {known}; \
         nested keys as books.controller_passive, phases[0].rms_force_error_n)"
    )]
    Figure {
        /// The figure asked for.
        figure: String,
        /// The summary's top-level keys.
        known: String,
    },
    /// The output directory holds another sweep.
    #[error(
        "{dir} holds the results of another sweep (plan {was}, this one is {now}): choose \
         another --out, or remove it to start again"
    )]
    Changed {
        /// The directory.
        dir: String,
        /// Its plan's hash.
        was: String,
        /// This plan's hash.
        now: String,
    },
    /// The table was asked for before every run had a record.
    #[error("{dir}: {missing} run(s) have no record yet: run the sweep again to complete it")]
    Incomplete {
        /// The directory.
        dir: String,
        /// How many.
        missing: usize,
    },
    /// A defect of phorce.
    #[error("internal error (a phorce defect, please report it): {0}")]
    Internal(String),
}

impl SweepFile {
    /// Parses a sweep file from `text` (`source_name` names it in errors).
    ///
    /// # Errors
    /// [`SweepError::Syntax`], naming the line and column.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, SweepError> {
        toml::from_str(text).map_err(|e: toml::de::Error| SweepError::Syntax {
            source_name: source_name.to_owned(),
            message: e.to_string().trim().to_owned(),
        })
    }
}

impl Plan {
    /// Reads, validates and resolves the sweep file at `path` (its relative paths are taken
    /// from its directory).
    ///
    /// # Errors
    /// [`SweepError::Io`], [`SweepError::Syntax`], then as [`Plan::resolve`].
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let name = path.display().to_string();
        let text = crate::scenario::read_text(path, crate::scenario::MAX_FILE_BYTES).map_err(
            |message| SweepError::Io {
                path: name.clone(),
                message,
            },
        )?;
        let file = SweepFile::from_toml_str(&text, &name)?;
        Plan::resolve(&file, path.parent().unwrap_or(Path::new(".")), &name)
    }
}
