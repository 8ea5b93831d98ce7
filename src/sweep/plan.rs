//! The plan of a sweep: the sweep file resolved into data that needs no file system (the
//! base scenario as TOML text, each parameter's levels as `--set` arguments), from which the
//! scenario of every run index follows.
//!
//! # Indexing
//! The runs are the product of the grid axes (grids, lists, overlays, cases, in the file's
//! order, the first varying slowest) times `samples` draws of the random parameters:
//! `index = ((l₀ n₁ + l₁) n₂ + …) · samples + s`. A random parameter's value at `index` is
//! drawn from `(seed, index, parameter)` alone, so a run's scenario depends only on the sweep
//! file and its index, never on which worker ran it or in which order. With
//! `fault_seed = "per-run"`, the seed of every `sensor-noise` fault of run `index` is
//! [`fault_seed`]`(seed, index, j)` too, set last (`faults[j].seed=...`).
//!
//! # Files
//! The sweep file's directory is made absolute, and the robot's files named by an overlay
//! (relative to the overlay) or by a case (relative to the sweep file) are rebased onto it,
//! so the plan, its workers and its failing runs' files find them from any directory. The
//! plan's hash ([`Plan::hash`]) and the runs' `scenario_hash` take those files by their
//! contents, so a moved checkout keeps both.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::SweepError;
use super::file::{FaultSeed, ParameterSpec, Scale, SweepFile};
use crate::scenario::{ScenarioFile, Set};

/// The resolved sweep (see the module docs); serialisable, so that a cluster's workers
/// receive it whole (`phorce.sweep`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Plan {
    /// The sweep's name.
    pub name: String,
    /// What the sweep asks.
    pub description: String,
    /// How messages name the base scenario (its path, or `NAME.toml (built-in)`).
    pub base_shown: String,
    /// The base scenario as it runs without settings (overlays merged), as TOML.
    pub base_toml: String,
    /// The seed of the random parameters.
    pub seed: u64,
    /// Draws of the random parameters per grid point.
    pub samples: usize,
    /// The parameters' columns, in the file's order.
    pub columns: Vec<String>,
    /// The grid axes, in the file's order.
    pub axes: Vec<Axis>,
    /// The random parameters, in the file's order.
    pub randoms: Vec<Random>,
    /// The figures collected (paths into the run's summary).
    pub figures: Vec<String>,
    /// The boolean figures a run must have `true` to pass.
    pub require: Vec<String>,
    /// Where the runs' noise seeds come from.
    #[serde(default)]
    pub fault_seed: FaultSeed,
    /// Whether each run is also audited (`collect.audit`).
    #[serde(default)]
    pub audit: bool,
}

/// One grid axis: its column and its levels.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Axis {
    /// The position of its column in [`Plan::columns`].
    pub column: usize,
    /// Whether its settings come before every other parameter's (an overlay: the parameters
    /// then change what it set).
    pub first: bool,
    /// The levels.
    pub levels: Vec<Level>,
}

/// One level of an axis: its label in the table and the `--set` arguments it applies.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Level {
    /// The label (a number, a string).
    pub label: Value,
    /// The settings, as `--set` takes them (`environment.stiffness=100.0`).
    pub sets: Vec<String>,
}

/// A random parameter.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Random {
    /// The position of its column in [`Plan::columns`].
    pub column: usize,
    /// The scenario key.
    pub key: String,
    /// Log-uniform (else uniform).
    pub log: bool,
    /// The lower end.
    pub low: f64,
    /// The upper end.
    pub high: f64,
}

/// One run's parameters: the labels in column order and the settings in the order applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The parameters' values, in [`Plan::columns`] order.
    pub parameters: Vec<Value>,
    /// The `--set` arguments (overlays first, then the parameters in the file's order, then
    /// the run's name and `variants=[]`: a sweep runs each scenario's main run).
    pub sets: Vec<String>,
}

/// SplitMix64's output function (Steele, Lea & Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014): a bijective 64-bit mix whose outputs pass BigCrush.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The uniform draw in `[0, 1)` of random parameter `k` at run `index` (53 bits).
pub fn unit_draw(seed: u64, index: u64, k: u64) -> f64 {
    let x = splitmix64(splitmix64(seed ^ splitmix64(index)) ^ k);
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The seed of fault `j` of run `index` under `fault_seed = "per-run"`: SplitMix64 of the
/// sweep's seed, the index and `j` on a stream apart from the random parameters' (the top
/// bit of the stream number set), cut to 63 bits (a TOML integer is signed).
pub fn fault_seed(seed: u64, index: u64, j: u64) -> u64 {
    splitmix64(splitmix64(seed ^ splitmix64(index)) ^ (j | 1 << 63)) >> 1
}

/// A case's setting `key = v` with the robot's files rebased onto `dir` as the scenario
/// loader rebases a file's (`crate::scenario::robot::rebase_table`): `robot = {..}`,
/// `robot.urdf`, `robot.armature` / `robot.flexible` (a table with `file`) and their `.file`.
fn rebased_setting(key: &str, v: &toml::Value, dir: &std::path::Path) -> toml::Value {
    let path: Vec<&str> = key.split('.').collect();
    if path.first() != Some(&"robot") || key.contains('[') {
        return v.clone();
    }
    let mut nested = v.clone();
    for k in path.iter().rev() {
        let mut t = toml::Table::new();
        t.insert((*k).to_owned(), nested);
        nested = toml::Value::Table(t);
    }
    if let toml::Value::Table(t) = &mut nested {
        crate::scenario::robot::rebase_table(t, dir);
    }
    let mut here = nested;
    for k in &path {
        here = match here {
            toml::Value::Table(mut t) => match t.remove(*k) {
                Some(v) => v,
                None => return v.clone(),
            },
            _ => return v.clone(),
        };
    }
    here
}

/// `v` as `--set` takes it (TOML).
fn toml_text(v: &toml::Value) -> String {
    v.to_string()
}

fn float(v: f64) -> toml::Value {
    toml::Value::Float(v)
}

fn json_of(v: &toml::Value) -> Value {
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// The `i`-th of `steps` values from `from` to `to` (both ends exact).
pub fn grid_value(from: f64, to: f64, steps: usize, scale: Scale, i: usize) -> f64 {
    if i == 0 || steps <= 1 {
        return from;
    }
    if i + 1 == steps {
        return to;
    }
    let t = i as f64 / (steps - 1) as f64;
    match scale {
        Scale::Linear => from + (to - from) * t,
        Scale::Log => {
            let (a, b) = (from.log10(), to.log10());
            10f64.powf(a + (b - a) * t)
        }
    }
}

/// The keys an overlay `over` changes in `base`, as `--set` arguments: a table merges key by
/// key unless it names another `kind` than the base's (then it replaces the base's whole),
/// any other value replaces; `base`, `name` and `description` at the top are skipped. This is
/// the merge of an overlay on its base (`crate::scenario`, "Overlays") written as settings.
pub fn overlay_sets(over: &toml::Table, base: &toml::Table) -> Vec<String> {
    fn walk(over: &toml::Table, base: Option<&toml::Table>, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in over {
            if prefix.is_empty() && matches!(k.as_str(), "base" | "name" | "description") {
                continue;
            }
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            let b = base.and_then(|b| b.get(k));
            match (b, v) {
                (Some(toml::Value::Table(b)), toml::Value::Table(o))
                    if o.get("kind").is_none_or(|kind| b.get("kind") == Some(kind)) =>
                {
                    walk(o, Some(b), &path, out);
                }
                (None, toml::Value::Table(o)) if o.get("kind").is_none() => {
                    walk(o, None, &path, out);
                }
                _ => out.push(format!("{path}={}", toml_text(v))),
            }
        }
    }
    let mut out = Vec::new();
    walk(over, Some(base), "", &mut out);
    out
}

impl Plan {
    /// Resolves `file` (read from `dir`, against which its relative paths are taken): loads
    /// the base scenario and the overlays, and turns every parameter into its levels.
    ///
    /// # Errors
    /// [`SweepError::Invalid`] for a field out of range, [`SweepError::Base`] for a base
    /// scenario that does not load (or has a comparison matrix), [`SweepError::Io`] for an
    /// overlay that cannot be read, [`SweepError::Level`] for a level that the base scenario
    /// refuses (checked for every level of every axis, against the base).
    pub fn resolve(
        file: &SweepFile,
        dir: &std::path::Path,
        source_name: &str,
    ) -> Result<Self, SweepError> {
        super::file::validate(file).map_err(|(field, message)| SweepError::Invalid {
            source_name: source_name.to_owned(),
            field,
            message,
        })?;
        // Absolute, so that the robot files it names resolve from any directory.
        let absolute = std::path::absolute(dir).map_err(|e| SweepError::Io {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        let dir = absolute.as_path();
        let base_arg = {
            let p = dir.join(&file.base);
            if p.is_file() {
                p.display().to_string()
            } else {
                file.base.clone()
            }
        };
        let loaded = crate::cli::load::scenario(&base_arg, &[]).map_err(|e| SweepError::Base {
            source_name: source_name.to_owned(),
            message: e.to_string(),
        })?;
        if loaded.file.matrix.is_some() {
            return Err(SweepError::Base {
                source_name: source_name.to_owned(),
                message: format!(
                    "{} is a comparison matrix: a sweep runs one scenario per point (make the \
                     situations or controllers a parameter)",
                    loaded.shown
                ),
            });
        }
        let base_toml = toml::to_string(&loaded.file).map_err(|e| SweepError::Base {
            source_name: source_name.to_owned(),
            message: format!("{} cannot be written as TOML: {e}", loaded.shown),
        })?;
        let base_table: toml::Table = base_toml.parse().map_err(|e| SweepError::Base {
            source_name: source_name.to_owned(),
            message: format!("{}: {e}", loaded.shown),
        })?;
        let mut plan = Plan {
            name: file.name.clone(),
            description: file.description.clone(),
            base_shown: loaded.shown.clone(),
            base_toml,
            seed: file.seed,
            samples: file.samples,
            columns: Vec::new(),
            axes: Vec::new(),
            randoms: Vec::new(),
            figures: file.collect.figures.clone(),
            require: file.collect.require.clone(),
            fault_seed: file.fault_seed,
            audit: file.collect.audit,
        };
        // The base as written and as the plan carries it must be the same scenario.
        let again = plan.scenario_with(&[])?;
        if crate::cli::load::scenario_hash(&again) != loaded.hash() {
            return Err(SweepError::Base {
                source_name: source_name.to_owned(),
                message: format!(
                    "{} does not survive a TOML round trip (a phorce defect, please report it)",
                    loaded.shown
                ),
            });
        }
        for (i, p) in file.parameters.iter().enumerate() {
            let column = plan.columns.len();
            plan.columns.push(p.column().to_owned());
            let levels: Vec<Level> = match p {
                ParameterSpec::Grid {
                    key,
                    from,
                    to,
                    steps,
                    scale,
                } => (0..*steps)
                    .map(|j| {
                        let v = grid_value(*from, *to, *steps, *scale, j);
                        Level {
                            label: Value::from(v),
                            sets: vec![format!("{key}={}", toml_text(&float(v)))],
                        }
                    })
                    .collect(),
                ParameterSpec::List { key, values } => values
                    .iter()
                    .map(|v| Level {
                        label: json_of(v),
                        sets: vec![format!("{key}={}", toml_text(v))],
                    })
                    .collect(),
                ParameterSpec::Uniform { key, low, high, .. }
                | ParameterSpec::LogUniform { key, low, high, .. } => {
                    plan.randoms.push(Random {
                        column,
                        key: key.clone(),
                        log: matches!(p, ParameterSpec::LogUniform { .. }),
                        low: *low,
                        high: *high,
                    });
                    continue;
                }
                ParameterSpec::Overlay { none, files, .. } => {
                    let mut levels = Vec::new();
                    if *none {
                        levels.push(Level {
                            label: Value::from("none"),
                            sets: Vec::new(),
                        });
                    }
                    for (j, f) in files.iter().enumerate() {
                        let path = dir.join(f);
                        let text =
                            crate::scenario::read_text(&path, crate::scenario::MAX_FILE_BYTES)
                                .map_err(|message| SweepError::Io {
                                    path: format!(
                                        "{} (parameters[{i}].files[{j}])",
                                        path.display()
                                    ),
                                    message,
                                })?;
                        let mut over: toml::Table =
                            text.parse().map_err(|e: toml::de::Error| SweepError::Io {
                                path: format!("{} (parameters[{i}].files[{j}])", path.display()),
                                message: e.message().trim().to_owned(),
                            })?;
                        // Its robot files are named relative to it.
                        crate::scenario::robot::rebase_table(
                            &mut over,
                            path.parent().unwrap_or(dir),
                        );
                        let label = path
                            .file_stem()
                            .map_or_else(|| f.clone(), |s| s.to_string_lossy().into_owned());
                        levels.push(Level {
                            label: Value::from(label),
                            sets: overlay_sets(&over, &base_table),
                        });
                    }
                    levels
                }
                ParameterSpec::Cases { cases, .. } => cases
                    .iter()
                    .map(|c| Level {
                        label: Value::from(c.name.clone()),
                        sets: c
                            .set
                            .iter()
                            .map(|(k, v)| format!("{k}={}", toml_text(&rebased_setting(k, v, dir))))
                            .collect(),
                    })
                    .collect(),
            };
            // Every level must fit the base on its own (a typo in a key fails here, before
            // any run, naming the parameter).
            for (j, l) in levels.iter().enumerate() {
                plan.scenario_with(&l.sets).map_err(|e| SweepError::Level {
                    source_name: source_name.to_owned(),
                    parameter: format!("parameters[{i}]"),
                    level: j,
                    message: e.to_string(),
                })?;
            }
            plan.axes.push(Axis {
                column,
                first: matches!(p, ParameterSpec::Overlay { .. }),
                levels,
            });
        }
        let total = plan.axes.iter().try_fold(plan.samples as u64, |n, a| {
            n.checked_mul(a.levels.len() as u64)
        });
        match total {
            Some(n) if n <= super::file::MAX_RUNS => Ok(plan),
            _ => Err(SweepError::Invalid {
                source_name: source_name.to_owned(),
                field: "parameters".into(),
                message: format!(
                    "ask for more than {} runs (the product of the levels and samples)",
                    super::file::MAX_RUNS
                ),
            }),
        }
    }

    /// The number of runs.
    pub fn len(&self) -> usize {
        self.axes
            .iter()
            .fold(self.samples, |n, a| n * a.levels.len())
    }

    /// Whether the sweep has no runs (never, for a validated file).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The name of run `index`: `NAME-000012`.
    pub fn run_name(&self, index: usize) -> String {
        format!("{}-{index:06}", self.name)
    }

    /// The parameters of run `index` (see the module docs).
    ///
    /// # Panics
    /// If `index >= self.len()` (a programmer error).
    pub fn point(&self, index: usize) -> Point {
        assert!(
            index < self.len(),
            "run index {index} of {} runs",
            self.len()
        );
        let mut parameters = vec![Value::Null; self.columns.len()];
        let mut rest = index / self.samples;
        let mut chosen = vec![0; self.axes.len()];
        for (a, axis) in self.axes.iter().enumerate().rev() {
            let n = axis.levels.len();
            chosen[a] = rest % n;
            rest /= n;
        }
        let mut first = Vec::new();
        let mut later: Vec<(usize, Vec<String>)> = Vec::new();
        for (axis, &l) in self.axes.iter().zip(&chosen) {
            let level = &axis.levels[l];
            parameters[axis.column] = level.label.clone();
            if axis.first {
                first.extend(level.sets.iter().cloned());
            } else {
                later.push((axis.column, level.sets.clone()));
            }
        }
        for (k, r) in self.randoms.iter().enumerate() {
            let u = unit_draw(self.seed, index as u64, k as u64);
            let v = if r.log {
                (r.low.ln() + (r.high.ln() - r.low.ln()) * u).exp()
            } else {
                r.low + (r.high - r.low) * u
            };
            parameters[r.column] = Value::from(v);
            later.push((
                r.column,
                vec![format!("{}={}", r.key, toml_text(&float(v)))],
            ));
        }
        later.sort_by_key(|(c, _)| *c);
        let mut sets = first;
        sets.extend(later.into_iter().flat_map(|(_, s)| s));
        if self.fault_seed == FaultSeed::PerRun {
            sets.extend(self.noise_seeds(index, &sets));
        }
        sets.push(format!(
            "name={}",
            toml_text(&toml::Value::String(self.run_name(index)))
        ));
        sets.push("variants=[]".into());
        Point { parameters, sets }
    }

    /// The settings `faults[j].seed=...` that give every `sensor-noise` fault of the base
    /// with `sets` applied its per-run seed ([`fault_seed`]); none when `sets` do not apply
    /// (the run's scenario is then refused with the loader's message).
    fn noise_seeds(&self, index: usize, sets: &[String]) -> Vec<String> {
        let Ok(parsed) = sets
            .iter()
            .map(|s| Set::parse(s))
            .collect::<Result<Vec<_>, _>>()
        else {
            return Vec::new();
        };
        let Ok(table) = crate::scenario::settings_applied(&self.base_toml, &parsed) else {
            return Vec::new();
        };
        let Some(toml::Value::Array(faults)) = table.get("faults") else {
            return Vec::new();
        };
        faults
            .iter()
            .enumerate()
            .filter(|(_, f)| f.get("kind").and_then(toml::Value::as_str) == Some("sensor-noise"))
            .map(|(j, _)| {
                format!(
                    "faults[{j}].seed={}",
                    fault_seed(self.seed, index as u64, j as u64)
                )
            })
            .collect()
    }

    /// The base scenario with `sets` applied, validated as `phorce run --set` validates.
    ///
    /// # Errors
    /// [`SweepError::Scenario`] with the loader's message.
    pub fn scenario_with(&self, sets: &[String]) -> Result<ScenarioFile, SweepError> {
        let parsed = sets
            .iter()
            .map(|s| Set::parse(s))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| SweepError::Scenario(e.to_string()))?;
        ScenarioFile::from_toml_str_with(&self.base_toml, &self.base_shown, &parsed)
            .map_err(|e| SweepError::Scenario(e.to_string()))
    }

    /// The scenario of run `index`.
    ///
    /// # Errors
    /// As [`Plan::scenario_with`].
    pub fn scenario(&self, index: usize) -> Result<ScenarioFile, SweepError> {
        self.scenario_with(&self.point(index).sets)
    }

    /// The plan's hash (FNV-1a 64 of its JSON, as `scenario_hash`): two sweeps with the same
    /// hash run the same scenarios and collect the same figures. The files the plan names by
    /// absolute paths (the base scenario, the robots' files of cases and overlays) enter by
    /// the hash of their contents, not by their paths: the same sweep in a checkout moved
    /// elsewhere has the same hash, and its output directory resumes.
    pub fn hash(&self) -> String {
        let text =
            crate::cli::load::files_by_content(&serde_json::to_string(self).unwrap_or_default());
        format!(
            "fnv1a64:{:016x}",
            crate::cli::load::fnv1a64(text.as_bytes())
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_gives_the_reference_sequence() {
        // The first outputs of the reference generator from state 0 (Vigna's splitmix64.c:
        // state += 0x9e3779b97f4a7c15, then the mix), i.e. splitmix64(k · 0x9e37…).
        let g = 0x9e37_79b9_7f4a_7c15_u64;
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(g), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(splitmix64(g.wrapping_mul(2)), 0x06c4_5d18_8009_454f);
    }

    #[test]
    fn unit_draws_are_in_the_unit_interval_and_depend_on_every_input() {
        let u = unit_draw(7, 12, 0);
        assert!((0.0..1.0).contains(&u));
        assert_eq!(u, unit_draw(7, 12, 0));
        assert_ne!(u, unit_draw(8, 12, 0));
        assert_ne!(u, unit_draw(7, 13, 0));
        assert_ne!(u, unit_draw(7, 12, 1));
        // The mean of many draws is 1/2 within 5 standard errors (1/sqrt(12 n)).
        let n = 20_000;
        let mean = (0..n).map(|i| unit_draw(1, i, 0)).sum::<f64>() / n as f64;
        assert!(
            (mean - 0.5).abs() < 5.0 / (12.0 * n as f64).sqrt(),
            "{mean}"
        );
    }

    #[test]
    fn grids_hit_their_ends_and_space_evenly() {
        assert_eq!(grid_value(1e2, 1e6, 5, Scale::Log, 0), 1e2);
        assert_eq!(grid_value(1e2, 1e6, 5, Scale::Log, 4), 1e6);
        // 10^(2 + k): the decades between, to round-off.
        for (k, want) in [(1, 1e3), (2, 1e4), (3, 1e5)] {
            let v = grid_value(1e2, 1e6, 5, Scale::Log, k);
            assert!((v - want).abs() <= 4.0 * f64::EPSILON * want, "{k}: {v}");
        }
        assert_eq!(grid_value(0.0, 1.0, 5, Scale::Linear, 1), 0.25);
        assert_eq!(grid_value(3.0, 9.0, 1, Scale::Linear, 0), 3.0);
    }

    #[test]
    fn an_overlay_becomes_the_settings_its_merge_would_make() {
        let base: toml::Table =
            "name = \"b\"\n[environment]\nkind = \"table\"\nheight = 0.6\n[tank]\nlower_limit = 1.0\n"
                .parse()
                .unwrap();
        let over: toml::Table = "base = \"x.toml\"\nname = \"o\"\n[tank]\nlower_limit = 2.0\n\
                                 [environment]\nkind = \"wall\"\nheight = 0.5\n\
                                 [[faults]]\nkind = \"contact-loss\"\nstart = 4.0\n"
            .parse()
            .unwrap();
        let mut sets = overlay_sets(&over, &base);
        sets.sort();
        assert_eq!(
            sets,
            [
                // Another kind replaces the table whole; an array replaces.
                "environment={ height = 0.5, kind = \"wall\" }",
                "faults=[{ kind = \"contact-loss\", start = 4.0 }]",
                "tank.lower_limit=2.0",
            ]
        );
    }
}
