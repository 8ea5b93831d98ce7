//! The sweep file: TOML, parsed with serde (the kinds are serde enums) and validated with
//! the paths of its fields, as a scenario file is.
//!
//! ```toml
//! name = "wall-stiffness"
//! description = "The unified controller against the wall's stiffness."
//! base = "../faults/base.toml"     # a scenario file (relative to this file) or a built-in name
//! seed = 7                         # the seed of the random parameters
//! samples = 1                      # draws of the random parameters per grid point
//! fault_seed = "per-run"           # each run's noise seed from (seed, index); "file" (the
//!                                  # default) keeps the seeds the scenario's faults give
//!
//! [[parameters]]                   # a grid: `steps` values from `from` to `to`
//! kind = "grid"
//! key = "environment.stiffness"    # any scenario key, as `--set` takes it
//! from = 1e2
//! to = 1e6
//! steps = 5
//! scale = "log"                    # "linear" (the default) or "log"
//!
//! [[parameters]]                   # a list of values (TOML values, as `--set` takes them)
//! kind = "list"
//! key = "controller.force.kp"
//! values = [5.0, 10.0]
//!
//! [[parameters]]                   # seeded random draws, one per run
//! kind = "log-uniform"             # or "uniform"
//! key = "sensor.lowpass_hz"
//! low = 5.0
//! high = 50.0
//!
//! [[parameters]]                   # fault overlays (scenarios/faults/) as a parameter
//! kind = "overlay"
//! name = "fault"
//! none = true                      # also the base without an overlay (level "none")
//! files = ["../faults/sensor-noise.toml", "../faults/contact-loss.toml"]
//!
//! [[parameters]]                   # named cases, each a set of keys changed together
//! kind = "cases"
//! name = "tank"
//! cases = [
//!   { name = "a", set = { "tank.lower_limit" = 1e-3, "tank.initial_energy" = 1e-3 } },
//! ]
//!
//! [collect]
//! figures = ["regulated", "min_tank_energy_j", "books.controller_passive", "audit.verdict"]
//! require = ["books.controller_passive"]   # boolean figures a run must have true to pass
//! audit = true                     # also the full `phorce audit` of each run (`audit.*`)
//! ```
//!
//! A case's `robot` keys (`robot = { urdf = "...", ... }`, `"robot.urdf" = "..."`) name
//! their files relative to the sweep file, as an overlay's do relative to the overlay.

use serde::{Deserialize, Serialize};

/// A sweep file as written (see the module docs).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The sweep's name (letters, digits, `-`, `_`): the runs are named `NAME-000012`.
    pub name: String,
    /// What the sweep asks.
    #[serde(default)]
    pub description: String,
    /// The base scenario: a file (relative to the sweep file), a built-in name
    /// (`phorce list`) or NAME for `scenarios/NAME.toml`.
    pub base: String,
    /// The seed of the random parameters.
    #[serde(default)]
    pub seed: u64,
    /// How many draws of the random parameters per point of the grid (1 by default).
    #[serde(default = "one")]
    pub samples: usize,
    /// The seeds of the runs' `sensor-noise` faults: as the scenario gives them (`"file"`,
    /// the default: every run draws the same noise), or one per run (`"per-run"`).
    #[serde(default)]
    pub fault_seed: FaultSeed,
    /// The parameters, in order: the first varies slowest in the run index.
    #[serde(default)]
    pub parameters: Vec<ParameterSpec>,
    /// What each run reports.
    pub collect: CollectSpec,
}

fn one() -> usize {
    1
}

/// One parameter of the sweep.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ParameterSpec {
    /// `steps` values from `from` to `to` (both included), evenly spaced on `scale`.
    Grid {
        /// The scenario key (`environment.stiffness`, `phases[0].duration`).
        key: String,
        /// The first value.
        from: f64,
        /// The last value.
        to: f64,
        /// How many values (at least 1; 1 gives `from`).
        steps: usize,
        /// The spacing.
        #[serde(default)]
        scale: Scale,
    },
    /// The values listed (TOML values, as `--set` takes them).
    List {
        /// The scenario key.
        key: String,
        /// The values.
        values: Vec<toml::Value>,
    },
    /// A seeded uniform draw in `[low, high)` per run.
    Uniform {
        /// The scenario key.
        key: String,
        /// The lower end.
        low: f64,
        /// The upper end.
        high: f64,
    },
    /// A seeded log-uniform draw in `[low, high)` per run (`low > 0`).
    LogUniform {
        /// The scenario key.
        key: String,
        /// The lower end.
        low: f64,
        /// The upper end.
        high: f64,
    },
    /// Scenario overlays (the fault files of `scenarios/faults/`): each level applies one
    /// file's keys onto the base, as its own `base` would have had them applied.
    Overlay {
        /// The column's name.
        name: String,
        /// Also the base without an overlay, as the first level (`none`).
        #[serde(default)]
        none: bool,
        /// The overlay files (relative to the sweep file).
        files: Vec<String>,
    },
    /// Named cases, each a set of scenario keys changed together.
    Cases {
        /// The column's name.
        name: String,
        /// The cases.
        cases: Vec<CaseSpec>,
    },
}

/// Where the seed of a run's `sensor-noise` fault comes from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultSeed {
    /// The seed the scenario (its overlay) writes: every run draws the same noise.
    #[default]
    File,
    /// Fault `j` of run `index` gets the seed [`crate::sweep::plan::fault_seed`]`(seed,
    /// index, j)` (SplitMix64, as the random parameters' draws), so that runs differ in noise
    /// and the table stays a function of the sweep file and the index.
    PerRun,
}

/// The spacing of a grid.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// Evenly spaced values.
    #[default]
    Linear,
    /// Evenly spaced logarithms (`from`, `to` > 0).
    Log,
}

/// One case of a `cases` parameter.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// Its label in the table.
    pub name: String,
    /// The keys it sets (`"tank.lower_limit" = 1.0`), as `--set` takes them.
    pub set: toml::Table,
}

/// What each run reports.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CollectSpec {
    /// The figures: dotted paths into the run's `summary.json` (`regulated`,
    /// `tank.min_j`, `books.controller_passive`, `phases[3].rms_force_error_n`).
    pub figures: Vec<String>,
    /// The boolean figures (among `figures`) a run must have `true` to pass; a failing run's
    /// scenario is written out.
    #[serde(default)]
    pub require: Vec<String>,
    /// Also audit every run as `phorce audit` does (its instantaneous, structural and plant
    /// audits on top of the run's books; `AuditOptions::default()`'s cases and seed): the
    /// figures `audit.verdict` (`passive`, `violation`, `inconclusive`), `audit.passive`,
    /// `audit.failed` (the audits that found a violation) and `audit.reason` become
    /// collectable. Off by default: it costs the instantaneous audits' cases per run.
    #[serde(default)]
    pub audit: bool,
}

impl ParameterSpec {
    /// The column of the results table.
    pub fn column(&self) -> &str {
        match self {
            Self::Grid { key, .. }
            | Self::List { key, .. }
            | Self::Uniform { key, .. }
            | Self::LogUniform { key, .. } => key,
            Self::Overlay { name, .. } | Self::Cases { name, .. } => name,
        }
    }

    /// Whether it is drawn per run (not a grid axis).
    pub fn is_random(&self) -> bool {
        matches!(self, Self::Uniform { .. } | Self::LogUniform { .. })
    }
}

/// The largest number of runs a sweep file may ask for (10⁹; a campaign of 10⁶ ten-second
/// runs is ~28 CPU hours here).
pub const MAX_RUNS: u64 = 1_000_000_000;

/// Checks `f`'s values; a refusal is `(field, message)`.
pub(crate) fn validate(f: &SweepFile) -> Result<(), (String, String)> {
    let bad = |field: String, m: String| Err((field, m));
    if f.name.is_empty()
        || !f
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return bad(
            "name".into(),
            format!(
                "must be non-empty, letters, digits, '-' or '_' (got \"{}\")",
                f.name
            ),
        );
    }
    if f.samples == 0 {
        return bad("samples".into(), "must be at least 1 (got 0)".into());
    }
    let mut columns: Vec<&str> = Vec::new();
    for (i, p) in f.parameters.iter().enumerate() {
        let at = |k: &str| format!("parameters[{i}].{k}");
        let col = p.column();
        if col.is_empty() {
            return bad(at("name"), "must not be empty".into());
        }
        if columns.contains(&col) {
            return bad(
                at(
                    if matches!(
                        p,
                        ParameterSpec::Overlay { .. } | ParameterSpec::Cases { .. }
                    ) {
                        "name"
                    } else {
                        "key"
                    },
                ),
                format!("`{col}` is already a parameter: each key or name once"),
            );
        }
        columns.push(col);
        let finite = |k: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err((at(k), format!("must be finite (got {v})")))
            }
        };
        match p {
            ParameterSpec::Grid {
                from,
                to,
                steps,
                scale,
                ..
            } => {
                finite("from", *from)?;
                finite("to", *to)?;
                if *steps == 0 {
                    return bad(at("steps"), "must be at least 1 (got 0)".into());
                }
                if *scale == Scale::Log && (*from <= 0.0 || *to <= 0.0) {
                    return bad(
                        at("from"),
                        format!("and to must be > 0 on a log scale (got {from} and {to})"),
                    );
                }
            }
            ParameterSpec::List { values, .. } => {
                if values.is_empty() {
                    return bad(at("values"), "must list at least one value".into());
                }
            }
            ParameterSpec::Uniform { low, high, .. }
            | ParameterSpec::LogUniform { low, high, .. } => {
                finite("low", *low)?;
                finite("high", *high)?;
                if low >= high {
                    return bad(at("high"), format!("must be > low (got {low} and {high})"));
                }
                if matches!(p, ParameterSpec::LogUniform { .. }) && *low <= 0.0 {
                    return bad(
                        at("low"),
                        format!("must be > 0 for log-uniform (got {low})"),
                    );
                }
            }
            ParameterSpec::Overlay { none, files, .. } => {
                if files.is_empty() && !none {
                    return bad(at("files"), "must list at least one overlay file".into());
                }
            }
            ParameterSpec::Cases { cases, .. } => {
                if cases.is_empty() {
                    return bad(at("cases"), "must list at least one case".into());
                }
                for (j, c) in cases.iter().enumerate() {
                    if c.name.is_empty() {
                        return bad(
                            format!("parameters[{i}].cases[{j}].name"),
                            "must not be empty".into(),
                        );
                    }
                    if cases[..j].iter().any(|o| o.name == c.name) {
                        return bad(
                            format!("parameters[{i}].cases[{j}].name"),
                            format!("`{}` is already a case", c.name),
                        );
                    }
                }
            }
        }
    }
    if f.collect.figures.is_empty() {
        return bad(
            "collect.figures".into(),
            "must list at least one figure (a key of the run's summary.json)".into(),
        );
    }
    for (i, g) in f.collect.figures.iter().enumerate() {
        if !f.collect.audit && (g == "audit" || g.starts_with("audit.")) {
            return bad(
                format!("collect.figures[{i}]"),
                format!("`{g}` is the audit's verdict: set collect.audit = true to collect it"),
            );
        }
    }
    for (i, r) in f.collect.require.iter().enumerate() {
        if !f.collect.figures.contains(r) {
            return bad(
                format!("collect.require[{i}]"),
                format!("`{r}` must be one of collect.figures"),
            );
        }
    }
    Ok(())
}
