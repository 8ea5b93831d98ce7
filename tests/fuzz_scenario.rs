//! Structured fuzzing of the scenario loader: mutated and truncated versions of every shipped
//! scenario file (`scenarios/*.toml`) give a typed error that names a line and column (syntax)
//! or a field path (semantics), or a scenario that keeps every promise of the validator — never
//! a panic, never a hang (issue 8, item 4). The number of cases is bounded to keep CI fast;
//! `PROPTEST_CASES` raises it for a longer local run.

use std::path::Path;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use phorce::scenario::schema::{DisturbanceSpec, EnvironmentSpec, PhaseSpec};
use phorce::scenario::{ScenarioError, ScenarioFile, VARIANTS};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// The shipped scenario files, read once from the repository: `(file name, text)`.
fn corpus() -> &'static [(String, String)] {
    static CORPUS: OnceLock<Vec<(String, String)>> = OnceLock::new();
    CORPUS.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .map(|p| {
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read_to_string(&p).unwrap())
            })
            .collect();
        files.sort();
        assert!(
            files.len() >= 7,
            "expected the shipped scenarios in {}",
            dir.display()
        );
        files
    })
}

/// One edit of a document; positions are relative (0..1) so that they fit any file.
#[derive(Clone, Debug)]
enum Mutation {
    /// Cut the document at a relative position (moved back to a char boundary).
    Truncate(f64),
    /// Replace the byte at a relative position (the result is read as lossy UTF-8).
    Byte(f64, u8),
    /// Replace the character at a relative position.
    Char(f64, char),
    /// Delete a line.
    DeleteLine(f64),
    /// Repeat a line.
    DuplicateLine(f64),
    /// Replace the n-th numeric value with a hostile one.
    Number(f64, &'static str),
    /// Replace the contents of the n-th single-line string.
    Str(f64, &'static str),
    /// Delete the n-th `key = value` line.
    DeleteKey(f64),
    /// Insert a line (an unknown key, a known key in a possibly wrong table, a whole table).
    InsertKey(f64, &'static str),
}

const CHARS: [char; 14] = [
    '=',
    '[',
    ']',
    '{',
    '}',
    '"',
    '\'',
    '#',
    '\n',
    ',',
    '.',
    '\0',
    'é',
    '\u{10ffff}',
];

const HOSTILE_NUMBERS: [&str; 28] = [
    "nan",
    "-nan",
    "inf",
    "+inf",
    "-inf",
    "-1",
    "-1.0",
    "0",
    "0.0",
    "-0.0",
    "1e308",
    "1.7976931348623157e308",
    "-1e308",
    "1e400",
    "5e-324",
    "1e-320",
    "-1e-320",
    "1e-300",
    "9223372036854775807",
    "99999999999999999999",
    "0x10",
    "1_000.5",
    "3.1416",
    "1e9",
    "\"1\"",
    "[]",
    "true",
    "",
];

const STRINGS: [&str; 22] = [
    "",
    " ",
    "free",
    "wall",
    "table",
    "rigid",
    "flexible",
    "lwr3",
    "panda",
    "impedance",
    "force",
    "unified",
    "unified-no-tank",
    "constant",
    "critical",
    "paper-eq25",
    "physical",
    "a/b",
    "ü",
    "lwr3_ee",
    "no such frame",
    "\\u0000",
];

const INSERTS: [&str; 20] = [
    "unknown_key = 1",
    "name = \"dup\"",
    "edge_x = 0.5",
    "edge_radius = -1.0",
    "initial_from_task_energy = \"physical\"",
    "initial_energy = 1e308",
    "damping_diagonal = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]",
    "damping_diagonal = [1.0, nan, 1.0, 1.0, 1.0, 1.0]",
    "circle = { radius = 0.1, period = 2.0 }",
    "setpoint_velocity = [0.0, 0.0, 1e308]",
    "settle_with_impedance = 0.0",
    "lowpass_hz = inf",
    "physics_step = 1e-320",
    "record_rate_hz = 1e-320",
    "[[phases]]\nname = \"x\"\nduration = 1e308",
    "[[disturbances]]\nstart = 0.0\nduration = 1.0\nforce = [0.0, 0.0, nan]",
    "disturbances = [{ start = -1.0, duration = nan, force = [0.0, 0.0, 0.0] }]",
    "[matrix]\ncontrollers = []\nsituations = []",
    "[[variants]]\nname = \"a/b\"",
    "[unknown]\nx = 1",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64).prop_map(Mutation::Truncate),
        (0.0..1.0f64, any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
        char_substitution(),
        (0.0..1.0f64).prop_map(Mutation::DeleteLine),
        (0.0..1.0f64).prop_map(Mutation::DuplicateLine),
        hostile_number(),
        replaced_string(),
        (0.0..1.0f64).prop_map(Mutation::DeleteKey),
        inserted_key(),
    ]
}

fn char_substitution() -> impl Strategy<Value = Mutation> {
    (
        0.0..1.0f64,
        prop_oneof![prop::sample::select(&CHARS[..]), any::<char>()],
    )
        .prop_map(|(p, c)| Mutation::Char(p, c))
}

fn hostile_number() -> impl Strategy<Value = Mutation> {
    (0.0..1.0f64, prop::sample::select(&HOSTILE_NUMBERS[..]))
        .prop_map(|(p, v)| Mutation::Number(p, v))
}

fn replaced_string() -> impl Strategy<Value = Mutation> {
    (0.0..1.0f64, prop::sample::select(&STRINGS[..])).prop_map(|(p, v)| Mutation::Str(p, v))
}

fn inserted_key() -> impl Strategy<Value = Mutation> {
    (0.0..1.0f64, prop::sample::select(&INSERTS[..])).prop_map(|(p, v)| Mutation::InsertKey(p, v))
}

fn at(len: usize, p: f64) -> usize {
    ((len as f64 * p) as usize).min(len.saturating_sub(1))
}

/// Byte spans of the numeric values: a run of `[-+0-9.eE_xa-f]` that starts (after an
/// optional sign) with a digit and follows `=`, `[` or `,` (so not the digits of names).
fn number_spans(doc: &str) -> Vec<(usize, usize)> {
    let b = doc.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let signed = (b[i] == b'-' || b[i] == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit);
        if b[i].is_ascii_digit() || signed {
            let before = doc[..i].trim_end().bytes().next_back();
            let mut e = i + 1;
            while e < b.len() && (b[e].is_ascii_alphanumeric() || b"+-._".contains(&b[e])) {
                e += 1;
            }
            if matches!(before, Some(b'=' | b'[' | b',')) {
                spans.push((i, e));
            }
            i = e;
        } else {
            i += 1;
        }
    }
    spans
}

/// Byte spans of the contents of single-line basic strings (`"..."`, not `"""`).
fn string_spans(doc: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut offset = 0;
    for line in doc.split_inclusive('\n') {
        if !line.contains("\"\"\"") {
            let code = line.split('#').next().unwrap_or("");
            let quotes: Vec<usize> = code.match_indices('"').map(|(i, _)| i).collect();
            for pair in quotes.chunks_exact(2) {
                spans.push((offset + pair[0] + 1, offset + pair[1]));
            }
        }
        offset += line.len();
    }
    spans
}

/// Indices of the lines that start a `key = value` pair.
fn key_lines(lines: &[&str]) -> Vec<usize> {
    lines
        .iter()
        .enumerate()
        .filter(|(_, l)| {
            let t = l.trim_start();
            t.starts_with(|c: char| c.is_ascii_alphabetic())
                && t.split_once('=').is_some_and(|(k, _)| {
                    k.trim()
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_')
                })
        })
        .map(|(i, _)| i)
        .collect()
}

fn replace_span(doc: &str, spans: &[(usize, usize)], p: f64, with: &str) -> String {
    if spans.is_empty() {
        return doc.to_string();
    }
    let (s, e) = spans[at(spans.len(), p)];
    format!("{}{}{}", &doc[..s], with, &doc[e..])
}

fn apply(doc: &str, m: &Mutation) -> String {
    if doc.is_empty() {
        return String::new();
    }
    let lines: Vec<&str> = doc.split_inclusive('\n').collect();
    match *m {
        Mutation::Truncate(p) => {
            let mut cut = at(doc.len(), p);
            while !doc.is_char_boundary(cut) {
                cut -= 1;
            }
            doc[..cut].to_string()
        }
        Mutation::Byte(p, b) => {
            let mut bytes = doc.as_bytes().to_vec();
            let i = at(bytes.len(), p);
            bytes[i] = b;
            String::from_utf8_lossy(&bytes).into_owned()
        }
        Mutation::Char(p, c) => {
            let k = at(doc.chars().count(), p);
            doc.chars()
                .enumerate()
                .map(|(i, x)| if i == k { c } else { x })
                .collect()
        }
        Mutation::DeleteLine(p) => {
            let k = at(lines.len(), p);
            let mut out = lines.clone();
            out.remove(k);
            out.concat()
        }
        Mutation::DuplicateLine(p) => {
            let k = at(lines.len(), p);
            let mut out = lines.clone();
            out.insert(k, lines[k]);
            out.concat()
        }
        Mutation::Number(p, v) => replace_span(doc, &number_spans(doc), p, v),
        Mutation::Str(p, v) => replace_span(doc, &string_spans(doc), p, v),
        Mutation::DeleteKey(p) => {
            let keys = key_lines(&lines);
            if keys.is_empty() {
                return doc.to_string();
            }
            let mut out = lines.clone();
            out.remove(keys[at(keys.len(), p)]);
            out.concat()
        }
        Mutation::InsertKey(p, text) => {
            // Between two lines (or at the very end, after a newline).
            let k = ((lines.len() + 1) as f64 * p) as usize;
            let k = k.min(lines.len());
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            if k == lines.len() && !doc.ends_with('\n') {
                out.push("\n".into());
            }
            out.insert(k.min(out.len()), format!("{text}\n"));
            out.concat()
        }
    }
}

/// Whether `field` reads as a field path: `a.b_c[3].d`.
fn is_field_path(field: &str) -> bool {
    !field.is_empty()
        && field.split('.').all(|seg| {
            let (key, index) = seg.split_once('[').unwrap_or((seg, ""));
            !key.is_empty()
                && key
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                && (index.is_empty()
                    || index
                        .strip_suffix(']')
                        .is_some_and(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_digit())))
        })
}

fn positive(what: &str, v: f64) -> Result<(), TestCaseError> {
    prop_assert!(v.is_finite() && v > 0.0, "accepted {what} = {v}");
    Ok(())
}

fn non_negative(what: &str, v: f64) -> Result<(), TestCaseError> {
    prop_assert!(v.is_finite() && v >= 0.0, "accepted {what} = {v}");
    Ok(())
}

fn finite(what: &str, vs: &[f64]) -> Result<(), TestCaseError> {
    prop_assert!(vs.iter().all(|v| v.is_finite()), "accepted {what} = {vs:?}");
    Ok(())
}

/// A ratio that the runner rounds to a count: finite, an integer, at least one.
fn whole_count(what: &str, ratio: f64) -> Result<(), TestCaseError> {
    prop_assert!(
        ratio.is_finite() && ratio.round() >= 1.0 && (ratio - ratio.round()).abs() <= 1e-6 * ratio,
        "accepted {what} = {ratio}"
    );
    Ok(())
}

fn sane_environment(e: &EnvironmentSpec) -> Result<(), TestCaseError> {
    prop_assert!(["wall", "table", "free"].contains(&e.kind.as_str()));
    finite("environment.height", &[e.height])?;
    if e.kind != "free" {
        positive("environment.stiffness", e.stiffness)?;
    }
    non_negative("environment.damping", e.damping)?;
    non_negative("environment.friction_coulomb", e.friction_coulomb)?;
    non_negative("environment.friction_viscous", e.friction_viscous)?;
    positive("environment.friction_smoothing", e.friction_smoothing)?;
    prop_assert_eq!(e.kind == "table", e.edge_x.is_some());
    if let Some(x) = e.edge_x {
        finite("environment.edge_x", &[x])?;
    }
    if e.kind == "table" {
        positive("environment.edge_radius", e.edge_radius.unwrap_or(0.01))?;
    }
    Ok(())
}

fn sane_phases(ps: &[PhaseSpec]) -> Result<(), TestCaseError> {
    prop_assert!(!ps.is_empty(), "accepted an empty phase list");
    for p in ps {
        positive("phase duration", p.duration)?;
        let motions = [
            p.setpoint_to.is_some(),
            p.setpoint_velocity.is_some(),
            p.circle.is_some(),
        ];
        prop_assert!(motions.iter().filter(|m| **m).count() <= 1);
        finite(
            "setpoint_to",
            p.setpoint_to.as_ref().map_or(&[], |v| &v[..]),
        )?;
        finite(
            "setpoint_velocity",
            p.setpoint_velocity.as_ref().map_or(&[], |v| &v[..]),
        )?;
        if let Some(c) = &p.circle {
            positive("circle.radius", c.radius)?;
            positive("circle.period", c.period)?;
        }
    }
    let total: f64 = ps.iter().map(|p| p.duration).sum();
    positive("total phase duration", total)
}

fn sane_disturbances(ds: &[DisturbanceSpec]) -> Result<(), TestCaseError> {
    for d in ds {
        non_negative("disturbance start", d.start)?;
        positive("disturbance duration", d.duration)?;
        finite("disturbance force", &d.force)?;
    }
    Ok(())
}

/// What the validator promises of an accepted file (`src/scenario/validate.rs`), and what the
/// runner derives from it: the counts it rounds to integers are finite and at least one.
fn sane(s: &ScenarioFile) -> Result<(), TestCaseError> {
    prop_assert!(
        !s.name.is_empty()
            && s.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    );
    prop_assert_eq!(s.robot.model.as_str(), "lwr3");
    // The robot's files were read and checked: one q0 entry per joint of its URDF.
    let robot = s.robot.resolved.as_ref();
    prop_assert_eq!(robot.map(|r| r.joints), Some(s.robot.q0_deg.len()));
    finite("robot.q0_deg", &s.robot.q0_deg)?;

    let c = &s.controller;
    prop_assert!(VARIANTS.contains(&c.variant.as_str()));
    positive("controller.rate_hz", c.rate_hz)?;
    for &k in c
        .translational_stiffness
        .iter()
        .chain(&c.rotational_stiffness)
    {
        positive("controller stiffness", k)?;
    }
    prop_assert!(["critical", "constant"].contains(&c.damping.as_str()));
    non_negative("controller.damping_ratio", c.damping_ratio)?;
    if c.damping == "constant" {
        let d = c.damping_diagonal.as_ref();
        prop_assert!(d.is_some(), "constant damping without a diagonal");
        for &v in d.into_iter().flatten() {
            non_negative("controller.damping_diagonal", v)?;
        }
    }
    for (what, v) in [("kp", c.force.kp), ("kd", c.force.kd), ("ki", c.force.ki)] {
        non_negative(what, v)?;
    }
    positive("integral_limit", c.force.integral_limit)?;
    positive("derivative_cutoff_hz", c.force.derivative_cutoff_hz)?;
    if let Some(sh) = &c.shaping {
        positive("d_max", sh.d_max)?;
        positive("phi_max", sh.phi_max)?;
        prop_assert!(sh.phi_max <= std::f64::consts::PI);
    }

    let t = &s.tank;
    positive("tank.lower_limit", t.lower_limit)?;
    positive("tank.upper_limit", t.upper_limit)?;
    prop_assert!(t.upper_limit > t.lower_limit);
    positive("tank.max_joint_speed", t.max_joint_speed)?;
    prop_assert!(["eq12", "paper-fig4"].contains(&t.detach.as_str()));
    prop_assert!(["graded", "hard-switch"].contains(&t.release.as_str()));
    if let Some(a) = t.max_joint_acceleration {
        positive("tank.max_joint_acceleration", a)?;
    }
    match (t.initial_energy, &t.initial_from_task_energy) {
        // T(0) < T_l only under the detach reading (a tank that starts detached), T(0) > 0.
        (Some(e), None) => prop_assert!(
            e.is_finite()
                && e > 0.0
                && e <= t.upper_limit
                && (e >= t.lower_limit || t.detach == "paper-fig4"),
            "accepted tank.initial_energy = {e}"
        ),
        (None, Some(m)) => prop_assert!(["paper-eq25", "physical"].contains(&m.as_str())),
        other => prop_assert!(false, "accepted tank initialisation {other:?}"),
    }

    sane_environment(&s.environment)?;
    if let Some(f) = s.sensor.lowpass_hz {
        positive("sensor.lowpass_hz", f)?;
    }
    finite("task.desired_force", &s.task.desired_force)?;
    non_negative("task.force_ramp", s.task.force_ramp)?;
    finite(
        "task.initial_setpoint",
        s.task.initial_setpoint.as_ref().map_or(&[], |v| &v[..]),
    )?;

    positive("simulation.physics_step", s.simulation.physics_step)?;
    positive("simulation.record_rate_hz", s.simulation.record_rate_hz)?;
    whole_count(
        "substeps per control period",
        1.0 / c.rate_hz / s.simulation.physics_step,
    )?;
    whole_count(
        "control ticks per record",
        c.rate_hz / s.simulation.record_rate_hz,
    )?;
    sane_phases(&s.phases)?;
    positive("scenario duration", s.duration())?;
    // The runner sizes its recording from these: they must stay within the limits.
    prop_assert!(s.duration() <= phorce::scenario::MAX_DURATION_S);
    prop_assert!(s.duration() * s.simulation.record_rate_hz <= phorce::scenario::MAX_RECORDED_ROWS);
    sane_disturbances(&s.disturbances)?;
    for v in &s.variants {
        prop_assert!(!v.name.is_empty() && !v.name.contains('/'));
        if let Some(t) = v.settle_with_impedance {
            positive("settle_with_impedance", t)?;
        }
        if let Some(m) = &v.initial_from_task_energy {
            prop_assert!(["paper-eq25", "physical"].contains(&m.as_str()));
        }
    }
    if let Some(m) = &s.matrix {
        prop_assert!(!m.controllers.is_empty());
        prop_assert!(m.controllers.iter().all(|v| VARIANTS.contains(&v.as_str())));
        for sit in &m.situations {
            sane_environment(&sit.environment)?;
            sane_phases(&sit.phases)?;
            sane_disturbances(&sit.disturbances)?;
            finite(
                "situation initial_setpoint",
                sit.initial_setpoint.as_ref().map_or(&[], |v| &v[..]),
            )?;
        }
    }
    Ok(())
}

/// Loads the mutated document: a refusal must say where, an acceptance must be sane, and
/// neither may take long.
fn check(doc: &str) -> Result<(), TestCaseError> {
    let start = Instant::now();
    let loaded = ScenarioFile::from_toml_str(doc, "fuzzed.toml");
    let elapsed = start.elapsed();
    // A hang guard, not a performance claim: parsing a 5 kB file takes well under 1 ms.
    prop_assert!(elapsed < Duration::from_secs(1), "parse took {elapsed:?}");
    match loaded {
        Ok(s) => sane(&s)?,
        Err(e) => {
            let shown = e.to_string();
            match &e {
                ScenarioError::Syntax {
                    source_name,
                    line,
                    column,
                    message,
                } => {
                    prop_assert_eq!(source_name.as_str(), "fuzzed.toml");
                    prop_assert!(*line >= 1 && *column >= 1);
                    prop_assert!(*line <= doc.split('\n').count(), "line {line} past the end");
                    prop_assert!(!message.is_empty(), "empty syntax message: {shown}");
                    let at = format!("fuzzed.toml:{line}:{column}: ");
                    prop_assert!(shown.starts_with(&at), "{shown}");
                }
                ScenarioError::Invalid { field, message, .. } => {
                    prop_assert!(
                        is_field_path(field),
                        "not a field path: {field:?} ({shown})"
                    );
                    prop_assert!(!message.is_empty(), "empty message: {shown}");
                    let at = format!("fuzzed.toml: {field} ");
                    prop_assert!(shown.starts_with(&at), "{shown}");
                }
                other => prop_assert!(false, "neither syntax nor semantics: {other}"),
            }
        }
    }
    Ok(())
}

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(512);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5ce0_f022),
        failure_persistence: None,
        ..Config::default()
    }
}

/// A shipped file, by index.
fn file() -> impl Strategy<Value = usize> {
    0..corpus().len()
}

fn mutate(f: usize, ms: &[Mutation]) -> String {
    ms.iter().fold(corpus()[f].1.clone(), |d, m| apply(&d, m))
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn truncated_scenarios_are_refused_or_sane(f in file(), p in 0.0..1.0f64) {
        check(&mutate(f, &[Mutation::Truncate(p)]))?;
    }

    #[test]
    fn line_edits_are_refused_or_sane(
        f in file(),
        ms in prop::collection::vec(
            prop_oneof![
                (0.0..1.0f64).prop_map(Mutation::DeleteLine),
                (0.0..1.0f64).prop_map(Mutation::DuplicateLine),
            ],
            1..4,
        ),
    ) {
        check(&mutate(f, &ms))?;
    }

    #[test]
    fn substituted_bytes_and_chars_are_refused_or_sane(
        f in file(),
        ms in prop::collection::vec(
            prop_oneof![
                (0.0..1.0f64, any::<u8>()).prop_map(|(p, b)| Mutation::Byte(p, b)),
                char_substitution(),
            ],
            1..4,
        ),
    ) {
        check(&mutate(f, &ms))?;
    }

    #[test]
    fn hostile_numbers_are_refused_or_sane(
        f in file(),
        ms in prop::collection::vec(hostile_number(), 1..4),
    ) {
        check(&mutate(f, &ms))?;
    }

    #[test]
    fn replaced_strings_are_refused_or_sane(
        f in file(),
        ms in prop::collection::vec(replaced_string(), 1..4),
    ) {
        check(&mutate(f, &ms))?;
    }

    #[test]
    fn deleted_and_inserted_keys_are_refused_or_sane(
        f in file(),
        ms in prop::collection::vec(
            prop_oneof![(0.0..1.0f64).prop_map(Mutation::DeleteKey), inserted_key()],
            1..4,
        ),
    ) {
        check(&mutate(f, &ms))?;
    }

    #[test]
    fn mixed_mutations_are_refused_or_sane(
        f in file(),
        ms in prop::collection::vec(mutation(), 1..6),
    ) {
        check(&mutate(f, &ms))?;
    }
}

#[test]
fn every_shipped_scenario_loads_and_is_sane() {
    for (name, text) in corpus() {
        let s = ScenarioFile::from_toml_str(text, name).unwrap_or_else(|e| panic!("{e}"));
        sane(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn the_mutations_do_change_the_documents() {
    // Guard against a fuzzer that silently fuzzes nothing: every kind of edit finds its target
    // in every shipped file.
    for (name, text) in corpus() {
        assert!(
            number_spans(text).len() > 20,
            "{name}: too few numbers found"
        );
        assert!(
            string_spans(text).len() > 4,
            "{name}: too few strings found"
        );
        assert!(
            key_lines(&text.lines().collect::<Vec<_>>()).len() > 20,
            "{name}"
        );
        for m in [
            Mutation::Truncate(0.5),
            Mutation::Byte(0.5, b'#'),
            Mutation::Char(0.5, '\u{10ffff}'),
            Mutation::DeleteLine(0.5),
            Mutation::DuplicateLine(0.5),
            Mutation::Number(0.5, "nan"),
            Mutation::Str(0.5, "a/b"),
            Mutation::DeleteKey(0.5),
            Mutation::InsertKey(0.5, "unknown_key = 1"),
        ] {
            assert_ne!(&apply(text, &m), text, "{name}: {m:?} changed nothing");
        }
    }
}

#[test]
fn a_hostile_number_is_refused_with_its_field_and_a_cut_file_with_its_position() {
    let (_, text) = corpus()
        .iter()
        .find(|(n, _)| n == "contact-loss.toml")
        .unwrap();
    let doc = text.replace("physics_step = 5e-5", "physics_step = nan");
    let e = ScenarioFile::from_toml_str(&doc, "fuzzed.toml").unwrap_err();
    assert_eq!(
        e.to_string(),
        "fuzzed.toml: simulation.physics_step must be finite (got NaN)"
    );
    let cut = &text[..text.find("[tank]").unwrap() + 3];
    let e = ScenarioFile::from_toml_str(cut, "fuzzed.toml").unwrap_err();
    assert!(matches!(e, ScenarioError::Syntax { line: 37, .. }), "{e}");
    let doc = text.replace("[sensor]", "[sensor]\nunknown_key = 1");
    let e = ScenarioFile::from_toml_str(&doc, "fuzzed.toml").unwrap_err();
    assert!(e.to_string().starts_with("fuzzed.toml:54:1: "), "{e}");
}

fn shipped(name: &str) -> &'static str {
    &corpus().iter().find(|(n, _)| n == name).unwrap().1
}

fn refused_field(doc: &str) -> String {
    match ScenarioFile::from_toml_str(doc, "fuzzed.toml") {
        Err(ScenarioError::Invalid { field, .. }) => field,
        other => panic!("expected a semantic refusal, got {other:?}"),
    }
}

/// Found by `hostile_numbers_are_refused_or_sane`: the pushes of a Table II situation were not
/// validated at all (a `NaN` force, a negative start, a zero duration were accepted).
#[test]
fn regression_matrix_situation_disturbances_are_validated() {
    let text = shipped("table-ii.toml");
    let push = "disturbances = [{ start = 1.5, duration = 1.0, force = [10.0, 0.0, 0.0] }]";
    assert!(text.contains(push));
    for (bad, field) in [
        (
            "start = -1.5, duration = 1.0, force = [10.0, 0.0, 0.0]",
            "start",
        ),
        (
            "start = 1.5, duration = 0.0, force = [10.0, 0.0, 0.0]",
            "duration",
        ),
        (
            "start = 1.5, duration = 1.0, force = [10.0, nan, 0.0]",
            "force[1]",
        ),
    ] {
        let doc = text.replace(push, &format!("disturbances = [{{ {bad} }}]"));
        assert_eq!(
            refused_field(&doc),
            format!("matrix.situations[0].disturbances[0].{field}")
        );
    }
}

/// A step or a recording rate so small that the runner's count (substeps per control period,
/// control ticks per record) overflows to infinity: `inf - inf.round()` is `NaN`, which the
/// divisibility check let through.
#[test]
fn regression_counts_that_overflow_to_infinity_are_refused() {
    let text = shipped("contact-loss.toml");
    let doc = text.replace("physics_step = 5e-5", "physics_step = 5e-324");
    assert_eq!(refused_field(&doc), "simulation.physics_step");
    let doc = text.replace("record_rate_hz = 200.0", "record_rate_hz = 5e-324");
    assert_eq!(refused_field(&doc), "simulation.record_rate_hz");
}

/// Found by `deleted_and_inserted_keys_are_refused_or_sane` (with `PROPTEST_CASES=20000`):
/// every phase's duration was finite but their sum overflowed to infinity, so the run had no
/// end (`ScenarioFile::duration()` = inf).
#[test]
fn regression_phase_durations_that_add_up_to_infinity_are_refused() {
    let text = shipped("polishing.toml");
    let long = "\n[[phases]]\nname = \"x\"\nduration = 1e308\n";
    let doc = format!("{text}{long}{long}");
    assert_eq!(refused_field(&doc), "phases");
    let e = ScenarioFile::from_toml_str(&doc, "fuzzed.toml").unwrap_err();
    assert_eq!(
        e.to_string(),
        "fuzzed.toml: phases must add up to a finite duration (got inf)"
    );
}

/// Reported by the fuzzing work: one phase of 1e6 s or more is finite and was accepted, and
/// the runner then sized its recording for it (`ticks` near `usize::MAX`): the allocation
/// aborted the process. Runs are now limited in simulated time and in recorded rows.
#[test]
fn regression_runs_too_long_to_record_are_refused_before_the_runner_sizes_them() {
    use phorce::scenario::{MAX_DURATION_S, MAX_RECORDED_ROWS};
    let text = shipped("polishing.toml");
    let doc = text.replace("duration = 4.5", "duration = 1e308");
    assert_eq!(refused_field(&doc), "phases");
    // Within the time limit but too many rows at 200 Hz: the rate is the field to change.
    let long = MAX_RECORDED_ROWS / 200.0 + 1.0;
    assert!(long < MAX_DURATION_S);
    let doc = text.replace("duration = 4.5", &format!("duration = {long:.1}"));
    let e = ScenarioFile::from_toml_str(&doc, "fuzzed.toml").unwrap_err();
    assert!(
        e.to_string().contains("simulation.record_rate_hz records"),
        "{e}"
    );
    // The soak's ten minutes are far inside both limits.
    let soak = 600.0;
    assert!(soak < MAX_DURATION_S && soak * 200.0 < MAX_RECORDED_ROWS);
}
